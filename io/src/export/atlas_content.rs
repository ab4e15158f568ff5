//! The atlas export, step by step: plan the runtime layout, write the fallback pages (the
//! viewer atlas or the runtime level), the runtime levels (exact-filtering textures, extra
//! level images), then one primitive per page pair with its vertices split where the atlas
//! needs it.

use std::collections::HashMap;

use meshcolors::atlas::viewer::{ViewerAtlas, ViewerAtlasOptions};
use meshcolors::atlas::{Atlas, AtlasLayout, LevelTexture, TexelFormat};
use meshcolors::{MipChain, Rgba16};
use serde_json::json;

use super::draft::{GltfDraft, VertexStreams, material};
use super::images::{corner_uv, encode_png_rows, image_size, mip_bleed, texture_png};
use super::material::{MaterialSource, MaterialTextures, material_textures, merge_into};
use super::{
    ALIGN_LOG2, COORD_ATTRIBUTE, EXACT_FILTERING_EXTENSION, ExportLayout, ExportOptions, ExportReport, ExportedFile,
    LOD_ATTRIBUTE, ViewerReport, export_layout_options,
};
use crate::error::IoError;
use crate::progress::Progress;

/// An atlas error as an export error (a cancel stays a cancel).
fn export_error(e: meshcolors::AtlasError) -> IoError {
    match e {
        meshcolors::AtlasError::Cancelled => IoError::Cancelled,
        e => IoError::Export(e.to_string()),
    }
}

/// The fallback pages a standard viewer samples: per page its PNG, and per face its page and
/// corner texture coordinates; with the viewer layout, its atlas (without the pixels) and
/// how it was built, for the material's textures.
struct FallbackPages {
    pngs: Vec<Vec<u8>>,
    face_page: Vec<u32>,
    uvs: Vec<[[f32; 2]; 3]>,
    viewer: Option<(ViewerAtlas, ViewerAtlasOptions)>,
}

/// What the atlas export reads.
pub(super) struct AtlasInput<'a> {
    /// The base color's mip chain.
    pub chain: &'a MipChain<Rgba16>,
    /// The material planes, for a PBR export.
    pub material: Option<&'a MaterialSource<'a>>,
    /// The exported level.
    pub level: usize,
    /// The base of the file names.
    pub name: &'a str,
}

