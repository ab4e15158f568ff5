//! The hardware-filtered atlas (`core/docs/rules.md` §5, the paper's contribution): mesh colors converted
//! into textures that ordinary GPU bilinear filtering samples exactly as the atlas-bilinear
//! reference, one texture array per mip level, kept up to date block by block while painting.
//!
//! * [`AtlasLayout`] places every face: pairs sharing a diagonal in one square block
//!   ([`pairing`]), resolution classes in bands so that one 4D coordinate per corner gives
//!   every level's coordinate, pages within the texture limits; it grows with the painting
//!   (new rows of blocks, nothing moved) and its levels follow the finest class.
//! * [`Atlas`] holds the texel data of every level in one [`TexelFormat`] (or none, streaming
//!   it: [`TexelStore`]), builds it from a [`MipChain`], rewrites only the blocks of changed
//!   faces and reports the dirty rectangles.
//! * [`Atlas::sample_bilinear`] and friends are the CPU sampler that does what texture
//!   hardware does (optionally with quantised weights), the bridge between the f64 reference
//!   and the GPU.
//!
//! The derivations are in `core/docs/atlas.md`.

mod change;
mod format;
mod layout;
mod level_fill;
pub mod measure;
pub mod pairing;
mod sampler;
mod texels;
pub mod viewer;

pub use change::AtlasChange;
pub use format::TexelFormat;
pub use layout::{
    AtlasBlock, AtlasLayout, AtlasLimits, CLASSES, Coord4, FacePlacement, GrowthMark, LayoutOptions, NO_FACE,
    PreparedMove, Reassignment, fresh_texels, levels_needed,
};
pub use level_fill::LevelFill;
pub use sampler::WeightPrecision;
pub use texels::LevelTexture;

use crate::color::ColorStorage;
use crate::error::AtlasError;
use crate::mip::MipChain;

/// The level-0 sample spacing of face `f`: its mean edge length over its `R`; `None` for a
/// face whose corners coincide (a zero spacing) or are not finite.
fn face_spacing(mesh: &crate::mesh::Mesh, res: &[crate::resolution::Resolution], f: usize) -> Option<f64> {
    let [a, b, c] = mesh.face_positions(f);
    let mean = (a.distance(b) + b.distance(c) + c.distance(a)) / 3.0;
    let s = mean / f64::from(res[f].segments());
    (s.is_finite() && s > 0.0).then_some(s)
}

/// A vertex's spacing from the smallest of its faces' (`None`: none has one).
#[expect(clippy::cast_possible_truncation, reason = "f32 vertex attribute")]
fn spacing_attribute(smallest: Option<f64>) -> f32 {
    smallest.map_or(f32::MAX, |s| (s as f32).max(f32::MIN_POSITIVE))
}

/// World-space sample spacing per vertex at level 0: the smallest mean edge length / R of its
/// faces. Faces whose corners coincide are left out (their zero spacing would put every face
/// around the vertex 126 levels too coarse there); a vertex that only such faces use, which
/// cover no pixel, gets `f32::MAX` (level 0). A renderer's consistent level of detail divides
/// the pixel footprint by it (`shaders/common.wgsl`, `corner_level`; the three.js plugin does
/// the same from the exported attribute).
pub fn vertex_spacing(mesh: &crate::mesh::Mesh, res: &[crate::resolution::Resolution]) -> Vec<f32> {
    let mut smallest: Vec<Option<f64>> = vec![None; mesh.vertex_count()];
    for (f, face) in mesh.faces().iter().enumerate() {
        let Some(s) = face_spacing(mesh, res, f) else { continue };
        for &v in face {
            let at = &mut smallest[v as usize];
            *at = Some(at.map_or(s, |t| t.min(s)));
        }
    }
    smallest.into_iter().map(spacing_attribute).collect()
}

/// World-space sample spacing of face `f` at level 0 (its mean edge length over its `R`), as
/// the renderer's per-corner face attribute: `f32::MAX` for a face whose corners coincide.
/// Inside a face the consistent level of detail moves from its corners' spacing (the smallest
/// of the faces around each, which neighbours share along edges) to this one, so that a coarse
/// face beside finer ones is not drawn at their finer spacing's coarser mip level
/// (`shaders/common.wgsl`, `level_of_detail`).
pub fn face_spacing_attribute(mesh: &crate::mesh::Mesh, res: &[crate::resolution::Resolution], f: usize) -> f32 {
    spacing_attribute(face_spacing(mesh, res, f))
}

