//! The torus (x^2 + y^2 + z^2 + R^2 - r^2)^2 = 4 R^2 (x^2 + z^2): major radius
//! R = `params.x` in the xz plane, minor radius r = `params.y`. Up to four
//! crossings, from a quartic. Part 0.
//!
//! Twin: `shaders/shapes/torus.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "torus"
//! major_radius = 1.0  # optional
//! minor_radius = 0.25 # optional, less than major_radius
//! ```
//!
//! # How the crossings are found
//!
//! The solid is where the quartic implicit `q(p) = (|p|^2 + R^2 - r^2)^2 -
//! 4 R^2 (x^2 + z^2)` is negative. It factors as `q = g (g + 4 R rho)` with
//! `rho = sqrt(x^2 + z^2)` and `g = (rho - R)^2 + y^2 - r^2` (squared distance
//! to the core circle minus r^2); the second factor is at least `R^2 - r^2 >
//! 0`, so `q` and `g` share their sign and their zeros, and `g` is the one
//! to evaluate: its terms are of size r^2 near the surface, where those of
//! `q` are of size R^4, which for a thin torus (r = R/20) is 25 times more
//! rounding in the position of the surface.
//!
//! Closed-form quartic solvers (Ferrari, Descartes) lose roots in f32 near
//! double roots and where the resolvent cubic is ill-conditioned, which
//! shows as speckles and rings; instead every root is bracketed, so none can
//! be missed and no iteration can diverge:
//! 1. the direction is normalised and the origin moved to the ray's closest
//!    approach to the centre, so the ray parameter `s` and the coefficients
//!    are of the torus's own size even from 10^4 radii away; the move is
//!    computed with exact products of split operands
//!    (`shapes::ray_near_origin`), so the new origin still lies on the
//!    caller's line to within rounding at the torus's scale, not at the
//!    scale of the distance;
//! 2. the line is clipped to a bounding sphere a little larger than R + r,
//!    so both ends of the chord lie strictly outside the solid;
//! 3. the chord is split where `q''` vanishes (a quadratic), so `q'` (a
//!    cubic) is monotone on each piece, and each sign change of `q'` is
//!    solved for a critical point of `q`;
//! 4. between consecutive critical points (and the chord's ends) `q` is
//!    monotone, so it has a root exactly where the sign of `g` changes; each
//!    one is solved by safeguarded Newton (Numerical Recipes' `rtsafe`:
//!    Newton while it stays in the bracket and converges, else bisection).
//!
//! A grazing ray (a double root) hits exactly when `g` is negative at the
//! critical point between the two crossings. An error `delta` in where that
//! point is found changes `g` there by only `g'' delta^2 / 2`, so hit or
//! miss agrees with exact arithmetic up to the rounding of `g` itself; and
//! crossings are found in pairs, from the sign changes of a sequence that
//! starts and ends outside, so enter and leave always alternate. The
//! crossings are then returned to the caller's `t = t_c + s / |d|`.

use glam::{Vec2, Vec3, Vec4};

use super::{hit_tag, ray_near_origin, HitList, ShapeSurface, HIT_ENTER, HIT_LEAVE};
use crate::math::{arctan2, longitude, solve_quadratic};

/// How much larger than R + r the bounding sphere is: there `g >= 2 r (R + r)
/// / 1024 > 0`, so the chord's ends are outside the solid even where the bound
/// touches the outer equator.
const TORUS_BOUND_MARGIN: f32 = 1.0 / 1024.0;

/// Iteration cap of the root solves. Bisection alone takes a bracket as long
/// as the chord, 2.002 (R + r), down to the tolerance in 23 steps; Newton,
/// where it is allowed, converges in far fewer.
const TORUS_MAX_STEPS: u32 = 32;

/// Root tolerance as a fraction of the bound radius: 2^-22, about two f32
/// ulps of the largest `|s|` on the chord.
const TORUS_ROOT_TOL: f32 = 1.0 / 4_194_304.0;

