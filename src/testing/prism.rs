//! The f64 reference of the prism (`shapes::prism`), for its unit tests and
//! `tests/prism.rs`: the exact solid (the even-odd inside of the outline,
//! swept between the heights) tested point by point, so that it shares no
//! bookkeeping with the f32 routine, which counts crossings along the ray.
//!
//! Each segment's side of a line, `g = d_xz x (B - o_xz)` for the ray's
//! projected line or `z - p.z` for the half-line of the inside test, is a
//! Bernstein polynomial of the segment's degree (at most 3) with
//! coefficients `g_i`, the sides of the control points. Its derivative, of
//! degree 2 at most, has closed-form roots: between them and the segment's
//! ends `g` is monotone, so each such piece holds a crossing exactly when
//! its ends fall in different classes (negative, not negative), found by
//! bisection, and no other. A tangent line's pair of crossings, however
//! close, lies on two pieces. Which of the candidate points (the wall
//! crossings and the two cap planes) are real crossings, entering or
//! leaving, is decided by the inside of the solid on each side of them,
//! tested at midpoints by the parity of a half-line towards +x.
//!
//! How close a ray comes to a change of topology, its *margin*, is the
//! smallest of: the distance from the projected line of each turn of `g`
//! (a critical point inside a segment, a joint where the outline turns
//! back across the line) and of the farthest control point of each segment
//! (a segment that runs along the line, wherever it crosses) between the
//! heights;
//! the distance of each crossing from the rims (its height's distance from
//! `height1` or `height2`, times the ray's horizontal fraction); the
//! distance along the ray from its origin to each crossing; and for a
//! vertical ray, the distance of its `(x, z)` from the outline. A segment
//! whose control points all lie farther than `PRUNE` of the outline's size
//! on one side of the line is skipped (its curve lies in their hull), so a
//! margin above that may miss the turns inside such segments.

use glam::{DVec2, DVec3, Vec4};

/// The kinds of a crossing, with the values of `shapes::HIT_LEAVE`,
/// `HIT_ENTER` and `HIT_OPEN` (this reference sits below the shapes it
/// checks, and `shapes::prism`'s tests assert that the values agree).
pub const HIT_LEAVE: u32 = 0;
/// See [`HIT_LEAVE`].
pub const HIT_ENTER: u32 = 1;
/// See [`HIT_LEAVE`].
pub const HIT_OPEN: u32 = 2;

/// Samples of each curved segment from which the distance test refines
/// its local minima.
const SAMPLES: usize = 32;

/// The distance from the line, as a fraction of the outline's size, beyond
/// which a segment is skipped: far above the margins the tests use.
const PRUNE: f64 = 0.01;

/// A prism in f64: segments of Bernstein control points `b[0..=degree]`,
/// the heights, and whether it is open.
#[derive(Clone, Debug)]
pub struct PrismOracle {
    /// The degree of every segment.
    pub degree: u32,
    /// Each segment's control points (the unused ones repeat the last).
    pub segments: Vec<[DVec2; 4]>,
    /// The lower height.
    pub h1: f64,
    /// The upper height.
    pub h2: f64,
    /// No caps: the walls are an open surface.
    pub open: bool,
}

/// One crossing of a ray with the reference prism.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OracleHit {
    /// The ray parameter.
    pub t: f64,
    /// [`HIT_ENTER`], [`HIT_LEAVE`] or [`HIT_OPEN`].
    pub kind: u32,
    /// The unit normal: outward for a solid, the segment's
    /// `(dz/ds, 0, -dx/ds)` direction for an open one.
    pub n: DVec3,
    /// Whether it is on a cap.
    pub cap: bool,
    /// The wall's segment and the crossing's parameter on it (`None` on a
    /// cap).
    pub segment: Option<(usize, f64)>,
}

/// The reference's answer for one ray.
#[derive(Clone, Debug, PartialEq)]
pub struct OracleTrace {
    /// Every crossing with `t > 0`, in order.
    pub hits: Vec<OracleHit>,
    /// How close the ray comes to a change of topology (see the module doc).
    pub margin: f64,
}

