//! The project file: one `.glb` that is a standard glTF (the atlas export, which any viewer
//! shows) and, in the root extension `MESHCOLOR_document`, the lossless document.
//!
//! ## `MESHCOLOR_document`, versions 1 and 2
//!
//! The extension object sits in the root's `extensions` (and in `extensionsUsed`, not in
//! `extensionsRequired`: viewers ignore it). Its fields:
//!
//! | field | meaning |
//! |---|---|
//! | `version` | `1`, or `2` when the document has layers (a build that reads only version 1 refuses it rather than drop the layers) |
//! | `name` | the document's name |
//! | `vertexCount`, `faceCount`, `sampleCount` | sizes, checked on load |
//! | `positions` | buffer view: `vertexCount × 3` f64, little-endian (the exact positions) |
//! | `normals` | optional buffer view: `vertexCount × 3` f64 |
//! | `faces` | buffer view: `faceCount × 3` u32 vertex indices |
//! | `resolutions` | buffer view: `faceCount` u8, `log2 R` per face (level 0) |
//! | `samples` | buffer view: `sampleCount × 4` u16 (the stored [`Rgba16`] channels r, g, b, a): every vertex's sample, then every edge's interior samples (edge order, from the lower vertex), then every face's interior samples (face order, lattice numbering) |
//! | `samplesFnv1a` | FNV-1a 64 of the `samples` bytes, hex |
//! | `atlas` | the exported atlas: `level`, `padding`, `imageSize`, and `coords`, a buffer view of `faceCount × 3` corners × `[scaledX, scaledY, offsetX, offsetY, page]` u32: each corner's 4D coordinate (texel-centre units; at level `l` the texel is `scaled >> min(l, k) + offset`) |
//! | `settings` | `baseColor` (linear RGBA), `adaptiveCap` (log2 or null) |
//! | `layers` | version 2: the layer stack (`samples` above is then its composite), see `project_layers.rs` |
//!
//! Opening reads only the extension (the glTF part is for other programs), so the samples
//! come back bit for bit.

use std::sync::Arc;

use meshcolors::layers::{LayerId, LayerStack};
use meshcolors::{DVec3, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};
use serde_json::{Value, json};

use crate::error::IoError;
use crate::export::{ExportContent, ExportOptions, export_parts_of_chain_with};
use crate::glb::{Target, read_glb, write_glb};
use crate::progress::Progress;

/// The extension's name.
pub const EXTENSION: &str = "MESHCOLOR_document";
/// The newest version this build writes and reads (it reads 1 too, and writes 1 for a
/// document without layers).
pub const VERSION: u64 = 2;

const FORMAT: &str = "project";

/// A document: the mesh colors and what the painter set.
#[derive(Debug, Clone)]
pub struct Project {
    /// The mesh colors (mesh, resolutions, samples).
    pub colors: MeshColors<Rgba16>,
    /// The document's name.
    pub name: String,
    /// The canvas's base color (what erasing paints).
    pub base_color: LinearRgba,
    /// The adaptive-resolution cap, if any.
    pub adaptive_cap: Option<Resolution>,
    /// The layer stack and the layer strokes paint on, when layers are on (`colors` is then
    /// the stack's composite).
    pub layers: Option<(LayerStack, LayerId)>,
}

/// 64-bit FNV-1a.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn malformed(detail: impl Into<String>) -> IoError {
    IoError::Malformed { format: FORMAT, detail: detail.into() }
}

