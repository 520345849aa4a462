// POV-Ray's lathe: a spline profile in the (r, y) half-plane turned about +y;
// one part per segment. Its params are (segment count, degree, orientation,
// bound radius); segment i is shape_data[data_offset + 4 i ..]: the
// coefficients of r(s) and y(s), the knots (r(0), y(0), r(1), y(1)) and the
// bounds (y_lo, y_hi, r_hi, 0). Twin: src/shapes/lathe.rs (its module doc
// states the two formulations, steep and flat rays, and why the crossings
// alternate and none slips through a joint).

// How much larger than the shape the bounding sphere is (relative)
const LATHE_BOUND_MARGIN: f32 = 1.0 / 1024.0;
// How far the segments' bounds are widened for the early rejection, as a
// fraction of the bound radius: far above the rounding of the knots' signs
const LATHE_REJECT_PAD: f32 = 1.0 / 4096.0;
// The tolerance, in s, of the split points (critical points, r = rho_min);
// a critical point nearer an end is dropped (lathe_interior)
const LATHE_SPLIT_TOL: f32 = 1.0 / 1048576.0;
// The tolerance, in s, of the crossings: one f32 ulp of s near 1
const LATHE_ROOT_TOL: f32 = 1.0 / 8388608.0;
// The iteration cap of lathe_refine
const LATHE_MAX_STEPS: u32 = 48u;
// The smallest square root the branch slope divides by
const LATHE_TINY: f32 = 1.0e-30;

struct LatheSegment {
    r: vec4<f32>,
    y: vec4<f32>,
    knots: vec4<f32>,
    bounds: vec4<f32>,
}

// What the segments' solves need of the ray (see the Rust twin's fields)
struct LatheRay {
    p: vec3<f32>,
    u: vec3<f32>,
    a: f32,
    sqrt_a: f32,
    b: f32,
    steep: bool,
    l0: f32,
    y0: f32,
    rho_min: f32,
    k: f32,
    t_c: f32,
    len: f32,
}

fn intersect_lathe(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>, data_offset: u32) -> HitList {
    var hits: HitList;
    let len2 = dot(d, d);
    if len2 == 0.0 {
        return hits;
    }
    // Move the origin to the closest approach to the centre, keeping the
    // digits of the shape's scale (see ray_near_origin)
    let near = ray_near_origin(o, d, len2);
    let len = sqrt(len2);
    // Leave when the line misses the bounding sphere, or its chord is behind the origin
    let h2 = params.w * params.w - dot(near.oc, near.oc);
    if h2 <= 0.0 || -near.t_c * len >= sqrt(h2) {
        return hits;
    }
    let ray = lathe_ray(near.oc, d / len, near.t_c, len);
    let count = u32(params.x);
    let degree = u32(params.y);
    // An open surface needs only the crossings ahead of the origin; a
    // solid's parity counts those behind it too
    var l_floor = -T_FAR;
    if params.z == 0.0 {
        l_floor = -near.t_c * len;
    }
    var behind = 0u;
    for (var i = 0u; i < count; i += 1u) {
        let seg = lathe_segment(data_offset, i);
        if lathe_segment_missed(ray, seg, l_floor, params.w * LATHE_REJECT_PAD) {
            continue;
        }
        // Split [0, 1] at the critical points of the crossing polynomial (a
        // steep ray's Q, a flat ray's P), so it is monotone on each piece: one
        // call of the solver serves both (the GPU compiles it once)
        var c: array<f32, 7>;
        if ray.steep {
            c = lathe_steep_poly(ray, seg);
        } else {
            c = lathe_flat_poly(ray, seg);
        }
        let crit = poly_roots(lathe_derivative(c), 2u * degree - 1u, 0.0, 1.0, LATHE_SPLIT_TOL);
        if ray.steep {
            lathe_cross_steep(&hits, &behind, ray, seg, crit, i);
        } else {
            lathe_cross_flat(&hits, &behind, ray, seg, degree, crit, i);
        }
    }
    // Tag the kinds: a solid's crossings alternate from the parity of those behind the origin
    for (var i = 0u; i < hits.count; i += 1u) {
        var kind = HIT_OPEN;
        if params.z != 0.0 {
            kind = select(HIT_LEAVE, HIT_ENTER, (behind + i) % 2u == 0u);
        }
        hits.tag[i] |= kind;
    }
    return hits;
}

