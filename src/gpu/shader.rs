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
use crate::sampling::{LENS_STREAM, SHADING_STREAM};
use crate::scene::build::SceneData;
use crate::scene::MAX_TRACE_DEPTH;
use crate::shapes::{
    FLAG_CLIPPED, FLAG_MESH_MATERIALS, FLAG_OPEN, FLAG_SMOOTH, HIT_ENTER, HIT_FLIP, HIT_LEAVE, HIT_OPEN,
    MAX_SHAPE_HITS, SHAPES, SHAPE_CSG, SHAPE_MESH,
};
use crate::shared::{
    KIND_SLOTS, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_RECT, LIGHT_SPHERE, LIGHT_SPOT, MATERIAL_FRESNEL,
    MATERIAL_VERTEX_COLORS, NO_PRIMITIVE, PROJECTION_EQUIRECTANGULAR, PROJECTION_FISHEYE, PROJECTION_ORTHOGRAPHIC,
    SCENE_TRANSPARENT_SHADOWS,
};
use crate::texture::{
    ALL_PATTERNS, FILTER_NEAREST, MAP_CYLINDRICAL, MAP_SPHERICAL, MAP_UV, MAX_OCTAVES, NO_PATTERN, OPTION_READS_UV,
    OPTION_TEXTURES, PATTERNS_UV, PATTERNS_VERTEX_COLORS, PATTERN_CHECKER, PATTERN_EDGE, PATTERN_GRADIENT,
    PATTERN_IMAGE, PATTERN_MARBLE, PATTERN_NOISE, PATTERN_STRIPES, PATTERN_WOOD, WRAP_CLAMP, WRAP_MIRROR,
};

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

/// The shader files joined before the shapes' own.
const SHADER_FILES_BEFORE_SHAPES: &[(&str, &str)] = &[
    wgsl!("layout.wgsl"),
    wgsl!("math.wgsl"),
    wgsl!("bvh.wgsl"),
    wgsl!("sampling.wgsl"),
    wgsl!("shapes/shapes.wgsl"),
    wgsl!("shapes/poly.wgsl"),
];

/// The shader files joined after the shapes' own.
const SHADER_FILES_AFTER_SHAPES: &[(&str, &str)] = &[
    wgsl!("shapes/mesh.wgsl"),
    wgsl!("camera.wgsl"),
    wgsl!("intersect.wgsl"),
    wgsl!("csg.wgsl"),
    wgsl!("texture.wgsl"),
    wgsl!("shade.wgsl"),
    wgsl!("trace.wgsl"),
    wgsl!("ray_batch.wgsl"),
];

/// The shader files (name under `shaders/`, source) in the order they are
/// joined: the shapes' own come from the shape registry, in tag order.
pub fn shader_files() -> Vec<(&'static str, &'static str)> {
    let shapes = SHAPES.iter().map(|s| (s.def.wgsl_file, s.def.wgsl_source));
    SHADER_FILES_BEFORE_SHAPES.iter().copied().chain(shapes).chain(SHADER_FILES_AFTER_SHAPES.iter().copied()).collect()
}

/// An f32 as a WGSL literal that parses back to the same value.
fn f32_literal(x: f32) -> String {
    // `{:e}` prints the shortest decimal that round-trips
    format!("{x:e}")
}

