// The unit disk in y = 0, normal +y: an open surface, part 0. Twin:
// src/shapes/disk.rs (see its module doc for the rules on parallel rays).

// 1 / T_FAR: -o.y / d.y stays within T_FAR exactly when |o.y| * DISK_INV_T_FAR < |d.y|,
// a test that cannot overflow
const DISK_INV_T_FAR: f32 = 1.0e-30;

fn intersect_disk(o: vec3<f32>, d: vec3<f32>) -> HitList {
    var hits: HitList;
    // Skip rays parallel to the plane or crossing it beyond T_FAR (no division by a tiny d.y)
    if abs(o.y) * DISK_INV_T_FAR >= abs(d.y) {
        return hits;
    }
    // Intersect the plane y = 0 and keep the point if it lies in the disk
    let t = -o.y / d.y;
    let x = o.x + t * d.x;
    let z = o.z + t * d.z;
    if x * x + z * z <= 1.0 {
        hit_list_insert(&hits, t, hit_tag(0u, HIT_OPEN));
    }
    return hits;
}

fn disk_surface(p: vec3<f32>) -> ShapeSurface {
    return ShapeSurface(vec3<f32>(p.x, 0.0, p.z), vec3<f32>(0.0, 1.0, 0.0));
}
