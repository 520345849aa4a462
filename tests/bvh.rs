//! The BVHs against brute force: seeded random rays through seeded random
//! scenes (every bounded kind, unbounded planes and quadrics, CSG trees,
//! instanced meshes) find the same nearest hit with the per-kind BVHs as by
//! testing every primitive, on the CPU and, ray by ray, on the GPU.

mod common;

use glam::Vec3;
use glint::cpu::intersect::{any_hit, closest_hit, hit_primitive};
use glint::math::{Ray, T_FAR};
use glint::scene::build::SceneData;
use glint::shared::{Hit, NO_PRIMITIVE};
use glint::testing::Rng;

/// A random scene of `n` objects of many kinds in a cube of side 20.
fn random_scene(seed: u32, n: usize) -> String {
    let mut r = Rng(seed);
    let mut s = String::from("[camera]\nposition = [0, 0, 30]\n");
    let place = |r: &mut Rng| {
        let [x, y, z] = r.in_cube(10.0).to_array();
        format!(
            "transform = [{{ scale = [{}, {}, {}] }}, {{ rotate_x = {} }}, {{ rotate_y = {} }}, {{ translate = [{x}, {y}, {z}] }}]\n",
            r.range(0.2, 1.2),
            r.range(0.2, 1.2),
            r.range(0.2, 1.2),
            r.range(0.0, 360.0),
            r.range(0.0, 360.0)
        )
    };
    for i in 0..n {
        s.push_str("[[object]]\n");
        match i % 9 {
            0 => s.push_str("type = \"sphere\"\n"),
            1 => s.push_str("type = \"box\"\n"),
            2 => s.push_str("type = \"torus\"\nminor_radius = 0.3\n"),
            3 => s.push_str("type = \"cylinder\"\n"),
            4 => {
                let [a, b, c] = [r.in_cube(10.0), r.in_cube(10.0), r.in_cube(10.0)].map(|p| p.to_array());
                s.push_str(&format!("type = \"triangle\"\nvertices = [{a:?}, {b:?}, {c:?}]\n"));
                continue;
            }
            5 => s.push_str("type = \"superellipsoid\"\nexponents = [0.5, 1.5]\n"),
            6 => s.push_str(
                "type = \"difference\"\n[[object.children]]\ntype = \"box\"\n[[object.children]]\ntype = \"sphere\"\nradius = 1.2\n",
            ),
            7 => s.push_str("type = \"mesh\"\ngenerate = \"sphere\"\ntriangles = 2000\nbump = 0.1\n"),
            _ => s.push_str("type = \"cone\"\nbase_radius = 1\ncap_radius = 0.3\n"),
        }
        s.push_str(&place(&mut r));
    }
    // Unbounded ones, tested outside the BVHs: a tilted plane far below, an
    // unclipped hyperboloid quadric around the scene
    s.push_str("[[object]]\ntype = \"plane\"\nnormal = [0.1, 1, 0.2]\ndistance = -14\n");
    s.push_str("[[object]]\ntype = \"quadric\"\ncoefficients = [1, 0, 1, 0, 0, 0, 0, 0, 0, -900]\n");
    s
}

/// The nearest hit by testing every top-level primitive in order.
fn brute_force(data: &SceneData, ray: &Ray) -> Hit {
    let mut best = Hit { t: T_FAR, prim: NO_PRIMITIVE, tag: 0 };
    for i in 0..data.scene.num_primitives {
        let h = hit_primitive(data, i, ray, best.t, false);
        if h.t > 0.0 && h.t < best.t {
            best = h;
        }
    }
    best
}

/// Seeded rays from around and inside the scene.
fn random_rays(seed: u32, n: usize) -> Vec<Ray> {
    let mut r = Rng(seed);
    (0..n)
        .map(|_| {
            let o = r.in_cube(16.0);
            let target = r.in_cube(10.0);
            Ray::new(o, (target - o).normalize())
        })
        .collect()
}

