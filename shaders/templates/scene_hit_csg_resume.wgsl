//! The part of scene_hit.wgsl's loop that goes on with a running CSG tree
//! (twin of csg::intersect_csg): the tree's operations up to its next
//! leaf, which the loop's one call of leaf_hits then tests, or at the
//! program's end the tree's nearest surface. Used as it stands (no
//! placeholders) by `dispatch` in src/gpu/shader.rs for a program with CSG
//! trees.
if csg_running {
    next = false;
    loop {
        if csg_pc >= csg_len {
            break;
        }
        let ins = shape_data[csg_base + 1u + csg_pc];
        csg_pc++;
        let op = u32(ins.x);
        if op == CSG_LEAF {
            // A leaf's intervals are pushed once the loop has its hits
            if csg_sp < CSG_MAX_STACK {
                test = u32(ins.y);
                break;
            }
        } else if csg_sp >= 2u {
            // Combine the two lists on top
            csg_combine(csg_sp - 2u, csg_sp - 1u, op);
            csg_sp -= 1u;
        }
    }
    if test == NO_PRIMITIVE {
        // The tree is done: the leaf owning its nearest surface
        found = csg_first_boundary(0u);
        csg_running = false;
    }
}
