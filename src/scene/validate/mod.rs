//! Turns a [`SceneFile`] into a [`Scene`], or into the first problem found,
//! located at the offending value.
//!
//! [`validate`] walks the file in order: the camera, render settings, lights
//! and materials (`settings`), then each object: a primitive (`objects`), a
//! CSG tree (`csg`) or a mesh (`meshes`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3, Vec3};
use toml::Spanned;

use super::format::{Color, ObjectDesc, SceneFile};
use super::{CsgObject, Material, MeshInstance, Object, Scene, SceneMesh, TextureImage};
use crate::csg::{CsgOp, CSG_MAX_INTERVALS, CSG_MAX_STACK};
use crate::error::SceneError;
use crate::mesh::Mesh;

mod csg;
mod meshes;
mod objects;
mod settings;

use csg::{place_leaf, validate_csg, validate_node_keys, NodeParts};
pub use meshes::mesh_file_key;
pub use meshes::MAX_GENERATED_TRIANGLES;
use meshes::{validate_mesh, validate_patches};
use objects::validate_object;
use settings::{validate_camera, validate_environment, validate_light, validate_material, validate_render};

/// The largest image side accepted, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Validation context: where errors point.
struct Ctx<'a> {
    path: &'a Path,
    source: &'a str,
    /// The images the image patterns read so far, each once.
    images: std::cell::RefCell<Vec<TextureImage>>,
    /// Meshes already loaded, by the mesh object's source key (the
    /// canonical path of its file): used instead of reading the file again.
    preloaded: std::cell::RefCell<HashMap<String, Mesh>>,
}

impl Ctx<'_> {
    fn err<T>(&self, span: std::ops::Range<usize>, message: impl Into<String>) -> Result<T, SceneError> {
        Err(self.located(span, message.into()))
    }

    /// The error `message` located at the start of `span`.
    fn located(&self, span: std::ops::Range<usize>, message: String) -> SceneError {
        SceneError::at(self.path, self.source, Some(span.start), message)
    }

    /// `n` as a u32 record index, or an error at `span` when the scene
    /// holds more `what` than a u32 counts.
    fn index(&self, n: usize, span: std::ops::Range<usize>, what: &str) -> Result<u32, SceneError> {
        u32::try_from(n).or_else(|_| self.err(span, format!("the scene has more {what} than glint can index (2^32)")))
    }

    fn finite3(&self, v: &Spanned<[f64; 3]>, what: &str) -> Result<DVec3, SceneError> {
        let d = DVec3::from(*v.get_ref());
        if !d.is_finite() {
            return self.err(v.span(), format!("{what} must be finite"));
        }
        Ok(d)
    }

    fn color(&self, v: &Spanned<Color>, what: &str) -> Result<Vec3, SceneError> {
        let c = DVec3::from(v.get_ref().0);
        if !c.is_finite() || c.min_element() < 0.0 {
            return self.err(v.span(), format!("{what} must be finite and not negative"));
        }
        Ok(c.as_vec3())
    }

    /// A number in `[lo, hi]` (`hi` may be infinite), or the default.
    fn number(&self, v: &Option<Spanned<f64>>, what: &str, default: f64, lo: f64, hi: f64) -> Result<f64, SceneError> {
        let Some(v) = v else { return Ok(default) };
        let x = *v.get_ref();
        if !x.is_finite() || x < lo || x > hi {
            let range = if hi.is_infinite() { format!("at least {lo}") } else { format!("between {lo} and {hi}") };
            return self.err(v.span(), format!("{what} must be {range}, not {x}"));
        }
        Ok(x)
    }

    /// [`Ctx::number`] rounded once to the f32 the scene stores. The range
    /// is checked on the value as written; one past f32's range (only an
    /// unbounded key allows it) becomes infinite.
    #[expect(clippy::cast_possible_truncation, reason = "f32 is the storage type; the range is checked in f64 first")]
    fn number_f32(
        &self,
        v: &Option<Spanned<f64>>,
        what: &str,
        default: f64,
        lo: f64,
        hi: f64,
    ) -> Result<f32, SceneError> {
        self.number(v, what, default, lo, hi).map(|x| x as f32)
    }
}

/// Validates a parsed scene file.
pub fn validate(path: &Path, source: &str, file: SceneFile) -> Result<Scene, SceneError> {
    validate_with_meshes(path, source, file, Vec::new())
}

