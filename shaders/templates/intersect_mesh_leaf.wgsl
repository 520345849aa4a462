//! The test of one triangle `item` of a mesh in intersect_mesh.wgsl's walk,
//! keeping it if nearer than `best`, and with `any` ending the walk there.
//! Used as it stands (no placeholders) by `dispatch` in src/gpu/shader.rs
//! as the leaf of that walk.
let t = mesh_triangle_hit(od.o, od.d, tri_base + item);
if t > 0.0 && t < best.t {
    best = Hit(t, inst, hit_tag(item, HIT_OPEN));
    if any {
        return best;
    }
}
