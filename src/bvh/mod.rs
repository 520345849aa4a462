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

/// Seeded scenes shared by the BVH tests (the random stream is
/// [`crate::testing::Rng`], re-exported for the tests that name it here).
#[cfg(test)]
pub(crate) mod testing {
    use super::Aabb;
    use glam::Vec3;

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
}

#[cfg(test)]
mod tests {
    use super::traverse::{BVH_BOX_MISS, BVH_FAR_SCALE, BVH_MIN_DIR};
    use super::*;
    use glam::Vec3;
    use naga::{Expression, Literal};

    /// `shaders/bvh.wgsl` after the prelude of constants, parsed and
    /// validated without the other shader files.
    fn bvh_module() -> naga::Module {
        let src = format!("{}{}", crate::gpu::shader::prelude(), include_str!("../../shaders/bvh.wgsl"));
        let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
        module
    }

    #[test]
    fn wgsl_node_struct_has_the_rust_layout() {
        let module = bvh_module();
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).expect("layout");
        let (handle, ty) =
            module.types.iter().find(|(_, t)| t.name.as_deref() == Some("BvhNode")).expect("WGSL struct BvhNode");
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("BvhNode is not a struct");
        };
        assert_eq!(layouter[handle].size, *span);
        assert_eq!(*span as usize, std::mem::size_of::<BvhNode>());
        let wgsl: Vec<(&str, usize)> =
            members.iter().map(|m| (m.name.as_deref().unwrap_or("?"), m.offset as usize)).collect();
        let rust = vec![
            ("bounds_min", std::mem::offset_of!(BvhNode, bounds_min)),
            ("offset", std::mem::offset_of!(BvhNode, offset)),
            ("bounds_max", std::mem::offset_of!(BvhNode, bounds_max)),
            ("count_axis", std::mem::offset_of!(BvhNode, count_axis)),
        ];
        assert_eq!(wgsl, rust);
    }

    #[test]
    fn wgsl_constants_and_helpers_match_the_rust_twins() {
        let module = bvh_module();
        let constant = |name: &str| {
            let (_, c) = module
                .constants
                .iter()
                .find(|(_, c)| c.name.as_deref() == Some(name))
                .unwrap_or_else(|| panic!("WGSL constant {name} missing"));
            module.global_expressions[c.init].clone()
        };
        for (name, value) in [("BVH_MAX_LEAF_SIZE", BVH_MAX_LEAF_SIZE), ("BVH_STACK_SIZE", BVH_STACK_SIZE)]
            .map(|(n, v)| (n, u32::try_from(v).unwrap()))
        {
            assert_eq!(constant(name), Expression::Literal(Literal::U32(value)), "{name}");
        }
        for (name, value) in
            [("BVH_MIN_DIR", BVH_MIN_DIR), ("BVH_BOX_MISS", BVH_BOX_MISS), ("BVH_FAR_SCALE", BVH_FAR_SCALE)]
        {
            // Bitwise: both paths must round with the same constants
            match constant(name) {
                Expression::Literal(Literal::F32(v)) => assert_eq!(v.to_bits(), value.to_bits(), "{name}"),
                other => panic!("{name} is {other:?}"),
            }
        }
        for f in ["ray_box_query", "ray_box", "bvh_dir_is_neg", "bvh_is_leaf", "bvh_count", "bvh_axis"] {
            assert!(module.functions.iter().any(|(_, g)| g.name.as_deref() == Some(f)), "WGSL function {f} missing");
        }
    }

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
