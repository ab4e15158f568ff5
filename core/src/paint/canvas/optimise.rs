//! Lowering resolutions where the colors allow: [`Canvas::optimise`] at once, or in slices
//! ([`Canvas::begin_optimise`], [`Canvas::optimise_slice`], [`Canvas::cancel_optimise`]) so
//! that a UI keeps drawing, shows how far it is and can stop it. Both give the same result.
//!
//! Each pass tries every face above `R = 1`, finest first: the face is halved (the lifted hat
//! of [`crate::LoweringFilter`], which rewrites the face, its edges and its vertices) and kept
//! so when what the atlas displays at level 0 (bilinear on each face's texels) moves from the
//! original's display by at most the bound, on the face and on the faces around it: the
//! linear field's change at every lattice point of the original plus the change of the
//! bilinear term of the cells (see `coarsening_error`; on a neighbour only the points along a
//! shared edge or near a shared vertex can have moved, so only they are compared). Passes
//! repeat until one lowers nothing. What is not bounded: the cells along a block's diagonal,
//! which show a partner face's sample (the layout pairs faces of equal resolution, before and
//! after), and the coarser mip levels a minified view blends in.

use crate::color::Rgba16;
use crate::error::PaintError;
use crate::eval::Barycentric;
use crate::lattice::lattice_points;
use crate::mesh_colors::MeshColors;
use crate::mip::faces_seeing_resolution_change;
use crate::resample::ResolutionReport;
use crate::resolution::Resolution;

use super::{Canvas, Edit, Snapshot};

/// An optimisation under way on a canvas (see [`Canvas::begin_optimise`]). Between slices the
/// canvas's samples hold a partly lowered state that its mip chain and atlas do not show yet,
/// so the canvas refuses every other edit until it is finished or cancelled.
#[derive(Debug)]
pub(super) struct Optimisation {
    max_error: f64,
    /// The document when it began (what every error is measured against).
    original: MeshColors<Rgba16>,
    /// The oldest state of every element changed (the undo step; what cancelling restores).
    before: Snapshot,
    /// The faces lowered, each once, and which faces those are.
    changed: Vec<u32>,
    lowered_faces: Vec<bool>,
    /// This pass's faces, finest first, and the next to try.
    order: Vec<usize>,
    next: usize,
    /// Whether this pass lowered a face.
    lowered: bool,
    /// The pass (1 for the first).
    pass: u32,
}

/// How far an optimisation is: the pass (each tries every face above `R = 1` once; passes
/// repeat while one lowers a face), the fraction of this pass done, and the faces lowered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimiseProgress {
    /// The pass, from 1.
    pub pass: u32,
    /// The fraction of this pass's faces tried.
    pub fraction: f64,
    /// Faces lowered so far (each counted once).
    pub faces_lowered: usize,
}

/// The faces of `canvas`'s base above `R = 1`, finest first (stable among equals).
fn pass_order(base: &MeshColors<Rgba16>) -> Vec<usize> {
    let mut order: Vec<usize> =
        (0..base.mesh().face_count()).filter(|&f| base.face_resolution(f) > Resolution::ONE).collect();
    order.sort_by_key(|&f| std::cmp::Reverse(base.face_resolution(f)));
    order
}

impl Canvas {
    /// Coarsens every face whose colors a lower resolution reproduces within `max_error`: what
    /// the atlas displays at level 0 moves by at most that, on the face and along its edges
    /// as its neighbours see them (the module doc says how it is bounded). One undo step.
    pub fn optimise(&mut self, max_error: f64) -> Result<Edit, PaintError> {
        self.begin_optimise(max_error)?;
        loop {
            if let Some(edit) = self.optimise_slice(u64::MAX)? {
                return Ok(edit);
            }
        }
    }

