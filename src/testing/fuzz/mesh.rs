//! Mesh-file cases: the committed files under `tests/data/meshes/` (the
//! workspace's `meshes/`) and `scenes/meshes/`, mutated by structure.
//!
//! - OBJ and MTL: tokens replaced by out-of-range, relative, malformed and
//!   slashed indices, by NaN, infinities and overflowing numbers; tokens
//!   dropped and added; faces of thousands of corners; keywords swapped;
//!   lines repeated thousands of times, removed, continued with `\`;
//!   `mtllib`, `usemtl` and `map_Kd` naming odd files and materials.
//! - PLY: header counts made huge, negative or not numbers; property and
//!   list types changed, properties dropped, repeated and added; the
//!   format switched between ASCII and binary; `end_header` dropped; ASCII
//!   bodies mutated as OBJ tokens are (list counts of billions), binary
//!   bodies by words of NaN, infinity and all-ones.
//! - glTF and GLB: the JSON's accessors (counts, offsets, component types,
//!   types, sparse storage), buffer views (strides, offsets, lengths),
//!   buffers (lengths, URIs, truncated `data:` URIs), primitives (modes,
//!   indices, attributes), nodes (cycles, singular and NaN matrices),
//!   scenes, textures, cameras and lights; any value replaced, removed or
//!   added; arrays grown to thousands; the GLB's chunk headers and its
//!   binary chunk; an external `.bin` buffer's words.
//! - Bicubic patch files (read through a scene, so their cases are
//!   [`Target::Scene`]): counts and indices made huge, zero or malformed,
//!   coordinates NaN; lines repeated, removed and swapped.

use std::path::{Path, PathBuf};

use gltf::json::Value;

use super::{clip, pick, replace, Case, Target, Tree};
use crate::testing::Rng;

/// The stem a mesh case's files are written under, beside its seed.
pub const CASE_STEM: &str = "fuzz_case";

/// The scene a patch file is read through.
const PATCH_SCENE: &str =
    "[camera]\nposition = [0, 3, -8]\nlook_at = [0, 1, 0]\nfov = 40\n\n[[light]]\nposition = [3, 5, -4]\n\n\
                           [[object]]\ntype = \"bicubic_patch\"\nfile = \"fuzz_case.patches\"\nflatness = 0.01\n";

/// The file formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Obj,
    Ply,
    Gltf,
    Glb,
    /// Bicubic patches (glint's own format, read through a scene).
    Patches,
}

/// One starting point.
#[derive(Debug)]
struct Seed {
    /// Its path in the workspace.
    name: String,
    /// Its folder in the workspace.
    dir: PathBuf,
    format: Format,
    bytes: Vec<u8>,
    /// For an OBJ file, the MTL files of its folder; for a glTF file, its
    /// external buffers: each name and contents.
    companions: Vec<(String, Vec<u8>)>,
}

/// A generator of mesh-file cases.
#[derive(Debug)]
pub struct MeshFuzzer {
    seeds: Vec<Seed>,
}

impl MeshFuzzer {
    /// Seeds from `tests/data/meshes/` and `scenes/meshes/` of the
    /// repository at `repo`.
    pub fn new(repo: &Path) -> std::io::Result<MeshFuzzer> {
        let mut seeds = Vec::new();
        for (from, to) in [("tests/data/meshes", "meshes"), ("scenes/meshes", "scenes/meshes")] {
            let root = repo.join(from);
            let mut files = Vec::new();
            mesh_files(&root, &mut files)?;
            files.sort();
            for file in files {
                let format = match file.extension().and_then(|e| e.to_str()) {
                    Some("obj") => Format::Obj,
                    Some("ply") => Format::Ply,
                    Some("gltf") => Format::Gltf,
                    Some("glb") => Format::Glb,
                    Some("patches") => Format::Patches,
                    _ => continue,
                };
                let bytes = std::fs::read(&file)?;
                let folder = file.parent().unwrap_or(&root).to_path_buf();
                let dir = Path::new(to).join(folder.strip_prefix(&root).unwrap_or(Path::new("")));
                let mut companions = Vec::new();
                let wanted: Vec<String> = match format {
                    Format::Obj => list_dir(&folder)?.into_iter().filter(|n| n.ends_with(".mtl")).collect(),
                    Format::Gltf => buffer_uris(&bytes).into_iter().filter(|u| folder.join(u).is_file()).collect(),
                    _ => Vec::new(),
                };
                for name in wanted {
                    companions.push((name.clone(), std::fs::read(folder.join(&name))?));
                }
                let name = dir.join(file.file_name().unwrap_or_default()).display().to_string();
                seeds.push(Seed { name, dir, format, bytes, companions });
            }
        }
        Ok(MeshFuzzer { seeds })
    }

    /// How many seeds there are.
    pub fn seed_count(&self) -> usize {
        self.seeds.len()
    }

