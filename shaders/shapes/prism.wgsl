// POV-Ray's prism: an outline of spline segments in the xz plane (Bernstein
// control points in shape_data, params = (segments, degree, height1,
// height2)) swept along y, with caps unless FLAG_OPEN. Parts: 1 the cap
// y = height1, 2 the cap y = height2, 3 + 2 j + f the wall of segment j
// (normal reversed when f is 1). Twin: src/shapes/prism.rs (its module doc
// states POV-Ray's splines, the even-odd count along the projected ray and
// the half-open rule at joints).

// The part of the cap at y = height1
const PRISM_PART_BOTTOM: u32 = 1u;
// The part of the cap at y = height2
const PRISM_PART_TOP: u32 = 2u;
// The part of the first segment's wall
const PRISM_PART_WALL: u32 = 3u;
// Root tolerance in the segment parameter, about two ulps of s
const PRISM_ROOT_TOL: f32 = 1.0 / 4194304.0;
// How near s = 1 a root must be to be the one rounding put across a joint
const PRISM_JOINT_TOL: f32 = 1.0 / 1024.0;
// Below this u.x^2 + u.z^2 the ray is taken as vertical
const PRISM_MIN_XZ2: f32 = 1.0e-24;
// The samples and Gauss-Newton steps of the surface record's projection
const PRISM_PROJECT_SAMPLES: u32 = 16u;
const PRISM_PROJECT_STEPS: u32 = 4u;

// One segment's control points b[0..=degree] as (x, z); unused ones repeat the last
struct PrismSegment {
    b: array<vec2<f32>, 4>,
}

// Where a line crosses one segment: positions along it (times |u|^2), in
// increasing segment parameter, and whether the first takes the side from
// negative to not negative (they alternate from there)
struct PrismCrossings {
    count: u32,
    r: array<f32, 4>,
    first_rising: bool,
}

fn prism_segment(data_offset: u32, degree: u32, j: u32) -> PrismSegment {
    if degree == 1u {
        let e = shape_data[data_offset + j];
        return PrismSegment(array<vec2<f32>, 4>(e.xy, e.zw, e.zw, e.zw));
    }
    let e0 = shape_data[data_offset + 2u * j];
    let e1 = shape_data[data_offset + 2u * j + 1u];
    return PrismSegment(array<vec2<f32>, 4>(e0.xy, e0.zw, e1.xy, e1.zw));
}

// One expression for every control point, so a shared joint gets bitwise
// the same side in both segments
fn prism_side(p: vec2<f32>, o: vec2<f32>, u: vec2<f32>) -> vec2<f32> {
    let q = p - o;
    return vec2<f32>(q.x * u.x + q.y * u.y, u.x * q.y - u.y * q.x);
}

fn prism_bezier(b: array<vec2<f32>, 4>, degree: u32, s: f32) -> vec4<f32> {
    // Reduce the control points to the point
    var q = b;
    for (var k = 1u; k <= degree; k += 1u) {
        for (var i = 0u; i <= degree - k; i += 1u) {
            q[i] = q[i] * (1.0 - s) + q[i + 1u] * s;
        }
    }
    // Reduce the hodograph's control points to the derivative
    var h = array<vec2<f32>, 3>();
    for (var i = 0u; i < degree; i += 1u) {
        h[i] = b[i + 1u] - b[i];
    }
    for (var k = 1u; k < degree; k += 1u) {
        for (var i = 0u; i < degree - k; i += 1u) {
            h[i] = h[i] * (1.0 - s) + h[i + 1u] * s;
        }
    }
    let tangent = h[0] * f32(degree);
    return vec4<f32>(q[0], tangent);
}

fn prism_crossings(seg: PrismSegment, degree: u32, o: vec2<f32>, u: vec2<f32>) -> PrismCrossings {
    // Take each control point's position along the line and side of it
    var w = array<vec2<f32>, 4>();
    var all_negative = true;
    var none_negative = true;
    for (var i = 0u; i <= degree; i += 1u) {
        w[i] = prism_side(seg.b[i], o, u);
        all_negative = all_negative && w[i].y < 0.0;
        none_negative = none_negative && w[i].y >= 0.0;
    }
    let g0 = w[0].y;
    let g1 = w[degree].y;
    var c = PrismCrossings(0u, array<f32, 4>(), g0 < 0.0);
    // Skip a segment whose control points lie on one side: so does its curve
    if all_negative || none_negative {
        return c;
    }
    // Cross a straight segment where its ends' classes differ (they do, by the test above)
    if degree == 1u {
        let s = g0 / (g0 - g1);
        c.r[0] = w[0].x + s * (w[1].x - w[0].x);
        c.count = 1u;
        return c;
    }
    // Solve the side's power-basis polynomial for its sign changes in [0, 1]
    var coeffs = array<f32, 7>();
    if degree == 2u {
        coeffs[0] = g0;
        coeffs[1] = 2.0 * (w[1].y - w[0].y);
        coeffs[2] = (w[0].y - 2.0 * w[1].y) + w[2].y;
    } else {
        coeffs[0] = g0;
        coeffs[1] = 3.0 * (w[1].y - w[0].y);
        coeffs[2] = 3.0 * ((w[0].y - 2.0 * w[1].y) + w[2].y);
        coeffs[3] = (w[3].y - w[0].y) + 3.0 * (w[1].y - w[2].y);
    }
    let roots = poly_roots(coeffs, degree, 0.0, 1.0, PRISM_ROOT_TOL);
    var s = array<f32, 4>(1.0, 1.0, 1.0, 1.0);
    var n = min(roots.count, 3u);
    for (var k = 0u; k < n; k += 1u) {
        s[k] = roots.t[k];
    }
    // Apply the half-open rule at s = 1: the parity must be that of the ends' own classes
    if (n % 2u == 1u) != ((g0 < 0.0) != (g1 < 0.0)) {
        if n > 0u && s[n - 1u] > 1.0 - PRISM_JOINT_TOL {
            n -= 1u;
        } else {
            s[n] = 1.0;
            n += 1u;
        }
    }
    // Place each crossing along the line
    for (var k = 0u; k < n; k += 1u) {
        c.r[k] = prism_bezier(w, degree, s[k]).x;
    }
    c.count = n;
    return c;
}

