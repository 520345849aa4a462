// The cube [-1, 1]^3. Twin: src/shapes/box.rs.

fn intersect_box(o: vec3<f32>, d: vec3<f32>) -> HitList {
    var hits: HitList;
    return hits;
}

fn box_surface(p: vec3<f32>, part: u32) -> ShapeSurface {
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}
