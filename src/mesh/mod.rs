//! Triangle meshes: import from OBJ, glTF 2.0 and PLY, and procedural
//! generators for tests and benchmarks.
//!
//! Every importer produces one [`Mesh`]: indexed triangles with optional
//! per-vertex normals and uvs and a per-triangle material index. [`load`]
//! picks the importer from the file extension (`.obj`, `.gltf`, `.glb`,
//! `.ply`, case-insensitive), then runs the shared checks of
//! [`Mesh::validate`], so every format is held to the same rules.
//!
//! # Formats
//! - **OBJ** ([`obj`]) and its MTL files, read by glint's own parser: one
//!   vertex per distinct position/uv/normal triple, polygons triangulated
//!   by ear clipping on their best-fit plane (concave ones do not fold).
//!   Face indices may be negative (relative) but must refer to vertices
//!   defined on earlier lines. Vertex colours (`v x y z r g b`) are sRGB;
//!   lines, points and free-form geometry are skipped with a warning; bytes
//!   that are not UTF-8 and `\` continuations are accepted (the module
//!   docs list the syntax).
//! - **glTF 2.0** ([`gltf`]), `.gltf` with external or embedded (`data:`)
//!   buffers and binary `.glb`. One scene's node hierarchy is flattened:
//!   [`LoadOptions::gltf_scene`] picks it by index, and by default it is
//!   the default scene (or the roots of every scene when there is no
//!   default, or every mesh placed at the origin when there are no scenes).
//!   Each node's transform is composed (in f64) into the positions, its
//!   inverse transpose into the normals, and the winding is reversed under
//!   mirroring transforms so that counter-clockwise stays the front.
//!   Primitives in triangle, strip and fan mode are imported; points and
//!   lines are skipped with a warning. Attributes may be quantized
//!   (`KHR_mesh_quantization`: 8- and 16-bit integers, normalized or not);
//!   `COLOR_0` (linear) becomes [`Mesh::colors`], white for primitives
//!   without it. Morph targets and skins are not applied (the base shape
//!   and bind pose show, with one warning each); sparse accessors are an
//!   error. Mesh compression (`KHR_draco_mesh_compression`,
//!   `EXT_meshopt_compression`) and glTF 1.0 are refused with a line saying
//!   how to convert the file. The base-colour texture is kept as its
//!   reference, its embedded bytes (a `data:` URI or a buffer view) and its
//!   coordinate map (the v flip, `KHR_texture_transform`); the scene loader
//!   decodes it. [`gltf::load_extras`] reads the scene's cameras and
//!   `KHR_lights_punctual` lights, for framing a model.
//! - **PLY** ([`ply`]), `format ascii 1.0`, `binary_little_endian 1.0` and
//!   `binary_big_endian 1.0`: `element vertex` with `x y z` (any scalar
//!   type, any order), optional `nx ny nz`, `u v` / `s t` /
//!   `texture_u texture_v`, and sRGB colours `red green blue` or
//!   `diffuse_red diffuse_green diffuse_blue` (integers divided by their
//!   type's largest value, floats in `[0, 1]`; stored linear, shown through
//!   one `vertex colours` material); `element face` with a list property
//!   `vertex_indices` (or `vertex_index`) of any integer count and index
//!   type, polygons triangulated by ear clipping
//!   ([`polygon::Triangulator`]). Every other property and element is
//!   skipped by its declared type; header lines outside the standard
//!   (`Created by Meshlab`) are skipped with one warning.
//!
//! Texture coordinates are kept as stored: glTF's v axis runs down the
//! image, OBJ's and PLY's up; a [`MeshTexture`]'s `uv_transform` flips
//! glTF's.
//!
//! # Materials
//! Each format's materials map onto glint's Phong [`Material`]; anything
//! not listed keeps [`Material::default`] (ambient 0.1, diffuse 0.9).
//!
//! | OBJ / MTL            | glint                                              |
//! |----------------------|----------------------------------------------------|
//! | `Kd` (1 or 3 values) | `color`                                            |
//! | `Ks` (1 or 3 values) | `specular` = largest channel of `Ks`               |
//! | `Ns`                 | `shininess`                                        |
//! | `d` (or `Tr`)        | `transparency` = 1 - `d` (or `Tr`)                 |
//! | `Ni`                 | `ior`                                              |
//! | `illum` 3, 5, 7      | `reflection` = largest channel of `Ks`             |
//! | `map_Kd`             | `texture` (the file name after any options, `\` made `/`), tinted by `Kd` |
//! | no `Kd`, in a file with vertex colours | `vertex_colors`, with a white `color` (so is the default material) |
//!
//! A missing or unreadable MTL file is a one-line warning and every face
//! gets the default material, as other renderers do.
//!
//! | glTF (metallic m, roughness r)         | glint                                   |
//! |----------------------------------------|-----------------------------------------|
//! | `baseColorFactor` (linear RGB)         | `color`                                 |
//! | `baseColorTexture`                     | `texture`: image URI, or `#image<N>` with its bytes for embedded images; tinted by `baseColorFactor`; with `KHR_texture_transform`'s offset, rotation and scale, and the sampler's wrap (its `wrapS`) and `NEAREST` magnification |
//! | m, r                                   | `specular` = (1 - r) (0.25 + 0.75 m)    |
//! | r                                      | `shininess` = 2 / r^4 - 2, in [1, 1000] |
//! | m, r                                   | `reflection` = m (1 - r)                |
//! | m                                      | `diffuse` = 0.9 (1 - m)                 |
//! | `KHR_materials_transmission`           | `transparency` = `transmissionFactor`   |
//! | `KHR_materials_ior`                    | `ior` (glTF's default 1.5 without it)   |
//! | `COLOR_0` on any primitive             | `vertex_colors` on every material: `color` times the vertex colour |
//! | `emissiveFactor`, `KHR_materials_emissive_strength` | not rendered (one warning)  |
//!
//! The shininess is the Blinn-Phong exponent whose lobe matches a GGX lobe
//! of roughness alpha = r^2 (2 / alpha^2 - 2): a common equivalence, not an
//! exact one. Primitives without a material get the default material.
//!
//! # Errors and warnings
//! Every error is one [`MeshError`] line, `<file>: <what is wrong>`, naming
//! the OBJ/PLY line, the PLY element and item, or the glTF accessor, mesh
//! or node where the problem is: unreadable or truncated files, parse
//! errors, out-of-range indices, NaN or infinite positions, missing glTF
//! buffers (by URI), unsupported features, and meshes left without
//! triangles. Degenerate triangles (a repeated index or zero area) are
//! dropped and counted in [`Mesh::dropped_degenerate`]. Normals that are
//! missing for some vertices, not finite or zero-length are all dropped
//! (flat shading) with a one-line warning on stderr; so are such uvs.

