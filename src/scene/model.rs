//! A model file as a scene: `glint render model.glb` and `glint view a.obj
//! b.ply` build a scene around the models, so a person with a model file
//! can look at it without writing a scene first.
//!
//! The scene is written as scene-file text ([`ModelScene::toml`], what
//! `--print-scene` prints) and loaded like any scene file, the meshes
//! already read for framing handed over rather than read twice. The rules:
//!
//! - **Placement.** Every model at its file's own coordinates (the parts of
//!   an assembly stay in place), with its own materials; +y is up, as in
//!   glTF and most OBJ exporters.
//! - **Framing.** The bounding sphere of all the models (the sphere around
//!   their bounding box: centre `c`, radius `r`, half its diagonal) fills
//!   the narrower of the two fields of view (40° vertical, 1280x720) with a
//!   5% margin, seen from a three-quarter view: from 35° right of the +z
//!   axis (the front of a glTF model) and 25° above the horizon, looking at
//!   `c`. [`frame_camera`] is the rule, which the viewer's F key applies to
//!   the current view direction.
//! - **Lights.** A key, a fill and a rim light placed around the view at 4
//!   r from `c` (the key 45° to the camera's left and 45° up, warm; the
//!   fill 60° to the right and 15° up, cool and weaker; the rim behind the
//!   model and 50° up), with the default ambient light (1, which a
//!   material scales by its `ambient`). A glTF file's
//!   `KHR_lights_punctual` lights replace the rig when it has any.
//! - **Floor.** A plane just under the model (`r / 500` below its lowest
//!   point), light grey with a 12% reflection; `--no-floor` leaves it out.
//! - **Camera.** A glTF file's own camera when it has one (`--camera N`
//!   picks among several; the first otherwise).
//! - **Render.** `max_depth` 6, a pale grey-blue background.

use std::path::{Path, PathBuf};

use glam::{DVec3, Vec3};

use super::Scene;
use crate::error::{Error, SceneError};
use crate::math::Aabb;
use crate::mesh::gltf::{self, GltfCamera, GltfLight, GltfLightKind, GltfProjection};
use crate::mesh::{self, Mesh};
use crate::scene::validate::MAX_IMAGE_SIDE;

/// The extensions of the model files glint opens as scenes (any case).
pub const MODEL_EXTENSIONS: [&str; 4] = ["obj", "gltf", "glb", "ply"];

/// The vertical field of view of a framed model, degrees.
pub const FRAME_FOV: f64 = 40.0;

/// The image size of a model scene without a file camera's aspect ratio.
pub const FRAME_SIZE: (u32, u32) = (1280, 720);

/// The view direction of a framed model: from the model's centre towards
/// the camera, 35° right of +z and 25° up.
pub fn three_quarter_direction() -> DVec3 {
    let (azimuth, elevation) = (35f64.to_radians(), 25f64.to_radians());
    DVec3::new(azimuth.sin() * elevation.cos(), elevation.sin(), azimuth.cos() * elevation.cos())
}

/// Whether `path` names a model file (by its extension) rather than a
/// scene file.
pub fn is_model(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| MODEL_EXTENSIONS.iter().any(|m| e.eq_ignore_ascii_case(m)))
}

/// How a model scene is built.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelOptions {
    /// Put a floor under the model.
    pub floor: bool,
    /// Which of a glTF file's cameras to use (the first when `None`).
    pub camera: Option<usize>,
    /// Which of a glTF file's scenes to show (its default when `None`).
    pub gltf_scene: Option<usize>,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions { floor: true, camera: None, gltf_scene: None }
    }
}

/// A scene built around model files.
#[derive(Debug, Clone)]
pub struct ModelScene {
    /// The scene as scene-file text.
    pub toml: String,
    /// The scene itself.
    pub scene: Scene,
}

/// What a render or a window shows: a scene file, or model files with the
/// scene built around them.
#[derive(Debug, Clone, PartialEq)]
pub enum SceneSource {
    /// A scene file.
    File(PathBuf),
    /// One or more model files.
    Models {
        /// The files, as given.
        files: Vec<PathBuf>,
        /// How the scene is built.
        options: ModelOptions,
    },
}

