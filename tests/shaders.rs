//! The program the renderer builds for each shipped scene, specialised to
//! the scene's shape kinds, parses and validates with naga as wgpu would
//! check it, and holds both entry points. No device needed.

mod common;

use std::time::Instant;

use common::shipped_scenes;
use glint::gpu::shader;
use glint::scene::build::SceneData;
use glint::scene::Scene;

/// What naga may assume: the renderer asks for no device features
/// (`gpu::context`), so wgpu grants none of the capabilities they bring,
/// and the few it derives from downlevel flags vary with the adapter.
fn capabilities() -> naga::valid::Capabilities {
    naga::valid::Capabilities::empty()
}

#[test]
fn every_shipped_scene_program_validates() {
    let mut failures = Vec::new();
    for path in shipped_scenes() {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let started = Instant::now();
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let data = SceneData::new(&scene);
        // The call GpuRenderer::for_scene and RayBatch::for_scene make
        let src = shader::source_for(&data.kinds(), &data.walked_kinds());
        let built = started.elapsed();
        let mut options = naga::front::wgsl::Options::new();
        options.capabilities = capabilities();
        let module = match naga::front::wgsl::Frontend::new_with_options(options).parse(&src) {
            Ok(m) => m,
            Err(e) => {
                failures.push(format!("{name}: {}", e.emit_to_string(&src)));
                continue;
            }
        };
        if let Err(e) =
            naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities()).validate(&module)
        {
            failures.push(format!("{name}: {}", e.emit_to_string(&src)));
            continue;
        }
        for entry in [shader::ENTRY_POINT, shader::RAY_BATCH_ENTRY_POINT] {
            if !module.entry_points.iter().any(|e| e.name == entry) {
                failures.push(format!("{name}: the program has no entry point {entry}"));
            }
        }
        eprintln!(
            "{name}: kinds {:?}, walked {:?}: scene built in {:.2?}, program validated in {:.2?}",
            data.kinds(),
            data.walked_kinds(),
            built,
            started.elapsed() - built
        );
    }
    assert!(failures.is_empty(), "programs that do not validate:\n{}", failures.join("\n"));
}
