//! Mesh import: each format against small committed files
//! (tests/data/meshes/, written by make_meshes.py there), broken files and
//! their messages, a no-panic mutation test, and the procedural generators.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::Vec3;
use glint::mesh::{self, generate, Mesh};
use glint::testing::{mutate_bytes, Rng, Scratch};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/meshes").join(name)
}

/// Writes a file as a new one: overwriting in place (truncation) makes ext4
/// flush the old blocks, about 3 ms a file, which would dominate the
/// mutation test.
fn rewrite(path: &Path, contents: &[u8]) {
    let _ = std::fs::remove_file(path);
    std::fs::write(path, contents).unwrap();
}

/// Writes `contents` to `name` in a temporary directory and loads it.
fn load_bytes(test: &str, name: &str, contents: &[u8]) -> Result<Mesh, mesh::MeshError> {
    let dir = Scratch::new(&format!("import-{test}"));
    let path = dir.join(name);
    rewrite(&path, contents);
    mesh::load(&path)
}

fn load_err(test: &str, name: &str, contents: &[u8]) -> String {
    match load_bytes(test, name, contents) {
        Ok(m) => panic!("{name} loaded ({} triangles) but should fail", m.triangles.len()),
        Err(e) => {
            let text = e.to_string();
            assert!(!text.contains('\n'), "error spans lines: {text}");
            assert!(text.contains(name), "error does not name the file: {text}");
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
    (a - b).length() < 1e-5
}

/// Unnormalised geometric normal of a triangle from its winding.
fn face_normal(m: &Mesh, t: [u32; 3]) -> Vec3 {
    let p = |i: u32| m.positions[i as usize];
    (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]))
}

/// Every triangle's winding agrees with its vertex normals.
fn assert_winding_matches_normals(m: &Mesh) {
    assert_eq!(m.normals.len(), m.positions.len());
    for &t in &m.triangles {
        let n: Vec3 = t.iter().map(|&i| m.normals[i as usize]).sum();
        assert!(face_normal(m, t).dot(n) > 0.0, "triangle {t:?} winds against its normals");
    }
}

#[test]
fn obj_cube_with_mtl_maps_materials() {
    let m = mesh::load(&data("cube.obj")).unwrap();
    assert_eq!(m.triangles.len(), 12, "six quads, fan-triangulated");
    assert_eq!(m.positions.len(), 24, "one vertex per position/uv/normal combination");
    assert_eq!(m.bounds(), (Vec3::splat(-1.0), Vec3::splat(1.0)));
    assert_eq!(m.uvs.len(), 24);
    assert_winding_matches_normals(&m);
    for (&t, &material) in m.triangles.iter().zip(&m.triangle_materials) {
        // Outward faces, and the material of the half they are in
        let centre: Vec3 = t.iter().map(|&i| m.positions[i as usize]).sum::<Vec3>() / 3.0;
        assert!(face_normal(&m, t).dot(centre) > 0.0);
        let name = &m.materials[material as usize].name;
        assert_eq!(name, if centre.z < -0.5 || centre.z > 0.5 || centre.y < -0.5 { "red" } else { "glass" });
    }

    let red = m.materials.iter().find(|x| x.name == "red").unwrap();
    assert_eq!(red.material.color, Vec3::new(0.8, 0.1, 0.1));
    assert_eq!(red.material.specular, 0.6, "largest channel of Ks");
    assert_eq!(red.material.shininess, 80.0);
    assert_eq!(red.material.reflection, 0.6, "illum 3 reflects by Ks");
    assert_eq!(red.material.transparency, 0.0);
    assert_eq!(red.texture.as_ref().map(|t| t.reference.as_str()), Some("red.png"));
    let glass = m.materials.iter().find(|x| x.name == "glass").unwrap();
    assert!((glass.material.transparency - 0.75).abs() < 1e-6, "1 - d");
    assert_eq!(glass.material.ior, 1.45);
    assert_eq!(glass.material.reflection, 0.0, "illum 2 does not reflect");
    assert_eq!(glass.texture, None);
}

