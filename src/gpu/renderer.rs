//! The GPU render: buffers from [`SceneData`], one compute dispatch per
//! tile, and the readback of each tile into the image.
//!
//! Tiles keep every submission short (no driver watchdog trips on a long
//! dispatch) and let the CLI show progress. Each tile writes linear RGBA f32
//! into a storage buffer the size of one tile, which is copied buffer to
//! buffer into a mappable one; no texture copies, so the 256-byte row
//! alignment of texture copies never applies.

use std::time::Instant;

use wgpu::util::DeviceExt;

use bytemuck::Zeroable;

use super::bindings::{self, BufferBinding};
use super::shader::{self, ProgramKinds, WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y};
use crate::error::Error;
use crate::image::{Band, Image};
use crate::scene::build::SceneData;
use crate::shared::{
    FrameRecord, LightRecord, MaterialRecord, PrimitiveRecord, RayCounterRecord, RayCounts, SceneRecord,
};

/// The side of a square tile, in pixels.
pub const TILE_SIZE: u32 = 256;

/// Samples per pixel traced by one dispatch. One: lavapipe (llvmpipe) ends
/// every loop of a shader invocation early once all its loops together have
/// run 65535 iterations (Mesa's LP_MAX_TGSI_LOOP_ITERATIONS), which a deep
/// ray tree over a few dozen primitives reaches; one sample per dispatch
/// keeps each invocation's work to one ray tree. It also keeps every
/// submission short on any driver.
pub const SAMPLES_PER_DISPATCH: u32 = 1;

/// The compute pipeline, built once per device.
pub struct GpuRenderer {
    pipeline: wgpu::ComputePipeline,
    bind_group_layout: wgpu::BindGroupLayout,
    bindings: Vec<BufferBinding>,
}

/// What a GPU render produced.
#[derive(Debug, Clone)]
pub struct GpuRender {
    /// The image, linear radiance.
    pub image: Image,
    /// Rays traced, counted on the GPU.
    pub counts: RayCounts,
    /// Seconds from the first submission to the last readback.
    pub trace_secs: f64,
    /// The pixels (indices into `image.pixels`, in order) whose trace the
    /// driver cut short in at least one pass (lavapipe's loop limit: see
    /// `shaders/trace.wgsl`, `render_tile`): their values are wrong, to be
    /// traced again on the CPU path (see `render::render_gpu_checked`).
    pub cut: Vec<u32>,
}

/// Blocks until `buffer` (the `what` buffer) is mapped for reading. A
/// device that failed (out of memory, lost: see `context::device_fault`) or
/// a mapping that fails is an [`Error::Device`] naming the buffer and its
/// size.
pub(crate) fn map_read(device: &wgpu::Device, buffer: &wgpu::Buffer, what: &str) -> Result<(), Error> {
    let stage = || format!("mapping the {what} buffer ({} bytes)", buffer.size());
    let failed = |message: String| Error::Device { stage: stage(), message };
    if let Some(message) = super::context::injected_map_failure() {
        return Err(failed(message));
    }
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    let polled = device.poll(wgpu::PollType::wait_indefinitely());
    if let Some(fault) = super::context::device_fault() {
        return Err(failed(fault));
    }
    polled.map_err(|e| failed(format!("waiting for the device: {e}")))?;
    rx.recv().map_err(|_| failed("the mapping was dropped".to_string()))?.map_err(|e| failed(e.to_string()))
}

impl GpuRenderer {
    /// Compiles the shader and builds the pipeline, then runs one empty
    /// dispatch and waits for it: some drivers (lavapipe among them) compile
    /// the pipeline lazily at its first use, and the warm-up keeps that cost
    /// in pipeline creation rather than in the first render's tracing time.
    /// Shader or pipeline validation errors come back as [`Error::Gpu`].
    /// The pipeline handles every shape kind; see [`GpuRenderer::for_scene`].
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Self, Error> {
        Self::for_kinds(device, queue, &ProgramKinds::all())
    }

