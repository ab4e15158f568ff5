//! Before-images of the layer stack for undo: of the elements a stroke wrote in a layer's
//! stores ([`StoreSnapshot`]), and of the stack's shape with the contents an operation
//! replaced ([`StackSnapshot`]). Both capture the same parts of the present state for redo,
//! as [`crate::paint::Snapshot`] does for the mesh colors.

use std::collections::HashMap;

use crate::color::Rgba16;
use crate::mesh_colors::SampleKey;
use crate::resolution::Resolution;

use super::channel::{Channel, Material};
use super::layer::{Layer, LayerContent, LayerId, Mask};
use super::sparse::SparseSamples;
use super::stack::LayerStack;

/// One element's state: `None` when it was never written.
type Element = Option<(Resolution, Vec<Rgba16>)>;

/// Before-images of elements of one [`SparseSamples`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StoreSnapshot {
    vertices: HashMap<u32, Option<Rgba16>>,
    edges: HashMap<u32, Element>,
    faces: HashMap<u32, Element>,
}

impl StoreSnapshot {
    /// Records the element that owns `key` in `store` unless it is recorded already.
    pub fn record(&mut self, store: &SparseSamples, key: SampleKey) {
        match key {
            SampleKey::Vertex(v) => {
                self.vertices.entry(v).or_insert_with(|| store.vertex_sample(v));
            }
            SampleKey::Edge { edge, .. } => {
                self.edges.entry(edge).or_insert_with(|| store.edge_element(edge));
            }
            SampleKey::Face { face, .. } => {
                self.faces.entry(face).or_insert_with(|| store.face_element(face));
            }
        }
    }

    /// The present state of the same elements.
    pub fn capture_same(&self, store: &SparseSamples) -> Self {
        Self {
            vertices: self.vertices.keys().map(|&v| (v, store.vertex_sample(v))).collect(),
            edges: self.edges.keys().map(|&e| (e, store.edge_element(e))).collect(),
            faces: self.faces.keys().map(|&f| (f, store.face_element(f))).collect(),
        }
    }

    /// Writes the recorded state back.
    pub fn restore(&self, store: &mut SparseSamples) {
        for (&v, s) in &self.vertices {
            store.put_vertex(v, *s);
        }
        for (&e, element) in &self.edges {
            store.put_edge(e, element.as_ref());
        }
        for (&f, element) in &self.faces {
            store.put_face(f, element.as_ref());
        }
    }

    /// The vertices, edges and faces recorded.
    pub fn elements(&self) -> (Vec<u32>, Vec<u32>, Vec<u32>) {
        (
            self.vertices.keys().copied().collect(),
            self.edges.keys().copied().collect(),
            self.faces.keys().copied().collect(),
        )
    }

    /// Approximate bytes held.
    pub fn bytes(&self) -> u64 {
        let samples: usize = self.edges.values().chain(self.faces.values()).flatten().map(|e| e.1.len()).sum();
        (samples * 8 + self.vertices.len() * 16 + (self.edges.len() + self.faces.len()) * 48) as u64
    }
}

/// A layer's place in the stack and its settings, without its samples.
#[derive(Debug, Clone, PartialEq)]
struct Node {
    /// The layer with an empty content (a group's layers are `children`).
    settings: Layer,
    children: Vec<Node>,
}

/// What a layer's samples are: its content (a group's is its layers, kept as nodes) and mask.
#[derive(Debug, Clone, PartialEq)]
struct Samples {
    content: Option<LayerContent>,
    mask: Option<Mask>,
}

/// The shape of a stack (every layer's place and settings) and the samples of the layers an
/// operation replaced or removed.
#[derive(Debug, Clone, PartialEq)]
pub struct StackSnapshot {
    base: Material,
    next_id: u32,
    shape: Vec<Node>,
    samples: HashMap<LayerId, Samples>,
}

impl StackSnapshot {
    /// The stack's shape, with the samples of `changing` (and of a group's layers) kept: call
    /// it before an operation that rewrites or removes those layers.
    pub fn before(stack: &LayerStack, changing: &[LayerId]) -> Self {
        let mut samples = HashMap::new();
        for &id in changing {
            if let Ok(layer) = stack.layer(id) {
                keep_samples(layer, &mut samples);
            }
        }
        Self { base: *stack.base(), next_id: stack.next_layer_id(), shape: shape(stack.layers()), samples }
    }

    /// The present state to go back to after restoring `self`: the present shape, and the
    /// samples of every layer `self` keeps or does not have.
    pub fn capture_same(&self, stack: &LayerStack) -> Self {
        let mut known = Vec::new();
        collect_ids(&self.shape, &mut known);
        known.sort_unstable();
        let mut samples = HashMap::new();
        for layer in stack.all_layers() {
            let id = layer.id();
            if self.samples.contains_key(&id) || known.binary_search(&id).is_err() {
                samples.insert(id, own_samples(layer));
            }
        }
        Self { base: *stack.base(), next_id: stack.next_layer_id(), shape: shape(stack.layers()), samples }
    }

    /// Rebuilds the recorded stack: every layer's settings and place from the shape, its
    /// samples from the snapshot where kept, else from the present stack.
    pub fn restore(&self, stack: &mut LayerStack) {
        let mut pool: HashMap<LayerId, Samples> = HashMap::new();
        for layer in std::mem::take(stack.layers_mut()) {
            drain(layer, &mut pool);
        }
        let layers = build(&self.shape, &self.samples, &mut pool);
        *stack.layers_mut() = layers;
        stack.restore_header(self.base, self.next_id);
    }

