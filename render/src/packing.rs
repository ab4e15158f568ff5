//! Packing of the atlas's mip levels into one 2D array texture, so that a trilinear lookup is
//! two bilinear lookups in the same texture at two level origins, with no choice of texture
//! per pixel (a renderer that runs every branch under a mask pays for each level's lookup).
//!
//! Level 0's pages are layers `0..pages` at origin `(0, 0)`. The coarser levels are
//! shelf-packed into a strip, which goes below level 0 or to its right in the same layers when
//! the texture stays within the device's size limit, and otherwise into further groups of
//! `pages` layers of level 0's size. Page `p` of level `l` is layer `first_layer_l + p` at
//! `origin_l`; a block's padding keeps every lookup inside its level's rectangle, so the
//! neighbouring level's texels are never read.

use crate::error::RenderError;

/// Where one level's pages sit in the packed texture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LevelPlacement {
    /// Texel position of the level's page corner.
    pub origin: [u32; 2],
    /// The layer that holds the level's page 0.
    pub first_layer: u32,
    /// The level's page size in texels.
    pub size: [u32; 2],
}

/// A packed texture's size and every level's place in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LevelPacking {
    /// Width and height of the texture.
    pub size: [u32; 2],
    /// Array layers used (before any backend minimum).
    pub layers: u32,
    /// One placement per level, finest first.
    pub levels: Vec<LevelPlacement>,
}

impl LevelPacking {
    /// Texels of the packed texture over all its layers.
    pub fn texel_count(&self) -> u64 {
        u64::from(self.size[0]) * u64::from(self.size[1]) * u64::from(self.layers)
    }
}

/// Positions of `rects` shelf-packed into a strip `width` wide; a shelf that would end below
/// `bin_height` starts a new bin. Returns `(x, y, bin)` per rect and the height used in the
/// last bin.
fn shelf_pack(rects: &[[u32; 2]], width: u32, bin_height: u32) -> (Vec<(u32, u32, u32)>, u32) {
    // Shelves of the current bin: (y, height, next free x).
    let mut shelves: Vec<(u32, u32, u32)> = Vec::new();
    let mut bin = 0u32;
    let mut out = Vec::with_capacity(rects.len());
    for &[w, h] in rects {
        if let Some(shelf) = shelves.iter_mut().find(|s| s.2 + w <= width && h <= s.1) {
            out.push((shelf.2, shelf.0, bin));
            shelf.2 += w;
            continue;
        }
        let mut y = shelves.last().map_or(0, |s| s.0 + s.1);
        if y > 0 && y + h > bin_height {
            bin += 1;
            shelves.clear();
            y = 0;
        }
        shelves.push((y, h, w));
        out.push((0, y, bin));
    }
    let used = shelves.last().map_or(0, |s| s.0 + s.1);
    (out, used)
}

/// Packs levels of sizes `level_sizes` (finest first, `pages` pages each) into one texture of
/// at most `max_dimension` texels a side and `max_layers` layers, taking the smallest of the
/// arrangements that fit.
pub fn pack_levels(
    level_sizes: &[[u32; 2]],
    pages: u32,
    max_dimension: u32,
    max_layers: u32,
) -> Result<LevelPacking, RenderError> {
    pack_levels_in(level_sizes, pages, max_dimension, max_layers, 1)
}

