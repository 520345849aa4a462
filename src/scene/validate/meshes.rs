//! Mesh objects: a file loaded once per source, or a generated mesh, and
//! the instances that place them.

use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3, DVec4, Vec3};
use toml::Spanned;

use super::objects::{describe, object_material, shape_keys, transform_matrix};
use super::settings::image_index;
use super::{Ctx, Inherited, Materials, Placed};
use crate::error::{one_line, SceneError};
use crate::mesh::patch::{load_patches, tessellate, BezierPatch, DEFAULT_FLATNESS};
use crate::mesh::{LoadOptions, Mesh, MeshTexture, TextureWrap};
use crate::scene::format::ObjectDesc;
use crate::scene::transform::check_placement;
use crate::scene::{MeshInstance, SceneMesh};
use crate::shapes::ShapeArgs;
use crate::shared::Pattern;
use crate::texture::{
    DEFAULT_OCTAVES, FILTER_BILINEAR, FILTER_NEAREST, MAP_UV, PATTERN_IMAGE, WRAP_CLAMP, WRAP_MIRROR, WRAP_REPEAT,
};

/// The keys of a mesh beyond the common ones.
const MESH_KEYS: &[&str] = &["file", "generate", "triangles", "bump", "scene"];

/// The largest `triangles` a generated mesh may ask for.
pub const MAX_GENERATED_TRIANGLES: i64 = 50_000_000;

/// Validates a `mesh` object: loads its file (or generates it) once per
/// source, and places an instance of it.
pub(super) fn validate_mesh(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    inherited: &Inherited,
    mats: &mut Materials,
    placed: &mut Placed,
) -> Result<MeshInstance, SceneError> {
    let o = obj.get_ref();
    for (key, span) in shape_keys(o) {
        if !MESH_KEYS.contains(&key) {
            return ctx.err(span, format!("{label}: `{key}` is not a key of a mesh"));
        }
    }
    if let Some(c) = &o.children {
        return ctx.err(c.span(), format!("{label}: `children` belongs to CSG nodes, not a mesh"));
    }
    // A glTF file's scene, if the object picks one
    let locate = |span: std::ops::Range<usize>, message: String| ctx.located(span, message);
    let args = ShapeArgs { label, keys: &o.shape_keys, span: obj.span(), locate: &locate };
    let scene = match args.integer("scene")? {
        None => None,
        Some((n, span)) => {
            let is_gltf = o.file.as_ref().is_some_and(|f| {
                let f = f.get_ref().to_ascii_lowercase();
                f.ends_with(".gltf") || f.ends_with(".glb")
            });
            if !is_gltf {
                return ctx.err(span, format!("{label}: `scene` picks a scene of a glTF file (.gltf, .glb)"));
            }
            match usize::try_from(n) {
                Ok(n) => Some(n),
                Err(_) => return ctx.err(span, format!("{label}: `scene` must be 0 or more, not {n}")),
            }
        }
    };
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
            (mesh_file_key(&path, scene), MeshSource::File(path, f.span()))
        }
        (None, Some(g)) => {
            let triangles = match &o.triangles {
                Some(t) => match usize::try_from(*t.get_ref()) {
                    Ok(n) if (1..=MAX_GENERATED_TRIANGLES).contains(t.get_ref()) => n,
                    _ => {
                        return ctx.err(
                            t.span(),
                            format!(
                                "{label}: triangles must be between 1 and {MAX_GENERATED_TRIANGLES}, not {}",
                                t.get_ref()
                            ),
                        )
                    }
                },
                None => 10_000,
            };
            let bump = ctx.number_f32(&o.bump, "bump", 0.0, 0.0, 0.5)?;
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

    let preloaded = ctx.preloaded.borrow_mut().remove(&key);
    place_mesh(ctx, label, obj, inherited, mats, placed, key, || match (source, preloaded) {
        (MeshSource::File(path, _), Some(mesh)) => Ok((mesh, Some(path))),
        (MeshSource::File(path, span), None) => match crate::mesh::load_with(&path, &LoadOptions { gltf_scene: scene })
        {
            Ok(m) => Ok((m, Some(path))),
            Err(e) => ctx.err(span, format!("{label}: {e}")).map_err(|err| err.caused_by(e)),
        },
        (MeshSource::Generated(kind, n, bump), _) => Ok((generated_mesh(kind, n, bump), None)),
    })
}

