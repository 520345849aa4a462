//! The torus in f32 against an f64 reference on dense ray grids from the
//! viewpoints where quartic solvers fail: edge-on, from inside the hole
//! (along the axis and at the inner wall), at a grazing angle, and from 10^3
//! and 10^4 radii away, for a thin (r/R = 0.05) and a fat (r/R = 0.6) torus.
//!
//! Every ray is compared with the reference. The margin that decides which
//! rays may legitimately go either way is the ray's distance from a change
//! of topology: the smallest `|sd|` at a local extremum of the exact signed
//! distance `sd` to the torus along the ray (a grazing miss passes the
//! surface by that much, a grazing hit dips below it by that much, a ray
//! that nearly leaves the tube rises to within that much of it). A ray whose
//! every extremum is farther than `MARGIN` from the surface is *robust*: the
//! f32 routine must find exactly the reference's crossings, each within
//! `T_TOL`. Of the other rays, one that reaches deeper than `MARGIN` into the
//! solid must still be hit (no holes) and one that stays farther than
//! `MARGIN` outside must be missed (no speckles); either may differ in
//! crossings whose own extremum is within the margin.
//!
//! Where a GPU is present the same grids also go through the GPU's
//! ray-batch kernel (the WGSL twin, with the device's own rounding, which
//! may or may not fuse multiply-adds), and its nearest hits are held to the
//! same rules.

mod common;

use glam::{DVec3, DVec4, Vec3};
use glint::math::Ray;
use glint::shapes::torus::intersect_torus;
use glint::testing::{torus_sd, Rng};
use rayon::prelude::*;

/// Rays closer than this to a change of topology (see the module doc) may go
/// either way, in units of R + r: 2^-17, about 60 f32 ulps of the torus's
/// size, above the f32 rounding of the implicit function and of the
/// shifted ray origin (a few ulps of R), far below a pixel at any distance.
const MARGIN: f64 = 1.0 / 131_072.0;

/// Tolerance on each crossing's position along the ray, in units of R + r,
/// plus 4 ulps of t for the distant cameras (t = 10^4 has ulps of 1e-3).
const T_TOL: f64 = 2e-4;

/// The grid is 320 x 320 rays.
const N: usize = 320;

/// The f64 reference of one ray (for t > 0).
struct Reference {
    /// Its crossings.
    t: Vec<f64>,
    /// The smallest `|sd|` at a local extremum of `sd` along it.
    extremum: f64,
    /// The smallest `sd` along it (negative: how deep it reaches into the solid).
    deepest: f64,
}

/// Marches the exact signed distance along the ray in f64 with steps of half
/// its value (never more than `|sd|`, so no crossing is stepped over: sd is
/// 1-Lipschitz), but at least `H_MIN`, bisects every sign change, and notes
/// the local extrema of the samples. Two crossings closer than `H_MIN` may
/// share a step, but then the extremum between them is noted, within 1e-10
/// of the surface, so the ray is not robust.
fn reference(o: DVec3, d: DVec3, big_r: f64, r: f64) -> Reference {
    let scale = big_r + r;
    let h_min = 1e-5 * scale;
    let len = d.length();
    let u = d / len;
    let tc = -o.dot(u);
    let c = o + tc * u;
    let bound = scale * 1.01;
    let mut out = Reference { t: Vec::new(), extremum: f64::INFINITY, deepest: f64::INFINITY };
    let h2 = bound * bound - c.length_squared();
    if h2 <= 0.0 {
        out.extremum = c.length() - scale;
        out.deepest = out.extremum;
        return out;
    }
    let h = h2.sqrt();
    let s0 = (-h).max(-tc);
    if s0 >= h {
        return out;
    }
    let at = |s: f64| torus_sd(c + s * u, big_r, r);
    let (mut s, mut f) = (s0, at(s0));
    out.deepest = f;
    let mut falling: Option<bool> = None;
    while s < h {
        let s_next = (s + (0.5 * f.abs()).max(h_min)).min(h);
        let f_next = at(s_next);
        out.deepest = out.deepest.min(f_next);
        if (f_next < 0.0) != (f < 0.0) {
            // Bisect the crossing to f64 precision
            let (mut a, mut b) = (s, s_next);
            while b - a > 1e-15 * scale {
                let m = 0.5 * (a + b);
                if (at(m) < 0.0) == (f < 0.0) {
                    a = m;
                } else {
                    b = m;
                }
            }
            out.t.push((tc + 0.5 * (a + b)) / len);
        }
        // A change of slope is a local extremum at the previous sample
        let now_falling = f_next < f;
        if falling.is_some_and(|was| was != now_falling) {
            out.extremum = out.extremum.min(f.abs());
        }
        falling = Some(now_falling);
        (s, f) = (s_next, f_next);
    }
    out
}

