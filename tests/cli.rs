//! The command line as users and scripts see it: exit codes, one-line
//! located errors, no panics, no half-written files, the `--json` keys.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use glint::testing::Scratch;

fn glint() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_glint"));
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const GOOD: &str = r#"[camera]
position = [0, 0, 5]
width = 32
height = 24

[[light]]
position = [2, 3, 4]

[material.red]
color = [1, 0, 0]

[[object]]
type = "sphere"
material = "red"
"#;

/// Writes `source` as a scene, renders it to `out.png` on the CPU and
/// checks the error: exit code 2, one line naming `file:line:col`, no
/// panic, and no output file.
fn expect_scene_error(name: &str, source: &str, line_col: &str, needle: &str) {
    let dir = Scratch::new(&format!("cli-{name}"));
    let scene = dir.join("bad.toml");
    std::fs::write(&scene, source).unwrap();
    let out = dir.join("out.png");
    let o = glint().args(["render", "--cpu", "-o"]).arg(&out).arg(&scene).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{name}: exit code, stderr: {err}");
    assert!(!err.contains("panicked"), "{name}: panic: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{name}: not one line: {err}");
    let expected_prefix = format!("error: {}:{line_col}: ", scene.display());
    assert!(err.starts_with(&expected_prefix), "{name}: expected {expected_prefix:?}, got {err:?}");
    assert!(err.contains(needle), "{name}: {err:?} lacks {needle:?}");
    assert!(!out.exists(), "{name}: an output file was written");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "{name}: stray files left behind");
}

#[test]
fn toml_syntax_error_is_located() {
    expect_scene_error("syntax", "[camera]\nposition = [0, 0, 5\n", "2:20", "unclosed array");
}

#[test]
fn unknown_key_is_located() {
    let src = GOOD.replace("width = 32", "widht = 32");
    expect_scene_error("unknown-key", &src, "3:1", "unknown field `widht`");
}

#[test]
fn wrong_type_is_located() {
    let src = GOOD.replace("position = [0, 0, 5]", "position = \"here\"");
    expect_scene_error("wrong-type", &src, "2:12", "");
}

#[test]
fn unknown_material_is_located() {
    let src = GOOD.replace("material = \"red\"", "material = \"blue\"");
    expect_scene_error("unknown-material", &src, "14:12", "unknown material `blue` (defined: `red`)");
}

#[test]
fn singular_transform_is_located() {
    let src = format!("{GOOD}transform = [{{ rotate_y = 10 }}, {{ scale = [1, 0, 1] }}]\n");
    expect_scene_error("singular", &src, "15:33", "singular");
}

#[test]
fn zero_image_size_in_the_file_is_located() {
    let src = GOOD.replace("width = 32", "width = 0");
    expect_scene_error("zero-size", &src, "3:9", "camera.width");
}

#[test]
fn too_deep_for_the_gpu_stack_is_refused() {
    let src = format!("{GOOD}[render]\nmax_depth = 40\n");
    expect_scene_error("too-deep", &src, "16:13", "ray stack");
}

#[test]
fn open_errors_name_the_file() {
    let o = glint().args(["render", "--cpu", "/nonexistent/scene.toml"]).output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.starts_with("error: /nonexistent/scene.toml: cannot read scene file"), "{err}");
}

