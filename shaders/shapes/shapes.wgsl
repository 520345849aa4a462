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

// The dispatch on the kind tag (intersect_shape, shape_surface,
// shading_normal) is generated per scene by src/gpu/shader.rs, for the kinds
// the scene holds only: drivers that run every branch under a mask
// (lavapipe) would otherwise pay for every shape's code on every test.
