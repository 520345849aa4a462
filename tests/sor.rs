//! The surface of revolution in f32 against the f64 oracle
//! (`glint::testing::sor_reference`) on dense ray grids from the viewpoints
//! where its solver could fail: straight down the axis through both caps,
//! level rays at the exact heights of the joints (where two cubics meet),
//! level rays grazing the widest and the narrowest points of the profile
//! (tangent to it), a grazing camera just above the top cap, a camera
//! inside the solid, one inside the neck of an open vase, and one 10^3
//! sizes away; for a vase (two bulges and a waist), a profile whose spline
//! of r^2 dips below 0 (two solids, pinched shut at rounded tips) and an
//! open vase.
//!
//! Every ray is compared with the reference. The margin that decides which
//! rays may legitimately go either way is the ray's distance from a change
//! of topology, `SorReference::near`: the smallest `|F| / |grad F|` at a
//! critical point of `F` along the ray (a grazing miss passes the surface by
//! about that much, a grazing hit dips below it by that much), its distance
//! from a rim where it crosses a cap plane, and at its origin the same of
//! `F`. A ray farther than `MARGIN` from all of them is *robust*: the f32
//! routine must find exactly the reference's crossings (their number, part
//! and kind), each within `T_TOL`. Of the other rays of a solid, one that
//! reaches deeper than `MARGIN` into it must still be hit (no holes) and
//! one that stays farther than `MARGIN` outside must be missed (no
//! speckles).
//!
//! Where a GPU is present the same grids also go through the GPU's
//! ray-batch kernel (the WGSL twin, with the device's own rounding), and
//! its nearest hits are held to the same rules.

mod common;

use glam::{DVec3, Vec3};
use glint::math::Ray;
use glint::shapes::sor::def::shape;
use glint::shapes::sor::intersect_sor;
use glint::shapes::{tag_kind, tag_part, Shape, HIT_ENTER, HIT_LEAVE, HIT_OPEN, MAX_SHAPE_HITS};
use glint::testing::{sor_reference, Rng, SorProfile, SorReference};
use rayon::prelude::*;

/// Rays closer than this to a change of topology (see the module doc) may
/// go either way, in units of the shape's size: 2^-17, about 60 f32 ulps,
/// above the f32 rounding of `F` (an ulp of `R^2` over `|grad F|`, largest
/// at the narrow waist) and of the shifted ray origin, far below a pixel.
const MARGIN: f64 = 1.0 / 131_072.0;

/// Tolerance on each crossing's position along the ray, in units of the
/// shape's size, plus 4 ulps of t for the distant camera.
const T_TOL: f64 = 1e-4;

/// The grid is 320 x 320 rays.
const N: usize = 320;

/// A profile under test: its points (centred on mid-height, so the scene's
/// placement is the identity) and whether it is open.
#[derive(Clone, Copy, Debug)]
struct Profile {
    name: &'static str,
    points: &'static [[f64; 2]],
    open: bool,
}

/// A vase: a wide belly, a narrow waist (r = 0.3), a flared lip.
const VASE: Profile = Profile {
    name: "vase",
    points: &[[0.0, -1.3], [0.6, -1.0], [0.95, -0.4], [0.7, 0.2], [0.3, 0.7], [0.5, 1.0], [0.55, 1.3]],
    open: false,
};

/// A neck of radius 0.02 between points 0.2 apart, where the spline of r^2
/// dips below 0: two solids, each closed by a rounded tip.
const PINCHED: Profile = Profile {
    name: "pinched",
    points: &[[1.0, -2.1], [1.0, -1.1], [0.02, -0.1], [0.02, 0.1], [1.0, 1.1], [1.0, 2.1]],
    open: false,
};

/// The vase without its caps.
const OPEN_VASE: Profile = Profile { open: true, name: "open vase", ..VASE };

/// Where the rays of a configuration come from.
#[derive(Clone, Copy, Debug)]
enum View {
    /// A camera on the axis above the top cap, 3 sizes away, framing the
    /// whole width: rays down the axis and nearly along it, through both caps.
    Axis,
    /// Level rays along +z, every row at the exact height of a joint or
    /// within an ulp or 10^-6 of one, the columns across the width.
    Joints,
    /// Level rays along +z at the heights where the radius is largest or
    /// smallest (a bulge's silhouette or a waist's), the columns packed
    /// around that radius: rays tangent to the profile.
    Tangent,
    /// A camera 4 degrees above the top cap's plane, 4 sizes away.
    Grazing,
    /// A camera inside the solid (or, open, inside the neck), a fisheye
    /// grid of every direction around it.
    Inside,
    /// A camera 10^3 sizes away, obliquely above.
    Far,
}

