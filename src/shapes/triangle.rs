//! One triangle: vertices `data[0..3].xyz`, and with `FLAG_SMOOTH` per-vertex
//! normals `data[3..6].xyz` interpolated for shading. Watertight. An open
//! surface. Part 0.
//!
//! Twin: `shaders/shapes/triangle.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "triangle"
//! vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
//! normals = [[0, 0, 1], [0, 0, 1], [0, 0, 1]]  # optional
//! ```
//!
//! # Intersection
//! Woop, Benthin and Wald, "Watertight Ray/Triangle Intersection", JCGT 2(1),
//! 2013 (as in pbrt-v4's `IntersectTriangle`): the vertices are moved to the
//! ray's origin, the axes permuted so that the ray travels mostly along z,
//! and the vertices sheared so that the ray becomes the +z axis. The ray
//! then hits the triangle when the 2D origin lies inside the projected
//! triangle, decided by the signs of the three edge functions
//! `e_i = cross(p_j, p_k)` (twice the signed area of the origin and edge
//! `p_j -> p_k`).
//!
//! Why this is watertight in f32: each vertex is transformed by the same
//! operations whichever triangle it belongs to, so two triangles sharing an
//! edge see bitwise the same projected endpoints, and `e = a.x b.y - a.y b.x`
//! computed for the edge in one order is exactly the negation of the value
//! computed in the other order (both products round alike, and
//! `fl(u - v) = -fl(v - u)`). Either the origin is strictly on one side of
//! the shared edge in both triangles' eyes, or `e` is exactly 0 in both.
//!
//! # Ties: edge functions that are exactly 0
//! Woop et al. recompute such edges in f64, which WGSL lacks; here a
//! top-left rule decides instead, as rasterisers do. Normalise the
//! triangle's orientation by the sign `s` of `det = e0 + e1 + e2` (so that
//! inside means "left of every directed edge"), and let an edge own the
//! points exactly on it when its oriented direction `s (p_k - p_j)` points
//! up (+y), or exactly along -x when horizontal ([`triangle_edge_owns`]).
//! Two triangles on either side of a shared edge see it in opposite
//! oriented directions (bitwise negated), so exactly one of them owns it:
//! no ray slips between, none hits both. This is the same as moving the
//! origin by an infinitesimal (-eps, -eps^2), so at a vertex shared by a
//! fan of triangles that projects around it, exactly one of the fan owns
//! it, too. The rule holds for either winding of either triangle.
//!
//! The guarantee needs the edge functions evaluated as written: a compiler
//! that fuses `a.x * b.y - a.y * b.x` into a fused multiply-add rounds the
//! two orders differently. Rust never contracts; WGSL implementations may.
//!
//! # Surface
//! The geometric normal is `(b - a) x (c - a)`, so the vertex order sets the
//! surface's orientation (the renderer turns it towards the ray). With
//! `FLAG_SMOOTH` the returned normal is the barycentric blend of the vertex
//! normals at the hit point, turned to the geometric normal's side.

use glam::{Vec2, Vec3, Vec4};

use super::{hit_tag, HitList, ShapeSurface, FLAG_SMOOTH, HIT_OPEN};
use crate::math::NO_HIT;

/// The index of the largest component of `|v|` (pbrt-v4's
/// `MaxComponentIndex`).
fn triangle_max_axis(v: Vec3) -> usize {
    let a = v.abs();
    if a.x > a.y {
        if a.x > a.z {
            0
        } else {
            2
        }
    } else if a.y > a.z {
        1
    } else {
        2
    }
}

/// The top-left rule: whether a projected edge with direction `(dx, dy)`,
/// oriented so that the triangle lies on its left, owns the points exactly
/// on it. Of `v` and `-v` exactly one is owned when `v != 0`.
fn triangle_edge_owns(dx: f32, dy: f32) -> bool {
    dy > 0.0 || (dy == 0.0 && dx < 0.0)
}

/// The crossing of the object-space ray `o + t d` with the triangle of
/// `data[0..3]`, if any.
pub fn intersect_triangle(o: Vec3, d: Vec3, data: &[Vec4]) -> HitList {
    let mut hits = HitList::new();
    hits.insert(triangle_hit(o, d, data[0].truncate(), data[1].truncate(), data[2].truncate()), hit_tag(0, HIT_OPEN));
    hits
}