    /// A pipeline specialised to the shape kinds `data` holds: much faster
    /// on drivers that run every branch under a mask (lavapipe), and a
    /// smaller program everywhere.
    pub fn for_scene(device: &wgpu::Device, queue: &wgpu::Queue, data: &SceneData) -> Result<Self, Error> {
        Self::for_kinds(device, queue, &ProgramKinds::of(data))
    }

    /// A pipeline for the shape kinds `kinds` (see [`ProgramKinds`]).
    pub fn for_kinds(device: &wgpu::Device, queue: &wgpu::Queue, kinds: &ProgramKinds) -> Result<Self, Error> {
        // Read the bindings from the program, then build it
        let source = shader::source_for(kinds);
        let (naga_module, info) = bindings::parse_program(&source).map_err(Error::gpu)?;
        let bindings = bindings::entry_point_bindings(&naga_module, &info, shader::ENTRY_POINT)?;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("glint render"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("glint render"),
            entries: &bindings::layout_entries(&bindings),
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("glint render"),
            bind_group_layouts: &[Some(&bind_group_layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("glint render"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some(shader::ENTRY_POINT),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::gpu_caused(format!("building the render pipeline: {e}"), e));
        }
        let renderer = Self { pipeline, bind_group_layout, bindings };

        // Warm up with an empty scene and an empty tile
        let empty = SceneData {
            primitives: Vec::new(),
            materials: Vec::new(),
            lights: Vec::new(),
            shape_data: Vec::new(),
            bvh_nodes: Vec::new(),
            mesh_vertices: Vec::new(),
            mesh_triangles: Vec::new(),
            texture_data: Vec::new(),
            texels: Vec::new(),
            scene: SceneRecord::zeroed(),
        };
        let buffers = renderer.upload(device, &empty, 16)?;
        renderer.dispatch_tile(device, queue, &buffers, &FrameRecord::zeroed(), true)?;
        Ok(renderer)
    }

    /// Creates the buffers and bind group for `data`, with a tile buffer of
    /// `tile_bytes`. Refuses, with the sizes, a scene the device cannot hold.
    pub fn upload(&self, device: &wgpu::Device, data: &SceneData, tile_bytes: u64) -> Result<SceneBuffers, Error> {
        // Check the buffers against the device's limits before creating them
        let limits = device.limits();
        let sizes = [
            ("primitive", std::mem::size_of_val(data.primitives.as_slice()) as u64),
            ("material", std::mem::size_of_val(data.materials.as_slice()) as u64),
            ("light", std::mem::size_of_val(data.lights.as_slice()) as u64),
            ("shape data", std::mem::size_of_val(data.shape_data.as_slice()) as u64),
            ("BVH node", std::mem::size_of_val(data.bvh_nodes.as_slice()) as u64),
            ("mesh vertex", std::mem::size_of_val(data.mesh_vertices.as_slice()) as u64),
            ("mesh triangle", std::mem::size_of_val(data.mesh_triangles.as_slice()) as u64),
            ("texture", std::mem::size_of_val(data.texture_data.as_slice()) as u64),
            ("texel", std::mem::size_of_val(data.texels.as_slice()) as u64),
            ("tile", tile_bytes),
        ];
        for (what, size) in sizes {
            if size > limits.max_storage_buffer_binding_size || size > limits.max_buffer_size {
                return Err(Error::DeviceLimits(format!(
                    "the {what} buffer needs {size} bytes; this device allows {} per storage binding",
                    limits.max_storage_buffer_binding_size
                )));
            }
        }

        // Upload the scene; empty arrays get one zeroed element (bindings
        // cannot be empty) that the counts in the frame never reach
        let scope = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let storage = |label: &str, bytes: &[u8], min: usize| {
            let zeros = vec![0u8; min];
            let contents = if bytes.is_empty() { zeros.as_slice() } else { bytes };
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        let primitives =
            storage("primitives", bytemuck::cast_slice(&data.primitives), std::mem::size_of::<PrimitiveRecord>());
        let materials =
            storage("materials", bytemuck::cast_slice(&data.materials), std::mem::size_of::<MaterialRecord>());
        let lights = storage("lights", bytemuck::cast_slice(&data.lights), std::mem::size_of::<LightRecord>());
        let shape_data = storage("shape data", bytemuck::cast_slice(&data.shape_data), 16);
        let bvh_nodes = storage("BVH nodes", bytemuck::cast_slice(&data.bvh_nodes), 32);
        let mesh_vertices = storage("mesh vertices", bytemuck::cast_slice(&data.mesh_vertices), 16);
        let mesh_triangles = storage("mesh triangles", bytemuck::cast_slice(&data.mesh_triangles), 16);
        let texture_data = storage("texture data", bytemuck::cast_slice(&data.texture_data), 16);
        let texels = storage("texels", bytemuck::cast_slice(&data.texels), 4);
        let scene = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene"),
            contents: bytemuck::bytes_of(&data.scene),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let frame = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("frame"),
            size: std::mem::size_of::<FrameRecord>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (tile_pixels, tile_readback) = tile_buffers(device, tile_bytes);
        let counters = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("ray counters"),
            contents: bytemuck::bytes_of(&RayCounterRecord::default()),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        });
        let counters_readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("ray counters readback"),
            size: std::mem::size_of::<RayCounterRecord>() as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            let total: u64 = sizes.iter().map(|s| s.1).sum();
            return Err(Error::Device {
                stage: format!("allocating the scene's buffers ({total} bytes)"),
                message: e.to_string().replace('\n', " "),
            });
        }
        let scene_buffers = vec![
            ("frame", frame),
            ("scene", scene),
            ("primitives", primitives),
            ("materials", materials),
            ("lights", lights),
            ("ray_counters", counters),
            ("shape_data", shape_data),
            ("bvh_nodes", bvh_nodes),
            ("mesh_vertices", mesh_vertices),
            ("mesh_triangles", mesh_triangles),
            ("texture_data", texture_data),
            ("texels", texels),
        ];
        let bind_group = self.bind(device, &scene_buffers, &tile_pixels)?;
        Ok(SceneBuffers { scene: scene_buffers, tile_pixels, tile_readback, counters_readback, bind_group })
    }

