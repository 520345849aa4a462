//! The tessellated teapot against its exact patches on dense ray grids
//! where tessellations leak or speckle: the spout's and the handle's
//! junctions with the body, the lid and rim seen straight down the axis,
//! and rays grazing the body's silhouette.
//!
//! The reference is each ray's first crossing with the exact bicubic
//! patches in f64, by subdivision: a patch whose control points' box the
//! ray misses is left out (the patch lies inside that box), the others are
//! split in four by de Casteljau's halving until their box is smaller than
//! [`LEAF`], where the crossing with the two triangles of the piece's
//! corners stands for the piece's (off from the surface by a few times
//! `LEAF^2` times the curvature, far below every tolerance here).
//!
//! The tessellation lies within `flatness` of the surface (its own test
//! checks that bound), so each ray must agree with the reference unless it
//! passes within that distance of a silhouette. A ray on which they
//! disagree (one hits, the other misses) is tested again with the four
//! rays beside it at a distance [`OFFSET`] `= 2 flatness` (along two
//! directions perpendicular to it): if all five hit the exact surface, the
//! ray is at least `2 flatness / sqrt 2 > flatness` from every silhouette
//! and the tessellation must hit it too (else it is a hole); if all five
//! miss, it must miss (else a speckle). Where both hit, the first
//! crossings must agree to within `1.5 flatness / cos(theta)`: the
//! tessellation's distance from the surface along a ray meeting the
//! surface at `theta` from its normal, with half again for the surface's
//! curvature over a triangle; rays more grazing than 87 degrees are
//! counted, not checked (their crossing's position is then the
//! silhouette's business); near a depth edge (see [`judge`]) the first
//! crossing may be either sheet's. Both the CPU path and the GPU's ray-batch
//! kernel are held to these rules.

mod common;

use glam::DVec3;
use glint::math::Ray;
use glint::mesh::patch::{parse_patches, BezierPatch, DEFAULT_FLATNESS};
use glint::scene::build::SceneData;
use glint::scene::Scene;
use glint::shared::NO_PRIMITIVE;
use rayon::prelude::*;

/// The grid is 320 x 320 rays.
const N: usize = 320;

/// The reference's pieces are split down to this size (teapot units; the
/// teapot is about 6.4 across).
const LEAF: f64 = 1e-4;

/// The scene's flatness: the teapot's default (5e-4 of its extent).
fn flatness() -> f64 {
    let patches = teapot();
    let lo = patches.iter().flat_map(|p| p.points).fold(DVec3::INFINITY, DVec3::min);
    let hi = patches.iter().flat_map(|p| p.points).fold(DVec3::NEG_INFINITY, DVec3::max);
    DEFAULT_FLATNESS * (hi - lo).length()
}

/// The distance of the rays beside a disagreeing one, in units of the
/// flatness.
const OFFSET: f64 = 2.0;

/// Newell's patches.
fn teapot() -> Vec<BezierPatch> {
    parse_patches(&std::fs::read_to_string(common::scenes_dir().join("meshes/teapot.patches")).unwrap()).unwrap()
}

/// The patch's control points halved along u (within each row) and along
/// v (down the columns): four quarters.
fn quarters(p: &[DVec3; 16]) -> [[DVec3; 16]; 4] {
    // Split four cubics given by index steps
    fn halve(q: [DVec3; 4]) -> ([DVec3; 4], [DVec3; 4]) {
        let a = [(q[0] + q[1]) * 0.5, (q[1] + q[2]) * 0.5, (q[2] + q[3]) * 0.5];
        let b = [(a[0] + a[1]) * 0.5, (a[1] + a[2]) * 0.5];
        let m = (b[0] + b[1]) * 0.5;
        ([q[0], a[0], b[0], m], [m, b[1], a[2], q[3]])
    }
    let mut left = [DVec3::ZERO; 16];
    let mut right = [DVec3::ZERO; 16];
    for r in 0..4 {
        let (a, b) = halve([p[4 * r], p[4 * r + 1], p[4 * r + 2], p[4 * r + 3]]);
        left[4 * r..4 * r + 4].copy_from_slice(&a);
        right[4 * r..4 * r + 4].copy_from_slice(&b);
    }
    let down = |s: &[DVec3; 16]| {
        let mut top = [DVec3::ZERO; 16];
        let mut bottom = [DVec3::ZERO; 16];
        for c in 0..4 {
            let (a, b) = halve([s[c], s[4 + c], s[8 + c], s[12 + c]]);
            for r in 0..4 {
                top[4 * r + c] = a[r];
                bottom[4 * r + c] = b[r];
            }
        }
        (top, bottom)
    };
    let (a, b) = down(&left);
    let (c, d) = down(&right);
    [a, b, c, d]
}

/// Where the ray `o + t d` enters the box, if it meets it before `t_max`.
fn box_entry(o: DVec3, inv_d: DVec3, lo: DVec3, hi: DVec3, t_max: f64) -> Option<f64> {
    let t0 = (lo - o) * inv_d;
    let t1 = (hi - o) * inv_d;
    let near = t0.min(t1).max_element().max(0.0);
    let far = t0.max(t1).min_element().min(t_max);
    (near <= far).then_some(near)
}

