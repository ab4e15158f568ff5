//! One layer: paint, fill or group, with its visibility, opacity, blend mode, enabled
//! channels and optional mask (`core/docs/layers.md`, "The stack").

use crate::color::{ColorStorage, LinearRgba};
use crate::error::{ColorsError, LayerError};
use crate::mesh::Mesh;
use crate::mesh_colors::{MeshColors, SampleKey};

use super::blend::LayerBlend;
use super::channel::{Channel, ChannelSet, Material};
use super::sparse::{SparseSamples, element_keys};

/// A layer's id: unique within its stack, kept by every operation but duplicate and merge
/// (which make new layers).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LayerId(pub u32);

/// A paintable grayscale mask: 1 shows the layer, 0 hides it.
#[derive(Debug, Clone, PartialEq)]
pub struct Mask {
    /// The painted values (red; the store's clear value is the mask's start: white or black).
    pub samples: SparseSamples,
    /// Reads `1 - m` instead of `m`.
    pub inverted: bool,
    /// A disabled mask shows the whole layer.
    pub enabled: bool,
}

impl Mask {
    /// A mask that shows everything until painted.
    pub fn white() -> Self {
        Self { samples: SparseSamples::new(LinearRgba::new(1.0, 1.0, 1.0, 1.0)), inverted: false, enabled: true }
    }

    /// A mask that hides everything until painted.
    pub fn black() -> Self {
        Self { samples: SparseSamples::new(LinearRgba::new(0.0, 0.0, 0.0, 1.0)), inverted: false, enabled: true }
    }

    /// The mask's weight at a sample of `document`.
    pub fn value<S: ColorStorage>(&self, document: &MeshColors<S>, key: SampleKey) -> f64 {
        if !self.enabled {
            return 1.0;
        }
        let m = self.samples.get(document, key).0[0];
        if self.inverted { 1.0 - m } else { m }
    }

    /// Sets the mask to `value` on `faces` (a face set or a filled region).
    pub fn fill_faces<S: ColorStorage>(
        &mut self,
        document: &MeshColors<S>,
        faces: &[u32],
        value: f64,
    ) -> Result<(), LayerError> {
        check_unit("a mask value", value)?;
        let stored = if self.inverted { 1.0 - value } else { value };
        Ok(self.samples.fill_faces(document, faces, LinearRgba::new(stored, stored, stored, 1.0))?)
    }

    /// The mask's weight where it was never painted (1 when disabled).
    pub fn unpainted_weight(&self) -> f64 {
        if !self.enabled {
            return 1.0;
        }
        let clear = self.samples.clear_value().0[0];
        if self.inverted { 1.0 - clear } else { clear }
    }

    /// Whether the mask hides whatever was never painted on it.
    fn hides_unpainted(&self) -> bool {
        self.unpainted_weight() == 0.0
    }
}

/// A paint layer's channels: each a sparse store, made on the first write.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PaintChannels {
    stores: [Option<Box<SparseSamples>>; Channel::COUNT],
}

impl PaintChannels {
    /// The samples of `channel`, if it was ever written.
    pub fn get(&self, channel: Channel) -> Option<&SparseSamples> {
        self.stores[channel.index()].as_deref()
    }

    /// The samples of `channel`, made empty (transparent) if needed.
    pub fn get_mut(&mut self, channel: Channel) -> &mut SparseSamples {
        self.stores[channel.index()].get_or_insert_with(|| Box::new(SparseSamples::transparent()))
    }

    /// Forgets the channels that hold nothing (as if never written).
    pub fn drop_empty(&mut self) {
        for store in &mut self.stores {
            if store.as_ref().is_some_and(|s| s.is_empty()) {
                *store = None;
            }
        }
    }

    /// Bytes allocated by every channel.
    pub fn heap_bytes(&self) -> u64 {
        self.stores.iter().flatten().map(|s| s.heap_bytes()).sum()
    }

    /// Samples held by every channel.
    pub fn sample_count(&self) -> u64 {
        self.stores.iter().flatten().map(|s| s.sample_count()).sum()
    }

    fn touched_faces(&self, mesh: &Mesh) -> Vec<u32> {
        let mut faces: Vec<u32> = self.stores.iter().flatten().flat_map(|s| s.touched_faces(mesh)).collect();
        faces.sort_unstable();
        faces.dedup();
        faces
    }
}

