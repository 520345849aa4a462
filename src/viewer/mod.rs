//! `glint view`: an interactive window over the GPU renderer.
//!
//! The window (winit 0.30's `ApplicationHandler`) shows the scene traced by
//! the same compute pipeline as `glint render`. Design:
//! - **Buffers.** The renderer traces into its tile buffer (one sample per
//!   dispatch). The viewer keeps its own accumulation buffer of per-pixel
//!   sums (linear RGBA f32, row-major, the window's size) and a preview
//!   buffer. A pass over the image runs in bands of full rows: the band is
//!   traced with `accumulate = 0` into the start of the tile buffer, and
//!   [`accumulate::AccumulatePass`] adds it into the sums at the band's
//!   offset (the first pass overwrites). The sums are therefore the very
//!   floating-point sums `glint render` forms, sample by sample in the same
//!   order.
//! - **Display.** [`display::DisplayPass`] reads the accumulation buffer
//!   (and the preview) as read-only storage in its fragment stage, divides
//!   by the pass count and encodes sRGB, scaled to the window.
//! - **Refinement.** While the camera is still each pass adds one sample
//!   per pixel ([`progressive::SampleOrder`]), up to `--spp-limit`; any
//!   change (camera, reload, resize) resets the sums. Bands are sized so a
//!   frame traces for about [`FRAME_BUDGET_SECS`] (measured per band, by
//!   waiting for the device), so input is never starved. While the camera
//!   moves, each frame instead traces one sample of a reduced-size preview
//!   sized to the same budget; rows the current first pass has not reached
//!   show the preview.
//! - **Reload.** The watch list (the scene file and its mesh files) is polled
//!   every 250 ms. A change reloads the scene, keeps the user's camera
//!   (unless the user never left the scene's camera: then the new one is
//!   taken), and rebuilds the pipeline when the shape kinds change. A scene
//!   with an error keeps the last good image and shows the error in the
//!   title bar and on stderr.
//! - **Scripts and tests.** `--frames N` traces N passes with the camera
//!   fixed (input ignored), so N samples per pixel, the samples of
//!   `glint render --spp N` in its order, then saves `--screenshot` and
//!   exits. The count restarts on every reload; `--after-reloads K` starts
//!   it only after the K-th reload, so a test can edit the scene and be
//!   sure the screenshot shows the edit.
//!
//! This file holds the entry point and the event loop's glue ([`run`],
//! [`ViewOptions`], [`screenshot_path`], the window's state and its frame).
//! The input and camera control are in `input.rs` (over [`camera`]), the
//! pass schedule and its state in [`progressive`] (driving [`accumulate`]),
//! and the GPU resources, with every build of the scene's records (load,
//! reload, resize), in `resources.rs`.

pub mod accumulate;
pub mod camera;
pub mod display;
mod input;
pub mod progressive;
mod resources;
pub mod watch;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::WindowId;

use crate::error::Error;
use crate::gpu::context;
use crate::scene::build::{scene_bounds, set_camera};
use crate::scene::model::{bounding_sphere, SceneSource};
use crate::scene::Scene;

use input::{Command, Input};
use progressive::{BandPlanner, Progress, SampleOrder};
use resources::Resources;
use watch::Watcher;

/// Seconds of tracing per frame the viewer aims for.
pub const FRAME_BUDGET_SECS: f64 = 0.03;
/// A gap between frames longer than this is idling, not frame time.
const IDLE_GAP: f64 = 1.0;
/// How often the title bar's figures are refreshed.
const TITLE_INTERVAL: Duration = Duration::from_millis(500);

/// The keys, as `H` prints them.
pub const KEY_HELP: &str = "\
glint view keys:
  left drag           orbit around the target
  right/middle drag   pan
  wheel               zoom (never past the target)
  W/S A/D Q/E         fly forward/back, left/right, down/up
  R                   reset to the scene's camera
  F                   frame the scene's objects from the current direction
  P                   save the image as <scene>-view.png (never overwrites)
  H                   print this list
  Esc                 quit";

