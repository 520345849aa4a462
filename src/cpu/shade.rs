//! Phong shading, one light at a time as its shadow ray comes back (the
//! shadow rays themselves are traced by `trace::trace_ray`). Twin:
//! `shaders/shade.wgsl`.

use glam::{Vec2, Vec3};

use super::intersect::{hit_material, surface_at, surface_uv};
use crate::math::{max_component, offset_ray_origin, Ray, T_FAR};
use crate::sampling::{hash_to_unit, pcg_hash};
use crate::scene::build::SceneData;
use crate::shapes::mesh::mesh_color;
use crate::shapes::{tag_part, SHAPE_MESH};
use crate::shared::{
    Hit, LightRecord, PrimitiveRecord, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_RECT, LIGHT_SPHERE, LIGHT_SPOT,
    MATERIAL_VERTEX_COLORS,
};
use crate::texture::{pattern_color, pattern_reads_uv, NO_PATTERN};

/// How many shadow rays light `light` takes: an area light's strata, 1
/// for the others.
pub fn light_samples(light: &LightRecord) -> u32 {
    light.samples[0] * light.samples[1]
}

/// The point of light `light` that shadow ray `k` from `p` aims at, for
/// the shading event `seed`: the light's position, or on an area light a
/// jittered point of stratum `k` (row-major over `samples`), by a hash of
/// the event and `k`: on a rectangle a point of its cell; on a sphere a
/// point of the disk through its centre facing `p`, the strata radial
/// (equal areas) and around.
pub fn light_point(light: &LightRecord, p: Vec3, k: u32, seed: u32) -> Vec3 {
    let centre = light.vector.truncate();
    if light.kind != LIGHT_RECT && light.kind != LIGHT_SPHERE {
        return centre;
    }
    let [nx, ny] = light.samples;
    let h0 = pcg_hash(seed ^ pcg_hash(k));
    let h1 = pcg_hash(h0);
    let u = ((k % nx) as f32 + hash_to_unit(h0)) / nx as f32;
    let v = ((k / nx) as f32 + hash_to_unit(h1)) / ny as f32;
    if light.kind == LIGHT_RECT {
        return centre + (u - 0.5) * light.axis.truncate() + (v - 0.5) * light.cone.truncate();
    }
    let w = (p - centre).normalize();
    let a = if w.x.abs() > 0.9 { Vec3::Y } else { Vec3::X };
    let e1 = a.cross(w).normalize();
    let e2 = w.cross(e1);
    let r = light.axis.x * u.sqrt();
    let angle = std::f32::consts::TAU * v;
    centre + (r * angle.cos()) * e1 + (r * angle.sin()) * e2
}

/// Unit direction from `p` towards shadow ray `k`'s point of the light
/// (see [`light_point`]), and the distance to it (`T_FAR` for a
/// directional light).
pub fn light_direction(light: &LightRecord, p: Vec3, k: u32, seed: u32) -> (Vec3, f32) {
    if light.kind != LIGHT_DIRECTIONAL {
        let to_light = light_point(light, p, k, seed) - p;
        let dist = to_light.length();
        return (to_light / dist, dist);
    }
    (light.vector.truncate(), T_FAR)
}

/// The fraction of light `light`'s radiance that reaches `p` (its shadow
/// aside): 1 for a directional or area light; for a point or spot light its
/// distance fading `2 / (1 + (d / fade_distance)^fade_power)` when
/// `fade_power` is above 0; for a spot light, 0 beyond its `falloff` cone,
/// a smooth step (`3t^2 - 2t^3`) between its `falloff` and `radius` cones,
/// and `cos^tightness` of the angle off its axis.
pub fn light_attenuation(light: &LightRecord, p: Vec3) -> f32 {
    if light.kind != LIGHT_POINT && light.kind != LIGHT_SPOT {
        return 1.0;
    }
    let (l, dist) = light_direction(light, p, 0, 0);
    let mut a = 1.0;
    if light.cone.w > 0.0 {
        a = 2.0 / (1.0 + (dist / light.cone.z).powf(light.cone.w));
    }
    if light.kind == LIGHT_SPOT {
        let cos_angle = -l.dot(light.axis.truncate());
        let (cos_falloff, cos_radius) = (light.axis.w, light.cone.x);
        if cos_angle <= cos_falloff {
            return 0.0;
        }
        if cos_angle < cos_radius {
            let t = (cos_angle - cos_falloff) / (cos_radius - cos_falloff);
            a *= t * t * (3.0 - 2.0 * t);
        }
        if light.cone.y > 0.0 {
            a *= cos_angle.powf(light.cone.y);
        }
    }
    a
}

