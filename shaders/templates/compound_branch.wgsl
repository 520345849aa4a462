//! One branch of scene_hit.wgsl's {{select}} for a kind whose primitives
//! hold others (a CSG tree, a mesh instance). Filled by `dispatch` in
//! src/gpu/shader.rs, which chains the branches with `else` before the
//! simple kinds' `test = i`: {{kind}} is the kind's WGSL constant, {{body}}
//! what it does with primitive `i`.
if kind == {{kind}} {
    {{body}}
}
