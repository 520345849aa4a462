//! PLY (Stanford polygon file) import, written for glint without a crate.
//!
//! The header is read line by line into a list of elements, each with its
//! count and its properties (scalars, or lists with a count type and an
//! item type). Lines outside the standard that tools write into headers
//! (`Created by Meshlab`, a banner) are skipped with one warning for the
//! file; `comment` and `obj_info` lines are skipped silently. The body is
//! then read element by element, in header order, through one
//! `ValueReader` per format: whitespace-separated tokens for `ascii 1.0`
//! (which keep their line numbers for errors) and fixed-size values for
//! `binary_little_endian 1.0` / `binary_big_endian 1.0`. Every property the
//! mesh does not use, and every element other than `vertex` and `face`, is
//! read by its declared type and discarded, which is what lets the reader
//! stay in step with the file.
//!
//! Every scalar type has both spellings: `char`/`int8`, `uchar`/`uint8`,
//! `short`/`int16`, `ushort`/`uint16`, `int`/`int32`, `uint`/`uint32`,
//! `float`/`float32`, `double`/`float64`. A list's count must have an
//! integer type, and so must the face list's indices (an error on the
//! header line otherwise).
//!
//! Recognised vertex properties: `x y z` (required), `nx ny nz`, the
//! texture-coordinate pairs `u v`, `s t`, `texture_u texture_v`,
//! `texture_s texture_t`, and the colours `red green blue` or
//! `diffuse_red diffuse_green diffuse_blue` (`alpha` is not read). A
//! colour channel of an integer type is divided by the type's largest
//! value (255 for `uchar`, 65535 for `ushort`), a float one is taken as it
//! is in `[0, 1]`; either is sRGB, stored linear in [`Mesh::colors`], and a
//! file with colours gets one material, `vertex colours` (white, showing
//! the vertex colours), for every triangle. Faces come from the list
//! property `vertex_indices` (or `vertex_index`) and are triangulated by
//! [`Triangulator`] (ear clipping, so concave polygons do not fold over);
//! faces with fewer than three vertices count as degenerate.

use std::path::Path;

use glam::{Vec2, Vec3};

use super::polygon::Triangulator;
use super::{index_u32, warn, Mesh, MeshError, MeshMaterial};
use crate::math::srgb_to_linear;
use crate::shared::Material;

/// Loads the PLY file at `path` (without the shared checks of [`Mesh::validate`]).
pub fn load(path: &Path) -> Result<Mesh, MeshError> {
    let bytes =
        std::fs::read(path).map_err(|e| MeshError::new(path, format!("cannot read PLY file: {e}")).caused_by(e))?;
    parse(&bytes, &mut |message| warn(path, &message)).map_err(|message| MeshError::new(path, message))
}

/// The scalar types a property may have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    /// The type named `name` in a header, with both the classic and the
    /// sized spellings.
    fn from_name(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    /// Size in bytes in a binary body.
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The value that stands for full intensity in a colour channel: the
    /// type's largest value for integers (255 for `uchar`), 1 for floats.
    fn full_intensity(self) -> f64 {
        match self {
            Scalar::I8 => i8::MAX.into(),
            Scalar::U8 => u8::MAX.into(),
            Scalar::I16 => i16::MAX.into(),
            Scalar::U16 => u16::MAX.into(),
            Scalar::I32 => i32::MAX.into(),
            Scalar::U32 => u32::MAX.into(),
            Scalar::F32 | Scalar::F64 => 1.0,
        }
    }
}

/// One property of an element.
#[derive(Debug, Clone)]
enum Property {
    /// A single value.
    Scalar { name: String, ty: Scalar },
    /// A count followed by that many items.
    List { name: String, count: Scalar, item: Scalar },
}

impl Property {
    fn name(&self) -> &str {
        match self {
            Property::Scalar { name, .. } | Property::List { name, .. } => name,
        }
    }
}

/// One `element` of the header.
#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: u64,
    properties: Vec<Property>,
}

/// The body encodings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

/// A parsed header and where the body starts.
struct Header {
    format: Format,
    elements: Vec<Element>,
    body_start: usize,
}

