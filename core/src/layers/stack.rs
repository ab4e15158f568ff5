//! [`LayerStack`]: the layers over a base material, their operations (add, remove,
//! duplicate, move, merge down, flatten) and the composite of the faces that changed into
//! the samples the atlas shows (`core/docs/layers.md`).

use crate::color::{ColorStorage, LinearRgba, Rgba16};
use crate::error::{ColorsError, LayerError};
use crate::mesh::Mesh;
use crate::mesh_colors::{MeshColors, SampleKey};

use super::channel::{Channel, ChannelSet, Material};
use super::layer::{Layer, LayerContent, LayerId, PaintChannels, all_faces, composite_over};
use super::sparse::element_keys;

/// Layers, bottom to top, over a base material that covers the whole mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerStack {
    base: Material,
    layers: Vec<Layer>,
    next_id: u32,
}

impl Default for LayerStack {
    fn default() -> Self {
        Self { base: Material::default(), layers: Vec::new(), next_id: 1 }
    }
}

impl LayerStack {
    /// The stack that turning layers on makes of `document`: one paint layer, "Background",
    /// holding its colors as the base color over a transparent base material, so that the
    /// composite is `document` bit for bit. Returns the stack and that layer.
    pub fn with_background<S: ColorStorage>(document: &MeshColors<S>) -> Result<(Self, LayerId), LayerError> {
        let mut stack = Self::new(Material { base_color: LinearRgba::ZERO, ..Material::default() })?;
        let background = stack.add_paint("Background", None)?;
        let mut keys = Vec::new();
        document.for_each_key(|k| keys.push(k));
        let paint = stack.layer_mut(background)?.paint_mut().ok_or(LayerError::NotAPaintLayer { id: background.0 })?;
        let store = paint.get_mut(Channel::BaseColor);
        for key in keys {
            store.set(document, key, document.get(key)?)?;
        }
        Ok((stack, background))
    }

    /// An empty stack over `base`.
    pub fn new(base: Material) -> Result<Self, LayerError> {
        if !base.is_valid() {
            return Err(LayerError::InvalidMaterial);
        }
        Ok(Self { base, ..Self::default() })
    }

    /// A stack read back from a file: `layers` over `base`, new layers numbered from
    /// `next_id`. Ids must be unique and below `next_id`.
    pub fn from_parts(base: Material, layers: Vec<Layer>, next_id: u32) -> Result<Self, LayerError> {
        let mut stack = Self::new(base)?;
        stack.layers = layers;
        stack.next_id = next_id;
        let mut ids: Vec<u32> = stack.all_layers().iter().map(|l| l.id().0).collect();
        ids.sort_unstable();
        let repeated = ids.windows(2).find(|w| w[0] == w[1]).map(|w| w[0]);
        if let Some(id) = repeated.or_else(|| ids.last().copied().filter(|&m| m >= next_id)) {
            return Err(LayerError::UnknownLayer { id });
        }
        Ok(stack)
    }

    /// The id the next new layer gets.
    pub fn next_layer_id(&self) -> u32 {
        self.next_id
    }

    /// The material under every layer.
    pub fn base(&self) -> &Material {
        &self.base
    }

    /// Sets the material under every layer.
    pub fn set_base(&mut self, base: Material) -> Result<(), LayerError> {
        if !base.is_valid() {
            return Err(LayerError::InvalidMaterial);
        }
        self.base = base;
        Ok(())
    }

