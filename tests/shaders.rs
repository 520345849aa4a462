//! The program the renderer builds for each shipped scene, specialised to
//! the scene's shape kinds, parses and validates with naga as wgpu would
//! check it, and holds both entry points; the generated program matches its
//! snapshots byte for byte. No device needed.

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
    for path in shipped_scenes().into_iter().chain(common::bench_scenes()).chain(common::twin_scenes()) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let started = Instant::now();
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let data = SceneData::new(&scene);
        // The call GpuRenderer::for_scene and RayBatch::for_scene make
        let src = shader::source_for(&shader::ProgramKinds::of(&data));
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

/// The generated program, byte for byte, for two sets of shape kinds,
/// compared with the snapshots in `tests/data/shaders/`: every kind with
/// every kind walked (`all_kinds.wgsl`, which holds every generated piece:
/// each kind's test, the CSG leaves, the mesh walk and each kind's BVH walk)
/// and the kinds of `scenes/csg.toml` (`csg.wgsl`: some kinds absent, one
/// walked and the others not). A change to the generator or to a file in
/// `shaders/` shows up here as a diff to review. Run with
/// `GLINT_UPDATE_SNAPSHOTS=1` to rewrite the snapshots from the current code
/// instead of comparing, then review the diff before committing it.
#[test]
fn generated_programs_match_their_snapshots() {
    let csg = SceneData::new(&Scene::load(&common::scenes_dir().join("csg.toml")).unwrap_or_else(|e| panic!("{e}")));
    let cases = [
        ("all_kinds", shader::source_for(&shader::ProgramKinds::all())),
        ("csg", shader::source_for(&shader::ProgramKinds::of(&csg))),
    ];
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/shaders");
    let update = std::env::var("GLINT_UPDATE_SNAPSHOTS").is_ok_and(|v| v == "1");
    let mut stale = Vec::new();
    for (name, src) in cases {
        let path = dir.join(format!("{name}.wgsl"));
        if update {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &src).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            eprintln!("rewrote {}", path.display());
            continue;
        }
        let expected = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (run with GLINT_UPDATE_SNAPSHOTS=1 to write it)", path.display()));
        if src != expected {
            // The first line that differs, to start the review from
            let line = src
                .lines()
                .zip(expected.lines())
                .position(|(a, b)| a != b)
                .unwrap_or_else(|| src.lines().count().min(expected.lines().count()));
            stale.push(format!(
                "{}: differs from line {} (generated {:?}, snapshot {:?})",
                path.display(),
                line + 1,
                src.lines().nth(line).unwrap_or("<end>"),
                expected.lines().nth(line).unwrap_or("<end>")
            ));
        }
    }
    assert!(
        stale.is_empty(),
        "generated programs that differ from their snapshots (if the change is intended, rerun with \
         GLINT_UPDATE_SNAPSHOTS=1 and review the diff):\n{}",
        stale.join("\n")
    );
}
