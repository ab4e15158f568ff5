//! Lowering face resolutions by one step (`core/docs/rules.md` §2), keeping the mean and the range.
//!
//! The old field is piecewise linear on each face's old lattice; the new one is a sum of the
//! new samples' basis functions `φ_i` (the hats of the new lattices, edge points
//! interpolated from their edges). Every quantity below is an integral over the surface,
//! taken exactly by the lumped rule on the old lattices: a node `k` of face `g` weighs
//! `m_k = area_g / (3 R_g²) ×` the sub-triangles it touches (1 at a corner, 3 on an edge,
//! 6 inside), and `w_i = Σ_k m_k φ_i(x_k)` is `∫ φ_i`. `f_k` is the old value at node `k`,
//! `f_i` the old value where new sample `i` sits.
//!
//! * **Lifting** `L_i = f_i + Σ_k m_k φ_i(x_k) d_k / w_i`, with the detail
//!   `d_k = f_k − Σ_j φ_j(x_k) f_j` (the old value less the new lattice's interpolation).
//!   A field the new lattice holds has no detail, so lowering after raising gives back what
//!   was there; `Σ_i w_i L_i = Σ_k m_k f_k`, the integral of the old field, exactly. Its
//!   weights can be negative: high-contrast paint can leave `[0, 1]`.
//! * **Hat** `P_i = Σ_k m_k φ_i(x_k) f_k / w_i`: the area-weighted hat (on a regular lattice
//!   the mipmap hat's `(2c + Σ 6 neighbours) / 8` (`core/docs/rules.md` §4)), positive weights, the same integral; it blurs a
//!   field the new lattice holds, so refine/lower cycles would soften the paint each time.
//! * **Limited lifting**: `L_i − P_i` is a sum of antisymmetric exchanges
//!   `F_ij = Σ_k m_k φ_i φ_j (f_i − f_j)` between new samples that share a node
//!   (`w_i (L_i − P_i) = Σ_j F_ij`), so moving value between samples keeps the integral. Every
//!   new sample is kept within the old values over its support: what overshoots is moved,
//!   breadth first, to the nearest samples with room (Zalesak's flux limiter is the fallback).
//!   Where nothing overshoots this is the lifting.
//! * **Lifted hat** (what [`crate::MeshColors::halve_faces`] uses): the lifting plus, three
//!   times, the hat of the residual `f − U v` (what the new lattice, interpolating the current
//!   values `v`, leaves out of the old field), then limited as above. A raised field has no
//!   residual, the residual has no integral, and the result is about half as far from the box
//!   average of detail as the lifting (`core/docs/lowering.md`, `docs/bench/lowering.md`).
//!
//! Nodes where the new interpolation equals the old one (outside the lowered faces, and on
//! edges whose resolution stayed) carry no detail; there `f_k` is replaced by `f_i` in the
//! hat, so that no exchange reaches a sample that does not change. The samples that change
//! are the lowered faces' interiors, their edges' samples and their vertices.

use crate::lattice::lattice_points;
use std::collections::{BTreeSet, HashMap};
use std::hash::{BuildHasherDefault, Hasher};

use crate::color::{ColorStorage, LinearRgba};
use crate::lattice::{LatticeSite, classify, corner_point, for_each_interior};
use crate::mesh_colors::{MeshColors, SampleKey};
use crate::mip::faces_seeing;
use crate::resolution::Resolution;

/// A fast multiplicative hasher for the small integer keys of one lowering step (the
/// standard hasher's `SipHash` was a fifth of the time).
#[derive(Default)]
struct IntHasher(u64);

impl Hasher for IntHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u32(&mut self, n: u32) {
        self.write_u64(u64::from(n));
    }

    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(5) ^ n).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn write_usize(&mut self, n: usize) {
        self.write_u64(n as u64);
    }
}

type IntMap<K, V> = HashMap<K, V, BuildHasherDefault<IntHasher>>;

