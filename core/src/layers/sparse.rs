//! [`SparseSamples`]: one channel of one layer (or one mask), stored only on the vertices,
//! edges and faces it was written on (`core/docs/layers.md`, "Sparse storage").
//!
//! Everything never written holds the store's *clear* value (transparent for a layer, white
//! or black for a mask), at whatever resolution the document has there. A written element
//! keeps the resolution it was written at: when the document later refines or coarsens the
//! face, reads interpolate the element linearly at the document's lattice points (a raise
//! reads exactly what the element showed), and the next write brings the element to the
//! document's resolution first. Edge samples are stored once per edge, in its canonical
//! direction, as in [`MeshColors`]; both faces of an edge read them, so a layer has no seams.

use std::collections::HashMap;

use crate::color::{ColorStorage, LinearRgba, Rgba16};
use crate::error::ColorsError;
use crate::lattice::{LatticeSite, classify, for_each_interior, interior_count};
use crate::mesh::Mesh;
use crate::mesh_colors::{MeshColors, SampleKey};
use crate::resolution::Resolution;

/// Where one written edge's or face's samples sit in the arena, and at which resolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Block {
    start: u32,
    res: Resolution,
}

/// The samples of one channel on the elements written so far.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseSamples {
    clear: Rgba16,
    vertices: HashMap<u32, Rgba16>,
    edges: HashMap<u32, Block>,
    faces: HashMap<u32, Block>,
    arena: Vec<Rgba16>,
    /// Arena samples no block points at any more (left by resolution changes).
    garbage: usize,
}

impl SparseSamples {
    /// An empty store whose unwritten samples read `clear`.
    pub fn new(clear: LinearRgba) -> Self {
        Self {
            clear: Rgba16::from_linear(clear),
            vertices: HashMap::new(),
            edges: HashMap::new(),
            faces: HashMap::new(),
            arena: Vec::new(),
            garbage: 0,
        }
    }

    /// An empty store of transparent samples (a layer's channel).
    pub fn transparent() -> Self {
        Self::new(LinearRgba::ZERO)
    }

    /// What an unwritten sample reads.
    pub fn clear_value(&self) -> LinearRgba {
        self.clear.to_linear()
    }

