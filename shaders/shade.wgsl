// Phong shading with shadow rays. Twin: src/cpu/shade.rs.

struct LightSample {
    l: vec3<f32>,
    dist: f32,
}

fn light_direction(light: u32, p: vec3<f32>) -> LightSample {
    if lights[light].kind == LIGHT_POINT {
        let to_light = lights[light].vector.xyz - p;
        let dist = length(to_light);
        return LightSample(to_light / dist, dist);
    }
    return LightSample(lights[light].vector.xyz, T_FAR);
}

fn shade_local(p: vec3<f32>, p_mag: vec3<f32>, n: vec3<f32>, ns: vec3<f32>, v: vec3<f32>, mat: Material, counts: ptr<function, RayCounts>) -> vec3<f32> {
    let color = mat.color.xyz;
    var diffuse_sum = vec3<f32>(0.0);
    var specular_sum = vec3<f32>(0.0);
    for (var i = 0u; i < scene.num_lights; i++) {
        let ls = light_direction(i, p);
        let l = ls.l;
        let n_dot_l = dot(ns, l);
        if n_dot_l <= 0.0 {
            continue;
        }
        // Cast the shadow ray; any hit before the light blocks it
        let origin = offset_ray_origin(p, p_mag, n, l);
        (*counts).shadow += 1u;
        if any_hit(Ray(origin, l), ls.dist) {
            continue;
        }
        // Accumulate the diffuse and specular terms
        let radiance = lights[i].radiance.xyz;
        diffuse_sum += radiance * n_dot_l;
        let r = 2.0 * n_dot_l * ns - l;
        let r_dot_v = dot(r, v);
        if r_dot_v > 0.0 && mat.specular > 0.0 {
            specular_sum += radiance * pow(r_dot_v, mat.shininess);
        }
    }
    let ambient = mat.ambient * color * scene.ambient_light.xyz;
    return (1.0 - mat.transparency) * (ambient + mat.diffuse * color * diffuse_sum) + mat.specular * specular_sum;
}
