//! The viewer's GPU resources: the window and its surface, the renderer
//! and the scene's records and buffers, the accumulation (sums) and
//! preview buffers, and the display and accumulate passes bound to them.
//!
//! The scene's records ([`SceneData`], with its BVHs) are built and
//! uploaded in two places, both here: [`Resources::new`] when the window
//! opens and [`Resources::reload`] after the scene changes on disk. A
//! resize ([`Resources::resize`]) and a camera move touch only the frame
//! record and the buffers the image size sets (tile, sums, preview).

use std::sync::Arc;

use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use crate::error::Error;
use crate::gpu::context::{self, WindowContext};
use crate::gpu::renderer::{map_read, GpuRenderer, SceneBuffers};
use crate::gpu::shader::ProgramKinds;
use crate::image::Image;
use crate::scene::build::{frame_record, set_camera, RenderOptions, SceneData};
use crate::scene::Scene;
use crate::shared::FrameRecord;

use super::accumulate::AccumulatePass;
use super::display::{self, DisplayPass, GpuDisplay};
use super::progressive::Progress;

/// The window, its device and surface, and the buffers traced into and
/// drawn from.
pub(super) struct Resources {
    pub(super) window: Arc<Window>,
    pub(super) context: WindowContext,
    config: wgpu::SurfaceConfiguration,
    display: DisplayPass,
    pub(super) accumulate: AccumulatePass,
    pub(super) accumulate_group: wgpu::BindGroup,
    pub(super) renderer: GpuRenderer,
    kinds: ProgramKinds,
    pub(super) data: SceneData,
    /// The frame traced: camera, image size, samples per pixel.
    pub(super) frame: FrameRecord,
    pub(super) buffers: SceneBuffers,
    sums: wgpu::Buffer,
    pub(super) preview: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl Resources {
    /// Opens a window of inner size `requested`, acquires a device for it
    /// and builds `scene` for `spp` samples at the window's actual inner
    /// size, which it returns with the resources.
    pub(super) fn new(
        event_loop: &ActiveEventLoop,
        requested: (u32, u32),
        scene: &Scene,
        spp: u32,
    ) -> Result<(Self, (u32, u32)), Error> {
        let (width, height) = requested;
        let attributes = Window::default_attributes()
            .with_title("glint view")
            .with_inner_size(winit::dpi::PhysicalSize::new(width, height));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| Error::usage_caused(format!("cannot open a window: {e}"), e))?,
        );
        let gpu = context::acquire_for_window(Box::new(event_loop.owned_display_handle()), window.clone())?;

        // Configure the surface: a plain 8-bit format, no vsync wait
        let caps = gpu.surface.get_capabilities(&gpu.adapter);
        let format =
            display::choose_format(&caps.formats).ok_or_else(|| Error::gpu("the window's surface offers no format"))?;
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

