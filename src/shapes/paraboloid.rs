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
//!
//! The solid is convex: the inside of the paraboloid (which lies in y > 0)
//! cut by the half-space y < 1. Its span along a ray is the overlap of the
//! span inside the paraboloid and the span below the cap plane, so the
//! crossings alternate by construction, even at the rim.

use glam::{Vec2, Vec3};

use super::{insert_capped_span, insert_open_span, HitList, ShapeSurface, FLAG_OPEN};
use crate::math::{disk_uv, longitude, quadratic_roots, T_FAR};

/// Every crossing of the object-space ray `o + t d` with the paraboloid:
/// the entering and leaving ends of its span inside the solid, or for the
/// open paraboloid the surface roots below the cap plane.
pub fn intersect_paraboloid(o: Vec3, d: Vec3, flags: u32) -> HitList {
    // Compute the surface quadratic x^2 + z^2 - y (half-b form; c summed in
    // the order a GPU compiler may impose, see `shapes`)
    let a = d.x * d.x + d.z * d.z;
    let m = o.x * d.x + o.z * d.z;
    let half_b = m - 0.5 * d.y;
    let c = (o.x * o.x - o.y) + o.z * o.z;
    // Compute the discriminant as (dy / 4 - m) dy + a oy - (o x d)_y^2: by
    // Lagrange's identity m^2 - a (ox^2 + oz^2) = -(o x d)_y^2, which removes
    // the two terms of size |o|^2 |d|^2 that cancel for distant rays
    let cross = o.x * d.z - o.z * d.x;
    let disc = (0.25 * d.y - m) * d.y + a * o.y - cross * cross;
    // Find the span of t inside x^2 + z^2 < y (empty when in > out)
    let mut side_in = T_FAR;
    let mut side_out = -T_FAR;
    if a > 0.0 {
        if let Some((t0, t1)) = quadratic_roots(a, half_b, c, disc) {
            side_in = t0;
            side_out = t1;
        }
    } else if half_b != 0.0 {
        // A ray parallel to the axis crosses the surface once, where
        // 2 half_b t + c changes sign
        let t_lin = -c / (2.0 * half_b);
        if half_b > 0.0 {
            side_in = -T_FAR;
            side_out = t_lin;
        } else {
            side_in = t_lin;
            side_out = T_FAR;
        }
    }
    // Find the span of t below the cap plane y = 1
    let mut cap_in = T_FAR;
    let mut cap_out = -T_FAR;
    if d.y > 0.0 {
        cap_in = -T_FAR;
        cap_out = (1.0 - o.y) / d.y;
    } else if d.y < 0.0 {
        cap_in = (1.0 - o.y) / d.y;
        cap_out = T_FAR;
    } else if o.y < 1.0 {
        cap_in = -T_FAR;
        cap_out = T_FAR;
    }
    // List the crossings
    let mut hits = HitList::new();
    if flags & FLAG_OPEN != 0 {
        insert_open_span(&mut hits, side_in, side_out, cap_in, cap_out);
    } else {
        insert_capped_span(&mut hits, side_in, side_out, cap_in, cap_out, 1, 1);
    }
    hits
}

/// The surface coordinates of the paraboloid at `p` on part `part`: on the
/// surface u the longitude about +y and v the height; on the cap its disk
/// (see `math::disk_uv`).
pub fn paraboloid_uv(p: Vec3, part: u32) -> Vec2 {
    if part == 0 {
        return Vec2::new(longitude(p), p.y);
    }
    disk_uv(p, 1.0)
}

/// The surface point and outward normal of a hit: the cap's point with its
/// height set exactly, or the surface point projected vertically onto
/// y = x^2 + z^2 (well conditioned: the slope 2 sqrt(y) is at most 2) with
/// the gradient (2x, -1, 2z) of x^2 + z^2 - y.
pub fn paraboloid_surface(p: Vec3, part: u32) -> ShapeSurface {
    if part == 1 {
        return ShapeSurface { p: Vec3::new(p.x, 1.0, p.z), n: Vec3::Y };
    }
    // Project vertically onto the surface
    let y = p.x * p.x + p.z * p.z;
    ShapeSurface { p: Vec3::new(p.x, y, p.z), n: Vec3::new(2.0 * p.x, -1.0, 2.0 * p.z) }
}

