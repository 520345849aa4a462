// The cone over 0 <= y <= 1. Twin: src/shapes/cone.rs.

fn intersect_cone(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>, flags: u32) -> HitList {
    var hits: HitList;
    return hits;
}

fn cone_surface(p: vec3<f32>, part: u32, params: vec4<f32>) -> ShapeSurface {
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}