#[test]
fn bad_flags_exit_with_code_2() {
    let dir = Scratch::new("cli-flags");
    let scene = dir.join("good.toml");
    std::fs::write(&scene, GOOD).unwrap();
    for args in [
        vec!["--width", "0"],
        vec!["--height", "0"],
        vec!["--spp", "0"],
        vec!["--max-depth", "17"],
        vec!["--width", "-3"],
        vec!["--cpu", "--gpu"],
        vec!["-o", "picture.jpg"],
        vec!["-o", "no/such/folder/out.png"],
        vec!["--exposure", "100"],
        vec!["--exposure", "nan"],
        vec!["--tonemap", "filmic"],
    ] {
        let o = glint().arg("render").arg(&scene).args(&args).current_dir(&dir).output().unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no output may be written");
}

#[test]
fn render_writes_the_scene_stem_png_in_the_current_folder() {
    let dir = Scratch::new("cli-default-output");
    let scene = dir.join("ball.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let o = glint().args(["render", "--cpu", "--stats"]).arg(&scene).current_dir(&dir).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let png = dir.join("ball.png");
    let img = image::open(&png).expect("a readable PNG").to_rgba8();
    assert_eq!(img.dimensions(), (32, 24));
    // The red sphere is in the middle of the picture
    let centre = img.get_pixel(16, 12);
    assert!(centre[0] > 100 && centre[1] < 30, "centre pixel {centre:?}");
    let text = stdout(&o);
    for needle in ["adapter: CPU", "primary rays", "shadow rays", "secondary rays", "Mrays/s", "tracing"] {
        assert!(text.contains(needle), "--stats output lacks {needle:?}:\n{text}");
    }
    // No temporary file is left beside the output
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn exr_and_hdr_keep_linear_radiance_and_png_takes_exposure_and_tone_mapping() {
    let dir = Scratch::new("cli-formats");
    let scene = dir.join("ball.toml");
    // A bright light: the sphere's lit side is above 1
    std::fs::write(&scene, GOOD.replace("position = [2, 3, 4]", "position = [2, 3, 4]\nintensity = 3")).unwrap();
    let render = |out: &str, extra: &[&str]| {
        let o =
            glint().args(["render", "--cpu", "-o", out]).args(extra).arg(&scene).current_dir(&dir).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{out}: {}", stderr(&o));
    };
    render("a.exr", &[]);
    render("a.hdr", &[]);
    render("a.png", &[]);
    render("b.exr", &["--exposure", "-1"]);
    render("r.png", &["--tonemap", "reinhard"]);
    let exr = image::open(dir.join("a.exr")).unwrap().to_rgba32f();
    let hdr = image::open(dir.join("a.hdr")).unwrap().to_rgb32f();
    let half = image::open(dir.join("b.exr")).unwrap().to_rgba32f();
    let png = image::open(dir.join("a.png")).unwrap().to_rgba8();
    let reinhard = image::open(dir.join("r.png")).unwrap().to_rgba8();
    assert_eq!(exr.dimensions(), (32, 24));
    let (mut above_one, mut checked) = (0, 0);
    for (x, y, p) in exr.enumerate_pixels() {
        let r = p[0];
        above_one += usize::from(r > 1.0);
        // RGBE keeps 8 bits of mantissa per pixel
        assert!((hdr.get_pixel(x, y)[0] - r).abs() <= 0.01 * r.max(0.01), "hdr at ({x}, {y})");
        assert_eq!(half.get_pixel(x, y)[0], r * 0.5, "exposure -1 halves");
        // The PNG is the same value clamped and sRGB-encoded; Reinhard's
        // r / (1 + r)
        let srgb = |v: f32| (glint::image::linear_to_srgb(v) * 255.0 + 0.5).floor();
        assert_eq!(f32::from(png.get_pixel(x, y)[0]), srgb(r), "png at ({x}, {y})");
        assert_eq!(f32::from(reinhard.get_pixel(x, y)[0]), srgb(r / (1.0 + r)), "reinhard at ({x}, {y})");
        checked += 1;
    }
    assert!(above_one > 20 && checked == 32 * 24, "{above_one} pixels above 1");
    // Only the five images, no temporary files
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 6);
}

#[test]
fn gpu_render_and_compare_json() {
    if common::gpu().is_none() {
        return;
    }
    let dir = Scratch::new("cli-compare");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/shadows.toml");
    let o = glint()
        .args(["render", "--gpu", "--stats", "--width", "64", "--height", "48", "-o"])
        .arg(dir.join("g.png"))
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("Vulkan"), "{}", stdout(&o));
    assert!(dir.join("g.png").exists());

    let o = glint()
        .args(["compare", "--json", "--width", "64", "--height", "48", "--diff"])
        .arg(dir.join("diff.png"))
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let json = stdout(&o);
    assert_eq!(json.trim().lines().count(), 1, "{json}");
    for key in ["mean_abs_diff", "max_abs_diff", "frac_over_4", "psnr_db", "gpu_ms", "cpu_ms"] {
        assert!(json.contains(&format!("\"{key}\": ")), "missing {key}: {json}");
    }
    assert!(dir.join("diff.png").exists());
}

#[test]
fn missing_adapter_falls_back_to_cpu_unless_gpu_is_demanded() {
    let dir = Scratch::new("cli-no-adapter");
    let scene = dir.join("ball.toml");
    std::fs::write(&scene, GOOD).unwrap();
    let o = glint()
        .env("WGPU_ADAPTER_NAME", "no such adapter anywhere")
        .args(["render", "-o", "fallback.png"])
        .arg(&scene)
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.starts_with("warning: ") && err.contains("rendering on the CPU"), "{err}");
    assert!(stdout(&o).contains("adapter: CPU reference path"));
    assert!(dir.join("fallback.png").exists());

    let o = glint()
        .env("WGPU_ADAPTER_NAME", "no such adapter anywhere")
        .args(["render", "--gpu", "-o", "never.png"])
        .arg(&scene)
        .current_dir(&dir)
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.starts_with("error: no adapter") && err.trim_end().lines().count() == 1, "{err}");
    assert!(!dir.join("never.png").exists());
}