/// [`vertex_spacing`] of vertex `v` alone (what an incremental update recomputes), from the
/// faces around it.
pub fn vertex_spacing_at(mesh: &crate::mesh::Mesh, res: &[crate::resolution::Resolution], v: u32) -> f32 {
    let mut smallest: Option<f64> = None;
    for &e in mesh.vertex_edges(v as usize) {
        for u in mesh.edge_uses(e as usize) {
            if let Some(s) = face_spacing(mesh, res, u.face as usize) {
                smallest = Some(smallest.map_or(s, |t| t.min(s)));
            }
        }
    }
    spacing_attribute(smallest)
}

/// A rectangle of one level and page whose texels changed, for a partial upload.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct DirtyRect {
    /// Mip level.
    pub level: u32,
    /// Page (array layer).
    pub page: u32,
    /// Left texel.
    pub x: u32,
    /// Top texel.
    pub y: u32,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
}

/// What an incremental update rewrote.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AtlasUpdate {
    /// Rewritten rectangles, one per block and level, sorted.
    pub rects: Vec<DirtyRect>,
    /// Bytes inside those rectangles: what a renderer uploads.
    pub bytes: u64,
    /// For an atlas that streams its texels ([`TexelStore::Streamed`]): the texels of every
    /// rectangle, one after the other in `rects` order, rows top to bottom (`width` texels a
    /// row). Empty for an atlas that keeps its texels (read them from its levels).
    pub data: Vec<u8>,
    /// Levels that are new and to be uploaded whole (their blocks are not in `rects`): a
    /// streamed atlas's renderer makes them with [`Atlas::level_texture`].
    pub whole_levels: Vec<u32>,
}

impl AtlasUpdate {
    /// Byte offset of each rectangle's texels in [`AtlasUpdate::data`].
    pub fn offsets(&self, format: TexelFormat) -> Vec<usize> {
        let bpp = format.bytes_per_texel();
        let mut at = 0;
        self.rects
            .iter()
            .map(|r| {
                let o = at;
                at += r.width as usize * r.height as usize * bpp;
                o
            })
            .collect()
    }

    /// Adds `other`'s rectangles (and texels) after these.
    pub fn append(&mut self, other: Self) {
        self.rects.extend(other.rects);
        self.bytes += other.bytes;
        self.data.extend(other.data);
        for l in other.whole_levels {
            if !self.whole_levels.contains(&l) {
                self.whole_levels.push(l);
            }
        }
    }
}

/// Where an atlas's texels live.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TexelStore {
    /// Every level's texels are kept ([`Atlas::levels`]): what the CPU sampler, tests and
    /// tools read.
    #[default]
    Kept,
    /// No texels are kept: updates carry the texels of their rectangles
    /// ([`AtlasUpdate::data`]) and [`Atlas::level_texture`] makes a level when a renderer
    /// uploads it whole. A painting app keeps the texels only on the GPU this way.
    Streamed,
}

/// What [`Atlas::update_structure`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct StructureUpdate {
    /// Rectangles rewritten (empty after a new layout: upload everything).
    pub update: AtlasUpdate,
    /// Faces whose atlas coordinates changed.
    pub moved: Vec<u32>,
    /// True when the atlas was laid out again.
    pub relayout: bool,
    /// Blocks the layout grew by (no face moved for it).
    pub grown: u32,
}

/// The atlas: layout plus texel data of every level.
#[derive(Debug, Clone)]
pub struct Atlas {
    layout: AtlasLayout,
    format: TexelFormat,
    /// Every level's texels ([`TexelStore::Kept`]), or none ([`TexelStore::Streamed`]).
    levels: Vec<LevelTexture>,
    store: TexelStore,
}

