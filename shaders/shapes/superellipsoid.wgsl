// The superellipsoid. Twin: src/shapes/superellipsoid.rs, whose module header
// explains the gauge G = F^(n/2) that is solved and the root finder: clip to
// the box, split at the planes x = 0, y = 0, z = 0, x = z, x = -z, march
// equal cells (graded towards creases) sampling g and its slope, refine
// changes of side (Illinois), and search cells whose slopes turn for hidden
// pairs (golden section). The constants below must match the Rust ones of
// the same names.

const SUPERELLIPSOID_STEPS: f32 = 48.0;
const SUPERELLIPSOID_DIAGONAL: f32 = 3.4641016;
const SUPERELLIPSOID_SEARCH_ITERS: u32 = 24u;
const SUPERELLIPSOID_REFINE_ITERS: u32 = 30u;
const SUPERELLIPSOID_REFINE_TOL: f32 = 1.1920929e-7;
const SUPERELLIPSOID_TINY: f32 = 1.0e-30;
const SUPERELLIPSOID_SLOPE_MAX: f32 = 1.0e6;
const SUPERELLIPSOID_PARALLEL: f32 = 1.0e-12;
const SUPERELLIPSOID_GOLDEN: f32 = 0.618034;
const SUPERELLIPSOID_PIECES: u32 = 6u;
const SUPERELLIPSOID_GRADE_NEAR: f32 = 0.0625;
const SUPERELLIPSOID_GRADE_FAR: f32 = 0.25;

struct SuperellipsoidChord {
    p0: vec3<f32>,
    d: vec3<f32>,
    powers: vec4<f32>,
    t_start: f32,
}

struct SuperellipsoidSample {
    s: f32,
    g: f32,
}

fn superellipsoid_powers(params: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(2.0 / params.x, 0.5 * params.x, 2.0 / params.y, 0.5 * params.y);
}

fn superellipsoid_pnorm(a: f32, b: f32, k: f32, inv_k: f32) -> f32 {
    let m = max(a, b);
    let r = min(a, b) / max(m, SUPERELLIPSOID_TINY);
    return m * pow(1.0 + pow(max(r, SUPERELLIPSOID_TINY), k), inv_k);
}

fn superellipsoid_pnorm_grad(a: f32, b: f32, k: f32, inv_k: f32) -> vec3<f32> {
    let m = max(a, b);
    let r = min(a, b) / max(m, SUPERELLIPSOID_TINY);
    let rk = pow(max(r, SUPERELLIPSOID_TINY), k);
    let sum = 1.0 + rk;
    let norm = m * pow(sum, inv_k);
    // dN/dm = sum^(1/k - 1) = N / (m sum); dN/dmin = r^(k-1) dN/dm, infinite at r = 0 for k < 1
    let d_big = norm / (max(m, SUPERELLIPSOID_TINY) * sum);
    let d_small = d_big * min(rk / max(r, SUPERELLIPSOID_TINY), SUPERELLIPSOID_SLOPE_MAX);
    if a >= b {
        return vec3<f32>(norm, d_big, d_small);
    }
    return vec3<f32>(norm, d_small, d_big);
}

fn superellipsoid_gauge(q: vec3<f32>, powers: vec4<f32>) -> f32 {
    let a = abs(q);
    let rxz = superellipsoid_pnorm(a.x, a.z, powers.x, powers.y);
    return superellipsoid_pnorm(rxz, a.y, powers.z, powers.w);
}

fn superellipsoid_gauge_grad(q: vec3<f32>, powers: vec4<f32>) -> vec4<f32> {
    let a = abs(q);
    let inner = superellipsoid_pnorm_grad(a.x, a.z, powers.x, powers.y);
    let outer = superellipsoid_pnorm_grad(inner.x, a.y, powers.z, powers.w);
    return vec4<f32>(outer.x, outer.y * inner.y, outer.z, outer.y * inner.z);
}

fn superellipsoid_level(chord: SuperellipsoidChord, s: f32) -> f32 {
    return superellipsoid_gauge(chord.p0 + s * chord.d, chord.powers) - 1.0;
}

fn superellipsoid_inside(g: f32) -> bool {
    return g < 0.0;
}

fn superellipsoid_refine(chord: SuperellipsoidChord, sa: f32, ga: f32, sb: f32, gb: f32) -> f32 {
    var a = sa;
    var fa = ga;
    var b = sb;
    var fb = gb;
    var kept = 0i;
    var bisect = false;
    for (var i = 0u; i < SUPERELLIPSOID_REFINE_ITERS; i++) {
        let width = b - a;
        if width <= SUPERELLIPSOID_REFINE_TOL * (chord.t_start + b) {
            break;
        }
        // Take the secant point, or the midpoint when it is due or the secant falls off the bracket
        var m = a + width * (fa / (fa - fb));
        if bisect || !(m > a && m < b) {
            m = 0.5 * (a + b);
        }
        let fm = superellipsoid_level(chord, m);
        // Keep the half that still changes side
        if superellipsoid_inside(fm) == superellipsoid_inside(fa) {
            a = m;
            fa = fm;
            if kept == 1i {
                fb *= 0.5;
            }
            kept = 1i;
        } else {
            b = m;
            fb = fm;
            if kept == -1i {
                fa *= 0.5;
            }
            kept = -1i;
        }
        bisect = b - a > 0.5 * width;
    }
    return 0.5 * (a + b);
}

