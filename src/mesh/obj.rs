//! Wavefront OBJ import with its MTL materials, written for glint without a
//! crate.
//!
//! The file is read once into memory and parsed as bytes, one statement at
//! a time: a keyword and its words, separated by spaces or tabs. Lines may
//! end in `\n` or `\r\n`; a `\` at the end of a line continues the
//! statement on the next one; `#` starts a comment (at the start of a line
//! or after a blank) that runs to the end of its line. Blank lines, leading
//! whitespace and lines of any length are fine. Bytes that are not UTF-8
//! (Latin-1 names are common) are never an error: names are compared as
//! the file's bytes and kept as `String::from_utf8_lossy` text.
//!
//! ```text
//! mtllib materials.mtl more.mtl   # any number, anywhere in the file
//! v 1 2 3                         # a position
//! v 1 2 3 2                       # x y z w: divided by w (w = 0 is ignored)
//! v 1 2 3 0.5 0.2 0.1             # with an sRGB colour in [0, 1] (an alpha after it is ignored)
//! vt 0.5 1                        # u [v [w]], v = 0 when absent
//! vn 0 0 1
//! usemtl red                      # empty, or absent: the default material
//! f 1/1/1 2/2/1 3/3/1 4/4/1       # also 1//1, 1/1 and 1; negative indices count back
//! ```
//!
//! - **Numbers** are what `str::parse::<f32>` reads (`1e+2`, `+2.e1`,
//!   `-.5`, `2.`, `1E-3`, `inf`, `nan`), correctly rounded; decimals of up
//!   to 15 digits take a fast exact path.
//! - **Faces** with more than three corners are triangulated by ear
//!   clipping on their best-fit plane ([`Triangulator`]), so concave
//!   polygons do not fold over; faces with fewer than three corners are
//!   skipped with a warning. Indices must refer to positions, uvs and
//!   normals defined on earlier lines (an error names the line otherwise).
//! - **Vertices**: one mesh vertex per distinct (position, uv, normal)
//!   triple the faces use, in first-use order. Uvs and normals are kept
//!   only if every face corner has one (a warning says so otherwise); when
//!   no corner has either, the vertices are the positions themselves, in
//!   file order.
//! - **Vertex colours** are decoded from sRGB to linear (values outside
//!   [0, 1] are clamped; an alpha is ignored). When some `v`
//!   lines have colours and others not, the others are white (with a
//!   warning). A file with vertex colours gives every material without a
//!   `Kd`, and the default material, [`MeshMaterial::vertex_colors`] with a
//!   white `color`.
//! - **Materials**: `mtllib` files are read relative to the OBJ file after
//!   the whole file is parsed, so an `mtllib` may follow the faces that use
//!   its materials. A line's text names one file if such a file exists
//!   (names with spaces), otherwise each of its words does (`\` made `/`;
//!   on Unix the name's bytes are the file's name). Faces before
//!   any `usemtl`, after an empty one, or naming a material no MTL file
//!   defines (one warning lists those) share one `default` material. When
//!   two files define a name, the first definition is used.
//! - **Skipped** with one warning each: line and point elements (`l`, `p`)
//!   and free-form geometry (`vp`, `cstype`, `curv`, `curv2`, `surf` and
//!   their body statements). Other keywords (`o`, `g`, `s`, `mg`, ...) are
//!   ignored.
//!
//! MTL files share the statement syntax; their keywords are matched
//! without regard to case. `newmtl` names (spaces allowed), `Kd`/`Ks` with
//! one or three values (`Ka`/`Ke` are read and ignored; `spectral` and
//! `xyz` colours are ignored with a warning), `Ns`, `d` (also
//! `d -halo x`), `Tr`, `Ni`, `illum` and `map_Kd` (options such as
//! `-s 1 1 1 -o 0 0 0 -bm 1` before the file name, which is the rest of the
//! line and may hold spaces; `\` in it becomes `/`) map onto glint's
//! material as the table in [`super`] says. A missing or unreadable MTL
//! file is one warning; a bad value in one is one warning per file, and
//! only that value is ignored.

use std::borrow::Cow;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};

use super::polygon::Triangulator;
use super::{index_u32, warn, Mesh, MeshError, MeshMaterial, MeshTexture};
use crate::math::srgb_to_linear;
use crate::shared::Material;

/// An absent index (a corner without uv or normal, a face without `usemtl`).
const NONE: u32 = u32::MAX;

/// Loads the OBJ file at `path` and the MTL files it names (without the
/// shared checks of [`Mesh::validate`]), printing warnings on stderr.
pub fn load(path: &Path) -> Result<Mesh, MeshError> {
    load_with(path, &mut |message| warn(path, &message))
}

/// Loads the OBJ file at `path` as [`load`] does, reporting each warning
/// through `warn` as one line (without the file's name) instead of
/// printing it.
pub fn load_with(path: &Path, warn: &mut dyn FnMut(String)) -> Result<Mesh, MeshError> {
    let bytes =
        std::fs::read(path).map_err(|e| MeshError::new(path, format!("cannot read OBJ file: {e}")).caused_by(e))?;
    let obj = parse(&bytes).map_err(|message| MeshError::new(path, message))?;
    drop(bytes);
    let library = read_libraries(path.parent().unwrap_or(Path::new("")), &obj.libraries, warn);
    assemble(obj, library, warn).map_err(|message| MeshError::new(path, message))
}

