//! glTF 2.0 import (`.gltf` with external or `data:` buffers, and `.glb`):
//! the meshes of one scene as one [`Mesh`] ([`load`], [`load_scene`]), and
//! its cameras and `KHR_lights_punctual` lights for framing a model
//! ([`load_extras`]).
//!
//! The JSON is first looked at as plain JSON, for what the `gltf` crate
//! would only answer with a serde message or accept wrongly: glTF 1.0 files
//! (`asset.version` 1.x, or 1.0's dictionaries for `meshes` and the like,
//! or a binary glTF version 1 header) and mesh compression
//! (`KHR_draco_mesh_compression` on a primitive, `EXT_meshopt_compression`
//! or `KHR_meshopt_compression` on a buffer view, or any of them in
//! `extensionsRequired`), each refused with one line saying how to convert
//! the file. No decoder is used for either compression: none in pure Rust
//! is both small and well kept, and converting the file once is cheap.
//!
//! The document is then parsed and validated by the `gltf` crate (after a
//! check its validation needs, see `check_position_accessors`, and after
//! taking out of `extensionsRequired` what glint reads itself but the crate
//! would refuse: `KHR_mesh_quantization`). Its buffers are loaded with
//! `gltf::import_buffers`' per-buffer step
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
//! Positions, normals and texture coordinates may be floats or, with
//! `KHR_mesh_quantization`, 8- or 16-bit integers, normalized or not;
//! normalized ones are dequantized as the specification says (`c / 255`
//! unsigned, `max(c / 127, -1)` signed, and so on for 16 bits), others are
//! taken as their integer value, which the node transform then scales.
//! `COLOR_0` (VEC3 or VEC4: floats, or normalized unsigned bytes or shorts)
//! is linear; its alpha is not read.
//!
//! The node hierarchy is walked depth first, parents before children, in
//! the file's order, with an explicit stack; each node's `world_from_node`
//! is composed in f64. A mesh node's positions move by it, its normals by
//! the inverse transpose, and a mirroring transform (negative determinant)
//! reverses the winding so counter-clockwise stays the front. Morph targets
//! and skins are not applied (one warning each): a mesh shows its base
//! positions, placed by its node like any other (for the usual export, a
//! skinned mesh whose node sits under its armature, that is the bind pose).
//! Emission (`emissiveFactor`, `KHR_materials_emissive_strength`) is not
//! rendered, with one warning naming the first emissive material.

use std::borrow::Cow;
use std::path::Path;

use ::gltf::accessor::{DataType, Dimensions};
use ::gltf::json::Value;
use ::gltf::mesh::{Mode, Semantic};
use glam::{DMat3, DMat4, DQuat, DVec3, Vec2, Vec3};

use super::{index_u32, vertex_base, warn, Mesh, MeshError, MeshMaterial, MeshTexture, TextureWrap};
use crate::shared::Material;

/// Extensions a file may require that glint understands (lights and
/// emission strength are read by [`load_extras`] and warned about).
const SUPPORTED_EXTENSIONS: [&str; 6] = [
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_transmission",
    "KHR_mesh_quantization",
    "KHR_texture_transform",
];

/// The mesh compression extensions, which glint does not decode, and how
/// to get a file without them.
const COMPRESSION: [(&str, &str); 3] = [
    (
        "KHR_draco_mesh_compression",
        "re-export it without mesh compression (e.g. import it into Blender and export it again with the glTF \
         exporter's Compression option off)",
    ),
    (
        "EXT_meshopt_compression",
        "re-export it without mesh compression (gltfpack, for one, writes meshopt compression only with -c or -cc)",
    ),
    (
        "KHR_meshopt_compression",
        "re-export it without mesh compression (gltfpack, for one, writes meshopt compression only with -c or -cc)",
    ),
];

/// The refusal of a glTF 1.0 file.
const GLTF_1: &str = "glTF 1.0 is not supported; convert it to glTF 2.0 (e.g. with Cesium's gltf-pipeline, \
                      which upgrades 1.0 files: gltf-pipeline -i old.gltf -o new.gltf)";

