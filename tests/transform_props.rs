//! The intersection routines under random affine placements: rotations
//! about random axes, non-uniform scales with up to 10^4 between the
//! largest and smallest axis, and translations of up to 10^6, in
//! combination, built through the scene format (so the placement is
//! composed and inverted in f64 by the product's own code, then stored in
//! the f32 records both renderers read).
//!
//! Every registered shape has an example here (a shape added to the
//! registry without one fails the test); each example gets
//! [`PLACEMENTS`] placements, each placement [`RAYS_OUTSIDE`] rays from
//! outside its world box aimed at a random point of its object box, and,
//! for a closed solid, [`RAYS_INSIDE`] rays from random points inside it
//! (found with the f64 inside test of its reference). On the CPU path:
//! - (a) each hit list is in increasing t, every t finite and positive;
//!   a closed solid's crossings alternate between entering and leaving,
//!   starting with entering from outside and leaving from inside, and a
//!   bounded solid's list is even from outside and odd from inside (unless
//!   it is full: lists keep the first `MAX_SHAPE_HITS` crossings); an open
//!   surface's crossings are all `HIT_OPEN`;
//! - (b) the scene's closest hit (through the kind's BVH: every kind's
//!   placements share a scene) is the least first entry of the
//!   primitives' hit lists;
//! - (c) where the shape has an f64 reference (every shape but the
//!   superellipsoid), the crossings are the reference's, in number, kind
//!   and t, on every ray that is robust (see [`perturbations`]).
//!
//! The GPU's ray-batch kernel then traces the same rays through scenes of
//! these objects (one pipeline: every scene holds one placement of every
//! example), and rays at CSG trees of placed spheres, boxes, cylinders and
//! tori (a second pipeline), and its nearest hit is compared with the
//! CPU's ray by ray: the same primitive or none, and t within [`MAX_ULPS`]
//! (bitwise equal in practice on lavapipe), but for the superellipsoid,
//! whose `pow` lavapipe rounds otherwise (see [`BUILT_IN_ROUNDING`]).
//!
//! CSG trees of two or three placed solids of every closed bounded example
//! are checked on the CPU for the order and parity of their interval lists,
//! the nearest hit against the list, and the list against the f64
//! reference of the tree.

#![allow(
    clippy::cast_possible_truncation,
    reason = "rays are rounded to the f32 the routines take; counts and indices are small"
)]

mod common;

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::sync::OnceLock;

use glam::{DMat3, DMat4, DVec3};
use glint::cpu::intersect::closest_hit;
use glint::csg::{csg_combine, intersect_csg, leaf_intervals, CsgOp, CsgStack, CSG_EPSILON, CSG_LEAF};
use glint::math::{Ray, T_FAR};
use glint::scene::build::SceneData;
use glint::scene::{CsgNode, Object, Scene};
use glint::shapes::{
    intersect_primitive, tag_kind, unit_cube, HitList, Shape, FLAG_CLIPPED, FLAG_OPEN, HIT_ENTER, HIT_FLIP, HIT_LEAVE,
    HIT_OPEN, MAX_SHAPE_HITS, SHAPES, SHAPE_SUPERELLIPSOID,
};
use glint::shared::{PrimitiveRecord, NO_PRIMITIVE};
use glint::testing::prism::PrismOracle;
use glint::testing::{lathe_reference, profile_segments, sor_reference, torus_sd, ProfileSegment, Rng, SorProfile};

/// One or more examples of every registered shape: its `type` and its keys.
const EXAMPLES: &[(&str, &str)] = &[
    ("sphere", ""),
    ("plane", ""),
    ("box", "min = [-1, -0.5, -0.7]\nmax = [0.8, 0.5, 0.7]"),
    ("disk", ""),
    ("cylinder", ""),
    ("cylinder", "open = true"),
    ("cone", "base_radius = 1\ncap_radius = 0.4"),
    ("cone", "base_radius = 1\ncap_radius = 0"),
    ("paraboloid", ""),
    ("hyperboloid", ""),
    ("hyperboloid", "sheets = 2\nheight = 2.5"),
    (
        "quadric",
        "coefficients = [1, -1, 1, 0.3, 0, 0, 0, 0, 0, -0.2]\nclip_min = [-0.8, -0.8, -0.8]\nclip_max = [0.8, 0.8, 0.8]",
    ),
    ("quadric", "coefficients = [1, 2, 0.5, 0.2, 0, 0.1, 0, 0, 0, -1]"),
    ("torus", "major_radius = 1\nminor_radius = 0.3"),
    ("superellipsoid", "exponents = [0.3, 2.5]"),
    ("superellipsoid", "exponents = [1.5, 0.6]"),
    ("triangle", "vertices = [[-1, -0.8, 0.1], [1, -0.6, -0.2], [0.1, 1, 0]]"),
    (
        "polygon",
        "vertices = [[-1, 0, -1], [-1, 0, 1], [0, 0, 0.2], [1, 0, 1], [1, 0, -1]]\n\
         holes = [[[-0.5, 0, -0.6], [0, 0, -0.1], [0.4, 0, -0.6]]]",
    ),
    ("sor", "points = [[0, -0.3], [0.35, 0], [0.5, 0.35], [0.25, 0.7], [0.3, 0.95], [0.4, 1.1]]"),
    (
        "lathe",
        "spline = \"cubic\"\npoints = [[0.6, 1], [0.4, 0], [1, -0.3], [1.4, 0.4], [0.9, 0.6], [0.6, 1], [0.4, 0], [1, -0.3]]",
    ),
    (
        "prism",
        "height1 = -0.3\nheight2 = 0.4\npoints = [[-1, -1], [1, -0.8], [0.6, 0], [1, 0.9], [-0.9, 1], [-1, -1], \
         [-0.4, -0.4], [0.2, -0.3], [-0.3, 0.4], [-0.4, -0.4]]",
    ),
];

/// Placements per example: the first [`SHEARED_FROM`] scale, then rotate,
/// then translate; the others rotate, scale, rotate and translate (a shear).
const PLACEMENTS: usize = 12;
/// The first sheared placement.
const SHEARED_FROM: usize = 8;
/// Rays per placement from outside the object's world box.
const RAYS_OUTSIDE: usize = 48;
/// Rays per placement of a closed solid from inside it.
const RAYS_INSIDE: usize = 24;
/// CSG trees of any closed bounded examples (checked on the CPU).
const CSG_TREES: usize = 96;
/// CSG trees of a few kinds only (checked on the CPU, and traced on the GPU:
/// a program with every kind as a CSG leaf takes lavapipe half a minute to
/// compile; the CSG code is the same whatever the leaves, and every kind is
/// compared on its own in the shape scenes).
const GPU_CSG_TREES: usize = 48;
/// The kinds of the [`GPU_CSG_TREES`]' leaves.
const GPU_CSG_LEAVES: &[&str] = &["sphere", "box", "cylinder", "torus"];
/// Rays per CSG tree from outside, and from inside where found.
const CSG_RAYS_OUTSIDE: usize = 40;
const CSG_RAYS_INSIDE: usize = 16;

/// The unit roundoff of f32, 2^-24.
const U: f64 = f32::EPSILON as f64 / 2.0;

/// How many units of roundoff of the largest world-space magnitude in play
/// bound the error of the f32 path's transform (see [`world_error`]).
const TRANSFORM_UNITS: f64 = 16.0;

/// How many units of roundoff of the object-space ray's own size bound the
/// backward error of the shapes' f32 solves (see [`world_error`]).
const SOLVE_UNITS: f64 = 64.0;

/// The f32 path's transform error as a world-space distance: a bound on
/// how far from the exact ray lies the ray its object-space ray stands for,
/// for a ray from `origin` at an object whose world box has centre `centre`
/// and diagonal `diagonal`, and whose crossings reach as far as `t_last`;
/// `kappa` is [`shear_factor`] of its placement.
///
/// The path rounds `object_from_world` to f32 (one rounding per entry),
/// then forms `o = M p + m` and `d = M v` with three products and three sums
/// per component (`math::transform_point`). For a placement `T R S`
/// (scale, rotate, translate: orthogonal columns), row i of `M` is row i of
/// `R^T` divided by `s_i`, so each rounding in component i of `o` is a few
/// units of roundoff of `|p| / s_i`, which maps back to the world as a few
/// units of `|p|` whatever the ratio of the scales: the error is isotropic,
/// about `u (|origin| + t)` times the count of roundings, a dozen at most,
/// so [`TRANSFORM_UNITS`] = 16. A rotation before the scale (a shear) mixes
/// the axes: an entry of `M` then errs by `u / s_min` in every component,
/// which maps back as `u s_max / s_min` of `|p|`, so the condition number
/// multiplies the bound. At a translation of 10^6 the bound is about 2
/// world units, which is why the placements' smallest scale is at least
/// 10^-3 of the translation (times the condition number when sheared): f32
/// world coordinates do not resolve a smaller object there at all.
///
/// The shapes' own solves add an error of their own (see
/// [`perturbations`]).
fn world_error(origin: DVec3, centre: DVec3, diagonal: f64, t_last: f64, kappa: f64) -> f64 {
    let reach = ((origin - centre).length() + diagonal).max(t_last);
    TRANSFORM_UNITS * U * kappa * (origin.length() + reach)
}

