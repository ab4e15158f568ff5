//! The glTF 2.0 container: a small builder of buffer views and accessors, GLB and
//! `.gltf` + `.bin` writing, and a bounds-checked GLB reader.

use serde_json::{Value, json};

use crate::error::IoError;

const FORMAT: &str = "GLB";
/// GLB magic, `glTF` little-endian.
const MAGIC: u32 = 0x4654_6C67;
/// JSON chunk type.
const CHUNK_JSON: u32 = 0x4E4F_534A;
/// BIN chunk type.
const CHUNK_BIN: u32 = 0x004E_4942;

/// glTF component types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// 5123.
    U16,
    /// 5125.
    U32,
    /// 5126.
    F32,
}

impl Component {
    const fn code(self) -> u32 {
        match self {
            Self::U16 => 5123,
            Self::U32 => 5125,
            Self::F32 => 5126,
        }
    }
}

/// Buffer view targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// Vertex attributes (34962).
    Vertices,
    /// Indices (34963).
    Indices,
    /// No target (images, vendor data).
    None,
}

/// A glTF document under construction with one binary buffer.
#[derive(Debug, Default)]
pub struct GltfBuilder {
    /// The binary buffer.
    pub bin: Vec<u8>,
    /// `bufferViews`.
    pub views: Vec<Value>,
    /// `accessors`.
    pub accessors: Vec<Value>,
}

impl GltfBuilder {
    /// Appends `bytes` as a buffer view (4-byte aligned) and returns its index.
    pub fn view(&mut self, bytes: &[u8], target: Target) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut v = json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len() });
        match target {
            Target::Vertices => v["target"] = json!(34962),
            Target::Indices => v["target"] = json!(34963),
            Target::None => {}
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    /// Appends f32 vectors of `N` components as a vertex accessor (with min and max when `bounds`).
    pub fn vec_f32<const N: usize>(&mut self, data: &[[f32; N]], bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes, Target::Vertices);
        let kind = ["SCALAR", "VEC2", "VEC3", "VEC4"][N - 1];
        let mut a =
            json!({ "bufferView": view, "componentType": Component::F32.code(), "count": data.len(), "type": kind });
        if bounds && !data.is_empty() {
            let mut lo = [f32::INFINITY; N];
            let mut hi = [f32::NEG_INFINITY; N];
            for v in data {
                for k in 0..N {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            a["min"] = json!(lo.to_vec());
            a["max"] = json!(hi.to_vec());
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// Appends triangle indices (u16 when they fit, else u32) and returns the accessor.
    pub fn indices(&mut self, data: &[u32]) -> usize {
        let max = data.iter().copied().max().unwrap_or(0);
        let (bytes, component): (Vec<u8>, _) = if max < u32::from(u16::MAX) {
            #[expect(clippy::cast_possible_truncation, reason = "checked below u16::MAX")]
            let b = data.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect();
            (b, Component::U16)
        } else {
            (data.iter().flat_map(|i| i.to_le_bytes()).collect(), Component::U32)
        };
        let view = self.view(&bytes, Target::Indices);
        self.accessors.push(json!({
            "bufferView": view, "componentType": component.code(), "count": data.len(), "type": "SCALAR",
            "min": [data.iter().copied().min().unwrap_or(0)], "max": [max]
        }));
        self.accessors.len() - 1
    }

    /// Puts the views, accessors and the buffer into `root`; `uri` names the external
    /// buffer file (for `.gltf`), `None` for a GLB's BIN chunk.
    pub fn finish_json(&mut self, root: &mut Value, uri: Option<&str>) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut buffer = json!({ "byteLength": self.bin.len() });
        if let Some(uri) = uri {
            buffer["uri"] = json!(uri);
        }
        root["buffers"] = json!([buffer]);
        root["bufferViews"] = Value::Array(std::mem::take(&mut self.views));
        root["accessors"] = Value::Array(std::mem::take(&mut self.accessors));
    }
}

/// Writes a GLB: the JSON chunk (space-padded) and the BIN chunk (zero-padded).
pub fn write_glb(json: &Value, bin: &[u8]) -> Result<Vec<u8>, IoError> {
    let mut text =
        serde_json::to_vec(json).map_err(|e| IoError::Malformed { format: FORMAT, detail: e.to_string() })?;
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut bin = bin.to_vec();
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + text.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = u32::try_from(total)
        .map_err(|_| IoError::Unsupported { format: FORMAT, detail: format!("files over 4 GiB ({total} bytes)") })?;
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(&MAGIC.to_le_bytes());
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total.to_le_bytes());
    #[expect(clippy::cast_possible_truncation, reason = "total fits u32")]
    {
        out.extend_from_slice(&(text.len() as u32).to_le_bytes());
        out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
        out.extend_from_slice(&text);
        if !bin.is_empty() {
            out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
            out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
            out.extend_from_slice(&bin);
        }
    }
    Ok(out)
}

/// A parsed GLB: its JSON and its BIN chunk.
#[derive(Debug)]
pub struct Glb<'a> {
    /// The JSON chunk, parsed.
    pub json: Value,
    /// The BIN chunk (empty if none).
    pub bin: &'a [u8],
}

