//! Export for standard viewers: the hardware-filtered atlas as sRGB PNG base-color textures
//! and a glTF 2.0 mesh with `TEXCOORD_0` per face corner (vertices split where the atlas
//! needs it), or vertex colors only, or the plain mesh.
//!
//! ## What a viewer does with the atlas
//!
//! A viewer samples the exported level with its own bilinear filter, which at the face
//! corners' texel-centre coordinates reproduces the mesh colors' linear interpolation (the
//! method of the atlas). Its own mipmaps are 2×2 box averages of that image; at viewer
//! mip `m` a bilinear footprint reaches `~1.5 · 2^m` texels past a face's corner, so gutter
//! texels (copies of the block's edge) keep other blocks out for the first few mips.
//! [`mip_bleed`] measures, for a layout, the largest weight a viewer's mip `m` gives to
//! texels outside a face's own padded block; [`ExportReport::protected_levels`] is the number
//! of viewer mips (after level 0) with no such weight anywhere. Image sizes are rounded up
//! to a multiple of `2^ALIGN_LOG2` so that the viewer's box mips stay aligned with the atlas.

use std::collections::HashMap;

use meshcolors::atlas::viewer::{ViewerAtlas, ViewerAtlasOptions, ViewerGutter, ViewerPageClass, encode_srgb8};
use meshcolors::atlas::{Atlas, AtlasLayout, AtlasLimits, LayoutOptions, LevelTexture, TexelFormat};
use meshcolors::{ColorStorage as _, MeshColors, MipChain, Rgba16};
use serde_json::{Value, json};

use crate::error::IoError;
use crate::glb::{GltfBuilder, write_glb};
use crate::progress::Progress;

/// Exported image sizes are multiples of `2^ALIGN_LOG2`.
pub const ALIGN_LOG2: u32 = 6;

/// The default gutter of exported atlases (see [`mip_bleed`] and the closing measurement in
/// `io/docs/export.md`).
pub const DEFAULT_EXPORT_PADDING: u32 = 2;

/// What the exported mesh carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportContent {
    /// The atlas at this mip level (0: the finest) as a base-color texture.
    Atlas {
        /// The exported level.
        level: usize,
    },
    /// Vertex colors only (`COLOR_0`, clamped to [0, 1]).
    VertexColors,
    /// Geometry only.
    PlainMesh,
}

/// How the exported base-color texture is laid out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExportLayout {
    /// For other viewers (the default): aligned blocks, gutters that continue the surface,
    /// small faces at an export resolution ([`meshcolors::atlas::viewer`]).
    Viewer {
        /// Samples per world unit along a small face's longest edge (`None`: from the mesh).
        texel_density: Option<f64>,
        /// Width of a block at its last protected viewer mip (a power of two).
        min_block_texels: u32,
        /// What the gutters hold.
        gutter: ViewerGutter,
    },
    /// One level of the runtime atlas, as our renderer uses it, with `padding` texels of
    /// gutter copying the block's edge (the export before the viewer layout).
    Runtime,
}

impl ExportLayout {
    /// The viewer layout with the default density choice and blocks 4 texels wide at their
    /// last protected mip.
    pub const VIEWER: Self = Self::Viewer { texel_density: None, min_block_texels: 4, gutter: ViewerGutter::Extended };
}

/// Options of [`export_gltf`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportOptions {
    /// What the mesh carries.
    pub content: ExportContent,
    /// How the base-color texture is laid out.
    pub layout: ExportLayout,
    /// Gutter texels around every block of the runtime atlas (the runtime layout's export, the
    /// extra level images and the project file's 4D coordinates).
    pub padding: u32,
    /// Largest exported image side.
    pub max_page_size: u32,
    /// Also write every runtime atlas level as a PNG (`NAME_level{l}_page{p}.png`).
    pub all_levels: bool,
    /// One `.glb` (true) or `.gltf` + `.bin` + PNG files (false).
    pub binary: bool,
    /// Mark the material `KHR_materials_unlit` (the painted color as is, without lighting).
    pub unlit: bool,
    /// Add [`EXACT_FILTERING_EXTENSION`] (level 0 exports only): every runtime atlas level and
    /// the 4D coordinates, for a client that filters as our renderer does.
    pub exact_filtering: bool,
}

