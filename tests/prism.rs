//! The prism in f32 against the f64 reference (`glint::testing::prism`) on
//! dense ray grids from the viewpoints where its crossing count could fail:
//! straight down the sweep axis (onto the caps, in rows through the
//! outline's joints, where the vertical ray's half-line test passes
//! exactly through them) and a camera above looking down it, level rays
//! exactly through every joint (and an ulp, 10^-6 and 10^-4 beside it),
//! level rays tangent to the outline at points of every segment (along the
//! wall, for a straight one), rays in the planes of the walls (oblique, and
//! vertical beside them), rays across the rims where the walls meet the
//! caps, a grazing camera just above the top cap, a camera inside the
//! solid and one 10^3 sizes away; for a prism of each spline kind: a
//! linear star with a hole, a quadratic outline (kinked at its joints),
//! a cubic (Catmull-Rom) outline with a hole, Bezier loops with a cusp, an
//! inflection and a hole, and the quadratic one open.
//!
//! Every ray is compared with the reference. The margin that decides which
//! rays may legitimately go either way is the ray's distance from a change
//! of topology, the reference's `margin`: how near its projected line
//! comes to a turn of the outline (a tangency, a joint where the outline
//! turns back across it, a wall it runs along), how near it crosses a wall
//! at a rim, how near its origin is to a crossing, and for a vertical ray
//! the distance of its `(x, z)` from the outline. A ray farther than
//! `MARGIN` from all of them, whose crossings lie farther apart than f32's
//! `t` can resolve, is *robust*: the f32 routine must find exactly the
//! reference's crossings (the first four: their number and kinds, cap or
//! wall), each within `T_TOL` (plus the position tolerance over the sine of
//! its angle to the surface), its point on the wall it names and its
//! normal within `N_TOL` of the reference's there. Of the
//! other rays, one that reaches deeper than `MARGIN` into the solid must
//! still be hit (no holes), one the reference misses must not be hit at a
//! point farther than `MARGIN` from the surface (no speckles), and every
//! hit must lie within `T_TOL` of the surface.
//!
//! Where a GPU is present the same grids also go through the GPU's
//! ray-batch kernel (the WGSL twin, with the device's own rounding), and
//! its nearest hits are held to the same rules.

mod common;

use glam::{DVec2, DVec3, Vec3};
use glint::math::Ray;
use glint::shapes::prism::intersect_prism;
use glint::shapes::prism::prism_surface;
use glint::shapes::{data_of, tag_kind, tag_part, HitList, FLAG_OPEN, HIT_ENTER, HIT_OPEN, MAX_SHAPE_HITS};
use glint::shared::NO_PRIMITIVE;
use glint::testing::prism::{OracleHit, OracleTrace, PrismOracle};
use glint::testing::Rng;
use rayon::prelude::*;

/// Rays closer than this to a change of topology (see the module doc) may
/// go either way, in units of the prism's size: 2^-17, about 60 f32 ulps
/// at the size, above the f32 rounding of the control points' sides of the
/// ray (a few ulps of the size) and of the shifted ray origin, far below a
/// pixel.
const MARGIN: f64 = 1.0 / 131_072.0;

/// Tolerance on each crossing's position along the ray, in units of the
/// prism's size: `T_TOL`, plus `POS_TOL / sin a` for a crossing at the
/// angle `a` to the surface (a wall placed `POS_TOL` off across the ray
/// moves its crossing that much along it), plus 4 ulps of t for the
/// distant camera.
const T_TOL: f64 = 1e-4;

/// How far across itself f32 may place a wall or a cap, in units of the
/// prism's size: 2^-20, 8 ulps at the size (the sides of the control
/// points are differences of coordinates of about the size, rounded twice).
const POS_TOL: f64 = 1.0 / 1_048_576.0;

/// Tolerance on each robust crossing's normal, in radians, against the
/// reference's normal of the same wall at the nearest point to the f32 hit
/// point (so that it checks the surface record, not again the hit's t).
const N_TOL: f64 = 1e-4;

/// The grid is 320 x 320 rays.
const N: usize = 320;

/// A prism under test, as the scene file gives it.
#[derive(Clone, Debug)]
struct Prism {
    name: &'static str,
    spline: &'static str,
    points: Vec<[f64; 2]>,
    heights: [f64; 2],
    open: bool,
}

/// POV-Ray's points for a closed loop through the knots `k`: the loop
/// closed, with a control point before it (quadratic, cubic) and after it
/// (cubic).
fn spline_loop(spline: &str, k: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let m = k.len();
    let closed = (0..=m).map(|i| k[i % m]);
    match spline {
        "quadratic" => std::iter::once(k[m - 1]).chain(closed).collect(),
        "cubic" => std::iter::once(k[m - 1]).chain(closed).chain(std::iter::once(k[1])).collect(),
        _ => closed.collect(),
    }
}

