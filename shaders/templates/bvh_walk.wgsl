//! The walk of one BVH, step for step as bvh::traverse documents it (its
//! visiting order is what makes both paths break ties alike). Filled by
//! `bvh_walk` in src/gpu/shader.rs: nodes from bvh_nodes[{{root}}] on,
//! culled against {{closest}}; {{leaf}} runs for each item of a reached
//! leaf, with `item` (relative to the BVH's first item) in scope. The
//! caller declares `q`, `stack`, `stack_len` and `current`.
loop {
    let node = bvh_nodes[{{root}} + current];
    // Visit the node if the ray enters its box before the closest hit
    if ray_box(q, node.bounds_min, node.bounds_max, {{closest}}) < {{closest}} {
        if bvh_is_leaf(node) {
            // Test the leaf's items in order; a later one wins only if strictly nearer
            for (var j = 0u; j < bvh_count(node); j++) {
                let item = node.offset + j;
                {{leaf}}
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
