//! Rendered images: linear radiance in, sRGB-encoded 8-bit PNG out.

use std::path::Path;

use crate::error::Error;

/// An image of linear RGB radiance (alpha is 1), row-major from the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` linear RGBA values.
    pub pixels: Vec<[f32; 4]>,
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value, clamped to [0, 1].
pub fn linear_to_srgb(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

impl Image {
    /// The image as sRGB-encoded RGBA8, the bytes a PNG stores.
    pub fn to_srgb8(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.pixels.len() * 4);
        for p in &self.pixels {
            for &c in &p[..3] {
                // Round to the nearest of 0..=255: linear_to_srgb clamps to [0, 1]
                #[expect(
                    clippy::cast_possible_truncation,
                    reason = "the value is in [0.5, 255.5] (0 for NaN): its floor is a u8"
                )]
                let byte = (linear_to_srgb(c) * 255.0 + 0.5) as u8;
                out.push(byte);
            }
            out.push(255);
        }
        out
    }

    /// Writes the image as an sRGB PNG, atomically: to a temporary file
    /// beside `path`, then renamed over it, so no reader ever sees a
    /// half-written file.
    pub fn save_png(&self, path: &Path) -> Result<(), Error> {
        save_rgba8_png(path, self.width, self.height, &self.to_srgb8())
    }
}

/// Writes RGBA8 bytes as a PNG, atomically (see [`Image::save_png`]).
pub fn save_rgba8_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), Error> {
    let file_name = path.file_name().ok_or_else(|| Error::usage(format!("{}: not a file name", path.display())))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result =
        image::save_buffer_with_format(&tmp, rgba, width, height, image::ColorType::Rgba8, image::ImageFormat::Png)
            .map_err(|e| Error::io(format!("cannot write {}: {e}", path.display()), e))
            .and_then(|_| {
                std::fs::rename(&tmp, path).map_err(|e| Error::io(format!("cannot write {}: {e}", path.display()), e))
            });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_encoding_matches_the_standard() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        assert!((linear_to_srgb(0.5) - 0.735_356_6).abs() < 1e-5);
        assert!((linear_to_srgb(0.002) - 0.025_84).abs() < 1e-6);
        assert_eq!(linear_to_srgb(7.0), linear_to_srgb(1.0));
    }
}
