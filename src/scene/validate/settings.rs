//! The camera, render settings, lights and materials.

use glam::{DMat4, DVec3, Vec3};
use toml::Spanned;

use super::objects::describe;
use super::{Ctx, MAX_IMAGE_SIDE};
use crate::error::SceneError;
use crate::scene::format::{ColorDesc, LightDesc, MaterialDesc, PatternDesc, SceneFile};
use std::path::PathBuf;

use crate::scene::transform::{check_placement, op_matrix};
use crate::scene::{
    Camera, EnvironmentImage, Fade, Light, Material, Projection, RenderSettings, TextureImage, MAX_TRACE_DEPTH,
};
use crate::shared::Pattern;
use crate::texture::{
    srgb_decode, DEFAULT_OCTAVES, FILTER_NAMES, MAP_NAMES, MAP_UV, MAX_OCTAVES, PATTERN_IMAGE, PATTERN_MARBLE,
    PATTERN_NAMES, PATTERN_NOISE, PATTERN_WOOD, WRAP_NAMES,
};

pub(super) fn validate_camera(ctx: &Ctx, file: &SceneFile) -> Result<Camera, SceneError> {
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
                match u32::try_from(x) {
                    Ok(side) if (1..=MAX_IMAGE_SIDE).contains(&side) => Ok(side),
                    _ => ctx.err(s.span(), format!("{what} must be between 1 and {MAX_IMAGE_SIDE} pixels, not {x}")),
                }
            }
            None => Ok(default),
        }
    };
    let projection = match &cam.projection {
        None => Projection::Pinhole,
        Some(p) => match p.get_ref().as_str() {
            "pinhole" => Projection::Pinhole,
            "orthographic" => Projection::Orthographic,
            "equirectangular" => Projection::Equirectangular,
            "fisheye" => {
                Projection::Fisheye(ctx.number(&cam.fisheye_angle, "camera.fisheye_angle", 180.0, 1.0, 360.0)?)
            }
            other => {
                return ctx.err(
                    p.span(),
                    format!("unknown projection `{other}`; expected pinhole, orthographic, equirectangular or fisheye"),
                )
            }
        },
    };
    if let (Some(a), false) = (&cam.fisheye_angle, matches!(projection, Projection::Fisheye(_))) {
        return ctx.err(a.span(), "camera.fisheye_angle goes with projection = \"fisheye\"");
    }
    let aperture = ctx.number(&cam.aperture, "camera.aperture", 0.0, 0.0, f64::INFINITY)?;
    if let (Some(a), true) = (&cam.aperture, aperture > 0.0 && projection != Projection::Pinhole) {
        return ctx.err(a.span(), "depth of field (camera.aperture) needs the pinhole projection");
    }
    let focal_distance = match &cam.focal_distance {
        Some(_) => Some(ctx.number(&cam.focal_distance, "camera.focal_distance", 1.0, 1e-9, f64::INFINITY)?),
        None => None,
    };
    Ok(Camera {
        position,
        look_at,
        up,
        fov_deg,
        width: side(&cam.width, "camera.width", 640)?,
        height: side(&cam.height, "camera.height", 480)?,
        projection,
        aperture,
        focal_distance,
    })
}

pub(super) fn validate_render(ctx: &Ctx, file: &SceneFile) -> Result<RenderSettings, SceneError> {
    let mut settings = RenderSettings {
        max_depth: 5,
        min_weight: 1.0 / 255.0,
        background: Vec3::ZERO,
        ambient_light: Vec3::ONE,
        transparent_shadows: false,
        environment_intensity: 1.0,
        environment_rotate: 0.0,
    };
    let Some(r) = &file.render else {
        return Ok(settings);
    };
    if let Some(d) = &r.max_depth {
        let x = *d.get_ref();
        match u32::try_from(x) {
            Ok(depth) if (1..=MAX_TRACE_DEPTH).contains(&depth) => settings.max_depth = depth,
            _ => {
                return ctx.err(
                    d.span(),
                    format!("render.max_depth must be between 1 and {MAX_TRACE_DEPTH} (the GPU ray stack holds {MAX_TRACE_DEPTH}), not {x}"),
                )
            }
        }
    }
    settings.min_weight = ctx.number_f32(&r.min_weight, "render.min_weight", settings.min_weight as f64, 0.0, 1.0)?;
    if let Some(c) = &r.background {
        settings.background = ctx.color(c, "render.background")?;
    }
    settings.transparent_shadows = r.transparent_shadows.as_ref().is_some_and(|t| *t.get_ref());
    if let Some(c) = &r.ambient_light {
        settings.ambient_light = ctx.color(c, "render.ambient_light")?;
    }
    Ok(settings)
}

