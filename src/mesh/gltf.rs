//! glTF 2.0 import (`.gltf` with external or `data:` buffers, and `.glb`).
//!
//! The document is parsed and validated by the `gltf` crate (after a check
//! its validation needs, see `check_position_accessors`), and its
//! buffers are loaded with `gltf::import_buffers`' per-buffer step
//! ([`::gltf::buffer::Data::from_source_and_blob`]) rather than
//! `gltf::import`, for two reasons: a missing buffer can then be named by
//! its URI, and images are not decoded (glint keeps only the texture
//! reference, and an absent or unreadable image must not stop the mesh
//! from loading).
//!
//! Accessors are decoded here rather than through the crate's readers,
//! after checking their type, stride and byte range against the buffers:
//! the readers rely on debug assertions and unchecked arithmetic for
//! malformed files, and glint must return an error for any input.
//!
//! The node hierarchy is walked with an explicit stack; each mesh node's
//! `world_from_node` (composed in f64) moves its positions, the inverse
//! transpose its normals, and a mirroring transform (negative determinant)
//! reverses the winding so counter-clockwise stays the front.

use std::path::Path;

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::mesh::{Mode, Semantic};
use glam::{DMat3, DMat4, DQuat, DVec3, Vec2, Vec3};

use super::{index_u32, vertex_base, warn, Mesh, MeshError, MeshMaterial, MeshTexture, TextureWrap};
use crate::shared::Material;

/// Extensions a file may require that glint understands.
const SUPPORTED_EXTENSIONS: [&str; 3] = ["KHR_materials_ior", "KHR_materials_transmission", "KHR_texture_transform"];

/// Loads the glTF or GLB file at `path` (without the shared checks of [`Mesh::validate`]).
pub fn load(path: &Path) -> Result<Mesh, MeshError> {
    let error = |message: String| MeshError::new(path, message);
    let bytes = std::fs::read(path).map_err(|e| error(format!("cannot read glTF file: {e}")).caused_by(e))?;
    let ::gltf::Gltf { document, blob } = ::gltf::Gltf::from_slice_without_validation(&bytes)
        .map_err(|e| error(format!("cannot parse glTF: {}", one_line(&e.to_string()))).caused_by(e))?;
    check_position_accessors(document.as_json()).map_err(error)?;
    let document = ::gltf::Document::from_json(document.into_json())
        .map_err(|e| error(format!("invalid glTF: {}", one_line(&e.to_string()))).caused_by(e))?;
    if let Some(extension) = document.extensions_required().find(|e| !SUPPORTED_EXTENSIONS.contains(e)) {
        return Err(error(format!("unsupported required extension '{extension}'")));
    }

    // Load the buffers, naming any that cannot be read
    let base = path.parent().unwrap_or(Path::new(""));
    let mut blob = blob;
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let name = match buffer.source() {
            ::gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => "an embedded data URI".to_string(),
            ::gltf::buffer::Source::Uri(uri) => format!("'{uri}'"),
            ::gltf::buffer::Source::Bin => "the GLB binary chunk".to_string(),
        };
        let data = ::gltf::buffer::Data::from_source_and_blob(buffer.source(), Some(base), &mut blob).map_err(|e| {
            error(format!(
                "buffer {} from {name} is missing or unreadable: {}",
                buffer.index(),
                one_line(&e.to_string())
            ))
            .caused_by(e)
        })?;
        if data.len() < buffer.length() {
            return Err(error(format!(
                "buffer {} from {name} holds {} bytes, but the file declares {} (truncated?)",
                buffer.index(),
                data.len(),
                buffer.length()
            )));
        }
        buffers.push(data.0);
    }

    let mut importer = Importer {
        path,
        buffers: &buffers,
        mesh: Mesh {
            materials: document.materials().map(|m| convert_material(path, &m, document.as_json(), &buffers)).collect(),
            ..Mesh::default()
        },
        default_material: None,
    };

    // Walk the node hierarchy of the default scene, or of every scene, or place every mesh at the origin
    let scenes: Vec<::gltf::Scene> = match document.default_scene() {
        Some(scene) => vec![scene],
        None => document.scenes().collect(),
    };
    if scenes.is_empty() {
        for mesh in document.meshes() {
            importer.add_mesh(&mesh, DMat4::IDENTITY).map_err(error)?;
        }
    }
    for scene in scenes {
        let mut visited = vec![false; document.nodes().len()];
        let mut stack: Vec<(::gltf::Node, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
        while let Some((node, world_from_parent)) = stack.pop() {
            if std::mem::replace(&mut visited[node.index()], true) {
                return Err(error(format!(
                    "node {} is reached twice in scene {}: a node hierarchy must be a tree",
                    node.index(),
                    scene.index()
                )));
            }
            let world_from_node = world_from_parent * local_transform(&node);
            if !world_from_node.is_finite() {
                return Err(error(format!("node {} has a transform that is not finite", node.index())));
            }
            if let Some(mesh) = node.mesh() {
                importer.add_mesh(&mesh, world_from_node).map_err(|e| error(format!("node {}: {e}", node.index())))?;
            }
            stack.extend(node.children().map(|child| (child, world_from_node)));
        }
    }

    let mut mesh = importer.mesh;
    if mesh.triangle_materials.is_empty() {
        mesh.materials.clear();
    }
    Ok(mesh)
}

