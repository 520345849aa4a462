//! Wavefront OBJ import through `tobj`, with its MTL materials.
//!
//! `tobj` parses with `triangulate` (polygons become fans) and
//! `single_index` (one index per position/uv/normal combination); points
//! and lines are ignored. Each `tobj` model (one per object, group and
//! material change) is appended to one [`Mesh`], its material index kept
//! per triangle.
//!
//! A fast pass checks every face index against the vertices, uvs and
//! normals defined on earlier lines. That pass is what gives out-of-range
//! indices a line number (`tobj` finds them only when an object ends), and
//! it keeps indices that would overflow `tobj`'s arithmetic (0, or relative
//! indices reaching before the first vertex) from reaching it. It runs on a
//! second thread ahead of `tobj`, which reads through a `GatedReader`
//! that hands it only checked lines: the check costs no wall time on two
//! cores, and `tobj` never sees an unchecked line. MTL lines
//! `Ka`/`Kd`/`Ks`/`Ke` with one value are widened to three for the
//! same reason (`tobj` would panic). Parse errors `tobj` reports carry the
//! line it was reading.

use std::cell::RefCell;
use std::io::{BufRead, Read};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use glam::{Vec2, Vec3};

use super::{index_u32, vertex_base, warn, Mesh, MeshError, MeshMaterial, MeshTexture};
use crate::shared::Material;

/// Loads the OBJ file at `path` and the MTL files it names (without the
/// shared checks of [`Mesh::validate`]).
pub fn load(path: &Path) -> Result<Mesh, MeshError> {
    let text =
        std::fs::read(path).map_err(|e| MeshError::new(path, format!("cannot read OBJ file: {e}")).caused_by(e))?;
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ignore_points: true, ignore_lines: true };
    let mtl_problems = RefCell::new(Vec::new());
    let directory = path.parent().unwrap_or(Path::new(""));
    let gate = Gate { checked: AtomicUsize::new(0), done: AtomicBool::new(false) };
    let mut reader = GatedReader { data: &text, pos: 0, gate: &gate };

    // Check the face indices on one thread while tobj parses what is already checked on this one
    let (result, checked) = std::thread::scope(|scope| {
        let checker = scope.spawn(|| {
            let result = check_face_indices(&text, &gate.checked);
            gate.done.store(true, Ordering::Release);
            result
        });
        let result = tobj::load_obj_buf(&mut reader, &options, |mtl_name| {
            // Read MTL files through a loader that records why one fails
            let mtl_path = directory.join(mtl_name);
            let record = |problem: String| {
                mtl_problems.borrow_mut().push(format!("MTL file {}: {problem}", mtl_path.display()));
            };
            match read_mtl(&mtl_path) {
                Ok(text) => tobj::load_mtl_buf(&mut text.as_bytes()).inspect_err(|e| record(e.to_string())),
                Err(problem) => {
                    record(problem);
                    Err(tobj::LoadError::MaterialParseError)
                }
            }
        });
        // tobj stopping early lets the checker run on: it must finish before the scope ends anyway
        let checked = checker.join().unwrap_or_else(|_| Err("the face index check failed unexpectedly".to_string()));
        (result, checked)
    });
    // A tobj error comes from a line before any the checker refused
    if result.is_ok() {
        checked.map_err(|message| MeshError::new(path, message))?;
    }
    let (models, materials) =
        result.map_err(|e| MeshError::new(path, format!("line {}: {e}", reader.line())).caused_by(e))?;
    for problem in mtl_problems.into_inner() {
        warn(path, &format!("{problem}; its materials get the default material"));
    }
    let materials: Vec<MeshMaterial> = match materials {
        Ok(materials) => materials.iter().map(convert_material).collect(),
        Err(_) => Vec::new(),
    };
    assemble(models, materials).map_err(|message| MeshError::new(path, message))
}