/// A five-pointed star (radii 1 and 0.45) with a diamond hole wound the
/// other way: straight walls, corners turning back for most directions.
fn star() -> Prism {
    let mut points: Vec<[f64; 2]> = (0..10)
        .map(|i| {
            let a = std::f64::consts::TAU * f64::from(i) / 10.0 + 0.1;
            let r = if i % 2 == 0 { 1.0 } else { 0.45 };
            [r * a.cos(), r * a.sin()]
        })
        .collect();
    points.push(points[0]);
    points.extend(spline_loop("linear", &[[0.22, 0.0], [0.0, -0.2], [-0.24, 0.0], [0.0, 0.21]]));
    Prism { name: "linear star with a hole", spline: "linear", points, heights: [-0.4, 0.6], open: false }
}

/// A quadratic outline through six knots, with a concave bay: POV-Ray's
/// quadratic spline is continuous but kinked at its joints.
fn blob(open: bool) -> Prism {
    let knots = [[1.0, 0.0], [0.5, 0.8], [-0.3, 0.45], [-1.0, 0.7], [-0.8, -0.6], [0.3, -0.9]];
    Prism {
        name: if open { "open quadratic" } else { "quadratic" },
        spline: "quadratic",
        points: spline_loop("quadratic", &knots),
        heights: [-0.5, 0.25],
        open,
    }
}

/// A Catmull-Rom outline of seven knots with a four-knot hole.
fn cubic_ring() -> Prism {
    let outer = [[1.0, 0.1], [0.6, 0.9], [-0.2, 0.7], [-0.9, 0.8], [-1.0, -0.3], [-0.1, -0.5], [0.5, -1.0]];
    let hole = [[0.3, 0.0], [0.0, 0.35], [-0.4, 0.1], [-0.1, -0.25]];
    let mut points = spline_loop("cubic", &outer);
    points.extend(spline_loop("cubic", &hole));
    Prism { name: "cubic with a hole", spline: "cubic", points, heights: [-0.6, 0.6], open: false }
}

/// Bezier loops: an outer one whose segments have an inflection (an S
/// between (-1, -1) and (1, -1)) and handles on their end points (cusps of
/// the parameterisation at two corners), and a round hole of four arcs.
fn bezier() -> Prism {
    let mut points = vec![
        [-1.0, -1.0],
        [-0.3, -1.6],
        [0.3, -0.4],
        [1.0, -1.0],
        [1.0, -1.0],
        [1.0, -1.0],
        [1.6, 0.8],
        [1.0, 1.0],
        [1.0, 1.0],
        [0.5, 0.2],
        [-0.5, 1.8],
        [-1.0, 1.0],
        [-1.0, 1.0],
        [-1.5, 0.3],
        [-1.0, -1.0],
        [-1.0, -1.0],
    ];
    // A circle of radius 0.3 about (0.1, 0.1), by the usual four arcs
    let (c, r, k) = ([0.1, 0.1], 0.3, 0.552_284_75);
    for q in 0..4 {
        let a = std::f64::consts::FRAC_PI_2 * f64::from(q);
        let (p0, p1) = ([a.cos(), a.sin()], [-a.sin(), a.cos()]);
        let at = |u: [f64; 2], v: [f64; 2]| [c[0] + r * (u[0] + v[0]), c[1] + r * (u[1] + v[1])];
        points.extend([
            at(p0, [0.0, 0.0]),
            at(p0, [k * p1[0], k * p1[1]]),
            at(p1, [k * p0[0], k * p0[1]]),
            at(p1, [0.0, 0.0]),
        ]);
    }
    Prism { name: "bezier with a cusp and a hole", spline: "bezier", points, heights: [0.1, 0.9], open: false }
}

/// Every prism under test.
fn prisms() -> Vec<Prism> {
    vec![star(), blob(false), cubic_ring(), bezier(), blob(true)]
}

/// The prism's scene (its placement is the identity, so world and object
/// space coincide).
fn scene_source(p: &Prism) -> String {
    let points: Vec<String> = p.points.iter().map(|[x, z]| format!("[{x:?}, {z:?}]")).collect();
    format!(
        "[camera]\n[[object]]\ntype = \"prism\"\nspline = \"{}\"\nheight1 = {:?}\nheight2 = {:?}\nopen = {}\npoints = [{}]\n",
        p.spline,
        p.heights[0],
        p.heights[1],
        p.open,
        points.join(", ")
    )
}

/// A prism as the scene builds it: the records both routines read, and the
/// reference of exactly those.
struct Built {
    data: glint::scene::build::SceneData,
    re: PrismOracle,
}

