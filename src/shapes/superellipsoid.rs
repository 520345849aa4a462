//! POV-Ray's superellipsoid (|x|^(2/e) + |z|^(2/e))^(e/n) + |y|^(2/n) = 1
//! with e = `params.x`, n = `params.y`, each in [0.1, 4]. No closed form:
//! a bracketed root finder. Part 0.
//!
//! Twin: `shaders/shapes/superellipsoid.wgsl`.
//!
//! Scene syntax (see `scenes/README.md`):
//! ```toml
//! [[object]]
//! type = "superellipsoid"
//! exponents = [1.0, 1.0]  # [e, n]; [1, 1] is the sphere
//! ```
//!
//! The solid is the inside, where the left side is below 1; it lies in the
//! cube [-1, 1]^3 and touches its faces at their centres. e shapes the
//! horizontal (xz) sections and n the vertical profile: small values are
//! boxy, 1 is round, 2 is flat (`[2, 2]` is the octahedron
//! |x| + |y| + |z| = 1), larger values pinch the faces inward into a star.
//!
//! # The function that is solved
//!
//! With F the left side, the root finder works on the gauge
//! G = F^(n/2) = N_{2/n}(N_{2/e}(|x|, |z|), |y|), where
//! N_k(a, b) = (a^k + b^k)^(1/k). G is positively homogeneous of degree 1
//! (G(s p) = s G(p)), so g = G - 1 behaves like a relative radial distance
//! to the surface whatever the exponents, whereas F grows like |p|^(2/n),
//! which for n = 0.1 is |p|^20: flat inside, steep outside. Each N_k is
//! evaluated with the larger argument factored out,
//! N_k(a, b) = m (1 + (min / m)^k)^(1/k), m = max(a, b), so no power under-
//! or overflows, and every `pow` base is at least `SUPERELLIPSOID_TINY`
//! (WGSL leaves `pow(0, y)` undefined). The same powers give the gradient
//! almost for free: dN/dm = (1 + r^k)^(1/k - 1), dN/dmin = r^(k-1) dN/dm
//! with r = min / m; [`superellipsoid_surface`] takes its normal and its
//! projection onto the surface (one Newton step) from them.
//!
//! # Root finder
//!
//! 1. Clip the ray to the cube by slabs, testing axes the ray runs
//!    parallel to on the origin instead of dividing by zero, and measure the
//!    chord from its start so that distant origins keep their digits.
//! 2. Split the chord where it crosses the planes x = 0, y = 0, z = 0
//!    (where G has kinks, with infinite slopes for exponents above 2) and
//!    x = ±z (the symmetry planes of the sections, where their corners or
//!    grooves are sharpest), so each piece is smooth and keeps the signs of
//!    the coordinates.
//! 3. Sample g and its slope g' on each piece in equal cells: at least 2,
//!    and about `SUPERELLIPSOID_STEPS` = 48 per box diagonal (2 sqrt 3),
//!    with two more samples (at 1/16 and 1/4 of a cell) next to each piece
//!    end on a crease, a coordinate plane whose exponent is above 2: so at
//!    most 48 + 12 + 12 samples per ray.
//! 4. Refine each change of side between two samples by Illinois regula
//!    falsi with a bisection safeguard (at most `SUPERELLIPSOID_REFINE_ITERS`
//!    = 30 steps, 8 to 14 on average, down to a bracket of 2^-23 of t).
//! 5. In a cell whose ends lie on the same side but whose slopes turn back
//!    towards the surface (g' < 0 then > 0 outside, > 0 then < 0 inside),
//!    look for a hidden pair of crossings (a grazing ray): unless the two
//!    end tangents prove the extremum stays on its side, a golden-section
//!    search (at most `SUPERELLIPSOID_SEARCH_ITERS` = 24 steps) for a point
//!    on the other side, then refinement on each side of it.
//!
//! Step 5 is exact where the shape allows: for e, n <= 2, G is a norm, so g
//! is convex along the ray: its one minimum lies in the one cell where g'
//! changes sign, and the end tangents bound g from below. For e, n >= 2
//! each N_k with k <= 1 is concave on the positive quadrant, so g is concave
//! on each piece and the same holds for its maximum. Hence minima are
//! searched only unless e, n >= 2, and maxima only unless e, n <= 2. For
//! mixed exponents (one above 2, one below) g has no such structure and
//! step 5 is a heuristic: two turns within one cell (about 0.07 long) can
//! hide a pair. `tests/superellipsoid.rs` measures it on dense ray grids
//! against an f64 reference.
//!
//! Cost: on 320 x 320 grids of camera rays, 24 to 43 evaluations of G per
//! ray through the box (samples and refinement together; the most for the
//! boxy e = n = 0.1, whose crossings refine slowest).
//!
//! Up to [`MAX_SHAPE_HITS`] crossings are reported, in order, alternately
//! `HIT_ENTER` and `HIT_LEAVE` (a ray starting inside leaves first), all
//! with part 0; the march stops once four are found. A line crosses the
//! convex shapes (e, n <= 2) at most twice; the pinched ones (e or n above
//! 2) more often: the most measured by the tests is 6 crossings along one
//! line (`most_crossings` in their FIGURE lines: random rays for several
//! pairs with an exponent of 3 or 4, and the 320 x 320 grid of [4, 4] seen
//! towards a corner), of which the first four are reported.

use glam::{Vec2, Vec3, Vec4, Vec4Swizzles};

use super::{hit_tag, HitList, ShapeSurface, HIT_ENTER, HIT_LEAVE, MAX_SHAPE_HITS};
use crate::math::{max_component, T_FAR};

