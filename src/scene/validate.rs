//! Turns a [`SceneFile`] into a [`Scene`], or into the first problem found,
//! located at the offending value.

use std::collections::HashMap;
use std::path::Path;

use glam::{DMat4, DQuat, DVec3, Vec3};
use toml::Spanned;

use super::format::{Color, LightDesc, MaterialDesc, MaterialRef, ObjectDesc, SceneFile};
use super::transform::{check_placement, op_matrix, TransformProblem};
use super::{
    Camera, CsgNode, CsgObject, Light, Material, MeshInstance, Object, RenderSettings, Scene, SceneMesh,
    MAX_TRACE_DEPTH,
};
use crate::csg::{leaf_interval_bound, CsgOp, TreeBound, CSG_MAX_INTERVALS, CSG_MAX_STACK};
use crate::error::SceneError;
use crate::shapes::Shape;

/// The largest image side accepted, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16384;

/// Validation context: where errors point.
struct Ctx<'a> {
    path: &'a Path,
    source: &'a str,
}

impl Ctx<'_> {
    fn err<T>(&self, span: std::ops::Range<usize>, message: impl Into<String>) -> Result<T, SceneError> {
        Err(SceneError::at(self.path, self.source, Some(span.start), message))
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
}

/// Validates a parsed scene file.
pub fn validate(path: &Path, source: &str, file: SceneFile) -> Result<Scene, SceneError> {
    let ctx = Ctx { path, source };
    let camera = validate_camera(&ctx, &file)?;
    let render = validate_render(&ctx, &file)?;
    let lights = file.light.iter().map(|l| validate_light(&ctx, l)).collect::<Result<Vec<_>, _>>()?;

    // Named materials first, in file order of their names; index 0 is the
    // default material for objects that name none.
    let mut materials = vec![Material::default()];
    let mut by_name = HashMap::new();
    for (name, desc) in &file.material {
        let m = validate_material(&ctx, desc.get_ref())?;
        by_name.insert(name.clone(), materials.len() as u32);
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

/// The keys of a mesh beyond the common ones.
const MESH_KEYS: &[&str] = &["file", "generate", "triangles", "bump"];

/// The largest `triangles` a generated mesh may ask for.
pub const MAX_GENERATED_TRIANGLES: i64 = 50_000_000;

/// Validates a `mesh` object: loads its file (or generates it) once per
/// source, and places an instance of it.
fn validate_mesh(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    inherited: &Inherited,
    mats: &mut Materials,
    placed: &mut Placed,
) -> Result<MeshInstance, SceneError> {
    let o = obj.get_ref();
    for (key, span) in shape_keys(o) {
        if let (Some(span), false) = (span, MESH_KEYS.contains(&key)) {
            return ctx.err(span, format!("{label}: `{key}` is not a key of a mesh"));
        }
    }
    if let Some(c) = &o.children {
        return ctx.err(c.span(), format!("{label}: `children` belongs to CSG nodes, not a mesh"));
    }
    // Find the source: a file, or a generator with its parameters
    let (key, source) = match (&o.file, &o.generate) {
        (Some(f), None) => {
            for (k, v) in
                [("triangles", o.triangles.as_ref().map(|v| v.span())), ("bump", o.bump.as_ref().map(|v| v.span()))]
            {
                if let Some(span) = v {
                    return ctx.err(span, format!("{label}: `{k}` goes with `generate`, not with `file`"));
                }
            }
            let path = ctx.path.parent().unwrap_or(Path::new("")).join(f.get_ref());
            let key = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
            (key.display().to_string(), MeshSource::File(path, f.span()))
        }
        (None, Some(g)) => {
            let triangles = match &o.triangles {
                Some(t) if (1..=MAX_GENERATED_TRIANGLES).contains(t.get_ref()) => *t.get_ref() as usize,
                Some(t) => {
                    return ctx.err(
                        t.span(),
                        format!(
                            "{label}: triangles must be between 1 and {MAX_GENERATED_TRIANGLES}, not {}",
                            t.get_ref()
                        ),
                    )
                }
                None => 10_000,
            };
            let bump = ctx.number(&o.bump, "bump", 0.0, 0.0, 0.5)? as f32;
            if o.bump.is_some() && g.get_ref() != "sphere" {
                return ctx.err(
                    o.bump.as_ref().map(|b| b.span()).unwrap_or(g.span()),
                    format!("{label}: `bump` is only for `generate = \"sphere\"`"),
                );
            }
            let kind = match g.get_ref().as_str() {
                "sphere" => Generator::Sphere,
                "torus" => Generator::Torus,
                "height_field" => Generator::HeightField,
                other => {
                    return ctx.err(
                        g.span(),
                        format!("{label}: unknown generator `{other}` (expected `sphere`, `torus` or `height_field`)"),
                    )
                }
            };
            (format!("{}:{triangles}:{bump}", g.get_ref()), MeshSource::Generated(kind, triangles, bump))
        }
        (Some(f), Some(_)) => {
            return ctx.err(f.span(), format!("{label}: a mesh has either `file` or `generate`, not both"))
        }
        (None, None) => return ctx.err(obj.span(), format!("{label}: a mesh needs `file` (or `generate`)")),
    };

    // Load it once; later instances share it
    let mesh = match placed.mesh_index.get(&key) {
        Some(&i) => i,
        None => {
            let (mesh, file) = match source {
                MeshSource::File(path, span) => match crate::mesh::load(&path) {
                    Ok(m) => (m, Some(path)),
                    Err(e) => return ctx.err(span, format!("{label}: {e}")),
                },
                MeshSource::Generated(kind, n, bump) => (generated_mesh(kind, n, bump), None),
            };
            if mesh.dropped_degenerate > 0 {
                eprintln!("{label}: dropped {} degenerate triangles of {key}", mesh.dropped_degenerate);
            }
            let material_base = mats.list.len() as u32;
            mats.list.extend(mesh.materials.iter().map(|m| m.material));
            placed.meshes.push(SceneMesh { source: key.clone(), file, mesh: std::sync::Arc::new(mesh), material_base });
            let i = (placed.meshes.len() - 1) as u32;
            placed.mesh_index.insert(key, i);
            i
        }
    };
    let world_from_object = inherited.world_from_node * transform_matrix(ctx, label, obj, DMat4::IDENTITY)?;
    if let Err(problem) = check_placement(&world_from_object) {
        return ctx.err(obj.span(), format!("{label}: {}", describe(problem)));
    }
    // A mesh in a top-level union that names a material takes it (index 0,
    // the default, means no node above named one: the file's materials show)
    let from_node = (inherited.material != 0).then_some(inherited.material);
    let material = object_material(ctx, label, o, mats)?.or(from_node);
    Ok(MeshInstance { mesh, world_from_object, material })
}

/// Where a mesh comes from.
enum MeshSource {
    File(std::path::PathBuf, std::ops::Range<usize>),
    Generated(Generator, usize, f32),
}

/// The procedural meshes.
#[derive(Clone, Copy)]
enum Generator {
    Sphere,
    Torus,
    HeightField,
}

/// A procedural mesh of about `n` triangles.
fn generated_mesh(kind: Generator, n: usize, bump: f32) -> crate::mesh::Mesh {
    use crate::mesh::generate;
    match kind {
        Generator::Sphere => generate::uv_sphere_with_triangles(n, bump),
        Generator::Torus => {
            // 2 * major * minor triangles with major = 3 minor
            let minor = ((n as f64 / 6.0).sqrt().round() as u32).max(3);
            generate::torus(3 * minor, minor, 1.0, 0.35)
        }
        Generator::HeightField => {
            // 2 (k - 1)^2 triangles on a k x k grid
            // 2 k^2 triangles on k x k cells
            let k = ((n as f64 / 2.0).sqrt().round() as u32).max(1);
            generate::height_field(k, 1)
        }
    }
}

/// Checks a CSG node's own keys and children count; returns its children,
/// what they inherit and the node's own material.
fn validate_node_keys<'o>(
    ctx: &Ctx,
    label: &str,
    obj: &'o Spanned<ObjectDesc>,
    inherited: &Inherited,
    mats: &mut Materials,
) -> Result<NodeParts<'o>, SceneError> {
    let o = obj.get_ref();
    let type_name = o.kind.get_ref();
    let a = if type_name.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
    for (key, span) in shape_keys(o) {
        if let Some(span) = span {
            return ctx.err(span, format!("{label}: `{key}` is not a key of a {type_name} (a CSG node)"));
        }
    }
    let children = match &o.children {
        Some(c) if c.get_ref().len() >= 2 => c.get_ref().as_slice(),
        Some(c) => {
            return ctx.err(
                c.span(),
                format!("{label}: {a} {type_name} needs at least two children, not {}", c.get_ref().len()),
            )
        }
        None => {
            return ctx.err(
                obj.span(),
                format!("{label}: {a} {type_name} needs at least two children (`[[object.children]]` tables)"),
            )
        }
    };
    let world_from_node = inherited.world_from_node * transform_matrix(ctx, label, obj, DMat4::IDENTITY)?;
    let own = object_material(ctx, label, o, mats)?;
    let down = Inherited { world_from_node, material: own.unwrap_or(inherited.material), forced: inherited.forced };
    Ok(NodeParts { children, down, own })
}

