//! any_hit: whether a ray hits any of the scene's primitives before t_max
//! (twin of cpu::intersect::any_hit). Filled by `dispatch` in
//! src/gpu/shader.rs, with no placeholders.
fn any_hit(ray: Ray, t_max: f32) -> bool {
    return scene_hit(ray, t_max, true).prim != NO_PRIMITIVE;
}
