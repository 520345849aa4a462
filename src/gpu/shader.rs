//! Assembles the WGSL program. WGSL has no `#include`, so the files in
//! `shaders/` are joined in a fixed order after a generated prelude that
//! holds every constant the Rust side also uses, so no constant is typed
//! twice.

// casts here are reviewed with the shape registry
#![allow(clippy::cast_possible_truncation)]

use crate::bvh::traverse::{BVH_BOX_MISS, BVH_FAR_SCALE, BVH_MIN_DIR};
use crate::bvh::{BVH_MAX_LEAF_SIZE, BVH_STACK_SIZE};
use crate::csg::{
    CSG_DIFFERENCE, CSG_EPSILON, CSG_INTERSECTION, CSG_LEAF, CSG_MAX_INTERVALS, CSG_MAX_STACK, CSG_MERGE, CSG_SLOTS,
    CSG_UNION,
};
use crate::math::{NO_HIT, OFFSET_SCALE, T_FAR};
use crate::scene::MAX_TRACE_DEPTH;
use crate::shapes::{
    FLAG_CLIPPED, FLAG_MESH_MATERIALS, FLAG_OPEN, FLAG_SMOOTH, HIT_ENTER, HIT_FLIP, HIT_LEAVE, HIT_OPEN,
    MAX_SHAPE_HITS, SHAPE_BOX, SHAPE_CONE, SHAPE_CSG, SHAPE_CYLINDER, SHAPE_DISK, SHAPE_HYPERBOLOID, SHAPE_MESH,
    SHAPE_PARABOLOID, SHAPE_PLANE, SHAPE_QUADRIC, SHAPE_SPHERE, SHAPE_SUPERELLIPSOID, SHAPE_TORUS, SHAPE_TRIANGLE,
};
use crate::shared::{KIND_SLOTS, LIGHT_DIRECTIONAL, LIGHT_POINT, NO_PRIMITIVE};

/// Workgroup width of the render kernel, in pixels.
pub const WORKGROUP_SIZE_X: u32 = 8;
/// Workgroup height of the render kernel, in pixels.
pub const WORKGROUP_SIZE_Y: u32 = 8;

/// The entry point of the render kernel.
pub const ENTRY_POINT: &str = "render_tile";

/// The entry point of the ray-batch kernel (tests).
pub const RAY_BATCH_ENTRY_POINT: &str = "intersect_rays";

/// A shader file's name (under `shaders/`) and its source, embedded at
/// compile time.
macro_rules! wgsl {
    ($name:literal) => {
        ($name, include_str!(concat!("../../shaders/", $name)))
    };
}

/// The shader files in the order they are joined.
pub const SHADER_FILES: &[(&str, &str)] = &[
    wgsl!("layout.wgsl"),
    wgsl!("math.wgsl"),
    wgsl!("bvh.wgsl"),
    wgsl!("sampling.wgsl"),
    wgsl!("shapes/shapes.wgsl"),
    wgsl!("shapes/sphere.wgsl"),
    wgsl!("shapes/plane.wgsl"),
    wgsl!("shapes/box.wgsl"),
    wgsl!("shapes/disk.wgsl"),
    wgsl!("shapes/cylinder.wgsl"),
    wgsl!("shapes/cone.wgsl"),
    wgsl!("shapes/paraboloid.wgsl"),
    wgsl!("shapes/hyperboloid.wgsl"),
    wgsl!("shapes/quadric.wgsl"),
    wgsl!("shapes/torus.wgsl"),
    wgsl!("shapes/superellipsoid.wgsl"),
    wgsl!("shapes/triangle.wgsl"),
    wgsl!("shapes/mesh.wgsl"),
    wgsl!("camera.wgsl"),
    wgsl!("intersect.wgsl"),
    wgsl!("csg.wgsl"),
    wgsl!("shade.wgsl"),
    wgsl!("trace.wgsl"),
    wgsl!("ray_batch.wgsl"),
];

/// An f32 as a WGSL literal that parses back to the same value.
fn f32_literal(x: f32) -> String {
    // `{:e}` prints the shortest decimal that round-trips
    format!("{x:e}")
}