/// A CSG node's children, what they inherit and its own material.
struct NodeParts<'o> {
    children: &'o [Spanned<ObjectDesc>],
    down: Inherited,
    own: Option<u32>,
}

/// Validates a CSG node below the top (or a non-union root) and bounds what
/// it produces along a ray.
fn validate_csg(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    inherited: &Inherited,
    mats: &mut Materials,
) -> Result<(CsgNode, TreeBound), SceneError> {
    let o = obj.get_ref();
    if o.kind.get_ref() == "mesh" {
        return ctx.err(o.kind.span(), format!("{label}: a mesh cannot be a CSG operand (use closed solids)"));
    }
    let Some(op) = CsgOp::from_name(o.kind.get_ref()) else {
        // A leaf: a closed primitive
        let mut object = validate_object(ctx, label, obj, mats, inherited.material)?;
        if !object.shape.is_closed() {
            return ctx.err(
                o.kind.span(),
                format!(
                    "{label}: a {} is an open surface, not a solid, so it cannot be a CSG operand \
                     (use closed solids, planes or quadrics)",
                    o.kind.get_ref()
                ),
            );
        }
        place_leaf(ctx, label, obj, &mut object, inherited)?;
        let bound = TreeBound::leaf(leaf_interval_bound(&object.shape));
        return Ok((CsgNode::Leaf(object), bound));
    };
    let NodeParts { children, mut down, own } = validate_node_keys(ctx, label, obj, inherited, mats)?;
    let mut nodes = Vec::with_capacity(children.len());
    let mut bounds = Vec::with_capacity(children.len());
    for (k, child) in children.iter().enumerate() {
        // The surfaces cut by a difference with a material of its own show it
        if op == CsgOp::Difference && k == 1 && own.is_some() && down.forced.is_none() {
            down.forced = own;
        }
        let child_label = object_label(child.get_ref(), &format!("{label}, child {}", k + 1));
        let (node, bound) = validate_csg(ctx, &child_label, child, &down, mats)?;
        nodes.push(node);
        bounds.push(bound);
    }
    Ok((CsgNode::Node { op, children: nodes }, TreeBound::node(op, &bounds)))
}

