//! The hardware-filtered atlas (SPEC §5, the paper's contribution): mesh colors converted
//! into textures that ordinary GPU bilinear filtering samples exactly as the atlas-bilinear
//! reference, one texture array per mip level, kept up to date block by block while painting.
//!
//! * [`AtlasLayout`] places every face: pairs sharing a diagonal in one square block
//!   ([`pairing`]), resolution classes stacked so that one 4D coordinate per corner gives every
//!   level's coordinate, pages within the texture limits.
//! * [`Atlas`] holds the texel data of every level in one [`TexelFormat`], builds it from a
//!   [`MipChain`], rewrites only the blocks of changed faces and reports the dirty rectangles.
//! * [`Atlas::sample_bilinear`] and friends are the CPU sampler that does what texture
//!   hardware does (optionally with quantised weights), the bridge between the f64 reference
//!   and the GPU.
//!
//! The derivations are in `core/docs/atlas.md`.

mod format;
mod layout;
pub mod measure;
pub mod pairing;
mod sampler;
mod texels;

pub use format::TexelFormat;
pub use layout::{
    AtlasBlock, AtlasLayout, AtlasLimits, CLASSES, Coord4, FacePlacement, LayoutOptions, LayoutPlan, NO_FACE,
    Reassignment,
};
pub use sampler::WeightPrecision;
pub use texels::LevelTexture;

use crate::color::ColorStorage;
use crate::error::AtlasError;
use crate::mip::MipChain;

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
}

/// The atlas: layout plus texel data of every level.
#[derive(Debug, Clone)]
pub struct Atlas {
    layout: AtlasLayout,
    format: TexelFormat,
    levels: Vec<LevelTexture>,
}

impl Atlas {
    /// Lays out and fills the atlas of `chain` in `format`. Unpaired faces get the diagonal
    /// that keeps their extrapolated texels closest to [0, 1] (which matters for RGBA8).
    pub fn build<S: ColorStorage>(
        chain: &MipChain<S>,
        options: LayoutOptions,
        format: TexelFormat,
    ) -> Result<Self, AtlasError> {
        let base = chain.base();
        let plan = LayoutPlan::new(base.face_resolutions(), chain.level_count(), &options);
        Self::build_with_plan(chain, options, format, plan)
    }

    fn build_with_plan<S: ColorStorage>(
        chain: &MipChain<S>,
        options: LayoutOptions,
        format: TexelFormat,
        plan: LayoutPlan,
    ) -> Result<Self, AtlasError> {
        let base = chain.base();
        let mut layout = AtlasLayout::with_plan(base.mesh(), base.face_resolutions(), options, plan)?;
        let all: Vec<usize> = (0..layout.face_count()).collect();
        choose_unpaired_corners(&mut layout, chain, &all);
        Self::from_layout(chain, layout, format)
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
        let bytes = layout.texel_count() * format.bytes_per_texel() as u64;
        let max_bytes = layout.options().limits.max_bytes;
        if bytes > max_bytes {
            return Err(AtlasError::TooLarge { bytes, max_bytes });
        }
        let mut levels = Vec::with_capacity(layout.level_count());
        for l in 0..layout.level_count() {
            let [width, height] = layout.level_size(l);
            let len = width as usize * height as usize * layout.page_count() as usize * format.bytes_per_texel();
            let mut data = Vec::new();
            data.try_reserve_exact(len).map_err(|_| AtlasError::OutOfMemory { bytes: len as u64 })?;
            data.resize(len, 0);
            levels.push(LevelTexture { width, height, layers: layout.page_count(), data });
        }
        let mut atlas = Self { layout, format, levels };
        atlas.rebuild_texels(chain)?;
        Ok(atlas)
    }

