//! A planar polygon of any number of vertices, optionally with holes, laid
//! in `y = 0` with normal +y: an open surface. Part 0.
//!
//! Twin: `shaders/shapes/polygon.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "polygon"
//! vertices = [[0, 0, 0], [3, 0, 0], [3, 0, 3], [0, 0, 3]]  # 3 or more, in one plane
//! holes = [[[1, 0, 1], [2, 0, 1], [1.5, 0, 2]]]             # optional: loops in that plane
//! ```
//!
//! # Object space and records
//! The loader fits a plane to the points in f64 ([`def::fit_plane`]:
//! Newell's normal of the `vertices` loop, through the mean of every point
//! of every loop), refuses points off it, and places the polygon by the
//! rigid motion that maps object space onto that plane: the origin to the
//! mean, +y to the unit normal (the side from which `vertices` runs
//! counter-clockwise), x and z to an orthonormal basis of the plane. Each
//! loop's vertices, as object-space `(x, z)` rounded to f32, become a closed
//! loop of edges in the shape data, one `vec4` per edge, `data[i] = (a.x,
//! a.z, b.x, b.z)`, every loop's edges one after the other; `params.x` is
//! the number of edges in all (exact in f32 up to 2^24, which the loader
//! checks).
//!
//! # Intersection
//! The ray meets `y = 0` at `t = -o.y / d.y`; a ray parallel to the plane
//! reports nothing, nor does one whose crossing is at `t <= 0` or at `|t| >=
//! T_FAR` (detected without dividing, as the disk does). The crossing point
//! `(x, z)` is inside when the half-line from it towards +x crosses an odd
//! number of edges: the even-odd (parity) rule, under which the outer loop
//! and the holes are alike, all just loops, and a region covered by an even
//! number of loops is a hole. The hit is tagged `HIT_OPEN`. Each ray costs
//! one pass over every edge; there is no acceleration inside a polygon.
//!
//! # The half-open rule: points on edges and vertices
//! An edge is crossed ([`polygon_edge_crosses`]) when one endpoint is at or
//! below the point (`z_end <= z`) and the other above it (`z_end > z`), and
//! the point lies strictly left of the edge directed upward, that is the
//! edge meets the line through the point strictly right of it. Exactly on
//! the boundary, this decides as if the point were nudged right by an
//! infinitesimal `e` and up by a far smaller `e^2`: a vertex at the point's
//! height counts as below it, a point on an edge as right of that edge, and
//! horizontal edges never count. The nudged point lies on no edge, so it is
//! inside exactly one of the polygons that tile a neighbourhood of the
//! point: a point on an edge shared by two polygons (or two loops) is in
//! exactly one of them, and a point at a vertex shared by a fan of polygons
//! around it in exactly one of the fan.
//!
//! In f32 the side test is the edge function `(h - l) x (p - l)` of the
//! edge oriented upward, from its lower endpoint `l` to its upper `h`,
//! whatever direction its loop runs: two polygons sharing an edge (in one
//! object space, with bitwise the same endpoints) evaluate the same
//! expression on the same operands, so they see the same value and make the
//! same decision; none slips between them, none counts twice. At a shared
//! vertex the differences `p - l` are exactly 0, so the edges there are
//! decided by the rule alone. Unlike the triangle's tie rule, this holds
//! even where a compiler fuses the multiply and add, since both polygons
//! are evaluated by one expression. Two separate `polygon` objects sharing
//! an edge in the scene are each fitted and placed on their own, so their
//! edges are not bitwise shared: like any two separately placed surfaces,
//! they may leave a gap of rounding width between them.
//!
//! # Surface
//! The hit point projected onto `y = 0`, with normal +y (the renderer turns
//! an open surface's normal towards the ray).

use glam::{Vec3, Vec4, Vec4Swizzles};

use super::{hit_tag, HitList, ShapeSurface, HIT_OPEN};

/// `1 / T_FAR`: the crossing `-o.y / d.y` lies within `T_FAR` exactly when
/// `|o.y| * POLYGON_INV_T_FAR < |d.y|`, a test that cannot overflow.
const POLYGON_INV_T_FAR: f32 = 1.0e-30;

