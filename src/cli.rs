//! The `glint` command line: argument parsing and printing only; the work is
//! done by the library modules it calls.
#![warn(missing_docs)]

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Parser, Subcommand};

use glint::compare::{self, Diff};
use glint::cpu;
use glint::error::{one_line, Error};
use glint::gpu::context::{self, GpuContext};
use glint::gpu::renderer::GpuRenderer;
use glint::gpu::renderer::TILE_SIZE;
use glint::image::{save_rgba8_png, Band, ImageWriter, ToneMap, OUTPUT_EXTENSIONS};
use glint::render::{render_gpu_checked, render_gpu_checked_bands};
use glint::scene::build::{self, frame_record, RenderOptions, SceneData};
use glint::scene::model::{model_scene, ModelOptions, SceneSource};
use glint::scene::validate::MAX_IMAGE_SIDE;
use glint::scene::{Scene, MAX_TRACE_DEPTH};
use glint::shared::FrameRecord;
use glint::viewer::{self, ViewOptions};

/// Largest samples-per-pixel count accepted.
pub const MAX_SPP: u32 = 65536;

/// glint: a Whitted-style GPU ray tracer with a CPU reference path.
#[derive(Debug, Parser)]
#[command(name = "glint", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to a PNG.
    Render(RenderArgs),
    /// Render a scene on the GPU and the CPU and report how far apart they are.
    Compare(CompareArgs),
    /// List the adapters wgpu sees and say which one glint uses.
    Info,
    /// Open a window that refines the scene progressively; reloads it when the file changes.
    View(ViewArgs),
    /// Measure mesh loading, BVH building and rendering for bumpy spheres of growing size.
    Bench(BenchArgs),
}

/// `glint bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Triangle counts to measure (comma-separated).
    #[arg(long, value_delimiter = ',', default_values_t = [1_000usize, 10_000, 100_000, 1_000_000])]
    pub triangles: Vec<usize>,
    /// Frame width in pixels (default 640, or with `--scenes` each scene's).
    #[arg(long)]
    pub width: Option<u32>,
    /// Frame height in pixels (default 480, or with `--scenes` each scene's).
    #[arg(long)]
    pub height: Option<u32>,
    /// Measure the CPU path only.
    #[arg(long)]
    pub cpu: bool,
    /// Print the rows as JSON lines.
    #[arg(long)]
    pub json: bool,
    /// Measure scene files instead of meshes: these, or with no file every
    /// `.toml` in `./scenes`.
    #[arg(long, num_args = 0.., value_name = "SCENE")]
    pub scenes: Option<Vec<PathBuf>>,
    /// With `--scenes`: frames traced per scene and path (the table shows
    /// the fastest and slowest).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Create one scene's render pipeline and print its seconds (what
    /// `--scenes` runs in a fresh process for the cold and warm figures).
    #[arg(long, hide = true, value_name = "SCENE")]
    pub pipeline_only: Option<PathBuf>,
}

/// Image size overrides shared by the subcommands.
#[derive(Debug, Args, Clone, Copy)]
pub struct SizeArgs {
    /// Image width in pixels (default: the scene's camera.width).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels (default: the scene's camera.height).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel: 1 traces each pixel centre, more is stratified jitter.
    #[arg(long)]
    pub spp: Option<u32>,
    /// Longest ray path (default: the scene's render.max_depth).
    #[arg(long = "max-depth")]
    pub max_depth: Option<u32>,
}

/// How a scene is built around model files (`scene::model`).
#[derive(Debug, Args, Clone, Copy)]
pub struct ModelArgs {
    /// Model files: leave out the floor under the model.
    #[arg(long = "no-floor")]
    pub no_floor: bool,
    /// Model files: use the glTF file's camera N (0-based; default: its
    /// first, if it has any).
    #[arg(long, value_name = "N")]
    pub camera: Option<usize>,
    /// Model files: show the glTF file's scene N (0-based; default: its
    /// default scene).
    #[arg(long = "scene", value_name = "N")]
    pub gltf_scene: Option<usize>,
}

impl ModelArgs {
    /// The scene source of `paths`: a scene file, or model files with these options.
    pub fn source(&self, paths: &[PathBuf]) -> Result<SceneSource, Error> {
        let source = SceneSource::new(
            paths,
            ModelOptions { floor: !self.no_floor, camera: self.camera, gltf_scene: self.gltf_scene },
        )?;
        if matches!(source, SceneSource::File(_))
            && (self.no_floor || self.camera.is_some() || self.gltf_scene.is_some())
        {
            return Err(Error::usage("--no-floor, --camera and --scene are for model files, not scene files"));
        }
        Ok(source)
    }
}