impl Atlas {
    /// Lays out and fills the atlas of `chain` in `format`. For an unsigned format, unpaired
    /// faces get the diagonal that keeps their extrapolated texels closest to [0, 1]; float
    /// formats store them exactly, so there the first corner is kept.
    pub fn build<S: ColorStorage>(
        chain: &MipChain<S>,
        options: LayoutOptions,
        format: TexelFormat,
    ) -> Result<Self, AtlasError> {
        let layout = Self::plan_layout(chain, options, format)?;
        Self::from_layout(chain, layout, format)
    }

    /// The layout [`Atlas::build`] makes for `chain` (with the diagonal of every unpaired
    /// face chosen for `format` and `options`), without texels.
    pub fn plan_layout<S: ColorStorage>(
        chain: &MipChain<S>,
        options: LayoutOptions,
        format: TexelFormat,
    ) -> Result<AtlasLayout, AtlasError> {
        let base = chain.base();
        let mut layout = AtlasLayout::new(base.mesh(), base.face_resolutions(), options)?;
        if layout.level_count() < chain.level_count() {
            layout.set_level_count(chain.level_count(), base.face_resolutions())?;
        }
        let all: Vec<usize> = (0..layout.face_count()).collect();
        choose_unpaired_corners(&mut layout, chain, &all, format);
        Ok(layout)
    }

    /// Level `level`'s texture of `chain` laid out by `layout`, in `format`: the same texels
    /// as that level of [`Atlas::from_layout`], without the other levels (an export that
    /// writes one level needs no more).
    pub fn level_texture<S: ColorStorage>(
        chain: &MipChain<S>,
        layout: &AtlasLayout,
        format: TexelFormat,
        level: usize,
    ) -> Result<LevelTexture, AtlasError> {
        if layout.level_count() != chain.level_count() || level >= layout.level_count() {
            return Err(AtlasError::Mismatch {
                detail: format!("level {level} of a {}-level layout", layout.level_count()),
            });
        }
        let mut fill = LevelFill::new(layout, format, level)?;
        let _ = fill.fill(chain, layout, u64::MAX)?;
        Ok(fill.into_texture())
    }

    /// Fills an atlas of `chain` in `format` with a given layout.
    pub fn from_layout<S: ColorStorage>(
        chain: &MipChain<S>,
        layout: AtlasLayout,
        format: TexelFormat,
    ) -> Result<Self, AtlasError> {
        if layout.level_count() != chain.level_count() || layout.face_count() != chain.base().mesh().face_count() {
            return Err(AtlasError::Mismatch {
                detail: "the layout was made for other resolutions or another mesh".into(),
            });
        }
        within_budget(layout.texel_count() * format.bytes_per_texel() as u64, &layout)?;
        let mut levels = Vec::with_capacity(layout.level_count());
        for l in 0..layout.level_count() {
            let [width, height] = layout.level_size(l);
            levels.push(LevelTexture::zeroed(width, height, layout.page_count(), format.bytes_per_texel())?);
        }
        let mut atlas = Self { layout, format, levels, store: TexelStore::Kept };
        atlas.rebuild_texels(chain)?;
        Ok(atlas)
    }

    /// Lays out the atlas of `chain` as [`Atlas::build`] does, keeping no texels
    /// ([`TexelStore::Streamed`]): the byte budget of the limits still applies to the texels
    /// a renderer will hold.
    pub fn build_streamed<S: ColorStorage>(
        chain: &MipChain<S>,
        options: LayoutOptions,
        format: TexelFormat,
    ) -> Result<Self, AtlasError> {
        let layout = Self::plan_layout(chain, options, format)?;
        within_budget(layout.texel_count() * format.bytes_per_texel() as u64, &layout)?;
        Ok(Self { layout, format, levels: Vec::new(), store: TexelStore::Streamed })
    }

