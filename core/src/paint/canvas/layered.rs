//! The canvas with layers: the mesh colors become the composite of a [`LayerStack`]'s base
//! color channel, strokes and fills paint on the active paint layer, and every operation on
//! the stack is one undo step that recomposites the faces it can change
//! (`core/docs/layers.md`, "On the canvas").

use crate::atlas::AtlasChange;
use crate::color::{ColorStorage, LinearRgba, Rgba16};
use crate::error::{LayerError, PaintError};
use crate::layers::{
    Channel, Layer, LayerContent, LayerId, LayerStack, LayerUndo, Material, MaterialPlanes, Plane, StackSnapshot,
};
use crate::mesh_colors::{MeshColors, SampleKey};
use crate::paint::brush::BlendMode;
use crate::paint::history::Snapshot;

use super::{Canvas, Edit, Layers, StampUndo, StrokeState};

impl Canvas {
    /// Turns layers on: the mesh colors as they are become the bottom paint layer
    /// ("Background", base color channel), over a transparent base color (so the composite
    /// is the mesh colors, bit for bit), and strokes paint on it. The history so far is
    /// forgotten (its steps restore mesh colors that are now a composite). Returns the
    /// background's id; layers already on is an error.
    pub fn enable_layers(&mut self) -> Result<LayerId, PaintError> {
        self.check_not_optimising()?;
        if self.layers.is_some() {
            return Err(PaintError::Layers("layers are already on"));
        }
        let _ = self.end_stroke()?;
        let (stack, background) = LayerStack::with_background(self.chain.base())?;
        self.layers = Some(Box::new(Layers { stack, active: background, planes: None, shown_mask: None }));
        self.history.clear();
        Ok(background)
    }

