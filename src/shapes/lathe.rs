//! POV-Ray's lathe: a profile curve in the `(r, y)` half-plane, made of
//! linear, quadratic, cubic (Catmull-Rom) or Bezier spline segments, turned
//! about the +y axis. A closed profile (its last curve point is its first)
//! bounds a solid; an open one is an open surface. One part per segment:
//! part `i` is segment `i`.
//!
//! Twin: `shaders/shapes/lathe.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "lathe"
//! spline = "cubic"  # optional: "linear" (the default), "quadratic", "cubic" or "bezier"
//! points = [[0, 0], [0.5, 0], [0.7, 0.6], [0.3, 1], [0.4, 1.5], [0, 1.6]]  # [r, y], as POV-Ray takes them
//! ```
//!
//! # The splines (POV-Ray 3.7's definitions)
//! Each segment is a polynomial curve `(r(s), y(s))`, `0 <= s <= 1`, from
//! the points `P_0 .. P_{n-1}` as POV-Ray's `lathe` builds them:
//! - `linear` (at least 2 points): segment `i` runs from `P_i` to
//!   `P_{i+1}`, `P_i + s (P_{i+1} - P_i)`; `n - 1` segments.
//! - `quadratic` (at least 3): segment `i` runs from `P_{i+1}` to `P_{i+2}`,
//!   `P_{i+1} + s (P_{i+2} - P_i) / 2 + s^2 (P_i - 2 P_{i+1} + P_{i+2}) / 2`,
//!   so its start tangent is that of the chord from the point before; `n - 2`
//!   segments, `P_0` a control point only.
//! - `cubic` (at least 4): the Catmull-Rom segment from `P_{i+1}` to
//!   `P_{i+2}`, `P_{i+1} + s (P_{i+2} - P_i) / 2 + s^2 (2 P_i - 5 P_{i+1} + 4
//!   P_{i+2} - P_{i+3}) / 2 + s^3 (-P_i + 3 P_{i+1} - 3 P_{i+2} + P_{i+3}) / 2`;
//!   `n - 3` segments, the first and last points control points only.
//! - `bezier` (groups of 4): group `j`, `P_4j .. P_4j+3`, is one cubic
//!   Bezier segment from `P_4j` to `P_4j+3` with the two middle points as
//!   its controls; consecutive groups need not join.
//!
//! The points on the curve (all for `linear`, all but the first for
//! `quadratic`, all but the first and last for `cubic`, the first and last
//! of each group for `bezier`) must have `r >= 0`, as POV-Ray 3.8 requires;
//! and the curve itself must not swing below the axis between them (a
//! control point may have `r < 0` only if the curve stays at `r >= 0`),
//! which POV-Ray does not check and renders with artefacts. The profile is
//! closed when its segments join end to end (always, but for `bezier`
//! groups) and its last curve point equals its first exactly, as written.
//!
//! # Object space and records
//! The profile is moved along y so that its y range is centred on 0 (the
//! placement translates it back), so the solve works at the shape's own
//! scale. `params = (segment count, degree k, orientation, bound radius)`:
//! the degree is 1, 2 or 3 (linear, quadratic, cubic or Bezier), the
//! orientation +1 or -1 for a closed profile (the sign of its enclosed area
//! `∮ r dy`: +1 when it runs counter-clockwise in the (r, y) plane, so that
//! `(y', -r')`, right of the direction of travel, points out) and 0 for an
//! open one (with `FLAG_OPEN` set); the bound radius is that of a sphere
//! about the origin holding the shape with a margin of 1/1024. Segment `i`
//! is four `vec4` records from `data[4 i]`: the power-basis coefficients
//! `(c0, c1, c2, c3)` of `r(s)` and of `y(s)` (rounded from f64), its two
//! knots `(r(0), y(0), r(1), y(1))` exactly as written (rounded to f32 once,
//! so a knot shared by two segments is the same number in both), and its
//! bounds `(y_lo, y_hi, r_hi, 0)`: the extremes of the f64 curve over the
//! segment (from the roots of its derivative), widened by 2^-20 of the bound
//! radius and rounded outward. The object-space box is the union of the
//! segments' boxes turned about the axis.
//!
//! # Intersection
//! The ray is moved to its closest approach to the origin
//! (`shapes::ray_near_origin`, which keeps the digits of the shape's scale
//! from far away), its direction made unit (`u`, with `a = u.x^2 + u.z^2`),
//! and the line is tested against the bounding sphere. Then each segment
//! whose slab `y_lo <= y <= y_hi` the line crosses within radius `r_hi` (both
//! widened by 2^-12 of the bound radius) is solved for the spline parameters
//! `s` where the line meets the surface; the others are skipped, which is
//! exact: see "Why the crossings alternate". A crossing at a spline
//! parameter `s` is a point of the circle of radius `r(s)` at height `y(s)`
//! on the line. The crossings are the roots of a polynomial of degree `2 k`
//! in `s`, formed one of two ways, chosen by the ray's direction:
//!
//! - **Steep rays** (`u.y^2 >= a`, within 45 degrees of the axis): the line
//!   is at height `y` at one point, `l = (y - p.y) / u.y`, so a parameter
//!   `s` is a crossing when `Q(s) = r(s)^2 - x(s)^2 - z(s)^2` vanishes, with
//!   `(x, z)` the line's point at height `y(s)`. This is POV-Ray's
//!   elimination of the ray parameter through `y`; dividing by `|u.y| >=
//!   1/√2` loses nothing, and `Q > 0` says that the line passes inside the
//!   circle at height `y(s)`.
//! - **Flat rays** (`u.y^2 < a`): through `y` the elimination divides by a
//!   small `u.y`, and at `u.y = 0` it breaks down altogether: the two
//!   crossings of a horizontal line with the circle at its own height come
//!   at one `s`, a double root, which f32 loses or splits at random (POV-Ray
//!   switches to another equation below `|u.y| = 1e-10`; in f32 the trouble
//!   starts near `|u.y| = 3e-4`, where the dip of the polynomial between the
//!   two roots drops below its rounding). Instead the line is written from
//!   its closest approach to the axis, at `l0 = -(p.x u.x + p.z u.z) / a`,
//!   height `y0` and distance `rho_min`: its point at `l0 + v / sqrt(a)` is
//!   at distance `sqrt(rho_min^2 + v^2)` from the axis and height `y0 + k v`
//!   with `k = u.y / sqrt(a)`, `|k| < 1`. A parameter `s` with `r(s) >=
//!   rho_min` is a crossing on the branch `v = ±sqrt(r(s)^2 - rho_min^2)`
//!   (after or before the closest approach) when `g±(s) = (y(s) - y0) ∓ k
//!   sqrt(r(s)^2 - rho_min^2)` vanishes. Each branch is solved on its own,
//!   so the two crossings of a flat ray are simple roots of two functions
//!   however close they come in `s`, and each `g±` keeps its accuracy (no
//!   square of a small difference is formed). Their product is the
//!   polynomial `P = (y - y0)^2 - k^2 (r^2 - rho_min^2)`, whose critical
//!   points isolate the roots of both, and the roots of `r(s) - rho_min` (a
//!   polynomial of degree k: `r >= 0`) bound where the branches exist.
//!
//! In both, the roots are bracketed before any is refined, with the shared
//! `shapes::poly` solver: the critical points of `Q` (or of `P`) come from
//! `poly_roots` on its derivative (the derivative cascade), and with the
//! segment's ends (and, for flat rays, the roots of `r - rho_min`) they cut
//! `[0, 1]` into pieces on each of which `Q` (or each `g±`) is monotone, so
//! that it has a root there exactly when its sign differs at the two ends.
//! Each such bracket is refined by [`lathe_refine`], safeguarded Newton
//! (Newton while it stays in the bracket and halves it, else bisection;
//! ending only once the bracket is narrower than the tolerance, since `g±`
//! has a square-root slope where `r = rho_min`), on `g±` or on `Q`. `Q` is
//! evaluated there from the cubics `r`, `x` and `z` ([`lathe_eval`]), not
//! from its expanded coefficients: near the axis those are terms of the
//! shape's size squared that cancel to `Q`, of the size of `r^2`, and their
//! rounding moved the crossings of rays near the axis by up to 7e-5 of the
//! bound radius (`tests/lathe.rs`, down the axis and within 1e-4 of it).
//! The coefficients still give the critical points, whose accuracy matters
//! only near a tangency. A piece of a flat ray's segment nearer the axis
//! than `rho_min` holds no crossing and is skipped. The ray parameter of a root
//! is `(y(s) - p.y) / u.y` for steep rays; for flat ones it is that or `l0
//! ± sqrt(r^2 - rho_min^2) / sqrt(a)`, whichever an error in `s` moves least
//! (the first fails as `u.y` goes to 0, the second where `r` nears
//! `rho_min`; both at once only where the ray grazes the surface).
//!
//! # Why the crossings alternate (solids), and nothing slips through joints
//! Every sign is taken of one function of a point of the profile plane,
//! the same for all segments of a ray: `Q`'s sign (inside or outside the
//! line's radius at that height) for steep rays, and the pair of signs of
//! `g+` and `g-` for flat ones (inside the line's meridian curve when they
//! differ). At a segment's ends it is evaluated at the stored knots, so
//! the two segments that share a knot see the very same value there (and a
//! critical point within 2^-20 of an end is dropped, so that no value from
//! the rounded coefficients stands beside the knot's to contradict it); and
//! an exact 0 counts as "not negative" everywhere (as in `poly_roots`), a
//! consistent tie rule (a line through a pole of the profile, `r = 0`, sees
//! `Q = 0` there and crosses the surface at the pole). Along a closed
//! profile the signs at the split points form a cycle, so their changes are
//! even in number, and each change is one crossing: a crossing at a joint
//! falls in exactly one of the two segments, and no line can pass between
//! them. For flat rays each branch's sign change is one crossing and a
//! change of the pair's product is a change of exactly one branch, so the
//! count stays even; a skipped piece (nearer the axis than `rho_min`) has
//! `g+ = g-` at its ends (the square root is taken as 0 on the axis side
//! and at the computed roots of `r - rho_min`), so it drops the two
//! branches' changes together. A skipped segment has its whole slab outside
//! the line's radius (steep rays) or left of its meridian curve (flat
//! rays), by a margin far above rounding, so its two knots have the same
//! signs and it holds no crossing. Since every crossing of the whole line
//! is found (ahead of and behind the origin), the crossings behind the
//! origin say whether it is inside: the hit list keeps the first four ahead
//! ([`MAX_SHAPE_HITS`](super::MAX_SHAPE_HITS)), and entry `i` enters the
//! solid when `i` plus the number behind is even, else leaves it. A line
//! meets a lathe up to `2 k` times per segment; beyond the first four
//! crossings ahead, the farther are dropped (so `csg_intervals` is 2 for a
//! solid). Tangencies, where two crossings merge, come out as a touch, a
//! miss, or a pair a rounding width apart, like any grazing ray in f32.
//!
//! # Surface
//! The normal is the profile's tangent `(r'(s), y'(s))` at the hit, turned
//! to `(y', -r')` (times the orientation) and rotated to the hit's azimuth:
//! `n = (y' x / rho, -r', y' z / rho)`, `rho = sqrt(x^2 + z^2)`. The hit's
//! `s` is recovered from its point: the nearest point of its segment (the
//! part) to `(rho, y)`, among the segment's ends and the roots of the
//! derivative of the squared distance (degree `2 k - 1`, by `poly_roots`).
//! The hit is projected onto that point of the surface. On the axis (`rho =
//! 0`) the normal is `(0, -r', 0)`; where the tangent vanishes exactly (a
//! Bezier control point on its end point) it is taken just inside the
//! segment.
//!
//! # UVs (not yet)
//! When textures land, `u` would be the azimuth `atan2(z, x) / 2 pi` in
//! `[0, 1)` and `v` the profile parameter, `(i + s) / segment count` for
//! segment `i` (POV-Ray maps the lathe so, with v from the bottom of the
//! profile).

