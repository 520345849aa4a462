//! Bounding volume hierarchies: a binned-SAH builder and the flattened node
//! layout both renderers traverse.
//!
//! # Design
//! A [`Bvh`] is built over a slice of [`Aabb`]s: world-space boxes of
//! primitives (one top-level BVH per shape kind) or object-space boxes of a
//! mesh's triangles (one bottom-level BVH per mesh). The builder
//! ([`build()`]) never moves the caller's data; it returns the permutation
//! [`Bvh::order`], and the caller stores its items in that order, so that a
//! leaf's items are the contiguous range `offset .. offset + count` and the
//! traversal indexes them without an indirection.
//!
//! The nodes are flattened depth first into [`BvhNode`]s, the 32-byte
//! layout of pbrt-v3's `LinearBVHNode`: an interior node's left child is the
//! next node and its right child is `offset`; a leaf's items start at
//! `offset`. Both indices are relative to the BVH's own first node and first
//! item, so several BVHs concatenate into one node buffer and one item
//! buffer, and the traversal adds a node base and an item base.
//!
//! The traversal ([`traverse()`]) is iterative with a fixed stack of
//! [`BVH_STACK_SIZE`] entries; the builder guarantees that no leaf is deeper
//! than that (see [`build()`]). `shaders/bvh.wgsl` holds the WGSL twins of the
//! node struct and of the helpers; the loop itself is generated per scene,
//! following [`traverse::traverse`] step for step.
//!
//! # Conservative boxes
//! Every node box is rounded one ulp outward from the union of its items'
//! boxes, so geometry lies strictly inside it. This matters for rays with a
//! zero direction component (see [`traverse::ray_box_query`]): such a ray
//! is treated as moving by a tiny amount along that axis, so when it lies
//! exactly in a face plane of a box it counts as inside the slab on one of
//! the two faces only, and may be culled on the other. That is only right
//! because nothing inside the box touches its face planes.

pub mod bounds;
pub mod build;
pub mod traverse;

pub use crate::math::Aabb;
pub use crate::shared::records::BvhNode;

pub use bounds::{object_bounds, world_bounds};
pub use build::{build, build_with, BvhOptions};
pub use traverse::{ray_box, traverse, BvhHit, RayBoxQuery};

/// The most items in one leaf. The builder makes leaves of at most this many
/// items; the GPU's leaf loop may rely on it (e.g. to unroll).
pub const BVH_MAX_LEAF_SIZE: usize = 4;

/// Entries in the traversal's fixed-size stack, and the maximum depth (edges
/// from the root to a leaf) the builder produces: the traversal holds at
/// most one pending far child per interior node on the current path.
pub const BVH_STACK_SIZE: usize = 32;

/// The most boxes one BVH is built over: its `2n - 1` nodes and its items
/// are indexed by u32 (see [`build_with`]).
pub const BVH_MAX_ITEMS: usize = 1 << 31;

/// Cost of traversing one interior node in the surface area heuristic,
/// relative to [`SAH_INTERSECT_COST`].
pub const SAH_TRAVERSAL_COST: f32 = 1.0;

/// Cost of testing one item in the surface area heuristic.
pub const SAH_INTERSECT_COST: f32 = 1.0;

/// A flattened BVH over a list of boxes (see the module docs).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    /// The nodes, depth first, the root first (empty for no boxes).
    pub nodes: Vec<BvhNode>,
    /// `order[i]` is the input index of the item the leaves call `i`: store
    /// items as `order.iter().map(|&j| items[j])`.
    pub order: Vec<u32>,
}

impl Bvh {
    /// Builds the BVH of `boxes` with the default options (see [`build()`]).
    pub fn new(boxes: &[Aabb]) -> Self {
        build(boxes)
    }

    /// The caller's items in leaf order (`items[order[i]]` at `i`), which
    /// the leaves index directly. `items` must be the list the boxes were
    /// built from; indices beyond it are skipped.
    pub fn permute<T: Clone>(&self, items: &[T]) -> Vec<T> {
        self.order.iter().filter_map(|&j| items.get(j as usize).cloned()).collect()
    }

    /// Whether the BVH has no node (it was built over no box).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The tree's expected cost under the surface area heuristic: the sum
    /// over interior nodes of [`SAH_TRAVERSAL_COST`] and over leaves of
    /// [`SAH_INTERSECT_COST`] times their item count, each weighted by its
    /// box's area relative to the root's (the probability that a random ray
    /// through the root meets it). 0 for an empty BVH; when the root box has
    /// no area (every box on one line), each node is weighted 1.
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the cost's type; the sum is taken in f64 for accuracy")]
    pub fn sah_cost(&self) -> f32 {
        let Some(root) = self.nodes.first() else {
            return 0.0;
        };
        let root_area = root.bounds().half_area() as f64;
        let mut cost = 0.0f64;
        for n in &self.nodes {
            let p = if root_area > 0.0 { n.bounds().half_area() as f64 / root_area } else { 1.0 };
            cost +=
                p * if n.is_leaf() { SAH_INTERSECT_COST as f64 * n.count() as f64 } else { SAH_TRAVERSAL_COST as f64 };
        }
        cost as f32
    }

