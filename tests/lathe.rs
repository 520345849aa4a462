//! The lathe in f32 against an f64 reference (`glint::testing::lathe_reference`,
//! POV-Ray's own equation solved in f64) on dense ray grids from the
//! viewpoints where a lathe's solve fails: down the axis (and within 1e-4 of
//! it, near the poles), horizontal and nearly horizontal lines at the
//! heights of the segment joints (exactly at a knot's f32 height, an ulp
//! either side, and 10^-1 to 10^-8 away: where a crossing can slip between
//! two segments or be counted twice, and where the elimination through `y`
//! degenerates), grazing the widest bulge (tangent to the profile), from
//! inside a closed profile, from the side and from 10^3 bounds away; for a
//! profile of each spline kind.
//!
//! Every ray is compared with the reference. The margin that decides which
//! rays may legitimately go either way is the ray's distance from a change
//! of topology (`lathe_robust`): for a steep line, as the reference
//! estimates it (`extremum`: the distance in the profile plane from the
//! line's meridian curve to the profile where two crossings can merge:
//! critical points of the crossing function, joints where it turns back,
//! open ends); for a line within 1e-3 of level, where that estimate
//! degenerates, whether its four neighbours `MARGIN` away across it cross
//! the profile as often as it does. A ray farther than `MARGIN` from any
//! change is *robust*: the f32 routine must find exactly the reference's
//! crossings ahead of the origin (the first four), each within `T_TOL`, on
//! the reference's segment (unless the crossing is within 1e-3 in `s` of a
//! joint, where either neighbour may take it) and, for a solid, entering
//! and leaving by the reference's parity. Of the other rays, one whose four
//! neighbours `MARGIN` away (across the ray) all hit the reference too must
//! be hit (no holes), and one whose neighbours all miss must be missed (no
//! speckles).
//!
//! Where a GPU is present the same grids also go through the GPU's ray-batch
//! kernel (the WGSL twin, with the device's own rounding), and its nearest
//! hits are held to the same rules.

mod common;

use glam::{DMat3, DMat4, DVec2, DVec3, Vec3};
use glint::math::Ray;
use glint::scene::build::SceneData;
use glint::shapes::{
    intersect_primitive, object_ray, tag_kind, tag_part, HitList, Shape, HIT_ENTER, HIT_LEAVE, HIT_OPEN, MAX_SHAPE_HITS,
};
use glint::shared::NO_PRIMITIVE;
use glint::testing::{lathe_reference, lathe_robust, profile_segments, LatheReference, ProfileSegment, Rng};
use rayon::prelude::*;

/// Rays closer than this to a change of topology may go either way, in
/// units of the bound radius: 2^-17, about 60 f32 ulps of the shape's size,
/// above the rounding of the crossing functions (a few ulps), far below a
/// pixel at any distance.
const MARGIN: f64 = 1.0 / 131_072.0;

/// Tolerance on each crossing's position along the ray, in units of the
/// bound radius, plus 4 ulps of t for the distant camera.
const T_TOL: f64 = 2e-5;

/// The grid is 320 x 320 rays.
const N: usize = 320;

/// The test profiles: one of each spline kind, with joints, an axis segment
/// or a pole, concavities and bulges between points; all closed (solids)
/// but the cubic vase.
fn profiles() -> Vec<(&'static str, String)> {
    // A circle of 8 points as a closed quadratic takes them: the angle
    // wrapped, so that the last point is the second exactly
    let ring: Vec<String> = (0..=9)
        .map(|k| {
            let th = std::f64::consts::TAU * f64::from((k + 7) % 8) / 8.0;
            format!("[{}, {}]", 1.2 + 0.5 * th.cos(), 0.3 + 0.5 * th.sin())
        })
        .collect();
    vec![
        ("linear top", "points = [[0, -1], [1, 0], [0.3, 0.5], [0.6, 1], [0, 1.2], [0, -1]]".to_owned()),
        ("quadratic ring", format!("spline = \"quadratic\"\npoints = [{}]", ring.join(", "))),
        (
            "cubic vase",
            "spline = \"cubic\"\npoints = [[0, -0.2], [0, 0], [0.6, 0.1], [0.8, 0.6], [0.35, 1.1], [0.45, 1.5], [0.6, 1.7]]"
                .to_owned(),
        ),
        (
            "bezier bulb",
            "spline = \"bezier\"\npoints = [[0, 0], [0.6, 0], [1.2, 0.3], [0.9, 0.8], [0.9, 0.8], [0.6, 1.3], [0.2, 1.1], \
             [0, 1.4], [0, 1.4], [0, 0.9], [0, 0.5], [0, 0]]"
                .to_owned(),
        ),
    ]
}