/// Every crossing of the object-space ray `o + t d` with the shape.
pub fn intersect_torus(o: Vec3, d: Vec3, params: Vec4) -> HitList {
    let mut hits = HitList::new();
    let big_r = params.x;
    let r = params.y;
    // Normalise the direction, remembering its length to give back the caller's t
    let len2 = d.dot(d);
    if len2 == 0.0 {
        return hits;
    }
    let len = len2.sqrt();
    let u = d / len;
    // Move the origin to the closest approach to the centre, keeping the
    // digits of the torus's scale (see ray_near_origin)
    let near = ray_near_origin(o, d, len2);
    let (t_c, oc) = (near.t_c, near.oc);
    // Clip the line to the bounding sphere, s in [-h, h]
    let bound = (big_r + r) * (1.0 + TORUS_BOUND_MARGIN);
    let h2 = bound * bound - oc.dot(oc);
    if h2 <= 0.0 {
        return hits;
    }
    let h = h2.sqrt();
    if -t_c * len >= h {
        // The whole chord is behind the ray's origin
        return hits;
    }
    // Compute the coefficients of q'/4 = s^3 + b.x s^2 + b.y s + b.z along oc + s u
    let e = oc.dot(u);
    let k = oc.dot(oc) + (big_r - r) * (big_r + r);
    let two_r2 = 2.0 * big_r * big_r;
    let b = Vec3::new(
        3.0 * e,
        2.0 * e * e + k - two_r2 * (u.x * u.x + u.z * u.z),
        e * k - two_r2 * (oc.x * u.x + oc.z * u.z),
    );
    let tol = TORUS_ROOT_TOL * bound;
    // Split the chord where q''/4 = 3 s^2 + 2 b.x s + b.y vanishes, so q' is monotone on each piece
    let mut split = [-h, h, h, h];
    let mut num_split = 1;
    if let Some((w0, w1)) = solve_quadratic(3.0, b.x, b.y) {
        if w0 > -h && w0 < h {
            split[num_split] = w0;
            num_split += 1;
        }
        if w1 > -h && w1 < h && w1 > w0 {
            split[num_split] = w1;
            num_split += 1;
        }
    }
    split[num_split] = h;
    num_split += 1;
    // Find the critical points of q: one root of q' on each piece where it changes sign
    let mut crit = [-h, h, h, h, h];
    let mut num_crit = 1;
    let mut f_prev = torus_cubic(split[0], b).x;
    for i in 1..num_split {
        let f_next = torus_cubic(split[i], b).x;
        if (f_prev < 0.0) != (f_next < 0.0) {
            let (s_neg, s_pos) = if f_prev < 0.0 { (split[i - 1], split[i]) } else { (split[i], split[i - 1]) };
            crit[num_crit] = torus_root(s_neg, s_pos, false, oc, u, params, b, tol);
            num_crit += 1;
        }
        f_prev = f_next;
    }
    crit[num_crit] = h;
    num_crit += 1;
    // Cross the surface wherever the sign of g changes between consecutive
    // critical points; the chord's ends are outside by construction
    let mut inside_prev = false;
    for i in 1..num_crit {
        let inside_next = i + 1 < num_crit && torus_implicit(oc + crit[i] * u, u, params).x < 0.0;
        if inside_next != inside_prev {
            let (s_neg, s_pos) = if inside_next { (crit[i], crit[i - 1]) } else { (crit[i - 1], crit[i]) };
            let s = torus_root(s_neg, s_pos, true, oc, u, params, b, tol);
            let kind = if inside_next { HIT_ENTER } else { HIT_LEAVE };
            hits.insert(t_c + s / len, hit_tag(0, kind));
        }
        inside_prev = inside_next;
    }
    hits
}

/// The value and the derivative along the unit direction `u` of
/// `g(p) = (rho - R)^2 + y^2 - r^2`, which has the sign and the zeros of the
/// torus's quartic (see the module doc).
fn torus_implicit(p: Vec3, u: Vec3, params: Vec4) -> Vec2 {
    let big_r = params.x;
    let r = params.y;
    // Take the distance from the axis and its rate along u; near the axis,
    // where no root lies, the divisor is held off zero, which keeps the rate
    // within |u| (Cauchy-Schwarz) instead of dividing by nothing
    let rho = (p.x * p.x + p.z * p.z).sqrt();
    let drho = (p.x * u.x + p.z * u.z) / rho.max(TORUS_ROOT_TOL * big_r);
    let a = rho - big_r;
    Vec2::new(a * a + p.y * p.y - r * r, 2.0 * (a * drho + p.y * u.y))
}

/// The value and the derivative of the cubic `q'/4 = s^3 + b.x s^2 + b.y s +
/// b.z`, by Horner's rule.
fn torus_cubic(s: f32, b: Vec3) -> Vec2 {
    Vec2::new(((s + b.x) * s + b.y) * s + b.z, (3.0 * s + 2.0 * b.x) * s + b.y)
}

