//! Scenes: the file format, its validation, and the build step that turns a
//! validated scene into the flat records both renderers read.
//!
//! Data flows one way: [`format::SceneFile`] (as written, with spans) ->
//! [`validate::validate`] -> [`Scene`] (meaningful, checked) ->
//! [`build::SceneData`] (the flat records both renderers read, built once
//! per scene) with a [`FrameRecord`](crate::shared::FrameRecord) per frame
//! (camera, image size, tile, samples). Nothing downstream of validation
//! re-checks the input.

pub mod build;
pub mod format;
pub mod model;
pub mod transform;
pub mod validate;

use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3, Vec3};

use crate::csg::CsgOp;
use crate::error::SceneError;
use crate::mesh::Mesh;
use crate::shapes::Shape;
pub use crate::shared::Material;

/// The deepest ray tree the renderers support: the size of the GPU's
/// explicit ray stack. `render.max_depth` above it is refused at load.
pub const MAX_TRACE_DEPTH: u32 = 16;

/// A validated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file it was loaded from.
    pub path: PathBuf,
    /// The camera and default image size.
    pub camera: Camera,
    /// Render settings.
    pub render: RenderSettings,
    /// The lights.
    pub lights: Vec<Light>,
    /// Materials, indexed by [`Object::material`].
    pub materials: Vec<Material>,
    /// The primitives placed on their own (including the children of a
    /// `union` at the top of a tree, which is the same as placing them
    /// separately).
    pub objects: Vec<Object>,
    /// The CSG trees.
    pub csg: Vec<CsgObject>,
    /// The meshes, each loaded once however many instances use it.
    pub meshes: Vec<SceneMesh>,
    /// The placed meshes.
    pub instances: Vec<MeshInstance>,
    /// The images the materials' image patterns read, each loaded once.
    pub images: Vec<TextureImage>,
    /// The environment image, if `render.environment` names one.
    pub environment: Option<EnvironmentImage>,
}

/// An equirectangular environment: linear radiance, rows from the top
/// (latitude 90 degrees) down, columns from longitude -180 degrees (see
/// `texture::environment_radiance`).
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentImage {
    /// The file it was read from.
    pub file: PathBuf,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Linear RGB radiance per texel, row-major.
    pub texels: Vec<Vec3>,
}

/// An image read for an image pattern.
#[derive(Debug, Clone, PartialEq)]
pub struct TextureImage {
    /// The file it was read from: the image file, or for an image embedded
    /// in a mesh file, that file.
    pub file: PathBuf,
    /// For an image embedded in a mesh file, its name there (`#image<N>`).
    pub embedded: Option<String>,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// The texels, rows from the top, sRGB-encoded RGBA8 packed in a u32
    /// each (red in the low byte), as the file stores them.
    pub texels: Vec<u32>,
}

/// A loaded mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneMesh {
    /// The file, or the generator and its parameters.
    pub source: String,
    /// The file it was read from (`None` for a generated mesh).
    pub file: Option<PathBuf>,
    /// The triangles.
    pub mesh: std::sync::Arc<Mesh>,
    /// Index in [`Scene::materials`] of the mesh's first material (its
    /// materials are appended there in order).
    pub material_base: u32,
}

/// A mesh placed in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshInstance {
    /// Index into [`Scene::meshes`].
    pub mesh: u32,
    /// Placement of the mesh's object space.
    pub world_from_object: DMat4,
    /// The material of every triangle; `None`: the mesh's own materials
    /// (the default material where the file gives none).
    pub material: Option<u32>,
}

/// A pinhole camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye point.
    pub position: DVec3,
    /// Point looked at.
    pub look_at: DVec3,
    /// Up direction.
    pub up: DVec3,
    /// Vertical field of view in degrees.
    pub fov_deg: f64,
    /// Default image width in pixels.
    pub width: u32,
    /// Default image height in pixels.
    pub height: u32,
    /// How rays leave the camera.
    pub projection: Projection,
    /// Diameter of the thin lens (0: a pinhole, everything sharp).
    pub aperture: f64,
    /// Distance of the plane in focus along the view direction; `None`:
    /// the distance to `look_at`.
    pub focal_distance: Option<f64>,
}

/// A camera's projection (see `scenes/README.md`, `[camera]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Perspective through a pinhole (or a thin lens), `fov` vertical.
    Pinhole,
    /// Parallel rays; the image is as tall as the pinhole's view at the
    /// `look_at` distance.
    Orthographic,
    /// The whole sphere of directions: longitude across, latitude up.
    Equirectangular,
    /// Angle off the view direction proportional to the distance from the
    /// image centre, up to half of this angle (degrees) at the edge of the
    /// circle inscribed in the image.
    Fisheye(f64),
}

/// `[render]` settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderSettings {
    /// Longest ray path; the primary ray is depth 1.
    pub max_depth: u32,
    /// Secondary rays whose weight (largest channel) falls below this are not traced.
    pub min_weight: f32,
    /// Radiance of rays that leave the scene.
    pub background: Vec3,
    /// Ambient light.
    pub ambient_light: Vec3,
    /// Whether shadow rays pass transparent surfaces, filtered by them.
    pub transparent_shadows: bool,
    /// Scale of the environment's radiance.
    pub environment_intensity: f32,
    /// Turn of the environment about +y, radians.
    pub environment_rotate: f64,
}