/// The generated prelude: constants shared with the Rust code.
pub fn prelude() -> String {
    let u32s: &[(&str, u32)] = &[
        ("SHAPE_SPHERE", SHAPE_SPHERE),
        ("SHAPE_PLANE", SHAPE_PLANE),
        ("SHAPE_BOX", SHAPE_BOX),
        ("SHAPE_DISK", SHAPE_DISK),
        ("SHAPE_CYLINDER", SHAPE_CYLINDER),
        ("SHAPE_CONE", SHAPE_CONE),
        ("SHAPE_PARABOLOID", SHAPE_PARABOLOID),
        ("SHAPE_HYPERBOLOID", SHAPE_HYPERBOLOID),
        ("SHAPE_QUADRIC", SHAPE_QUADRIC),
        ("SHAPE_TORUS", SHAPE_TORUS),
        ("SHAPE_SUPERELLIPSOID", SHAPE_SUPERELLIPSOID),
        ("SHAPE_TRIANGLE", SHAPE_TRIANGLE),
        ("FLAG_OPEN", FLAG_OPEN),
        ("FLAG_CLIPPED", FLAG_CLIPPED),
        ("FLAG_SMOOTH", FLAG_SMOOTH),
        ("HIT_LEAVE", HIT_LEAVE),
        ("HIT_ENTER", HIT_ENTER),
        ("HIT_OPEN", HIT_OPEN),
        ("HIT_FLIP", HIT_FLIP),
        ("SHAPE_CSG", SHAPE_CSG),
        ("SHAPE_MESH", SHAPE_MESH),
        ("FLAG_MESH_MATERIALS", FLAG_MESH_MATERIALS),
        ("CSG_LEAF", CSG_LEAF),
        ("CSG_UNION", CSG_UNION),
        ("CSG_INTERSECTION", CSG_INTERSECTION),
        ("CSG_DIFFERENCE", CSG_DIFFERENCE),
        ("CSG_MERGE", CSG_MERGE),
        ("CSG_MAX_INTERVALS", CSG_MAX_INTERVALS as u32),
        ("CSG_MAX_STACK", CSG_MAX_STACK as u32),
        ("CSG_SLOTS", CSG_SLOTS as u32),
        ("CSG_LISTS", CSG_MAX_STACK as u32 + 1),
        ("CSG_STACK_SLOTS", (CSG_MAX_STACK as u32 + 1) * CSG_SLOTS as u32),
        ("MAX_SHAPE_HITS", MAX_SHAPE_HITS as u32),
        ("LIGHT_POINT", LIGHT_POINT),
        ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
        ("MAX_TRACE_DEPTH", MAX_TRACE_DEPTH),
        ("BVH_MAX_LEAF_SIZE", BVH_MAX_LEAF_SIZE as u32),
        ("BVH_STACK_SIZE", BVH_STACK_SIZE as u32),
        ("NO_PRIMITIVE", NO_PRIMITIVE),
        ("WORKGROUP_SIZE_X", WORKGROUP_SIZE_X),
        ("WORKGROUP_SIZE_Y", WORKGROUP_SIZE_Y),
        ("KIND_TABLE_VEC4S", (KIND_SLOTS / 4) as u32),
    ];
    let f32s: &[(&str, f32)] = &[
        ("T_FAR", T_FAR),
        ("NO_HIT", NO_HIT),
        ("OFFSET_SCALE", OFFSET_SCALE),
        ("CSG_EPSILON", CSG_EPSILON),
        ("BVH_MIN_DIR", BVH_MIN_DIR),
        ("BVH_BOX_MISS", BVH_BOX_MISS),
        ("BVH_FAR_SCALE", BVH_FAR_SCALE),
    ];
    let mut s = String::from("// Generated by glint from its Rust constants (src/gpu/shader.rs).\n");
    for (name, v) in u32s {
        s.push_str(&format!("const {name}: u32 = {v}u;\n"));
    }
    for (name, v) in f32s {
        s.push_str(&format!("const {name}: f32 = {};\n", f32_literal(*v)));
    }
    s
}

