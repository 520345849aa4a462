//! The unit disk in y = 0, normal +y: an open surface. Part 0.
//!
//! Twin: `shaders/shapes/disk.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "disk"
//! center = [0, 0, 0]  # optional
//! normal = [0, 1, 0]  # optional
//! radius = 1.0        # optional
//! ```
//!
//! The ray meets the plane `y = 0` at `t = -o.y / d.y` and hits when that
//! point lies in the closed disk `x^2 + z^2 <= 1`; the hit is tagged
//! `HIT_OPEN` (the disk has no inside). A ray parallel to the plane, or one
//! lying in it, reports nothing; so does one whose crossing would lie at
//! `|t| >= T_FAR` (a tiny `d.y`), which is detected without dividing, since
//! WGSL may assume finite math and `o.y / d.y` could overflow.

use glam::Vec3;

use super::{hit_tag, HitList, ShapeSurface, HIT_OPEN};

/// `1 / T_FAR`: the crossing `-o.y / d.y` lies within `T_FAR` exactly when
/// `|o.y| * DISK_INV_T_FAR < |d.y|`, a test that cannot overflow.
const DISK_INV_T_FAR: f32 = 1.0e-30;

/// The crossing of the object-space ray `o + t d` with the disk, if any.
pub fn intersect_disk(o: Vec3, d: Vec3) -> HitList {
    let mut hits = HitList::new();
    // Skip rays parallel to the plane or crossing it beyond T_FAR (no division by a tiny d.y)
    if o.y.abs() * DISK_INV_T_FAR >= d.y.abs() {
        return hits;
    }
    // Intersect the plane y = 0 and keep the point if it lies in the disk
    let t = -o.y / d.y;
    let x = o.x + t * d.x;
    let z = o.z + t * d.z;
    if x * x + z * z <= 1.0 {
        hits.insert(t, hit_tag(0, HIT_OPEN));
    }
    hits
}

/// The object-space hit point projected onto `y = 0`, and the normal +y.
pub fn disk_surface(p: Vec3) -> ShapeSurface {
    ShapeSurface { p: Vec3::new(p.x, 0.0, p.z), n: Vec3::Y }
}

