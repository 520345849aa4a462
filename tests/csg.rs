//! CSG against closed forms (a box with a spherical dimple cut out, a lens
//! made of two spheres, a hollow sphere bored through), on the CPU and ray
//! by ray on the GPU; materials as the tree resolves them; the load-time
//! errors for trees the renderers refuse.

mod common;

use std::process::Command;

use glam::{DVec3, Vec3};
use glint::cpu::intersect::{any_hit, closest_hit, surface_at};
use glint::math::{refract_dir, Ray, T_FAR};
use glint::scene::build::SceneData;
use glint::scene::CsgNode;
use glint::shared::NO_PRIMITIVE;
use glint::testing::Scratch;

const CAMERA: &str = "[camera]\nposition = [0, 0, 10]\n";

/// A unit box minus a sphere of radius 0.6 centred on its +z face: a
/// hemispherical dimple.
const DIMPLE: &str = r#"
[[object]]
type = "difference"
[[object.children]]
type = "box"
min = [-1, -1, -1]
max = [1, 1, 1]
[[object.children]]
type = "sphere"
center = [0, 0, 1]
radius = 0.6
"#;

/// Two spheres of radius 1.4 centred at z = -1.1 and z = 1.1, intersected.
const LENS: &str = r#"
[material.glass]
transparency = 1
ior = 1.5
[[object]]
type = "intersection"
material = "glass"
[[object.children]]
type = "sphere"
center = [0, 0, -1.1]
radius = 1.4
[[object.children]]
type = "sphere"
center = [0, 0, 1.1]
radius = 1.4
"#;

fn scene_data(body: &str) -> SceneData {
    let scene = common::parse(&format!("{CAMERA}{body}"));
    SceneData::new(&scene)
}

/// The CPU hit of `ray`: (t, normal facing out of the solid).
fn cpu_hit(data: &SceneData, ray: &Ray) -> Option<(f32, Vec3)> {
    let hit = closest_hit(data, ray, T_FAR);
    (hit.prim != NO_PRIMITIVE).then(|| {
        let s = surface_at(data, &data.primitives[hit.prim as usize], ray, hit.t, hit.tag);
        (hit.t, s.n)
    })
}

/// Checks `ray` against an expected hit on the CPU and returns the ray for
/// the GPU batch.
fn expect(data: &SceneData, ray: Ray, want: Option<(f64, DVec3)>) -> (Ray, Option<(f64, DVec3)>) {
    let got = cpu_hit(data, &ray);
    match (got, want) {
        (None, None) => {}
        (Some((t, n)), Some((wt, wn))) => {
            assert!(((t as f64) - wt).abs() < 1e-5 * wt, "{ray:?}: t {t}, expected {wt}");
            assert!((n.as_dvec3() - wn.normalize()).length() < 1e-5, "{ray:?}: normal {n}, expected {wn}");
        }
        _ => panic!("{ray:?}: hit {got:?}, expected {want:?}"),
    }
    (ray, want)
}

/// The same rays through the GPU ray batch, against the same expectations.
fn check_gpu(data: &SceneData, cases: &[(Ray, Option<(f64, DVec3)>)]) {
    let Some(gpu) = common::gpu() else { return };
    let batch = common::ray_batch_for(gpu, data);
    let rays: Vec<Ray> = cases.iter().map(|c| c.0).collect();
    let hits = batch.intersect_rays(&gpu.ctx.device, &gpu.ctx.queue, data, &rays).expect("GPU ray batch");
    for ((ray, want), h) in cases.iter().zip(&hits) {
        match want {
            None => assert_eq!(h.prim, NO_PRIMITIVE, "GPU {ray:?}: hit at {}", h.t),
            Some((wt, wn)) => {
                assert_ne!(h.prim, NO_PRIMITIVE, "GPU {ray:?}: missed");
                assert!(((h.t as f64) - wt).abs() < 1e-5 * wt, "GPU {ray:?}: t {}, expected {wt}", h.t);
                let n = h.n.truncate().as_dvec3();
                assert!((n - wn.normalize()).length() < 1e-5, "GPU {ray:?}: normal {n}, expected {wn}");
            }
        }
    }
}