/// Parses the header: `ply`, `format`, `comment`/`obj_info`, `element`,
/// `property`, `end_header`. Other lines (`Created by Meshlab`, a tool's
/// banner) are skipped, with one warning for all of them.
fn parse_header(bytes: &[u8], warn: &mut dyn FnMut(String)) -> Result<Header, String> {
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut pos = 0;
    let mut line_number = 0;
    // The first line outside the standard, and how many there are
    let mut skipped: Option<(usize, String)> = None;
    let mut skipped_count = 0;
    loop {
        // Read one header line
        let Some(length) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err(if line_number == 0 && !bytes.starts_with(b"ply") {
                "not a PLY file: the first line must be 'ply'".to_string()
            } else {
                "truncated header: there is no 'end_header' line".to_string()
            });
        };
        let raw = &bytes[pos..pos + length];
        pos += length + 1;
        line_number += 1;
        let line = std::str::from_utf8(raw)
            .map_err(|_| format!("line {line_number}: the header is not text"))?
            .trim_end_matches('\r')
            .trim();
        let mut words = line.split_whitespace();
        let keyword = words.next().unwrap_or("");
        if line_number == 1 {
            if line != "ply" {
                return Err("not a PLY file: the first line must be 'ply'".to_string());
            }
            continue;
        }

        // Interpret it
        match keyword {
            "" | "comment" | "obj_info" => {}
            "format" => {
                let words: Vec<&str> = words.collect();
                format = Some(match words.as_slice() {
                    ["ascii", "1.0"] => Format::Ascii,
                    ["binary_little_endian", "1.0"] => Format::BinaryLittleEndian,
                    ["binary_big_endian", "1.0"] => Format::BinaryBigEndian,
                    _ => {
                        return Err(format!(
                            "line {line_number}: unsupported PLY format '{}': glint reads ascii 1.0, \
                             binary_little_endian 1.0 and binary_big_endian 1.0",
                            words.join(" ")
                        ))
                    }
                });
            }
            "element" => {
                let (Some(name), Some(count), None) = (words.next(), words.next(), words.next()) else {
                    return Err(format!("line {line_number}: expected 'element <name> <count>'"));
                };
                let count = count
                    .parse::<u64>()
                    .map_err(|_| format!("line {line_number}: element count '{count}' is not a whole number"))?;
                // The vertices are read by the layout of the first 'vertex' element
                if name == "vertex" && elements.iter().any(|e| e.name == "vertex") {
                    return Err(format!("line {line_number}: a second 'vertex' element (a mesh has one)"));
                }
                elements.push(Element { name: name.to_string(), count, properties: Vec::new() });
            }
            "property" => {
                let words: Vec<&str> = words.collect();
                let scalar = |name: &str| {
                    Scalar::from_name(name).ok_or_else(|| format!("line {line_number}: unknown property type '{name}'"))
                };
                let property = match words.as_slice() {
                    ["list", count_name, item_name, name] => {
                        let (count, item) = (scalar(count_name)?, scalar(item_name)?);
                        if !count.is_integer() {
                            return Err(format!(
                                "line {line_number}: list property '{name}' has the count type '{count_name}', \
                                 but a list's count must be an integer type (uchar, ushort, uint, ...)"
                            ));
                        }
                        let is_face_indices = *name == "vertex_indices" || *name == "vertex_index";
                        if is_face_indices && !item.is_integer() && elements.last().is_some_and(|e| e.name == "face") {
                            return Err(format!(
                                "line {line_number}: the face list '{name}' has the index type '{item_name}', \
                                 but vertex indices must be an integer type (uchar, ushort, uint, ...)"
                            ));
                        }
                        Property::List { name: name.to_string(), count, item }
                    }
                    [ty, name] if *ty != "list" => Property::Scalar { name: name.to_string(), ty: scalar(ty)? },
                    _ => {
                        return Err(format!(
                            "line {line_number}: expected 'property <type> <name>' or \
                             'property list <count type> <item type> <name>'"
                        ))
                    }
                };
                let Some(element) = elements.last_mut() else {
                    return Err(format!("line {line_number}: property before any element"));
                };
                element.properties.push(property);
            }
            "end_header" => break,
            _ => {
                skipped_count += 1;
                // A line of binary junk could be long: quote its start
                let mut quoted: String = line.chars().take(60).collect();
                if quoted.len() < line.len() {
                    quoted.push_str("...");
                }
                skipped.get_or_insert((line_number, quoted));
            }
        }
    }
    if let Some((line_number, line)) = skipped {
        let more = match skipped_count {
            1 => String::new(),
            n => format!(" (and {} more such lines)", n - 1),
        };
        warn(format!("line {line_number}: header line '{line}' is not part of the PLY standard; skipped{more}"));
    }
    let format = format.ok_or("the header has no 'format' line")?;
    Ok(Header { format, elements, body_start: pos })
}

/// Reads the body's values one at a time; errors say where the reader is.
trait ValueReader {
    /// Reads one value of type `ty`, widened to f64 (exact for every
    /// integer type PLY has).
    fn read(&mut self, ty: Scalar) -> Result<f64, String>;

