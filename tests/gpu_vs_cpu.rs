//! The GPU path against the CPU reference path on every shipped scene, and
//! against closed forms that depend on neither.

mod common;

use common::{build, gpu, parse, render_cpu, render_gpu, shipped_scenes};
use glam::DVec3;
use glint::compare::{compare, MAX_FRAC_OVER, MAX_MEAN_ABS_DIFF};
use glint::scene::Scene;
use glint::testing::{pinhole_ray, unit_sphere};

/// Renders every shipped scene at `width x height` with `spp` on both paths
/// and holds the difference to the project's tolerances.
fn check_all_scenes(width: u32, height: u32, spp: u32) {
    let Some(gpu) = gpu() else { return };
    let scenes = shipped_scenes();
    assert!(scenes.len() >= 6, "expected the shipped scenes, found {scenes:?}");
    for path in scenes {
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let (data, frame) = build(&scene, width, height, spp);
        let g = render_gpu(gpu, &data, &frame);
        let c = render_cpu(&data, &frame);
        // A comparison of two black images proves nothing
        assert!(common::distinct_colours(&c) > 50, "{}: the CPU image is nearly flat", path.display());
        let d = compare(&g, &c);
        eprintln!(
            "{} {width}x{height} spp {spp}: mean {:.4}/255, max {:.0}/255, over 4/255 {:.4}%, PSNR {:.1} dB",
            path.file_name().unwrap().to_string_lossy(),
            d.mean_abs_diff * 255.0,
            d.max_abs_diff * 255.0,
            d.frac_over_4 * 100.0,
            d.psnr_db
        );
        assert!(d.mean_abs_diff <= MAX_MEAN_ABS_DIFF, "{}: mean abs diff {}", path.display(), d.mean_abs_diff);
        assert!(d.frac_over_4 <= MAX_FRAC_OVER, "{}: {} of pixels over 4/255", path.display(), d.frac_over_4);
        if gpu.ctx.info.device_type == wgpu::DeviceType::Cpu {
            // lavapipe rounds sqrt, division and dot exactly as Rust does, so
            // hold it to a tenth of the general tolerance
            assert!(
                d.mean_abs_diff <= MAX_MEAN_ABS_DIFF / 10.0,
                "{}: lavapipe mean {}",
                path.display(),
                d.mean_abs_diff
            );
            assert!(d.frac_over_4 <= MAX_FRAC_OVER / 10.0, "{}: lavapipe over-4 {}", path.display(), d.frac_over_4);
        }
    }
}

#[test]
fn every_scene_matches_at_one_sample() {
    check_all_scenes(160, 120, 1);
}

#[test]
fn every_scene_matches_with_jittered_supersampling() {
    // Non-square spp exercises the stratum layout and the shared hash
    check_all_scenes(96, 64, 5);
}

#[test]
fn odd_sizes_and_several_tiles_are_stitched_correctly() {
    // 300x270 at 4 spp spans 2x2 tiles of 256, with partial edge tiles
    let Some(gpu) = gpu() else { return };
    let scene = Scene::load(&common::scenes_dir().join("showcase.toml")).unwrap();
    let (data, frame) = build(&scene, 300, 270, 4);
    let d = compare(&render_gpu(gpu, &data, &frame), &render_cpu(&data, &frame));
    assert!(d.within_tolerance(), "{d:?}");
}

#[test]
fn ray_counts_agree_between_paths() {
    let Some(gpu) = gpu() else { return };
    let scene = Scene::load(&common::scenes_dir().join("refraction.toml")).unwrap();
    let (data, frame) = build(&scene, 120, 90, 2);
    let g =
        common::renderer_for(gpu, &data).render(&gpu.ctx.device, &gpu.ctx.queue, &data, &frame, &|_, _| {}).unwrap();
    let (_, c) = glint::cpu::render(&data, &frame, &|_, _| {});
    assert_eq!(g.counts.primary, 120 * 90 * 2);
    assert_eq!(c.primary, g.counts.primary);
    // Paths may differ on a handful of rays where rounding flips a branch
    let close = |a: u64, b: u64| (a as f64 - b as f64).abs() <= 1e-3 * a.max(b) as f64;
    assert!(close(c.shadow, g.counts.shadow), "shadow {} vs {}", c.shadow, g.counts.shadow);
    assert!(close(c.secondary, g.counts.secondary), "secondary {} vs {}", c.secondary, g.counts.secondary);
    assert!(c.secondary > c.primary / 4, "refraction scene spawns secondary rays");
}

/// Radiance in closed form for `scenes/analytic.toml`: a unit sphere at the
/// origin, seen from (0, 0, 5) with a vertical fov of 30 degrees, lit by a
/// directional light of intensity 0.5 travelling along -z, colour 0.6,
/// kd 1, no ambient. Returns `None` within a hair of the silhouette.
fn analytic_radiance(x: u32, y: u32, size: u32) -> Option<f64> {
    let (o, d) = pinhole_ray(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, 30.0, size, x, y);
    let (disc, t) = unit_sphere(o, d);
    if disc.abs() < 1e-3 {
        return None;
    }
    let Some(t) = t else { return Some(0.0) };
    let n = o + t * d;
    Some(0.6 * 0.5 * n.z.max(0.0))
}

#[test]
fn analytic_sphere_matches_its_closed_form_on_both_paths() {
    let scene = Scene::load(&common::scenes_dir().join("analytic.toml")).unwrap();
    let size = 65;
    let (data, frame) = build(&scene, size, size, 1);
    let mut images = vec![("cpu", render_cpu(&data, &frame))];
    if let Some(gpu) = gpu() {
        images.push(("gpu", render_gpu(gpu, &data, &frame)));
    }
    for (path, image) in images {
        // The centre pixel looks straight at N = L: radiance kd * c * I = 0.3
        let centre = image.pixels[(32 * size + 32) as usize];
        assert!((centre[0] - 0.3).abs() < 1e-5, "{path}: centre {centre:?}");
        let mut checked = 0;
        for y in 0..size {
            for x in 0..size {
                let Some(expected) = analytic_radiance(x, y, size) else {
                    continue;
                };
                let got = image.pixels[(y * size + x) as usize];
                for c in &got[..3] {
                    assert!(
                        (*c as f64 - expected).abs() < 2e-5,
                        "{path}: pixel ({x}, {y}) is {c}, closed form {expected}"
                    );
                }
                checked += 1;
            }
        }
        assert!(checked > 4000, "{path}: checked {checked}");
    }
}

#[test]
fn background_only_scene_is_flat_background() {
    let scene = parse("[camera]\nposition = [0, 0, 5]\n[render]\nbackground = [0.25, 0.5, 0.75]\n");
    let (data, frame) = build(&scene, 40, 30, 1);
    let mut images = vec![render_cpu(&data, &frame)];
    if let Some(gpu) = gpu() {
        images.push(render_gpu(gpu, &data, &frame));
    }
    for image in images {
        assert!(image.pixels.iter().all(|p| p[..3] == [0.25, 0.5, 0.75]));
    }
}
