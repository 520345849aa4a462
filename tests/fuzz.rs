//! Structured fuzzing of the scene loader and the mesh importers, seeded
//! and bounded (`glint::testing::fuzz` makes the cases and runs them;
//! `cargo run --release --example fuzz -- --minutes N` runs the same
//! generators for longer).
//!
//! In this process (the loaders of `common/fuzz_loaders.rs`): every case
//! loads or is refused with one line naming its file, never panics and
//! answers within [`LIMIT`]. Scenes go through `Scene::parse` and, when
//! they load, the build of their records; meshes through `mesh::load`, a
//! glTF file's cameras and lights, and the scene built around a model file
//! as `glint render model.obj` builds it; patch files through a scene.
//! Through the binary: `glint render --cpu` on a 16 x 16 image exits with
//! 0 or 2 within [`BINARY_LIMIT`], an error is one `error: ` line, and an
//! error leaves no image nor temporary file behind. Each test prints its
//! count of cases and their outcomes (run with `--nocapture` to see them).
//! A case that aborts the test process (a failed allocation, a stack
//! overflow) leaves `running.txt` naming it, and its files, in its
//! workspace, `glint-fuzz-<test>-<process>-<n>` in the temporary folder.
//!
//! The regression tests at the end each name a case the fuzzing found.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glint::mesh;
use glint::scene::model::{ModelOptions, SceneSource};
use glint::scene::Scene;
use glint::testing::fuzz::mesh::MeshFuzzer;
use glint::testing::fuzz::scene::SceneFuzzer;
use glint::testing::fuzz::{self, case_rng, with_stack, Case, Tally, Workspace};
use glint::testing::Scratch;

#[path = "common/fuzz_loaders.rs"]
mod loaders;
use loaders::loader;

/// The seed of every stream here.
const SEED: u32 = 1;

/// Scene cases run in this process.
const SCENE_CASES: u64 = 3000;

/// Mesh cases run in this process.
const MESH_CASES: u64 = 5000;

/// Cases (half scenes, half meshes) run through the binary.
const BINARY_CASES: u64 = 400;

/// How long one case may take in this process.
const LIMIT: Duration = Duration::from_secs(10);

/// How long one run of the binary may take.
const BINARY_LIMIT: Duration = Duration::from_secs(20);

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `count` cases made by `make` through `run`, printing the tally;
/// stops at the first case that gives no answer (it keeps running).
fn fuzz_cases(
    what: &str,
    count: u64,
    make: impl Fn(u64) -> Case + Sync,
    run: impl Fn(&Case) -> Result<fuzz::Outcome, String> + Sync,
) -> Tally {
    let start = Instant::now();
    let tally = with_stack(|| {
        let mut tally = Tally::default();
        for i in 0..count {
            let case = make(i);
            let t = Instant::now();
            let verdict = run(&case);
            let hung = matches!(&verdict, Err(e) if e.starts_with("no answer"));
            tally.add(&case, verdict, t.elapsed().as_secs_f64());
            if hung {
                break;
            }
        }
        tally
    });
    eprintln!("{what}: {tally} in {:.1} s", start.elapsed().as_secs_f64());
    tally
}

/// Fails with every failing case, after saying where they were kept.
fn assert_no_failures(what: &str, tally: &Tally) {
    if tally.failures.is_empty() {
        return;
    }
    let kept = std::env::temp_dir().join(format!("glint-fuzz-failures-{}", std::process::id()));
    for (n, (case, _)) in tally.failures.iter().enumerate() {
        let _ = case.save(&kept.join(format!("{what}-{n}")));
    }
    panic!(
        "{} of {} {what} cases failed (kept in {}):\n{}",
        tally.failures.len(),
        tally.cases,
        kept.display(),
        tally.failure_lines()
    );
}

