//! Runs the ray-batch kernel (`shaders/ray_batch.wgsl`): the nearest hit of
//! each of a list of world-space rays, for tests that compare the GPU with
//! the CPU path (`cpu::ray_batch`) ray by ray.

use wgpu::util::DeviceExt;

use super::bindings::{self, BufferBinding};
use super::renderer::map_read;
use super::shader::{self, ProgramKinds, RAY_BATCH_ENTRY_POINT};
use crate::error::Error;
use crate::math::Ray;
use crate::scene::build::SceneData;
use crate::shared::BatchHitRecord;

/// The ray-batch pipeline.
pub struct RayBatch {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    bindings: Vec<BufferBinding>,
}

impl RayBatch {
    /// Builds the pipeline for every shape kind.
    pub fn new(device: &wgpu::Device) -> Result<Self, Error> {
        Self::for_kinds(device, &ProgramKinds::all())
    }

    /// Builds the pipeline for the shape kinds `data` holds (much faster to
    /// compile on lavapipe than the program for every kind).
    pub fn for_scene(device: &wgpu::Device, data: &SceneData) -> Result<Self, Error> {
        Self::for_kinds(device, &ProgramKinds::of(data))
    }

    /// Builds the pipeline for the shape kinds `kinds` (see
    /// [`ProgramKinds`]).
    pub fn for_kinds(device: &wgpu::Device, kinds: &ProgramKinds) -> Result<Self, Error> {
        // Read the bindings from the program, then build it
        let source = shader::source_for(kinds);
        let (naga_module, info) = bindings::parse_program(&source).map_err(Error::gpu)?;
        let bindings = bindings::entry_point_bindings(&naga_module, &info, RAY_BATCH_ENTRY_POINT)?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("glint ray batch"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("glint ray batch"),
            entries: &bindings::layout_entries(&bindings),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("glint ray batch"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("glint ray batch"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(RAY_BATCH_ENTRY_POINT),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::gpu_caused(format!("building the ray-batch pipeline: {e}"), e));
        }
        Ok(Self { pipeline, layout, bindings })
    }

    /// The nearest hit of each ray with the scene, on the GPU (one
    /// dispatch: at most 64 * 65535 rays on most devices; more is an
    /// [`Error::DeviceLimits`]).
    pub fn intersect_rays(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: &SceneData,
        rays: &[Ray],
    ) -> Result<Vec<BatchHitRecord>, Error> {
        if rays.is_empty() {
            return Ok(Vec::new());
        }
        // One workgroup of 64 invocations per 64 rays, in one dispatch
        let limit = device.limits().max_compute_workgroups_per_dimension;
        let workgroups = u32::try_from(rays.len().div_ceil(64)).ok().filter(|&w| w <= limit).ok_or_else(|| {
            Error::DeviceLimits(format!(
                "a batch of {} rays needs more than the {limit} workgroups of 64 one dispatch may have on this device",
                rays.len()
            ))
        })?;
        // Upload the scene records and the rays as (origin, direction) pairs
        let init = |label: &str, contents: &[u8], usage| {
            let zeros = [0u8; 256];
            let contents = if contents.is_empty() { &zeros[..] } else { contents };
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        };
        let scene = init("scene", bytemuck::bytes_of(&data.scene), wgpu::BufferUsages::UNIFORM);
        let primitives = init("primitives", bytemuck::cast_slice(&data.primitives), wgpu::BufferUsages::STORAGE);
        let shape_data = init("shape data", bytemuck::cast_slice(&data.shape_data), wgpu::BufferUsages::STORAGE);
        let bvh_nodes = init("BVH nodes", bytemuck::cast_slice(&data.bvh_nodes), wgpu::BufferUsages::STORAGE);
        let vertices = init("mesh vertices", bytemuck::cast_slice(&data.mesh_vertices), wgpu::BufferUsages::STORAGE);
        let triangles = init("mesh triangles", bytemuck::cast_slice(&data.mesh_triangles), wgpu::BufferUsages::STORAGE);
        let ray_words: Vec<[f32; 4]> =
            rays.iter().flat_map(|r| [r.origin.extend(1.0).to_array(), r.direction.extend(0.0).to_array()]).collect();
        let ray_buffer = init("batch rays", bytemuck::cast_slice(&ray_words), wgpu::BufferUsages::STORAGE);
        let size = (rays.len() * std::mem::size_of::<BatchHitRecord>()) as u64;
        let hits = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("batch hits"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("batch hits readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = bindings::bind_group(
            device,
            "glint ray batch",
            &self.layout,
            &self.bindings,
            &[
                ("scene", &scene),
                ("primitives", &primitives),
                ("shape_data", &shape_data),
                ("batch_rays", &ray_buffer),
                ("batch_hits", &hits),
                ("bvh_nodes", &bvh_nodes),
                ("mesh_vertices", &vertices),
                ("mesh_triangles", &triangles),
            ],
        )?;

        // Dispatch one invocation per ray and read the hits back
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("ray batch") });
        {
            let mut pass = encoder
                .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("ray batch"), timestamp_writes: None });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(workgroups, 1, 1);
        }
        encoder.copy_buffer_to_buffer(&hits, 0, &readback, 0, size);
        queue.submit([encoder.finish()]);
        map_read(device, &readback, "hit readback")?;
        let out = {
            let view = readback.slice(..).get_mapped_range().map_err(|e| Error::gpu_caused(e.to_string(), e))?;
            bytemuck::cast_slice::<u8, BatchHitRecord>(&view).to_vec()
        };
        readback.unmap();
        Ok(out)
    }
}
