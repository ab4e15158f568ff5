//! Writing one block's texels at one level: the faces' lattice values in their frames, the
//! extrapolated texels `c3 = c1 + c2 - c0` of an unpaired diagonal, the partner's samples of
//! a paired one, and the padding (each gutter texel is a copy of the nearest block texel).

use crate::color::{ColorStorage, LinearRgba};
use crate::error::AtlasError;
use crate::lattice::lattice_points;
use crate::mesh_colors::MeshColors;

use super::format::TexelFormat;
use super::layout::{AtlasLayout, NO_FACE};

/// One level's texture: `layers` pages of `width` by `height` texels, rows top to bottom,
/// in an allocation of `stride` texels per row and `rows` rows per page (at least `width`
/// and `height`), so that a layout that grows does not move the texels every time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LevelTexture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Pages (array layers).
    pub layers: u32,
    /// Texels per row as allocated (`>= width`).
    pub stride: u32,
    /// Rows per page as allocated (`>= height`).
    pub rows: u32,
    /// Texel bytes, layer after layer, row after row: `layers * rows * stride` texels.
    pub data: Vec<u8>,
}

impl LevelTexture {
    /// An all-zero texture of exactly `width` by `height` by `layers`.
    pub(crate) fn zeroed(width: u32, height: u32, layers: u32, bpp: usize) -> Result<Self, AtlasError> {
        let len = width as usize * height as usize * layers as usize * bpp;
        let mut data = Vec::new();
        data.try_reserve_exact(len).map_err(|_| AtlasError::OutOfMemory { bytes: len as u64 })?;
        data.resize(len, 0);
        Ok(Self { width, height, layers, stride: width, rows: height, data })
    }

    /// Byte offset of texel `(x, y)` of page `page`.
    #[inline]
    pub fn offset(&self, page: u32, x: u32, y: u32, bytes_per_texel: usize) -> usize {
        ((page as usize * self.rows as usize + y as usize) * self.stride as usize + x as usize) * bytes_per_texel
    }

    /// The texels of `width` by `height` by `layers`, without the allocation's spare rows and
    /// columns (what a texture of exactly that size holds).
    pub fn compact(&self, bytes_per_texel: usize) -> Vec<u8> {
        let row = self.width as usize * bytes_per_texel;
        let mut out = Vec::with_capacity(row * self.height as usize * self.layers as usize);
        for page in 0..self.layers {
            for y in 0..self.height {
                let at = self.offset(page, 0, y, bytes_per_texel);
                out.extend_from_slice(&self.data[at..at + row]);
            }
        }
        out
    }

    /// The allocation (`stride`, `rows`) a texture of `width` by `height` needs: the current
    /// one when it is large enough, else one with an eighth more rows than asked for when
    /// `headroom` (growth is amortised), or exactly the size.
    pub(crate) fn allocation_for(&self, width: u32, height: u32, headroom: bool) -> (u32, u32) {
        if width <= self.stride && height <= self.rows {
            return (self.stride, self.rows);
        }
        let stride = width.max(self.stride);
        let rows = if height <= self.rows {
            self.rows
        } else if headroom {
            height + height / 8
        } else {
            height
        };
        (stride, rows)
    }

    /// Makes the texture `width` by `height` by `layers` in an allocation of `stride` by
    /// `rows` ([`LevelTexture::allocation_for`]). When the allocation stays, only the sizes
    /// change; else the texels move into a new allocation. Texels outside the old size are
    /// zero.
    pub(crate) fn resize(
        &mut self,
        [width, height, layers]: [u32; 3],
        [stride, rows]: [u32; 2],
        bpp: usize,
    ) -> Result<(), AtlasError> {
        if stride == self.stride && rows == self.rows {
            if layers != self.layers {
                let len = self.rows as usize * self.stride as usize * layers as usize * bpp;
                if len > self.data.len() {
                    self.data
                        .try_reserve_exact(len - self.data.len())
                        .map_err(|_| AtlasError::OutOfMemory { bytes: len as u64 })?;
                }
                self.data.resize(len, 0);
            }
            self.clear_outside(width, height, layers.min(self.layers), bpp);
            (self.width, self.height, self.layers) = (width, height, layers);
            return Ok(());
        }
        let len = rows as usize * stride as usize * layers as usize * bpp;
        let mut data = Vec::new();
        data.try_reserve_exact(len).map_err(|_| AtlasError::OutOfMemory { bytes: len as u64 })?;
        data.resize(len, 0);
        let (keep_w, keep_h) = (self.width.min(width) as usize * bpp, self.height.min(height));
        for page in 0..self.layers.min(layers) {
            for y in 0..keep_h {
                let from = self.offset(page, 0, y, bpp);
                let to = ((page as usize * rows as usize + y as usize) * stride as usize) * bpp;
                data[to..to + keep_w].copy_from_slice(&self.data[from..from + keep_w]);
            }
        }
        *self = Self { width, height, layers, stride, rows, data };
        Ok(())
    }

