//! closest_hit: the nearest hit of a ray before t_max (twin of
//! cpu::intersect::closest_hit), for the ray-batch kernel. Filled by
//! `dispatch` in src/gpu/shader.rs, with no placeholders.
fn closest_hit(ray: Ray, t_max: f32) -> Hit {
    return scene_hit(ray, t_max, false);
}