/// The Bezier curve of degree `degree` with control points `b` at `s` and
/// its derivative, in f64 (de Casteljau; the derivative from the
/// hodograph's control points `b[i + 1] - b[i]`, which keeps its digits
/// where it nearly vanishes by a handle on an end point).
pub fn bezier(b: &[DVec2; 4], degree: u32, s: f64) -> (DVec2, DVec2) {
    let n = degree as usize;
    let mut q = *b;
    for k in 1..=n {
        for i in 0..=n - k {
            q[i] = q[i] * (1.0 - s) + q[i + 1] * s;
        }
    }
    let mut h: Vec<DVec2> = (0..n).map(|i| b[i + 1] - b[i]).collect();
    for k in 1..n {
        for i in 0..n - k {
            h[i] = h[i] * (1.0 - s) + h[i + 1] * s;
        }
    }
    (q[0], h[0] * f64::from(degree))
}

impl PrismOracle {
    /// The reference of a stored prism, read from its records exactly as
    /// the f32 routines see them: `params = (segments, degree, height1,
    /// height2)`, and each segment's control points as `(x, z)` pairs, one
    /// `vec4` for a straight segment, two for a curved one.
    pub fn from_records(params: Vec4, open: bool, data: &[Vec4]) -> PrismOracle {
        #[expect(clippy::cast_possible_truncation, reason = "whole numbers below 2^24, as validation leaves them")]
        let (count, degree) = (params.x as usize, params.y as u32);
        let point = |v: Vec4, high: bool| {
            if high {
                DVec2::new(v.z.into(), v.w.into())
            } else {
                DVec2::new(v.x.into(), v.y.into())
            }
        };
        let segments = (0..count)
            .map(|j| {
                if degree == 1 {
                    let (b0, b1) = (point(data[j], false), point(data[j], true));
                    [b0, b1, b1, b1]
                } else {
                    let (e0, e1) = (data[2 * j], data[2 * j + 1]);
                    [point(e0, false), point(e0, true), point(e1, false), point(e1, true)]
                }
            })
            .collect();
        PrismOracle { degree, segments, h1: params.z.into(), h2: params.w.into(), open }
    }

    /// The point and derivative of segment `j` at `s`.
    pub fn at(&self, j: usize, s: f64) -> (DVec2, DVec2) {
        bezier(&self.segments[j], self.degree, s)
    }

    /// The control points of segment `j`, `b[0..=degree]`.
    fn controls(&self, j: usize) -> &[DVec2] {
        &self.segments[j][..=self.degree as usize]
    }

    /// The segments' loops: runs of segments each starting where the last
    /// ended.
    pub fn loops(&self) -> Vec<std::ops::Range<usize>> {
        let last = self.degree as usize;
        let mut loops = Vec::new();
        let mut start = 0;
        for j in 0..self.segments.len() {
            let next_joins = j + 1 < self.segments.len() && self.segments[j + 1][0] == self.segments[j][last];
            if !next_joins {
                loops.push(start..j + 1);
                start = j + 1;
            }
        }
        loops
    }

    /// The roots of `side` on segment `j` (whose control values are `w`),
    /// one per monotone piece whose ends fall in different classes.
    fn roots(&self, w: [f64; 4], side: &dyn Fn(f64) -> f64) -> Vec<f64> {
        let critical = critical_points(w, self.degree);
        let mut ends = vec![0.0];
        ends.extend(critical);
        ends.push(1.0);
        let mut roots = Vec::new();
        let mut fa = side(0.0);
        for k in 1..ends.len() {
            let fb = side(ends[k]);
            if (fa < 0.0) != (fb < 0.0) {
                roots.push(super::bisect64(side, ends[k - 1], ends[k]));
            }
            fa = fb;
        }
        roots
    }

