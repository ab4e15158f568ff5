//! The atlas for other viewers: one level, as an 8-bit sRGB image, laid out so that what a
//! viewer that knows nothing of mesh colors does with a texture (bilinear lookups at plain
//! 2D texture coordinates, its own 2×2 box mipmaps) stays on the surface.
//!
//! The runtime atlas ([`super::AtlasLayout`]) is exact for our renderer, which picks every
//! level's coordinate from the 4D coordinate. A viewer has only level 0 and averages it down
//! itself, so this atlas differs in four ways (the derivation is in `core/docs/atlas.md`,
//! "The atlas for other viewers"):
//!
//! * **Gutters continue the surface.** A texel outside a face's triangle holds the face's own
//!   field extended past its edges (the plane of the nearest lattice sub-triangle,
//!   [`ViewerGutter::Extended`]). A viewer's box mips and bilinear weights are centred on the
//!   point looked up, so at every protected mip a lookup at an edge point reads one plane on
//!   each side and both sides return the edge's own color, whatever their texel sizes; only
//!   the 8-bit clamp of far extrapolations spoils it. [`ViewerGutter::Unfolded`] holds the
//!   neighbouring faces instead (walked across the edges, unfolded into the face's plane):
//!   the true surface, but each side's lookup blurs the kink at the edge by its own texel
//!   size, so the sides differ where texel sizes differ (`docs/bench/export-seams.md`).
//! * **Aligned blocks, gutters per block size.** A class-`R` block protects viewer mips
//!   `1 ..= M` with `M = max(1, log2 R - log2 min_block_texels)` (the block is
//!   `min_block_texels` texels wide at its last protected mip): its origin is a multiple of
//!   `2^M`, its gutter is `2^(M-1)` texels before the face and about `1.5 · 2^M` after it (a
//!   lookup at texel centre `c` reads mip-`m` texels up to `c + 1.5 · 2^m`), and its side
//!   `R + 2^(M+1)` is a multiple of `2^M`. Then no mip-`m` texel, `m <= M`, that a face's
//!   lookups read covers another block.
//! * **Export resolution.** Faces of `R <= 4` (vertex colors and the like) are exported at a
//!   resolution from a texel density (samples per world unit along the longest edge) instead
//!   of their stored one, so that they keep room for the viewer's mips and neighbours have
//!   about the same texel size (a viewer picks its mip per pixel from the texel size). Their
//!   field is the stored one, sampled finer: the export resolution adds texels, not detail.
//! * **Extrapolated texels.** Faces are paired across shared edges at their export
//!   resolution (a paired diagonal has none); an unpaired face takes, of its three frames, the
//!   one whose `c3 = c1 + c2 - c0` texels leave [0, 1] least, so the 8-bit clamp is rare.
//!
//! Image conventions: rows top to bottom, texel `(x, y)`'s centre at `((x + 0.5) / W,
//! (y + 0.5) / H)` in glTF texture coordinates; RGB as sRGB bytes, alpha linear.

use crate::color::{ColorStorage, LinearRgba, linear_to_srgb8, srgb_to_linear};
use crate::error::AtlasError;
use crate::eval::AtlasFrame;
use crate::mesh_colors::MeshColors;
use crate::resolution::Resolution;

use super::pairing::pair_faces;

mod field;
mod normals;

use field::{BlockFaces, Field, best_unpaired_corner, block_texels, copy_block};
pub use normals::NormalBake;

/// Page sizes are multiples of `2^VIEWER_ALIGN_LOG2`, so that every box mip up to that level
/// keeps the blocks' alignment.
pub const VIEWER_ALIGN_LOG2: u32 = 6;

/// Faces stored at this resolution or below are exported at a resolution from the texel
/// density.
pub const SMALL_RESOLUTION: u32 = 4;

/// The largest export resolution a small face is raised to.
pub const MAX_EXPORT_RESOLUTION: u32 = 64;

