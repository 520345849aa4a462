//! POV-Ray's surface of revolution (`sor`): a profile of points `[r, y]`
//! through which `r^2` runs as a cubic spline in `y`, revolved about +y,
//! closed by a flat cap at each end unless `FLAG_OPEN`. Parts: 0 the side,
//! 1 the base cap (at the lowest point, normal -y), 2 the top cap (normal
//! +y).
//!
//! Twin: `shaders/shapes/sor.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "sor"
//! points = [[0, -0.5], [0.5, 0], [0.8, 0.6], [0.3, 1.2], [0.45, 1.6], [0.6, 2]]  # [r, y], 4 or more
//! open = false  # optional: true leaves the ends open
//! ```
//!
//! # The spline (POV-Ray 3.7's, `source/core/shape/sor.cpp`)
//!
//! Of `n` points `P_0 .. P_(n-1)`, the surface runs from `P_1` to
//! `P_(n-2)`; the first and the last are control points that only set the
//! end slopes. Segment `j` (of `n - 3`) spans `y_(j+1) <= y <= y_(j+2)`,
//! and on it `x^2 + z^2 = P_j(y)`, the cubic Hermite interpolant of `r^2`
//! with the values `r_(j+1)^2`, `r_(j+2)^2` at its ends and the slopes of
//! `r^2` (by the chain rule, `2 r dr/dy`) taken from the neighbouring
//! points' chord: `2 r_k (r_(k+1) - r_(k-1)) / (y_(k+1) - y_(k-1))` at
//! `P_k`. Neighbouring segments share their end value and slope, so the
//! surface is smooth (C1) across the joints. This is exactly POV-Ray's
//! definition (which fits the same cubic by inverting a 4x4 system in the
//! absolute `y`, and rounds coefficients below 1e-10 to 0, a difference far
//! below f32); the same points give the same surface. As in POV-Ray the
//! radii must be at least 0, the heights of `P_1 .. P_(n-2)` must increase
//! strictly, and each control point must differ in height from the point
//! two along (`y_0 != y_2`, `y_(n-1) != y_(n-3)`), or the slope there has
//! no value.
//!
//! Where the spline of `r^2` dips below 0 inside a segment, the equation
//! has no points there: the surface pinches shut onto the axis at the
//! spline's zero (a rounded tip, whose normal there is `-+y`) and there is
//! no solid until the spline comes back above 0. POV-Ray behaves the same
//! (its cubic has no roots where `r^2 < 0`, and its inside test fails
//! there), so such profiles are accepted: they make a shape of several
//! pieces along the axis. A cap whose end value is 0 or below is absent.
//!
//! # Object space and records
//! The loader moves the profile down by its mid-height `(y_1 + y_(n-2)) /
//! 2`, so object space is centred on the solid's box (the f32 routine
//! keeps its digits at the shape's own scale wherever the points sit), and
//! places it back by that translation. Each segment `j` takes two `vec4`s
//! of shape data, the cubic in the local height `v = y - y_j` (`y_j` its
//! lower end):
//! - `data[2 j] = (a, b, c, d)`: `P_j = ((a v + b) v + c) v + d`, with `d`
//!   the radius squared at its lower end;
//! - `data[2 j + 1] = (y_j, y_(j+1), R_j, r_(j+1)^2)`: its ends, the largest
//!   radius it reaches (from the critical points of the cubic, not just its
//!   end points; rounded up), and the radius squared at its upper end;
//!
//! and `params = (segments, y_lo, y_hi, R)`: the number of segments, the
//! heights of the two caps and the largest radius of all (the object box
//! is `[-R, R] x [y_lo, y_hi] x [-R, R]`). The base cap's radius squared is
//! `data[0].w`, the top's `data[2 (segments - 1) + 1].w`.
//!
//! # How the crossings are found
//! The solid is where `F(p) = x^2 + z^2 - P_j(y)` is negative, between the
//! caps. Along the ray `F` is a cubic in the ray parameter on each
//! segment's stretch. Closed-form cubic roots (Cardano, or the
//! trigonometric form) lose roots in f32 near double roots, the grazing
//! rays at a bulge's silhouette, which shows as speckles; instead every
//! root is bracketed, as the torus's are, so none can be missed:
//! 1. the direction is normalised and the origin moved to the ray's
//!    closest approach to the object origin with split products
//!    (`shapes::ray_near_origin`), so the parameter `s` and the
//!    values are of the shape's own size even from far away;
//! 2. the line is clipped to a bounding sphere, to the cylinder of radius
//!    `R (1 + 1/1024)` (outside which `F > 0` by `R^2 / 512`), to the slab
//!    between the caps and to the ray's origin (`s >= s_o`, `t >= 0`);
//! 3. the stretch is walked segment by segment in the order the ray meets
//!    them, sampling the sign of `F` at every joint it crosses: once, with
//!    the cubic of the segment above the joint (the half-open rule: segment
//!    `j` owns `[y_j, y_(j+1))`), so the two segments that meet there see
//!    the same sample. Where the stretch starts on a cap plane the sample
//!    is the cap's disk test `x^2 + z^2 < r_cap^2` (inside: the ray enters
//!    through the cap); at the ray's origin it is `F` there; on the
//!    cylinder or the sphere it is outside;
//! 4. a segment's piece whose end samples are outside and which misses the
//!    segment's own bounding cylinder (radius `R_j (1 + 1/1024)`) is
//!    skipped; otherwise it is split at the critical points of its cubic
//!    (`dF/ds = 0`, a quadratic solved in closed form about the piece's
//!    midpoint), where `F` is sampled too, so `F` is monotone between
//!    consecutive samples;
//! 5. wherever two consecutive samples differ in sign there is exactly one
//!    crossing between them, refined by safeguarded Newton (Numerical
//!    Recipes' `rtsafe`, as the torus) on the segment's `F`; where the
//!    stretch ends on a cap plane inside the cap's disk the ray leaves
//!    through the cap.
//!
//! Every crossing is a change between two consecutive samples of one
//! sequence that starts and ends with its true state (outside, or the
//! origin's own sample), so enters and leaves alternate whatever the
//! rounding, across joints, at the rims (a ray through a rim enters through
//! one part and leaves through the other, or misses both) and for rays
//! starting inside. A grazing ray (a double root) hits exactly when `F` is
//! negative at the critical point between the two crossings; an error
//! `delta` in that point changes `F` there only by `F'' delta^2 / 2`, so hit
//! or miss agrees with exact arithmetic up to the rounding of `F` itself
//! (of order an ulp of `R^2`: a position error of an ulp of `R^2` over
//! `|grad F|`, which grows near the axis where the profile is steep and
//! `r` small, an inherent cost of the `r^2` form). Each segment's roots are
//! searched only on the stretch where the ray is at that segment's height,
//! so a root of one segment's cubic beyond its ends (where that cubic is
//! not the surface) is never reported.
//!
//! Up to [`MAX_SHAPE_HITS`] crossings are reported, in order (the walk
//! stops once four are found). A line can cross a wavy profile many times
//! (every bulge two or four times); the rest are dropped, as the
//! superellipsoid's are, and a CSG operand sees its first two intervals.
//! Crossings are tagged `HIT_ENTER` and `HIT_LEAVE`, or `HIT_OPEN` for the
//! open surface, whose walk is the same with the caps' crossings left out.
//!
//! # Surface
//! On the side, the normal is the gradient of `F` halved, `(x, -P'(y) / 2,
//! z)` (POV-Ray's), and the point is moved onto the surface by one Newton
//! step along it (`p - F grad F / |grad F|^2`), which unlike a radial
//! projection stays small where the profile is nearly flat. On the caps,
//! the point is put on the cap plane and the normal is `-y` or `+y`.