/// 1 for a placement whose linear part has orthogonal columns (scale, then
/// rotate), else a bound on its condition number, `|L|_F |L^-1|_F` (see
/// [`world_error`]).
fn shear_factor(world_from_object: &DMat4) -> f64 {
    let l = DMat3::from_mat4(*world_from_object);
    let c = [l.x_axis, l.y_axis, l.z_axis];
    let skew = (0..3)
        .flat_map(|i| (0..3).filter(move |&j| j > i).map(move |j| (i, j)))
        .map(|(i, j)| c[i].dot(c[j]).abs() / (c[i].length() * c[j].length()))
        .fold(0.0, f64::max);
    if skew < 1e-9 {
        return 1.0;
    }
    let frobenius =
        |m: DMat3| (m.x_axis.length_squared() + m.y_axis.length_squared() + m.z_axis.length_squared()).sqrt();
    frobenius(l) * frobenius(l.inverse())
}

/// `10^x` for `x` uniform in `[lo, hi)`.
fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    10f64.powf(lo + (hi - lo) * f64::from(rng.unit()))
}

/// A rotation by a uniform angle about a uniform axis.
fn random_rotation(rng: &mut Rng) -> DMat4 {
    let axis = rng.direction().as_dvec3().normalize();
    DMat4::from_axis_angle(axis, rng.signed_f64() * PI)
}

/// `[x, y, z]` in TOML, each number as Rust writes it back exactly.
fn toml3(v: DVec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

/// A `matrix` transform step (row-major) in TOML.
fn toml_matrix(m: &DMat4) -> String {
    let rows: Vec<String> = (0..4)
        .map(|i| {
            let r = m.row(i);
            format!("[{:?}, {:?}, {:?}, {:?}]", r.x, r.y, r.z, r.w)
        })
        .collect();
    format!("{{ matrix = [{}] }}", rows.join(", "))
}

/// A random placement as a scene `transform` list: scales whose largest is
/// 10^[0, max_ratio_exp) times the smallest (10^max_ratio_exp exactly for a
/// quarter of them), a
/// rotation about a random axis, a translation of length 10^[0, 6) (10^6 for
/// a quarter). The smallest scale is 10^[-3, 0) of the translation (at least
/// of 1), times the ratio of the scales when `sheared` (see
/// [`world_error`]). Returns the list and the translation's length.
fn random_placement(rng: &mut Rng, sheared: bool, max_ratio_exp: f64) -> (String, f64) {
    let max_ratio = 10f64.powf(max_ratio_exp);
    let ratio = if rng.below(4) == 0 { max_ratio } else { log_uniform(rng, 0.0, max_ratio_exp) };
    let offset = if rng.below(4) == 0 { 1e6 } else { log_uniform(rng, 0.0, 6.0) };
    let mut s_min = offset.max(1.0) * log_uniform(rng, -3.0, 0.0);
    if sheared {
        s_min *= ratio;
    }
    let mut scales = [s_min, s_min * ratio.powf(f64::from(rng.unit())), s_min * ratio];
    for i in (1..3).rev() {
        scales.swap(i, rng.below(i + 1));
    }
    let translate = rng.direction().as_dvec3().normalize() * offset;
    let scale = format!("{{ scale = {} }}", toml3(DVec3::from(scales)));
    let steps = if sheared {
        let (before, after) = (random_rotation(rng), random_rotation(rng));
        vec![toml_matrix(&before), scale, toml_matrix(&after)]
    } else {
        vec![scale, toml_matrix(&random_rotation(rng))]
    };
    (format!("[{}, {{ translate = {} }}]", steps.join(", "), toml3(translate)), offset)
}

/// An `[[object]]` table (or, with `table`, a CSG child's) of a shape type
/// with its keys and transform list.
fn object_toml(table: &str, name: &str, keys: &str, transform: &str) -> String {
    format!("[[{table}]]\ntype = \"{name}\"\n{keys}\ntransform = {transform}\n")
}

/// Parses a scene of the given object tables.
fn scene_of(objects: &[&str]) -> Scene {
    common::parse(&format!("[camera]\n{}", objects.concat()))
}

/// What an f64 reference knows of a shape, in its object space, from the
/// numbers its records hold.
enum Reference {
    /// `f(p) = A x^2 + B y^2 + C z^2 + D xy + E xz + F yz + G x + H y +
    /// I z + J < 0` inside the box `lo..hi` (infinite where unclipped) and, for
    /// a cone of radii `(r0, r1)`, where `r0 + (r1 - r0) y >= 0`: the
    /// sphere, plane (f = y), box (f = -1 in its box), cylinder, cone,
    /// paraboloid, hyperboloid and quadric. `open`: only the surface f = 0
    /// within the box, with no inside.
    Quadric { q: [f64; 10], lo: DVec3, hi: DVec3, cone: Option<(f64, f64)>, open: bool },
    /// The torus of major radius `big` and minor `small` (its exact signed
    /// distance marched along the ray).
    Torus { big: f64, small: f64 },
    /// The unit disk in y = 0.
    Disk,
    /// A triangle.
    Triangle([DVec3; 3]),
    /// A polygon in y = 0, its edges `(a.x, a.z, b.x, b.z)`, inside by the
    /// even-odd rule.
    Polygon(Vec<[f64; 4]>),
    /// A closed surface of revolution (`glint::testing::sor_reference`).
    Sor(SorProfile),
    /// A closed lathe (`glint::testing::lathe_reference`), which gives the
    /// crossings' t but not their kinds.
    Lathe(Vec<ProfileSegment>),
    /// A closed prism (`glint::testing::prism::PrismOracle`).
    Prism(PrismOracle),
    /// The superellipsoid: no reference of its crossings here (see
    /// `tests/superellipsoid.rs` for its own), only its inside, POV-Ray's
    /// `(|x|^(2/e) + |z|^(2/e))^(e/n) + |y|^(2/n) < 1`.
    Superellipsoid { e: f64, n: f64 },
}

/// A crossing of the reference: t and, where known, its kind.
type Crossing = (f64, Option<u32>);

/// A direction steep enough for the lathe reference's main equation, along
/// which it counts crossings for the inside test.
const LATHE_PROBE: DVec3 = DVec3::new(0.36, 0.8, 0.48);

/// The reference of a shape, from the numbers in its record.
fn reference(shape: &Shape) -> Reference {
    let p = shape.params.as_dvec4();
    let data: Vec<[f64; 4]> = shape.data.iter().map(|v| v.as_dvec4().to_array()).collect();
    let open = shape.flags & FLAG_OPEN != 0;
    let inf = DVec3::splat(f64::INFINITY);
    let slab = |lo: f64, hi: f64| {
        (DVec3::new(-f64::INFINITY, lo, -f64::INFINITY), DVec3::new(f64::INFINITY, hi, f64::INFINITY))
    };
    let quadric = |q: [f64; 10], (lo, hi): (DVec3, DVec3), cone| Reference::Quadric { q, lo, hi, cone, open };
    match shape.def().name {
        "sphere" => quadric([1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0], (-inf, inf), None),
        "plane" => quadric([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0], (-inf, inf), None),
        "box" => quadric([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0], (-DVec3::ONE, DVec3::ONE), None),
        "cylinder" => quadric([1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0], slab(0.0, 1.0), None),
        "cone" => {
            // x^2 + z^2 - (r0 + k y)^2
            let (r0, k) = (p.x, p.y - p.x);
            quadric(
                [1.0, -k * k, 1.0, 0.0, 0.0, 0.0, 0.0, -2.0 * r0 * k, 0.0, -r0 * r0],
                slab(0.0, 1.0),
                Some((p.x, p.y)),
            )
        }
        "paraboloid" => quadric([1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0], slab(0.0, 1.0), None),
        "hyperboloid" => quadric([1.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -p.x], slab(-p.y, p.y), None),
        "quadric" => {
            let c = [data[0], data[1], data[2]].concat();
            let q: [f64; 10] = c[..10].try_into().expect("ten coefficients");
            let clip = if shape.flags & FLAG_CLIPPED != 0 {
                (DVec3::from_slice(&data[3][..3]), DVec3::from_slice(&data[4][..3]))
            } else {
                (-inf, inf)
            };
            quadric(q, clip, None)
        }
        "torus" => Reference::Torus { big: p.x, small: p.y },
        "disk" => Reference::Disk,
        "triangle" => Reference::Triangle([0, 1, 2].map(|i| DVec3::from_slice(&data[i][..3]))),
        "polygon" => Reference::Polygon(data),
        "sor" => Reference::Sor(SorProfile::from_records(&shape.data, shape.is_closed())),
        "lathe" => Reference::Lathe(profile_segments(&shape.data)),
        "prism" => Reference::Prism(PrismOracle::from_records(shape.params, open, &shape.data)),
        "superellipsoid" => Reference::Superellipsoid { e: p.x, n: p.y },
        other => panic!("no f64 reference or inside test for shape `{other}`: add one to `reference`"),
    }
}

/// `f` of [`Reference::Quadric`] at `p`.
fn quadric_at(q: &[f64; 10], p: DVec3) -> f64 {
    let [a, b, c, d, e, f, g, h, i, j] = *q;
    a * p.x * p.x
        + b * p.y * p.y
        + c * p.z * p.z
        + d * p.x * p.y
        + e * p.x * p.z
        + f * p.y * p.z
        + g * p.x
        + h * p.y
        + i * p.z
        + j
}

/// The real roots of `a t^2 + b t + c` (stable form; linear when `a` is 0).
fn quadratic_roots64(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a == 0.0 {
        return if b != 0.0 { vec![-c / b] } else { Vec::new() };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return vec![0.0];
    }
    vec![q / a, c / q]
}

/// The crossings of a solid along `o + t d` (t > 0) from the candidate
/// values of t where they may lie: each candidate where the inside changes,
/// tested half way to its neighbours.
fn solid_crossings(candidates: &[f64], o: DVec3, d: DVec3, inside: impl Fn(DVec3) -> bool) -> Vec<Crossing> {
    let mut ahead: Vec<f64> = candidates.iter().copied().filter(|t| t.is_finite() && *t > 0.0).collect();
    ahead.sort_by(f64::total_cmp);
    let mut state = inside(o + 0.5 * ahead.first().copied().unwrap_or(1.0) * d);
    let mut out = Vec::new();
    for (i, &t) in ahead.iter().enumerate() {
        let next = ahead.get(i + 1).copied().unwrap_or(2.0 * t + 1.0);
        let after = inside(o + 0.5 * (t + next) * d);
        if after != state {
            out.push((t, Some(if after { HIT_ENTER } else { HIT_LEAVE })));
            state = after;
        }
    }
    out
}

/// The roots of the torus's exact signed distance along `o + t d`: marched
/// in steps of its value (it is 1-Lipschitz, so no crossing is stepped
/// over) but at least 1e-7 of the torus's size, each sign change bisected.
/// Two crossings within that step of each other may be missed, but such a
/// ray grazes the surface by far less than [`world_error`] and is not
/// robust.
fn torus_roots(big: f64, small: f64, o: DVec3, d: DVec3) -> Vec<f64> {
    let len = d.length();
    let u = d / len;
    let radius = 1.01 * (big + small);
    let s_c = -o.dot(u);
    let h2 = radius * radius - (o + s_c * u).length_squared();
    if h2 <= 0.0 {
        return Vec::new();
    }
    let (s0, s1) = (s_c - h2.sqrt(), s_c + h2.sqrt());
    let h_min = 1e-7 * radius;
    let sd = |s: f64| torus_sd(o + s * u, big, small);
    let (mut s, mut f) = (s0, sd(s0));
    let mut roots = Vec::new();
    while s < s1 {
        let next = (s + f.abs().max(h_min)).min(s1);
        let f_next = sd(next);
        if (f < 0.0) != (f_next < 0.0) {
            let (mut a, mut b) = (s, next);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                if (sd(m) < 0.0) == (f < 0.0) {
                    a = m;
                } else {
                    b = m;
                }
            }
            roots.push(0.5 * (a + b) / len);
        }
        s = next;
        f = f_next;
    }
    roots
}