    /// Skips `count` values of type `ty`.
    fn skip(&mut self, ty: Scalar, count: u64) -> Result<(), String> {
        for _ in 0..count {
            self.read(ty)?;
        }
        Ok(())
    }
}

/// Whitespace-separated tokens of an ASCII body.
struct AsciiReader<'a> {
    data: &'a [u8],
    pos: usize,
    /// Line number of the file (1-based) at `pos`.
    line: usize,
}

impl ValueReader for AsciiReader<'_> {
    fn read(&mut self, ty: Scalar) -> Result<f64, String> {
        // Find the next token
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        let start = self.pos;
        while self.data.get(self.pos).is_some_and(|b| !b.is_ascii_whitespace()) {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(format!(
                "truncated: the file ends at line {} before the values the header declares",
                self.line
            ));
        }
        let token = String::from_utf8_lossy(&self.data[start..self.pos]);

        // Parse it as its declared type
        let value =
            if ty.is_integer() { token.parse::<i64>().ok().map(|v| v as f64) } else { token.parse::<f64>().ok() };
        let value = value.ok_or_else(|| format!("line {}: '{token}' is not a valid {ty:?} value", self.line))?;
        let in_range = match ty {
            Scalar::I8 => (-128.0..=127.0).contains(&value),
            Scalar::U8 => (0.0..=255.0).contains(&value),
            Scalar::I16 => (-32768.0..=32767.0).contains(&value),
            Scalar::U16 => (0.0..=65535.0).contains(&value),
            Scalar::I32 => (-2147483648.0..=2147483647.0).contains(&value),
            Scalar::U32 => (0.0..=4294967295.0).contains(&value),
            Scalar::F32 | Scalar::F64 => true,
        };
        if !in_range {
            return Err(format!("line {}: {token} does not fit the declared type {ty:?}", self.line));
        }
        Ok(value)
    }
}

/// Fixed-size values of a binary body.
struct BinaryReader<'a> {
    data: &'a [u8],
    pos: usize,
    big_endian: bool,
}

impl BinaryReader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        let bytes = self.data.get(self.pos..self.pos + N).ok_or_else(|| self.truncated())?;
        self.pos += N;
        let mut array = [0; N];
        array.copy_from_slice(bytes);
        if self.big_endian {
            array.reverse();
        }
        Ok(array)
    }

    fn truncated(&self) -> String {
        format!("truncated: the file ends at byte {} before the values the header declares", self.data.len())
    }
}

impl ValueReader for BinaryReader<'_> {
    fn read(&mut self, ty: Scalar) -> Result<f64, String> {
        // Values are assembled little-endian: `take` reversed big-endian bytes
        Ok(match ty {
            Scalar::I8 => i8::from_le_bytes(self.take()?) as f64,
            Scalar::U8 => u8::from_le_bytes(self.take()?) as f64,
            Scalar::I16 => i16::from_le_bytes(self.take()?) as f64,
            Scalar::U16 => u16::from_le_bytes(self.take()?) as f64,
            Scalar::I32 => i32::from_le_bytes(self.take()?) as f64,
            Scalar::U32 => u32::from_le_bytes(self.take()?) as f64,
            Scalar::F32 => f32::from_le_bytes(self.take()?) as f64,
            Scalar::F64 => f64::from_le_bytes(self.take()?),
        })
    }

    fn skip(&mut self, ty: Scalar, count: u64) -> Result<(), String> {
        let bytes = usize::try_from(count).ok().and_then(|c| c.checked_mul(ty.size()));
        match bytes.and_then(|b| self.pos.checked_add(b)) {
            Some(end) if end <= self.data.len() => {
                self.pos = end;
                Ok(())
            }
            _ => Err(self.truncated()),
        }
    }
}

/// Parses a whole PLY file, reporting what it skips through `warn` (one
/// line each).
pub fn parse(bytes: &[u8], warn: &mut dyn FnMut(String)) -> Result<Mesh, String> {
    let header = parse_header(bytes, warn)?;
    let body = &bytes[header.body_start..];
    match header.format {
        Format::Ascii => {
            // The header's line count carries on into the body
            let header_lines = bytes[..header.body_start].iter().filter(|&&b| b == b'\n').count();
            parse_body(&header.elements, &mut AsciiReader { data: body, pos: 0, line: header_lines + 1 }, body.len())
        }
        Format::BinaryLittleEndian => {
            parse_body(&header.elements, &mut BinaryReader { data: body, pos: 0, big_endian: false }, body.len())
        }
        Format::BinaryBigEndian => {
            parse_body(&header.elements, &mut BinaryReader { data: body, pos: 0, big_endian: true }, body.len())
        }
    }
}