/// Validates a parsed scene file whose mesh objects may name the meshes of
/// `meshes`, already loaded (and checked) from a file and its glTF scene
/// if one was picked: those are used as they are rather than read again.
pub fn validate_with_meshes(
    path: &Path,
    source: &str,
    file: SceneFile,
    meshes: Vec<(PathBuf, Option<usize>, Mesh)>,
) -> Result<Scene, SceneError> {
    let preloaded = meshes.into_iter().map(|(file, scene, mesh)| (mesh_file_key(&file, scene), mesh)).collect();
    let ctx = Ctx {
        path,
        source,
        images: std::cell::RefCell::new(Vec::new()),
        preloaded: std::cell::RefCell::new(preloaded),
    };
    let camera = validate_camera(&ctx, &file)?;
    let mut render = validate_render(&ctx, &file)?;
    let environment = validate_environment(&ctx, &file, &mut render)?;
    let lights = file.light.iter().map(|l| validate_light(&ctx, l)).collect::<Result<Vec<_>, _>>()?;

    // Named materials first, in file order of their names; index 0 is the
    // default material for objects that name none.
    let mut materials = vec![Material::default()];
    let mut by_name = HashMap::new();
    for (name, desc) in &file.material {
        let m = validate_material(&ctx, desc.get_ref())?;
        by_name.insert(name.clone(), ctx.index(materials.len(), desc.span(), "materials")?);
        materials.push(m);
    }

    let mut placed = Placed {
        objects: Vec::with_capacity(file.object.len()),
        csg: Vec::new(),
        meshes: Vec::new(),
        instances: Vec::new(),
        mesh_index: HashMap::new(),
    };
    let mut mats = Materials { list: materials, by_name };
    for (index, obj) in file.object.iter().enumerate() {
        let label = object_label(obj.get_ref(), &format!("object {}", index + 1));
        validate_top(&ctx, &label, obj, &Inherited::top(), &mut mats, &mut placed)?;
    }

    Ok(Scene {
        path: path.to_path_buf(),
        camera,
        render,
        lights,
        materials: mats.list,
        objects: placed.objects,
        csg: placed.csg,
        meshes: placed.meshes,
        instances: placed.instances,
        images: ctx.images.take(),
        environment,
    })
}

/// The materials so far and the names of the named ones.
struct Materials {
    list: Vec<Material>,
    by_name: HashMap<String, u32>,
}

/// The validated objects so far.
struct Placed {
    objects: Vec<Object>,
    csg: Vec<CsgObject>,
    meshes: Vec<SceneMesh>,
    instances: Vec<MeshInstance>,
    /// Each mesh source already loaded, by its key (canonical path or
    /// generator parameters): instances share it.
    mesh_index: HashMap<String, u32>,
}

/// What a CSG node hands down to its children.
struct Inherited {
    /// The composed placement of the nodes above.
    world_from_node: DMat4,
    /// The material of a child that names none.
    material: u32,
    /// The material every leaf below must show: set by a `difference` with
    /// a material of its own, for the surfaces its cutters leave.
    forced: Option<u32>,
}

impl Inherited {
    fn top() -> Self {
        Self { world_from_node: DMat4::IDENTITY, material: 0, forced: None }
    }
}

/// `object `name`` when the object has a name, else `fallback`.
fn object_label(o: &ObjectDesc, fallback: &str) -> String {
    match &o.name {
        Some(n) => format!("object `{}`", n.get_ref()),
        None => fallback.to_owned(),
    }
}

/// Validates a top-level object (or a child of a top-level `union`, which
/// is the same as an object of its own) into `placed`.
fn validate_top(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    inherited: &Inherited,
    mats: &mut Materials,
    placed: &mut Placed,
) -> Result<(), SceneError> {
    let o = obj.get_ref();
    if o.kind.get_ref() == "mesh" {
        let instance = validate_mesh(ctx, label, obj, inherited, mats, placed)?;
        placed.instances.push(instance);
        return Ok(());
    }
    if o.kind.get_ref() == "bicubic_patch" {
        let instance = validate_patches(ctx, label, obj, inherited, mats, placed)?;
        placed.instances.push(instance);
        return Ok(());
    }
    match CsgOp::from_name(o.kind.get_ref()) {
        None => {
            let mut object = validate_object(ctx, label, obj, mats, inherited.material)?;
            place_leaf(ctx, label, obj, &mut object, inherited)?;
            placed.objects.push(object);
        }
        Some(CsgOp::Union) => {
            // A union at the top is its children placed separately
            let NodeParts { children, down, .. } = validate_node_keys(ctx, label, obj, inherited, mats)?;
            for (k, child) in children.iter().enumerate() {
                let child_label = object_label(child.get_ref(), &format!("{label}, child {}", k + 1));
                validate_top(ctx, &child_label, child, &down, mats, placed)?;
            }
        }
        Some(_) => {
            let (root, bound) = validate_csg(ctx, label, obj, inherited, mats)?;
            if bound.intervals as usize > CSG_MAX_INTERVALS {
                return ctx.err(
                    o.kind.span(),
                    format!(
                        "{label}: this tree can produce {} intervals along a ray, more than the {CSG_MAX_INTERVALS} \
                         the GPU holds; use `merge` for opaque unions or split the tree into separate objects",
                        bound.intervals
                    ),
                );
            }
            if bound.stack as usize > CSG_MAX_STACK {
                return ctx.err(
                    o.kind.span(),
                    format!(
                        "{label}: this tree nests too deep for the GPU (it needs {} lists on the evaluation stack, \
                         which holds {CSG_MAX_STACK}); put nested operations in the first child where you can",
                        bound.stack
                    ),
                );
            }
            placed.csg.push(CsgObject { label: label.to_owned(), root });
        }
    }
    Ok(())
}