impl Reference {
    /// Whether the shape bounds a solid (has an inside).
    fn is_solid(&self) -> bool {
        match self {
            Reference::Quadric { open, .. } => !open,
            Reference::Disk | Reference::Triangle(_) | Reference::Polygon(_) => false,
            _ => true,
        }
    }

    /// Whether the object-space point `p` is inside the solid.
    fn inside(&self, p: DVec3) -> bool {
        match self {
            Reference::Quadric { q, lo, hi, cone, .. } => {
                quadric_at(q, p) < 0.0
                    && p.cmpgt(*lo).all()
                    && p.cmplt(*hi).all()
                    && cone.is_none_or(|(r0, r1)| r0 + (r1 - r0) * p.y >= 0.0)
            }
            Reference::Torus { big, small } => torus_sd(p, *big, *small) < 0.0,
            Reference::Sor(profile) => {
                let (lo, hi) = (profile.segments[0].y0, profile.segments[profile.segments.len() - 1].y1);
                p.y > lo && p.y < hi && profile.implicit(p).0 < 0.0
            }
            Reference::Lathe(segments) => lathe_reference(segments, true, p, LATHE_PROBE).t.len() % 2 == 1,
            Reference::Prism(oracle) => oracle.inside(p),
            Reference::Superellipsoid { e, n } => {
                let xz = (p.x.abs().powf(2.0 / e) + p.z.abs().powf(2.0 / e)).powf(e / n);
                xz + p.y.abs().powf(2.0 / n) < 1.0
            }
            Reference::Disk | Reference::Triangle(_) | Reference::Polygon(_) => false,
        }
    }

    /// The crossings of the object-space ray `o + t d` with `t > 0`, in
    /// order; `None` where there is no reference of them.
    fn crossings(&self, o: DVec3, d: DVec3) -> Option<Vec<Crossing>> {
        let plane_y = || (d.y != 0.0).then(|| -o.y / d.y).filter(|t| *t > 0.0);
        let open = |ts: Vec<f64>| {
            let mut ts: Vec<f64> = ts.into_iter().filter(|t| *t > 0.0).collect();
            ts.sort_by(f64::total_cmp);
            ts.into_iter().map(|t| (t, Some(HIT_OPEN))).collect::<Vec<_>>()
        };
        Some(match self {
            Reference::Quadric { q, lo, hi, cone, open: is_open } => {
                let [qa, qb, qc, qd, qe, qf, qg, qh, qi, _] = *q;
                let a =
                    qa * d.x * d.x + qb * d.y * d.y + qc * d.z * d.z + qd * d.x * d.y + qe * d.x * d.z + qf * d.y * d.z;
                let b = 2.0 * (qa * o.x * d.x + qb * o.y * d.y + qc * o.z * d.z)
                    + qd * (o.x * d.y + o.y * d.x)
                    + qe * (o.x * d.z + o.z * d.x)
                    + qf * (o.y * d.z + o.z * d.y)
                    + qg * d.x
                    + qh * d.y
                    + qi * d.z;
                let roots = quadratic_roots64(a, b, quadric_at(q, o));
                if *is_open {
                    let on = |t: &f64| {
                        let p = o + *t * d;
                        p.cmpge(*lo).all()
                            && p.cmple(*hi).all()
                            && cone.is_none_or(|(r0, r1)| r0 + (r1 - r0) * p.y >= 0.0)
                    };
                    return Some(open(roots.into_iter().filter(on).collect()));
                }
                let mut candidates = roots;
                for i in 0..3 {
                    for bound in [lo[i], hi[i]] {
                        if bound.is_finite() && d[i] != 0.0 {
                            candidates.push((bound - o[i]) / d[i]);
                        }
                    }
                }
                if let Some((r0, r1)) = cone {
                    if r1 != r0 && d.y != 0.0 {
                        candidates.push((-r0 / (r1 - r0) - o.y) / d.y);
                    }
                }
                solid_crossings(&candidates, o, d, |p| self.inside(p))
            }
            Reference::Torus { big, small } => {
                solid_crossings(&torus_roots(*big, *small, o, d), o, d, |p| self.inside(p))
            }
            Reference::Disk => open(
                plane_y()
                    .filter(|t| {
                        let p = o + t * d;
                        p.x * p.x + p.z * p.z <= 1.0
                    })
                    .into_iter()
                    .collect(),
            ),
            Reference::Triangle([a, b, c]) => {
                // Moeller and Trumbore, in f64
                let (e1, e2) = (*b - *a, *c - *a);
                let pv = d.cross(e2);
                let det = e1.dot(pv);
                let tv = o - *a;
                let (u, qv) = (tv.dot(pv) / det, tv.cross(e1));
                let v = d.dot(qv) / det;
                let hit = det != 0.0 && u >= 0.0 && v >= 0.0 && u + v <= 1.0;
                open(hit.then(|| e2.dot(qv) / det).into_iter().collect())
            }
            Reference::Polygon(edges) => {
                let inside = |x: f64, z: f64| {
                    let crossed = edges.iter().filter(|[ax, az, bx, bz]| {
                        (*az <= z) != (*bz <= z) && x < ax + (z - az) * (bx - ax) / (bz - az)
                    });
                    crossed.count() % 2 == 1
                };
                open(plane_y().filter(|t| inside(o.x + t * d.x, o.z + t * d.z)).into_iter().collect())
            }
            Reference::Sor(profile) => sor_reference(profile, o, d)
                .crossings
                .iter()
                .filter(|c| c.t > 0.0)
                .map(|c| (c.t, Some(if c.enter { HIT_ENTER } else { HIT_LEAVE })))
                .collect(),
            Reference::Lathe(segments) => {
                lathe_reference(segments, true, o, d).t.into_iter().map(|t| (t, None)).collect()
            }
            Reference::Prism(oracle) => oracle.trace(o, d).hits.iter().map(|h| (h.t, Some(h.kind))).collect(),
            Reference::Superellipsoid { .. } => return None,
        })
    }
}

