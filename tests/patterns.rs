//! Colour patterns (`color = { pattern = ... }`): their colours on a surface
//! in closed form on both paths, patterns that move with their objects, and
//! the located errors of bad pattern tables.

mod common;

use std::path::Path;

use glam::Vec3;
use glint::cpu::camera::camera_ray;
use glint::scene::Scene;

/// A floor seen from above, lit by ambient light only (ambient 1, no
/// diffuse, no lights), so each pixel shows exactly the floor's colour
/// there: a checker of cells 0.5 wide, its cells moved by 0.25 along x.
const FLOOR: &str = r#"
[camera]
position = [0.1, 6, 0.3]
look_at = [0.1, 0, 0.3]
up = [0, 0, -1]
fov = 60
width = 64
height = 48

[render]
background = 0
ambient_light = 1

[[object]]
type = "plane"
material = { ambient = 1, diffuse = 0, color = { pattern = "checker", colors = [[1, 0.5, 0.25], [0, 0.25, 1]], scale = 0.5, transform = [{ translate = [0.25, 0, 0] }] } }
"#;

/// The checker's colour at floor point `p` (x, z), in closed form, or
/// `None` within `margin` of a cell edge.
fn checker_at(x: f32, z: f32, margin: f32) -> Option<Vec3> {
    let (u, w) = ((x - 0.25) / 0.5, z / 0.5);
    let near_edge = |v: f32| (v - v.round()).abs() < margin;
    if near_edge(u) || near_edge(w) {
        return None;
    }
    // The floor lies on y = 0, which the pattern's edge offset keeps in cell 0
    let parity = (u.floor() + w.floor()).rem_euclid(2.0);
    Some(if parity == 0.0 { Vec3::new(1.0, 0.5, 0.25) } else { Vec3::new(0.0, 0.25, 1.0) })
}

#[test]
fn a_checker_floor_shows_its_cells_in_closed_form_on_both_paths() {
    check_floor(FLOOR);
}

#[test]
fn a_pattern_keeps_its_size_on_a_shape_of_any_size() {
    // The floor as the top face of a wide, thin box, whose canonical cube is
    // stretched 5 times across and halved in height: the pattern lives in
    // the box's model space (its min and max), so the cells stay 0.5 wide
    let floor = FLOOR.replace("type = \"plane\"", "type = \"box\"\nmin = [-5, -1, -5]\nmax = [5, 0, 5]");
    assert_ne!(floor, FLOOR);
    check_floor(&floor);
}

/// Renders `source` (a floor at y = 0 under the camera of [`FLOOR`]) on both
/// paths and checks every pixel against `expected`, the closed-form colour
/// at its floor point `(x, z)` (`None` to skip a point near an edge).
/// Fails unless more than `at_least` pixels were checked and all match.
fn check_floor_against(source: &str, at_least: usize, expected: &dyn Fn(f32, f32) -> Option<Vec3>) {
    let path = common::scenes_dir().join("floor.toml");
    let scene = Scene::parse(&path, source).unwrap_or_else(|e| panic!("{e}"));
    let (data, frame) = common::build(&scene, 64, 48, 1);
    let mut images = vec![("CPU", common::render_cpu(&data, &frame))];
    if let Some(gpu) = common::gpu() {
        images.push(("GPU", common::render_gpu(gpu, &data, &frame)));
    }
    for (path, image) in &images {
        let (mut checked, mut wrong) = (0, 0);
        for y in 0..frame.height {
            for x in 0..frame.width {
                let ray = camera_ray(&frame, x as f32 + 0.5, y as f32 + 0.5);
                let t = -ray.origin.y / ray.direction.y;
                let hit = ray.origin + t * ray.direction;
                let Some(expected) = expected(hit.x, hit.z) else { continue };
                let px = image.pixels[(y * frame.width + x) as usize];
                checked += 1;
                if (Vec3::new(px[0], px[1], px[2]) - expected).abs().max_element() > 1e-6 {
                    wrong += 1;
                }
            }
        }
        assert!(checked > at_least, "{path}: only {checked} pixels checked");
        assert_eq!(wrong, 0, "{path}: {wrong} of {checked} pixels differ from the closed form");
        assert!(common::distinct_colours(image) >= 2, "{path}: a flat image");
    }
}

/// [`check_floor_against`] the checker of [`checker_at`].
fn check_floor(source: &str) {
    check_floor_against(source, 3000, &|x, z| checker_at(x, z, 1e-3));
}