/// The generated prelude: constants shared with the Rust code.
#[expect(clippy::cast_possible_truncation, reason = "the sizes written into the prelude are all below 64")]
pub fn prelude() -> String {
    let shape_tags: Vec<(&str, u32)> = SHAPES.iter().map(|s| (s.tag_name, s.tag)).collect();
    let u32s: &[(&str, u32)] = &[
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
        ("LIGHT_SPOT", LIGHT_SPOT),
        ("SCENE_TRANSPARENT_SHADOWS", SCENE_TRANSPARENT_SHADOWS),
        ("PROJECTION_ORTHOGRAPHIC", PROJECTION_ORTHOGRAPHIC),
        ("PROJECTION_EQUIRECTANGULAR", PROJECTION_EQUIRECTANGULAR),
        ("PROJECTION_FISHEYE", PROJECTION_FISHEYE),
        ("LENS_STREAM", LENS_STREAM),
        ("SHADING_STREAM", SHADING_STREAM),
        ("LIGHT_RECT", LIGHT_RECT),
        ("LIGHT_SPHERE", LIGHT_SPHERE),
        ("MATERIAL_FRESNEL", MATERIAL_FRESNEL),
        ("MATERIAL_VERTEX_COLORS", MATERIAL_VERTEX_COLORS),
        ("LIGHT_DIRECTIONAL", LIGHT_DIRECTIONAL),
        ("MAX_TRACE_DEPTH", MAX_TRACE_DEPTH),
        ("BVH_MAX_LEAF_SIZE", BVH_MAX_LEAF_SIZE as u32),
        ("BVH_STACK_SIZE", BVH_STACK_SIZE as u32),
        ("NO_PRIMITIVE", NO_PRIMITIVE),
        ("WORKGROUP_SIZE_X", WORKGROUP_SIZE_X),
        ("WORKGROUP_SIZE_Y", WORKGROUP_SIZE_Y),
        ("KIND_TABLE_VEC4S", (KIND_SLOTS / 4) as u32),
        ("PATTERN_CHECKER", PATTERN_CHECKER),
        ("PATTERN_STRIPES", PATTERN_STRIPES),
        ("PATTERN_GRADIENT", PATTERN_GRADIENT),
        ("PATTERN_NOISE", PATTERN_NOISE),
        ("PATTERN_MARBLE", PATTERN_MARBLE),
        ("PATTERN_WOOD", PATTERN_WOOD),
        ("NO_PATTERN", NO_PATTERN),
        ("MAX_OCTAVES", MAX_OCTAVES),
        ("PATTERN_IMAGE", PATTERN_IMAGE),
        ("MAP_SPHERICAL", MAP_SPHERICAL),
        ("MAP_CYLINDRICAL", MAP_CYLINDRICAL),
        ("MAP_UV", MAP_UV),
        ("PATTERNS_UV", PATTERNS_UV),
        ("PATTERNS_VERTEX_COLORS", PATTERNS_VERTEX_COLORS),
        ("OPTION_TEXTURES", OPTION_TEXTURES),
        ("OPTION_READS_UV", OPTION_READS_UV),
        ("WRAP_CLAMP", WRAP_CLAMP),
        ("WRAP_MIRROR", WRAP_MIRROR),
        ("FILTER_NEAREST", FILTER_NEAREST),
    ];
    let f32s: &[(&str, f32)] = &[
        ("T_FAR", T_FAR),
        ("NO_HIT", NO_HIT),
        ("OFFSET_SCALE", OFFSET_SCALE),
        ("CSG_EPSILON", CSG_EPSILON),
        ("BVH_MIN_DIR", BVH_MIN_DIR),
        ("BVH_BOX_MISS", BVH_BOX_MISS),
        ("BVH_FAR_SCALE", BVH_FAR_SCALE),
        ("PATTERN_EDGE", PATTERN_EDGE),
        ("PI", std::f32::consts::PI),
    ];
    let mut s = String::from("// Generated by glint from its Rust constants (src/gpu/shader.rs).\n");
    for (name, v) in shape_tags.iter().chain(u32s) {
        s.push_str(&format!("const {name}: u32 = {v}u;\n"));
    }
    for (name, v) in f32s {
        s.push_str(&format!("const {name}: f32 = {};\n", f32_literal(*v)));
    }
    s
}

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
    /// The WGSL call of its shading normal, for kinds that interpolate one.
    shading_normal: Option<&'static str>,
    /// The WGSL call of its surface coordinates at an object point.
    uv: &'static str,
}

/// The simple shape kinds (all but CSG and meshes), in the order of their
/// tags: the one place that reads the shape registry `shapes::SHAPES`,
/// which the CPU dispatch reads too.
fn simple_kinds() -> impl Iterator<Item = SimpleKind> {
    SHAPES.iter().map(|s| SimpleKind {
        tag: s.tag,
        name: s.tag_name,
        intersect: s.def.wgsl_intersect,
        surface: s.def.wgsl_surface,
        shading_normal: s.def.wgsl_shading_normal,
        uv: s.def.wgsl_uv,
    })
}