/// Checks that every primitive's POSITION accessor exists: the `gltf`
/// crate's validation indexes it unchecked and would panic.
fn check_position_accessors(root: &::gltf::json::Root) -> Result<(), String> {
    let accessor_count = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let positions = primitive.attributes.get(&::gltf::json::validation::Checked::Valid(Semantic::Positions));
            if let Some(index) = positions.map(|i| i.value()).filter(|&i| i >= accessor_count) {
                return Err(format!(
                    "mesh {m} primitive {p}: POSITION refers to accessor {index}, but there are only {accessor_count}"
                ));
            }
        }
    }
    Ok(())
}

/// The error text of the crates, which may span lines, on one line.
fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A node's `parent_from_node`, composed in f64 from its matrix or its
/// translation, rotation and scale.
fn local_transform(node: &::gltf::Node) -> DMat4 {
    match node.transform() {
        ::gltf::scene::Transform::Matrix { matrix } => {
            DMat4::from_cols_array_2d(&matrix.map(|column| column.map(|v| v as f64)))
        }
        ::gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
            let [x, y, z, w] = rotation.map(|v| v as f64);
            DMat4::from_scale_rotation_translation(
                DVec3::from(scale.map(|v| v as f64)),
                DQuat::from_xyzw(x, y, z, w).normalize(),
                DVec3::from(translation.map(|v| v as f64)),
            )
        }
    }
}

/// Accumulates the primitives of every placed mesh into one [`Mesh`].
struct Importer<'a> {
    /// The file, for warnings.
    path: &'a Path,
    buffers: &'a [Vec<u8>],
    mesh: Mesh,
    /// Index of the material given to primitives without one, once needed.
    default_material: Option<u32>,
}

