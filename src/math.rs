//! Ray and scalar helpers shared by every shape and by the shading code.
//!
//! Twin: `shaders/math.wgsl`. Each function here has a WGSL function of the
//! same name with the same operations in the same order, so that the CPU
//! reference path and the GPU path round alike.

use glam::{Mat3, Mat4, Vec2, Vec3};

/// The "infinite" ray extent. WGSL may assume finite math, so no shader
/// relies on `inf`; this large finite value stands in for it on both paths.
pub const T_FAR: f32 = 1.0e30;

/// Returned by the intersection routines when the ray misses.
pub const NO_HIT: f32 = -1.0;

/// Relative size of the offset that moves a secondary ray's origin off the
/// surface it starts on, as a fraction of the magnitude of the terms that
/// produced the hit point (see [`offset_ray_origin`]). 2^-14 is about 500
/// f32 ulps: large enough to dominate the rounding of the object-space
/// transform and the quadratic for transforms with a condition number of up
/// to a few hundred, small enough to be invisible at any image resolution
/// (a shift of 6e-5 of the object's own size).
pub const OFFSET_SCALE: f32 = 1.0 / 16384.0;

/// A ray `origin + t * direction`. World-space directions are unit length,
/// so that `t` is a distance; object-space directions are not renormalised,
/// so that `t` means the same in both spaces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Where it goes.
    pub direction: Vec3,
}

impl Ray {
    /// A ray from `origin` along `direction`.
    pub fn new(origin: Vec3, direction: Vec3) -> Self {
        Self { origin, direction }
    }
}

/// The two real roots `t0 <= t1` of `a t^2 + 2 half_b t + c = 0`, or `None`.
///
/// Solved in the stable form (Numerical Recipes 5.6; pbrt-v4 `Quadratic`):
/// `q = -(half_b + sign(half_b) sqrt(disc))`, `t0 = q / a`, `t1 = c / q`,
/// which never subtracts two nearly equal numbers.
pub fn solve_quadratic(a: f32, half_b: f32, c: f32) -> Option<(f32, f32)> {
    // Compute the discriminant of the half-b form
    let disc = half_b * half_b - a * c;
    quadratic_roots(a, half_b, c, disc)
}

/// The roots of `a t^2 + 2 half_b t + c = 0` given its (quarter)
/// discriminant `disc = half_b^2 - a c`, which callers may compute in a more
/// accurate shape-specific way (see `intersect_sphere`).
pub fn quadratic_roots(a: f32, half_b: f32, c: f32, disc: f32) -> Option<(f32, f32)> {
    if disc < 0.0 || a == 0.0 {
        return None;
    }
    // Take the root that adds magnitudes, then the other by Vieta
    let sign = if half_b >= 0.0 { 1.0 } else { -1.0 };
    let q = -(half_b + sign * disc.sqrt());
    if q == 0.0 {
        // half_b = 0 and disc = 0, so c = 0: a double root at the origin
        return Some((0.0, 0.0));
    }
    let r0 = q / a;
    let r1 = c / q;
    if r0 <= r1 {
        Some((r0, r1))
    } else {
        Some((r1, r0))
    }
}

/// `m` times the point `p` as the sum of its columns scaled by the
/// coordinates, left to right, as separate products and sums: the order
/// glam's `m * p` takes, written out so the WGSL twin is too (a driver may
/// fuse a matrix product's terms into multiply-adds, which round
/// differently).
pub fn transform_point(m: &Mat4, p: Vec3) -> Vec3 {
    m.x_axis.truncate() * p.x + m.y_axis.truncate() * p.y + m.z_axis.truncate() * p.z + m.w_axis.truncate()
}

/// `m` times the direction `v` (see [`transform_point`]).
pub fn transform_vector(m: &Mat4, v: Vec3) -> Vec3 {
    m.x_axis.truncate() * v.x + m.y_axis.truncate() * v.y + m.z_axis.truncate() * v.z
}

