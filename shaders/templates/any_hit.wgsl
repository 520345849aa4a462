//! any_hit: whether a ray hits any of the scene's primitives before t_max
//! (twin of cpu::intersect::any_hit). Filled by `dispatch` in
//! src/gpu/shader.rs: {{kind_blocks}} is one kind_block.wgsl per kind the
//! scene holds, in the order of the kind tags (the CPU's order), each
//! returning at the first hit before t_max. One traversal stack serves all
//! the kinds' walks, as in closest_hit.wgsl.
fn any_hit(ray: Ray, t_max: f32) -> bool {
    let q = ray_box_query(ray.origin, ray.direction);
    var stack: array<u32, BVH_STACK_SIZE>;
    var stack_len = 0u;
    var current = 0u;
    {{kind_blocks}}
    return false;
}