/// The filter that lowers a face's resolution by one step; see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LoweringFilter {
    /// The lifting, kept within the old values by moving overshoot to the nearest samples
    /// with room: the inverse of raising, never out of range, mean kept.
    LimitedLifting,
    /// The unlimited lifting scheme (can leave `[0, 1]`; for measurement).
    Lifting,
    /// The area-weighted hat (positive weights; blurs a little on every refine/lower cycle).
    Hat,
    /// The lifting plus, three times, the hat of what the new lattice leaves out of the old
    /// field, limited as [`Self::LimitedLifting`]: still the inverse of raising, and nearer
    /// the box average of detail (the default; see the module documentation).
    #[default]
    LiftedHat,
}

/// The new samples of one lowering step, in linear light (not yet stored).
pub(crate) struct Lowered {
    /// Lowered faces: resolution and interior samples in lattice order.
    pub faces: Vec<(usize, Resolution, Vec<LinearRgba>)>,
    /// Every edge of a lowered face: resolution and samples `1 ..= R_e − 1`.
    pub edges: Vec<(usize, Resolution, Vec<LinearRgba>)>,
    /// Every vertex of a lowered face.
    pub vertices: Vec<(u32, LinearRgba)>,
}

/// Up to four new samples with their basis weights at one node (an odd node is the mean of
/// two lattice points, each an interpolation of at most two samples).
#[derive(Clone, Copy)]
struct Basis {
    entries: [(SampleKey, f64); 4],
    len: usize,
}

impl Basis {
    fn push(&mut self, key: SampleKey, weight: f64) {
        if weight == 0.0 {
            return;
        }
        if let Some(e) = self.entries[..self.len].iter_mut().find(|e| e.0 == key) {
            e.1 += weight;
        } else {
            self.entries[self.len] = (key, weight);
            self.len += 1;
        }
    }

    fn iter(&self) -> impl Iterator<Item = (SampleKey, f64)> + '_ {
        self.entries[..self.len].iter().copied()
    }
}

impl Default for Basis {
    fn default() -> Self {
        Self { entries: [(SampleKey::Vertex(0), 0.0); 4], len: 0 }
    }
}

/// Per new sample: its integral weight, the hat's sums, and the bounds of the old values
/// over its support.
struct Accumulator {
    old: LinearRgba,
    weight: f64,
    active_weight: f64,
    active_sum: LinearRgba,
    lo: [f64; 4],
    hi: [f64; 4],
}

/// How many times [`LoweringFilter::LiftedHat`] adds the hat of the residual: 1, 3 and 10
/// steps measured 0.130, 0.109 and 0.106 mean difference from the box average on a random
/// color per sample (`docs/bench/lowering.md`); each step costs about a third of the rest.
const RESIDUAL_STEPS: usize = 3;

/// A node that sees a changed sample: its mass, the changed samples' weights there, and its
/// detail (zero where the new interpolation equals the old).
struct Node {
    mass: f64,
    ids: [(usize, f64); 4],
    len: usize,
    detail: LinearRgba,
}

/// The new resolutions of one step.
struct Targets<'a, S: ColorStorage> {
    src: &'a MeshColors<S>,
    faces: IntMap<usize, Resolution>,
    edges: IntMap<usize, Resolution>,
}

