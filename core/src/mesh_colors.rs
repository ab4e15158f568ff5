//! [`MeshColors`]: the color samples of a mesh, on vertices, edges and faces (`core/docs/rules.md` §1–2).
//!
//! Storage: one sample per vertex; `R_e - 1` samples per edge in its canonical direction
//! (lower vertex index to higher), where `R_e` is the minimum resolution of the edge's
//! faces; `(R_f-1)(R_f-2)/2` interior samples per face. A face whose resolution exceeds an
//! edge's sees that edge's lattice points as the linear interpolation of the edge's samples,
//! so both sides of every edge see the same colors: no seams, by construction.
//!
//! Edge and face samples live in one arena; a resolution change appends the new block and
//! leaves the old one as garbage until the arena is compacted, so changing a few faces costs
//! time in proportion to those faces, not to the mesh.

use std::sync::Arc;

use crate::color::{ColorStorage, LinearRgba, Rgba16};
use crate::error::ColorsError;
use crate::lattice::{LatticeSite, classify, interior_count};
use crate::mesh::Mesh;
use crate::resolution::Resolution;

/// Default budget of stored samples per [`MeshColors`]: 2^28 samples, 2 GiB as [`Rgba16`].
pub const DEFAULT_SAMPLE_LIMIT: u64 = 1 << 28;

/// The address of one stored sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SampleKey {
    /// The sample of vertex `0`.
    Vertex(u32),
    /// Edge sample `index` (`1 ..= R_e - 1`, counted from the edge's lower vertex).
    Edge {
        /// The edge.
        edge: u32,
        /// Position along the edge in edge-lattice steps from its lower vertex.
        index: u32,
    },
    /// Interior sample `index` of a face (see [`crate::lattice`] for the numbering).
    Face {
        /// The face.
        face: u32,
        /// Interior index.
        index: u32,
    },
}

/// What a face's lattice point reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LatticeRef {
    /// Exactly one stored sample.
    Stored(SampleKey),
    /// A point on an edge coarser than the face: `(1 - t) lo + t hi` of two stored samples.
    Interpolated {
        /// The sample towards the edge's lower vertex.
        lo: SampleKey,
        /// The sample towards the edge's higher vertex.
        hi: SampleKey,
        /// Interpolation parameter in (0, 1).
        t: f64,
    },
}

/// The mesh colors of one mesh, stored as `S` (by default [`Rgba16`], 8 bytes per sample).
#[derive(Debug, Clone)]
pub struct MeshColors<S: ColorStorage = Rgba16> {
    mesh: Arc<Mesh>,
    face_res: Vec<Resolution>,
    edge_res: Vec<Resolution>,
    vertex_samples: Vec<S>,
    edge_start: Vec<u32>,
    face_start: Vec<u32>,
    arena: Vec<S>,
    garbage: u64,
    sample_limit: u64,
    /// Stored samples (vertices + edge samples + face samples), kept up to date.
    stored: u64,
}

/// Samples stored on edges and faces (not vertices) for the given resolutions.
pub(crate) fn arena_samples(mesh: &Mesh, face_res: &[Resolution], edge_res: &[Resolution]) -> u64 {
    let e: u64 = edge_res.iter().map(|r| u64::from(r.segments() - 1)).sum();
    let f: u64 = face_res.iter().map(|r| u64::from(interior_count(r.segments()))).sum();
    debug_assert_eq!(edge_res.len(), mesh.edge_count());
    e + f
}

/// Edge resolutions implied by face resolutions: the minimum over each edge's faces.
pub(crate) fn edge_resolutions(mesh: &Mesh, face_res: &[Resolution]) -> Vec<Resolution> {
    (0..mesh.edge_count())
        .map(|e| mesh.edge_uses(e).iter().map(|u| face_res[u.face as usize]).min().unwrap_or(Resolution::ONE))
        .collect()
}

impl<S: ColorStorage> MeshColors<S> {
    /// Mesh colors with every face at `resolution`, every sample set to `fill`.
    pub fn new(mesh: Arc<Mesh>, resolution: Resolution, fill: LinearRgba) -> Result<Self, ColorsError> {
        let face_res = vec![resolution; mesh.face_count()];
        Self::with_resolutions(mesh, face_res, fill)
    }