/// Whether the half-line from `(x, z)` towards +x crosses the edge `e =
/// (a.x, a.z, b.x, b.z)`, by the half-open rule of the module doc.
pub fn polygon_edge_crosses(e: Vec4, x: f32, z: f32) -> bool {
    // Keep edges with one end at or below z and the other above it (half-open in z)
    let a_below = e.y <= z;
    let b_below = e.w <= z;
    if a_below == b_below {
        return false;
    }
    // Orient the edge upward, so that every polygon sharing it computes the same value
    let lo = if a_below { e.xy() } else { e.zw() };
    let hi = if a_below { e.zw() } else { e.xy() };
    // Count it when the point is strictly left of the upward edge (the crossing strictly right of x)
    (hi.x - lo.x) * (z - lo.y) - (hi.y - lo.y) * (x - lo.x) > 0.0
}

/// The crossing of the object-space ray `o + t d` with the polygon whose
/// `params.x` edges are `data[0..]`, if any.
pub fn intersect_polygon(o: Vec3, d: Vec3, params: Vec4, data: &[Vec4]) -> HitList {
    let mut hits = HitList::new();
    // Skip rays parallel to the plane or crossing it beyond T_FAR (no division by a tiny d.y)
    if o.y.abs() * POLYGON_INV_T_FAR >= d.y.abs() {
        return hits;
    }
    // Intersect the plane y = 0, ahead of the origin
    let t = -o.y / d.y;
    if t <= 0.0 {
        return hits;
    }
    let x = o.x + t * d.x;
    let z = o.z + t * d.z;
    // Count the edges the half-line from (x, z) towards +x crosses: inside when odd
    #[expect(clippy::cast_possible_truncation, reason = "the edge count is a whole number below 2^24 (validation)")]
    let count = params.x as u32;
    let mut inside = false;
    for i in 0..count {
        if polygon_edge_crosses(data[i as usize], x, z) {
            inside = !inside;
        }
    }
    if inside {
        hits.insert(t, hit_tag(0, HIT_OPEN));
    }
    hits
}

/// The object-space hit point projected onto `y = 0`, and the normal +y.
pub fn polygon_surface(p: Vec3) -> ShapeSurface {
    ShapeSurface { p: Vec3::new(p.x, 0.0, p.z), n: Vec3::Y }
}

/// The polygon as the scene file and the registry know it: its keys and
/// how they parse (the plane fit), its record, bounds and CSG capacity, the
/// calls of its twins.
pub mod def {
    use glam::{DMat4, DVec2, DVec3, Vec2, Vec3, Vec4};

