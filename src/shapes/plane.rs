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

use super::{hit_tag, HitList, ShapeSurface, HIT_ENTER, HIT_LEAVE};

/// The crossing of the object-space ray `o + t d` with `y = 0`: entering the
/// half-space `y < 0` when the ray goes down, leaving it when it goes up;
/// none for rays parallel to the plane.
pub fn intersect_plane(o: Vec3, d: Vec3) -> HitList {
    let mut hits = HitList::new();
    if d.y != 0.0 {
        let kind = if d.y < 0.0 { HIT_ENTER } else { HIT_LEAVE };
        hits.insert(-o.y / d.y, hit_tag(0, kind));
    }
    hits
}

/// The object-space hit point projected onto `y = 0`, and the normal +y.
pub fn plane_surface(p: Vec3) -> ShapeSurface {
    ShapeSurface { p: Vec3::new(p.x, 0.0, p.z), n: Vec3::Y }
}

/// The plane as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, DQuat, DVec3, Vec4};

    use super::{intersect_plane, plane_surface};
    use crate::error::SceneError;
    use crate::math::plane_uv;
    use crate::shapes::{Shape, ShapeArgs, ShapeDef, SHAPE_PLANE};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "plane",
        keys: &["normal", "distance"],
        parse,
        solid: true,
        bounds: |_| None,
        csg_intervals: |_| 1,
        intersect: |_, _, o, d| intersect_plane(o, d),
        surface: |_, _, p, _| plane_surface(p),
        shading_normal: None,
        uv: |_, _, p, _| plane_uv(p),
        wgsl_file: "shapes/plane.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/plane.wgsl"),
        wgsl_intersect: "intersect_plane(o, d)",
        wgsl_surface: "plane_surface(p)",
        wgsl_shading_normal: None,
        wgsl_uv: "plane_uv(p)",
    };

    /// The plane y = 0.
    pub fn shape() -> Shape {
        Shape { kind: SHAPE_PLANE, flags: 0, params: Vec4::ZERO, data: Vec::new() }
    }

    /// The y = 0 plane turned to face `normal` and moved `distance` along it.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let normal = a.unit("normal")?;
        let distance = a.number("distance", 0.0, f64::NEG_INFINITY, f64::INFINITY)?;
        let placement =
            DMat4::from_translation(normal * distance) * DMat4::from_quat(DQuat::from_rotation_arc(DVec3::Y, normal));
        Ok((shape(), placement))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_closed_form() {
        let o = Vec3::new(0.5, 3.0, -2.0);
        let d = Vec3::new(0.0, -1.0, 1.0).normalize();
        let h = intersect_plane(o, d);
        let expected = 3.0 * 2f64.sqrt();
        assert_eq!((h.count, h.tag[0]), (1, hit_tag(0, HIT_ENTER)));
        assert!((h.t[0] as f64 - expected).abs() < 1e-6);
        assert_eq!(intersect_plane(o, -d).count, 0);
        assert_eq!(intersect_plane(o, Vec3::X).count, 0);
        // From below, going up, the ray leaves the half-space
        let h = intersect_plane(Vec3::new(0.0, -1.0, 0.0), Vec3::Y);
        assert_eq!((h.count, h.t[0], h.tag[0]), (1, 1.0, hit_tag(0, HIT_LEAVE)));
    }
}
