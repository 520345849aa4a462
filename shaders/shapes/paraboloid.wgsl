// The paraboloid y = x^2 + z^2, 0 <= y <= 1. Twin: src/shapes/paraboloid.rs.
// Parts: 0 the surface, 1 the cap at y = 1; inside is x^2 + z^2 < y. The
// solid's span along the ray is the overlap of the span inside the
// paraboloid and the span below the cap plane, so its crossings alternate
// by construction, even at the rim.

fn intersect_paraboloid(o: vec3<f32>, d: vec3<f32>, flags: u32) -> HitList {
    // Compute the surface quadratic x^2 + z^2 - y (half-b form; c summed in
    // the order a GPU compiler may impose, see shapes.wgsl)
    let a = d.x * d.x + d.z * d.z;
    let m = o.x * d.x + o.z * d.z;
    let half_b = m - 0.5 * d.y;
    let c = (o.x * o.x - o.y) + o.z * o.z;
    // Compute the discriminant as (dy / 4 - m) dy + a oy - (o x d)_y^2
    // (Lagrange's identity), which keeps its digits for distant rays
    let cross = o.x * d.z - o.z * d.x;
    let disc = (0.25 * d.y - m) * d.y + a * o.y - cross * cross;
    // Find the span of t inside x^2 + z^2 < y (empty when in > out)
    var side_in = T_FAR;
    var side_out = -T_FAR;
    if a > 0.0 {
        let roots = quadratic_roots(a, half_b, c, disc);
        if roots.found {
            side_in = roots.t0;
            side_out = roots.t1;
        }
    } else if half_b != 0.0 {
        // A ray parallel to the axis crosses the surface once, where
        // 2 half_b t + c changes sign
        let t_lin = -c / (2.0 * half_b);
        if half_b > 0.0 {
            side_in = -T_FAR;
            side_out = t_lin;
        } else {
            side_in = t_lin;
            side_out = T_FAR;
        }
    }
    // Find the span of t below the cap plane y = 1
    var cap_in = T_FAR;
    var cap_out = -T_FAR;
    if d.y > 0.0 {
        cap_in = -T_FAR;
        cap_out = (1.0 - o.y) / d.y;
    } else if d.y < 0.0 {
        cap_in = (1.0 - o.y) / d.y;
        cap_out = T_FAR;
    } else if o.y < 1.0 {
        cap_in = -T_FAR;
        cap_out = T_FAR;
    }
    // List the crossings
    var hits: HitList;
    if (flags & FLAG_OPEN) != 0u {
        insert_open_span(&hits, side_in, side_out, cap_in, cap_out);
    } else {
        insert_capped_span(&hits, side_in, side_out, cap_in, cap_out, 1u, 1u);
    }
    return hits;
}

fn paraboloid_uv(p: vec3<f32>, part: u32) -> vec2<f32> {
    if part == 0u {
        return vec2<f32>(longitude(p), p.y);
    }
    return disk_uv(p, 1.0);
}

fn paraboloid_surface(p: vec3<f32>, part: u32) -> ShapeSurface {
    if part == 1u {
        return ShapeSurface(vec3<f32>(p.x, 1.0, p.z), vec3<f32>(0.0, 1.0, 0.0));
    }
    // Project vertically onto the surface
    let y = p.x * p.x + p.z * p.z;
    return ShapeSurface(vec3<f32>(p.x, y, p.z), vec3<f32>(2.0 * p.x, -1.0, 2.0 * p.z));
}