/// The environment image `render.environment` names (relative to the
/// scene file), decoded to linear radiance (Radiance HDR and OpenEXR as
/// stored, 8-bit images decoded from sRGB), with its intensity and turn
/// set in `render`; with `environment_ambient`, the ambient light becomes
/// its mean radiance over the sphere of directions.
pub(super) fn validate_environment(
    ctx: &Ctx,
    file: &SceneFile,
    render: &mut RenderSettings,
) -> Result<Option<EnvironmentImage>, SceneError> {
    let Some(r) = &file.render else { return Ok(None) };
    let Some(name) = &r.environment else {
        for (key, at) in [
            ("environment_intensity", r.environment_intensity.as_ref().map(Spanned::span)),
            ("environment_rotate", r.environment_rotate.as_ref().map(Spanned::span)),
            ("environment_ambient", r.environment_ambient.as_ref().map(Spanned::span)),
        ] {
            if let Some(at) = at {
                return ctx.err(at, format!("render.{key} needs render.environment"));
            }
        }
        return Ok(None);
    };
    render.environment_intensity =
        ctx.number_f32(&r.environment_intensity, "render.environment_intensity", 1.0, 0.0, f64::INFINITY)?;
    render.environment_rotate =
        ctx.number(&r.environment_rotate, "render.environment_rotate", 0.0, -360.0, 360.0)?.to_radians();
    let path = ctx.path.parent().unwrap_or(std::path::Path::new("")).join(name.get_ref());
    let decoded = match image::ImageReader::open(&path).and_then(|r| r.with_guessed_format()) {
        Ok(reader) => reader.decode(),
        Err(e) => return ctx.err(name.span(), format!("cannot read environment `{}`: {e}", path.display())),
    };
    let img = match decoded {
        Ok(img) => img,
        Err(e) => return ctx.err(name.span(), format!("cannot decode environment `{}`: {e}", path.display())),
    };
    // 8-bit images store sRGB; float formats linear radiance
    let srgb = matches!(
        img.color(),
        image::ColorType::L8 | image::ColorType::La8 | image::ColorType::Rgb8 | image::ColorType::Rgba8
    );
    let (width, height) = (img.width(), img.height());
    let texels: Vec<Vec3> = if srgb {
        img.to_rgb8().pixels().map(|p| Vec3::new(srgb_decode(p[0]), srgb_decode(p[1]), srgb_decode(p[2]))).collect()
    } else {
        img.to_rgb32f().pixels().map(|p| Vec3::from(p.0)).collect()
    };
    if let Some(bad) = texels.iter().position(|t| !t.is_finite() || t.min_element() < 0.0) {
        return ctx
            .err(name.span(), format!("environment `{}`: texel {bad} is not finite and non-negative", path.display()));
    }
    if r.environment_ambient.as_ref().is_some_and(|a| *a.get_ref()) {
        // The mean over the sphere: each row weighted by the cosine of its latitude
        let mut sum = glam::DVec3::ZERO;
        let mut weight = 0.0;
        for y in 0..height {
            let latitude = std::f64::consts::PI * (0.5 - (f64::from(y) + 0.5) / f64::from(height));
            let w = latitude.cos();
            for x in 0..width {
                sum += w * texels[(y * width + x) as usize].as_dvec3();
                weight += w;
            }
        }
        render.ambient_light = (sum / weight).as_vec3() * render.environment_intensity;
    }
    Ok(Some(EnvironmentImage { file: path, width, height, texels }))
}

/// The most shadow-ray strata an area light may have along each edge.
pub const MAX_LIGHT_SAMPLES: u32 = 64;