/// Which vertex properties feed the mesh, by their position in the element.
struct VertexLayout {
    position: [usize; 3],
    normal: Option<[usize; 3]>,
    uv: Option<[usize; 2]>,
    /// Each colour channel's property and the value of full intensity.
    color: Option<[(usize, f64); 3]>,
}

impl VertexLayout {
    fn new(element: &Element) -> Result<VertexLayout, String> {
        let find_typed = |name: &str| {
            element.properties.iter().enumerate().find_map(|(i, p)| match p {
                Property::Scalar { name: n, ty } if n == name => Some((i, *ty)),
                _ => None,
            })
        };
        let find = |name: &str| find_typed(name).map(|(i, _)| i);
        let (Some(x), Some(y), Some(z)) = (find("x"), find("y"), find("z")) else {
            return Err("element 'vertex' lacks one of the scalar properties x, y, z".to_string());
        };
        let normal = match (find("nx"), find("ny"), find("nz")) {
            (Some(nx), Some(ny), Some(nz)) => Some([nx, ny, nz]),
            _ => None,
        };
        let uv = [("u", "v"), ("s", "t"), ("texture_u", "texture_v"), ("texture_s", "texture_t")]
            .iter()
            .find_map(|&(u, v)| Some([find(u)?, find(v)?]));
        // Colours as sRGB, each channel of its own type; `alpha` is not read
        let channel = |name: &str| find_typed(name).map(|(i, ty)| (i, ty.full_intensity()));
        let color = [("red", "green", "blue"), ("diffuse_red", "diffuse_green", "diffuse_blue")]
            .iter()
            .find_map(|&(r, g, b)| Some([channel(r)?, channel(g)?, channel(b)?]));
        Ok(VertexLayout { position: [x, y, z], normal, uv, color })
    }
}

