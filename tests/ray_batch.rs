//! The same rays intersected on the GPU and on the CPU: hit or miss,
//! primitive, t and normal compared ray by ray, for a scene holding every
//! primitive kind under non-uniform scales and rotations.

mod common;

use glam::Vec3;
use glint::math::Ray;
use glint::shared::NO_PRIMITIVE;
use glint::testing::Rng;

/// Every primitive kind, placed with non-uniform scales and rotations.
const SCENE: &str = r#"
[camera]
position = [0, 0, 10]

[[object]]
type = "sphere"
transform = [{ scale = [1.5, 0.6, 1.0] }, { rotate_z = 30 }, { translate = [-4, 2, 0] }]
[[object]]
type = "box"
min = [-1, -0.5, -0.7]
max = [0.8, 0.5, 0.7]
transform = [{ rotate_y = 35 }, { rotate_x = 20 }, { translate = [-1.5, 2, 0] }]
[[object]]
type = "disk"
center = [1.2, 2, 0]
normal = [0.3, 0.4, 1]
radius = 0.9
[[object]]
type = "cylinder"
base = [3.5, 1.2, 0]
cap = [4.2, 2.8, 0.5]
radius = 0.6
[[object]]
type = "cone"
base = [-4, -1, 0]
cap = [-3.5, 0.6, 0.4]
base_radius = 0.8
cap_radius = 0.3
[[object]]
type = "cone"
base = [-1.8, -1, 0]
cap = [-1.8, 0.7, 0]
base_radius = 0.7
[[object]]
type = "paraboloid"
transform = [{ scale = [0.7, 1.2, 0.5] }, { rotate_z = -25 }, { translate = [0.3, -1, 0] }]
[[object]]
type = "hyperboloid"
transform = [{ scale = [0.4, 0.7, 0.6] }, { rotate_x = 40 }, { translate = [2.2, -0.4, 0] }]
[[object]]
type = "hyperboloid"
sheets = 2
height = 2.5
transform = [{ scale = [0.3, 0.4, 0.3] }, { rotate_z = 70 }, { translate = [4.2, -0.5, 0] }]
[[object]]
type = "quadric"
coefficients = [1, -1, 1, 0.3, 0, 0, 0, 0, 0, -0.2]
clip_min = [-0.8, -0.8, -0.8]
clip_max = [0.8, 0.8, 0.8]
transform = [{ rotate_y = 20 }, { translate = [-3.5, -3, 0] }]
[[object]]
type = "torus"
major_radius = 1
minor_radius = 0.3
transform = [{ scale = [1, 1.4, 0.8] }, { rotate_x = 60 }, { translate = [-0.8, -3, 0] }]
[[object]]
type = "superellipsoid"
exponents = [0.3, 2.5]
transform = [{ scale = [0.8, 0.6, 0.7] }, { rotate_y = 30 }, { rotate_x = 15 }, { translate = [1.6, -3, 0] }]
[[object]]
type = "triangle"
vertices = [[3.2, -3.8, 0.2], [4.6, -3.6, -0.4], [3.9, -2.2, 0.1]]
normals = [[0, 0, 1], [0.3, 0, 1], [0, 0.3, 1]]
[[object]]
type = "polygon"
vertices = [[-3.6, 3, -0.1], [-1.8, 3.2, 0.24], [-1.9, 4.6, 0.08], [-3.5, 4.4, -0.22]]
holes = [[[-3.1, 3.5, -0.05], [-2.4, 3.6, 0.08], [-2.7, 4.2, -0.04]]]
transform = [{ scale = [1, 0.8, 1.3] }, { translate = [0, 0.9, 0] }]
[[object]]
type = "polygon"
vertices = [[0, 0, 0], [1.6, 0, 0], [1.6, 1.3, 0], [0.8, 0.5, 0], [0, 1.3, 0]]
transform = [{ rotate_x = 25 }, { rotate_y = -35 }, { translate = [1, 3, 0.2] }]
[[object]]
type = "sor"
points = [[0, -0.3], [0.35, 0], [0.5, 0.35], [0.25, 0.7], [0.3, 0.95], [0.4, 1.1]]
transform = [{ scale = [1, 1.2, 0.8] }, { rotate_z = 10 }, { translate = [5.1, 0.62, 0] }]
[[object]]
type = "sor"
points = [[0.2, -0.2], [0.3, 0], [0.15, 0.4], [0.35, 0.8], [0.4, 1.0]]
open = true
transform = [{ scale = 0.6 }, { rotate_x = 40 }, { translate = [5.0, -3.0, 0.2] }]
[[object]]
type = "lathe"
spline = "cubic"
points = [[0.6, 1], [0.4, 0], [1, -0.3], [1.4, 0.4], [0.9, 0.6], [0.6, 1], [0.4, 0], [1, -0.3]]
transform = [{ scale = [0.5, 0.4, 0.6] }, { rotate_z = 20 }, { translate = [-3.5, -4.7, 0] }]
[[object]]
type = "lathe"
points = [[0, -1], [1, 0], [0.3, 0.5], [0.6, 1], [0, 1.2], [0, -1]]
transform = [{ scale = [0.35, 0.3, 0.45] }, { rotate_x = -20 }, { translate = [-1.3, -4.75, 0] }]
[[object]]
type = "lathe"
spline = "quadratic"
points = [[1.55, -0.35], [1.7, 0], [1.55, 0.35], [1.2, 0.5], [0.85, 0.35], [0.7, 0], [0.85, -0.35], [1.2, -0.5], [1.55, -0.35], [1.7, 0]]
transform = [{ scale = [0.4, 0.5, 0.4] }, { rotate_x = 70 }, { translate = [0.9, -4.7, 0] }]
[[object]]
type = "lathe"
spline = "bezier"
points = [[0, 0], [0.6, 0], [1.2, 0.3], [0.9, 0.8], [0.9, 0.8], [0.6, 1.3], [0.2, 1.1], [0.3, 1.6]]
transform = [{ scale = [0.6, 0.5, 0.5] }, { rotate_x = -30 }, { translate = [3, -5, 0] }]
[[object]]
type = "prism"
height1 = -0.3
height2 = 0.4
points = [[-1, -1], [1, -0.8], [0.6, 0], [1, 0.9], [-0.9, 1], [-1, -1], [-0.4, -0.4], [0.2, -0.3], [-0.3, 0.4], [-0.4, -0.4]]
transform = [{ scale = [0.4, 1, 0.5] }, { rotate_x = 80 }, { rotate_y = 30 }, { translate = [-5.5, -0.9, 0] }]
[[object]]
type = "prism"
spline = "cubic"
height1 = 0.2
height2 = -0.2
points = [[-0.8, 0.6], [0, -1], [1, -0.2], [0.4, 0.2], [0.9, 0.9], [-0.8, 0.6], [0, -1], [1, -0.2]]
transform = [{ scale = [0.5, 1.5, 0.45] }, { rotate_z = 20 }, { rotate_x = 65 }, { translate = [-5.5, 0.6, 0] }]
"#;