pub mod generate;
pub mod gltf;
pub mod obj;
pub mod patch;
pub mod ply;
pub mod polygon;

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DVec3, Vec2, Vec3};

use crate::error::{one_line, SharedCause};
use crate::shared::Material;

/// An indexed triangle mesh in the object space of its file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions (glTF: with the node transforms applied).
    pub positions: Vec<Vec3>,
    /// Empty, or one unit normal per position.
    pub normals: Vec<Vec3>,
    /// Empty, or one texture coordinate per position.
    pub uvs: Vec<Vec2>,
    /// Empty, or one linear RGB colour per position (OBJ's `v x y z r g b`,
    /// PLY's `red green blue`, glTF's `COLOR_0`), shown by the materials
    /// whose [`MeshMaterial::vertex_colors`] is set.
    pub colors: Vec<Vec3>,
    /// Indices into `positions`; counter-clockwise is the front, as in the file.
    pub triangles: Vec<[u32; 3]>,
    /// Empty, or one index into `materials` per triangle.
    pub triangle_materials: Vec<u32>,
    /// The materials `triangle_materials` refers to.
    pub materials: Vec<MeshMaterial>,
    /// How many triangles were dropped for zero area or a repeated index.
    pub dropped_degenerate: usize,
}

/// A material imported with a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshMaterial {
    /// Its name in the file (empty when it has none).
    pub name: String,
    /// The Phong material it maps to (see the module docs).
    pub material: Material,
    /// The base-colour texture, if any: `map_Kd`, or glTF's
    /// `baseColorTexture`.
    pub texture: Option<MeshTexture>,
    /// Whether the surface's colour is the mesh's vertex colour (blended
    /// across each triangle) times `material.color`: glTF's `COLOR_0`
    /// always is; OBJ and PLY vertex colours are where no material gives a
    /// colour. Ignored when the mesh has no [`Mesh::colors`] or the
    /// material has a texture.
    pub vertex_colors: bool,
}

