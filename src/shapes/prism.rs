//! POV-Ray's prism: a closed outline in the xz plane, made of one or more
//! loops of linear, quadratic, cubic or Bezier spline segments, swept along
//! y from `height1` to `height2`. A solid (walls and two caps) unless it has
//! `FLAG_OPEN`, which drops the caps and leaves the walls an open surface.
//!
//! Twin: `shaders/shapes/prism.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "prism"
//! spline = "linear"     # optional: "linear", "quadratic", "cubic" or "bezier"
//! sweep = "linear"      # optional: "conic" is not supported
//! height1 = 0.0         # optional: the y range (swapped if height1 > height2)
//! height2 = 1.0         # optional
//! points = [[0, 0], [2, 0], [1, 1.5], [0, 0]]  # [x, z] pairs, one or more closed loops
//! open = false          # optional: no caps
//! ```
//!
//! # The splines, as POV-Ray 3.7 defines them
//! The points `P[0..n]` are `[x, z]` pairs, read one loop after another
//! (`source/core/shape/prism.cpp`, `Compute_Prism`, and the parser's
//! closure check). Two points are the same when both coordinates differ by
//! less than 1e-10 (POV-Ray's `EPSILON`); the loader then makes them
//! bitwise equal, so joints are shared exactly.
//! - **linear**: a loop starts at a point and ends at the next point equal
//!   to it; each pair of consecutive points is a straight segment. A loop
//!   needs at least 3 segments.
//! - **quadratic**: a loop is a control point `P[a]`, its first point
//!   `P[a+1]`, and points up to the next one equal to `P[a+1]`; segment `i`
//!   (for each `i` from `a` until `P[i+2]` closes the loop) runs from
//!   `P[i+1]` to `P[i+2]` as `B s^2 + C s + D` with `B = P[i]/2 - P[i+1] +
//!   P[i+2]/2`, `C = (P[i+2] - P[i])/2`, `D = P[i+1]`.
//! - **cubic** (Catmull-Rom): as the quadratic, plus one control point after
//!   the closing point; segment `i` runs from `P[i+1]` to `P[i+2]` as `A s^3
//!   + B s^2 + C s + D` with `A = (-P[i] + 3 P[i+1] - 3 P[i+2] + P[i+3])/2`,
//!   `B = P[i] - 5/2 P[i+1] + 2 P[i+2] - P[i+3]/2`, `C = (P[i+2] - P[i])/2`,
//!   `D = P[i+1]`.
//! - **bezier**: four points per segment, the cubic Bezier curve with those
//!   control points; a segment's first point is the previous one's last
//!   (the loop goes on) or else that previous point must close the loop
//!   (equal the first point of its loop's first segment).
//!
//! A loop that does not close is an error (POV-Ray closes a linear one with
//! a warning and drops a curved one). Like POV-Ray, `height1 > height2` is
//! swapped. `sweep = "conic"` (POV-Ray's `conic_sweep`) is refused as not
//! supported.
//!
//! # Object space and records
//! The points are object-space `(x, z)` and the prism spans `height1 <= y <=
//! height2`: the placement is the identity. Every segment is stored as its
//! control points in Bernstein (Bezier) form, rounded to f32 from the exact
//! f64 conversion: a linear segment as one `vec4` `(b0, b1)`, a quadratic
//! (`B s^2 + C s + D` is the quadratic Bezier `D`, `D + C/2`, `B + C + D`) as
//! two, `(b0, b1), (b2, b2)`, a cubic or Bezier one (Catmull-Rom's control
//! points `P[i+1]`, `P[i+1] + (P[i+2] - P[i])/6`, `P[i+2] - (P[i+3] -
//! P[i+1])/6`, `P[i+2]`) as two, `(b0, b1), (b2, b3)`, each point as `(x,
//! z)`. A segment's first and last control points are its end points,
//! bitwise the same as its neighbours'. `params = (segments, degree,
//! height1, height2)`, with the degree 1, 2 or 3 for all segments.
//!
//! # Intersection
//! The ray is moved to its closest approach to the origin
//! ([`ray_near_origin`]), so a distant one keeps the digits of the prism's
//! scale. Inside the outline is by the even-odd rule along the ray's own
//! projection onto the xz plane: from far behind, the projected line is
//! outside, and each crossing of a segment toggles inside and outside. So
//! for each segment the routine finds where the projected line crosses it
//! ([`prism_crossings`]): the signed side `g(s) = u x (B(s) - o)` of the
//! segment's points relative to the line is a polynomial of the segment's
//! degree with Bernstein coefficients `u x (b_i - o)`, and its roots in
//! `[0, 1]` are the crossings (a linear segment directly; curves through
//! the shared `poly_roots`, after skipping a segment whose control points
//! all lie on one side, whose curve then does too). The position along the
//! line, a polynomial too, gives each crossing's place. Crossings and cap
//! planes are placed in one frame, lengths along the unit direction from
//! the moved origin, so that they compare at the prism's own scale however
//! far the caller's origin is; a place becomes the caller's `t` only to
//! order the hits. With `t_in`, `t_out` where the line enters and leaves
//! the slab `height1 <= y <= height2`:
//! - a crossing with `t_in <= r < t_out` is a wall hit;
//! - the line crosses the cap plane at `t_in` inside the outline, a cap hit,
//!   when an odd number of crossings lie before `t_in`: the parity of a
//!   half-line from the cap point, back along the projected line; likewise
//!   at `t_out`;
//! - the solid's enter and leave tags are then dealt out in `t` order from
//!   the state at the origin: inside after an odd number of these wall and
//!   cap hits at `t <= 0`, the very ones the list drops as behind the
//!   origin, so the state and the list cannot disagree.
//!
//! So the solid's crossings come from one count, and enter and leave
//! alternate by construction along every ray, through rims, corners and
//! joints, from outside or inside. A ray with no xz motion (`|u_xz|^2 <
//! PRISM_MIN_XZ2`) meets only the caps: both where the one point `(x, z)`
//! of the ray is inside, by the parity of a half-line towards +x
//! (the same crossing routine, at the same call). A line crosses an outline
//! of `n` segments of degree `k` up to `n k` times; the first
//! [`MAX_SHAPE_HITS`](super::MAX_SHAPE_HITS) hits ahead of the origin are
//! reported, and the count decides the tags of those kept.
//!
//! # The half-open rule at joints
//! The side `g` of a point is "negative" or "not negative" (an exact 0 is
//! not negative), as `poly_roots` counts it, and a segment is crossed an odd
//! number of times exactly when its two ends fall in different classes.
//! The end points are bitwise shared with the neighbouring segments and
//! their sides computed by one expression, so a joint falls in the same
//! class for both segments: a line through a joint crosses it once (on one
//! side of it) or not at all (where the outline turns back there), never
//! twice and never not at all where it passes through. The solver's own
//! class at `s = 1` is that of its sum of power-basis coefficients, which
//! can round across zero where the line passes within rounding of the
//! joint; its root count then has the wrong parity, and the routine
//! corrects it at that end: it drops a last root within `PRISM_JOINT_TOL`
//! of 1 (a crossing that belongs to the next segment) or else adds one at
//! `s = 1` (a crossing the rounding hid). The class at `s = 0` is the
//! coefficient `g(0)` itself, exact. A tangency inside a segment is a touch
//! or two crossings (the solver reports sign changes only), so it leaves
//! the parity alone.
//!
//! # Parts and surface
//! Part 1 is the cap `y = height1` (normal -y), part 2 the cap `y =
//! height2` (+y), and part `3 + 2 j + f` the wall of segment `j`: normal
//! `(dz/ds, 0, -dx/ds)`, reversed when `f` is 1. The orientation comes from
//! the crossing itself: whether the ray enters or leaves there and which
//! way it crosses the segment, so the normal points out of the even-odd
//! inside whatever the loops' windings and overlaps. The surface record
//! projects the point onto the segment (the nearest of 17 samples, then
//! Gauss-Newton) and clamps its height to the slab; where the tangent
//! vanishes at an end (a Bezier handle on its end point), the normal is
//! that of the direction the curve leaves or arrives in.