/// Every shape kind: its tag's WGSL name, the WGSL intersection call and
/// the WGSL surface call (with `o`, `d`, `p`, `part`, `params`, `flags` and
/// `data_offset` in scope). Twin of the `match` in `shapes::intersect_shape`
/// and `shapes::shape_surface`.
const SHAPE_DISPATCH: &[(u32, &str, &str, &str)] = &[
    (SHAPE_SPHERE, "SHAPE_SPHERE", "intersect_sphere(o, d)", "sphere_surface(p)"),
    (SHAPE_PLANE, "SHAPE_PLANE", "intersect_plane(o, d)", "plane_surface(p)"),
    (SHAPE_BOX, "SHAPE_BOX", "intersect_box(o, d)", "box_surface(p, part)"),
    (SHAPE_DISK, "SHAPE_DISK", "intersect_disk(o, d)", "disk_surface(p)"),
    (SHAPE_CYLINDER, "SHAPE_CYLINDER", "intersect_cylinder(o, d, flags)", "cylinder_surface(p, part)"),
    (SHAPE_CONE, "SHAPE_CONE", "intersect_cone(o, d, params, flags)", "cone_surface(p, part, params)"),
    (SHAPE_PARABOLOID, "SHAPE_PARABOLOID", "intersect_paraboloid(o, d, flags)", "paraboloid_surface(p, part)"),
    (
        SHAPE_HYPERBOLOID,
        "SHAPE_HYPERBOLOID",
        "intersect_hyperboloid(o, d, params, flags)",
        "hyperboloid_surface(p, part, params)",
    ),
    (
        SHAPE_QUADRIC,
        "SHAPE_QUADRIC",
        "intersect_quadric(o, d, data_offset, flags)",
        "quadric_surface(p, part, data_offset)",
    ),
    (SHAPE_TORUS, "SHAPE_TORUS", "intersect_torus(o, d, params)", "torus_surface(p, params)"),
    (
        SHAPE_SUPERELLIPSOID,
        "SHAPE_SUPERELLIPSOID",
        "intersect_superellipsoid(o, d, params)",
        "superellipsoid_surface(p, params)",
    ),
    (SHAPE_TRIANGLE, "SHAPE_TRIANGLE", "intersect_triangle(o, d, data_offset)", "triangle_surface(p, data_offset)"),
];

/// Every shape kind tag.
pub fn all_kinds() -> Vec<u32> {
    SHAPE_DISPATCH.iter().map(|k| k.0).chain([SHAPE_CSG, SHAPE_MESH]).collect()
}