impl<S: ColorStorage> Targets<'_, S> {
    fn face(&self, f: usize) -> Resolution {
        self.faces.get(&f).copied().unwrap_or_else(|| self.src.face_resolution(f))
    }

    fn edge(&self, e: usize) -> Resolution {
        self.edges.get(&e).copied().unwrap_or_else(|| self.src.edge_resolution(e))
    }

    /// The key of edge point `i` (`0 ..= R_e`) at the new edge resolution.
    fn edge_point_key(&self, e: usize, i: u32) -> SampleKey {
        let [lo, hi] = self.src.mesh().edges()[e];
        let re = self.edge(e).segments();
        if i == 0 {
            SampleKey::Vertex(lo)
        } else if i == re {
            SampleKey::Vertex(hi)
        } else {
            #[expect(clippy::cast_possible_truncation, reason = "edge count < u32::MAX")]
            SampleKey::Edge { edge: e as u32, index: i }
        }
    }

    /// Adds `scale ×` the new basis of lattice point `(a, b)` of face `g` (new lattice).
    fn push_point(&self, basis: &mut Basis, g: usize, a: u32, b: u32, scale: f64) {
        let r = self.face(g).segments();
        match classify(r, a, b) {
            LatticeSite::Corner(c) => basis.push(SampleKey::Vertex(self.src.mesh().faces()[g][c as usize]), scale),
            LatticeSite::Interior(index) => {
                #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
                basis.push(SampleKey::Face { face: g as u32, index }, scale);
            }
            LatticeSite::Edge { edge: local, step } => {
                let e = self.src.mesh().face_edges(g)[local as usize] as usize;
                let canonical = if self.src.mesh().is_forward(g, local) { step } else { r - step };
                let m = r / self.edge(e).segments();
                let (index, rem) = (canonical / m, canonical % m);
                let t = f64::from(rem) / f64::from(m);
                basis.push(self.edge_point_key(e, index), scale * (1.0 - t));
                if rem != 0 {
                    basis.push(self.edge_point_key(e, index + 1), scale * t);
                }
            }
        }
    }

    /// The new basis at old lattice node `(a, b)` of face `g`.
    fn node_basis(&self, g: usize, a: u32, b: u32) -> Basis {
        let mut basis = Basis::default();
        if !self.faces.contains_key(&g) {
            self.push_point(&mut basis, g, a, b, 1.0);
            return basis;
        }
        // A lowered face: the new lattice has half as many steps.
        match (a % 2, b % 2) {
            (0, 0) => self.push_point(&mut basis, g, a / 2, b / 2, 1.0),
            (1, 0) => {
                self.push_point(&mut basis, g, a / 2, b / 2, 0.5);
                self.push_point(&mut basis, g, a / 2 + 1, b / 2, 0.5);
            }
            (0, _) => {
                self.push_point(&mut basis, g, a / 2, b / 2, 0.5);
                self.push_point(&mut basis, g, a / 2, b / 2 + 1, 0.5);
            }
            _ => {
                self.push_point(&mut basis, g, a / 2, b / 2 + 1, 0.5);
                self.push_point(&mut basis, g, a / 2 + 1, b / 2, 0.5);
            }
        }
        basis
    }
}

/// The new samples of lowering every face of `batch` (all above `R = 1`, distinct) by one step.
pub(crate) fn lower<S: ColorStorage>(src: &MeshColors<S>, batch: &[usize], filter: LoweringFilter) -> Lowered {
    let mesh = src.mesh();
    let mut targets = Targets { src, faces: IntMap::default(), edges: IntMap::default() };
    for &f in batch {
        targets.faces.insert(f, src.face_resolution(f).halved());
    }
    let touched: BTreeSet<usize> = batch.iter().flat_map(|&f| mesh.face_edges(f)).map(|e| e as usize).collect();
    for &e in &touched {
        let re = mesh.edge_uses(e).iter().map(|u| targets.face(u.face as usize)).min().unwrap_or(Resolution::ONE);
        targets.edges.insert(e, re);
    }
    let vertices: BTreeSet<u32> = batch.iter().flat_map(|&f| mesh.faces()[f]).collect();
    let changed = Changed::of(&targets, batch, &touched, &vertices);

    // Visit every node whose new basis involves a changed sample.
    let vertex_list: Vec<u32> = vertices.iter().copied().collect();
    let edge_list: Vec<u32> = touched.iter().map(|&e| e as u32).collect();
    #[expect(clippy::cast_possible_truncation, reason = "face index")]
    let batch_u32: Vec<u32> = batch.iter().map(|&f| f as u32).collect();
    let mut gather = Gather { targets: &targets, changed, nodes: Vec::new(), pair_list: Vec::new() };
    for g in faces_seeing(mesh, &vertex_list, &edge_list, &batch_u32) {
        gather.face(g as usize, &vertices);
    }
    let Gather { changed: Changed { index, acc }, nodes, pair_list, .. } = gather;
    let values = solve(&acc, &merge_pairs(pair_list), &nodes, filter, S::ROUND_TRIP_ERROR);
    let value_of = |key: SampleKey| values[index[&key]];
    let faces = batch
        .iter()
        .map(|&f| {
            let r = targets.face(f);
            let mut v = Vec::new();
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            for_each_interior(r.segments(), |_, _, i| v.push(value_of(SampleKey::Face { face: f as u32, index: i })));
            (f, r, v)
        })
        .collect();
    let edges = touched
        .iter()
        .map(|&e| {
            let re = targets.edge(e);
            #[expect(clippy::cast_possible_truncation, reason = "edge count < u32::MAX")]
            let v = (1..re.segments()).map(|i| value_of(SampleKey::Edge { edge: e as u32, index: i })).collect();
            (e, re, v)
        })
        .collect();
    let vertices = vertices.iter().map(|&v| (v, value_of(SampleKey::Vertex(v)))).collect();
    Lowered { faces, edges, vertices }
}