use glam::{Vec2, Vec3, Vec4};

use super::{
    cap_slab, hit_tag, ray_near_origin, HitList, NearOrigin, ShapeSurface, FLAG_OPEN, HIT_ENTER, HIT_LEAVE, HIT_OPEN,
    MAX_SHAPE_HITS,
};
use crate::math::{disk_uv, longitude, solve_quadratic};

/// How much larger than the largest radius the bounding cylinders are: on
/// a cylinder of radius `R (1 + 1/1024)`, `F >= R^2 / 512`, far above its
/// rounding, so a sample there is outside in exact and in f32 arithmetic.
const SOR_BOUND_MARGIN: f32 = 1.0 / 1024.0;

/// Iteration cap of the root solves. Bisection alone takes a bracket as
/// long as the bounding sphere's diameter down to the tolerance in 23
/// steps; Newton, where it is allowed, converges in far fewer.
const SOR_MAX_STEPS: u32 = 32;

/// Root tolerance as a fraction of the bounding sphere's radius: 2^-22,
/// about two f32 ulps of the largest `|s|` on the chord.
const SOR_ROOT_TOL: f32 = 1.0 / 4_194_304.0;

/// Every crossing of the object-space ray `o + t d` with the surface of
/// revolution whose `params.x` segments are `data[0..]` (see the module
/// doc), the first [`MAX_SHAPE_HITS`] of them.
pub fn intersect_sor(o: Vec3, d: Vec3, params: Vec4, flags: u32, data: &[Vec4]) -> HitList {
    let mut hits = HitList::new();
    #[expect(clippy::cast_possible_truncation, reason = "the segment count is a whole number below 2^24 (validation)")]
    let count = params.x as usize;
    let closed = flags & FLAG_OPEN == 0;
    // Normalise the direction, remembering its length to give back the caller's t
    let len2 = d.dot(d);
    if len2 == 0.0 || count == 0 {
        return hits;
    }
    let len = len2.sqrt();
    let u = d / len;
    // Move the origin to the closest approach to the object origin, keeping
    // the digits of the shape's scale (see ray_near_origin); an error in t_c
    // only slides the origin along the line
    let NearOrigin { t_c, oc } = ray_near_origin(o, d, len2);
    // Clip the line to the bounding sphere, s in [-h, h]
    let radius = params.w * (1.0 + SOR_BOUND_MARGIN);
    let y_far = params.y.abs().max(params.z.abs());
    let bound2 = radius * radius + y_far * y_far;
    let h2 = bound2 - oc.dot(oc);
    if h2 <= 0.0 {
        return hits;
    }
    let h = h2.sqrt();
    // Clip it to the bounding cylinder (a vertical line is inside it or not)
    let q2 = u.x * u.x + u.z * u.z;
    let e_r = oc.x * u.x + oc.z * u.z;
    let q0 = oc.x * oc.x + oc.z * oc.z;
    let mut cyl_in = -h;
    let mut cyl_out = h;
    if q2 > 0.0 {
        match solve_quadratic(q2, e_r, q0 - radius * radius) {
            Some((s0, s1)) => {
                cyl_in = cyl_in.max(s0);
                cyl_out = cyl_out.min(s1);
            }
            None => return hits,
        }
    } else if q0 >= radius * radius {
        return hits;
    }
    // Clip it to the slab between the caps and to the ray's origin
    let slab = cap_slab(oc.y, u.y, params.y, params.z, 1, 2);
    let s_origin = -t_c * len;
    let s_outside = cyl_in;
    let s_start = s_outside.max(slab.t_in).max(s_origin);
    let s_end = cyl_out.min(slab.t_out);
    if s_start >= s_end {
        return hits;
    }
    let from_origin = s_origin >= s_outside.max(slab.t_in);
    let from_cap = !from_origin && slab.t_in > s_outside;
    let to_cap = slab.t_out <= cyl_out;
    // Take the first sample: the origin's F, a cap's disk test, or outside
    let p_start = oc + s_start * u;
    let mut j = sor_segment(p_start.y, params, data);
    if from_cap {
        j = if u.y > 0.0 { 0 } else { count - 1 };
    }
    let mut inside = false;
    if from_origin {
        inside = sor_implicit(p_start, u, data[2 * j], data[2 * j + 1].x).x < 0.0;
    } else if from_cap {
        inside = p_start.x * p_start.x + p_start.z * p_start.z < sor_cap_r2(slab.part_in, params, data);
        if inside && closed {
            hits.insert(t_c + s_start / len, hit_tag(slab.part_in, HIT_ENTER));
        }
    }
    let tol = SOR_ROOT_TOL * bound2.sqrt();
    let mut s_a = s_start;
    loop {
        let seg = data[2 * j];
        let info = data[2 * j + 1];
        // Find where the ray leaves the segment: at the joint ahead (tested
        // by heights, without dividing by a tiny u.y), or the stretch's end
        let y_end = oc.y + s_end * u.y;
        let up = u.y > 0.0 && j + 1 < count && y_end > info.y;
        let down = u.y < 0.0 && j > 0 && y_end < info.x;
        let last = !(up || down);
        let mut s_b = s_end;
        let mut inside_b = false;
        if last {
            // Take the last sample: a cap's disk test, or outside
            if to_cap {
                let p_end = oc + s_end * u;
                inside_b = p_end.x * p_end.x + p_end.z * p_end.z < sor_cap_r2(slab.part_out, params, data);
            }
        } else {
            // Sample the joint once, with the cubic of the segment above it (the half-open rule)
            let y_joint = if up { info.y } else { info.x };
            s_b = ((y_joint - oc.y) / u.y).clamp(s_a, s_end);
            let above = if up { j + 1 } else { j };
            inside_b = sor_implicit(oc + s_b * u, u, data[2 * above], data[2 * above + 1].x).x < 0.0;
        }
        // Skip a piece that stays outside the segment's bounding cylinder
        let r_seg = info.z * (1.0 + SOR_BOUND_MARGIN);
        let skip = !inside && !inside_b && sor_radial_min(oc, u, s_a, s_b) > r_seg * r_seg;
        if !skip {
            // Sample F at the critical points too, so it is monotone between samples
            let crit = sor_critical(oc, u, seg, info.x, s_a, s_b);
            let samples = [crit.x, crit.y, s_b];
            let mut s_prev = s_a;
            let mut in_prev = inside;
            for (k, &s_k) in samples.iter().enumerate() {
                let mut in_k = inside_b;
                if k < 2 {
                    if s_k <= s_prev || s_k >= s_b {
                        continue;
                    }
                    in_k = sor_implicit(oc + s_k * u, u, seg, info.x).x < 0.0;
                }
                // Cross the side between two samples of opposite signs
                if in_k != in_prev {
                    let (s_neg, s_pos) = if in_k { (s_k, s_prev) } else { (s_prev, s_k) };
                    let s = sor_root(s_neg, s_pos, oc, u, seg, info.x, tol);
                    let kind = if !closed {
                        HIT_OPEN
                    } else if in_k {
                        HIT_ENTER
                    } else {
                        HIT_LEAVE
                    };
                    hits.insert(t_c + s / len, hit_tag(0, kind));
                }
                s_prev = s_k;
                in_prev = in_k;
            }
        }
        inside = inside_b;
        if last {
            // Leave through the cap the stretch ends on, if inside its disk
            if inside && closed && to_cap {
                hits.insert(t_c + s_end / len, hit_tag(slab.part_out, HIT_LEAVE));
            }
            break;
        }
        // Stop once the list is full: every later crossing would be dropped
        if hits.count as usize == MAX_SHAPE_HITS {
            break;
        }
        s_a = s_b;
        j = if up { j + 1 } else { j - 1 };
    }
    hits
}

