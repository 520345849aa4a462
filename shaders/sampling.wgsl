// Deterministic sample positions inside a pixel. Twin: src/sampling.rs.

fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn hash_to_unit(h: u32) -> f32 {
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

fn strata(spp: u32) -> vec2<u32> {
    var nx = 1u;
    while nx * nx < spp {
        nx += 1u;
    }
    let ny = (spp + nx - 1u) / nx;
    return vec2<u32>(nx, ny);
}

fn sample_offset(x: u32, y: u32, s: u32, spp: u32) -> vec2<f32> {
    if spp <= 1u {
        return vec2<f32>(0.5, 0.5);
    }
    // Hash the pixel and sample index into two independent numbers
    let seed = pcg_hash(x ^ pcg_hash(y ^ pcg_hash(s)));
    let h0 = pcg_hash(seed);
    let h1 = pcg_hash(h0);
    // Place the sample in its stratum
    let n = strata(spp);
    let cx = s % n.x;
    let cy = s / n.x;
    let u = (f32(cx) + hash_to_unit(h0)) / f32(n.x);
    let v = (f32(cy) + hash_to_unit(h1)) / f32(n.y);
    return vec2<f32>(u, v);
}

fn lens_sample(x: u32, y: u32, s: u32, spp: u32) -> vec2<f32> {
    if spp <= 1u {
        return vec2<f32>(0.0, 0.0);
    }
    let seed = pcg_hash(x ^ pcg_hash(y ^ pcg_hash(s ^ LENS_STREAM)));
    let h0 = pcg_hash(seed);
    let h1 = pcg_hash(h0);
    let r = sqrt(hash_to_unit(h0));
    let angle = 2.0 * PI * hash_to_unit(h1);
    return vec2<f32>(r * cos(angle), r * sin(angle));
}

fn shading_seed(x: u32, y: u32, s: u32) -> u32 {
    return pcg_hash(x ^ pcg_hash(y ^ pcg_hash(s ^ SHADING_STREAM)));
}
