//! Bands: runs of rows of one class's blocks on one page, where a new band goes, and the
//! packing of a fresh layout's classes into bands at a page width.
//!
//! A band's top at level `l` is `scaled_y / 2^min(l, k) + offset_y` (`scaled_y` divisible by
//! `2^k`), so every block in it keeps the 4D coordinate form. Bands never overlap at any
//! level when each new one starts at or below every earlier band's bottom *at every level*:
//! bottoms only move up as the level rises (live classes shrink, frozen ones stay), so the
//! last band placed on a page is its lowest at every level and may grow downwards freely.
//! A new band takes the `(scaled_y, offset_y)` that leaves the least empty space above it,
//! summed over the levels; after finer classes that is the exact stack of
//! `core/docs/atlas.md` (no gap at its own levels), so a fresh layout is the static one.

use super::{AtlasLimits, CLASSES, LayoutOptions, block_size};
use crate::error::AtlasError;

/// One run of rows of blocks of class `log2` on page `page`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Band {
    pub page: u32,
    pub log2: u8,
    pub scaled_y: u32,
    pub offset_y: u32,
    pub rows: u32,
    pub cols: u32,
    /// Blocks in the band (the last row may be partly empty).
    pub slots: u32,
}

impl Band {
    /// Top edge at `level`.
    #[inline]
    pub fn top(&self, level: usize) -> u32 {
        (self.scaled_y >> level.min(self.log2 as usize)) + self.offset_y
    }

    /// Bottom edge (exclusive) at `level`.
    #[inline]
    pub fn bottom(&self, level: usize, pad: u32) -> u32 {
        self.top(level) + self.rows * block_size(self.log2, level, pad)
    }

    /// Width used at `level`.
    #[inline]
    pub fn width(&self, level: usize, pad: u32) -> u32 {
        self.cols.min(self.slots) * block_size(self.log2, level, pad)
    }

    /// Origin of slot `t`: `(scaled, offset)`.
    #[inline]
    pub fn origin(&self, t: u32, pad: u32) -> ([u32; 2], [u32; 2]) {
        let k = u32::from(self.log2);
        let (col, row) = (t % self.cols, t / self.cols);
        ([col << k, self.scaled_y + (row << k)], [col * (1 + 2 * pad), self.offset_y + row * (1 + 2 * pad)])
    }
}

/// Bottom of the lowest band of `page` at every level (0 where the page is empty).
pub(super) fn page_heights(bands: &[Band], page: u32, pad: u32) -> [u32; CLASSES] {
    let mut h = [0u32; CLASSES];
    for b in bands.iter().filter(|b| b.page == page) {
        for (l, slot) in h.iter_mut().enumerate() {
            *slot = (*slot).max(b.bottom(l, pad));
        }
    }
    h
}

/// Where a band of class `k` goes below content of heights `h`: the `(scaled_y, offset_y)`
/// whose top lies at or below `h` at every level with the least space left between, summed
/// over the levels (ties: the higher top at level 0).
pub(super) fn band_origin(h: &[u32; CLASSES], k: u8) -> (u32, u32) {
    let k = usize::from(k);
    let mut best = (u64::MAX, u32::MAX, 0u32, 0u32);
    // top(l) = m * 2^(k - min(l, k)) + o with scaled_y = m * 2^k.
    let coefficient = |l: usize| 1u32 << (k - l.min(k));
    for m in 0..=(h[0] >> k) {
        let o = (0..CLASSES).map(|l| h[l].saturating_sub(m * coefficient(l))).max().unwrap_or(0);
        let waste: u64 = (0..CLASSES).map(|l| u64::from(m * coefficient(l) + o - h[l])).sum();
        let top0 = m * coefficient(0) + o;
        if (waste, top0) < (best.0, best.1) {
            best = (waste, top0, m << k, o);
        }
        if o == 0 {
            break; // larger m only lowers the band further
        }
    }
    (best.2, best.3)
}

/// A band of up to `rows` rows of class `k` (`cols` blocks a row) below what `page` holds,
/// as many rows as the page's height limit allows (`None` when not one fits).
pub(super) fn place_band(
    bands: &[Band],
    page: u32,
    k: u8,
    rows: u32,
    cols: u32,
    pad: u32,
    max_height: u32,
) -> Option<Band> {
    let h = page_heights(bands, page, pad);
    let (scaled_y, offset_y) = band_origin(&h, k);
    let top0 = scaled_y + offset_y;
    let fit = max_height.saturating_sub(top0) / block_size(k, 0, pad);
    let rows = rows.min(fit);
    (rows > 0).then_some(Band { page, log2: k, scaled_y, offset_y, rows, cols, slots: 0 })
}