/// Everything the atlas export writes, into `draft`: the fallback pages, the material's
/// textures, the runtime levels the options ask for, and the primitives. Returns the runtime
/// layout.
pub(super) fn atlas_content(
    draft: &mut GltfDraft,
    input: &AtlasInput<'_>,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
    report: &mut ExportReport,
) -> Result<AtlasLayout, IoError> {
    let AtlasInput { chain, level, name, .. } = *input;
    if level >= chain.level_count() {
        return Err(IoError::Export(format!(
            "level {level} does not exist (the mesh colors have levels 0 ..= {})",
            chain.level_count() - 1
        )));
    }
    progress.at("atlas layout", 0.0)?;
    // The runtime layout: the project file's 4D coordinates, the extra level images,
    // the runtime export, and the size the export had before the viewer layout.
    let layout =
        Atlas::plan_layout(chain, export_layout_options(options), TexelFormat::Rgba32Float).map_err(export_error)?;
    report.runtime_image_size = image_size(&layout, level);
    report.runtime_texels = u64::from(report.runtime_image_size[0])
        * u64::from(report.runtime_image_size[1])
        * u64::from(layout.page_count());
    let (mut pages, texture) = match options.layout {
        ExportLayout::Viewer { .. } => (viewer_pages(chain, &layout, level, options, progress, report)?, None),
        ExportLayout::Runtime => {
            let (pages, texture) = runtime_pages(chain, &layout, level, progress, report)?;
            (pages, Some(texture))
        }
    };
    report.pages = u32::try_from(pages.pngs.len()).unwrap_or(u32::MAX);
    // The fallback pages' images and textures (sampler 0, with the viewer's mips).
    for (page, png) in std::mem::take(&mut pages.pngs).into_iter().enumerate() {
        draft.push_image(options.binary, format!("{name}_page{page}.png"), png);
        draft.textures.push(json!({ "source": page, "sampler": 0 }));
    }
    let streams = VertexStreams::of(chain.base());
    let material_pages = match (input.material, &pages.viewer) {
        (Some(_), _) if options.unlit => None,
        (Some(source), Some((atlas, viewer_options))) => {
            let frames: Vec<_> = (0..chain.base().mesh().face_count()).map(|f| layout.face(f).frame).collect();
            let normals: Vec<meshcolors::DVec3> =
                streams.normals.iter().map(|n| meshcolors::DVec3::from_array(n.map(f64::from))).collect();
            let textures = material_textures(
                draft,
                source,
                atlas,
                viewer_options,
                &frames,
                (level, name, options.binary),
                &normals,
                progress,
            )?;
            report.material = Some(textures.report.clone());
            Some(textures)
        }
        (Some(_), None) => {
            return Err(IoError::Export("the PBR material's textures need the viewer layout".into()));
        }
        (None, _) => None,
    };
    let exact = options.exact_filtering && level == 0;
    let level_textures =
        runtime_levels(draft, chain, &layout, texture.as_ref(), level, exact, name, options, progress)?;
    if exact {
        report.exact_levels = layout.level_count() as u32;
    }
    let groups = face_groups(&pages.face_page, exact.then_some(&layout));
    progress.at("vertices", 0.0)?;
    let corners = Corners {
        chain,
        layout: &layout,
        streams: &streams,
        uvs: &pages.uvs,
        spacing: exact.then(|| meshcolors::atlas::vertex_spacing(chain.base().mesh(), chain.base().face_resolutions())),
        tangents: material_pages.as_ref().and_then(|m| m.tangents.as_deref()),
    };
    for (material_index, ((page, rpage), faces)) in groups.iter().enumerate() {
        let mut m = material(&json!({ "baseColorTexture": { "index": page, "texCoord": 0 } }), options.unlit);
        if let Some(MaterialTextures { per_page, report, .. }) = &material_pages {
            merge_into(&mut m, &per_page[*page as usize], report);
        }
        draft.materials.push(m);
        let mut primitive = corners.primitive(draft, faces, material_index, report);
        if exact {
            // On the primitive, beside its attributes (a material extension would sit
            // beside KHR_materials_unlit, which glTF-Validator warns about).
            let sizes: Vec<[u32; 2]> = (0..layout.level_count()).map(|l| layout.level_size(l)).collect();
            primitive["extensions"] = json!({ EXACT_FILTERING_EXTENSION: {
                "levels": level_textures[*rpage as usize], "levelSizes": sizes
            } });
        }
        draft.primitives.push(primitive);
    }
    if exact {
        draft.extensions_used.push(EXACT_FILTERING_EXTENSION);
    }
    Ok(layout)
}

/// The viewer layout's pages: each face's atlas-bilinear field in its runtime frame (what our
/// renderer shows), built at `level` with the options' density and gutter.
fn viewer_pages(
    chain: &MipChain<Rgba16>,
    layout: &AtlasLayout,
    level: usize,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
    report: &mut ExportReport,
) -> Result<FallbackPages, IoError> {
    let ExportLayout::Viewer { texel_density, min_block_texels, gutter } = options.layout else {
        return Err(IoError::Export("the viewer pages need the viewer layout".into()));
    };
    let viewer_options = ViewerAtlasOptions {
        texel_density,
        min_block_texels,
        gutter,
        max_page_size: options.max_page_size,
        ..ViewerAtlasOptions::default()
    };
    let face_count = chain.base().mesh().face_count();
    let frames: Vec<_> = (0..face_count).map(|f| layout.face(f).frame).collect();
    let atlas = ViewerAtlas::build_matching_with(chain.level(level)?, &viewer_options, &frames, &mut |x| {
        progress.keep_going("viewer atlas", x)
    })
    .map_err(export_error)?;
    let page_count = atlas.page_sizes.len();
    let mut pngs = Vec::with_capacity(page_count);
    for (page, [w, h]) in atlas.page_sizes.iter().enumerate() {
        let stage = format!("texture page {} of {page_count}", page + 1);
        pngs.push(encode_png_rows(*w, *h, &atlas.pages[page], &mut |x| progress.at(&stage, x))?);
    }
    let face_page = atlas.face_page[..face_count].to_vec();
    #[expect(clippy::cast_possible_truncation, reason = "f32 texture coordinates")]
    let uvs = (0..face_count).map(|f| std::array::from_fn(|c| atlas.corner_uv(f, c).map(|x| x as f32))).collect();
    let page_sizes = atlas.page_sizes.clone();
    report.image_size = atlas.page_sizes[0];
    report.protected_levels = atlas.classes.iter().map(|c| c.class.protected_mips).min().unwrap_or(0);
    report.viewer = Some(ViewerReport {
        texels: atlas.texel_count(),
        page_sizes,
        classes: atlas.classes.clone(),
        texel_density: atlas.texel_density,
        paired_faces: atlas.paired_faces,
        clamped_texels: atlas.clamped_texels,
    });
    let mut layout_only = atlas;
    layout_only.pages = Vec::new();
    Ok(FallbackPages { pngs, face_page, uvs, viewer: Some((layout_only, viewer_options)) })
}