impl Built {
    fn new(p: &Prism) -> Built {
        let scene = common::parse(&scene_source(p));
        let (data, _) = common::build(&scene, 16, 16, 1);
        assert_eq!(data.primitives.len(), 1);
        let prim = &data.primitives[0];
        assert_eq!(prim.object_from_world, glam::Mat4::IDENTITY, "a prism is placed by the identity");
        let re = PrismOracle::from_records(prim.params, prim.flags & FLAG_OPEN != 0, data_of(prim, &data.shape_data));
        Built { data, re }
    }

    /// The f32 routine's hits of the ray.
    fn hits(&self, o: Vec3, d: Vec3) -> HitList {
        let prim = &self.data.primitives[0];
        intersect_prism(o, d, prim.params, prim.flags, data_of(prim, &self.data.shape_data))
    }

    /// The f32 surface record's unit normal of a hit.
    fn normal(&self, p: Vec3, part: u32) -> DVec3 {
        let prim = &self.data.primitives[0];
        prism_surface(p, part, prim.params, data_of(prim, &self.data.shape_data)).n.as_dvec3().normalize()
    }
}

/// The prism's size: the larger of half its outline's diagonal and half
/// its height.
fn size(re: &PrismOracle) -> f64 {
    (0.5 * re.size()).max(0.5 * (re.h2 - re.h1))
}

/// The box of the outline's control points in xz (the curves lie in it).
fn outline_box(re: &PrismOracle) -> (DVec2, DVec2) {
    re.segments.iter().flatten().fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)))
}

/// The unit tangent of segment `j` at `s`; where the derivative vanishes
/// (a handle on its end point), the direction the curve leaves in.
fn tangent(re: &PrismOracle, j: usize, s: f64) -> DVec2 {
    let t = re.at(j, s).1;
    if t.length() > 1e-9 {
        return t.normalize();
    }
    let b = &re.segments[j];
    let towards = if s < 0.5 { b[2] - b[0] } else { b[3] - b[1] };
    towards.normalize()
}

/// The unit normal of segment `j` at `s`, pointing out of the outline.
fn outward(re: &PrismOracle, j: usize, s: f64) -> DVec2 {
    let t = tangent(re, j, s);
    let n = DVec2::new(t.y, -t.x);
    if re.inside_outline(re.at(j, s).0 + 1e-4 * n) {
        -n
    } else {
        n
    }
}

/// A signed offset for column `i` of `N`: log-spaced from `10^-2` at the
/// edges to `10^-7` at the centre, negative on the left, in units of `scale`.
fn offset(i: usize, scale: f64) -> f64 {
    let x = (i as f64 + 0.5) / N as f64 * 2.0 - 1.0;
    x.signum() * 1e-2 * 10f64.powf(-5.0 * (1.0 - x.abs())) * scale
}

/// The joints' positions (each segment's first point), as stored.
fn joints(re: &PrismOracle) -> Vec<DVec2> {
    re.segments.iter().map(|b| b[0]).collect()
}

/// Where the rays of a configuration come from.
#[derive(Clone, Copy, Debug)]
enum View {
    /// Vertical rays straight down onto the caps, every other row at the
    /// `z` of a joint (exactly, or an ulp either side), the columns across
    /// the outline's width.
    Down,
    /// A camera on the sweep axis above the top cap, 3 sizes away, framing
    /// the outline: rays nearly along the axis, through both caps.
    Axis,
    /// Level rays exactly through a joint along x or z (or diagonally, to
    /// within rounding), or offset from it by an ulp, 10^-6 or 10^-4 of the
    /// size, a joint, way and offset drawn per row; the columns at heights
    /// across the slab and just beyond.
    Joints,
    /// Level rays tangent to the outline at points of every segment and at
    /// the joints (along the wall, for a straight segment), the columns
    /// offset along the normal by 10^-7 to 10^-2 of the size, either side.
    Tangent,
    /// Rays in the plane of a wall, offset from it as `Tangent`, climbing
    /// or falling at 20 or 60 degrees, or vertical.
    Walls,
    /// Rays across the rims, through points on a diagonal through the edge
    /// between a wall and a cap (offset as `Tangent`), from outside at
    /// various elevations and azimuths.
    Rim,
    /// A camera 4 degrees above the top cap's plane, 4 sizes away.
    Grazing,
    /// A camera inside the solid (or, open, inside the outline), a fisheye
    /// grid of every direction around it.
    Inside,
    /// A camera 10^3 sizes away, obliquely above.
    Far,
}

/// The f32 value one bit from `x`, away from 0 (`side` 1) or towards it
/// (-1); beside 0, the smallest subnormals.
fn beside(x: f32, side: i32) -> f32 {
    if x == 0.0 {
        return f32::from_bits(1) * side as f32;
    }
    f32::from_bits(x.to_bits().wrapping_add_signed(side))
}

