//! The layers of the crate and the imports allowed between them, checked by
//! reading every file under `src/`: a layer names only the layers below it,
//! and `cpu/` and `gpu/` never name each other, in test code as well as in
//! the code they ship. No device needed.
//!
//! A file's layer is its top-level module (`src/X.rs` or `src/X/...`; the
//! binary's `main.rs` and `cli.rs` are `cli`, the crate root `lib.rs` is
//! `lib`). A reference to another layer is a path from the crate root:
//! `crate::X`, `glint::X` (in the binary), each member of a
//! `use crate::{X, ...}` group, a `super::` path that climbs out of the
//! file's top-level module, and `crate::Name` for a `Name` that `lib.rs`
//! re-exports from `X`. Comments (doc links included), string literals and
//! attributes are not read.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Stands for every layer in an import list.
const ANY: &str = "*";

/// The layers from the bottom up: each, the layers it may import, and the
/// layers its test code (`#[cfg(test)]` and `#[test]` items, and the files of
/// `#[cfg(test)] mod x;`) may import besides. A layer may import only layers
/// listed above it.
#[rustfmt::skip]
const LAYERS: &[(&str, &[&str], &[&str])] = &[
    // Foundations
    ("math",     &[], &[]),
    ("sampling", &[], &[]),
    // Test support: seeded streams, scratch folders, f64 oracles
    ("testing",  &["sampling"], &[]),
    ("error",    &[], &[]),
    ("image",    &["error"], &["testing"]),
    // The records both renderers read
    ("shared",   &["math"], &[]),
    // Colour patterns over the records' vocabulary
    ("texture",  &["shared", "math"], &["testing"]),
    // One file per primitive, each parsing its own scene keys (with
    // located errors); their tests draw seeded rays
    ("shapes",   &["shared", "math", "error"], &["sampling", "testing"]),
    // Aggregates of shapes
    ("bvh",      &["shapes", "shared", "math", "sampling", "error"], &["testing"]),
    ("csg",      &["shapes", "shared", "math", "sampling", "error"], &[]),
    // Mesh importers and generators
    ("mesh",     &["shared", "math", "error"], &["testing"]),
    // The scene: format, validation, build
    ("scene",    &["shared", "texture", "shapes", "bvh", "csg", "mesh", "math", "error", "sampling"], &[]),
    // The two renderers, which never import each other
    ("cpu",      &["scene", "shared", "texture", "shapes", "bvh", "csg", "mesh", "math", "error", "sampling", "image"], &[]),
    ("gpu",      &["scene", "shared", "texture", "shapes", "bvh", "csg", "mesh", "math", "error", "sampling", "image", "testing"], &[]),
    // Image comparison
    ("compare",  &["image"], &[]),
    // The top: the viewer, the benchmark, the binary and the crate root
    ("viewer",   &[ANY], &[]),
    ("bench",    &[ANY], &[]),
    ("render",   &[ANY], &[]),
    ("cli",      &[ANY], &[]),
    ("lib",      &[ANY], &[]),
];

/// One token of Rust source, with comments and literals' contents gone.
#[derive(Debug)]
struct Token {
    text: String,
    line: usize,
}

fn is_ident_start(c: char) -> bool {
    c.is_alphabetic() || c == '_'
}

fn is_ident(t: &str) -> bool {
    t.chars().next().is_some_and(is_ident_start)
}