/// A camera placed by the node hierarchy of the chosen scene.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfCamera {
    /// The camera's name in the file, or its node's when it has none
    /// (empty when neither has one).
    pub name: String,
    /// The camera's node transform, composed in f64: the camera sits at its
    /// origin and looks down its -Z axis, +Y up. It may hold a scale.
    pub world_from_camera: DMat4,
    /// The projection.
    pub projection: GltfProjection,
}

/// A glTF camera's projection.
#[derive(Debug, Clone, PartialEq)]
pub enum GltfProjection {
    /// `yfov`: the vertical field of view in radians; `aspect_ratio`:
    /// width over height, when the file gives one.
    Perspective {
        /// Vertical field of view, radians.
        yfov: f64,
        /// Width over height, if given.
        aspect_ratio: Option<f64>,
    },
    /// Half the width and half the height of the view, in scene units.
    Orthographic {
        /// Half the view's width.
        xmag: f64,
        /// Half the view's height.
        ymag: f64,
    },
}

/// The kind of a `KHR_lights_punctual` light.
#[derive(Debug, Clone, PartialEq)]
pub enum GltfLightKind {
    /// Light in every direction from its position.
    Point,
    /// A cone around its direction, full inside `inner_cone_angle` and
    /// falling off to zero at `outer_cone_angle` (radians from the axis).
    Spot {
        /// Where the falloff starts, radians.
        inner_cone_angle: f64,
        /// Where the light ends, radians.
        outer_cone_angle: f64,
    },
    /// Parallel light along its direction, from infinitely far away.
    Directional,
}

/// A `KHR_lights_punctual` light placed by the node hierarchy of the
/// chosen scene.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfLight {
    /// The light's name in the file, or its node's when it has none (empty
    /// when neither has one).
    pub name: String,
    /// Point, spot or directional.
    pub kind: GltfLightKind,
    /// Linear RGB colour.
    pub color: DVec3,
    /// Candela for point and spot lights, lux for directional ones.
    pub intensity: f64,
    /// The distance where the light may be taken to end, if given.
    pub range: Option<f64>,
    /// The node's origin in world space.
    pub position: DVec3,
    /// Where the light shines: the node's -Z axis in world space,
    /// normalised (zero for a transform that collapses it).
    pub direction: DVec3,
}

/// What a glTF file holds besides its meshes, for framing a model.
#[derive(Debug, Clone, PartialEq)]
pub struct GltfExtras {
    /// The cameras of the chosen scene's nodes, in traversal order.
    pub cameras: Vec<GltfCamera>,
    /// The lights of the chosen scene's nodes, in traversal order.
    pub lights: Vec<GltfLight>,
    /// How many scenes the file has.
    pub scene_count: usize,
}

/// Loads the glTF or GLB file at `path` with the default choice of scene
/// (see [`load_scene`]), without the shared checks of [`Mesh::validate`].
pub fn load(path: &Path) -> Result<Mesh, MeshError> {
    load_scene(path, None)
}