#[test]
fn box_minus_sphere_gives_the_closed_form_dimple() {
    let data = scene_data(DIMPLE);
    let down = Vec3::new(0.0, 0.0, -1.0);
    let mut cases = Vec::new();
    // Down the axis: the front face is cut away; the dimple's bottom at
    // z = 0.4, its normal the sphere's reversed (pointing out of the box)
    cases.push(expect(&data, Ray::new(Vec3::new(0.0, 0.0, 5.0), down), Some((4.6, DVec3::Z))));
    // Off axis inside the dimple: z = 1 - sqrt(0.36 - x^2 - y^2)
    for (x, y) in [(0.3f64, 0.0f64), (0.2, -0.35), (-0.45, 0.1)] {
        let z = 1.0 - (0.36 - x * x - y * y).sqrt();
        let n = -(DVec3::new(x, y, z) - DVec3::Z);
        cases.push(expect(&data, Ray::new(DVec3::new(x, y, 5.0).as_vec3(), down), Some((5.0 - z, n))));
    }
    // Outside the dimple the box face stands
    cases.push(expect(&data, Ray::new(Vec3::new(0.7, 0.2, 5.0), down), Some((4.0, DVec3::Z))));
    // From the side, through the box below the dimple, and past the box
    cases.push(expect(&data, Ray::new(Vec3::new(5.0, 0.0, 0.0), -Vec3::X), Some((4.0, DVec3::X))));
    cases.push(expect(&data, Ray::new(Vec3::new(5.0, 0.0, 1.5), -Vec3::X), None));
    // A grazing line through the sphere part that sticks out of the box:
    // nothing is left there
    cases.push(expect(&data, Ray::new(Vec3::new(5.0, 0.0, 1.3), -Vec3::X), None));
    check_gpu(&data, &cases);
}

#[test]
fn two_spheres_intersected_give_the_closed_form_lens() {
    let data = scene_data(LENS);
    let down = Vec3::new(0.0, 0.0, -1.0);
    let mut cases = Vec::new();
    // The front face belongs to the sphere centred behind: z = -1.1 + sqrt(1.96 - x^2)
    for x in [0.0f64, 0.5, -0.8] {
        let z = -1.1 + (1.96 - x * x).sqrt();
        let n = DVec3::new(x, 0.0, z + 1.1);
        cases.push(expect(&data, Ray::new(DVec3::new(x, 0.0, 5.0).as_vec3(), down), Some((5.0 - z, n))));
    }
    // From inside, the back face, owned by the sphere in front
    cases.push(expect(&data, Ray::new(Vec3::ZERO, down), Some((0.3, -DVec3::Z))));
    // Beyond the rim (radius sqrt(1.96 - 1.21) = 0.866) there is no lens
    cases.push(expect(&data, Ray::new(Vec3::new(0.9, 0.0, 5.0), down), None));
    check_gpu(&data, &cases);
}

#[test]
fn the_lens_refracts_twice_as_snell_says() {
    // A ray parallel to the axis at height h refracts into the glass at the
    // front face and out at the back; the f64 reference traces the same two
    // spheres with Snell's law
    let data = scene_data(LENS);
    for h in [0.2f64, 0.45, 0.7] {
        // Renderer: hit, refract about the normal, hit from inside, refract
        let ray = Ray::new(DVec3::new(h, 0.0, 5.0).as_vec3(), Vec3::new(0.0, 0.0, -1.0));
        let (t1, n1) = cpu_hit(&data, &ray).expect("front face");
        let p1 = ray.origin + t1 * ray.direction;
        let d1 = refract_dir(ray.direction, n1, 1.0 / 1.5).expect("enters").normalize();
        let inner = Ray::new(p1 + d1 * 1e-4, d1);
        let (t2, n2) = cpu_hit(&data, &inner).expect("back face");
        let p2 = inner.origin + t2 * inner.direction;
        let d2 = refract_dir(d1, -n2, 1.5).expect("leaves").normalize();

        // Reference in f64
        let snell = |d: DVec3, n: DVec3, eta: f64| {
            let c = -d.dot(n);
            let k = 1.0 - eta * eta * (1.0 - c * c);
            eta * d + (eta * c - k.sqrt()) * n
        };
        let o = DVec3::new(h, 0.0, 5.0);
        let back_centre = DVec3::new(0.0, 0.0, -1.1);
        let front_centre = DVec3::new(0.0, 0.0, 1.1);
        let q1 = DVec3::new(h, 0.0, -1.1 + (1.96 - h * h).sqrt());
        let e1 = snell(-DVec3::Z, (q1 - back_centre) / 1.4, 1.0 / 1.5);
        // Leave through the sphere centred in front (its far side)
        let oc = q1 - front_centre;
        let b = oc.dot(e1);
        let s = -b + (b * b - (oc.length_squared() - 1.96)).sqrt();
        let q2 = q1 + s * e1;
        let e2 = snell(e1, -(q2 - front_centre) / 1.4, 1.5);
        assert!((p1.as_dvec3() - q1).length() < 1e-5, "h {h}: entry {p1} vs {q1} (from {o})");
        assert!((p2.as_dvec3() - q2).length() < 2e-4, "h {h}: exit {p2} vs {q2}");
        assert!((d2.as_dvec3() - e2).length() < 1e-4, "h {h}: out direction {d2} vs {e2}");
        // A converging lens bends the ray towards the axis, twice
        assert!(d1.x < 0.0 && d2.x < d1.x, "h {h}: {d1} then {d2}");
    }
}

