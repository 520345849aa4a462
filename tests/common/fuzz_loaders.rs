//! The loaders the fuzz cases run through in this process, shared by
//! `tests/fuzz.rs` and `examples/fuzz.rs` (each includes this file by its
//! path): `glint::testing::fuzz` sits below the scene and mesh modules and
//! takes them as functions.

use std::path::Path;

use glint::mesh;
use glint::scene::build::{self, RenderOptions};
use glint::scene::model::{ModelOptions, SceneSource};
use glint::scene::Scene;
use glint::testing::fuzz::{Case, Loader, Target};

/// A scene case: parsed and validated, and built if it loads.
pub fn load_scene(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    let scene = Scene::parse(path, &text).map_err(|e| e.to_string())?;
    build::build(&scene, &RenderOptions::default());
    Ok(())
}

/// A mesh case: imported, its glTF cameras and lights read, and the scene
/// `glint render` builds around a model file loaded and built.
pub fn load_mesh(path: &Path, _: &[u8]) -> Result<(), String> {
    mesh::load(path).map_err(|e| e.to_string())?;
    if path.extension().is_some_and(|e| e == "gltf" || e == "glb") {
        mesh::gltf::load_extras(path, None).map_err(|e| e.to_string())?;
    }
    let options = ModelOptions { floor: true, camera: None, gltf_scene: None };
    let scene =
        SceneSource::new(&[path.to_path_buf()], options).and_then(|source| source.load()).map_err(|e| e.to_string())?;
    build::build(&scene, &RenderOptions::default());
    Ok(())
}

/// The loader of `case`.
pub fn loader(case: &Case) -> Loader {
    match case.target {
        Target::Scene => load_scene,
        Target::Mesh => load_mesh,
    }
}
