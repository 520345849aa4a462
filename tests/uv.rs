//! Surface coordinates (`map = "uv"`): each shape's `(u, v)` at known
//! points of its surface, a mesh's from its vertices, and a glTF model's
//! own texture in closed form on both paths.

mod common;

use glam::{Vec2, Vec3};
use glint::scene::build::SceneData;
use glint::shapes::mesh::mesh_uv;
use glint::shapes::prism::PRISM_PART_WALL;
use glint::shapes::shape_uv;

/// The records of a scene holding one object written as `object` (the body
/// of its `[[object]]` table).
fn one_object(object: &str) -> SceneData {
    let scene = common::parse(&format!("[camera]\nwidth = 8\nheight = 8\n\n[[object]]\n{object}\n"));
    common::build(&scene, 8, 8, 1).0
}

/// Checks the first primitive's coordinates at object-space surface points
/// on given parts against their expected values.
fn check(object: &str, cases: &[(Vec3, u32, Vec2)]) {
    let data = one_object(object);
    let prim = &data.primitives[0];
    for &(p, part, expected) in cases {
        let uv = shape_uv(prim, &data.shape_data, p, part);
        assert!((uv - expected).abs().max_element() < 1e-5, "{object}: at {p} part {part}: {uv}, expected {expected}");
    }
}

const H: f32 = std::f32::consts::FRAC_1_SQRT_2;

#[test]
fn the_quadric_shapes_take_longitude_and_height_or_latitude() {
    let v2 = Vec2::new;
    // Longitude 0.5 towards +z, 0.75 towards +x, 0.25 towards -x; the
    // latitude 0.5 on the equator, 0.75 at 45 degrees up, 1 at the top
    check(
        "type = \"sphere\"",
        &[
            (Vec3::Z, 0, v2(0.5, 0.5)),
            (Vec3::X, 0, v2(0.75, 0.5)),
            (Vec3::NEG_X, 0, v2(0.25, 0.5)),
            (Vec3::new(0.0, H, H), 0, v2(0.5, 0.75)),
            (Vec3::new(0.0, -1.0, 0.0), 0, v2(0.5, 0.0)),
        ],
    );
    // The sphere's coordinates are the canonical shape's: the same on a
    // sphere of any centre and radius
    check("type = \"sphere\"\ncenter = [3, 1, 2]\nradius = 4", &[(Vec3::X, 0, v2(0.75, 0.5))]);
    check("type = \"superellipsoid\"\nexponents = [0.5, 0.5]", &[(Vec3::Z, 0, v2(0.5, 0.5))]);
    check(
        "type = \"quadric\"\ncoefficients = [1, 1, 1, 0, 0, 0, 0, 0, 0, -1]",
        &[(Vec3::Y, 0, v2(0.5, 1.0)), (Vec3::X, 0, v2(0.75, 0.5))],
    );
    // Side: longitude and height; caps: their disk, u along +x, v along -z
    check(
        "type = \"cylinder\"",
        &[
            (Vec3::new(0.0, 0.3, 1.0), 0, v2(0.5, 0.3)),
            (Vec3::new(1.0, 0.9, 0.0), 0, v2(0.75, 0.9)),
            (Vec3::new(0.5, 1.0, 0.0), 2, v2(0.75, 0.5)),
            (Vec3::new(0.0, 0.0, -1.0), 1, v2(0.5, 1.0)),
        ],
    );
    // The cone's caps map their own radius: the base here is 1, the top 0.5
    check(
        "type = \"cone\"\nbase_radius = 1\ncap_radius = 0.5",
        &[
            (Vec3::new(0.75, 0.5, 0.0), 0, v2(0.75, 0.5)),
            (Vec3::new(0.0, 0.0, -0.5), 1, v2(0.5, 0.75)),
            (Vec3::new(0.0, 1.0, -0.5), 2, v2(0.5, 1.0)),
        ],
    );
    check(
        "type = \"paraboloid\"",
        &[(Vec3::new(0.0, 0.25, 0.5), 0, v2(0.5, 0.25)), (Vec3::new(-1.0, 1.0, 0.0), 1, v2(0.0, 0.5))],
    );
    // One sheet, half-height 1: v from 0 at y = -1 to 1 at y = 1; caps of radius sqrt(2)
    check(
        "type = \"hyperboloid\"",
        &[
            (Vec3::new(1.0, 0.0, 0.0), 0, v2(0.75, 0.5)),
            (Vec3::new(0.0, 1.0, 2f32.sqrt()), 0, v2(0.5, 1.0)),
            (Vec3::new(2f32.sqrt(), 1.0, 0.0), 2, v2(1.0, 0.5)),
        ],
    );
    // Around the ring, then around the tube: 0.5 outside, 0.75 on top, 1 inside
    check(
        "type = \"torus\"\nmajor_radius = 1\nminor_radius = 0.25",
        &[
            (Vec3::new(0.0, 0.0, 1.25), 0, v2(0.5, 0.5)),
            (Vec3::new(0.0, 0.25, 1.0), 0, v2(0.5, 0.75)),
            (Vec3::new(1.0, -0.25, 0.0), 0, v2(0.75, 0.25)),
            (Vec3::new(0.0, 0.0, 0.75), 0, v2(0.5, 1.0)),
        ],
    );
}

