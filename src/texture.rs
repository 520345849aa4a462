//! Procedural colour patterns: the value of a pattern at a point of its own
//! space, and the colour a material with a pattern gives a surface point.
//! Twin: `shaders/texture.wgsl`.
//!
//! A pattern is evaluated in the model space of the primitive it colours:
//! the space its shape's own keys are written in (a sphere's `center` and
//! `radius`, a box's `min` and `max`), before the object's `transform` list,
//! so it moves with its object and keeps its size on a shape of any size; a
//! mesh instance's model space is its mesh's, a CSG leaf's is the leaf's
//! own. The pattern's `scale` and `transform` place it there. Each
//! primitive's record holds the map from its object space (the canonical
//! shape's) to pattern space, `texture_from_model * model_from_object`. Each pattern gives a value
//! in `[0, 1]` that blends its two colours, `a (1 - v) + b v`: `checker`
//! and `stripes` give exactly 0 or 1, the others ramps.
//!
//! `noise` is gradient noise (Perlin's improved noise, its twelve gradient
//! directions) on the integer lattice, each lattice point's gradient chosen
//! by a hash of its coordinates and the pattern's seed, so no permutation
//! table is needed and both paths compute the same numbers. `marble` and
//! `wood` are triangle waves across x and around the z axis, disturbed by
//! turbulence (a sum of octaves of the noise's magnitude).
//!
//! Patterns are stored in the scene's `texture_data` (vec4s), one
//! [`PATTERN_WORDS`]-vec4 record each (see [`encode`]).

use glam::{DMat4, Mat4, Vec2, Vec3, Vec4};

use crate::math::{arctan2, longitude, spherical_uv, transform_point};
use crate::shared::{Pattern, SceneRecord};

/// `checker`: parity of the cell `floor(x) + floor(y) + floor(z)`.
pub const PATTERN_CHECKER: u32 = 0;
/// `stripes`: parity of `floor(x)`.
pub const PATTERN_STRIPES: u32 = 1;
/// `gradient`: the fraction of `x`, a ramp repeating every unit.
pub const PATTERN_GRADIENT: u32 = 2;
/// `noise`: gradient noise mapped to `[0, 1]`.
pub const PATTERN_NOISE: u32 = 3;
/// `marble`: a triangle wave across `x`, disturbed by turbulence.
pub const PATTERN_MARBLE: u32 = 4;
/// `wood`: a triangle wave of the distance to the z axis (rings), disturbed
/// by turbulence.
pub const PATTERN_WOOD: u32 = 5;

/// `image`: an image's colour at the point's image coordinates (see
/// [`image_uv`]); written `color = { image = "file.png", ... }`.
pub const PATTERN_IMAGE: u32 = 6;

/// A bit for every pattern tag, [`PATTERNS_UV`] and [`PATTERNS_VERTEX_COLORS`] (see
/// `gpu::shader::ProgramKinds::patterns`).
pub const ALL_PATTERNS: u32 = ((1 << (PATTERN_IMAGE + 1)) - 1) | PATTERNS_UV | PATTERNS_VERTEX_COLORS;

/// The pattern names of the scene format, by tag (the image has its own key).
pub const PATTERN_NAMES: [&str; 6] = ["checker", "stripes", "gradient", "noise", "marble", "wood"];

/// The image's unit square lies in the xy plane of pattern space, v up.
pub const MAP_PLANAR: u32 = 0;
/// u the longitude about +y, v the latitude (0 at the bottom pole).
pub const MAP_SPHERICAL: u32 = 1;
/// u the longitude about +y, v the height y.
pub const MAP_CYLINDRICAL: u32 = 2;
/// The surface's own coordinates (each shape's, see `shapes::shape_uv`)
/// at `(x, y, 0)` of pattern space: for images and patterns alike.
pub const MAP_UV: u32 = 3;
/// The image maps of the scene format, by value.
pub const MAP_NAMES: [&str; 4] = ["planar", "spherical", "cylindrical", "uv"];

/// Options bit of a pattern record: it blends two patterns (the colour
/// tables in its `colors`), whose records' offsets are in word 7's x and y
/// (`NO_PATTERN` for a constant colour, kept in its colour words).
pub const OPTION_TEXTURES: u32 = 1 << 12;