/// The 3 x 3 matrix `m` times `n` (see [`transform_point`]).
pub fn transform_normal(m: &Mat3, n: Vec3) -> Vec3 {
    m.x_axis * n.x + m.y_axis * n.y + m.z_axis * n.z
}

/// The largest component of `v`.
pub fn max_component(v: Vec3) -> f32 {
    v.x.max(v.y).max(v.z)
}

/// `atan(a)` for `a` in `[0, 1]`, within about 2 ulp, by Cephes' `atanf`
/// reduction (beyond `tan(pi/8)`, `pi/4 + atan((a - 1) / (a + 1))`) and
/// its minimax polynomial. Made of additions, products and a quotient
/// only, so both paths round it alike: WGSL's `atan2` is not correctly
/// rounded on every device, and a checker edge in surface coordinates
/// would land on different pixels.
pub fn atan_unit(a: f32) -> f32 {
    let mut x = a;
    let mut base = 0.0;
    if a > 0.414_213_57 {
        x = (a - 1.0) / (a + 1.0);
        base = std::f32::consts::FRAC_PI_4;
    }
    let z = x * x;
    let y = (((8.053_744_6e-2 * z - 1.387_768_5e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1) * z * x + x;
    base + y
}

/// `atan2(y, x)` in `(-pi, pi]` from [`atan_unit`] (0 at the origin).
pub fn arctan2(y: f32, x: f32) -> f32 {
    let (ax, ay) = (x.abs(), y.abs());
    if ax == 0.0 && ay == 0.0 {
        return 0.0;
    }
    let swap = ay > ax;
    let mut r = if swap { atan_unit(ax / ay) } else { atan_unit(ay / ax) };
    if swap {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = std::f32::consts::PI - r;
    }
    if y < 0.0 {
        r = -r;
    }
    r
}

/// The longitude of `p` about the +y axis as a fraction of a turn: 0.5
/// towards +z, 0.75 towards +x, 0.25 towards -x (0 and 1 towards -z).
pub fn longitude(p: Vec3) -> f32 {
    0.5 + arctan2(p.x, p.z) / std::f32::consts::TAU
}

/// The spherical coordinates of the direction of `p` from the origin, as
/// surface coordinates: u its [`longitude`], v its latitude from 0 at the
/// bottom pole (-y) to 1 at the top (0.5 at the origin itself).
pub fn spherical_uv(p: Vec3) -> Vec2 {
    let v = 0.5 + arctan2(p.y, (p.x * p.x + p.z * p.z).sqrt()) / std::f32::consts::PI;
    Vec2::new(longitude(p), v)
}

/// The surface coordinates of a point of the plane `y = 0`: u along +x and
/// v along -z, in the plane's own units (an image seen from above, or
/// from a camera looking down -z, reads upright).
pub fn plane_uv(p: Vec3) -> Vec2 {
    Vec2::new(p.x, -p.z)
}

/// The surface coordinates of a point of a disk of radius `r` about the y
/// axis (a cap): its square `[-r, r]` in x and z onto `[0, 1]`, u along +x
/// and v along -z, as a plane's (see `plane_uv`).
pub fn disk_uv(p: Vec3, r: f32) -> Vec2 {
    Vec2::new(0.5 + 0.5 * p.x / r, 0.5 - 0.5 * p.z / r)
}

/// `d` reflected about the unit normal `n`.
pub fn reflect_dir(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// `d` refracted through a surface with unit normal `n` facing against `d`,
/// where `eta` is the ratio of the refractive index on the incident side to
/// that on the transmitted side (Snell's law). `None` on total internal
/// reflection.
pub fn refract_dir(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    if k < 0.0 {
        return None;
    }
    Some(eta * d + (eta * cos_i - k.sqrt()) * n)
}

/// The reflectance of a smooth dielectric interface for unpolarised light
/// (the mean of the Fresnel equations' s and p terms), met at `cos_i` (the
/// cosine between the incident ray and the normal, positive) with `eta`
/// the index on the incident side over the index beyond; 1 beyond the
/// critical angle (total internal reflection). `cos_i` is clamped to
/// `[0, 1]`.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    // A shading normal may face slightly away from the ray
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let r_s = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_p = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_s * r_s + r_p * r_p)
}

/// Moves a hit point `p` off its surface to the side of the unit geometric
/// normal `n` that direction `w` leaves by, so that the ray from it does not
/// hit the same surface again (shadow acne, speckles).
///
/// `p_mag` is the componentwise sum of the magnitudes of the terms that
/// produced `p` (`|world_from_object| * |p_object|`), which bounds the
/// rounding error of `p` the way pbrt-v4's error intervals do; the offset is
/// [`OFFSET_SCALE`] times its largest component, so it scales with the scene
/// (tiny scenes get tiny offsets, huge ones large) and with the placement of
/// the object, and does not depend on the angle of the incoming ray.
pub fn offset_ray_origin(p: Vec3, p_mag: Vec3, n: Vec3, w: Vec3) -> Vec3 {
    let distance = OFFSET_SCALE * max_component(p_mag);
    let offset = if w.dot(n) < 0.0 { -distance } else { distance };
    p + offset * n
}

/// An axis-aligned box, `min <= max` componentwise when not empty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// The lower corner.
    pub min: Vec3,
    /// The upper corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf), the identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f32::INFINITY), max: Vec3::splat(f32::NEG_INFINITY) };

    /// The box with corners `min` and `max`.
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    /// The smallest box holding every point of `points` (empty for none).
    pub fn from_points(points: &[Vec3]) -> Self {
        points.iter().fold(Self::EMPTY, |b, &p| Self { min: b.min.min(p), max: b.max.max(p) })
    }

    /// The smallest box holding both boxes.
    pub fn union(&self, other: &Aabb) -> Aabb {
        Aabb { min: self.min.min(other.min), max: self.max.max(other.max) }
    }

    /// The centre, which the builder sorts and bins by.
    pub fn centroid(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Whether the box holds no point.
    pub fn is_empty(&self) -> bool {
        !(self.min.x <= self.max.x && self.min.y <= self.max.y && self.min.z <= self.max.z)
    }

    /// Half the surface area, `xy + yz + zx` of the extent (0 when empty):
    /// the SAH only uses ratios of areas.
    pub fn half_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let e = self.max - self.min;
        e.x * e.y + e.y * e.z + e.z * e.x
    }

    /// Whether `other` lies inside this box (boundary included).
    pub fn contains(&self, other: &Aabb) -> bool {
        self.min.cmple(other.min).all() && self.max.cmpge(other.max).all()
    }
}