    /// Mesh colors with the given per-face resolutions, every sample set to `fill`.
    pub fn with_resolutions(mesh: Arc<Mesh>, face_res: Vec<Resolution>, fill: LinearRgba) -> Result<Self, ColorsError> {
        Self::with_resolutions_and_limit(mesh, face_res, fill, DEFAULT_SAMPLE_LIMIT)
    }

    /// Like [`MeshColors::with_resolutions`] with an explicit sample budget.
    pub fn with_resolutions_and_limit(
        mesh: Arc<Mesh>,
        face_res: Vec<Resolution>,
        fill: LinearRgba,
        sample_limit: u64,
    ) -> Result<Self, ColorsError> {
        if face_res.len() != mesh.face_count() {
            return Err(ColorsError::MeshMismatch {
                detail: format!("{} resolutions for {} faces", face_res.len(), mesh.face_count()),
            });
        }
        if !fill.is_finite() {
            return Err(ColorsError::NonFiniteColor { color: fill.0 });
        }
        let edge_res = edge_resolutions(&mesh, &face_res);
        let total = mesh.vertex_count() as u64 + arena_samples(&mesh, &face_res, &edge_res);
        check_budget(total, sample_limit)?;
        let value = S::from_linear(fill);
        let arena_len = total - mesh.vertex_count() as u64;
        let mut arena = Vec::new();
        try_reserve(&mut arena, arena_len)?;
        let mut edge_start = Vec::with_capacity(edge_res.len());
        let mut offset = 0u32;
        for r in &edge_res {
            edge_start.push(offset);
            offset += r.segments() - 1;
        }
        let mut face_start = Vec::with_capacity(face_res.len());
        for r in &face_res {
            face_start.push(offset);
            offset += interior_count(r.segments());
        }
        arena.resize(offset as usize, value);
        let mut vertex_samples = Vec::new();
        try_reserve(&mut vertex_samples, mesh.vertex_count() as u64)?;
        vertex_samples.resize(mesh.vertex_count(), value);
        Ok(Self {
            mesh,
            face_res,
            edge_res,
            vertex_samples,
            edge_start,
            face_start,
            arena,
            garbage: 0,
            sample_limit,
            stored: total,
        })
    }