#[test]
fn obj_polygon_missing_mtl_and_degenerate() {
    let m = mesh::load(&data("pentagon.obj")).unwrap();
    // Pentagon: 3 triangles; `f 1 1 2` dropped; `f -5 -3 -1` is (1, 3, 5)
    assert_eq!(m.triangles.len(), 4);
    assert_eq!(m.dropped_degenerate, 1);
    assert!(m.normals.is_empty() && m.uvs.is_empty());
    assert!(m.triangle_materials.is_empty(), "the missing MTL leaves every face on the default material");
    let corner = |k: u32| {
        let a = std::f32::consts::TAU * k as f32 / 5.0;
        Vec3::new(a.cos(), a.sin(), 0.0)
    };
    for (slot, k) in [0, 2, 4].into_iter().enumerate() {
        assert!(close(m.positions[m.triangles[3][slot] as usize], corner(k)), "relative indices");
    }
}

#[test]
fn obj_errors_name_line_and_index() {
    let text = load_err("obj-range", "range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    assert_contains(&text, &["line 4", "vertex 9", "3"]);
    let text = load_err("obj-zero", "zero.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    assert_contains(&text, &["line 4", "vertex 0"]);
    let text = load_err("obj-parse", "parse.obj", b"v 0 0 0\nv 1 zero 0\n");
    assert_contains(&text, &["line 2", "position"]);
    let text = load_err("obj-nan", "nan.obj", b"v 0 0 0\nv 1 0 0\nv NaN 1 0\nf 1 2 3\n");
    assert_contains(&text, &["vertex 2", "not finite"]);
    let text = load_err("obj-empty", "empty.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    assert_contains(&text, &["empty", "1 degenerate"]);
}

#[test]
fn gltf_hierarchy_composes_node_transforms() {
    let m = mesh::load(&data("hierarchy.gltf")).unwrap();
    // Node 0 (translate (10,0,0), scale 2) over node 1 (90 degrees about z):
    // p -> 2 Rz(p) + (10,0,0). Node 2 mirrors x and moves 5 along z. Node 3
    // is only in the second scene, which is not the default.
    let expected = [
        Vec3::new(10.0, 0.0, 0.0),
        Vec3::new(10.0, 2.0, 0.0),
        Vec3::new(8.0, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 5.0),
        Vec3::new(-1.0, 0.0, 5.0),
        Vec3::new(0.0, 1.0, 5.0),
    ];
    assert_eq!(m.positions.len(), 6);
    for e in expected {
        assert!(m.positions.iter().any(|&p| close(p, e)), "no vertex at {e} in {:?}", m.positions);
    }
    assert_eq!(m.triangles.len(), 2);
    for n in &m.normals {
        assert!(close(*n, Vec3::Z), "normal {n}");
    }
    // The mirrored copy's winding is reversed so it still faces its normal
    assert_winding_matches_normals(&m);
    assert_eq!(m.uvs.len(), 6);

    assert_eq!(m.materials.len(), 1);
    assert_eq!(m.triangle_materials, vec![0, 0]);
    let blue = &m.materials[0];
    assert_eq!(blue.name, "blue glass");
    assert_eq!(blue.material.color, Vec3::new(0.2, 0.4, 0.6));
    assert_eq!(blue.material.transparency, 0.9, "KHR_materials_transmission");
    assert_eq!(blue.material.ior, 1.33, "KHR_materials_ior");
    assert_eq!(blue.material.reflection, 1.0, "smooth metal is a mirror");
    assert_eq!(blue.material.diffuse, 0.0, "metals have no diffuse term");
    let texture = blue.texture.as_ref().unwrap();
    assert_eq!(texture.reference, "blue.png");
    assert_eq!(texture.embedded, None);
    // glTF's v runs down the image: v' = 1 - v
    assert_eq!(texture.uv_transform, [[1.0, 0.0, 0.0], [0.0, -1.0, 1.0]]);
}

#[test]
fn gltf_textures_keep_their_embedded_image_and_coordinate_map() {
    let m = mesh::load(&data("textured_quad.glb")).unwrap();
    let texture = m.materials[0].texture.as_ref().expect("the base colour texture");
    assert_eq!(texture.reference, "#image0");
    let png = texture.embedded.as_deref().expect("the image in the binary chunk");
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    // KHR_texture_transform (scale 2, offset [0.25, 0]), then v' = 1 - v
    assert_eq!(texture.uv_transform, [[2.0, 0.0, 0.25], [0.0, -2.0, 1.0]]);
    assert!(texture.nearest, "magFilter NEAREST");
    assert_eq!(texture.wrap, mesh::TextureWrap::Repeat);
    assert_eq!(m.uvs.len(), 4);
}

#[test]
fn glb_matches_gltf() {
    let text = mesh::load(&data("hierarchy.gltf")).unwrap();
    let binary = mesh::load(&data("hierarchy.glb")).unwrap();
    assert_eq!(text, binary);
}

#[test]
fn gltf_missing_buffer_names_uri() {
    let text = mesh::load(&data("missing_bin.gltf")).unwrap_err().to_string();
    assert_contains(&text, &["missing_bin.gltf", "absent.bin", "buffer 0"]);
    assert!(!text.contains('\n'));
}

/// hierarchy.gltf with `edit` applied to its text, written with its buffer
/// (`bin_edit` applied) into a temporary directory, then loaded.
fn load_edited_gltf(
    test: &str,
    edit: impl Fn(String) -> String,
    bin_edit: impl Fn(&mut Vec<u8>),
) -> Result<Mesh, mesh::MeshError> {
    let dir = Scratch::new(&format!("import-{test}"));
    let mut bin = std::fs::read(data("hierarchy.bin")).unwrap();
    bin_edit(&mut bin);
    rewrite(&dir.join("hierarchy.bin"), &bin);
    let text = edit(std::fs::read_to_string(data("hierarchy.gltf")).unwrap());
    rewrite(&dir.join("edited.gltf"), text.as_bytes());
    mesh::load(&dir.join("edited.gltf"))
}

#[test]
fn gltf_modes_and_errors() {
    // A strip's odd triangles swap their first two corners: with indices
    // 0 1 2 0 the second triangle is the first one reversed
    let strip = load_edited_gltf(
        "gltf-strip",
        |t| {
            t.replace("\"indices\": 3,", "\"indices\": 3, \"mode\": 5,")
                .replace("\"byteLength\": 6", "\"byteLength\": 8")
                .replace("\"componentType\": 5123,\n   \"count\": 3", "\"componentType\": 5123,\n   \"count\": 4")
        },
        |_| {},
    )
    .unwrap();
    assert_eq!(strip.triangles.len(), 4, "two triangles at each of two nodes");
    let [a, b, c] = strip.triangles[0];
    assert!(
        strip.triangles.contains(&[b, a, c])
            || strip.triangles.contains(&[a, c, b])
            || strip.triangles.contains(&[c, b, a])
    );

    // Points are skipped, leaving nothing
    let points =
        load_edited_gltf("gltf-points", |t| t.replace("\"indices\": 3,", "\"indices\": 3, \"mode\": 0,"), |_| {});
    assert_contains(&points.unwrap_err().to_string(), &["empty"]);

    // An index past the vertices names the mesh, the primitive and the index
    let range = load_edited_gltf("gltf-range", |t| t, |bin| bin[98] = 7);
    assert_contains(&range.unwrap_err().to_string(), &["mesh 0 primitive 0", "index 7", "3 vertices"]);

    // A POSITION accessor that does not exist (the gltf crate's own validation would panic)
    let missing = load_edited_gltf("gltf-accessor", |t| t.replace("\"POSITION\": 0", "\"POSITION\": 9"), |_| {});
    assert_contains(&missing.unwrap_err().to_string(), &["mesh 0 primitive 0", "accessor 9"]);

    // A NaN position names the vertex
    let nan = load_edited_gltf("gltf-nan", |t| t, |bin| bin[4..8].copy_from_slice(&f32::NAN.to_le_bytes()));
    assert_contains(&nan.unwrap_err().to_string(), &["not finite"]);

    // A short buffer, and a truncated document
    let short = load_edited_gltf("gltf-short", |t| t, |bin| bin.truncate(52));
    assert_contains(&short.unwrap_err().to_string(), &["buffer 0", "52 bytes", "104"]);
    let cut = load_edited_gltf("gltf-cut", |t| t[..t.len() / 2].to_string(), |_| {});
    assert_contains(&cut.unwrap_err().to_string(), &["cannot parse glTF"]);
    let glb = std::fs::read(data("hierarchy.glb")).unwrap();
    let text = load_err("glb-cut", "cut.GLB", &glb[..glb.len() - 20]);
    assert!(text.contains("glTF") || text.contains("buffer"), "{text}");

    // An extension glint does not know, required by the file
    let required = load_edited_gltf(
        "gltf-required",
        |t| {
            t.replace(
                "\"extensionsUsed\"",
                "\"extensionsRequired\": [\"KHR_draco_mesh_compression\"], \"extensionsUsed\"",
            )
        },
        |_| {},
    );
    let text = required.unwrap_err().to_string();
    assert!(text.contains("KHR_draco_mesh_compression"), "{text}");
}

#[test]
fn ply_stanford_bunny_header() {
    // The header of bun_zipper.ply, with a tetrahedron for its body
    let text = "ply\nformat ascii 1.0\ncomment zipper output\nelement vertex 4\nproperty float x\nproperty float y\n\
                property float z\nproperty float confidence\nproperty float intensity\nelement face 4\n\
                property list uchar int vertex_indices\nend_header\n\
                0 0 0 1 0.5\n1 0 0 1 0.5\n0 1 0 1 0.5\n0 0 1 1 0.5\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
    let m = load_bytes("bunny", "bun_zipper.PLY", text.as_bytes()).unwrap();
    assert_eq!((m.positions.len(), m.triangles.len()), (4, 4));
    assert!(m.normals.is_empty() && m.uvs.is_empty());
    assert_closed(&m);
}

#[test]
fn ply_formats_agree() {
    let ascii = mesh::load(&data("cube_ascii.ply")).unwrap();
    let little = mesh::load(&data("cube_le.ply")).unwrap();
    let big = mesh::load(&data("cube_be.ply")).unwrap();
    assert_eq!(ascii, little);
    assert_eq!(little, big);

    // Extra properties and elements skipped, quads fan-triangulated
    assert_eq!(ascii.positions.len(), 8);
    assert_eq!(ascii.triangles.len(), 12);
    assert_eq!(ascii.bounds(), (Vec3::splat(-1.0), Vec3::splat(1.0)));
    assert_winding_matches_normals(&ascii);
    for (p, n) in ascii.positions.iter().zip(&ascii.normals) {
        assert!(close(*n, p.normalize()), "corner normal {n} at {p}");
    }
    for (p, uv) in ascii.positions.iter().zip(&ascii.uvs) {
        assert_eq!((uv.x, uv.y), ((p.x + 1.0) / 2.0, (p.y + 1.0) / 2.0));
    }
    assert!(ascii.materials.is_empty() && ascii.triangle_materials.is_empty());
}

/// A PLY ascii file with the given vertex lines and face lines.
fn ply_ascii(vertices: &[&str], faces: &[&str]) -> Vec<u8> {
    let mut text = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
         element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        vertices.len(),
        faces.len()
    );
    for line in vertices.iter().chain(faces) {
        text.push_str(line);
        text.push('\n');
    }
    text.into_bytes()
}

#[test]
fn ply_broken_files() {
    let cube = std::fs::read(data("cube_le.ply")).unwrap();
    for cut in [cube.len() - 1, cube.len() - 40, cube.len() / 2 + 100] {
        let text = load_err("ply-cut", "cut.ply", &cube[..cut]);
        assert_contains(&text, &["truncated", "element"]);
    }
    let text = load_err("ply-header", "header.ply", &cube[..100]);
    assert_contains(&text, &["truncated header"]);

    let text = load_err("ply-range", "range.ply", &ply_ascii(&["0 0 0", "1 0 0", "0 1 0"], &["3 0 1 2", "3 0 1 8"]));
    assert_contains(&text, &["face 1", "vertex 8", "3 vertices"]);
    let text = load_err("ply-nan", "nan.ply", &ply_ascii(&["0 0 0", "nan 0 0", "0 1 0"], &["3 0 1 2"]));
    assert_contains(&text, &["vertex 1", "not finite"]);
    let text = load_err("ply-word", "word.ply", &ply_ascii(&["0 0 0", "1 zero 0", "0 1 0"], &["3 0 1 2"]));
    assert_contains(&text, &["line 11", "zero", "item 1", "property 'y'"]);

    let middle =
        String::from_utf8(ply_ascii(&["0 0 0"], &[])).unwrap().replace("ascii 1.0", "binary_middle_endian 1.0");
    let text = load_err("ply-format", "format.ply", middle.as_bytes());
    assert_contains(&text, &["unsupported PLY format", "binary_middle_endian", "line 2"]);

    let text = load_err("ply-empty", "empty.ply", &ply_ascii(&["0 0 0", "1 0 0", "2 0 0"], &["3 0 1 2", "2 0 1"]));
    assert_contains(&text, &["empty", "2 degenerate"]);
    let text = load_err("ply-points", "points.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n");
    assert_contains(&text, &["no 'face' element"]);
    let text = load_err("ext", "model.stl", b"solid x\n");
    assert_contains(&text, &["unsupported mesh format", ".obj", ".gltf", ".glb", ".ply"]);
}

#[test]
fn degenerates_dropped_and_bad_normals_dropped() {
    let vertices = ["0 0 0", "1 0 0", "1 1 0", "0 1 0", "2 0 0"];
    // A quad (2 triangles), a repeated index, a zero-area sliver (0, 1, 4 are collinear)
    let m = load_bytes("ply-degenerate", "d.ply", &ply_ascii(&vertices, &["4 0 1 2 3", "3 0 0 1", "3 0 1 4"])).unwrap();
    assert_eq!(m.triangles.len(), 2);
    assert_eq!(m.dropped_degenerate, 2);

    // A zero normal drops all normals rather than shading with garbage
    let ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
               property float nx\nproperty float ny\nproperty float nz\nelement face 1\n\
               property list uchar uint vertex_index\nend_header\n0 0 0 0 0 1\n1 0 0 0 0 0\n0 1 0 0 0 1\n3 0 1 2\n";
    let m = load_bytes("ply-normals", "n.ply", ply.as_bytes()).unwrap();
    assert!(m.normals.is_empty());
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
}

#[test]
fn mutated_files_never_panic() {
    let dir = Scratch::new("import-fuzz");
    // Companion files travel along so the mutated file still finds them
    for name in ["cube.obj", "cube.mtl", "hierarchy.gltf", "hierarchy.bin"] {
        rewrite(&dir.join(name), &std::fs::read(data(name)).unwrap());
    }
    let targets = [
        "cube.obj",
        "cube.mtl",
        "pentagon.obj",
        "cube_ascii.ply",
        "cube_le.ply",
        "cube_be.ply",
        "hierarchy.gltf",
        "hierarchy.bin",
        "hierarchy.glb",
    ];
    let mut rng = Rng(0x9e37_79b9);
    let (mut ok, mut err) = (0, 0);
    for file in targets {
        let original = std::fs::read(data(file)).unwrap();
        // A mutated companion is loaded through the file that names it
        let loaded = match file {
            "cube.mtl" => "cube.obj",
            "hierarchy.bin" => "hierarchy.gltf",
            other => other,
        };
        for round in 0..1000 {
            let (bytes, change) = mutate_bytes(&mut rng, &original, b"0-9 \n/.e\xff\x00\x7f\x80");
            rewrite(&dir.join(file), &bytes);
            let path = dir.join(loaded);
            match std::panic::catch_unwind(|| mesh::load(&path)) {
                Ok(Ok(_)) => ok += 1,
                Ok(Err(e)) => {
                    assert!(!e.to_string().contains('\n'), "{file} ({change}): error spans lines: {e}");
                    err += 1
                }
                Err(_) => panic!("loading {loaded} panicked with {file} mutated (round {round}: {change})"),
            }
        }
        rewrite(&dir.join(file), &original);
    }
    // Both outcomes occur: the mutations neither all break nor all miss the parsers
    assert!(ok > 0 && err > 0, "{ok} loaded, {err} refused");
}

/// Welds vertices by exact position and counts each directed edge: a closed,
/// consistently oriented surface has every directed edge once and its
/// reverse once.
fn assert_closed(m: &Mesh) {
    let mut ids = HashMap::new();
    let weld: Vec<usize> = m
        .positions
        .iter()
        .map(|p| {
            let n = ids.len();
            *ids.entry(p.to_array().map(f32::to_bits)).or_insert(n)
        })
        .collect();
    let mut edges: HashMap<(usize, usize), u32> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            *edges.entry((weld[t[k] as usize], weld[t[(k + 1) % 3] as usize])).or_default() += 1;
        }
    }
    for (&(a, b), &count) in &edges {
        assert_eq!(count, 1, "directed edge {a}->{b} used {count} times");
        assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} is on the boundary");
    }
}