/// A light source. `radiance` is colour times intensity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Light {
    /// A point light.
    Point {
        /// Where it is.
        position: DVec3,
        /// Colour times intensity.
        radiance: Vec3,
        /// How it fades with distance.
        fade: Fade,
    },
    /// A spot light: a point light shining in a cone.
    Spot {
        /// Where it is.
        position: DVec3,
        /// Unit direction of the cone's axis, from the light.
        axis: DVec3,
        /// Half-angle of the fully lit cone, radians.
        radius: f64,
        /// Half-angle beyond which it gives no light, radians (at least `radius`).
        falloff: f64,
        /// Exponent of the cosine of the angle off the axis that further
        /// narrows the beam (0: none).
        tightness: f32,
        /// Colour times intensity.
        radiance: Vec3,
        /// How it fades with distance.
        fade: Fade,
    },
    /// A rectangular area light, lighting both its sides.
    Rect {
        /// Its centre.
        center: DVec3,
        /// One edge, the full length across.
        axis1: DVec3,
        /// The other edge.
        axis2: DVec3,
        /// Strata of shadow rays along `axis1` and `axis2`.
        samples: [u32; 2],
        /// Colour times intensity, shared by its shadow rays.
        radiance: Vec3,
    },
    /// A spherical area light.
    Sphere {
        /// Its centre.
        center: DVec3,
        /// Its radius.
        radius: f64,
        /// Strata of shadow rays across its disk: radially and around.
        samples: [u32; 2],
        /// Colour times intensity, shared by its shadow rays.
        radiance: Vec3,
    },
    /// A light at infinity.
    Directional {
        /// Unit direction the light travels in.
        direction: DVec3,
        /// Colour times intensity.
        radiance: Vec3,
    },
}

/// Distance attenuation of a point or spot light, as POV-Ray's
/// `fade_distance` and `fade_power`: the light is scaled by
/// `2 / (1 + (d / distance)^power)` at distance `d` (1 at `distance`);
/// `power = 0` is no fading.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Fade {
    /// The distance at which the light has its full intensity.
    pub distance: f32,
    /// 1 linear, 2 quadratic (physical), 0 none.
    pub power: f32,
}

/// A primitive placed in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// The canonical shape.
    pub shape: Shape,
    /// Index into [`Scene::materials`].
    pub material: u32,
    /// Placement of the canonical shape.
    pub world_from_object: DMat4,
    /// The placement the shape's own keys give (before the `transform`
    /// list): object space to the model space colour patterns are
    /// evaluated in.
    pub model_from_object: DMat4,
}

/// A CSG tree placed in the world, its leaves placed and with their
/// materials resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct CsgObject {
    /// The label errors and statistics use.
    pub label: String,
    /// The root node.
    pub root: CsgNode,
}

/// A node of a CSG tree.
#[derive(Debug, Clone, PartialEq)]
pub enum CsgNode {
    /// A closed primitive, with the transforms of the nodes above composed
    /// into its placement.
    Leaf(Box<Object>),
    /// An operation over two or more children.
    Node {
        /// The operation.
        op: CsgOp,
        /// The operands, in order.
        children: Vec<CsgNode>,
    },
}

impl Scene {
    /// The files the scene was read from: the scene file, then each mesh
    /// file (what a viewer watches for changes).
    pub fn files(&self) -> Vec<PathBuf> {
        let mut files = vec![self.path.clone()];
        files.extend(self.meshes.iter().filter_map(|m| m.file.clone()));
        files.extend(self.images.iter().map(|i| i.file.clone()));
        files.extend(self.environment.iter().map(|e| e.file.clone()));
        files
    }

    /// Reads, parses and validates the scene file at `path`.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let source = std::fs::read_to_string(path)
            .map_err(|e| SceneError::at(path, "", None, format!("cannot read scene file: {e}")).caused_by(e))?;
        Scene::parse(path, &source)
    }

    /// Parses and validates `source`, reporting errors against `path`.
    pub fn parse(path: &Path, source: &str) -> Result<Scene, SceneError> {
        Scene::parse_with_meshes(path, source, Vec::new())
    }

    /// [`Scene::parse`], with the mesh files of `meshes` already loaded
    /// (each with the glTF scene it was loaded for, if one was picked): a
    /// mesh object naming one of them takes it rather than reading the file
    /// again (see [`model`]).
    pub fn parse_with_meshes(
        path: &Path,
        source: &str,
        meshes: Vec<(PathBuf, Option<usize>, Mesh)>,
    ) -> Result<Scene, SceneError> {
        let file: format::SceneFile = toml::from_str(source).map_err(|e| {
            let message = e.message().trim().replace('\n', " ");
            SceneError::at(path, source, e.span().map(|s| s.start), message).caused_by(e)
        })?;
        validate::validate_with_meshes(path, source, file, meshes)
    }
}