pub(super) fn validate_light(ctx: &Ctx, light: &Spanned<LightDesc>) -> Result<Light, SceneError> {
    let l = light.get_ref();
    let color = match &l.color {
        Some(c) => ctx.color(c, "light.color")?,
        None => Vec3::ONE,
    };
    let intensity = ctx.number_f32(&l.intensity, "light.intensity", 1.0, 0.0, f64::INFINITY)?;
    let radiance = color * intensity;
    let kind = match &l.kind {
        Some(k) => match k.get_ref().as_str() {
            "point" | "directional" | "spot" | "area" | "sphere" => k.get_ref().as_str(),
            other => {
                return ctx.err(
                    k.span(),
                    format!("unknown light type `{other}` (expected point, directional, spot, area or sphere)"),
                )
            }
        },
        None => match (&l.position, &l.direction, &l.point_at) {
            (Some(_), None, None) => "point",
            (Some(_), None, Some(_)) => "spot",
            (None, Some(_), _) => "directional",
            (Some(_), Some(d), _) => {
                return ctx
                    .err(d.span(), "a light has either `position` (point) or `direction` (directional), not both")
            }
            (None, None, _) => {
                return ctx
                    .err(light.span(), "a light needs `position` (point light) or `direction` (directional light)")
            }
        },
    };
    // Each key only where it is read
    let span = |v: &Option<Spanned<f64>>| v.as_ref().map(Spanned::span);
    let area = kind == "area" || kind == "sphere";
    for (key, at, allowed) in [
        ("point_at", l.point_at.as_ref().map(Spanned::span), kind == "spot"),
        ("radius", span(&l.radius), kind == "spot" || kind == "sphere"),
        ("falloff", span(&l.falloff), kind == "spot"),
        ("tightness", span(&l.tightness), kind == "spot"),
        ("fade_distance", span(&l.fade_distance), kind == "point" || kind == "spot"),
        ("fade_power", span(&l.fade_power), kind == "point" || kind == "spot"),
        ("axis1", l.axis1.as_ref().map(Spanned::span), kind == "area"),
        ("axis2", l.axis2.as_ref().map(Spanned::span), kind == "area"),
        ("samples", l.samples.as_ref().map(Spanned::span), area),
        ("direction", l.direction.as_ref().map(Spanned::span), kind == "directional"),
        ("position", l.position.as_ref().map(Spanned::span), kind != "directional"),
    ] {
        if let (Some(at), false) = (at, allowed) {
            return ctx.err(at, format!("a {kind} light has no `{key}`"));
        }
    }
    if kind == "directional" {
        let Some(d) = &l.direction else {
            return ctx.err(light.span(), "a directional light needs `direction`");
        };
        let dir = ctx.finite3(d, "light.direction")?;
        if dir.length() < 1e-12 {
            return ctx.err(d.span(), "light.direction must not be zero");
        }
        return Ok(Light::Directional { direction: dir.normalize(), radiance });
    }
    let Some(p) = &l.position else {
        return ctx.err(light.span(), format!("a {kind} light needs `position`"));
    };
    let position = ctx.finite3(p, "light.position")?;
    if area {
        let samples = match &l.samples {
            Some(s) => {
                let [a, b] = *s.get_ref();
                match (u32::try_from(a), u32::try_from(b)) {
                    (Ok(a), Ok(b)) if (1..=MAX_LIGHT_SAMPLES).contains(&a) && (1..=MAX_LIGHT_SAMPLES).contains(&b) => {
                        [a, b]
                    }
                    _ => {
                        return ctx
                            .err(s.span(), format!("light.samples must be two counts from 1 to {MAX_LIGHT_SAMPLES}"))
                    }
                }
            }
            None => [4, 4],
        };
        if kind == "sphere" {
            let radius = ctx.number(&l.radius, "radius", 1.0, 1e-9, f64::INFINITY)?;
            return Ok(Light::Sphere { center: position, radius, samples, radiance });
        }
        let (Some(a1), Some(a2)) = (&l.axis1, &l.axis2) else {
            return ctx.err(light.span(), "an area light needs `axis1` and `axis2`, its two edges");
        };
        let (axis1, axis2) = (ctx.finite3(a1, "light.axis1")?, ctx.finite3(a2, "light.axis2")?);
        if axis1.cross(axis2).length() < 1e-12 * axis1.length().max(1.0) * axis2.length().max(1.0) {
            return ctx
                .err(a2.span(), "an area light's axis1 and axis2 must span a rectangle (non-zero, not parallel)");
        }
        return Ok(Light::Rect { center: position, axis1, axis2, samples, radiance });
    }
    let fade = Fade {
        power: ctx.number_f32(&l.fade_power, "fade_power", 0.0, 0.0, 10.0)?,
        distance: ctx.number_f32(&l.fade_distance, "fade_distance", 1.0, 1e-6, f64::INFINITY)?,
    };
    if let (Some(d), 0.0) = (&l.fade_distance, fade.power) {
        return ctx.err(d.span(), "fade_distance needs a fade_power above 0 (1 linear, 2 quadratic)");
    }
    if kind == "point" {
        return Ok(Light::Point { position, radiance, fade });
    }
    let Some(at) = &l.point_at else {
        return ctx.err(light.span(), "a spot light needs `point_at`");
    };
    let axis = ctx.finite3(at, "light.point_at")? - position;
    if axis.length() < 1e-12 {
        return ctx.err(at.span(), "a spot light's point_at must differ from its position");
    }
    let radius = ctx.number(&l.radius, "radius", 30.0, 0.0, 90.0)?;
    let falloff = ctx.number(&l.falloff, "falloff", radius.max(45.0), 0.0, 90.0)?;
    if falloff < radius {
        let at = l.falloff.as_ref().map_or(light.span(), Spanned::span);
        return ctx.err(at, format!("falloff ({falloff} degrees) must be at least radius ({radius} degrees)"));
    }
    Ok(Light::Spot {
        position,
        axis: axis.normalize(),
        radius: radius.to_radians(),
        falloff: falloff.to_radians(),
        tightness: ctx.number_f32(&l.tightness, "tightness", 0.0, 0.0, 1000.0)?,
        radiance,
        fade,
    })
}