    /// Lays the atlas out again from `chain`, keeping how it stores its texels and which
    /// faces pair ([`AtlasLayout::with_preferred`]): the new layout renders as this one.
    fn rebuilt<S: ColorStorage>(&self, chain: &MipChain<S>) -> Result<Self, AtlasError> {
        let options = *self.layout.options();
        let base = chain.base();
        let mut layout =
            AtlasLayout::with_preferred(base.mesh(), base.face_resolutions(), options, self.layout.preferred())?;
        if layout.level_count() < chain.level_count() {
            layout.set_level_count(chain.level_count(), base.face_resolutions())?;
        }
        let all: Vec<usize> = (0..layout.face_count()).collect();
        choose_unpaired_corners(&mut layout, chain, &all, self.format);
        match self.store {
            TexelStore::Kept => Self::from_layout(chain, layout, self.format),
            TexelStore::Streamed => {
                within_budget(layout.texel_count() * self.format.bytes_per_texel() as u64, &layout)?;
                Ok(Self { layout, format: self.format, levels: Vec::new(), store: TexelStore::Streamed })
            }
        }
    }

    /// Where the texels live.
    #[inline]
    pub fn store(&self) -> TexelStore {
        self.store
    }

    /// Rewrites every block at every level from `chain` (the layout stays); nothing for a
    /// streamed atlas.
    pub fn rebuild_texels<S: ColorStorage>(&mut self, chain: &MipChain<S>) -> Result<(), AtlasError> {
        if self.store == TexelStore::Streamed {
            return Ok(());
        }
        if chain.level_count() != self.layout.level_count() {
            return Err(AtlasError::Mismatch {
                detail: "the mip chain's levels differ from the atlas layout's; rebuild".into(),
            });
        }
        for l in 0..self.levels.len() {
            self.write_level(chain, l)?;
        }
        Ok(())
    }

    /// Writes every block of level `l`.
    fn write_level<S: ColorStorage>(&mut self, chain: &MipChain<S>, l: usize) -> Result<(), AtlasError> {
        let mut scratch = texels::BlockScratch::default();
        let colors = chain.level(l)?;
        for b in 0..self.layout.blocks().len() {
            texels::write_block(&self.layout, b, l, colors, self.format, &mut self.levels[l], &mut scratch)?;
        }
        Ok(())
    }

    /// Rewrites the blocks of the faces that changed at each level (as returned by
    /// [`MipChain::update`]) and reports the rectangles to upload.
    pub fn update<S: ColorStorage>(
        &mut self,
        chain: &MipChain<S>,
        dirty_per_level: &[Vec<u32>],
    ) -> Result<AtlasUpdate, AtlasError> {
        if self.store == TexelStore::Streamed {
            return self.carried_update(chain, dirty_per_level);
        }
        self.check_dirty(chain, dirty_per_level)?;
        let mut update = AtlasUpdate::default();
        let mut scratch = texels::BlockScratch::default();
        let bpp = self.format.bytes_per_texel() as u64;
        for (l, faces) in dirty_per_level.iter().enumerate() {
            let colors = chain.level(l)?;
            for b in self.dirty_blocks(faces)? {
                texels::write_block(
                    &self.layout,
                    b as usize,
                    l,
                    colors,
                    self.format,
                    &mut self.levels[l],
                    &mut scratch,
                )?;
                update.rects.push(self.block_dirty_rect(b, l));
                let [_, _, s] = self.layout.block_rect(b as usize, l);
                update.bytes += u64::from(s) * u64::from(s) * bpp;
            }
        }
        update.rects.sort_unstable();
        Ok(update)
    }

    /// The rectangles of the blocks of the faces that changed at each level, with their
    /// texels made from `chain` ([`AtlasUpdate::data`]) whatever this atlas keeps: what a
    /// streamed atlas's [`Atlas::update`] reports, and how another chain over the same
    /// resolutions (a material plane, [`crate::layers::MaterialPlanes`]) is laid out in this
    /// atlas's blocks.
    pub fn carried_update<S: ColorStorage>(
        &self,
        chain: &MipChain<S>,
        dirty_per_level: &[Vec<u32>],
    ) -> Result<AtlasUpdate, AtlasError> {
        self.check_dirty(chain, dirty_per_level)?;
        let mut update = AtlasUpdate::default();
        let mut scratch = texels::BlockScratch::default();
        let bpp = self.format.bytes_per_texel();
        for (l, faces) in dirty_per_level.iter().enumerate() {
            let colors = chain.level(l)?;
            for b in self.dirty_blocks(faces)? {
                let [_, _, s] = self.layout.block_rect(b as usize, l);
                let (len, row) = (s as usize * s as usize * bpp, s as usize * bpp);
                let at = update.data.len();
                update.data.resize(at + len, 0);
                let target = (&mut update.data[at..], 0, row);
                if !texels::write_block_into(&self.layout, b as usize, l, colors, self.format, &mut scratch, target)? {
                    update.data.truncate(at);
                    continue;
                }
                update.rects.push(self.block_dirty_rect(b, l));
                update.bytes += u64::from(s) * u64::from(s) * bpp as u64;
            }
        }
        Ok(update)
    }

