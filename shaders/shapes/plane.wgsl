// The plane y = 0 with normal +y. Twin: src/shapes/plane.rs.

fn intersect_plane(o: vec3<f32>, d: vec3<f32>) -> HitList {
    var hits: HitList;
    if d.y != 0.0 {
        let kind = select(HIT_LEAVE, HIT_ENTER, d.y < 0.0);
        hit_list_insert(&hits, -o.y / d.y, hit_tag(0u, kind));
    }
    return hits;
}

fn plane_surface(p: vec3<f32>) -> ShapeSurface {
    return ShapeSurface(vec3<f32>(p.x, 0.0, p.z), vec3<f32>(0.0, 1.0, 0.0));
}
