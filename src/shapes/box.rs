//! The cube [-1, 1]^3, by the slab method. Parts: 0..=5 are the faces -x, +x, -y, +y, -z, +z.
//!
//! Twin: `shaders/shapes/box.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "box"
//! min = [-1, 0, -1]   # optional convenience: the box [min, max]
//! max = [1, 2, 1]
//! ```
//!
//! The ray is clipped against the three slabs `-1 <= x_i <= 1`: it enters at
//! the largest of the three near-plane crossings and leaves at the smallest
//! of the three far-plane crossings.
//! WGSL may assume finite math, so nothing divides by zero or relies on
//! `1 / 0 = inf`:
//! - an axis the ray does not move along (`d_i == 0`, either sign of zero) is
//!   handled explicitly: the ray is inside that slab for every `t` or never;
//! - a crossing whose `|t|` would reach `T_FAR` (a tiny but nonzero `d_i`)
//!   is clamped to `±T_FAR` without dividing (see [`box_plane_t`]), and
//!   crossings at `±T_FAR` are not reported.
//!
//! Boundary rules (the box is the closed set [-1, 1]^3):
//! - a ray lying exactly in a face plane, parallel to it (`|o_i| == 1`,
//!   `d_i == 0`), is inside that slab: it reports the faces it enters and
//!   leaves by, like a ray just inside;
//! - a ray that only touches the box (through an edge or corner, so the
//!   entering and leaving `t` are equal) reports both crossings at that `t`,
//!   entering first, so the count stays even;
//! - when two slabs bound the interval at the same `t` (the ray enters or
//!   leaves through an edge or corner), the lower axis names the face: x
//!   before y before z.

use glam::{Vec2, Vec3};

use super::{hit_tag, HitList, ShapeSurface, HIT_ENTER, HIT_LEAVE};
use crate::math::T_FAR;

/// `1 / T_FAR`: a crossing `num / d` is within `T_FAR` exactly when
/// `|num| * BOX_INV_T_FAR < |d|`, a test that cannot overflow (unlike
/// `|num| < T_FAR * |d|` for large `d`).
const BOX_INV_T_FAR: f32 = 1.0e-30;

/// The ray parameter `num / d` of a plane crossing, or `±T_FAR` (the sign of
/// `num / d`) when it lies that far or farther: a tiny `d` would otherwise
/// overflow to infinity. `d` must be nonzero.
fn box_plane_t(num: f32, d: f32) -> f32 {
    // Divide only when the quotient is known to stay below T_FAR
    if num.abs() * BOX_INV_T_FAR < d.abs() {
        return num / d;
    }
    if (num < 0.0) == (d < 0.0) {
        T_FAR
    } else {
        -T_FAR
    }
}

/// The crossings of the object-space ray `o + t d` with the cube: entering
/// through the face that bounds the slab intervals from below, leaving
/// through the one that bounds them from above (rules at edges and faces in
/// the module doc).
pub fn intersect_box(o: Vec3, d: Vec3) -> HitList {
    let mut hits = HitList::new();
    let mut t_enter = -T_FAR;
    let mut t_leave = T_FAR;
    let mut enter_part = 0u32;
    let mut leave_part = 0u32;
    for axis in 0..3usize {
        let o_i = o[axis];
        let d_i = d[axis];
        // Handle an axis the ray does not move along: inside the slab for every t, or never
        if d_i == 0.0 {
            if !(-1.0..=1.0).contains(&o_i) {
                return hits;
            }
            continue;
        }
        // Find where the ray crosses the slab's two planes
        let t_lo = box_plane_t(-1.0 - o_i, d_i);
        let t_hi = box_plane_t(1.0 - o_i, d_i);
        // Order them: moving towards +axis, the ray meets the -axis face first
        #[expect(clippy::cast_possible_truncation, reason = "axis < 3")]
        let lo_part = 2 * axis as u32;
        let (t_near, near_part, t_far, far_part) =
            if d_i > 0.0 { (t_lo, lo_part, t_hi, lo_part + 1) } else { (t_hi, lo_part + 1, t_lo, lo_part) };
        // Narrow the interval, keeping the face of each bound (lower axis wins ties)
        if t_near > t_enter {
            t_enter = t_near;
            enter_part = near_part;
        }
        if t_far < t_leave {
            t_leave = t_far;
            leave_part = far_part;
        }
    }
    // Report the crossings when the slab intervals overlap, except those clamped to T_FAR
    if t_enter <= t_leave {
        if t_enter < T_FAR {
            hits.insert(t_enter, hit_tag(enter_part, HIT_ENTER));
        }
        if t_leave < T_FAR {
            hits.insert(t_leave, hit_tag(leave_part, HIT_LEAVE));
        }
    }
    hits
}

