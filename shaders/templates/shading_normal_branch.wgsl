//! One branch of shading_normal.wgsl. Filled by `dispatch` in
//! src/gpu/shader.rs: {{kind}} is the kind's WGSL constant, {{call}} its
//! shading-normal call (`prim`, `p`, `part` and `n` in scope).
if primitives[prim].kind == {{kind}} {
    return {{call}};
}