/// The tokens of `src`: identifiers, `::`, and single punctuation
/// characters. Comments, strings (raw, byte and C strings too) and char
/// literals are dropped; lifetimes lose their quote.
fn tokens(src: &str) -> Vec<Token> {
    let c: Vec<char> = src.chars().collect();
    let at = |i: usize| c.get(i).copied().unwrap_or('\0');
    let mut out = Vec::new();
    let mut line = 1;
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch == '\n' {
            line += 1;
            i += 1;
        } else if ch.is_whitespace() {
            i += 1;
        } else if ch == '/' && at(i + 1) == '/' {
            // A line comment, doc comments included
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && at(i + 1) == '*' {
            // A block comment; they nest
            let mut level = 0;
            while i < c.len() {
                if c[i] == '/' && at(i + 1) == '*' {
                    level += 1;
                    i += 2;
                } else if c[i] == '*' && at(i + 1) == '/' {
                    level -= 1;
                    i += 2;
                    if level == 0 {
                        break;
                    }
                } else {
                    line += (c[i] == '\n') as usize;
                    i += 1;
                }
            }
        } else if ch == '"' {
            // A string; escapes may hide a quote
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    i += 1;
                }
                line += (at(i) == '\n') as usize;
                i += 1;
            }
            i += 1;
        } else if ch == '\'' {
            // A char literal, or a lifetime
            if at(i + 1) == '\\' {
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if at(i + 2) == '\'' {
                i += 3;
            } else {
                i += 1;
            }
        } else if is_ident_start(ch) {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            if matches!(word.as_str(), "r" | "br" | "cr") && matches!(at(i), '"' | '#') {
                let hashes = c[i..].iter().take_while(|&&h| h == '#').count();
                if at(i + hashes) == '"' {
                    // A raw string: up to a quote followed by as many hashes
                    i += hashes + 1;
                    while i < c.len() && !(c[i] == '"' && c[i + 1..].iter().take(hashes).all(|&h| h == '#')) {
                        line += (c[i] == '\n') as usize;
                        i += 1;
                    }
                    i = (i + 1 + hashes).min(c.len());
                    continue;
                }
                if word == "r" && hashes == 1 && is_ident_start(at(i + 1)) {
                    // A raw identifier: the next word, without `r#`
                    i += 1;
                    continue;
                }
            }
            out.push(Token { text: word, line });
        } else if ch.is_ascii_digit() {
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
        } else if ch == ':' && at(i + 1) == ':' {
            out.push(Token { text: "::".into(), line });
            i += 2;
        } else {
            out.push(Token { text: ch.to_string(), line });
            i += 1;
        }
    }
    out
}

/// The index of the token that closes the bracket opened at `open`.
fn closing(t: &[Token], open: usize) -> usize {
    let (o, c) = (t[open].text.as_str(), if t[open].text == "[" { "]" } else { "}" });
    let mut level = 0;
    for (k, tok) in t.iter().enumerate().skip(open) {
        if tok.text == o {
            level += 1;
        } else if tok.text == c {
            level -= 1;
            if level == 0 {
                return k;
            }
        }
    }
    t.len() - 1
}

/// The first segments of the paths that start at token `k`, just after a
/// root (`crate::`): one name, or the head of each member of a group.
fn heads(t: &[Token], k: usize) -> Vec<&Token> {
    let Some(first) = t.get(k) else {
        return Vec::new();
    };
    if first.text != "{" {
        return if is_ident(&first.text) { vec![first] } else { Vec::new() };
    }
    let mut out = Vec::new();
    let mut level = 0usize;
    let mut expect_head = true;
    for tok in &t[k + 1..closing(t, k)] {
        match tok.text.as_str() {
            "{" => level += 1,
            "}" => level -= 1,
            "," if level == 0 => {
                expect_head = true;
                continue;
            }
            s if level == 0 && expect_head && is_ident(s) && s != "self" => out.push(tok),
            _ => {}
        }
        expect_head = false;
    }
    out
}

/// A path from the crate root, found in a file.
#[derive(Debug)]
struct Reference {
    line: usize,
    /// The path's first segment after the root.
    name: String,
    /// Whether it lies in test-only code.
    in_test: bool,
}

/// What one file says about the layers.
#[derive(Debug, Default)]
struct Scan {
    references: Vec<Reference>,
    /// Modules declared by `#[cfg(test)] mod x;`, as full module paths.
    test_modules: Vec<Vec<String>>,
}

/// Whether an attribute's tokens (inside `#[...]`) make its item test-only.
fn is_test_attribute(attr: &[Token]) -> bool {
    let words: Vec<&str> = attr.iter().map(|t| t.text.as_str()).collect();
    words == ["test"] || (words.first() == Some(&"cfg") && words.contains(&"test") && !words.contains(&"not"))
}