#[test]
fn sphere_is_closed_with_outward_unit_normals() {
    for n in [1_000, 10_000, 100_000] {
        let m = generate::uv_sphere_with_triangles(n, 0.1);
        let error = (m.triangles.len() as f64 - n as f64).abs() / n as f64;
        assert!(error < 0.05, "{} triangles for {n}", m.triangles.len());
    }
    let m = generate::uv_sphere(24, 12, 0.15);
    assert_eq!(m.triangles.len(), 2 * 24 * 11);
    assert_closed(&m);
    assert_winding_matches_normals(&m);
    for (p, n) in m.positions.iter().zip(&m.normals) {
        assert!((n.length() - 1.0).abs() < 1e-5);
        assert!(n.dot(*p) > 0.0, "inward normal {n} at {p}");
        assert!((p.length() - 1.0).abs() <= 0.15 + 1e-5);
    }
    // Without bumps the analytic normal is the position
    let plain = generate::uv_sphere(16, 8, 0.0);
    for (p, n) in plain.positions.iter().zip(&plain.normals) {
        assert!(close(*p, *n));
    }
    let mut copy = m.clone();
    copy.validate().unwrap();
    assert_eq!(copy.dropped_degenerate, 0);
    assert!(copy.triangles == m.triangles && copy.positions == m.positions, "already valid");
    assert!(generate::uv_sphere(24, 12, 0.15) == m, "deterministic");
}

