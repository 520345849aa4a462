// POV-Ray's surface of revolution: x^2 + z^2 = P_j(y - y_j) on each of its
// params.x segments, shape_data[data_offset + 2j] = (a, b, c, d) the cubic in
// the local height and shape_data[data_offset + 2j + 1] = (y_j, y_(j+1), R_j,
// r^2 at y_(j+1)); caps at params.y and params.z unless FLAG_OPEN; params.w
// the largest radius. Parts: 0 the side, 1 the base cap, 2 the top cap.
// Twin: src/shapes/sor.rs (see its module doc for the spline and the method:
// the signs of F = x^2 + z^2 - P sampled at the joints, once each with the
// segment above, and at the critical points of each segment's cubic, every
// change of sign refined by safeguarded Newton).

// How much larger than the largest radius the bounding cylinders are (F >= R^2 / 512 there)
const SOR_BOUND_MARGIN: f32 = 1.0 / 1024.0;
// Iteration cap of the root solves (bisection alone needs 23)
const SOR_MAX_STEPS: u32 = 32u;
// Root tolerance as a fraction of the bounding sphere's radius, about two ulps of |s|
const SOR_ROOT_TOL: f32 = 1.0 / 4194304.0;

fn intersect_sor(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>, flags: u32, data_offset: u32) -> HitList {
    var hits: HitList;
    let count = u32(params.x);
    let closed = (flags & FLAG_OPEN) == 0u;
    // Normalise the direction, remembering its length to give back the caller's t
    let len2 = dot(d, d);
    if len2 == 0.0 || count == 0u {
        return hits;
    }
    let len = sqrt(len2);
    let u = d / len;
    // Move the origin to the closest approach to the object origin, keeping
    // the digits of the shape's scale (see ray_near_origin); an error in t_c
    // only slides the origin along the line
    let near = ray_near_origin(o, d, len2);
    let t_c = near.t_c;
    let oc = near.oc;
    // Clip the line to the bounding sphere, s in [-h, h]
    let radius = params.w * (1.0 + SOR_BOUND_MARGIN);
    let y_far = max(abs(params.y), abs(params.z));
    let bound2 = radius * radius + y_far * y_far;
    let h2 = bound2 - dot(oc, oc);
    if h2 <= 0.0 {
        return hits;
    }
    let h = sqrt(h2);
    // Clip it to the bounding cylinder (a vertical line is inside it or not)
    let q2 = u.x * u.x + u.z * u.z;
    let e_r = oc.x * u.x + oc.z * u.z;
    let q0 = oc.x * oc.x + oc.z * oc.z;
    var cyl_in = -h;
    var cyl_out = h;
    if q2 > 0.0 {
        let roots = solve_quadratic(q2, e_r, q0 - radius * radius);
        if !roots.found {
            return hits;
        }
        cyl_in = max(cyl_in, roots.t0);
        cyl_out = min(cyl_out, roots.t1);
    } else if q0 >= radius * radius {
        return hits;
    }
    // Clip it to the slab between the caps and to the ray's origin
    let slab = cap_slab(oc.y, u.y, params.y, params.z, 1u, 2u);
    let s_origin = -t_c * len;
    let s_outside = cyl_in;
    let s_start = max(max(s_outside, slab.t_in), s_origin);
    let s_end = min(cyl_out, slab.t_out);
    if s_start >= s_end {
        return hits;
    }
    let from_origin = s_origin >= max(s_outside, slab.t_in);
    let from_cap = !from_origin && slab.t_in > s_outside;
    let to_cap = slab.t_out <= cyl_out;
    // Take the first sample: the origin's F, a cap's disk test, or outside
    let p_start = oc + s_start * u;
    var j = sor_segment(p_start.y, params, data_offset);
    if from_cap {
        j = select(count - 1u, 0u, u.y > 0.0);
    }
    var inside = false;
    if from_origin {
        inside = sor_implicit(p_start, u, shape_data[data_offset + 2u * j], shape_data[data_offset + 2u * j + 1u].x).x < 0.0;
    } else if from_cap {
        inside = p_start.x * p_start.x + p_start.z * p_start.z < sor_cap_r2(slab.part_in, params, data_offset);
        if inside && closed {
            hit_list_insert(&hits, t_c + s_start / len, hit_tag(slab.part_in, HIT_ENTER));
        }
    }
    let tol = SOR_ROOT_TOL * sqrt(bound2);
    var s_a = s_start;
    loop {
        let seg = shape_data[data_offset + 2u * j];
        let info = shape_data[data_offset + 2u * j + 1u];
        // Find where the ray leaves the segment: at the joint ahead (tested
        // by heights, without dividing by a tiny u.y), or the stretch's end
        let y_end = oc.y + s_end * u.y;
        let up = u.y > 0.0 && j + 1u < count && y_end > info.y;
        let down = u.y < 0.0 && j > 0u && y_end < info.x;
        let last = !(up || down);
        var s_b = s_end;
        var inside_b = false;
        if last {
            // Take the last sample: a cap's disk test, or outside
            if to_cap {
                let p_end = oc + s_end * u;
                inside_b = p_end.x * p_end.x + p_end.z * p_end.z < sor_cap_r2(slab.part_out, params, data_offset);
            }
        } else {
            // Sample the joint once, with the cubic of the segment above it (the half-open rule)
            let y_joint = select(info.x, info.y, up);
            s_b = clamp((y_joint - oc.y) / u.y, s_a, s_end);
            let above = select(j, j + 1u, up);
            let seg_above = shape_data[data_offset + 2u * above];
            let y_above = shape_data[data_offset + 2u * above + 1u].x;
            inside_b = sor_implicit(oc + s_b * u, u, seg_above, y_above).x < 0.0;
        }
        // Skip a piece that stays outside the segment's bounding cylinder
        let r_seg = info.z * (1.0 + SOR_BOUND_MARGIN);
        let skip = !inside && !inside_b && sor_radial_min(oc, u, s_a, s_b) > r_seg * r_seg;
        if !skip {
            // Sample F at the critical points too, so it is monotone between samples
            let crit = sor_critical(oc, u, seg, info.x, s_a, s_b);
            let samples = array<f32, 3>(crit.x, crit.y, s_b);
            var s_prev = s_a;
            var in_prev = inside;
            for (var k = 0u; k < 3u; k++) {
                let s_k = samples[k];
                var in_k = inside_b;
                if k < 2u {
                    if s_k <= s_prev || s_k >= s_b {
                        continue;
                    }
                    in_k = sor_implicit(oc + s_k * u, u, seg, info.x).x < 0.0;
                }
                // Cross the side between two samples of opposite signs
                if in_k != in_prev {
                    let s_neg = select(s_prev, s_k, in_k);
                    let s_pos = select(s_k, s_prev, in_k);
                    let s = sor_root(s_neg, s_pos, oc, u, seg, info.x, tol);
                    var kind = select(HIT_LEAVE, HIT_ENTER, in_k);
                    if !closed {
                        kind = HIT_OPEN;
                    }
                    hit_list_insert(&hits, t_c + s / len, hit_tag(0u, kind));
                }
                s_prev = s_k;
                in_prev = in_k;
            }
        }
        inside = inside_b;
        if last {
            // Leave through the cap the stretch ends on, if inside its disk
            if inside && closed && to_cap {
                hit_list_insert(&hits, t_c + s_end / len, hit_tag(slab.part_out, HIT_LEAVE));
            }
            break;
        }
        // Stop once the list is full: every later crossing would be dropped
        if hits.count == MAX_SHAPE_HITS {
            break;
        }
        s_a = s_b;
        j = select(j - 1u, j + 1u, up);
    }
    return hits;
}