/// What `glint view` was asked to do.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// The scene file, or the model files to build a scene around.
    pub source: SceneSource,
    /// Window inner width in pixels (default: the scene's image width).
    pub width: Option<u32>,
    /// Window inner height in pixels (default: the scene's image height).
    pub height: Option<u32>,
    /// Samples per pixel after which refinement stops.
    pub spp_limit: u32,
    /// Trace this many passes with the camera fixed, then exit.
    pub frames: Option<u32>,
    /// Where to save the image after `frames` passes.
    pub screenshot: Option<PathBuf>,
    /// Start counting `frames` only after this many reloads.
    pub after_reloads: u32,
    /// Orbit the camera for this many frames, print the mean frame time
    /// and exit (a measurement of the moving-camera path).
    pub simulate_motion: Option<u32>,
}

/// The one-line error for a machine without a display.
fn no_display(e: winit::error::EventLoopError) -> Error {
    let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
    if !set("DISPLAY") && !set("WAYLAND_DISPLAY") && !set("WAYLAND_SOCKET") {
        Error::usage_caused(
            "glint view needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set (run it in a desktop session, or under Xvfb)",
            e,
        )
    } else {
        let shown = std::env::var("DISPLAY").or_else(|_| std::env::var("WAYLAND_DISPLAY")).unwrap_or_default();
        Error::usage_caused(format!("glint view cannot open a window on display {shown:?}: {e}"), e)
    }
}

/// Opens the window and runs until it closes (or `--frames` are done).
/// Returns the exit code.
pub fn run(options: ViewOptions) -> Result<i32, Error> {
    let started = Instant::now();
    // Stamp the files before reading them: an edit made while loading is
    // then seen by the first poll
    let first = match &options.source {
        SceneSource::File(path) => vec![path.clone()],
        SceneSource::Models { files, .. } => files.clone(),
    };
    let mut watcher = Watcher::new(first);
    let scene = options.source.load()?;
    // Watch the meshes it references too
    if scene.meshes.iter().any(|m| m.file.is_some()) {
        watcher = Watcher::new(watched_files(&options.source, &scene));
    }
    let event_loop = EventLoop::new().map_err(no_display)?;
    let mut app = App { options, scene: Some((scene, watcher)), viewer: None, outcome: Ok(0), started };
    event_loop.run_app(&mut app).map_err(|e| Error::gpu_caused(format!("the window's event loop failed: {e}"), e))?;
    app.outcome
}

/// The source's name for messages and the title: the scene file's name,
/// or the model files' names.
fn source_name(source: &SceneSource) -> String {
    let name =
        |p: &PathBuf| p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned());
    match source {
        SceneSource::File(path) => name(path),
        SceneSource::Models { files, .. } => files.iter().map(name).collect::<Vec<_>>().join(", "),
    }
}

/// The files whose change reloads the scene: the scene file and what it
/// reads, or the model files and what they read (a model scene's own path
/// names no file).
fn watched_files(source: &SceneSource, scene: &Scene) -> Vec<PathBuf> {
    let files = scene.files();
    match source {
        SceneSource::File(_) => files,
        SceneSource::Models { .. } => files.into_iter().skip(1).collect(),
    }
}

/// `n` with a comma every three digits (`1,234,567`).
fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The first free name among `<stem>-view.png`, `<stem>-view-1.png`, ...
/// in `dir`.
pub fn screenshot_path(scene: &Path, dir: &Path) -> PathBuf {
    let stem = scene.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
    let mut n = 0u32;
    loop {
        let name = if n == 0 { format!("{stem}-view.png") } else { format!("{stem}-view-{n}.png") };
        let path = dir.join(name);
        if !path.exists() {
            return path;
        }
        n += 1;
    }
}

