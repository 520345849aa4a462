//! The start of a CSG tree's evaluation in scene_hit.wgsl, the body of its
//! branch for a CSG root `i`: the loop runs the tree's program from its
//! next pass on. Used as it stands (no placeholders) by `dispatch` in
//! src/gpu/shader.rs for a program with CSG trees.
csg_running = true;
csg_base = primitives[i].data_offset;
csg_len = u32(shape_data[csg_base].x);
csg_pc = 0u;
csg_sp = 0u;
continue;