/// The samples that change, each with the old value where it sits, and their sums.
struct Changed {
    /// Sample → its accumulator.
    index: IntMap<SampleKey, usize>,
    acc: Vec<Accumulator>,
}

impl Changed {
    /// The vertices, the rewritten edges' samples and the lowered faces' interior samples.
    fn of<S: ColorStorage>(
        targets: &Targets<'_, S>,
        batch: &[usize],
        touched: &BTreeSet<usize>,
        vertices: &BTreeSet<u32>,
    ) -> Self {
        let src = targets.src;
        let mut changed = Self { index: IntMap::default(), acc: Vec::new() };
        for &v in vertices {
            changed.add(SampleKey::Vertex(v), src.stored(SampleKey::Vertex(v)).to_linear());
        }
        for &e in touched {
            let (old, new) = (src.edge_resolution(e).segments(), targets.edge(e).segments());
            for i in 1..new {
                #[expect(clippy::cast_possible_truncation, reason = "edge count < u32::MAX")]
                changed.add(SampleKey::Edge { edge: e as u32, index: i }, src.edge_point_value(e, i * (old / new)));
            }
        }
        for &f in batch {
            for_each_interior(targets.face(f).segments(), |a, b, i| {
                #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
                changed.add(SampleKey::Face { face: f as u32, index: i }, src.lattice_value(f, 2 * a, 2 * b));
            });
        }
        changed
    }

    fn add(&mut self, key: SampleKey, old: LinearRgba) {
        self.index.insert(key, self.acc.len());
        self.acc.push(Accumulator {
            old,
            weight: 0.0,
            active_weight: 0.0,
            active_sum: LinearRgba::ZERO,
            lo: old.0,
            hi: old.0,
        });
    }
}

/// The lattice nodes that see a changed sample: their masses and old values into the
/// changed samples' sums, their details, and the pairs' shared masses.
struct Gather<'a, 't, S: ColorStorage> {
    targets: &'t Targets<'a, S>,
    changed: Changed,
    nodes: Vec<Node>,
    /// Per pair of changed samples (in either order, repeated), a share of mass.
    pair_list: Vec<((usize, usize), f64)>,
}

impl<S: ColorStorage> Gather<'_, '_, S> {
    /// The nodes of face `g` that can see a changed sample (`vertices`: the rewritten ones).
    fn face(&mut self, g: usize, vertices: &BTreeSet<u32>) {
        let (src, mesh) = (self.targets.src, self.targets.src.mesh());
        let lowered = self.targets.faces.contains_key(&g);
        let r = src.face_resolution(g).segments();
        let [p0, p1, p2] = mesh.face_positions(g);
        let cell_mass = 0.5 * (p1 - p0).cross(p2 - p0).length() / (3.0 * f64::from(r) * f64::from(r));
        if lowered {
            for (a, b) in lattice_points(r) {
                self.node(g, a, b, cell_mass);
            }
            return;
        }
        // In a face that keeps its resolution only boundary nodes can see a changed sample:
        // every node of a rewritten edge, and on its other edges the nodes within one edge
        // step of a rewritten vertex.
        let own = mesh.face_edges(g);
        for c in 0..3u8 {
            let (a, b) = corner_point(r, c);
            self.node(g, a, b, cell_mass);
        }
        for l in 0..3u8 {
            let e = own[l as usize] as usize;
            let point = |step: u32| match l {
                0 => (step, 0),
                1 => (r - step, step),
                _ => (0, r - step),
            };
            if self.targets.edges.contains_key(&e) {
                for step in 1..r {
                    let (a, b) = point(step);
                    self.node(g, a, b, cell_mass);
                }
                continue;
            }
            let m = r / src.edge_resolution(e).segments();
            let [start, end] = [mesh.faces()[g][l as usize], mesh.faces()[g][(l as usize + 1) % 3]];
            for step in 1..r {
                let near_start = step < m && vertices.contains(&start);
                let near_end = r - step < m && vertices.contains(&end);
                if near_start || near_end {
                    let (a, b) = point(step);
                    self.node(g, a, b, cell_mass);
                }
            }
        }
    }