/// `glint render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene file (TOML), or one or more model files (.obj, .gltf,
    /// .glb, .ply) to frame, light and render.
    #[arg(required = true, num_args = 1.., value_name = "SCENE")]
    pub scene: Vec<PathBuf>,
    /// Output image: .png (8-bit sRGB), .exr (OpenEXR, linear 32-bit
    /// float) or .hdr (Radiance, linear); default: the scene's file stem
    /// with .png, in the current folder.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Scale the image by 2^STOPS before writing it (any format).
    #[arg(long, default_value_t = 0.0, value_name = "STOPS", allow_negative_numbers = true)]
    pub exposure: f32,
    /// How a PNG shows values above 1: `clamp` them, or `reinhard`
    /// (x / (1 + x) per channel). EXR and HDR keep the values.
    #[arg(long, value_enum, default_value_t = ToneMapArg::Clamp)]
    pub tonemap: ToneMapArg,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub size: SizeArgs,
    /// Render on the CPU reference path.
    #[arg(long, conflicts_with = "gpu")]
    pub cpu: bool,
    /// Render on the GPU; fail if there is no Vulkan adapter.
    #[arg(long)]
    pub gpu: bool,
    /// Print the time split, ray counts and Mrays/s.
    #[arg(long)]
    pub stats: bool,
    /// When the GPU fails (out of memory, lost, a scene beyond its limits),
    /// render on the CPU path with a warning rather than stop.
    #[arg(long, conflicts_with = "cpu")]
    pub fallback: bool,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub model: ModelArgs,
    /// Model files: print the scene built around them (scene-file text to
    /// start editing from) and exit.
    #[arg(long = "print-scene")]
    pub print_scene: bool,
}

/// `--tonemap`: see `image::ToneMap`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ToneMapArg {
    /// Clamp each channel to [0, 1].
    Clamp,
    /// x / (1 + x) per channel.
    Reinhard,
}

/// `glint compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The scene file (TOML), or model files.
    #[arg(required = true, num_args = 1.., value_name = "SCENE")]
    pub scene: Vec<PathBuf>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub model: ModelArgs,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub size: SizeArgs,
    /// Write an image of the per-channel differences (scaled 16x) here.
    #[arg(long)]
    pub diff: Option<PathBuf>,
    /// Print the figures as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `glint view`.
#[derive(Debug, Args)]
pub struct ViewArgs {
    /// The scene file (TOML), or one or more model files (.obj, .gltf,
    /// .glb, .ply) to frame and light.
    #[arg(required = true, num_args = 1.., value_name = "SCENE")]
    pub scene: Vec<PathBuf>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub model: ModelArgs,
    /// Window inner width in pixels (default: the scene's camera.width).
    #[arg(long)]
    pub width: Option<u32>,
    /// Window inner height in pixels (default: the scene's camera.height).
    #[arg(long)]
    pub height: Option<u32>,
    /// Stop refining after this many samples per pixel.
    #[arg(long = "spp-limit", default_value_t = 1024)]
    pub spp_limit: u32,
    /// Trace N passes (N samples per pixel, those of `render --spp N`) with the camera fixed, then exit;
    /// the count restarts when the scene is reloaded.
    #[arg(long)]
    pub frames: Option<u32>,
    /// Save the image here once the --frames are done.
    #[arg(long, requires = "frames")]
    pub screenshot: Option<PathBuf>,
    /// Start counting --frames only after the scene has been reloaded this many times.
    #[arg(long = "after-reloads", default_value_t = 0, requires = "frames")]
    pub after_reloads: u32,
    /// Orbit the camera for N frames, print the mean frame time, exit (a measurement).
    #[arg(long = "simulate-motion", hide = true, conflicts_with = "frames")]
    pub simulate_motion: Option<u32>,
}

/// Runs the command line and returns the process exit code.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", one_line(&e.to_string()));
            e.exit_code()
        }
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<i32, Error> {
    match cli.command {
        Command::Render(args) => render(&args),
        Command::Compare(args) => compare_paths(&args),
        Command::Info => info(),
        Command::View(args) => view(args),
        Command::Bench(args) => bench(&args),
    }
}