/// Appends every tobj model into one mesh.
fn assemble(models: Vec<tobj::Model>, mut materials: Vec<MeshMaterial>) -> Result<Mesh, String> {
    let mut mesh = Mesh::default();
    let any_material = !materials.is_empty() || models.iter().any(|m| m.mesh.material_id.is_some());
    let loaded_materials = materials.len();
    let mut default_material = None;
    for model in models {
        let m = model.mesh;
        let count = m.positions.len() / 3;
        let base = vertex_base(mesh.positions.len(), count)?;
        mesh.positions.extend(m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        // A model without normals or uvs leaves the arrays short: validation drops them
        if m.normals.len() == m.positions.len() && mesh.normals.len() == base as usize {
            mesh.normals.extend(m.normals.chunks_exact(3).map(|n| Vec3::new(n[0], n[1], n[2])));
        }
        if m.texcoords.len() / 2 == count && mesh.uvs.len() == base as usize {
            mesh.uvs.extend(m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], t[1])));
        }
        mesh.triangles.extend(m.indices.chunks_exact(3).map(|t| [base + t[0], base + t[1], base + t[2]]));
        if any_material {
            // Faces without a (known) material share one default material
            let material = match (m.material_id, default_material) {
                (Some(id), _) if id < loaded_materials => index_u32(id, "materials")?,
                (_, Some(default)) => default,
                (_, None) => {
                    materials.push(MeshMaterial {
                        name: "default".to_string(),
                        material: Material::default(),
                        texture: None,
                        vertex_colors: false,
                    });
                    let default = index_u32(materials.len() - 1, "materials")?;
                    default_material = Some(default);
                    default
                }
            };
            mesh.triangle_materials.resize(mesh.triangles.len(), material);
        }
    }
    mesh.materials = materials;
    Ok(mesh)
}

/// Maps an MTL material onto glint's Phong material (see the module docs of [`super`]).
fn convert_material(m: &tobj::Material) -> MeshMaterial {
    let mut material = Material::default();
    if let Some(kd) = m.diffuse {
        material.color = Vec3::from(kd);
    }
    let ks = m.specular.map(|ks| ks[0].max(ks[1]).max(ks[2]));
    if let Some(ks) = ks {
        material.specular = ks;
    }
    if let Some(ns) = m.shininess {
        material.shininess = ns;
    }
    // `d` is opacity; `Tr` (which tobj keeps as an unknown parameter) is its complement
    let tr = m.unknown_param.get("Tr").and_then(|v| v.split_whitespace().next()?.parse::<f32>().ok());
    if let Some(d) = m.dissolve {
        material.transparency = 1.0 - d;
    } else if let Some(tr) = tr {
        material.transparency = tr;
    }
    if let Some(ni) = m.optical_density {
        material.ior = ni;
    }
    // Illumination models 3, 5 and 7 are the ray-traced reflective ones
    if matches!(m.illumination_model, Some(3) | Some(5) | Some(7)) {
        material.reflection = ks.unwrap_or(0.0);
    }
    let texture = m.diffuse_texture.as_deref().map(MeshTexture::file);
    MeshMaterial { name: m.name.clone(), material, texture, vertex_colors: false }
}

/// Reads an MTL file's text, widening one-value colour lines to three
/// (`tobj` would panic on them).
fn read_mtl(path: &Path) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read it ({e})"))?;
    let text = String::from_utf8_lossy(&bytes);
    let mut fixed = String::with_capacity(text.len());
    for (number, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let keyword = words.next().unwrap_or("");
        if matches!(keyword, "Ka" | "Kd" | "Ks" | "Ke") {
            let values: Vec<&str> = words.collect();
            match values.len() {
                1 => fixed.push_str(&format!("{keyword} {0} {0} {0}", values[0])),
                n if n >= 3 => fixed.push_str(line),
                _ => return Err(format!("line {}: {keyword} needs 1 or 3 numbers", number + 1)),
            }
        } else {
            fixed.push_str(line);
        }
        fixed.push('\n');
    }
    Ok(fixed)
}

