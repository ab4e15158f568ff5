//! Mipmaps of mesh colors (`core/docs/rules.md` §4): every level down to vertex colors.
//!
//! Level `l` has face resolutions `max(R_f / 2^l, 1)`; its samples sit on the even lattice
//! points of level `l-1` and are filtered from it with the linear hat of the triangle
//! lattice. The math and the boundary rules are in `core/docs/mipmap-filter.md`:
//!
//! * face interior: `c' = (2c + sum of the 6 lattice neighbours) / 8`;
//! * edge sample: its two neighbours along the edge plus, in each adjacent face, the two
//!   lattice points beside it at the edge's spacing; `(2c + 6 neighbours) / 8` on a
//!   manifold edge, the face neighbours' weight shared out evenly on a non-manifold edge,
//!   and the 1D rule `(6c + left + right) / 8` on a boundary edge;
//! * vertex: `c/4 + 3/4 * mean(one-ring along the edges)` inside the mesh, the 1D rule
//!   along a smooth boundary, and kept as it is at a boundary corner or a non-manifold vertex.
//!
//! Every sample is computed once from values that both sides of an edge share, so each
//! level is seam-free on its own.

use glam::DVec3;

use crate::color::{ColorStorage, LinearRgba};
use crate::error::ColorsError;
use crate::eval::{Barycentric, Filter};
use crate::lattice::{NEIGHBOUR_OFFSETS, edge_point, for_each_interior};
use crate::mesh::{EdgeKind, EdgeUse, Mesh};
use crate::mesh_colors::MeshColors;

/// The cosine below which the two boundary edges at a vertex count as a straight
/// continuation: the boundary turns by less than 30 degrees there.
const STRAIGHT_BOUNDARY_COS: f64 = -0.866_025_403_784_438_6;

/// How a vertex sample is filtered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VertexRule {
    /// Inside the mesh: a quarter of itself plus three quarters of its one-ring's mean.
    Smooth,
    /// On a smooth boundary: the 1D rule along its two boundary edges.
    Boundary([u32; 2]),
    /// A boundary corner, a non-manifold vertex or an isolated vertex: kept unfiltered.
    Fixed,
}

impl VertexRule {
    /// The rule for vertex `v` of `mesh`.
    pub fn classify(mesh: &Mesh, v: usize) -> Self {
        let edges = mesh.vertex_edges(v);
        if edges.is_empty() {
            return Self::Fixed;
        }
        let mut boundary = Vec::with_capacity(2);
        for &e in edges {
            match mesh.edge_kind(e as usize) {
                EdgeKind::NonManifold => return Self::Fixed,
                EdgeKind::Boundary => boundary.push(e),
                EdgeKind::Manifold => {}
            }
        }
        match boundary[..] {
            [] => Self::Smooth,
            [ea, eb] => {
                let p = mesh.positions()[v];
                #[expect(clippy::cast_possible_truncation, reason = "vertex count < u32::MAX")]
                let dir = |e: u32| mesh.positions()[mesh.other_vertex(e as usize, v as u32) as usize] - p;
                let (da, db): (DVec3, DVec3) = (dir(ea), dir(eb));
                let (la, lb) = (da.length(), db.length());
                if la > 0.0 && lb > 0.0 && da.dot(db) / (la * lb) <= STRAIGHT_BOUNDARY_COS {
                    Self::Boundary([ea, eb])
                } else {
                    Self::Fixed
                }
            }
            _ => Self::Fixed,
        }
    }
}

/// The one-ring neighbour of vertex `v` along `edge`: the edge's first lattice point from `v`.
#[inline]
fn ring_neighbour<S: ColorStorage>(src: &MeshColors<S>, edge: usize, v: u32) -> LinearRgba {
    let re = src.edge_resolution(edge).segments();
    let i = if src.mesh().edges()[edge][0] == v { 1 } else { re - 1 };
    src.edge_point_value(edge, i)
}

