//! Rendered images: linear radiance in; out as sRGB-encoded 8-bit PNG
//! (after an exposure and a tone mapping), or as linear floating point in
//! OpenEXR (32-bit float) or Radiance HDR (RGBE), chosen by extension.
//! Every file is written atomically: to a temporary name beside it, then
//! renamed over it.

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

/// How linear radiance becomes a displayable value in `[0, 1]` for PNG.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ToneMap {
    /// Clamp each channel to `[0, 1]` (the default).
    #[default]
    Clamp,
    /// Reinhard's `x / (1 + x)` per channel: every value shows, highlights
    /// compressed.
    Reinhard,
}

/// The file formats `Image::save` writes, by extension.
pub const OUTPUT_EXTENSIONS: [&str; 3] = ["png", "exr", "hdr"];

impl Image {
    /// The image scaled by `2^exposure` (exposure in stops).
    pub fn exposed(&self, exposure: f32) -> Image {
        if exposure == 0.0 {
            return self.clone();
        }
        let k = exposure.exp2();
        let pixels = self.pixels.iter().map(|p| [p[0] * k, p[1] * k, p[2] * k, p[3]]).collect();
        Image { width: self.width, height: self.height, pixels }
    }

    /// The image tone-mapped by `tone` (values in `[0, 1]` for PNG).
    pub fn tone_mapped(&self, tone: ToneMap) -> Image {
        match tone {
            ToneMap::Clamp => self.clone(),
            ToneMap::Reinhard => {
                let map = |x: f32| if x > 0.0 { x / (1.0 + x) } else { 0.0 };
                let pixels = self.pixels.iter().map(|p| [map(p[0]), map(p[1]), map(p[2]), p[3]]).collect();
                Image { width: self.width, height: self.height, pixels }
            }
        }
    }

    /// Writes the image to `path` in the format its extension names
    /// (`OUTPUT_EXTENSIONS`), atomically: a PNG after `exposure` (stops)
    /// and `tone`, sRGB-encoded; an EXR (RGBA 32-bit float) or HDR (RGBE)
    /// after `exposure` only, linear.
    pub fn save(&self, path: &Path, exposure: f32, tone: ToneMap) -> Result<(), Error> {
        let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let exposed = self.exposed(exposure);
        match extension.as_deref() {
            Some("exr") => {
                let floats: Vec<f32> = exposed.pixels.iter().flatten().copied().collect();
                write_atomically(path, |tmp| {
                    image::save_buffer_with_format(
                        tmp,
                        bytemuck::cast_slice(&floats),
                        self.width,
                        self.height,
                        image::ColorType::Rgba32F,
                        image::ImageFormat::OpenExr,
                    )
                })
            }
            Some("hdr") => {
                let rgb: Vec<image::Rgb<f32>> = exposed.pixels.iter().map(|p| image::Rgb([p[0], p[1], p[2]])).collect();
                write_atomically(path, |tmp| {
                    let file = std::fs::File::create(tmp)?;
                    image::codecs::hdr::HdrEncoder::new(std::io::BufWriter::new(file)).encode(
                        &rgb,
                        self.width as usize,
                        self.height as usize,
                    )
                })
            }
            _ => save_rgba8_png(path, self.width, self.height, &exposed.tone_mapped(tone).to_srgb8()),
        }
    }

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
    write_atomically(path, |tmp| {
        image::save_buffer_with_format(tmp, rgba, width, height, image::ColorType::Rgba8, image::ImageFormat::Png)
    })
}

/// Runs `write` on a temporary file beside `path` (hidden, named by the
/// process), then renames it over `path`; on any failure the temporary
/// file is removed and `path` is untouched.
fn write_atomically<E: std::error::Error + Send + Sync + 'static>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), Error> {
    let file_name = path.file_name().ok_or_else(|| Error::usage(format!("{}: not a file name", path.display())))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result =
        write(&tmp).map_err(|e| Error::io(format!("cannot write {}: {e}", path.display()), e)).and_then(|_| {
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
