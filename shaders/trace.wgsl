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

fn trace_ray(primary: Ray, counts: ptr<function, RayCounts>) -> vec3<f32> {
    var stack: array<PendingRay, MAX_TRACE_DEPTH>;
    stack[0] = PendingRay(primary.origin, primary.direction, vec3<f32>(1.0), 1u);
    var sp = 1u;
    var color = vec3<f32>(0.0);
    while sp > 0u {
        sp -= 1u;
        let entry = stack[sp];
        let ray = Ray(entry.origin, entry.direction);
        if entry.depth == 1u {
            (*counts).primary += 1u;
        } else {
            (*counts).secondary += 1u;
        }

        // Find the nearest surface; rays leaving the scene see the background
        let hit = closest_hit(ray, T_FAR);
        if hit.prim == NO_PRIMITIVE {
            color += entry.weight * scene.background.xyz;
            continue;
        }
        let surf = surface_at(hit.prim, ray, hit.t, hit.tag);
        let mat = materials[hit_material(hit.prim, hit.tag)];

        // Face the normals against the ray; entering when the geometric one
        // already does. The geometric normal decides sides and offsets, the
        // shading normal lights and bends the rays.
        let entering = dot(surf.n, ray.direction) < 0.0;
        let n = select(-surf.n, surf.n, entering);
        let ns = select(surf.ns, -surf.ns, dot(surf.ns, n) < 0.0);
        let v = -ray.direction;
        color += entry.weight * shade_local(surf.p, surf.p_mag, n, ns, v, mat, counts);
        if entry.depth >= frame.max_depth {
            continue;
        }

        // Spawn the refracted ray; on total internal reflection its weight
        // goes to the reflected ray
        var kr = mat.reflection;
        let kt = mat.transparency;
        if kt > 0.0 {
            let eta = select(mat.ior, 1.0 / mat.ior, entering);
            // A shading normal may bend the ray back out of the surface:
            // then refract about the geometric normal instead
            var refraction = refract_dir(ray.direction, ns, eta);
            if refraction.valid && dot(refraction.direction, n) >= 0.0 {
                refraction = refract_dir(ray.direction, n, eta);
            }
            if refraction.valid {
                let t = refraction.direction;
                let weight = entry.weight * kt;
                if max_component(weight) >= scene.min_weight && sp < MAX_TRACE_DEPTH {
                    let origin = offset_ray_origin(surf.p, surf.p_mag, n, t);
                    stack[sp] = PendingRay(origin, normalize(t), weight, entry.depth + 1u);
                    sp += 1u;
                }
            } else {
                kr += kt;
            }
        }

        // Spawn the reflected ray
        if kr > 0.0 {
            let weight = entry.weight * kr;
            if max_component(weight) >= scene.min_weight && sp < MAX_TRACE_DEPTH {
                // Reflect about the shading normal, unless that sends the
                // ray below the geometric surface
                var r = reflect_dir(ray.direction, ns);
                if dot(r, n) <= 0.0 {
                    r = reflect_dir(ray.direction, n);
                }
                let origin = offset_ray_origin(surf.p, surf.p_mag, n, r);
                stack[sp] = PendingRay(origin, r, weight, entry.depth + 1u);
                sp += 1u;
            }
        }
    }
    return color;
}

fn sample_sum(x: u32, y: u32, first: u32, count: u32, counts: ptr<function, RayCounts>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    for (var s = first; s < first + count; s++) {
        let uv = sample_offset(x, y, s, frame.spp);
        let ray = camera_ray(f32(x) + uv.x, f32(y) + uv.y);
        sum += trace_ray(ray, counts);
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
        // Add to the sum of the earlier passes, in the order the CPU adds
        var total = sum;
        if frame.accumulate != 0u {
            total = tile_pixels[index].xyz + sum;
        }
        tile_pixels[index] = vec4<f32>(total, 1.0);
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
