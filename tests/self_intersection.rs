//! Secondary and shadow rays must not hit the surface they start on: no
//! shadow acne, no speckles, at grazing angles and at small and large scene
//! scales alike. Each scene here has a closed-form image, so a ray that
//! re-hits its own surface shows up as a wrong pixel. Both paths are checked.

mod common;

use glam::DVec3;
use glint::image::Image;
use glint::scene::Scene;
use glint::testing::{pinhole_ray, unit_sphere};

/// Scene scales and offsets: tiny, unit and huge scenes, each also moved
/// far from the world origin relative to its size.
const PLACEMENTS: &[(f64, [f64; 3])] = &[
    (1e-3, [0.0, 0.0, 0.0]),
    (1e-3, [40.0, -25.0, 10.0]),
    (1.0, [0.0, 0.0, 0.0]),
    (1.0, [40.0, -25.0, 10.0]),
    (1e3, [0.0, 0.0, 0.0]),
    (1e3, [40.0, -25.0, 10.0]),
];

const SIZE: u32 = 96;

fn v(p: [f64; 3]) -> String {
    format!("[{}, {}, {}]", p[0], p[1], p[2])
}

/// Renders on the CPU and, when there is one, the GPU.
fn render_both(source: &str) -> Vec<(&'static str, Image)> {
    let scene: Scene = common::parse(source);
    let (data, frame) = common::build(&scene, SIZE, SIZE, 1);
    let mut out = vec![("cpu", common::render_cpu(&data, &frame))];
    if let Some(gpu) = common::gpu() {
        out.push(("gpu", common::render_gpu(gpu, &data, &frame)));
    }
    out
}

/// A sphere of radius `s` at `c`, seen from `c + (0, 0, 4s)`.
struct SphereView {
    centre: DVec3,
    radius: f64,
    eye: DVec3,
}

impl SphereView {
    fn new(scale: f64, offset: [f64; 3]) -> Self {
        let centre = DVec3::from(offset) * scale;
        Self { centre, radius: scale, eye: centre + DVec3::new(0.0, 0.0, 4.0 * scale) }
    }

    fn header(&self) -> String {
        format!(
            "[camera]\nposition = {}\nlook_at = {}\nfov = 35\n[render]\nbackground = [0.2, 0.4, 0.6]\nambient_light = 0\n",
            v(self.eye.to_array()),
            v(self.centre.to_array())
        )
    }

    /// The f64 unit normal where pixel (x, y) sees the sphere, or `None` for
    /// a miss and for rays within a hair of the silhouette.
    fn normal(&self, x: u32, y: u32) -> Option<Option<DVec3>> {
        let (o, d) = pinhole_ray(self.eye, self.centre, 35.0, SIZE, x, y);
        let oc = (o - self.centre) / self.radius;
        let (disc, t) = unit_sphere(oc, d);
        if disc.abs() < 2e-3 {
            return None;
        }
        Some(t.map(|t| oc + t * d))
    }
}

#[test]
fn lit_sphere_has_no_shadow_acne_even_at_grazing_light() {
    // Lights nearly perpendicular to the view put a long terminator across
    // the visible disc, where N.L is tiny and acne would appear first
    for &(scale, offset) in PLACEMENTS {
        for light in [[1.0, 0.0, -0.05], [-0.3, -1.0, 0.02], [0.6, 0.6, -0.5]] {
            let view = SphereView::new(scale, offset);
            let dir = DVec3::from(light).normalize();
            let src = format!(
                "{}[[light]]\ndirection = {}\nintensity = 1\n[[object]]\ntype = \"sphere\"\ncenter = {}\nradius = {}\nmaterial = {{ color = 1, ambient = 0, diffuse = 1 }}\n",
                view.header(),
                v(dir.to_array()),
                v(view.centre.to_array()),
                view.radius
            );
            for (path, image) in render_both(&src) {
                let mut lit = 0;
                for y in 0..SIZE {
                    for x in 0..SIZE {
                        let Some(Some(n)) = view.normal(x, y) else {
                            continue;
                        };
                        let expected = n.dot(-dir).max(0.0);
                        let got = image.pixels[(y * SIZE + x) as usize][0] as f64;
                        assert!(
                            (got - expected).abs() < 2e-3,
                            "{path}, scale {scale}, offset {offset:?}, light {light:?}: pixel ({x}, {y}) is {got}, closed form {expected}"
                        );
                        lit += (expected > 0.0) as u32;
                    }
                }
                assert!(lit > 500, "too few lit pixels ({lit})");
            }
        }
    }
}