/// One example under one placement, with its rays.
struct Case {
    /// Index in [`EXAMPLES`].
    example: usize,
    /// Index of the placement (the GPU scene it goes into).
    placement: usize,
    /// Its `[[object]]` table.
    toml: String,
    /// The object as validation placed it.
    object: Object,
    /// The length of its translation.
    offset: f64,
    /// Its rays.
    rays: Vec<Ray>,
}

/// The world box of an object's object box (the unit cube for an
/// unbounded shape, whose rays aim at that part of it): its centre and
/// diagonal, and the object box.
fn world_box(object: &Object) -> (DVec3, f64, DVec3, DVec3) {
    let b = object.shape.bounds().unwrap_or_else(unit_cube);
    let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
    let w = object.world_from_object;
    let corners: Vec<DVec3> = (0..8)
        .map(|i| w.transform_point3(DVec3::new([lo.x, hi.x][i & 1], [lo.y, hi.y][(i >> 1) & 1], [lo.z, hi.z][i >> 2])))
        .collect();
    let wlo = corners.iter().fold(DVec3::INFINITY, |a, c| a.min(*c));
    let whi = corners.iter().fold(DVec3::NEG_INFINITY, |a, c| a.max(*c));
    ((wlo + whi) * 0.5, (whi - wlo).length(), lo, hi)
}

/// A uniform point of the box `lo..hi`.
fn in_box(rng: &mut Rng, lo: DVec3, hi: DVec3) -> DVec3 {
    let f = DVec3::new(f64::from(rng.unit()), f64::from(rng.unit()), f64::from(rng.unit()));
    lo + (hi - lo) * f
}

/// The f32 world ray from `origin` along `direction` (normalised in f32).
fn world_ray(origin: DVec3, direction: DVec3) -> Ray {
    Ray::new(origin.as_vec3(), direction.as_vec3().normalize())
}

/// Rays at `object`: `outside` from beyond its world box (1.5 to 4
/// diagonals from a random point of its object box, grown by a tenth), and,
/// for a solid, up to `inside` from random points its reference puts inside
/// it (a point of the object box kept if inside).
fn rays_at(rng: &mut Rng, object: &Object, re: &Reference, outside: usize, inside: usize) -> Vec<Ray> {
    let (_, diagonal, lo, hi) = world_box(object);
    let w = object.world_from_object;
    let margin = (hi - lo) * 0.05;
    let mut rays = Vec::new();
    for _ in 0..outside {
        let target = w.transform_point3(in_box(rng, lo - margin, hi + margin));
        let dir = rng.direction().as_dvec3().normalize();
        let distance = diagonal * (1.5 + 2.5 * f64::from(rng.unit()));
        rays.push(world_ray(target - dir * distance, dir));
    }
    if re.is_solid() {
        let mut found = 0;
        for _ in 0..50 * inside {
            if found == inside {
                break;
            }
            let p = in_box(rng, lo, hi);
            if re.inside(p) {
                rays.push(world_ray(w.transform_point3(p), rng.direction().as_dvec3().normalize()));
                found += 1;
            }
        }
    }
    rays
}

/// Every example under every placement, with its rays (made once for all
/// the tests).
fn cases() -> &'static [Case] {
    static CASES: OnceLock<Vec<Case>> = OnceLock::new();
    CASES.get_or_init(|| {
        let mut rng = Rng(2024);
        let mut out = Vec::new();
        for (example, (name, keys)) in EXAMPLES.iter().enumerate() {
            for placement in 0..PLACEMENTS {
                let (transform, offset) = random_placement(&mut rng, placement >= SHEARED_FROM, 4.0);
                let toml = object_toml("object", name, keys, &transform);
                let object = scene_of(&[&toml]).objects.remove(0);
                let re = reference(&object.shape);
                let rays = rays_at(&mut rng, &object, &re, RAYS_OUTSIDE, RAYS_INSIDE);
                out.push(Case { example, placement, toml, object, offset, rays });
            }
        }
        out
    })
}

/// The reference's view of one world-space ray at a placed shape.
struct Judged {
    /// Whether the ray starts inside the solid, where its reference says so
    /// for every origin within [`world_error`] of the ray's (`None` for an
    /// open surface or an origin that close to the surface).
    start_inside: Option<bool>,
    /// The crossings, where the ray is robust (see [`world_error`]), each
    /// with its tolerance on t.
    crossings: Option<Vec<(Crossing, f64)>>,
    /// Whether the shape has a reference of its crossings.
    has_reference: bool,
    /// The ray's [`world_error`].
    error: f64,
}

/// The rays beside `ray` that stand for the f32 path's errors. For the
/// transform: its origin moved across and along it by [`world_error`], its
/// direction tilted by [`TRANSFORM_UNITS`] units of roundoff (times the
/// shear factor). For the shape's solve, for each of `placements` (the
/// shape's, or every CSG leaf's): its origin and direction moved along each
/// object-space axis by [`SOLVE_UNITS`] units of roundoff of the
/// object-space ray's own size (`|o| + t |d|` and `|d|`), since a solve's
/// roundings mix the object-space coordinates whatever their scales. 64
/// covers the most measured with a margin: about 55, for the two-sheet
/// hyperboloid from a far origin near its asymptotic cone, where `c = x^2 +
/// z^2 - y^2 - k` cancels (its t errs there by 7e-6 of t, from 1800 units
/// away). Returns the moved origins and the moved directions.
///
/// A ray is *robust* when the f64 reference gives the same number and kinds
/// of crossings for each of these rays (and, for a solid, puts all their
/// origins on one side): then the f32 path must find exactly those
/// crossings, each within 2 sqrt(3) times the largest change of its t over
/// them (the first-order bound over the ball they sample) plus 4 ulps of t
/// for storing it. So the relative tolerance on t follows the translation,
/// the scale ratio (through the object-space distances and the shear
/// factor) and each crossing's conditioning: about
/// `2 sqrt(3) 16 u (|origin| + t) / t` for a ray that meets the surface
/// head-on from near it, more for a grazing one or one that starts far away
/// along a flattened axis.
fn perturbations(
    ray: &Ray,
    t_last: f64,
    (centre, diagonal, kappa): (DVec3, f64, f64),
    placements: &[DMat4],
) -> (Vec<DVec3>, Vec<DVec3>) {
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    let error = world_error(o, centre, diagonal, t_last, kappa);
    let (e1, e2) = d.any_orthonormal_pair();
    let mut origins: Vec<DVec3> = [e1, -e1, e2, -e2, d, -d].iter().map(|e| o + error * *e).collect();
    let tilt = TRANSFORM_UNITS * U * kappa;
    let mut directions: Vec<DVec3> = [e1, -e1, e2, -e2].iter().map(|e| d + tilt * *e).collect();
    for w in placements {
        let m = w.inverse();
        let (lo, ld) = (m.transform_point3(o), m.transform_vector3(d));
        let (at, along) = (SOLVE_UNITS * U * (lo.length() + t_last * ld.length()), SOLVE_UNITS * U * ld.length());
        for axis in [w.x_axis, w.y_axis, w.z_axis] {
            let axis = axis.truncate();
            origins.extend([o + at * axis, o - at * axis]);
            directions.extend([d + along * axis, d - along * axis]);
        }
    }
    (origins, directions)
}