    /// Starts an optimisation to `max_error` (ending a stroke in progress); the work is done
    /// by [`Canvas::optimise_slice`]. Until it ends every other edit is refused.
    pub fn begin_optimise(&mut self, max_error: f64) -> Result<(), PaintError> {
        if !(max_error.is_finite() && max_error >= 0.0) {
            return Err(PaintError::InvalidInput("the error bound must be a non-negative number"));
        }
        self.check_not_optimising()?;
        let _ = self.end_stroke()?;
        let original = self.chain.base().clone();
        let order = pass_order(&original);
        self.optimising = Some(Box::new(Optimisation {
            max_error,
            original,
            before: Snapshot::default(),
            changed: Vec::new(),
            lowered_faces: vec![false; self.mesh().face_count()],
            order,
            next: 0,
            lowered: false,
            pass: 1,
        }));
        Ok(())
    }

    /// How far the optimisation under way is, if one is.
    pub fn optimise_progress(&self) -> Option<OptimiseProgress> {
        self.optimising.as_ref().map(|op| {
            #[expect(clippy::cast_precision_loss, reason = "a fraction")]
            let fraction = if op.order.is_empty() { 1.0 } else { op.next as f64 / op.order.len() as f64 };
            OptimiseProgress { pass: op.pass, fraction, faces_lowered: op.changed.len() }
        })
    }

    /// Tries faces until about `budget` lattice points were compared (at least one face).
    /// Returns `None` while work remains; at the end the edit (the chain and atlas brought
    /// up to date, one undo step), after which the canvas takes edits again.
    pub fn optimise_slice(&mut self, budget: u64) -> Result<Option<Edit>, PaintError> {
        let mut op = self.optimising.take().ok_or(PaintError::InvalidInput("no optimisation is under way"))?;
        let mut spent = 0u64;
        loop {
            if op.next == op.order.len() {
                if !op.lowered {
                    return self.finish_optimise(*op).map(Some);
                }
                op.order = pass_order(self.chain.base());
                (op.next, op.lowered, op.pass) = (0, false, op.pass + 1);
                continue;
            }
            if spent >= budget {
                self.optimising = Some(op);
                return Ok(None);
            }
            let f = op.order[op.next];
            op.next += 1;
            let mut trial = Snapshot::default();
            #[expect(clippy::cast_possible_truncation, reason = "face index")]
            let face = f as u32;
            trial.record_face_with_boundary(self.chain.base(), face);
            if let Err(e) = self.chain.base_mut().halve_faces(&[f]) {
                self.optimising = Some(op);
                let _ = self.cancel_optimise();
                return Err(e.into());
            }
            let (error, points) = coarsening_error(&op.original, self.chain.base(), f);
            spent = spent.saturating_add(points);
            if error <= op.max_error {
                // Keep the oldest before-image of every element.
                op.before.record_face_with_boundary(&op.original, face);
                if !std::mem::replace(&mut op.lowered_faces[f], true) {
                    op.changed.push(face);
                }
                op.lowered = true;
            } else if let Err(e) = trial.restore(self.chain.base_mut()) {
                self.optimising = Some(op);
                let _ = self.cancel_optimise();
                return Err(e.into());
            }
        }
    }

    /// Stops the optimisation under way and puts back every face it lowered; the returned
    /// edit brings the renderer up to date (nothing else changes, no undo step).
    pub fn cancel_optimise(&mut self) -> Result<Edit, PaintError> {
        let Some(op) = self.optimising.take() else { return Ok(Edit::default()) };
        if op.changed.is_empty() {
            return Ok(Edit::default());
        }
        op.before.restore(self.chain.base_mut())?;
        let mut faces = op.changed;
        faces.sort_unstable();
        self.refresh_structure(&faces, ResolutionReport::default(), &Snapshot::default())
    }

