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
//!
//! The side is the part of x^2 + z^2 = r(y)^2, r(y) = r0 + (r1 - r0) y, with
//! 0 <= y <= 1; there r(y) >= 0, which excludes the other nappe of the double
//! cone. The truncated cone is convex, so as for the cylinder its span along
//! a ray is the overlap of the span inside the side and the span between the
//! cap planes, and the crossings alternate by construction. The span inside
//! the side is taken on the nappe where r(y) >= 0 only: a ray steeper than
//! the side lies inside both nappes far away, and keeping both would report
//! slivers of the wrong one beside a pointed apex. At a pointed end (radius
//! 0) the cap plane only touches the apex, so a crossing that rounding puts
//! there is tagged as the side.

use glam::{Vec2, Vec3, Vec4};

use super::{cap_slab, insert_capped_span, insert_open_span, CapSlab, HitList, ShapeSurface, FLAG_OPEN};
use crate::math::{disk_uv, longitude, quadratic_roots, T_FAR};

/// Every crossing of the object-space ray `o + t d` with the cone: the
/// entering and leaving ends of its span inside the solid, or for the open
/// cone the side roots between the cap planes.
pub fn intersect_cone(o: Vec3, d: Vec3, params: Vec4, flags: u32) -> HitList {
    let r0 = params.x;
    let r1 = params.y;
    let k = r1 - r0;
    // Compute the side quadratic x^2 + z^2 - r(y)^2 (half-b form), with the
    // radius at the origin's height and its rate along the ray
    let ro = r0 + k * o.y;
    let rd = k * d.y;
    let a = d.x * d.x + d.z * d.z - rd * rd;
    let half_b = o.x * d.x + o.z * d.z - ro * rd;
    let c = o.x * o.x + o.z * o.z - ro * ro;
    // Compute the discriminant by Lagrange's identity for the form
    // x^2 + z^2 - r^2: half_b^2 - a c = w1^2 + w2^2 - w3^2 with
    // w = (x, z, r) x (dx, dz, dr), which keeps its digits for distant rays
    // where the textbook form subtracts terms of size |o|^2 |d|^2
    let w1 = o.z * rd - ro * d.z;
    let w2 = ro * d.x - o.x * rd;
    let w3 = o.x * d.z - o.z * d.x;
    let mut disc = w1 * w1 + w2 * w2 - w3 * w3;
    // Find the span of t inside the side on the nappe r >= 0 (empty when in > out)
    let mut side_in = T_FAR;
    let mut side_out = -T_FAR;
    if a > 0.0 {
        // A ray shallower than the side is inside between the roots, all on
        // one nappe (it would have to pass through the apex to change): keep
        // the span if r >= 0 midway
        if let Some((t0, t1)) = quadratic_roots(a, half_b, c, disc) {
            let t_mid = 0.5 * (t0 + t1);
            if ro + t_mid * rd >= 0.0 {
                side_in = t0;
                side_out = t1;
            }
        }
    } else if a < 0.0 {
        // A ray steeper than the side is inside each nappe beyond one root,
        // so it has real roots (rounding can push disc below 0 for a ray
        // through the apex, a double root); keep the end where r >= 0: the
        // later one if r grows along the ray
        disc = disc.max(0.0);
        if let Some((t0, t1)) = quadratic_roots(a, half_b, c, disc) {
            if rd > 0.0 {
                side_in = t1;
                side_out = T_FAR;
            } else {
                side_in = -T_FAR;
                side_out = t0;
            }
        }
    } else if half_b != 0.0 {
        // A ray parallel to a generator crosses the side once, where
        // 2 half_b t + c changes sign; keep the half-line if r >= 0 there
        let t_lin = -c / (2.0 * half_b);
        if ro + t_lin * rd >= 0.0 {
            if half_b > 0.0 {
                side_in = -T_FAR;
                side_out = t_lin;
            } else {
                side_in = t_lin;
                side_out = T_FAR;
            }
        }
    }
    // Find the span of t between the cap planes y = 0 and y = 1; a pointed
    // end is the apex, part of the side
    let base_part = if r0 > 0.0 { 1 } else { 0 };
    let top_part = if r1 > 0.0 { 2 } else { 0 };
    let CapSlab { t_in: cap_in, t_out: cap_out, part_in: cap_in_part, part_out: cap_out_part } =
        cap_slab(o.y, d.y, 0.0, 1.0, base_part, top_part);
    // List the crossings
    let mut hits = HitList::new();
    if flags & FLAG_OPEN != 0 {
        insert_open_span(&mut hits, side_in, side_out, cap_in, cap_out);
    } else {
        insert_capped_span(&mut hits, side_in, side_out, cap_in, cap_out, cap_in_part, cap_out_part);
    }
    hits
}

