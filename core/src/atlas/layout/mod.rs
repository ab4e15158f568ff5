//! Where every face goes in the atlas, at every level (the math is in `core/docs/atlas.md`).
//!
//! Blocks are squares of `R_l + 1 + 2p` texels at level `l` (`R_l = R / 2^l`, `p` the
//! padding). Within a page, blocks of one resolution class `R = 2^k` form *bands*: runs of
//! rows ([`bands`]). Every position is affine in `2^-l`: block origin at level `l` is
//! `scaled / 2^l + offset` with integer `scaled` (divisible by `2^k`) and `offset`, so one
//! 4D coordinate per face corner gives every level's coordinate. A face of class `k` is an
//! `R = 1` block at levels beyond `k`, *frozen* where it was at level `k`
//! (`l_eff = min(l, k)`): every band starts below every earlier band at every level, so
//! frozen blocks never overlap live ones.
//!
//! A fresh layout stacks the classes from the finest to the coarsest with no spare blocks
//! (what the static layout of a document is). Painting then *grows* it: when faces move to a
//! class that has no free block, rows of new blocks are added below the last band of the
//! page (or a new band, or a new page), and nothing already placed moves
//! ([`AtlasLayout::reassign`]). The number of levels follows the finest class with faces.

mod bands;
mod reassign;

pub use reassign::{GrowthMark, PreparedMove};

use crate::error::AtlasError;
use crate::eval::AtlasFrame;
use crate::mesh::Mesh;
use crate::resolution::Resolution;

use super::pairing::{Partner, pair_faces};
use bands::{Band, pack_classes, page_heights, place_band};

/// Texture limits the atlas must respect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AtlasLimits {
    /// Largest width and height of one page (a 2D texture or one array layer).
    pub max_page_size: u32,
    /// Largest number of pages (array layers) per level.
    pub max_pages: u32,
    /// Largest total size of all levels' texel data, in bytes.
    pub max_bytes: u64,
}

impl AtlasLimits {
    /// WebGPU's default limits: 8192² textures, 256 array layers; 2 GiB of texel data.
    pub const WEBGPU: Self = Self { max_page_size: 8192, max_pages: 256, max_bytes: 2 << 30 };
    /// wgpu's downlevel WebGL2 defaults: 2048² textures, 256 array layers; 1 GiB of texel data.
    pub const WEBGL2: Self = Self { max_page_size: 2048, max_pages: 256, max_bytes: 1 << 30 };
}

impl Default for AtlasLimits {
    fn default() -> Self {
        Self::WEBGPU
    }
}

/// Options of the layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LayoutOptions {
    /// Texture limits.
    pub limits: AtlasLimits,
    /// Gutter texels around every block, filled with the nearest block texel (clamp).
    /// The default of 1 comes from the measurement in `core/docs/atlas.md`.
    pub padding: u32,
    /// Pair faces that share a diagonal into one block.
    pub pairing: bool,
    /// Smallest page width at level 0, so that a page that grows while painting has room for
    /// blocks of the finest class refinement may reach (0: only what the faces need).
    pub min_page_width: u32,
    /// Give every unpaired face the diagonal whose extrapolated texels leave [0, 1] least:
    /// needed where the texels end up clamped (an RGBA8 atlas, an exported PNG). `None`:
    /// when the atlas's own format clamps.
    pub keep_c3_in_range: Option<bool>,
}

impl Default for LayoutOptions {
    fn default() -> Self {
        Self { limits: AtlasLimits::default(), padding: 1, pairing: true, min_page_width: 0, keep_c3_in_range: None }
    }
}

impl LayoutOptions {
    /// Options for painting with adaptive resolution up to `R = 64`: pages at least four
    /// `R = 64` blocks wide, so that refined faces find room beside each other.
    pub fn for_painting() -> Self {
        Self { min_page_width: 4 * block_size(6, 0, 1), ..Self::default() }
    }
}

/// Number of resolution classes (`k = 0 ..= MAX_LOG2_RESOLUTION`).
pub const CLASSES: usize = crate::resolution::MAX_LOG2_RESOLUTION as usize + 1;

/// No face: the second slot of a block that holds one face.
pub const NO_FACE: u32 = u32::MAX;

/// One square block of the atlas.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AtlasBlock {
    /// The page (array layer) it is on, at every level.
    pub page: u32,
    /// Its resolution class `k` (`R = 2^k` at level 0).
    pub log2: u8,
    /// Origin's scaled part (texels at level 0, divisible by `2^k`).
    pub scaled: [u32; 2],
    /// Origin's constant part (texels).
    pub offset: [u32; 2],
    /// Its faces: the one at the right angle, and the partner across the diagonal or [`NO_FACE`].
    pub faces: [u32; 2],
}

