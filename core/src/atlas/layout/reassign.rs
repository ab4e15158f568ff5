//! Moving faces whose resolution changed into blocks of their new class, growing a class
//! that has too few free blocks ([`AtlasLayout::grow`]) instead of laying everything out again.

use crate::error::AtlasError;
use crate::mesh::Mesh;
use crate::resolution::Resolution;

use super::{AtlasLayout, CLASSES, NO_FACE, Reassignment, place_pair, place_single};

/// [`AtlasLayout::single_corner`] from a table of preferred partners.
pub(super) fn single_corner(mesh: &Mesh, preferred: &[u32], f: u32) -> u8 {
    let g = preferred[f as usize];
    if g == NO_FACE {
        return 0;
    }
    shared_edge(mesh, f, g).map_or(0, |(fe, _)| (fe + 2) % 3)
}

/// How the moving faces pair up.
#[derive(Debug)]
struct PairingPlan {
    /// Per moving face: `(its local edge, partner, partner's local edge)` with another
    /// moving face.
    partner: Vec<Option<(u8, u32, u8)>>,
    /// `(moving face, its edge, staying face, its edge)`: a moving face that joins a face
    /// left alone in its block.
    joins: Vec<(u32, u8, u32, u8)>,
}

impl PairingPlan {
    fn joined(&self, f: u32) -> bool {
        self.joins.iter().any(|&(jf, ..)| jf == f)
    }
}

/// The local edges by which `f` and `g` share a manifold edge.
fn shared_edge(mesh: &Mesh, f: u32, g: u32) -> Option<(u8, u8)> {
    (0..3u8).find_map(|j| {
        let e = mesh.face_edges(f as usize)[j as usize] as usize;
        let uses = mesh.edge_uses(e);
        if uses.len() != 2 {
            return None;
        }
        let other = if uses[0].face == f { uses[1] } else { uses[0] };
        (other.face == g && g != f).then_some((j, other.local_edge))
    })
}

/// A move of faces into their new classes, with room made but no face moved yet
/// ([`AtlasLayout::prepare_reassign`]).
#[derive(Debug)]
pub struct PreparedMove {
    moving: Vec<u32>,
    plan: PairingPlan,
    touched: Vec<u32>,
    grown: u32,
}

impl PreparedMove {
    /// Blocks added to make room.
    pub fn grown(&self) -> u32 {
        self.grown
    }
}

/// What to restore to take back the growth of a layout (blocks and bands are only ever
/// appended, so this is small).
#[derive(Debug, Clone)]
pub struct GrowthMark {
    blocks: usize,
    bands: Vec<super::Band>,
    page_count: u32,
    level_count: usize,
    free: [usize; CLASSES],
}

impl AtlasLayout {
    /// Moves the faces among `changed` whose class no longer matches `res` into free blocks
    /// of their new class, pairing them among themselves where they share a manifold edge.
    /// Partners they leave behind stay in their blocks, unpaired. A class with too few free
    /// blocks grows by at least a quarter of its blocks (so growth is amortised), without
    /// moving anything else. When the limits allow no more ([`AtlasError::NoRoom`]) no face
    /// has moved (free blocks may have been added): then lay the atlas out again.
    pub fn reassign(&mut self, mesh: &Mesh, res: &[Resolution], changed: &[u32]) -> Result<Reassignment, AtlasError> {
        let prepared = self.prepare_reassign(mesh, res, changed)?;
        Ok(self.commit_reassign(mesh, res, prepared))
    }

    /// The first half of [`AtlasLayout::reassign`]: plans the pairs and grows the classes
    /// that lack room. No face moves; [`AtlasLayout::undo_growth`] takes the growth back.
    pub fn prepare_reassign(
        &mut self,
        mesh: &Mesh,
        res: &[Resolution],
        changed: &[u32],
    ) -> Result<PreparedMove, AtlasError> {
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
        if let Some(&f) = moving.iter().find(|&&f| res[f as usize].log2() as usize >= self.level_count) {
            return Err(AtlasError::Mismatch {
                detail: format!(
                    "face {f} moves to class {} and the layout has {} levels",
                    res[f as usize].log2(),
                    self.level_count
                ),
            });
        }
        let plan = self.pairing_plan(mesh, res, &moving);
        let touched = self.blocks_of(&moving);
        let grown = self.make_room(res, &moving, &plan, &touched)?;
        Ok(PreparedMove { moving, plan, touched, grown })
    }

