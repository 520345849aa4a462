//! Assembles the WGSL program. WGSL has no `#include`, so the files in
//! `shaders/` are joined in a fixed order after a generated prelude that
//! holds every constant the Rust side also uses, so no constant is typed
//! twice. The code that depends on the scene's shape kinds follows, filled
//! in from the templates in `shaders/templates/` (see [`dispatch`]).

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

/// Every simple shape kind (all but CSG and meshes): its tag, its tag's
/// WGSL name, the WGSL intersection call and the WGSL surface call (with
/// `o`, `d`, `p`, `part`, `params`, `flags` and `data_offset` in scope).
/// Twin of the `match` in `shapes::intersect_shape` and
/// `shapes::shape_surface`. Read by [`simple_kinds`] only.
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

/// What the generated dispatch calls for one simple shape kind.
struct SimpleKind {
    /// The kind's tag.
    tag: u32,
    /// The WGSL constant holding the tag.
    name: &'static str,
    /// The WGSL call that intersects a primitive in its object space.
    intersect: &'static str,
    /// The WGSL call that builds the surface record at an object point.
    surface: &'static str,
}

/// The simple shape kinds, in the order of their tags: the one place that
/// reads [`SHAPE_DISPATCH`].
fn simple_kinds() -> impl Iterator<Item = SimpleKind> {
    SHAPE_DISPATCH.iter().map(|&(tag, name, intersect, surface)| SimpleKind { tag, name, intersect, surface })
}

/// The kinds whose primitives hold others, in the order of their tags:
/// each with the WGSL call that tests one of its primitives (`i`, `ray` and
/// `closest` in scope). Twin of the compound cases of
/// `cpu::intersect::hit_primitive`.
const COMPOUND_HITS: &[(u32, &str)] =
    &[(SHAPE_CSG, "intersect_csg(i, ray)"), (SHAPE_MESH, "intersect_mesh(i, ray, closest)")];

/// The WGSL surface call of a mesh instance, in `shape_surface`.
const MESH_SURFACE: &str = "mesh_surface(p, part, data_offset)";

/// The kinds whose shading normal differs from the geometric one: the tag,
/// its WGSL name and the WGSL call, in `shading_normal` (`prim`, `p`,
/// `part` and `n` in scope).
const SHADING_NORMALS: &[(u32, &str, &str)] = &[
    (
        SHAPE_TRIANGLE,
        "SHAPE_TRIANGLE",
        "triangle_shading_normal(p, primitives[prim].data_offset, primitives[prim].flags, n)",
    ),
    (SHAPE_MESH, "SHAPE_MESH", "mesh_shading_normal(p, part, primitives[prim].data_offset, primitives[prim].flags, n)"),
];

/// Every shape kind tag.
pub fn all_kinds() -> Vec<u32> {
    simple_kinds().map(|k| k.tag).chain(COMPOUND_HITS.iter().map(|k| k.0)).collect()
}

/// A piece of generated WGSL, from `shaders/templates/`: real WGSL with
/// named placeholders `{{name}}`, opened by a header of `//!` lines that
/// says what it is and who fills it (the header is not emitted). See
/// [`fill`].
#[derive(Clone, Copy)]
struct Template {
    /// The file's name under `shaders/templates/`.
    name: &'static str,
    /// The file's text, embedded at compile time.
    text: &'static str,
}

/// The template `shaders/templates/$name`.
macro_rules! template {
    ($name:literal) => {
        Template { name: $name, text: include_str!(concat!("../../shaders/templates/", $name)) }
    };
}

