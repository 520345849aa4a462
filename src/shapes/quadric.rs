//! The general quadric f = A x^2 + B y^2 + C z^2 + D xy + E xz + F yz + G x +
//! H y + I z + J = 0, inside where f < 0, optionally (`FLAG_CLIPPED`)
//! intersected with a box. Shape data: `data[0] = (A, B, C, D)`,
//! `data[1] = (E, F, G, H)`, `data[2] = (I, J, 0, 0)`, and when clipped
//! `data[3].xyz` = box min, `data[4].xyz` = box max. Parts: 0 the quadric
//! surface, 1..=6 the box faces -x, +x, -y, +y, -z, +z.
//!
//! Twin: `shaders/shapes/quadric.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "quadric"
//! coefficients = [1, 1, 1, 0, 0, 0, 0, 0, 0, -1]  # A..J
//! clip_min = [-1, -1, -1]  # optional, with clip_max
//! clip_max = [1, 1, 1]
//! ```

use glam::{Vec3, Vec4};

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_quadric(o: Vec3, d: Vec3, data: &[Vec4], flags: u32) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn quadric_surface(p: Vec3, part: u32, data: &[Vec4]) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
