//! Whitted ray tracing with an explicit stack of pending rays in place of
//! recursion, exactly as the GPU does it. Twin: `shaders/trace.wgsl`.

use glam::Vec3;

use super::camera::camera_ray;
use super::intersect::{closest_hit, hit_material, surface_at};
use super::shade::shade_local;
use crate::math::{max_component, offset_ray_origin, reflect_dir, refract_dir, Ray, T_FAR};
use crate::sampling::sample_offset;
use crate::scene::build::SceneData;
use crate::scene::MAX_TRACE_DEPTH;
use crate::shared::{FrameRecord, RayCounts, NO_PRIMITIVE};

/// A ray waiting to be traced, with the weight its colour contributes to the
/// pixel and its depth (the primary ray is depth 1).
#[derive(Debug, Clone, Copy)]
struct PendingRay {
    ray: Ray,
    weight: Vec3,
    depth: u32,
}

/// The colour seen along a camera ray, counting the reflected and refracted
/// rays it spawns.
///
/// Each popped ray adds its weighted local colour and pushes at most two
/// children one level deeper, so at most one sibling per level waits: a
/// stack of `MAX_TRACE_DEPTH` entries holds any tree up to that depth.
pub fn trace_ray(data: &SceneData, frame: &FrameRecord, primary: Ray, counts: &mut RayCounts) -> Vec3 {
    let mut stack = [PendingRay { ray: primary, weight: Vec3::ONE, depth: 1 }; MAX_TRACE_DEPTH as usize];
    let mut sp = 1usize;
    let mut color = Vec3::ZERO;
    while sp > 0 {
        sp -= 1;
        let entry = stack[sp];
        let ray = entry.ray;
        if entry.depth == 1 {
            counts.primary += 1;
        } else {
            counts.secondary += 1;
        }

        // Find the nearest surface; rays leaving the scene see the background
        let hit = closest_hit(data, &ray, T_FAR);
        if hit.prim == NO_PRIMITIVE {
            color += entry.weight * data.scene.background.truncate();
            continue;
        }
        let prim = &data.primitives[hit.prim as usize];
        let surf = surface_at(data, prim, &ray, hit.t, hit.tag);
        let mat = &data.materials[hit_material(data, prim, hit.tag) as usize];

        // Face the normals against the ray; entering when the geometric one
        // already does. The geometric normal decides sides and offsets, the
        // shading normal lights and bends the rays.
        let entering = surf.n.dot(ray.direction) < 0.0;
        let n = if entering { surf.n } else { -surf.n };
        let ns = if surf.ns.dot(n) < 0.0 { -surf.ns } else { surf.ns };
        let v = -ray.direction;
        color += entry.weight * shade_local(data, surf.p, surf.p_mag, n, ns, v, mat, counts);
        if entry.depth >= frame.max_depth {
            continue;
        }

        // Spawn the refracted ray; on total internal reflection its weight
        // goes to the reflected ray
        let mut kr = mat.reflection;
        let kt = mat.transparency;
        if kt > 0.0 {
            let eta = if entering { 1.0 / mat.ior } else { mat.ior };
            // A shading normal may bend the ray back out of the surface:
            // then refract about the geometric normal instead
            let refracted = match refract_dir(ray.direction, ns, eta) {
                Some(t) if t.dot(n) >= 0.0 => refract_dir(ray.direction, n, eta),
                other => other,
            };
            match refracted {
                Some(t) => {
                    let weight = entry.weight * kt;
                    if max_component(weight) >= data.scene.min_weight && sp < MAX_TRACE_DEPTH as usize {
                        let origin = offset_ray_origin(surf.p, surf.p_mag, n, t);
                        stack[sp] = PendingRay { ray: Ray::new(origin, t.normalize()), weight, depth: entry.depth + 1 };
                        sp += 1;
                    }
                }
                None => kr += kt,
            }
        }

        // Spawn the reflected ray
        if kr > 0.0 {
            let weight = entry.weight * kr;
            if max_component(weight) >= data.scene.min_weight && sp < MAX_TRACE_DEPTH as usize {
                // Reflect about the shading normal, unless that sends the
                // ray below the geometric surface
                let mut r = reflect_dir(ray.direction, ns);
                if r.dot(n) <= 0.0 {
                    r = reflect_dir(ray.direction, n);
                }
                let origin = offset_ray_origin(surf.p, surf.p_mag, n, r);
                stack[sp] = PendingRay { ray: Ray::new(origin, r), weight, depth: entry.depth + 1 };
                sp += 1;
            }
        }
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
        let ray = camera_ray(frame, x as f32 + u, y as f32 + v);
        sum += trace_ray(data, frame, ray, counts);
    }
    sum
}

/// The colour of pixel `(x, y)`: the mean over its `spp` samples, numbered
/// from `frame.sample_base`. The GPU adds the same samples one dispatch at a
/// time, in the same order, and divides the same way.
pub fn render_pixel(data: &SceneData, frame: &FrameRecord, x: u32, y: u32, counts: &mut RayCounts) -> Vec3 {
    sample_sum(data, frame, x, y, frame.sample_base, frame.spp, counts) * (1.0 / frame.spp as f32)
}