    /// A case drawn from `rng`, named `name` in its label.
    pub fn case(&self, rng: &mut Rng, name: &str) -> Case {
        let seed = pick(rng, &self.seeds);
        let mut changes = Vec::new();
        let main = |ext: &str| format!("{CASE_STEM}.{ext}");
        let files = match seed.format {
            Format::Obj if !seed.companions.is_empty() && rng.chance(0.25) => {
                // A mutated MTL file, read through the OBJ file
                let (mtl_name, mtl) = pick(rng, &seed.companions);
                let mut lines = text_lines(mtl);
                for _ in 0..1 + rng.below(3) {
                    changes.push(mutate_lines(rng, &mut lines, &MTL));
                }
                changes.insert(0, format!("{mtl_name} as {CASE_STEM}.mtl"));
                let obj: Vec<String> = text_lines(&seed.bytes)
                    .into_iter()
                    .map(|l| if l.starts_with("mtllib") { format!("mtllib {CASE_STEM}.mtl") } else { l })
                    .collect();
                vec![(main("obj"), obj.join("\n").into_bytes()), (main("mtl"), lines.join("\n").into_bytes())]
            }
            Format::Obj => {
                let mut lines = text_lines(&seed.bytes);
                for _ in 0..1 + rng.below(3) {
                    changes.push(mutate_lines(rng, &mut lines, &OBJ));
                }
                vec![(main("obj"), lines.join("\n").into_bytes())]
            }
            Format::Ply => vec![(main("ply"), mutate_ply(rng, &seed.bytes, &mut changes))],
            Format::Gltf if !seed.companions.is_empty() && rng.chance(0.2) => {
                // A mutated external buffer
                let (bin_name, bin) = pick(rng, &seed.companions);
                let mut bin = bin.clone();
                for _ in 0..1 + rng.below(3) {
                    changes.push(mutate_words(rng, &mut bin));
                }
                changes.insert(0, format!("{bin_name} as {CASE_STEM}.bin"));
                let text = String::from_utf8_lossy(&seed.bytes)
                    .replace(&format!("\"{bin_name}\""), &format!("\"{CASE_STEM}.bin\""));
                vec![(main("gltf"), text.into_bytes()), (main("bin"), bin)]
            }
            Format::Gltf => {
                let bytes = match gltf::json::deserialize::from_slice::<Value>(&seed.bytes) {
                    Ok(mut json) => {
                        let mut raw = Vec::new();
                        for _ in 0..1 + rng.below(3) {
                            changes.push(mutate_json(rng, &mut json, &mut raw));
                        }
                        write_json(&json, &raw)
                    }
                    Err(_) => seed.bytes.clone(),
                };
                vec![(main("gltf"), bytes)]
            }
            Format::Glb => vec![(main("glb"), mutate_glb(rng, &seed.bytes, &mut changes))],
            Format::Patches => {
                let mut lines = text_lines(&seed.bytes);
                for _ in 0..1 + rng.below(3) {
                    changes.push(mutate_lines(rng, &mut lines, &PATCHES));
                }
                // A count (a line of one number) that lies
                let counts: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].trim().parse::<u64>().is_ok()).collect();
                if !counts.is_empty() && rng.chance(0.3) {
                    let (at, count) = (*pick(rng, &counts), pick(rng, COUNT_TOKENS));
                    lines[at] = count.to_string();
                    changes.push(format!("line {}: count {count:?}", at + 1));
                }
                vec![(main("toml"), PATCH_SCENE.as_bytes().to_vec()), (main("patches"), lines.join("\n").into_bytes())]
            }
        };
        Case {
            target: if seed.format == Format::Patches { Target::Scene } else { Target::Mesh },
            label: format!("{name}: {}: {}", seed.name, changes.join("; ")),
            dir: seed.dir.clone(),
            files,
        }
    }
}

/// The files of `dir` with mesh extensions, recursively.
fn mesh_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            mesh_files(&path, out)?;
        } else {
            out.push(path);
        }
    }
    Ok(())
}

/// The names of the files in `dir`.
fn list_dir(dir: &Path) -> std::io::Result<Vec<String>> {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        names.push(entry?.file_name().to_string_lossy().into_owned());
    }
    names.sort();
    Ok(names)
}

/// The `uri`s of a glTF file's buffers that are file names.
fn buffer_uris(bytes: &[u8]) -> Vec<String> {
    let Ok(json) = gltf::json::deserialize::from_slice::<Value>(bytes) else { return Vec::new() };
    json.get("buffers")
        .and_then(Value::as_array)
        .map(|buffers| {
            buffers
                .iter()
                .filter_map(|b| b.get("uri").and_then(Value::as_str))
                .filter(|u| !u.starts_with("data:"))
                .map(str::to_string)
                .collect()
        })
        .unwrap_or_default()
}

/// The lines of a text file (bytes that are not UTF-8 replaced), each with
/// any `\r` it ends with.
fn text_lines(bytes: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(bytes).split('\n').map(str::to_string).collect()
}

/// What the line mutations of a text format know of it.
struct Dialect {
    /// Its keywords, for swapping and for new lines.
    keywords: &'static [&'static str],
    /// The keywords whose arguments are vertex indices.
    indexed: &'static [&'static str],
    /// Lines naming files or materials, with odd names.
    naming: &'static [&'static str],
    /// Whether a line's first token is a count (PLY lists) rather than a keyword.
    counted: bool,
    /// What separates tokens besides whitespace, and joins them.
    separator: &'static str,
}

const OBJ: Dialect = Dialect {
    keywords: &[
        "v", "vt", "vn", "vp", "f", "l", "p", "o", "g", "s", "usemtl", "mtllib", "curv", "surf", "cstype", "deg", "#",
        "", "V", "F", "fo", "f\t",
    ],
    indexed: &["f", "l", "p", "fo"],
    naming: &[
        "mtllib",
        "mtllib .",
        "mtllib missing.mtl",
        "mtllib fuzz_case.obj",
        "mtllib ../",
        "mtllib a b",
        "mtllib /",
        "mtllib cube.mtl cube.mtl",
        "usemtl",
        "usemtl missing",
        "usemtl \u{202e}",
        "usemtl é",
        "o",
        "g a b c",
    ],
    counted: false,
    separator: " ",
};