/// The `t` at which the ray `o + t d` crosses the triangle `(a, b, c)`, or
/// `NO_HIT` (also the meshes' triangle test).
pub fn triangle_hit(o: Vec3, d: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let miss = NO_HIT;
    // Translate the vertices to the ray origin
    let p0t = a - o;
    let p1t = b - o;
    let p2t = c - o;
    // Permute the axes so that the ray travels mostly along z
    let kz = triangle_max_axis(d);
    if d[kz] == 0.0 {
        return miss;
    }
    let kx = (kz + 1) % 3;
    let ky = (kx + 1) % 3;
    let dp = Vec3::new(d[kx], d[ky], d[kz]);
    let mut p0 = Vec3::new(p0t[kx], p0t[ky], p0t[kz]);
    let mut p1 = Vec3::new(p1t[kx], p1t[ky], p1t[kz]);
    let mut p2 = Vec3::new(p2t[kx], p2t[ky], p2t[kz]);
    // Shear the vertices so that the ray runs along +z (z is scaled later, only on a hit)
    let sx = -dp.x / dp.z;
    let sy = -dp.y / dp.z;
    let sz = 1.0 / dp.z;
    p0.x += sx * p0.z;
    p0.y += sy * p0.z;
    p1.x += sx * p1.z;
    p1.y += sy * p1.z;
    p2.x += sx * p2.z;
    p2.y += sy * p2.z;
    // Compute the edge functions, twice the signed areas of the origin with each edge
    let e0 = p1.x * p2.y - p1.y * p2.x;
    let e1 = p2.x * p0.y - p2.y * p0.x;
    let e2 = p0.x * p1.y - p0.y * p1.x;
    // Reject when the origin is strictly inside one edge and strictly outside another
    if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
        return miss;
    }
    let det = e0 + e1 + e2;
    if det == 0.0 {
        return miss;
    }
    // Break ties on edges through the origin by the top-left rule, orientation normalised
    let s = if det > 0.0 { 1.0 } else { -1.0 };
    if e0 == 0.0 && !triangle_edge_owns(s * (p2.x - p1.x), s * (p2.y - p1.y)) {
        return miss;
    }
    if e1 == 0.0 && !triangle_edge_owns(s * (p0.x - p2.x), s * (p0.y - p2.y)) {
        return miss;
    }
    if e2 == 0.0 && !triangle_edge_owns(s * (p1.x - p0.x), s * (p1.y - p0.y)) {
        return miss;
    }
    // Interpolate the scaled z distances with the edge functions to find t
    p0.z *= sz;
    p1.z *= sz;
    p2.z *= sz;
    let t_scaled = e0 * p0.z + e1 * p1.z + e2 * p2.z;
    t_scaled / det
}

/// The hit point projected onto the triangle's plane, and the normal there:
/// the geometric `(b - a) x (c - a)`, or with `FLAG_SMOOTH` the interpolated
/// vertex normal on the geometric normal's side.
pub fn triangle_surface(p: Vec3, data: &[Vec4]) -> ShapeSurface {
    triangle_surface_of(p, data[0].truncate(), data[1].truncate(), data[2].truncate())
}

