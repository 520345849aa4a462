//! lavapipe's loop limit: a scene built to exceed it (thousands of
//! unbounded planes, each ray testing every one, and sixteen lights) has
//! its floor's pixels cut short on the lavapipe of Mesa 22 (Mesa 25 has no
//! such limit); the GPU marks them, and the checked render traces them
//! again on the CPU path, so the image equals the CPU path's. Pixels that
//! stay under the limit (the sky) are not marked. On every driver, no
//! pixel the GPU got wrong goes unmarked, and a check loop that fails
//! sends its pixels to the CPU path.

mod common;

use std::time::Instant;

use glint::compare::compare_srgb8;
use glint::render::render_gpu_checked;

/// A floor and a ball under sixteen lights, with `planes` more planes out
/// of sight below the floor: every ray tests each (planes are unbounded),
/// and a floor pixel traces a primary ray and sixteen shadow rays.
fn many_planes(planes: usize) -> String {
    let mut s = String::from(
        "[camera]\nposition = [0, 2, 6]\nlook_at = [0, 0.5, 0]\nfov = 50\n\n[render]\nbackground = [0.2, 0.3, 0.5]\n\n",
    );
    for k in 0..16 {
        let a = k as f64 * std::f64::consts::TAU / 16.0;
        s += &format!("[[light]]\nposition = [{}, 6, {}]\nintensity = 0.08\n\n", 5.0 * a.cos(), 5.0 * a.sin());
    }
    s += "[[object]]\ntype = \"plane\"\nmaterial = { color = [0.8, 0.7, 0.5] }\n\n";
    s +=
        "[[object]]\ntype = \"sphere\"\ncenter = [0, 1, 0]\nmaterial = { color = [0.3, 0.5, 0.9], specular = 0.5 }\n\n";
    for k in 0..planes {
        s += &format!("[[object]]\ntype = \"plane\"\ndistance = {}\n\n", -1.0 - k as f64 * 1e-3);
    }
    s
}

/// Whether the adapter is lavapipe from a Mesa that ends an invocation's
/// loops after 65535 iterations (22.x does; 25.0 runs the same shaders to
/// the end).
fn has_loop_limit(info: &wgpu::AdapterInfo) -> bool {
    info.name.contains("llvmpipe") && info.driver_info.contains("Mesa 22.")
}

#[test]
fn pixels_past_the_loop_limit_are_marked_and_traced_again() {
    let Some(gpu) = common::gpu() else { return };
    let scene = common::parse(&many_planes(4000));
    let (data, frame) = common::build(&scene, 48, 32, 1);
    let cpu = common::render_cpu(&data, &frame);
    let renderer = common::renderer_for(gpu, &data);
    let (device, queue) = (&gpu.ctx.device, &gpu.ctx.queue);

    // Never wrong in silence: every pixel the GPU got wrong is marked
    let raw = renderer.render(device, queue, &data, &frame, &|_, _| {}).unwrap();
    let wrong: Vec<u32> = (0..u32::try_from(cpu.pixels.len()).unwrap())
        .filter(|&i| {
            let (g, c) = (raw.image.pixels[i as usize], cpu.pixels[i as usize]);
            (0..3).any(|k| (g[k] - c[k]).abs() > 4.0 / 255.0)
        })
        .collect();
    let unmarked: Vec<&u32> = wrong.iter().filter(|i| raw.cut.binary_search(i).is_err()).collect();
    assert!(unmarked.len() * 1000 <= cpu.pixels.len(), "{} wrong pixels were not marked", unmarked.len());

    let t = Instant::now();
    let checked = render_gpu_checked(&renderer, device, queue, &data, &frame, &|_, _| {}).unwrap();
    let secs = t.elapsed().as_secs_f64();
    let cut = &checked.gpu.cut;
    println!(
        "{} ({}): {} of {} pixels cut short ({} of them wrong before) and traced again on the CPU path in {:.3} s \
         (render {:.3} s)",
        gpu.ctx.info.name,
        gpu.ctx.info.driver_info,
        cut.len(),
        cpu.pixels.len(),
        wrong.len() - unmarked.len(),
        checked.retrace_secs,
        secs
    );
    if has_loop_limit(&gpu.ctx.info) {
        // The floor's pixels (17 rays of 4002 planes each) pass the limit; the sky's (one ray) do not
        assert!(cut.len() > cpu.pixels.len() / 4, "only {} pixels were marked", cut.len());
        assert!(cut.len() < cpu.pixels.len(), "every pixel was marked, the sky's too");
        assert!(!wrong.is_empty(), "no marked pixel was wrong: the scene does not need the check");
    }
    // The checked image is the CPU path's: the re-traced pixels exactly, the rest within the tolerance
    for &i in cut {
        assert_eq!(checked.gpu.image.pixels[i as usize], cpu.pixels[i as usize]);
    }
    let diff = compare_srgb8(&checked.gpu.image.to_srgb8(), &cpu.to_srgb8());
    assert!(diff.within_tolerance(), "{diff:?}");
    assert!(common::distinct_colours(&cpu) > 20, "the image shows the scene");
}

#[test]
fn a_failed_check_loop_sends_every_pixel_to_the_cpu_path() {
    // A check loop asked for no iterations takes one, as a cut one does: the
    // host side of the check on any driver
    let Some(gpu) = common::gpu() else { return };
    let scene = common::parse(&many_planes(20));
    let (data, mut frame) = common::build(&scene, 40, 24, 2);
    let cpu = common::render_cpu(&data, &frame);
    frame.loop_check = 0;
    let renderer = common::renderer_for(gpu, &data);
    let checked = render_gpu_checked(&renderer, &gpu.ctx.device, &gpu.ctx.queue, &data, &frame, &|_, _| {}).unwrap();
    assert_eq!(checked.retraced(), cpu.pixels.len());
    assert_eq!(checked.gpu.image, cpu, "every pixel is the CPU path's");
    let warning = checked.warning().expect("a warning");
    assert!(warning.starts_with("960 of 960 pixels") && !warning.contains('\n'), "{warning}");
    assert!(checked.retrace_counts.primary == 960 * 2, "{:?}", checked.retrace_counts);
}

#[test]
fn a_scene_under_the_limit_marks_no_pixel() {
    // The same scene with few planes: nothing is cut, nothing re-traced
    let Some(gpu) = common::gpu() else { return };
    let scene = common::parse(&many_planes(50));
    let (data, frame) = common::build(&scene, 48, 32, 2);
    let renderer = common::renderer_for(gpu, &data);
    let checked = render_gpu_checked(&renderer, &gpu.ctx.device, &gpu.ctx.queue, &data, &frame, &|_, _| {}).unwrap();
    assert_eq!(checked.retraced(), 0);
    assert!(checked.warning().is_none());
}