const HIT_KIND: Template = template!("hit_kind.wgsl");
const HIT_KIND_COMPOUND: Template = template!("hit_kind_compound.wgsl");
const INTERSECT_MESH: Template = template!("intersect_mesh.wgsl");
const INTERSECT_MESH_LEAF: Template = template!("intersect_mesh_leaf.wgsl");
const CLOSEST_HIT: Template = template!("closest_hit.wgsl");
const ANY_HIT: Template = template!("any_hit.wgsl");
const KIND_BLOCK: Template = template!("kind_block.wgsl");
const KIND_TEST: Template = template!("kind_test.wgsl");
const CSG_LEAF_HITS: Template = template!("csg_leaf_hits.wgsl");
const CSG_LEAF_HITS_NONE: Template = template!("csg_leaf_hits_none.wgsl");
const KIND_BRANCH: Template = template!("kind_branch.wgsl");
const SHAPE_SURFACE: Template = template!("shape_surface.wgsl");
const SHADING_NORMAL: Template = template!("shading_normal.wgsl");
const SHADING_NORMAL_BRANCH: Template = template!("shading_normal_branch.wgsl");
const BVH_WALK: Template = template!("bvh_walk.wgsl");
const BVH_WALK_GUARD: Template = template!("bvh_walk_guard.wgsl");

/// Every template, for the test that each file in `shaders/templates/` is
/// one of them.
#[cfg(test)]
const TEMPLATES: &[Template] = &[
    HIT_KIND,
    HIT_KIND_COMPOUND,
    INTERSECT_MESH,
    INTERSECT_MESH_LEAF,
    CLOSEST_HIT,
    ANY_HIT,
    KIND_BLOCK,
    KIND_TEST,
    CSG_LEAF_HITS,
    CSG_LEAF_HITS_NONE,
    KIND_BRANCH,
    SHAPE_SURFACE,
    SHADING_NORMAL,
    SHADING_NORMAL_BRANCH,
    BVH_WALK,
    BVH_WALK_GUARD,
];