/// The filtered value of vertex `v` from the finer level `src`.
pub(crate) fn filter_vertex<S: ColorStorage>(src: &MeshColors<S>, v: usize, rule: VertexRule) -> LinearRgba {
    let c = src.vertex_samples()[v].to_linear();
    #[expect(clippy::cast_possible_truncation, reason = "vertex count < u32::MAX")]
    let vid = v as u32;
    match rule {
        VertexRule::Fixed => c,
        VertexRule::Boundary([ea, eb]) => {
            (c * 6.0 + ring_neighbour(src, ea as usize, vid) + ring_neighbour(src, eb as usize, vid)) * 0.125
        }
        VertexRule::Smooth => {
            let edges = src.mesh().vertex_edges(v);
            let mut sum = LinearRgba::ZERO;
            for &e in edges {
                sum += ring_neighbour(src, e as usize, vid);
            }
            #[expect(clippy::cast_precision_loss, reason = "valence is small")]
            let mean = sum * (1.0 / edges.len() as f64);
            c * 0.25 + mean * 0.75
        }
    }
}

/// Edge point `i` of the edge (of resolution `re`) that `u` uses, in face `u.face`'s lattice coordinates, and the
/// face's two lattice points one edge-lattice step (`R_f / R_e` face steps) inside the face
/// from it (the neighbours across the edge that the hat weighs).
fn edge_point_and_inner_neighbours<S: ColorStorage>(
    src: &MeshColors<S>,
    u: &EdgeUse,
    i: u32,
    re: u32,
) -> ((u32, u32), [(u32, u32); 2]) {
    let f = u.face as usize;
    let rf = src.face_resolution(f).segments();
    let m = rf / re;
    let step = m;
    let along = if src.mesh().is_forward(f, u.local_edge) { i * m } else { rf - i * m };
    let (pa, pb) = edge_point(rf, u.local_edge, along);
    let inner = match u.local_edge {
        0 => [(pa, step), (pa - step, step)],
        1 => [(pa - step, pb), (pa, pb - step)],
        _ => [(step, pb), (step, pb - step)],
    };
    ((pa, pb), inner)
}

/// The filtered value of edge lattice point `i` (`1 ..= R_e - 1`, an even point when
/// building the next level) of `edge` in `src`.
pub(crate) fn filter_edge<S: ColorStorage>(src: &MeshColors<S>, edge: usize, i: u32) -> LinearRgba {
    let mesh = src.mesh();
    let c = src.edge_point_value(edge, i);
    let along = src.edge_point_value(edge, i - 1) + src.edge_point_value(edge, i + 1);
    let uses = mesh.edge_uses(edge);
    if uses.len() == 1 {
        return (c * 6.0 + along) * 0.125;
    }
    let re = src.edge_resolution(edge).segments();
    let mut faces = LinearRgba::ZERO;
    for u in uses {
        let f = u.face as usize;
        let (_, [n1, n2]) = edge_point_and_inner_neighbours(src, u, i, re);
        faces += src.lattice_value(f, n1.0, n1.1) + src.lattice_value(f, n2.0, n2.1);
    }
    // Face neighbours carry a total weight of 4 (of 8), shared evenly over 2k points.
    #[expect(clippy::cast_precision_loss, reason = "few faces per edge")]
    let face_weight = 2.0 / uses.len() as f64;
    (c * 2.0 + along + faces * face_weight) * 0.125
}

/// The filtered value of the face's interior lattice point `(a, b)` of `src`, whose six
/// neighbours are all in the face.
#[inline]
pub(crate) fn filter_interior<S: ColorStorage>(src: &MeshColors<S>, face: usize, a: u32, b: u32) -> LinearRgba {
    let mut sum = src.lattice_value(face, a, b) * 2.0;
    for (da, db) in NEIGHBOUR_OFFSETS {
        sum += src.lattice_value(face, a.wrapping_add_signed(da), b.wrapping_add_signed(db));
    }
    sum * 0.125
}

/// The next coarser level of `src`.
fn downsample<S: ColorStorage>(src: &MeshColors<S>, rules: &[VertexRule]) -> Result<MeshColors<S>, ColorsError> {
    let mesh = src.mesh();
    let res = src.face_resolutions().iter().map(|r| r.halved()).collect();
    let mut dst = MeshColors::<S>::with_resolutions_and_limit(mesh.clone(), res, LinearRgba::ZERO, src.sample_limit())?;
    for (v, &rule) in rules.iter().enumerate() {
        dst.vertex_samples_mut()[v] = S::from_linear(filter_vertex(src, v, rule));
    }
    for e in 0..mesh.edge_count() {
        let re = dst.edge_resolution(e).segments();
        for i in 1..re {
            dst.edge_samples_mut(e)[(i - 1) as usize] = S::from_linear(filter_edge(src, e, 2 * i));
        }
    }
    let mut values = Vec::new();
    for f in 0..mesh.face_count() {
        values.clear();
        for_each_interior(dst.face_resolution(f).segments(), |a, b, _| {
            values.push(S::from_linear(filter_interior(src, f, 2 * a, 2 * b)));
        });
        dst.face_samples_mut(f).copy_from_slice(&values);
    }
    Ok(dst)
}