/// The crossing with the triangle `a b c` in f64 (Möller-Trumbore), with
/// the cosine of the angle between the ray and the normal.
fn triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, f64)> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let s = o - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    // A sliver of tolerance so no crossing slips between neighbouring pieces
    let eps = 1e-9;
    if u < -eps || v < -eps || u + v > 1.0 + eps {
        return None;
    }
    let t = e2.dot(q) / det;
    let n = e1.cross(e2);
    (t > 0.0).then(|| (t, (d.dot(n) / (d.length() * n.length())).abs()))
}

/// The first crossing of the ray with the piece `p` before `best.0`.
fn piece_hit(o: DVec3, d: DVec3, inv_d: DVec3, p: &[DVec3; 16], best: &mut Option<(f64, f64)>) {
    let lo = p.iter().fold(DVec3::INFINITY, |a, q| a.min(*q));
    let hi = p.iter().fold(DVec3::NEG_INFINITY, |a, q| a.max(*q));
    let pad = DVec3::splat(1e-12);
    let t_max = best.map_or(f64::INFINITY, |b| b.0);
    if box_entry(o, inv_d, lo - pad, hi + pad, t_max).is_none() {
        return;
    }
    if (hi - lo).max_element() < LEAF {
        for (a, b, c) in [(p[0], p[3], p[15]), (p[0], p[15], p[12])] {
            if let Some(hit) = triangle(o, d, a, b, c) {
                if best.is_none_or(|b| hit.0 < b.0) {
                    *best = Some(hit);
                }
            }
        }
        return;
    }
    for q in quarters(p) {
        piece_hit(o, d, inv_d, &q, best);
    }
}

/// The first crossing of the ray with the exact patches: `t` and the
/// cosine of its angle with the surface normal.
fn reference(patches: &[BezierPatch], o: DVec3, d: DVec3) -> Option<(f64, f64)> {
    let inv_d = d.recip();
    let mut best = None;
    for p in patches {
        piece_hit(o, d, inv_d, &p.points, &mut best);
    }
    best
}

/// A view: rays from `eye` through a square of half-size `half` around
/// `target`, perpendicular to the view line.
#[derive(Clone, Copy, Debug)]
struct View {
    eye: DVec3,
    target: DVec3,
    half: f64,
}

/// The views of the module doc (the teapot's z is up).
const VIEWS: [(&str, View); 4] = [
    ("spout junction", View { eye: DVec3::new(5.0, 3.5, 1.6), target: DVec3::new(1.9, 0.3, 1.0), half: 0.7 }),
    ("handle junction", View { eye: DVec3::new(-5.0, -3.0, 2.2), target: DVec3::new(-2.0, 0.0, 1.5), half: 1.1 }),
    ("lid and rim from above", View { eye: DVec3::new(0.02, 0.01, 9.0), target: DVec3::new(0.0, 0.0, 2.4), half: 1.7 }),
    ("grazing the body", View { eye: DVec3::new(0.0, -12.0, 1.3), target: DVec3::new(1.99, 0.0, 1.3), half: 0.25 }),
];

/// The grid's rays: origin and unit direction.
fn rays(view: View) -> Vec<(DVec3, DVec3)> {
    let w = (view.target - view.eye).normalize();
    let e1 = w.any_orthonormal_vector();
    let e2 = w.cross(e1);
    let mut out = Vec::with_capacity(N * N);
    for j in 0..N {
        for i in 0..N {
            let a = ((i as f64 + 0.5) / N as f64 * 2.0 - 1.0) * view.half;
            let b = ((j as f64 + 0.5) / N as f64 * 2.0 - 1.0) * view.half;
            let p = view.target + e1 * a + e2 * b;
            out.push((view.eye, (p - view.eye).normalize()));
        }
    }
    out
}

/// What one path's hits came to on one view.
#[derive(Default, Debug)]
struct Tally {
    rays: usize,
    near_silhouette: usize,
    holes: usize,
    speckles: usize,
    grazing: usize,
    wrong_t: usize,
    max_t_err_over_allowed: f64,
}

