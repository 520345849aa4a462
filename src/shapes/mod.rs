//! The primitives, each canonical in object space and placed in the world by
//! its `world_from_object` matrix.
//!
//! Every shape has two routines, following pbrt-v4's split of the cheap test
//! from the surface record:
//! - `intersect_*` takes the object-space ray `(o, d)` (with `d` not
//!   normalised, so `t` is the world-space `t`) and returns a [`HitList`]:
//!   every crossing of the surface with `t > 0`, in increasing `t`, each
//!   tagged with the part of the shape it hit and whether the ray enters
//!   the solid there, leaves it, or crosses an open surface (no inside);
//! - `*_surface` takes the object-space point of the one hit that is shaded
//!   and its part, and returns the point (projected back onto the surface
//!   where a projection exists) with the object-space outward normal.
//!
//! Dispatch is by the kind tag, mirroring `switch kind` in
//! `shaders/shapes/shapes.wgsl`. Shapes with more parameters than fit in
//! `PrimitiveRecord::params` keep them in the shape-data buffer, at
//! `PrimitiveRecord::data_offset`.

pub mod r#box;
pub mod cone;
pub mod cylinder;
pub mod disk;
pub mod hyperboloid;
pub mod mesh;
pub mod paraboloid;
pub mod plane;
pub mod quadric;
pub mod sphere;
pub mod superellipsoid;
pub mod torus;
pub mod triangle;

use glam::{Vec3, Vec4};

use crate::math::{Ray, T_FAR};
use crate::shared::{PrimitiveRecord, KIND_SLOTS};

/// Kind tag of the unit sphere.
pub const SHAPE_SPHERE: u32 = 0;
/// Kind tag of the plane y = 0 (half-space y < 0).
pub const SHAPE_PLANE: u32 = 1;
/// Kind tag of the cube [-1, 1]^3.
pub const SHAPE_BOX: u32 = 2;
/// Kind tag of the unit disk in y = 0.
pub const SHAPE_DISK: u32 = 3;
/// Kind tag of the cylinder x^2 + z^2 = 1, 0 <= y <= 1.
pub const SHAPE_CYLINDER: u32 = 4;
/// Kind tag of the cone (truncated or pointed) over 0 <= y <= 1.
pub const SHAPE_CONE: u32 = 5;
/// Kind tag of the paraboloid y = x^2 + z^2, 0 <= y <= 1.
pub const SHAPE_PARABOLOID: u32 = 6;
/// Kind tag of the hyperboloid x^2 + z^2 - y^2 = k, |y| <= h.
pub const SHAPE_HYPERBOLOID: u32 = 7;
/// Kind tag of the general quadric, optionally clipped to a box.
pub const SHAPE_QUADRIC: u32 = 8;
/// Kind tag of the torus in the xz plane.
pub const SHAPE_TORUS: u32 = 9;
/// Kind tag of the superellipsoid.
pub const SHAPE_SUPERELLIPSOID: u32 = 10;
/// Kind tag of the triangle.
pub const SHAPE_TRIANGLE: u32 = 11;
/// Kind tag of a CSG tree's root record (not a shape: its leaves are
/// primitives stored after the top-level ones; see `crate::csg`).
pub const SHAPE_CSG: u32 = 12;
/// Kind tag of a mesh instance (not a shape: its triangles and BVH live in
/// the mesh buffers; see `mesh`).
pub const SHAPE_MESH: u32 = 13;

// Every kind has a slot in the scene record's kind tables
const _: () = assert!((SHAPE_MESH as usize) < KIND_SLOTS);

/// Primitive flag: the surface has no caps (cylinder, cone, paraboloid,
/// hyperboloid), so it is open and its hits have no inside/outside.
pub const FLAG_OPEN: u32 = 1;
/// Primitive flag: the quadric is clipped to the box stored after its
/// coefficients.
pub const FLAG_CLIPPED: u32 = 2;
/// Primitive flag: the triangle (or the mesh instance) has per-vertex
/// normals to interpolate.
pub const FLAG_SMOOTH: u32 = 4;
/// Mesh-instance flag: each triangle shows its own material (from the mesh
/// file) rather than the instance's.
pub const FLAG_MESH_MATERIALS: u32 = 8;

