// Procedural colour patterns, evaluated in the object space of the surface
// they colour. Twin: src/texture.rs (the patterns, the noise and the record
// layout are described there).

// Whether the program holds pattern kind `kind`: PATTERN_KINDS is generated
// per scene (src/gpu/shader.rs), so the branches of the kinds a scene does
// not use fold away before the driver compiles them.
fn has_pattern(kind: u32) -> bool {
    return (PATTERN_KINDS & (1u << kind)) != 0u;
}

fn fade(t: f32) -> f32 {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

fn lattice_hash(x: i32, y: i32, z: i32, seed: u32) -> u32 {
    var h = seed ^ (bitcast<u32>(x) * 0x8da6b343u) ^ (bitcast<u32>(y) * 0xd8163841u) ^ (bitcast<u32>(z) * 0xcb1ab31fu);
    h ^= h >> 16u;
    h *= 0x85ebca6bu;
    h ^= h >> 13u;
    h *= 0xc2b2ae35u;
    h ^= h >> 16u;
    return h;
}

fn gradient_dot(h: u32, x: f32, y: f32, z: f32) -> f32 {
    let k = h & 15u;
    var u = select(y, x, k < 8u);
    var v = z;
    if k < 4u {
        v = y;
    } else if k == 12u || k == 14u {
        v = x;
    }
    u = select(-u, u, (k & 1u) == 0u);
    v = select(-v, v, (k & 2u) == 0u);
    return u + v;
}

fn noise(q: vec3<f32>, seed: u32) -> f32 {
    let cell = floor(q);
    let f = q - cell;
    let c = vec3<i32>(cell);
    let c1 = c + vec3<i32>(1);
    let n000 = gradient_dot(lattice_hash(c.x, c.y, c.z, seed), f.x, f.y, f.z);
    let n100 = gradient_dot(lattice_hash(c1.x, c.y, c.z, seed), f.x - 1.0, f.y, f.z);
    let n010 = gradient_dot(lattice_hash(c.x, c1.y, c.z, seed), f.x, f.y - 1.0, f.z);
    let n110 = gradient_dot(lattice_hash(c1.x, c1.y, c.z, seed), f.x - 1.0, f.y - 1.0, f.z);
    let n001 = gradient_dot(lattice_hash(c.x, c.y, c1.z, seed), f.x, f.y, f.z - 1.0);
    let n101 = gradient_dot(lattice_hash(c1.x, c.y, c1.z, seed), f.x - 1.0, f.y, f.z - 1.0);
    let n011 = gradient_dot(lattice_hash(c.x, c1.y, c1.z, seed), f.x, f.y - 1.0, f.z - 1.0);
    let n111 = gradient_dot(lattice_hash(c1.x, c1.y, c1.z, seed), f.x - 1.0, f.y - 1.0, f.z - 1.0);
    let u = fade(f.x);
    let v = fade(f.y);
    let w = fade(f.z);
    let nx00 = n000 + u * (n100 - n000);
    let nx10 = n010 + u * (n110 - n010);
    let nx01 = n001 + u * (n101 - n001);
    let nx11 = n011 + u * (n111 - n011);
    let ny0 = nx00 + v * (nx10 - nx00);
    let ny1 = nx01 + v * (nx11 - nx01);
    return ny0 + w * (ny1 - ny0);
}

fn turbulence(q: vec3<f32>, octaves: u32, seed: u32) -> f32 {
    var sum = 0.0;
    var scale = 1.0;
    for (var i = 0u; i < min(octaves, MAX_OCTAVES); i++) {
        sum += abs(noise(q * scale, seed)) / scale;
        scale *= 2.0;
    }
    return sum;
}

fn triangle_wave(x: f32) -> f32 {
    return 1.0 - abs(2.0 * (x - floor(x)) - 1.0);
}

fn parity(x: f32) -> f32 {
    return f32(i32(x) & 1);
}

fn pattern_value(kind: u32, q: vec3<f32>, turb: f32, octaves: u32, seed: u32) -> f32 {
    if kind == PATTERN_CHECKER {
        let c = floor(q + vec3<f32>(PATTERN_EDGE));
        return parity(c.x + c.y + c.z);
    }
    if kind == PATTERN_STRIPES {
        return parity(floor(q.x + PATTERN_EDGE));
    }
    if kind == PATTERN_GRADIENT {
        return q.x - floor(q.x);
    }
    if has_pattern(PATTERN_NOISE) && kind == PATTERN_NOISE {
        return clamp(0.5 + 0.5 * noise(q, seed), 0.0, 1.0);
    }
    if has_pattern(PATTERN_MARBLE) && kind == PATTERN_MARBLE {
        return triangle_wave(q.x + turb * turbulence(q, octaves, seed));
    }
    if has_pattern(PATTERN_WOOD) {
        return triangle_wave(sqrt(q.x * q.x + q.y * q.y) + turb * turbulence(q, octaves, seed));
    }
    return 0.0;
}

fn image_uv(map: u32, q: vec3<f32>) -> vec2<f32> {
    if map == MAP_SPHERICAL {
        return spherical_uv(q);
    }
    if map == MAP_CYLINDRICAL {
        return vec2<f32>(longitude(q), q.y);
    }
    return q.xy;
}

fn wrap_texel(i: i32, n: i32, wrap: u32) -> i32 {
    if wrap == WRAP_CLAMP {
        return clamp(i, 0, n - 1);
    }
    if wrap == WRAP_MIRROR {
        let period = 2 * n;
        let m = ((i % period) + period) % period;
        return select(m, period - 1 - m, m >= n);
    }
    return ((i % n) + n) % n;
}

fn texel(w: vec4<u32>, wrap: u32, x: i32, y: i32) -> vec3<f32> {
    let width = i32(w.y);
    let height = i32(w.z);
    let tx = wrap_texel(x, width, wrap);
    let ty = wrap_texel(y, height, wrap);
    let t = texels[w.x + u32(ty * width + tx)];
    let r = t & 255u;
    let g = (t >> 8u) & 255u;
    let b = (t >> 16u) & 255u;
    return vec3<f32>(
        texture_data[w.w + (r >> 2u)][r & 3u],
        texture_data[w.w + (g >> 2u)][g & 3u],
        texture_data[w.w + (b >> 2u)][b & 3u],
    );
}

fn image_color(w: vec4<u32>, options: u32, u: f32, v: f32) -> vec3<f32> {
    let wrap = (options >> 4u) & 15u;
    let filtering = (options >> 8u) & 15u;
    let x = u * f32(w.y);
    let y = (1.0 - v) * f32(w.z);
    if filtering == FILTER_NEAREST {
        return texel(w, wrap, i32(floor(x)), i32(floor(y)));
    }
    let xc = x - 0.5;
    let yc = y - 0.5;
    let x0 = floor(xc);
    let y0 = floor(yc);
    let fx = xc - x0;
    let fy = yc - y0;
    let i = i32(x0);
    let j = i32(y0);
    let top = texel(w, wrap, i, j) * (1.0 - fx) + texel(w, wrap, i + 1, j) * fx;
    let bottom = texel(w, wrap, i, j + 1) * (1.0 - fx) + texel(w, wrap, i + 1, j + 1) * fx;
    return top * (1.0 - fy) + bottom * fy;
}

fn pattern_reads_uv(offset: u32) -> bool {
    return (bitcast<u32>(texture_data[offset + 6u].w) & OPTION_READS_UV) != 0u;
}

struct PatternLeaf {
    value: f32,
    color: vec3<f32>,
}

fn pattern_leaf(offset: u32, p: vec3<f32>, uv: vec2<f32>) -> PatternLeaf {
    let m = mat4x4<f32>(texture_data[offset], texture_data[offset + 1u], texture_data[offset + 2u], texture_data[offset + 3u]);
    let word = bitcast<vec4<u32>>(texture_data[offset + 6u]);
    let point = select(p, vec3<f32>(uv, 0.0), (word.w & 15u) == MAP_UV);
    let q = transform_point(m, point);
    let a = texture_data[offset + 4u];
    if has_pattern(PATTERN_IMAGE) && word.x == PATTERN_IMAGE {
        let image_at = image_uv(word.w & 15u, q);
        return PatternLeaf(0.0, image_color(bitcast<vec4<u32>>(texture_data[offset + 7u]), word.w, image_at.x, image_at.y) * a.xyz);
    }
    let b = texture_data[offset + 5u];
    let v = pattern_value(word.x, q, a.w, word.y, word.z);
    return PatternLeaf(v, a.xyz * (1.0 - v) + b.xyz * v);
}

fn pattern_color(offset: u32, p: vec3<f32>, uv: vec2<f32>) -> vec3<f32> {
    let blends = (bitcast<u32>(texture_data[offset + 6u].w) & OPTION_TEXTURES) != 0u;
    let subs = bitcast<vec4<u32>>(texture_data[offset + 7u]);
    var color = vec3<f32>(0.0);
    var value = 0.0;
    for (var i = 0u; i < 3u; i++) {
        var at = offset;
        var weight = 1.0;
        if i > 0u {
            if !blends {
                break;
            }
            weight = select(value, 1.0 - value, i == 1u);
            at = select(subs.y, subs.x, i == 1u);
            if weight == 0.0 {
                continue;
            }
            if at == NO_PATTERN {
                color += weight * texture_data[offset + 3u + i].xyz;
                continue;
            }
        }
        let leaf = pattern_leaf(at, p, uv);
        if i == 0u {
            if !blends {
                return leaf.color;
            }
            value = leaf.value;
        } else {
            color += weight * leaf.color;
        }
    }
    return color;
}

fn environment_radiance(d: vec3<f32>) -> vec3<f32> {
    let env = scene.environment;
    let map = scene.environment_map;
    let x = map.y * d.x - map.z * d.z;
    let z = map.z * d.x + map.y * d.z;
    let u = 0.5 + arctan2(x, -z) / (2.0 * PI);
    let v = 0.5 + arctan2(d.y, sqrt(x * x + z * z)) / PI;
    let w = i32(env.y);
    let h = i32(env.z);
    let fx = u * f32(env.y) - 0.5;
    let fy = (1.0 - v) * f32(env.z) - 0.5;
    let x0 = floor(fx);
    let y0 = floor(fy);
    let tx = fx - x0;
    let ty = fy - y0;
    let i = i32(x0);
    let j = i32(y0);
    let c00 = environment_texel(i, j, w, h);
    let c10 = environment_texel(i + 1, j, w, h);
    let c01 = environment_texel(i, j + 1, w, h);
    let c11 = environment_texel(i + 1, j + 1, w, h);
    let top = c00 * (1.0 - tx) + c10 * tx;
    let bottom = c01 * (1.0 - tx) + c11 * tx;
    return (top * (1.0 - ty) + bottom * ty) * map.x;
}

fn environment_texel(i: i32, j: i32, w: i32, h: i32) -> vec3<f32> {
    let col = ((i % w) + w) % w;
    let row = clamp(j, 0, h - 1);
    return texture_data[scene.environment.x + u32(row * w + col)].xyz;
}
