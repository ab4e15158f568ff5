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

use meshcolors::atlas::viewer::{ViewerGutter, ViewerPageClass};
use meshcolors::atlas::{Atlas, AtlasLayout, AtlasLimits, LayoutOptions, TexelFormat};
use meshcolors::{MeshColors, MipChain, Rgba16};
use serde_json::Value;

mod atlas_content;
mod draft;
mod images;
mod material;

use draft::{GltfDraft, VertexStreams};
pub use images::{corner_bleed, encode_png, image_size, level_png, mip_bleed};
pub use material::{MaterialReport, MaterialSource};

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
    /// The PBR material's textures and factors, when the export had material planes.
    pub material: Option<MaterialReport>,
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
        _ => export_parts_with(colors, None, None, name, options, &mut Progress::none()),
    }
}

/// [`export_parts`] of mesh colors whose mip chain is at hand (a painting canvas keeps one up
/// to date): nothing is copied or filtered again, and the bytes are those of [`export_parts`].
pub fn export_parts_of_chain(
    chain: &MipChain<Rgba16>,
    name: &str,
    options: &ExportOptions,
) -> Result<ExportParts, IoError> {
    export_parts_of_chain_with(chain, None, name, options, &mut Progress::none())
}

/// [`export_parts_of_chain`] with the PBR textures of `material` beside the base color
/// (viewer layout only), reporting to `progress` (and stopped by it).
pub fn export_parts_of_chain_with(
    chain: &MipChain<Rgba16>,
    material: Option<&MaterialSource<'_>>,
    name: &str,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<ExportParts, IoError> {
    export_parts_with(chain.base(), Some(chain), material, name, options, progress)
}

fn export_parts_with(
    colors: &MeshColors<Rgba16>,
    chain: Option<&MipChain<Rgba16>>,
    material: Option<&MaterialSource<'_>>,
    name: &str,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<ExportParts, IoError> {
    let mut draft = GltfDraft::default();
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
        material: None,
    };
    if options.unlit && options.content != ExportContent::PlainMesh {
        draft.extensions_used.push("KHR_materials_unlit");
    }
    let atlas = match options.content {
        ExportContent::PlainMesh | ExportContent::VertexColors => {
            draft::mesh_primitive(&mut draft, colors, &VertexStreams::of(colors), options, &mut report);
            None
        }
        ExportContent::Atlas { level } => {
            let chain = chain.ok_or_else(|| IoError::Export("an atlas export needs the mip chain".into()))?;
            let input = atlas_content::AtlasInput { chain, material, level, name };
            Some(atlas_content::atlas_content(&mut draft, &input, options, progress, &mut report)?)
        }
    };
    Ok(draft.finish(name, atlas, report))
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
    export_gltf_of_chain_with(chain, None, name, options, &mut Progress::none())
}

/// [`export_gltf_of_chain`] with the PBR textures of `material` beside the base color
/// (viewer layout only; see [`MaterialSource`]), reporting to `progress` how far it is; it
/// stops with [`IoError::Cancelled`] when `progress` says so.
pub fn export_gltf_of_chain_with(
    chain: &MipChain<Rgba16>,
    material: Option<&MaterialSource<'_>>,
    name: &str,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<Export, IoError> {
    let parts = export_parts_of_chain_with(chain, material, name, options, progress)?;
    progress.at("packing", 0.0)?;
    pack(parts, name, options.binary)
}
