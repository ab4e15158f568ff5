//! A level's texture written a few blocks at a time: [`super::Atlas::level_texture`] in
//! steps, so that a renderer can spread a whole upload over frames and keep drawing.

use super::layout::AtlasLayout;
use super::texels::{self, BlockScratch, LevelTexture};
use super::{TexelFormat, within_budget};
use crate::color::ColorStorage;
use crate::error::AtlasError;
use crate::mip::MipChain;

/// Level `level`'s texture of a layout, filled block by block from a mip chain
/// ([`LevelFill::fill`]); once every block is written it holds the same texels as
/// [`super::Atlas::level_texture`].
#[derive(Debug)]
pub struct LevelFill {
    level: usize,
    format: TexelFormat,
    texture: LevelTexture,
    next_block: usize,
    blocks: usize,
    scratch: BlockScratch,
}

impl LevelFill {
    /// An empty (all-zero) texture of level `level` of `layout`, in `format`; errors when the
    /// level does not exist or the texture is over the layout's byte budget.
    pub fn new(layout: &AtlasLayout, format: TexelFormat, level: usize) -> Result<Self, AtlasError> {
        if level >= layout.level_count() {
            return Err(AtlasError::Mismatch {
                detail: format!("level {level} of a {}-level layout", layout.level_count()),
            });
        }
        let [w, h] = layout.level_size(level);
        let bpp = format.bytes_per_texel();
        within_budget(u64::from(w) * u64::from(h) * u64::from(layout.page_count()) * bpp as u64, layout)?;
        let texture = LevelTexture::zeroed(w, h, layout.page_count(), bpp)?;
        Ok(Self {
            level,
            format,
            texture,
            next_block: 0,
            blocks: layout.blocks().len(),
            scratch: BlockScratch::default(),
        })
    }

    /// Writes the next blocks from `chain` (made for `layout`, the layout given to
    /// [`LevelFill::new`]) until about `texels` texels were written (at least one block when
    /// any is left). Returns the texels written ([`LevelFill::is_done`] says when all are).
    pub fn fill<S: ColorStorage>(
        &mut self,
        chain: &MipChain<S>,
        layout: &AtlasLayout,
        texels: u64,
    ) -> Result<u64, AtlasError> {
        if layout.level_count() != chain.level_count()
            || layout.level_size(self.level) != self.size()
            || layout.blocks().len() != self.blocks
        {
            return Err(AtlasError::Mismatch {
                detail: "the chain or the layout changed during a level's fill".into(),
            });
        }
        let colors = chain.level(self.level)?;
        let mut written = 0u64;
        while self.next_block < self.blocks && (written == 0 || written < texels) {
            texels::write_block(
                layout,
                self.next_block,
                self.level,
                colors,
                self.format,
                &mut self.texture,
                &mut self.scratch,
            )?;
            let side = u64::from(layout.block_rect(self.next_block, self.level)[2]);
            written += side * side;
            self.next_block += 1;
        }
        Ok(written)
    }

    /// Whether every block is written.
    pub fn is_done(&self) -> bool {
        self.next_block == self.blocks
    }

    /// The level filled.
    pub fn level(&self) -> usize {
        self.level
    }

    /// `[width, height]` of the texture.
    pub fn size(&self) -> [u32; 2] {
        [self.texture.width, self.texture.height]
    }

    /// The texture (complete once [`LevelFill::is_done`]).
    pub fn into_texture(self) -> LevelTexture {
        self.texture
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::atlas::{Atlas, LayoutOptions};
    use crate::color::{LinearRgba, Rgba16};
    use crate::mesh_colors::MeshColors;
    use crate::procedural::icosphere;
    use crate::resolution::Resolution;
    use std::sync::Arc;

    /// A fill in small steps writes the texels of the whole level at once, at every level,
    /// with mixed resolutions (blocks of several sizes) and a random color per sample.
    #[test]
    fn a_fill_in_steps_equals_the_whole_level() {
        let mesh = Arc::new(icosphere(2));
        let res: Vec<Resolution> =
            (0..mesh.face_count()).map(|f| Resolution::from_log2(u8::try_from(f % 4).unwrap()).unwrap()).collect();
        let mut colors: MeshColors<Rgba16> =
            MeshColors::with_resolutions(mesh, res, LinearRgba::new(1.0, 1.0, 1.0, 1.0)).unwrap();
        let mut seed = 7u64;
        colors
            .fill_with(|_| {
                seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
                let c = |s: u64| f64::from(u8::try_from((s >> 40) & 0xff).unwrap()) / 255.0;
                LinearRgba::new(c(seed), c(seed >> 8), c(seed >> 16), 1.0)
            })
            .unwrap();
        let chain = MipChain::new(colors).unwrap();
        let format = TexelFormat::Rgba8Unorm;
        let atlas = Atlas::build(&chain, LayoutOptions::default(), format).unwrap();
        let layout = atlas.layout();
        for level in 0..layout.level_count() {
            // The atlas that keeps its texels writes every level at once.
            let whole = atlas.level(level);
            assert!(whole.data.iter().any(|&b| b != 0), "level {level} has texels");
            let mut fill = LevelFill::new(layout, format, level).unwrap();
            let mut steps = 0;
            while !fill.is_done() {
                assert!(fill.fill(&chain, layout, 50).unwrap() > 0, "a step writes a block");
                steps += 1;
            }
            assert_eq!(fill.fill(&chain, layout, 50).unwrap(), 0, "nothing is left");
            assert!(steps > 3, "level {level} took {steps} steps");
            assert!(fill.into_texture().data == whole.data, "level {level} differs");
        }
        assert!(LevelFill::new(layout, format, layout.level_count()).is_err(), "no such level");
    }
}
