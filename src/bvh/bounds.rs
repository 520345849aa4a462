//! Bounding boxes of the shapes: the tight object-space box of each bounded
//! canonical shape, and its conservative world-space box.
//!
//! Each box follows the canonical form in the shape's module header:
//! - sphere, box, superellipsoid: the cube [-1, 1]^3 (the superellipsoid
//!   lies in it and touches its faces at their centres);
//! - disk: [-1, 1] x {0} x [-1, 1];
//! - cylinder and paraboloid: [-1, 1] x [0, 1] x [-1, 1];
//! - cone: radius `max(base_radius, cap_radius)` over 0 <= y <= 1;
//! - hyperboloid: `|y| <= height`, radius `sqrt(k + height^2)` (the caps'
//!   radius, the widest section since `x^2 + z^2 = k + y^2` grows with |y|);
//! - torus: `R + r` in x and z, `r` in y;
//! - quadric: its clip box; an unclipped quadric is unbounded;
//! - triangle: the box of its vertices;
//! - plane: unbounded.
//!
//! Radii computed with a square root or a sum are evaluated in f64 and
//! rounded up, so every box holds its exact shape. Unbounded shapes
//! (`None`) are tested in a plain loop beside the BVH.

use glam::{DMat4, DVec3, Vec3};

use super::build::{next_down, next_up};
use super::Aabb;
use crate::shapes::Shape;

/// `x` rounded up to an f32 (the smallest f32 not below `x`).
fn round_up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        next_up(f)
    } else {
        f
    }
}

/// `x` rounded down to an f32 (the largest f32 not above `x`).
fn round_down(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) > x {
        next_down(f)
    } else {
        f
    }
}

/// The box `[-r, r] x [y0, y1] x [-r, r]` of a surface of revolution.
fn revolution(r: f32, y0: f32, y1: f32) -> Aabb {
    Aabb::new(Vec3::new(-r, y0, -r), Vec3::new(r, y1, r))
}

/// The tight object-space box of a bounded shape, `None` for an unbounded
/// one (plane, unclipped quadric).
pub fn object_bounds(shape: &Shape) -> Option<Aabb> {
    let unit = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
    Some(match *shape {
        Shape::Sphere | Shape::Box | Shape::Superellipsoid { .. } => unit,
        Shape::Plane => return None,
        Shape::Disk => revolution(1.0, 0.0, 0.0),
        Shape::Cylinder { .. } | Shape::Paraboloid { .. } => revolution(1.0, 0.0, 1.0),
        Shape::Cone { base_radius, cap_radius, .. } => revolution(base_radius.max(cap_radius), 0.0, 1.0),
        Shape::Hyperboloid { k, height, .. } => {
            // The widest section is at |y| = height, where x^2 + z^2 = k + height^2
            let h = height.abs();
            let r2 = (k as f64 + h as f64 * h as f64).max(0.0);
            revolution(round_up(r2.sqrt()), -h, h)
        }
        Shape::Quadric { clip: Some((lo, hi)), .. } => Aabb::new(lo, hi),
        Shape::Quadric { clip: None, .. } => return None,
        Shape::Torus { major, minor } => {
            let r = minor.abs();
            let outer = round_up(major.abs() as f64 + r as f64);
            Aabb::new(Vec3::new(-outer, -r, -outer), Vec3::new(outer, r, outer))
        }
        Shape::Triangle { vertices, .. } => Aabb::from_points(&vertices),
    })
}

/// The world-space box of the object-space box `b` placed by
/// `world_from_object`: the box of its 8 transformed corners, computed in
/// f64 and rounded outward to f32, so it holds the image of `b` (up to the
/// f64 rounding of the corners, far below an f32 ulp). An
/// empty box stays empty.
pub fn world_bounds(b: &Aabb, world_from_object: &DMat4) -> Aabb {
    if b.is_empty() {
        return Aabb::EMPTY;
    }
    // Transform the corners in f64 and keep their bounds
    let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
    let mut min = DVec3::splat(f64::INFINITY);
    let mut max = DVec3::splat(f64::NEG_INFINITY);
    for i in 0..8 {
        let corner = DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let p = world_from_object.transform_point3(corner);
        min = min.min(p);
        max = max.max(p);
    }
    // Round outward so that the f32 box holds the f64 one
    Aabb::new(
        Vec3::new(round_down(min.x), round_down(min.y), round_down(min.z)),
        Vec3::new(round_up(max.x), round_up(max.y), round_up(max.z)),
    )
}
