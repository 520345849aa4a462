//! Shared test set-up: one device and pipeline per test binary (acquired
//! by the GPU-test policy of `glint::gpu::context::acquire_for_tests`: skip with a
//! message when there is no Vulkan adapter, fail instead when
//! GLINT_REQUIRE_GPU=1, as CI sets it), and scene helpers. Seeded random
//! streams, scratch folders and f64 oracles are in `glint::testing`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use glint::gpu::context::GpuContext;
use glint::gpu::ray_batch::RayBatch;
use glint::gpu::renderer::GpuRenderer;
use glint::gpu::shader::ProgramKinds;
use glint::image::Image;
use glint::math::Ray;
use glint::scene::build::{RenderOptions, SceneData};
use glint::scene::Scene;
use glint::shared::{BatchHitRecord, FrameRecord, NO_PRIMITIVE};

/// A device (pipelines are built per set of shape kinds: see
/// [`renderer_for`] and [`ray_batch_for`]; the program for every kind takes
/// minutes to compile on lavapipe with a cold shader cache).
pub struct Gpu {
    pub ctx: GpuContext,
}

/// The shared GPU, or `None` (after printing why) when there is no adapter
/// and the GPU is not required. Panics when it is required but missing.
pub fn gpu() -> Option<&'static Gpu> {
    static GPU: OnceLock<Option<Gpu>> = OnceLock::new();
    let gpu = GPU.get_or_init(|| glint::gpu::context::acquire_for_tests().map(|ctx| Gpu { ctx }));
    if gpu.is_none() {
        eprintln!("SKIPPED: no Vulkan adapter (set GLINT_REQUIRE_GPU=1 to make this a failure)");
    }
    gpu.as_ref()
}

/// What a pipeline is specialised to: the shape kinds, and those with a BVH.
type PipelineKey = ProgramKinds;

/// The render pipeline specialised to the shape kinds of `data`, as the
/// CLI builds it (kept per set of kinds).
pub fn renderer_for(gpu: &Gpu, data: &SceneData) -> Arc<GpuRenderer> {
    static PIPELINES: Mutex<Vec<(PipelineKey, Arc<GpuRenderer>)>> = Mutex::new(Vec::new());
    let kinds = ProgramKinds::of(data);
    let mut cache = PIPELINES.lock().unwrap();
    if let Some((_, r)) = cache.iter().find(|(k, _)| *k == kinds) {
        return r.clone();
    }
    let r = Arc::new(
        GpuRenderer::for_kinds(&gpu.ctx.device, &gpu.ctx.queue, &kinds).expect("the render pipeline must build"),
    );
    cache.push((kinds, r.clone()));
    r
}

/// The ray-batch pipeline specialised to the shape kinds of `data` (kept
/// per set of kinds).
pub fn ray_batch_for(gpu: &Gpu, data: &SceneData) -> Arc<RayBatch> {
    static PIPELINES: Mutex<Vec<(PipelineKey, Arc<RayBatch>)>> = Mutex::new(Vec::new());
    let kinds = ProgramKinds::of(data);
    let mut cache = PIPELINES.lock().unwrap();
    if let Some((_, r)) = cache.iter().find(|(k, _)| *k == kinds) {
        return r.clone();
    }
    let r = Arc::new(RayBatch::for_kinds(&gpu.ctx.device, &kinds).expect("the ray-batch pipeline must build"));
    cache.push((kinds, r.clone()));
    r
}

/// Renders `data` on the GPU with [`renderer_for`], and checks that the
/// driver cut no pixel's trace short (a test scene that reaches lavapipe's
/// loop limit would otherwise compare a half-traced image; see
/// `tests/truncation.rs` for the scenes that do).
pub fn render_gpu(gpu: &Gpu, data: &SceneData, frame: &FrameRecord) -> Image {
    let render =
        renderer_for(gpu, data).render(&gpu.ctx.device, &gpu.ctx.queue, data, frame, &|_, _| {}).expect("GPU render");
    assert!(render.cut.is_empty(), "the driver cut {} pixels' traces short", render.cut.len());
    render.image
}

