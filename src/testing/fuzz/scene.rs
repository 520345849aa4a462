//! Scene-file cases: the shipped scenes (`scenes/**/*.toml`) and a few
//! small seeds, mutated through their `toml` value tree, then now and then
//! byte by byte.
//!
//! The mutations: a value replaced by one of another type; a number made
//! huge, tiny, negative, zero, NaN or infinite, written in every TOML
//! spelling (`nan`, `+nan`, `-nan`, `inf`, `+inf`, `-inf`, overflowing
//! integers, datetimes) or as a string; keys added (from the key and type
//! tables of `scenes/README.md`, and odd ones) and removed; arrays cut,
//! emptied or grown to thousands; an object's `type` changed under its keys;
//! CSG trees nested hundreds or thousands deep, in tables and inline;
//! thousands of objects, lights or materials; long, unicode and multi-line
//! strings; transform lists with singular, non-affine and overflowing steps;
//! empty tables; values copied to other keys; material references to
//! nothing. Raw spellings that a value tree cannot hold go in as
//! placeholder strings replaced after the tree is written out.

use std::path::{Path, PathBuf};

use toml::{Table, Value};

use super::{clip, mutate_bytes, pick, replace, Case, Target, Tree};
use crate::testing::Rng;

/// The name a scene case is written under, beside its seed.
pub const CASE_FILE: &str = "fuzz_case.toml";

/// Small seeds, written into `scenes/` so that their relative file names
/// resolve: each exercises a part of the format the generator then mutates.
const SEEDS: &[(&str, &str)] = &[
    (
        "minimal",
        r#"[camera]
position = [0, 1, -5]
look_at = [0, 0, 0]
fov = 45
width = 32
height = 24

[render]
max_depth = 4
background = [0.1, 0.1, 0.1]

[[light]]
position = [2, 4, -3]
color = [1, 1, 1]

[material.red]
color = [1, 0, 0]

[[object]]
type = "sphere"
material = "red"
"#,
    ),
    (
        "csg",
        r#"[camera]
position = [0, 2, -6]
look_at = [0, 0, 0]
fov = 40

[[light]]
type = "spot"
position = [3, 5, -3]
point_at = [0, 0, 0]
radius = 20
falloff = 30

[[object]]
type = "difference"
material = { color = [0.8, 0.2, 0.2], reflection = 0.2 }
transform = [{ rotate_y = 30 }, { scale = [1, 0.5, 1] }]

[[object.children]]
type = "intersection"

[[object.children.children]]
type = "box"

[[object.children.children]]
type = "sphere"
radius = 1.3

[[object.children]]
type = "cylinder"
base = [0, -2, 0]
cap = [0, 2, 0]
radius = 0.5
"#,
    ),
    (
        "meshes",
        r#"[camera]
position = [0, 2, -6]
look_at = [0, 0, 0]
fov = 40

[[light]]
type = "area"
position = [0, 5, 0]
axis1 = [1, 0, 0]
axis2 = [0, 0, 1]
samples = [2, 2]

[[light]]
type = "sphere"
position = [-3, 3, -3]
radius = 0.5

[[object]]
type = "mesh"
file = "meshes/pyramid.obj"
transform = [{ matrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]] }]

[[object]]
type = "mesh"
generate = "sphere"
triangles = 200
bump = 0.1
material = { color = { pattern = "checker", colors = [[1, 1, 1], { pattern = "noise", seed = 3 }] } }

[[object]]
type = "mesh"
file = "meshes/crate.gltf"
"#,
    ),
    (
        "shapes",
        r#"[camera]
position = [0, 2, -6]
look_at = [0, 0, 0]
fov = 40
projection = "fisheye"
fisheye_angle = 180

[render]
environment = "environments/sky.hdr"

[[light]]
direction = [0, -1, 1]

[material.tex]
color = { image = "images/grid.png", map = "planar", wrap = "mirror", filter = "nearest" }

[[object]]
type = "polygon"
vertices = [[-1, 0, -1], [1, 0, -1], [1, 0, 1], [0, 0, 0], [-1, 0, 1]]
holes = [[[-0.5, 0, -0.5], [-0.2, 0, -0.5], [-0.2, 0, -0.2]]]
material = "tex"

[[object]]
type = "prism"
points = [[0, 0], [1, 0], [1, 1], [0, 0]]
height1 = 0
height2 = 1

[[object]]
type = "lathe"
spline = "cubic"
points = [[0, 0], [1, 0], [1, 1], [0.5, 2], [0, 2]]

[[object]]
type = "sor"
points = [[0, 0], [1, 0], [0.5, 1], [0.8, 2], [0, 3]]

[[object]]
type = "quadric"
coefficients = [1, 1, 1, 0, 0, 0, 0, 0, 0, -1]
clip_min = [-1, -1, -1]
clip_max = [1, 1, 1]

[[object]]
type = "bicubic_patch"
file = "meshes/teapot.patches"
"#,
    ),
];