/// Where the rays of a configuration come from.
#[derive(Clone, Copy, Debug)]
enum View {
    /// Camera in the torus plane, 4 (R + r) away; the grid spans the torus's
    /// width and 3 r of height (anisotropic pixels, all on the silhouette).
    EdgeOn,
    /// Camera inside the hole, off-centre, a fisheye grid around +y out to
    /// 100 degrees from the axis: through the hole and all round the inner wall.
    HoleAxis,
    /// Camera inside the hole looking at the inner wall along +x, 100 degree
    /// horizontal fov, the vertical one narrowed to the thin tube.
    HoleWall,
    /// Camera 4 degrees above the torus plane, 4 (R + r) away.
    Grazing,
    /// Camera this many R away, obliquely above, framing the torus.
    Far(f64),
}

/// The f32 rays of a view: origin and unit direction per grid cell.
fn rays(view: View, big_r: f64, r: f64) -> Vec<(Vec3, Vec3)> {
    let scale = big_r + r;
    let cell = |i: usize| (i as f64 + 0.5) / N as f64 * 2.0 - 1.0;
    // A pinhole grid: eye, and image-plane targets centre + a right + b up
    let pinhole = |eye: DVec3, centre: DVec3, right: DVec3, up: DVec3| {
        let mut v = Vec::with_capacity(N * N);
        for j in 0..N {
            for i in 0..N {
                let target = centre + cell(i) * right + cell(j) * up;
                v.push((eye.as_vec3(), (target - eye).normalize().as_vec3()));
            }
        }
        v
    };
    match view {
        View::EdgeOn => {
            pinhole(DVec3::new(0.0, 0.0, 4.0 * scale), DVec3::ZERO, DVec3::X * 1.1 * scale, DVec3::Y * 1.5 * r)
        }
        View::HoleAxis => {
            let eye = DVec3::new(0.1 * (big_r - r), -0.5 * r, 0.05 * (big_r - r));
            let mut v = Vec::with_capacity(N * N);
            for j in 0..N {
                let theta = (j as f64 + 0.5) / N as f64 * 100f64.to_radians();
                for i in 0..N {
                    let phi = (i as f64 + 0.5) / N as f64 * std::f64::consts::TAU;
                    let d = DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
                    v.push((eye.as_vec3(), d.as_vec3()));
                }
            }
            v
        }
        View::HoleWall => {
            let eye = DVec3::new(-0.5 * (big_r - r), 0.3 * r, 0.0);
            let spread = 50f64.to_radians().tan();
            pinhole(eye, eye + DVec3::X, DVec3::Z * spread, DVec3::Y * spread.min(1.3 * r / (big_r - r)))
        }
        View::Grazing => {
            let a = 4f64.to_radians();
            let forward = DVec3::new(0.0, -a.sin(), -a.cos());
            let up = DVec3::new(0.0, a.cos(), -a.sin());
            pinhole(-4.0 * scale * forward, DVec3::ZERO, DVec3::X * 1.1 * scale, up * 1.3 * (r + scale * a.sin()))
        }
        View::Far(distance) => {
            let forward = -DVec3::new(0.3, 0.5, 1.0).normalize();
            let right = forward.cross(DVec3::Y).normalize();
            let up = right.cross(forward);
            pinhole(-distance * big_r * forward, DVec3::ZERO, right * 1.1 * scale, up * 1.1 * scale)
        }
    }
}

/// Counts of one configuration.
#[derive(Default)]
struct Tally {
    rays: usize,
    hits: usize,
    robust: usize,
    missed: usize,
    false_hits: usize,
    wrong_lists: usize,
    max_t_err: f64,
    /// The GPU's nearest hits: missed, false, wrong t (all zero without a GPU).
    gpu_rays: usize,
    gpu_missed: usize,
    gpu_false_hits: usize,
    gpu_wrong_t: usize,
    gpu_max_t_err: f64,
}

impl Tally {
    fn add(&mut self, k: &Tally) {
        self.rays += k.rays;
        self.hits += k.hits;
        self.robust += k.robust;
        self.missed += k.missed;
        self.false_hits += k.false_hits;
        self.wrong_lists += k.wrong_lists;
        self.max_t_err = self.max_t_err.max(k.max_t_err);
        self.gpu_rays += k.gpu_rays;
        self.gpu_missed += k.gpu_missed;
        self.gpu_false_hits += k.gpu_false_hits;
        self.gpu_wrong_t += k.gpu_wrong_t;
        self.gpu_max_t_err = self.gpu_max_t_err.max(k.gpu_max_t_err);
    }
}