/// A face corner's 4D texture coordinate, in texel-centre units (texel `i`'s centre is at
/// `i`): at level `l` the coordinate is `scaled / 2^min(l, k) + offset`; normalised
/// texture coordinates are `(x + 0.5) / width_l`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Coord4 {
    /// The part that scales with the level.
    pub scaled: [u32; 2],
    /// The constant part.
    pub offset: [u32; 2],
}

impl Coord4 {
    /// The coordinate at effective level `l_eff` (already clamped to the face's class).
    #[inline]
    pub fn at_level(self, l_eff: u32) -> [u32; 2] {
        [(self.scaled[0] >> l_eff) + self.offset[0], (self.scaled[1] >> l_eff) + self.offset[1]]
    }
}

/// Where a face is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FacePlacement {
    /// Index of its block.
    pub block: u32,
    /// 0 at the block's right angle, 1 across the diagonal (mirrored).
    pub side: u8,
    /// Its frame for the atlas-bilinear reference.
    pub frame: AtlasFrame,
    /// Where each corner `v0, v1, v2` sits in the block: 0 = `(0, 0)`, 1 = `(R, 0)`,
    /// 2 = `(0, R)`, 3 = `(R, R)`, relative to the block's first non-padding texel.
    pub corners: [u8; 3],
}

/// Corner slots of a face at the block's right angle with frame corner `corner`.
const fn right_angle_corners(corner: u8) -> [u8; 3] {
    let mut out = [0u8; 3];
    out[((corner + 1) % 3) as usize] = 1;
    out[((corner + 2) % 3) as usize] = 2;
    out
}

/// What [`AtlasLayout::reassign`] changed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Reassignment {
    /// Faces whose block, side or corners changed (their vertices need new coordinates).
    pub moved: Vec<u32>,
    /// Blocks whose contents must be written again.
    pub blocks: Vec<u32>,
    /// Blocks added to classes that had too few free ones (the level sizes may have grown).
    pub grown: u32,
}

/// The atlas layout: blocks, face placements and texture sizes at every level.
#[derive(Debug, Clone)]
pub struct AtlasLayout {
    options: LayoutOptions,
    level_count: usize,
    page_count: u32,
    page_width: u32,
    level_sizes: Vec<[u32; 2]>,
    blocks: Vec<AtlasBlock>,
    faces: Vec<FacePlacement>,
    bands: Vec<Band>,
    paired_faces: usize,
    /// Free blocks per class.
    free: Vec<Vec<u32>>,
    /// Each face's partner when the layout was made ([`NO_FACE`] if none): faces that lose
    /// it to a resolution change pair with it again when both are back in one class, so
    /// undoing a refinement restores the original pairs (and the rendering, bit for bit).
    preferred: Vec<u32>,
}

/// `1 + ` the finest class of `res` (at least one level).
pub fn levels_needed(res: &[Resolution]) -> usize {
    res.iter().map(|r| r.log2()).max().unwrap_or(0) as usize + 1
}

impl AtlasLayout {
    /// Lays out a mesh with per-face resolutions `res` (level 0), with as many levels as
    /// the finest class needs and no free blocks.
    pub fn new(mesh: &Mesh, res: &[Resolution], options: LayoutOptions) -> Result<Self, AtlasError> {
        Self::check_input(mesh, res, options)?;
        let partners: Vec<Option<Partner>> =
            if options.pairing { pair_faces(mesh, res) } else { vec![None; mesh.face_count()] };
        let preferred = partners.iter().map(|p| p.map_or(NO_FACE, |p| p.face)).collect();
        Self::with_partners(mesh, res, options, &partners, preferred)
    }