/// One lathe as the renderer holds it: the scene's records, the shape and
/// its f64 segments. The scene places it by a translation that cancels the
/// centring of its object space, so world and object space coincide
/// exactly (a level row at a knot's f32 height is at that height in object
/// space too, which it could not be through a translation: the f32 sums
/// would round it).
struct Lathe {
    data: SceneData,
    shape: Shape,
    segments: Vec<ProfileSegment>,
    /// The bound radius.
    bound: f64,
    toml: String,
}

fn lathe(keys: &str) -> Lathe {
    let source = |transform: &str| format!("[camera]\n[[object]]\ntype = \"lathe\"\n{keys}\n{transform}");
    // The object-space centre's height, and the placement that moves it back
    let centre_y = common::parse(&source("")).objects[0].world_from_object.w_axis.y;
    let toml = source(&format!("transform = [{{ translate = [0, {:?}, 0] }}]\n", -centre_y));
    let scene = common::parse(&toml);
    let (data, _) = common::build(&scene, 16, 16, 1);
    let object = &scene.objects[0];
    assert_eq!(object.world_from_object, DMat4::IDENTITY, "{toml}");
    let shape = object.shape.clone();
    Lathe { segments: profile_segments(&shape.data), bound: f64::from(shape.params.w), shape, data, toml }
}

/// Where the rays of a configuration come from (object-space coordinates,
/// in units of the bound radius `B`).
#[derive(Clone, Copy, Debug)]
enum View {
    /// On the axis 3 B above, looking down over the whole shape.
    Axis,
    /// The same eye, the grid within 1e-4 B of the axis: the poles.
    NearAxis,
    /// Parallel lines across the shape at the joints' heights: level ones
    /// exactly at each knot's f32 height in object space and an ulp above
    /// and below it, and others 10^-1 to 10^-8 B from it, level or tilted
    /// by 1e-6, 1e-4 or 3e-3.
    Joints,
    /// A pinhole 4 B away and a little above the widest point, its grid
    /// 0.05 B across the silhouette there: rays tangent to the bulge.
    Grazing,
    /// Obliquely from 3.6 B away, framing the shape.
    Side,
    /// From 10^3 B away, framing the shape.
    Far,
    /// From a point inside (closed profiles), in every direction.
    Inside,
}

/// The widest point of the profile: its radius and height.
fn widest(segments: &[ProfileSegment]) -> DVec2 {
    let mut best = DVec2::ZERO;
    for seg in segments {
        for k in 0..=4096 {
            let p = seg.at(k as f64 / 4096.0);
            if p.x > best.x {
                best = p;
            }
        }
    }
    best
}

/// A point inside a closed profile, well away from its surface: by the
/// reference's parity along several directions.
fn inside_point(l: &Lathe) -> DVec3 {
    let mut rng = Rng(3);
    let w = widest(&l.segments);
    loop {
        let p = DVec3::new(f64::from(rng.range(0.0, 1.0)) * w.x, f64::from(rng.range(-1.0, 1.0)) * l.bound, 0.0);
        let ok = (0..4).all(|_| {
            let re = lathe_reference(&l.segments, true, p, rng.direction().as_dvec3());
            re.t.len() % 2 == 1 && re.t[0] > 0.05 * l.bound
        });
        if ok {
            return p;
        }
    }
}

/// The f32 next to `y`, above it (`up`) or below it.
fn next_f32(y: f32, up: bool) -> f32 {
    if y == 0.0 {
        let tiny = f32::from_bits(1);
        return if up { tiny } else { -tiny };
    }
    let bits = y.to_bits();
    f32::from_bits(if (y > 0.0) == up { bits + 1 } else { bits - 1 })
}

