//! Model files as scenes (`scene::model`): a model is framed, lit and
//! rendered on both paths without a scene file; `--print-scene` writes the
//! scene it built; bad model files and flags are one-line errors.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glint::compare::compare_srgb8;
use glint::image::Image;
use glint::scene::build::{build, RenderOptions};
use glint::scene::model::{model_scene, ModelOptions, SceneSource};
use glint::testing::Scratch;

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes").join(name)
}

fn glint() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_glint"));
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The model scene's background, as the PNG stores it.
const BACKGROUND: [f32; 3] = [0.62, 0.66, 0.72];

/// Which pixels of `image` show something other than the background.
fn model_pixels(image: &Image) -> Vec<bool> {
    #[expect(clippy::cast_possible_truncation, reason = "a value in [0, 255]")]
    let background = BACKGROUND.map(|c| (255.0 * glint::image::linear_to_srgb(c)).round() as i32);
    image.to_srgb8().chunks_exact(4).map(|p| (0..3).any(|k| (i32::from(p[k]) - background[k]).abs() > 2)).collect()
}

/// Renders the models `files` without a floor on the CPU and (when there
/// is one) the GPU at `width x height`, and checks what every framed model
/// must show: a sensible share of the frame, centred, no black or
/// non-finite pixel where the model is, and the two paths agreeing.
fn check_framed(files: &[PathBuf], width: u32, height: u32) -> Vec<(&'static str, Image)> {
    let options = ModelOptions { floor: false, ..ModelOptions::default() };
    let scene = model_scene(files, &options).unwrap_or_else(|e| panic!("{e}")).scene;
    let (data, frame) =
        build(&scene, &RenderOptions { width: Some(width), height: Some(height), spp: Some(1), max_depth: None });
    let mut images = vec![("CPU", common::render_cpu(&data, &frame))];
    if let Some(gpu) = common::gpu() {
        images.push(("GPU", common::render_gpu(gpu, &data, &frame)));
    }
    for (path, image) in &images {
        let model = model_pixels(image);
        let share = model.iter().filter(|&&m| m).count() as f64 / model.len() as f64;
        assert!((0.05..0.9).contains(&share), "{path}: the model covers {:.1}% of the frame", share * 100.0);
        // The model's pixels are centred: their mean position within the middle fifth
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        for (i, _) in model.iter().enumerate().filter(|(_, &m)| m) {
            sx += (i % width as usize) as f64;
            sy += (i / width as usize) as f64;
            n += 1.0;
        }
        let (cx, cy) = (sx / n / f64::from(width), sy / n / f64::from(height));
        assert!((0.3..0.7).contains(&cx) && (0.3..0.7).contains(&cy), "{path}: the model's centre at {cx:.2}, {cy:.2}");
        for (i, p) in image.pixels.iter().enumerate() {
            assert!(p.iter().all(|c| c.is_finite()), "{path}: pixel {i} is not finite: {p:?}");
            if model[i] {
                assert!(p[..3].iter().any(|&c| c > 0.0), "{path}: pixel {i} of the model is black");
            }
        }
    }
    if let [(_, cpu), (_, gpu)] = images.as_slice() {
        let diff = compare_srgb8(&gpu.to_srgb8(), &cpu.to_srgb8());
        assert!(diff.within_tolerance(), "the paths differ: {diff:?}");
    }
    images
}

#[test]
fn a_glb_is_framed_lit_and_agrees_on_both_paths() {
    let images = check_framed(&[data("textured_quad.glb")], 96, 54);
    // The texture shows: many colours
    assert!(common::distinct_colours(&images[0].1) > 50);
}

#[test]
fn obj_and_ply_models_are_framed_together() {
    // Each alone, then both at their own coordinates in one frame
    check_framed(&[data("cube.obj")], 80, 45);
    check_framed(&[data("cube_le.ply")], 80, 45);
    check_framed(&[data("cube.obj"), data("pentagon.obj")], 80, 45);
}

#[test]
fn the_floor_lies_just_under_the_model() {
    let with = model_scene(&[data("cube.obj")], &ModelOptions::default()).unwrap();
    let without = model_scene(&[data("cube.obj")], &ModelOptions { floor: false, ..ModelOptions::default() }).unwrap();
    assert_eq!(with.scene.objects.len(), 1, "the floor is the one plane");
    assert!(without.scene.objects.is_empty());
    // The cube spans y in [-1, 1]: the plane y = d just below -1
    let floor = &with.scene.objects[0];
    let y = floor.world_from_object.transform_point3(glam::DVec3::ZERO).y;
    assert!(y < -1.0 && y > -1.01, "floor at y = {y}");
}