/// The segment whose heights `[y_j, y_(j+1))` hold `y` (the half-open
/// rule), by bisection; the first below the profile and the last above it.
pub fn sor_segment(y: f32, params: Vec4, data: &[Vec4]) -> usize {
    #[expect(clippy::cast_possible_truncation, reason = "the segment count is a whole number below 2^24 (validation)")]
    let count = params.x as usize;
    let mut lo = 0;
    let mut hi = count - 1;
    while lo < hi {
        let mid = (lo + hi).div_ceil(2);
        if y >= data[2 * mid + 1].x {
            lo = mid;
        } else {
            hi = mid - 1;
        }
    }
    lo
}

/// The radius squared of cap `part` (1 the base, 2 the top).
fn sor_cap_r2(part: u32, params: Vec4, data: &[Vec4]) -> f32 {
    #[expect(clippy::cast_possible_truncation, reason = "the segment count is a whole number below 2^24 (validation)")]
    let count = params.x as usize;
    if part == 1 {
        data[0].w
    } else {
        data[2 * (count - 1) + 1].w
    }
}

/// The value and the derivative along the unit direction `u` of `F(p) =
/// x^2 + z^2 - P(y - y0)`, with `seg = (a, b, c, d)` the segment's cubic
/// (F summed as `(x^2 - P) + z^2`, the order a GPU compiler may impose: see
/// `shapes`).
fn sor_implicit(p: Vec3, u: Vec3, seg: Vec4, y0: f32) -> Vec2 {
    let v = p.y - y0;
    let pv = ((seg.x * v + seg.y) * v + seg.z) * v + seg.w;
    let dp = (3.0 * seg.x * v + 2.0 * seg.y) * v + seg.z;
    Vec2::new((p.x * p.x - pv) + p.z * p.z, 2.0 * (p.x * u.x + p.z * u.z) - u.y * dp)
}

/// The smallest `x^2 + z^2` on the line `oc + s u` for `s` in `[s_a, s_b]`:
/// at the vertex of the parabola, or at the end nearer to it (divided only
/// when the vertex lies inside, where the quotient is bounded).
fn sor_radial_min(oc: Vec3, u: Vec3, s_a: f32, s_b: f32) -> f32 {
    let q2 = u.x * u.x + u.z * u.z;
    let e = oc.x * u.x + oc.z * u.z;
    let s = if q2 * s_a + e >= 0.0 {
        s_a
    } else if q2 * s_b + e <= 0.0 {
        s_b
    } else {
        -e / q2
    };
    let x = oc.x + s * u.x;
    let z = oc.z + s * u.z;
    x * x + z * z
}

/// The critical points of `F` along `oc + s u` on the segment `seg` (lower
/// end `y0`) strictly inside `(s_a, s_b)`, in increasing order; those that
/// are missing are `s_b`. `dF/ds` is the quadratic `A q^2 + 2 B q + C` in
/// `q = s - s_m` about the midpoint `s_m`, whose roots come from the
/// stable form (the root that adds magnitudes, then Vieta's), each divided
/// only when it lies within the piece, so a vanishing `A` (a level ray, or
/// a segment whose cubic is a quadratic) leaves the one root of the linear
/// case and never a huge quotient.
fn sor_critical(oc: Vec3, u: Vec3, seg: Vec4, y0: f32, s_a: f32, s_b: f32) -> Vec2 {
    let s_m = 0.5 * (s_a + s_b);
    let half = 0.5 * (s_b - s_a);
    let p = oc + s_m * u;
    let k = u.y;
    let w = p.y - y0;
    // Compute dF/ds = qa q^2 + 2 qb q + qc at s_m + q
    let dp = (3.0 * seg.x * w + 2.0 * seg.y) * w + seg.z;
    let qa = -3.0 * seg.x * k * k * k;
    let qb = (u.x * u.x + u.z * u.z) - k * k * (3.0 * seg.x * w + seg.y);
    let qc = 2.0 * (p.x * u.x + p.z * u.z) - k * dp;
    // Keep the roots within the piece
    let mut r0 = s_b;
    let mut r1 = s_b;
    let disc = qb * qb - qa * qc;
    if disc >= 0.0 {
        let sign = if qb >= 0.0 { 1.0 } else { -1.0 };
        let q = -(qb + sign * disc.sqrt());
        if q.abs() < half * qa.abs() {
            r0 = s_m + q / qa;
        }
        if qc.abs() < half * q.abs() {
            r1 = s_m + qc / q;
        }
    }
    Vec2::new(r0.min(r1), r0.max(r1))
}

/// The root in the bracket `(s_neg, s_pos)`, where `F` is negative at
/// `s_neg` and positive at `s_pos`, of `F` along `oc + s u` on the segment
/// `seg` (lower end `y0`), by safeguarded Newton as `torus_root`: a Newton
/// step that would leave the bracket, or would shrink it less than
/// bisection, is replaced by bisection, so the solve ends within the
/// bracket (even where the end samples came from another segment's cubic
/// or a cap's test, and rounding left no sign change of this one in it).
fn sor_root(s_neg: f32, s_pos: f32, oc: Vec3, u: Vec3, seg: Vec4, y0: f32, tol: f32) -> f32 {
    let mut lo = s_neg;
    let mut hi = s_pos;
    let mut s = 0.5 * (lo + hi);
    let mut step_old = (hi - lo).abs();
    let mut step = step_old;
    let mut f = sor_implicit(oc + s * u, u, seg, y0);
    for _ in 0..SOR_MAX_STEPS {
        if f.x == 0.0 {
            break;
        }
        // Take the Newton step if it stays in the bracket and converges fast enough, else bisect
        if ((s - hi) * f.y - f.x) * ((s - lo) * f.y - f.x) > 0.0 || (2.0 * f.x).abs() > (step_old * f.y).abs() {
            step_old = step;
            step = 0.5 * (hi - lo);
            s = lo + step;
        } else {
            step_old = step;
            step = f.x / f.y;
            s -= step;
        }
        if step.abs() < tol {
            break;
        }
        // Keep the root bracketed
        f = sor_implicit(oc + s * u, u, seg, y0);
        if f.x < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
    }
    s
}

/// The surface coordinates of the surface of revolution at `p` on part
/// `part`: on the side u the longitude about +y and v the profile's
/// parameter, from 0 at its first point to 1 at its last, each of the
/// `params.x` segments an equal share (the height within a segment); on a
/// cap its disk of the largest radius `params.w` (see `math::disk_uv`).
pub fn sor_uv(p: Vec3, part: u32, params: Vec4, data: &[Vec4]) -> Vec2 {
    if part != 0 {
        return disk_uv(p, params.w);
    }
    let j = sor_segment(p.y, params, data);
    let ends = data[2 * j + 1];
    let s = ((p.y - ends.x) / (ends.y - ends.x)).clamp(0.0, 1.0);
    Vec2::new(longitude(p), (j as f32 + s) / params.x)
}

