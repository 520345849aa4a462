//! The part of scene_hit.wgsl's loop that pushes the hits of a running CSG
//! tree's leaf as its intervals. Used as it stands (no placeholders) by
//! `dispatch` in src/gpu/shader.rs for a program with CSG trees.
if csg_running {
    leaf_intervals(csg_sp, hits, test);
    csg_sp++;
    continue;
}
