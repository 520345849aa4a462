//! Dense ray grids against the superellipsoid, compared with an f64
//! reference ray by ray: every crossing (up to four), its tag and its t.
//!
//! Each configuration is an exponent pair (e, n) seen from one viewpoint
//! through a 320 x 320 pinhole grid (102,400 rays), over boxy (0.1), round
//! (1), flat (2) and pinched (3, 4) shapes and mixed pairs, from viewpoints
//! face-on along an axis, diagonally onto an edge and onto a corner, and
//! grazing the top face.
//!
//! The reference, written independently of `glint::shapes::superellipsoid`:
//! POV-Ray's implicit F in f64 (g = F^(n/2) - 1 for sizes), sampled at equal steps
//! along the ray's chord through [-1, 1]^3 plus where the chord crosses the
//! planes x = 0, y = 0, z = 0, x = z and x = -z (kinks and sharpest
//! curvature); every change of sign bisected to f64 precision; every sampled
//! local minimum of |g| refined by golden section, adding the pair of
//! crossings it finds past zero. It runs at 112 steps per chord (the shape
//! marches about 48 per box diagonal), and again at 8192 steps on every ray where the two
//! disagree and on an audit sample of every 1009th ray; the 8192-step answer
//! is then the one compared. The FIGURE lines count the rays the 8192-step
//! pass settled (`rechecked`) and those where it overruled the 256-step one
//! (`reference_overruled`).
//!
//! Margin: a ray is tangent, and not compared, when its reference grazes
//! the surface by less than `MARGIN` = 1e-4 of the shape's size: some local
//! extremum of g along the chord (the depth of an inside stretch, the
//! height of an outside gap between two crossings, the clearance of a near
//! miss) is within 1e-4 of zero (g is a relative radial distance), or two
//! successive crossings lie within 1e-4 of each other (a fin or gap thinner
//! than that, as at the creases of the pinched shapes, where f32 cannot
//! resolve it). On every other ray the crossings must agree exactly in
//! number and tags: a missed hit (the reference enters, the shape reports
//! nothing), a false hit (the reference stays out, the shape reports a
//! crossing) or any other difference in count fails the test. t must agree
//! to 1e-3 relative (grazing hits are ill-conditioned in t) and to 1e-6
//! object units along the surface normal.
//!
//! Largest number of crossings seen along one ray (`most_crossings` in the
//! FIGURE lines): 6, for the pinched shapes; only the first four are
//! reported, and compared.

use glam::{DVec3, Vec4};
use glint::shapes::superellipsoid::intersect_superellipsoid;
use glint::shapes::{tag_kind, HitList, HIT_ENTER, HIT_LEAVE, MAX_SHAPE_HITS};
use glint::testing::unit_cube_chord;
use rayon::prelude::*;

/// Rays within this much of tangency, radially or along the ray, are not compared.
const MARGIN: f64 = 1e-4;
/// Pixels along each side of the grid.
const GRID: usize = 320;
/// Reference steps along a chord, and on a recheck.
const STEPS: usize = 112;
const RECHECK_STEPS: usize = 8192;
/// Every this many rays is rechecked regardless.
const AUDIT_STRIDE: usize = 1009;

/// a^k for a >= 0, k > 0 (by logarithms, which are cheaper than `powf`; 0 gives 0).
fn power(a: f64, k: f64) -> f64 {
    (a.ln() * k).exp()
}

/// F - 1, with F POV-Ray's implicit written out directly: negative inside.
fn implicit(p: DVec3, e: f64, n: f64) -> f64 {
    power(power(p.x.abs(), 2.0 / e) + power(p.z.abs(), 2.0 / e), e / n) + power(p.y.abs(), 2.0 / n) - 1.0
}

/// g = F^(n/2) - 1 from F - 1: a relative radial distance, with the sign
/// and the extrema along a ray of F - 1 (g is increasing in F).
fn gauge_of(f_minus_one: f64, n: f64) -> f64 {
    power(f_minus_one + 1.0, n / 2.0) - 1.0
}

/// g at p.
fn level(p: DVec3, e: f64, n: f64) -> f64 {
    gauge_of(implicit(p, e, n), n)
}

/// The crossings (t, kind) of a ray, all of them, in order, and whether the
/// ray is tangent (see the file header).
struct Reference {
    crossings: Vec<(f64, u32)>,
    tangent: bool,
}