    /// Whether nothing was written.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty() && self.edges.is_empty() && self.faces.is_empty()
    }

    /// Samples held (vertices, and edge and face samples in use).
    pub fn sample_count(&self) -> u64 {
        (self.vertices.len() + self.arena.len() - self.garbage) as u64
    }

    /// Bytes allocated: the arena and the three maps at their capacity (a map entry costs
    /// its key and value plus one control byte).
    pub fn heap_bytes(&self) -> u64 {
        let map = |cap: usize, entry: usize| (cap * (entry + 1)) as u64;
        map(self.vertices.capacity(), size_of::<(u32, Rgba16)>())
            + map(self.edges.capacity(), size_of::<(u32, Block)>())
            + map(self.faces.capacity(), size_of::<(u32, Block)>())
            + (self.arena.capacity() * size_of::<Rgba16>()) as u64
    }

    /// The sorted faces that see a written element: whose colors this store can change.
    pub fn touched_faces(&self, mesh: &Mesh) -> Vec<u32> {
        let vs: Vec<u32> = self.vertices.keys().copied().collect();
        let es: Vec<u32> = self.edges.keys().copied().collect();
        let fs: Vec<u32> = self.faces.keys().copied().collect();
        crate::mip::faces_seeing(mesh, &vs, &es, &fs)
    }

    /// The value at the stored sample `key` of `document` (whose resolutions say where the
    /// sample lies).
    pub fn get<S: ColorStorage>(&self, document: &MeshColors<S>, key: SampleKey) -> LinearRgba {
        let mesh = document.mesh();
        match key {
            SampleKey::Vertex(v) => self.vertex(v),
            SampleKey::Edge { edge, index } => {
                let r = document.edge_resolution(edge as usize);
                match self.edges.get(&edge) {
                    Some(b) if b.res == r => self.arena[(b.start + index - 1) as usize].to_linear(),
                    _ => self.edge_at(mesh, edge, f64::from(index) / f64::from(r.segments()), r),
                }
            }
            SampleKey::Face { face, index } => {
                let r = document.face_resolution(face as usize);
                match self.faces.get(&face) {
                    None => self.clear.to_linear(),
                    Some(b) if b.res == r => self.arena[(b.start + index) as usize].to_linear(),
                    Some(_) => {
                        let (a, b) = interior_point(r.segments(), index);
                        let rf = f64::from(r.segments());
                        self.face_at(document, face, f64::from(a) / rf, f64::from(b) / rf)
                    }
                }
            }
        }
    }

    /// Writes `value` at the stored sample `key` of `document`, first bringing the element
    /// that owns it to the document's resolution there.
    pub fn set<S: ColorStorage>(
        &mut self,
        document: &MeshColors<S>,
        key: SampleKey,
        value: LinearRgba,
    ) -> Result<(), ColorsError> {
        document.check_key(key)?;
        if !value.is_finite() {
            return Err(ColorsError::NonFiniteColor { color: value.0 });
        }
        let stored = Rgba16::from_linear(value);
        match key {
            SampleKey::Vertex(v) => {
                self.vertices.insert(v, stored);
            }
            SampleKey::Edge { edge, index } => {
                let start = self.edge_block(document, edge);
                self.arena[(start + index - 1) as usize] = stored;
            }
            SampleKey::Face { face, index } => {
                let start = self.face_block(document, face);
                self.arena[(start + index) as usize] = stored;
            }
        }
        self.compact_if_wasteful();
        Ok(())
    }

    /// Writes `value` on every sample of `faces` (with their edges and vertices).
    pub fn fill_faces<S: ColorStorage>(
        &mut self,
        document: &MeshColors<S>,
        faces: &[u32],
        value: LinearRgba,
    ) -> Result<(), ColorsError> {
        for key in element_keys(document, faces)? {
            self.set(document, key, value)?;
        }
        Ok(())
    }

    /// The stored sample of vertex `v`, if written.
    pub fn vertex_sample(&self, v: u32) -> Option<Rgba16> {
        self.vertices.get(&v).copied()
    }

    /// Edge `e`'s resolution and samples, if written.
    pub fn edge_element(&self, e: u32) -> Option<(Resolution, Vec<Rgba16>)> {
        self.edges.get(&e).map(|b| (b.res, self.block_samples(*b, b.res.segments() - 1).to_vec()))
    }

    /// Face `f`'s resolution and interior samples, if written.
    pub fn face_element(&self, f: u32) -> Option<(Resolution, Vec<Rgba16>)> {
        self.faces.get(&f).map(|b| (b.res, self.block_samples(*b, interior_count(b.res.segments())).to_vec()))
    }

    /// Sets (or, with `None`, forgets) vertex `v`'s sample.
    pub(super) fn put_vertex(&mut self, v: u32, sample: Option<Rgba16>) {
        match sample {
            Some(s) => self.vertices.insert(v, s),
            None => self.vertices.remove(&v),
        };
    }

    /// Sets (or forgets) edge `e`'s element; `samples` must hold `R - 1` samples.
    pub(super) fn put_edge(&mut self, e: u32, element: Option<&(Resolution, Vec<Rgba16>)>) {
        if let Some(old) = self.edges.remove(&e) {
            self.garbage += (old.res.segments() - 1) as usize;
        }
        if let Some((res, samples)) = element {
            let start = self.append(samples);
            self.edges.insert(e, Block { start, res: *res });
        }
        self.compact_if_wasteful();
    }

    /// Sets (or forgets) face `f`'s element; `samples` must hold the interior count of `R`.
    pub(super) fn put_face(&mut self, f: u32, element: Option<&(Resolution, Vec<Rgba16>)>) {
        if let Some(old) = self.faces.remove(&f) {
            self.garbage += interior_count(old.res.segments()) as usize;
        }
        if let Some((res, samples)) = element {
            let start = self.append(samples);
            self.faces.insert(f, Block { start, res: *res });
        }
        self.compact_if_wasteful();
    }

    /// Sets (or, with `None`, forgets) vertex `v`'s sample, read from a file: `v` must be a
    /// vertex of `mesh`.
    pub fn install_vertex(&mut self, mesh: &Mesh, v: u32, sample: Option<Rgba16>) -> Result<(), String> {
        if v as usize >= mesh.vertex_count() {
            return Err(format!("layer vertex {v} is out of range"));
        }
        self.put_vertex(v, sample);
        Ok(())
    }

    /// Sets (or forgets) edge `e`'s element, read from a file: `e` must be an edge of `mesh`
    /// and the samples `R - 1`.
    pub fn install_edge(
        &mut self,
        mesh: &Mesh,
        e: u32,
        element: Option<&(Resolution, Vec<Rgba16>)>,
    ) -> Result<(), String> {
        if e as usize >= mesh.edge_count()
            || element.as_ref().is_some_and(|(r, s)| s.len() != (r.segments() - 1) as usize)
        {
            return Err(format!("layer edge {e} is out of range or has the wrong number of samples"));
        }
        self.put_edge(e, element);
        Ok(())
    }

    /// Sets (or forgets) face `f`'s element, read from a file: `f` must be a face of `mesh`
    /// and the samples its interior count.
    pub fn install_face(
        &mut self,
        mesh: &Mesh,
        f: u32,
        element: Option<&(Resolution, Vec<Rgba16>)>,
    ) -> Result<(), String> {
        if f as usize >= mesh.face_count()
            || element.as_ref().is_some_and(|(r, s)| s.len() != interior_count(r.segments()) as usize)
        {
            return Err(format!("layer face {f} is out of range or has the wrong number of samples"));
        }
        self.put_face(f, element);
        Ok(())
    }

    fn block_samples(&self, b: Block, len: u32) -> &[Rgba16] {
        &self.arena[b.start as usize..(b.start + len) as usize]
    }

    /// The value of vertex `v`.
    fn vertex(&self, v: u32) -> LinearRgba {
        self.vertices.get(&v).copied().unwrap_or(self.clear).to_linear()
    }

    /// The value on edge `edge` at `t` in [0, 1] from its lower vertex; an unwritten edge
    /// is clear at the document's resolution `document_res`.
    fn edge_at(&self, mesh: &Mesh, edge: u32, t: f64, document_res: Resolution) -> LinearRgba {
        let [lo, hi] = mesh.edges()[edge as usize];
        let block = self.edges.get(&edge);
        let r = block.map_or(document_res, |b| b.res).segments();
        let point = |k: u32| {
            if k == 0 {
                self.vertex(lo)
            } else if k == r {
                self.vertex(hi)
            } else {
                block.map_or(self.clear, |b| self.arena[(b.start + k - 1) as usize]).to_linear()
            }
        };
        let x = t * f64::from(r);
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0 <= x <= r")]
        let i = (x.floor() as u32).min(r - 1);
        let frac = x - f64::from(i);
        if frac == 0.0 { point(i) } else { point(i).lerp(point(i + 1), frac) }
    }

    /// The value of lattice point `(a, b)` of `face` at resolution `r`, the face's own samples
    /// being `own` (`None`: clear).
    fn lattice<S: ColorStorage>(
        &self,
        document: &MeshColors<S>,
        face: u32,
        r: u32,
        (a, b): (u32, u32),
        own: Option<Block>,
    ) -> LinearRgba {
        let mesh = document.mesh();
        let fu = face as usize;
        match classify(r, a, b) {
            LatticeSite::Corner(c) => self.vertex(mesh.faces()[fu][c as usize]),
            LatticeSite::Edge { edge: local, step } => {
                let edge = mesh.face_edges(fu)[local as usize];
                let canonical = if mesh.is_forward(fu, local) { step } else { r - step };
                let t = f64::from(canonical) / f64::from(r);
                self.edge_at(mesh, edge, t, document.edge_resolution(edge as usize))
            }
            LatticeSite::Interior(i) => own.map_or(self.clear, |o| self.arena[(o.start + i) as usize]).to_linear(),
        }
    }

    /// The linear filter of `face`'s samples at barycentric weights `(1 - wa - wb, wa, wb)`.
    fn face_at<S: ColorStorage>(&self, document: &MeshColors<S>, face: u32, wa: f64, wb: f64) -> LinearRgba {
        let own = self.faces.get(&face).copied();
        let r = own.map_or(document.face_resolution(face as usize), |o| o.res).segments();
        let rf = f64::from(r);
        let (x, y) = (wa * rf, wb * rf);
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0 <= x, y <= r")]
        let (i, j) = (x.floor() as u32, y.floor() as u32);
        let (fx, fy) = (x - f64::from(i), y - f64::from(j));
        let at = |p: (u32, u32)| self.lattice(document, face, r, p, own);
        if fx == 0.0 && fy == 0.0 {
            at((i, j))
        } else if fx + fy <= 1.0 {
            at((i, j)) * (1.0 - fx - fy) + at((i + 1, j)) * fx + at((i, j + 1)) * fy
        } else {
            let (gx, gy) = (1.0 - fx, 1.0 - fy);
            at((i + 1, j + 1)) * (1.0 - gx - gy) + at((i, j + 1)) * gx + at((i + 1, j)) * gy
        }
    }

    /// The arena start of `edge`'s samples at the document's resolution, made so if needed.
    fn edge_block<S: ColorStorage>(&mut self, document: &MeshColors<S>, edge: u32) -> u32 {
        let r = document.edge_resolution(edge as usize);
        let old = self.edges.get(&edge).copied();
        if let Some(b) = old
            && b.res == r
        {
            return b.start;
        }
        let rs = r.segments();
        let values: Vec<Rgba16> = (1..rs)
            .map(|k| Rgba16::from_linear(self.edge_at(document.mesh(), edge, f64::from(k) / f64::from(rs), r)))
            .collect();
        let start = self.append(&values);
        if let Some(b) = old {
            self.garbage += (b.res.segments() - 1) as usize;
        }
        self.edges.insert(edge, Block { start, res: r });
        start
    }

    /// The arena start of `face`'s interior samples at the document's resolution.
    fn face_block<S: ColorStorage>(&mut self, document: &MeshColors<S>, face: u32) -> u32 {
        let r = document.face_resolution(face as usize);
        let old = self.faces.get(&face).copied();
        if let Some(b) = old
            && b.res == r
        {
            return b.start;
        }
        let rs = r.segments();
        let rf = f64::from(rs);
        let mut values = Vec::with_capacity(interior_count(rs) as usize);
        for_each_interior(rs, |a, b, _| {
            let v = if old.is_some() {
                self.face_at(document, face, f64::from(a) / rf, f64::from(b) / rf)
            } else {
                self.clear.to_linear()
            };
            values.push(Rgba16::from_linear(v));
        });
        let start = self.append(&values);
        if let Some(b) = old {
            self.garbage += interior_count(b.res.segments()) as usize;
        }
        self.faces.insert(face, Block { start, res: r });
        start
    }

    fn append(&mut self, values: &[Rgba16]) -> u32 {
        #[expect(clippy::cast_possible_truncation, reason = "the document's sample budget is below u32::MAX")]
        let start = self.arena.len() as u32;
        self.arena.extend_from_slice(values);
        start
    }

    /// Rewrites the arena without garbage once garbage is most of it.
    fn compact_if_wasteful(&mut self) {
        if self.garbage < 4096 || self.garbage * 2 < self.arena.len() {
            return;
        }
        let mut arena = Vec::with_capacity(self.arena.len() - self.garbage);
        for (blocks, len) in
            [(&mut self.edges, (|r: u32| r - 1) as fn(u32) -> u32), (&mut self.faces, interior_count as fn(u32) -> u32)]
        {
            for b in blocks.values_mut() {
                let n = len(b.res.segments()) as usize;
                #[expect(clippy::cast_possible_truncation, reason = "smaller than the old arena")]
                let start = arena.len() as u32;
                arena.extend_from_slice(&self.arena[b.start as usize..b.start as usize + n]);
                b.start = start;
            }
        }
        self.arena = arena;
        self.garbage = 0;
    }
}