use glam::{Vec2, Vec3, Vec4, Vec4Swizzles};

use super::poly::poly_roots;
use super::{
    cap_slab, hit_tag, ray_near_origin, tag_part, HitList, ShapeSurface, FLAG_OPEN, HIT_ENTER, HIT_LEAVE, HIT_OPEN,
};
use crate::math::{plane_uv, T_FAR};

/// The part of the cap at `y = height1`.
pub const PRISM_PART_BOTTOM: u32 = 1;
/// The part of the cap at `y = height2`.
pub const PRISM_PART_TOP: u32 = 2;
/// The part of the first segment's wall (see the module doc).
pub const PRISM_PART_WALL: u32 = 3;

/// Root tolerance in the segment parameter: 2^-22, about two f32 ulps of
/// the largest `s`.
const PRISM_ROOT_TOL: f32 = 1.0 / 4_194_304.0;

/// How near `s = 1` a root must be to be the one that rounding put on the
/// wrong side of a joint (see the module doc): the solver's roots are good
/// to `PRISM_ROOT_TOL`, and one that rounding moved across a joint lies
/// within a few ulps of it; a genuine root this close to a joint where the
/// classes disagree means the line grazes the joint, where either answer is
/// one a rounding of the input could give.
const PRISM_JOINT_TOL: f32 = 1.0 / 1024.0;

/// Below this `u.x^2 + u.z^2` (for the unit direction `u`) the ray is
/// taken as vertical: it moves less than 1e-12 across for each unit up, so
/// within any scene it stays on one `(x, z)` to far below an f32 ulp.
const PRISM_MIN_XZ2: f32 = 1.0e-24;

/// The samples along a curved segment from which the surface record's
/// projection starts (then Gauss-Newton steps).
const PRISM_PROJECT_SAMPLES: u32 = 16;
/// The Gauss-Newton steps of the projection (quadratic convergence: the
/// point is on the curve to within rounding, so the residual is nil).
const PRISM_PROJECT_STEPS: u32 = 4;

/// One segment's control points `b[0..=degree]` as `(x, z)`; the unused
/// ones repeat the last.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PrismSegment {
    /// The control points.
    pub b: [Vec2; 4],
}

/// Where a line crosses one segment.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PrismCrossings {
    /// How many crossings.
    pub count: u32,
    /// Their positions along the line, in units of the line's direction
    /// `u` times `|u|^2` (divide by `u . u` for the parameter), in
    /// increasing segment parameter.
    pub r: [f32; 4],
    /// Whether the first crossing takes the side `g` from negative to not
    /// negative (the segment crosses the line leftward); the crossings
    /// alternate from there.
    pub first_rising: bool,
}

/// Segment `j` of a prism of the given degree, from its records `data`.
pub fn prism_segment(data: &[Vec4], degree: u32, j: u32) -> PrismSegment {
    if degree == 1 {
        let e = data[j as usize];
        return PrismSegment { b: [e.xy(), e.zw(), e.zw(), e.zw()] };
    }
    let e0 = data[2 * j as usize];
    let e1 = data[2 * j as usize + 1];
    PrismSegment { b: [e0.xy(), e0.zw(), e1.xy(), e1.zw()] }
}

/// The position along the line `o + r u` of the point `p` (`(p - o) . u`)
/// and its side `u x (p - o)`: one expression for every control point, so
/// that a joint two segments share gets bitwise the same side in both.
pub fn prism_side(p: Vec2, o: Vec2, u: Vec2) -> Vec2 {
    let q = p - o;
    Vec2::new(q.x * u.x + q.y * u.y, u.x * q.y - u.y * q.x)
}

/// The point and the derivative at `s` of the Bezier curve of degree
/// `degree` with control points `b` (`(point, derivative)` as `xy`, `zw`),
/// by de Casteljau's steps in the form `a (1 - s) + b s`, exact at both
/// ends. The derivative is the hodograph's (the curve of the differences
/// `b[i + 1] - b[i]`), which keeps its digits where it nearly vanishes (by
/// a handle on an end point): the difference of two reduced points there
/// cancels to the rounding of the points.
pub fn prism_bezier(b: [Vec2; 4], degree: u32, s: f32) -> Vec4 {
    // Reduce the control points to the point
    let mut q = b;
    for k in 1..=degree {
        for i in 0..=(degree - k) as usize {
            q[i] = q[i] * (1.0 - s) + q[i + 1] * s;
        }
    }
    // Reduce the hodograph's control points to the derivative
    let mut h = [Vec2::ZERO; 3];
    for i in 0..degree as usize {
        h[i] = b[i + 1] - b[i];
    }
    for k in 1..degree {
        for i in 0..(degree - k) as usize {
            h[i] = h[i] * (1.0 - s) + h[i + 1] * s;
        }
    }
    let tangent = h[0] * degree as f32;
    Vec4::new(q[0].x, q[0].y, tangent.x, tangent.y)
}

/// Every crossing of the line `o + r u` (in the xz plane) with the segment
/// `seg` of degree `degree`, by the half-open rule of the module doc.
pub fn prism_crossings(seg: PrismSegment, degree: u32, o: Vec2, u: Vec2) -> PrismCrossings {
    // Take each control point's position along the line and side of it
    let mut w = [Vec2::ZERO; 4];
    let mut all_negative = true;
    let mut none_negative = true;
    for (i, &b) in seg.b.iter().enumerate().take(degree as usize + 1) {
        w[i] = prism_side(b, o, u);
        all_negative = all_negative && w[i].y < 0.0;
        none_negative = none_negative && w[i].y >= 0.0;
    }
    let g0 = w[0].y;
    let g1 = w[degree as usize].y;
    let mut c = PrismCrossings { count: 0, r: [0.0; 4], first_rising: g0 < 0.0 };
    // Skip a segment whose control points lie on one side: so does its curve
    if all_negative || none_negative {
        return c;
    }
    // Cross a straight segment where its ends' classes differ (they do, by the test above)
    if degree == 1 {
        let s = g0 / (g0 - g1);
        c.r[0] = w[0].x + s * (w[1].x - w[0].x);
        c.count = 1;
        return c;
    }
    // Solve the side's power-basis polynomial for its sign changes in [0, 1]
    let mut coeffs = [0.0f32; 7];
    if degree == 2 {
        coeffs[0] = g0;
        coeffs[1] = 2.0 * (w[1].y - w[0].y);
        coeffs[2] = (w[0].y - 2.0 * w[1].y) + w[2].y;
    } else {
        coeffs[0] = g0;
        coeffs[1] = 3.0 * (w[1].y - w[0].y);
        coeffs[2] = 3.0 * ((w[0].y - 2.0 * w[1].y) + w[2].y);
        coeffs[3] = (w[3].y - w[0].y) + 3.0 * (w[1].y - w[2].y);
    }
    let roots = poly_roots(&coeffs, degree, 0.0, 1.0, PRISM_ROOT_TOL);
    let mut s = [1.0f32; 4];
    let mut n = roots.count.min(3);
    s[..n as usize].copy_from_slice(&roots.t[..n as usize]);
    // Apply the half-open rule at s = 1: the parity must be that of the ends' own classes
    if (n % 2 == 1) != ((g0 < 0.0) != (g1 < 0.0)) {
        if n > 0 && s[n as usize - 1] > 1.0 - PRISM_JOINT_TOL {
            n -= 1;
        } else {
            s[n as usize] = 1.0;
            n += 1;
        }
    }
    // Place each crossing along the line
    for (k, &sk) in s.iter().enumerate().take(n as usize) {
        c.r[k] = prism_bezier(w, degree, sk).x;
    }
    c.count = n;
    c
}

