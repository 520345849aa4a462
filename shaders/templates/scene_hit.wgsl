//! scene_hit: the nearest hit of a ray before t_max among all the scene's
//! primitives, or with `any` the first hit found (twin of
//! cpu::intersect::scene_hit, visiting the primitives in its order: kind by
//! kind in the order of the tags, each kind's BVH walk (bvh::traverse's
//! order), then its unbounded primitives). trace_ray calls it from one
//! place for path and shadow rays alike, and one loop visits every kind and
//! every CSG tree's leaves, with one call of leaf_hits for all of them: a
//! driver that inlines every call (lavapipe) then compiles each kind's
//! intersection code once per program. Filled by `dispatch` in
//! src/gpu/shader.rs: {{kinds}} is the mask of the top-level kinds the
//! program visits; {{walking}} whether a kind's BVH is walked (`bounded >
//! start`, or `false` in a program that walks none) and {{step}} one step
//! of that walk (bvh_step.wgsl, or nothing); {{csg_state}},
//! {{csg_resume}} and {{csg_leaf}} run CSG trees (scene_hit_csg_*.wgsl,
//! or nothing for a program without them); {{select}} sorts a primitive
//! into a CSG tree to start, a mesh instance to walk (compound_branch.wgsl)
//! or a primitive to test at the one call.
fn scene_hit(ray: Ray, t_max: f32, any: bool) -> Hit {
    var best = Hit(t_max, NO_PRIMITIVE, 0u);
    let q = ray_box_query(ray.origin, ray.direction);
    // One traversal stack serves all the kinds' walks: WGSL zeroes every
    // function variable, and lavapipe pays for each one
    var stack: array<u32, BVH_STACK_SIZE>;
    var stack_len = 0u;
    var current = 0u;
    // The kinds still to visit, and the one being visited: its primitives
    // and the root of its BVH
    var kinds_left = {{kinds}};
    var start = 0u;
    var end = 0u;
    var root = 0u;
    var walking = false;
    // The current leaf's items still to test, then the unbounded ones
    var item = 0u;
    var leaf_end = 0u;
    var plain = 0u;
    {{csg_state}}
    loop {
        // A primitive whose hit list is wanted, and a hit to keep if nearest
        var test = NO_PRIMITIVE;
        var found = Hit(T_FAR, NO_PRIMITIVE, 0u);
        var next = true;
        {{csg_resume}}
        if next {
            // The scene's next primitive
            var i = 0u;
            if item < leaf_end {
                i = start + item;
                item++;
            } else if walking {
                {{step}}
                continue;
            } else if plain < end {
                i = plain;
                plain++;
            } else if kinds_left != 0u {
                // The next kind: its range, its BVH's root and its walk
                let k = countTrailingZeros(kinds_left);
                kinds_left &= kinds_left - 1u;
                start = scene.kind_start[k / 4u][k % 4u];
                plain = scene.kind_bounded[k / 4u][k % 4u];
                root = scene.kind_bvh[k / 4u][k % 4u];
                if k + 1u < KIND_TABLE_VEC4S * 4u {
                    end = scene.kind_start[(k + 1u) / 4u][(k + 1u) % 4u];
                } else {
                    end = scene.num_primitives;
                }
                let bounded = plain;
                walking = {{walking}};
                item = 0u;
                leaf_end = 0u;
                stack_len = 0u;
                current = 0u;
                continue;
            } else {
                break;
            }
            let kind = primitives[i].kind;
            {{select}}
        }
        if test != NO_PRIMITIVE {
            let hits = leaf_hits(test, ray);
            {{csg_leaf}}
            if hits.count > 0u {
                found = Hit(hits.t[0], test, hits.tag[0]);
            }
        }
        // A later primitive wins only if strictly nearer
        if found.t > 0.0 && found.t < best.t {
            best = found;
            if any {
                return best;
            }
        }
    }
    return best;
}
