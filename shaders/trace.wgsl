// Whitted ray tracing with an explicit stack of pending rays in place of
// recursion, and the compute entry point. Twin: src/cpu/trace.rs.

struct RayCounts {
    primary: u32,
    shadow: u32,
    secondary: u32,
}

struct PendingRay {
    origin: vec3<f32>,
    direction: vec3<f32>,
    weight: vec3<f32>,
    depth: u32,
}

// The colour seen along a camera ray, counting the rays it spawns. One loop
// traces every ray of the tree, path rays and shadow rays alike, through one
// call of scene_hit: a driver that inlines every call (lavapipe) then holds
// the intersection code once, not once per query.
fn trace_ray(primary: Ray, seed: u32, counts: ptr<function, RayCounts>) -> vec3<f32> {
    var stack: array<PendingRay, MAX_TRACE_DEPTH>;
    stack[0] = PendingRay(primary.origin, primary.direction, vec3<f32>(1.0), 1u);
    var sp = 1u;
    var color = vec3<f32>(0.0);
    var sh: Shading;
    var shading = false;
    var events = 0u;
    loop {
        // Choose the next ray: a shadow ray of the surface being shaded,
        // else the next pending ray
        var ray: Ray;
        var t_max = T_FAR;
        var shadow = false;
        if shading {
            var next = NextLight(false, 0u, 0u, vec3<f32>(0.0), 0.0, 0.0);
            if !sh.through {
                next = next_light(sh);
            }
            if sh.through {
                // The shadow ray goes on past a transparent surface
                sh.through = false;
                ray = Ray(sh.shadow_origin, sh.l);
                t_max = sh.shadow_t;
                shadow = true;
                (*counts).shadow += 1u;
            } else if next.found {
                sh.light = next.light;
                sh.light_sample = next.sample;
                sh.light_share = next.share;
                sh.l = next.l;
                sh.shadow_filter = vec3<f32>(1.0);
                ray = Ray(offset_ray_origin(sh.p, sh.p_mag, sh.n, next.l), next.l);
                t_max = next.dist;
                shadow = true;
                (*counts).shadow += 1u;
            } else {
                // The lights are done: the local colour, then the spawned rays
                shading = false;
                color += sh.weight * shade_finish(sh);
                if sh.depth >= frame.max_depth {
                    continue;
                }
                let mat = materials[sh.material];

                // Spawn the refracted ray; on total internal reflection its
                // weight goes to the reflected ray. A Fresnel material first
                // moves the share of the transmission the interface reflects
                var kr = mat.reflection;
                var kt = mat.transparency;
                if kt > 0.0 {
                    let eta = select(mat.ior, 1.0 / mat.ior, sh.entering);
                    if (mat.flags & MATERIAL_FRESNEL) != 0u {
                        let f = fresnel_dielectric(-dot(sh.direction, sh.ns), eta);
                        kr += kt * f;
                        kt *= 1.0 - f;
                    }
                    // A shading normal may bend the ray back out of the
                    // surface: then refract about the geometric normal instead
                    var refraction = refract_dir(sh.direction, sh.ns, eta);
                    if refraction.valid && dot(refraction.direction, sh.n) >= 0.0 {
                        refraction = refract_dir(sh.direction, sh.n, eta);
                    }
                    if refraction.valid {
                        let t = refraction.direction;
                        let weight = sh.weight * kt;
                        if max_component(weight) >= scene.min_weight && sp < MAX_TRACE_DEPTH {
                            let origin = offset_ray_origin(sh.p, sh.p_mag, sh.n, t);
                            stack[sp] = PendingRay(origin, normalize(t), weight, sh.depth + 1u);
                            sp += 1u;
                        }
                    } else {
                        kr += kt;
                    }
                }

                // Spawn the reflected ray
                if kr > 0.0 {
                    let weight = sh.weight * kr;
                    if max_component(weight) >= scene.min_weight && sp < MAX_TRACE_DEPTH {
                        // Reflect about the shading normal, unless that sends
                        // the ray below the geometric surface
                        var r = reflect_dir(sh.direction, sh.ns);
                        if dot(r, sh.n) <= 0.0 {
                            r = reflect_dir(sh.direction, sh.n);
                        }
                        let origin = offset_ray_origin(sh.p, sh.p_mag, sh.n, r);
                        stack[sp] = PendingRay(origin, r, weight, sh.depth + 1u);
                        sp += 1u;
                    }
                }
                continue;
            }
        } else if sp > 0u {
            sp -= 1u;
            let entry = stack[sp];
            ray = Ray(entry.origin, entry.direction);
            if entry.depth == 1u {
                (*counts).primary += 1u;
            } else {
                (*counts).secondary += 1u;
            }
            sh.weight = entry.weight;
            sh.depth = entry.depth;
        } else {
            break;
        }

        // Trace it: a shadow ray stops at any blocker before the light;
        // where shadows pass transparent surfaces, at the nearest one
        let transparent_shadows = (scene.flags & SCENE_TRANSPARENT_SHADOWS) != 0u;
        let hit = scene_hit(ray, t_max, shadow && !transparent_shadows);
        if shadow {
            if hit.prim == NO_PRIMITIVE {
                shade_light(&sh);
            } else if transparent_shadows && pass_shadow(&sh, ray, hit, t_max) {
                continue;
            }
            sh.light_sample += 1u;
            continue;
        }
        // Rays leaving the scene see the background
        if hit.prim == NO_PRIMITIVE {
            var sky = scene.background.xyz;
            if scene.environment.y > 0u {
                sky = environment_radiance(ray.direction);
            }
            color += sh.weight * sky;
            continue;
        }
        let surf = surface_at(hit.prim, ray, hit.t, hit.tag);

        // Face the normals against the ray; entering when the geometric one
        // already does. The geometric normal decides sides and offsets, the
        // shading normal lights and bends the rays.
        let entering = dot(surf.n, ray.direction) < 0.0;
        let n = select(-surf.n, surf.n, entering);
        let ns = select(surf.ns, -surf.ns, dot(surf.ns, n) < 0.0);
        let material = hit_material(hit.prim, hit.tag);
        // A ray leaving a solid crossed its inside: Beer-Lambert
        // absorption over the distance (rays are unit length)
        let absorption = materials[material].absorption.xyz;
        if !entering && any(absorption != vec3<f32>(0.0)) {
            sh.weight *= exp(-absorption * hit.t);
        }
        events += 1u;
        sh = Shading(
            surf.p,
            surf.p_mag,
            n,
            ns,
            ray.direction,
            entering,
            material,
            surface_color(material, hit.prim, hit.tag, surf.p_object),
            sh.weight,
            sh.depth,
            0u,
            0u,
            0.0,
            pcg_hash(seed ^ pcg_hash(events)),
            vec3<f32>(0.0),
            vec3<f32>(0.0),
            vec3<f32>(0.0),
            vec3<f32>(1.0),
            false,
            vec3<f32>(0.0),
            0.0,
        );
        shading = true;
    }
    return color;
}

