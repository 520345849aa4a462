// The real roots of a polynomial of degree at most 6 in an interval, by
// isolation with the derivative cascade and safeguarded Newton in each
// bracket. Twin: src/shapes/poly.rs (its module doc states the method and
// which roots count: sign changes, with an end at exactly 0 not negative).

// The highest degree solved
const POLY_MAX_DEGREE: u32 = 6u;
// The iteration cap of each bracket's refinement
const POLY_MAX_STEPS: u32 = 32u;

struct PolyRoots {
    count: u32,
    t: array<f32, 6>,
}

fn poly_derivative_coefficient(c: array<f32, 7>, order: u32, i: u32) -> f32 {
    var factor = 1.0;
    for (var k = 0u; k < order; k += 1u) {
        factor *= f32(i + order - k);
    }
    return c[i + order] * factor;
}

fn poly_eval(c: array<f32, 7>, degree: u32, order: u32, s: f32) -> vec2<f32> {
    var f = 0.0;
    var df = 0.0;
    for (var k = 0u; k <= degree - order; k += 1u) {
        let i = degree - order - k;
        df = df * s + f;
        f = f * s + poly_derivative_coefficient(c, order, i);
    }
    return vec2<f32>(f, df);
}

fn poly_refine(c: array<f32, 7>, degree: u32, order: u32, s_neg: f32, s_pos: f32, tol: f32) -> f32 {
    var lo = s_neg;
    var hi = s_pos;
    var s = 0.5 * (lo + hi);
    var step_old = abs(hi - lo);
    var step = step_old;
    var f = poly_eval(c, degree, order, s);
    for (var i = 0u; i < POLY_MAX_STEPS; i += 1u) {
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
        f = poly_eval(c, degree, order, s);
        if f.x < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
    }
    return s;
}

fn poly_roots(c: array<f32, 7>, degree_in: u32, lo: f32, hi: f32, tol: f32) -> PolyRoots {
    let degree = min(degree_in, POLY_MAX_DEGREE);
    // The split points of the level being solved: lo, the roots of the level above, hi
    var split = array<f32, 8>(lo, hi, hi, hi, hi, hi, hi, hi);
    var num_split = 2u;
    var roots: PolyRoots;
    // Solve each derivative from the linear one down to the polynomial itself
    for (var level = 0u; level < degree; level += 1u) {
        let order = degree - 1u - level;
        roots = PolyRoots();
        var f_prev = poly_eval(c, degree, order, split[0]).x;
        for (var i = 1u; i < num_split; i += 1u) {
            let f_next = poly_eval(c, degree, order, split[i]).x;
            // One root in each piece whose ends differ in sign
            if (f_prev < 0.0) != (f_next < 0.0) {
                let s_neg = select(split[i], split[i - 1u], f_prev < 0.0);
                let s_pos = select(split[i - 1u], split[i], f_prev < 0.0);
                roots.t[roots.count] = poly_refine(c, degree, order, s_neg, s_pos, tol);
                roots.count += 1u;
            }
            f_prev = f_next;
        }
        // This level's roots split the interval for the next
        for (var i = 0u; i < roots.count; i += 1u) {
            split[i + 1u] = roots.t[i];
        }
        split[roots.count + 1u] = hi;
        num_split = roots.count + 2u;
    }
    return roots;
}
