// The intersection loop over all primitives and the surface record of the
// shaded hit. Twin: src/cpu/intersect.rs.

struct Hit {
    t: f32,
    prim: u32,
}

struct Surface {
    p: vec3<f32>,
    p_mag: vec3<f32>,
    n: vec3<f32>,
}

struct ObjectRay {
    o: vec3<f32>,
    d: vec3<f32>,
}

fn object_ray(prim: u32, ray: Ray) -> ObjectRay {
    let m = primitives[prim].object_from_world;
    let o = (m * vec4<f32>(ray.origin, 1.0)).xyz;
    let d = (m * vec4<f32>(ray.direction, 0.0)).xyz;
    return ObjectRay(o, d);
}

fn intersect_primitive(prim: u32, ray: Ray, t_max: f32) -> f32 {
    let od = object_ray(prim, ray);
    return intersect_shape(primitives[prim].kind, od.o, od.d, t_max);
}

fn closest_hit(ray: Ray, t_max: f32) -> Hit {
    var best = Hit(t_max, NO_PRIMITIVE);
    for (var i = 0u; i < frame.num_primitives; i++) {
        let t = intersect_primitive(i, ray, best.t);
        if t != NO_HIT {
            best = Hit(t, i);
        }
    }
    return best;
}

fn any_hit(ray: Ray, t_max: f32) -> bool {
    for (var i = 0u; i < frame.num_primitives; i++) {
        if intersect_primitive(i, ray, t_max) != NO_HIT {
            return true;
        }
    }
    return false;
}

fn surface_at(prim: u32, ray: Ray, t: f32) -> Surface {
    // Find the hit point in object space and project it onto the surface
    let od = object_ray(prim, ray);
    let s = shape_surface(primitives[prim].kind, od.o + t * od.d);
    let p_object = s.p;
    let n_object = s.n;
    // Take the point to world space, with the magnitude of its terms
    let w = primitives[prim].world_from_object;
    let p = (w * vec4<f32>(p_object, 1.0)).xyz;
    let p_mag = abs(w[0].xyz) * abs(p_object.x)
        + abs(w[1].xyz) * abs(p_object.y)
        + abs(w[2].xyz) * abs(p_object.z)
        + abs(w[3].xyz);
    // Take the normal to world space by the inverse transpose
    let n = normalize(primitives[prim].normal_from_object * n_object);
    return Surface(p, p_mag, n);
}