/// Checks every `f` line's indices against the positions, uvs and normals
/// defined before it, publishing in `checked` the offset up to which every
/// line is checked. A hand-written scanner on purpose: this pass sees every
/// byte of files with millions of faces.
fn check_face_indices(text: &[u8], checked: &AtomicUsize) -> Result<(), String> {
    let mut defined = [0i64; 3]; // positions, uvs, normals
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    let mut line_start = 0;
    let mut line_number = 0;
    while line_start < text.len() {
        let line_end = text[line_start..].iter().position(|&b| b == b'\n').map_or(text.len(), |n| line_start + n);
        let line = text[line_start..line_end].trim_ascii_start();
        let next_line = line_end + 1;
        line_number += 1;
        match line {
            [b'v', b' ' | b'\t', ..] => defined[0] += 1,
            [b'v', b't', b' ' | b'\t', ..] => defined[1] += 1,
            [b'v', b'n', b' ' | b'\t', ..] => defined[2] += 1,
            [b'f', b' ' | b'\t', rest @ ..] => {
                // Walk the corners: numbers separated by '/' within a corner, whitespace between corners
                let mut slot = 0;
                let mut at = 0;
                while at < rest.len() {
                    let b = rest[at];
                    if b.is_ascii_whitespace() {
                        slot = 0;
                        at += 1;
                        continue;
                    }
                    if b == b'/' {
                        slot += 1;
                        at += 1;
                        continue;
                    }
                    let start = at;
                    while at < rest.len() && !rest[at].is_ascii_whitespace() && rest[at] != b'/' {
                        at += 1;
                    }
                    let part = &rest[start..at];
                    if slot > 2 {
                        return Err(format!("line {line_number}: face corner has more than 3 indices"));
                    }
                    let index = parse_index(part).ok_or_else(|| {
                        format!(
                            "line {line_number}: face index '{}' is not a whole number",
                            String::from_utf8_lossy(part)
                        )
                    })?;
                    let count = defined[slot];
                    if index == 0 || index > count || index < -count {
                        return Err(format!(
                            "line {line_number}: face refers to {} {index}, but {count} are defined before it \
                             (indices start at 1; negative ones count back)",
                            KINDS[slot]
                        ));
                    }
                }
            }
            _ => {}
        }
        line_start = next_line;
        checked.store(line_start.min(text.len()), Ordering::Release);
    }
    checked.store(text.len(), Ordering::Release);
    Ok(())
}

/// Parses an optionally negative decimal integer, refusing anything
/// outside +-2^40 (far beyond any index a file can hold).
fn parse_index(bytes: &[u8]) -> Option<i64> {
    let (negative, digits) = match bytes {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, bytes),
    };
    if digits.is_empty() || digits.len() > 12 {
        return None;
    }
    let mut value = 0i64;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        value = value * 10 + (d - b'0') as i64;
    }
    Some(if negative { -value } else { value })
}

/// How far the face index check has got, shared with the reader tobj parses through.
struct Gate {
    /// Every line before this byte offset has been checked.
    checked: AtomicUsize,
    /// The check has ended: `checked` is final (the whole file, or the
    /// start of the line it refused).
    done: AtomicBool,
}

/// A `BufRead` over the file's bytes that hands tobj only lines the face
/// index check has passed, and remembers how far tobj read so that an
/// error can name the line it stopped on.
struct GatedReader<'a> {
    data: &'a [u8],
    pos: usize,
    gate: &'a Gate,
}

impl GatedReader<'_> {
    /// The 1-based number of the last line read, counted only when asked
    /// (an error) so that loading pays nothing for it.
    fn line(&self) -> usize {
        let read = &self.data[..self.pos];
        let newlines = read.iter().filter(|&&b| b == b'\n').count();
        if read.last().is_some_and(|&b| b != b'\n') {
            newlines + 1
        } else {
            newlines.max(1)
        }
    }
}

impl Read for GatedReader<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let available = self.fill_buf()?;
        let n = available.len().min(buf.len());
        buf[..n].copy_from_slice(&available[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for GatedReader<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        // Wait for the check to pass more lines; once it is done, what it
        // has not passed reads as the end of the file
        let mut attempts = 0u32;
        loop {
            let done = self.gate.done.load(Ordering::Acquire);
            let checked = self.gate.checked.load(Ordering::Acquire).min(self.data.len());
            if checked > self.pos || done {
                return Ok(&self.data[self.pos..checked.max(self.pos)]);
            }
            // Yield first (the checker is usually a moment away); sleep if it
            // is not running, rather than spin on a busy machine
            if attempts < 64 {
                attempts += 1;
                std::thread::yield_now();
            } else {
                std::thread::sleep(std::time::Duration::from_micros(100));
            }
        }
    }

    fn consume(&mut self, amount: usize) {
        self.pos = (self.pos + amount).min(self.data.len());
    }
}