    /// An error unless `chain` has this layout's levels and `dirty_per_level` no more.
    fn check_dirty<S: ColorStorage>(
        &self,
        chain: &MipChain<S>,
        dirty_per_level: &[Vec<u32>],
    ) -> Result<(), AtlasError> {
        if chain.level_count() != self.layout.level_count() || dirty_per_level.len() > self.layout.level_count() {
            return Err(AtlasError::Mismatch {
                detail: "the mip chain's levels differ from the atlas layout's; rebuild".into(),
            });
        }
        Ok(())
    }

    /// The sorted blocks of `faces`.
    fn dirty_blocks(&self, faces: &[u32]) -> Result<Vec<u32>, AtlasError> {
        let mut blocks: Vec<u32> = Vec::with_capacity(faces.len());
        for &f in faces {
            if f as usize >= self.layout.face_count() {
                return Err(AtlasError::Mismatch { detail: format!("face {f} is not in the layout") });
            }
            blocks.push(self.layout.face(f as usize).block);
        }
        blocks.sort_unstable();
        blocks.dedup();
        Ok(blocks)
    }

    /// Block `b`'s rectangle at level `l`.
    fn block_dirty_rect(&self, b: u32, l: usize) -> DirtyRect {
        let [x, y, s] = self.layout.block_rect(b as usize, l);
        #[expect(clippy::cast_possible_truncation, reason = "few levels")]
        let level = l as u32;
        DirtyRect { level, page: self.layout.blocks()[b as usize].page, x, y, width: s, height: s }
    }

    /// Resizes the level textures to the layout's sizes (adding or dropping levels), with an
    /// eighth of spare rows where a texture moves into a larger allocation, unless that would
    /// exceed the byte budget. New levels are left empty.
    fn sync_textures(&mut self) -> Result<(), AtlasError> {
        let bpp = self.format.bytes_per_texel();
        let pages = self.layout.page_count();
        if self.store == TexelStore::Streamed {
            return within_budget(self.layout.texel_count() * bpp as u64, &self.layout);
        }
        let sizes: Vec<[u32; 2]> = (0..self.layout.level_count()).map(|l| self.layout.level_size(l)).collect();
        let plan = |headroom: bool| -> Vec<[u32; 2]> {
            sizes
                .iter()
                .enumerate()
                .map(|(l, &[w, h])| match self.levels.get(l) {
                    Some(tex) => {
                        let (stride, rows) = tex.allocation_for(w, h, headroom);
                        [stride, rows]
                    }
                    None if headroom => [w, h + h / 8],
                    None => [w, h],
                })
                .collect()
        };
        let bytes = |alloc: &[[u32; 2]]| -> u64 {
            alloc.iter().map(|a| u64::from(a[0]) * u64::from(a[1]) * u64::from(pages) * bpp as u64).sum()
        };
        let mut alloc = plan(true);
        if within_budget(bytes(&alloc), &self.layout).is_err() {
            alloc = plan(false);
            within_budget(bytes(&alloc), &self.layout)?;
        }
        self.levels.truncate(sizes.len());
        for (l, (&[w, h], &a)) in sizes.iter().zip(&alloc).enumerate() {
            if let Some(tex) = self.levels.get_mut(l) {
                tex.resize([w, h, pages], a, bpp)?;
            } else {
                let mut tex = LevelTexture::zeroed(w, h, pages, bpp)?;
                tex.resize([w, h, pages], a, bpp)?;
                self.levels.push(tex);
            }
        }
        Ok(())
    }

