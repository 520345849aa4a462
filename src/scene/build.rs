//! The build step: a validated [`Scene`] becomes the flat records that both
//! renderers read ([`SceneData`], built once per scene: primitives, BVHs,
//! materials, lights), and per-render options become a [`FrameRecord`]
//! (camera, image size, tile, samples), cheap to make for every frame. The
//! CPU reference path reads the very same records that are uploaded to the
//! GPU, so the two consume identical data.

use glam::{DMat4, DVec4, Mat4, UVec4, Vec4};

use super::transform::normal_from_object;
use super::{Camera, CsgNode, Light, Material, Object, Projection, Scene, TextureImage};
use crate::bvh::bounds::{object_bounds, world_bounds};
use crate::bvh::{Aabb, Bvh, BvhNode};
use crate::csg::{program, CsgOp, CSG_LEAF};
use crate::shapes::{FLAG_MESH_MATERIALS, FLAG_SMOOTH, SHAPE_CSG, SHAPE_MESH};
use crate::shared::{
    kind_range, FrameRecord, LightRecord, MaterialRecord, Pattern, PrimitiveRecord, SceneRecord, KIND_SLOTS,
    LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_RECT, LIGHT_SPHERE, LIGHT_SPOT, LOOP_CHECK_ITERATIONS, MATERIAL_FRESNEL,
    MATERIAL_VERTEX_COLORS, PROJECTION_EQUIRECTANGULAR, PROJECTION_FISHEYE, PROJECTION_ORTHOGRAPHIC,
    PROJECTION_PINHOLE, SCENE_TRANSPARENT_SHADOWS,
};
use crate::texture::{
    encode, srgb_table, uses_uv, NO_PATTERN, OPTION_READS_UV, OPTION_TEXTURES, PATTERNS_UV, PATTERNS_VERTEX_COLORS,
    PATTERN_IMAGE,
};

/// Kinds with fewer bounded primitives than this get no BVH (CSG trees
/// excepted): their primitives are all tested in the plain loop (on
/// lavapipe a walk costs more than the handful of tests it would save).
pub const MIN_BVH_ITEMS: usize = 8;

/// Per-render settings that override the scene file (command-line flags).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RenderOptions {
    /// Image width; the scene's `camera.width` when `None`.
    pub width: Option<u32>,
    /// Image height; the scene's `camera.height` when `None`.
    pub height: Option<u32>,
    /// Samples per pixel; 1 when `None`.
    pub spp: Option<u32>,
    /// Longest ray path; the scene's `render.max_depth` when `None`.
    pub max_depth: Option<u32>,
}

/// `n`, the length of one of the record lists being built (or an index
/// into one), as the u32 both renderers index them with.
///
/// # Panics
/// When a list outgrows u32, which takes more than 2^32 records of at least
/// 16 bytes (over 64 GiB in one list): such a scene cannot be indexed.
fn index(n: usize) -> u32 {
    u32::try_from(n).unwrap_or_else(|_| panic!("a scene's record lists are indexed by u32; this one has {n} entries"))
}

/// The GPU record of a placed primitive, appending its shape data.
fn primitive(o: &Object, shape_data: &mut Vec<Vec4>, materials: &mut MaterialTable) -> PrimitiveRecord {
    let object_from_world = o.world_from_object.inverse();
    let n = normal_from_object(&object_from_world).as_mat3();
    let data_offset = index(shape_data.len());
    shape_data.extend_from_slice(&o.shape.data);
    PrimitiveRecord {
        object_from_world: object_from_world.as_mat4(),
        world_from_object: o.world_from_object.as_mat4(),
        normal_from_object: [n.x_axis.extend(0.0), n.y_axis.extend(0.0), n.z_axis.extend(0.0)],
        kind: o.shape.kind,
        material: materials.for_object(o),
        flags: o.shape.flags,
        data_offset,
        params: o.shape.params,
    }
}

/// The material records, and the colour patterns they point at in
/// `texture_data`. Each scene material has its record, a pattern placed in
/// model space as it is; a primitive placed in its model space by more than
/// the identity, whose material has a pattern, gets a copy of that record
/// whose pattern is placed by that primitive's `model_from_object` (see
/// `texture`).
struct MaterialTable<'s> {
    materials: &'s [Material],
    records: Vec<MaterialRecord>,
    texture_data: Vec<Vec4>,
    /// Each image's first texel, width, height and the sRGB table's offset
    /// (see `texture::encode`).
    images: Vec<[u32; 4]>,
    texels: Vec<u32>,
}

