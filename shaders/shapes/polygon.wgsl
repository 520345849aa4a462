// A planar polygon, optionally with holes, in y = 0, normal +y: an open
// surface, part 0. Its params.x edges are shape_data[data_offset + i] =
// (a.x, a.z, b.x, b.z), every loop closed; inside by the even-odd rule, with a
// half-open rule for points on edges and vertices. Twin: src/shapes/polygon.rs
// (its module doc states the rule and why a shared edge or vertex is counted
// exactly once).

// 1 / T_FAR: -o.y / d.y stays within T_FAR exactly when |o.y| * POLYGON_INV_T_FAR < |d.y|,
// a test that cannot overflow
const POLYGON_INV_T_FAR: f32 = 1.0e-30;

fn polygon_edge_crosses(e: vec4<f32>, x: f32, z: f32) -> bool {
    // Keep edges with one end at or below z and the other above it (half-open in z)
    let a_below = e.y <= z;
    let b_below = e.w <= z;
    if a_below == b_below {
        return false;
    }
    // Orient the edge upward, so that every polygon sharing it computes the same value
    let lo = select(e.zw, e.xy, a_below);
    let hi = select(e.xy, e.zw, a_below);
    // Count it when the point is strictly left of the upward edge (the crossing strictly right of x)
    return (hi.x - lo.x) * (z - lo.y) - (hi.y - lo.y) * (x - lo.x) > 0.0;
}

fn intersect_polygon(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>, data_offset: u32) -> HitList {
    var hits: HitList;
    // Skip rays parallel to the plane or crossing it beyond T_FAR (no division by a tiny d.y)
    if abs(o.y) * POLYGON_INV_T_FAR >= abs(d.y) {
        return hits;
    }
    // Intersect the plane y = 0, ahead of the origin
    let t = -o.y / d.y;
    if t <= 0.0 {
        return hits;
    }
    let x = o.x + t * d.x;
    let z = o.z + t * d.z;
    // Count the edges the half-line from (x, z) towards +x crosses: inside when odd
    let count = u32(params.x);
    var inside = false;
    for (var i = 0u; i < count; i += 1u) {
        if polygon_edge_crosses(shape_data[data_offset + i], x, z) {
            inside = !inside;
        }
    }
    if inside {
        hit_list_insert(&hits, t, hit_tag(0u, HIT_OPEN));
    }
    return hits;
}

fn polygon_surface(p: vec3<f32>) -> ShapeSurface {
    return ShapeSurface(vec3<f32>(p.x, 0.0, p.z), vec3<f32>(0.0, 1.0, 0.0));
}
