// The unit sphere at the origin. Twin: src/shapes/sphere.rs.

fn intersect_sphere(o: vec3<f32>, d: vec3<f32>) -> HitList {
    // Compute sphere quadratic coefficients (half-b form)
    let a = dot(d, d);
    let half_b = dot(o, d);
    let c = dot(o, o) - 1.0;
    // Compute the discriminant from the ray's closest approach to the centre
    // (Ray Tracing Gems ch. 7), which keeps its digits for distant rays
    let f = o - (half_b / a) * d;
    let lf = length(f);
    let disc = a * ((1.0 - lf) * (1.0 + lf));
    // List the roots in front of the origin
    var hits: HitList;
    let roots = quadratic_roots(a, half_b, c, disc);
    if roots.found {
        hit_list_insert(&hits, roots.t0, hit_tag(0u, HIT_ENTER));
        hit_list_insert(&hits, roots.t1, hit_tag(0u, HIT_LEAVE));
    }
    return hits;
}

fn sphere_surface(p: vec3<f32>) -> ShapeSurface {
    let on_surface = p / length(p);
    return ShapeSurface(on_surface, on_surface);
}