/// Judges `ray` against a placed solid or surface given its world-space
/// reference: `crossings` of a world ray (`None`: no reference of them)
/// and, for a solid, `inside` a world point; `frame` and `placements` are
/// [`perturbations`]'.
fn judge(
    crossings: &dyn Fn(DVec3, DVec3) -> Option<Vec<Crossing>>,
    inside: Option<&dyn Fn(DVec3) -> bool>,
    frame: (DVec3, f64, f64),
    placements: &[DMat4],
    ray: &Ray,
) -> Judged {
    let (o, d) = (ray.origin.as_dvec3(), ray.direction.as_dvec3());
    let base = crossings(o, d);
    let t_last = base.as_ref().and_then(|c| c.last().map(|c| c.0)).unwrap_or(0.0);
    let (origins, directions) = perturbations(ray, t_last, frame, placements);
    let start_inside = inside.and_then(|inside| {
        let at_origin = inside(o);
        origins.iter().all(|m| inside(*m) == at_origin).then_some(at_origin)
    });
    let has_reference = base.is_some();
    let crossings = base.and_then(|base| {
        let mut spread = vec![0.0f64; base.len()];
        let moved = origins.iter().map(|&mo| (mo, d)).chain(directions.iter().map(|&md| (o, md)));
        for (mo, md) in moved {
            let other = crossings(mo, md)?;
            if other.len() != base.len() || other.iter().zip(&base).any(|(a, b)| a.1 != b.1) {
                return None;
            }
            for (s, (a, b)) in spread.iter_mut().zip(other.iter().zip(&base)) {
                *s = s.max((a.0 - b.0).abs());
            }
        }
        let tolerance = |t: f64, s: f64| 2.0 * 3f64.sqrt() * s + 4.0 * f64::from(f32::EPSILON) * t;
        Some(base.into_iter().zip(spread).map(|(c, s)| (c, tolerance(c.0, s))).collect())
    });
    let error = world_error(o, frame.0, frame.1, t_last, frame.2);
    Judged { start_inside, crossings, has_reference, error }
}

/// [`judge`] for one placed shape.
fn judge_shape(re: &Reference, world_from_object: &DMat4, centre: DVec3, diagonal: f64, ray: &Ray) -> Judged {
    let object_from_world = world_from_object.inverse();
    let crossings = |o: DVec3, d: DVec3| {
        re.crossings(object_from_world.transform_point3(o), object_from_world.transform_vector3(d))
    };
    let inside = |p: DVec3| re.inside(object_from_world.transform_point3(p));
    let inside: Option<&dyn Fn(DVec3) -> bool> = if re.is_solid() { Some(&inside) } else { None };
    let frame = (centre, diagonal, shear_factor(world_from_object));
    judge(&crossings, inside, frame, std::slice::from_ref(world_from_object), ray)
}

/// Checks a hit list's order and, for a closed solid, its alternation and
/// parity given where the ray starts (see the module doc, (a)). Returns
/// whether the parity was checked.
fn check_order_and_parity(
    h: &HitList,
    closed: bool,
    bounded: bool,
    start_inside: Option<bool>,
) -> Result<bool, String> {
    let n = h.count as usize;
    if n > MAX_SHAPE_HITS {
        return Err(format!("{n} crossings"));
    }
    for k in 0..n {
        if !(h.t[k].is_finite() && h.t[k] > 0.0 && h.t[k] < T_FAR) {
            return Err(format!("crossing {k} at t = {}", h.t[k]));
        }
        if k > 0 && h.t[k] < h.t[k - 1] {
            return Err(format!("t out of order: {:?}", &h.t[..n]));
        }
    }
    let kinds: Vec<u32> = h.tag[..n].iter().map(|&t| tag_kind(t)).collect();
    if !closed {
        return if kinds.iter().all(|&k| k == HIT_OPEN) {
            Ok(false)
        } else {
            Err(format!("open surface's kinds {kinds:?}"))
        };
    }
    if kinds.iter().any(|&k| k != HIT_ENTER && k != HIT_LEAVE) || kinds.windows(2).any(|w| w[0] == w[1]) {
        return Err(format!("kinds do not alternate: {kinds:?}"));
    }
    let Some(inside) = start_inside else { return Ok(false) };
    if n > 0 && kinds[0] != if inside { HIT_LEAVE } else { HIT_ENTER } {
        return Err(format!(
            "starting {}, the first crossing is {}",
            if inside { "inside" } else { "outside" },
            kinds[0]
        ));
    }
    if bounded && n < MAX_SHAPE_HITS {
        if n % 2 != usize::from(inside) {
            return Err(format!("{n} crossings from {}", if inside { "inside" } else { "outside" }));
        }
        return Ok(true);
    }
    Ok(false)
}

/// What the CPU checks saw of one example.
#[derive(Default)]
struct Tally {
    rays: usize,
    from_inside: usize,
    start_unsure: usize,
    parity_checked: usize,
    full_lists: usize,
    robust: usize,
    not_robust: usize,
    crossings_compared: usize,
    max_rel: f64,
    max_over_tol: f64,
    worst: String,
    failures: Vec<String>,
}

#[test]
fn cpu_hit_lists_keep_order_and_parity_and_match_f64_under_random_placements() {
    let started = std::time::Instant::now();
    let cases = cases();
    let mut tallies: Vec<Tally> = (0..EXAMPLES.len()).map(|_| Tally::default()).collect();
    let mut closest_checked = 0usize;
    let mut closest_failures = Vec::new();
    for registered in SHAPES {
        // Every placement of the kind's examples in one scene, so the kind has a BVH
        let of_kind: Vec<&Case> = cases.iter().filter(|c| EXAMPLES[c.example].0 == registered.def.name).collect();
        assert!(!of_kind.is_empty(), "shape `{}` has no example in EXAMPLES", registered.def.name);
        let tables: Vec<&str> = of_kind.iter().map(|c| c.toml.as_str()).collect();
        let data = SceneData::new(&scene_of(&tables));
        for case in &of_kind {
            let tally = &mut tallies[case.example];
            let record = find_record(&data.primitives, &case.object);
            let re = reference(&case.object.shape);
            let (closed, bounded) = (case.object.shape.is_closed(), case.object.shape.bounds().is_some());
            let (centre, diagonal, _, _) = world_box(&case.object);
            for (i, ray) in case.rays.iter().enumerate() {
                tally.rays += 1;
                tally.from_inside += usize::from(i >= RAYS_OUTSIDE);
                let h = intersect_primitive(&data.primitives[record], &data.shape_data, ray);
                let j = judge_shape(&re, &case.object.world_from_object, centre, diagonal, ray);
                let name = |what: &str| {
                    format!(
                        "{} #{} placement {} ray {i} {ray:?}: {what}; CPU list {:?} tags {:?}",
                        EXAMPLES[case.example].0,
                        case.example,
                        case.placement,
                        &h.t[..h.count as usize],
                        &h.tag[..h.count as usize]
                    )
                };
                // (a) order and parity
                if closed && j.start_inside.is_none() {
                    tally.start_unsure += 1;
                }
                match check_order_and_parity(&h, closed, bounded, j.start_inside) {
                    Ok(checked) => tally.parity_checked += usize::from(checked),
                    Err(e) => tally.failures.push(name(&e)),
                }
                tally.full_lists += usize::from(h.count as usize == MAX_SHAPE_HITS);
                // (c) the reference, on robust rays
                if !j.has_reference {
                    continue;
                }
                let Some(expected) = j.crossings else {
                    tally.not_robust += 1;
                    continue;
                };
                tally.robust += 1;
                let n = expected.len().min(MAX_SHAPE_HITS);
                if h.count as usize != n {
                    tally.failures.push(name(&format!("the reference has {} crossings: {expected:?}", expected.len())));
                    continue;
                }
                for (k, ((t, kind), tol)) in expected.iter().take(n).enumerate() {
                    let err = (f64::from(h.t[k]) - t).abs();
                    tally.crossings_compared += 1;
                    tally.max_rel = tally.max_rel.max(err / t);
                    if err / tol > tally.max_over_tol {
                        tally.max_over_tol = err / tol;
                        tally.worst = format!(
                            "placement {} (offset {:.1e}, shear factor {:.1e}) ray {i}: t {} reference {t} tolerance {tol:.2e} world error {:.2e}",
                            case.placement,
                            case.offset,
                            shear_factor(&case.object.world_from_object),
                            h.t[k],
                            j.error
                        );
                    }
                    if err > *tol || kind.is_some_and(|kind| kind != tag_kind(h.tag[k])) {
                        tally
                            .failures
                            .push(name(&format!("crossing {k}: reference t {t} kind {kind:?}, tolerance {tol:e}")));
                    }
                }
            }
        }
        // (b) the closest hit through the BVH against every list's first entry
        for case in &of_kind {
            for ray in &case.rays {
                closest_checked += 1;
                let hit = closest_hit(&data, ray, T_FAR);
                let mut best = (T_FAR, NO_PRIMITIVE);
                for (p, prim) in data.primitives.iter().enumerate() {
                    let h = intersect_primitive(prim, &data.shape_data, ray);
                    if h.count > 0 && h.t[0] < best.0 {
                        best = (h.t[0], p as u32);
                    }
                }
                let tie = best.1 != hit.prim
                    && data.primitives.iter().any(|p| {
                        let h = intersect_primitive(p, &data.shape_data, ray);
                        h.count > 0 && h.t[0] == best.0
                    });
                if hit.t.min(T_FAR) != best.0 || (hit.prim != best.1 && !tie) {
                    closest_failures.push(format!(
                        "{} {ray:?}: closest hit {} at {}, lists' nearest {} at {}",
                        registered.def.name, hit.prim, hit.t, best.1, best.0
                    ));
                }
            }
        }
    }
    let mut failures = 0;
    for (example, t) in tallies.iter().enumerate() {
        eprintln!(
            "FIGURE transform props {} #{example}: rays={} from_inside={} start_unsure={} parity_checked={} full_lists={} \
             robust={} not_robust={} crossings_compared={} max_rel_t_err={:.2e} max_err_over_tol={:.3} failures={}",
            EXAMPLES[example].0,
            t.rays,
            t.from_inside,
            t.start_unsure,
            t.parity_checked,
            t.full_lists,
            t.robust,
            t.not_robust,
            t.crossings_compared,
            t.max_rel,
            t.max_over_tol,
            t.failures.len()
        );
        if !t.worst.is_empty() {
            eprintln!("  worst: {}", t.worst);
        }
        for f in t.failures.iter().take(5) {
            eprintln!("  {f}");
        }
        failures += t.failures.len();
    }
    for f in closest_failures.iter().take(10) {
        eprintln!("  closest hit: {f}");
    }
    let total: usize = tallies.iter().map(|t| t.rays).sum();
    eprintln!(
        "FIGURE transform props: rays={total} closest_hit_checked={closest_checked} failures={failures} closest_failures={} in {:.1} s",
        closest_failures.len(),
        started.elapsed().as_secs_f64()
    );
    assert_eq!(failures, 0, "hit lists that break order, parity or the reference (listed above)");
    assert!(closest_failures.is_empty(), "closest hits that are not the lists' nearest (listed above)");
    for (example, t) in tallies.iter().enumerate() {
        let (name, _) = EXAMPLES[example];
        assert!(t.rays >= PLACEMENTS * RAYS_OUTSIDE, "{name} #{example}: {} rays", t.rays);
        if t.robust + t.not_robust > 0 {
            assert!(t.robust * 2 > t.rays, "{name} #{example}: only {} of {} rays robust", t.robust, t.rays);
        }
    }
}