#[test]
fn mirror_and_glass_spheres_alone_show_only_the_background() {
    // A lone perfect mirror, or a lone clear glass ball, reflects or passes
    // every ray straight to the background; a ray that re-hit its own
    // surface would darken or change the pixel
    for &(scale, offset) in PLACEMENTS {
        for material in [
            "{ color = 1, ambient = 0, diffuse = 0, reflection = 1 }",
            "{ color = 1, ambient = 0, diffuse = 0, transparency = 1, ior = 1.5 }",
        ] {
            let view = SphereView::new(scale, offset);
            let src = format!(
                "{}[[object]]\ntype = \"sphere\"\ncenter = {}\nradius = {}\nmaterial = {material}\n",
                view.header().replace("[render]\n", "[render]\nmax_depth = 16\n"),
                v(view.centre.to_array()),
                view.radius
            );
            for (path, image) in render_both(&src) {
                let mut covered = 0;
                for y in 0..SIZE {
                    for x in 0..SIZE {
                        let Some(hit) = view.normal(x, y) else {
                            continue;
                        };
                        let got = image.pixels[(y * SIZE + x) as usize];
                        let bg = [0.2f32, 0.4, 0.6];
                        for c in 0..3 {
                            assert!(
                                (got[c] - bg[c]).abs() < 1e-5,
                                "{path}, scale {scale}, offset {offset:?}, {material}: pixel ({x}, {y}) is {got:?}"
                            );
                        }
                        covered += hit.is_some() as u32;
                    }
                }
                assert!(covered > 1000, "the sphere covers {covered} pixels");
            }
        }
    }
}

#[test]
fn floor_seen_and_lit_at_grazing_angles_is_uniform() {
    // A camera just above a plane looking at the horizon, a light 2 degrees
    // above it: every floor pixel has radiance sin(2 degrees)
    for &(scale, offset) in PLACEMENTS {
        let o = DVec3::from(offset) * scale;
        let eye = o + DVec3::new(0.0, 0.05 * scale, 0.0);
        let look = o + DVec3::new(0.3 * scale, -0.02 * scale, -10.0 * scale);
        let elevation = 2f64.to_radians();
        let dir = DVec3::new(elevation.cos() * 0.6, -elevation.sin(), -elevation.cos() * 0.8);
        let src = format!(
            "[camera]\nposition = {}\nlook_at = {}\nfov = 35\n[render]\nbackground = 1\nambient_light = 0\n\
             [[light]]\ndirection = {}\n[[object]]\ntype = \"plane\"\nmaterial = {{ color = 1, ambient = 0, diffuse = 1 }}\n\
             transform = [{{ translate = {} }}]\n",
            v(eye.to_array()),
            v(look.to_array()),
            v(dir.to_array()),
            v(o.to_array())
        );
        let expected = elevation.sin();
        for (path, image) in render_both(&src) {
            let mut floor = 0;
            for (i, p) in image.pixels.iter().enumerate() {
                if p[0] == 1.0 {
                    continue; // background above the horizon
                }
                assert!(
                    (p[0] as f64 - expected).abs() < 1e-4,
                    "{path}, scale {scale}, offset {offset:?}: floor pixel {i} is {}, expected {expected}",
                    p[0]
                );
                floor += 1;
            }
            assert!(floor > (SIZE * SIZE / 3) as usize, "floor covers {floor} pixels");
        }
    }
}