const MTL: Dialect = Dialect {
    keywords: &[
        "newmtl", "Kd", "Ka", "Ks", "Ke", "Ns", "Ni", "d", "Tr", "illum", "map_Kd", "map_Ks", "map_d", "bump", "norm",
        "Pr", "Pm", "#", "",
    ],
    indexed: &["illum"],
    naming: &[
        "newmtl",
        "newmtl a",
        "newmtl é",
        "map_Kd",
        "map_Kd missing.png",
        "map_Kd .",
        "map_Kd fuzz_case.obj",
        "map_Kd -o 1 2 3",
        "map_Kd -s 1 1 1 quad.png",
        "map_Kd -bm 2 quad.png",
        "map_Kd -clamp on quad.png",
        "map_Kd -blendu",
        "map_Kd -mm 0 1 -type sphere ../quad.png",
        "map_Kd C:\\x\\y.png",
        "map_Kd a b.png",
        "map_Kd ../quad.png",
        "map_Kd quad.png extra",
    ],
    counted: false,
    separator: " ",
};

const PLY_BODY: Dialect =
    Dialect { keywords: &["3", "4", "0", "1"], indexed: &[], naming: &[], counted: true, separator: " " };

/// Patch files: counts alone on their lines, patches of 16 indices, points
/// of three numbers, all separated by commas.
const PATCHES: Dialect =
    Dialect { keywords: &["32", "0", "#"], indexed: &[], naming: &[], counted: true, separator: "," };

/// Index spellings: zero, relative, past the ends of 32 and 64 bits,
/// malformed slash groups.
const INDEX_TOKENS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "99999",
    "-99999",
    "2147483647",
    "2147483648",
    "-2147483648",
    "-2147483649",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "18446744073709551615",
    "1000000000000",
    "1/",
    "1//",
    "//1",
    "1/1/1/1",
    "/",
    "1/-1",
    "1/0",
    "1//0",
    "1/99999",
    "1//99999",
    "a",
    "1.5",
    "nan",
    "1e3",
    "+1",
    "１",
    "1/1",
    "1//1",
];

/// Number spellings: NaN and infinities in the spellings C and Rust accept,
/// overflow and underflow, malformed numbers.
const NUMBER_TOKENS: &[&str] = &[
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "Infinity",
    "infinity",
    "1e400",
    "-1e400",
    "1e-400",
    "0",
    "-0",
    "1e38",
    "3.5e38",
    "1e-45",
    "0x10",
    "1,5",
    "1.2.3",
    "--1",
    "+",
    "-",
    "e5",
    ".",
    "1e",
    "1_0",
    "5e-324",
    "1.#INF",
    "-1.#IND",
    "4294967296",
    "-1",
    "0.5",
    "255",
    "256",
    "65535",
];

/// Mutates the lines of a text format once, describing the change.
fn mutate_lines(rng: &mut Rng, lines: &mut Vec<String>, dialect: &Dialect) -> String {
    if lines.is_empty() {
        lines.push(String::new());
    }
    let vertices = lines.iter().filter(|l| l.starts_with("v ")).count().max(8);
    let at = rng.below(lines.len());
    let separator = dialect.separator;
    let tokens: Vec<String> = lines[at]
        .split(|c: char| c.is_whitespace() || separator.contains(c))
        .filter(|t| !t.is_empty())
        .map(str::to_string)
        .collect();
    let keyword = if dialect.counted { "" } else { tokens.first().map_or("", String::as_str) };
    let indexed = dialect.indexed.contains(&keyword);
    match rng.below(14) {
        0..=3 if tokens.len() >= 2 || (dialect.counted && !tokens.is_empty()) => {
            // One token replaced
            let first = usize::from(!dialect.counted);
            let i = first + rng.below(tokens.len() - first);
            let token = if (dialect.counted && i == 0) || indexed && rng.chance(0.8) {
                index_token(rng, vertices)
            } else {
                pick(rng, NUMBER_TOKENS).to_string()
            };
            let mut tokens = tokens;
            let old = std::mem::replace(&mut tokens[i], token.clone());
            lines[at] = tokens.join(separator);
            format!("line {}: {old:?} -> {token:?}", at + 1)
        }
        4 if tokens.len() >= 2 => {
            let mut tokens = tokens;
            let i = 1 + rng.below(tokens.len() - 1);
            tokens.remove(i);
            lines[at] = tokens.join(separator);
            format!("line {}: token {i} dropped", at + 1)
        }
        5 => {
            let n = 1 + rng.below(5);
            let extra: Vec<String> = (0..n)
                .map(|_| if indexed { index_token(rng, vertices) } else { pick(rng, NUMBER_TOKENS).to_string() })
                .collect();
            lines[at] = format!("{}{separator}{}", lines[at], extra.join(separator));
            format!("line {}: {n} tokens added", at + 1)
        }
        6 => {
            // A polygon of thousands of corners
            let n = *pick(rng, &[3, 4, 5, 50, 1000, 5000]);
            let style = rng.below(5);
            let corners: Vec<String> = (0..n)
                .map(|i| match style {
                    0 => (1 + rng.below(vertices)).to_string(),
                    1 => "1".to_string(),
                    2 => (1 + i % 2).to_string(),
                    3 => format!("-{}", 1 + i % vertices),
                    _ => (1 + i % vertices).to_string(),
                })
                .collect();
            let head = if dialect.counted { n.to_string() } else { "f".to_string() };
            lines.insert(at, format!("{head}{separator}{}", corners.join(separator)));
            format!("line {}: a polygon of {n} corners (style {style})", at + 1)
        }
        7 if !tokens.is_empty() && !dialect.counted => {
            let mut tokens = tokens;
            let new = pick(rng, dialect.keywords).to_string();
            let old = std::mem::replace(&mut tokens[0], new.clone());
            lines[at] = tokens.join(separator);
            format!("line {}: {old:?} -> {new:?}", at + 1)
        }
        8 => {
            let n = *pick(rng, &[2, 100, 5000]);
            let line = lines[at].clone();
            for _ in 1..n {
                lines.insert(at, line.clone());
            }
            format!("line {} repeated {n} times", at + 1)
        }
        9 => {
            let head = pick(rng, dialect.keywords).to_string();
            let n = rng.below(8);
            let args: Vec<String> = (0..n)
                .map(
                    |_| if rng.chance(0.5) { index_token(rng, vertices) } else { pick(rng, NUMBER_TOKENS).to_string() },
                )
                .collect();
            let line = format!("{head}{separator}{}", args.join(separator));
            lines.insert(at, line.clone());
            format!("line {}: inserted {:?}", at + 1, clip(&line, 40))
        }
        10 if !dialect.naming.is_empty() => {
            let line = pick(rng, dialect.naming).to_string();
            lines.insert(at, line.clone());
            format!("line {}: inserted {line:?}", at + 1)
        }
        11 => match rng.below(3) {
            0 => {
                lines[at].push_str(" \\");
                format!("line {}: continued", at + 1)
            }
            1 => {
                lines.push("\\".to_string());
                "a last line `\\`".to_string()
            }
            _ => {
                for l in lines.iter_mut() {
                    if !l.ends_with('\r') {
                        l.push('\r');
                    }
                }
                "CRLF line ends".to_string()
            }
        },
        12 => {
            lines.remove(at);
            format!("line {} removed", at + 1)
        }
        _ => {
            // Two lines swapped
            let other = rng.below(lines.len());
            lines.swap(at, other);
            format!("lines {} and {} swapped", at + 1, other + 1)
        }
    }
}