/// The disk as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, DQuat, DVec3, Vec4};

    use super::{disk_surface, intersect_disk};
    use crate::error::SceneError;
    use crate::math::disk_uv;
    use crate::shapes::{revolution_bounds, Shape, ShapeArgs, ShapeDef, SHAPE_DISK};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "disk",
        keys: &["center", "normal", "radius"],
        parse,
        solid: false,
        bounds: |_| Some(revolution_bounds(1.0, 0.0, 0.0)),
        csg_intervals: |_| 1,
        intersect: |_, _, o, d| intersect_disk(o, d),
        surface: |_, _, p, _| disk_surface(p),
        shading_normal: None,
        uv: |_, _, p, _| disk_uv(p, 1.0),
        wgsl_file: "shapes/disk.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/disk.wgsl"),
        wgsl_intersect: "intersect_disk(o, d)",
        wgsl_surface: "disk_surface(p)",
        wgsl_shading_normal: None,
        wgsl_uv: "disk_uv(p, 1.0)",
    };

    /// The unit disk in y = 0.
    pub fn shape() -> Shape {
        Shape { kind: SHAPE_DISK, flags: 0, params: Vec4::ZERO, data: Vec::new() }
    }

    /// The unit disk in y = 0 turned to face `normal`, scaled by `radius` and
    /// moved to `center`.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let center = a.point("center", DVec3::ZERO)?;
        let normal = a.unit("normal")?;
        let radius = a.positive("radius", 1.0)?;
        let placement = DMat4::from_translation(center)
            * DMat4::from_quat(DQuat::from_rotation_arc(DVec3::Y, normal))
            * DMat4::from_scale(DVec3::splat(radius));
        Ok((shape(), placement))
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::*;
    use crate::shapes::tag_kind;
    use crate::shared::normal_from_object;
    use glam::{DMat4, DQuat, DVec3};

    /// A seeded uniform number in [-1, 1).
    fn rng(seed: u32) -> impl FnMut() -> f64 {
        let mut rng = crate::testing::Rng(seed);
        move || rng.signed_f64()
    }

    #[test]
    fn matches_f64_on_seeded_random_rays() {
        let mut next = rng(5);
        let (mut max_t_err, mut max_n_err) = (0.0f64, 0.0f64);
        let (mut rays, mut hits, mut misses, mut skipped) = (0, 0, 0, 0);
        for _ in 0..40_000 {
            let o = DVec3::new(next(), next(), next()) * 4.0;
            let target = DVec3::new(next() * 1.4, next() * 0.3, next() * 1.4);
            let (o32, d32) = (o.as_vec3(), (target - o).normalize().as_vec3());
            // The reference sees exactly the f32 ray the shape sees
            let (o, d) = (o32.as_dvec3(), d32.as_dvec3());
            // Reference in f64: the plane crossing and its distance from the axis
            let t_ref = -o.y / d.y;
            let r = (o + t_ref * d).with_y(0.0).length();
            // Skip rays within 1e-5 of the rim or within 1e-4 of parallel to the disk
            if (r - 1.0).abs() < 1e-5 || d.y.abs() < 1e-4 {
                skipped += 1;
                continue;
            }
            rays += 1;
            let h = intersect_disk(o32, d32);
            if t_ref > 0.0 && r < 1.0 {
                assert_eq!(h.count, 1, "missed: o {o} d {d} ref {t_ref}");
                max_t_err = max_t_err.max((h.t[0] as f64 - t_ref).abs() / t_ref);
                let s = disk_surface(o32 + h.t[0] * d32);
                assert_eq!(s.p.y, 0.0);
                max_n_err = max_n_err.max(s.n.as_dvec3().angle_between(DVec3::Y));
                hits += 1;
            } else {
                assert_eq!(h.count, 0, "spurious hit: o {o} d {d} {h:?}");
                misses += 1;
            }
        }
        eprintln!("FIGURE disk: max_t_rel_err={max_t_err:e} max_normal_err={max_n_err:e} rays={rays}");
        eprintln!("(disk: {hits} hits, {misses} misses, {skipped} rays near the rim or parallel skipped)");
        assert!(hits > 5_000 && misses > 5_000, "hits {hits} misses {misses}");
        assert!(max_t_err < 1e-6, "max t error {max_t_err}");
        assert!(max_n_err == 0.0);
    }

    #[test]
    fn hits_are_open_and_single() {
        let mut next = rng(9);
        for _ in 0..10_000 {
            let o = Vec3::new(next() as f32, next() as f32, next() as f32) * 3.0;
            let d = Vec3::new(next() as f32, next() as f32, next() as f32);
            let h = intersect_disk(o, d);
            assert!(h.count <= 1);
            if h.count == 1 {
                assert_eq!(h.tag[0], hit_tag(0, HIT_OPEN));
                assert_eq!(tag_kind(h.tag[0]), HIT_OPEN);
            }
        }
        // Both sides are seen, and a ray lying in the plane or parallel to it sees nothing
        assert_eq!(intersect_disk(Vec3::new(0.0, 1.0, 0.0), Vec3::NEG_Y).t[0], 1.0);
        assert_eq!(intersect_disk(Vec3::new(0.0, -2.0, 0.0), Vec3::Y).t[0], 2.0);
        assert_eq!(intersect_disk(Vec3::new(-3.0, 0.0, 0.0), Vec3::X).count, 0);
        assert_eq!(intersect_disk(Vec3::new(-3.0, 1.0, 0.0), Vec3::X).count, 0);
        // A tiny d.y puts the crossing beyond T_FAR: no division, no infinity
        for tiny in [1e-45f32, 1e-38, -1e-31] {
            assert_eq!(intersect_disk(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, tiny, 0.0)).count, 0);
        }
        // Starting on the disk: nothing ahead
        assert_eq!(intersect_disk(Vec3::new(0.5, 0.0, 0.0), Vec3::Y).count, 0);
    }

    #[test]
    fn normals_follow_non_uniform_scale_and_rotation() {
        let world_from_object = DMat4::from_translation(DVec3::new(1.0, 0.5, -2.0))
            * DMat4::from_quat(DQuat::from_axis_angle(DVec3::new(0.3, 1.0, 0.8).normalize(), 1.1))
            * DMat4::from_scale(DVec3::new(2.5, 0.3, 0.6));
        let object_from_world = world_from_object.inverse();
        let to_object = object_from_world.as_mat4();
        let n_matrix = normal_from_object(&object_from_world).as_mat3();
        // Reference: the world disk's plane is spanned by the images of x and z;
        // (M z) x (M x) is the image of +y's side for det M > 0
        let n_ref = world_from_object
            .transform_vector3(DVec3::Z)
            .cross(world_from_object.transform_vector3(DVec3::X))
            .normalize();
        let centre = world_from_object.transform_point3(DVec3::ZERO);
        let mut next = rng(31);
        let (mut max_n_err, mut max_t_err, mut hits_seen) = (0.0f64, 0.0f64, 0);
        for _ in 0..10_000 {
            let o_world = DVec3::new(next(), next(), next()).normalize() * 10.0;
            let target = world_from_object.transform_point3(DVec3::new(next(), 0.0, next()));
            let d_world = (target - o_world).normalize();
            let o = to_object.transform_point3(o_world.as_vec3());
            let d = to_object.transform_vector3(d_world.as_vec3());
            let h = intersect_disk(o, d);
            if h.count == 0 || d_world.dot(n_ref).abs() < 1e-2 {
                continue;
            }
            // World t of the plane crossing, in f64
            let t_ref = (centre - o_world).dot(n_ref) / d_world.dot(n_ref);
            max_t_err = max_t_err.max((h.t[0] as f64 - t_ref).abs() / t_ref);
            let n = (n_matrix * disk_surface(o + h.t[0] * d).n).normalize().as_dvec3();
            max_n_err = max_n_err.max(n.angle_between(n_ref));
            hits_seen += 1;
        }
        eprintln!(
            "(disk under transform: max normal error {max_n_err:e} rad, max t error {max_t_err:e}, {hits_seen} hits)"
        );
        assert!(hits_seen > 3_000);
        assert!(max_n_err < 1e-5 && max_t_err < 1e-4, "normal {max_n_err} t {max_t_err}");
    }
}