/// Options bit of a pattern record: it, or a pattern it blends, reads
/// surface coordinates.
pub const OPTION_READS_UV: u32 = 1 << 13;

/// A bit of `gpu::shader::ProgramKinds::patterns` beside the pattern tags:
/// some material's pattern reads surface coordinates (`map = "uv"`), so
/// the program holds the shapes' `shape_uv`.
pub const PATTERNS_UV: u32 = 1 << 31;

/// A bit of `gpu::shader::ProgramKinds::patterns` beside the pattern tags:
/// some material shows a mesh's vertex colours (`MATERIAL_VERTEX_COLORS`),
/// so the program reads them.
pub const PATTERNS_VERTEX_COLORS: u32 = 1 << 30;

/// Image coordinates beyond `[0, 1]` repeat the image.
pub const WRAP_REPEAT: u32 = 0;
/// ... take the nearest border texel.
pub const WRAP_CLAMP: u32 = 1;
/// ... repeat the image mirrored every other time.
pub const WRAP_MIRROR: u32 = 2;
/// The wrap modes of the scene format, by value.
pub const WRAP_NAMES: [&str; 3] = ["repeat", "clamp", "mirror"];

/// Bilinear filtering between the four nearest texel centres.
pub const FILTER_BILINEAR: u32 = 0;
/// The texel the point falls in.
pub const FILTER_NEAREST: u32 = 1;
/// The filters of the scene format, by value.
pub const FILTER_NAMES: [&str; 2] = ["bilinear", "nearest"];

/// The linear value of each sRGB-encoded byte (IEC 61966-2-1, in f64),
/// stored at the start of `texture_data` when a scene has images, as 64
/// vec4s: both paths decode texels through the same table.
pub fn srgb_table() -> [Vec4; 64] {
    let decode = |c: usize| srgb_decode(u8::try_from(c).unwrap_or(u8::MAX));
    std::array::from_fn(|i| Vec4::new(decode(4 * i), decode(4 * i + 1), decode(4 * i + 2), decode(4 * i + 3)))
}

/// The linear value of the sRGB-encoded byte `c` (IEC 61966-2-1, in f64).
pub fn srgb_decode(c: u8) -> f32 {
    crate::math::srgb_to_linear(f64::from(c) / 255.0)
}

/// `MaterialRecord::pattern` of a material without a pattern.
pub const NO_PATTERN: u32 = u32::MAX;

/// The vec4s of one pattern record in `texture_data`.
pub const PATTERN_WORDS: usize = 8;

/// Cell boundaries of `checker` and `stripes` sit this far (in pattern
/// units) below the integers, so that a surface lying on a boundary (a
/// plane through the origin, a box face at a whole number) sees one colour
/// rather than the rounding of its points.
pub const PATTERN_EDGE: f32 = 1e-4;

/// The most octaves of turbulence a pattern may sum.
pub const MAX_OCTAVES: u32 = 8;

/// The octaves of turbulence when a pattern names none (POV-Ray's default).
pub const DEFAULT_OCTAVES: u32 = 6;

/// A pattern's record in `texture_data` for a primitive placed in its model
/// space by `model_from_object`: the columns of its object space to pattern
/// space map, the first colour (an image's tint, which multiplies its
/// texels) with the turbulence in `w`, the second colour, then as the bits
/// of f32s the kind, the octaves, the seed and the options (map, wrap << 4,
/// filter << 8, [`OPTION_READS_UV`] for the `uv` map, and `options`), and
/// `words`: for an image its first texel in `texels`, its width and height,
/// and the offset of the sRGB table in `texture_data`; for a pattern with
/// [`OPTION_TEXTURES`] the records of the two it blends.
///
/// A pattern with the `uv` map reads the surface coordinates instead of
/// the object-space point: its map is `texture_from_model` alone, the
/// coordinates being the same wherever the primitive is placed.
pub fn encode(p: &Pattern, model_from_object: DMat4, words: [u32; 4], options: u32) -> [Vec4; PATTERN_WORDS] {
    let reads_uv = if uses_uv(p) { OPTION_READS_UV } else { 0 };
    let options = p.image_options | reads_uv | options;
    let m = if uses_uv(p) { p.texture_from_model } else { p.texture_from_model * model_from_object };
    let m = m.as_mat4();
    let bits = |x: u32| f32::from_bits(x);
    [
        m.x_axis,
        m.y_axis,
        m.z_axis,
        m.w_axis,
        p.colors[0].extend(p.turbulence),
        p.colors[1].extend(0.0),
        Vec4::new(bits(p.kind), bits(p.octaves), bits(p.seed), bits(options)),
        Vec4::new(bits(words[0]), bits(words[1]), bits(words[2]), bits(words[3])),
    ]
}