    /// The second half of [`AtlasLayout::reassign`]: moves the faces (cannot fail).
    pub fn commit_reassign(&mut self, mesh: &Mesh, res: &[Resolution], prepared: PreparedMove) -> Reassignment {
        let PreparedMove { moving, plan, touched, grown } = prepared;
        let mut out = Reassignment { grown, ..Reassignment::default() };
        if moving.is_empty() {
            return out;
        }
        self.take_out(mesh, &moving, &touched, &mut out);
        self.place(mesh, res, &moving, &plan, &mut out);
        out.moved.sort_unstable();
        out.moved.dedup();
        out.blocks.sort_unstable();
        out.blocks.dedup();
        out
    }

    /// A mark to take growth and level changes back to ([`AtlasLayout::undo_growth`]).
    pub fn growth_mark(&self) -> GrowthMark {
        let mut free = [0; CLASSES];
        for (k, list) in self.free.iter().enumerate() {
            free[k] = list.len();
        }
        GrowthMark {
            blocks: self.blocks.len(),
            bands: self.bands.clone(),
            page_count: self.page_count,
            level_count: self.level_count,
            free,
        }
    }

    /// Takes back every block, band, page and level added since `mark` (with no face moved
    /// since: blocks added since are all free).
    pub fn undo_growth(&mut self, mark: GrowthMark) {
        self.blocks.truncate(mark.blocks);
        self.bands = mark.bands;
        self.page_count = mark.page_count;
        self.level_count = mark.level_count;
        for (list, &n) in self.free.iter_mut().zip(&mark.free) {
            list.retain(|&b| (b as usize) < mark.blocks);
            debug_assert_eq!(list.len(), n);
        }
        self.update_level_sizes();
    }

    /// Pairing: a moving face pairs only with the partner it had when the layout was made
    /// (moving too, or staying and about to be alone), when both are in one class; else it
    /// stays alone. So which faces share a block is a function of the resolutions alone (and
    /// of the partners the layout was made with), not of the order the faces moved in:
    /// undoing any number of steps, in any order, re-forms the pairs those resolutions had,
    /// and the rendering with them. (Pairing moving faces with any free neighbour would keep
    /// a few more faces paired at the border of a refined region, but then an undo that
    /// brings a face back before its neighbour finds that neighbour taken.)
    fn pairing_plan(&self, mesh: &Mesh, res: &[Resolution], moving: &[u32]) -> PairingPlan {
        let mut plan = PairingPlan { partner: vec![None; moving.len()], joins: Vec::new() };
        if !self.options.pairing {
            return plan;
        }
        let is_moving = |g: u32| moving.binary_search(&g).is_ok();
        let alone_after = |g: u32| {
            let b = self.blocks[self.faces[g as usize].block as usize];
            b.faces.iter().filter(|&&h| h != NO_FACE && !is_moving(h)).count() == 1
        };
        for i in 0..moving.len() {
            let f = moving[i];
            let g = self.preferred[f as usize];
            if g == NO_FACE || plan.partner[i].is_some() || res[g as usize] != res[f as usize] {
                continue;
            }
            let Some((fe, ge)) = shared_edge(mesh, f, g) else { continue };
            if is_moving(g) {
                let gi = moving.binary_search(&g).expect("g is moving");
                if plan.partner[gi].is_none() {
                    plan.partner[i] = Some((fe, g, ge));
                    plan.partner[gi] = Some((ge, f, fe));
                }
            } else if alone_after(g) {
                // Preferred partners are mutual, so no other face claims g.
                plan.joins.push((f, fe, g, ge));
            }
        }
        plan
    }

    /// The frame corner of `f` when it is alone in its block: the corner opposite the edge
    /// it shares with its preferred partner (where it has its right angle in their pair), or
    /// corner 0 for a face the layout was made without a partner (as a fresh layout places
    /// it). A function of the face only, so a face alone has the same diagonal however it
    /// came to be alone.
    pub(super) fn single_corner(&self, mesh: &Mesh, f: u32) -> u8 {
        single_corner(mesh, &self.preferred, f)
    }

