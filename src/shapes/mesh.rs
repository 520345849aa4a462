//! The triangles of a mesh instance: the surface record of the one that is
//! hit. Twin: `shaders/shapes/mesh.wgsl`.
//!
//! A mesh is stored once however many instances use it: its vertices (two
//! vec4 each, `(position, u)` and `(normal, v)`) and its triangles (three
//! absolute vertex indices and a material) in the mesh buffers, its BVH in
//! the node buffer. An instance is a primitive of kind `SHAPE_MESH` whose
//! `data_offset` is the mesh's first triangle and `params.x` its BVH root;
//! rays enter it through its `object_from_world` like any primitive, and a
//! hit's part is the triangle's index in the mesh. The triangle test itself
//! is the watertight one of `triangle::triangle_hit`.

use glam::{UVec4, Vec2, Vec3, Vec4};

use super::triangle::{triangle_blend_normal, triangle_hit, triangle_surface_of, triangle_weights};
use super::{ShapeSurface, FLAG_SMOOTH};

/// The positions of triangle `tri` (an index into `triangles`).
fn mesh_positions(vertices: &[Vec4], triangles: &[UVec4], tri: u32) -> [Vec3; 3] {
    let t = triangles[tri as usize];
    [t.x, t.y, t.z].map(|i| vertices[2 * i as usize].truncate())
}

/// The `t` at which the object-space ray `o + t d` crosses triangle `tri`,
/// or `NO_HIT`.
pub fn mesh_triangle_hit(vertices: &[Vec4], triangles: &[UVec4], o: Vec3, d: Vec3, tri: u32) -> f32 {
    let [a, b, c] = mesh_positions(vertices, triangles, tri);
    triangle_hit(o, d, a, b, c)
}

/// The hit point projected onto triangle `tri_base + part` and its
/// geometric normal (the vertex order sets its side).
pub fn mesh_surface(vertices: &[Vec4], triangles: &[UVec4], p: Vec3, part: u32, tri_base: u32) -> ShapeSurface {
    let [a, b, c] = mesh_positions(vertices, triangles, tri_base + part);
    triangle_surface_of(p, a, b, c)
}

/// The surface coordinates at `p` on triangle `tri_base + part`: its
/// vertices' coordinates from the mesh file, blended by the barycentric
/// weights (`(0, 0)` for a mesh whose file gives none).
pub fn mesh_uv(vertices: &[Vec4], triangles: &[UVec4], p: Vec3, part: u32, tri_base: u32) -> Vec2 {
    let t = triangles[(tri_base + part) as usize];
    let [a, b, c] = mesh_positions(vertices, triangles, tri_base + part);
    let w = triangle_weights(p, a, b, c, (b - a).cross(c - a));
    let uv = |i: u32| Vec2::new(vertices[2 * i as usize].w, vertices[2 * i as usize + 1].w);
    w.x * uv(t.x) + w.y * uv(t.y) + w.z * uv(t.z)
}

/// The vertex colour at `p` on triangle `tri_base + part`: its vertices'
/// colours, which start at `colors[vertex_colors]` for vertex 0 of the
/// mesh buffers (see `MaterialRecord::vertex_colors`), blended by the
/// barycentric weights.
pub fn mesh_color(
    vertices: &[Vec4],
    triangles: &[UVec4],
    colors: &[Vec4],
    p: Vec3,
    part: u32,
    tri_base: u32,
    vertex_colors: u32,
) -> Vec3 {
    let t = triangles[(tri_base + part) as usize];
    let [a, b, c] = mesh_positions(vertices, triangles, tri_base + part);
    let w = triangle_weights(p, a, b, c, (b - a).cross(c - a));
    let color = |i: u32| colors[vertex_colors.wrapping_add(i) as usize].truncate();
    w.x * color(t.x) + w.y * color(t.y) + w.z * color(t.z)
}

/// The shading normal at `p` on triangle `tri_base + part`: with
/// `FLAG_SMOOTH`, the blend of its vertex normals on the side of `n_g`.
pub fn mesh_shading_normal(
    vertices: &[Vec4],
    triangles: &[UVec4],
    p: Vec3,
    part: u32,
    tri_base: u32,
    flags: u32,
    n_g: Vec3,
) -> Vec3 {
    if flags & FLAG_SMOOTH == 0 {
        return n_g;
    }
    let t = triangles[(tri_base + part) as usize];
    let [a, b, c] = mesh_positions(vertices, triangles, tri_base + part);
    let [n_a, n_b, n_c] = [t.x, t.y, t.z].map(|i| vertices[2 * i as usize + 1].truncate());
    triangle_blend_normal(p, a, b, c, n_a, n_b, n_c, n_g)
}