fn bench(args: &BenchArgs) -> Result<i32, Error> {
    if let Some(path) = &args.pipeline_only {
        let ctx = context::acquire()?;
        println!("pipeline_secs {}", glint::bench::pipeline_only(path, &ctx)?);
        return Ok(0);
    }
    if let Some(scenes) = &args.scenes {
        return bench_scenes(args, scenes);
    }
    for &n in &args.triangles {
        if !(1..=10_000_000).contains(&n) {
            return Err(Error::usage(format!("--triangles must be between 1 and 10000000, not {n}")));
        }
    }
    let options = render_options(&SizeArgs {
        width: Some(args.width.unwrap_or(640)),
        height: Some(args.height.unwrap_or(480)),
        spp: None,
        max_depth: None,
    })?;
    let (width, height) = (options.width.unwrap_or(640), options.height.unwrap_or(480));
    let ctx = if args.cpu { None } else { Some(context::acquire()?) };
    match &ctx {
        Some(ctx) => eprintln!("GPU: {}", context::describe(&ctx.info)),
        None => eprintln!("GPU: not measured (--cpu)"),
    }
    eprintln!("CPU: {} threads; frames {width}x{height}, 1 spp, one light", rayon::current_num_threads());
    if !args.json {
        println!(
            "{:>10} {:>9} {:>9} {:>10} {:>6} {:>11} {:>10} {:>9} {:>10} {:>9}",
            "triangles", "load s", "BVH s", "Mtri/s", "SAH", "GPU B/tri", "GPU s", "GPU Mr/s", "CPU s", "CPU Mr/s"
        );
    }
    let json = args.json;
    let mut report = |r: &glint::bench::BenchRow| {
        let mrays = |(secs, rays): (f64, u64)| rays as f64 / secs / 1e6;
        let per_tri = (r.gpu_bytes - r.bvh_bytes) as f64 / r.triangles as f64;
        let bvh_per_tri = r.bvh_bytes as f64 / r.triangles as f64;
        if json {
            let gpu =
                r.gpu.map_or("null".to_owned(), |g| format!("{{\"secs\": {}, \"mrays_per_s\": {}}}", g.0, mrays(g)));
            println!(
                "{{\"triangles\": {}, \"load_secs\": {}, \"bvh_secs\": {}, \"sah_cost\": {}, \"gpu_bytes_per_triangle\": {per_tri}, \"bvh_bytes_per_triangle\": {bvh_per_tri}, \"gpu\": {gpu}, \"cpu\": {{\"secs\": {}, \"mrays_per_s\": {}}}}}",
                r.triangles, r.load_secs, r.bvh_secs, r.sah_cost, r.cpu.0, mrays(r.cpu)
            );
        } else {
            let (gs, gm) =
                r.gpu.map_or(("-".to_owned(), "-".to_owned()), |g| (format!("{:.3}", g.0), format!("{:.2}", mrays(g))));
            println!(
                "{:>10} {:>9.3} {:>9.3} {:>10.2} {:>6.1} {:>11} {:>10} {:>9} {:>10.3} {:>9.2}",
                r.triangles,
                r.load_secs,
                r.bvh_secs,
                r.triangles as f64 / r.bvh_secs / 1e6,
                r.sah_cost,
                format!("{per_tri:.0}+{bvh_per_tri:.0}"),
                gs,
                gm,
                r.cpu.0,
                mrays(r.cpu)
            );
        }
    };
    glint::bench::run(&args.triangles, width, height, ctx.as_ref(), &std::env::temp_dir(), &mut report)?;
    Ok(0)
}