/// An index token for a file of `vertices` vertices: one just past either
/// end, or one of [`INDEX_TOKENS`].
fn index_token(rng: &mut Rng, vertices: usize) -> String {
    match rng.below(4) {
        0 => (vertices + 1).to_string(),
        1 => format!("-{}", vertices + 1),
        _ => {
            let mut token = pick(rng, INDEX_TOKENS).to_string();
            if rng.chance(0.2) {
                token = format!("{token}/{}/{}", pick(rng, INDEX_TOKENS), pick(rng, INDEX_TOKENS));
            }
            token
        }
    }
}

/// PLY element counts.
const COUNT_TOKENS: &[&str] = &[
    "0",
    "1",
    "2",
    "3",
    "8",
    "255",
    "65536",
    "1000000000",
    "1000000000000",
    "2147483648",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "-1",
    "1e9",
    "abc",
    "",
];

/// PLY scalar types, the standard and the sized names, and some that are not.
const PLY_TYPES: &[&str] = &[
    "char", "uchar", "short", "ushort", "int", "uint", "float", "double", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "float32", "float64", "float128", "list", "bool", "", "string",
];

/// PLY property names the importer reads.
const PLY_NAMES: &[&str] = &[
    "x",
    "y",
    "z",
    "nx",
    "ny",
    "nz",
    "red",
    "green",
    "blue",
    "diffuse_red",
    "u",
    "v",
    "s",
    "t",
    "texture_u",
    "texture_v",
    "vertex_indices",
    "vertex_index",
    "alpha",
];

/// Mutates a PLY file: its header lines, then its body as text or words.
fn mutate_ply(rng: &mut Rng, bytes: &[u8], changes: &mut Vec<String>) -> Vec<u8> {
    let end = find(bytes, b"end_header").map_or(bytes.len(), |i| {
        let after = i + b"end_header".len();
        after + bytes[after..].iter().take_while(|&&b| b == b'\r' || b == b'\n').count().min(2)
    });
    let mut header = text_lines(&bytes[..end]);
    let mut body = bytes[end..].to_vec();
    let binary = header.iter().any(|l| l.starts_with("format binary"));
    for _ in 0..1 + rng.below(3) {
        let change = if rng.chance(0.5) {
            mutate_ply_header(rng, &mut header)
        } else if binary {
            mutate_words(rng, &mut body)
        } else {
            let mut lines = text_lines(&body);
            let change = mutate_lines(rng, &mut lines, &PLY_BODY);
            body = lines.join("\n").into_bytes();
            change
        };
        changes.push(change);
    }
    let mut out = header.join("\n").into_bytes();
    out.extend_from_slice(&body);
    out
}

