//! One triangle: vertices `data[0..3].xyz`, and with `FLAG_SMOOTH` per-vertex
//! normals `data[3..6].xyz` interpolated for shading. Watertight. An open
//! surface. Part 0.
//!
//! Twin: `shaders/shapes/triangle.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "triangle"
//! vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
//! normals = [[0, 0, 1], [0, 0, 1], [0, 0, 1]]  # optional
//! ```

use glam::{Vec3, Vec4};

use super::{HitList, ShapeSurface};

/// Every crossing of the object-space ray `o + t d` with the shape.
#[allow(unused_variables)]
pub fn intersect_triangle(o: Vec3, d: Vec3, data: &[Vec4]) -> HitList {
    HitList::new()
}

/// The surface point and outward normal of a hit.
#[allow(unused_variables)]
pub fn triangle_surface(p: Vec3, data: &[Vec4], flags: u32) -> ShapeSurface {
    ShapeSurface { p, n: Vec3::Y }
}