    /// The end of an optimisation: the chain and the atlas brought up to date, the undo step.
    fn finish_optimise(&mut self, op: Optimisation) -> Result<Edit, PaintError> {
        if op.changed.is_empty() {
            return Ok(Edit::default());
        }
        let mut changed_faces = op.changed;
        changed_faces.sort_unstable();
        let report = ResolutionReport {
            faces_changed: changed_faces.len(),
            edges_changed: 0,
            samples_before: op.original.sample_count(),
            samples_after: self.chain.base().sample_count(),
        };
        let edit = self.refresh_structure(&changed_faces, report, &op.before)?;
        self.history.push("optimise", op.before);
        Ok(self.with_compaction(edit))
    }

    /// An error when an optimisation is under way (the canvas takes no other edit then).
    pub(super) fn check_not_optimising(&self) -> Result<(), PaintError> {
        if self.optimising.is_some() {
            return Err(PaintError::InvalidInput("an optimisation is under way: finish or cancel it first"));
        }
        Ok(())
    }
}

/// A bound on how far lowering `face` moved what the atlas displays at level 0, from
/// `original` to `current`, and how many lattice points and cells were compared. On each face
/// the display is the linear field plus the bilinear term of its cells (`s t D`, at most
/// `|D| / 4`, `crate::eval`), so the change is at most the linear field's change plus the
/// bilinear terms':
///
/// * the linear change: the largest channel difference at the lattice points of the original
///   (the lowered lattice's points are among them, so this is its maximum over the face) on
///   `face` and, on each face around its vertices, within one cell (at the neighbour's current
///   resolution) of a shared edge and within one step of the current edges of a shared vertex
///   (lowering rewrites the face's edges and vertices; the rest of a neighbour sees none of
///   those samples, and was within the bound already: untouched points are exact, and every
///   point moved since was checked when it moved);
/// * the bilinear term: on `face`, the largest `|D| / 4` of the current lattice plus that of
///   the original; on a neighbour at its original resolution, the largest change of `|D| / 4`
///   over the cells touching those points; at another resolution both documents' terms there.
///
/// Each cell term is the largest over the three orientations a layout may give the face;
/// cells along a block's diagonal, whose fourth texel is a partner face's sample (or the
/// extrapolated one, where bilinear equals linear), are left out.
fn coarsening_error(original: &MeshColors<Rgba16>, current: &MeshColors<Rgba16>, face: usize) -> (f64, u64) {
    let mesh = original.mesh();
    let shared = mesh.face_edges(face);
    let corners = mesh.faces()[face];
    #[expect(clippy::cast_possible_truncation, reason = "face index")]
    let faces = faces_seeing_resolution_change(mesh, &[face as u32]);
    let (mut worst, mut points) = (0.0f64, 0u64);
    for f in faces {
        let f = f as usize;
        let r = original.face_resolution(f).segments();
        let own = mesh.face_edges(f);
        // Local edges of `f` that it shares with `face`, and its corners that are `face`'s,
        // each with the coarsest current resolution of its two edges (none for `face` itself).
        let (edges, vertices): (Vec<usize>, Vec<(usize, u64)>) = if f == face {
            (Vec::new(), Vec::new())
        } else {
            let edges = (0..3).filter(|&l| shared.contains(&own[l])).collect();
            let vertices = (0..3)
                .filter(|&c| corners.contains(&mesh.faces()[f][c]))
                .map(|c| {
                    let a = current.edge_resolution(own[c] as usize).segments();
                    let b = current.edge_resolution(own[(c + 2) % 3] as usize).segments();
                    (c, u64::from(a.min(b)))
                })
                .collect();
            (edges, vertices)
        };
        let cell = u64::from(current.face_resolution(f).segments());
        let near = |r: u32, a: u32, b: u32| near_change(r, a, b, f == face, cell, &edges, &vertices);
        let mut linear = 0.0f64;
        for (a, b) in lattice_points(r) {
            if !near(r, a, b) {
                continue;
            }
            let bary = Barycentric::from_lattice(r, a, b);
            linear = linear.max(original.lattice_value(f, a, b).max_abs_diff(current.eval_linear(f, bary)));
            points += 1;
        }
        let (bilinear, cells) = if f != face && current.face_resolution(f).segments() == r {
            bilinear_term(current, Some(original), f, &near)
        } else {
            let (now, n) = bilinear_term(current, None, f, &near);
            let (then, m) = bilinear_term(original, None, f, &near);
            (now + then, n + m)
        };
        points += cells;
        worst = worst.max(linear + bilinear);
    }
    (worst, points)
}