/// What an OBJ file holds, its indices resolved, before its materials are
/// read.
#[derive(Debug, Default)]
struct Obj {
    positions: Vec<Vec3>,
    /// Empty, or one linear colour per position (white for `v` lines
    /// without one).
    colors: Vec<Vec3>,
    /// How many `v` lines give a colour.
    colored: usize,
    uvs: Vec<Vec2>,
    normals: Vec<Vec3>,
    /// The faces' corners, face after face: each corner's 0-based position,
    /// uv and normal index (`NONE` where it has none).
    corner_positions: Vec<u32>,
    corner_uvs: Vec<u32>,
    corner_normals: Vec<u32>,
    /// The faces, in file order.
    faces: Vec<Face>,
    /// The names `usemtl` gives, by material slot (the file's bytes).
    material_names: Vec<Vec<u8>>,
    /// The text of each `mtllib` statement.
    libraries: Vec<Vec<u8>>,
    /// `l` and `p` statements skipped.
    lines_and_points: usize,
    /// Free-form geometry statements skipped.
    free_form: usize,
    /// Faces with fewer than three corners.
    short_faces: usize,
}

/// One face: how many corners it has (the next ones in [`Obj`]'s corner
/// arrays) and its material slot (`NONE` for the default material).
#[derive(Debug, Clone, Copy)]
struct Face {
    corners: u32,
    material: u32,
}

/// Parses an OBJ file's bytes; an error is one line naming the file's line.
fn parse(bytes: &[u8]) -> Result<Obj, String> {
    let mut obj = Obj::default();
    let mut slots: HashMap<Vec<u8>, u32> = HashMap::new();
    let mut material = NONE;
    let mut c = Cursor::new(bytes);
    while !c.at_end() {
        if let Some(keyword) = c.word() {
            match keyword {
                b"v" => {
                    let (position, color) = vertex(&mut c)?;
                    // Indices are u32, NONE excluded
                    if obj.positions.len() >= NONE as usize {
                        return Err(format!("line {}: more than {} vertices", c.line, NONE - 1));
                    }
                    obj.positions.push(position);
                    // Colours start white for the positions before the first coloured one
                    if let Some(color) = color {
                        obj.colors.resize(obj.positions.len() - 1, Vec3::ONE);
                        obj.colors.push(color);
                        obj.colored += 1;
                    } else if !obj.colors.is_empty() {
                        obj.colors.push(Vec3::ONE);
                    }
                }
                b"vt" => {
                    let mut uvw = [0.0f32; 3];
                    let n = numbers(&mut c, &mut uvw, "texture coordinate")?;
                    if n == 0 {
                        return Err(format!("line {}: a texture coordinate needs 1 to 3 numbers (u [v [w]])", c.line));
                    }
                    obj.uvs.push(Vec2::new(uvw[0], uvw[1]));
                }
                b"vn" => {
                    let mut xyz = [0.0f32; 3];
                    if numbers(&mut c, &mut xyz, "normal")? != 3 {
                        return Err(format!("line {}: a normal needs 3 numbers", c.line));
                    }
                    obj.normals.push(Vec3::from(xyz));
                }
                b"f" | b"fo" => face(&mut c, &mut obj, material)?,
                b"usemtl" => {
                    let name = c.rest();
                    material = if name.is_empty() {
                        NONE
                    } else if let Some(&slot) = slots.get(name.as_ref()) {
                        slot
                    } else {
                        let slot = index_u32(obj.material_names.len(), "materials")?;
                        obj.material_names.push(name.to_vec());
                        slots.insert(name.into_owned(), slot);
                        slot
                    };
                }
                b"mtllib" => obj.libraries.push(c.rest().into_owned()),
                b"l" | b"p" => obj.lines_and_points += 1,
                b"vp" | b"cstype" | b"deg" | b"bmat" | b"step" | b"curv" | b"curv2" | b"surf" | b"parm" | b"trim"
                | b"hole" | b"scrv" | b"sp" | b"end" | b"con" => obj.free_form += 1,
                _ => {}
            }
        }
        c.next_statement();
    }
    Ok(obj)
}

/// Reads a `v` statement's numbers: the position, and the linear colour
/// when it has one.
fn vertex(c: &mut Cursor) -> Result<(Vec3, Option<Vec3>), String> {
    let mut values = [0.0f32; 7];
    let n = numbers(c, &mut values, "vertex")?;
    let xyz = Vec3::new(values[0], values[1], values[2]);
    let linear = |x: f32| srgb_to_linear(f64::from(x));
    match n {
        3 => Ok((xyz, None)),
        // Homogeneous coordinates; w = 0 (a point at infinity) has no position to divide into
        4 if values[3] != 0.0 => Ok((xyz / values[3], None)),
        4 => Ok((xyz, None)),
        6 | 7 => Ok((xyz, Some(Vec3::new(linear(values[3]), linear(values[4]), linear(values[5]))))),
        _ => Err(format!(
            "line {}: a vertex needs 3, 4, 6 or 7 numbers (x y z [w], or x y z r g b [a]), not {n}",
            c.line
        )),
    }
}

