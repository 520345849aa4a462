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
//!   forms that the f32 routines and the rendered images are checked against.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{DVec3, Vec3};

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