    use super::{intersect_polygon, polygon_surface};
    use crate::error::SceneError;
    use crate::math::{plane_uv, Aabb};
    use crate::shapes::{data_of, Shape, ShapeArgs, ShapeDef, SHAPE_POLYGON};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "polygon",
        keys: &["vertices", "holes"],
        parse,
        solid: false,
        // The box of its vertices (every edge's first end), flat in y = 0
        bounds: |s| Some(Aabb::from_points(&s.data.iter().map(|e| Vec3::new(e.x, 0.0, e.y)).collect::<Vec<_>>())),
        csg_intervals: |_| 1,
        intersect: |prim, data, o, d| intersect_polygon(o, d, prim.params, data_of(prim, data)),
        surface: |_, _, p, _| polygon_surface(p),
        shading_normal: None,
        uv: |_, _, p, _| plane_uv(p),
        wgsl_file: "shapes/polygon.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/polygon.wgsl"),
        wgsl_intersect: "intersect_polygon(o, d, params, data_offset)",
        wgsl_surface: "polygon_surface(p)",
        wgsl_shading_normal: None,
        wgsl_uv: "plane_uv(p)",
    };

    /// How far a point may lie from the fitted plane, as a fraction of the
    /// polygon's extent (the diagonal of its points' box). Coordinates
    /// written with seven significant digits, or exported from f32 (whose
    /// rounding is 6e-8 of the value), miss an exact plane by about 1e-7 of
    /// the extent; 1e-6 accepts that with a margin, while flattening a point
    /// by at most that much moves it less than a pixel of any image up to a
    /// million pixels across the polygon. Anything farther off is a
    /// mistake in the input, not rounding, and is refused.
    pub const PLANARITY_TOLERANCE: f64 = 1e-6;

    /// The smallest `|Newell normal|` (twice the loop's area) a loop may
    /// have, as a fraction of the square of its own extent. The f64 cross
    /// products Newell's sum adds round by about 1e-16 of that square, so at
    /// 1e-10 the fitted normal's direction is still good to 1e-6, what the
    /// planarity test allows; below it the loop is collinear (or its
    /// windings cancel) and has no plane. Measured against each loop's own
    /// extent, a hole that is merely small is not taken for a line.
    pub const MIN_AREA: f64 = 1e-10;

    /// The most edges a polygon may have: the count is stored as an f32,
    /// exact up to 2^24.
    pub const MAX_EDGES: usize = 1 << 24;

    /// A polygon's loops laid onto the plane fitted to them.
    #[derive(Clone, Debug, PartialEq)]
    pub struct PolygonFit {
        /// The placement: object space onto the fitted plane, a rotation
        /// and a translation (origin at the mean of the points, +y the unit
        /// normal, x and z an orthonormal basis of the plane).
        pub frame_from_object: DMat4,
        /// Each loop's vertices as object-space `(x, z)`.
        pub loops: Vec<Vec<DVec2>>,
    }

    /// Why a polygon's loops have no plane.
    #[derive(Clone, Debug, PartialEq)]
    pub enum FitProblem {
        /// Loop `loop_index` (0 is `vertices`, `j + 1` is `holes[j]`)
        /// encloses no area: collinear, or its windings cancel.
        Degenerate {
            /// The loop.
            loop_index: usize,
        },
        /// Point `vertex` of loop `loop_index` is `distance` from the
        /// fitted plane, more than the `tolerance` allowed.
        NotPlanar {
            /// The loop (0 is `vertices`, `j + 1` is `holes[j]`).
            loop_index: usize,
            /// The point in its loop.
            vertex: usize,
            /// Its distance from the plane.
            distance: f64,
            /// The most allowed (`PLANARITY_TOLERANCE` times the extent).
            tolerance: f64,
        },
    }

    /// Twice the vector area of the closed `points` (Newell's normal),
    /// taken about `centre` to keep the products small.
    fn newell(points: &[DVec3], centre: DVec3) -> DVec3 {
        let n = points.len();
        (0..n).map(|i| (points[i] - centre).cross(points[(i + 1) % n] - centre)).sum()
    }

    /// The diagonal of the box of `points`.
    fn extent(points: impl Iterator<Item = DVec3>) -> f64 {
        let (lo, hi) = points.fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)));
        (hi - lo).length()
    }

    /// Fits a plane to the polygon's finite loops (each of at least 3
    /// points, `loops[0]` the outer one): Newell's normal of `loops[0]`
    /// through the mean of every point, all in f64; refuses a loop with no
    /// area and a point off the plane by more than [`PLANARITY_TOLERANCE`]
    /// of the extent (the worst such point is named).
    pub fn fit_plane(loops: &[Vec<DVec3>]) -> Result<PolygonFit, FitProblem> {
        // Take the mean of every point
        let points = || loops.iter().flatten().copied();
        let count = points().count() as f64;
        let centre = points().sum::<DVec3>() / count;
        // Refuse loops with no area (collinear, or windings that cancel)
        let normals: Vec<DVec3> = loops.iter().map(|l| newell(l, centre)).collect();
        let flat_loop = |(l, n): (&Vec<DVec3>, &DVec3)| n.length() <= MIN_AREA * extent(l.iter().copied()).powi(2);
        if let Some(j) = loops.iter().zip(&normals).position(flat_loop) {
            return Err(FitProblem::Degenerate { loop_index: j });
        }
        // Measure every point's distance from the plane, keeping the worst
        let normal = normals[0].normalize();
        let tolerance = PLANARITY_TOLERANCE * extent(points());
        let mut worst = (0, 0, 0.0f64);
        for (j, l) in loops.iter().enumerate() {
            for (i, p) in l.iter().enumerate() {
                let distance = (*p - centre).dot(normal).abs();
                if distance > worst.2 {
                    worst = (j, i, distance);
                }
            }
        }
        if worst.2 > tolerance {
            return Err(FitProblem::NotPlanar { loop_index: worst.0, vertex: worst.1, distance: worst.2, tolerance });
        }
        // Lay the plane onto y = 0: x and z an orthonormal basis with x cross y = z
        let x_axis = normal.any_orthonormal_vector();
        let z_axis = x_axis.cross(normal);
        let frame_from_object =
            DMat4::from_cols(x_axis.extend(0.0), normal.extend(0.0), z_axis.extend(0.0), centre.extend(1.0));
        let flat = |p: &DVec3| DVec2::new((*p - centre).dot(x_axis), (*p - centre).dot(z_axis));
        Ok(PolygonFit { frame_from_object, loops: loops.iter().map(|l| l.iter().map(flat).collect()).collect() })
    }

    /// The polygon in y = 0 bounded by the closed `loops` of object-space
    /// `(x, z)` points (inside by the even-odd rule).
    pub fn shape(loops: &[Vec<Vec2>]) -> Shape {
        let mut data = Vec::new();
        for l in loops {
            for i in 0..l.len() {
                let (a, b) = (l[i], l[(i + 1) % l.len()]);
                data.push(Vec4::new(a.x, a.y, b.x, b.y));
            }
        }
        let params = Vec4::new(data.len() as f32, 0.0, 0.0, 0.0);
        Shape { kind: SHAPE_POLYGON, flags: 0, params, data }
    }

    /// Its `vertices` and optional `holes`, fitted to their plane.
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let label = a.label;
        let Some((outer, outer_span)) = a.point_list("vertices")? else {
            return a.err(a.span.clone(), format!("{label}: a polygon needs `vertices`"));
        };
        // Each loop with its name in messages and the span of the key that holds it
        let mut named = vec![("vertices".to_owned(), outer, outer_span)];
        if let Some((holes, span)) = a.point_lists("holes")? {
            named.extend(holes.into_iter().enumerate().map(|(j, h)| (format!("holes[{j}]"), h, span.clone())));
        }
        // Check each loop's size and that its points are finite
        for (name, points, span) in &named {
            if points.len() < 3 {
                return a.err(span.clone(), format!("{label}: `{name}` needs at least 3 points, not {}", points.len()));
            }
            if let Some(i) = points.iter().position(|p| !DVec3::from(*p).is_finite()) {
                return a.err(span.clone(), format!("{label}: {name}[{i}] must be finite"));
            }
        }
        let edges: usize = named.iter().map(|(_, p, _)| p.len()).sum();
        if edges > MAX_EDGES {
            return a.err(named[0].2.clone(), format!("{label}: a polygon has at most {MAX_EDGES} edges"));
        }
        // Fit the plane, and say which loop or point does not fit it
        let loops: Vec<Vec<DVec3>> =
            named.iter().map(|(_, p, _)| p.iter().map(|&p| DVec3::from(p)).collect()).collect();
        let fit = match fit_plane(&loops) {
            Ok(fit) => fit,
            Err(FitProblem::Degenerate { loop_index }) => {
                let (name, _, span) = &named[loop_index];
                return a.err(
                    span.clone(),
                    format!("{label}: `{name}` encloses no area (its points are collinear, or its windings cancel)"),
                );
            }
            Err(FitProblem::NotPlanar { loop_index, vertex, distance, tolerance }) => {
                let (name, _, span) = &named[loop_index];
                return a.err(
                    span.clone(),
                    format!(
                        "{label}: the polygon is not planar: {name}[{vertex}] is {distance:.3e} from the plane \
                         fitted to its points, more than the {tolerance:.1e} (1e-6 of its extent) allowed: \
                         put every point of every loop in one plane"
                    ),
                );
            }
        };
        let loops: Vec<Vec<Vec2>> = fit.loops.iter().map(|l| l.iter().map(|p| p.as_vec2()).collect()).collect();
        Ok((shape(&loops), fit.frame_from_object))
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::def::{fit_plane, shape, FitProblem};
    use super::*;
    use crate::shapes::tag_kind;
    use glam::{DVec2, DVec3, Vec2};

    /// A seeded uniform number in [-1, 1).
    fn rng(seed: u32) -> impl FnMut() -> f64 {
        let mut rng = crate::testing::Rng(seed);
        move || rng.signed_f64()
    }

    /// The hits of the object-space ray on the polygon bounded by `loops`.
    fn hit(loops: &[Vec<Vec2>], o: Vec3, d: Vec3) -> HitList {
        let s = shape(loops);
        intersect_polygon(o, d, s.params, &s.data)
    }

    /// A closed loop of `(x, z)` points.
    fn lp(points: &[[f32; 2]]) -> Vec<Vec2> {
        points.iter().map(|&p| Vec2::from(p)).collect()
    }

    /// The even-odd rule in f64 (W. R. Franklin's PNPOLY), and the distance
    /// from `p` to the nearest edge.
    fn reference(loops: &[Vec<Vec2>], p: DVec2) -> (bool, f64) {
        let (mut inside, mut nearest) = (false, f64::INFINITY);
        for l in loops {
            for i in 0..l.len() {
                let (a, b) = (l[i].as_dvec2(), l[(i + 1) % l.len()].as_dvec2());
                if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
                    inside = !inside;
                }
                let s = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                nearest = nearest.min((a + s * (b - a) - p).length());
            }
        }
        (inside, nearest)
    }

    #[test]
    fn a_square_with_a_square_hole() {
        let loops = [
            lp(&[[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]]),
            lp(&[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]),
        ];
        // Through the hole (its centre, near its edges) and outside: nothing
        for (x, z) in [(0.0, 0.0), (0.5, -0.7), (0.99, 0.99), (-0.999, 0.0), (2.5, 0.0), (0.0, -2.01)] {
            for (o, d) in
                [(Vec3::new(x, 3.0, z), Vec3::NEG_Y), (Vec3::new(x + 1.5, -2.0, z - 0.5), Vec3::new(-1.5, 2.0, 0.5))]
            {
                assert_eq!(hit(&loops, o, d).count, 0, "through ({x}, {z}) from {o}");
            }
        }
        // Through the ring: one open crossing at the plane's t, normal +y on either side
        for (x, z) in [(1.5, 0.0), (-1.7, 1.9), (0.0, -1.2), (1.01, 1.01), (-1.99, -1.99)] {
            let h = hit(&loops, Vec3::new(x, 3.0, z), Vec3::NEG_Y);
            assert_eq!((h.count, h.t[0], h.tag[0]), (1, 3.0, hit_tag(0, HIT_OPEN)), "({x}, {z}) from above");
            let (o, d) = (Vec3::new(x + 1.5, -2.0, z - 0.5), Vec3::new(-1.5, 2.0, 0.5) * 0.25);
            let h = hit(&loops, o, d);
            assert_eq!((h.count, tag_kind(h.tag[0])), (1, HIT_OPEN), "({x}, {z}) from below");
            assert!((h.t[0] - 4.0).abs() < 1e-6, "t {}", h.t[0]);
            let s = polygon_surface(o + h.t[0] * d);
            assert_eq!(s.n, Vec3::Y);
            assert_eq!(s.p.y, 0.0);
            assert!((s.p - Vec3::new(x, 0.0, z)).length() < 1e-6, "{}", s.p);
        }
        // Parallel to the plane, in it, behind the origin or beyond T_FAR: nothing
        let ring = Vec3::new(1.5, 0.0, 0.0);
        assert_eq!(hit(&loops, ring + Vec3::Y, Vec3::X).count, 0);
        assert_eq!(hit(&loops, ring - Vec3::X, Vec3::X).count, 0);
        assert_eq!(hit(&loops, ring + Vec3::Y, Vec3::Y).count, 0);
        assert_eq!(hit(&loops, ring, Vec3::Y).count, 0);
        assert_eq!(hit(&loops, ring + Vec3::Y, Vec3::new(0.0, -1e-31, 0.0)).count, 0);
    }

    #[test]
    fn matches_an_f64_even_odd_reference_on_seeded_random_rays() {
        // Ten random star-shaped polygons, each with a star-shaped hole around
        // an offset centre (wound either way), against 1000 rays each
        let mut next = rng(17);
        let near_edge = 1e-5;
        let (mut rays, mut hits, mut misses, mut skipped) = (0, 0, 0, 0);
        let (mut near, mut near_disagree, mut max_disagree_distance, mut max_t_err) = (0, 0, 0.0f64, 0.0f64);
        for _ in 0..10 {
            let star = |n: usize, r0: f64, r1: f64, c: DVec2, next: &mut dyn FnMut() -> f64| -> Vec<Vec2> {
                (0..n)
                    .map(|k| {
                        let a = std::f64::consts::TAU * (k as f64 + 0.4 * (next() + 1.0)) / n as f64;
                        let r = r0 + (r1 - r0) * 0.5 * (next() + 1.0);
                        (c + r * DVec2::new(a.cos(), a.sin())).as_vec2()
                    })
                    .collect()
            };
            let outer = star(16, 1.0, 2.0, DVec2::ZERO, &mut next);
            let centre = DVec2::new(next(), next()) * 0.15;
            let mut hole = star(9, 0.3, 0.8, centre, &mut next);
            if next() < 0.0 {
                hole.reverse();
            }
            let loops = [outer, hole];
            let s = shape(&loops);
            for k in 0..1000 {
                let o = DVec3::new(next(), next(), next()) * 4.0;
                // Aim at a point of the plane, or one time in four within 1e-3 to 1e-8 of an edge
                let mut target = DVec3::new(next() * 2.3, 0.0, next() * 2.3);
                if k % 4 == 0 {
                    let l = &loops[(next() > 0.0) as usize];
                    let i = ((next() * 0.5 + 0.5) * l.len() as f64) as usize;
                    let (a, b) = (l[i].as_dvec2(), l[(i + 1) % l.len()].as_dvec2());
                    let off = 10f64.powf(-3.0 - 2.5 * (next() + 1.0)) * next().signum();
                    let q = a + (b - a) * (next() * 0.5 + 0.5) + off * (b - a).perp().normalize();
                    target = DVec3::new(q.x, 0.0, q.y);
                }
                let (o32, d32) = (o.as_vec3(), (target - o).normalize().as_vec3());
                // The reference sees exactly the f32 ray the shape sees
                let (o, d) = (o32.as_dvec3(), d32.as_dvec3());
                // Skip rays within 1e-3 of parallel to the plane
                if d.y.abs() < 1e-3 {
                    skipped += 1;
                    continue;
                }
                rays += 1;
                let h = intersect_polygon(o32, d32, s.params, &s.data);
                assert!(h.count <= 1);
                let t_ref = -o.y / d.y;
                let p = o + t_ref * d;
                let (inside, distance) = reference(&loops, DVec2::new(p.x, p.z));
                let expected = t_ref > 0.0 && inside;
                // Within a hair of an edge rounding may decide either way: count those
                if t_ref > 0.0 && distance < near_edge {
                    near += 1;
                    if (h.count == 1) != expected {
                        near_disagree += 1;
                        max_disagree_distance = max_disagree_distance.max(distance);
                    }
                    continue;
                }
                assert_eq!(h.count == 1, expected, "o {o} d {d}: point {p} at {distance} from an edge");
                if expected {
                    max_t_err = max_t_err.max((h.t[0] as f64 - t_ref).abs() / t_ref);
                    hits += 1;
                } else {
                    misses += 1;
                }
            }
        }
        eprintln!(
            "FIGURE polygon: rays={rays} hits={hits} misses={misses} near_edge={near} near_edge_disagree={near_disagree} \
             max_disagree_distance={max_disagree_distance:e} max_t_rel_err={max_t_err:e}"
        );
        eprintln!("(polygon: {skipped} rays within 1e-3 of parallel skipped)");
        assert!(rays >= 9_900 && hits > 2_000 && misses > 2_000, "rays {rays} hits {hits} misses {misses}");
        assert!(near > 100 && near_disagree <= near / 4, "{near_disagree} of {near} rays near an edge disagree");
        // The f32 hit point a few units from the origin is rounded by a few 1e-7
        assert!(max_disagree_distance < 1e-6, "a disagreement {max_disagree_distance} from an edge");
        assert!(max_t_err < 1e-6, "max t error {max_t_err}");
    }

    /// A fan of polygons around the dyadic vertex `v`: `n` quadrilaterals
    /// `(v, r_k, m_k, r_k+1)`, every other one a dart (concave at `m_k`),
    /// some wound backwards; and the outline of their union.
    fn fan(v: Vec2, n: usize, next: &mut dyn FnMut() -> f64) -> (Vec<Vec<Vec2>>, Vec<Vec2>) {
        // Round to multiples of 1/64 so that every vertex is exact and shared bitwise
        let dyadic = |p: DVec2| ((p * 64.0).round() / 64.0).as_vec2();
        let ring: Vec<Vec2> = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * (k as f64 + 0.3 * next()) / n as f64;
                v + dyadic((1.5 + 0.4 * next()) * DVec2::new(a.cos(), a.sin()))
            })
            .collect();
        let mut polygons = Vec::new();
        let mut outline = Vec::new();
        for k in 0..n {
            let (r0, r1) = (ring[k], ring[(k + 1) % n]);
            // The dart's tip lies inside the triangle (v, r0, r1), the kite's beyond r0 r1
            let s = if k % 2 == 0 { 0.25 } else { 0.7 };
            let m = v + dyadic(((r0 + r1 - 2.0 * v) * s).as_dvec2());
            let mut quad = vec![v, r0, m, r1];
            if k % 3 == 1 {
                quad.reverse();
            }
            polygons.push(quad);
            outline.extend([r0, m]);
        }
        (polygons, outline)
    }

    #[test]
    fn rays_through_shared_vertices_and_edges_of_a_fan_hit_one_polygon() {
        let mut next = rng(23);
        let (mut rays, mut on_vertex, mut on_edge) = (0, 0, 0);
        for (v, n) in [(Vec2::new(0.25, -0.5), 6), (Vec2::ZERO, 5), (Vec2::new(-1.0, 0.125), 8)] {
            let (polygons, outline) = fan(v, n, &mut next);
            let shapes: Vec<_> = polygons.iter().map(|p| shape(std::slice::from_ref(p))).collect();
            let count = |o: Vec3, d: Vec3| {
                shapes.iter().filter(|s| intersect_polygon(o, d, s.params, &s.data).count == 1).count()
            };
            // Exactly at the shared vertex: straight down, and obliquely from dyadic
            // origins (t = 1 and the crossing point are then exact)
            let at_v = Vec3::new(v.x, 0.0, v.y);
            assert_eq!(count(at_v + Vec3::Y, Vec3::NEG_Y), 1, "vertex {v} from above");
            assert_eq!(count(at_v - Vec3::Y, Vec3::Y), 1, "vertex {v} from below");
            for _ in 0..200 {
                let o = at_v + (Vec3::new(next() as f32, next() as f32, next() as f32) * 64.0).round() / 16.0;
                if o.y == 0.0 {
                    continue;
                }
                assert_eq!(count(o, at_v - o), 1, "vertex {v} from {o}");
                on_vertex += 1;
            }
            // Exactly on each shared edge (dyadic points of v r_k, which is shared)
            for p in &polygons {
                let r = p[(p.iter().position(|&q| q == v).unwrap() + 1) % p.len()];
                for s in [0.125f32, 0.5, 0.75, 0.9375] {
                    let q = v + (r - v) * s;
                    assert_eq!(count(Vec3::new(q.x, 1.0, q.y), Vec3::NEG_Y), 1, "edge point {q}");
                    on_edge += 1;
                }
            }
            // Anywhere inside the fan, and in a cloud around the vertex: exactly one
            for k in 0..4000 {
                let spread = if k % 2 == 0 { 2.0 } else { 1e-5 };
                let q = v + (DVec2::new(next(), next()) * spread).as_vec2();
                let (inside, distance) = reference(std::slice::from_ref(&outline), q.as_dvec2());
                if distance < 1e-5 && spread > 1.0 {
                    continue;
                }
                let expected = usize::from(inside);
                assert_eq!(count(Vec3::new(q.x, 1.0, q.y), Vec3::NEG_Y), expected, "point {q} (fan at {v})");
                rays += 1;
            }
        }
        // Every ray above hit exactly as many polygons as the outline says (one inside, none outside)
        eprintln!("FIGURE polygon_fan: rays={rays} vertex_rays={on_vertex} edge_rays={on_edge}, each hit exactly once");
    }

    #[test]
    fn holes_touching_the_outline_and_each_other_are_holes() {
        // A square whose hole shares a vertex with the outline, and two holes
        // sharing an edge: on every shared point and edge the parity still holds
        let loops = [
            lp(&[[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]),
            lp(&[[0.0, 0.0], [1.0, 0.5], [0.5, 1.0]]),
            lp(&[[2.0, 2.0], [3.0, 2.0], [3.0, 3.0], [2.0, 3.0]]),
            lp(&[[3.0, 2.0], [3.5, 2.5], [3.0, 3.0]]),
        ];
        let down = |x: f32, z: f32| hit(&loops, Vec3::new(x, 1.0, z), Vec3::NEG_Y).count;
        // Inside the holes: nothing; on the ring: a hit
        for (x, z) in [(0.5, 0.5), (2.5, 2.5), (3.2, 2.5), (0.01, 0.01)] {
            assert_eq!(down(x, z), 0, "({x}, {z})");
        }
        for (x, z) in [(1.0, 1.0), (3.7, 2.5), (2.5, 3.5), (0.01, 0.003), (0.003, 0.01), (1.5, 0.5)] {
            assert_eq!(down(x, z), 1, "({x}, {z})");
        }
        // On the edge both holes share (3, z): inside one of them, so a hole
        assert_eq!(down(3.0, 2.5), 0);
    }

    #[test]
    fn the_fit_places_the_loops_back_on_their_points() {
        // A pentagon with a triangular hole in a tilted plane, far from the origin
        let tilt = glam::DQuat::from_axis_angle(DVec3::new(0.4, 0.2, 0.9).normalize(), 0.9);
        let at = |x: f64, z: f64| DVec3::new(40.0, -3.0, 7.0) + tilt * DVec3::new(x, 0.0, z);
        let outer = vec![at(0.0, 0.0), at(2.0, 0.0), at(2.5, 1.5), at(1.0, 2.5), at(-0.5, 1.5)];
        let hole = vec![at(0.5, 0.5), at(1.0, 1.5), at(1.5, 0.5)];
        let fit = fit_plane(&[outer.clone(), hole.clone()]).unwrap();
        let m = fit.frame_from_object;
        // A rigid motion whose +y is the vertices' right-hand normal
        let (x, y, z) = (m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate());
        for (a, b, want) in [(x, x, 1.0), (y, y, 1.0), (z, z, 1.0), (x, y, 0.0), (y, z, 0.0), (x, z, 0.0)] {
            assert!((a.dot(b) - want).abs() < 1e-12);
        }
        assert!((x.cross(y) - z).length() < 1e-12);
        let newell = (outer[1] - outer[0]).cross(outer[2] - outer[0]);
        assert!(y.dot(newell) > 0.0 && (tilt * DVec3::Y).dot(y).abs() > 1.0 - 1e-12);
        // The stored f32 (x, z) go back onto the points
        let mut worst = 0.0f64;
        for (flat, points) in fit.loops.iter().zip([&outer, &hole]) {
            for (f, p) in flat.iter().zip(points.iter()) {
                let f32_flat = f.as_vec2().as_dvec2();
                worst = worst.max((m.transform_point3(DVec3::new(f32_flat.x, 0.0, f32_flat.y)) - *p).length());
            }
        }
        assert!(worst < 1e-6, "{worst}");
        // A point lifted off the plane is named; collinear loops have no area
        let mut lifted = hole.clone();
        lifted[1] += tilt * DVec3::Y * 0.01;
        match fit_plane(&[outer.clone(), lifted]) {
            Err(FitProblem::NotPlanar { loop_index: 1, vertex: 1, distance, .. }) => {
                assert!((distance - 0.01 * 7.0 / 8.0).abs() < 1e-9, "{distance}")
            }
            other => panic!("{other:?}"),
        }
        let line = vec![at(0.0, 0.0), at(1.0, 1.0), at(3.0, 3.0)];
        assert_eq!(fit_plane(&[outer.clone(), line]), Err(FitProblem::Degenerate { loop_index: 1 }));
        // A hole a millionth of the outline's size is small, not degenerate
        let speck = vec![at(1.0, 1.0), at(1.0 + 1e-6, 1.0), at(1.0, 1.0 + 1e-6)];
        assert!(fit_plane(&[outer, speck]).is_ok());
    }

    #[test]
    fn bounds_hold_the_vertices_flat_in_the_plane() {
        let s = shape(&[lp(&[[-1.0, 0.5], [2.0, -3.0], [0.25, 4.0]]), lp(&[[0.0, 0.0], [0.5, 0.0], [0.0, 0.5]])]);
        let b = s.bounds().unwrap();
        assert_eq!((b.min, b.max), (Vec3::new(-1.0, 0.0, -3.0), Vec3::new(2.0, 0.0, 4.0)));
        assert_eq!(s.params.x, 6.0);
        assert!(!s.is_closed());
    }
}