/// The paraboloid as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, Vec4};

    use super::{intersect_paraboloid, paraboloid_surface, paraboloid_uv};
    use crate::error::SceneError;
    use crate::shapes::{revolution_bounds, Shape, ShapeArgs, ShapeDef, FLAG_OPEN, SHAPE_PARABOLOID};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "paraboloid",
        keys: &["open"],
        parse,
        solid: true,
        bounds: |_| Some(revolution_bounds(1.0, 0.0, 1.0)),
        csg_intervals: |_| 1,
        intersect: |prim, _, o, d| intersect_paraboloid(o, d, prim.flags),
        surface: |_, _, p, part| paraboloid_surface(p, part),
        shading_normal: None,
        uv: |_, _, p, part| paraboloid_uv(p, part),
        wgsl_file: "shapes/paraboloid.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/paraboloid.wgsl"),
        wgsl_intersect: "intersect_paraboloid(o, d, flags)",
        wgsl_surface: "paraboloid_surface(p, part)",
        wgsl_shading_normal: None,
        wgsl_uv: "paraboloid_uv(p, part)",
    };

    /// The paraboloid y = x^2 + z^2, 0 <= y <= 1, without its cap if `open`.
    pub fn shape(open: bool) -> Shape {
        Shape { kind: SHAPE_PARABOLOID, flags: FLAG_OPEN * u32::from(open), params: Vec4::ZERO, data: Vec::new() }
    }

    /// Canonical, placed only by its transforms.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        Ok((shape(a.flag("open")?), DMat4::IDENTITY))
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::*;
    use crate::shapes::cylinder::capped_quadric_checks::{capped_quadric_tests, Cap, Figures, Subject};
    use crate::shapes::tag_kind;
    #[allow(unused_imports)]
    use crate::shapes::{hit_tag, HIT_ENTER, HIT_LEAVE, HIT_OPEN};
    use glam::DVec3;

    fn subject(open: bool) -> Subject {
        let flags = if open { FLAG_OPEN } else { 0 };
        let caps = if open { vec![] } else { vec![Cap { y: 1.0, radius: 1.0, sign: 1.0, part: 1 }] };
        Subject {
            name: format!("paraboloid open={open}"),
            side: Box::new(|p: DVec3| p.x * p.x + p.z * p.z - p.y),
            keep: Box::new(|p: DVec3| p.y <= 1.0),
            rims: vec![1.0],
            caps,
            rim_circles: vec![(1.0, 1.0)],
            apex: None,
            open,
            lo: DVec3::new(-1.0, 0.0, -1.0),
            hi: DVec3::new(1.0, 1.0, 1.0),
            intersect: Box::new(move |o, d| intersect_paraboloid(o, d, flags)),
            surface: Box::new(paraboloid_surface),
        }
    }

    capped_quadric_tests!(
        "paraboloid",
        [false, true].into_iter().enumerate().map(|(i, open)| (i as u32, subject(open))),
        seeds = (401, 501, 601),
        rays = (40_000, 20_000)
    );

    #[test]
    fn closed_forms_vertical_rays_and_rim() {
        // Down the axis: in through the cap, out at the vertex
        let h = intersect_paraboloid(Vec3::new(0.0, 3.0, 0.0), -Vec3::Y, 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 2.0, 3.0), "{h:?}");
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(1, HIT_ENTER), hit_tag(0, HIT_LEAVE)));
        // Off the axis (a = 0, the linear case): out where y = 0.25
        let h = intersect_paraboloid(Vec3::new(0.5, 3.0, 0.0), Vec3::new(0.0, -2.0, 0.0), 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 1.0, 1.375), "{h:?}");
        // Up from below: the open surface only
        let h = intersect_paraboloid(Vec3::new(0.5, -1.0, 0.0), Vec3::Y, FLAG_OPEN);
        assert_eq!((h.count, h.t[0], h.tag[0]), (1, 1.25, hit_tag(0, HIT_OPEN)), "{h:?}");
        // Across at y = 0.25: through the surface twice
        let h = intersect_paraboloid(Vec3::new(-2.0, 0.25, 0.0), Vec3::X, 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 1.5, 2.5), "{h:?}");
        // Exactly through the rim at (1, 1, 0), from outside and below
        for d in [Vec3::new(-1.0, 1.0, 0.0), Vec3::new(-1.0, 0.3, 0.2), Vec3::new(-1.0, 3.0, 0.0)] {
            let h = intersect_paraboloid(Vec3::new(1.0, 1.0, 0.0) - 2.0 * d, d, 0);
            assert!(h.count % 2 == 0 && (h.count == 0 || tag_kind(h.tag[0]) == HIT_ENTER), "{d} {h:?}");
        }
        // Surface: the cap snaps to y = 1, the side projects vertically
        let s = paraboloid_surface(Vec3::new(0.3, 0.9999999, 0.1), 1);
        assert_eq!((s.p.y, s.n), (1.0, Vec3::Y));
        let s = paraboloid_surface(Vec3::new(0.5, 0.2500001, 0.0), 0);
        assert_eq!((s.p.y, s.n), (0.25, Vec3::new(1.0, -1.0, 0.0)));
    }
}