    /// The mesh these colors belong to.
    #[inline]
    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }

    /// The budget of stored samples.
    #[inline]
    pub fn sample_limit(&self) -> u64 {
        self.sample_limit
    }

    /// Sets the budget of stored samples (used by later resolution changes).
    pub fn set_sample_limit(&mut self, limit: u64) {
        self.sample_limit = limit;
    }

    /// The resolution of face `face`.
    #[inline]
    pub fn face_resolution(&self, face: usize) -> Resolution {
        self.face_res[face]
    }

    /// Every face's resolution.
    #[inline]
    pub fn face_resolutions(&self) -> &[Resolution] {
        &self.face_res
    }

    /// The resolution of edge `edge` (minimum of its faces').
    #[inline]
    pub fn edge_resolution(&self, edge: usize) -> Resolution {
        self.edge_res[edge]
    }

    /// Every edge's resolution.
    #[inline]
    pub fn edge_resolutions(&self) -> &[Resolution] {
        &self.edge_res
    }

    /// Number of stored samples: vertices + edge samples + face samples (kept up to date by
    /// every change, so this costs nothing; `core/tests/resolution.rs` recounts it).
    pub fn sample_count(&self) -> u64 {
        self.stored
    }

    /// Bytes of sample storage in use (stored samples times `S::BYTES`, without garbage).
    pub fn sample_bytes(&self) -> u64 {
        self.sample_count() * S::BYTES as u64
    }

    /// Bytes this value holds on the heap as allocated: samples (with the arena's garbage and
    /// spare capacity), the per-face and per-edge resolutions and arena offsets. The mesh is
    /// shared and not counted.
    pub fn heap_bytes(&self) -> u64 {
        let samples = (self.vertex_samples.capacity() + self.arena.capacity()) * size_of::<S>();
        let offsets = (self.edge_start.capacity() + self.face_start.capacity()) * size_of::<u32>();
        let res = (self.face_res.capacity() + self.edge_res.capacity()) * size_of::<Resolution>();
        (samples + offsets + res) as u64
    }

    /// The vertex samples, indexed by vertex.
    #[inline]
    pub fn vertex_samples(&self) -> &[S] {
        &self.vertex_samples
    }

    /// The vertex samples, mutable.
    #[inline]
    pub fn vertex_samples_mut(&mut self) -> &mut [S] {
        &mut self.vertex_samples
    }

    /// The `R_e - 1` samples of edge `edge`, from its lower vertex to its higher.
    #[inline]
    pub fn edge_samples(&self, edge: usize) -> &[S] {
        let start = self.edge_start[edge] as usize;
        &self.arena[start..start + (self.edge_res[edge].segments() - 1) as usize]
    }

    /// The samples of edge `edge`, mutable.
    #[inline]
    pub fn edge_samples_mut(&mut self, edge: usize) -> &mut [S] {
        let start = self.edge_start[edge] as usize;
        let len = (self.edge_res[edge].segments() - 1) as usize;
        &mut self.arena[start..start + len]
    }

    /// The interior samples of face `face`, in lattice index order.
    #[inline]
    pub fn face_samples(&self, face: usize) -> &[S] {
        let start = self.face_start[face] as usize;
        &self.arena[start..start + interior_count(self.face_res[face].segments()) as usize]
    }

    /// The interior samples of face `face`, mutable.
    #[inline]
    pub fn face_samples_mut(&mut self, face: usize) -> &mut [S] {
        let start = self.face_start[face] as usize;
        let len = interior_count(self.face_res[face].segments()) as usize;
        &mut self.arena[start..start + len]
    }

    /// Checks that `key` addresses a stored sample.
    pub fn check_key(&self, key: SampleKey) -> Result<(), ColorsError> {
        match key {
            SampleKey::Vertex(v) if (v as usize) < self.vertex_samples.len() => Ok(()),
            SampleKey::Vertex(v) => {
                Err(ColorsError::VertexOutOfRange { vertex: v as usize, vertex_count: self.vertex_samples.len() })
            }
            SampleKey::Edge { edge, index } => {
                let ok = (edge as usize) < self.edge_res.len()
                    && index >= 1
                    && index < self.edge_res[edge as usize].segments();
                if ok {
                    Ok(())
                } else {
                    Err(ColorsError::EdgeSampleOutOfRange { edge: edge as usize, index: index as usize })
                }
            }
            SampleKey::Face { face, index } => {
                self.check_face(face as usize)?;
                if index < interior_count(self.face_res[face as usize].segments()) {
                    Ok(())
                } else {
                    Err(ColorsError::FaceSampleOutOfRange { face: face as usize, index: index as usize })
                }
            }
        }
    }

    /// Checks that `face` exists.
    #[inline]
    pub fn check_face(&self, face: usize) -> Result<(), ColorsError> {
        if face < self.face_res.len() {
            Ok(())
        } else {
            Err(ColorsError::FaceOutOfRange { face, face_count: self.face_res.len() })
        }
    }

    /// The stored value at `key` (already checked).
    #[inline]
    pub(crate) fn stored(&self, key: SampleKey) -> S {
        match key {
            SampleKey::Vertex(v) => self.vertex_samples[v as usize],
            SampleKey::Edge { edge, index } => self.arena[(self.edge_start[edge as usize] + index - 1) as usize],
            SampleKey::Face { face, index } => self.arena[(self.face_start[face as usize] + index) as usize],
        }
    }

    /// The stored value at `key` (already checked), mutable.
    #[inline]
    pub(crate) fn stored_mut(&mut self, key: SampleKey) -> &mut S {
        match key {
            SampleKey::Vertex(v) => &mut self.vertex_samples[v as usize],
            SampleKey::Edge { edge, index } => &mut self.arena[(self.edge_start[edge as usize] + index - 1) as usize],
            SampleKey::Face { face, index } => &mut self.arena[(self.face_start[face as usize] + index) as usize],
        }
    }

    /// The color of the sample at `key`.
    pub fn get(&self, key: SampleKey) -> Result<LinearRgba, ColorsError> {
        self.check_key(key)?;
        Ok(self.stored(key).to_linear())
    }

    /// Sets the sample at `key` (rounded to the storage precision). Rejects non-finite colors.
    pub fn set(&mut self, key: SampleKey, color: LinearRgba) -> Result<(), ColorsError> {
        self.check_key(key)?;
        if !color.is_finite() {
            return Err(ColorsError::NonFiniteColor { color: color.0 });
        }
        *self.stored_mut(key) = S::from_linear(color);
        Ok(())
    }

    /// What lattice point `(a, b)` of `face` reads: a stored sample or an interpolation.
    pub fn lattice_ref(&self, face: usize, a: u32, b: u32) -> Result<LatticeRef, ColorsError> {
        self.check_face(face)?;
        let r = self.face_res[face].segments();
        if u64::from(a) + u64::from(b) > u64::from(r) {
            return Err(ColorsError::LatticePointOutOfRange { face, a, b, resolution: r });
        }
        Ok(self.lattice_ref_unchecked(face, a, b))
    }

    fn lattice_ref_unchecked(&self, face: usize, a: u32, b: u32) -> LatticeRef {
        let r = self.face_res[face].segments();
        match classify(r, a, b) {
            LatticeSite::Corner(c) => LatticeRef::Stored(SampleKey::Vertex(self.mesh.faces()[face][c as usize])),
            LatticeSite::Interior(index) =>
            {
                #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
                LatticeRef::Stored(SampleKey::Face { face: face as u32, index })
            }
            LatticeSite::Edge { edge: local, step } => {
                let edge = self.mesh.face_edges(face)[local as usize];
                let canonical = if self.mesh.is_forward(face, local) { step } else { r - step };
                let re = self.edge_res[edge as usize].segments();
                let m = r / re;
                let (index, rem) = (canonical / m, canonical % m);
                let key = |i: u32| self.edge_point_key(edge as usize, i);
                if rem == 0 {
                    LatticeRef::Stored(key(index))
                } else {
                    LatticeRef::Interpolated { lo: key(index), hi: key(index + 1), t: f64::from(rem) / f64::from(m) }
                }
            }
        }
    }

    /// The key of edge lattice point `i` (`0 ..= R_e`, from the lower vertex): a vertex at the ends.
    #[inline]
    pub fn edge_point_key(&self, edge: usize, i: u32) -> SampleKey {
        let [lo, hi] = self.mesh.edges()[edge];
        if i == 0 {
            SampleKey::Vertex(lo)
        } else if i == self.edge_res[edge].segments() {
            SampleKey::Vertex(hi)
        } else {
            #[expect(clippy::cast_possible_truncation, reason = "edge count < u32::MAX")]
            SampleKey::Edge { edge: edge as u32, index: i }
        }
    }

    /// The color of edge lattice point `i` (`0 ..= R_e`, from the lower vertex).
    #[inline]
    pub fn edge_point_value(&self, edge: usize, i: u32) -> LinearRgba {
        self.stored(self.edge_point_key(edge, i)).to_linear()
    }

    /// The color a face sees at its lattice point `(a, b)`; `a + b <= R` is required.
    #[inline]
    pub fn lattice_value(&self, face: usize, a: u32, b: u32) -> LinearRgba {
        match self.lattice_ref_unchecked(face, a, b) {
            LatticeRef::Stored(key) => self.stored(key).to_linear(),
            LatticeRef::Interpolated { lo, hi, t } => self.stored(lo).to_linear().lerp(self.stored(hi).to_linear(), t),
        }
    }

    /// Sets the sample behind lattice point `(a, b)` of `face`. Points interpolated from a
    /// coarser edge have no sample of their own and return [`ColorsError::NotStored`].
    pub fn set_lattice(&mut self, face: usize, a: u32, b: u32, color: LinearRgba) -> Result<(), ColorsError> {
        match self.lattice_ref(face, a, b)? {
            LatticeRef::Stored(key) => self.set(key, color),
            LatticeRef::Interpolated { .. } => Err(ColorsError::NotStored { face, a, b }),
        }
    }

    /// Calls `visit` with every stored sample's key, vertices first, then edges, then faces.
    pub fn for_each_key(&self, mut visit: impl FnMut(SampleKey)) {
        #[expect(clippy::cast_possible_truncation, reason = "counts < u32::MAX")]
        {
            for v in 0..self.vertex_samples.len() {
                visit(SampleKey::Vertex(v as u32));
            }
            for (e, r) in self.edge_res.iter().enumerate() {
                for index in 1..r.segments() {
                    visit(SampleKey::Edge { edge: e as u32, index });
                }
            }
            for (f, r) in self.face_res.iter().enumerate() {
                for index in 0..interior_count(r.segments()) {
                    visit(SampleKey::Face { face: f as u32, index });
                }
            }
        }
    }

    /// Sets every sample from a function of its position on the surface (world units):
    /// used to paint procedural fields and in tests. A non-finite color is an error, and
    /// then nothing changes.
    pub fn fill_with(&mut self, mut color_at: impl FnMut(glam::DVec3) -> LinearRgba) -> Result<(), ColorsError> {
        let mut bad = None;
        let mut checked = |p: glam::DVec3| {
            let c = color_at(p);
            if !c.is_finite() && bad.is_none() {
                bad = Some(c);
            }
            c
        };
        let mut next = self.clone();
        next.fill_unchecked(&mut checked);
        if let Some(c) = bad {
            return Err(ColorsError::NonFiniteColor { color: c.0 });
        }
        *self = next;
        Ok(())
    }

    fn fill_unchecked(&mut self, mut color_at: impl FnMut(glam::DVec3) -> LinearRgba) {
        let mesh = Arc::clone(&self.mesh);
        for (v, p) in mesh.positions().iter().enumerate() {
            self.vertex_samples[v] = S::from_linear(color_at(*p));
        }
        for e in 0..mesh.edge_count() {
            let [lo, hi] = mesh.edges()[e];
            let (p, q) = (mesh.positions()[lo as usize], mesh.positions()[hi as usize]);
            let re = self.edge_res[e].segments();
            for i in 1..re {
                let pos = p.lerp(q, f64::from(i) / f64::from(re));
                self.edge_samples_mut(e)[(i - 1) as usize] = S::from_linear(color_at(pos));
            }
        }
        for f in 0..mesh.face_count() {
            let [p0, p1, p2] = mesh.face_positions(f);
            let r = f64::from(self.face_res[f].segments());
            let mut values = Vec::new();
            crate::lattice::for_each_interior(self.face_res[f].segments(), |a, b, _| {
                let pos = p0 + (p1 - p0) * (f64::from(a) / r) + (p2 - p0) * (f64::from(b) / r);
                values.push(S::from_linear(color_at(pos)));
            });
            self.face_samples_mut(f).copy_from_slice(&values);
        }
    }

    /// Installs new resolutions and storage blocks for the given faces and edges. The caller
    /// passes complete sample blocks for every changed face and edge; nothing is checked
    /// beyond lengths (crate-internal, used by resolution changes and mip building).
    pub(crate) fn install(
        &mut self,
        faces: Vec<(usize, Resolution, Vec<S>)>,
        edges: Vec<(usize, Resolution, Vec<S>)>,
    ) -> Result<(), ColorsError> {
        let added: u64 =
            faces.iter().map(|f| f.2.len() as u64).sum::<u64>() + edges.iter().map(|e| e.2.len() as u64).sum::<u64>();
        let freed: u64 = faces.iter().map(|f| u64::from(interior_count(self.face_res[f.0].segments()))).sum::<u64>()
            + edges.iter().map(|e| u64::from(self.edge_res[e.0].segments() - 1)).sum::<u64>();
        let total = self.sample_count() + added - freed;
        check_budget(total, self.sample_limit)?;
        if self.arena.len() as u64 + added > u64::from(u32::MAX) {
            self.compact()?;
            if self.arena.len() as u64 + added > u64::from(u32::MAX) {
                return Err(ColorsError::TooManySamples { requested: total, limit: u64::from(u32::MAX) });
            }
        }
        try_reserve(&mut self.arena, added)?;
        for (f, r, samples) in faces {
            debug_assert_eq!(samples.len(), interior_count(r.segments()) as usize);
            self.garbage += u64::from(interior_count(self.face_res[f].segments()));
            #[expect(clippy::cast_possible_truncation, reason = "arena length checked against u32::MAX above")]
            {
                self.face_start[f] = self.arena.len() as u32;
            }
            self.arena.extend_from_slice(&samples);
            self.face_res[f] = r;
        }
        for (e, r, samples) in edges {
            debug_assert_eq!(samples.len(), (r.segments() - 1) as usize);
            self.garbage += u64::from(self.edge_res[e].segments() - 1);
            #[expect(clippy::cast_possible_truncation, reason = "arena length checked against u32::MAX above")]
            {
                self.edge_start[e] = self.arena.len() as u32;
            }
            self.arena.extend_from_slice(&samples);
            self.edge_res[e] = r;
        }
        self.stored = total;
        if self.garbage > 4096 && self.garbage * 2 > self.arena.len() as u64 {
            self.compact()?;
        }
        Ok(())
    }

    /// Replaces the resolutions and samples of the given faces and edges, and the samples of
    /// the given vertices: what a recovery journal recorded of them. Each block's length
    /// must match its resolution. Edge resolutions are not compared with their faces' here,
    /// since a journal restores the faces in several records: [`MeshColors::check_structure`]
    /// checks once every record is in.
    pub fn replace_elements(
        &mut self,
        faces: Vec<(usize, Resolution, Vec<S>)>,
        edges: Vec<(usize, Resolution, Vec<S>)>,
        vertices: &[(usize, S)],
    ) -> Result<(), ColorsError> {
        for (f, r, samples) in &faces {
            self.check_face(*f)?;
            if samples.len() != interior_count(r.segments()) as usize {
                return Err(ColorsError::MeshMismatch {
                    detail: format!("face {f} at R = {} has {} samples", r.segments(), samples.len()),
                });
            }
        }
        for (e, r, samples) in &edges {
            if *e >= self.edge_res.len() || samples.len() != (r.segments() - 1) as usize {
                return Err(ColorsError::EdgeSampleOutOfRange { edge: *e, index: samples.len() });
            }
        }
        for &(v, _) in vertices {
            if v >= self.vertex_samples.len() {
                return Err(ColorsError::VertexOutOfRange { vertex: v, vertex_count: self.vertex_samples.len() });
            }
        }
        self.install(faces, edges)?;
        for &(v, s) in vertices {
            self.vertex_samples[v] = s;
        }
        Ok(())
    }

    /// Checks that every edge's resolution is the minimum of its faces' (the invariant every
    /// change keeps; [`MeshColors::replace_elements`] leaves it to the caller).
    pub fn check_structure(&self) -> Result<(), ColorsError> {
        for e in 0..self.edge_res.len() {
            let min = self.mesh.edge_uses(e).iter().map(|u| self.face_res[u.face as usize]).min();
            if min.is_some_and(|m| m != self.edge_res[e]) {
                return Err(ColorsError::MeshMismatch {
                    detail: format!(
                        "edge {e} has R = {} and its faces' least resolution is {}",
                        self.edge_res[e].segments(),
                        min.map_or(0, Resolution::segments)
                    ),
                });
            }
        }
        Ok(())
    }

    /// Rewrites the arena without garbage.
    fn compact(&mut self) -> Result<(), ColorsError> {
        let live = arena_samples(&self.mesh, &self.face_res, &self.edge_res);
        let mut arena = Vec::new();
        try_reserve(&mut arena, live)?;
        for e in 0..self.edge_res.len() {
            let start = arena.len();
            arena.extend_from_slice(self.edge_samples(e));
            #[expect(clippy::cast_possible_truncation, reason = "live samples <= previous arena length")]
            {
                self.edge_start[e] = start as u32;
            }
        }
        for f in 0..self.face_res.len() {
            let start = arena.len();
            arena.extend_from_slice(self.face_samples(f));
            #[expect(clippy::cast_possible_truncation, reason = "live samples <= previous arena length")]
            {
                self.face_start[f] = start as u32;
            }
        }
        self.arena = arena;
        self.garbage = 0;
        Ok(())
    }

    /// Arena slots held by replaced blocks, not yet reclaimed.
    pub fn garbage_samples(&self) -> u64 {
        self.garbage
    }

    /// A copy of these colors converted to another storage type.
    pub fn convert<T: ColorStorage>(&self) -> MeshColors<T> {
        let conv = |s: &S| T::from_linear(s.to_linear());
        MeshColors {
            mesh: Arc::clone(&self.mesh),
            face_res: self.face_res.clone(),
            edge_res: self.edge_res.clone(),
            vertex_samples: self.vertex_samples.iter().map(conv).collect(),
            edge_start: self.edge_start.clone(),
            face_start: self.face_start.clone(),
            arena: self.arena.iter().map(conv).collect(),
            garbage: self.garbage,
            sample_limit: self.sample_limit,
            stored: self.stored,
        }
    }
}

/// Errors when `total` exceeds `limit`.
pub(crate) fn check_budget(total: u64, limit: u64) -> Result<(), ColorsError> {
    if total > limit || total > u64::from(u32::MAX) {
        Err(ColorsError::TooManySamples { requested: total, limit: limit.min(u64::from(u32::MAX)) })
    } else {
        Ok(())
    }
}

fn try_reserve<T>(v: &mut Vec<T>, additional: u64) -> Result<(), ColorsError> {
    let n = usize::try_from(additional).map_err(|_| ColorsError::OutOfMemory { samples: additional })?;
    v.try_reserve(n).map_err(|_| ColorsError::OutOfMemory { samples: additional })
}
