//! The hyperboloid x^2 + z^2 - y^2 = k (`params.x`: k = 1 one sheet, k = -1
//! two sheets) clipped to |y| <= h (`params.y`), closed by caps at y = -h
//! and y = h unless `FLAG_OPEN`; inside is x^2 + z^2 - y^2 < k. Parts: 0 the
//! surface, 1 the cap at y = -h, 2 the cap at y = h.
//!
//! Twin: `shaders/shapes/hyperboloid.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "hyperboloid"
//! sheets = 1          # optional: 1 or 2
//! height = 1.0        # optional: half-height h (default 1 for one sheet, 2 for two)
//! open = false        # optional
//! ```
//!
//! The caps have radius sqrt(k + h^2) (validation makes h > 1 for two
//! sheets). Neither solid is convex: the one-sheet solid narrows at its
//! waist, and the two-sheet solid is the inside of two bowls. Along a ray
//! the inside of the surface is one span (a ray shallower than the
//! asymptotic cone x^2 + z^2 = y^2), or the two spans beyond the roots (a
//! steeper ray, inside at both ends), or the whole line (a steeper ray up
//! the throat of one sheet). Each span is cut by the span between the cap
//! planes, so a ray crosses at most four boundaries (cap, surface, surface,
//! cap) and, since the spans are disjoint and in order, the crossings
//! alternate by construction, even at the rims.

use glam::{Vec2, Vec3, Vec4};

use super::{cap_slab, insert_capped_span, insert_open_span, CapSlab, HitList, ShapeSurface, FLAG_OPEN};
use crate::math::{disk_uv, longitude, quadratic_roots, T_FAR};

/// Every crossing of the object-space ray `o + t d` with the hyperboloid:
/// the entering and leaving ends of each of its (at most two) spans inside
/// the solid, or for the open hyperboloid the surface roots between the cap
/// planes.
pub fn intersect_hyperboloid(o: Vec3, d: Vec3, params: Vec4, flags: u32) -> HitList {
    let k = params.x;
    let h = params.y;
    // Compute the surface quadratic x^2 + z^2 - y^2 - k (half-b form)
    let a = d.x * d.x + d.z * d.z - d.y * d.y;
    let half_b = o.x * d.x + o.z * d.z - o.y * d.y;
    let c = o.x * o.x + o.z * o.z - o.y * o.y - k;
    // Compute the discriminant by Lagrange's identity for the form
    // x^2 + z^2 - y^2: half_b^2 - a c = w_x^2 + w_z^2 - w_y^2 + k a with
    // w = o x d, which keeps its digits for distant rays where the textbook
    // form subtracts terms of size |o|^2 |d|^2
    let w = o.cross(d);
    let disc = w.x * w.x + w.z * w.z - w.y * w.y + k * a;
    // Find the (at most two) spans of t inside the surface (empty when in > out)
    let mut first_in = T_FAR;
    let mut first_out = -T_FAR;
    let mut second_in = T_FAR;
    let mut second_out = -T_FAR;
    if a > 0.0 {
        // A ray shallower than the asymptotic cone is inside between the roots
        if let Some((t0, t1)) = quadratic_roots(a, half_b, c, disc) {
            first_in = t0;
            first_out = t1;
        }
    } else if a < 0.0 {
        // A steeper ray is inside beyond the roots, or all along if it has none
        first_in = -T_FAR;
        first_out = T_FAR;
        if let Some((t0, t1)) = quadratic_roots(a, half_b, c, disc) {
            first_out = t0;
            second_in = t1;
            second_out = T_FAR;
        }
    } else if half_b != 0.0 {
        // A ray parallel to the asymptotic cone crosses the surface once,
        // where 2 half_b t + c changes sign
        let t_lin = -c / (2.0 * half_b);
        if half_b > 0.0 {
            first_in = -T_FAR;
            first_out = t_lin;
        } else {
            first_in = t_lin;
            first_out = T_FAR;
        }
    } else if c < 0.0 {
        // ... or none, staying inside (along an asymptote through the centre)
        first_in = -T_FAR;
        first_out = T_FAR;
    }
    // Find the span of t between the cap planes y = -h and y = h
    let CapSlab { t_in: cap_in, t_out: cap_out, part_in: cap_in_part, part_out: cap_out_part } =
        cap_slab(o.y, d.y, -h, h, 1, 2);
    // List the crossings, span by span
    let mut hits = HitList::new();
    if flags & FLAG_OPEN != 0 {
        insert_open_span(&mut hits, first_in, first_out, cap_in, cap_out);
        insert_open_span(&mut hits, second_in, second_out, cap_in, cap_out);
    } else {
        insert_capped_span(&mut hits, first_in, first_out, cap_in, cap_out, cap_in_part, cap_out_part);
        insert_capped_span(&mut hits, second_in, second_out, cap_in, cap_out, cap_in_part, cap_out_part);
    }
    hits
}

