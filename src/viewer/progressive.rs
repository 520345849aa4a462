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

use crate::sampling::strata;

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

/// The side divisor of the preview drawn while the camera moves: the
/// smallest `d` such that a `width / d` by `height / d` image of one sample
/// fits `budget_secs`, given `secs_per_pixel` measured at full size.
pub fn preview_divisor(width: u32, height: u32, secs_per_pixel: Option<f64>, budget_secs: f64) -> u32 {
    let Some(p) = secs_per_pixel else { return 4 };
    let pixels = width as f64 * height as f64;
    let affordable = (budget_secs / p.max(1e-12)).max(1.0);
    let d = (pixels / affordable).sqrt().ceil().max(1.0) as u32;
    d.min(width.max(height)).max(1)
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
    fn the_preview_shrinks_to_fit_the_budget() {
        // 1 us per pixel, 30 ms: 30000 pixels of 230400
        let d = preview_divisor(640, 360, Some(1e-6), 0.03);
        assert_eq!(d, 3);
        assert!((640 / d) * (360 / d) <= 30000);
        assert_eq!(preview_divisor(640, 360, Some(1e-9), 0.03), 1);
        assert!(preview_divisor(64, 36, Some(10.0), 0.03) <= 64);
    }
}