/// The most crossings one primitive reports along a ray. The torus has up to
/// four; every quadric (clipped or capped) at most four; the box, sphere and
/// cylinder two. The superellipsoid reports its first four (see its module).
pub const MAX_SHAPE_HITS: usize = 4;
// The WGSL `hit_list_insert` unrolls its shifts for exactly this capacity
const _: () = assert!(MAX_SHAPE_HITS == 4);

/// Hit kind (low two bits of a tag): the ray leaves the solid here.
pub const HIT_LEAVE: u32 = 0;
/// Hit kind: the ray enters the solid here.
pub const HIT_ENTER: u32 = 1;
/// Hit kind: the ray crosses an open surface, which has no inside.
pub const HIT_OPEN: u32 = 2;

/// Tag bit: the surface is seen from the inside of the solid it bounds (a
/// face of a solid subtracted by a CSG difference), so its normal is
/// reversed when shaded.
pub const HIT_FLIP: u32 = 1 << 31;

/// A hit's tag: the part of the shape (a face of the box, the cap of a
/// cylinder, ...) shifted left by 2, above the hit kind.
pub fn hit_tag(part: u32, kind: u32) -> u32 {
    (part << 2) | kind
}

/// The part number of a tag.
pub fn tag_part(tag: u32) -> u32 {
    (tag & !HIT_FLIP) >> 2
}

/// The hit kind of a tag (`HIT_ENTER`, `HIT_LEAVE` or `HIT_OPEN`).
pub fn tag_kind(tag: u32) -> u32 {
    tag & 3
}

/// The crossings of a ray with one primitive, `t > 0`, in increasing `t`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HitList {
    /// How many entries are used.
    pub count: u32,
    /// Ray parameters, increasing.
    pub t: [f32; MAX_SHAPE_HITS],
    /// Tags (see [`hit_tag`]).
    pub tag: [u32; MAX_SHAPE_HITS],
}

impl HitList {
    /// An empty list.
    pub fn new() -> Self {
        Self::default()
    }

    /// Inserts a crossing in `t` order; ignores `t <= 0` (behind the origin)
    /// and crossings beyond capacity (the farthest are dropped).
    pub fn insert(&mut self, t: f32, tag: u32) {
        hit_list_insert(self, t, tag);
    }
}

/// Inserts `(t, tag)` into `list` keeping it sorted by `t` (insertion sort:
/// lists hold at most four entries). An entry equal in `t` to ones already
/// there goes after them (the comparison is strict), which shapes rely on to
/// keep leave-then-enter order at a tangent point. Twin of the WGSL
/// `hit_list_insert`.
pub fn hit_list_insert(list: &mut HitList, t: f32, tag: u32) {
    if t <= 0.0 {
        return;
    }
    // Find where t goes, shifting later entries up (the last falls off when full)
    let mut i = list.count as usize;
    if i == MAX_SHAPE_HITS {
        if t >= list.t[MAX_SHAPE_HITS - 1] {
            return;
        }
        i = MAX_SHAPE_HITS - 1;
    } else {
        list.count += 1;
    }
    // At most MAX_SHAPE_HITS - 1 shifts (unrolled in the WGSL twin)
    for _ in 0..MAX_SHAPE_HITS - 1 {
        if i > 0 && list.t[i - 1] > t {
            list.t[i] = list.t[i - 1];
            list.tag[i] = list.tag[i - 1];
            i -= 1;
        }
    }
    list.t[i] = t;
    list.tag[i] = tag;
}

/// The span of `t` over which a ray is between the planes `y = lo` and
/// `y = hi`, and the part (cap) bounding each end.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapSlab {
    /// Where the ray enters the slab (`-T_FAR`: it starts and stays inside).
    pub t_in: f32,
    /// Where it leaves (`t_in > t_out`: it never is inside).
    pub t_out: f32,
    /// The part whose plane `t_in` is on.
    pub part_in: u32,
    /// The part whose plane `t_out` is on.
    pub part_out: u32,
}