/// Holds `hits` (per ray, the path's first `t`, or `None` where it did not
/// trace that ray) to the reference. Where both hit but the crossings
/// differ by more than allowed, the ray may be near a depth edge (the rim
/// in front of the lid, the handle before the body): the tessellation may
/// then meet the sheet in front where the surface meets the one behind.
/// That is told apart from a wrong crossing by the rays beside it: on one
/// continuous sheet, all four meet the surface within the sheet's tilt of
/// the ray's own crossing.
fn judge(
    patches: &[BezierPatch],
    rays: &[(DVec3, DVec3)],
    refs: &[Option<(f64, f64)>],
    hits: &[Option<Option<f64>>],
) -> Tally {
    let flatness = flatness();
    let beside = |o: DVec3, d: DVec3, step: f64| {
        let e1 = d.any_orthonormal_vector();
        let e2 = d.cross(e1);
        [e1, -e1, e2, -e2].map(|e| reference(patches, o + e * step, d))
    };
    let mut k = Tally::default();
    for ((&(o, d), reference_hit), hit) in rays.iter().zip(refs).zip(hits) {
        let Some(hit) = *hit else { continue };
        k.rays += 1;
        match (reference_hit, hit) {
            (Some((t_ref, cos)), Some(t)) => {
                if *cos < 0.05 {
                    k.grazing += 1;
                    continue;
                }
                let allowed = 1.5 * flatness / cos;
                let err = (t - t_ref).abs();
                if err <= allowed {
                    k.max_t_err_over_allowed = k.max_t_err_over_allowed.max(err / allowed);
                    continue;
                }
                // Off by more: wrong unless the ray is near a depth edge, where the surface
                // beside it is not one continuous sheet (a beside ray misses, or its crossing
                // is farther along than the sheet's tilt explains)
                let step = OFFSET * flatness;
                let continuous = beside(o, d, step)
                    .iter()
                    .all(|b| b.is_some_and(|(t_b, _)| (t_b - t_ref).abs() <= 4.0 * step / cos));
                if continuous {
                    k.wrong_t += 1;
                    k.max_t_err_over_allowed = k.max_t_err_over_allowed.max(err / allowed);
                } else {
                    k.near_silhouette += 1;
                }
            }
            (None, None) => {}
            (r, _) => {
                // Look beside the ray: only near a silhouette may the two differ
                let beside = beside(o, d, OFFSET * flatness).map(|b| b.is_some());
                if r.is_some() && beside.iter().all(|&b| b) {
                    k.holes += 1;
                } else if r.is_none() && beside.iter().all(|&b| !b) {
                    k.speckles += 1;
                } else {
                    k.near_silhouette += 1;
                }
            }
        }
    }
    k
}

/// The teapot alone, placed with the identity (world space is its own).
fn scene_data() -> SceneData {
    let source = "[camera]\n[[object]]\ntype = \"bicubic_patch\"\nfile = \"meshes/teapot.patches\"\n";
    let scene = Scene::parse(&common::scenes_dir().join("teapot-grid.toml"), source).unwrap_or_else(|e| panic!("{e}"));
    common::build(&scene, 16, 16, 1).0
}

/// The first hits of the path's ray-batch routine, `None` for a miss.
fn first_t(records: &[glint::shared::BatchHitRecord]) -> impl Iterator<Item = Option<f64>> + '_ {
    records.iter().map(|h| (h.prim != NO_PRIMITIVE).then_some(f64::from(h.t)))
}

fn run(name: &str, view: View) {
    let patches = teapot();
    let data = scene_data();
    let rays = rays(view);
    let refs: Vec<Option<(f64, f64)>> = rays.par_iter().map(|&(o, d)| reference(&patches, o, d)).collect();
    let hit_count = refs.iter().filter(|r| r.is_some()).count();
    assert!(hit_count > N * N / 20, "{name}: the view shows little of the teapot ({hit_count} hits)");
    let as_rays: Vec<Ray> = rays.iter().map(|&(o, d)| Ray::new(o.as_vec3(), d.as_vec3())).collect();
    // The CPU path traces every ray
    let cpu: Vec<Option<Option<f64>>> =
        first_t(&glint::cpu::ray_batch::intersect_rays(&data, &as_rays)).map(Some).collect();
    let k = judge(&patches, &rays, &refs, &cpu);
    eprintln!("FIGURE teapot {name} cpu: reference_hits={hit_count} {k:?}");
    assert_eq!((k.holes, k.speckles, k.wrong_t), (0, 0, 0), "{name} on the CPU: {k:?}");
    // The GPU traces every eighth ray on a CPU adapter (llvmpipe), in a staggered pattern
    if let Some(gpu) = common::gpu() {
        let stride = if gpu.ctx.info.device_type == wgpu::DeviceType::Cpu { 8 } else { 1 };
        let traced = |i: usize| (i + i / N) % stride == 0;
        let subset: Vec<Ray> = as_rays.iter().enumerate().filter(|&(i, _)| traced(i)).map(|(_, r)| *r).collect();
        let batch = common::ray_batch_for(gpu, &data);
        let records = batch.intersect_rays(&gpu.ctx.device, &gpu.ctx.queue, &data, &subset).expect("GPU ray batch");
        let mut hits = first_t(&records);
        let gpu_hits: Vec<Option<Option<f64>>> =
            (0..rays.len()).map(|i| if traced(i) { hits.next() } else { None }).collect();
        let k = judge(&patches, &rays, &refs, &gpu_hits);
        eprintln!("FIGURE teapot {name} gpu: {k:?}");
        assert_eq!((k.holes, k.speckles, k.wrong_t), (0, 0, 0), "{name} on the GPU: {k:?}");
    }
}

#[test]
fn at_the_spout_junction() {
    run(VIEWS[0].0, VIEWS[0].1);
}

#[test]
fn at_the_handle_junction() {
    run(VIEWS[1].0, VIEWS[1].1);
}

#[test]
fn down_onto_the_lid_and_rim() {
    run(VIEWS[2].0, VIEWS[2].1);
}

#[test]
fn grazing_the_body() {
    run(VIEWS[3].0, VIEWS[3].1);
}
