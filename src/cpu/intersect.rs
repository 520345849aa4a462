//! The intersection of rays with the scene and the surface record of the
//! shaded hit. Twin: `shaders/intersect.wgsl` (its `scene_hit`,
//! `closest_hit` and `any_hit` are generated per scene by
//! `gpu::shader::dispatch`).
//!
//! `scene_hit` is the only place that knows how primitives are stored: per
//! shape kind, a BVH over the kind's bounded primitives and a plain loop
//! over its unbounded ones (planes, unclipped quadrics); mesh instances walk
//! their mesh's own BVH in object space. `closest_hit` and `any_hit` are
//! its two uses.

use glam::{Mat3, Vec2, Vec3};

use crate::bvh::traverse::{ray_box_query, traverse};
use crate::csg::intersect_csg;
use crate::math::{transform_normal, transform_point, Ray, T_FAR};
use crate::scene::build::SceneData;
use crate::shapes::mesh::{mesh_shading_normal, mesh_surface, mesh_triangle_hit, mesh_uv};
use crate::shapes::{
    hit_tag, intersect_primitive, object_ray, shading_normal, shape_surface, shape_uv, tag_part, FLAG_MESH_MATERIALS,
    HIT_FLIP, HIT_OPEN, SHAPE_CSG, SHAPE_MESH,
};
use crate::shared::{kind_range, Hit, PrimitiveRecord, NO_PRIMITIVE};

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
    /// The hit point in the primitive's object space, where colour
    /// patterns are evaluated.
    pub p_object: Vec3,
}

/// The nearest hit of top-level primitive `i` along `ray`, or a hit at
/// `T_FAR` on `NO_PRIMITIVE`: a CSG root reports the leaf that owns its
/// nearest surface, a mesh instance its nearest triangle before `closest`
/// (with `any`, the first it finds there: a shadow ray needs no more).
pub fn hit_primitive(data: &SceneData, i: u32, ray: &Ray, closest: f32, any: bool) -> Hit {
    let prim = &data.primitives[i as usize];
    match prim.kind {
        SHAPE_CSG => intersect_csg(&data.primitives, &data.shape_data, prim, ray),
        SHAPE_MESH => intersect_mesh(data, i, ray, closest, any),
        _ => {
            // The list is sorted, so its first entry is the primitive's nearest
            let hits = intersect_primitive(prim, &data.shape_data, ray);
            if hits.count > 0 {
                Hit { t: hits.t[0], prim: i, tag: hits.tag[0] }
            } else {
                Hit { t: T_FAR, prim: NO_PRIMITIVE, tag: 0 }
            }
        }
    }
}

/// The nearest hit of `ray` in `(0, t_max)` over all top-level primitives,
/// or with `any` the first hit found there (a shadow ray needs no more):
/// kind by kind in the order of the kind tags, the kind's BVH (see
/// `bvh::traverse` for the order it visits, which the GPU's generated walks
/// follow exactly), then its unbounded primitives in order. Of two hits at
/// the same `t` the first found wins.
pub fn scene_hit(data: &SceneData, ray: &Ray, t_max: f32, any: bool) -> Hit {
    let mut best = Hit { t: t_max, prim: NO_PRIMITIVE, tag: 0 };
    let q = ray_box_query(ray.origin, ray.direction);
    for k in 0..=SHAPE_MESH {
        let (start, bounded, end, root) = kind_range(&data.scene, k);
        if bounded > start {
            let found = traverse(&data.bvh_nodes[root as usize..], &q, best.t, any, |item, closest| {
                let h = hit_primitive(data, start + item, ray, closest, any);
                if h.t > 0.0 && h.t < closest {
                    best = h;
                }
                h.t
            });
            if any && found.is_some() {
                return best;
            }
        }
        for i in bounded..end {
            let h = hit_primitive(data, i, ray, best.t, any);
            if h.t > 0.0 && h.t < best.t {
                best = h;
                if any {
                    return best;
                }
            }
        }
    }
    best
}

/// The nearest hit of `ray` in `(0, t_max)` (see [`scene_hit`]).
pub fn closest_hit(data: &SceneData, ray: &Ray, t_max: f32) -> Hit {
    scene_hit(data, ray, t_max, false)
}

/// Whether anything lies on `ray` in `(0, t_max)`: stops at the first hit.
pub fn any_hit(data: &SceneData, ray: &Ray, t_max: f32) -> bool {
    scene_hit(data, ray, t_max, true).prim != NO_PRIMITIVE
}

