//! Primitive objects: the shape named by `type` checks its keys against
//! the shape's own list and parses them (each shape's `def` module, read
//! through the registry `shapes::SHAPES`); then the object's transform
//! list and its material.

use glam::DMat4;
use toml::Spanned;

use super::settings::validate_material;
use super::{Ctx, Materials};
use crate::error::SceneError;
use crate::scene::format::{MaterialRef, ObjectDesc};
use crate::scene::transform::{check_placement, op_matrix, TransformProblem};
use crate::scene::Object;
use crate::shapes::{shape_named, ShapeArgs, SHAPES};

/// The keys of `o` beyond the common ones, present, in file order, with
/// their value spans: the mesh keys, then the shape keys.
pub(super) fn shape_keys(o: &ObjectDesc) -> Vec<(&str, std::ops::Range<usize>)> {
    fn sp<T>(key: &'static str, v: &Option<Spanned<T>>) -> Option<(&'static str, std::ops::Range<usize>)> {
        v.as_ref().map(|s| (key, s.span()))
    }
    let mesh = [sp("file", &o.file), sp("generate", &o.generate), sp("triangles", &o.triangles), sp("bump", &o.bump)];
    mesh.into_iter().flatten().chain(o.shape_keys.iter().map(|(k, v)| (k.as_str(), v.span()))).collect()
}

/// Validates a primitive; `default_material` is the material when it names
/// none.
pub(super) fn validate_object(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    mats: &mut Materials,
    default_material: u32,
) -> Result<Object, SceneError> {
    let o = obj.get_ref();
    let type_name = o.kind.get_ref().as_str();
    let Some(registered) = shape_named(type_name) else {
        let mut names: Vec<_> = SHAPES.iter().map(|s| format!("`{}`", s.def.name)).collect();
        names.extend(
            ["union", "intersection", "difference", "merge", "mesh", "bicubic_patch"].map(|n| format!("`{n}`")),
        );
        return ctx.err(
            o.kind.span(),
            format!("{label}: unknown object type `{type_name}` (expected one of {})", names.join(", ")),
        );
    };
    let def = registered.def;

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
        if !def.keys.contains(&key) {
            return ctx.err(span, format!("{label}: `{key}` is not a key of a {type_name}"));
        }
    }

    // Build the shape and its own placement from its keys
    let locate = |span: std::ops::Range<usize>, message: String| ctx.located(span, message);
    let args = ShapeArgs { label, keys: &o.shape_keys, span: obj.span(), locate: &locate };
    let (shape, shape_placement) = (def.parse)(&args)?;

    let world_from_object = transform_matrix(ctx, label, obj, shape_placement)?;
    let material = object_material(ctx, label, o, mats)?.unwrap_or(default_material);
    Ok(Object { shape, material, world_from_object, model_from_object: shape_placement })
}

/// The object's transform list applied in the order written to `initial`.
pub(super) fn transform_matrix(
    ctx: &Ctx,
    label: &str,
    obj: &Spanned<ObjectDesc>,
    initial: DMat4,
) -> Result<DMat4, SceneError> {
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
pub(super) fn object_material(
    ctx: &Ctx,
    label: &str,
    o: &ObjectDesc,
    mats: &mut Materials,
) -> Result<Option<u32>, SceneError> {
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
            let index = ctx.index(mats.list.len(), m.span(), "materials")?;
            mats.list.push(validate_material(ctx, desc)?);
            Ok(Some(index))
        }
    }
}