/// Integers from the edges: zero, one, the limits of 8, 16, 32 and 64 bits.
const INTS: &[i64] = &[
    0,
    1,
    -1,
    2,
    3,
    4,
    5,
    6,
    15,
    16,
    17,
    64,
    65,
    255,
    256,
    4096,
    4097,
    16384,
    16385,
    65536,
    65537,
    100_000,
    -4096,
    i32::MAX as i64,
    i32::MIN as i64,
    u32::MAX as i64,
    1 << 32,
    1 << 53,
    i64::MAX,
    i64::MIN,
];

/// Floats from the edges: signed zeros, subnormals, f32's and f64's limits,
/// the ends of angle ranges, NaN and the infinities.
const FLOATS: &[f64] = &[
    0.0,
    -0.0,
    0.1,
    0.25,
    0.5,
    -0.5,
    1.5,
    1e-300,
    -1e-300,
    5e-324,
    1e-9,
    1e-8,
    2e-8,
    1e-45,
    1e-46,
    f64::MIN_POSITIVE,
    f64::EPSILON,
    89.999,
    90.0,
    179.999,
    180.0,
    360.0,
    1e8,
    3.4e38,
    3.5e38,
    1e39,
    1e300,
    -1e300,
    f64::MAX,
    f64::MIN,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// Number spellings written raw into the text: every TOML spelling of NaN
/// and infinity, overflowing and odd integers, near-misses of the grammar,
/// and datetimes where numbers belong.
const RAW_NUMBERS: &[&str] = &[
    "nan",
    "+nan",
    "-nan",
    "inf",
    "+inf",
    "-inf",
    "1e309",
    "-1e309",
    "1e-400",
    "0x7fffffffffffffff",
    "0xffffffffffffffff",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775808",
    "-9223372036854775809",
    "0o777",
    "0b101",
    "1_000_000",
    "-0",
    "+0.0",
    "-0.0",
    "00",
    "1__0",
    "1e",
    ".5",
    "5.",
    "NaN",
    "Infinity",
    "-Infinity",
    "nan.0",
    "inf1",
    "0e0",
    "1E+2",
    "1979-05-27T07:32:00Z",
    "07:32:00",
    "1979-05-27",
    "1979-05-27 07:32:00.999999",
];

/// Numbers written as strings.
const NUMBER_STRINGS: &[&str] = &[
    "nan",
    "NaN",
    "+nan",
    "-nan",
    "inf",
    "+inf",
    "-inf",
    "Infinity",
    "-Infinity",
    "1e999",
    "0x10",
    "",
    " 1",
    "1,5",
    "1",
];

/// File names for `file`, `image` and `environment`: the workspace's real
/// files, missing ones, folders, the case itself and odd names.
const FILE_NAMES: &[&str] = &[
    "meshes/pyramid.obj",
    "meshes/pyramid.mtl",
    "meshes/crate.gltf",
    "meshes/crate.png",
    "meshes/teapot.patches",
    "images/grid.png",
    "images/tiles.jpg",
    "environments/sky.hdr",
    "../meshes/cube.obj",
    "../meshes/hierarchy.glb",
    "../meshes/cube_le.ply",
    "../meshes/quad.png",
    "missing.obj",
    "missing.png",
    "missing.hdr",
    ".",
    "",
    "meshes",
    "meshes/",
    "/",
    "README.md",
    CASE_FILE,
    "x.OBJ",
    "a.ply",
    "a.glb",
    "a.gltf",
    "images/grid.png/x",
    "\0.obj",
    "é.obj",
    "C:\\a.obj",
];

/// Strings that loaders echo in messages: empty, control characters,
/// newlines, right-to-left marks, non-Latin text.
const ODD_STRINGS: &[&str] = &[
    "",
    " ",
    "\n",
    "a\nb",
    "\r\n",
    "\t",
    "\0",
    "\u{202e}evil",
    "é",
    "日本語",
    "🦀",
    "\\",
    "\"",
    "'",
    "{}",
    "%s%n",
    "\u{feff}",
    "line one\nline two",
    "CAPS",
    "sphere ",
    " sphere",
    "Sphere",
];

/// Keys no table takes, some looking like real ones.
const ODD_KEYS: &[&str] =
    &["", " ", "é", "🦀", "a.b", "type ", "TYPE", "\n", "__proto__", "0", "-1", "colour", "centre", "radius\0"];

/// The CSG operations.
const CSG_OPS: &[&str] = &["union", "intersection", "difference", "merge"];

/// A generator of scene-file cases.
#[derive(Debug)]
pub struct SceneFuzzer {
    seeds: Vec<Seed>,
    /// The keys of the README's tables.
    keys: Vec<String>,
    /// The types of the README's type tables.
    types: Vec<String>,
    /// The quoted string values in the README's tables.
    words: Vec<String>,
}

/// One starting point.
#[derive(Debug)]
struct Seed {
    /// Its file, or the name of a built-in seed.
    name: String,
    /// Its folder in the workspace.
    dir: PathBuf,
    /// Its text.
    text: String,
    /// Its value tree, if the text parses.
    table: Option<Table>,
}

impl SceneFuzzer {
    /// Seeds from the `scenes/` folder of the repository at `repo` and the
    /// built-in ones, and the vocabulary of `scenes/README.md`.
    pub fn new(repo: &Path) -> std::io::Result<SceneFuzzer> {
        let mut files = Vec::new();
        scene_files(&repo.join("scenes"), &mut files)?;
        files.sort();
        let mut seeds = Vec::new();
        for file in files {
            let text = std::fs::read_to_string(&file)?;
            let relative = file.strip_prefix(repo).unwrap_or(&file).to_path_buf();
            let dir = relative.parent().map(Path::to_path_buf).unwrap_or_default();
            seeds.push(Seed { name: relative.display().to_string(), dir, table: toml::from_str(&text).ok(), text });
        }
        for (name, text) in SEEDS {
            seeds.push(Seed {
                name: format!("seed {name}"),
                dir: PathBuf::from("scenes"),
                table: toml::from_str(text).ok(),
                text: text.to_string(),
            });
        }
        let readme = std::fs::read_to_string(repo.join("scenes/README.md"))?;
        let (keys, types, words) = vocabulary(&readme);
        Ok(SceneFuzzer { seeds, keys, types, words })
    }

    /// How many seeds there are.
    pub fn seed_count(&self) -> usize {
        self.seeds.len()
    }

    /// A case drawn from `rng`, named `name` in its label. Generated meshes
    /// are capped in size; with `tame`, so is what would make rendering
    /// legitimately slow (lights, objects, area-light samples), for the
    /// runs through the binary.
    pub fn case(&self, rng: &mut Rng, name: &str, tame: bool) -> Case {
        let seed = pick(rng, &self.seeds);
        let mut changes = Vec::new();
        let mut bytes = match &seed.table {
            Some(table) => {
                let mut root = Value::Table(table.clone());
                let mut edit = Edit { raw: Vec::new(), suffix: String::new() };
                let count = if rng.chance(0.5) { 1 } else { 2 + rng.below(3) };
                for _ in 0..count {
                    changes.push(self.mutate(rng, &mut root, &mut edit));
                }
                tame_value(&mut root, "", tame);
                match toml::to_string(&root) {
                    Ok(text) => edit.finish(text),
                    Err(e) => {
                        changes.push(format!("(not written out: {e})"));
                        seed.text.clone()
                    }
                }
            }
            None => seed.text.clone(),
        }
        .into_bytes();
        if rng.chance(0.2) {
            changes.push(mutate_bytes(rng, &mut bytes));
        }
        Case {
            target: Target::Scene,
            label: format!("{name}: {}: {}", seed.name, changes.join("; ")),
            dir: seed.dir.clone(),
            files: vec![(CASE_FILE.to_string(), bytes)],
        }
    }

    /// One mutation of `root`, described.
    fn mutate(&self, rng: &mut Rng, root: &mut Value, edit: &mut Edit) -> String {
        match rng.below(30) {
            0..=3 => {
                let value = self.value(rng, edit, 0);
                let text = describe(&value);
                replace(rng, root, any, |v| *v = value).map(|p| format!("{p} = {text}"))
            }
            4..=7 => {
                let value = special_number(rng, edit);
                let text = describe(&value);
                replace(rng, root, is_number, |v| *v = value).map(|p| format!("{p} = {text}"))
            }
            8 => {
                let s = pick(rng, NUMBER_STRINGS).to_string();
                replace(rng, root, is_number, |v| *v = Value::String(s.clone())).map(|p| format!("{p} = {s:?}"))
            }
            9..=11 => {
                let key = self.key(rng);
                let value = self.value(rng, edit, 0);
                let text = format!("{} = {}", clip(&key, 20), describe(&value));
                let at_root = rng.chance(0.1);
                if at_root {
                    if let Value::Table(t) = root {
                        t.insert(key, value);
                    }
                    Some(format!("added {text}"))
                } else {
                    replace(rng, root, is_table, |v| {
                        if let Value::Table(t) = v {
                            t.insert(key.clone(), value.clone());
                        }
                    })
                    .map(|p| format!("{p}: added {text}"))
                }
            }
            12 | 13 => {
                let n = rng.bits() as usize;
                if let (true, Value::Table(t)) = (rng.chance(0.1), &mut *root) {
                    let key = t.keys().nth(n % t.len().max(1)).cloned().unwrap_or_default();
                    t.remove(&key);
                    return format!("removed {key}");
                }
                replace(
                    rng,
                    root,
                    |v| matches!(v, Value::Table(t) if !t.is_empty()),
                    |v| {
                        if let Value::Table(t) = v {
                            let key = t.keys().nth(n % t.len()).cloned().unwrap_or_default();
                            t.remove(&key);
                        }
                    },
                )
                .map(|p| format!("{p}: removed a key"))
            }
            14 | 15 => self.resize_array(rng, root, edit),
            16 | 17 => {
                let ty =
                    if rng.chance(0.8) { pick(rng, &self.types).clone() } else { pick(rng, ODD_STRINGS).to_string() };
                replace(rng, root, is_object, |v| {
                    if let Value::Table(t) = v {
                        t.insert("type".to_string(), Value::String(ty.clone()));
                    }
                })
                .map(|p| format!("{p}.type = {:?}", clip(&ty, 20)))
            }
            18 => Some(deep_tree(rng, root)),
            19 => Some(self.many(rng, root)),
            20 | 21 => {
                let s = odd_string(rng, &self.words);
                let text = clip(&s, 20);
                replace(rng, root, |v| matches!(v, Value::String(_)), |v| *v = Value::String(s.clone()))
                    .map(|p| format!("{p} = {text:?}"))
            }
            22 | 23 => {
                let steps = transform_steps(rng, edit);
                let text = describe(&steps);
                replace(rng, root, is_object, |v| {
                    if let Value::Table(t) = v {
                        t.insert("transform".to_string(), steps.clone());
                    }
                })
                .map(|p| format!("{p}.transform = {text}"))
            }
            24 => match rng.below(3) {
                0 => {
                    let key = pick(rng, &["camera", "render", "material", "light", "object"]).to_string();
                    if let Value::Table(t) = root {
                        t.insert(key.clone(), Value::Table(Table::new()));
                    }
                    Some(format!("{key} = {{}}"))
                }
                1 => {
                    *root = Value::Table(Table::new());
                    Some("the whole scene emptied".to_string())
                }
                _ => replace(rng, root, is_table, |v| *v = Value::Table(Table::new())).map(|p| format!("{p} = {{}}")),
            },
            25 => {
                // A value copied to another place
                let mut copied = None;
                let from = replace(rng, root, any, |v| copied = Some(v.clone()));
                match copied {
                    Some(value) => {
                        let text = describe(&value);
                        replace(rng, root, any, |v| *v = value.clone())
                            .map(|p| format!("{p} = {text} (from {})", from.unwrap_or_default()))
                    }
                    None => None,
                }
            }
            26 => {
                let material = match rng.below(4) {
                    0 => Value::String(pick(rng, &["glas", "", "RED", "default", "é"]).to_string()),
                    1 => Value::Table(self.table(rng, edit, 1)),
                    2 => Value::Integer(0),
                    _ => Value::Table(Table::new()),
                };
                let text = describe(&material);
                replace(rng, root, is_object, |v| {
                    if let Value::Table(t) = v {
                        t.insert("material".to_string(), material.clone());
                    }
                })
                .map(|p| format!("{p}.material = {text}"))
            }
            27 => Some(inline_nesting(rng, edit)),
            _ => {
                let name = pick(rng, FILE_NAMES).to_string();
                let key = pick(rng, &["file", "image", "environment"]).to_string();
                replace(rng, root, is_table, |v| {
                    if let Value::Table(t) = v {
                        t.insert(key.clone(), Value::String(name.clone()));
                    }
                })
                .map(|p| format!("{p}.{key} = {name:?}"))
            }
        }
        .unwrap_or_else(|| "(no place for a mutation)".to_string())
    }

    /// An array cut, emptied, reversed or grown.
    fn resize_array(&self, rng: &mut Rng, root: &mut Value, edit: &mut Edit) -> Option<String> {
        let choice = rng.below(5);
        let n = *pick(rng, &[0, 1, 2, 3, 4, 5, 15, 16, 17, 100, 1000, 4096]);
        let extra = self.value(rng, edit, 1);
        replace(
            rng,
            root,
            |v| matches!(v, Value::Array(_)),
            |v| {
                let Value::Array(a) = v else { return };
                match choice {
                    0 => a.truncate(n.min(a.len().saturating_sub(1))),
                    1 => a.clear(),
                    2 => a.reverse(),
                    3 => a.push(extra.clone()),
                    _ => {
                        if a.is_empty() {
                            a.push(extra.clone());
                        }
                        let missing = n.saturating_sub(a.len());
                        grow(a, missing);
                    }
                }
            },
        )
        .map(|p| match choice {
            0 => format!("{p} cut to {n}"),
            1 => format!("{p} emptied"),
            2 => format!("{p} reversed"),
            3 => format!("{p}: appended {}", describe(&extra)),
            _ => format!("{p} grown to at most {n}"),
        })
    }

    /// Thousands of objects, lights or materials, or a transform list of
    /// thousands of steps.
    fn many(&self, rng: &mut Rng, root: &mut Value) -> String {
        let Value::Table(t) = root else { return String::new() };
        let n = *pick(rng, &[1000, 2000, 5000]);
        match rng.below(4) {
            0 | 1 => {
                let objects = array_at(t, "object", || Value::Table(sphere(0.0)));
                let added = grow(objects, n);
                format!("objects grown by {added}")
            }
            2 => {
                let lights = array_at(t, "light", || {
                    let mut l = Table::new();
                    l.insert("position".to_string(), numbers(&[0.0, 5.0, 0.0]));
                    Value::Table(l)
                });
                let added = grow(lights, n / 10);
                format!("lights grown by {added}")
            }
            _ => {
                let mut materials = Table::new();
                for i in 0..n {
                    let mut m = Table::new();
                    m.insert(
                        "color".to_string(),
                        numbers(&[f64::from(u32::try_from(i % 7).unwrap_or(0)) / 7.0, 0.5, 0.5]),
                    );
                    materials.insert(format!("m{i}"), Value::Table(m));
                }
                t.insert("material".to_string(), Value::Table(materials));
                if let Some(Value::Array(objects)) = t.get_mut("object") {
                    for (i, o) in objects.iter_mut().enumerate() {
                        if let Value::Table(o) = o {
                            o.insert("material".to_string(), Value::String(format!("m{}", i * 7919 % n)));
                        }
                    }
                }
                format!("{n} materials")
            }
        }
    }

    /// A key from the README, one of its words, or an odd one.
    fn key(&self, rng: &mut Rng) -> String {
        match rng.below(10) {
            0..=6 => pick(rng, &self.keys).clone(),
            7 => pick(rng, &self.words).clone(),
            8 => pick(rng, &self.types).clone(),
            _ => pick(rng, ODD_KEYS).to_string(),
        }
    }

    /// A random value of any type, nested at most three levels below `depth`.
    fn value(&self, rng: &mut Rng, edit: &mut Edit, depth: usize) -> Value {
        let nest = depth < 3;
        match rng.below(12) {
            0 => Value::Integer(*pick(rng, INTS)),
            1 => Value::Float(*pick(rng, FLOATS)),
            2 => Value::Boolean(rng.chance(0.5)),
            3 => Value::String(odd_string(rng, &self.words)),
            4 => Value::String(pick(rng, &self.types).clone()),
            5 => numbers(&[small(rng), small(rng), small(rng)]),
            6 if nest => {
                let n = rng.below(6);
                Value::Array((0..n).map(|_| self.value(rng, edit, depth + 1)).collect())
            }
            7 if nest => Value::Table(self.table(rng, edit, depth + 1)),
            8 => Value::Datetime("1979-05-27T07:32:00Z".parse().expect("a datetime")),
            9 => special_number(rng, edit),
            10 => {
                // A list of points, of two or three numbers
                let (n, k) = (rng.below(20), 2 + rng.below(2));
                Value::Array((0..n).map(|_| numbers(&(0..k).map(|_| small(rng)).collect::<Vec<_>>())).collect())
            }
            _ => Value::Array(Vec::new()),
        }
    }

    /// A table of zero to three keys from the README with random values.
    fn table(&self, rng: &mut Rng, edit: &mut Edit, depth: usize) -> Table {
        let mut t = Table::new();
        for _ in 0..rng.below(4) {
            let key = self.key(rng);
            let value = self.value(rng, edit, depth);
            t.insert(key, value);
        }
        t
    }
}

/// The raw text a mutation wants in the file: placeholders and a suffix.
struct Edit {
    /// The raw spelling each placeholder `@@raw<i>@@` stands for.
    raw: Vec<String>,
    /// Text appended after the tree.
    suffix: String,
}

impl Edit {
    /// A placeholder value for `text`, spelled raw in the file.
    fn raw(&mut self, text: &str) -> Value {
        self.raw.push(text.to_string());
        Value::String(format!("@@raw{}@@", self.raw.len() - 1))
    }

    /// The written tree `text` with the placeholders spelled out and the
    /// suffix appended.
    fn finish(self, mut text: String) -> String {
        for (i, raw) in self.raw.iter().enumerate() {
            for quote in ['"', '\''] {
                text = text.replace(&format!("{quote}@@raw{i}@@{quote}"), raw);
            }
        }
        text + &self.suffix
    }
}

fn any(_: &Value) -> bool {
    true
}

impl Tree for Value {
    fn children(&self) -> usize {
        match self {
            Value::Table(t) => t.len(),
            Value::Array(a) => a.len(),
            _ => 0,
        }
    }

    fn child(&mut self, i: usize) -> Option<(String, &mut Value)> {
        match self {
            Value::Table(t) => t.iter_mut().nth(i).map(|(key, child)| (format!(".{}", clip(key, 20)), child)),
            Value::Array(a) => a.get_mut(i).map(|child| (format!("[{i}]"), child)),
            _ => None,
        }
    }
}

fn is_number(v: &Value) -> bool {
    matches!(v, Value::Integer(_) | Value::Float(_))
}

fn is_table(v: &Value) -> bool {
    matches!(v, Value::Table(_))
}

/// A table with a `type`: an object or a light.
fn is_object(v: &Value) -> bool {
    matches!(v, Value::Table(t) if t.contains_key("type"))
}

/// A short description of a value, for labels: its first few items, not
/// the whole of a tree that may hold thousands.
fn describe(v: &Value) -> String {
    let mut out = String::new();
    sketch(v, &mut out, 60);
    out
}

/// Writes the start of `v` into `out` until it holds `budget` characters.
fn sketch(v: &Value, out: &mut String, budget: usize) {
    let items = |out: &mut String, open, close, items: &mut dyn Iterator<Item = (Option<&str>, &Value)>| {
        out.push_str(open);
        for (n, (key, item)) in items.enumerate() {
            if out.len() >= budget {
                out.push_str("...");
                break;
            }
            if n > 0 {
                out.push_str(", ");
            }
            if let Some(key) = key {
                out.push_str(&clip(key, 20));
                out.push_str(" = ");
            }
            sketch(item, out, budget);
        }
        out.push_str(close);
    };
    match v {
        Value::Array(a) => items(out, "[", "]", &mut a.iter().map(|x| (None, x))),
        Value::Table(t) => items(out, "{ ", " }", &mut t.iter().map(|(k, x)| (Some(k.as_str()), x))),
        Value::String(s) => out.push_str(&format!("\"{}\"", clip(s, 20))),
        other => out.push_str(&other.to_string()),
    }
}

/// An array of floats.
fn numbers(values: &[f64]) -> Value {
    Value::Array(values.iter().map(|&x| Value::Float(x)).collect())
}

/// A small plausible coordinate: -3 to 3 in steps of 0.25.
fn small(rng: &mut Rng) -> f64 {
    f64::from(i32::try_from(rng.below(25)).unwrap_or(0) - 12) * 0.25
}

/// An extreme number: an integer, a float, or a raw spelling.
fn special_number(rng: &mut Rng, edit: &mut Edit) -> Value {
    match rng.below(3) {
        0 => Value::Integer(*pick(rng, INTS)),
        1 => Value::Float(*pick(rng, FLOATS)),
        _ => {
            let spelling = *pick(rng, RAW_NUMBERS);
            edit.raw(spelling)
        }
    }
}

/// An odd string, a long one, or one of the README's words.
fn odd_string(rng: &mut Rng, words: &[String]) -> String {
    match rng.below(6) {
        0 => "x".repeat(*pick(rng, &[256, 4096, 1 << 16])),
        1 => "é🦀\u{301}".repeat(*pick(rng, &[100, 10000])),
        2 | 3 => pick(rng, words).clone(),
        4 => pick(rng, FILE_NAMES).to_string(),
        _ => pick(rng, ODD_STRINGS).to_string(),
    }
}

/// How much text `v` takes to write, roughly, in units of a short value:
/// one per value, more for values nested deep (a table in an array of
/// tables is written under a header spelling its whole path), and one per
/// 16 bytes of strings; counted up to `cap`.
fn weight(v: &Value, cap: usize) -> usize {
    let mut total = 0;
    let mut stack = vec![(v, 0)];
    while let Some((v, depth)) = stack.pop() {
        total += 1 + depth / 8;
        match v {
            Value::String(s) => total += s.len() / 16,
            Value::Array(a) => stack.extend(a.iter().map(|x| (x, depth + 1))),
            Value::Table(t) => stack.extend(t.values().map(|x| (x, depth + 1))),
            _ => {}
        }
        if total >= cap {
            break;
        }
    }
    total
}

/// Appends up to `n` copies of the items of `items` in turn, skipping any
/// that would take the copies past a weight of 100,000 (so a deep tree or
/// a long string is not copied thousands of times). Returns how many.
fn grow(items: &mut Vec<Value>, n: usize) -> usize {
    const BUDGET: usize = 100_000;
    let weights: Vec<usize> = items.iter().map(|v| weight(v, BUDGET)).collect();
    let originals = items.len();
    let (mut added, mut spent) = (0, 0);
    for i in 0..n * 2 {
        let j = i % originals;
        if added == n || spent >= BUDGET {
            break;
        }
        if spent + weights[j] <= BUDGET {
            items.push(items[j].clone());
            spent += weights[j];
            added += 1;
        }
    }
    added
}

/// The sphere `{ type = "sphere", center = [x, 0, 0] }`.
fn sphere(x: f64) -> Table {
    let mut t = Table::new();
    t.insert("type".to_string(), Value::String("sphere".to_string()));
    t.insert("center".to_string(), numbers(&[x, 0.0, 0.0]));
    t
}

/// The array at `key` of `t`, made an array holding `first()` when it is
/// missing, empty or not an array.
fn array_at<'a>(t: &'a mut Table, key: &str, first: impl Fn() -> Value) -> &'a mut Vec<Value> {
    let ok = matches!(t.get(key), Some(Value::Array(a)) if !a.is_empty());
    if !ok {
        t.insert(key.to_string(), Value::Array(vec![first()]));
    }
    match t.get_mut(key) {
        Some(Value::Array(a)) => a,
        _ => unreachable!("just inserted"),
    }
}

