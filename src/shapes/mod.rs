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
//! Dispatch is by the kind tag through the registry [`SHAPES`], which the
//! shader generator (`gpu::shader`) reads too; the WGSL helpers shared by
//! the shapes are in the twin `shaders/shapes/shapes.wgsl`. Shapes with more parameters than fit in
//! `PrimitiveRecord::params` keep them in the shape-data buffer, at
//! `PrimitiveRecord::data_offset`.
//!
//! The twins round alike only if the GPU's compiler evaluates what they
//! write as written, and SPIR-V lets a driver reassociate arithmetic that
//! is not marked `NoContraction`, which WGSL cannot ask for. lavapipe
//! (Mesa 25) turns a sum of two products and a third term, `x * x + z * z -
//! k`, into `(x * x - k) + z * z`, which rounds differently (GPU and CPU
//! then disagreed by up to hundreds of ulps on rays starting near a
//! cylinder's, paraboloid's or surface of revolution's side,
//! `tests/transform_props.rs`); so such sums are written in that order on
//! both paths. Sums of products alone, longer sums and the other orders of
//! three terms it leaves as written (probed on random operands).

pub mod args;
// The shapes' modules, declared outside the registry macro so that cargo fmt
// (which does not follow modules declared in macros) formats their files
pub mod r#box;
pub mod cone;
pub mod cylinder;
pub mod disk;
pub mod hyperboloid;
pub mod lathe;
pub mod mesh;
pub mod paraboloid;
pub mod plane;
pub mod poly;
pub mod polygon;
pub mod prism;
pub mod quadric;
pub mod registry;
pub mod sor;
pub mod sphere;
pub mod superellipsoid;
pub mod torus;
pub mod triangle;

use glam::{Vec2, Vec3, Vec4};

use crate::math::{transform_point, transform_vector, Aabb, Ray, T_FAR};
use crate::shared::{PrimitiveRecord, KIND_SLOTS};
pub use args::ShapeArgs;
pub use registry::{axis_placement, revolution_bounds, shape_named, unit_cube, Registered, ShapeDef};