    /// The render bind group over a scene's buffers and a tile buffer.
    fn bind(
        &self,
        device: &wgpu::Device,
        scene: &[(&'static str, wgpu::Buffer)],
        tile_pixels: &wgpu::Buffer,
    ) -> Result<wgpu::BindGroup, Error> {
        let mut named: Vec<(&str, &wgpu::Buffer)> = scene.iter().map(|(n, b)| (*n, b)).collect();
        named.push(("tile_pixels", tile_pixels));
        bindings::bind_group(device, "glint render", &self.bind_group_layout, &self.bindings, &named)
    }

    /// Gives `buffers` a tile buffer of `tile_bytes`, keeping the scene's
    /// buffers (a viewer's resize changes only the tile and the frame).
    pub fn resize_tile(&self, device: &wgpu::Device, buffers: &mut SceneBuffers, tile_bytes: u64) -> Result<(), Error> {
        let limit = device.limits().max_storage_buffer_binding_size;
        if tile_bytes > limit {
            return Err(Error::DeviceLimits(format!(
                "the tile buffer needs {tile_bytes} bytes; this device allows {limit} per storage binding"
            )));
        }
        let (tile_pixels, tile_readback) = tile_buffers(device, tile_bytes);
        buffers.bind_group = self.bind(device, &buffers.scene, &tile_pixels)?;
        buffers.tile_pixels = tile_pixels;
        buffers.tile_readback = tile_readback;
        Ok(())
    }

    /// Traces one pass over the tile described by `frame`; with `read_back`,
    /// also copies the tile out and blocks until `buffers.tile_readback` is
    /// mapped (the caller unmaps it).
    fn dispatch_tile(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffers: &SceneBuffers,
        frame: &FrameRecord,
        read_back: bool,
    ) -> Result<(), Error> {
        queue.write_buffer(buffers.buffer("frame"), 0, bytemuck::bytes_of(frame));
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("tile") });
        {
            let mut pass = encoder
                .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("tile"), timestamp_writes: None });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &buffers.bind_group, &[]);
            pass.dispatch_workgroups(
                frame.tile_width.div_ceil(WORKGROUP_SIZE_X).max(1),
                frame.tile_height.div_ceil(WORKGROUP_SIZE_Y).max(1),
                1,
            );
        }
        if !read_back {
            queue.submit([encoder.finish()]);
            return Ok(());
        }
        let used = ((frame.tile_width * frame.tile_height) as u64 * 16).max(16);
        encoder.copy_buffer_to_buffer(&buffers.tile_pixels, 0, &buffers.tile_readback, 0, used);
        queue.submit([encoder.finish()]);
        map_read(device, &buffers.tile_readback, "tile readback")
    }

    /// Traces one pass of `frame` (its tile, `frame.pass_samples` samples
    /// from `frame.sample_base`, added to the tile's sums when
    /// `frame.accumulate` is 1) into `buffers.tile_pixels()`, without
    /// reading anything back. The tile's sums are linear RGBA f32, row-major
    /// with a stride of `frame.tile_width` pixels.
    pub fn trace_pass(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffers: &SceneBuffers,
        frame: &FrameRecord,
    ) -> Result<(), Error> {
        self.dispatch_tile(device, queue, buffers, frame, false)
    }

    /// The rays traced so far into `buffers`, counted on the GPU (blocks
    /// until the device is idle).
    pub fn read_counts(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        buffers: &SceneBuffers,
    ) -> Result<RayCounts, Error> {
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("counters") });
        encoder.copy_buffer_to_buffer(buffers.buffer("ray_counters"), 0, &buffers.counters_readback, 0, None);
        queue.submit([encoder.finish()]);
        map_read(device, &buffers.counters_readback, "ray counter readback")?;
        let c: RayCounterRecord = {
            let view = buffers
                .counters_readback
                .slice(..)
                .get_mapped_range()
                .map_err(|e| Error::gpu_caused(e.to_string(), e))?;
            *bytemuck::from_bytes(&view)
        };
        buffers.counters_readback.unmap();
        let word = |w: [u32; 2]| (w[1] as u64) << 32 | w[0] as u64;
        Ok(RayCounts { primary: word(c.primary), shadow: word(c.shadow), secondary: word(c.secondary) })
    }

    /// Renders `frame` of the scene `data`, calling `progress(done, total)`
    /// after each tile: the whole image (see [`GpuRenderer::render_bands`]
    /// for an image of any size in bounded memory).
    pub fn render(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: &SceneData,
        frame: &FrameRecord,
        progress: &dyn Fn(u32, u32),
    ) -> Result<GpuRender, Error> {
        let (width, height) = (frame.width, frame.height);
        let mut pixels = Vec::with_capacity((width * height) as usize);
        let mut cut = Vec::new();
        let (counts, trace_secs) = self.render_bands(device, queue, data, frame, progress, &mut |band| {
            let base = band.y0 * width;
            cut.extend(band.cut.iter().map(|&i| base + i));
            pixels.extend_from_slice(band.pixels);
            Ok(())
        })?;
        Ok(GpuRender { image: Image { width, height, pixels }, counts, trace_secs, cut })
    }

    /// Renders `frame` of the scene `data` a band of [`TILE_SIZE`] rows at
    /// a time (the last band shorter), handing each band to `sink` as soon
    /// as its tiles are in, with the pixels the driver cut short in it;
    /// `progress(done, total)` after each tile. Returns the rays traced and
    /// the seconds from the first submission to the last readback. Memory
    /// is one band, whatever the image size.
    pub fn render_bands(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        data: &SceneData,
        frame: &FrameRecord,
        progress: &dyn Fn(u32, u32),
        sink: &mut dyn FnMut(Band<'_>) -> Result<(), Error>,
    ) -> Result<(RayCounts, f64), Error> {
        let image_frame = frame;
        let (width, height) = (frame.width, frame.height);
        let tile = TILE_SIZE.min(width.max(height));
        let buffers = self.upload(device, data, (tile as u64) * (tile as u64) * 16)?;

        // Render tile by tile, one sample per dispatch, reading each tile's
        // sums back into its band once its last sample is in
        let tiles_x = width.div_ceil(tile);
        let tiles_y = height.div_ceil(tile);
        let spp = image_frame.spp;
        let passes = spp.div_ceil(SAMPLES_PER_DISPATCH);
        let total = tiles_x * tiles_y * passes;
        let inv_spp = 1.0 / spp as f32;
        let mut band_pixels = vec![[0f32; 4]; (width * tile.min(height)) as usize];
        let mut cut = Vec::new();
        let start = Instant::now();
        for ty in 0..tiles_y {
            let y0 = ty * tile;
            let rows = tile.min(height - y0);
            cut.clear();
            for tx in 0..tiles_x {
                let mut frame = *image_frame;
                frame.tile_x = tx * tile;
                frame.tile_y = y0;
                frame.tile_width = tile.min(width - frame.tile_x);
                frame.tile_height = rows;
                for pass in 0..passes {
                    let first = pass * SAMPLES_PER_DISPATCH;
                    frame.sample_base = image_frame.sample_base + first;
                    frame.pass_samples = SAMPLES_PER_DISPATCH.min(spp - first);
                    frame.accumulate = (pass > 0) as u32;
                    self.dispatch_tile(device, queue, &buffers, &frame, pass + 1 == passes)?;
                    progress((ty * tiles_x + tx) * passes + pass + 1, total);
                }
                {
                    let used = (frame.tile_width * frame.tile_height) as u64 * 16;
                    let view = buffers
                        .tile_readback
                        .slice(..used)
                        .get_mapped_range()
                        .map_err(|e| Error::gpu_caused(e.to_string(), e))?;
                    let tile_data: &[[f32; 4]] = bytemuck::cast_slice(&view);
                    // Divide the sums by spp exactly as the CPU path does
                    for row in 0..frame.tile_height {
                        let src = (row * frame.tile_width) as usize;
                        let dst = (row * width + frame.tile_x) as usize;
                        for k in 0..frame.tile_width as usize {
                            let [r, g, b, passes_cut] = tile_data[src + k];
                            band_pixels[dst + k] = [r * inv_spp, g * inv_spp, b * inv_spp, 1.0];
                            if passes_cut != 0.0 {
                                // An index within a band of at most 16384 x 256 pixels
                                #[expect(clippy::cast_possible_truncation, reason = "below 2^22")]
                                cut.push((dst + k) as u32);
                            }
                        }
                    }
                }
                buffers.tile_readback.unmap();
            }
            // Tiles finish in their own order: the band's cut pixels in order
            cut.sort_unstable();
            let rays = self.read_counts(device, queue, &buffers)?.total();
            sink(Band { y0, pixels: &mut band_pixels[..(rows * width) as usize], cut: &cut, rays })?;
        }

        // Read the ray counters back
        let counts = self.read_counts(device, queue, &buffers)?;
        Ok((counts, start.elapsed().as_secs_f64()))
    }
}