/// The object-space hit point on part `part` moved onto the surface, and
/// the outward normal there: on the side `(x, -P'(y) / 2, z)` of the
/// segment at the point's height, with the point moved by one Newton step
/// along it; on a cap, its plane and `-y` or `+y`. Where the gradient
/// vanishes (a spline touching the axis with zero slope) the normal is +y.
pub fn sor_surface(p: Vec3, part: u32, params: Vec4, data: &[Vec4]) -> ShapeSurface {
    if part == 1 {
        return ShapeSurface { p: Vec3::new(p.x, params.y, p.z), n: Vec3::NEG_Y };
    }
    if part == 2 {
        return ShapeSurface { p: Vec3::new(p.x, params.z, p.z), n: Vec3::Y };
    }
    // Evaluate the segment's cubic and its slope at the point's height
    let j = sor_segment(p.y, params, data);
    let seg = data[2 * j];
    let v = p.y - data[2 * j + 1].x;
    let pv = ((seg.x * v + seg.y) * v + seg.z) * v + seg.w;
    let dp = (3.0 * seg.x * v + 2.0 * seg.y) * v + seg.z;
    let n = Vec3::new(p.x, -0.5 * dp, p.z);
    let n2 = n.dot(n);
    if n2 == 0.0 {
        return ShapeSurface { p, n: Vec3::Y };
    }
    // Step onto F = 0 along grad F = 2 n: p - F grad F / |grad F|^2
    let f = (p.x * p.x - pv) + p.z * p.z;
    ShapeSurface { p: p - (0.5 * f / n2) * n, n }
}