/// Appends a CSG tree nested `depth` levels deep to the scene's objects:
/// at each level an operation over the level below and a sphere, the
/// nesting in the first child (which the GPU's stack allows at any depth)
/// or in random positions; or one node with thousands of children.
fn deep_tree(rng: &mut Rng, root: &mut Value) -> String {
    let Value::Table(t) = root else { return String::new() };
    // The TOML parser refuses nesting beyond about 80 levels; deeper trees
    // only take text that grows as the square of the depth (each level's
    // `[[object.children...]]` header spells the path to it)
    let depth = *pick(rng, &[2, 3, 5, 6, 7, 17, 40, 64, 200]);
    let first_only = rng.chance(0.5);
    // Intersections of spheres keep one interval at any depth: trees the
    // GPU's limits let through
    let ops: &[&str] = if rng.chance(0.5) { &["intersection"] } else { CSG_OPS };
    let wide = rng.chance(0.15);
    let mut node = if rng.chance(0.8) { sphere(0.0) } else { Table::new() };
    if wide {
        let mut children = Vec::new();
        for i in 0..depth {
            children.push(Value::Table(sphere(f64::from(u32::try_from(i).unwrap_or(0)) * 0.01)));
        }
        node.insert("type".to_string(), Value::String(pick(rng, CSG_OPS).to_string()));
        node.insert("children".to_string(), Value::Array(children));
    } else {
        for level in 0..depth {
            let sibling = Value::Table(sphere(0.5));
            let nested = Value::Table(node);
            let children = if first_only || rng.chance(0.5) { vec![nested, sibling] } else { vec![sibling, nested] };
            node = Table::new();
            node.insert("type".to_string(), Value::String(pick(rng, ops).to_string()));
            node.insert("children".to_string(), Value::Array(children));
            if level % 7 == 3 {
                node.insert("transform".to_string(), Value::Array(vec![one_key("rotate_y", Value::Float(1.0))]));
            }
        }
    }
    array_at(t, "object", || Value::Table(sphere(0.0))).push(Value::Table(node));
    let shape = if wide {
        "wide"
    } else if first_only {
        "nested in first children"
    } else {
        "nested anywhere"
    };
    format!("a CSG tree {depth} deep ({shape})")
}