/// The GPU's nearest hits for the grid (see `common::gpu_grid`).
fn gpu_nearest(rays: &[(Vec3, Vec3)], big_r: f64, r: f64) -> Option<Vec<Option<Option<f32>>>> {
    let scene =
        common::parse(&format!("[camera]\n[[object]]\ntype = \"torus\"\nmajor_radius = {big_r}\nminor_radius = {r}\n"));
    let (data, _) = common::build(&scene, 16, 16, 1);
    let rays: Vec<Ray> = rays.iter().map(|&(o, d)| Ray::new(o, d)).collect();
    common::gpu_grid_t(&data, &rays, N)
}

fn check(view: View, big_r: f64, r: f64) -> Tally {
    let scale = big_r + r;
    let params = DVec4::new(big_r, r, 0.0, 0.0).as_vec4();
    let (big_r, r) = (params.x as f64, params.y as f64);
    let rays = rays(view, big_r, r);
    let gpu = gpu_nearest(&rays, big_r, r);
    let tallies: Vec<Tally> = rays
        .par_chunks(N)
        .enumerate()
        .map(|(j, row)| {
            let mut k = Tally::default();
            for (i, &(o, d)) in row.iter().enumerate() {
                let hits = intersect_torus(o, d, params);
                // The reference sees the f32 ray exactly
                let (od, dd) = (o.as_dvec3(), d.as_dvec3());
                let re = reference(od, dd, big_r, r);
                let robust = re.extremum > MARGIN * scale;
                let deep = re.deepest < -MARGIN * scale;
                let clear = re.t.is_empty() && re.deepest > MARGIN * scale;
                let t_ok = |t: f32, t_ref: f64| {
                    let err = (t as f64 - t_ref).abs() * dd.length() / scale;
                    (err, err <= T_TOL + 4.0 * t_ref * f32::EPSILON as f64 / scale)
                };
                k.rays += 1;
                k.hits += !re.t.is_empty() as usize;
                if robust {
                    // Robust: the same crossings, each in place
                    k.robust += 1;
                    let same = hits.count as usize == re.t.len()
                        && re.t.iter().zip(hits.t).all(|(&t_ref, t)| {
                            let (err, ok) = t_ok(t, t_ref);
                            k.max_t_err = k.max_t_err.max(err);
                            ok
                        });
                    if !same {
                        k.wrong_lists += 1;
                        if k.wrong_lists <= 3 {
                            eprintln!("{view:?} R {big_r} r {r}: o {o} d {d}: {hits:?} vs {:?}", re.t);
                        }
                    }
                }
                if deep && hits.count == 0 {
                    k.missed += 1;
                    if k.missed <= 3 {
                        eprintln!("{view:?} R {big_r} r {r}: missed o {o} d {d}: ref {:?}", re.t);
                    }
                }
                if clear && hits.count > 0 {
                    k.false_hits += 1;
                    if k.false_hits <= 3 {
                        eprintln!("{view:?} R {big_r} r {r}: false hit o {o} d {d}: {hits:?}");
                    }
                }
                // The GPU's nearest hit, by the same rules
                if let Some(Some(g)) = gpu.as_ref().map(|g| g[j * N + i]) {
                    k.gpu_rays += 1;
                    k.gpu_missed += (deep && g.is_none()) as usize;
                    k.gpu_false_hits += (clear && g.is_some()) as usize;
                    if robust {
                        let ok = match (g, re.t.first()) {
                            (Some(t), Some(&t_ref)) => {
                                let (err, ok) = t_ok(t, t_ref);
                                k.gpu_max_t_err = k.gpu_max_t_err.max(err);
                                ok
                            }
                            (None, None) => true,
                            _ => false,
                        };
                        if !ok {
                            k.gpu_wrong_t += 1;
                            if k.gpu_wrong_t <= 3 {
                                eprintln!("{view:?} R {big_r} r {r}: GPU o {o} d {d}: {g:?} vs {:?}", re.t);
                            }
                        }
                    }
                }
            }
            k
        })
        .collect();
    let mut total = Tally::default();
    for k in &tallies {
        total.add(k);
    }
    total
}

