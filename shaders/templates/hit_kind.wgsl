//! hit_kind_N: the test of one top-level primitive of a simple shape kind
//! (every kind but CSG and meshes), as a Hit: its nearest hit, or none.
//! Filled by `dispatch` in src/gpu/shader.rs once per such kind the scene
//! holds: {{kind}} is the kind's tag, {{intersect_call}} the kind's
//! intersection call (`o`, `d`, `params`, `flags` and `data_offset` in
//! scope).
fn hit_kind_{{kind}}(i: u32, ray: Ray, closest: f32, any: bool) -> Hit {
    let od = object_ray(i, ray);
    let o = od.o;
    let d = od.d;
    let params = primitives[i].params;
    let flags = primitives[i].flags;
    let data_offset = primitives[i].data_offset;
    let hits = {{intersect_call}};
    if hits.count > 0u {
        return Hit(hits.t[0], i, hits.tag[0]);
    }
    return Hit(T_FAR, NO_PRIMITIVE, 0u);
}
