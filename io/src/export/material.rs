//! The glTF PBR textures of a layered document: its material planes as viewer atlases in the
//! base color's layout (`io/docs/export.md`, "PBR material").
//!
//! * `metallicRoughnessTexture`: green roughness, blue metallic (linear; red and alpha 255);
//! * `emissiveTexture`: the emitted color (sRGB), `emissiveFactor` 1;
//! * `normalTexture`: the tangent-space normal baked from height
//!   ([`meshcolors::atlas::viewer::NormalBake`]), with a `TANGENT` per face corner.
//!
//! A plane that is the same everywhere becomes factors instead of a texture (no emission: no
//! emissive at all; a flat height: no normal texture and no tangents).

use meshcolors::AtlasFrame;
use meshcolors::atlas::viewer::{NormalBake, ViewerAtlas, ViewerAtlasOptions, ViewerTexels};
use meshcolors::layers::{MaterialPlanes, Plane};
use meshcolors::{ColorStorage as _, DVec3, LinearRgba, MeshColors, Rgba16};
use serde_json::{Value, json};

use super::draft::GltfDraft;
use super::images::encode_png_rows;
use crate::error::IoError;
use crate::progress::Progress;

/// What a PBR export reads besides the base color: the document's material planes and how
/// deep its height bumps.
#[derive(Debug, Clone, Copy)]
pub struct MaterialSource<'a> {
    /// The composite of the material channels (the document's resolutions).
    pub planes: &'a MaterialPlanes,
    /// World displacement per unit of height ([`meshcolors::layers::bump_depth`]).
    pub bump_depth: f64,
}

/// Which PBR textures an export wrote and the factors that stand for the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialReport {
    /// `"metallicRoughness"`, `"emissive"`, `"normal"`: the textures written, in that order.
    pub textures: Vec<&'static str>,
    /// Roughness and metallic factors (1 with a texture).
    pub factors: [f64; 2],
    /// The emissive factor (1 with a texture, 0 without emission).
    pub emissive_factor: [f64; 3],
    /// The bump depth the normal texture was baked with.
    pub bump_depth: f64,
}

/// The material's part of the glTF, per fallback page: what to merge into each material.
#[derive(Debug)]
pub(super) struct MaterialTextures {
    /// Per page, the JSON merged into that page's material.
    pub per_page: Vec<Value>,
    /// Per face and corner, the tangent (only with a normal texture).
    pub tangents: Option<Vec<[[f32; 4]; 3]>>,
    /// Figures.
    pub report: MaterialReport,
}

/// Every stored sample of `colors`: vertices, edges, face interiors.
fn samples(colors: &MeshColors<Rgba16>) -> impl Iterator<Item = &Rgba16> {
    let mesh = colors.mesh();
    colors
        .vertex_samples()
        .iter()
        .chain((0..mesh.edges().len()).flat_map(|e| colors.edge_samples(e)))
        .chain((0..mesh.face_count()).flat_map(|f| colors.face_samples(f)))
}

/// Which of red, green and blue have the same value at every stored sample of `colors`
/// (alpha is not looked at: the material plane's holds the mask view's mask), and the first
/// sample's value (`None` without samples), in one pass.
fn constant_channels(colors: &MeshColors<Rgba16>) -> ([bool; 3], Option<LinearRgba>) {
    let mut all = samples(colors);
    let Some(&first) = all.next() else { return ([true; 3], None) };
    let mut same = [true; 3];
    for s in all {
        for (c, same) in same.iter_mut().enumerate() {
            *same &= s.0[c] == first.0[c];
        }
        if same == [false; 3] {
            break;
        }
    }
    (same, Some(first.to_linear()))
}

