//! Adding a band's sample into the viewer's sums (WGSL in
//! `shaders/viewer/accumulate.wgsl`).
//!
//! The renderer traces a band into the start of its tile buffer (stride:
//! the band's width), while the viewer's sums hold the whole image. Each
//! band is traced with `accumulate = 0`, so the tile holds exactly the new
//! sample, and this pass adds it to the sums at the band's offset: the same
//! `sum + sample` the renderer forms, so the sums are bit-identical to those
//! of `glint render`.

use bytemuck::{Pod, Zeroable};

use crate::gpu::bindings::{self, BufferBinding};

/// The accumulate shader's source.
pub const ACCUMULATE_WGSL: &str = include_str!("../../shaders/viewer/accumulate.wgsl");

/// Workgroup width of `add_band`.
const WORKGROUP: u32 = 256;

/// The accumulate pass's uniform. Twin: `Band` in `accumulate.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
pub struct GpuBand {
    /// Index of the band's first pixel in the sums.
    pub offset: u32,
    /// Pixels in the band.
    pub count: u32,
    /// Non-zero: the first pass, which overwrites the sums.
    pub overwrite: u32,
    /// Padding.
    pub _pad: u32,
}

const _: () = assert!(std::mem::size_of::<GpuBand>() == 16);

/// The accumulate pipeline and its uniform.
pub struct AccumulatePass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    bindings: Vec<BufferBinding>,
    uniform: wgpu::Buffer,
}

impl AccumulatePass {
    /// Builds the pipeline.
    pub fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("glint accumulate"),
            source: wgpu::ShaderSource::Wgsl(ACCUMULATE_WGSL.into()),
        });
        let bindings = bindings::fixed_program_bindings(ACCUMULATE_WGSL, "add_band");
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("glint accumulate"),
            entries: &bindings::layout_entries(&bindings),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("glint accumulate"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("glint accumulate"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("add_band"),
            compilation_options: Default::default(),
            cache: None,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("glint accumulate"),
            size: std::mem::size_of::<GpuBand>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self { pipeline, layout, bindings, uniform }
    }

    /// A bind group reading `tile` and adding into `sums`.
    pub fn bind(&self, device: &wgpu::Device, tile: &wgpu::Buffer, sums: &wgpu::Buffer) -> wgpu::BindGroup {
        let buffers = [("band", &self.uniform), ("tile", tile), ("sums", sums)];
        // Every binding of the built-in program is named above
        bindings::bind_group(device, "glint accumulate", &self.layout, &self.bindings, &buffers)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// Adds the tile's first `band.count` pixels into the sums from
    /// `band.offset` on (submits; does not wait).
    pub fn add(&self, device: &wgpu::Device, queue: &wgpu::Queue, bind_group: &wgpu::BindGroup, band: &GpuBand) {
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(band));
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("accumulate") });
        {
            let mut pass = encoder
                .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("accumulate"), timestamp_writes: None });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.dispatch_workgroups(band.count.div_ceil(WORKGROUP).clamp(1, 65535), 1, 1);
        }
        queue.submit([encoder.finish()]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uniform_matches_the_wgsl_struct() {
        let module = naga::front::wgsl::parse_str(ACCUMULATE_WGSL).unwrap_or_else(|e| panic!("{e}"));
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::empty())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{e:?}"));
        let (_, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("Band"))
            .unwrap_or_else(|| panic!("no Band struct"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else { panic!("Band is not a struct") };
        assert_eq!(*span as usize, std::mem::size_of::<GpuBand>());
        let expected = [
            ("offset", std::mem::offset_of!(GpuBand, offset)),
            ("count", std::mem::offset_of!(GpuBand, count)),
            ("overwrite", std::mem::offset_of!(GpuBand, overwrite)),
        ];
        for (name, offset) in expected {
            let m = members.iter().find(|m| m.name.as_deref() == Some(name)).unwrap_or_else(|| panic!("{name}"));
            assert_eq!(m.offset as usize, offset, "{name}");
        }
    }
}