/// Reads the rest of the statement as numbers into `out`, returning how
/// many there are; more than `out` holds, or a word that is not a number,
/// is an error about a `what`.
fn numbers(c: &mut Cursor, out: &mut [f32], what: &str) -> Result<usize, String> {
    let mut n = 0;
    while let Some(word) = c.word() {
        let Some(slot) = out.get_mut(n) else {
            return Err(format!("line {}: a {what} has more than {} numbers", c.line, out.len()));
        };
        *slot = number(word).ok_or_else(|| {
            let what = match what {
                "vertex" if n < 3 => "vertex position",
                "vertex" => "vertex w or colour",
                _ => what,
            };
            format!("line {}: {what} '{}' is not a number", c.line, lossy(word))
        })?;
        n += 1;
    }
    Ok(n)
}

/// Reads an `f` statement's corners into `obj`.
fn face(c: &mut Cursor, obj: &mut Obj, material: u32) -> Result<(), String> {
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    let defined = [obj.positions.len(), obj.uvs.len(), obj.normals.len()];
    let start = obj.corner_positions.len();
    while let Some(word) = c.word() {
        // A corner is up to three indices separated by '/', each possibly empty but the first
        let mut corner = [NONE; 3];
        for (slot, part) in word.split(|&b| b == b'/').enumerate() {
            if slot > 2 {
                return Err(format!("line {}: face corner '{}' has more than 3 indices", c.line, lossy(word)));
            }
            if part.is_empty() {
                if slot == 0 {
                    return Err(format!("line {}: face corner '{}' has no vertex index", c.line, lossy(word)));
                }
                continue;
            }
            let index = parse_index(part)
                .ok_or_else(|| format!("line {}: face index '{}' is not a whole number", c.line, lossy(part)))?;
            corner[slot] = resolve(index, defined[slot]).ok_or_else(|| {
                format!(
                    "line {}: face refers to {} {index}, but {} are defined before it \
                     (indices start at 1; negative ones count back)",
                    c.line, KINDS[slot], defined[slot]
                )
            })?;
        }
        obj.corner_positions.push(corner[0]);
        obj.corner_uvs.push(corner[1]);
        obj.corner_normals.push(corner[2]);
    }
    let count = obj.corner_positions.len() - start;
    if count < 3 {
        obj.corner_positions.truncate(start);
        obj.corner_uvs.truncate(start);
        obj.corner_normals.truncate(start);
        obj.short_faces += 1;
        return Ok(());
    }
    let corners = u32::try_from(count).map_err(|_| format!("line {}: a face has more than 2^32 corners", c.line))?;
    obj.faces.push(Face { corners, material });
    Ok(())
}

/// The 0-based index a face's 1-based or negative (counting back) `index`
/// names among `defined` items, if it names one.
fn resolve(index: i64, defined: usize) -> Option<u32> {
    let defined = i64::try_from(defined).ok()?;
    let resolved = if (1..=defined).contains(&index) {
        index - 1
    } else if (-defined..0).contains(&index) {
        defined + index
    } else {
        return None;
    };
    u32::try_from(resolved).ok()
}

/// Parses an optionally signed decimal integer; one too large to hold
/// saturates (and is then out of range for any file).
fn parse_index(bytes: &[u8]) -> Option<i64> {
    let (negative, digits) = match bytes {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, bytes),
    };
    if digits.is_empty() {
        return None;
    }
    let mut value = 0i64;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        value = value.saturating_mul(10).saturating_add(i64::from(d - b'0'));
    }
    Some(if negative { -value } else { value })
}

/// Parses a number as `str::parse::<f32>` does (an optional sign, digits
/// with an optional point, an optional exponent; or `inf`, `infinity`,
/// `nan` in any case), correctly rounded.
fn number(word: &[u8]) -> Option<f32> {
    fast_number(word).or_else(|| std::str::from_utf8(word).ok()?.parse().ok())
}

/// The exact fast path of [`number`] (Clinger's): a decimal whose digits
/// form an integer m <= 2^53 and whose exponent e has |e| <= 22 is m * 10^e
/// or m / 10^e, both exact f64 operands, so one correctly rounded f64
/// operation. Rounding that f64 to f32 again is exact unless it lies on an
/// f32 midpoint (the decimal may then be on either side of it), and f32's
/// subnormals are left alone too: both, and everything else, return `None`
/// for the slow path.
fn fast_number(word: &[u8]) -> Option<f32> {
    const POW10: [f64; 23] = [
        1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19,
        1e20, 1e21, 1e22,
    ];
    const MAX_MANTISSA: u64 = 1 << 53;
    let (negative, rest) = match word {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, word),
    };

    // Gather the digits into one integer, the point into the exponent
    let mut mantissa = 0u64;
    let mut exponent = 0i64;
    let mut digits = 0;
    let mut at = 0;
    let mut point = false;
    while let Some(&b) = rest.get(at) {
        if b.is_ascii_digit() {
            mantissa = mantissa * 10 + u64::from(b - b'0');
            if mantissa > MAX_MANTISSA {
                return None;
            }
            digits += 1;
            exponent -= i64::from(point);
        } else if b == b'.' && !point {
            point = true;
        } else {
            break;
        }
        at += 1;
    }
    if digits == 0 {
        return None;
    }

    // The exponent: 'e' or 'E', a sign, at least one digit
    if let Some(b'e' | b'E') = rest.get(at) {
        at += 1;
        let negative_exponent = match rest.get(at) {
            Some(b'-') => {
                at += 1;
                true
            }
            Some(b'+') => {
                at += 1;
                false
            }
            _ => false,
        };
        let start = at;
        let mut e = 0i64;
        while let Some(&b) = rest.get(at).filter(|b| b.is_ascii_digit()) {
            e = (e * 10 + i64::from(b - b'0')).min(10_000);
            at += 1;
        }
        if at == start {
            return None;
        }
        exponent += if negative_exponent { -e } else { e };
    }
    if at != rest.len() {
        return None;
    }

    #[expect(clippy::cast_possible_truncation, reason = "exponent is checked to lie in [-22, 22]")]
    let value = match exponent {
        _ if mantissa == 0 => 0.0,
        0..=22 => mantissa as f64 * POW10[exponent as usize],
        -22..0 => mantissa as f64 / POW10[(-exponent) as usize],
        _ => return None,
    };
    // An f32 midpoint has its low 29 mantissa bits 1 followed by 28 zeros
    if value != 0.0 && (value < f64::from(f32::MIN_POSITIVE) || value.to_bits() & 0x1fff_ffff == 0x1000_0000) {
        return None;
    }
    #[expect(clippy::cast_possible_truncation, reason = "the rounding to f32 is the point; see above")]
    let value = value as f32;
    Some(if negative { -value } else { value })
}