    /// The top-level layers, bottom to top.
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// Every layer, groups before their layers, bottom to top.
    pub fn all_layers(&self) -> Vec<&Layer> {
        fn walk<'a>(layers: &'a [Layer], out: &mut Vec<&'a Layer>) {
            for l in layers {
                out.push(l);
                if let LayerContent::Group(children) = &l.content {
                    walk(children, out);
                }
            }
        }
        let mut out = Vec::new();
        walk(&self.layers, &mut out);
        out
    }

    /// The layer `id`.
    pub fn layer(&self, id: LayerId) -> Result<&Layer, LayerError> {
        let path = self.path(id)?;
        let (&last, parents) = path.split_last().expect("a path is never empty");
        Ok(&container(&self.layers, parents)[last])
    }

    /// The layer `id`, to change.
    pub fn layer_mut(&mut self, id: LayerId) -> Result<&mut Layer, LayerError> {
        let path = self.path(id)?;
        let (&last, parents) = path.split_last().expect("a path is never empty");
        Ok(&mut container_mut(&mut self.layers, parents)[last])
    }

    /// Where layer `id` is: its group (`None`: the top level), its index there (0 is the
    /// bottom) and the number of layers there.
    pub fn position(&self, id: LayerId) -> Result<(Option<LayerId>, usize, usize), LayerError> {
        let path = self.path(id)?;
        let (&last, parents) = path.split_last().expect("a path is never empty");
        let parent = parents.split_last().map(|(&p, grand)| container(&self.layers, grand)[p].id());
        Ok((parent, last, container(&self.layers, parents).len()))
    }

    /// Adds an empty paint layer above `above` (in its group), or on top of the stack.
    pub fn add_paint(&mut self, name: &str, above: Option<LayerId>) -> Result<LayerId, LayerError> {
        self.add(name, LayerContent::Paint(PaintChannels::default()), above)
    }

    /// Adds a fill layer of `material` above `above`, or on top of the stack.
    pub fn add_fill(&mut self, name: &str, material: Material, above: Option<LayerId>) -> Result<LayerId, LayerError> {
        if !material.is_valid() {
            return Err(LayerError::InvalidMaterial);
        }
        self.add(name, LayerContent::Fill(material), above)
    }

    /// Adds an empty group above `above`, or on top of the stack.
    pub fn add_group(&mut self, name: &str, above: Option<LayerId>) -> Result<LayerId, LayerError> {
        self.add(name, LayerContent::Group(Vec::new()), above)
    }

    fn add(&mut self, name: &str, content: LayerContent, above: Option<LayerId>) -> Result<LayerId, LayerError> {
        let id = self.fresh_id();
        self.insert(Layer::new(id, name.to_owned(), content), above)?;
        Ok(id)
    }

    /// Puts `layer` (whose ids must be new to the stack) above `above` in its group, or on
    /// top of the stack.
    fn insert(&mut self, layer: Layer, above: Option<LayerId>) -> Result<(), LayerError> {
        match above {
            None => self.layers.push(layer),
            Some(a) => {
                let path = self.path(a)?;
                let (&last, parents) = path.split_last().expect("a path is never empty");
                container_mut(&mut self.layers, parents).insert(last + 1, layer);
            }
        }
        Ok(())
    }

    /// Takes layer `id` (with a group's layers) out of the stack and returns it.
    pub fn remove(&mut self, id: LayerId) -> Result<Layer, LayerError> {
        let path = self.path(id)?;
        let (&last, parents) = path.split_last().expect("a path is never empty");
        Ok(container_mut(&mut self.layers, parents).remove(last))
    }

    /// A copy of layer `id` (a group with copies of its layers) right above it; returns
    /// the copy's id.
    pub fn duplicate(&mut self, id: LayerId) -> Result<LayerId, LayerError> {
        let mut copy = self.layer(id)?.clone();
        self.renumber(&mut copy);
        copy.name = format!("{} copy", copy.name);
        let new_id = copy.id();
        self.insert(copy, Some(id))?;
        Ok(new_id)
    }

    /// Moves layer `id` to position `index` (0 is the bottom) among the layers of `parent`
    /// (a group), or of the top level.
    pub fn move_to(&mut self, id: LayerId, parent: Option<LayerId>, index: usize) -> Result<(), LayerError> {
        if let Some(p) = parent {
            let target = self.layer(p)?;
            let inside_itself = p == id || self.layer(id)?.contains(p);
            if !matches!(target.content, LayerContent::Group(_)) || inside_itself {
                return Err(LayerError::NotAGroup { id: p.0 });
            }
        }
        let layer = self.remove(id)?;
        let list = match parent {
            None => &mut self.layers,
            Some(p) => match &mut self.layer_mut(p).expect("checked above").content {
                LayerContent::Group(children) => children,
                _ => unreachable!("checked above"),
            },
        };
        let index = index.min(list.len());
        list.insert(index, layer);
        Ok(())
    }

    /// Merges layer `id` into the layer right below it (in its group): the two are
    /// composited on their own, and one paint layer with the lower layer's name, blend mode
    /// and place holds the result at full opacity, without a mask. The composite of the
    /// stack stays the same wherever the upper layer's mode is Normal and the lower's is
    /// Normal, or the lower layer is opaque (`core/docs/layers.md`). Returns the new layer.
    pub fn merge_down<S: ColorStorage>(
        &mut self,
        id: LayerId,
        document: &MeshColors<S>,
    ) -> Result<LayerId, LayerError> {
        let path = self.path(id)?;
        let (&last, parents) = path.split_last().expect("a path is never empty");
        if last == 0 {
            return Err(LayerError::NothingBelow { id: id.0 });
        }
        let list = container(&self.layers, parents);
        let pair = [list[last - 1].clone(), list[last].clone()];
        let [lower, upper] = &pair;
        for l in [lower, upper] {
            if !l.visible {
                return Err(LayerError::Hidden { id: l.id().0 });
            }
        }
        let mesh = document.mesh();
        let mut faces = lower.affected_faces(mesh);
        faces.extend(upper.affected_faces(mesh));
        faces.sort_unstable();
        faces.dedup();
        let keys = element_keys(document, &faces)?;
        let channels = ChannelSet::ALL
            .iter()
            .fold(ChannelSet::NONE, |set, c| set.with(c, lower.channels.contains(c) || upper.channels.contains(c)));
        let mut paint = PaintChannels::default();
        for channel in channels.iter() {
            write_composite(&mut paint, channel, document, &keys, |key| {
                composite_over(&pair, document, channel, key, LinearRgba::ZERO)
            })?;
        }
        let merged_id = self.fresh_id();
        let mut merged = Layer::new(merged_id, lower.name.clone(), LayerContent::Paint(paint));
        merged.blend = lower.blend;
        let list = container_mut(&mut self.layers, parents);
        merged.channels = channels;
        list.splice(last - 1..=last, [merged]);
        Ok(merged_id)
    }

    /// Replaces every layer with one paint layer holding the composite of the whole stack
    /// (the base included), so that the composite is unchanged. When the base color is not
    /// opaque, the base color becomes transparent, since the flattened layer holds it.
    /// Returns the new layer.
    pub fn flatten<S: ColorStorage>(&mut self, document: &MeshColors<S>) -> Result<LayerId, LayerError> {
        let keys = element_keys(document, &all_faces(document.mesh()))?;
        let mut paint = PaintChannels::default();
        for channel in Channel::ALL {
            write_composite(&mut paint, channel, document, &keys, |key| self.value_at(document, channel, key))?;
        }
        if self.base.base_color.0[3] < 1.0 {
            self.base.base_color = LinearRgba::ZERO;
        }
        let id = self.fresh_id();
        self.layers = vec![Layer::new(id, "Flattened".to_owned(), LayerContent::Paint(paint))];
        Ok(id)
    }

    /// The composite of the stack at the stored sample `key` of `document`, for `channel`.
    pub fn value_at<S: ColorStorage>(&self, document: &MeshColors<S>, channel: Channel, key: SampleKey) -> LinearRgba {
        composite_over(&self.layers, document, channel, key, self.base.value(channel))
    }

    /// Writes the composite of `channel` on `faces` (their vertices, edges and interiors)
    /// into `display`, whose resolutions are the document's. A scalar channel is written as a
    /// gray, opaque.
    pub fn composite_faces(
        &self,
        channel: Channel,
        display: &mut MeshColors<Rgba16>,
        faces: &[u32],
    ) -> Result<(), ColorsError> {
        let keys = element_keys(display, faces)?;
        let values: Vec<LinearRgba> = keys.iter().map(|&k| self.value_at(display, channel, k)).collect();
        for (key, mut value) in keys.into_iter().zip(values) {
            if channel.is_scalar() {
                value.0[3] = 1.0;
            }
            display.set(key, value)?;
        }
        Ok(())
    }

    /// [`LayerStack::composite_faces`] on every face of `display`.
    pub fn composite_all(&self, channel: Channel, display: &mut MeshColors<Rgba16>) -> Result<(), ColorsError> {
        let faces = all_faces(display.mesh());
        self.composite_faces(channel, display, &faces)
    }

    /// The sorted faces whose composite layer `id` can change (what a change of its
    /// visibility, opacity, blend mode or mask has to recomposite).
    pub fn affected_faces(&self, id: LayerId, mesh: &Mesh) -> Result<Vec<u32>, LayerError> {
        Ok(self.layer(id)?.affected_faces(mesh))
    }

    /// Bytes allocated by every layer's samples and masks.
    pub fn heap_bytes(&self) -> u64 {
        self.layers.iter().map(Layer::heap_bytes).sum()
    }

    /// The top-level layers, to rebuild (undo).
    pub(super) fn layers_mut(&mut self) -> &mut Vec<Layer> {
        &mut self.layers
    }

    /// Sets the base and the next id (undo).
    pub(super) fn restore_header(&mut self, base: Material, next_id: u32) {
        self.base = base;
        self.next_id = next_id;
    }

    fn fresh_id(&mut self) -> LayerId {
        let id = LayerId(self.next_id);
        self.next_id += 1;
        id
    }

    /// Gives `layer` and a group's layers new ids.
    fn renumber(&mut self, layer: &mut Layer) {
        layer.set_id(self.fresh_id());
        if let LayerContent::Group(children) = &mut layer.content {
            for c in children {
                self.renumber(c);
            }
        }
    }

    /// The indices from the top level down to layer `id`.
    fn path(&self, id: LayerId) -> Result<Vec<usize>, LayerError> {
        fn find(layers: &[Layer], id: LayerId, path: &mut Vec<usize>) -> bool {
            for (i, l) in layers.iter().enumerate() {
                path.push(i);
                if l.id() == id {
                    return true;
                }
                if let LayerContent::Group(children) = &l.content
                    && find(children, id, path)
                {
                    return true;
                }
                path.pop();
            }
            false
        }
        let mut path = Vec::new();
        if find(&self.layers, id, &mut path) { Ok(path) } else { Err(LayerError::UnknownLayer { id: id.0 }) }
    }
}

