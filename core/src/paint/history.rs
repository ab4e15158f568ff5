//! Undo and redo: per stroke, the before-images of exactly the vertices, edges and faces it
//! touched (with their resolutions), under a memory cap that drops the oldest entries.

use std::collections::{HashMap, VecDeque};

use crate::color::Rgba16;
use crate::error::ColorsError;
use crate::layers::{LayerStack, LayerUndo};
use crate::mesh_colors::{MeshColors, SampleKey};
use crate::resolution::Resolution;

/// Default memory cap of the history: 256 MiB.
pub const DEFAULT_HISTORY_BYTES: u64 = 256 << 20;

/// Before-images of mesh color elements, and of the layers when the canvas has them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    vertices: HashMap<u32, Rgba16>,
    edges: HashMap<u32, (Resolution, Vec<Rgba16>)>,
    faces: HashMap<u32, (Resolution, Vec<Rgba16>)>,
    /// What the step changed in the layer stack.
    pub layers: LayerUndo,
}

impl Snapshot {
    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty() && self.edges.is_empty() && self.faces.is_empty() && self.layers.is_empty()
    }

    /// Records the element that owns `key` unless it is recorded already.
    pub fn record_key(&mut self, colors: &MeshColors<Rgba16>, key: SampleKey) {
        match key {
            SampleKey::Vertex(v) => {
                self.vertices.entry(v).or_insert_with(|| colors.vertex_samples()[v as usize]);
            }
            SampleKey::Edge { edge, .. } => self.record_edge(colors, edge),
            SampleKey::Face { face, .. } => self.record_face(colors, face),
        }
    }

    /// Records edge `edge` (resolution and samples) unless it is recorded already.
    pub fn record_edge(&mut self, colors: &MeshColors<Rgba16>, edge: u32) {
        self.edges
            .entry(edge)
            .or_insert_with(|| (colors.edge_resolution(edge as usize), colors.edge_samples(edge as usize).to_vec()));
    }

    /// Records face `face` (resolution and interior samples) unless it is recorded already.
    pub fn record_face(&mut self, colors: &MeshColors<Rgba16>, face: u32) {
        self.faces
            .entry(face)
            .or_insert_with(|| (colors.face_resolution(face as usize), colors.face_samples(face as usize).to_vec()));
    }

    /// Records a face with its three edges and vertices (before a resolution change).
    pub fn record_face_with_boundary(&mut self, colors: &MeshColors<Rgba16>, face: u32) {
        self.record_face(colors, face);
        let mesh = colors.mesh().clone();
        for e in mesh.face_edges(face as usize) {
            self.record_edge(colors, e);
        }
        for v in mesh.faces()[face as usize] {
            self.record_key(colors, SampleKey::Vertex(v));
        }
    }

    /// Approximate bytes held.
    pub fn bytes(&self) -> u64 {
        let samples: usize = self.edges.values().map(|e| e.1.len()).sum::<usize>()
            + self.faces.values().map(|f| f.1.len()).sum::<usize>();
        (samples * 8 + self.vertices.len() * 16 + (self.edges.len() + self.faces.len()) * 48) as u64
            + self.layers.bytes()
    }

    /// The current state of the same elements (and of the same parts of `stack`).
    pub fn capture_same(&self, colors: &MeshColors<Rgba16>, stack: Option<&LayerStack>) -> Self {
        let mut out = Self::default();
        if let Some(stack) = stack {
            out.layers = self.layers.capture_same(stack);
        }
        for &v in self.vertices.keys() {
            out.vertices.insert(v, colors.vertex_samples()[v as usize]);
        }
        for &e in self.edges.keys() {
            out.record_edge(colors, e);
        }
        for &f in self.faces.keys() {
            out.record_face(colors, f);
        }
        out
    }

    /// Writes the recorded state back (the layers' part into `stack`). Returns whether any
    /// resolution changed, and the faces that see a restored element or whose composite the
    /// layers' part changed.
    pub fn restore_with(
        &self,
        colors: &mut MeshColors<Rgba16>,
        stack: Option<&mut LayerStack>,
    ) -> Result<(bool, Vec<u32>), ColorsError> {
        let (changed, mut faces) = self.restore(colors)?;
        if let Some(stack) = stack {
            self.layers.restore(stack);
            faces.extend(&self.layers.faces);
            let mesh = colors.mesh();
            for snap in self.layers.stores.values().chain(self.layers.masks.values()) {
                let (vs, es, fs) = snap.elements();
                faces.extend(crate::mip::faces_seeing(mesh, &vs, &es, &fs));
            }
            faces.sort_unstable();
            faces.dedup();
        }
        Ok((changed, faces))
    }

    /// Writes the recorded mesh color elements back. Returns whether any resolution changed,
    /// and the faces that see a restored element.
    pub fn restore(&self, colors: &mut MeshColors<Rgba16>) -> Result<(bool, Vec<u32>), ColorsError> {
        let mesh = colors.mesh().clone();
        let resolutions_changed = self.faces.iter().any(|(&f, (r, _))| colors.face_resolution(f as usize) != *r)
            || self.edges.iter().any(|(&e, (r, _))| colors.edge_resolution(e as usize) != *r);
        let faces: Vec<(usize, Resolution, Vec<Rgba16>)> =
            self.faces.iter().map(|(&f, (r, s))| (f as usize, *r, s.clone())).collect();
        let edges: Vec<(usize, Resolution, Vec<Rgba16>)> =
            self.edges.iter().map(|(&e, (r, s))| (e as usize, *r, s.clone())).collect();
        colors.install(faces, edges)?;
        for (&v, &s) in &self.vertices {
            colors.vertex_samples_mut()[v as usize] = s;
        }
        let vs: Vec<u32> = self.vertices.keys().copied().collect();
        let es: Vec<u32> = self.edges.keys().copied().collect();
        let fs: Vec<u32> = self.faces.keys().copied().collect();
        Ok((resolutions_changed, crate::mip::faces_seeing(&mesh, &vs, &es, &fs)))
    }
}

