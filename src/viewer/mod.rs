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

pub mod accumulate;
pub mod camera;
pub mod display;
pub mod progressive;
pub mod watch;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use crate::error::Error;
use crate::gpu::context::{self, WindowContext};
use crate::gpu::renderer::{map_read, GpuRenderer, SceneBuffers};
use crate::image::Image;
use crate::scene::build::{set_camera, RenderOptions, SceneData};
use crate::scene::Scene;
use crate::shared::FrameRecord;

use accumulate::{AccumulatePass, GpuBand};
use camera::{Controller, FlyKeys};
use display::{DisplayPass, GpuDisplay};
use progressive::{BandPlanner, SampleOrder};
use watch::Watcher;

/// Seconds of tracing per frame the viewer aims for.
pub const FRAME_BUDGET_SECS: f64 = 0.03;
/// The camera counts as moving until it has been still this long: a pass
/// does not start between two mouse events of one drag.
const SETTLE: Duration = Duration::from_millis(120);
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
  P                   save the image as <scene>-view.png (never overwrites)
  H                   print this list
  Esc                 quit";

/// What `glint view` was asked to do.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// The scene file.
    pub scene: PathBuf,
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
fn no_display(e: &winit::error::EventLoopError) -> Error {
    let set = |v: &str| std::env::var_os(v).is_some_and(|s| !s.is_empty());
    if !set("DISPLAY") && !set("WAYLAND_DISPLAY") && !set("WAYLAND_SOCKET") {
        Error::Usage(
            "glint view needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set (run it in a desktop session, or under Xvfb)".into(),
        )
    } else {
        let shown = std::env::var("DISPLAY").or_else(|_| std::env::var("WAYLAND_DISPLAY")).unwrap_or_default();
        Error::Usage(format!("glint view cannot open a window on display {shown:?}: {e}"))
    }
}