#[test]
fn a_bored_hollow_sphere_lets_light_through_its_shadow() {
    // A shell (radius 1 minus 0.88) bored along y; light from straight above
    let data = scene_data(
        r#"
[[object]]
type = "difference"
[[object.children]]
type = "sphere"
[[object.children]]
type = "sphere"
radius = 0.88
[[object.children]]
type = "cylinder"
base = [0, -1.5, 0]
cap = [0, 1.5, 0]
radius = 0.3
"#,
    );
    let up = Vec3::Y;
    let light = 10.0;
    // Floor points at y = -2 under the bore see the light; under the shell not
    for (x, lit) in [(0.0f32, true), (0.2, true), (0.5, false), (0.95, false), (1.2, true)] {
        let ray = Ray::new(Vec3::new(x, -2.0, 0.0), up);
        assert_eq!(!any_hit(&data, &ray, light), lit, "floor point at x = {x}");
    }
    // The same rays on the GPU: the nearest hit beyond the light means lit
    let Some(gpu) = common::gpu() else { return };
    let batch = common::ray_batch_for(gpu, &data);
    let xs = [0.0f32, 0.2, 0.5, 0.95, 1.2];
    let rays: Vec<Ray> = xs.iter().map(|&x| Ray::new(Vec3::new(x, -2.0, 0.0), up)).collect();
    let hits = batch.intersect_rays(&gpu.ctx.device, &gpu.ctx.queue, &data, &rays).expect("GPU ray batch");
    let lit: Vec<bool> = hits.iter().map(|h| h.prim == NO_PRIMITIVE || h.t >= light).collect();
    assert_eq!(lit, [true, true, false, false, true]);
}

#[test]
fn materials_follow_the_tree() {
    let scene = common::parse(&format!(
        "{CAMERA}{}",
        r#"
[material.red]
color = [1, 0, 0]
[material.blue]
color = [0, 0, 1]
[material.green]
color = [0, 1, 0]

# With no material on the difference, a cutter keeps its own
[[object]]
type = "difference"
[[object.children]]
type = "sphere"
material = "red"
[[object.children]]
type = "box"
material = "blue"

# A node's material goes to children that name none: here also to the
# cutter of a difference that has no material of its own
[[object]]
type = "intersection"
material = "green"
[[object.children]]
type = "box"
[[object.children]]
type = "difference"
[[object.children.children]]
type = "sphere"
material = "red"
[[object.children.children]]
type = "sphere"
radius = 0.5

# A difference with an explicit material forces it on the cut surfaces
[[object]]
type = "difference"
material = "green"
[[object.children]]
type = "box"
material = "red"
[[object.children]]
type = "sphere"
material = "blue"
"#
    ));
    let names = |m: u32| ["default", "blue", "green", "red"][m as usize];
    let leaves = |n: &CsgNode| -> Vec<&'static str> {
        fn walk(n: &CsgNode, out: &mut Vec<u32>) {
            match n {
                CsgNode::Leaf(o) => out.push(o.material),
                CsgNode::Node { children, .. } => children.iter().for_each(|c| walk(c, out)),
            }
        }
        let mut out = Vec::new();
        walk(n, &mut out);
        out.into_iter().map(names).collect()
    };
    assert_eq!(scene.csg.len(), 3);
    assert_eq!(leaves(&scene.csg[0].root), ["red", "blue"]);
    assert_eq!(leaves(&scene.csg[1].root), ["green", "red", "green"]);
    assert_eq!(leaves(&scene.csg[2].root), ["red", "green"]);
}

