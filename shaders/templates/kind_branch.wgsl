//! One branch of a dispatch on the local `kind` in csg_leaf_hits.wgsl and
//! shape_surface.wgsl. Filled by `dispatch` in src/gpu/shader.rs, which
//! chains consecutive branches with `else`: {{kind}} is the kind's WGSL
//! constant, {{call}} the call whose result the branch returns.
if kind == {{kind}} {
    return {{call}};
}
