//! The CPU reference renderer: the GPU algorithm in Rust, function for
//! function, in f32, parallel over rows with rayon.
//!
//! Each file here has a WGSL twin of the same stem in `shaders/`:
//! `camera.rs` / `camera.wgsl`, `intersect.rs` / `intersect.wgsl`,
//! `shade.rs` / `shade.wgsl`, `trace.rs` / `trace.wgsl`. It is the oracle
//! every GPU test is compared with, and the fallback renderer when no
//! Vulkan adapter exists.

pub mod camera;
pub mod intersect;
pub mod ray_batch;
pub mod shade;
pub mod trace;

use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;

use crate::error::Error;
use crate::image::{Band, Image};
use crate::scene::build::SceneData;
use crate::shared::{FrameRecord, RayCounts};

/// Renders `frame` of the scene `data` on the CPU. `progress(done, total)`
/// is called as rows finish (from worker threads).
pub fn render(data: &SceneData, frame: &FrameRecord, progress: &(dyn Fn(u32, u32) + Sync)) -> (Image, RayCounts) {
    let (width, height) = (frame.width, frame.height);
    let mut pixels = Vec::with_capacity((width * height) as usize);
    let counts = render_bands(data, frame, height.max(1), progress, &mut |band| {
        pixels.extend_from_slice(band.pixels);
        Ok(())
    })
    .unwrap_or_default();
    (Image { width, height, pixels }, counts)
}

/// Renders `frame` of the scene `data` on the CPU a band of `band_rows`
/// rows at a time (each band's rows in parallel), handing each band to
/// `sink` when it is done; memory is one band, whatever the image size.
/// `progress(done, total)` is called as rows finish (from worker threads).
/// Stops at the first error `sink` returns.
pub fn render_bands(
    data: &SceneData,
    frame: &FrameRecord,
    band_rows: u32,
    progress: &(dyn Fn(u32, u32) + Sync),
    sink: &mut dyn FnMut(Band<'_>) -> Result<(), Error>,
) -> Result<RayCounts, Error> {
    let (width, height) = (frame.width, frame.height);
    let done = AtomicU32::new(0);
    let mut counts = RayCounts::default();
    let mut y0 = 0;
    while y0 < height {
        let rows_here = band_rows.max(1).min(height - y0);
        let rows: Vec<(Vec<[f32; 4]>, RayCounts)> = (y0..y0 + rows_here)
            .into_par_iter()
            .map(|y| {
                let mut counts = RayCounts::default();
                let row = (0..width)
                    .map(|x| trace::render_pixel(data, frame, x, y, &mut counts).extend(1.0).to_array())
                    .collect();
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, height);
                (row, counts)
            })
            .collect();
        let mut pixels = Vec::with_capacity((rows_here * width) as usize);
        for (row, c) in rows {
            pixels.extend(row);
            counts.add(&c);
        }
        sink(Band { y0, pixels: &mut pixels, cut: &[], rays: counts.total() })?;
        y0 += rows_here;
    }
    Ok(counts)
}
