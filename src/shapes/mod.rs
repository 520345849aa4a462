//! The primitives, each canonical in object space and placed in the world by
//! its `world_from_object` matrix.
//!
//! Every shape has two routines, following pbrt-v4's split of the cheap test
//! from the surface record: `intersect_*` takes the object-space ray and
//! returns the nearest `t` in `(0, t_max)` or [`NO_HIT`](crate::math::NO_HIT);
//! `*_surface` takes the object-space hit point of the one hit that is shaded
//! and returns it projected back onto the surface, with the object-space
//! normal. Dispatch is by the kind tag, mirroring `switch prim.kind` in
//! `shaders/shapes/shapes.wgsl`.

pub mod plane;
pub mod sphere;

use glam::Vec3;

pub use plane::{intersect_plane, plane_surface};
pub use sphere::{intersect_sphere, sphere_surface};

/// Kind tag of [`Shape::Sphere`] in the primitive buffer.
pub const SHAPE_SPHERE: u32 = 0;
/// Kind tag of [`Shape::Plane`] in the primitive buffer.
pub const SHAPE_PLANE: u32 = 1;

/// The canonical object-space shapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// The unit sphere at the origin.
    Sphere,
    /// The plane y = 0 with normal +y, bounding the half-space solid y < 0.
    Plane,
}

impl Shape {
    /// The kind tag stored in the primitive buffer.
    pub fn kind(self) -> u32 {
        match self {
            Shape::Sphere => SHAPE_SPHERE,
            Shape::Plane => SHAPE_PLANE,
        }
    }

    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Shape::Sphere => "sphere",
            Shape::Plane => "plane",
        }
    }
}

/// Nearest intersection in `(0, t_max)` of the object-space ray `(o, d)`
/// with the shape of kind `kind`, or `NO_HIT`.
pub fn intersect_shape(kind: u32, o: Vec3, d: Vec3, t_max: f32) -> f32 {
    match kind {
        SHAPE_SPHERE => intersect_sphere(o, d, t_max),
        SHAPE_PLANE => intersect_plane(o, d, t_max),
        _ => crate::math::NO_HIT,
    }
}

/// The object-space hit point `p` projected onto the surface of kind `kind`,
/// and the object-space (unnormalised) outward normal there.
pub fn shape_surface(kind: u32, p: Vec3) -> (Vec3, Vec3) {
    match kind {
        SHAPE_SPHERE => sphere_surface(p),
        _ => plane_surface(p),
    }
}
