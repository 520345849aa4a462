// The hyperboloid x^2 + z^2 - y^2 = k, |y| <= h. Twin: src/shapes/hyperboloid.rs.

fn intersect_hyperboloid(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>, flags: u32) -> HitList {
    var hits: HitList;
    return hits;
}

fn hyperboloid_surface(p: vec3<f32>, part: u32, params: vec4<f32>) -> ShapeSurface {
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}
