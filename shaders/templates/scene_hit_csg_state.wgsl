//! The state of the CSG tree scene_hit.wgsl is evaluating, if any: its
//! postfix program (src/csg.rs, `program`) at shape_data[csg_base], of
//! csg_len instructions, the next one csg_pc, and the depth csg_sp of the
//! stack of interval lists (shaders/csg.wgsl). Used as it stands (no
//! placeholders) by `dispatch` in src/gpu/shader.rs for a program with
//! CSG trees.
var csg_running = false;
var csg_base = 0u;
var csg_len = 0u;
var csg_pc = 0u;
var csg_sp = 0u;
