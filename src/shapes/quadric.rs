//! The general quadric f = A x^2 + B y^2 + C z^2 + D xy + E xz + F yz + G x +
//! H y + I z + J = 0, inside where f < 0, optionally (`FLAG_CLIPPED`)
//! intersected with a box. Shape data: `data[0] = (A, B, C, D)`,
//! `data[1] = (E, F, G, H)`, `data[2] = (I, J, 0, 0)`, and when clipped
//! `data[3].xyz` = box min, `data[4].xyz` = box max. Parts: 0 the quadric
//! surface, 1..=6 the box faces -x, +x, -y, +y, -z, +z.
//!
//! Twin: `shaders/shapes/quadric.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "quadric"
//! coefficients = [1, 1, 1, 0, 0, 0, 0, 0, 0, -1]  # A..J
//! clip_min = [-1, -1, -1]  # optional, with clip_max
//! clip_max = [1, 1, 1]
//! ```
//!
//! # Algorithm
//! Write f(p) = p.(M p) + L.p + J with the symmetric M = [[A, D/2, E/2],
//! [D/2, B, F/2], [E/2, F/2, C]] and L = (G, H, I). Along the ray,
//! f(o + t d) = a t^2 + 2 half_b t + c with a = d.(M d),
//! half_b = d.(M o + L/2) = grad f(o).d / 2 and c = f(o). From the sign of
//! `a` and the roots, the ray's inside of {f < 0} is one interval, the
//! complement of one (two intervals), everything or nothing; when clipped
//! each is intersected with the box's slab interval, and the ends of what
//! is left (t > 0) are the crossings: entering at a start, leaving at an
//! end, so the tags alternate by construction. Unclipped, the same code
//! runs with the box interval (-T_FAR, T_FAR), so every root with t > 0 is
//! reported, entering where f goes from positive to negative.
//!
//! Numerical safeguards, each explained where it is applied:
//! - `a` (and then `half_b`) below the rounding noise of its own terms is
//!   treated as zero: the ray runs along a degenerate (asymptotic) direction
//!   and the far root that noise would invent is dropped;
//! - the quadratic is re-centred on its vertex when that point is nearer the
//!   object-space origin (Haines et al., Ray Tracing Gems ch. 7, generalised),
//!   so that distant rays keep the digits of the discriminant;
//! - each root is polished by solving the quadratic once more re-centred on
//!   the root itself, when that point is nearer the object origin (so f is
//!   evaluated there from smaller terms);
//! - a tangent ray's double root is an entry and an exit at the same t (or,
//!   where f opens downward, an exit and an entry), so parity is kept;
//! - `quadric_surface` projects the hit point onto f = 0 by one Newton step,
//!   which removes the rounding of `o + t d` that scales with the origin;
//! - the slab test never divides by a zero (or nearly zero) direction
//!   component, and every "infinite" end is the finite T_FAR.

use glam::{Vec2, Vec3, Vec4};

use super::{hit_tag, HitList, ShapeSurface, FLAG_CLIPPED, HIT_ENTER, HIT_LEAVE};
use crate::math::{max_component, solve_quadratic, T_FAR};

/// Relative size below which `a` or `half_b` is rounding noise of its own
/// terms (their magnitudes summed): 2^-20, eight times the worst rounding of
/// the six products and their sums (about 2^-21.4 of the magnitude sum),
/// with room for the rounding of `d` itself by the object transform.
const QUADRIC_NOISE: f32 = 1.0 / 1_048_576.0;

/// `M p`: the quadratic form's symmetric matrix times `p`, so that
/// `p.(M p) = A x^2 + B y^2 + C z^2 + D xy + E xz + F yz`.
fn quadric_apply(c0: Vec4, c1: Vec4, p: Vec3) -> Vec3 {
    Vec3::new(
        c0.x * p.x + 0.5 * (c0.w * p.y + c1.x * p.z),
        c0.y * p.y + 0.5 * (c0.w * p.x + c1.y * p.z),
        c0.z * p.z + 0.5 * (c1.x * p.x + c1.y * p.y),
    )
}

/// The linear coefficients L = (G, H, I).
fn quadric_linear(c1: Vec4, c2: Vec4) -> Vec3 {
    Vec3::new(c1.z, c1.w, c2.x)
}

/// f(p) = p.(M p + L) + J.
fn quadric_value(c0: Vec4, c1: Vec4, c2: Vec4, p: Vec3) -> f32 {
    p.dot(quadric_apply(c0, c1, p) + quadric_linear(c1, c2)) + c2.y
}

/// Half the slope of f along `d` at `p`: grad f(p).d / 2 = d.(M p + L/2).
fn quadric_half_slope(c0: Vec4, c1: Vec4, c2: Vec4, p: Vec3, d: Vec3) -> f32 {
    d.dot(quadric_apply(c0, c1, p) + 0.5 * quadric_linear(c1, c2))
}

/// grad f(p) = (2A x + D y + E z + G, 2B y + D x + F z + H, 2C z + E x + F y + I).
fn quadric_gradient(c0: Vec4, c1: Vec4, c2: Vec4, p: Vec3) -> Vec3 {
    Vec3::new(
        2.0 * c0.x * p.x + c0.w * p.y + c1.x * p.z + c1.z,
        2.0 * c0.y * p.y + c0.w * p.x + c1.y * p.z + c1.w,
        2.0 * c0.z * p.z + c1.x * p.x + c1.y * p.y + c2.x,
    )
}

