// BVH nodes and the ray-box test. Twin: src/bvh/traverse.rs (algorithm and
// visiting order) and src/bvh/mod.rs (node layout). It uses nothing from the
// other shader files but the prelude's constants (BVH_STACK_SIZE,
// BVH_MIN_DIR, BVH_BOX_MISS, BVH_FAR_SCALE, from the Rust ones).
//
// The walk itself is generated (WGSL has no closures) by
// src/gpu/shader.rs::bvh_walk, step for step as src/bvh/traverse.rs::traverse.

// One flattened node, 32 bytes (`shared::BvhNode`). Interior: left child = this
// index + 1, right child = offset, count_axis = split axis (count 0). Leaf:
// items offset .. offset + (count_axis >> 2). Indices are relative to the
// BVH's own first node and first item.
struct BvhNode {
    bounds_min: vec3<f32>,
    offset: u32,
    bounds_max: vec3<f32>,
    count_axis: u32,
}

// A ray prepared for box tests: its origin and its finite inverse direction
struct RayBoxQuery {
    o: vec3<f32>,
    inv_d: vec3<f32>,
}

fn ray_box_query(o: vec3<f32>, d: vec3<f32>) -> RayBoxQuery {
    // Replace components too small to invert, keeping the sign (zeros count as positive)
    let signed_min = select(vec3<f32>(BVH_MIN_DIR), vec3<f32>(-BVH_MIN_DIR), d < vec3<f32>(0.0));
    let safe_d = select(d, signed_min, abs(d) < vec3<f32>(BVH_MIN_DIR));
    return RayBoxQuery(o, 1.0 / safe_d);
}

// The entry distance of the ray into the box (0 from inside) if it meets the
// box within [0, t_max], else BVH_BOX_MISS
fn ray_box(q: RayBoxQuery, bounds_min: vec3<f32>, bounds_max: vec3<f32>, t_max: f32) -> f32 {
    // Intersect the three slabs
    let t0 = (bounds_min - q.o) * q.inv_d;
    let t1 = (bounds_max - q.o) * q.inv_d;
    let t_lo = min(t0, t1);
    let t_hi = max(t0, t1);
    // Enter at the last near plane, leave at the first far plane (grown so
    // that rounding never culls a box the ray touches)
    let t_near = max(max(t_lo.x, t_lo.y), max(t_lo.z, 0.0));
    let t_far = min(min(t_hi.x, t_hi.y), t_hi.z) * BVH_FAR_SCALE;
    if t_near <= min(t_far, t_max) {
        return t_near;
    }
    return BVH_BOX_MISS;
}

// Whether the ray goes towards -inf along axis (so the right child is the near one)
fn bvh_dir_is_neg(q: RayBoxQuery, axis: u32) -> bool {
    return q.inv_d[min(axis, 2u)] < 0.0;
}

// Whether the node is a leaf (it has items)
fn bvh_is_leaf(node: BvhNode) -> bool {
    return (node.count_axis >> 2u) != 0u;
}

// The number of items of a leaf (0 for an interior node)
fn bvh_count(node: BvhNode) -> u32 {
    return node.count_axis >> 2u;
}

// The split axis of an interior node (0 = x, 1 = y, 2 = z)
fn bvh_axis(node: BvhNode) -> u32 {
    return node.count_axis & 3u;
}