impl SparseSamples {
    /// The store as bytes, little-endian, deterministic (elements in index order): the
    /// clear value (4 × u16); the vertex count (u32) and per vertex its index (u32) and sample
    /// (4 × u16); the edge count and per edge its index, `log2 R` (u8) and its `R - 1` samples;
    /// the face count and per face its index, `log2 R` and its interior samples. Garbage is
    /// not written.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(
            16 + self.sample_count() as usize * 8 + (self.vertices.len() + self.edges.len() + self.faces.len()) * 5,
        );
        let put = |out: &mut Vec<u8>, s: Rgba16| {
            for c in s.0 {
                out.extend_from_slice(&c.to_le_bytes());
            }
        };
        put(&mut out, self.clear);
        let mut vertices: Vec<(u32, Rgba16)> = self.vertices.iter().map(|(&v, &s)| (v, s)).collect();
        vertices.sort_unstable_by_key(|x| x.0);
        #[expect(clippy::cast_possible_truncation, reason = "element counts < u32::MAX")]
        out.extend_from_slice(&(vertices.len() as u32).to_le_bytes());
        for (v, s) in vertices {
            out.extend_from_slice(&v.to_le_bytes());
            put(&mut out, s);
        }
        for (blocks, len) in
            [(&self.edges, (|r: u32| r - 1) as fn(u32) -> u32), (&self.faces, interior_count as fn(u32) -> u32)]
        {
            let mut ids: Vec<(u32, Block)> = blocks.iter().map(|(&i, &b)| (i, b)).collect();
            ids.sort_unstable_by_key(|x| x.0);
            #[expect(clippy::cast_possible_truncation, reason = "element counts < u32::MAX")]
            out.extend_from_slice(&(ids.len() as u32).to_le_bytes());
            for (i, b) in ids {
                out.extend_from_slice(&i.to_le_bytes());
                out.push(b.res.log2());
                for &s in self.block_samples(b, len(b.res.segments())) {
                    put(&mut out, s);
                }
            }
        }
        out
    }

    /// Reads [`SparseSamples::to_bytes`] back for `mesh`: every index must be in range,
    /// every resolution valid, every element once, and nothing may follow.
    pub fn from_bytes(bytes: &[u8], mesh: &Mesh) -> Result<Self, String> {
        let mut at = 0usize;
        let mut take = |n: usize| -> Result<&[u8], String> {
            let end = at.checked_add(n).filter(|&e| e <= bytes.len()).ok_or("the layer samples end early")?;
            let s = &bytes[at..end];
            at = end;
            Ok(s)
        };
        fn u32_of(b: &[u8]) -> u32 {
            u32::from_le_bytes([b[0], b[1], b[2], b[3]])
        }
        fn sample(b: &[u8]) -> Rgba16 {
            Rgba16(std::array::from_fn(|i| u16::from_le_bytes([b[2 * i], b[2 * i + 1]])))
        }
        let clear = sample(take(8)?);
        let mut store = Self {
            clear,
            vertices: HashMap::new(),
            edges: HashMap::new(),
            faces: HashMap::new(),
            arena: Vec::new(),
            garbage: 0,
        };
        let vertex_count = u32_of(take(4)?);
        for _ in 0..vertex_count {
            let v = u32_of(take(4)?);
            if v as usize >= mesh.vertex_count() {
                return Err(format!("layer vertex {v} is out of range"));
            }
            if store.vertices.insert(v, sample(take(8)?)).is_some() {
                return Err(format!("layer vertex {v} is stored twice"));
            }
        }
        for (is_edge, limit) in [(true, mesh.edge_count()), (false, mesh.face_count())] {
            let count = u32_of(take(4)?);
            for _ in 0..count {
                let i = u32_of(take(4)?);
                let what = if is_edge { "edge" } else { "face" };
                if i as usize >= limit {
                    return Err(format!("layer {what} {i} is out of range"));
                }
                let res = Resolution::from_log2(take(1)?[0]).map_err(|e| e.to_string())?;
                let n = if is_edge { res.segments() - 1 } else { interior_count(res.segments()) } as usize;
                let raw = take(n.checked_mul(8).ok_or("a layer element is too large")?)?;
                let values: Vec<Rgba16> = raw.chunks_exact(8).map(sample).collect();
                let start = store.append(&values);
                let map = if is_edge { &mut store.edges } else { &mut store.faces };
                if map.insert(i, Block { start, res }).is_some() {
                    return Err(format!("layer {what} {i} is stored twice"));
                }
            }
        }
        if at != bytes.len() {
            return Err(format!("{} bytes follow the layer samples", bytes.len() - at));
        }
        Ok(store)
    }
}