impl Default for ExportOptions {
    fn default() -> Self {
        Self {
            content: ExportContent::Atlas { level: 0 },
            layout: ExportLayout::VIEWER,
            padding: DEFAULT_EXPORT_PADDING,
            max_page_size: 8192,
            all_levels: false,
            binary: true,
            unlit: false,
            exact_filtering: true,
        }
    }
}

/// One written file: a name (relative to the main file's folder) and its bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportedFile {
    /// File name.
    pub name: String,
    /// Contents.
    pub bytes: Vec<u8>,
}

/// What an export made.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportReport {
    /// Atlas pages (one material and primitive each); 0 without an atlas.
    pub pages: u32,
    /// Exported image size (of the first page).
    pub image_size: [u32; 2],
    /// Vertices written (after splitting per atlas coordinate).
    pub vertices: usize,
    /// Viewer mip levels after level 0 that take no texel from outside a face's block, for
    /// every face.
    pub protected_levels: u32,
    /// Runtime layout only: per viewer mip `m = 0 ..= ALIGN_LOG2`, the largest foreign weight
    /// at a face corner.
    pub bleed: Vec<f64>,
    /// Viewer layout only: its classes and sizes.
    pub viewer: Option<ViewerReport>,
    /// The size of the runtime layout's image at the exported level (what the export was
    /// before the viewer layout, with the same padding), and its texels over all pages.
    pub runtime_image_size: [u32; 2],
    /// Texels of the runtime layout's images over all pages.
    pub runtime_texels: u64,
    /// Runtime atlas levels carried by [`EXACT_FILTERING_EXTENSION`] (0: none).
    pub exact_levels: u32,
}

/// What the viewer layout made.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewerReport {
    /// Per page and class: block geometry, protected viewer mips, counts.
    pub classes: Vec<ViewerPageClass>,
    /// Every page's size.
    pub page_sizes: Vec<[u32; 2]>,
    /// Texels over all pages.
    pub texels: u64,
    /// The density that chose the small faces' export resolution (samples per world unit).
    pub texel_density: f64,
    /// Faces sharing a block with a partner.
    pub paired_faces: usize,
    /// Extrapolated texels clamped to [0, 1].
    pub clamped_texels: usize,
}

impl ViewerReport {
    /// One line per page and class, for people.
    pub fn lines(&self) -> Vec<String> {
        self.classes
            .iter()
            .map(|c| {
                let [w, h] = self.page_sizes[c.page as usize];
                format!(
                    "page {} ({w} x {h}): R = {:>2}: {:>7} faces in {:>7} blocks of {:>3}² (gutter {} + {}), viewer mips 1..={} protected",
                    c.page,
                    c.class.resolution,
                    c.faces,
                    c.blocks,
                    c.class.side,
                    c.class.gutter_before,
                    c.class.gutter_after,
                    c.class.protected_mips
                )
            })
            .collect()
    }
}

/// The export: the main file first, then images and buffers it refers to (empty for GLB),
/// then the extra level images.
#[derive(Debug, Clone, PartialEq)]
pub struct Export {
    /// Files to write.
    pub files: Vec<ExportedFile>,
    /// Figures.
    pub report: ExportReport,
}

/// The atlas an export uses: level count of the chain, no spare blocks, pairing, `padding`.
pub fn export_atlas(chain: &MipChain<Rgba16>, options: &ExportOptions) -> Result<Atlas, IoError> {
    Atlas::build(chain, export_layout_options(options), TexelFormat::Rgba32Float)
        .map_err(|e| IoError::Export(e.to_string()))
}

/// The layout options of an export.
fn export_layout_options(options: &ExportOptions) -> LayoutOptions {
    LayoutOptions {
        limits: AtlasLimits { max_page_size: options.max_page_size, max_pages: 4096, max_bytes: 16 << 30 },
        padding: options.padding,
        pairing: true,
        min_page_width: 0,
        // The PNG is 8-bit: keep extrapolated texels in range where a diagonal choice can.
        keep_c3_in_range: Some(true),
    }
}

/// The vendor extension that carries what exact filtering needs (see `io/docs/export.md`):
/// on a primitive, `levels` (a texture per runtime atlas level, finest first, sampler without
/// mips) and `levelSizes`, and the primitive's attributes below.
pub const EXACT_FILTERING_EXTENSION: &str = "MESHCOLOR_filtered_atlas";

