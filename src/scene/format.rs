//! The scene file as written: plain serde types that keep the source span of
//! every value that validation may need to point at. Nothing here checks
//! meaning; [`super::validate`] does.
//!
//! Every table denies unknown keys, so a misspelt key is an error with its
//! line and column rather than a silently ignored setting. The keys, units
//! and defaults are documented in `scenes/README.md`.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

/// A whole scene file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// `[camera]`.
    pub camera: Option<CameraDesc>,
    /// `[render]`.
    pub render: Option<RenderDesc>,
    /// `[[light]]` entries.
    #[serde(default)]
    pub light: Vec<Spanned<LightDesc>>,
    /// `[material.NAME]` tables.
    #[serde(default)]
    pub material: BTreeMap<String, Spanned<MaterialDesc>>,
    /// `[[object]]` entries.
    #[serde(default)]
    pub object: Vec<Spanned<ObjectDesc>>,
}

/// `[camera]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    /// Eye point.
    pub position: Option<Spanned<[f64; 3]>>,
    /// The point the camera looks at.
    pub look_at: Option<Spanned<[f64; 3]>>,
    /// The up direction (need not be orthogonal to the view direction).
    pub up: Option<Spanned<[f64; 3]>>,
    /// Vertical field of view in degrees.
    pub fov: Option<Spanned<f64>>,
    /// Default image width in pixels.
    pub width: Option<Spanned<i64>>,
    /// Default image height in pixels.
    pub height: Option<Spanned<i64>>,
    /// `"pinhole"`, `"orthographic"`, `"equirectangular"` or `"fisheye"`.
    pub projection: Option<Spanned<String>>,
    /// A fisheye's full angle across its circle, degrees.
    pub fisheye_angle: Option<Spanned<f64>>,
    /// Diameter of the thin lens.
    pub aperture: Option<Spanned<f64>>,
    /// Distance of the plane in focus.
    pub focal_distance: Option<Spanned<f64>>,
}

/// `[render]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderDesc {
    /// Longest ray path, counting the primary ray as depth 1.
    pub max_depth: Option<Spanned<i64>>,
    /// Weight below which a secondary ray is not traced.
    pub min_weight: Option<Spanned<f64>>,
    /// Radiance of rays that leave the scene.
    pub background: Option<Spanned<Color>>,
    /// Ambient light, scaled by each material's `ambient`.
    pub ambient_light: Option<Spanned<Color>>,
    /// Shadow rays pass transparent surfaces, filtered by them.
    pub transparent_shadows: Option<Spanned<bool>>,
    /// An equirectangular image (.hdr, .exr, or any image) seen by rays
    /// that leave the scene.
    pub environment: Option<Spanned<String>>,
    /// Scale of the environment's radiance.
    pub environment_intensity: Option<Spanned<f64>>,
    /// Turn of the environment about +y, degrees.
    pub environment_rotate: Option<Spanned<f64>>,
    /// Whether the environment's mean radiance is the ambient light.
    pub environment_ambient: Option<Spanned<bool>>,
}

/// `[[light]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightDesc {
    /// `"point"`, `"directional"`, `"spot"`, `"area"` or `"sphere"`;
    /// inferred from `position`/`direction`/`point_at` when absent.
    #[serde(rename = "type")]
    pub kind: Option<Spanned<String>>,
    /// Position of a point light.
    pub position: Option<Spanned<[f64; 3]>>,
    /// Direction a directional light shines in (from the light to the scene).
    pub direction: Option<Spanned<[f64; 3]>>,
    /// Linear RGB colour.
    pub color: Option<Spanned<Color>>,
    /// Scale of `color`.
    pub intensity: Option<Spanned<f64>>,
    /// The point a spot light aims at.
    pub point_at: Option<Spanned<[f64; 3]>>,
    /// A spot light's fully lit half-angle, degrees; a sphere light's
    /// radius.
    pub radius: Option<Spanned<f64>>,
    /// A rectangular light's edges.
    pub axis1: Option<Spanned<[f64; 3]>>,
    /// A rectangular light's other edge.
    pub axis2: Option<Spanned<[f64; 3]>>,
    /// An area light's strata of shadow rays.
    pub samples: Option<Spanned<[i64; 2]>>,
    /// A spot light's outer half-angle, degrees.
    pub falloff: Option<Spanned<f64>>,
    /// A spot light's narrowing exponent.
    pub tightness: Option<Spanned<f64>>,
    /// The distance at which a fading light has its full intensity.
    pub fade_distance: Option<Spanned<f64>>,
    /// How a light fades: 0 none, 1 linear, 2 quadratic.
    pub fade_power: Option<Spanned<f64>>,
}

