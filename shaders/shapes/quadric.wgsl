// The general quadric, optionally clipped to a box. Twin: src/shapes/quadric.rs.
//
// f = A x^2 + B y^2 + C z^2 + D xy + E xz + F yz + G x + H y + I z + J, inside
// where f < 0. Shape data: shape_data[data_offset + 0] = (A, B, C, D),
// + 1 = (E, F, G, H), + 2 = (I, J, 0, 0), and when FLAG_CLIPPED + 3 = box min,
// + 4 = box max. Parts: 0 the quadric, 1..6 the box faces -x, +x, -y, +y,
// -z, +z. See the Rust twin's module doc for the algorithm and the reasons
// behind each numerical safeguard.

// Relative size below which a or half_b is rounding noise of its own terms
const QUADRIC_NOISE: f32 = 1.0 / 1048576.0;

fn quadric_apply(c0: vec4<f32>, c1: vec4<f32>, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(
        c0.x * p.x + 0.5 * (c0.w * p.y + c1.x * p.z),
        c0.y * p.y + 0.5 * (c0.w * p.x + c1.y * p.z),
        c0.z * p.z + 0.5 * (c1.x * p.x + c1.y * p.y),
    );
}

fn quadric_linear(c1: vec4<f32>, c2: vec4<f32>) -> vec3<f32> {
    return vec3<f32>(c1.z, c1.w, c2.x);
}

fn quadric_value(c0: vec4<f32>, c1: vec4<f32>, c2: vec4<f32>, p: vec3<f32>) -> f32 {
    return dot(p, quadric_apply(c0, c1, p) + quadric_linear(c1, c2)) + c2.y;
}

fn quadric_half_slope(c0: vec4<f32>, c1: vec4<f32>, c2: vec4<f32>, p: vec3<f32>, d: vec3<f32>) -> f32 {
    return dot(d, quadric_apply(c0, c1, p) + 0.5 * quadric_linear(c1, c2));
}

fn quadric_gradient(c0: vec4<f32>, c1: vec4<f32>, c2: vec4<f32>, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(
        2.0 * c0.x * p.x + c0.w * p.y + c1.x * p.z + c1.z,
        2.0 * c0.y * p.y + c0.w * p.x + c1.y * p.z + c1.w,
        2.0 * c0.z * p.z + c1.x * p.x + c1.y * p.y + c2.x,
    );
}

// The root t polished by solving the quadratic again re-centred on o + t d,
// only where that point is nearer the object origin than base_mag
fn quadric_polish_root(
    c0: vec4<f32>,
    c1: vec4<f32>,
    c2: vec4<f32>,
    o: vec3<f32>,
    d: vec3<f32>,
    a: f32,
    t: f32,
    base_mag: f32,
) -> f32 {
    let p = o + t * d;
    if max_component(abs(p)) >= base_mag {
        return t;
    }
    let half_b = quadric_half_slope(c0, c1, c2, p, d);
    let c = quadric_value(c0, c1, c2, p);
    let disc = half_b * half_b - a * c;
    if disc < 0.0 {
        // disc < 0 needs a c > half_b^2 >= 0, so a != 0 here
        return t - half_b / a;
    }
    let sign = select(-1.0, 1.0, half_b >= 0.0);
    let q = -(half_b + sign * sqrt(disc));
    if q == 0.0 {
        return t;
    }
    return t + c / q;
}

fn quadric_report_interval(
    hits: ptr<function, HitList>,
    inside: vec2<f32>,
    box_near: f32,
    part_near: u32,
    box_far: f32,
    part_far: u32,
) {
    // Take the later start and the earlier end, and whose surface each is on
    var start = inside.x;
    var part_start = 0u;
    if box_near > inside.x {
        start = box_near;
        part_start = part_near;
    }
    var end = inside.y;
    var part_end = 0u;
    if box_far < inside.y {
        end = box_far;
        part_end = part_far;
    }
    // Report what is left, in order (insert keeps equal t in insertion order)
    if start <= end {
        if start > -T_FAR && start < T_FAR {
            hit_list_insert(hits, start, hit_tag(part_start, HIT_ENTER));
        }
        if end < T_FAR {
            hit_list_insert(hits, end, hit_tag(part_end, HIT_LEAVE));
        }
    }
}