/// The index of `object`'s record among `primitives`.
fn find_record(primitives: &[PrimitiveRecord], object: &Object) -> usize {
    let w = object.world_from_object.as_mat4();
    primitives
        .iter()
        .position(|p| p.kind == object.shape.kind && p.world_from_object == w)
        .expect("the object's record")
}

/// A CSG tree of placed solids, with its rays.
struct CsgCase {
    /// Its `[[object]]` tables.
    toml: String,
    /// What it is, for messages: the operations and the leaves' examples.
    label: String,
    /// The tree as validation placed it.
    root: CsgNode,
    /// Its rays.
    rays: Vec<Ray>,
    /// Whether it is one of the [`GPU_CSG_TREES`].
    gpu: bool,
}

/// The f64 reference of a CSG tree: its leaves' references and placements.
enum RefTree {
    Leaf(Box<Reference>, DMat4),
    Node(CsgOp, Vec<RefTree>),
}

impl RefTree {
    fn of(node: &CsgNode) -> RefTree {
        match node {
            CsgNode::Leaf(o) => RefTree::Leaf(Box::new(reference(&o.shape)), o.world_from_object.inverse()),
            CsgNode::Node { op, children } => RefTree::Node(*op, children.iter().map(RefTree::of).collect()),
        }
    }

    /// Whether the world point `p` is inside the tree's solid.
    fn inside(&self, p: DVec3) -> bool {
        match self {
            RefTree::Leaf(re, object_from_world) => re.inside(object_from_world.transform_point3(p)),
            RefTree::Node(op, children) => {
                let mut inside = children.iter().map(|c| c.inside(p));
                match op {
                    CsgOp::Union | CsgOp::Merge => inside.any(|x| x),
                    CsgOp::Intersection => inside.all(|x| x),
                    CsgOp::Difference => inside.next().unwrap_or(false) && !inside.any(|x| x),
                }
            }
        }
    }

    /// Every leaf's crossings of the world ray (`None` if a leaf has no
    /// reference of them).
    fn candidates(&self, o: DVec3, d: DVec3, out: &mut Vec<f64>) -> Option<()> {
        match self {
            RefTree::Leaf(re, m) => {
                out.extend(re.crossings(m.transform_point3(o), m.transform_vector3(d))?.iter().map(|c| c.0));
            }
            RefTree::Node(_, children) => {
                for c in children {
                    c.candidates(o, d, out)?;
                }
            }
        }
        Some(())
    }

    /// The tree's crossings of the world ray: the leaves' crossings where
    /// the inside of the tree changes.
    fn crossings(&self, o: DVec3, d: DVec3) -> Option<Vec<Crossing>> {
        let mut candidates = Vec::new();
        self.candidates(o, d, &mut candidates)?;
        Some(solid_crossings(&candidates, o, d, |p| self.inside(p)))
    }

    /// Whether two of the leaves' crossings ahead lie within 4
    /// `CSG_EPSILON` of the farther one's t: where `csg_combine` may drop a
    /// sliver (or close a merge's gap) by design, at any node.
    fn thin(&self, o: DVec3, d: DVec3) -> bool {
        let mut candidates = Vec::new();
        if self.candidates(o, d, &mut candidates).is_none() {
            return false;
        }
        candidates.retain(|t| *t > 0.0);
        candidates.sort_by(f64::total_cmp);
        candidates.windows(2).any(|w| w[1] - w[0] <= 4.0 * f64::from(CSG_EPSILON) * w[1])
    }

    fn has_union(&self) -> bool {
        match self {
            RefTree::Leaf(..) => false,
            RefTree::Node(op, children) => *op == CsgOp::Union || children.iter().any(RefTree::has_union),
        }
    }
}

/// The leaves of a tree, in order.
fn leaves(node: &CsgNode) -> Vec<&Object> {
    match node {
        CsgNode::Leaf(o) => vec![o],
        CsgNode::Node { children, .. } => children.iter().flat_map(leaves).collect(),
    }
}

/// The world box holding every leaf's world box: centre, diagonal, and the
/// largest shear factor of the leaves' placements.
fn tree_box(root: &CsgNode) -> (DVec3, f64, f64) {
    let (mut lo, mut hi, mut kappa) = (DVec3::INFINITY, DVec3::NEG_INFINITY, 1.0f64);
    for leaf in leaves(root) {
        let (c, diagonal, _, _) = world_box(leaf);
        lo = lo.min(c - DVec3::splat(diagonal / 2.0));
        hi = hi.max(c + DVec3::splat(diagonal / 2.0));
        kappa = kappa.max(shear_factor(&leaf.world_from_object));
    }
    ((lo + hi) * 0.5, (hi - lo).length(), kappa)
}

/// A leaf's placement inside its tree: scales within a factor of 10^0.8
/// of each other, a random rotation, a shift within 0.6 of the tree's
/// centre.
fn leaf_transform(rng: &mut Rng) -> String {
    let scale = DVec3::new(log_uniform(rng, -0.4, 0.4), log_uniform(rng, -0.4, 0.4), log_uniform(rng, -0.4, 0.4));
    let shift = rng.in_cube(0.6).as_dvec3();
    format!(
        "[{{ scale = {} }}, {}, {{ translate = {} }}]",
        toml3(scale),
        toml_matrix(&random_rotation(rng)),
        toml3(shift)
    )
}