fn lathe_segment(data_offset: u32, i: u32) -> LatheSegment {
    let at = data_offset + 4u * i;
    return LatheSegment(shape_data[at], shape_data[at + 1u], shape_data[at + 2u], shape_data[at + 3u]);
}

fn lathe_ray(p: vec3<f32>, u: vec3<f32>, t_c: f32, len: f32) -> LatheRay {
    let a = u.x * u.x + u.z * u.z;
    let b = p.x * u.x + p.z * u.z;
    let sqrt_a = sqrt(a);
    let steep = u.y * u.y >= a;
    var ray = LatheRay(p, u, a, sqrt_a, b, steep, 0.0, 0.0, 0.0, 0.0, t_c, len);
    if !steep {
        // Find the closest approach to the axis, its height and its distance from the axis
        ray.l0 = -b / a;
        let pc = p + ray.l0 * u;
        ray.y0 = pc.y;
        ray.rho_min = sqrt(pc.x * pc.x + pc.z * pc.z);
        ray.k = u.y / sqrt_a;
    }
    return ray;
}

fn lathe_segment_missed(ray: LatheRay, seg: LatheSegment, l_floor: f32, pad: f32) -> bool {
    let y_lo = seg.bounds.x - pad;
    let y_hi = seg.bounds.y + pad;
    let r_hi = seg.bounds.z + pad;
    // Find the span of the line inside the slab
    var l_in = -T_FAR;
    var l_out = T_FAR;
    if ray.u.y != 0.0 {
        let la = (y_lo - ray.p.y) / ray.u.y;
        let lb = (y_hi - ray.p.y) / ray.u.y;
        l_in = min(la, lb);
        l_out = max(la, lb);
    } else if ray.p.y < y_lo || ray.p.y > y_hi {
        return true;
    }
    l_in = max(l_in, l_floor);
    if l_in > l_out {
        return true;
    }
    // Take the line's nearest point to the axis over the span
    var l_near = l_in;
    if ray.a > 0.0 {
        l_near = clamp(-ray.b / ray.a, l_in, l_out);
    }
    let x = ray.p.x + l_near * ray.u.x;
    let z = ray.p.z + l_near * ray.u.z;
    return x * x + z * z > r_hi * r_hi;
}

// Whether a critical point at s is inside the segment, farther than
// LATHE_SPLIT_TOL from its ends; one nearer an end is dropped and the knot
// there decides the sign (the coefficients and the knot differ by rounding,
// more than the function changes between them: kept, it made a spurious
// pair of crossings at a joint)
fn lathe_interior(s: f32) -> bool {
    return s > LATHE_SPLIT_TOL && s < 1.0 - LATHE_SPLIT_TOL;
}

// A steep ray's Q at the profile point (r, y): the squared distance from the
// axis of the line's point at height y, less r^2
fn lathe_steep_side(ray: LatheRay, r: f32, y: f32) -> f32 {
    let l = (y - ray.p.y) / ray.u.y;
    let x = ray.p.x + l * ray.u.x;
    let z = ray.p.z + l * ray.u.z;
    return (x * x + z * z) - r * r;
}

