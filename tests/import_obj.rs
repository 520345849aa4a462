//! OBJ and MTL import: one small committed file per case the parser
//! accepts (tests/data/meshes/obj/, written by make_obj.py there), the
//! warnings each gives, refused files and their messages, long lines, and
//! a no-panic mutation test.

use std::path::{Path, PathBuf};

use glam::Vec3;
use glint::mesh::{self, obj, Mesh, MeshMaterial};
use glint::testing::{mutate_bytes, Rng, Scratch};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes/obj").join(name)
}

/// Loads an OBJ file as `mesh::load` does (the parser, then the shared
/// checks), returning the warnings it would print.
fn load_path(path: &Path) -> Result<(Mesh, Vec<String>), String> {
    let mut warnings = Vec::new();
    let mut m = obj::load_with(path, &mut |w| warnings.push(w)).map_err(|e| e.to_string())?;
    m.validate_with(&mut |w| warnings.push(w)).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok((m, warnings))
}

/// Loads a committed OBJ file, which must load.
fn load(name: &str) -> (Mesh, Vec<String>) {
    load_path(&data(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Loads a committed OBJ file that must load without warnings.
fn load_quietly(name: &str) -> Mesh {
    let (m, warnings) = load(name);
    assert!(warnings.is_empty(), "{name} warns: {warnings:?}");
    m
}

/// Writes `contents` to `name` in a temporary folder and loads it.
fn load_bytes(test: &str, name: &str, contents: &[u8]) -> Result<(Mesh, Vec<String>), String> {
    let dir = Scratch::new(&format!("import-obj-{test}"));
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    load_path(&path)
}

/// The one-line error loading `contents` gives.
fn load_err(test: &str, contents: &[u8]) -> String {
    let name = format!("{test}.obj");
    match load_bytes(test, &name, contents) {
        Ok((m, _)) => panic!("{name} loaded ({} triangles) but should fail", m.triangles.len()),
        Err(text) => {
            assert!(!text.contains('\n'), "error spans lines: {text}");
            assert!(text.contains(&name), "error does not name the file: {text}");
            text
        }
    }
}

fn assert_contains(text: &str, words: &[&str]) {
    for word in words {
        assert!(text.contains(word), "{text:?} does not mention {word:?}");
    }
}

fn close(a: Vec3, b: Vec3, tolerance: f32) -> bool {
    (a - b).abs().max_element() <= tolerance
}

/// The material of triangle `t`.
fn material(m: &Mesh, t: usize) -> &MeshMaterial {
    &m.materials[m.triangle_materials[t] as usize]
}

/// Twice the area vector of triangle `t` (its normal from the winding).
fn face_normal(m: &Mesh, t: [u32; 3]) -> Vec3 {
    let p = |i: u32| m.positions[i as usize];
    (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]))
}

/// The sRGB decoding, written out in f64 for the expected values.
fn srgb(x: f64) -> f32 {
    let linear = if x <= 0.040_45 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) };
    #[expect(clippy::cast_possible_truncation, reason = "the colours are compared in f32")]
    let linear = linear as f32;
    linear
}

#[test]
fn obj_latin1_names_are_kept_lossily() {
    for m in [load_quietly("latin1.obj"), mesh::load(&data("latin1.obj")).unwrap()] {
        assert_eq!(m.triangles.len(), 2);
        let (a, b) = (material(&m, 0), material(&m, 1));
        assert_eq!(a.name, "caf\u{fffd}");
        assert_eq!(b.name, "caf\u{fffd}");
        // The names match as the file's bytes, so the two stay apart
        assert_eq!(a.material.color, Vec3::X);
        assert_eq!(b.material.color, Vec3::Z);
        assert_eq!(a.texture.as_ref().unwrap().reference, "t\u{fffd}xture.png");
    }
}

#[test]
fn obj_usemtl_without_a_name_gets_the_default_material() {
    let m = load_quietly("usemtl_empty.obj");
    assert_eq!(m.triangles.len(), 3);
    assert_eq!(m.materials.len(), 2, "red and one shared default");
    assert_eq!(material(&m, 0).name, "red");
    assert_eq!(m.triangle_materials[1], m.triangle_materials[2], "`usemtl ` and `usemtl` share the default");
    let default = material(&m, 1);
    assert_eq!(default.name, "default");
    assert_eq!(default.material, glint::shared::Material::default());
    assert!(!default.vertex_colors);
}

