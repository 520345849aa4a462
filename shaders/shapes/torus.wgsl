// The torus in the xz plane. Twin: src/shapes/torus.rs (see its module doc
// for the method: bracketed roots of the quartic between its critical points,
// signs from the factor g = (rho - R)^2 + y^2 - r^2, safeguarded Newton).

// How much larger than R + r the bounding sphere is, so both chord ends are outside
const TORUS_BOUND_MARGIN: f32 = 1.0 / 1024.0;
// Iteration cap of the root solves (bisection alone needs 23)
const TORUS_MAX_STEPS: u32 = 32u;
// Root tolerance as a fraction of the bound radius, about two ulps of |s|
const TORUS_ROOT_TOL: f32 = 1.0 / 4194304.0;

fn intersect_torus(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>) -> HitList {
    var hits: HitList;
    let big_r = params.x;
    let r = params.y;
    // Normalise the direction, remembering its length to give back the caller's t
    let len2 = dot(d, d);
    if len2 == 0.0 {
        return hits;
    }
    let len = sqrt(len2);
    let u = d / len;
    // Move the origin to the closest approach to the centre, keeping the
    // digits of the torus's scale (see ray_near_origin)
    let near = ray_near_origin(o, d, len2);
    let t_c = near.t_c;
    let oc = near.oc;
    // Clip the line to the bounding sphere, s in [-h, h]
    let bound = (big_r + r) * (1.0 + TORUS_BOUND_MARGIN);
    let h2 = bound * bound - dot(oc, oc);
    if h2 <= 0.0 {
        return hits;
    }
    let h = sqrt(h2);
    if -t_c * len >= h {
        // The whole chord is behind the ray's origin
        return hits;
    }
    // Compute the coefficients of q'/4 = s^3 + b.x s^2 + b.y s + b.z along oc + s u
    let e = dot(oc, u);
    let k = dot(oc, oc) + (big_r - r) * (big_r + r);
    let two_r2 = 2.0 * big_r * big_r;
    let b = vec3<f32>(
        3.0 * e,
        2.0 * e * e + k - two_r2 * (u.x * u.x + u.z * u.z),
        e * k - two_r2 * (oc.x * u.x + oc.z * u.z),
    );
    let tol = TORUS_ROOT_TOL * bound;
    // Split the chord where q''/4 = 3 s^2 + 2 b.x s + b.y vanishes, so q' is monotone on each piece
    var split = array<f32, 4>(-h, h, h, h);
    var num_split = 1u;
    let w = solve_quadratic(3.0, b.x, b.y);
    if w.found {
        if w.t0 > -h && w.t0 < h {
            split[num_split] = w.t0;
            num_split += 1u;
        }
        if w.t1 > -h && w.t1 < h && w.t1 > w.t0 {
            split[num_split] = w.t1;
            num_split += 1u;
        }
    }
    split[num_split] = h;
    num_split += 1u;
    // Find the critical points of q: one root of q' on each piece where it changes sign
    var crit = array<f32, 5>(-h, h, h, h, h);
    var num_crit = 1u;
    var f_prev = torus_cubic(split[0], b).x;
    for (var i = 1u; i < num_split; i++) {
        let f_next = torus_cubic(split[i], b).x;
        if (f_prev < 0.0) != (f_next < 0.0) {
            let s_neg = select(split[i], split[i - 1u], f_prev < 0.0);
            let s_pos = select(split[i - 1u], split[i], f_prev < 0.0);
            crit[num_crit] = torus_root(s_neg, s_pos, false, oc, u, params, b, tol);
            num_crit += 1u;
        }
        f_prev = f_next;
    }
    crit[num_crit] = h;
    num_crit += 1u;
    // Cross the surface wherever the sign of g changes between consecutive
    // critical points; the chord's ends are outside by construction
    var inside_prev = false;
    for (var i = 1u; i < num_crit; i++) {
        var inside_next = false;
        if i + 1u < num_crit {
            inside_next = torus_implicit(oc + crit[i] * u, u, params).x < 0.0;
        }
        if inside_next != inside_prev {
            let s_neg = select(crit[i - 1u], crit[i], inside_next);
            let s_pos = select(crit[i], crit[i - 1u], inside_next);
            let s = torus_root(s_neg, s_pos, true, oc, u, params, b, tol);
            let kind = select(HIT_LEAVE, HIT_ENTER, inside_next);
            hit_list_insert(&hits, t_c + s / len, hit_tag(0u, kind));
        }
        inside_prev = inside_next;
    }
    return hits;
}

// The value and the derivative along u of g(p) = (rho - R)^2 + y^2 - r^2
fn torus_implicit(p: vec3<f32>, u: vec3<f32>, params: vec4<f32>) -> vec2<f32> {
    let big_r = params.x;
    let r = params.y;
    // Take the distance from the axis and its rate along u; near the axis,
    // where no root lies, the divisor is held off zero
    let rho = sqrt(p.x * p.x + p.z * p.z);
    let drho = (p.x * u.x + p.z * u.z) / max(rho, TORUS_ROOT_TOL * big_r);
    let a = rho - big_r;
    return vec2<f32>(a * a + p.y * p.y - r * r, 2.0 * (a * drho + p.y * u.y));
}

// The value and the derivative of the cubic q'/4, by Horner's rule
fn torus_cubic(s: f32, b: vec3<f32>) -> vec2<f32> {
    return vec2<f32>(((s + b.x) * s + b.y) * s + b.z, (3.0 * s + 2.0 * b.x) * s + b.y);
}

// The root in the bracket (s_neg, s_pos) of g along oc + s u (surface) or of
// the cubic b, by safeguarded Newton (Numerical Recipes rtsafe)
fn torus_root(
    s_neg: f32,
    s_pos: f32,
    surface: bool,
    oc: vec3<f32>,
    u: vec3<f32>,
    params: vec4<f32>,
    b: vec3<f32>,
    tol: f32,
) -> f32 {
    var lo = s_neg;
    var hi = s_pos;
    var s = 0.5 * (lo + hi);
    var step_old = abs(hi - lo);
    var step = step_old;
    var f = torus_eval(s, surface, oc, u, params, b);
    for (var i = 0u; i < TORUS_MAX_STEPS; i++) {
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
        f = torus_eval(s, surface, oc, u, params, b);
        if f.x < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
    }
    return s;
}

// The function whose root torus_root seeks: g along the ray, or the cubic
fn torus_eval(s: f32, surface: bool, oc: vec3<f32>, u: vec3<f32>, params: vec4<f32>, b: vec3<f32>) -> vec2<f32> {
    if surface {
        return torus_implicit(oc + s * u, u, params);
    }
    return torus_cubic(s, b);
}

fn torus_uv(p: vec3<f32>, params: vec4<f32>) -> vec2<f32> {
    let rho = sqrt(p.x * p.x + p.z * p.z);
    return vec2<f32>(longitude(p), 0.5 + arctan2(p.y, rho - params.x) / (2.0 * PI));
}

fn torus_surface(p: vec3<f32>, params: vec4<f32>) -> ShapeSurface {
    let big_r = params.x;
    let r = params.y;
    // Find the nearest point on the core circle (no surface point is on the axis)
    let rho = sqrt(p.x * p.x + p.z * p.z);
    let core = vec3<f32>(p.x, 0.0, p.z) * (big_r / max(rho, TORUS_ROOT_TOL * big_r));
    // Project p to distance r from it, along the outward normal
    let n = p - core;
    let dist = length(n);
    var on_surface = p;
    if dist > 0.0 {
        on_surface = core + n * (r / dist);
    }
    return ShapeSurface(on_surface, n);
}
