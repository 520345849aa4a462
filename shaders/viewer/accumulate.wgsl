// Adds a band's new sample (the renderer's tile buffer, traced with
// accumulate = 0) into the viewer's sums at the band's place, forming
// sum + sample exactly as the renderer's own accumulation does
// (trace.wgsl: total = tile_pixels[index].xyz + sum).

struct Band {
    // Index of the band's first pixel in the sums
    offset: u32,
    // Pixels in the band
    count: u32,
    // Non-zero: the first pass, which overwrites the sums
    overwrite: u32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> band: Band;
@group(0) @binding(1) var<storage, read> tile: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> sums: array<vec4<f32>>;

@compute @workgroup_size(256, 1, 1)
fn add_band(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    // Stride over the band: the dispatch is capped at 65535 workgroups
    let stride = groups.x * 256u;
    for (var i = gid.x; i < band.count; i += stride) {
        let sample = tile[i].xyz;
        var total = sample;
        if band.overwrite == 0u {
            total = sums[band.offset + i].xyz + sample;
        }
        sums[band.offset + i] = vec4<f32>(total, 1.0);
    }
}
