// Hit lists and dispatch on the shape kind tag. Twin: src/shapes/mod.rs.

struct HitList {
    count: u32,
    t: array<f32, MAX_SHAPE_HITS>,
    tag: array<u32, MAX_SHAPE_HITS>,
}

struct ShapeSurface {
    p: vec3<f32>,
    n: vec3<f32>,
}

fn hit_tag(part: u32, kind: u32) -> u32 {
    return (part << 2u) | kind;
}

fn tag_part(tag: u32) -> u32 {
    return tag >> 2u;
}

fn tag_kind(tag: u32) -> u32 {
    return tag & 3u;
}

// Keeps the list sorted; an equal t goes after the entries already there
// (strict comparison), which keeps leave-then-enter order at tangents. The
// shifts are unrolled (MAX_SHAPE_HITS - 1 = 3 of them) rather than looped:
// lavapipe ends all loops of an invocation after 65535 iterations in total
// (see src/gpu/renderer.rs), and this runs for every crossing of every ray.
fn hit_list_insert(list: ptr<function, HitList>, t: f32, tag: u32) {
    if t <= 0.0 {
        return;
    }
    // Find where t goes, shifting later entries up (the last falls off when full)
    var i = (*list).count;
    if i == MAX_SHAPE_HITS {
        if t >= (*list).t[MAX_SHAPE_HITS - 1u] {
            return;
        }
        i = MAX_SHAPE_HITS - 1u;
    } else {
        (*list).count += 1u;
    }
    if i > 0u && (*list).t[i - 1u] > t {
        (*list).t[i] = (*list).t[i - 1u];
        (*list).tag[i] = (*list).tag[i - 1u];
        i -= 1u;
    }
    if i > 0u && (*list).t[i - 1u] > t {
        (*list).t[i] = (*list).t[i - 1u];
        (*list).tag[i] = (*list).tag[i - 1u];
        i -= 1u;
    }
    if i > 0u && (*list).t[i - 1u] > t {
        (*list).t[i] = (*list).t[i - 1u];
        (*list).tag[i] = (*list).tag[i - 1u];
        i -= 1u;
    }
    (*list).t[i] = t;
    (*list).tag[i] = tag;
}

// The dispatches below are if-chains rather than switches, which lavapipe
// also runs as loops (see hit_list_insert).
fn intersect_shape(prim: u32, o: vec3<f32>, d: vec3<f32>) -> HitList {
    let params = primitives[prim].params;
    let flags = primitives[prim].flags;
    let data_offset = primitives[prim].data_offset;
    let kind = primitives[prim].kind;
    if kind == SHAPE_SPHERE {
        return intersect_sphere(o, d);
    } else if kind == SHAPE_PLANE {
        return intersect_plane(o, d);
    } else if kind == SHAPE_BOX {
        return intersect_box(o, d);
    } else if kind == SHAPE_DISK {
        return intersect_disk(o, d);
    } else if kind == SHAPE_CYLINDER {
        return intersect_cylinder(o, d, flags);
    } else if kind == SHAPE_CONE {
        return intersect_cone(o, d, params, flags);
    } else if kind == SHAPE_PARABOLOID {
        return intersect_paraboloid(o, d, flags);
    } else if kind == SHAPE_HYPERBOLOID {
        return intersect_hyperboloid(o, d, params, flags);
    } else if kind == SHAPE_QUADRIC {
        return intersect_quadric(o, d, data_offset, flags);
    } else if kind == SHAPE_TORUS {
        return intersect_torus(o, d, params);
    } else if kind == SHAPE_SUPERELLIPSOID {
        return intersect_superellipsoid(o, d, params);
    } else if kind == SHAPE_TRIANGLE {
        return intersect_triangle(o, d, data_offset);
    }
    var none: HitList;
    return none;
}

fn shape_surface(prim: u32, p: vec3<f32>, part: u32) -> ShapeSurface {
    let params = primitives[prim].params;
    let data_offset = primitives[prim].data_offset;
    let kind = primitives[prim].kind;
    if kind == SHAPE_SPHERE {
        return sphere_surface(p);
    } else if kind == SHAPE_PLANE {
        return plane_surface(p);
    } else if kind == SHAPE_BOX {
        return box_surface(p, part);
    } else if kind == SHAPE_DISK {
        return disk_surface(p);
    } else if kind == SHAPE_CYLINDER {
        return cylinder_surface(p, part);
    } else if kind == SHAPE_CONE {
        return cone_surface(p, part, params);
    } else if kind == SHAPE_PARABOLOID {
        return paraboloid_surface(p, part);
    } else if kind == SHAPE_HYPERBOLOID {
        return hyperboloid_surface(p, part, params);
    } else if kind == SHAPE_QUADRIC {
        return quadric_surface(p, part, data_offset);
    } else if kind == SHAPE_TORUS {
        return torus_surface(p, params);
    } else if kind == SHAPE_SUPERELLIPSOID {
        return superellipsoid_surface(p, params);
    } else if kind == SHAPE_TRIANGLE {
        return triangle_surface(p, data_offset);
    }
    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));
}

fn shading_normal(prim: u32, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let kind = primitives[prim].kind;
    if kind == SHAPE_TRIANGLE {
        return triangle_shading_normal(p, primitives[prim].data_offset, primitives[prim].flags, n);
    }
    return n;
}
