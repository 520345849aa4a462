//! The environment: an equirectangular image seen by rays that leave the
//! scene, looked up in closed form on both paths.

mod common;

use glint::testing::Scratch;

/// A 16 x 8 Radiance HDR image whose texel `(x, y)` is
/// `(x / 4, y / 2, 1 + x y / 8)`: values above 1, all distinct.
fn texel(x: u32, y: u32) -> [f32; 3] {
    [x as f32 / 4.0, y as f32 / 2.0, 1.0 + (x * y) as f32 / 8.0]
}

fn write_environment(dir: &Scratch) -> std::path::PathBuf {
    let path = dir.join("sky.hdr");
    let pixels: Vec<image::Rgb<f32>> = (0..8).flat_map(|y| (0..16).map(move |x| image::Rgb(texel(x, y)))).collect();
    let file = std::fs::File::create(&path).unwrap();
    image::codecs::hdr::HdrEncoder::new(std::io::BufWriter::new(file)).encode(&pixels, 16, 8).unwrap();
    path
}

/// The texel as the HDR file stores it (RGBE rounds to 8 bits of mantissa).
fn stored(dir: &Scratch, x: u32, y: u32) -> [f32; 3] {
    let img = image::open(dir.join("sky.hdr")).unwrap().to_rgb32f();
    img.get_pixel(x, y).0
}

#[test]
fn an_equirectangular_camera_sees_the_environments_texels_at_their_centres() {
    let dir = Scratch::new("environment");
    write_environment(&dir);
    // Turned by 90 degrees about +y (right-handed): what was ahead (-z, column
    // 8) is now to the left (-x, column 4)
    for (rotate, shift) in [(0.0, 0), (90.0, 4)] {
        let source = format!(
            "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\nprojection = \"equirectangular\"\n\n\
             [render]\nenvironment = \"sky.hdr\"\nenvironment_intensity = 2\nenvironment_rotate = {rotate}\n"
        );
        let scene = glint::scene::Scene::parse(&dir.join("scene.toml"), &source).unwrap_or_else(|e| panic!("{e}"));
        let (data, frame) = common::build(&scene, 16, 8, 1);
        let mut images = vec![("CPU", common::render_cpu(&data, &frame))];
        if let Some(gpu) = common::gpu() {
            images.push(("GPU", common::render_gpu(gpu, &data, &frame)));
        }
        for (path, image) in &images {
            for y in 0..8 {
                for x in 0..16 {
                    let expected = stored(&dir, (x + shift) % 16, y).map(|c| 2.0 * c);
                    let px = image.pixels[(y * 16 + x) as usize];
                    for c in 0..3 {
                        assert!(
                            (px[c] - expected[c]).abs() < 1e-3 * expected[c].max(1.0),
                            "{path} rotate {rotate} ({x}, {y}): {px:?} vs {expected:?}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn the_environment_can_light_the_ambient_term_with_its_mean() {
    let dir = Scratch::new("environment-ambient");
    write_environment(&dir);
    let source = "[camera]\n\n[render]\nenvironment = \"sky.hdr\"\nenvironment_ambient = true\n";
    let scene = glint::scene::Scene::parse(&dir.join("scene.toml"), source).unwrap();
    // The mean over the sphere: rows weighted by the cosine of their latitude
    let (mut sum, mut weight) = ([0f64; 3], 0f64);
    for y in 0..8 {
        let w = (std::f64::consts::PI * (0.5 - (f64::from(y) + 0.5) / 8.0)).cos();
        for x in 0..16 {
            let t = stored(&dir, x, y);
            for (s, c) in sum.iter_mut().zip(t) {
                *s += w * f64::from(c);
            }
            weight += w;
        }
    }
    for (c, s) in sum.iter().enumerate() {
        let mean = s / weight;
        assert!((f64::from(scene.render.ambient_light[c]) - mean).abs() < 1e-5, "channel {c}");
    }
    // Errors name the key
    for (bad, needle) in [
        ("[camera]\n\n[render]\nenvironment = \"none.hdr\"\n", "cannot read environment"),
        ("[camera]\n\n[render]\nenvironment_rotate = 30\n", "render.environment_rotate needs render.environment"),
    ] {
        let e = glint::scene::Scene::parse(&dir.join("scene.toml"), bad).unwrap_err().to_string();
        assert!(e.contains("scene.toml:4:") && e.contains(needle), "{e}");
    }
}