// The coefficients of a steep ray's Q(s) = x(s)^2 + z(s)^2 - r(s)^2 on the
// segment, with (x, z) the line's point at the height y(s)
fn lathe_steep_poly(ray: LatheRay, seg: LatheSegment) -> array<f32, 7> {
    let lc = (seg.y - vec4<f32>(ray.p.y, 0.0, 0.0, 0.0)) / ray.u.y;
    let xc = vec4<f32>(ray.p.x, 0.0, 0.0, 0.0) + ray.u.x * lc;
    let zc = vec4<f32>(ray.p.z, 0.0, 0.0, 0.0) + ray.u.z * lc;
    let rr = lathe_product(seg.r, seg.r);
    let xx = lathe_product(xc, xc);
    let zz = lathe_product(zc, zc);
    var q: array<f32, 7>;
    for (var i = 0u; i < 7u; i += 1u) {
        q[i] = xx[i] + zz[i] - rr[i];
    }
    return q;
}

// The crossings of a steep ray with the segment, from the critical points
// crit of its Q (lathe_steep_poly)
fn lathe_cross_steep(
    hits: ptr<function, HitList>,
    behind: ptr<function, u32>,
    ray: LatheRay,
    seg: LatheSegment,
    crit: PolyRoots,
    part: u32,
) {
    // Refine a root on each piece whose ends differ in sign, Q evaluated from
    // the cubics r, x and z rather than from its expanded coefficients (whose
    // terms are of the shape's size where Q is of the size of r^2, near the
    // axis), and at the ends from the stored knots (shared with the neighbours)
    var s_prev = 0.0;
    var f_prev = lathe_steep_side(ray, seg.knots.x, seg.knots.y);
    for (var j = 0u; j <= crit.count; j += 1u) {
        var s_next = 1.0;
        var f_next = lathe_steep_side(ray, seg.knots.z, seg.knots.w);
        if j < crit.count {
            s_next = crit.t[j];
            // Leave a critical point at an end to the knot there
            if !lathe_interior(s_next) {
                continue;
            }
            f_next = lathe_eval(s_next, 0.0, ray, seg).x;
        }
        if (f_prev < 0.0) != (f_next < 0.0) {
            let s_neg = select(s_next, s_prev, f_prev < 0.0);
            let s_pos = select(s_prev, s_next, f_prev < 0.0);
            let s = lathe_refine(s_neg, s_pos, 0.0, ray, seg);
            let y = lathe_cubic(seg.y, s).x;
            lathe_add_crossing(hits, behind, ray, (y - ray.p.y) / ray.u.y, part);
        }
        s_prev = s_next;
        f_prev = f_next;
    }
}

// A flat ray's branch functions (g+, g-) at the profile point (r, y); on the
// axis side of rho_min, and at a computed root of r - rho_min (edge), the
// square root is taken as 0, so that g+ = g- there
fn lathe_branches(ray: LatheRay, r: f32, y: f32, edge: bool) -> vec2<f32> {
    var root = 0.0;
    if !edge {
        root = sqrt(max((r - ray.rho_min) * (r + ray.rho_min), 0.0));
    }
    let w = ray.k * root;
    let h = y - ray.y0;
    return vec2<f32>(h - w, h + w);
}

// The coefficients of a flat ray's P(s) = (y(s) - y0)^2 - k^2 (r(s)^2 -
// rho_min^2) on the segment: the product of its branch functions
fn lathe_flat_poly(ray: LatheRay, seg: LatheSegment) -> array<f32, 7> {
    let yc = seg.y - vec4<f32>(ray.y0, 0.0, 0.0, 0.0);
    let yy = lathe_product(yc, yc);
    let rr = lathe_product(seg.r, seg.r);
    let k2 = ray.k * ray.k;
    var p: array<f32, 7>;
    for (var i = 0u; i < 7u; i += 1u) {
        p[i] = yy[i] - k2 * rr[i];
    }
    p[0] += k2 * ray.rho_min * ray.rho_min;
    return p;
}

