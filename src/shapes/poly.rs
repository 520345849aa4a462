//! The real roots of a polynomial of low degree (at most 6) in an interval,
//! for the shapes whose crossings are roots of a polynomial in a spline's
//! parameter (lathe, prism).
//!
//! Twin: `shaders/shapes/poly.wgsl`.
//!
//! # Method: isolation by the derivative cascade
//! Between two consecutive roots of `p'` the polynomial `p` is monotone, so
//! it has at most one root there, and one exactly when its sign differs at
//! the two ends. The roots of `p'` are isolated the same way by those of
//! `p''`, and so on down to the derivative of order `degree - 1`, which is
//! linear and solved directly. Walking back up, each level's roots split
//! the interval for the next, and every bracket whose ends differ in sign
//! is refined by safeguarded Newton (a Newton step that would leave the
//! bracket, or shrink it less than bisection would, is replaced by
//! bisection; the torus's solve, Numerical Recipes 9.4 `rtsafe`). No root
//! is ever sought from a guess alone: every one is bracketed first, so none
//! is missed for a bad starting point and none is found twice.
//!
//! # What counts as a root
//! The sign classes are "negative" and "not negative": a root is reported
//! in each piece of `[lo, hi]` (between consecutive roots of `p'`) whose
//! ends fall in different classes. So a simple root is found once; a double
//! root (a tangency, where `p` touches zero without crossing) is not
//! reported, nor is any root of even multiplicity; a triple root is found
//! once. That is of the polynomial as given: in f32, a tangency of the
//! exact problem comes out as a touch, a miss or two crossings a rounding
//! width apart, the three answers a ray grazing within rounding may get.
//! An end where `p` is exactly 0 counts as not negative: a root at
//! `lo` is reported (as `lo`, to within `tol`) when `p` is negative just
//! inside, and a root at `hi` when `p` is negative just before it. Callers
//! that need a half-open rule at the ends of their pieces (spline joints)
//! apply it to the roots returned.
//!
//! # Cost
//! Level `j` has at most `degree - j` roots, each refined in at most
//! [`POLY_MAX_STEPS`] steps: for degree 6, 21 brackets in all, each
//! converging quadratically once Newton takes over.

use glam::Vec2;

/// The highest degree solved.
pub const POLY_MAX_DEGREE: u32 = 6;

/// The iteration cap of each bracket's refinement (bisection alone halves
/// an f32 bracket to its last ulp in fewer).
pub const POLY_MAX_STEPS: u32 = 32;

/// The roots found, increasing.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PolyRoots {
    /// How many entries are used.
    pub count: u32,
    /// The roots, increasing.
    pub t: [f32; POLY_MAX_DEGREE as usize],
}

/// The coefficient of `s^i` in the `order`-th derivative of the polynomial
/// `c` (`c[i + order]` times the falling factorial `(i + order)! / i!`).
pub fn poly_derivative_coefficient(c: &[f32; 7], order: u32, i: u32) -> f32 {
    let mut factor = 1.0;
    for k in 0..order {
        factor *= (i + order - k) as f32;
    }
    c[(i + order) as usize] * factor
}

/// The value and derivative at `s` of the `order`-th derivative of the
/// polynomial `c` of degree `degree`, by Horner's rule.
pub fn poly_eval(c: &[f32; 7], degree: u32, order: u32, s: f32) -> Vec2 {
    let mut f = 0.0;
    let mut df = 0.0;
    for k in 0..=(degree - order) {
        let i = degree - order - k;
        df = df * s + f;
        f = f * s + poly_derivative_coefficient(c, order, i);
    }
    Vec2::new(f, df)
}

