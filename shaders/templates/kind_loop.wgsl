//! One shape kind's part of scene_hit.wgsl: its primitives in the order of
//! bvh::traverse over its BVH (the bounded ones), then the unbounded ones,
//! each tested at the one call of hit_kind_{{kind}}. Filled by `dispatch`
//! in src/gpu/shader.rs once per kind the scene holds: {{start}},
//! {{bounded}}, {{end}} and {{root}} read the kind's entries in the scene
//! record (its first primitive, its first unbounded one, the end of its
//! range, the root node of its BVH); {{walking}} says whether the kind has
//! a BVH to walk (`bounded > start`, or `false` for a kind the program
//! walks for no scene); {{step}} is bvh_step.wgsl. The whole loop is
//! skipped when the kind has no primitive: a loop that runs zero times
//! still costs lavapipe one pass of its body.
{
    let start = {{start}};
    let bounded = {{bounded}};
    let end = {{end}};
    let root = {{root}};
    if start < end {
        stack_len = 0u;
        current = 0u;
        var walking = {{walking}};
        // The current leaf's items still to test, then the unbounded ones
        var item = 0u;
        var leaf_end = 0u;
        var plain = bounded;
        loop {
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
            } else {
                break;
            }
            // A later primitive wins only if strictly nearer
            let h = hit_kind_{{kind}}(i, ray, best.t, any);
            if h.t > 0.0 && h.t < best.t {
                best = h;
                if any {
                    return best;
                }
            }
        }
    }
}