impl Importer<'_> {
    /// Appends every primitive of `mesh`, placed by `world_from_object`.
    fn add_mesh(&mut self, mesh: &::gltf::Mesh, world_from_object: DMat4) -> Result<(), String> {
        let normal_from_object = DMat3::from_mat4(world_from_object).inverse().transpose();
        let mirrored = world_from_object.determinant() < 0.0;
        for primitive in mesh.primitives() {
            let at = format!("mesh {} primitive {}", mesh.index(), primitive.index());

            // Read the attributes
            if matches!(primitive.mode(), Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
                warn(self.path, &format!("{at}: mode {:?} is not a triangle mode; skipped", primitive.mode()));
                continue;
            }
            let positions = primitive.get(&Semantic::Positions).ok_or(format!("{at} has no POSITION attribute"))?;
            let positions = self.read_floats::<3>(&positions).map_err(|e| format!("{at}: {e}"))?;
            let normals = match primitive.get(&Semantic::Normals) {
                Some(accessor) => Some(self.read_floats::<3>(&accessor).map_err(|e| format!("{at}: {e}"))?),
                None => None,
            };
            let uvs = match primitive.get(&Semantic::TexCoords(0)) {
                Some(accessor) => Some(self.read_floats::<2>(&accessor).map_err(|e| format!("{at}: {e}"))?),
                None => None,
            };
            let vertex_count = positions.len();
            let indices = match primitive.indices() {
                Some(accessor) => self.read_indices(&accessor).map_err(|e| format!("{at}: {e}"))?,
                None => (0..index_u32(vertex_count, "vertices").map_err(|e| format!("{at}: {e}"))?).collect(),
            };
            if let Some(&bad) = indices.iter().find(|&&i| i as usize >= vertex_count) {
                return Err(format!("{at}: index {bad} is out of range for its {vertex_count} vertices"));
            }

            // Assemble triangles from the primitive's mode
            let mut triangles: Vec<[u32; 3]> = match primitive.mode() {
                Mode::TriangleStrip => (2..indices.len())
                    .map(|i| {
                        // Every other strip triangle is flipped to keep the winding
                        let (a, b, c) = (indices[i - 2], indices[i - 1], indices[i]);
                        if i % 2 == 0 {
                            [a, b, c]
                        } else {
                            [b, a, c]
                        }
                    })
                    .collect(),
                Mode::TriangleFan => (2..indices.len()).map(|i| [indices[0], indices[i - 1], indices[i]]).collect(),
                _ => indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
            };
            if mirrored {
                triangles.iter_mut().for_each(|t| t.swap(1, 2));
            }

            // Append, transformed to the mesh's space
            let base = vertex_base(self.mesh.positions.len(), vertex_count).map_err(|e| format!("{at}: {e}"))?;
            if self.mesh.normals.len() == base as usize {
                if let Some(normals) = normals {
                    self.mesh.normals.extend(normals.iter().map(|&n| {
                        (normal_from_object * DVec3::from(n.map(|v| v as f64))).normalize_or_zero().as_vec3()
                    }));
                }
            }
            if self.mesh.uvs.len() == base as usize {
                if let Some(uvs) = uvs {
                    self.mesh.uvs.extend(uvs.iter().map(|&uv| Vec2::from(uv)));
                }
            }
            self.mesh.positions.extend(
                positions
                    .iter()
                    .map(|&p| world_from_object.transform_point3(DVec3::from(p.map(|v| v as f64))).as_vec3()),
            );
            self.mesh.triangles.extend(triangles.iter().map(|t| t.map(|i| base + i)));
            let material = match (primitive.material().index(), self.default_material) {
                (Some(index), _) => index_u32(index, "materials").map_err(|e| format!("{at}: {e}"))?,
                (None, Some(default)) => default,
                (None, None) => {
                    self.mesh.materials.push(MeshMaterial {
                        name: "default".to_string(),
                        material: Material::default(),
                        texture: None,
                        vertex_colors: false,
                    });
                    let default = index_u32(self.mesh.materials.len() - 1, "materials")?;
                    self.default_material = Some(default);
                    default
                }
            };
            self.mesh.triangle_materials.resize(self.mesh.triangles.len(), material);
        }
        Ok(())
    }

    /// The bytes of `accessor`'s elements: the slice from its first byte,
    /// and the stride, after checking that every element lies in its buffer.
    fn accessor_bytes(&self, accessor: &::gltf::Accessor, element_size: usize) -> Result<(&[u8], usize), String> {
        let index = accessor.index();
        if accessor.sparse().is_some() {
            return Err(format!("accessor {index} is sparse, which glint does not support"));
        }
        let view =
            accessor.view().ok_or(format!("accessor {index} has no buffer view, which glint does not support"))?;
        let buffer = &self.buffers[view.buffer().index()];
        let stride = view.stride().unwrap_or(element_size);
        if stride < element_size {
            return Err(format!("accessor {index}: stride {stride} is smaller than its {element_size}-byte elements"));
        }
        let view_bytes = view
            .offset()
            .checked_add(view.length())
            .and_then(|end| buffer.get(view.offset()..end))
            .ok_or(format!("buffer view {} lies outside its buffer", view.index()))?;
        let count = accessor.count();
        let end = (count.max(1) - 1)
            .checked_mul(stride)
            .and_then(|b| b.checked_add(element_size))
            .and_then(|b| b.checked_add(accessor.offset()));
        match end {
            Some(end) if end <= view_bytes.len() => Ok((&view_bytes[accessor.offset()..], stride)),
            _ => {
                Err(format!("accessor {index}: its {count} elements run past the end of buffer view {}", view.index()))
            }
        }
    }

    /// Reads an accessor of N-component floats (f32, or normalised u8/u16 for uvs).
    fn read_floats<const N: usize>(&self, accessor: &::gltf::Accessor) -> Result<Vec<[f32; N]>, String> {
        let index = accessor.index();
        let expected = if N == 3 { Dimensions::Vec3 } else { Dimensions::Vec2 };
        if accessor.dimensions() != expected {
            return Err(format!("accessor {index} has type {:?}, expected {expected:?}", accessor.dimensions()));
        }
        let (component_size, decode): (usize, fn(&[u8]) -> f32) = match (accessor.data_type(), accessor.normalized()) {
            (DataType::F32, _) => (4, |b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            (DataType::U8, true) if N == 2 => (1, |b| b[0] as f32 / 255.0),
            (DataType::U16, true) if N == 2 => (2, |b| u16::from_le_bytes([b[0], b[1]]) as f32 / 65535.0),
            (data_type, _) => {
                return Err(format!("accessor {index} has components of type {data_type:?}, which glint does not read"))
            }
        };
        if accessor.count() == 0 {
            return Ok(Vec::new());
        }
        let (bytes, stride) = self.accessor_bytes(accessor, component_size * N)?;
        Ok((0..accessor.count())
            .map(|i| {
                let element = &bytes[i * stride..];
                std::array::from_fn(|c| decode(&element[c * component_size..]))
            })
            .collect())
    }

    /// Reads an index accessor (unsigned 8, 16 or 32-bit scalars).
    fn read_indices(&self, accessor: &::gltf::Accessor) -> Result<Vec<u32>, String> {
        let index = accessor.index();
        if accessor.dimensions() != Dimensions::Scalar {
            return Err(format!("index accessor {index} has type {:?}, expected Scalar", accessor.dimensions()));
        }
        let size = match accessor.data_type() {
            DataType::U8 => 1,
            DataType::U16 => 2,
            DataType::U32 => 4,
            data_type => return Err(format!("index accessor {index} has components of type {data_type:?}")),
        };
        if accessor.count() == 0 {
            return Ok(Vec::new());
        }
        let (bytes, stride) = self.accessor_bytes(accessor, size)?;
        Ok((0..accessor.count())
            .map(|i| {
                let b = &bytes[i * stride..];
                match size {
                    1 => b[0] as u32,
                    2 => u16::from_le_bytes([b[0], b[1]]) as u32,
                    _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                }
            })
            .collect())
    }
}