/// The runtime layout's own level `level` as the pages (only that level is filled), and its
/// texture for the runtime levels' step.
fn runtime_pages(
    chain: &MipChain<Rgba16>,
    layout: &AtlasLayout,
    level: usize,
    progress: &mut Progress<'_>,
    report: &mut ExportReport,
) -> Result<(FallbackPages, LevelTexture), IoError> {
    let tex = Atlas::level_texture(chain, layout, TexelFormat::Rgba32Float, level).map_err(export_error)?;
    report.image_size = image_size(layout, level);
    report.bleed = mip_bleed(layout, level, ALIGN_LOG2);
    report.protected_levels =
        u32::try_from(report.bleed.iter().skip(1).take_while(|&&w| w == 0.0).count()).unwrap_or(0);
    let mut pngs = Vec::new();
    for page in 0..layout.page_count() {
        let stage = format!("texture page {} of {}", page + 1, layout.page_count());
        pngs.push(texture_png(&tex, report.image_size, TexelFormat::Rgba32Float, page, &stage, progress)?);
    }
    let face_count = chain.base().mesh().face_count();
    let face_page = (0..face_count).map(|f| layout.blocks()[layout.face(f).block as usize].page).collect();
    let uvs = (0..face_count).map(|f| std::array::from_fn(|c| corner_uv(layout, f, c, level))).collect();
    Ok((FallbackPages { pngs, face_page, uvs, viewer: None }, tex))
}

/// Every runtime level's pages, filled once for both uses: the exact-filtering textures
/// (sampler 1: bilinear, no mips; when `exact`) and the extra level images (when the options
/// ask for all levels). `texture` is level `level` where it is filled already. Returns, per
/// runtime page, the texture index of each level (empty without `exact`).
#[expect(clippy::too_many_arguments, reason = "one step of the export, called once")]
fn runtime_levels(
    draft: &mut GltfDraft,
    chain: &MipChain<Rgba16>,
    layout: &AtlasLayout,
    texture: Option<&LevelTexture>,
    level: usize,
    exact: bool,
    name: &str,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<Vec<Vec<usize>>, IoError> {
    let mut level_textures: Vec<Vec<usize>> = Vec::new(); // per runtime page, per level
    if exact {
        level_textures = vec![Vec::new(); layout.page_count() as usize];
    }
    if !exact && !options.all_levels {
        return Ok(level_textures);
    }
    for l in 0..layout.level_count() {
        #[expect(clippy::cast_precision_loss, reason = "a fraction")]
        progress.at("runtime levels", l as f64 / layout.level_count() as f64)?;
        let filled = match texture {
            Some(_) if l == level => None,
            _ => Some(Atlas::level_texture(chain, layout, TexelFormat::Rgba32Float, l).map_err(export_error)?),
        };
        let tex = filled.as_ref().or(texture).ok_or_else(|| IoError::Export("no level texture".into()))?;
        for page in 0..layout.page_count() {
            if exact {
                let stage = format!("exact-filtering level {l}, page {}", page + 1);
                let png = texture_png(tex, layout.level_size(l), TexelFormat::Rgba32Float, page, &stage, progress)?;
                let source = draft.images.len();
                draft.push_image(options.binary, format!("{name}_exact_level{l}_page{page}.png"), png);
                level_textures[page as usize].push(draft.textures.len());
                draft.textures.push(json!({ "source": source, "sampler": 1 }));
            }
            if options.all_levels {
                let stage = format!("level {l} image, page {}", page + 1);
                let bytes = texture_png(tex, image_size(layout, l), TexelFormat::Rgba32Float, page, &stage, progress)?;
                draft.extra.push(ExportedFile { name: format!("{name}_level{l}_page{page}.png"), bytes });
            }
        }
    }
    Ok(level_textures)
}

/// The faces of each primitive, in the order first met: one per (fallback page, runtime
/// page) in use; the runtime page counts only with exact filtering (`exact_layout`).
fn face_groups(face_page: &[u32], exact_layout: Option<&AtlasLayout>) -> Vec<((u32, u32), Vec<usize>)> {
    let mut groups: Vec<((u32, u32), Vec<usize>)> = Vec::new();
    let mut group_of: HashMap<(u32, u32), usize> = HashMap::new();
    for (f, &page) in face_page.iter().enumerate() {
        let runtime_page = exact_layout.map_or(0, |layout| layout.blocks()[layout.face(f).block as usize].page);
        let key = (page, runtime_page);
        let g = *group_of.entry(key).or_insert_with(|| {
            groups.push((key, Vec::new()));
            groups.len() - 1
        });
        groups[g].1.push(f);
    }
    groups
}

/// What a primitive's face corners are made of.
struct Corners<'a> {
    chain: &'a MipChain<Rgba16>,
    layout: &'a AtlasLayout,
    streams: &'a VertexStreams,
    /// Per face, its corners' fallback texture coordinates.
    uvs: &'a [[[f32; 2]; 3]],
    /// Per vertex, its sample spacing: present with exact filtering, which adds the 4D
    /// coordinate and the level-of-detail attribute.
    spacing: Option<Vec<f32>>,
    /// Per face and corner, the tangent: present with a normal texture, which adds `TANGENT`.
    tangents: Option<&'a [[[f32; 4]; 3]]>,
}

