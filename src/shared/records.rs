//! The flat records both renderers read, defined once here: the CPU
//! reference path reads the very slices that are uploaded to the GPU.
//!
//! Twin: `shaders/layout.wgsl`, which declares the same structs with the same
//! member names. Each type is `#[repr(C)]` and Pod with explicit padding and
//! a compile-time size assertion; the `layout` test compares every member
//! offset and struct size with naga's layout of the WGSL declarations.
//! Storage structs use `vec4` rather than `vec3` members.

use bytemuck::{Pod, Zeroable};
use glam::{DMat3, DMat4, Mat4, UVec4, Vec3, Vec4};

use super::KIND_SLOTS;
use crate::math::Aabb;

/// One primitive: a canonical shape placed by its matrices.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct PrimitiveRecord {
    /// World space to object space (the inverse placement).
    pub object_from_world: Mat4,
    /// Object space to world space (the placement), for surface points.
    pub world_from_object: Mat4,
    /// The inverse transpose of the placement's linear part: object-space
    /// normals to world space. Columns; `w` unused (WGSL `mat3x3<f32>`).
    pub normal_from_object: [Vec4; 3],
    /// Shape kind tag (`shapes::SHAPE_*`).
    pub kind: u32,
    /// Index into the material buffer.
    pub material: u32,
    /// Shape flags (`shapes::FLAG_*`).
    pub flags: u32,
    /// Index of the primitive's first vec4 in the shape-data buffer.
    pub data_offset: u32,
    /// Small shape parameters (radii, exponents); see each shape's module.
    pub params: Vec4,
}

/// The normal matrix of a placement: `(object_from_world)^T` restricted to
/// its linear part, which takes object-space normals to world space
/// (the inverse-transpose rule). In f64; [`PrimitiveRecord::normal_from_object`]
/// holds it in f32.
pub fn normal_from_object(object_from_world: &DMat4) -> DMat3 {
    DMat3::from_mat4(*object_from_world).transpose()
}

/// One material.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct MaterialRecord {
    /// Linear RGB colour; `w` unused.
    pub color: Vec4,
    /// Ambient coefficient.
    pub ambient: f32,
    /// Diffuse coefficient.
    pub diffuse: f32,
    /// Specular coefficient.
    pub specular: f32,
    /// Phong exponent.
    pub shininess: f32,
    /// Mirror reflection weight.
    pub reflection: f32,
    /// Transmission weight.
    pub transparency: f32,
    /// Index of refraction.
    pub ior: f32,
    /// Offset of the material's colour pattern in `texture_data`
    /// (`texture::NO_PATTERN` for a constant colour).
    pub pattern: u32,
    /// Absorption coefficient per unit length inside the solid, per
    /// channel (Beer-Lambert); `w` unused.
    pub absorption: Vec4,
    /// `MATERIAL_FRESNEL` and `MATERIAL_VERTEX_COLORS` bits.
    pub flags: u32,
    /// With `MATERIAL_VERTEX_COLORS`: the index in `texture_data` of the
    /// colour of vertex 0 of the mesh buffers, so that vertex `i`'s is at
    /// `vertex_colors + i` (wrapping: the mesh's colours start there only
    /// from its own first vertex on).
    pub vertex_colors: u32,
    /// Padding.
    pub _pad: [u32; 2],
}

/// One light.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct LightRecord {
    /// Point and spot light: position. Directional light: unit vector
    /// towards the light.
    pub vector: Vec4,
    /// Colour times intensity; `w` unused.
    pub radiance: Vec4,
    /// Spot light: the unit axis it shines along, and in `w` the cosine of
    /// its `falloff` angle (no light beyond).
    pub axis: Vec4,
    /// Spot light: the cosine of its `radius` angle (full light within) and
    /// its `tightness`; point and spot light: `fade_distance` and
    /// `fade_power` (0: no fading).
    pub cone: Vec4,
    /// `LIGHT_POINT`, `LIGHT_DIRECTIONAL`, `LIGHT_SPOT`, `LIGHT_RECT` or
    /// `LIGHT_SPHERE`. An area light (the last two) keeps its centre in
    /// `vector`; a rectangle its edges in `axis.xyz` and `cone.xyz`, a
    /// sphere its radius in `axis.x`.
    pub kind: u32,
    /// An area light's strata of shadow rays, across and along (1 and 1
    /// for the others).
    pub samples: [u32; 2],
    /// Padding.
    pub _pad: u32,
}