/// [`triangle_surface`] of the triangle `(a, b, c)`.
pub fn triangle_surface_of(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> ShapeSurface {
    // Compute the geometric normal; the vertex order sets its side
    let n_g = (b - a).cross(c - a);
    let nn = n_g.dot(n_g);
    // Project the point onto the triangle's plane
    let on_plane = p - (n_g.dot(p - a) / nn) * n_g;
    ShapeSurface { p: on_plane, n: n_g }
}

/// The shading normal at the point `p` of the triangle's plane: with
/// `FLAG_SMOOTH`, the barycentric blend of the vertex normals turned to the
/// side of the geometric normal `n_g`; otherwise (or where the blend
/// vanishes) `n_g` itself.
pub fn triangle_shading_normal(p: Vec3, data: &[Vec4], flags: u32, n_g: Vec3) -> Vec3 {
    if flags & FLAG_SMOOTH == 0 {
        return n_g;
    }
    let [a, b, c, n_a, n_b, n_c] = [0, 1, 2, 3, 4, 5].map(|i| data[i].truncate());
    triangle_blend_normal(p, a, b, c, n_a, n_b, n_c, n_g)
}

/// The barycentric weights of the point `p` of the plane of triangle
/// `(a, b, c)` at `a`, `b` and `c`, from the areas of the sub-triangles
/// opposite `a` and `b` (`n_g` the unnormalised geometric normal).
pub fn triangle_weights(p: Vec3, a: Vec3, b: Vec3, c: Vec3, n_g: Vec3) -> Vec3 {
    let nn = n_g.dot(n_g);
    let w_a = (c - b).cross(p - b).dot(n_g) / nn;
    let w_b = (a - c).cross(p - c).dot(n_g) / nn;
    Vec3::new(w_a, w_b, 1.0 - w_a - w_b)
}

/// The surface coordinates of the triangle at `p`: its barycentric weights
/// at the second and third vertices, so the vertices sit at `(0, 0)`,
/// `(1, 0)` and `(0, 1)`.
pub fn triangle_uv(p: Vec3, data: &[Vec4]) -> Vec2 {
    let [a, b, c] = [0, 1, 2].map(|i| data[i].truncate());
    let w = triangle_weights(p, a, b, c, (b - a).cross(c - a));
    Vec2::new(w.y, w.z)
}

/// The barycentric blend at `p` of the vertex normals `n_a`, `n_b`, `n_c`
/// of the triangle `(a, b, c)`, turned to the side of the geometric normal
/// `n_g` (which it falls back to where the blend vanishes).
#[allow(clippy::too_many_arguments)]
pub fn triangle_blend_normal(p: Vec3, a: Vec3, b: Vec3, c: Vec3, n_a: Vec3, n_b: Vec3, n_c: Vec3, n_g: Vec3) -> Vec3 {
    // Interpolate the vertex normals
    let w = triangle_weights(p, a, b, c, n_g);
    let n_s = w.x * n_a + w.y * n_b + w.z * n_c;
    // Turn the shading normal to the geometric side, falling back to n_g where it vanishes
    if n_s.dot(n_s) == 0.0 {
        return n_g;
    }
    if n_s.dot(n_g) < 0.0 {
        -n_s
    } else {
        n_s
    }
}

/// The triangle as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, DVec3, Vec3, Vec4};

    use super::{intersect_triangle, triangle_shading_normal, triangle_surface, triangle_uv};
    use crate::error::SceneError;
    use crate::math::Aabb;
    use crate::shapes::{data_of, Shape, ShapeArgs, ShapeDef, FLAG_SMOOTH, SHAPE_TRIANGLE};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "triangle",
        keys: &["vertices", "normals"],
        parse,
        solid: false,
        bounds: |s| Some(Aabb::from_points(&[s.data[0].truncate(), s.data[1].truncate(), s.data[2].truncate()])),
        csg_intervals: |_| 1,
        intersect: |prim, data, o, d| intersect_triangle(o, d, data_of(prim, data)),
        surface: |prim, data, p, _| triangle_surface(p, data_of(prim, data)),
        shading_normal: Some(|prim, data, p, n| triangle_shading_normal(p, data_of(prim, data), prim.flags, n)),
        uv: |prim, data, p, _| triangle_uv(p, data_of(prim, data)),
        wgsl_file: "shapes/triangle.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/triangle.wgsl"),
        wgsl_intersect: "intersect_triangle(o, d, data_offset)",
        wgsl_surface: "triangle_surface(p, data_offset)",
        wgsl_shading_normal: Some(
            "triangle_shading_normal(p, primitives[prim].data_offset, primitives[prim].flags, n)",
        ),
        wgsl_uv: "triangle_uv(p, data_offset)",
    };

    /// The triangle with `vertices` a, b, c and optional per-vertex shading
    /// `normals`.
    pub fn shape(vertices: [Vec3; 3], normals: Option<[Vec3; 3]>) -> Shape {
        let mut data: Vec<Vec4> = vertices.iter().map(|p| p.extend(0.0)).collect();
        if let Some(ns) = normals {
            data.extend(ns.iter().map(|n| n.extend(0.0)));
        }
        let flags = if normals.is_some() { FLAG_SMOOTH } else { 0 };
        Shape { kind: SHAPE_TRIANGLE, flags, params: Vec4::ZERO, data }
    }

    /// Its `vertices`, with optional per-vertex `normals`.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let label = a.label;
        let Some((v, span)) = a.points::<3>("vertices")? else {
            return a.err(a.span.clone(), format!("{label}: a triangle needs `vertices`"));
        };
        let p = v.map(DVec3::from);
        if p.iter().any(|p| !p.is_finite()) || (p[1] - p[0]).cross(p[2] - p[0]).length() < 1e-12 {
            return a.err(span, format!("{label}: the triangle's vertices must be finite and not collinear"));
        }
        let normals = match a.points::<3>("normals")? {
            None => None,
            Some((ns, span)) => {
                let n = ns.map(DVec3::from);
                if n.iter().any(|n| !n.is_finite() || n.length() < 1e-12) {
                    return a.err(span, format!("{label}: normals must be finite and non-zero"));
                }
                Some(n.map(|n| n.normalize().as_vec3()))
            }
        };
        Ok((shape(p.map(|p| p.as_vec3()), normals), DMat4::IDENTITY))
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

    /// The shape data of a triangle, with optional vertex normals.
    fn tri_data(v: [Vec3; 3], n: Option<[Vec3; 3]>) -> Vec<Vec4> {
        let mut data: Vec<Vec4> = v.iter().map(|p| p.extend(0.0)).collect();
        if let Some(n) = n {
            data.extend(n.iter().map(|n| n.extend(0.0)));
        }
        data
    }

    /// Moeller-Trumbore in f64 (an independent method): `(t, b1, b2)` of the
    /// ray's crossing with the plane, barycentrics of b and c.
    fn reference(o: DVec3, d: DVec3, v: [DVec3; 3]) -> Option<(f64, f64, f64)> {
        let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
        let pv = d.cross(e2);
        let det = e1.dot(pv);
        if det == 0.0 {
            return None;
        }
        let tv = o - v[0];
        let b1 = tv.dot(pv) / det;
        let qv = tv.cross(e1);
        let b2 = d.dot(qv) / det;
        Some((e2.dot(qv) / det, b1, b2))
    }

    #[test]
    fn matches_f64_on_seeded_random_rays() {
        let mut next = rng(3);
        let (mut max_t_err, mut max_n_err, mut max_smooth_err) = (0.0f64, 0.0f64, 0.0f64);
        let (mut rays, mut hits, mut misses, mut skipped) = (0, 0, 0, 0);
        for _ in 0..40_000 {
            let v = [0; 3].map(|_| DVec3::new(next(), next(), next()).as_vec3());
            let ns = [0; 3].map(|_| DVec3::new(next(), next(), next()).normalize().as_vec3());
            let vd = v.map(|p| p.as_dvec3());
            // Aim at a point around the triangle, from a few units away
            let (u, w) = (next() * 0.6 + 0.4, next() * 0.6 + 0.4);
            let target = vd[0] + u * (vd[1] - vd[0]) + w * (vd[2] - vd[0]);
            let o = DVec3::new(next(), next(), next()).normalize() * (3.0 + next());
            let (o32, d32) = (o.as_vec3(), (target - o).normalize().as_vec3());
            // The reference sees exactly the f32 ray the shape sees
            let (o, d) = (o32.as_dvec3(), d32.as_dvec3());
            let n_ref = (vd[1] - vd[0]).cross(vd[2] - vd[0]).normalize();
            let Some((t_ref, b1, b2)) = reference(o, d, vd) else { continue };
            // Skip rays within 1e-5 of an edge (in barycentrics) or within 2 degrees of the plane
            let b = [1.0 - b1 - b2, b1, b2];
            if b.iter().any(|x| x.abs() < 1e-5) || d.dot(n_ref).abs() < 0.035 {
                skipped += 1;
                continue;
            }
            rays += 1;
            let data = tri_data(v, Some(ns));
            let h = intersect_triangle(o32, d32, &data);
            if t_ref > 0.0 && b.iter().all(|&x| x > 0.0) {
                assert_eq!(h.count, 1, "missed: o {o} d {d} v {v:?}");
                assert_eq!(tag_kind(h.tag[0]), HIT_OPEN);
                let t = h.t[0];
                max_t_err = max_t_err.max((t as f64 - t_ref).abs() / t_ref);
                // The geometric normal, and the smooth one against f64 interpolation
                let p = o32 + t * d32;
                let s = triangle_surface(p, &data);
                max_n_err = max_n_err.max(s.n.as_dvec3().angle_between(n_ref));
                let mut smooth_ref = b[0] * ns[0].as_dvec3() + b[1] * ns[1].as_dvec3() + b[2] * ns[2].as_dvec3();
                if smooth_ref.dot(n_ref) < 0.0 {
                    smooth_ref = -smooth_ref;
                }
                if smooth_ref.length() > 0.1 {
                    let s = triangle_surface(p, &data);
                    let n_s = triangle_shading_normal(s.p, &data, FLAG_SMOOTH, s.n);
                    let err = n_s.as_dvec3().angle_between(smooth_ref);
                    max_smooth_err = max_smooth_err.max(err);
                }
                hits += 1;
            } else {
                assert_eq!(h.count, 0, "spurious hit: o {o} d {d} v {v:?} {h:?}");
                misses += 1;
            }
        }
        eprintln!("FIGURE triangle: max_t_rel_err={max_t_err:e} max_normal_err={max_n_err:e} rays={rays}");
        eprintln!(
            "(triangle: {hits} hits, {misses} misses, {skipped} rays near an edge or the plane skipped; \
             max smooth normal error {max_smooth_err:e} rad)"
        );
        assert!(hits > 10_000 && misses > 10_000, "hits {hits} misses {misses}");
        assert!(max_t_err < 1e-5, "max t error {max_t_err}");
        // The smooth normal inherits the hit point's rounding (t's error along the
        // ray) times the rate at which the normals vary, which grows as triangles thin
        assert!(max_n_err < 1e-5 && max_smooth_err < 1e-3, "normal {max_n_err} smooth {max_smooth_err}");
    }

    #[test]
    fn hits_are_open_and_either_winding_is_seen_from_both_sides() {
        let v = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        let flipped = [v[0], v[2], v[1]];
        for tri in [v, flipped] {
            let data = tri_data(tri, None);
            for (o, d) in [(Vec3::new(0.25, 0.25, 2.0), Vec3::NEG_Z), (Vec3::new(0.25, 0.25, -2.0), Vec3::Z)] {
                let h = intersect_triangle(o, d, &data);
                assert_eq!((h.count, h.t[0], h.tag[0]), (1, 2.0, hit_tag(0, HIT_OPEN)));
            }
            // Outside, behind, parallel, and a zero direction
            assert_eq!(intersect_triangle(Vec3::new(0.75, 0.75, 2.0), Vec3::NEG_Z, &data).count, 0);
            assert_eq!(intersect_triangle(Vec3::new(0.25, 0.25, 2.0), Vec3::Z, &data).count, 0);
            assert_eq!(intersect_triangle(Vec3::new(-1.0, 0.25, 0.0), Vec3::X, &data).count, 0);
            assert_eq!(intersect_triangle(Vec3::new(0.25, 0.25, 2.0), Vec3::ZERO, &data).count, 0);
        }
        // The geometric normal follows the vertex order
        assert_eq!(triangle_surface(Vec3::new(0.2, 0.2, 0.0), &tri_data(v, None)).n, Vec3::Z);
        assert_eq!(triangle_surface(Vec3::new(0.2, 0.2, 0.0), &tri_data(flipped, None)).n, Vec3::NEG_Z);
        // Smooth normals are turned to the geometric side
        let data = tri_data(v, Some([Vec3::NEG_Z; 3]));
        let p = Vec3::new(0.2, 0.2, 0.0);
        assert_eq!(triangle_shading_normal(p, &data, FLAG_SMOOTH, triangle_surface(p, &data).n), Vec3::Z);
    }

    #[test]
    fn normals_follow_non_uniform_scale_and_rotation() {
        let world_from_object = DMat4::from_translation(DVec3::new(-1.0, 2.0, 0.5))
            * DMat4::from_quat(DQuat::from_axis_angle(DVec3::new(-0.4, 1.0, 0.3).normalize(), 2.2))
            * DMat4::from_scale(DVec3::new(0.5, 3.0, 1.25));
        let object_from_world = world_from_object.inverse();
        let to_object = object_from_world.as_mat4();
        let n_matrix = normal_from_object(&object_from_world).as_mat3();
        let mut next = rng(41);
        let (mut max_n_err, mut hits_seen) = (0.0f64, 0);
        for _ in 0..5_000 {
            let v = [0; 3].map(|_| DVec3::new(next(), next(), next()).as_vec3());
            let data = tri_data(v, None);
            // Reference: the cross product of the world-space vertices
            let w = v.map(|p| world_from_object.transform_point3(p.as_dvec3()));
            let n_ref = (w[1] - w[0]).cross(w[2] - w[0]).normalize();
            let target = (w[0] + w[1] + w[2]) / 3.0;
            let o_world = target + DVec3::new(next(), next(), next()).normalize() * 8.0;
            let d_world = (target - o_world).normalize();
            let o = to_object.transform_point3(o_world.as_vec3());
            let d = to_object.transform_vector3(d_world.as_vec3());
            let h = intersect_triangle(o, d, &data);
            if h.count == 0 {
                continue;
            }
            let n = (n_matrix * triangle_surface(o + h.t[0] * d, &data).n).normalize().as_dvec3();
            max_n_err = max_n_err.max(n.angle_between(n_ref));
            hits_seen += 1;
        }
        eprintln!("(triangle under transform: max normal error {max_n_err:e} rad over {hits_seen} hits)");
        assert!(hits_seen > 4_900);
        assert!(max_n_err < 1e-4, "max normal error {max_n_err}");
    }

    /// A closed mesh: shared vertices and index triples.
    struct Mesh {
        vertices: Vec<Vec3>,
        triangles: Vec<[usize; 3]>,
    }

    impl Mesh {
        /// A latitude-longitude sphere of `n_theta` bands and `n_phi`
        /// segments around the z axis, each vertex's radius jittered by a
        /// factor in [1, 1 + jitter), and each triangle's winding reversed
        /// at random when `flip` (the tie rule must not depend on winding).
        fn sphere(n_theta: usize, n_phi: usize, jitter: f64, flip: bool, seed: u32) -> Mesh {
            let mut next = rng(seed);
            let mut vertices = vec![Vec3::Z * (1.0 + jitter * (next() * 0.5 + 0.5)) as f32];
            for i in 1..n_theta {
                let theta = std::f64::consts::PI * i as f64 / n_theta as f64;
                for j in 0..n_phi {
                    let phi = std::f64::consts::TAU * j as f64 / n_phi as f64;
                    let r = 1.0 + jitter * (next() * 0.5 + 0.5);
                    let p = DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()) * r;
                    vertices.push(p.as_vec3());
                }
            }
            vertices.push(Vec3::NEG_Z * (1.0 + jitter * (next() * 0.5 + 0.5)) as f32);
            let ring = |i: usize, j: usize| 1 + (i - 1) * n_phi + j % n_phi;
            let south = vertices.len() - 1;
            let mut triangles = Vec::new();
            for j in 0..n_phi {
                triangles.push([0, ring(1, j), ring(1, j + 1)]);
                triangles.push([south, ring(n_theta - 1, j + 1), ring(n_theta - 1, j)]);
                for i in 1..n_theta - 1 {
                    triangles.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
                    triangles.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
                }
            }
            if flip {
                for t in &mut triangles {
                    if next() < 0.0 {
                        t.swap(1, 2);
                    }
                }
            }
            Mesh { vertices, triangles }
        }

        /// The cube [-1, 1]^3, each face split into two triangles along a
        /// diagonal, wound outwards.
        fn cube() -> Mesh {
            let vertices =
                (0..8).map(|i| Vec3::new([-1.0, 1.0][i & 1], [-1.0, 1.0][(i >> 1) & 1], [-1.0, 1.0][i >> 2])).collect();
            let quads = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];
            let triangles = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
            Mesh { vertices, triangles }
        }

        fn data(&self, k: usize) -> Vec<Vec4> {
            tri_data(self.triangles[k].map(|i| self.vertices[i]), None)
        }

        /// Every `(t, triangle)` the ray hits.
        fn hits(&self, datas: &[Vec<Vec4>], o: Vec3, d: Vec3) -> Vec<(f32, usize)> {
            let mut out = Vec::new();
            for (k, data) in datas.iter().enumerate() {
                let h = intersect_triangle(o, d, data);
                assert!(h.count <= 1 && (h.count == 0 || tag_kind(h.tag[0]) == HIT_OPEN));
                if h.count == 1 {
                    out.push((h.t[0], k));
                }
            }
            out.sort_by(|a, b| a.0.total_cmp(&b.0));
            out
        }

        fn share_a_vertex(&self, a: usize, b: usize) -> bool {
            self.triangles[a].iter().any(|v| self.triangles[b].contains(v))
        }
    }

    /// A uniform direction from two numbers in [-1, 1).
    fn direction(u: f64, v: f64) -> DVec3 {
        let z = u;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = std::f64::consts::PI * v;
        DVec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    #[test]
    fn closed_meshes_are_watertight() {
        // In the spirit of pbrt-v4's Triangle.Watertight: rays from inside a closed,
        // jittered (non-convex) mesh must hit it, an odd number of times, and never
        // twice at one point (two triangles sharing a vertex at the same t). The
        // convex unjittered sphere must be hit exactly once.
        let meshes = [
            ("jittered sphere", Mesh::sphere(16, 16, 0.5, true, 101), false, 80_000),
            ("finer jittered sphere", Mesh::sphere(36, 32, 0.2, true, 202), false, 10_000),
            ("convex sphere", Mesh::sphere(24, 24, 0.0, false, 303), true, 20_000),
        ];
        let mut next = rng(77);
        let (mut rays, mut misses, mut doubles, mut even) = (0u64, 0u64, 0u64, 0u64);
        for (name, mesh, convex, n) in &meshes {
            let datas: Vec<_> = (0..mesh.triangles.len()).map(|k| mesh.data(k)).collect();
            for _ in 0..*n {
                // A point in the ball of radius 0.5, a uniform direction
                let o = loop {
                    let p = DVec3::new(next(), next(), next());
                    if p.length_squared() <= 1.0 {
                        break (p * 0.5).as_vec3();
                    }
                };
                let d = direction(next(), next()).as_vec3();
                let hits = mesh.hits(&datas, o, d);
                rays += 1;
                if hits.is_empty() {
                    misses += 1;
                    eprintln!("{name}: miss o {o} d {d}");
                }
                if hits.len() % 2 == 0 {
                    even += 1;
                }
                for w in hits.windows(2) {
                    let ((ta, a), (tb, b)) = (w[0], w[1]);
                    if tb - ta <= 1e-5 * tb && mesh.share_a_vertex(a, b) {
                        doubles += 1;
                        eprintln!("{name}: double hit o {o} d {d}: {ta} on {a}, {tb} on {b}");
                    }
                }
                if *convex {
                    assert_eq!(hits.len(), 1, "{name}: o {o} d {d} {hits:?}");
                }
            }
        }
        eprintln!(
            "FIGURE triangle_watertight: rays={rays} misses={misses} double_hits={doubles} even_hit_counts={even}"
        );
        assert_eq!((misses, doubles, even), (0, 0, 0));
    }

    /// Whether the f64 ray crosses the f64 triangle (Moeller-Trumbore).
    fn crosses(o: DVec3, d: DVec3, v: [DVec3; 3]) -> bool {
        matches!(reference(o, d, v), Some((t, b1, b2)) if t > 0.0 && b1 > 0.0 && b2 > 0.0 && b1 + b2 < 1.0)
    }

    #[test]
    fn rays_aimed_at_shared_edges_and_vertices_hit_once() {
        // Rays from inside the jittered mesh towards points on its shared edges
        // (computed in f32, so the ray passes within rounding of the edge) and
        // at its vertices. Where the edge (or the vertex's fan) projects around
        // the aimed point, exactly one triangle there is hit: none slips, none
        // doubles. Where it folds (the ray grazes the mesh at a silhouette
        // edge, the two triangles on the same side), a tangent contact, both or
        // neither are hit. Either way the ray's total count stays odd.
        let mesh = Mesh::sphere(16, 16, 0.5, true, 101);
        let datas: Vec<_> = (0..mesh.triangles.len()).map(|k| mesh.data(k)).collect();
        let tri64 = |m: usize| mesh.triangles[m].map(|i| mesh.vertices[i].as_dvec3());
        let mut next = rng(88);
        let (mut rays, mut vertex_rays, mut folds, mut slips, mut doubles, mut even) = (0, 0, 0, 0, 0, 0);
        for _ in 0..50_000 {
            let o = (DVec3::new(next(), next(), next()) * 0.3).as_vec3();
            let k = ((next() * 0.5 + 0.5) * mesh.triangles.len() as f64) as usize;
            let e = ((next() * 0.5 + 0.5) * 3.0) as usize;
            let (i, j) = (mesh.triangles[k][e], mesh.triangles[k][(e + 1) % 3]);
            let (vi, vj) = (mesh.vertices[i], mesh.vertices[j]);
            // Aim at a point on the edge, or one time in eight at its first vertex
            let s = next() * 0.5 + 0.5;
            let at_vertex = s < 0.125;
            let q = if at_vertex { vi } else { vi + (vj - vi) * s as f32 };
            let d = q - o;
            // The triangles around the edge, or around the vertex
            let around: Vec<usize> = (0..mesh.triangles.len())
                .filter(|&m| mesh.triangles[m].contains(&i) && (at_vertex || mesh.triangles[m].contains(&j)))
                .collect();
            // Tell a proper crossing from a fold in f64: around an edge, the third
            // vertices lie on opposite sides of the plane through o and the edge;
            // around a vertex, rays perturbed slightly every way cross the fan once
            let (od, dd) = (o.as_dvec3(), d.as_dvec3());
            let proper = if at_vertex {
                let (u, w) = dd.any_orthonormal_pair();
                (0..16).all(|n| {
                    let a = std::f64::consts::TAU * n as f64 / 16.0;
                    let dp = dd + 1e-5 * dd.length() * (a.cos() * u + a.sin() * w);
                    around.iter().filter(|&&m| crosses(od, dp, tri64(m))).count() == 1
                })
            } else {
                let side = |m: usize| {
                    let third = *mesh.triangles[m].iter().find(|&&x| x != i && x != j).unwrap();
                    let (a, b) = (vi.as_dvec3() - od, vj.as_dvec3() - od);
                    a.cross(b).dot(mesh.vertices[third].as_dvec3() - od).signum()
                };
                side(around[0]) != side(around[1])
            };
            let hits = mesh.hits(&datas, o, d);
            let n_around = hits.iter().filter(|(_, m)| around.contains(m)).count();
            rays += 1;
            vertex_rays += at_vertex as u32;
            if hits.len() % 2 == 0 {
                even += 1;
                eprintln!("even count: o {o} towards {q} {hits:?}");
            }
            if !proper {
                folds += 1;
                assert!(at_vertex || n_around != 1, "fold hit once: o {o} towards {q}");
                continue;
            }
            match n_around {
                0 => slips += 1,
                1 => {}
                _ => doubles += 1,
            }
            if n_around != 1 {
                eprintln!("{n_around} hits around: o {o} towards {q} (vertex {at_vertex}) {hits:?}");
            }
        }
        eprintln!(
            "FIGURE triangle_edges: rays={rays} vertex_rays={vertex_rays} folds={folds} slips={slips} \
             double_hits={doubles} even_hit_counts={even}"
        );
        assert_eq!((slips, doubles, even), (0, 0, 0));
    }

    #[test]
    fn rays_exactly_through_shared_edges_and_vertices_hit_one_triangle() {
        // The cube split into 12 triangles, from dyadic points inside towards
        // dyadic points on every edge and at every corner. With the largest
        // direction component a power of two the shear is exact, so these rays
        // pass exactly through the edge lines: the edge functions are exactly 0
        // and the tie rule alone decides. Reversing any triangle's winding must
        // not change the count.
        let cube = Mesh::cube();
        let mut edges = Vec::new();
        for t in &cube.triangles {
            for e in 0..3 {
                let (i, j) = (t[e].min(t[(e + 1) % 3]), t[e].max(t[(e + 1) % 3]));
                if !edges.contains(&(i, j)) {
                    edges.push((i, j));
                }
            }
        }
        assert_eq!(edges.len(), 18);
        for flip_mask in [0u32, 0b1010_0110_1001, 0xfff] {
            let mut mesh = Mesh::cube();
            for (k, t) in mesh.triangles.iter_mut().enumerate() {
                if flip_mask >> k & 1 == 1 {
                    t.swap(1, 2);
                }
            }
            let datas: Vec<_> = (0..mesh.triangles.len()).map(|k| mesh.data(k)).collect();
            for o in [Vec3::ZERO, Vec3::new(0.25, -0.5, 0.125), Vec3::new(-0.75, 0.5, -0.5)] {
                let mut targets: Vec<Vec3> = mesh.vertices.clone();
                for &(i, j) in &edges {
                    for s in [0.25f32, 0.5, 0.625] {
                        targets.push(mesh.vertices[i] + (mesh.vertices[j] - mesh.vertices[i]) * s);
                    }
                }
                for q in targets {
                    let d = q - o;
                    // Scale so the largest component is +-1 (exact: the ones here are powers of two)
                    let d = d / d.abs().max_element();
                    let hits = mesh.hits(&datas, o, d);
                    assert_eq!(hits.len(), 1, "o {o} towards {q} (flips {flip_mask:#x}): {hits:?}");
                    assert!((o + hits[0].0 * d - q).length() < 1e-6);
                }
            }
        }
    }
}