#[test]
fn obj_mtllib_after_faces() {
    let m = load_quietly("mtllib_after_faces.obj");
    assert_eq!(m.materials.len(), 1);
    assert_eq!(m.triangle_materials, vec![0, 0]);
    assert_eq!(m.materials[0].name, "late");
    assert_eq!(m.materials[0].material.color, Vec3::Y);
    assert_eq!(m.materials[0].material.shininess, 10.0);
}

#[test]
fn obj_several_mtllibs_and_unknown_names_warn_once() {
    let (m, warnings) = load("several_mtllibs.obj");
    let names: Vec<&str> = (0..m.triangles.len()).map(|t| material(&m, t).name.as_str()).collect();
    assert_eq!(names, ["from_a", "from_b", "spaced", "twice", "default", "from_c", "default"]);
    assert_eq!(material(&m, 2).material.color, Vec3::Z, "`mtllib several materials.mtl` names one file");
    assert_eq!(material(&m, 3).material.color, Vec3::splat(0.25), "the first definition wins");
    assert_eq!(material(&m, 5).material.color, Vec3::new(1.0, 1.0, 0.0), "a later mtllib line");
    assert_eq!(m.triangle_materials[4], m.triangle_materials[6]);
    // One warning for the unknown name, however many faces use it
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert_contains(&warnings[0], &["'ghost'", "default material"]);
    assert_eq!(warnings[0].matches("ghost").count(), 1, "{}", warnings[0]);
}

#[test]
fn obj_numbers_with_exponents_and_signs() {
    let m = load_quietly("numbers.obj");
    let expected = [
        Vec3::new(100.0, 20.0, -0.5),
        Vec3::new(2.0, 0.001, -0.0),
        Vec3::new(0.25, -0.15, 300.0),
        Vec3::new(123_456.79, 1e-10, -7.0),
    ];
    assert_eq!(m.positions, expected, "correctly rounded, like rustc's literals");
    assert!(m.positions[1].z.is_sign_negative(), "-0 keeps its sign");
}

#[test]
fn obj_lines_and_points_are_skipped_with_one_warning() {
    let (m, warnings) = load("lines_points.obj");
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert_contains(&warnings[0], &["skipped 3 line and point elements"]);
}

#[test]
fn obj_concave_polygon_is_not_folded() {
    let m = load_quietly("concave.obj");
    assert_eq!(m.positions.len(), 10);
    assert_eq!(m.triangles.len(), 8, "one polygon of 10 corners");
    // Every triangle faces the star's plane normal, and together they
    // cover its area once: 10 triangles (centre, outer, inner) of R r sin 36 / 2
    let normal = Vec3::new(0.0, -0.5, 0.75f32.sqrt());
    let mut area = 0.0;
    for &t in &m.triangles {
        let n = face_normal(&m, t);
        assert!(n.dot(normal) > 0.99 * n.length(), "triangle {t:?} folds over ({n})");
        area += 0.5 * n.length();
    }
    let expected = 5.0 * 1.0 * 0.4 * 36f32.to_radians().sin();
    assert!((area - expected).abs() < 1e-5, "area {area}, expected {expected}");
}

#[test]
fn obj_vertex_colours() {
    let m = load_quietly("vertex_colours.obj");
    assert_eq!(m.colors.len(), m.positions.len());
    let expected = [
        Vec3::new(1.0, srgb(0.5), 0.0),
        Vec3::new(0.0, 1.0, srgb(0.040_45)),
        Vec3::splat(srgb(0.2)), // the alpha after it is ignored
        Vec3::ONE,
    ];
    for (got, want) in m.colors.iter().zip(expected) {
        assert!(close(*got, want, 1e-6), "colour {got}, expected {want}");
    }
    assert!((srgb(0.5) - 0.214_041_14).abs() < 1e-7);

    // A material with Kd keeps it; one without, and the default, show the vertex colours
    let (painted, plain, default) = (material(&m, 0), material(&m, 1), material(&m, 2));
    assert_eq!((painted.name.as_str(), plain.name.as_str(), default.name.as_str()), ("painted", "plain", "default"));
    assert_eq!(painted.material.color, Vec3::new(0.1, 0.2, 0.3));
    assert!(!painted.vertex_colors);
    assert!(plain.vertex_colors && default.vertex_colors);
    assert_eq!(plain.material.color, Vec3::ONE);
    assert_eq!(plain.material.shininess, 20.0);
    assert_eq!(default.material.color, Vec3::ONE);
}