/// One ulp towards -inf (`f32::next_down`, written out for the crate's
/// minimum Rust version); NaN and -inf stay.
pub fn next_down(x: f32) -> f32 {
    if x.is_nan() || x == f32::NEG_INFINITY {
        return x;
    }
    if x == 0.0 {
        return -f32::from_bits(1);
    }
    let bits = x.to_bits();
    f32::from_bits(if x > 0.0 { bits - 1 } else { bits + 1 })
}

/// One ulp towards +inf; NaN and +inf stay.
pub fn next_up(x: f32) -> f32 {
    -next_down(-x)
}

/// `x` rounded up to an f32 (the smallest f32 not below `x`).
#[expect(clippy::cast_possible_truncation, reason = "rounding to f32 is the point; the next line corrects it upward")]
pub fn round_up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        next_up(f)
    } else {
        f
    }
}

/// `x` rounded down to an f32 (the largest f32 not above `x`).
#[expect(clippy::cast_possible_truncation, reason = "rounding to f32 is the point; the next line corrects it downward")]
pub fn round_down(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) > x {
        next_down(f)
    } else {
        f
    }
}

/// The least and greatest values over `[0, h]` of the cubic with the
/// coefficients `c` (increasing powers), in f64, for the bounds of spline
/// shapes on the host: at an end or at a root of its derivative, solved in
/// the stable form of [`solve_quadratic`].
pub fn cubic_range(c: [f64; 4], h: f64) -> (f64, f64) {
    let at = |s: f64| ((c[3] * s + c[2]) * s + c[1]) * s + c[0];
    let (mut lo, mut hi) = (at(0.0).min(at(h)), at(0.0).max(at(h)));
    // The derivative's roots (a linear one when c[3] = 0)
    let (a, half_b, k) = (c[3], c[2], c[1]);
    let mut roots = [f64::NAN; 2];
    if a != 0.0 {
        let disc = half_b * half_b - 3.0 * a * k;
        if disc >= 0.0 {
            let q = -(half_b + half_b.signum() * disc.sqrt());
            roots[0] = q / (3.0 * a);
            if q != 0.0 {
                roots[1] = k / q;
            }
        }
    } else if half_b != 0.0 {
        roots[0] = -k / (2.0 * half_b);
    }
    for s in roots {
        if s > 0.0 && s < h {
            lo = lo.min(at(s));
            hi = hi.max(at(s));
        }
    }
    (lo, hi)
}