/// Golden-section search for the minimum of `h` on [a, b].
fn golden_min(h: impl Fn(f64) -> f64, mut a: f64, mut b: f64, iterations: usize) -> (f64, f64) {
    for _ in 0..iterations {
        let x1 = b - 0.618_033_988_75 * (b - a);
        let x2 = a + 0.618_033_988_75 * (b - a);
        if h(x1) < h(x2) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let t = 0.5 * (a + b);
    (t, h(t))
}

/// The reference at `steps` steps per chord (see the file header).
fn reference(o: DVec3, d: DVec3, e: f64, n: f64, steps: usize) -> Reference {
    let mut r = Reference { crossings: Vec::new(), tangent: false };
    // Clip to the box
    let Some((t_near, t_far)) = unit_cube_chord(o, d) else { return r };
    let t0 = t_near.max(0.0);
    // Sample the chord, adding the plane crossings
    // Sample F - 1, which has the signs and extrema of g but one power less
    let g = |t: f64| implicit(o + t * d, e, n);
    let mut ts: Vec<f64> = (0..=steps).map(|i| t0 + (t_far - t0) * i as f64 / steps as f64).collect();
    let planes = [(d.x, -o.x), (d.y, -o.y), (d.z, -o.z), (d.x - d.z, o.z - o.x), (d.x + d.z, -(o.x + o.z))];
    ts.extend(planes.iter().filter(|p| p.0 != 0.0).map(|p| p.1 / p.0).filter(|&t| t > t0 && t < t_far));
    ts.sort_by(f64::total_cmp);
    let mut gs: Vec<f64> = ts.iter().map(|&t| g(t)).collect();
    // The box faces are outside (F >= 1 there), whatever f64 rounding says
    if t_near > 0.0 {
        gs[0] = gs[0].max(0.0);
    }
    let last = gs.len() - 1;
    gs[last] = gs[last].max(0.0);
    let inside = |v: f64| v < 0.0;
    // Bisect [a, b], where a lies on side `ia` and b on the other
    let bisect = |mut a: f64, mut b: f64, ia: bool| {
        while b - a > 1e-10 * b.abs().max(1.0) {
            let m = 0.5 * (a + b);
            if inside(g(m)) == ia {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    };
    for i in 0..last {
        if inside(gs[i]) != inside(gs[i + 1]) {
            let kind = if inside(gs[i + 1]) { HIT_ENTER } else { HIT_LEAVE };
            r.crossings.push((bisect(ts[i], ts[i + 1], inside(gs[i])), kind));
        }
    }
    // Refine every sampled minimum of |g| (a near miss, a shallow dip, or a hidden pair)
    let mut feature = f64::INFINITY;
    for i in 0..=last {
        let s = if inside(gs[i]) { -1.0 } else { 1.0 };
        let same = |j: usize| inside(gs[j]) == inside(gs[i]);
        let below_left = i > 0 && same(i - 1) && s * gs[i] < s * gs[i - 1];
        let below_right = i < last && same(i + 1) && s * gs[i] <= s * gs[i + 1];
        let (lo, hi) = match (i == 0, i == last) {
            (true, _) if below_right => (ts[0], ts[1]),
            (_, true) if below_left => (ts[last - 1], ts[last]),
            (false, false) if below_left && below_right => (ts[i - 1], ts[i + 1]),
            _ => continue,
        };
        let (tm, hm) = golden_min(|t| s * g(t), lo, hi, 36);
        feature = feature.min(gauge_of(hm * s, n).abs());
        if hm < 0.0 {
            let (first, second) = if s > 0.0 { (HIT_ENTER, HIT_LEAVE) } else { (HIT_LEAVE, HIT_ENTER) };
            r.crossings.push((bisect(lo, tm, inside(gs[i])), first));
            r.crossings.push((bisect(tm, hi, !inside(gs[i])), second));
        }
    }
    r.crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Measure each stretch between two crossings: its length, and its depth (inside) or height (outside)
    for w in r.crossings.windows(2) {
        let (a, b) = (w[0].0, w[1].0);
        r.tangent |= (b - a) * d.length() < MARGIN;
        // A sample already deeper than the margin settles it; otherwise search for the extremum
        let sampled = ts.iter().zip(&gs).filter(|(&t, _)| t > a && t < b).map(|(_, &v)| gauge_of(v, n).abs());
        if sampled.fold(0.0, f64::max) < MARGIN {
            let s = if w[0].1 == HIT_ENTER { -1.0 } else { 1.0 };
            let (_, peak) = golden_min(|t| -s * g(t), a, b, 30);
            feature = feature.min(gauge_of(-peak * s, n).abs());
        }
    }
    r.tangent |= feature < MARGIN;
    r
}

/// The gradient of g by central differences.
fn gradient(p: DVec3, e: f64, n: f64) -> DVec3 {
    let h = 1e-7;
    let diff = |u: DVec3| (level(p + h * u, e, n) - level(p - h * u, e, n)) / (2.0 * h);
    DVec3::new(diff(DVec3::X), diff(DVec3::Y), diff(DVec3::Z))
}

/// A pinhole viewpoint: eye, the point looked at, vertical field of view.
struct View {
    name: &'static str,
    eye: DVec3,
    look_at: DVec3,
    fov_degrees: f64,
}

/// What one configuration measured.
#[derive(Default)]
struct Tally {
    rays: usize,
    /// Rays that cross the surface.
    hit_box: usize,
    /// Rays the dense reference settled, and where it overruled the coarse one.
    rechecked: usize,
    overruled: usize,
    /// Rays within the margin of tangency, not compared.
    tangent: usize,
    /// The reference hits (by more than the margin), the shape reports nothing.
    missed: usize,
    /// The reference misses (by more than the margin), the shape reports a crossing.
    false_hits: usize,
    /// Both hit, but the number of crossings or their tags differ.
    mismatched: usize,
    /// Largest |t - t_ref| / t_ref, and |t - t_ref| |d . n| (object units).
    t_rel: f64,
    surface: f64,
    /// Most crossings along one ray.
    most: usize,
    /// The first failing ray, described.
    first_failure: Option<String>,
}

impl Tally {
    fn merge(mut self, o: Tally) -> Tally {
        self.rays += o.rays;
        self.hit_box += o.hit_box;
        self.rechecked += o.rechecked;
        self.overruled += o.overruled;
        self.tangent += o.tangent;
        self.missed += o.missed;
        self.false_hits += o.false_hits;
        self.mismatched += o.mismatched;
        self.t_rel = self.t_rel.max(o.t_rel);
        self.surface = self.surface.max(o.surface);
        self.most = self.most.max(o.most);
        self.first_failure = self.first_failure.or(o.first_failure);
        self
    }
}

/// Whether the shape's crossings agree in number and tags with the reference's.
fn agrees(h: &HitList, r: &Reference) -> bool {
    let want = r.crossings.len().min(MAX_SHAPE_HITS);
    h.count as usize == want && (0..want).all(|i| tag_kind(h.tag[i]) == r.crossings[i].1)
}

/// One ray of the grid against the reference; `audit` forces the recheck.
fn check_ray(o: DVec3, d: DVec3, e: f32, n: f32, audit: bool) -> Tally {
    let (e64, n64) = (e as f64, n as f64);
    let mut tally = Tally { rays: 1, ..Tally::default() };
    let h = intersect_superellipsoid(o.as_vec3(), d.as_vec3(), Vec4::new(e, n, 0.0, 0.0));
    // Settle disagreements (and the audit sample) with the dense reference
    let mut r = reference(o, d, e64, n64, STEPS);
    if audit || (!r.tangent && !agrees(&h, &r)) {
        let dense = reference(o, d, e64, n64, RECHECK_STEPS);
        tally.rechecked = 1;
        tally.overruled = usize::from(dense.tangent != r.tangent || dense.crossings.len() != r.crossings.len());
        r = dense;
    }
    tally.hit_box = usize::from(!r.crossings.is_empty());
    tally.most = r.crossings.len();
    if r.tangent {
        tally.tangent = 1;
        return tally;
    }
    let want = r.crossings.len().min(MAX_SHAPE_HITS);
    let got = h.count as usize;
    if !agrees(&h, &r) {
        if got == 0 {
            tally.missed = 1;
        } else if want == 0 {
            tally.false_hits = 1;
        } else {
            tally.mismatched = 1;
        }
        tally.first_failure = Some(format!("o {o} d {d}: got {:?}, reference {:?}", &h.t[..got], r.crossings));
        return tally;
    }
    for (i, &(t, _)) in r.crossings.iter().take(want).enumerate() {
        let dt = (h.t[i] as f64 - t).abs();
        tally.t_rel = tally.t_rel.max(dt / t.max(1.0 / d.length()));
        tally.surface = tally.surface.max(dt * d.dot(gradient(o + t * d, e64, n64).normalize()).abs());
    }
    tally
}

/// The grid of one view against one exponent pair.
fn check(e: f32, n: f32, view: &View) -> Tally {
    let forward = (view.look_at - view.eye).normalize();
    let right = forward.cross(DVec3::Y).normalize_or(DVec3::X);
    let up = right.cross(forward);
    let half = (0.5 * view.fov_degrees).to_radians().tan();
    let tally = (0..GRID * GRID)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % GRID, i / GRID);
            let u = ((x as f64 + 0.5) / GRID as f64 * 2.0 - 1.0) * half;
            let v = (1.0 - (y as f64 + 0.5) / GRID as f64 * 2.0) * half;
            let d = (forward + u * right + v * up).normalize();
            // Round the ray to f32 first, so that both sides trace the same ray
            check_ray(view.eye.as_vec3().as_dvec3(), d.as_vec3().as_dvec3(), e, n, i % AUDIT_STRIDE == 0)
        })
        .reduce(Tally::default, Tally::merge);
    eprintln!(
        "FIGURE superellipsoid grid e={e} n={n} view={}: rays={} hitting={} tangent_skipped={} missed={} \
         false_hits={} mismatched={} max_t_rel_err={:.2e} max_surface_err={:.2e} most_crossings={} rechecked={} \
         reference_overruled={}",
        view.name,
        tally.rays,
        tally.hit_box,
        tally.tangent,
        tally.missed,
        tally.false_hits,
        tally.mismatched,
        tally.t_rel,
        tally.surface,
        tally.most,
        tally.rechecked,
        tally.overruled
    );
    tally
}