/// What a gutter texel (and an unpaired block's unused corner) holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewerGutter {
    /// The face's own field extended past its edges: the plane of its nearest lattice
    /// sub-triangle. A viewer's lookup at an edge point at any protected mip then reads one
    /// plane on each side (its box and bilinear weights are centred on the point), so both
    /// sides return the edge's own color whatever their texel sizes (up to the 8-bit clamp).
    Extended,
    /// The neighbouring faces across the edges, unfolded into the face's plane: the true
    /// surface, but a lookup blurs the kink at the edge by its own texel size, which differs
    /// between the two sides.
    Unfolded,
}

/// What a viewer atlas's texels hold and how they are encoded.
#[derive(Debug, Clone, Copy)]
pub enum ViewerTexels<'a> {
    /// Colors: RGB as 8-bit sRGB, alpha linear (`baseColorTexture`, `emissiveTexture`).
    Srgb,
    /// Data: all four channels linear 8-bit (`metallicRoughnessTexture`'s channels).
    Linear,
    /// The tangent-space normal of the height in one channel, for `normalTexture`
    /// (atlas field only; see [`NormalBake`] and `core/docs/atlas.md`).
    Normals(NormalBake<'a>),
}

impl ViewerTexels<'_> {
    /// A value as this encoding's texel (normals: as data).
    pub fn encode(&self, c: LinearRgba) -> [u8; 4] {
        match self {
            Self::Srgb => encode_srgb8(c),
            Self::Linear | Self::Normals(_) => encode_linear8(c),
        }
    }

    /// What a texel of this encoding means.
    pub fn decode(&self, b: [u8; 4]) -> LinearRgba {
        match self {
            Self::Srgb => decode_srgb8(b),
            Self::Linear | Self::Normals(_) => decode_linear8(b),
        }
    }
}

/// Options of [`ViewerAtlas::build`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewerAtlasOptions {
    /// Samples per world unit along a small face's longest edge; `None`: chosen from the mesh
    /// ([`export_resolutions`]).
    pub texel_density: Option<f64>,
    /// Width in texels of a block at its last protected viewer mip (a power of two).
    pub min_block_texels: u32,
    /// Without a density: the samples a small face with the median longest edge gets.
    pub small_face_samples: u32,
    /// What the gutters hold.
    pub gutter: ViewerGutter,
    /// Largest page side.
    pub max_page_size: u32,
    /// Most pages.
    pub max_pages: u32,
    /// Texels the automatic density may spend (all pages); an explicit density may exceed it
    /// up to `max_pages` pages.
    pub max_auto_texels: u64,
}

impl Default for ViewerAtlasOptions {
    fn default() -> Self {
        Self {
            texel_density: None,
            min_block_texels: 4,
            small_face_samples: 16,
            gutter: ViewerGutter::Extended,
            max_page_size: 8192,
            max_pages: 64,
            max_auto_texels: 1 << 26,
        }
    }
}

/// The block geometry of one resolution class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewerClass {
    /// Export resolution `R` of the class's faces.
    pub resolution: u32,
    /// Viewer mips `1 ..= protected_mips` that no other block reaches into (designed, and
    /// checked by [`lookup_stays_in_block`]).
    pub protected_mips: u32,
    /// Gutter texels before the face's first texel (left and top).
    pub gutter_before: u32,
    /// Gutter texels after its last texel (right and bottom).
    pub gutter_after: u32,
    /// Block side in texels: `gutter_before + R + 1 + gutter_after`.
    pub side: u32,
}

impl ViewerClass {
    /// The class of export resolution `r` (a power of two) for `min_block_texels`.
    pub fn new(r: u32, min_block_texels: u32) -> Self {
        let k = r.max(1).ilog2();
        let t = min_block_texels.max(1).ilog2();
        let m = k.saturating_sub(t).clamp(1, VIEWER_ALIGN_LOG2);
        let align = 1u32 << m;
        let before = align / 2;
        // After the face: 1.5 · 2^M - 1 texels, rounded up so that the side is aligned.
        let side = (before + r + 1 + 3 * align / 2 - 1).div_ceil(align) * align;
        let after = side - before - r - 1;
        let mut class = Self { resolution: r, protected_mips: 0, gutter_before: before, gutter_after: after, side };
        class.protected_mips = (1..=m).take_while(|&mm| lookup_stays_in_block(&class, mm)).count() as u32;
        class
    }
}