/// `[material.NAME]`, or an inline `material = { ... }` table.
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct MaterialDesc {
    /// Linear RGB surface colour, or a colour pattern.
    pub color: Option<Spanned<ColorDesc>>,
    /// Ambient coefficient.
    pub ambient: Option<Spanned<f64>>,
    /// Diffuse (Lambert) coefficient.
    pub diffuse: Option<Spanned<f64>>,
    /// Phong specular coefficient.
    pub specular: Option<Spanned<f64>>,
    /// Phong exponent.
    pub shininess: Option<Spanned<f64>>,
    /// Weight of the mirror-reflected ray.
    pub reflection: Option<Spanned<f64>>,
    /// Weight of the refracted ray.
    pub transparency: Option<Spanned<f64>>,
    /// Index of refraction of the material's inside.
    pub ior: Option<Spanned<f64>>,
    /// Split the transmission by the Fresnel equations.
    pub fresnel: Option<Spanned<bool>>,
    /// Beer-Lambert absorption per unit length inside.
    pub absorption: Option<Spanned<Color>>,
    /// The colour light keeps after `transmission_distance` inside (an
    /// absorption written the way artists think of it).
    pub transmission_color: Option<Spanned<Color>>,
    /// The distance at which light inside keeps `transmission_color`.
    pub transmission_distance: Option<Spanned<f64>>,
}

/// `[[object]]`: a primitive, a mesh or a CSG node, its material and its
/// placement. The keys common to every object and the mesh and CSG keys
/// are read here; the keys of a shape are kept as written (with their
/// spans) for the shape's own parser (`shapes::X::def`), which validation
/// hands them to after checking them against the shape's key list.
#[derive(Debug)]
pub struct ObjectDesc {
    /// `"sphere"`, `"plane"`, `"box"`, ..., `"mesh"`, or a CSG operation
    /// (see `scenes/README.md`).
    pub kind: Spanned<String>,
    /// Optional label used in error messages.
    pub name: Option<Spanned<String>>,
    /// A material name or an inline material table.
    pub material: Option<Spanned<MaterialRef>>,
    /// Transforms applied in the order written.
    pub transform: Option<Vec<Spanned<TransformOp>>>,
    /// Mesh: the mesh file (OBJ, glTF 2.0, PLY), relative to the scene file.
    pub file: Option<Spanned<String>>,
    /// Mesh: a procedural mesh instead of a file: `"sphere"` (bumpy),
    /// `"torus"` or `"height_field"`.
    pub generate: Option<Spanned<String>>,
    /// Mesh with `generate`: about how many triangles.
    pub triangles: Option<Spanned<i64>>,
    /// Mesh with `generate = "sphere"`: the bump amplitude.
    pub bump: Option<Spanned<f64>>,
    /// CSG nodes (`union`, `intersection`, `difference`, `merge`): the
    /// operands, primitives or nodes, in order.
    pub children: Option<Spanned<Vec<Spanned<ObjectDesc>>>>,
    /// Every other key, in file order, with its value as written: the
    /// shape's keys (validation refuses those the shape does not take).
    pub shape_keys: Vec<(String, Spanned<toml::Value>)>,
}

impl<'de> Deserialize<'de> for ObjectDesc {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ObjectVisitor;
        impl<'de> Visitor<'de> for ObjectVisitor {
            type Value = ObjectDesc;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object table")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<ObjectDesc, A::Error> {
                let mut kind = None;
                let mut o = ObjectDesc {
                    kind: Spanned::new(0..0, String::new()),
                    name: None,
                    material: None,
                    transform: None,
                    file: None,
                    generate: None,
                    triangles: None,
                    bump: None,
                    children: None,
                    shape_keys: Vec::new(),
                };
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "type" => kind = Some(map.next_value()?),
                        "name" => o.name = Some(map.next_value()?),
                        "material" => o.material = Some(map.next_value()?),
                        "transform" => o.transform = Some(map.next_value()?),
                        "file" => o.file = Some(map.next_value()?),
                        "generate" => o.generate = Some(map.next_value()?),
                        "triangles" => o.triangles = Some(map.next_value()?),
                        "bump" => o.bump = Some(map.next_value()?),
                        "children" => o.children = Some(map.next_value()?),
                        _ => {
                            let value = map.next_value()?;
                            o.shape_keys.push((key, value));
                        }
                    }
                }
                o.kind = kind.ok_or_else(|| de::Error::missing_field("type"))?;
                Ok(o)
            }
        }
        deserializer.deserialize_map(ObjectVisitor)
    }
}

/// An object's material: the name of a `[material.NAME]` table, or a table.
#[derive(Debug)]
pub enum MaterialRef {
    /// `material = "glass"`.
    Name(String),
    /// `material = { color = [1, 0, 0] }`.
    Inline(Box<MaterialDesc>),
}