/// Loads the meshes of scene `scene` of the glTF or GLB file at `path`
/// (without the shared checks of [`Mesh::validate`]). `None` takes the
/// default scene, or the roots of every scene when the file names no
/// default, or every mesh placed at the origin when there are no scenes; a
/// scene the file does not have is an error saying how many it has.
pub fn load_scene(path: &Path, scene: Option<usize>) -> Result<Mesh, MeshError> {
    let error = |message: String| MeshError::new(path, message);
    let (document, blob) = parse(path)?;
    let scenes = chosen_scenes(&document, scene).map_err(error)?;
    let buffers = load_buffers(path, &document, blob)?;
    warn_emission(path, &document);

    let mut importer = Importer {
        path,
        buffers: &buffers,
        mesh: Mesh {
            materials: document.materials().map(|m| convert_material(path, &m, document.as_json(), &buffers)).collect(),
            ..Mesh::default()
        },
        default_material: None,
        morphed_mesh: None,
        skinned_node: None,
    };

    // Place every mesh at the origin without scenes, or walk the chosen scenes' nodes
    if document.scenes().len() == 0 {
        for mesh in document.meshes() {
            importer.add_mesh(&mesh, DMat4::IDENTITY).map_err(error)?;
        }
    }
    walk_nodes(&document, &scenes, &mut |node, world_from_node| {
        if let Some(mesh) = node.mesh() {
            if node.skin().is_some() {
                importer.skinned_node.get_or_insert(node.index());
            }
            importer.add_mesh(&mesh, world_from_node).map_err(|e| format!("node {}: {e}", node.index()))?;
        }
        Ok(())
    })
    .map_err(error)?;

    // Say once what is not applied
    if let Some(mesh) = importer.morphed_mesh {
        warn(path, &format!("morph targets (mesh {mesh} has some) are not applied: meshes show their base shape"));
    }
    if let Some(node) = importer.skinned_node {
        warn(
            path,
            &format!(
                "skins (node {node} has one) are not applied: skinned meshes show their bind pose, \
                 placed by their node"
            ),
        );
    }

    // Vertex colours: white where a primitive has none, shown by every material
    let mut mesh = importer.mesh;
    if !mesh.colors.is_empty() {
        mesh.colors.resize(mesh.positions.len(), Vec3::ONE);
        mesh.materials.iter_mut().for_each(|m| m.vertex_colors = true);
    }
    if mesh.triangle_materials.is_empty() {
        mesh.materials.clear();
    }
    Ok(mesh)
}

/// Reads the cameras and `KHR_lights_punctual` lights of the glTF or GLB
/// file at `path`, placed by the node hierarchy of the scene chosen as
/// [`load_scene`] chooses it (a file without scenes has none placed).
pub fn load_extras(path: &Path, scene: Option<usize>) -> Result<GltfExtras, MeshError> {
    let error = |message: String| MeshError::new(path, message);
    let (document, _) = parse(path)?;
    let scenes = chosen_scenes(&document, scene).map_err(error)?;
    let root = document.as_json();
    let mut extras = GltfExtras { cameras: Vec::new(), lights: Vec::new(), scene_count: document.scenes().len() };
    walk_nodes(&document, &scenes, &mut |node, world_from_node| {
        // The JSON is read directly: the crate's accessors unwrap what
        // validation leaves unchecked (a camera's type against its members)
        let at = node.index();
        let node_name = node.name().unwrap_or("");
        let name = |own: &Option<String>| own.as_deref().unwrap_or(node_name).to_string();
        let json = &root.nodes[at];
        if let Some(index) = json.camera.map(|c| c.value()) {
            let count = root.cameras.len();
            let camera = root
                .cameras
                .get(index)
                .ok_or_else(|| format!("node {at} refers to camera {index}, but there are only {count}"))?;
            let projection = camera_projection(camera).map_err(|e| format!("node {at}: camera {index}: {e}"))?;
            extras.cameras.push(GltfCamera {
                name: name(&camera.name),
                world_from_camera: world_from_node,
                projection,
            });
        }
        let light_index = json.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref());
        if let Some(index) = light_index.map(|l| l.light.value()) {
            let lights = root.extensions.as_ref().and_then(|e| e.khr_lights_punctual.as_ref());
            let count = lights.map_or(0, |l| l.lights.len());
            let light = lights
                .and_then(|l| l.lights.get(index))
                .ok_or_else(|| format!("node {at} refers to light {index}, but there are only {count}"))?;
            extras.lights.push(convert_light(light, name(&light.name), world_from_node));
        }
        Ok(())
    })
    .map_err(error)?;
    Ok(extras)
}

