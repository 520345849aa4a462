//! The cube [-1, 1]^3, by the slab method. Parts: 0..=5 are the faces -x, +x, -y, +y, -z, +z.
//!
//! Twin: `shaders/shapes/box.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "box"
//! min = [-1, 0, -1]   # optional convenience: the box [min, max]
//! max = [1, 2, 1]
//! ```

use glam::Vec3;

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_box(o: Vec3, d: Vec3) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn box_surface(p: Vec3, part: u32) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