/// Composes the placement of the nodes above into a leaf's and applies the
/// material a cutting `difference` forces.
fn place_leaf(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    object: &mut Object,
    inherited: &Inherited,
) -> Result<(), SceneError> {
    object.world_from_object = inherited.world_from_node * object.world_from_object;
    if let Err(problem) = check_placement(&object.world_from_object) {
        return ctx.err(obj.span(), format!("{label}: {}", describe(problem)));
    }
    if let Some(m) = inherited.forced {
        object.material = m;
    }
    Ok(())
}

fn validate_camera(ctx: &Ctx, file: &SceneFile) -> Result<Camera, SceneError> {
    let Some(cam) = &file.camera else {
        return Err(SceneError::at(ctx.path, ctx.source, None, "missing [camera] table (position, look_at, fov)"));
    };
    let position = match &cam.position {
        Some(p) => ctx.finite3(p, "camera.position")?,
        None => DVec3::new(0.0, 0.0, 5.0),
    };
    let look_at = match &cam.look_at {
        Some(p) => ctx.finite3(p, "camera.look_at")?,
        None => DVec3::ZERO,
    };
    let up = match &cam.up {
        Some(p) => ctx.finite3(p, "camera.up")?,
        None => DVec3::Y,
    };
    let forward = look_at - position;
    let at = |s: &Option<Spanned<[f64; 3]>>| s.as_ref().map(|s| s.span().start);
    if forward.length() < 1e-12 {
        let off = at(&cam.look_at).or(at(&cam.position));
        return Err(SceneError::at(ctx.path, ctx.source, off, "camera.look_at must differ from camera.position"));
    }
    if up.length() < 1e-12 || forward.normalize().cross(up.normalize()).length() < 1e-9 {
        let off = at(&cam.up).or(at(&cam.look_at));
        return Err(SceneError::at(
            ctx.path,
            ctx.source,
            off,
            "camera.up must be non-zero and not parallel to the view direction",
        ));
    }
    let fov_deg = match &cam.fov {
        Some(f) => {
            let x = *f.get_ref();
            if !(x > 0.0 && x < 180.0) {
                return ctx.err(f.span(), format!("camera.fov must be between 0 and 180 degrees (exclusive), not {x}"));
            }
            x
        }
        None => 60.0,
    };
    let side = |v: &Option<Spanned<i64>>, what: &str, default: u32| -> Result<u32, SceneError> {
        match v {
            Some(s) => {
                let x = *s.get_ref();
                if x < 1 || x > MAX_IMAGE_SIDE as i64 {
                    return ctx.err(s.span(), format!("{what} must be between 1 and {MAX_IMAGE_SIDE} pixels, not {x}"));
                }
                Ok(x as u32)
            }
            None => Ok(default),
        }
    };
    Ok(Camera {
        position,
        look_at,
        up,
        fov_deg,
        width: side(&cam.width, "camera.width", 640)?,
        height: side(&cam.height, "camera.height", 480)?,
    })
}