/// Reads, checks and validates the document at `path`; returns it with the
/// GLB binary chunk, if any.
fn parse(path: &Path) -> Result<(::gltf::Document, Option<Vec<u8>>), MeshError> {
    let error = |message: String| MeshError::new(path, message);
    let cannot_parse = |e: &dyn std::fmt::Display| error(format!("cannot parse glTF: {}", one_line(&e.to_string())));
    let bytes = std::fs::read(path).map_err(|e| error(format!("cannot read glTF file: {e}")).caused_by(e))?;

    // Split a GLB into its JSON and binary chunks
    let (json, blob): (Cow<[u8]>, Option<Vec<u8>>) = if bytes.starts_with(b"glTF") {
        if bytes.get(4..8) == Some(&1u32.to_le_bytes()[..]) {
            return Err(error(format!("a binary glTF version 1 header: {GLTF_1}")));
        }
        // The crate takes the header's 12 bytes from its length unchecked
        let length = bytes.get(8..12).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        if let Some(length @ 0..12) = length {
            return Err(error(format!(
                "cannot parse glTF: the GLB header gives a length of {length} bytes, less than its own 12"
            )));
        }
        let glb = ::gltf::Glb::from_slice(&bytes).map_err(|e| cannot_parse(&e).caused_by(e))?;
        (glb.json, glb.bin.map(Cow::into_owned))
    } else {
        (Cow::Borrowed(&bytes[..]), None)
    };

    // Look at the JSON for what the crate would not say clearly
    let value: Value = ::gltf::json::deserialize::from_slice(&json).map_err(|e| cannot_parse(&e).caused_by(e))?;
    check_version(&value).map_err(error)?;
    check_compression(&value).map_err(error)?;
    drop(value);

    // Parse and validate it as glTF 2.0
    let mut root: ::gltf::json::Root =
        ::gltf::json::deserialize::from_slice(&json).map_err(|e| cannot_parse(&e).caused_by(e))?;
    check_position_accessors(&root).map_err(error)?;
    check_required_extensions(&mut root).map_err(error)?;
    let document = ::gltf::Document::from_json(root)
        .map_err(|e| error(format!("invalid glTF: {}", one_line(&e.to_string()))).caused_by(e))?;
    Ok((document, blob))
}

/// Refuses glTF 1.0: `asset.version` 1.x, or any of the collections that
/// 1.0 keeps as dictionaries (2.0 as arrays) given as one.
fn check_version(root: &Value) -> Result<(), String> {
    let says_1 = match root.get("asset").and_then(|asset| asset.get("version")) {
        Some(Value::String(version)) => version == "1" || version.starts_with("1."),
        Some(Value::Number(version)) => version.as_f64().is_some_and(|v| (1.0..2.0).contains(&v)),
        _ => false,
    };
    let dictionaries = ["accessors", "bufferViews", "buffers", "materials", "meshes", "nodes", "scenes"]
        .iter()
        .any(|key| root.get(key).is_some_and(Value::is_object));
    if says_1 || dictionaries {
        return Err(GLTF_1.to_string());
    }
    Ok(())
}

/// Refuses mesh compression where a primitive or buffer view uses it, or
/// the file requires it.
fn check_compression(root: &Value) -> Result<(), String> {
    let uses = |object: &Value, extension: &str| object.get("extensions").and_then(|e| e.get(extension)).is_some();
    fn array(value: Option<&Value>) -> &[Value] {
        value.and_then(Value::as_array).map_or(&[], Vec::as_slice)
    }
    for (extension, advice) in COMPRESSION {
        let refuse = |place: String| {
            Err(format!("{place} is compressed with {extension}, which glint does not decode: {advice}"))
        };
        for (m, mesh) in array(root.get("meshes")).iter().enumerate() {
            for (p, primitive) in array(mesh.get("primitives")).iter().enumerate() {
                if uses(primitive, extension) {
                    return refuse(format!("mesh {m} primitive {p}"));
                }
            }
        }
        for (v, view) in array(root.get("bufferViews")).iter().enumerate() {
            if uses(view, extension) {
                return refuse(format!("buffer view {v}"));
            }
        }
        if array(root.get("extensionsRequired")).iter().any(|e| e.as_str() == Some(extension)) {
            return Err(format!(
                "the file requires {extension} (mesh compression), which glint does not decode: {advice}"
            ));
        }
    }
    Ok(())
}

