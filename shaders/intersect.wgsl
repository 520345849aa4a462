// The intersection loop over all primitives and the surface record of the
// shaded hit. Twin: src/cpu/intersect.rs.

struct Hit {
    t: f32,
    prim: u32,
    tag: u32,
}

struct Surface {
    p: vec3<f32>,
    p_mag: vec3<f32>,
    n: vec3<f32>,
    ns: vec3<f32>,
    p_object: vec3<f32>,
}

// scene_hit (with closest_hit and any_hit over it) is generated per scene by
// src/gpu/shader.rs: one loop visits the kinds present in the order of their
// tags, each kind's primitives in the order of its BVH walk, then its
// unbounded ones, and runs each CSG tree it meets, so every primitive and
// every CSG leaf is tested at one call of the generated leaf_hits (lavapipe
// inlines every call, and would otherwise compile a kind's code once per
// call site).

// intersect_mesh, the walk of a mesh instance's BVH, is generated with the
// same walk as the per-kind ones (src/gpu/shader.rs, bvh_walk).

fn hit_material(prim: u32, tag: u32) -> u32 {
    if primitives[prim].kind == SHAPE_MESH && (primitives[prim].flags & FLAG_MESH_MATERIALS) != 0u {
        return mesh_triangles[primitives[prim].data_offset + tag_part(tag)].w;
    }
    return primitives[prim].material;
}

fn surface_at(prim: u32, ray: Ray, t: f32, tag: u32) -> Surface {
    // Find the hit point in object space and project it onto the surface
    let od = object_ray(prim, ray);
    let s = shape_surface(prim, od.o + t * od.d, tag_part(tag));
    let p_object = s.p;
    let n_object = s.n;
    // Take the point to world space, with the magnitude of its terms
    let w = primitives[prim].world_from_object;
    let p = transform_point(w, p_object);
    let p_mag = abs(w[0].xyz) * abs(p_object.x)
        + abs(w[1].xyz) * abs(p_object.y)
        + abs(w[2].xyz) * abs(p_object.z)
        + abs(w[3].xyz);
    // Take the normal to world space by the inverse transpose
    var n = normalize(transform_normal(primitives[prim].normal_from_object, n_object));
    var ns = normalize(transform_normal(primitives[prim].normal_from_object, shading_normal(prim, p_object, tag_part(tag), n_object)));
    // A surface cut by a CSG difference is seen from inside its solid
    if (tag & HIT_FLIP) != 0u {
        n = -n;
        ns = -ns;
    }
    return Surface(p, p_mag, n, ns, p_object);
}

// The surface coordinates of a hit with tag `tag` on `prim` at its
// object-space surface point (the generated shape_uv holds the mesh case).
fn surface_uv(prim: u32, p_object: vec3<f32>, tag: u32) -> vec2<f32> {
    return shape_uv(prim, p_object, tag_part(tag));
}
