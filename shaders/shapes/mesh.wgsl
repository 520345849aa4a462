// The triangles of a mesh instance: the surface record of the one that is
// hit. Twin: src/shapes/mesh.rs (its module doc describes the storage).

fn mesh_positions(tri: u32) -> array<vec3<f32>, 3> {
    let t = mesh_triangles[tri];
    return array<vec3<f32>, 3>(mesh_vertices[2u * t.x].xyz, mesh_vertices[2u * t.y].xyz, mesh_vertices[2u * t.z].xyz);
}

fn mesh_triangle_hit(o: vec3<f32>, d: vec3<f32>, tri: u32) -> f32 {
    let v = mesh_positions(tri);
    return triangle_hit(o, d, v[0], v[1], v[2]);
}

fn mesh_surface(p: vec3<f32>, part: u32, tri_base: u32) -> ShapeSurface {
    let v = mesh_positions(tri_base + part);
    return triangle_surface_of(p, v[0], v[1], v[2]);
}

fn mesh_uv(p: vec3<f32>, part: u32, tri_base: u32) -> vec2<f32> {
    let t = mesh_triangles[tri_base + part];
    let v = mesh_positions(tri_base + part);
    let w = triangle_weights(p, v[0], v[1], v[2], cross(v[1] - v[0], v[2] - v[0]));
    let uv_a = vec2<f32>(mesh_vertices[2u * t.x].w, mesh_vertices[2u * t.x + 1u].w);
    let uv_b = vec2<f32>(mesh_vertices[2u * t.y].w, mesh_vertices[2u * t.y + 1u].w);
    let uv_c = vec2<f32>(mesh_vertices[2u * t.z].w, mesh_vertices[2u * t.z + 1u].w);
    return w.x * uv_a + w.y * uv_b + w.z * uv_c;
}

fn mesh_color(p: vec3<f32>, part: u32, tri_base: u32, vertex_colors: u32) -> vec3<f32> {
    let t = mesh_triangles[tri_base + part];
    let v = mesh_positions(tri_base + part);
    let w = triangle_weights(p, v[0], v[1], v[2], cross(v[1] - v[0], v[2] - v[0]));
    let color_a = texture_data[vertex_colors + t.x].xyz;
    let color_b = texture_data[vertex_colors + t.y].xyz;
    let color_c = texture_data[vertex_colors + t.z].xyz;
    return w.x * color_a + w.y * color_b + w.z * color_c;
}

fn mesh_shading_normal(p: vec3<f32>, part: u32, tri_base: u32, flags: u32, n_g: vec3<f32>) -> vec3<f32> {
    if (flags & FLAG_SMOOTH) == 0u {
        return n_g;
    }
    let t = mesh_triangles[tri_base + part];
    let v = mesh_positions(tri_base + part);
    return triangle_blend_normal(p, v[0], v[1], v[2], mesh_vertices[2u * t.x + 1u].xyz,
        mesh_vertices[2u * t.y + 1u].xyz, mesh_vertices[2u * t.z + 1u].xyz, n_g);
}