/// `template` without its header, each `{{name}}` replaced by the value
/// paired with `name` in `values`. A placeholder alone on its line (after
/// spaces) stands for a block: every line of its value is indented as the
/// placeholder is and ends the line, and an empty value drops the line.
/// Anywhere else the value goes in as it is.
///
/// # Panics
///
/// On a placeholder with no value, a value for a placeholder the template
/// lacks (or two values for one), and a `{{` with no name and `}}` after
/// it: the templates and their callers are fixed at compile time, so these
/// are bugs, which the tests that generate every program catch.
fn fill(template: Template, values: &[(&str, &str)]) -> String {
    let Template { name: file, text } = template;
    let is_name =
        |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_');
    for (i, (name, _)) in values.iter().enumerate() {
        assert!(is_name(name), "{file}: `{name}` is not a placeholder name");
        assert!(!values[..i].iter().any(|(n, _)| n == name), "{file}: two values for {{{{{name}}}}}");
    }
    let mut used = vec![false; values.len()];
    let mut value = |name: &str| -> &str {
        let i = values
            .iter()
            .position(|(n, _)| *n == name)
            .unwrap_or_else(|| panic!("{file}: no value for its placeholder {{{{{name}}}}}"));
        used[i] = true;
        values[i].1
    };
    let body = text.split_inclusive('\n').skip_while(|l| l.starts_with("//!"));
    let mut out = String::new();
    for line in body {
        // A placeholder alone on its line: a block, indented as it is
        let bare = line.trim_end_matches(['\n', '\r']);
        let code = bare.trim_start_matches(' ');
        if let Some(name) = code.strip_prefix("{{").and_then(|c| c.strip_suffix("}}")).filter(|n| is_name(n)) {
            out.push_str(&indent(value(name), bare.len() - code.len()));
            continue;
        }
        // Placeholders within a line: their values as they are
        let mut rest = line;
        while let Some(open) = rest.find("{{") {
            out.push_str(&rest[..open]);
            let after = &rest[open + 2..];
            let name = after.find("}}").map(|close| &after[..close]).filter(|n| is_name(n));
            let name = name.unwrap_or_else(|| panic!("{file}: `{{{{` with no placeholder name and `}}}}` after it"));
            out.push_str(value(name));
            rest = &after[name.len() + 2..];
        }
        out.push_str(rest);
    }
    for ((name, _), used) in values.iter().zip(used) {
        assert!(used, "{file} has no placeholder {{{{{name}}}}}");
    }
    out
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
/// lavapipe a third of the showcase's tracing time. Each function comes
/// from its template in `shaders/templates/`.
pub fn dispatch(kinds: &[u32], walked: &[u32]) -> String {
    let has = |k: u32| kinds.contains(&k);
    let simple: Vec<SimpleKind> = simple_kinds().filter(|k| has(k.tag)).collect();
    let compound: Vec<(u32, &str)> = COMPOUND_HITS.iter().copied().filter(|k| has(k.0)).collect();
    // A dispatch on `kind` over the simple kinds present, each branch
    // returning `call` of its kind, chained by `else`
    let branches = |call: fn(&SimpleKind) -> &'static str| {
        let branch = |k: &SimpleKind| fill(KIND_BRANCH, &[("kind", k.name), ("call", call(k))]);
        simple.iter().map(|k| branch(k).trim_end_matches('\n').to_owned()).collect::<Vec<_>>().join(" else ")
    };
    let mut functions = Vec::new();

    // Each kind's test of one top-level primitive, as a Hit
    for k in &simple {
        functions.push(fill(HIT_KIND, &[("kind", &k.tag.to_string()), ("intersect_call", k.intersect)]));
    }
    for &(tag, hit_call) in &compound {
        functions.push(fill(HIT_KIND_COMPOUND, &[("kind", &tag.to_string()), ("hit_call", hit_call)]));
    }
    if has(SHAPE_MESH) {
        let walk = bvh_walk(0, "root", "best.t", None, &fill(INTERSECT_MESH_LEAF, &[]));
        functions.push(fill(INTERSECT_MESH, &[("walk", &walk)]));
    }

    // Per kind, in the order of the kind tags (the CPU's order): the walk of
    // its BVH, then its unbounded primitives
    let tested: Vec<u32> = simple.iter().map(|k| k.tag).chain(compound.iter().map(|k| k.0)).collect();
    let at = |field: &str, k: u32| format!("scene.{field}[{}].{}", k / 4, ["x", "y", "z", "w"][(k % 4) as usize]);
    let kind_blocks = |closest: &str, on_hit: &str| -> String {
        let block = |k: u32| {
            let kind = k.to_string();
            let test = |prim: &str| {
                fill(KIND_TEST, &[("kind", &kind), ("prim", prim), ("closest", closest), ("on_hit", on_hit)])
            };
            let walk = if walked.contains(&k) {
                bvh_walk(0, "root", closest, Some("bounded <= start"), &test("start + item"))
            } else {
                String::new()
            };
            let end =
                if (k as usize) + 1 < KIND_SLOTS { at("kind_start", k + 1) } else { "scene.num_primitives".to_owned() };
            fill(
                KIND_BLOCK,
                &[
                    ("start", &at("kind_start", k)),
                    ("bounded", &at("kind_bounded", k)),
                    ("end", &end),
                    ("root", &at("kind_bvh", k)),
                    ("walk", &walk),
                    ("test", &test("i")),
                ],
            )
        };
        tested.iter().map(|&k| block(k)).collect()
    };
    functions.push(fill(CLOSEST_HIT, &[("kind_blocks", &kind_blocks("best.t", "best = h;"))]));
    functions.push(fill(ANY_HIT, &[("kind_blocks", &kind_blocks("t_max", "return true;"))]));

    // The leaves of CSG trees, dispatched on their kind
    functions.push(if has(SHAPE_CSG) {
        fill(CSG_LEAF_HITS, &[("branches", &branches(|k| k.intersect))])
    } else {
        fill(CSG_LEAF_HITS_NONE, &[])
    });

    // The surface record and shading normal of the hit that is shaded
    let mesh_branch = if has(SHAPE_MESH) {
        fill(KIND_BRANCH, &[("kind", "SHAPE_MESH"), ("call", MESH_SURFACE)])
    } else {
        String::new()
    };
    functions.push(fill(SHAPE_SURFACE, &[("branches", &branches(|k| k.surface)), ("mesh_branch", &mesh_branch)]));
    let normal_branches: String = SHADING_NORMALS
        .iter()
        .filter(|k| has(k.0))
        .map(|&(_, name, call)| fill(SHADING_NORMAL_BRANCH, &[("kind", name), ("call", call)]))
        .collect();
    functions.push(fill(SHADING_NORMAL, &[("branches", &normal_branches)]));

    format!("\n// ---- code for the kinds present (generated by src/gpu/shader.rs) ----\n{}", functions.join("\n"))
}