#[test]
fn print_scene_is_the_scene_rendered() {
    // The printed scene, saved beside the model, renders the same image as the model
    let dir = Scratch::new("model-print-scene");
    let model = dir.join("quad.glb");
    std::fs::copy(data("textured_quad.glb"), &model).unwrap();
    let o = glint().current_dir(dir.path()).args(["render", "quad.glb", "--print-scene"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("file = \"quad.glb\"") && text.contains("[camera]"), "{text}");
    std::fs::write(dir.join("quad.toml"), &text).unwrap();
    let render = |input: &str, out: &str| {
        let o = glint()
            .current_dir(dir.path())
            .args(["render", "--cpu", "--width", "64", "--height", "36", input, "-o", out])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        std::fs::read(dir.join(out)).unwrap()
    };
    assert_eq!(render("quad.glb", "a.png"), render("quad.toml", "b.png"));
}

#[test]
fn the_command_line_renders_a_model_without_a_scene() {
    // The default output is the model's stem, on the GPU where CI has one
    let dir = Scratch::new("model-cli");
    let mut c = glint();
    c.current_dir(dir.path()).args(["render", "--width", "64", "--height", "36"]).arg(data("textured_quad.glb"));
    if std::env::var("GLINT_REQUIRE_GPU").is_ok_and(|v| v == "1") {
        c.arg("--gpu");
    }
    let o = c.output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let image = image::open(dir.join("textured_quad.png")).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), (64, 36));
}

#[test]
fn bad_models_and_flags_are_one_line_errors() {
    let dir = Scratch::new("model-errors");
    let broken = dir.join("broken.obj");
    std::fs::write(&broken, "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec![broken.display().to_string()], "broken.obj: line 3"),
        (vec![dir.join("missing.glb").display().to_string()], "missing.glb"),
        (vec![broken.display().to_string(), "scene.toml".into()], "model files"),
        (vec!["scene.toml".into(), "--no-floor".into()], "for model files"),
        (vec!["scene.toml".into(), "--print-scene".into()], "--print-scene is for model files"),
    ];
    for (args, needle) in cases {
        let out = dir.join("out.png");
        let o = glint().arg("render").args(&args).arg("-o").arg(&out).arg("--cpu").output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err:?} lacks {needle:?}");
        assert!(!err.contains("panicked"));
        assert!(!out.exists());
    }
    // A scene source of model files names them all
    let source = SceneSource::new(&[data("cube.obj"), data("pentagon.obj")], ModelOptions::default()).unwrap();
    assert_eq!(source.path(), data("cube.obj"));
}

#[test]
fn a_gltf_file_brings_its_cameras_and_lights() {
    let file = data("gltf/cameras_and_lights.gltf");
    let scene = model_scene(std::slice::from_ref(&file), &ModelOptions::default()).unwrap().scene;
    // The first camera (node `front` under the rig at z = 10, turned to look down -x): its place, view and aspect
    let c = scene.camera;
    assert!((c.position - glam::DVec3::new(0.0, 0.0, 10.0)).length() < 1e-9, "{:?}", c.position);
    let forward = (c.look_at - c.position).normalize();
    assert!((forward - glam::DVec3::NEG_X).length() < 1e-6, "{forward:?}");
    assert!((c.fov_deg - 0.75f64.to_degrees()).abs() < 1e-3, "{}", c.fov_deg);
    assert_eq!((c.width, c.height), (1080, 720));
    assert_eq!(c.projection, glint::scene::Projection::Pinhole);
    // The second is orthographic, its aspect xmag / ymag
    let options = ModelOptions { camera: Some(1), ..ModelOptions::default() };
    let ortho = model_scene(std::slice::from_ref(&file), &options).unwrap().scene.camera;
    assert_eq!(ortho.projection, glint::scene::Projection::Orthographic);
    assert_eq!((ortho.width, ortho.height), (960, 720));
    // The lights replace the rig: a point, a spot and a directional light, the strongest at 0.9
    use glint::scene::Light;
    let kinds: Vec<&str> = scene
        .lights
        .iter()
        .map(|l| match l {
            Light::Point { .. } => "point",
            Light::Spot { .. } => "spot",
            Light::Directional { .. } => "directional",
            _ => "other",
        })
        .collect();
    assert_eq!(kinds, ["point", "spot", "directional"]);
    let Light::Directional { direction, radiance } = scene.lights[2] else { unreachable!() };
    assert!((direction - glam::DVec3::new(0.0, -(0.75f64.sqrt()), -0.5)).length() < 1e-6, "{direction:?}");
    assert!((radiance.max_element() - 0.9).abs() < 1e-5, "{radiance:?}");
    // A camera the file does not have is a usage error naming the count
    let options = ModelOptions { camera: Some(2), ..ModelOptions::default() };
    let e = model_scene(std::slice::from_ref(&file), &options).unwrap_err().to_string();
    assert!(e.contains("--camera 2") && e.contains("has 2 cameras"), "{e}");
    // An OBJ has no cameras to pick
    let options = ModelOptions { camera: Some(0), ..ModelOptions::default() };
    assert!(model_scene(&[data("cube.obj")], &options).unwrap_err().to_string().contains("glTF"));
}