/// `glint bench --scenes`: the table (or JSON lines) of [`glint::bench::run_scenes`].
fn bench_scenes(args: &BenchArgs, scenes: &[PathBuf]) -> Result<i32, Error> {
    let paths: Vec<PathBuf> = if scenes.is_empty() {
        let dir = Path::new("scenes");
        let entries = std::fs::read_dir(dir)
            .map_err(|e| Error::usage(format!("--scenes with no file reads ./scenes, which cannot be read: {e}")))?;
        let mut v: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        v.sort();
        v
    } else {
        scenes.to_vec()
    };
    if !(1..=100).contains(&args.repeat) {
        return Err(Error::usage(format!("--repeat must be between 1 and 100, not {}", args.repeat)));
    }
    let options = render_options(&SizeArgs { width: args.width, height: args.height, spp: None, max_depth: None })?;
    let size = (options.width, options.height);
    let ctx = if args.cpu { None } else { Some(context::acquire()?) };
    match &ctx {
        Some(ctx) => eprintln!("GPU: {}", context::describe(&ctx.info)),
        None => eprintln!("GPU: not measured (--cpu)"),
    }
    eprintln!("CPU: {} threads; 1 spp; {} frames per scene and path", rayon::current_num_threads(), args.repeat);
    if !args.json {
        println!(
            "{:<16} {:>9} {:>5} {:>8} {:>9} {:>9} {:>9} {:>15} {:>9} {:>15} {:>9} {:>7}",
            "scene",
            "size",
            "kinds",
            "build s",
            "cold s",
            "warm s",
            "pipe s",
            "GPU trace s",
            "GPU Mr/s",
            "CPU trace s",
            "CPU Mr/s",
            "CPU/GPU"
        );
    }
    let json = args.json;
    let opt = |x: Option<f64>| x.map_or("null".to_owned(), |v| format!("{v}"));
    let cell = |x: Option<f64>| x.map_or("-".to_owned(), |v| format!("{v:.3}"));
    let range = |t: &glint::bench::Timing| format!("{:.3}-{:.3}", t.best(), t.worst());
    let mut report = |r: &glint::bench::SceneRow| {
        if json {
            let timing = |t: &glint::bench::Timing| {
                let secs: Vec<String> = t.secs.iter().map(|s| s.to_string()).collect();
                format!(
                    "{{\"secs\": [{}], \"primary\": {}, \"shadow\": {}, \"secondary\": {}, \"mrays_per_s\": {}}}",
                    secs.join(", "),
                    t.counts.primary,
                    t.counts.shadow,
                    t.counts.secondary,
                    t.mrays_per_s()
                )
            };
            println!(
                "{{\"scene\": {:?}, \"width\": {}, \"height\": {}, \"kinds\": {}, \"build_secs\": {}, \"cold_pipeline_secs\": {}, \"warm_pipeline_secs\": {}, \"pipeline_secs\": {}, \"gpu\": {}, \"cpu\": {}}}",
                r.scene,
                r.size.0,
                r.size.1,
                r.kinds,
                r.build_secs,
                opt(r.cold_pipeline_secs),
                opt(r.warm_pipeline_secs),
                opt(r.pipeline_secs),
                r.gpu.as_ref().map_or("null".to_owned(), timing),
                timing(&r.cpu)
            );
        } else {
            let speedup = r.gpu.as_ref().map_or("-".to_owned(), |g| format!("{:.2}", r.cpu.best() / g.best()));
            println!(
                "{:<16} {:>9} {:>5} {:>8.3} {:>9} {:>9} {:>9} {:>15} {:>9} {:>15} {:>9.2} {:>7}",
                r.scene,
                format!("{}x{}", r.size.0, r.size.1),
                r.kinds,
                r.build_secs,
                cell(r.cold_pipeline_secs),
                cell(r.warm_pipeline_secs),
                cell(r.pipeline_secs),
                r.gpu.as_ref().map_or("-".to_owned(), range),
                r.gpu.as_ref().map_or("-".to_owned(), |g| format!("{:.2}", g.mrays_per_s())),
                range(&r.cpu),
                r.cpu.mrays_per_s(),
                speedup
            );
        }
    };
    glint::bench::run_scenes(&paths, size, args.repeat, ctx.as_ref(), &mut report)?;
    Ok(0)
}

/// Checks the flags and turns them into render options.
pub fn render_options(size: &SizeArgs) -> Result<RenderOptions, Error> {
    let check = |v: Option<u32>, flag: &str, max: u32| match v {
        Some(x) if x < 1 || x > max => Err(Error::usage(format!("--{flag} must be between 1 and {max}, not {x}"))),
        _ => Ok(v),
    };
    Ok(RenderOptions {
        width: check(size.width, "width", MAX_IMAGE_SIDE)?,
        height: check(size.height, "height", MAX_IMAGE_SIDE)?,
        spp: check(size.spp, "spp", MAX_SPP)?,
        max_depth: check(size.max_depth, "max-depth", MAX_TRACE_DEPTH)?,
    })
}