/// Cells per box diagonal (length 2 sqrt 3) of the sampling march.
const SUPERELLIPSOID_STEPS: f32 = 48.0;
/// Length of the box diagonal, 2 sqrt 3.
const SUPERELLIPSOID_DIAGONAL: f32 = 3.464_101_6;
/// Golden-section steps of the hidden-pair search: they shrink a cell
/// (0.07) to 1e-6, finer than any dip the tests count.
const SUPERELLIPSOID_SEARCH_ITERS: u32 = 24;
/// Most steps of the root refinement.
const SUPERELLIPSOID_REFINE_ITERS: u32 = 30;
/// Bracket width, relative to t, at which refinement stops (2^-23, one f32
/// ulp at t).
const SUPERELLIPSOID_REFINE_TOL: f32 = 1.192_092_9e-7;
/// Smallest base given to `pow` (WGSL's `pow(0, y)` is undefined).
const SUPERELLIPSOID_TINY: f32 = 1.0e-30;
/// Largest factor r^(k-1) in the gradient: keeps the infinite slopes on the
/// coordinate planes (exponents above 2) finite, at most 1e6 per nesting
/// level, so that no product of slopes overflows.
const SUPERELLIPSOID_SLOPE_MAX: f32 = 1.0e6;
/// A direction component below this fraction of the largest one is treated
/// as parallel to its slabs: over the chord it moves the ray by < 4e-12.
const SUPERELLIPSOID_PARALLEL: f32 = 1.0e-12;
/// The golden section, (sqrt 5 - 1) / 2.
const SUPERELLIPSOID_GOLDEN: f32 = 0.618_034;
/// Pieces of the chord: the split planes x = 0, y = 0, z = 0, x = z and
/// x = -z cut it into at most six.
const SUPERELLIPSOID_PIECES: usize = 6;
/// Extra samples at these fractions of a cell from a piece end on a crease
/// (a coordinate plane whose exponent is above 2), where the one-sided slope
/// is infinite: the cell next to it can turn twice (up the crease's root-like
/// rise and back down), which one cell's end slopes cannot see.
const SUPERELLIPSOID_GRADE_NEAR: f32 = 0.0625;
const SUPERELLIPSOID_GRADE_FAR: f32 = 0.25;

/// The ray's chord through the bounding box, as the root finder samples it:
/// the point at parameter s is `p0 + s d`, at ray parameter `t_start + s`.
#[derive(Clone, Copy, Debug)]
struct SuperellipsoidChord {
    /// Where the chord starts: the ray origin, or its entry into the box.
    p0: Vec3,
    /// The ray direction (not normalised).
    d: Vec3,
    /// The exponents of the gauge: (2/e, e/2, 2/n, n/2).
    powers: Vec4,
    /// Ray parameter of `p0`.
    t_start: f32,
}

/// The gauge's exponents (2/e, e/2, 2/n, n/2) from params (e, n, _, _).
fn superellipsoid_powers(params: Vec4) -> Vec4 {
    Vec4::new(2.0 / params.x, 0.5 * params.x, 2.0 / params.y, 0.5 * params.y)
}

/// (a^k + b^k)^(1/k) for a, b >= 0, with the larger argument factored out
/// so that neither power under- or overflows.
fn superellipsoid_pnorm(a: f32, b: f32, k: f32, inv_k: f32) -> f32 {
    let m = a.max(b);
    let r = a.min(b) / m.max(SUPERELLIPSOID_TINY);
    m * (1.0 + r.max(SUPERELLIPSOID_TINY).powf(k)).powf(inv_k)
}

/// `superellipsoid_pnorm` and its partial derivatives: (N, dN/da, dN/db).
fn superellipsoid_pnorm_grad(a: f32, b: f32, k: f32, inv_k: f32) -> Vec3 {
    let m = a.max(b);
    let r = a.min(b) / m.max(SUPERELLIPSOID_TINY);
    let rk = r.max(SUPERELLIPSOID_TINY).powf(k);
    let sum = 1.0 + rk;
    let norm = m * sum.powf(inv_k);
    // dN/dm = sum^(1/k - 1) = N / (m sum); dN/dmin = r^(k-1) dN/dm, infinite at r = 0 for k < 1
    let d_big = norm / (m.max(SUPERELLIPSOID_TINY) * sum);
    let d_small = d_big * (rk / r.max(SUPERELLIPSOID_TINY)).min(SUPERELLIPSOID_SLOPE_MAX);
    if a >= b {
        Vec3::new(norm, d_big, d_small)
    } else {
        Vec3::new(norm, d_small, d_big)
    }
}

/// The gauge G = F^(n/2) at q: 1 on the surface, homogeneous of degree 1.
fn superellipsoid_gauge(q: Vec3, powers: Vec4) -> f32 {
    let a = q.abs();
    let rxz = superellipsoid_pnorm(a.x, a.z, powers.x, powers.y);
    superellipsoid_pnorm(rxz, a.y, powers.z, powers.w)
}

/// The gauge at q and its partial derivatives with respect to |x|, |y|,
/// |z|: (G, dG/d|x|, dG/d|y|, dG/d|z|), each partial >= 0.
fn superellipsoid_gauge_grad(q: Vec3, powers: Vec4) -> Vec4 {
    let a = q.abs();
    let inner = superellipsoid_pnorm_grad(a.x, a.z, powers.x, powers.y);
    let outer = superellipsoid_pnorm_grad(inner.x, a.y, powers.z, powers.w);
    Vec4::new(outer.x, outer.y * inner.y, outer.z, outer.y * inner.z)
}

/// g(s) = G(p0 + s d) - 1: negative inside the solid.
fn superellipsoid_level(chord: SuperellipsoidChord, s: f32) -> f32 {
    superellipsoid_gauge(chord.p0 + s * chord.d, chord.powers) - 1.0
}

/// Whether a value of g lies inside the solid (0 counts as outside).
fn superellipsoid_inside(g: f32) -> bool {
    g < 0.0
}