#[test]
fn torus_is_closed_with_outward_unit_normals() {
    let (major, minor) = (2.0, 0.5);
    let m = generate::torus(32, 12, major, minor);
    assert_eq!(m.triangles.len(), 2 * 32 * 12);
    assert_closed(&m);
    assert_winding_matches_normals(&m);
    for (p, n) in m.positions.iter().zip(&m.normals) {
        assert!((n.length() - 1.0).abs() < 1e-5);
        let tube_centre = Vec3::new(p.x, 0.0, p.z).normalize() * major;
        assert!(close(*p - tube_centre, *n * minor), "normal {n} at {p}");
    }
    let (lo, hi) = m.bounds();
    assert!(close(hi, Vec3::new(2.5, 0.5, 2.5)) && close(lo, -hi));
}

#[test]
fn height_field_faces_up() {
    let m = generate::height_field(40, 7);
    assert_eq!(m.triangles.len(), 2 * 40 * 40);
    assert_eq!(m.positions.len(), 41 * 41);
    assert_winding_matches_normals(&m);
    for &t in &m.triangles {
        assert!(face_normal(&m, t).y > 0.0);
    }
    let (lo, hi) = m.bounds();
    assert_eq!((lo.x, lo.z, hi.x, hi.z), (-1.0, -1.0, 1.0, 1.0));
    assert!(hi.y > lo.y, "the field is not flat");
    assert!(m == generate::height_field(40, 7), "same seed, same field");
    assert!(m.positions != generate::height_field(40, 8).positions, "the seed matters");
}