/// The colour of material `material` at the object-space surface point
/// `p_object` of a hit on `prim` with tag `tag`: on a mesh whose material
/// shows vertex colours, theirs blended times the material's colour; else
/// its pattern's there (at the surface coordinates, for a pattern that
/// reads them), or its constant colour.
pub fn surface_color(data: &SceneData, material: u32, prim: &PrimitiveRecord, tag: u32, p_object: Vec3) -> Vec3 {
    let mat = &data.materials[material as usize];
    if mat.flags & MATERIAL_VERTEX_COLORS != 0 && prim.kind == SHAPE_MESH {
        let part = tag_part(tag);
        let colors = &data.texture_data;
        let c = mesh_color(
            &data.mesh_vertices,
            &data.mesh_triangles,
            colors,
            p_object,
            part,
            prim.data_offset,
            mat.vertex_colors,
        );
        return mat.color.truncate() * c;
    }
    if mat.pattern == NO_PATTERN {
        return mat.color.truncate();
    }
    let mut uv = Vec2::ZERO;
    if pattern_reads_uv(&data.texture_data, mat.pattern) {
        uv = surface_uv(data, prim, p_object, tag);
    }
    pattern_color(&data.texture_data, &data.texels, mat.pattern, p_object, uv)
}

/// A surface being shaded while the shadow rays of its lights are traced:
/// where it is, its normals facing the ray that found it, that ray's
/// direction, its material and its colour there, the weight and depth of
/// that ray, the light whose shadow ray is next with the unit direction to
/// it, and the lights' terms summed so far.
#[derive(Debug, Clone, Copy, Default)]
pub struct Shading {
    /// Hit point (from the surface record).
    pub p: Vec3,
    /// Magnitude of the terms of `p` (see `math::offset_ray_origin`).
    pub p_mag: Vec3,
    /// Unit geometric normal facing the ray.
    pub n: Vec3,
    /// Unit shading normal, on the side of `n`.
    pub ns: Vec3,
    /// Direction of the ray that found the surface.
    pub direction: Vec3,
    /// Whether that ray enters the solid here.
    pub entering: bool,
    /// Index of the surface's material.
    pub material: u32,
    /// The material's colour at the surface point.
    pub color: Vec3,
    /// Weight of the ray that found the surface.
    pub weight: Vec3,
    /// Depth of that ray (the primary ray is 1).
    pub depth: u32,
    /// The light whose shadow ray is next.
    pub light: u32,
    /// Which of that light's shadow rays (an area light has several).
    pub light_sample: u32,
    /// The share of that light's radiance its shadow ray carries (from
    /// `next_light`).
    pub light_share: f32,
    /// The hash of this shading event, which jitters area lights' samples.
    pub seed: u32,
    /// Unit direction to that light (from `next_light`).
    pub l: Vec3,
    /// Sum of the lights' diffuse terms so far.
    pub diffuse_sum: Vec3,
    /// Sum of the lights' specular terms so far.
    pub specular_sum: Vec3,
    /// What the transparent surfaces the shadow ray of `light` has passed
    /// so far let through (`render.transparent_shadows`).
    pub shadow_filter: Vec3,
    /// Whether that shadow ray goes on past a transparent surface, from
    /// `shadow_origin` for `shadow_t`.
    pub through: bool,
    /// Where the continued shadow ray starts.
    pub shadow_origin: Vec3,
    /// How far the continued shadow ray goes (to the light).
    pub shadow_t: f32,
}