/// How texture coordinates beyond `[0, 1]` read a mesh texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TextureWrap {
    /// The image repeats (OBJ's only mode, glTF's default).
    #[default]
    Repeat,
    /// The nearest border texel (glTF's `CLAMP_TO_EDGE`).
    Clamp,
    /// The image repeats mirrored every other time (glTF's `MIRRORED_REPEAT`).
    Mirror,
}

/// A base-colour texture imported with a mesh: where its image is and how
/// the file's texture coordinates read it.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshTexture {
    /// The reference as written: a path relative to the mesh file, or
    /// `#image<N>` for glTF image `N` embedded in the file.
    pub reference: String,
    /// The encoded image (PNG or JPEG) when the file embeds it (a glTF
    /// `data:` URI or buffer view); `None` for a file to read.
    pub embedded: Option<Vec<u8>>,
    /// The file's texture coordinates `(u, v)` to the image's, v up the
    /// image (row 0 of the file at `v = 1`): the rows of a 2 x 3 affine
    /// map. OBJ's coordinates already are; glTF's run down the image and
    /// may carry `KHR_texture_transform`.
    pub uv_transform: [[f64; 3]; 2],
    /// Beyond `[0, 1]`.
    pub wrap: TextureWrap,
    /// Texels read without filtering (glTF's `NEAREST` magnification).
    pub nearest: bool,
}

impl MeshTexture {
    /// The identity map of texture coordinates.
    pub const IDENTITY_UV: [[f64; 3]; 2] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

    /// An image file `reference` read with the file's coordinates as they
    /// are, repeated and bilinear (OBJ's `map_Kd`).
    pub fn file(reference: &str) -> Self {
        MeshTexture {
            reference: reference.to_string(),
            embedded: None,
            uv_transform: Self::IDENTITY_UV,
            wrap: TextureWrap::Repeat,
            nearest: false,
        }
    }
}

/// A mesh file that cannot be imported.
///
/// Two mesh errors are equal when they say the same thing about the same
/// file: the cause's text is part of the message.
#[derive(Debug, Clone)]
pub struct MeshError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong and where, on one line.
    pub message: String,
    /// The error behind it (reading the file, the glTF or OBJ parser), if
    /// any; see [`MeshError::caused_by`].
    pub source: Option<SharedCause>,
}

impl MeshError {
    /// An error about `path`.
    pub fn new(path: &Path, message: impl Into<String>) -> MeshError {
        MeshError { path: path.to_path_buf(), message: message.into(), source: None }
    }

    /// The same error, caused by `cause` (whose text the message includes).
    pub fn caused_by(self, cause: impl std::error::Error + Send + Sync + 'static) -> MeshError {
        MeshError { source: Some(Arc::new(cause)), ..self }
    }
}

impl PartialEq for MeshError {
    fn eq(&self, other: &Self) -> bool {
        (&self.path, &self.message) == (&other.path, &other.message)
    }
}

