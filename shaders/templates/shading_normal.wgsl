//! shading_normal: the normal a primitive is shaded with at `p`, given its
//! geometric normal `n`; only triangles and meshes with vertex normals
//! differ (twin of shapes::shading_normal and, for meshes, of the mesh case
//! of cpu::intersect::surface_at). Filled by `dispatch` in
//! src/gpu/shader.rs: {{branches}} is one shading_normal_branch.wgsl per
//! such kind the scene holds.
fn shading_normal(prim: u32, p: vec3<f32>, part: u32, n: vec3<f32>) -> vec3<f32> {
    {{branches}}
    return n;
}