/// The surface coordinates of the hyperboloid at `p` on part `part`: on the
/// surface u the longitude about +y and v the height from 0 at `y = -h` to
/// 1 at `y = h`; on a cap its disk of radius `sqrt(k + h^2)` (see
/// `math::disk_uv`).
pub fn hyperboloid_uv(p: Vec3, part: u32, params: Vec4) -> Vec2 {
    let h = params.y;
    if part == 0 {
        return Vec2::new(longitude(p), (p.y + h) / (2.0 * h));
    }
    disk_uv(p, (params.x + h * h).sqrt())
}

/// The surface point and outward normal of a hit: a cap's point with its
/// height set exactly, or the surface point projected onto the surface with
/// the halved gradient (x, -y, z) of x^2 + z^2 - y^2 - k. One sheet projects
/// radially (the radius sqrt(k + y^2) has slope |y| / r < 1 in y); two sheets
/// project vertically (|y| = sqrt(x^2 + z^2 - k) has slope r / |y| < 1 in
/// the radius), each the well-conditioned direction: the other would turn
/// the error of y into a large one of the radius near the bowls' vertices.
pub fn hyperboloid_surface(p: Vec3, part: u32, params: Vec4) -> ShapeSurface {
    let k = params.x;
    let h = params.y;
    if part == 1 {
        return ShapeSurface { p: Vec3::new(p.x, -h, p.z), n: Vec3::NEG_Y };
    }
    if part == 2 {
        return ShapeSurface { p: Vec3::new(p.x, h, p.z), n: Vec3::Y };
    }
    // Project onto the surface in its well-conditioned direction
    let mut q = p;
    if k > 0.0 {
        let y = p.y.clamp(-h, h);
        let len = (p.x * p.x + p.z * p.z).sqrt();
        let scale = if len > 0.0 { (k + y * y).sqrt() / len } else { 1.0 };
        q = Vec3::new(p.x * scale, y, p.z * scale);
    } else {
        let y = ((p.x * p.x - k) + p.z * p.z).sqrt();
        q.y = if p.y >= 0.0 { y } else { -y };
    }
    ShapeSurface { p: q, n: Vec3::new(q.x, -q.y, q.z) }
}