/// The device resources of one scene's renders: the scene's records, the
/// frame uniform (written before every dispatch), the tile of pixel sums
/// and the ray counters.
pub struct SceneBuffers {
    /// The scene's records, the frame uniform and the ray counters, under
    /// the names of their WGSL variables.
    scene: Vec<(&'static str, wgpu::Buffer)>,
    tile_pixels: wgpu::Buffer,
    tile_readback: wgpu::Buffer,
    counters_readback: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

/// A tile buffer of `bytes` and its mappable copy.
fn tile_buffers(device: &wgpu::Device, bytes: u64) -> (wgpu::Buffer, wgpu::Buffer) {
    let tile_pixels = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("tile pixels"),
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let tile_readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("tile readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    (tile_pixels, tile_readback)
}

impl SceneBuffers {
    /// The scene buffer bound as the WGSL variable `name`.
    fn buffer(&self, name: &str) -> &wgpu::Buffer {
        let found = self.scene.iter().find(|(n, _)| *n == name);
        // Every name looked up here is one `upload` creates
        &found.expect("a buffer `upload` creates").1
    }

    /// The tile's pixel sums (linear RGBA f32 per pixel), usable as a
    /// read-only storage buffer by other pipelines (the viewer's display).
    pub fn tile_pixels(&self) -> &wgpu::Buffer {
        &self.tile_pixels
    }
}