#[test]
fn the_flat_shapes_and_the_box_take_their_planes() {
    let v2 = Vec2::new;
    check("type = \"plane\"", &[(Vec3::new(2.0, 0.0, 3.0), 0, v2(2.0, -3.0))]);
    check(
        "type = \"disk\"",
        &[(Vec3::new(1.0, 0.0, 0.0), 0, v2(1.0, 0.5)), (Vec3::new(0.0, 0.0, -1.0), 0, v2(0.5, 1.0))],
    );
    // Each face onto [0, 1]^2, upright seen from outside (faces -x, +x, -y, +y, -z, +z)
    check(
        "type = \"box\"",
        &[
            (Vec3::new(-1.0, 0.5, 0.5), 0, v2(0.75, 0.75)),
            (Vec3::new(1.0, 0.0, 1.0), 1, v2(0.0, 0.5)),
            (Vec3::new(0.5, -1.0, 1.0), 2, v2(0.75, 1.0)),
            (Vec3::new(-1.0, 1.0, -1.0), 3, v2(0.0, 1.0)),
            (Vec3::new(1.0, 1.0, -1.0), 4, v2(0.0, 1.0)),
            (Vec3::new(1.0, -1.0, 1.0), 5, v2(1.0, 0.0)),
        ],
    );
    // The triangle's barycentrics at its second and third vertices
    let data = one_object("type = \"triangle\"\nvertices = [[0, 0, 0], [2, 0, 0], [0, 3, 0]]");
    let prim = &data.primitives[0];
    for (p, expected) in [
        (Vec3::ZERO, v2(0.0, 0.0)),
        (Vec3::new(2.0, 0.0, 0.0), v2(1.0, 0.0)),
        (Vec3::new(0.0, 3.0, 0.0), v2(0.0, 1.0)),
        (Vec3::new(2.0 / 3.0, 1.0, 0.0), v2(1.0 / 3.0, 1.0 / 3.0)),
    ] {
        let uv = shape_uv(prim, &data.shape_data, p, 0);
        assert!((uv - expected).abs().max_element() < 1e-6, "triangle at {p}: {uv}");
    }
    // The polygon's plane keeps its units: two world points 0.7 apart are
    // 0.7 apart in (u, v)
    let data = one_object("type = \"polygon\"\nvertices = [[0, 0, 0], [2, 0, 0], [2, 2, 1], [0, 2, 1]]");
    let prim = &data.primitives[0];
    let to_object = |p: Vec3| (prim.object_from_world * p.extend(1.0)).truncate();
    let (a, b) = (Vec3::new(0.5, 0.5, 0.25), Vec3::new(1.2, 0.5, 0.25));
    let d = shape_uv(prim, &data.shape_data, to_object(a), 0) - shape_uv(prim, &data.shape_data, to_object(b), 0);
    assert!((d.length() - 0.7).abs() < 1e-5, "polygon: {d}");
}

