//! Deterministic sample positions inside a pixel.
//!
//! Twin: `shaders/sampling.wgsl`. The jitter of sample `s` of pixel `(x, y)`
//! is a pure function of those integers, written with the same wrapping u32
//! arithmetic on both paths, so the CPU and the GPU trace exactly the same
//! camera rays.

/// The PCG hash of one 32-bit word (Jarzynski and Olano, "Hash Functions for
/// GPU Rendering", JCGT 2020): good avalanche, cheap in WGSL.
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// A uniform number in [0, 1) from a hash: its top 24 bits, which an f32
/// holds exactly, so both paths get the same value.
pub fn hash_to_unit(h: u32) -> f32 {
    (h >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The grid of strata for `spp` samples: `nx = ceil(sqrt(spp))` columns and
/// `ny = ceil(spp / nx)` rows, so every sample has a cell of its own.
pub fn strata(spp: u32) -> (u32, u32) {
    let mut nx = 1u32;
    while nx * nx < spp {
        nx += 1;
    }
    let ny = spp.div_ceil(nx);
    (nx, ny)
}

/// The position in [0, 1)^2 of sample `s` of `spp` inside pixel `(x, y)`:
/// the pixel centre when `spp == 1`, otherwise a jittered point in the
/// sample's own stratum.
pub fn sample_offset(x: u32, y: u32, s: u32, spp: u32) -> (f32, f32) {
    if spp <= 1 {
        return (0.5, 0.5);
    }
    // Hash the pixel and sample index into two independent numbers
    let seed = pcg_hash(x ^ pcg_hash(y ^ pcg_hash(s)));
    let h0 = pcg_hash(seed);
    let h1 = pcg_hash(h0);
    // Place the sample in its stratum
    let (nx, ny) = strata(spp);
    let cx = s % nx;
    let cy = s / nx;
    let u = (cx as f32 + hash_to_unit(h0)) / nx as f32;
    let v = (cy as f32 + hash_to_unit(h1)) / ny as f32;
    (u, v)
}

/// The point of the unit disk where sample `s` of pixel `(x, y)` crosses
/// the lens: its centre when `spp == 1` (a pinhole image, as the pixel's
/// centre is its one sample); otherwise uniform over the disk (radius the
/// square root of one number, angle the other), from a hash stream of its
/// own, so it does not follow the pixel jitter.
pub fn lens_sample(x: u32, y: u32, s: u32, spp: u32) -> (f32, f32) {
    if spp <= 1 {
        return (0.0, 0.0);
    }
    let seed = pcg_hash(x ^ pcg_hash(y ^ pcg_hash(s ^ LENS_STREAM)));
    let h0 = pcg_hash(seed);
    let h1 = pcg_hash(h0);
    let r = hash_to_unit(h0).sqrt();
    let angle = std::f32::consts::TAU * hash_to_unit(h1);
    (r * angle.cos(), r * angle.sin())
}

/// The salt that separates the lens samples' hashes from the pixel
/// jitter's.
pub const LENS_STREAM: u32 = 0x9e37_79b9;

/// The salt of the shading events' hashes (area lights' shadow rays).
pub const SHADING_STREAM: u32 = 0x85eb_ca6b;

/// The hash of sample `s` of pixel `(x, y)` from which each of its
/// shading events takes its own (see `cpu::trace::trace_ray`).
pub fn shading_seed(x: u32, y: u32, s: u32) -> u32 {
    pcg_hash(x ^ pcg_hash(y ^ pcg_hash(s ^ SHADING_STREAM)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_sample_is_the_pixel_centre() {
        assert_eq!(sample_offset(3, 7, 0, 1), (0.5, 0.5));
    }

    #[test]
    fn samples_are_stratified_and_inside_the_pixel() {
        for spp in [2u32, 4, 5, 9, 16, 17] {
            let (nx, ny) = strata(spp);
            assert!(nx * ny >= spp);
            let mut seen = std::collections::HashSet::new();
            for s in 0..spp {
                let (u, v) = sample_offset(11, 5, s, spp);
                assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
                #[expect(
                    clippy::cast_possible_truncation,
                    reason = "u, v in [0, 1): the cell indices are below nx, ny"
                )]
                let cell = ((u * nx as f32) as u32, (v * ny as f32) as u32);
                assert!(seen.insert(cell), "two samples in cell {cell:?} for spp {spp}");
            }
        }
    }

    #[test]
    fn hash_is_deterministic_and_spreads() {
        assert_eq!(pcg_hash(0), pcg_hash(0));
        let mean: f64 = (0..10_000u32).map(|i| hash_to_unit(pcg_hash(i)) as f64).sum::<f64>() / 1e4;
        assert!((mean - 0.5).abs() < 0.01, "mean {mean}");
    }
}