/// The default output of a scene: its file stem with `.png`, in the
/// current folder.
pub fn default_output(scene: &Path) -> PathBuf {
    let stem = scene.file_stem().map(|s| s.to_os_string()).unwrap_or_else(|| "render".into());
    let mut name = stem;
    name.push(".png");
    PathBuf::from(name)
}

fn check_png_path(path: &Path) -> Result<(), Error> {
    check_output_path(path, &["png"])
}

/// An output path whose extension is one of `extensions` (any case), in a
/// folder that exists.
fn check_output_path(path: &Path, extensions: &[&str]) -> Result<(), Error> {
    let ok =
        path.extension().and_then(|e| e.to_str()).is_some_and(|e| extensions.iter().any(|x| e.eq_ignore_ascii_case(x)));
    if !ok {
        let what = extensions.iter().map(|e| format!(".{e}")).collect::<Vec<_>>().join(", ");
        return Err(Error::usage(format!("{}: output must be a {what} file", path.display())));
    }
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => {
            Err(Error::usage(format!("{}: folder {} does not exist", path.display(), dir.display())))
        }
        _ => Ok(()),
    }
}

/// A progress bar on stderr when it is a terminal (hidden otherwise).
fn progress_bar(what: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({elapsed})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(what.to_owned());
    bar
}

/// A device when one exists. `Err` only when `required` and there is none.
fn gpu_context(required: bool) -> Result<Option<GpuContext>, Error> {
    match context::acquire() {
        Ok(ctx) => Ok(Some(ctx)),
        Err(e) if required => Err(e),
        Err(e) => {
            eprintln!("warning: {e}; rendering on the CPU");
            Ok(None)
        }
    }
}

/// The progress of a render on stderr: a bar on a terminal, and otherwise
/// a line at every tenth of the work and at least every 10 seconds
/// (percent, rays per second, time left), so logs of long renders show it.
struct Progress {
    bar: indicatif::ProgressBar,
    terminal: bool,
    start: Instant,
    /// Rays traced so far (set as bands finish).
    rays: std::sync::atomic::AtomicU64,
    /// The tenth last reported, and when.
    last: std::sync::Mutex<(u64, Instant)>,
}

impl Progress {
    fn new(what: &str) -> Self {
        use std::io::IsTerminal;
        let now = Instant::now();
        Progress {
            bar: progress_bar(what),
            terminal: std::io::stderr().is_terminal(),
            start: now,
            rays: std::sync::atomic::AtomicU64::new(0),
            // No line yet: the first comes when the quiet time ends
            last: std::sync::Mutex::new((u64::MAX, now)),
        }
    }

    /// `done` of `total` units of work are done.
    fn update(&self, done: u32, total: u32) {
        self.bar.set_length(u64::from(total));
        self.bar.set_position(u64::from(done));
        if self.terminal || total == 0 {
            return;
        }
        // Quiet for the first two seconds: a short render needs no log
        let now = Instant::now();
        let elapsed = now.duration_since(self.start).as_secs_f64();
        if elapsed < 2.0 {
            return;
        }
        let tenth = u64::from(done) * 10 / u64::from(total);
        let Ok(mut last) = self.last.lock() else { return };
        if last.0 == u64::MAX || tenth > last.0 || now.duration_since(last.1).as_secs_f64() >= 10.0 {
            *last = (tenth, now);
            let fraction = f64::from(done) / f64::from(total);
            let left = if fraction > 0.0 { elapsed * (1.0 - fraction) / fraction } else { f64::NAN };
            // The rays are counted as bands finish
            let rays = self.rays.load(std::sync::atomic::Ordering::Relaxed) as f64;
            let speed = if rays > 0.0 { format!(", {:.2} Mrays/s", rays / elapsed / 1e6) } else { String::new() };
            eprintln!(
                "tracing: {:.0}% ({done}/{total}){speed}, {elapsed:.1} s elapsed, about {left:.0} s left",
                100.0 * fraction
            );
        }
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// The flag a Ctrl-C sets (installed once; `None` where no handler could
/// be installed): a render stops at its next band and removes its
/// temporary file.
fn interrupted() -> Option<&'static std::sync::atomic::AtomicBool> {
    static FLAG: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    static INSTALLED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok =
        *INSTALLED.get_or_init(|| ctrlc::set_handler(|| FLAG.store(true, std::sync::atomic::Ordering::SeqCst)).is_ok());
    ok.then_some(&FLAG)
}

/// Where a render goes: the output file and how values are written.
struct Target<'a> {
    output: &'a Path,
    exposure: f32,
    tone: ToneMap,
}

