//! PLY (Stanford polygon file) reading: ASCII and binary (both byte orders).
//!
//! Reads the `vertex` element's `x y z` (any numeric type), optional `nx ny nz`, optional
//! `red green blue [alpha]` (integers as 8-bit sRGB, floats as sRGB in [0, 1], converted to
//! linear light), and the `face` element's `vertex_indices` (or `vertex_index`) list,
//! fan-triangulated. Other elements and properties are skipped. Every count is checked
//! against the bytes left before anything is allocated, so a damaged header cannot ask for
//! gigabytes.

use meshcolors::{DVec3, LinearRgba, srgb_to_linear};

use crate::error::IoError;
use crate::imported_mesh::ImportedMesh;

const FORMAT: &str = "PLY";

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
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    const fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    const fn is_integer(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }
}

#[derive(Debug, Clone)]
enum Property {
    Scalar { name: String, ty: Scalar },
    List { name: String, count: Scalar, item: Scalar },
}

impl Property {
    fn name(&self) -> &str {
        match self {
            Self::Scalar { name, .. } | Self::List { name, .. } => name,
        }
    }
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    Little,
    Big,
}

fn malformed(detail: impl Into<String>) -> IoError {
    IoError::Malformed { format: FORMAT, detail: detail.into() }
}

fn truncated(detail: impl Into<String>) -> IoError {
    IoError::Truncated { format: FORMAT, detail: detail.into() }
}

/// Parses the header; returns the encoding, the elements and the offset of the body.
fn header(bytes: &[u8]) -> Result<(Encoding, Vec<Element>, usize), IoError> {
    let end = bytes.windows(10).position(|w| w == b"end_header").ok_or_else(|| malformed("no end_header line"))?;
    let mut body = end + 10;
    // The header ends at the newline after end_header (\n or \r\n).
    while body < bytes.len() && (bytes[body] == b'\r' || bytes[body] == b' ') {
        body += 1;
    }
    if body < bytes.len() && bytes[body] == b'\n' {
        body += 1;
    }
    let text = std::str::from_utf8(&bytes[..end]).map_err(|_| malformed("the header is not text"))?;
    let mut lines = text.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(malformed("the file does not start with \"ply\""));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in lines.enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [] | ["comment" | "obj_info", ..] => {}
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => Encoding::Ascii,
                    "binary_little_endian" => Encoding::Little,
                    "binary_big_endian" => Encoding::Big,
                    other => return Err(IoError::Unsupported { format: FORMAT, detail: format!("format {other}") }),
                });
            }
            ["element", name, count] => {
                let count = count
                    .parse()
                    .map_err(|_| malformed(format!("header line {}: bad element count {count:?}", n + 2)))?;
                elements.push(Element { name: (*name).to_string(), count, properties: Vec::new() });
            }
            ["property", "list", count, item, name] => {
                let (Some(count), Some(item)) = (Scalar::parse(count), Scalar::parse(item)) else {
                    return Err(malformed(format!("header line {}: unknown list types", n + 2)));
                };
                if !count.is_integer() {
                    return Err(malformed(format!("header line {}: a list count must be an integer type", n + 2)));
                }
                let element = elements.last_mut().ok_or_else(|| malformed("a property before any element"))?;
                element.properties.push(Property::List { name: (*name).to_string(), count, item });
            }
            ["property", ty, name] => {
                let ty = Scalar::parse(ty)
                    .ok_or_else(|| malformed(format!("header line {}: unknown type {ty:?}", n + 2)))?;
                let element = elements.last_mut().ok_or_else(|| malformed("a property before any element"))?;
                element.properties.push(Property::Scalar { name: (*name).to_string(), ty });
            }
            _ => return Err(malformed(format!("header line {}: cannot read {line:?}", n + 2))),
        }
    }
    let encoding = encoding.ok_or_else(|| malformed("no format line"))?;
    Ok((encoding, elements, body))
}

/// Reads values one by one from the body.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
    encoding: Encoding,
}