struct App {
    options: ViewOptions,
    /// The scene and its watcher until the window exists; then the viewer
    /// owns them.
    scene: Option<(Scene, Watcher)>,
    viewer: Option<Viewer>,
    outcome: Result<i32, Error>,
    started: Instant,
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: Error) {
        self.outcome = Err(e);
        event_loop.exit();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        let Some((scene, watcher)) = self.scene.take() else { return };
        match Viewer::new(event_loop, &self.options, scene, watcher, self.started) {
            Ok(v) => {
                v.gpu.window.request_redraw();
                self.viewer = Some(v);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(viewer) = self.viewer.as_mut() else { return };
        match viewer.handle(event) {
            Ok(Flow::Continue) => {}
            Ok(Flow::Exit(code)) => {
                self.outcome = Ok(code);
                event_loop.exit();
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(viewer) = self.viewer.as_mut() else { return };
        let now = Instant::now();
        if viewer.watcher.poll(now) {
            viewer.reload();
        }
        if viewer.busy(now) {
            event_loop.set_control_flow(ControlFlow::Poll);
            viewer.gpu.window.request_redraw();
        } else {
            event_loop.set_control_flow(ControlFlow::WaitUntil(viewer.watcher.next_poll()));
        }
    }
}

/// What the event loop does after an event.
enum Flow {
    Continue,
    Exit(i32),
}

/// The window's state: its GPU resources, the progress of the image, the
/// input and camera, the scene, and the figures the title shows.
struct Viewer {
    gpu: Resources,
    progress: Progress,
    input: Input,
    scene: Scene,
    source: SceneSource,
    watcher: Watcher,
    reloads: u32,
    error: Option<String>,
    frames: Option<u32>,
    after_reloads: u32,
    screenshot: Option<PathBuf>,
    simulate_motion: Option<u32>,
    // Timing and figures
    started: Instant,
    last_frame: Instant,
    frame_secs: f64,
    frames_drawn: u64,
    motion_secs: Vec<f64>,
    last_title: Instant,
    rays_seen: u64,
    rays_at: Instant,
    mrays: f64,
}

impl Viewer {
    fn new(
        event_loop: &ActiveEventLoop,
        options: &ViewOptions,
        scene: Scene,
        watcher: Watcher,
        started: Instant,
    ) -> Result<Self, Error> {
        let width = options.width.unwrap_or(scene.camera.width);
        let height = options.height.unwrap_or(scene.camera.height);
        let order = match options.frames {
            Some(n) => SampleOrder::identity(n),
            None => SampleOrder::spread(options.spp_limit),
        };
        let (gpu, size) = Resources::new(event_loop, (width, height), &scene, order.spp)?;
        println!(
            "view: loaded {} ({}x{}) on {}",
            source_name(&options.source),
            size.0,
            size.1,
            context::describe(&gpu.context.gpu.info)
        );
        let now = Instant::now();
        let mut viewer = Viewer {
            gpu,
            progress: Progress::new(size, order),
            input: Input::new(scene.camera, options.frames.is_some() || options.simulate_motion.is_some()),
            source: options.source.clone(),
            watcher,
            scene,
            reloads: 0,
            error: None,
            frames: options.frames,
            after_reloads: options.after_reloads,
            screenshot: options.screenshot.clone(),
            simulate_motion: options.simulate_motion,
            started,
            last_frame: now,
            frame_secs: 0.0,
            frames_drawn: 0,
            motion_secs: Vec::new(),
            last_title: now,
            rays_seen: 0,
            rays_at: now,
            mrays: 0.0,
        };
        viewer.update_title();
        Ok(viewer)
    }

    /// Whether there is work for another frame now.
    fn busy(&self, now: Instant) -> bool {
        self.input.busy(now) || self.progress.passes < self.progress.order.len() || self.simulate_motion.is_some()
    }

    /// Starts the image over on new buffers: no sums, no rays counted.
    fn restart(&mut self) {
        self.rays_seen = 0;
        self.progress.reset();
    }

    /// Reloads the scene after a change on disk; on an error keeps
    /// everything as it was and shows the error.
    fn reload(&mut self) {
        let scene = match self.source.load() {
            Ok(s) => s,
            Err(e) => return self.show_error(e),
        };
        let (size, spp) = (self.progress.size, self.progress.order.spp);
        if let Err(e) = self.gpu.reload(&scene, size, spp, &self.input.controller.camera) {
            return self.show_error(e);
        }
        self.restart();
        self.input.controller.set_home(scene.camera);
        // The meshes may have changed with the scene: watch the new list
        let files = watched_files(&self.source, &scene);
        if !files.iter().eq(self.watcher.paths()) {
            self.watcher = Watcher::new(files);
        }
        self.scene = scene;
        self.input.camera_dirty = true;
        self.error = None;
        self.reloads += 1;
        println!("view: reloaded {}", source_name(&self.source));
        self.update_title();
    }

    fn show_error(&mut self, e: Error) {
        eprintln!("error: {e}");
        self.error = Some(e.to_string());
        self.update_title();
    }

    fn resize(&mut self, width: u32, height: u32) -> Result<(), Error> {
        if width == 0 || height == 0 || (width, height) == self.progress.size {
            return Ok(());
        }
        self.progress.size = (width, height);
        let (size, spp) = (self.progress.size, self.progress.order.spp);
        self.gpu.resize(&self.scene, size, spp, &self.input.controller.camera)?;
        self.restart();
        self.progress.planner = BandPlanner::new(FRAME_BUDGET_SECS);
        self.gpu.window.request_redraw();
        Ok(())
    }

    fn handle(&mut self, event: WindowEvent) -> Result<Flow, Error> {
        match event {
            WindowEvent::CloseRequested => return Ok(Flow::Exit(0)),
            WindowEvent::Resized(s) => self.resize(s.width, s.height)?,
            WindowEvent::RedrawRequested => return self.frame(),
            event => match self.input.handle(event, self.progress.size.1) {
                Some(Command::Quit) => return Ok(Flow::Exit(0)),
                Some(Command::Save) => {
                    let path = screenshot_path(self.source.path(), Path::new("."));
                    match self.save(&path) {
                        Ok(()) => println!("view: saved {}", path.display()),
                        Err(e) => eprintln!("error: {e}"),
                    }
                }
                Some(Command::Frame) => {
                    let (centre, radius) = bounding_sphere(&scene_bounds(&self.scene));
                    let (w, h) = self.progress.size;
                    self.input.controller.frame(centre, radius, f64::from(w) / f64::from(h.max(1)));
                }
                None => {}
            },
        }
        Ok(Flow::Continue)
    }

    /// One frame: motion, tracing within the budget, display, title.
    fn frame(&mut self) -> Result<Flow, Error> {
        let now = Instant::now();
        let dt = now.duration_since(self.last_frame).as_secs_f64();
        self.last_frame = now;
        // A gap longer than IDLE_GAP was the viewer idling, not a frame
        if self.frames_drawn > 0 && dt < IDLE_GAP {
            self.frame_secs = if self.frame_secs == 0.0 { dt } else { 0.8 * self.frame_secs + 0.2 * dt };
        }
        self.frames_drawn += 1;

        // Advance the motion; the simulated orbit turns at a fixed rate
        if let Some(n) = self.simulate_motion {
            if self.frames_drawn > 1 {
                self.motion_secs.push(dt);
            }
            if self.motion_secs.len() >= n as usize {
                return Ok(self.finish_motion());
            }
            self.input.controller.camera = camera::orbit(&self.input.controller.camera, 0.02, 0.0);
            self.input.camera_moved();
        }
        if self.input.controller.update(dt) {
            self.input.camera_moved();
        }
        if self.input.camera_dirty {
            set_camera(&mut self.gpu.frame, &self.input.controller.camera);
            self.input.camera_dirty = false;
            self.progress.reset();
        }

        // Trace: the preview while moving, else bands of the next pass
        if self.input.moving(now) || (self.progress.preview_stale && self.frames.is_none()) {
            // Between the events of one drag the view may not have changed
            if self.progress.preview_stale {
                self.progress.trace_preview(&self.gpu, &self.input.controller.camera)?;
            }
        } else {
            self.progress.trace_bands(&self.gpu)?;
        }
        self.gpu.draw(&self.progress);

        if now.duration_since(self.last_title) >= TITLE_INTERVAL {
            self.update_title();
        }
        if let Some(n) = self.frames {
            if self.reloads >= self.after_reloads && self.progress.passes >= n {
                return self.finish_frames();
            }
        }
        Ok(Flow::Continue)
    }

    fn update_title(&mut self) {
        let now = Instant::now();
        let gpu = &self.gpu;
        if let Ok(c) = gpu.renderer.read_counts(gpu.device(), gpu.queue(), &gpu.buffers) {
            let secs = now.duration_since(self.rays_at).as_secs_f64();
            let rays = c.total().saturating_sub(self.rays_seen);
            if secs > 0.0 {
                self.mrays = rays as f64 / secs / 1e6;
            }
            self.rays_seen = c.total();
            self.rays_at = now;
        }
        self.last_title = now;
        let name = source_name(&self.source);
        let triangles: usize =
            self.scene.instances.iter().map(|i| self.scene.meshes[i.mesh as usize].mesh.triangles.len()).sum();
        let adapter = &self.gpu.context.gpu.info.name;
        let title = match &self.error {
            Some(e) => format!("glint view - {name} - ERROR: {e}"),
            None => format!(
                "glint view - {name} - {} triangles - {adapter} - {:.1} ms - {}/{} spp - {:.2} Mrays/s",
                thousands(triangles),
                self.frame_secs * 1e3,
                self.progress.passes,
                self.progress.order.len(),
                self.mrays
            ),
        };
        self.gpu.window.set_title(&title);
    }

    fn save(&self, path: &Path) -> Result<(), Error> {
        self.gpu.image(&self.progress)?.save_png(path)
    }

    fn finish_frames(&mut self) -> Result<Flow, Error> {
        let end = Instant::now();
        if let Some(path) = &self.screenshot {
            self.save(path)?;
            println!("view: saved {}", path.display());
        }
        let first = self.progress.first_trace.unwrap_or(end);
        println!(
            "view: {} samples per pixel at {}x{}: start-up {:.3} s, then {:.3} s in {} frames ({:.3} s tracing)",
            self.progress.passes,
            self.progress.size.0,
            self.progress.size.1,
            first.duration_since(self.started).as_secs_f64(),
            end.duration_since(first).as_secs_f64(),
            self.frames_drawn,
            self.progress.trace_secs
        );
        Ok(Flow::Exit(0))
    }

    fn finish_motion(&mut self) -> Flow {
        let n = self.motion_secs.len().max(1) as f64;
        let mean = self.motion_secs.iter().sum::<f64>() / n;
        let worst = self.motion_secs.iter().cloned().fold(0.0, f64::max);
        println!(
            "view: moving: mean frame {:.1} ms, worst {:.1} ms over {} frames, preview {}x{} of {}x{}",
            mean * 1e3,
            worst * 1e3,
            self.motion_secs.len(),
            self.progress.preview_size.0,
            self.progress.preview_size.1,
            self.progress.size.0,
            self.progress.size.1
        );
        Flow::Exit(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screenshots_never_overwrite() {
        let dir = crate::testing::Scratch::new("view-shot");
        let scene = Path::new("scenes/showcase.toml");
        let first = screenshot_path(scene, dir.path());
        assert_eq!(first, dir.join("showcase-view.png"));
        std::fs::write(&first, b"x").unwrap();
        let second = screenshot_path(scene, dir.path());
        assert_eq!(second, dir.join("showcase-view-1.png"));
        std::fs::write(&second, b"x").unwrap();
        assert_eq!(screenshot_path(scene, dir.path()), dir.join("showcase-view-2.png"));
    }
}