/// The source key of the mesh file at `path` (as the scene resolves it),
/// and of its glTF scene `scene` if one is picked: the canonical path, so
/// that two spellings of one file share a mesh.
pub fn mesh_file_key(path: &Path, scene: Option<usize>) -> String {
    let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()).display().to_string();
    match scene {
        Some(n) => format!("{canonical} scene {n}"),
        None => canonical,
    }
}

/// The keys of a bicubic patch object beyond the common ones.
const PATCH_KEYS: &[&str] = &["file", "points", "patches", "flatness"];

/// Validates a `bicubic_patch` object: reads its patches (inline or from a
/// patch file), tessellates them into the mesh path once per source, and
/// places an instance (see `mesh::patch`).
pub(super) fn validate_patches(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    inherited: &Inherited,
    mats: &mut Materials,
    placed: &mut Placed,
) -> Result<MeshInstance, SceneError> {
    let o = obj.get_ref();
    for (key, span) in shape_keys(o) {
        if !PATCH_KEYS.contains(&key) {
            return ctx.err(span, format!("{label}: `{key}` is not a key of a bicubic_patch"));
        }
    }
    if let Some(c) = &o.children {
        return ctx.err(c.span(), format!("{label}: `children` belongs to CSG nodes, not a bicubic_patch"));
    }
    let locate = |span: std::ops::Range<usize>, message: String| ctx.located(span, message);
    let args = ShapeArgs { label, keys: &o.shape_keys, span: obj.span(), locate: &locate };
    let flatness = args.positive("flatness", 0.0)?;
    // Exactly one source: one patch's points, a list of patches, or a patch file
    let sources = [o.file.is_some(), args.get("points").is_some(), args.get("patches").is_some()];
    if sources.iter().filter(|&&s| s).count() != 1 {
        return ctx.err(
            obj.span(),
            format!("{label}: a bicubic_patch needs exactly one of `points` (16), `patches` or `file`"),
        );
    }
    let (patches, key, file) = if let Some(f) = &o.file {
        let path = ctx.path.parent().unwrap_or(Path::new("")).join(f.get_ref());
        let patches = match load_patches(&path) {
            Ok(p) => p,
            Err(e) => return ctx.err(f.span(), format!("{label}: {e}")).map_err(|err| err.caused_by(e)),
        };
        let canonical = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        (patches, format!("patches {} flatness {flatness}", canonical.display()), Some(path))
    } else {
        let (lists, span) = match args.point_list("points")? {
            Some((points, span)) => (vec![points], span),
            None => args.point_lists("patches")?.expect("one source is present"),
        };
        let mut patches = Vec::with_capacity(lists.len());
        for (k, points) in lists.iter().enumerate() {
            let which = if args.get("points").is_some() { "`points`".to_owned() } else { format!("patches[{k}]") };
            let Ok(points) = <[[f64; 3]; 16]>::try_from(points.as_slice()) else {
                return args
                    .err(span, format!("{label}: {which} must have 16 points (rows of four), not {}", points.len()));
            };
            let points = points.map(DVec3::from);
            if let Some(i) = points.iter().position(|p| !p.is_finite()) {
                return args.err(span, format!("{label}: {which}, point {i} must be finite"));
            }
            patches.push(BezierPatch { points });
        }
        (patches, format!("patches of {label} at byte {}", obj.span().start), None)
    };
    // The default flatness scales with the patches
    let flatness = if flatness > 0.0 {
        flatness
    } else {
        let lo = patches.iter().flat_map(|p| p.points).fold(DVec3::INFINITY, DVec3::min);
        let hi = patches.iter().flat_map(|p| p.points).fold(DVec3::NEG_INFINITY, DVec3::max);
        DEFAULT_FLATNESS * (hi - lo).length()
    };
    let span = o.file.as_ref().map_or(obj.span(), |f| f.span());
    place_mesh(ctx, label, obj, inherited, mats, placed, key, || {
        let mut mesh = match tessellate(&patches, flatness) {
            Ok(t) => t.mesh,
            Err(message) => return ctx.err(span.clone(), format!("{label}: {message}")),
        };
        if let Err(message) = mesh.validate() {
            return ctx.err(span.clone(), format!("{label}: {message}"));
        }
        Ok((mesh, file))
    })
}