    /// Whether `p` is inside the outline, by the parity of the crossings
    /// of the half-line from it towards +x.
    pub fn inside_outline(&self, p: DVec2) -> bool {
        let mut inside = false;
        for j in 0..self.segments.len() {
            // Skip a segment whose control points lie all above, all below or all left of p
            let b = self.controls(j);
            if b.iter().all(|q| q.y < p.y) || b.iter().all(|q| q.y >= p.y) || b.iter().all(|q| q.x <= p.x) {
                continue;
            }
            let mut w = [0.0; 4];
            for (i, q) in b.iter().enumerate() {
                w[i] = q.y - p.y;
            }
            for s in self.roots(w, &|s| self.at(j, s).0.y - p.y) {
                if self.at(j, s).0.x > p.x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// The parameter of the point of segment `j` nearest `p`, and its
    /// distance: the exact projection onto a straight segment; on a curve,
    /// each local minimum of the distance among `SAMPLES + 1` samples
    /// refined by golden-section search over the steps on both sides of it.
    pub fn project(&self, j: usize, p: DVec2) -> (f64, f64) {
        let b = self.controls(j);
        if self.degree == 1 {
            let e = b[1] - b[0];
            let s = ((p - b[0]).dot(e) / e.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
            return (s, (b[0] + s * e - p).length());
        }
        let dist = |s: f64| (self.at(j, s).0 - p).length();
        let step = 1.0 / SAMPLES as f64;
        let f: Vec<f64> = (0..=SAMPLES).map(|k| dist(k as f64 * step)).collect();
        let mut best = (0.0, f64::INFINITY);
        for k in 0..=SAMPLES {
            let left = k == 0 || f[k - 1] >= f[k];
            let right = k == SAMPLES || f[k + 1] >= f[k];
            if left && right {
                let a = k.saturating_sub(1) as f64 * step;
                let b = (k + 1).min(SAMPLES) as f64 * step;
                let m = golden_min(&dist, a, b);
                if m.1 < best.1 {
                    best = m;
                }
            }
        }
        best
    }

    /// The distance from `p` to the outline (see [`PrismOracle::project`]);
    /// a segment whose control points' box lies farther than the best so
    /// far is skipped (the curve is in it).
    pub fn outline_distance(&self, p: DVec2) -> f64 {
        let mut best = f64::INFINITY;
        for j in 0..self.segments.len() {
            let b = self.controls(j);
            let (lo, hi) = b.iter().fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), &q| (lo.min(q), hi.max(q)));
            if (p - p.clamp(lo, hi)).length() < best {
                best = best.min(self.project(j, p).1);
            }
        }
        best
    }

    /// The unit normal `(dz/ds, -dx/ds)` of segment `j`'s wall at `s`
    /// (as an `(x, z)` pair): at an end where a handle sits on the end
    /// point, the limit of the direction the curve leaves or arrives in.
    pub fn wall_normal(&self, j: usize, s: f64) -> DVec2 {
        let tangent = self.at(j, s.clamp(1e-12, 1.0 - 1e-12)).1;
        DVec2::new(tangent.y, -tangent.x).normalize()
    }

    /// Whether the point is inside the solid (strictly between the heights
    /// and inside the outline).
    pub fn inside(&self, p: DVec3) -> bool {
        p.y > self.h1 && p.y < self.h2 && self.inside_outline(DVec2::new(p.x, p.z))
    }

    /// The signed distance from `p` to the solid (negative inside): the
    /// extrusion of the outline's signed distance.
    pub fn sd(&self, p: DVec3) -> f64 {
        let q = DVec2::new(p.x, p.z);
        let d2 = self.outline_distance(q) * if self.inside_outline(q) { -1.0 } else { 1.0 };
        let dy = (p.y - 0.5 * (self.h1 + self.h2)).abs() - 0.5 * (self.h2 - self.h1);
        let w = DVec2::new(d2, dy);
        w.max_element().min(0.0) + w.max(DVec2::ZERO).length()
    }

    /// The distance from `p` to the surface: to the solid's boundary, or
    /// for an open prism to its walls.
    pub fn surface_distance(&self, p: DVec3) -> f64 {
        if !self.open {
            return self.sd(p).abs();
        }
        let beyond = (p.y - self.h2).max(self.h1 - p.y).max(0.0);
        self.outline_distance(DVec2::new(p.x, p.z)).hypot(beyond)
    }

    /// The crossings of the line `o + t d` with the walls' curves: `(t,
    /// segment, s)`, and how close the line comes to a turn of the side `g`
    /// (see the module doc) between the heights.
    fn line_crossings(&self, o: DVec3, d: DVec3) -> (Vec<(f64, usize, f64)>, f64) {
        let (o2, d2) = (DVec2::new(o.x, o.z), DVec2::new(d.x, d.z));
        let dd = d2.length_squared();
        let t_of = |p: DVec2| (p - o2).dot(d2) / dd;
        let between = |p: DVec2| {
            let y = o.y + t_of(p) * d.y;
            y >= self.h1 && y <= self.h2
        };
        let far = PRUNE * self.size() * dd.sqrt();
        // Take each control point's side of the line
        let n = self.degree as usize;
        let sides: Vec<[f64; 4]> = (0..self.segments.len())
            .map(|j| {
                let mut w = [0.0; 4];
                for (i, b) in self.controls(j).iter().enumerate() {
                    w[i] = d2.perp_dot(*b - o2);
                }
                w
            })
            .collect();
        let mut crossings = Vec::new();
        let mut tangency = f64::INFINITY;
        for l in self.loops() {
            for j in l.clone() {
                let w = sides[j];
                // A joint where the outline turns back across the line's direction
                let prev = if j == l.start { l.end - 1 } else { j - 1 };
                let arrive = first_nonzero((0..n).map(|i| sides[prev][n] - sides[prev][n - 1 - i]));
                let depart = first_nonzero((1..=n).map(|i| w[i] - w[0]));
                if arrive * depart < 0.0 && between(self.segments[j][0]) {
                    tangency = tangency.min(w[0].abs() / dd.sqrt());
                }
                // Skip a segment whose control points lie far on one side: so does its curve
                if w[..=n].iter().all(|&x| x > far) || w[..=n].iter().all(|&x| x < -far) {
                    continue;
                }
                let side = |s: f64| d2.perp_dot(self.at(j, s).0 - o2);
                for s in self.roots(w, &side) {
                    crossings.push((t_of(self.at(j, s).0), j, s));
                }
                // A segment all of whose control points lie near the line, so all
                // of its curve does: the line runs along it (a straight wall
                // nearly along the ray), and where it crosses is anywhere on it
                let (a, b) = (self.segments[j][0], self.segments[j][n]);
                let (ya, yb) = (o.y + t_of(a) * d.y, o.y + t_of(b) * d.y);
                if ya.min(yb) <= self.h2 && ya.max(yb) >= self.h1 {
                    let along = w[..=n].iter().fold(0.0f64, |m, &x| m.max(x.abs()));
                    tangency = tangency.min(along / dd.sqrt());
                }
                // The turns inside the segment
                let critical = critical_points(w, self.degree);
                for s in critical {
                    if between(self.at(j, s).0) {
                        tangency = tangency.min(side(s).abs() / dd.sqrt());
                    }
                }
            }
        }
        crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
        (crossings, tangency)
    }

    /// The size of the outline: the diagonal of its control points' box.
    pub fn size(&self) -> f64 {
        let (lo, hi) = self
            .segments
            .iter()
            .flatten()
            .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        (hi - lo).length()
    }

    /// The reference's crossings of the ray `o + t d` (t > 0) and its margin.
    pub fn trace(&self, o: DVec3, d: DVec3) -> OracleTrace {
        let len = d.length();
        let dxz = DVec2::new(d.x, d.z).length();
        let mut margin = f64::INFINITY;
        // The candidates: wall crossings between the heights, and the cap planes
        let mut candidates: Vec<(f64, Option<(usize, f64)>)> = Vec::new();
        if dxz == 0.0 {
            margin = margin.min(self.outline_distance(DVec2::new(o.x, o.z)));
        } else {
            let (crossings, tangency) = self.line_crossings(o, d);
            margin = margin.min(tangency);
            for (t, j, s) in crossings {
                let y = o.y + t * d.y;
                margin = margin.min((y - self.h1).abs().min((y - self.h2).abs()) * dxz / len);
                if y >= self.h1 && y <= self.h2 {
                    candidates.push((t, Some((j, s))));
                }
            }
        }
        if d.y != 0.0 && !self.open {
            candidates.push(((self.h1 - o.y) / d.y, None));
            candidates.push(((self.h2 - o.y) / d.y, None));
        }
        candidates.retain(|c| c.0 > 0.0);
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut hits = Vec::new();
        if self.open {
            for (t, c) in candidates {
                let (j, s) = c.expect("an open prism has wall candidates only");
                margin = margin.min(t * len);
                let n = self.wall_normal(j, s);
                let n = DVec3::new(n.x, 0.0, n.y);
                hits.push(OracleHit { t, kind: HIT_OPEN, n, cap: false, segment: Some((j, s)) });
            }
            return OracleTrace { hits, margin };
        }
        // Keep the candidates where the inside changes, tested between them
        let mut inside = self.inside(o + 0.5 * candidates.first().map_or(1.0, |c| c.0) * d);
        for (i, &(t, c)) in candidates.iter().enumerate() {
            let next = candidates.get(i + 1).map_or(t + 1.0 + t, |c| c.0);
            let after = self.inside(o + 0.5 * (t + next) * d);
            if after == inside {
                continue;
            }
            margin = margin.min(t * len);
            let kind = if after { HIT_ENTER } else { HIT_LEAVE };
            let n = match c {
                Some((j, s)) => {
                    let n = self.wall_normal(j, s);
                    let n = DVec3::new(n.x, 0.0, n.y);
                    // Outward: against the ray entering, along it leaving
                    let along = n.dot(d) > 0.0;
                    if along == after {
                        -n
                    } else {
                        n
                    }
                }
                None => {
                    let y = o.y + t * d.y;
                    let top = (y - self.h2).abs() < (y - self.h1).abs();
                    if top {
                        DVec3::Y
                    } else {
                        DVec3::NEG_Y
                    }
                }
            };
            hits.push(OracleHit { t, kind, n, cap: c.is_none(), segment: c });
            inside = after;
        }
        OracleTrace { hits, margin }
    }

    /// How deep the ray `o + t d` reaches into the solid: the largest
    /// distance to the surface at the middle of one of the inside spans of
    /// `trace` (0 when it has none).
    pub fn depth(&self, o: DVec3, d: DVec3, trace: &OracleTrace) -> f64 {
        let mut deepest = 0.0f64;
        let mut start = if trace.hits.first().is_some_and(|h| h.kind == HIT_LEAVE) { Some(0.0) } else { None };
        for h in &trace.hits {
            match (h.kind, start) {
                (HIT_ENTER, _) => start = Some(h.t),
                (HIT_LEAVE, Some(a)) => {
                    deepest = deepest.max(-self.sd(o + 0.5 * (a + h.t) * d));
                    start = None;
                }
                _ => {}
            }
        }
        deepest
    }
}

/// The minimum of `f` on `[a, b]` by golden-section search (the argument
/// and the value; the ends count too).
fn golden_min(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    let (mut c, mut e) = (b - ratio * (b - a), a + ratio * (b - a));
    let (mut fc, mut fe) = (f(c), f(e));
    for _ in 0..60 {
        if fc < fe {
            b = e;
            (e, fe) = (c, fc);
            c = b - ratio * (b - a);
            fc = f(c);
        } else {
            a = c;
            (c, fc) = (e, fe);
            e = a + ratio * (b - a);
            fe = f(e);
        }
    }
    let mut best = (0.5 * (a + b), f(0.5 * (a + b)));
    for x in [a, b] {
        let v = f(x);
        if v < best.1 {
            best = (x, v);
        }
    }
    best
}

/// The first of `values` that is not 0 (0 when all are): the sign of a
/// polynomial's change away from an end where its first derivatives vanish.
fn first_nonzero(values: impl Iterator<Item = f64>) -> f64 {
    values.into_iter().find(|&v| v != 0.0).unwrap_or(0.0)
}

/// Where in `(0, 1)` the derivative of the Bernstein polynomial of degree
/// `degree` with coefficients `w` vanishes, in increasing order (none where
/// it vanishes everywhere: the polynomial is constant). Its own Bernstein
/// coefficients are the differences `h_i = w_{i+1} - w_i` (times the
/// degree); its quadratic is solved in the stable form.
fn critical_points(w: [f64; 4], degree: u32) -> Vec<f64> {
    let h: Vec<f64> = (0..degree as usize).map(|i| w[i + 1] - w[i]).collect();
    let mut roots = Vec::new();
    if degree == 2 && h[0] != h[1] {
        roots.push(h[0] / (h[0] - h[1]));
    }
    if degree == 3 {
        // h0 (1-s)^2 + 2 h1 s (1-s) + h2 s^2 = a s^2 + b s + c
        let (a, b, c) = (h[0] - 2.0 * h[1] + h[2], 2.0 * (h[1] - h[0]), h[0]);
        if a == 0.0 {
            if b != 0.0 {
                roots.push(-c / b);
            }
        } else {
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                let q = -0.5 * (b + disc.sqrt().copysign(b));
                roots.push(q / a);
                if q != 0.0 {
                    roots.push(c / q);
                }
            }
        }
    }
    roots.retain(|&s| s > 0.0 && s < 1.0);
    roots.sort_by(f64::total_cmp);
    roots
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference of straight loops through the given corners.
    fn polygons(loops: &[&[[f64; 2]]], h1: f64, h2: f64) -> PrismOracle {
        let mut segments = Vec::new();
        for l in loops {
            for i in 0..l.len() {
                let (a, b) = (DVec2::from(l[i]), DVec2::from(l[(i + 1) % l.len()]));
                segments.push([a, b, b, b]);
            }
        }
        PrismOracle { degree: 1, segments, h1, h2, open: false }
    }

    #[test]
    fn the_reference_agrees_with_closed_forms() {
        // A square ring, level along +x through it: enter, leave, enter, leave
        let ring = polygons(
            &[
                &[[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]],
                &[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
            ],
            0.0,
            1.0,
        );
        let trace = ring.trace(DVec3::new(-3.0, 0.5, 0.25), DVec3::X);
        let t: Vec<f64> = trace.hits.iter().map(|h| h.t).collect();
        let kinds: Vec<u32> = trace.hits.iter().map(|h| h.kind).collect();
        let normals: Vec<DVec3> = trace.hits.iter().map(|h| h.n).collect();
        assert_eq!(t, [1.0, 2.0, 4.0, 5.0]);
        assert_eq!(kinds, [HIT_ENTER, HIT_LEAVE, HIT_ENTER, HIT_LEAVE]);
        assert_eq!(normals, [DVec3::NEG_X, DVec3::X, DVec3::NEG_X, DVec3::X]);
        // Its margin: the rims, half a unit above and below (the walls along the ray are farther)
        assert_eq!(trace.margin, 0.5);
        // Straight down onto the ring: the top cap, then the bottom one; the margin is the
        // distance to the outline
        let trace = ring.trace(DVec3::new(1.5, 3.0, 0.2), DVec3::NEG_Y);
        assert_eq!(
            trace.hits.iter().map(|h| (h.t, h.cap, h.n)).collect::<Vec<_>>(),
            [(2.0, true, DVec3::Y), (3.0, true, DVec3::NEG_Y)]
        );
        assert_eq!(trace.margin, 0.5);
        assert!(ring.inside(DVec3::new(1.5, 0.5, 0.0)) && !ring.inside(DVec3::new(0.5, 0.5, 0.0)));
        assert!((ring.sd(DVec3::new(1.5, 0.5, 0.0)) + 0.5).abs() < 1e-12);
        assert!((ring.sd(DVec3::new(3.0, 2.0, 3.0)) - 3f64.sqrt()).abs() < 1e-12);
        // A diamond, level just below its top corner: the corner turns the outline back
        let diamond = polygons(&[&[[2.0, 0.0], [0.0, 2.0], [-2.0, 0.0], [0.0, -2.0]]], 0.0, 1.0);
        let trace = diamond.trace(DVec3::new(-3.0, 0.5, 1.875), DVec3::X);
        assert_eq!(trace.hits.iter().map(|h| h.t).collect::<Vec<_>>(), [2.875, 3.125]);
        assert_eq!(trace.margin, 0.125);
        // A parabola z = x^2 closed by a straight (degree-2) segment at z = 1
        let cup = PrismOracle {
            degree: 2,
            segments: vec![
                [DVec2::new(-1.0, 1.0), DVec2::new(0.0, -1.0), DVec2::new(1.0, 1.0), DVec2::new(1.0, 1.0)],
                [DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0), DVec2::new(-1.0, 1.0), DVec2::new(-1.0, 1.0)],
            ],
            h1: 0.0,
            h2: 1.0,
            open: false,
        };
        // The distance from (0, 1) to the parabola alone: the minimum of x^2 + (x^2 - 1)^2, at x^2 = 1/2
        let parabola = PrismOracle { segments: cup.segments[..1].to_vec(), ..cup.clone() };
        assert!((parabola.outline_distance(DVec2::new(0.0, 1.0)) - 0.75f64.sqrt()).abs() < 1e-12);
        assert!((cup.outline_distance(DVec2::new(0.0, 0.5)) - 0.5).abs() < 1e-12);
        // Level rays tangent to its bottom from 0.01 inside and outside: a pair of crossings or none
        let trace = cup.trace(DVec3::new(-2.0, 0.5, 0.01), DVec3::X);
        assert_eq!(trace.hits.len(), 2);
        assert!((trace.hits[0].t - 1.9).abs() < 1e-12 && (trace.hits[1].t - 2.1).abs() < 1e-12);
        assert!((trace.margin - 0.01).abs() < 1e-15);
        let trace = cup.trace(DVec3::new(-2.0, 0.5, -0.01), DVec3::X);
        assert!(trace.hits.is_empty());
        assert!((trace.margin - 0.01).abs() < 1e-15);
        // A line 10^-9 from tangency still finds both crossings, however close
        let trace = cup.trace(DVec3::new(-2.0, 0.5, 1e-9), DVec3::X);
        assert_eq!(trace.hits.len(), 2);
        assert!((trace.hits[1].t - trace.hits[0].t - 2.0 * 1e-9f64.sqrt()).abs() < 1e-12);
    }
}
