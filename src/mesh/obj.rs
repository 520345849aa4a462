//! Wavefront OBJ import through `tobj`, with its MTL materials.
//!
//! `tobj` parses with `triangulate` (polygons become fans) and
//! `single_index` (one index per position/uv/normal combination); points
//! and lines are ignored. Each `tobj` model (one per object, group and
//! material change) is appended to one [`Mesh`], its material index kept
//! per triangle.
//!
//! Before `tobj` sees the file, one fast pass checks every face index
//! against the vertices, uvs and normals defined on earlier lines. That pass
//! is what gives out-of-range indices a line number (`tobj` finds them only
//! when an object ends), and it keeps indices that would overflow `tobj`'s
//! arithmetic (0, or relative indices reaching before the first vertex) from
//! reaching it. MTL lines `Ka`/`Kd`/`Ks`/`Ke`/`Tf` with one value are
//! widened to three for the same reason. Parse errors `tobj` reports carry
//! the line it was reading, counted by [`LineCounter`].

use std::cell::RefCell;
use std::io::{BufRead, Read};
use std::path::Path;

use glam::{Vec2, Vec3};

use super::{warn, Mesh, MeshError, MeshMaterial};
use crate::scene::Material;

/// Loads the OBJ file at `path` and the MTL files it names (without the
/// shared checks of [`Mesh::validate`]).
pub fn load(path: &Path) -> Result<Mesh, MeshError> {
    let text = std::fs::read(path).map_err(|e| MeshError::new(path, format!("cannot read OBJ file: {e}")))?;
    check_face_indices(&text).map_err(|message| MeshError::new(path, message))?;

    // Parse with tobj, reading MTL files through a loader that records why one fails
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let mtl_problems = RefCell::new(Vec::new());
    let mut reader = LineCounter { data: &text, pos: 0, lines: 0 };
    let directory = path.parent().unwrap_or(Path::new(""));
    let result = tobj::load_obj_buf(&mut reader, &options, |mtl_name| {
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
    let (models, materials) = result.map_err(|e| MeshError::new(path, format!("line {}: {e}", reader.line())))?;
    for problem in mtl_problems.into_inner() {
        warn(path, &format!("{problem}; its materials get the default material"));
    }
    let materials: Vec<MeshMaterial> = match materials {
        Ok(materials) => materials.iter().map(convert_material).collect(),
        Err(_) => Vec::new(),
    };
    Ok(assemble(models, materials))
}

/// Appends every tobj model into one mesh.
fn assemble(models: Vec<tobj::Model>, mut materials: Vec<MeshMaterial>) -> Mesh {
    let mut mesh = Mesh::default();
    let any_material = !materials.is_empty() || models.iter().any(|m| m.mesh.material_id.is_some());
    let loaded_materials = materials.len();
    let mut default_material = None;
    for model in models {
        let m = model.mesh;
        let base = mesh.positions.len() as u32;
        let count = m.positions.len() / 3;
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
            let material = match m.material_id {
                Some(id) if id < loaded_materials => id as u32,
                _ => *default_material.get_or_insert_with(|| {
                    materials.push(MeshMaterial {
                        name: "default".to_string(),
                        material: Material::default(),
                        texture: None,
                    });
                    (materials.len() - 1) as u32
                }),
            };
            mesh.triangle_materials.resize(mesh.triangles.len(), material);
        }
    }
    mesh.materials = materials;
    mesh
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
    MeshMaterial { name: m.name.clone(), material, texture: m.diffuse_texture.clone() }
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
        if matches!(keyword, "Ka" | "Kd" | "Ks" | "Ke" | "Tf") {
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
/// defined before it.
fn check_face_indices(text: &[u8]) -> Result<(), String> {
    let (mut positions, mut uvs, mut normals) = (0i64, 0i64, 0i64);
    for (number, line) in text.split(|&b| b == b'\n').enumerate() {
        let line_number = number + 1;
        let mut words = line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
        match words.next() {
            Some(b"v") => positions += 1,
            Some(b"vt") => uvs += 1,
            Some(b"vn") => normals += 1,
            Some(b"f") => {
                for word in words {
                    for (slot, part) in word.split(|&b| b == b'/').enumerate() {
                        if part.is_empty() {
                            continue;
                        }
                        let (kind, defined) = match slot {
                            0 => ("vertex", positions),
                            1 => ("texture coordinate", uvs),
                            2 => ("normal", normals),
                            _ => return Err(format!("line {line_number}: face corner has more than 3 indices")),
                        };
                        let text = String::from_utf8_lossy(part);
                        let index: i64 = text
                            .parse()
                            .map_err(|_| format!("line {line_number}: face index '{text}' is not a whole number"))?;
                        if index == 0 || index > defined || index < -defined {
                            return Err(format!(
                                "line {line_number}: face refers to {kind} {index}, but {defined} are defined \
                                 before it (indices start at 1; negative ones count back)"
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// A `BufRead` over the file's bytes that counts the lines consumed, so
/// that a `tobj` error can name the line it stopped on.
struct LineCounter<'a> {
    data: &'a [u8],
    pos: usize,
    lines: usize,
}

impl LineCounter<'_> {
    /// The 1-based number of the last line read.
    fn line(&self) -> usize {
        if self.pos > 0 && self.data[self.pos - 1] != b'\n' {
            self.lines + 1
        } else {
            self.lines.max(1)
        }
    }
}

impl Read for LineCounter<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let available = self.fill_buf()?;
        let n = available.len().min(buf.len());
        buf[..n].copy_from_slice(&available[..n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for LineCounter<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.data[self.pos..])
    }

    fn consume(&mut self, amount: usize) {
        let end = (self.pos + amount).min(self.data.len());
        self.lines += self.data[self.pos..end].iter().filter(|&&b| b == b'\n').count();
        self.pos = end;
    }
}