fn validate_render(ctx: &Ctx, file: &SceneFile) -> Result<RenderSettings, SceneError> {
    let mut settings =
        RenderSettings { max_depth: 5, min_weight: 1.0 / 255.0, background: Vec3::ZERO, ambient_light: Vec3::ONE };
    let Some(r) = &file.render else {
        return Ok(settings);
    };
    if let Some(d) = &r.max_depth {
        let x = *d.get_ref();
        if x < 1 || x > MAX_TRACE_DEPTH as i64 {
            return ctx.err(
                d.span(),
                format!("render.max_depth must be between 1 and {MAX_TRACE_DEPTH} (the GPU ray stack holds {MAX_TRACE_DEPTH}), not {x}"),
            );
        }
        settings.max_depth = x as u32;
    }
    settings.min_weight = ctx.number(&r.min_weight, "render.min_weight", settings.min_weight as f64, 0.0, 1.0)? as f32;
    if let Some(c) = &r.background {
        settings.background = ctx.color(c, "render.background")?;
    }
    if let Some(c) = &r.ambient_light {
        settings.ambient_light = ctx.color(c, "render.ambient_light")?;
    }
    Ok(settings)
}

fn validate_light(ctx: &Ctx, light: &Spanned<LightDesc>) -> Result<Light, SceneError> {
    let l = light.get_ref();
    let color = match &l.color {
        Some(c) => ctx.color(c, "light.color")?,
        None => Vec3::ONE,
    };
    let intensity = ctx.number(&l.intensity, "light.intensity", 1.0, 0.0, f64::INFINITY)?;
    let radiance = color * intensity as f32;
    let kind = match &l.kind {
        Some(k) => match k.get_ref().as_str() {
            "point" | "directional" => k.get_ref().as_str(),
            other => {
                return ctx.err(k.span(), format!("unknown light type `{other}` (expected `point` or `directional`)"))
            }
        },
        None => match (&l.position, &l.direction) {
            (Some(_), None) => "point",
            (None, Some(_)) => "directional",
            (Some(_), Some(d)) => {
                return ctx
                    .err(d.span(), "a light has either `position` (point) or `direction` (directional), not both")
            }
            (None, None) => {
                return ctx
                    .err(light.span(), "a light needs `position` (point light) or `direction` (directional light)")
            }
        },
    };
    if kind == "point" {
        if let Some(d) = &l.direction {
            return ctx.err(d.span(), "a point light has no `direction`");
        }
        let Some(p) = &l.position else {
            return ctx.err(light.span(), "a point light needs `position`");
        };
        Ok(Light::Point { position: ctx.finite3(p, "light.position")?, radiance })
    } else {
        if let Some(p) = &l.position {
            return ctx.err(p.span(), "a directional light has no `position`");
        }
        let Some(d) = &l.direction else {
            return ctx.err(light.span(), "a directional light needs `direction`");
        };
        let dir = ctx.finite3(d, "light.direction")?;
        if dir.length() < 1e-12 {
            return ctx.err(d.span(), "light.direction must not be zero");
        }
        Ok(Light::Directional { direction: dir.normalize(), radiance })
    }
}

fn validate_material(ctx: &Ctx, m: &MaterialDesc) -> Result<Material, SceneError> {
    let d = Material::default();
    let inf = f64::INFINITY;
    Ok(Material {
        color: match &m.color {
            Some(c) => ctx.color(c, "material color")?,
            None => d.color,
        },
        ambient: ctx.number(&m.ambient, "ambient", d.ambient as f64, 0.0, inf)? as f32,
        diffuse: ctx.number(&m.diffuse, "diffuse", d.diffuse as f64, 0.0, inf)? as f32,
        specular: ctx.number(&m.specular, "specular", d.specular as f64, 0.0, inf)? as f32,
        shininess: ctx.number(&m.shininess, "shininess", d.shininess as f64, 0.0, 1e6)? as f32,
        reflection: ctx.number(&m.reflection, "reflection", d.reflection as f64, 0.0, 1.0)? as f32,
        transparency: ctx.number(&m.transparency, "transparency", d.transparency as f64, 0.0, 1.0)? as f32,
        ior: ctx.number(&m.ior, "ior", d.ior as f64, 0.01, 100.0)? as f32,
    })
}