    /// Lays out a mesh as [`AtlasLayout::new`] does, pairing each face with its preferred
    /// partner `preferred[f]` ([`NO_FACE`] for none) where both have one resolution, as the
    /// reassignments of an existing layout pair them ([`AtlasLayout::preferred`]): a layout
    /// made again from scratch then renders as the one it replaces.
    pub fn with_preferred(
        mesh: &Mesh,
        res: &[Resolution],
        options: LayoutOptions,
        preferred: &[u32],
    ) -> Result<Self, AtlasError> {
        Self::check_input(mesh, res, options)?;
        if preferred.len() != mesh.face_count() {
            return Err(AtlasError::Mismatch {
                detail: format!("{} preferred partners for {} faces", preferred.len(), mesh.face_count()),
            });
        }
        let partner_of = |f: usize| -> Option<Partner> {
            let g = preferred[f];
            if !options.pairing
                || g == NO_FACE
                || (g as usize) >= res.len()
                || g as usize == f
                || res[g as usize] != res[f]
                || preferred[g as usize] as usize != f
            {
                return None;
            }
            #[expect(clippy::cast_possible_truncation, reason = "face index")]
            let (fu, gu) = (f as u32, g);
            (0..3u8).find_map(|j| {
                let e = mesh.face_edges(f)[j as usize] as usize;
                let uses = mesh.edge_uses(e);
                (uses.len() == 2 && uses.iter().any(|u| u.face == gu) && uses.iter().any(|u| u.face == fu))
                    .then_some(Partner { face: g, local_edge: j })
            })
        };
        // Symmetric: f pairs with g exactly when g pairs with f (mutual preference, one
        // resolution, an edge that only the two use), so every pair found is mutual.
        let partners: Vec<Option<Partner>> = (0..mesh.face_count()).map(partner_of).collect();
        Self::with_partners(mesh, res, options, &partners, preferred.to_vec())
    }

    fn check_input(mesh: &Mesh, res: &[Resolution], options: LayoutOptions) -> Result<(), AtlasError> {
        if res.len() != mesh.face_count() {
            return Err(AtlasError::Mismatch {
                detail: format!("{} resolutions for {} faces", res.len(), mesh.face_count()),
            });
        }
        let l = options.limits;
        if l.max_page_size == 0 || l.max_pages == 0 {
            return Err(AtlasError::InvalidLimits { detail: "page size and page count must be positive" });
        }
        Ok(())
    }

    fn with_partners(
        mesh: &Mesh,
        res: &[Resolution],
        options: LayoutOptions,
        partners: &[Option<Partner>],
        preferred: Vec<u32>,
    ) -> Result<Self, AtlasError> {
        // Blocks in class order, finest first, then by first face.
        let mut blocks: Vec<AtlasBlock> = Vec::new();
        let mut faces = vec![
            FacePlacement { block: 0, side: 0, frame: AtlasFrame::default(), corners: [0, 1, 2] };
            mesh.face_count()
        ];
        let mut order: Vec<u32> = (0..u32::try_from(mesh.face_count()).unwrap_or(u32::MAX)).collect();
        order.sort_by_key(|&f| (std::cmp::Reverse(res[f as usize]), f));
        for &f in &order {
            let fi = f as usize;
            let class = res[fi].log2();
            let bi = u32::try_from(blocks.len()).map_err(|_| AtlasError::TooManyBlocks)?;
            let pair = match partners[fi] {
                Some(p) if p.face < f => continue, // placed with its partner
                Some(p) => {
                    let partner_edge = partners[p.face as usize].expect("pairs are mutual").local_edge;
                    place_pair(mesh, &mut faces, bi, f, p.local_edge, p.face, partner_edge);
                    p.face
                }
                None => {
                    place_single(&mut faces, bi, f, reassign::single_corner(mesh, &preferred, f));
                    NO_FACE
                }
            };
            blocks.push(AtlasBlock { page: 0, log2: class, scaled: [0; 2], offset: [0; 2], faces: [f, pair] });
        }
        let paired_faces = partners.iter().filter(|p| p.is_some()).count();
        Self::stacked(options, levels_needed(res), blocks, faces, paired_faces, preferred)
    }

    /// Each face's preferred partner ([`NO_FACE`] for none): its partner when the layout was
    /// first made, which it pairs with whenever both have one resolution.
    pub fn preferred(&self) -> &[u32] {
        &self.preferred
    }