/// Gives the faces among `dirty` whose level-`l` resolution no longer follows `base`, and
/// their edges, new (zero) blocks in `level`; the caller then recomputes their samples.
fn restructure<S: ColorStorage>(
    base: &MeshColors<S>,
    level: &mut MeshColors<S>,
    l: usize,
    dirty: &[u32],
) -> Result<(), ColorsError> {
    let mesh = base.mesh().clone();
    let target = |f: usize| base.face_resolution(f).at_level(l);
    let faces: Vec<(usize, crate::resolution::Resolution, Vec<S>)> = dirty
        .iter()
        .map(|&f| f as usize)
        .filter(|&f| level.face_resolution(f) != target(f))
        .map(|f| (f, target(f), vec![S::default(); crate::lattice::interior_count(target(f).segments()) as usize]))
        .collect();
    if faces.is_empty() {
        return Ok(());
    }
    let mut edges: Vec<u32> = faces.iter().flat_map(|(f, _, _)| mesh.face_edges(*f)).collect();
    edges.sort_unstable();
    edges.dedup();
    let edges: Vec<(usize, crate::resolution::Resolution, Vec<S>)> = edges
        .into_iter()
        .map(|e| e as usize)
        .filter_map(|e| {
            let r = mesh.edge_uses(e).iter().map(|u| target(u.face as usize)).min()?;
            (r != level.edge_resolution(e)).then(|| (e, r, vec![S::default(); (r.segments() - 1) as usize]))
        })
        .collect();
    level.install(faces, edges)
}

