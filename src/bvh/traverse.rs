//! The reference BVH traversal and the ray-box test.
//!
//! Twin: `shaders/bvh.wgsl` holds [`ray_box_query`], [`ray_box`],
//! [`bvh_dir_is_neg`] and the node accessors (`bvh_is_leaf`, `bvh_count`,
//! `bvh_axis`) under the same names with the same comments. WGSL has no
//! closures, so the loop of [`traverse`] is generated per shape kind; it
//! must visit nodes and items in exactly the order documented on
//! [`traverse`], so that both paths break ties between equal `t` alike.
//!
//! WGSL may assume finite math, so nothing here relies on `inf`: direction
//! components too small to invert are replaced before dividing (see
//! [`ray_box_query`]), and a missed box returns the finite [`BVH_BOX_MISS`].

use glam::Vec3;

use super::{BvhNode, BVH_STACK_SIZE};

/// Direction components smaller than this in magnitude are replaced by it
/// (with the sign rule of [`ray_box_query`]) before inverting, so that the
/// inverse direction is finite: at most about 1e30 in magnitude.
pub const BVH_MIN_DIR: f32 = 1.0e-30;

/// What [`ray_box`] returns for a box the ray misses: larger than any
/// `t_max` the renderers use (`T_FAR` = 1e30 included).
pub const BVH_BOX_MISS: f32 = 3.0e38;

/// pbrt-v4's `gamma(3)`: the bound `3 u / (1 - 3 u)` (u = 2^-24) on the
/// relative rounding error of the slab distance `(bound - o) * inv_d`.
const GAMMA3: f32 = 3.0 * (f32::EPSILON * 0.5) / (1.0 - 3.0 * (f32::EPSILON * 0.5));

/// The factor `1 + 2 gamma(3)` applied to a box's far distance so that
/// rounding never makes the ray leave the box before it enters it (pbrt-v4
/// `Bounds3::IntersectP`; Ize, "Robust BVH Ray Traversal", JCGT 2013).
pub const BVH_FAR_SCALE: f32 = 1.0 + 2.0 * GAMMA3;

/// A ray prepared for box tests: its origin and its componentwise inverse
/// direction, finite (see [`ray_box_query`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayBoxQuery {
    /// The ray's origin.
    pub o: Vec3,
    /// `1 / d`, with components of `d` below [`BVH_MIN_DIR`] replaced first.
    pub inv_d: Vec3,
}

impl RayBoxQuery {
    /// The query of the ray `o + t d` (see [`ray_box_query`]).
    pub fn new(o: Vec3, d: Vec3) -> Self {
        ray_box_query(o, d)
    }
}

/// The query of the ray `o + t d`. A component of `d` smaller in magnitude
/// than [`BVH_MIN_DIR`] (zero included) is replaced by `-BVH_MIN_DIR` when
/// it is negative and by `BVH_MIN_DIR` otherwise (so both zeros count as
/// positive), which keeps `1 / d` finite; such a ray moves less than
/// `1e-30 t` along that axis, so the box test is unchanged for any `t` a
/// scene uses. The same sign decides the near child in [`traverse`].
pub fn ray_box_query(o: Vec3, d: Vec3) -> RayBoxQuery {
    // Replace components too small to invert, keeping the sign (zeros count as positive)
    let safe = |c: f32| {
        if c.abs() < BVH_MIN_DIR {
            if c < 0.0 {
                -BVH_MIN_DIR
            } else {
                BVH_MIN_DIR
            }
        } else {
            c
        }
    };
    let safe_d = Vec3::new(safe(d.x), safe(d.y), safe(d.z));
    RayBoxQuery { o, inv_d: 1.0 / safe_d }
}

/// The distance at which the ray enters the box `[bounds_min, bounds_max]`
/// (0 when it starts inside), if it meets the box within `[0, t_max]`;
/// otherwise [`BVH_BOX_MISS`], which is larger than `t_max`.
///
/// Slab test with the far distance grown by [`BVH_FAR_SCALE`], so it is
/// conservative: a box the exact ray touches is never reported missed.
pub fn ray_box(q: &RayBoxQuery, bounds_min: Vec3, bounds_max: Vec3, t_max: f32) -> f32 {
    // Intersect the three slabs
    let t0 = (bounds_min - q.o) * q.inv_d;
    let t1 = (bounds_max - q.o) * q.inv_d;
    let t_lo = t0.min(t1);
    let t_hi = t0.max(t1);
    // Enter at the last near plane, leave at the first far plane (grown so
    // that rounding never culls a box the ray touches)
    let t_near = t_lo.x.max(t_lo.y).max(t_lo.z.max(0.0));
    let t_far = t_hi.x.min(t_hi.y).min(t_hi.z) * BVH_FAR_SCALE;
    if t_near <= t_far.min(t_max) {
        return t_near;
    }
    BVH_BOX_MISS
}

