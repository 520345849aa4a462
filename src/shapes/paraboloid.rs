//! The paraboloid y = x^2 + z^2 for 0 <= y <= 1, closed by the cap at y = 1
//! unless `FLAG_OPEN`; inside is x^2 + z^2 < y. Parts: 0 the surface, 1 the cap.
//!
//! Twin: `shaders/shapes/paraboloid.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "paraboloid"
//! open = false        # optional
//! ```

use glam::Vec3;

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_paraboloid(o: Vec3, d: Vec3, flags: u32) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn paraboloid_surface(p: Vec3, part: u32) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