/// Every crossing of the object-space ray `o + t d` with the prism whose
/// `params = (segments, degree, height1, height2)` and segment records
/// `data` (see the module doc), the first four ahead of the origin.
pub fn intersect_prism(o: Vec3, d: Vec3, params: Vec4, flags: u32, data: &[Vec4]) -> HitList {
    let mut hits = HitList::new();
    #[expect(clippy::cast_possible_truncation, reason = "whole numbers below 2^24 (validation)")]
    let (count, degree) = (params.x as u32, params.y as u32);
    let len2 = d.dot(d);
    if len2 == 0.0 {
        return hits;
    }
    let len = len2.sqrt();
    // Move the origin to the closest approach to the object's origin (see ray_near_origin)
    let near = ray_near_origin(o, d, len2);
    let oc = Vec2::new(near.oc.x, near.oc.z);
    let u = d / len;
    let u_xz = Vec2::new(u.x, u.z);
    let u2 = u_xz.dot(u_xz);
    // Find the span between the cap planes, as the walls' crossings, in lengths along u from there
    let slab = cap_slab(near.oc.y, u.y, params.z, params.w, PRISM_PART_BOTTOM, PRISM_PART_TOP);
    // Count the crossings before the cap planes, keeping those on the walls; a
    // crossing's t only orders the hits and says whether it is behind the origin
    let mut odd_before_in = false;
    let mut odd_before_out = false;
    let mut inside = false;
    // A vertical ray crosses no wall: it meets the caps where its one (x, z)
    // is inside, by the parity of the half-line from there towards +x. One
    // call of the crossing routine serves both (the GPU compiles it once)
    let vertical = u2 < PRISM_MIN_XZ2;
    let line = if vertical { Vec2::X } else { u_xz };
    let mut in_outline = false;
    for j in 0..count {
        let c = prism_crossings(prism_segment(data, degree, j), degree, oc, line);
        for k in 0..c.count as usize {
            if vertical {
                in_outline = in_outline != (c.r[k] > 0.0);
                continue;
            }
            let along = c.r[k] / u2;
            odd_before_in = odd_before_in != (along < slab.t_in);
            odd_before_out = odd_before_out != (along < slab.t_out);
            if along >= slab.t_in && along < slab.t_out {
                // Tag the wall with its segment and the crossing's direction, to orient below
                let t = near.t_c + along / len;
                let rising = c.first_rising != (k % 2 == 1);
                inside = inside != (t <= 0.0);
                hits.insert(t, hit_tag(PRISM_PART_WALL + 2 * j + rising as u32, HIT_OPEN));
            }
        }
    }
    if vertical {
        odd_before_in = in_outline;
        odd_before_out = in_outline;
    }
    if flags & FLAG_OPEN != 0 {
        // An open prism's walls keep their raw normal, which the renderer turns to the ray
        for i in 0..hits.count as usize {
            let part = tag_part(hits.tag[i]);
            hits.tag[i] = hit_tag(part - (part - PRISM_PART_WALL) % 2, HIT_OPEN);
        }
        return hits;
    }
    // Cross a cap plane where the parity of the crossings before it says inside
    if slab.t_in > -T_FAR && slab.t_in < T_FAR && odd_before_in {
        let t = near.t_c + slab.t_in / len;
        inside = inside != (t <= 0.0);
        hits.insert(t, hit_tag(slab.part_in, HIT_OPEN));
    }
    if slab.t_out > -T_FAR && slab.t_out < T_FAR && odd_before_out {
        let t = near.t_c + slab.t_out / len;
        inside = inside != (t <= 0.0);
        hits.insert(t, hit_tag(slab.part_out, HIT_OPEN));
    }
    // Deal out enter and leave in t order from the state at the origin (after the crossings behind it), orienting the walls
    for i in 0..hits.count as usize {
        let mut part = tag_part(hits.tag[i]);
        let kind = if inside { HIT_LEAVE } else { HIT_ENTER };
        if part >= PRISM_PART_WALL {
            // The raw normal points along the ray where the crossing rises: reversed entering there
            let rising = (part - PRISM_PART_WALL) % 2 == 1;
            part = part - (part - PRISM_PART_WALL) % 2 + ((kind == HIT_ENTER) == rising) as u32;
        }
        hits.tag[i] = hit_tag(part, kind);
        inside = !inside;
    }
    hits
}

/// The parameter of the point of segment `seg` nearest `p`: exact for a
/// straight one; for a curve the nearest of `PRISM_PROJECT_SAMPLES + 1`
/// samples, refined by Gauss-Newton steps.
pub fn prism_project(seg: PrismSegment, degree: u32, p: Vec2) -> f32 {
    if degree == 1 {
        let e = seg.b[1] - seg.b[0];
        return ((p - seg.b[0]).dot(e) / e.dot(e).max(f32::MIN_POSITIVE)).clamp(0.0, 1.0);
    }
    // Start from the nearest sample
    let mut s = 0.0;
    let mut best = f32::MAX;
    for k in 0..=PRISM_PROJECT_SAMPLES {
        let sk = k as f32 / PRISM_PROJECT_SAMPLES as f32;
        let q = prism_bezier(seg.b, degree, sk).xy() - p;
        if q.dot(q) < best {
            best = q.dot(q);
            s = sk;
        }
    }
    // Where the tangent vanishes at that sample (a handle on an end point), no step moves
    // and steps from nearby only halve the way: start where the curve's leading term
    // there, k r^2 (b2 - b0) at r = s from the start (k = 3 for a cubic, 1 for a
    // quadratic; likewise from the end), comes nearest p
    let start = prism_bezier(seg.b, degree, s).zw();
    if start.dot(start) == 0.0 {
        let k = if degree == 3 { 3.0 } else { 1.0 };
        let at_start = s < 0.5;
        let (end, e) = if at_start {
            (seg.b[0], seg.b[2] - seg.b[0])
        } else {
            (seg.b[degree as usize], seg.b[degree as usize - 2] - seg.b[degree as usize])
        };
        let r = ((p - end).dot(e) / (k * e.dot(e)).max(f32::MIN_POSITIVE)).max(0.0).sqrt().min(1.0);
        s = if at_start { r } else { 1.0 - r };
    }
    // Step to the stationary point of the distance, staying on the segment
    for _ in 0..PRISM_PROJECT_STEPS {
        let f = prism_bezier(seg.b, degree, s);
        let (q, tangent) = (f.xy() - p, f.zw());
        let tt = tangent.dot(tangent);
        if tt > 0.0 {
            s = (s - q.dot(tangent) / tt).clamp(0.0, 1.0);
        }
    }
    s
}

/// The surface coordinates of the prism at `p` on part `part`: on a wall u
/// the outline's parameter, from 0 at its first point to 1 at its last,
/// each of the `params.x` segments an equal share, and v the height from 0
/// at `height1` to 1 at `height2`; on a cap its plane's (see
/// `math::plane_uv`).
pub fn prism_uv(p: Vec3, part: u32, params: Vec4, data: &[Vec4]) -> Vec2 {
    if part < PRISM_PART_WALL {
        return plane_uv(p);
    }
    #[expect(clippy::cast_possible_truncation, reason = "the degree is 1, 2 or 3 (validation)")]
    let degree = params.y as u32;
    let j = (part - PRISM_PART_WALL) / 2;
    let seg = prism_segment(data, degree, j);
    let s = prism_project(seg, degree, Vec2::new(p.x, p.z));
    Vec2::new((j as f32 + s) / params.x, (p.y - params.z) / (params.w - params.z))
}

