//! `glint bench`: how the cost of meshes grows with their size. For bumpy
//! spheres of 10^3 to 10^6 triangles (or the sizes asked for), framed the
//! same way and lit by one light, it measures loading the mesh from an OBJ
//! file, building its BVH, the GPU memory the scene takes, and the render
//! time and rays per second of one frame on the GPU (the adapter in use)
//! and on the CPU path.
//!
//! `glint bench --scenes` measures scene files instead (by default every
//! shipped scene): the pipeline creation with an empty and with a warm
//! shader cache, and the tracing time of repeated frames on both paths.

use std::path::Path;
use std::time::Instant;

use crate::bvh::{Aabb, Bvh};
use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::gpu::renderer::GpuRenderer;
use crate::mesh::generate::{uv_sphere_with_triangles, write_obj};
use crate::scene::build::{self, RenderOptions, SceneData};
use crate::scene::Scene;
use crate::shared::RayCounts;

/// One mesh size's figures.
#[derive(Debug, Clone)]
pub struct BenchRow {
    /// Triangles in the mesh.
    pub triangles: usize,
    /// Seconds to read the OBJ file (parsing and validation).
    pub load_secs: f64,
    /// Seconds to build the mesh's BVH.
    pub bvh_secs: f64,
    /// SAH cost of the mesh's BVH.
    pub sah_cost: f32,
    /// Bytes of GPU buffers the mesh takes (vertices, triangles, BVH).
    pub gpu_bytes: u64,
    /// BVH nodes' share of `gpu_bytes`.
    pub bvh_bytes: u64,
    /// GPU tracing seconds and rays, when a GPU was used.
    pub gpu: Option<(f64, u64)>,
    /// CPU tracing seconds and rays.
    pub cpu: (f64, u64),
}

/// The benchmark scene: a bumpy sphere of about `triangles` triangles
/// filling most of the frame, one point light.
pub fn bench_scene(triangles: usize, obj: Option<&Path>) -> String {
    let source = match obj {
        Some(path) => format!("file = {:?}", path.display().to_string()),
        None => format!("generate = \"sphere\"\ntriangles = {triangles}\nbump = 0.04"),
    };
    format!(
        "[camera]\nposition = [0, 0.4, 3.1]\nlook_at = [0, 0, 0]\nfov = 45\nwidth = 640\nheight = 480\n\n\
         [[light]]\nposition = [4, 5, 6]\n\n[material.clay]\ncolor = [0.8, 0.55, 0.4]\nspecular = 0.3\n\n\
         [[object]]\ntype = \"mesh\"\n{source}\nmaterial = \"clay\"\n"
    )
}

/// Runs the benchmark for each size in `sizes`, with `width` x `height`
/// frames, calling `report` with each row as it is measured. The OBJ files
/// are written to (and removed from) `scratch`.
pub fn run(
    sizes: &[usize],
    width: u32,
    height: u32,
    gpu: Option<&GpuContext>,
    scratch: &Path,
    report: &mut dyn FnMut(&BenchRow),
) -> Result<Vec<BenchRow>, Error> {
    let mut rows = Vec::new();
    for &n in sizes {
        // Write the mesh as OBJ, then load it as a scene would
        let mesh = uv_sphere_with_triangles(n, 0.04);
        let obj = scratch.join(format!("glint-bench-{}-{n}.obj", std::process::id()));
        write_obj(&mesh, &obj).map_err(|e| Error::io(format!("{}: {e}", obj.display()), e))?;
        let start = Instant::now();
        let loaded = crate::mesh::load(&obj);
        let load_secs = start.elapsed().as_secs_f64();
        let loaded = loaded.map_err(|e| Error::io(e.to_string(), e));
        let triangles = loaded.as_ref().map_or(0, |m| m.triangles.len());

        // Time the BVH build on its own
        let boxes: Vec<Aabb> =
            mesh.triangles.iter().map(|t| Aabb::from_points(&t.map(|i| mesh.positions[i as usize]))).collect();
        let start = Instant::now();
        let bvh = Bvh::new(&boxes);
        let bvh_secs = start.elapsed().as_secs_f64();
        let sah_cost = bvh.sah_cost();

        // Build the scene from the file and render it on both paths
        let source = bench_scene(n, Some(&obj));
        let scene = Scene::parse(&scratch.join("bench.toml"), &source);
        let _ = std::fs::remove_file(&obj);
        loaded?;
        let scene = scene?;
        let (data, frame) =
            build::build(&scene, &RenderOptions { width: Some(width), height: Some(height), ..Default::default() });
        let size = |v: usize| v as u64;
        let bvh_bytes = size(std::mem::size_of_val(data.bvh_nodes.as_slice()));
        let gpu_bytes = bvh_bytes
            + size(std::mem::size_of_val(data.mesh_vertices.as_slice()))
            + size(std::mem::size_of_val(data.mesh_triangles.as_slice()));
        let gpu = match gpu {
            Some(ctx) => {
                let renderer = GpuRenderer::for_scene(&ctx.device, &ctx.queue, &data)?;
                let r = renderer.render(&ctx.device, &ctx.queue, &data, &frame, &|_, _| {})?;
                Some((r.trace_secs, r.counts.total()))
            }
            None => None,
        };
        let start = Instant::now();
        let (_, counts) = crate::cpu::render(&data, &frame, &|_, _| {});
        let cpu = (start.elapsed().as_secs_f64(), counts.total());
        let row = BenchRow { triangles, load_secs, bvh_secs, sah_cost, gpu_bytes, bvh_bytes, gpu, cpu };
        report(&row);
        rows.push(row);
    }
    Ok(rows)
}

