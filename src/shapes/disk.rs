//! The unit disk in y = 0, normal +y: an open surface. Part 0.
//!
//! Twin: `shaders/shapes/disk.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "disk"
//! center = [0, 0, 0]  # optional
//! normal = [0, 1, 0]  # optional
//! radius = 1.0        # optional
//! ```

use glam::Vec3;

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_disk(o: Vec3, d: Vec3) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn disk_surface(p: Vec3) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
