//! Bounding boxes of the shapes: the tight object-space box of each bounded
//! canonical shape, and its conservative world-space box.
//!
//! Each box follows the canonical form in the shape's module header:
//! - sphere, box, superellipsoid: the cube [-1, 1]^3 (the superellipsoid
//!   lies in it and touches its faces at their centres);
//! - disk: [-1, 1] x {0} x [-1, 1];
//! - cylinder and paraboloid: [-1, 1] x [0, 1] x [-1, 1];
//! - cone: radius `max(base_radius, cap_radius)` over 0 <= y <= 1;
//! - hyperboloid: `|y| <= height`, radius `sqrt(k + height^2)` (the caps'
//!   radius, the widest section since `x^2 + z^2 = k + y^2` grows with |y|);
//! - torus: `R + r` in x and z, `r` in y;
//! - quadric: its clip box; an unclipped quadric is unbounded;
//! - triangle: the box of its vertices;
//! - plane: unbounded.
//!
//! Radii computed with a square root or a sum are evaluated in f64 and
//! rounded up, so every box holds its exact shape. Unbounded shapes
//! (`None`) are tested in a plain loop beside the BVH.

use glam::{DMat4, DVec3, Vec3};

use super::Aabb;
use crate::math::{round_down, round_up};
use crate::shapes::Shape;

/// The tight object-space box of a bounded shape, `None` for an unbounded
/// one (plane, unclipped quadric): each shape's own (`ShapeDef::bounds`).
pub fn object_bounds(shape: &Shape) -> Option<Aabb> {
    shape.bounds()
}