fn intersect_quadric(o: vec3<f32>, d: vec3<f32>, data_offset: u32, flags: u32) -> HitList {
    let c0 = shape_data[data_offset];
    let c1 = shape_data[data_offset + 1u];
    let c2 = shape_data[data_offset + 2u];
    // Compute the ray's quadratic a t^2 + 2 half_b t + c, and the magnitude
    // of the terms of a and half_b (their rounding noise scale)
    let a = dot(d, quadric_apply(c0, c1, d));
    let a_mag = dot(abs(d), quadric_apply(abs(c0), abs(c1), abs(d)));
    let half_b = quadric_half_slope(c0, c1, c2, o, d);
    let half_b_mag = dot(abs(d), quadric_apply(abs(c0), abs(c1), abs(o)) + 0.5 * abs(quadric_linear(c1, c2)));
    let c = quadric_value(c0, c1, c2, o);
    // Find the ray's inside-intervals of {f < 0} (an empty one has start > end)
    var inside0 = vec2<f32>(T_FAR, -T_FAR);
    var inside1 = vec2<f32>(T_FAR, -T_FAR);
    // Solve the quadratic unless a is rounding noise of its terms or so
    // small that the vertex -half_b / a lies beyond T_FAR
    if abs(a) > QUADRIC_NOISE * a_mag && abs(a) > abs(half_b) * (1.0 / T_FAR) {
        // Re-centre on the parabola's vertex when it is nearer the object
        // origin than o (Ray Tracing Gems ch. 7, generalised)
        let t_vertex = -half_b / a;
        let p_vertex = o + t_vertex * d;
        var t_base = 0.0;
        var o_base = o;
        if max_component(abs(p_vertex)) < max_component(abs(o)) {
            t_base = t_vertex;
            o_base = p_vertex;
        }
        let half_b_base = quadric_half_slope(c0, c1, c2, o_base, d);
        let c_base = quadric_value(c0, c1, c2, o_base);
        let roots = solve_quadratic(a, half_b_base, c_base);
        if roots.found {
            // Polish each root where it lies, then keep them ordered and finite
            let r0 = quadric_polish_root(c0, c1, c2, o, d, a, t_base + roots.t0, max_component(abs(o_base)));
            let r1 = quadric_polish_root(c0, c1, c2, o, d, a, t_base + roots.t1, max_component(abs(o_base)));
            let t0 = clamp(min(r0, r1), -T_FAR, T_FAR);
            let t1 = clamp(max(r0, r1), -T_FAR, T_FAR);
            // Inside between the roots when f opens upward, outside them otherwise
            if a > 0.0 {
                inside0 = vec2<f32>(t0, t1);
            } else {
                inside0 = vec2<f32>(-T_FAR, t0);
                inside1 = vec2<f32>(t1, T_FAR);
            }
        } else if a < 0.0 {
            inside0 = vec2<f32>(-T_FAR, T_FAR);
        }
    } else if abs(half_b) > QUADRIC_NOISE * half_b_mag {
        // Degenerate direction, f linear along the ray: one root, inside on
        // the side where f decreases
        let r = clamp(
            quadric_polish_root(c0, c1, c2, o, d, 0.0, -c / (2.0 * half_b), max_component(abs(o))),
            -T_FAR,
            T_FAR,
        );
        if half_b < 0.0 {
            inside0 = vec2<f32>(r, T_FAR);
        } else {
            inside0 = vec2<f32>(-T_FAR, r);
        }
    } else if c < 0.0 {
        // f constant along the ray: inside everywhere or nowhere
        inside0 = vec2<f32>(-T_FAR, T_FAR);
    }
    // Clip to the box by the slab method, naming the face of each bound;
    // a direction component too small to divide by (|d| T_FAR below the
    // distance to the slab) means the ray is parallel to that slab
    var box_near = -T_FAR;
    var box_far = T_FAR;
    var part_near = 0u;
    var part_far = 0u;
    if (flags & FLAG_CLIPPED) != 0u {
        let lo = shape_data[data_offset + 3u].xyz;
        let hi = shape_data[data_offset + 4u].xyz;
        for (var axis = 0u; axis < 3u; axis++) {
            let gap = max(abs(lo[axis] - o[axis]), abs(hi[axis] - o[axis]));
            if abs(d[axis]) <= gap * (1.0 / T_FAR) {
                if o[axis] < lo[axis] || o[axis] > hi[axis] {
                    box_near = T_FAR;
                    box_far = -T_FAR;
                }
            } else {
                let t_lo = (lo[axis] - o[axis]) / d[axis];
                let t_hi = (hi[axis] - o[axis]) / d[axis];
                let face_lo = 2u * axis + 1u;
                var t_in = t_lo;
                var t_out = t_hi;
                var face_in = face_lo;
                var face_out = face_lo + 1u;
                if d[axis] < 0.0 {
                    t_in = t_hi;
                    t_out = t_lo;
                    face_in = face_lo + 1u;
                    face_out = face_lo;
                }
                if t_in > box_near {
                    box_near = t_in;
                    part_near = face_in;
                }
                if t_out < box_far {
                    box_far = t_out;
                    part_far = face_out;
                }
            }
        }
    }
    // Report the ends of each inside-interval within the box
    var hits: HitList;
    quadric_report_interval(&hits, inside0, box_near, part_near, box_far, part_far);
    quadric_report_interval(&hits, inside1, box_near, part_near, box_far, part_far);
    return hits;
}

fn quadric_surface(p: vec3<f32>, part: u32, data_offset: u32) -> ShapeSurface {
    let c0 = shape_data[data_offset];
    let c1 = shape_data[data_offset + 1u];
    let c2 = shape_data[data_offset + 2u];
    if part == 0u {
        // Project onto f = 0 by one Newton step along the gradient (see the
        // Rust twin); at a singular point the gradient vanishes: no step
        let g = quadric_gradient(c0, c1, c2, p);
        let gg = dot(g, g);
        var on_surface = p;
        if gg > 0.0 {
            on_surface = p - (quadric_value(c0, c1, c2, p) / gg) * g;
        }
        // Where the normal is undefined (exactly at a singular point), any
        // direction beats the NaN that normalising zero would give
        var n = quadric_gradient(c0, c1, c2, on_surface);
        if dot(n, n) == 0.0 {
            n = vec3<f32>(0.0, 1.0, 0.0);
        }
        return ShapeSurface(on_surface, n);
    }
    // Snap the point onto its box face
    let axis = (part - 1u) / 2u;
    var on_face = p;
    var n = vec3<f32>(0.0);
    if (part - 1u) % 2u == 0u {
        on_face[axis] = shape_data[data_offset + 3u][axis];
        n[axis] = -1.0;
    } else {
        on_face[axis] = shape_data[data_offset + 4u][axis];
        n[axis] = 1.0;
    }
    return ShapeSurface(on_face, n);
}