/// The linear value of the sRGB-encoded value `x` in `[0, 1]` (IEC
/// 61966-2-1, in f64; values outside `[0, 1]` are clamped): for vertex
/// colours given as numbers.
pub fn srgb_to_linear(x: f64) -> f32 {
    let x = x.clamp(0.0, 1.0);
    let linear = if x <= 0.040_45 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) };
    #[expect(clippy::cast_possible_truncation, reason = "textures are read in f32")]
    let linear = linear as f32;
    linear
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arctan2_is_within_a_few_ulp_of_the_f64_angle_all_around() {
        let mut worst = 0f64;
        for i in 0..20_000 {
            let angle = std::f64::consts::TAU * f64::from(i) / 20_000.0 - std::f64::consts::PI;
            for r in [1e-3f64, 1.0, 7.5e4] {
                #[expect(clippy::cast_possible_truncation, reason = "the f32 point the twins see")]
                let (y, x) = ((r * angle.sin()) as f32, (r * angle.cos()) as f32);
                let exact = f64::from(y).atan2(f64::from(x));
                worst = worst.max((f64::from(arctan2(y, x)) - exact).abs());
            }
        }
        // 2 ulp of pi in f32 is 4.8e-7
        assert!(worst < 5e-7, "arctan2 error {worst:e}");
        assert_eq!(arctan2(0.0, 0.0), 0.0);
        assert_eq!(arctan2(0.0, -1.0), std::f32::consts::PI);
        assert_eq!(arctan2(1.0, 0.0), std::f32::consts::FRAC_PI_2);
        assert_eq!(arctan2(-1.0, 0.0), -std::f32::consts::FRAC_PI_2);
    }

    /// Roots of a t^2 + 2 h t + c = 0 in f64, for reference.
    fn roots_f64(a: f64, h: f64, c: f64) -> Option<(f64, f64)> {
        let disc = h * h - a * c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        Some(((-h - s) / a, (-h + s) / a))
    }

    #[test]
    fn quadratic_matches_f64_on_ordinary_coefficients() {
        for &(a, h, c) in &[(1.0, -3.0, 2.0), (2.0, 0.5, -4.0), (0.25, 1.0, 0.5)] {
            #[expect(clippy::cast_possible_truncation, reason = "the f32 routine gets the coefficients rounded once")]
            let (t0, t1) = solve_quadratic(a as f32, h as f32, c as f32).unwrap();
            let (r0, r1) = roots_f64(a, h, c).unwrap();
            assert!((t0 as f64 - r0).abs() <= 1e-6 * r0.abs().max(1.0), "{t0} vs {r0}");
            assert!((t1 as f64 - r1).abs() <= 1e-6 * r1.abs().max(1.0), "{t1} vs {r1}");
        }
    }

    #[test]
    fn quadratic_is_stable_when_roots_differ_greatly() {
        // t^2 - 2e4 t + 1 = 0: roots near 2e4 and 5e-5. The textbook
        // (-b + sqrt(b^2 - 4ac)) / 2a loses every digit of the small root in f32.
        let (t0, t1) = solve_quadratic(1.0, -1.0e4, 1.0).unwrap();
        let small = 1.0e4 - (1.0e8f64 - 1.0).sqrt();
        assert!(((t0 as f64) - small).abs() / small < 1e-6, "small root {t0} vs {small}");
        assert!(((t1 as f64) - 2.0e4).abs() / 2.0e4 < 1e-6);
        // The naive formula, for contrast, is badly wrong here
        let naive = -(-1.0e4f32) - ((1.0e4f32 * 1.0e4f32) - 1.0).sqrt();
        assert!(((naive as f64) - small).abs() / small > 0.5);
    }

    #[test]
    fn quadratic_reports_no_real_roots_and_double_roots() {
        assert_eq!(solve_quadratic(1.0, 0.0, 1.0), None);
        assert_eq!(solve_quadratic(1.0, 0.0, 0.0), Some((0.0, 0.0)));
        let (t0, t1) = solve_quadratic(1.0, -2.0, 4.0).unwrap();
        assert_eq!((t0, t1), (2.0, 2.0));
    }

    #[test]
    fn snell_law_holds_and_total_internal_reflection_is_detected() {
        let n = Vec3::Y;
        let theta_i = 30f32.to_radians();
        let d = Vec3::new(theta_i.sin(), -theta_i.cos(), 0.0);
        // Air into glass
        let t = refract_dir(d, n, 1.0 / 1.5).unwrap();
        assert!((t.length() - 1.0).abs() < 1e-6);
        let sin_t = t.x;
        assert!((sin_t - theta_i.sin() / 1.5).abs() < 1e-6);
        // Glass into air beyond the critical angle asin(1/1.5) = 41.8 degrees
        let theta = 45f32.to_radians();
        let d = Vec3::new(theta.sin(), -theta.cos(), 0.0);
        assert_eq!(refract_dir(d, n, 1.5), None);
        let theta = 40f32.to_radians();
        let d = Vec3::new(theta.sin(), -theta.cos(), 0.0);
        assert!(refract_dir(d, n, 1.5).is_some());
        // Normal incidence passes straight through
        let t = refract_dir(-Vec3::Y, n, 1.0 / 1.33).unwrap();
        assert!((t - -Vec3::Y).length() < 1e-6);
    }

    #[test]
    fn reflection_mirrors_about_the_normal() {
        let r = reflect_dir(Vec3::new(1.0, -1.0, 0.0), Vec3::Y);
        assert_eq!(r, Vec3::new(1.0, 1.0, 0.0));
    }

    #[test]
    fn offset_moves_to_the_side_of_the_outgoing_direction_and_scales() {
        let p = Vec3::new(1.0, 0.0, 0.0);
        let up = offset_ray_origin(p, Vec3::splat(2.0), Vec3::Y, Vec3::new(0.0, 1.0, 0.0));
        let down = offset_ray_origin(p, Vec3::splat(2.0), Vec3::Y, Vec3::new(0.0, -1.0, 0.0));
        assert!(up.y > 0.0 && down.y < 0.0);
        assert_eq!(up.y, 2.0 * OFFSET_SCALE);
        let big = offset_ray_origin(p * 1e6, Vec3::splat(2e6), Vec3::Y, Vec3::Y);
        assert_eq!(big.y, 2e6 * OFFSET_SCALE);
    }
}
