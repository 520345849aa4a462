// The unit sphere at the origin. Twin: src/shapes/sphere.rs.

fn intersect_sphere(o: vec3<f32>, d: vec3<f32>, t_max: f32) -> f32 {
    // Compute sphere quadratic coefficients (half-b form)
    let a = dot(d, d);
    let half_b = dot(o, d);
    let c = dot(o, o) - 1.0;
    // Compute the discriminant from the ray's closest approach to the centre
    // (Ray Tracing Gems ch. 7), which keeps its digits for distant rays
    let f = o - (half_b / a) * d;
    let lf = length(f);
    let disc = a * ((1.0 - lf) * (1.0 + lf));
    // Take the nearest root in range
    let roots = quadratic_roots(a, half_b, c, disc);
    if !roots.found {
        return NO_HIT;
    }
    if roots.t0 > 0.0 && roots.t0 < t_max {
        return roots.t0;
    }
    if roots.t1 > 0.0 && roots.t1 < t_max {
        return roots.t1;
    }
    return NO_HIT;
}

struct ShapeSurface {
    p: vec3<f32>,
    n: vec3<f32>,
}

fn sphere_surface(p: vec3<f32>) -> ShapeSurface {
    let on_surface = p / length(p);
    return ShapeSurface(on_surface, on_surface);
}