/// Every stored sample in document order (see the module docs).
fn sample_bytes(colors: &MeshColors<Rgba16>) -> Vec<u8> {
    let mesh = colors.mesh();
    let mut out = Vec::with_capacity(usize::try_from(colors.sample_count()).unwrap_or(0) * 8);
    let mut put = |s: &[Rgba16]| {
        for x in s {
            for c in x.0 {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
    };
    put(colors.vertex_samples());
    for e in 0..mesh.edge_count() {
        put(colors.edge_samples(e));
    }
    for f in 0..mesh.face_count() {
        put(colors.face_samples(f));
    }
    out
}

/// A document to write, borrowed (saving needs no copy of the samples).
#[derive(Debug, Clone, Copy)]
pub struct ProjectRef<'a> {
    /// The mesh colors.
    pub colors: &'a MeshColors<Rgba16>,
    /// Their mip chain when one is at hand (a painting canvas keeps it up to date), so that
    /// the export inside the project does not build it again; the bytes are the same.
    pub chain: Option<&'a MipChain<Rgba16>>,
    /// The document's name.
    pub name: &'a str,
    /// The canvas's base color.
    pub base_color: LinearRgba,
    /// The adaptive-resolution cap, if any.
    pub adaptive_cap: Option<Resolution>,
    /// The layer stack and the active layer, when layers are on.
    pub layers: Option<(&'a LayerStack, LayerId)>,
}

impl Project {
    /// The project, borrowed for writing.
    pub fn as_ref(&self) -> ProjectRef<'_> {
        ProjectRef {
            colors: &self.colors,
            chain: None,
            name: &self.name,
            base_color: self.base_color,
            adaptive_cap: self.adaptive_cap,
            layers: self.layers.as_ref().map(|(s, a)| (s, *a)),
        }
    }
}

/// Writes a project file (GLB bytes). `export` sets the atlas export's options (its
/// content is always the atlas, binary). The base-color texture that other viewers show is
/// one level of the runtime atlas (`ExportLayout::Runtime`), not the viewer layout: the
/// project is what this app opens again, losslessly from its samples, and the viewer layout
/// at its export resolution made saving a 202k-face scan take 21 s natively (an 8192² page)
/// against 1.2 s. `Export glTF` is what other viewers are for.
pub fn write_project(project: &Project, export: &ExportOptions) -> Result<Vec<u8>, IoError> {
    write_project_ref(project.as_ref(), export)
}

/// [`write_project`] of a borrowed document.
pub fn write_project_ref(project: ProjectRef<'_>, export: &ExportOptions) -> Result<Vec<u8>, IoError> {
    write_project_ref_with(project, export, &mut Progress::none())
}

/// [`write_project_ref`], reporting to `progress` how far it is; it stops with
/// [`IoError::Cancelled`] when `progress` says so.
pub fn write_project_ref_with(
    project: ProjectRef<'_>,
    export: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<Vec<u8>, IoError> {
    let options = ExportOptions {
        binary: true,
        content: ExportContent::Atlas { level: 0 },
        all_levels: false,
        exact_filtering: false,
        layout: crate::export::ExportLayout::Runtime,
        ..*export
    };
    let colors = project.colors;
    let mesh = colors.mesh();
    let mut parts = match project.chain {
        Some(chain) if std::ptr::eq(chain.base(), colors) => {
            export_parts_of_chain_with(chain, None, project.name, &options, progress)?
        }
        _ => {
            progress.at("mip chain", 0.0)?;
            export_parts_of_chain_with(&MipChain::new(colors.clone())?, None, project.name, &options, progress)?
        }
    };
    progress.at("samples", 0.0)?;
    let b = &mut parts.builder;
    let f64s = |v: &[DVec3]| -> Vec<u8> { v.iter().flat_map(|p| [p.x, p.y, p.z]).flat_map(f64::to_le_bytes).collect() };
    let positions = b.view(&f64s(mesh.positions()), Target::None);
    let normals = mesh.normals().map(|n| b.view(&f64s(n), Target::None));
    let faces: Vec<u8> = mesh.faces().iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
    let faces = b.view(&faces, Target::None);
    let res: Vec<u8> = colors.face_resolutions().iter().map(|r| r.log2()).collect();
    let res = b.view(&res, Target::None);
    let samples = sample_bytes(colors);
    let hash = fnv1a64(&samples);
    let samples = b.view(&samples, Target::None);
    let layout = parts.atlas.as_ref().ok_or_else(|| IoError::Export("the project export made no atlas".into()))?;
    let mut coords = Vec::with_capacity(mesh.face_count() * 3 * 5 * 4);
    for f in 0..mesh.face_count() {
        let page = layout.blocks()[layout.face(f).block as usize].page;
        for c in layout.face_coords(f) {
            for x in [c.scaled[0], c.scaled[1], c.offset[0], c.offset[1], page] {
                coords.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    let coords = b.view(&coords, Target::None);
    let layers = project.layers.map(|(stack, active)| crate::project_layers::write_layers(stack, active, b));
    let mut doc = json!({
        "version": if layers.is_some() { VERSION } else { 1 },
        "name": project.name,
        "vertexCount": mesh.vertex_count(),
        "faceCount": mesh.face_count(),
        "sampleCount": colors.sample_count(),
        "positions": positions,
        "faces": faces,
        "resolutions": res,
        "samples": samples,
        "samplesFnv1a": format!("{hash:016x}"),
        "atlas": { "level": 0, "padding": options.padding, "imageSize": parts.report.image_size, "coords": coords },
        "settings": {
            "baseColor": project.base_color.0,
            "adaptiveCap": project.adaptive_cap.map(Resolution::log2),
        },
    });
    if let Some(n) = normals {
        doc["normals"] = json!(n);
    }
    if let Some(l) = layers {
        doc["layers"] = l;
    }
    let root = &mut parts.json;
    root["extensions"] = json!({ EXTENSION: doc });
    let mut used: Vec<Value> = root["extensionsUsed"].as_array().cloned().unwrap_or_default();
    used.push(json!(EXTENSION));
    root["extensionsUsed"] = Value::Array(used);
    parts.builder.finish_json(&mut parts.json, None);
    write_glb(&parts.json, &parts.builder.bin)
}

/// Whether `bytes` are a project file (a GLB with the document extension).
pub fn is_project(bytes: &[u8]) -> bool {
    read_glb(bytes).is_ok_and(|g| g.json["extensions"][EXTENSION].is_object())
}

fn count(doc: &Value, key: &str) -> Result<usize, IoError> {
    doc[key].as_u64().and_then(|x| usize::try_from(x).ok()).ok_or_else(|| malformed(format!("no {key}")))
}

fn exact<'a>(bytes: &'a [u8], len: usize, what: &str) -> Result<&'a [u8], IoError> {
    if bytes.len() == len {
        Ok(bytes)
    } else {
        Err(malformed(format!("{what} has {} bytes, {len} expected", bytes.len())))
    }
}

/// Reads a project file back, exactly as it was written.
pub fn read_project(bytes: &[u8]) -> Result<Project, IoError> {
    let glb = read_glb(bytes)?;
    let doc = &glb.json["extensions"][EXTENSION];
    if !doc.is_object() {
        return Err(malformed(format!("a GLB without the {EXTENSION} extension (not a Meshcolor Studio project)")));
    }
    let version = doc["version"].as_u64().ok_or_else(|| malformed("no version"))?;
    if !(1..=VERSION).contains(&version) {
        return Err(IoError::Unsupported {
            format: FORMAT,
            detail: format!("document version {version} (this build reads version {VERSION})"),
        });
    }
    let vertex_count = count(doc, "vertexCount")?;
    let face_count = count(doc, "faceCount")?;
    let sample_count = count(doc, "sampleCount")?;
    let view = |key: &str| -> Result<&[u8], IoError> { glb.view(count(doc, key)?) };
    let f64s = |b: &[u8]| -> Vec<DVec3> {
        b.chunks_exact(24)
            .map(|c| {
                let x = |i: usize| f64::from_le_bytes(c[i * 8..i * 8 + 8].try_into().unwrap_or([0; 8]));
                DVec3::new(x(0), x(1), x(2))
            })
            .collect()
    };
    let len3 = vertex_count.checked_mul(24).ok_or_else(|| malformed("vertex count overflows"))?;
    let positions = f64s(exact(view("positions")?, len3, "positions")?);
    let normals = if doc["normals"].is_null() { None } else { Some(f64s(exact(view("normals")?, len3, "normals")?)) };
    let face_bytes =
        exact(view("faces")?, face_count.checked_mul(12).ok_or_else(|| malformed("face count overflows"))?, "faces")?;
    let faces: Vec<[u32; 3]> = face_bytes
        .chunks_exact(12)
        .map(|c| std::array::from_fn(|i| u32::from_le_bytes(c[i * 4..i * 4 + 4].try_into().unwrap_or([0; 4]))))
        .collect();
    let res = exact(view("resolutions")?, face_count, "resolutions")?
        .iter()
        .map(|&k| Resolution::from_log2(k))
        .collect::<Result<Vec<_>, _>>()?;
    let samples = exact(
        view("samples")?,
        sample_count.checked_mul(8).ok_or_else(|| malformed("sample count overflows"))?,
        "samples",
    )?;
    let hash = format!("{:016x}", fnv1a64(samples));
    if doc["samplesFnv1a"].as_str() != Some(hash.as_str()) {
        return Err(malformed(format!(
            "the samples' checksum is {hash}, the file says {} (the file is damaged)",
            doc["samplesFnv1a"]
        )));
    }
    let mesh = Arc::new(Mesh::with_normals(positions, normals, faces)?);
    let mut colors = MeshColors::with_resolutions(mesh.clone(), res, LinearRgba::ZERO)?;
    if colors.sample_count() != sample_count as u64 {
        return Err(malformed(format!(
            "{sample_count} samples stored, the resolutions need {}",
            colors.sample_count()
        )));
    }
    let mut at =
        samples.chunks_exact(8).map(|c| Rgba16(std::array::from_fn(|i| u16::from_le_bytes([c[i * 2], c[i * 2 + 1]]))));
    let mut fill = |dst: &mut [Rgba16]| {
        for d in dst {
            *d = at.next().unwrap_or_default();
        }
    };
    fill(colors.vertex_samples_mut());
    for e in 0..mesh.edge_count() {
        fill(colors.edge_samples_mut(e));
    }
    for f in 0..mesh.face_count() {
        fill(colors.face_samples_mut(f));
    }
    let settings = &doc["settings"];
    let base_color = settings["baseColor"]
        .as_array()
        .filter(|a| a.len() == 4)
        .map(|a| LinearRgba(std::array::from_fn(|i| a[i].as_f64().unwrap_or(0.0))))
        .filter(|c| c.is_finite())
        .unwrap_or(LinearRgba::new(0.8, 0.8, 0.8, 1.0));
    let adaptive_cap =
        settings["adaptiveCap"].as_u64().and_then(|k| u8::try_from(k).ok()).map(Resolution::from_log2).transpose()?;
    let name = doc["name"].as_str().unwrap_or("untitled").to_string();
    let layers = if version >= 2 && !doc["layers"].is_null() {
        let l = &doc["layers"];
        let samples = glb.view(count(l, "samples")?)?;
        Some(crate::project_layers::read_layers(l, samples, &mesh)?)
    } else {
        None
    };
    Ok(Project { colors, name, base_color, adaptive_cap, layers })
}