/// Random CSG trees of the closed bounded examples: `op(A, B)` with op an
/// intersection, difference or merge, or such an op of a leaf and an inner
/// node (a union half of the time) of two leaves, either way round. The
/// leaves get [`leaf_transform`]s and the root a sheared
/// [`random_placement`] (a leaf's rotation under the root's non-uniform
/// scale shears it anyway) with a ratio of scales up to 10^3: with the
/// leaves' 10^0.8 that keeps every leaf's placement below the 10^4 at which
/// validation refuses a needle (two small axes: a determinant of 10^-8 of
/// the cube of the largest entry) as singular.
fn csg_cases() -> &'static [CsgCase] {
    static CASES: OnceLock<Vec<CsgCase>> = OnceLock::new();
    CASES.get_or_init(|| {
        let all: Vec<usize> = (0..EXAMPLES.len())
            .filter(|&e| {
                let shape = &cases()[e * PLACEMENTS].object.shape;
                shape.is_closed() && shape.bounds().is_some()
            })
            .collect();
        let few: Vec<usize> = all.iter().copied().filter(|&e| GPU_CSG_LEAVES.contains(&EXAMPLES[e].0)).collect();
        let mut rng = Rng(77);
        let mut out = Vec::new();
        for n in 0..CSG_TREES + GPU_CSG_TREES {
            let (solids, gpu) = if n < CSG_TREES { (&all, false) } else { (&few, true) };
            let ops = ["intersection", "difference", "merge"];
            let outer = ops[rng.below(3)];
            let leaf = |rng: &mut Rng, table: &str| {
                let e = solids[rng.below(solids.len())];
                let (name, keys) = EXAMPLES[e];
                (object_toml(table, name, keys, &leaf_transform(rng)), name)
            };
            let (transform, _) = random_placement(&mut rng, true, 3.0);
            let mut toml = format!("[[object]]\ntype = \"{outer}\"\ntransform = {transform}\n");
            let label = if rng.below(2) == 0 {
                let (a, an) = leaf(&mut rng, "object.children");
                let (b, bn) = leaf(&mut rng, "object.children");
                toml += &(a + &b);
                format!("{outer}({an}, {bn})")
            } else {
                let inner = if rng.below(2) == 0 { "union" } else { ops[rng.below(3)] };
                let (a, an) = leaf(&mut rng, "object.children.children");
                let (b, bn) = leaf(&mut rng, "object.children.children");
                let (c, cn) = leaf(&mut rng, "object.children");
                let node = format!("[[object.children]]\ntype = \"{inner}\"\n{a}{b}");
                if rng.below(2) == 0 {
                    toml += &(node + &c);
                    format!("{outer}({inner}({an}, {bn}), {cn})")
                } else {
                    toml += &(c + &node);
                    format!("{outer}({cn}, {inner}({an}, {bn}))")
                }
            };
            let root = scene_of(&[&toml]).csg.remove(0).root;
            let tree = RefTree::of(&root);
            // Rays from outside every leaf's world box at a point of a leaf's
            // object box, and from points inside the tree's solid
            let all = leaves(&root);
            let (_, diagonal, _) = tree_box(&root);
            let mut rays = Vec::new();
            for _ in 0..CSG_RAYS_OUTSIDE {
                let o = all[rng.below(all.len())];
                let (_, _, lo, hi) = world_box(o);
                let target = o.world_from_object.transform_point3(in_box(&mut rng, lo, hi));
                let dir = rng.direction().as_dvec3().normalize();
                rays.push(world_ray(target - dir * diagonal * (1.5 + 2.5 * f64::from(rng.unit())), dir));
            }
            let mut found = 0;
            for _ in 0..50 * CSG_RAYS_INSIDE {
                if found == CSG_RAYS_INSIDE {
                    break;
                }
                let o = all[rng.below(all.len())];
                let (_, _, lo, hi) = world_box(o);
                let p = o.world_from_object.transform_point3(in_box(&mut rng, lo, hi));
                if tree.inside(p) {
                    rays.push(world_ray(p, rng.direction().as_dvec3().normalize()));
                    found += 1;
                }
            }
            out.push(CsgCase { toml, label, root, rays, gpu });
        }
        out
    })
}

/// The interval list of CSG root `root` along `ray`, run as
/// `csg::intersect_csg` runs its program, and whether any leaf's hit list
/// was full (so that it may have dropped crossings).
fn csg_list(data: &SceneData, root: &PrimitiveRecord, ray: &Ray) -> (Vec<(f32, u32, u32)>, bool) {
    let base = root.data_offset as usize;
    let n = data.shape_data[base].x as usize;
    let mut s = CsgStack::default();
    let (mut sp, mut full) = (0usize, false);
    for k in 0..n {
        let ins = data.shape_data[base + 1 + k];
        if ins.x as u32 == CSG_LEAF {
            let leaf = ins.y as u32;
            let hits = intersect_primitive(&data.primitives[leaf as usize], &data.shape_data, ray);
            full |= hits.count as usize == MAX_SHAPE_HITS;
            leaf_intervals(&mut s, sp, &hits, leaf);
            sp += 1;
        } else {
            csg_combine(&mut s, sp - 2, sp - 1, ins.x as u32);
            sp -= 1;
        }
    }
    assert_eq!(sp, 1, "the program leaves one list");
    ((0..s.count[0] as usize).map(|i| (s.t[i], s.prim[i], s.tag[i])).collect(), full)
}

/// Checks a CSG result list: boundaries in increasing t, intervals of
/// positive length, ends no surface owns only at 0 (first) and `T_FAR`
/// (last), and, without a union (which splits its intervals at inner
/// surfaces), each owned boundary opening an interval exactly when it
/// enters (flipped: leaves) the surface it lies on.
fn check_csg_list(list: &[(f32, u32, u32)], union: bool) -> Result<(), String> {
    if list.len() % 2 != 0 {
        return Err(format!("{} boundaries", list.len()));
    }
    for (i, &(t, prim, tag)) in list.iter().enumerate() {
        if i > 0 && t < list[i - 1].0 {
            return Err("boundaries out of order".to_owned());
        }
        if i % 2 == 1 && t <= list[i - 1].0 {
            return Err(format!("interval {} is empty", i / 2));
        }
        if prim == NO_PRIMITIVE {
            let start = i == 0 && t == 0.0;
            let end = i == list.len() - 1 && t == T_FAR;
            if !start && !end {
                return Err(format!("boundary {i} at {t} has no surface"));
            }
        } else if !union {
            let enters = (tag_kind(tag) == HIT_ENTER) != (tag & HIT_FLIP != 0);
            if enters != (i % 2 == 0) {
                return Err(format!(
                    "boundary {i} {} an interval with tag {tag:#x}",
                    if i % 2 == 0 { "opens" } else { "closes" }
                ));
            }
        }
    }
    Ok(())
}

#[test]
fn csg_of_placed_solids_keeps_order_and_parity() {
    let started = std::time::Instant::now();
    let (mut rays, mut parity_checked, mut start_unsure, mut full, mut robust, mut not_robust) = (0, 0, 0, 0, 0, 0);
    let (mut slivers, mut compared, mut max_over_tol, mut no_reference) = (0, 0, 0f64, 0);
    let mut failures = Vec::new();
    for (n, case) in csg_cases().iter().enumerate() {
        let data = SceneData::new(&scene_of(&[&case.toml]));
        let root = &data.primitives[0];
        let tree = RefTree::of(&case.root);
        let union = tree.has_union();
        let inside = |p: DVec3| tree.inside(p);
        let crossings = |o: DVec3, d: DVec3| tree.crossings(o, d);
        let frame = tree_box(&case.root);
        let placements: Vec<DMat4> = leaves(&case.root).iter().map(|o| o.world_from_object).collect();
        for (i, ray) in case.rays.iter().enumerate() {
            rays += 1;
            let name = |what: &str| format!("tree {n} {} ray {i} {ray:?}: {what}", case.label);
            let (list, was_full) = csg_list(&data, root, ray);
            if let Err(e) = check_csg_list(&list, union) {
                failures.push(name(&format!("{e}: {list:?}")));
                continue;
            }
            // The nearest hit is the list's first owned boundary ahead
            let hit = intersect_csg(&data.primitives, &data.shape_data, root, ray);
            let owned: Vec<&(f32, u32, u32)> = list.iter().filter(|b| b.0 > 0.0 && b.1 != NO_PRIMITIVE).collect();
            let first = owned.first().map_or((T_FAR, NO_PRIMITIVE, 0), |b| **b);
            if (hit.t, hit.prim, hit.tag) != first {
                failures.push(name(&format!("intersect_csg gives {hit:?}, the list's first boundary {first:?}")));
            }
            // Parity: owned boundaries ahead, odd exactly from inside
            full += usize::from(was_full);
            let j = judge(&crossings, Some(&inside), frame, &placements, ray);
            match j.start_inside {
                None => start_unsure += 1,
                Some(_) if was_full => {}
                Some(start) => {
                    parity_checked += 1;
                    if owned.len() % 2 != usize::from(start) {
                        failures.push(name(&format!(
                            "{} owned boundaries starting {}: {list:?}",
                            owned.len(),
                            if start { "inside" } else { "outside" }
                        )));
                    }
                }
            }
            // The reference's crossings: all of them without a union, else the first from outside
            if !j.has_reference {
                no_reference += 1;
                continue;
            }
            let Some(expected) = j.crossings else {
                not_robust += 1;
                continue;
            };
            robust += 1;
            if was_full {
                continue;
            }
            if tree.thin(ray.origin.as_dvec3(), ray.direction.as_dvec3()) {
                slivers += 1;
                continue;
            }
            let compare: Vec<(f32, &(Crossing, f64))> = if union {
                if j.start_inside != Some(false) {
                    continue;
                }
                owned.iter().zip(&expected).take(1).map(|(b, e)| (b.0, e)).collect()
            } else {
                if owned.len() != expected.len() {
                    failures.push(name(&format!(
                        "the reference has {} crossings: {expected:?}; list {list:?}",
                        expected.len()
                    )));
                    continue;
                }
                owned.iter().zip(&expected).map(|(b, e)| (b.0, e)).collect()
            };
            if union && owned.is_empty() != expected.is_empty() {
                failures.push(name(&format!(
                    "the reference has {} crossings: {expected:?}; list {list:?}",
                    expected.len()
                )));
            }
            for (t, ((t_ref, _), tol)) in compare {
                compared += 1;
                let err = (f64::from(t) - t_ref).abs();
                max_over_tol = max_over_tol.max(err / tol);
                if err > *tol {
                    failures.push(name(&format!("boundary at {t}, reference {t_ref}, tolerance {tol:e}")));
                }
            }
        }
    }
    for f in failures.iter().take(10) {
        eprintln!("  {f}");
    }
    eprintln!(
        "FIGURE transform props CSG: trees={} rays={rays} start_unsure={start_unsure} parity_checked={parity_checked} \
         full_lists={full} robust={robust} not_robust={not_robust} no_reference={no_reference} slivers={slivers} \
         boundaries_compared={compared} max_err_over_tol={max_over_tol:.3} failures={} in {:.1} s",
        CSG_TREES + GPU_CSG_TREES,
        failures.len(),
        started.elapsed().as_secs_f64()
    );
    assert!(failures.is_empty(), "{} CSG rays break order, parity or the reference (listed above)", failures.len());
    assert!(parity_checked * 2 > rays && compared > rays / 8, "too few rays checked");
}