/// The surface coordinates of the box at `p` on face `part`: each face's
/// square onto `[0, 1]^2`, upright and unmirrored seen from outside: on the
/// side faces v runs up +y; on the top u runs along +x and v along -z, on
/// the bottom u along +x and v along +z.
pub fn box_uv(p: Vec3, part: u32) -> Vec2 {
    let f = match part {
        0 => Vec2::new(p.z, p.y),
        1 => Vec2::new(-p.z, p.y),
        2 => Vec2::new(p.x, p.z),
        3 => Vec2::new(p.x, -p.z),
        4 => Vec2::new(-p.x, p.y),
        _ => Vec2::new(p.x, p.y),
    };
    Vec2::splat(0.5) + 0.5 * f
}

/// The hit point snapped onto face `part` (its coordinate set exactly to
/// ±1, the other two clamped to [-1, 1]) and that face's outward normal.
pub fn box_surface(p: Vec3, part: u32) -> ShapeSurface {
    // Find the face's axis and side
    let axis = (part / 2) as usize;
    let side = if part % 2 == 1 { 1.0 } else { -1.0 };
    // Snap the point onto the face
    let mut on_face = p.clamp(Vec3::splat(-1.0), Vec3::splat(1.0));
    on_face[axis] = side;
    let mut n = Vec3::ZERO;
    n[axis] = side;
    ShapeSurface { p: on_face, n }
}