/// The kinds whose primitives hold others, in the order of their tags:
/// each with what `scene_hit` does with one of its top-level primitives
/// `i`: a CSG root starts the evaluation of its tree (whose leaves the
/// loop then tests), a mesh instance walks its mesh (`ray`, `best` and
/// `any` in scope). Twin of the compound cases of
/// `cpu::intersect::hit_primitive`.
const COMPOUND_HITS: &[(u32, &str, Template)] =
    &[(SHAPE_CSG, "SHAPE_CSG", CSG_START), (SHAPE_MESH, "SHAPE_MESH", MESH_HIT)];

// scene_hit keeps the kinds still to visit as the bits of a u32
const _: () = assert!(KIND_SLOTS <= 32, "scene_hit's mask of kinds has 32 bits");

/// The WGSL surface call of a mesh instance, in `shape_surface`.
const MESH_SURFACE: &str = "mesh_surface(p, part, data_offset)";

/// The WGSL surface-coordinates call of a mesh instance, in `shape_uv`.
const MESH_UV: &str = "mesh_uv(p, part, data_offset)";

/// The WGSL shading-normal call of a mesh instance, in `shading_normal`
/// (`prim`, `p`, `part` and `n` in scope).
const MESH_SHADING_NORMAL: &str =
    "mesh_shading_normal(p, part, primitives[prim].data_offset, primitives[prim].flags, n)";

/// The kinds whose shading normal differs from the geometric one, in the
/// order of their tags: the tag, its WGSL name and the WGSL call (`prim`,
/// `p`, `part` and `n` in scope).
fn shading_normals() -> Vec<(u32, &'static str, &'static str)> {
    let shapes = simple_kinds().filter_map(|k| Some((k.tag, k.name, k.shading_normal?)));
    shapes.chain([(SHAPE_MESH, "SHAPE_MESH", MESH_SHADING_NORMAL)]).collect()
}

/// Every shape kind tag.
pub fn all_kinds() -> Vec<u32> {
    simple_kinds().map(|k| k.tag).chain(COMPOUND_HITS.iter().map(|k| k.0)).collect()
}

/// The shape kinds a program is generated for: the kinds of the top-level
/// primitives (each gets its loop in `scene_hit`), those of CSG leaves
/// (each a branch of the leaves' dispatch), and the top-level kinds with a
/// BVH to walk. A kind that is only ever a CSG leaf gets no loop of its
/// own, and one only ever at the top level no leaf branch: lavapipe
/// compiles every copy of a kind's intersection code, called or not.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProgramKinds {
    /// The kinds of the top-level primitives, sorted.
    pub top: Vec<u32>,
    /// The kinds of CSG leaves, sorted.
    pub leaves: Vec<u32>,
    /// The top-level kinds with a BVH (see `SceneData::walked_kinds`; a
    /// scene with a BVH for a kind not here would miss that kind's bounded
    /// primitives).
    pub walked: Vec<u32>,
    /// The colour pattern kinds the scene's materials use, a bit per
    /// `texture::PATTERN_*` tag: the program compiles only their code (the
    /// generated `PATTERN_KINDS` constant folds the others' branches away).
    pub patterns: u32,
}

impl ProgramKinds {
    /// Every kind, everywhere: the program for any scene.
    pub fn all() -> Self {
        let simple: Vec<u32> = simple_kinds().map(|k| k.tag).collect();
        ProgramKinds { top: all_kinds(), leaves: simple, walked: all_kinds(), patterns: ALL_PATTERNS }
    }