/// The placement that maps the object-space y axis from 0 to 1 onto the
/// segment from `base` to `cap`, scaling x and z by `radius`.
fn axis_placement(base: DVec3, cap: DVec3, radius: f64) -> DMat4 {
    let axis = cap - base;
    DMat4::from_translation(base)
        * DMat4::from_quat(DQuat::from_rotation_arc(DVec3::Y, axis / axis.length()))
        * DMat4::from_scale(DVec3::new(radius, axis.length(), radius))
}

/// The keys that only some shapes take: (key, span if present).
fn shape_keys(o: &ObjectDesc) -> Vec<(&'static str, Option<std::ops::Range<usize>>)> {
    fn sp<T>(v: &Option<Spanned<T>>) -> Option<std::ops::Range<usize>> {
        v.as_ref().map(|s| s.span())
    }
    vec![
        ("center", sp(&o.center)),
        ("radius", sp(&o.radius)),
        ("normal", sp(&o.normal)),
        ("distance", sp(&o.distance)),
        ("min", sp(&o.min)),
        ("max", sp(&o.max)),
        ("base", sp(&o.base)),
        ("cap", sp(&o.cap)),
        ("base_radius", sp(&o.base_radius)),
        ("cap_radius", sp(&o.cap_radius)),
        ("open", sp(&o.open)),
        ("sheets", sp(&o.sheets)),
        ("height", sp(&o.height)),
        ("coefficients", sp(&o.coefficients)),
        ("clip_min", sp(&o.clip_min)),
        ("clip_max", sp(&o.clip_max)),
        ("major_radius", sp(&o.major_radius)),
        ("minor_radius", sp(&o.minor_radius)),
        ("exponents", sp(&o.exponents)),
        ("vertices", sp(&o.vertices)),
        ("normals", sp(&o.normals)),
        ("file", sp(&o.file)),
        ("generate", sp(&o.generate)),
        ("triangles", sp(&o.triangles)),
        ("bump", sp(&o.bump)),
    ]
}

/// The shape types and the keys each accepts beyond the common ones.
const SHAPE_TYPES: &[(&str, &[&str])] = &[
    ("sphere", &["center", "radius"]),
    ("plane", &["normal", "distance"]),
    ("box", &["min", "max"]),
    ("disk", &["center", "normal", "radius"]),
    ("cylinder", &["base", "cap", "radius", "open"]),
    ("cone", &["base", "cap", "base_radius", "cap_radius", "open"]),
    ("paraboloid", &["open"]),
    ("hyperboloid", &["sheets", "height", "open"]),
    ("quadric", &["coefficients", "clip_min", "clip_max"]),
    ("torus", &["major_radius", "minor_radius"]),
    ("superellipsoid", &["exponents"]),
    ("triangle", &["vertices", "normals"]),
];