/// Loads (by `load`) the mesh of source `key` unless an earlier object
/// did, and places an instance of it with the object's transform and
/// material.
#[allow(clippy::too_many_arguments, reason = "the validation context, the object and the mesh source")]
fn place_mesh(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    inherited: &Inherited,
    mats: &mut Materials,
    placed: &mut Placed,
    key: String,
    load: impl FnOnce() -> Result<(Mesh, Option<PathBuf>), SceneError>,
) -> Result<MeshInstance, SceneError> {
    let o = obj.get_ref();
    // Load it once; later instances share it
    let mesh = match placed.mesh_index.get(&key) {
        Some(&i) => i,
        None => {
            let (mesh, file) = load()?;
            if mesh.dropped_degenerate > 0 {
                let note = format!("{label}: dropped {} degenerate triangles of {key}", mesh.dropped_degenerate);
                eprintln!("{}", one_line(&note));
            }
            let material_base = ctx.index(mats.list.len(), obj.span(), "materials")?;
            for m in &mesh.materials {
                let mut material = m.material;
                if let (Some(texture), Some(file)) = (&m.texture, &file) {
                    material.pattern = texture_pattern(ctx, file, texture, material.color);
                }
                // A texture shows instead of the vertex colours
                material.vertex_colors = m.vertex_colors && !mesh.colors.is_empty() && material.pattern.is_none();
                mats.list.push(material);
            }
            let i = ctx.index(placed.meshes.len(), obj.span(), "meshes")?;
            placed.meshes.push(SceneMesh { source: key.clone(), file, mesh: std::sync::Arc::new(mesh), material_base });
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
            #[expect(clippy::cast_possible_truncation, reason = "n <= MAX_GENERATED_TRIANGLES: the root is below 3000")]
            let minor = ((n as f64 / 6.0).sqrt().round() as u32).max(3);
            generate::torus(3 * minor, minor, 1.0, 0.35)
        }
        Generator::HeightField => {
            // 2 (k - 1)^2 triangles on a k x k grid
            // 2 k^2 triangles on k x k cells
            #[expect(
                clippy::cast_possible_truncation,
                reason = "n <= MAX_GENERATED_TRIANGLES: the root is at most 5000"
            )]
            let k = ((n as f64 / 2.0).sqrt().round() as u32).max(1);
            generate::height_field(k, 1)
        }
    }
}