/// One change to a PLY header's lines.
fn mutate_ply_header(rng: &mut Rng, header: &mut Vec<String>) -> String {
    let lines_with = |header: &[String], head: &str| -> Vec<usize> {
        header.iter().enumerate().filter(|(_, l)| l.starts_with(head)).map(|(i, _)| i).collect()
    };
    let elements = lines_with(header, "element ");
    let properties = lines_with(header, "property ");
    match rng.below(9) {
        0 | 1 if !elements.is_empty() => {
            let at = *pick(rng, &elements);
            let name = header[at].split_whitespace().nth(1).unwrap_or("vertex").to_string();
            let count = pick(rng, COUNT_TOKENS);
            header[at] = format!("element {name} {count}");
            format!("header: element {name} {count}")
        }
        2 | 3 if !properties.is_empty() => {
            let at = *pick(rng, &properties);
            let mut tokens: Vec<String> = header[at].split_whitespace().map(str::to_string).collect();
            let i = 1 + rng.below(tokens.len().saturating_sub(2).max(1));
            if i < tokens.len() {
                tokens[i] = pick(rng, PLY_TYPES).to_string();
            }
            header[at] = tokens.join(" ");
            format!("header line {}: {:?}", at + 1, header[at])
        }
        4 if !properties.is_empty() => {
            let at = *pick(rng, &properties);
            if rng.chance(0.5) {
                header.remove(at);
                format!("header line {} removed", at + 1)
            } else {
                let line = header[at].clone();
                header.insert(at, line);
                format!("header line {} repeated", at + 1)
            }
        }
        5 => {
            let at = 1 + rng.below(header.len().max(2) - 1);
            let line = if rng.chance(0.7) {
                let ty = pick(rng, PLY_TYPES);
                let name = pick(rng, PLY_NAMES);
                if rng.chance(0.3) {
                    format!("property list {ty} {} {name}", pick(rng, PLY_TYPES))
                } else {
                    format!("property {ty} {name}")
                }
            } else {
                format!("element {} {}", pick(rng, &["vertex", "face", "edge", "é"]), pick(rng, COUNT_TOKENS))
            };
            header.insert(at.min(header.len()), line.clone());
            format!("header: inserted {line:?}")
        }
        6 => {
            let format = *pick(
                rng,
                &[
                    "format ascii 1.0",
                    "format binary_little_endian 1.0",
                    "format binary_big_endian 1.0",
                    "format ascii 2.0",
                    "format binary_middle_endian 1.0",
                    "format",
                    "format ascii",
                ],
            );
            match lines_with(header, "format").first() {
                Some(&at) => header[at] = format.to_string(),
                None => header.insert(1.min(header.len()), format.to_string()),
            }
            format!("header: {format:?}")
        }
        7 => {
            let line = *pick(rng, &["comment \u{0}", "obj_info é", "Created by Meshlab", "", "ply", "end_header"]);
            let at = rng.below(header.len() + 1);
            header.insert(at, line.to_string());
            format!("header: inserted {line:?} at line {}", at + 1)
        }
        _ => {
            let at = rng.below(header.len().max(1)).min(header.len().saturating_sub(1));
            if header.is_empty() {
                return "header empty".to_string();
            }
            header.remove(at);
            format!("header line {} removed", at + 1)
        }
    }
}

/// The first position of `needle` in `haystack`.
fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// Binary values that break readers: NaN and infinities as f32 (either
/// byte order), all ones, the signed limits, zero.
const WORDS: &[[u8; 4]] = &[
    [0x00, 0x00, 0xc0, 0x7f],
    [0x7f, 0xc0, 0x00, 0x00],
    [0x00, 0x00, 0x80, 0x7f],
    [0x7f, 0x80, 0x00, 0x00],
    [0x00, 0x00, 0x80, 0xff],
    [0xff, 0xff, 0xff, 0xff],
    [0xff, 0xff, 0xff, 0x7f],
    [0x7f, 0xff, 0xff, 0xff],
    [0x00, 0x00, 0x00, 0x80],
    [0x00, 0x00, 0x00, 0x00],
    [0x01, 0x00, 0x00, 0x00],
];

/// One change to binary data: a word, a half-word or a byte overwritten
/// with a value from [`WORDS`] at any offset, a cut, or bytes appended.
fn mutate_words(rng: &mut Rng, bytes: &mut Vec<u8>) -> String {
    if bytes.is_empty() || rng.chance(0.1) {
        let n = rng.below(16);
        bytes.extend((0..n).map(|_| 0xff));
        return format!("{n} bytes 0xff appended");
    }
    if rng.chance(0.1) {
        let at = rng.below(bytes.len());
        bytes.truncate(at);
        return format!("cut to {at} bytes");
    }
    let word = pick(rng, WORDS);
    let width = *pick(rng, &[1, 2, 4, 4, 4]);
    let at = rng.below(bytes.len());
    let at = if rng.chance(0.7) { at - at % width } else { at };
    let n = width.min(bytes.len() - at);
    bytes[at..at + n].copy_from_slice(&word[..n]);
    format!("bytes {at}..{} = {:02x?}", at + n, &word[..n])
}

impl Tree for Value {
    fn children(&self) -> usize {
        match self {
            Value::Object(o) => o.len(),
            Value::Array(a) => a.len(),
            _ => 0,
        }
    }

    fn child(&mut self, i: usize) -> Option<(String, &mut Value)> {
        match self {
            Value::Object(o) => o.iter_mut().nth(i).map(|(key, child)| (format!(".{key}"), child)),
            Value::Array(a) => a.get_mut(i).map(|child| (format!("[{i}]"), child)),
            _ => None,
        }
    }
}