// The crossings of a flat ray with the segment of degree degree, from the
// critical points crit of its P (lathe_flat_poly)
fn lathe_cross_flat(
    hits: ptr<function, HitList>,
    behind: ptr<function, u32>,
    ray: LatheRay,
    seg: LatheSegment,
    degree: u32,
    crit: PolyRoots,
    part: u32,
) {
    // Split [0, 1] further where r(s) passes rho_min
    let edge_c = array<f32, 7>(seg.r.x - ray.rho_min, seg.r.y, seg.r.z, seg.r.w, 0.0, 0.0, 0.0);
    let edge = poly_roots(edge_c, degree, 0.0, 1.0, LATHE_SPLIT_TOL);
    // Walk the pieces in order, merging the two lists of split points
    var ic = 0u;
    var ie = 0u;
    var s_prev = 0.0;
    var g_prev = lathe_branches(ray, seg.knots.x, seg.knots.y, false);
    for (var j = 0u; j <= crit.count + edge.count; j += 1u) {
        var s_next = 1.0;
        var g_next = lathe_branches(ray, seg.knots.z, seg.knots.w, false);
        var c = 2.0;
        if ic < crit.count {
            c = crit.t[ic];
        }
        var e = 2.0;
        if ie < edge.count {
            e = edge.t[ie];
        }
        if c <= e && c < 2.0 {
            s_next = c;
            ic += 1u;
            // Leave a critical point at an end to the knot there
            if !lathe_interior(c) {
                continue;
            }
            g_next = lathe_branches(ray, lathe_cubic(seg.r, c).x, lathe_cubic(seg.y, c).x, false);
        } else if e < 2.0 {
            s_next = e;
            ie += 1u;
            g_next = lathe_branches(ray, lathe_cubic(seg.r, e).x, lathe_cubic(seg.y, e).x, true);
        }
        // Skip a piece nearer the axis than the line comes (it holds no
        // crossing) when its ends agree on the side of the meridian curve
        // (the branches' signs differ at both or at neither), so the
        // branches' sign changes it drops are even in number
        let near_axis = lathe_cubic(seg.r, 0.5 * (s_prev + s_next)).x <= ray.rho_min;
        let same_side = ((g_prev.x < 0.0) != (g_prev.y < 0.0)) == ((g_next.x < 0.0) != (g_next.y < 0.0));
        if !(near_axis && same_side) {
            // Refine a root of each branch whose sign differs at the piece's ends
            for (var branch = 0u; branch < 2u; branch += 1u) {
                let sign = select(-1.0, 1.0, branch == 0u);
                let f_a = select(g_prev.y, g_prev.x, branch == 0u);
                let f_b = select(g_next.y, g_next.x, branch == 0u);
                if (f_a < 0.0) != (f_b < 0.0) {
                    let s_neg = select(s_next, s_prev, f_a < 0.0);
                    let s_pos = select(s_prev, s_next, f_a < 0.0);
                    let s = lathe_refine(s_neg, s_pos, sign, ray, seg);
                    lathe_add_crossing(hits, behind, ray, lathe_flat_l(ray, seg, s, sign), part);
                }
            }
        }
        s_prev = s_next;
        g_prev = g_next;
    }
}

// The value and slope at s of the function whose root lathe_refine seeks: a
// steep ray's Q (branch 0), from the cubics r, x and z, or a flat ray's
// branch function g+ (branch 1) or g- (branch -1)
fn lathe_eval(s: f32, branch: f32, ray: LatheRay, seg: LatheSegment) -> vec2<f32> {
    let r = lathe_cubic(seg.r, s);
    let y = lathe_cubic(seg.y, s);
    if branch == 0.0 {
        // Q as at the knots, and its slope through l'(s) = y'(s) / u.y
        let l = (y.x - ray.p.y) / ray.u.y;
        let x = ray.p.x + l * ray.u.x;
        let z = ray.p.z + l * ray.u.z;
        let slope = 2.0 * ((x * ray.u.x + z * ray.u.z) * (y.y / ray.u.y) - r.x * r.y);
        return vec2<f32>(lathe_steep_side(ray, r.x, y.x), slope);
    }
    let root = sqrt(max((r.x - ray.rho_min) * (r.x + ray.rho_min), 0.0));
    let g = (y.x - ray.y0) - branch * ray.k * root;
    let slope = y.y - branch * ray.k * r.x * r.y / max(root, LATHE_TINY);
    return vec2<f32>(g, slope);
}