/// Renders `body` (objects and materials) under the floor's camera and
/// ambient light, on the CPU path.
fn render_body(body: &str) -> glint::image::Image {
    let head = FLOOR.split("[[object]]").next().unwrap();
    let scene = common::parse(&format!("{head}{body}"));
    let (data, frame) = common::build(&scene, 64, 48, 1);
    common::render_cpu(&data, &frame)
}

#[test]
fn a_pattern_moves_with_its_object() {
    // A wooden box seen from above, then the same box moved by a whole
    // number of pixels' worth along x: the image moves, pattern and all
    let wood =
        r#"material = { ambient = 1, diffuse = 0, color = { pattern = "wood", scale = 0.1, turbulence = 0.2 } }"#;
    let body = |dx: f32| {
        format!(
            "[[object]]\ntype = \"box\"\nmin = [-1, -1, -1]\nmax = [1, 0, 1]\ntransform = [{{ rotate_y = 20 }}, {{ translate = [{dx}, 0, 0] }}]\n{wood}\n"
        )
    };
    // At this camera one pixel spans 2 * 6 * tan(30 deg) / 48 of the floor
    let pixel = 2.0 * 6.0 * (30f32).to_radians().tan() / 48.0;
    let (a, b) = (render_body(&body(0.0)), render_body(&body(4.0 * pixel)));
    let (mut same, mut compared) = (0, 0);
    for y in 10..38u32 {
        for x in 10..40u32 {
            let pa = a.pixels[(y * 64 + x) as usize];
            let pb = b.pixels[(y * 64 + x + 4) as usize];
            compared += 1;
            if (0..3).all(|c| (pa[c] - pb[c]).abs() < 2e-3) {
                same += 1;
            }
        }
    }
    // A pattern fixed in world space would not follow: its rings would
    // stay where they were and most pixels would differ
    assert!(same * 100 >= compared * 97, "only {same} of {compared} pixels moved with the box");
    assert!(common::distinct_colours(&a) > 20, "the wood shows no rings");
}