/// The crossing in `[sa, sb]`, where g changes side: Illinois regula falsi
/// (the secant of the bracket, halving the value kept twice in a row, which
/// avoids plain regula falsi's one-sided crawl), with a bisection whenever
/// a step shrank the bracket by less than half, so that it converges at
/// least as fast as bisection every other step.
fn superellipsoid_refine(chord: SuperellipsoidChord, sa: f32, ga: f32, sb: f32, gb: f32) -> f32 {
    let (mut a, mut fa, mut b, mut fb) = (sa, ga, sb, gb);
    let mut kept = 0i32;
    let mut bisect = false;
    for _ in 0..SUPERELLIPSOID_REFINE_ITERS {
        let width = b - a;
        if width <= SUPERELLIPSOID_REFINE_TOL * (chord.t_start + b) {
            break;
        }
        // Take the secant point, or the midpoint when it is due or the secant falls off the bracket
        let mut m = a + width * (fa / (fa - fb));
        if bisect || !(m > a && m < b) {
            m = 0.5 * (a + b);
        }
        let fm = superellipsoid_level(chord, m);
        // Keep the half that still changes side
        if superellipsoid_inside(fm) == superellipsoid_inside(fa) {
            a = m;
            fa = fm;
            if kept == 1 {
                fb *= 0.5;
            }
            kept = 1;
        } else {
            b = m;
            fb = fm;
            if kept == -1 {
                fa *= 0.5;
            }
            kept = -1;
        }
        bisect = b - a > 0.5 * width;
    }
    0.5 * (a + b)
}

/// Golden-section search of `[sa, sb]` for the extremum of g (the minimum
/// when `sign` is 1, the maximum when it is -1), stopping early at a sample
/// of the other side. Returns the best sample (s, g).
fn superellipsoid_search(chord: SuperellipsoidChord, sa: f32, sb: f32, sign: f32) -> (f32, f32) {
    let (mut a, mut b) = (sa, sb);
    let mut x1 = b - SUPERELLIPSOID_GOLDEN * (b - a);
    let mut x2 = a + SUPERELLIPSOID_GOLDEN * (b - a);
    let mut h1 = sign * superellipsoid_level(chord, x1);
    let mut h2 = sign * superellipsoid_level(chord, x2);
    for _ in 0..SUPERELLIPSOID_SEARCH_ITERS {
        if h1 <= 0.0 || h2 <= 0.0 {
            break;
        }
        // Drop the third beyond the larger of the two inner samples
        if h1 < h2 {
            b = x2;
            x2 = x1;
            h2 = h1;
            x1 = b - SUPERELLIPSOID_GOLDEN * (b - a);
            h1 = sign * superellipsoid_level(chord, x1);
        } else {
            a = x1;
            x1 = x2;
            h1 = h2;
            x2 = a + SUPERELLIPSOID_GOLDEN * (b - a);
            h2 = sign * superellipsoid_level(chord, x2);
        }
    }
    if h1 < h2 {
        (x1, sign * h1)
    } else {
        (x2, sign * h2)
    }
}

/// Looks for two crossings hidden in the cell `[sa, sb]`, whose ends (g and
/// slope m) lie on the same side, when its slopes turn back towards the
/// surface and the end tangents cannot rule out that g reaches it.
#[allow(clippy::too_many_arguments)]
fn superellipsoid_hidden_pair(
    chord: SuperellipsoidChord,
    hits: &mut HitList,
    sa: f32,
    ga: f32,
    ma: f32,
    sb: f32,
    gb: f32,
    mb: f32,
) {
    // Work on h = sign g, positive on the cell's side: a minimum of h is sought
    let inside = superellipsoid_inside(ga);
    let sign = if inside { -1.0 } else { 1.0 };
    let (ha, hb, ka, kb) = (sign * ga, sign * gb, sign * ma, sign * mb);
    if !(ka < 0.0 && kb > 0.0) {
        return;
    }
    // Bound h from below by the end tangents, where they meet (exact for convex h)
    let width = sb - sa;
    let u = ((ha - hb + kb * width) / (kb - ka)).clamp(0.0, width);
    if ha + ka * u > 0.0 {
        return;
    }
    // Search for a point on the other side; without one there is no pair
    let (sm, gm) = superellipsoid_search(chord, sa, sb, sign);
    if superellipsoid_inside(gm) == inside {
        return;
    }
    // Refine the crossing on each side of it
    let first = if inside { HIT_LEAVE } else { HIT_ENTER };
    let second = if inside { HIT_ENTER } else { HIT_LEAVE };
    hits.insert(chord.t_start + superellipsoid_refine(chord, sa, ga, sm, gm), hit_tag(0, first));
    hits.insert(chord.t_start + superellipsoid_refine(chord, sm, gm, sb, gb), hit_tag(0, second));
}