/// The sorted faces that see any of the given vertex, edge or face samples: every face
/// around each vertex, every face of each edge, and the faces themselves.
pub fn faces_seeing(mesh: &Mesh, vertices: &[u32], edges: &[u32], faces: &[u32]) -> Vec<u32> {
    let mut out: Vec<u32> = faces.to_vec();
    for &v in vertices {
        for &e in mesh.vertex_edges(v as usize) {
            out.extend(mesh.edge_uses(e as usize).iter().map(|u| u.face));
        }
    }
    for &e in edges {
        out.extend(mesh.edge_uses(e as usize).iter().map(|u| u.face));
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The sorted faces whose colors a resolution change of `faces` can alter: those faces and
/// every face that shares one of their edges or vertices (lowering rewrites the edges'
/// and the vertices' samples too, see [`crate::LoweringFilter`]).
pub fn faces_seeing_resolution_change(mesh: &Mesh, faces: &[u32]) -> Vec<u32> {
    let mut vertices: Vec<u32> = faces.iter().flat_map(|&f| mesh.faces()[f as usize]).collect();
    vertices.sort_unstable();
    vertices.dedup();
    faces_seeing(mesh, &vertices, &[], faces)
}

/// Mesh colors with all their mip levels; level 0 is the painted base.
#[derive(Debug, Clone)]
pub struct MipChain<S: ColorStorage> {
    levels: Vec<MeshColors<S>>,
    rules: Vec<VertexRule>,
    min_levels: usize,
    /// Faces per resolution class at level 0, as of the last update (so that the number of
    /// levels follows the finest class without a pass over every face).
    class_faces: [u32; CLASSES],
    /// Each face's class at level 0 as of the last update.
    classes: Vec<u8>,
}

/// Number of resolution classes.
const CLASSES: usize = crate::resolution::MAX_LOG2_RESOLUTION as usize + 1;

impl<S: ColorStorage> MipChain<S> {
    /// Builds every level of `base`, down to the level where all faces are vertex colors.
    pub fn new(base: MeshColors<S>) -> Result<Self, ColorsError> {
        Self::with_min_levels(base, 1)
    }

    /// Like [`MipChain::new`], with at least `min_levels` levels (further levels keep
    /// filtering the vertex colors), so that faces can be refined up to class
    /// `min_levels - 1` without the number of levels changing.
    pub fn with_min_levels(base: MeshColors<S>, min_levels: usize) -> Result<Self, ColorsError> {
        let mesh = base.mesh().clone();
        let rules = (0..mesh.vertex_count()).map(|v| VertexRule::classify(&mesh, v)).collect();
        let min_levels = min_levels.clamp(1, CLASSES);
        let classes: Vec<u8> = base.face_resolutions().iter().map(|r| r.log2()).collect();
        let mut class_faces = [0u32; CLASSES];
        for &k in &classes {
            class_faces[k as usize] += 1;
        }
        let mut chain = Self { levels: vec![base], rules, min_levels, class_faces, classes };
        chain.rebuild()?;
        Ok(chain)
    }

    /// The number of levels the base's resolutions need (`1 + ` the finest class, at least
    /// the minimum asked for).
    fn wanted_levels(&self) -> usize {
        let top = self.class_faces.iter().rposition(|&n| n > 0).unwrap_or(0);
        (top + 1).max(self.min_levels)
    }

    /// Recomputes every level from level 0.
    pub fn rebuild(&mut self) -> Result<(), ColorsError> {
        self.classes.clear();
        self.classes.extend(self.levels[0].face_resolutions().iter().map(|r| r.log2()));
        self.class_faces = [0; CLASSES];
        for &k in &self.classes {
            self.class_faces[k as usize] += 1;
        }
        self.levels.truncate(1);
        for _ in 1..self.wanted_levels() {
            let next = downsample(self.levels.last().expect("level 0 exists"), &self.rules)?;
            self.levels.push(next);
        }
        Ok(())
    }

    /// The fewest levels the chain keeps ([`MipChain::with_min_levels`]): a chain made with
    /// the same minimum over the same resolutions has the same levels.
    #[inline]
    pub fn min_levels(&self) -> usize {
        self.min_levels
    }

    /// Number of levels: `1 + log2` of the largest face resolution (or the minimum asked for).
    #[inline]
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Level `level` (0 is the base).
    pub fn level(&self, level: usize) -> Result<&MeshColors<S>, ColorsError> {
        self.levels.get(level).ok_or(ColorsError::LevelOutOfRange { level, level_count: self.levels.len() })
    }

    /// All levels, finest first.
    #[inline]
    pub fn levels(&self) -> &[MeshColors<S>] {
        &self.levels
    }

    /// Heap bytes of the coarser levels (1 and up) and the per-vertex filter rules, as
    /// allocated; level 0 is the document's own samples ([`MeshColors::heap_bytes`]).
    pub fn coarse_heap_bytes(&self) -> u64 {
        let levels: u64 = self.levels[1..].iter().map(MeshColors::heap_bytes).sum();
        levels + ((self.rules.capacity() * size_of::<VertexRule>()) + self.classes.capacity()) as u64
    }

    /// The base colors (level 0).
    #[inline]
    pub fn base(&self) -> &MeshColors<S> {
        &self.levels[0]
    }

    /// The base colors, mutable. After changing samples call [`MipChain::update`] with the
    /// faces whose lattice values changed; after changing resolutions call [`MipChain::rebuild`].
    #[inline]
    pub fn base_mut(&mut self) -> &mut MeshColors<S> {
        &mut self.levels[0]
    }

    /// Refreshes the coarser levels after the base's samples changed on `dirty` faces and
    /// returns, per level, the sorted faces whose lattice values may have changed there.
    ///
    /// `dirty` must hold every face that sees a changed sample (a changed vertex or edge
    /// sample dirties all faces around it; see [`faces_seeing`]) and every face whose
    /// resolution changed. Level `l+1` recomputes every sample of the level-`l` dirty faces;
    /// its own dirty set is then the faces around their vertices, so the region grows by one
    /// vertex ring per level. Faces whose resolution changed get new blocks at every level
    /// first (so a resolution change costs in proportion to the faces it touches). When the
    /// finest class changes, levels are added (filtered from the coarsest one: vertex colors
    /// only, so in proportion to the vertices; every face is reported at a new level) or
    /// dropped; nothing is rebuilt.
    pub fn update(&mut self, dirty: &[u32]) -> Result<Vec<Vec<u32>>, ColorsError> {
        let mut current: Vec<u32> = dirty.to_vec();
        current.sort_unstable();
        current.dedup();
        for &f in &current {
            self.levels[0].check_face(f as usize)?;
        }
        let stale = current.iter().any(|&f| {
            let r = self.levels[0].face_resolution(f as usize);
            self.levels.iter().enumerate().any(|(l, level)| level.face_resolution(f as usize) != r.at_level(l))
        });
        for &f in &current {
            let k = self.levels[0].face_resolution(f as usize).log2();
            let old = std::mem::replace(&mut self.classes[f as usize], k);
            self.class_faces[old as usize] -= 1;
            self.class_faces[k as usize] += 1;
        }
        let wanted = self.wanted_levels();
        self.levels.truncate(wanted);
        let mesh = self.levels[0].mesh().clone();
        let mut per_level = vec![current.clone()];
        for l in 1..self.levels.len() {
            let (finer, coarser) = self.levels.split_at_mut(l);
            let (src, dst) = (&finer[l - 1], &mut coarser[0]);
            if stale {
                restructure(&finer[0], dst, l, &current)?;
            }
            let mut vertices: Vec<u32> = current.iter().flat_map(|&f| mesh.faces()[f as usize]).collect();
            vertices.sort_unstable();
            vertices.dedup();
            let mut edges: Vec<u32> = current.iter().flat_map(|&f| mesh.face_edges(f as usize)).collect();
            edges.sort_unstable();
            edges.dedup();
            for &v in &vertices {
                dst.vertex_samples_mut()[v as usize] =
                    S::from_linear(filter_vertex(src, v as usize, self.rules[v as usize]));
            }
            for &e in &edges {
                let re = dst.edge_resolution(e as usize).segments();
                for i in 1..re {
                    dst.edge_samples_mut(e as usize)[(i - 1) as usize] =
                        S::from_linear(filter_edge(src, e as usize, 2 * i));
                }
            }
            let mut values = Vec::new();
            for &f in &current {
                values.clear();
                for_each_interior(dst.face_resolution(f as usize).segments(), |a, b, _| {
                    values.push(S::from_linear(filter_interior(src, f as usize, 2 * a, 2 * b)));
                });
                dst.face_samples_mut(f as usize).copy_from_slice(&values);
            }
            current = faces_seeing(&mesh, &vertices, &edges, &current);
            per_level.push(current.clone());
        }
        if self.levels.len() < wanted {
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            let all: Vec<u32> = (0..mesh.face_count() as u32).collect();
            while self.levels.len() < wanted {
                let next = downsample(self.levels.last().expect("level 0 exists"), &self.rules)?;
                self.levels.push(next);
                per_level.push(all.clone());
            }
        }
        Ok(per_level)
    }

    /// Gives back the base colors.
    pub fn into_base(mut self) -> MeshColors<S> {
        self.levels.swap_remove(0)
    }

    /// Evaluates level `level` at `bary` in `face` with `filter`.
    pub fn eval(
        &self,
        level: usize,
        face: usize,
        bary: Barycentric,
        filter: Filter,
    ) -> Result<LinearRgba, ColorsError> {
        self.level(level)?.eval(face, bary, filter)
    }

    /// Trilinear evaluation at fractional level `level` (clamped to the chain): the lerp of
    /// the two nearest levels evaluated with `filter`.
    pub fn eval_trilinear(
        &self,
        level: f64,
        face: usize,
        bary: Barycentric,
        filter: Filter,
    ) -> Result<LinearRgba, ColorsError> {
        #[expect(clippy::cast_precision_loss, reason = "few levels")]
        let top = (self.levels.len() - 1) as f64;
        let level = if level.is_nan() { 0.0 } else { level.clamp(0.0, top) };
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped to the chain")]
        let lo = level.floor() as usize;
        let frac = level - level.floor();
        let c0 = self.eval(lo, face, bary, filter)?;
        if frac == 0.0 {
            return Ok(c0);
        }
        let c1 = self.eval(lo + 1, face, bary, filter)?;
        Ok(c0.lerp(c1, frac))
    }
}
