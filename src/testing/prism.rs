//! The f64 reference of the prism (`shapes::prism`), for its unit tests and
//! `tests/prism.rs`: the exact solid (the even-odd inside of the outline,
//! swept between the heights) tested point by point, so that it shares no
//! bookkeeping with the f32 routine, which counts crossings along the ray.
//!
//! A ray's crossings come from dense sampling of each segment's side of the
//! ray's projected line, `g = d_xz x (B - o_xz)`, with bisection of every
//! sign change, and golden-section refinement of every turn of `g` between
//! samples (which finds the pairs of crossings a tangent ray makes within
//! one sample step). Which of the candidate points (these crossings and the
//! two cap planes) are real crossings, entering or leaving, is decided by
//! the inside of the solid on each side of them, tested at midpoints by
//! the parity of a half-line towards +x.
//!
//! How close a ray comes to a change of topology, its *margin*, is the
//! smallest of: the distance from the projected line of each refined turn
//! of `g` (a tangency, or a corner where the outline turns back) between the
//! heights; the distance of each crossing from the rims (its height's
//! distance from `height1` or `height2`, times the ray's horizontal
//! fraction); the distance along the ray from its origin to each crossing;
//! and for a vertical ray, the distance of its `(x, z)` from the outline.

use glam::{DVec2, DVec3};

use crate::shapes::{HIT_ENTER, HIT_LEAVE, HIT_OPEN};

/// Samples of each segment's side of the line (and of each segment for
/// the inside and distance tests).
const SAMPLES: usize = 64;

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
    /// `HIT_ENTER`, `HIT_LEAVE` or `HIT_OPEN`.
    pub kind: u32,
    /// The unit normal: outward for a solid, the segment's
    /// `(dz/ds, 0, -dx/ds)` direction for an open one.
    pub n: DVec3,
    /// Whether it is on a cap.
    pub cap: bool,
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
/// its derivative, in f64 (de Casteljau).
pub fn bezier(b: &[DVec2; 4], degree: u32, s: f64) -> (DVec2, DVec2) {
    let mut q = *b;
    let n = degree as usize;
    for k in 1..n {
        for i in 0..=n - k {
            q[i] = q[i] * (1.0 - s) + q[i + 1] * s;
        }
    }
    (q[0] * (1.0 - s) + q[1] * s, (q[1] - q[0]) * f64::from(degree))
}

impl PrismOracle {
    /// The point and derivative of segment `j` at `s`.
    fn at(&self, j: usize, s: f64) -> (DVec2, DVec2) {
        bezier(&self.segments[j], self.degree, s)
    }

