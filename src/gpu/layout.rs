//! The records shared by the host, the CPU reference path and the WGSL
//! shaders, defined once here.
//!
//! Twin: `shaders/layout.wgsl`, which declares the same structs with the same
//! member names. Each type is `#[repr(C)]` and Pod with explicit padding and
//! a compile-time size assertion; the `layout` test compares every member
//! offset and struct size with naga's layout of the WGSL declarations.
//! Storage structs use `vec4` rather than `vec3` members.

use crate::bvh::GpuBvhNode;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, UVec4, Vec4};

/// One primitive: a canonical shape placed by its matrices.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuPrimitive {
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

/// One material.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuMaterial {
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
    /// Padding.
    pub _pad: f32,
}

/// One light.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuLight {
    /// Point light: position. Directional light: unit vector towards the light.
    pub vector: Vec4,
    /// Colour times intensity; `w` unused.
    pub radiance: Vec4,
    /// `LIGHT_POINT` or `LIGHT_DIRECTIONAL`.
    pub kind: u32,
    /// Padding.
    pub _pad: [u32; 3],
}

/// Camera and render settings for one dispatch (a uniform buffer).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuFrame {
    /// Eye point.
    pub camera_origin: Vec4,
    /// Unit view direction.
    pub camera_forward: Vec4,
    /// Image-plane right vector, scaled to half the image width at distance 1.
    pub camera_right: Vec4,
    /// Image-plane up vector, scaled to half the image height at distance 1.
    pub camera_up: Vec4,
    /// Background radiance.
    pub background: Vec4,
    /// Ambient light.
    pub ambient_light: Vec4,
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
    /// Number of primitives in the primitive buffer.
    pub num_primitives: u32,
    /// Number of lights in the light buffer.
    pub num_lights: u32,
    /// Weight below which secondary rays are not traced.
    pub min_weight: f32,
    /// Samples this dispatch traces per pixel, from `sample_base` on (the
    /// renderer traces one per dispatch: see `gpu::renderer`).
    pub pass_samples: u32,
    /// Non-zero: add this dispatch's sample sum to the tile buffer rather
    /// than overwrite it.
    pub accumulate: u32,
    /// Padding.
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
    /// Index of the first primitive of each shape kind (primitives are
    /// ordered by kind): kind k occupies `kind_start[k]..kind_start[k + 1]`
    /// of the 16 entries, read as `[k / 4][k % 4]`.
    pub kind_start: [UVec4; 4],
    /// End of each kind's primitives that have bounds, which come first in
    /// its range, in the order of its BVH's leaves; the rest of the range
    /// (unbounded: planes, unclipped quadrics) is tested in a plain loop.
    pub kind_bounded: [UVec4; 4],
    /// Index in the BVH node buffer of each kind's BVH root (read only when
    /// the kind has bounded primitives).
    pub kind_bvh: [UVec4; 4],
}

/// Counters of traced rays, kept as 64-bit values split into two u32 words
/// (WGSL has no 64-bit atomics).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, Default)]
pub struct GpuRayCounters {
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
pub struct GpuBatchHit {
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

/// Light kind tag of a point light.
pub const LIGHT_POINT: u32 = 0;
/// Light kind tag of a directional light.
pub const LIGHT_DIRECTIONAL: u32 = 1;

const _: () = assert!(std::mem::size_of::<GpuPrimitive>() == 208);
const _: () = assert!(std::mem::size_of::<GpuMaterial>() == 48);
const _: () = assert!(std::mem::size_of::<GpuLight>() == 48);
const _: () = assert!(std::mem::size_of::<GpuFrame>() == 352);
const _: () = assert!(std::mem::size_of::<GpuRayCounters>() == 24);
const _: () = assert!(std::mem::size_of::<GpuBatchHit>() == 48);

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
            GpuPrimitive {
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
            GpuMaterial { color, ambient, diffuse, specular, shininess, reflection, transparency, ior, _pad }
        ),
        layout_of!("Light", GpuLight { vector, radiance, kind, _pad }),
        layout_of!(
            "Frame",
            GpuFrame {
                camera_origin,
                camera_forward,
                camera_right,
                camera_up,
                background,
                ambient_light,
                width,
                height,
                tile_x,
                tile_y,
                tile_width,
                tile_height,
                spp,
                sample_base,
                max_depth,
                num_primitives,
                num_lights,
                min_weight,
                pass_samples,
                accumulate,
                _pad0,
                _pad1,
                kind_start,
                kind_bounded,
                kind_bvh
            }
        ),
        layout_of!("BvhNode", GpuBvhNode { bounds_min, offset, bounds_max, count_axis }),
        layout_of!("RayCounters", GpuRayCounters { primary, shadow, secondary }),
        layout_of!("BatchHit", GpuBatchHit { t, prim, tag, _pad, p, n }),
    ]
}