/// Whether bilinear lookups at viewer mip `m` at a class block's corner texels (the extreme
/// lookups of its faces) read only mip texels that lie inside the block, for a block whose
/// origin is a multiple of `2^m`.
pub fn lookup_stays_in_block(class: &ViewerClass, m: u32) -> bool {
    let cell = f64::from(1u32 << m);
    [class.gutter_before, class.gutter_before + class.resolution].iter().all(|&c| {
        let pos = (f64::from(c) + 0.5) / cell - 0.5;
        let i0 = pos.floor();
        let frac = pos - i0;
        let mut ok = true;
        for (i, w) in [(i0, 1.0 - frac), (i0 + 1.0, frac)] {
            if w > 0.0 {
                ok &= i * cell >= 0.0 && (i + 1.0) * cell <= f64::from(class.side);
            }
        }
        ok
    })
}

/// One class's blocks on one page.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewerPageClass {
    /// The page.
    pub page: u32,
    /// The class.
    pub class: ViewerClass,
    /// Faces of the class on the page.
    pub faces: u32,
    /// Blocks (a paired block holds two faces).
    pub blocks: u32,
}

/// The viewer atlas: pages of sRGB RGBA8 texels and where every face corner is.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewerAtlas {
    /// Each page's size (multiples of `2^VIEWER_ALIGN_LOG2`).
    pub page_sizes: Vec<[u32; 2]>,
    /// Each page's texels: rows top to bottom, 4 bytes per texel (sRGB RGB, linear alpha).
    pub pages: Vec<Vec<u8>>,
    /// The page of every face.
    pub face_page: Vec<u32>,
    /// Every face's corners (in the mesh's corner order) as texel indices on its page.
    pub corner_texels: Vec<[[u32; 2]; 3]>,
    /// Every face's block: page, left, top, side.
    pub face_blocks: Vec<[u32; 4]>,
    /// Every face's export resolution.
    pub export_resolutions: Vec<Resolution>,
    /// The density that chose the small faces' export resolution (samples per world unit).
    pub texel_density: f64,
    /// Per page and class: the block geometry and counts.
    pub classes: Vec<ViewerPageClass>,
    /// Faces that share their block with a partner.
    pub paired_faces: usize,
    /// Extrapolated texels that left [0, 1] and were clamped.
    pub clamped_texels: usize,
}

impl ViewerAtlas {
    /// Texels over all pages.
    pub fn texel_count(&self) -> u64 {
        self.page_sizes.iter().map(|[w, h]| u64::from(*w) * u64::from(*h)).sum()
    }

    /// Face `face`'s corner `corner` as a glTF texture coordinate (its texel's centre).
    pub fn corner_uv(&self, face: usize, corner: usize) -> [f64; 2] {
        let [w, h] = self.page_sizes[self.face_page[face] as usize];
        let [x, y] = self.corner_texels[face][corner];
        [(f64::from(x) + 0.5) / f64::from(w), (f64::from(y) + 0.5) / f64::from(h)]
    }

    /// Builds the viewer atlas of `colors` (its level 0; pass a mip chain's level for a
    /// coarser export), reproducing the mesh colors' linear filter.
    pub fn build<S: ColorStorage>(colors: &MeshColors<S>, options: &ViewerAtlasOptions) -> Result<Self, AtlasError> {
        Self::build_inner(colors, options, Field::Linear, ViewerTexels::Srgb, &mut |_| true)
    }

    /// Builds the viewer atlas of what the runtime atlas shows: every face's atlas-bilinear
    /// field in its runtime frame (`frames[f]`, from [`super::AtlasLayout::face`]), so that the
    /// export looks as the document does in our renderer (at `R = 1` a paired face is one
    /// bilinear cell with its partner, visibly unlike the linear filter). Faces keep their
    /// runtime partners where both have the same export resolution, and their frame corner.
    pub fn build_matching<S: ColorStorage>(
        colors: &MeshColors<S>,
        options: &ViewerAtlasOptions,
        frames: &[AtlasFrame],
    ) -> Result<Self, AtlasError> {
        Self::build_matching_with(colors, options, frames, &mut |_| true)
    }