fn superellipsoid_search(chord: SuperellipsoidChord, sa: f32, sb: f32, sign: f32) -> SuperellipsoidSample {
    var a = sa;
    var b = sb;
    var x1 = b - SUPERELLIPSOID_GOLDEN * (b - a);
    var x2 = a + SUPERELLIPSOID_GOLDEN * (b - a);
    var h1 = sign * superellipsoid_level(chord, x1);
    var h2 = sign * superellipsoid_level(chord, x2);
    for (var i = 0u; i < SUPERELLIPSOID_SEARCH_ITERS; i++) {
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
        return SuperellipsoidSample(x1, sign * h1);
    }
    return SuperellipsoidSample(x2, sign * h2);
}

fn superellipsoid_hidden_pair(
    chord: SuperellipsoidChord,
    hits: ptr<function, HitList>,
    sa: f32,
    ga: f32,
    ma: f32,
    sb: f32,
    gb: f32,
    mb: f32,
) {
    // Work on h = sign g, positive on the cell's side: a minimum of h is sought
    let inside = superellipsoid_inside(ga);
    let sign = select(1.0, -1.0, inside);
    let ha = sign * ga;
    let hb = sign * gb;
    let ka = sign * ma;
    let kb = sign * mb;
    if !(ka < 0.0 && kb > 0.0) {
        return;
    }
    // Bound h from below by the end tangents, where they meet (exact for convex h)
    let width = sb - sa;
    let u = clamp((ha - hb + kb * width) / (kb - ka), 0.0, width);
    if ha + ka * u > 0.0 {
        return;
    }
    // Search for a point on the other side; without one there is no pair
    let best = superellipsoid_search(chord, sa, sb, sign);
    let sm = best.s;
    let gm = best.g;
    if superellipsoid_inside(gm) == inside {
        return;
    }
    // Refine the crossing on each side of it
    let first = select(HIT_ENTER, HIT_LEAVE, inside);
    let second = select(HIT_LEAVE, HIT_ENTER, inside);
    hit_list_insert(hits, chord.t_start + superellipsoid_refine(chord, sa, ga, sm, gm), hit_tag(0u, first));
    hit_list_insert(hits, chord.t_start + superellipsoid_refine(chord, sm, gm, sb, gb), hit_tag(0u, second));
}