/// Renders `data` on the CPU.
pub fn render_cpu(data: &SceneData, frame: &FrameRecord) -> Image {
    glint::cpu::render(data, frame, &|_, _| {}).0
}

/// The repository's `scenes/` folder.
pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// Every shipped scene, sorted.
pub fn shipped_scenes() -> Vec<PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// The benchmark's scenes, `scenes/bench/*.toml`, in name order.
pub fn bench_scenes() -> Vec<PathBuf> {
    scenes_in("bench")
}

/// The POV-Ray twins' glint halves, `scenes/pov/*.toml`, in name order.
pub fn twin_scenes() -> Vec<PathBuf> {
    scenes_in("pov")
}

/// The `.toml` files of a folder of `scenes/`, in name order.
fn scenes_in(folder: &str) -> Vec<PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(scenes_dir().join(folder))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

/// The rays of a dense grid (`row` rays a row) through the GPU's ray-batch
/// kernel: every ray on a hardware adapter, every 8th on a software one
/// (staggered from row to row, so every column is sampled); per ray `None`
/// where it was not traced, else its record. `None` without a GPU.
pub fn gpu_grid(data: &SceneData, rays: &[Ray], row: usize) -> Option<Vec<Option<BatchHitRecord>>> {
    let gpu = gpu()?;
    let stride = if gpu.ctx.info.device_type == wgpu::DeviceType::Cpu { 8 } else { 1 };
    let traced = |i: usize| (i + i / row) % stride == 0;
    let batch = ray_batch_for(gpu, data);
    let subset: Vec<Ray> = rays.iter().enumerate().filter(|&(i, _)| traced(i)).map(|(_, r)| *r).collect();
    let hits = batch.intersect_rays(&gpu.ctx.device, &gpu.ctx.queue, data, &subset).expect("GPU ray batch");
    let mut hits = hits.into_iter();
    Some((0..rays.len()).map(|i| if traced(i) { hits.next() } else { None }).collect())
}

/// The nearest hits' `t` of [`gpu_grid`]: per ray `None` where it was not
/// traced, `Some(None)` where it missed.
pub fn gpu_grid_t(data: &SceneData, rays: &[Ray], row: usize) -> Option<Vec<Option<Option<f32>>>> {
    let hits = gpu_grid(data, rays, row)?;
    Some(hits.into_iter().map(|h| h.map(|h| (h.prim != NO_PRIMITIVE).then_some(h.t))).collect())
}

/// Parses a scene from a string.
pub fn parse(source: &str) -> Scene {
    Scene::parse(Path::new("test.toml"), source).unwrap_or_else(|e| panic!("{e}"))
}

/// Builds a scene's records and the frame of one render at a size.
pub fn build(scene: &Scene, width: u32, height: u32, spp: u32) -> (SceneData, FrameRecord) {
    glint::scene::build::build(
        scene,
        &RenderOptions { width: Some(width), height: Some(height), spp: Some(spp), max_depth: None },
    )
}

/// Fraction of pixels that are neither black nor one flat colour: a guard
/// against tests that pass on an empty image.
pub fn distinct_colours(image: &Image) -> usize {
    let mut set = std::collections::HashSet::new();
    for p in image.to_srgb8().chunks_exact(4) {
        set.insert([p[0], p[1], p[2]]);
    }
    set.len()
}

/// Renders the scene `source` at `width x height` with `spp` on the CPU
/// and, when there is one, the GPU: the frame and the images, named by
/// their path.
pub fn render_paths(source: &str, width: u32, height: u32, spp: u32) -> (FrameRecord, Vec<(&'static str, Image)>) {
    let scene = parse(source);
    let (data, frame) = build(&scene, width, height, spp);
    let mut images = vec![("CPU", render_cpu(&data, &frame))];
    if let Some(gpu) = gpu() {
        images.push(("GPU", render_gpu(gpu, &data, &frame)));
    }
    (frame, images)
}
