// The cylinder x^2 + z^2 = 1, 0 <= y <= 1. Twin: src/shapes/cylinder.rs.
// Parts: 0 the side, 1 the cap at y = 0, 2 the cap at y = 1. The solid's
// span along the ray is the overlap of the span inside the infinite cylinder
// and the span between the cap planes, so its crossings alternate by
// construction, even at the rims.

fn intersect_cylinder(o: vec3<f32>, d: vec3<f32>, flags: u32) -> HitList {
    // Compute the side quadratic x^2 + z^2 - 1 (half-b form; c summed in
    // the order a GPU compiler may impose, see shapes.wgsl)
    let a = d.x * d.x + d.z * d.z;
    let half_b = o.x * d.x + o.z * d.z;
    let c = (o.x * o.x - 1.0) + o.z * o.z;
    // Compute the discriminant as a - (o x d)_y^2 (Lagrange's identity),
    // which keeps its digits for distant rays
    let cross = o.x * d.z - o.z * d.x;
    let disc = a - cross * cross;
    // Find the span of t inside the infinite cylinder (empty when in > out)
    var side_in = T_FAR;
    var side_out = -T_FAR;
    if a > 0.0 {
        let roots = quadratic_roots(a, half_b, c, disc);
        if roots.found {
            side_in = roots.t0;
            side_out = roots.t1;
        }
    } else if c < 0.0 {
        // A ray along the axis inside the cylinder never crosses the side
        side_in = -T_FAR;
        side_out = T_FAR;
    }
    // Find the span of t between the cap planes y = 0 and y = 1
    let slab = cap_slab(o.y, d.y, 0.0, 1.0, 1u, 2u);
    let cap_in = slab.t_in;
    let cap_out = slab.t_out;
    let cap_in_part = slab.part_in;
    let cap_out_part = slab.part_out;
    // List the crossings
    var hits: HitList;
    if (flags & FLAG_OPEN) != 0u {
        insert_open_span(&hits, side_in, side_out, cap_in, cap_out);
    } else {
        insert_capped_span(&hits, side_in, side_out, cap_in, cap_out, cap_in_part, cap_out_part);
    }
    return hits;
}

fn cylinder_uv(p: vec3<f32>, part: u32) -> vec2<f32> {
    if part == 0u {
        return vec2<f32>(longitude(p), p.y);
    }
    return disk_uv(p, 1.0);
}

fn cylinder_surface(p: vec3<f32>, part: u32) -> ShapeSurface {
    if part == 1u {
        return ShapeSurface(vec3<f32>(p.x, 0.0, p.z), vec3<f32>(0.0, -1.0, 0.0));
    }
    if part == 2u {
        return ShapeSurface(vec3<f32>(p.x, 1.0, p.z), vec3<f32>(0.0, 1.0, 0.0));
    }
    // Project radially onto the side, keeping the height between the caps
    let inv_len = 1.0 / sqrt(p.x * p.x + p.z * p.z);
    let x = p.x * inv_len;
    let z = p.z * inv_len;
    return ShapeSurface(vec3<f32>(x, clamp(p.y, 0.0, 1.0), z), vec3<f32>(x, 0.0, z));
}