        // Build the scene on load
        let data = SceneData::new(scene);
        let frame = frame_for(scene, size, spp, &scene.camera);
        let renderer = GpuRenderer::for_scene(&gpu.gpu.device, &gpu.gpu.queue, &data)?;
        let kinds = ProgramKinds::of(&data);
        let (buffers, sums, preview, bind_group) = allocate(&gpu.gpu.device, &renderer, &display, &data, &frame)?;
        let accumulate_group = accumulate.bind(&gpu.gpu.device, buffers.tile_pixels(), &sums);
        let resources = Resources {
            window,
            context: gpu,
            config,
            display,
            accumulate,
            accumulate_group,
            renderer,
            kinds,
            data,
            frame,
            buffers,
            sums,
            preview,
            bind_group,
        };
        Ok((resources, size))
    }

    pub(super) fn device(&self) -> &wgpu::Device {
        &self.context.gpu.device
    }

    pub(super) fn queue(&self) -> &wgpu::Queue {
        &self.context.gpu.queue
    }

    /// Builds the reloaded `scene` at `size` with `spp`, seen from
    /// `camera`, and makes it the scene traced; the pipeline is rebuilt
    /// only when the shape kinds change. On an error the scene traced is
    /// unchanged, unless only the new buffers failed.
    pub(super) fn reload(
        &mut self,
        scene: &Scene,
        size: (u32, u32),
        spp: u32,
        camera: &crate::scene::Camera,
    ) -> Result<(), Error> {
        // Build the scene on reload
        let data = SceneData::new(scene);
        let frame = frame_for(scene, size, spp, camera);
        // Rebuild the pipeline only when the shape kinds change
        let kinds = ProgramKinds::of(&data);
        if kinds != self.kinds {
            self.renderer = GpuRenderer::for_scene(self.device(), self.queue(), &data)?;
            self.kinds = kinds;
        }
        self.install(data, frame)
    }

    /// Reconfigures the surface to `size` and makes the frame `size` with
    /// `spp`, seen from `camera`: the scene's records and buffers stay,
    /// the buffers the image size sets are made anew.
    pub(super) fn resize(
        &mut self,
        scene: &Scene,
        size: (u32, u32),
        spp: u32,
        camera: &crate::scene::Camera,
    ) -> Result<(), Error> {
        self.config.width = size.0;
        self.config.height = size.1;
        self.context.surface.configure(&self.context.gpu.device, &self.config);
        let frame = frame_for(scene, size, spp, camera);
        let bytes = image_bytes(&frame);
        self.renderer.resize_tile(&self.context.gpu.device, &mut self.buffers, bytes)?;
        let (sums, preview, bind_group) = image_buffers(self.device(), &self.display, bytes);
        self.accumulate_group = self.accumulate.bind(self.device(), self.buffers.tile_pixels(), &sums);
        self.frame = frame;
        self.sums = sums;
        self.preview = preview;
        self.bind_group = bind_group;
        Ok(())
    }

    /// Makes `data` the scene traced and `frame` the frame, with new buffers.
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
        Ok(())
    }

    pub(super) fn wait(&self) -> Result<(), Error> {
        self.device()
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| Error::gpu_caused(format!("waiting for the device: {e}"), e))
    }

    /// Draws the sums (or the preview) of `progress` to the window; a frame
    /// the surface cannot give is skipped.
    pub(super) fn draw(&mut self, progress: &Progress) {
        let texture = match self.context.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.context.surface.configure(&self.context.gpu.device, &self.config);
                return;
            }
            _ => return,
        };
        let view = texture.texture.create_view(&wgpu::TextureViewDescriptor::default());
        let uniform = GpuDisplay {
            image_size: glam::UVec2::new(progress.size.0, progress.size.1),
            preview_size: glam::UVec2::new(progress.preview_size.0, progress.preview_size.1),
            target_size: glam::Vec2::new(self.config.width as f32, self.config.height as f32),
            count: progress.passes,
            rows_done: progress.row,
            encode_srgb: 0,
            _pad: [0; 3],
        };
        let mut encoder = self.device().create_command_encoder(&Default::default());
        self.display.draw(self.queue(), &mut encoder, &self.bind_group, &view, &uniform);
        self.queue().submit([encoder.finish()]);
        self.window.pre_present_notify();
        self.queue().present(texture);
    }

    /// The current image: the sums divided by each row's pass count in
    /// `progress`, as `gpu::renderer::render` divides them.
    pub(super) fn image(&self, progress: &Progress) -> Result<Image, Error> {
        if progress.passes == 0 {
            return Err(Error::usage("nothing to save yet: the first pass is still being traced"));
        }
        let (w, h) = progress.size;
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
        map_read(self.device(), &readback, "image readback")?;
        let mut pixels = Vec::with_capacity((w * h) as usize);
        {
            let view = readback.slice(..).get_mapped_range().map_err(|e| Error::gpu_caused(e.to_string(), e))?;
            let sums: &[[f32; 4]] = bytemuck::cast_slice(&view);
            for y in 0..h {
                let count = progress.passes + (y < progress.row) as u32;
                let inv = 1.0 / count as f32;
                for &[r, g, b, _] in &sums[(y * w) as usize..((y + 1) * w) as usize] {
                    pixels.push([r * inv, g * inv, b * inv, 1.0]);
                }
            }
        }
        readback.unmap();
        Ok(Image { width: w, height: h, pixels })
    }
}

/// The frame record of `scene` at `size` with `spp`, seen from `camera`.
fn frame_for(scene: &Scene, size: (u32, u32), spp: u32, camera: &crate::scene::Camera) -> FrameRecord {
    let options = RenderOptions { width: Some(size.0), height: Some(size.1), spp: Some(spp), max_depth: None };
    let mut frame = frame_record(scene, &options);
    set_camera(&mut frame, camera);
    frame
}

/// Bytes of a linear RGBA f32 buffer the size of `frame`'s image.
fn image_bytes(frame: &FrameRecord) -> u64 {
    frame.width as u64 * frame.height as u64 * 16
}

/// The sums and preview buffers of `bytes`, and the display's bind group
/// over them.
fn image_buffers(
    device: &wgpu::Device,
    display: &DisplayPass,
    bytes: u64,
) -> (wgpu::Buffer, wgpu::Buffer, wgpu::BindGroup) {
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
    (sums, preview, bind_group)
}

/// The renderer's buffers for `data` with a tile the size of `frame`'s
/// image, the sums and preview buffers, and the display's bind group over
/// them.
fn allocate(
    device: &wgpu::Device,
    renderer: &GpuRenderer,
    display: &DisplayPass,
    data: &SceneData,
    frame: &FrameRecord,
) -> Result<(SceneBuffers, wgpu::Buffer, wgpu::Buffer, wgpu::BindGroup), Error> {
    let bytes = image_bytes(frame);
    let buffers = renderer.upload(device, data, bytes)?;
    let (sums, preview, bind_group) = image_buffers(device, display, bytes);
    Ok((buffers, sums, preview, bind_group))
}