use glam::{Vec2, Vec3, Vec4};

use super::poly::{poly_roots, PolyRoots};
use super::{hit_tag, ray_near_origin, HitList, ShapeSurface, HIT_ENTER, HIT_LEAVE, HIT_OPEN};
use crate::math::{longitude, T_FAR};

/// How much larger than the shape the bounding sphere is (relative).
pub const LATHE_BOUND_MARGIN: f32 = 1.0 / 1024.0;

/// How far the segments' slabs and radii are widened for the early
/// rejection, as a fraction of the bound radius: 2^-12, far above the f32
/// rounding of the signs at a skipped segment's knots (a few ulps of the
/// bound radius), so a segment is skipped only where its knots' signs agree
/// for certain (see the module doc).
pub const LATHE_REJECT_PAD: f32 = 1.0 / 4096.0;

/// The tolerance, in `s`, of the split points (critical points, and where
/// the radius passes `rho_min`): 2^-20. Only near a tangency does their
/// accuracy matter, and there an error `e` changes the sign test by `f''
/// e^2 / 2`, far below rounding. A critical point nearer an end than this
/// is dropped (see `lathe_interior`).
pub const LATHE_SPLIT_TOL: f32 = 1.0 / 1_048_576.0;

/// The tolerance, in `s`, of the crossings: 2^-23, one f32 ulp of `s` near 1.
pub const LATHE_ROOT_TOL: f32 = 1.0 / 8_388_608.0;

/// The iteration cap of [`lathe_refine`]: each bisection halves the
/// bracket and at least every other step is one, so the cap holds a bracket
/// of the whole segment down to its last ulps.
pub const LATHE_MAX_STEPS: u32 = 48;

/// The smallest square root the branch slope divides by (its value where
/// `r = rho_min`, when the slope is infinite).
const LATHE_TINY: f32 = 1.0e-30;

/// One segment's records (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatheSegment {
    /// The coefficients of `r(s)`, `c0 + c1 s + c2 s^2 + c3 s^3`.
    pub r: Vec4,
    /// The coefficients of `y(s)`.
    pub y: Vec4,
    /// The knots as written: `(r(0), y(0), r(1), y(1))`.
    pub knots: Vec4,
    /// The bounds `(y_lo, y_hi, r_hi, 0)`.
    pub bounds: Vec4,
}

/// What the segments' solves need of the ray.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LatheRay {
    /// The origin moved to the closest approach to the centre.
    p: Vec3,
    /// The unit direction.
    u: Vec3,
    /// `u.x^2 + u.z^2`, its square root, and `p.x u.x + p.z u.z`.
    a: f32,
    sqrt_a: f32,
    b: f32,
    /// Whether the ray is steep (`u.y^2 >= a`): solved through `y`.
    steep: bool,
    /// Flat rays: the closest approach to the axis (`l0`), its height, its
    /// distance from the axis, and `k = u.y / sqrt(a)`.
    l0: f32,
    y0: f32,
    rho_min: f32,
    k: f32,
    /// The caller's ray parameter of `p`, and the length of the caller's direction.
    t_c: f32,
    len: f32,
}

/// Every crossing of the object-space ray `o + t d` with the lathe whose
/// segments are `data[0..]`.
pub fn intersect_lathe(o: Vec3, d: Vec3, params: Vec4, data: &[Vec4]) -> HitList {
    let mut hits = HitList::new();
    let len2 = d.dot(d);
    if len2 == 0.0 {
        return hits;
    }
    // Move the origin to the closest approach to the centre, keeping the
    // digits of the shape's scale (see ray_near_origin)
    let near = ray_near_origin(o, d, len2);
    let len = len2.sqrt();
    // Leave when the line misses the bounding sphere, or its chord is behind the origin
    let h2 = params.w * params.w - near.oc.dot(near.oc);
    if h2 <= 0.0 || -near.t_c * len >= h2.sqrt() {
        return hits;
    }
    let ray = lathe_ray(near.oc, d / len, near.t_c, len);
    #[expect(clippy::cast_possible_truncation, reason = "the segment count and degree are small whole numbers")]
    let (count, degree) = (params.x as u32, params.y as u32);
    // An open surface needs only the crossings ahead of the origin; a
    // solid's parity counts those behind it too
    let l_floor = if params.z == 0.0 { -near.t_c * len } else { -T_FAR };
    let mut behind = 0;
    for i in 0..count {
        let seg = lathe_segment(data, i);
        if lathe_segment_missed(&ray, &seg, l_floor, params.w * LATHE_REJECT_PAD) {
            continue;
        }
        // Split [0, 1] at the critical points of the crossing polynomial (a
        // steep ray's Q, a flat ray's P), so it is monotone on each piece: one
        // call of the solver serves both (the GPU compiles it once)
        let c = if ray.steep { lathe_steep_poly(&ray, &seg) } else { lathe_flat_poly(&ray, &seg) };
        let crit = poly_roots(&lathe_derivative(c), 2 * degree - 1, 0.0, 1.0, LATHE_SPLIT_TOL);
        if ray.steep {
            lathe_cross_steep(&mut hits, &mut behind, &ray, &seg, &crit, i);
        } else {
            lathe_cross_flat(&mut hits, &mut behind, &ray, &seg, degree, &crit, i);
        }
    }
    // Tag the kinds: a solid's crossings alternate from the parity of those behind the origin
    for i in 0..hits.count {
        let kind = if params.z == 0.0 {
            HIT_OPEN
        } else if (behind + i) % 2 == 0 {
            HIT_ENTER
        } else {
            HIT_LEAVE
        };
        hits.tag[i as usize] |= kind;
    }
    hits
}

/// Segment `i`'s records.
pub fn lathe_segment(data: &[Vec4], i: u32) -> LatheSegment {
    let at = 4 * i as usize;
    LatheSegment { r: data[at], y: data[at + 1], knots: data[at + 2], bounds: data[at + 3] }
}

/// What the solves need of the ray from `p` (near the centre) along the
/// unit `u`, whose caller's parameter at `p` is `t_c` and whose caller's
/// direction has length `len`.
fn lathe_ray(p: Vec3, u: Vec3, t_c: f32, len: f32) -> LatheRay {
    let a = u.x * u.x + u.z * u.z;
    let b = p.x * u.x + p.z * u.z;
    let sqrt_a = a.sqrt();
    let steep = u.y * u.y >= a;
    let mut ray = LatheRay { p, u, a, sqrt_a, b, steep, l0: 0.0, y0: 0.0, rho_min: 0.0, k: 0.0, t_c, len };
    if !steep {
        // Find the closest approach to the axis, its height and its distance from the axis
        ray.l0 = -b / a;
        let pc = p + ray.l0 * u;
        ray.y0 = pc.y;
        ray.rho_min = (pc.x * pc.x + pc.z * pc.z).sqrt();
        ray.k = u.y / sqrt_a;
    }
    ray
}