    /// The segments' loops: runs of segments each starting where the last
    /// ended.
    fn loops(&self) -> Vec<std::ops::Range<usize>> {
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

    /// Whether `p` is inside the outline, by the parity of the crossings
    /// of the half-line from it towards +x (sampled, with bisection).
    pub fn inside_outline(&self, p: DVec2) -> bool {
        let mut inside = false;
        for j in 0..self.segments.len() {
            let side = |s: f64| self.at(j, s).0.y - p.y;
            let mut s0 = 0.0;
            let mut f0 = side(0.0);
            for k in 1..=SAMPLES {
                let s1 = k as f64 / SAMPLES as f64;
                let f1 = side(s1);
                if (f0 < 0.0) != (f1 < 0.0) {
                    let s = bisect(&side, s0, s1, f0 < 0.0);
                    if self.at(j, s).0.x > p.x {
                        inside = !inside;
                    }
                }
                (s0, f0) = (s1, f1);
            }
        }
        inside
    }

    /// The distance from `p` to the outline.
    pub fn outline_distance(&self, p: DVec2) -> f64 {
        let mut best = f64::INFINITY;
        for j in 0..self.segments.len() {
            let dist = |s: f64| (self.at(j, s).0 - p).length();
            for k in 0..SAMPLES {
                let (a, b) = (k as f64 / SAMPLES as f64, (k + 1) as f64 / SAMPLES as f64);
                best = best.min(dist(golden_min(&dist, a, b).0));
            }
        }
        best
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

    /// The crossings of the line `o + t d` with the walls' curves: `(t,
    /// segment, s)`, and how close the line comes to a tangency between the
    /// heights.
    fn line_crossings(&self, o: DVec3, d: DVec3) -> (Vec<(f64, usize, f64)>, f64) {
        let (o2, d2) = (DVec2::new(o.x, o.z), DVec2::new(d.x, d.z));
        let dd = d2.length_squared();
        let t_of = |p: DVec2| (p - o2).dot(d2) / dd;
        let mut crossings = Vec::new();
        let mut tangency = f64::INFINITY;
        for l in self.loops() {
            // Walk the loop by one parameter, sigma in [0, segments), continuous across joints
            let n = l.len();
            let seg = |sigma: f64| {
                let k = (sigma.floor().max(0.0) as usize).min(n - 1);
                (l.start + k, sigma - k as f64)
            };
            let side = |sigma: f64| {
                let (j, s) = seg(sigma);
                d2.perp_dot(self.at(j, s).0 - o2)
            };
            let m = n * SAMPLES;
            let sigma_of = |i: usize| (i % m) as f64 / SAMPLES as f64;
            let f: Vec<f64> = (0..m).map(|i| side(sigma_of(i))).collect();
            let push = |a: f64, b: f64, crossings: &mut Vec<(f64, usize, f64)>| {
                let r = bisect(&side, a, b, side(a) < 0.0);
                let (j, s) = seg(r);
                crossings.push((t_of(self.at(j, s).0), j, s));
            };
            for i in 0..m {
                let (fp, fi, fn_) = (f[(i + m - 1) % m], f[i], f[(i + 1) % m]);
                // The step to the next sample (which ends the loop at its start)
                let (a, b) = (i as f64 / SAMPLES as f64, (i + 1) as f64 / SAMPLES as f64);
                let b_end = if i + 1 == m { b - 1e-300 } else { b };
                if (fi < 0.0) != (fn_ < 0.0) {
                    push(a, b_end, &mut crossings);
                }
                // A turn of the side at this sample: refine it between its neighbours
                if (fi - fp) * (fn_ - fi) < 0.0 {
                    let sign = if fi < fp { 1.0 } else { -1.0 };
                    let lo = if i == 0 { 0.0 } else { (i - 1) as f64 / SAMPLES as f64 };
                    let hi = b_end;
                    let (x, v) = golden_min(&|x| sign * side(x), lo, hi);
                    let fx = sign * v;
                    let (j, s) = seg(x);
                    let y = o.y + t_of(self.at(j, s).0) * d.y;
                    if y >= self.h1 && y <= self.h2 {
                        tangency = tangency.min(fx.abs() / dd.sqrt());
                    }
                    // A pair of crossings hidden between three samples of one class
                    let class = fi < 0.0;
                    if (fx < 0.0) != class && (fp < 0.0) == class && (fn_ < 0.0) == class && x > lo && x < hi {
                        if x < a {
                            push(lo, x, &mut crossings);
                            push(x, a, &mut crossings);
                        } else {
                            push(a, x, &mut crossings);
                            push(x, hi, &mut crossings);
                        }
                    }
                }
            }
        }
        crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
        (crossings, tangency)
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
                let tangent = self.at(j, s).1;
                let n = DVec3::new(tangent.y, 0.0, -tangent.x).normalize();
                hits.push(OracleHit { t, kind: HIT_OPEN, n, cap: false });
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
            let (n, cap) = match c {
                Some((j, s)) => {
                    let tangent = self.at(j, s).1;
                    let n = DVec3::new(tangent.y, 0.0, -tangent.x).normalize();
                    // Outward: against the ray entering, along it leaving
                    let along = n.dot(d) > 0.0;
                    (if along == after { -n } else { n }, false)
                }
                None => {
                    let y = o.y + t * d.y;
                    let top = (y - self.h2).abs() < (y - self.h1).abs();
                    (if top { DVec3::Y } else { DVec3::NEG_Y }, true)
                }
            };
            hits.push(OracleHit { t, kind, n, cap });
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

/// The root of `f` in `[a, b]` where it changes class (negative at `a`
/// when `neg_at_a`), by bisection to f64 precision.
fn bisect(f: &dyn Fn(f64) -> f64, a: f64, b: f64, neg_at_a: bool) -> f64 {
    let (mut a, mut b) = (a, b);
    for _ in 0..64 {
        let m = 0.5 * (a + b);
        if (f(m) < 0.0) == neg_at_a {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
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