fn sample_sum(x: u32, y: u32, first: u32, count: u32, counts: ptr<function, RayCounts>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    for (var s = first; s < first + count; s++) {
        let uv = sample_offset(x, y, s, frame.spp);
        let lens = lens_sample(x, y, s, frame.spp);
        let ray = camera_sample_ray(f32(x) + uv.x, f32(y) + uv.y, lens);
        // A fisheye has no ray beyond its circle: black
        if any(ray.direction != vec3<f32>(0.0)) {
            sum += trace_ray(ray, shading_seed(x, y, s), counts);
        }
    }
    return sum;
}

var<workgroup> wg_primary: atomic<u32>;
var<workgroup> wg_shadow: atomic<u32>;
var<workgroup> wg_secondary: atomic<u32>;

// Traces `frame.pass_samples` samples of each pixel of the tile and adds their
// sum into `tile_pixels`; the host divides by `frame.spp` after the last pass.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn render_tile(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(local_invocation_index) local_index: u32) {
    // Trace this invocation's pixel of the tile
    var counts = RayCounts(0u, 0u, 0u);
    if gid.x < frame.tile_width && gid.y < frame.tile_height {
        let index = gid.y * frame.tile_width + gid.x;
        let sum = sample_sum(frame.tile_x + gid.x, frame.tile_y + gid.y, frame.sample_base, frame.pass_samples, &counts);

        // Check that the trace ran its course: lavapipe ends every loop of an
        // invocation once they have run 65535 iterations together, silently,
        // and from then on a loop stops after its first iteration. This one
        // takes frame.loop_check (2) iterations unless that happened; the
        // count is a uniform, so no compiler can fold the loop away
        var check = 0u;
        loop {
            check += 1u;
            if check >= frame.loop_check {
                break;
            }
        }
        let cut = select(0.0, 1.0, check != frame.loop_check);

        // Add to the sum of the earlier passes, in the order the CPU adds; w
        // counts the passes whose trace was cut short
        var total = vec4<f32>(sum, cut);
        if frame.accumulate != 0u {
            total = vec4<f32>(tile_pixels[index].xyz + sum, tile_pixels[index].w + cut);
        }
        tile_pixels[index] = total;
    }

    // Sum the ray counts in the workgroup, then add them to the 64-bit
    // totals once per workgroup, so counting does not contend per pixel
    atomicAdd(&wg_primary, counts.primary);
    atomicAdd(&wg_shadow, counts.shadow);
    atomicAdd(&wg_secondary, counts.secondary);
    workgroupBarrier();
    if local_index == 0u {
        let primary = atomicLoad(&wg_primary);
        if atomicAdd(&ray_counters.primary[0], primary) > 0xffffffffu - primary {
            atomicAdd(&ray_counters.primary[1], 1u);
        }
        let shadow = atomicLoad(&wg_shadow);
        if atomicAdd(&ray_counters.shadow[0], shadow) > 0xffffffffu - shadow {
            atomicAdd(&ray_counters.shadow[1], 1u);
        }
        let secondary = atomicLoad(&wg_secondary);
        if atomicAdd(&ray_counters.secondary[0], secondary) > 0xffffffffu - secondary {
            atomicAdd(&ray_counters.secondary[1], 1u);
        }
    }
}