/// The f32 rays of a view: origin and direction per grid cell.
#[expect(
    clippy::cast_possible_truncation,
    reason = "the rays are rounded to the f32 the routines take; rows number 320"
)]
fn rays(view: View, re: &PrismOracle) -> Vec<(Vec3, Vec3)> {
    let scale = size(re);
    let (lo, hi) = outline_box(re);
    let (centre, half) = ((lo + hi) * 0.5, (hi - lo) * 0.5);
    let (h1, h2) = (re.h1, re.h2);
    let mid = 0.5 * (h1 + h2);
    let cell = |i: usize| (i as f64 + 0.5) / N as f64 * 2.0 - 1.0;
    let segments = re.segments.len();
    // A pinhole grid: eye, and image-plane targets centre + a right + b up
    let pinhole = |eye: DVec3, centre: DVec3, right: DVec3, up: DVec3| {
        let mut v = Vec::with_capacity(N * N);
        for j in 0..N {
            for i in 0..N {
                let target = centre + cell(i) * right + cell(j) * up;
                v.push((eye.as_vec3(), (target - eye).normalize().as_vec3()));
            }
        }
        v
    };
    // A row's height in the slab, spread by the golden ratio
    let row_height = |j: usize| h1 + (h2 - h1) * (0.1 + 0.8 * (j as f64 * 0.618_034).fract());
    let mut v = Vec::with_capacity(N * N);
    match view {
        View::Down => {
            let z_of = |j: usize| {
                if j % 2 == 0 {
                    return (centre.y + 1.05 * half.y * cell(j)) as f32;
                }
                let z = joints(re)[(j / 2) % segments].y as f32;
                match (j / 2 / segments) % 3 {
                    0 => z,
                    1 => beside(z, 1),
                    _ => beside(z, -1),
                }
            };
            for j in 0..N {
                let z = z_of(j);
                for i in 0..N {
                    let x = (centre.x + 1.05 * half.x * cell(i)) as f32;
                    v.push((Vec3::new(x, (h2 + 2.0 * scale) as f32, z), Vec3::NEG_Y));
                }
            }
        }
        View::Axis => {
            let top = DVec3::new(centre.x, h2, centre.y);
            return pinhole(top + DVec3::Y * 3.0 * scale, top, DVec3::X * 1.05 * half.x, DVec3::Z * 1.05 * half.y);
        }
        View::Joints => {
            // Each row draws a joint, a way and an offset across: exact, an ulp
            // (10^-7 diagonally), 10^-6 or 10^-4 of the size, either side
            let offsets = [0.0, 1e-7, -1e-7, 1e-6, -1e-6, 1e-4, -1e-4];
            for j in 0..N {
                let mut draw = Rng(1000 + j as u32);
                let joint = joints(re)[draw.below(segments)];
                let way = draw.below(6);
                let m = draw.below(offsets.len());
                let off = offsets[m] * scale;
                // Along x, along z, or diagonally, either way; the offset across
                let (dir, across) = match way {
                    0 | 1 => (DVec2::X, DVec2::Y),
                    2 | 3 => (DVec2::Y, DVec2::X),
                    _ => (DVec2::ONE.normalize(), DVec2::new(1.0, -1.0).normalize()),
                };
                let dir = if way % 2 == 0 { dir } else { -dir };
                for i in 0..N {
                    let y = h1 - 0.02 * scale + (h2 - h1 + 0.04 * scale) * (i as f64 + 0.5) / N as f64;
                    let o = joint - 3.0 * scale * dir + off * across;
                    let mut o = DVec3::new(o.x, y, o.y).as_vec3();
                    if way < 4 && m < 3 {
                        // Exactly through the joint, or an ulp beside it
                        let (exact, at) = if way < 2 { (&mut o.z, joint.y as f32) } else { (&mut o.x, joint.x as f32) };
                        *exact = [at, beside(at, 1), beside(at, -1)][m];
                    }
                    v.push((o, DVec3::new(dir.x, 0.0, dir.y).as_vec3()));
                }
            }
        }
        View::Tangent => {
            for j in 0..N {
                // Every segment in turn, at its joint and inside
                let params = [0.0, 0.5, 0.13, 0.81, 0.37, 0.66];
                let (seg, s) = (j % segments, params[(j / segments) % params.len()]);
                let (p, t) = (re.at(seg, s).0, tangent(re, seg, s));
                let n = DVec2::new(t.y, -t.x);
                let y = row_height(j);
                for i in 0..N {
                    let o = p + offset(i, scale) * n - 3.0 * scale * t;
                    v.push((DVec3::new(o.x, y, o.y).as_vec3(), DVec3::new(t.x, 0.0, t.y).as_vec3()));
                }
            }
        }
        View::Walls => {
            for j in 0..N {
                let mut draw = Rng(2000 + j as u32);
                let seg = draw.below(segments);
                let s = [0.5, 0.2, 0.8][draw.below(3)];
                let (p, t) = (re.at(seg, s).0, tangent(re, seg, s));
                let n = DVec2::new(t.y, -t.x);
                let e = [90f64, 60.0, 20.0, -20.0, -60.0][draw.below(5)].to_radians();
                let d = if e == std::f64::consts::FRAC_PI_2 {
                    DVec3::NEG_Y
                } else {
                    DVec3::new(t.x * e.cos(), e.sin(), t.y * e.cos())
                };
                for i in 0..N {
                    let q = p + offset(i, scale) * n;
                    let o = DVec3::new(q.x, row_height(j), q.y) - 3.0 * scale * d;
                    v.push((o.as_vec3(), d.as_vec3()));
                }
            }
        }
        View::Rim => {
            for j in 0..N {
                let mut draw = Rng(3000 + j as u32);
                let seg = draw.below(segments);
                let s = [0.5, 0.0, 0.3, 0.7][draw.below(4)];
                let (p, t, out) = (re.at(seg, s).0, tangent(re, seg, s), outward(re, seg, s));
                let (rim, up) = if draw.below(2) == 0 { (h2, 1.0) } else { (h1, -1.0) };
                // Across the edge on one diagonal or the other
                let along_up = if draw.below(2) == 0 { 1.0 } else { -1.0 };
                let elevation = [10f64, 35.0, 70.0][draw.below(3)].to_radians();
                let azimuth = [0f64, 40.0, -40.0][draw.below(3)].to_radians();
                let horizontal = -out * azimuth.cos() + t * azimuth.sin();
                let d =
                    DVec3::new(horizontal.x * elevation.cos(), -up * elevation.sin(), horizontal.y * elevation.cos());
                for i in 0..N {
                    let w = offset(i, scale) * std::f64::consts::FRAC_1_SQRT_2;
                    let q = p + w * out;
                    let target = DVec3::new(q.x, rim + up * along_up * w, q.y);
                    v.push(((target - 3.0 * scale * d).as_vec3(), d.as_vec3()));
                }
            }
        }
        View::Grazing => {
            let a = 4f64.to_radians();
            let forward = DVec3::new(0.0, -a.sin(), -a.cos());
            let up = DVec3::new(0.0, a.cos(), -a.sin());
            let top = DVec3::new(centre.x, h2, centre.y);
            return pinhole(top - 4.0 * scale * forward, top, DVec3::X * 1.1 * half.x, up * 0.6 * scale);
        }
        View::Inside => {
            // The deepest point of a grid over the outline at mid-height (for
            // an open prism: the point inside the outline farthest from it)
            let mut eye = DVec3::new(centre.x, mid, centre.y);
            let mut best = f64::INFINITY;
            for a in 0..24 {
                for b in 0..24 {
                    let q = centre + half * DVec2::new(f64::from(a) / 11.5 - 1.0, f64::from(b) / 11.5 - 1.0);
                    let p = DVec3::new(q.x, mid + 0.01 * scale, q.y);
                    let depth = if re.inside_outline(q) { -re.outline_distance(q) } else { f64::INFINITY };
                    if depth < best {
                        (best, eye) = (depth, p);
                    }
                }
            }
            for j in 0..N {
                let theta = (j as f64 + 0.5) / N as f64 * std::f64::consts::PI;
                for i in 0..N {
                    let phi = (i as f64 + 0.5) / N as f64 * std::f64::consts::TAU;
                    let d = DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin());
                    v.push((eye.as_vec3(), d.as_vec3()));
                }
            }
        }
        View::Far => {
            let forward = -DVec3::new(0.3, 0.5, 1.0).normalize();
            let right = forward.cross(DVec3::Y).normalize();
            let up = right.cross(forward);
            let c = DVec3::new(centre.x, mid, centre.y);
            return pinhole(c - 1e3 * scale * forward, c, right * 1.1 * scale, up * 1.1 * scale);
        }
    }
    v
}