impl Eq for MeshError {}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The path and the message quote what the file says: keep them on one line
        write!(f, "{}", one_line(&format!("{}: {}", self.path.display(), self.message)))
    }
}

impl std::error::Error for MeshError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.source.as_deref().map(|e| e as _)
    }
}

/// `n` as the u32 index of one of a mesh's `what` (vertices, materials),
/// which both renderers address with 32 bits: an error for a file with more.
pub(crate) fn index_u32(n: usize, what: &str) -> Result<u32, String> {
    u32::try_from(n).map_err(|_| format!("more than {} {what}: glint addresses a mesh's {what} with 32 bits", u32::MAX))
}

/// The index of the first of `adding` vertices appended to a mesh of
/// `so_far`, when the mesh then still counts its vertices in a u32 (see
/// [`index_u32`]).
pub(crate) fn vertex_base(so_far: usize, adding: usize) -> Result<u32, String> {
    index_u32(so_far.saturating_add(adding), "vertices")?;
    index_u32(so_far, "vertices")
}

/// Prints a one-line warning about `path` on stderr.
pub(crate) fn warn(path: &Path, message: &str) {
    eprintln!("warning: {}", one_line(&format!("{}: {message}", path.display())));
}

/// Choices for [`load_with`] that only some formats read; the default is
/// what [`load`] does.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// The glTF scene to import, by its index in the file; `None` for the
    /// default scene (see [`gltf::load_scene`]). Other formats ignore it.
    pub gltf_scene: Option<usize>,
}

/// Loads the mesh file at `path`, choosing the importer by extension, and
/// runs the shared checks of [`Mesh::validate`].
pub fn load(path: &Path) -> Result<Mesh, MeshError> {
    load_with(path, &LoadOptions::default())
}

/// [`load`] with `options`: loads the mesh file at `path`, choosing the
/// importer by extension, and runs the shared checks of [`Mesh::validate`].
pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Mesh, MeshError> {
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let mut mesh = match extension.as_deref() {
        Some("obj") => obj::load(path)?,
        Some("gltf") | Some("glb") => gltf::load_scene(path, options.gltf_scene)?,
        Some("ply") => ply::load(path)?,
        _ => {
            return Err(MeshError::new(
                path,
                "unsupported mesh format: the extension must be .obj, .gltf, .glb or .ply",
            ))
        }
    };
    mesh.validate_with(&mut |message| warn(path, &message)).map_err(|message| MeshError::new(path, message))?;
    Ok(mesh)
}

