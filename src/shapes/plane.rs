//! The plane `y = 0` with normal +y: the boundary of the half-space solid
//! `y < 0`.
//!
//! Twin: `shaders/shapes/plane.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "plane"
//! normal = [0, 1, 0]   # optional, default +y
//! distance = 0.0       # optional: the plane is dot(normal, p) = distance
//! material = "floor"
//! ```

use glam::Vec3;

use crate::math::NO_HIT;

/// `t` in `(0, t_max)` where the object-space ray `o + t d` meets `y = 0`,
/// or `NO_HIT` (also for rays parallel to the plane).
pub fn intersect_plane(o: Vec3, d: Vec3, t_max: f32) -> f32 {
    if d.y == 0.0 {
        return NO_HIT;
    }
    let t = -o.y / d.y;
    if t > 0.0 && t < t_max {
        return t;
    }
    NO_HIT
}

/// The object-space hit point projected onto `y = 0`, and the normal +y.
pub fn plane_surface(p: Vec3) -> (Vec3, Vec3) {
    (Vec3::new(p.x, 0.0, p.z), Vec3::Y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_closed_form() {
        let o = Vec3::new(0.5, 3.0, -2.0);
        let d = Vec3::new(0.0, -1.0, 1.0).normalize();
        let t = intersect_plane(o, d, f32::MAX);
        let expected = 3.0 * 2f64.sqrt();
        assert!((t as f64 - expected).abs() < 1e-6);
        assert_eq!(intersect_plane(o, -d, f32::MAX), NO_HIT);
        assert_eq!(intersect_plane(o, Vec3::X, f32::MAX), NO_HIT);
        assert_eq!(intersect_plane(o, d, 4.0), NO_HIT);
    }
}