    /// After resolutions changed on `changed` faces (and the mip chain was updated, giving
    /// `dirty_per_level`): follows the chain's number of levels, moves the faces into free
    /// blocks of their new classes (growing a class that lacks them: nothing else moves) and
    /// rewrites what changed. Only when the texture limits allow no more blocks is the atlas
    /// laid out again (then upload everything). On an error the atlas is unchanged or
    /// consistent with its own layout, never half updated.
    pub fn update_structure<S: ColorStorage>(
        &mut self,
        chain: &MipChain<S>,
        changed: &[u32],
        dirty_per_level: &[Vec<u32>],
    ) -> Result<StructureUpdate, AtlasError> {
        self.update_structure_within(chain, changed, dirty_per_level, f64::INFINITY)
    }

    /// [`Atlas::update_structure`], except that when the moves leave the textures more than
    /// `max_waste` times larger than the blocks need ([`Atlas::waste_ratio`]) the atlas is
    /// compacted at once ([`Atlas::compact`], a relayout) instead of writing the moved
    /// blocks first: what a compaction right after would throw away.
    pub fn update_structure_within<S: ColorStorage>(
        &mut self,
        chain: &MipChain<S>,
        changed: &[u32],
        dirty_per_level: &[Vec<u32>],
        max_waste: f64,
    ) -> Result<StructureUpdate, AtlasError> {
        let base = chain.base();
        let (mesh, res) = (base.mesh(), base.face_resolutions());
        let levels_before = self.layout.level_count();
        let levels = chain.level_count();
        let mark = self.layout.growth_mark();
        if levels != levels_before {
            self.layout.set_level_count(levels, res)?;
        }
        let prepared = match self.layout.prepare_reassign(mesh, res, changed) {
            Ok(p) => p,
            Err(AtlasError::NoRoom { .. }) => {
                self.layout.undo_growth(mark);
                *self = self.rebuilt(chain)?;
                #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
                let all = (0..self.layout.face_count() as u32).collect();
                return Ok(StructureUpdate { moved: all, relayout: true, ..StructureUpdate::default() });
            }
            Err(e) => {
                self.layout.undo_growth(mark);
                return Err(e);
            }
        };
        // Room for the grown layout's texels before any face moves; else take it all back.
        if let Err(e) = self.sync_textures() {
            self.layout.undo_growth(mark);
            self.sync_textures()?;
            return Err(e);
        }
        let r = self.layout.commit_reassign(mesh, res, prepared);
        let placed: Vec<usize> = r.moved.iter().map(|&f| f as usize).collect();
        choose_unpaired_corners(&mut self.layout, chain, &placed, self.format);
        // A compaction that fails leaves the atlas as it is: then write the moves.
        if self.waste_ratio() > max_waste && matches!(self.compact(chain, max_waste), Ok(true)) {
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            let all = (0..self.layout.face_count() as u32).collect();
            return Ok(StructureUpdate { moved: all, relayout: true, ..StructureUpdate::default() });
        }
        // New levels are written whole (not block by block); the others where faces changed.
        let mut per_level: Vec<Vec<u32>> = dirty_per_level.to_vec();
        per_level.resize(levels, Vec::new());
        let new_levels = levels_before.min(levels)..levels;
        for (l, level) in per_level.iter_mut().enumerate() {
            if new_levels.contains(&l) {
                level.clear();
            } else {
                level.extend(&r.moved);
            }
        }
        let mut update = self.update(chain, &per_level)?;
        for l in new_levels {
            if self.store == TexelStore::Kept {
                self.write_level(chain, l)?;
            }
            #[expect(clippy::cast_possible_truncation, reason = "few levels")]
            update.whole_levels.push(l as u32);
            let [w, h] = self.layout.level_size(l);
            update.bytes += u64::from(w)
                * u64::from(h)
                * u64::from(self.layout.page_count())
                * self.format.bytes_per_texel() as u64;
        }
        Ok(StructureUpdate { update, moved: r.moved, relayout: false, grown: r.grown })
    }

    /// The texels of the level textures (as laid out) over those a fresh layout of the
    /// same blocks would have: 1 when fresh, more by the blocks that resolution changes left
    /// free and the space growth leaves between bands.
    pub fn waste_ratio(&self) -> f64 {
        #[expect(clippy::cast_precision_loss, reason = "a ratio")]
        let r = self.layout.texel_count() as f64 / self.layout.fresh_texels().max(1) as f64;
        r
    }