    /// A layout of `blocks` (in class order, finest first, as the bands are filled) stacked as
    /// a fresh layout stacks them: every block gets its band slot's page and origin, and no
    /// block is left free. `faces` already name their blocks by index into `blocks`.
    fn stacked(
        options: LayoutOptions,
        level_count: usize,
        mut blocks: Vec<AtlasBlock>,
        faces: Vec<FacePlacement>,
        paired_faces: usize,
        preferred: Vec<u32>,
    ) -> Result<Self, AtlasError> {
        let pad = options.padding;
        let mut counts = [0u64; CLASSES];
        for b in &blocks {
            counts[usize::from(b.log2)] += 1;
        }
        let (bands, page_count, width) = pack_classes(&counts, &options)?;
        let mut next = 0usize;
        for band in &bands {
            for t in 0..band.slots {
                let (scaled, offset) = band.origin(t, pad);
                let b = &mut blocks[next];
                debug_assert_eq!(b.log2, band.log2);
                (b.page, b.scaled, b.offset) = (band.page, scaled, offset);
                next += 1;
            }
        }
        let mut layout = Self {
            options,
            level_count,
            page_count,
            page_width: width,
            level_sizes: Vec::new(),
            blocks,
            faces,
            bands,
            paired_faces,
            free: vec![Vec::new(); CLASSES],
            preferred,
        };
        layout.update_level_sizes();
        Ok(layout)
    }

    /// The same faces in the same blocks, stacked as a fresh layout stacks its blocks (no
    /// free block left): every face keeps its partner, side, frame and corners, and the
    /// layout keeps the partners it was first made with. This is what compaction does, so
    /// that undoing a step after a compaction still re-forms the original pairs and restores
    /// the rendering (a fresh [`AtlasLayout::new`] pairs the faces anew, and a face paired
    /// differently is filtered differently near its diagonal).
    pub fn repacked(&self) -> Result<Self, AtlasError> {
        let mut used: Vec<u32> = (0..u32::try_from(self.blocks.len()).map_err(|_| AtlasError::TooManyBlocks)?)
            .filter(|&b| self.blocks[b as usize].faces[0] != NO_FACE)
            .collect();
        // Finest class first (the order of the bands), then by first face: the order a
        // fresh layout gives its blocks.
        used.sort_by_key(|&b| {
            let block = &self.blocks[b as usize];
            (std::cmp::Reverse(block.log2), block.faces[0])
        });
        let mut faces = self.faces.clone();
        let mut blocks: Vec<AtlasBlock> = Vec::with_capacity(used.len());
        for (bi, &old) in (0u32..).zip(&used) {
            let block = self.blocks[old as usize];
            for f in block.faces.into_iter().filter(|&f| f != NO_FACE) {
                faces[f as usize].block = bi;
            }
            blocks.push(block);
        }
        Self::stacked(self.options, self.level_count, blocks, faces, self.paired_faces, self.preferred.clone())
    }

    fn update_level_sizes(&mut self) {
        let pad = self.options.padding;
        let pages: Vec<[u32; CLASSES]> = (0..self.page_count).map(|p| page_heights(&self.bands, p, pad)).collect();
        self.level_sizes = (0..self.level_count)
            .map(|l| {
                let w = self.bands.iter().map(|b| b.width(l, pad)).max().unwrap_or(1).max(1);
                let h = pages.iter().map(|h| h[l]).max().unwrap_or(1).max(1);
                [w, h]
            })
            .collect();
    }

    /// Sets the number of levels (at least `1 + ` the finest class with faces; at most
    /// [`CLASSES`]); blocks stay where they are.
    pub fn set_level_count(&mut self, level_count: usize, res: &[Resolution]) -> Result<(), AtlasError> {
        let needed = levels_needed(res);
        if level_count < needed || level_count > CLASSES {
            return Err(AtlasError::Mismatch { detail: format!("{level_count} levels asked for, {needed} needed") });
        }
        self.level_count = level_count;
        self.update_level_sizes();
        Ok(())
    }