/// Deep nesting the value tree cannot spell: inline CSG tables, arrays in
/// arrays, tables in tables, appended as raw text.
fn inline_nesting(rng: &mut Rng, edit: &mut Edit) -> String {
    let depth = *pick(rng, &[10, 100, 1000, 10000]);
    let text = match rng.below(3) {
        0 => {
            let open = "{ type = \"merge\", children = [{ type = \"sphere\" }, ".repeat(depth);
            format!("\n[[object]]\ntype = \"union\"\nchildren = [{open}{{ type = \"box\" }}{}]\n", "] }".repeat(depth))
        }
        1 => format!("\n[[object]]\ntype = \"sphere\"\ncenter = {}{}\n", "[".repeat(depth), "]".repeat(depth)),
        _ => format!("\n[[object]]\ntype = \"sphere\"\nmaterial = {}1{}\n", "{ a = ".repeat(depth), " }".repeat(depth)),
    };
    edit.suffix.push_str(&text);
    format!("inline nesting {depth} deep")
}

/// The table `{ key = value }`.
fn one_key(key: &str, value: Value) -> Value {
    let mut t = Table::new();
    t.insert(key.to_string(), value);
    Value::Table(t)
}

/// A transform list of steps that break placement: zero and near-zero
/// scales, singular and non-affine matrices, overflowing scales and
/// translations, NaN angles, malformed steps; or a long list.
fn transform_steps(rng: &mut Rng, edit: &mut Edit) -> Value {
    let row = |a: [f64; 4]| numbers(&a);
    let mut steps = Vec::new();
    let count = *pick(rng, &[1, 1, 2, 3, 400]);
    for _ in 0..count.min(4) {
        let step = match rng.below(20) {
            0 => one_key("scale", Value::Integer(0)),
            1 => one_key("scale", numbers(&[1.0, 0.0, 1.0])),
            2 => one_key("scale", numbers(&[1e-5, 1.0, 1.0])),
            3 => one_key("scale", Value::Float(1e300)),
            4 => one_key("scale", Value::Float(-1.0)),
            5 => one_key("scale", numbers(&[1e-300, 1e-300, 1e-300])),
            6 => one_key("matrix", Value::Array(vec![row([0.0; 4]), row([0.0; 4]), row([0.0; 4]), row([0.0; 4])])),
            7 => one_key(
                "matrix",
                Value::Array(vec![
                    row([1.0, 0.0, 0.0, 0.0]),
                    row([0.0, 1.0, 0.0, 0.0]),
                    row([0.0, 0.0, 1.0, 0.0]),
                    row([0.0, 0.0, 1.0, 1.0]),
                ]),
            ),
            8 => one_key(
                "matrix",
                Value::Array(vec![
                    row([1.0, 2.0, 3.0, 4.0]),
                    row([2.0, 4.0, 6.0, 8.0]),
                    row([0.0, 0.0, 1.0, 0.0]),
                    row([0.0, 0.0, 0.0, 1.0]),
                ]),
            ),
            9 => one_key("matrix", Value::Array(vec![row([1.0, 0.0, 0.0, 0.0]); 3])),
            10 => one_key("matrix", Value::Array(vec![numbers(&[1.0, 0.0, 0.0]); 4])),
            11 => one_key("rotate_x", Value::Float(1e308)),
            12 => {
                let spelling = *pick(rng, &["nan", "-nan", "inf", "-inf"]);
                one_key("rotate_y", edit.raw(spelling))
            }
            13 => one_key("translate", numbers(&[1e308, 1e308, 1e308])),
            14 => one_key("translate", numbers(&[1.0, 2.0])),
            15 => Value::Table(Table::new()),
            16 => {
                let mut t = Table::new();
                t.insert("scale".to_string(), Value::Integer(1));
                t.insert("translate".to_string(), numbers(&[0.0; 3]));
                Value::Table(t)
            }
            17 => one_key("unknown", Value::Integer(1)),
            18 => Value::String("scale".to_string()),
            _ => one_key(
                "matrix",
                Value::Array(vec![
                    row([1.0, 0.0, 0.0, 0.0]),
                    row([0.0, 1.0, 0.0, 0.0]),
                    row([0.0, 0.0, 1.0, 0.0]),
                    Value::Array(vec![Value::Float(0.0), Value::Float(0.0), Value::Float(0.0), edit.raw("nan")]),
                ]),
            ),
        };
        steps.push(step);
    }
    if count > 4 {
        // Overflow by steps that are each fine
        steps = vec![one_key("scale", Value::Integer(10)); count];
    }
    Value::Array(steps)
}