/// What a render did, for the summary and `--stats`.
struct Rendered {
    counts: glint::shared::RayCounts,
    pipeline_secs: f64,
    /// Tracing, the image writing between the bands excluded.
    trace_secs: f64,
    write_secs: f64,
    adapter: String,
}

/// The sink of a render's bands: each band of rows goes to the image file as
/// soon as it is done, so memory is one band whatever the size; a Ctrl-C
/// stops the render at the next band (the writer, dropped unfinished,
/// removes its temporary file: no file is left).
fn band_sink<'a>(
    writer: &'a mut ImageWriter,
    progress: &'a Progress,
    write_secs: &'a mut f64,
) -> impl FnMut(Band<'_>) -> Result<(), Error> + 'a {
    let stop = interrupted();
    move |band: Band<'_>| {
        if stop.is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst)) {
            return Err(Error::Interrupted);
        }
        progress.rays.store(band.rays, std::sync::atomic::Ordering::Relaxed);
        let t = Instant::now();
        writer.write_rows(band.pixels)?;
        *write_secs += t.elapsed().as_secs_f64();
        Ok(())
    }
}

/// Renders `frame` on the GPU into the target file, pixels the driver cut
/// short traced again on the CPU path (with a warning).
fn render_gpu_to(
    ctx: &GpuContext,
    data: &SceneData,
    frame: &FrameRecord,
    target: &Target<'_>,
) -> Result<Rendered, Error> {
    // The driver compiles the program of a new combination of shape kinds
    // from nothing (seconds on lavapipe); a spinner says so on a terminal
    let t = Instant::now();
    let spinner = indicatif::ProgressBar::new_spinner();
    spinner.set_message("compiling shaders (first run for these shape kinds)");
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let renderer = GpuRenderer::for_scene(&ctx.device, &ctx.queue, data);
    spinner.finish_and_clear();
    let renderer = renderer?;
    let pipeline_secs = t.elapsed().as_secs_f64();

    let mut writer = ImageWriter::create(target.output, frame.width, frame.height, target.exposure, target.tone)?;
    let progress = Progress::new("tracing");
    let mut write_secs = 0.0;
    let done = render_gpu_checked_bands(
        &renderer,
        &ctx.device,
        &ctx.queue,
        data,
        frame,
        &|done, total| progress.update(done, total),
        &mut band_sink(&mut writer, &progress, &mut write_secs),
    )?;
    progress.finish();
    if let Some(warning) = done.warning((frame.width * frame.height) as usize) {
        eprintln!("warning: {warning}");
    }
    let t = Instant::now();
    writer.finish()?;
    write_secs += t.elapsed().as_secs_f64();
    let mut counts = done.counts;
    counts.add(&done.retrace_counts);
    let trace_secs = (done.trace_secs + done.retrace_secs - write_secs).max(0.0);
    Ok(Rendered { counts, pipeline_secs, trace_secs, write_secs, adapter: context::describe(&ctx.info) })
}

/// Renders `frame` on the CPU path into the target file.
fn render_cpu_to(data: &SceneData, frame: &FrameRecord, target: &Target<'_>) -> Result<Rendered, Error> {
    let mut writer = ImageWriter::create(target.output, frame.width, frame.height, target.exposure, target.tone)?;
    let progress = Progress::new("tracing");
    let mut write_secs = 0.0;
    let t = Instant::now();
    let counts = cpu::render_bands(
        data,
        frame,
        TILE_SIZE,
        &|done, total| progress.update(done, total),
        &mut band_sink(&mut writer, &progress, &mut write_secs),
    )?;
    let secs = t.elapsed().as_secs_f64();
    progress.finish();
    let t = Instant::now();
    writer.finish()?;
    write_secs += t.elapsed().as_secs_f64();
    let adapter = format!("CPU reference path ({} threads)", rayon::current_num_threads());
    Ok(Rendered { counts, pipeline_secs: 0.0, trace_secs: (secs - write_secs).max(0.0), write_secs, adapter })
}

