//! One step of the walk of a kind's BVH in kind_loop.wgsl, in the order of
//! bvh::traverse (and of bvh_walk.wgsl): visit the node at `current` if the
//! ray enters its box before the closest hit; a leaf hands its items to the
//! loop (`item`..`leaf_end`), an interior node goes to its near child and
//! pushes the far one; otherwise resume at the most recently pushed far
//! child, or end the walk (`walking`). Filled by `dispatch` in
//! src/gpu/shader.rs, with no placeholders; the caller declares `q`,
//! `root`, `stack`, `stack_len`, `current`, `walking`, `item` and
//! `leaf_end`. Popping before a leaf's items are tested visits the same
//! nodes as popping after: the pop reads only the stack, and the next
//! node's box is tested once those items are done, against the same
//! closest hit.
let node = bvh_nodes[root + current];
var resume = true;
if ray_box(q, node.bounds_min, node.bounds_max, best.t) < best.t {
    if bvh_is_leaf(node) {
        item = node.offset;
        leaf_end = node.offset + bvh_count(node);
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
        resume = false;
    }
}
if resume {
    if stack_len == 0u {
        walking = false;
    } else {
        stack_len--;
        current = stack[stack_len];
    }
}