    /// Zeroes the texels of the first `layers` pages outside `width` by `height` that the
    /// current size covers (so that shrinking and growing again exposes no stale texels).
    fn clear_outside(&mut self, width: u32, height: u32, layers: u32, bpp: usize) {
        if width >= self.width && height >= self.height {
            return;
        }
        for page in 0..layers {
            for y in 0..self.height {
                let from = if y < height { width.min(self.width) } else { 0 };
                let (a, b) = (self.offset(page, from, y, bpp), self.offset(page, self.width, y, bpp));
                self.data[a..b].fill(0);
            }
        }
    }
}

/// The valid texel that gutter or unused texel `(x, y)` of an `R`-block copies.
#[inline]
fn valid_texel(x: i64, y: i64, r: i64, paired: bool) -> (i64, i64) {
    let (x, y) = (x.clamp(0, r), y.clamp(0, r));
    if paired || x + y <= r + 1 {
        return (x, y);
    }
    let d = (x + y - r - 1 + 1) / 2;
    (x - d, y - d)
}

/// The face's values in its frame at level resolution `r`, for `x + y <= r`, stored at
/// `x + y * (r + 1)`.
fn fill_face<S: ColorStorage>(colors: &MeshColors<S>, face: usize, corner: u8, r: u32, grid: &mut [LinearRgba]) {
    for (x, y) in lattice_points(r) {
        grid[(x + y * (r + 1)) as usize] = colors.rotated_lattice_value(face, corner, x, y);
    }
}

/// Scratch space of block writing, kept between blocks.
#[derive(Debug, Default)]
pub(crate) struct BlockScratch {
    grid: Vec<LinearRgba>,
    encoded: Vec<u8>,
}