    /// Stacks the blocks that hold faces again as a fresh layout does (no free blocks) when
    /// the textures are more than `max_waste` times what those blocks need
    /// ([`Atlas::waste_ratio`]); every face keeps its partner and its place in its block
    /// ([`AtlasLayout::repacked`]), so undoing a step after it restores the rendering.
    /// `chain` must agree with the layout (between steps). Returns whether it did.
    pub fn compact<S: ColorStorage>(&mut self, chain: &MipChain<S>, max_waste: f64) -> Result<bool, AtlasError> {
        if self.waste_ratio() <= max_waste {
            return Ok(false);
        }
        let layout = self.layout.repacked()?;
        *self = match self.store {
            TexelStore::Kept => Self::from_layout(chain, layout, self.format)?,
            TexelStore::Streamed => {
                Self { layout, format: self.format, levels: Vec::new(), store: TexelStore::Streamed }
            }
        };
        Ok(true)
    }

    /// Applies an edit: refreshes the mip chain for the faces that see changed base samples,
    /// then rewrites their blocks at every level.
    pub fn apply_edit<S: ColorStorage>(
        &mut self,
        chain: &mut MipChain<S>,
        dirty_faces: &[u32],
    ) -> Result<AtlasUpdate, AtlasError> {
        let per_level = chain.update(dirty_faces)?;
        self.update(chain, &per_level)
    }

    /// The layout.
    #[inline]
    pub fn layout(&self) -> &AtlasLayout {
        &self.layout
    }

    /// The texel format.
    #[inline]
    pub fn format(&self) -> TexelFormat {
        self.format
    }

    /// Level `level`'s texture (an atlas that keeps its texels; a streamed one has none:
    /// [`Atlas::level_texture`]).
    #[inline]
    pub fn level(&self, level: usize) -> &LevelTexture {
        &self.levels[level]
    }

    /// All levels' textures, finest first (empty for a streamed atlas).
    #[inline]
    pub fn levels(&self) -> &[LevelTexture] {
        &self.levels
    }

    /// Bytes of texel data over all levels.
    pub fn byte_size(&self) -> u64 {
        self.levels.iter().map(|l| l.data.len() as u64).sum()
    }

    /// Bytes of texel data over all levels as allocated (with spare capacity), and of the
    /// layout.
    pub fn allocated_bytes(&self) -> u64 {
        self.levels.iter().map(|l| l.data.capacity() as u64).sum::<u64>() + self.layout.heap_bytes()
    }
}

/// `Ok` when `bytes` of texels fit the byte budget of `layout`'s limits (equal is within).
fn within_budget(bytes: u64, layout: &AtlasLayout) -> Result<(), AtlasError> {
    let max_bytes = layout.options().limits.max_bytes;
    if bytes > max_bytes { Err(AtlasError::TooLarge { bytes, max_bytes }) } else { Ok(()) }
}

/// Gives each unpaired face among `faces` the frame corner whose extrapolated texels leave
/// [0, 1] least, summed over all levels (ties keep the lowest corner). Float formats store
/// the extrapolated texels exactly: there every face keeps corner 0, and nothing is searched.
fn choose_unpaired_corners<S: ColorStorage>(
    layout: &mut AtlasLayout,
    chain: &MipChain<S>,
    faces: &[usize],
    format: TexelFormat,
) {
    if !layout.options().keep_c3_in_range.unwrap_or(format.clamps()) {
        return;
    }
    for &f in faces {
        if layout.face(f).frame.partner.is_some() {
            continue;
        }
        let overflow = |corner: u8| chain.levels().iter().map(|lv| texels::c3_overflow(lv, f, corner)).sum::<f64>();
        let (o0, o1, o2) = (overflow(0), overflow(1), overflow(2));
        let best = if o0 <= o1 && o0 <= o2 {
            0
        } else if o1 <= o2 {
            1
        } else {
            2
        };
        layout.set_unpaired_corner(f, best);
    }
}
