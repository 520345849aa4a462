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

// closest_hit and any_hit are generated per scene by src/gpu/shader.rs: per
// shape kind present, the walk of the kind's BVH and a loop over its
// unbounded primitives, so each test runs only its own shape's code
// (lavapipe runs every branch of a dispatch under a mask).

fn intersect_mesh(inst: u32, ray: Ray, t_max: f32) -> Hit {
    let od = object_ray(inst, ray);
    let q = ray_box_query(od.o, od.d);
    let root = u32(primitives[inst].params.x);
    let tri_base = primitives[inst].data_offset;
    var best = Hit(t_max, NO_PRIMITIVE, 0u);
    var stack: array<u32, BVH_STACK_SIZE>;
    var stack_len = 0u;
    var current = 0u;
    loop {
        let node = bvh_nodes[root + current];
        // Visit the node if the ray enters its box before the closest hit
        if ray_box(q, node.bounds_min, node.bounds_max, best.t) < best.t {
            if bvh_is_leaf(node) {
                // Test the leaf's items in order; a later one wins only if strictly nearer
                for (var j = 0u; j < bvh_count(node); j++) {
                    let tri = node.offset + j;
                    let t = mesh_triangle_hit(od.o, od.d, tri_base + tri);
                    if t > 0.0 && t < best.t {
                        best = Hit(t, inst, hit_tag(tri, HIT_OPEN));
                    }
                }
            } else if stack_len < BVH_STACK_SIZE {
                // Go to the near child, pushing the far one
                if bvh_dir_is_neg(q, bvh_axis(node)) {
                    stack[stack_len] = current + 1u;
                    current = node.offset;
                } else {
                    stack[stack_len] = node.offset;
                    current = current + 1u;
                }
                stack_len++;
                continue;
            }
        }
        // Resume at the most recently pushed far child
        if stack_len == 0u {
            break;
        }
        stack_len--;
        current = stack[stack_len];
    }
    return best;
}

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
    let p = (w * vec4<f32>(p_object, 1.0)).xyz;
    let p_mag = abs(w[0].xyz) * abs(p_object.x)
        + abs(w[1].xyz) * abs(p_object.y)
        + abs(w[2].xyz) * abs(p_object.z)
        + abs(w[3].xyz);
    // Take the normal to world space by the inverse transpose
    var n = normalize(primitives[prim].normal_from_object * n_object);
    var ns = normalize(primitives[prim].normal_from_object * shading_normal(prim, p_object, tag_part(tag), n_object));
    // A surface cut by a CSG difference is seen from inside its solid
    if (tag & HIT_FLIP) != 0u {
        n = -n;
        ns = -ns;
    }
    return Surface(p, p_mag, n, ns);
}