    /// Rewrites every block at every level from `chain` (the layout stays).
    pub fn rebuild_texels<S: ColorStorage>(&mut self, chain: &MipChain<S>) -> Result<(), AtlasError> {
        if chain.level_count() != self.layout.level_count() {
            return Err(AtlasError::Mismatch {
                detail: "the mip chain's levels differ from the atlas layout's; rebuild".into(),
            });
        }
        let mut grid = Vec::new();
        for l in 0..self.levels.len() {
            let colors = chain.level(l)?;
            for b in 0..self.layout.blocks().len() {
                texels::write_block(&self.layout, b, l, colors, self.format, &mut self.levels[l], &mut grid)?;
            }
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
        if chain.level_count() != self.layout.level_count() || dirty_per_level.len() > self.levels.len() {
            return Err(AtlasError::Mismatch {
                detail: "the mip chain's levels differ from the atlas layout's; rebuild".into(),
            });
        }
        let mut update = AtlasUpdate::default();
        let mut grid = Vec::new();
        let bpp = self.format.bytes_per_texel() as u64;
        for (l, faces) in dirty_per_level.iter().enumerate() {
            let mut blocks: Vec<u32> = Vec::with_capacity(faces.len());
            for &f in faces {
                if f as usize >= self.layout.face_count() {
                    return Err(AtlasError::Mismatch { detail: format!("face {f} is not in the layout") });
                }
                blocks.push(self.layout.face(f as usize).block);
            }
            blocks.sort_unstable();
            blocks.dedup();
            let colors = chain.level(l)?;
            for b in blocks {
                texels::write_block(&self.layout, b as usize, l, colors, self.format, &mut self.levels[l], &mut grid)?;
                let [x, y, s] = self.layout.block_rect(b as usize, l);
                #[expect(clippy::cast_possible_truncation, reason = "few levels")]
                let level = l as u32;
                update.rects.push(DirtyRect {
                    level,
                    page: self.layout.blocks()[b as usize].page,
                    x,
                    y,
                    width: s,
                    height: s,
                });
                update.bytes += u64::from(s) * u64::from(s) * bpp;
            }
        }
        update.rects.sort_unstable();
        Ok(update)
    }

    /// After resolutions changed on `changed` faces (and the mip chain was updated, giving
    /// `dirty_per_level`): moves the faces into free blocks of their new classes and rewrites
    /// what changed, or, when a class has no room left (or the chain's level count changed),
    /// lays the atlas out again with twice the reserve. Returns the update, the faces whose
    /// coordinates changed, and whether a new layout was made (then upload everything).
    pub fn update_structure<S: ColorStorage>(
        &mut self,
        chain: &MipChain<S>,
        changed: &[u32],
        dirty_per_level: &[Vec<u32>],
    ) -> Result<StructureUpdate, AtlasError> {
        let base = chain.base();
        let mut reassigned = None;
        if chain.level_count() == self.layout.level_count() {
            // `reassign` checks for room before it changes anything.
            match self.layout.reassign(base.mesh(), base.face_resolutions(), changed) {
                Ok(r) => reassigned = Some(r),
                Err(AtlasError::NoRoom { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        let Some(r) = reassigned else {
            let options = *self.layout.options();
            let mut plan = LayoutPlan::new(base.face_resolutions(), chain.level_count(), &options);
            for (k, slot) in plan.reserve.iter_mut().enumerate() {
                *slot = (*slot).max(self.layout.plan().reserve.get(k).copied().unwrap_or(0).saturating_mul(2));
            }
            *self = Self::build_with_plan(chain, options, self.format, plan)?;
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            let all = (0..self.layout.face_count() as u32).collect();
            return Ok(StructureUpdate { update: AtlasUpdate::default(), moved: all, relayout: true });
        };
        let placed: Vec<usize> = r.moved.iter().map(|&f| f as usize).collect();
        choose_unpaired_corners(&mut self.layout, chain, &placed);
        let mut per_level: Vec<Vec<u32>> = dirty_per_level.to_vec();
        per_level.resize(chain.level_count(), Vec::new());
        for level in &mut per_level {
            level.extend(&r.moved);
        }
        let update = self.update(chain, &per_level)?;
        Ok(StructureUpdate { update, moved: r.moved, relayout: false })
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

    /// Level `level`'s texture.
    #[inline]
    pub fn level(&self, level: usize) -> &LevelTexture {
        &self.levels[level]
    }

    /// All levels' textures, finest first.
    #[inline]
    pub fn levels(&self) -> &[LevelTexture] {
        &self.levels
    }

    /// Bytes of texel data over all levels.
    pub fn byte_size(&self) -> u64 {
        self.levels.iter().map(|l| l.data.len() as u64).sum()
    }
}

/// Gives each unpaired face among `faces` the frame corner whose extrapolated texels leave
/// [0, 1] least, summed over all levels (ties keep the lowest corner).
fn choose_unpaired_corners<S: ColorStorage>(layout: &mut AtlasLayout, chain: &MipChain<S>, faces: &[usize]) {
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
