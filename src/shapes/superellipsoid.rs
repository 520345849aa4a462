//! POV-Ray's superellipsoid (|x|^(2/e) + |z|^(2/e))^(e/n) + |y|^(2/n) = 1
//! with e = `params.x`, n = `params.y`, each in [0.1, 4]. No closed form:
//! a bracketed root finder. Part 0.
//!
//! Twin: `shaders/shapes/superellipsoid.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "superellipsoid"
//! exponents = [1.0, 1.0]  # [e, n]; [1, 1] is the sphere
//! ```

use glam::{Vec3, Vec4};

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_superellipsoid(o: Vec3, d: Vec3, params: Vec4) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn superellipsoid_surface(p: Vec3, params: Vec4) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
