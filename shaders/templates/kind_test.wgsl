//! The test of one primitive in kind_block.wgsl, in its BVH walk's leaves
//! and in its loop over the unbounded primitives. Filled by `dispatch` in
//! src/gpu/shader.rs: {{kind}} is the kind's tag, {{prim}} the primitive's
//! index, {{closest}} the distance a hit must beat, {{on_hit}} what
//! closest_hit or any_hit does with a hit `h` that beats it.
let h = hit_kind_{{kind}}({{prim}}, ray, {{closest}});
if h.t > 0.0 && h.t < {{closest}} {
    {{on_hit}}
}