pub(super) fn validate_material(ctx: &Ctx, m: &MaterialDesc) -> Result<Material, SceneError> {
    let d = Material::default();
    let inf = f64::INFINITY;
    let (color, pattern, textures) = match &m.color {
        Some(c) => match c.get_ref() {
            ColorDesc::Constant(k) => (ctx.color(&Spanned::new(c.span(), *k), "material color")?, None, [None; 2]),
            ColorDesc::Pattern(p) => {
                let (pattern, textures) = validate_pattern(ctx, p, c.span(), true)?;
                ((pattern.colors[0] + pattern.colors[1]) * 0.5, Some(pattern), textures)
            }
        },
        None => (d.color, None, [None; 2]),
    };
    Ok(Material {
        color,
        pattern,
        textures,
        fresnel: m.fresnel.as_ref().is_some_and(|f| *f.get_ref()),
        absorption: absorption(ctx, m)?,
        ambient: ctx.number_f32(&m.ambient, "ambient", d.ambient as f64, 0.0, inf)?,
        diffuse: ctx.number_f32(&m.diffuse, "diffuse", d.diffuse as f64, 0.0, inf)?,
        specular: ctx.number_f32(&m.specular, "specular", d.specular as f64, 0.0, inf)?,
        shininess: ctx.number_f32(&m.shininess, "shininess", d.shininess as f64, 0.0, 1e6)?,
        reflection: ctx.number_f32(&m.reflection, "reflection", d.reflection as f64, 0.0, 1.0)?,
        transparency: ctx.number_f32(&m.transparency, "transparency", d.transparency as f64, 0.0, 1.0)?,
        ior: ctx.number_f32(&m.ior, "ior", d.ior as f64, 0.01, 100.0)?,
        vertex_colors: false,
    })
}

/// A material's absorption per unit length: `absorption`, or from
/// `transmission_color` kept after `transmission_distance`
/// (`-ln(c) / d` per channel), or none.
fn absorption(ctx: &Ctx, m: &MaterialDesc) -> Result<Vec3, SceneError> {
    match (&m.absorption, &m.transmission_color, &m.transmission_distance) {
        (Some(a), None, None) => ctx.color(a, "absorption"),
        (None, Some(c), d) => {
            let color = ctx.color(c, "transmission_color")?;
            if color.min_element() <= 0.0 || color.max_element() > 1.0 {
                return ctx.err(c.span(), "transmission_color must be above 0 and at most 1 in each channel");
            }
            let distance = ctx.number(d, "transmission_distance", 1.0, 1e-6, f64::INFINITY)?;
            #[expect(clippy::cast_possible_truncation, reason = "at most -ln(f32::MIN_POSITIVE) / 1e-6, within f32")]
            let a = |c: f32| (-f64::from(c).ln() / distance) as f32;
            Ok(Vec3::new(a(color.x), a(color.y), a(color.z)))
        }
        (None, None, Some(d)) => ctx.err(d.span(), "transmission_distance needs transmission_color"),
        (Some(_), Some(c), _) => ctx.err(c.span(), "a material has `absorption` or `transmission_color`, not both"),
        (Some(_), None, Some(d)) => {
            ctx.err(d.span(), "transmission_distance goes with transmission_color, not absorption")
        }
        (None, None, None) => Ok(Vec3::ZERO),
    }
}