    /// Turns layers on with `stack` (read from a file), strokes painting on `active` (or, if
    /// that is not a paint layer, the topmost one); the mesh colors become its composite,
    /// every face composited. The history is forgotten. A stack without a paint layer is an
    /// error, and then nothing changes.
    pub fn install_layers(&mut self, stack: LayerStack, active: LayerId) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        let _ = self.end_stroke()?;
        let active = match stack.layer(active) {
            Ok(l) if l.paint().is_some() => active,
            _ => topmost_paint(stack.layers()).ok_or(PaintError::Layers("the layer stack has no paint layer"))?,
        };
        self.layers = Some(Box::new(Layers { stack, active, planes: None, shown_mask: None }));
        self.history.clear();
        #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
        let all: Vec<u32> = (0..self.mesh().face_count() as u32).collect();
        self.refresh(all, None, &[], f64::INFINITY)
    }

    /// Keeps (`on`) or drops the material planes: the composite of roughness, metallic,
    /// height and emissive in the atlas's blocks ([`MaterialPlanes`]), which a lit or
    /// channel view shows. Kept, every stamp and layer change updates them with the base
    /// color and its edit carries their rectangles ([`AtlasChange::planes`]); with layers off
    /// there is none (the renderer shows a constant material). Nothing happens when they are
    /// already as asked; otherwise the edit asks the renderer to rebuild its scene.
    pub fn set_material_planes(&mut self, on: bool) -> Result<Edit, PaintError> {
        let Some(layers) = self.layers.as_deref_mut() else { return Ok(Edit::default()) };
        if layers.planes.is_some() == on {
            return Ok(Edit::default());
        }
        let _ = self.end_stroke()?;
        let layers = self.layers.as_deref_mut().ok_or(PaintError::Layers("layers are off"))?;
        layers.planes =
            if on { Some(MaterialPlanes::build_showing(&layers.stack, &self.chain, layers.shown_mask)?) } else { None };
        Ok(Edit { atlas: AtlasChange::whole(), ..Edit::default() })
    }

    /// Puts the mask of layer `id` (or none) into the material planes for the mask view
    /// (`Plane::Material`'s alpha; 1 where the layer has no mask). While the planes are kept,
    /// a change of the shown mask composites the material plane again and the edit asks the
    /// renderer to rebuild its scene; from then on every refresh keeps the shown mask up to
    /// date, and layer operations also refresh the faces where its values change. Nothing
    /// happens with layers off or when `id` is already shown.
    pub fn show_mask(&mut self, id: Option<LayerId>) -> Result<Edit, PaintError> {
        let Some(layers) = self.layers.as_deref_mut() else { return Ok(Edit::default()) };
        if layers.shown_mask == id {
            return Ok(Edit::default());
        }
        let _ = self.end_stroke()?;
        let layers = self.layers.as_deref_mut().ok_or(PaintError::Layers("layers are off"))?;
        layers.shown_mask = id;
        let Some(planes) = layers.planes.as_mut() else { return Ok(Edit::default()) };
        planes.show_mask(&layers.stack, &self.chain, id)?;
        Ok(Edit { atlas: AtlasChange::whole(), ..Edit::default() })
    }

    /// The layer whose mask the mask view shows ([`Canvas::show_mask`]).
    pub fn shown_mask(&self) -> Option<LayerId> {
        self.layers.as_deref().and_then(|l| l.shown_mask)
    }

    /// The material planes, while kept ([`Canvas::set_material_planes`]).
    pub fn material_planes(&self) -> Option<&MaterialPlanes> {
        self.layers.as_deref().and_then(|l| l.planes.as_ref())
    }

    /// Brings the material planes (when kept) up to date on `faces` after the base color's
    /// refresh, and puts their rectangles in `edit` (those of its dirty faces, and of its
    /// moved faces at every level; none after a relayout, which uploads everything).
    pub(super) fn refresh_planes(&mut self, faces: &[u32], edit: &mut Edit) -> Result<(), PaintError> {
        let Some(layers) = self.layers.as_deref_mut() else { return Ok(()) };
        let Some(planes) = layers.planes.as_mut() else { return Ok(()) };
        let mut per_level = planes.refresh(&layers.stack, self.chain.base(), faces)?;
        if let Some((atlas, _, _)) = &self.atlas
            && !edit.atlas.relayout
        {
            if !edit.atlas.moved.is_empty() {
                for level in &mut per_level {
                    level.extend_from_slice(&edit.atlas.moved);
                    level.sort_unstable();
                    level.dedup();
                }
            }
            edit.atlas.planes = Plane::ALL
                .iter()
                .map(|&p| atlas.carried_update(planes.chain(p), &per_level))
                .collect::<Result<_, _>>()?;
        }
        Ok(())
    }

    /// The layer stack, when layers are on.
    pub fn layers(&self) -> Option<&LayerStack> {
        self.layers.as_deref().map(|l| &l.stack)
    }

    /// The layer strokes paint on, when layers are on.
    pub fn active_layer(&self) -> Option<LayerId> {
        self.layers.as_deref().map(|l| l.active)
    }

    /// Makes `id` (a paint layer) the layer strokes paint on.
    pub fn set_active_layer(&mut self, id: LayerId) -> Result<(), PaintError> {
        let _ = self.end_stroke()?;
        let layers = self.layers.as_deref_mut().ok_or(PaintError::Layers("layers are off"))?;
        if layers.stack.layer(id)?.paint().is_none() {
            return Err(PaintError::Layers("only a paint layer can be painted on"));
        }
        layers.active = id;
        Ok(())
    }

    /// Runs `op` on the stack as one undo step labelled `label`. `changing` names the layers
    /// whose samples the operation rewrites or removes (the step keeps their samples); `op`
    /// returns the faces whose composite it can change, which are composited again. On an
    /// error the stack is left as it was.
    pub fn layer_operation(
        &mut self,
        label: &'static str,
        changing: &[LayerId],
        op: impl FnOnce(&mut LayerStack, &MeshColors<Rgba16>) -> Result<Vec<u32>, LayerError>,
    ) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        let _ = self.end_stroke()?;
        let layers = self.layers.as_deref_mut().ok_or(PaintError::Layers("layers are off"))?;
        let snapshot = StackSnapshot::before(&layers.stack, changing);
        let mesh = self.chain.base().mesh();
        let shown = layers.planes.as_ref().and(layers.shown_mask);
        let view_before = shown.map(|id| MaskView::of(&layers.stack, id, mesh));
        let mut faces = match op(&mut layers.stack, self.chain.base()) {
            Ok(faces) => faces,
            Err(e) => {
                snapshot.restore(&mut layers.stack);
                return Err(e.into());
            }
        };
        if let (Some(before), Some(id)) = (view_before, shown) {
            // The mask view changes where the shown mask's values do, composite or not.
            before.changed_faces(&MaskView::of(&layers.stack, id, mesh), mesh, &mut faces);
        }
        faces.sort_unstable();
        faces.dedup();
        if faces.is_empty() && self.mesh().face_count() > 0 {
            // The stack changed where nothing shows (an empty layer, a group): one face still
            // goes out with the edit, so that whatever follows the edits (the recovery
            // journal) hears of it.
            faces.push(0);
        }
        self.keep_active_layer();
        let mut before = Snapshot::default();
        before.layers = LayerUndo { stack: Some(snapshot), faces: faces.clone(), ..LayerUndo::default() };
        self.history.push(label, before);
        self.refresh(faces, None, &[], f64::INFINITY)
    }

    /// Adds an empty paint layer above the active one and makes it active.
    pub fn add_paint_layer(&mut self, name: &str) -> Result<(Edit, LayerId), PaintError> {
        let above = self.active_layer();
        let mut id = None;
        let edit = self.layer_operation("add layer", &[], |stack, _| {
            id = Some(stack.add_paint(name, above)?);
            Ok(Vec::new())
        })?;
        let id = id.expect("set by the operation");
        self.set_active_layer(id)?;
        Ok((edit, id))
    }

    /// Adds a fill layer of `material` above the active layer (with a black mask when
    /// `masked`, so that it shows nowhere until the mask is painted).
    pub fn add_fill_layer(
        &mut self,
        name: &str,
        material: Material,
        masked: bool,
    ) -> Result<(Edit, LayerId), PaintError> {
        let above = self.active_layer();
        let mut id = None;
        let edit = self.layer_operation("add fill layer", &[], |stack, document| {
            let new = stack.add_fill(name, material, above)?;
            if masked {
                stack.layer_mut(new)?.mask = Some(crate::layers::Mask::black());
            }
            id = Some(new);
            stack.affected_faces(new, document.mesh())
        })?;
        Ok((edit, id.expect("set by the operation")))
    }

    /// Adds an empty group above the active layer (at the active layer's level).
    pub fn add_group_layer(&mut self, name: &str) -> Result<(Edit, LayerId), PaintError> {
        let above = self.active_layer();
        let mut id = None;
        let edit = self.layer_operation("add group", &[], |stack, _| {
            id = Some(stack.add_group(name, above)?);
            Ok(Vec::new())
        })?;
        Ok((edit, id.expect("set by the operation")))
    }

    /// Removes layer `id` (the last paint layer cannot go).
    pub fn remove_layer(&mut self, id: LayerId) -> Result<Edit, PaintError> {
        let stack = self.layers().ok_or(PaintError::Layers("layers are off"))?;
        let left = stack.all_layers().into_iter().filter(|l| l.paint().is_some() && l.id() != id).count();
        if left == 0 && stack.layer(id)?.paint().is_some() {
            return Err(PaintError::Layers("the last paint layer cannot be removed"));
        }
        self.layer_operation("remove layer", &[id], |stack, document| {
            let faces = stack.affected_faces(id, document.mesh())?;
            stack.remove(id)?;
            Ok(faces)
        })
    }

    /// Duplicates layer `id` right above it.
    pub fn duplicate_layer(&mut self, id: LayerId) -> Result<(Edit, LayerId), PaintError> {
        let mut copy = None;
        let edit = self.layer_operation("duplicate layer", &[], |stack, document| {
            copy = Some(stack.duplicate(id)?);
            stack.affected_faces(id, document.mesh())
        })?;
        Ok((edit, copy.expect("set by the operation")))
    }

    /// Moves layer `id` to position `index` (0 is the bottom) in group `parent` or the top.
    pub fn move_layer(&mut self, id: LayerId, parent: Option<LayerId>, index: usize) -> Result<Edit, PaintError> {
        self.layer_operation("move layer", &[], |stack, document| {
            let faces = stack.affected_faces(id, document.mesh())?;
            stack.move_to(id, parent, index)?;
            Ok(faces)
        })
    }

    /// Merges layer `id` into the layer below it ([`LayerStack::merge_down`]); the merged
    /// layer becomes active if either was.
    pub fn merge_layer_down(&mut self, id: LayerId) -> Result<(Edit, LayerId), PaintError> {
        let stack = self.layers().ok_or(PaintError::Layers("layers are off"))?;
        let below = layer_below(stack, id)?;
        let was_active = self.active_layer().is_some_and(|a| a == id || a == below);
        let mut merged = None;
        let edit = self.layer_operation("merge down", &[id, below], |stack, document| {
            let mut faces = stack.affected_faces(id, document.mesh())?;
            faces.extend(stack.affected_faces(below, document.mesh())?);
            merged = Some(stack.merge_down(id, document)?);
            Ok(faces)
        })?;
        let merged = merged.expect("set by the operation");
        if was_active {
            self.set_active_layer(merged)?;
        }
        Ok((edit, merged))
    }

    /// Flattens the stack into one paint layer, which becomes active.
    pub fn flatten_layers(&mut self) -> Result<Edit, PaintError> {
        let stack = self.layers().ok_or(PaintError::Layers("layers are off"))?;
        let all: Vec<LayerId> = stack.layers().iter().map(Layer::id).collect();
        let mut id = None;
        let edit = self.layer_operation("flatten", &all, |stack, document| {
            id = Some(stack.flatten(document)?);
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            Ok((0..document.mesh().face_count() as u32).collect())
        })?;
        self.set_active_layer(id.expect("set by the operation"))?;
        Ok(edit)
    }

    /// Changes layer `id`'s settings (visibility, opacity, blend, channels, mask) with
    /// `change`, as one undo step; the faces the layer affects before or after are
    /// composited again.
    pub fn change_layer(
        &mut self,
        id: LayerId,
        label: &'static str,
        change: impl FnOnce(&mut Layer, &MeshColors<Rgba16>) -> Result<(), LayerError>,
    ) -> Result<Edit, PaintError> {
        self.layer_operation(label, &[id], |stack, document| {
            let mut faces = stack.affected_faces(id, document.mesh())?;
            change(stack.layer_mut(id)?, document)?;
            faces.extend(stack.affected_faces(id, document.mesh())?);
            Ok(faces)
        })
    }

    /// Makes the topmost paint layer active if the active one is gone (an undo took it).
    pub(super) fn keep_active_layer(&mut self) {
        if let Some(layers) = self.layers.as_deref_mut()
            && layers.stack.layer(layers.active).ok().and_then(Layer::paint).is_none()
        {
            layers.active = topmost_paint(layers.stack.layers()).unwrap_or(layers.active);
        }
    }

    /// The value a blur or smudge stamp reads at `key`: the active layer's base color with
    /// layers on, else the mesh colors'.
    pub(super) fn paint_target_value(&self, key: SampleKey) -> Result<LinearRgba, PaintError> {
        if self.layers.is_some() {
            Ok(self.layer_value(Channel::BaseColor, key))
        } else {
            Ok(self.chain.base().get(key)?)
        }
    }

    /// Writes the composite of `faces` into the mesh colors (with layers on).
    pub(super) fn composite(&mut self, faces: &[u32]) -> Result<(), PaintError> {
        if let Some(layers) = self.layers.as_deref() {
            layers.stack.composite_faces(Channel::BaseColor, self.chain.base_mut(), faces)?;
        }
        Ok(())
    }

    /// The active layer's value of `channel` at `key` (transparent where never painted).
    pub(super) fn layer_value(&self, channel: Channel, key: SampleKey) -> LinearRgba {
        let Some(layers) = self.layers.as_deref() else { return LinearRgba::ZERO };
        let layer = layers.stack.layer(layers.active).ok();
        layer
            .and_then(Layer::paint)
            .and_then(|p| p.get(channel))
            .map_or(LinearRgba::ZERO, |s| s.get(self.chain.base(), key))
    }

    /// Writes `value` on the active layer's `channel` at `key`, recording the element it
    /// changes in the step's before-image `before` (and in `also`, a stamp's, to take the
    /// stamp back).
    pub(super) fn layer_write(
        &mut self,
        before: &mut Snapshot,
        also: Option<&mut Snapshot>,
        channel: Channel,
        key: SampleKey,
        value: LinearRgba,
    ) -> Result<(), PaintError> {
        let layers = self.layers.as_deref_mut().ok_or(PaintError::Layers("layers are off"))?;
        let active = layers.active;
        let store = match &mut layers.stack.layer_mut(active)?.content {
            LayerContent::Paint(p) => p.get_mut(channel),
            _ => return Err(PaintError::Layers("only a paint layer can be painted on")),
        };
        before.layers.stores.entry((active, channel)).or_default().record(store, key);
        if let Some(b) = also {
            b.layers.stores.entry((active, channel)).or_default().record(store, key);
        }
        store.set(self.chain.base(), key, value)?;
        Ok(())
    }

    /// Writes the gray `value` on the mask strokes paint ([`super::CanvasSettings::paint_mask`])
    /// at `key`, recording the element it changes in `before` (and in `also`, a stamp's).
    pub(super) fn mask_write(
        &mut self,
        before: &mut Snapshot,
        also: Option<&mut Snapshot>,
        key: SampleKey,
        value: f64,
    ) -> Result<(), PaintError> {
        let layers = self.layers.as_deref_mut().ok_or(PaintError::Layers("layers are off"))?;
        let id = self.settings.paint_mask.ok_or(PaintError::Layers("no mask is being painted"))?;
        let mask = layers.stack.layer_mut(id)?.mask.as_mut().ok_or(PaintError::Layers("the layer has no mask"))?;
        before.layers.masks.entry(id).or_default().record(&mask.samples, key);
        if let Some(b) = also {
            b.layers.masks.entry(id).or_default().record(&mask.samples, key);
        }
        mask.samples.set(self.chain.base(), key, LinearRgba::new(value, value, value, 1.0))?;
        Ok(())
    }

    /// New mask values of the samples `under` a stamp: each from its value before the stroke
    /// and a coverage the stamp raises by its flow, towards [`super::CanvasSettings::mask_value`]
    /// (normal), multiplied by it (multiply), or back to the mask's start (the other modes).
    pub(super) fn mask_updates(
        &self,
        st: &mut StrokeState,
        under: &[super::Under],
        alpha: f64,
        mut undo: Option<&mut StampUndo>,
    ) -> Vec<(SampleKey, f64)> {
        let Some(mask) = self
            .layers
            .as_deref()
            .zip(self.settings.paint_mask)
            .and_then(|(layers, id)| layers.stack.layer(id).ok())
            .and_then(|l| l.mask.as_ref())
        else {
            return Vec::new();
        };
        let brush = st.brush;
        let target = self.settings.mask_value;
        let start = mask.samples.clear_value().0[0];
        let mut out = Vec::with_capacity(under.len());
        for u in under {
            let Some((_, k)) = super::stamp::stamp_weight(st, undo.as_deref_mut(), u, alpha, Rgba16::default()) else {
                continue;
            };
            let orig = *st.mask_before.entry(u.key).or_insert_with(|| mask.samples.get(self.chain.base(), u.key).0[0]);
            let value = match brush.mode {
                BlendMode::Normal => orig + (target - orig) * k,
                BlendMode::Multiply => orig * (1.0 + (target - 1.0) * k),
                BlendMode::Erase | BlendMode::Blur | BlendMode::Smudge => orig + (start - orig) * k,
            };
            out.push((u.key, value.clamp(0.0, 1.0)));
        }
        out
    }

    /// New values, per channel, of the samples `under` a normal, multiply or erase stamp on
    /// the active layer: as [`Canvas::blend_updates`], with the layer's values (straight
    /// alpha) and [`BlendMode::apply_on_layer`].
    pub(super) fn layer_blend_updates(
        &self,
        st: &mut StrokeState,
        under: &[super::Under],
        alpha: f64,
        mut undo: Option<&mut StampUndo>,
    ) -> Vec<(Channel, SampleKey, LinearRgba)> {
        let brush = st.brush;
        let channels = self.settings.paint_channels;
        let mut out = Vec::with_capacity(under.len());
        for u in under {
            // The layers' own values from before the stroke are in `layer_before`.
            let Some((_, k)) = super::stamp::stamp_weight(st, undo.as_deref_mut(), u, alpha, Rgba16::default()) else {
                continue;
            };
            for channel in channels.iter() {
                let orig = *st
                    .layer_before
                    .entry((channel, u.key))
                    .or_insert_with(|| Rgba16::from_linear(self.layer_value(channel, u.key)));
                let color = if channel == Channel::BaseColor {
                    brush.color
                } else {
                    self.settings.paint_material.value(channel)
                };
                out.push((channel, u.key, brush.mode.apply_on_layer(orig.to_linear(), color, k)));
            }
        }
        out
    }
}