#[test]
fn scene_cases_load_or_refuse_in_one_line() {
    let scratch = Scratch::new("fuzz-scenes");
    let ws = Workspace::new(scratch.path(), repo()).unwrap();
    let fuzzer = SceneFuzzer::new(repo()).unwrap();
    let tally = fuzz_cases(
        "scene",
        SCENE_CASES,
        |i| fuzzer.case(&mut case_rng(SEED, i), &format!("scene case {i}"), false),
        |case| fuzz::run_in_process(&ws, case, loader(case), LIMIT),
    );
    assert_no_failures("scene", &tally);
    assert!(tally.loaded > 0 && tally.refused > 0, "{tally}");
}

#[test]
fn mesh_cases_load_or_refuse_in_one_line() {
    let scratch = Scratch::new("fuzz-meshes");
    let ws = Workspace::new(scratch.path(), repo()).unwrap();
    let fuzzer = MeshFuzzer::new(repo()).unwrap();
    let tally = fuzz_cases(
        "mesh",
        MESH_CASES,
        |i| fuzzer.case(&mut case_rng(SEED, i), &format!("mesh case {i}")),
        |case| fuzz::run_in_process(&ws, case, loader(case), LIMIT),
    );
    assert_no_failures("mesh", &tally);
    assert!(tally.loaded > 0 && tally.refused > 0, "{tally}");
}

#[test]
fn binary_renders_or_exits_2_with_one_line_and_no_file() {
    let scratch = Scratch::new("fuzz-binary");
    let ws = Workspace::new(scratch.path(), repo()).unwrap();
    let scenes = SceneFuzzer::new(repo()).unwrap();
    let meshes = MeshFuzzer::new(repo()).unwrap();
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_glint"));
    let tally = fuzz_cases(
        "binary",
        BINARY_CASES,
        |i| {
            let mut rng = case_rng(SEED ^ 0xb1, i);
            if i % 2 == 0 {
                scenes.case(&mut rng, &format!("binary scene case {i}"), true)
            } else {
                meshes.case(&mut rng, &format!("binary mesh case {i}"))
            }
        },
        |case| fuzz::run_binary(&ws, case, &exe, BINARY_LIMIT),
    );
    assert_no_failures("binary", &tally);
    assert!(tally.loaded > 0 && tally.refused > 0, "{tally}");
}

// Each test below is a case the fuzzing found, made small

/// An error that quotes a type, a key or a name with a line break in it
/// stays on one line, the break written `\n` (found as an object's `type`
/// replaced by a string with a newline: a two-line `unknown object type`),
/// in the library's message and on the binary's stderr.
#[test]
fn an_error_quoting_a_line_break_is_one_line() {
    let scratch = Scratch::new("fuzz-line-break");
    let ws = Workspace::new(scratch.path(), repo()).unwrap();
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_glint"));
    for object in [
        "type = \"line one\\nline two\"",
        "type = \"sphere\"\n\"a\\nb\" = 1",
        "type = \"sphere\"\nname = \"a\\r\\nb\"\nmaterial = \"missing\"",
        "type = \"mesh\"\nfile = \"no\\nsuch.obj\"",
    ] {
        let text = format!("[camera]\nposition = [0, 0, -5]\nlook_at = [0, 0, 0]\nfov = 40\n\n[[object]]\n{object}\n");
        let e = Scene::parse(Path::new("scene.toml"), &text).unwrap_err().to_string();
        assert!(!e.contains(['\n', '\r']), "{e:?}");
        assert!(e.starts_with("scene.toml:") && e.contains("\\n"), "{e}");
        let case = Case {
            target: fuzz::Target::Scene,
            label: object.to_string(),
            dir: PathBuf::from("scenes"),
            files: vec![(fuzz::scene::CASE_FILE.to_string(), text.into_bytes())],
        };
        assert_eq!(fuzz::run_binary(&ws, &case, &exe, BINARY_LIMIT), Ok(fuzz::Outcome::Refused), "{object}");
    }
}