    /// The sorted blocks that hold `faces`.
    fn blocks_of(&self, faces: &[u32]) -> Vec<u32> {
        let mut touched: Vec<u32> = faces.iter().map(|&f| self.faces[f as usize].block).collect();
        touched.sort_unstable();
        touched.dedup();
        touched
    }

    /// Grows every class (finest first) whose free blocks, with those the move empties, are
    /// fewer than the moving faces need. Returns the blocks added.
    fn make_room(
        &mut self,
        res: &[Resolution],
        moving: &[u32],
        plan: &PairingPlan,
        touched: &[u32],
    ) -> Result<u32, AtlasError> {
        let is_moving = |g: u32| moving.binary_search(&g).is_ok();
        let mut needed = [0u32; CLASSES];
        for (i, &f) in moving.iter().enumerate() {
            match plan.partner[i] {
                Some((_, g, _)) if g < f => {}
                None if plan.joined(f) => {}
                _ => needed[res[f as usize].log2() as usize] += 1,
            }
        }
        let mut freed = [0u32; CLASSES];
        for &b in touched {
            let block = self.blocks[b as usize];
            if block.faces.iter().all(|&g| g == NO_FACE || is_moving(g)) {
                freed[block.log2 as usize] += 1;
            }
        }
        let mut grown = 0;
        for k in (0..CLASSES).rev() {
            let free = u32::try_from(self.free[k].len()).unwrap_or(u32::MAX).saturating_add(freed[k]);
            if needed[k] > free {
                let extra = (needed[k] - free).max(self.class_blocks()[k] / 4);
                #[expect(clippy::cast_possible_truncation, reason = "k < CLASSES")]
                let class = k as u8;
                grown += self.grow(class, extra).map_err(|e| match e {
                    AtlasError::TooManyPages { .. } | AtlasError::NoRoom { .. } => {
                        AtlasError::NoRoom { class, needed: needed[k], free }
                    }
                    other => other,
                })?;
            }
        }
        Ok(grown)
    }

    /// Takes the moving faces out of their blocks; a face left alone is placed single.
    fn take_out(&mut self, mesh: &Mesh, moving: &[u32], touched: &[u32], out: &mut Reassignment) {
        let is_moving = |g: u32| moving.binary_search(&g).is_ok();
        for &b in touched {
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
                    let corner = self.single_corner(mesh, g);
                    place_single(&mut self.faces, b, g, corner);
                    out.moved.push(g);
                    out.blocks.push(b);
                }
            }
        }
    }

    /// Joins the faces left alone and places the others in free blocks of their new class
    /// (room was made first).
    fn place(&mut self, mesh: &Mesh, res: &[Resolution], moving: &[u32], plan: &PairingPlan, out: &mut Reassignment) {
        for &(f, fe, g, ge) in &plan.joins {
            let bi = self.faces[g as usize].block;
            // The lower face at the right angle, as a fresh layout places pairs, so that a
            // pair formed again is the pair it was.
            let ((a, ae), (b, be)) = if g < f { ((g, ge), (f, fe)) } else { ((f, fe), (g, ge)) };
            place_pair(mesh, &mut self.faces, bi, a, ae, b, be);
            self.blocks[bi as usize].faces = [a, b];
            self.paired_faces += 2;
            out.moved.extend([f, g]);
            out.blocks.push(bi);
        }
        for (i, &f) in moving.iter().enumerate() {
            let k = res[f as usize].log2();
            match plan.partner[i] {
                Some((_, g, _)) if g < f => {}
                None if plan.joined(f) => {}
                Some((fe, g, ge)) => {
                    let bi = self.free[k as usize].pop().expect("room was made");
                    place_pair(mesh, &mut self.faces, bi, f, fe, g, ge);
                    self.blocks[bi as usize].faces = [f, g];
                    self.paired_faces += 2;
                    out.blocks.push(bi);
                }
                None => {
                    let bi = self.free[k as usize].pop().expect("room was made");
                    let corner = self.single_corner(mesh, f);
                    place_single(&mut self.faces, bi, f, corner);
                    self.blocks[bi as usize].faces = [f, NO_FACE];
                    out.blocks.push(bi);
                }
            }
            out.moved.push(f);
        }
    }
}