/// The shape's size: the larger of its radius and half its height.
fn size(s: &Shape) -> f64 {
    f64::from(s.params.w).max(0.5 * f64::from(s.params.z - s.params.y))
}

/// The profile's `r^2` at height `y` (negative where the spline dips below 0).
fn r2_at(profile: &SorProfile, y: f64) -> f64 {
    -profile.implicit(DVec3::new(0.0, y, 0.0)).0
}

/// The heights where `r^2` or its slope changes sign (its tips, and the
/// widest and narrowest points of the profile), found by sampling the f64
/// spline and bisecting: `(tips, extremes)`, the extremes only where the
/// radius is not 0.
fn special_heights(profile: &SorProfile) -> (Vec<f64>, Vec<f64>) {
    let (lo, hi) = (profile.segments[0].y0, profile.segments[profile.segments.len() - 1].y1);
    let slope = |y: f64| -profile.implicit(DVec3::new(0.0, y, 0.0)).1.y;
    let steps = 4096;
    let at = |k: usize| lo + (hi - lo) * k as f64 / steps as f64;
    let changes = |f: &dyn Fn(f64) -> f64| -> Vec<f64> {
        (0..steps)
            .filter(|&k| (f(at(k)) < 0.0) != (f(at(k + 1)) < 0.0))
            .map(|k| {
                let (mut a, mut b) = (at(k), at(k + 1));
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if (f(m) < 0.0) == (f(a) < 0.0) {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                a
            })
            .collect()
    };
    let tips = changes(&|y| r2_at(profile, y));
    let extremes = changes(&slope).into_iter().filter(|&y| r2_at(profile, y) > 1e-6).collect();
    (tips, extremes)
}

/// The f32 rays of a view: origin and direction per grid cell.
#[expect(clippy::cast_possible_truncation, reason = "the rays are rounded to the f32 the routines take")]
fn rays(view: View, s: &Shape, profile: &SorProfile) -> Vec<(Vec3, Vec3)> {
    let scale = size(s);
    let radius = f64::from(s.params.w);
    let (y_lo, y_hi) = (f64::from(s.params.y), f64::from(s.params.z));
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
        View::Axis => pinhole(
            DVec3::new(0.0, y_hi + 3.0 * scale, 0.0),
            DVec3::new(0.0, y_hi, 0.0),
            DVec3::X * 1.05 * radius,
            DVec3::Z * 1.05 * radius,
        ),
        View::Joints => {
            // Each joint's f32 height, its neighbours an ulp away and 10^-6 off,
            // the columns across 1.2 times the radius there
            let mut rows = Vec::new();
            for seg in &profile.segments[1..] {
                let y = seg.y0 as f32;
                assert!(y != 0.0, "a joint at 0 has no neighbouring f32 one bit away on each side");
                let (up, down) = (f32::from_bits(y.to_bits() + 1), f32::from_bits(y.to_bits() - 1));
                let width = 1.2 * r2_at(profile, seg.y0).max(0.0).sqrt().max(0.05 * scale);
                rows.extend([y, up, down, y + 1e-6, y - 1e-6].map(|y| (y, width)));
            }
            let mut v = Vec::with_capacity(N * N);
            for j in 0..N {
                let (y, width) = rows[j % rows.len()];
                for i in 0..N {
                    v.push((Vec3::new((cell(i) * width) as f32, y, (-3.0 * scale) as f32), Vec3::Z));
                }
            }
            v
        }
        View::Tangent => {
            // At each extreme height, and just inside each tip, columns from
            // 10^-2 inside to 10^-2 outside the radius there
            let (tips, extremes) = special_heights(profile);
            let mut rows: Vec<(f32, f64)> = extremes.iter().map(|&y| (y as f32, r2_at(profile, y).sqrt())).collect();
            for y in tips {
                for dy in [1e-2, 1e-3, -1e-2, -1e-3] {
                    let y = (y + dy * scale) as f32;
                    let r2 = r2_at(profile, f64::from(y));
                    if r2 > 0.0 {
                        rows.push((y, r2.sqrt()));
                    }
                }
            }
            let mut v = Vec::with_capacity(N * N);
            for j in 0..N {
                let (y, r) = rows[j % rows.len()];
                for i in 0..N {
                    let x = cell(i);
                    let offset = x.signum() * 1e-2 * 10f64.powf(-5.0 * (1.0 - x.abs())) * scale;
                    v.push((Vec3::new((r + offset) as f32, y, (-3.0 * scale) as f32), Vec3::Z));
                }
            }
            v
        }
        View::Grazing => {
            let a = 4f64.to_radians();
            let forward = DVec3::new(0.0, -a.sin(), -a.cos());
            let up = DVec3::new(0.0, a.cos(), -a.sin());
            let centre = DVec3::new(0.0, y_hi, 0.0);
            pinhole(centre - 4.0 * scale * forward, centre, DVec3::X * 1.1 * radius, up * 0.6 * scale)
        }
        View::Inside => {
            // Near the widest height, a third of the way out
            let y = (0..=1000)
                .map(|k| y_lo + (y_hi - y_lo) * f64::from(k) / 1000.0)
                .max_by(|&a, &b| r2_at(profile, a).total_cmp(&r2_at(profile, b)))
                .unwrap_or(0.0);
            let r = r2_at(profile, y).sqrt();
            let eye = DVec3::new(0.3 * r, y + 0.01 * scale, 0.1 * r);
            let mut v = Vec::with_capacity(N * N);
            for j in 0..N {
                let theta = (j as f64 + 0.5) / N as f64 * std::f64::consts::PI;
                for i in 0..N {
                    let phi = (i as f64 + 0.5) / N as f64 * std::f64::consts::TAU;
                    let d = DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
                    v.push((eye.as_vec3(), d.as_vec3()));
                }
            }
            v
        }
        View::Far => {
            let forward = -DVec3::new(0.3, 0.5, 1.0).normalize();
            let right = forward.cross(DVec3::Y).normalize();
            let up = right.cross(forward);
            pinhole(-1e3 * scale * forward, DVec3::ZERO, right * 1.1 * scale, up * 1.1 * scale)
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

/// The scene of one profile alone, placed by the identity (its points are
/// centred), so world and object space coincide.
fn scene_source(p: Profile) -> String {
    let points: Vec<String> = p.points.iter().map(|[r, y]| format!("[{r}, {y}]")).collect();
    format!("[camera]\n[[object]]\ntype = \"sor\"\npoints = [{}]\nopen = {}\n", points.join(", "), p.open)
}

/// The GPU's nearest hits for the grid (see `common::gpu_grid`).
fn gpu_nearest(rays: &[(Vec3, Vec3)], p: Profile) -> Option<Vec<Option<Option<f32>>>> {
    let (data, _) = common::build(&common::parse(&scene_source(p)), 16, 16, 1);
    let rays: Vec<Ray> = rays.iter().map(|&(o, d)| Ray::new(o, d)).collect();
    common::gpu_grid_t(&data, &rays, N)
}

/// Whether the f32 list is the reference's: the same crossings (at most
/// the first four), parts and kinds, each within the tolerance (the
/// largest error goes to `max_err`).
fn same_list(
    h: &glint::shapes::HitList,
    re: &SorReference,
    closed: bool,
    scale: f64,
    len: f64,
    max_err: &mut f64,
) -> bool {
    let expected = re.crossings.len().min(MAX_SHAPE_HITS);
    if h.count as usize != expected {
        return false;
    }
    re.crossings.iter().zip(h.t.iter().zip(h.tag)).all(|(c, (&t, tag))| {
        let kind = if !closed {
            HIT_OPEN
        } else if c.enter {
            HIT_ENTER
        } else {
            HIT_LEAVE
        };
        let (err, ok) = t_ok(t, c.t, scale, len);
        *max_err = max_err.max(err);
        ok && tag_part(tag) == c.part && tag_kind(tag) == kind
    })
}

/// The error of `t` against `t_ref` in units of the shape's size, and
/// whether it is within `T_TOL` (plus 4 ulps of t).
fn t_ok(t: f32, t_ref: f64, scale: f64, len: f64) -> (f64, bool) {
    let err = (f64::from(t) - t_ref).abs() * len / scale;
    (err, err <= T_TOL + 4.0 * t_ref * len * f64::from(f32::EPSILON) / scale)
}

fn check(view: View, p: Profile) -> Tally {
    let s = shape(p.points, p.open);
    let profile = SorProfile::from_records(&s.data, s.is_closed());
    let scale = size(&s);
    let rays = rays(view, &s, &profile);
    let gpu = gpu_nearest(&rays, p);
    let tallies: Vec<Tally> = rays
        .par_chunks(N)
        .enumerate()
        .map(|(j, row)| {
            let mut k = Tally::default();
            for (i, &(o, d)) in row.iter().enumerate() {
                let hits = intersect_sor(o, d, s.params, s.flags, &s.data);
                // The reference sees the f32 ray exactly
                let (od, dd) = (o.as_dvec3(), d.as_dvec3());
                let re = sor_reference(&profile, od, dd);
                let robust = re.near > MARGIN * scale;
                let deep = !p.open && re.deepest < -MARGIN * scale;
                let clear = !p.open && re.crossings.is_empty() && re.deepest > MARGIN * scale;
                k.rays += 1;
                k.hits += usize::from(!re.crossings.is_empty());
                if robust {
                    // Robust: the same crossings, each in place
                    k.robust += 1;
                    if !same_list(&hits, &re, !p.open, scale, dd.length(), &mut k.max_t_err) {
                        k.wrong_lists += 1;
                        if k.wrong_lists <= 3 {
                            eprintln!("{view:?} {}: o {o} d {d}: {hits:?} vs {re:?}", p.name);
                        }
                    }
                }
                if deep && hits.count == 0 {
                    k.missed += 1;
                    if k.missed <= 3 {
                        eprintln!("{view:?} {}: missed o {o} d {d}: ref {re:?}", p.name);
                    }
                }
                if clear && hits.count > 0 {
                    k.false_hits += 1;
                    if k.false_hits <= 3 {
                        eprintln!("{view:?} {}: false hit o {o} d {d}: {hits:?}", p.name);
                    }
                }
                // The GPU's nearest hit, by the same rules
                if let Some(Some(g)) = gpu.as_ref().map(|g| g[j * N + i]) {
                    k.gpu_rays += 1;
                    k.gpu_missed += usize::from(deep && g.is_none());
                    k.gpu_false_hits += usize::from(clear && g.is_some());
                    if robust {
                        let ok = match (g, re.crossings.first()) {
                            (Some(t), Some(c)) => {
                                let (err, ok) = t_ok(t, c.t, scale, dd.length());
                                k.gpu_max_t_err = k.gpu_max_t_err.max(err);
                                ok
                            }
                            (None, None) => true,
                            _ => false,
                        };
                        if !ok {
                            k.gpu_wrong_t += 1;
                            if k.gpu_wrong_t <= 3 {
                                eprintln!("{view:?} {}: GPU o {o} d {d}: {g:?} vs {re:?}", p.name);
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

fn run(view: View, profiles: &[Profile]) {
    for &p in profiles {
        let k = check(view, p);
        eprintln!(
            "FIGURE sor {view:?} {}: rays={} ref_hits={} robust={} misses={} false_hits={} wrong_lists={} \
             max_t_err={:e}",
            p.name, k.rays, k.hits, k.robust, k.missed, k.false_hits, k.wrong_lists, k.max_t_err
        );
        assert!(k.rays >= 100_000);
        // The grid must actually exercise the shape, mostly with robust rays
        assert!(k.hits > k.rays / 20, "{view:?} {}: only {} of {} rays hit", p.name, k.hits, k.rays);
        assert!(k.robust > k.rays / 2, "{view:?} {}: only {} of {} rays robust", p.name, k.robust, k.rays);
        assert_eq!((k.missed, k.false_hits, k.wrong_lists), (0, 0, 0), "{view:?} {}", p.name);
        if k.gpu_rays > 0 {
            eprintln!(
                "FIGURE sor {view:?} {} GPU: rays={} misses={} false_hits={} wrong_nearest={} max_t_err={:e}",
                p.name, k.gpu_rays, k.gpu_missed, k.gpu_false_hits, k.gpu_wrong_t, k.gpu_max_t_err
            );
            assert_eq!((k.gpu_missed, k.gpu_false_hits, k.gpu_wrong_t), (0, 0, 0), "{view:?} {} on the GPU", p.name);
        }
    }
}

#[test]
fn down_the_axis_through_the_caps() {
    run(View::Axis, &[VASE, PINCHED, OPEN_VASE]);
}

#[test]
fn level_rays_at_the_joints() {
    run(View::Joints, &[VASE, PINCHED, OPEN_VASE]);
}

#[test]
fn level_rays_tangent_to_the_profile() {
    run(View::Tangent, &[VASE, PINCHED]);
}

#[test]
fn at_a_grazing_angle_over_the_top_cap() {
    run(View::Grazing, &[VASE, PINCHED, OPEN_VASE]);
}

#[test]
fn from_inside() {
    run(View::Inside, &[VASE, PINCHED, OPEN_VASE]);
}

#[test]
fn from_a_thousand_sizes() {
    run(View::Far, &[VASE, PINCHED]);
}

/// Rays built tangent to the side at random points and directions, then
/// moved off it along the normal by a log-uniform 10^-8 .. 10^-2 of the
/// size, outwards or inwards, from 3 sizes away: hit or miss (the number of
/// crossings) against the reference, binned by the ray's distance from a
/// change of topology (x, in units of the size; bin k holds 10^-(k+1) < x
/// <= 10^-k). Rays beyond `MARGIN` must all agree; the agreement closer in
/// is printed, to show where f32 gives out.
#[test]
fn tangent_rays_hit_or_miss_like_the_reference() {
    let mut rng = Rng(59);
    let mut next = move || f64::from(rng.unit());
    for p in [VASE, PINCHED] {
        let s = shape(p.points, p.open);
        let profile = SorProfile::from_records(&s.data, true);
        let scale = size(&s);
        let (y_lo, y_hi) = (f64::from(s.params.y), f64::from(s.params.z));
        let mut agree = [0usize; 10];
        let mut total = [0usize; 10];
        let cases: Vec<[f64; 6]> = (0..40_000).map(|_| [next(), next(), next(), next(), next(), next()]).collect();
        let results: Vec<Option<(usize, bool, bool)>> = cases
            .par_iter()
            .map(|&[a, b, c, e, f, g]| {
                // A point of the side, its normal and a tangent direction there
                let y = y_lo + (y_hi - y_lo) * a;
                let r2 = -profile.implicit(DVec3::new(0.0, y, 0.0)).0;
                if r2 <= 1e-4 {
                    return None;
                }
                let phi = b * std::f64::consts::TAU;
                let pt = DVec3::new(r2.sqrt() * phi.cos(), y, r2.sqrt() * phi.sin());
                let n = profile.normal(pt);
                let w = DVec3::new(c - 0.5, e - 0.5, f - 0.5);
                let tangent = (w - w.dot(n) * n).normalize();
                #[expect(clippy::cast_possible_truncation, reason = "g in [0, 1): the floor of g 10^6 fits a u64")]
                let side = if (g * 1e6) as u64 % 2 == 0 { 1.0 } else { -1.0 };
                let offset = 10f64.powf(-8.0 + 6.0 * g) * scale * side;
                let (o, d) = ((pt + offset * n - 3.0 * scale * tangent).as_vec3(), tangent.as_vec3());
                let hits = intersect_sor(o, d, s.params, s.flags, &s.data);
                let re = sor_reference(&profile, o.as_dvec3(), d.as_dvec3());
                #[expect(clippy::cast_possible_truncation, reason = "`as` saturates, and the min takes it to 0..=9")]
                let bin = ((-(re.near / scale).log10()).floor().max(0.0) as usize).min(9);
                let ok = hits.count as usize == re.crossings.len().min(MAX_SHAPE_HITS);
                Some((bin, ok, re.near > MARGIN * scale))
            })
            .collect();
        for (bin, ok, beyond_margin) in results.into_iter().flatten() {
            assert!(ok || !beyond_margin, "{}: a ray beyond the margin from tangency disagrees", p.name);
            total[bin] += 1;
            agree[bin] += usize::from(ok);
        }
        let mut line = format!("FIGURE sor tangent {}: agreeing/rays by distance x from tangency:", p.name);
        for k in 0..10 {
            if total[k] > 0 {
                line += &format!(" x<=1e-{k}: {}/{}", agree[k], total[k]);
            }
        }
        eprintln!("{line}");
    }
}

/// The generated program holding the sor (and every other kind) parses and
/// validates with naga, with no device: where there is no GPU, the WGSL
/// twin is still checked.
#[test]
fn the_program_with_the_sor_validates() {
    let src = glint::gpu::shader::source_for(&glint::gpu::shader::ProgramKinds::all());
    glint::gpu::bindings::parse_program(&src).unwrap_or_else(|e| panic!("{e}"));
}
