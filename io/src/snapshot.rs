//! Recovery snapshots as a journal: a sequence of small records that together restore a
//! document bit for bit, so that a snapshot after a stroke writes only what the stroke
//! changed, and no single record takes long to write.
//!
//! ## Records
//!
//! Every record is a 24-byte header — the magic `MCSNAP\x01\0`, a kind byte, a flags byte
//! (bit 0: the records up to this one restore the document at one moment), two zero bytes,
//! the payload length (u32 LE) and the FNV-1a 64 of the payload (u64 LE) — then the payload
//! (little-endian throughout):
//!
//! | kind | payload |
//! |---|---|
//! | 1 header | vertex count u32, face count u32, has normals u8, name length u32, name (UTF-8) |
//! | 2 positions | first vertex u32, count u32, `count × 3` f64 |
//! | 3 normals | first vertex u32, count u32, `count × 3` f64 |
//! | 4 faces | first face u32, count u32, `count × 3` u32 vertex indices |
//! | 5 vertex samples | first vertex u32, count u32, `count × 4` u16 ([`Rgba16`] channels) |
//! | 6 elements | settings (base color 4 × f64, adaptive cap log2 u8 or 255), face count u32, per face: index u32, log2 R u8, its interior samples; edge count u32, per edge: index u32, log2 R u8, its samples; vertex count u32, per vertex: index u32, sample; then, with layers, the byte 1, the stack's shape (JSON length u32 and text: every layer's settings, its stores by their clear values, `project_layers::shape_json`) and per store (layer id u32, tag u8: channel or 5 for the mask) the same faces, edges and vertices, each with a presence byte and, when present, its log2 R and samples |
//!
//! A *base* is a header, the positions, normals and faces of the mesh, every vertex's sample
//! and elements records over every face (each record bounded in size). Later records are
//! elements of the faces changed since the record before, with their edges and vertices.
//! Records are applied in order up to the last one flagged as a consistent point (the end of
//! the base, or the last record of the faces that were dirty together): a record torn by a
//! crash, or a group of records cut short, is left out. The restored samples are
//! bit-identical to the document's at that point.

use std::sync::Arc;

use meshcolors::layers::{LayerId, LayerStack};
use meshcolors::{DVec3, LinearRgba, Mesh, MeshColors, Resolution, Rgba16};

use crate::error::IoError;
use crate::project::{Project, ProjectRef, fnv1a64};

/// The magic every record starts with.
pub const MAGIC: &[u8; 8] = b"MCSNAP\x01\0";
const HEADER: usize = 24;
const FORMAT: &str = "recovery snapshot";

const KIND_HEADER: u8 = 1;
const KIND_POSITIONS: u8 = 2;
const KIND_NORMALS: u8 = 3;
const KIND_FACES: u8 = 4;
const KIND_VERTEX_SAMPLES: u8 = 5;
const KIND_ELEMENTS: u8 = 6;

fn malformed(detail: impl Into<String>) -> IoError {
    IoError::Malformed { format: FORMAT, detail: detail.into() }
}

/// Whether `bytes` start like a snapshot journal.
pub fn is_journal(bytes: &[u8]) -> bool {
    bytes.starts_with(MAGIC)
}

