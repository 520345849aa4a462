//! Optics beyond constant weights: the Fresnel split of a dielectric and
//! Beer-Lambert absorption, in closed form on both paths.

mod common;

use glam::DVec3;
use glint::cpu::camera::camera_ray;

/// Unpolarised dielectric reflectance in f64, `eta` = incident index over
/// transmitted.
fn fresnel(cos_i: f64, eta: f64) -> f64 {
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (rs * rs + rp * rp)
}

#[test]
fn fresnel_reflectance_is_the_formulas_at_normal_incidence_and_beyond() {
    for n in [1.33f32, 1.5, 2.4] {
        let normal = glint::math::fresnel_dielectric(1.0, 1.0 / n);
        let expected = ((n - 1.0) / (n + 1.0)).powi(2);
        assert!((normal - expected).abs() < 1e-7, "n {n}: {normal} vs {expected}");
        // From inside, the same at normal incidence, and total beyond the critical angle
        assert!((glint::math::fresnel_dielectric(1.0, n) - expected).abs() < 1e-7);
        let critical = (1.0 / n).asin();
        assert_eq!(glint::math::fresnel_dielectric((critical + 0.01).cos(), n), 1.0);
    }
    for deg in [10.0f64, 30.0, 45.0, 60.0, 80.0, 89.0] {
        let cos_i = deg.to_radians().cos();
        #[expect(clippy::cast_possible_truncation, reason = "the f32 the renderers compute")]
        let got = f64::from(glint::math::fresnel_dielectric(cos_i as f32, (1.0 / 1.5) as f32));
        assert!((got - fresnel(cos_i, 1.0 / 1.5)).abs() < 1e-6, "{deg} degrees: {got}");
    }
    // At grazing incidence everything reflects
    assert!(glint::math::fresnel_dielectric(0.0, 1.0 / 1.5) > 0.999_999);
}

/// A glass slab `z` in `[-0.5, 0]`, wide enough to fill the view, before a
/// white background; it shows only what it reflects and transmits (no
/// ambient, diffuse or highlight). With `max_depth = 3` each pixel is
/// exactly `F1 + (1 - F1) e^(-a L) (1 - F2)`: the front face's reflection
/// of the background, and the ray through both faces, `L` its path inside
/// (the ray reflected inside the back face ends on the front face, dark).
const SLAB: &str = r#"
[camera]
position = [0, 0, 2]
look_at = [0, 0, 0]
fov = 100
width = 48
height = 32

[render]
background = 1
ambient_light = 0
max_depth = 3

[[object]]
type = "box"
min = [-100, -100, -0.5]
max = [100, 100, 0]
material = { ambient = 0, diffuse = 0, specular = 0, reflection = 0, transparency = 1, ior = 1.5, fresnel = true, absorption = [0.2, 0.9, 2.0] }
"#;

#[test]
fn a_fresnel_slab_with_absorption_matches_its_closed_form_on_both_paths() {
    let (frame, images) = common::render_paths(SLAB, 48, 32, 1);
    let absorption = DVec3::new(0.2, 0.9, 2.0);
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for (path, image) in &images {
        for y in 0..frame.height {
            for x in 0..frame.width {
                let ray = camera_ray(&frame, x as f32 + 0.5, y as f32 + 0.5);
                let d = ray.direction.as_dvec3();
                let cos_i = -d.z;
                let f1 = fresnel(cos_i, 1.0 / 1.5);
                let sin_t = (1.0 - cos_i * cos_i).sqrt() / 1.5;
                let cos_t = (1.0 - sin_t * sin_t).sqrt();
                let f2 = fresnel(cos_t, 1.5);
                let inside = 0.5 / cos_t;
                let expected = DVec3::splat(f1) + (1.0 - f1) * (1.0 - f2) * (-absorption * inside).exp();
                let px = image.pixels[(y * frame.width + x) as usize];
                let got = DVec3::new(f64::from(px[0]), f64::from(px[1]), f64::from(px[2]));
                // Within the ray origins' offsets off the faces, which
                // shorten the path inside by about 1e-4
                assert!((got - expected).abs().max_element() < 5e-4, "{path} ({x}, {y}): {got} vs {expected}");
                lo = lo.min(f1);
                hi = hi.max(f1);
            }
        }
    }
    // The view spans normal to oblique incidence
    assert!(lo < 0.041 && hi > 0.1, "reflectance from {lo} to {hi}");
}