// The root of lathe_eval's function branch in the bracket (s_neg, s_pos) by
// safeguarded Newton, ending only once the bracket is narrower than the
// tolerance (a branch's slope is unbounded where r = rho_min, so a short
// Newton step there says nothing of how close the root is)
fn lathe_refine(s_neg: f32, s_pos: f32, branch: f32, ray: LatheRay, seg: LatheSegment) -> f32 {
    var lo = s_neg;
    var hi = s_pos;
    var s = 0.5 * (lo + hi);
    var width_old = abs(hi - lo);
    for (var i = 0u; i < LATHE_MAX_STEPS; i += 1u) {
        let f = lathe_eval(s, branch, ray, seg);
        // Keep the root bracketed
        if f.x == 0.0 {
            lo = s;
            hi = s;
        } else if f.x < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
        let width = abs(hi - lo);
        if width <= LATHE_ROOT_TOL {
            break;
        }
        // Take the Newton step if it lands inside the bracket and the last step halved it, else bisect
        var next = s - f.x / f.y;
        // (a step over a zero slope, infinite or NaN, is not inside)
        let inside = (next - lo) * (next - hi) < 0.0;
        if !inside || width > 0.5 * width_old {
            next = 0.5 * (lo + hi);
        } else if abs(next - s) < 0.5 * LATHE_ROOT_TOL {
            // Stretch a short step so the next value lands past the root
            next = s + select(-0.5, 0.5, next - s >= 0.0) * LATHE_ROOT_TOL;
            if (next - lo) * (next - hi) >= 0.0 {
                next = 0.5 * (lo + hi);
            }
        }
        width_old = width;
        s = next;
    }
    return 0.5 * (lo + hi);
}

// The line's parameter, from the centre, of a flat ray's crossing at s on
// branch sign: from the closest approach to the axis or from the height,
// whichever an error in s moves least
fn lathe_flat_l(ray: LatheRay, seg: LatheSegment, s: f32, sign: f32) -> f32 {
    let r = lathe_cubic(seg.r, s);
    let y = lathe_cubic(seg.y, s);
    let root = sqrt(max((r.x - ray.rho_min) * (r.x + ray.rho_min), 0.0));
    // Compare |d l / d s| of the two, |r r'| / (root sqrt(a)) and |y'| / |u.y|, without dividing
    if abs(r.x * r.y) * abs(ray.u.y) <= abs(y.y) * root * ray.sqrt_a {
        return ray.l0 + sign * root / ray.sqrt_a;
    }
    return (y.x - ray.p.y) / ray.u.y;
}

// Counts a crossing at the line's parameter l (from the centre) behind the
// origin, or inserts it ahead (the kind is added once all are known)
fn lathe_add_crossing(hits: ptr<function, HitList>, behind: ptr<function, u32>, ray: LatheRay, l: f32, part: u32) {
    let t = ray.t_c + l / ray.len;
    if t <= 0.0 {
        *behind += 1u;
    } else {
        hit_list_insert(hits, t, hit_tag(part, 0u));
    }
}

// The coefficients of the product of two cubics (increasing powers)
fn lathe_product(a: vec4<f32>, b: vec4<f32>) -> array<f32, 7> {
    var c: array<f32, 7>;
    for (var i = 0u; i < 4u; i += 1u) {
        for (var j = 0u; j < 4u; j += 1u) {
            c[i + j] += a[i] * b[j];
        }
    }
    return c;
}

// The coefficients of the derivative of a polynomial of degree at most 6
fn lathe_derivative(c: array<f32, 7>) -> array<f32, 7> {
    var d: array<f32, 7>;
    for (var i = 0u; i < 6u; i += 1u) {
        d[i] = f32(i + 1u) * c[i + 1u];
    }
    return d;
}