/// A colour pattern: its name (or its image), colours, placement (`scale`
/// first, then `transform`, inverted into `texture_from_model`) and, for the
/// noisy ones, turbulence, octaves and seed; for an image, its map, wrap
/// mode and filter. With `outer`, each of its colours may be a pattern of
/// its own (returned beside it, its colour left black); one inside
/// another's `colors` takes constant colours only.
fn validate_pattern(
    ctx: &Ctx,
    p: &PatternDesc,
    whole: std::ops::Range<usize>,
    outer: bool,
) -> Result<(Pattern, [Option<Pattern>; 2]), SceneError> {
    let (kind, name, at) = match (&p.pattern, &p.image) {
        (Some(n), None) => {
            let name = n.get_ref().as_str();
            let Some(kind) = (0u32..).zip(PATTERN_NAMES).find_map(|(k, m)| (m == name).then_some(k)) else {
                return ctx
                    .err(n.span(), format!("unknown pattern `{name}`; the patterns are {}", PATTERN_NAMES.join(", ")));
            };
            (kind, name, n.span())
        }
        (None, Some(i)) => (PATTERN_IMAGE, "image", i.span()),
        (Some(_), Some(i)) => return ctx.err(i.span(), "a colour has a `pattern` or an `image`, not both"),
        (None, None) => return ctx.err(whole, "a colour table needs a `pattern` or an `image`"),
    };
    let mut colors = [Vec3::ONE, Vec3::ZERO];
    let mut textures = [None; 2];
    if let Some(c) = &p.colors {
        for (i, entry) in c.get_ref().iter().enumerate() {
            match entry.get_ref() {
                ColorDesc::Constant(k) => colors[i] = ctx.color(&Spanned::new(entry.span(), *k), "pattern colors")?,
                ColorDesc::Pattern(inner) if outer => {
                    textures[i] = Some(validate_pattern(ctx, inner, entry.span(), false)?.0);
                    colors[i] = Vec3::ZERO;
                }
                ColorDesc::Pattern(_) => {
                    return ctx.err(entry.span(), "a pattern inside another's `colors` takes colours, not patterns");
                }
            }
        }
    }
    // Each key only where it is read: a seed by the noisy patterns,
    // turbulence by marble and wood, colours by the patterns, the image
    // options by images
    let is_image = kind == PATTERN_IMAGE;
    let noisy = (PATTERN_NOISE..=PATTERN_WOOD).contains(&kind);
    let turbulent = (PATTERN_MARBLE..=PATTERN_WOOD).contains(&kind);
    let span = |v: &Option<Spanned<String>>| v.as_ref().map(Spanned::span);
    for (key, span, allowed) in [
        ("turbulence", p.turbulence.as_ref().map(Spanned::span), turbulent),
        ("octaves", p.octaves.as_ref().map(Spanned::span), turbulent),
        ("seed", p.seed.as_ref().map(Spanned::span), noisy),
        ("colors", p.colors.as_ref().map(Spanned::span), !is_image),
        ("wrap", span(&p.wrap), is_image),
        ("filter", span(&p.filter), is_image),
    ] {
        if let (Some(span), false) = (span, allowed) {
            let what = if is_image { "an image".to_owned() } else { format!("pattern `{name}`") };
            return ctx.err(span, format!("{what} has no `{key}`"));
        }
    }
    let turbulence = ctx.number_f32(&p.turbulence, "turbulence", 0.0, 0.0, 1e3)?;
    let octaves = match &p.octaves {
        Some(o) => match u32::try_from(*o.get_ref()) {
            Ok(n) if (1..=MAX_OCTAVES).contains(&n) => n,
            _ => return ctx.err(o.span(), format!("octaves must be between 1 and {MAX_OCTAVES}")),
        },
        None => DEFAULT_OCTAVES,
    };
    let seed = match &p.seed {
        Some(s) => match u32::try_from(*s.get_ref()) {
            Ok(n) => n,
            Err(_) => return ctx.err(s.span(), "seed must be a whole number from 0 to 4294967295"),
        },
        None => 0,
    };
    let choice = |v: &Option<Spanned<String>>, what: &str, names: &[&str]| -> Result<u32, SceneError> {
        let Some(v) = v else { return Ok(0) };
        match (0u32..).zip(names).find_map(|(k, n)| (*n == v.get_ref().as_str()).then_some(k)) {
            Some(k) => Ok(k),
            None => {
                ctx.err(v.span(), format!("unknown {what} `{}`; expected one of {}", v.get_ref(), names.join(", ")))
            }
        }
    };
    // A pattern has no image to project: only the surface's coordinates
    if let (Some(map), false) = (&p.map, is_image) {
        if map.get_ref() != MAP_NAMES[MAP_UV as usize] {
            return ctx.err(map.span(), format!("pattern `{name}` takes no map but `map = \"uv\"`"));
        }
    }
    let image_options = choice(&p.map, "map", &MAP_NAMES)?
        | choice(&p.wrap, "wrap", &WRAP_NAMES)? << 4
        | choice(&p.filter, "filter", &FILTER_NAMES)? << 8;
    let image = match &p.image {
        Some(file) => load_image(ctx, file)?,
        None => 0,
    };

    // Object space from pattern space: the scale, then the transform
    let mut m = DMat4::IDENTITY;
    if let Some(s) = &p.scale {
        let v = DVec3::from(s.get_ref().0);
        if !v.is_finite() || v.min_element() <= 0.0 {
            return ctx.err(s.span(), "pattern scale must be finite and positive");
        }
        m = DMat4::from_scale(v);
    }
    for op in p.transform.iter().flatten() {
        m = op_matrix(op.get_ref()) * m;
        if let Err(problem) = check_placement(&m) {
            return ctx.err(op.span(), format!("pattern transform: {}", describe(problem)));
        }
    }
    if let Err(problem) = check_placement(&m) {
        return ctx.err(at, format!("pattern placement: {}", describe(problem)));
    }
    let pattern =
        Pattern { kind, colors, texture_from_model: m.inverse(), turbulence, octaves, seed, image, image_options };
    Ok((pattern, textures))
}