/// [`pack_levels`] for a texture that has at least `min_layers` layers whatever it holds
/// (wgpu's GL backend: 2): layers up to that many cost nothing extra, so the coarse levels
/// go there when that is smaller than a strip beside level 0.
pub fn pack_levels_in(
    level_sizes: &[[u32; 2]],
    pages: u32,
    max_dimension: u32,
    max_layers: u32,
    min_layers: u32,
) -> Result<LevelPacking, RenderError> {
    let Some(&[w0, h0]) = level_sizes.first() else {
        return Err(RenderError::Empty("an atlas without levels"));
    };
    let width = level_sizes.iter().map(|s| s[0]).max().unwrap_or(w0);
    let height = level_sizes.iter().map(|s| s[1]).max().unwrap_or(h0);
    if width.max(height) > max_dimension {
        return Err(RenderError::DeviceLimit {
            what: "texture size",
            needed: width.max(height),
            allowed: max_dimension,
        });
    }
    let coarse = &level_sizes[1..];
    let level0 = LevelPlacement { origin: [0, 0], first_layer: 0, size: [w0, h0] };
    let mut candidates = Vec::new();
    // The strip below level 0 (shelves across the width) and to its right (shelves down the
    // height: the same packing transposed), both in level 0's layers. The strip may be wider
    // than level 0 where that saves rows: widths of level 0 and of every row of the first levels.
    let transposed: Vec<[u32; 2]> = coarse.iter().map(|s| [s[1], s[0]]).collect();
    for (rects, across, along, transpose) in [(coarse, width, height, false), (&transposed[..], height, width, true)] {
        let mut strip_widths = vec![across];
        let mut row = 0u32;
        for r in rects {
            row = row.saturating_add(r[0]);
            if row > across {
                strip_widths.push(row);
            }
        }
        for strip in strip_widths {
            if strip > max_dimension {
                continue;
            }
            let (placed, used) = shelf_pack(rects, strip, u32::MAX);
            if along.checked_add(used).is_none_or(|a| a > max_dimension) {
                continue;
            }
            let mut levels = vec![level0];
            levels.extend(coarse.iter().zip(&placed).map(|(&size, &(x, y, _))| LevelPlacement {
                origin: if transpose { [along + y, x] } else { [x, along + y] },
                first_layer: 0,
                size,
            }));
            let (a, b) = (strip.max(across), along + used);
            candidates.push(LevelPacking { size: if transpose { [b, a] } else { [a, b] }, layers: pages, levels });
        }
    }
    // Further groups of `pages` layers, each the size of level 0.
    let (binned, _) = shelf_pack(coarse, width, height);
    let groups = binned.iter().map(|b| b.2 + 1).max().unwrap_or(0);
    let mut levels = vec![level0];
    levels.extend(coarse.iter().zip(&binned).map(|(&size, &(x, y, bin))| LevelPlacement {
        origin: [x, y],
        first_layer: pages * (1 + bin),
        size,
    }));
    candidates.push(LevelPacking { size: [width, height], layers: pages * (1 + groups), levels });
    candidates.retain(|c| c.layers <= max_layers);
    let allocated =
        |c: &LevelPacking| u64::from(c.size[0]) * u64::from(c.size[1]) * u64::from(c.layers.max(min_layers));
    candidates.into_iter().min_by_key(|c| (allocated(c), c.layers)).ok_or(RenderError::DeviceLimit {
        what: "array layers",
        needed: pages * (1 + groups),
        allowed: max_layers,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn overlaps(a: &LevelPlacement, pa: u32, b: &LevelPlacement, pb: u32) -> bool {
        a.first_layer + pa == b.first_layer + pb
            && a.origin[0] < b.origin[0] + b.size[0]
            && b.origin[0] < a.origin[0] + a.size[0]
            && a.origin[1] < b.origin[1] + b.size[1]
            && b.origin[1] < a.origin[1] + a.size[1]
    }

    fn check(p: &LevelPacking, pages: u32) {
        for (i, a) in p.levels.iter().enumerate() {
            assert!(a.origin[0] + a.size[0] <= p.size[0] && a.origin[1] + a.size[1] <= p.size[1], "{p:?}");
            assert!(a.first_layer + pages <= p.layers, "{p:?}");
            for b in &p.levels[i + 1..] {
                for pa in 0..pages {
                    for pb in 0..pages {
                        assert!(!overlaps(a, pa, b, pb), "{a:?} page {pa} overlaps {b:?} page {pb}");
                    }
                }
            }
        }
    }

    /// Level sizes of a grid of `cols` × `rows` blocks of class `k` with padding 1.
    fn grid(k: u32, cols: u32, rows: u32) -> Vec<[u32; 2]> {
        (0..=k).map(|l| [cols * ((1 << (k - l)) + 3), rows * ((1 << (k - l)) + 3)]).collect()
    }

    #[test]
    fn a_single_page_takes_the_strip_in_its_own_layer() {
        for k in 0..=6 {
            let sizes = grid(k, 40, 40);
            let p = pack_levels(&sizes, 1, 8192, 256).unwrap();
            check(&p, 1);
            assert_eq!(p.layers, 1, "class {k}: {p:?}");
            let separate: u64 = sizes.iter().map(|s| u64::from(s[0]) * u64::from(s[1])).sum();
            // At most a quarter above separate level textures.
            let ratio = p.texel_count() as f64 / separate as f64;
            eprintln!("class {k}: packed / separate textures {ratio:.3}");
            assert!(ratio <= 1.25, "class {k}: {p:?}");
        }
    }

    #[test]
    fn full_pages_put_the_coarse_levels_in_more_layers() {
        let sizes = grid(4, 431, 431); // 8189 texels a side
        let p = pack_levels(&sizes, 3, 8192, 256).unwrap();
        check(&p, 3);
        assert_eq!(p.size, sizes[0]);
        assert_eq!(p.layers, 6);
        assert!(p.levels[1..].iter().all(|l| l.first_layer == 3));
    }

    #[test]
    fn too_many_layers_and_too_large_pages_are_errors() {
        let sizes = grid(4, 431, 431);
        assert!(matches!(
            pack_levels(&sizes, 200, 8192, 256),
            Err(RenderError::DeviceLimit { what: "array layers", .. })
        ));
        assert!(matches!(
            pack_levels(&sizes, 1, 4096, 256),
            Err(RenderError::DeviceLimit { what: "texture size", .. })
        ));
        assert!(matches!(pack_levels(&[], 1, 4096, 256), Err(RenderError::Empty(_))));
    }

    #[test]
    fn with_two_layers_anyway_the_coarse_levels_take_the_second() {
        let sizes = grid(4, 40, 40);
        let p = pack_levels_in(&sizes, 1, 8192, 256, 2).unwrap();
        check(&p, 1);
        assert_eq!((p.layers, p.size), (2, sizes[0]), "{p:?}");
        let one = pack_levels(&sizes, 1, 8192, 256).unwrap();
        assert_eq!(one.layers, 1);
        assert!(p.texel_count() <= 2 * one.texel_count());
    }

    #[test]
    fn one_level_is_level_zero_alone() {
        let p = pack_levels(&[[100, 60]], 2, 8192, 256).unwrap();
        assert_eq!(
            p,
            LevelPacking {
                size: [100, 60],
                layers: 2,
                levels: vec![LevelPlacement { origin: [0, 0], first_layer: 0, size: [100, 60] }]
            }
        );
    }
}
