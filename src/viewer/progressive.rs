//! Progressive refinement: which sample index each pass traces, and how a
//! pass is cut into bands of rows that fit the frame budget.
//!
//! The renderer's sample `s` of `spp` lies in stratum `s` of an `nx` by
//! `ny` grid over the pixel (`sampling::sample_offset`), filled row by row.
//! The k-th accumulated sample of the viewer is sample `order[k]` of a
//! render with `spp` samples:
//! - with `--frames N`, `spp = N` and the order is the identity, so the
//!   accumulated image holds exactly the samples of `glint render --spp N`,
//!   added in the same order (the same floating-point sums);
//! - interactively, `spp` is the sample limit and the order visits the
//!   strata in bit-reversed Morton order, so every prefix is spread over
//!   the whole pixel rather than filling the top rows of strata first.
//!
//! A pass covers the image in bands of full rows (the sums of a band are
//! contiguous in the accumulation buffer). [`BandPlanner`] sizes the bands
//! from the measured time per row so that a frame's tracing stays within
//! its budget, and adapts as the view changes.
//!
//! `Progress` is the window's place in that schedule: the image size, the
//! passes complete and the rows of the one in progress, the preview's size,
//! and the time spent tracing. It traces the next bands (or the preview)
//! with the viewer's GPU resources and starts over when the view changes.

use std::time::Instant;

use crate::error::Error;
use crate::sampling::strata;
use crate::scene::build::set_camera;
use crate::scene::Camera;
use crate::shared::FrameRecord;

use super::accumulate::GpuBand;
use super::resources::Resources;
use super::FRAME_BUDGET_SECS;

/// The order in which a viewer visits the `spp` sample indices of a pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleOrder {
    /// The `spp` the samples are stratified for (the frame's `spp`).
    pub spp: u32,
    /// `order[k]`: the sample index the k-th pass traces; a permutation of
    /// `0..spp`.
    pub order: Vec<u32>,
}

impl SampleOrder {
    /// The samples of `glint render --spp spp`, in its order.
    pub fn identity(spp: u32) -> Self {
        Self { spp, order: (0..spp).collect() }
    }

    /// The samples `0..spp`, strata visited in bit-reversed Morton order.
    pub fn spread(spp: u32) -> Self {
        if spp <= 1 {
            return Self::identity(spp);
        }
        let (nx, ny) = strata(spp);
        let bits = 32 - (nx.max(ny) - 1).leading_zeros();
        let mut keyed: Vec<(u64, u32)> = (0..spp)
            .map(|s| {
                let (cx, cy) = (s % nx, s / nx);
                // Interleave the stratum's coordinates, then reverse the
                // bits: consecutive keys land in far-apart strata
                let mut morton = 0u64;
                for b in 0..bits {
                    morton |= (((cx >> b) & 1) as u64) << (2 * b);
                    morton |= (((cy >> b) & 1) as u64) << (2 * b + 1);
                }
                let key = morton.reverse_bits() >> (64 - 2 * bits);
                (key, s)
            })
            .collect();
        keyed.sort_unstable();
        Self { spp, order: keyed.into_iter().map(|(_, s)| s).collect() }
    }

    /// How many passes refine the image.
    #[expect(clippy::cast_possible_truncation, reason = "the order is a permutation of 0..spp, spp a u32")]
    pub fn len(&self) -> u32 {
        self.order.len() as u32
    }

    /// Whether there is nothing to trace.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }
}

/// Sizes bands of rows to a time budget, from the measured cost per row.
#[derive(Debug, Clone)]
pub struct BandPlanner {
    /// Seconds of tracing wanted per frame.
    pub budget_secs: f64,
    /// Smoothed seconds per image row of one sample, once measured.
    secs_per_row: Option<f64>,
}

impl BandPlanner {
    /// A planner with no measurement yet.
    pub fn new(budget_secs: f64) -> Self {
        Self { budget_secs, secs_per_row: None }
    }

    /// Rows for the next band starting at `row` of an image `height` rows
    /// high, given `spent` seconds already used this frame; 0 when the
    /// frame's budget is spent. The first band of a frame is never 0 rows,
    /// so a pass always advances. Before any measurement, 8 rows.
    pub fn next_rows(&self, row: u32, height: u32, spent: f64) -> u32 {
        let left = height.saturating_sub(row);
        #[expect(clippy::cast_possible_truncation, reason = "clamped to u32's range first (a NaN becomes 0)")]
        let rows = match self.secs_per_row {
            None => 8,
            Some(r) => ((self.budget_secs - spent) / r.max(1e-9)).floor().clamp(0.0, u32::MAX as f64) as u32,
        };
        let rows = if spent == 0.0 { rows.max(1) } else { rows };
        rows.min(left)
    }

