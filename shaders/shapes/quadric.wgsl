// The general quadric, optionally clipped to a box. Twin: src/shapes/quadric.rs.

fn intersect_quadric(o: vec3<f32>, d: vec3<f32>, data_offset: u32, flags: u32) -> HitList {
    var hits: HitList;
    return hits;
}

fn quadric_surface(p: vec3<f32>, part: u32, data_offset: u32) -> ShapeSurface {
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}
