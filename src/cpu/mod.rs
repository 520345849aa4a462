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

use crate::image::Image;
use crate::scene::build::SceneData;
use crate::shared::{FrameRecord, RayCounts};

/// Renders `frame` of the scene `data` on the CPU. `progress(done, total)`
/// is called as rows finish (from worker threads).
pub fn render(data: &SceneData, frame: &FrameRecord, progress: &(dyn Fn(u32, u32) + Sync)) -> (Image, RayCounts) {
    let (width, height) = (frame.width, frame.height);
    let done = AtomicU32::new(0);
    let rows: Vec<(Vec<[f32; 4]>, RayCounts)> = (0..height)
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
    let mut counts = RayCounts::default();
    let mut pixels = Vec::with_capacity((width * height) as usize);
    for (row, c) in rows {
        pixels.extend(row);
        counts.add(&c);
    }
    (Image { width, height, pixels }, counts)
}