/// Counts of one configuration.
#[derive(Default)]
struct Tally {
    rays: usize,
    hits: usize,
    robust: usize,
    missed: usize,
    false_hits: usize,
    off_surface: usize,
    wrong_lists: usize,
    max_t_err: f64,
    max_n_err: f64,
    /// The GPU's nearest hits, by the same rules (all zero without a GPU).
    gpu_rays: usize,
    gpu_missed: usize,
    gpu_false_hits: usize,
    gpu_off_surface: usize,
    gpu_wrong: usize,
    gpu_max_t_err: f64,
    gpu_max_n_err: f64,
}

impl Tally {
    fn add(&mut self, k: &Tally) {
        self.rays += k.rays;
        self.hits += k.hits;
        self.robust += k.robust;
        self.missed += k.missed;
        self.false_hits += k.false_hits;
        self.off_surface += k.off_surface;
        self.wrong_lists += k.wrong_lists;
        self.max_t_err = self.max_t_err.max(k.max_t_err);
        self.max_n_err = self.max_n_err.max(k.max_n_err);
        self.gpu_rays += k.gpu_rays;
        self.gpu_missed += k.gpu_missed;
        self.gpu_false_hits += k.gpu_false_hits;
        self.gpu_off_surface += k.gpu_off_surface;
        self.gpu_wrong += k.gpu_wrong;
        self.gpu_max_t_err = self.gpu_max_t_err.max(k.gpu_max_t_err);
        self.gpu_max_n_err = self.gpu_max_n_err.max(k.gpu_max_n_err);
    }
}

