//! The cone whose radius goes linearly from `params.x` at y = 0 to
//! `params.y` at y = 1 (both >= 0, the larger one 1), closed by caps of
//! non-zero radius unless `FLAG_OPEN`. Parts: 0 the side, 1 the cap at
//! y = 0, 2 the cap at y = 1.
//!
//! Twin: `shaders/shapes/cone.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "cone"
//! base = [0, 0, 0]    # optional
//! cap = [0, 1, 0]     # optional
//! base_radius = 1.0   # optional
//! cap_radius = 0.0    # optional: 0 is a pointed cone
//! open = false        # optional
//! ```

use glam::{Vec3, Vec4};

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_cone(o: Vec3, d: Vec3, params: Vec4, flags: u32) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn cone_surface(p: Vec3, part: u32, params: Vec4) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
