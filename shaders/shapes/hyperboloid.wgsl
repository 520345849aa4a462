// The hyperboloid x^2 + z^2 - y^2 = k, |y| <= h. Twin: src/shapes/hyperboloid.rs.
// k = params.x (1 one sheet, -1 two sheets), h = params.y. Parts: 0 the
// surface, 1 the cap at y = -h, 2 the cap at y = h; inside is
// x^2 + z^2 - y^2 < k. The inside of the surface along the ray is one span,
// two spans or the whole line; each is cut by the span between the cap
// planes, so a ray crosses at most four boundaries and they alternate by
// construction, even at the rims.

fn intersect_hyperboloid(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>, flags: u32) -> HitList {
    let k = params.x;
    let h = params.y;
    // Compute the surface quadratic x^2 + z^2 - y^2 - k (half-b form)
    let a = d.x * d.x + d.z * d.z - d.y * d.y;
    let half_b = o.x * d.x + o.z * d.z - o.y * d.y;
    let c = o.x * o.x + o.z * o.z - o.y * o.y - k;
    // Compute the discriminant by Lagrange's identity for the form
    // x^2 + z^2 - y^2: half_b^2 - a c = w_x^2 + w_z^2 - w_y^2 + k a with
    // w = o x d, which keeps its digits for distant rays
    let w = cross(o, d);
    let disc = w.x * w.x + w.z * w.z - w.y * w.y + k * a;
    // Find the (at most two) spans of t inside the surface (empty when in > out)
    var first_in = T_FAR;
    var first_out = -T_FAR;
    var second_in = T_FAR;
    var second_out = -T_FAR;
    if a > 0.0 {
        // A ray shallower than the asymptotic cone is inside between the roots
        let roots = quadratic_roots(a, half_b, c, disc);
        if roots.found {
            first_in = roots.t0;
            first_out = roots.t1;
        }
    } else if a < 0.0 {
        // A steeper ray is inside beyond the roots, or all along if it has none
        first_in = -T_FAR;
        first_out = T_FAR;
        let roots = quadratic_roots(a, half_b, c, disc);
        if roots.found {
            first_out = roots.t0;
            second_in = roots.t1;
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
    let slab = cap_slab(o.y, d.y, -h, h, 1u, 2u);
    let cap_in = slab.t_in;
    let cap_out = slab.t_out;
    let cap_in_part = slab.part_in;
    let cap_out_part = slab.part_out;
    // List the crossings, span by span
    var hits: HitList;
    if (flags & FLAG_OPEN) != 0u {
        insert_open_span(&hits, first_in, first_out, cap_in, cap_out);
        insert_open_span(&hits, second_in, second_out, cap_in, cap_out);
    } else {
        insert_capped_span(&hits, first_in, first_out, cap_in, cap_out, cap_in_part, cap_out_part);
        insert_capped_span(&hits, second_in, second_out, cap_in, cap_out, cap_in_part, cap_out_part);
    }
    return hits;
}

fn hyperboloid_uv(p: vec3<f32>, part: u32, params: vec4<f32>) -> vec2<f32> {
    let h = params.y;
    if part == 0u {
        return vec2<f32>(longitude(p), (p.y + h) / (2.0 * h));
    }
    return disk_uv(p, sqrt(params.x + h * h));
}

fn hyperboloid_surface(p: vec3<f32>, part: u32, params: vec4<f32>) -> ShapeSurface {
    let k = params.x;
    let h = params.y;
    if part == 1u {
        return ShapeSurface(vec3<f32>(p.x, -h, p.z), vec3<f32>(0.0, -1.0, 0.0));
    }
    if part == 2u {
        return ShapeSurface(vec3<f32>(p.x, h, p.z), vec3<f32>(0.0, 1.0, 0.0));
    }
    // Project onto the surface in its well-conditioned direction
    var q = p;
    if k > 0.0 {
        let y = clamp(p.y, -h, h);
        let len = sqrt(p.x * p.x + p.z * p.z);
        var scale = 1.0;
        if len > 0.0 {
            scale = sqrt(k + y * y) / len;
        }
        q = vec3<f32>(p.x * scale, y, p.z * scale);
    } else {
        let y = sqrt((p.x * p.x - k) + p.z * p.z);
        q.y = select(-y, y, p.y >= 0.0);
    }
    return ShapeSurface(q, vec3<f32>(q.x, -q.y, q.z));
}