/// The root `t` of `a t^2 + 2 half_b t + c` along `o + t d`, polished: the
/// quadratic is solved again re-centred on `p = o + t d`, and its root
/// nearest `p` (the small root by Vieta, stable) is taken. `a = 0` polishes
/// a linear root. The rounding of f grows with the size of its terms, so
/// this only gains digits where `p` is nearer the object origin than the
/// point the quadratic was solved at (magnitude `base_mag`); elsewhere, such
/// as the far root of a ray along an asymptote, `t` is kept. Where rounding
/// leaves no real root near `t` (a grazing ray), the vertex of the parabola
/// is the best estimate. Measured on the seeded rays of the tests: against
/// no polish it cuts the largest t error of cones, saddles and hyperboloids
/// seen from 300 to 3000 units by 2 to 20 times and changes nothing else.
// The arguments mirror the WGSL twin, which has no structs of coefficients
#[allow(clippy::too_many_arguments)]
fn quadric_polish_root(c0: Vec4, c1: Vec4, c2: Vec4, o: Vec3, d: Vec3, a: f32, t: f32, base_mag: f32) -> f32 {
    let p = o + t * d;
    if max_component(p.abs()) >= base_mag {
        return t;
    }
    let half_b = quadric_half_slope(c0, c1, c2, p, d);
    let c = quadric_value(c0, c1, c2, p);
    let disc = half_b * half_b - a * c;
    if disc < 0.0 {
        // disc < 0 needs a c > half_b^2 >= 0, so a != 0 here
        return t - half_b / a;
    }
    let sign = if half_b >= 0.0 { 1.0 } else { -1.0 };
    let q = -(half_b + sign * disc.sqrt());
    if q == 0.0 {
        return t;
    }
    t + c / q
}

/// Reports the ends of the inside-interval `inside` (start, end) of the
/// quadric clipped to the box interval `[box_near, box_far]` whose bounds
/// lie on faces `part_near`, `part_far`: entering at the start, leaving at
/// the end. An empty interval has start > end; "infinite" ends are
/// +-T_FAR and are not crossings.
fn quadric_report_interval(
    hits: &mut HitList,
    inside: Vec2,
    box_near: f32,
    part_near: u32,
    box_far: f32,
    part_far: u32,
) {
    // Take the later start and the earlier end, and whose surface each is on
    let mut start = inside.x;
    let mut part_start = 0;
    if box_near > inside.x {
        start = box_near;
        part_start = part_near;
    }
    let mut end = inside.y;
    let mut part_end = 0;
    if box_far < inside.y {
        end = box_far;
        part_end = part_far;
    }
    // Report what is left, in order (insert keeps equal t in insertion order)
    if start <= end {
        if start > -T_FAR && start < T_FAR {
            hits.insert(start, hit_tag(part_start, HIT_ENTER));
        }
        if end < T_FAR {
            hits.insert(end, hit_tag(part_end, HIT_LEAVE));
        }
    }
}

/// Every crossing of the object-space ray `o + t d` with the shape: the
/// quadric's roots, or, when clipped, the ends of its inside-intervals
/// within the box (see the module doc).
pub fn intersect_quadric(o: Vec3, d: Vec3, data: &[Vec4], flags: u32) -> HitList {
    let (c0, c1, c2) = (data[0], data[1], data[2]);
    // Compute the ray's quadratic a t^2 + 2 half_b t + c, and the magnitude
    // of the terms of a and half_b (their rounding noise scale)
    let a = d.dot(quadric_apply(c0, c1, d));
    let a_mag = d.abs().dot(quadric_apply(c0.abs(), c1.abs(), d.abs()));
    let half_b = quadric_half_slope(c0, c1, c2, o, d);
    let half_b_mag = d.abs().dot(quadric_apply(c0.abs(), c1.abs(), o.abs()) + 0.5 * quadric_linear(c1, c2).abs());
    let c = quadric_value(c0, c1, c2, o);
    // Find the ray's inside-intervals of {f < 0} (an empty one has start > end)
    let mut inside0 = Vec2::new(T_FAR, -T_FAR);
    let mut inside1 = Vec2::new(T_FAR, -T_FAR);
    // Solve the quadratic unless a is rounding noise of its terms or so
    // small that the vertex -half_b / a lies beyond T_FAR
    if a.abs() > QUADRIC_NOISE * a_mag && a.abs() > half_b.abs() * (1.0 / T_FAR) {
        // Re-centre on the parabola's vertex when it is nearer the object
        // origin than o: f there is a sum of smaller terms, so a distant
        // ray's discriminant keeps its digits (Ray Tracing Gems ch. 7, where
        // for the unit sphere this is exactly the closest-approach form)
        let t_vertex = -half_b / a;
        let p_vertex = o + t_vertex * d;
        let mut t_base = 0.0;
        let mut o_base = o;
        if max_component(p_vertex.abs()) < max_component(o.abs()) {
            t_base = t_vertex;
            o_base = p_vertex;
        }
        let half_b_base = quadric_half_slope(c0, c1, c2, o_base, d);
        let c_base = quadric_value(c0, c1, c2, o_base);
        if let Some((s0, s1)) = solve_quadratic(a, half_b_base, c_base) {
            // Polish each root where it lies, then keep them ordered and finite
            let r0 = quadric_polish_root(c0, c1, c2, o, d, a, t_base + s0, max_component(o_base.abs()));
            let r1 = quadric_polish_root(c0, c1, c2, o, d, a, t_base + s1, max_component(o_base.abs()));
            let t0 = r0.min(r1).clamp(-T_FAR, T_FAR);
            let t1 = r0.max(r1).clamp(-T_FAR, T_FAR);
            // Inside between the roots when f opens upward, outside them otherwise
            if a > 0.0 {
                inside0 = Vec2::new(t0, t1);
            } else {
                inside0 = Vec2::new(-T_FAR, t0);
                inside1 = Vec2::new(t1, T_FAR);
            }
        } else if a < 0.0 {
            inside0 = Vec2::new(-T_FAR, T_FAR);
        }
    } else if half_b.abs() > QUADRIC_NOISE * half_b_mag {
        // Degenerate direction, f linear along the ray: one root, inside on
        // the side where f decreases
        let r = quadric_polish_root(c0, c1, c2, o, d, 0.0, -c / (2.0 * half_b), max_component(o.abs()))
            .clamp(-T_FAR, T_FAR);
        if half_b < 0.0 {
            inside0 = Vec2::new(r, T_FAR);
        } else {
            inside0 = Vec2::new(-T_FAR, r);
        }
    } else if c < 0.0 {
        // f constant along the ray: inside everywhere or nowhere
        inside0 = Vec2::new(-T_FAR, T_FAR);
    }
    // Clip to the box by the slab method, naming the face of each bound;
    // a direction component too small to divide by (|d| T_FAR below the
    // distance to the slab) means the ray is parallel to that slab
    let mut box_near = -T_FAR;
    let mut box_far = T_FAR;
    let mut part_near = 0;
    let mut part_far = 0;
    if flags & FLAG_CLIPPED != 0 {
        let lo = data[3].truncate();
        let hi = data[4].truncate();
        for axis in 0..3 {
            let gap = (lo[axis] - o[axis]).abs().max((hi[axis] - o[axis]).abs());
            if d[axis].abs() <= gap * (1.0 / T_FAR) {
                if o[axis] < lo[axis] || o[axis] > hi[axis] {
                    box_near = T_FAR;
                    box_far = -T_FAR;
                }
            } else {
                let t_lo = (lo[axis] - o[axis]) / d[axis];
                let t_hi = (hi[axis] - o[axis]) / d[axis];
                #[expect(clippy::cast_possible_truncation, reason = "axis < 3")]
                let face_lo = 2 * axis as u32 + 1;
                let mut t_in = t_lo;
                let mut t_out = t_hi;
                let mut face_in = face_lo;
                let mut face_out = face_lo + 1;
                if d[axis] < 0.0 {
                    t_in = t_hi;
                    t_out = t_lo;
                    face_in = face_lo + 1;
                    face_out = face_lo;
                }
                if t_in > box_near {
                    box_near = t_in;
                    part_near = face_in;
                }
                if t_out < box_far {
                    box_far = t_out;
                    part_far = face_out;
                }
            }
        }
    }
    // Report the ends of each inside-interval within the box
    let mut hits = HitList::new();
    quadric_report_interval(&mut hits, inside0, box_near, part_near, box_far, part_far);
    quadric_report_interval(&mut hits, inside1, box_near, part_near, box_far, part_far);
    hits
}