/// Perlin's fade curve `6t^5 - 15t^4 + 10t^3`.
pub fn fade(t: f32) -> f32 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// A hash of the lattice point `(x, y, z)` and `seed` (murmur3's finaliser
/// over a mix of the coordinates).
pub fn lattice_hash(x: i32, y: i32, z: i32, seed: u32) -> u32 {
    let mut h = seed
        ^ (x as u32).wrapping_mul(0x8da6_b343)
        ^ (y as u32).wrapping_mul(0xd816_3841)
        ^ (z as u32).wrapping_mul(0xcb1a_b31f);
    h ^= h >> 16;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 13;
    h = h.wrapping_mul(0xc2b2_ae35);
    h ^= h >> 16;
    h
}

/// The dot product of the gradient that hash `h` picks (one of the twelve
/// edge directions of a cube, as in Perlin's improved noise) with the offset
/// `(x, y, z)` from its lattice point.
pub fn gradient_dot(h: u32, x: f32, y: f32, z: f32) -> f32 {
    let k = h & 15;
    let u = if k < 8 { x } else { y };
    let v = if k < 4 {
        y
    } else if k == 12 || k == 14 {
        x
    } else {
        z
    };
    let u = if k & 1 == 0 { u } else { -u };
    let v = if k & 2 == 0 { v } else { -v };
    u + v
}

/// The integer part of a lattice coordinate.
#[expect(clippy::cast_possible_truncation, reason = "a floor, saturating beyond i32 as WGSL's conversion does")]
fn lattice(x: f32) -> i32 {
    x as i32
}

/// Gradient noise at `q`, about in `[-1, 1]`, zero at the lattice points.
pub fn noise(q: Vec3, seed: u32) -> f32 {
    let cell = q.floor();
    let f = q - cell;
    let (x, y, z) = (lattice(cell.x), lattice(cell.y), lattice(cell.z));
    let (x1, y1, z1) = (x.wrapping_add(1), y.wrapping_add(1), z.wrapping_add(1));
    let n000 = gradient_dot(lattice_hash(x, y, z, seed), f.x, f.y, f.z);
    let n100 = gradient_dot(lattice_hash(x1, y, z, seed), f.x - 1.0, f.y, f.z);
    let n010 = gradient_dot(lattice_hash(x, y1, z, seed), f.x, f.y - 1.0, f.z);
    let n110 = gradient_dot(lattice_hash(x1, y1, z, seed), f.x - 1.0, f.y - 1.0, f.z);
    let n001 = gradient_dot(lattice_hash(x, y, z1, seed), f.x, f.y, f.z - 1.0);
    let n101 = gradient_dot(lattice_hash(x1, y, z1, seed), f.x - 1.0, f.y, f.z - 1.0);
    let n011 = gradient_dot(lattice_hash(x, y1, z1, seed), f.x, f.y - 1.0, f.z - 1.0);
    let n111 = gradient_dot(lattice_hash(x1, y1, z1, seed), f.x - 1.0, f.y - 1.0, f.z - 1.0);
    let (u, v, w) = (fade(f.x), fade(f.y), fade(f.z));
    let lerp = |a: f32, b: f32, t: f32| a + t * (b - a);
    let nx00 = lerp(n000, n100, u);
    let nx10 = lerp(n010, n110, u);
    let nx01 = lerp(n001, n101, u);
    let nx11 = lerp(n011, n111, u);
    lerp(lerp(nx00, nx10, v), lerp(nx01, nx11, v), w)
}

/// Turbulence: `sum |noise(2^i q)| / 2^i` over `octaves` octaves.
pub fn turbulence(q: Vec3, octaves: u32, seed: u32) -> f32 {
    let mut sum = 0.0;
    let mut scale = 1.0;
    for _ in 0..octaves.min(MAX_OCTAVES) {
        sum += noise(q * scale, seed).abs() / scale;
        scale *= 2.0;
    }
    sum
}

