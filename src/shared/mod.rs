//! The vocabulary both renderers share, below both of them: the flat
//! records they read ([`records`]), the nearest-hit record, the ray counts
//! they report, the Phong material, and the table of shape-kind ranges.
//!
//! `cpu/` and `gpu/` import this layer and never each other; this layer
//! imports only `math`.

pub mod records;

use glam::{DMat4, UVec4, Vec3};

pub use records::{
    normal_from_object, BatchHitRecord, BvhNode, FrameRecord, LightRecord, MaterialRecord, PrimitiveRecord,
    RayCounterRecord, SceneRecord, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_RECT, LIGHT_SPHERE, LIGHT_SPOT,
    LOOP_CHECK_ITERATIONS, PROJECTION_EQUIRECTANGULAR, PROJECTION_FISHEYE, PROJECTION_ORTHOGRAPHIC, PROJECTION_PINHOLE,
    SCENE_TRANSPARENT_SHADOWS,
};

/// The number of shape-kind slots in [`SceneRecord`]'s kind tables (and in
/// the WGSL `Scene`, which reads it from the generated prelude). Every kind
/// tag must be below it: `shapes` asserts that at compile time.
pub const KIND_SLOTS: usize = 20;
// The tables are arrays of vec4
const _: () = assert!(KIND_SLOTS % 4 == 0);

/// `Hit::prim` when nothing was hit.
pub const NO_PRIMITIVE: u32 = u32::MAX;

/// The nearest hit along a ray: its `t`, the primitive's index and the
/// hit's tag (part and kind, see `shapes::hit_tag`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter (world-space distance) of the hit.
    pub t: f32,
    /// Index of the primitive hit, or [`NO_PRIMITIVE`].
    pub prim: u32,
    /// Tag of the crossing.
    pub tag: u32,
}

/// How many rays of each kind a render traced.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RayCounts {
    /// Camera rays.
    pub primary: u64,
    /// Shadow rays (one per light per shaded hit facing it).
    pub shadow: u64,
    /// Reflected and refracted rays.
    pub secondary: u64,
}

impl RayCounts {
    /// All rays.
    pub fn total(&self) -> u64 {
        self.primary + self.shadow + self.secondary
    }

    /// Adds `other` into `self`.
    pub fn add(&mut self, other: &RayCounts) {
        self.primary += other.primary;
        self.shadow += other.shadow;
        self.secondary += other.secondary;
    }
}

/// A Phong material with mirror reflection and refraction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Linear RGB colour.
    pub color: Vec3,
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
    /// Index of refraction inside the object.
    pub ior: f32,
    /// A colour pattern in place of `color`, if any.
    pub pattern: Option<Pattern>,
    /// Patterns in place of `pattern`'s two colours, where its `colors`
    /// are patterns themselves (a checker of two textures).
    pub textures: [Option<Pattern>; 2],
    /// Whether the dielectric Fresnel equations split the transmitted
    /// weight between the reflected and the refracted ray at each hit.
    pub fresnel: bool,
    /// Beer-Lambert absorption per unit length inside the solid.
    pub absorption: Vec3,
    /// Whether a mesh triangle's colour is its vertices' colours (blended
    /// by the barycentric weights) times `color`: set for materials a
    /// mesh file gives whose colour is the file's vertex colours.
    pub vertex_colors: bool,
}

/// `MaterialRecord::flags` bit: the material splits its transmission by
/// the Fresnel equations (see `cpu::trace`).
pub const MATERIAL_FRESNEL: u32 = 1;

/// `MaterialRecord::flags` bit: on a mesh, the surface's colour is the
/// triangle's vertex colours blended, times the material's colour; they are
/// in `texture_data` from `MaterialRecord::vertex_colors` on (see
/// `shapes::mesh::mesh_color`).
pub const MATERIAL_VERTEX_COLORS: u32 = 2;

/// A procedural colour pattern (see `texture`): its kind, its two colours,
/// the map from the model space of the surface it colours (the shape's own
/// space before its object's `transform` list) to the pattern's space (its
/// scale and transform, inverted), and its turbulence, octaves and noise
/// seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pattern {
    /// The pattern's tag (`texture::PATTERN_*`).
    pub kind: u32,
    /// The colours blended by the pattern's value: the first at 0.
    pub colors: [Vec3; 2],
    /// Model space to pattern space.
    pub texture_from_model: DMat4,
    /// How far turbulence moves `marble` and `wood`.
    pub turbulence: f32,
    /// Octaves of noise in the turbulence.
    pub octaves: u32,
    /// Seed of the noise.
    pub seed: u32,
    /// For an image pattern, the image's index in `Scene::images`.
    pub image: u32,
    /// Its map (`texture::MAP_*`: an image's, or `MAP_UV` for either
    /// kind), and for an image its wrap mode << 4 and filter << 8
    /// (`WRAP_*`, `FILTER_*`).
    pub image_options: u32,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            color: Vec3::splat(0.8),
            ambient: 0.1,
            diffuse: 0.9,
            specular: 0.0,
            shininess: 50.0,
            reflection: 0.0,
            transparency: 0.0,
            ior: 1.0,
            pattern: None,
            textures: [None; 2],
            fresnel: false,
            absorption: Vec3::ZERO,
            vertex_colors: false,
        }
    }
}

/// Kind `k`'s primitives: `(start, bounded_end, end, bvh_root)`; those in
/// `start..bounded_end` are the leaves of the BVH at `bvh_root`, in order.
pub fn kind_range(scene: &SceneRecord, k: u32) -> (u32, u32, u32, u32) {
    let at = |a: &[UVec4; KIND_SLOTS / 4], k: u32| a[(k / 4) as usize][(k % 4) as usize];
    let end = if (k as usize) + 1 < KIND_SLOTS { at(&scene.kind_start, k + 1) } else { scene.num_primitives };
    (at(&scene.kind_start, k), at(&scene.kind_bounded, k), end, at(&scene.kind_bvh, k))
}