fn run(view: View) {
    for (label, r) in [("thin", 0.05), ("fat", 0.6)] {
        let k = check(view, 1.0, r);
        eprintln!(
            "FIGURE torus {view:?} {label}: rays={} ref_hits={} robust={} misses={} false_hits={} wrong_lists={} \
             max_t_err={:e}",
            k.rays, k.hits, k.robust, k.missed, k.false_hits, k.wrong_lists, k.max_t_err
        );
        assert!(k.rays >= 100_000);
        // The grid must actually exercise the torus
        assert!(k.hits > k.rays / 20, "{view:?} {label}: only {} of {} rays hit", k.hits, k.rays);
        assert_eq!((k.missed, k.false_hits, k.wrong_lists), (0, 0, 0), "{view:?} {label}");
        if k.gpu_rays > 0 {
            eprintln!(
                "FIGURE torus {view:?} {label} GPU: rays={} misses={} false_hits={} wrong_nearest={} max_t_err={:e}",
                k.gpu_rays, k.gpu_missed, k.gpu_false_hits, k.gpu_wrong_t, k.gpu_max_t_err
            );
            assert_eq!((k.gpu_missed, k.gpu_false_hits, k.gpu_wrong_t), (0, 0, 0), "{view:?} {label} on the GPU");
        }
    }
}

#[test]
fn edge_on() {
    run(View::EdgeOn);
}

#[test]
fn from_inside_the_hole_along_the_axis() {
    run(View::HoleAxis);
}

#[test]
fn from_inside_the_hole_at_the_inner_wall() {
    run(View::HoleWall);
}

#[test]
fn at_a_grazing_angle() {
    run(View::Grazing);
}

#[test]
fn from_a_thousand_radii() {
    run(View::Far(1e3));
}

#[test]
fn from_ten_thousand_radii() {
    run(View::Far(1e4));
}

/// Rays built tangent to the surface at random points and directions, then
/// moved off it along the normal by a log-uniform 10^-8 .. 10^-2 (R + r),
/// outwards or inwards, from 3 (R + r) and from 10^4 R away: hit or miss
/// (the number of crossings) against the reference, binned by the ray's
/// distance from a change of topology (x, in units of R + r; each bin
/// holds 10^-(k+1) < x <= 10^-k). Rays beyond `MARGIN` must all agree;
/// the agreement closer in is printed, to show where f32 gives out.
#[test]
fn tangent_rays_hit_or_miss_like_the_reference() {
    let mut rng = Rng(11);
    let mut next = move || f64::from(rng.unit());
    for (label, r) in [("thin", 0.05), ("fat", 0.6)] {
        let params = DVec4::new(1.0, r, 0.0, 0.0).as_vec4();
        let (big_r, r) = (1.0, params.y as f64);
        let scale = big_r + r;
        // Bins by decade of the distance x from a change of topology: bin k
        // holds 10^-(k+1) < x / (R + r) <= 10^-k
        let mut agree = [0usize; 10];
        let mut total = [0usize; 10];
        let cases: Vec<[f64; 7]> =
            (0..40_000).map(|_| [next(), next(), next(), next(), next(), next(), next()]).collect();
        let results: Vec<(usize, bool, bool)> = cases
            .par_iter()
            .map(|&[a, b, c, e, f, g, far]| {
                // A surface point, its normal and a tangent direction there
                let (phi, theta) = (a * std::f64::consts::TAU, b * std::f64::consts::TAU);
                let n = DVec3::new(theta.cos() * phi.cos(), theta.sin(), theta.cos() * phi.sin());
                let p = DVec3::new(phi.cos(), 0.0, phi.sin()) * big_r + n * r;
                let w = DVec3::new(c - 0.5, e - 0.5, f - 0.5);
                let tangent = (w - w.dot(n) * n).normalize();
                #[expect(clippy::cast_possible_truncation, reason = "g in [0, 1): the floor of g 10^6 fits a u64")]
                let side = if (g * 1e6) as u64 % 2 == 0 { 1.0 } else { -1.0 };
                let offset = 10f64.powf(-8.0 + 6.0 * g) * scale * side;
                let back = if far < 0.5 { 3.0 * scale } else { 1e4 * big_r };
                let (o, d) = ((p + offset * n - back * tangent).as_vec3(), tangent.as_vec3());
                let hits = intersect_torus(o, d, params);
                let re = reference(o.as_dvec3(), d.as_dvec3(), big_r, r);
                #[expect(clippy::cast_possible_truncation, reason = "`as` saturates, and the min takes it to 0..=9")]
                let bin = ((-(re.extremum / scale).log10()).floor().max(0.0) as usize).min(9);
                (bin, hits.count as usize == re.t.len(), re.extremum > MARGIN * scale)
            })
            .collect();
        for (bin, ok, beyond_margin) in results {
            assert!(ok || !beyond_margin, "{label}: a ray beyond the margin from tangency disagrees");
            total[bin] += 1;
            agree[bin] += ok as usize;
        }
        let mut line = format!("FIGURE torus tangent {label}: agreeing/rays by distance x from tangency:");
        for k in 0..10 {
            if total[k] > 0 {
                line += &format!(" x<=1e-{k}: {}/{}", agree[k], total[k]);
            }
        }
        eprintln!("{line}");
    }
}