/// The world-space box of the object-space box `b` placed by
/// `world_from_object`: the box of its 8 transformed corners, computed in
/// f64 and rounded outward to f32, so it holds the image of `b` (up to the
/// f64 rounding of the corners, far below an f32 ulp). An
/// empty box stays empty.
pub fn world_bounds(b: &Aabb, world_from_object: &DMat4) -> Aabb {
    if b.is_empty() {
        return Aabb::EMPTY;
    }
    // Transform the corners in f64 and keep their bounds
    let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
    let mut min = DVec3::splat(f64::INFINITY);
    let mut max = DVec3::splat(f64::NEG_INFINITY);
    for i in 0..8 {
        let corner = DVec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let p = world_from_object.transform_point3(corner);
        min = min.min(p);
        max = max.max(p);
    }
    // Round outward so that the f32 box holds the f64 one
    Aabb::new(
        Vec3::new(round_down(min.x), round_down(min.y), round_down(min.z)),
        Vec3::new(round_up(max.x), round_up(max.y), round_up(max.z)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::testing::Rng;
    use crate::shapes::{
        cone, cylinder, disk, hyperboloid, intersect_shape, paraboloid, plane, quadric, r#box, sor, sphere,
        superellipsoid, torus, triangle,
    };
    use crate::shared::PrimitiveRecord;
    use bytemuck::Zeroable;
    use glam::{DQuat, Vec4};

    /// Every bounded shape kind, with parameters that exercise its box.
    fn bounded_shapes() -> Vec<(&'static str, Shape)> {
        let ellipsoid = [0.25, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0];
        vec![
            ("sphere", sphere::def::shape()),
            ("box", r#box::def::shape()),
            ("disk", disk::def::shape()),
            ("cylinder", cylinder::def::shape(false)),
            ("open cylinder", cylinder::def::shape(true)),
            ("pointed cone", cone::def::shape(1.0, 0.0, false)),
            ("open truncated cone", cone::def::shape(0.4, 1.0, true)),
            ("paraboloid", paraboloid::def::shape(false)),
            ("hyperboloid one sheet", hyperboloid::def::shape(1.0, 1.0, false)),
            ("hyperboloid two sheets", hyperboloid::def::shape(-1.0, 2.0, false)),
            ("open hyperboloid", hyperboloid::def::shape(1.0, 1.5, true)),
            (
                "clipped quadric",
                quadric::def::shape(ellipsoid, Some((Vec3::new(-1.5, -0.5, -0.5), Vec3::new(1.0, 0.5, 0.8)))),
            ),
            ("torus", torus::def::shape(1.0, 0.3)),
            (
                "sor",
                sor::def::shape(&[[0.0, -1.5], [0.3, -1.0], [1.0, -0.2], [0.4, 0.5], [0.7, 1.0], [0.0, 2.0]], false),
            ),
            ("open sor", sor::def::shape(&[[0.5, -1.0], [0.5, 0.0], [0.2, 0.7], [0.9, 1.5], [0.9, 2.0]], true)),
            ("round superellipsoid", superellipsoid::def::shape(1.0, 1.0)),
            ("boxy superellipsoid", superellipsoid::def::shape(0.3, 0.3)),
            (
                "triangle",
                triangle::def::shape(
                    [Vec3::new(-0.5, 0.2, 0.1), Vec3::new(1.0, -0.7, 0.3), Vec3::new(0.2, 0.9, -0.8)],
                    None,
                ),
            ),
        ]
    }

    /// A primitive of the shape (only what `intersect_shape` reads) and its
    /// shape data.
    fn primitive(shape: &Shape) -> (PrimitiveRecord, Vec<Vec4>) {
        let prim = PrimitiveRecord {
            kind: shape.kind,
            flags: shape.flags,
            params: shape.params,
            data_offset: 0,
            ..PrimitiveRecord::zeroed()
        };
        (prim, shape.data.clone())
    }

    /// A random placement: non-uniform scale, rotation, translation.
    fn random_placement(rng: &mut Rng) -> DMat4 {
        let scale = DVec3::new(rng.range(0.3, 3.0) as f64, rng.range(0.3, 3.0) as f64, rng.range(0.3, 3.0) as f64);
        let axis = rng.direction().as_dvec3();
        let rotation = DQuat::from_axis_angle(axis, rng.range(0.0, 6.3) as f64);
        DMat4::from_scale_rotation_translation(scale, rotation, rng.in_cube(20.0).as_dvec3())
    }

    /// The world-space hit points of `n` rays fired from around `world` at
    /// points inside it, through the shape placed by `world_from_object`
    /// (moved into object space in f32, as the renderer does), with the
    /// distance of each ray's origin from the box's centre.
    fn hit_points(
        shape: &Shape,
        world_from_object: &DMat4,
        world: &Aabb,
        rng: &mut Rng,
        n: usize,
    ) -> Vec<(DVec3, f64)> {
        let (prim, data) = primitive(shape);
        let object_from_world = world_from_object.inverse().as_mat4();
        let centre = world.centroid().as_dvec3();
        let size = (world.max - world.min).length().max(1e-3) as f64;
        let mut points = Vec::new();
        for _ in 0..n {
            let o = (centre + rng.direction().as_dvec3() * size * rng.range(1.0, 3.0) as f64).as_vec3();
            let target = world.min + (world.max - world.min) * Vec3::new(rng.unit(), rng.unit(), rng.unit());
            let d = (target - o).normalize();
            let o_obj = (object_from_world * o.extend(1.0)).truncate();
            let d_obj = (object_from_world * d.extend(0.0)).truncate();
            let hits = intersect_shape(&prim, &data, o_obj, d_obj);
            for &t in &hits.t[..hits.count as usize] {
                points.push((o.as_dvec3() + t as f64 * d.as_dvec3(), (o.as_dvec3() - centre).length()));
            }
        }
        points
    }

    #[test]
    fn unbounded_shapes_have_no_box() {
        assert_eq!(object_bounds(&plane::def::shape()), None);
        assert_eq!(object_bounds(&quadric::def::shape([1.0; 10], None)), None);
        for (name, shape) in bounded_shapes() {
            assert!(object_bounds(&shape).is_some(), "{name}");
        }
    }

    #[test]
    fn every_hit_lies_in_the_world_box_under_random_placements() {
        let mut rng = Rng(31);
        for (name, shape) in bounded_shapes() {
            let Some(ob) = object_bounds(&shape) else { unreachable!() };
            let mut hits = 0;
            for _ in 0..6 {
                let m = random_placement(&mut rng);
                let wb = world_bounds(&ob, &m);
                assert!(!wb.is_empty(), "{name}");
                for (p, dist) in hit_points(&shape, &m, &wb, &mut rng, 400) {
                    // The f32 ray transform and t carry rounding of the origin's distance
                    let tol = 2e-5 * (dist + (wb.max - wb.min).length() as f64);
                    let inside = (0..3).all(|a| p[a] >= wb.min[a] as f64 - tol && p[a] <= wb.max[a] as f64 + tol);
                    assert!(inside, "{name}: hit {p} outside {wb:?} (placement {m})");
                    hits += 1;
                }
            }
            assert!(hits > 300, "{name}: only {hits} hits");
        }
    }

    #[test]
    fn object_boxes_are_tight() {
        // Hits come within 5% of the extent to every face of the object box
        let mut rng = Rng(37);
        for (name, shape) in bounded_shapes() {
            let Some(ob) = object_bounds(&shape) else { unreachable!() };
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for (p, _) in hit_points(&shape, &DMat4::IDENTITY, &ob, &mut rng, 30_000) {
                lo = lo.min(p);
                hi = hi.max(p);
            }
            let slack = 0.05 * (ob.max - ob.min).max_element() as f64;
            for a in 0..3 {
                assert!(lo[a] >= ob.min[a] as f64 - 1e-5 && hi[a] <= ob.max[a] as f64 + 1e-5, "{name}: {lo} {hi}");
                assert!(lo[a] <= ob.min[a] as f64 + slack, "{name}: axis {a} reaches only {} of {}", lo[a], ob.min[a]);
                assert!(hi[a] >= ob.max[a] as f64 - slack, "{name}: axis {a} reaches only {} of {}", hi[a], ob.max[a]);
            }
        }
    }

    #[test]
    fn world_bounds_round_outward() {
        // A rotation by 45 degrees: corners at irrational coordinates
        let m = DMat4::from_rotation_y(std::f64::consts::FRAC_PI_4) * DMat4::from_scale(DVec3::splat(3.0));
        let b = world_bounds(&Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)), &m);
        let exact = 3.0 * 2f64.sqrt();
        assert!((b.max.x as f64) >= exact && (b.min.x as f64) <= -exact);
        assert!((b.max.x as f64 - exact) < 1e-6);
        assert_eq!((b.min.y, b.max.y), (-3.0, 3.0));
        assert!(world_bounds(&Aabb::EMPTY, &m).is_empty());
        // Radii from square roots round up
        let hb = object_bounds(&hyperboloid::def::shape(1.0, 1.0, false)).unwrap_or(Aabb::EMPTY);
        assert!(hb.max.x as f64 >= 2f64.sqrt() && hb.min.x as f64 <= -(2f64.sqrt()));
    }
}