/// The f32 rays of a view (world and object space alike).
fn rays(view: View, l: &Lathe) -> Vec<Ray> {
    let b = l.bound;
    let cell = |i: usize| (i as f64 + 0.5) / N as f64 * 2.0 - 1.0;
    // A pinhole grid: eye, and image-plane targets centre + a right + b up
    let pinhole = |eye: DVec3, centre: DVec3, right: DVec3, up: DVec3| {
        let mut v = Vec::with_capacity(N * N);
        for j in 0..N {
            for i in 0..N {
                let target = centre + cell(i) * right + cell(j) * up;
                v.push((eye, (target - eye).normalize()));
            }
        }
        v
    };
    let r_max = widest(&l.segments).x;
    let object: Vec<(DVec3, DVec3)> = match view {
        View::Axis => pinhole(DVec3::Y * 3.0 * b, DVec3::ZERO, DVec3::X * 1.1 * r_max, DVec3::Z * 1.1 * r_max),
        View::NearAxis => pinhole(DVec3::Y * 3.0 * b, DVec3::ZERO, DVec3::X * 1e-4 * b, DVec3::Z * 1e-4 * b),
        View::Joints => {
            // The knots' heights (f32 numbers: the segments are read from the
            // records), each with level rows at itself and an ulp either side,
            // then rows at signed offsets 10^-1 .. 10^-8 B, level or tilted
            let mut heights: Vec<f64> = l.segments.iter().flat_map(|s| [s.start.y, s.end.y]).collect();
            heights.sort_by(f64::total_cmp);
            heights.dedup();
            let phi: f64 = 0.37;
            let (along, across) = (DVec3::new(phi.cos(), 0.0, phi.sin()), DVec3::new(-phi.sin(), 0.0, phi.cos()));
            let tilts = [0.0, 0.0, 1e-6, -1e-4, 3e-3];
            let steps = N / heights.len();
            let mut v = Vec::with_capacity(N * N);
            for j in 0..N {
                let h = heights[j % heights.len()];
                let step = j / heights.len();
                #[expect(clippy::cast_possible_truncation, reason = "h is an f32 knot height, held in f64")]
                let knot = h as f32;
                let (y, tilt) = match step {
                    0..=2 => (f64::from([knot, next_f32(knot, true), next_f32(knot, false)][step]), 0.0),
                    _ => {
                        let sign = if step % 2 == 0 { 1.0 } else { -1.0 };
                        let offset = sign * 10f64.powf(-1.0 - 7.0 * (step - 3) as f64 / (steps - 3) as f64) * b;
                        (h + offset, tilts[j % tilts.len()])
                    }
                };
                let d = (along + DVec3::Y * tilt).normalize();
                for i in 0..N {
                    let o = -3.0 * b * along + DVec3::Y * y + across * cell(i) * 1.05 * r_max;
                    v.push((o, d));
                }
            }
            v
        }
        View::Grazing => {
            let w = widest(&l.segments);
            let eye = DVec3::new(0.0, w.y + 0.25 * b, 4.0 * b);
            let at = DVec3::new(w.x, w.y, 0.0);
            let forward = (at - eye).normalize();
            let right = forward.cross(DVec3::Y).normalize();
            let up = right.cross(forward);
            pinhole(eye, at, right * 0.05 * b, up * 0.05 * b)
        }
        View::Side => {
            let eye = DVec3::new(1.5, 0.8, 3.2) * b;
            let forward = -eye.normalize();
            let right = forward.cross(DVec3::Y).normalize();
            let up = right.cross(forward);
            pinhole(eye, DVec3::ZERO, right * 1.1 * b, up * 1.1 * b)
        }
        View::Far => {
            let forward = -DVec3::new(0.3, 0.5, 1.0).normalize();
            let right = forward.cross(DVec3::Y).normalize();
            let up = right.cross(forward);
            pinhole(-1e3 * b * forward, DVec3::ZERO, right * 1.1 * b, up * 1.1 * b)
        }
        View::Inside => {
            let eye = inside_point(l);
            let mut v = Vec::with_capacity(N * N);
            for j in 0..N {
                let theta = (j as f64 + 0.5) / N as f64 * std::f64::consts::PI;
                for i in 0..N {
                    let phi = (i as f64 + 0.5) / N as f64 * std::f64::consts::TAU;
                    v.push((eye, DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin())));
                }
            }
            v
        }
    };
    object.iter().map(|&(o, d)| Ray::new(o.as_vec3(), d.as_vec3())).collect()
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
    most_crossings: usize,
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
        self.most_crossings = self.most_crossings.max(k.most_crossings);
        self.gpu_rays += k.gpu_rays;
        self.gpu_missed += k.gpu_missed;
        self.gpu_false_hits += k.gpu_false_hits;
        self.gpu_wrong_t += k.gpu_wrong_t;
        self.gpu_max_t_err = self.gpu_max_t_err.max(k.gpu_max_t_err);
    }
}

