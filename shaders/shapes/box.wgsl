// The cube [-1, 1]^3, by the slab method. Parts 0..5: faces -x, +x, -y, +y,
// -z, +z. Twin: src/shapes/box.rs (see its module doc for the boundary rules
// and why nothing divides by zero).

// 1 / T_FAR: num / d stays within T_FAR exactly when |num| * BOX_INV_T_FAR < |d|,
// a test that cannot overflow
const BOX_INV_T_FAR: f32 = 1.0e-30;

fn box_plane_t(num: f32, d: f32) -> f32 {
    // Divide only when the quotient is known to stay below T_FAR
    if abs(num) * BOX_INV_T_FAR < abs(d) {
        return num / d;
    }
    return select(-T_FAR, T_FAR, (num < 0.0) == (d < 0.0));
}

fn intersect_box(o: vec3<f32>, d: vec3<f32>) -> HitList {
    var hits: HitList;
    var t_enter = -T_FAR;
    var t_leave = T_FAR;
    var enter_part = 0u;
    var leave_part = 0u;
    for (var axis = 0u; axis < 3u; axis++) {
        let o_i = o[axis];
        let d_i = d[axis];
        // Handle an axis the ray does not move along: inside the slab for every t, or never
        if d_i == 0.0 {
            if o_i < -1.0 || o_i > 1.0 {
                return hits;
            }
            continue;
        }
        // Find where the ray crosses the slab's two planes
        let t_lo = box_plane_t(-1.0 - o_i, d_i);
        let t_hi = box_plane_t(1.0 - o_i, d_i);
        // Order them: moving towards +axis, the ray meets the -axis face first
        let lo_part = 2u * axis;
        let positive = d_i > 0.0;
        let t_near = select(t_hi, t_lo, positive);
        let near_part = select(lo_part + 1u, lo_part, positive);
        let t_far = select(t_lo, t_hi, positive);
        let far_part = select(lo_part, lo_part + 1u, positive);
        // Narrow the interval, keeping the face of each bound (lower axis wins ties)
        if t_near > t_enter {
            t_enter = t_near;
            enter_part = near_part;
        }
        if t_far < t_leave {
            t_leave = t_far;
            leave_part = far_part;
        }
    }
    // Report the crossings when the slab intervals overlap, except those clamped to T_FAR
    if t_enter <= t_leave {
        if t_enter < T_FAR {
            hit_list_insert(&hits, t_enter, hit_tag(enter_part, HIT_ENTER));
        }
        if t_leave < T_FAR {
            hit_list_insert(&hits, t_leave, hit_tag(leave_part, HIT_LEAVE));
        }
    }
    return hits;
}

fn box_uv(p: vec3<f32>, part: u32) -> vec2<f32> {
    var f = vec2<f32>(p.x, p.y);
    if part == 0u {
        f = vec2<f32>(p.z, p.y);
    } else if part == 1u {
        f = vec2<f32>(-p.z, p.y);
    } else if part == 2u {
        f = vec2<f32>(p.x, p.z);
    } else if part == 3u {
        f = vec2<f32>(p.x, -p.z);
    } else if part == 4u {
        f = vec2<f32>(-p.x, p.y);
    }
    return vec2<f32>(0.5) + 0.5 * f;
}

fn box_surface(p: vec3<f32>, part: u32) -> ShapeSurface {
    // Find the face's axis and side
    let axis = part / 2u;
    let side = select(-1.0, 1.0, part % 2u == 1u);
    // Snap the point onto the face
    var on_face = clamp(p, vec3<f32>(-1.0), vec3<f32>(1.0));
    on_face[axis] = side;
    var n = vec3<f32>(0.0);
    n[axis] = side;
    return ShapeSurface(on_face, n);
}