fn intersect_superellipsoid(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>) -> HitList {
    var hits: HitList;
    // Clip the ray to the bounding box [-1, 1]^3 by slabs; axes it runs parallel to are tested on the origin
    let d_max = max_component(abs(d));
    let moving = abs(d) > vec3<f32>(SUPERELLIPSOID_PARALLEL * d_max);
    let safe_d = select(vec3<f32>(1.0), d, moving);
    let t_lo = (vec3<f32>(-1.0) - o) / safe_d;
    let t_hi = (vec3<f32>(1.0) - o) / safe_d;
    let t_near = max_component(select(vec3<f32>(-T_FAR), min(t_lo, t_hi), moving));
    let t_exits = select(vec3<f32>(T_FAR), max(t_lo, t_hi), moving);
    let t_far = min(t_exits.x, min(t_exits.y, t_exits.z));
    let beside = any(!moving & (abs(o) > vec3<f32>(1.0)));
    if beside || !any(moving) || t_far <= max(t_near, 0.0) {
        return hits;
    }
    // Start the chord at the origin or the box entry, measuring it from there so distant origins keep their digits
    let t_start = max(t_near, 0.0);
    let p0 = clamp(o + t_start * d, vec3<f32>(-1.0), vec3<f32>(1.0));
    let exit_face = select(vec3<f32>(-1.0), vec3<f32>(1.0), d > vec3<f32>(0.0));
    let s_exits = select(vec3<f32>(T_FAR), (exit_face - p0) / safe_d, moving);
    let s_exit = min(s_exits.x, min(s_exits.y, s_exits.z));
    if s_exit <= 0.0 {
        return hits;
    }
    let chord = SuperellipsoidChord(p0, d, superellipsoid_powers(params), t_start);
    // Split the chord at the planes x = 0, y = 0, z = 0, x = z and x = -z, sorting the cuts
    let planes = select(vec3<f32>(T_FAR), -p0 / safe_d, moving);
    let d_diag = vec2<f32>(d.x - d.z, d.x + d.z);
    let diag_moving = abs(d_diag) > vec2<f32>(SUPERELLIPSOID_PARALLEL * d_max);
    let safe_diag = select(vec2<f32>(1.0), d_diag, diag_moving);
    let diagonals = select(vec2<f32>(T_FAR), vec2<f32>(p0.z - p0.x, -(p0.x + p0.z)) / safe_diag, diag_moving);
    var cuts = array<f32, 7>(0.0, planes.x, planes.y, planes.z, diagonals.x, diagonals.y, s_exit);
    // Mark the cuts on creases: x = 0 and z = 0 for e > 2, y = 0 for n > 2
    var creases = array<bool, 7>(false, params.x > 2.0, params.y > 2.0, params.x > 2.0, false, false, false);
    for (var i = 1u; i < SUPERELLIPSOID_PIECES; i++) {
        cuts[i] = clamp(cuts[i], 0.0, s_exit);
        var j = i;
        while j > 1u && cuts[j - 1u] > cuts[j] {
            let swap = cuts[j - 1u];
            cuts[j - 1u] = cuts[j];
            cuts[j] = swap;
            let swap_crease = creases[j - 1u];
            creases[j - 1u] = creases[j];
            creases[j] = swap_crease;
            j -= 1u;
        }
    }
    // Search for minima unless g is concave on each piece, for maxima unless it is convex
    let search_min = !(params.x >= 2.0 && params.y >= 2.0);
    let search_max = !(params.x <= 2.0 && params.y <= 2.0);
    // Sample the start, outside when the ray enters through a face
    var lo = superellipsoid_gauge_grad(p0, chord.powers);
    if t_near > 0.0 {
        lo.x = max(lo.x, 1.0);
    }
    for (var piece = 0u; piece < SUPERELLIPSOID_PIECES; piece++) {
        let s_lo = cuts[piece];
        let s_hi = cuts[piece + 1u];
        if s_hi <= s_lo || hits.count == MAX_SHAPE_HITS {
            continue;
        }
        // Take the signs of the coordinates on this piece from its midpoint, so slopes at its ends are one-sided
        let mid = p0 + (0.5 * (s_lo + s_hi)) * d;
        let signed_d = select(-d, d, mid >= vec3<f32>(0.0));
        // March the piece in equal cells from sample b to sample c, graded towards ends on creases
        let cells = u32(clamp(ceil((s_hi - s_lo) * (SUPERELLIPSOID_STEPS / SUPERELLIPSOID_DIAGONAL)), 2.0, SUPERELLIPSOID_STEPS));
        let ds = (s_hi - s_lo) / f32(cells);
        let lead = select(0u, 2u, creases[piece]);
        let trail = select(0u, 2u, creases[piece + 1u]);
        let total = cells + lead + trail;
        var sb = s_lo;
        var gb = lo.x - 1.0;
        var mb = dot(signed_d, lo.yzw);
        for (var k = 1u; k <= total; k++) {
            if hits.count == MAX_SHAPE_HITS {
                break;
            }
            var frac: f32;
            if k <= lead {
                frac = select(SUPERELLIPSOID_GRADE_FAR, SUPERELLIPSOID_GRADE_NEAR, k == 1u);
            } else if k - lead < cells {
                frac = f32(k - lead);
            } else {
                frac = f32(cells) - select(SUPERELLIPSOID_GRADE_FAR, SUPERELLIPSOID_GRADE_NEAR, k == total - 1u);
            }
            let sc = select(s_lo + ds * frac, s_hi, k == total);
            var c = superellipsoid_gauge_grad(p0 + sc * d, chord.powers);
            if sc == s_exit {
                // Leave the box outside, as the solid lies inside it
                c.x = max(c.x, 1.0);
            }
            let gc = c.x - 1.0;
            let mc = dot(signed_d, c.yzw);
            let allowed = select(search_min, search_max, superellipsoid_inside(gb));
            if superellipsoid_inside(gb) != superellipsoid_inside(gc) {
                // Refine a change of side between the two samples
                let kind = select(HIT_LEAVE, HIT_ENTER, superellipsoid_inside(gc));
                hit_list_insert(&hits, t_start + superellipsoid_refine(chord, sb, gb, sc, gc), hit_tag(0u, kind));
            } else if allowed {
                // Look for a pair hidden between samples on the same side
                superellipsoid_hidden_pair(chord, &hits, sb, gb, mb, sc, gc, mc);
            }
            sb = sc;
            gb = gc;
            mb = mc;
            lo = c;
        }
    }
    return hits;
}

fn superellipsoid_surface(p: vec3<f32>, params: vec4<f32>) -> ShapeSurface {
    // Differentiate the nested norms, restore the signs of the coordinates and scale the largest component to 1
    let grad = superellipsoid_gauge_grad(p, superellipsoid_powers(params));
    let partials = grad.yzw;
    let largest = max_component(partials);
    let signs = select(vec3<f32>(-1.0), vec3<f32>(1.0), p >= vec3<f32>(0.0));
    let n = signs * partials / largest;
    // Step to the surface along the gradient: p - (G - 1) grad / |grad|^2, with grad = largest * n
    let q = p - ((grad.x - 1.0) / (largest * dot(n, n))) * n;
    return ShapeSurface(q, n);
}