// The segment whose heights [y_j, y_(j+1)) hold y (the half-open rule), by
// bisection; the first below the profile and the last above it
fn sor_segment(y: f32, params: vec4<f32>, data_offset: u32) -> u32 {
    let count = u32(params.x);
    var lo = 0u;
    var hi = count - 1u;
    while lo < hi {
        let mid = (lo + hi + 1u) / 2u;
        if y >= shape_data[data_offset + 2u * mid + 1u].x {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    return lo;
}

// The radius squared of cap part (1 the base, 2 the top)
fn sor_cap_r2(part: u32, params: vec4<f32>, data_offset: u32) -> f32 {
    let count = u32(params.x);
    if part == 1u {
        return shape_data[data_offset].w;
    }
    return shape_data[data_offset + 2u * (count - 1u) + 1u].w;
}

// The value and the derivative along u of F(p) = x^2 + z^2 - P(y - y0)
// (F summed as (x^2 - P) + z^2, the order a GPU compiler may impose: see
// shapes.wgsl)
fn sor_implicit(p: vec3<f32>, u: vec3<f32>, seg: vec4<f32>, y0: f32) -> vec2<f32> {
    let v = p.y - y0;
    let pv = ((seg.x * v + seg.y) * v + seg.z) * v + seg.w;
    let dp = (3.0 * seg.x * v + 2.0 * seg.y) * v + seg.z;
    return vec2<f32>((p.x * p.x - pv) + p.z * p.z, 2.0 * (p.x * u.x + p.z * u.z) - u.y * dp);
}

// The smallest x^2 + z^2 on oc + s u for s in [s_a, s_b]: at the vertex of
// the parabola, or at the end nearer to it (divided only when the vertex lies inside)
fn sor_radial_min(oc: vec3<f32>, u: vec3<f32>, s_a: f32, s_b: f32) -> f32 {
    let q2 = u.x * u.x + u.z * u.z;
    let e = oc.x * u.x + oc.z * u.z;
    var s = s_a;
    if q2 * s_a + e >= 0.0 {
        s = s_a;
    } else if q2 * s_b + e <= 0.0 {
        s = s_b;
    } else {
        s = -e / q2;
    }
    let x = oc.x + s * u.x;
    let z = oc.z + s * u.z;
    return x * x + z * z;
}

// The critical points of F along oc + s u on the segment strictly inside
// (s_a, s_b), increasing, the missing ones s_b: roots of the quadratic dF/ds
// about the midpoint, by the stable form, each divided only when it lies within
fn sor_critical(oc: vec3<f32>, u: vec3<f32>, seg: vec4<f32>, y0: f32, s_a: f32, s_b: f32) -> vec2<f32> {
    let s_m = 0.5 * (s_a + s_b);
    let half = 0.5 * (s_b - s_a);
    let p = oc + s_m * u;
    let k = u.y;
    let w = p.y - y0;
    // Compute dF/ds = qa q^2 + 2 qb q + qc at s_m + q
    let dp = (3.0 * seg.x * w + 2.0 * seg.y) * w + seg.z;
    let qa = -3.0 * seg.x * k * k * k;
    let qb = (u.x * u.x + u.z * u.z) - k * k * (3.0 * seg.x * w + seg.y);
    let qc = 2.0 * (p.x * u.x + p.z * u.z) - k * dp;
    // Keep the roots within the piece
    var r0 = s_b;
    var r1 = s_b;
    let disc = qb * qb - qa * qc;
    if disc >= 0.0 {
        let sign = select(-1.0, 1.0, qb >= 0.0);
        let q = -(qb + sign * sqrt(disc));
        if abs(q) < half * abs(qa) {
            r0 = s_m + q / qa;
        }
        if abs(qc) < half * abs(q) {
            r1 = s_m + qc / q;
        }
    }
    return vec2<f32>(min(r0, r1), max(r0, r1));
}

// The root in the bracket (s_neg, s_pos) of F along oc + s u on the segment,
// by safeguarded Newton (Numerical Recipes rtsafe), as torus_root
fn sor_root(s_neg: f32, s_pos: f32, oc: vec3<f32>, u: vec3<f32>, seg: vec4<f32>, y0: f32, tol: f32) -> f32 {
    var lo = s_neg;
    var hi = s_pos;
    var s = 0.5 * (lo + hi);
    var step_old = abs(hi - lo);
    var step = step_old;
    var f = sor_implicit(oc + s * u, u, seg, y0);
    for (var i = 0u; i < SOR_MAX_STEPS; i++) {
        if f.x == 0.0 {
            break;
        }
        // Take the Newton step if it stays in the bracket and converges fast enough, else bisect
        if ((s - hi) * f.y - f.x) * ((s - lo) * f.y - f.x) > 0.0 || abs(2.0 * f.x) > abs(step_old * f.y) {
            step_old = step;
            step = 0.5 * (hi - lo);
            s = lo + step;
        } else {
            step_old = step;
            step = f.x / f.y;
            s -= step;
        }
        if abs(step) < tol {
            break;
        }
        // Keep the root bracketed
        f = sor_implicit(oc + s * u, u, seg, y0);
        if f.x < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
    }
    return s;
}

fn sor_uv(p: vec3<f32>, part: u32, params: vec4<f32>, data_offset: u32) -> vec2<f32> {
    if part != 0u {
        return disk_uv(p, params.w);
    }
    let j = sor_segment(p.y, params, data_offset);
    let ends = shape_data[data_offset + 2u * j + 1u];
    let s = clamp((p.y - ends.x) / (ends.y - ends.x), 0.0, 1.0);
    return vec2<f32>(longitude(p), (f32(j) + s) / params.x);
}

fn sor_surface(p: vec3<f32>, part: u32, params: vec4<f32>, data_offset: u32) -> ShapeSurface {
    if part == 1u {
        return ShapeSurface(vec3<f32>(p.x, params.y, p.z), vec3<f32>(0.0, -1.0, 0.0));
    }
    if part == 2u {
        return ShapeSurface(vec3<f32>(p.x, params.z, p.z), vec3<f32>(0.0, 1.0, 0.0));
    }
    // Evaluate the segment's cubic and its slope at the point's height
    let j = sor_segment(p.y, params, data_offset);
    let seg = shape_data[data_offset + 2u * j];
    let v = p.y - shape_data[data_offset + 2u * j + 1u].x;
    let pv = ((seg.x * v + seg.y) * v + seg.z) * v + seg.w;
    let dp = (3.0 * seg.x * v + 2.0 * seg.y) * v + seg.z;
    let n = vec3<f32>(p.x, -0.5 * dp, p.z);
    let n2 = dot(n, n);
    if n2 == 0.0 {
        return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
    }
    // Step onto F = 0 along grad F = 2 n: p - F grad F / |grad F|^2
    let f = (p.x * p.x - pv) + p.z * p.z;
    return ShapeSurface(p - (0.5 * f / n2) * n, n);
}