    /// Records that `rows` rows took `secs` seconds.
    pub fn record(&mut self, rows: u32, secs: f64) {
        if rows == 0 {
            return;
        }
        let r = secs / rows as f64;
        // Follow changes in cost quickly, without chasing single outliers
        self.secs_per_row = Some(match self.secs_per_row {
            None => r,
            Some(old) => 0.5 * old + 0.5 * r,
        });
    }

    /// Seconds per row of one sample, once measured.
    pub fn secs_per_row(&self) -> Option<f64> {
        self.secs_per_row
    }
}

/// The side divisor of the next preview drawn while the camera moves,
/// from the current divisor `d` and the `secs` its last preview took: the
/// pixel count scales with the budget over the measured time (so `d` with
/// its square root), at most doubling or halving per frame so one slow
/// frame (another process, a lazy driver compile) does not collapse the
/// preview. It stays between 1 and a divisor that keeps the preview's long
/// side at 32 pixels or more.
pub fn next_divisor(d: u32, secs: f64, budget_secs: f64, width: u32, height: u32) -> u32 {
    let most = (width.max(height) / 32).max(1);
    let ratio = (secs / budget_secs.max(1e-9)).sqrt().clamp(0.5, 2.0);
    let wanted = d as f64 * ratio;
    // Hysteresis: keep d while the preview is within about 20% of the budget
    let next = if ratio > 1.1 {
        wanted.ceil()
    } else if ratio < 0.9 {
        wanted.floor()
    } else {
        d as f64
    };
    #[expect(
        clippy::cast_possible_truncation,
        reason = "a whole number of at most 2 d: `as` saturates, the clamp bounds it"
    )]
    let next = next as u32;
    next.clamp(1, most)
}

/// The viewer's progress through the passes of its image.
pub(super) struct Progress {
    /// Image size: the window's inner size.
    pub(super) size: (u32, u32),
    pub(super) preview_size: (u32, u32),
    preview_divisor: u32,
    pub(super) order: SampleOrder,
    /// Complete passes in `sums`.
    pub(super) passes: u32,
    /// Rows of the pass in progress already traced.
    pub(super) row: u32,
    pub(super) planner: BandPlanner,
    pub(super) preview_stale: bool,
    /// When the first band was traced.
    pub(super) first_trace: Option<Instant>,
    /// Seconds spent tracing bands.
    pub(super) trace_secs: f64,
}

impl Progress {
    /// No passes yet of an image of `size`, visiting samples in `order`.
    pub(super) fn new(size: (u32, u32), order: SampleOrder) -> Self {
        Self {
            size,
            preview_size: (1, 1),
            preview_divisor: 4,
            order,
            passes: 0,
            row: 0,
            planner: BandPlanner::new(FRAME_BUDGET_SECS),
            preview_stale: true,
            first_trace: None,
            trace_secs: 0.0,
        }
    }

    /// Forgets the sums: the next pass starts from nothing.
    pub(super) fn reset(&mut self) {
        self.passes = 0;
        self.row = 0;
        self.preview_stale = true;
    }

    /// Traces one sample of the reduced-size preview, seen from `camera`.
    pub(super) fn trace_preview(&mut self, gpu: &Resources, camera: &Camera) -> Result<(), Error> {
        let (w, h) = self.size;
        let d = self.preview_divisor;
        let (pw, ph) = (w.div_ceil(d).max(1), h.div_ceil(d).max(1));
        let mut frame = gpu.frame;
        frame.width = pw;
        frame.height = ph;
        set_camera(&mut frame, camera);
        frame.spp = 1;
        frame.sample_base = 0;
        frame.pass_samples = 1;
        frame.accumulate = 0;
        (frame.tile_x, frame.tile_y, frame.tile_width, frame.tile_height) = (0, 0, pw, ph);

        let t = Instant::now();
        gpu.renderer.trace_pass(gpu.device(), gpu.queue(), &gpu.buffers, &frame)?;
        let bytes = pw as u64 * ph as u64 * 16;
        let mut encoder = gpu.device().create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(gpu.buffers.tile_pixels(), 0, &gpu.preview, 0, bytes);
        gpu.queue().submit([encoder.finish()]);
        gpu.wait()?;
        let secs = t.elapsed().as_secs_f64();
        self.preview_divisor = next_divisor(d, secs, FRAME_BUDGET_SECS, w, h);
        self.preview_size = (pw, ph);
        self.preview_stale = false;
        Ok(())
    }

