//! Whitted ray tracing with an explicit stack of pending rays in place of
//! recursion, exactly as the GPU does it. Twin: `shaders/trace.wgsl`.

use glam::{Vec2, Vec3};

use super::camera::camera_sample_ray;
use super::intersect::{hit_material, scene_hit, surface_at};
use super::shade::{next_light, pass_shadow, shade_finish, shade_light, surface_color, Shading};
use crate::math::{fresnel_dielectric, max_component, offset_ray_origin, reflect_dir, refract_dir, Ray, T_FAR};
use crate::sampling::{lens_sample, pcg_hash, sample_offset, shading_seed};
use crate::scene::build::SceneData;
use crate::scene::MAX_TRACE_DEPTH;
use crate::shared::{FrameRecord, RayCounts, MATERIAL_FRESNEL, NO_PRIMITIVE, SCENE_TRANSPARENT_SHADOWS};
use crate::texture::environment_radiance;

/// A ray waiting to be traced, with the weight its colour contributes to the
/// pixel and its depth (the primary ray is depth 1).
#[derive(Debug, Clone, Copy)]
struct PendingRay {
    ray: Ray,
    weight: Vec3,
    depth: u32,
}

/// The colour seen along a camera ray, counting the rays it spawns.
///
/// One loop traces every ray of the tree, path rays and shadow rays alike,
/// through one call of `scene_hit` (the GPU twin then holds the
/// intersection code once: drivers that inline every call would copy it per
/// query). A path ray that hits starts the shading of its surface; the
/// surface's shadow rays come next, one per light it faces; then its local
/// colour is added and its reflected and refracted rays are pushed. Each
/// pushes at most two children one level deeper, so at most one sibling
/// per level waits: a stack of `MAX_TRACE_DEPTH` entries holds any tree up
/// to that depth.
///
/// `seed` (from the pixel and the sample, see `sampling::shading_seed`)
/// and the count of surfaces shaded so far make each shading event's
/// hash, which jitters the area lights' shadow rays.
pub fn trace_ray(data: &SceneData, frame: &FrameRecord, primary: Ray, seed: u32, counts: &mut RayCounts) -> Vec3 {
    let mut stack = [PendingRay { ray: primary, weight: Vec3::ONE, depth: 1 }; MAX_TRACE_DEPTH as usize];
    let mut sp = 1usize;
    let mut color = Vec3::ZERO;
    let mut sh = Shading::default();
    let mut shading = false;
    let mut events = 0u32;
    loop {
        // Choose the next ray: a shadow ray of the surface being shaded,
        // else the next pending ray
        let ray;
        let mut t_max = T_FAR;
        let mut shadow = false;
        if shading {
            if sh.through {
                // The shadow ray goes on past a transparent surface
                sh.through = false;
                ray = Ray::new(sh.shadow_origin, sh.l);
                t_max = sh.shadow_t;
                shadow = true;
                counts.shadow += 1;
            } else if let Some((light, k, l, dist, share)) = next_light(data, &sh) {
                sh.light = light;
                sh.light_sample = k;
                sh.light_share = share;
                sh.l = l;
                sh.shadow_filter = Vec3::ONE;
                ray = Ray::new(offset_ray_origin(sh.p, sh.p_mag, sh.n, l), l);
                t_max = dist;
                shadow = true;
                counts.shadow += 1;
            } else {
                // The lights are done: the local colour, then the spawned rays
                shading = false;
                color += sh.weight * shade_finish(data, &sh);
                if sh.depth >= frame.max_depth {
                    continue;
                }
                let mat = &data.materials[sh.material as usize];

                // Spawn the refracted ray; on total internal reflection its
                // weight goes to the reflected ray. A Fresnel material first
                // moves the share of the transmission the interface reflects
                let mut kr = mat.reflection;
                let mut kt = mat.transparency;
                if kt > 0.0 {
                    let eta = if sh.entering { 1.0 / mat.ior } else { mat.ior };
                    if mat.flags & MATERIAL_FRESNEL != 0 {
                        let f = fresnel_dielectric(-sh.direction.dot(sh.ns), eta);
                        kr += kt * f;
                        kt *= 1.0 - f;
                    }
                    // A shading normal may bend the ray back out of the
                    // surface: then refract about the geometric normal instead
                    let refracted = match refract_dir(sh.direction, sh.ns, eta) {
                        Some(t) if t.dot(sh.n) >= 0.0 => refract_dir(sh.direction, sh.n, eta),
                        other => other,
                    };
                    match refracted {
                        Some(t) => {
                            let weight = sh.weight * kt;
                            if max_component(weight) >= data.scene.min_weight && sp < MAX_TRACE_DEPTH as usize {
                                let origin = offset_ray_origin(sh.p, sh.p_mag, sh.n, t);
                                let ray = Ray::new(origin, t.normalize());
                                stack[sp] = PendingRay { ray, weight, depth: sh.depth + 1 };
                                sp += 1;
                            }
                        }
                        None => kr += kt,
                    }
                }

                // Spawn the reflected ray
                if kr > 0.0 {
                    let weight = sh.weight * kr;
                    if max_component(weight) >= data.scene.min_weight && sp < MAX_TRACE_DEPTH as usize {
                        // Reflect about the shading normal, unless that sends
                        // the ray below the geometric surface
                        let mut r = reflect_dir(sh.direction, sh.ns);
                        if r.dot(sh.n) <= 0.0 {
                            r = reflect_dir(sh.direction, sh.n);
                        }
                        let origin = offset_ray_origin(sh.p, sh.p_mag, sh.n, r);
                        stack[sp] = PendingRay { ray: Ray::new(origin, r), weight, depth: sh.depth + 1 };
                        sp += 1;
                    }
                }
                continue;
            }
        } else if sp > 0 {
            sp -= 1;
            let entry = stack[sp];
            ray = entry.ray;
            if entry.depth == 1 {
                counts.primary += 1;
            } else {
                counts.secondary += 1;
            }
            sh.weight = entry.weight;
            sh.depth = entry.depth;
        } else {
            break;
        }

        // Trace it: a shadow ray stops at any blocker before the light;
        // where shadows pass transparent surfaces, at the nearest one
        let transparent_shadows = data.scene.flags & SCENE_TRANSPARENT_SHADOWS != 0;
        let hit = scene_hit(data, &ray, t_max, shadow && !transparent_shadows);
        if shadow {
            if hit.prim == NO_PRIMITIVE {
                shade_light(data, &mut sh);
            } else if transparent_shadows && pass_shadow(data, &mut sh, &ray, &hit, t_max) {
                continue;
            }
            sh.light_sample += 1;
            continue;
        }
        // Rays leaving the scene see the background
        if hit.prim == NO_PRIMITIVE {
            let sky = if data.scene.environment.y > 0 {
                environment_radiance(&data.texture_data, &data.scene, ray.direction)
            } else {
                data.scene.background.truncate()
            };
            color += sh.weight * sky;
            continue;
        }
        let prim = &data.primitives[hit.prim as usize];
        let surf = surface_at(data, prim, &ray, hit.t, hit.tag);

        // Face the normals against the ray; entering when the geometric one
        // already does. The geometric normal decides sides and offsets, the
        // shading normal lights and bends the rays.
        let entering = surf.n.dot(ray.direction) < 0.0;
        let n = if entering { surf.n } else { -surf.n };
        let ns = if surf.ns.dot(n) < 0.0 { -surf.ns } else { surf.ns };
        let material = hit_material(data, prim, hit.tag);
        // A ray leaving a solid crossed its inside: Beer-Lambert
        // absorption over the distance (rays are unit length)
        let absorption = data.materials[material as usize].absorption.truncate();
        if !entering && absorption != Vec3::ZERO {
            sh.weight *= (-absorption * hit.t).exp();
        }
        events += 1;
        sh = Shading {
            p: surf.p,
            p_mag: surf.p_mag,
            n,
            ns,
            direction: ray.direction,
            entering,
            material,
            color: surface_color(data, material, prim, hit.tag, surf.p_object),
            weight: sh.weight,
            depth: sh.depth,
            light: 0,
            light_sample: 0,
            light_share: 0.0,
            seed: pcg_hash(seed ^ pcg_hash(events)),
            l: Vec3::ZERO,
            diffuse_sum: Vec3::ZERO,
            specular_sum: Vec3::ZERO,
            shadow_filter: Vec3::ONE,
            through: false,
            shadow_origin: Vec3::ZERO,
            shadow_t: 0.0,
        };
        shading = true;
    }
    color
}