    /// Node `(a, b)` of face `g`, whose lattice cells have mass `cell_mass` each.
    fn node(&mut self, g: usize, a: u32, b: u32, cell_mass: f64) {
        let (targets, src) = (self.targets, self.targets.src);
        let lowered = targets.faces.contains_key(&g);
        let r = src.face_resolution(g).segments();
        let (touches, active) = match classify(r, a, b) {
            LatticeSite::Corner(_) => (1.0, lowered),
            LatticeSite::Interior(_) => (6.0, lowered),
            LatticeSite::Edge { edge: local, .. } => {
                let e = src.mesh().face_edges(g)[local as usize] as usize;
                (3.0, lowered || targets.edge(e) < src.edge_resolution(e))
            }
        };
        let basis = targets.node_basis(g, a, b);
        let mut found = [(0usize, 0.0f64); 4];
        let mut n = 0;
        for (k, w) in basis.iter() {
            if let Some(&i) = self.changed.index.get(&k) {
                found[n] = (i, w);
                n += 1;
            }
        }
        if n == 0 {
            return;
        }
        let ids = &found[..n];
        let mass = cell_mass * touches;
        let value = active.then(|| src.lattice_value(g, a, b));
        let acc = &mut self.changed.acc;
        for &(i, w) in ids {
            let s = &mut acc[i];
            s.weight += mass * w;
            if let Some(v) = value {
                s.active_weight += mass * w;
                s.active_sum += v * (mass * w);
                for c in 0..4 {
                    s.lo[c] = s.lo[c].min(v.0[c]);
                    s.hi[c] = s.hi[c].max(v.0[c]);
                }
            }
        }
        // The detail: the old value less the new interpolation of the old values.
        let detail = value.map_or(LinearRgba::ZERO, |v| ids.iter().fold(v, |d, &(i, w)| d - acc[i].old * w));
        self.nodes.push(Node { mass, ids: found, len: n, detail });
        if value.is_some() {
            debug_assert_eq!(ids.len(), basis.len, "an active node involves only changed samples");
            for (x, &(i, wi)) in ids.iter().enumerate() {
                for &(j, wj) in &ids[x + 1..] {
                    let key = if i < j { (i, j) } else { (j, i) };
                    self.pair_list.push((key, mass * wi * wj));
                }
            }
        }
    }
}

/// Each pair's shares summed, merged in a fixed order so that the result does not depend on a
/// hash map's order.
fn merge_pairs(mut pair_list: Vec<((usize, usize), f64)>) -> Vec<((usize, usize), f64)> {
    pair_list.sort_unstable_by_key(|&(key, _)| key);
    let mut pairs: Vec<((usize, usize), f64)> = Vec::with_capacity(pair_list.len());
    for (key, c) in pair_list {
        match pairs.last_mut() {
            Some(last) if last.0 == key => last.1 += c,
            _ => pairs.push((key, c)),
        }
    }
    pairs
}

