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

use super::{GpuBvhNode, BVH_STACK_SIZE};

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
///    [`super::build`]) both children are skipped;
/// 5. pop the next current node and go to step 2; stop when the stack is
///    empty.
pub fn traverse<F>(nodes: &[GpuBvhNode], q: &RayBoxQuery, t_max: f32, any: bool, mut test_item: F) -> Option<BvhHit>
where
    F: FnMut(u32, f32) -> f32,
{
    let mut closest = t_max;
    let mut hit = None;
    let mut stack = [0u32; BVH_STACK_SIZE];
    let mut stack_len = 0usize;
    let mut current = 0u32;
    if nodes.is_empty() {
        return None;
    }
    loop {
        let Some(node) = nodes.get(current as usize) else {
            break;
        };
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