impl Corners<'_> {
    /// One primitive over `faces` with material `material_index`: a vertex per distinct
    /// (vertex, texture coordinate), and with exact filtering or tangents one per face corner.
    fn primitive(
        &self,
        draft: &mut GltfDraft,
        faces: &[usize],
        material_index: usize,
        report: &mut ExportReport,
    ) -> serde_json::Value {
        let (mesh, layout) = (self.chain.base().mesh(), self.layout);
        let exact = self.spacing.is_some();
        let per_corner = exact || self.tangents.is_some();
        type Key = (u32, [u32; 2], [u32; 4], u8, u32);
        let mut key_to_vertex: HashMap<Key, u32> = HashMap::new();
        let (mut p, mut n, mut t, mut idx) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let (mut c4, mut lod, mut tan) = (Vec::new(), Vec::new(), Vec::new());
        for &f in faces {
            let face = mesh.faces()[f];
            let class = layout.blocks()[layout.face(f).block as usize].log2;
            let coords = layout.face_coords(f);
            for (corner, &v) in face.iter().enumerate() {
                let uv = self.uvs[f][corner];
                let c = coords[corner];
                let coord = if exact { [c.scaled[0], c.scaled[1], c.offset[0], c.offset[1]] } else { [0; 4] };
                // With the extension every face corner is its own vertex (its corner index
                // and the face's spacing are per face), and so with tangents (per face).
                #[expect(clippy::cast_possible_truncation, reason = "face index")]
                let owner = if per_corner { f as u32 } else { u32::MAX };
                let key = (v, [uv[0].to_bits(), uv[1].to_bits()], coord, if exact { class } else { 0 }, owner);
                let i = *key_to_vertex.entry(key).or_insert_with(|| {
                    p.push(self.streams.positions[v as usize]);
                    n.push(self.streams.normals[v as usize]);
                    t.push(uv);
                    if let Some(tangents) = self.tangents {
                        tan.push(tangents[f][corner]);
                    }
                    if let Some(spacing) = &self.spacing {
                        #[expect(clippy::cast_precision_loss, reason = "texel coordinates < 2^24, exact in f32")]
                        c4.push(coord.map(|x| x as f32));
                        #[expect(clippy::cast_precision_loss, reason = "corner 0..3")]
                        lod.push([
                            f32::from(class),
                            spacing[v as usize],
                            meshcolors::atlas::face_spacing_attribute(mesh, self.chain.base().face_resolutions(), f),
                            corner as f32,
                        ]);
                    }
                    u32::try_from(p.len() - 1).unwrap_or(u32::MAX)
                });
                idx.push(i);
            }
        }
        report.vertices += p.len();
        let b = &mut draft.b;
        let pos = b.vec_f32(&p, true);
        let nor = b.vec_f32(&n, false);
        let tex = b.vec_f32(&t, false);
        let ind = b.indices(&idx);
        let mut attributes = json!({ "POSITION": pos, "NORMAL": nor, "TEXCOORD_0": tex });
        if self.tangents.is_some() {
            attributes["TANGENT"] = json!(b.vec_f32(&tan, false));
        }
        if exact {
            attributes[COORD_ATTRIBUTE] = json!(b.vec_f32(&c4, false));
            attributes[LOD_ATTRIBUTE] = json!(b.vec_f32(&lod, false));
        }
        json!({ "attributes": attributes, "indices": ind, "material": material_index, "mode": 4 })
    }
}