/// The sum of the colours of samples `first..first + count` of pixel
/// `(x, y)` (of `frame.spp` in all, which sets the strata), added in order.
pub fn sample_sum(
    data: &SceneData,
    frame: &FrameRecord,
    x: u32,
    y: u32,
    first: u32,
    count: u32,
    counts: &mut RayCounts,
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for s in first..first + count {
        let (u, v) = sample_offset(x, y, s, frame.spp);
        let (lx, ly) = lens_sample(x, y, s, frame.spp);
        let ray = camera_sample_ray(frame, x as f32 + u, y as f32 + v, Vec2::new(lx, ly));
        // A fisheye has no ray beyond its circle: black
        if ray.direction != Vec3::ZERO {
            sum += trace_ray(data, frame, ray, shading_seed(x, y, s), counts);
        }
    }
    sum
}

/// The colour of pixel `(x, y)`: the mean over its `spp` samples, numbered
/// from `frame.sample_base`. The GPU adds the same samples one dispatch at a
/// time, in the same order, and divides the same way.
pub fn render_pixel(data: &SceneData, frame: &FrameRecord, x: u32, y: u32, counts: &mut RayCounts) -> Vec3 {
    sample_sum(data, frame, x, y, frame.sample_base, frame.spp, counts) * (1.0 / frame.spp as f32)
}