/// Reads the source of the module at `module` (its path from the crate root).
fn scan(module: &[String], src: &str) -> Scan {
    let t = tokens(src);
    let text = |k: usize| t.get(k).map_or("", |tok: &Token| tok.text.as_str());
    let mut scan = Scan::default();
    let mut depth = 0usize; // braces
    let mut nest = 0usize; // parentheses and brackets
    let mut inline: Vec<(String, usize)> = Vec::new(); // inline modules: name, depth inside
    let mut pending_mod: Option<String> = None;
    let mut cfg_pending = false;
    let mut test_item: Option<(usize, usize)> = None; // depth, nest where a test-only item began
    let mut file_test = false;
    let mut i = 0;
    while i < t.len() {
        // Attributes: skipped, noting the ones that make an item test-only
        if text(i) == "#" {
            let inner = text(i + 1) == "!";
            let open = i + 1 + inner as usize;
            if text(open) == "[" {
                let close = closing(&t, open);
                if is_test_attribute(&t[open + 1..close]) {
                    if !inner {
                        cfg_pending = true;
                    } else if depth == 0 {
                        file_test = true;
                    }
                }
                i = close + 1;
                continue;
            }
        }
        if std::mem::take(&mut cfg_pending) && test_item.is_none() {
            test_item = Some((depth, nest));
        }
        let in_test = file_test || test_item.is_some();
        let path = || module.iter().cloned().chain(inline.iter().map(|m| m.0.clone())).collect::<Vec<_>>();
        let starts_path = text(i + 1) == "::" && text(i.wrapping_sub(1)) != "::";
        let mut found: Vec<&Token> = Vec::new();
        match text(i) {
            "{" => {
                depth += 1;
                if let Some(name) = pending_mod.take() {
                    inline.push((name, depth));
                }
            }
            "}" => {
                if inline.last().is_some_and(|m| m.1 == depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
                if test_item.is_some_and(|(d, _)| depth <= d) {
                    test_item = None;
                }
            }
            "(" | "[" => nest += 1,
            ")" | "]" => nest = nest.saturating_sub(1),
            ";" if test_item == Some((depth, nest)) => test_item = None,
            "mod" if is_ident(text(i + 1)) => match text(i + 2) {
                "{" => pending_mod = Some(text(i + 1).to_string()),
                ";" if in_test => scan.test_modules.push([path(), vec![text(i + 1).to_string()]].concat()),
                _ => {}
            },
            "crate" | "glint" if starts_path => found = heads(&t, i + 2),
            "super" if starts_path => {
                // Climb; a path that reaches the crate root names a layer
                let mut k = i;
                let mut climbs = 0;
                while text(k) == "super" && text(k + 1) == "::" {
                    climbs += 1;
                    k += 2;
                }
                if climbs == path().len() {
                    found = heads(&t, k);
                }
            }
            _ => {}
        }
        for tok in found {
            scan.references.push(Reference { line: tok.line, name: tok.text.clone(), in_test });
        }
        i += 1;
    }
    scan
}

/// A file's layer: its top-level module.
fn layer_of(file: &str) -> &str {
    let top = file.strip_prefix("src/").unwrap_or(file).split('/').next().unwrap_or("");
    match top {
        "main.rs" | "cli.rs" => "cli",
        _ => top.strip_suffix(".rs").unwrap_or(top),
    }
}

/// A file's module path from its crate's root.
fn module_path(file: &str) -> Vec<String> {
    let rest = file.strip_prefix("src/").unwrap_or(file);
    let rest = rest.strip_suffix(".rs").unwrap_or(rest);
    let mut path: Vec<String> = rest.split('/').map(String::from).collect();
    if matches!(path.as_slice(), [only] if only == "lib" || only == "main") || path.last().is_some_and(|l| l == "mod") {
        path.pop();
    }
    path
}

/// The names `lib.rs` re-exports at the crate root (`pub use X::Name;`),
/// with the layer each comes from.
fn root_reexports(lib: &str) -> BTreeMap<String, String> {
    let t = tokens(lib);
    let mut out = BTreeMap::new();
    for (k, tok) in t.iter().enumerate() {
        if tok.text != "use" {
            continue;
        }
        let mut words = t[k + 1..].iter().map(|t| t.text.as_str()).take_while(|&w| w != ";").filter(|w| is_ident(w));
        let layer = words.find(|&w| w != "crate").unwrap_or("");
        for name in words {
            out.insert(name.to_string(), layer.to_string());
        }
    }
    out
}

/// Every import the table does not allow, as `file:line: layer A imports
/// layer B`, and every file or name that maps to no layer. `files` are
/// (path from the repository root, source).
fn violations(files: &[(String, String)]) -> Vec<String> {
    let table: BTreeMap<&str, (&[&str], &[&str])> = LAYERS.iter().map(|&(l, i, t)| (l, (i, t))).collect();
    let reexports = files.iter().find(|f| f.0 == "src/lib.rs").map(|f| root_reexports(&f.1)).unwrap_or_default();
    let scans: Vec<Scan> = files.iter().map(|(file, src)| scan(&module_path(file), src)).collect();
    let test_modules: BTreeSet<&Vec<String>> = scans.iter().flat_map(|s| &s.test_modules).collect();
    let mut problems = Vec::new();
    for ((file, _), scan) in files.iter().zip(&scans) {
        let layer = layer_of(file);
        let Some(&(imports, test_imports)) = table.get(layer) else {
            problems.push(format!("{file}: its top-level module `{layer}` has no row in LAYERS"));
            continue;
        };
        let path = module_path(file);
        let file_test = (1..=path.len()).any(|n| test_modules.contains(&path[..n].to_vec()));
        for r in &scan.references {
            let target = if table.contains_key(r.name.as_str()) { Some(&r.name) } else { reexports.get(&r.name) };
            let Some(target) = target.map(String::as_str) else {
                problems.push(format!("{file}:{}: `{}` at the crate root is no layer in LAYERS", r.line, r.name));
                continue;
            };
            let allowed = target == layer
                || imports.contains(&ANY)
                || imports.contains(&target)
                || ((r.in_test || file_test) && test_imports.contains(&target));
            if !allowed {
                problems.push(format!("{file}:{}: layer {layer} imports layer {target}", r.line));
            }
        }
    }
    problems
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

#[test]
fn layers_import_only_the_layers_the_table_allows() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut paths = Vec::new();
    rust_files(&root.join("src"), &mut paths);
    paths.sort();
    let files: Vec<(String, String)> = paths
        .iter()
        .map(|p| {
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/");
            (rel, std::fs::read_to_string(p).unwrap())
        })
        .collect();
    let problems = violations(&files);
    assert!(
        problems.is_empty(),
        "imports against the layers (move the code to a layer that may import what it needs; \
         the table is LAYERS in tests/layers.rs):\n{}",
        problems.join("\n")
    );
}

#[test]
fn the_table_lists_each_layer_once_and_points_only_down() {
    let mut seen: Vec<&str> = Vec::new();
    for &(layer, imports, test_imports) in LAYERS {
        assert!(!seen.contains(&layer), "{layer} has two rows");
        for &to in imports.iter().chain(test_imports) {
            assert!(to == ANY || seen.contains(&to), "{layer} may import {to}, which is not listed above it");
        }
        seen.push(layer);
    }
}

/// Runs the check on sources given as (file, text).
fn check(files: &[(&str, &str)]) -> Vec<String> {
    violations(&files.iter().map(|&(f, s)| (f.to_string(), s.to_string())).collect::<Vec<_>>())
}

#[test]
fn the_scanner_finds_paths_to_other_layers() {
    // A renderer naming the other, on one line and inside a multi-line group
    let cpu = "use crate::gpu::shader::prelude;\n\
               use crate::{\n    shared::Hit,\n    gpu::x,\n};\n\
               // use crate::gpu::in_a_comment;\n\
               /// [`crate::gpu`]\n\
               fn f() -> &'static str { \"crate::gpu::in_a_string\" }\n";
    assert_eq!(
        check(&[("src/cpu/trace.rs", cpu)]),
        ["src/cpu/trace.rs:1: layer cpu imports layer gpu", "src/cpu/trace.rs:4: layer cpu imports layer gpu"]
    );
    // `super::` out of the layer's folder, and a test-only allowance that
    // holds in test code only
    let shape = "use super::super::scene::Scene;\n\
                 use crate::sampling::pcg_hash;\n\
                 use super::HitList;\n\
                 #[cfg(test)]\nmod tests {\n    use crate::sampling::pcg_hash;\n    \
                 use super::super::super::{math::Ray, scene::transform};\n}\n\
                 use crate::sampling::hash_to_unit;\n";
    assert_eq!(
        check(&[("src/shapes/disk.rs", shape)]),
        [
            "src/shapes/disk.rs:1: layer shapes imports layer scene",
            "src/shapes/disk.rs:2: layer shapes imports layer sampling",
            "src/shapes/disk.rs:7: layer shapes imports layer scene",
            "src/shapes/disk.rs:9: layer shapes imports layer sampling",
        ]
    );
    // A file declared by `#[cfg(test)] mod x;` is test code throughout
    let files =
        [("src/shapes/mod.rs", "#[cfg(test)]\nmod checks;\n"), ("src/shapes/checks.rs", "use crate::sampling::x;\n")];
    assert_eq!(check(&files), Vec::<String>::new());
}
