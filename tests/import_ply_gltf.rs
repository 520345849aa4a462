//! PLY and glTF files as real tools write them: headers with tool banners,
//! vertex colours, polygons and every list width (PLY); quantized
//! attributes, `COLOR_0`, several scenes, skins and morph targets, mesh
//! compression, glTF 1.0, emission, cameras and lights (glTF). Each case is
//! a small committed file under tests/data/meshes/ply/ or gltf/, written by
//! make_ply.py or make_gltf.py there.
//!
//! Warnings go to stderr, which a test cannot read from inside its own
//! process: [`warnings`] loads the file in a child run of this test binary
//! (the `load_in_child` test) and reads the child's stderr.

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DMat4, DQuat, DVec3, Vec2, Vec3};
use glint::math::srgb_to_linear;
use glint::mesh::gltf::{GltfLightKind, GltfProjection};
use glint::mesh::{self, LoadOptions, Mesh, MeshMaterial};
use glint::shared::Material;
use glint::testing::{mutate_bytes, Rng, Scratch};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes").join(name)
}

fn load(name: &str) -> Mesh {
    mesh::load(&data(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The error loading `name` gives, checked to be one line naming the file.
fn load_err(name: &str) -> String {
    match mesh::load(&data(name)) {
        Ok(m) => panic!("{name} loaded ({} triangles) but should fail", m.triangles.len()),
        Err(e) => {
            let text = e.to_string();
            assert!(!text.contains('\n'), "error spans lines: {text}");
            let file = Path::new(name).file_name().unwrap().to_str().unwrap();
            assert!(text.contains(file), "error does not name the file: {text}");
            text
        }
    }
}

fn assert_contains(text: &str, words: &[&str]) {
    for word in words {
        assert!(text.contains(word), "{text:?} does not mention {word:?}");
    }
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5 * (1.0 + b.length())
}

fn assert_close_all(actual: &[Vec3], expected: &[Vec3]) {
    assert_eq!(actual.len(), expected.len(), "{actual:?} against {expected:?}");
    for (i, (&a, &e)) in actual.iter().zip(expected).enumerate() {
        assert!(close(a, e), "element {i}: {a} is not {e}");
    }
}

/// The warnings `mesh::load` prints for `name`, each checked to be one
/// line naming the file.
fn warnings(name: &str) -> Vec<String> {
    let path = data(name);
    let exe = std::env::current_exe().unwrap();
    let output = Command::new(exe)
        .args(["load_in_child", "--exact", "--nocapture", "--test-threads=1"])
        .env("GLINT_LOAD_IN_CHILD", &path)
        .output()
        .unwrap();
    assert!(output.status.success(), "the child run failed: {}", String::from_utf8_lossy(&output.stderr));
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    let found: Vec<String> = stderr.lines().filter(|l| l.starts_with("warning: ")).map(str::to_string).collect();
    for line in &found {
        assert!(line.contains(&path.display().to_string()), "the warning does not name the file: {line}");
    }
    found
}

/// Loads the file `GLINT_LOAD_IN_CHILD` names, when [`warnings`] runs this
/// binary for it; nothing otherwise.
#[test]
fn load_in_child() {
    if let Some(path) = std::env::var_os("GLINT_LOAD_IN_CHILD") {
        mesh::load(Path::new(&path)).unwrap();
    }
}

/// Twice the signed area of a triangle seen from +z.
fn signed_area_z(m: &Mesh, [a, b, c]: [u32; 3]) -> f32 {
    let p = |i: u32| m.positions[i as usize];
    (p(b) - p(a)).cross(p(c) - p(a)).z
}

/// The sRGB decoding, written out here as an independent check.
fn srgb(x: f64) -> f32 {
    let linear = if x <= 0.04045 { x / 12.92 } else { ((x + 0.055) / 1.055).powf(2.4) };
    #[expect(clippy::cast_possible_truncation, reason = "compared in f32")]
    let linear = linear as f32;
    linear
}

#[test]
fn ply_nonstandard_header_line_is_a_warning() {
    let m = load("ply/nonstandard_header.ply");
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    let found = warnings("ply/nonstandard_header.ply");
    assert_eq!(found.len(), 1, "{found:?}");
    assert_contains(&found[0], &["line 4", "'Created by Meshlab'", "skipped", "and 2 more"]);
    assert!(!found[0].contains("obj_info"), "obj_info is standard: {}", found[0]);
}

#[test]
fn ply_uchar_vertex_colours() {
    let m = load("ply/uchar_colours.ply");
    assert_eq!(m.triangles.len(), 2);
    // sRGB bytes to linear; the alpha channel is not read
    let expected = [[255, 0, 0], [0, 128, 0], [0, 0, 64], [255, 255, 255]]
        .map(|c: [u8; 3]| Vec3::from(c.map(|v| srgb_to_linear(f64::from(v) / 255.0))));
    assert_eq!(m.colors, expected);
    assert!(close(m.colors[1], Vec3::new(0.0, srgb(128.0 / 255.0), 0.0)));
    assert!((m.colors[1].y - 0.215_861).abs() < 1e-5, "{}", m.colors[1].y);
    assert!((m.colors[2].z - 0.051_269).abs() < 1e-5, "{}", m.colors[2].z);
    assert_eq!(
        m.materials,
        vec![MeshMaterial {
            name: "vertex colours".to_string(),
            material: Material { color: Vec3::ONE, ..Material::default() },
            texture: None,
            vertex_colors: true,
        }]
    );
    assert_eq!(m.triangle_materials, vec![0, 0]);
}

#[test]
fn ply_ushort_diffuse_colours() {
    let m = load("ply/ushort_diffuse_colours.ply");
    let half = srgb(32768.0 / 65535.0);
    assert_close_all(&m.colors, &[Vec3::X, Vec3::new(0.0, half, 0.0), Vec3::Z]);
    assert_eq!(m.materials.len(), 1);
    assert!(m.materials[0].vertex_colors);
    assert_eq!(m.triangle_materials, vec![0]);
}

#[test]
fn ply_float_and_double_colours() {
    let m = load("ply/float_colours.ply");
    let expected =
        [Vec3::new(srgb(0.5), srgb(0.04), 1.0), Vec3::new(0.0, srgb(0.25), srgb(0.75)), Vec3::new(1.0, 1.0, 0.0)];
    assert_close_all(&m.colors, &expected);
    assert!((m.colors[0].x - 0.214_041).abs() < 1e-5);
    assert!((m.colors[0].y - 0.04 / 12.92).abs() < 1e-7, "0.04 is on the linear segment");
}

#[test]
fn ply_without_colours_keeps_no_materials() {
    let m = load("cube_ascii.ply");
    assert!(m.colors.is_empty(), "a lone 'red' property is not a colour");
    assert!(m.materials.is_empty() && m.triangle_materials.is_empty());
}

/// The concave pentagon (area 10) and the square beside it (area 1):
/// every triangle faces +z and together they cover 11.
fn assert_pentagon_and_square(m: &Mesh) {
    assert_eq!(m.triangles.len(), 5);
    for &t in &m.triangles {
        assert!(signed_area_z(m, t) > 0.0, "triangle {t:?} folds over");
    }
    let area: f32 = m.triangles.iter().map(|&t| signed_area_z(m, t) / 2.0).sum();
    assert!((area - 11.0).abs() < 1e-5, "{area}");
    // The fan from the first corner would have made (0, 2, 3), across the notch
    assert!(!m.triangles.iter().any(|t| [[0, 2, 3], [2, 3, 0], [3, 0, 2]].contains(t)));
}

#[test]
fn ply_quads_and_pentagons_triangulated() {
    let m = load("ply/quads_and_pentagons.ply");
    assert_pentagon_and_square(&m);
    assert!(m.triangles[3..].iter().all(|t| t.iter().all(|&i| i >= 5)), "the square's triangles come after");
}

#[test]
fn ply_faces_before_vertices_triangulated() {
    let early = load("ply/faces_before_vertices.ply");
    assert_pentagon_and_square(&early);
    assert_eq!(early.triangles, load("ply/quads_and_pentagons.ply").triangles);
}

#[test]
fn ply_every_list_index_width() {
    let types =
        ["char", "int8", "uchar", "uint8", "short", "int16", "ushort", "uint16", "int", "int32", "uint", "uint32"];
    let reference = load("ply/list_uchar_int32.ply");
    assert_eq!(reference.triangles.len(), 4, "a pentagon and a triangle");
    for &t in &reference.triangles {
        assert!(signed_area_z(&reference, t) > 0.0);
    }
    for (i, item) in types.iter().enumerate() {
        let count = types[(i + 5) % types.len()];
        let name = format!("ply/list_{count}_{item}.ply");
        let m = load(&name);
        assert_eq!(m, reference, "{name}");
    }
}

#[test]
fn ply_float_list_counts_and_indices_are_refused() {
    let text = load_err("ply/list_float_count.ply");
    assert_contains(&text, &["line 8", "'vertex_indices'", "count type 'float'", "integer type"]);
    let text = load_err("ply/list_float_index.ply");
    assert_contains(&text, &["line 8", "'vertex_index'", "index type 'double'", "integer type"]);
}

#[test]
fn gltf_mesh_quantization() {
    let m = load("gltf/quantization.gltf");
    // The node scales by 0.5 and moves by (1, 2, 3), undoing the quantization
    let node = |x: f32, y: f32, z: f32| Vec3::new(x, y, z) * 0.5 + Vec3::new(1.0, 2.0, 3.0);
    let expected = [
        // Unsigned shorts, not normalized
        node(0.0, 0.0, 0.0),
        node(1000.0, 0.0, 0.0),
        node(0.0, 1000.0, 0.0),
        // Normalized shorts: max(c / 32767, -1), so -32768 is -1 as -32767 is
        node(-1.0, 0.0, 0.0),
        node(1.0, 0.0, 0.0),
        node(0.0, 1.0, 0.0),
        // Bytes, not normalized
        node(-5.0, 0.0, 0.0),
        node(5.0, 0.0, 0.0),
        node(0.0, 5.0, 1.0),
        // Normalized unsigned bytes: c / 255
        node(0.0, 0.0, 0.0),
        node(1.0, 0.0, 0.0),
        node(0.0, 0.2, 0.0),
    ];
    assert_close_all(&m.positions, &expected);
    assert_eq!(warnings("gltf/quantization.gltf"), Vec::<String>::new());

    // Normalized bytes and shorts; -128 is -1
    assert_eq!(m.normals.len(), 12);
    assert!(close(m.normals[1], Vec3::new(0.0, -1.0, 1.0).normalize()), "{}", m.normals[1]);
    for i in [0, 2, 3, 4, 5, 6, 9] {
        assert!(close(m.normals[i], Vec3::Z), "normal {i}: {}", m.normals[i]);
    }

    #[expect(clippy::cast_possible_truncation, reason = "compared in f32")]
    let uv = |u: f64, v: f64| Vec2::new(u as f32, v as f32);
    let expected_uvs = [
        uv(0.0, 0.0),
        uv(1.0, 0.0),
        uv(0.0, 32768.0 / 65535.0),
        uv(0.0, 0.0),
        uv(2.0, 0.0),
        uv(0.0, 3.0),
        uv(-1.0, 0.0),
        uv(1.0, 0.0),
        uv(0.0, 64.0 / 127.0),
        uv(-2.0, 0.0),
        uv(7.0, 0.0),
        uv(0.0, 300.0),
    ];
    assert_eq!(m.uvs.len(), expected_uvs.len());
    for (i, (&a, &e)) in m.uvs.iter().zip(&expected_uvs).enumerate() {
        assert!((a - e).length() < 1e-6, "uv {i}: {a} is not {e}");
    }
}

#[test]
fn gltf_color_0() {
    let m = load("gltf/color_0.gltf");
    // Linear as stored (no sRGB decoding), alpha dropped; white where a primitive has none
    let expected = [
        Vec3::X,
        Vec3::Y,
        Vec3::Z,
        Vec3::ONE,
        Vec3::ONE,
        Vec3::ONE,
        Vec3::new(0.25, 0.5, 0.75),
        Vec3::ONE,
        Vec3::ZERO,
        Vec3::X,
        Vec3::Y,
        Vec3::Z,
    ];
    assert_eq!(m.positions.len(), 12);
    assert_eq!(m.colors, expected);
    assert_eq!(m.positions[6].z, 1.0, "the second node's mesh comes second");

    // Every material shows the vertex colours, tinted by its own colour
    assert_eq!(m.materials.len(), 2);
    assert!(m.materials.iter().all(|x| x.vertex_colors));
    assert_eq!((m.materials[0].name.as_str(), m.materials[0].material.color), ("tint", Vec3::new(1.0, 0.5, 0.25)));
    assert_eq!(m.materials[1].name, "default");
    assert_eq!(m.triangle_materials, vec![0, 1, 0, 0]);

    // Without COLOR_0, no colours and no material shows them
    let plain = load("hierarchy.gltf");
    assert!(plain.colors.is_empty());
    assert!(plain.materials.iter().all(|x| !x.vertex_colors));
}

#[test]
fn gltf_unknown_required_extension_is_named() {
    let dir = Scratch::new("import-required");
    let path = dir.join("volume.gltf");
    let text = std::fs::read_to_string(data("gltf/color_0.gltf")).unwrap();
    let text = text.replacen('{', r#"{"extensionsRequired": ["KHR_materials_volume"],"#, 1);
    std::fs::write(&path, text).unwrap();
    let error = mesh::load(&path).unwrap_err().to_string();
    assert!(!error.contains('\n'));
    assert_contains(
        &error,
        &["volume.gltf", "unsupported required extension 'KHR_materials_volume'", "KHR_mesh_quantization"],
    );
}

#[test]
fn gltf_emission_is_one_warning() {
    let m = load("gltf/emissive.gltf");
    assert_eq!(m.materials.len(), 3);
    let found = warnings("gltf/emissive.gltf");
    assert_eq!(found.len(), 1, "{found:?}");
    assert_contains(
        &found[0],
        &[
            "material 1 'lamp'",
            "emissiveFactor [1, 0.5, 0]",
            "KHR_materials_emissive_strength 4",
            "and 1 other material",
            "not render",
        ],
    );
}

#[test]
fn gltf_second_scene() {
    // Scene n holds node n (scene 2 also node 3); node i is moved 10 i along x
    let xs = |m: &Mesh| {
        let mut xs: Vec<f32> =
            m.positions.iter().map(|p| p.x).filter(|x| x.fract() == 0.0 && x % 10.0 == 0.0).collect();
        xs.sort_by(f32::total_cmp);
        xs.dedup();
        xs
    };
    let default = load("gltf/scenes.gltf");
    assert_eq!((default.positions.len(), xs(&default)), (3, vec![0.0]));

    let second = mesh::gltf::load_scene(&data("gltf/scenes.gltf"), Some(1)).unwrap();
    assert_eq!(xs(&second), vec![10.0]);
    let third = mesh::load_with(&data("gltf/scenes.gltf"), &LoadOptions { gltf_scene: Some(2) }).unwrap();
    assert_eq!((third.positions.len(), xs(&third)), (6, vec![20.0, 30.0]));

    let error = mesh::load_with(&data("gltf/scenes.gltf"), &LoadOptions { gltf_scene: Some(3) }).unwrap_err();
    let text = error.to_string();
    assert!(!text.contains('\n'));
    assert_contains(&text, &["scenes.gltf", "no scene 3", "the file has 3 scenes"]);

    // Without a default scene every scene's roots are imported, as before
    let all = load("gltf/scenes_without_default.gltf");
    assert_eq!((all.positions.len(), xs(&all)), (12, vec![0.0, 10.0, 20.0, 30.0]));
    let extras = mesh::gltf::load_extras(&data("gltf/scenes.gltf"), None).unwrap();
    assert_eq!(extras.scene_count, 3);
}

#[test]
fn gltf_skin_and_morph_bind_pose() {
    let m = load("gltf/skin_and_morph.gltf");
    // The base triangle (no morph displacement of 5 along z, no joint rotation), moved by each node
    let base = [Vec3::ZERO, Vec3::X, Vec3::Y];
    let expected: Vec<Vec3> = [Vec3::new(0.0, 0.0, -2.0), Vec3::new(3.0, 0.0, 0.0)]
        .iter()
        .flat_map(|&offset| base.map(|p| p + offset))
        .collect();
    assert_close_all(&m.positions, &expected);

    // One warning each for the file, though two nodes use the mesh
    let found = warnings("gltf/skin_and_morph.gltf");
    assert_eq!(found.len(), 2, "{found:?}");
    assert_eq!(found.iter().filter(|w| w.contains("morph targets") && w.contains("mesh 0")).count(), 1);
    assert_eq!(found.iter().filter(|w| w.contains("skins") && w.contains("bind pose")).count(), 1);
}

#[test]
fn gltf_draco_is_refused_with_advice() {
    for name in ["gltf/draco.gltf", "gltf/draco_with_fallback.gltf"] {
        let text = load_err(name);
        assert_contains(
            &text,
            &[
                "mesh 0 primitive 0",
                "KHR_draco_mesh_compression",
                "does not decode",
                "re-export it without mesh compression",
            ],
        );
    }
}

#[test]
fn gltf_meshopt_is_refused_with_advice() {
    let text = load_err("gltf/meshopt.gltf");
    assert_contains(
        &text,
        &["buffer view 0", "EXT_meshopt_compression", "re-export it without mesh compression", "gltfpack"],
    );
}

#[test]
fn gltf_1_0_is_refused() {
    for name in ["gltf/version_1.gltf", "gltf/version_1_without_asset.gltf", "gltf/version_1.glb"] {
        let text = load_err(name);
        assert_contains(&text, &["glTF 1.0 is not supported; convert it to glTF 2.0 (e.g. ", "gltf-pipeline"]);
        assert!(!text.contains("invalid type"), "a serde message: {text}");
    }
    assert_contains(&load_err("gltf/version_1.glb"), &["binary glTF version 1"]);
    let extras = mesh::gltf::load_extras(&data("gltf/version_1.gltf"), None).unwrap_err();
    assert_contains(&extras.to_string(), &["glTF 1.0 is not supported"]);
}

/// Whether two matrices agree to 1e-6 in every entry.
fn mat_close(a: DMat4, b: DMat4) -> bool {
    a.to_cols_array().iter().zip(b.to_cols_array()).all(|(x, y)| (x - y).abs() < 1e-6)
}

fn dclose(a: DVec3, b: DVec3) -> bool {
    (a - b).length() < 1e-6
}

#[test]
fn gltf_cameras_and_lights() {
    let path = data("gltf/cameras_and_lights.gltf");
    let extras = mesh::gltf::load_extras(&path, None).unwrap();
    assert_eq!(extras.scene_count, 2);

    // Cameras in traversal order, under the rig at z = 10
    let rig = DMat4::from_translation(DVec3::new(0.0, 0.0, 10.0));
    assert_eq!(extras.cameras.len(), 2);
    let front = &extras.cameras[0];
    assert_eq!(front.name, "main");
    assert_eq!(front.projection, GltfProjection::Perspective { yfov: f64::from(0.75f32), aspect_ratio: Some(1.5) });
    let turned = rig * DMat4::from_quat(DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2));
    assert!(mat_close(front.world_from_camera, turned), "{:?}", front.world_from_camera);
    // Looking down its -z, which the quarter turn about y takes to -x
    assert!(dclose(front.world_from_camera.transform_vector3(DVec3::NEG_Z), DVec3::NEG_X));

    let top = &extras.cameras[1];
    assert_eq!(top.name, "top view", "a camera without a name takes its node's");
    assert_eq!(top.projection, GltfProjection::Orthographic { xmag: 2.0, ymag: 1.5 });
    assert!(dclose(top.world_from_camera.transform_point3(DVec3::ZERO), DVec3::new(0.0, 5.0, 10.0)));
    assert!(dclose(top.world_from_camera.transform_vector3(DVec3::NEG_Z), DVec3::NEG_Y), "looking down");
    assert!(dclose(top.world_from_camera.transform_vector3(DVec3::Y), DVec3::NEG_Z), "up is -z");

    // Lights: position at the node's origin, direction its -z (normalised)
    assert_eq!(extras.lights.len(), 3);
    let bulb = &extras.lights[0];
    assert_eq!((bulb.name.as_str(), &bulb.kind), ("bulb", &GltfLightKind::Point));
    assert_eq!((bulb.color, bulb.intensity, bulb.range), (DVec3::new(1.0, 0.5, 0.25), 20.0, Some(10.0)));
    assert!(dclose(bulb.position, DVec3::new(1.0, 2.0, 3.0)));

    let spot = &extras.lights[1];
    assert_eq!(spot.name, "spot node");
    assert_eq!(spot.kind, GltfLightKind::Spot { inner_cone_angle: 0.25, outer_cone_angle: 0.5 });
    assert_eq!((spot.color, spot.intensity, spot.range), (DVec3::ONE, 5.0, None), "glTF's defaults");
    assert!(dclose(spot.position, DVec3::new(0.0, -3.0, 0.0)));
    assert!(dclose(spot.direction, DVec3::Y), "{}", spot.direction);

    let sun = &extras.lights[2];
    assert_eq!((sun.name.as_str(), &sun.kind, sun.intensity), ("sun", &GltfLightKind::Directional, 3.0));
    // 60 degrees about -x, and a scale of 2 that the normalisation removes
    let (sin, cos) = 60f64.to_radians().sin_cos();
    assert!(dclose(sun.direction, DVec3::new(0.0, -sin, -cos)), "{}", sun.direction);

    // The second scene has only the bulb
    let second = mesh::gltf::load_extras(&path, Some(1)).unwrap();
    assert_eq!((second.cameras.len(), second.lights.len()), (0, 1));
    assert_eq!(second.lights[0], *bulb);
    let text = mesh::gltf::load_extras(&path, Some(2)).unwrap_err().to_string();
    assert_contains(&text, &["cameras_and_lights.gltf", "no scene 2", "the file has 2 scenes"]);

    // The mesh loads though the file requires KHR_lights_punctual
    assert_eq!(load("gltf/cameras_and_lights.gltf").triangles.len(), 1);
}

#[test]
fn mutated_cases_never_panic() {
    let dir = Scratch::new("import-ply-gltf-fuzz");
    let cases = [
        "ply/uchar_colours.ply",
        "ply/ushort_diffuse_colours.ply",
        "ply/faces_before_vertices.ply",
        "ply/list_short_uint32.ply",
        "gltf/quantization.gltf",
        "gltf/color_0.gltf",
        "gltf/skin_and_morph.gltf",
        "gltf/cameras_and_lights.gltf",
        "gltf/version_1.glb",
    ];
    let mut rng = Rng(7);
    let (mut ok, mut refused) = (0, 0);
    for case in cases {
        let original = std::fs::read(data(case)).unwrap();
        let path = dir.join(Path::new(case).file_name().unwrap());
        for round in 0..300 {
            let (bytes, change) = mutate_bytes(&mut rng, &original, b"0-9 \n.e{}[]\"\xff\x00\x80");
            let _ = std::fs::remove_file(&path);
            std::fs::write(&path, &bytes).unwrap();
            let outcome = std::panic::catch_unwind(|| {
                let extras = match path.extension().and_then(|e| e.to_str()) {
                    Some("ply") => Ok(()),
                    _ => mesh::gltf::load_extras(&path, None).map(|_| ()),
                };
                (mesh::load(&path), extras)
            });
            let Ok((loaded, extras)) = outcome else {
                panic!("{case} panicked (round {round}: {change})");
            };
            for result in [loaded.map(|_| ()), extras] {
                match result {
                    Ok(()) => ok += 1,
                    Err(e) => {
                        assert!(!e.to_string().contains('\n'), "{case} ({change}): error spans lines: {e}");
                        refused += 1;
                    }
                }
            }
        }
    }
    // Both outcomes occur: the mutations neither all break nor all miss the parsers
    assert!(ok > 0 && refused > 0, "{ok} loaded, {refused} refused");
}
