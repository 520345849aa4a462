// The plane y = 0 with normal +y. Twin: src/shapes/plane.rs.

fn intersect_plane(o: vec3<f32>, d: vec3<f32>, t_max: f32) -> f32 {
    if d.y == 0.0 {
        return NO_HIT;
    }
    let t = -o.y / d.y;
    if t > 0.0 && t < t_max {
        return t;
    }
    return NO_HIT;
}

fn plane_surface(p: vec3<f32>) -> ShapeSurface {
    return ShapeSurface(vec3<f32>(p.x, 0.0, p.z), vec3<f32>(0.0, 1.0, 0.0));
}