#[test]
fn scene_picks_a_gltf_scene_on_the_command_line_and_in_scene_files() {
    // scenes.gltf's scene n holds node n, moved 10 n along x
    let file = data("gltf/scenes.gltf");
    let centre_x = |scene: &glint::scene::Scene| glint::scene::build::scene_bounds(scene).min.x;
    let options = ModelOptions { gltf_scene: Some(1), floor: false, ..ModelOptions::default() };
    let built = model_scene(std::slice::from_ref(&file), &options).unwrap();
    assert!(built.toml.contains("scene = 1"), "{}", built.toml);
    assert!((centre_x(&built.scene) - 10.0).abs() < 1.0);
    // The key in a scene file, and its errors
    let dir = Scratch::new("model-scene-key");
    let scene_file =
        |key: &str| format!("[camera]\n[[object]]\ntype = \"mesh\"\nfile = {:?}\n{key}\n", file.display().to_string());
    let path = dir.join("s.toml");
    std::fs::write(&path, scene_file("scene = 2")).unwrap();
    let scene = glint::scene::Scene::load(&path).unwrap();
    assert!((centre_x(&scene) - 20.0).abs() < 1.0);
    // A scene the file lacks is an error at the file, a bad value at the key
    for (key, line, needle) in
        [("scene = 3", 4, "no scene 3"), ("scene = -1", 5, "0 or more"), ("scene = \"x\"", 5, "an integer")]
    {
        std::fs::write(&path, scene_file(key)).unwrap();
        let e = glint::scene::Scene::load(&path).unwrap_err().to_string();
        assert!(e.contains(needle) && e.starts_with(&format!("{}:{line}:", path.display())), "{key}: {e}");
    }
    std::fs::write(&path, "[camera]\n[[object]]\ntype = \"mesh\"\nfile = \"x.obj\"\nscene = 1\n").unwrap();
    let e = glint::scene::Scene::load(&path).unwrap_err().to_string();
    assert!(e.contains("picks a scene of a glTF file"), "{e}");
}

#[test]
fn vertex_colours_show_on_both_paths() {
    // A PLY triangle whose corners are red, green and blue (16-bit channels), and a glTF one with COLOR_0
    let srgb = |file: &str| check_framed(&[data(file)], 64, 36)[0].1.to_srgb8();
    // Pixels where channel k leads the others by 40/255
    let leading = |pixels: &[u8], k: usize| {
        pixels
            .chunks_exact(4)
            .filter(|p| {
                let others = (0..3).filter(|&j| j != k).map(|j| i32::from(p[j])).max().unwrap_or(0);
                i32::from(p[k]) > others + 40
            })
            .count()
    };
    let ply = srgb("ply/ushort_diffuse_colours.ply");
    assert!((0..3).all(|k| leading(&ply, k) > 0), "not every vertex colour shows");
    let gltf = srgb("gltf/color_0.gltf");
    let counts: Vec<usize> = (0..3).map(|k| leading(&gltf, k)).collect();
    // Tinted by the base colour (1, 0.5, 0.25): the red corners lead, the green one less often
    assert!(counts[0] > 5 && counts[1] > 0, "the glTF colours do not show: {counts:?}");
}