/// A text as the lossily decoded file's bytes.
fn lossy(bytes: &[u8]) -> Cow<'_, str> {
    String::from_utf8_lossy(bytes)
}

/// Whether `b` separates words.
fn is_blank(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

/// A position in an OBJ or MTL file's bytes, read one statement (a line
/// and the lines its `\` endings continue it on) at a time.
#[derive(Debug, Clone, Copy)]
struct Cursor<'a> {
    bytes: &'a [u8],
    at: usize,
    /// The 1-based number of the line `at` is on.
    line: usize,
}

impl<'a> Cursor<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Cursor { bytes, at: 0, line: 1 }
    }

    fn at_end(&self) -> bool {
        self.at >= self.bytes.len()
    }

    /// The length of the line continuation at `at`: a backslash ending its
    /// line (`\` then `\n` or `\r\n`), or 0 for none.
    fn continuation(&self, at: usize) -> usize {
        match self.bytes.get(at..).unwrap_or(&[]) {
            [b'\\', b'\n', ..] => 2,
            [b'\\', b'\r', b'\n', ..] => 3,
            _ => 0,
        }
    }

    /// Skips blanks and line continuations, returning the next byte of the
    /// statement, or `None` where the statement ends (at a newline, a
    /// comment or the end of the file, which are left to
    /// [`Cursor::next_statement`]).
    fn blank(&mut self) -> Option<u8> {
        loop {
            let b = *self.bytes.get(self.at)?;
            match b {
                b'\n' | b'#' => return None,
                b'\\' => {
                    let n = self.continuation(self.at);
                    if n == 0 {
                        return Some(b);
                    }
                    self.at += n;
                    self.line += 1;
                }
                _ if is_blank(b) => self.at += 1,
                _ => return Some(b),
            }
        }
    }

    /// The statement's next word, or `None` at its end.
    fn word(&mut self) -> Option<&'a [u8]> {
        self.blank()?;
        let start = self.at;
        while let Some(&b) = self.bytes.get(self.at) {
            if is_blank(b) || b == b'\n' || (b == b'\\' && self.continuation(self.at) > 0) {
                break;
            }
            self.at += 1;
        }
        Some(&self.bytes[start..self.at])
    }

    /// The rest of the statement, from its next word to the end of its last
    /// (the blanks between them kept; a continuation between them becomes a
    /// single space). Borrowed unless the statement spans lines.
    fn rest(&mut self) -> Cow<'a, [u8]> {
        if self.blank().is_none() {
            return Cow::Borrowed(&[]);
        }
        let first = *self;
        let (mut end, mut end_line) = (self.at, self.line);
        while self.word().is_some() {
            (end, end_line) = (self.at, self.line);
        }
        if end_line == first.line {
            return Cow::Borrowed(&self.bytes[first.at..end]);
        }
        let mut words = first;
        let mut joined = Vec::new();
        while words.at < end {
            let Some(word) = words.word() else { break };
            if !joined.is_empty() {
                joined.push(b' ');
            }
            joined.extend_from_slice(word);
        }
        Cow::Owned(joined)
    }

    /// Moves past what is left of the statement and its comment, to the
    /// start of the next line.
    fn next_statement(&mut self) {
        while self.word().is_some() {}
        if self.bytes.get(self.at) == Some(&b'#') {
            let comment = &self.bytes[self.at..];
            self.at += comment.iter().position(|&b| b == b'\n').unwrap_or(comment.len());
        }
        if self.at < self.bytes.len() {
            self.at += 1;
            self.line += 1;
        }
    }
}

/// A material read from an MTL file.
#[derive(Debug, Clone)]
struct MtlMaterial {
    /// Its name as the file's bytes, which is what `usemtl` matches.
    name: Vec<u8>,
    material: MeshMaterial,
    /// Whether it has a `Kd` (a material without shows vertex colours).
    has_kd: bool,
}

/// The values one `newmtl` block gives, before they are mapped onto
/// glint's material.
#[derive(Debug, Default)]
struct MtlBlock {
    name: Vec<u8>,
    kd: Option<Vec3>,
    ks: Option<Vec3>,
    ns: Option<f32>,
    d: Option<f32>,
    tr: Option<f32>,
    ni: Option<f32>,
    illum: Option<f32>,
    map_kd: Option<String>,
}