#[test]
fn a_union_at_the_top_places_its_children_separately() {
    let scene = common::parse(&format!(
        "{CAMERA}{}",
        r#"
[[object]]
type = "union"
transform = [{ translate = [1, 0, 0] }]
[[object.children]]
type = "sphere"
[[object.children]]
type = "intersection"
[[object.children.children]]
type = "sphere"
[[object.children.children]]
type = "box"
"#
    ));
    assert_eq!(scene.objects.len(), 1);
    assert_eq!(scene.csg.len(), 1);
    assert_eq!(scene.objects[0].world_from_object.w_axis.x, 1.0);
}

/// Runs `glint render` on a scene body; returns (exit code, stderr).
fn render_error(body: &str) -> (i32, String) {
    let dir = Scratch::new("csg");
    let path = dir.join(format!("s{}.toml", body.len()));
    std::fs::write(&path, format!("{CAMERA}{body}")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_glint"))
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args(["render", "--cpu", "-o"])
        .arg(dir.join("out.png"))
        .arg(&path)
        .output()
        .unwrap();
    assert!(!dir.join("out.png").exists(), "a refused scene wrote an image");
    let err = String::from_utf8_lossy(&out.stderr).trim().to_owned();
    assert_eq!(err.lines().count(), 1, "one line expected: {err}");
    let err = err.strip_prefix("error: ").unwrap_or(&err).to_owned();
    assert!(err.starts_with(&format!("{}:", path.display())), "{err}");
    (out.status.code().unwrap_or(-1), err)
}

#[test]
fn bad_trees_are_refused_with_located_errors() {
    // An open surface as an operand (line 11 after the camera: its type)
    let (code, err) = render_error(
        "[[object]]\ntype = \"difference\"\n[[object.children]]\ntype = \"sphere\"\n[[object.children]]\nname = \"lid\"\nradius = 0.5\nnormal = [0, 0, 1]\ntype = \"disk\"\n",
    );
    assert_eq!(code, 2);
    assert!(err.contains(":11:8:") && err.contains("`lid`") && err.contains("open surface"), "{err}");
    // An empty node and a node of one child
    let (code, err) = render_error("[[object]]\ntype = \"merge\"\nname = \"empty\"\n");
    assert_eq!(code, 2);
    assert!(err.contains(":3:1:") && err.contains("a merge needs at least two children"), "{err}");
    let (code, err) = render_error("[[object]]\ntype = \"intersection\"\nchildren = [{ type = \"sphere\" }]\n");
    assert_eq!(code, 2);
    assert!(err.contains(":5:12:") && err.contains("an intersection needs") && err.contains("not 1"), "{err}");
    // Shape keys on a node, children on a primitive
    let (code, err) = render_error(
        "[[object]]\ntype = \"union\"\nradius = 2\nchildren = [{ type = \"sphere\" }, { type = \"box\" }]\n",
    );
    assert_eq!(code, 2);
    assert!(err.contains(":5:10:") && err.contains("not a key of a union"), "{err}");
    let (code, err) =
        render_error("[[object]]\ntype = \"sphere\"\nchildren = [{ type = \"sphere\" }, { type = \"box\" }]\n");
    assert_eq!(code, 2);
    assert!(err.contains(":5:12:") && err.contains("belongs to CSG nodes"), "{err}");
    // Too deep for the evaluation stack: each level nested in a second child
    let mut deep = String::from("{ type = \"sphere\" }");
    for _ in 0..6 {
        deep = format!("{{ type = \"intersection\", children = [{{ type = \"sphere\" }}, {deep}] }}");
    }
    let (code, err) =
        render_error(&format!("[[object]]\ntype = \"difference\"\nchildren = [{{ type = \"box\" }}, {deep}]\n"));
    assert_eq!(code, 2);
    assert!(err.contains(":4:8:") && err.contains("nests too deep"), "{err}");
    // Too many intervals: a union of nine spheres inside an intersection
    let spheres = ["{ type = \"sphere\" }"; 9].join(", ");
    let (code, err) = render_error(&format!(
        "[[object]]\ntype = \"intersection\"\nchildren = [{{ type = \"box\" }}, {{ type = \"union\", children = [{spheres}] }}]\n"
    ));
    assert_eq!(code, 2);
    assert!(err.contains(":4:8:") && err.contains("intervals"), "{err}");
}