#[test]
fn written_obj_loads_back() {
    let m = generate::torus(24, 10, 1.0, 0.3);
    let dir = Scratch::new("import-write");
    let path = dir.join("torus.obj");
    generate::write_obj(&m, &path).unwrap();
    let loaded = mesh::load(&path).unwrap();
    assert_eq!(loaded.triangles.len(), m.triangles.len());
    assert_eq!(loaded.positions.len(), m.positions.len());
    // Same vertices in first-use order: f32 Display round-trips exactly
    for (&a, &b) in m.triangles.iter().zip(&loaded.triangles) {
        for k in 0..3 {
            assert_eq!(m.positions[a[k] as usize], loaded.positions[b[k] as usize]);
            assert_eq!(m.uvs[a[k] as usize], loaded.uvs[b[k] as usize]);
            assert!(close(m.normals[a[k] as usize], loaded.normals[b[k] as usize]));
        }
    }
}

/// CPU time of this process (user + system) from /proc, in seconds; NaN
/// where /proc is not there. Wall time alone misleads on a shared machine.
fn process_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return f64::NAN };
    // Fields after the parenthesised command name; utime and stime are the 12th and 13th
    let fields: Vec<&str> = stat.rsplit(')').next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (ticks(11) + ticks(12)) / 100.0
}

