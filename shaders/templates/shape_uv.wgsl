//! shape_uv: the surface coordinates of a primitive at its object-space
//! surface point `p` (twin of shapes::shape_uv and, for meshes, of the mesh
//! case of cpu::intersect::surface_uv). Filled by `dispatch` in
//! src/gpu/shader.rs for a scene whose patterns read surface coordinates:
//! {{branches}} is a chain of kind_branch.wgsl, one per simple shape kind
//! the scene holds, returning the kind's coordinates call; {{mesh_branch}}
//! one more for meshes, or nothing. A scene without such patterns gets
//! shape_uv_none.wgsl instead.
fn shape_uv(prim: u32, p: vec3<f32>, part: u32) -> vec2<f32> {
    let params = primitives[prim].params;
    let data_offset = primitives[prim].data_offset;
    let kind = primitives[prim].kind;
    {{branches}}
    {{mesh_branch}}
    return vec2<f32>(0.0);
}