/// The surface point and outward normal of a hit: on the quadric (part 0)
/// the point moved by one Newton step onto f = 0 and the gradient of f
/// there, which points out of {f < 0}; on a box face (parts 1..=6, clipped
/// quadrics only) the face normal, with the point's face coordinate set
/// exactly to the face.
pub fn quadric_surface(p: Vec3, part: u32, data: &[Vec4]) -> ShapeSurface {
    let (c0, c1, c2) = (data[0], data[1], data[2]);
    if part == 0 {
        // Project onto f = 0 by one Newton step along the gradient: o + t d
        // carries rounding of the size of the ray origin, the projected point
        // only of its own size (on the tests' rays from 3 to 3000 units away,
        // the largest distance to the surface falls 4 to 3000 times), which
        // keeps the secondary-ray offset, scaled by |p|, above the error. At
        // a singular point (a cone's apex) the gradient vanishes: no step.
        let g = quadric_gradient(c0, c1, c2, p);
        let gg = g.dot(g);
        let mut on_surface = p;
        if gg > 0.0 {
            on_surface = p - (quadric_value(c0, c1, c2, p) / gg) * g;
        }
        // Where the normal is undefined (exactly at a singular point), any
        // direction beats the NaN that normalising zero would give
        let mut n = quadric_gradient(c0, c1, c2, on_surface);
        if n.dot(n) == 0.0 {
            n = Vec3::Y;
        }
        return ShapeSurface { p: on_surface, n };
    }
    // Snap the point onto its box face
    let axis = ((part - 1) / 2) as usize;
    let mut on_face = p;
    let mut n = Vec3::ZERO;
    if (part - 1) % 2 == 0 {
        on_face[axis] = data[3][axis];
        n[axis] = -1.0;
    } else {
        on_face[axis] = data[4][axis];
        n[axis] = 1.0;
    }
    ShapeSurface { p: on_face, n }
}