/// Refuses required extensions glint does not understand, then takes out
/// of `extensionsRequired` those glint reads itself but the `gltf` crate's
/// validation would refuse (it accepts only the ones its features read).
fn check_required_extensions(root: &mut ::gltf::json::Root) -> Result<(), String> {
    if let Some(extension) = root.extensions_required.iter().find(|e| !SUPPORTED_EXTENSIONS.contains(&e.as_str())) {
        return Err(format!(
            "unsupported required extension '{extension}' (glint reads {})",
            SUPPORTED_EXTENSIONS.join(", ")
        ));
    }
    root.extensions_required.retain(|e| ::gltf::json::extensions::ENABLED_EXTENSIONS.contains(&e.as_str()));
    Ok(())
}

/// The scenes to import: `scene` alone, or by default the default scene,
/// or every scene when the file names none.
fn chosen_scenes(document: &::gltf::Document, scene: Option<usize>) -> Result<Vec<::gltf::Scene<'_>>, String> {
    let count = document.scenes().len();
    match scene {
        Some(index) => document.scenes().nth(index).map(|s| vec![s]).ok_or_else(|| {
            let has = if count == 1 { "1 scene".to_string() } else { format!("{count} scenes") };
            format!("there is no scene {index}: the file has {has} (scenes count from 0)")
        }),
        None => Ok(match document.default_scene() {
            Some(scene) => vec![scene],
            None => document.scenes().collect(),
        }),
    }
}

