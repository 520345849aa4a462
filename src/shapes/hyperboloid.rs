//! The hyperboloid x^2 + z^2 - y^2 = k (`params.x`: k = 1 one sheet, k = -1
//! two sheets) clipped to |y| <= h (`params.y`), closed by caps at y = -h
//! and y = h unless `FLAG_OPEN`; inside is x^2 + z^2 - y^2 < k. Parts: 0 the
//! surface, 1 the cap at y = -h, 2 the cap at y = h.
//!
//! Twin: `shaders/shapes/hyperboloid.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "hyperboloid"
//! sheets = 1          # optional: 1 or 2
//! height = 1.0        # optional: half-height h (default 1 for one sheet, 2 for two)
//! open = false        # optional
//! ```

use glam::{Vec3, Vec4};

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_hyperboloid(o: Vec3, d: Vec3, params: Vec4, flags: u32) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn hyperboloid_surface(p: Vec3, part: u32, params: Vec4) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
