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

impl CheckedRender {
    /// How many pixels were traced again.
    pub fn retraced(&self) -> usize {
        self.gpu.cut.len()
    }

    /// The one-line warning a render prints when pixels were traced again
    /// (`None` when none were).
    pub fn warning(&self) -> Option<String> {
        (self.retraced() > 0).then(|| {
            format!(
                "{} of {} pixels reached the GPU driver's loop limit (lavapipe's 65535 iterations an invocation) \
                 and were traced again on the CPU path ({:.3} s)",
                self.retraced(),
                self.gpu.image.pixels.len(),
                self.retrace_secs
            )
        })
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
    let mut gpu = renderer.render(device, queue, data, frame, progress)?;
    let t = Instant::now();
    let width = frame.width;
    let traced: Vec<([f32; 4], RayCounts)> = gpu
        .cut
        .par_iter()
        .map(|&i| {
            let mut counts = RayCounts::default();
            let pixel = render_pixel(data, frame, i % width, i / width, &mut counts);
            (pixel.extend(1.0).to_array(), counts)
        })
        .collect();
    let mut retrace_counts = RayCounts::default();
    for (&i, (pixel, counts)) in gpu.cut.iter().zip(&traced) {
        gpu.image.pixels[i as usize] = *pixel;
        retrace_counts.add(counts);
    }
    Ok(CheckedRender { gpu, retrace_counts, retrace_secs: t.elapsed().as_secs_f64() })
}