/// The bands, page count and page width a fresh layout of `counts` blocks per class has:
/// one roughly square page when everything fits, else full-size pages; classes stacked from
/// the finest, each continued on a new page when the page is full.
pub(super) fn pack_classes(
    counts: &[u64; CLASSES],
    options: &LayoutOptions,
) -> Result<(Vec<Band>, u32, u32), AtlasError> {
    let (l, pad) = (options.limits, options.padding);
    let classes = || (0..CLASSES).rev().filter(|&k| counts[k] > 0);
    #[expect(clippy::cast_possible_truncation, reason = "k < CLASSES")]
    let side = |k: usize| block_size(k as u8, 0, pad);
    let largest = classes().map(side).max().unwrap_or(1);
    if largest > l.max_page_size {
        return Err(AtlasError::BlockTooLarge { block_size: largest, max_page_size: l.max_page_size });
    }
    let area: u64 = classes().map(|k| counts[k] * u64::from(side(k)).pow(2)).sum();
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, clippy::cast_precision_loss, reason = "texels")]
    let mut width = ((area as f64).sqrt().ceil() as u32).max(largest).max(options.min_page_width).min(l.max_page_size);
    loop {
        match pack_at_width(counts, width, l, pad) {
            Ok((bands, pages)) => {
                let height = page_heights(&bands, 0, pad)[0];
                if (pages == 1 && height <= width.saturating_add(width / 2)) || width == l.max_page_size {
                    return Ok((bands, pages, width));
                }
            }
            Err(e) if width == l.max_page_size => return Err(e),
            Err(_) => {}
        }
        width = (width + width / 8 + 8).min(l.max_page_size);
    }
}

/// Bands of `counts` blocks per class at page width `width`, finest class first.
fn pack_at_width(
    counts: &[u64; CLASSES],
    width: u32,
    limits: AtlasLimits,
    pad: u32,
) -> Result<(Vec<Band>, u32), AtlasError> {
    let mut bands: Vec<Band> = Vec::new();
    let mut page = 0u32;
    for k in (0..CLASSES).rev() {
        #[expect(clippy::cast_possible_truncation, reason = "k < CLASSES")]
        let class = k as u8;
        let mut left = counts[k];
        let s0 = block_size(class, 0, pad);
        let cols = width / s0;
        if left > 0 && cols == 0 {
            return Err(AtlasError::BlockTooLarge { block_size: s0, max_page_size: width });
        }
        while left > 0 {
            let rows_wanted = u32::try_from(left.div_ceil(u64::from(cols))).unwrap_or(u32::MAX);
            let Some(mut band) = place_band(&bands, page, class, rows_wanted, cols, pad, limits.max_page_size) else {
                page += 1;
                if page >= limits.max_pages {
                    return Err(AtlasError::TooManyPages { max_pages: limits.max_pages });
                }
                continue;
            };
            let take = left.min(u64::from(band.rows) * u64::from(cols));
            let take32 = u32::try_from(take).map_err(|_| AtlasError::TooManyBlocks)?;
            band.slots = take32;
            band.rows = take32.div_ceil(cols);
            bands.push(band);
            left -= take;
        }
    }
    Ok((bands, page + 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn after_finer_classes_a_band_is_the_exact_stack() {
        // Class 4 rows, then class 2: the class-2 band's top equals the class-4 bottom at
        // levels 0..=2.
        let pad = 1;
        let first = Band { page: 0, log2: 4, scaled_y: 0, offset_y: 0, rows: 3, cols: 5, slots: 15 };
        let h = page_heights(&[first], 0, pad);
        let (s, o) = band_origin(&h, 2);
        let second = Band { page: 0, log2: 2, scaled_y: s, offset_y: o, rows: 1, cols: 5, slots: 5 };
        for l in 0..=2 {
            assert_eq!(second.top(l), first.bottom(l, pad), "level {l}");
        }
        for l in 0..CLASSES {
            assert!(second.top(l) >= first.bottom(l, pad), "level {l}");
        }
    }

    #[test]
    fn a_finer_band_below_a_frozen_one_never_overlaps_it() {
        let pad = 1;
        for (k_above, k_below) in [(0u8, 6u8), (2, 5), (3, 3), (6, 0), (1, 4)] {
            let above = Band { page: 0, log2: k_above, scaled_y: 0, offset_y: 7, rows: 5, cols: 3, slots: 15 };
            let h = page_heights(&[above], 0, pad);
            let (s, o) = band_origin(&h, k_below);
            assert_eq!(s % (1 << k_below), 0);
            let below = Band { page: 0, log2: k_below, scaled_y: s, offset_y: o, rows: 4, cols: 3, slots: 12 };
            for l in 0..CLASSES {
                assert!(below.top(l) >= above.bottom(l, pad), "{k_above} above {k_below}: level {l}");
            }
        }
    }
}
