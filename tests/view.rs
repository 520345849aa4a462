//! `glint view` driven the way scripts drive it: `--frames N --screenshot`
//! under a virtual X server (Xvfb), checked against `glint render`; live
//! reload of an edited scene; and the one-line error where no display
//! exists.
//!
//! When DISPLAY is unset, each test that needs a window starts its own
//! `Xvfb -displayfd` (the server picks a free display number and reports it)
//! and kills it at the end. With GLINT_REQUIRE_GPU=1 a missing Xvfb or GPU
//! is a failure; otherwise the test is skipped with a printed reason.

mod common;

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use glint::compare;
use glint::testing::{gpu_required, Scratch};

fn glint() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_glint"));
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

/// The X display the viewer runs on; kills the Xvfb it started, if any.
struct Display {
    name: String,
    server: Option<Child>,
    /// Where the Xvfb it started keeps its screen as an XWD file (removed
    /// after the server is killed).
    fbdir: Option<Scratch>,
}

impl Drop for Display {
    fn drop(&mut self) {
        if let Some(server) = &mut self.server {
            let _ = server.kill();
            let _ = server.wait();
        }
    }
}

/// The top-left `width` by `height` pixels of the X screen, RGB8, read from
/// the XWD file Xvfb keeps with `-fbdir` (32-bit TrueColor, 0xRRGGBB).
fn screen_rgb(fbdir: &Path, width: u32, height: u32) -> Vec<u8> {
    let d = std::fs::read(fbdir.join("Xvfb_screen0")).unwrap();
    let word = |i: usize| u32::from_be_bytes(d[4 * i..4 * i + 4].try_into().unwrap()) as usize;
    let (header, little, bpp, bpl, ncolors) = (word(0), word(7) == 0, word(11), word(12), word(19));
    assert_eq!(bpp, 32, "Xvfb screen depth");
    let pixels = &d[header + ncolors * 12..];
    let mut out = Vec::new();
    for y in 0..height as usize {
        for x in 0..width as usize {
            let b: [u8; 4] = pixels[y * bpl + 4 * x..y * bpl + 4 * x + 4].try_into().unwrap();
            let v = if little { u32::from_le_bytes(b) } else { u32::from_be_bytes(b) };
            let [_, r, g, b] = v.to_be_bytes();
            out.extend([r, g, b]);
        }
    }
    out
}

fn skip_or_fail(reason: &str) -> Option<Display> {
    assert!(!gpu_required(), "GLINT_REQUIRE_GPU=1 but {reason}");
    eprintln!("SKIPPED: {reason} (set GLINT_REQUIRE_GPU=1 to make this a failure)");
    None
}

/// The display to use: DISPLAY when set, else a new Xvfb; `None` (after
/// printing why) when neither a display nor a GPU is available.
fn display() -> Option<Display> {
    common::gpu()?;
    if let Some(d) = std::env::var("DISPLAY").ok().filter(|d| !d.is_empty()) {
        return Some(Display { name: d, server: None, fbdir: None });
    }
    let fbdir = Scratch::new("view-fb");
    let spawned = Command::new("Xvfb")
        .args(["-displayfd", "1", "-screen", "0", "1024x768x24", "-nolisten", "tcp", "-fbdir"])
        .arg(fbdir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn();
    let mut server = match spawned {
        Ok(s) => s,
        Err(e) => return skip_or_fail(&format!("no display and Xvfb cannot start ({e}; apt-get install xvfb)")),
    };
    // Xvfb writes its display number once it accepts connections
    let stdout = server.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = BufReader::new(stdout).read_line(&mut line);
        let _ = tx.send(line);
    });
    let mut display = Display { name: String::new(), server: Some(server), fbdir: Some(fbdir) };
    match rx.recv_timeout(Duration::from_secs(20)) {
        Ok(line) if !line.trim().is_empty() => {
            display.name = format!(":{}", line.trim());
            Some(display)
        }
        _ => skip_or_fail("Xvfb did not report a display within 20 s"),
    }
}

/// Decodes a PNG as RGBA8.
fn png(path: &Path) -> (u32, u32, Vec<u8>) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgba8();
    (img.width(), img.height(), img.into_raw())
}

