//! The twin contract: each Rust file with a WGSL twin and that twin define
//! the top-level functions they share under the same names, in the same
//! order, with the same number of parameters, less the Rust parameters
//! that carry what WGSL reads from module scope (its bindings and private
//! variables). A function on one side only is listed in [`FIXED_TWINS`] with the
//! reason it has no twin. No device needed.
//!
//! Both languages are read by one small scanner of top-level `fn` items
//! (outside `impl` blocks, modules and `#[cfg(test)]` items); its reading of
//! the WGSL program is checked against naga's.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use glint::gpu::shader;

/// A Rust file, its WGSL twin, and what they are allowed not to share.
#[derive(Clone)]
struct Twins {
    /// The Rust file, from the repository root.
    rust: &'static str,
    /// The WGSL file, under `shaders/` (as in `shader::shader_files`).
    wgsl: &'static str,
    /// Rust parameters, by name, that carry module-scope WGSL state and so
    /// have no WGSL parameter: what each stands for.
    state: &'static [(&'static str, &'static str)],
    /// Functions on one side only: name, side, reason.
    one_sided: &'static [(&'static str, Side, &'static str)],
}

/// Where a one-sided function is.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Side {
    /// In the Rust file only.
    Rust,
    /// In the WGSL file only.
    Wgsl,
    /// In the Rust file; its WGSL twin is generated per scene by
    /// `gpu::shader::dispatch`, which must define it.
    Generated,
}

/// A pair of twins that share every function and pass every parameter.
const fn plain(rust: &'static str, wgsl: &'static str) -> Twins {
    Twins { rust, wgsl, state: &[], one_sided: &[] }
}

/// The scene's buffers, which WGSL reads as bindings.
const SCENE: (&str, &str) = ("data", "the scene's buffers: WGSL's bindings");