#[test]
fn info_lists_adapters() {
    let o = glint().arg("info").output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    if common::gpu().is_some() {
        assert!(text.contains("glint uses adapter [") && text.contains('*'), "{text}");
    } else {
        assert!(text.contains("no Vulkan adapters"), "{text}");
    }
}

#[test]
fn an_interrupted_render_leaves_no_file_and_logs_progress() {
    // A render far longer than the wait, stopped by SIGINT: exit 130, no
    // image and no temporary file, and progress lines on a stderr that is
    // not a terminal
    let dir = Scratch::new("cli-interrupt");
    let out = dir.join("big.png");
    let child = glint()
        .args(["render", "--cpu", "--width", "8192", "--height", "8192", "-o"])
        .arg(&out)
        .arg(common::scenes_dir().join("showcase.toml"))
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(6000));
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("tracing: ") && err.contains("% ("), "no progress line: {err}");
    assert!(err.trim_end().ends_with("error: interrupted: no output written"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "a file was left behind");
}

/// Runs `glint render` of `scene` on the GPU into `dir/out.png` with the
/// extra `args` and environment `env`.
fn render_gpu_with(dir: &Path, scene: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = glint();
    c.args(["render", "--gpu", "--width", "64", "--height", "36", "-o"]).arg(dir.join("out.png")).arg(scene).args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().unwrap()
}

#[test]
fn a_failing_device_is_one_line_and_fallback_renders_on_the_cpu() {
    // A readback that fails (injected: the first tile's), then the same with --fallback
    let dir = Scratch::new("cli-device-fault");
    let scene = common::scenes_dir().join("showcase.toml");
    let o = render_gpu_with(dir.path(), &scene, &[], &[("GLINT_FAULT", "map:2")]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.starts_with("error: GPU device failed mapping the tile readback buffer (65536 bytes): "), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "a file was left behind");

    let o = render_gpu_with(dir.path(), &scene, &["--fallback"], &[("GLINT_FAULT", "map:2")]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("warning: GPU device failed") && err.contains("rendering on the CPU path instead"), "{err}");
    assert!(stdout(&o).contains("CPU reference path"));
    let fallback = std::fs::read(dir.join("out.png")).unwrap();
    let cpu = glint()
        .args(["render", "--cpu", "--width", "64", "--height", "36", "-o"])
        .arg(dir.join("cpu.png"))
        .arg(&scene)
        .output()
        .unwrap();
    assert!(cpu.status.success());
    assert_eq!(fallback, std::fs::read(dir.join("cpu.png")).unwrap());
}

#[test]
fn a_scene_beyond_the_device_limits_is_refused_with_its_sizes() {
    // An environment image whose texels (16 bytes each) pass the adapter's largest storage binding
    let Some(gpu) = common::gpu() else { return };
    let limit = gpu.ctx.device.limits().max_storage_buffer_binding_size;
    if limit > 1 << 30 {
        println!("not run: {} allows {limit} bytes per binding, more than this test writes", gpu.ctx.info.name);
        return;
    }
    let texels = limit / 16 + 1;
    let width = 4096u32;
    let height = u32::try_from(texels.div_ceil(u64::from(width))).unwrap();
    let dir = Scratch::new("cli-device-limits");
    image::RgbImage::from_pixel(width, height, image::Rgb([90, 120, 200])).save(dir.join("sky.png")).unwrap();
    let scene = dir.join("big.toml");
    std::fs::write(&scene, GOOD.replace("[[light]]", "[render]\nenvironment = \"sky.png\"\n\n[[light]]")).unwrap();
    let o = render_gpu_with(dir.path(), &scene, &[], &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let needs =
        format!("the texture buffer needs {} bytes; this device allows {limit}", 16 * u64::from(width * height));
    assert!(err.contains(&needs), "{err}");
    assert!(!dir.join("out.png").exists());
    // With --fallback the CPU path renders it
    let o = render_gpu_with(dir.path(), &scene, &["--fallback"], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(dir.join("out.png").exists());
}
