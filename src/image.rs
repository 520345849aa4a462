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

/// One band of whole rows of a frame, as a renderer hands it on when it is
/// done (see `gpu::renderer::GpuRenderer::render_bands` and
/// `cpu::render_bands`).
#[derive(Debug)]
pub struct Band<'a> {
    /// The band's first row.
    pub y0: u32,
    /// Its pixels, row-major, linear radiance (alpha 1).
    pub pixels: &'a mut [[f32; 4]],
    /// The pixels (indices into `pixels`, in order) whose GPU trace a
    /// driver limit cut short (see `render::render_gpu_checked`).
    pub cut: &'a [u32],
    /// The rays traced so far in the frame, of every kind.
    pub rays: u64,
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
    /// after `exposure` only, linear. See [`ImageWriter`], which writes it.
    pub fn save(&self, path: &Path, exposure: f32, tone: ToneMap) -> Result<(), Error> {
        let mut writer = ImageWriter::create(path, self.width, self.height, exposure, tone)?;
        writer.write_rows(&self.pixels)?;
        writer.finish()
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

/// An image file written a band of rows at a time, so that an image of any
/// size is written in the memory of one band: a PNG (8-bit sRGB RGBA, after
/// the exposure and tone map), an OpenEXR file (uncompressed scanlines of
/// RGBA 32-bit float, linear, after the exposure) or a Radiance HDR file
/// (RGBE scanlines, linear, after the exposure), by the extension of the
/// path. It goes to a temporary file beside the path (hidden, named by the
/// process), renamed over the path by [`ImageWriter::finish`] once every
/// row is in; dropped before that (an error, an interrupt), it removes the
/// temporary file and leaves the path untouched.
pub struct ImageWriter {
    path: std::path::PathBuf,
    tmp: std::path::PathBuf,
    width: u32,
    height: u32,
    /// Rows written so far.
    rows: u32,
    /// The exposure, stops.
    exposure: f32,
    /// `2^exposure`, as [`Image::exposed`] scales by.
    scale: f32,
    tone: ToneMap,
    encoder: Option<Encoder>,
    /// One row in the encoder's bytes.
    row: Vec<u8>,
}

/// The encoders of [`ImageWriter`].
enum Encoder {
    Png(Box<png::StreamWriter<'static, std::io::BufWriter<std::fs::File>>>),
    Exr(std::io::BufWriter<std::fs::File>),
    Hdr(std::io::BufWriter<std::fs::File>),
}

impl ImageWriter {
    /// Creates the temporary file of an image of `width x height` to be
    /// written to `path` and writes its header.
    pub fn create(path: &Path, width: u32, height: u32, exposure: f32, tone: ToneMap) -> Result<Self, Error> {
        let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        let tmp = temporary_path(path)?;
        let cannot = |e: std::io::Error| Error::io(format!("cannot write {}: {e}", path.display()), e);
        let file = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(&tmp).map_err(cannot)?);
        let mut writer = ImageWriter {
            path: path.to_path_buf(),
            tmp,
            width,
            height,
            rows: 0,
            exposure,
            scale: exposure.exp2(),
            tone,
            encoder: None,
            row: Vec::new(),
        };
        let encoder = match extension.as_deref() {
            Some("exr") => {
                let mut file = file;
                write_exr_header(&mut file, width, height).map_err(cannot)?;
                Encoder::Exr(file)
            }
            Some("hdr") => {
                let mut file = file;
                use std::io::Write;
                write!(file, "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {height} +X {width}\n").map_err(cannot)?;
                Encoder::Hdr(file)
            }
            _ => {
                let mut encoder = png::Encoder::new(file, width, height);
                encoder.set_color(png::ColorType::Rgba);
                encoder.set_depth(png::BitDepth::Eight);
                let png_error = |e: png::EncodingError| Error::io(format!("cannot write {}: {e}", path.display()), e);
                let stream = encoder.write_header().and_then(|w| w.into_stream_writer()).map_err(png_error)?;
                Encoder::Png(Box::new(stream))
            }
        };
        writer.encoder = Some(encoder);
        Ok(writer)
    }

    /// Appends whole rows (`pixels.len()` a multiple of the width), in order
    /// from the top.
    pub fn write_rows(&mut self, pixels: &[[f32; 4]]) -> Result<(), Error> {
        use std::io::Write;
        let width = self.width as usize;
        assert!(width > 0 && pixels.len() % width == 0, "whole rows");
        let count = u32::try_from(pixels.len() / width).unwrap_or(u32::MAX);
        assert!(self.rows.saturating_add(count) <= self.height, "more rows than the image has");
        let cannot = |e: std::io::Error| Error::io(format!("cannot write {}: {e}", self.path.display()), e);
        let (exposure, scale, tone) = (self.exposure, self.scale, self.tone);
        for (k, line) in pixels.chunks_exact(width).enumerate() {
            let y = self.rows + u32::try_from(k).unwrap_or(u32::MAX);
            self.row.clear();
            let Some(encoder) = self.encoder.as_mut() else { return Ok(()) };
            match encoder {
                Encoder::Png(stream) => {
                    let one = Image { width: self.width, height: 1, pixels: line.to_vec() };
                    self.row.extend(one.exposed(exposure).tone_mapped(tone).to_srgb8());
                    stream.write_all(&self.row).map_err(cannot)?;
                }
                Encoder::Exr(file) => {
                    // One scanline block: its y, its size, then the channels A, B, G, R in name order
                    let y = i32::try_from(y).unwrap_or(i32::MAX);
                    self.row.extend_from_slice(&y.to_le_bytes());
                    let size = i32::try_from(width * 16).unwrap_or(i32::MAX);
                    self.row.extend_from_slice(&size.to_le_bytes());
                    for c in [3, 2, 1, 0] {
                        for p in line {
                            let v = if c == 3 { p[3] } else { p[c] * scale };
                            self.row.extend_from_slice(&v.to_le_bytes());
                        }
                    }
                    file.write_all(&self.row).map_err(cannot)?;
                }
                Encoder::Hdr(file) => {
                    encode_rgbe_row(line, scale, &mut self.row);
                    file.write_all(&self.row).map_err(cannot)?;
                }
            }
        }
        self.rows += count;
        Ok(())
    }

    /// Flushes the file and renames it over the path; every row must be in.
    pub fn finish(mut self) -> Result<(), Error> {
        use std::io::Write;
        if self.rows != self.height {
            return Err(Error::usage(format!(
                "{}: {} of {} rows were rendered; nothing written",
                self.path.display(),
                self.rows,
                self.height
            )));
        }
        let cannot = |e: std::io::Error| Error::io(format!("cannot write {}: {e}", self.path.display()), e);
        let file = match self.encoder.take() {
            Some(Encoder::Png(stream)) => {
                stream.finish().map_err(|e| Error::io(format!("cannot write {}: {e}", self.path.display()), e))?;
                None
            }
            Some(Encoder::Exr(file) | Encoder::Hdr(file)) => Some(file),
            None => None,
        };
        if let Some(mut file) = file {
            file.flush().map_err(cannot)?;
        }
        std::fs::rename(&self.tmp, &self.path).map_err(cannot)?;
        self.rows = u32::MAX; // renamed: nothing to remove on drop
        Ok(())
    }
}

impl Drop for ImageWriter {
    fn drop(&mut self) {
        if self.rows != u32::MAX {
            drop(self.encoder.take());
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// The header and scanline offset table of an uncompressed OpenEXR file of
/// RGBA 32-bit float channels, one scanline per block.
fn write_exr_header(out: &mut impl std::io::Write, width: u32, height: u32) -> std::io::Result<()> {
    let mut h = Vec::new();
    h.extend_from_slice(&[0x76, 0x2f, 0x31, 0x01]); // magic
    h.extend_from_slice(&2u32.to_le_bytes()); // version 2, single-part scanlines
    let attribute = |h: &mut Vec<u8>, name: &str, ty: &str, value: &[u8]| {
        h.extend_from_slice(name.as_bytes());
        h.push(0);
        h.extend_from_slice(ty.as_bytes());
        h.push(0);
        h.extend_from_slice(&u32::try_from(value.len()).unwrap_or(0).to_le_bytes());
        h.extend_from_slice(value);
    };
    let mut channels = Vec::new();
    for name in ["A", "B", "G", "R"] {
        channels.extend_from_slice(name.as_bytes());
        channels.push(0);
        channels.extend_from_slice(&2i32.to_le_bytes()); // FLOAT
        channels.extend_from_slice(&[0, 0, 0, 0]); // pLinear, reserved
        channels.extend_from_slice(&1i32.to_le_bytes()); // x sampling
        channels.extend_from_slice(&1i32.to_le_bytes()); // y sampling
    }
    channels.push(0);
    attribute(&mut h, "channels", "chlist", &channels);
    attribute(&mut h, "compression", "compression", &[0]);
    let (w, ht) = (i32::try_from(width).unwrap_or(i32::MAX), i32::try_from(height).unwrap_or(i32::MAX));
    let window: Vec<u8> = [0, 0, w - 1, ht - 1].iter().flat_map(|v: &i32| v.to_le_bytes()).collect();
    attribute(&mut h, "dataWindow", "box2i", &window);
    attribute(&mut h, "displayWindow", "box2i", &window);
    attribute(&mut h, "lineOrder", "lineOrder", &[0]);
    attribute(&mut h, "pixelAspectRatio", "float", &1f32.to_le_bytes());
    attribute(&mut h, "screenWindowCenter", "v2f", &[0; 8]);
    attribute(&mut h, "screenWindowWidth", "float", &1f32.to_le_bytes());
    h.push(0);
    // The offset table: every block is the same size
    let block = 8 + u64::from(width) * 16;
    let first = h.len() as u64 + 8 * u64::from(height);
    out.write_all(&h)?;
    for y in 0..u64::from(height) {
        out.write_all(&(first + y * block).to_le_bytes())?;
    }
    Ok(())
}

/// Appends the Radiance RGBE encoding of one row of `line` scaled by
/// `scale` to `out`: run-length scanlines of literal runs (the form every
/// reader takes for widths 8 to 32767), flat pixels otherwise.
fn encode_rgbe_row(line: &[[f32; 4]], scale: f32, out: &mut Vec<u8>) {
    let rgbe = |p: &[f32; 4]| -> [u8; 4] {
        let [r, g, b] = [p[0] * scale, p[1] * scale, p[2] * scale].map(|c| if c > 0.0 { c } else { 0.0 });
        let v = r.max(g).max(b);
        if v.is_nan() || v < 1e-32 || !v.is_finite() {
            return [0; 4];
        }
        // v = m 2^e with m in [0.5, 1): the biased exponent field is below 255 for a finite v
        let e = i32::try_from((v.to_bits() >> 23) & 0xff).unwrap_or(0) - 126;
        let k = 256.0 * (-e as f32).exp2();
        #[expect(clippy::cast_possible_truncation, reason = "each product is below 256")]
        let byte = |c: f32| (c * k) as u8;
        #[expect(clippy::cast_possible_truncation, reason = "e + 128 is in 1..=255 for these values")]
        let exponent = (e + 128) as u8;
        [byte(r), byte(g), byte(b), exponent]
    };
    let width = line.len();
    if !(8..=0x7fff).contains(&width) {
        out.extend(line.iter().flat_map(rgbe));
        return;
    }
    let pixels: Vec<[u8; 4]> = line.iter().map(rgbe).collect();
    #[expect(clippy::cast_possible_truncation, reason = "the width is below 2^15")]
    out.extend_from_slice(&[2, 2, (width >> 8) as u8, (width & 0xff) as u8]);
    for c in 0..4 {
        for chunk in pixels.chunks(128) {
            #[expect(clippy::cast_possible_truncation, reason = "a chunk holds at most 128")]
            out.push(chunk.len() as u8);
            out.extend(chunk.iter().map(|p| p[c]));
        }
    }
}

/// Writes RGBA8 bytes as a PNG, atomically (see [`Image::save_png`]).
pub fn save_rgba8_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), Error> {
    write_atomically(path, |tmp| {
        image::save_buffer_with_format(tmp, rgba, width, height, image::ColorType::Rgba8, image::ImageFormat::Png)
    })
}

/// The temporary file beside `path` that an atomic write goes to: hidden,
/// named by the process.
fn temporary_path(path: &Path) -> Result<std::path::PathBuf, Error> {
    let file_name = path.file_name().ok_or_else(|| Error::usage(format!("{}: not a file name", path.display())))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    Ok(path.with_file_name(tmp_name))
}

/// Runs `write` on a temporary file beside `path` (hidden, named by the
/// process), then renames it over `path`; on any failure the temporary
/// file is removed and `path` is untouched.
fn write_atomically<E: std::error::Error + Send + Sync + 'static>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), Error> {
    let tmp = temporary_path(path)?;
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

    /// A test image: a gradient with values above 1 and a black corner.
    fn gradient(width: u32, height: u32) -> Image {
        let pixels = (0..width * height)
            .map(|i| {
                let (x, y) = ((i % width) as f32, (i / width) as f32);
                [x / width as f32 * 3.0, y / height as f32, 0.25, 1.0]
            })
            .collect();
        Image { width, height, pixels }
    }

    #[test]
    fn bands_written_decode_to_the_image_in_every_format() {
        let dir = crate::testing::Scratch::new("image-writer");
        let image = gradient(37, 23);
        for name in ["a.png", "a.exr", "a.hdr"] {
            let path = dir.join(name);
            let mut writer = ImageWriter::create(&path, 37, 23, 0.5, ToneMap::Reinhard).unwrap();
            // Bands of 5 rows, the last shorter
            for band in image.pixels.chunks(37 * 5) {
                writer.write_rows(band).unwrap();
            }
            writer.finish().unwrap();
            let decoded = ::image::open(&path).unwrap();
            let exposed = image.exposed(0.5);
            match name {
                "a.png" => assert_eq!(decoded.to_rgba8().into_raw(), exposed.tone_mapped(ToneMap::Reinhard).to_srgb8()),
                "a.exr" => {
                    let floats: Vec<f32> = exposed.pixels.iter().flatten().copied().collect();
                    assert_eq!(decoded.to_rgba32f().into_raw(), floats);
                }
                _ => {
                    // RGBE keeps 8 bits of mantissa for the largest channel
                    for (d, p) in decoded.to_rgb32f().pixels().zip(&exposed.pixels) {
                        let top = p[0].max(p[1]).max(p[2]);
                        for k in 0..3 {
                            assert!((d[k] - p[k]).abs() <= top / 128.0, "{d:?} against {p:?}");
                        }
                    }
                }
            }
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3, "no temporary file is left");
    }

    #[test]
    fn an_unfinished_image_leaves_no_file() {
        let dir = crate::testing::Scratch::new("image-writer-unfinished");
        let image = gradient(8, 6);
        // Dropped half way (an error, an interrupt)
        let mut writer = ImageWriter::create(&dir.join("a.png"), 8, 6, 0.0, ToneMap::Clamp).unwrap();
        writer.write_rows(&image.pixels[..24]).unwrap();
        drop(writer);
        // Finished without its last rows
        let mut writer = ImageWriter::create(&dir.join("b.exr"), 8, 6, 0.0, ToneMap::Clamp).unwrap();
        writer.write_rows(&image.pixels[..40]).unwrap();
        let e = writer.finish().unwrap_err().to_string();
        assert!(e.contains("5 of 6 rows"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn srgb_encoding_matches_the_standard() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        assert!((linear_to_srgb(0.5) - 0.735_356_6).abs() < 1e-5);
        assert!((linear_to_srgb(0.002) - 0.025_84).abs() < 1e-6);
        assert_eq!(linear_to_srgb(7.0), linear_to_srgb(1.0));
    }
}