impl<'s> MaterialTable<'s> {
    fn new(materials: &'s [Material], images: &[TextureImage]) -> Self {
        let mut table = MaterialTable {
            materials,
            records: Vec::new(),
            texture_data: Vec::new(),
            images: Vec::new(),
            texels: Vec::new(),
        };
        // The sRGB table first, then each image's texels
        if !images.is_empty() {
            table.texture_data.extend(srgb_table());
        }
        for image in images {
            table.images.push([index(table.texels.len()), image.width, image.height, 0]);
            table.texels.extend_from_slice(&image.texels);
        }
        for m in materials {
            let pattern = table.pattern(m, DMat4::IDENTITY);
            table.records.push(MaterialRecord {
                color: m.color.extend(0.0),
                ambient: m.ambient,
                diffuse: m.diffuse,
                specular: m.specular,
                shininess: m.shininess,
                reflection: m.reflection,
                transparency: m.transparency,
                ior: m.ior,
                pattern,
                absorption: m.absorption.extend(0.0),
                flags: if m.fresnel { MATERIAL_FRESNEL } else { 0 },
                vertex_colors: 0,
                _pad: [0; 2],
            });
        }
        table
    }

    /// Appends the records of material `m`'s pattern (after those of the
    /// patterns it blends, if any) for a primitive placed by
    /// `model_from_object`, returning the offset of its own; `NO_PATTERN`
    /// for a constant colour.
    fn pattern(&mut self, m: &Material, model_from_object: DMat4) -> u32 {
        let Some(p) = m.pattern else { return NO_PATTERN };
        let mut subs = [NO_PATTERN; 2];
        let mut options = 0;
        for (sub, texture) in subs.iter_mut().zip(&m.textures) {
            if let Some(t) = texture {
                *sub = self.leaf(t, model_from_object);
                options |= OPTION_TEXTURES | if uses_uv(t) { OPTION_READS_UV } else { 0 };
            }
        }
        if options == 0 {
            return self.leaf(&p, model_from_object);
        }
        let offset = index(self.texture_data.len());
        self.texture_data.extend(encode(&p, model_from_object, [subs[0], subs[1], 0, 0], options));
        offset
    }

    /// Appends one pattern's record (see `texture::encode`), returning its
    /// offset.
    fn leaf(&mut self, p: &Pattern, model_from_object: DMat4) -> u32 {
        let offset = index(self.texture_data.len());
        let image = if p.kind == PATTERN_IMAGE { self.images[p.image as usize] } else { [0; 4] };
        self.texture_data.extend(encode(p, model_from_object, image, 0));
        offset
    }

    /// The material record index for primitive `o`: its material's, or a
    /// copy whose patterns are placed by `o`'s `model_from_object` where
    /// one reads the object-space point.
    fn for_object(&mut self, o: &Object) -> u32 {
        let m = &self.materials[o.material as usize];
        let placed = m.pattern.iter().chain(m.textures.iter().flatten()).any(|p| !uses_uv(p));
        if !placed || o.model_from_object == DMat4::IDENTITY {
            return o.material;
        }
        let mut record = self.records[o.material as usize];
        record.pattern = self.pattern(m, o.model_from_object);
        self.records.push(record);
        index(self.records.len() - 1)
    }
}

/// The world bounds of everything bounded in `scene`: its bounded
/// primitives, CSG trees and mesh instances (empty when nothing is
/// bounded): what a camera frames.
pub fn scene_bounds(scene: &Scene) -> Aabb {
    let objects =
        scene.objects.iter().filter_map(|o| object_bounds(&o.shape).map(|b| world_bounds(&b, &o.world_from_object)));
    let trees = scene.csg.iter().filter_map(|t| csg_bounds(&t.root));
    let instances = scene.instances.iter().map(|i| {
        let (lo, hi) = scene.meshes[i.mesh as usize].mesh.bounds();
        world_bounds(&Aabb::new(lo, hi), &i.world_from_object)
    });
    objects.chain(trees).chain(instances).fold(Aabb::EMPTY, |a, b| a.union(&b))
}

