//! hit_kind_N for a kind whose primitives hold others (a CSG tree, a mesh
//! instance), tested by a function of its own. Filled by `dispatch` in
//! src/gpu/shader.rs once per such kind the scene holds: {{kind}} is the
//! kind's tag, {{hit_call}} its call (`i`, `ray`, `closest` and `any` in
//! scope).
fn hit_kind_{{kind}}(i: u32, ray: Ray, closest: f32, any: bool) -> Hit {
    return {{hit_call}};
}