/// The GPU's nearest hit of a ray: `(t, tag, unit normal)`.
type GpuHit = Option<(f32, u32, DVec3)>;

/// The GPU's nearest hits for the grid (see `common::gpu_grid`): `t`, tag
/// and unit normal.
fn gpu_nearest(rays: &[(Vec3, Vec3)], built: &Built) -> Option<Vec<Option<GpuHit>>> {
    let rays: Vec<Ray> = rays.iter().map(|&(o, d)| Ray::new(o, d)).collect();
    let hits = common::gpu_grid(&built.data, &rays, N)?;
    let hit = |h: glint::shared::BatchHitRecord| {
        (h.prim != NO_PRIMITIVE).then(|| (h.t, h.tag, h.n.truncate().as_dvec3().normalize()))
    };
    Some(hits.into_iter().map(|h| h.map(hit)).collect())
}

/// The tolerance on a crossing's `t` (see `T_TOL`) in units of the size,
/// for the reference crossing `r` of the ray with direction `d`.
fn t_tol(r: &OracleHit, d: DVec3, scale: f64) -> f64 {
    let sin = r.n.dot(d.normalize()).abs().max(1e-30);
    T_TOL + POS_TOL / sin + 4.0 * r.t * d.length() * f64::from(f32::EPSILON) / scale
}

/// The angle between two unit normals.
fn angle(a: DVec3, b: DVec3) -> f64 {
    a.dot(b).clamp(-1.0, 1.0).acos()
}

/// How a hit of the ray `o + t d` (its `t`, part and unit normal `n`)
/// compares with the reference crossing `r`: its error in `t` (in units of
/// the size) and in its normal, and whether it is right: the same class
/// (cap or wall), `t` within its tolerance, and for a wall, the hit point
/// on the wall of the segment its part names (within the same tolerance)
/// and the normal within `N_TOL` of the reference's there, outward (or,
/// `either_way`, up to sign).
fn compare(
    built: &Built,
    o: Vec3,
    d: Vec3,
    hit: (f32, u32, DVec3),
    r: &OracleHit,
    either_way: bool,
) -> (f64, f64, bool) {
    let (t, part, n) = hit;
    let (re, scale, dd) = (&built.re, size(&built.re), d.as_dvec3());
    let tol = t_tol(r, dd, scale);
    let t_err = (f64::from(t) - r.t).abs() * dd.length() / scale;
    let wall = part >= 3;
    if wall == r.cap {
        return (t_err, std::f64::consts::PI, false);
    }
    let (n_ref, on_wall) = if wall {
        let p = (o + t * d).as_dvec3();
        let (s, dist) = re.project(((part - 3) / 2) as usize, DVec2::new(p.x, p.z));
        let n_ref = re.wall_normal(((part - 3) / 2) as usize, s);
        let n_ref = DVec3::new(n_ref.x, 0.0, n_ref.y);
        (if n_ref.dot(r.n) < 0.0 { -n_ref } else { n_ref }, dist <= tol * scale)
    } else {
        (r.n, true)
    };
    let n_err = if either_way { angle(n, n_ref).min(angle(-n, n_ref)) } else { angle(n, n_ref) };
    (t_err, n_err, t_err <= tol && on_wall && n_err < N_TOL)
}

/// Whether the f32 list is the reference's: the same crossings (at most
/// the first four), kinds and parts, each as `compare` holds them (the
/// largest errors go to `max`).
fn same_list(built: &Built, o: Vec3, d: Vec3, h: &HitList, re: &OracleTrace, max: &mut (f64, f64)) -> bool {
    let expected = re.hits.len().min(MAX_SHAPE_HITS);
    if h.count as usize != expected {
        return false;
    }
    re.hits.iter().zip(h.t.iter().zip(h.tag)).all(|(r, (&t, tag))| {
        let part = tag_part(tag);
        let n = built.normal(o + t * d, part);
        let (t_err, n_err, ok) = compare(built, o, d, (t, part, n), r, false);
        max.0 = max.0.max(t_err);
        max.1 = max.1.max(n_err);
        ok && tag_kind(tag) == r.kind
    })
}