    /// Adds at least `count` free blocks of class `k` without moving anything: rows below
    /// the last band of the last page when it is of class `k`, else a new band there, else
    /// a new page. Returns the blocks added.
    pub fn grow(&mut self, k: u8, count: u32) -> Result<u32, AtlasError> {
        let pad = self.options.padding;
        let limits = self.options.limits;
        let side = block_size(k, 0, pad);
        let cols = self.page_width / side;
        if cols == 0 || usize::from(k) >= CLASSES {
            return Err(AtlasError::NoRoom { class: k, needed: count, free: 0 });
        }
        let mut rows_left = count.div_ceil(cols);
        let mut added = 0u32;
        while rows_left > 0 {
            let last_page = self.page_count - 1;
            let extendable = self.bands.last().is_some_and(|b| b.page == last_page && b.log2 == k && b.cols == cols);
            let (band_index, new_rows) = if extendable {
                let i = self.bands.len() - 1;
                let fit = limits.max_page_size.saturating_sub(self.bands[i].bottom(0, pad)) / side;
                (i, rows_left.min(fit))
            } else if let Some(band) = place_band(&self.bands, last_page, k, rows_left, cols, pad, limits.max_page_size)
            {
                self.bands.push(Band { rows: 0, ..band });
                (self.bands.len() - 1, band.rows)
            } else {
                (usize::MAX, 0)
            };
            if new_rows == 0 {
                if self.page_count >= limits.max_pages {
                    return Err(AtlasError::TooManyPages { max_pages: limits.max_pages });
                }
                self.page_count += 1;
                continue;
            }
            let band = &mut self.bands[band_index];
            let first = band.slots;
            band.rows += new_rows;
            let slots = band.rows * cols;
            band.slots = slots;
            let band = *band;
            let mut fresh = Vec::with_capacity(((slots - first) as usize).min(1 << 20));
            for t in first..slots {
                let bi = u32::try_from(self.blocks.len()).map_err(|_| AtlasError::TooManyBlocks)?;
                let (scaled, offset) = band.origin(t, pad);
                self.blocks.push(AtlasBlock { page: band.page, log2: k, scaled, offset, faces: [NO_FACE, NO_FACE] });
                fresh.push(bi);
            }
            added += slots - first;
            // The first new block is taken first.
            self.free[usize::from(k)].extend(fresh.into_iter().rev());
            rows_left -= new_rows;
        }
        self.update_level_sizes();
        Ok(added)
    }

    /// The options it was made with.
    #[inline]
    pub fn options(&self) -> &LayoutOptions {
        &self.options
    }

    /// Number of mip levels (`1 + log2` of the largest resolution, or more when set).
    #[inline]
    pub fn level_count(&self) -> usize {
        self.level_count
    }

    /// Number of pages (array layers) at every level.
    #[inline]
    pub fn page_count(&self) -> u32 {
        self.page_count
    }

    /// `[width, height]` of every page at level `level` (the array texture's size).
    #[inline]
    pub fn level_size(&self, level: usize) -> [u32; 2] {
        self.level_sizes[level]
    }

    /// The width the level-0 pages were packed to.
    #[inline]
    pub fn page_width(&self) -> u32 {
        self.page_width
    }

    /// All blocks.
    #[inline]
    pub fn blocks(&self) -> &[AtlasBlock] {
        &self.blocks
    }

    /// Where face `face` is.
    #[inline]
    pub fn face(&self, face: usize) -> FacePlacement {
        self.faces[face]
    }

    /// Number of faces laid out.
    #[inline]
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// Sets the frame corner of an unpaired face (which of its edges lies on the diagonal).
    pub fn set_unpaired_corner(&mut self, face: usize, corner: u8) {
        let p = &mut self.faces[face];
        if p.frame.partner.is_none() && corner < 3 {
            p.frame.corner = corner;
            p.corners = right_angle_corners(corner);
        }
    }

    /// Faces that share their block with a partner.
    #[inline]
    pub fn paired_faces(&self) -> usize {
        self.paired_faces
    }

    /// The face's class `k`: its last level with its own resolution (coarser levels clamp to it).
    #[inline]
    pub fn face_max_level(&self, face: usize) -> u32 {
        u32::from(self.blocks[self.faces[face].block as usize].log2)
    }

    /// `[x, y, size]` of a block's padded square at `level`, in texels of its page.
    pub fn block_rect(&self, block: usize, level: usize) -> [u32; 3] {
        let b = &self.blocks[block];
        let le = level.min(b.log2 as usize) as u32;
        let s = block_size(b.log2, le as usize, self.options.padding);
        [(b.scaled[0] >> le) + b.offset[0], (b.scaled[1] >> le) + b.offset[1], s]
    }

    /// The 4D coordinates of the face's corners `v0, v1, v2`.
    pub fn face_coords(&self, face: usize) -> [Coord4; 3] {
        let place = self.faces[face];
        let b = &self.blocks[place.block as usize];
        let r = 1u32 << b.log2;
        let pad = self.options.padding;
        place.corners.map(|slot| {
            let p = [[0, 0], [r, 0], [0, r], [r, r]][slot as usize];
            Coord4 { scaled: [b.scaled[0] + p[0], b.scaled[1] + p[1]], offset: [b.offset[0] + pad, b.offset[1] + pad] }
        })
    }

    /// Free blocks left in each class.
    pub fn free_blocks(&self) -> [u32; CLASSES] {
        let mut out = [0u32; CLASSES];
        for (k, list) in self.free.iter().enumerate() {
            out[k] = u32::try_from(list.len()).unwrap_or(u32::MAX);
        }
        out
    }