/// Per vertex: the 4D atlas coordinate `(scaled.x, scaled.y, offset.x, offset.y)` in texel-
/// centre units: at level `l` the texel position is `scaled / 2^min(l, k) + offset`.
pub const COORD_ATTRIBUTE: &str = "_MESHCOLOR_COORD";

/// Per vertex (VEC4): the face's class `k` (`R = 2^k`), the vertex's world-space sample
/// spacing at level 0 (the consistent level of detail divides the pixel footprint by it), the
/// face's own sample spacing (which the level moves to inside the face) and the vertex's corner
/// of the face (0, 1, 2: the barycentric weights, interpolated). With the extension, vertices
/// are split per face corner.
pub const LOD_ATTRIBUTE: &str = "_MESHCOLOR_LOD";

/// Adds a PNG as a glTF image: into the buffer (GLB) or as a file beside the `.gltf`.
fn push_image(
    b: &mut GltfBuilder,
    images: &mut Vec<Value>,
    files: &mut Vec<ExportedFile>,
    binary: bool,
    image_name: String,
    png: Vec<u8>,
) {
    if binary {
        let view = b.view(&png, crate::glb::Target::None);
        images.push(json!({ "bufferView": view, "mimeType": "image/png", "name": image_name }));
    } else {
        images.push(json!({ "uri": image_name, "name": image_name }));
        files.push(ExportedFile { name: image_name, bytes: png });
    }
}

/// The image size of `level` rounded up to a multiple of `2^ALIGN_LOG2`.
pub fn image_size(layout: &AtlasLayout, level: usize) -> [u32; 2] {
    let align = 1u32 << ALIGN_LOG2;
    layout.level_size(level).map(|s| s.div_ceil(align) * align)
}

/// One face corner's exported texture coordinate at `level`: `(x + 0.5) / width`.
pub fn corner_uv(layout: &AtlasLayout, face: usize, corner: usize, level: usize) -> [f32; 2] {
    let size = image_size(layout, level);
    let l_eff = u32::try_from(level).unwrap_or(u32::MAX).min(layout.face_max_level(face));
    let c = layout.face_coords(face)[corner].at_level(l_eff);
    #[expect(clippy::cast_possible_truncation, reason = "texel coordinates < 2^24")]
    let uv =
        [((f64::from(c[0]) + 0.5) / f64::from(size[0])) as f32, ((f64::from(c[1]) + 0.5) / f64::from(size[1])) as f32];
    uv
}

/// The largest weight a viewer's box mip `m` (bilinear, 2×2-box pyramid of `level`'s image)
/// gives to texels outside a face's padded block, over every face corner, for
/// `m = 0 ..= max_m`.
pub fn mip_bleed(layout: &AtlasLayout, level: usize, max_m: u32) -> Vec<f64> {
    (0..=max_m)
        .map(|m| (0..layout.face_count()).map(|f| corner_bleed(layout, level, f, m)).fold(0.0, f64::max))
        .collect()
}

/// The largest weight that a bilinear lookup at viewer mip `m` at one of `face`'s corners
/// gives to texels outside the face's padded block. An upper bound where the lookup would
/// reach past the image's edge (a clamp-to-edge sampler reads the edge texel instead).
pub fn corner_bleed(layout: &AtlasLayout, level: usize, face: usize, m: u32) -> f64 {
    let cell = f64::from(1u32 << m);
    let block = layout.face(face).block as usize;
    let [bx, by, bs] = layout.block_rect(block, level);
    let l_eff = u32::try_from(level).unwrap_or(u32::MAX).min(layout.face_max_level(face));
    // Per axis: the weight the bilinear lookup at mip m puts inside [lo, lo + size).
    let inside = |x: u32, lo: u32| -> f64 {
        let pos = (f64::from(x) + 0.5) / cell - 0.5;
        let i0 = pos.floor();
        let frac = pos - i0;
        let mut w_in = 0.0;
        for (i, w) in [(i0, 1.0 - frac), (i0 + 1.0, frac)] {
            if w <= 0.0 {
                continue;
            }
            // Level texels [i*cell, (i+1)*cell) of which inside the block's range.
            let a = (i * cell).max(f64::from(lo));
            let b = ((i + 1.0) * cell).min(f64::from(lo + bs));
            w_in += w * ((b - a).max(0.0) / cell);
        }
        w_in
    };
    layout
        .face_coords(face)
        .iter()
        .map(|coord| {
            let c = coord.at_level(l_eff);
            1.0 - inside(c[0], bx) * inside(c[1], by)
        })
        .fold(0.0, f64::max)
}