impl Mesh {
    /// The axis-aligned bounds `(min, max)` of the positions; both zero for
    /// a mesh without positions.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        if self.positions.is_empty() {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        self.positions
            .iter()
            .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), &p| (lo.min(p), hi.max(p)))
    }

    /// Runs the checks every importer shares, printing warnings on stderr:
    /// see [`Mesh::validate_with`].
    pub fn validate(&mut self) -> Result<(), String> {
        self.validate_with(&mut |message| eprintln!("warning: {}", one_line(&message)))
    }

    /// Checks the mesh and repairs what can be repaired, reporting each
    /// repair through `warn` as one line:
    /// - every position is finite, every index in range and every
    ///   triangle's material index names a material (errors);
    /// - normals, uvs and colours are dropped (with a warning) unless there
    ///   is one finite, usable value per position; normals are renormalised;
    /// - degenerate triangles are dropped and counted;
    /// - a mesh left without triangles is an error.
    pub fn validate_with(&mut self, warn: &mut dyn FnMut(String)) -> Result<(), String> {
        // Check the positions
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            let p = self.positions[i];
            return Err(format!("vertex {i} has a position that is not finite ({}, {}, {})", p.x, p.y, p.z));
        }
        let vertex_count = self.positions.len();
        for (t, tri) in self.triangles.iter().enumerate() {
            if let Some(&index) = tri.iter().find(|&&i| i as usize >= vertex_count) {
                return Err(format!(
                    "triangle {t} refers to vertex {index}, but there are only {vertex_count} vertices"
                ));
            }
        }
        if !self.triangle_materials.is_empty() {
            if self.triangle_materials.len() != self.triangles.len() {
                return Err(format!(
                    "{} triangle material indices for {} triangles",
                    self.triangle_materials.len(),
                    self.triangles.len()
                ));
            }
            let material_count = self.materials.len();
            if let Some(t) = self.triangle_materials.iter().position(|&m| m as usize >= material_count) {
                return Err(format!(
                    "triangle {t} uses material {}, but there are only {material_count} materials",
                    self.triangle_materials[t]
                ));
            }
        }

        // Keep the normals only if every vertex has a usable one
        if !self.normals.is_empty() {
            let problem = if self.normals.len() != vertex_count {
                Some(format!("{} normals for {vertex_count} vertices", self.normals.len()))
            } else {
                self.normals
                    .iter()
                    .position(|n| !n.is_finite() || n.length_squared() < 1e-20)
                    .map(|i| format!("normal {i} is zero-length or not finite"))
            };
            match problem {
                Some(problem) => {
                    warn(format!("{problem}: dropping all normals (flat shading)"));
                    self.normals.clear();
                }
                None => self.normals.iter_mut().for_each(|n| *n = n.normalize()),
            }
        }
        if !self.uvs.is_empty() {
            let problem = if self.uvs.len() != vertex_count {
                Some(format!("{} texture coordinates for {vertex_count} vertices", self.uvs.len()))
            } else {
                self.uvs.iter().position(|uv| !uv.is_finite()).map(|i| format!("texture coordinate {i} is not finite"))
            };
            if let Some(problem) = problem {
                warn(format!("{problem}: dropping all texture coordinates"));
                self.uvs.clear();
            }
        }
        if !self.colors.is_empty() {
            let problem = if self.colors.len() != vertex_count {
                Some(format!("{} vertex colours for {vertex_count} vertices", self.colors.len()))
            } else {
                self.colors.iter().position(|c| !c.is_finite()).map(|i| format!("vertex colour {i} is not finite"))
            };
            if let Some(problem) = problem {
                warn(format!("{problem}: dropping all vertex colours"));
                self.colors.clear();
            }
        }

        // Drop degenerate triangles
        let before = self.triangles.len();
        let positions = &self.positions;
        let keep: Vec<bool> = self.triangles.iter().map(|&tri| !is_degenerate(positions, tri)).collect();
        if keep.iter().any(|&k| !k) {
            let mut keep_iter = keep.iter();
            self.triangles.retain(|_| *keep_iter.next().unwrap_or(&true));
            if !self.triangle_materials.is_empty() {
                let mut keep_iter = keep.iter();
                self.triangle_materials.retain(|_| *keep_iter.next().unwrap_or(&true));
            }
        }
        self.dropped_degenerate += before - self.triangles.len();

        if self.triangles.is_empty() {
            return Err(format!(
                "the mesh is empty: no triangles left after dropping {} degenerate ones",
                self.dropped_degenerate
            ));
        }
        Ok(())
    }
}

/// Whether a triangle repeats an index or has zero area. Zero area is
/// judged relative to the edge lengths (the sine of the angle between two
/// edges below 1e-7, computed in f64) so that the test does not depend on
/// the mesh's scale.
fn is_degenerate(positions: &[Vec3], [a, b, c]: [u32; 3]) -> bool {
    if a == b || b == c || a == c {
        return true;
    }
    let p = |i: u32| positions[i as usize].as_dvec3();
    let (pa, pb, pc): (DVec3, DVec3, DVec3) = (p(a), p(b), p(c));
    let (e1, e2) = (pb - pa, pc - pa);
    let cross = e1.cross(e2).length();
    cross <= 1e-7 * e1.length() * e2.length()
}