/// Renders `scene` with `glint render --gpu` at a size and spp.
fn render(scene: &Path, out: &Path, width: u32, height: u32, spp: u32) -> (u32, u32, Vec<u8>) {
    let o = glint()
        .args(["render", "--gpu", "--width", &width.to_string(), "--height", &height.to_string()])
        .args(["--spp", &spp.to_string(), "-o"])
        .arg(out)
        .arg(scene)
        .output()
        .unwrap();
    assert!(o.status.success(), "render failed: {}", String::from_utf8_lossy(&o.stderr));
    png(out)
}

fn distinct(rgba: &[u8]) -> usize {
    rgba.chunks_exact(4).map(|p| [p[0], p[1], p[2]]).collect::<std::collections::HashSet<_>>().len()
}

/// Asserts the screenshot equals the render within the GPU-vs-CPU
/// tolerances and within 1/255 everywhere.
fn assert_same(what: &str, shot: &(u32, u32, Vec<u8>), reference: &(u32, u32, Vec<u8>)) {
    assert_eq!((shot.0, shot.1), (reference.0, reference.1), "{what}: sizes differ");
    let d = compare::compare_srgb8(&shot.2, &reference.2);
    assert!(d.within_tolerance(), "{what}: {d:?}");
    assert!(d.max_abs_diff <= 1.0 / 255.0 + 1e-9, "{what}: {d:?}");
    assert!(distinct(&shot.2) > 50, "{what}: the image is nearly flat");
}

/// Waits for `child` to exit, killing it after `limit`.
fn wait_for(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("glint view still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn screenshot_after_n_frames_equals_render_with_n_spp() {
    let Some(display) = display() else { return };
    let dir = Scratch::new("view-frames");
    let scene = common::scenes_dir().join("showcase.toml");
    let shot = dir.join("view.png");
    let o = glint()
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .args(["view", "--width", "160", "--height", "90", "--frames", "16", "--screenshot"])
        .arg(&shot)
        .arg(&scene)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "view failed ({:?}): {err}", o.status);
    assert!(!err.contains("panicked"), "{err}");
    let reference = render(&scene, &dir.join("render.png"), 160, 90, 16);
    assert_same("16 frames vs 16 spp", &png(&shot), &reference);

    // And it is the 16-sample image, not some other one
    let one = render(&scene, &dir.join("render1.png"), 160, 90, 1);
    assert!(compare::compare_srgb8(&png(&shot).2, &one.2).max_abs_diff > 8.0 / 255.0);
}

#[test]
fn a_model_file_opens_framed_as_render_frames_it() {
    // The window builds the same scene around a model that render does
    let Some(display) = display() else { return };
    let dir = Scratch::new("view-model");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes/textured_quad.glb");
    let shot = dir.join("view.png");
    let o = glint()
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .args(["view", "--width", "96", "--height", "54", "--frames", "2", "--screenshot"])
        .arg(&shot)
        .arg(&model)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "view failed ({:?}): {err}", o.status);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("view: loaded textured_quad.glb"), "{out}");
    let reference = render(&model, &dir.join("render.png"), 96, 54, 2);
    assert_same("a model's 2 frames vs 2 spp", &png(&shot), &reference);
    assert!(distinct(&reference.2) > 50, "the textured model shows");
}

/// Replaces `path`'s contents atomically (write beside it, rename over),
/// so the viewer never reads half a file.
fn replace(path: &Path, contents: &str) {
    let tmp = path.with_extension("toml.tmp");
    std::fs::write(&tmp, contents).unwrap();
    std::fs::rename(&tmp, path).unwrap();
}

/// Collects a pipe's lines into a channel.
fn lines(pipe: impl Read + Send + 'static) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// Waits for a line containing `needle`; returns every line seen.
fn expect_line(rx: &mpsc::Receiver<String>, needle: &str, seen: &mut Vec<String>) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        match rx.recv_timeout(left) {
            Ok(line) => {
                let found = line.contains(needle);
                seen.push(line);
                if found {
                    return;
                }
            }
            Err(_) => break,
        }
    }
    panic!("no line with {needle:?} from glint view; got {seen:?}");
}