/// A GLB header giving a length shorter than the header itself is refused
/// (found as the length field set to 0, 3 or 7: the glTF crate took the
/// header's 12 bytes from it unchecked, and panicked on the overflow in
/// builds with overflow checks).
#[test]
fn a_glb_length_shorter_than_its_header_is_refused() {
    let scratch = Scratch::new("fuzz-glb-length");
    let mut bytes = std::fs::read(repo().join("tests/data/meshes/hierarchy.glb")).unwrap();
    let path = scratch.join("short.glb");
    for length in [0u32, 3, 11] {
        bytes[8..12].copy_from_slice(&length.to_le_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let e = mesh::load(&path).unwrap_err().to_string();
        assert!(e.contains(&format!("a length of {length} bytes")), "{e}");
    }
}

/// A PLY header declaring a second `vertex` element is refused at its line
/// (found as an inserted `element vertex 2147483648` line: the second
/// element's vertices were read by the first's layout, past the end of
/// their values).
#[test]
fn a_second_ply_vertex_element_is_refused() {
    let scratch = Scratch::new("fuzz-ply-vertex");
    let path = scratch.join("two.ply");
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
               element vertex 1\nproperty float x\nelement face 1\nproperty list uchar int vertex_indices\n\
               end_header\n0 0 0\n1 0 0\n0 1 0\n0\n3 0 1 2\n";
    std::fs::write(&path, ply).unwrap();
    let e = mesh::load(&path).unwrap_err().to_string();
    assert!(e.contains("line 7: a second 'vertex' element"), "{e}");
}

/// A model far smaller than its distance from the origin, or smaller than
/// a millionth of a unit, is framed (found as a binary PLY body shifted by
/// a byte, its coordinates near 1e-33: the scene built around it wrote
/// `position` and `look_at` equal in its six digits, and failed to load).
#[test]
fn a_speck_of_a_model_is_framed() {
    let scratch = Scratch::new("fuzz-speck");
    for (offset, size) in [(0.0, 1e-7), (0.0, 1e-33), (1000.0, 1e-3)] {
        let path = scratch.join("speck.obj");
        let v = |x: f64, y: f64| format!("v {} {} {offset}\n", offset + x, offset + y);
        std::fs::write(&path, v(0.0, 0.0) + &v(size, 0.0) + &v(0.0, size) + "f 1 2 3\n").unwrap();
        let options = ModelOptions { floor: true, camera: None, gltf_scene: None };
        let scene = SceneSource::new(&[path], options).and_then(|s| s.load());
        assert!(scene.is_ok(), "offset {offset}, size {size}: {}", scene.err().unwrap());
    }
}

/// A patch file whose count of patches or points is far more than its
/// lines is refused where its text runs out (found by the patch-file cases: a
/// count of 10^12 reserved 32 TB and aborted the process, one of 2^64 - 1
/// panicked on the capacity).
#[test]
fn a_patch_count_beyond_the_file_is_refused() {
    let scratch = Scratch::new("fuzz-patch-count");
    let teapot = std::fs::read_to_string(repo().join("scenes/meshes/teapot.patches")).unwrap();
    let scene = "[camera]\nposition = [0, 3, -8]\nlook_at = [0, 1, 0]\nfov = 40\n\n\
                 [[object]]\ntype = \"bicubic_patch\"\nfile = \"lying.patches\"\n";
    for (line, count, error) in [
        ("32", "1000000000000", "line 36: a patch has 16 point indices, not 1"),
        ("32", "18446744073709551615", "line 36: a patch has 16 point indices, not 1"),
        ("306", "1000000000000", "the file ends before point 307 of 1000000000000"),
    ] {
        let text = teapot.lines().map(|l| if l == line { count } else { l }).collect::<Vec<_>>().join("\n");
        std::fs::write(scratch.join("lying.patches"), text).unwrap();
        let e = Scene::parse(&scratch.join("scene.toml"), scene).unwrap_err().to_string();
        assert!(e.contains("lying.patches: ") && e.contains(error), "{e}");
    }
}