/// The GPU's nearest hits for the grid (see `common::gpu_grid`).
fn gpu_nearest(rays: &[Ray], l: &Lathe) -> Option<Vec<Option<Option<f32>>>> {
    common::gpu_grid_t(&l.data, rays, N)
}

/// Whether the reference hits (ahead of the origin) for the ray and for
/// all four of its neighbours `MARGIN` away across it, or misses for all.
fn neighbours(l: &Lathe, o: DVec3, d: DVec3) -> (bool, bool) {
    let u = d.normalize();
    let a = u.any_orthonormal_vector();
    let c = u.cross(a);
    let mut all_hit = true;
    let mut all_miss = true;
    for offset in [DVec3::ZERO, a, -a, c, -c] {
        let re = lathe_reference(&l.segments, l.shape.is_closed(), o + offset * MARGIN * l.bound, d);
        all_hit &= !re.t.is_empty();
        all_miss &= re.t.is_empty();
    }
    (all_hit, all_miss)
}

/// Whether crossing `n` of the f32 list is on the reference's segment (or
/// within 1e-3 in `s` of one of its ends, where the neighbour may take
/// it) and, for a solid, enters or leaves as the reference's parity says.
fn same_crossing(hits: &HitList, n: usize, re: &LatheReference, closed: bool) -> bool {
    let (segment, s) = re.at[n];
    let part_ok = tag_part(hits.tag[n]) as usize == segment || !(1e-3..=1.0 - 1e-3).contains(&s);
    let kind = if !closed {
        HIT_OPEN
    } else if (re.behind + n) % 2 == 0 {
        HIT_ENTER
    } else {
        HIT_LEAVE
    };
    part_ok && tag_kind(hits.tag[n]) == kind
}