/// Every crossing of the object-space ray `o + t d` with the shape, up to
/// [`MAX_SHAPE_HITS`], in order (see the module header for the method).
pub fn intersect_superellipsoid(o: Vec3, d: Vec3, params: Vec4) -> HitList {
    let mut hits = HitList::new();
    // Clip the ray to the bounding box [-1, 1]^3 by slabs; axes it runs parallel to are tested on the origin
    let d_max = max_component(d.abs());
    let moving = d.abs().cmpgt(Vec3::splat(SUPERELLIPSOID_PARALLEL * d_max));
    let safe_d = Vec3::select(moving, d, Vec3::ONE);
    let t_lo = (Vec3::NEG_ONE - o) / safe_d;
    let t_hi = (Vec3::ONE - o) / safe_d;
    let t_near = max_component(Vec3::select(moving, t_lo.min(t_hi), Vec3::splat(-T_FAR)));
    let t_far = Vec3::select(moving, t_lo.max(t_hi), Vec3::splat(T_FAR)).min_element();
    let beside = (!moving & o.abs().cmpgt(Vec3::ONE)).any();
    if beside || !moving.any() || t_far <= t_near.max(0.0) {
        return hits;
    }
    // Start the chord at the origin or the box entry, measuring it from there so distant origins keep their digits
    let t_start = t_near.max(0.0);
    let p0 = (o + t_start * d).clamp(Vec3::NEG_ONE, Vec3::ONE);
    let exit_face = Vec3::select(d.cmpgt(Vec3::ZERO), Vec3::ONE, Vec3::NEG_ONE);
    let s_exit = Vec3::select(moving, (exit_face - p0) / safe_d, Vec3::splat(T_FAR)).min_element();
    if s_exit <= 0.0 {
        return hits;
    }
    let chord = SuperellipsoidChord { p0, d, powers: superellipsoid_powers(params), t_start };
    // Split the chord at the planes x = 0, y = 0, z = 0, x = z and x = -z, sorting the cuts
    let planes = Vec3::select(moving, -p0 / safe_d, Vec3::splat(T_FAR));
    let d_diag = Vec2::new(d.x - d.z, d.x + d.z);
    let diag_moving = d_diag.abs().cmpgt(Vec2::splat(SUPERELLIPSOID_PARALLEL * d_max));
    let safe_diag = Vec2::select(diag_moving, d_diag, Vec2::ONE);
    let diagonals = Vec2::select(diag_moving, Vec2::new(p0.z - p0.x, -(p0.x + p0.z)) / safe_diag, Vec2::splat(T_FAR));
    let mut cuts = [0.0, planes.x, planes.y, planes.z, diagonals.x, diagonals.y, s_exit];
    // Mark the cuts on creases: x = 0 and z = 0 for e > 2, y = 0 for n > 2
    let mut creases = [false, params.x > 2.0, params.y > 2.0, params.x > 2.0, false, false, false];
    for i in 1..SUPERELLIPSOID_PIECES {
        cuts[i] = cuts[i].clamp(0.0, s_exit);
        let mut j = i;
        while j > 1 && cuts[j - 1] > cuts[j] {
            cuts.swap(j - 1, j);
            creases.swap(j - 1, j);
            j -= 1;
        }
    }
    // Search for minima unless g is concave on each piece, for maxima unless it is convex
    let search_min = !(params.x >= 2.0 && params.y >= 2.0);
    let search_max = !(params.x <= 2.0 && params.y <= 2.0);
    // Sample the start, outside when the ray enters through a face
    let mut lo = superellipsoid_gauge_grad(p0, chord.powers);
    if t_near > 0.0 {
        lo.x = lo.x.max(1.0);
    }
    for piece in 0..SUPERELLIPSOID_PIECES {
        let s_lo = cuts[piece];
        let s_hi = cuts[piece + 1];
        if s_hi <= s_lo || hits.count as usize == MAX_SHAPE_HITS {
            continue;
        }
        // Take the signs of the coordinates on this piece from its midpoint, so slopes at its ends are one-sided
        let mid = p0 + (0.5 * (s_lo + s_hi)) * d;
        let signed_d = Vec3::select(mid.cmpge(Vec3::ZERO), d, -d);
        // March the piece in equal cells from sample b to sample c, graded towards ends on creases
        #[expect(clippy::cast_possible_truncation, reason = "clamped to 2..=SUPERELLIPSOID_STEPS first")]
        let cells = ((s_hi - s_lo) * (SUPERELLIPSOID_STEPS / SUPERELLIPSOID_DIAGONAL))
            .ceil()
            .clamp(2.0, SUPERELLIPSOID_STEPS) as u32;
        let ds = (s_hi - s_lo) / cells as f32;
        let lead = if creases[piece] { 2 } else { 0 };
        let trail = if creases[piece + 1] { 2 } else { 0 };
        let total = cells + lead + trail;
        let mut sb = s_lo;
        let mut gb = lo.x - 1.0;
        let mut mb = signed_d.dot(lo.yzw());
        for k in 1..=total {
            if hits.count as usize == MAX_SHAPE_HITS {
                break;
            }
            let frac = if k <= lead {
                if k == 1 {
                    SUPERELLIPSOID_GRADE_NEAR
                } else {
                    SUPERELLIPSOID_GRADE_FAR
                }
            } else if k - lead < cells {
                (k - lead) as f32
            } else if k == total - 1 {
                cells as f32 - SUPERELLIPSOID_GRADE_NEAR
            } else {
                cells as f32 - SUPERELLIPSOID_GRADE_FAR
            };
            let sc = if k == total { s_hi } else { s_lo + ds * frac };
            let mut c = superellipsoid_gauge_grad(p0 + sc * d, chord.powers);
            if sc == s_exit {
                // Leave the box outside, as the solid lies inside it
                c.x = c.x.max(1.0);
            }
            let gc = c.x - 1.0;
            let mc = signed_d.dot(c.yzw());
            let allowed = if superellipsoid_inside(gb) { search_max } else { search_min };
            if superellipsoid_inside(gb) != superellipsoid_inside(gc) {
                // Refine a change of side between the two samples
                let kind = if superellipsoid_inside(gc) { HIT_ENTER } else { HIT_LEAVE };
                hits.insert(t_start + superellipsoid_refine(chord, sb, gb, sc, gc), hit_tag(0, kind));
            } else if allowed {
                // Look for a pair hidden between samples on the same side
                superellipsoid_hidden_pair(chord, &mut hits, sb, gb, mb, sc, gc, mc);
            }
            sb = sc;
            gb = gc;
            mb = mc;
            lo = c;
        }
    }
    hits
}

/// The hit point projected onto the surface by one Newton step along the
/// gradient of the gauge, and the outward normal: that gradient, scaled so
/// that its largest component is 1. The step moves the point by its (first
/// order) distance to the surface and no more: the radial projection
/// p / G(p), exact for the gauge, would slide it along the thin arms of the
/// pinched shapes, where the surface runs nearly radially, by |p| |grad G|
/// times that distance. On the coordinate planes of a pinched shape
/// (exponents above 2), where the surface has a crease and the gradient is
/// infinite, the capped slopes of `superellipsoid_pnorm_grad` make the
/// normal point across the crease.
pub fn superellipsoid_surface(p: Vec3, params: Vec4) -> ShapeSurface {
    // Differentiate the nested norms, restore the signs of the coordinates and scale the largest component to 1
    let grad = superellipsoid_gauge_grad(p, superellipsoid_powers(params));
    let partials = grad.yzw();
    let largest = max_component(partials);
    let signs = Vec3::select(p.cmpge(Vec3::ZERO), Vec3::ONE, Vec3::NEG_ONE);
    let n = signs * partials / largest;
    // Step to the surface along the gradient: p - (G - 1) grad / |grad|^2, with grad = largest * n
    let q = p - ((grad.x - 1.0) / (largest * n.dot(n))) * n;
    ShapeSurface { p: q, n }
}

