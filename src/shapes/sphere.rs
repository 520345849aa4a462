//! The unit sphere at the origin, `x^2 + y^2 + z^2 = 1`.
//!
//! Twin: `shaders/shapes/sphere.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "sphere"
//! center = [0, 1, 0]   # optional, default the origin
//! radius = 1.0         # optional, default 1
//! material = "glass"
//! ```

use glam::Vec3;

use super::{hit_tag, HitList, ShapeSurface, HIT_ENTER, HIT_LEAVE};
use crate::math::quadratic_roots;

/// The crossings of the object-space ray `o + t d` with the unit sphere:
/// entering at the near root, leaving at the far one.
pub fn intersect_sphere(o: Vec3, d: Vec3) -> HitList {
    // Compute sphere quadratic coefficients (half-b form)
    let a = d.dot(d);
    let half_b = o.dot(d);
    let c = o.dot(o) - 1.0;
    // Compute the discriminant from the ray's closest approach to the centre
    // (Haines et al., "Precision Improvements for Ray/Sphere Intersection",
    // Ray Tracing Gems ch. 7): h^2 - ac = a (1 - |f|^2) with f = o - (h/a) d,
    // which keeps its digits for distant and grazing rays where h^2 - ac
    // cancels catastrophically.
    let f = o - (half_b / a) * d;
    let lf = f.length();
    let disc = a * ((1.0 - lf) * (1.0 + lf));
    // List the roots in front of the origin
    let mut hits = HitList::new();
    if let Some((t0, t1)) = quadratic_roots(a, half_b, c, disc) {
        hits.insert(t0, hit_tag(0, HIT_ENTER));
        hits.insert(t1, hit_tag(0, HIT_LEAVE));
    }
    hits
}

/// The object-space hit point projected back onto the sphere (removing the
/// error of `t`), and the outward normal there.
pub fn sphere_surface(p: Vec3) -> ShapeSurface {
    let on_surface = p / p.length();
    ShapeSurface { p: on_surface, n: on_surface }
}

/// The sphere as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, DVec3, Vec4};

    use super::{intersect_sphere, sphere_surface};
    use crate::error::SceneError;
    use crate::math::spherical_uv;
    use crate::shapes::{unit_cube, Shape, ShapeArgs, ShapeDef, SHAPE_SPHERE};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "sphere",
        keys: &["center", "radius"],
        parse,
        solid: true,
        bounds: |_| Some(unit_cube()),
        csg_intervals: |_| 1,
        intersect: |_, _, o, d| intersect_sphere(o, d),
        surface: |_, _, p, _| sphere_surface(p),
        shading_normal: None,
        uv: |_, _, p, _| spherical_uv(p),
        wgsl_file: "shapes/sphere.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/sphere.wgsl"),
        wgsl_intersect: "intersect_sphere(o, d)",
        wgsl_surface: "sphere_surface(p)",
        wgsl_shading_normal: None,
        wgsl_uv: "spherical_uv(p)",
    };

    /// The unit sphere.
    pub fn shape() -> Shape {
        Shape { kind: SHAPE_SPHERE, flags: 0, params: Vec4::ZERO, data: Vec::new() }
    }

    /// The unit sphere scaled by `radius` and moved to `center`.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let center = a.point("center", DVec3::ZERO)?;
        let radius = a.positive("radius", 1.0)?;
        Ok((shape(), DMat4::from_translation(center) * DMat4::from_scale(DVec3::splat(radius))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::NO_HIT;
    use glam::DVec3;

    /// The nearest crossing, or `NO_HIT`.
    fn nearest(o: Vec3, d: Vec3) -> f32 {
        let h = intersect_sphere(o, d);
        if h.count > 0 {
            h.t[0]
        } else {
            NO_HIT
        }
    }

    /// Nearest positive root in f64 of the ray against the unit sphere.
    fn reference(o: DVec3, d: DVec3) -> Option<f64> {
        let a = d.dot(d);
        let h = o.dot(d);
        let c = o.dot(o) - 1.0;
        let disc = h * h - a * c;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        [(-h - s) / a, (-h + s) / a].into_iter().find(|&t| t > 0.0)
    }

    #[test]
    fn matches_f64_on_seeded_random_rays() {
        let mut rng = crate::testing::Rng(1);
        let mut next = || rng.signed_f64();
        let (mut hits, mut misses, mut max_t_err, mut max_n_err) = (0, 0, 0f64, 0f64);
        for _ in 0..20_000 {
            let o = DVec3::new(next(), next(), next()) * 5.0 + DVec3::new(0.0, 0.0, 6.0);
            let target = DVec3::new(next(), next(), next()) * 1.3;
            let d = (target - o).normalize();
            let t = nearest(o.as_vec3(), d.as_vec3());
            match reference(o, d) {
                Some(r) => {
                    // Rays within a hair of tangency may go either way in f32
                    let closest = (o - o.dot(d) * d).length();
                    if (closest - 1.0).abs() < 1e-5 {
                        continue;
                    }
                    assert!(t != NO_HIT, "missed: o {o} d {d} ref {r}");
                    assert!((t as f64 - r).abs() <= 1e-5 * r, "t {t} vs {r}");
                    max_t_err = max_t_err.max((t as f64 - r).abs() / r);
                    // The normal of the projected point against the f64 one
                    let n = sphere_surface(o.as_vec3() + t * d.as_vec3()).n.as_dvec3();
                    max_n_err = max_n_err.max(n.angle_between((o + r * d).normalize()));
                    hits += 1;
                }
                None => {
                    assert_eq!(t, NO_HIT, "spurious hit at {t}: o {o} d {d}");
                    misses += 1;
                }
            }
        }
        assert!(hits > 1000 && misses > 1000, "hits {hits} misses {misses}");
        assert!(max_n_err < 1e-5, "normal error {max_n_err}");
        eprintln!("FIGURE sphere: max_t_rel_err={max_t_err:e} max_normal_err={max_n_err:e} rays={}", hits + misses);
    }

    #[test]
    fn lists_enter_then_leave_and_only_what_is_ahead() {
        let h = intersect_sphere(Vec3::new(-3.0, 0.0, 0.0), Vec3::X);
        assert_eq!(h.count, 2);
        assert_eq!((h.t[0], h.t[1]), (2.0, 4.0));
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(0, HIT_ENTER), hit_tag(0, HIT_LEAVE)));
        // From inside only the leaving crossing is ahead
        let h = intersect_sphere(Vec3::ZERO, Vec3::X);
        assert_eq!((h.count, h.t[0], h.tag[0]), (1, 1.0, hit_tag(0, HIT_LEAVE)));
        // Behind the origin
        assert_eq!(intersect_sphere(Vec3::new(3.0, 0.0, 0.0), Vec3::X).count, 0);
    }

    #[test]
    fn distant_rays_keep_their_precision() {
        // A sphere seen from 10^4 radii away: the naive discriminant loses all
        // of its digits, the closest-approach form keeps them.
        let o = Vec3::new(0.3, 0.0, -1.0e4);
        let t = nearest(o, Vec3::Z);
        let expected = 1.0e4 - (1.0f64 - 0.09).sqrt();
        assert!((t as f64 - expected).abs() < 2e-3, "t {t} vs {expected}");
    }
}