    /// The depth of the deepest leaf (edges from the root; 0 for one leaf or
    /// an empty BVH).
    pub fn depth(&self) -> usize {
        let mut deepest = 0;
        let mut stack = vec![(0usize, 0usize)];
        while let Some((i, d)) = stack.pop() {
            let Some(n) = self.nodes.get(i) else {
                continue;
            };
            if n.is_leaf() {
                deepest = deepest.max(d);
            } else {
                stack.push((i + 1, d + 1));
                stack.push((n.offset as usize, d + 1));
            }
        }
        deepest
    }
}

/// Seeded random numbers and scenes shared by the BVH tests here and by
/// the GPU walk's tests in `gpu::bvh_tests`.
#[cfg(test)]
pub(crate) mod testing {
    use super::Aabb;
    use crate::math::NO_HIT;
    use glam::Vec3;

    /// The seeded random stream of the tests.
    pub use crate::testing::Rng;

    /// `n` boxes: uniform in [-10, 10]^3 with sizes up to 1, or (with
    /// `clustered`) in a few tight clusters of varied sizes, a few of them
    /// large.
    pub fn random_boxes(rng: &mut Rng, n: usize, clustered: bool) -> Vec<Aabb> {
        let clusters: Vec<(Vec3, f32)> = (0..5).map(|_| (rng.in_cube(10.0), rng.range(0.05, 2.0))).collect();
        (0..n)
            .map(|i| {
                let (c, half) = if clustered {
                    let (centre, spread) = clusters[i % clusters.len()];
                    // A sum of uniforms: denser in the middle of the cluster
                    let offset = (rng.in_cube(spread) + rng.in_cube(spread) + rng.in_cube(spread)) / 3.0;
                    let half = if rng.unit() < 0.01 { rng.range(1.0, 8.0) } else { rng.range(0.0, 0.1) * spread };
                    (centre + offset, half)
                } else {
                    (rng.in_cube(10.0), rng.range(0.0, 0.5))
                };
                let e = Vec3::new(rng.unit(), rng.unit(), rng.unit()) * half;
                Aabb::new(c - e, c + e)
            })
            .collect()
    }

    /// A ball, the item of the traversal tests.
    #[derive(Clone, Copy, Debug)]
    pub struct Ball {
        /// The centre.
        pub c: Vec3,
        /// The radius.
        pub r: f32,
    }

    /// The nearest `t > 0` of the ray on the ball, or `NO_HIT`.
    pub fn ray_ball(b: &Ball, o: Vec3, d: Vec3) -> f32 {
        let oc = o - b.c;
        let a = d.dot(d);
        let half_b = oc.dot(d);
        // The discriminant from the closest approach, as in intersect_sphere:
        // the textbook form loses every digit for a small, distant ball
        let f = (oc - (half_b / a) * d).length();
        let disc = a * ((b.r - f) * (b.r + f));
        if disc < 0.0 {
            return NO_HIT;
        }
        let s = disc.sqrt();
        for t in [(-half_b - s) / a, (-half_b + s) / a] {
            if t > 0.0 {
                return t;
            }
        }
        NO_HIT
    }

    /// The box of a ball, grown by 1e-4 of its radius and 1e-5 absolute
    /// (ulps of the scene's coordinates): the f32 ball test can report a
    /// grazing hit just outside the exact ball.
    pub fn ball_box(b: &Ball) -> Aabb {
        let r = b.r * (1.0 + 1e-4) + 1e-5;
        Aabb::new(b.c - Vec3::splat(r), b.c + Vec3::splat(r))
    }

    /// Balls from random boxes (centre, half the largest extent), with a
    /// tenth of them exactly duplicated so that ties occur.
    pub fn random_balls(rng: &mut Rng, n: usize, clustered: bool) -> Vec<Ball> {
        let mut balls: Vec<Ball> = random_boxes(rng, n, clustered)
            .iter()
            .map(|b| Ball { c: b.centroid(), r: (b.max - b.min).max_element() * 0.5 + 0.01 })
            .collect();
        for _ in 0..n / 10 {
            let j = rng.below(balls.len());
            balls.push(balls[j]);
        }
        balls
    }

    /// A random ray: uniform or axis-aligned directions (with both signs of
    /// zero), or one zero component; origins in or around the scene.
    pub fn random_ray(rng: &mut Rng) -> (Vec3, Vec3) {
        let o = rng.in_cube(16.0);
        // Half the rays aim into the scene's middle, where most items are
        let mut d = if rng.unit() < 0.5 { (rng.in_cube(8.0) - o).normalize() } else { rng.direction() };
        match rng.below(8) {
            0 => {
                let axis = rng.below(3);
                let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
                d = Vec3::splat(if rng.unit() < 0.5 { 0.0 } else { -0.0 });
                d[axis] = sign;
            }
            1 => {
                d[rng.below(3)] = if rng.unit() < 0.5 { 0.0 } else { -0.0 };
                d = d.normalize();
            }
            _ => {}
        }
        (o, d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn node_accessors_decode_the_packed_word() {
        let leaf = BvhNode { bounds_min: [0.0; 3], offset: 7, bounds_max: [1.0; 3], count_axis: 3 << 2 };
        assert!(leaf.is_leaf() && leaf.count() == 3);
        let interior = BvhNode { count_axis: 2, ..leaf };
        assert!(!interior.is_leaf() && interior.axis() == 2 && interior.count() == 0);
        assert_eq!(Aabb::EMPTY.half_area(), 0.0);
        assert!(Aabb::EMPTY.is_empty() && !Aabb::new(Vec3::ZERO, Vec3::ZERO).is_empty());
        assert_eq!(Aabb::new(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0)).half_area(), 11.0);
    }
}
