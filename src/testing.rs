//! Test support, not part of the renderer: what the unit tests (as
//! `crate::testing`) and the integration tests (as `glint::testing`) share,
//! so that each helper is written once.
//!
//! - [`Rng`]: the seeded PCG-hash stream the property tests draw from.
//! - [`Scratch`]: a fresh temporary folder per test, removed when dropped.
//! - [`gpu_required`]: the GPU-test policy (skip without a Vulkan adapter,
//!   fail instead with `GLINT_REQUIRE_GPU=1`, as CI sets it), which
//!   `gpu::context::acquire_for_tests` applies.
//! - f64 reference oracles: [`pinhole_ray`], [`unit_sphere`],
//!   [`unit_cube_chord`], [`torus_sd`] and [`sor_reference`], the closed
//!   forms that the f32 routines and the rendered images are checked against;
//!   [`lathe_reference`], a line against a lathe's profile; and
//!   [`prism::PrismOracle`], the prism's (in its own file).
//! - [`fuzz`]: structured mutators of scene files and mesh files, and the
//!   runners that check the loaders never panic, hang or print more than
//!   one line per error (in this process and through the binary).

pub mod fuzz;
pub mod prism;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{DVec2, DVec3, Vec3, Vec4};

use crate::sampling::{hash_to_unit, pcg_hash};

/// A seeded stream of [`pcg_hash`] states: each draw hashes the state once
/// and reads the new state (through [`hash_to_unit`] for the floats). The
/// seed is the tuple field, so `Rng(7)` starts the stream of seed 7.
#[derive(Clone, Debug)]
pub struct Rng(pub u32);

impl Rng {
    /// Uniform in [0, 1): the top 24 bits of the next state.
    pub fn unit(&mut self) -> f32 {
        self.0 = pcg_hash(self.0);
        hash_to_unit(self.0)
    }