/// The nearest triangle of mesh instance `inst` along `ray` before `t_max`
/// (with `any`, the first one the walk finds): the ray enters the mesh's
/// object space and walks the mesh's BVH; the hit's part is the triangle's
/// index in the mesh.
pub fn intersect_mesh(data: &SceneData, inst: u32, ray: &Ray, t_max: f32, any: bool) -> Hit {
    let prim = &data.primitives[inst as usize];
    let (o, d) = object_ray(prim, ray);
    let q = ray_box_query(o, d);
    // The mesh's first BVH node, a whole number stored as f32 (see scene::build)
    #[expect(clippy::cast_possible_truncation, reason = "a whole, non-negative number: see above")]
    let root = prim.params.x as usize;
    let tri_base = prim.data_offset;
    let mut best = Hit { t: t_max, prim: NO_PRIMITIVE, tag: 0 };
    traverse(&data.bvh_nodes[root..], &q, t_max, any, |tri, closest| {
        let t = mesh_triangle_hit(&data.mesh_vertices, &data.mesh_triangles, o, d, tri_base + tri);
        if t > 0.0 && t < closest {
            best = Hit { t, prim: inst, tag: hit_tag(tri, HIT_OPEN) };
        }
        t
    });
    best
}

/// The material of a hit: a mesh instance without a material of its own
/// shows each triangle's.
pub fn hit_material(data: &SceneData, prim: &PrimitiveRecord, tag: u32) -> u32 {
    if prim.kind == SHAPE_MESH && prim.flags & FLAG_MESH_MATERIALS != 0 {
        return data.mesh_triangles[(prim.data_offset + tag_part(tag)) as usize].w;
    }
    prim.material
}

/// The surface record of `ray` hitting `prim` at `t` with tag `tag`.
pub fn surface_at(data: &SceneData, prim: &PrimitiveRecord, ray: &Ray, t: f32, tag: u32) -> Surface {
    // Find the hit point in object space and project it onto the surface
    let (o, d) = object_ray(prim, ray);
    let (vertices, triangles) = (&data.mesh_vertices, &data.mesh_triangles);
    let s = if prim.kind == SHAPE_MESH {
        mesh_surface(vertices, triangles, o + t * d, tag_part(tag), prim.data_offset)
    } else {
        shape_surface(prim, &data.shape_data, o + t * d, tag_part(tag))
    };
    let (p_object, n_object) = (s.p, s.n);
    // Take the point to world space, with the magnitude of its terms
    let w = prim.world_from_object;
    let p = transform_point(&w, p_object);
    let p_mag = w.x_axis.truncate().abs() * p_object.x.abs()
        + w.y_axis.truncate().abs() * p_object.y.abs()
        + w.z_axis.truncate().abs() * p_object.z.abs()
        + w.w_axis.truncate().abs();
    // Take the normal to world space by the inverse transpose
    let nm = prim.normal_from_object;
    let normal_from_object = Mat3::from_cols(nm[0].truncate(), nm[1].truncate(), nm[2].truncate());
    let mut n = transform_normal(&normal_from_object, n_object).normalize();
    let n_shading = if prim.kind == SHAPE_MESH {
        mesh_shading_normal(vertices, triangles, p_object, tag_part(tag), prim.data_offset, prim.flags, n_object)
    } else {
        shading_normal(prim, &data.shape_data, p_object, n_object)
    };
    let mut ns = transform_normal(&normal_from_object, n_shading).normalize();
    // A surface cut by a CSG difference is seen from inside its solid
    if tag & HIT_FLIP != 0 {
        n = -n;
        ns = -ns;
    }
    Surface { p, p_mag, n, ns, p_object }
}

/// The surface coordinates of a hit with tag `tag` on `prim` at its
/// object-space surface point `p_object` (`Surface::p_object`): the
/// shape's own, or a mesh triangle's from its file.
pub fn surface_uv(data: &SceneData, prim: &PrimitiveRecord, p_object: Vec3, tag: u32) -> Vec2 {
    if prim.kind == SHAPE_MESH {
        return mesh_uv(&data.mesh_vertices, &data.mesh_triangles, p_object, tag_part(tag), prim.data_offset);
    }
    shape_uv(prim, &data.shape_data, p_object, tag_part(tag))
}
