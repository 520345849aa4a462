//! closest_hit: the nearest hit of a ray before t_max among all the scene's
//! primitives (twin of cpu::intersect::closest_hit). Filled by `dispatch` in
//! src/gpu/shader.rs: {{kind_blocks}} is one kind_block.wgsl per kind the
//! scene holds, in the order of the kind tags (the CPU's order), each
//! keeping a hit nearer than best.t. One traversal stack serves all the
//! kinds' walks: WGSL zeroes every function variable, and lavapipe pays for
//! each one.
fn closest_hit(ray: Ray, t_max: f32) -> Hit {
    var best = Hit(t_max, NO_PRIMITIVE, 0u);
    let q = ray_box_query(ray.origin, ray.direction);
    var stack: array<u32, BVH_STACK_SIZE>;
    var stack_len = 0u;
    var current = 0u;
    {{kind_blocks}}
    return best;
}