impl Layer {
    /// Whether `id` is this group's layer (at any depth).
    fn contains(&self, id: LayerId) -> bool {
        match &self.content {
            LayerContent::Group(children) => children.iter().any(|c| c.id() == id || c.contains(id)),
            _ => false,
        }
    }
}

/// Writes `value(key)` into `channel` of `paint` at every key whose value is not fully
/// transparent (a transparent sample is what the store holds unwritten).
fn write_composite<S: ColorStorage>(
    paint: &mut PaintChannels,
    channel: Channel,
    document: &MeshColors<S>,
    keys: &[SampleKey],
    value: impl Fn(SampleKey) -> LinearRgba,
) -> Result<(), ColorsError> {
    let store = paint.get_mut(channel);
    for &key in keys {
        let v = value(key);
        if Rgba16::from_linear(v) != Rgba16::default() {
            store.set(document, key, v)?;
        }
    }
    Ok(())
}

fn container<'a>(mut layers: &'a [Layer], parents: &[usize]) -> &'a [Layer] {
    for &i in parents {
        layers = match &layers[i].content {
            LayerContent::Group(children) => children,
            _ => unreachable!("a path goes through groups"),
        };
    }
    layers
}

fn container_mut<'a>(mut layers: &'a mut Vec<Layer>, parents: &[usize]) -> &'a mut Vec<Layer> {
    for &i in parents {
        layers = match &mut layers[i].content {
            LayerContent::Group(children) => children,
            _ => unreachable!("a path goes through groups"),
        };
    }
    layers
}