#[test]
fn bvh_traversal_finds_what_brute_force_finds() {
    let mut hits = 0;
    for seed in 1..=4u32 {
        let scene = common::parse(&random_scene(seed, 60 + 40 * seed as usize));
        let data = SceneData::new(&scene);
        assert!(data.bvh_nodes.len() > 100, "the scene must have BVHs to test");
        for (k, ray) in random_rays(seed * 7919, 3000).iter().enumerate() {
            let b = brute_force(&data, ray);
            let h = closest_hit(&data, ray, T_FAR);
            // The same t, bit for bit, and the same primitive (or one at that very t)
            assert_eq!(h.t.to_bits(), b.t.to_bits(), "seed {seed} ray {k}: BVH {h:?}, brute force {b:?}");
            if h.prim != b.prim {
                assert_eq!(
                    hit_primitive(&data, h.prim, ray, T_FAR, false).t,
                    b.t,
                    "seed {seed} ray {k}: {h:?} vs {b:?}"
                );
            }
            // Shadow rays: anything closer than the hit (or beyond it)
            if b.prim != NO_PRIMITIVE {
                hits += 1;
                assert!(any_hit(&data, ray, b.t * 1.0001), "seed {seed} ray {k}: any_hit missed {b:?}");
                assert!(!any_hit(&data, ray, b.t * 0.9999), "seed {seed} ray {k}: any_hit before {b:?}");
            } else {
                assert!(!any_hit(&data, ray, T_FAR), "seed {seed} ray {k}: any_hit on a miss");
            }
        }
    }
    assert!(hits > 4000, "only {hits} rays hit: the test rays miss the scenes");
}

#[test]
fn gpu_bvh_traversal_matches_the_cpu_ray_by_ray() {
    let Some(gpu) = common::gpu() else { return };
    let scene = common::parse(&random_scene(11, 150));
    let data = SceneData::new(&scene);
    let rays = random_rays(4242, 20_000);
    let batch = common::ray_batch_for(gpu, &data);
    let g = batch.intersect_rays(&gpu.ctx.device, &gpu.ctx.queue, &data, &rays).expect("GPU ray batch");
    let (mut hits, mut disagree) = (0, 0);
    for (k, (g, ray)) in g.iter().zip(&rays).enumerate() {
        // The same traversal order on both paths: the same primitive wins
        // even between hits at the same t
        let b = closest_hit(&data, ray, T_FAR);
        assert_eq!(b.t.to_bits(), brute_force(&data, ray).t.to_bits(), "ray {k}");
        if g.prim != b.prim {
            disagree += 1;
            assert!(disagree <= 5, "ray {k}: GPU hit {} at {}, CPU {b:?}", g.prim, g.t);
            continue;
        }
        if b.prim != NO_PRIMITIVE {
            hits += 1;
            // Rounding scales with the coordinates, not with t alone
            let scale = b.t + ray.origin.abs().max_element();
            assert!((g.t - b.t).abs() <= 1e-5 * scale, "ray {k}: GPU t {} vs {}", g.t, b.t);
        }
    }
    eprintln!("FIGURE bvh ray batch: rays={} hits={hits} disagreements={disagree}", rays.len());
    assert!(hits > 5000, "only {hits} hits");
    // Grazing rays may flip between hit and miss in f32
    assert!(disagree as f64 <= 2e-4 * rays.len() as f64, "{disagree} rays disagree");
}

#[test]
fn a_thousand_instances_store_their_mesh_once() {
    // 1000 instances of one generated mesh on a 10 x 10 x 10 grid
    let mut s = String::from("[camera]\nposition = [0, 0, 60]\n");
    for i in 0..1000 {
        let (x, y, z) =
            ((i % 10) as f32 * 3.0 - 13.5, ((i / 10) % 10) as f32 * 3.0 - 13.5, (i / 100) as f32 * 3.0 - 13.5);
        s.push_str(&format!(
            "[[object]]\ntype = \"mesh\"\ngenerate = \"sphere\"\ntriangles = 5000\ntransform = [{{ rotate_y = {i} }}, {{ translate = [{x}, {y}, {z}] }}]\n"
        ));
    }
    let scene = common::parse(&s);
    assert_eq!((scene.meshes.len(), scene.instances.len()), (1, 1000));
    let data = SceneData::new(&scene);
    let triangles = scene.meshes[0].mesh.triangles.len();
    assert_eq!(data.mesh_triangles.len(), triangles, "the triangles are stored once");
    assert_eq!(data.scene.num_primitives, 1000);
    // The instances' BVH sends rays down the grid's columns to the right sphere
    for (x, y) in [(-13.5f32, -13.5f32), (1.5, 4.5), (13.5, 10.5)] {
        let ray = Ray::new(Vec3::new(x, y, 60.0), Vec3::new(0.0, 0.0, -1.0));
        let b = brute_force(&data, &ray);
        let h = closest_hit(&data, &ray, T_FAR);
        assert_eq!((h.t.to_bits(), h.prim), (b.t.to_bits(), b.prim));
        assert!((h.t - (60.0 - 13.5 - 1.0)).abs() < 0.02, "ray at ({x}, {y}) hit at {}", h.t);
    }
}
