// Phong shading with shadow rays. Twin: src/cpu/shade.rs.

struct LightSample {
    l: vec3<f32>,
    dist: f32,
}

fn light_samples(light: u32) -> u32 {
    return lights[light].samples[0] * lights[light].samples[1];
}

fn light_point(light: u32, p: vec3<f32>, k: u32, seed: u32) -> vec3<f32> {
    let centre = lights[light].vector.xyz;
    let kind = lights[light].kind;
    if kind != LIGHT_RECT && kind != LIGHT_SPHERE {
        return centre;
    }
    let nx = lights[light].samples[0];
    let ny = lights[light].samples[1];
    let h0 = pcg_hash(seed ^ pcg_hash(k));
    let h1 = pcg_hash(h0);
    let u = (f32(k % nx) + hash_to_unit(h0)) / f32(nx);
    let v = (f32(k / nx) + hash_to_unit(h1)) / f32(ny);
    if kind == LIGHT_RECT {
        return centre + (u - 0.5) * lights[light].axis.xyz + (v - 0.5) * lights[light].cone.xyz;
    }
    let w = normalize(p - centre);
    let a = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(w.x) > 0.9);
    let e1 = normalize(cross(a, w));
    let e2 = cross(w, e1);
    let r = lights[light].axis.x * sqrt(u);
    let angle = 2.0 * PI * v;
    return centre + (r * cos(angle)) * e1 + (r * sin(angle)) * e2;
}

fn light_direction(light: u32, p: vec3<f32>, k: u32, seed: u32) -> LightSample {
    if lights[light].kind != LIGHT_DIRECTIONAL {
        let to_light = light_point(light, p, k, seed) - p;
        let dist = length(to_light);
        return LightSample(to_light / dist, dist);
    }
    return LightSample(lights[light].vector.xyz, T_FAR);
}

fn light_attenuation(light: u32, p: vec3<f32>) -> f32 {
    if lights[light].kind != LIGHT_POINT && lights[light].kind != LIGHT_SPOT {
        return 1.0;
    }
    let ls = light_direction(light, p, 0u, 0u);
    var a = 1.0;
    let cone = lights[light].cone;
    if cone.w > 0.0 {
        a = 2.0 / (1.0 + pow(ls.dist / cone.z, cone.w));
    }
    if lights[light].kind == LIGHT_SPOT {
        let axis = lights[light].axis;
        let cos_angle = -dot(ls.l, axis.xyz);
        let cos_falloff = axis.w;
        let cos_radius = cone.x;
        if cos_angle <= cos_falloff {
            return 0.0;
        }
        if cos_angle < cos_radius {
            let t = (cos_angle - cos_falloff) / (cos_radius - cos_falloff);
            a *= t * t * (3.0 - 2.0 * t);
        }
        if cone.y > 0.0 {
            a *= pow(cos_angle, cone.y);
        }
    }
    return a;
}

// The colour of material `material` at the object-space surface point
// p_object of a hit on `prim` with tag `tag`: its pattern's there (at the
// surface coordinates, for a pattern that reads them), or its constant
// colour.
fn surface_color(material: u32, prim: u32, tag: u32, p_object: vec3<f32>) -> vec3<f32> {
    let mat = materials[material];
    if (PATTERNS_VERTEX_COLORS & PATTERN_KINDS) != 0u && (mat.flags & MATERIAL_VERTEX_COLORS) != 0u && primitives[prim].kind == SHAPE_MESH {
        let part = tag_part(tag);
        let c = mesh_color(p_object, part, primitives[prim].data_offset, mat.vertex_colors);
        return mat.color.xyz * c;
    }
    if PATTERN_KINDS == 0u || mat.pattern == NO_PATTERN {
        return mat.color.xyz;
    }
    var uv = vec2<f32>(0.0);
    if (PATTERNS_UV & PATTERN_KINDS) != 0u && pattern_reads_uv(mat.pattern) {
        uv = surface_uv(prim, p_object, tag);
    }
    return pattern_color(mat.pattern, p_object, uv);
}