/// The slab `lo <= y <= hi` along the ray with origin height `oy` and
/// direction height `dy`, bounded by parts `lo_part` and `hi_part`; a ray
/// parallel to the planes is inside for every `t` or for none. Shared by
/// the capped quadrics; twin of the WGSL `cap_slab`.
pub fn cap_slab(oy: f32, dy: f32, lo: f32, hi: f32, lo_part: u32, hi_part: u32) -> CapSlab {
    if dy != 0.0 {
        let t_lo = (lo - oy) / dy;
        let t_hi = (hi - oy) / dy;
        if dy > 0.0 {
            return CapSlab { t_in: t_lo, t_out: t_hi, part_in: lo_part, part_out: hi_part };
        }
        return CapSlab { t_in: t_hi, t_out: t_lo, part_in: hi_part, part_out: lo_part };
    }
    if oy > lo && oy < hi {
        return CapSlab { t_in: -T_FAR, t_out: T_FAR, part_in: lo_part, part_out: hi_part };
    }
    CapSlab { t_in: T_FAR, t_out: -T_FAR, part_in: lo_part, part_out: hi_part }
}

/// Lists the part of a surface's inside span `[side_in, side_out]` that lies
/// between its cap planes `[cap_in, cap_out]`: entering at the later start,
/// leaving at the earlier end, each tagged with the part that bounds it (the
/// surface, part 0, on ties), so a ray through a rim gives exactly one enter
/// and one leave. Shared by the capped quadrics (cylinder, cone, paraboloid,
/// hyperboloid); twin of the WGSL `insert_capped_span`.
pub fn insert_capped_span(
    hits: &mut HitList,
    side_in: f32,
    side_out: f32,
    cap_in: f32,
    cap_out: f32,
    cap_in_part: u32,
    cap_out_part: u32,
) {
    // Keep the later start and the earlier end, tagged by the part they come from
    let t_in = side_in.max(cap_in);
    let t_out = side_out.min(cap_out);
    if t_in < t_out {
        let part_in = if side_in >= cap_in { 0 } else { cap_in_part };
        let part_out = if side_out <= cap_out { 0 } else { cap_out_part };
        hits.insert(t_in, hit_tag(part_in, HIT_ENTER));
        hits.insert(t_out, hit_tag(part_out, HIT_LEAVE));
    }
}

/// Lists the ends of a surface span that are real roots (not the `T_FAR`
/// stand-ins for "no end") and lie between the cap planes, as crossings of
/// an open surface. Twin of the WGSL `insert_open_span`.
pub fn insert_open_span(hits: &mut HitList, side_in: f32, side_out: f32, cap_in: f32, cap_out: f32) {
    // Keep each root of the surface that lies between the cap planes
    if side_in <= side_out {
        if side_in > -T_FAR && side_in >= cap_in && side_in <= cap_out {
            hits.insert(side_in, hit_tag(0, HIT_OPEN));
        }
        if side_out < T_FAR && side_out >= cap_in && side_out <= cap_out {
            hits.insert(side_out, hit_tag(0, HIT_OPEN));
        }
    }
}

/// The object-space point and outward normal of a shaded hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeSurface {
    /// The hit point, projected onto the surface where a projection exists.
    pub p: Vec3,
    /// The outward (unnormalised) object-space normal.
    pub n: Vec3,
}

/// A canonical object-space shape with its parameters.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// The unit sphere at the origin.
    Sphere,
    /// The plane y = 0 with normal +y, bounding the half-space solid y < 0.
    Plane,
    /// The cube [-1, 1]^3.
    Box,
    /// The unit disk in y = 0.
    Disk,
    /// The cylinder x^2 + z^2 = 1, 0 <= y <= 1.
    Cylinder {
        /// No caps.
        open: bool,
    },
    /// The cone with radius `base_radius` at y = 0 and `cap_radius` at y = 1
    /// (the larger of the two is 1).
    Cone {
        /// Radius at y = 0.
        base_radius: f32,
        /// Radius at y = 1.
        cap_radius: f32,
        /// No caps.
        open: bool,
    },
    /// The paraboloid y = x^2 + z^2, 0 <= y <= 1.
    Paraboloid {
        /// No cap.
        open: bool,
    },
    /// The hyperboloid x^2 + z^2 - y^2 = k, |y| <= height.
    Hyperboloid {
        /// 1: one sheet; -1: two sheets.
        k: f32,
        /// Half-height of the clip.
        height: f32,
        /// No caps.
        open: bool,
    },
    /// The general quadric, inside where f < 0.
    Quadric {
        /// A..J.
        coefficients: [f32; 10],
        /// The clip box (min, max), if any.
        clip: Option<(Vec3, Vec3)>,
    },
    /// The torus in the xz plane.
    Torus {
        /// Major radius R.
        major: f32,
        /// Minor radius r.
        minor: f32,
    },
    /// The superellipsoid with exponents e (xz) and n (y).
    Superellipsoid {
        /// East-west exponent e.
        e: f32,
        /// North-south exponent n.
        n: f32,
    },
    /// One triangle.
    Triangle {
        /// Vertices a, b, c.
        vertices: [Vec3; 3],
        /// Per-vertex shading normals.
        normals: Option<[Vec3; 3]>,
    },
}