/// Validates a primitive; `default_material` is the material when it names
/// none.
fn validate_object(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    mats: &mut Materials,
    default_material: u32,
) -> Result<Object, SceneError> {
    let o = obj.get_ref();
    let type_name = o.kind.get_ref().as_str();
    let Some(&(_, allowed)) = SHAPE_TYPES.iter().find(|(name, _)| *name == type_name) else {
        let mut names: Vec<_> = SHAPE_TYPES.iter().map(|(n, _)| format!("`{n}`")).collect();
        names.extend(["union", "intersection", "difference", "merge", "mesh"].map(|n| format!("`{n}`")));
        return ctx.err(
            o.kind.span(),
            format!("{label}: unknown object type `{type_name}` (expected one of {})", names.join(", ")),
        );
    };

    if let Some(c) = &o.children {
        return ctx.err(
            c.span(),
            format!(
                "{label}: `children` belongs to CSG nodes (union, intersection, difference, merge), not a {type_name}"
            ),
        );
    }

    // Keys that belong to other shapes are mistakes, not ignored
    for (key, span) in shape_keys(o) {
        if let Some(span) = span {
            if !allowed.contains(&key) {
                return ctx.err(span, format!("{label}: `{key}` is not a key of a {type_name}"));
            }
        }
    }

    let point = |v: &Option<Spanned<[f64; 3]>>, what: &str, default: DVec3| match v {
        Some(p) => ctx.finite3(p, what),
        None => Ok(default),
    };
    let positive = |v: &Option<Spanned<f64>>, what: &str, default: f64| -> Result<f64, SceneError> {
        match v {
            Some(r) => {
                let x = *r.get_ref();
                if !(x.is_finite() && x > 0.0) {
                    return ctx.err(r.span(), format!("{label}: {what} must be positive, not {x}"));
                }
                Ok(x)
            }
            None => Ok(default),
        }
    };
    let unit = |v: &Option<Spanned<[f64; 3]>>, what: &str| -> Result<DVec3, SceneError> {
        match v {
            Some(n) => {
                let d = ctx.finite3(n, what)?;
                if d.length() < 1e-12 {
                    return ctx.err(n.span(), format!("{label}: {what} must not be zero"));
                }
                Ok(d.normalize())
            }
            None => Ok(DVec3::Y),
        }
    };
    let open = o.open.as_ref().is_some_and(|b| *b.get_ref());
    let segment = |ctx: &Ctx| -> Result<(DVec3, DVec3), SceneError> {
        let base = point(&o.base, "base", DVec3::ZERO)?;
        let cap = point(&o.cap, "cap", DVec3::Y)?;
        if (cap - base).length() < 1e-12 {
            let at = o.cap.as_ref().or(o.base.as_ref()).map_or(obj.span(), |s| s.span());
            return ctx.err(at, format!("{label}: cap must differ from base"));
        }
        Ok((base, cap))
    };

    // Build the shape and its own placement from its keys
    let (shape, shape_placement) = match type_name {
        "sphere" => {
            let center = point(&o.center, "center", DVec3::ZERO)?;
            let radius = positive(&o.radius, "radius", 1.0)?;
            (Shape::Sphere, DMat4::from_translation(center) * DMat4::from_scale(DVec3::splat(radius)))
        }
        "plane" => {
            let normal = unit(&o.normal, "normal")?;
            let distance = ctx.number(&o.distance, "distance", 0.0, f64::NEG_INFINITY, f64::INFINITY)?;
            let placement = DMat4::from_translation(normal * distance)
                * DMat4::from_quat(DQuat::from_rotation_arc(DVec3::Y, normal));
            (Shape::Plane, placement)
        }
        "box" => {
            let lo = point(&o.min, "min", DVec3::splat(-1.0))?;
            let hi = point(&o.max, "max", DVec3::splat(1.0))?;
            if (hi - lo).min_element() <= 0.0 {
                let at = o.max.as_ref().or(o.min.as_ref()).map_or(obj.span(), |s| s.span());
                return ctx.err(at, format!("{label}: every component of max must exceed min"));
            }
            (Shape::Box, DMat4::from_translation((lo + hi) * 0.5) * DMat4::from_scale((hi - lo) * 0.5))
        }
        "disk" => {
            let center = point(&o.center, "center", DVec3::ZERO)?;
            let normal = unit(&o.normal, "normal")?;
            let radius = positive(&o.radius, "radius", 1.0)?;
            let placement = DMat4::from_translation(center)
                * DMat4::from_quat(DQuat::from_rotation_arc(DVec3::Y, normal))
                * DMat4::from_scale(DVec3::splat(radius));
            (Shape::Disk, placement)
        }
        "cylinder" => {
            let (base, cap) = segment(ctx)?;
            let radius = positive(&o.radius, "radius", 1.0)?;
            (Shape::Cylinder { open }, axis_placement(base, cap, radius))
        }
        "cone" => {
            let (base, cap) = segment(ctx)?;
            let r0 = ctx.number(&o.base_radius, "base_radius", 1.0, 0.0, f64::INFINITY)?;
            let r1 = ctx.number(&o.cap_radius, "cap_radius", 0.0, 0.0, f64::INFINITY)?;
            let largest = r0.max(r1);
            if largest <= 0.0 {
                let at = o.base_radius.as_ref().or(o.cap_radius.as_ref()).map_or(obj.span(), |s| s.span());
                return ctx.err(at, format!("{label}: base_radius and cap_radius cannot both be 0"));
            }
            let shape = Shape::Cone { base_radius: (r0 / largest) as f32, cap_radius: (r1 / largest) as f32, open };
            (shape, axis_placement(base, cap, largest))
        }
        "paraboloid" => (Shape::Paraboloid { open }, DMat4::IDENTITY),
        "hyperboloid" => {
            let k = match &o.sheets {
                None => 1.0,
                Some(s) => match *s.get_ref() {
                    1 => 1.0,
                    2 => -1.0,
                    other => return ctx.err(s.span(), format!("{label}: sheets must be 1 or 2, not {other}")),
                },
            };
            let default_height = if k > 0.0 { 1.0 } else { 2.0 };
            let height = positive(&o.height, "height", default_height)?;
            if k < 0.0 && height <= 1.0 {
                let at = o.height.as_ref().map_or(obj.span(), |s| s.span());
                return ctx
                    .err(at, format!("{label}: a two-sheet hyperboloid starts at |y| = 1, so height must exceed 1"));
            }
            (Shape::Hyperboloid { k, height: height as f32, open }, DMat4::IDENTITY)
        }
        "quadric" => {
            let Some(c) = &o.coefficients else {
                return ctx.err(obj.span(), format!("{label}: a quadric needs `coefficients` (A..J)"));
            };
            let coefficients = c.get_ref().map(|x| x as f32);
            if c.get_ref().iter().any(|x| !x.is_finite()) || coefficients[..9].iter().all(|&x| x == 0.0) {
                return ctx
                    .err(c.span(), format!("{label}: quadric coefficients must be finite and not all of A..I zero"));
            }
            let clip = match (&o.clip_min, &o.clip_max) {
                (None, None) => None,
                (Some(lo), Some(hi)) => {
                    let (l, h) = (ctx.finite3(lo, "clip_min")?, ctx.finite3(hi, "clip_max")?);
                    if (h - l).min_element() <= 0.0 {
                        return ctx
                            .err(hi.span(), format!("{label}: every component of clip_max must exceed clip_min"));
                    }
                    Some((l.as_vec3(), h.as_vec3()))
                }
                (Some(s), None) | (None, Some(s)) => {
                    return ctx.err(s.span(), format!("{label}: clip_min and clip_max go together"));
                }
            };
            (Shape::Quadric { coefficients, clip }, DMat4::IDENTITY)
        }
        "torus" => {
            let major = positive(&o.major_radius, "major_radius", 1.0)?;
            let minor = positive(&o.minor_radius, "minor_radius", 0.25)?;
            if minor >= major {
                let at = o.minor_radius.as_ref().or(o.major_radius.as_ref()).map_or(obj.span(), |s| s.span());
                return ctx
                    .err(at, format!("{label}: minor_radius ({minor}) must be less than major_radius ({major})"));
            }
            (Shape::Torus { major: major as f32, minor: minor as f32 }, DMat4::IDENTITY)
        }
        "superellipsoid" => {
            let [e, n] = match &o.exponents {
                None => [1.0, 1.0],
                Some(x) => {
                    let v = *x.get_ref();
                    if v.iter().any(|&x| !(0.1..=4.0).contains(&x)) {
                        return ctx
                            .err(x.span(), format!("{label}: exponents must each be between 0.1 and 4, not {v:?}"));
                    }
                    v
                }
            };
            (Shape::Superellipsoid { e: e as f32, n: n as f32 }, DMat4::IDENTITY)
        }
        _ => {
            let Some(v) = &o.vertices else {
                return ctx.err(obj.span(), format!("{label}: a triangle needs `vertices`"));
            };
            let p = v.get_ref().map(DVec3::from);
            if p.iter().any(|p| !p.is_finite()) || (p[1] - p[0]).cross(p[2] - p[0]).length() < 1e-12 {
                return ctx.err(v.span(), format!("{label}: the triangle's vertices must be finite and not collinear"));
            }
            let normals = match &o.normals {
                None => None,
                Some(ns) => {
                    let n = ns.get_ref().map(DVec3::from);
                    if n.iter().any(|n| !n.is_finite() || n.length() < 1e-12) {
                        return ctx.err(ns.span(), format!("{label}: normals must be finite and non-zero"));
                    }
                    Some(n.map(|n| n.normalize().as_vec3()))
                }
            };
            (Shape::Triangle { vertices: p.map(|p| p.as_vec3()), normals }, DMat4::IDENTITY)
        }
    };

    let world_from_object = transform_matrix(ctx, label, obj, shape_placement)?;
    let material = object_material(ctx, label, o, mats)?.unwrap_or(default_material);
    Ok(Object { shape, material, world_from_object })
}