/// glTF's keys, for keys added where they do not belong.
const GLTF_KEYS: &[&str] = &[
    "count",
    "byteOffset",
    "byteStride",
    "byteLength",
    "componentType",
    "type",
    "bufferView",
    "buffer",
    "uri",
    "indices",
    "mode",
    "material",
    "mesh",
    "children",
    "nodes",
    "scene",
    "scenes",
    "matrix",
    "scale",
    "rotation",
    "translation",
    "sparse",
    "normalized",
    "min",
    "max",
    "attributes",
    "POSITION",
    "NORMAL",
    "TEXCOORD_0",
    "TEXCOORD_1",
    "COLOR_0",
    "JOINTS_0",
    "WEIGHTS_0",
    "targets",
    "skin",
    "camera",
    "extensions",
    "source",
    "sampler",
    "index",
    "texCoord",
    "version",
    "extensionsUsed",
    "extensionsRequired",
    "KHR_lights_punctual",
    "KHR_texture_transform",
    "light",
    "baseColorFactor",
    "baseColorTexture",
    "metallicFactor",
    "roughnessFactor",
    "emissiveFactor",
    "mimeType",
    "wrapS",
    "magFilter",
    "perspective",
    "orthographic",
    "yfov",
    "znear",
    "zfar",
    "aspectRatio",
    "xmag",
    "ymag",
    "spot",
    "innerConeAngle",
    "outerConeAngle",
    "range",
    "intensity",
    "color",
    "offset",
];

/// Integers at the edges of glTF's counts, offsets and indices.
const JSON_INTS: &[i64] = &[
    0,
    1,
    2,
    3,
    4,
    7,
    8,
    12,
    255,
    256,
    65535,
    65536,
    i32::MAX as i64,
    1 << 31,
    u32::MAX as i64,
    1 << 32,
    1 << 53,
    i64::MAX,
    -1,
    -4,
];

/// URIs for buffers and images: missing files, folders, the case itself,
/// and `data:` URIs that are empty, truncated or not base64.
const URIS: &[&str] = &[
    "missing.bin",
    "",
    ".",
    "..",
    "/",
    "fuzz_case.gltf",
    "../hierarchy.bin",
    "hierarchy.bin",
    "%2e%2e/hierarchy.bin",
    "data:application/octet-stream;base64,",
    "data:application/octet-stream;base64,AAAA",
    "data:application/octet-stream;base64,A",
    "data:application/octet-stream;base64,!!!!",
    "data:;base64,AAAAAAAAAAAAAAAAAAAAAAAA",
    "data:text/plain,hello",
    "data:image/png;base64,iVBORw0KGgo=",
    "data:",
    "http://example.com/x.bin",
    "C:\\x.bin",
    "é.bin",
];

/// Raw spellings JSON cannot hold or that serde reads at its limits.
const JSON_RAW: &[&str] = &[
    "1e400",
    "-1e400",
    "NaN",
    "Infinity",
    "-0",
    "18446744073709551616",
    "1.0e-400",
    "9007199254740993",
    "-9223372036854775809",
];

/// A JSON number.
fn json_number(rng: &mut Rng) -> Value {
    match rng.below(4) {
        0 => Value::from(*pick(rng, &[1.5, -0.0, 1e308, -1e308, 1e-308, 5e-324, 0.5, -1.0])),
        _ => Value::from(*pick(rng, JSON_INTS)),
    }
}

/// A JSON value of any type.
fn json_value(rng: &mut Rng, depth: usize) -> Value {
    match rng.below(9) {
        0..=2 => json_number(rng),
        3 => Value::Null,
        4 => Value::Bool(rng.chance(0.5)),
        5 => Value::String(pick(rng, &["", "SCALAR", "VEC3", "MAT4", "BLEND", "é", "\n", "data:"]).to_string()),
        6 if depth < 2 => Value::Array((0..rng.below(5)).map(|_| json_value(rng, depth + 1)).collect()),
        7 if depth < 2 => {
            let mut object = gltf::json::Value::Object(Default::default());
            for _ in 0..rng.below(3) {
                let key = pick(rng, GLTF_KEYS).to_string();
                let value = json_value(rng, depth + 1);
                if let Value::Object(o) = &mut object {
                    o.insert(key, value);
                }
            }
            object
        }
        _ => Value::Array(Vec::new()),
    }
}

/// Replacement values for one glTF field: by what the field holds.
fn field_value(rng: &mut Rng, field: &str, raw: &mut Vec<String>) -> Value {
    let floats = |values: &[f64]| Value::Array(values.iter().map(|&x| Value::from(x)).collect());
    match field {
        "componentType" => Value::from(*pick(rng, &[5120, 5121, 5122, 5123, 5124, 5125, 5126, 5127, 0, 1, 5130])),
        "type" => Value::String(
            pick(
                rng,
                &["SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4", "vec3", "", "perspective", "spot", "point"],
            )
            .to_string(),
        ),
        "uri" => Value::String(pick(rng, URIS).to_string()),
        "mimeType" => {
            Value::String(pick(rng, &["image/png", "image/jpeg", "image/webp", "", "text/plain"]).to_string())
        }
        "normalized" => Value::Bool(rng.chance(0.5)),
        "matrix" => match rng.below(4) {
            0 => floats(&[0.0; 16]),
            1 => floats(&[1e308; 16]),
            2 => floats(&[1.0; 15]),
            _ => {
                let mut m = [0.0; 16];
                for i in [0, 5, 10, 15] {
                    m[i] = 1.0;
                }
                m[3] = 1.0;
                floats(&m)
            }
        },
        "scale" | "translation" => match rng.below(4) {
            0 => floats(&[0.0, 0.0, 0.0]),
            1 => floats(&[1e308, 1e308, 1e308]),
            2 => floats(&[-1.0, 1.0, 1.0]),
            _ => floats(&[1.0, 1.0]),
        },
        "rotation" => match rng.below(3) {
            0 => floats(&[0.0; 4]),
            1 => floats(&[1.0; 4]),
            _ => floats(&[1e308, 0.0, 0.0, 1.0]),
        },
        "children" | "nodes" => {
            let n = *pick(rng, &[1, 2, 10_000]);
            let index = json_number(rng);
            Value::Array(vec![index; n])
        }
        "sparse" => gltf::json::deserialize::from_str(
            r#"{"count": 1, "indices": {"bufferView": 0, "componentType": 5125}, "values": {"bufferView": 0}}"#,
        )
        .unwrap_or(Value::Null),
        "extensionsRequired" | "extensionsUsed" => Value::Array(vec![Value::String(
            pick(
                rng,
                &["KHR_draco_mesh_compression", "EXT_meshopt_compression", "EXT_unknown", "KHR_mesh_quantization", ""],
            )
            .to_string(),
        )]),
        "version" => Value::String(pick(rng, &["1.0", "2.1", "3.0", "", "2"]).to_string()),
        _ if rng.chance(0.15) => {
            raw.push(pick(rng, JSON_RAW).to_string());
            Value::String(format!("@@raw{}@@", raw.len() - 1))
        }
        _ if rng.chance(0.8) => json_number(rng),
        _ => json_value(rng, 1),
    }
}

