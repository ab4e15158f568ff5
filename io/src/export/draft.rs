//! The glTF being written: the buffer builder and the arrays of the JSON root (materials,
//! primitives, textures, images), filled by the export's steps in order, then closed into
//! [`ExportParts`]. Also the mesh-only primitive (plain mesh, vertex colors).

use meshcolors::atlas::AtlasLayout;
use meshcolors::{ColorStorage as _, MeshColors, Rgba16};
use serde_json::{Value, json};

use super::{ExportContent, ExportOptions, ExportParts, ExportReport, ExportedFile};
use crate::glb::GltfBuilder;

/// A glTF under construction. The order of the builder's calls is the order of the bytes in
/// its buffer, so the steps that fill it run in a fixed order.
#[derive(Debug, Default)]
pub(super) struct GltfDraft {
    /// The buffer and its views and accessors.
    pub b: GltfBuilder,
    /// `materials`.
    pub materials: Vec<Value>,
    /// The mesh's `primitives`.
    pub primitives: Vec<Value>,
    /// `textures`.
    pub textures: Vec<Value>,
    /// `images`.
    pub images: Vec<Value>,
    /// Image files beside a `.gltf` (empty for GLB, whose images are in the buffer).
    pub image_files: Vec<ExportedFile>,
    /// Extra level images (not referenced by the glTF).
    pub extra: Vec<ExportedFile>,
    /// `extensionsUsed`.
    pub extensions_used: Vec<&'static str>,
}

/// A material: no metal, fully rough, single-sided, with `base` merged into its
/// `pbrMetallicRoughness`, and `KHR_materials_unlit` where `unlit`.
pub(super) fn material(base: &Value, unlit: bool) -> Value {
    let mut m =
        json!({ "pbrMetallicRoughness": { "metallicFactor": 0.0, "roughnessFactor": 1.0 }, "doubleSided": false });
    for (k, v) in base.as_object().into_iter().flatten() {
        m["pbrMetallicRoughness"][k] = v.clone();
    }
    if unlit {
        m["extensions"] = json!({ "KHR_materials_unlit": {} });
    }
    m
}

impl GltfDraft {
    /// Adds a PNG as a glTF image: into the buffer (GLB) or as a file beside the `.gltf`.
    pub fn push_image(&mut self, binary: bool, image_name: String, png: Vec<u8>) {
        if binary {
            let view = self.b.view(&png, crate::glb::Target::None);
            self.images.push(json!({ "bufferView": view, "mimeType": "image/png", "name": image_name }));
        } else {
            self.images.push(json!({ "uri": image_name, "name": image_name }));
            self.image_files.push(ExportedFile { name: image_name, bytes: png });
        }
    }

    /// The JSON root of one node and one mesh named `name`, and the parts around it.
    pub fn finish(self, name: &str, atlas: Option<AtlasLayout>, report: ExportReport) -> ExportParts {
        let mut root = json!({
            "asset": { "version": "2.0", "generator": concat!("Meshcolor Studio ", env!("CARGO_PKG_VERSION")) },
            "scene": 0,
            "scenes": [{ "nodes": [0] }],
            "nodes": [{ "mesh": 0, "name": name }],
            "meshes": [{ "primitives": self.primitives, "name": name }],
            "materials": self.materials,
        });
        if !self.textures.is_empty() {
            root["textures"] = json!(self.textures);
            root["images"] = json!(self.images);
            root["samplers"] = json!([
                { "magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071 },
                { "magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071 }
            ]);
        }
        if !self.extensions_used.is_empty() {
            root["extensionsUsed"] = json!(self.extensions_used);
        }
        ExportParts { json: root, builder: self.b, images: self.image_files, extra: self.extra, atlas, report }
    }
}

/// The mesh's vertex positions and unit normals in f32 (the file's normals, else the
/// area-weighted vertex normals; a zero normal becomes +Y).
#[derive(Debug)]
pub(super) struct VertexStreams {
    /// Per vertex.
    pub positions: Vec<[f32; 3]>,
    /// Per vertex, unit length.
    pub normals: Vec<[f32; 3]>,
}

impl VertexStreams {
    /// The streams of `colors`'s mesh.
    pub fn of(colors: &MeshColors<Rgba16>) -> Self {
        let mesh = colors.mesh();
        let normals: Vec<[f32; 3]> = mesh
            .normals()
            .map_or_else(|| mesh.vertex_normals(), <[_]>::to_vec)
            .iter()
            .map(|n| {
                let n = if n.length_squared() > 0.0 { n.normalize() } else { meshcolors::DVec3::Y };
                #[expect(clippy::cast_possible_truncation, reason = "f32 vertex data")]
                let v = [n.x as f32, n.y as f32, n.z as f32];
                v
            })
            .collect();
        #[expect(clippy::cast_possible_truncation, reason = "f32 vertex data")]
        let positions: Vec<[f32; 3]> = mesh.positions().iter().map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect();
        Self { positions, normals }
    }
}

/// The plain mesh or the vertex-colors export: one primitive over the shared vertices, with
/// `COLOR_0` (linear, clamped to [0, 1]) for vertex colors.
pub(super) fn mesh_primitive(
    draft: &mut GltfDraft,
    colors: &MeshColors<Rgba16>,
    streams: &VertexStreams,
    options: &ExportOptions,
    report: &mut ExportReport,
) {
    let b = &mut draft.b;
    let pos = b.vec_f32(&streams.positions, true);
    let nor = b.vec_f32(&streams.normals, false);
    let mut attributes = json!({ "POSITION": pos, "NORMAL": nor });
    if options.content == ExportContent::VertexColors {
        #[expect(clippy::cast_possible_truncation, reason = "f32 vertex data")]
        let vc: Vec<[f32; 4]> =
            colors.vertex_samples().iter().map(|s| s.to_linear().0.map(|x| x.clamp(0.0, 1.0) as f32)).collect();
        attributes["COLOR_0"] = json!(b.vec_f32(&vc, false));
    }
    let idx: Vec<u32> = colors.mesh().faces().iter().flatten().copied().collect();
    let ind = b.indices(&idx);
    draft.materials.push(material(&json!({}), options.unlit && options.content == ExportContent::VertexColors));
    draft.primitives.push(json!({ "attributes": attributes, "indices": ind, "material": 0, "mode": 4 }));
    report.vertices = streams.positions.len();
}
