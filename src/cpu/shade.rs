//! Phong shading with shadow rays. Twin: `shaders/shade.wgsl`.

use glam::Vec3;

use super::intersect::any_hit;
use crate::math::{offset_ray_origin, Ray, T_FAR};
use crate::scene::build::SceneData;
use crate::shared::{LightRecord, MaterialRecord, RayCounts, LIGHT_POINT};

/// Unit direction from `p` towards the light, and the distance to it
/// (`T_FAR` for a directional light).
pub fn light_direction(light: &LightRecord, p: Vec3) -> (Vec3, f32) {
    if light.kind == LIGHT_POINT {
        let to_light = light.vector.truncate() - p;
        let dist = to_light.length();
        return (to_light / dist, dist);
    }
    (light.vector.truncate(), T_FAR)
}

/// The local (Phong) colour at a hit point:
/// `(1 - kt) (ka c ambient + sum_l I_l kd c max(0, N.L)) + sum_l I_l ks max(0, R.V)^n`
/// over the lights whose shadow ray reaches them.
///
/// `p` and `p_mag` come from the surface record; `n` is the unit geometric
/// normal and `ns` the unit shading normal, both facing the incoming ray;
/// `v` is the unit direction towards the viewer. Shadow rays leave from the
/// side of the geometric surface the light is on; the terms use `ns`.
#[allow(clippy::too_many_arguments)]
pub fn shade_local(
    data: &SceneData,
    p: Vec3,
    p_mag: Vec3,
    n: Vec3,
    ns: Vec3,
    v: Vec3,
    mat: &MaterialRecord,
    counts: &mut RayCounts,
) -> Vec3 {
    let color = mat.color.truncate();
    let mut diffuse_sum = Vec3::ZERO;
    let mut specular_sum = Vec3::ZERO;
    for i in 0..data.scene.num_lights {
        let light = &data.lights[i as usize];
        let (l, dist) = light_direction(light, p);
        let n_dot_l = ns.dot(l);
        if n_dot_l <= 0.0 {
            continue;
        }
        // Cast the shadow ray; any hit before the light blocks it
        let origin = offset_ray_origin(p, p_mag, n, l);
        counts.shadow += 1;
        if any_hit(data, &Ray::new(origin, l), dist) {
            continue;
        }
        // Accumulate the diffuse and specular terms
        let radiance = light.radiance.truncate();
        diffuse_sum += radiance * n_dot_l;
        let r = 2.0 * n_dot_l * ns - l;
        let r_dot_v = r.dot(v);
        if r_dot_v > 0.0 && mat.specular > 0.0 {
            specular_sum += radiance * r_dot_v.powf(mat.shininess);
        }
    }
    let ambient = mat.ambient * color * data.scene.ambient_light.truncate();
    (1.0 - mat.transparency) * (ambient + mat.diffuse * color * diffuse_sum) + mat.specular * specular_sum
}
