//! shape_uv for a scene whose patterns all read the object-space point:
//! never called (surface_color tests PATTERNS_UV first), so the shapes'
//! coordinates code stays out of the program. Filled by `dispatch` in
//! src/gpu/shader.rs.
fn shape_uv(prim: u32, p: vec3<f32>, part: u32) -> vec2<f32> {
    return vec2<f32>(0.0);
}