/// The new values from the accumulated sums: the hat, the lifting, or the limited lifting.
/// An overshoot within the storage's `rounding` is clamped where it is (what storing it
/// would do to a bound that is itself a stored value), not moved.
fn solve(
    acc: &[Accumulator],
    pairs: &[((usize, usize), f64)],
    nodes: &[Node],
    filter: LoweringFilter,
    rounding: f64,
) -> Vec<LinearRgba> {
    let hat: Vec<LinearRgba> = acc
        .iter()
        .map(|s| {
            if s.weight > 0.0 {
                (s.active_sum + s.old * (s.weight - s.active_weight)) * (1.0 / s.weight)
            } else {
                s.old
            }
        })
        .collect();
    if filter == LoweringFilter::Hat {
        return hat;
    }
    let ones = vec![[1.0f64; 4]; acc.len()];
    let lifting = exchange(acc, pairs, &hat, &ones, &ones);
    if filter == LoweringFilter::Lifting {
        return lifting;
    }
    let mut partners: Vec<Vec<(usize, f64)>> = vec![Vec::new(); acc.len()];
    for &((i, j), c) in pairs {
        partners[i].push((j, c));
        partners[j].push((i, c));
    }
    let mut values = lifting;
    if filter == LoweringFilter::LiftedHat {
        for _ in 0..RESIDUAL_STEPS {
            values = add_residual_hat(acc, nodes, &values, rounding);
        }
    }
    if !spread_excess(acc, &partners, &mut values, rounding) {
        // The excess found no room nearby: Zalesak's limiter, which cannot fail.
        let (plus, minus) = zalesak(acc, pairs, &hat);
        values = exchange(acc, pairs, &hat, &plus, &minus);
    }
    acc.iter()
        .zip(values)
        .map(|(s, v)| LinearRgba(std::array::from_fn(|ch| v.0[ch].clamp(s.lo[ch], s.hi[ch]))))
        .collect()
}

/// `L + P(f − U L)`: the lifting plus the hat of what the new lattice, interpolating the
/// lifting's values, leaves out of the old field (zero for a field it holds). The residual's
/// integral is zero, and each node's share goes to its changed samples in proportion to
/// their weight there, so the integral stays. A residual within the storage's `rounding` is
/// the rounding of a raise, not detail, and is left out (so that lowering what a raise made
/// gives back the stored samples).
fn add_residual_hat(acc: &[Accumulator], nodes: &[Node], lifting: &[LinearRgba], rounding: f64) -> Vec<LinearRgba> {
    let mut sums = vec![LinearRgba::ZERO; acc.len()];
    for node in nodes {
        let ids = &node.ids[..node.len];
        let residual = ids.iter().fold(node.detail, |r, &(i, w)| r + (acc[i].old - lifting[i]) * w);
        let residual = LinearRgba(residual.0.map(|c| if c.abs() <= rounding + 1e-12 { 0.0 } else { c }));
        let total: f64 = ids.iter().map(|&(_, w)| w).sum();
        if total <= 0.0 {
            continue;
        }
        for &(i, w) in ids {
            sums[i] += residual * (node.mass * w / total);
        }
    }
    acc.iter()
        .zip(lifting)
        .zip(sums)
        .map(|((s, &l), sum)| if s.weight > 0.0 { l + sum * (1.0 / s.weight) } else { l })
        .collect()
}

/// Exchanges `F_ij = c_ij (f_i − f_j)` per channel.
fn flux(acc: &[Accumulator], i: usize, j: usize, c: f64) -> [f64; 4] {
    std::array::from_fn(|ch| c * (acc[i].old.0[ch] - acc[j].old.0[ch]))
}

/// `hat + Σ_j α_ij F_ij / w_i`, with `α_ij` the smaller of `plus[i]`, `minus[j]` for an
/// exchange into `i` (and the other way round for one out of `i`).
fn exchange(
    acc: &[Accumulator],
    pairs: &[((usize, usize), f64)],
    hat: &[LinearRgba],
    plus: &[[f64; 4]],
    minus: &[[f64; 4]],
) -> Vec<LinearRgba> {
    let mut change = vec![[0.0f64; 4]; acc.len()];
    for &((i, j), c) in pairs {
        let f = flux(acc, i, j, c);
        for ch in 0..4 {
            let alpha = if f[ch] > 0.0 { plus[i][ch].min(minus[j][ch]) } else { minus[i][ch].min(plus[j][ch]) };
            change[i][ch] += alpha * f[ch];
            change[j][ch] -= alpha * f[ch];
        }
    }
    acc.iter()
        .zip(hat)
        .zip(change)
        .map(
            |((s, h), d)| {
                if s.weight > 0.0 { LinearRgba(std::array::from_fn(|ch| h.0[ch] + d[ch] / s.weight)) } else { s.old }
            },
        )
        .collect()
}