/// What a layer holds.
#[derive(Debug, Clone, PartialEq)]
pub enum LayerContent {
    /// Painted samples, per channel, only where painted.
    Paint(PaintChannels),
    /// One material everywhere, limited by the layer's mask.
    Fill(Material),
    /// Layers composited on their own (over transparent), then as one layer (W3C group
    /// isolation), bottom to top.
    Group(Vec<Layer>),
}

/// One layer of the stack.
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    id: LayerId,
    /// The name shown in the layer panel.
    pub name: String,
    /// A hidden layer is left out of the composite.
    pub visible: bool,
    opacity: f64,
    /// How the layer combines with the stack below it.
    pub blend: LayerBlend,
    /// The channels the layer takes part in.
    pub channels: ChannelSet,
    channel_opacity: [f64; Channel::COUNT],
    /// The mask, if any.
    pub mask: Option<Mask>,
    /// Painted samples, a fill material or a group's layers.
    pub content: LayerContent,
}

impl Layer {
    /// A visible, fully opaque Normal layer on every channel.
    pub(super) fn new(id: LayerId, name: String, content: LayerContent) -> Self {
        Self {
            id,
            name,
            visible: true,
            opacity: 1.0,
            blend: LayerBlend::Normal,
            channels: ChannelSet::ALL,
            channel_opacity: [1.0; Channel::COUNT],
            mask: None,
            content,
        }
    }

    /// A layer read back from a file: `id`, `name` and `content`, visible, opaque, Normal,
    /// every channel (the caller sets the rest with the setters).
    pub fn from_parts(id: LayerId, name: String, content: LayerContent) -> Self {
        Self::new(id, name, content)
    }

    /// The channel opacities, in [`Channel::ALL`] order.
    pub fn channel_opacities(&self) -> [f64; Channel::COUNT] {
        self.channel_opacity
    }

    /// The layer's settings without its samples: an empty content of the same kind (a
    /// fill keeps its material) and no mask.
    pub(super) fn clone_settings(&self) -> Self {
        let content = match &self.content {
            LayerContent::Group(_) => LayerContent::Group(Vec::new()),
            LayerContent::Fill(m) => LayerContent::Fill(*m),
            LayerContent::Paint(_) => LayerContent::Paint(PaintChannels::default()),
        };
        Self { name: self.name.clone(), mask: None, content, ..*self }
    }

    /// The layer's id.
    pub fn id(&self) -> LayerId {
        self.id
    }

    pub(super) fn set_id(&mut self, id: LayerId) {
        self.id = id;
    }

    /// The layer's opacity in [0, 1].
    pub fn opacity(&self) -> f64 {
        self.opacity
    }

    /// Sets the opacity; outside [0, 1] or NaN is an error.
    pub fn set_opacity(&mut self, opacity: f64) -> Result<(), LayerError> {
        self.opacity = check_unit("a layer's opacity", opacity)?;
        Ok(())
    }

    /// The opacity of one channel (times the layer's).
    pub fn channel_opacity(&self, channel: Channel) -> f64 {
        self.channel_opacity[channel.index()]
    }

    /// Sets one channel's opacity; outside [0, 1] or NaN is an error.
    pub fn set_channel_opacity(&mut self, channel: Channel, opacity: f64) -> Result<(), LayerError> {
        self.channel_opacity[channel.index()] = check_unit("a channel's opacity", opacity)?;
        Ok(())
    }

    /// The painted channels, for a paint layer.
    pub fn paint(&self) -> Option<&PaintChannels> {
        match &self.content {
            LayerContent::Paint(p) => Some(p),
            _ => None,
        }
    }

    /// The painted channels, for a paint layer, to paint on.
    pub fn paint_mut(&mut self) -> Option<&mut PaintChannels> {
        match &mut self.content {
            LayerContent::Paint(p) => Some(p),
            _ => None,
        }
    }

    /// What the layer puts over the stack at `key` for `channel`: its value (straight alpha,
    /// the alpha being the painted coverage) and its weight (opacity × channel opacity ×
    /// mask). `None` when it takes no part there.
    pub fn source<S: ColorStorage>(
        &self,
        document: &MeshColors<S>,
        channel: Channel,
        key: SampleKey,
    ) -> Option<(LinearRgba, f64)> {
        if !self.visible || !self.channels.contains(channel) {
            return None;
        }
        let mut weight = self.opacity * self.channel_opacity[channel.index()];
        if let Some(mask) = &self.mask {
            weight *= mask.value(document, key);
        }
        if weight <= 0.0 {
            return None;
        }
        let value = match &self.content {
            LayerContent::Paint(p) => p.get(channel)?.get(document, key),
            LayerContent::Fill(m) => m.value(channel),
            LayerContent::Group(layers) => composite_over(layers, document, channel, key, LinearRgba::ZERO),
        };
        Some((value, weight))
    }