/// The topmost paint layer (at any depth).
fn topmost_paint(layers: &[Layer]) -> Option<LayerId> {
    layers.iter().rev().find_map(|l| match &l.content {
        LayerContent::Paint(_) => Some(l.id()),
        LayerContent::Group(children) => topmost_paint(children),
        LayerContent::Fill(_) => None,
    })
}

/// The layer right below `id` in its group.
fn layer_below(stack: &LayerStack, id: LayerId) -> Result<LayerId, LayerError> {
    fn find(layers: &[Layer], id: LayerId) -> Option<Option<LayerId>> {
        for (i, l) in layers.iter().enumerate() {
            if l.id() == id {
                return Some(i.checked_sub(1).map(|b| layers[b].id()));
            }
            if let LayerContent::Group(children) = &l.content
                && let Some(found) = find(children, id)
            {
                return Some(found);
            }
        }
        None
    }
    match find(stack.layers(), id) {
        None => Err(LayerError::UnknownLayer { id: id.0 }),
        Some(None) => Err(LayerError::NothingBelow { id: id.0 }),
        Some(Some(below)) => Ok(below),
    }
}

impl BlendMode {
    /// A layer sample's new value (straight alpha) when a stamp of `color` covers it by `k`,
    /// from its value `orig` before the stroke: Normal mixes towards `color` with
    /// premultiplied alpha (on a transparent sample that is `color` at alpha `k`), Multiply
    /// multiplies the color by the color mixed from white and keeps the alpha, Erase (and
    /// Blur, Smudge) takes the alpha towards 0.
    pub fn apply_on_layer(self, orig: LinearRgba, color: LinearRgba, k: f64) -> LinearRgba {
        let [r, g, b, a] = orig.0;
        match self {
            Self::Normal => {
                let [cr, cg, cb, ca] = color.0;
                let alpha = (1.0 - k) * a + k * ca;
                if alpha <= 0.0 {
                    return LinearRgba::ZERO;
                }
                let mix = |o: f64, c: f64| ((1.0 - k) * a * o + k * ca * c) / alpha;
                LinearRgba::new(mix(r, cr), mix(g, cg), mix(b, cb), alpha)
            }
            Self::Multiply => {
                let m = LinearRgba::new(1.0, 1.0, 1.0, 1.0).lerp(color, k);
                LinearRgba::new(r * m.0[0], g * m.0[1], b * m.0[2], a)
            }
            Self::Erase | Self::Blur | Self::Smudge => LinearRgba::new(r, g, b, a * (1.0 - k)),
        }
    }
}