/// Calls `visit` with every node of `scenes` and its `world_from_node`
/// (composed in f64), depth first, parents before children, in the file's
/// order; a node reached twice in one scene is an error.
fn walk_nodes(
    document: &::gltf::Document,
    scenes: &[::gltf::Scene],
    visit: &mut dyn FnMut(&::gltf::Node, DMat4) -> Result<(), String>,
) -> Result<(), String> {
    for scene in scenes {
        let mut visited = vec![false; document.nodes().len()];
        // The stack holds siblings last first, so they pop in the file's order
        let mut stack: Vec<(::gltf::Node, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
        stack.reverse();
        while let Some((node, world_from_parent)) = stack.pop() {
            if std::mem::replace(&mut visited[node.index()], true) {
                return Err(format!(
                    "node {} is reached twice in scene {}: a node hierarchy must be a tree",
                    node.index(),
                    scene.index()
                ));
            }
            let world_from_node = world_from_parent * local_transform(&node);
            if !world_from_node.is_finite() {
                return Err(format!("node {} has a transform that is not finite", node.index()));
            }
            visit(&node, world_from_node)?;
            let first_child = stack.len();
            stack.extend(node.children().map(|child| (child, world_from_node)));
            stack[first_child..].reverse();
        }
    }
    Ok(())
}

/// Loads the document's buffers, naming any that cannot be read.
fn load_buffers(path: &Path, document: &::gltf::Document, blob: Option<Vec<u8>>) -> Result<Vec<Vec<u8>>, MeshError> {
    let error = |message: String| MeshError::new(path, message);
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
    Ok(buffers)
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

/// A camera's projection, from its JSON.
fn camera_projection(camera: &::gltf::json::Camera) -> Result<GltfProjection, String> {
    use ::gltf::json::camera::Type;
    use ::gltf::json::validation::Checked;
    match (&camera.type_, &camera.perspective, &camera.orthographic) {
        (Checked::Valid(Type::Perspective), Some(p), _) => {
            Ok(GltfProjection::Perspective { yfov: f64::from(p.yfov), aspect_ratio: p.aspect_ratio.map(f64::from) })
        }
        (Checked::Valid(Type::Orthographic), _, Some(o)) => {
            Ok(GltfProjection::Orthographic { xmag: f64::from(o.xmag), ymag: f64::from(o.ymag) })
        }
        (Checked::Valid(ty), _, _) => Err(format!("its type is {ty:?}, but it has no '{ty:?}' member").to_lowercase()),
        (Checked::Invalid, _, _) => Err("its type is neither perspective nor orthographic".to_string()),
    }
}

/// A light placed by `world_from_node`, from its JSON.
fn convert_light(
    light: &::gltf::json::extensions::scene::khr_lights_punctual::Light,
    name: String,
    world_from_node: DMat4,
) -> GltfLight {
    use ::gltf::json::extensions::scene::khr_lights_punctual::Type;
    use ::gltf::json::validation::Checked;
    let kind = match light.type_ {
        Checked::Valid(Type::Spot) => {
            // glTF's defaults, should validation let a spot without its cone through
            let (inner, outer) = light.spot.as_ref().map_or((0.0, std::f64::consts::FRAC_PI_4), |s| {
                (f64::from(s.inner_cone_angle), f64::from(s.outer_cone_angle))
            });
            GltfLightKind::Spot { inner_cone_angle: inner, outer_cone_angle: outer }
        }
        Checked::Valid(Type::Directional) => GltfLightKind::Directional,
        Checked::Valid(Type::Point) | Checked::Invalid => GltfLightKind::Point,
    };
    GltfLight {
        name,
        kind,
        color: DVec3::from(light.color.map(f64::from)),
        intensity: f64::from(light.intensity),
        range: light.range.map(f64::from),
        position: world_from_node.transform_point3(DVec3::ZERO),
        direction: world_from_node.transform_vector3(DVec3::NEG_Z).normalize_or_zero(),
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
    /// The first placed mesh with morph targets, for the warning.
    morphed_mesh: Option<usize>,
    /// The first placed mesh node with a skin, for the warning.
    skinned_node: Option<usize>,
}

/// The component types an attribute accessor may have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Components {
    /// Floats, or 8- and 16-bit integers (`KHR_mesh_quantization`),
    /// normalized or not.
    Quantized,
    /// Floats, or normalized unsigned bytes or shorts (`COLOR_0`).
    Color,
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
            if primitive.morph_targets().len() > 0 {
                self.morphed_mesh.get_or_insert(mesh.index());
            }
            let positions = primitive.get(&Semantic::Positions).ok_or(format!("{at} has no POSITION attribute"))?;
            let vertex_count = positions.count();
            let read = |semantic: Semantic, dimensions: &[Dimensions], components: Components| {
                let Some(accessor) = primitive.get(&semantic) else {
                    return Ok(None);
                };
                if accessor.count() != vertex_count {
                    return Err(format!(
                        "{at}: {semantic:?} has {} elements for its {vertex_count} vertices",
                        accessor.count()
                    ));
                }
                self.read_floats::<3>(&accessor, dimensions, components).map(Some).map_err(|e| format!("{at}: {e}"))
            };
            let positions = read(Semantic::Positions, &[Dimensions::Vec3], Components::Quantized)?.unwrap_or_default();
            let normals = read(Semantic::Normals, &[Dimensions::Vec3], Components::Quantized)?;
            let uvs = read(Semantic::TexCoords(0), &[Dimensions::Vec2], Components::Quantized)?;
            let colors = read(Semantic::Colors(0), &[Dimensions::Vec3, Dimensions::Vec4], Components::Color)?;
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
                    self.mesh.normals.extend(
                        normals.iter().map(|&n| (normal_from_object * DVec3::from(n)).normalize_or_zero().as_vec3()),
                    );
                }
            }
            if self.mesh.uvs.len() == base as usize {
                if let Some(uvs) = uvs {
                    #[expect(clippy::cast_possible_truncation, reason = "f32 is the storage type")]
                    self.mesh.uvs.extend(uvs.iter().map(|&[u, v, _]| Vec2::new(u as f32, v as f32)));
                }
            }
            // Once one primitive has colours, every vertex has one (white where none is given)
            match colors {
                Some(colors) => {
                    self.mesh.colors.resize(base as usize, Vec3::ONE);
                    self.mesh.colors.extend(colors.iter().map(|&c| DVec3::from(c).as_vec3()));
                }
                None if !self.mesh.colors.is_empty() => {
                    self.mesh.colors.resize(base as usize + vertex_count, Vec3::ONE)
                }
                None => {}
            }
            self.mesh
                .positions
                .extend(positions.iter().map(|&p| world_from_object.transform_point3(DVec3::from(p)).as_vec3()));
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

    /// Reads up to N components of each element of an accessor whose type
    /// is one of `dimensions` (the rest are zero, or dropped), as f64:
    /// floats as they are, integers as their value or, normalized,
    /// dequantized as the glTF specification says.
    fn read_floats<const N: usize>(
        &self,
        accessor: &::gltf::Accessor,
        dimensions: &[Dimensions],
        components: Components,
    ) -> Result<Vec<[f64; N]>, String> {
        let index = accessor.index();
        if !dimensions.contains(&accessor.dimensions()) {
            let expected: Vec<String> = dimensions.iter().map(|d| format!("{d:?}")).collect();
            return Err(format!(
                "accessor {index} has type {:?}, expected {}",
                accessor.dimensions(),
                expected.join(" or ")
            ));
        }
        let normalized = accessor.normalized();
        let (size, decode): (usize, fn(&[u8]) -> f64) = match (accessor.data_type(), normalized, components) {
            (DataType::F32, _, _) => (4, |b| f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
            (DataType::U8, true, _) => (1, |b| f64::from(b[0]) / 255.0),
            (DataType::U16, true, _) => (2, |b| f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0),
            (DataType::I8, true, Components::Quantized) => {
                (1, |b| (f64::from(i8::from_le_bytes([b[0]])) / 127.0).max(-1.0))
            }
            (DataType::I16, true, Components::Quantized) => {
                (2, |b| (f64::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0))
            }
            (DataType::U8, false, Components::Quantized) => (1, |b| f64::from(b[0])),
            (DataType::U16, false, Components::Quantized) => (2, |b| f64::from(u16::from_le_bytes([b[0], b[1]]))),
            (DataType::I8, false, Components::Quantized) => (1, |b| f64::from(i8::from_le_bytes([b[0]]))),
            (DataType::I16, false, Components::Quantized) => (2, |b| f64::from(i16::from_le_bytes([b[0], b[1]]))),
            (data_type, normalized, _) => {
                let normalized = if normalized { "normalized" } else { "not normalized" };
                return Err(format!(
                    "accessor {index} has components of type {data_type:?} ({normalized}), which glint does not read here"
                ));
            }
        };
        if accessor.count() == 0 {
            return Ok(Vec::new());
        }
        let multiplicity = accessor.dimensions().multiplicity();
        let (bytes, stride) = self.accessor_bytes(accessor, size * multiplicity)?;
        let kept = multiplicity.min(N);
        Ok((0..accessor.count())
            .map(|i| {
                let element = &bytes[i * stride..];
                std::array::from_fn(|c| if c < kept { decode(&element[c * size..]) } else { 0.0 })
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

/// Warns once, naming the first, when materials emit light, which glint
/// does not render: a nonzero `emissiveFactor` or
/// `KHR_materials_emissive_strength`.
fn warn_emission(path: &Path, document: &::gltf::Document) {
    let emissive: Vec<(usize, String)> = document
        .materials()
        .filter_map(|m| {
            let mut what = Vec::new();
            let [r, g, b] = m.emissive_factor();
            if [r, g, b] != [0.0; 3] {
                what.push(format!("emissiveFactor [{r}, {g}, {b}]"));
            }
            if let Some(strength) = m.emissive_strength() {
                what.push(format!("KHR_materials_emissive_strength {strength}"));
            }
            let name = m.name().map_or(String::new(), |n| format!(" '{n}'"));
            (!what.is_empty()).then(|| (m.index().unwrap_or(0), format!("{name} ({})", what.join(", "))))
        })
        .collect();
    if let Some((index, first)) = emissive.first() {
        let more = match emissive.len() {
            1 => String::new(),
            2 => " and 1 other material".to_string(),
            n => format!(" and {} other materials", n - 1),
        };
        let verb = if emissive.len() == 1 { "emits" } else { "emit" };
        warn(path, &format!("material {index}{first}{more} {verb} light, which glint does not render"));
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