fn render(args: &RenderArgs) -> Result<i32, Error> {
    let source = args.model.source(&args.scene)?;
    if args.print_scene {
        let SceneSource::Models { files, options } = &source else {
            return Err(Error::usage("--print-scene is for model files: a scene file is its own text"));
        };
        print!("{}", model_scene(files, options)?.toml);
        return Ok(0);
    }
    let options = render_options(&args.size)?;
    let output = args.output.clone().unwrap_or_else(|| default_output(source.path()));
    check_output_path(&output, &OUTPUT_EXTENSIONS)?;
    if !args.exposure.is_finite() || args.exposure.abs() > 64.0 {
        return Err(Error::usage(format!("--exposure must be between -64 and 64 stops, not {}", args.exposure)));
    }
    let tone = match args.tonemap {
        ToneMapArg::Clamp => ToneMap::Clamp,
        ToneMapArg::Reinhard => ToneMap::Reinhard,
    };

    let t = Instant::now();
    let scene = source.load()?;
    let (data, frame) = build::build(&scene, &options);
    let load_secs = t.elapsed().as_secs_f64();

    let ctx = if args.cpu { None } else { gpu_context(args.gpu)? };
    let target = Target { output: &output, exposure: args.exposure, tone };
    let done = match &ctx {
        Some(ctx) => match render_gpu_to(ctx, &data, &frame, &target) {
            Err(e)
                if args.fallback && matches!(e, Error::Device { .. } | Error::DeviceLimits(_) | Error::Gpu { .. }) =>
            {
                eprintln!("warning: {e}; rendering on the CPU path instead (--fallback)");
                render_cpu_to(&data, &frame, &target)?
            }
            other => other?,
        },
        None => render_cpu_to(&data, &frame, &target)?,
    };
    let Rendered { counts, pipeline_secs, trace_secs, write_secs, adapter } = done;

    println!("adapter: {adapter}");
    println!(
        "rendered {}x{} at {} spp in {:.3} s -> {}",
        frame.width,
        frame.height,
        frame.spp,
        load_secs + pipeline_secs + trace_secs + write_secs,
        output.display()
    );
    if args.stats {
        println!("  scene load and build  {:>9.3} ms", load_secs * 1e3);
        println!("  pipeline creation     {:>9.3} ms", pipeline_secs * 1e3);
        println!("  tracing               {:>9.3} ms", trace_secs * 1e3);
        println!("  image writing         {:>9.3} ms", write_secs * 1e3);
        println!("  primary rays          {:>12}", counts.primary);
        println!("  shadow rays           {:>12}", counts.shadow);
        println!("  secondary rays        {:>12}", counts.secondary);
        println!("  total rays            {:>12}", counts.total());
        println!("  Mrays/s               {:>12.2}", counts.total() as f64 / trace_secs.max(1e-9) / 1e6);
    }
    Ok(0)
}

/// The outcome of rendering one scene on both paths.
pub struct Comparison {
    /// How far apart the images are.
    pub diff: Diff,
    /// The GPU image, sRGB RGBA8.
    pub gpu_srgb: Vec<u8>,
    /// The CPU image, sRGB RGBA8.
    pub cpu_srgb: Vec<u8>,
    /// GPU tracing time in milliseconds.
    pub gpu_ms: f64,
    /// CPU tracing time in milliseconds.
    pub cpu_ms: f64,
    /// Pixels the GPU driver cut short, traced again on the CPU path (see
    /// `render::render_gpu_checked`).
    pub retraced: usize,
}

/// Renders `scene` on both paths and measures the difference.
pub fn compare_scene(ctx: &GpuContext, scene: &Scene, options: &RenderOptions) -> Result<Comparison, Error> {
    let (data, frame) = build::build(scene, options);
    let renderer = GpuRenderer::for_scene(&ctx.device, &ctx.queue, &data)?;
    let checked = render_gpu_checked(&renderer, &ctx.device, &ctx.queue, &data, &frame, &|_, _| {})?;
    let retraced = checked.retraced();
    let gpu = checked.gpu;
    let t = Instant::now();
    let (cpu_image, _) = cpu::render(&data, &frame, &|_, _| {});
    let cpu_ms = t.elapsed().as_secs_f64() * 1e3;
    let (gpu_srgb, cpu_srgb) = (gpu.image.to_srgb8(), cpu_image.to_srgb8());
    Ok(Comparison {
        diff: compare::compare_srgb8(&gpu_srgb, &cpu_srgb),
        gpu_srgb,
        cpu_srgb,
        gpu_ms: gpu.trace_secs * 1e3,
        cpu_ms,
        retraced,
    })
}