/// The world bounds of a CSG tree, or `None` when it is unbounded: a union
/// covers its children, an intersection lies in each bounded child, a
/// difference in its first child.
fn csg_bounds(node: &CsgNode) -> Option<Aabb> {
    match node {
        CsgNode::Leaf(o) => object_bounds(&o.shape).map(|b| world_bounds(&b, &o.world_from_object)),
        CsgNode::Node { op, children } => {
            let mut bounds = children.iter().map(csg_bounds);
            match op {
                CsgOp::Union | CsgOp::Merge => bounds.try_fold(Aabb::EMPTY, |acc, b| b.map(|b| acc.union(&b))),
                CsgOp::Difference => bounds.next().flatten(),
                CsgOp::Intersection => bounds.flatten().reduce(|a, b| {
                    let min = a.min.max(b.min);
                    // An empty overlap keeps a point box: the tree is empty
                    Aabb::new(min, a.max.min(b.max).max(min))
                }),
            }
        }
    }
}

/// Appends the postfix program of `node` to `ops` (see `csg::program`),
/// numbering its leaves from `first_leaf + leaves.len()` as they are met.
fn csg_postfix<'s>(node: &'s CsgNode, first_leaf: u32, leaves: &mut Vec<&'s Object>, ops: &mut Vec<(u32, u32)>) {
    match node {
        CsgNode::Leaf(o) => {
            ops.push((CSG_LEAF, first_leaf + index(leaves.len())));
            leaves.push(o);
        }
        CsgNode::Node { op, children } => {
            csg_postfix(&children[0], first_leaf, leaves, ops);
            for child in &children[1..] {
                csg_postfix(child, first_leaf, leaves, ops);
                ops.push((op.opcode(), 0));
            }
        }
    }
}

/// Sets the camera fields of `frame` from `cam` for the frame's image size
/// (`frame.width` by `frame.height`). The basis is computed in f64, then
/// stored in f32.
pub fn set_camera(frame: &mut FrameRecord, cam: &Camera) {
    let mut forward = (cam.look_at - cam.position).normalize();
    // A panorama keeps its poles on `up` and its horizon level: longitude 0
    // is the view direction's heading
    if cam.projection == Projection::Equirectangular {
        let pole = cam.up.normalize();
        forward = (forward - forward.dot(pole) * pole).normalize();
    }
    let right = forward.cross(cam.up).normalize();
    let up = right.cross(forward);
    let distance = (cam.look_at - cam.position).length();
    let mut half_height = (cam.fov_deg.to_radians() * 0.5).tan();
    // The orthographic image is as tall as the pinhole's view at the look_at distance
    if cam.projection == Projection::Orthographic {
        half_height *= distance;
    }
    let half_width = half_height * frame.width as f64 / frame.height as f64;
    frame.camera_origin = cam.position.as_vec3().extend(1.0);
    frame.camera_forward = forward.as_vec3().extend(0.0);
    frame.camera_right = (right * half_width).as_vec3().extend(0.0);
    frame.camera_up = (up * half_height).as_vec3().extend(0.0);
    let (projection, half_angle) = match cam.projection {
        Projection::Pinhole => (PROJECTION_PINHOLE, 0.0),
        Projection::Orthographic => (PROJECTION_ORTHOGRAPHIC, 0.0),
        Projection::Equirectangular => (PROJECTION_EQUIRECTANGULAR, 0.0),
        Projection::Fisheye(angle) => (PROJECTION_FISHEYE, angle.to_radians() * 0.5),
    };
    frame.projection = projection;
    let focal = cam.focal_distance.unwrap_or(distance);
    frame.lens = DVec4::new(cam.aperture * 0.5, focal, half_angle, 0.0).as_vec4();
}

