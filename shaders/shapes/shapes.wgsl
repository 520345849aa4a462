// Hit lists and dispatch on the shape kind tag. Twin: src/shapes/mod.rs.
//
// A sum of two products and a third term, x * x + z * z - k, is written
// (x * x - k) + z * z here and in the Rust twins: lavapipe (Mesa 25)
// reassociates the first form into the second (SPIR-V allows it for
// arithmetic not marked NoContraction, which WGSL cannot ask for), and the
// CPU twin must round alike (see src/shapes/mod.rs).

struct HitList {
    count: u32,
    t: array<f32, MAX_SHAPE_HITS>,
    tag: array<u32, MAX_SHAPE_HITS>,
}

struct ShapeSurface {
    p: vec3<f32>,
    n: vec3<f32>,
}

fn hit_tag(part: u32, kind: u32) -> u32 {
    return (part << 2u) | kind;
}

fn tag_part(tag: u32) -> u32 {
    return (tag & ~HIT_FLIP) >> 2u;
}

fn tag_kind(tag: u32) -> u32 {
    return tag & 3u;
}

// Keeps the list sorted; an equal t goes after the entries already there
// (strict comparison), which keeps leave-then-enter order at tangents. The
// shifts are unrolled (MAX_SHAPE_HITS - 1 = 3 of them) rather than looped:
// lavapipe ends all loops of an invocation after 65535 iterations in total
// (see src/gpu/renderer.rs), and this runs for every crossing of every ray.
fn hit_list_insert(list: ptr<function, HitList>, t: f32, tag: u32) {
    if t <= 0.0 {
        return;
    }
    // Find where t goes, shifting later entries up (the last falls off when full)
    var i = (*list).count;
    if i == MAX_SHAPE_HITS {
        if t >= (*list).t[MAX_SHAPE_HITS - 1u] {
            return;
        }
        i = MAX_SHAPE_HITS - 1u;
    } else {
        (*list).count += 1u;
    }
    if i > 0u && (*list).t[i - 1u] > t {
        (*list).t[i] = (*list).t[i - 1u];
        (*list).tag[i] = (*list).tag[i - 1u];
        i -= 1u;
    }
    if i > 0u && (*list).t[i - 1u] > t {
        (*list).t[i] = (*list).t[i - 1u];
        (*list).tag[i] = (*list).tag[i - 1u];
        i -= 1u;
    }
    if i > 0u && (*list).t[i - 1u] > t {
        (*list).t[i] = (*list).t[i - 1u];
        (*list).tag[i] = (*list).tag[i - 1u];
        i -= 1u;
    }
    (*list).t[i] = t;
    (*list).tag[i] = tag;
}

// The capped quadrics' span logic (twins of src/shapes/mod.rs).
struct CapSlab {
    t_in: f32,
    t_out: f32,
    part_in: u32,
    part_out: u32,
}

fn cap_slab(oy: f32, dy: f32, lo: f32, hi: f32, lo_part: u32, hi_part: u32) -> CapSlab {
    if dy != 0.0 {
        let t_lo = (lo - oy) / dy;
        let t_hi = (hi - oy) / dy;
        if dy > 0.0 {
            return CapSlab(t_lo, t_hi, lo_part, hi_part);
        }
        return CapSlab(t_hi, t_lo, hi_part, lo_part);
    }
    if oy > lo && oy < hi {
        return CapSlab(-T_FAR, T_FAR, lo_part, hi_part);
    }
    return CapSlab(T_FAR, -T_FAR, lo_part, hi_part);
}

fn insert_capped_span(
    hits: ptr<function, HitList>,
    side_in: f32,
    side_out: f32,
    cap_in: f32,
    cap_out: f32,
    cap_in_part: u32,
    cap_out_part: u32,
) {
    // Keep the later start and the earlier end, tagged by the part they come from
    let t_in = max(side_in, cap_in);
    let t_out = min(side_out, cap_out);
    if t_in < t_out {
        let part_in = select(cap_in_part, 0u, side_in >= cap_in);
        let part_out = select(cap_out_part, 0u, side_out <= cap_out);
        hit_list_insert(hits, t_in, hit_tag(part_in, HIT_ENTER));
        hit_list_insert(hits, t_out, hit_tag(part_out, HIT_LEAVE));
    }
}

fn insert_open_span(hits: ptr<function, HitList>, side_in: f32, side_out: f32, cap_in: f32, cap_out: f32) {
    // Keep each root of the surface that lies between the cap planes
    if side_in <= side_out {
        if side_in > -T_FAR && side_in >= cap_in && side_in <= cap_out {
            hit_list_insert(hits, side_in, hit_tag(0u, HIT_OPEN));
        }
        if side_out < T_FAR && side_out >= cap_in && side_out <= cap_out {
            hit_list_insert(hits, side_out, hit_tag(0u, HIT_OPEN));
        }
    }
}

// A ray moved along its line to its closest approach to the origin: oc = o + t_c d.
struct NearOrigin {
    t_c: f32,
    oc: vec3<f32>,
}

// Formed plainly, t_c d rounds to an ulp of |o| (a thousandth of the shape's
// size from 10^4 sizes away), and devices may split fma; so t_c and d are
// split into 12-bit halves, whose four products are exact, and o + t_hi d_hi
// cancels exactly. Twin of src/shapes/mod.rs (see its doc).
fn ray_near_origin(o: vec3<f32>, d: vec3<f32>, len2: f32) -> NearOrigin {
    let t_c = -dot(o, d) / len2;
    let t_hi = high_bits(vec3<f32>(t_c)).x;
    let t_lo = t_c - t_hi;
    let d_hi = high_bits(d);
    let d_lo = d - d_hi;
    let oc = (o + t_hi * d_hi) + ((t_hi * d_lo + t_lo * d_hi) + t_lo * d_lo);
    return NearOrigin(t_c, oc);
}

// x with the low 12 of its 23 mantissa bits cleared, so products of two such
// numbers are exact; masking cannot be undone by fusing or reordering
fn high_bits(x: vec3<f32>) -> vec3<f32> {
    return bitcast<vec3<f32>>(bitcast<vec3<u32>>(x) & vec3<u32>(0xFFFFF000u));
}

// A world-space ray in a primitive's object space: the origin as a point,
// the direction as a vector, not renormalised.
struct ObjectRay {
    o: vec3<f32>,
    d: vec3<f32>,
}

fn object_ray(prim: u32, ray: Ray) -> ObjectRay {
    let m = primitives[prim].object_from_world;
    let o = transform_point(m, ray.origin);
    let d = transform_vector(m, ray.direction);
    return ObjectRay(o, d);
}

// The code that depends on the shape kinds (closest_hit and any_hit with one
// loop per kind, the dispatch of shape_surface and shading_normal) is
// generated per scene by src/gpu/shader.rs, for the kinds the scene holds
// only: drivers that run every branch under a mask (lavapipe) would otherwise
// pay for every shape's code on every test.
