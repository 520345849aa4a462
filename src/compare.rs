//! Image comparison: the metrics `glint compare` reports and the tolerances
//! the tests hold the GPU path to.

use crate::image::Image;

/// Largest mean absolute difference accepted, in 8-bit sRGB units / 255.
pub const MAX_MEAN_ABS_DIFF: f64 = 0.5 / 255.0;
/// Channel difference above which a pixel counts as "differing".
pub const PIXEL_THRESHOLD: f64 = 4.0 / 255.0;
/// Largest fraction of differing pixels accepted.
pub const MAX_FRAC_OVER: f64 = 0.001;

/// How far apart two images are, measured on their sRGB 8-bit encoding
/// (the values a PNG stores), in units of full scale (1.0 = 255).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diff {
    /// Mean absolute difference over all RGB channels.
    pub mean_abs_diff: f64,
    /// Largest absolute channel difference.
    pub max_abs_diff: f64,
    /// Fraction of pixels with any channel differing by more than 4/255.
    pub frac_over_4: f64,
    /// Peak signal-to-noise ratio in dB (infinite for identical images).
    pub psnr_db: f64,
}

impl Diff {
    /// Whether the difference is within the tolerances the tests use.
    pub fn within_tolerance(&self) -> bool {
        self.mean_abs_diff <= MAX_MEAN_ABS_DIFF && self.frac_over_4 <= MAX_FRAC_OVER
    }
}

/// Compares two images of the same size.
pub fn compare(a: &Image, b: &Image) -> Diff {
    assert_eq!((a.width, a.height), (b.width, b.height), "images differ in size");
    compare_srgb8(&a.to_srgb8(), &b.to_srgb8())
}

/// Compares two RGBA8 buffers of the same length (alpha ignored).
pub fn compare_srgb8(a: &[u8], b: &[u8]) -> Diff {
    assert_eq!(a.len(), b.len());
    let pixels = a.len() / 4;
    let (mut sum, mut sum_sq, mut max, mut over) = (0u64, 0u64, 0u8, 0usize);
    for (pa, pb) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        let mut pixel_over = false;
        for c in 0..3 {
            let d = pa[c].abs_diff(pb[c]);
            sum += d as u64;
            sum_sq += (d as u64) * (d as u64);
            max = max.max(d);
            pixel_over |= d > 4;
        }
        over += pixel_over as usize;
    }
    let channels = (pixels * 3).max(1) as f64;
    let mse = sum_sq as f64 / channels / (255.0 * 255.0);
    Diff {
        mean_abs_diff: sum as f64 / channels / 255.0,
        max_abs_diff: max as f64 / 255.0,
        frac_over_4: over as f64 / pixels.max(1) as f64,
        psnr_db: if mse == 0.0 { f64::INFINITY } else { -10.0 * mse.log10() },
    }
}

/// A difference image: each channel's absolute difference, scaled by
/// `gain` so small errors are visible, as RGBA8.
pub fn diff_image(a: &[u8], b: &[u8], gain: u32) -> Vec<u8> {
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .flat_map(|(pa, pb)| {
            let d = |c: usize| (pa[c].abs_diff(pb[c]) as u32 * gain).min(255) as u8;
            [d(0), d(1), d(2), 255]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metrics_on_known_buffers() {
        let a = [10u8, 10, 10, 255, 100, 100, 100, 255];
        let b = [10u8, 10, 10, 255, 100, 110, 100, 255];
        let d = compare_srgb8(&a, &b);
        assert!((d.mean_abs_diff - 10.0 / 6.0 / 255.0).abs() < 1e-12);
        assert!((d.max_abs_diff - 10.0 / 255.0).abs() < 1e-12);
        assert_eq!(d.frac_over_4, 0.5);
        let mse = 100.0 / 6.0 / (255.0f64 * 255.0);
        assert!((d.psnr_db + 10.0 * mse.log10()).abs() < 1e-9);
        assert!(!d.within_tolerance());
        let same = compare_srgb8(&a, &a);
        assert!(same.psnr_db.is_infinite() && same.within_tolerance());
    }
}