/// The frame record of one render of `scene` with `options` applied: the
/// camera, the image size, the whole image as the tile, the samples from 0.
/// The options must already be valid (see `cli`): sizes in
/// `1..=MAX_IMAGE_SIDE`, spp >= 1, max_depth in `1..=MAX_TRACE_DEPTH`.
pub fn frame_record(scene: &Scene, options: &RenderOptions) -> FrameRecord {
    let width = options.width.unwrap_or(scene.camera.width);
    let height = options.height.unwrap_or(scene.camera.height);
    let spp = options.spp.unwrap_or(1);
    let mut frame = FrameRecord {
        camera_origin: Vec4::ZERO,
        camera_forward: Vec4::ZERO,
        camera_right: Vec4::ZERO,
        camera_up: Vec4::ZERO,
        width,
        height,
        tile_x: 0,
        tile_y: 0,
        tile_width: width,
        tile_height: height,
        spp,
        sample_base: 0,
        max_depth: options.max_depth.unwrap_or(scene.render.max_depth),
        pass_samples: spp,
        accumulate: 0,
        projection: PROJECTION_PINHOLE,
        lens: Vec4::ZERO,
        loop_check: LOOP_CHECK_ITERATIONS,
        _pad0: 0,
        _pad1: 0,
        _pad2: 0,
    };
    set_camera(&mut frame, &scene.camera);
    frame
}

/// Builds the scene's records and the frame record of one render of it
/// (see [`SceneData::new`] and [`frame_record`]).
pub fn build(scene: &Scene, options: &RenderOptions) -> (SceneData, FrameRecord) {
    (SceneData::new(scene), frame_record(scene, options))
}

/// Everything the renders of one scene read, in the layout both renderers
/// share, built once per scene: a camera move, a resize or another sample
/// count changes only the [`FrameRecord`].
#[derive(Debug, Clone)]
pub struct SceneData {
    /// The top-level primitives sorted by kind (`scene.kind_start` holds
    /// each kind's range; `scene.num_primitives` counts them), the CSG roots
    /// among them as kind `SHAPE_CSG`, then the CSG leaves.
    pub primitives: Vec<PrimitiveRecord>,
    /// Materials; index 0 is the default material.
    pub materials: Vec<MaterialRecord>,
    /// Lights.
    pub lights: Vec<LightRecord>,
    /// Shape parameters that do not fit in a primitive record (quadric
    /// coefficients, triangle vertices), indexed by `data_offset`.
    pub shape_data: Vec<Vec4>,
    /// Every BVH: one per shape kind over its bounded primitives (roots at
    /// `scene.kind_bvh`), one per mesh.
    pub bvh_nodes: Vec<BvhNode>,
    /// Mesh vertices, two vec4 each: (position, u), (normal, v).
    pub mesh_vertices: Vec<Vec4>,
    /// Mesh triangles: three absolute vertex indices and a material index.
    pub mesh_triangles: Vec<UVec4>,
    /// The sRGB decode table (64 vec4s, first, when the scene has images),
    /// then the materials' colour patterns, `texture::PATTERN_WORDS` vec4s
    /// each, at the offsets their materials hold (see `texture::encode`).
    pub texture_data: Vec<Vec4>,
    /// The images' texels, sRGB-encoded RGBA8 packed in a u32 each (red in
    /// the low byte), image after image, rows from the top.
    pub texels: Vec<u32>,
    /// The lighting settings and the kind tables.
    pub scene: SceneRecord,
}