impl Shape {
    /// The kind tag stored in the primitive buffer.
    pub fn kind(&self) -> u32 {
        match self {
            Shape::Sphere => SHAPE_SPHERE,
            Shape::Plane => SHAPE_PLANE,
            Shape::Box => SHAPE_BOX,
            Shape::Disk => SHAPE_DISK,
            Shape::Cylinder { .. } => SHAPE_CYLINDER,
            Shape::Cone { .. } => SHAPE_CONE,
            Shape::Paraboloid { .. } => SHAPE_PARABOLOID,
            Shape::Hyperboloid { .. } => SHAPE_HYPERBOLOID,
            Shape::Quadric { .. } => SHAPE_QUADRIC,
            Shape::Torus { .. } => SHAPE_TORUS,
            Shape::Superellipsoid { .. } => SHAPE_SUPERELLIPSOID,
            Shape::Triangle { .. } => SHAPE_TRIANGLE,
        }
    }

    /// The primitive flags (`FLAG_*`).
    pub fn flags(&self) -> u32 {
        match self {
            Shape::Cylinder { open }
            | Shape::Cone { open, .. }
            | Shape::Paraboloid { open }
            | Shape::Hyperboloid { open, .. } => FLAG_OPEN * (*open as u32),
            Shape::Quadric { clip: Some(_), .. } => FLAG_CLIPPED,
            Shape::Triangle { normals: Some(_), .. } => FLAG_SMOOTH,
            _ => 0,
        }
    }

    /// The small parameters stored in `PrimitiveRecord::params`.
    pub fn params(&self) -> Vec4 {
        match *self {
            Shape::Cone { base_radius, cap_radius, .. } => Vec4::new(base_radius, cap_radius, 0.0, 0.0),
            Shape::Hyperboloid { k, height, .. } => Vec4::new(k, height, 0.0, 0.0),
            Shape::Torus { major, minor } => Vec4::new(major, minor, 0.0, 0.0),
            Shape::Superellipsoid { e, n } => Vec4::new(e, n, 0.0, 0.0),
            _ => Vec4::ZERO,
        }
    }

    /// The shape's records in the shape-data buffer (empty for most shapes).
    pub fn data(&self) -> Vec<Vec4> {
        match self {
            Shape::Quadric { coefficients: c, clip } => {
                let mut v = vec![
                    Vec4::new(c[0], c[1], c[2], c[3]),
                    Vec4::new(c[4], c[5], c[6], c[7]),
                    Vec4::new(c[8], c[9], 0.0, 0.0),
                ];
                if let Some((lo, hi)) = clip {
                    v.push(lo.extend(0.0));
                    v.push(hi.extend(0.0));
                }
                v
            }
            Shape::Triangle { vertices, normals } => {
                let mut v: Vec<Vec4> = vertices.iter().map(|p| p.extend(0.0)).collect();
                if let Some(ns) = normals {
                    v.extend(ns.iter().map(|n| n.extend(0.0)));
                }
                v
            }
            _ => Vec::new(),
        }
    }

    /// Whether the shape bounds a solid (its hits are tagged entering and
    /// leaving) rather than being an open surface.
    pub fn is_closed(&self) -> bool {
        !matches!(self, Shape::Disk | Shape::Triangle { .. }) && self.flags() & FLAG_OPEN == 0
    }
}

/// The shape-data slice of a primitive.
fn data_of<'a>(prim: &PrimitiveRecord, data: &'a [Vec4]) -> &'a [Vec4] {
    &data[(prim.data_offset as usize).min(data.len())..]
}

/// Moves a world-space ray into the primitive's object space: the origin as
/// a point, the direction as a vector, not renormalised.
pub fn object_ray(prim: &PrimitiveRecord, ray: &Ray) -> (Vec3, Vec3) {
    let m = prim.object_from_world;
    let o = (m * ray.origin.extend(1.0)).truncate();
    let d = (m * ray.direction.extend(0.0)).truncate();
    (o, d)
}

