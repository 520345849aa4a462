// The superellipsoid. Twin: src/shapes/superellipsoid.rs.

fn intersect_superellipsoid(o: vec3<f32>, d: vec3<f32>, params: vec4<f32>) -> HitList {
    var hits: HitList;
    return hits;
}

fn superellipsoid_surface(p: vec3<f32>, params: vec4<f32>) -> ShapeSurface {
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}