impl SceneData {
    /// Builds the records of `scene`: primitives grouped by kind with each
    /// kind's BVH, CSG programs, meshes with their BVHs, materials, lights.
    pub fn new(scene: &Scene) -> SceneData {
        // Make every top-level record with its world bounds (None:
        // unbounded), grouped by kind: the GPU tests each kind in code of
        // its own. The CSG roots are kind SHAPE_CSG, the mesh instances
        // SHAPE_MESH; the CSG leaves follow all of them, visited only
        // through their trees
        let mut shape_data = Vec::new();
        let mut materials = MaterialTable::new(&scene.materials, &scene.images);
        let mut by_kind: Vec<Vec<(PrimitiveRecord, Option<Aabb>)>> = vec![Vec::new(); KIND_SLOTS];
        for o in &scene.objects {
            let bounds = object_bounds(&o.shape).map(|b| world_bounds(&b, &o.world_from_object));
            by_kind[o.shape.kind as usize].push((primitive(o, &mut shape_data, &mut materials), bounds));
        }
        let top_level = index(scene.objects.len() + scene.csg.len() + scene.instances.len());
        let mut leaves: Vec<&Object> = Vec::new();
        for tree in &scene.csg {
            // Each CSG root's program, with its leaves numbered after the roots
            let mut ops = Vec::new();
            csg_postfix(&tree.root, top_level, &mut leaves, &mut ops);
            let data_offset = index(shape_data.len());
            program::encode(&ops, &mut shape_data);
            let root = PrimitiveRecord {
                object_from_world: Mat4::IDENTITY,
                world_from_object: Mat4::IDENTITY,
                normal_from_object: [Vec4::X, Vec4::Y, Vec4::Z],
                kind: SHAPE_CSG,
                material: 0,
                flags: 0,
                data_offset,
                params: Vec4::ZERO,
            };
            by_kind[SHAPE_CSG as usize].push((root, csg_bounds(&tree.root)));
        }

        // Each mesh once: its BVH in its object space, its triangles in
        // that BVH's leaf order, then its instances
        let mut bvh_nodes: Vec<BvhNode> = Vec::new();
        let mut mesh_vertices: Vec<Vec4> = Vec::new();
        let mut mesh_triangles: Vec<UVec4> = Vec::new();
        let mut mesh_records = Vec::with_capacity(scene.meshes.len());
        for m in &scene.meshes {
            let mesh = &m.mesh;
            let boxes: Vec<Aabb> =
                mesh.triangles.iter().map(|t| Aabb::from_points(&t.map(|i| mesh.positions[i as usize]))).collect();
            let bvh = Bvh::new(&boxes);
            let node_base = index(bvh_nodes.len());
            let tri_base = index(mesh_triangles.len());
            let vertex_base = index(mesh_vertices.len() / 2);
            bvh_nodes.extend_from_slice(&bvh.nodes);
            for (i, p) in mesh.positions.iter().enumerate() {
                let uv = mesh.uvs.get(i).copied().unwrap_or_default();
                let n = mesh.normals.get(i).copied().unwrap_or_default();
                mesh_vertices.push(p.extend(uv.x));
                mesh_vertices.push(n.extend(uv.y));
            }
            // Its vertex colours, for its materials that show them
            if !mesh.colors.is_empty() {
                let vertex_colors = index(materials.texture_data.len()).wrapping_sub(vertex_base);
                materials.texture_data.extend(mesh.colors.iter().map(|c| c.extend(0.0)));
                let first = m.material_base as usize;
                for k in first..first + mesh.materials.len() {
                    if scene.materials[k].vertex_colors {
                        materials.records[k].flags |= MATERIAL_VERTEX_COLORS;
                        materials.records[k].vertex_colors = vertex_colors;
                    }
                }
            }
            for &t in &bvh.order {
                let [a, b, c] = mesh.triangles[t as usize].map(|i| vertex_base + i);
                let material = mesh.triangle_materials.get(t as usize).map_or(0, |&k| m.material_base + k);
                mesh_triangles.push(UVec4::new(a, b, c, material));
            }
            let bounds = Aabb::from_points(&mesh.positions);
            mesh_records.push((node_base, tri_base, !mesh.normals.is_empty(), bounds));
        }
        for inst in &scene.instances {
            let (node_base, tri_base, smooth, bounds) = mesh_records[inst.mesh as usize];
            let object_from_world = inst.world_from_object.inverse();
            let n = normal_from_object(&object_from_world).as_mat3();
            let mut flags = if smooth { FLAG_SMOOTH } else { 0 };
            if inst.material.is_none() {
                flags |= FLAG_MESH_MATERIALS;
            }
            let record = PrimitiveRecord {
                object_from_world: object_from_world.as_mat4(),
                world_from_object: inst.world_from_object.as_mat4(),
                normal_from_object: [n.x_axis.extend(0.0), n.y_axis.extend(0.0), n.z_axis.extend(0.0)],
                kind: SHAPE_MESH,
                material: inst.material.unwrap_or(0),
                flags,
                data_offset: tri_base,
                // Exact in f32: the node buffer holds far fewer than 2^24 nodes
                params: Vec4::new(node_base as f32, 0.0, 0.0, 0.0),
            };
            by_kind[SHAPE_MESH as usize].push((record, Some(world_bounds(&bounds, &inst.world_from_object))));
        }

        // Each kind's range: the bounded records in the order of the
        // leaves of the kind's BVH, then the unbounded ones
        let mut primitives = Vec::with_capacity(top_level as usize + leaves.len());
        let mut kind_start = [0u32; KIND_SLOTS];
        let mut kind_bounded = [0u32; KIND_SLOTS];
        let mut kind_bvh = [0u32; KIND_SLOTS];
        for (k, records) in by_kind.iter().enumerate() {
            kind_start[k] = index(primitives.len());
            // A kind with only a few bounded primitives is cheaper to loop
            // over; CSG trees are dear enough that even one is worth its box
            // test (a mesh instance's walk starts with its mesh's box anyway)
            let min = if k == SHAPE_CSG as usize { 1 } else { MIN_BVH_ITEMS };
            let few = records.iter().filter(|r| r.1.is_some()).count() < min;
            let (bounded, unbounded): (Vec<&(PrimitiveRecord, Option<Aabb>)>, Vec<_>) =
                records.iter().partition(|r| r.1.is_some() && !few);
            let boxes: Vec<Aabb> = bounded.iter().filter_map(|r| r.1).collect();
            let bvh = Bvh::new(&boxes);
            kind_bvh[k] = index(bvh_nodes.len());
            bvh_nodes.extend_from_slice(&bvh.nodes);
            primitives.extend(bvh.order.iter().map(|&i| bounded[i as usize].0));
            kind_bounded[k] = index(primitives.len());
            primitives.extend(unbounded.iter().map(|r| r.0));
        }
        let quads = |a: &[u32; KIND_SLOTS]| std::array::from_fn(|i| UVec4::from_slice(&a[4 * i..4 * i + 4]));
        let record = SceneRecord {
            background: scene.render.background.extend(0.0),
            ambient_light: scene.render.ambient_light.extend(0.0),
            num_primitives: top_level,
            num_lights: index(scene.lights.len()),
            min_weight: scene.render.min_weight,
            flags: if scene.render.transparent_shadows { SCENE_TRANSPARENT_SHADOWS } else { 0 },
            kind_start: quads(&kind_start),
            kind_bounded: quads(&kind_bounded),
            kind_bvh: quads(&kind_bvh),
            environment: UVec4::ZERO,
            environment_map: Vec4::ZERO,
        };
        for leaf in leaves {
            primitives.push(primitive(leaf, &mut shape_data, &mut materials));
        }

        let MaterialTable { records: materials, mut texture_data, texels, .. } = materials;

        // The environment's texels after the patterns', one vec4 each
        let mut record = record;
        if let Some(env) = &scene.environment {
            record.environment = UVec4::new(index(texture_data.len()), env.width, env.height, 0);
            texture_data.extend(env.texels.iter().map(|t| t.extend(0.0)));
            let (sin, cos) = scene.render.environment_rotate.sin_cos();
            #[expect(clippy::cast_possible_truncation, reason = "a sine and a cosine")]
            let (sin, cos) = (sin as f32, cos as f32);
            record.environment_map = Vec4::new(scene.render.environment_intensity, cos, sin, 0.0);
        }

        let lights = scene
            .lights
            .iter()
            .map(|l| match *l {
                Light::Point { position, radiance, fade } => LightRecord {
                    vector: position.as_vec3().extend(1.0),
                    radiance: radiance.extend(0.0),
                    axis: Vec4::ZERO,
                    cone: Vec4::new(1.0, 0.0, fade.distance, fade.power),
                    kind: LIGHT_POINT,
                    samples: [1, 1],
                    _pad: 0,
                },
                Light::Directional { direction, radiance } => LightRecord {
                    vector: (-direction).as_vec3().extend(0.0),
                    radiance: radiance.extend(0.0),
                    axis: Vec4::ZERO,
                    cone: Vec4::new(1.0, 0.0, 1.0, 0.0),
                    kind: LIGHT_DIRECTIONAL,
                    samples: [1, 1],
                    _pad: 0,
                },
                Light::Spot { position, axis, radius, falloff, tightness, radiance, fade } => {
                    #[expect(clippy::cast_possible_truncation, reason = "cosines, in [0, 1]")]
                    let (cos_radius, cos_falloff) = (radius.cos() as f32, falloff.cos() as f32);
                    LightRecord {
                        vector: position.as_vec3().extend(1.0),
                        radiance: radiance.extend(0.0),
                        axis: axis.as_vec3().extend(cos_falloff),
                        cone: Vec4::new(cos_radius, tightness, fade.distance, fade.power),
                        kind: LIGHT_SPOT,
                        samples: [1, 1],
                        _pad: 0,
                    }
                }
                Light::Rect { center, axis1, axis2, samples, radiance } => LightRecord {
                    vector: center.as_vec3().extend(1.0),
                    radiance: radiance.extend(0.0),
                    axis: axis1.as_vec3().extend(0.0),
                    cone: axis2.as_vec3().extend(0.0),
                    kind: LIGHT_RECT,
                    samples,
                    _pad: 0,
                },
                Light::Sphere { center, radius, samples, radiance } => LightRecord {
                    vector: center.as_vec3().extend(1.0),
                    radiance: radiance.extend(0.0),
                    axis: DVec4::new(radius, 0.0, 0.0, 0.0).as_vec4(),
                    cone: Vec4::ZERO,
                    kind: LIGHT_SPHERE,
                    samples,
                    _pad: 0,
                },
            })
            .collect();

        SceneData {
            primitives,
            materials,
            lights,
            shape_data,
            bvh_nodes,
            mesh_vertices,
            mesh_triangles,
            texture_data,
            texels,
            scene: record,
        }
    }

