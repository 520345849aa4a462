//! csg_leaf_hits: the hit list of one leaf of a CSG tree, dispatched on its
//! kind (twin of shapes::intersect_primitive, which csg::intersect_csg
//! calls on its leaves). Filled by `dispatch` in src/gpu/shader.rs for a
//! scene with CSG: {{branches}} is a chain of kind_branch.wgsl, one per
//! simple shape kind the scene holds (every kind but CSG and meshes),
//! returning the kind's intersection call. A scene without CSG gets
//! csg_leaf_hits_none.wgsl instead.
fn csg_leaf_hits(prim: u32, ray: Ray) -> HitList {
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