/// The object's transform list applied in the order written to `initial`.
fn transform_matrix(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>, initial: DMat4) -> Result<DMat4, SceneError> {
    let mut m = initial;
    for op in obj.get_ref().transform.iter().flatten() {
        m = op_matrix(op.get_ref()) * m;
        if let Err(problem) = check_placement(&m) {
            return ctx.err(op.span(), format!("{label}: {}", describe(problem)));
        }
    }
    if let Err(problem) = check_placement(&m) {
        return ctx.err(obj.span(), format!("{label}: {}", describe(problem)));
    }
    Ok(m)
}

/// The material the object names (or defines inline), if any.
fn object_material(ctx: &Ctx, label: &str, o: &ObjectDesc, mats: &mut Materials) -> Result<Option<u32>, SceneError> {
    let Some(m) = &o.material else { return Ok(None) };
    match m.get_ref() {
        MaterialRef::Name(name) => match mats.by_name.get(name) {
            Some(&i) => Ok(Some(i)),
            None => {
                let mut known: Vec<_> = mats.by_name.keys().map(|k| format!("`{k}`")).collect();
                known.sort();
                let hint = if known.is_empty() {
                    "no materials are defined".to_owned()
                } else {
                    format!("defined: {}", known.join(", "))
                };
                ctx.err(m.span(), format!("{label}: unknown material `{name}` ({hint})"))
            }
        },
        MaterialRef::Inline(desc) => {
            mats.list.push(validate_material(ctx, desc)?);
            Ok(Some((mats.list.len() - 1) as u32))
        }
    }
}