/// Generation and OBJ load times; run with
/// `cargo test --test import -- --ignored --nocapture`.
#[test]
#[ignore]
fn bench_generate_and_load() {
    for n in [1_000, 10_000, 100_000, 1_000_000] {
        let start = std::time::Instant::now();
        let m = generate::uv_sphere_with_triangles(n, 0.05);
        let generated = start.elapsed();
        println!("uv_sphere {n:>8}: {} triangles in {:.1} ms", m.triangles.len(), generated.as_secs_f64() * 1e3);
        if n == 1_000_000 {
            let dir = Scratch::new("import-bench");
            let path = dir.join("sphere.obj");
            generate::write_obj(&m, &path).unwrap();
            let size = std::fs::metadata(&path).unwrap().len();
            let (start, cpu_start) = (std::time::Instant::now(), process_cpu_seconds());
            let loaded = mesh::load(&path).unwrap();
            let load = start.elapsed();
            println!(
                "load OBJ ({:.0} MB, {} triangles): {:.0} ms wall, {:.0} ms CPU (all threads)",
                size as f64 / 1e6,
                loaded.triangles.len(),
                load.as_secs_f64() * 1e3,
                (process_cpu_seconds() - cpu_start) * 1e3
            );
            assert_eq!(loaded.triangles.len(), m.triangles.len());

            // The same mesh as binary PLY, the layout pbrt-v4 writes
            let mut ply = format!(
                "ply\nformat binary_little_endian 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
                 property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float u\n\
                 property float v\nelement face {}\nproperty list uint8 int vertex_indices\nend_header\n",
                m.positions.len(),
                m.triangles.len()
            )
            .into_bytes();
            for ((p, n), uv) in m.positions.iter().zip(&m.normals).zip(&m.uvs) {
                for value in [p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y] {
                    ply.extend_from_slice(&value.to_le_bytes());
                }
            }
            for t in &m.triangles {
                ply.push(3);
                t.iter().for_each(|&i| ply.extend_from_slice(&i32::try_from(i).unwrap().to_le_bytes()));
            }
            let path = dir.join("sphere.ply");
            rewrite(&path, &ply);
            let (start, cpu_start) = (std::time::Instant::now(), process_cpu_seconds());
            let loaded = mesh::load(&path).unwrap();
            println!(
                "load binary PLY ({:.0} MB): {:.0} ms wall, {:.0} ms CPU",
                ply.len() as f64 / 1e6,
                start.elapsed().as_secs_f64() * 1e3,
                (process_cpu_seconds() - cpu_start) * 1e3
            );
            assert_eq!(loaded.triangles, m.triangles);

            // And as a binary glTF: positions, normals and uvs, u32 indices
            let path = dir.join("sphere.glb");
            let glb = write_glb(&m);
            rewrite(&path, &glb);
            let (start, cpu_start) = (std::time::Instant::now(), process_cpu_seconds());
            let loaded = mesh::load(&path).unwrap();
            println!(
                "load GLB ({:.0} MB): {:.0} ms wall, {:.0} ms CPU",
                glb.len() as f64 / 1e6,
                start.elapsed().as_secs_f64() * 1e3,
                (process_cpu_seconds() - cpu_start) * 1e3
            );
            assert_eq!(loaded.triangles, m.triangles);
        }
    }
}