fn intersect_prism(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>, flags: u32, data_offset: u32) -> HitList {
    var hits: HitList;
    let count = u32(params.x);
    let degree = u32(params.y);
    let len2 = dot(d, d);
    if len2 == 0.0 {
        return hits;
    }
    let len = sqrt(len2);
    // Move the origin to the closest approach to the object's origin (see ray_near_origin)
    let near = ray_near_origin(o, d, len2);
    let oc = near.oc.xz;
    let u = d / len;
    let u_xz = u.xz;
    let u2 = dot(u_xz, u_xz);
    // Find the span between the cap planes, as the walls' crossings, in lengths along u from there
    let slab = cap_slab(near.oc.y, u.y, params.z, params.w, PRISM_PART_BOTTOM, PRISM_PART_TOP);
    // Count the crossings before the cap planes, keeping those on the walls; a
    // crossing's t only orders the hits and says whether it is behind the origin
    var odd_before_in = false;
    var odd_before_out = false;
    var inside = false;
    // A vertical ray crosses no wall: it meets the caps where its one (x, z)
    // is inside, by the parity of the half-line from there towards +x. One
    // call of the crossing routine serves both (the GPU compiles it once)
    let vertical = u2 < PRISM_MIN_XZ2;
    let line = select(u_xz, vec2<f32>(1.0, 0.0), vertical);
    var in_outline = false;
    for (var j = 0u; j < count; j += 1u) {
        let c = prism_crossings(prism_segment(data_offset, degree, j), degree, oc, line);
        for (var k = 0u; k < c.count; k += 1u) {
            if vertical {
                in_outline = in_outline != (c.r[k] > 0.0);
                continue;
            }
            let along = c.r[k] / u2;
            odd_before_in = odd_before_in != (along < slab.t_in);
            odd_before_out = odd_before_out != (along < slab.t_out);
            if along >= slab.t_in && along < slab.t_out {
                // Tag the wall with its segment and the crossing's direction, to orient below
                let t = near.t_c + along / len;
                let rising = c.first_rising != (k % 2u == 1u);
                inside = inside != (t <= 0.0);
                hit_list_insert(&hits, t, hit_tag(PRISM_PART_WALL + 2u * j + select(0u, 1u, rising), HIT_OPEN));
            }
        }
    }
    if vertical {
        odd_before_in = in_outline;
        odd_before_out = in_outline;
    }
    if (flags & FLAG_OPEN) != 0u {
        // An open prism's walls keep their raw normal, which the renderer turns to the ray
        for (var i = 0u; i < hits.count; i += 1u) {
            let part = tag_part(hits.tag[i]);
            hits.tag[i] = hit_tag(part - (part - PRISM_PART_WALL) % 2u, HIT_OPEN);
        }
        return hits;
    }
    // Cross a cap plane where the parity of the crossings before it says inside
    if slab.t_in > -T_FAR && slab.t_in < T_FAR && odd_before_in {
        let t = near.t_c + slab.t_in / len;
        inside = inside != (t <= 0.0);
        hit_list_insert(&hits, t, hit_tag(slab.part_in, HIT_OPEN));
    }
    if slab.t_out > -T_FAR && slab.t_out < T_FAR && odd_before_out {
        let t = near.t_c + slab.t_out / len;
        inside = inside != (t <= 0.0);
        hit_list_insert(&hits, t, hit_tag(slab.part_out, HIT_OPEN));
    }
    // Deal out enter and leave in t order from the state at the origin (after the crossings behind it), orienting the walls
    for (var i = 0u; i < hits.count; i += 1u) {
        var part = tag_part(hits.tag[i]);
        let kind = select(HIT_ENTER, HIT_LEAVE, inside);
        if part >= PRISM_PART_WALL {
            // The raw normal points along the ray where the crossing rises: reversed entering there
            let rising = (part - PRISM_PART_WALL) % 2u == 1u;
            part = part - (part - PRISM_PART_WALL) % 2u + select(0u, 1u, (kind == HIT_ENTER) == rising);
        }
        hits.tag[i] = hit_tag(part, kind);
        inside = !inside;
    }
    return hits;
}

