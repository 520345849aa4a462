// One triangle. Twin: src/shapes/triangle.rs.

fn intersect_triangle(o: vec3<f32>, d: vec3<f32>, data_offset: u32) -> HitList {
    var hits: HitList;
    return hits;
}

fn triangle_surface(p: vec3<f32>, data_offset: u32, flags: u32) -> ShapeSurface {
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}