impl MtlBlock {
    /// Maps the block onto glint's Phong material (see the module docs of
    /// [`super`]).
    fn finish(self) -> MtlMaterial {
        let mut material = Material::default();
        if let Some(kd) = self.kd {
            material.color = kd;
        }
        let ks = self.ks.map(|ks| ks.max_element());
        if let Some(ks) = ks {
            material.specular = ks;
        }
        if let Some(ns) = self.ns {
            material.shininess = ns;
        }
        // `d` is opacity and `Tr` its complement; `d` wins where both are given
        if let Some(d) = self.d {
            material.transparency = 1.0 - d;
        } else if let Some(tr) = self.tr {
            material.transparency = tr;
        }
        if let Some(ni) = self.ni {
            material.ior = ni;
        }
        // Illumination models 3, 5 and 7 are the ray-traced reflective ones
        if matches!(self.illum, Some(3.0 | 5.0 | 7.0)) {
            material.reflection = ks.unwrap_or(0.0);
        }
        MtlMaterial {
            material: MeshMaterial {
                name: lossy(&self.name).into_owned(),
                material,
                texture: self.map_kd.as_deref().map(MeshTexture::file),
                vertex_colors: false,
            },
            name: self.name,
            has_kd: self.kd.is_some(),
        }
    }
}

/// Parses an MTL file's bytes into its materials, recording in `problems`
/// each value it ignores (`line N: ...`).
fn parse_mtl(bytes: &[u8], problems: &mut Vec<String>) -> Vec<MtlMaterial> {
    let mut materials = Vec::new();
    let mut block: Option<MtlBlock> = None;
    let mut c = Cursor::new(bytes);
    while !c.at_end() {
        if let Some(keyword) = c.word() {
            let line = c.line;
            let is = |name: &str| keyword.eq_ignore_ascii_case(name.as_bytes());
            if is("newmtl") {
                materials.extend(block.take().map(MtlBlock::finish));
                block = Some(MtlBlock { name: c.rest().into_owned(), ..MtlBlock::default() });
            } else if let Some(b) = block.as_mut() {
                let name = lossy(keyword);
                let mut problem = |p: String| problems.push(format!("line {line}: {name} {p}"));
                if is("Kd") || is("Ks") || is("Ka") || is("Ke") {
                    let color = mtl_color(&mut c).map_err(&mut problem).ok().flatten();
                    if is("Kd") {
                        b.kd = color.or(b.kd);
                    } else if is("Ks") {
                        b.ks = color.or(b.ks);
                    }
                } else if is("Ns") || is("d") || is("Tr") || is("Ni") || is("illum") {
                    // `d -halo x`: the halo form's factor is still the opacity
                    let mut word = c.word();
                    if is("d") && word.is_some_and(|w| w.eq_ignore_ascii_case(b"-halo")) {
                        word = c.word();
                    }
                    let value = match word.map(|w| (w, number(w))) {
                        Some((_, Some(value))) => Some(value),
                        Some((w, None)) => {
                            problem(format!("value '{}' is not a number", lossy(w)));
                            None
                        }
                        None => {
                            problem("needs a number".to_string());
                            None
                        }
                    };
                    let field = match () {
                        _ if is("Ns") => &mut b.ns,
                        _ if is("d") => &mut b.d,
                        _ if is("Tr") => &mut b.tr,
                        _ if is("Ni") => &mut b.ni,
                        _ => &mut b.illum,
                    };
                    *field = value.or(*field);
                } else if is("map_Kd") {
                    match texture_file(&mut c) {
                        Some(file) => b.map_kd = Some(file),
                        None => problem("names no file".to_string()),
                    }
                }
            }
        }
        c.next_statement();
    }
    materials.extend(block.map(MtlBlock::finish));
    materials
}

/// Reads a colour statement's values: one (grey) or three numbers; `None`
/// for the `spectral` and `xyz` forms, which glint does not read.
fn mtl_color(c: &mut Cursor) -> Result<Option<Vec3>, String> {
    let mut values = [0.0f32; 3];
    let mut n = 0;
    while let Some(word) = c.word() {
        if n == 0 && (word.eq_ignore_ascii_case(b"spectral") || word.eq_ignore_ascii_case(b"xyz")) {
            return Err(format!("{} colours are not supported; ignored", lossy(word)));
        }
        let value = number(word).ok_or_else(|| format!("value '{}' is not a number", lossy(word)))?;
        *values.get_mut(n).ok_or("needs 1 or 3 numbers, not more")? = value;
        n += 1;
    }
    match n {
        1 => Ok(Some(Vec3::splat(values[0]))),
        3 => Ok(Some(Vec3::from(values))),
        _ => Err(format!("needs 1 or 3 numbers, not {n}")),
    }
}