/// Whether f32 can order the reference's crossings (the first five): each
/// pair farther apart along the ray than the tolerance on their `t`.
fn resolvable(re: &OracleTrace, d: DVec3, scale: f64) -> bool {
    let hits = &re.hits[..re.hits.len().min(MAX_SHAPE_HITS + 1)];
    hits.windows(2).all(|w| (w[1].t - w[0].t) * d.length() / scale > t_tol(&w[0], d, scale).max(t_tol(&w[1], d, scale)))
}

fn check(view: View, p: &Prism) -> Tally {
    let built = Built::new(p);
    let re = &built.re;
    let scale = size(re);
    let rays = rays(view, re);
    let gpu = gpu_nearest(&rays, &built);
    let tallies: Vec<Tally> = rays
        .par_chunks(N)
        .enumerate()
        .map(|(j, row)| {
            let mut k = Tally::default();
            for (i, &(o, d)) in row.iter().enumerate() {
                let h = built.hits(o, d);
                // The reference sees the f32 ray exactly
                let (od, dd) = (o.as_dvec3(), d.as_dvec3());
                let trace = re.trace(od, dd);
                let robust = trace.margin > MARGIN * scale && resolvable(&trace, dd, scale);
                let ref_hits = !trace.hits.is_empty();
                let deep = !p.open && ref_hits && !robust && re.depth(od, dd, &trace) > MARGIN * scale;
                let away = |t: f32| re.surface_distance(od + f64::from(t) * dd);
                k.rays += 1;
                k.hits += usize::from(ref_hits);
                let report = |what: &str, count: usize| {
                    if count <= 3 {
                        eprintln!("{view:?} {}: {what}: o {o} d {d}: {h:?} vs {trace:?}", p.name);
                    }
                };
                if robust {
                    // Robust: the same crossings, each in place
                    k.robust += 1;
                    let mut max = (k.max_t_err, k.max_n_err);
                    if !same_list(&built, o, d, &h, &trace, &mut max) {
                        k.wrong_lists += 1;
                        report("wrong list", k.wrong_lists);
                    }
                    (k.max_t_err, k.max_n_err) = max;
                    if ref_hits && h.count == 0 {
                        k.missed += 1;
                        report("missed", k.missed);
                    }
                    if !ref_hits && h.count > 0 {
                        k.false_hits += 1;
                        report("false hit", k.false_hits);
                    }
                } else {
                    // Otherwise: no holes, no speckles, every hit on the surface
                    if deep && h.count == 0 {
                        k.missed += 1;
                        report("missed deep", k.missed);
                    }
                    if !ref_hits && h.count > 0 && away(h.t[0]) > MARGIN * scale {
                        k.false_hits += 1;
                        report("false hit away from the surface", k.false_hits);
                    }
                    let tol = |t: f32| T_TOL * scale + 4.0 * f64::from(t) * dd.length() * f64::from(f32::EPSILON);
                    if h.t.iter().take(h.count as usize).any(|&t| away(t) > tol(t)) {
                        k.off_surface += 1;
                        report("hit off the surface", k.off_surface);
                    }
                }
                // The GPU's nearest hit, by the same rules
                let Some(Some(g)) = gpu.as_ref().map(|g| g[j * N + i]) else { continue };
                k.gpu_rays += 1;
                let gpu_report = |what: &str, count: usize| {
                    if count <= 3 {
                        eprintln!("{view:?} {} GPU: {what}: o {o} d {d}: {g:?} vs {trace:?}", p.name);
                    }
                };
                if robust {
                    let ok = match (g, trace.hits.first()) {
                        (Some((t, tag, n)), Some(r)) => {
                            // The renderer turns an open surface's normal to the ray
                            let (t_err, n_err, ok) = compare(&built, o, d, (t, tag_part(tag), n), r, p.open);
                            k.gpu_max_t_err = k.gpu_max_t_err.max(t_err);
                            k.gpu_max_n_err = k.gpu_max_n_err.max(n_err);
                            ok
                        }
                        (None, None) => true,
                        _ => false,
                    };
                    if !ok {
                        k.gpu_wrong += 1;
                        gpu_report("wrong nearest hit", k.gpu_wrong);
                    }
                    k.gpu_missed += usize::from(ref_hits && g.is_none());
                    k.gpu_false_hits += usize::from(!ref_hits && g.is_some());
                } else {
                    if deep && g.is_none() {
                        k.gpu_missed += 1;
                        gpu_report("missed deep", k.gpu_missed);
                    }
                    if let Some((t, _, _)) = g {
                        if !ref_hits && away(t) > MARGIN * scale {
                            k.gpu_false_hits += 1;
                            gpu_report("false hit away from the surface", k.gpu_false_hits);
                        }
                        let tol = T_TOL * scale + 4.0 * f64::from(t) * dd.length() * f64::from(f32::EPSILON);
                        if away(t) > tol {
                            k.gpu_off_surface += 1;
                            gpu_report("hit off the surface", k.gpu_off_surface);
                        }
                    }
                }
            }
            k
        })
        .collect();
    let mut total = Tally::default();
    for k in &tallies {
        total.add(k);
    }
    total
}