/// Zalesak's factors: the share of its incoming (`plus`) and outgoing (`minus`) exchanges
/// that each sample can take and stay within its bounds.
fn zalesak(acc: &[Accumulator], pairs: &[((usize, usize), f64)], hat: &[LinearRgba]) -> (Vec<[f64; 4]>, Vec<[f64; 4]>) {
    let mut incoming = vec![[0.0f64; 4]; acc.len()];
    let mut outgoing = vec![[0.0f64; 4]; acc.len()];
    for &((i, j), c) in pairs {
        let f = flux(acc, i, j, c);
        for ch in 0..4 {
            if f[ch] > 0.0 {
                incoming[i][ch] += f[ch];
                outgoing[j][ch] -= f[ch];
            } else {
                outgoing[i][ch] += f[ch];
                incoming[j][ch] -= f[ch];
            }
        }
    }
    let mut plus = vec![[1.0f64; 4]; acc.len()];
    let mut minus = vec![[1.0f64; 4]; acc.len()];
    for (i, s) in acc.iter().enumerate() {
        for ch in 0..4 {
            let room_up = s.weight * (s.hi[ch] - hat[i].0[ch]).max(0.0);
            let room_down = s.weight * (s.lo[ch] - hat[i].0[ch]).min(0.0);
            if incoming[i][ch] > room_up {
                plus[i][ch] = room_up / incoming[i][ch];
            }
            if outgoing[i][ch] < room_down {
                minus[i][ch] = room_down / outgoing[i][ch];
            }
        }
    }
    (plus, minus)
}

/// Moves what lies beyond a sample's bounds to the nearest samples with room: first those
/// it shares nodes with, then theirs, and so on (breadth first, in proportion to the room at
/// each distance), so that the integral stays and samples away from an overshoot keep the
/// lifting's value. Whether every excess found room (it always does in exact arithmetic: the
/// hat is within bounds and has the same integral on every connected set of samples).
fn spread_excess(
    acc: &[Accumulator],
    partners: &[Vec<(usize, f64)>],
    values: &mut [LinearRgba],
    rounding: f64,
) -> bool {
    let tolerance = |s: &Accumulator, ch: usize| rounding + 1e-12 * (1.0 + s.hi[ch].abs().max(s.lo[ch].abs()));
    let mut seen = vec![usize::MAX; acc.len()];
    let mut visit = 0usize;
    let (mut frontier, mut next, mut rooms) = (Vec::new(), Vec::new(), Vec::<f64>::new());
    for ch in 0..4 {
        for i in 0..acc.len() {
            let s = &acc[i];
            let v = values[i].0[ch];
            let target = v.clamp(s.lo[ch], s.hi[ch]);
            if s.weight <= 0.0 || (v - target).abs() <= tolerance(s, ch) {
                continue;
            }
            values[i].0[ch] = target;
            let mut excess = s.weight * (v - target);
            visit += 1;
            seen[i] = visit;
            frontier.clear();
            frontier.push(i);
            while excess != 0.0 && !frontier.is_empty() {
                next.clear();
                for &j in &frontier {
                    for &(k, _) in &partners[j] {
                        if seen[k] != visit {
                            seen[k] = visit;
                            next.push(k);
                        }
                    }
                }
                std::mem::swap(&mut frontier, &mut next);
                rooms.clear();
                rooms.extend(frontier.iter().map(|&k| {
                    let (t, v) = (&acc[k], values[k].0[ch]);
                    if excess > 0.0 { t.weight * (t.hi[ch] - v).max(0.0) } else { t.weight * (t.lo[ch] - v).min(0.0) }
                }));
                let total: f64 = rooms.iter().sum();
                if total == 0.0 {
                    continue;
                }
                let share = (excess / total).min(1.0);
                for (&k, &r) in frontier.iter().zip(&rooms) {
                    if r != 0.0 {
                        values[k].0[ch] += r * share / acc[k].weight;
                    }
                }
                excess -= total * share;
                if share < 1.0 {
                    excess = 0.0;
                }
            }
            if excess.abs() > 1e-12 * s.weight {
                return false;
            }
        }
    }
    true
}
