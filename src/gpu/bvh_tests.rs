//! The WGSL side of the BVH against its Rust twin in `bvh`: the node
//! struct's layout and the constants and helpers of `shaders/bvh.wgsl`,
//! parsed by naga with no device, and the renderers' generated walk
//! (`shader::bvh_walk`) run on the device over seeded balls, ray by ray
//! against `bvh::traverse`.

use naga::{Expression, Literal};

use crate::bvh::testing::{ball_box, random_balls, random_ray, ray_ball, Rng};
use crate::bvh::traverse::{BVH_BOX_MISS, BVH_FAR_SCALE, BVH_MIN_DIR};
use crate::bvh::{build, traverse, BvhNode, RayBoxQuery, BVH_MAX_LEAF_SIZE, BVH_STACK_SIZE};
use crate::math::T_FAR;

/// `shaders/bvh.wgsl` after the prelude of constants, parsed and
/// validated without the other shader files.
fn bvh_module() -> naga::Module {
    let src = format!("{}{}", crate::gpu::shader::prelude(), include_str!("../../shaders/bvh.wgsl"));
    let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    module
}

#[test]
fn wgsl_node_struct_has_the_rust_layout() {
    let module = bvh_module();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    let (handle, ty) =
        module.types.iter().find(|(_, t)| t.name.as_deref() == Some("BvhNode")).expect("WGSL struct BvhNode");
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("BvhNode is not a struct");
    };
    assert_eq!(layouter[handle].size, *span);
    assert_eq!(*span as usize, std::mem::size_of::<BvhNode>());
    let wgsl: Vec<(&str, usize)> =
        members.iter().map(|m| (m.name.as_deref().unwrap_or("?"), m.offset as usize)).collect();
    let rust = vec![
        ("bounds_min", std::mem::offset_of!(BvhNode, bounds_min)),
        ("offset", std::mem::offset_of!(BvhNode, offset)),
        ("bounds_max", std::mem::offset_of!(BvhNode, bounds_max)),
        ("count_axis", std::mem::offset_of!(BvhNode, count_axis)),
    ];
    assert_eq!(wgsl, rust);
}

#[test]
fn wgsl_constants_and_helpers_match_the_rust_twins() {
    let module = bvh_module();
    let constant = |name: &str| {
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("WGSL constant {name} missing"));
        module.global_expressions[c.init].clone()
    };
    for (name, value) in [("BVH_MAX_LEAF_SIZE", BVH_MAX_LEAF_SIZE), ("BVH_STACK_SIZE", BVH_STACK_SIZE)]
        .map(|(n, v)| (n, u32::try_from(v).unwrap()))
    {
        assert_eq!(constant(name), Expression::Literal(Literal::U32(value)), "{name}");
    }
    for (name, value) in
        [("BVH_MIN_DIR", BVH_MIN_DIR), ("BVH_BOX_MISS", BVH_BOX_MISS), ("BVH_FAR_SCALE", BVH_FAR_SCALE)]
    {
        // Bitwise: both paths must round with the same constants
        match constant(name) {
            Expression::Literal(Literal::F32(v)) => assert_eq!(v.to_bits(), value.to_bits(), "{name}"),
            other => panic!("{name} is {other:?}"),
        }
    }
    for f in ["ray_box_query", "ray_box", "bvh_dir_is_neg", "bvh_is_leaf", "bvh_count", "bvh_axis"] {
        assert!(module.functions.iter().any(|(_, g)| g.name.as_deref() == Some(f)), "WGSL function {f} missing");
    }
}

/// A compute kernel running the renderers' generated walk
/// (`gpu::shader::bvh_walk`) over balls, appended to the prelude and `shaders/bvh.wgsl`.
fn traversal_kernel() -> String {
    let leaf = "let t = ray_ball(balls[item], ray.o, ray.d);\nif t > 0.0 && t < closest {\n    closest = t;\n    hit_item = item;\n    if ray.any != 0u {\n        hits[id.x] = vec2<u32>(bitcast<u32>(closest), hit_item);\n        return;\n    }\n}\n";
    let walk = crate::gpu::shader::bvh_walk(4, "0u", "closest", leaf);
    format!("{}{walk}{}", TRAVERSAL_KERNEL_HEAD, TRAVERSAL_KERNEL_TAIL)
}

/// [`traversal_kernel`] up to its walk.
const TRAVERSAL_KERNEL_HEAD: &str = r#"
struct TestRay {
    o: vec3<f32>,
    t_max: f32,
    d: vec3<f32>,
    any: u32,
}

@group(0) @binding(0) var<storage, read> bvh_nodes: array<BvhNode>;
@group(0) @binding(1) var<storage, read> balls: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> rays: array<TestRay>;
@group(0) @binding(3) var<storage, read_write> hits: array<vec2<u32>>;

fn ray_ball(b: vec4<f32>, o: vec3<f32>, d: vec3<f32>) -> f32 {
    let oc = o - b.xyz;
    let a = dot(d, d);
    let half_b = dot(oc, d);
    let f = length(oc - (half_b / a) * d);
    let disc = a * ((b.w - f) * (b.w + f));
    if disc < 0.0 {
        return -1.0;
    }
    let s = sqrt(disc);
    let t0 = (-half_b - s) / a;
    if t0 > 0.0 {
        return t0;
    }
    let t1 = (-half_b + s) / a;
    if t1 > 0.0 {
        return t1;
    }
    return -1.0;
}

