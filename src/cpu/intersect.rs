//! The intersection loop over all primitives and the surface record of the
//! shaded hit. Twin: `shaders/intersect.wgsl`.
//!
//! `closest_hit` and `any_hit` are the only places that know how primitives
//! are stored; an acceleration structure replaces their loops without
//! touching their callers.

use glam::{Mat3, Vec3};

use crate::gpu::layout::GpuPrimitive;
use crate::math::Ray;
use crate::scene::build::SceneData;
use crate::shapes::{intersect_shape, shading_normal, shape_surface, tag_part, HitList};

/// `Hit::prim` when nothing was hit.
pub const NO_PRIMITIVE: u32 = u32::MAX;

/// The nearest hit along a ray: its `t`, the primitive's index and the
/// hit's tag (part and kind, see `shapes::hit_tag`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter (world-space distance) of the hit.
    pub t: f32,
    /// Index of the primitive hit, or [`NO_PRIMITIVE`].
    pub prim: u32,
    /// Tag of the crossing.
    pub tag: u32,
}

/// The surface record of the one hit that is shaded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// World-space hit point, projected onto the surface.
    pub p: Vec3,
    /// Magnitude of the terms that produced `p`, bounding its rounding error
    /// (see `math::offset_ray_origin`).
    pub p_mag: Vec3,
    /// Unit world-space geometric normal, pointing out of the solid.
    pub n: Vec3,
    /// Unit world-space shading normal, on the same side as `n` (it differs
    /// from `n` only where a shape interpolates normals).
    pub ns: Vec3,
}

/// Moves a world-space ray into the primitive's object space: the origin as
/// a point, the direction as a vector, not renormalised.
pub fn object_ray(prim: &GpuPrimitive, ray: &Ray) -> (Vec3, Vec3) {
    let m = prim.object_from_world;
    let o = (m * ray.origin.extend(1.0)).truncate();
    let d = (m * ray.direction.extend(0.0)).truncate();
    (o, d)
}

/// Every crossing of `ray` with one primitive, `t > 0`, in order.
pub fn intersect_primitive(data: &SceneData, prim: &GpuPrimitive, ray: &Ray) -> HitList {
    let (o, d) = object_ray(prim, ray);
    intersect_shape(prim, &data.shape_data, o, d)
}

/// The nearest hit of `ray` in `(0, t_max)` over all primitives.
pub fn closest_hit(data: &SceneData, ray: &Ray, t_max: f32) -> Hit {
    let mut best = Hit { t: t_max, prim: NO_PRIMITIVE, tag: 0 };
    for i in 0..data.frame.num_primitives {
        // The list is sorted, so its first entry is the primitive's nearest
        let hits = intersect_primitive(data, &data.primitives[i as usize], ray);
        if hits.count > 0 && hits.t[0] < best.t {
            best = Hit { t: hits.t[0], prim: i, tag: hits.tag[0] };
        }
    }
    best
}

/// Whether anything lies on `ray` in `(0, t_max)`: stops at the first hit.
pub fn any_hit(data: &SceneData, ray: &Ray, t_max: f32) -> bool {
    for i in 0..data.frame.num_primitives {
        let hits = intersect_primitive(data, &data.primitives[i as usize], ray);
        if hits.count > 0 && hits.t[0] < t_max {
            return true;
        }
    }
    false
}

/// The surface record of `ray` hitting `prim` at `t` with tag `tag`.
pub fn surface_at(data: &SceneData, prim: &GpuPrimitive, ray: &Ray, t: f32, tag: u32) -> Surface {
    // Find the hit point in object space and project it onto the surface
    let (o, d) = object_ray(prim, ray);
    let s = shape_surface(prim, &data.shape_data, o + t * d, tag_part(tag));
    let (p_object, n_object) = (s.p, s.n);
    // Take the point to world space, with the magnitude of its terms
    let w = prim.world_from_object;
    let p = (w * p_object.extend(1.0)).truncate();
    let p_mag = w.x_axis.truncate().abs() * p_object.x.abs()
        + w.y_axis.truncate().abs() * p_object.y.abs()
        + w.z_axis.truncate().abs() * p_object.z.abs()
        + w.w_axis.truncate().abs();
    // Take the normal to world space by the inverse transpose
    let nm = prim.normal_from_object;
    let normal_from_object = Mat3::from_cols(nm[0].truncate(), nm[1].truncate(), nm[2].truncate());
    let n = (normal_from_object * n_object).normalize();
    let ns = (normal_from_object * shading_normal(prim, &data.shape_data, p_object, n_object)).normalize();
    Surface { p, p_mag, n, ns }
}