/// Whether the line misses the segment's bounds widened by `pad`: its span
/// in the slab `y_lo <= y <= y_hi` (ahead of `l_floor`) stays farther from
/// the axis than `r_hi`.
fn lathe_segment_missed(ray: &LatheRay, seg: &LatheSegment, l_floor: f32, pad: f32) -> bool {
    let y_lo = seg.bounds.x - pad;
    let y_hi = seg.bounds.y + pad;
    let r_hi = seg.bounds.z + pad;
    // Find the span of the line inside the slab
    let mut l_in = -T_FAR;
    let mut l_out = T_FAR;
    if ray.u.y != 0.0 {
        let la = (y_lo - ray.p.y) / ray.u.y;
        let lb = (y_hi - ray.p.y) / ray.u.y;
        l_in = la.min(lb);
        l_out = la.max(lb);
    } else if ray.p.y < y_lo || ray.p.y > y_hi {
        return true;
    }
    l_in = l_in.max(l_floor);
    if l_in > l_out {
        return true;
    }
    // Take the line's nearest point to the axis over the span
    let mut l_near = l_in;
    if ray.a > 0.0 {
        l_near = (-ray.b / ray.a).clamp(l_in, l_out);
    }
    let x = ray.p.x + l_near * ray.u.x;
    let z = ray.p.z + l_near * ray.u.z;
    x * x + z * z > r_hi * r_hi
}

/// Whether a critical point at `s` is inside the segment, farther than
/// `LATHE_SPLIT_TOL` from its ends. One nearer an end is dropped and the
/// knot there decides the sign: the f32 coefficients and the stored knot
/// differ by rounding, and between so near a critical point and the end
/// the function changes by less than that, so the critical point's sign
/// against the knot's says nothing. Kept, it made a spurious pair of
/// crossings at a joint (a level ray an ulp from the joint's height, the
/// critical point of `P` where `y(s)` passes `y0` at `s = 1`, and `y(1)`
/// from the coefficients a few ulps from the knot).
fn lathe_interior(s: f32) -> bool {
    s > LATHE_SPLIT_TOL && s < 1.0 - LATHE_SPLIT_TOL
}

/// A steep ray's `Q` at the profile point `(r, y)`: the squared distance
/// from the axis of the line's point at height `y`, less `r^2`.
fn lathe_steep_side(ray: &LatheRay, r: f32, y: f32) -> f32 {
    let l = (y - ray.p.y) / ray.u.y;
    let x = ray.p.x + l * ray.u.x;
    let z = ray.p.z + l * ray.u.z;
    (x * x + z * z) - r * r
}

/// Inserts a steep ray's crossings with one segment (part `part`, splines
/// of degree `degree`): the roots of `Q`.
/// The coefficients of a steep ray's `Q(s) = x(s)^2 + z(s)^2 - r(s)^2` on
/// the segment, with `(x, z)` the line's point at the height `y(s)`.
fn lathe_steep_poly(ray: &LatheRay, seg: &LatheSegment) -> [f32; 7] {
    let lc = (seg.y - Vec4::new(ray.p.y, 0.0, 0.0, 0.0)) / ray.u.y;
    let xc = Vec4::new(ray.p.x, 0.0, 0.0, 0.0) + ray.u.x * lc;
    let zc = Vec4::new(ray.p.z, 0.0, 0.0, 0.0) + ray.u.z * lc;
    let rr = lathe_product(seg.r, seg.r);
    let xx = lathe_product(xc, xc);
    let zz = lathe_product(zc, zc);
    let mut q = [0.0; 7];
    for i in 0..7 {
        q[i] = xx[i] + zz[i] - rr[i];
    }
    q
}

/// The crossings of a steep ray with the segment, from the critical points
/// `crit` of its `Q` ([`lathe_steep_poly`]).
fn lathe_cross_steep(
    hits: &mut HitList,
    behind: &mut u32,
    ray: &LatheRay,
    seg: &LatheSegment,
    crit: &PolyRoots,
    part: u32,
) {
    // Refine a root on each piece whose ends differ in sign, Q evaluated from
    // the cubics r, x and z rather than from its expanded coefficients (whose
    // terms are of the shape's size where Q is of the size of r^2, near the
    // axis), and at the ends from the stored knots (shared with the neighbours)
    let mut s_prev = 0.0;
    let mut f_prev = lathe_steep_side(ray, seg.knots.x, seg.knots.y);
    for j in 0..=crit.count {
        let mut s_next = 1.0;
        let mut f_next = lathe_steep_side(ray, seg.knots.z, seg.knots.w);
        if j < crit.count {
            s_next = crit.t[j as usize];
            // Leave a critical point at an end to the knot there
            if !lathe_interior(s_next) {
                continue;
            }
            f_next = lathe_eval(s_next, 0.0, ray, seg).x;
        }
        if (f_prev < 0.0) != (f_next < 0.0) {
            let (s_neg, s_pos) = if f_prev < 0.0 { (s_prev, s_next) } else { (s_next, s_prev) };
            let s = lathe_refine(s_neg, s_pos, 0.0, ray, seg);
            let y = lathe_cubic(seg.y, s).x;
            lathe_add_crossing(hits, behind, ray, (y - ray.p.y) / ray.u.y, part);
        }
        s_prev = s_next;
        f_prev = f_next;
    }
}

/// A flat ray's branch functions `(g+, g-)` at the profile point `(r, y)`;
/// on the axis side of `rho_min`, and at a computed root of `r - rho_min`
/// (`edge`), the square root is taken as 0, so that `g+ = g-` there.
fn lathe_branches(ray: &LatheRay, r: f32, y: f32, edge: bool) -> Vec2 {
    let mut root = 0.0;
    if !edge {
        root = ((r - ray.rho_min) * (r + ray.rho_min)).max(0.0).sqrt();
    }
    let w = ray.k * root;
    let h = y - ray.y0;
    Vec2::new(h - w, h + w)
}

/// Inserts a flat ray's crossings with one segment (part `part`, splines
/// of degree `degree`): the roots of `g+` and of `g-`.
/// The coefficients of a flat ray's `P(s) = (y(s) - y0)^2 - k^2 (r(s)^2 -
/// rho_min^2)` on the segment: the product of its branch functions.
fn lathe_flat_poly(ray: &LatheRay, seg: &LatheSegment) -> [f32; 7] {
    let yc = seg.y - Vec4::new(ray.y0, 0.0, 0.0, 0.0);
    let yy = lathe_product(yc, yc);
    let rr = lathe_product(seg.r, seg.r);
    let k2 = ray.k * ray.k;
    let mut p = [0.0; 7];
    for i in 0..7 {
        p[i] = yy[i] - k2 * rr[i];
    }
    p[0] += k2 * ray.rho_min * ray.rho_min;
    p
}

/// The crossings of a flat ray with the segment of degree `degree`, from
/// the critical points `crit` of its `P` ([`lathe_flat_poly`]).
fn lathe_cross_flat(
    hits: &mut HitList,
    behind: &mut u32,
    ray: &LatheRay,
    seg: &LatheSegment,
    degree: u32,
    crit: &PolyRoots,
    part: u32,
) {
    // Split [0, 1] further where r(s) passes rho_min
    let edge_c = [seg.r.x - ray.rho_min, seg.r.y, seg.r.z, seg.r.w, 0.0, 0.0, 0.0];
    let edge = poly_roots(&edge_c, degree, 0.0, 1.0, LATHE_SPLIT_TOL);
    // Walk the pieces in order, merging the two lists of split points
    let mut ic = 0;
    let mut ie = 0;
    let mut s_prev = 0.0;
    let mut g_prev = lathe_branches(ray, seg.knots.x, seg.knots.y, false);
    for _ in 0..=(crit.count + edge.count) {
        let mut s_next = 1.0;
        let mut g_next = lathe_branches(ray, seg.knots.z, seg.knots.w, false);
        let c = if ic < crit.count { crit.t[ic as usize] } else { 2.0 };
        let e = if ie < edge.count { edge.t[ie as usize] } else { 2.0 };
        if c <= e && c < 2.0 {
            s_next = c;
            ic += 1;
            // Leave a critical point at an end to the knot there
            if !lathe_interior(c) {
                continue;
            }
            g_next = lathe_branches(ray, lathe_cubic(seg.r, c).x, lathe_cubic(seg.y, c).x, false);
        } else if e < 2.0 {
            s_next = e;
            ie += 1;
            g_next = lathe_branches(ray, lathe_cubic(seg.r, e).x, lathe_cubic(seg.y, e).x, true);
        }
        // Skip a piece nearer the axis than the line comes (it holds no
        // crossing) when its ends agree on the side of the meridian curve
        // (the branches' signs differ at both or at neither), so the
        // branches' sign changes it drops are even in number
        let near_axis = lathe_cubic(seg.r, 0.5 * (s_prev + s_next)).x <= ray.rho_min;
        let same_side = ((g_prev.x < 0.0) != (g_prev.y < 0.0)) == ((g_next.x < 0.0) != (g_next.y < 0.0));
        if !(near_axis && same_side) {
            // Refine a root of each branch whose sign differs at the piece's ends
            for branch in 0..2 {
                let sign = if branch == 0 { 1.0 } else { -1.0 };
                let (f_a, f_b) = if branch == 0 { (g_prev.x, g_next.x) } else { (g_prev.y, g_next.y) };
                if (f_a < 0.0) != (f_b < 0.0) {
                    let (s_neg, s_pos) = if f_a < 0.0 { (s_prev, s_next) } else { (s_next, s_prev) };
                    let s = lathe_refine(s_neg, s_pos, sign, ray, seg);
                    lathe_add_crossing(hits, behind, ray, lathe_flat_l(ray, seg, s, sign), part);
                }
            }
        }
        s_prev = s_next;
        g_prev = g_next;
    }
}