fn record(kind: u8, payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(HEADER + payload.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&[kind, 0, 0, 0]);
    out.extend_from_slice(&u32::try_from(payload.len()).unwrap_or(u32::MAX).to_le_bytes());
    out.extend_from_slice(&fnv1a64(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

/// Flags record `bytes` as a consistent point.
fn mark_consistent(bytes: &mut [u8]) {
    bytes[9] |= 1;
}

fn put_u32(out: &mut Vec<u8>, x: usize) {
    out.extend_from_slice(&u32::try_from(x).unwrap_or(u32::MAX).to_le_bytes());
}

fn put_samples(out: &mut Vec<u8>, samples: &[Rgba16]) {
    for s in samples {
        for c in s.0 {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
}

fn put_vectors(out: &mut Vec<u8>, v: &[DVec3]) {
    for p in v {
        for x in [p.x, p.y, p.z] {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
}

/// One record to keep, with where it belongs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SnapshotRecord {
    /// Which base the record belongs to (a new base starts a new generation; older ones may
    /// be dropped once a newer one is complete).
    pub generation: u32,
    /// Its place within the generation, from 0.
    pub index: u32,
    /// True when the generation's records up to this one restore the document (a consistent
    /// point: its base is complete and every change noted before it is in).
    pub complete: bool,
    /// The record's bytes.
    pub bytes: Vec<u8>,
}

/// The faces changed since the last record, each once.
#[derive(Debug, Clone, Default)]
struct FaceSet {
    member: Vec<bool>,
    list: Vec<u32>,
}

impl FaceSet {
    fn insert(&mut self, face: u32) {
        let f = face as usize;
        if f >= self.member.len() {
            self.member.resize(f + 1, false);
        }
        if !self.member[f] {
            self.member[f] = true;
            self.list.push(face);
        }
    }

    /// Takes out up to `n` faces.
    fn take(&mut self, n: usize) -> Vec<u32> {
        let at = self.list.len().saturating_sub(n);
        let out = self.list.split_off(at);
        for &f in &out {
            self.member[f as usize] = false;
        }
        out
    }

    fn clear(&mut self) {
        for &f in &self.list {
            self.member[f as usize] = false;
        }
        self.list.clear();
    }

    fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
}

/// What part of a base is written next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BaseStep {
    Header,
    Positions(usize),
    Normals(usize),
    Faces(usize),
    VertexSamples(usize),
    Elements(usize),
}

/// Writes a document's journal record by record: a base when there is none (or when what
/// was appended outgrew it), then the faces changed since the last record. Each record holds
/// about [`JournalWriter::record_bytes`] bytes at most, so that writing one takes little time.
#[derive(Debug, Clone)]
pub struct JournalWriter {
    generation: u32,
    index: u32,
    base: Option<BaseStep>,
    base_bytes: u64,
    appended_bytes: u64,
    dirty: FaceSet,
    /// The size a record aims at (payload bytes).
    pub record_bytes: usize,
}

impl Default for JournalWriter {
    fn default() -> Self {
        Self {
            generation: 0,
            index: 0,
            base: Some(BaseStep::Header),
            base_bytes: 0,
            appended_bytes: 0,
            dirty: FaceSet::default(),
            record_bytes: 1 << 20,
        }
    }
}

impl JournalWriter {
    /// A writer that starts with a base of the document it is given.
    pub fn new() -> Self {
        Self::default()
    }

    /// Notes that the samples or resolutions of `faces` changed (an edit's faces).
    pub fn mark_dirty(&mut self, faces: &[u32]) {
        for &f in faces {
            self.dirty.insert(f);
        }
    }

    /// Starts a new base with the next record (a new document, or to compact the journal).
    pub fn restart(&mut self) {
        self.base = Some(BaseStep::Header);
    }

    /// True when a record is waiting to be written.
    pub fn pending(&self) -> bool {
        self.base.is_some() || !self.dirty.is_empty()
    }

    /// The next record of `project`'s journal, or `None` when everything is written.
    pub fn next_record(&mut self, project: ProjectRef<'_>) -> Result<Option<SnapshotRecord>, IoError> {
        if self.base.is_none() && self.appended_bytes > 2 * self.base_bytes + (1 << 20) {
            self.restart();
        }
        let (bytes, complete) = if let Some(step) = self.base {
            if step == BaseStep::Header {
                self.generation += 1;
                self.index = 0;
                self.base_bytes = 0;
                self.appended_bytes = 0;
                self.dirty.clear();
            }
            let (mut bytes, next) = self.base_record(project, step);
            self.base = next;
            self.base_bytes += bytes.len() as u64;
            // The base is a consistent point once every face is in and nothing changed since.
            let consistent = next.is_none() && self.dirty.is_empty();
            if consistent {
                mark_consistent(&mut bytes);
            }
            (bytes, consistent)
        } else if !self.dirty.is_empty() {
            let colors = project.colors;
            let weight = layer_weight(project);
            let mut faces = Vec::new();
            let mut budget = 0usize;
            while budget < self.record_bytes && !self.dirty.is_empty() {
                let f = self.dirty.take(1)[0];
                if (f as usize) < colors.mesh().face_count() {
                    budget += weight * (64 + 8 * colors.face_samples(f as usize).len());
                    faces.push(f);
                }
            }
            let mut bytes = elements_record(project, &faces);
            self.appended_bytes += bytes.len() as u64;
            let consistent = self.dirty.is_empty();
            if consistent {
                mark_consistent(&mut bytes);
            }
            (bytes, consistent)
        } else {
            return Ok(None);
        };
        let out = SnapshotRecord { generation: self.generation, index: self.index, complete, bytes };
        self.index += 1;
        Ok(Some(out))
    }

    /// Every record waiting, one after the other (a whole journal when nothing was written yet).
    pub fn drain(&mut self, project: ProjectRef<'_>) -> Result<Vec<SnapshotRecord>, IoError> {
        let mut out = Vec::new();
        while let Some(r) = self.next_record(project)? {
            out.push(r);
        }
        Ok(out)
    }

    /// The record of base step `step` and the step after it (`None`: the base is complete).
    fn base_record(&self, project: ProjectRef<'_>, step: BaseStep) -> (Vec<u8>, Option<BaseStep>) {
        let colors = project.colors;
        let mesh = colors.mesh();
        let (v, f) = (mesh.vertex_count(), mesh.face_count());
        let chunk = |unit: usize| (self.record_bytes / unit).max(1);
        let range = |start: usize, unit: usize, total: usize| (start, (start + chunk(unit)).min(total));
        let mut p = Vec::new();
        match step {
            BaseStep::Header => {
                put_u32(&mut p, v);
                put_u32(&mut p, f);
                p.push(u8::from(mesh.normals().is_some()));
                put_u32(&mut p, project.name.len());
                p.extend_from_slice(project.name.as_bytes());
                (record(KIND_HEADER, &p), Some(BaseStep::Positions(0)))
            }
            BaseStep::Positions(start) => {
                let (a, b) = range(start, 24, v);
                put_u32(&mut p, a);
                put_u32(&mut p, b - a);
                put_vectors(&mut p, &mesh.positions()[a..b]);
                let next = if b < v {
                    BaseStep::Positions(b)
                } else if mesh.normals().is_some() {
                    BaseStep::Normals(0)
                } else {
                    BaseStep::Faces(0)
                };
                (record(KIND_POSITIONS, &p), Some(next))
            }
            BaseStep::Normals(start) => {
                let (a, b) = range(start, 24, v);
                put_u32(&mut p, a);
                put_u32(&mut p, b - a);
                put_vectors(&mut p, &mesh.normals().unwrap_or(&[])[a..b]);
                (record(KIND_NORMALS, &p), Some(if b < v { BaseStep::Normals(b) } else { BaseStep::Faces(0) }))
            }
            BaseStep::Faces(start) => {
                let (a, b) = range(start, 12, f);
                put_u32(&mut p, a);
                put_u32(&mut p, b - a);
                for face in &mesh.faces()[a..b] {
                    for &i in face {
                        p.extend_from_slice(&i.to_le_bytes());
                    }
                }
                (record(KIND_FACES, &p), Some(if b < f { BaseStep::Faces(b) } else { BaseStep::VertexSamples(0) }))
            }
            BaseStep::VertexSamples(start) => {
                let (a, b) = range(start, 8, v);
                put_u32(&mut p, a);
                put_u32(&mut p, b - a);
                put_samples(&mut p, &colors.vertex_samples()[a..b]);
                let next = if b < v { BaseStep::VertexSamples(b) } else { BaseStep::Elements(0) };
                (record(KIND_VERTEX_SAMPLES, &p), Some(next))
            }
            BaseStep::Elements(start) => {
                let mut end = start;
                let mut budget = 0usize;
                let weight = layer_weight(project);
                while end < f && budget < self.record_bytes {
                    budget += weight * (64 + 8 * colors.face_samples(end).len());
                    end += 1;
                }
                #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
                let faces: Vec<u32> = (start as u32..end as u32).collect();
                let bytes = elements_record(project, &faces);
                (bytes, (end < f).then_some(BaseStep::Elements(end)))
            }
        }
    }
}

/// How many stores an elements record writes per face: the mesh colors and, with layers,
/// every layer's store (a record's faces are chosen by this weight times their size).
fn layer_weight(project: ProjectRef<'_>) -> usize {
    1 + project.layers.map_or(0, |(stack, _)| crate::project_layers::stores(stack).len())
}

/// An elements record of `faces` with their edges and vertices, and the settings.
fn elements_record(project: ProjectRef<'_>, faces: &[u32]) -> Vec<u8> {
    let colors = project.colors;
    let mesh = colors.mesh();
    let mut p = Vec::new();
    for c in project.base_color.0 {
        p.extend_from_slice(&c.to_le_bytes());
    }
    p.push(project.adaptive_cap.map_or(255, Resolution::log2));
    put_u32(&mut p, faces.len());
    for &f in faces {
        let f = f as usize;
        put_u32(&mut p, f);
        p.push(colors.face_resolution(f).log2());
        put_samples(&mut p, colors.face_samples(f));
    }
    let mut edges: Vec<u32> = faces.iter().flat_map(|&f| mesh.face_edges(f as usize)).collect();
    edges.sort_unstable();
    edges.dedup();
    put_u32(&mut p, edges.len());
    for &e in &edges {
        let e = e as usize;
        put_u32(&mut p, e);
        p.push(colors.edge_resolution(e).log2());
        put_samples(&mut p, colors.edge_samples(e));
    }
    let mut vertices: Vec<u32> = faces.iter().flat_map(|&f| mesh.faces()[f as usize]).collect();
    vertices.sort_unstable();
    vertices.dedup();
    put_u32(&mut p, vertices.len());
    for &v in &vertices {
        put_u32(&mut p, v as usize);
        put_samples(&mut p, &colors.vertex_samples()[v as usize..=v as usize]);
    }
    if let Some((stack, active)) = project.layers {
        put_layers(&mut p, stack, active, faces, &edges, &vertices);
    }
    record(KIND_ELEMENTS, &p)
}

/// The layers' section of an elements record: a 1, the stack's shape (JSON, length-prefixed)
/// and, per store, its elements on `faces`, `edges` and `vertices`, each present or not.
fn put_layers(p: &mut Vec<u8>, stack: &LayerStack, active: LayerId, faces: &[u32], edges: &[u32], vertices: &[u32]) {
    p.push(1);
    let shape = crate::project_layers::shape_json(stack, active).to_string();
    put_u32(p, shape.len());
    p.extend_from_slice(shape.as_bytes());
    let stores = crate::project_layers::stores(stack);
    put_u32(p, stores.len());
    let put_element = |p: &mut Vec<u8>, element: Option<(Resolution, Vec<Rgba16>)>| match element {
        None => p.push(0),
        Some((r, samples)) => {
            p.push(1);
            p.push(r.log2());
            put_samples(p, &samples);
        }
    };
    for (id, tag, store) in stores {
        put_u32(p, id.0 as usize);
        p.push(tag);
        put_u32(p, faces.len());
        for &f in faces {
            put_u32(p, f as usize);
            put_element(p, store.face_element(f));
        }
        put_u32(p, edges.len());
        for &e in edges {
            put_u32(p, e as usize);
            put_element(p, store.edge_element(e));
        }
        put_u32(p, vertices.len());
        for &v in vertices {
            put_u32(p, v as usize);
            match store.vertex_sample(v) {
                None => p.push(0),
                Some(s) => {
                    p.push(1);
                    put_samples(p, &[s]);
                }
            }
        }
    }
}

/// Reads an elements record's layers' section into `layers`.
fn read_layers_section(
    p: &mut Payload<'_>,
    mesh: &Mesh,
    layers: &mut Option<(LayerStack, LayerId)>,
) -> Result<(), IoError> {
    if p.u8()? != 1 {
        return Err(malformed("an elements record with an unknown section"));
    }
    let len = p.u32()?;
    let shape: serde_json::Value =
        serde_json::from_slice(p.take(len)?).map_err(|e| malformed(format!("the layers' shape: {e}")))?;
    let (mut stack, active) = crate::project_layers::apply_shape(&shape, layers.as_mut().map(|(s, _)| s))?;
    let bad = |e: String| malformed(e);
    for _ in 0..p.u32()? {
        let id = LayerId(u32::try_from(p.u32()?).map_err(|_| malformed("a layer id"))?);
        let tag = p.u8()?;
        let store = crate::project_layers::store_mut(&mut stack, id, tag)
            .ok_or_else(|| malformed(format!("elements of store {tag} of layer {}, which the shape lacks", id.0)))?;
        let element = |p: &mut Payload<'_>, edge: bool| -> Result<Option<(Resolution, Vec<Rgba16>)>, IoError> {
            if p.u8()? == 0 {
                return Ok(None);
            }
            let r = Resolution::from_log2(p.u8()?)?;
            let n = if edge {
                (r.segments() - 1) as usize
            } else {
                meshcolors::lattice::interior_count(r.segments()) as usize
            };
            Ok(Some((r, p.samples(n)?)))
        };
        for _ in 0..p.u32()? {
            let f = u32::try_from(p.u32()?).map_err(|_| malformed("a face index"))?;
            let e = element(p, false)?;
            store.install_face(mesh, f, e.as_ref()).map_err(bad)?;
        }
        for _ in 0..p.u32()? {
            let index = u32::try_from(p.u32()?).map_err(|_| malformed("an edge index"))?;
            let e = element(p, true)?;
            store.install_edge(mesh, index, e.as_ref()).map_err(bad)?;
        }
        for _ in 0..p.u32()? {
            let v = u32::try_from(p.u32()?).map_err(|_| malformed("a vertex index"))?;
            let s = if p.u8()? == 0 { None } else { Some(p.samples(1)?[0]) };
            store.install_vertex(mesh, v, s).map_err(bad)?;
        }
    }
    *layers = Some((stack, active));
    Ok(())
}

/// A reader over one record's payload.
struct Payload<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Payload<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], IoError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| malformed("a record ends early"))?;
        let out = &self.bytes[self.at..end];
        self.at = end;
        Ok(out)
    }

    fn u8(&mut self) -> Result<u8, IoError> {
        Ok(self.take(1)?[0])
    }

    fn u32(&mut self) -> Result<usize, IoError> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    }

    fn f64(&mut self) -> Result<f64, IoError> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().map_err(|_| malformed("a short number"))?))
    }

    fn vectors(&mut self, n: usize) -> Result<Vec<DVec3>, IoError> {
        (0..n).map(|_| Ok(DVec3::new(self.f64()?, self.f64()?, self.f64()?))).collect()
    }

    fn samples(&mut self, n: usize) -> Result<Vec<Rgba16>, IoError> {
        let bytes = self.take(n.checked_mul(8).ok_or_else(|| malformed("too many samples"))?)?;
        Ok(bytes
            .chunks_exact(8)
            .map(|c| Rgba16(std::array::from_fn(|i| u16::from_le_bytes([c[2 * i], c[2 * i + 1]]))))
            .collect())
    }

    /// `first, count` of a range within `total` items.
    fn range(&mut self, total: usize) -> Result<(usize, usize), IoError> {
        let (first, count) = (self.u32()?, self.u32()?);
        if first.checked_add(count).is_none_or(|end| end > total) {
            return Err(malformed(format!("items {first}..+{count} of {total}")));
        }
        Ok((first, count))
    }
}