/// `level`'s page `page` as an sRGB PNG of [`image_size`] (the rounding-up area transparent black).
pub fn level_png(atlas: &Atlas, level: usize, page: u32) -> Result<Vec<u8>, IoError> {
    texture_png(atlas.level(level), image_size(atlas.layout(), level), atlas.format(), page, "", &mut Progress::none())
}

/// Page `page` of `tex` (in `format`) as an sRGB PNG of `[w, h]` (beyond the texture:
/// transparent black), reporting to `progress` as `stage`.
fn texture_png(
    tex: &LevelTexture,
    [w, h]: [u32; 2],
    format: TexelFormat,
    page: u32,
    stage: &str,
    progress: &mut Progress<'_>,
) -> Result<Vec<u8>, IoError> {
    let bpt = format.bytes_per_texel();
    let mut rgba = vec![0u8; w as usize * h as usize * 4];
    for y in 0..tex.height {
        if y % PROGRESS_ROWS == 0 {
            progress.at(stage, 0.5 * f64::from(y) / f64::from(tex.height))?;
        }
        for x in 0..tex.width {
            let at = tex.offset(page, x, y, bpt);
            let c = format.decode(&tex.data[at..at + bpt]);
            let o = (y as usize * w as usize + x as usize) * 4;
            rgba[o..o + 4].copy_from_slice(&encode_srgb8(c));
        }
    }
    encode_png_rows(w, h, &rgba, &mut |done| progress.at(stage, 0.5 + 0.5 * done))
}

/// Rows between two progress reports while an image is converted or compressed.
const PROGRESS_ROWS: u32 = 256;

/// Encodes 8-bit RGBA as PNG.
pub fn encode_png(w: u32, h: u32, rgba: &[u8]) -> Result<Vec<u8>, IoError> {
    encode_png_rows(w, h, rgba, &mut |_| Ok(()))
}

/// [`encode_png`], calling `rows_done` with the fraction of rows compressed, every
/// [`PROGRESS_ROWS`] rows (an error from it stops the encoding). The settings are those of
/// the `image` crate's default PNG encoder: fast deflate (`fdeflate`) and the adaptive filter;
/// the balanced (zlib level 6) setting makes files 1–3 % smaller and takes twice as long.
fn encode_png_rows(
    w: u32,
    h: u32,
    rgba: &[u8],
    rows_done: &mut dyn FnMut(f64) -> Result<(), IoError>,
) -> Result<Vec<u8>, IoError> {
    use std::io::Write as _;
    let png_error = |e: &dyn std::fmt::Display| IoError::Export(format!("PNG encoding: {e}"));
    let row = w as usize * 4;
    if rgba.len() != row * h as usize {
        return Err(IoError::Export(format!("{} bytes for a {w}×{h} RGBA image", rgba.len())));
    }
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::Filter::Adaptive);
    let mut writer = encoder.write_header().map_err(|e| png_error(&e))?;
    {
        let mut stream = writer.stream_writer().map_err(|e| png_error(&e))?;
        for (i, rows) in rgba.chunks(row * PROGRESS_ROWS as usize).enumerate() {
            rows_done(i as f64 * f64::from(PROGRESS_ROWS) / f64::from(h.max(1)))?;
            stream.write_all(rows).map_err(|e| png_error(&e))?;
        }
        stream.finish().map_err(|e| png_error(&e))?;
    }
    drop(writer);
    Ok(out)
}

/// The glTF JSON and buffer of an export, before packing, so that the project file can add
/// its extension.
#[derive(Debug)]
pub struct ExportParts {
    /// The JSON root.
    pub json: Value,
    /// The buffer builder (holds the binary data; images too for GLB).
    pub builder: GltfBuilder,
    /// Image files for `.gltf` (name, PNG bytes).
    pub images: Vec<ExportedFile>,
    /// Extra level images.
    pub extra: Vec<ExportedFile>,
    /// The atlas's layout, when there is an atlas.
    pub atlas: Option<AtlasLayout>,
    /// Figures.
    pub report: ExportReport,
}

/// Builds the glTF of `colors` named `name` (file names derive from it); an atlas export
/// builds the mip chain first.
pub fn export_parts(colors: &MeshColors<Rgba16>, name: &str, options: &ExportOptions) -> Result<ExportParts, IoError> {
    match options.content {
        ExportContent::Atlas { .. } => export_parts_of_chain(&MipChain::new(colors.clone())?, name, options),
        _ => export_parts_with(colors, None, name, options, &mut Progress::none()),
    }
}