#[test]
fn without_fresnel_the_constant_split_is_kept() {
    // The same slab with fresnel off and no absorption: the background
    // straight through, whatever the angle (the default model)
    let source = SLAB.replace("fresnel = true, absorption = [0.2, 0.9, 2.0]", "fresnel = false");
    assert_ne!(source, SLAB);
    let scene = common::parse(&source);
    let (data, frame) = common::build(&scene, 48, 32, 1);
    let image = common::render_cpu(&data, &frame);
    for px in &image.pixels {
        assert!((px[0] - 1.0).abs() < 1e-6 && (px[2] - 1.0).abs() < 1e-6, "{px:?}");
    }
}

#[test]
fn transmission_color_at_a_distance_is_an_absorption() {
    let scene = common::parse(
        &SLAB.replace("absorption = [0.2, 0.9, 2.0]", "transmission_color = [0.5, 0.25, 1], transmission_distance = 2"),
    );
    let m = scene.materials.iter().find(|m| m.fresnel).unwrap();
    let ln2 = std::f32::consts::LN_2;
    assert!((m.absorption - glam::Vec3::new(ln2 / 2.0, ln2, 0.0)).abs().max_element() < 1e-6, "{}", m.absorption);
}

/// A white floor seen from above, lit only by `light` (diffuse 1, no
/// ambient): each pixel is the light's radiance times its attenuation
/// times `N.L`.
fn floor_under(light: &str) -> String {
    format!(
        r#"
[camera]
position = [0, 10, 0]
look_at = [0, 0, 0]
up = [0, 0, -1]
fov = 70
width = 64
height = 64

[render]
background = 0
ambient_light = 0

[[light]]
{light}

[[object]]
type = "plane"
material = {{ color = 1, ambient = 0, diffuse = 1 }}
"#
    )
}

/// Renders `source` (a floor at y = 0 under a camera looking down) on both
/// paths and checks each pixel against `expected` at its floor point.
fn check_floor(source: &str, expected: &dyn Fn(DVec3) -> f64) -> (usize, usize) {
    let (frame, images) = common::render_paths(source, 64, 64, 1);
    let (mut dark, mut lit) = (0, 0);
    for (path, image) in &images {
        for y in 0..frame.height {
            for x in 0..frame.width {
                let ray = camera_ray(&frame, x as f32 + 0.5, y as f32 + 0.5);
                let t = -ray.origin.y / ray.direction.y;
                let p = (ray.origin + t * ray.direction).as_dvec3();
                let e = expected(p);
                let px = image.pixels[(y * frame.width + x) as usize];
                assert!((f64::from(px[1]) - e).abs() < 1e-4 * e.max(1.0), "{path} ({x}, {y}) at {p}: {px:?} vs {e}");
                if e == 0.0 {
                    assert_eq!(px[1], 0.0, "{path} ({x}, {y}): light beyond the falloff cone");
                    dark += 1;
                } else {
                    lit += 1;
                }
            }
        }
    }
    (dark, lit)
}

#[test]
fn a_spot_light_lights_its_cone_with_a_smooth_edge_in_closed_form() {
    // 4 units up, aimed straight down: fully lit within 4 tan 20 = 1.46 of
    // the axis, dark beyond 4 tan 35 = 2.80, a smooth step between
    let source = floor_under(
        "position = [0, 4, 0]\npoint_at = [0, 0, 0]\nradius = 20\nfalloff = 35\ntightness = 3\nintensity = 2",
    );
    let (cos_r, cos_f) = (20f64.to_radians().cos(), 35f64.to_radians().cos());
    let (dark, lit) = check_floor(&source, &|p| {
        let to_light = DVec3::new(0.0, 4.0, 0.0) - p;
        let l = to_light.normalize();
        let cos_angle = l.y; // the axis is -y
        if cos_angle <= cos_f {
            return 0.0;
        }
        let mut a = cos_angle.powi(3);
        if cos_angle < cos_r {
            let t = (cos_angle - cos_f) / (cos_r - cos_f);
            a *= t * t * (3.0 - 2.0 * t);
        }
        2.0 * a * l.y
    });
    assert!(dark > 1000 && lit > 1000, "dark {dark}, lit {lit}");
}