/// Opens the window and runs until it closes (or `--frames` are done).
/// Returns the exit code.
pub fn run(options: ViewOptions) -> Result<i32, Error> {
    let started = Instant::now();
    // Stamp the files before reading them: an edit made while loading is
    // then seen by the first poll
    let mut watcher = Watcher::new(vec![options.scene.clone()]);
    let scene = Scene::load(&options.scene)?;
    // Watch the meshes it references too
    if scene.meshes.iter().any(|m| m.file.is_some()) {
        watcher = Watcher::new(scene.files());
    }
    let event_loop = EventLoop::new().map_err(|e| no_display(&e))?;
    let mut app = App { options, scene: Some((scene, watcher)), viewer: None, outcome: Ok(0), started };
    event_loop.run_app(&mut app).map_err(|e| Error::Gpu(format!("the window's event loop failed: {e}")))?;
    app.outcome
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
                v.window.request_redraw();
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
            viewer.window.request_redraw();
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

/// Which mouse buttons are held.
#[derive(Default)]
struct Buttons {
    left: bool,
    pan: bool,
}

/// Which fly keys are held (W, S, A, D, Q, E).
#[derive(Default)]
struct Held([bool; 6]);

impl Held {
    fn fly_keys(&self) -> FlyKeys {
        let axis = |plus: bool, minus: bool| plus as i8 - minus as i8;
        let k = &self.0;
        FlyKeys { forward: axis(k[0], k[1]), right: axis(k[3], k[2]), up: axis(k[5], k[4]) }
    }
}

/// The window's state: device, surface, scene, buffers and progress.
struct Viewer {
    window: Arc<Window>,
    gpu: WindowContext,
    config: wgpu::SurfaceConfiguration,
    display: DisplayPass,
    accumulate: AccumulatePass,
    accumulate_group: wgpu::BindGroup,
    renderer: GpuRenderer,
    kinds: (Vec<u32>, Vec<u32>),
    scene: Scene,
    scene_path: PathBuf,
    data: SceneData,
    frame: FrameRecord,
    buffers: SceneBuffers,
    sums: wgpu::Buffer,
    preview: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// Image size: the window's inner size.
    size: (u32, u32),
    preview_size: (u32, u32),
    preview_divisor: u32,
    order: SampleOrder,
    /// Complete passes in `sums`.
    passes: u32,
    /// Rows of the pass in progress already traced.
    row: u32,
    planner: BandPlanner,
    controller: Controller,
    fixed_camera: bool,
    buttons: Buttons,
    held: Held,
    cursor: Option<(f64, f64)>,
    last_motion: Option<Instant>,
    camera_dirty: bool,
    preview_stale: bool,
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
    first_trace: Option<Instant>,
    trace_secs: f64,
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
        let attributes = Window::default_attributes()
            .with_title("glint view")
            .with_inner_size(winit::dpi::PhysicalSize::new(width, height));
        let window = Arc::new(
            event_loop.create_window(attributes).map_err(|e| Error::Usage(format!("cannot open a window: {e}")))?,
        );
        let gpu = context::acquire_for_window(Box::new(event_loop.owned_display_handle()), window.clone())?;

        // Configure the surface: a plain 8-bit format, no vsync wait
        let caps = gpu.surface.get_capabilities(&gpu.adapter);
        let format = display::choose_format(&caps.formats)
            .ok_or_else(|| Error::Gpu("the window's surface offers no format".into()))?;
        let inner = window.inner_size();
        let size = (inner.width.max(1), inner.height.max(1));
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.0,
            height: size.1,
            present_mode: wgpu::PresentMode::AutoNoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        gpu.surface.configure(&gpu.gpu.device, &config);
        let display = DisplayPass::new(&gpu.gpu.device, format);
        let accumulate = AccumulatePass::new(&gpu.gpu.device);

        let order = match options.frames {
            Some(n) => SampleOrder::identity(n),
            None => SampleOrder::spread(options.spp_limit),
        };
        let (data, frame) = build(&scene, size, order.spp, &scene.camera);
        let renderer = GpuRenderer::for_scene(&gpu.gpu.device, &gpu.gpu.queue, &data)?;
        let kinds = (data.kinds(), data.walked_kinds());
        let (buffers, sums, preview, bind_group) = allocate(&gpu.gpu.device, &renderer, &display, &data, &frame)?;
        let accumulate_group = accumulate.bind(&gpu.gpu.device, buffers.tile_pixels(), &sums);
        println!(
            "view: loaded {} ({}x{}) on {}",
            options.scene.display(),
            size.0,
            size.1,
            context::describe(&gpu.gpu.info)
        );
        let now = Instant::now();
        let mut viewer = Viewer {
            window,
            config,
            display,
            accumulate,
            accumulate_group,
            renderer,
            kinds,
            controller: Controller::new(scene.camera),
            scene_path: options.scene.clone(),
            watcher,
            scene,
            data,
            frame,
            buffers,
            sums,
            preview,
            bind_group,
            size,
            preview_size: (1, 1),
            preview_divisor: 4,
            order,
            passes: 0,
            row: 0,
            planner: BandPlanner::new(FRAME_BUDGET_SECS),
            fixed_camera: options.frames.is_some() || options.simulate_motion.is_some(),
            buttons: Buttons::default(),
            held: Held::default(),
            cursor: None,
            last_motion: None,
            camera_dirty: false,
            preview_stale: true,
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
            first_trace: None,
            trace_secs: 0.0,
            last_title: now,
            rays_seen: 0,
            rays_at: now,
            mrays: 0.0,
            gpu,
        };
        viewer.update_title();
        Ok(viewer)
    }

    fn device(&self) -> &wgpu::Device {
        &self.gpu.gpu.device
    }

    fn queue(&self) -> &wgpu::Queue {
        &self.gpu.gpu.queue
    }

    /// Whether there is work for another frame now.
    fn busy(&self, now: Instant) -> bool {
        self.moving(now)
            || self.controller.flying()
            || self.camera_dirty
            || self.passes < self.order.len()
            || self.simulate_motion.is_some()
    }

    fn moving(&self, now: Instant) -> bool {
        self.last_motion.is_some_and(|t| now.duration_since(t) < SETTLE)
    }

    /// Forgets the sums: the next pass starts from nothing.
    fn reset(&mut self) {
        self.passes = 0;
        self.row = 0;
        self.preview_stale = true;
    }

    fn camera_moved(&mut self) {
        self.camera_dirty = true;
        self.last_motion = Some(Instant::now());
    }

    /// Reloads the scene after a change on disk; on an error keeps
    /// everything as it was and shows the error.
    fn reload(&mut self) {
        let scene = match Scene::load(&self.scene_path) {
            Ok(s) => s,
            Err(e) => return self.show_error(Error::from(e)),
        };
        let (data, frame) = build(&scene, self.size, self.order.spp, &self.controller.camera);
        // Rebuild the pipeline only when the shape kinds change
        let kinds = (data.kinds(), data.walked_kinds());
        if kinds != self.kinds {
            match GpuRenderer::for_scene(self.device(), self.queue(), &data) {
                Ok(r) => {
                    self.renderer = r;
                    self.kinds = kinds;
                }
                Err(e) => return self.show_error(e),
            }
        }
        if let Err(e) = self.install(data, frame) {
            return self.show_error(e);
        }
        self.controller.set_home(scene.camera);
        // The meshes may have changed with the scene: watch the new list
        let files = scene.files();
        if !files.iter().eq(self.watcher.paths()) {
            self.watcher = Watcher::new(files);
        }
        self.scene = scene;
        self.camera_dirty = true;
        self.error = None;
        self.reloads += 1;
        println!("view: reloaded {}", self.scene_path.display());
        self.update_title();
    }

    fn show_error(&mut self, e: Error) {
        eprintln!("error: {e}");
        self.error = Some(e.to_string());
        self.update_title();
    }

    /// Makes `data` the scene traced, with new buffers, from nothing.
    fn install(&mut self, data: SceneData, frame: FrameRecord) -> Result<(), Error> {
        let (buffers, sums, preview, bind_group) =
            allocate(self.device(), &self.renderer, &self.display, &data, &frame)?;
        self.accumulate_group = self.accumulate.bind(self.device(), buffers.tile_pixels(), &sums);
        self.data = data;
        self.frame = frame;
        self.buffers = buffers;
        self.sums = sums;
        self.preview = preview;
        self.bind_group = bind_group;
        self.rays_seen = 0;
        self.reset();
        Ok(())
    }

    fn resize(&mut self, width: u32, height: u32) -> Result<(), Error> {
        if width == 0 || height == 0 || (width, height) == self.size {
            return Ok(());
        }
        self.size = (width, height);
        self.config.width = width;
        self.config.height = height;
        self.gpu.surface.configure(&self.gpu.gpu.device, &self.config);
        let (data, frame) = build(&self.scene, self.size, self.order.spp, &self.controller.camera);
        self.install(data, frame)?;
        self.planner = BandPlanner::new(FRAME_BUDGET_SECS);
        self.window.request_redraw();
        Ok(())
    }

    fn handle(&mut self, event: WindowEvent) -> Result<Flow, Error> {
        match event {
            WindowEvent::CloseRequested => return Ok(Flow::Exit(0)),
            WindowEvent::Resized(s) => self.resize(s.width, s.height)?,
            WindowEvent::RedrawRequested => return self.frame(),
            WindowEvent::Focused(false) => {
                self.held = Held::default();
                self.buttons = Buttons::default();
                self.controller.keys = FlyKeys::default();
            }
            WindowEvent::KeyboardInput { event, .. } => return self.key(event),
            WindowEvent::MouseInput { state, button, .. } => {
                let down = state == ElementState::Pressed;
                match button {
                    MouseButton::Left => self.buttons.left = down,
                    MouseButton::Right | MouseButton::Middle => self.buttons.pan = down,
                    _ => {}
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (x, y) = (position.x, position.y);
                if let Some((px, py)) = self.cursor {
                    let (dx, dy) = (x - px, y - py);
                    if !self.fixed_camera && (dx != 0.0 || dy != 0.0) {
                        if self.buttons.left {
                            self.controller.drag_orbit(dx, dy);
                            self.camera_moved();
                        } else if self.buttons.pan {
                            self.controller.drag_pan(dx, dy, self.size.1 as f64);
                            self.camera_moved();
                        }
                    }
                }
                self.cursor = Some((x, y));
            }
            WindowEvent::CursorLeft { .. } => self.cursor = None,
            WindowEvent::MouseWheel { delta, .. } => {
                let notches = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y as f64,
                    // Trackpads: about 40 pixels per notch
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                if !self.fixed_camera && notches != 0.0 {
                    self.controller.wheel(notches);
                    self.camera_moved();
                }
            }
            _ => {}
        }
        Ok(Flow::Continue)
    }

    fn key(&mut self, event: KeyEvent) -> Result<Flow, Error> {
        let PhysicalKey::Code(code) = event.physical_key else { return Ok(Flow::Continue) };
        let down = event.state == ElementState::Pressed;
        let fly = [KeyCode::KeyW, KeyCode::KeyS, KeyCode::KeyA, KeyCode::KeyD, KeyCode::KeyQ, KeyCode::KeyE];
        if let Some(i) = fly.iter().position(|&k| k == code) {
            if !self.fixed_camera {
                self.held.0[i] = down;
                self.controller.keys = self.held.fly_keys();
            }
            return Ok(Flow::Continue);
        }
        if !down || event.repeat {
            return Ok(Flow::Continue);
        }
        match code {
            KeyCode::Escape => return Ok(Flow::Exit(0)),
            KeyCode::KeyH => println!("{KEY_HELP}"),
            KeyCode::KeyR if !self.fixed_camera => {
                self.controller.reset();
                self.camera_moved();
            }
            KeyCode::KeyP => {
                let path = screenshot_path(&self.scene_path, Path::new("."));
                match self.save(&path) {
                    Ok(()) => println!("view: saved {}", path.display()),
                    Err(e) => eprintln!("error: {e}"),
                }
            }
            _ => {}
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
            if self.motion_secs.len() as u32 >= n {
                return Ok(self.finish_motion());
            }
            self.controller.camera = camera::orbit(&self.controller.camera, 0.02, 0.0);
            self.camera_moved();
        }
        if self.controller.update(dt) {
            self.camera_moved();
        }
        if self.camera_dirty {
            set_camera(&mut self.frame, &self.controller.camera);
            self.camera_dirty = false;
            self.reset();
        }

        // Trace: the preview while moving, else bands of the next pass
        if self.moving(now) || (self.preview_stale && self.frames.is_none()) {
            // Between the events of one drag the view may not have changed
            if self.preview_stale {
                self.trace_preview()?;
            }
        } else {
            self.trace_bands()?;
        }
        self.draw();

        if now.duration_since(self.last_title) >= TITLE_INTERVAL {
            self.update_title();
        }
        if let Some(n) = self.frames {
            if self.reloads >= self.after_reloads && self.passes >= n {
                return self.finish_frames();
            }
        }
        Ok(Flow::Continue)
    }

    /// Traces one sample of the reduced-size preview.
    fn trace_preview(&mut self) -> Result<(), Error> {
        let (w, h) = self.size;
        let d = self.preview_divisor;
        let (pw, ph) = (w.div_ceil(d).max(1), h.div_ceil(d).max(1));
        let mut frame = self.frame;
        frame.width = pw;
        frame.height = ph;
        set_camera(&mut frame, &self.controller.camera);
        frame.spp = 1;
        frame.sample_base = 0;
        frame.pass_samples = 1;
        frame.accumulate = 0;
        (frame.tile_x, frame.tile_y, frame.tile_width, frame.tile_height) = (0, 0, pw, ph);

        let t = Instant::now();
        self.renderer.trace_pass(self.device(), self.queue(), &self.buffers, &frame)?;
        let bytes = pw as u64 * ph as u64 * 16;
        let mut encoder = self.device().create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(self.buffers.tile_pixels(), 0, &self.preview, 0, bytes);
        self.queue().submit([encoder.finish()]);
        self.wait()?;
        let secs = t.elapsed().as_secs_f64();
        self.preview_divisor = progressive::next_divisor(d, secs, FRAME_BUDGET_SECS, w, h);
        self.preview_size = (pw, ph);
        self.preview_stale = false;
        Ok(())
    }

    /// Traces bands of the pass in progress until the frame's budget is
    /// spent or the passes are done.
    fn trace_bands(&mut self) -> Result<(), Error> {
        let h = self.size.1;
        let mut spent = 0.0;
        while self.passes < self.order.len() {
            let rows = self.planner.next_rows(self.row, h, spent);
            if rows == 0 {
                break;
            }
            self.first_trace.get_or_insert_with(Instant::now);
            let t = Instant::now();
            let sample = self.order.order[self.passes as usize];
            self.trace_band(self.row, rows, sample)?;
            let secs = t.elapsed().as_secs_f64();
            self.planner.record(rows, secs);
            spent += secs;
            self.trace_secs += secs;
            self.row += rows;
            if self.row >= h {
                self.row = 0;
                self.passes += 1;
                if self.passes == self.order.len() {
                    println!("view: converged at {} samples per pixel", self.passes);
                }
            }
        }
        Ok(())
    }

    /// Adds sample `sample` of rows `y0..y0 + rows` to the sums.
    fn trace_band(&self, y0: u32, rows: u32, sample: u32) -> Result<(), Error> {
        let frame = FrameRecord {
            tile_x: 0,
            tile_y: y0,
            tile_width: self.size.0,
            tile_height: rows,
            sample_base: sample,
            pass_samples: 1,
            accumulate: 0,
            ..self.frame
        };
        self.renderer.trace_pass(self.device(), self.queue(), &self.buffers, &frame)?;
        let band = GpuBand {
            offset: self.size.0 * y0,
            count: self.size.0 * rows,
            overwrite: (self.passes == 0) as u32,
            _pad: 0,
        };
        self.accumulate.add(self.device(), self.queue(), &self.accumulate_group, &band);
        self.wait()
    }

    fn wait(&self) -> Result<(), Error> {
        self.device()
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))
    }

    /// Draws the sums (or the preview) to the window; a frame the surface
    /// cannot give is skipped.
    fn draw(&mut self) {
        let texture = match self.gpu.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.gpu.surface.configure(&self.gpu.gpu.device, &self.config);
                return;
            }
            _ => return,
        };
        let view = texture.texture.create_view(&wgpu::TextureViewDescriptor::default());
        let uniform = GpuDisplay {
            image_size: glam::UVec2::new(self.size.0, self.size.1),
            preview_size: glam::UVec2::new(self.preview_size.0, self.preview_size.1),
            target_size: glam::Vec2::new(self.config.width as f32, self.config.height as f32),
            count: self.passes,
            rows_done: self.row,
            encode_srgb: 0,
            _pad: [0; 3],
        };
        let mut encoder = self.device().create_command_encoder(&Default::default());
        self.display.draw(self.queue(), &mut encoder, &self.bind_group, &view, &uniform);
        self.queue().submit([encoder.finish()]);
        self.window.pre_present_notify();
        self.queue().present(texture);
    }

    fn update_title(&mut self) {
        let now = Instant::now();
        if let Ok(c) = self.renderer.read_counts(self.device(), self.queue(), &self.buffers) {
            let secs = now.duration_since(self.rays_at).as_secs_f64();
            let rays = c.total().saturating_sub(self.rays_seen);
            if secs > 0.0 {
                self.mrays = rays as f64 / secs / 1e6;
            }
            self.rays_seen = c.total();
            self.rays_at = now;
        }
        self.last_title = now;
        let name = self.scene_path.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let title = match &self.error {
            Some(e) => format!("glint view - {name} - ERROR: {e}"),
            None => format!(
                "glint view - {name} - {:.1} ms - {}/{} spp - {:.2} Mrays/s",
                self.frame_secs * 1e3,
                self.passes,
                self.order.len(),
                self.mrays
            ),
        };
        self.window.set_title(&title);
    }

    /// The current image: the sums divided by each row's pass count, as
    /// `gpu::renderer::render` divides them.
    fn image(&self) -> Result<Image, Error> {
        if self.passes == 0 {
            return Err(Error::Usage("nothing to save yet: the first pass is still being traced".into()));
        }
        let (w, h) = self.size;
        let bytes = w as u64 * h as u64 * 16;
        let readback = self.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("view readback"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.device().create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.sums, 0, &readback, 0, bytes);
        self.queue().submit([encoder.finish()]);
        map_read(self.device(), &readback)?;
        let mut pixels = Vec::with_capacity((w * h) as usize);
        {
            let view = readback.slice(..).get_mapped_range().map_err(|e| Error::Gpu(format!("{e}")))?;
            let sums: &[[f32; 4]] = bytemuck::cast_slice(&view);
            for y in 0..h {
                let count = self.passes + (y < self.row) as u32;
                let inv = 1.0 / count as f32;
                for &[r, g, b, _] in &sums[(y * w) as usize..((y + 1) * w) as usize] {
                    pixels.push([r * inv, g * inv, b * inv, 1.0]);
                }
            }
        }
        readback.unmap();
        Ok(Image { width: w, height: h, pixels })
    }

    fn save(&self, path: &Path) -> Result<(), Error> {
        self.image()?.save_png(path)
    }

    fn finish_frames(&mut self) -> Result<Flow, Error> {
        let end = Instant::now();
        if let Some(path) = &self.screenshot {
            self.save(path)?;
            println!("view: saved {}", path.display());
        }
        let first = self.first_trace.unwrap_or(end);
        println!(
            "view: {} samples per pixel at {}x{}: start-up {:.3} s, then {:.3} s in {} frames ({:.3} s tracing)",
            self.passes,
            self.size.0,
            self.size.1,
            first.duration_since(self.started).as_secs_f64(),
            end.duration_since(first).as_secs_f64(),
            self.frames_drawn,
            self.trace_secs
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
            self.preview_size.0,
            self.preview_size.1,
            self.size.0,
            self.size.1
        );
        Flow::Exit(0)
    }
}