/// Caps what makes loading legitimately slow: generated meshes of at most
/// 20,000 triangles (the shipped `meshes.toml` asks for millions). With
/// `render`, also what makes rendering slow: at most 8 lights and 1000
/// objects, area-light samples of at most 4, meshes of 5000 triangles.
fn tame_value(v: &mut Value, key: &str, render: bool) {
    match v {
        Value::Integer(n) if key == "triangles" => *n = (*n).min(if render { 5000 } else { 20_000 }),
        Value::Array(a) if key == "samples" && render => {
            for x in a.iter_mut() {
                if let Value::Integer(n) = x {
                    *n = (*n).min(4);
                }
            }
        }
        Value::Array(a) => a.iter_mut().for_each(|x| tame_value(x, key, render)),
        Value::Table(t) => {
            for (k, x) in t.iter_mut() {
                if let (Value::Array(a), "light" | "object", true) = (&mut *x, k.as_str(), render) {
                    a.truncate(if k == "light" { 8 } else { 1000 });
                }
                tame_value(x, k, render);
            }
        }
        _ => {}
    }
}

/// The `.toml` files under `dir`, recursively.
fn scene_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let path = entry?.path();
        if path.is_dir() {
            scene_files(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "toml") {
            out.push(path);
        }
    }
    Ok(())
}