    /// [`ViewerAtlas::build_matching`], telling `progress` the fraction of blocks written
    /// (0 to 1, every [`PROGRESS_BLOCKS`] blocks); when it returns `false` the build stops
    /// with [`AtlasError::Cancelled`].
    pub fn build_matching_with<S: ColorStorage>(
        colors: &MeshColors<S>,
        options: &ViewerAtlasOptions,
        frames: &[AtlasFrame],
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Self, AtlasError> {
        Self::build_matching_texels(colors, options, frames, ViewerTexels::Srgb, progress)
    }

    /// [`ViewerAtlas::build_matching_with`] with texels encoded as `texels` says. The layout
    /// (pages, blocks, corner texels) depends only on the mesh, its resolutions, `options` and
    /// `frames`, so mesh colors with the same resolutions (a document's material planes) get
    /// the same layout: one set of texture coordinates for every texture of a material.
    pub fn build_matching_texels<S: ColorStorage>(
        colors: &MeshColors<S>,
        options: &ViewerAtlasOptions,
        frames: &[AtlasFrame],
        texels: ViewerTexels<'_>,
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Self, AtlasError> {
        if frames.len() != colors.mesh().face_count() {
            return Err(AtlasError::Mismatch {
                detail: format!("{} frames for {} faces", frames.len(), colors.mesh().face_count()),
            });
        }
        for (f, frame) in frames.iter().enumerate() {
            colors.check_frame(f, *frame).map_err(|e| AtlasError::Mismatch { detail: e.to_string() })?;
        }
        if let ViewerTexels::Normals(bake) = texels
            && bake.normals.len() != colors.mesh().vertex_count()
        {
            return Err(AtlasError::Mismatch {
                detail: format!("{} normals for {} vertices", bake.normals.len(), colors.mesh().vertex_count()),
            });
        }
        Self::build_inner(colors, options, Field::Atlas(frames), texels, progress)
    }

    fn build_inner<S: ColorStorage>(
        colors: &MeshColors<S>,
        options: &ViewerAtlasOptions,
        field: Field<'_>,
        texels: ViewerTexels<'_>,
        progress: &mut dyn FnMut(f64) -> bool,
    ) -> Result<Self, AtlasError> {
        let mesh = colors.mesh();
        if !options.min_block_texels.is_power_of_two() {
            return Err(AtlasError::InvalidLimits { detail: "min_block_texels must be a power of two" });
        }
        if options.max_page_size < 64 || options.max_pages == 0 {
            return Err(AtlasError::InvalidLimits {
                detail: "a viewer atlas page needs at least 64 texels and one page",
            });
        }
        let (res, density) = export_resolutions(colors, options)?;
        let (blocks, paired_faces) = viewer_blocks(colors, &res, field);
        let geometry = |r: u32| ViewerClass::new(r, options.min_block_texels);
        let (origin, page_sizes) = place_shelves(&blocks, options, &geometry)?;
        let mut pages = Vec::with_capacity(page_sizes.len());
        for [w, h] in &page_sizes {
            let len = *w as usize * *h as usize * 4;
            let mut data = Vec::new();
            data.try_reserve_exact(len).map_err(|_| AtlasError::OutOfMemory { bytes: len as u64 })?;
            data.resize(len, 0);
            pages.push(data);
        }
        let mut out = Self {
            page_sizes,
            pages,
            face_page: vec![0; mesh.face_count()],
            corner_texels: vec![[[0; 2]; 3]; mesh.face_count()],
            face_blocks: vec![[0; 4]; mesh.face_count()],
            export_resolutions: res,
            texel_density: density,
            classes: Vec::new(),
            paired_faces,
            clamped_texels: 0,
        };
        // Where every face is, first: a normal texture's tangents depend on the layout.
        for (b, &(page, ox, oy)) in blocks.iter().zip(&origin) {
            let g = geometry(b.0);
            match out.classes.last_mut() {
                Some(c) if c.page == page && c.class == g => {
                    c.blocks += 1;
                    c.faces += 1 + u32::from(b.2 != NONE);
                }
                _ => out.classes.push(ViewerPageClass { page, class: g, faces: 1 + u32::from(b.2 != NONE), blocks: 1 }),
            }
            let block = BlockFaces::new(mesh, b.0, b.1 as usize, b.2, b.3);
            let base = [ox + g.gutter_before, oy + g.gutter_before];
            for (face, t) in block.faces() {
                out.face_page[face] = page;
                #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0 or R")]
                let corners = t.map(|p| [base[0] + p.x as u32, base[1] + p.y as u32]);
                out.corner_texels[face] = corners;
                out.face_blocks[face] = [page, ox, oy, g.side];
            }
        }
        let tangents = match texels {
            ViewerTexels::Normals(bake) => {
                normals::layout_tangents(mesh, &out.corner_texels, &out.face_blocks, bake.normals)
            }
            _ => Vec::new(),
        };
        // The blocks' texels on every core, a batch at a time (its texels are all held at
        // once), copied into the pages in order: the same bytes as one block after another.
        let mut done = 0;
        while done < blocks.len() {
            #[expect(clippy::cast_precision_loss, reason = "a fraction")]
            if done % PROGRESS_BLOCKS == 0 && !progress(done as f64 / blocks.len() as f64) {
                return Err(AtlasError::Cancelled);
            }
            let batch = &blocks[done..(done + WRITE_BATCH_BLOCKS).min(blocks.len())];
            let written = crate::parallel::parallel_map(batch.len(), 16, |k| {
                let b = batch[k];
                let block = BlockFaces::new(mesh, b.0, b.1 as usize, b.2, b.3);
                let mut texels_of_block = Vec::new();
                let clamped = block_texels(
                    colors,
                    field,
                    &block,
                    geometry(b.0),
                    options.gutter,
                    (texels, &tangents),
                    &mut texels_of_block,
                );
                (texels_of_block, clamped)
            })
            .ok_or(AtlasError::WorkerFailed)?;
            for ((block_texels, clamped), (b, &(page, ox, oy))) in written.iter().zip(batch.iter().zip(&origin[done..]))
            {
                let width = out.page_sizes[page as usize][0] as usize;
                copy_block(block_texels, geometry(b.0).side as usize, (&mut out.pages[page as usize], width, [ox, oy]));
                out.clamped_texels += clamped;
            }
            done += batch.len();
        }
        Ok(out)
    }
}

/// One block of a viewer atlas: (class resolution, face A, face B or [`NONE`], A's frame
/// corner).
type ViewerBlock = (u32, u32, u32, u8);

/// The blocks at export resolutions `res`, finest class first (coarser blocks then start at
/// multiples of the finer ones' alignment), and how many faces share a block with a partner.
/// The linear field pairs faces of equal resolution itself; the atlas field keeps the
/// runtime frames' pairs where both faces have the same export resolution.
fn viewer_blocks<S: ColorStorage>(
    colors: &MeshColors<S>,
    res: &[Resolution],
    field: Field<'_>,
) -> (Vec<ViewerBlock>, usize) {
    let mesh = colors.mesh();
    let mut blocks: Vec<ViewerBlock> = Vec::with_capacity(mesh.face_count());
    let mut paired_faces = 0;
    match field {
        Field::Linear => {
            let partners = pair_faces(mesh, res);
            for f in 0..mesh.face_count() {
                let r = res[f].segments();
                match partners[f] {
                    Some(p) if (p.face as usize) > f => {
                        paired_faces += 2;
                        blocks.push((r, f as u32, p.face, (p.local_edge + 2) % 3));
                    }
                    Some(_) => {}
                    None => blocks.push((r, f as u32, NONE, best_unpaired_corner(colors, f, r))),
                }
            }
        }
        Field::Atlas(frames) => {
            for (f, frame) in frames.iter().enumerate() {
                let r = res[f].segments();
                match frame.partner {
                    Some(p) if res[p as usize] == res[f] => {
                        if p as usize > f {
                            paired_faces += 2;
                            blocks.push((r, f as u32, p, frame.corner));
                        }
                    }
                    _ => blocks.push((r, f as u32, NONE, frame.corner)),
                }
            }
        }
    }
    blocks.sort_by_key(|b| (std::cmp::Reverse(b.0), b.1));
    (blocks, paired_faces)
}

/// Where a block is: (page, x, y) of its top-left texel.
type BlockOrigin = (u32, u32, u32);

/// Shelf placement: rows of one class, page after page, in a width near the square root of
/// the blocks' area (aligned, within the page limit). Per block its (page, x, y), and the
/// pages' sizes (heights aligned too).
fn place_shelves(
    blocks: &[ViewerBlock],
    options: &ViewerAtlasOptions,
    geometry: &dyn Fn(u32) -> ViewerClass,
) -> Result<(Vec<BlockOrigin>, Vec<[u32; 2]>), AtlasError> {
    let area: u64 = blocks.iter().map(|b| u64::from(geometry(b.0).side).pow(2)).sum();
    let widest = blocks.iter().map(|b| geometry(b.0).side).max().unwrap_or(1);
    let align = 1u32 << VIEWER_ALIGN_LOG2;
    if widest > options.max_page_size {
        return Err(AtlasError::BlockTooLarge { block_size: widest, max_page_size: options.max_page_size });
    }
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "a page side < 2^32")]
    let width = ((area as f64).sqrt().ceil() as u32)
        .max(widest)
        .div_ceil(align)
        .saturating_mul(align)
        .min(options.max_page_size / align * align);
    let mut origin: Vec<BlockOrigin> = Vec::with_capacity(blocks.len());
    let mut page_heights = vec![0u32];
    let (mut x, mut y, mut page) = (0u32, 0u32, 0u32);
    let mut row_class = u32::MAX;
    for b in blocks {
        let g = geometry(b.0);
        if b.0 != row_class || x + g.side > width {
            if row_class != u32::MAX {
                y += geometry(row_class).side;
            }
            x = 0;
            row_class = b.0;
            if y + g.side > options.max_page_size {
                page += 1;
                if page >= options.max_pages {
                    return Err(AtlasError::TooManyPages { max_pages: options.max_pages });
                }
                page_heights.push(0);
                y = 0;
            }
        }
        origin.push((page, x, y));
        page_heights[page as usize] = page_heights[page as usize].max(y + g.side);
        x += g.side;
    }
    let page_sizes = page_heights.iter().map(|&h| [width, h.max(1).div_ceil(align) * align]).collect();
    Ok((origin, page_sizes))
}