fn prism_project(seg: PrismSegment, degree: u32, p: vec2<f32>) -> f32 {
    if degree == 1u {
        let e = seg.b[1] - seg.b[0];
        return clamp(dot(p - seg.b[0], e) / max(dot(e, e), 1.17549435e-38), 0.0, 1.0);
    }
    // Start from the nearest sample
    var s = 0.0;
    var best = 3.40282347e38;
    for (var k = 0u; k <= PRISM_PROJECT_SAMPLES; k += 1u) {
        let sk = f32(k) / f32(PRISM_PROJECT_SAMPLES);
        let q = prism_bezier(seg.b, degree, sk).xy - p;
        if dot(q, q) < best {
            best = dot(q, q);
            s = sk;
        }
    }
    // Where the tangent vanishes at that sample (a handle on an end point), no step moves
    // and steps from nearby only halve the way: start where the curve's leading term
    // there, k r^2 (b2 - b0) at r = s from the start (k = 3 for a cubic, 1 for a
    // quadratic; likewise from the end), comes nearest p
    let start = prism_bezier(seg.b, degree, s).zw;
    if dot(start, start) == 0.0 {
        let k = select(1.0, 3.0, degree == 3u);
        let at_start = s < 0.5;
        var end = seg.b[degree];
        var e = seg.b[degree - 2u] - seg.b[degree];
        if at_start {
            end = seg.b[0];
            e = seg.b[2] - seg.b[0];
        }
        let r = min(sqrt(max(dot(p - end, e) / max(k * dot(e, e), 1.17549435e-38), 0.0)), 1.0);
        s = select(1.0 - r, r, at_start);
    }
    // Step to the stationary point of the distance, staying on the segment
    for (var i = 0u; i < PRISM_PROJECT_STEPS; i += 1u) {
        let f = prism_bezier(seg.b, degree, s);
        let q = f.xy - p;
        let tangent = f.zw;
        let tt = dot(tangent, tangent);
        if tt > 0.0 {
            s = clamp(s - dot(q, tangent) / tt, 0.0, 1.0);
        }
    }
    return s;
}

fn prism_uv(p: vec3<f32>, part: u32, params: vec4<f32>, data_offset: u32) -> vec2<f32> {
    if part < PRISM_PART_WALL {
        return plane_uv(p);
    }
    let degree = u32(params.y);
    let j = (part - PRISM_PART_WALL) / 2u;
    let seg = prism_segment(data_offset, degree, j);
    let s = prism_project(seg, degree, p.xz);
    return vec2<f32>((f32(j) + s) / params.x, (p.y - params.z) / (params.w - params.z));
}

fn prism_surface(p: vec3<f32>, part: u32, params: vec4<f32>, data_offset: u32) -> ShapeSurface {
    if part == PRISM_PART_BOTTOM {
        return ShapeSurface(vec3<f32>(p.x, params.z, p.z), vec3<f32>(0.0, -1.0, 0.0));
    }
    if part == PRISM_PART_TOP {
        return ShapeSurface(vec3<f32>(p.x, params.w, p.z), vec3<f32>(0.0, 1.0, 0.0));
    }
    // Find the wall's segment and the point on it
    let degree = u32(params.y);
    let j = (part - PRISM_PART_WALL) / 2u;
    let seg = prism_segment(data_offset, degree, j);
    let s = prism_project(seg, degree, p.xz);
    let f = prism_bezier(seg.b, degree, s);
    var tangent = f.zw;
    // Where the curve stops (a handle on an end point), take the direction it leaves or
    // arrives in: the chord to the next control point (the limit of the tangent, where a
    // chord along the curve would tilt by its curvature); elsewhere (a cusp) the chord around s
    if dot(tangent, tangent) == 0.0 && degree > 1u {
        if s == 0.0 {
            tangent = seg.b[2] - seg.b[0];
        } else if s == 1.0 {
            tangent = seg.b[degree] - seg.b[degree - 2u];
        }
    }
    if dot(tangent, tangent) == 0.0 {
        let step = 1.0 / 256.0;
        tangent = prism_bezier(seg.b, degree, min(s + step, 1.0)).xy - prism_bezier(seg.b, degree, max(s - step, 0.0)).xy;
    }
    let sign = select(1.0, -1.0, (part - PRISM_PART_WALL) % 2u == 1u);
    return ShapeSurface(vec3<f32>(f.x, clamp(p.y, params.z, params.w), f.y), vec3<f32>(tangent.y, 0.0, -tangent.x) * sign);
}