#[test]
fn obj_partial_vertex_colours_are_white_with_one_warning() {
    let (m, warnings) = load("partial_colours.obj");
    assert_eq!(m.colors, vec![Vec3::ONE, Vec3::X, Vec3::ONE, Vec3::Z]);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert_contains(&warnings[0], &["2 of 4 vertices", "white"]);
    // Without an MTL file, the default material carries the vertex colours
    assert_eq!(m.materials.len(), 1);
    assert!(m.materials[0].vertex_colors);
    assert_eq!(m.triangle_materials, vec![0, 0]);
}

#[test]
fn obj_homogeneous_w_divides_the_position() {
    let m = load_quietly("homogeneous.obj");
    let expected = [Vec3::new(1.0, 2.0, 3.0), Vec3::ONE, Vec3::new(0.0, 3.0, 0.0), Vec3::splat(-2.0)];
    assert_eq!(m.positions, expected, "w = 0 is ignored");
    assert!(m.colors.is_empty(), "four numbers are not a colour");
}

#[test]
fn obj_negative_indices_in_every_slot() {
    let m = load_quietly("negative_indices.obj");
    // f -4/-4/-1 -3/-3/-1 -2/-2/-1 is 1/1/1 2/2/1 3/3/1; the second face reuses those triples
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    for (p, uv) in m.positions.iter().zip(&m.uvs) {
        assert_eq!(p.truncate(), *uv, "each corner's uv is its square position");
    }
    assert!(m.normals.iter().all(|&n| n == Vec3::Z));
}

#[test]
fn obj_corner_forms_with_normals_uvs_or_neither() {
    // v//vn: one vertex per (position, normal)
    let m = load_quietly("corners_normals.obj");
    assert_eq!(m.positions.len(), 6);
    assert!(m.uvs.is_empty());
    assert_eq!(m.normals[..3], [Vec3::Z; 3]);
    assert_eq!(m.normals[3..], [Vec3::NEG_Z; 3]);
    // v/vt
    let m = load_quietly("corners_uvs.obj");
    assert_eq!((m.positions.len(), m.uvs.len()), (4, 4));
    assert!(m.normals.is_empty());
    // v: the positions as they are, the unused vt and vn ignored
    let m = load_quietly("corners_plain.obj");
    assert_eq!(m.positions.len(), 4);
    assert!(m.uvs.is_empty() && m.normals.is_empty());
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn obj_line_continuations() {
    let m = load_quietly("continuations.obj");
    assert_eq!(m.positions, [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y]);
    assert_eq!(m.triangles.len(), 2, "the face's four corners span three lines");
    assert_eq!(material(&m, 0).name, "two words");
    assert_eq!(material(&m, 0).material.color, Vec3::new(0.0, 0.5, 1.0));
}

#[test]
fn obj_crlf_tabs_and_comments() {
    let m = load_quietly("crlf_tabs_comments.obj");
    assert_eq!(m.positions, [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y]);
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn obj_unknown_keywords_are_ignored_and_free_form_skipped_with_one_warning() {
    let (m, warnings) = load("unknown_keywords.obj");
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    // vp, cstype, deg, curv, parm, end, surf, end
    assert_contains(&warnings[0], &["skipped 8 free-form"]);
}

#[test]
fn obj_uvs_on_some_corners_only_are_dropped_with_one_warning() {
    let (m, warnings) = load("mixed_uvs.obj");
    assert!(m.uvs.is_empty());
    assert_eq!(m.normals.len(), 4, "every corner has a normal: kept");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert_contains(&warnings[0], &["3 of 6 face corners have no texture coordinate"]);
}

#[test]
fn obj_one_vertex_per_distinct_index_triple() {
    let m = load_quietly("welding.obj");
    // 1/1/1 2/2/1 3/3/1 4/4/1, then 3/3/2 2/2/2 1/1/2 for the back face
    assert_eq!(m.positions.len(), 7);
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [4, 5, 6]]);
    for &t in &m.triangles {
        let n: Vec3 = t.iter().map(|&i| m.normals[i as usize]).sum();
        assert!(face_normal(&m, t).dot(n) > 0.0, "triangle {t:?} winds against its normals");
    }
    assert_eq!(m.uvs[4], m.uvs[2], "the back face's first corner is position 3 with uv 3");
}