/// Reads a texture statement (`map_Kd [options] file name`): the file
/// name, the rest of the statement after the options, with `\` made `/`.
fn texture_file(c: &mut Cursor) -> Option<String> {
    loop {
        let before = *c;
        let word = c.word()?;
        // Each option's count of values; `-o`, `-s` and `-t` take 1 to 3 numbers
        let values = match word.to_ascii_lowercase().as_slice() {
            b"-o" | b"-s" | b"-t" => 3,
            b"-mm" => 2,
            b"-blendu" | b"-blendv" | b"-bm" | b"-boost" | b"-cc" | b"-clamp" | b"-imfchan" | b"-texres" | b"-type" => {
                1
            }
            _ => {
                // Not an option: the file name starts here
                *c = before;
                let name = c.rest();
                return (!name.is_empty()).then(|| lossy(&name).replace('\\', "/"));
            }
        };
        for k in 0..values {
            let before = *c;
            let value = c.word()?;
            // Only the first value of -o, -s and -t is required
            if values == 3 && k > 0 && number(value).is_none() {
                *c = before;
                break;
            }
        }
    }
}

/// The path a file name in an OBJ or MTL file's bytes names, relative to
/// `directory`, with `\` made `/`. On Unix the bytes are the name, so a
/// Latin-1 name finds its file.
fn path_in(directory: &Path, name: &[u8]) -> PathBuf {
    let name: Vec<u8> = name.iter().map(|&b| if b == b'\\' { b'/' } else { b }).collect();
    #[cfg(unix)]
    let name: PathBuf = {
        use std::os::unix::ffi::OsStrExt;
        std::ffi::OsStr::from_bytes(&name).into()
    };
    #[cfg(not(unix))]
    let name = PathBuf::from(String::from_utf8_lossy(&name).into_owned());
    directory.join(name)
}

/// The materials of an OBJ file's MTL files.
#[derive(Debug, Default)]
struct Library {
    materials: Vec<MtlMaterial>,
    /// Whether some file could not be read (and so might have defined the
    /// names no other file does).
    unread: bool,
}

/// Reads the MTL files the `mtllib` statements name (each file once, in
/// order), warning about each that cannot be read or has values that are
/// ignored.
fn read_libraries(directory: &Path, statements: &[Vec<u8>], warn: &mut dyn FnMut(String)) -> Library {
    let mut files: Vec<PathBuf> = Vec::new();
    for statement in statements {
        // The whole text if it names a file (a name with spaces), else each word
        let whole = path_in(directory, statement);
        if whole.is_file() || !statement.iter().any(|&b| is_blank(b)) {
            files.push(whole);
        } else {
            files.extend(statement.split(|&b| is_blank(b)).filter(|w| !w.is_empty()).map(|w| path_in(directory, w)));
        }
    }
    let mut library = Library::default();
    for (k, file) in files.iter().enumerate() {
        if files[..k].contains(file) {
            continue;
        }
        let bytes = match std::fs::read(file) {
            Ok(bytes) => bytes,
            Err(e) => {
                warn(format!(
                    "MTL file {}: cannot read it ({e}); its materials get the default material",
                    file.display()
                ));
                library.unread = true;
                continue;
            }
        };
        let mut problems = Vec::new();
        library.materials.extend(parse_mtl(&bytes, &mut problems));
        if let Some(first) = problems.first() {
            let more = match problems.len() - 1 {
                0 => String::new(),
                n => format!(" (and {n} more)"),
            };
            warn(format!("MTL file {}: {first}{more}; ignoring those values", file.display()));
        }
    }
    library
}

/// FxHash's multiply and rotate (rustc's hasher, which rustc-hash 2 ends
/// with a rotation so that the table's low bits see the high ones): vertex
/// keys are small integers no one chooses to collide, and SipHash would
/// cost several times as much per corner on files with split normals.
#[derive(Debug, Default)]
struct IndexHasher(u64);

impl IndexHasher {
    fn add(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(5) ^ n).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

impl Hasher for IndexHasher {
    fn finish(&self) -> u64 {
        self.0.rotate_left(26)
    }

    fn write(&mut self, bytes: &[u8]) {
        bytes.iter().for_each(|&b| self.add(u64::from(b)));
    }

