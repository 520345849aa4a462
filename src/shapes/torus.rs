//! The torus (x^2 + y^2 + z^2 + R^2 - r^2)^2 = 4 R^2 (x^2 + z^2): major radius
//! R = `params.x` in the xz plane, minor radius r = `params.y`. Up to four
//! crossings, from a quartic. Part 0.
//!
//! Twin: `shaders/shapes/torus.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "torus"
//! major_radius = 1.0  # optional
//! minor_radius = 0.25 # optional, less than major_radius
//! ```

use glam::{Vec3, Vec4};

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_torus(o: Vec3, d: Vec3, params: Vec4) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn torus_surface(p: Vec3, params: Vec4) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
