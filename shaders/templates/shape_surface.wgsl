//! shape_surface: the surface point and normal of a primitive at object
//! point `p`, dispatched on its kind (twin of shapes::shape_surface). Filled
//! by `dispatch` in src/gpu/shader.rs: {{branches}} is a chain of
//! kind_branch.wgsl, one per simple shape kind the scene holds (every kind
//! but CSG and meshes), returning the kind's surface call; {{mesh_branch}}
//! is one more kind_branch.wgsl for meshes, or nothing for a scene without
//! them.
fn shape_surface(prim: u32, p: vec3<f32>, part: u32) -> ShapeSurface {
    let params = primitives[prim].params;
    let data_offset = primitives[prim].data_offset;
    let kind = primitives[prim].kind;
    {{branches}}
    {{mesh_branch}}
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}