/// Every stored sample key of `faces` in `document` (their vertices, edges and interiors),
/// each once.
pub fn element_keys<S: ColorStorage>(document: &MeshColors<S>, faces: &[u32]) -> Result<Vec<SampleKey>, ColorsError> {
    let mesh = document.mesh();
    let (mut vs, mut es) = (Vec::with_capacity(faces.len() * 3), Vec::with_capacity(faces.len() * 3));
    let mut keys = Vec::new();
    for &f in faces {
        document.check_face(f as usize)?;
        vs.extend(mesh.faces()[f as usize]);
        es.extend(mesh.face_edges(f as usize));
        keys.extend(
            (0..interior_count(document.face_resolution(f as usize).segments()))
                .map(|index| SampleKey::Face { face: f, index }),
        );
    }
    vs.sort_unstable();
    vs.dedup();
    es.sort_unstable();
    es.dedup();
    keys.extend(vs.into_iter().map(SampleKey::Vertex));
    for edge in es {
        keys.extend(
            (1..document.edge_resolution(edge as usize).segments()).map(|index| SampleKey::Edge { edge, index }),
        );
    }
    keys.sort_unstable();
    keys.dedup();
    Ok(keys)
}

/// The lattice point `(a, b)` of interior sample `index` at resolution `r`.
fn interior_point(r: u32, index: u32) -> (u32, u32) {
    let mut first = 0;
    for b in 1..r.saturating_sub(1) {
        let row = r - 1 - b;
        if index < first + row {
            return (index - first + 1, b);
        }
        first += row;
    }
    (1, 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::interior_index;

    #[test]
    fn interior_points_invert_the_numbering() {
        for r in [3, 4, 8, 16, 64] {
            for_each_interior(r, |a, b, index| {
                assert_eq!(interior_point(r, index), (a, b));
                assert_eq!(interior_index(r, a, b), index);
            });
        }
    }
}