fn json_number(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        // JSON has no infinity; identical images have unbounded PSNR
        "null".into()
    }
}

fn compare_paths(args: &CompareArgs) -> Result<i32, Error> {
    let options = render_options(&args.size)?;
    if let Some(d) = &args.diff {
        check_png_path(d)?;
    }
    let scene = args.model.source(&args.scene)?.load()?;
    let ctx = context::acquire()?;
    let Comparison { diff, gpu_srgb, cpu_srgb, gpu_ms, cpu_ms, retraced } = compare_scene(&ctx, &scene, &options)?;
    if let Some(path) = &args.diff {
        let frame = frame_record(&scene, &options);
        save_rgba8_png(path, frame.width, frame.height, &compare::diff_image(&gpu_srgb, &cpu_srgb, 16))?;
    }
    let pass = diff.within_tolerance();
    if args.json {
        println!(
            "{{\"mean_abs_diff\": {}, \"max_abs_diff\": {}, \"frac_over_4\": {}, \"psnr_db\": {}, \"gpu_ms\": {}, \"cpu_ms\": {}, \"retraced_pixels\": {retraced}, \"pass\": {}}}",
            json_number(diff.mean_abs_diff),
            json_number(diff.max_abs_diff),
            json_number(diff.frac_over_4),
            json_number(diff.psnr_db),
            json_number(gpu_ms),
            json_number(cpu_ms),
            pass
        );
    } else {
        println!("adapter:        {}", context::describe(&ctx.info));
        println!("mean abs diff:  {:.6} ({:.3}/255)", diff.mean_abs_diff, diff.mean_abs_diff * 255.0);
        println!("max abs diff:   {:.6} ({:.0}/255)", diff.max_abs_diff, diff.max_abs_diff * 255.0);
        println!("pixels > 4/255: {:.4}%", diff.frac_over_4 * 100.0);
        println!("PSNR:           {:.2} dB", diff.psnr_db);
        println!("GPU tracing:    {gpu_ms:.1} ms");
        println!("CPU tracing:    {cpu_ms:.1} ms");
        if retraced > 0 {
            println!("re-traced:      {retraced} pixels the GPU driver cut short (traced on the CPU path)");
        }
        println!(
            "{}",
            if pass {
                "PASS: within tolerances"
            } else {
                "FAIL: outside tolerances (mean <= 0.5/255, <= 0.1% of pixels over 4/255)"
            }
        );
    }
    Ok(if pass { 0 } else { 1 })
}

fn view(args: ViewArgs) -> Result<i32, Error> {
    let check = |v: Option<u32>, flag: &str, max: u32| match v {
        Some(x) if x < 1 || x > max => Err(Error::usage(format!("--{flag} must be between 1 and {max}, not {x}"))),
        _ => Ok(v),
    };
    check(args.width, "width", MAX_IMAGE_SIDE)?;
    check(args.height, "height", MAX_IMAGE_SIDE)?;
    check(Some(args.spp_limit), "spp-limit", MAX_SPP)?;
    check(args.frames, "frames", MAX_SPP)?;
    check(args.simulate_motion, "simulate-motion", MAX_SPP)?;
    if let Some(p) = &args.screenshot {
        check_png_path(p)?;
    }
    viewer::run(ViewOptions {
        source: args.model.source(&args.scene)?,
        width: args.width,
        height: args.height,
        spp_limit: args.spp_limit,
        frames: args.frames,
        screenshot: args.screenshot,
        after_reloads: args.after_reloads,
        simulate_motion: args.simulate_motion,
    })
}

fn info() -> Result<i32, Error> {
    let (infos, chosen) = context::list_adapters();
    if infos.is_empty() {
        println!("no Vulkan adapters found; glint renders on the CPU (install a Vulkan driver: apt-get install mesa-vulkan-drivers)");
        return Ok(0);
    }
    for (i, info) in infos.iter().enumerate() {
        let mark = if Some(i) == chosen { "*" } else { " " };
        println!("{mark} [{i}] {}", context::describe(info));
    }
    match chosen {
        Some(i) => println!("glint uses adapter [{i}]"),
        None => println!("no adapter matches WGPU_ADAPTER_NAME; glint would fail"),
    }
    Ok(0)
}