#[test]
fn the_spline_shapes_take_their_spline_parameters() {
    let v2 = Vec2::new;
    // A sor of two segments (y 0..1 and 1..2, object space centred on them,
    // so -1..0 and 0..1): v is the profile's parameter, each segment half
    // of it; caps map the largest radius
    check(
        "type = \"sor\"\npoints = [[0.5, -1], [0.5, 0], [0.5, 1], [0.5, 2], [0.5, 3]]",
        &[
            (Vec3::new(0.0, -0.5, 0.5), 0, v2(0.5, 0.25)),
            (Vec3::new(0.5, 0.5, 0.0), 0, v2(0.75, 0.75)),
            (Vec3::new(0.0, 1.0, -0.5), 2, v2(0.5, 1.0)),
        ],
    );
    // A linear lathe of two segments (y 0..2, centred on 0 in object
    // space): the midpoint of each is a quarter and three quarters along
    // the profile
    check(
        "type = \"lathe\"\npoints = [[0.5, 0], [1, 1], [1, 2]]",
        &[(Vec3::new(0.0, -0.5, 0.75), 0, v2(0.5, 0.25)), (Vec3::new(-1.0, 0.5, 0.0), 1, v2(0.25, 0.75))],
    );
    // A square prism of four segments between heights 0 and 2: a wall's u
    // runs along the outline, v up the height; the caps take (x, -z)
    let square = "type = \"prism\"\nheight1 = 0\nheight2 = 2\npoints = [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]]";
    check(
        square,
        &[
            (Vec3::new(0.5, 1.0, 0.0), PRISM_PART_WALL, v2(0.125, 0.5)),
            (Vec3::new(1.0, 0.5, 0.5), PRISM_PART_WALL + 2, v2(0.375, 0.25)),
            (Vec3::new(1.0, 0.5, 0.5), PRISM_PART_WALL + 3, v2(0.375, 0.25)),
            (Vec3::new(0.25, 2.0, 0.75), 2, v2(0.25, -0.75)),
        ],
    );
}

#[test]
fn a_mesh_blends_its_vertex_coordinates() {
    let data = one_object("type = \"mesh\"\ngenerate = \"sphere\"\ntriangles = 200");
    let (vertices, triangles) = (&data.mesh_vertices, &data.mesh_triangles);
    let uv_of = |i: u32| Vec2::new(vertices[2 * i as usize].w, vertices[2 * i as usize + 1].w);
    let mut distinct = std::collections::HashSet::new();
    for (tri, t) in triangles.iter().enumerate() {
        let tri = u32::try_from(tri).unwrap();
        let [a, b, c] = [t.x, t.y, t.z].map(|i| vertices[2 * i as usize].truncate());
        if (b - a).cross(c - a).length() < 1e-9 {
            continue; // the poles' slivers
        }
        // At a vertex, its own coordinates; at the centroid, their mean
        for (p, expected) in
            [(a, uv_of(t.x)), (b, uv_of(t.y)), ((a + b + c) / 3.0, (uv_of(t.x) + uv_of(t.y) + uv_of(t.z)) / 3.0)]
        {
            let uv = mesh_uv(vertices, triangles, p, tri, 0);
            assert!((uv - expected).abs().max_element() < 1e-5, "triangle {tri} at {p}: {uv}, expected {expected}");
        }
        distinct.insert([uv_of(t.x).x.to_bits(), uv_of(t.x).y.to_bits()]);
    }
    assert!(distinct.len() > 50, "the generated sphere has {} distinct vertex coordinates", distinct.len());
}

/// The texels of `tests/data/meshes/textured_quad.glb`'s 4 x 4 image, rows
/// from the top (as `make_meshes.py` there writes them).
fn quad_texel(x: usize, y: usize) -> [u8; 3] {
    let (x, y) = (u8::try_from(x).unwrap(), u8::try_from(y).unwrap());
    [40 + 60 * x, 30 + 70 * y, 200 - 45 * x]
}