    /// The sorted faces whose composite this layer can change (all of them for a fill layer
    /// whose mask does not hide its unpainted part).
    pub fn affected_faces(&self, mesh: &Mesh) -> Vec<u32> {
        let masked = self.mask.as_ref().filter(|m| m.hides_unpainted()).map(|m| m.samples.touched_faces(mesh));
        match &self.content {
            LayerContent::Paint(p) => p.touched_faces(mesh),
            LayerContent::Fill(_) => masked.unwrap_or_else(|| all_faces(mesh)),
            LayerContent::Group(layers) => {
                let mut faces: Vec<u32> = layers.iter().flat_map(|l| l.affected_faces(mesh)).collect();
                faces.sort_unstable();
                faces.dedup();
                faces
            }
        }
    }

    /// Bytes allocated by the layer's samples and mask (and a group's layers).
    pub fn heap_bytes(&self) -> u64 {
        let own = match &self.content {
            LayerContent::Paint(p) => p.heap_bytes(),
            LayerContent::Fill(_) => 0,
            LayerContent::Group(layers) => layers.iter().map(Self::heap_bytes).sum(),
        };
        own + self.mask.as_ref().map_or(0, |m| m.samples.heap_bytes())
    }

    /// Bakes the mask into the layer and removes it: a paint layer's coverage is multiplied
    /// by the mask where it is painted; a fill layer becomes a paint layer holding its
    /// material where the mask shows it. A group keeps its mask (there is nothing to bake
    /// it into). Returns the faces whose samples changed.
    pub fn apply_mask<S: ColorStorage>(&mut self, document: &MeshColors<S>) -> Result<Vec<u32>, ColorsError> {
        let Some(mask) = self.mask.take() else { return Ok(Vec::new()) };
        let mesh = document.mesh();
        match &mut self.content {
            LayerContent::Group(_) => {
                self.mask = Some(mask);
                Ok(Vec::new())
            }
            LayerContent::Paint(p) => {
                let faces = p.touched_faces(mesh);
                let keys = element_keys(document, &faces)?;
                for store in p.stores.iter_mut().flatten() {
                    for &key in &keys {
                        let mut v = store.get(document, key);
                        v.0[3] *= mask.value(document, key);
                        store.set(document, key, v)?;
                    }
                }
                Ok(faces)
            }
            LayerContent::Fill(material) => {
                let faces = if mask.hides_unpainted() { mask.samples.touched_faces(mesh) } else { all_faces(mesh) };
                let keys = element_keys(document, &faces)?;
                let mut paint = PaintChannels::default();
                for channel in self.channels.iter() {
                    let store = paint.get_mut(channel);
                    let full = material.value(channel);
                    for &key in &keys {
                        let mut v = full;
                        v.0[3] *= mask.value(document, key);
                        store.set(document, key, v)?;
                    }
                }
                self.content = LayerContent::Paint(paint);
                Ok(faces)
            }
        }
    }
}

/// The blend a layer uses on `channel`: a scalar channel has no hue, so the non-separable
/// modes act as Normal there.
pub fn blend_for(channel: Channel, blend: LayerBlend) -> LayerBlend {
    if channel.is_scalar() && !blend.is_separable() { LayerBlend::Normal } else { blend }
}

/// `layers` (bottom to top) composited over `backdrop` at `key` for `channel`.
pub fn composite_over<S: ColorStorage>(
    layers: &[Layer],
    document: &MeshColors<S>,
    channel: Channel,
    key: SampleKey,
    backdrop: LinearRgba,
) -> LinearRgba {
    layers.iter().fold(backdrop, |below, layer| match layer.source(document, channel, key) {
        Some((value, weight)) => blend_for(channel, layer.blend).composite(below, value, weight),
        None => below,
    })
}

/// Every face of `mesh`, in order.
pub(super) fn all_faces(mesh: &Mesh) -> Vec<u32> {
    #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
    (0..mesh.face_count() as u32).collect()
}

/// `value` if it is in [0, 1].
pub(super) fn check_unit(what: &'static str, value: f64) -> Result<f64, LayerError> {
    if (0.0..=1.0).contains(&value) { Ok(value) } else { Err(LayerError::OutOfRange { what, value }) }
}
