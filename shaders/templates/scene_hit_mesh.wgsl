//! The body of scene_hit.wgsl's branch for a mesh instance `i`: the nearest
//! triangle of its mesh before the closest hit (with `any`, the first the
//! walk finds). Used as it stands (no placeholders) by `dispatch` in
//! src/gpu/shader.rs for a program with meshes at the top level.
found = intersect_mesh(i, ray, best.t, any);