/// Every pair of twins, named by both files' module headers.
const FIXED_TWINS: &[Twins] = &[
    Twins {
        rust: "src/math.rs",
        wgsl: "math.wgsl",
        state: &[],
        one_sided: &[
            ("next_down", Side::Rust, "rounds the boxes the host builds (BVH nodes, shape bounds)"),
            ("next_up", Side::Rust, "rounds the boxes the host builds (BVH nodes, shape bounds)"),
            ("round_up", Side::Rust, "rounds the f64 radii of shape bounds on the host"),
            ("round_down", Side::Rust, "rounds the f64 corners of world bounds on the host"),
            ("cubic_range", Side::Rust, "bounds the f64 spline cubics of sor and lathe records on the host"),
            ("srgb_to_linear", Side::Rust, "the host's decode of sRGB numbers (vertex colours, texture::srgb_decode)"),
        ],
    },
    Twins {
        rust: "src/bvh/traverse.rs",
        wgsl: "bvh.wgsl",
        state: &[],
        one_sided: &[
            ("traverse", Side::Rust, "WGSL has no closures: gpu::shader::bvh_walk writes the walk inline per kind"),
            (
                "bvh_is_leaf",
                Side::Wgsl,
                "WGSL structs have no methods: the Rust twin is the node method is_leaf (src/bvh/mod.rs)",
            ),
            (
                "bvh_count",
                Side::Wgsl,
                "WGSL structs have no methods: the Rust twin is the node method count (src/bvh/mod.rs)",
            ),
            (
                "bvh_axis",
                Side::Wgsl,
                "WGSL structs have no methods: the Rust twin is the node method axis (src/bvh/mod.rs)",
            ),
        ],
    },
    plain("src/sampling.rs", "sampling.wgsl"),
    plain("src/shapes/poly.rs", "shapes/poly.wgsl"),
    Twins {
        rust: "src/shapes/mod.rs",
        wgsl: "shapes/shapes.wgsl",
        state: &[],
        one_sided: &[
            ("registered", Side::Rust, "finds a kind's registry entry; WGSL dispatches on the kind tags inline"),
            ("data_of", Side::Rust, "slices the shape data; WGSL indexes the shape_data binding at data_offset"),
            ("intersect_primitive", Side::Rust, "WGSL inlines it in the generated leaf_hits"),
            (
                "intersect_shape",
                Side::Rust,
                "WGSL dispatches on the kind inline, in the generated leaf_hits",
            ),
            ("shape_surface", Side::Generated, "dispatches on the kinds a scene holds"),
            ("shading_normal", Side::Generated, "dispatches on the kinds a scene holds"),
            ("shape_uv", Side::Generated, "dispatches on the kinds a scene holds, where its patterns read them"),
        ],
    },
    Twins {
        rust: "src/shapes/mesh.rs",
        wgsl: "shapes/mesh.wgsl",
        state: &[
            ("vertices", "the mesh_vertices binding"),
            ("triangles", "the mesh_triangles binding"),
            ("colors", "the texture_data binding, where the vertex colours are"),
        ],
        one_sided: &[],
    },
    Twins {
        rust: "src/cpu/camera.rs",
        wgsl: "camera.wgsl",
        state: &[("frame", "the frame uniform")],
        one_sided: &[("camera_ray", Side::Rust, "the ray through the lens centre, for the host and the tests")],
    },
    Twins {
        rust: "src/cpu/intersect.rs",
        wgsl: "intersect.wgsl",
        state: &[SCENE],
        one_sided: &[
            (
                "hit_primitive",
                Side::Rust,
                "the generated scene_hit sorts each primitive inline: a CSG tree to run, a mesh to walk, a leaf_hits test",
            ),
            ("scene_hit", Side::Generated, "walks and loops over the kinds a scene holds"),
            ("closest_hit", Side::Generated, "over scene_hit, generated with it"),
            ("any_hit", Side::Generated, "over scene_hit, generated with it"),
            ("intersect_mesh", Side::Generated, "emitted only for scenes with meshes"),
        ],
    },
    Twins {
        rust: "src/csg.rs",
        wgsl: "csg.wgsl",
        state: &[
            ("primitives", "the primitives binding"),
            ("shape_data", "the shape_data binding"),
            ("s", "WGSL's private csg stack"),
        ],
        one_sided: &[
            (
                "intersect_csg",
                Side::Rust,
                "the generated scene_hit runs a tree's program in its own loop, whose one leaf_hits call serves leaves too",
            ),
            ("leaf_interval_bound", Side::Rust, "a bound for scene validation on the host"),
        ],
    },
    Twins {
        rust: "src/texture.rs",
        wgsl: "texture.wgsl",
        state: &[("data", "the texture_data binding"), ("texels", "the texels binding"), ("scene", "the scene uniform")],
        one_sided: &[
            ("srgb_table", Side::Rust, "the decode table the host writes into texture_data"),
            ("srgb_decode", Side::Rust, "an entry of that table, and the host's decode of 8-bit environments"),
            ("has_pattern", Side::Wgsl, "folds away the branches of pattern kinds a scene does not use"),
            ("encode", Side::Rust, "writes a pattern's record on the host"),
            ("uses_uv", Side::Rust, "reads a pattern's options on the host; WGSL reads the record's bit with pattern_reads_uv"),
            ("lattice", Side::Rust, "a saturating f32 -> i32 cast; WGSL converts with vec3<i32>"),
            ("environment_texel", Side::Wgsl, "a closure in the Rust twin"),
        ],
    },
    Twins { rust: "src/cpu/shade.rs", wgsl: "shade.wgsl", state: &[SCENE], one_sided: &[] },
    Twins {
        rust: "src/cpu/trace.rs",
        wgsl: "trace.wgsl",
        state: &[SCENE, ("frame", "the frame uniform")],
        one_sided: &[
            (
                "render_pixel",
                Side::Rust,
                "one pixel's mean; on the GPU the host divides the sums render_tile adds up by spp",
            ),
            ("render_tile", Side::Wgsl, "the compute entry point, one invocation per pixel of a tile"),
        ],
    },
    Twins { rust: "src/cpu/ray_batch.rs", wgsl: "ray_batch.wgsl", state: &[SCENE], one_sided: &[] },
];