// A surface being shaded while the shadow rays of its lights are traced:
// where it is, its normals facing the ray that found it, that ray's
// direction, its material and its colour there, the weight and depth of
// that ray, the light whose shadow ray is next with the unit direction to
// it, and the lights' terms summed so far.
struct Shading {
    p: vec3<f32>,
    p_mag: vec3<f32>,
    n: vec3<f32>,
    ns: vec3<f32>,
    direction: vec3<f32>,
    entering: bool,
    material: u32,
    color: vec3<f32>,
    weight: vec3<f32>,
    depth: u32,
    light: u32,
    light_sample: u32,
    light_share: f32,
    seed: u32,
    l: vec3<f32>,
    diffuse_sum: vec3<f32>,
    specular_sum: vec3<f32>,
    shadow_filter: vec3<f32>,
    through: bool,
    shadow_origin: vec3<f32>,
    shadow_t: f32,
}

// The next light from sh.light on that the shading normal faces, with the
// direction and distance to it.
struct NextLight {
    found: bool,
    light: u32,
    sample: u32,
    l: vec3<f32>,
    dist: f32,
    share: f32,
}

fn next_light(sh: Shading) -> NextLight {
    var i = sh.light;
    var k = sh.light_sample;
    while i < scene.num_lights {
        if k >= light_samples(i) {
            i += 1u;
            k = 0u;
            continue;
        }
        let ls = light_direction(i, sh.p, k, sh.seed);
        if dot(sh.ns, ls.l) > 0.0 {
            let attenuation = light_attenuation(i, sh.p);
            if attenuation > 0.0 {
                return NextLight(true, i, k, ls.l, ls.dist, attenuation / f32(light_samples(i)));
            }
        }
        k += 1u;
    }
    return NextLight(false, scene.num_lights, 0u, vec3<f32>(0.0), 0.0, 0.0);
}

// Adds the diffuse and specular terms of light sh.light, in direction sh.l,
// whose shadow ray reached it.
fn shade_light(sh: ptr<function, Shading>) {
    let mat = materials[(*sh).material];
    let l = (*sh).l;
    let ns = (*sh).ns;
    let n_dot_l = dot(ns, l);
    let radiance = lights[(*sh).light].radiance.xyz * (*sh).light_share * (*sh).shadow_filter;
    (*sh).diffuse_sum += radiance * n_dot_l;
    let r = 2.0 * n_dot_l * ns - l;
    let r_dot_v = dot(r, -(*sh).direction);
    if r_dot_v > 0.0 && mat.specular > 0.0 {
        (*sh).specular_sum += radiance * pow(r_dot_v, mat.shininess);
    }
}

// The local (Phong) colour once every light's terms are in:
// (1 - kt) (ka c ambient + sum kd c I N.L) + sum ks I (R.V)^n.
fn shade_finish(sh: Shading) -> vec3<f32> {
    let mat = materials[sh.material];
    let color = sh.color;
    let ambient = mat.ambient * color * scene.ambient_light.xyz;
    return (1.0 - mat.transparency) * (ambient + mat.diffuse * color * sh.diffuse_sum) + mat.specular * sh.specular_sum;
}

fn pass_shadow(sh: ptr<function, Shading>, ray: Ray, hit: Hit, t_max: f32) -> bool {
    let material = hit_material(hit.prim, hit.tag);
    let mat = materials[material];
    if mat.transparency <= 0.0 {
        return false;
    }
    let surf = surface_at(hit.prim, ray, hit.t, hit.tag);
    var passed = mat.transparency * surface_color(material, hit.prim, hit.tag, surf.p_object);
    if dot(surf.n, ray.direction) > 0.0 {
        passed *= exp(-mat.absorption.xyz * hit.t);
    }
    (*sh).shadow_filter *= passed;
    if max_component((*sh).shadow_filter) < scene.min_weight {
        return false;
    }
    (*sh).shadow_origin = offset_ray_origin(surf.p, surf.p_mag, surf.n, ray.direction);
    (*sh).shadow_t = t_max - hit.t;
    (*sh).through = true;
    return true;
}