#[test]
fn an_edited_scene_is_reloaded_and_a_broken_one_keeps_the_window() {
    let Some(display) = display() else { return };
    let dir = Scratch::new("view-reload");
    let original = std::fs::read_to_string(common::scenes_dir().join("showcase.toml")).unwrap();
    let red = "color = [0.85, 0.12, 0.1]";
    assert!(original.contains(red), "showcase.toml no longer has the red material");
    let edited = original.replace(red, "color = [0.1, 0.8, 0.15]");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, &original).unwrap();
    let shot = dir.join("view.png");

    // Count 4 frames from the first successful reload on
    let mut child = glint()
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .args(["view", "--width", "96", "--height", "54", "--frames", "4", "--after-reloads", "1"])
        .arg("--screenshot")
        .arg(&shot)
        .arg(&scene)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = lines(child.stdout.take().unwrap());
    let err = lines(child.stderr.take().unwrap());
    let (mut out_seen, mut err_seen) = (Vec::new(), Vec::new());
    expect_line(&out, "view: loaded", &mut out_seen);

    // A broken scene: the error is reported, located, and the window stays
    replace(&scene, &original.replace("[camera]", "[camera\n"));
    expect_line(&err, "error: ", &mut err_seen);
    let located = format!("error: {}:", scene.display());
    assert!(err_seen.iter().any(|l| l.starts_with(&located)), "{err_seen:?}");
    assert!(child.try_wait().unwrap().is_none(), "a broken scene must not close the window");

    // The fixed, edited scene is picked up
    replace(&scene, &edited);
    expect_line(&out, "view: reloaded", &mut out_seen);
    let status = wait_for(&mut child, Duration::from_secs(60));
    let rest: Vec<String> = err.try_iter().collect();
    assert!(status.success(), "view failed ({status:?}): {err_seen:?} {rest:?}");
    assert!(!rest.iter().any(|l| l.contains("panicked")), "{rest:?}");

    let shot = png(&shot);
    let want = render(&scene, &dir.join("edited.png"), 96, 54, 4);
    assert_same("reloaded scene", &shot, &want);
    std::fs::write(dir.join("original.toml"), &original).unwrap();
    let before = render(&dir.join("original.toml"), &dir.join("original.png"), 96, 54, 4);
    let d = compare::compare_srgb8(&shot.2, &before.2);
    assert!(d.max_abs_diff > 0.3, "the edit (red to green) must show: {d:?}");
}

#[test]
fn the_window_shows_the_image_the_png_stores() {
    let Some(display) = display() else { return };
    let Some(fbdir) = display.fbdir.as_ref().map(Scratch::path) else {
        eprintln!("SKIPPED: DISPLAY is set, so the screen cannot be read back (unset it to test the window)");
        return;
    };
    let dir = Scratch::new("view-window");
    let scene = common::scenes_dir().join("showcase.toml");
    // Waiting for a reload that never comes keeps the finished image up
    let mut child = glint()
        .env("DISPLAY", &display.name)
        .env_remove("WAYLAND_DISPLAY")
        .args(["view", "--width", "160", "--height", "90", "--frames", "16", "--after-reloads", "1"])
        .arg(&scene)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let out = lines(child.stdout.take().unwrap());
    let mut seen = Vec::new();
    expect_line(&out, "view: converged at 16", &mut seen);
    // The frame that completed the pass is presented right after
    std::thread::sleep(Duration::from_millis(500));
    let screen = screen_rgb(fbdir, 160, 90);
    let _ = child.kill();
    let _ = child.wait();

    let reference = render(&scene, &dir.join("render.png"), 160, 90, 16);
    let rgb: Vec<u8> = reference.2.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    let worst = screen.iter().zip(&rgb).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
    assert!(worst <= 1, "the window differs from the PNG by up to {worst}/255");
    assert!(distinct(&reference.2) > 50);
}

#[test]
fn no_display_is_a_one_line_error_with_code_2() {
    let o = glint()
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .args(["view", "--frames", "1"])
        .arg(common::scenes_dir().join("showcase.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err:?}");
    assert!(err.starts_with("error: ") && err.contains("display"), "{err:?}");
}

#[test]
fn bad_view_flags_exit_with_code_2() {
    let scene = common::scenes_dir().join("showcase.toml");
    for args in [
        vec!["--frames", "0"],
        vec!["--spp-limit", "0"],
        vec!["--width", "0"],
        vec!["--frames", "2", "--screenshot", "out.jpg"],
        vec!["--screenshot", "out.png"],
    ] {
        let o = glint().arg("view").args(&args).arg(&scene).env_remove("DISPLAY").output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("display"), "{args:?}: flags must be checked before the display: {err}");
    }
}