/// The linear value of an sRGB-encoded byte, in f64.
fn linear(c: u8) -> f64 {
    let x = f64::from(c) / 255.0;
    if x <= 0.04045 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// Renders the quad of `tests/data/meshes/` in `file` (2 x 2, facing +z)
/// filling the middle of the view, lit by ambient light only, on both
/// paths; each pixel must be 0.1 (the file material's ambient) times 10
/// times `expected` at its point `(x, y)` of the quad (`None` to skip it).
fn check_quad(file: &str, expected: &dyn Fn(f64, f64) -> Option<[f64; 3]>) {
    let scene = common::parse(&format!(
        "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\nfov = 50\nwidth = 64\nheight = 64\n\n\
         [render]\nbackground = 0\nambient_light = 10\n\n\
         [[object]]\ntype = \"mesh\"\nfile = \"tests/data/meshes/{file}\"\n"
    ));
    assert_eq!(scene.images.len(), 1, "{file}: its image is decoded once");
    let (data, frame) = common::build(&scene, 64, 64, 1);
    let mut images = vec![("CPU", common::render_cpu(&data, &frame))];
    if let Some(gpu) = common::gpu() {
        images.push(("GPU", common::render_gpu(gpu, &data, &frame)));
    }
    for (path, image) in &images {
        let mut checked = 0;
        for y in 0..frame.height {
            for x in 0..frame.width {
                let ray = glint::cpu::camera::camera_ray(&frame, x as f32 + 0.5, y as f32 + 0.5);
                let t = -ray.origin.z / ray.direction.z;
                let p = ray.origin + t * ray.direction;
                if p.x.abs() > 0.99 || p.y.abs() > 0.99 {
                    continue;
                }
                let Some(e) = expected(f64::from(p.x), f64::from(p.y)) else { continue };
                let px = image.pixels[(y * frame.width + x) as usize];
                for c in 0..3 {
                    let (got, want) = (f64::from(px[c]), e[c]);
                    assert!((got - want).abs() < 1e-5, "{file} {path} pixel ({x}, {y}): {px:?}, expected {e:?}");
                }
                checked += 1;
            }
        }
        assert!(checked > 1000, "{file} {path}: only {checked} pixels checked");
    }
}

#[test]
fn a_gltf_model_shows_its_own_texture_in_closed_form_on_both_paths() {
    // Nearest texels; glTF's coordinates run down the image, then
    // KHR_texture_transform scales them by 2 and moves u by 0.25
    let seen = std::cell::RefCell::new(std::collections::HashSet::new());
    check_quad("textured_quad.glb", &|x, y| {
        let (u, v) = (2.0 * (x + 1.0) / 2.0 + 0.25, 2.0 * (1.0 - y) / 2.0);
        let (tx, ty) = (u * 4.0, v * 4.0);
        if (tx - tx.round()).abs() < 0.02 || (ty - ty.round()).abs() < 0.02 {
            return None; // a texel edge
        }
        #[expect(clippy::cast_possible_truncation, reason = "whole numbers in 0..4")]
        let (ix, iy) = (tx.floor().rem_euclid(4.0) as usize, ty.floor().rem_euclid(4.0) as usize);
        seen.borrow_mut().insert((ix, iy));
        Some(quad_texel(ix, iy).map(linear))
    });
    assert_eq!(seen.borrow().len(), 16, "every texel shows");
}

#[test]
fn an_obj_model_shows_its_map_kd_in_closed_form_on_both_paths() {
    // Bilinear between texel centres; OBJ's coordinates run up the image
    check_quad("quad.obj", &|x, y| {
        let (u, v) = ((x + 1.0) / 2.0, (y + 1.0) / 2.0);
        let (tx, ty) = (u * 4.0 - 0.5, (1.0 - v) * 4.0 - 0.5);
        let (x0, y0) = (tx.floor(), ty.floor());
        let (fx, fy) = (tx - x0, ty - y0);
        #[expect(clippy::cast_possible_truncation, reason = "whole numbers near 0..4")]
        let at = |i: f64, j: f64| quad_texel(i.rem_euclid(4.0) as usize, j.rem_euclid(4.0) as usize).map(linear);
        let (a, b, c, d) = (at(x0, y0), at(x0 + 1.0, y0), at(x0, y0 + 1.0), at(x0 + 1.0, y0 + 1.0));
        Some(std::array::from_fn(|k| {
            (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy
        }))
    });
}
