// Shared records and bindings. Twin: src/shared/records.rs, where each struct is
// defined once with the same member names; the layout test checks every
// offset and size against naga's layout of these declarations.

struct Primitive {
    object_from_world: mat4x4<f32>,
    world_from_object: mat4x4<f32>,
    normal_from_object: mat3x3<f32>,
    kind: u32,
    material: u32,
    flags: u32,
    data_offset: u32,
    params: vec4<f32>,
}

struct Material {
    color: vec4<f32>,
    ambient: f32,
    diffuse: f32,
    specular: f32,
    shininess: f32,
    reflection: f32,
    transparency: f32,
    ior: f32,
    pattern: u32,
    absorption: vec4<f32>,
    flags: u32,
    vertex_colors: u32,
    _pad: array<u32, 2>,
}

struct Light {
    vector: vec4<f32>,
    radiance: vec4<f32>,
    axis: vec4<f32>,
    cone: vec4<f32>,
    kind: u32,
    samples: array<u32, 2>,
    _pad: u32,
}

// What changes from frame to frame: camera, image size, tile, samples.
struct Frame {
    camera_origin: vec4<f32>,
    camera_forward: vec4<f32>,
    camera_right: vec4<f32>,
    camera_up: vec4<f32>,
    width: u32,
    height: u32,
    tile_x: u32,
    tile_y: u32,
    tile_width: u32,
    tile_height: u32,
    spp: u32,
    sample_base: u32,
    max_depth: u32,
    pass_samples: u32,
    accumulate: u32,
    projection: u32,
    lens: vec4<f32>,
    loop_check: u32,
    // Three words: a uniform's arrays need a 16-byte stride
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// What is fixed for a scene: lighting settings and the kind tables.
struct Scene {
    background: vec4<f32>,
    ambient_light: vec4<f32>,
    num_primitives: u32,
    num_lights: u32,
    min_weight: f32,
    flags: u32,
    kind_start: array<vec4<u32>, KIND_TABLE_VEC4S>,
    kind_bounded: array<vec4<u32>, KIND_TABLE_VEC4S>,
    kind_bvh: array<vec4<u32>, KIND_TABLE_VEC4S>,
    environment: vec4<u32>,
    environment_map: vec4<f32>,
}

// The nearest hit of one ray of a batch (see ray_batch.wgsl).
struct BatchHit {
    t: f32,
    prim: u32,
    tag: u32,
    _pad: u32,
    p: vec4<f32>,
    n: vec4<f32>,
}

// 64-bit counters as (low, high) words: WGSL has no 64-bit atomics.
struct RayCounters {
    primary: array<atomic<u32>, 2>,
    shadow: array<atomic<u32>, 2>,
    secondary: array<atomic<u32>, 2>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(12) var<uniform> scene: Scene;
@group(0) @binding(1) var<storage, read> primitives: array<Primitive>;
@group(0) @binding(2) var<storage, read> materials: array<Material>;
@group(0) @binding(3) var<storage, read> lights: array<Light>;
@group(0) @binding(4) var<storage, read_write> tile_pixels: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> ray_counters: RayCounters;
@group(0) @binding(6) var<storage, read> shape_data: array<vec4<f32>>;
// Every BVH: one per shape kind over its bounded primitives, one per mesh
@group(0) @binding(9) var<storage, read> bvh_nodes: array<BvhNode>;
// Mesh vertices, two vec4 each: (position, u) and (normal, v)
@group(0) @binding(10) var<storage, read> mesh_vertices: array<vec4<f32>>;
// Mesh triangles: three absolute vertex indices and a material index
@group(0) @binding(11) var<storage, read> mesh_triangles: array<vec4<u32>>;
// Materials' colour patterns, PATTERN_WORDS vec4s each (see texture.wgsl)
@group(0) @binding(13) var<storage, read> texture_data: array<vec4<f32>>;
// Image texels, sRGB-encoded RGBA8 packed in a u32 (red in the low byte)
@group(0) @binding(14) var<storage, read> texels: array<u32>;