/// What changes from frame to frame (a uniform buffer): the camera, the
/// image size, the tile and the samples one dispatch traces. Everything
/// that belongs to the scene is in [`SceneRecord`], so a camera move or a
/// resize rewrites only this record.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct FrameRecord {
    /// Eye point.
    pub camera_origin: Vec4,
    /// Unit view direction.
    pub camera_forward: Vec4,
    /// Image-plane right vector, scaled to half the image width at distance 1.
    pub camera_right: Vec4,
    /// Image-plane up vector, scaled to half the image height at distance 1.
    pub camera_up: Vec4,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Left column of the tile being rendered.
    pub tile_x: u32,
    /// Top row of the tile being rendered.
    pub tile_y: u32,
    /// Tile width in pixels.
    pub tile_width: u32,
    /// Tile height in pixels.
    pub tile_height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Index of the first sample (for progressive rendering).
    pub sample_base: u32,
    /// Longest ray path; the primary ray is depth 1.
    pub max_depth: u32,
    /// Samples this dispatch traces per pixel, from `sample_base` on (the
    /// renderer traces one per dispatch: see `gpu::renderer`).
    pub pass_samples: u32,
    /// Non-zero: add this dispatch's sample sum to the tile buffer rather
    /// than overwrite it.
    pub accumulate: u32,
    /// `PROJECTION_PINHOLE`, `_ORTHOGRAPHIC`, `_EQUIRECTANGULAR` or
    /// `_FISHEYE`.
    pub projection: u32,
    /// The lens's radius (0: a pinhole), the focal distance, and a fisheye's
    /// half-angle in radians; `w` unused.
    pub lens: Vec4,
    /// [`LOOP_CHECK_ITERATIONS`]: how many iterations the loop the GPU runs
    /// after each pixel's trace must take, unless the driver cut the
    /// invocation's loops short (see `shaders/trace.wgsl`, `render_tile`).
    /// A uniform, so that no compiler can count the loop's iterations
    /// ahead and remove it.
    pub loop_check: u32,
    /// Padding (three fields: a uniform's arrays need a 16-byte stride).
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
    /// Padding.
    pub _pad2: u32,
}

/// [`FrameRecord::loop_check`]: a check loop that runs its course takes two
/// iterations; one that lavapipe's loop limit ends takes one.
pub const LOOP_CHECK_ITERATIONS: u32 = 2;

/// What is fixed for a scene (a uniform buffer): its lighting settings and
/// where each shape kind's primitives and BVH are.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct SceneRecord {
    /// Background radiance.
    pub background: Vec4,
    /// Ambient light.
    pub ambient_light: Vec4,
    /// Number of top-level primitives in the primitive buffer (the CSG
    /// leaves follow them).
    pub num_primitives: u32,
    /// Number of lights in the light buffer.
    pub num_lights: u32,
    /// Weight below which secondary rays are not traced.
    pub min_weight: f32,
    /// `SCENE_TRANSPARENT_SHADOWS`, or 0.
    pub flags: u32,
    /// Index of the first primitive of each shape kind (primitives are
    /// ordered by kind): kind k occupies `kind_start[k]..kind_start[k + 1]`
    /// of the [`KIND_SLOTS`] entries, read as `[k / 4][k % 4]`.
    pub kind_start: [UVec4; KIND_SLOTS / 4],
    /// End of each kind's primitives that have bounds, which come first in
    /// its range, in the order of its BVH's leaves; the rest of the range
    /// (unbounded: planes, unclipped quadrics) is tested in a plain loop.
    pub kind_bounded: [UVec4; KIND_SLOTS / 4],
    /// Index in the BVH node buffer of each kind's BVH root (read only when
    /// the kind has bounded primitives).
    pub kind_bvh: [UVec4; KIND_SLOTS / 4],
    /// The environment image: its first texel in `texture_data` (one vec4
    /// of linear RGB each), its width and height (0: none, `background`
    /// instead); `w` unused.
    pub environment: UVec4,
    /// The environment's intensity, and the cosine and sine of its turn
    /// about +y; `w` unused.
    pub environment_map: Vec4,
}

/// Counters of traced rays, kept as 64-bit values split into two u32 words
/// (WGSL has no 64-bit atomics).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct RayCounterRecord {
    /// Primary rays: low word, high word.
    pub primary: [u32; 2],
    /// Shadow rays: low word, high word.
    pub shadow: [u32; 2],
    /// Reflected and refracted rays: low word, high word.
    pub secondary: [u32; 2],
}

/// The nearest hit of one ray of a test batch, with its surface record.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct BatchHitRecord {
    /// Ray parameter of the hit (`T_FAR` on a miss).
    pub t: f32,
    /// Primitive index, or `NO_PRIMITIVE` on a miss.
    pub prim: u32,
    /// The crossing's tag (part and kind).
    pub tag: u32,
    /// Padding.
    pub _pad: u32,
    /// World-space hit point; `w` unused.
    pub p: Vec4,
    /// Unit world-space normal (outward); `w` unused.
    pub n: Vec4,
}

/// One flattened BVH node, 32 bytes (WGSL `BvhNode` in `shaders/bvh.wgsl`), built by `bvh::build`.
///
/// - Interior node: the left child is the next node (this index + 1), the
///   right child is node `offset`; `count_axis` is the split axis (0, 1, 2)
///   in its low 2 bits and 0 above them.
/// - Leaf: `offset` is the first of its items (in `Bvh::order` order) and
///   `count_axis >> 2` their number, at least 1.
///
/// Node and item indices are relative to the BVH's own root and first item.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Debug, PartialEq)]
pub struct BvhNode {
    /// Lower corner of the node's box.
    pub bounds_min: [f32; 3],
    /// Right child (interior) or first item (leaf).
    pub offset: u32,
    /// Upper corner of the node's box.
    pub bounds_max: [f32; 3],
    /// Item count << 2 | split axis; the count is 0 for interior nodes.
    pub count_axis: u32,
}