fn describe(problem: TransformProblem) -> &'static str {
    match problem {
        TransformProblem::NonFinite => "transform has a non-finite entry",
        TransformProblem::NotAffine => "transform matrix must be affine (bottom row [0, 0, 0, 1])",
        TransformProblem::Singular => "transform is singular (a zero or near-zero scale flattens the object)",
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::Scene;
    use crate::shapes::Shape;
    use std::path::Path;

    fn object(body: &str) -> Result<Scene, String> {
        let src = format!("[camera]\n[[object]]\n{body}\n");
        Scene::parse(Path::new("t.toml"), &src).map_err(|e| e.to_string())
    }

    #[test]
    fn every_shape_type_validates_with_its_keys() {
        for body in [
            "type = \"box\"\nmin = [0, 0, 0]\nmax = [1, 2, 3]",
            "type = \"disk\"\ncenter = [1, 0, 0]\nnormal = [0, 0, 1]\nradius = 2",
            "type = \"cylinder\"\nbase = [0, 0, 0]\ncap = [0, 0, 2]\nradius = 0.5\nopen = true",
            "type = \"cone\"\nbase_radius = 2\ncap_radius = 1",
            "type = \"paraboloid\"",
            "type = \"hyperboloid\"\nsheets = 2\nheight = 3",
            "type = \"quadric\"\ncoefficients = [1, 1, 1, 0, 0, 0, 0, 0, 0, -1]\nclip_min = [-1, -1, -1]\nclip_max = [1, 1, 1]",
            "type = \"torus\"\nmajor_radius = 2\nminor_radius = 0.5",
            "type = \"superellipsoid\"\nexponents = [0.1, 4]",
            "type = \"triangle\"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\nnormals = [[0, 0, 1], [0, 0, 1], [0, 1, 1]]",
        ] {
            object(body).unwrap_or_else(|e| panic!("{body}: {e}"));
        }
        // The cone's radii are normalised so the larger is 1, its placement scaled
        let s = object("type = \"cone\"\nbase_radius = 2\ncap_radius = 1").unwrap();
        assert_eq!(s.objects[0].shape, Shape::Cone { base_radius: 1.0, cap_radius: 0.5, open: false });
        assert!((s.objects[0].world_from_object.x_axis.x - 2.0).abs() < 1e-12);
    }

    #[test]
    fn shape_errors_are_located_and_say_what_is_wrong() {
        for (body, located, needle) in [
            ("type = \"box\"\nradius = 1", "t.toml:4:10", "`radius` is not a key of a box"),
            ("type = \"box\"\nmin = [0, 0, 0]\nmax = [1, 0, 1]", "t.toml:5:7", "max must exceed min"),
            ("type = \"torus\"\nminor_radius = 2", "t.toml:4:16", "must be less than major_radius"),
            ("type = \"superellipsoid\"\nexponents = [0.05, 1]", "t.toml:4:13", "between 0.1 and 4"),
            ("type = \"triangle\"\nvertices = [[0, 0, 0], [1, 1, 1], [2, 2, 2]]", "t.toml:4:12", "collinear"),
            ("type = \"hyperboloid\"\nsheets = 3", "t.toml:4:10", "sheets must be 1 or 2"),
            ("type = \"hyperboloid\"\nsheets = 2\nheight = 1", "t.toml:5:10", "height must exceed 1"),
            ("type = \"cylinder\"\nbase = [1, 1, 1]\ncap = [1, 1, 1]", "t.toml:5:7", "cap must differ from base"),
            ("type = \"cone\"\nbase_radius = 0", "t.toml:4:15", "cannot both be 0"),
            (
                "type = \"quadric\"\ncoefficients = [0, 0, 0, 0, 0, 0, 0, 0, 0, 1]",
                "t.toml:4:16",
                "not all of A..I zero",
            ),
            (
                "type = \"quadric\"\ncoefficients = [1, 1, 1, 0, 0, 0, 0, 0, 0, -1]\nclip_min = [0, 0, 0]",
                "t.toml:5:12",
                "go together",
            ),
            ("type = \"quadric\"", "t.toml:2:1", "needs `coefficients`"),
            ("type = \"sphere\"\nopen = true", "t.toml:4:8", "`open` is not a key of a sphere"),
        ] {
            let e = object(body).expect_err(body);
            assert!(e.starts_with(located) && e.contains(needle), "{body}: {e}");
        }
    }
}
