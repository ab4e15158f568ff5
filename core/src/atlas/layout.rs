//! Where every face goes in the atlas, at every level (SPEC §5; the math is in
//! `core/docs/atlas.md`).
//!
//! Blocks are squares of `R_l + 1 + 2p` texels at level `l` (`R_l = R / 2^l`, `p` the
//! padding). Within a page, blocks of one resolution class `R = 2^k` form a grid of rows;
//! classes are stacked from the finest to the coarsest. Every position is then affine in
//! `2^-l`: block origin at level `l` is `scaled / 2^l + offset` with integer `scaled`
//! (divisible by `2^k`) and `offset`, so one 4D coordinate per face corner gives every
//! level's coordinate. A face of class `k` is an `R = 1` block at levels beyond `k`,
//! *frozen* where it was at level `k` (`l_eff = min(l, k)`): coarser classes sit below all
//! finer ones, so frozen blocks never overlap live ones.

use crate::error::AtlasError;
use crate::eval::AtlasFrame;
use crate::mesh::Mesh;
use crate::resolution::Resolution;

use super::pairing::{Partner, pair_faces};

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
    /// Free blocks reserved per resolution class, as a percentage of the class's blocks, so
    /// that faces refined while painting move into them without a new layout (0: none).
    pub reserve_percent: u32,
    /// Free blocks reserved at least for every class up to the finest level (with a
    /// reserve), and for classes that have no faces yet.
    pub reserve_min_blocks: u32,
}

impl Default for LayoutOptions {
    fn default() -> Self {
        Self { limits: AtlasLimits::default(), padding: 1, pairing: true, reserve_percent: 0, reserve_min_blocks: 0 }
    }
}

impl LayoutOptions {
    /// Options for painting with adaptive resolution: 25 % spare blocks per class, at least
    /// 32 or 1/64 of all blocks per class.
    pub fn for_painting() -> Self {
        Self { reserve_percent: 25, reserve_min_blocks: 32, ..Self::default() }
    }
}

/// Number of resolution classes (`k = 0 ..= MAX_LOG2_RESOLUTION`).
pub const CLASSES: usize = crate::resolution::MAX_LOG2_RESOLUTION as usize + 1;

/// The levels and the free blocks per class a layout is made with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LayoutPlan {
    /// Number of mip levels (at least `1 + ` the finest class with faces).
    pub level_count: usize,
    /// Free blocks to reserve in each class.
    pub reserve: [u32; CLASSES],
}

impl LayoutPlan {
    /// The plan `options` ask for: `level_count` levels, and a reserve in every class up to
    /// the finest level when `options` reserve anything.
    pub fn new(res: &[Resolution], level_count: usize, options: &LayoutOptions) -> Self {
        let mut counts = [0u64; CLASSES];
        for r in res {
            counts[r.log2() as usize] += 1;
        }
        let total: u64 = counts.iter().sum::<u64>() / 2 + 1;
        let mut reserve = [0u32; CLASSES];
        if options.reserve_percent > 0 || options.reserve_min_blocks > 0 {
            for (k, slot) in reserve.iter_mut().enumerate().take(level_count.min(CLASSES)) {
                let pairs = counts[k].div_ceil(2);
                let by_share = pairs * u64::from(options.reserve_percent) / 100;
                let floor = u64::from(options.reserve_min_blocks).max(total / 64);
                *slot = u32::try_from(by_share.max(floor)).unwrap_or(u32::MAX);
            }
        }
        Self { level_count, reserve }
    }
}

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
}

/// One class's run of rows on one page (used for level sizes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct ClassRun {
    page: u32,
    log2: u8,
    scaled_y: u32,
    offset_y: u32,
    rows: u32,
    cols: u32,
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
    runs: Vec<ClassRun>,
    paired_faces: usize,
    /// Free blocks per class.
    free: Vec<Vec<u32>>,
    plan: LayoutPlan,
    /// Each face's partner when the layout was made ([`NO_FACE`] if none): faces that lose
    /// it to a resolution change pair with it again when both are back in one class, so
    /// undoing a refinement restores the original pairs (and the rendering, bit for bit).
    preferred: Vec<u32>,
}