/// A triangle wave of period 1: 0 at the integers, 1 halfway between.
pub fn triangle_wave(x: f32) -> f32 {
    1.0 - (2.0 * (x - x.floor()) - 1.0).abs()
}

/// The parity (0 or 1) of a whole number stored as f32.
#[expect(clippy::cast_possible_truncation, reason = "only the lowest bit is kept; saturation beyond i32 is harmless")]
fn parity(x: f32) -> f32 {
    ((x as i32) & 1) as f32
}

/// The value in `[0, 1]` of pattern `kind` at point `q` of its space.
pub fn pattern_value(kind: u32, q: Vec3, turb: f32, octaves: u32, seed: u32) -> f32 {
    if kind == PATTERN_CHECKER {
        let c = (q + Vec3::splat(PATTERN_EDGE)).floor();
        return parity(c.x + c.y + c.z);
    }
    if kind == PATTERN_STRIPES {
        return parity((q.x + PATTERN_EDGE).floor());
    }
    if kind == PATTERN_GRADIENT {
        return q.x - q.x.floor();
    }
    if kind == PATTERN_NOISE {
        return (0.5 + 0.5 * noise(q, seed)).clamp(0.0, 1.0);
    }
    if kind == PATTERN_MARBLE {
        return triangle_wave(q.x + turb * turbulence(q, octaves, seed));
    }
    triangle_wave((q.x * q.x + q.y * q.y).sqrt() + turb * turbulence(q, octaves, seed))
}

/// The image coordinates of pattern-space point `q` under map `map` (the
/// `uv` map's point is already the surface coordinates placed in pattern
/// space, read as the planar map reads its point).
pub fn image_uv(map: u32, q: Vec3) -> (f32, f32) {
    if map == MAP_SPHERICAL {
        let uv = spherical_uv(q);
        return (uv.x, uv.y);
    }
    if map == MAP_CYLINDRICAL {
        return (longitude(q), q.y);
    }
    (q.x, q.y)
}

/// Texel index `i` of a row or column of `n` texels, wrapped by `wrap`.
pub fn wrap_texel(i: i32, n: i32, wrap: u32) -> i32 {
    if wrap == WRAP_CLAMP {
        return i.clamp(0, n - 1);
    }
    if wrap == WRAP_MIRROR {
        let m = i.rem_euclid(2 * n);
        return if m >= n { 2 * n - 1 - m } else { m };
    }
    i.rem_euclid(n)
}

/// The linear colour of texel `(x, y)` (wrapped) of the image whose record
/// words are `w` (see [`encode`]).
pub fn texel(data: &[Vec4], texels: &[u32], w: [u32; 4], wrap: u32, x: i32, y: i32) -> Vec3 {
    let [first, width, height, table] = w;
    let (width, height) = (i32::try_from(width).unwrap_or(1), i32::try_from(height).unwrap_or(1));
    let (x, y) = (wrap_texel(x, width, wrap), wrap_texel(y, height, wrap));
    let index = first as usize + (y * width + x).unsigned_abs() as usize;
    let t = texels[index];
    let decode = |c: u32| {
        let k = table as usize + (c >> 2) as usize;
        data[k][(c & 3) as usize]
    };
    Vec3::new(decode(t & 255), decode((t >> 8) & 255), decode((t >> 16) & 255))
}