/// Tracing figures of one path on one scene: the seconds of each repeat
/// and the rays of one frame.
#[derive(Debug, Clone)]
pub struct Timing {
    /// Seconds of each repeat: tracing only (GPU: first submission to last
    /// readback; CPU: the whole frame).
    pub secs: Vec<f64>,
    /// Rays of one frame, by kind.
    pub counts: RayCounts,
}

impl Timing {
    /// The fastest repeat.
    pub fn best(&self) -> f64 {
        self.secs.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The slowest repeat.
    pub fn worst(&self) -> f64 {
        self.secs.iter().copied().fold(0.0, f64::max)
    }

    /// Millions of rays a second in the fastest repeat.
    pub fn mrays_per_s(&self) -> f64 {
        self.counts.total() as f64 / self.best().max(1e-9) / 1e6
    }
}

/// One scene's figures (`glint bench --scenes`).
#[derive(Debug, Clone)]
pub struct SceneRow {
    /// The scene file's stem.
    pub scene: String,
    /// Frame size.
    pub size: (u32, u32),
    /// Shape kinds the scene holds (the specialised program's kinds).
    pub kinds: usize,
    /// Seconds to load, validate and build the scene's records.
    pub build_secs: f64,
    /// Pipeline creation in a fresh process with an empty shader cache
    /// (Mesa's `MESA_SHADER_CACHE_DIR` pointed at a new folder), when it
    /// could be measured.
    pub cold_pipeline_secs: Option<f64>,
    /// The same right after, with the cache the cold run filled.
    pub warm_pipeline_secs: Option<f64>,
    /// Pipeline creation in this process, with the user's shader cache.
    pub pipeline_secs: Option<f64>,
    /// The GPU path, when a device was used.
    pub gpu: Option<Timing>,
    /// The CPU path.
    pub cpu: Timing,
}

/// Creates the render pipeline of the scene at `path` in a new process
/// whose Mesa shader cache is `cache_dir`, returning the seconds that
/// process reports (`glint bench --pipeline-only`), or `None` if it failed.
fn pipeline_in_child(path: &Path, cache_dir: &Path) -> Option<f64> {
    let exe = std::env::current_exe().ok()?;
    let out = std::process::Command::new(exe)
        .args(["bench", "--pipeline-only"])
        .arg(path)
        .env("MESA_SHADER_CACHE_DIR", cache_dir)
        .env_remove("MESA_SHADER_CACHE_DISABLE")
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines().find_map(|l| l.strip_prefix("pipeline_secs ")?.trim().parse().ok())
}

/// Loads the scene at `path`, builds it and creates its render pipeline,
/// returning the pipeline creation seconds (the body of `glint bench
/// --pipeline-only`).
pub fn pipeline_only(path: &Path, ctx: &GpuContext) -> Result<f64, Error> {
    let scene = Scene::load(path)?;
    let data = SceneData::new(&scene);
    let start = Instant::now();
    GpuRenderer::for_scene(&ctx.device, &ctx.queue, &data)?;
    Ok(start.elapsed().as_secs_f64())
}

/// Measures each scene of `paths`: building it, creating its pipeline cold
/// and warm (each in a new process, see [`SceneRow`]), and `repeat` frames
/// at 1 spp on the GPU (when `gpu` is given) and on the CPU path, at the
/// scene's size or `size`. `report` gets each row as it is measured.
pub fn run_scenes(
    paths: &[std::path::PathBuf],
    size: (Option<u32>, Option<u32>),
    repeat: usize,
    gpu: Option<&GpuContext>,
    report: &mut dyn FnMut(&SceneRow),
) -> Result<Vec<SceneRow>, Error> {
    let mut rows = Vec::new();
    for path in paths {
        let start = Instant::now();
        let scene = Scene::load(path)?;
        let options = RenderOptions { width: size.0, height: size.1, spp: Some(1), max_depth: None };
        let (data, frame) = build::build(&scene, &options);
        let build_secs = start.elapsed().as_secs_f64();
        let scene_name = path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into());
        let mut row = SceneRow {
            scene: scene_name,
            size: (frame.width, frame.height),
            kinds: data.kinds().len(),
            build_secs,
            cold_pipeline_secs: None,
            warm_pipeline_secs: None,
            pipeline_secs: None,
            gpu: None,
            cpu: Timing { secs: Vec::new(), counts: RayCounts::default() },
        };
        if let Some(ctx) = gpu {
            // Cold, then warm, each in a process of its own
            let cache = std::env::temp_dir().join(format!("glint-bench-cache-{}-{}", std::process::id(), rows.len()));
            let _ = std::fs::remove_dir_all(&cache);
            row.cold_pipeline_secs = pipeline_in_child(path, &cache);
            row.warm_pipeline_secs = pipeline_in_child(path, &cache);
            let _ = std::fs::remove_dir_all(&cache);
            let start = Instant::now();
            let renderer = GpuRenderer::for_scene(&ctx.device, &ctx.queue, &data)?;
            row.pipeline_secs = Some(start.elapsed().as_secs_f64());
            let mut timing = Timing { secs: Vec::new(), counts: RayCounts::default() };
            for _ in 0..repeat {
                let r = renderer.render(&ctx.device, &ctx.queue, &data, &frame, &|_, _| {})?;
                timing.secs.push(r.trace_secs);
                timing.counts = r.counts;
            }
            row.gpu = Some(timing);
        }
        for _ in 0..repeat {
            let start = Instant::now();
            let (_, counts) = crate::cpu::render(&data, &frame, &|_, _| {});
            row.cpu.secs.push(start.elapsed().as_secs_f64());
            row.cpu.counts = counts;
        }
        report(&row);
        rows.push(row);
    }
    Ok(rows)
}