    /// Blocks of each class, used or free.
    pub fn class_blocks(&self) -> [u32; CLASSES] {
        let mut out = [0u32; CLASSES];
        for b in &self.bands {
            out[usize::from(b.log2)] += b.slots;
        }
        out
    }

    /// Bytes the layout holds on the heap (blocks, placements, partners, free lists, bands).
    pub fn heap_bytes(&self) -> u64 {
        let free: usize = self.free.iter().map(|l| l.capacity() * 4).sum();
        (self.blocks.capacity() * size_of::<AtlasBlock>()
            + self.faces.capacity() * size_of::<FacePlacement>()
            + self.preferred.capacity() * 4
            + free
            + self.bands.capacity() * size_of::<Band>()
            + self.level_sizes.capacity() * 8) as u64
    }

    /// Number of bands (runs of rows of one class on one page).
    pub fn band_count(&self) -> usize {
        self.bands.len()
    }

    /// Texels a fresh layout of the blocks that hold faces would have at every level
    /// ([`fresh_texels`]): against [`AtlasLayout::texel_count`] it shows what growing left
    /// free. (A fresh layout of the same faces may pair a few more of them.)
    pub fn fresh_texels(&self) -> u64 {
        let mut counts = [0u64; CLASSES];
        for b in self.blocks.iter().filter(|b| b.faces[0] != NO_FACE) {
            counts[usize::from(b.log2)] += 1;
        }
        fresh_texels(&counts, &self.options, self.level_count).unwrap_or(u64::MAX)
    }

    /// Texels of all levels and pages.
    pub fn texel_count(&self) -> u64 {
        self.level_sizes.iter().map(|s| u64::from(s[0]) * u64::from(s[1]) * u64::from(self.page_count)).sum()
    }
}

/// Places faces `f` and `p` (sharing `f`'s local edge `fe` and `p`'s local edge `pe`) in
/// block `bi`: `f` at the right angle, `p` mirrored with its far corner at `(R, R)`.
fn place_pair(mesh: &Mesh, faces: &mut [FacePlacement], bi: u32, f: u32, fe: u8, p: u32, pe: u8) {
    let corner = (fe + 2) % 3;
    faces[f as usize] = FacePlacement {
        block: bi,
        side: 0,
        frame: AtlasFrame { corner, partner: Some(p) },
        corners: right_angle_corners(corner),
    };
    // The shared vertices where face f has them, at (R, 0) and (0, R).
    let fv = mesh.faces()[f as usize];
    let (v1, v2) = (fv[(corner as usize + 1) % 3], fv[(corner as usize + 2) % 3]);
    let corners = mesh.faces()[p as usize].map(|v| {
        if v == v1 {
            1
        } else if v == v2 {
            2
        } else {
            3
        }
    });
    faces[p as usize] =
        FacePlacement { block: bi, side: 1, frame: AtlasFrame { corner: (pe + 2) % 3, partner: Some(f) }, corners };
}

/// Places face `f` alone in block `bi` with frame corner `corner`.
fn place_single(faces: &mut [FacePlacement], bi: u32, f: u32, corner: u8) {
    faces[f as usize] = FacePlacement {
        block: bi,
        side: 0,
        frame: AtlasFrame { corner, partner: None },
        corners: right_angle_corners(corner),
    };
}

/// Side of a class-`log2` block at level `level`: `R_l + 1 + 2 * padding`.
#[inline]
pub(crate) fn block_size(log2: u8, level: usize, padding: u32) -> u32 {
    (1u32 << (log2 as usize).saturating_sub(level)) + 1 + 2 * padding
}

/// Texels of every level (`level_count` of them) of a fresh layout of `counts` blocks per
/// class with `options` (what [`AtlasLayout::new`] would allocate for them).
pub fn fresh_texels(counts: &[u64; CLASSES], options: &LayoutOptions, level_count: usize) -> Result<u64, AtlasError> {
    let (bands, pages, _) = pack_classes(counts, options)?;
    let pad = options.padding;
    let heights: Vec<[u32; CLASSES]> = (0..pages).map(|p| page_heights(&bands, p, pad)).collect();
    Ok((0..level_count)
        .map(|l| {
            let w = bands.iter().map(|b| b.width(l, pad)).max().unwrap_or(1).max(1);
            let h = heights.iter().map(|h| h[l]).max().unwrap_or(1).max(1);
            u64::from(w) * u64::from(h) * u64::from(pages)
        })
        .sum())
}