/// The surface record of a hit on part `part` (see the module doc) at the
/// object-space point `p`: a cap's point at its height with normal -y or
/// +y, or the wall's point projected onto its segment (the height clamped
/// to the slab) with the outward normal.
pub fn prism_surface(p: Vec3, part: u32, params: Vec4, data: &[Vec4]) -> ShapeSurface {
    if part == PRISM_PART_BOTTOM {
        return ShapeSurface { p: Vec3::new(p.x, params.z, p.z), n: Vec3::NEG_Y };
    }
    if part == PRISM_PART_TOP {
        return ShapeSurface { p: Vec3::new(p.x, params.w, p.z), n: Vec3::Y };
    }
    // Find the wall's segment and the point on it
    #[expect(clippy::cast_possible_truncation, reason = "the degree is 1, 2 or 3 (validation)")]
    let degree = params.y as u32;
    let j = (part - PRISM_PART_WALL) / 2;
    let seg = prism_segment(data, degree, j);
    let s = prism_project(seg, degree, Vec2::new(p.x, p.z));
    let f = prism_bezier(seg.b, degree, s);
    let mut tangent = f.zw();
    // Where the curve stops (a handle on an end point), take the direction it leaves or
    // arrives in: the chord to the next control point (the limit of the tangent, where a
    // chord along the curve would tilt by its curvature); elsewhere (a cusp) the chord around s
    if tangent.dot(tangent) == 0.0 && degree > 1 {
        if s == 0.0 {
            tangent = seg.b[2] - seg.b[0];
        } else if s == 1.0 {
            tangent = seg.b[degree as usize] - seg.b[degree as usize - 2];
        }
    }
    if tangent.dot(tangent) == 0.0 {
        let step = 1.0 / 256.0;
        tangent = prism_bezier(seg.b, degree, (s + step).min(1.0)).xy()
            - prism_bezier(seg.b, degree, (s - step).max(0.0)).xy();
    }
    let sign = if (part - PRISM_PART_WALL) % 2 == 1 { -1.0 } else { 1.0 };
    ShapeSurface {
        p: Vec3::new(f.x, p.y.clamp(params.z, params.w), f.y),
        n: Vec3::new(tangent.y, 0.0, -tangent.x) * sign,
    }
}

/// The prism as the scene file and the registry know it: its keys and how
/// they parse (POV-Ray's splines and loops), its records, bounds and CSG
/// capacity, the calls of its twins.
pub mod def {
    use std::ops::Range;

    use glam::{DMat4, DVec2, Vec2, Vec3, Vec4};

