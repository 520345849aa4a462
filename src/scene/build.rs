//! The build step: a validated [`Scene`] plus per-render options become the
//! flat records that both renderers read. The CPU reference path reads the
//! very same records that are uploaded to the GPU, so the two consume
//! identical data.

use glam::{Mat4, UVec4, Vec4};

use super::transform::normal_from_object;
use super::{Camera, CsgNode, Light, Object, Scene};
use crate::csg::{program, CSG_LEAF};
use crate::gpu::layout::{GpuFrame, GpuLight, GpuMaterial, GpuPrimitive, LIGHT_DIRECTIONAL, LIGHT_POINT};
use crate::shapes::SHAPE_CSG;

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

/// The GPU record of a placed primitive, appending its shape data.
fn primitive(o: &Object, shape_data: &mut Vec<Vec4>) -> GpuPrimitive {
    let object_from_world = o.world_from_object.inverse();
    let n = normal_from_object(&object_from_world).as_mat3();
    let data_offset = shape_data.len() as u32;
    shape_data.extend(o.shape.data());
    GpuPrimitive {
        object_from_world: object_from_world.as_mat4(),
        world_from_object: o.world_from_object.as_mat4(),
        normal_from_object: [n.x_axis.extend(0.0), n.y_axis.extend(0.0), n.z_axis.extend(0.0)],
        kind: o.shape.kind(),
        material: o.material,
        flags: o.shape.flags(),
        data_offset,
        params: o.shape.params(),
    }
}