    /// Traces bands of the pass in progress until the frame's budget is
    /// spent or the passes are done.
    pub(super) fn trace_bands(&mut self, gpu: &Resources) -> Result<(), Error> {
        let h = self.size.1;
        let mut spent = 0.0;
        while self.passes < self.order.len() {
            let rows = self.planner.next_rows(self.row, h, spent);
            if rows == 0 {
                break;
            }
            self.first_trace.get_or_insert_with(Instant::now);
            let t = Instant::now();
            let sample = self.order.order[self.passes as usize];
            self.trace_band(gpu, self.row, rows, sample)?;
            let secs = t.elapsed().as_secs_f64();
            self.planner.record(rows, secs);
            spent += secs;
            self.trace_secs += secs;
            self.row += rows;
            if self.row >= h {
                self.row = 0;
                self.passes += 1;
                if self.passes == self.order.len() {
                    println!("view: converged at {} samples per pixel", self.passes);
                }
            }
        }
        Ok(())
    }

    /// Adds sample `sample` of rows `y0..y0 + rows` to the sums.
    fn trace_band(&self, gpu: &Resources, y0: u32, rows: u32, sample: u32) -> Result<(), Error> {
        let frame = FrameRecord {
            tile_x: 0,
            tile_y: y0,
            tile_width: self.size.0,
            tile_height: rows,
            sample_base: sample,
            pass_samples: 1,
            accumulate: 0,
            ..gpu.frame
        };
        gpu.renderer.trace_pass(gpu.device(), gpu.queue(), &gpu.buffers, &frame)?;
        let band = GpuBand {
            offset: self.size.0 * y0,
            count: self.size.0 * rows,
            overwrite: (self.passes == 0) as u32,
            _pad: 0,
        };
        gpu.accumulate.add(gpu.device(), gpu.queue(), &gpu.accumulate_group, &band);
        gpu.wait()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_permutation(order: &[u32], n: u32) -> bool {
        let mut v = order.to_vec();
        v.sort_unstable();
        v == (0..n).collect::<Vec<_>>()
    }

    #[test]
    fn orders_are_permutations_of_the_samples() {
        for spp in [1, 2, 3, 5, 16, 17, 100, 1000, 1024] {
            assert!(is_permutation(&SampleOrder::identity(spp).order, spp), "identity {spp}");
            assert!(is_permutation(&SampleOrder::spread(spp).order, spp), "spread {spp}");
        }
    }

    #[test]
    fn spread_prefixes_cover_the_pixel() {
        // In a 32x32 grid, the first 4 samples fall one in each quadrant,
        // and the first 16 one in each 8x8 block of strata
        let o = SampleOrder::spread(1024);
        for (prefix, blocks) in [(4usize, 2u32), (16, 4), (64, 8)] {
            let mut seen = std::collections::HashSet::new();
            for &s in &o.order[..prefix] {
                let (cx, cy) = (s % 32, s / 32);
                seen.insert((cx * blocks / 32, cy * blocks / 32));
            }
            assert_eq!(seen.len(), prefix, "prefix {prefix}");
        }
        // The identity order would have put them all in the top row
        assert!(SampleOrder::identity(1024).order[..32].iter().all(|s| s / 32 == 0));
    }

    #[test]
    fn bands_fit_the_budget_and_always_advance() {
        let mut p = BandPlanner::new(0.032);
        assert_eq!(p.next_rows(0, 360, 0.0), 8);
        p.record(8, 0.08); // 10 ms per row
        assert_eq!(p.next_rows(8, 360, 0.0), 3);
        assert_eq!(p.next_rows(8, 360, 0.025), 0);
        // Expensive rows: still one row per frame
        p.record(1, 1.0);
        assert_eq!(p.next_rows(0, 360, 0.0), 1);
        // Cheap rows: capped at what is left of the pass
        let mut q = BandPlanner::new(0.03);
        q.record(100, 1e-4);
        assert_eq!(q.next_rows(350, 360, 0.0), 10);
    }

    #[test]
    fn the_preview_follows_the_budget() {
        // Too slow: the divisor grows, at most doubling per frame
        assert_eq!(next_divisor(2, 0.12, 0.03, 640, 360), 4);
        assert_eq!(next_divisor(2, 100.0, 0.03, 640, 360), 4);
        // Too fast: it shrinks, at most halving, never below 1
        assert_eq!(next_divisor(4, 0.0075, 0.03, 640, 360), 2);
        assert_eq!(next_divisor(1, 0.0001, 0.03, 640, 360), 1);
        // About right: it stays
        assert_eq!(next_divisor(3, 0.031, 0.03, 640, 360), 3);
        // The preview keeps 32 pixels on its long side
        assert_eq!(next_divisor(20, 10.0, 0.03, 640, 360), 20);
        // Converges from a bad start to a frame within the budget, with
        // time proportional to pixels plus a fixed cost
        let cost = |d: u32| 0.002 + 1e-6 * (640 / d) as f64 * (360 / d) as f64;
        let mut d = 20;
        for _ in 0..20 {
            d = next_divisor(d, cost(d), 0.03, 640, 360);
        }
        assert!(cost(d) <= 0.03 * 1.25 && cost(d.saturating_sub(1).max(1)) > 0.03 * 0.8, "{d}");
    }
}