/// The box as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, DVec3, Vec4};

    use super::{box_surface, box_uv, intersect_box};
    use crate::error::SceneError;
    use crate::shapes::{unit_cube, Shape, ShapeArgs, ShapeDef, SHAPE_BOX};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "box",
        keys: &["min", "max"],
        parse,
        solid: true,
        bounds: |_| Some(unit_cube()),
        csg_intervals: |_| 1,
        intersect: |_, _, o, d| intersect_box(o, d),
        surface: |_, _, p, part| box_surface(p, part),
        shading_normal: None,
        uv: |_, _, p, part| box_uv(p, part),
        wgsl_file: "shapes/box.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/box.wgsl"),
        wgsl_intersect: "intersect_box(o, d)",
        wgsl_surface: "box_surface(p, part)",
        wgsl_shading_normal: None,
        wgsl_uv: "box_uv(p, part)",
    };

    /// The cube [-1, 1]^3.
    pub fn shape() -> Shape {
        Shape { kind: SHAPE_BOX, flags: 0, params: Vec4::ZERO, data: Vec::new() }
    }

    /// The cube from -1 to 1 scaled and moved onto `min`..`max`.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let lo = a.point("min", DVec3::splat(-1.0))?;
        let hi = a.point("max", DVec3::splat(1.0))?;
        if (hi - lo).min_element() <= 0.0 {
            return a
                .err(a.span_of_any(&["max", "min"]), format!("{}: every component of max must exceed min", a.label));
        }
        Ok((shape(), DMat4::from_translation((lo + hi) * 0.5) * DMat4::from_scale((hi - lo) * 0.5)))
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::*;
    use crate::shapes::{tag_kind, tag_part};
    use crate::shared::normal_from_object;
    use glam::{DMat4, DQuat, DVec3};

    /// A seeded uniform number in [-1, 1).
    fn rng(seed: u32) -> impl FnMut() -> f64 {
        let mut rng = crate::testing::Rng(seed);
        move || rng.signed_f64()
    }

    /// Every crossing of the ray with the cube in f64, found face by face
    /// (an independent method: each of the six face planes is intersected
    /// and the point kept if it lies in that face's square), with the face's
    /// part, in increasing t; `None` if any crossing is within `margin` of an
    /// edge of its face (where the two methods may fairly disagree).
    fn reference(o: DVec3, d: DVec3, margin: f64) -> Option<Vec<(f64, u32)>> {
        let mut out = Vec::new();
        for part in 0..6u32 {
            let axis = (part / 2) as usize;
            let side = if part % 2 == 1 { 1.0 } else { -1.0 };
            if d[axis] == 0.0 {
                continue;
            }
            let t = (side - o[axis]) / d[axis];
            let p = o + t * d;
            let (u, v) = (p[(axis + 1) % 3].abs(), p[(axis + 2) % 3].abs());
            if u <= 1.0 + margin && v <= 1.0 + margin {
                if u > 1.0 - margin || v > 1.0 - margin {
                    return None;
                }
                if t > 0.0 {
                    out.push((t, part));
                }
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        Some(out)
    }

    #[test]
    fn matches_f64_on_seeded_random_rays() {
        let mut next = rng(7);
        let (mut max_t_err, mut max_n_err) = (0.0f64, 0.0f64);
        let (mut rays, mut misses, mut skipped) = (0, 0, 0);
        for i in 0..40_000 {
            // Start outside (most rays) or inside, aiming at points around the cube
            let o = if i % 4 == 0 {
                DVec3::new(next(), next(), next()) * 0.95
            } else {
                DVec3::new(next(), next(), next()).normalize() * (3.0 + 2.0 * next())
            };
            let target = DVec3::new(next(), next(), next()) * 1.5;
            let (o32, d32) = (o.as_vec3(), (target - o).normalize().as_vec3());
            // The reference sees exactly the f32 ray the shape sees
            let (o, d) = (o32.as_dvec3(), d32.as_dvec3());
            let Some(expected) = reference(o, d, 1e-5) else {
                skipped += 1;
                continue;
            };
            let hits = intersect_box(o32, d32);
            assert_eq!(hits.count as usize, expected.len(), "o {o} d {d}: {hits:?} vs {expected:?}");
            if expected.is_empty() {
                misses += 1;
            }
            for (k, &(t_ref, part_ref)) in expected.iter().enumerate() {
                let (t, tag) = (hits.t[k], hits.tag[k]);
                assert_eq!(tag_part(tag), part_ref, "face of crossing {k}: o {o} d {d}");
                max_t_err = max_t_err.max((t as f64 - t_ref).abs() / t_ref);
                let s = box_surface(o32 + t * d32, tag_part(tag));
                let mut n_ref = DVec3::ZERO;
                n_ref[(part_ref / 2) as usize] = if part_ref % 2 == 1 { 1.0 } else { -1.0 };
                max_n_err = max_n_err.max(s.n.as_dvec3().angle_between(n_ref));
            }
            rays += 1;
        }
        eprintln!("FIGURE box: max_t_rel_err={max_t_err:e} max_normal_err={max_n_err:e} rays={rays}");
        eprintln!("(box: {misses} misses, {skipped} rays within 1e-5 of an edge skipped)");
        assert!(rays > 30_000 && misses > 3_000, "rays {rays} misses {misses}");
        assert!(max_t_err < 1e-6, "max t error {max_t_err}");
        assert!(max_n_err == 0.0, "max normal error {max_n_err}");
    }

    #[test]
    fn tags_alternate_and_rays_from_inside_leave_first() {
        let mut next = rng(11);
        for _ in 0..20_000 {
            let d = DVec3::new(next(), next(), next()).as_vec3();
            // From outside: nothing, or enter then leave
            let o = DVec3::new(next(), next(), next()).normalize().as_vec3() * 4.0;
            let h = intersect_box(o, (Vec3::new(next() as f32, next() as f32, next() as f32) * 1.2 - o).normalize());
            assert!(h.count == 0 || h.count == 2, "{h:?}");
            if h.count == 2 {
                assert_eq!((tag_kind(h.tag[0]), tag_kind(h.tag[1])), (HIT_ENTER, HIT_LEAVE));
                assert!(h.t[0] <= h.t[1]);
            }
            // From inside: one leaving crossing
            let inside = Vec3::new(next() as f32, next() as f32, next() as f32) * 0.99;
            let h = intersect_box(inside, d);
            assert_eq!((h.count, tag_kind(h.tag[0])), (1, HIT_LEAVE), "o {inside} d {d}");
        }
    }

    #[test]
    fn normals_follow_non_uniform_scale_and_rotation() {
        // Place the cube with a rotation, a non-uniform scale and a translation
        let world_from_object = DMat4::from_translation(DVec3::new(0.5, -1.0, 2.0))
            * DMat4::from_quat(DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 0.7))
            * DMat4::from_scale(DVec3::new(3.0, 0.4, 1.5));
        let object_from_world = world_from_object.inverse();
        let to_object = object_from_world.as_mat4();
        let n_matrix = normal_from_object(&object_from_world).as_mat3();
        let mut next = rng(23);
        let (mut max_n_err, mut hits_seen) = (0.0f64, 0);
        for _ in 0..10_000 {
            let o_world = DVec3::new(next(), next(), next()).normalize() * 12.0;
            let target = world_from_object.transform_point3(DVec3::new(next(), next(), next()) * 1.2);
            let d_world = (target - o_world).normalize();
            // Move the ray into object space as the renderer does
            let o = to_object.transform_point3(o_world.as_vec3());
            let d = to_object.transform_vector3(d_world.as_vec3());
            let h = intersect_box(o, d);
            if h.count == 0 {
                continue;
            }
            let part = tag_part(h.tag[0]);
            let p = o + h.t[0] * d;
            // Skip hits within a hair of an edge, where the face is ambiguous
            let q = p.abs();
            if [q.x, q.y, q.z].iter().filter(|&&c| c > 1.0 - 1e-4).count() > 1 {
                continue;
            }
            let n = (n_matrix * box_surface(p, part).n).normalize().as_dvec3();
            // Reference: the world-space plane of the face through three of its
            // transformed corners, turned away from the box's centre
            let axis = (part / 2) as usize;
            let side = if part % 2 == 1 { 1.0 } else { -1.0 };
            let corner = |u: f64, v: f64| {
                let mut c = DVec3::ZERO;
                c[axis] = side;
                c[(axis + 1) % 3] = u;
                c[(axis + 2) % 3] = v;
                world_from_object.transform_point3(c)
            };
            let (c0, c1, c2) = (corner(-1.0, -1.0), corner(1.0, -1.0), corner(-1.0, 1.0));
            let mut n_ref = (c1 - c0).cross(c2 - c0).normalize();
            if n_ref.dot(c0 - world_from_object.transform_point3(DVec3::ZERO)) < 0.0 {
                n_ref = -n_ref;
            }
            max_n_err = max_n_err.max(n.angle_between(n_ref));
            hits_seen += 1;
        }
        eprintln!("(box under transform: max normal error {max_n_err:e} rad over {hits_seen} hits)");
        assert!(hits_seen > 3_000);
        assert!(max_n_err < 1e-5, "max normal error {max_n_err}");
    }

    #[test]
    fn zero_and_tiny_direction_components_stay_finite() {
        // Axis-aligned: exact crossings, the other axes parallel
        let h = intersect_box(Vec3::new(-3.0, 0.5, -0.25), Vec3::X);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 2.0, 4.0));
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(0, HIT_ENTER), hit_tag(1, HIT_LEAVE)));
        // Negative zeros behave as zeros
        let h = intersect_box(Vec3::new(0.5, 3.0, 0.0), Vec3::new(-0.0, -1.0, -0.0));
        assert_eq!((h.count, h.t[0], h.t[1], tag_part(h.tag[0]), tag_part(h.tag[1])), (2, 2.0, 4.0, 3, 2));
        // Parallel to a slab and outside it: never inside
        assert_eq!(intersect_box(Vec3::new(-3.0, 1.5, 0.0), Vec3::X).count, 0);
        // Tiny components: crossings beyond T_FAR are dropped, none is inf or NaN
        for tiny in [1e-45f32, 1e-38, 1e-30, 1e-20, -1e-38] {
            let h = intersect_box(Vec3::new(-3.0, 0.5, 0.0), Vec3::new(1.0, tiny, 0.0));
            assert_eq!(h.count, 2, "tiny {tiny}");
            assert!(h.t[..2].iter().all(|t| t.is_finite()));
            assert!((h.t[0] - 2.0).abs() < 1e-6 && (h.t[1] - 4.0).abs() < 1e-6);
            // Mostly parallel to y but drifting out of the slab far away
            let h = intersect_box(Vec3::new(0.0, -3.0, 0.0), Vec3::new(tiny, 1.0, tiny));
            assert_eq!((h.count, tag_part(h.tag[0]), tag_part(h.tag[1])), (2, 2, 3), "tiny {tiny}");
            // Outside the slab and crawling towards it: no hit within T_FAR
            let h = intersect_box(Vec3::new(-3.0, 1.5, 0.0), Vec3::new(1.0, -tiny.abs(), 0.0));
            assert!(h.count == 0 || h.t[..h.count as usize].iter().all(|t| t.is_finite()));
        }
        // A zero direction reports nothing
        assert_eq!(intersect_box(Vec3::ZERO, Vec3::ZERO).count, 0);
    }

    #[test]
    fn boundary_rules_hold() {
        // In a face plane, parallel to it: inside the closed slab, so it crosses -x and +x
        let h = intersect_box(Vec3::new(-3.0, 1.0, 0.0), Vec3::X);
        assert_eq!((h.count, tag_part(h.tag[0]), tag_part(h.tag[1])), (2, 0, 1));
        // Through an edge only: both crossings at the same t, entering first
        let h = intersect_box(Vec3::new(-2.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0));
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 1.0, 1.0));
        assert_eq!((tag_kind(h.tag[0]), tag_kind(h.tag[1])), (HIT_ENTER, HIT_LEAVE));
        // Entering through an edge: the lower axis names the face
        let h = intersect_box(Vec3::new(-2.0, -2.0, 0.0), Vec3::new(1.0, 1.0, 0.0));
        assert_eq!((h.t[0], tag_part(h.tag[0]), tag_part(h.tag[1])), (1.0, 0, 1));
        // Starting on a face and leaving it: nothing ahead
        assert_eq!(intersect_box(Vec3::new(1.0, 0.0, 0.0), Vec3::X).count, 0);
    }

    #[test]
    fn surface_snaps_onto_the_face() {
        let s = box_surface(Vec3::new(0.3, 1.000_001, -1.000_002), 3);
        assert_eq!(s.p, Vec3::new(0.3, 1.0, -1.0));
        assert_eq!(s.n, Vec3::Y);
        let s = box_surface(Vec3::new(-0.999_99, 0.5, 0.25), 0);
        assert_eq!((s.p, s.n), (Vec3::new(-1.0, 0.5, 0.25), Vec3::NEG_X));
        assert_eq!(box_surface(Vec3::new(0.0, 0.0, 1.0), 5).n, Vec3::Z);
    }
}