/// [`export_parts`] of mesh colors whose mip chain is at hand (a painting canvas keeps one up
/// to date): nothing is copied or filtered again, and the bytes are those of [`export_parts`].
pub fn export_parts_of_chain(
    chain: &MipChain<Rgba16>,
    name: &str,
    options: &ExportOptions,
) -> Result<ExportParts, IoError> {
    export_parts_of_chain_with(chain, name, options, &mut Progress::none())
}

/// [`export_parts_of_chain`], reporting to `progress` (and stopped by it).
pub fn export_parts_of_chain_with(
    chain: &MipChain<Rgba16>,
    name: &str,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<ExportParts, IoError> {
    export_parts_with(chain.base(), Some(chain), name, options, progress)
}

fn export_parts_with(
    colors: &MeshColors<Rgba16>,
    chain: Option<&MipChain<Rgba16>>,
    name: &str,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<ExportParts, IoError> {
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
    let mut b = GltfBuilder::default();
    let mut materials = Vec::new();
    let mut primitives = Vec::new();
    let mut textures = Vec::new();
    let mut images = Vec::new();
    let mut image_files = Vec::new();
    let mut extra = Vec::new();
    let mut report = ExportReport {
        pages: 0,
        image_size: [0, 0],
        vertices: 0,
        protected_levels: 0,
        bleed: Vec::new(),
        viewer: None,
        runtime_image_size: [0, 0],
        runtime_texels: 0,
        exact_levels: 0,
    };
    let mut atlas_out = None;
    let mut extensions_used: Vec<&str> = Vec::new();
    let material = |base: Value, unlit: bool| {
        let mut m =
            json!({ "pbrMetallicRoughness": { "metallicFactor": 0.0, "roughnessFactor": 1.0 }, "doubleSided": false });
        for (k, v) in base.as_object().into_iter().flatten() {
            m["pbrMetallicRoughness"][k] = v.clone();
        }
        if unlit {
            m["extensions"] = json!({ "KHR_materials_unlit": {} });
        }
        m
    };
    if options.unlit && options.content != ExportContent::PlainMesh {
        extensions_used.push("KHR_materials_unlit");
    }
    match options.content {
        ExportContent::PlainMesh | ExportContent::VertexColors => {
            let pos = b.vec_f32(&positions, true);
            let nor = b.vec_f32(&normals, false);
            let mut attributes = json!({ "POSITION": pos, "NORMAL": nor });
            if options.content == ExportContent::VertexColors {
                #[expect(clippy::cast_possible_truncation, reason = "f32 vertex data")]
                let vc: Vec<[f32; 4]> =
                    colors.vertex_samples().iter().map(|s| s.to_linear().0.map(|x| x.clamp(0.0, 1.0) as f32)).collect();
                attributes["COLOR_0"] = json!(b.vec_f32(&vc, false));
            }
            let idx: Vec<u32> = mesh.faces().iter().flatten().copied().collect();
            let ind = b.indices(&idx);
            materials.push(material(json!({}), options.unlit && options.content == ExportContent::VertexColors));
            primitives.push(json!({ "attributes": attributes, "indices": ind, "material": 0, "mode": 4 }));
            report.vertices = positions.len();
        }
        ExportContent::Atlas { level } => {
            let chain = chain.ok_or_else(|| IoError::Export("an atlas export needs the mip chain".into()))?;
            if level >= chain.level_count() {
                return Err(IoError::Export(format!(
                    "level {level} does not exist (the mesh colors have levels 0 ..= {})",
                    chain.level_count() - 1
                )));
            }
            let export_error = |e: meshcolors::AtlasError| match e {
                meshcolors::AtlasError::Cancelled => IoError::Cancelled,
                e => IoError::Export(e.to_string()),
            };
            progress.at("atlas layout", 0.0)?;
            // The runtime layout: the project file's 4D coordinates, the extra level images,
            // the runtime export, and the size the export had before the viewer layout.
            let layout = Atlas::plan_layout(chain, export_layout_options(options), TexelFormat::Rgba32Float)
                .map_err(export_error)?;
            let layout = &layout;
            report.runtime_image_size = image_size(layout, level);
            report.runtime_texels = u64::from(report.runtime_image_size[0])
                * u64::from(report.runtime_image_size[1])
                * u64::from(layout.page_count());
            // Per page: the PNG and every face's corner coordinates.
            let mut page_pngs: Vec<Vec<u8>> = Vec::new();
            let mut face_page: Vec<u32> = Vec::with_capacity(mesh.face_count());
            let mut uvs: Vec<[[f32; 2]; 3]> = Vec::with_capacity(mesh.face_count());
            let mut texture = None;
            match options.layout {
                ExportLayout::Viewer { texel_density, min_block_texels, gutter } => {
                    let viewer_options = ViewerAtlasOptions {
                        texel_density,
                        min_block_texels,
                        gutter,
                        max_page_size: options.max_page_size,
                        ..ViewerAtlasOptions::default()
                    };
                    let colors_l = chain.level(level)?;
                    // What our renderer shows: each face's atlas-bilinear field in its runtime frame.
                    let frames: Vec<_> = (0..mesh.face_count()).map(|f| layout.face(f).frame).collect();
                    let atlas = ViewerAtlas::build_matching_with(colors_l, &viewer_options, &frames, &mut |x| {
                        progress.keep_going("viewer atlas", x)
                    })
                    .map_err(export_error)?;
                    let pages = atlas.page_sizes.len();
                    for (page, [w, h]) in atlas.page_sizes.iter().enumerate() {
                        let stage = format!("texture page {} of {pages}", page + 1);
                        page_pngs.push(encode_png_rows(*w, *h, &atlas.pages[page], &mut |x| progress.at(&stage, x))?);
                    }
                    for f in 0..mesh.face_count() {
                        face_page.push(atlas.face_page[f]);
                        #[expect(clippy::cast_possible_truncation, reason = "f32 texture coordinates")]
                        uvs.push(std::array::from_fn(|c| atlas.corner_uv(f, c).map(|x| x as f32)));
                    }
                    report.image_size = atlas.page_sizes[0];
                    report.protected_levels = atlas.classes.iter().map(|c| c.class.protected_mips).min().unwrap_or(0);
                    report.viewer = Some(ViewerReport {
                        texels: atlas.texel_count(),
                        page_sizes: atlas.page_sizes.clone(),
                        classes: atlas.classes,
                        texel_density: atlas.texel_density,
                        paired_faces: atlas.paired_faces,
                        clamped_texels: atlas.clamped_texels,
                    });
                }
                ExportLayout::Runtime => {
                    // Only the levels written are filled.
                    let tex =
                        Atlas::level_texture(chain, layout, TexelFormat::Rgba32Float, level).map_err(export_error)?;
                    report.image_size = image_size(layout, level);
                    report.bleed = mip_bleed(layout, level, ALIGN_LOG2);
                    report.protected_levels =
                        u32::try_from(report.bleed.iter().skip(1).take_while(|&&w| w == 0.0).count()).unwrap_or(0);
                    for page in 0..layout.page_count() {
                        let stage = format!("texture page {} of {}", page + 1, layout.page_count());
                        page_pngs.push(texture_png(
                            &tex,
                            report.image_size,
                            TexelFormat::Rgba32Float,
                            page,
                            &stage,
                            progress,
                        )?);
                    }
                    for f in 0..mesh.face_count() {
                        face_page.push(layout.blocks()[layout.face(f).block as usize].page);
                        uvs.push(std::array::from_fn(|c| corner_uv(layout, f, c, level)));
                    }
                    texture = Some(tex);
                }
            }
            report.pages = u32::try_from(page_pngs.len()).unwrap_or(u32::MAX);
            // The fallback pages' images and textures (sampler 0, with the viewer's mips).
            for (page, png) in page_pngs.into_iter().enumerate() {
                let image_name = format!("{name}_page{page}.png");
                push_image(&mut b, &mut images, &mut image_files, options.binary, image_name, png);
                textures.push(json!({ "source": page, "sampler": 0 }));
            }
            // Every runtime level's pages, filled once for both uses: the exact-filtering
            // textures (sampler 1: bilinear, no mips) and the extra level images.
            let runtime_page = |f: usize| layout.blocks()[layout.face(f).block as usize].page;
            let exact = options.exact_filtering && level == 0;
            let mut level_textures: Vec<Vec<usize>> = Vec::new(); // per runtime page, per level
            if exact {
                level_textures = vec![Vec::new(); layout.page_count() as usize];
                report.exact_levels = layout.level_count() as u32;
            }
            if exact || options.all_levels {
                for l in 0..layout.level_count() {
                    #[expect(clippy::cast_precision_loss, reason = "a fraction")]
                    progress.at("runtime levels", l as f64 / layout.level_count() as f64)?;
                    let filled = match &texture {
                        Some(_) if l == level => None,
                        _ => Some(
                            Atlas::level_texture(chain, layout, TexelFormat::Rgba32Float, l).map_err(export_error)?,
                        ),
                    };
                    let tex = filled
                        .as_ref()
                        .or(texture.as_ref())
                        .ok_or_else(|| IoError::Export("no level texture".into()))?;
                    for page in 0..layout.page_count() {
                        if exact {
                            let stage = format!("exact-filtering level {l}, page {}", page + 1);
                            let png = texture_png(
                                tex,
                                layout.level_size(l),
                                TexelFormat::Rgba32Float,
                                page,
                                &stage,
                                progress,
                            )?;
                            let image_name = format!("{name}_exact_level{l}_page{page}.png");
                            let source = images.len();
                            push_image(&mut b, &mut images, &mut image_files, options.binary, image_name, png);
                            level_textures[page as usize].push(textures.len());
                            textures.push(json!({ "source": source, "sampler": 1 }));
                        }
                        if options.all_levels {
                            extra.push(ExportedFile {
                                name: format!("{name}_level{l}_page{page}.png"),
                                bytes: texture_png(
                                    tex,
                                    image_size(layout, l),
                                    TexelFormat::Rgba32Float,
                                    page,
                                    &format!("level {l} image, page {}", page + 1),
                                    progress,
                                )?,
                            });
                        }
                    }
                }
            }
            // One primitive and material per (fallback page, runtime page) in use.
            let mut groups: Vec<((u32, u32), Vec<usize>)> = Vec::new();
            let mut group_of: HashMap<(u32, u32), usize> = HashMap::new();
            for (f, &page) in face_page.iter().enumerate() {
                let key = (page, if exact { runtime_page(f) } else { 0 });
                let g = *group_of.entry(key).or_insert_with(|| {
                    groups.push((key, Vec::new()));
                    groups.len() - 1
                });
                groups[g].1.push(f);
            }
            progress.at("vertices", 0.0)?;
            let spacing = exact.then(|| meshcolors::atlas::vertex_spacing(mesh, chain.base().face_resolutions()));
            for (material_index, ((page, rpage), faces)) in groups.iter().enumerate() {
                materials
                    .push(material(json!({ "baseColorTexture": { "index": page, "texCoord": 0 } }), options.unlit));
                type Key = (u32, [u32; 2], [u32; 4], u8, u32);
                let mut key_to_vertex: HashMap<Key, u32> = HashMap::new();
                let (mut p, mut n, mut t, mut idx) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
                let (mut c4, mut lod) = (Vec::new(), Vec::new());
                for &f in faces {
                    let face = mesh.faces()[f];
                    let class = layout.blocks()[layout.face(f).block as usize].log2;
                    let coords = layout.face_coords(f);
                    for (corner, &v) in face.iter().enumerate() {
                        let uv = uvs[f][corner];
                        let c = coords[corner];
                        let coord = if exact { [c.scaled[0], c.scaled[1], c.offset[0], c.offset[1]] } else { [0; 4] };
                        // With the extension every face corner is its own vertex (its corner index
                        // and the face's spacing are per face).
                        #[expect(clippy::cast_possible_truncation, reason = "face index")]
                        let owner = if exact { f as u32 } else { u32::MAX };
                        let key = (v, [uv[0].to_bits(), uv[1].to_bits()], coord, if exact { class } else { 0 }, owner);
                        let i = *key_to_vertex.entry(key).or_insert_with(|| {
                            p.push(positions[v as usize]);
                            n.push(normals[v as usize]);
                            t.push(uv);
                            if let Some(spacing) = &spacing {
                                #[expect(
                                    clippy::cast_precision_loss,
                                    reason = "texel coordinates < 2^24, exact in f32"
                                )]
                                c4.push(coord.map(|x| x as f32));
                                #[expect(clippy::cast_precision_loss, reason = "corner 0..3")]
                                lod.push([
                                    f32::from(class),
                                    spacing[v as usize],
                                    meshcolors::atlas::face_spacing_attribute(mesh, chain.base().face_resolutions(), f),
                                    corner as f32,
                                ]);
                            }
                            u32::try_from(p.len() - 1).unwrap_or(u32::MAX)
                        });
                        idx.push(i);
                    }
                }
                report.vertices += p.len();
                let pos = b.vec_f32(&p, true);
                let nor = b.vec_f32(&n, false);
                let tex = b.vec_f32(&t, false);
                let ind = b.indices(&idx);
                let mut attributes = json!({ "POSITION": pos, "NORMAL": nor, "TEXCOORD_0": tex });
                if exact {
                    attributes[COORD_ATTRIBUTE] = json!(b.vec_f32(&c4, false));
                    attributes[LOD_ATTRIBUTE] = json!(b.vec_f32(&lod, false));
                }
                let mut primitive = json!({
                    "attributes": attributes, "indices": ind, "material": material_index, "mode": 4
                });
                if exact {
                    // On the primitive, beside its attributes (a material extension would sit
                    // beside KHR_materials_unlit, which glTF-Validator warns about).
                    let sizes: Vec<[u32; 2]> = (0..layout.level_count()).map(|l| layout.level_size(l)).collect();
                    primitive["extensions"] = json!({ EXACT_FILTERING_EXTENSION: {
                        "levels": level_textures[*rpage as usize], "levelSizes": sizes
                    } });
                }
                primitives.push(primitive);
            }
            if exact {
                extensions_used.push(EXACT_FILTERING_EXTENSION);
            }
            atlas_out = Some(layout.clone());
        }
    }
    let mut root = json!({
        "asset": { "version": "2.0", "generator": concat!("Meshcolor Studio ", env!("CARGO_PKG_VERSION")) },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "mesh": 0, "name": name }],
        "meshes": [{ "primitives": primitives, "name": name }],
        "materials": materials,
    });
    if !textures.is_empty() {
        root["textures"] = json!(textures);
        root["images"] = json!(images);
        root["samplers"] = json!([
            { "magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071 },
            { "magFilter": 9729, "minFilter": 9729, "wrapS": 33071, "wrapT": 33071 }
        ]);
    }
    if !extensions_used.is_empty() {
        root["extensionsUsed"] = json!(extensions_used);
    }
    Ok(ExportParts { json: root, builder: b, images: image_files, extra, atlas: atlas_out, report })
}