/// How the GPU's nearest hits compared with the CPU's.
#[derive(Default)]
struct Agreement {
    rays: usize,
    hits: usize,
    /// Per kind: hits, how many differ in t by more than [`MAX_ULPS`], the
    /// most ulps, and the ray with the most.
    per_kind: BTreeMap<u32, (usize, usize, u32, String)>,
    /// Rays that differ in what they hit, or (for a kind of
    /// [`BUILT_IN_ROUNDING`]) in t by more than it allows.
    other_hit: Vec<String>,
    /// The largest object-space difference in t of a kind of
    /// [`BUILT_IN_ROUNDING`], as a fraction of what it allows.
    built_in_worst: f32,
}

/// The most ulps the two paths' t may differ by: the twins perform the same
/// operations in the same order, so only a driver's freedom to fuse a
/// multiply and an add (or to evaluate a built-in differently) separates
/// them.
const MAX_ULPS: u32 = 4;

/// Kinds whose twins call a WGSL built-in that the device need not round as
/// Rust does, so that their t may differ by more than [`MAX_ULPS`]: the
/// kind, the most the two t may then differ by as an object-space distance
/// along the ray (`|t_gpu - t_cpu| |d_object|`; the superellipsoid's is
/// 2^-16 of its size, four times the most measured, 4e-6), and why.
const BUILT_IN_ROUNDING: &[(u32, f32, &str)] = &[(
    SHAPE_SUPERELLIPSOID,
    1.0 / 65_536.0,
    "the superellipsoid's gauge calls pow, which lavapipe does not round as Rust's powf does (7 in 10 \
     results differ), and its root finder turns that into ulps of t",
)];

/// Compares the GPU's nearest hit with the CPU's for every ray.
fn compare_paths(
    gpu: &common::Gpu,
    data: &SceneData,
    rays: &[Ray],
    label: &dyn Fn(usize) -> String,
    out: &mut Agreement,
) {
    let batch = common::ray_batch_for(gpu, data);
    let g = batch.intersect_rays(&gpu.ctx.device, &gpu.ctx.queue, data, rays).expect("GPU ray batch");
    let c = glint::cpu::ray_batch::intersect_rays(data, rays);
    for (i, (g, c)) in g.iter().zip(&c).enumerate() {
        out.rays += 1;
        let kind = |p: u32| {
            if p == NO_PRIMITIVE {
                "nothing".to_owned()
            } else {
                format!("kind {}", data.primitives[p as usize].kind)
            }
        };
        if g.prim != c.prim {
            out.other_hit.push(format!(
                "{} {:?}: GPU hits {} ({}) at {}, CPU {} ({}) at {}",
                label(i),
                rays[i],
                g.prim,
                kind(g.prim),
                g.t,
                c.prim,
                kind(c.prim),
                c.t
            ));
            continue;
        }
        if c.prim == NO_PRIMITIVE {
            continue;
        }
        out.hits += 1;
        let ulps = g.t.to_bits().abs_diff(c.t.to_bits());
        let prim = &data.primitives[c.prim as usize];
        let e = out.per_kind.entry(prim.kind).or_default();
        e.0 += 1;
        e.1 += usize::from(ulps > MAX_ULPS);
        let built_in = BUILT_IN_ROUNDING.iter().find(|k| k.0 == prim.kind).filter(|_| ulps > MAX_ULPS);
        if let Some((_, tol, _)) = built_in {
            let apart = (g.t - c.t).abs() * glint::shapes::object_ray(prim, &rays[i]).1.length();
            out.built_in_worst = out.built_in_worst.max(apart / tol);
            if apart > *tol {
                out.other_hit.push(format!(
                    "{} {:?}: {}, t {} on the GPU and {} on the CPU, {apart:e} apart in object space",
                    label(i),
                    rays[i],
                    kind(c.prim),
                    g.t,
                    c.t
                ));
            }
        }
        if ulps > e.2 {
            e.2 = ulps;
            e.3 = format!("{} {:?}: t {} on the GPU and {} on the CPU, tag {:#x}", label(i), rays[i], g.t, c.t, c.tag);
        }
    }
}

#[test]
fn gpu_and_cpu_agree_ray_by_ray_under_random_placements() {
    let Some(gpu) = common::gpu() else { return };
    let started = std::time::Instant::now();
    let cases = cases();
    let mut agreement = Agreement::default();
    // One scene per placement index, each holding that placement of every example: one pipeline
    for placement in 0..PLACEMENTS {
        let in_scene: Vec<&Case> = cases.iter().filter(|c| c.placement == placement).collect();
        let tables: Vec<&str> = in_scene.iter().map(|c| c.toml.as_str()).collect();
        let data = SceneData::new(&scene_of(&tables));
        let owners: Vec<(&Case, usize)> =
            in_scene.iter().flat_map(|c| (0..c.rays.len()).map(move |i| (*c, i))).collect();
        let rays: Vec<Ray> = in_scene.iter().flat_map(|c| c.rays.iter().copied()).collect();
        let label = |i: usize| {
            let (c, r) = owners[i];
            format!("{} #{} placement {placement} ray {r}", EXAMPLES[c.example].0, c.example)
        };
        compare_paths(gpu, &data, &rays, &label, &mut agreement);
    }
    // The CSG trees of a few kinds in one scene: the second pipeline
    let trees: Vec<&CsgCase> = csg_cases().iter().filter(|c| c.gpu).collect();
    let tables: Vec<&str> = trees.iter().map(|c| c.toml.as_str()).collect();
    let data = SceneData::new(&scene_of(&tables));
    let owners: Vec<(usize, usize)> =
        trees.iter().enumerate().flat_map(|(n, c)| (0..c.rays.len()).map(move |i| (n, i))).collect();
    let rays: Vec<Ray> = trees.iter().flat_map(|c| c.rays.iter().copied()).collect();
    let label = |i: usize| format!("CSG tree {} ({}) ray {}", owners[i].0, trees[owners[i].0].label, owners[i].1);
    compare_paths(gpu, &data, &rays, &label, &mut agreement);
    let mut beyond = 0;
    for (kind, (hits, over, ulps, worst)) in &agreement.per_kind {
        let name = SHAPES[*kind as usize].def.name;
        eprintln!("FIGURE transform props GPU kind {kind} ({name}): hits={hits} beyond_{MAX_ULPS}_ulps={over} max_ulps={ulps}");
        if *over > 0 {
            eprintln!("  worst: {worst}");
        }
        if !BUILT_IN_ROUNDING.iter().any(|k| k.0 == *kind) {
            beyond += over;
        }
    }
    eprintln!(
        "FIGURE transform props GPU built-in rounding: worst difference {:.3} of its allowance",
        agreement.built_in_worst
    );
    for d in agreement.other_hit.iter().take(20) {
        eprintln!("  {d}");
    }
    eprintln!(
        "FIGURE transform props GPU vs CPU: rays={} hits={} other_hit={} beyond_{MAX_ULPS}_ulps={beyond} in {:.1} s",
        agreement.rays,
        agreement.hits,
        agreement.other_hit.len(),
        started.elapsed().as_secs_f64()
    );
    assert!(agreement.hits * 3 > agreement.rays, "only {} of {} rays hit", agreement.hits, agreement.rays);
    assert!(
        agreement.other_hit.is_empty(),
        "{} rays hit different primitives, or differ beyond a built-in's allowance (listed above)",
        agreement.other_hit.len()
    );
    assert_eq!(beyond, 0, "hits whose t differ by more than {MAX_ULPS} ulps (listed above)");
}