fn check(view: View, name: &str, l: &Lathe) -> Tally {
    let rays = rays(view, l);
    let gpu = gpu_nearest(&rays, l);
    let prim = &l.data.primitives[0];
    let scale = l.bound;
    let tallies: Vec<Tally> = rays
        .par_chunks(N)
        .enumerate()
        .map(|(j, row)| {
            let mut k = Tally::default();
            for (i, ray) in row.iter().enumerate() {
                let hits = intersect_primitive(prim, &l.data.shape_data, ray);
                // The reference sees the object-space f32 ray exactly
                let (o, d) = object_ray(prim, ray);
                let (od, dd) = (o.as_dvec3(), d.as_dvec3());
                let re: LatheReference = lathe_reference(&l.segments, l.shape.is_closed(), od, dd);
                let robust = lathe_robust(&l.segments, l.shape.is_closed(), od, dd, &re, MARGIN * scale);
                let (clear_hit, clear_miss) =
                    if robust { (!re.t.is_empty(), re.t.is_empty()) } else { neighbours(l, od, dd) };
                let t_ok = |t: f32, t_ref: f64| {
                    let err = (f64::from(t) - t_ref).abs() * dd.length() / scale;
                    (err, err <= T_TOL + 4.0 * t_ref * f64::from(f32::EPSILON) / scale)
                };
                k.rays += 1;
                k.hits += !re.t.is_empty() as usize;
                k.most_crossings = k.most_crossings.max(re.t.len() + re.behind);
                if robust {
                    // Robust: the same crossings, each in place, on its segment, of its kind
                    k.robust += 1;
                    let same = hits.count as usize == re.t.len().min(MAX_SHAPE_HITS)
                        && (0..hits.count as usize).all(|n| {
                            let (err, ok) = t_ok(hits.t[n], re.t[n]);
                            k.max_t_err = k.max_t_err.max(err);
                            ok && same_crossing(&hits, n, &re, l.shape.is_closed())
                        });
                    if !same {
                        k.wrong_lists += 1;
                        if k.wrong_lists <= 3 {
                            eprintln!("{name} {view:?}: o {o} d {d}: {hits:?} vs {re:?}");
                        }
                    }
                }
                if clear_hit && hits.count == 0 {
                    k.missed += 1;
                    if k.missed <= 3 {
                        eprintln!("{name} {view:?}: missed o {o} d {d}: {re:?}");
                    }
                }
                if clear_miss && hits.count > 0 {
                    k.false_hits += 1;
                    if k.false_hits <= 3 {
                        eprintln!("{name} {view:?}: false hit o {o} d {d}: {hits:?} vs {re:?}");
                    }
                }
                // The GPU's nearest hit, by the same rules
                if let Some(Some(g)) = gpu.as_ref().map(|g| g[j * N + i]) {
                    k.gpu_rays += 1;
                    k.gpu_missed += (clear_hit && g.is_none()) as usize;
                    k.gpu_false_hits += (clear_miss && g.is_some()) as usize;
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
                                eprintln!("{name} {view:?}: GPU o {o} d {d}: {g:?} vs {re:?}");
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
    for (name, keys) in profiles() {
        let l = lathe(&keys);
        assert_eq!(l.shape.is_closed(), name != "cubic vase", "{name}: only the vase is open");
        // From inside only a solid; near the axis only a profile that reaches it
        let on_axis = l.segments.iter().any(|s| s.start.x == 0.0 || s.end.x == 0.0);
        if (matches!(view, View::Inside) && !l.shape.is_closed()) || (matches!(view, View::NearAxis) && !on_axis) {
            continue;
        }
        let k = check(view, name, &l);
        eprintln!(
            "FIGURE lathe {name} {view:?}: rays={} ref_hits={} robust={} misses={} false_hits={} wrong_lists={} \
             max_t_err={:e} most_crossings={}",
            k.rays, k.hits, k.robust, k.missed, k.false_hits, k.wrong_lists, k.max_t_err, k.most_crossings
        );
        assert!(k.rays >= 100_000);
        // The grid must actually exercise the shape
        assert!(k.hits > k.rays / 20, "{name} {view:?}: only {} of {} rays hit", k.hits, k.rays);
        assert_eq!((k.missed, k.false_hits, k.wrong_lists), (0, 0, 0), "{name} {view:?}\n{}", l.toml);
        if k.gpu_rays > 0 {
            eprintln!(
                "FIGURE lathe {name} {view:?} GPU: rays={} misses={} false_hits={} wrong_nearest={} max_t_err={:e}",
                k.gpu_rays, k.gpu_missed, k.gpu_false_hits, k.gpu_wrong_t, k.gpu_max_t_err
            );
            assert_eq!((k.gpu_missed, k.gpu_false_hits, k.gpu_wrong_t), (0, 0, 0), "{name} {view:?} on the GPU");
        }
    }
}

#[test]
fn down_the_axis() {
    run(View::Axis);
}

#[test]
fn within_a_ten_thousandth_of_the_axis() {
    run(View::NearAxis);
}

#[test]
fn horizontal_lines_at_the_joints() {
    run(View::Joints);
}

#[test]
fn grazing_the_widest_bulge() {
    run(View::Grazing);
}

#[test]
fn from_the_side() {
    run(View::Side);
}

#[test]
fn from_a_thousand_bounds() {
    run(View::Far);
}

#[test]
fn from_inside() {
    run(View::Inside);
}

/// Rays built tangent to the surface at random points and directions, then
/// moved off it along the normal by a log-uniform 10^-8 .. 10^-2 B,
/// outwards or inwards: the number of crossings against the reference,
/// binned by the ray's distance x from a change of topology (in units of B;
/// bin k holds 10^-(k+1) < x <= 10^-k), as the reference estimates it for
/// steep lines; lines within 1e-3 of level, which `lathe_robust` judges by
/// their neighbours, are counted apart. Rays beyond `MARGIN` must all
/// agree; the agreement closer in is printed, to show where f32 gives out.
#[test]
fn tangent_rays_hit_or_miss_like_the_reference() {
    let mut rng = Rng(11);
    let mut next = move || f64::from(rng.unit());
    for (name, keys) in profiles() {
        let l = lathe(&keys);
        let b = l.bound;
        let mut agree = [0usize; 11];
        let mut total = [0usize; 11];
        let cases: Vec<[f64; 6]> = (0..20_000).map(|_| [next(), next(), next(), next(), next(), next()]).collect();
        let prim = &l.data.primitives[0];
        let results: Vec<(usize, bool, bool)> = cases
            .par_iter()
            .map(|&[a, c, e, f, g, h]| {
                // A surface point, its normal and a tangent direction there
                #[expect(clippy::cast_possible_truncation, reason = "a in [0, 1): the index is below the count")]
                let seg = &l.segments[((a * l.segments.len() as f64) as usize).min(l.segments.len() - 1)];
                let (p2, t2) = (seg.at(c), seg.tangent(c));
                let phi = e * std::f64::consts::TAU;
                let (radial, azimuthal) =
                    (DVec3::new(phi.cos(), 0.0, phi.sin()), DVec3::new(-phi.sin(), 0.0, phi.cos()));
                let p = radial * p2.x + DVec3::Y * p2.y;
                let along = (radial * t2.x + DVec3::Y * t2.y).normalize();
                let n = (radial * t2.y - DVec3::Y * t2.x).normalize();
                let w = f * std::f64::consts::TAU;
                let tangent = along * w.cos() + azimuthal * w.sin();
                #[expect(clippy::cast_possible_truncation, reason = "g in [0, 1): the floor of g 10^6 fits a u64")]
                let side = if (g * 1e6) as u64 % 2 == 0 { 1.0 } else { -1.0 };
                let offset = 10f64.powf(-8.0 + 6.0 * g) * b * side;
                let back = 3.0 * b * (1.0 + h);
                let o = p + offset * n - back * tangent;
                let ray = Ray::new(o.as_vec3(), tangent.as_vec3());
                let hits = intersect_primitive(prim, &l.data.shape_data, &ray);
                let (oo, dd) = object_ray(prim, &ray);
                let re = lathe_reference(&l.segments, l.shape.is_closed(), oo.as_dvec3(), dd.as_dvec3());
                // Bin 10: the level lines (no estimate)
                #[expect(clippy::cast_possible_truncation, reason = "`as` saturates, and the min takes it to 0..=9")]
                let bin = if re.extremum.is_infinite() {
                    10
                } else {
                    ((-(re.extremum / b).log10()).floor().max(0.0) as usize).min(9)
                };
                let robust =
                    lathe_robust(&l.segments, l.shape.is_closed(), oo.as_dvec3(), dd.as_dvec3(), &re, MARGIN * b);
                (bin, hits.count as usize == re.t.len().min(MAX_SHAPE_HITS), robust)
            })
            .collect();
        for (bin, ok, beyond_margin) in results {
            assert!(ok || !beyond_margin, "{name}: a ray beyond the margin from tangency disagrees");
            total[bin] += 1;
            agree[bin] += ok as usize;
        }
        let mut line = format!("FIGURE lathe tangent {name}: agreeing/rays by distance x from tangency:");
        for k in 0..10 {
            if total[k] > 0 {
                line += &format!(" x<=1e-{k}: {}/{}", agree[k], total[k]);
            }
        }
        line += &format!(" level: {}/{}", agree[10], total[10]);
        eprintln!("{line}");
    }
}

/// Rays exactly along the axis (down and up, through the poles), which
/// the grids' cell centres never quite reach, and exactly level lines
/// through the axis and 1e-3 B beside it, at each segment's first knot
/// (exactly its f32 height in object space) and halfway along it.
#[test]
fn exact_axis_and_joint_rays() {
    let mut compared = 0;
    for (name, keys) in profiles() {
        let l = lathe(&keys);
        let prim = &l.data.primitives[0];
        let b = l.bound;
        let mut cases = vec![(DVec3::Y * 3.0 * b, -DVec3::Y), (-DVec3::Y * 3.0 * b, DVec3::Y)];
        for s in &l.segments {
            for h in [s.start.y, 0.5 * (s.start.y + s.end.y)] {
                cases.push((DVec3::new(-3.0 * b, h, 0.0), DVec3::X));
                cases.push((DVec3::new(-3.0 * b, h, 1e-3 * b), DVec3::X));
            }
        }
        for (c, (o, d)) in cases.into_iter().enumerate() {
            let ray = Ray::new(o.as_vec3(), d.as_vec3());
            let hits = intersect_primitive(prim, &l.data.shape_data, &ray);
            let (oo, dd) = object_ray(prim, &ray);
            let re = lathe_reference(&l.segments, l.shape.is_closed(), oo.as_dvec3(), dd.as_dvec3());
            // The axial rays meet the poles, where the reference's features are (no margin there)
            if c >= 2 && !lathe_robust(&l.segments, l.shape.is_closed(), oo.as_dvec3(), dd.as_dvec3(), &re, MARGIN * b)
            {
                continue;
            }
            assert_eq!(hits.count as usize, re.t.len().min(MAX_SHAPE_HITS), "{name}: o {o} d {d}: {hits:?} vs {re:?}");
            for (n, (t, t_ref)) in hits.t.iter().zip(&re.t).enumerate() {
                assert!((f64::from(*t) - t_ref).abs() < T_TOL * b, "{name}: o {o} d {d}: {hits:?} vs {re:?}");
                assert!(same_crossing(&hits, n, &re, l.shape.is_closed()), "{name}: o {o} d {d}: {hits:?} vs {re:?}");
            }
            compared += 1;
        }
    }
    eprintln!("FIGURE lathe exact axis and knot rays: compared={compared}");
    assert!(compared > 40, "only {compared} rays compared");
}

/// A seeded uniform number in [-1, 1).
fn rng(seed: u32) -> impl FnMut() -> f64 {
    let mut rng = Rng(seed);
    move || rng.signed_f64()
}

/// The outward normal of the f64 profile at the reference's crossing `at`
/// (segment, parameter) through the point `p`.
fn normal_f64(s: &Shape, at: (usize, f64), p: DVec3) -> DVec3 {
    let seg = profile_segments(&s.data)[at.0];
    let tangent = seg.tangent(at.1);
    let side = if s.params.z == 0.0 { 1.0 } else { f64::from(s.params.z) };
    let rho = (p.x * p.x + p.z * p.z).sqrt();
    let (cx, cz) = if rho > 0.0 { (p.x / rho, p.z / rho) } else { (0.0, 0.0) };
    side * DVec3::new(tangent.y * cx, -tangent.x, tangent.y * cz)
}

#[test]
#[expect(clippy::cast_possible_truncation, reason = "seeded numbers in [-1, 1), rounded to the rays' f32")]
fn the_scene_path_places_and_shades_it() {
    // A lathe scaled unevenly in the scene: the world normals from the CPU
    // ray batch against the f64 reference's, mapped by the inverse transpose
    let src = "[camera]\nposition = [0, 0, 8]\n[[object]]\ntype = \"lathe\"\nspline = \"cubic\"\n\
               points = [[0.4, 0.5], [1.0, 0.2], [1.4, 0.9], [0.9, 1.1], [0.6, 1.5], [0.4, 0.5], [1.0, 0.2], [1.4, 0.9]]\n\
               transform = [{ scale = [1.5, 0.5, 0.8] }, { rotate_x = 30 }, { translate = [0.5, 0, 0] }]\n";
    let scene = glint::scene::Scene::parse(std::path::Path::new("t.toml"), src).unwrap();
    let options = glint::scene::build::RenderOptions { width: Some(8), height: Some(8), spp: Some(1), max_depth: None };
    let (data, _) = glint::scene::build::build(&scene, &options);
    let object = &scene.objects[0];
    let world_from_object = object.world_from_object;
    let object_from_world = world_from_object.inverse();
    let normal_from_object = DMat3::from_mat4(object_from_world).transpose();
    let mut next = rng(4);
    let (mut checked, mut max_n) = (0, 0.0f64);
    let rays: Vec<Ray> = (0..2000)
        .map(|_| {
            let o = Vec3::new(next() as f32 * 4.0, next() as f32 * 4.0, 8.0);
            let target = Vec3::new(next() as f32 * 1.5 + 0.5, next() as f32, next() as f32 * 0.5);
            Ray::new(o, (target - o).normalize())
        })
        .collect();
    let hits = glint::cpu::ray_batch::intersect_rays(&data, &rays);
    for (ray, h) in rays.iter().zip(&hits) {
        let (o, d) = (
            object_from_world.transform_point3(ray.origin.as_dvec3()),
            object_from_world.transform_vector3(ray.direction.as_dvec3()),
        );
        let s = &object.shape;
        let re = lathe_reference(&profile_segments(&s.data), true, o, d);
        let robust = lathe_robust(&profile_segments(&s.data), true, o, d, &re, 1e-4);
        if !robust || re.t.is_empty() != (h.prim == NO_PRIMITIVE) {
            assert!(!robust, "hit {} vs reference {:?}", h.prim, re.t);
            continue;
        }
        if re.t.is_empty() {
            continue;
        }
        let p_ref = o + re.t[0] * d;
        let n_ref = (normal_from_object * normal_f64(s, re.at[0], p_ref)).normalize();
        let angle = h.n.truncate().as_dvec3().dot(n_ref).clamp(-1.0, 1.0).acos();
        assert!(angle < 2e-3, "normal off by {angle}");
        max_n = max_n.max(angle);
        checked += 1;
    }
    eprintln!("FIGURE lathe scene: max_world_normal_err={max_n:e} hits={checked}");
    assert!(checked > 300, "only {checked} hits");
}

#[test]
fn parse_errors_are_located_and_say_what_to_change() {
    let object = |body: &str| {
        let src = format!("[camera]\n[[object]]\ntype = \"lathe\"\n{body}\n");
        glint::scene::Scene::parse(std::path::Path::new("t.toml"), &src).map_err(|e| e.to_string())
    };
    for (body, located, needle) in [
        ("", "t.toml:2:1", "a lathe needs `points`"),
        ("points = [[0, 0]]", "t.toml:4:10", "a linear lathe needs at least 2 points, not 1"),
        ("spline = \"cubic\"\npoints = [[0, 0], [1, 1], [1, 2]]", "t.toml:5:10", "a cubic lathe needs at least 4"),
        ("spline = \"bezier\"\npoints = [[0, 0], [1, 1], [1, 2], [0, 3], [1, 3]]", "t.toml:5:10", "groups of 4"),
        ("spline = \"spiral\"\npoints = [[0, 0], [1, 1]]", "t.toml:4:10", "must be one of \"linear\", \"quadratic\""),
        ("spline = 3\npoints = [[0, 0], [1, 1]]", "t.toml:4:10", "must be one of"),
        ("points = [[0, 0, 0], [1, 1, 1]]", "t.toml:4:10", "`points` must be an array of arrays of 2 numbers"),
        ("points = [[0, 0], [1, nan]]", "t.toml:4:10", "points[1] must be finite"),
        ("points = [[0, 0], [-0.5, 1], [1, 2]]", "t.toml:4:10", "points[1] lies on the curve and has radius -0.5"),
        (
            "spline = \"bezier\"\npoints = [[0.1, 0], [-2, 0.3], [-2, 0.6], [0.1, 1]]",
            "t.toml:5:10",
            "the bezier segment from points[0] swings below the axis",
        ),
        ("points = [[0, 0], [0, 1]]", "t.toml:4:10", "every point of the profile is on the axis"),
        ("points = [[0, 0], [1, 1], [0, 0]]", "t.toml:4:10", "encloses no area"),
        ("radius = 1\npoints = [[0, 0], [1, 1]]", "t.toml:4:10", "`radius` is not a key of a lathe"),
    ] {
        let e = object(body).expect_err(body);
        assert!(e.starts_with(located) && e.contains(needle), "{body}: {e}");
    }
    // A quadratic's first point and a cubic's first and last are controls: they may be below the axis
    assert!(object("spline = \"quadratic\"\npoints = [[-1, 0], [0.5, 0.5], [0.5, 1]]").is_ok());
    assert!(object("spline = \"cubic\"\npoints = [[-1, 0], [0.5, 0.5], [0.5, 1], [-1, 2]]").is_ok());
}