#[test]
fn obj_map_kd_options_and_file_names_with_spaces() {
    let m = load_quietly("mtl_textures.obj");
    let texture = |t: usize| material(&m, t).texture.as_ref().unwrap().reference.clone();
    assert_eq!(texture(0), "file name.png");
    assert_eq!(texture(1), "textures/wood grain.png");
}

#[test]
fn obj_mtl_values_and_unsupported_colours_warn_once() {
    let (m, warnings) = load("mtl_values.obj");
    let grey = &material(&m, 0).material;
    assert_eq!(grey.color, Vec3::splat(0.5), "Kd with one value");
    assert_eq!(grey.specular, 0.3, "Ks with one value");
    assert_eq!(grey.transparency, 0.25, "Tr");
    assert_eq!(grey.ior, 1.5);
    assert_eq!(grey.reflection, 0.3, "illum 5 reflects by Ks");
    let spectral = &material(&m, 1).material;
    let default = glint::shared::Material::default();
    assert_eq!(spectral.color, default.color, "Kd spectral is ignored");
    assert_eq!(spectral.specular, default.specular, "Ks xyz is ignored");
    assert!((spectral.transparency - 0.4).abs() < 1e-6, "D -halo 0.6");
    assert_eq!(spectral.shininess, 12.0, "ns");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert_contains(&warnings[0], &["mtl_values.mtl", "line 10", "spectral", "and 1 more"]);
}

#[test]
fn obj_missing_or_unreadable_mtl_is_one_warning() {
    for (file, words) in
        [("missing_mtl.obj", ["absent.mtl", "cannot read"]), ("folder_mtl.obj", ["MTL file", "cannot read"])]
    {
        let (m, warnings) = load(file);
        assert_eq!(warnings.len(), 1, "{file}: {warnings:?}");
        assert_contains(&warnings[0], &words);
        assert_contains(&warnings[0], &["default material"]);
        assert!(m.materials.is_empty() && m.triangle_materials.is_empty(), "{file}: every face on the default");
    }
}

/// The corners of a strictly convex polygon of at least `n` corners with
/// integer coordinates below 2^24 (exact in f32): the primitive vectors
/// (gcd 1) of a square, chained in the order of their directions.
fn lattice_polygon(n: usize) -> Vec<[i64; 2]> {
    fn gcd(a: i64, b: i64) -> i64 {
        if b == 0 {
            a.abs()
        } else {
            gcd(b, a % b)
        }
    }
    let mut m = 1;
    let steps = loop {
        let mut steps: Vec<[i64; 2]> =
            (-m..=m).flat_map(|x| (-m..=m).map(move |y| [x, y])).filter(|&[x, y]| gcd(x, y) == 1).collect();
        if steps.len() >= n {
            steps.sort_by(|a, b| (a[1] as f64).atan2(a[0] as f64).total_cmp(&(b[1] as f64).atan2(b[0] as f64)));
            break steps;
        }
        m += 8;
    };
    let mut corner = [0, 0];
    steps
        .iter()
        .map(|s| {
            corner = [corner[0] + s[0], corner[1] + s[1]];
            corner
        })
        .collect()
}

#[test]
fn obj_long_lines_are_read_in_linear_time() {
    // A 10 MB comment, a 10 MB object name, and one face of over 100,000 corners
    let corners = lattice_polygon(100_000);
    assert!(corners.iter().flatten().all(|c| c.abs() < 1 << 24));
    let mut text = Vec::new();
    text.extend_from_slice(b"#");
    text.resize(10_000_001, b'x');
    text.extend_from_slice(b"\no ");
    text.resize(text.len() + 10_000_000, b'y');
    text.push(b'\n');
    for [x, y] in &corners {
        text.extend_from_slice(format!("v {x} {y} 0\n").as_bytes());
    }
    text.push(b'f');
    for k in 1..=corners.len() {
        text.extend_from_slice(format!(" {k}").as_bytes());
    }
    text.push(b'\n');
    let start = std::time::Instant::now();
    let (m, warnings) = load_bytes("long", "long.obj", &text).unwrap();
    let seconds = start.elapsed().as_secs_f64();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(m.triangles.len(), corners.len() - 2);
    // The triangles face +z and cover the polygon's area (the shoelace formula) once
    let twice_area = |t: [u32; 3]| {
        let p = t.map(|i| m.positions[i as usize].as_dvec3());
        (p[1] - p[0]).cross(p[2] - p[0]).z
    };
    assert!(m.triangles.iter().all(|&t| twice_area(t) > 0.0));
    let total: f64 = m.triangles.iter().map(|&t| twice_area(t)).sum();
    let shoelace: i64 = (0..corners.len())
        .map(|k| {
            let ([x0, y0], [x1, y1]) = (corners[k], corners[(k + 1) % corners.len()]);
            x0 * y1 - x1 * y0
        })
        .sum();
    assert_eq!(total, shoelace as f64, "exact: integer corners");
    // Linear work is well under a second; a quadratic step would take minutes
    assert!(seconds < 10.0, "{seconds} s");
}