/// The shape registry: one line per shape, its kind tag's name, its tag
/// and its module (whose `def::SHAPE` says everything else). Validation,
/// the CPU dispatch, the bounds and the shader generator all read
/// [`SHAPES`]; nothing else lists the shapes.
macro_rules! shape_registry {
    ($($(#[$doc:meta])* $tag:ident = $n:literal => $module:ident,)*) => {
        $($(#[$doc])* pub const $tag: u32 = $n;)*

        /// Every shape, indexed by its kind tag.
        pub const SHAPES: &[Registered] = &[$(Registered { tag: $tag, tag_name: stringify!($tag), def: &$module::def::SHAPE }),*];
    };
}

shape_registry! {
    /// Kind tag of the unit sphere.
    SHAPE_SPHERE = 0 => sphere,
    /// Kind tag of the plane y = 0 (half-space y < 0).
    SHAPE_PLANE = 1 => plane,
    /// Kind tag of the cube [-1, 1]^3.
    SHAPE_BOX = 2 => r#box,
    /// Kind tag of the unit disk in y = 0.
    SHAPE_DISK = 3 => disk,
    /// Kind tag of the cylinder x^2 + z^2 = 1, 0 <= y <= 1.
    SHAPE_CYLINDER = 4 => cylinder,
    /// Kind tag of the cone (truncated or pointed) over 0 <= y <= 1.
    SHAPE_CONE = 5 => cone,
    /// Kind tag of the paraboloid y = x^2 + z^2, 0 <= y <= 1.
    SHAPE_PARABOLOID = 6 => paraboloid,
    /// Kind tag of the hyperboloid x^2 + z^2 - y^2 = k, |y| <= h.
    SHAPE_HYPERBOLOID = 7 => hyperboloid,
    /// Kind tag of the general quadric, optionally clipped to a box.
    SHAPE_QUADRIC = 8 => quadric,
    /// Kind tag of the torus in the xz plane.
    SHAPE_TORUS = 9 => torus,
    /// Kind tag of the superellipsoid.
    SHAPE_SUPERELLIPSOID = 10 => superellipsoid,
    /// Kind tag of the triangle.
    SHAPE_TRIANGLE = 11 => triangle,
    /// Kind tag of the planar polygon with holes in y = 0.
    SHAPE_POLYGON = 12 => polygon,
    /// Kind tag of the surface of revolution (POV-Ray's `sor`) about +y.
    SHAPE_SOR = 13 => sor,
    /// Kind tag of the lathe: a spline profile turned about +y (POV-Ray's `lathe`).
    SHAPE_LATHE = 14 => lathe,
    /// Kind tag of POV-Ray's prism: a spline outline swept along y.
    SHAPE_PRISM = 15 => prism,
}

// Each shape sits at the index of its tag, below the kind tables' size
const _: () = {
    let mut i = 0;
    while i < SHAPES.len() {
        assert!(SHAPES[i].tag as usize == i);
        assert!((SHAPES[i].tag as usize) < KIND_SLOTS);
        i += 1;
    }
};

/// The registered shape of kind tag `kind`, if there is one (a CSG root or
/// a mesh instance has none).
pub fn registered(kind: u32) -> Option<&'static Registered> {
    SHAPES.get(kind as usize)
}

/// Kind tag of a CSG tree's root record (not a shape: its leaves are
/// primitives stored after the top-level ones; see `crate::csg`): the tag
/// after the last shape's.
pub const SHAPE_CSG: u32 = SHAPES[SHAPES.len() - 1].tag + 1;
/// Kind tag of a mesh instance (not a shape: its triangles and BVH live in
/// the mesh buffers; see `mesh`).
pub const SHAPE_MESH: u32 = SHAPE_CSG + 1;

// Every kind has a slot in the scene record's kind tables, and the two
// kinds that are not shapes come after the shapes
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
/// cylinder two. The superellipsoid and the surface of revolution report
/// their first four (see their modules).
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

/// A ray moved along its line to its closest approach to the object-space
/// origin: `oc = o + t_c d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearOrigin {
    /// The caller's ray parameter of the closest approach.
    pub t_c: f32,
    /// The point there.
    pub oc: Vec3,
}

/// The ray `o + t d` (with `len2 = d . d > 0`) at its closest approach to
/// the origin, for shapes that solve along the ray from there, so that their
/// parameters and coefficients are of the shape's own size even from 10^4
/// sizes away (the torus, the prism). Formed plainly, `t_c d` rounds to an
/// ulp of `|o|`, which from 10^4 sizes away puts the new origin a thousandth
/// of the size off the caller's line (a fused multiply-add would not, but
/// Vulkan and WGSL let devices split fma into a multiply and an add, and
/// llvmpipe does). So `t_c` and `d` are split into 12-bit halves, whose four
/// products are exact, and `o + t_hi d_hi` cancels exactly (Sterbenz); what
/// is left rounds at the scale of the shape. An error in `t_c` itself only
/// slides the origin along the line, and callers add `t_c` back to every
/// root. Twin of the WGSL `ray_near_origin`.
pub fn ray_near_origin(o: Vec3, d: Vec3, len2: f32) -> NearOrigin {
    let t_c = -o.dot(d) / len2;
    let t_hi = high_bits(t_c);
    let t_lo = t_c - t_hi;
    let d_hi = Vec3::new(high_bits(d.x), high_bits(d.y), high_bits(d.z));
    let d_lo = d - d_hi;
    let oc = (o + t_hi * d_hi) + ((t_hi * d_lo + t_lo * d_hi) + t_lo * d_lo);
    NearOrigin { t_c, oc }
}

/// `x` with the low 12 of its 23 mantissa bits cleared: 12 significant bits,
/// so the product of two such numbers is exact in f32, and `x - high` is
/// exact and has 12 significant bits too. Masking the bits, unlike
/// Veltkamp's `(4097 x) - ((4097 x) - x)`, cannot be undone by a compiler
/// that fuses or reorders the arithmetic. Twin of the WGSL `high_bits`
/// (which takes a vec3).
pub fn high_bits(x: f32) -> f32 {
    f32::from_bits(x.to_bits() & 0xFFFF_F000)
}

/// The object-space point and outward normal of a shaded hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeSurface {
    /// The hit point, projected onto the surface where a projection exists.
    pub p: Vec3,
    /// The outward (unnormalised) object-space normal.
    pub n: Vec3,
}

/// A canonical object-space shape with its parameters, in the form its
/// primitive record stores them. Each shape's module makes its own
/// (`X::def::shape(...)`) from typed parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// The kind tag (see [`registered`]).
    pub kind: u32,
    /// The primitive flags (`FLAG_*`).
    pub flags: u32,
    /// The small parameters stored in `PrimitiveRecord::params`.
    pub params: Vec4,
    /// The shape's records in the shape-data buffer (empty for most shapes).
    pub data: Vec<Vec4>,
}