/// The value and slope at `s` of the function whose root [`lathe_refine`]
/// seeks on the segment: a steep ray's `Q` (`branch` = 0), from the cubics
/// `r`, `x` and `z`, or a flat ray's branch function `g+` (`branch` = 1) or
/// `g-` (`branch` = -1).
fn lathe_eval(s: f32, branch: f32, ray: &LatheRay, seg: &LatheSegment) -> Vec2 {
    let r = lathe_cubic(seg.r, s);
    let y = lathe_cubic(seg.y, s);
    if branch == 0.0 {
        // Q as at the knots, and its slope through l'(s) = y'(s) / u.y
        let l = (y.x - ray.p.y) / ray.u.y;
        let x = ray.p.x + l * ray.u.x;
        let z = ray.p.z + l * ray.u.z;
        let slope = 2.0 * ((x * ray.u.x + z * ray.u.z) * (y.y / ray.u.y) - r.x * r.y);
        return Vec2::new(lathe_steep_side(ray, r.x, y.x), slope);
    }
    let root = ((r.x - ray.rho_min) * (r.x + ray.rho_min)).max(0.0).sqrt();
    let g = (y.x - ray.y0) - branch * ray.k * root;
    let slope = y.y - branch * ray.k * r.x * r.y / root.max(LATHE_TINY);
    Vec2::new(g, slope)
}

/// The root of [`lathe_eval`]'s function `branch` in the bracket (`s_neg`,
/// `s_pos`), where it is negative at `s_neg` and not at `s_pos`, by
/// safeguarded Newton: a Newton step is taken when it lands inside the
/// bracket and the last step halved it, else the bracket is bisected; a
/// Newton step shorter than half the tolerance is stretched to it, so that
/// the next value lands past the root and closes the bracket. The solve
/// ends only once the bracket is narrower than `LATHE_ROOT_TOL` (or an
/// exact root is met): near `r = rho_min` a branch's slope is unbounded, so
/// a short Newton step there says nothing of how close the root is.
fn lathe_refine(s_neg: f32, s_pos: f32, branch: f32, ray: &LatheRay, seg: &LatheSegment) -> f32 {
    let mut lo = s_neg;
    let mut hi = s_pos;
    let mut s = 0.5 * (lo + hi);
    let mut width_old = (hi - lo).abs();
    for _ in 0..LATHE_MAX_STEPS {
        let f = lathe_eval(s, branch, ray, seg);
        // Keep the root bracketed
        if f.x == 0.0 {
            lo = s;
            hi = s;
        } else if f.x < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        let width = (hi - lo).abs();
        if width <= LATHE_ROOT_TOL {
            break;
        }
        // Take the Newton step if it lands inside the bracket and the last step halved it, else bisect
        let mut next = s - f.x / f.y;
        // (a step over a zero slope, infinite or NaN, is not inside)
        let inside = (next - lo) * (next - hi) < 0.0;
        if !inside || width > 0.5 * width_old {
            next = 0.5 * (lo + hi);
        } else if (next - s).abs() < 0.5 * LATHE_ROOT_TOL {
            // Stretch a short step so the next value lands past the root
            next = s + (0.5 * LATHE_ROOT_TOL).copysign(next - s);
            if (next - lo) * (next - hi) >= 0.0 {
                next = 0.5 * (lo + hi);
            }
        }
        width_old = width;
        s = next;
    }
    0.5 * (lo + hi)
}

/// The line's parameter, from the centre, of a flat ray's crossing at `s`
/// on branch `sign`: along the line from its closest approach to the axis,
/// `l0 ± sqrt(r^2 - rho_min^2) / sqrt(a)`, or from the height, `(y - p.y) /
/// u.y`; whichever an error in `s` moves least (the first fails where `r`
/// nears `rho_min`, the second as `u.y` goes to 0).
fn lathe_flat_l(ray: &LatheRay, seg: &LatheSegment, s: f32, sign: f32) -> f32 {
    let r = lathe_cubic(seg.r, s);
    let y = lathe_cubic(seg.y, s);
    let root = ((r.x - ray.rho_min) * (r.x + ray.rho_min)).max(0.0).sqrt();
    // Compare |d l / d s| of the two, |r r'| / (root sqrt(a)) and |y'| / |u.y|, without dividing
    if (r.x * r.y).abs() * ray.u.y.abs() <= y.y.abs() * root * ray.sqrt_a {
        return ray.l0 + sign * root / ray.sqrt_a;
    }
    (y.x - ray.p.y) / ray.u.y
}

/// Counts a crossing at the line's parameter `l` (from the centre) behind
/// the origin, or inserts it ahead, tagged with part `part` (the kind is
/// added once all are known).
fn lathe_add_crossing(hits: &mut HitList, behind: &mut u32, ray: &LatheRay, l: f32, part: u32) {
    let t = ray.t_c + l / ray.len;
    if t <= 0.0 {
        *behind += 1;
    } else {
        hits.insert(t, hit_tag(part, 0));
    }
}

/// The coefficients of the product of two cubics (increasing powers).
fn lathe_product(a: Vec4, b: Vec4) -> [f32; 7] {
    let a = a.to_array();
    let b = b.to_array();
    let mut c = [0.0; 7];
    for i in 0..4 {
        for j in 0..4 {
            c[i + j] += a[i] * b[j];
        }
    }
    c
}

/// The coefficients of the derivative of a polynomial of degree at most 6.
fn lathe_derivative(c: [f32; 7]) -> [f32; 7] {
    let mut d = [0.0; 7];
    for i in 0..6 {
        d[i] = (i + 1) as f32 * c[i + 1];
    }
    d
}

/// The value and derivative at `s` of the cubic `c0 + c1 s + c2 s^2 + c3
/// s^3`, by Horner's rule.
fn lathe_cubic(c: Vec4, s: f32) -> Vec2 {
    Vec2::new(((c.w * s + c.z) * s + c.y) * s + c.x, (3.0 * c.w * s + 2.0 * c.z) * s + c.y)
}

/// The parameter of the point of segment `seg` (of degree `degree`)
/// nearest `(rho, y)` of the profile's plane.
fn lathe_nearest(seg: &LatheSegment, degree: u32, rho: f32, y: f32) -> f32 {
    // An end, or a root of the derivative of the squared distance,
    // ((r - rho) r' + (y_s - y) y_s')
    let rc = seg.r - Vec4::new(rho, 0.0, 0.0, 0.0);
    let yc = seg.y - Vec4::new(y, 0.0, 0.0, 0.0);
    let dr = Vec4::new(seg.r.y, 2.0 * seg.r.z, 3.0 * seg.r.w, 0.0);
    let dy = Vec4::new(seg.y.y, 2.0 * seg.y.z, 3.0 * seg.y.w, 0.0);
    let fr = lathe_product(rc, dr);
    let fy = lathe_product(yc, dy);
    let mut f = [0.0; 7];
    for i in 0..7 {
        f[i] = fr[i] + fy[i];
    }
    let roots = poly_roots(&f, 2 * degree - 1, 0.0, 1.0, LATHE_ROOT_TOL);
    let mut best = 0.0;
    let mut best_d2 = T_FAR;
    for j in 0..roots.count + 2 {
        let mut s = 0.0;
        if j == 1 {
            s = 1.0;
        } else if j > 1 {
            s = roots.t[(j - 2) as usize];
        }
        let dr = lathe_cubic(seg.r, s).x - rho;
        let dh = lathe_cubic(seg.y, s).x - y;
        let d2 = dr * dr + dh * dh;
        if d2 < best_d2 {
            best = s;
            best_d2 = d2;
        }
    }
    best
}

/// The surface coordinates of a hit at `p` on segment `part`: u the
/// longitude about +y, v the profile's parameter from 0 at its first point
/// to 1 at its last, each of the `params.x` segments an equal share.
pub fn lathe_uv(p: Vec3, part: u32, params: Vec4, data: &[Vec4]) -> Vec2 {
    let seg = lathe_segment(data, part);
    #[expect(clippy::cast_possible_truncation, reason = "the degree is 1, 2 or 3")]
    let degree = params.y as u32;
    let rho = (p.x * p.x + p.z * p.z).sqrt();
    let s = lathe_nearest(&seg, degree, rho, p.y);
    Vec2::new(longitude(p), (part as f32 + s) / params.x)
}

/// The hit point projected onto the lathe and the outward normal there, for
/// a hit on segment `part` (see the module doc).
pub fn lathe_surface(p: Vec3, part: u32, params: Vec4, data: &[Vec4]) -> ShapeSurface {
    let seg = lathe_segment(data, part);
    #[expect(clippy::cast_possible_truncation, reason = "the degree is 1, 2 or 3")]
    let degree = params.y as u32;
    let rho = (p.x * p.x + p.z * p.z).sqrt();
    let best = lathe_nearest(&seg, degree, rho, p.y);
    // Take the tangent there, just inside the segment where it vanishes exactly
    let r = lathe_cubic(seg.r, best);
    let y = lathe_cubic(seg.y, best);
    let mut tangent = Vec2::new(r.y, y.y);
    if tangent.x == 0.0 && tangent.y == 0.0 {
        let inside = if best < 0.5 { best + LATHE_SPLIT_TOL } else { best - LATHE_SPLIT_TOL };
        tangent = Vec2::new(lathe_cubic(seg.r, inside).y, lathe_cubic(seg.y, inside).y);
    }
    // Turn it outward and rotate it to the hit's azimuth (on the axis, any azimuth)
    let side = if params.z == 0.0 { 1.0 } else { params.z };
    let mut azimuth = Vec2::ZERO;
    if rho > 0.0 {
        azimuth = Vec2::new(p.x / rho, p.z / rho);
    }
    let n = side * Vec3::new(tangent.y * azimuth.x, -tangent.x, tangent.y * azimuth.y);
    ShapeSurface { p: Vec3::new(r.x * azimuth.x, y.x, r.x * azimuth.y), n }
}

/// The lathe as the scene file and the registry know it: its keys and how
/// they parse (the splines, in f64), its records, bounds and CSG capacity,
/// the calls of its twins.
pub mod def {
    use glam::{DMat4, DVec2, DVec3, Vec3, Vec4};

