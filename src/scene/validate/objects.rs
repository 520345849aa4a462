//! Primitive objects: the keys each shape takes, its placement, the
//! object's transform list and its material.

// casts here are reviewed with the shape registry
#![allow(clippy::cast_possible_truncation)]

use glam::{DMat4, DQuat, DVec3};
use toml::Spanned;

use super::settings::validate_material;
use super::{Ctx, Materials};
use crate::error::SceneError;
use crate::scene::format::{MaterialRef, ObjectDesc};
use crate::scene::transform::{check_placement, op_matrix, TransformProblem};
use crate::scene::Object;
use crate::shapes::Shape;

/// The placement that maps the object-space y axis from 0 to 1 onto the
/// segment from `base` to `cap`, scaling x and z by `radius`.
fn axis_placement(base: DVec3, cap: DVec3, radius: f64) -> DMat4 {
    let axis = cap - base;
    DMat4::from_translation(base)
        * DMat4::from_quat(DQuat::from_rotation_arc(DVec3::Y, axis / axis.length()))
        * DMat4::from_scale(DVec3::new(radius, axis.length(), radius))
}

/// The keys that only some shapes take: (key, span if present).
pub(super) fn shape_keys(o: &ObjectDesc) -> Vec<(&'static str, Option<std::ops::Range<usize>>)> {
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

/// Builds a shape and its own placement from an object's keys.
type ShapeFn = fn(&Ctx, &str, &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError>;

/// The shape types, the keys each accepts beyond the common ones, and what
/// builds each from its keys.
const SHAPE_TYPES: &[(&str, &[&str], ShapeFn)] = &[
    ("sphere", &["center", "radius"], sphere),
    ("plane", &["normal", "distance"], plane),
    ("box", &["min", "max"], box_),
    ("disk", &["center", "normal", "radius"], disk),
    ("cylinder", &["base", "cap", "radius", "open"], cylinder),
    ("cone", &["base", "cap", "base_radius", "cap_radius", "open"], cone),
    ("paraboloid", &["open"], paraboloid),
    ("hyperboloid", &["sheets", "height", "open"], hyperboloid),
    ("quadric", &["coefficients", "clip_min", "clip_max"], quadric),
    ("torus", &["major_radius", "minor_radius"], torus),
    ("superellipsoid", &["exponents"], superellipsoid),
    ("triangle", &["vertices", "normals"], triangle),
];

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
    let Some(&(_, allowed, build)) = SHAPE_TYPES.iter().find(|(name, ..)| *name == type_name) else {
        let mut names: Vec<_> = SHAPE_TYPES.iter().map(|(n, ..)| format!("`{n}`")).collect();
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

    // Build the shape and its own placement from its keys
    let (shape, shape_placement) = build(ctx, label, obj)?;

    let world_from_object = transform_matrix(ctx, label, obj, shape_placement)?;
    let material = object_material(ctx, label, o, mats)?.unwrap_or(default_material);
    Ok(Object { shape, material, world_from_object })
}

/// A point key, or `default` when it is absent.
fn point(ctx: &Ctx, v: &Option<Spanned<[f64; 3]>>, what: &str, default: DVec3) -> Result<DVec3, SceneError> {
    match v {
        Some(p) => ctx.finite3(p, what),
        None => Ok(default),
    }
}

/// A positive number key, or `default` when it is absent.
fn positive(ctx: &Ctx, label: &str, v: &Option<Spanned<f64>>, what: &str, default: f64) -> Result<f64, SceneError> {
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
}

/// A direction key made unit length, or +y when it is absent.
fn unit(ctx: &Ctx, label: &str, v: &Option<Spanned<[f64; 3]>>, what: &str) -> Result<DVec3, SceneError> {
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
}

/// Whether a surface that may be open is (`open = true`).
fn is_open(o: &ObjectDesc) -> bool {
    o.open.as_ref().is_some_and(|b| *b.get_ref())
}

/// The axis of a cylinder or cone: `base` and `cap`, which must differ.
fn segment(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(DVec3, DVec3), SceneError> {
    let o = obj.get_ref();
    let base = point(ctx, &o.base, "base", DVec3::ZERO)?;
    let cap = point(ctx, &o.cap, "cap", DVec3::Y)?;
    if (cap - base).length() < 1e-12 {
        let at = o.cap.as_ref().or(o.base.as_ref()).map_or(obj.span(), |s| s.span());
        return ctx.err(at, format!("{label}: cap must differ from base"));
    }
    Ok((base, cap))
}

/// A `sphere`: the unit sphere scaled by `radius` and moved to `center`.
fn sphere(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let center = point(ctx, &o.center, "center", DVec3::ZERO)?;
    let radius = positive(ctx, label, &o.radius, "radius", 1.0)?;
    Ok((Shape::Sphere, DMat4::from_translation(center) * DMat4::from_scale(DVec3::splat(radius))))
}

/// A `plane`: the y = 0 plane turned to face `normal` and moved `distance` along it.
fn plane(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let normal = unit(ctx, label, &o.normal, "normal")?;
    let distance = ctx.number(&o.distance, "distance", 0.0, f64::NEG_INFINITY, f64::INFINITY)?;
    let placement =
        DMat4::from_translation(normal * distance) * DMat4::from_quat(DQuat::from_rotation_arc(DVec3::Y, normal));
    Ok((Shape::Plane, placement))
}

/// A `box`: the cube from -1 to 1 scaled and moved onto `min`..`max`.
fn box_(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let lo = point(ctx, &o.min, "min", DVec3::splat(-1.0))?;
    let hi = point(ctx, &o.max, "max", DVec3::splat(1.0))?;
    if (hi - lo).min_element() <= 0.0 {
        let at = o.max.as_ref().or(o.min.as_ref()).map_or(obj.span(), |s| s.span());
        return ctx.err(at, format!("{label}: every component of max must exceed min"));
    }
    Ok((Shape::Box, DMat4::from_translation((lo + hi) * 0.5) * DMat4::from_scale((hi - lo) * 0.5)))
}

/// A `disk`: the unit disk in y = 0 turned to face `normal`, scaled by `radius`
/// and moved to `center`.
fn disk(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let center = point(ctx, &o.center, "center", DVec3::ZERO)?;
    let normal = unit(ctx, label, &o.normal, "normal")?;
    let radius = positive(ctx, label, &o.radius, "radius", 1.0)?;
    let placement = DMat4::from_translation(center)
        * DMat4::from_quat(DQuat::from_rotation_arc(DVec3::Y, normal))
        * DMat4::from_scale(DVec3::splat(radius));
    Ok((Shape::Disk, placement))
}

/// A `cylinder`: the unit cylinder from y = 0 to 1 placed on the segment from
/// `base` to `cap` and scaled by `radius`.
fn cylinder(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let (base, cap) = segment(ctx, label, obj)?;
    let radius = positive(ctx, label, &o.radius, "radius", 1.0)?;
    Ok((Shape::Cylinder { open: is_open(o) }, axis_placement(base, cap, radius)))
}

/// A `cone`: its radii normalised so the larger is 1, placed on the segment from
/// `base` to `cap` and scaled by the larger radius.
fn cone(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let (base, cap) = segment(ctx, label, obj)?;
    let r0 = ctx.number(&o.base_radius, "base_radius", 1.0, 0.0, f64::INFINITY)?;
    let r1 = ctx.number(&o.cap_radius, "cap_radius", 0.0, 0.0, f64::INFINITY)?;
    let largest = r0.max(r1);
    if largest <= 0.0 {
        let at = o.base_radius.as_ref().or(o.cap_radius.as_ref()).map_or(obj.span(), |s| s.span());
        return ctx.err(at, format!("{label}: base_radius and cap_radius cannot both be 0"));
    }
    let shape = Shape::Cone { base_radius: (r0 / largest) as f32, cap_radius: (r1 / largest) as f32, open: is_open(o) };
    Ok((shape, axis_placement(base, cap, largest)))
}

/// A `paraboloid`: canonical, placed only by its transforms.
fn paraboloid(_ctx: &Ctx, _label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    Ok((Shape::Paraboloid { open: is_open(o) }, DMat4::IDENTITY))
}

/// A `hyperboloid` of one or two `sheets`, clipped to |y| <= `height`.
fn hyperboloid(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let k = match &o.sheets {
        None => 1.0,
        Some(s) => match *s.get_ref() {
            1 => 1.0,
            2 => -1.0,
            other => return ctx.err(s.span(), format!("{label}: sheets must be 1 or 2, not {other}")),
        },
    };
    let default_height = if k > 0.0 { 1.0 } else { 2.0 };
    let height = positive(ctx, label, &o.height, "height", default_height)?;
    if k < 0.0 && height <= 1.0 {
        let at = o.height.as_ref().map_or(obj.span(), |s| s.span());
        return ctx.err(at, format!("{label}: a two-sheet hyperboloid starts at |y| = 1, so height must exceed 1"));
    }
    Ok((Shape::Hyperboloid { k, height: height as f32, open: is_open(o) }, DMat4::IDENTITY))
}

/// A general `quadric` from its ten `coefficients`, optionally clipped to the
/// box `clip_min`..`clip_max`.
fn quadric(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let Some(c) = &o.coefficients else {
        return ctx.err(obj.span(), format!("{label}: a quadric needs `coefficients` (A..J)"));
    };
    let coefficients = c.get_ref().map(|x| x as f32);
    if c.get_ref().iter().any(|x| !x.is_finite()) || coefficients[..9].iter().all(|&x| x == 0.0) {
        return ctx.err(c.span(), format!("{label}: quadric coefficients must be finite and not all of A..I zero"));
    }
    let clip = match (&o.clip_min, &o.clip_max) {
        (None, None) => None,
        (Some(lo), Some(hi)) => {
            let (l, h) = (ctx.finite3(lo, "clip_min")?, ctx.finite3(hi, "clip_max")?);
            if (h - l).min_element() <= 0.0 {
                return ctx.err(hi.span(), format!("{label}: every component of clip_max must exceed clip_min"));
            }
            Some((l.as_vec3(), h.as_vec3()))
        }
        (Some(s), None) | (None, Some(s)) => {
            return ctx.err(s.span(), format!("{label}: clip_min and clip_max go together"));
        }
    };
    Ok((Shape::Quadric { coefficients, clip }, DMat4::IDENTITY))
}

/// A `torus` in the xz plane with `major_radius` and `minor_radius`.
fn torus(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let major = positive(ctx, label, &o.major_radius, "major_radius", 1.0)?;
    let minor = positive(ctx, label, &o.minor_radius, "minor_radius", 0.25)?;
    if minor >= major {
        let at = o.minor_radius.as_ref().or(o.major_radius.as_ref()).map_or(obj.span(), |s| s.span());
        return ctx.err(at, format!("{label}: minor_radius ({minor}) must be less than major_radius ({major})"));
    }
    Ok((Shape::Torus { major: major as f32, minor: minor as f32 }, DMat4::IDENTITY))
}

/// A `superellipsoid` with its two `exponents`.
fn superellipsoid(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
    let [e, n] = match &o.exponents {
        None => [1.0, 1.0],
        Some(x) => {
            let v = *x.get_ref();
            if v.iter().any(|&x| !(0.1..=4.0).contains(&x)) {
                return ctx.err(x.span(), format!("{label}: exponents must each be between 0.1 and 4, not {v:?}"));
            }
            v
        }
    };
    Ok((Shape::Superellipsoid { e: e as f32, n: n as f32 }, DMat4::IDENTITY))
}

/// A `triangle` from its `vertices`, with optional per-vertex `normals`.
fn triangle(ctx: &Ctx, label: &str, obj: &Spanned<ObjectDesc>) -> Result<(Shape, DMat4), SceneError> {
    let o = obj.get_ref();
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
    Ok((Shape::Triangle { vertices: p.map(|p| p.as_vec3()), normals }, DMat4::IDENTITY))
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
            mats.list.push(validate_material(ctx, desc)?);
            Ok(Some((mats.list.len() - 1) as u32))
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