/// What the mask view shows of one layer's mask: its weight where never painted, and the
/// faces it was painted on (where it can differ from that).
struct MaskView {
    unpainted: f64,
    painted: Vec<u32>,
}

impl MaskView {
    /// The view of layer `id`'s mask in `stack` (weight 1 everywhere without one).
    fn of(stack: &LayerStack, id: LayerId, mesh: &crate::mesh::Mesh) -> Self {
        match stack.layer(id).ok().and_then(|l| l.mask.as_ref()).filter(|m| m.enabled) {
            Some(mask) => Self { unpainted: mask.unpainted_weight(), painted: mask.samples.touched_faces(mesh) },
            None => Self { unpainted: 1.0, painted: Vec::new() },
        }
    }

    /// Adds to `faces` the faces where the view `after` can differ from `self`: every face
    /// when the unpainted weight changed, else the faces painted in either.
    fn changed_faces(&self, after: &Self, mesh: &crate::mesh::Mesh, faces: &mut Vec<u32>) {
        #[expect(clippy::float_cmp, reason = "an exact change of the stored weight")]
        if self.unpainted != after.unpainted {
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            faces.extend(0..mesh.face_count() as u32);
        } else {
            faces.extend_from_slice(&self.painted);
            faces.extend_from_slice(&after.painted);
        }
    }
}