/// Packs export parts into files: `NAME.glb`, or `NAME.gltf` + `NAME.bin` + images.
pub fn pack(mut parts: ExportParts, name: &str, binary: bool) -> Result<Export, IoError> {
    let mut files = Vec::new();
    if binary {
        parts.builder.finish_json(&mut parts.json, None);
        files.push(ExportedFile { name: format!("{name}.glb"), bytes: write_glb(&parts.json, &parts.builder.bin)? });
    } else {
        let bin_name = format!("{name}.bin");
        parts.builder.finish_json(&mut parts.json, Some(&bin_name));
        let text = serde_json::to_vec_pretty(&parts.json).map_err(|e| IoError::Export(e.to_string()))?;
        files.push(ExportedFile { name: format!("{name}.gltf"), bytes: text });
        files.push(ExportedFile { name: bin_name, bytes: std::mem::take(&mut parts.builder.bin) });
        files.append(&mut parts.images);
    }
    files.append(&mut parts.extra);
    Ok(Export { files, report: parts.report })
}

/// Exports `colors` as glTF for standard viewers. `name` is the base of the file names.
pub fn export_gltf(colors: &MeshColors<Rgba16>, name: &str, options: &ExportOptions) -> Result<Export, IoError> {
    let parts = export_parts(colors, name, options)?;
    pack(parts, name, options.binary)
}

/// [`export_gltf`] from a mip chain at hand (nothing is filtered again).
pub fn export_gltf_of_chain(chain: &MipChain<Rgba16>, name: &str, options: &ExportOptions) -> Result<Export, IoError> {
    export_gltf_of_chain_with(chain, name, options, &mut Progress::none())
}

/// [`export_gltf_of_chain`], reporting to `progress` how far it is; it stops with
/// [`IoError::Cancelled`] when `progress` says so.
pub fn export_gltf_of_chain_with(
    chain: &MipChain<Rgba16>,
    name: &str,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<Export, IoError> {
    let parts = export_parts_of_chain_with(chain, name, options, progress)?;
    progress.at("packing", 0.0)?;
    pack(parts, name, options.binary)
}