/// The one-line error of a scene whose floor material's colour is `color`.
fn error_of(color: &str) -> String {
    let head = FLOOR.split("[[object]]").next().unwrap();
    let source = format!("{head}[[object]]\ntype = \"plane\"\nmaterial = {{ color = {color} }}\n");
    match Scene::parse(Path::new("tests/bad.toml"), &source) {
        Ok(_) => panic!("{color}: accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_pattern_tables_are_located_errors() {
    // Line 16 holds the material; each message names the problem
    let cases = [
        (r#"{ pattern = "plaid" }"#, "unknown pattern `plaid`; the patterns are checker, stripes, gradient"),
        (r#"{ pattern = "checker", turbulence = 0.5 }"#, "pattern `checker` has no `turbulence`"),
        (r#"{ pattern = "gradient", seed = 3 }"#, "pattern `gradient` has no `seed`"),
        (r#"{ pattern = "marble", octaves = 0 }"#, "octaves must be between 1 and 8"),
        (r#"{ pattern = "noise", seed = -1 }"#, "seed must be a whole number"),
        (r#"{ pattern = "checker", scale = 0 }"#, "pattern scale must be finite and positive"),
        (
            r#"{ pattern = "checker", colors = [[1, 0, 0], [0, -1, 0]] }"#,
            "pattern colors must be finite and not negative",
        ),
        (r#"{ pattern = "checker", transform = [{ scale = [1, 0, 1] }] }"#, "pattern transform:"),
        (r#"{ pattern = "checker", colour = [1, 0, 0] }"#, "unknown field `colour`"),
        (r#"{ image = "images/none.png" }"#, "cannot read image `tests/images/none.png`"),
        (
            r#"{ image = "../scenes/images/grid.png", map = "cubic" }"#,
            "unknown map `cubic`; expected one of planar, spherical, cylindrical",
        ),
        (r#"{ image = "../scenes/images/grid.png", colors = [0, 1] }"#, "an image has no `colors`"),
        (r#"{ pattern = "checker", wrap = "clamp" }"#, "pattern `checker` has no `wrap`"),
        (r#"{ pattern = "checker", image = "../scenes/images/grid.png" }"#, "a `pattern` or an `image`, not both"),
        (r#"{ scale = 2 }"#, "a colour table needs a `pattern` or an `image`"),
        (
            r#"{ pattern = "checker", colors = [{ pattern = "stripes", colors = [{ pattern = "noise" }, 0] }, 1] }"#,
            "a pattern inside another's `colors` takes colours, not patterns",
        ),
        (r#"{ pattern = "checker", map = "spherical" }"#, "pattern `checker` takes no map but `map = \"uv\"`"),
    ];
    for (color, needle) in cases {
        let e = error_of(color);
        assert!(e.starts_with("tests/bad.toml:16:"), "{color}: not located on its line: {e}");
        assert!(e.contains(needle), "{color}: {e:?} lacks {needle:?}");
        assert_eq!(e.lines().count(), 1, "{color}: not one line: {e}");
    }
}

#[test]
fn a_checker_of_a_pattern_and_a_colour_shows_each_in_its_cells() {
    // The floor's checker with stripes 0.1 wide along z in its first cells
    // and a constant colour in the others
    let floor = FLOOR.replace(
        "colors = [[1, 0.5, 0.25], [0, 0.25, 1]]",
        r#"colors = [{ pattern = "stripes", colors = [[0.5, 0.5, 0.5], [1, 1, 0]], scale = 0.1, transform = [{ rotate_y = 90 }] }, [0, 0.25, 1]]"#,
    );
    assert_ne!(floor, FLOOR);
    check_floor_against(&floor, 2000, &|x, z| {
        let cell = checker_at(x, z, 1e-3)?;
        if cell != Vec3::new(1.0, 0.5, 0.25) {
            return Some(cell);
        }
        // Turned about y, the stripes' x runs along -z
        let s = -z / 0.1;
        if (s - s.round()).abs() < 1e-2 {
            return None;
        }
        Some(if s.floor().rem_euclid(2.0) == 0.0 { Vec3::splat(0.5) } else { Vec3::new(1.0, 1.0, 0.0) })
    });
}

#[test]
fn a_checker_in_surface_coordinates_follows_the_planes_u_and_v() {
    // The plane's (u, v) is (x, -z): with the checker's cells 0.5 wide and
    // moved by 0.25 along u, the floor shows the checker of `checker_at`
    // mirrored in z
    let floor = FLOOR.replace(r#"color = { pattern = "checker","#, r#"color = { pattern = "checker", map = "uv","#);
    assert_ne!(floor, FLOOR);
    check_floor_against(&floor, 3000, &|x, z| checker_at(x, -z, 1e-3));
    // A box's top face maps [-1, 1] onto [0, 1] instead: cells 0.5 wide in
    // (u, v) are a unit wide on a box 4 across
    let on_box = floor.replace("type = \"plane\"", "type = \"box\"\nmin = [-2, -1, -2]\nmax = [2, 0, 2]");
    assert_ne!(on_box, floor);
    check_floor_against(&on_box, 600, &|x, z| {
        if x.abs() > 1.99 || z.abs() > 1.99 {
            return None; // off the top face
        }
        checker_at(0.5 + x / 4.0, 0.5 - z / 4.0, 1e-3)
    });
}

#[test]
fn an_image_floor_shows_its_texels_in_closed_form_on_both_paths() {
    // The grid image laid flat (planar map in the floor's xz plane, scaled
    // to 2 x 2 units), nearest filter: each pixel is one texel, decoded
    let floor = FLOOR.replace(
        r#"color = { pattern = "checker", colors = [[1, 0.5, 0.25], [0, 0.25, 1]], scale = 0.5, transform = [{ translate = [0.25, 0, 0] }] }"#,
        r#"color = { image = "images/grid.png", filter = "nearest", scale = 2, transform = [{ rotate_x = 90 }] }"#,
    );
    assert_ne!(floor, FLOOR);
    let grid = image::open(common::scenes_dir().join("images/grid.png")).unwrap().to_rgba8();
    let (w, h) = grid.dimensions();
    let linear = |c: u8| {
        let x = f64::from(c) / 255.0;
        let l = if x <= 0.04045 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) };
        #[expect(clippy::cast_possible_truncation, reason = "the renderers work in f32")]
        let l = l as f32;
        l
    };
    check_floor_against(&floor, 2500, &|x, z| {
        // Pattern space: (x, z) / 2, the image's v up along z
        let (u, v) = (f64::from(x) / 2.0, f64::from(z) / 2.0);
        let (tx, ty) = (u * f64::from(w), (1.0 - v) * f64::from(h));
        // Skip points within a hair of a texel edge
        if (tx - tx.round()).abs() < 1e-3 || (ty - ty.round()).abs() < 1e-3 {
            return None;
        }
        let (ix, iy) = (tx.floor().rem_euclid(f64::from(w)), ty.floor().rem_euclid(f64::from(h)));
        #[expect(clippy::cast_possible_truncation, reason = "whole numbers within the image")]
        let texel = grid.get_pixel(ix as u32, iy as u32).0;
        Some(Vec3::new(linear(texel[0]), linear(texel[1]), linear(texel[2])))
    });
}