fn truncated(detail: impl Into<String>) -> IoError {
    IoError::Truncated { format: FORMAT, detail: detail.into() }
}

fn malformed(detail: impl Into<String>) -> IoError {
    IoError::Malformed { format: FORMAT, detail: detail.into() }
}

fn u32_at(bytes: &[u8], at: usize) -> Result<u32, IoError> {
    let b = bytes.get(at..at + 4).ok_or_else(|| truncated(format!("ends at byte {} inside a header", bytes.len())))?;
    Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// Parses a GLB container, checking every length against the bytes there are.
pub fn read_glb(bytes: &[u8]) -> Result<Glb<'_>, IoError> {
    if u32_at(bytes, 0)? != MAGIC {
        return Err(malformed("does not start with the GLB magic \"glTF\""));
    }
    let version = u32_at(bytes, 4)?;
    if version != 2 {
        return Err(IoError::Unsupported { format: FORMAT, detail: format!("container version {version}") });
    }
    let total = u32_at(bytes, 8)? as usize;
    if total > bytes.len() {
        return Err(truncated(format!("the header announces {total} bytes, the file has {}", bytes.len())));
    }
    let bytes = &bytes[..total];
    let mut at = 12;
    let mut json = None;
    let mut bin: &[u8] = &[];
    while at < bytes.len() {
        let len = u32_at(bytes, at)? as usize;
        let kind = u32_at(bytes, at + 4)?;
        let data = bytes
            .get(at + 8..at + 8 + len)
            .ok_or_else(|| truncated(format!("a chunk of {len} bytes at byte {at} runs past the end")))?;
        match kind {
            CHUNK_JSON if json.is_none() => {
                json = Some(serde_json::from_slice::<Value>(data).map_err(|e| malformed(format!("JSON chunk: {e}")))?);
            }
            CHUNK_BIN if bin.is_empty() => bin = data,
            _ => {}
        }
        at += 8 + len;
    }
    let json = json.ok_or_else(|| malformed("no JSON chunk"))?;
    Ok(Glb { json, bin })
}

impl Glb<'_> {
    /// The bytes of buffer view `index` (which must be in the BIN chunk).
    pub fn view(&self, index: usize) -> Result<&[u8], IoError> {
        let v = self.json["bufferViews"].get(index).ok_or_else(|| malformed(format!("no buffer view {index}")))?;
        if v["buffer"].as_u64() != Some(0) {
            return Err(malformed(format!("buffer view {index} is not in the GLB's binary chunk")));
        }
        let offset = usize::try_from(v["byteOffset"].as_u64().unwrap_or(0)).map_err(|_| malformed("huge offset"))?;
        let len = usize::try_from(
            v["byteLength"].as_u64().ok_or_else(|| malformed(format!("buffer view {index} has no byteLength")))?,
        )
        .map_err(|_| malformed("huge length"))?;
        offset.checked_add(len).and_then(|end| self.bin.get(offset..end)).ok_or_else(|| {
            truncated(format!("buffer view {index} ({len} bytes at {offset}) runs past the binary chunk"))
        })
    }
}