/// The root in the bracket `(s_neg, s_pos)`, where the function is negative
/// at `s_neg` and positive at `s_pos`, of `g` along `oc + s u` (`surface`) or
/// of the cubic `b`, by safeguarded Newton (Numerical Recipes 9.4, `rtsafe`):
/// a Newton step that would leave the bracket, or would shrink it less than
/// bisection, is replaced by bisection, so the solve cannot diverge and ends
/// within `TORUS_MAX_STEPS`, even at a double root where Newton is slow.
#[allow(clippy::too_many_arguments)]
fn torus_root(s_neg: f32, s_pos: f32, surface: bool, oc: Vec3, u: Vec3, params: Vec4, b: Vec3, tol: f32) -> f32 {
    let mut lo = s_neg;
    let mut hi = s_pos;
    let mut s = 0.5 * (lo + hi);
    let mut step_old = (hi - lo).abs();
    let mut step = step_old;
    let mut f = torus_eval(s, surface, oc, u, params, b);
    for _ in 0..TORUS_MAX_STEPS {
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
        f = torus_eval(s, surface, oc, u, params, b);
        if f.x < 0.0 {
            lo = s;
        } else {
            hi = s;
        }
    }
    s
}

/// The function whose root `torus_root` seeks: `g` along the ray, or the cubic.
fn torus_eval(s: f32, surface: bool, oc: Vec3, u: Vec3, params: Vec4, b: Vec3) -> Vec2 {
    if surface {
        torus_implicit(oc + s * u, u, params)
    } else {
        torus_cubic(s, b)
    }
}

/// The surface coordinates of the torus at `p`: u the longitude about +y
/// (around the ring), v the angle around the tube as a fraction of a turn,
/// 0.5 on the outer equator, 0.75 on top, 0 and 1 on the inner equator.
pub fn torus_uv(p: Vec3, params: Vec4) -> Vec2 {
    let rho = (p.x * p.x + p.z * p.z).sqrt();
    Vec2::new(longitude(p), 0.5 + arctan2(p.y, rho - params.x) / std::f32::consts::TAU)
}

/// The hit point projected onto the torus and the outward normal there:
/// `p` minus its nearest point on the core circle, which is the quartic's
/// gradient direction without its cancellation between terms of size R^4.
pub fn torus_surface(p: Vec3, params: Vec4) -> ShapeSurface {
    let big_r = params.x;
    let r = params.y;
    // Find the nearest point on the core circle (no surface point is on the axis)
    let rho = (p.x * p.x + p.z * p.z).sqrt();
    let core = Vec3::new(p.x, 0.0, p.z) * (big_r / rho.max(TORUS_ROOT_TOL * big_r));
    // Project p to distance r from it, along the outward normal
    let n = p - core;
    let dist = n.length();
    let on_surface = if dist > 0.0 { core + n * (r / dist) } else { p };
    ShapeSurface { p: on_surface, n }
}

