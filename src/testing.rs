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
//!   [`unit_cube_chord`] and [`torus_sd`], the closed forms that the f32
//!   routines and the rendered images are checked against; and
//!   [`prism::PrismOracle`], the prism's (in its own file).

pub mod prism;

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
