// The cylinder x^2 + z^2 = 1, 0 <= y <= 1. Twin: src/shapes/cylinder.rs.

fn intersect_cylinder(o: vec3<f32>, d: vec3<f32>, flags: u32) -> HitList {
    var hits: HitList;
    return hits;
}

fn cylinder_surface(p: vec3<f32>, part: u32) -> ShapeSurface {
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}