/// The records of a journal up to its last consistent point: `(kind, payload)`, each checked
/// against its checksum. A last record cut short or damaged (a crash while it was appended)
/// is left out, and so are records after the last consistent point; damage anywhere else is
/// an error.
fn records(bytes: &[u8]) -> Result<Vec<(u8, &[u8])>, IoError> {
    let mut out = Vec::new();
    let mut at = 0;
    while at < bytes.len() {
        let Some(head) = bytes.get(at..at + HEADER) else { break };
        if &head[..8] != MAGIC {
            return Err(malformed(format!("no record at byte {at}")));
        }
        let len = u32::from_le_bytes([head[12], head[13], head[14], head[15]]) as usize;
        let hash = u64::from_le_bytes(head[16..24].try_into().map_err(|_| malformed("a short header"))?);
        let end = at + HEADER + len;
        let Some(payload) = bytes.get(at + HEADER..end) else { break };
        if fnv1a64(payload) != hash {
            if end == bytes.len() {
                break;
            }
            return Err(malformed(format!("the record at byte {at} is damaged (checksum)")));
        }
        out.push((head[8], payload, head[9] & 1 != 0));
        at = end;
    }
    let consistent = out.iter().rposition(|r| r.2).map_or(0, |i| i + 1);
    if consistent == 0 && !out.is_empty() {
        return Err(malformed("the journal's base is incomplete"));
    }
    Ok(out.into_iter().take(consistent).map(|(kind, payload, _)| (kind, payload)).collect())
}