/// `m` as a binary glTF file: one mesh of one primitive whose positions,
/// normals and texture coordinates are float accessors and whose indices
/// are u32, in one buffer.
fn write_glb(m: &Mesh) -> Vec<u8> {
    let mut bin = Vec::new();
    let floats = |bin: &mut Vec<u8>, values: &mut dyn Iterator<Item = f32>| {
        values.for_each(|v| bin.extend_from_slice(&v.to_le_bytes()))
    };
    floats(&mut bin, &mut m.positions.iter().flat_map(|p| p.to_array()));
    let normals = bin.len();
    floats(&mut bin, &mut m.normals.iter().flat_map(|n| n.to_array()));
    let uvs = bin.len();
    floats(&mut bin, &mut m.uvs.iter().flat_map(|t| t.to_array()));
    let indices = bin.len();
    m.triangles.iter().flatten().for_each(|i| bin.extend_from_slice(&i.to_le_bytes()));
    let end = bin.len();
    let (lo, hi) = m.bounds();
    let n = m.positions.len();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3}}]}}],
"buffers":[{{"byteLength":{end}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{normals}}},{{"buffer":0,"byteOffset":{normals},"byteLength":{}}},
{{"buffer":0,"byteOffset":{uvs},"byteLength":{}}},{{"buffer":0,"byteOffset":{indices},"byteLength":{}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}},
{{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC3"}},{{"bufferView":2,"componentType":5126,"count":{n},"type":"VEC2"}},
{{"bufferView":3,"componentType":5125,"count":{},"type":"SCALAR"}}]}}"#,
        uvs - normals,
        indices - uvs,
        end - indices,
        lo.x,
        lo.y,
        lo.z,
        hi.x,
        hi.y,
        hi.z,
        3 * m.triangles.len()
    );
    // The chunks are 4-byte aligned: the JSON padded with spaces
    let mut json = json.into_bytes();
    json.resize(json.len().next_multiple_of(4), b' ');
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&u32::try_from(total).unwrap().to_le_bytes());
    glb.extend_from_slice(&u32::try_from(json.len()).unwrap().to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json);
    glb.extend_from_slice(&u32::try_from(bin.len()).unwrap().to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    glb
}

/// A scene whose mesh is missing or broken is refused with one located
/// line and exit code 2, naming the mesh file.
#[test]
fn scenes_with_bad_meshes_are_refused_at_their_file_key() {
    let dir = Scratch::new("import-scene");
    std::fs::write(dir.join("broken.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 7\n").unwrap();
    for (file, words) in [("nothing.obj", "nothing.obj"), ("broken.obj", "refers to vertex 7")] {
        let scene = dir.join("s.toml");
        std::fs::write(
            &scene,
            format!("[camera]\nposition = [0, 0, 5]\n[[object]]\ntype = \"mesh\"\nfile = \"{file}\"\n"),
        )
        .unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_glint"))
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .args(["render", "--cpu", "-o"])
            .arg(dir.join("out.png"))
            .arg(&scene)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("s.toml:5:8:") && err.contains(words), "{err}");
        assert!(!dir.join("out.png").exists());
    }
}