/// The vocabulary of the README: the keys (every backquoted name in a
/// table's row), the types (the first cells of tables headed `type`) and
/// the words (the first cells of the other tables not headed `key`, as
/// the pattern names, and every quoted name, in tables and examples).
fn vocabulary(readme: &str) -> (Vec<String>, Vec<String>, Vec<String>) {
    let (mut keys, mut types, mut words) = (Vec::new(), Vec::new(), Vec::new());
    let names = |text: &str, quote: char| -> Vec<String> {
        text.split(quote).skip(1).step_by(2).filter(|t| is_name(t)).map(str::to_string).collect()
    };
    let lines: Vec<&str> = readme.lines().collect();
    let mut header = "";
    for (i, line) in lines.iter().enumerate() {
        words.extend(names(line, '"'));
        if !line.starts_with('|') || line.starts_with("|---") {
            continue;
        }
        let first = line.split('|').nth(1).unwrap_or("").trim();
        if lines.get(i + 1).is_some_and(|next| next.starts_with("|---")) {
            header = first;
            continue;
        }
        keys.extend(names(line, '`'));
        match header {
            "key" => {}
            "type" => types.extend(names(first, '`')),
            _ => words.extend(names(first, '`')),
        }
    }
    types.extend(["mesh", "bicubic_patch"].map(str::to_string));
    for list in [&mut keys, &mut types, &mut words] {
        list.sort();
        list.dedup();
    }
    (keys, types, words)
}

/// A name as keys and types are written: lower case, digits and `_`.
fn is_name(s: &str) -> bool {
    !s.is_empty() && s.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_readme_gives_keys_types_and_words() {
        let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/README.md")).unwrap();
        let (keys, types, words) = vocabulary(&readme);
        for key in ["radius", "children", "transform", "fade_power", "fisheye_angle"] {
            assert!(keys.iter().any(|k| k == key), "{key} missing from {keys:?}");
        }
        for ty in ["sphere", "prism", "union", "merge"] {
            assert!(types.iter().any(|k| k == ty), "{ty} missing from {types:?}");
        }
        for word in ["point", "cubic", "checker"] {
            assert!(words.iter().any(|k| k == word), "{word} missing from {words:?}");
        }
    }

    #[test]
    fn raw_spellings_replace_their_placeholders() {
        let mut edit = Edit { raw: Vec::new(), suffix: "\n# end\n".to_string() };
        let mut t = Table::new();
        t.insert("a".to_string(), edit.raw("-nan"));
        t.insert("b".to_string(), edit.raw("+inf"));
        let text = edit.finish(toml::to_string(&t).unwrap());
        assert_eq!(text, "a = -nan\nb = +inf\n\n# end\n");
    }
}
