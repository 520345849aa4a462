//! intersect_mesh: the nearest triangle of a mesh instance (with `any`,
//! the first the walk finds), by the walk of the mesh's BVH in its object
//! space (twin of
//! cpu::intersect::intersect_mesh). Filled by `dispatch` in
//! src/gpu/shader.rs for a scene with meshes: {{walk}} is bvh_walk.wgsl
//! from the mesh's root, each leaf item tested by intersect_mesh_leaf.wgsl.
fn intersect_mesh(inst: u32, ray: Ray, t_max: f32, any: bool) -> Hit {
    let od = object_ray(inst, ray);
    let q = ray_box_query(od.o, od.d);
    let root = u32(primitives[inst].params.x);
    let tri_base = primitives[inst].data_offset;
    var best = Hit(t_max, NO_PRIMITIVE, 0u);
    var stack: array<u32, BVH_STACK_SIZE>;
    var stack_len = 0u;
    var current = 0u;
    {{walk}}
    return best;
}