    /// The shape kind tags present (top-level or CSG leaves), sorted, each
    /// once.
    pub fn kinds(&self) -> Vec<u32> {
        let mut kinds: Vec<u32> = self.primitives.iter().map(|p| p.kind).collect();
        kinds.sort_unstable();
        kinds.dedup();
        kinds
    }

    /// The kind tags of the top-level primitives (CSG roots and mesh
    /// instances among them), sorted, each once.
    pub fn top_kinds(&self) -> Vec<u32> {
        let top = self.scene.num_primitives as usize;
        let mut kinds: Vec<u32> = self.primitives[..top].iter().map(|p| p.kind).collect();
        kinds.sort_unstable();
        kinds.dedup();
        kinds
    }

    /// The kind tags of the CSG trees' leaves (the primitives stored after
    /// the top-level ones), sorted, each once.
    pub fn leaf_kinds(&self) -> Vec<u32> {
        let top = self.scene.num_primitives as usize;
        let mut kinds: Vec<u32> = self.primitives[top..].iter().map(|p| p.kind).collect();
        kinds.sort_unstable();
        kinds.dedup();
        kinds
    }

    /// The pattern kinds the materials use, a bit per `texture::PATTERN_*`
    /// tag, with `PATTERNS_UV` where one reads surface coordinates (read
    /// from their records) and `PATTERNS_VERTEX_COLORS` where a material
    /// shows a mesh's vertex colours.
    pub fn pattern_kinds(&self) -> u32 {
        let kind = |offset: u32| 1u32 << self.texture_data[offset as usize + 6].x.to_bits();
        let used = self.materials.iter().filter(|m| m.pattern != NO_PATTERN);
        let bits = used.map(|m| {
            let words = [6, 7].map(|w| self.texture_data[m.pattern as usize + w]);
            let options = words[0].w.to_bits();
            let mut bits = kind(m.pattern);
            if options & OPTION_READS_UV != 0 {
                bits |= PATTERNS_UV;
            }
            if options & OPTION_TEXTURES != 0 {
                let subs = [words[1].x.to_bits(), words[1].y.to_bits()];
                bits |= subs.iter().filter(|&&s| s != NO_PATTERN).map(|&s| kind(s)).fold(0, |a, b| a | b);
            }
            bits
        });
        let vertex_colors = self.materials.iter().any(|m| m.flags & MATERIAL_VERTEX_COLORS != 0);
        bits.fold(if vertex_colors { PATTERNS_VERTEX_COLORS } else { 0 }, |a, b| a | b)
    }

    /// The kinds whose top-level primitives have a BVH (the others are
    /// tested in plain loops), sorted.
    pub fn walked_kinds(&self) -> Vec<u32> {
        (0..index(KIND_SLOTS))
            .filter(|&k| {
                let (start, bounded, _, _) = kind_range(&self.scene, k);
                bounded > start
            })
            .collect()
    }
}
