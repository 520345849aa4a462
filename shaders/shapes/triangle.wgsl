// One triangle: vertices shape_data[data_offset + 0..3].xyz, and with
// FLAG_SMOOTH per-vertex normals at data_offset + 3..6. Watertight (Woop,
// Benthin and Wald, JCGT 2013) with a top-left rule for edge functions that
// are exactly 0, in place of their f64 fallback. An open surface, part 0.
// Twin: src/shapes/triangle.rs (its module doc explains why this is watertight
// and why the tie rule gives each shared edge to exactly one triangle).

fn triangle_max_axis(v: vec3<f32>) -> u32 {
    let a = abs(v);
    if a.x > a.y {
        if a.x > a.z {
            return 0u;
        }
        return 2u;
    } else if a.y > a.z {
        return 1u;
    }
    return 2u;
}

fn triangle_edge_owns(dx: f32, dy: f32) -> bool {
    return dy > 0.0 || (dy == 0.0 && dx < 0.0);
}

fn intersect_triangle(o: vec3<f32>, d: vec3<f32>, data_offset: u32) -> HitList {
    var hits: HitList;
    hits.count = 0u;
    let a = shape_data[data_offset].xyz;
    let b = shape_data[data_offset + 1u].xyz;
    let c = shape_data[data_offset + 2u].xyz;
    hit_list_insert(&hits, triangle_hit(o, d, a, b, c), hit_tag(0u, HIT_OPEN));
    return hits;
}

// The t at which the ray crosses the triangle (a, b, c), or NO_HIT (also the
// meshes' triangle test)
fn triangle_hit(o: vec3<f32>, d: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    let miss = NO_HIT;
    // Translate the vertices to the ray origin
    let p0t = a - o;
    let p1t = b - o;
    let p2t = c - o;
    // Permute the axes so that the ray travels mostly along z
    let kz = triangle_max_axis(d);
    if d[kz] == 0.0 {
        return miss;
    }
    let kx = (kz + 1u) % 3u;
    let ky = (kx + 1u) % 3u;
    let dp = vec3<f32>(d[kx], d[ky], d[kz]);
    var p0 = vec3<f32>(p0t[kx], p0t[ky], p0t[kz]);
    var p1 = vec3<f32>(p1t[kx], p1t[ky], p1t[kz]);
    var p2 = vec3<f32>(p2t[kx], p2t[ky], p2t[kz]);
    // Shear the vertices so that the ray runs along +z (z is scaled later, only on a hit)
    let sx = -dp.x / dp.z;
    let sy = -dp.y / dp.z;
    let sz = 1.0 / dp.z;
    p0.x += sx * p0.z;
    p0.y += sy * p0.z;
    p1.x += sx * p1.z;
    p1.y += sy * p1.z;
    p2.x += sx * p2.z;
    p2.y += sy * p2.z;
    // Compute the edge functions, twice the signed areas of the origin with each edge
    let e0 = p1.x * p2.y - p1.y * p2.x;
    let e1 = p2.x * p0.y - p2.y * p0.x;
    let e2 = p0.x * p1.y - p0.y * p1.x;
    // Reject when the origin is strictly inside one edge and strictly outside another
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return miss;
    }
    let det = e0 + e1 + e2;
    if det == 0.0 {
        return miss;
    }
    // Break ties on edges through the origin by the top-left rule, orientation normalised
    let s = select(-1.0, 1.0, det > 0.0);
    if e0 == 0.0 && !triangle_edge_owns(s * (p2.x - p1.x), s * (p2.y - p1.y)) {
        return miss;
    }
    if e1 == 0.0 && !triangle_edge_owns(s * (p0.x - p2.x), s * (p0.y - p2.y)) {
        return miss;
    }
    if e2 == 0.0 && !triangle_edge_owns(s * (p1.x - p0.x), s * (p1.y - p0.y)) {
        return miss;
    }
    // Interpolate the scaled z distances with the edge functions to find t
    p0.z *= sz;
    p1.z *= sz;
    p2.z *= sz;
    let t_scaled = e0 * p0.z + e1 * p1.z + e2 * p2.z;
    return t_scaled / det;
}

fn triangle_surface(p: vec3<f32>, data_offset: u32) -> ShapeSurface {
    return triangle_surface_of(p, shape_data[data_offset].xyz, shape_data[data_offset + 1u].xyz,
        shape_data[data_offset + 2u].xyz);
}

fn triangle_surface_of(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> ShapeSurface {
    // Compute the geometric normal; the vertex order sets its side
    let n_g = cross(b - a, c - a);
    let nn = dot(n_g, n_g);
    // Project the point onto the triangle's plane
    let on_plane = p - (dot(n_g, p - a) / nn) * n_g;
    return ShapeSurface(on_plane, n_g);
}

fn triangle_shading_normal(p: vec3<f32>, data_offset: u32, flags: u32, n_g: vec3<f32>) -> vec3<f32> {
    if (flags & FLAG_SMOOTH) == 0u {
        return n_g;
    }
    let a = shape_data[data_offset].xyz;
    let b = shape_data[data_offset + 1u].xyz;
    let c = shape_data[data_offset + 2u].xyz;
    return triangle_blend_normal(p, a, b, c, shape_data[data_offset + 3u].xyz, shape_data[data_offset + 4u].xyz,
        shape_data[data_offset + 5u].xyz, n_g);
}

fn triangle_weights(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, n_g: vec3<f32>) -> vec3<f32> {
    let nn = dot(n_g, n_g);
    let w_a = dot(cross(c - b, p - b), n_g) / nn;
    let w_b = dot(cross(a - c, p - c), n_g) / nn;
    return vec3<f32>(w_a, w_b, 1.0 - w_a - w_b);
}

fn triangle_uv(p: vec3<f32>, data_offset: u32) -> vec2<f32> {
    let a = shape_data[data_offset].xyz;
    let b = shape_data[data_offset + 1u].xyz;
    let c = shape_data[data_offset + 2u].xyz;
    let w = triangle_weights(p, a, b, c, cross(b - a, c - a));
    return vec2<f32>(w.y, w.z);
}

fn triangle_blend_normal(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, n_a: vec3<f32>, n_b: vec3<f32>,
    n_c: vec3<f32>, n_g: vec3<f32>) -> vec3<f32> {
    // Interpolate the vertex normals
    let w = triangle_weights(p, a, b, c, n_g);
    let n_s = w.x * n_a + w.y * n_b + w.z * n_c;
    // Turn the shading normal to the geometric side, falling back to n_g where it vanishes
    if dot(n_s, n_s) == 0.0 {
        return n_g;
    }
    return select(n_s, -n_s, dot(n_s, n_g) < 0.0);
}