/// Maps a glTF metallic-roughness material onto glint's Phong material
/// (see the module docs of [`super`]); a texture that cannot be used is
/// left out with a warning.
fn convert_material(path: &Path, m: &::gltf::Material, root: &::gltf::json::Root, buffers: &[Vec<u8>]) -> MeshMaterial {
    let pbr = m.pbr_metallic_roughness();
    let [r, g, b, _alpha] = pbr.base_color_factor();
    let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
    let roughness = pbr.roughness_factor().clamp(0.0, 1.0);
    // Blinn-Phong exponent matching GGX of alpha = roughness^2
    let alpha = (roughness * roughness).max(1e-3);
    let material = Material {
        color: Vec3::new(r, g, b),
        diffuse: 0.9 * (1.0 - metallic),
        specular: (1.0 - roughness) * (0.25 + 0.75 * metallic),
        shininess: (2.0 / (alpha * alpha) - 2.0).clamp(1.0, 1000.0),
        reflection: metallic * (1.0 - roughness),
        transparency: m.transmission().map_or(0.0, |t| t.transmission_factor().clamp(0.0, 1.0)),
        ior: m.ior().unwrap_or(1.5),
        ..Material::default()
    };
    let texture = pbr.base_color_texture().and_then(|info| match base_color_texture(&info, root, buffers) {
        Ok(texture) => Some(texture),
        Err(problem) => {
            warn(path, &format!("material {}: {problem}: its base colour texture is left out", m.index().unwrap_or(0)));
            None
        }
    });
    MeshMaterial { name: m.name().unwrap_or("").to_string(), material, texture, vertex_colors: false }
}

