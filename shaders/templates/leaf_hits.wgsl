//! leaf_hits: the hit list of one primitive of a simple shape kind (every
//! kind but CSG and meshes), dispatched on its kind (twin of
//! shapes::intersect_primitive): a top-level primitive and a CSG tree's
//! leaf alike, from scene_hit.wgsl's one call. Filled by `dispatch` in
//! src/gpu/shader.rs: {{branches}} is a chain of kind_branch.wgsl, one per
//! simple shape kind the program holds, returning the kind's intersection
//! call.
fn leaf_hits(prim: u32, ray: Ray) -> HitList {
    let od = object_ray(prim, ray);
    let o = od.o;
    let d = od.d;
    let flags = primitives[prim].flags;
    let params = primitives[prim].params;
    let data_offset = primitives[prim].data_offset;
    let kind = primitives[prim].kind;
    {{branches}}
    var none: HitList;
    none.count = 0u;
    return none;
}