    /// The kinds `data` holds, where it holds them.
    pub fn of(data: &SceneData) -> Self {
        ProgramKinds {
            top: data.top_kinds(),
            leaves: data.leaf_kinds(),
            walked: data.walked_kinds(),
            patterns: data.pattern_kinds(),
        }
    }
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

const INTERSECT_MESH: Template = template!("intersect_mesh.wgsl");
const INTERSECT_MESH_LEAF: Template = template!("intersect_mesh_leaf.wgsl");
const CLOSEST_HIT: Template = template!("closest_hit.wgsl");
const ANY_HIT: Template = template!("any_hit.wgsl");
const SCENE_HIT: Template = template!("scene_hit.wgsl");
const SCENE_HIT_CSG_STATE: Template = template!("scene_hit_csg_state.wgsl");
const SCENE_HIT_CSG_RESUME: Template = template!("scene_hit_csg_resume.wgsl");
const SCENE_HIT_CSG_LEAF: Template = template!("scene_hit_csg_leaf.wgsl");
const CSG_START: Template = template!("scene_hit_csg_start.wgsl");
const COMPOUND_BRANCH: Template = template!("compound_branch.wgsl");
const MESH_HIT: Template = template!("scene_hit_mesh.wgsl");
const BVH_STEP: Template = template!("bvh_step.wgsl");
const LEAF_HITS: Template = template!("leaf_hits.wgsl");
const KIND_BRANCH: Template = template!("kind_branch.wgsl");
const SHAPE_SURFACE: Template = template!("shape_surface.wgsl");
const SHADING_NORMAL: Template = template!("shading_normal.wgsl");
const SHAPE_UV: Template = template!("shape_uv.wgsl");
const SHAPE_UV_NONE: Template = template!("shape_uv_none.wgsl");
const SHADING_NORMAL_BRANCH: Template = template!("shading_normal_branch.wgsl");
const BVH_WALK: Template = template!("bvh_walk.wgsl");

/// Every template, for the test that each file in `shaders/templates/` is
/// one of them.
#[cfg(test)]
const TEMPLATES: &[Template] = &[
    INTERSECT_MESH,
    INTERSECT_MESH_LEAF,
    CLOSEST_HIT,
    ANY_HIT,
    SCENE_HIT,
    SCENE_HIT_CSG_STATE,
    SCENE_HIT_CSG_RESUME,
    SCENE_HIT_CSG_LEAF,
    CSG_START,
    COMPOUND_BRANCH,
    MESH_HIT,
    BVH_STEP,
    LEAF_HITS,
    KIND_BRANCH,
    SHAPE_SURFACE,
    SHADING_NORMAL,
    SHADING_NORMAL_BRANCH,
    SHAPE_UV,
    SHAPE_UV_NONE,
    BVH_WALK,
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
/// `kinds` only: `scene_hit` (with `closest_hit` and `any_hit` over it),
/// one loop that visits the top-level kinds in the order of their tags,
/// each kind's primitives in the order of the walk of its BVH (for the
/// kinds walked, those that have one), then its other primitives (twins of
/// `cpu::intersect`, which visits the primitives in the same order), and
/// runs each CSG tree it meets; one call of `leaf_hits` in that loop tests
/// top-level primitives and CSG leaves alike, so each kind's intersection
/// code is in the program once. Then the mesh walk, and the dispatch of
/// `shape_surface`, `shading_normal` and, where a pattern reads them,
/// `shape_uv`. A kind the scene lacks is left out
/// altogether (its functions stay, unused): lavapipe compiles every copy of
/// a kind's code, called or not, and even a walk that never runs costs it
/// a third of the showcase's tracing time. Each function comes from its
/// template in `shaders/templates/`.
pub fn dispatch(kinds: &ProgramKinds) -> String {
    let has = |k: u32| kinds.top.contains(&k) || kinds.leaves.contains(&k);
    let at_top = |k: u32| kinds.top.contains(&k);
    // A dispatch on `kind` over the simple kinds that `wanted` keeps, each
    // branch returning `call` of its kind, chained by `else`
    let branches = |wanted: &dyn Fn(u32) -> bool, call: fn(&SimpleKind) -> &'static str| {
        let branch = |k: &SimpleKind| fill(KIND_BRANCH, &[("kind", k.name), ("call", call(k))]);
        let kept = simple_kinds().filter(|k| wanted(k.tag));
        kept.map(|k| branch(&k).trim_end_matches('\n').to_owned()).collect::<Vec<_>>().join(" else ")
    };
    let mut functions = Vec::new();

    // The hit list of one primitive of a simple kind, top-level or a leaf
    functions.push(fill(LEAF_HITS, &[("branches", &branches(&has, |k| k.intersect))]));
    if has(SHAPE_MESH) {
        let walk = bvh_walk(0, "root", "best.t", &fill(INTERSECT_MESH_LEAF, &[]));
        functions.push(fill(INTERSECT_MESH, &[("walk", &walk)]));
    }

    // The one loop over the top-level kinds, in the order of their tags (the
    // CPU's order): a bit per kind
    let mask: u32 = kinds.top.iter().map(|&k| 1u32 << k).fold(0, |m, b| m | b);
    let walks = kinds.walked.iter().any(|&k| at_top(k));
    let csg = at_top(SHAPE_CSG);
    let compound: Vec<String> = COMPOUND_HITS
        .iter()
        .filter(|k| at_top(k.0))
        .map(|&(_, name, body)| fill(COMPOUND_BRANCH, &[("kind", name), ("body", &fill(body, &[]))]))
        .map(|b| b.trim_end_matches('\n').to_owned())
        .collect();
    let select = if compound.is_empty() {
        "test = i;".to_owned()
    } else {
        format!("{} else {{\n    test = i;\n}}", compound.join(" else "))
    };
    let part = |t: Template| if csg { fill(t, &[]) } else { String::new() };
    functions.push(fill(
        SCENE_HIT,
        &[
            ("kinds", &format!("{mask:#x}u")),
            ("walking", if walks { "bounded > start" } else { "false" }),
            ("step", &if walks { fill(BVH_STEP, &[]) } else { String::new() }),
            ("csg_state", &part(SCENE_HIT_CSG_STATE)),
            ("csg_resume", &part(SCENE_HIT_CSG_RESUME)),
            ("csg_leaf", &part(SCENE_HIT_CSG_LEAF)),
            ("select", &select),
        ],
    ));
    functions.push(fill(CLOSEST_HIT, &[]));
    functions.push(fill(ANY_HIT, &[]));

    // The surface record and shading normal of the hit that is shaded
    let mesh_branch = if has(SHAPE_MESH) {
        fill(KIND_BRANCH, &[("kind", "SHAPE_MESH"), ("call", MESH_SURFACE)])
    } else {
        String::new()
    };
    let surfaces = branches(&has, |k| k.surface);
    functions.push(fill(SHAPE_SURFACE, &[("branches", &surfaces), ("mesh_branch", &mesh_branch)]));
    let normal_branches: String = shading_normals()
        .into_iter()
        .filter(|k| has(k.0))
        .map(|(_, name, call)| fill(SHADING_NORMAL_BRANCH, &[("kind", name), ("call", call)]))
        .collect();
    functions.push(fill(SHADING_NORMAL, &[("branches", &normal_branches)]));

    // The surface coordinates, where a pattern reads them
    if kinds.patterns & PATTERNS_UV != 0 {
        let mesh_branch = if has(SHAPE_MESH) {
            fill(KIND_BRANCH, &[("kind", "SHAPE_MESH"), ("call", MESH_UV)])
        } else {
            String::new()
        };
        let uvs = branches(&has, |k| k.uv);
        functions.push(fill(SHAPE_UV, &[("branches", &uvs), ("mesh_branch", &mesh_branch)]));
    } else {
        functions.push(fill(SHAPE_UV_NONE, &[]));
    }

    // The pattern kinds present: texture.wgsl's branches for the others fold away
    functions.push(format!("const PATTERN_KINDS: u32 = {:#x}u;\n", kinds.patterns));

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
/// scope. The caller declares `q` (the ray's `RayBoxQuery`), `stack`,
/// `stack_len` and `current` (both 0).
pub fn bvh_walk(n: usize, root: &str, closest: &str, leaf: &str) -> String {
    indent(&fill(BVH_WALK, &[("root", root), ("closest", closest), ("leaf", leaf)]), n)
}

/// The complete WGSL program for a scene holding the shape kinds `kinds`:
/// the prelude, then each file in order, each headed by a comment naming it
/// so naga's error locations can be traced, then the generated dispatch.
pub fn source_for(kinds: &ProgramKinds) -> String {
    let mut s = prelude();
    for (name, text) in shader_files() {
        s.push_str(&format!("\n// ---- shaders/{name} ----\n"));
        s.push_str(text);
    }
    s.push_str(&dispatch(kinds));
    s
}

/// The complete WGSL program for every shape kind.
pub fn source() -> String {
    source_for(&ProgramKinds::all())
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