/// No partner.
const NONE: u32 = u32::MAX;

/// How many blocks a viewer atlas build writes between two progress reports.
pub const PROGRESS_BLOCKS: usize = 4096;

/// Blocks whose texels are computed together (on every core) before they are copied into
/// the pages; divides [`PROGRESS_BLOCKS`].
const WRITE_BATCH_BLOCKS: usize = 256;

/// Every face's export resolution and the density that chose it. Faces above
/// [`SMALL_RESOLUTION`] keep theirs; smaller ones take `2^ceil(log2(longest edge · density))`,
/// at least their own and at most [`MAX_EXPORT_RESOLUTION`]. Without a density in `options`,
/// the density is the larger of the painted faces' median (`R / longest edge`) and 8 samples
/// along the median longest edge, halved until the blocks fit `max_auto_texels`.
pub fn export_resolutions<S: ColorStorage>(
    colors: &MeshColors<S>,
    options: &ViewerAtlasOptions,
) -> Result<(Vec<Resolution>, f64), AtlasError> {
    let mesh = colors.mesh();
    let stored = colors.face_resolutions();
    let cap = Resolution::from_segments(u64::from(MAX_EXPORT_RESOLUTION)).unwrap_or(Resolution::MAX);
    // Small faces: the power of two nearest to (in log2) `longest edge · d`, so that a face
    // and its neighbours of about its size land on the same resolution.
    let with_density = |d: f64| -> Vec<Resolution> {
        stored
            .iter()
            .enumerate()
            .map(|(f, &s)| {
                if s.segments() > SMALL_RESOLUTION {
                    return s;
                }
                let want = mesh.longest_edge(f) * d;
                let r = if want.is_finite() && want > 1.0 {
                    let k = want.log2().round().clamp(0.0, f64::from(cap.log2()));
                    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0 ..= cap")]
                    let k = k as u8;
                    Resolution::from_segments(1u64 << k).unwrap_or(cap)
                } else {
                    Resolution::ONE
                };
                s.max(r)
            })
            .collect()
    };
    if let Some(d) = options.texel_density {
        if !(d.is_finite() && d > 0.0) {
            return Err(AtlasError::InvalidLimits { detail: "the export texel density must be a positive number" });
        }
        return Ok((with_density(d), d));
    }
    let mut longest: Vec<f64> =
        (0..mesh.face_count()).map(|f| mesh.longest_edge(f)).filter(|l| *l > 0.0 && l.is_finite()).collect();
    if longest.is_empty() {
        return Ok((stored.to_vec(), 1.0));
    }
    let median = |v: &mut Vec<f64>| {
        let mid = v.len() / 2;
        *v.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    let mut painted: Vec<f64> = (0..mesh.face_count())
        .filter(|&f| stored[f].segments() > SMALL_RESOLUTION && mesh.longest_edge(f) > 0.0)
        .map(|f| f64::from(stored[f].segments()) / mesh.longest_edge(f))
        .filter(|d| d.is_finite())
        .collect();
    let mut density = f64::from(options.small_face_samples) / median(&mut longest);
    if !painted.is_empty() {
        density = density.max(median(&mut painted));
    }
    loop {
        let res = with_density(density);
        let texels: u64 = res
            .iter()
            .map(|r| u64::from(ViewerClass::new(r.segments(), options.min_block_texels).side).pow(2) / 2)
            .sum();
        let at_stored = res.iter().zip(stored).all(|(a, b)| a == b);
        if texels <= options.max_auto_texels || at_stored || density < 1e-300 {
            return Ok((res, density));
        }
        density /= 2.0;
    }
}

/// Linear RGBA as 8-bit sRGB (alpha linear), rounded and clamped: the texels of the viewer
/// atlas and of every PNG the export writes.
pub fn encode_srgb8(c: LinearRgba) -> [u8; 4] {
    let q = crate::color::unit_to_byte;
    [linear_to_srgb8(c.0[0]), linear_to_srgb8(c.0[1]), linear_to_srgb8(c.0[2]), q(c.0[3])]
}

/// A value as four linear 8-bit channels, rounded and clamped (data textures).
pub fn encode_linear8(c: LinearRgba) -> [u8; 4] {
    c.0.map(crate::color::unit_to_byte)
}

/// What a linear 8-bit texel means.
pub fn decode_linear8(b: [u8; 4]) -> LinearRgba {
    LinearRgba(b.map(|x| f64::from(x) / 255.0))
}

/// What an 8-bit sRGB texel means in linear light.
pub fn decode_srgb8(b: [u8; 4]) -> LinearRgba {
    let f = |x: u8| f64::from(x) / 255.0;
    LinearRgba([srgb_to_linear(f(b[0])), srgb_to_linear(f(b[1])), srgb_to_linear(f(b[2])), f(b[3])])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_protect_the_designed_mips_at_aligned_sides() {
        for k in 0..=7 {
            let r = 1u32 << k;
            for t in [1, 2, 4, 8] {
                let c = ViewerClass::new(r, t);
                let m = (k as u32).saturating_sub(t.ilog2()).clamp(1, VIEWER_ALIGN_LOG2);
                assert_eq!(c.protected_mips, m, "R = {r}, min block texels {t}: {c:?}");
                assert_eq!(c.side % (1 << m), 0, "{c:?}");
                assert_eq!(c.side, c.gutter_before + r + 1 + c.gutter_after);
                // Where the side needs no rounding up, one texel less after the face loses the
                // last mip.
                if !r.is_multiple_of(1 << m) {
                    continue;
                }
                let tight = ViewerClass { gutter_after: c.gutter_after - 1, side: c.side - 1, ..c };
                assert!(!lookup_stays_in_block(&tight, m), "{c:?}");
            }
        }
    }
}