/// `code` with every line indented by `n` spaces.
fn indent(code: &str, n: usize) -> String {
    code.lines().map(|l| if l.is_empty() { "\n".to_owned() } else { format!("{:n$}{l}\n", "") }).collect()
}

/// The WGSL walk of one BVH (`shaders/templates/bvh_walk.wgsl`), step for
/// step as `bvh::traverse` documents it (its visiting order is what makes
/// both paths break ties alike), at indent `n`: nodes from
/// `bvh_nodes[root]` on, culled against `closest`, `leaf` run for each item
/// of a reached leaf with `item` (relative to the BVH's first item) in
/// scope; `guard`, when given, skips the walk. The caller declares `q` (the
/// ray's `RayBoxQuery`), `stack`, `stack_len` and `current` (both 0).
pub fn bvh_walk(n: usize, root: &str, closest: &str, guard: Option<&str>, leaf: &str) -> String {
    let guard = guard.map(|g| fill(BVH_WALK_GUARD, &[("guard", g)])).unwrap_or_default();
    indent(&fill(BVH_WALK, &[("guard", &guard), ("root", root), ("closest", closest), ("leaf", leaf)]), n)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A template from a string, for the tests of [`fill`].
    fn toy(text: &'static str) -> Template {
        Template { name: "toy.wgsl", text }
    }

    #[test]
    fn fill_drops_the_header_and_replaces_every_placeholder() {
        let t = toy("//! A toy: {{ignored}} in the header\n//! is not a placeholder.\nfn f_{{n}}() -> u32 {\n    {{body}}\n    return {{x}} + {{x}};\n}\n");
        let out = fill(t, &[("n", "7"), ("body", "let a = 1u;\n\nif a > 0u {\n    a = 2u;\n}"), ("x", "a")]);
        // The block is indented as its placeholder, blank lines stay blank
        assert_eq!(
            out,
            "fn f_7() -> u32 {\n    let a = 1u;\n\n    if a > 0u {\n        a = 2u;\n    }\n    return a + a;\n}\n"
        );
    }

    #[test]
    fn fill_drops_the_line_of_an_empty_block() {
        assert_eq!(fill(toy("a;\n  {{gone}}\nb;\n"), &[("gone", "")]), "a;\nb;\n");
        // Within a line an empty value only empties its place
        assert_eq!(fill(toy("a{{gone}};\n"), &[("gone", "")]), "a;\n");
    }

    #[test]
    #[should_panic(expected = "toy.wgsl: no value for its placeholder {{x}}")]
    fn fill_panics_on_a_placeholder_left_unfilled() {
        fill(toy("let a = {{x}};\n"), &[]);
    }

    #[test]
    #[should_panic(expected = "toy.wgsl has no placeholder {{y}}")]
    fn fill_panics_on_a_value_for_an_unknown_placeholder() {
        fill(toy("let a = {{x}};\n"), &[("x", "1"), ("y", "2")]);
    }

    #[test]
    #[should_panic(expected = "toy.wgsl: two values for {{x}}")]
    fn fill_panics_on_two_values_for_one_placeholder() {
        fill(toy("let a = {{x}};\n"), &[("x", "1"), ("x", "2")]);
    }

    #[test]
    #[should_panic(expected = "toy.wgsl: `{{` with no placeholder name")]
    fn fill_panics_on_a_malformed_placeholder() {
        fill(toy("let a = {{ x }};\n"), &[("x", "1")]);
    }

    #[test]
    fn every_template_file_is_embedded_and_says_what_it_is() {
        // A file in shaders/templates/ that no constant embeds would be dead
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders/templates");
        let mut files: Vec<String> =
            std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        files.sort();
        let mut embedded: Vec<String> = TEMPLATES.iter().map(|t| t.name.to_owned()).collect();
        embedded.sort();
        assert_eq!(files, embedded);
        for t in TEMPLATES {
            let header: Vec<&str> = t.text.lines().take_while(|l| l.starts_with("//!")).collect();
            assert!(
                header.join(" ").contains("src/gpu/shader.rs"),
                "{}: its header (its opening `//!` lines) must say what it is and who fills it",
                t.name
            );
        }
    }
}