/// The surface coordinates of the cone at `p` on part `part`: on the side
/// u the longitude about +y and v the height; on a cap its disk, of the
/// cap's radius (see `math::disk_uv`).
pub fn cone_uv(p: Vec3, part: u32, params: Vec4) -> Vec2 {
    if part == 0 {
        return Vec2::new(longitude(p), p.y);
    }
    disk_uv(p, if part == 1 { params.x } else { params.y })
}

/// The surface point and outward normal of a hit: a cap's point with its
/// height set exactly, or the side's point projected radially onto the
/// circle of radius r(y) (its height clamped to the caps), with the halved
/// gradient (x, -(r1 - r0) r(y), z) of x^2 + z^2 - r(y)^2. At the apex the
/// gradient vanishes and the axis, pointing out through the apex, stands in.
pub fn cone_surface(p: Vec3, part: u32, params: Vec4) -> ShapeSurface {
    if part == 1 {
        return ShapeSurface { p: Vec3::new(p.x, 0.0, p.z), n: Vec3::NEG_Y };
    }
    if part == 2 {
        return ShapeSurface { p: Vec3::new(p.x, 1.0, p.z), n: Vec3::Y };
    }
    let r0 = params.x;
    let k = params.y - r0;
    // Clamp the height to the cone's, where the radius is not negative
    let y = p.y.clamp(0.0, 1.0);
    let r = r0 + k * y;
    // Project radially onto the side (the slope |k| <= 1 keeps this well
    // conditioned); a point on the axis is the apex and stays
    let len = (p.x * p.x + p.z * p.z).sqrt();
    let scale = if len > 0.0 { r / len } else { 1.0 };
    let x = p.x * scale;
    let z = p.z * scale;
    // Take the halved gradient; within 1e-10 of the apex it vanishes (and
    // its direction is noise), so use the axis out through the apex there
    let mut n = Vec3::new(x, -k * r, z);
    if n.dot(n) < 1.0e-20 {
        n = if k < 0.0 { Vec3::Y } else { Vec3::NEG_Y };
    }
    ShapeSurface { p: Vec3::new(x, y, z), n }
}