impl SceneSource {
    /// The source of `paths`: one scene file, or one or more model files
    /// (a usage error for anything else).
    pub fn new(paths: &[PathBuf], options: ModelOptions) -> Result<SceneSource, Error> {
        match paths {
            [] => Err(Error::usage("no scene or model file given")),
            [one] if !is_model(one) => Ok(SceneSource::File(one.clone())),
            many => {
                if let Some(other) = many.iter().find(|p| !is_model(p)) {
                    return Err(Error::usage(format!(
                        "{}: give one scene file, or model files (.obj, .gltf, .glb, .ply) only",
                        other.display()
                    )));
                }
                Ok(SceneSource::Models { files: many.to_vec(), options })
            }
        }
    }

    /// The first file: the scene file, or the first model (whose stem
    /// names default outputs and screenshots).
    pub fn path(&self) -> &Path {
        match self {
            SceneSource::File(path) => path,
            SceneSource::Models { files, .. } => &files[0],
        }
    }

    /// Reads the scene.
    pub fn load(&self) -> Result<Scene, Error> {
        match self {
            SceneSource::File(path) => Ok(Scene::load(path)?),
            SceneSource::Models { files, options } => Ok(model_scene(files, options)?.scene),
        }
    }
}

/// The camera that frames a sphere of centre `centre` and radius `radius`
/// seen along `-toward` (the unit direction from the centre to the eye)
/// with `up`: at the distance where the sphere fills the narrower of the
/// two fields of view of a `fov_deg` vertical field at `aspect` (width /
/// height), with a 5% margin. Returns the eye point and the point looked at.
pub fn frame_camera(centre: DVec3, radius: f64, toward: DVec3, fov_deg: f64, aspect: f64) -> (DVec3, DVec3) {
    let half_v = (fov_deg.to_radians() / 2.0).clamp(1e-3, 1.5);
    let half_h = (half_v.tan() * aspect.max(1e-3)).atan();
    let half = half_v.min(half_h);
    let radius = if radius > 0.0 && radius.is_finite() { radius } else { 1.0 };
    let distance = 1.05 * radius / half.sin();
    (centre + toward.normalize_or(DVec3::Z) * distance, centre)
}

/// The bounding sphere of `bounds` (the sphere around the box): its centre
/// and radius (half the diagonal; 1 for an empty or flat-to-a-point box).
pub fn bounding_sphere(bounds: &Aabb) -> (DVec3, f64) {
    let (lo, hi) = (bounds.min.as_dvec3(), bounds.max.as_dvec3());
    if !(lo.is_finite() && hi.is_finite()) || lo.cmpgt(hi).any() {
        return (DVec3::ZERO, 1.0);
    }
    let radius = 0.5 * (hi - lo).length();
    ((lo + hi) / 2.0, if radius > 0.0 { radius } else { 1.0 })
}

/// Whether `path` names a glTF file (`.gltf` or `.glb`, any case).
fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// A mesh error as the one-line error of a model scene: the importer's.
fn mesh_error(e: mesh::MeshError) -> Error {
    Error::Scene(SceneError::at(&e.path, "", None, e.message.clone()).caused_by(e))
}

/// Builds the scene around the model files `files` (see the module docs).
/// A file that cannot be read is the importer's one-line error; a glTF
/// camera or scene that is not there, a usage error.
pub fn model_scene(files: &[PathBuf], options: &ModelOptions) -> Result<ModelScene, Error> {
    let first_gltf = files.iter().find(|f| is_gltf(f));
    if first_gltf.is_none() && (options.camera.is_some() || options.gltf_scene.is_some()) {
        return Err(Error::usage(
            "--camera and --scene pick a glTF file's camera and scene: give a .gltf or .glb file",
        ));
    }
    // Read every model once, for its bounds (and then for the scene)
    let mut meshes = Vec::with_capacity(files.len());
    let mut bounds = Aabb::EMPTY;
    for file in files {
        let scene = if is_gltf(file) { options.gltf_scene } else { None };
        let mesh = mesh::load_with(file, &mesh::LoadOptions { gltf_scene: scene }).map_err(mesh_error)?;
        let (lo, hi) = mesh.bounds();
        bounds = bounds.union(&Aabb::new(lo, hi));
        meshes.push((file.clone(), scene, mesh));
    }
    // The first glTF file's cameras and lights
    let extras = match first_gltf {
        Some(file) => Some(gltf::load_extras(file, options.gltf_scene).map_err(mesh_error)?),
        None => None,
    };
    let camera = match (&extras, options.camera) {
        (Some(x), Some(n)) if n >= x.cameras.len() => {
            let file = first_gltf.map(|f| f.display().to_string()).unwrap_or_default();
            return Err(Error::usage(format!(
                "--camera {n}: {file} has {} cameras{}",
                x.cameras.len(),
                if x.cameras.is_empty() { String::new() } else { format!(" (0 to {})", x.cameras.len() - 1) }
            )));
        }
        (Some(x), n) => x.cameras.get(n.unwrap_or(0)),
        (None, _) => None,
    };
    let lights = extras.as_ref().map_or(&[][..], |x| x.lights.as_slice());
    let toml = model_scene_text(files, &meshes, &bounds, options, camera, lights);
    let path = scene_path(&files[0]);
    let scene = Scene::parse_with_meshes(&path, &toml, meshes)?;
    Ok(ModelScene { toml, scene })
}