    use super::{intersect_prism, prism_surface, prism_uv};
    use crate::error::SceneError;
    use crate::math::{round_down, round_up, Aabb};
    use crate::shapes::{data_of, Shape, ShapeArgs, ShapeDef, FLAG_OPEN, SHAPE_PRISM};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "prism",
        keys: &["spline", "sweep", "height1", "height2", "points", "open"],
        parse,
        solid: true,
        bounds: |s| Some(bounds(s)),
        // A convex polygon is crossed at most twice; otherwise the first
        // four crossings, from inside leave-enter-leave-enter, make three
        csg_intervals: |s| if convex_polygon(s) { 1 } else { 3 },
        intersect: |prim, data, o, d| intersect_prism(o, d, prim.params, prim.flags, data_of(prim, data)),
        surface: |prim, data, p, part| prism_surface(p, part, prim.params, data_of(prim, data)),
        shading_normal: None,
        uv: |prim, data, p, part| prism_uv(p, part, prim.params, data_of(prim, data)),
        wgsl_file: "shapes/prism.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/prism.wgsl"),
        wgsl_intersect: "intersect_prism(o, d, params, flags, data_offset)",
        wgsl_surface: "prism_surface(p, part, params, data_offset)",
        wgsl_shading_normal: None,
        wgsl_uv: "prism_uv(p, part, params, data_offset)",
    };

    /// POV-Ray's tolerance for two points being the same (its `EPSILON`).
    pub const SAME_POINT: f64 = 1e-10;

    /// The most segments a prism may have: the count is stored as an f32,
    /// exact up to 2^24 (and the wall parts, `3 + 2 j + 1`, stay far below
    /// the 2^29 a tag holds).
    pub const MAX_SEGMENTS: usize = 1 << 24;

    /// How the points are joined (POV-Ray's `linear_spline`, ...).
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Spline {
        /// Straight segments between consecutive points.
        Linear,
        /// POV-Ray's quadratic spline: a leading control point per loop.
        Quadratic,
        /// Catmull-Rom: a leading and a trailing control point per loop.
        Cubic,
        /// Cubic Bezier curves, four points each.
        Bezier,
    }

    impl Spline {
        /// The scene file's names, in the order of the variants.
        pub const NAMES: [&'static str; 4] = ["linear", "quadratic", "cubic", "bezier"];

        /// The variant of index `i` in [`Spline::NAMES`].
        pub fn from_index(i: usize) -> Spline {
            [Spline::Linear, Spline::Quadratic, Spline::Cubic, Spline::Bezier][i.min(3)]
        }

        /// The degree of its segments.
        pub fn degree(self) -> u32 {
            match self {
                Spline::Linear => 1,
                Spline::Quadratic => 2,
                Spline::Cubic | Spline::Bezier => 3,
            }
        }
    }

    /// An outline in Bernstein form, in f64: each segment's control points
    /// `b[0..=degree]` (the unused ones repeat the last), loop after loop.
    #[derive(Clone, Debug, PartialEq)]
    pub struct Outline {
        /// The degree of every segment: 1, 2 or 3.
        pub degree: u32,
        /// The segments' control points.
        pub segments: Vec<[DVec2; 4]>,
        /// Each loop's segments, and the points it was read from.
        pub loops: Vec<(Range<usize>, Range<usize>)>,
    }

    /// Why points make no outline.
    #[derive(Clone, Debug, PartialEq)]
    pub enum OutlineProblem {
        /// Fewer points than the spline needs at all.
        TooFew {
            /// How many it needs.
            needed: usize,
        },
        /// A Bezier outline whose point count is not a multiple of four.
        NotFours,
        /// The loop from point `start` does not close.
        Open {
            /// The loop's first point.
            start: usize,
            /// The point it should return to.
            first: usize,
        },
        /// A cubic loop closes at its last point, with no control point after.
        NoTrailingControl {
            /// The closing point.
            close: usize,
        },
        /// A linear loop of fewer than 3 segments encloses nothing.
        Flat {
            /// The loop's first point.
            start: usize,
            /// Its closing point.
            close: usize,
        },
    }

    /// Whether POV-Ray takes `a` and `b` for the same point.
    fn same(a: DVec2, b: DVec2) -> bool {
        (a.x - b.x).abs() < SAME_POINT && (a.y - b.y).abs() < SAME_POINT
    }

    /// The outline the points `p` (as `(x, z)`) make under `spline`, read
    /// as POV-Ray does (see the module doc); points POV-Ray takes for the
    /// same are made equal.
    pub fn outline(spline: Spline, points: &[DVec2]) -> Result<Outline, OutlineProblem> {
        let mut p = points.to_vec();
        let n = p.len();
        let needed = match spline {
            Spline::Linear => 4,
            Spline::Quadratic => 5,
            Spline::Cubic => 6,
            Spline::Bezier => 4,
        };
        if n < needed {
            return Err(OutlineProblem::TooFew { needed });
        }
        let mut out = Outline { degree: spline.degree(), segments: Vec::new(), loops: Vec::new() };
        if spline == Spline::Bezier {
            if n % 4 != 0 {
                return Err(OutlineProblem::NotFours);
            }
            // A segment that does not start where the last one ended starts a loop; the last must close
            let mut loop_start = 0;
            for i in (4..=n).step_by(4) {
                let continues = i < n && same(p[i], p[i - 1]);
                if continues {
                    p[i] = p[i - 1];
                    continue;
                }
                if !same(p[i - 1], p[loop_start]) {
                    return Err(OutlineProblem::Open { start: loop_start, first: loop_start });
                }
                p[i - 1] = p[loop_start];
                let segments = out.segments.len()..out.segments.len() + (i - loop_start) / 4;
                for k in (loop_start..i).step_by(4) {
                    out.segments.push([p[k], p[k + 1], p[k + 2], p[k + 3]]);
                }
                out.loops.push((segments, loop_start..i));
                loop_start = i;
            }
            return Ok(out);
        }
        // The other splines: a loop's first curve point is its first point (linear) or its second
        let lead = usize::from(spline != Spline::Linear);
        let mut start = 0;
        while start < n {
            let first = start + lead;
            let close = (first + 1..n).find(|&i| first < n && same(p[i], p[first]));
            let Some(close) = close else {
                return Err(OutlineProblem::Open { start, first: first.min(n - 1) });
            };
            p[close] = p[first];
            let end = if spline == Spline::Cubic { close + 1 } else { close };
            if end >= n {
                return Err(OutlineProblem::NoTrailingControl { close });
            }
            if spline == Spline::Linear && close - start < 3 {
                return Err(OutlineProblem::Flat { start, close });
            }
            let first_segment = out.segments.len();
            for i in start..close - lead {
                out.segments.push(bernstein(spline, &p[i..]));
            }
            out.loops.push((first_segment..out.segments.len(), start..end + 1));
            start = end + 1;
        }
        Ok(out)
    }

    /// The Bernstein control points of the segment whose POV-Ray points
    /// start at `p[0]` (see the module doc for the conversions).
    fn bernstein(spline: Spline, p: &[DVec2]) -> [DVec2; 4] {
        match spline {
            Spline::Linear => [p[0], p[1], p[1], p[1]],
            Spline::Quadratic => [p[1], p[1] + (p[2] - p[0]) / 4.0, p[2], p[2]],
            Spline::Cubic => [p[1], p[1] + (p[2] - p[0]) / 6.0, p[2] - (p[3] - p[1]) / 6.0, p[2]],
            Spline::Bezier => [p[0], p[1], p[2], p[3]],
        }
    }

    /// The prism over `outline` from `height1` to `height2` (the lower
    /// first), with caps unless `open`.
    pub fn shape(outline: &Outline, height1: f32, height2: f32, open: bool) -> Shape {
        let mut data = Vec::new();
        for b in &outline.segments {
            let b: Vec<Vec2> = b.iter().map(|p| p.as_vec2()).collect();
            data.push(Vec4::new(b[0].x, b[0].y, b[1].x, b[1].y));
            if outline.degree > 1 {
                data.push(Vec4::new(b[2].x, b[2].y, b[3].x, b[3].y));
            }
        }
        let params = Vec4::new(outline.segments.len() as f32, outline.degree as f32, height1, height2);
        Shape { kind: SHAPE_PRISM, flags: if open { FLAG_OPEN } else { 0 }, params, data }
    }

    /// A stored prism's segments as f64 control points (what the f32
    /// routines see, exactly).
    pub fn stored_segments(s: &Shape) -> Vec<[DVec2; 4]> {
        #[expect(clippy::cast_possible_truncation, reason = "the degree is 1, 2 or 3 and the count below 2^24")]
        let (count, degree) = (s.params.x as u32, s.params.y as u32);
        (0..count)
            .map(|j| {
                let seg = super::prism_segment(&s.data, degree, j);
                seg.b.map(|p| p.as_dvec2())
            })
            .collect()
    }

    /// The range of one coordinate of a Bezier segment of degree `degree`
    /// with control values `w`: its ends and where its derivative (the
    /// hodograph, of degree `degree - 1`) vanishes inside.
    fn coordinate_range(w: [f64; 4], degree: u32) -> (f64, f64) {
        let last = w[degree as usize];
        let mut range = (w[0].min(last), w[0].max(last));
        let mut include = |s: f64| {
            if s > 0.0 && s < 1.0 {
                let v = bezier_f64(w, degree, s);
                range = (range.0.min(v), range.1.max(v));
            }
        };
        let h: Vec<f64> = (0..degree as usize).map(|i| w[i + 1] - w[i]).collect();
        if degree == 2 && h[0] != h[1] {
            include(h[0] / (h[0] - h[1]));
        }
        if degree == 3 {
            // h0 (1-s)^2 + 2 h1 s (1-s) + h2 s^2 = h0 + 2 (h1 - h0) s + (h0 - 2 h1 + h2) s^2
            let (a, b, c) = (h[0] - 2.0 * h[1] + h[2], 2.0 * (h[1] - h[0]), h[0]);
            if a.abs() > 1e-300 {
                let disc = b * b - 4.0 * a * c;
                if disc >= 0.0 {
                    include((-b - disc.sqrt()) / (2.0 * a));
                    include((-b + disc.sqrt()) / (2.0 * a));
                }
            } else if b != 0.0 {
                include(-c / b);
            }
        }
        range
    }

    /// The Bezier curve of degree `degree` with control values `w`, at
    /// `s`, in f64 (de Casteljau).
    pub fn bezier_f64(w: [f64; 4], degree: u32, s: f64) -> f64 {
        let mut q = w;
        for k in 1..=degree as usize {
            for i in 0..=degree as usize - k {
                q[i] = q[i] * (1.0 - s) + q[i + 1] * s;
            }
        }
        q[0]
    }

    /// The tight box of the stored curves (their ends and the critical
    /// points of each coordinate), rounded outward, over the slab.
    fn bounds(s: &Shape) -> Aabb {
        #[expect(clippy::cast_possible_truncation, reason = "the degree is 1, 2 or 3 (validation)")]
        let degree = s.params.y as u32;
        let (mut lo, mut hi) = (DVec2::INFINITY, DVec2::NEG_INFINITY);
        for b in stored_segments(s) {
            let x = coordinate_range(b.map(|p| p.x), degree);
            let z = coordinate_range(b.map(|p| p.y), degree);
            lo = lo.min(DVec2::new(x.0, z.0));
            hi = hi.max(DVec2::new(x.1, z.1));
        }
        Aabb::new(
            Vec3::new(round_down(lo.x), s.params.z, round_down(lo.y)),
            Vec3::new(round_up(hi.x), s.params.w, round_up(hi.y)),
        )
    }

    /// Whether the prism's outline is one convex polygon: straight segments
    /// forming one loop, turning one way, once round.
    pub fn convex_polygon(s: &Shape) -> bool {
        if s.params.y != 1.0 {
            return false;
        }
        let segments = stored_segments(s);
        let n = segments.len();
        let edges: Vec<DVec2> = segments.iter().map(|b| b[1] - b[0]).filter(|e| *e != DVec2::ZERO).collect();
        let one_loop = (0..n).all(|j| segments[j][1] == segments[(j + 1) % n][0]);
        if !one_loop || edges.len() < 3 {
            return false;
        }
        // Every turn the same way, and the turns adding up to one revolution
        let m = edges.len();
        let turns: Vec<f64> = (0..m).map(|i| edges[i].perp_dot(edges[(i + 1) % m])).collect();
        let one_way = turns.iter().all(|&c| c >= 0.0) || turns.iter().all(|&c| c <= 0.0);
        let total: f64 = (0..m).map(|i| edges[i].angle_to(edges[(i + 1) % m])).sum();
        one_way && (total.abs() - std::f64::consts::TAU).abs() < 1e-6
    }

    /// Its keys: the spline, the heights and the points, checked and read
    /// into an outline as POV-Ray reads them.
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the record's type; the heights were checked in f64")]
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let label = a.label;
        let spline = Spline::from_index(a.choice("spline", &Spline::NAMES)?.map_or(0, |(i, _)| i));
        if let Some((1, span)) = a.choice("sweep", &["linear", "conic"])? {
            return a
                .err(span, format!("{label}: sweep = \"conic\" is not supported yet: use \"linear\" (the default)"));
        }
        // The heights, finite and different, the lower first (POV-Ray swaps them)
        let mut height = [0.0, 1.0];
        for (k, key) in ["height1", "height2"].iter().enumerate() {
            if let Some((h, span)) = a.float(key)? {
                if !h.is_finite() {
                    return a.err(span, format!("{label}: {key} must be finite, not {h}"));
                }
                height[k] = h;
            }
        }
        let (h1, h2) = (height[0].min(height[1]) as f32, height[0].max(height[1]) as f32);
        if h1 == h2 {
            let at = a.span_of_any(&["height2", "height1"]);
            return a.err(at, format!("{label}: height1 and height2 must differ (both are {h1})"));
        }
        // The points, finite, into loops
        let Some((points, span)) = a.number_lists::<2>("points")? else {
            return a.err(a.span.clone(), format!("{label}: a prism needs `points`, [[x, z], ...]"));
        };
        if let Some(i) = points.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return a.err(span, format!("{label}: points[{i}] must be finite"));
        }
        let points: Vec<DVec2> = points.iter().map(|&p| DVec2::from(p)).collect();
        let name = Spline::NAMES[spline as usize];
        let outline = match outline(spline, &points) {
            Ok(o) => o,
            Err(problem) => return a.err(span, format!("{label}: {}", describe(problem, name, &points))),
        };
        if outline.segments.len() > MAX_SEGMENTS {
            return a.err(span, format!("{label}: a prism has at most {MAX_SEGMENTS} segments"));
        }
        Ok((shape(&outline, h1, h2, a.flag("open")?), DMat4::IDENTITY))
    }

    /// The message for an outline problem of a `name` spline.
    fn describe(problem: OutlineProblem, name: &str, points: &[DVec2]) -> String {
        let at = |i: usize| format!("points[{i}] = [{}, {}]", points[i].x, points[i].y);
        match problem {
            OutlineProblem::TooFew { needed } => {
                format!("a {name} prism needs at least {needed} points, not {}", points.len())
            }
            OutlineProblem::NotFours => {
                format!("a bezier prism takes four points per segment, so a multiple of 4, not {}", points.len())
            }
            OutlineProblem::Open { start, first } if name == "bezier" => format!(
                "the loop from points[{start}] does not close: its last segment must end at {} (or the next \
                 segment start where it ends)",
                at(first)
            ),
            OutlineProblem::Open { start, first } => format!(
                "the loop from points[{start}] does not close: no later point repeats its first curve point {}",
                at(first)
            ),
            OutlineProblem::NoTrailingControl { close } => format!(
                "the cubic loop closing at points[{close}] needs one more point after it, its last control point"
            ),
            OutlineProblem::Flat { start, close } => format!(
                "the loop from points[{start}] closes at points[{close}] after {} segments: a loop needs at least 3",
                close - start
            ),
        }
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::def::{outline, shape, stored_segments, OutlineProblem, Spline};
    use super::*;
    use crate::shapes::{tag_kind, Shape, MAX_SHAPE_HITS};
    use crate::testing::prism::PrismOracle;
    use glam::{DVec2, DVec3};

    // The reference's crossing kinds are the hit kinds (it sits below the shapes)
    const _: () = assert!(
        crate::testing::prism::HIT_LEAVE == HIT_LEAVE
            && crate::testing::prism::HIT_ENTER == HIT_ENTER
            && crate::testing::prism::HIT_OPEN == HIT_OPEN
    );

    /// A seeded stream of numbers in [-1, 1).
    fn rng(seed: u32) -> impl FnMut() -> f64 {
        let mut rng = crate::testing::Rng(seed);
        move || rng.signed_f64()
    }

    /// The hits of the object-space ray on the shape.
    fn hit(s: &Shape, o: Vec3, d: Vec3) -> HitList {
        intersect_prism(o, d, s.params, s.flags, &s.data)
    }

    /// The prism of `spline` over the POV-Ray `points`.
    fn prism(spline: Spline, points: &[[f64; 2]], h1: f32, h2: f32, open: bool) -> Shape {
        let points: Vec<DVec2> = points.iter().map(|&p| DVec2::from(p)).collect();
        shape(&outline(spline, &points).unwrap(), h1, h2, open)
    }

    /// The f64 reference of a stored prism (exactly its f32 control points).
    fn oracle(s: &Shape) -> PrismOracle {
        PrismOracle::from_records(s.params, s.flags & FLAG_OPEN != 0, &s.data)
    }

    /// POV-Ray's points for a closed loop through the knots `k` under
    /// `spline`: the loop closed (and, for the curves, its control points:
    /// the knot before for quadratic and cubic, the one after for cubic;
    /// Bezier handles a third of the way along each edge, pushed off it by
    /// `bulge` of its length, alternately out and in).
    fn loop_points(spline: Spline, k: &[DVec2], bulge: f64) -> Vec<[f64; 2]> {
        let m = k.len();
        let at = |i: usize| k[i % m].to_array();
        match spline {
            Spline::Linear => (0..=m).map(at).collect(),
            Spline::Quadratic => std::iter::once(at(m - 1)).chain((0..=m).map(at)).collect(),
            Spline::Cubic => std::iter::once(at(m - 1)).chain((0..=m + 1).map(at)).collect(),
            Spline::Bezier => (0..m)
                .flat_map(|i| {
                    let (a, b) = (k[i], k[(i + 1) % m]);
                    let off = (b - a).perp() * bulge * if i % 2 == 0 { 1.0 } else { -1.0 };
                    [a, a + (b - a) / 3.0 + off, a + (b - a) * 2.0 / 3.0 + off, b].map(|p| p.to_array())
                })
                .collect(),
        }
    }

    /// `n` knots of a star around `c`, radii between `r0` and `r1`.
    fn star(n: usize, r0: f64, r1: f64, c: DVec2, next: &mut impl FnMut() -> f64) -> Vec<DVec2> {
        (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * (k as f64 + 0.3 * next()) / n as f64;
                c + (r0 + (r1 - r0) * 0.5 * (next() + 1.0)) * DVec2::new(a.cos(), a.sin())
            })
            .collect()
    }

    /// A random prism of `spline`: a star outline with a star hole (wound
    /// either way), between random heights.
    fn random_prism(spline: Spline, next: &mut impl FnMut() -> f64) -> Shape {
        let outer = star(7, 1.0, 2.0, DVec2::ZERO, next);
        let mut hole = star(5, 0.25, 0.6, DVec2::new(next(), next()) * 0.2, next);
        if next() < 0.0 {
            hole.reverse();
        }
        let bulge = 0.2 * next();
        let mut points = loop_points(spline, &outer, bulge);
        points.extend(loop_points(spline, &hole, bulge));
        let h1 = (next() * 0.5) as f32;
        prism(spline, &points, h1, h1 + 0.5 + next().abs() as f32, false)
    }

    const SPLINES: [Spline; 4] = [Spline::Linear, Spline::Quadratic, Spline::Cubic, Spline::Bezier];

    #[test]
    fn a_square_prism_with_a_square_hole() {
        let square = |r: f64| [[-r, -r], [r, -r], [r, r], [-r, r], [-r, -r]];
        let mut points = square(2.0).to_vec();
        points.extend(square(1.0).iter().rev());
        let s = prism(Spline::Linear, &points, 0.0, 1.0, false);
        assert_eq!(s.params, Vec4::new(8.0, 1.0, 0.0, 1.0));
        // Edge-on along +x at mid-height: through the ring, the hole and the ring
        let h = hit(&s, Vec3::new(-3.0, 0.5, 0.25), Vec3::X);
        assert_eq!(h.count, 4);
        assert_eq!(h.t, [1.0, 2.0, 4.0, 5.0]);
        let kinds: Vec<u32> = h.tag.iter().map(|&t| tag_kind(t)).collect();
        assert_eq!(kinds, [HIT_ENTER, HIT_LEAVE, HIT_ENTER, HIT_LEAVE]);
        // Outward normals: -x entering the outer wall, +x leaving into the hole, ...
        let normals: Vec<Vec3> = (0..4)
            .map(|i| prism_surface(Vec3::new(-3.0 + h.t[i], 0.5, 0.25), tag_part(h.tag[i]), s.params, &s.data).n)
            .map(|n| n.normalize())
            .collect();
        assert_eq!(normals, [Vec3::NEG_X, Vec3::X, Vec3::NEG_X, Vec3::X]);
        // Straight down onto the ring: the top cap, then the bottom cap
        let h = hit(&s, Vec3::new(1.5, 3.0, -0.5), Vec3::NEG_Y * 2.0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 1.0, 1.5));
        assert_eq!((tag_part(h.tag[0]), tag_kind(h.tag[0])), (PRISM_PART_TOP, HIT_ENTER));
        assert_eq!((tag_part(h.tag[1]), tag_kind(h.tag[1])), (PRISM_PART_BOTTOM, HIT_LEAVE));
        assert_eq!(prism_surface(Vec3::new(1.5, 1.0, -0.5), PRISM_PART_TOP, s.params, &s.data).n, Vec3::Y);
        // Down the hole, and beside the prism: nothing
        assert_eq!(hit(&s, Vec3::new(0.5, 3.0, 0.5), Vec3::NEG_Y).count, 0);
        assert_eq!(hit(&s, Vec3::new(2.5, 3.0, 0.0), Vec3::NEG_Y).count, 0);
        // From inside the ring: leave through the cap above, or the wall ahead
        let h = hit(&s, Vec3::new(1.5, 0.25, 0.0), Vec3::Y);
        assert_eq!((h.count, h.t[0], tag_kind(h.tag[0]), tag_part(h.tag[0])), (1, 0.75, HIT_LEAVE, PRISM_PART_TOP));
        let h = hit(&s, Vec3::new(1.5, 0.25, 0.0), Vec3::X);
        assert_eq!((h.count, h.t[0], tag_kind(h.tag[0])), (1, 0.5, HIT_LEAVE));
        // Above the top, parallel to it: nothing; in the slab, parallel: the walls
        assert_eq!(hit(&s, Vec3::new(-3.0, 1.5, 0.0), Vec3::X).count, 0);
        assert_eq!(hit(&s, Vec3::new(-3.0, 1.0, 0.0), Vec3::X).count, 0);
        // Open: the walls only, open crossings
        let open = prism(Spline::Linear, &points, 0.0, 1.0, true);
        let h = hit(&open, Vec3::new(-3.0, 0.5, 0.25), Vec3::X);
        assert_eq!(h.count, 4);
        assert!(h.tag.iter().all(|&t| tag_kind(t) == HIT_OPEN));
        assert_eq!(hit(&open, Vec3::new(1.5, 3.0, -0.5), Vec3::NEG_Y).count, 0);
    }

    #[test]
    fn the_splines_are_povrays() {
        // The quadratic segment from P[i+1] to P[i+2] is B s^2 + C s + D
        let p = [DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.5), DVec2::new(2.0, 2.0), DVec2::new(-1.0, 3.0)];
        let (b, c, d) = (0.5 * p[0] - p[1] + 0.5 * p[2], 0.5 * (p[2] - p[0]), p[1]);
        let quad = outline(Spline::Quadratic, &[p[0], p[1], p[2], p[3], p[1]]).unwrap();
        let cubic = outline(Spline::Cubic, &[p[0], p[1], p[2], p[3], p[1], p[2]]).unwrap();
        let (a3, b3, c3, d3) = (
            (-p[0] + 3.0 * p[1] - 3.0 * p[2] + p[3]) * 0.5,
            p[0] - 2.5 * p[1] + 2.0 * p[2] - 0.5 * p[3],
            0.5 * (p[2] - p[0]),
            p[1],
        );
        for s in [0.0, 0.3, 0.71, 1.0] {
            let q = crate::testing::prism::bezier(&quad.segments[0], 2, s).0;
            assert!((q - (b * s * s + c * s + d)).length() < 1e-12, "quadratic at {s}");
            let q = crate::testing::prism::bezier(&cubic.segments[0], 3, s).0;
            assert!((q - (((a3 * s + b3) * s + c3) * s + d3)).length() < 1e-12, "cubic at {s}");
        }
        // Loops as POV-Ray reads them: segments and the points of each loop
        assert_eq!(quad.segments.len(), 3);
        assert_eq!(cubic.segments.len(), 3);
        let two = outline(Spline::Linear, &[p[0], p[1], p[2], p[0], p[1], p[2], p[3], p[1]]).unwrap();
        assert_eq!(two.loops, vec![(0..3, 0..4), (3..6, 4..8)]);
        // A closing point within 1e-10 is the same point, made exact
        let near = DVec2::new(1e-11, -1e-11);
        let o = outline(Spline::Linear, &[p[0], p[1], p[2], p[0] + near]).unwrap();
        assert_eq!(o.segments[2][1], p[0]);
        // A Bezier loop of one segment, and its joints checked
        let bez = [p[0], p[1], p[2], p[0]];
        assert_eq!(outline(Spline::Bezier, &bez).unwrap().segments.len(), 1);
        let broken = [p[0], p[1], p[2], p[3], p[2], p[1], p[1], p[0]];
        assert_eq!(outline(Spline::Bezier, &broken), Err(OutlineProblem::Open { start: 0, first: 0 }));
        assert_eq!(outline(Spline::Bezier, &bez[..3]), Err(OutlineProblem::TooFew { needed: 4 }));
        assert_eq!(
            outline(Spline::Linear, &[p[0], p[1], p[2], p[3]]),
            Err(OutlineProblem::Open { start: 0, first: 0 })
        );
        assert_eq!(
            outline(Spline::Cubic, &[p[0], p[1], p[2], p[3], p[0], p[1]]),
            Err(OutlineProblem::NoTrailingControl { close: 5 })
        );
    }

    #[test]
    fn matches_f64_on_seeded_random_rays() {
        let mut next = rng(5);
        let (mut max_t, mut max_n, mut rays, mut hit_rays, mut miss_rays, mut skipped) = (0.0f64, 0.0f64, 0, 0, 0, 0);
        for spline in SPLINES {
            for _ in 0..8 {
                let s = random_prism(spline, &mut next);
                let re = oracle(&s);
                assert_eq!(re.segments, stored_segments(&s), "the reference reads the records as the routines do");
                for k in 0..300 {
                    // From outside at the bounds, or one ray in three from a point inside
                    let mut o = DVec3::new(next() * 5.0, next() * 3.0 + 0.5, next() * 5.0);
                    if k % 3 == 0 {
                        o = DVec3::new(next() * 2.0, 0.5 * (re.h1 + re.h2) + next() * 0.2, next() * 2.0);
                    }
                    let target = DVec3::new(next() * 2.0, re.h1 + (re.h2 - re.h1) * (next() * 0.6 + 0.5), next() * 2.0);
                    // Directions of any length: t is the caller's
                    let d = (target - o) * (0.5 + next().abs());
                    let (of, df) = (o.as_vec3(), d.as_vec3());
                    let (o, d) = (of.as_dvec3(), df.as_dvec3());
                    let trace = re.trace(o, d);
                    if trace.margin < 1e-4 {
                        skipped += 1;
                        continue;
                    }
                    rays += 1;
                    let h = hit(&s, of, df);
                    let want = trace.hits.len().min(4);
                    assert_eq!(h.count as usize, want, "{spline:?} o {o} d {d}: {h:?} vs {:?}", trace.hits);
                    if want == 0 {
                        miss_rays += 1;
                        continue;
                    }
                    hit_rays += 1;
                    for (i, r) in trace.hits.iter().take(4).enumerate() {
                        // Relative to the distance, or to a unit of it from an origin nearer the surface
                        let err = (h.t[i] as f64 - r.t).abs() / r.t.max(1.0 / d.length());
                        assert!(err < 1e-4, "{spline:?} t {} vs {} (o {o} d {d})", h.t[i], r.t);
                        assert_eq!(tag_kind(h.tag[i]), r.kind, "{spline:?} o {o} d {d}: {h:?} vs {:?}", trace.hits);
                        max_t = max_t.max(err);
                        let n = prism_surface(of + h.t[i] * df, tag_part(h.tag[i]), s.params, &s.data).n;
                        let angle = n.as_dvec3().normalize().dot(r.n).clamp(-1.0, 1.0).acos();
                        assert!(angle < 1e-3, "{spline:?} normal off by {angle} at t {} (o {o} d {d})", r.t);
                        max_n = max_n.max(angle);
                    }
                }
            }
        }
        eprintln!("FIGURE prism: max_t_rel_err={max_t:e} max_normal_err={max_n:e} rays={rays}");
        eprintln!("(prism: {hit_rays} hit, {miss_rays} missed, {skipped} within 1e-4 of a change of topology skipped)");
        assert!(hit_rays > 3000 && miss_rays > 300, "hits {hit_rays} misses {miss_rays}");
        assert!(max_t < 1e-4 && max_n < 1e-3);
    }

    #[test]
    fn a_handle_on_an_end_point_keeps_the_normal() {
        // A Bezier loop whose first segment has its first handle on its start point: the
        // tangent vanishes there, and the curve leaves along b2 - b0
        let points = [[1.0, -1.0], [1.0, -1.0], [1.6, 0.8], [1.0, 1.0], [0.0, 0.5], [-1.0, 1.0], [1.0, -1.0]];
        let mut points: Vec<[f64; 2]> = points.to_vec();
        points.insert(4, [1.0, 1.0]);
        let s = prism(Spline::Bezier, &points, 0.0, 1.0, false);
        let re = oracle(&s);
        let mut max_n = 0.0f64;
        for r in [0.0, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2] {
            // The surface record of the curve's point at r (rounded to f32), against the exact normal there
            let q = re.at(0, r).0.as_vec2();
            let n = prism_surface(Vec3::new(q.x, 0.5, q.y), PRISM_PART_WALL, s.params, &s.data).n;
            let exact = re.wall_normal(0, r);
            let angle = n.as_dvec3().normalize().dot(DVec3::new(exact.x, 0.0, exact.y)).clamp(-1.0, 1.0).acos();
            // Within 1e-5: rounding the point to f32 moves s by up to half of itself at 1e-4,
            // where the normal turns by about s / 6
            assert!(angle < 1e-5, "at s = {r}: normal off by {angle}");
            max_n = max_n.max(angle);
        }
        eprintln!("FIGURE prism handle on an end point: max_normal_err={max_n:e}");
    }

    /// A point of the outline of `re` (a joint when `at_joint`), as f32.
    fn outline_point(re: &PrismOracle, next: &mut impl FnMut() -> f64, at_joint: bool) -> DVec2 {
        let j = ((next() + 1.0) * 0.5 * re.segments.len() as f64) as usize % re.segments.len();
        let s = if at_joint { 0.0 } else { (next() + 1.0) * 0.5 };
        re.at(j, s).0.as_vec2().as_dvec2()
    }

    #[test]
    fn enter_and_leave_alternate_from_outside_and_inside() {
        let mut next = rng(17);
        let (mut from_inside, mut from_outside, mut degenerate) = (0, 0, 0);
        for spline in SPLINES {
            for _ in 0..6 {
                let s = random_prism(spline, &mut next);
                let re = oracle(&s);
                for k in 0..2000 {
                    // Origins anywhere around the prism, aimed at a joint or a point of a
                    // wall (exactly, at f32), at a rim height or between; or level, or
                    // straight down, or exactly through the point along x; or anywhere
                    let mut o = DVec3::new(next() * 2.5, re.h1 + (re.h2 - re.h1) * (0.5 + next() * 0.8), next() * 2.5);
                    let q = outline_point(&re, &mut next, k % 2 == 0);
                    let y = match k % 5 {
                        0 => re.h1,
                        1 => re.h2,
                        _ => re.h1 + (re.h2 - re.h1) * (next() + 1.0) * 0.5,
                    };
                    let target = DVec3::new(q.x, y, q.y);
                    let d = match k % 7 {
                        0 => DVec3::new(next(), next(), next()),
                        1 => DVec3::new(next(), 0.0, next()),
                        2 => DVec3::NEG_Y,
                        3 => {
                            o.z = q.y;
                            DVec3::X * (q.x - o.x).signum()
                        }
                        _ => target - o,
                    };
                    let o = o.as_vec3().as_dvec3();
                    let depth = re.sd(o);
                    if depth.abs() < 1e-4 {
                        continue;
                    }
                    let (of, df) = (o.as_vec3(), d.as_vec3());
                    let inside = depth < 0.0;
                    let h = hit(&s, of, df);
                    // Enter and leave alternate, from the state at the origin
                    let first = if inside { HIT_LEAVE } else { HIT_ENTER };
                    for i in 0..h.count as usize {
                        let expected = if i % 2 == 0 { first } else { first ^ 1 };
                        assert_eq!(tag_kind(h.tag[i]), expected, "{spline:?} o {o} d {d}: {h:?}");
                        assert!(i == 0 || h.t[i] >= h.t[i - 1], "{spline:?} o {o} d {d}: {h:?}");
                    }
                    // And a list that is not cut short ends outside
                    if (h.count as usize) < MAX_SHAPE_HITS {
                        assert_eq!(h.count % 2 == 1, inside, "{spline:?} o {o} d {d}: {h:?}");
                    }
                    if inside {
                        from_inside += 1;
                    } else {
                        from_outside += 1;
                    }
                    degenerate += usize::from(re.trace(o, df.as_dvec3()).margin < 1e-6);
                }
            }
        }
        eprintln!(
            "FIGURE prism parity: rays_from_inside={from_inside} rays_from_outside={from_outside} \
             within_1e-6_of_a_change_of_topology={degenerate}"
        );
        assert!(from_inside > 5000 && from_outside > 5000 && degenerate > 1000);
    }

    #[test]
    fn normals_follow_non_uniform_scale_and_rotation() {
        use glam::{DMat3, DMat4, DQuat};
        let mut next = rng(23);
        let (mut checked, mut caps, mut max_n) = (0, 0, 0.0f64);
        for spline in SPLINES {
            for _ in 0..4 {
                let s = random_prism(spline, &mut next);
                let re = oracle(&s);
                for _ in 0..150 {
                    // Place the prism with a non-uniform scale, a rotation and a move
                    let axis = DVec3::new(next(), next(), next()).normalize();
                    let world_from_object = DMat4::from_scale_rotation_translation(
                        DVec3::new(1.0 + next().abs() * 2.0, 0.3 + next().abs(), 1.5 + next()),
                        DQuat::from_axis_angle(axis, next() * 3.0),
                        DVec3::new(next(), next(), next()) * 2.0,
                    );
                    let object_from_world = world_from_object.inverse();
                    let normal_from_object = DMat3::from_mat4(object_from_world).transpose();
                    // Shoot a world ray at a point near the placed prism
                    let aim = DVec3::new(next() * 2.0, re.h1 + (re.h2 - re.h1) * (next() + 1.0) * 0.5, next() * 2.0);
                    let target = world_from_object.transform_point3(aim);
                    let wo = target + DVec3::new(next(), next(), next()).normalize() * 12.0;
                    let wd = (target - wo).normalize();
                    let (o, d) = (
                        object_from_world.transform_point3(wo).as_vec3(),
                        object_from_world.transform_vector3(wd).as_vec3(),
                    );
                    let trace = re.trace(o.as_dvec3(), d.as_dvec3());
                    if trace.hits.is_empty() || trace.margin < 1e-4 {
                        continue;
                    }
                    let h = hit(&s, o, d);
                    assert!(h.count > 0, "{spline:?}: missed o {o} d {d}");
                    let n = prism_surface(o + h.t[0] * d, tag_part(h.tag[0]), s.params, &s.data).n;
                    let n = (normal_from_object * n.as_dvec3()).normalize();
                    // Reference: the gradient of the world signed distance by central differences
                    let p = o.as_dvec3() + trace.hits[0].t * d.as_dvec3();
                    let wp = world_from_object.transform_point3(p);
                    let world_sd = |x: DVec3| re.sd(object_from_world.transform_point3(x));
                    let eps = 1e-6;
                    let grad = DVec3::new(
                        world_sd(wp + DVec3::X * eps) - world_sd(wp - DVec3::X * eps),
                        world_sd(wp + DVec3::Y * eps) - world_sd(wp - DVec3::Y * eps),
                        world_sd(wp + DVec3::Z * eps) - world_sd(wp - DVec3::Z * eps),
                    )
                    .normalize();
                    let angle = n.dot(grad).clamp(-1.0, 1.0).acos();
                    assert!(angle < 2e-3, "{spline:?}: normal off by {angle} (o {o} d {d})");
                    max_n = max_n.max(angle);
                    checked += 1;
                    caps += usize::from(trace.hits[0].cap);
                }
            }
        }
        eprintln!("FIGURE prism transformed: max_normal_err={max_n:e} rays={checked} (on a cap: {caps})");
        assert!(checked > 600 && caps > 100 && checked - caps > 300, "{checked} hits, {caps} on caps");
    }
}
