//! The display pass: a render pipeline that draws one full-screen triangle
//! whose fragment stage reads the accumulated sums as read-only storage,
//! divides by the sample count and encodes sRGB (WGSL in
//! `shaders/viewer/display.wgsl`).
//!
//! The surface gets a non-sRGB format when it offers one and the shader
//! applies `image::linear_to_srgb`'s formula itself, so the window shows the
//! values a PNG of the same sums stores (within the 1-ULP differences of
//! `pow`); on a surface with only sRGB formats the hardware encodes instead
//! (`encode_srgb = 0`). The image is scaled to the surface by nearest pixel.

use bytemuck::{Pod, Zeroable};

use crate::gpu::bindings::{self, BufferBinding};
use glam::{UVec2, Vec2};

/// The display shader's source.
pub const DISPLAY_WGSL: &str = include_str!("../../shaders/viewer/display.wgsl");

/// The display pass's uniform. Twin: `Display` in `display.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuDisplay {
    /// Size of the accumulated image, in pixels.
    pub image_size: UVec2,
    /// Size of the preview image, in pixels.
    pub preview_size: UVec2,
    /// Size of the surface drawn to, in pixels.
    pub target_size: Vec2,
    /// Complete passes in the accumulation buffer.
    pub count: u32,
    /// Rows of the pass in progress already traced (they hold `count + 1`).
    pub rows_done: u32,
    /// Non-zero: the shader encodes sRGB.
    pub encode_srgb: u32,
    /// Padding.
    pub _pad: [u32; 3],
}

const _: () = assert!(std::mem::size_of::<GpuDisplay>() == 48);

/// The display pipeline and its uniform.
pub struct DisplayPass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    bindings: Vec<BufferBinding>,
    uniform: wgpu::Buffer,
    /// Whether the shader encodes sRGB for this surface format.
    pub encode_srgb: bool,
}

impl DisplayPass {
    /// Builds the pipeline for surfaces of `format`.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("glint display"),
            source: wgpu::ShaderSource::Wgsl(DISPLAY_WGSL.into()),
        });
        let bindings = bindings::fixed_program_bindings(DISPLAY_WGSL, "fs_main");
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("glint display"),
            entries: &bindings::stage_layout_entries(&bindings, wgpu::ShaderStages::FRAGMENT),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("glint display"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("glint display"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState { format, blend: None, write_mask: wgpu::ColorWrites::ALL })],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("glint display"),
            size: std::mem::size_of::<GpuDisplay>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self { pipeline, layout, bindings, uniform, encode_srgb: !format.is_srgb() }
    }

    /// A bind group over the accumulation and preview buffers.
    pub fn bind(&self, device: &wgpu::Device, sums: &wgpu::Buffer, preview: &wgpu::Buffer) -> wgpu::BindGroup {
        let buffers = [("display", &self.uniform), ("sums", sums), ("preview", preview)];
        // Every binding of the built-in program is named above
        bindings::bind_group(device, "glint display", &self.layout, &self.bindings, &buffers)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// Records the pass that draws into `target` with `uniform`.
    pub fn draw(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        bind_group: &wgpu::BindGroup,
        target: &wgpu::TextureView,
        uniform: &GpuDisplay,
    ) {
        let uniform = GpuDisplay { encode_srgb: self.encode_srgb as u32, ..*uniform };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("glint display"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

/// The surface format to use among `formats`: the first non-sRGB 8-bit
/// one (the shader encodes), else the first offered.
pub fn choose_format(formats: &[wgpu::TextureFormat]) -> Option<wgpu::TextureFormat> {
    let plain = [wgpu::TextureFormat::Bgra8Unorm, wgpu::TextureFormat::Rgba8Unorm];
    formats.iter().copied().find(|f| plain.contains(f)).or_else(|| formats.first().copied())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uniform_matches_the_wgsl_struct() {
        let module = naga::front::wgsl::parse_str(DISPLAY_WGSL).unwrap_or_else(|e| panic!("{e}"));
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap_or_else(|e| panic!("{e}"));
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("Display"))
            .unwrap_or_else(|| panic!("no Display struct"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else { panic!("Display is not a struct") };
        assert_eq!(*span as usize, std::mem::size_of::<GpuDisplay>());
        assert_eq!(layouter[handle].size as usize, std::mem::size_of::<GpuDisplay>());
        let offsets: Vec<(String, u32)> =
            members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset)).collect();
        let expected = [
            ("image_size", std::mem::offset_of!(GpuDisplay, image_size)),
            ("preview_size", std::mem::offset_of!(GpuDisplay, preview_size)),
            ("target_size", std::mem::offset_of!(GpuDisplay, target_size)),
            ("count", std::mem::offset_of!(GpuDisplay, count)),
            ("rows_done", std::mem::offset_of!(GpuDisplay, rows_done)),
            ("encode_srgb", std::mem::offset_of!(GpuDisplay, encode_srgb)),
        ];
        for (name, offset) in expected {
            let found = offsets.iter().find(|(n, _)| n == name).unwrap_or_else(|| panic!("no member {name}"));
            assert_eq!(found.1 as usize, offset, "{name}");
        }
    }

    #[test]
    fn the_shader_validates() {
        let module = naga::front::wgsl::parse_str(DISPLAY_WGSL).unwrap_or_else(|e| panic!("{e}"));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{e:?}"));
    }

    #[test]
    fn plain_formats_are_preferred() {
        use wgpu::TextureFormat::*;
        assert_eq!(choose_format(&[Bgra8UnormSrgb, Bgra8Unorm]), Some(Bgra8Unorm));
        assert_eq!(choose_format(&[Rgba8UnormSrgb]), Some(Rgba8UnormSrgb));
        assert_eq!(choose_format(&[]), None);
    }
}