/// A material's `color`: a constant colour, or a table naming a pattern.
#[derive(Debug)]
pub enum ColorDesc {
    /// `color = [r, g, b]` or `color = grey`.
    Constant(Color),
    /// `color = { pattern = "checker", ... }` or `color = { image = ... }`.
    Pattern(Box<PatternDesc>),
}

/// `color = { pattern = "...", ... }`: a procedural colour pattern, or
/// `color = { image = "file.png", ... }`: an image.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PatternDesc {
    /// `"checker"`, `"stripes"`, `"gradient"`, `"noise"`, `"marble"` or
    /// `"wood"` (or none, with `image`).
    pub pattern: Option<Spanned<String>>,
    /// A PNG or JPEG file, relative to the scene file.
    pub image: Option<Spanned<String>>,
    /// How an image covers pattern space: `"planar"`, `"spherical"` or
    /// `"cylindrical"`.
    pub map: Option<Spanned<String>>,
    /// An image's coordinates beyond [0, 1]: `"repeat"`, `"clamp"` or
    /// `"mirror"`.
    pub wrap: Option<Spanned<String>>,
    /// An image's filter: `"bilinear"` or `"nearest"`.
    pub filter: Option<Spanned<String>>,
    /// The two colours the pattern blends (white and black by default):
    /// each a colour, or a pattern or image table of its own.
    pub colors: Option<Spanned<[Spanned<ColorDesc>; 2]>>,
    /// Size of one cell, stripe, ramp or noise feature, in object units.
    pub scale: Option<Spanned<Triple>>,
    /// Placement of the pattern in object space, after `scale`.
    pub transform: Option<Vec<Spanned<TransformOp>>>,
    /// How far turbulence moves `marble` and `wood`.
    pub turbulence: Option<Spanned<f64>>,
    /// Octaves of noise in the turbulence.
    pub octaves: Option<Spanned<i64>>,
    /// Seed of the noise of `noise`, `marble` and `wood`.
    pub seed: Option<Spanned<i64>>,
}

impl<'de> Deserialize<'de> for ColorDesc {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ColorVisitor;
        impl<'de> Visitor<'de> for ColorVisitor {
            type Value = ColorDesc;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a colour (a number or an array of three numbers) or a pattern table")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ColorDesc, E> {
                Ok(ColorDesc::Constant(Triple([v; 3])))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ColorDesc, E> {
                Ok(ColorDesc::Constant(Triple([v as f64; 3])))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<ColorDesc, A::Error> {
                let v = <[f64; 3]>::deserialize(de::value::SeqAccessDeserializer::new(seq))?;
                Ok(ColorDesc::Constant(Triple(v)))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<ColorDesc, A::Error> {
                let p = PatternDesc::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(ColorDesc::Pattern(Box::new(p)))
            }
        }
        deserializer.deserialize_any(ColorVisitor)
    }
}

/// One step of a transform list: a single-key table.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TransformOp {
    /// `{ translate = [x, y, z] }`.
    Translate([f64; 3]),
    /// `{ scale = s }` or `{ scale = [sx, sy, sz] }`.
    Scale(Triple),
    /// `{ rotate_x = degrees }`.
    RotateX(f64),
    /// `{ rotate_y = degrees }`.
    RotateY(f64),
    /// `{ rotate_z = degrees }`.
    RotateZ(f64),
    /// `{ matrix = [[...], [...], [...], [...]] }`, row-major, affine.
    Matrix([[f64; 4]; 4]),
}

/// A colour: `[r, g, b]`, or one number for grey.
pub type Color = Triple;

/// Three numbers, written as an array or as one number meaning all three.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triple(pub [f64; 3]);

impl<'de> Deserialize<'de> for Triple {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct TripleVisitor;
        impl<'de> Visitor<'de> for TripleVisitor {
            type Value = Triple;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of three numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Triple, E> {
                Ok(Triple([v; 3]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Triple, E> {
                Ok(Triple([v as f64; 3]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Triple, A::Error> {
                let v = <[f64; 3]>::deserialize(de::value::SeqAccessDeserializer::new(seq))?;
                Ok(Triple(v))
            }
        }
        deserializer.deserialize_any(TripleVisitor)
    }
}

impl<'de> Deserialize<'de> for MaterialRef {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct RefVisitor;
        impl<'de> Visitor<'de> for RefVisitor {
            type Value = MaterialRef;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a material name or a material table")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<MaterialRef, E> {
                Ok(MaterialRef::Name(v.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<MaterialRef, A::Error> {
                let m = MaterialDesc::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(MaterialRef::Inline(Box::new(m)))
            }
        }
        deserializer.deserialize_any(RefVisitor)
    }
}
