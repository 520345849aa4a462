// Intersects a batch of world-space rays with the scene: the nearest hit and
// its surface record, per ray. Twin: src/cpu/ray_batch.rs. The tests use it
// to compare the two paths ray by ray rather than pixel by pixel.

@group(0) @binding(7) var<storage, read> batch_rays: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> batch_hits: array<BatchHit>;

@compute @workgroup_size(64, 1, 1)
fn intersect_rays(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&batch_hits) {
        return;
    }
    // Find the nearest hit, then its surface record
    let ray = Ray(batch_rays[2u * i].xyz, batch_rays[2u * i + 1u].xyz);
    let hit = closest_hit(ray, T_FAR);
    var out = BatchHit(hit.t, hit.prim, hit.tag, 0u, vec4<f32>(0.0), vec4<f32>(0.0));
    if hit.prim != NO_PRIMITIVE {
        let surf = surface_at(hit.prim, ray, hit.t, hit.tag);
        out.p = vec4<f32>(surf.p, 0.0);
        out.n = vec4<f32>(surf.n, 0.0);
    }
    batch_hits[i] = out;
}