#[test]
fn a_fading_point_light_follows_povrays_formula() {
    // fade_distance 3, fade_power 2: 2 / (1 + (d / 3)^2)
    let source = floor_under("position = [1, 3, -1]\nfade_distance = 3\nfade_power = 2");
    check_floor(&source, &|p| {
        let to_light = DVec3::new(1.0, 3.0, -1.0) - p;
        let d = to_light.length();
        2.0 / (1.0 + (d / 3.0).powi(2)) * to_light.y / d
    });
}

#[test]
fn bad_light_and_material_keys_are_located_errors() {
    let cases = [
        ("position = [0, 4, 0]\nradius = 20", "a point light has no `radius`"),
        ("type = \"spot\"\nposition = [0, 4, 0]", "a spot light needs `point_at`"),
        ("position = [0, 4, 0]\npoint_at = [0, 4, 0]", "point_at must differ from its position"),
        (
            "position = [0, 4, 0]\npoint_at = [0, 0, 0]\nradius = 40\nfalloff = 30",
            "falloff (30 degrees) must be at least radius",
        ),
        ("direction = [0, -1, 0]\nfade_power = 2", "a directional light has no `fade_power`"),
        ("position = [0, 4, 0]\nfade_distance = 2", "fade_distance needs a fade_power above 0"),
        ("position = [0, 4, 0]\nfade_power = -1", "fade_power"),
    ];
    for (light, needle) in cases {
        let source = floor_under(light);
        match glint::scene::Scene::parse(std::path::Path::new("lights.toml"), &source) {
            Ok(_) => panic!("{light}: accepted"),
            Err(e) => {
                let e = e.to_string();
                assert!(e.starts_with("lights.toml:"), "{light}: not located: {e}");
                assert!(e.contains(needle), "{light}: {e:?} lacks {needle:?}");
            }
        }
    }
    let material = |keys: &str| SLAB.replace("fresnel = true, absorption = [0.2, 0.9, 2.0]", keys);
    for (keys, needle) in [
        ("absorption = 1, transmission_color = 0.5", "`absorption` or `transmission_color`, not both"),
        ("transmission_distance = 2", "transmission_distance needs transmission_color"),
        ("transmission_color = [0.5, 0, 1]", "transmission_color must be above 0 and at most 1"),
        ("absorption = -1", "absorption must be finite and not negative"),
        ("fresnel = 1", "invalid type"),
    ] {
        let e = glint::scene::Scene::parse(std::path::Path::new("slab.toml"), &material(keys)).unwrap_err().to_string();
        assert!(e.starts_with("slab.toml:") && e.contains(needle), "{keys}: {e}");
    }
}

/// A white floor seen from the side, under a glass slab (`y` in `[2, 2.5]`,
/// 4 x 4 across) lit from straight above.
const SLAB_SHADOW: &str = r#"
[camera]
position = [0, 1, 6]
look_at = [0, 0, 0]
fov = 50
width = 64
height = 48

[render]
background = 0
ambient_light = 0
TRANSPARENT

[[light]]
direction = [0, -1, 0]
intensity = 2

[[object]]
type = "plane"
material = { color = 1, ambient = 0, diffuse = 1 }

[[object]]
type = "box"
min = [-2, 2, -2]
max = [2, 2.5, 2]
material = { color = [1, 0.5, 0.25], ambient = 0, diffuse = 0, transparency = 0.5, ior = 1.5, absorption = [0, 0.4, 1] }
"#;

