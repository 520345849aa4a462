// The cone over 0 <= y <= 1. Twin: src/shapes/cone.rs.
// Radius r(y) = r0 + (r1 - r0) y with r0 = params.x, r1 = params.y. Parts: 0
// the side, 1 the cap at y = 0, 2 the cap at y = 1 (where that radius is not
// 0). The solid's span along the ray is the overlap of the span inside the
// side (on the nappe r >= 0) and the span between the cap planes, so its
// crossings alternate by construction, even at the rims and the apex.

fn intersect_cone(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>, flags: u32) -> HitList {
    let r0 = params.x;
    let r1 = params.y;
    let k = r1 - r0;
    // Compute the side quadratic x^2 + z^2 - r(y)^2 (half-b form), with the
    // radius at the origin's height and its rate along the ray
    let ro = r0 + k * o.y;
    let rd = k * d.y;
    let a = d.x * d.x + d.z * d.z - rd * rd;
    let half_b = o.x * d.x + o.z * d.z - ro * rd;
    let c = o.x * o.x + o.z * o.z - ro * ro;
    // Compute the discriminant by Lagrange's identity for the form
    // x^2 + z^2 - r^2: half_b^2 - a c = w1^2 + w2^2 - w3^2 with
    // w = (x, z, r) x (dx, dz, dr), which keeps its digits for distant rays
    let w1 = o.z * rd - ro * d.z;
    let w2 = ro * d.x - o.x * rd;
    let w3 = o.x * d.z - o.z * d.x;
    var disc = w1 * w1 + w2 * w2 - w3 * w3;
    // Find the span of t inside the side on the nappe r >= 0 (empty when in > out)
    var side_in = T_FAR;
    var side_out = -T_FAR;
    if a > 0.0 {
        // A ray shallower than the side is inside between the roots, all on
        // one nappe: keep the span if r >= 0 midway
        let roots = quadratic_roots(a, half_b, c, disc);
        if roots.found {
            let t_mid = 0.5 * (roots.t0 + roots.t1);
            if ro + t_mid * rd >= 0.0 {
                side_in = roots.t0;
                side_out = roots.t1;
            }
        }
    } else if a < 0.0 {
        // A ray steeper than the side is inside each nappe beyond one root,
        // so it has real roots (rounding can push disc below 0 for a ray
        // through the apex); keep the end where r >= 0: the later one if r
        // grows along the ray
        disc = max(disc, 0.0);
        let roots = quadratic_roots(a, half_b, c, disc);
        if roots.found {
            if rd > 0.0 {
                side_in = roots.t1;
                side_out = T_FAR;
            } else {
                side_in = -T_FAR;
                side_out = roots.t0;
            }
        }
    } else if half_b != 0.0 {
        // A ray parallel to a generator crosses the side once, where
        // 2 half_b t + c changes sign; keep the half-line if r >= 0 there
        let t_lin = -c / (2.0 * half_b);
        if ro + t_lin * rd >= 0.0 {
            if half_b > 0.0 {
                side_in = -T_FAR;
                side_out = t_lin;
            } else {
                side_in = t_lin;
                side_out = T_FAR;
            }
        }
    }
    // Find the span of t between the cap planes y = 0 and y = 1; a pointed
    // end is the apex, part of the side
    let base_part = select(0u, 1u, r0 > 0.0);
    let top_part = select(0u, 2u, r1 > 0.0);
    let slab = cap_slab(o.y, d.y, 0.0, 1.0, base_part, top_part);
    let cap_in = slab.t_in;
    let cap_out = slab.t_out;
    let cap_in_part = slab.part_in;
    let cap_out_part = slab.part_out;
    // List the crossings
    var hits: HitList;
    if (flags & FLAG_OPEN) != 0u {
        insert_open_span(&hits, side_in, side_out, cap_in, cap_out);
    } else {
        insert_capped_span(&hits, side_in, side_out, cap_in, cap_out, cap_in_part, cap_out_part);
    }
    return hits;
}

fn cone_uv(p: vec3<f32>, part: u32, params: vec4<f32>) -> vec2<f32> {
    if part == 0u {
        return vec2<f32>(longitude(p), p.y);
    }
    return disk_uv(p, select(params.y, params.x, part == 1u));
}

fn cone_surface(p: vec3<f32>, part: u32, params: vec4<f32>) -> ShapeSurface {
    if part == 1u {
        return ShapeSurface(vec3<f32>(p.x, 0.0, p.z), vec3<f32>(0.0, -1.0, 0.0));
    }
    if part == 2u {
        return ShapeSurface(vec3<f32>(p.x, 1.0, p.z), vec3<f32>(0.0, 1.0, 0.0));
    }
    let r0 = params.x;
    let k = params.y - r0;
    // Clamp the height to the cone's, where the radius is not negative
    let y = clamp(p.y, 0.0, 1.0);
    let r = r0 + k * y;
    // Project radially onto the side (the slope |k| <= 1 keeps this well
    // conditioned); a point on the axis is the apex and stays
    let len = sqrt(p.x * p.x + p.z * p.z);
    var scale = 1.0;
    if len > 0.0 {
        scale = r / len;
    }
    let x = p.x * scale;
    let z = p.z * scale;
    // Take the halved gradient; within 1e-10 of the apex it vanishes (and
    // its direction is noise), so use the axis out through the apex there
    var n = vec3<f32>(x, -k * r, z);
    if dot(n, n) < 1.0e-20 {
        n = vec3<f32>(0.0, select(-1.0, 1.0, k < 0.0), 0.0);
    }
    return ShapeSurface(vec3<f32>(x, y, z), n);
}