/// The glTF fields mutated on purpose: each top-level array and a field of
/// its items (a `/` goes one level further).
const FIELDS: &[(&str, &str)] = &[
    ("accessors", "count"),
    ("accessors", "byteOffset"),
    ("accessors", "componentType"),
    ("accessors", "type"),
    ("accessors", "normalized"),
    ("accessors", "bufferView"),
    ("accessors", "sparse"),
    ("accessors", "max"),
    ("accessors", "min"),
    ("bufferViews", "byteStride"),
    ("bufferViews", "byteOffset"),
    ("bufferViews", "byteLength"),
    ("bufferViews", "buffer"),
    ("buffers", "byteLength"),
    ("buffers", "uri"),
    ("meshes", "primitives/mode"),
    ("meshes", "primitives/indices"),
    ("meshes", "primitives/material"),
    ("meshes", "primitives/attributes"),
    ("meshes", "primitives/targets"),
    ("nodes", "children"),
    ("nodes", "mesh"),
    ("nodes", "matrix"),
    ("nodes", "scale"),
    ("nodes", "rotation"),
    ("nodes", "translation"),
    ("nodes", "camera"),
    ("nodes", "skin"),
    ("scenes", "nodes"),
    ("images", "uri"),
    ("images", "bufferView"),
    ("images", "mimeType"),
    ("textures", "source"),
    ("textures", "sampler"),
    ("samplers", "wrapS"),
    ("samplers", "magFilter"),
    ("materials", "pbrMetallicRoughness/baseColorTexture"),
    ("materials", "pbrMetallicRoughness/metallicFactor"),
    ("cameras", "type"),
    ("cameras", "perspective/yfov"),
    ("cameras", "perspective/znear"),
    ("cameras", "perspective/aspectRatio"),
    ("cameras", "orthographic/xmag"),
];

/// One change to a glTF file's JSON, described.
fn mutate_json(rng: &mut Rng, json: &mut Value, raw: &mut Vec<String>) -> String {
    match rng.below(10) {
        0..=4 => {
            let (list, field) = *pick(rng, FIELDS);
            let Some(Value::Array(items)) = json.get_mut(list) else {
                return mutate_any_json(rng, json, raw);
            };
            if items.is_empty() {
                return mutate_any_json(rng, json, raw);
            }
            let n = rng.below(items.len());
            let mut item = &mut items[n];
            let mut path = format!("{list}[{n}]");
            let steps: Vec<&str> = field.split('/').collect();
            let (last, above) = steps.split_last().expect("a field");
            for step in above {
                let len = match item.get(*step) {
                    Some(Value::Array(a)) if !a.is_empty() => Some(a.len()),
                    Some(Value::Object(_)) => None,
                    _ => return mutate_any_json(rng, json, raw),
                };
                let next = item.get_mut(*step).expect("just looked at");
                item = match len {
                    Some(len) => {
                        let i = rng.below(len);
                        path.push_str(&format!(".{step}[{i}]"));
                        &mut next[i]
                    }
                    None => {
                        path.push_str(&format!(".{step}"));
                        next
                    }
                };
            }
            let value = if *last == "attributes" {
                let mut attributes = item.get("attributes").cloned().unwrap_or(Value::Object(Default::default()));
                let name = pick(rng, &["POSITION", "NORMAL", "TEXCOORD_0", "COLOR_0", "TEXCOORD_7", "JOINTS_0"]);
                if let Value::Object(o) = &mut attributes {
                    o.insert(name.to_string(), field_value(rng, "index", raw));
                }
                attributes
            } else {
                field_value(rng, last, raw)
            };
            let text = clip(&value.to_string(), 60);
            if let Value::Object(o) = item {
                o.insert(last.to_string(), value);
            }
            format!("{path}.{last} = {text}")
        }
        5 => {
            let field = *pick(rng, &["scene", "extensionsRequired", "extensionsUsed"]);
            let value = field_value(rng, field, raw);
            let text = clip(&value.to_string(), 60);
            if let Value::Object(o) = json {
                o.insert(field.to_string(), value);
            }
            format!("{field} = {text}")
        }
        6 => {
            let value = field_value(rng, "version", raw);
            let text = value.to_string();
            if let Some(Value::Object(asset)) = json.get_mut("asset") {
                asset.insert("version".to_string(), value);
            }
            format!("asset.version = {text}")
        }
        _ => mutate_any_json(rng, json, raw),
    }
}

