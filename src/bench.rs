//! `glint bench`: how the cost of meshes grows with their size. For bumpy
//! spheres of 10^3 to 10^6 triangles (or the sizes asked for), framed the
//! same way and lit by one light, it measures loading the mesh from an OBJ
//! file, building its BVH, the GPU memory the scene takes, and the render
//! time and rays per second of one frame on the GPU (the adapter in use)
//! and on the CPU path.

use std::path::Path;
use std::time::Instant;

use crate::bvh::{Aabb, Bvh};
use crate::error::Error;
use crate::gpu::context::GpuContext;
use crate::gpu::renderer::GpuRenderer;
use crate::mesh::generate::{uv_sphere_with_triangles, write_obj};
use crate::scene::build::{self, RenderOptions};
use crate::scene::Scene;

/// One mesh size's figures.
#[derive(Debug, Clone)]
pub struct BenchRow {
    /// Triangles in the mesh.
    pub triangles: usize,
    /// Seconds to read the OBJ file (tobj and validation).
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