/// The torus as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, Vec3, Vec4};

    use super::{intersect_torus, torus_surface, torus_uv};
    use crate::error::SceneError;
    use crate::math::{round_up, Aabb};
    use crate::shapes::{Shape, ShapeArgs, ShapeDef, SHAPE_TORUS};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "torus",
        keys: &["major_radius", "minor_radius"],
        parse,
        solid: true,
        bounds: |s| {
            let r = s.params.y.abs();
            let outer = round_up(s.params.x.abs() as f64 + r as f64);
            Some(Aabb::new(Vec3::new(-outer, -r, -outer), Vec3::new(outer, r, outer)))
        },
        csg_intervals: |_| 2,
        intersect: |prim, _, o, d| intersect_torus(o, d, prim.params),
        surface: |prim, _, p, _| torus_surface(p, prim.params),
        shading_normal: None,
        uv: |prim, _, p, _| torus_uv(p, prim.params),
        wgsl_file: "shapes/torus.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/torus.wgsl"),
        wgsl_intersect: "intersect_torus(o, d, params)",
        wgsl_surface: "torus_surface(p, params)",
        wgsl_shading_normal: None,
        wgsl_uv: "torus_uv(p, params)",
    };

    /// The torus in the xz plane with radii `major` (R) and `minor` (r).
    pub fn shape(major: f32, minor: f32) -> Shape {
        Shape { kind: SHAPE_TORUS, flags: 0, params: Vec4::new(major, minor, 0.0, 0.0), data: Vec::new() }
    }

    /// `major_radius` and `minor_radius`, the minor the smaller.
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the record's type; the values were checked in f64")]
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let major = a.positive("major_radius", 1.0)?;
        let minor = a.positive("minor_radius", 0.25)?;
        if minor >= major {
            let at = a.span_of_any(&["minor_radius", "major_radius"]);
            return a.err(at, format!("{}: minor_radius ({minor}) must be less than major_radius ({major})", a.label));
        }
        Ok((shape(major as f32, minor as f32), DMat4::IDENTITY))
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::*;
    use crate::shapes::{tag_kind, HIT_ENTER, HIT_LEAVE};
    use crate::testing::torus_sd;
    use glam::{DMat3, DMat4, DQuat, DVec3};

    /// The f64 reference: the crossings of the line `o + t d` (t > 0), found by
    /// dense sampling of the exact signed distance to the torus along the
    /// chord of the bounding sphere plus bisection, with the smallest
    /// `|distance|` seen at a sample (how close the ray comes to tangency).
    struct Reference {
        t: Vec<f64>,
        closest: f64,
    }

    fn reference(o: DVec3, d: DVec3, big_r: f64, r: f64) -> Reference {
        const SAMPLES: usize = 8192;
        let len = d.length();
        let u = d / len;
        let tc = -o.dot(u);
        let c = o + tc * u;
        let bound = (big_r + r) * 1.01;
        let h2 = bound * bound - c.length_squared();
        let mut out = Reference { t: Vec::new(), closest: f64::INFINITY };
        if h2 <= 0.0 {
            out.closest = c.length() - (big_r + r);
            return out;
        }
        let h = h2.sqrt();
        // Sample from the ray's origin (or the chord's start) to the chord's end
        let s0 = (-h).max(-tc);
        if s0 >= h {
            return out;
        }
        let at = |s: f64| torus_sd(c + s * u, big_r, r);
        let step = (h - s0) / SAMPLES as f64;
        let mut s_prev = s0;
        let mut f_prev = at(s0);
        out.closest = f_prev.abs();
        for i in 1..=SAMPLES {
            let s = s0 + step * i as f64;
            let f = at(s);
            out.closest = out.closest.min(f.abs());
            if (f < 0.0) != (f_prev < 0.0) {
                // Bisect the sign change to f64 precision
                let (mut a, mut b) = (s_prev, s);
                for _ in 0..80 {
                    let m = 0.5 * (a + b);
                    if (at(m) < 0.0) == (f_prev < 0.0) {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                out.t.push((tc + 0.5 * (a + b)) / len);
            }
            s_prev = s;
            f_prev = f;
        }
        out
    }

    /// Outward unit normal of the torus at `p`, in f64 (the quartic's gradient).
    fn normal_f64(p: DVec3, big_r: f64, r: f64) -> DVec3 {
        let k = p.length_squared() + big_r * big_r - r * r;
        (4.0 * k * p - 8.0 * big_r * big_r * DVec3::new(p.x, 0.0, p.z)).normalize()
    }

    /// A seeded stream of numbers in [-1, 1).
    fn rng(seed: u32) -> impl FnMut() -> f64 {
        let mut rng = crate::testing::Rng(seed);
        move || rng.signed_f64()
    }

    /// A random torus (R, r) and a ray at it, from outside or from inside.
    fn random_case(next: &mut impl FnMut() -> f64) -> (f64, f64, DVec3, DVec3) {
        let big_r = 0.5 + 1.5 * (next() * 0.5 + 0.5);
        let r = big_r * (0.05 + 0.85 * (next() * 0.5 + 0.5));
        let o = DVec3::new(next(), next(), next()) * 3.0 * (big_r + r);
        let target = DVec3::new(next(), next() * r / big_r, next()) * (big_r + r);
        // Directions of any length: t is the caller's
        let d = (target - o) * (0.5 + 2.0 * (next() * 0.5 + 0.5));
        (big_r, r, o, d)
    }

    #[test]
    fn matches_f64_on_seeded_random_rays() {
        let mut next = rng(7);
        let (mut max_t, mut max_n, mut rays, mut hit_rays, mut miss_rays) = (0.0f64, 0.0f64, 0, 0, 0);
        for _ in 0..4000 {
            let (big_r, r, o, d) = random_case(&mut next);
            let (of, df) = (o.as_vec3(), d.as_vec3());
            let params = Vec4::new(big_r as f32, r as f32, 0.0, 0.0);
            // The reference sees the f32 ray exactly
            let (o, d) = (of.as_dvec3(), df.as_dvec3());
            let (big_r, r) = (params.x as f64, params.y as f64);
            let re = reference(o, d, big_r, r);
            // Rays within 1e-5 (R + r) of tangency may go either way in f32
            if re.closest < 1e-5 * (big_r + r) {
                continue;
            }
            rays += 1;
            let hits = intersect_torus(of, df, params);
            assert_eq!(hits.count as usize, re.t.len(), "o {o} d {d} R {big_r} r {r}: {hits:?} vs {:?}", re.t);
            if re.t.is_empty() {
                miss_rays += 1;
                continue;
            }
            hit_rays += 1;
            for (i, &t_ref) in re.t.iter().enumerate() {
                let t = hits.t[i] as f64;
                let err = (t - t_ref).abs() / t_ref;
                assert!(err < 1e-4, "t {t} vs {t_ref} (o {o} d {d} R {big_r} r {r})");
                max_t = max_t.max(err);
                // Normal at the f32 hit against the f64 gradient at the reference point
                let s = torus_surface(of + hits.t[i] * df, params);
                let n_ref = normal_f64(o + t_ref * d, big_r, r);
                let angle = s.n.as_dvec3().normalize().dot(n_ref).clamp(-1.0, 1.0).acos();
                assert!(angle < 1e-3, "normal off by {angle} at t {t_ref}");
                max_n = max_n.max(angle);
            }
        }
        eprintln!("FIGURE torus: max_t_rel_err={max_t:e} max_normal_err={max_n:e} rays={rays}");
        assert!(hit_rays > 1000 && miss_rays > 300, "hits {hit_rays} misses {miss_rays}");
        assert!(max_t < 1e-4 && max_n < 1e-3);
    }

    #[test]
    fn four_crossings_along_the_equator_alternate_enter_and_leave() {
        let params = Vec4::new(1.0, 0.25, 0.0, 0.0);
        let h = intersect_torus(Vec3::new(-3.0, 0.0, 0.0), Vec3::X, params);
        assert_eq!(h.count, 4);
        for (t, expected) in h.t.iter().zip([1.75, 2.25, 3.75, 4.25]) {
            assert!((t - expected).abs() < 1e-6, "{:?}", h.t);
        }
        let kinds: Vec<u32> = h.tag.iter().map(|&t| tag_kind(t)).collect();
        assert_eq!(kinds, [HIT_ENTER, HIT_LEAVE, HIT_ENTER, HIT_LEAVE]);
        // Down the axis, through the hole: nothing
        assert_eq!(intersect_torus(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y, params).count, 0);
        // From the centre of the hole to the inner wall and out
        let h = intersect_torus(Vec3::ZERO, Vec3::Z * 2.0, params);
        assert_eq!(h.count, 2);
        assert!((h.t[0] - 0.375).abs() < 1e-6 && (h.t[1] - 0.625).abs() < 1e-6, "{:?}", h.t);
    }

    #[test]
    fn parity_holds_from_outside_and_from_inside() {
        let mut next = rng(99);
        let (mut outside, mut inside) = (0, 0);
        for _ in 0..20_000 {
            let (big_r, r, o, d) = random_case(&mut next);
            let params = Vec4::new(big_r as f32, r as f32, 0.0, 0.0);
            // Half the rays start inside the tube, at a random point of it
            let from_inside = next() > 0.0;
            if !from_inside && torus_sd(o, big_r, r) < 1e-3 * r {
                continue;
            }
            let o = if from_inside {
                let phi = next() * std::f64::consts::PI;
                let (a, rad) = (next() * std::f64::consts::PI, r * 0.9 * (next() * 0.5 + 0.5));
                let ring = DVec3::new(phi.cos(), 0.0, phi.sin());
                ring * (big_r + rad * a.cos()) + DVec3::Y * rad * a.sin()
            } else {
                o
            };
            let hits = intersect_torus(o.as_vec3(), d.as_vec3(), params);
            let first = if from_inside { HIT_LEAVE } else { HIT_ENTER };
            for i in 0..hits.count as usize {
                let expected = if i % 2 == 0 { first } else { first ^ 1 };
                assert_eq!(tag_kind(hits.tag[i]), expected, "o {o} d {d}: {hits:?}");
            }
            if from_inside {
                assert_eq!(hits.count % 2, 1, "from inside, o {o} d {d}: {hits:?}");
                inside += 1;
            } else {
                assert_eq!(hits.count % 2, 0, "from outside, o {o} d {d}: {hits:?}");
                // A ray that starts outside the bound sees every crossing
                outside += 1;
            }
        }
        assert!(inside > 5000 && outside > 5000);
    }

    #[test]
    fn normals_follow_non_uniform_scale_and_rotation() {
        let mut next = rng(3);
        let params = Vec4::new(1.0, 0.3, 0.0, 0.0);
        let (big_r, r) = (1.0, params.y as f64);
        let mut checked = 0;
        let mut max_n = 0.0f64;
        for _ in 0..2000 {
            // Place the torus with a non-uniform scale and a rotation
            let axis = DVec3::new(next(), next(), next()).normalize();
            let world_from_object = DMat4::from_scale_rotation_translation(
                DVec3::new(1.0 + next().abs() * 2.0, 0.3 + next().abs(), 1.5 + next()),
                DQuat::from_axis_angle(axis, next() * 3.0),
                DVec3::new(next(), next(), next()) * 2.0,
            );
            let object_from_world = world_from_object.inverse();
            let normal_from_object = DMat3::from_mat4(object_from_world).transpose();
            // Shoot a world ray at a point near the placed torus
            let target = world_from_object.transform_point3(DVec3::new(next(), next() * 0.3, next()) * 1.3);
            let wo = DVec3::new(next(), next(), next()).normalize() * 8.0;
            let wd = (target - wo).normalize();
            let o = object_from_world.transform_point3(wo);
            let d = object_from_world.transform_vector3(wd);
            let re = reference(o.as_vec3().as_dvec3(), d.as_vec3().as_dvec3(), big_r, r);
            if re.t.is_empty() || re.closest < 1e-5 {
                continue;
            }
            let hits = intersect_torus(o.as_vec3(), d.as_vec3(), params);
            assert!(hits.count > 0, "missed");
            let s = torus_surface(o.as_vec3() + hits.t[0] * d.as_vec3(), params);
            let n = (normal_from_object * s.n.as_dvec3()).normalize();
            // Reference: the gradient of the world implicit by central differences
            let world_sd = |x: DVec3| torus_sd(object_from_world.transform_point3(x), big_r, r);
            let wp = wo + re.t[0] * wd;
            let eps = 1e-6;
            let grad = DVec3::new(
                world_sd(wp + DVec3::X * eps) - world_sd(wp - DVec3::X * eps),
                world_sd(wp + DVec3::Y * eps) - world_sd(wp - DVec3::Y * eps),
                world_sd(wp + DVec3::Z * eps) - world_sd(wp - DVec3::Z * eps),
            )
            .normalize();
            let angle = n.dot(grad).clamp(-1.0, 1.0).acos();
            assert!(angle < 2e-3, "normal off by {angle}");
            max_n = max_n.max(angle);
            checked += 1;
        }
        eprintln!("FIGURE torus transformed: max_normal_err={max_n:e} rays={checked}");
        assert!(checked > 300, "only {checked} hits");
    }

    #[test]
    fn distant_rays_keep_their_precision() {
        // From 10^4 radii away, straight at the tube's near side
        let params = Vec4::new(1.0, 0.05, 0.0, 0.0);
        let o = Vec3::new(0.0, 0.01, -1.0e4);
        let h = intersect_torus(o, Vec3::Z, params);
        assert_eq!(h.count, 4, "{h:?}");
        let expected = 1.0e4 - 1.0 - (0.05f64 * 0.05 - 0.0001).sqrt();
        assert!((h.t[0] as f64 - expected).abs() < 2e-3, "t {} vs {expected}", h.t[0]);
        // And a ray that passes the tube by 1e-3 R misses it
        let h = intersect_torus(Vec3::new(0.0, 0.051, -1.0e4), Vec3::Z, params);
        assert_eq!(h.count, 0, "{h:?}");
    }

    #[test]
    fn surface_points_are_projected_onto_the_torus() {
        let params = Vec4::new(2.0, 0.5, 0.0, 0.0);
        let s = torus_surface(Vec3::new(2.6, 0.01, 0.0), params);
        assert!((s.p - Vec3::new(2.0 + 0.5 * 0.6 / 0.6000833, 0.5 * 0.01 / 0.6000833, 0.0)).length() < 1e-5);
        assert!(s.n.normalize().dot(Vec3::X) > 0.999);
    }
}