// The value and derivative at s of the cubic c0 + c1 s + c2 s^2 + c3 s^3, by Horner's rule
fn lathe_cubic(c: vec4<f32>, s: f32) -> vec2<f32> {
    return vec2<f32>(((c.w * s + c.z) * s + c.y) * s + c.x, (3.0 * c.w * s + 2.0 * c.z) * s + c.y);
}

fn lathe_nearest(seg: LatheSegment, degree: u32, rho: f32, y: f32) -> f32 {
    // An end, or a root of the derivative of the squared distance,
    // ((r - rho) r' + (y_s - y) y_s')
    let rc = seg.r - vec4<f32>(rho, 0.0, 0.0, 0.0);
    let yc = seg.y - vec4<f32>(y, 0.0, 0.0, 0.0);
    let dr = vec4<f32>(seg.r.y, 2.0 * seg.r.z, 3.0 * seg.r.w, 0.0);
    let dy = vec4<f32>(seg.y.y, 2.0 * seg.y.z, 3.0 * seg.y.w, 0.0);
    let fr = lathe_product(rc, dr);
    let fy = lathe_product(yc, dy);
    var f: array<f32, 7>;
    for (var i = 0u; i < 7u; i += 1u) {
        f[i] = fr[i] + fy[i];
    }
    let roots = poly_roots(f, 2u * degree - 1u, 0.0, 1.0, LATHE_ROOT_TOL);
    var best = 0.0;
    var best_d2 = T_FAR;
    for (var j = 0u; j < roots.count + 2u; j += 1u) {
        var s = 0.0;
        if j == 1u {
            s = 1.0;
        } else if j > 1u {
            s = roots.t[j - 2u];
        }
        let dr = lathe_cubic(seg.r, s).x - rho;
        let dh = lathe_cubic(seg.y, s).x - y;
        let d2 = dr * dr + dh * dh;
        if d2 < best_d2 {
            best = s;
            best_d2 = d2;
        }
    }
    return best;
}

fn lathe_uv(p: vec3<f32>, part: u32, params: vec4<f32>, data_offset: u32) -> vec2<f32> {
    let seg = lathe_segment(data_offset, part);
    let degree = u32(params.y);
    let rho = sqrt(p.x * p.x + p.z * p.z);
    let s = lathe_nearest(seg, degree, rho, p.y);
    return vec2<f32>(longitude(p), (f32(part) + s) / params.x);
}

fn lathe_surface(p: vec3<f32>, part: u32, params: vec4<f32>, data_offset: u32) -> ShapeSurface {
    let seg = lathe_segment(data_offset, part);
    let degree = u32(params.y);
    let rho = sqrt(p.x * p.x + p.z * p.z);
    let best = lathe_nearest(seg, degree, rho, p.y);
    // Take the tangent there, just inside the segment where it vanishes exactly
    let r = lathe_cubic(seg.r, best);
    let y = lathe_cubic(seg.y, best);
    var tangent = vec2<f32>(r.y, y.y);
    if tangent.x == 0.0 && tangent.y == 0.0 {
        let inside = select(best - LATHE_SPLIT_TOL, best + LATHE_SPLIT_TOL, best < 0.5);
        tangent = vec2<f32>(lathe_cubic(seg.r, inside).y, lathe_cubic(seg.y, inside).y);
    }
    // Turn it outward and rotate it to the hit's azimuth (on the axis, any azimuth)
    let side = select(params.z, 1.0, params.z == 0.0);
    var azimuth = vec2<f32>(0.0);
    if rho > 0.0 {
        azimuth = vec2<f32>(p.x / rho, p.z / rho);
    }
    let n = side * vec3<f32>(tangent.y * azimuth.x, -tangent.x, tangent.y * azimuth.y);
    return ShapeSurface(vec3<f32>(r.x * azimuth.x, y.x, r.x * azimuth.y), n);
}