impl Reader<'_> {
    fn remaining(&self) -> usize {
        self.bytes.len() - self.at
    }

    fn value(&mut self, ty: Scalar) -> Result<f64, IoError> {
        if self.encoding == Encoding::Ascii {
            while self.at < self.bytes.len() && self.bytes[self.at].is_ascii_whitespace() {
                self.at += 1;
            }
            let start = self.at;
            while self.at < self.bytes.len() && !self.bytes[self.at].is_ascii_whitespace() {
                self.at += 1;
            }
            if start == self.at {
                return Err(truncated("the body ends before the values the header announces"));
            }
            let token = std::str::from_utf8(&self.bytes[start..self.at])
                .map_err(|_| malformed(format!("non-text value at byte {start}")))?;
            return token.parse::<f64>().map_err(|_| malformed(format!("{token:?} at byte {start} is not a number")));
        }
        let n = ty.size();
        if self.remaining() < n {
            return Err(truncated("the body ends before the values the header announces"));
        }
        let raw = &self.bytes[self.at..self.at + n];
        self.at += n;
        let mut buf = [0u8; 8];
        buf[..n].copy_from_slice(raw);
        if self.encoding == Encoding::Big {
            buf[..n].reverse();
        }
        Ok(match ty {
            Scalar::I8 => f64::from(buf[0].cast_signed()),
            Scalar::U8 => f64::from(buf[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([buf[0], buf[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([buf[0], buf[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([buf[0], buf[1], buf[2], buf[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([buf[0], buf[1], buf[2], buf[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([buf[0], buf[1], buf[2], buf[3]])),
            Scalar::F64 => f64::from_le_bytes(buf),
        })
    }
}

/// The least bytes one element can take in the body.
fn min_element_bytes(e: &Element, encoding: Encoding) -> usize {
    e.properties
        .iter()
        .map(|p| match (encoding, p) {
            (Encoding::Ascii, _) => 2,
            (_, Property::Scalar { ty, .. }) => ty.size(),
            (_, Property::List { count, .. }) => count.size(),
        })
        .sum::<usize>()
        .max(1)
}

fn index_of(properties: &[Property], names: &[&str]) -> Option<usize> {
    properties.iter().position(|p| names.contains(&p.name()))
}

/// Reads a PLY file from its bytes.
pub fn read_ply(bytes: &[u8]) -> Result<ImportedMesh, IoError> {
    let (encoding, elements, body) = header(bytes)?;
    let mut reader = Reader { bytes, at: body, encoding };
    let mut mesh = ImportedMesh::default();
    let mut saw_vertices = false;
    for element in &elements {
        // Refuse counts the rest of the file cannot hold, before allocating for them.
        let need = element.count.saturating_mul(min_element_bytes(element, encoding));
        if need > reader.remaining() {
            return Err(truncated(format!(
                "the header announces {} {} elements (at least {need} bytes) but {} bytes are left",
                element.count,
                element.name,
                reader.remaining()
            )));
        }
        match element.name.as_str() {
            "vertex" => {
                saw_vertices = true;
                read_vertices(&mut reader, element, &mut mesh)?;
            }
            "face" => read_faces(&mut reader, element, &mut mesh)?,
            _ => skip(&mut reader, element)?,
        }
    }
    if !saw_vertices {
        return Err(malformed("no vertex element"));
    }
    Ok(mesh)
}

fn read_vertices(reader: &mut Reader<'_>, element: &Element, mesh: &mut ImportedMesh) -> Result<(), IoError> {
    let p = &element.properties;
    let xyz = [index_of(p, &["x"]), index_of(p, &["y"]), index_of(p, &["z"])];
    let [Some(ix), Some(iy), Some(iz)] = xyz else {
        return Err(malformed("the vertex element lacks x, y or z"));
    };
    let normal = [index_of(p, &["nx"]), index_of(p, &["ny"]), index_of(p, &["nz"])];
    let color = [index_of(p, &["red", "r"]), index_of(p, &["green", "g"]), index_of(p, &["blue", "b"])];
    let alpha = index_of(p, &["alpha", "a"]);
    let has_normals = normal.iter().all(Option::is_some);
    let has_colors = color.iter().all(Option::is_some);
    mesh.positions.reserve(element.count);
    let mut normals = Vec::new();
    let mut colors = Vec::new();
    let mut values = vec![0.0f64; p.len()];
    for _ in 0..element.count {
        for (k, prop) in p.iter().enumerate() {
            values[k] = match prop {
                Property::Scalar { ty, .. } => reader.value(*ty)?,
                Property::List { count, item, .. } => {
                    let n = list_len(reader, *count)?;
                    for _ in 0..n {
                        reader.value(*item)?;
                    }
                    0.0
                }
            };
        }
        mesh.positions.push(DVec3::new(values[ix], values[iy], values[iz]));
        if has_normals {
            normals.push(DVec3::new(
                values[normal[0].unwrap_or(0)],
                values[normal[1].unwrap_or(0)],
                values[normal[2].unwrap_or(0)],
            ));
        }
        if has_colors {
            let channel = |i: usize| {
                let is_int = matches!(&p[i], Property::Scalar { ty, .. } if ty.is_integer());
                let encoded = if is_int { values[i] / 255.0 } else { values[i] };
                srgb_to_linear(encoded)
            };
            let a = alpha.map_or(1.0, |i| {
                let is_int = matches!(&p[i], Property::Scalar { ty, .. } if ty.is_integer());
                (if is_int { values[i] / 255.0 } else { values[i] }).clamp(0.0, 1.0)
            });
            colors.push(LinearRgba::new(
                channel(color[0].unwrap_or(0)),
                channel(color[1].unwrap_or(0)),
                channel(color[2].unwrap_or(0)),
                a,
            ));
        }
    }
    mesh.normals = has_normals.then_some(normals);
    mesh.colors = has_colors.then_some(colors);
    Ok(())
}

fn list_len(reader: &mut Reader<'_>, count: Scalar) -> Result<usize, IoError> {
    let n = reader.value(count)?;
    if !(n >= 0.0 && n.fract() == 0.0 && n <= 1e6) {
        return Err(malformed(format!("list length {n} is not a count")));
    }
    #[expect(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        reason = "checked to be a small non-negative integer"
    )]
    Ok(n as usize)
}

fn read_faces(reader: &mut Reader<'_>, element: &Element, mesh: &mut ImportedMesh) -> Result<(), IoError> {
    let index = index_of(&element.properties, &["vertex_indices", "vertex_index"])
        .ok_or_else(|| malformed("the face element has no vertex_indices list"))?;
    mesh.faces.reserve(element.count);
    let mut polygon: Vec<u32> = Vec::new();
    for face in 0..element.count {
        for (k, prop) in element.properties.iter().enumerate() {
            match prop {
                Property::Scalar { ty, .. } => {
                    reader.value(*ty)?;
                }
                Property::List { count, item, .. } => {
                    let n = list_len(reader, *count)?;
                    polygon.clear();
                    for _ in 0..n {
                        let v = reader.value(*item)?;
                        if k == index {
                            if !(v >= 0.0 && v.fract() == 0.0 && v < f64::from(u32::MAX)) {
                                return Err(malformed(format!("face {face} has vertex index {v}")));
                            }
                            #[expect(
                                clippy::cast_possible_truncation,
                                clippy::cast_sign_loss,
                                reason = "checked above"
                            )]
                            polygon.push(v as u32);
                        }
                    }
                    if k == index && polygon.len() >= 3 {
                        for i in 1..polygon.len() - 1 {
                            mesh.faces.push([polygon[0], polygon[i], polygon[i + 1]]);
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

fn skip(reader: &mut Reader<'_>, element: &Element) -> Result<(), IoError> {
    for _ in 0..element.count {
        for prop in &element.properties {
            match prop {
                Property::Scalar { ty, .. } => {
                    reader.value(*ty)?;
                }
                Property::List { count, item, .. } => {
                    let n = list_len(reader, *count)?;
                    for _ in 0..n {
                        reader.value(*item)?;
                    }
                }
            }
        }
    }
    Ok(())
}