/// The superellipsoid as the scene file and the registry know it: its keys and how
/// they parse, its record, bounds and CSG capacity, the calls of its twins.
pub mod def {
    use glam::{DMat4, Vec4};

    use super::{intersect_superellipsoid, superellipsoid_surface};
    use crate::error::SceneError;
    use crate::math::spherical_uv;
    use crate::shapes::{unit_cube, Shape, ShapeArgs, ShapeDef, SHAPE_SUPERELLIPSOID};

    /// The registry entry.
    pub const SHAPE: ShapeDef = ShapeDef {
        name: "superellipsoid",
        keys: &["exponents"],
        parse,
        solid: true,
        bounds: |_| Some(unit_cube()),
        // Above 2 an exponent makes the solid non-convex: two intervals
        csg_intervals: |s| if s.params.x > 2.0 || s.params.y > 2.0 { 2 } else { 1 },
        intersect: |prim, _, o, d| intersect_superellipsoid(o, d, prim.params),
        surface: |prim, _, p, _| superellipsoid_surface(p, prim.params),
        shading_normal: None,
        uv: |_, _, p, _| spherical_uv(p),
        wgsl_file: "shapes/superellipsoid.wgsl",
        wgsl_source: include_str!("../../shaders/shapes/superellipsoid.wgsl"),
        wgsl_intersect: "intersect_superellipsoid(o, d, params)",
        wgsl_surface: "superellipsoid_surface(p, params)",
        wgsl_shading_normal: None,
        wgsl_uv: "spherical_uv(p)",
    };

    /// The superellipsoid with exponents `e` (east-west) and `n`
    /// (north-south).
    pub fn shape(e: f32, n: f32) -> Shape {
        Shape { kind: SHAPE_SUPERELLIPSOID, flags: 0, params: Vec4::new(e, n, 0.0, 0.0), data: Vec::new() }
    }

    /// Its two `exponents`, each between 0.1 and 4.
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the record's type; the values were checked in f64")]
    fn parse(a: &ShapeArgs) -> Result<(Shape, DMat4), SceneError> {
        let [e, n] = match a.numbers::<2>("exponents")? {
            None => [1.0, 1.0],
            Some((v, span)) => {
                if v.iter().any(|&x| !(0.1..=4.0).contains(&x)) {
                    return a.err(span, format!("{}: exponents must each be between 0.1 and 4, not {v:?}", a.label));
                }
                v
            }
        };
        Ok((shape(e as f32, n as f32), DMat4::IDENTITY))
    }
}

#[cfg(test)]
#[allow(
    clippy::cast_possible_truncation,
    reason = "test rays and parameters are rounded to the f32 the routines take; case indices are small"
)]
mod tests {
    use super::*;
    use crate::sampling::{hash_to_unit, pcg_hash};
    use crate::shapes::tag_kind;
    use crate::testing::unit_cube_chord;
    use glam::{DMat4, DQuat, DVec3};

    /// Rays whose reference has an extremum of g within this of zero (a
    /// tangency: the ray grazes the surface by less than 1e-4 of the
    /// shape's size, radially) may go either way in f32 and are skipped.
    const MARGIN: f64 = 1e-4;

    /// Exponent pairs (e, n) covering 0.1 to 4: boxy, round, flat, pinched.
    const PAIRS: &[(f32, f32)] = &[
        (0.1, 0.1),
        (0.1, 1.0),
        (0.1, 4.0),
        (0.25, 0.5),
        (0.5, 0.25),
        (0.25, 3.0),
        (1.0, 1.0),
        (1.0, 0.1),
        (1.0, 4.0),
        (2.0, 2.0),
        (2.0, 0.5),
        (0.5, 2.0),
        (3.0, 3.0),
        (3.0, 1.0),
        (4.0, 4.0),
        (4.0, 0.1),
        (4.0, 1.0),
        (3.0, 0.25),
    ];

    /// POV-Ray's implicit F, written out directly in f64.
    fn implicit(p: DVec3, e: f64, n: f64) -> f64 {
        (p.x.abs().powf(2.0 / e) + p.z.abs().powf(2.0 / e)).powf(e / n) + p.y.abs().powf(2.0 / n)
    }

    /// F^(n/2) - 1 in f64: negative inside, a relative radial distance.
    fn level64(p: DVec3, e: f64, n: f64) -> f64 {
        implicit(p, e, n).powf(n / 2.0) - 1.0
    }

    /// The reference crossings of a ray (t, kind), all of them, in order, and
    /// the smallest |g| at a local extremum of g along the chord.
    struct Reference {
        crossings: Vec<(f64, u32)>,
        feature: f64,
    }

