//! Camera projections and the thin lens, in closed form on both paths.

mod common;

use glam::{Vec2, Vec3};
use glint::cpu::camera::camera_sample_ray;

/// A unit sphere at the origin, white by ambient light only, on black.
fn sphere_scene(camera: &str) -> String {
    format!(
        "[camera]\n{camera}\n\n[render]\nbackground = 0\nambient_light = 1\n\n\
         [[object]]\ntype = \"sphere\"\nradius = {{RADIUS}}\nmaterial = {{ color = 1, ambient = 1, diffuse = 0 }}\n"
    )
}

#[test]
fn an_orthographic_camera_sees_a_sphere_as_a_circle_of_its_radius() {
    // From 5 units with fov 40: the image is 2 * 5 * tan(20) tall
    let source = sphere_scene("position = [0, 0, 5]\nlook_at = [0, 0, 0]\nprojection = \"orthographic\"\nfov = 40")
        .replace("{RADIUS}", "1");
    let half_height = 5.0 * 20f64.to_radians().tan();
    let (w, h) = (80u32, 60u32);
    let half_width = half_height * f64::from(w) / f64::from(h);
    for (path, image) in common::render_paths(&source, w, h, 1).1 {
        let (mut inside, mut outside) = (0, 0);
        for y in 0..h {
            for x in 0..w {
                let (px, py) = (
                    (2.0 * (f64::from(x) + 0.5) / f64::from(w) - 1.0) * half_width,
                    (1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(h)) * half_height,
                );
                let r = (px * px + py * py).sqrt();
                if (r - 1.0).abs() < 1e-3 {
                    continue;
                }
                let value = image.pixels[(y * w + x) as usize][0];
                assert_eq!(value, if r < 1.0 { 1.0 } else { 0.0 }, "{path} ({x}, {y}) at radius {r}");
                if r < 1.0 {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
        }
        assert!(inside > 500 && outside > 500, "{path}: {inside} in, {outside} out");
    }
}

/// The frame of `camera` at `width x height`.
fn frame_of(camera: &str, width: u32, height: u32) -> glint::shared::FrameRecord {
    let scene = common::parse(&format!("[camera]\n{camera}\n"));
    common::build(&scene, width, height, 1).1
}

#[test]
fn the_equirectangular_camera_covers_the_sphere_of_directions_level() {
    // Looking down at 30 degrees: the panorama is level anyway, its centre
    // the view's heading (-z), its edges behind, its top the pole (+y)
    let frame = frame_of("position = [0, 1, 0]\nlook_at = [0, 0, -1.732]\nprojection = \"equirectangular\"", 360, 180);
    let dir = |x: f32, y: f32| camera_sample_ray(&frame, x, y, Vec2::ZERO).direction;
    let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-5;
    assert!(close(dir(180.0, 90.0), Vec3::NEG_Z), "{}", dir(180.0, 90.0));
    assert!(close(dir(270.0, 90.0), Vec3::X), "right: {}", dir(270.0, 90.0));
    assert!(close(dir(90.0, 90.0), Vec3::NEG_X), "left: {}", dir(90.0, 90.0));
    assert!(close(dir(0.0, 90.0), Vec3::Z) && close(dir(360.0, 90.0), Vec3::Z), "behind");
    assert!(close(dir(123.0, 0.0), Vec3::Y), "the top row is the pole: {}", dir(123.0, 0.0));
    // 45 degrees up, straight ahead
    let up45 = Vec3::new(0.0, 1.0, -1.0).normalize();
    assert!(close(dir(180.0, 45.0), up45), "{}", dir(180.0, 45.0));
}

#[test]
fn the_fisheye_maps_angle_to_radius_and_shows_nothing_beyond_its_circle() {
    let camera = "position = [0, 0, 0]\nlook_at = [0, 0, -1]\nprojection = \"fisheye\"\nfisheye_angle = 180";
    let frame = frame_of(camera, 200, 100);
    let dir = |x: f32, y: f32| camera_sample_ray(&frame, x, y, Vec2::ZERO).direction;
    // The circle spans the 100 rows: at its top edge the ray is 90 degrees
    // off the view, straight up; halfway out, 45 degrees
    assert!((dir(100.0, 0.0) - Vec3::Y).length() < 1e-5, "{}", dir(100.0, 0.0));
    let half = dir(125.0, 50.0);
    assert!((half.angle_between(Vec3::NEG_Z) - std::f32::consts::FRAC_PI_4).abs() < 1e-5, "{half}");
    assert!(half.x > 0.0, "to the right: {half}");
    assert_eq!(dir(10.0, 50.0), Vec3::ZERO, "beyond the circle");
    // In a render those pixels are black, inside a white sky is seen
    let source =
        "[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\nprojection = \"fisheye\"\n\n[render]\nbackground = 1\n";
    for (path, image) in common::render_paths(source, 40, 20, 1).1 {
        assert_eq!(image.pixels[(10 * 40 + 2) as usize][0], 0.0, "{path}: beyond the circle");
        assert_eq!(image.pixels[(10 * 40 + 20) as usize][0], 1.0, "{path}: inside");
    }
}

#[test]
fn a_thin_lens_focuses_a_point_at_the_focal_distance_to_one_pixel() {
    // A sphere smaller than a pixel on the axis, 5 units away, 63 x 63 at
    // fov 20 (a pixel is 0.028 across there), 64 samples through a lens 0.5
    // across: in focus at 5 it stays in the centre pixel, focused at 2.5 it
    // spreads over a disk of pixels
    let camera = |focal: f64| {
        format!("position = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 20\naperture = 0.5\nfocal_distance = {focal}")
    };
    for (focal, sharp) in [(5.0, true), (2.5, false)] {
        let source = sphere_scene(&camera(focal)).replace("{RADIUS}", "0.01");
        for (path, image) in common::render_paths(&source, 63, 63, 64).1 {
            let lit: Vec<(u32, u32)> =
                (0..63 * 63).filter(|&i| image.pixels[i as usize][0] > 0.0).map(|i| (i % 63, i / 63)).collect();
            if sharp {
                assert_eq!(lit, vec![(31, 31)], "{path}: in focus, the point is one pixel");
                assert!(image.pixels[31 * 63 + 31][0] > 0.1, "{path}: and that pixel sees it");
            } else {
                // The circle of confusion: the lens rays that reach the point
                // cross the plane in focus within 0.125 of the axis, 9 pixels
                // from the centre (the samples that find the tiny sphere are few)
                let reach = |&(x, y): &(u32, u32)| (x as f64 - 31.0).hypot(y as f64 - 31.0);
                let far = lit.iter().map(reach).fold(0.0, f64::max);
                assert!(lit.len() > 9 && far >= 4.0, "{path}: out of focus over {} pixels, to {far}", lit.len());
                assert!(far <= 10.0, "{path}: beyond the circle of confusion, to {far}");
            }
        }
    }
}
