//! What the rest of glint knows of each shape, declared in the shape's own
//! module and listed once in the registry `shapes::SHAPES`; and the
//! host-side helpers the shapes' definitions share (bounds, placements).

use glam::{DMat4, DQuat, DVec3, Vec2, Vec3, Vec4};

use super::{HitList, Shape, ShapeArgs, ShapeSurface, SHAPES};
use crate::error::SceneError;
use crate::math::Aabb;
use crate::shared::PrimitiveRecord;

/// One entry of the registry: a shape's kind tag, the tag's WGSL name and
/// its definition.
pub struct Registered {
    /// The kind tag stored in the primitive record.
    pub tag: u32,
    /// The tag's name, as the generated WGSL prelude declares it.
    pub tag_name: &'static str,
    /// Everything else about the shape.
    pub def: &'static ShapeDef,
}

/// A CPU surface-coordinates twin: record, shape data, object-space point
/// on the surface and part to the shape's `(u, v)`.
pub type UvFn = fn(&PrimitiveRecord, &[Vec4], Vec3, u32) -> Vec2;

/// A CPU shading-normal twin: record, shape data, object-space point and
/// geometric normal to the shading normal.
pub type ShadingNormalFn = fn(&PrimitiveRecord, &[Vec4], Vec3, Vec3) -> Vec3;

/// What the rest of glint knows of one shape, declared in the shape's own
/// module (`X::def::SHAPE`): its scene keys and how they parse, the
/// record's bounds and CSG capacity, the CPU twins to call and the WGSL
/// calls the shader generator writes.
pub struct ShapeDef {
    /// The scene file's `type`.
    pub name: &'static str,
    /// The keys it takes beyond `type`, `name`, `material` and `transform`.
    pub keys: &'static [&'static str],
    /// Reads and checks its keys: the shape and its own placement (object
    /// space of the canonical shape to the object's frame).
    pub parse: fn(&ShapeArgs) -> Result<(Shape, DMat4), SceneError>,
    /// Whether the shape bounds a solid (hits enter and leave) unless its
    /// `FLAG_OPEN` is set; `false` for surfaces that are always open.
    pub solid: bool,
    /// The tight object-space box, `None` when unbounded (see `bvh::bounds`
    /// for how boxes are rounded).
    pub bounds: fn(&Shape) -> Option<Aabb>,
    /// The most intervals the solid's inside can make along a line (CSG
    /// capacity; see `csg::leaf_interval_bound`).
    pub csg_intervals: fn(&Shape) -> u32,
    /// The CPU intersection: every crossing of the object-space ray.
    pub intersect: fn(&PrimitiveRecord, &[Vec4], Vec3, Vec3) -> HitList,
    /// The CPU surface record at an object-space point and part.
    pub surface: fn(&PrimitiveRecord, &[Vec4], Vec3, u32) -> ShapeSurface,
    /// The CPU shading normal, for shapes that interpolate normals.
    pub shading_normal: Option<ShadingNormalFn>,
    /// The CPU surface coordinates at a surface point and part (see
    /// `scenes/README.md`, "Surface coordinates", for each shape's).
    pub uv: UvFn,
    /// The WGSL twin's file, under `shaders/`.
    pub wgsl_file: &'static str,
    /// The WGSL twin's source, joined into the program (see
    /// `gpu::shader::shader_files`).
    pub wgsl_source: &'static str,
    /// The WGSL intersection call, with `o`, `d`, `params`, `flags` and
    /// `data_offset` in scope.
    pub wgsl_intersect: &'static str,
    /// The WGSL surface call, with `p`, `part`, `params` and `data_offset`
    /// in scope.
    pub wgsl_surface: &'static str,
    /// The WGSL shading-normal call, with `prim`, `p`, `part` and `n` in
    /// scope.
    pub wgsl_shading_normal: Option<&'static str>,
    /// The WGSL surface-coordinates call, with `p`, `part`, `params` and
    /// `data_offset` in scope.
    pub wgsl_uv: &'static str,
}

/// The registered shape of scene type `name`.
pub fn shape_named(name: &str) -> Option<&'static Registered> {
    SHAPES.iter().find(|s| s.def.name == name)
}

/// The cube [-1, 1]^3, the box of the sphere, the box and the
/// superellipsoid (which touches its faces at their centres).
pub fn unit_cube() -> Aabb {
    Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))
}

/// The box `[-r, r] x [y0, y1] x [-r, r]` of a surface of revolution.
pub fn revolution_bounds(r: f32, y0: f32, y1: f32) -> Aabb {
    Aabb::new(Vec3::new(-r, y0, -r), Vec3::new(r, y1, r))
}

/// The placement that maps the object-space y axis from 0 to 1 onto the
/// segment from `base` to `cap`, scaling x and z by `radius`.
pub fn axis_placement(base: DVec3, cap: DVec3, radius: f64) -> DMat4 {
    let axis = cap - base;
    DMat4::from_translation(base)
        * DMat4::from_quat(DQuat::from_rotation_arc(DVec3::Y, axis / axis.length()))
        * DMat4::from_scale(DVec3::new(radius, axis.length(), radius))
}