/// The surface of revolution as the scene file and the registry know it:
/// its keys and how they parse (the spline's checks), its records, bounds
/// and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, DVec3, Vec4};

    use super::{intersect_sor, sor_surface, sor_uv};
    use crate::error::SceneError;
    use crate::math::{cubic_range, round_up};
    use crate::shapes::{data_of, revolution_bounds, Shape, ShapeArgs, ShapeDef, FLAG_OPEN, SHAPE_SOR};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "sor",
        keys: &["points", "open"],
        parse,
        solid: true,
        // The largest radius of the spline (from its critical points), between the caps
        bounds: |s| Some(revolution_bounds(s.params.w, s.params.y, s.params.z)),
        // The first four crossings are kept: two intervals
        csg_intervals: |_| 2,
        intersect: |prim, data, o, d| intersect_sor(o, d, prim.params, prim.flags, data_of(prim, data)),
        surface: |prim, data, p, part| sor_surface(p, part, prim.params, data_of(prim, data)),
        shading_normal: None,
        uv: |prim, data, p, part| sor_uv(p, part, prim.params, data_of(prim, data)),
        wgsl_file: "shapes/sor.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/sor.wgsl"),
        wgsl_intersect: "intersect_sor(o, d, params, flags, data_offset)",
        wgsl_surface: "sor_surface(p, part, params, data_offset)",
        wgsl_shading_normal: None,
        wgsl_uv: "sor_uv(p, part, params, data_offset)",
    };

    /// The most points a profile may have: each ray walks the segments it
    /// passes, and lavapipe ends an invocation's loops after 65535
    /// iterations in all (see `hit_list_insert`), so a profile is kept well
    /// below that.
    pub const MAX_POINTS: usize = 4096;

    /// One segment of the spline in f64: its heights, the cubic in the local
    /// height `v = y - y0`, `r^2 = ((a v + b) v + c) v + d`, and the largest
    /// radius it reaches.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Segment {
        /// Its lower end.
        pub y0: f64,
        /// Its upper end.
        pub y1: f64,
        /// `[a, b, c, d]`.
        pub cubic: [f64; 4],
        /// The radius squared at its upper end (the next point's, exactly).
        pub r2_top: f64,
        /// The largest radius on it (0 where the spline stays at or below 0).
        pub radius: f64,
    }

    /// The segments of POV-Ray's spline through `points` (`[r, y]`, at least
    /// 4, checked as [`parse`] checks them): segment `j` runs from
    /// `points[j + 1]` to `points[j + 2]`, the cubic Hermite interpolant of
    /// `r^2` with the slopes `2 r_k (r_(k+1) - r_(k-1)) / (y_(k+1) -
    /// y_(k-1))` (see the module doc).
    pub fn segments(points: &[[f64; 2]]) -> Vec<Segment> {
        let slope = |k: usize| {
            let (prev, here, next) = (points[k - 1], points[k], points[k + 1]);
            2.0 * here[0] * (next[0] - prev[0]) / (next[1] - prev[1])
        };
        (1..points.len() - 2)
            .map(|k| {
                let ([r0, y0], [r1, y1]) = (points[k], points[k + 1]);
                let h = y1 - y0;
                let (v0, v1, s0, s1) = (r0 * r0, r1 * r1, slope(k), slope(k + 1));
                let secant = (v1 - v0) / h;
                let cubic = [(s0 + s1 - 2.0 * secant) / (h * h), (3.0 * secant - 2.0 * s0 - s1) / h, s0, v0];
                let [a, b, c, d] = cubic;
                let radius = cubic_range([d, c, b, a], h).1.max(0.0).sqrt();
                Segment { y0, y1, cubic, r2_top: v1, radius }
            })
            .collect()
    }

    /// The surface of revolution through `points` (`[r, y]`, checked as
    /// [`parse`] checks them), with caps unless `open`; in the points' own
    /// frame (parse centres it first).
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the record's type; the values were checked in f64")]
    pub fn shape(points: &[[f64; 2]], open: bool) -> Shape {
        let segments = segments(points);
        let mut data = Vec::with_capacity(2 * segments.len());
        let mut radius = 0.0f32;
        for s in &segments {
            let [a, b, c, d] = s.cubic;
            let r = round_up(s.radius);
            radius = radius.max(r);
            data.push(Vec4::new(a as f32, b as f32, c as f32, d as f32));
            data.push(Vec4::new(s.y0 as f32, s.y1 as f32, r, s.r2_top as f32));
        }
        let (y_lo, y_hi) = (segments[0].y0 as f32, segments[segments.len() - 1].y1 as f32);
        let params = Vec4::new(segments.len() as f32, y_lo, y_hi, radius);
        Shape { kind: SHAPE_SOR, flags: FLAG_OPEN * u32::from(open), params, data }
    }

    /// Its `points` (POV-Ray's rules: at least 4, finite, radii at least 0,
    /// the heights of all but the two control points strictly increasing,
    /// each control point off the height of the point two along) and
    /// optional `open`; the profile centred on its mid-height, placed back
    /// by a translation.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let label = a.label;
        let Some((points, span)) = a.number_lists::<2>("points")? else {
            return a.err(a.span.clone(), format!("{label}: a sor needs `points`, an array of [r, y]"));
        };
        let n = points.len();
        if n < 4 {
            return a.err(span, format!("{label}: `points` needs at least 4 points [r, y], not {n}"));
        }
        if n > MAX_POINTS {
            return a.err(span, format!("{label}: a sor has at most {MAX_POINTS} points, not {n}"));
        }
        if let Some(i) = points.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return a.err(span, format!("{label}: points[{i}] must be finite"));
        }
        if let Some(i) = points.iter().position(|p| p[0] < 0.0) {
            return a.err(span, format!("{label}: points[{i}] has radius {}: radii must be at least 0", points[i][0]));
        }
        // The surface's points, 1 to n - 2, must rise strictly
        if let Some(i) = (2..n - 1).find(|&i| points[i][1] <= points[i - 1][1]) {
            return a.err(
                span,
                format!(
                    "{label}: points[{i}] (y = {}) must be above points[{}] (y = {}): the heights of points[1] to \
                     points[{}] must increase",
                    points[i][1],
                    i - 1,
                    points[i - 1][1],
                    n - 2
                ),
            );
        }
        // The control points set the end slopes through the chords to the points two along
        for (c, other) in [(0, 2), (n - 1, n - 3)] {
            if points[c][1] == points[other][1] {
                return a.err(
                    span,
                    format!(
                        "{label}: points[{c}] must differ in height from points[{other}] (both y = {}): the slope \
                         at points[{}] is taken along the chord between them",
                        points[c][1],
                        (c + other) / 2
                    ),
                );
            }
        }
        // Centre the profile on its mid-height
        let mid = 0.5 * (points[1][1] + points[n - 2][1]);
        let centred: Vec<[f64; 2]> = points.iter().map(|p| [p[0], p[1] - mid]).collect();
        let s = shape(&centred, a.flag("open")?);
        if s.params.w == 0.0 {
            return a.err(span, format!("{label}: the profile's radius is 0 everywhere: the surface is empty"));
        }
        let finite = s.params.is_finite() && s.data.iter().all(|v| v.is_finite());
        let rising = s.data.chunks(2).all(|r| r[1].x < r[1].y);
        if !(finite && rising) {
            return a.err(
                span,
                format!(
                    "{label}: the profile does not fit in single precision (radii, heights or slopes too large, or \
                     heights too close together): scale the points instead"
                ),
            );
        }
        Ok((s, DMat4::from_translation(DVec3::new(0.0, mid, 0.0))))
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::def::{segments, shape, Segment};
    use super::*;
    use crate::error::SceneError;
    use crate::shapes::{tag_kind, tag_part, Shape, ShapeArgs};
    use crate::testing::{sor_reference, SorProfile};
    use glam::{DMat3, DMat4, DQuat, DVec3};

    /// Rays that come within this of a change of topology (a tangency, a
    /// rim; see `SorReference::near`), in units of the shape's size, may go
    /// either way in f32 and are skipped.
    const MARGIN: f64 = 1e-5;

    /// A seeded stream of numbers in [-1, 1).
    fn rng(seed: u32) -> impl FnMut() -> f64 {
        let mut rng = crate::testing::Rng(seed);
        move || rng.signed_f64()
    }

    /// The hits of the object-space ray on `s`.
    fn hit(s: &Shape, o: Vec3, d: Vec3) -> HitList {
        intersect_sor(o, d, s.params, s.flags, &s.data)
    }

    /// The oracle of `s`.
    fn oracle(s: &Shape) -> SorProfile {
        SorProfile::from_records(&s.data, s.is_closed())
    }

    /// The shape's size: the larger of its radius and half its height.
    fn size(s: &Shape) -> f64 {
        f64::from(s.params.w).max(0.5 * f64::from(s.params.z - s.params.y))
    }

    /// A random profile of 4 to 9 points, radii 0.1 to 1.2 (the control
    /// points' 0 to 1.2), rising by 0.15 to 0.8, centred on its mid-height.
    fn random_profile(next: &mut impl FnMut() -> f64) -> Vec<[f64; 2]> {
        let n = 4 + ((next() * 0.5 + 0.5) * 6.0) as usize;
        let mut y = 0.0;
        let mut points: Vec<[f64; 2]> = (0..n)
            .map(|_| {
                y += 0.15 + 0.65 * (next() * 0.5 + 0.5);
                [0.1 + 1.1 * (next() * 0.5 + 0.5), y]
            })
            .collect();
        points[0][0] = 0.6 * (next() + 1.0);
        points[n - 1][0] = 0.6 * (next() + 1.0);
        let mid = 0.5 * (points[1][1] + points[n - 2][1]);
        points.iter().map(|p| [p[0], p[1] - mid]).collect()
    }

    /// A point well inside the solid of `s` (or `None` after a few tries).
    fn inside_point(s: &Shape, profile: &SorProfile, next: &mut impl FnMut() -> f64) -> Option<DVec3> {
        for _ in 0..20 {
            let (lo, hi) = (f64::from(s.params.y), f64::from(s.params.z));
            let y = lo + (hi - lo) * (0.02 + 0.96 * (next() * 0.5 + 0.5));
            let (f, _) = profile.implicit(DVec3::new(0.0, y, 0.0));
            if -f > 1e-2 {
                let r = (-f).sqrt() * 0.9 * (next() * 0.5 + 0.5);
                let a = next() * std::f64::consts::PI;
                return Some(DVec3::new(r * a.cos(), y, r * a.sin()));
            }
        }
        None
    }

    #[test]
    fn a_constant_radius_is_the_capped_cylinder() {
        // Equal radii give slopes of 0 and the cubic r^2 = 1 on 0 <= y <= 1
        let s = shape(&[[1.0, -1.0], [1.0, 0.0], [1.0, 1.0], [1.0, 2.0]], false);
        assert_eq!(s.data, [Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::new(0.0, 1.0, 1.0, 1.0)]);
        assert_eq!(s.params, Vec4::new(1.0, 0.0, 1.0, 1.0));
        // Across the side, and down the axis through both caps
        let h = hit(&s, Vec3::new(-3.0, 0.5, 0.0), Vec3::X);
        assert_eq!(h.count, 2);
        assert!((h.t[0] - 2.0).abs() < 1e-6 && (h.t[1] - 4.0).abs() < 1e-6, "{h:?}");
        assert_eq!(h.tag[..2], [hit_tag(0, HIT_ENTER), hit_tag(0, HIT_LEAVE)]);
        let h = hit(&s, Vec3::new(0.3, 3.0, 0.2), Vec3::NEG_Y * 2.0);
        assert_eq!(h.count, 2);
        assert!((h.t[0] - 1.0).abs() < 1e-6 && (h.t[1] - 1.5).abs() < 1e-6, "{h:?}");
        assert_eq!(h.tag[..2], [hit_tag(2, HIT_ENTER), hit_tag(1, HIT_LEAVE)]);
        // From inside: one leave; open: the side only, however the ray runs
        let h = hit(&s, Vec3::new(0.0, 0.25, 0.0), Vec3::new(1.0, 1.0, 0.0));
        assert_eq!((h.count, h.tag[0]), (1, hit_tag(2, HIT_LEAVE)), "{h:?}");
        assert!((h.t[0] - 0.75).abs() < 1e-6);
        let open = shape(&[[1.0, -1.0], [1.0, 0.0], [1.0, 1.0], [1.0, 2.0]], true);
        assert_eq!(hit(&open, Vec3::new(0.3, 3.0, 0.2), Vec3::NEG_Y).count, 0);
        let h = hit(&open, Vec3::new(-3.0, 0.5, 0.0), Vec3::X);
        assert_eq!(h.tag[..2], [hit_tag(0, HIT_OPEN), hit_tag(0, HIT_OPEN)]);
        // Surfaces: the side's normal is radial, the caps' -y and +y
        let side = sor_surface(Vec3::new(0.0, 0.5, 1.001), 0, s.params, &s.data);
        assert!((side.p - Vec3::new(0.0, 0.5, 1.0)).length() < 1e-6 && side.n.normalize().dot(Vec3::Z) > 0.999999);
        assert_eq!(sor_surface(Vec3::new(0.2, 1e-7, 0.1), 1, s.params, &s.data).n, Vec3::NEG_Y);
        assert_eq!(sor_surface(Vec3::new(0.2, 1.0, 0.1), 2, s.params, &s.data).p, Vec3::new(0.2, 1.0, 0.1));
    }

    #[test]
    fn the_spline_is_povrays_hermite_of_r_squared() {
        // The values and slopes at every joint, against POV-Ray's formulas
        let points = [[0.0, -0.5], [0.5, 0.0], [0.8, 0.6], [0.3, 1.2], [0.45, 1.6], [0.6, 2.0]];
        let segs = segments(&points);
        assert_eq!(segs.len(), 3);
        let at = |s: &Segment, y: f64| {
            let [a, b, c, d] = s.cubic;
            let v = y - s.y0;
            (((a * v + b) * v + c) * v + d, (3.0 * a * v + 2.0 * b) * v + c)
        };
        for (j, s) in segs.iter().enumerate() {
            let (p0, p1) = (points[j + 1], points[j + 2]);
            let slope = |k: usize| {
                2.0 * points[k][0] * (points[k + 1][0] - points[k - 1][0]) / (points[k + 1][1] - points[k - 1][1])
            };
            let (v0, d0) = at(s, p0[1]);
            let (v1, d1) = at(s, p1[1]);
            assert!((v0 - p0[0] * p0[0]).abs() < 1e-14 && (v1 - p1[0] * p1[0]).abs() < 1e-14, "segment {j}");
            assert!((d0 - slope(j + 1)).abs() < 1e-12 && (d1 - slope(j + 2)).abs() < 1e-12, "segment {j}");
            assert_eq!((s.y0, s.y1, s.r2_top), (p0[1], p1[1], p1[0] * p1[0]));
        }
        // POV-Ray's own form: A y^3 + B y^2 + C y + D in the absolute y, from
        // its 4x4 system (values and slopes at both ends), for the middle segment
        let s = segs[1];
        let rows = |w: f64| [[w * w * w, w * w, w, 1.0], [3.0 * w * w, 2.0 * w, 1.0, 0.0]];
        let m = [rows(s.y0)[0], rows(s.y1)[0], rows(s.y0)[1], rows(s.y1)[1]];
        let rhs = [0.64, 0.09, 2.0 * 0.8 * (0.3 - 0.5) / 1.2, 2.0 * 0.3 * (0.45 - 0.8) / 1.0];
        let coef = DMat4::from_cols_array_2d(&m).transpose().inverse() * glam::DVec4::from(rhs);
        for k in 0..=10 {
            let y = s.y0 + (s.y1 - s.y0) * k as f64 / 10.0;
            let pov = ((coef.x * y + coef.y) * y + coef.z) * y + coef.w;
            assert!((at(&s, y).0 - pov).abs() < 1e-12, "y {y}: {} vs POV-Ray {pov}", at(&s, y).0);
        }
    }

    #[test]
    fn bounds_reach_the_bulge_between_points() {
        // Steep neighbours make the spline overshoot the middle points' radius of 1
        let s = shape(&[[0.0, -1.0], [0.2, 0.0], [1.0, 0.5], [1.0, 1.0], [0.2, 1.5], [0.0, 2.5]], false);
        let profile = oracle(&s);
        let mut widest = 0.0f64;
        for k in 0..=100_000 {
            let y = 1.5 * k as f64 / 100_000.0;
            widest = widest.max((-profile.implicit(DVec3::new(0.0, y, 0.0)).0).sqrt());
        }
        let r = f64::from(s.params.w);
        assert!(widest > 1.05, "the bulge reaches only {widest}");
        assert!(r >= widest && r < widest * (1.0 + 1e-6), "bound {r} vs widest {widest}");
        let b = s.bounds().unwrap();
        assert_eq!((b.min, b.max), (Vec3::new(-s.params.w, 0.0, -s.params.w), Vec3::new(s.params.w, 1.5, s.params.w)));
    }

    #[test]
    fn matches_f64_on_seeded_random_rays() {
        let mut next = rng(41);
        let (mut max_t, mut max_n, mut rays, mut hit_rays, mut miss_rays, mut skipped) = (0.0f64, 0.0f64, 0, 0, 0, 0);
        let (mut cap_hits, mut crossings, mut max_t_size) = (0, 0, 0.0f64);
        for _ in 0..400 {
            let points = random_profile(&mut next);
            let s = shape(&points, next() > 0.7);
            let profile = oracle(&s);
            let scale = size(&s);
            for _ in 0..50 {
                let o = DVec3::new(next(), next(), next()) * 3.0 * scale;
                let target = DVec3::new(next() * f64::from(s.params.w), next() * scale, next() * f64::from(s.params.w));
                let d = (target - o) * (0.5 + 2.0 * (next() * 0.5 + 0.5));
                let (of, df) = (o.as_vec3(), d.as_vec3());
                // The reference sees the f32 ray exactly
                let re = sor_reference(&profile, of.as_dvec3(), df.as_dvec3());
                if re.near < MARGIN * scale || re.crossings.len() > MAX_SHAPE_HITS {
                    skipped += 1;
                    continue;
                }
                rays += 1;
                let h = hit(&s, of, df);
                assert_eq!(h.count as usize, re.crossings.len(), "o {of} d {df} points {points:?}: {h:?} vs {re:?}");
                if re.crossings.is_empty() {
                    miss_rays += 1;
                    continue;
                }
                hit_rays += 1;
                for (i, c) in re.crossings.iter().enumerate() {
                    crossings += 1;
                    let kind = if !profile.closed {
                        HIT_OPEN
                    } else if c.enter {
                        HIT_ENTER
                    } else {
                        HIT_LEAVE
                    };
                    assert_eq!(h.tag[i], hit_tag(c.part, kind), "o {of} d {df}: {h:?} vs {re:?}");
                    let err = (f64::from(h.t[i]) - c.t).abs() / c.t;
                    assert!(err < 1e-4, "t {} vs {} (o {of} d {df}, points {points:?})", h.t[i], c.t);
                    max_t = max_t.max(err);
                    // The same in units of the shape's size (the relative error of a crossing just ahead of the origin is large)
                    max_t_size = max_t_size.max((f64::from(h.t[i]) - c.t).abs() * df.as_dvec3().length() / scale);
                    // The normal at the f32 hit against the f64 one at the reference point
                    let surface = sor_surface(of + h.t[i] * df, c.part, s.params, &s.data);
                    let p = of.as_dvec3() + c.t * df.as_dvec3();
                    let n_ref = match c.part {
                        0 => profile.normal(p),
                        1 => DVec3::NEG_Y,
                        _ => DVec3::Y,
                    };
                    cap_hits += usize::from(c.part != 0);
                    let angle = surface.n.as_dvec3().normalize().dot(n_ref).clamp(-1.0, 1.0).acos();
                    assert!(angle < 1e-3, "normal off by {angle} at {p} (o {of} d {df})");
                    max_n = max_n.max(angle);
                    assert!((surface.p.as_dvec3() - p).length() < 1e-4 * scale, "surface point {} vs {p}", surface.p);
                }
            }
        }
        eprintln!(
            "FIGURE sor: max_t_rel_err={max_t:e} max_normal_err={max_n:e} rays={rays} max_t_err_in_sizes={max_t_size:e} \
             hit_rays={hit_rays} miss_rays={miss_rays} crossings={crossings} cap_crossings={cap_hits} skipped_near_tangent={skipped}"
        );
        assert!(hit_rays > 5000 && miss_rays > 2000 && cap_hits > 500, "hits {hit_rays} misses {miss_rays}");
        assert!(max_t < 1e-4 && max_n < 1e-3);
    }

    #[test]
    fn parity_holds_from_outside_and_from_inside() {
        let mut next = rng(43);
        let (mut outside, mut inside, mut full) = (0, 0, 0);
        for _ in 0..500 {
            let points = random_profile(&mut next);
            let s = shape(&points, false);
            let profile = oracle(&s);
            let scale = size(&s);
            for _ in 0..40 {
                let from_inside = next() > 0.0;
                let o = if from_inside {
                    let Some(p) = inside_point(&s, &profile, &mut next) else { continue };
                    p
                } else {
                    DVec3::new(next(), next(), next()) * 3.0 * scale
                };
                let (f, _) = profile.implicit(o);
                let in_slab = o.y > f64::from(s.params.y) && o.y < f64::from(s.params.z);
                if !from_inside && in_slab && f < 1e-3 {
                    continue;
                }
                let d = DVec3::new(next(), next() * 1.5, next());
                let h = hit(&s, o.as_vec3(), d.as_vec3());
                let first = if from_inside { HIT_LEAVE } else { HIT_ENTER };
                for i in 0..h.count as usize {
                    let expected = if i % 2 == 0 { first } else { first ^ 1 };
                    assert_eq!(tag_kind(h.tag[i]), expected, "o {o} d {d} points {points:?}: {h:?}");
                    assert!(i == 0 || h.t[i] >= h.t[i - 1]);
                }
                if (h.count as usize) < MAX_SHAPE_HITS {
                    assert_eq!(h.count % 2, u32::from(from_inside), "o {o} d {d} points {points:?}: {h:?}");
                } else {
                    full += 1;
                }
                if from_inside {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
        }
        eprintln!("FIGURE sor parity: from_outside={outside} from_inside={inside} full_lists={full}");
        assert!(inside > 5000 && outside > 5000, "inside {inside} outside {outside}");
    }

    #[test]
    fn normals_follow_non_uniform_scale_and_rotation() {
        let mut next = rng(47);
        let s = shape(&[[0.0, -1.2], [0.6, -0.9], [1.0, -0.2], [0.4, 0.4], [0.7, 0.9], [0.2, 1.4]], false);
        let profile = oracle(&s);
        let (mut checked, mut max_n) = (0, 0.0f64);
        for _ in 0..3000 {
            // Place the shape with a non-uniform scale and a rotation
            let axis = DVec3::new(next(), next(), next()).normalize();
            let world_from_object = DMat4::from_scale_rotation_translation(
                DVec3::new(1.0 + next().abs() * 2.0, 0.3 + next().abs(), 1.5 + next()),
                DQuat::from_axis_angle(axis, next() * 3.0),
                DVec3::new(next(), next(), next()) * 2.0,
            );
            let object_from_world = world_from_object.inverse();
            let normal_from_object = DMat3::from_mat4(object_from_world).transpose();
            // Shoot a world ray at a point near the placed shape
            let target = world_from_object.transform_point3(DVec3::new(next(), next(), next()) * 0.9);
            let wo = DVec3::new(next(), next(), next()).normalize() * 8.0;
            let wd = (target - wo).normalize();
            let (o, d) =
                (object_from_world.transform_point3(wo).as_vec3(), object_from_world.transform_vector3(wd).as_vec3());
            let re = sor_reference(&profile, o.as_dvec3(), d.as_dvec3());
            if re.crossings.is_empty() || re.near < 1e-4 {
                continue;
            }
            let h = hit(&s, o, d);
            assert!(h.count > 0, "missed");
            let c = re.crossings[0];
            assert_eq!(tag_part(h.tag[0]), c.part);
            let surface = sor_surface(o + h.t[0] * d, c.part, s.params, &s.data);
            let n = (normal_from_object * surface.n.as_dvec3()).normalize();
            // Reference: the world gradient of F (or of the cap's plane) by central differences
            let world_f = |x: DVec3| {
                let p = object_from_world.transform_point3(x);
                match c.part {
                    0 => profile.implicit(p).0,
                    1 => -p.y,
                    _ => p.y,
                }
            };
            let wp = wo + c.t * wd;
            let eps = 1e-6;
            let grad = DVec3::new(
                world_f(wp + DVec3::X * eps) - world_f(wp - DVec3::X * eps),
                world_f(wp + DVec3::Y * eps) - world_f(wp - DVec3::Y * eps),
                world_f(wp + DVec3::Z * eps) - world_f(wp - DVec3::Z * eps),
            )
            .normalize();
            let angle = n.dot(grad).clamp(-1.0, 1.0).acos();
            assert!(angle < 2e-3, "normal off by {angle} on part {}", c.part);
            max_n = max_n.max(angle);
            checked += 1;
        }
        eprintln!("FIGURE sor transformed: max_normal_err={max_n:e} rays={checked}");
        assert!(checked > 500, "only {checked} hits");
    }

    #[test]
    fn level_rays_at_the_joints_cross_each_side_once() {
        // Heights exact in f32, so the rays run exactly through the joints
        let points = [[0.3, -1.5], [0.5, -1.0], [0.9, -0.5], [0.6, 0.0], [0.8, 0.5], [0.4, 1.0], [0.1, 1.5]];
        let s = shape(&points, false);
        let profile = oracle(&s);
        for y in [-0.5f32, 0.0, 0.5] {
            for k in 0..64 {
                let a = std::f32::consts::TAU * k as f32 / 64.0;
                let dir = Vec3::new(a.cos(), 0.0, a.sin());
                // Through the axis, and offset from it
                for offset in [0.0, 0.3] {
                    let o = Vec3::new(0.0, y, 0.0) - 3.0 * dir + offset * Vec3::new(-dir.z, 0.0, dir.x);
                    let h = hit(&s, o, dir);
                    let re = sor_reference(&profile, o.as_dvec3(), dir.as_dvec3());
                    assert_eq!(h.count, 2, "y {y} dir {dir} offset {offset}: {h:?}");
                    assert_eq!(h.tag[..2], [hit_tag(0, HIT_ENTER), hit_tag(0, HIT_LEAVE)]);
                    for i in 0..2 {
                        assert!((f64::from(h.t[i]) - re.crossings[i].t).abs() < 1e-5, "{h:?} vs {re:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_spline_below_zero_pinches_the_surface_shut() {
        // A neck of radius 0.02 between two points 0.2 apart: the slopes
        // there make r^2 dip below 0 in the middle segment
        let points = [[1.0, -1.0], [1.0, 0.0], [0.02, 1.0], [0.02, 1.2], [1.0, 2.2], [1.0, 3.2]];
        let s = shape(&points, false);
        let profile = oracle(&s);
        let (f_mid, _) = profile.implicit(DVec3::new(0.0, 1.1, 0.0));
        assert!(f_mid > 0.0, "r^2 at the neck is {}, not below 0", -f_mid);
        // Down the axis: in through the top cap, out at the upper tip, in at
        // the lower tip, out through the base
        let h = hit(&s, Vec3::new(0.0, 3.0, 0.0), Vec3::NEG_Y);
        let re = sor_reference(&profile, DVec3::new(0.0, 3.0, 0.0), DVec3::NEG_Y);
        assert_eq!(h.count, 4, "{h:?}");
        let parts: Vec<(u32, u32)> = (0..4).map(|i| (tag_part(h.tag[i]), tag_kind(h.tag[i]))).collect();
        assert_eq!(parts, [(2, HIT_ENTER), (0, HIT_LEAVE), (0, HIT_ENTER), (1, HIT_LEAVE)]);
        for i in 0..4 {
            assert!((f64::from(h.t[i]) - re.crossings[i].t).abs() < 1e-4, "{h:?} vs {re:?}");
        }
        let (y_upper, y_lower) = (3.0 - h.t[1], 3.0 - h.t[2]);
        assert!(y_upper > 1.1 && y_upper < 1.2 && y_lower > 1.0 && y_lower < 1.1, "tips at {y_upper}, {y_lower}");
        // The tips are rounded: their normals point along the axis, away from the gap
        let upper = sor_surface(Vec3::new(0.0, y_upper, 0.0), 0, s.params, &s.data);
        let lower = sor_surface(Vec3::new(0.0, y_lower, 0.0), 0, s.params, &s.data);
        assert!(upper.n.normalize().dot(Vec3::NEG_Y) > 0.9999 && lower.n.normalize().dot(Vec3::Y) > 0.9999);
        // Level rays through the gap miss
        for y in [1.11f32, 1.1, 1.09] {
            assert_eq!(hit(&s, Vec3::new(-3.0, y, 0.0), Vec3::X).count, 0, "y {y}");
        }
    }

    #[test]
    fn a_wavy_profile_reports_its_first_four_crossings() {
        // Three bulges: a ray down near the wall crosses in and out of each
        let points = [
            [0.5, -2.0],
            [0.5, -1.5],
            [1.0, -1.0],
            [0.5, -0.5],
            [1.0, 0.0],
            [0.5, 0.5],
            [1.0, 1.0],
            [0.5, 1.5],
            [0.5, 2.0],
        ];
        let s = shape(&points, true);
        let (o, d) = (Vec3::new(0.85, 2.0, 0.0), Vec3::new(0.0, -1.0, 0.0));
        let re = sor_reference(&oracle(&s), o.as_dvec3(), d.as_dvec3());
        assert!(re.crossings.len() >= 6, "{re:?}");
        let h = hit(&s, o, d);
        assert_eq!(h.count, 4);
        for i in 0..4 {
            assert!((f64::from(h.t[i]) - re.crossings[i].t).abs() < 1e-5, "{h:?} vs {re:?}");
            assert_eq!(h.tag[i], hit_tag(0, HIT_OPEN));
        }
    }

    #[test]
    fn distant_rays_keep_their_precision() {
        let s = shape(&[[0.0, -1.2], [0.6, -0.9], [1.0, -0.2], [0.4, 0.4], [0.7, 0.9], [0.2, 1.4]], false);
        let profile = oracle(&s);
        for (o, target) in [
            (DVec3::new(0.0, 0.1, -1.0e4), DVec3::new(0.3, 0.1, 0.0)),
            (DVec3::new(3e3, 7e3, -2e3), DVec3::new(0.2, 0.3, -0.1)),
            (DVec3::new(0.01, 1.0e4, 0.02), DVec3::new(0.1, 0.0, 0.05)),
        ] {
            let (of, df) = (o.as_vec3(), (target - o).normalize().as_vec3());
            let re = sor_reference(&profile, of.as_dvec3(), df.as_dvec3());
            let h = hit(&s, of, df);
            assert_eq!(h.count as usize, re.crossings.len(), "from {o}: {h:?} vs {re:?}");
            for (i, c) in re.crossings.iter().enumerate() {
                // An ulp of t = 10^4 is 1e-3
                assert!((f64::from(h.t[i]) - c.t).abs() < 2e-3, "from {o}: t {} vs {}", h.t[i], c.t);
            }
        }
    }

    /// The shape keys of `body` (TOML) read by the sor's parser, errors
    /// located in a file `t.toml` holding `body`.
    fn parsed(body: &str) -> Result<(Shape, DMat4), String> {
        let table: std::collections::BTreeMap<String, toml::Spanned<toml::Value>> =
            toml::from_str(body).map_err(|e| e.to_string())?;
        let keys: Vec<(String, toml::Spanned<toml::Value>)> = table.into_iter().collect();
        let locate = |span: std::ops::Range<usize>, message: String| {
            SceneError::at(std::path::Path::new("t.toml"), body, Some(span.start), message)
        };
        let args = ShapeArgs { label: "object 1", keys: &keys, span: 0..body.len(), locate: &locate };
        (def::SHAPE.parse)(&args).map_err(|e| e.to_string())
    }

    #[test]
    fn parse_centres_the_profile_and_says_what_is_wrong() {
        let (s, m) = parsed("points = [[0, 1], [0.5, 2], [1, 3], [0.5, 4], [0, 5]]\nopen = true").unwrap();
        assert_eq!(m, DMat4::from_translation(DVec3::new(0.0, 3.0, 0.0)));
        assert_eq!((s.params.x, s.params.y, s.params.z, s.flags), (2.0, -1.0, 1.0, crate::shapes::FLAG_OPEN));
        assert!(!s.is_closed());
        for (body, located, needle) in [
            ("open = true", "t.toml:1:1", "a sor needs `points`"),
            ("points = [[0, 1], [1, 2], [0, 3]]", "t.toml:1:10", "at least 4 points [r, y], not 3"),
            ("points = [[0, 1], [1, 2, 3], [0, 3], [1, 4]]", "t.toml:1:10", "must be an array of arrays of 2 numbers"),
            ("points = 3", "t.toml:1:10", "must be an array of arrays of 2 numbers, not an integer"),
            ("points = [[0, 1], [1, 2], [nan, 3], [1, 4]]", "t.toml:1:10", "points[2] must be finite"),
            ("points = [[0, 1], [1, 2], [-0.5, 3], [1, 4]]", "t.toml:1:10", "points[2] has radius -0.5"),
            ("points = [[0, 1], [1, 2], [1, 2], [1, 4]]", "t.toml:1:10", "points[2] (y = 2) must be above points[1]"),
            ("points = [[0, 1], [1, 3], [1, 2], [1, 4], [0, 5]]", "t.toml:1:10", "must increase"),
            (
                "points = [[0, 3], [1, 2], [1, 3], [1, 4]]",
                "t.toml:1:10",
                "points[0] must differ in height from points[2]",
            ),
            (
                "points = [[0, 1], [1, 2], [1, 3], [1, 2]]",
                "t.toml:1:10",
                "points[3] must differ in height from points[1]",
            ),
            ("points = [[1, 1], [0, 2], [0, 3], [1, 4]]", "t.toml:1:10", "radius is 0 everywhere"),
            ("points = [[0, 1], [1e30, 2], [1, 3], [1, 4]]", "t.toml:1:10", "does not fit in single precision"),
            (
                "points = [[0, 0], [1, 1], [1, 1.000000000001], [1, 3], [0, 4]]",
                "t.toml:1:10",
                "heights too close together",
            ),
            ("points = [[0, 1], [1, 2], [1, 3], [1, 4]]\nopen = 1", "t.toml:2:8", "`open` must be true or false"),
        ] {
            let e = parsed(body).expect_err(body);
            assert!(e.starts_with(located) && e.contains(needle), "{body}: {e}");
        }
        // POV-Ray's control points may lie anywhere off the height two along
        assert!(parsed("points = [[0, 9], [1, 2], [1, 3], [0, -4]]").is_ok());
    }

    #[test]
    fn rough_cost_against_the_sphere() {
        // Random rays at a six-point profile and at the unit sphere, timed
        // (a rough figure: one run of an optimised test on a shared machine)
        let s = shape(&[[0.0, -1.2], [0.6, -0.9], [1.0, -0.2], [0.4, 0.4], [0.7, 0.9], [0.2, 1.4]], false);
        let mut next = rng(53);
        let rays: Vec<(Vec3, Vec3)> = (0..200_000)
            .map(|_| {
                let o = Vec3::new(next() as f32, next() as f32, next() as f32) * 4.0;
                let target = Vec3::new(next() as f32, next() as f32, next() as f32);
                (o, target - o)
            })
            .collect();
        let time = |f: &dyn Fn(Vec3, Vec3) -> u32| {
            let start = std::time::Instant::now();
            let hits: u32 = rays.iter().map(|&(o, d)| f(o, d)).sum();
            (start.elapsed().as_secs_f64(), hits)
        };
        let (t_sphere, h_sphere) = time(&|o, d| crate::shapes::sphere::intersect_sphere(o, d).count);
        let (t_sor, h_sor) = time(&|o, d| hit(&s, o, d).count);
        eprintln!(
            "FIGURE sor cost: rays={} sor_ns_per_ray={:.1} sphere_ns_per_ray={:.1} ratio={:.1} (crossings {h_sor} vs {h_sphere})",
            rays.len(),
            t_sor * 1e9 / rays.len() as f64,
            t_sphere * 1e9 / rays.len() as f64,
            t_sor / t_sphere
        );
        assert!(h_sor > 10_000);
    }
}