/// Every pair of twins: the fixed ones, and each registered shape's file
/// with its WGSL twin (`shapes::SHAPES`, so a new shape is checked as soon
/// as it is registered).
fn twins() -> Vec<Twins> {
    let shapes = glint::shapes::SHAPES.iter().map(|s| {
        let rust: &'static str = Box::leak(format!("src/{}", s.def.wgsl_file.replace(".wgsl", ".rs")).into_boxed_str());
        plain(rust, s.def.wgsl_file)
    });
    FIXED_TWINS.iter().cloned().chain(shapes).collect()
}

/// Joined shader files that are twins of Rust files in something other
/// than functions, with where that is checked.
const NOT_FUNCTION_TWINS: &[(&str, &str)] =
    &[("layout.wgsl", "structs and bindings only: tests/layout.rs checks every struct against Rust")];

/// A top-level function: its name and its parameters' names.
#[derive(Clone, Debug, PartialEq)]
struct Function {
    name: String,
    params: Vec<String>,
}

/// Whether `t` is an identifier or keyword.
fn is_ident(t: &str) -> bool {
    t.starts_with(|c: char| c.is_alphabetic() || c == '_')
}

/// The tokens of Rust or WGSL source: identifiers and keywords, numbers,
/// `->`, and single punctuation characters. Comments are dropped; string
/// and char literals become `""` and lifetimes `'`.
fn tokens(src: &str) -> Vec<String> {
    let c: Vec<char> = src.chars().collect();
    let at = |i: usize, s: &str| s.chars().enumerate().all(|(k, x)| c.get(i + k) == Some(&x));
    let word = |mut i: usize| {
        while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
            i += 1;
        }
        i
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if c[i].is_whitespace() {
            i += 1;
        } else if at(i, "//") {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if at(i, "/*") {
            // Block comments nest in both languages
            let mut depth = 0;
            while i < c.len() {
                if at(i, "/*") {
                    depth += 1;
                    i += 2;
                } else if at(i, "*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if c[i] == '"'
            || ((at(i, "r#") || at(i, "r\"") || at(i, "b\"") || at(i, "br")) && {
                // A string literal, unless `r#` starts a raw identifier
                let j = i + if c[i] == 'b' { 1 } else { 0 };
                let k = (j + 1..c.len()).find(|&k| c[k] != '#').unwrap_or(c.len());
                c[j] == '"' || c.get(k) == Some(&'"')
            })
        {
            if c[i] == 'b' {
                i += 1;
            }
            if c[i] == 'r' {
                // Raw: ends at a quote followed by as many hashes
                let hashes = (i + 1..c.len()).take_while(|&k| c[k] == '#').count();
                let close: String = std::iter::once('"').chain(std::iter::repeat_n('#', hashes)).collect();
                i += 2 + hashes;
                while i < c.len() && !at(i, &close) {
                    i += 1;
                }
                i += close.chars().count();
            } else {
                i += 1;
                while i < c.len() && c[i] != '"' {
                    i += if c[i] == '\\' { 2 } else { 1 };
                }
                i += 1;
            }
            out.push("\"\"".to_owned());
        } else if c[i] == '\'' {
            // A char literal ('x', '\n', '\u{..}') or a lifetime ('a)
            if c.get(i + 1) == Some(&'\\') {
                // The quote, the backslash and the escaped character
                i += 3;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
                out.push("\"\"".to_owned());
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
                out.push("\"\"".to_owned());
            } else {
                i = word(i + 1);
                out.push("'".to_owned());
            }
        } else if c[i].is_alphanumeric() || c[i] == '_' {
            let start = if at(i, "r#") { i + 2 } else { i };
            let end = word(start);
            out.push(c[start..end].iter().collect());
            i = end;
        } else if at(i, "->") {
            out.push("->".to_owned());
            i += 2;
        } else {
            out.push(c[i].to_string());
            i += 1;
        }
    }
    out
}

/// The index of the token closing the bracket opened at `t[open]`,
/// counting `(`, `[`, `{` and `<` (`->` is one token, so its `>` is not).
fn closing(t: &[String], open: usize) -> usize {
    let mut depth = 0usize;
    for (i, tok) in t.iter().enumerate().skip(open) {
        match tok.as_str() {
            "(" | "[" | "{" | "<" => depth += 1,
            ")" | "]" | "}" | ">" => {
                depth -= 1;
                if depth == 0 {
                    return i;
                }
            }
            _ => {}
        }
    }
    panic!("unbalanced `{}`", t[open]);
}

/// The parameters' names in the parameter list `t[open..=close]`: for each
/// top-level comma-separated entry, its last identifier before the `:`.
fn params(t: &[String], open: usize, close: usize) -> Vec<String> {
    let mut out = Vec::new();
    let (mut name, mut in_type, mut empty) = (String::new(), false, true);
    let mut i = open + 1;
    while i < close {
        let tok = t[i].as_str();
        if tok == "," {
            out.push(std::mem::take(&mut name));
            (in_type, empty) = (false, true);
        } else {
            empty = false;
            if tok == ":" {
                in_type = true;
            } else if matches!(tok, "(" | "[" | "{" | "<") {
                // A nested list: an attribute's arguments, a type's, or a
                // destructuring pattern (which names the parameter)
                let close = closing(t, i);
                if !in_type {
                    name = t[i..=close].concat();
                }
                i = close;
            } else if !in_type && is_ident(tok) && tok != "mut" {
                name = tok.to_owned();
            }
        }
        i += 1;
    }
    if !empty {
        out.push(name);
    }
    out
}

/// The free functions at the top level of a Rust or WGSL file, in order:
/// not those in `impl` blocks or modules, nor items under `#[cfg(test)]`.
fn top_level_functions(src: &str) -> Vec<Function> {
    let t = tokens(src);
    let mut out = Vec::new();
    let mut depth = 0usize;
    // The item being read carries #[cfg(test)]
    let mut test_only = false;
    let mut i = 0;
    while i < t.len() {
        match t[i].as_str() {
            "{" => depth += 1,
            "}" => {
                depth -= 1;
                if depth == 0 {
                    test_only = false;
                }
            }
            ";" if depth == 0 => test_only = false,
            "#" if depth == 0 && t.get(i + 1).is_some_and(|x| x == "[") => {
                let close = closing(&t, i + 1);
                if t[i + 2..close].concat() == "cfg(test)" {
                    test_only = true;
                }
                i = close;
            }
            "fn" if depth == 0 && t.get(i + 1).is_some_and(|x| is_ident(x)) => {
                let name = t[i + 1].clone();
                let mut open = i + 2;
                if t[open] == "<" {
                    open = closing(&t, open) + 1;
                }
                assert_eq!(t[open], "(", "fn {name}: no parameter list");
                let close = closing(&t, open);
                if !test_only {
                    out.push(Function { name, params: params(&t, open, close) });
                }
                i = close;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// Everything that breaks the twin contract between `rust_src` (the text of
/// `twins.rust`) and `wgsl_src` (of `twins.wgsl`), one line each, given the
/// functions of the generated dispatch.
fn check(twins: &Twins, rust_src: &str, wgsl_src: &str, generated: &[Function]) -> Vec<String> {
    let (rust, wgsl) = (twins.rust, format!("shaders/{}", twins.wgsl));
    let mut problems = Vec::new();
    let mut r = top_level_functions(rust_src);
    let w = top_level_functions(wgsl_src);
    for (state, _) in twins.state {
        if !r.iter().any(|f| f.params.iter().any(|p| p == state)) {
            problems.push(format!(
                "{rust}: no function takes `{state}`, listed as a state parameter in tests/twins.rs: remove it there"
            ));
        }
    }
    for f in &mut r {
        f.params.retain(|p| !twins.state.iter().any(|(s, _)| s == p));
    }
    let in_rust = |name: &str| r.iter().any(|f| f.name == name);
    let in_wgsl = |name: &str| w.iter().any(|f| f.name == name);
    let listed = |name: &str| twins.one_sided.iter().find(|e| e.0 == name).map(|e| e.1);

    // Shared functions: the same order, the same parameter counts
    let shared_r: Vec<&Function> = r.iter().filter(|f| in_wgsl(&f.name)).collect();
    let shared_w: Vec<&Function> = w.iter().filter(|f| in_rust(&f.name)).collect();
    if let Some(k) = shared_r.iter().zip(&shared_w).position(|(a, b)| a.name != b.name) {
        let names = |v: &[&Function]| v.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(", ");
        problems.push(format!(
            "{rust} and {wgsl} order their shared functions differently: `{}` comes where its twin has `{}` \
             (Rust: {}; WGSL: {}); move the functions, with their comments, into one order",
            shared_r[k].name,
            shared_w[k].name,
            names(&shared_r),
            names(&shared_w)
        ));
    }
    for f in &shared_r {
        let g = shared_w.iter().find(|g| g.name == f.name).unwrap();
        if f.params.len() != g.params.len() {
            problems.push(format!(
                "{rust}::{} takes {} parameters ({}) but its twin in {wgsl} takes {} ({}): give them the same \
                 parameters, or list a Rust parameter that stands for WGSL module-scope state in tests/twins.rs",
                f.name,
                f.params.len(),
                f.params.join(", "),
                g.params.len(),
                g.params.join(", ")
            ));
        }
    }

    // One-sided functions: listed, with a reason
    for f in r.iter().filter(|f| !in_wgsl(&f.name)) {
        match listed(&f.name) {
            Some(Side::Rust) => {}
            Some(Side::Generated) if generated.iter().any(|g| g.name == f.name) => {}
            Some(Side::Generated) => problems.push(format!(
                "{rust}::{} is listed in tests/twins.rs as generated, but gpu::shader::dispatch defines no such \
                 function: write its twin in {wgsl}, or list it as Rust-only with the reason",
                f.name
            )),
            _ => problems.push(format!(
                "{rust}::{} has no twin in {wgsl}: add one there at the same place, or list it in tests/twins.rs \
                 with the reason it has none",
                f.name
            )),
        }
    }
    for f in w.iter().filter(|f| !in_rust(&f.name)) {
        if listed(&f.name) != Some(Side::Wgsl) {
            problems.push(format!(
                "{wgsl}: fn {} has no twin in {rust}: add one there at the same place, or list it in \
                 tests/twins.rs with the reason it has none",
                f.name
            ));
        }
    }
    // The list itself: no entry for a function that now has a twin or is gone
    for &(name, side, _) in twins.one_sided {
        let (here, there, file, other) = match side {
            Side::Rust | Side::Generated => (in_rust(name), in_wgsl(name), rust, wgsl.as_str()),
            Side::Wgsl => (in_wgsl(name), in_rust(name), wgsl.as_str(), rust),
        };
        if !here {
            problems.push(format!(
                "{file} no longer defines `{name}`, listed in tests/twins.rs as one-sided: remove it from the list"
            ));
        } else if there {
            problems.push(format!(
                "`{name}` is listed in tests/twins.rs as one-sided, but {other} now defines it too: remove it from \
                 the list so the twins are compared"
            ));
        }
    }
    problems
}

/// The repository root.
fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The text of a joined shader file, as the program embeds it.
fn wgsl_text(name: &str) -> &'static str {
    shader::shader_files()
        .into_iter()
        .find(|(n, _)| *n == name)
        .unwrap_or_else(|| panic!("shaders/{name} is not in shader::shader_files()"))
        .1
}

#[test]
fn twins_share_names_order_and_arity() {
    let generated = top_level_functions(&shader::dispatch(&shader::ProgramKinds::all()));
    let mut problems = Vec::new();
    for twins in &twins() {
        let rust = std::fs::read_to_string(root().join(twins.rust))
            .unwrap_or_else(|e| panic!("{}: {e} (fix its entry in tests/twins.rs)", twins.rust));
        problems.extend(check(twins, &rust, wgsl_text(twins.wgsl), &generated));
    }
    assert!(problems.is_empty(), "the twins disagree:\n{}", problems.join("\n"));
}

#[test]
fn every_joined_shader_file_is_listed() {
    // A new shader file must say which Rust file is its twin
    let all = twins();
    let listed: BTreeSet<&str> = all.iter().map(|t| t.wgsl).chain(NOT_FUNCTION_TWINS.iter().map(|t| t.0)).collect();
    let joined: BTreeSet<&str> = shader::shader_files().iter().map(|(n, _)| *n).collect();
    let unlisted: Vec<_> = joined.difference(&listed).collect();
    assert!(
        unlisted.is_empty(),
        "shader files with no entry in tests/twins.rs FIXED_TWINS (nor a registered shape): {unlisted:?}"
    );
    assert_eq!(listed.len(), all.len() + NOT_FUNCTION_TWINS.len(), "a shader file is listed twice");
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// A Rust file's module doc, its `//!` lines joined.
fn module_doc(src: &str) -> String {
    let lines = src.lines().filter_map(|l| l.trim_start().strip_prefix("//!"));
    lines.flat_map(str::split_whitespace).collect::<Vec<_>>().join(" ")
}

#[test]
fn module_headers_name_the_listed_twins() {
    let mut problems = Vec::new();
    for twins in &twins() {
        // The Rust module doc names the WGSL file
        let doc = module_doc(&std::fs::read_to_string(root().join(twins.rust)).unwrap());
        if !doc.contains(&format!("`shaders/{}`", twins.wgsl)) {
            problems.push(format!("{}: its module doc does not name its twin `shaders/{}`", twins.rust, twins.wgsl));
        }
        // The WGSL header comment names the Rust file first after "Twin:"
        let header: String =
            wgsl_text(twins.wgsl).lines().map_while(|l| l.strip_prefix("//")).collect::<Vec<_>>().join(" ");
        let named = header.split_once("Twin:").and_then(|(_, rest)| {
            rest.split(|c: char| c.is_whitespace() || c == ',' || c == '(').find(|w| w.starts_with("src/"))
        });
        let named = named.map(|w| w.trim_end_matches(['.', ')']));
        if named != Some(twins.rust) {
            problems.push(format!(
                "shaders/{}: its header names {named:?} after `Twin:`, but tests/twins.rs pairs it with {}",
                twins.wgsl, twins.rust
            ));
        }
    }
    // Every twin a module doc claims is listed
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    for path in files {
        let doc = module_doc(&std::fs::read_to_string(&path).unwrap());
        let rust = path.strip_prefix(root()).unwrap().to_string_lossy().replace('\\', "/");
        for claim in doc.split("Twin: `shaders/").skip(1) {
            let wgsl = claim.split('`').next().unwrap();
            let paired = twins().iter().any(|t| t.rust == rust && t.wgsl == wgsl);
            if !paired && !NOT_FUNCTION_TWINS.iter().any(|t| t.0 == wgsl) {
                problems.push(format!("{rust}: its module doc names the twin shaders/{wgsl}, not in tests/twins.rs"));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn scanner_reads_the_wgsl_program_as_naga_does() {
    // Names and parameter counts of every function and entry point
    let src = shader::source();
    let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    let mut naga: Vec<(String, usize)> =
        module.functions.iter().map(|(_, f)| (f.name.clone().unwrap(), f.arguments.len())).collect();
    naga.extend(module.entry_points.iter().map(|e| (e.name.clone(), e.function.arguments.len())));
    let mut scanned: Vec<(String, usize)> =
        top_level_functions(&src).into_iter().map(|f| (f.name, f.params.len())).collect();
    naga.sort();
    scanned.sort();
    assert_eq!(scanned, naga);
}

#[test]
fn scanner_skips_impls_modules_tests_comments_and_literals() {
    let src = r##"
        //! fn doc_comment() {}
        use std::fmt;
        /* fn block() { /* nested */ } */
        pub fn first<'a, T: Into<f32>>(a: &'a [T], mut b: impl Fn(u32, u32) -> u32, (c, d): (f32, f32),) -> f32 {
            let s = "fn in_string() {"; let r = r#"fn raw() { "#; let ch = '{'; let q = '\'';
            0.0
        }
        impl Thing { pub fn method(&self, x: u32) {} }
        pub(crate) fn second() {}
        #[cfg(test)]
        fn test_helper() {}
        #[cfg(test)]
        mod tests { fn inner() {} }
        type F = fn(u32) -> u32;
        pub mod r#box { pub fn nested() {} }
        #[inline]
        fn third(x: [u32; 3]) -> u32 { x[0] }
    "##;
    let found = top_level_functions(src);
    let names: Vec<&str> = found.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["first", "second", "third"]);
    assert_eq!(found[0].params, ["a", "b", "(c,d)"]);
    assert_eq!(found[2].params, ["x"]);
    let wgsl = "@compute @workgroup_size(8, 8)\nfn entry(@builtin(global_invocation_id) gid: vec3<u32>, \
                counts: ptr<function, array<f32, 4>>) {}\nstruct S { a: u32 }\nfn f() -> vec3<f32> { return 1; }";
    let found = top_level_functions(wgsl);
    assert_eq!(
        found,
        [
            Function { name: "entry".into(), params: vec!["gid".into(), "counts".into()] },
            Function { name: "f".into(), params: vec![] },
        ]
    );
}

/// The twins the checker's own tests use.
const TOY: Twins = Twins {
    rust: "src/toy.rs",
    wgsl: "toy.wgsl",
    state: &[("data", "the scene")],
    one_sided: &[("rust_only", Side::Rust, "a test"), ("made", Side::Generated, "a test")],
};

/// The checker's report on a Rust and a WGSL source of `TOY`.
fn toy_problems(rust: &str, wgsl: &str) -> Vec<String> {
    let generated = top_level_functions("fn made(x: u32) {}");
    check(&TOY, rust, wgsl, &generated)
}

#[test]
fn checker_accepts_agreeing_twins() {
    let rust = "pub fn a(data: &SceneData, x: f32) {}\nfn rust_only() {}\nfn made() {}\npub fn b(y: f32, z: f32) {}";
    let wgsl = "fn a(x: f32) {}\nfn b(y: f32, z: f32) {}";
    assert_eq!(toy_problems(rust, wgsl), Vec::<String>::new());
}

#[test]
fn checker_reports_a_swapped_order() {
    let rust = "pub fn a(data: &SceneData) {}\nfn rust_only() {}\nfn made() {}\npub fn b() {}\npub fn c() {}";
    let wgsl = "fn b() {}\nfn a() {}\nfn c() {}";
    let problems = toy_problems(rust, wgsl);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(problems[0].contains("order") && problems[0].contains("`a` comes where its twin has `b`"), "{problems:?}");
}

#[test]
fn checker_reports_a_different_arity() {
    let rust = "fn data_user(data: &SceneData) {}\nfn rust_only() {}\nfn made() {}\npub fn a(x: f32, y: f32) {}";
    let wgsl = "fn data_user() {}\nfn a(x: f32) {}";
    let problems = toy_problems(rust, wgsl);
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(problems[0].contains("src/toy.rs::a takes 2 parameters (x, y)"), "{problems:?}");
    assert!(problems[0].contains("shaders/toy.wgsl takes 1 (x)"), "{problems:?}");
}

#[test]
fn checker_reports_unlisted_and_stale_entries() {
    // `extra` and `gpu_extra` are unlisted; `rust_only` now has a twin;
    // `made` is gone; no function takes the state parameter `data`
    let rust = "fn rust_only() {}\nfn extra() {}";
    let wgsl = "fn rust_only() {}\nfn gpu_extra() {}";
    let problems = toy_problems(rust, wgsl).join("\n");
    for expected in [
        "src/toy.rs::extra has no twin in shaders/toy.wgsl",
        "shaders/toy.wgsl: fn gpu_extra has no twin in src/toy.rs",
        "`rust_only` is listed in tests/twins.rs as one-sided, but shaders/toy.wgsl now defines it too",
        "src/toy.rs no longer defines `made`",
        "src/toy.rs: no function takes `data`",
    ] {
        assert!(problems.contains(expected), "missing {expected:?} in:\n{problems}");
    }
    // A function listed as generated that the dispatch does not define
    let problems = check(&TOY, "fn data_user(data: u32) {}\nfn rust_only() {}\nfn made() {}", "", &[]);
    assert!(problems.iter().any(|p| p.contains("gpu::shader::dispatch defines no such function")), "{problems:?}");
}