fn run(view: View, prisms: &[Prism]) {
    for p in prisms {
        let k = check(view, p);
        eprintln!(
            "FIGURE prism {view:?} {}: rays={} ref_hits={} robust={} misses={} false_hits={} off_surface={} \
             wrong_lists={} max_t_err={:e} max_normal_err={:e}",
            p.name,
            k.rays,
            k.hits,
            k.robust,
            k.missed,
            k.false_hits,
            k.off_surface,
            k.wrong_lists,
            k.max_t_err,
            k.max_n_err
        );
        assert!(k.rays >= 100_000);
        // The grid must actually exercise the shape, mostly with robust rays
        assert!(k.hits > k.rays / 20, "{view:?} {}: only {} of {} rays hit", p.name, k.hits, k.rays);
        assert!(k.robust > k.rays / 4, "{view:?} {}: only {} of {} rays robust", p.name, k.robust, k.rays);
        assert_eq!((k.missed, k.false_hits, k.off_surface, k.wrong_lists), (0, 0, 0, 0), "{view:?} {}", p.name);
        if k.gpu_rays > 0 {
            eprintln!(
                "FIGURE prism {view:?} {} GPU: rays={} misses={} false_hits={} off_surface={} wrong_nearest={} \
                 max_t_err={:e} max_normal_err={:e}",
                p.name,
                k.gpu_rays,
                k.gpu_missed,
                k.gpu_false_hits,
                k.gpu_off_surface,
                k.gpu_wrong,
                k.gpu_max_t_err,
                k.gpu_max_n_err
            );
            assert_eq!(
                (k.gpu_missed, k.gpu_false_hits, k.gpu_off_surface, k.gpu_wrong),
                (0, 0, 0, 0),
                "{view:?} {} on the GPU",
                p.name
            );
        }
    }
}

#[test]
fn straight_down_onto_the_caps() {
    run(View::Down, &prisms()[..4]);
}

#[test]
fn down_the_sweep_axis() {
    run(View::Axis, &prisms());
}

#[test]
fn level_rays_through_the_joints() {
    run(View::Joints, &prisms());
}

#[test]
fn level_rays_tangent_to_the_walls() {
    run(View::Tangent, &prisms());
}

#[test]
fn rays_in_the_planes_of_the_walls() {
    run(View::Walls, &prisms());
}

#[test]
fn rays_across_the_rims() {
    run(View::Rim, &prisms()[..4]);
}

#[test]
fn at_a_grazing_angle_over_the_top_cap() {
    run(View::Grazing, &prisms());
}

#[test]
fn from_inside() {
    run(View::Inside, &prisms());
}

#[test]
fn from_a_thousand_sizes() {
    run(View::Far, &prisms()[..4]);
}

/// The enter and leave tags of every ray of a grid alternate from the
/// state at its origin, whatever its margin: the count along the ray is
/// one count, through joints and rims alike.
#[test]
fn enter_and_leave_alternate_on_every_grid_ray() {
    let mut rays_checked = 0;
    for p in &prisms()[..4] {
        let built = Built::new(p);
        for view in [View::Joints, View::Rim, View::Down] {
            for (o, d) in rays(view, &built.re) {
                let h = built.hits(o, d);
                // The state at the origin, where the reference is sure of it
                let od = o.as_dvec3();
                let depth = built.re.sd(od);
                if depth.abs() < 1e-6 {
                    continue;
                }
                let first = if depth < 0.0 { glint::shapes::HIT_LEAVE } else { HIT_ENTER };
                for i in 0..h.count as usize {
                    let expected = if i % 2 == 0 { first } else { first ^ 1 };
                    assert_eq!(tag_kind(h.tag[i]), expected, "{view:?} {}: o {o} d {d}: {h:?}", p.name);
                }
                if (h.count as usize) < MAX_SHAPE_HITS {
                    assert_eq!(h.count % 2 == 1, depth < 0.0, "{view:?} {}: o {o} d {d}: {h:?}", p.name);
                }
                assert!(h.tag.iter().take(h.count as usize).all(|&t| tag_kind(t) != HIT_OPEN));
                rays_checked += 1;
            }
        }
    }
    eprintln!("FIGURE prism parity on the grids: rays={rays_checked}");
    assert!(rays_checked > 1_000_000);
}

/// The generated program holding the prism (and every other kind) parses
/// and validates with naga, with no device: where there is no GPU, the
/// WGSL twin is still checked.
#[test]
fn the_program_with_the_prism_validates() {
    let src = glint::gpu::shader::source_for(&glint::gpu::shader::ProgramKinds::all());
    glint::gpu::bindings::parse_program(&src).unwrap_or_else(|e| panic!("{e}"));
}