pub(super) fn describe(problem: TransformProblem) -> &'static str {
    match problem {
        TransformProblem::NonFinite => "transform has a non-finite entry",
        TransformProblem::NotAffine => "transform matrix must be affine (bottom row [0, 0, 0, 1])",
        TransformProblem::Singular => "transform is singular (a zero or near-zero scale flattens the object)",
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::Scene;
    use crate::shapes::cone;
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
            "type = \"polygon\"\nvertices = [[0, 0, 0], [2, 0, 0], [1, 1, 0]]",
            "type = \"polygon\"\nvertices = [[0, 0, 0], [4, 0, 0], [4, 4, 4], [0, 4, 4]]\nholes = [[[1, 1, 1], [2, 1, 1], [2, 2, 2]], [[3, 2, 2], [3, 3, 3], [2, 3, 3]]]",
            "type = \"sor\"\npoints = [[0, 0], [0.5, 0.5], [0.8, 1], [0.3, 1.5], [0.4, 2]]\nopen = true",
        ] {
            object(body).unwrap_or_else(|e| panic!("{body}: {e}"));
        }
        // The cone's radii are normalised so the larger is 1, its placement scaled
        let s = object("type = \"cone\"\nbase_radius = 2\ncap_radius = 1").unwrap();
        assert_eq!(s.objects[0].shape, cone::def::shape(1.0, 0.5, false));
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
            ("type = \"polygon\"", "t.toml:2:1", "a polygon needs `vertices`"),
            ("type = \"polygon\"\nvertices = [[0, 0, 0], [1, 0, 0]]", "t.toml:4:12", "`vertices` needs at least 3 points, not 2"),
            (
                "type = \"polygon\"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 0, 1]]\nholes = [[[0.1, 0, 0.1], [0.2, 0, 0.1]]]",
                "t.toml:5:9",
                "`holes[0]` needs at least 3 points, not 2",
            ),
            ("type = \"polygon\"\nvertices = [[0, 0, 0], [1, 0, nan], [0, 0, 1]]", "t.toml:4:12", "vertices[1] must be finite"),
            ("type = \"polygon\"\nvertices = [1, 2, 3]", "t.toml:4:12", "must be an array of points"),
            ("type = \"polygon\"\nvertices = [[0, 0, 0], [1, 1, 1], [3, 3, 3]]", "t.toml:4:12", "`vertices` encloses no area"),
            (
                "type = \"polygon\"\nvertices = [[0, 0, 0], [2, 0, 0], [2, 0, 2], [0, 0, 2]]\nholes = [[[0.5, 0, 0.5], [1, 0, 1], [1.5, 0, 1.5]]]",
                "t.toml:5:9",
                "`holes[0]` encloses no area",
            ),
            ("type = \"disk\"\nholes = []", "t.toml:4:9", "`holes` is not a key of a disk"),
            ("type = \"sor\"", "t.toml:2:1", "a sor needs `points`"),
            ("type = \"sor\"\npoints = [[0, 0], [1, 1], [1, 1], [0, 2]]", "t.toml:4:10", "must be above points[1]"),
            ("type = \"sor\"\npoints = [[0, 0], [1, 1], [1, 2], [0, 3]]\nradius = 1", "t.toml:5:10", "`radius` is not a key of a sor"),
        ] {
            let e = object(body).expect_err(body);
            assert!(e.starts_with(located) && e.contains(needle), "{body}: {e}");
        }
    }

    #[test]
    fn a_polygon_off_its_plane_names_the_worst_point_and_its_distance() {
        // The outline lies in y = 0, so the fitted normal is +y through the mean
        // of the seven points, which the lifted point raises by 0.7 / 7 = 0.1:
        // the lifted point is 0.6 from the plane, every other one 0.1
        let body = "type = \"polygon\"\nvertices = [[0, 0, 0], [4, 0, 0], [4, 0, 4], [0, 0, 4]]\n\
                    holes = [[[1, 0, 1], [3, 0, 1], [2, 0.7, 3]]]";
        let e = object(body).expect_err(body);
        assert!(e.starts_with("t.toml:5:9"), "{e}");
        assert!(e.contains("not planar: holes[0][2] is 6.000e-1 from the plane"), "{e}");
        assert!(e.contains("more than the 5.7e-6 (1e-6 of its extent) allowed"), "{e}");
        // An outline bent out of its plane by 1e-5 of its size is refused, by 1e-7 accepted
        for (lift, ok) in [(2e-5, false), (2e-7, true)] {
            let body = format!(
                "type = \"polygon\"\nvertices = [[0, 0, 0], [1, 0, 0], [1, 0, 1], [0.5, {lift}, 1.5], [0, 0, 1]]"
            );
            match object(&body) {
                Ok(_) => assert!(ok, "{body}: accepted"),
                Err(e) => assert!(!ok && e.starts_with("t.toml:4:12") && e.contains("vertices[3] is"), "{body}: {e}"),
            }
        }
    }

    #[test]
    fn a_polygon_is_placed_on_its_plane() {
        // A concave polygon in the tilted plane y = 0.5 x + 0.25 z + 1: the
        // placement is rigid, its +y the plane's unit normal, and it maps the
        // stored (x, z) back onto the points written
        let points = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]]
            .map(|[x, z]: [f64; 2]| glam::DVec3::new(x, 0.5 * x + 0.25 * z + 1.0, z));
        let list: Vec<String> = points.iter().map(|p| format!("[{}, {}, {}]", p.x, p.y, p.z)).collect();
        let s = object(&format!("type = \"polygon\"\nvertices = [{}]", list.join(", "))).unwrap();
        let (shape, m) = (&s.objects[0].shape, s.objects[0].world_from_object);
        let normal = glam::DVec3::new(-0.5, 1.0, -0.25).normalize();
        assert!(m.y_axis.truncate().dot(normal).abs() > 1.0 - 1e-12);
        assert!((glam::DMat3::from_mat4(m).determinant() - 1.0).abs() < 1e-12);
        assert_eq!(shape.params.x, 5.0);
        for (e, p) in shape.data.iter().zip(points) {
            let back = m.transform_point3(glam::DVec3::new(e.x as f64, 0.0, e.y as f64));
            assert!((back - p).length() < 1e-6, "{back} vs {p}");
        }
    }
}