    /// The reference: `samples` equal steps along the chord plus the
    /// crossings of the coordinate planes, bisection of every change of
    /// side, and a golden-section search around every sampled local
    /// extremum (adding the pair of crossings it finds past zero).
    fn reference(o: DVec3, d: DVec3, e: f64, n: f64, samples: usize) -> Reference {
        let mut r = Reference { crossings: Vec::new(), feature: f64::INFINITY };
        let Some((t_near, t1)) = unit_cube_chord(o, d) else { return r };
        let t0 = t_near.max(0.0);
        let g = |t: f64| level64(o + t * d, e, n);
        let mut ts: Vec<f64> = (0..=samples).map(|i| t0 + (t1 - t0) * i as f64 / samples as f64).collect();
        ts.extend((0..3).filter(|&i| d[i] != 0.0).map(|i| -o[i] / d[i]).filter(|&t| t > t0 && t < t1));
        ts.sort_by(f64::total_cmp);
        let mut gs: Vec<f64> = ts.iter().map(|&t| g(t)).collect();
        // The box faces are outside (F >= 1 there); f64 rounding must not say otherwise
        if t_near > 0.0 {
            gs[0] = gs[0].max(0.0);
        }
        let last = gs.len() - 1;
        gs[last] = gs[last].max(0.0);
        let inside = |v: f64| v < 0.0;
        // Bisect [a, b], where a lies on side `ia` (as sampled) and b on the other
        let bisect = |mut a: f64, mut b: f64, ia: bool| {
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    break;
                }
                if inside(g(m)) == ia {
                    a = m;
                } else {
                    b = m;
                }
            }
            0.5 * (a + b)
        };
        for i in 0..last {
            if inside(gs[i]) != inside(gs[i + 1]) {
                let kind = if inside(gs[i + 1]) { HIT_ENTER } else { HIT_LEAVE };
                r.crossings.push((bisect(ts[i], ts[i + 1], inside(gs[i])), kind));
            }
        }
        // Search every sampled extremum (a minimum outside, a maximum inside)
        for i in 0..=last {
            let s = if inside(gs[i]) { -1.0 } else { 1.0 };
            let same = |j: usize| inside(gs[j]) == inside(gs[i]);
            let lower_left = i > 0 && same(i - 1) && s * gs[i] < s * gs[i - 1];
            let lower_right = i < last && same(i + 1) && s * gs[i] <= s * gs[i + 1];
            let (a, b) = match (i == 0, i == last) {
                (true, _) if lower_right => (ts[0], ts[1]),
                (_, true) if lower_left => (ts[last - 1], ts[last]),
                (false, false) if lower_left && lower_right => (ts[i - 1], ts[i + 1]),
                _ => continue,
            };
            let (mut a, mut b) = (a, b);
            for _ in 0..100 {
                let x1 = b - 0.618_033_988_75 * (b - a);
                let x2 = a + 0.618_033_988_75 * (b - a);
                if s * g(x1) < s * g(x2) {
                    b = x2;
                } else {
                    a = x1;
                }
            }
            let tm = 0.5 * (a + b);
            let gm = g(tm);
            r.feature = r.feature.min(gm.abs());
            if inside(gm) != inside(gs[i]) {
                let (lo, hi) = if i == 0 {
                    (ts[0], ts[1])
                } else if i == last {
                    (ts[last - 1], ts[last])
                } else {
                    (ts[i - 1], ts[i + 1])
                };
                let first = if inside(gm) { HIT_ENTER } else { HIT_LEAVE };
                let second = if inside(gm) { HIT_LEAVE } else { HIT_ENTER };
                r.crossings.push((bisect(lo, tm, inside(gs[i])), first));
                r.crossings.push((bisect(tm, hi, inside(gm)), second));
            }
        }
        r.crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
        r
    }

    /// A seeded uniform number in [-1, 1).
    fn uniform(state: &mut u32) -> f64 {
        *state = pcg_hash(*state);
        hash_to_unit(*state) as f64 * 2.0 - 1.0
    }

    /// The radial projection of `p` onto the surface, in f64.
    fn on_surface64(p: DVec3, e: f64, n: f64) -> DVec3 {
        p / (level64(p, e, n) + 1.0)
    }

    /// The gradient of g in f64 by central differences.
    fn gradient64(p: DVec3, e: f64, n: f64) -> DVec3 {
        let h = 1e-7;
        let diff = |u: DVec3| (level64(p + h * u, e, n) - level64(p - h * u, e, n)) / (2.0 * h);
        DVec3::new(diff(DVec3::X), diff(DVec3::Y), diff(DVec3::Z))
    }

    /// A seeded random ray, rounded to f32 so that both paths see the same
    /// ray, of one of four kinds: from a point inside the box; from outside
    /// towards a point near the box; towards a point within 1% of the
    /// surface; or nearly tangent, passing a surface point at 1e-4 to 1e-2
    /// along its normal (in or out), which makes grazing rays common.
    fn random_ray(state: &mut u32, e: f64, n: f64) -> (DVec3, DVec3) {
        let kind = pcg_hash(*state) % 4;
        let mut v = || DVec3::new(uniform(state), uniform(state), uniform(state));
        let scale = 1.0 + 0.5 * v().x;
        let (o, d) = match kind {
            0 => (v() * 0.95, v()),
            1 => {
                let o = v().normalize_or(DVec3::Z) * 4.0 + v();
                (o, v() * 1.2 - o)
            }
            2 => {
                let o = v().normalize_or(DVec3::Z) * 4.0 + v();
                (o, on_surface64(v(), e, n) * (1.0 + 0.01 * v().x) - o)
            }
            _ => {
                let q = on_surface64(v(), e, n);
                let normal = gradient64(q, e, n).normalize_or(DVec3::Y);
                let tangent = normal.cross(v()).normalize_or(normal.any_orthonormal_vector());
                let w = v();
                let offset = 10f64.powf(-3.0 + w.x) * w.y.signum();
                let through = q + offset * normal;
                (through - 3.0 * tangent, tangent)
            }
        };
        let d = d.normalize_or(DVec3::X) * scale;
        (o.as_vec3().as_dvec3(), d.as_vec3().as_dvec3())
    }

    /// What `check_pairs` measured.
    #[derive(Default)]
    struct Stats {
        /// Largest |t - t_ref| / t_ref (t_ref at least the t-length of one object unit).
        t_rel: f64,
        /// Largest |t - t_ref| |d . n|: the distance from the surface along its normal.
        surface: f64,
        /// Largest angle between our normal and the f64 gradient (radians).
        normal: f64,
        /// Rays compared and rays skipped for tangency.
        compared: usize,
        skipped: usize,
        /// Most crossings along one ray.
        most: usize,
        /// Hits whose normal was not compared, within 1e-3 of a crease.
        creased: usize,
    }

    /// Random rays for each pair, against the f64 reference: the same number
    /// of crossings (up to four) with the same tags, t and normals close.
    fn check_pairs(pairs: &[(f32, f32)], rays: usize, seed: u32) -> Stats {
        let mut st = Stats::default();
        for (pi, &(e, n)) in pairs.iter().enumerate() {
            let (e64, n64) = (e as f64, n as f64);
            let params = Vec4::new(e, n, 0.0, 0.0);
            let mut state = seed ^ pcg_hash(pi as u32);
            for _ in 0..rays {
                let (o, d) = random_ray(&mut state, e64, n64);
                let r = reference(o, d, e64, n64, 1536);
                st.most = st.most.max(r.crossings.len());
                if r.feature < MARGIN {
                    st.skipped += 1;
                    continue;
                }
                st.compared += 1;
                let h = intersect_superellipsoid(o.as_vec3(), d.as_vec3(), params);
                let want = r.crossings.len().min(MAX_SHAPE_HITS);
                let ray = format!("(e, n) = ({e}, {n}): o {o} d {d}");
                assert_eq!(
                    h.count as usize,
                    want,
                    "{ray}: got {:?}, reference {:?} (feature {})",
                    &h.t[..h.count as usize],
                    r.crossings,
                    r.feature
                );
                for (i, &(t, kind)) in r.crossings.iter().take(want).enumerate() {
                    assert_eq!(tag_kind(h.tag[i]), kind, "{ray}: crossing {i}");
                    let dt = (h.t[i] as f64 - t).abs();
                    // Relative to t, or to the t-length of the object's unit size for hits right at the origin
                    let t_rel = dt / t.max(1.0 / d.length());
                    let grad = gradient64(o + t * d, e64, n64).normalize();
                    let surface = dt * d.dot(grad).abs();
                    assert!(t_rel < 1e-3 && surface < 1e-6, "{ray}: t {} vs {t}", h.t[i]);
                    // Near the creases of pinched shapes (exponents above 2) the normal turns
                    // like |x|^(2/e - 2): within 1e-3 of them an f32 point error of 1e-7
                    // turns it by more than 1e-3, and on fins thinner than an ulp it flips
                    let p = o + t * d;
                    let crease = (e > 2.0 && p.x.abs().min(p.z.abs()) < 1e-3) || (n > 2.0 && p.y.abs() < 1e-3);
                    if crease {
                        st.creased += 1;
                        continue;
                    }
                    let ours = superellipsoid_surface(o.as_vec3() + h.t[i] * d.as_vec3(), params).n.as_dvec3();
                    let normal = ours.cross(grad).length().atan2(ours.dot(grad));
                    if std::env::var("SE_DEBUG").is_ok() && (t_rel > st.t_rel || normal > st.normal) {
                        eprintln!("{ray}: t {} vs {t} normal {ours} vs {grad}", h.t[i]);
                    }
                    st.t_rel = st.t_rel.max(t_rel);
                    st.surface = st.surface.max(surface);
                    st.normal = st.normal.max(normal);
                }
            }
        }
        st
    }

    /// Runs `check_pairs` on a group of pairs and prints its FIGURE line.
    fn check_group(name: &str, pairs: &[(f32, f32)], seed: u32) {
        let rays = 700;
        let st = check_pairs(pairs, rays, seed);
        eprintln!(
            "FIGURE superellipsoid {name}: max_t_rel_err={:e} max_surface_err={:e} max_normal_err={:e} rays={} \
             skipped_tangent={} most_crossings={} normals_skipped_at_creases={}",
            st.t_rel, st.surface, st.normal, st.compared, st.skipped, st.most, st.creased
        );
        assert!(st.normal < 1e-3, "normal error {}", st.normal);
        assert!(st.compared * 50 > pairs.len() * rays * 49, "too many rays skipped: {}", st.skipped);
    }

    #[test]
    fn matches_dense_f64_reference_boxy() {
        check_group("boxy", &PAIRS[..6], 7);
    }

    #[test]
    fn matches_dense_f64_reference_round_and_flat() {
        check_group("round", &PAIRS[6..12], 8);
    }

    #[test]
    fn matches_dense_f64_reference_pinched() {
        check_group("pinched", &PAIRS[12..], 9);
    }

    #[test]
    fn crossings_alternate_from_outside_and_from_inside() {
        let mut state = 99u32;
        let (mut outside, mut inside) = (0, 0);
        for &(e, n) in PAIRS {
            let params = Vec4::new(e, n, 0.0, 0.0);
            for _ in 0..400 {
                let (o, d) = random_ray(&mut state, e as f64, n as f64);
                let g0 = level64(o, e as f64, n as f64);
                if g0.abs() < MARGIN {
                    continue;
                }
                let h = intersect_superellipsoid(o.as_vec3(), d.as_vec3(), params);
                // Tags alternate, starting with a leave from inside the solid and an enter from outside
                let mut kind = if g0 < 0.0 { HIT_LEAVE } else { HIT_ENTER };
                for i in 0..h.count as usize {
                    assert_eq!(tag_kind(h.tag[i]), kind, "(e, n) = ({e}, {n}): o {o} d {d}: crossing {i} of {h:?}");
                    assert_eq!(h.tag[i] >> 2, 0, "part 0");
                    kind = if kind == HIT_ENTER { HIT_LEAVE } else { HIT_ENTER };
                    if i > 0 {
                        assert!(h.t[i] >= h.t[i - 1]);
                    }
                }
                // A ray that is not cut short leaves the solid for good: even from outside, odd from inside
                if (h.count as usize) < MAX_SHAPE_HITS {
                    assert_eq!(h.count % 2 == 1, g0 < 0.0, "(e, n) = ({e}, {n}): o {o} d {d}: {h:?}");
                }
                if g0 < 0.0 {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
        }
        assert!(inside > 500 && outside > 3000, "inside {inside} outside {outside}");
    }

    #[test]
    fn normals_survive_non_uniform_scale_and_rotation() {
        // world_from_object = translate * rotate * scale (non-uniform), in f64 as the host builds it
        let world_from_object = DMat4::from_scale_rotation_translation(
            DVec3::new(2.0, 0.5, 1.25),
            DQuat::from_euler(glam::EulerRot::YXZ, 0.7, -0.4, 0.3),
            DVec3::new(0.5, -1.0, 2.0),
        );
        let object_from_world = world_from_object.inverse();
        let normal_from_object = object_from_world.transpose();
        let mut state = 1234u32;
        let (mut max_err, mut rays) = (0.0f64, 0);
        for &(e, n) in
            &[(0.1, 0.1), (0.25, 1.0), (1.0, 1.0), (1.0, 0.5), (2.0, 2.0), (0.5, 3.0), (3.0, 3.0), (4.0, 0.25)]
        {
            let params = Vec4::new(e, n, 0.0, 0.0);
            let (e64, n64) = (e as f64, n as f64);
            // The world-space implicit, whose gradient is the world normal
            let world_level = |x: DVec3| level64(object_from_world.transform_point3(x), e64, n64);
            for _ in 0..300 {
                let mut v = || DVec3::new(uniform(&mut state), uniform(&mut state), uniform(&mut state));
                let target = world_from_object.transform_point3(v() * 0.9);
                let origin = target + v().normalize_or(DVec3::Z) * 8.0;
                let dir = (target - origin).normalize();
                // Move the ray into object space as the renderer does (f32, direction not renormalised)
                let o = object_from_world.transform_point3(origin).as_vec3();
                let d = object_from_world.transform_vector3(dir).as_vec3();
                let r = reference(o.as_dvec3(), d.as_dvec3(), e64, n64, 1536);
                let h = intersect_superellipsoid(o, d, params);
                if r.feature < MARGIN || r.crossings.is_empty() || h.count == 0 {
                    continue;
                }
                let p_ref = o.as_dvec3() + r.crossings[0].0 * d.as_dvec3();
                if (e > 2.0 && p_ref.x.abs().min(p_ref.z.abs()) < 1e-3) || (n > 2.0 && p_ref.y.abs() < 1e-3) {
                    continue;
                }
                // Our normal, taken to the world by the inverse transpose
                let n_obj = superellipsoid_surface(o + h.t[0] * d, params).n.as_dvec3();
                let ours = normal_from_object.transform_vector3(n_obj).normalize();
                // The f64 world gradient by central differences at the reference hit
                let x = world_from_object.transform_point3(p_ref);
                let step = 1e-6;
                let diff = |u: DVec3| world_level(x + step * u) - world_level(x - step * u);
                let want = DVec3::new(diff(DVec3::X), diff(DVec3::Y), diff(DVec3::Z)).normalize();
                let err = ours.cross(want).length().atan2(ours.dot(want));
                assert!(err < 1e-3, "(e, n) = ({e}, {n}): normal {ours} vs {want}");
                max_err = max_err.max(err);
                rays += 1;
            }
        }
        eprintln!("FIGURE superellipsoid transformed: max_normal_err={max_err:e} rays={rays}");
        assert!(rays > 1500, "only {rays} rays compared");
    }

    #[test]
    fn exponents_one_give_the_sphere() {
        let params = Vec4::new(1.0, 1.0, 0.0, 0.0);
        let h = intersect_superellipsoid(Vec3::new(0.3, -0.2, -5.0), Vec3::Z, params);
        let s = crate::shapes::sphere::intersect_sphere(Vec3::new(0.3, -0.2, -5.0), Vec3::Z);
        assert_eq!(h.count, 2);
        for i in 0..2 {
            assert!((h.t[i] - s.t[i]).abs() < 2e-6, "{h:?} vs {s:?}");
            assert_eq!(h.tag[i], s.tag[i]);
        }
        let surf = superellipsoid_surface(Vec3::new(0.6, 0.0, 0.8) * 1.001, params);
        assert!((surf.p - Vec3::new(0.6, 0.0, 0.8)).length() < 1e-6);
        assert!(surf.n.normalize().dot(Vec3::new(0.6, 0.0, 0.8)) > 1.0 - 1e-6);
    }

    #[test]
    fn axis_rays_distant_origins_and_degenerate_directions() {
        for &(e, n) in PAIRS {
            let params = Vec4::new(e, n, 0.0, 0.0);
            // Straight down the axes, through the face centres that touch the box
            for axis in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X] {
                let h = intersect_superellipsoid(-3.0 * axis, axis, params);
                assert_eq!(h.count, 2, "(e, n) = ({e}, {n}) along {axis}: {h:?}");
                assert!((h.t[0] - 2.0).abs() < 1e-5 && (h.t[1] - 4.0).abs() < 1e-5, "{h:?}");
            }
            // From 10^4 away the chord keeps its digits
            let h = intersect_superellipsoid(Vec3::new(0.0, 0.0, -1.0e4), Vec3::Z, params);
            assert_eq!(h.count, 2);
            assert!((h.t[0] - (1.0e4 - 1.0)).abs() < 2e-3, "{h:?}");
            // No direction, or parallel to a face outside the box: nothing, and no NaN
            assert_eq!(intersect_superellipsoid(Vec3::new(0.0, 0.0, -3.0), Vec3::ZERO, params).count, 0);
            assert_eq!(intersect_superellipsoid(Vec3::new(0.0, 1.5, -3.0), Vec3::Z, params).count, 0);
            // The normal is finite everywhere, even on the axes and creases
            for p in
                [Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(0.0, 0.5, 0.0), Vec3::new(1e-20, 0.3, -1e-30), Vec3::splat(0.5)]
            {
                let s = superellipsoid_surface(p, params);
                assert!(s.n.is_finite() && s.n.length() > 0.5 && s.p.is_finite(), "({e}, {n}) at {p}: {s:?}");
            }
        }
    }
}