/// The image pattern a mesh file's material shows for its texture: the
/// image (a file beside the mesh file, or embedded in it) read at the
/// mesh's texture coordinates through the texture's map, tinted by the
/// material's colour; `None`, with a warning, when the image cannot be
/// read (the material keeps its colour, as a missing MTL file keeps the
/// default material).
fn texture_pattern(ctx: &Ctx, mesh_file: &Path, texture: &MeshTexture, tint: Vec3) -> Option<Pattern> {
    let found = match &texture.embedded {
        Some(bytes) => image_index(ctx, mesh_file.to_path_buf(), Some((&texture.reference, bytes))),
        None => image_index(ctx, mesh_file.parent().unwrap_or(Path::new("")).join(&texture.reference), None),
    };
    let image = match found.map(u32::try_from) {
        Ok(Ok(image)) => image,
        Ok(Err(_)) => {
            eprintln!("warning: {}", one_line(&format!("{}: more images than a scene can index", mesh_file.display())));
            return None;
        }
        Err(problem) => {
            let warning = format!("{}: {problem}; the material shows its colour instead", mesh_file.display());
            eprintln!("warning: {}", one_line(&warning));
            return None;
        }
    };
    // The 2 x 3 map of (u, v) as a 4 x 4 one of (u, v, 0)
    let [u, v] = texture.uv_transform;
    let texture_from_model = DMat4::from_cols(
        DVec4::new(u[0], v[0], 0.0, 0.0),
        DVec4::new(u[1], v[1], 0.0, 0.0),
        DVec4::Z,
        DVec4::new(u[2], v[2], 0.0, 1.0),
    );
    let wrap = match texture.wrap {
        TextureWrap::Repeat => WRAP_REPEAT,
        TextureWrap::Clamp => WRAP_CLAMP,
        TextureWrap::Mirror => WRAP_MIRROR,
    };
    let filter = if texture.nearest { FILTER_NEAREST } else { FILTER_BILINEAR };
    Some(Pattern {
        kind: PATTERN_IMAGE,
        colors: [tint, Vec3::ZERO],
        texture_from_model,
        turbulence: 0.0,
        octaves: DEFAULT_OCTAVES,
        seed: 0,
        image,
        image_options: MAP_UV | wrap << 4 | filter << 8,
    })
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use crate::scene::Scene;

    /// A flat patch over [0, 3]^2 in y = 0, as TOML points.
    fn flat_points() -> String {
        let points: Vec<String> = (0..16).map(|k| format!("[{}, 0, {}]", k % 4, k / 4)).collect();
        format!("[{}]", points.join(", "))
    }

    fn scene(body: &str) -> Result<Scene, String> {
        let src = format!("[camera]\n[[object]]\n{body}\n");
        Scene::parse(Path::new("scenes/t.toml"), &src).map_err(|e| e.to_string())
    }

    #[test]
    fn patches_inline_and_from_a_file_become_meshes() {
        let one = scene(&format!("type = \"bicubic_patch\"\npoints = {}", flat_points())).unwrap();
        assert_eq!(one.meshes.len(), 1);
        assert_eq!(one.meshes[0].mesh.triangles.len(), 2);
        let two =
            scene(&format!("type = \"bicubic_patch\"\npatches = [{0}, {0}]\nflatness = 0.1", flat_points())).unwrap();
        assert_eq!(two.meshes[0].mesh.triangles.len(), 4);
        // The teapot, twice: one tessellation shared by two instances
        let body = "type = \"bicubic_patch\"\nfile = \"meshes/teapot.patches\"\n[[object]]\n\
                    type = \"bicubic_patch\"\nfile = \"meshes/teapot.patches\"\ntransform = [{ translate = [5, 0, 0] }]";
        let teapot = scene(body).unwrap();
        assert_eq!((teapot.meshes.len(), teapot.instances.len()), (1, 2));
        assert_eq!(teapot.meshes[0].file.as_deref(), Some(Path::new("scenes/meshes/teapot.patches")));
        let triangles = teapot.meshes[0].mesh.triangles.len();
        eprintln!("FIGURE teapot_default_tessellation: triangles={triangles}");
        assert!(triangles > 20_000);
    }

    #[test]
    fn patch_errors_are_located_and_say_what_is_wrong() {
        let flat = flat_points();
        for (body, located, needle) in [
            ("type = \"bicubic_patch\"".to_owned(), "scenes/t.toml:2:1", "needs exactly one of `points` (16), `patches` or `file`"),
            (format!("type = \"bicubic_patch\"\npoints = {flat}\nfile = \"x.patches\""), "scenes/t.toml:2:1", "exactly one of"),
            ("type = \"bicubic_patch\"\npoints = [[0, 0, 0], [1, 0, 0]]".to_owned(), "scenes/t.toml:4:10", "`points` must have 16 points (rows of four), not 2"),
            (format!("type = \"bicubic_patch\"\npatches = [{flat}, [[0, 0, 0]]]"), "scenes/t.toml:4:11", "patches[1] must have 16 points"),
            (format!("type = \"bicubic_patch\"\npoints = {flat}\nflatness = 0"), "scenes/t.toml:5:12", "flatness must be positive"),
            (format!("type = \"bicubic_patch\"\npoints = {flat}\nradius = 1"), "scenes/t.toml:5:10", "`radius` is not a key of a bicubic_patch"),
            ("type = \"bicubic_patch\"\nfile = \"missing.patches\"".to_owned(), "scenes/t.toml:4:8", "missing.patches: cannot read the file"),
            (format!("type = \"difference\"\nchildren = [{{ type = \"sphere\" }}, {{ type = \"bicubic_patch\", points = {flat} }}]"), "scenes/t.toml", "a bicubic_patch is an open surface, not a solid"),
        ] {
            let e = scene(&body).expect_err(&body);
            assert!(e.starts_with(located) && e.contains(needle), "{body}: {e}");
        }
    }
}