const AXIS: View = View { name: "axis", eye: DVec3::new(0.0, 0.0, 4.0), look_at: DVec3::ZERO, fov_degrees: 42.0 };
const EDGE: View = View { name: "edge", eye: DVec3::new(3.0, 0.4, 3.0), look_at: DVec3::ZERO, fov_degrees: 42.0 };
const CORNER: View = View { name: "corner", eye: DVec3::new(2.6, 2.4, 2.2), look_at: DVec3::ZERO, fov_degrees: 40.0 };
/// The corner view, closer in, for the slender pinched shapes.
const CORNER_TIGHT: View =
    View { name: "corner_tight", eye: DVec3::new(2.6, 2.4, 2.2), look_at: DVec3::ZERO, fov_degrees: 20.0 };
/// The edge view, closer in.
const EDGE_TIGHT: View =
    View { name: "edge_tight", eye: DVec3::new(3.0, 0.4, 3.0), look_at: DVec3::ZERO, fov_degrees: 24.0 };
/// Nearly level with the top face, looking along it.
const GRAZING: View =
    View { name: "grazing", eye: DVec3::new(0.3, 1.1, 4.5), look_at: DVec3::new(0.0, 0.8, 0.0), fov_degrees: 14.0 };

#[test]
fn dense_grids_match_the_f64_reference() {
    let configurations: &[(f32, f32, &View)] = &[
        (0.1, 0.1, &AXIS),
        (0.1, 0.1, &CORNER),
        (1.0, 1.0, &GRAZING),
        (0.25, 0.5, &EDGE),
        (2.0, 2.0, &EDGE),
        (4.0, 4.0, &CORNER_TIGHT),
        (3.0, 3.0, &GRAZING),
        (0.1, 4.0, &EDGE_TIGHT),
        (4.0, 0.1, &CORNER),
        (0.25, 3.0, &GRAZING),
        (3.0, 0.5, &EDGE),
        (1.0, 4.0, &CORNER_TIGHT),
    ];
    let mut failures = Vec::new();
    let mut most = 0;
    for &(e, n, view) in configurations {
        let t = check(e, n, view);
        most = most.max(t.most);
        let bad = t.missed + t.false_hits + t.mismatched;
        if bad > 0 || t.t_rel > 1e-3 || t.surface > 1e-6 {
            failures.push(format!(
                "e={e} n={n} view={}: {} missed, {} false, {} mismatched, t error {:e} / {:e}; first: {}",
                view.name,
                t.missed,
                t.false_hits,
                t.mismatched,
                t.t_rel,
                t.surface,
                t.first_failure.unwrap_or_default()
            ));
        }
        if t.tangent * 50 > t.rays {
            failures.push(format!("e={e} n={n} view={}: {} rays tangent", view.name, t.tangent));
        }
        if t.hit_box * 10 < t.rays {
            failures.push(format!("e={e} n={n} view={}: the shape fills too little of the grid", view.name));
        }
    }
    eprintln!("FIGURE superellipsoid grid: most_crossings_overall={most}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
