//! Mesh objects: a file loaded once per source, or a generated mesh, and
//! the instances that place them.

use std::path::Path;

use glam::DMat4;
use toml::Spanned;

use super::objects::{describe, object_material, shape_keys, transform_matrix};
use super::{Ctx, Inherited, Materials, Placed};
use crate::error::SceneError;
use crate::scene::format::ObjectDesc;
use crate::scene::transform::check_placement;
use crate::scene::{MeshInstance, SceneMesh};

/// The keys of a mesh beyond the common ones.
const MESH_KEYS: &[&str] = &["file", "generate", "triangles", "bump"];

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

    // Load it once; later instances share it
    let mesh = match placed.mesh_index.get(&key) {
        Some(&i) => i,
        None => {
            let (mesh, file) = match source {
                MeshSource::File(path, span) => match crate::mesh::load(&path) {
                    Ok(m) => (m, Some(path)),
                    Err(e) => return ctx.err(span, format!("{label}: {e}")).map_err(|err| err.caused_by(e)),
                },
                MeshSource::Generated(kind, n, bump) => (generated_mesh(kind, n, bump), None),
            };
            if mesh.dropped_degenerate > 0 {
                eprintln!("{label}: dropped {} degenerate triangles of {key}", mesh.dropped_degenerate);
            }
            let material_base = ctx.index(mats.list.len(), obj.span(), "materials")?;
            mats.list.extend(mesh.materials.iter().map(|m| m.material));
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