/// Every crossing of the world-space `ray` with one primitive, `t > 0`, in
/// order. `data` is the whole shape-data buffer.
pub fn intersect_primitive(prim: &PrimitiveRecord, data: &[Vec4], ray: &Ray) -> HitList {
    let (o, d) = object_ray(prim, ray);
    intersect_shape(prim, data, o, d)
}

/// Every crossing of the object-space ray `(o, d)` with the primitive's
/// shape. `data` is the whole shape-data buffer.
pub fn intersect_shape(prim: &PrimitiveRecord, data: &[Vec4], o: Vec3, d: Vec3) -> HitList {
    let (params, flags) = (prim.params, prim.flags);
    match prim.kind {
        SHAPE_SPHERE => sphere::intersect_sphere(o, d),
        SHAPE_PLANE => plane::intersect_plane(o, d),
        SHAPE_BOX => r#box::intersect_box(o, d),
        SHAPE_DISK => disk::intersect_disk(o, d),
        SHAPE_CYLINDER => cylinder::intersect_cylinder(o, d, flags),
        SHAPE_CONE => cone::intersect_cone(o, d, params, flags),
        SHAPE_PARABOLOID => paraboloid::intersect_paraboloid(o, d, flags),
        SHAPE_HYPERBOLOID => hyperboloid::intersect_hyperboloid(o, d, params, flags),
        SHAPE_QUADRIC => quadric::intersect_quadric(o, d, data_of(prim, data), flags),
        SHAPE_TORUS => torus::intersect_torus(o, d, params),
        SHAPE_SUPERELLIPSOID => superellipsoid::intersect_superellipsoid(o, d, params),
        SHAPE_TRIANGLE => triangle::intersect_triangle(o, d, data_of(prim, data)),
        _ => HitList::new(),
    }
}

/// The surface record, in object space, of the hit at object-space point
/// `p` on part `part` of the primitive's shape.
pub fn shape_surface(prim: &PrimitiveRecord, data: &[Vec4], p: Vec3, part: u32) -> ShapeSurface {
    let params = prim.params;
    match prim.kind {
        SHAPE_SPHERE => sphere::sphere_surface(p),
        SHAPE_PLANE => plane::plane_surface(p),
        SHAPE_BOX => r#box::box_surface(p, part),
        SHAPE_DISK => disk::disk_surface(p),
        SHAPE_CYLINDER => cylinder::cylinder_surface(p, part),
        SHAPE_CONE => cone::cone_surface(p, part, params),
        SHAPE_PARABOLOID => paraboloid::paraboloid_surface(p, part),
        SHAPE_HYPERBOLOID => hyperboloid::hyperboloid_surface(p, part, params),
        SHAPE_QUADRIC => quadric::quadric_surface(p, part, data_of(prim, data)),
        SHAPE_TORUS => torus::torus_surface(p, params),
        SHAPE_SUPERELLIPSOID => superellipsoid::superellipsoid_surface(p, params),
        SHAPE_TRIANGLE => triangle::triangle_surface(p, data_of(prim, data)),
        _ => ShapeSurface { p, n: Vec3::Y },
    }
}

/// The object-space shading normal at the surface point `p` (from
/// [`shape_surface`]) whose geometric normal is `n`: `n` itself except where
/// a shape interpolates normals (smooth triangles).
pub fn shading_normal(prim: &PrimitiveRecord, data: &[Vec4], p: Vec3, n: Vec3) -> Vec3 {
    match prim.kind {
        SHAPE_TRIANGLE => triangle::triangle_shading_normal(p, data_of(prim, data), prim.flags, n),
        _ => n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hit_list_keeps_order_and_capacity() {
        let mut l = HitList::new();
        for (t, tag) in [(3.0, 1), (-1.0, 9), (1.0, 2), (0.0, 9), (2.0, 3), (5.0, 4), (4.0, 5), (0.5, 6)] {
            l.insert(t, tag);
        }
        assert_eq!(l.count, 4);
        assert_eq!(l.t, [0.5, 1.0, 2.0, 3.0]);
        assert_eq!(l.tag, [6, 2, 3, 1]);
        assert_eq!(tag_part(hit_tag(5, HIT_ENTER)), 5);
        assert_eq!(tag_kind(hit_tag(5, HIT_OPEN)), HIT_OPEN);
    }
}