const _: () = assert!(std::mem::size_of::<BvhNode>() == 32);

impl BvhNode {
    /// Whether the node is a leaf (it has items).
    pub fn is_leaf(&self) -> bool {
        self.count() != 0
    }

    /// The number of items of a leaf (0 for an interior node).
    pub fn count(&self) -> u32 {
        self.count_axis >> 2
    }

    /// The split axis of an interior node (0 = x, 1 = y, 2 = z).
    pub fn axis(&self) -> u32 {
        self.count_axis & 3
    }

    /// The node's box.
    pub fn bounds(&self) -> Aabb {
        Aabb { min: Vec3::from(self.bounds_min), max: Vec3::from(self.bounds_max) }
    }
}

/// Projection tag of the pinhole camera (perspective).
pub const PROJECTION_PINHOLE: u32 = 0;
/// Projection tag of the orthographic camera: parallel rays.
pub const PROJECTION_ORTHOGRAPHIC: u32 = 1;
/// Projection tag of the equirectangular camera: the full sphere.
pub const PROJECTION_EQUIRECTANGULAR: u32 = 2;
/// Projection tag of the fisheye camera: angle proportional to the radius.
pub const PROJECTION_FISHEYE: u32 = 3;

/// `SceneRecord::flags` bit: shadow rays pass transparent surfaces,
/// filtered by them (`render.transparent_shadows`).
pub const SCENE_TRANSPARENT_SHADOWS: u32 = 1;

/// Light kind tag of a point light.
pub const LIGHT_POINT: u32 = 0;
/// Light kind tag of a directional light.
pub const LIGHT_DIRECTIONAL: u32 = 1;
/// Light kind tag of a spot light.
pub const LIGHT_SPOT: u32 = 2;
/// Light kind tag of a rectangular area light.
pub const LIGHT_RECT: u32 = 3;
/// Light kind tag of a spherical area light.
pub const LIGHT_SPHERE: u32 = 4;

const _: () = assert!(std::mem::size_of::<LightRecord>() == 80);

const _: () = assert!(std::mem::size_of::<PrimitiveRecord>() == 208);
const _: () = assert!(std::mem::size_of::<MaterialRecord>() == 80);
const _: () = assert!(std::mem::size_of::<FrameRecord>() == 144);
const _: () = assert!(std::mem::size_of::<SceneRecord>() == 320);
const _: () = assert!(std::mem::size_of::<RayCounterRecord>() == 24);
const _: () = assert!(std::mem::size_of::<BatchHitRecord>() == 48);

/// The layout of one struct as Rust sees it: name, size, and each member's
/// name and byte offset. The `layout` test checks these against naga.
pub struct StructLayout {
    /// Struct name, identical in Rust and WGSL.
    pub name: &'static str,
    /// Size in bytes.
    pub size: usize,
    /// Members in declaration order: name and offset.
    pub members: Vec<(&'static str, usize)>,
}

macro_rules! layout_of {
    ($wgsl:literal, $ty:ty { $($field:ident),* $(,)? }) => {
        StructLayout {
            name: $wgsl,
            size: std::mem::size_of::<$ty>(),
            members: vec![$((stringify!($field), std::mem::offset_of!($ty, $field))),*],
        }
    };
}

/// Every shared struct, with the WGSL name it must match.
pub fn struct_layouts() -> Vec<StructLayout> {
    vec![
        layout_of!(
            "Primitive",
            PrimitiveRecord {
                object_from_world,
                world_from_object,
                normal_from_object,
                kind,
                material,
                flags,
                data_offset,
                params
            }
        ),
        layout_of!(
            "Material",
            MaterialRecord {
                color,
                ambient,
                diffuse,
                specular,
                shininess,
                reflection,
                transparency,
                ior,
                pattern,
                absorption,
                flags,
                vertex_colors,
                _pad
            }
        ),
        layout_of!("Light", LightRecord { vector, radiance, axis, cone, kind, samples, _pad }),
        layout_of!(
            "Frame",
            FrameRecord {
                camera_origin,
                camera_forward,
                camera_right,
                camera_up,
                width,
                height,
                tile_x,
                tile_y,
                tile_width,
                tile_height,
                spp,
                sample_base,
                max_depth,
                pass_samples,
                accumulate,
                projection,
                lens,
                loop_check,
                _pad0,
                _pad1,
                _pad2
            }
        ),
        layout_of!(
            "Scene",
            SceneRecord {
                background,
                ambient_light,
                num_primitives,
                num_lights,
                min_weight,
                flags,
                kind_start,
                kind_bounded,
                kind_bvh,
                environment,
                environment_map
            }
        ),
        layout_of!("BvhNode", BvhNode { bounds_min, offset, bounds_max, count_axis }),
        layout_of!("RayCounters", RayCounterRecord { primary, shadow, secondary }),
        layout_of!("BatchHit", BatchHitRecord { t, prim, tag, _pad, p, n }),
    ]
}