/// `bytes` with every record's checksum computed again where its header and length allow
/// (for fuzzing the payloads' parser past the checksums).
pub(crate) fn reseal(bytes: &[u8]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    let mut at = 0;
    while at + HEADER <= out.len() {
        let len = u32::from_le_bytes([out[at + 12], out[at + 13], out[at + 14], out[at + 15]]) as usize;
        let Some(end) = (at + HEADER).checked_add(len).filter(|&e| e <= out.len()) else { break };
        let hash = fnv1a64(&out[at + HEADER..end]);
        out[at + 16..at + 24].copy_from_slice(&hash.to_le_bytes());
        at = end;
    }
    out
}

/// Restores the document a journal records (its records concatenated, in order).
pub fn read_journal(bytes: &[u8]) -> Result<Project, IoError> {
    let records = records(bytes)?;
    let mut it = records.into_iter().peekable();
    let (kind, header) = it.next().ok_or_else(|| malformed("an empty journal"))?;
    if kind != KIND_HEADER {
        return Err(malformed("the journal does not start with its header"));
    }
    let mut h = Payload { bytes: header, at: 0 };
    let (v, f) = (h.u32()?, h.u32()?);
    let has_normals = h.u8()? != 0;
    let name_len = h.u32()?;
    let name = String::from_utf8(h.take(name_len)?.to_vec()).map_err(|_| malformed("a name that is not UTF-8"))?;
    // Every vertex takes 24 bytes of positions and every face 12 of indices in the journal:
    // counts beyond that are damage, not a reason to allocate.
    if v.saturating_mul(24) > bytes.len() || f.saturating_mul(12) > bytes.len() {
        return Err(malformed(format!("{v} vertices and {f} faces in {} bytes", bytes.len())));
    }
    let mut positions = vec![DVec3::ZERO; v];
    let mut normals = has_normals.then(|| vec![DVec3::ZERO; v]);
    let mut faces = vec![[0u32; 3]; f];
    let (mut seen_positions, mut seen_faces) = (0usize, 0usize);
    // The mesh first (positions, normals, faces), then the samples.
    while let Some(&(kind, payload)) = it.peek() {
        let mut p = Payload { bytes: payload, at: 0 };
        match kind {
            KIND_POSITIONS | KIND_NORMALS => {
                let (first, count) = p.range(v)?;
                let values = p.vectors(count)?;
                let target = if kind == KIND_POSITIONS {
                    seen_positions += count;
                    &mut positions
                } else {
                    normals.as_mut().ok_or_else(|| malformed("normals in a journal without them"))?
                };
                target[first..first + count].copy_from_slice(&values);
            }
            KIND_FACES => {
                let (first, count) = p.range(f)?;
                for face in &mut faces[first..first + count] {
                    *face = [p.u32()?, p.u32()?, p.u32()?].map(|i| u32::try_from(i).unwrap_or(u32::MAX));
                }
                seen_faces += count;
            }
            _ => break,
        }
        it.next();
    }
    if seen_positions < v || seen_faces < f {
        return Err(malformed("the journal's mesh is incomplete"));
    }
    let mesh = Arc::new(Mesh::with_normals(positions, normals, faces)?);
    let mut colors = MeshColors::<Rgba16>::new(mesh.clone(), Resolution::ONE, LinearRgba::ZERO)?;
    let mut settings = (LinearRgba::new(1.0, 1.0, 1.0, 1.0), None);
    let mut face_seen = vec![false; f];
    let mut layers = None;
    for (kind, payload) in it {
        let mut p = Payload { bytes: payload, at: 0 };
        match kind {
            KIND_VERTEX_SAMPLES => {
                let (first, count) = p.range(v)?;
                let samples = p.samples(count)?;
                colors.vertex_samples_mut()[first..first + count].copy_from_slice(&samples);
            }
            KIND_ELEMENTS => {
                let base = LinearRgba([p.f64()?, p.f64()?, p.f64()?, p.f64()?]);
                let cap = p.u8()?;
                settings = (
                    if base.is_finite() { base } else { settings.0 },
                    if cap == 255 { None } else { Some(Resolution::from_log2(cap)?) },
                );
                let mut face_blocks = Vec::new();
                for _ in 0..p.u32()? {
                    let (face, r) = (p.u32()?, Resolution::from_log2(p.u8()?)?);
                    let n = meshcolors::lattice::interior_count(r.segments()) as usize;
                    face_blocks.push((face, r, p.samples(n)?));
                    *face_seen.get_mut(face).ok_or_else(|| malformed(format!("face {face} of {f}")))? = true;
                }
                let mut edge_blocks = Vec::new();
                for _ in 0..p.u32()? {
                    let (edge, r) = (p.u32()?, Resolution::from_log2(p.u8()?)?);
                    edge_blocks.push((edge, r, p.samples((r.segments() - 1) as usize)?));
                }
                let mut vertex_samples = Vec::new();
                for _ in 0..p.u32()? {
                    let vertex = p.u32()?;
                    vertex_samples.push((vertex, p.samples(1)?[0]));
                }
                colors.replace_elements(face_blocks, edge_blocks, &vertex_samples)?;
                if p.at < p.bytes.len() {
                    read_layers_section(&mut p, &mesh, &mut layers)?;
                }
            }
            other => return Err(malformed(format!("a record of kind {other} after the mesh"))),
        }
    }
    if let Some(face) = face_seen.iter().position(|&s| !s) {
        return Err(malformed(format!("the journal never recorded face {face}: its base is incomplete")));
    }
    colors.check_structure()?;
    Ok(Project { colors, name, base_color: settings.0, adaptive_cap: settings.1, layers })
}