    /// The next state itself: 32 uniform bits.
    pub fn bits(&mut self) -> u32 {
        self.0 = pcg_hash(self.0);
        self.0
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        self.unit() < p
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in [-1, 1), in f64: `unit() * 2 - 1`, as the shape tests'
    /// seeded closures draw it.
    pub fn signed_f64(&mut self) -> f64 {
        f64::from(self.unit()) * 2.0 - 1.0
    }

    /// Uniform in `0..n` (`n >= 1`): `floor(unit() * n)`.
    pub fn below(&mut self, n: usize) -> usize {
        // The product lies in [0, n): unit() is k 2^-24 with k < 2^24, and
        // rounding cannot carry it up to n; the min guards an n too large
        // for f32 to hold exactly
        #[expect(clippy::cast_possible_truncation, reason = "taking the floor of a value in [0, n] is the intent")]
        let i = (self.unit() * n as f32) as usize;
        i.min(n - 1)
    }

    /// Uniform in the cube [-s, s]^3 (x, then y, then z).
    pub fn in_cube(&mut self, s: f32) -> Vec3 {
        Vec3::new(self.range(-s, s), self.range(-s, s), self.range(-s, s))
    }

    /// A uniform unit direction (rejection sampling in the unit ball).
    pub fn direction(&mut self) -> Vec3 {
        loop {
            let v = self.in_cube(1.0);
            let l = v.length();
            if l > 0.05 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

/// A fresh, empty temporary folder for one test, removed with its contents
/// when dropped, except while a panic unwinds: a failed test's files stay
/// for inspection (and their folder is printed).
#[derive(Debug)]
pub struct Scratch {
    path: PathBuf,
}

impl Scratch {
    /// A new folder `glint-<name>-<process>-<n>` in the system's temporary
    /// folder: unique per process and call, so tests running in parallel
    /// (and several test binaries) never share one.
    pub fn new(name: &str) -> Scratch {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let path = std::env::temp_dir().join(format!("glint-{name}-{}-{n}", std::process::id()));
        // A folder left by an earlier process with the same id goes first
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
        Scratch { path }
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A path inside the folder.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.path.join(name)
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept the failed test's files in {}", self.path.display());
        } else {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// Whether a GPU test must fail, not skip, without an adapter
/// (`GLINT_REQUIRE_GPU=1`).
pub fn gpu_required() -> bool {
    std::env::var("GLINT_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

/// The f64 camera ray through the centre of pixel (x, y) of a `size` by
/// `size` image, as the renderer builds it: a pinhole at `eye` looking at
/// `look_at` with +y up and a vertical field of view of `fov_degrees`.
/// Returns the origin and the unit direction.
pub fn pinhole_ray(eye: DVec3, look_at: DVec3, fov_degrees: f64, size: u32, x: u32, y: u32) -> (DVec3, DVec3) {
    let forward = (look_at - eye).normalize();
    let right = forward.cross(DVec3::Y).normalize();
    let up = right.cross(forward);
    let half = (fov_degrees.to_radians() / 2.0).tan();
    let u = (2.0 * (f64::from(x) + 0.5) / f64::from(size) - 1.0) * half;
    let w = (1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(size)) * half;
    (eye, (forward + u * right + w * up).normalize())
}

/// The ray `o + t d` (`d` of unit length) against the unit sphere at the
/// origin, in f64: the discriminant `h^2 - (|o|^2 - 1)` with `h = o . d`
/// (negative for a miss, near 0 at the silhouette) and, unless it is
/// negative, the nearer crossing `t = -h - sqrt(disc)`.
pub fn unit_sphere(o: DVec3, d: DVec3) -> (f64, Option<f64>) {
    let h = o.dot(d);
    let disc = h * h - (o.dot(o) - 1.0);
    (disc, (disc >= 0.0).then(|| -h - disc.sqrt()))
}

/// The chord of the line `o + t d` through the cube [-1, 1]^3 in f64, by
/// slabs: `(t_near, t_far)` with `t_near` possibly negative (the origin
/// inside), or `None` when the line misses the cube or leaves it by t = 0.
pub fn unit_cube_chord(o: DVec3, d: DVec3) -> Option<(f64, f64)> {
    let (mut t_near, mut t_far) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..3 {
        if d[i] == 0.0 {
            if o[i].abs() > 1.0 {
                return None;
            }
        } else {
            let (a, b) = ((-1.0 - o[i]) / d[i], (1.0 - o[i]) / d[i]);
            t_near = t_near.max(a.min(b));
            t_far = t_far.min(a.max(b));
        }
    }
    (t_far > t_near.max(0.0)).then_some((t_near, t_far))
}

/// Signed distance from `p` to the torus of major radius `big_r` and minor
/// radius `r` around the y axis: exact, and 1-Lipschitz.
pub fn torus_sd(p: DVec3, big_r: f64, r: f64) -> f64 {
    let rho = (p.x * p.x + p.z * p.z).sqrt();
    ((rho - big_r).powi(2) + p.y * p.y).sqrt() - r
}

/// One segment of a surface of revolution in f64, for [`sor_reference`]:
/// `x^2 + z^2 = ((a v + b) v + c) v + d` with `v = y - y0`, for `y0 <= y
/// <= y1` (the records of `shapes::sor`, read back in f64).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SorSegment {
    /// Its lower end.
    pub y0: f64,
    /// Its upper end.
    pub y1: f64,
    /// `[a, b, c, d]`.
    pub cubic: [f64; 4],
    /// The radius squared at its upper end (the top cap's, for the last).
    pub r2_top: f64,
    /// The largest radius it reaches (a bound).
    pub radius: f64,
}

impl SorSegment {
    /// `r^2` and its slope `d(r^2)/dy` at height `y`.
    fn at(&self, y: f64) -> (f64, f64) {
        let [a, b, c, d] = self.cubic;
        let v = y - self.y0;
        (((a * v + b) * v + c) * v + d, (3.0 * a * v + 2.0 * b) * v + c)
    }
}

/// A surface of revolution about +y in f64 (the oracle of `shapes::sor`):
/// its segments from the bottom up, capped at both ends if `closed`.
#[derive(Clone, Debug, PartialEq)]
pub struct SorProfile {
    /// The segments, each starting where the one before ends.
    pub segments: Vec<SorSegment>,
    /// Whether flat caps close the ends (a solid).
    pub closed: bool,
}

/// One crossing of a ray with a [`SorProfile`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SorCrossing {
    /// The ray parameter.
    pub t: f64,
    /// 0 the side, 1 the base cap, 2 the top cap.
    pub part: u32,
    /// Whether the ray enters the solid here (for the side: `F` falls).
    pub enter: bool,
}

/// The f64 reference of one ray against a [`SorProfile`].
#[derive(Clone, Debug, PartialEq)]
pub struct SorReference {
    /// The crossings with `t > 0`, in order (the caps' only if closed).
    pub crossings: Vec<SorCrossing>,
    /// How near the ray comes to a change of topology, as a distance: the
    /// smallest `|F| / |grad F|` at a critical point of `F` along it, and
    /// distance from a rim where it crosses a cap plane; at its origin, the
    /// same of `F`; for a level ray, its distance from a cap plane.
    pub near: f64,
    /// How deep it reaches into the solid (negative) or how far it stays
    /// from it (positive): the smallest signed value of the same measures,
    /// a cap's being the distance from the rim, negative inside the disk.
    pub deepest: f64,
}

impl SorProfile {
    /// The profile held in the records of `shapes::sor`: the shape data
    /// (two `vec4`s per segment) and whether it is closed.
    pub fn from_records(data: &[glam::Vec4], closed: bool) -> SorProfile {
        let segments = data
            .chunks_exact(2)
            .map(|r| SorSegment {
                y0: f64::from(r[1].x),
                y1: f64::from(r[1].y),
                cubic: r[0].to_array().map(f64::from),
                r2_top: f64::from(r[1].w),
                radius: f64::from(r[1].z),
            })
            .collect();
        SorProfile { segments, closed }
    }

    /// The segment holding height `y` (half-open, clamped to the ends).
    pub fn segment_at(&self, y: f64) -> &SorSegment {
        let j = self.segments.iter().rposition(|s| y >= s.y0).unwrap_or(0);
        &self.segments[j]
    }

    /// `F(p) = x^2 + z^2 - P(y)` and its gradient.
    pub fn implicit(&self, p: DVec3) -> (f64, DVec3) {
        let (pv, dp) = self.segment_at(p.y).at(p.y);
        (p.x * p.x + p.z * p.z - pv, DVec3::new(2.0 * p.x, -dp, 2.0 * p.z))
    }

    /// The unit outward normal of the side at `p`.
    pub fn normal(&self, p: DVec3) -> DVec3 {
        self.implicit(p).1.normalize()
    }

    /// The heights of the two caps and their radii squared.
    fn caps(&self) -> [(f64, f64, u32); 2] {
        let (first, last) = (self.segments[0], self.segments[self.segments.len() - 1]);
        [(first.y0, first.cubic[3], 1), (last.y1, last.r2_top, 2)]
    }
}

/// The crossings of the ray `o + t d` (`t > 0`) with `profile`, in f64:
/// each segment's cubic in the ray parameter split at its critical points
/// (the roots of its derivative) into monotone pieces, each sign change
/// bisected to f64 precision, a root kept where its height lies in the
/// segment's `[y0, y1)`; and the cap planes' crossings inside their disks.
/// The measures of [`SorReference`] come from the same critical points.
pub fn sor_reference(profile: &SorProfile, o: DVec3, d: DVec3) -> SorReference {
    // Measure along the unit direction from the closest approach to the origin
    let len = d.length();
    let u = d / len;
    let tc = -o.dot(u);
    let c = o + tc * u;
    let s_o = -tc;
    let mut out = SorReference { crossings: Vec::new(), near: f64::INFINITY, deepest: f64::INFINITY };
    let note = |out: &mut SorReference, signed: f64| {
        out.near = out.near.min(signed.abs());
        out.deepest = out.deepest.min(signed);
    };
    let sd = |p: DVec3| {
        let (f, g) = profile.implicit(p);
        f / g.length().max(1e-300)
    };
    let caps = profile.caps();
    let (y_lo, y_hi) = (caps[0].0, caps[1].0);
    // Every point of the surface lies within this of the origin, so of c along the line
    let radius = profile.segments.iter().map(|s| s.radius).fold(0.0, f64::max);
    let reach = 1.01 * (radius * radius + y_lo.abs().max(y_hi.abs()).powi(2)).sqrt();
    // The origin, if it lies between the caps
    if o.y >= y_lo && o.y <= y_hi {
        note(&mut out, sd(o));
    }
    // Each segment's side crossings, from the stretch of s where the ray is at its heights
    for seg in &profile.segments {
        let (lo, hi) = if u.y > 0.0 {
            ((seg.y0 - c.y) / u.y, (seg.y1 - c.y) / u.y)
        } else if u.y < 0.0 {
            ((seg.y1 - c.y) / u.y, (seg.y0 - c.y) / u.y)
        } else if c.y >= seg.y0 && c.y < seg.y1 && c.y > y_lo {
            (-reach, reach)
        } else {
            continue;
        };
        let (lo, hi) = (lo.max(s_o).max(-reach), hi.min(reach));
        if lo >= hi {
            continue;
        }
        let at = |s: f64| {
            let p = c + s * u;
            let (pv, _) = seg.at(p.y);
            p.x * p.x + p.z * p.z - pv
        };
        // Split at the roots of dF/ds = 3 c3 s^2 + 2 c2 s + c1
        let [a, b, cc, _] = seg.cubic;
        let (k, w) = (u.y, c.y - seg.y0);
        let c3 = -a * k * k * k;
        let c2 = (u.x * u.x + u.z * u.z) - k * k * (3.0 * a * w + b);
        let c1 = 2.0 * (c.x * u.x + c.z * u.z) - k * ((3.0 * a * w + 2.0 * b) * w + cc);
        let mut cuts = vec![lo];
        let disc = c2 * c2 - 3.0 * c3 * c1;
        if disc >= 0.0 {
            let q = -(c2 + if c2 >= 0.0 { 1.0 } else { -1.0 } * disc.sqrt());
            for r in [if c3 != 0.0 { q / (3.0 * c3) } else { f64::NAN }, if q != 0.0 { c1 / q } else { f64::NAN }] {
                if r > lo && r < hi {
                    cuts.push(r);
                    note(&mut out, sd(c + r * u));
                }
            }
        }
        cuts.push(hi);
        cuts.sort_by(f64::total_cmp);
        for pair in cuts.windows(2) {
            let (mut s0, mut s1) = (pair[0], pair[1]);
            let (f0, f1) = (at(s0), at(s1));
            if (f0 < 0.0) == (f1 < 0.0) {
                continue;
            }
            for _ in 0..200 {
                let m = 0.5 * (s0 + s1);
                if m <= s0 || m >= s1 {
                    break;
                }
                if (at(m) < 0.0) == (f0 < 0.0) {
                    s0 = m;
                } else {
                    s1 = m;
                }
            }
            let s = 0.5 * (s0 + s1);
            let y = c.y + s * u.y;
            if y >= y_lo && y <= y_hi {
                out.crossings.push(SorCrossing { t: (tc + s) / len, part: 0, enter: f0 >= 0.0 });
            }
        }
    }
    // The cap planes: a crossing inside the disk (a closed profile's), and the rim's distance
    for (y_cap, r2, part) in caps {
        if u.y == 0.0 {
            if (c.x * u.z - c.z * u.x).abs() < r2.max(0.0).sqrt() {
                out.near = out.near.min((c.y - y_cap).abs());
            }
            continue;
        }
        let s = (y_cap - c.y) / u.y;
        if s <= s_o || r2 <= 0.0 {
            continue;
        }
        let p = c + s * u;
        let rim = (p.x * p.x + p.z * p.z).sqrt() - r2.sqrt();
        note(&mut out, rim);
        if rim < 0.0 && profile.closed {
            let enter = (part == 1) == (u.y > 0.0);
            out.crossings.push(SorCrossing { t: (tc + s) / len, part, enter });
        }
    }
    out.crossings.sort_by(|a, b| a.t.total_cmp(&b.t));
    out
}

/// One segment of a lathe's profile in f64: the power-basis coefficients of
/// `r(s)` and `y(s)` (increasing powers) and its knots.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProfileSegment {
    /// The coefficients of `r(s)`.
    pub r: [f64; 4],
    /// The coefficients of `y(s)`.
    pub y: [f64; 4],
    /// The knot at `s = 0`, `(r, y)`.
    pub start: DVec2,
    /// The knot at `s = 1`.
    pub end: DVec2,
}

impl ProfileSegment {
    /// The profile point at `s`.
    pub fn at(&self, s: f64) -> DVec2 {
        DVec2::new(poly64_eval(&self.r, s), poly64_eval(&self.y, s))
    }

    /// The profile's tangent `(r'(s), y'(s))`.
    pub fn tangent(&self, s: f64) -> DVec2 {
        DVec2::new(poly64_eval(&poly64_derivative(&self.r), s), poly64_eval(&poly64_derivative(&self.y), s))
    }
}

/// The f64 segments of a lathe's records (four `vec4` per segment, as
/// `shapes::lathe` lays them out): exactly the f32 numbers its routines read.
pub fn profile_segments(data: &[Vec4]) -> Vec<ProfileSegment> {
    let v = |x: Vec4| x.to_array().map(f64::from);
    data.chunks_exact(4)
        .map(|c| {
            let k = v(c[2]);
            ProfileSegment { r: v(c[0]), y: v(c[1]), start: DVec2::new(k[0], k[1]), end: DVec2::new(k[2], k[3]) }
        })
        .collect()
}

/// A line against a lathe's profile, in f64.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LatheReference {
    /// The crossings ahead of the origin (`t > 0`), increasing.
    pub t: Vec<f64>,
    /// Each one's segment and spline parameter.
    pub at: Vec<(usize, f64)>,
    /// How many crossings lie behind the origin (`t <= 0`).
    pub behind: usize,
    /// The line's distance from a change of topology, estimated (steep
    /// lines, by POV-Ray's equation): the least distance from its meridian
    /// curve to the profile at the points where two crossings can merge or
    /// appear (the critical points of the crossing function along each
    /// segment, the joints where it turns back, the ends of an open
    /// profile). Infinite for flat lines, which [`lathe_robust`] checks by
    /// their neighbours instead.
    pub extremum: f64,
    /// Flat lines: the least distance from the meridian curve to an open
    /// end of the profile (a knot that no neighbour shares), estimated to
    /// first order; a pair of ends closer together than the neighbours'
    /// spacing (a gap) would fool the neighbours. Infinite for steep lines,
    /// whose `extremum` counts the ends.
    pub open_ends: f64,
}

/// `c` times `e` (coefficients in increasing powers).
fn poly64_mul(c: &[f64], e: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; c.len() + e.len() - 1];
    for (i, a) in c.iter().enumerate() {
        for (j, b) in e.iter().enumerate() {
            out[i + j] += a * b;
        }
    }
    out
}

/// `c + e`.
fn poly64_add(c: &[f64], e: &[f64]) -> Vec<f64> {
    (0..c.len().max(e.len())).map(|i| c.get(i).unwrap_or(&0.0) + e.get(i).unwrap_or(&0.0)).collect()
}

/// `k c`.
fn poly64_scale(c: &[f64], k: f64) -> Vec<f64> {
    c.iter().map(|x| k * x).collect()
}

/// The derivative of `c`.
fn poly64_derivative(c: &[f64]) -> Vec<f64> {
    if c.len() <= 1 {
        return vec![0.0];
    }
    c.iter().enumerate().skip(1).map(|(i, x)| i as f64 * x).collect()
}

/// `c` at `s`, by Horner's rule.
fn poly64_eval(c: &[f64], s: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, x| acc * s + x)
}

/// The root in the bracket (`a`, `b`) of `f`, whose signs differ there
/// ("negative" against "not negative"), by bisection to the last bits of
/// f64.
pub(crate) fn bisect64(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (mut lo, mut hi) = if f(a) < 0.0 { (a, b) } else { (b, a) };
    for _ in 0..64 {
        let m = 0.5 * (lo + hi);
        if m == lo || m == hi {
            break;
        }
        if f(m) < 0.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

/// The root in the bracket (`a`, `b`) of the polynomial `c`, whose signs
/// differ there, by Newton kept in the bracket with bisection.
fn poly64_refine(c: &[f64], a: f64, b: f64) -> f64 {
    let dc = poly64_derivative(c);
    let (mut lo, mut hi) = if poly64_eval(c, a) < 0.0 { (a, b) } else { (b, a) };
    let mut s = 0.5 * (a + b);
    for _ in 0..200 {
        let f = poly64_eval(c, s);
        if f == 0.0 {
            return s;
        }
        if f < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        if (hi - lo).abs() <= 1e-15 * (1.0 + s.abs()) {
            break;
        }
        let next = s - f / poly64_eval(&dc, s);
        s = if (next - lo) * (next - hi) < 0.0 && (next - s).abs() < 0.5 * (hi - lo).abs() {
            next
        } else {
            0.5 * (lo + hi)
        };
    }
    0.5 * (lo + hi)
}

/// The roots of `c` in (0, 1) where it changes sign, increasing, by the
/// derivative cascade in f64 (the roots of `c'` split [0, 1] into pieces
/// where `c` is monotone); `ends` overrides the values at 0 and 1.
fn poly64_roots(c: &[f64], ends: Option<(f64, f64)>) -> Vec<f64> {
    let degree = c.iter().rposition(|x| *x != 0.0).unwrap_or(0);
    let mut split = vec![0.0];
    if degree >= 2 {
        split.extend(poly64_roots(&poly64_derivative(&c[..=degree]), None));
    }
    split.push(1.0);
    let value = |k: usize| match ends {
        Some((f0, _)) if k == 0 => f0,
        Some((_, f1)) if k == split.len() - 1 => f1,
        _ => poly64_eval(c, split[k]),
    };
    let mut roots = Vec::new();
    for k in 1..split.len() {
        if (value(k - 1) < 0.0) != (value(k) < 0.0) {
            roots.push(poly64_refine(c, split[k - 1], split[k]));
        }
    }
    roots
}

/// Below this `|u_y| / sqrt(u_x^2 + u_z^2)` a line is flat for the
/// reference: POV-Ray's equation would lose its roots in f64 (the dip of
/// the polynomial between the two roots of a crossing height is `k^2` times
/// the profile's size squared, and must stay far above 1e-16 of it).
pub const LATHE_REFERENCE_FLAT: f64 = 1e-3;

/// The crossings of the line `o + t d` with the lathe profile `segments`
/// (`closed`: its last knot joins its first), in f64, the signs at the
/// segments' ends taken from the knots (shared by neighbours).
///
/// Steep lines (`|k| = |u_y| / sqrt(u_x^2 + u_z^2) >= LATHE_REFERENCE_FLAT`)
/// take POV-Ray's own equation: the ray parameter eliminated through `y`,
/// so a spline parameter `s` is a crossing where
/// `P(s) = u_y^2 (rho(y(s))^2 - r(s)^2)` changes sign, `rho(y)` the line's
/// distance from the axis at height `y`; its roots are isolated by the derivative cascade and refined
/// by bracketed Newton. The `extremum` turns each feature's value of `P`
/// into a distance in the profile plane from the line's meridian curve (the
/// offset at the same height times the sine of the curve's slope).
///
/// Flat lines, where that equation degenerates, are written from their
/// closest approach to the axis (`tau0`, height `y0`, distance `rho_min`):
/// a crossing on the branch after (before) it is a root of `g± = y(s) - y0 ∓
/// k sqrt(r(s)^2 - rho_min^2)`, isolated by the critical points of `P` and
/// the roots of `r - rho_min`, refined by bisection; its `t` is taken from
/// the height or from the radius, whichever an error in `s` moves least.
pub fn lathe_reference(segments: &[ProfileSegment], closed: bool, o: DVec3, d: DVec3) -> LatheReference {
    lathe_reference_below(segments, closed, o, d, LATHE_REFERENCE_FLAT)
}

/// [`lathe_reference`], taking lines flat below `flat` (its tests compare
/// the two equations where both hold).
fn lathe_reference_below(segments: &[ProfileSegment], closed: bool, o: DVec3, d: DVec3, flat: f64) -> LatheReference {
    let len = d.length();
    let u = d / len;
    let (a, b, c) = (u.x * u.x + u.z * u.z, o.x * u.x + o.z * u.z, o.x * o.x + o.z * o.z);
    let mut out = LatheReference { extremum: f64::INFINITY, open_ends: f64::INFINITY, ..LatheReference::default() };
    let mut crossings: Vec<(f64, usize, f64)> = Vec::new();
    let n = segments.len();
    // Which knots join: segment i's end to segment i + 1's start (and the last to the first when closed)
    let joined = |i: usize| (i + 1 < n || closed) && segments[i].end == segments[(i + 1) % n].start;
    let previous_joins = |i: usize| if i == 0 { closed && joined(n - 1) } else { joined(i - 1) };
    let flat = a > 0.0 && u.y.abs() < flat * a.sqrt();
    if flat {
        let (tau0, sa, k) = (-b / a, a.sqrt(), u.y / a.sqrt());
        let pc = o + tau0 * u;
        let (y0, rho_min) = (pc.y, xz_len(pc));
        for (i, q) in segments.iter().enumerate() {
            // The branch functions at a point (the root taken as 0 on the axis side)
            let branches = |r: f64, y: f64, edge: bool| {
                let w = if edge { 0.0 } else { k * ((r - rho_min) * (r + rho_min)).max(0.0).sqrt() };
                [y - y0 - w, y - y0 + w]
            };
            let h = poly64_add(&q.y, &[-y0]);
            let p = poly64_add(
                &poly64_mul(&h, &h),
                &poly64_scale(&poly64_add(&poly64_mul(&q.r, &q.r), &[-rho_min * rho_min]), -k * k),
            );
            let mut split: Vec<(f64, bool)> =
                poly64_roots(&poly64_derivative(&p), None).into_iter().map(|s| (s, false)).collect();
            split.extend(poly64_roots(&poly64_add(&q.r, &[-rho_min]), None).into_iter().map(|s| (s, true)));
            split.sort_by(|x, y| x.0.total_cmp(&y.0));
            let mut points = vec![(0.0, branches(q.start.x, q.start.y, false))];
            points.extend(split.iter().map(|&(s, edge)| (s, branches(q.at(s).x, q.at(s).y, edge))));
            points.push((1.0, branches(q.end.x, q.end.y, false)));
            for w in points.windows(2) {
                let ((s0, g0), (s1, g1)) = (w[0], w[1]);
                let side = |g: [f64; 2]| (g[0] < 0.0) != (g[1] < 0.0);
                if q.at(0.5 * (s0 + s1)).x <= rho_min && side(g0) == side(g1) {
                    continue;
                }
                for (branch, sign) in [(0, 1.0), (1, -1.0)] {
                    if (g0[branch] < 0.0) == (g1[branch] < 0.0) {
                        continue;
                    }
                    let g = |s: f64| {
                        let p = q.at(s);
                        p.y - y0 - sign * k * ((p.x - rho_min) * (p.x + rho_min)).max(0.0).sqrt()
                    };
                    let s = bisect64(&g, s0, s1);
                    let (p, tangent) = (q.at(s), q.tangent(s));
                    let root = ((p.x - rho_min) * (p.x + rho_min)).max(0.0).sqrt();
                    let by_radius = (p.x * tangent.x).abs() * u.y.abs() <= tangent.y.abs() * root * sa;
                    let tau = if by_radius { tau0 + sign * root / sa } else { (p.y - o.y) / u.y };
                    crossings.push((tau / len, i, s));
                }
            }
        }
        // The open ends' distances from the meridian curve: |g| / |grad g| of
        // the nearer branch, or from its turning point (rho_min, y0)
        let distance = |p: DVec2| {
            let turn = DVec2::new(rho_min - p.x, p.y - y0).length();
            let root = ((p.x - rho_min) * (p.x + rho_min)).max(0.0).sqrt();
            if root == 0.0 {
                return turn;
            }
            let slope = k * p.x / root;
            (((p.y - y0).abs() - (k * root).abs()).abs() / (1.0 + slope * slope).sqrt()).min(turn)
        };
        for (i, q) in segments.iter().enumerate() {
            if !joined(i) {
                out.open_ends = out.open_ends.min(distance(q.end));
            }
            if !previous_joins(i) {
                out.open_ends = out.open_ends.min(distance(q.start));
            }
        }
    } else {
        // POV-Ray's equation, and a profile point's distance from the meridian curve
        let function = |q: &ProfileSegment| {
            let h = poly64_add(&q.y, &[-o.y]);
            let rho2 = poly64_add(
                &poly64_add(&poly64_scale(&poly64_mul(&h, &h), a), &poly64_scale(&h, 2.0 * b * u.y)),
                &[c * u.y * u.y],
            );
            poly64_add(&rho2, &poly64_scale(&poly64_mul(&q.r, &q.r), -u.y * u.y))
        };
        let distance = |p: DVec2| {
            let tau = (p.y - o.y) / u.y;
            let rho = (a * tau * tau + 2.0 * b * tau + c).max(0.0).sqrt();
            let slope = if rho > 1e-300 { (a * tau + b) / rho } else { a.sqrt() };
            (rho - p.x).abs() * u.y.abs() / (slope * slope + u.y * u.y).sqrt()
        };
        let at_knot = |k: DVec2| {
            // The function at a knot, from the knot itself
            function(&ProfileSegment { r: [k.x, 0.0, 0.0, 0.0], y: [k.y, 0.0, 0.0, 0.0], start: k, end: k })[0]
        };
        for (i, q) in segments.iter().enumerate() {
            let f = function(q);
            let df = poly64_derivative(&f);
            for s in poly64_roots(&f, Some((at_knot(q.start), at_knot(q.end)))) {
                crossings.push(((q.at(s).y - o.y) / u.y / len, i, s));
            }
            // The features: critical points, joints where the function turns back, open ends
            for s in poly64_roots(&df, None) {
                out.extremum = out.extremum.min(distance(q.at(s)));
            }
            if joined(i) {
                let slope_in = poly64_eval(&df, 1.0);
                let slope_out = poly64_eval(&poly64_derivative(&function(&segments[(i + 1) % n])), 0.0);
                if (slope_in < 0.0) != (slope_out < 0.0) || slope_in == 0.0 || slope_out == 0.0 {
                    out.extremum = out.extremum.min(distance(q.end));
                }
            } else {
                out.extremum = out.extremum.min(distance(q.end));
            }
            if !previous_joins(i) {
                out.extremum = out.extremum.min(distance(q.start));
            }
        }
    }
    crossings.sort_by(|x, y| x.0.total_cmp(&y.0));
    for (t, i, s) in crossings {
        if t > 0.0 {
            out.t.push(t);
            out.at.push((i, s));
        } else {
            out.behind += 1;
        }
    }
    out
}

/// Whether the line `o + t d` is farther than `margin` from a change of
/// topology of the lathe: for steep lines, by the reference's estimate; for
/// flat ones, when it passes farther than `margin` from the open ends and
/// its four neighbours `margin` away across it cross the profile as often
/// as it does (ahead of the origin and behind).
pub fn lathe_robust(
    segments: &[ProfileSegment],
    closed: bool,
    o: DVec3,
    d: DVec3,
    re: &LatheReference,
    margin: f64,
) -> bool {
    if re.extremum.is_finite() {
        return re.extremum > margin;
    }
    if re.open_ends <= margin {
        return false;
    }
    let u = d.normalize();
    let e1 = u.any_orthonormal_vector();
    let e2 = u.cross(e1);
    [e1, -e1, e2, -e2].iter().all(|&e| {
        let other = lathe_reference(segments, closed, o + e * margin, d);
        other.t.len() == re.t.len() && other.behind == re.behind
    })
}

/// The distance of `p` from the y axis.
fn xz_len(p: DVec3) -> f64 {
    (p.x * p.x + p.z * p.z).sqrt()
}

/// `bytes` truncated, or with a digit replaced (indices, counts and lengths
/// that no longer agree), or with one to four bytes overwritten by one of
/// `special` or a random byte: a parser's byte-level mutation, with a
/// description of the change for the failure message.
pub fn mutate_bytes(rng: &mut Rng, bytes: &[u8], special: &[u8]) -> (Vec<u8>, String) {
    let mut out = bytes.to_vec();
    let digits: Vec<usize> = (0..out.len()).filter(|&i| out[i].is_ascii_digit()).collect();
    if !digits.is_empty() && rng.below(3) == 0 {
        let at = digits[rng.below(digits.len())];
        out[at] = b'0' + u8::try_from(rng.below(10)).unwrap_or(0);
        let change = format!("digit at byte {at} = {}", out[at] as char);
        return (out, change);
    }
    if out.is_empty() || rng.below(4) == 0 {
        let cut = rng.below(bytes.len());
        out.truncate(cut);
        return (out, format!("truncated to {cut} bytes"));
    }
    let mut changes = Vec::new();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(out.len());
        let value = if !special.is_empty() && rng.below(2) == 0 {
            special[rng.below(special.len())]
        } else {
            u8::try_from(rng.below(256)).unwrap_or(0)
        };
        out[at] = value;
        changes.push(format!("byte {at} = {value:#04x}"));
    }
    (out, changes.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stream_is_the_pcg_hash_chain() {
        let mut rng = Rng(5);
        let first = pcg_hash(5);
        assert_eq!(rng.unit(), hash_to_unit(first));
        assert_eq!(rng.signed_f64(), f64::from(hash_to_unit(pcg_hash(first))) * 2.0 - 1.0);
        let mut rng = Rng(9);
        for _ in 0..10_000 {
            let i = rng.below(3);
            assert!(i < 3);
        }
        assert!((rng.direction().length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn a_scratch_folder_is_fresh_and_removed_on_drop() {
        let (a, b) = (Scratch::new("testing"), Scratch::new("testing"));
        assert_ne!(a.path(), b.path());
        std::fs::write(a.join("f"), "x").unwrap();
        let path = a.path().to_path_buf();
        drop(a);
        assert!(!path.exists());
        assert!(b.path().is_dir() && std::fs::read_dir(b.path()).unwrap().next().is_none());
    }

    #[test]
    fn the_lathe_references_two_equations_agree_where_both_hold() {
        // A cubic Catmull-Rom bead (closed), lines 1e-3 to 3e-2 from flat
        let q = [[0.6, 1.0], [0.4, 0.0], [1.0, -0.3], [1.4, 0.4], [0.9, 0.6], [0.6, 1.0], [0.4, 0.0], [1.0, -0.3]];
        let p = |i: usize| DVec2::from(q[i]);
        let segments: Vec<ProfileSegment> = (0..5)
            .map(|i| {
                let (c0, c1) = (p(i + 1), 0.5 * (p(i + 2) - p(i)));
                let c2 = p(i) - 2.5 * p(i + 1) + 2.0 * p(i + 2) - 0.5 * p(i + 3);
                let c3 = -0.5 * p(i) + 1.5 * p(i + 1) - 1.5 * p(i + 2) + 0.5 * p(i + 3);
                ProfileSegment {
                    r: [c0.x, c1.x, c2.x, c3.x],
                    y: [c0.y, c1.y, c2.y, c3.y],
                    start: p(i + 1),
                    end: p(i + 2),
                }
            })
            .collect();
        let mut rng = Rng(31);
        let (mut compared, mut crossings) = (0, 0);
        for _ in 0..3000 {
            let target = DVec3::new(rng.signed_f64(), rng.signed_f64() * 0.6 + 0.3, rng.signed_f64()) * 1.3;
            let phi = rng.signed_f64() * 3.2;
            let k = 10f64.powf(-3.0 + 1.5 * f64::from(rng.unit())) * rng.signed_f64().signum();
            let d = DVec3::new(phi.cos(), k, phi.sin()).normalize();
            let o = target - 4.0 * d;
            let steep = lathe_reference_below(&segments, true, o, d, 0.0);
            let flat = lathe_reference_below(&segments, true, o, d, 1.0);
            assert!(steep.extremum.is_finite() && flat.extremum.is_infinite());
            if steep.extremum < 1e-6 {
                continue;
            }
            assert_eq!((steep.t.len(), steep.behind), (flat.t.len(), flat.behind), "o {o} d {d}");
            for (a, b) in steep.t.iter().zip(&flat.t) {
                assert!((a - b).abs() < 1e-8, "o {o} d {d}: {steep:?} vs {flat:?}");
            }
            compared += 1;
            crossings += steep.t.len();
        }
        assert!(compared > 2500 && crossings > 1500, "{compared} lines, {crossings} crossings");
    }

    #[test]
    fn oracles_agree_with_closed_forms() {
        // Straight down the z axis from z = 5: the sphere at t = 4, the cube from 4 to 6
        let (o, d) = pinhole_ray(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, 30.0, 1, 0, 0);
        assert_eq!(d, DVec3::NEG_Z);
        assert_eq!(unit_sphere(o, d), (1.0, Some(4.0)));
        assert_eq!(unit_sphere(o + DVec3::X * 2.0, d).1, None);
        assert_eq!(unit_cube_chord(o, d), Some((4.0, 6.0)));
        assert_eq!(unit_cube_chord(-o, d), None);
        assert_eq!(torus_sd(DVec3::new(2.0, 0.0, 0.0), 1.5, 0.25), 0.25);
    }
}
