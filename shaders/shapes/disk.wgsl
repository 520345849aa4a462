// The unit disk in y = 0. Twin: src/shapes/disk.rs.

fn intersect_disk(o: vec3<f32>, d: vec3<f32>) -> HitList {
    var hits: HitList;
    return hits;
}

fn disk_surface(p: vec3<f32>) -> ShapeSurface {
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}