/// The quadric as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, Vec3, Vec4};

    use super::{intersect_quadric, quadric_surface};
    use crate::error::SceneError;
    use crate::math::{spherical_uv, Aabb};
    use crate::shapes::{data_of, Shape, ShapeArgs, ShapeDef, FLAG_CLIPPED, SHAPE_QUADRIC};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "quadric",
        keys: &["coefficients", "clip_min", "clip_max"],
        parse,
        solid: true,
        // An unclipped quadric is unbounded; a clipped one lies in its clip box
        bounds: |s| (s.flags & FLAG_CLIPPED != 0).then(|| Aabb::new(s.data[3].truncate(), s.data[4].truncate())),
        csg_intervals: |_| 2,
        intersect: |prim, data, o, d| intersect_quadric(o, d, data_of(prim, data), prim.flags),
        surface: |prim, data, p, part| quadric_surface(p, part, data_of(prim, data)),
        shading_normal: None,
        uv: |_, _, p, _| spherical_uv(p),
        wgsl_file: "shapes/quadric.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/quadric.wgsl"),
        wgsl_intersect: "intersect_quadric(o, d, data_offset, flags)",
        wgsl_surface: "quadric_surface(p, part, data_offset)",
        wgsl_shading_normal: None,
        wgsl_uv: "spherical_uv(p)",
    };

    /// The quadric with coefficients A..J, inside where f < 0, clipped to
    /// the box `clip` (min, max) if given.
    pub fn shape(coefficients: [f32; 10], clip: Option<(Vec3, Vec3)>) -> Shape {
        let c = coefficients;
        let mut data =
            vec![Vec4::new(c[0], c[1], c[2], c[3]), Vec4::new(c[4], c[5], c[6], c[7]), Vec4::new(c[8], c[9], 0.0, 0.0)];
        if let Some((lo, hi)) = clip {
            data.push(lo.extend(0.0));
            data.push(hi.extend(0.0));
        }
        let flags = if clip.is_some() { FLAG_CLIPPED } else { 0 };
        Shape { kind: SHAPE_QUADRIC, flags, params: Vec4::ZERO, data }
    }

    /// Its ten `coefficients`, optionally clipped to `clip_min`..`clip_max`.
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the record's type; the values were checked in f64")]
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let label = a.label;
        let Some((c, span)) = a.numbers::<10>("coefficients")? else {
            return a.err(a.span.clone(), format!("{label}: a quadric needs `coefficients` (A..J)"));
        };
        let coefficients = c.map(|x| x as f32);
        if c.iter().any(|x| !x.is_finite()) || coefficients[..9].iter().all(|&x| x == 0.0) {
            return a.err(span, format!("{label}: quadric coefficients must be finite and not all of A..I zero"));
        }
        let clip = match (a.span_of("clip_min"), a.span_of("clip_max")) {
            (None, None) => None,
            (Some(_), Some(hi)) => {
                let (l, h) = (a.point("clip_min", glam::DVec3::ZERO)?, a.point("clip_max", glam::DVec3::ZERO)?);
                if (h - l).min_element() <= 0.0 {
                    return a.err(hi, format!("{label}: every component of clip_max must exceed clip_min"));
                }
                Some((l.as_vec3(), h.as_vec3()))
            }
            (Some(s), None) | (None, Some(s)) => {
                return a.err(s, format!("{label}: clip_min and clip_max go together"));
            }
        };
        Ok((shape(coefficients, clip), DMat4::IDENTITY))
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
    use glam::{DMat3, DMat4, DQuat, DVec3};

    /// A test quadric: its coefficients A..J and optional clip box.
    struct Case {
        name: &'static str,
        k: [f32; 10],
        clip: Option<([f32; 3], [f32; 3])>,
        /// Whether the solid is bounded (so a ray from outside crosses it an
        /// even number of times).
        bounded: bool,
    }

    const BOX1: Option<([f32; 3], [f32; 3])> = Some(([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]));

    fn cases() -> Vec<Case> {
        let case = |name, k, clip, bounded| Case { name, k, clip, bounded };
        vec![
            case("sphere", [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0], None, true),
            case(
                "sphere-clipped",
                [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0],
                Some(([-2.0, -0.5, -2.0], [0.6, 2.0, 2.0])),
                true,
            ),
            // Positive definite (diagonally dominant) with every cross and linear term
            case("ellipsoid", [1.0, 2.0, 0.5, 0.6, -0.4, 0.3, 0.2, -0.3, 0.1, -1.0], None, true),
            case("cylinder", [1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0], None, false),
            case(
                "cylinder-clipped",
                [1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0],
                Some(([-2.0, -1.0, -0.5], [2.0, 1.0, 2.0])),
                true,
            ),
            case("cone", [1.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], None, false),
            case("cone-clipped", [1.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], BOX1, true),
            case("saddle", [1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0], None, false),
            case("saddle-clipped", [1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0], BOX1, true),
            case("hyperboloid2", [1.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25], None, false),
            case("paraboloid", [1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0], None, false),
            case("plane", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 1.0, -0.2, -0.1], None, false),
            case("plane-clipped", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 1.0, -0.2, -0.1], BOX1, true),
        ]
    }

    fn data_of(case: &Case) -> (Vec<Vec4>, u32) {
        let k = case.k;
        let mut v =
            vec![Vec4::new(k[0], k[1], k[2], k[3]), Vec4::new(k[4], k[5], k[6], k[7]), Vec4::new(k[8], k[9], 0.0, 0.0)];
        let mut flags = 0;
        if let Some((lo, hi)) = case.clip {
            v.push(Vec3::from(lo).extend(0.0));
            v.push(Vec3::from(hi).extend(0.0));
            flags = FLAG_CLIPPED;
        }
        (v, flags)
    }

    /// f in f64, written out term by term from the definition.
    fn f64_value(k: &[f32; 10], p: DVec3) -> f64 {
        let k = k.map(|x| x as f64);
        let (x, y, z) = (p.x, p.y, p.z);
        k[0] * x * x
            + k[1] * y * y
            + k[2] * z * z
            + k[3] * x * y
            + k[4] * x * z
            + k[5] * y * z
            + k[6] * x
            + k[7] * y
            + k[8] * z
            + k[9]
    }

    /// grad f by central differences (exact for a quadratic up to rounding).
    fn f64_gradient(k: &[f32; 10], p: DVec3) -> DVec3 {
        let h = 1e-3;
        let g = |e: DVec3| (f64_value(k, p + h * e) - f64_value(k, p - h * e)) / (2.0 * h);
        DVec3::new(g(DVec3::X), g(DVec3::Y), g(DVec3::Z))
    }

    fn inside_f64(case: &Case, p: DVec3) -> bool {
        let in_box = match case.clip {
            None => true,
            Some((lo, hi)) => p.cmpge(Vec3::from(lo).as_dvec3()).all() && p.cmple(Vec3::from(hi).as_dvec3()).all(),
        };
        in_box && f64_value(&case.k, p) < 0.0
    }

    /// One reference crossing: t, part and kind.
    type Crossing = (f64, u32, u32);

    /// The crossings of `o + t d` with the case's solid in f64, found
    /// independently of the algorithm under test: candidate t are the roots
    /// of f along the ray (its quadratic recovered by sampling f at t = -1,
    /// 0, 1) and the box planes; a candidate is a crossing where point
    /// membership of the midpoints on either side differs. `None` for rays
    /// too near tangency, an edge or the origin to call (see the margins).
    fn reference(case: &Case, o: DVec3, d: DVec3) -> Option<Vec<Crossing>> {
        let (f0, fp, fm) = (f64_value(&case.k, o), f64_value(&case.k, o + d), f64_value(&case.k, o - d));
        let (a, b, c) = ((fp + fm) / 2.0 - f0, (fp - fm) / 2.0, f0);
        let scale = f0.abs() + fp.abs() + fm.abs();
        // Candidates: roots of the quadric along the ray
        let mut cand: Vec<(f64, u32)> = Vec::new();
        if a.abs() > 1e-9 * scale {
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                let s = disc.sqrt();
                cand.push(((-b - s) / (2.0 * a), 0));
                cand.push(((-b + s) / (2.0 * a), 0));
            }
        } else if b.abs() > 1e-9 * scale {
            cand.push((-c / b, 0));
        }
        // Skip quadric crossings within ~0.6 degrees of grazing
        for &(t, _) in &cand {
            let g = f64_gradient(&case.k, o + t * d);
            if t > 0.0 && g.dot(d).abs() < 1e-2 * g.length() * d.length() {
                return None;
            }
        }
        // Candidates: the box planes
        if let Some((lo, hi)) = case.clip {
            for axis in 0..3 {
                if d[axis] != 0.0 {
                    cand.push(((lo[axis] as f64 - o[axis]) / d[axis], 2 * axis as u32 + 1));
                    cand.push(((hi[axis] as f64 - o[axis]) / d[axis], 2 * axis as u32 + 2));
                }
            }
        }
        cand.retain(|&(t, _)| t > -1e-3);
        cand.sort_by(|x, y| x.0.total_cmp(&y.0));
        // Skip rays with candidates too near each other or the origin
        let mut prev = 0.0;
        for &(t, _) in &cand {
            if (t - prev).abs() < 1e-3 * (1.0 + t.abs()) {
                return None;
            }
            prev = t;
        }
        // Classify by point membership between candidates
        let mut out = Vec::new();
        let mut was_inside = inside_f64(case, o + 0.5 * cand.first().map_or(1.0, |c| c.0) * d);
        for (i, &(t, part)) in cand.iter().enumerate() {
            let next = cand.get(i + 1).map_or(2.0 * t + 1.0, |c| c.0);
            let now_inside = inside_f64(case, o + 0.5 * (t + next) * d);
            if now_inside != was_inside {
                out.push((t, part, if now_inside { HIT_ENTER } else { HIT_LEAVE }));
            }
            was_inside = now_inside;
        }
        Some(out)
    }

    /// The f64 outward normal of a reference crossing.
    fn reference_normal(case: &Case, p: DVec3, part: u32) -> DVec3 {
        if part == 0 {
            return f64_gradient(&case.k, p);
        }
        let mut n = DVec3::ZERO;
        n[((part - 1) / 2) as usize] = if part % 2 == 1 { -1.0 } else { 1.0 };
        n
    }

    fn angle(a: DVec3, b: DVec3) -> f64 {
        a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos()
    }

    /// Seeded numbers in [-1, 1).
    fn rng(seed: u32) -> impl FnMut() -> f64 {
        let mut rng = crate::testing::Rng(seed);
        move || rng.signed_f64()
    }

    /// A seeded ray: origin near or in the shape, aimed at a point near it,
    /// with a direction of random length (t is not a distance).
    fn random_ray(next: &mut impl FnMut() -> f64, i: usize) -> (Vec3, Vec3) {
        let reach = if i % 2 == 0 { 4.0 } else { 1.2 };
        let o = DVec3::new(next(), next(), next()) * reach;
        let target = DVec3::new(next(), next(), next()) * 1.3;
        let d = (target - o).normalize_or(DVec3::X) * (1.25 + 0.75 * next());
        (o.as_vec3(), d.as_vec3())
    }

    /// The list's kinds alternate (never two entries in a row, never two
    /// leaves in a row).
    fn alternates(h: &HitList) -> bool {
        (1..h.count as usize).all(|i| tag_kind(h.tag[i]) != tag_kind(h.tag[i - 1]))
    }

    #[test]
    fn matches_f64_on_seeded_random_rays() {
        let (mut worst_t, mut worst_n, mut total) = (0.0f64, 0.0f64, 0usize);
        for (ci, case) in cases().iter().enumerate() {
            let (data, flags) = data_of(case);
            let mut next = rng(1 + ci as u32);
            let (mut case_t, mut case_n, mut rays, mut skipped, mut crossings) = (0.0f64, 0.0f64, 0, 0, 0);
            for i in 0..20_000 {
                let (o, d) = random_ray(&mut next, i);
                // The reference takes the f32 ray exactly
                let Some(r) = reference(case, o.as_dvec3(), d.as_dvec3()) else {
                    skipped += 1;
                    continue;
                };
                let h = intersect_quadric(o, d, &data, flags);
                let got: Vec<_> = (0..h.count as usize).map(|j| (h.t[j], h.tag[j])).collect();
                assert_eq!(h.count as usize, r.len(), "{}: o {o} d {d}: got {got:?}, reference {r:?}", case.name);
                for (j, &(rt, rpart, rkind)) in r.iter().enumerate() {
                    let (t, tag) = got[j];
                    assert_eq!(
                        (tag_part(tag), tag_kind(tag)),
                        (rpart, rkind),
                        "{}: o {o} d {d}: {got:?} vs {r:?}",
                        case.name
                    );
                    // Relative to the magnitude of the terms of the hit point o + t d
                    // (t alone would make every hit near the origin look inexact)
                    let t_err = (t as f64 - rt).abs() / (rt + (o.length() / d.length()) as f64);
                    assert!(t_err < 2e-5, "{}: o {o} d {d}: t {t} vs {rt}", case.name);
                    let s = quadric_surface(o + t * d, tag_part(tag), &data);
                    let n_err = angle(s.n.as_dvec3(), reference_normal(case, o.as_dvec3() + rt * d.as_dvec3(), rpart));
                    assert!(n_err < 2e-4, "{}: o {o} d {d}: normal {} off by {n_err}", case.name, s.n);
                    case_t = case_t.max(t_err);
                    case_n = case_n.max(n_err);
                    crossings += 1;
                }
                rays += 1;
            }
            assert!(crossings > 5_000 && skipped < 1_000, "{}: {crossings} crossings, {skipped} skipped", case.name);
            eprintln!(
                "FIGURE quadric/{}: max_t_rel_err={:e} max_normal_err={:e} rays={} skipped={}",
                case.name, case_t, case_n, rays, skipped
            );
            worst_t = worst_t.max(case_t);
            worst_n = worst_n.max(case_n);
            total += rays;
        }
        eprintln!("FIGURE quadric: max_t_rel_err={:e} max_normal_err={:e} rays={}", worst_t, worst_n, total);
    }

    #[test]
    fn tags_alternate_and_start_by_the_origin_side() {
        for (ci, case) in cases().iter().enumerate() {
            let (data, flags) = data_of(case);
            let mut next = rng(100 + ci as u32);
            let (mut from_inside, mut from_outside) = (0, 0);
            for i in 0..20_000 {
                let (o, d) = random_ray(&mut next, i);
                let h = intersect_quadric(o, d, &data, flags);
                // Alternation holds for every ray, tangent and edge ones included
                assert!(alternates(&h), "{}: o {o} d {d}: {h:?}", case.name);
                if h.count == 0 {
                    continue;
                }
                // Which side the origin is on is clear away from the surface
                let od = o.as_dvec3();
                let g = f64_gradient(&case.k, od).length();
                let margin = f64_value(&case.k, od).abs() / g.max(1e-9);
                let near_box = case.clip.is_some_and(|(lo, hi)| {
                    (0..3).any(|k| (od[k] - lo[k] as f64).abs() < 1e-4 || (od[k] - hi[k] as f64).abs() < 1e-4)
                });
                if margin < 1e-4 || near_box {
                    continue;
                }
                let first = tag_kind(h.tag[0]);
                if inside_f64(case, od) {
                    assert_eq!(first, HIT_LEAVE, "{}: from inside o {o} d {d}: {h:?}", case.name);
                    from_inside += 1;
                } else {
                    assert_eq!(first, HIT_ENTER, "{}: from outside o {o} d {d}: {h:?}", case.name);
                    if case.bounded {
                        assert_eq!(h.count % 2, 0, "{}: o {o} d {d}: {h:?}", case.name);
                    }
                    from_outside += 1;
                }
            }
            assert!(from_inside > 100 && from_outside > 1000, "{}: {from_inside} {from_outside}", case.name);
        }
    }

    #[test]
    fn rays_along_degenerate_directions_alternate() {
        // Axis-aligned and diagonal rays, through and beside the shapes: many
        // run exactly along a ruling or an asymptote (a = 0, half_b = 0)
        let dirs = [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::Y, Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 1.0)];
        for case in cases() {
            let (data, flags) = data_of(&case);
            for d in dirs {
                for x in -4..=4 {
                    for y in -4..=4 {
                        let o = Vec3::new(x as f32 * 0.5, y as f32 * 0.5, 0.25) - 3.0 * d;
                        let h = intersect_quadric(o, d, &data, flags);
                        assert!(alternates(&h), "{}: o {o} d {d}: {h:?}", case.name);
                        assert!((0..h.count as usize).all(|j| h.t[j].is_finite() && h.t[j] < T_FAR));
                    }
                }
            }
        }
    }

    #[test]
    fn normals_survive_non_uniform_scale_and_rotation() {
        // world_from_object: non-uniform scale, then a rotation, then a move
        let world_from_object = DMat4::from_translation(DVec3::new(0.5, -1.0, 2.0))
            * DMat4::from_quat(DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7))
            * DMat4::from_scale(DVec3::new(2.0, 0.5, 1.3));
        let object_from_world = world_from_object.inverse();
        let normal_from_object = DMat3::from_mat4(object_from_world).transpose();
        let (m, nm) = (object_from_world.as_mat4(), normal_from_object.as_mat3());
        let (mut worst, mut checked) = (0.0f64, 0);
        for name in ["ellipsoid", "cylinder-clipped", "saddle-clipped", "cone"] {
            let case = cases().into_iter().find(|c| c.name == name).unwrap();
            let (data, flags) = data_of(&case);
            let mut next = rng(200);
            for _ in 0..5_000 {
                let ow = DVec3::new(next(), next(), next()) * 6.0;
                let target = world_from_object.transform_point3(DVec3::new(next(), next(), next()));
                let dw = (target - ow).normalize();
                // Move the ray into object space like the renderer
                let o = m.transform_point3(ow.as_vec3());
                let d = m.transform_vector3(dw.as_vec3());
                let h = intersect_quadric(o, d, &data, flags);
                let Some(r) =
                    reference(&case, object_from_world.transform_point3(ow), object_from_world.transform_vector3(dw))
                else {
                    continue;
                };
                if h.count == 0 || r.is_empty() || (h.t[0] as f64 - r[0].0).abs() > 1e-4 * r[0].0 {
                    continue;
                }
                // Normal by the inverse transpose, against the world implicit
                // function's gradient (or the moved box face's normal)
                let s = quadric_surface(o + h.t[0] * d, tag_part(h.tag[0]), &data);
                let n = (nm * s.n).as_dvec3();
                let xw = ow + r[0].0 * dw;
                let expected = if r[0].1 == 0 {
                    let g = |x: DVec3| f64_value(&case.k, object_from_world.transform_point3(x));
                    let e = 1e-5;
                    DVec3::new(
                        g(xw + e * DVec3::X) - g(xw - e * DVec3::X),
                        g(xw + e * DVec3::Y) - g(xw - e * DVec3::Y),
                        g(xw + e * DVec3::Z) - g(xw - e * DVec3::Z),
                    )
                } else {
                    normal_from_object * reference_normal(&case, DVec3::ZERO, r[0].1)
                };
                let err = angle(n, expected);
                assert!(err < 1e-3, "{name}: ray {ow} {dw}: normal {n} vs {expected} ({err} rad)");
                worst = worst.max(err);
                checked += 1;
            }
        }
        assert!(checked > 5_000, "{checked}");
        eprintln!("FIGURE quadric/transformed: max_normal_err={worst:e} rays={checked}");
    }

    #[test]
    fn sphere_coefficients_give_the_unit_sphere() {
        let case = &cases()[0];
        let (data, flags) = data_of(case);
        let h = intersect_quadric(Vec3::new(-3.0, 0.0, 0.0), Vec3::X, &data, flags);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 2.0, 4.0));
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(0, HIT_ENTER), hit_tag(0, HIT_LEAVE)));
        // From inside only the leaving crossing is ahead; behind, nothing
        let h = intersect_quadric(Vec3::ZERO, Vec3::X, &data, flags);
        assert_eq!((h.count, h.t[0], h.tag[0]), (1, 1.0, hit_tag(0, HIT_LEAVE)));
        assert_eq!(intersect_quadric(Vec3::new(3.0, 0.0, 0.0), Vec3::X, &data, flags).count, 0);
        let s = quadric_surface(Vec3::new(0.0, 1.0, 0.0), 0, &data);
        assert_eq!((s.p, s.n), (Vec3::Y, 2.0 * Vec3::Y));
    }

    #[test]
    fn tangent_rays_touch_once_or_not_at_all() {
        let sphere = data_of(&cases()[0]).0;
        // Exactly tangent at (0, 1, 0): the double root, entering and leaving
        let h = intersect_quadric(Vec3::new(-3.0, 1.0, 0.0), Vec3::X, &sphere, 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 3.0, 3.0));
        assert_eq!((tag_kind(h.tag[0]), tag_kind(h.tag[1])), (HIT_ENTER, HIT_LEAVE));
        // A hair outside misses, a hair inside crosses twice around t = 3
        assert_eq!(intersect_quadric(Vec3::new(-3.0, 1.0 + 1e-4, 0.0), Vec3::X, &sphere, 0).count, 0);
        let h = intersect_quadric(Vec3::new(-3.0, 1.0 - 1e-4, 0.0), Vec3::X, &sphere, 0);
        let half_chord = (1.0f64 - (1.0 - 1e-4f32 as f64).powi(2)).sqrt();
        assert_eq!(h.count, 2);
        assert!((h.t[0] as f64 - (3.0 - half_chord)).abs() < 1e-4 && (h.t[1] as f64 - (3.0 + half_chord)).abs() < 1e-4);
        // Opening downward (a < 0): the one-sheet hyperboloid x^2 + y^2 - z^2
        // = 1 touched by the line x = 1, y = 0 along z from inside: leave and
        // re-enter at the touching point
        let hyperboloid =
            [Vec4::new(1.0, 1.0, -1.0, 0.0), Vec4::new(0.0, 0.0, 0.0, 0.0), Vec4::new(0.0, -1.0, 0.0, 0.0)];
        let h = intersect_quadric(Vec3::new(1.0, 0.0, -3.0), Vec3::Z, &hyperboloid, 0);
        assert!(alternates(&h) && (h.count == 0 || tag_kind(h.tag[0]) == HIT_LEAVE), "{h:?}");
        assert!((0..h.count as usize).all(|j| (h.t[j] - 3.0).abs() < 1e-3), "{h:?}");
    }

    #[test]
    fn clipping_cuts_the_infinite_cylinder_to_the_box() {
        let unclipped = data_of(&cases()[3]).0;
        let (clipped, flags) = data_of(&cases()[4]); // box [-2, 2] x [-1, 1] x [-0.5, 2]
                                                     // Across the axis both see the same wall
        let h = intersect_quadric(Vec3::new(-3.0, 0.0, 0.0), Vec3::X, &unclipped, 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 2.0, 4.0));
        let hc = intersect_quadric(Vec3::new(-3.0, 0.0, 0.0), Vec3::X, &clipped, flags);
        assert_eq!(h, hc);
        // Along the axis (a = 0 and half_b = 0): nothing unclipped; clipped,
        // in by the -y face and out by the +y face
        assert_eq!(intersect_quadric(Vec3::new(0.0, -3.0, 0.0), Vec3::Y, &unclipped, 0).count, 0);
        let h = intersect_quadric(Vec3::new(0.0, -3.0, 0.0), Vec3::Y, &clipped, flags);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 2.0, 4.0));
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(3, HIT_ENTER), hit_tag(4, HIT_LEAVE)));
        // Nearly along the axis, from inside: a and half_b are rounding noise
        let h = intersect_quadric(Vec3::new(0.1, 0.0, 0.2), Vec3::new(1e-9, 1.0, -2e-9), &clipped, flags);
        assert_eq!((h.count, h.t[0], h.tag[0]), (1, 1.0, hit_tag(4, HIT_LEAVE)));
        let s = quadric_surface(Vec3::new(0.1, 1.0000001, 0.2), 4, &clipped);
        assert_eq!((s.p, s.n), (Vec3::new(0.1, 1.0, 0.2), Vec3::Y));
        // Through the cut wall at z = -0.5: the box face, then the far wall
        let h = intersect_quadric(Vec3::new(0.0, 0.0, -3.0), Vec3::Z, &clipped, flags);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 2.5, 4.0));
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(5, HIT_ENTER), hit_tag(0, HIT_LEAVE)));
        let s = quadric_surface(Vec3::new(0.0, 0.0, -0.5), 5, &clipped);
        assert_eq!(s.n, -Vec3::Z);
    }

    #[test]
    fn clipped_cone_holds_both_nappes() {
        // a < 0 along y: inside outside the roots, so the box gives two intervals
        let (data, flags) = data_of(&cases()[6]); // x^2 + z^2 - y^2, box [-1, 1]^3
        let h = intersect_quadric(Vec3::new(0.5, -3.0, 0.0), Vec3::Y, &data, flags);
        assert_eq!(h.count, 4);
        assert_eq!(h.t, [2.0, 2.5, 3.5, 4.0]);
        let kinds = [HIT_ENTER, HIT_LEAVE, HIT_ENTER, HIT_LEAVE];
        let parts = [3, 0, 0, 4];
        assert_eq!(h.tag, [0, 1, 2, 3].map(|j| hit_tag(parts[j], kinds[j])));
        // Unclipped, the same ray from the same origin starts inside
        let h = intersect_quadric(Vec3::new(0.5, -3.0, 0.0), Vec3::Y, &data, 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 2.5, 3.5));
        assert_eq!((h.tag[0], h.tag[1]), (hit_tag(0, HIT_LEAVE), hit_tag(0, HIT_ENTER)));
        // Along the axis through the apex: a double root there, where the
        // gradient vanishes and the normal falls back to a finite direction
        let h = intersect_quadric(Vec3::new(0.0, -3.0, 0.0), Vec3::Y, &data, 0);
        assert_eq!((h.count, h.t[0], h.t[1]), (2, 3.0, 3.0));
        assert_eq!((tag_kind(h.tag[0]), tag_kind(h.tag[1])), (HIT_LEAVE, HIT_ENTER));
        let s = quadric_surface(Vec3::ZERO, 0, &data);
        assert!(s.n.length() > 0.0 && s.p == Vec3::ZERO);
    }

    #[test]
    fn saddle_and_plane_match_closed_forms() {
        // z = x^2 - y^2, inside above: from (0.5, 0.2, 5) downward, leave at z = 0.21
        let (saddle, _) = data_of(&cases()[7]);
        let h = intersect_quadric(Vec3::new(0.5, 0.2, 5.0), -Vec3::Z, &saddle, 0);
        assert_eq!(h.count, 1);
        assert!((h.t[0] - 4.79).abs() < 1e-6 && h.tag[0] == hit_tag(0, HIT_LEAVE), "{h:?}");
        let s = quadric_surface(Vec3::new(0.5, 0.2, 0.21), 0, &saddle);
        assert!((s.n - Vec3::new(1.0, -0.4, -1.0)).length() < 1e-6, "{}", s.n);
        // The half-space y < 0 (only H = 1): a = 0, linear
        let plane = [Vec4::ZERO, Vec4::new(0.0, 0.0, 0.0, 1.0), Vec4::ZERO];
        let h = intersect_quadric(Vec3::new(0.3, 2.0, 0.0), Vec3::new(0.0, -0.5, 0.5), &plane, 0);
        assert_eq!((h.count, h.t[0], h.tag[0]), (1, 4.0, hit_tag(0, HIT_ENTER)));
        assert_eq!(quadric_surface(Vec3::new(0.3, 0.0, 2.0), 0, &plane).n, Vec3::Y);
        // Parallel to it: above nothing, below nothing either (all inside)
        assert_eq!(intersect_quadric(Vec3::new(0.0, 1.0, 0.0), Vec3::X, &plane, 0).count, 0);
        assert_eq!(intersect_quadric(Vec3::new(0.0, -1.0, 0.0), Vec3::X, &plane, 0).count, 0);
    }

    #[test]
    fn distant_rays_keep_their_precision() {
        // The unit sphere seen from 10^4 radii: f(o) = 10^8 - 1 leaves the
        // discriminant no digits; re-centred on the vertex it keeps them
        let sphere = data_of(&cases()[0]).0;
        let h = intersect_quadric(Vec3::new(0.3, 0.0, -1.0e4), Vec3::Z, &sphere, 0);
        let expected = 1.0e4 - (1.0f64 - 0.09).sqrt();
        assert_eq!(h.count, 2);
        assert!((h.t[0] as f64 - expected).abs() < 2e-3, "t {} vs {expected}", h.t[0]);
        // And the hit point, projected, lies on the surface to f32 precision
        // of its own size rather than of the origin's
        let o = Vec3::new(0.3, 0.0, -1.0e4);
        let s = quadric_surface(o + h.t[0] * Vec3::Z, 0, &sphere);
        let p = (o + h.t[0] * Vec3::Z).as_dvec3();
        assert!((s.p.as_dvec3().length() - 1.0).abs() < 1e-6, "projected {}", s.p);
        assert!((s.p.as_dvec3().length() - 1.0).abs() < 0.1 * (p.length() - 1.0).abs().max(1e-6));
    }
}
