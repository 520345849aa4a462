//! csg_leaf_hits for a scene without CSG, where it never runs but
//! shaders/csg.wgsl still calls it: no hits. Used as it stands (no
//! placeholders) by `dispatch` in src/gpu/shader.rs in place of
//! csg_leaf_hits.wgsl.
fn csg_leaf_hits(prim: u32, ray: Ray) -> HitList {
    var none: HitList;
    none.count = 0u;
    return none;
}