/// The filtered colour of an image at image coordinates `(u, v)` (row 0 at
/// the top, at `v = 1`).
pub fn image_color(data: &[Vec4], texels: &[u32], w: [u32; 4], options: u32, u: f32, v: f32) -> Vec3 {
    let (wrap, filter) = ((options >> 4) & 15, (options >> 8) & 15);
    let x = u * w[1] as f32;
    let y = (1.0 - v) * w[2] as f32;
    if filter == FILTER_NEAREST {
        return texel(data, texels, w, wrap, lattice(x.floor()), lattice(y.floor()));
    }
    let (x, y) = (x - 0.5, y - 0.5);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (i, j) = (lattice(x0), lattice(y0));
    let (i1, j1) = (i.wrapping_add(1), j.wrapping_add(1));
    let top = texel(data, texels, w, wrap, i, j) * (1.0 - fx) + texel(data, texels, w, wrap, i1, j) * fx;
    let bottom = texel(data, texels, w, wrap, i, j1) * (1.0 - fx) + texel(data, texels, w, wrap, i1, j1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// Whether pattern `p` reads the surface's coordinates (`map = "uv"`)
/// rather than the object-space point.
pub fn uses_uv(p: &Pattern) -> bool {
    p.image_options & 15 == MAP_UV
}

/// Whether the pattern whose record starts at `data[offset]` (or one of
/// the patterns it blends) reads surface coordinates.
pub fn pattern_reads_uv(data: &[Vec4], offset: u32) -> bool {
    data[offset as usize + 6].w.to_bits() & OPTION_READS_UV != 0
}

/// The value of the pattern whose record starts at `data[offset]` (0 for
/// an image) and the colour it gives, at the object-space point `p` or,
/// for a pattern with the `uv` map, at the surface coordinates `uv`.
pub fn pattern_leaf(data: &[Vec4], texels: &[u32], offset: u32, p: Vec3, uv: Vec2) -> (f32, Vec3) {
    let r = &data[offset as usize..offset as usize + PATTERN_WORDS];
    let m = Mat4::from_cols(r[0], r[1], r[2], r[3]);
    let options = r[6].w.to_bits();
    let point = if options & 15 == MAP_UV { uv.extend(0.0) } else { p };
    let q = transform_point(&m, point);
    let kind = r[6].x.to_bits();
    if kind == PATTERN_IMAGE {
        let (u, v) = image_uv(options & 15, q);
        let w = [r[7].x.to_bits(), r[7].y.to_bits(), r[7].z.to_bits(), r[7].w.to_bits()];
        return (0.0, image_color(data, texels, w, options, u, v) * r[4].truncate());
    }
    let v = pattern_value(kind, q, r[4].w, r[6].y.to_bits(), r[6].z.to_bits());
    (v, r[4].truncate() * (1.0 - v) + r[5].truncate() * v)
}

/// The colour of the pattern whose record starts at `data[offset]` at the
/// object-space point `p` (surface coordinates `uv`): its own (see
/// [`pattern_leaf`]), or for a pattern with [`OPTION_TEXTURES`] the blend
/// by its value of the two patterns its word 7 names (or of its constant
/// colour where one names none), each evaluated only where its weight is
/// not 0 (a checker evaluates one). The record and the two it blends are
/// evaluated in one loop, so the WGSL twin holds the pattern code once.
pub fn pattern_color(data: &[Vec4], texels: &[u32], offset: u32, p: Vec3, uv: Vec2) -> Vec3 {
    let r = &data[offset as usize..offset as usize + PATTERN_WORDS];
    let blends = r[6].w.to_bits() & OPTION_TEXTURES != 0;
    let subs = [r[7].x.to_bits(), r[7].y.to_bits()];
    let mut color = Vec3::ZERO;
    let mut value = 0.0;
    for i in 0..3usize {
        let mut at = offset;
        let mut weight = 1.0;
        if i > 0 {
            if !blends {
                break;
            }
            weight = if i == 1 { 1.0 - value } else { value };
            at = subs[i - 1];
            if weight == 0.0 {
                continue;
            }
            if at == NO_PATTERN {
                color += weight * r[3 + i].truncate();
                continue;
            }
        }
        let (v, c) = pattern_leaf(data, texels, at, p, uv);
        if i == 0 {
            if !blends {
                return c;
            }
            value = v;
        } else {
            color += weight * c;
        }
    }
    color
}

/// The radiance of the environment (see `SceneRecord::environment`) in
/// direction `d`: the environment turned about +y by its turn, `d`'s
/// longitude across the image (0.5 towards -z, 0.75 towards +x) and its
/// latitude up it, between the four nearest texel centres (longitude
/// repeating, latitude clamped), times the intensity.
pub fn environment_radiance(data: &[Vec4], scene: &SceneRecord, d: Vec3) -> Vec3 {
    let env = scene.environment;
    let map = scene.environment_map;
    let x = map.y * d.x - map.z * d.z;
    let z = map.z * d.x + map.y * d.z;
    let u = 0.5 + arctan2(x, -z) / std::f32::consts::TAU;
    let v = 0.5 + arctan2(d.y, (x * x + z * z).sqrt()) / std::f32::consts::PI;
    let (w, h) = (env.y, env.z);
    let fx = u * w as f32 - 0.5;
    let fy = (1.0 - v) * h as f32 - 0.5;
    let (x0, y0) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - x0, fy - y0);
    let (i, j) = (lattice(x0), lattice(y0));
    let (wi, hi) = (i32::try_from(w).unwrap_or(1), i32::try_from(h).unwrap_or(1));
    let at = |i: i32, j: i32| {
        let col = i.rem_euclid(wi);
        let row = j.clamp(0, hi - 1);
        data[env.x as usize + (row * wi + col).unsigned_abs() as usize].truncate()
    };
    let top = at(i, j) * (1.0 - tx) + at(i.wrapping_add(1), j) * tx;
    let bottom = at(i, j.wrapping_add(1)) * (1.0 - tx) + at(i.wrapping_add(1), j.wrapping_add(1)) * tx;
    (top * (1.0 - ty) + bottom * ty) * map.x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pattern(kind: u32) -> Pattern {
        Pattern {
            kind,
            colors: [Vec3::new(1.0, 0.5, 0.25), Vec3::new(0.0, 0.1, 0.2)],
            texture_from_model: DMat4::IDENTITY,
            turbulence: 0.0,
            octaves: 4,
            seed: 7,
            image: 0,
            image_options: 0,
        }
    }

    fn color_at(p: &Pattern, at: Vec3) -> Vec3 {
        let data: Vec<Vec4> = [Vec4::splat(9.0)].into_iter().chain(encode(p, DMat4::IDENTITY, [0; 4], 0)).collect();
        pattern_color(&data, &[], 1, at, Vec2::ZERO)
    }

    #[test]
    fn checker_alternates_by_cell_and_keeps_a_boundary_plane_in_one_colour() {
        let p = pattern(PATTERN_CHECKER);
        let [a, b] = p.colors;
        assert_eq!(color_at(&p, Vec3::new(0.5, 0.5, 0.5)), a);
        assert_eq!(color_at(&p, Vec3::new(1.5, 0.5, 0.5)), b);
        assert_eq!(color_at(&p, Vec3::new(1.5, 1.5, 0.5)), a);
        assert_eq!(color_at(&p, Vec3::new(-0.5, 0.5, 0.5)), b);
        assert_eq!(color_at(&p, Vec3::new(-0.5, -0.5, -0.5)), b);
        // A plane at y = 0 whose points round to either side of it
        assert_eq!(color_at(&p, Vec3::new(0.5, -1e-6, 0.5)), a);
        assert_eq!(color_at(&p, Vec3::new(0.5, 1e-6, 0.5)), a);
    }

    #[test]
    fn stripes_and_gradient_follow_x_in_pattern_space() {
        let mut p = pattern(PATTERN_STRIPES);
        let [a, b] = p.colors;
        assert_eq!(color_at(&p, Vec3::new(0.25, 7.0, -3.0)), a);
        assert_eq!(color_at(&p, Vec3::new(1.25, 7.0, -3.0)), b);
        // Scaled by 2 (texture_from_object halves): the first stripe is 2 wide
        p.texture_from_model = DMat4::from_scale(glam::DVec3::splat(0.5));
        assert_eq!(color_at(&p, Vec3::new(1.5, 0.0, 0.0)), a);
        assert_eq!(color_at(&p, Vec3::new(2.5, 0.0, 0.0)), b);
        let g = pattern(PATTERN_GRADIENT);
        let mid = color_at(&g, Vec3::new(2.25, 0.0, 0.0));
        assert!((mid - (a * 0.75 + b * 0.25)).length() < 1e-6, "{mid}");
        assert!((color_at(&g, Vec3::new(-0.75, 5.0, 0.0)) - (a * 0.75 + b * 0.25)).length() < 1e-6);
    }

    #[test]
    fn noise_vanishes_at_lattice_points_and_stays_in_range() {
        for (x, y, z) in [(0, 0, 0), (3, -2, 5), (-7, 1, -1)] {
            assert_eq!(noise(Vec3::new(x as f32, y as f32, z as f32), 11), 0.0);
        }
        let mut rng = crate::testing::Rng(5);
        let (mut lo, mut hi) = (f32::MAX, f32::MIN);
        for _ in 0..20_000 {
            let q = Vec3::new(rng.range(-20.0, 20.0), rng.range(-20.0, 20.0), rng.range(-20.0, 20.0));
            let n = noise(q, 3);
            lo = lo.min(n);
            hi = hi.max(n);
        }
        // Improved noise stays within about [-1, 1] and uses most of it
        assert!(lo > -1.05 && hi < 1.05 && lo < -0.6 && hi > 0.6, "noise in [{lo}, {hi}]");
        // The seed changes it
        let q = Vec3::new(0.3, 0.6, 0.9);
        assert_ne!(noise(q, 1), noise(q, 2));
    }

    #[test]
    fn noise_is_continuous_across_cells() {
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            let at = Vec3::new(2.3, -1.7, 0.4) * (Vec3::ONE - axis) + axis * 3.0;
            let (below, above) = (noise(at - axis * 1e-4, 9), noise(at + axis * 1e-4, 9));
            assert!((below - above).abs() < 1e-3, "{axis}: {below} vs {above}");
        }
    }

    #[test]
    fn marble_and_wood_are_triangle_waves_without_turbulence() {
        let p = pattern(PATTERN_MARBLE);
        let [a, b] = p.colors;
        assert!((color_at(&p, Vec3::new(3.0, 1.0, 2.0)) - a).length() < 1e-6);
        assert!((color_at(&p, Vec3::new(3.5, 1.0, 2.0)) - b).length() < 1e-6);
        let w = pattern(PATTERN_WOOD);
        // Rings around the z axis: radius 2.5 is halfway between two rings
        assert!((color_at(&w, Vec3::new(1.5, 2.0, -4.0)) - b).length() < 1e-6);
        assert!((color_at(&w, Vec3::new(0.0, 2.0, 9.0)) - a).length() < 1e-6);
        // Turbulence moves the rings
        let mut t = w;
        t.turbulence = 0.5;
        assert!((color_at(&t, Vec3::new(0.0, 2.3, 0.7)) - color_at(&w, Vec3::new(0.0, 2.3, 0.7))).length() > 1e-3);
    }

    #[test]
    fn turbulence_sums_the_octaves() {
        let q = Vec3::new(0.37, 1.91, -2.44);
        let by_hand = noise(q, 4).abs() + noise(q * 2.0, 4).abs() / 2.0 + noise(q * 4.0, 4).abs() / 4.0;
        assert!((turbulence(q, 3, 4) - by_hand).abs() < 1e-6);
        assert_eq!(turbulence(q, 0, 4), 0.0);
    }

    #[test]
    fn the_srgb_table_decodes_by_the_standard_formula() {
        let table = srgb_table();
        let at = |c: usize| table[c / 4][c % 4];
        assert_eq!(at(0), 0.0);
        assert_eq!(at(255), 1.0);
        // The linear segment below 0.04045, and a value from the curve
        assert!((at(10) - 10.0 / 255.0 / 12.92).abs() < 1e-9);
        assert!((at(128) - 0.215_860_5).abs() < 1e-6, "{}", at(128));
        assert!((1..256).all(|c| at(c) > at(c - 1)), "not increasing");
    }

    /// A 3 x 2 image: byte values that tell the texels apart, packed as
    /// the scene's texels are, with the sRGB table at `data[0]`.
    fn image() -> (Vec<Vec4>, Vec<u32>, [u32; 4]) {
        let bytes = [[10u8, 200, 30], [60, 70, 80], [250, 5, 128], [0, 0, 0], [255, 255, 255], [128, 64, 32]];
        let texels = bytes.iter().map(|b| u32::from_le_bytes([b[0], b[1], b[2], 255])).collect();
        (srgb_table().to_vec(), texels, [0, 3, 2, 0])
    }

    fn decoded(data: &[Vec4], texels: &[u32], i: usize) -> Vec3 {
        let t = texels[i].to_le_bytes();
        let at = |c: u8| data[c as usize / 4][c as usize % 4];
        Vec3::new(at(t[0]), at(t[1]), at(t[2]))
    }

    #[test]
    fn image_lookups_hit_texels_and_blend_between_their_centres() {
        let (data, texels, w) = image();
        let nearest = FILTER_NEAREST << 8;
        // Texel (x, y) has its centre at u = (x + 0.5) / 3, v = 1 - (y + 0.5) / 2
        let centre = |x: f32, y: f32| ((x + 0.5) / 3.0, 1.0 - (y + 0.5) / 2.0);
        for (i, (x, y)) in
            [(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (0.0, 1.0), (1.0, 1.0), (2.0, 1.0)].into_iter().enumerate()
        {
            let (u, v) = centre(x, y);
            assert_eq!(image_color(&data, &texels, w, nearest, u, v), decoded(&data, &texels, i), "nearest {i}");
            let bilinear = image_color(&data, &texels, w, 0, u, v);
            assert!((bilinear - decoded(&data, &texels, i)).abs().max_element() < 1e-6, "bilinear {i}");
        }
        // Halfway between texels 0 and 1, and a quarter of the way down to row 1
        let mid = image_color(&data, &texels, w, 0, 1.0 / 3.0, 0.75);
        let expected = (decoded(&data, &texels, 0) + decoded(&data, &texels, 1)) * 0.5;
        assert!((mid - expected).abs().max_element() < 1e-6, "{mid} vs {expected}");
        let (u, _) = centre(1.0, 0.0);
        let quarter = image_color(&data, &texels, w, 0, u, 0.5);
        let expected = (decoded(&data, &texels, 1) + decoded(&data, &texels, 4)) * 0.5;
        assert!((quarter - expected).abs().max_element() < 1e-6, "{quarter} vs {expected}");
    }

    #[test]
    fn wrap_modes_at_the_borders() {
        // Repeat, clamp and mirror of texel indices around a row of 3
        let cases = [(-1, [2, 0, 0]), (3, [0, 2, 2]), (4, [1, 2, 1]), (-4, [2, 0, 2]), (7, [1, 2, 1])];
        for (i, [repeat, clamp, mirror]) in cases {
            assert_eq!(wrap_texel(i, 3, WRAP_REPEAT), repeat, "repeat {i}");
            assert_eq!(wrap_texel(i, 3, WRAP_CLAMP), clamp, "clamp {i}");
            assert_eq!(wrap_texel(i, 3, WRAP_MIRROR), mirror, "mirror {i}");
        }
        // Beyond the right edge by a third of a texel's row: texel 0 when
        // repeated, the last when clamped, the last again when mirrored
        let (data, texels, w) = image();
        let v = 0.75;
        let u = 1.0 + 0.5 / 3.0;
        for (wrap, i) in [(WRAP_REPEAT, 0), (WRAP_CLAMP, 2), (WRAP_MIRROR, 2)] {
            let c = image_color(&data, &texels, w, FILTER_NEAREST << 8 | wrap << 4, u, v);
            assert_eq!(c, decoded(&data, &texels, i), "wrap {wrap}");
        }
    }

    #[test]
    fn image_maps_at_known_points() {
        let close = |a: (f32, f32), b: (f32, f32)| (a.0 - b.0).abs() < 1e-6 && (a.1 - b.1).abs() < 1e-6;
        assert!(close(image_uv(MAP_PLANAR, Vec3::new(0.25, 0.75, 9.0)), (0.25, 0.75)));
        // Longitude: 0.5 towards +z, 0.75 towards +x, 0.25 towards -x
        assert!(close(image_uv(MAP_SPHERICAL, Vec3::new(0.0, 0.0, 2.0)), (0.5, 0.5)));
        assert!(close(image_uv(MAP_SPHERICAL, Vec3::new(3.0, 0.0, 0.0)), (0.75, 0.5)));
        assert!(close(image_uv(MAP_SPHERICAL, Vec3::new(-1.0, 0.0, 0.0)), (0.25, 0.5)));
        // Latitude: 1 at the top pole, 0.75 at 45 degrees up
        assert!((image_uv(MAP_SPHERICAL, Vec3::new(0.0, 5.0, 0.0)).1 - 1.0).abs() < 1e-6);
        assert!((image_uv(MAP_SPHERICAL, Vec3::new(0.0, 1.0, 1.0)).1 - 0.75).abs() < 1e-6);
        assert!(close(image_uv(MAP_CYLINDRICAL, Vec3::new(1.0, 0.3, 0.0)), (0.75, 0.3)));
    }
}