@compute @workgroup_size(64)
fn traverse_balls(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= arrayLength(&rays) {
        return;
    }
    let ray = rays[id.x];
    let q = ray_box_query(ray.o, ray.d);
    var closest = ray.t_max;
    var hit_item = 0xffffffffu;
    var stack: array<u32, BVH_STACK_SIZE>;
    var stack_len = 0u;
    var current = 0u;
"#;

/// [`traversal_kernel`] after its walk.
const TRAVERSAL_KERNEL_TAIL: &str = r#"
    hits[id.x] = vec2<u32>(bitcast<u32>(closest), hit_item);
}
"#;

#[test]
fn wgsl_traversal_kernel_validates() {
    let src =
        format!("{}{}{}", crate::gpu::shader::prelude(), include_str!("../../shaders/bvh.wgsl"), traversal_kernel());
    let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&src)));
}

/// Runs [`traversal_kernel`] on the device: per ray `(o, t_max, d, any)`,
/// the hit's `t` bits and item (`u32::MAX` for none).
fn run_kernel(
    ctx: &crate::gpu::context::GpuContext,
    nodes: &[BvhNode],
    balls: &[[f32; 4]],
    rays: &[[f32; 8]],
) -> Vec<[u32; 2]> {
    use wgpu::util::DeviceExt;
    let device = &ctx.device;
    let src =
        format!("{}{}{}", crate::gpu::shader::prelude(), include_str!("../../shaders/bvh.wgsl"), traversal_kernel());
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("bvh test"),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("bvh test"),
        layout: None,
        module: &module,
        entry_point: Some("traverse_balls"),
        compilation_options: Default::default(),
        cache: None,
    });
    let init = |contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents, usage })
    };
    let storage = wgpu::BufferUsages::STORAGE;
    let node_buf = init(bytemuck::cast_slice(nodes), storage);
    let ball_buf = init(bytemuck::cast_slice(balls), storage);
    let ray_buf = init(bytemuck::cast_slice(rays), storage);
    let size = (rays.len() * 8) as u64;
    let hit_buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: storage | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: node_buf.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: ball_buf.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: ray_buf.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 3, resource: hit_buf.as_entire_binding() },
        ],
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
    {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(u32::try_from(rays.len()).unwrap().div_ceil(64), 1, 1);
    }
    encoder.copy_buffer_to_buffer(&hit_buf, 0, &readback, 0, size);
    ctx.queue.submit([encoder.finish()]);
    crate::gpu::renderer::map_read(device, &readback, "walk readback").unwrap_or_else(|e| panic!("{e}"));
    let out = bytemuck::cast_slice::<u8, [u32; 2]>(&readback.slice(..).get_mapped_range().expect("mapped")).to_vec();
    readback.unmap();
    out
}

#[test]
fn wgsl_traversal_matches_the_reference_on_the_device() {
    // GPU-test policy of tests/common: skip without an adapter unless GLINT_REQUIRE_GPU=1
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    let ctx = match crate::gpu::context::acquire() {
        Ok(ctx) => ctx,
        Err(e) => {
            assert!(
                std::env::var("GLINT_REQUIRE_GPU").map_or(true, |v| v != "1"),
                "GLINT_REQUIRE_GPU=1 but no GPU: {e}"
            );
            eprintln!("SKIPPED: no Vulkan adapter ({e})");
            return;
        }
    };
    let mut rng = Rng(41);
    let balls = random_balls(&mut rng, 2000, true);
    let bvh = build(&balls.iter().map(ball_box).collect::<Vec<_>>());
    let sorted = bvh.permute(&balls);
    let ball_words: Vec<[f32; 4]> = sorted.iter().map(|b| [b.c.x, b.c.y, b.c.z, b.r]).collect();
    let mut rays = Vec::new();
    let mut words = Vec::new();
    for i in 0..20_000 {
        let (o, mut d) = random_ray(&mut rng);
        if rng.unit() < 0.5 {
            let b = sorted[rng.below(sorted.len())];
            d = (b.c + rng.in_cube(b.r) - o).normalize();
        }
        let t_max = if rng.unit() < 0.3 { rng.range(0.0, 20.0) } else { T_FAR };
        let any = i % 4 == 0;
        rays.push((o, d, t_max, any));
        words.push([o.x, o.y, o.z, t_max, d.x, d.y, d.z, f32::from_bits(any as u32)]);
    }
    let gpu = run_kernel(&ctx, &bvh.nodes, &ball_words, &words);
    let mut hits = 0;
    for (&(o, d, t_max, any), g) in rays.iter().zip(&gpu) {
        let cpu = traverse(&bvh.nodes, &RayBoxQuery::new(o, d), t_max, any, |i, _| ray_ball(&sorted[i as usize], o, d));
        let expected = cpu.map_or([t_max.to_bits(), u32::MAX], |h| [h.t.to_bits(), h.item]);
        hits += cpu.is_some() as usize;
        // The same item at the same t, bit for bit: ties break alike
        assert_eq!(*g, expected, "o {o} d {d} t_max {t_max} any {any}: GPU vs CPU");
    }
    assert!(hits > 5000, "{hits} hits");
    eprintln!("FIGURE bvh wgsl: {} of {} rays identical on {}", rays.len(), rays.len(), ctx.info.name);
}