#[test]
fn shadows_through_glass_are_filtered_by_its_transparency_colour_and_absorption() {
    for transparent in [true, false] {
        let source = SLAB_SHADOW.replace(
            "TRANSPARENT",
            if transparent { "transparent_shadows = true" } else { "transparent_shadows = false" },
        );
        let (frame, images) = common::render_paths(&source, 64, 48, 1);
        // Through both faces: (kt c)^2, and the absorption over the 0.5 inside
        let through = (DVec3::new(1.0, 0.5, 0.25) * 0.5).powf(2.0) * (-DVec3::new(0.0, 0.4, 1.0) * 0.5).exp();
        for (path, image) in &images {
            let (mut under, mut open) = (0, 0);
            for y in 0..frame.height {
                for x in 0..frame.width {
                    let ray = camera_ray(&frame, x as f32 + 0.5, y as f32 + 0.5);
                    if ray.direction.y >= 0.0 {
                        continue;
                    }
                    let t = -ray.origin.y / ray.direction.y;
                    let p = (ray.origin + t * ray.direction).as_dvec3();
                    let edge = |v: f64| (v.abs() - 2.0).abs() < 1e-3;
                    if edge(p.x) || edge(p.z) || p.length() > 50.0 {
                        continue;
                    }
                    let shaded = p.x.abs() < 2.0 && p.z.abs() < 2.0;
                    let expected = match (shaded, transparent) {
                        (false, _) => DVec3::splat(2.0),
                        (true, true) => 2.0 * through,
                        (true, false) => DVec3::ZERO,
                    };
                    let px = image.pixels[(y * frame.width + x) as usize];
                    let got = DVec3::new(f64::from(px[0]), f64::from(px[1]), f64::from(px[2]));
                    assert!(
                        (got - expected).abs().max_element() < 1e-5,
                        "{path} ({x}, {y}) at {p}: {got} vs {expected}"
                    );
                    if shaded {
                        under += 1;
                    } else {
                        open += 1;
                    }
                }
            }
            assert!(under > 200 && open > 200, "{path}: {under} under the slab, {open} in the open");
        }
    }
}

/// A white floor seen from the side, lit by a 2 x 2 rectangle light at
/// height 4 (16 strata across x), with (OCCLUDER) a board over `x < 0` at
/// height 2.
const PENUMBRA: &str = r#"
[camera]
position = [0, 1, 6]
look_at = [0, 0, 0]
fov = 50
width = 96
height = 64

[render]
background = 0
ambient_light = 0

[[light]]
type = "area"
position = [0, 4, 0]
axis1 = [2, 0, 0]
axis2 = [0, 0, 2]
samples = [16, 1]
intensity = 2

[[object]]
type = "plane"
material = { color = 1, ambient = 0, diffuse = 1 }
OCCLUDER
"#;

#[test]
fn an_area_lights_penumbra_spans_the_width_its_geometry_gives() {
    // The board's edge at x = 0, half way up to a light 2 across: a floor
    // point at x sees the light's points beyond -x, so the penumbra runs
    // from x = -1 (dark) to x = 1 (lit), half the light at x = 0
    let board = "[[object]]\ntype = \"box\"\nmin = [-50, 1.99, -50]\nmax = [0, 2, 50]\nmaterial = { color = 0, ambient = 0, diffuse = 0 }";
    let open = PENUMBRA.replace("OCCLUDER", "");
    let shaded = PENUMBRA.replace("OCCLUDER", board);
    let (frame, lit_images) = common::render_paths(&open, 96, 64, 1);
    for ((path, lit), (_, dim)) in lit_images.into_iter().zip(common::render_paths(&shaded, 96, 64, 1).1) {
        let (mut dark, mut full, mut partial) = (0, 0, 0);
        for y in 0..frame.height {
            for x in 0..frame.width {
                let ray = camera_ray(&frame, x as f32 + 0.5, y as f32 + 0.5);
                if ray.direction.y >= -1e-3 {
                    continue;
                }
                let t = -ray.origin.y / ray.direction.y;
                let p = ray.origin + t * ray.direction;
                if p.z.abs() > 4.0 {
                    continue;
                }
                let i = (y * frame.width + x) as usize;
                let (a, b) = (f64::from(lit.pixels[i][0]), f64::from(dim.pixels[i][0]));
                assert!(a > 0.01, "{path} ({x}, {y}): the open floor is lit");
                let px = f64::from(p.x);
                if px < -1.01 {
                    assert_eq!(b, 0.0, "{path} ({x}, {y}) at x {px}: the umbra");
                    dark += 1;
                } else if px > 1.01 {
                    assert!((b - a).abs() < 1e-6 * a, "{path} ({x}, {y}) at x {px}: fully lit");
                    full += 1;
                } else {
                    // The visible share of the light, to a stratum and the
                    // spread of N.L over the light
                    let expected = (1.0 + px) / 2.0;
                    assert!((b / a - expected).abs() < 1.0 / 16.0 + 0.05, "{path} at x {px}: {} vs {expected}", b / a);
                    partial += 1;
                }
            }
        }
        assert!(dark > 100 && full > 100 && partial > 100, "{path}: {dark} dark, {partial} partial, {full} lit");
    }
}