impl Shape {
    /// The shape's definition in the registry.
    pub fn def(&self) -> &'static ShapeDef {
        registered(self.kind).expect("a shape's kind is a registered tag").def
    }

    /// Whether the shape bounds a solid (its hits are tagged entering and
    /// leaving) rather than being an open surface.
    pub fn is_closed(&self) -> bool {
        self.def().solid && self.flags & FLAG_OPEN == 0
    }

    /// The tight object-space box, `None` for an unbounded shape.
    pub fn bounds(&self) -> Option<Aabb> {
        (self.def().bounds)(self)
    }
}

/// The shape-data slice of a primitive.
pub fn data_of<'a>(prim: &PrimitiveRecord, data: &'a [Vec4]) -> &'a [Vec4] {
    &data[(prim.data_offset as usize).min(data.len())..]
}

/// Moves a world-space ray into the primitive's object space: the origin as
/// a point, the direction as a vector, not renormalised.
pub fn object_ray(prim: &PrimitiveRecord, ray: &Ray) -> (Vec3, Vec3) {
    let m = &prim.object_from_world;
    (transform_point(m, ray.origin), transform_vector(m, ray.direction))
}

/// Every crossing of the world-space `ray` with one primitive, `t > 0`, in
/// order. `data` is the whole shape-data buffer.
pub fn intersect_primitive(prim: &PrimitiveRecord, data: &[Vec4], ray: &Ray) -> HitList {
    let (o, d) = object_ray(prim, ray);
    intersect_shape(prim, data, o, d)
}

/// Every crossing of the object-space ray `(o, d)` with the primitive's
/// shape. `data` is the whole shape-data buffer. A record that is not a
/// shape (a CSG root, a mesh instance: `cpu::intersect` dispatches those
/// before) has no crossings.
pub fn intersect_shape(prim: &PrimitiveRecord, data: &[Vec4], o: Vec3, d: Vec3) -> HitList {
    match registered(prim.kind) {
        Some(s) => (s.def.intersect)(prim, data, o, d),
        None => HitList::new(),
    }
}

/// The surface record, in object space, of the hit at object-space point
/// `p` on part `part` of the primitive's shape.
pub fn shape_surface(prim: &PrimitiveRecord, data: &[Vec4], p: Vec3, part: u32) -> ShapeSurface {
    match registered(prim.kind) {
        Some(s) => (s.def.surface)(prim, data, p, part),
        None => ShapeSurface { p, n: Vec3::Y },
    }
}

/// The surface coordinates `(u, v)` of primitive `prim` at the surface
/// point `p` (from [`shape_surface`]) of part `part`: each shape's own (see
/// its `uv` function); a kind without a shape (CSG, meshes) has none here.
pub fn shape_uv(prim: &PrimitiveRecord, data: &[Vec4], p: Vec3, part: u32) -> Vec2 {
    match registered(prim.kind) {
        Some(s) => (s.def.uv)(prim, data, p, part),
        None => Vec2::ZERO,
    }
}

/// The object-space shading normal at the surface point `p` (from
/// [`shape_surface`]) whose geometric normal is `n`: `n` itself except where
/// a shape interpolates normals (smooth triangles).
pub fn shading_normal(prim: &PrimitiveRecord, data: &[Vec4], p: Vec3, n: Vec3) -> Vec3 {
    match registered(prim.kind).and_then(|s| s.def.shading_normal) {
        Some(f) => f(prim, data, p, n),
        None => n,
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