    fn write_u32(&mut self, n: u32) {
        self.add(u64::from(n));
    }
}

/// Builds the mesh from the parsed file and its MTL materials.
fn assemble(obj: Obj, library: Library, warn: &mut dyn FnMut(String)) -> Result<Mesh, String> {
    let Obj {
        positions, colors, colored, uvs, normals, mut corner_positions, corner_uvs, corner_normals, faces, ..
    } = obj;

    // Warn once about each kind of statement skipped
    if obj.lines_and_points > 0 {
        warn(format!("skipped {} line and point elements (l, p): glint imports faces only", obj.lines_and_points));
    }
    if obj.free_form > 0 {
        warn(format!("skipped {} free-form curve and surface statements: glint imports faces only", obj.free_form));
    }
    if obj.short_faces > 0 {
        warn(format!("skipped {} faces with fewer than 3 corners", obj.short_faces));
    }
    if colored > 0 && colored < positions.len() {
        warn(format!("{} of {} vertices have no colour: they are white", positions.len() - colored, positions.len()));
    }

    // Keep uvs and normals only where every corner has one
    let corners = corner_positions.len();
    let without_uv = corner_uvs.iter().filter(|&&t| t == NONE).count();
    let without_normal = corner_normals.iter().filter(|&&n| n == NONE).count();
    let has_uvs = corners > 0 && without_uv == 0;
    let has_normals = corners > 0 && without_normal == 0;
    if !has_uvs && without_uv < corners {
        warn(format!("{without_uv} of {corners} face corners have no texture coordinate: dropping all of them"));
    }
    if !has_normals && without_normal < corners {
        warn(format!("{without_normal} of {corners} face corners have no normal: dropping all normals (flat shading)"));
    }

    // Resolve the material slots by name, the first definition of a name winning
    let has_colors = !colors.is_empty();
    let mut by_name: HashMap<&[u8], u32> = HashMap::new();
    for (i, m) in library.materials.iter().enumerate() {
        by_name.entry(m.name.as_slice()).or_insert(index_u32(i, "materials")?);
    }
    let mut slot_material: Vec<u32> =
        obj.material_names.iter().map(|n| by_name.get(n.as_slice()).map_or(NONE, |&m| m)).collect();
    let unknown: Vec<String> = obj
        .material_names
        .iter()
        .zip(&slot_material)
        .filter(|&(_, &m)| m == NONE)
        .map(|(name, _)| format!("'{}'", lossy(name)))
        .collect();
    // (A file that could not be read has had its warning: it may hold them)
    if !unknown.is_empty() && !library.unread {
        let listed = unknown.iter().take(10).cloned().collect::<Vec<_>>().join(", ");
        let more = if unknown.len() > 10 { format!(" and {} more", unknown.len() - 10) } else { String::new() };
        warn(format!("no MTL file defines the materials {listed}{more}: their faces get the default material"));
    }
    drop(by_name);
    // Materials without a colour of their own show the vertex colours
    let mut materials: Vec<MeshMaterial> = library
        .materials
        .into_iter()
        .map(|m| {
            let mut material = m.material;
            if has_colors && !m.has_kd {
                material.vertex_colors = true;
                material.material.color = Vec3::ONE;
            }
            material
        })
        .collect();
    // Faces without a (known) material share one default material
    let any_material = !materials.is_empty() || has_colors;
    let needs_default = faces.iter().any(|f| f.material == NONE || slot_material[f.material as usize] == NONE);
    let mut default = NONE;
    if any_material && needs_default {
        let mut material = Material::default();
        if has_colors {
            material.color = Vec3::ONE;
        }
        default = index_u32(materials.len(), "materials")?;
        materials.push(MeshMaterial {
            name: "default".to_string(),
            material,
            texture: None,
            vertex_colors: has_colors,
        });
        slot_material.iter_mut().filter(|m| **m == NONE).for_each(|m| *m = default);
    }

    // Weld the corners into vertices: the positions themselves, or one per distinct triple
    let mut mesh = Mesh::default();
    if !has_uvs && !has_normals {
        mesh.positions = positions;
        mesh.colors = colors;
    } else {
        // A position's first vertex is found directly; the others (split
        // normals, uv seams) through a table
        let mut first = vec![NONE; positions.len()];
        let mut keys: Vec<(u32, u32)> = Vec::with_capacity(positions.len());
        let mut others: HashMap<(u32, u32, u32), u32, BuildHasherDefault<IndexHasher>> = HashMap::default();
        mesh.positions.reserve(positions.len());
        for k in 0..corners {
            let p = corner_positions[k];
            let key = (if has_uvs { corner_uvs[k] } else { 0 }, if has_normals { corner_normals[k] } else { 0 });
            let f = first[p as usize];
            let existing = match f {
                NONE => None,
                _ if keys[f as usize] == key => Some(f),
                _ => others.get(&(p, key.0, key.1)).copied(),
            };
            corner_positions[k] = match existing {
                Some(v) => v,
                None => {
                    let v = index_u32(mesh.positions.len(), "vertices")?;
                    if f == NONE {
                        first[p as usize] = v;
                    } else {
                        others.insert((p, key.0, key.1), v);
                    }
                    keys.push(key);
                    mesh.positions.push(positions[p as usize]);
                    if has_uvs {
                        mesh.uvs.push(uvs[key.0 as usize]);
                    }
                    if has_normals {
                        mesh.normals.push(normals[key.1 as usize]);
                    }
                    if has_colors {
                        mesh.colors.push(colors[p as usize]);
                    }
                    v
                }
            };
        }
    }

    // Triangulate the faces, one triangulator for the file
    let mut triangulator = Triangulator::new();
    mesh.triangles.reserve(corners.saturating_sub(2 * faces.len()));
    let mut start = 0;
    for face in &faces {
        let polygon = &corner_positions[start..start + face.corners as usize];
        start += polygon.len();
        triangulator.triangulate(&mesh.positions, polygon, &mut mesh.triangles);
        if any_material {
            let material = if face.material == NONE { default } else { slot_material[face.material as usize] };
            mesh.triangle_materials.resize(mesh.triangles.len(), material);
        }
    }
    mesh.materials = if any_material { materials } else { Vec::new() };
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Rng;

    /// Whether `number` reads `text` as `str::parse::<f32>` does, to the bit.
    fn agrees(text: &str) -> bool {
        let ours = number(text.as_bytes()).map(f32::to_bits);
        let std = text.parse::<f32>().ok().map(f32::to_bits);
        ours == std
    }

    #[test]
    fn numbers_read_as_str_parse_does() {
        let cases = [
            "1e+2",
            "+2.e1",
            "-.5",
            "2.",
            "1E-3",
            "0",
            "-0",
            "+0.0",
            "007",
            "0.1",
            "3.14159",
            "-1.5e-1",
            "1e22",
            "1e23",
            "1e-22",
            "1e-23",
            "9007199254740992",
            "9007199254740993",
            "123456789012345678901234567890",
            "1e39",
            "1e-46",
            "1e-40",
            "3.4028235e38",
            "3.4028236e38",
            "1.17549435e-38",
            "inf",
            "-Infinity",
            "NaN",
            "nan",
            ".",
            "-",
            "+",
            "",
            "e5",
            ".e5",
            "1e",
            "1e+",
            "1e-",
            "1.2.3",
            "--1",
            "+-1",
            "0x10",
            "1,5",
            "1_000",
            "1 ",
            " 1",
            "1f",
            "1d0",
            "16777217",
            "16777219",
            "0.000000000000000000000000000000000000000000001",
        ];
        for text in cases {
            assert!(agrees(text), "{text:?}: {:?} vs {:?}", number(text.as_bytes()), text.parse::<f32>());
        }
        assert_eq!(number(b"+2.e1"), Some(20.0));
        assert_eq!(number(b"-.5"), Some(-0.5));
        // On an f32 midpoint the fast path steps aside; parse rounds to even
        assert_eq!(fast_number(b"16777217"), None);
        assert_eq!(number(b"16777217"), Some(16_777_216.0));
    }

    #[test]
    fn random_numbers_round_as_str_parse_does() {
        let mut rng = Rng(17);
        for _ in 0..200_000 {
            // An f32 written shortest, in scientific form and with few digits
            rng.unit();
            let x = f32::from_bits(rng.0);
            for text in [format!("{x}"), format!("{x:e}"), format!("{x:.3}"), format!("{:.9e}", f64::from(x))] {
                assert!(agrees(&text), "{text:?}");
            }
            // A decimal of 1 to 20 digits, a point anywhere, an exponent
            let digits: String =
                (0..1 + rng.below(20)).map(|_| char::from(b'0' + u8::try_from(rng.below(10)).unwrap())).collect();
            let point = rng.below(digits.len() + 1);
            let exponent = i32::try_from(rng.below(61)).unwrap() - 30;
            let text = format!("{}.{}e{exponent}", &digits[..point], &digits[point..]);
            assert!(agrees(&text), "{text:?}");
        }
    }

    #[test]
    fn cursor_reads_words_across_continuations_and_comments() {
        let text = b"v 1 \\\r\n  2\t3 # comment \\\nf 1\\\n2 3\n\n  usemtl  a  b \\\n c # d\nend";
        let mut c = Cursor::new(text);
        let mut statements = Vec::new();
        while !c.at_end() {
            let line = c.line;
            let mut words = Vec::new();
            while let Some(word) = c.word() {
                words.push(String::from_utf8_lossy(word).into_owned());
                if word == b"usemtl" {
                    words.push(String::from_utf8_lossy(&c.rest()).into_owned());
                }
            }
            statements.push((line, words.join("|")));
            c.next_statement();
        }
        let expected = [(1, "v|1|2|3"), (3, "f|1|2|3"), (5, ""), (6, "usemtl|a b c"), (8, "end")];
        assert_eq!(statements, expected.map(|(line, words)| (line, words.to_string())));
    }

    #[test]
    fn rest_keeps_the_blanks_inside() {
        let mut c = Cursor::new(b"  a  b\tc  # comment\n");
        assert_eq!(c.rest().as_ref(), b"a  b\tc");
        assert!(matches!(Cursor::new(b"a b\n").rest(), Cow::Borrowed(_)));
    }

    #[test]
    fn face_indices_resolve_forward_and_back() {
        assert_eq!(resolve(1, 3), Some(0));
        assert_eq!(resolve(3, 3), Some(2));
        assert_eq!(resolve(-1, 3), Some(2));
        assert_eq!(resolve(-3, 3), Some(0));
        for index in [0, 4, -4, i64::MAX, i64::MIN] {
            assert_eq!(resolve(index, 3), None, "{index}");
        }
        assert_eq!(parse_index(b"+12"), Some(12));
        assert_eq!(parse_index(b"-7"), Some(-7));
        assert_eq!(parse_index(b"99999999999999999999999"), Some(i64::MAX), "saturates");
        for text in [&b""[..], b"-", b"1.0", b"1e2", b"x"] {
            assert_eq!(parse_index(text), None);
        }
    }

    #[test]
    fn texture_options_come_before_the_file_name() {
        let file = |text: &[u8]| texture_file(&mut Cursor::new(text));
        assert_eq!(file(b"-s 1 1 1 -o 0 0 0 -bm 1 file name.png").as_deref(), Some("file name.png"));
        assert_eq!(file(b"-o 0.5 tex.png").as_deref(), Some("tex.png"), "-o with one value");
        assert_eq!(file(b"-clamp on -mm 0 1 C:\\maps\\a b.png").as_deref(), Some("C:/maps/a b.png"));
        assert_eq!(file(b"plain.png # comment").as_deref(), Some("plain.png"));
        assert_eq!(file(b"-bm").as_deref(), None);
        assert_eq!(file(b"").as_deref(), None);
    }

    #[test]
    fn errors_count_physical_lines() {
        let error = parse(b"v 0 0 0\n# c\nv 1 \\\n 0 0\n\nv 0 1 zero\n").unwrap_err();
        assert!(error.starts_with("line 6: vertex position 'zero' is not a number"), "{error}");
        let error = parse(b"v 0 0 0\nf 1 1 \\\n  2\n").unwrap_err();
        assert!(error.starts_with("line 3: face refers to vertex 2, but 1 are defined"), "{error}");
    }
}