/// Whether the ray goes towards -inf along `axis` (so the right child, with
/// the larger coordinates, is the near one).
pub fn bvh_dir_is_neg(q: &RayBoxQuery, axis: u32) -> bool {
    q.inv_d[axis.min(2) as usize] < 0.0
}

/// The item a traversal accepted and its distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BvhHit {
    /// The item's index, relative to the BVH's first item.
    pub item: u32,
    /// Its hit distance.
    pub t: f32,
}

/// Traverses `nodes` (one BVH, its root first) with the ray `q`, calling
/// `test_item(item, closest)` for the items of the leaves it reaches, and
/// returns the nearest accepted hit (or with `any`, the first one).
///
/// `test_item` returns the item's hit distance, or any value that is not in
/// `(0, closest)` for a miss (`NO_HIT`, `T_FAR`, ...); `closest` is the
/// nearest distance accepted so far (`t_max` at first), so the test may stop
/// early. A hit is accepted when `0 < t < closest`, and then becomes
/// `closest`.
///
/// Visiting order, which the generated WGSL loop replicates exactly:
/// 1. start at node 0 with an empty stack and `closest = t_max`;
/// 2. visit the current node if `ray_box(q, bounds, closest) < closest`;
///    otherwise go to step 5;
/// 3. a visited leaf tests its items `offset, offset + 1, ...` in order,
///    each against the current `closest` (strict `<`, so of equal `t` the
///    first tested wins); with `any` the first accepted hit ends the
///    traversal; then go to step 5;
/// 4. a visited interior node pushes its far child and makes its near child
///    current, then goes to step 2: if `bvh_dir_is_neg(q, axis)`, the near
///    child is the right one (`offset`) and the far the left (`node + 1`);
///    otherwise the reverse. If the stack is full (never for a tree from
///    [`super::build()`]) both children are skipped;
/// 5. pop the next current node and go to step 2; stop when the stack is
///    empty.
pub fn traverse<F>(nodes: &[BvhNode], q: &RayBoxQuery, t_max: f32, any: bool, mut test_item: F) -> Option<BvhHit>
where
    F: FnMut(u32, f32) -> f32,
{
    let mut closest = t_max;
    let mut hit = None;
    let mut stack = [0u32; BVH_STACK_SIZE];
    let mut stack_len = 0usize;
    let mut current = 0u32;
    while let Some(node) = nodes.get(current as usize) {
        // Visit the node if the ray enters its box before the closest hit
        if ray_box(q, Vec3::from(node.bounds_min), Vec3::from(node.bounds_max), closest) < closest {
            if node.is_leaf() {
                // Test the leaf's items in order; a later one wins only if strictly nearer
                for item in node.offset..node.offset.saturating_add(node.count()) {
                    let t = test_item(item, closest);
                    if t > 0.0 && t < closest {
                        closest = t;
                        hit = Some(BvhHit { item, t });
                        if any {
                            return hit;
                        }
                    }
                }
            } else if stack_len < BVH_STACK_SIZE {
                // Go to the near child, pushing the far one
                if bvh_dir_is_neg(q, node.axis()) {
                    stack[stack_len] = current + 1;
                    current = node.offset;
                } else {
                    stack[stack_len] = node.offset;
                    current += 1;
                }
                stack_len += 1;
                continue;
            }
        }
        // Resume at the most recently pushed far child
        if stack_len == 0 {
            break;
        }
        stack_len -= 1;
        current = stack[stack_len];
    }
    hit
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::testing::{ball_box, random_balls, random_ray, ray_ball, Ball, Rng};
    use crate::bvh::{build, Aabb, Bvh};
    use crate::math::T_FAR;

    /// The closest (or with `any`, the first) hit by testing every ball in
    /// input order.
    fn brute_force(balls: &[Ball], o: Vec3, d: Vec3, t_max: f32) -> Option<BvhHit> {
        let mut best: Option<BvhHit> = None;
        for (i, b) in balls.iter().enumerate() {
            let t = ray_ball(b, o, d);
            if t > 0.0 && t < best.map_or(t_max, |h| h.t) {
                best = Some(BvhHit { item: u32::try_from(i).unwrap(), t });
            }
        }
        best
    }

    #[test]
    fn closest_and_any_hit_agree_with_brute_force() {
        let mut rng = Rng(19);
        let mut hits = 0;
        let mut rays = 0;
        for n in [1, 2, 7, 50, 500, 3000] {
            for clustered in [false, true] {
                let balls = random_balls(&mut rng, n, clustered);
                let bvh: Bvh = build(&balls.iter().map(ball_box).collect::<Vec<_>>());
                let sorted = bvh.permute(&balls);
                for _ in 0..1500 {
                    let (o, mut d) = random_ray(&mut rng);
                    if rng.unit() < 0.5 {
                        // Aim at some ball, so that most rays hit something
                        let b = balls[rng.below(balls.len())];
                        d = (b.c + rng.in_cube(b.r) - o).normalize();
                    }
                    let t_max = if rng.unit() < 0.3 { rng.range(0.0, 20.0) } else { T_FAR };
                    let q = RayBoxQuery::new(o, d);
                    let expected = brute_force(&balls, o, d, t_max);
                    let got = traverse(&bvh.nodes, &q, t_max, false, |i, _| ray_ball(&sorted[i as usize], o, d));
                    rays += 1;
                    // Same nearest distance; on ties any item at that distance
                    match (expected, got) {
                        (None, None) => {}
                        (Some(e), Some(g)) => {
                            hits += 1;
                            assert_eq!(e.t, g.t, "n {n}: o {o} d {d} t_max {t_max}");
                            assert_eq!(ray_ball(&sorted[g.item as usize], o, d), g.t);
                        }
                        _ => panic!("n {n} clustered {clustered}: brute {expected:?} bvh {got:?}: o {o} d {d}"),
                    }
                    // Any hit: found exactly when there is one, and a real one
                    let any = traverse(&bvh.nodes, &q, t_max, true, |i, _| ray_ball(&sorted[i as usize], o, d));
                    assert_eq!(any.is_some(), expected.is_some(), "any-hit: o {o} d {d}");
                    if let Some(a) = any {
                        assert!(a.t > 0.0 && a.t < t_max && ray_ball(&sorted[a.item as usize], o, d) == a.t);
                    }
                }
            }
        }
        assert!(hits > rays / 5, "only {hits} of {rays} rays hit");
    }

    #[test]
    fn ties_go_to_the_first_item_visited() {
        // Two copies of one ball: the leaf tests them in order, strict <
        let ball = Ball { c: Vec3::ZERO, r: 1.0 };
        let bvh = build(&[ball_box(&ball), ball_box(&ball)]);
        let q = RayBoxQuery::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        let hit = traverse(&bvh.nodes, &q, T_FAR, false, |_, _| ray_ball(&ball, q.o, Vec3::Z));
        assert_eq!(hit, Some(BvhHit { item: 0, t: 4.0 }));
        // Nothing nearer than t_max is accepted, nor a t at t_max
        assert_eq!(traverse(&bvh.nodes, &q, 4.0, false, |_, _| ray_ball(&ball, q.o, Vec3::Z)), None);
        assert_eq!(traverse(&[], &q, T_FAR, false, |_, _| 1.0), None);
    }

    #[test]
    fn the_bvh_tests_far_fewer_items_than_brute_force() {
        let mut rng = Rng(23);
        let balls = random_balls(&mut rng, 5000, false);
        let n = balls.len();
        let bvh = build(&balls.iter().map(ball_box).collect::<Vec<_>>());
        let mut tests = 0usize;
        let rays = 500;
        for _ in 0..rays {
            let (o, d) = random_ray(&mut rng);
            traverse(&bvh.nodes, &RayBoxQuery::new(o, d), T_FAR, false, |i, _| {
                tests += 1;
                ray_ball(&balls[bvh.order[i as usize] as usize], o, d)
            });
        }
        let mean = tests as f64 / rays as f64;
        assert!(mean < n as f64 / 20.0, "{mean} item tests per ray for {n} items");
        eprintln!("FIGURE bvh traversal: {mean:.1} item tests per ray over {n} balls");
    }

    /// Whether the f32 ray meets the closed box, decided in f64 (exact for
    /// these inputs up to f64 rounding), and its entry distance.
    fn reference_entry(b: &Aabb, o: Vec3, d: Vec3) -> Option<f64> {
        let (lo, hi, o, d) = (b.min.as_dvec3(), b.max.as_dvec3(), o.as_dvec3(), d.as_dvec3());
        let (mut t_near, mut t_far) = (0.0f64, f64::INFINITY);
        for a in 0..3 {
            if d[a] == 0.0 {
                if o[a] < lo[a] || o[a] > hi[a] {
                    return None;
                }
                continue;
            }
            let (t0, t1) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
            t_near = t_near.max(t0.min(t1));
            t_far = t_far.min(t0.max(t1));
        }
        (t_near <= t_far).then_some(t_near)
    }

    #[test]
    fn ray_box_never_misses_a_box_the_ray_touches() {
        let mut rng = Rng(29);
        let (mut touching, mut grazing) = (0, 0);
        for i in 0..200_000 {
            let c = rng.in_cube(50.0);
            let mut e = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * rng.range(1e-3, 10.0);
            if i % 5 == 0 {
                e[i % 3] = 0.0; // a flat box, like an axis-aligned triangle's
            }
            let b = Aabb::new(c - e, c + e);
            // Aim at a point of the box: inside, or snapped to a face, an edge or a corner
            let mut p = b.min + (b.max - b.min) * Vec3::new(rng.unit(), rng.unit(), rng.unit());
            for a in 0..3 {
                if rng.unit() < 0.3 {
                    p[a] = if rng.unit() < 0.5 { b.min[a] } else { b.max[a] };
                }
            }
            let (_, mut d) = random_ray(&mut rng);
            if i % 7 == 0 {
                d = rng.direction() * rng.range(1e-3, 1e3); // unnormalised, as in object space
            }
            let o = p - d * rng.range(0.0, 30.0);
            let q = RayBoxQuery::new(o, d);
            let got = ray_box(&q, b.min, b.max, T_FAR);
            // A zero component on a face plane is the one documented exception
            let on_face_plane = (0..3).any(|a| d[a] == 0.0 && (o[a] == b.min[a] || o[a] == b.max[a]));
            match reference_entry(&b, o, d) {
                Some(t) if !on_face_plane => {
                    touching += 1;
                    assert!(got != BVH_BOX_MISS, "missed {b:?}: o {o} d {d}, entry {t}");
                    assert!((got as f64 - t).abs() <= 1e-5 * (t + 1.0), "entry {got} vs {t}");
                }
                None => {
                    // A clear miss must be reported; one within rounding may go either way
                    // (the far scale and the rounding of the slab distances
                    // allow a slack proportional to the origin's distance)
                    let slack = Vec3::splat(1e-5 * ((o - c).length() + (b.max - b.min).length() + 1.0));
                    let grown = Aabb::new(b.min - slack, b.max + slack);
                    if reference_entry(&grown, o, d).is_none() {
                        assert_eq!(got, BVH_BOX_MISS, "spurious hit on {b:?}: o {o} d {d}");
                    } else {
                        grazing += 1;
                    }
                }
                _ => {}
            }
        }
        assert!(touching > 100_000, "{touching} touching rays");
        eprintln!("FIGURE ray_box: {touching} touching rays none missed, {grazing} within rounding of the box");
    }

    #[test]
    fn ray_box_limits_and_zero_directions() {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let q = RayBoxQuery::new(Vec3::new(-3.0, 0.0, 0.0), Vec3::X);
        assert_eq!(ray_box(&q, b.min, b.max, T_FAR), 2.0);
        // Beyond t_max, or behind the origin
        assert_eq!(ray_box(&q, b.min, b.max, 1.5), BVH_BOX_MISS);
        assert_eq!(ray_box(&RayBoxQuery::new(Vec3::new(3.0, 0.0, 0.0), Vec3::X), b.min, b.max, T_FAR), BVH_BOX_MISS);
        // From inside the entry is 0
        assert_eq!(ray_box(&RayBoxQuery::new(Vec3::ZERO, -Vec3::Y), b.min, b.max, T_FAR), 0.0);
        // Zero components: inside the slab for all t, or never; both zeros count as positive
        assert!(RayBoxQuery::new(Vec3::ZERO, Vec3::new(1.0, 0.0, -0.0)).inv_d.is_finite());
        assert!(!bvh_dir_is_neg(&RayBoxQuery::new(Vec3::ZERO, Vec3::new(1.0, 0.0, -0.0)), 2));
        assert!(bvh_dir_is_neg(&RayBoxQuery::new(Vec3::ZERO, Vec3::new(-1e-35, 0.0, 0.0)), 0));
        let inside = RayBoxQuery::new(Vec3::new(-5.0, 0.999, -0.999), Vec3::X);
        assert_eq!(ray_box(&inside, b.min, b.max, T_FAR), 4.0);
        let outside = RayBoxQuery::new(Vec3::new(-5.0, 1.001, 0.0), Vec3::X);
        assert_eq!(ray_box(&outside, b.min, b.max, T_FAR), BVH_BOX_MISS);
        // Far boxes stay finite: no inf from a huge slab distance
        let far = ray_box(&RayBoxQuery::new(Vec3::new(-1e7, 0.5, 0.5), Vec3::X), b.min, b.max, T_FAR);
        assert!((far as f64 - (1e7 - 1.0)).abs() < 1.0);
    }

    #[test]
    fn far_scale_is_one_plus_two_gamma3() {
        // gamma(3) in f64 from pbrt-v4's definition, u = 2^-24
        let u = 2f64.powi(-24);
        let expected = 1.0 + 2.0 * (3.0 * u / (1.0 - 3.0 * u));
        assert!((BVH_FAR_SCALE as f64 - expected).abs() < f32::EPSILON as f64);
    }
}