impl AtlasLayout {
    /// Lays out a mesh with per-face resolutions `res` (level 0), with as many levels as
    /// the finest class needs and the reserve `options` ask for.
    pub fn new(mesh: &Mesh, res: &[Resolution], options: LayoutOptions) -> Result<Self, AtlasError> {
        let level_count = res.iter().map(|r| r.log2()).max().unwrap_or(0) as usize + 1;
        Self::with_plan(mesh, res, options, LayoutPlan::new(res, level_count, &options))
    }

    /// Lays out a mesh with per-face resolutions `res` following `plan`.
    pub fn with_plan(
        mesh: &Mesh,
        res: &[Resolution],
        options: LayoutOptions,
        plan: LayoutPlan,
    ) -> Result<Self, AtlasError> {
        if res.len() != mesh.face_count() {
            return Err(AtlasError::Mismatch {
                detail: format!("{} resolutions for {} faces", res.len(), mesh.face_count()),
            });
        }
        let l = options.limits;
        if l.max_page_size == 0 || l.max_pages == 0 {
            return Err(AtlasError::InvalidLimits { detail: "page size and page count must be positive" });
        }
        let needed_levels = res.iter().map(|r| r.log2()).max().unwrap_or(0) as usize + 1;
        if plan.level_count < needed_levels || plan.level_count > CLASSES {
            return Err(AtlasError::Mismatch {
                detail: format!("{} levels planned, {needed_levels} needed", plan.level_count),
            });
        }
        let pad = options.padding;
        let partners: Vec<Option<Partner>> =
            if options.pairing { pair_faces(mesh, res) } else { vec![None; mesh.face_count()] };

        // Blocks in class order, finest first, then by first face; each class's free
        // blocks after its faces.
        let mut blocks: Vec<AtlasBlock> = Vec::new();
        let mut free: Vec<Vec<u32>> = vec![Vec::new(); CLASSES];
        let mut faces = vec![
            FacePlacement { block: 0, side: 0, frame: AtlasFrame::default(), corners: [0, 1, 2] };
            mesh.face_count()
        ];
        let mut order: Vec<u32> = (0..u32::try_from(mesh.face_count()).unwrap_or(u32::MAX)).collect();
        order.sort_by_key(|&f| (std::cmp::Reverse(res[f as usize]), f));
        let mut next = 0usize;
        for k in (0..CLASSES).rev() {
            #[expect(clippy::cast_possible_truncation, reason = "k < 11")]
            let class = k as u8;
            while next < order.len() && res[order[next] as usize].log2() == class {
                let f = order[next];
                next += 1;
                let fi = f as usize;
                let bi = u32::try_from(blocks.len()).map_err(|_| AtlasError::TooManyBlocks)?;
                match partners[fi] {
                    Some(p) if p.face < f => continue, // placed with its partner
                    Some(p) => {
                        let partner_edge = partners[p.face as usize].expect("pairs are mutual").local_edge;
                        place_pair(mesh, &mut faces, bi, f, p.local_edge, p.face, partner_edge);
                        blocks.push(AtlasBlock {
                            page: 0,
                            log2: class,
                            scaled: [0; 2],
                            offset: [0; 2],
                            faces: [f, p.face],
                        });
                    }
                    None => {
                        place_single(&mut faces, bi, f, 0);
                        blocks.push(AtlasBlock {
                            page: 0,
                            log2: class,
                            scaled: [0; 2],
                            offset: [0; 2],
                            faces: [f, NO_FACE],
                        });
                    }
                }
            }
            for _ in 0..plan.reserve[k] {
                free[k].push(u32::try_from(blocks.len()).map_err(|_| AtlasError::TooManyBlocks)?);
                blocks.push(AtlasBlock {
                    page: 0,
                    log2: class,
                    scaled: [0; 2],
                    offset: [0; 2],
                    faces: [NO_FACE, NO_FACE],
                });
            }
        }
        for list in &mut free {
            list.reverse(); // pop from the front of each class first
        }
        let paired_faces = partners.iter().filter(|p| p.is_some()).count();
        let level_count = plan.level_count;

        // Page width: one roughly square page when everything fits, else full-size pages.
        let largest = blocks.iter().map(|b| block_size(b.log2, 0, pad)).max().unwrap_or(1);
        if largest > l.max_page_size {
            return Err(AtlasError::BlockTooLarge { block_size: largest, max_page_size: l.max_page_size });
        }
        let area: u64 = blocks.iter().map(|b| u64::from(block_size(b.log2, 0, pad)).pow(2)).sum();
        #[expect(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            clippy::cast_precision_loss,
            reason = "a texel count"
        )]
        let mut width = ((area as f64).sqrt().ceil() as u32).max(largest).min(l.max_page_size);
        let (runs, page_count) = loop {
            let packed = pack(&mut blocks, width, l, pad);
            match packed {
                Ok((runs, pages)) => {
                    let height = runs
                        .iter()
                        .filter(|r| r.page == 0)
                        .map(|r| r.scaled_y + r.offset_y + r.rows * block_size(r.log2, 0, pad))
                        .max()
                        .unwrap_or(0);
                    if (pages == 1 && height <= width.saturating_add(width / 2)) || width == l.max_page_size {
                        break (runs, pages);
                    }
                }
                Err(e) if width == l.max_page_size => return Err(e),
                Err(_) => {}
            }
            width = (width + width / 8 + 8).min(l.max_page_size);
        };

        let mut layout = Self {
            options,
            level_count,
            page_count,
            page_width: width,
            level_sizes: Vec::new(),
            blocks,
            faces,
            runs,
            paired_faces,
            free,
            plan,
            preferred: partners.iter().map(|p| p.map_or(NO_FACE, |p| p.face)).collect(),
        };
        layout.level_sizes = (0..level_count).map(|lv| layout.level_size_uncached(lv)).collect();
        Ok(layout)
    }

    fn level_size_uncached(&self, level: usize) -> [u32; 2] {
        let pad = self.options.padding;
        let mut size = [1u32, 1u32];
        for r in &self.runs {
            let le = level.min(r.log2 as usize) as u32;
            let s = block_size(r.log2, le as usize, pad);
            size[0] = size[0].max(r.cols * s);
            size[1] = size[1].max((r.scaled_y >> le) + r.offset_y + r.rows * s);
        }
        size
    }

    /// The options it was made with.
    #[inline]
    pub fn options(&self) -> &LayoutOptions {
        &self.options
    }

    /// Number of mip levels (`1 + log2` of the largest resolution).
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

    /// The plan the layout was made with.
    pub fn plan(&self) -> LayoutPlan {
        self.plan
    }

    /// Free blocks left in each class.
    pub fn free_blocks(&self) -> [u32; CLASSES] {
        let mut out = [0u32; CLASSES];
        for (k, list) in self.free.iter().enumerate() {
            out[k] = u32::try_from(list.len()).unwrap_or(u32::MAX);
        }
        out
    }

    /// Moves the faces among `changed` whose class no longer matches `res` into free blocks
    /// of their new class, pairing them among themselves where they share a manifold edge.
    /// Partners they leave behind stay in their blocks, unpaired. Nothing changes when a
    /// class lacks free blocks ([`AtlasError::NoRoom`]): then lay the atlas out again.
    pub fn reassign(&mut self, mesh: &Mesh, res: &[Resolution], changed: &[u32]) -> Result<Reassignment, AtlasError> {
        let mut moving: Vec<u32> = changed
            .iter()
            .copied()
            .filter(|&f| {
                (f as usize) < self.faces.len()
                    && res[f as usize].log2() != self.blocks[self.faces[f as usize].block as usize].log2
            })
            .collect();
        moving.sort_unstable();
        moving.dedup();
        if moving.is_empty() {
            return Ok(Reassignment::default());
        }
        if let Some(&f) = moving.iter().find(|&&f| res[f as usize].log2() as usize >= self.level_count) {
            return Err(AtlasError::NoRoom { class: res[f as usize].log2(), needed: 1, free: 0 });
        }
        // Pairing, in order of preference: the partner a face had when the layout was made
        // (moving too, or staying and about to be alone), then any moving neighbour, then any
        // neighbour that stays alone. Preferred partners first means that undoing a
        // refinement re-forms the original pairs.
        let is_moving = |g: u32| moving.binary_search(&g).is_ok();
        let mut partner: Vec<Option<(u8, u32, u8)>> = vec![None; moving.len()];
        let mut joins: Vec<(u32, u8, u32, u8)> = Vec::new();
        let shared_edge = |f: u32, g: u32| -> Option<(u8, u8)> {
            (0..3u8).find_map(|j| {
                let e = mesh.face_edges(f as usize)[j as usize] as usize;
                let uses = mesh.edge_uses(e);
                if uses.len() != 2 {
                    return None;
                }
                let other = if uses[0].face == f { uses[1] } else { uses[0] };
                (other.face == g && g != f).then_some((j, other.local_edge))
            })
        };
        let alone_after = |g: u32| {
            let b = self.blocks[self.faces[g as usize].block as usize];
            b.faces.iter().filter(|&&h| h != NO_FACE && !is_moving(h)).count() == 1
        };
        let neighbours = |f: u32| -> Vec<u32> {
            (0..3usize)
                .filter_map(|j| {
                    let uses = mesh.edge_uses(mesh.face_edges(f as usize)[j] as usize);
                    (uses.len() == 2).then(|| if uses[0].face == f { uses[1].face } else { uses[0].face })
                })
                .filter(|&g| g != f)
                .collect()
        };
        if self.options.pairing {
            let mut claimed: Vec<u32> = Vec::new();
            for pass in 0..2 {
                for i in 0..moving.len() {
                    let f = moving[i];
                    if partner[i].is_some() || joins.iter().any(|&(jf, ..)| jf == f) {
                        continue;
                    }
                    let candidates = if pass == 0 {
                        let g = self.preferred[f as usize];
                        if g == NO_FACE { Vec::new() } else { vec![g] }
                    } else {
                        neighbours(f)
                    };
                    for g in candidates {
                        if res[g as usize] != res[f as usize] {
                            continue;
                        }
                        let Some((fe, ge)) = shared_edge(f, g) else { continue };
                        if is_moving(g) {
                            let gi = moving.binary_search(&g).expect("g is moving");
                            if partner[gi].is_none() && !joins.iter().any(|&(jf, ..)| jf == g) {
                                partner[i] = Some((fe, g, ge));
                                partner[gi] = Some((ge, f, fe));
                                break;
                            }
                        } else if !claimed.contains(&g) && alone_after(g) {
                            claimed.push(g);
                            joins.push((f, fe, g, ge));
                            break;
                        }
                    }
                }
            }
        }
        let joined = |f: u32| joins.iter().any(|&(jf, ..)| jf == f);
        // Blocks needed and available per class (blocks emptied by the move count as free).
        let mut needed = [0u32; CLASSES];
        for (i, &f) in moving.iter().enumerate() {
            match partner[i] {
                Some((_, g, _)) if g < f => {}
                None if joined(f) => {}
                _ => needed[res[f as usize].log2() as usize] += 1,
            }
        }
        let mut touched: Vec<u32> = moving.iter().map(|&f| self.faces[f as usize].block).collect();
        touched.sort_unstable();
        touched.dedup();
        let mut freed = [0u32; CLASSES];
        for &b in &touched {
            let block = self.blocks[b as usize];
            if block.faces.iter().all(|&g| g == NO_FACE || is_moving(g)) {
                freed[block.log2 as usize] += 1;
            }
        }
        for k in 0..CLASSES {
            let free = u32::try_from(self.free[k].len()).unwrap_or(u32::MAX).saturating_add(freed[k]);
            if needed[k] > free {
                #[expect(clippy::cast_possible_truncation, reason = "k < 11")]
                return Err(AtlasError::NoRoom { class: k as u8, needed: needed[k], free });
            }
        }
        // Take the moving faces out of their blocks.
        let mut out = Reassignment::default();
        for &b in &touched {
            let block = &mut self.blocks[b as usize];
            if block.faces[0] != NO_FACE && block.faces[1] != NO_FACE {
                self.paired_faces -= 2;
            }
            let remaining: Vec<u32> = block.faces.iter().copied().filter(|&g| g != NO_FACE && !is_moving(g)).collect();
            match remaining[..] {
                [] => {
                    block.faces = [NO_FACE, NO_FACE];
                    let k = block.log2 as usize;
                    self.free[k].push(b);
                }
                [g, ..] => {
                    block.faces = [g, NO_FACE];
                    let corner = self.faces[g as usize].frame.corner;
                    place_single(&mut self.faces, b, g, corner);
                    out.moved.push(g);
                    out.blocks.push(b);
                }
            }
        }
        // Join the neighbours that are alone now.
        for &(f, fe, g, ge) in &joins {
            let bi = self.faces[g as usize].block;
            place_pair(mesh, &mut self.faces, bi, g, ge, f, fe);
            self.blocks[bi as usize].faces = [g, f];
            self.paired_faces += 2;
            out.moved.extend([f, g]);
            out.blocks.push(bi);
        }
        // Place the others in free blocks of their new class.
        for (i, &f) in moving.iter().enumerate() {
            let k = res[f as usize].log2();
            match partner[i] {
                Some((_, g, _)) if g < f => {}
                None if joined(f) => {}
                Some((fe, g, ge)) => {
                    let bi = self.free[k as usize].pop().expect("room was checked");
                    place_pair(mesh, &mut self.faces, bi, f, fe, g, ge);
                    self.blocks[bi as usize].faces = [f, g];
                    self.paired_faces += 2;
                    out.blocks.push(bi);
                }
                None => {
                    let bi = self.free[k as usize].pop().expect("room was checked");
                    place_single(&mut self.faces, bi, f, 0);
                    self.blocks[bi as usize].faces = [f, NO_FACE];
                    out.blocks.push(bi);
                }
            }
            out.moved.push(f);
        }
        out.moved.sort_unstable();
        out.moved.dedup();
        out.blocks.sort_unstable();
        out.blocks.dedup();
        Ok(out)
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

/// Assigns pages and origins to `blocks` (already in class order, finest first).
fn pack(
    blocks: &mut [AtlasBlock],
    width: u32,
    limits: AtlasLimits,
    pad: u32,
) -> Result<(Vec<ClassRun>, u32), AtlasError> {
    let mut runs = Vec::new();
    let (mut page, mut ya, mut yb) = (0u32, 0u32, 0u32);
    let mut i = 0;
    while i < blocks.len() {
        let k = blocks[i].log2;
        let class_end = i + blocks[i..].iter().take_while(|b| b.log2 == k).count();
        let s0 = block_size(k, 0, pad);
        let cols = width / s0;
        if cols == 0 {
            return Err(AtlasError::BlockTooLarge { block_size: s0, max_page_size: width });
        }
        let rows_avail = (limits.max_page_size - (ya + yb).min(limits.max_page_size)) / s0;
        if rows_avail == 0 {
            page += 1;
            if page >= limits.max_pages {
                return Err(AtlasError::TooManyPages { max_pages: limits.max_pages });
            }
            (ya, yb) = (0, 0);
            continue;
        }
        let take = (class_end - i).min(rows_avail as usize * cols as usize);
        #[expect(clippy::cast_possible_truncation, reason = "take <= rows * cols, both u32")]
        let (take32, rows) = (take as u32, (take as u32).div_ceil(cols));
        for t in 0..take32 {
            let (col, row) = (t % cols, t / cols);
            let b = &mut blocks[i + t as usize];
            b.page = page;
            b.scaled = [col << k, ya + (row << k)];
            b.offset = [col * (1 + 2 * pad), yb + row * (1 + 2 * pad)];
        }
        runs.push(ClassRun { page, log2: k, scaled_y: ya, offset_y: yb, rows, cols: take32.min(cols) });
        ya += rows << k;
        yb += rows * (1 + 2 * pad);
        i += take;
    }
    Ok((runs, page + 1))
}