/// A material's base-colour texture: its image (a URI to read, or the bytes
/// of a `data:` URI or a buffer view), the map from the file's coordinates
/// to the image's (glTF's v runs down the image; `KHR_texture_transform`
/// first), and its sampler's wrap and magnification.
fn base_color_texture(
    info: &::gltf::texture::Info,
    root: &::gltf::json::Root,
    buffers: &[Vec<u8>],
) -> Result<MeshTexture, String> {
    let index = info.texture().source().index();
    // The image's JSON is read directly: `Image::source` unwraps fields
    // that validation does not require (a missing uri or mimeType)
    let image = root.images.get(index).ok_or_else(|| format!("image {index} does not exist"))?;
    let (reference, embedded) = match (&image.uri, image.buffer_view) {
        (Some(uri), _) if uri.starts_with("data:") => (format!("#image{index}"), Some(data_uri(uri)?)),
        (Some(uri), _) => (uri.clone(), None),
        (None, Some(view)) => {
            let view = root.buffer_views.get(view.value()).ok_or_else(|| format!("image {index}: no buffer view"))?;
            let buffer = buffers.get(view.buffer.value()).ok_or_else(|| format!("image {index}: no buffer"))?;
            let start = view.byte_offset.map_or(0, |o| o.0);
            let range = usize::try_from(start)
                .ok()
                .zip(usize::try_from(start.saturating_add(view.byte_length.0)).ok())
                .filter(|&(a, b)| a <= b && b <= buffer.len());
            let Some((a, b)) = range else {
                return Err(format!("image {index}'s buffer view lies beyond its buffer"));
            };
            (format!("#image{index}"), Some(buffer[a..b].to_vec()))
        }
        (None, None) => return Err(format!("image {index} has neither a uri nor a buffer view")),
    };
    if info.tex_coord() != 0 {
        return Err(format!("texture coordinate set {} (only TEXCOORD_0 is read)", info.tex_coord()));
    }
    // KHR_texture_transform: T * R * S of the coordinates, then the flip
    // v' = 1 - v to the image's v up
    let (mut offset, mut rotation, mut scale) = ([0.0f64; 2], 0.0f64, [1.0f64; 2]);
    if let Some(t) = info.texture_transform() {
        if t.tex_coord().is_some_and(|c| c != 0) {
            return Err("KHR_texture_transform's texCoord (only TEXCOORD_0 is read)".to_string());
        }
        offset = t.offset().map(f64::from);
        rotation = f64::from(t.rotation());
        scale = t.scale().map(f64::from);
    }
    let (sin, cos) = rotation.sin_cos();
    let khr = [[cos * scale[0], sin * scale[1], offset[0]], [-sin * scale[0], cos * scale[1], offset[1]]];
    if !khr.iter().flatten().all(|x| x.is_finite()) {
        return Err("KHR_texture_transform is not finite".to_string());
    }
    let uv_transform = [khr[0], [-khr[1][0], -khr[1][1], 1.0 - khr[1][2]]];
    let sampler = info.texture().sampler();
    let wrap = match sampler.wrap_s() {
        ::gltf::texture::WrappingMode::ClampToEdge => TextureWrap::Clamp,
        ::gltf::texture::WrappingMode::MirroredRepeat => TextureWrap::Mirror,
        ::gltf::texture::WrappingMode::Repeat => TextureWrap::Repeat,
    };
    let nearest = sampler.mag_filter() == Some(::gltf::texture::MagFilter::Nearest);
    Ok(MeshTexture { reference, embedded, uv_transform, wrap, nearest })
}

/// The bytes of a base64 `data:` URI (`data:[<type>];base64,<data>`).
fn data_uri(uri: &str) -> Result<Vec<u8>, String> {
    let Some((head, payload)) = uri.split_once(',') else {
        return Err("an image data URI without a comma".to_string());
    };
    if !head.ends_with(";base64") {
        return Err("an image data URI that is not base64".to_string());
    }
    base64_decode(payload).ok_or_else(|| "an image data URI whose base64 is malformed".to_string())
}

/// Standard base64 (RFC 4648, padding optional, no whitespace), or `None`.
fn base64_decode(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => Some(c - b'A'),
        b'a'..=b'z' => Some(c - b'a' + 26),
        b'0'..=b'9' => Some(c - b'0' + 52),
        b'+' => Some(62),
        b'/' => Some(63),
        _ => None,
    };
    let text = text.trim_end_matches('=').as_bytes();
    if text.len() % 4 == 1 {
        return None;
    }
    let mut out = Vec::with_capacity(text.len() * 3 / 4);
    for chunk in text.chunks(4) {
        let mut bits = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            bits |= u32::from(value(c)?) << (18 - 6 * i);
        }
        let bytes = bits.to_be_bytes();
        out.extend_from_slice(&bytes[1..chunk.len()]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::{base64_decode, data_uri};

    #[test]
    fn base64_decodes_rfc_4648_vectors_and_refuses_malformed_text() {
        let cases =
            [("", ""), ("Zg==", "f"), ("Zm8=", "fo"), ("Zm9v", "foo"), ("Zm9vYg", "foob"), ("Zm9vYmE=", "fooba")];
        for (text, bytes) in cases {
            assert_eq!(base64_decode(text).as_deref(), Some(bytes.as_bytes()), "{text}");
        }
        assert_eq!(base64_decode("+/+/"), Some(vec![0xfb, 0xff, 0xbf]));
        assert_eq!(base64_decode("Zm9v!"), None, "a character outside the alphabet");
        assert_eq!(base64_decode("Zm9vY"), None, "a lone sixth of a byte");
        assert_eq!(data_uri("data:image/png;base64,Zm9v").as_deref(), Ok(&b"foo"[..]));
        assert!(data_uri("data:image/png,foo").is_err(), "not base64");
    }
}