#[test]
fn gpu_and_cpu_agree_ray_by_ray() {
    let Some(gpu) = common::gpu() else { return };
    let scene = common::parse(SCENE);
    let (data, _) = common::build(&scene, 64, 64, 1);
    // Seeded rays from a ring of origins towards points spread over the scene
    let mut rng = Rng(7);
    let mut next = || rng.range(-1.0, 1.0);
    let rays: Vec<Ray> = (0..100_000)
        .map(|_| {
            let origin = Vec3::new(next() * 8.0, next() * 6.0, 9.0 + next() * 3.0);
            let target = Vec3::new(next() * 5.5, next() * 4.5, next() * 1.5);
            Ray::new(origin, (target - origin).normalize())
        })
        .collect();
    let batch = common::ray_batch_for(gpu, &data);
    let g = batch.intersect_rays(&gpu.ctx.device, &gpu.ctx.queue, &data, &rays).expect("GPU ray batch");
    let c = glint::cpu::ray_batch::intersect_rays(&data, &rays);
    let (mut hits, mut disagree, mut max_t, mut max_n) = (0usize, 0usize, 0f32, 0f32);
    let mut per_kind = std::collections::BTreeMap::new();
    for (i, (g, c)) in g.iter().zip(&c).enumerate() {
        if g.prim != c.prim {
            disagree += 1;
            assert!(disagree <= 20, "ray {i}: GPU hit {} at {}, CPU hit {} at {}", g.prim, g.t, c.prim, c.t);
            continue;
        }
        if c.prim == NO_PRIMITIVE {
            continue;
        }
        hits += 1;
        let t_err = (g.t - c.t).abs() / c.t;
        // |difference| of unit normals: acos near 1 would magnify one ulp
        let n_err = (g.n - c.n).length();
        max_t = max_t.max(t_err);
        max_n = max_n.max(n_err);
        let kind = data.primitives[c.prim as usize].kind;
        let e = per_kind.entry(kind).or_insert((0usize, 0f32, 0f32));
        *e = (e.0 + 1, e.1.max(t_err), e.2.max(n_err));
        assert!(t_err < 1e-4, "ray {i} (kind {kind}): t {} on the GPU, {} on the CPU", g.t, c.t);
        assert!(n_err < 1e-3, "ray {i} (kind {kind}): normals {:?} vs {:?}", g.n, c.n);
    }
    for (kind, (n, t, a)) in &per_kind {
        eprintln!("FIGURE ray batch kind {kind}: hits={n} max_t_rel_diff={t:e} max_normal_diff={a:e}");
    }
    eprintln!(
        "FIGURE ray batch: rays={} hits={hits} disagreements={disagree} max_t={max_t:e} max_n={max_n:e}",
        rays.len()
    );
    // Grazing rays may legitimately flip between hit and miss in f32
    assert!(disagree as f64 <= 2e-4 * rays.len() as f64, "{disagree} rays disagree on what they hit");
    assert!(hits > 10_000, "only {hits} hits: the rays miss the scene");
    assert!(per_kind.len() >= 2, "kinds hit: {per_kind:?}");
}