/// The next shadow ray from sample `sh.light_sample` of light `sh.light`
/// on (each light's samples in turn) whose direction the shading normal
/// faces and whose light reaches the point (not a spot light aimed
/// elsewhere): the light, the sample, the unit direction, the distance and
/// the share of the light's radiance the ray carries (its attenuation over
/// its sample count).
pub fn next_light(data: &SceneData, sh: &Shading) -> Option<(u32, u32, Vec3, f32, f32)> {
    let (mut i, mut k) = (sh.light, sh.light_sample);
    while i < data.scene.num_lights {
        let light = &data.lights[i as usize];
        if k >= light_samples(light) {
            i += 1;
            k = 0;
            continue;
        }
        let (l, dist) = light_direction(light, sh.p, k, sh.seed);
        if sh.ns.dot(l) > 0.0 {
            let attenuation = light_attenuation(light, sh.p);
            if attenuation > 0.0 {
                return Some((i, k, l, dist, attenuation / light_samples(light) as f32));
            }
        }
        k += 1;
    }
    None
}

/// Adds the diffuse and specular terms of light `sh.light`, in direction
/// `sh.l`, whose shadow ray reached it.
pub fn shade_light(data: &SceneData, sh: &mut Shading) {
    let mat = &data.materials[sh.material as usize];
    let light = &data.lights[sh.light as usize];
    let l = sh.l;
    let ns = sh.ns;
    let n_dot_l = ns.dot(l);
    let radiance = light.radiance.truncate() * sh.light_share * sh.shadow_filter;
    sh.diffuse_sum += radiance * n_dot_l;
    let r = 2.0 * n_dot_l * ns - l;
    let r_dot_v = r.dot(-sh.direction);
    if r_dot_v > 0.0 && mat.specular > 0.0 {
        sh.specular_sum += radiance * r_dot_v.powf(mat.shininess);
    }
}

/// The local (Phong) colour once every light's terms are in:
/// `(1 - kt) (ka c ambient + sum_l I_l kd c max(0, N.L)) + sum_l I_l ks max(0, R.V)^n`
/// over the lights whose shadow ray reached them.
pub fn shade_finish(data: &SceneData, sh: &Shading) -> Vec3 {
    let mat = &data.materials[sh.material as usize];
    let color = sh.color;
    let ambient = mat.ambient * color * data.scene.ambient_light.truncate();
    (1.0 - mat.transparency) * (ambient + mat.diffuse * color * sh.diffuse_sum) + mat.specular * sh.specular_sum
}

/// With `render.transparent_shadows`: whether the shadow ray `ray` (to
/// light `sh.light`, `t_max` long) goes on past the surface it hit. A
/// transparent one (`kt > 0`) filters it by `kt` times its colour there,
/// and when the ray leaves a solid by it, by the solid's absorption over
/// the length inside; unless that leaves less than `min_weight`, the ray
/// continues from just past the surface (`sh.through`).
pub fn pass_shadow(data: &SceneData, sh: &mut Shading, ray: &Ray, hit: &Hit, t_max: f32) -> bool {
    let prim = &data.primitives[hit.prim as usize];
    let material = hit_material(data, prim, hit.tag);
    let mat = &data.materials[material as usize];
    if mat.transparency <= 0.0 {
        return false;
    }
    let surf = surface_at(data, prim, ray, hit.t, hit.tag);
    let mut passed = mat.transparency * surface_color(data, material, prim, hit.tag, surf.p_object);
    if surf.n.dot(ray.direction) > 0.0 {
        passed *= (-mat.absorption.truncate() * hit.t).exp();
    }
    sh.shadow_filter *= passed;
    if max_component(sh.shadow_filter) < data.scene.min_weight {
        return false;
    }
    sh.shadow_origin = offset_ray_origin(surf.p, surf.p_mag, surf.n, ray.direction);
    sh.shadow_t = t_max - hit.t;
    sh.through = true;
    true
}