/// The hyperboloid as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, Vec4};

    use super::{hyperboloid_surface, hyperboloid_uv, intersect_hyperboloid};
    use crate::error::SceneError;
    use crate::math::round_up;
    use crate::shapes::{revolution_bounds, Shape, ShapeArgs, ShapeDef, FLAG_OPEN, SHAPE_HYPERBOLOID};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "hyperboloid",
        keys: &["sheets", "height", "open"],
        parse,
        solid: true,
        bounds: |s| {
            // The widest section is at |y| = height, where x^2 + z^2 = k + height^2
            let (k, h) = (s.params.x, s.params.y.abs());
            let r2 = (k as f64 + h as f64 * h as f64).max(0.0);
            Some(revolution_bounds(round_up(r2.sqrt()), -h, h))
        },
        csg_intervals: |_| 2,
        intersect: |prim, _, o, d| intersect_hyperboloid(o, d, prim.params, prim.flags),
        surface: |prim, _, p, part| hyperboloid_surface(p, part, prim.params),
        shading_normal: None,
        uv: |prim, _, p, part| hyperboloid_uv(p, part, prim.params),
        wgsl_file: "shapes/hyperboloid.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/hyperboloid.wgsl"),
        wgsl_intersect: "intersect_hyperboloid(o, d, params, flags)",
        wgsl_surface: "hyperboloid_surface(p, part, params)",
        wgsl_shading_normal: None,
        wgsl_uv: "hyperboloid_uv(p, part, params)",
    };

    /// The hyperboloid x^2 + z^2 - y^2 = k (1: one sheet, -1: two), |y| <=
    /// `height`, without caps if `open`.
    pub fn shape(k: f32, height: f32, open: bool) -> Shape {
        Shape {
            kind: SHAPE_HYPERBOLOID,
            flags: FLAG_OPEN * u32::from(open),
            params: Vec4::new(k, height, 0.0, 0.0),
            data: Vec::new(),
        }
    }

    /// One or two `sheets`, clipped to |y| <= `height`.
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the record's type; the values were checked in f64")]
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let k = match a.integer("sheets")? {
            None => 1.0,
            Some((1, _)) => 1.0,
            Some((2, _)) => -1.0,
            Some((other, span)) => return a.err(span, format!("{}: sheets must be 1 or 2, not {other}", a.label)),
        };
        let default_height = if k > 0.0 { 1.0 } else { 2.0 };
        let height = a.positive("height", default_height)?;
        if k < 0.0 && height <= 1.0 {
            let at = a.span_of_any(&["height"]);
            return a
                .err(at, format!("{}: a two-sheet hyperboloid starts at |y| = 1, so height must exceed 1", a.label));
        }
        Ok((shape(k, height as f32, a.flag("open")?), DMat4::IDENTITY))
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::*;
    use crate::shapes::cylinder::capped_quadric_checks::{capped_quadric_tests, Cap, Figures, Subject};
    #[allow(unused_imports)]
    use crate::shapes::{hit_tag, HIT_ENTER, HIT_LEAVE, HIT_OPEN};
    use crate::shapes::{tag_kind, tag_part};
    use glam::DVec3;

    /// The hyperboloids tested: (k, h) for one sheet, tall and short, and
    /// two sheets, tall and barely past the vertices.
    const SHAPES: [(f32, f32); 4] = [(1.0, 1.0), (1.0, 0.4), (-1.0, 2.0), (-1.0, 1.2)];

    fn subject(k: f32, h: f32, open: bool) -> Subject {
        let flags = if open { FLAG_OPEN } else { 0 };
        let params = Vec4::new(k, h, 0.0, 0.0);
        let (kd, hd) = (k as f64, h as f64);
        let radius = (kd + hd * hd).sqrt();
        let caps = if open {
            vec![]
        } else {
            vec![Cap { y: -hd, radius, sign: -1.0, part: 1 }, Cap { y: hd, radius, sign: 1.0, part: 2 }]
        };
        Subject {
            name: format!("hyperboloid k={k} h={h} open={open}"),
            side: Box::new(move |p: DVec3| p.x * p.x + p.z * p.z - p.y * p.y - kd),
            keep: Box::new(move |p: DVec3| p.y.abs() <= hd),
            rims: vec![-hd, hd],
            caps,
            rim_circles: vec![(-hd, radius), (hd, radius)],
            apex: None,
            open,
            lo: DVec3::new(-radius, -hd, -radius),
            hi: DVec3::new(radius, hd, radius),
            intersect: Box::new(move |o, d| intersect_hyperboloid(o, d, params, flags)),
            surface: Box::new(move |p, part| hyperboloid_surface(p, part, params)),
        }
    }

    fn variants() -> impl Iterator<Item = (u32, Subject)> {
        let all = SHAPES.into_iter().flat_map(|(k, h)| [false, true].map(move |open| (k, h, open)));
        all.enumerate().map(|(i, (k, h, open))| (i as u32, subject(k, h, open)))
    }

    capped_quadric_tests!("hyperboloid", variants(), seeds = (701, 801, 901), rays = (20_000, 10_000));

    fn parts_and_kinds(h: &HitList) -> Vec<(u32, u32)> {
        (0..h.count as usize).map(|i| (tag_part(h.tag[i]), tag_kind(h.tag[i]))).collect()
    }

    #[test]
    fn four_crossings_cap_sheet_sheet_cap() {
        let (enter, leave) = (HIT_ENTER, HIT_LEAVE);
        // Two sheets, straight down at x = 0.5: the top bowl from its cap to
        // y = sqrt(1.25), then the bottom bowl from y = -sqrt(1.25) to its cap
        let two = Vec4::new(-1.0, 2.0, 0.0, 0.0);
        let h = intersect_hyperboloid(Vec3::new(0.5, 5.0, 0.0), -Vec3::Y, two, 0);
        assert_eq!(parts_and_kinds(&h), [(2, enter), (0, leave), (0, enter), (1, leave)], "{h:?}");
        let s = 1.25f32.sqrt();
        let expected = [3.0, 5.0 - s, 5.0 + s, 7.0];
        assert!((0..4).all(|i| (h.t[i] - expected[i]).abs() < 1e-5), "{h:?} vs {expected:?}");
        // One sheet, straight down at x = 1.2 (outside the waist of radius 1):
        // inside where 1.44 < 1 + y^2, near both caps
        let one = Vec4::new(1.0, 1.0, 0.0, 0.0);
        let h = intersect_hyperboloid(Vec3::new(1.2, 3.0, 0.0), -Vec3::Y, one, 0);
        assert_eq!(parts_and_kinds(&h), [(2, enter), (0, leave), (0, enter), (1, leave)], "{h:?}");
        let y = 0.44f32.sqrt();
        let expected = [2.0, 3.0 - y, 3.0 + y, 4.0];
        assert!((0..4).all(|i| (h.t[i] - expected[i]).abs() < 1e-5), "{h:?} vs {expected:?}");
        // The same rays on the open surfaces: the two sheet crossings only
        let h = intersect_hyperboloid(Vec3::new(0.5, 5.0, 0.0), -Vec3::Y, two, FLAG_OPEN);
        assert_eq!(parts_and_kinds(&h), [(0, HIT_OPEN), (0, HIT_OPEN)], "{h:?}");
        // Up the throat of one sheet: caps only
        let h = intersect_hyperboloid(Vec3::new(0.0, -3.0, 0.0), Vec3::Y, one, 0);
        assert_eq!(parts_and_kinds(&h), [(1, enter), (2, leave)], "{h:?}");
        assert_eq!(intersect_hyperboloid(Vec3::new(0.0, -3.0, 0.0), Vec3::Y, one, FLAG_OPEN).count, 0);
        // Along an asymptote through the centre (a = 0, half_b = 0): inside all along
        let h = intersect_hyperboloid(Vec3::new(-3.0, -3.0, 0.0), Vec3::new(1.0, 1.0, 0.0), one, 0);
        assert_eq!(parts_and_kinds(&h), [(1, enter), (2, leave)], "{h:?}");
        assert_eq!((h.t[0], h.t[1]), (2.0, 4.0));
        // Across between the sheets of two: nothing
        assert_eq!(intersect_hyperboloid(Vec3::new(-5.0, 0.5, 0.0), Vec3::X, two, 0).count, 0);
        // Across the waist of one sheet: through the surface twice
        let h = intersect_hyperboloid(Vec3::new(-5.0, 0.0, 0.0), Vec3::X, one, 0);
        assert_eq!(parts_and_kinds(&h), [(0, enter), (0, leave)], "{h:?}");
        assert_eq!((h.t[0], h.t[1]), (4.0, 6.0));
    }

    #[test]
    fn surface_snaps_caps_and_projects_well_conditioned() {
        let two = Vec4::new(-1.0, 2.0, 0.0, 0.0);
        let s = hyperboloid_surface(Vec3::new(0.3, 1.9999999, 0.1), 2, two);
        assert_eq!((s.p.y, s.n), (2.0, Vec3::Y));
        let s = hyperboloid_surface(Vec3::new(0.3, -2.0000002, 0.1), 1, two);
        assert_eq!((s.p.y, s.n), (-2.0, Vec3::NEG_Y));
        // Near the vertex of the lower bowl the projection moves y, not the radius
        let s = hyperboloid_surface(Vec3::new(1e-3, -1.0000003, 0.0), 0, two);
        assert!((s.p.x - 1e-3).abs() < 1e-9 && (s.p.y + 1.0000005).abs() < 1e-6, "{s:?}");
        // The lower bowl's solid lies below it, so out is up, towards the gap between the bowls
        assert!(s.n.normalize().dot(Vec3::Y) > 0.999, "{s:?}");
        // One sheet projects radially; the waist's normal is horizontal
        let s = hyperboloid_surface(Vec3::new(0.0, 0.0, -1.0000002), 0, Vec4::new(1.0, 1.0, 0.0, 0.0));
        assert_eq!((s.p, s.n), (Vec3::NEG_Z, Vec3::NEG_Z));
    }
}
