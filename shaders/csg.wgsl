// Constructive solid geometry by interval lists. Twin: src/csg.rs (the
// design, the operations and the coincident-face rule are described there).

// The evaluation stack: CSG_MAX_STACK interval lists and a scratch list,
// stored flat (list j holds boundaries j * CSG_SLOTS..) so that no list is
// ever copied between functions. Even boundaries open an interval, odd ones
// close it.
struct CsgStack {
    count: array<u32, CSG_LISTS>,
    t: array<f32, CSG_STACK_SLOTS>,
    prim: array<u32, CSG_STACK_SLOTS>,
    tag: array<u32, CSG_STACK_SLOTS>,
}

var<private> csg: CsgStack;

// Appends a boundary to list `list` (dropped if full: the load-time bound
// keeps every list within its capacity)
fn csg_push(list: u32, t: f32, prim: u32, tag: u32) {
    let k = csg.count[list];
    if k < CSG_SLOTS {
        let i = list * CSG_SLOTS + k;
        csg.t[i] = t;
        csg.prim[i] = prim;
        csg.tag[i] = tag;
        csg.count[list] += 1u;
    }
}

fn leaf_intervals(list: u32, hits: HitList, prim: u32) {
    csg.count[list] = 0u;
    var inside = false;
    for (var k = 0u; k < hits.count; k++) {
        let t = hits.t[k];
        let tag = hits.tag[k];
        let kind = tag & 3u;
        // A leave with nothing open: at the first crossing the ray started
        // inside (open at 0); later, a tangent's repeat, ignored
        if kind == HIT_LEAVE && !inside && k == 0u {
            csg_push(list, 0.0, NO_PRIMITIVE, 0u);
            inside = true;
        }
        if kind == HIT_LEAVE && inside {
            csg_push(list, t, prim, tag);
            inside = false;
        } else if kind == HIT_ENTER && !inside {
            csg_push(list, t, prim, tag);
            inside = true;
        }
    }
    // Still inside after the last crossing: the ray never leaves
    if inside {
        csg_push(list, T_FAR, NO_PRIMITIVE, 0u);
    }
}

fn csg_inside(op: u32, in_a: bool, in_b: bool) -> bool {
    if op == CSG_INTERSECTION {
        return in_a && in_b;
    } else if op == CSG_DIFFERENCE {
        return in_a && !in_b;
    }
    return in_a || in_b;
}

fn csg_combine(a: u32, b: u32, op: u32) {
    let out = CSG_MAX_STACK;
    csg.count[out] = 0u;
    let na = csg.count[a];
    let nb = csg.count[b];
    var ia = 0u;
    var ib = 0u;
    var inside = false;
    while ia < na || ib < nb {
        // Take the next boundary of either list (a point is inside a list
        // after an even boundary)
        let i_a = a * CSG_SLOTS + min(ia, CSG_SLOTS - 1u);
        let i_b = b * CSG_SLOTS + min(ib, CSG_SLOTS - 1u);
        let from_a = ib >= nb || (ia < na && csg.t[i_a] <= csg.t[i_b]);
        var i: u32;
        var tag: u32;
        if from_a {
            i = i_a;
            tag = csg.tag[i];
            ia += 1u;
        } else {
            i = i_b;
            tag = csg.tag[i];
            if op == CSG_DIFFERENCE {
                tag ^= HIT_FLIP;
            }
            ib += 1u;
        }
        let t = csg.t[i];
        let prim = csg.prim[i];

        // Open, close or (a union's inner surface) split the result
        let now = csg_inside(op, ia % 2u == 1u, ib % 2u == 1u);
        if now != inside {
            csg_push(out, t, prim, tag);
        } else if now && op == CSG_UNION {
            csg_push(out, t, prim, tag);
            csg_push(out, t, prim, tag);
        }
        inside = now;
    }

    // Clean the result back into a
    csg.count[a] = 0u;
    let base = out * CSG_SLOTS;
    for (var j = 0u; j < csg.count[out] / 2u; j++) {
        let k = base + 2u * j;
        let t0 = csg.t[k];
        let t1 = csg.t[k + 1u];
        // Drop a sliver
        if t1 - t0 <= CSG_EPSILON * abs(t1) {
            continue;
        }
        // Close a hairline gap of a merge by moving the last interval's end
        let m = csg.count[a];
        if op == CSG_MERGE && m > 0u && t0 - csg.t[a * CSG_SLOTS + m - 1u] <= CSG_EPSILON * abs(t0) {
            let last = a * CSG_SLOTS + m - 1u;
            csg.t[last] = t1;
            csg.prim[last] = csg.prim[k + 1u];
            csg.tag[last] = csg.tag[k + 1u];
            continue;
        }
        csg_push(a, t0, csg.prim[k], csg.tag[k]);
        csg_push(a, t1, csg.prim[k + 1u], csg.tag[k + 1u]);
    }
}

fn csg_first_boundary(list: u32) -> Hit {
    let base = list * CSG_SLOTS;
    for (var i = base; i < base + csg.count[list]; i++) {
        if csg.t[i] > 0.0 && csg.prim[i] != NO_PRIMITIVE {
            return Hit(csg.t[i], csg.prim[i], csg.tag[i]);
        }
    }
    return Hit(T_FAR, NO_PRIMITIVE, 0u);
}

// The postfix program of a CSG root (see src/csg.rs, `program`) runs inside
// the generated scene_hit (src/gpu/shader.rs, scene_hit_csg_*.wgsl), whose
// one call of leaf_hits tests top-level primitives and CSG leaves alike: a
// driver that inlines every call (lavapipe) then compiles each kind's
// intersection code once, not again for the leaves.