/// The path a model scene is reported under: the first model's stem with
/// `.toml`, in the current folder (where the models' paths, as given, are
/// relative to).
fn scene_path(first: &Path) -> PathBuf {
    let mut name = first.file_stem().map(|s| s.to_os_string()).unwrap_or_else(|| "model".into());
    name.push(".toml");
    PathBuf::from(name)
}

/// A number for scene text: six significant digits, enough for placement.
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return "0.0".to_owned();
    }
    #[expect(clippy::cast_possible_truncation, reason = "a decimal exponent of a finite f64 fits an i32")]
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = usize::try_from((5 - magnitude).clamp(1, 12)).unwrap_or(1);
    let text = format!("{x:.decimals$}");
    // Trim trailing zeros, keeping one decimal
    let trimmed = text.trim_end_matches('0');
    if trimmed.ends_with('.') {
        format!("{trimmed}0")
    } else {
        trimmed.to_owned()
    }
}

/// `[x, y, z]` for scene text.
fn vec3(v: DVec3) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// A colour for scene text.
fn color(c: Vec3) -> String {
    vec3(c.as_dvec3())
}

/// A quoted string for scene text.
fn quoted(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

/// The `[camera]` table of a glTF camera, for a model whose bounding
/// sphere is `centre`, `radius`.
fn file_camera(camera: &GltfCamera, centre: DVec3, radius: f64) -> String {
    let m = camera.world_from_camera;
    let eye = m.transform_point3(DVec3::ZERO);
    let forward = m.transform_vector3(-DVec3::Z).normalize_or(-DVec3::Z);
    let up = m.transform_vector3(DVec3::Y).normalize_or(DVec3::Y);
    // Look at the point level with the model's centre along the view
    let distance = (centre - eye).dot(forward).max(radius * 1e-3).max(1e-6);
    let look_at = eye + forward * distance;
    let (fov, aspect, projection) = match camera.projection {
        GltfProjection::Perspective { yfov, aspect_ratio } => (yfov.to_degrees(), aspect_ratio, ""),
        // The orthographic view is as tall as the pinhole's at the look-at distance
        GltfProjection::Orthographic { xmag, ymag } => (
            2.0 * (ymag.abs() / distance).atan().to_degrees(),
            (ymag != 0.0).then(|| (xmag / ymag).abs()),
            "projection = \"orthographic\"\n",
        ),
    };
    let (width, height) = match aspect {
        Some(a) if a.is_finite() && a > 0.0 => {
            // FRAME_SIZE's height, the file's aspect ratio
            let height = FRAME_SIZE.1;
            let width = (f64::from(height) * a).round().clamp(1.0, f64::from(MAX_IMAGE_SIDE));
            #[expect(clippy::cast_possible_truncation, reason = "clamped to 1..=MAX_IMAGE_SIDE")]
            let width = width as u32;
            (width, height)
        }
        _ => FRAME_SIZE,
    };
    let name = if camera.name.is_empty() { String::new() } else { format!(" `{}`", camera.name) };
    format!(
        "[camera]\n# The file's camera{name}\nposition = {}\nlook_at = {}\nup = {}\nfov = {}\n{projection}width = {width}\nheight = {height}\n\n",
        vec3(eye),
        vec3(look_at),
        vec3(up),
        num(fov.clamp(1e-3, 179.0))
    )
}

/// The `[[light]]` tables of a glTF file's lights, for a model whose
/// bounding sphere is `centre`, `radius`: their colours, cones and
/// directions as the file gives them, and their strengths in the ratio in
/// which they light the model's centre (intensity over squared distance for
/// point and spot lights, lux for directional ones), the strongest 0.9:
/// glint's point lights do not fade with distance.
fn file_lights(lights: &[GltfLight], centre: DVec3, radius: f64) -> String {
    let at_centre = |l: &GltfLight| match l.kind {
        GltfLightKind::Directional => l.intensity,
        _ => l.intensity / (centre - l.position).length_squared().max((1e-2 * radius).powi(2)),
    };
    let strongest = lights.iter().map(at_centre).fold(0.0, f64::max);
    let scale = if strongest > 0.0 { 0.9 / strongest } else { 0.0 };
    let mut s = String::new();
    for l in lights {
        let name = if l.name.is_empty() { String::new() } else { format!(" `{}`", l.name) };
        let color = format!("color = {}\nintensity = {}\n", vec3(l.color.max(DVec3::ZERO)), num(at_centre(l) * scale));
        let direction = l.direction.normalize_or(-DVec3::Y);
        s += &match l.kind {
            GltfLightKind::Point => {
                format!("[[light]]  # the file's point light{name}\nposition = {}\n{color}\n", vec3(l.position))
            }
            GltfLightKind::Directional => {
                format!("[[light]]  # the file's directional light{name}\ndirection = {}\n{color}\n", vec3(direction))
            }
            GltfLightKind::Spot { inner_cone_angle, outer_cone_angle } => {
                let falloff = outer_cone_angle.to_degrees().clamp(0.0, 90.0);
                let radius = inner_cone_angle.to_degrees().clamp(0.0, falloff);
                format!(
                    "[[light]]  # the file's spot light{name}\ntype = \"spot\"\nposition = {}\npoint_at = {}\nradius = {}\nfalloff = {}\n{color}\n",
                    vec3(l.position),
                    vec3(l.position + direction),
                    num(radius),
                    num(falloff)
                )
            }
        };
    }
    s
}

/// The key, fill and rim lights around the view from `eye` to `look_at`
/// of a model whose bounding sphere is `centre`, `radius`.
fn light_rig(eye: DVec3, look_at: DVec3, centre: DVec3, radius: f64) -> String {
    let forward = (look_at - eye).normalize();
    let right = forward.cross(DVec3::Y).normalize_or(DVec3::X);
    let around = |azimuth_deg: f64, elevation_deg: f64| {
        // The direction from the centre, turned from the camera's side by the azimuth (positive: to the right)
        let (a, e) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        let back = -forward.with_y(0.0).normalize_or(DVec3::Z);
        let horizontal = back * a.cos() + right * a.sin();
        centre + (horizontal * e.cos() + DVec3::Y * e.sin()) * 4.0 * radius
    };
    let mut s = String::new();
    for (what, azimuth, elevation, tint, intensity) in [
        ("key light, left of the camera", -45.0, 45.0, Vec3::new(1.0, 0.96, 0.9), 0.75),
        ("fill light, right of the camera", 60.0, 15.0, Vec3::new(0.85, 0.9, 1.0), 0.3),
        ("rim light, behind the model", 180.0, 50.0, Vec3::ONE, 0.45),
    ] {
        s += &format!(
            "[[light]]  # {what}\nposition = {}\ncolor = {}\nintensity = {}\n\n",
            vec3(around(azimuth, elevation)),
            color(tint),
            num(intensity)
        );
    }
    s
}

/// The scene text for the models `files` (loaded as `meshes`) whose bounds
/// together are `bounds`, with a glTF file's camera and lights if it has
/// them.
fn model_scene_text(
    files: &[PathBuf],
    meshes: &[(PathBuf, Option<usize>, Mesh)],
    bounds: &Aabb,
    options: &ModelOptions,
    camera: Option<&GltfCamera>,
    lights: &[GltfLight],
) -> String {
    let (centre, radius) = bounding_sphere(bounds);
    let (width, height) = FRAME_SIZE;
    let aspect = f64::from(width) / f64::from(height);
    let toward = three_quarter_direction();
    // A speck (or one far from the origin) is framed as a sphere big enough
    // that the eye stays apart from the centre in the six digits `num`
    // writes, and by more than validation's 1e-12
    let framed = radius.max(1e-4 * centre.abs().max_element()).max(1e-6);
    let (eye, look_at) = frame_camera(centre, framed, toward, FRAME_FOV, aspect);
    let names: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    let triangles: usize = meshes.iter().map(|m| m.2.triangles.len()).sum();
    let mut s = String::new();
    s += &format!("# A scene around {} (written by glint: edit it freely).\n", names.join(", "));
    s += &format!(
        "# {triangles} triangles; their bounding sphere: centre {}, radius {}.\n\n",
        vec3(centre),
        num(radius)
    );

    match camera {
        Some(camera) => s += &file_camera(camera, centre, radius),
        None => {
            s += "[camera]\n# A three-quarter view that fits the bounding sphere\n";
            s += &format!(
                "position = {}\nlook_at = {}\nfov = {}\nwidth = {width}\nheight = {height}\n\n",
                vec3(eye),
                vec3(look_at),
                num(FRAME_FOV)
            );
        }
    }
    s += "[render]\nmax_depth = 6\nbackground = [0.62, 0.66, 0.72]\nambient_light = 1.0\n\n";
    if lights.is_empty() {
        s += &light_rig(eye, look_at, centre, framed);
    } else {
        s += &file_lights(lights, centre, radius);
    }

    if options.floor {
        let y = f64::from(bounds.min.y) - radius / 500.0;
        s += "[[object]]\nname = \"floor\"\ntype = \"plane\"\n";
        s += &format!("distance = {}\nmaterial = {{ color = 0.7, specular = 0.1, reflection = 0.12 }}\n\n", num(y));
    }
    for ((file, scene, _), name) in meshes.iter().zip(&names) {
        let label = file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| name.clone());
        s += &format!("[[object]]\nname = {}\ntype = \"mesh\"\nfile = {}\n", quoted(&label), quoted(name));
        if let Some(n) = scene {
            s += &format!("scene = {n}\n");
        }
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_short_and_round_trip_closely() {
        for x in [0.0, 1.0, -2.5, 1234.5678, 1.0e-7, 3.0e9, 0.1 + 0.2] {
            let text = num(x);
            let back: f64 = text.parse().unwrap();
            assert!((back - x).abs() <= 1e-5 * x.abs().max(1e-300), "{x} -> {text}");
            assert!(text.len() <= 14, "{x} -> {text}");
        }
    }

    #[test]
    fn the_framed_sphere_touches_the_narrower_field() {
        let (eye, at) = frame_camera(DVec3::new(1.0, 2.0, 3.0), 2.0, DVec3::Z, 40.0, 16.0 / 9.0);
        let distance = (eye - at).length();
        // The sphere's angular radius is the vertical half-field (narrower at 16:9), less the margin
        let seen = (2.0 / distance).asin().to_degrees();
        assert!((seen - 20f64.to_radians().sin().asin().to_degrees() / 1.0).abs() < 1.5, "{seen}");
        assert!(seen < 20.0);
        // Portrait: the horizontal field is the narrower one
        let (eye, at) = frame_camera(DVec3::ZERO, 1.0, DVec3::Z, 40.0, 0.5);
        let half_h = (20f64.to_radians().tan() * 0.5).atan();
        assert!(((1.0 / (eye - at).length()).asin() - half_h / 1.0).abs() < 0.05 * half_h);
    }

    #[test]
    fn one_scene_file_or_models_only() {
        let p = |s: &str| PathBuf::from(s);
        assert!(matches!(SceneSource::new(&[p("a.toml")], ModelOptions::default()), Ok(SceneSource::File(_))));
        assert!(matches!(
            SceneSource::new(&[p("a.OBJ"), p("b.glb")], ModelOptions::default()),
            Ok(SceneSource::Models { .. })
        ));
        assert!(SceneSource::new(&[p("a.obj"), p("b.toml")], ModelOptions::default()).is_err());
        assert!(SceneSource::new(&[p("a.toml"), p("b.toml")], ModelOptions::default()).is_err());
        assert!(SceneSource::new(&[], ModelOptions::default()).is_err());
    }
}