/// The render records of `scene` at `size` with `spp`, seen from `camera`.
fn build(scene: &Scene, size: (u32, u32), spp: u32, camera: &crate::scene::Camera) -> (SceneData, FrameRecord) {
    let options = RenderOptions { width: Some(size.0), height: Some(size.1), spp: Some(spp), max_depth: None };
    let (data, mut frame) = crate::scene::build::build(scene, &options);
    set_camera(&mut frame, camera);
    (data, frame)
}

/// The renderer's buffers for `data` with a tile the image's size, the
/// sums and preview buffers, and the display's bind group over them.
fn allocate(
    device: &wgpu::Device,
    renderer: &GpuRenderer,
    display: &DisplayPass,
    data: &SceneData,
    frame: &FrameRecord,
) -> Result<(SceneBuffers, wgpu::Buffer, wgpu::Buffer, wgpu::BindGroup), Error> {
    let bytes = frame.width as u64 * frame.height as u64 * 16;
    let buffers = renderer.upload(device, data, bytes)?;
    let make = |label: &str, extra: wgpu::BufferUsages| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
            mapped_at_creation: false,
        })
    };
    let sums = make("view sums", wgpu::BufferUsages::COPY_SRC);
    let preview = make("view preview", wgpu::BufferUsages::empty());
    let bind_group = display.bind(device, &sums, &preview);
    Ok((buffers, sums, preview, bind_group))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screenshots_never_overwrite() {
        let dir = std::env::temp_dir().join(format!("glint-view-shot-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let scene = Path::new("scenes/showcase.toml");
        let first = screenshot_path(scene, &dir);
        assert_eq!(first, dir.join("showcase-view.png"));
        std::fs::write(&first, b"x").unwrap();
        let second = screenshot_path(scene, &dir);
        assert_eq!(second, dir.join("showcase-view-1.png"));
        std::fs::write(&second, b"x").unwrap();
        assert_eq!(screenshot_path(scene, &dir), dir.join("showcase-view-2.png"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn fly_keys_combine_opposites() {
        let mut held = Held::default();
        held.0[0] = true; // W
        held.0[3] = true; // D
        assert_eq!(held.fly_keys(), FlyKeys { forward: 1, right: 1, up: 0 });
        held.0[1] = true; // S cancels W
        held.0[4] = true; // Q
        assert_eq!(held.fly_keys(), FlyKeys { forward: 0, right: 1, up: -1 });
    }
}