/// One undoable step.
#[derive(Debug, Clone)]
struct Entry {
    label: &'static str,
    before: Snapshot,
    /// `before.bytes()`, kept so that the cap costs nothing per step.
    bytes: u64,
}

impl Entry {
    fn new(label: &'static str, before: Snapshot) -> Self {
        let bytes = before.bytes();
        Self { label, before, bytes }
    }
}

/// The undo and redo stacks.
#[derive(Debug, Clone)]
pub struct History {
    undo: VecDeque<Entry>,
    redo: Vec<Entry>,
    cap_bytes: u64,
    dropped: usize,
    /// Bytes of every entry in `undo` and `redo`.
    bytes: u64,
}

impl Default for History {
    fn default() -> Self {
        Self::new(DEFAULT_HISTORY_BYTES)
    }
}

impl History {
    /// An empty history holding at most `cap_bytes`.
    pub fn new(cap_bytes: u64) -> Self {
        Self { undo: VecDeque::new(), redo: Vec::new(), cap_bytes, dropped: 0, bytes: 0 }
    }

    /// Bytes held by undo and redo entries.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// The memory cap.
    pub fn cap_bytes(&self) -> u64 {
        self.cap_bytes
    }

    /// Entries dropped so far to stay under the cap.
    pub fn dropped(&self) -> usize {
        self.dropped
    }

    /// Number of steps that can be undone.
    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    /// Number of steps that can be redone.
    pub fn redo_len(&self) -> usize {
        self.redo.len()
    }

    /// The label of the step an undo would revert.
    pub fn undo_label(&self) -> Option<&'static str> {
        self.undo.back().map(|e| e.label)
    }

    /// The labels of the steps that can be undone, oldest first (the last is undone next).
    pub fn undo_labels(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.undo.iter().map(|e| e.label)
    }

    /// The labels of the steps that can be redone, the one redone next first.
    pub fn redo_labels(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.redo.iter().rev().map(|e| e.label)
    }

    /// Forgets every step (the canvas's document changed shape: layers were turned on).
    pub fn clear(&mut self) {
        self.undo.clear();
        self.redo.clear();
        self.bytes = 0;
    }

    /// Records a finished step; clears the redo stack; drops the oldest steps over the cap.
    pub fn push(&mut self, label: &'static str, before: Snapshot) {
        if before.is_empty() {
            return;
        }
        self.bytes -= self.redo.drain(..).map(|e| e.bytes).sum::<u64>();
        let entry = Entry::new(label, before);
        self.bytes += entry.bytes;
        self.undo.push_back(entry);
        while self.bytes > self.cap_bytes && self.undo.len() > 1 {
            if let Some(e) = self.undo.pop_front() {
                self.bytes -= e.bytes;
            }
            self.dropped += 1;
        }
    }

    /// Reverts the last step on `colors` (and `stack`); returns (resolutions changed, faces
    /// changed).
    pub fn undo(
        &mut self,
        colors: &mut MeshColors<Rgba16>,
        stack: Option<&mut LayerStack>,
    ) -> Result<Option<(bool, Vec<u32>)>, ColorsError> {
        let Some(entry) = self.undo.pop_back() else { return Ok(None) };
        let after = Entry::new(entry.label, entry.before.capture_same(colors, stack.as_deref()));
        let result = entry.before.restore_with(colors, stack)?;
        self.bytes = self.bytes - entry.bytes + after.bytes;
        self.redo.push(after);
        Ok(Some(result))
    }

    /// Re-applies the last undone step.
    pub fn redo(
        &mut self,
        colors: &mut MeshColors<Rgba16>,
        stack: Option<&mut LayerStack>,
    ) -> Result<Option<(bool, Vec<u32>)>, ColorsError> {
        let Some(entry) = self.redo.pop() else { return Ok(None) };
        let before = Entry::new(entry.label, entry.before.capture_same(colors, stack.as_deref()));
        let result = entry.before.restore_with(colors, stack)?;
        self.bytes = self.bytes - entry.bytes + before.bytes;
        self.undo.push_back(before);
        Ok(Some(result))
    }
}
