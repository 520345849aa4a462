//! The cylinder x^2 + z^2 = 1 for 0 <= y <= 1, closed by caps unless the
//! primitive has `FLAG_OPEN`. Parts: 0 the side, 1 the cap at y = 0, 2 the cap at y = 1.
//!
//! Twin: `shaders/shapes/cylinder.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "cylinder"
//! base = [0, 0, 0]    # optional: centre of the y = 0 end
//! cap = [0, 1, 0]     # optional: centre of the y = 1 end
//! radius = 1.0        # optional
//! open = false        # optional: no caps
//! ```

use glam::Vec3;

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_cylinder(o: Vec3, d: Vec3, flags: u32) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn cylinder_surface(p: Vec3, part: u32) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