/// A change anywhere in the JSON: a value of another type, a key removed
/// or added, an array cut, emptied or grown to thousands.
fn mutate_any_json(rng: &mut Rng, json: &mut Value, raw: &mut Vec<String>) -> String {
    let described = match rng.below(4) {
        0 => {
            let value = if rng.chance(0.5) { json_value(rng, 0) } else { field_value(rng, "", raw) };
            let text = clip(&value.to_string(), 60);
            replace(rng, json, |_| true, |v| *v = value).map(|p| format!("{p} = {text}"))
        }
        1 => {
            let n = rng.bits() as usize;
            replace(
                rng,
                json,
                |v| matches!(v, Value::Object(o) if !o.is_empty()),
                |v| {
                    if let Value::Object(o) = v {
                        let key = o.keys().nth(n % o.len()).cloned().unwrap_or_default();
                        o.remove(&key);
                    }
                },
            )
            .map(|p| format!("{p}: removed a key"))
        }
        2 => {
            let key = pick(rng, GLTF_KEYS).to_string();
            let value = json_value(rng, 0);
            let text = format!("{key} = {}", clip(&value.to_string(), 60));
            replace(
                rng,
                json,
                |v| matches!(v, Value::Object(_)),
                |v| {
                    if let Value::Object(o) = v {
                        o.insert(key, value);
                    }
                },
            )
            .map(|p| format!("{p}: added {text}"))
        }
        _ => {
            let choice = rng.below(3);
            let n = *pick(rng, &[0, 1, 2, 1000, 10_000]);
            replace(
                rng,
                json,
                |v| matches!(v, Value::Array(a) if !a.is_empty()),
                |v| {
                    if let Value::Array(a) = v {
                        match choice {
                            0 => a.truncate(n.min(a.len() - 1)),
                            1 => a.clear(),
                            _ => {
                                // Copies of the first item, up to a megabyte of them
                                let first = a[0].clone();
                                let most = (1 << 20) / first.to_string().len().max(1);
                                a.resize(n.min(most).max(a.len()), first);
                            }
                        }
                    }
                },
            )
            .map(|p| format!("{p} {}", ["cut", "emptied", "grown"][choice]))
        }
    };
    described.unwrap_or_else(|| "(no place for a mutation)".to_string())
}

/// The JSON's text with the raw spellings put in for their placeholders.
fn write_json(json: &Value, raw: &[String]) -> Vec<u8> {
    let mut text = gltf::json::serialize::to_string(json).unwrap_or_default();
    for (i, spelling) in raw.iter().enumerate() {
        text = text.replace(&format!("\"@@raw{i}@@\""), spelling);
    }
    text.into_bytes()
}

/// The little-endian u32 at `at`, if there is one.
fn u32_at(bytes: &[u8], at: usize) -> Option<u32> {
    bytes.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Mutates a GLB file: its JSON chunk by structure (the file rebuilt with
/// lengths that agree), its header and chunk headers, or its binary chunk.
fn mutate_glb(rng: &mut Rng, bytes: &[u8], changes: &mut Vec<String>) -> Vec<u8> {
    let json_len = u32_at(bytes, 12).map_or(0, |n| n as usize);
    let json = bytes.get(20..20 + json_len).and_then(|j| gltf::json::deserialize::from_slice::<Value>(j).ok());
    let bin_start = 20 + json_len;
    let bin = bytes.get(bin_start + 8..).unwrap_or_default().to_vec();
    match (rng.below(4), json) {
        (0 | 1, Some(mut json)) => {
            let mut raw = Vec::new();
            for _ in 0..1 + rng.below(3) {
                changes.push(mutate_json(rng, &mut json, &mut raw));
            }
            glb(&write_json(&json, &raw), bytes.get(bin_start + 8..).map(|_| &bin[..]))
        }
        (2, _) => {
            // A header field: the version, a length or a chunk type
            let mut out = bytes.to_vec();
            let (at, what) = *pick(
                rng,
                &[
                    (4, "version"),
                    (8, "length"),
                    (12, "JSON length"),
                    (16, "JSON type"),
                    (bin_start, "BIN length"),
                    (bin_start + 4, "BIN type"),
                ],
            );
            let len = u32::try_from(bytes.len()).unwrap_or(u32::MAX);
            let value =
                *pick(rng, &[0, 1, 3, 7, u32::MAX, 0x7fff_ffff, 0x8000_0000, len - 1, len + 1, len + 4, 0x4e4f_534a]);
            if let Some(field) = out.get_mut(at..at + 4) {
                field.copy_from_slice(&value.to_le_bytes());
            }
            changes.push(format!("GLB {what} = {value:#x}"));
            out
        }
        _ => {
            let mut out = bytes.to_vec();
            let mut chunk = out.split_off(bytes.len().min(bin_start + 8));
            changes.push(format!("BIN chunk: {}", mutate_words(rng, &mut chunk)));
            out.extend_from_slice(&chunk);
            out
        }
    }
}

/// A GLB file of `json` and, if there is one, the binary chunk `bin`.
fn glb(json: &[u8], bin: Option<&[u8]>) -> Vec<u8> {
    let mut json = json.to_vec();
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let len = |n: usize| u32::try_from(n).unwrap_or(u32::MAX).to_le_bytes();
    let total = 12 + 8 + json.len() + bin.map_or(0, |b| 8 + b.len());
    let mut out = b"glTF".to_vec();
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&len(total));
    out.extend_from_slice(&len(json.len()));
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if let Some(bin) = bin {
        out.extend_from_slice(&len(bin.len()));
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
    }
    out
}