/// The cone as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, Vec4};

    use super::{cone_surface, cone_uv, intersect_cone};
    use crate::error::SceneError;
    use crate::shapes::{axis_placement, revolution_bounds, Shape, ShapeArgs, ShapeDef, FLAG_OPEN, SHAPE_CONE};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "cone",
        keys: &["base", "cap", "base_radius", "cap_radius", "open"],
        parse,
        solid: true,
        bounds: |s| Some(revolution_bounds(s.params.x.max(s.params.y), 0.0, 1.0)),
        csg_intervals: |_| 1,
        intersect: |prim, _, o, d| intersect_cone(o, d, prim.params, prim.flags),
        surface: |prim, _, p, part| cone_surface(p, part, prim.params),
        shading_normal: None,
        uv: |prim, _, p, part| cone_uv(p, part, prim.params),
        wgsl_file: "shapes/cone.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/cone.wgsl"),
        wgsl_intersect: "intersect_cone(o, d, params, flags)",
        wgsl_surface: "cone_surface(p, part, params)",
        wgsl_shading_normal: None,
        wgsl_uv: "cone_uv(p, part, params)",
    };

    /// The cone with radius `base_radius` at y = 0 and `cap_radius` at y = 1
    /// (the larger of the two is 1), without caps if `open`.
    pub fn shape(base_radius: f32, cap_radius: f32, open: bool) -> Shape {
        Shape {
            kind: SHAPE_CONE,
            flags: FLAG_OPEN * u32::from(open),
            params: Vec4::new(base_radius, cap_radius, 0.0, 0.0),
            data: Vec::new(),
        }
    }

    /// The radii normalised so the larger is 1, placed on the segment from
    /// `base` to `cap` and scaled by the larger radius.
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the record's type; the values were checked in f64")]
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let (base, cap) = a.axis()?;
        let r0 = a.number("base_radius", 1.0, 0.0, f64::INFINITY)?;
        let r1 = a.number("cap_radius", 0.0, 0.0, f64::INFINITY)?;
        let largest = r0.max(r1);
        if largest <= 0.0 {
            let at = a.span_of_any(&["base_radius", "cap_radius"]);
            return a.err(at, format!("{}: base_radius and cap_radius cannot both be 0", a.label));
        }
        let shape = shape((r0 / largest) as f32, (r1 / largest) as f32, a.flag("open")?);
        Ok((shape, axis_placement(base, cap, largest)))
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
    #[allow(unused_imports)]
    use crate::shapes::{hit_tag, HIT_ENTER, HIT_LEAVE, HIT_OPEN};
    use crate::shapes::{tag_kind, tag_part};
    use glam::DVec3;

    /// The cones tested: pointed up, pointed down, truncated both ways, and
    /// the cylinder as a cone of equal radii.
    const RADII: [(f32, f32); 5] = [(1.0, 0.0), (0.0, 1.0), (1.0, 0.4), (0.5, 1.0), (1.0, 1.0)];

    fn subject(r0: f32, r1: f32, open: bool) -> Subject {
        let flags = if open { FLAG_OPEN } else { 0 };
        let params = Vec4::new(r0, r1, 0.0, 0.0);
        let (r0d, r1d) = (r0 as f64, r1 as f64);
        let radius = move |y: f64| r0d + (r1d - r0d) * y;
        let mut caps = Vec::new();
        let mut rim_circles = Vec::new();
        let mut apex = None;
        for (y, r, sign, part) in [(0.0, r0d, -1.0, 1), (1.0, r1d, 1.0, 2)] {
            rim_circles.push((y, r));
            if r > 0.0 && !open {
                caps.push(Cap { y, radius: r, sign, part });
            }
            if r == 0.0 {
                apex = Some(DVec3::new(0.0, y, 0.0));
            }
        }
        Subject {
            name: format!("cone r0={r0} r1={r1} open={open}"),
            side: Box::new(move |p: DVec3| p.x * p.x + p.z * p.z - radius(p.y) * radius(p.y)),
            keep: Box::new(move |p: DVec3| (0.0..=1.0).contains(&p.y) && radius(p.y) >= 0.0),
            rims: vec![0.0, 1.0],
            caps,
            rim_circles,
            apex,
            open,
            lo: DVec3::new(-1.0, 0.0, -1.0),
            hi: DVec3::new(1.0, 1.0, 1.0),
            intersect: Box::new(move |o, d| intersect_cone(o, d, params, flags)),
            surface: Box::new(move |p, part| cone_surface(p, part, params)),
        }
    }

    fn variants() -> impl Iterator<Item = (u32, Subject)> {
        let all = RADII.into_iter().flat_map(|(r0, r1)| [false, true].map(move |open| (r0, r1, open)));
        all.enumerate().map(|(i, (r0, r1, open))| (i as u32, subject(r0, r1, open)))
    }

    capped_quadric_tests!("cone", variants(), seeds = (101, 201, 301), rays = (20_000, 10_000));

    #[test]
    fn rays_through_the_apex_are_finite_and_alternate() {
        let up = Vec4::new(1.0, 0.0, 0.0, 0.0);
        // Down the axis of the upward cone: in at the apex, out through the base
        let h = intersect_cone(Vec3::new(0.0, 3.0, 0.0), Vec3::new(0.0, -1.0, 0.0), up, 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 2.0, 3.0), "{h:?}");
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(0, HIT_ENTER), hit_tag(1, HIT_LEAVE)));
        let s = cone_surface(Vec3::new(0.0, 1.0, 0.0), 0, up);
        assert_eq!((s.p, s.n), (Vec3::Y, Vec3::Y));
        // Up the axis of the downward cone: in through the top, out at the apex
        let down = Vec4::new(0.0, 1.0, 0.0, 0.0);
        let h = intersect_cone(Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.0, -1.0, 0.0), down, 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 1.0, 2.0), "{h:?}");
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(2, HIT_ENTER), hit_tag(0, HIT_LEAVE)));
        assert_eq!(cone_surface(Vec3::ZERO, 0, down).n, Vec3::NEG_Y);
        // Through the apex in every direction, steep (into the cone) and shallow (grazing)
        for params in [up, down] {
            let apex = if params.x == 0.0 { Vec3::ZERO } else { Vec3::Y };
            for i in 0..2000 {
                let phi = i as f32 * 0.37;
                let slope = 0.05 * (i % 60) as f32;
                let d = Vec3::new(phi.cos(), slope, phi.sin()) * if i % 2 == 0 { 1.0 } else { -1.0 };
                for flags in [0, FLAG_OPEN] {
                    let h = intersect_cone(apex - 2.0 * d, d, params, flags);
                    for j in 0..h.count as usize {
                        assert!(h.t[j].is_finite(), "{h:?}");
                        let s = cone_surface(apex + (h.t[j] - 2.0) * d, tag_part(h.tag[j]), params);
                        assert!(s.p.is_finite() && s.n.is_finite() && s.n.length() > 0.0, "{s:?}");
                    }
                    if flags == 0 {
                        assert_eq!(h.count % 2, 0, "{h:?}");
                        assert!(h.count == 0 || tag_kind(h.tag[0]) == HIT_ENTER, "{h:?}");
                        // A steep ray into the cone's angle enters at the apex
                        let into = (d.y < 0.0) == (params.x > 0.0) && d.y.abs() > 1.01;
                        if into {
                            assert!(h.count == 2 && (h.t[0] - 2.0).abs() < 1e-5, "{d} {h:?}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn closed_forms_and_caps() {
        // A truncated cone: across at mid-height, where the radius is 0.7
        let params = Vec4::new(1.0, 0.4, 0.0, 0.0);
        let h = intersect_cone(Vec3::new(-3.0, 0.5, 0.0), Vec3::X, params, 0);
        assert_eq!(h.count, 2);
        assert!((h.t[0] - 2.3).abs() < 1e-6 && (h.t[1] - 3.7).abs() < 1e-6, "{h:?}");
        // Down the axis: through the cap of radius 0.4, then the base
        let h = intersect_cone(Vec3::new(0.1, 2.0, 0.0), -Vec3::Y, params, 0);
        assert_eq!((h.count, h.tag[0], h.tag[1]), (2, hit_tag(2, HIT_ENTER), hit_tag(1, HIT_LEAVE)));
        // The pointed cone has no cap at its apex: a ray above the apex misses
        let h = intersect_cone(Vec3::new(-3.0, 1.0 + 1e-4, 0.0), Vec3::X, Vec4::new(1.0, 0.0, 0.0, 0.0), 0);
        assert_eq!(h.count, 0, "{h:?}");
        // The other nappe, above the apex of a pointed cone, is not part of it
        let h = intersect_cone(Vec3::new(-3.0, 1.5, 0.0), Vec3::X, Vec4::new(1.0, 0.0, 0.0, 0.0), FLAG_OPEN);
        assert_eq!(h.count, 0, "{h:?}");
        // Parallel to a generator (a = 0): one side crossing, then the base
        let d = Vec3::new(1.0, -1.0, 0.0);
        let h = intersect_cone(Vec3::new(-0.5, 1.0, 0.0) - d, d, Vec4::new(1.0, 0.0, 0.0, 0.0), 0);
        assert_eq!((h.count, tag_part(h.tag[0]), tag_part(h.tag[1])), (2, 0, 1), "{h:?}");
        // The side normal leans out by the slope
        let s = cone_surface(Vec3::new(0.5, 0.5, 0.0), 0, Vec4::new(1.0, 0.0, 0.0, 0.0));
        assert!((s.n.normalize() - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6, "{s:?}");
    }
}
