//! A frame rendered on the GPU and checked: the pixels whose trace the
//! driver cut short are traced again on the CPU path, so the image is right
//! whatever the driver's limits.
//!
//! lavapipe ends every loop of a shader invocation once they have run 65535
//! iterations together, silently (see `shaders/trace.wgsl`, `render_tile`).
//! A scene with enough objects, lights or bounces reaches that in some
//! pixels; the GPU marks them ([`GpuRender::cut`]) and
//! [`render_gpu_checked`] replaces each with the CPU path's trace of all its
//! samples, which is the value the GPU would have computed (the comparison
//! tests hold the two paths together).

use std::time::Instant;

use rayon::prelude::*;

use crate::cpu::trace::render_pixel;
use crate::error::Error;
use crate::gpu::renderer::{GpuRender, GpuRenderer};
use crate::image::{Band, Image};
use crate::scene::build::SceneData;
use crate::shared::{FrameRecord, RayCounts};

/// A GPU render with its cut pixels traced again on the CPU path.
#[derive(Debug, Clone)]
pub struct CheckedRender {
    /// The GPU's render, its cut pixels replaced; `cut` still lists them.
    pub gpu: GpuRender,
    /// Rays the CPU path traced for them.
    pub retrace_counts: RayCounts,
    /// Seconds the CPU path took for them.
    pub retrace_secs: f64,
}

impl BandsRendered {
    /// The one-line warning a render prints when pixels were traced again
    /// (`None` when none were), for an image of `pixels` pixels.
    pub fn warning(&self, pixels: usize) -> Option<String> {
        (self.retraced > 0).then(|| {
            format!(
                "{} of {pixels} pixels reached the GPU driver's loop limit (lavapipe's 65535 iterations an invocation) \
                 and were traced again on the CPU path ({:.3} s)",
                self.retraced, self.retrace_secs
            )
        })
    }
}

impl CheckedRender {
    /// How many pixels were traced again.
    pub fn retraced(&self) -> usize {
        self.gpu.cut.len()
    }

    /// The one-line warning a render prints when pixels were traced again
    /// (`None` when none were).
    pub fn warning(&self) -> Option<String> {
        let bands = BandsRendered { retraced: self.retraced(), retrace_secs: self.retrace_secs, ..Default::default() };
        bands.warning(self.gpu.image.pixels.len())
    }
}

/// Renders `frame` of `data` with `renderer`, then traces the pixels the
/// driver cut short again on the CPU path (in parallel) and puts them in
/// the image.
pub fn render_gpu_checked(
    renderer: &GpuRenderer,
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    data: &SceneData,
    frame: &FrameRecord,
    progress: &dyn Fn(u32, u32),
) -> Result<CheckedRender, Error> {
    let (width, height) = (frame.width, frame.height);
    let mut pixels = Vec::with_capacity((width * height) as usize);
    let mut cut = Vec::new();
    let checked = render_gpu_checked_bands(renderer, device, queue, data, frame, progress, &mut |band| {
        cut.extend(band.cut.iter().map(|&i| band.y0 * width + i));
        pixels.extend_from_slice(band.pixels);
        Ok(())
    })?;
    let image = Image { width, height, pixels };
    let gpu = GpuRender { image, counts: checked.counts, trace_secs: checked.trace_secs, cut };
    Ok(CheckedRender { gpu, retrace_counts: checked.retrace_counts, retrace_secs: checked.retrace_secs })
}

/// What [`render_gpu_checked_bands`] did, besides the bands.
#[derive(Debug, Clone, Copy, Default)]
pub struct BandsRendered {
    /// Rays the GPU traced.
    pub counts: RayCounts,
    /// Seconds from the first submission to the last readback.
    pub trace_secs: f64,
    /// Pixels traced again on the CPU path.
    pub retraced: usize,
    /// Rays the CPU path traced for them.
    pub retrace_counts: RayCounts,
    /// Seconds the CPU path took for them.
    pub retrace_secs: f64,
}

/// [`render_gpu_checked`] a band at a time: each band's cut pixels are
/// traced again on the CPU path before `sink` gets it (with `cut` still
/// naming them), so an image of any size renders checked in the memory of
/// one band.
pub fn render_gpu_checked_bands(
    renderer: &GpuRenderer,
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    data: &SceneData,
    frame: &FrameRecord,
    progress: &dyn Fn(u32, u32),
    sink: &mut dyn FnMut(Band<'_>) -> Result<(), Error>,
) -> Result<BandsRendered, Error> {
    let width = frame.width;
    let mut done = BandsRendered::default();
    let (counts, trace_secs) = renderer.render_bands(device, queue, data, frame, progress, &mut |band| {
        let t = Instant::now();
        let traced: Vec<([f32; 4], RayCounts)> = band
            .cut
            .par_iter()
            .map(|&i| {
                let mut counts = RayCounts::default();
                let pixel = render_pixel(data, frame, i % width, band.y0 + i / width, &mut counts);
                (pixel.extend(1.0).to_array(), counts)
            })
            .collect();
        for (&i, (pixel, counts)) in band.cut.iter().zip(&traced) {
            band.pixels[i as usize] = *pixel;
            done.retrace_counts.add(counts);
        }
        done.retraced += band.cut.len();
        done.retrace_secs += t.elapsed().as_secs_f64();
        sink(band)
    })?;
    done.counts = counts;
    // The re-tracing ran between the GPU's tiles: it is not GPU time
    done.trace_secs = trace_secs - done.retrace_secs;
    Ok(done)
}