/// Whether lattice point `(a, b)` of a lattice of `r` segments on face `f` lies in the part of
/// `f` that lowering a neighbouring face can change: along its shared local `edges`, within
/// one cell of `f`'s current lattice (`cell` segments), or near its shared `vertices` (corner,
/// the coarsest current resolution of its two edges); everywhere when `all`.
fn near_change(r: u32, a: u32, b: u32, all: bool, cell: u64, edges: &[usize], vertices: &[(usize, u64)]) -> bool {
    let weights = [r - a - b, a, b];
    all || edges.iter().any(|&l| u64::from(weights[(l + 2) % 3]) * cell <= u64::from(r))
        || vertices.iter().any(|&(c, step)| u64::from(r - weights[c]) * step <= u64::from(r))
}

/// Lattice point `(a, b)` of local point `(x, y)` in a face of `r` segments seen with corner
/// `corner` at the right angle (the atlas frame's orientation; `x` along the edge to corner
/// `corner + 1`, `y` to `corner + 2`).
fn frame_lattice(r: u32, corner: usize, x: u32, y: u32) -> (u32, u32) {
    let mut w = [0u32; 3];
    w[corner] = r - x - y;
    w[(corner + 1) % 3] = x;
    w[(corner + 2) % 3] = y;
    (w[1], w[2])
}

/// `D = C00 + C11 − C10 − C01` of the lattice cell of face `f` whose corners are the lattice
/// points `[C00, C10, C01, C11]` (all four on the face): on that cell the atlas's bilinear
/// filter differs from the linear one by `s t D` or `(1 − s)(1 − t) D`, at most `|D| / 4`
/// (`crate::eval`).
fn cell_d(colors: &MeshColors<Rgba16>, f: usize, cell: &[(u32, u32); 4]) -> [f64; 4] {
    let [c00, c10, c01, c11] = cell.map(|(a, b)| colors.lattice_value(f, a, b).0);
    std::array::from_fn(|k| c00[k] + c11[k] - c10[k] - c01[k])
}

/// The largest `|D| / 4` over the cells of face `f` in `colors` whose four texels lie on the
/// face, in each of the three orientations a layout may give it, among the cells with a
/// corner `keep` accepts (lattice `(r, a, b)`); with `minus`, of the difference of the two
/// documents' `D` (same resolution). The cells along the diagonal (whose fourth texel is the
/// partner face's sample, or extrapolated so that bilinear equals linear) are left out. Also
/// returns the cells compared.
fn bilinear_term(
    colors: &MeshColors<Rgba16>,
    minus: Option<&MeshColors<Rgba16>>,
    f: usize,
    keep: &dyn Fn(u32, u32, u32) -> bool,
) -> (f64, u64) {
    let r = colors.face_resolution(f).segments();
    let (mut worst, mut cells) = (0.0f64, 0u64);
    if r < 2 {
        return (0.0, 0);
    }
    for corner in 0..3 {
        for y in 0..=r - 2 {
            for x in 0..=r - 2 - y {
                let corners =
                    [(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)].map(|(x, y)| frame_lattice(r, corner, x, y));
                if !corners.iter().any(|&(a, b)| keep(r, a, b)) {
                    continue;
                }
                let d = cell_d(colors, f, &corners);
                let d = match minus {
                    Some(other) => {
                        let e = cell_d(other, f, &corners);
                        std::array::from_fn::<f64, 4, _>(|k| d[k] - e[k])
                    }
                    None => d,
                };
                worst = worst.max(d.iter().fold(0.0f64, |m, v| m.max(v.abs())) / 4.0);
                cells += 1;
            }
        }
    }
    (worst, cells)
}