    /// Approximate bytes held (the kept samples; settings are small).
    pub fn bytes(&self) -> u64 {
        let samples: u64 = self
            .samples
            .values()
            .map(|s| {
                let content = match &s.content {
                    Some(LayerContent::Paint(p)) => p.heap_bytes(),
                    _ => 0,
                };
                content + s.mask.as_ref().map_or(0, |m| m.samples.heap_bytes())
            })
            .sum();
        samples + 256 * count(&self.shape) as u64
    }
}

fn count(nodes: &[Node]) -> usize {
    nodes.iter().map(|n| 1 + count(&n.children)).sum()
}

fn shape(layers: &[Layer]) -> Vec<Node> {
    layers
        .iter()
        .map(|l| {
            let children = match &l.content {
                LayerContent::Group(c) => shape(c),
                _ => Vec::new(),
            };
            Node { settings: l.clone_settings(), children }
        })
        .collect()
}

fn collect_ids(nodes: &[Node], out: &mut Vec<LayerId>) {
    for n in nodes {
        out.push(n.settings.id());
        collect_ids(&n.children, out);
    }
}

/// A layer's own samples: a paint layer's channels, a fill's material, and its mask (a
/// group's layers are nodes of their own).
fn own_samples(layer: &Layer) -> Samples {
    let content = match &layer.content {
        LayerContent::Group(_) => None,
        other => Some(other.clone()),
    };
    Samples { content, mask: layer.mask.clone() }
}

fn keep_samples(layer: &Layer, out: &mut HashMap<LayerId, Samples>) {
    out.insert(layer.id(), own_samples(layer));
    if let LayerContent::Group(children) = &layer.content {
        for c in children {
            keep_samples(c, out);
        }
    }
}

/// Takes `layer` apart into the pool of samples by id.
fn drain(mut layer: Layer, pool: &mut HashMap<LayerId, Samples>) {
    let content = std::mem::replace(&mut layer.content, LayerContent::Group(Vec::new()));
    let content = match content {
        LayerContent::Group(children) => {
            for c in children {
                drain(c, pool);
            }
            None
        }
        other => Some(other),
    };
    pool.insert(layer.id(), Samples { content, mask: layer.mask.take() });
}

fn build(nodes: &[Node], kept: &HashMap<LayerId, Samples>, pool: &mut HashMap<LayerId, Samples>) -> Vec<Layer> {
    nodes
        .iter()
        .map(|n| {
            let mut layer = n.settings.clone();
            let id = layer.id();
            let samples = kept.get(&id).cloned().or_else(|| pool.remove(&id));
            match &mut layer.content {
                LayerContent::Group(children) => *children = build(&n.children, kept, pool),
                content => {
                    if let Some(Samples { content: Some(c), .. }) = &samples {
                        *content = c.clone();
                    }
                }
            }
            layer.mask = samples.and_then(|s| s.mask);
            layer
        })
        .collect()
}

/// The layer side of one undo step: the elements a stroke wrote, per layer and channel, or
/// the stack an operation changed; and the faces whose composite the step changed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LayerUndo {
    /// Before-images of written elements, per layer and channel.
    pub stores: HashMap<(LayerId, Channel), StoreSnapshot>,
    /// Before-images of written mask elements, per layer.
    pub masks: HashMap<LayerId, StoreSnapshot>,
    /// The stack before an operation on it.
    pub stack: Option<StackSnapshot>,
    /// The faces to composite again after restoring.
    pub faces: Vec<u32>,
}

impl LayerUndo {
    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.stores.is_empty() && self.masks.is_empty() && self.stack.is_none()
    }

    /// The present state of the same parts of `stack`.
    pub fn capture_same(&self, stack: &LayerStack) -> Self {
        let stores = self
            .stores
            .iter()
            .filter_map(|(&(id, channel), snap)| {
                let store = stack.layer(id).ok()?.paint()?.get(channel);
                let empty = SparseSamples::transparent();
                Some(((id, channel), snap.capture_same(store.unwrap_or(&empty))))
            })
            .collect();
        let masks = self
            .masks
            .iter()
            .filter_map(|(&id, snap)| {
                let mask = stack.layer(id).ok()?.mask.as_ref()?;
                Some((id, snap.capture_same(&mask.samples)))
            })
            .collect();
        Self { stores, masks, stack: self.stack.as_ref().map(|s| s.capture_same(stack)), faces: self.faces.clone() }
    }

    /// Writes the recorded state back (the stack first, then the elements).
    pub fn restore(&self, stack: &mut LayerStack) {
        if let Some(s) = &self.stack {
            s.restore(stack);
        }
        for (&(id, channel), snap) in &self.stores {
            if let Ok(layer) = stack.layer_mut(id)
                && let Some(paint) = layer.paint_mut()
            {
                snap.restore(paint.get_mut(channel));
                paint.drop_empty();
            }
        }
        for (&id, snap) in &self.masks {
            if let Ok(layer) = stack.layer_mut(id)
                && let Some(mask) = &mut layer.mask
            {
                snap.restore(&mut mask.samples);
            }
        }
    }

    /// Approximate bytes held.
    pub fn bytes(&self) -> u64 {
        self.stores.values().chain(self.masks.values()).map(StoreSnapshot::bytes).sum::<u64>()
            + self.stack.as_ref().map_or(0, StackSnapshot::bytes)
            + 4 * self.faces.len() as u64
    }
}