/// Builds the PBR textures of `source` at `level` in the layout of `base` (the base color's
/// viewer atlas, built with `viewer_options` and `frames`), pushes their images and textures
/// into `draft`, and returns what each page's material merges in. `normals` are the exported
/// vertex normals.
#[expect(clippy::too_many_arguments, reason = "one step of the export, called once")]
pub(super) fn material_textures(
    draft: &mut GltfDraft,
    source: &MaterialSource<'_>,
    base: &ViewerAtlas,
    viewer_options: &ViewerAtlasOptions,
    frames: &[AtlasFrame],
    (level, name, binary): (usize, &str, bool),
    normals: &[DVec3],
    progress: &mut Progress<'_>,
) -> Result<MaterialTextures, IoError> {
    let material = source.planes.chain(Plane::Material).level(level)?;
    let emissive = source.planes.chain(Plane::Emissive).level(level)?;
    let pages = base.page_sizes.len();
    let mut per_page = vec![json!({}); pages];
    let mut report = MaterialReport {
        textures: Vec::new(),
        factors: [1.0, 1.0],
        emissive_factor: [0.0; 3],
        bump_depth: source.bump_depth,
    };
    let (material_same, material_first) = constant_channels(material);
    let build = |colors: &MeshColors<Rgba16>, texels: ViewerTexels<'_>, stage: &str, progress: &mut Progress<'_>| {
        let atlas = ViewerAtlas::build_matching_texels(colors, viewer_options, frames, texels, &mut |x| {
            progress.keep_going(stage, x)
        })
        .map_err(|e| match e {
            meshcolors::AtlasError::Cancelled => IoError::Cancelled,
            e => IoError::Export(e.to_string()),
        })?;
        if atlas.corner_texels != base.corner_texels || atlas.page_sizes != base.page_sizes {
            return Err(IoError::Export(format!("the {stage} took another layout than the base color")));
        }
        Ok(atlas)
    };
    // Each texture's pages, then the JSON that names them.
    let mut write = |draft: &mut GltfDraft,
                     atlas: &ViewerAtlas,
                     kind: &'static str,
                     swizzle: &dyn Fn([u8; 4]) -> [u8; 4],
                     progress: &mut Progress<'_>|
     -> Result<Vec<usize>, IoError> {
        let mut indices = Vec::with_capacity(pages);
        for (page, [w, h]) in atlas.page_sizes.iter().enumerate() {
            let rgba: Vec<u8> =
                atlas.pages[page].chunks_exact(4).flat_map(|t| swizzle([t[0], t[1], t[2], t[3]])).collect();
            let stage = format!("{kind} texture, page {} of {pages}", page + 1);
            let png = encode_png_rows(*w, *h, &rgba, &mut |x| progress.at(&stage, x))?;
            let source = draft.images.len();
            draft.push_image(binary, format!("{name}_{kind}_page{page}.png"), png);
            indices.push(draft.textures.len());
            draft.textures.push(json!({ "source": source, "sampler": 0 }));
        }
        report.textures.push(kind);
        Ok(indices)
    };
    match material_first.filter(|_| material_same[0] && material_same[1]) {
        Some(c) => report.factors = [c.0[0].clamp(0.0, 1.0), c.0[1].clamp(0.0, 1.0)],
        None => {
            let atlas = build(material, ViewerTexels::Linear, "metallic-roughness texture", progress)?;
            // glTF: green roughness, blue metallic; red (occlusion, unused) and alpha 255.
            let indices = write(draft, &atlas, "metallicRoughness", &|[r, g, _, _]| [255, r, g, 255], progress)?;
            for (page, index) in indices.into_iter().enumerate() {
                per_page[page]["metallicRoughnessTexture"] = json!({ "index": index, "texCoord": 0 });
            }
        }
    }
    let (emissive_same, emissive_first) = constant_channels(emissive);
    match emissive_first.filter(|_| emissive_same == [true; 3]) {
        Some(c) => report.emissive_factor = [0, 1, 2].map(|i| c.0[i].clamp(0.0, 1.0)),
        None => {
            let atlas = build(emissive, ViewerTexels::Srgb, "emissive texture", progress)?;
            let indices = write(draft, &atlas, "emissive", &|[r, g, b, _]| [r, g, b, 255], progress)?;
            for (page, index) in indices.into_iter().enumerate() {
                per_page[page]["emissiveTexture"] = json!({ "index": index, "texCoord": 0 });
            }
            report.emissive_factor = [1.0; 3];
        }
    }
    let flat = material_same[2];
    let mut tangents = None;
    if !flat {
        let bake = NormalBake { normals, channel: 2, depth: source.bump_depth };
        let atlas = build(material, ViewerTexels::Normals(bake), "normal texture", progress)?;
        let indices = write(draft, &atlas, "normal", &|t| t, progress)?;
        for (page, index) in indices.into_iter().enumerate() {
            per_page[page]["normalTexture"] = json!({ "index": index, "texCoord": 0 });
        }
        #[expect(clippy::cast_possible_truncation, reason = "f32 vertex data")]
        let t =
            atlas.corner_tangents(material.mesh(), normals).iter().map(|f| f.map(|c| c.map(|x| x as f32))).collect();
        tangents = Some(t);
    }
    Ok(MaterialTextures { per_page, tangents, report })
}

/// Merges a page's material JSON from [`material_textures`] and the factors into `m`.
pub(super) fn merge_into(m: &mut Value, page: &Value, report: &MaterialReport) {
    let pbr = &mut m["pbrMetallicRoughness"];
    pbr["roughnessFactor"] = json!(report.factors[0]);
    pbr["metallicFactor"] = json!(report.factors[1]);
    if let Some(t) = page.get("metallicRoughnessTexture") {
        pbr["metallicRoughnessTexture"] = t.clone();
    }
    for key in ["emissiveTexture", "normalTexture"] {
        if let Some(t) = page.get(key) {
            m[key] = t.clone();
        }
    }
    if report.emissive_factor != [0.0; 3] {
        m["emissiveFactor"] = json!(report.emissive_factor);
    }
}