/// The root of the `order`-th derivative of `c` in the bracket (`s_neg`,
/// `s_pos`), negative at `s_neg` and not at `s_pos`, by safeguarded Newton
/// to within `tol`.
pub fn poly_refine(c: &[f32; 7], degree: u32, order: u32, s_neg: f32, s_pos: f32, tol: f32) -> f32 {
    let mut lo = s_neg;
    let mut hi = s_pos;
    let mut s = 0.5 * (lo + hi);
    let mut step_old = (hi - lo).abs();
    let mut step = step_old;
    let mut f = poly_eval(c, degree, order, s);
    for _ in 0..POLY_MAX_STEPS {
        if f.x == 0.0 {
            break;
        }
        // Take the Newton step if it stays in the bracket and converges fast enough, else bisect
        if ((s - hi) * f.y - f.x) * ((s - lo) * f.y - f.x) > 0.0 || (2.0 * f.x).abs() > (step_old * f.y).abs() {
            step_old = step;
            step = 0.5 * (hi - lo);
            s = lo + step;
        } else {
            step_old = step;
            step = f.x / f.y;
            s -= step;
        }
        if step.abs() < tol {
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
    s
}

/// The real roots in `[lo, hi]` of `c[0] + c[1] s + ... + c[degree]
/// s^degree` (`degree` at most [`POLY_MAX_DEGREE`]), increasing, each to
/// within `tol`: one wherever the polynomial changes sign (see the module
/// doc for tangencies and the ends).
pub fn poly_roots(c: &[f32; 7], degree: u32, lo: f32, hi: f32, tol: f32) -> PolyRoots {
    let degree = degree.min(POLY_MAX_DEGREE);
    // The split points of the level being solved: lo, the roots of the level above, hi
    let mut split = [hi; POLY_MAX_DEGREE as usize + 2];
    split[0] = lo;
    let mut num_split = 2;
    let mut roots = PolyRoots::default();
    // Solve each derivative from the linear one down to the polynomial itself
    for level in 0..degree {
        let order = degree - 1 - level;
        roots = PolyRoots::default();
        let mut f_prev = poly_eval(c, degree, order, split[0]).x;
        for i in 1..num_split {
            let f_next = poly_eval(c, degree, order, split[i]).x;
            // One root in each piece whose ends differ in sign
            if (f_prev < 0.0) != (f_next < 0.0) {
                let s_neg = if f_prev < 0.0 { split[i - 1] } else { split[i] };
                let s_pos = if f_prev < 0.0 { split[i] } else { split[i - 1] };
                roots.t[roots.count as usize] = poly_refine(c, degree, order, s_neg, s_pos, tol);
                roots.count += 1;
            }
            f_prev = f_next;
        }
        // This level's roots split the interval for the next
        let n = roots.count as usize;
        split[1..=n].copy_from_slice(&roots.t[..n]);
        split[n + 1] = hi;
        num_split = n + 2;
    }
    roots
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    clippy::cast_possible_wrap,
    reason = "test polynomials are built in f64 and stored in f32, of degree at most 6"
)]
mod tests {
    use super::*;
    use crate::testing::Rng;

    /// The coefficients, in f64, of the monic polynomial with `roots`,
    /// times `scale`.
    fn from_roots(roots: &[f64], scale: f64) -> Vec<f64> {
        let mut c = vec![scale];
        for &r in roots {
            // Multiply by (s - r)
            let mut next = vec![0.0; c.len() + 1];
            for (i, &a) in c.iter().enumerate() {
                next[i + 1] += a;
                next[i] -= a * r;
            }
            c = next;
        }
        c
    }

    /// `c` as the solver's f32 array.
    fn as_f32(c: &[f64]) -> [f32; 7] {
        let mut out = [0.0; 7];
        for (o, &x) in out.iter_mut().zip(c) {
            *o = x as f32;
        }
        out
    }

    #[test]
    fn finds_separated_simple_roots_of_every_degree() {
        let mut rng = Rng(11);
        let mut worst = 0.0f64;
        let mut worst_ratio = 0.0f64;
        let mut cases = 0;
        for degree in 1..=6usize {
            for _ in 0..2000 {
                // Roots spread over [-0.5, 1.5], at least 0.1 apart, the solve over [0, 1]: closer
                // roots of degree 6 leave p between them below the rounding of its f32 coefficients
                let mut roots: Vec<f64> = Vec::new();
                while roots.len() < degree {
                    let r = f64::from(rng.range(-0.5, 1.5));
                    if roots.iter().all(|&q| (q - r).abs() > 0.1) {
                        roots.push(r);
                    }
                }
                roots.sort_by(f64::total_cmp);
                let scale = if rng.below(2) == 0 { 1.0 } else { -3.0 };
                let c = as_f32(&from_roots(&roots, scale));
                let found = poly_roots(&c, degree as u32, 0.0, 1.0, 1e-6);
                // Roots within 0.01 of an end may fall either side of it in f32
                let inside: Vec<f64> = roots.iter().copied().filter(|r| *r > 0.0 && *r < 1.0).collect();
                let near_end = roots.iter().any(|r| r.abs() <= 0.01 || (r - 1.0).abs() <= 0.01);
                if near_end {
                    continue;
                }
                assert_eq!(found.count as usize, inside.len(), "degree {degree}: roots {roots:?}, found {found:?}");
                // Each root within the tolerance plus what f32 rounding of p allows there: the
                // rounding of the coefficients and of Horner's rule, a few ulps of sum |c_i| r^i,
                // moves the root by that over |p'(r)|
                let c64: Vec<f64> = c.iter().map(|&x| f64::from(x)).collect();
                for (f, r) in found.t.iter().zip(&inside) {
                    let size: f64 = c64.iter().enumerate().map(|(i, a)| a.abs() * r.powi(i as i32)).sum();
                    let slope: f64 =
                        c64.iter().enumerate().skip(1).map(|(i, a)| i as f64 * a * r.powi(i as i32 - 1)).sum();
                    let bound = 1e-6 + 16.0 * f64::from(f32::EPSILON) * size / slope.abs();
                    let err = (f64::from(*f) - r).abs();
                    worst = worst.max(err);
                    worst_ratio = worst_ratio.max(err / bound);
                }
                cases += 1;
            }
        }
        eprintln!("FIGURE poly: max_root_err={worst:e} max_err_over_rounding_bound={worst_ratio:.3} cases={cases}");
        assert!(worst_ratio <= 1.0, "a root is farther off than rounding explains: {worst_ratio}");
    }

    #[test]
    fn a_double_root_is_a_touch_and_a_triple_one_a_crossing() {
        // (s - 0.5)^2 (s - 0.25), its coefficients exact in f32: one crossing at 0.25, and a
        // touch at 0.5 that rounding may leave untouched or split into two crossings at most
        // a rounding width apart (a grazing ray that hits or misses by that much)
        let c = as_f32(&from_roots(&[0.5, 0.5, 0.25], 1.0));
        let r = poly_roots(&c, 3, 0.0, 1.0, 1e-7);
        assert!(r.count == 1 || r.count == 3, "{r:?}");
        assert!((r.t[0] - 0.25).abs() < 1e-6, "{r:?}");
        if r.count == 3 {
            assert!((r.t[1] - 0.5).abs() < 1e-3 && (r.t[2] - 0.5).abs() < 1e-3, "{r:?}");
        }
        // (s - 0.25)^3: one crossing
        let c = as_f32(&from_roots(&[0.25, 0.25, 0.25], 1.0));
        let r = poly_roots(&c, 3, 0.0, 1.0, 1e-7);
        assert_eq!(r.count, 1, "{r:?}");
        assert!((r.t[0] - 0.25).abs() < 1e-2, "{r:?}");
    }

    #[test]
    fn clustered_roots_are_each_found_in_order() {
        // Six roots 0.1 apart: between them p is a few 1e-6, well above its rounding
        let roots: Vec<f64> = (0..6).map(|i| 0.2 + 0.1 * f64::from(i)).collect();
        let c = as_f32(&from_roots(&roots, 1.0));
        let r = poly_roots(&c, 6, 0.0, 1.0, 1e-7);
        assert_eq!(r.count, 6, "{r:?}");
        for (f, want) in r.t.iter().zip(&roots) {
            assert!((f64::from(*f) - want).abs() < 1e-4, "{r:?}");
        }
        assert!(r.t.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn low_degrees_and_a_vanishing_leading_coefficient() {
        // 2 - 4 s: the root 0.5
        let r = poly_roots(&[2.0, -4.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1, 0.0, 1.0, 1e-7);
        assert_eq!((r.count, r.t[0]), (1, 0.5));
        // Degree 3 asked of a quadratic (leading coefficient 0): s^2 - 0.25
        let r = poly_roots(&[-0.25, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0], 3, 0.0, 1.0, 1e-7);
        assert_eq!(r.count, 1, "{r:?}");
        assert!((r.t[0] - 0.5).abs() < 1e-6);
        // A constant has none
        assert_eq!(poly_roots(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], 0, 0.0, 1.0, 1e-7).count, 0);
    }

    #[test]
    fn derivatives_evaluate_by_the_falling_factorials() {
        // p = 1 + 2s + 3s^2 + 4s^3: p'' = 6 + 24 s, p''' = 24
        let c = [1.0, 2.0, 3.0, 4.0, 0.0, 0.0, 0.0];
        assert_eq!(poly_eval(&c, 3, 0, 2.0), Vec2::new(49.0, 62.0));
        assert_eq!(poly_eval(&c, 3, 2, 0.5), Vec2::new(18.0, 24.0));
        assert_eq!(poly_eval(&c, 3, 3, 0.5), Vec2::new(24.0, 0.0));
    }
}