/// The generated code that depends on the shape kinds, for the kinds in
/// `kinds` only: `closest_hit` and `any_hit` with, per kind, the walk of its
/// BVH (only for the kinds in `walked`, those that have one) and a loop
/// over its other primitives (twins of `cpu::intersect`, which visits the
/// primitives in the same order), the mesh walk, and the dispatch of
/// `shape_surface` and `shading_normal`. A kind the scene lacks is left out
/// altogether (its functions stay, unused): drivers that run every branch
/// under a mask, lavapipe among them, would otherwise run each shape's code
/// for every primitive tested, and even a walk that never runs costs
/// lavapipe a third of the showcase's tracing time.
pub fn dispatch(kinds: &[u32], walked: &[u32]) -> String {
    let present: Vec<_> = SHAPE_DISPATCH.iter().filter(|k| kinds.contains(&k.0)).collect();
    let chain = |call: fn(&(u32, &'static str, &'static str, &'static str)) -> &'static str| {
        let mut s = String::new();
        for (i, k) in present.iter().enumerate() {
            let keyword = if i == 0 { "    if" } else { " else if" };
            s.push_str(&format!("{keyword} kind == {} {{\n        return {};\n    }}", k.1, call(k)));
        }
        if !present.is_empty() {
            s.push('\n');
        }
        s
    };
    let locals = "    let params = primitives[prim].params;\n    let data_offset = primitives[prim].data_offset;\n    let kind = primitives[prim].kind;\n";
    let mut s = String::from("\n// ---- code for the kinds present (generated by src/gpu/shader.rs) ----\n");
    // Each kind's test of one top-level primitive, as a Hit
    let mut tested: Vec<u32> = present.iter().map(|k| k.0).collect();
    tested.extend([SHAPE_CSG, SHAPE_MESH].into_iter().filter(|k| kinds.contains(k)));
    for k in &present {
        s.push_str(&format!(
            "fn hit_kind_{}(i: u32, ray: Ray, closest: f32) -> Hit {{\n    let od = object_ray(i, ray);\n    let o = od.o;\n    let d = od.d;\n    let params = primitives[i].params;\n    let flags = primitives[i].flags;\n    let data_offset = primitives[i].data_offset;\n    let hits = {};\n    if hits.count > 0u {{\n        return Hit(hits.t[0], i, hits.tag[0]);\n    }}\n    return Hit(T_FAR, NO_PRIMITIVE, 0u);\n}}\n\n",
            k.0, k.2
        ));
    }
    if kinds.contains(&SHAPE_CSG) {
        s.push_str(&format!("fn hit_kind_{SHAPE_CSG}(i: u32, ray: Ray, closest: f32) -> Hit {{\n    return intersect_csg(i, ray);\n}}\n\n"));
    }
    if kinds.contains(&SHAPE_MESH) {
        s.push_str(&format!("fn hit_kind_{SHAPE_MESH}(i: u32, ray: Ray, closest: f32) -> Hit {{\n    return intersect_mesh(i, ray, closest);\n}}\n\n"));
        // The nearest triangle of a mesh instance: the walk of the mesh's
        // BVH in its object space (twin of cpu::intersect::intersect_mesh)
        s.push_str("fn intersect_mesh(inst: u32, ray: Ray, t_max: f32) -> Hit {\n    let od = object_ray(inst, ray);\n    let q = ray_box_query(od.o, od.d);\n    let root = u32(primitives[inst].params.x);\n    let tri_base = primitives[inst].data_offset;\n    var best = Hit(t_max, NO_PRIMITIVE, 0u);\n    var stack: array<u32, BVH_STACK_SIZE>;\n    var stack_len = 0u;\n    var current = 0u;\n");
        s.push_str(&bvh_walk(
            4,
            "root",
            "best.t",
            None,
            "let t = mesh_triangle_hit(od.o, od.d, tri_base + item);\nif t > 0.0 && t < best.t {\n    best = Hit(t, inst, hit_tag(item, HIT_OPEN));\n}\n",
        ));
        s.push_str("    return best;\n}\n\n");
    }

    // Per kind, in the order of the kind tags (the CPU's order): the walk of
    // its BVH, step for step as bvh::traverse, then its unbounded primitives
    let at = |field: &str, k: u32| format!("scene.{field}[{}].{}", k / 4, ["x", "y", "z", "w"][(k % 4) as usize]);
    let blocks = |closest: &str, on_hit: &str| {
        let mut s = String::new();
        for &k in &tested {
            let end =
                if (k as usize) + 1 < KIND_SLOTS { at("kind_start", k + 1) } else { "scene.num_primitives".to_owned() };
            s.push_str(&format!(
                "    {{\n        let start = {};\n        let bounded = {};\n        let end = {end};\n        let root = {};\n",
                at("kind_start", k),
                at("kind_bounded", k),
                at("kind_bvh", k)
            ));
            s.push_str("        stack_len = 0u;\n        current = 0u;\n");
            let leaf = format!("let h = hit_kind_{k}(start + item, ray, {closest});\n{on_hit}");
            if walked.contains(&k) {
                s.push_str(&bvh_walk(8, "root", closest, Some("bounded <= start"), &leaf));
            }
            s.push_str(&format!("        for (var i = bounded; i < end; i++) {{\n            let h = hit_kind_{k}(i, ray, {closest});\n"));
            s.push_str(&indent(on_hit, 12));
            s.push_str("        }\n    }\n");
        }
        s
    };
    // One traversal stack for all the kinds' walks: WGSL zeroes every
    // function variable, and lavapipe pays for each one
    let walk_vars = "    var stack: array<u32, BVH_STACK_SIZE>;\n    var stack_len = 0u;\n    var current = 0u;\n";
    s.push_str("fn closest_hit(ray: Ray, t_max: f32) -> Hit {\n    var best = Hit(t_max, NO_PRIMITIVE, 0u);\n    let q = ray_box_query(ray.origin, ray.direction);\n");
    s.push_str(walk_vars);
    s.push_str(&blocks("best.t", "if h.t > 0.0 && h.t < best.t {\n    best = h;\n}\n"));
    s.push_str("    return best;\n}\n\n");
    s.push_str("fn any_hit(ray: Ray, t_max: f32) -> bool {\n    let q = ray_box_query(ray.origin, ray.direction);\n");
    s.push_str(walk_vars);
    s.push_str(&blocks("t_max", "if h.t > 0.0 && h.t < t_max {\n    return true;\n}\n"));
    s.push_str("    return false;\n}\n\n");
    // The leaves of CSG trees, dispatched on their kind
    s.push_str("fn csg_leaf_hits(prim: u32, ray: Ray) -> HitList {\n");
    if kinds.contains(&SHAPE_CSG) {
        s.push_str("    let od = object_ray(prim, ray);\n    let o = od.o;\n    let d = od.d;\n    let flags = primitives[prim].flags;\n");
        s.push_str(locals);
        s.push_str(&chain(|k| k.2));
    }
    s.push_str("    var none: HitList;\n    none.count = 0u;\n    return none;\n}\n\n");
    s.push_str("fn shape_surface(prim: u32, p: vec3<f32>, part: u32) -> ShapeSurface {\n");
    s.push_str(locals);
    s.push_str(&chain(|k| k.3));
    if kinds.contains(&SHAPE_MESH) {
        s.push_str("    if kind == SHAPE_MESH {\n        return mesh_surface(p, part, data_offset);\n    }\n");
    }
    s.push_str("    return ShapeSurface(p, vec3<f32>(0.0, 1.0, 0.0));\n}\n\n");
    s.push_str("fn shading_normal(prim: u32, p: vec3<f32>, part: u32, n: vec3<f32>) -> vec3<f32> {\n");
    if kinds.contains(&SHAPE_TRIANGLE) {
        s.push_str("    if primitives[prim].kind == SHAPE_TRIANGLE {\n        return triangle_shading_normal(p, primitives[prim].data_offset, primitives[prim].flags, n);\n    }\n");
    }
    if kinds.contains(&SHAPE_MESH) {
        s.push_str("    if primitives[prim].kind == SHAPE_MESH {\n        return mesh_shading_normal(p, part, primitives[prim].data_offset, primitives[prim].flags, n);\n    }\n");
    }
    s.push_str("    return n;\n}\n");
    s
}

/// `code` with every line indented by `n` spaces.
fn indent(code: &str, n: usize) -> String {
    code.lines().map(|l| if l.is_empty() { "\n".to_owned() } else { format!("{:n$}{l}\n", "") }).collect()
}

/// The WGSL walk of one BVH, step for step as `bvh::traverse` documents it
/// (its visiting order is what makes both paths break ties alike), at
/// indent `n`: nodes from `bvh_nodes[root]` on, culled against `closest`,
/// `leaf` run for each item of a reached leaf with `item` (relative to the
/// BVH's first item) in scope; `guard`, when given, skips the walk. The
/// caller declares `q` (the ray's `RayBoxQuery`), `stack`, `stack_len` and
/// `current` (both 0).
pub fn bvh_walk(n: usize, root: &str, closest: &str, guard: Option<&str>, leaf: &str) -> String {
    let mut body = String::from("loop {\n");
    if let Some(guard) = guard {
        body.push_str(&format!("    if {guard} {{\n        break;\n    }}\n"));
    }
    body.push_str(&format!(
        "    let node = bvh_nodes[{root} + current];\n    // Visit the node if the ray enters its box before the closest hit\n    if ray_box(q, node.bounds_min, node.bounds_max, {closest}) < {closest} {{\n        if bvh_is_leaf(node) {{\n            // Test the leaf's items in order; a later one wins only if strictly nearer\n            for (var j = 0u; j < bvh_count(node); j++) {{\n                let item = node.offset + j;\n"
    ));
    body.push_str(&indent(leaf, 16));
    body.push_str("            }\n        } else if stack_len < BVH_STACK_SIZE {\n            // Go to the near child, pushing the far one\n            if bvh_dir_is_neg(q, bvh_axis(node)) {\n                stack[stack_len] = current + 1u;\n                current = node.offset;\n            } else {\n                stack[stack_len] = node.offset;\n                current = current + 1u;\n            }\n            stack_len++;\n            continue;\n        }\n    }\n    // Resume at the most recently pushed far child\n    if stack_len == 0u {\n        break;\n    }\n    stack_len--;\n    current = stack[stack_len];\n}\n");
    indent(&body, n)
}

/// The complete WGSL program for a scene holding the shape kinds `kinds`,
/// those in `walked` with a BVH:
/// the prelude, then each file in order, each headed by a comment naming it
/// so naga's error locations can be traced, then the generated dispatch.
pub fn source_for(kinds: &[u32], walked: &[u32]) -> String {
    let mut s = prelude();
    for (name, text) in SHADER_FILES {
        s.push_str(&format!("\n// ---- shaders/{name} ----\n"));
        s.push_str(text);
    }
    s.push_str(&dispatch(kinds, walked));
    s
}

/// The complete WGSL program for every shape kind.
pub fn source() -> String {
    source_for(&all_kinds(), &all_kinds())
}

/// Parses and validates the program with naga, returning the module or a
/// readable error (with the offending line of the joined source).
pub fn validate() -> Result<(naga::Module, naga::valid::ModuleInfo), String> {
    super::bindings::parse_program(&source())
}