    use super::{intersect_lathe, lathe_surface, lathe_uv, LATHE_BOUND_MARGIN};
    use crate::error::SceneError;
    use crate::math::{cubic_range, round_down, round_up, Aabb};
    use crate::shapes::{data_of, Shape, ShapeArgs, ShapeDef, FLAG_OPEN, SHAPE_LATHE};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "lathe",
        keys: &["spline", "points"],
        parse,
        solid: true,
        bounds: |s| Some(bounds(s)),
        // Up to 2 k crossings per segment, of which the first four are kept
        csg_intervals: |s| if s.is_closed() { 2 } else { 1 },
        intersect: |prim, data, o, d| intersect_lathe(o, d, prim.params, data_of(prim, data)),
        surface: |prim, data, p, part| lathe_surface(p, part, prim.params, data_of(prim, data)),
        shading_normal: None,
        uv: |prim, data, p, part| lathe_uv(p, part, prim.params, data_of(prim, data)),
        wgsl_file: "shapes/lathe.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/lathe.wgsl"),
        wgsl_intersect: "intersect_lathe(o, d, params, data_offset)",
        wgsl_surface: "lathe_surface(p, part, params, data_offset)",
        wgsl_shading_normal: None,
        wgsl_uv: "lathe_uv(p, part, params, data_offset)",
    };

    /// The most segments a lathe may have (a segment is a part of the hit
    /// tag, and its count is stored as an f32).
    pub const MAX_SEGMENTS: usize = 1 << 20;

    /// How far the stored bounds are widened beyond the f64 curve, as a
    /// fraction of the bound radius: 2^-20, above the f32 rounding of the
    /// coefficients (a few 1e-8 of the size), so the box holds the curve the
    /// f32 routines evaluate.
    pub const BOUNDS_WIDENING: f64 = 1.0 / 1_048_576.0;

    /// The smallest enclosed area of a closed profile, as a fraction of the
    /// square of its extent: below it the profile is flat (it runs out and
    /// back along itself) and has no inside.
    pub const MIN_AREA: f64 = 1e-10;

    /// A curve below the axis by less than this fraction of the extent is
    /// rounding (a curve that touches the axis), not an error.
    pub const AXIS_TOLERANCE: f64 = 1e-9;

    /// The spline kinds, as the scene file names them.
    pub const SPLINE_NAMES: [&str; 4] = ["linear", "quadratic", "cubic", "bezier"];

    /// How the points make the segments (see the module doc).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Spline {
        /// One straight segment between consecutive points.
        Linear,
        /// POV-Ray's quadratic spline, the first point a control point.
        Quadratic,
        /// Catmull-Rom, the first and last points control points.
        Cubic,
        /// Cubic Bezier segments, four points each.
        Bezier,
    }

    impl Spline {
        /// The spline named `SPLINE_NAMES[i]`.
        pub fn from_index(i: usize) -> Spline {
            [Spline::Linear, Spline::Quadratic, Spline::Cubic, Spline::Bezier][i.min(3)]
        }

        /// Its name in the scene file.
        pub fn name(self) -> &'static str {
            SPLINE_NAMES[self as usize]
        }

        /// The degree of its segments.
        pub fn degree(self) -> u32 {
            match self {
                Spline::Linear => 1,
                Spline::Quadratic => 2,
                Spline::Cubic | Spline::Bezier => 3,
            }
        }

        /// The fewest points it takes.
        pub fn min_points(self) -> usize {
            match self {
                Spline::Linear => 2,
                Spline::Quadratic => 3,
                Spline::Cubic | Spline::Bezier => 4,
            }
        }

        /// Whether point `i` of `n` lies on the curve (else it is a control point).
        pub fn on_curve(self, i: usize, n: usize) -> bool {
            match self {
                Spline::Linear => true,
                Spline::Quadratic => i > 0,
                Spline::Cubic => i > 0 && i + 1 < n,
                Spline::Bezier => i % 4 == 0 || i % 4 == 3,
            }
        }
    }

    /// One segment in f64: power-basis coefficients of `r(s)` and `y(s)`
    /// (increasing powers), and its two knots as written.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Segment {
        /// The coefficients of `r(s)`.
        pub r: [f64; 4],
        /// The coefficients of `y(s)`.
        pub y: [f64; 4],
        /// The point at `s = 0`, `(r, y)`.
        pub start: DVec2,
        /// The point at `s = 1`.
        pub end: DVec2,
        /// The index of its first point in the list.
        pub first_point: usize,
    }

    /// The value of the cubic `c` at `s`.
    pub fn cubic(c: &[f64; 4], s: f64) -> f64 {
        ((c[3] * s + c[2]) * s + c[1]) * s + c[0]
    }

    /// The derivative of the cubic `c` at `s`.
    pub fn cubic_slope(c: &[f64; 4], s: f64) -> f64 {
        (3.0 * c[3] * s + 2.0 * c[2]) * s + c[1]
    }

    /// The segments the points make (the count must suit the spline).
    pub fn segments(spline: Spline, points: &[DVec2]) -> Vec<Segment> {
        let n = points.len();
        let count = match spline {
            Spline::Linear => n - 1,
            Spline::Quadratic => n - 2,
            Spline::Cubic => n - 3,
            Spline::Bezier => n / 4,
        };
        (0..count)
            .map(|i| {
                let at = |k: usize| points[k];
                // The power-basis coefficients c0..c3 (POV-Ray's D, C, B, A)
                let (first, c, start, end) = match spline {
                    Spline::Linear => (i, [at(i), at(i + 1) - at(i), DVec2::ZERO, DVec2::ZERO], at(i), at(i + 1)),
                    Spline::Quadratic => {
                        let (p0, p1, p2) = (at(i), at(i + 1), at(i + 2));
                        (i, [p1, 0.5 * (p2 - p0), 0.5 * p0 - p1 + 0.5 * p2, DVec2::ZERO], p1, p2)
                    }
                    Spline::Cubic => {
                        let (p0, p1, p2, p3) = (at(i), at(i + 1), at(i + 2), at(i + 3));
                        let c2 = p0 - 2.5 * p1 + 2.0 * p2 - 0.5 * p3;
                        let c3 = -0.5 * p0 + 1.5 * p1 - 1.5 * p2 + 0.5 * p3;
                        (i, [p1, 0.5 * (p2 - p0), c2, c3], p1, p2)
                    }
                    Spline::Bezier => {
                        let (b0, b1, b2, b3) = (at(4 * i), at(4 * i + 1), at(4 * i + 2), at(4 * i + 3));
                        let c3 = b3 - 3.0 * b2 + 3.0 * b1 - b0;
                        (4 * i, [b0, 3.0 * (b1 - b0), 3.0 * b2 - 6.0 * b1 + 3.0 * b0, c3], b0, b3)
                    }
                };
                Segment {
                    r: [c[0].x, c[1].x, c[2].x, c[3].x],
                    y: [c[0].y, c[1].y, c[2].y, c[3].y],
                    start,
                    end,
                    first_point: first,
                }
            })
            .collect()
    }

    /// A lathe's profile, checked and laid out in f64.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Profile {
        /// Its spline kind.
        pub spline: Spline,
        /// Its segments, in the scene's coordinates.
        pub segments: Vec<Segment>,
        /// +1 or -1 for a closed profile (the sign of `∮ r dy`), 0 for an open one.
        pub orientation: f64,
        /// The middle of its y range, which object space puts at y = 0.
        pub centre_y: f64,
    }

    /// Why points make no lathe.
    #[derive(Clone, Debug, PartialEq)]
    pub enum ProfileProblem {
        /// Too few points for the spline, or (Bezier) not a multiple of 4.
        Count,
        /// More segments than [`MAX_SEGMENTS`].
        TooMany,
        /// Point `index` is not finite.
        NotFinite {
            /// The point.
            index: usize,
        },
        /// Point `index`, on the curve, has a negative radius.
        NegativeRadius {
            /// The point.
            index: usize,
        },
        /// The segment starting at point `first` swings below the axis, to `radius`.
        BelowAxis {
            /// The segment's first point.
            first: usize,
            /// Its least radius.
            radius: f64,
        },
        /// Every point of the curve is on the axis.
        OnAxis,
        /// The profile is closed but encloses no area.
        NoArea,
    }

    /// Checks the points and makes the profile's segments (see the module
    /// doc for the rules).
    pub fn profile(spline: Spline, points: &[DVec2]) -> Result<Profile, ProfileProblem> {
        let n = points.len();
        if n < spline.min_points() || (spline == Spline::Bezier && n % 4 != 0) {
            return Err(ProfileProblem::Count);
        }
        if let Some(index) = points.iter().position(|p| !p.is_finite()) {
            return Err(ProfileProblem::NotFinite { index });
        }
        if let Some(index) = (0..n).find(|&i| spline.on_curve(i, n) && points[i].x < 0.0) {
            return Err(ProfileProblem::NegativeRadius { index });
        }
        let segments = segments(spline, points);
        if segments.len() > MAX_SEGMENTS {
            return Err(ProfileProblem::TooMany);
        }
        // The extent of the curve, its y range and its radii
        let ranges: Vec<((f64, f64), (f64, f64))> =
            segments.iter().map(|s| (cubic_range(s.r, 1.0), cubic_range(s.y, 1.0))).collect();
        let r_max = ranges.iter().map(|(r, _)| r.1).fold(0.0, f64::max);
        let y_lo = ranges.iter().map(|(_, y)| y.0).fold(f64::INFINITY, f64::min);
        let y_hi = ranges.iter().map(|(_, y)| y.1).fold(f64::NEG_INFINITY, f64::max);
        let extent = DVec2::new(r_max, y_hi - y_lo).length();
        if r_max <= 0.0 {
            return Err(ProfileProblem::OnAxis);
        }
        if let Some((s, (r, _))) = segments.iter().zip(&ranges).find(|(_, (r, _))| r.0 < -AXIS_TOLERANCE * extent) {
            return Err(ProfileProblem::BelowAxis { first: s.first_point, radius: r.0 });
        }
        // Closed when the segments join end to end and the last ends where the first starts
        let joined = segments.windows(2).all(|w| w[0].end == w[1].start);
        let closed = joined && segments[segments.len() - 1].end == segments[0].start;
        let mut orientation = 0.0;
        if closed {
            // The enclosed area, ∮ r dy = Σ ∫ r(s) y'(s) ds, exactly for the polynomials
            let mut area = 0.0;
            for s in &segments {
                for (i, ri) in s.r.iter().enumerate() {
                    for j in 1..4 {
                        area += ri * j as f64 * s.y[j] / (i + j) as f64;
                    }
                }
            }
            if area.abs() <= MIN_AREA * extent * extent {
                return Err(ProfileProblem::NoArea);
            }
            orientation = area.signum();
        }
        Ok(Profile { spline, segments, orientation, centre_y: 0.5 * (y_lo + y_hi) })
    }

    /// The lathe of the checked `profile`, in object space (its y range
    /// centred on 0).
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the record's type; the values were checked in f64")]
    pub fn shape(profile: &Profile) -> Shape {
        let cy = profile.centre_y;
        let f = |c: [f64; 4]| Vec4::new(c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32);
        // The bound radius first: the widening of the stored bounds is relative to it
        let (mut r_max, mut h) = (0.0f64, 0.0f64);
        let ranges: Vec<_> = profile.segments.iter().map(|s| (cubic_range(s.r, 1.0), cubic_range(s.y, 1.0))).collect();
        for ((_, r1), (y0, y1)) in ranges.iter().map(|(r, y)| (*r, *y)) {
            r_max = r_max.max(r1);
            h = h.max((y0 - cy).abs()).max((y1 - cy).abs());
        }
        let widen = BOUNDS_WIDENING * (r_max * r_max + h * h).sqrt();
        let mut data = Vec::new();
        for (s, (r, y)) in profile.segments.iter().zip(&ranges) {
            let mut yc = s.y;
            yc[0] -= cy;
            data.push(f(s.r));
            data.push(f(yc));
            data.push(Vec4::new(s.start.x as f32, (s.start.y - cy) as f32, s.end.x as f32, (s.end.y - cy) as f32));
            data.push(Vec4::new(round_down(y.0 - cy - widen), round_up(y.1 - cy + widen), round_up(r.1 + widen), 0.0));
        }
        // The bounding sphere holds every segment's box, with a margin
        let (mut r_box, mut h_box) = (0.0f64, 0.0f64);
        for b in data.iter().skip(3).step_by(4) {
            r_box = r_box.max(b.z as f64);
            h_box = h_box.max((b.x as f64).abs()).max((b.y as f64).abs());
        }
        let bound = round_up((r_box * r_box + h_box * h_box).sqrt() * (1.0 + LATHE_BOUND_MARGIN as f64));
        let open = profile.orientation == 0.0;
        let params =
            Vec4::new(profile.segments.len() as f32, profile.spline.degree() as f32, profile.orientation as f32, bound);
        Shape { kind: SHAPE_LATHE, flags: if open { FLAG_OPEN } else { 0 }, params, data }
    }

    /// The union of the segments' boxes turned about the axis.
    fn bounds(s: &Shape) -> Aabb {
        let (mut r, mut lo, mut hi) = (0.0f32, f32::INFINITY, f32::NEG_INFINITY);
        for b in s.data.iter().skip(3).step_by(4) {
            r = r.max(b.z);
            lo = lo.min(b.x);
            hi = hi.max(b.y);
        }
        Aabb::new(Vec3::new(-r, lo, -r), Vec3::new(r, hi, r))
    }

    /// Its `spline` and `points`, checked (see the module doc), and placed
    /// back at the height of its points.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let label = a.label;
        let spline = Spline::from_index(a.choice("spline", &SPLINE_NAMES)?.map_or(0, |(i, _)| i));
        let Some((points, span)) = a.number_lists::<2>("points")? else {
            return a.err(a.span.clone(), format!("{label}: a lathe needs `points`, [[r, y], ...]"));
        };
        let points: Vec<DVec2> = points.iter().map(|&p| DVec2::from(p)).collect();
        let name = spline.name();
        let profile = match profile(spline, &points) {
            Ok(p) => p,
            Err(problem) => {
                let message = match problem {
                    ProfileProblem::Count if spline == Spline::Bezier => format!(
                        "a bezier lathe takes its points in groups of 4 (one segment each), not {}",
                        points.len()
                    ),
                    ProfileProblem::Count => {
                        format!("a {name} lathe needs at least {} points, not {}", spline.min_points(), points.len())
                    }
                    ProfileProblem::TooMany => format!("a lathe has at most {MAX_SEGMENTS} segments"),
                    ProfileProblem::NotFinite { index } => format!("points[{index}] must be finite"),
                    ProfileProblem::NegativeRadius { index } => format!(
                        "points[{index}] lies on the curve and has radius {} (its first coordinate): a lathe's \
                         radius must be 0 or more",
                        points[index].x
                    ),
                    ProfileProblem::BelowAxis { first, radius } => format!(
                        "the {name} segment from points[{first}] swings below the axis, to radius {radius:.3e}: \
                         move its control points so the curve keeps a radius of 0 or more"
                    ),
                    ProfileProblem::OnAxis => "every point of the profile is on the axis (radius 0)".to_owned(),
                    ProfileProblem::NoArea => {
                        "the profile is closed but encloses no area (it runs out and back along itself)".to_owned()
                    }
                };
                return a.err(span, format!("{label}: {message}"));
            }
        };
        Ok((shape(&profile), DMat4::from_translation(DVec3::new(0.0, profile.centre_y, 0.0))))
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::def::{profile, shape, ProfileProblem, Spline};
    use super::*;
    use crate::shapes::{tag_kind, tag_part, Shape, MAX_SHAPE_HITS};
    use crate::testing::{lathe_reference, lathe_robust, profile_segments, LatheReference, Rng};
    use glam::{DMat3, DMat4, DQuat, DVec2, DVec3};

    /// A seeded uniform number in [-1, 1).
    fn rng(seed: u32) -> impl FnMut() -> f64 {
        let mut rng = Rng(seed);
        move || rng.signed_f64()
    }

    /// The lathe of `points` (which must make one).
    fn lathe(spline: Spline, points: &[[f64; 2]]) -> Shape {
        let points: Vec<DVec2> = points.iter().map(|&p| DVec2::from(p)).collect();
        shape(&profile(spline, &points).unwrap_or_else(|e| panic!("{spline:?} {points:?}: {e:?}")))
    }

    /// Its hits.
    fn hit(s: &Shape, o: Vec3, d: Vec3) -> HitList {
        intersect_lathe(o, d, s.params, &s.data)
    }

    /// The f64 reference for the f32 ray the routine sees.
    fn reference(s: &Shape, o: Vec3, d: Vec3) -> LatheReference {
        lathe_reference(&profile_segments(&s.data), s.is_closed(), o.as_dvec3(), d.as_dvec3())
    }

    /// Whether the ray is farther than `margin` bound radii from a change of topology.
    fn robust(s: &Shape, o: Vec3, d: Vec3, re: &LatheReference, margin: f64) -> bool {
        let m = margin * s.params.w as f64;
        lathe_robust(&profile_segments(&s.data), s.is_closed(), o.as_dvec3(), d.as_dvec3(), re, m)
    }

    /// Points on the loop through `q` (each wrapped round), as a closed
    /// Catmull-Rom spline takes them: the last point before the first, and
    /// the first two after the last.
    fn closed_cubic(q: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let m = q.len();
        std::iter::once(q[m - 1]).chain(q.iter().copied()).chain([q[0], q[1]]).collect()
    }

    /// A circle of `m` points about `(r, y)`, radius `a`, as a closed
    /// quadratic spline takes them (the first a control point, the second
    /// repeated at the end: the angle wrapped, so that it is the same point
    /// exactly and the profile closes).
    fn closed_quadratic_circle(centre: [f64; 2], a: f64, m: usize) -> Vec<[f64; 2]> {
        (0..=m + 1)
            .map(|k| {
                let th = std::f64::consts::TAU * ((k + m - 1) % m) as f64 / m as f64;
                [centre[0] + a * th.cos(), centre[1] + a * th.sin()]
            })
            .collect()
    }

    /// The profiles the tests turn: each spline kind, open and closed, with
    /// joints, an axis segment, concavities and a bulge between points.
    fn profiles() -> Vec<(&'static str, Shape)> {
        let q = |p: &[[f64; 2]]| p.to_vec();
        vec![
            ("linear cup", lathe(Spline::Linear, &q(&[[0.0, 0.0], [1.0, 0.0], [1.3, 1.5], [1.2, 1.55], [0.9, 0.2]]))),
            (
                "linear top",
                lathe(Spline::Linear, &q(&[[0.0, -1.0], [1.0, 0.0], [0.3, 0.5], [0.6, 1.0], [0.0, 1.2], [0.0, -1.0]])),
            ),
            ("quadratic ring", lathe(Spline::Quadratic, &closed_quadratic_circle([1.2, 0.3], 0.5, 8))),
            (
                "cubic vase",
                lathe(
                    Spline::Cubic,
                    &q(&[[0.0, -0.2], [0.0, 0.0], [0.6, 0.1], [0.8, 0.6], [0.35, 1.1], [0.45, 1.5], [0.6, 1.7]]),
                ),
            ),
            (
                "cubic bead",
                lathe(Spline::Cubic, &closed_cubic(&[[0.4, 0.0], [1.0, -0.3], [1.4, 0.4], [0.9, 0.6], [0.6, 1.0]])),
            ),
            (
                "bezier bulb",
                lathe(
                    Spline::Bezier,
                    &q(&[
                        [0.0, 0.0],
                        [0.6, 0.0],
                        [1.2, 0.3],
                        [0.9, 0.8],
                        [0.9, 0.8],
                        [0.6, 1.3],
                        [0.2, 1.1],
                        [0.0, 1.4],
                        [0.0, 1.4],
                        [0.0, 0.9],
                        [0.0, 0.5],
                        [0.0, 0.0],
                    ]),
                ),
            ),
        ]
    }

    /// The f64 outward normal of the reference crossing at `(segment, s)`, at the point `p`.
    fn normal_f64(s: &Shape, at: (usize, f64), p: DVec3) -> DVec3 {
        let seg = profile_segments(&s.data)[at.0];
        let tangent = seg.tangent(at.1);
        let side = if s.params.z == 0.0 { 1.0 } else { s.params.z as f64 };
        let rho = (p.x * p.x + p.z * p.z).sqrt();
        let (cx, cz) = if rho > 0.0 { (p.x / rho, p.z / rho) } else { (0.0, 0.0) };
        side * DVec3::new(tangent.y * cx, -tangent.x, tangent.y * cz)
    }

    #[test]
    fn a_cylinder_profile_crosses_where_the_closed_forms_say() {
        // The solid cylinder r <= 1, 0 <= y <= 2, with its axis segment: centred, y in [-1, 1]
        let s = lathe(Spline::Linear, &[[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [0.0, 2.0], [0.0, 0.0]]);
        assert!(s.is_closed() && s.params.z == 1.0);
        let kinds = |h: &HitList| (0..h.count as usize).map(|i| tag_kind(h.tag[i])).collect::<Vec<_>>();
        let close = |h: &HitList, t: &[f32]| {
            h.count as usize == t.len() && t.iter().zip(h.t).all(|(a, b)| (a - b).abs() < 1e-5)
        };
        // Across, through the axis, horizontally: the wall twice, nothing at the axis
        for o in [Vec3::new(-3.0, 0.3, 0.0), Vec3::new(-3.0, -0.9, 0.0), Vec3::new(-3.0, 0.0, 0.0)] {
            let h = hit(&s, o, Vec3::X);
            assert!(close(&h, &[2.0, 4.0]), "{o}: {h:?}");
            assert_eq!(kinds(&h), [HIT_ENTER, HIT_LEAVE]);
        }
        // Down, off the axis and exactly along it (the poles of the caps)
        for x in [0.5, 0.0, -0.999] {
            let h = hit(&s, Vec3::new(x, 3.0, 0.0), -Vec3::Y);
            assert!(close(&h, &[2.0, 4.0]), "x {x}: {h:?}");
            assert_eq!(kinds(&h), [HIT_ENTER, HIT_LEAVE]);
            assert_eq!((tag_part(h.tag[0]), tag_part(h.tag[1])), (2, 0), "top cap, then bottom");
            let top = lathe_surface(Vec3::new(x, 3.0, 0.0) - 2.0 * Vec3::Y, 2, s.params, &s.data);
            assert!((top.n.normalize() - Vec3::Y).length() < 1e-6 && (top.p.y - 1.0).abs() < 1e-6, "{top:?}");
        }
        // From inside: one leave; the side's normal points out
        let h = hit(&s, Vec3::new(0.2, 0.1, 0.3), Vec3::new(-1.0, 0.0, -0.2));
        assert_eq!((h.count, tag_kind(h.tag[0]), tag_part(h.tag[0])), (1, HIT_LEAVE, 1), "{h:?}");
        let p = Vec3::new(0.2, 0.1, 0.3) + h.t[0] * Vec3::new(-1.0, 0.0, -0.2);
        let side = lathe_surface(p, 1, s.params, &s.data);
        assert!(side.n.normalize().dot(Vec3::new(p.x, 0.0, p.z).normalize()) > 1.0 - 1e-6, "{side:?}");
        assert!((side.p.x.hypot(side.p.z) - 1.0).abs() < 1e-6);
        // Misses: beside, above, behind, and a zero direction
        assert_eq!(hit(&s, Vec3::new(-3.0, 1.01, 0.0), Vec3::X).count, 0);
        assert_eq!(hit(&s, Vec3::new(-3.0, 0.0, 1.001), Vec3::X).count, 0);
        assert_eq!(hit(&s, Vec3::new(3.0, 0.0, 0.0), Vec3::X).count, 0);
        assert_eq!(hit(&s, Vec3::new(-3.0, 0.0, 0.0), Vec3::ZERO).count, 0);
        // The placement puts it back at 0 <= y <= 2
        let b = s.bounds().unwrap();
        assert!((b.min - Vec3::new(-1.0, -1.0, -1.0)).abs().max_element() < 1e-5, "{b:?}");
        assert!((b.max - Vec3::new(1.0, 1.0, 1.0)).abs().max_element() < 1e-5, "{b:?}");
    }

    #[test]
    fn the_splines_are_povrays() {
        let at = |spline, points: &[[f64; 2]], i: usize, s: f64| {
            let p: Vec<DVec2> = points.iter().map(|&p| DVec2::from(p)).collect();
            let seg = def::segments(spline, &p)[i];
            DVec2::new(def::cubic(&seg.r, s), def::cubic(&seg.y, s))
        };
        let pts = [[0.1, 0.0], [0.5, 0.2], [0.9, 1.0], [0.4, 1.5], [0.2, 2.5]];
        // Linear: the chords
        assert_eq!(at(Spline::Linear, &pts, 1, 0.25), DVec2::new(0.6, 0.4));
        // Quadratic: from P1 to P2, the start tangent (P2 - P0) / 2
        let p = |i: usize| DVec2::from(pts[i]);
        assert!((at(Spline::Quadratic, &pts, 0, 0.0) - p(1)).length() < 1e-15);
        assert!((at(Spline::Quadratic, &pts, 0, 1.0) - p(2)).length() < 1e-15);
        let mid = p(1) + 0.5 * (p(2) - p(0)) / 2.0 + 0.25 * (p(0) - 2.0 * p(1) + p(2)) / 2.0;
        assert!((at(Spline::Quadratic, &pts, 0, 0.5) - mid).length() < 1e-15);
        // Cubic: Catmull-Rom from P1 to P2: the midpoint is (-P0 + 9 P1 + 9 P2 - P3) / 16
        let mid = (-p(0) + 9.0 * p(1) + 9.0 * p(2) - p(3)) / 16.0;
        assert!((at(Spline::Cubic, &pts, 0, 0.5) - mid).length() < 1e-15);
        assert!((at(Spline::Cubic, &pts, 1, 0.0) - p(2)).length() < 1e-15);
        assert!((at(Spline::Cubic, &pts, 1, 1.0) - p(3)).length() < 1e-15);
        // Bezier: the midpoint is (b0 + 3 b1 + 3 b2 + b3) / 8
        let mid = (p(0) + 3.0 * p(1) + 3.0 * p(2) + p(3)) / 8.0;
        assert!((at(Spline::Bezier, &pts[..4], 0, 0.5) - mid).length() < 1e-15);
    }

    #[test]
    fn checks_the_points_and_finds_the_true_bounds() {
        let prof = |spline, points: &[[f64; 2]]| {
            let p: Vec<DVec2> = points.iter().map(|&p| DVec2::from(p)).collect();
            profile(spline, &p)
        };
        assert_eq!(prof(Spline::Linear, &[[0.0, 0.0]]).unwrap_err(), ProfileProblem::Count);
        assert_eq!(prof(Spline::Quadratic, &[[0.0, 0.0], [1.0, 1.0]]).unwrap_err(), ProfileProblem::Count);
        assert_eq!(prof(Spline::Bezier, &[[0.0, 0.0]; 6]).unwrap_err(), ProfileProblem::Count);
        assert_eq!(
            prof(Spline::Linear, &[[0.0, 0.0], [-1.0, 1.0]]).unwrap_err(),
            ProfileProblem::NegativeRadius { index: 1 }
        );
        // A control point may be below the axis, if the curve is not
        assert!(prof(Spline::Cubic, &[[-1.0, 0.0], [0.5, 0.0], [0.5, 1.0], [0.5, 2.0]]).is_ok());
        assert!(matches!(
            prof(Spline::Bezier, &[[0.1, 0.0], [-2.0, 0.3], [-2.0, 0.6], [0.1, 1.0]]).unwrap_err(),
            ProfileProblem::BelowAxis { first: 0, radius } if radius < -1.0
        ));
        assert_eq!(prof(Spline::Linear, &[[0.0, 0.0], [0.0, 1.0]]).unwrap_err(), ProfileProblem::OnAxis);
        assert_eq!(prof(Spline::Linear, &[[0.0, 0.0], [1.0, 1.0], [0.0, 0.0]]).unwrap_err(), ProfileProblem::NoArea);
        // A Bezier bulge's widest point lies between its points: the box holds it, tightly
        let s = lathe(Spline::Bezier, &[[0.2, 0.0], [2.0, 0.5], [2.0, 1.5], [0.2, 2.0]]);
        let widest = 0.2 * 0.25 + 2.0 * 0.75;
        let b = s.bounds().unwrap();
        assert!(b.max.x as f64 >= widest && (b.max.x as f64) < widest + 1e-5, "{b:?}");
        assert!(b.min.y <= -1.0 && b.max.y >= 1.0 && b.max.y < 1.0 + 1e-5, "{b:?}");
        assert!(!s.is_closed() && s.params.z == 0.0);
        // Every point of every test profile lies in its box and its sphere
        for (name, s) in profiles() {
            let b = s.bounds().unwrap();
            for seg in profile_segments(&s.data) {
                for k in 0..=256 {
                    let p = seg.at(k as f64 / 256.0);
                    assert!(p.x <= b.max.x as f64 && p.y >= b.min.y as f64 && p.y <= b.max.y as f64, "{name}: {p}");
                    assert!(p.length() < s.params.w as f64, "{name}: {p}");
                }
            }
        }
    }

    /// A random ray at a lathe of bound radius `bound`: from 2 to 4 bounds
    /// away towards a point of its box; one in four exactly horizontal, one
    /// in eight exactly vertical.
    fn random_ray(next: &mut dyn FnMut() -> f64, bound: f64, k: usize) -> (Vec3, Vec3) {
        let target = DVec3::new(next(), next(), next()) * 0.8 * bound;
        let mut o = DVec3::new(next(), next(), next()).normalize() * bound * (3.0 + next());
        if k % 4 == 0 {
            o = DVec3::new(o.x, 0.0, o.z).normalize() * o.length() + DVec3::Y * target.y;
        } else if k % 8 == 1 {
            o = DVec3::new(target.x, o.y.signum() * 3.0 * bound, target.z);
        }
        (o.as_vec3(), (target - o).normalize().as_vec3())
    }

    #[test]
    fn matches_the_f64_reference_on_seeded_random_rays() {
        let mut next = rng(21);
        let (mut rays, mut compared, mut hit_rays, mut miss_rays) = (0, 0, 0, 0);
        let (mut max_t, mut max_n) = (0.0f64, 0.0f64);
        for (name, s) in profiles() {
            let bound = s.params.w as f64;
            for k in 0..4000 {
                let (o, d) = random_ray(&mut next, bound, k);
                rays += 1;
                let re = reference(&s, o, d);
                if !robust(&s, o, d, &re, 1e-4) {
                    continue;
                }
                compared += 1;
                let hits = hit(&s, o, d);
                let expected = re.t.len().min(MAX_SHAPE_HITS);
                assert_eq!(hits.count as usize, expected, "{name}: o {o} d {d}: {hits:?} vs {:?}", re.t);
                if re.t.is_empty() {
                    miss_rays += 1;
                    continue;
                }
                hit_rays += 1;
                for i in 0..expected {
                    let t_ref = re.t[i];
                    let err = (hits.t[i] as f64 - t_ref).abs() / t_ref;
                    assert!(err < 1e-4, "{name}: t {} vs {t_ref} (o {o} d {d})", hits.t[i]);
                    max_t = max_t.max(err);
                    // The normal at the f32 hit against the reference's at its own point
                    let p_ref = o.as_dvec3() + t_ref * d.as_dvec3();
                    let surf = lathe_surface(o + hits.t[i] * d, tag_part(hits.tag[i]), s.params, &s.data);
                    let n_ref = normal_f64(&s, re.at[i], p_ref).normalize();
                    let angle = surf.n.as_dvec3().normalize().dot(n_ref).clamp(-1.0, 1.0).acos();
                    assert!(angle < 1e-3, "{name}: normal off by {angle} at t {t_ref} (o {o} d {d})");
                    max_n = max_n.max(angle);
                    assert!((surf.p.as_dvec3() - p_ref).length() < 1e-4 * bound, "{name}: {} vs {p_ref}", surf.p);
                }
            }
        }
        eprintln!(
            "FIGURE lathe: max_t_rel_err={max_t:e} max_normal_err={max_n:e} rays={rays} compared={compared} \
             hits={hit_rays} misses={miss_rays}"
        );
        assert!(hit_rays > 5000 && miss_rays > 2000 && compared > rays * 9 / 10, "{hit_rays} {miss_rays} {compared}");
        assert!(max_t < 1e-4 && max_n < 1e-3);
    }

    /// A point inside a closed lathe (by the reference's parity along a random
    /// ray), at least `margin` from its surface along that ray, if the draw
    /// gives one.
    fn inside_point(s: &Shape, next: &mut dyn FnMut() -> f64) -> Option<Vec3> {
        let b = s.bounds().unwrap();
        let p = Vec3::new(next() as f32 * b.max.x, next() as f32 * b.max.y.max(-b.min.y), next() as f32 * b.max.z);
        let d = DVec3::new(next(), next(), next()).normalize().as_vec3();
        let re = reference(s, p, d);
        let margin = 1e-3 * s.params.w as f64;
        (re.t.len() % 2 == 1 && re.t[0] > margin && robust(s, p, d, &re, 1e-3)).then_some(p)
    }

    #[test]
    fn enter_and_leave_alternate_from_outside_and_from_inside() {
        let mut next = rng(5);
        let (mut outside, mut inside) = (0, 0);
        let closed: Vec<_> = profiles().into_iter().filter(|(_, s)| s.is_closed()).collect();
        // The linear top, the quadratic ring, the cubic bead and the Bezier bulb
        assert_eq!(closed.len(), 4, "a closed profile of each spline kind");
        for (name, s) in closed {
            let bound = s.params.w as f64;
            for k in 0..6000 {
                let from_inside = k % 2 == 1;
                let (o, d) = if from_inside {
                    let Some(p) = inside_point(&s, &mut next) else { continue };
                    (p, DVec3::new(next(), next(), next()).normalize().as_vec3())
                } else {
                    random_ray(&mut next, bound, k)
                };
                let re = reference(&s, o, d);
                if !robust(&s, o, d, &re, 1e-4) {
                    continue;
                }
                let hits = hit(&s, o, d);
                let first = if from_inside { HIT_LEAVE } else { HIT_ENTER };
                for i in 0..hits.count as usize {
                    let expected = if i % 2 == 0 { first } else { first ^ 1 };
                    assert_eq!(tag_kind(hits.tag[i]), expected, "{name}: o {o} d {d}: {hits:?} vs {re:?}");
                }
                // Fewer than four crossings: all of them, so an odd count from inside
                if (hits.count as usize) < MAX_SHAPE_HITS {
                    assert_eq!(hits.count % 2, u32::from(from_inside), "{name}: o {o} d {d}: {hits:?}");
                }
                if from_inside {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
        }
        eprintln!("FIGURE lathe parity: from_outside={outside} from_inside={inside}");
        assert!(inside > 3000 && outside > 8000, "inside {inside}, outside {outside}");
    }

    #[test]
    fn normals_follow_non_uniform_scale_and_rotation() {
        let mut next = rng(8);
        let (mut checked, mut max_n) = (0, 0.0f64);
        for (name, s) in profiles() {
            for _ in 0..500 {
                let world_from_object = DMat4::from_scale_rotation_translation(
                    DVec3::new(1.0 + next().abs() * 2.0, 0.3 + next().abs(), 1.5 + next()),
                    DQuat::from_axis_angle(DVec3::new(next(), next(), next()).normalize(), next() * 3.0),
                    DVec3::new(next(), next(), next()),
                );
                let object_from_world = world_from_object.inverse();
                let normal_from_object = DMat3::from_mat4(object_from_world).transpose();
                let target = world_from_object.transform_point3(DVec3::new(next(), next(), next()) * 0.7);
                let wo = DVec3::new(next(), next(), next()).normalize() * 12.0;
                let wd = (target - wo).normalize();
                let (o, d) = (
                    object_from_world.transform_point3(wo).as_vec3(),
                    object_from_world.transform_vector3(wd).as_vec3(),
                );
                let re = reference(&s, o, d);
                if re.t.is_empty() || !robust(&s, o, d, &re, 1e-4) {
                    continue;
                }
                let hits = hit(&s, o, d);
                assert!(hits.count > 0, "{name}: missed");
                let surf = lathe_surface(o + hits.t[0] * d, tag_part(hits.tag[0]), s.params, &s.data);
                let n = (normal_from_object * surf.n.as_dvec3()).normalize();
                let p_ref = o.as_dvec3() + re.t[0] * d.as_dvec3();
                let n_ref = (normal_from_object * normal_f64(&s, re.at[0], p_ref)).normalize();
                let angle = n.dot(n_ref).clamp(-1.0, 1.0).acos();
                assert!(angle < 2e-3, "{name}: normal off by {angle}");
                max_n = max_n.max(angle);
                checked += 1;
            }
        }
        eprintln!("FIGURE lathe transformed: max_normal_err={max_n:e} rays={checked}");
        assert!(checked > 1000, "only {checked} hits");
    }

    #[test]
    fn costs_about_this_much_more_than_a_sphere() {
        // A rough figure (optimised test profile, one core, rays through the bounds)
        let s = &profiles()[3].1;
        let mut next = rng(2);
        let rays: Vec<(Vec3, Vec3)> = (0..200_000).map(|k| random_ray(&mut next, s.params.w as f64, k)).collect();
        let time = |f: &dyn Fn(Vec3, Vec3) -> u32| {
            let start = std::time::Instant::now();
            let n: u32 = rays.iter().map(|&(o, d)| f(o, d)).sum();
            (start.elapsed().as_secs_f64(), n)
        };
        let scale = s.params.w;
        let (sphere, n_sphere) = time(&|o, d| crate::shapes::sphere::intersect_sphere(o / scale, d / scale).count);
        let (lathe_t, n_lathe) = time(&|o, d| hit(s, o, d).count);
        eprintln!(
            "FIGURE lathe cost: cubic vase {:.0} ns/ray, sphere {:.0} ns/ray, ratio {:.1} (rough; {} and {} crossings)",
            lathe_t / rays.len() as f64 * 1e9,
            sphere / rays.len() as f64 * 1e9,
            lathe_t / sphere,
            n_lathe,
            n_sphere
        );
    }
}