#[test]
fn obj_errors_name_the_line() {
    let cases: [(&str, &[u8], &[&str]); 9] = [
        (
            "uv-range",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/2\n",
            &["line 5", "texture coordinate 2", "1 are"],
        ),
        ("normal-range", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", &["line 4", "normal 1", "0 are"]),
        ("before-first", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", &["line 4", "vertex -4", "count back"]),
        ("slots", b"v 0 0 0\nvt 0 0\nvn 0 0 1\nf 1/1/1/1 1 1\n", &["line 4", "more than 3 indices"]),
        ("no-vertex", b"v 0 0 0\nvt 0 0\nf /1 /1 /1\n", &["line 3", "no vertex index"]),
        ("word", b"v 0 0 0\nf 1 1 x\n", &["line 2", "'x'", "whole number"]),
        ("short-vertex", b"v 0 0\n", &["line 1", "3, 4, 6 or 7 numbers", "not 2"]),
        ("normal", b"vn 0 1\n", &["line 1", "normal needs 3 numbers"]),
        // Continued lines count: the 9 is on the sixth line of the file
        ("continued", b"v 0 \\\n0 0\nv 1 0 0\nv 0 1 0\nf 1 2 \\\r\n 9\n", &["line 6", "vertex 9"]),
    ];
    for (test, contents, words) in cases {
        let text = load_err(test, contents);
        assert_contains(&text, words);
    }
}

#[test]
fn obj_mutations_never_panic() {
    let dir = Scratch::new("import-obj-fuzz");
    let files: Vec<String> = std::fs::read_dir(data(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|name| name.ends_with(".obj") || name.ends_with(".mtl"))
        .collect();
    for name in &files {
        std::fs::copy(data(name), dir.join(name)).unwrap();
    }
    let mut rng = Rng(0x0b1);
    let (mut ok, mut err) = (0, 0);
    for name in files.iter().filter(|name| name.ends_with(".obj")) {
        let original = std::fs::read(data(name)).unwrap();
        for round in 0..200 {
            let (bytes, _) = mutate_bytes(&mut rng, &original, b"0-+9 \t\r\n/\\.eE#\xff\xe9\x00");
            std::fs::write(dir.join(name), &bytes).unwrap();
            let path = dir.join(name);
            match std::panic::catch_unwind(|| load_path(&path)) {
                Ok(Ok(_)) => ok += 1,
                Ok(Err(e)) => {
                    assert!(!e.contains('\n'), "{name} round {round}: error spans lines: {e}");
                    err += 1;
                }
                Err(_) => panic!("{name} panicked (round {round}): {:?}", String::from_utf8_lossy(&bytes)),
            }
        }
        std::fs::write(dir.join(name), &original).unwrap();
    }
    // Each MTL file, mutated, read through one OBJ file that names it
    std::fs::write(dir.join("fuzz.obj"), "mtllib fuzz.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n").unwrap();
    for name in files.iter().filter(|name| name.ends_with(".mtl")) {
        let original = std::fs::read(data(name)).unwrap();
        for round in 0..200 {
            let (bytes, _) = mutate_bytes(&mut rng, &original, b"0-+9 \t\r\n/\\.eE#\xff\xe9\x00");
            std::fs::write(dir.join("fuzz.mtl"), &bytes).unwrap();
            let path = dir.join("fuzz.obj");
            match std::panic::catch_unwind(|| load_path(&path)) {
                Ok(Ok(_)) => ok += 1,
                Ok(Err(e)) => panic!("{name} round {round}: a broken MTL file is a warning, not an error: {e}"),
                Err(_) => panic!("{name} panicked (round {round}): {:?}", String::from_utf8_lossy(&bytes)),
            }
        }
    }
    assert!(ok > 0 && err > 0, "{ok} loaded, {err} refused");
}