/// Reads every element of the body in header order.
fn parse_body(elements: &[Element], reader: &mut impl ValueReader, body_len: usize) -> Result<Mesh, String> {
    let vertex_element = elements.iter().find(|e| e.name == "vertex").ok_or("the header has no 'vertex' element")?;
    if !elements.iter().any(|e| e.name == "face") {
        return Err("the header has no 'face' element (a point cloud is not a mesh)".to_string());
    }
    let vertex_count = vertex_element.count;
    if vertex_count > u32::MAX as u64 {
        return Err(format!("{vertex_count} vertices are more than glint's 32-bit indices can address"));
    }
    let layout = VertexLayout::new(vertex_element)?;

    let mut mesh = Mesh::default();
    let mut values = Vec::new();
    let mut polygon = Vec::new();
    let mut triangulator = Triangulator::new();
    // Faces are triangulated as they are read when the vertices come first
    // (as in nearly every file); otherwise their corners wait here, one
    // polygon after another, each led by its corner count
    let vertices_first =
        elements.iter().position(|e| e.name == "vertex") < elements.iter().position(|e| e.name == "face");
    let mut waiting: Vec<u32> = Vec::new();
    for element in elements {
        // An element without properties takes no bytes: skipping it by count
        // would spin for as long as a lying header says
        if element.properties.is_empty() {
            continue;
        }
        // Capping the reservation by what the body can hold keeps a lying
        // header from exhausting memory: every item takes at least one byte
        // (binary) or one token and a separator (ASCII) per property
        let min_item_bytes = element.properties.len();
        let most = body_len / min_item_bytes;
        let reserve = usize::try_from(element.count).map_or(most, |count| count.min(most));
        let locate = |item: u64, property: &str, e: String| {
            format!("element '{}' item {item} of {}, property '{property}': {e}", element.name, element.count)
        };
        match element.name.as_str() {
            "vertex" => {
                mesh.positions.reserve(reserve);
                for item in 0..element.count {
                    // Read every property, keeping the scalars
                    values.clear();
                    for property in &element.properties {
                        match property {
                            Property::Scalar { ty, name } => {
                                values.push(reader.read(*ty).map_err(|e| locate(item, name, e))?)
                            }
                            Property::List { count, item: ty, name } => {
                                let n = read_count(reader, *count).map_err(|e| locate(item, name, e))?;
                                reader.skip(*ty, n).map_err(|e| locate(item, name, e))?;
                                values.push(0.0);
                            }
                        }
                    }
                    #[expect(
                        clippy::cast_possible_truncation,
                        reason = "f32 is the storage type (a double property rounds once)"
                    )]
                    let v = |i: usize| values[i] as f32;
                    let [x, y, z] = layout.position;
                    mesh.positions.push(Vec3::new(v(x), v(y), v(z)));
                    if let Some([nx, ny, nz]) = layout.normal {
                        mesh.normals.push(Vec3::new(v(nx), v(ny), v(nz)));
                    }
                    if let Some([u, t]) = layout.uv {
                        mesh.uvs.push(Vec2::new(v(u), v(t)));
                    }
                    if let Some(channels) = layout.color {
                        let [r, g, b] = channels.map(|(i, full)| srgb_to_linear(values[i] / full));
                        mesh.colors.push(Vec3::new(r, g, b));
                    }
                }
            }
            "face" => {
                if !element.properties.iter().any(
                    |p| matches!(p, Property::List { name, .. } if name == "vertex_indices" || name == "vertex_index"),
                ) {
                    return Err("element 'face' has no list property 'vertex_indices' (or 'vertex_index')".to_string());
                }
                mesh.triangles.reserve(reserve);
                for item in 0..element.count {
                    for property in &element.properties {
                        match property {
                            Property::List { name, count, item: ty }
                                if name == "vertex_indices" || name == "vertex_index" =>
                            {
                                // Read the polygon, checking each index
                                let n = read_count(reader, *count).map_err(|e| locate(item, name, e))?;
                                polygon.clear();
                                for _ in 0..n {
                                    let index = reader.read(*ty).map_err(|e| locate(item, name, e))?;
                                    if index < 0.0 || index >= vertex_count as f64 {
                                        return Err(format!(
                                            "face {item} refers to vertex {index}, but there are only \
                                             {vertex_count} vertices"
                                        ));
                                    }
                                    // A whole number (the index type is an integer) below vertex_count <= u32::MAX
                                    #[expect(clippy::cast_possible_truncation, reason = "exact: see above")]
                                    let index = index as u32;
                                    polygon.push(index);
                                }

                                // Triangulate it (by ear clipping: a fan folds over concave polygons)
                                if polygon.len() < 3 {
                                    mesh.dropped_degenerate += 1;
                                } else if vertices_first {
                                    triangulator.triangulate(&mesh.positions, &polygon, &mut mesh.triangles);
                                } else {
                                    // At most 2^32 - 1 corners: the count type is at most 32 bits
                                    waiting.push(index_u32(polygon.len(), "corners in a face")?);
                                    waiting.extend_from_slice(&polygon);
                                }
                            }
                            Property::Scalar { ty, name } => {
                                reader.read(*ty).map_err(|e| locate(item, name, e))?;
                            }
                            Property::List { count, item: ty, name } => {
                                let n = read_count(reader, *count).map_err(|e| locate(item, name, e))?;
                                reader.skip(*ty, n).map_err(|e| locate(item, name, e))?;
                            }
                        }
                    }
                }
            }
            _ => {
                for item in 0..element.count {
                    for property in &element.properties {
                        let name = property.name();
                        match property {
                            Property::Scalar { ty, .. } => reader.skip(*ty, 1),
                            Property::List { count, item: ty, .. } => {
                                read_count(reader, *count).and_then(|n| reader.skip(*ty, n))
                            }
                        }
                        .map_err(|e| locate(item, name, e))?;
                    }
                }
            }
        }
    }

    // Triangulate the faces that came before their vertices
    let mut rest = waiting.as_slice();
    while let Some((&n, tail)) = rest.split_first() {
        let (polygon, tail) = tail.split_at(n as usize);
        triangulator.triangulate(&mesh.positions, polygon, &mut mesh.triangles);
        rest = tail;
    }

    // Vertex colours show through one material
    if !mesh.colors.is_empty() {
        mesh.materials.push(MeshMaterial {
            name: "vertex colours".to_string(),
            material: Material { color: Vec3::ONE, ..Material::default() },
            texture: None,
            vertex_colors: true,
        });
        mesh.triangle_materials = vec![0; mesh.triangles.len()];
    }
    Ok(mesh)
}

/// Reads a list's count, which must be a non-negative whole number.
fn read_count(reader: &mut impl ValueReader, ty: Scalar) -> Result<u64, String> {
    let count = reader.read(ty)?;
    if !(count >= 0.0 && count.fract() == 0.0) {
        return Err(format!("list count {count} is not a non-negative whole number"));
    }
    // Exact for the integer count types; a float one past u64 saturates,
    // and the list then runs past the end of the body (an error)
    #[expect(clippy::cast_possible_truncation, reason = "a whole number; see above")]
    let count = count as u64;
    Ok(count)
}