/// Appends the postfix program of `node` to `ops` (see `csg::program`),
/// numbering its leaves from `first_leaf + leaves.len()` as they are met.
fn csg_postfix<'s>(node: &'s CsgNode, first_leaf: u32, leaves: &mut Vec<&'s Object>, ops: &mut Vec<(u32, u32)>) {
    match node {
        CsgNode::Leaf(o) => {
            ops.push((CSG_LEAF, first_leaf + leaves.len() as u32));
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
pub fn set_camera(frame: &mut GpuFrame, cam: &Camera) {
    let forward = (cam.look_at - cam.position).normalize();
    let right = forward.cross(cam.up).normalize();
    let up = right.cross(forward);
    let half_height = (cam.fov_deg.to_radians() * 0.5).tan();
    let half_width = half_height * frame.width as f64 / frame.height as f64;
    frame.camera_origin = cam.position.as_vec3().extend(1.0);
    frame.camera_forward = forward.as_vec3().extend(0.0);
    frame.camera_right = (right * half_width).as_vec3().extend(0.0);
    frame.camera_up = (up * half_height).as_vec3().extend(0.0);
}

/// Everything one render reads, in GPU layout.
#[derive(Debug, Clone)]
pub struct SceneData {
    /// The top-level primitives sorted by kind (`frame.kind_start` holds
    /// each kind's range; `frame.num_primitives` counts them), the CSG roots
    /// among them as kind `SHAPE_CSG`, then the CSG leaves.
    pub primitives: Vec<GpuPrimitive>,
    /// Materials; index 0 is the default material.
    pub materials: Vec<GpuMaterial>,
    /// Lights.
    pub lights: Vec<GpuLight>,
    /// Shape parameters that do not fit in a primitive record (quadric
    /// coefficients, triangle vertices), indexed by `data_offset`.
    pub shape_data: Vec<Vec4>,
    /// Camera and settings; the tile fields cover the whole image.
    pub frame: GpuFrame,
}

impl SceneData {
    /// Builds the render records of `scene` with `options` applied.
    /// The options must already be valid (see `cli`): sizes in
    /// `1..=MAX_IMAGE_SIDE`, spp >= 1, max_depth in `1..=MAX_TRACE_DEPTH`.
    pub fn build(scene: &Scene, options: &RenderOptions) -> SceneData {
        let width = options.width.unwrap_or(scene.camera.width);
        let height = options.height.unwrap_or(scene.camera.height);

        let mut frame = GpuFrame {
            camera_origin: Vec4::ZERO,
            camera_forward: Vec4::ZERO,
            camera_right: Vec4::ZERO,
            camera_up: Vec4::ZERO,
            background: scene.render.background.extend(0.0),
            ambient_light: scene.render.ambient_light.extend(0.0),
            width,
            height,
            tile_x: 0,
            tile_y: 0,
            tile_width: width,
            tile_height: height,
            spp: options.spp.unwrap_or(1),
            sample_base: 0,
            max_depth: options.max_depth.unwrap_or(scene.render.max_depth),
            num_primitives: scene.objects.len() as u32,
            num_lights: scene.lights.len() as u32,
            min_weight: scene.render.min_weight,
            pass_samples: options.spp.unwrap_or(1),
            accumulate: 0,
            _pad0: 0,
            _pad1: 0,
            kind_start: [UVec4::ZERO; 4],
            kind_bounded: [UVec4::ZERO; 4],
            kind_bvh: [UVec4::ZERO; 4],
        };
        set_camera(&mut frame, &scene.camera);

        // Order the primitives by kind (stably, so scene order stays within
        // a kind): the GPU tests each kind in a loop of its own. The CSG
        // roots follow (kind SHAPE_CSG), then the CSG leaves, which no loop
        // visits directly
        let mut objects: Vec<_> = scene.objects.iter().collect();
        objects.sort_by_key(|o| o.shape.kind());
        let top_level = (objects.len() + scene.csg.len()) as u32;
        let mut kind_start = [0u32; 16];
        for (k, start) in kind_start.iter_mut().enumerate() {
            let below = objects.iter().filter(|o| o.shape.kind() < k as u32).count();
            let csg = if SHAPE_CSG < k as u32 { scene.csg.len() } else { 0 };
            *start = (below + csg) as u32;
        }
        frame.kind_start = [0, 4, 8, 12].map(|i| UVec4::from_slice(&kind_start[i..i + 4]));
        frame.num_primitives = top_level;

        // Invert each placement in f64, then store the matrices in f32
        let mut shape_data = Vec::new();
        let mut primitives: Vec<GpuPrimitive> = objects.iter().map(|o| primitive(o, &mut shape_data)).collect();

        // Each CSG root's program, with its leaves numbered after the roots
        let mut leaves: Vec<&Object> = Vec::new();
        for tree in &scene.csg {
            let mut ops = Vec::new();
            csg_postfix(&tree.root, top_level, &mut leaves, &mut ops);
            let data_offset = shape_data.len() as u32;
            program::encode(&ops, &mut shape_data);
            primitives.push(GpuPrimitive {
                object_from_world: Mat4::IDENTITY,
                world_from_object: Mat4::IDENTITY,
                normal_from_object: [Vec4::X, Vec4::Y, Vec4::Z],
                kind: SHAPE_CSG,
                material: 0,
                flags: 0,
                data_offset,
                params: Vec4::ZERO,
            });
        }
        for leaf in leaves {
            primitives.push(primitive(leaf, &mut shape_data));
        }

        let materials = scene
            .materials
            .iter()
            .map(|m| GpuMaterial {
                color: m.color.extend(0.0),
                ambient: m.ambient,
                diffuse: m.diffuse,
                specular: m.specular,
                shininess: m.shininess,
                reflection: m.reflection,
                transparency: m.transparency,
                ior: m.ior,
                _pad: 0.0,
            })
            .collect();

        let lights = scene
            .lights
            .iter()
            .map(|l| match *l {
                Light::Point { position, radiance } => GpuLight {
                    vector: position.as_vec3().extend(1.0),
                    radiance: radiance.extend(0.0),
                    kind: LIGHT_POINT,
                    _pad: [0; 3],
                },
                Light::Directional { direction, radiance } => GpuLight {
                    vector: (-direction).as_vec3().extend(0.0),
                    radiance: radiance.extend(0.0),
                    kind: LIGHT_DIRECTIONAL,
                    _pad: [0; 3],
                },
            })
            .collect();

        SceneData { primitives, materials, lights, shape_data, frame }
    }

    /// The shape kind tags present (top-level or CSG leaves), sorted, each
    /// once.
    pub fn kinds(&self) -> Vec<u32> {
        let mut kinds: Vec<u32> = self.primitives.iter().map(|p| p.kind).collect();
        kinds.sort_unstable();
        kinds.dedup();
        kinds
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.frame.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.frame.height
    }
}