/// The index in the scene's images of the image file `file` names
/// (relative to the scene file), reading it the first time.
fn load_image(ctx: &Ctx, file: &Spanned<String>) -> Result<u32, SceneError> {
    let path = ctx.path.parent().unwrap_or(std::path::Path::new("")).join(file.get_ref());
    match image_index(ctx, path, None) {
        Ok(index) => ctx.index(index, file.span(), "images"),
        Err(message) => ctx.err(file.span(), message),
    }
}

/// The index in the scene's images of the image at `path` (or, with
/// `embedded`, of the image of that name whose encoded bytes the mesh file
/// at `path` holds), decoding it the first time; or why it cannot be read.
pub(super) fn image_index(ctx: &Ctx, path: PathBuf, embedded: Option<(&str, &[u8])>) -> Result<usize, String> {
    let name = embedded.map(|(name, _)| name.to_owned());
    if let Some(i) = ctx.images.borrow().iter().position(|i| i.file == path && i.embedded == name) {
        return Ok(i);
    }
    let what = match &name {
        Some(n) => format!("{}{n}", path.display()),
        None => path.display().to_string(),
    };
    let decoded = match embedded {
        Some((_, bytes)) => image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| format!("cannot read image `{what}`: {e}"))?
            .decode(),
        None => image::ImageReader::open(&path)
            .and_then(|r| r.with_guessed_format())
            .map_err(|e| format!("cannot read image `{what}`: {e}"))?
            .decode(),
    };
    let rgba = decoded.map_err(|e| format!("cannot decode image `{what}`: {e}"))?.to_rgba8();
    let (width, height) = rgba.dimensions();
    let texels = rgba.pixels().map(|p| u32::from_le_bytes(p.0)).collect();
    let index = ctx.images.borrow().len();
    ctx.images.borrow_mut().push(TextureImage { file: path, embedded: name, width, height, texels });
    Ok(index)
}