/// Writes the padded square of block `block` of `layout` at `level` from `colors` (that level
/// of the mip chain) into `data`: its top-left texel at byte `origin`, rows `row_stride` bytes
/// apart. A free block writes nothing (returns `false`). Each lattice value is rounded and
/// encoded once; the gutter and the unused corner copy the encoded bytes.
pub(crate) fn write_block_into<S: ColorStorage>(
    layout: &AtlasLayout,
    block: usize,
    level: usize,
    colors: &MeshColors<S>,
    format: TexelFormat,
    scratch: &mut BlockScratch,
    (data, origin, row_stride): (&mut [u8], usize, usize),
) -> Result<bool, AtlasError> {
    let b = layout.blocks()[block];
    if b.faces[0] == NO_FACE {
        return Ok(false); // a free block: nothing reads it
    }
    let a = b.faces[0] as usize;
    let r = colors.face_resolution(a).segments();
    let expected = 1u32 << (b.log2 as usize).saturating_sub(level);
    if r != expected {
        return Err(AtlasError::Mismatch {
            detail: format!("face {a} has R = {r} at level {level}, the layout expects {expected}"),
        });
    }
    let n = (r + 1) as usize;
    let bpp = format.bytes_per_texel();
    let grid = &mut scratch.grid;
    grid.clear();
    grid.resize(n * n, LinearRgba::ZERO);
    let place_a = layout.face(a);
    fill_face(colors, a, place_a.frame.corner, r, grid);
    let paired = b.faces[1] != NO_FACE;
    if paired {
        let pb = b.faces[1] as usize;
        let slots = layout.face(pb).corners;
        for y in 0..=r {
            for x in (r - y + 1)..=r {
                // Weights on the partner's corners: far corner x+y-R, A's v1 R-y, A's v2 R-x.
                let t = slots.map(|s| match s {
                    1 => r - y,
                    2 => r - x,
                    _ => x + y - r,
                });
                grid[x as usize + y as usize * n] = colors.lattice_value(pb, t[1], t[2]);
            }
        }
    }
    // Every value is encoded once (encoding rounds); the gutter and the unused corner copy
    // the encoded bytes.
    let encoded = &mut scratch.encoded;
    encoded.clear();
    encoded.resize(n * n * bpp, 0);
    for y in 0..n {
        let end = if paired { n } else { n - y };
        for x in 0..end {
            let i = x + y * n;
            format.encode(grid[i], &mut encoded[i * bpp..(i + 1) * bpp]);
        }
    }
    if !paired {
        // Just beyond the diagonal: c3 = c1 + c2 - c0 of the rounded texels, so that the
        // stored values make bilinear as nearly linear as the format allows.
        for y in 1..n {
            let x = n - y;
            let rounded = |i: usize| format.decode(&encoded[i * bpp..(i + 1) * bpp]);
            let c3 = rounded(x + (y - 1) * n) + rounded(x - 1 + y * n) - rounded(x - 1 + (y - 1) * n);
            let i = x + y * n;
            format.encode(c3, &mut encoded[i * bpp..(i + 1) * bpp]);
        }
    }
    let size = layout.block_rect(block, level)[2];
    let pad = i64::from(layout.options().padding);
    for by in 0..size {
        let row = origin + by as usize * row_stride;
        for bx in 0..size {
            let (x, y) = valid_texel(i64::from(bx) - pad, i64::from(by) - pad, i64::from(r), paired);
            #[expect(clippy::cast_sign_loss, clippy::cast_possible_truncation, reason = "valid texels are in 0..=r")]
            let from = (x as usize + y as usize * n) * bpp;
            let to = row + bx as usize * bpp;
            data[to..to + bpp].copy_from_slice(&encoded[from..from + bpp]);
        }
    }
    Ok(true)
}

/// Writes block `block` of `layout` at `level` from `colors` into `texture`, where the layout
/// places it.
pub(crate) fn write_block<S: ColorStorage>(
    layout: &AtlasLayout,
    block: usize,
    level: usize,
    colors: &MeshColors<S>,
    format: TexelFormat,
    texture: &mut LevelTexture,
    scratch: &mut BlockScratch,
) -> Result<(), AtlasError> {
    let [ox, oy, _] = layout.block_rect(block, level);
    let bpp = format.bytes_per_texel();
    let origin = texture.offset(layout.blocks()[block].page, ox, oy, bpp);
    let row_stride = texture.stride as usize * bpp;
    write_block_into(layout, block, level, colors, format, scratch, (&mut texture.data, origin, row_stride))?;
    Ok(())
}

/// How far the extrapolated texels of an unpaired face leave [0, 1] in `frame` corner
/// `corner`, summed over its diagonal cells and channels (0 when all are in range).
pub(crate) fn c3_overflow<S: ColorStorage>(colors: &MeshColors<S>, face: usize, corner: u8) -> f64 {
    let r = colors.face_resolution(face).segments();
    let mut total = 0.0;
    for b in 0..r {
        let a = r - 1 - b;
        let v = |x, y| colors.rotated_lattice_value(face, corner, x, y);
        let c3 = v(a + 1, b) + v(a, b + 1) - v(a, b);
        total += c3.0.iter().map(|&c| (c - 1.0).max(0.0) + (-c).max(0.0)).sum::<f64>();
    }
    total
}

#[cfg(test)]
mod tests {
    use super::LevelTexture;

    #[test]
    fn an_allocation_grows_by_an_eighth_only_when_it_must_grow() {
        let tex = LevelTexture::zeroed(8, 100, 1, 4).unwrap();
        // Within the allocation: it stays.
        assert_eq!(tex.allocation_for(8, 60, true), (8, 100));
        // Taller: an eighth more rows than asked for with headroom, exactly the rows without.
        assert_eq!(tex.allocation_for(8, 200, true), (8, 225));
        assert_eq!(tex.allocation_for(8, 200, false), (8, 200));
        // Wider only: the rows stay, the stride follows the width.
        assert_eq!(tex.allocation_for(16, 90, true), (16, 100));
    }
}
