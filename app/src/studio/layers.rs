//! The layer stack as the app drives it: one [`LayerAction`] per button, slider release or
//! menu choice, each one undo step on the canvas (the core's layer operations), and the GPU
//! work it leaves.

use meshcolors::layers::{Channel, LayerBlend, LayerContent, LayerId, Mask, Material};

use super::Studio;

/// What the layer panel asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum LayerAction {
    /// A new empty paint layer above the active one (turning layers on first: the document's
    /// colors become the "Background" layer).
    AddPaint,
    /// A new fill layer of the brush's material above the active one, behind a black mask.
    AddFill,
    /// A new empty group above the active layer.
    AddGroup,
    /// Paint on this layer from now on (a paint layer), or select it (any layer).
    Select(LayerId),
    /// Remove the layer.
    Remove(LayerId),
    /// Duplicate the layer.
    Duplicate(LayerId),
    /// Move the layer one place up (`true`) or down among its group's layers.
    Move(LayerId, bool),
    /// The first layer dragged onto the second in the list: onto a group, it goes on top of
    /// the group's layers; onto another layer, right above it (in its group).
    DropOn(LayerId, LayerId),
    /// Merge the layer into the one below it.
    MergeDown(LayerId),
    /// Flatten the stack into one layer.
    Flatten,
    /// Show or hide the layer.
    SetVisible(LayerId, bool),
    /// Set the layer's opacity.
    SetOpacity(LayerId, f64),
    /// Set the layer's blend mode.
    SetBlend(LayerId, LayerBlend),
    /// Rename the layer.
    Rename(LayerId, String),
    /// Turn one of the layer's channels on or off.
    SetChannel(LayerId, Channel, bool),
    /// Give the layer a white (`true`) or black mask.
    AddMask(LayerId, bool),
    /// Invert the layer's mask.
    InvertMask(LayerId),
    /// Bake the layer's mask into it.
    ApplyMask(LayerId),
    /// Remove the layer's mask.
    RemoveMask(LayerId),
}

impl Studio {
    /// Does `action` (one undo step) and keeps the panel's selection on a layer that exists.
    pub fn layer_action(&mut self, action: LayerAction) -> anyhow::Result<()> {
        if self.canvas.layers().is_none()
            && matches!(action, LayerAction::AddPaint | LayerAction::AddFill | LayerAction::AddGroup)
        {
            self.canvas.enable_layers()?;
            self.message =
                "layers on: the colors are now the Background layer (earlier steps can no longer be undone)".into();
        }
        let c = &mut self.canvas;
        let edit = match action {
            LayerAction::AddPaint => {
                let n = c.layers().map_or(0, |s| s.all_layers().len());
                let (edit, id) = c.add_paint_layer(&format!("Layer {n}"))?;
                self.selected_layer = Some(id);
                edit
            }
            LayerAction::AddFill => {
                let m = Material { base_color: super::srgb8_to_linear(self.brush.color), ..c.settings.paint_material };
                let (edit, id) = c.add_fill_layer("Fill", m, true)?;
                self.selected_layer = Some(id);
                edit
            }
            LayerAction::AddGroup => {
                let (edit, id) = c.add_group_layer("Group")?;
                self.selected_layer = Some(id);
                edit
            }
            LayerAction::Select(id) => {
                let layer = c.layers().map(|s| s.layer(id)).transpose()?;
                if layer.is_some_and(|l| matches!(l.content, LayerContent::Paint(_))) {
                    c.set_active_layer(id)?;
                }
                self.selected_layer = Some(id);
                return Ok(());
            }
            LayerAction::Remove(id) => c.remove_layer(id)?,
            LayerAction::Duplicate(id) => {
                let (edit, copy) = c.duplicate_layer(id)?;
                self.selected_layer = Some(copy);
                edit
            }
            LayerAction::Move(id, up) => {
                let (parent, index, count) =
                    c.layers().ok_or_else(|| anyhow::anyhow!("layers are off"))?.position(id)?;
                let to = if up { (index + 1).min(count - 1) } else { index.saturating_sub(1) };
                if to == index {
                    return Ok(());
                }
                c.move_layer(id, parent, to)?
            }
            LayerAction::DropOn(id, target) => {
                if id == target {
                    return Ok(());
                }
                let stack = c.layers().ok_or_else(|| anyhow::anyhow!("layers are off"))?;
                let (parent, index) = if matches!(stack.layer(target)?.content, LayerContent::Group(_)) {
                    (Some(target), usize::MAX)
                } else {
                    // `move_layer` takes the layer out before it puts it back at `index`.
                    let (parent, t, _) = stack.position(target)?;
                    let (from, d, _) = stack.position(id)?;
                    (parent, if from == parent && d < t { t } else { t + 1 })
                };
                c.move_layer(id, parent, index)?
            }
            LayerAction::MergeDown(id) => {
                let (edit, merged) = c.merge_layer_down(id)?;
                self.selected_layer = Some(merged);
                edit
            }
            LayerAction::Flatten => c.flatten_layers()?,
            LayerAction::SetVisible(id, on) => c.change_layer(id, "show or hide layer", |l, _| {
                l.visible = on;
                Ok(())
            })?,
            LayerAction::SetOpacity(id, o) => c.change_layer(id, "layer opacity", |l, _| l.set_opacity(o))?,
            LayerAction::SetBlend(id, b) => c.change_layer(id, "layer blend mode", |l, _| {
                l.blend = b;
                Ok(())
            })?,
            LayerAction::Rename(id, name) => c.change_layer(id, "rename layer", |l, _| {
                l.name = name;
                Ok(())
            })?,
            LayerAction::SetChannel(id, ch, on) => c.change_layer(id, "layer channels", |l, _| {
                l.channels = l.channels.with(ch, on);
                Ok(())
            })?,
            LayerAction::AddMask(id, white) => c.change_layer(id, "add mask", |l, _| {
                l.mask = Some(if white { Mask::white() } else { Mask::black() });
                Ok(())
            })?,
            LayerAction::InvertMask(id) => c.change_layer(id, "invert mask", |l, _| {
                if let Some(m) = &mut l.mask {
                    m.inverted = !m.inverted;
                }
                Ok(())
            })?,
            LayerAction::ApplyMask(id) => c.change_layer(id, "apply mask", |l, doc| {
                l.apply_mask(doc)?;
                Ok(())
            })?,
            LayerAction::RemoveMask(id) => c.change_layer(id, "remove mask", |l, _| {
                l.mask = None;
                Ok(())
            })?,
        };
        self.push(edit);
        if let Some(stack) = self.canvas.layers()
            && self.selected_layer.is_none_or(|id| stack.layer(id).is_err())
        {
            self.selected_layer = self.canvas.active_layer();
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn studio() -> Studio {
        let colors = meshcolors::MeshColors::new(
            std::sync::Arc::new(meshcolors::procedural::icosphere(3)),
            meshcolors::Resolution::from_log2(2).expect("r"),
            meshcolors::LinearRgba::new(0.2, 0.4, 0.6, 1.0),
        )
        .expect("colors");
        Studio::with_canvas(
            Studio::prepare_canvas(colors).expect("canvas"),
            "sphere",
            meshcolors::atlas::AtlasLimits::default(),
        )
        .expect("studio")
    }

    fn samples(s: &Studio) -> Vec<meshcolors::LinearRgba> {
        let mut out = Vec::new();
        let colors = s.canvas.colors();
        colors.for_each_key(|k| out.push(colors.get(k).expect("key")));
        out
    }

    /// A stroke on a second layer shows; hiding the layer gives the colors back; undo of
    /// the hide shows it again; the actions leave the GPU work for the viewport.
    #[test]
    fn a_second_layer_is_painted_hidden_and_shown_again() {
        let mut s = studio();
        s.canvas.settings.adaptive_cap = None;
        let before = samples(&s);
        s.layer_action(LayerAction::AddPaint).expect("add");
        let top = s.canvas.active_layer().expect("active");
        assert_eq!(s.selected_layer, Some(top));
        assert_eq!(s.canvas.layers().expect("layers").layers().len(), 2);
        let p = meshcolors::DVec3::new(0.0, 0.0, 3.0);
        let hit = s.canvas.pick(&meshcolors::paint::Ray { origin: p, direction: -p }).expect("a hit");
        s.canvas
            .begin_stroke(meshcolors::paint::Brush { radius: 0.4, ..meshcolors::paint::Brush::default() }, 0.0)
            .expect("stroke");
        let edit = s.canvas.stroke_to(hit.position, s.canvas.surface_normal(hit.face, hit.bary), 1.0).expect("stamp");
        s.push(edit);
        s.canvas.end_stroke().expect("end");
        let painted = samples(&s);
        assert_ne!(painted, before);
        let _ = s.take_gpu_work();
        s.layer_action(LayerAction::SetVisible(top, false)).expect("hide");
        assert_eq!(samples(&s), before, "hidden, the top layer shows nothing");
        assert!(!s.take_gpu_work().changes.is_empty(), "the viewport hears of it");
        assert!(s.undo().expect("undo"));
        assert_eq!(samples(&s), painted);
        s.layer_action(LayerAction::Move(top, false)).expect("move down");
        assert_eq!(s.canvas.layers().expect("layers").position(top).expect("position").1, 0);
        // Dragged onto the background (now above it), the layer goes back on top; onto a
        // group, into it; onto itself, nowhere.
        let background = s.canvas.layers().expect("layers").layers()[1].id();
        s.layer_action(LayerAction::DropOn(top, background)).expect("drop");
        assert_eq!(s.canvas.layers().expect("layers").position(top).expect("position"), (None, 1, 2));
        s.layer_action(LayerAction::DropOn(top, top)).expect("drop on itself");
        assert_eq!(s.canvas.layers().expect("layers").position(top).expect("position"), (None, 1, 2));
        s.layer_action(LayerAction::AddGroup).expect("group");
        let group = s.selected_layer.expect("the new group");
        s.layer_action(LayerAction::DropOn(top, group)).expect("into the group");
        assert_eq!(s.canvas.layers().expect("layers").position(top).expect("position"), (Some(group), 0, 1));
        assert!(s.layer_action(LayerAction::DropOn(group, top)).is_err(), "a group cannot go into itself");
        s.layer_action(LayerAction::DropOn(top, background)).expect("out of the group");
        assert_eq!(s.canvas.layers().expect("layers").position(top).expect("position").0, None);
        s.layer_action(LayerAction::SetBlend(top, LayerBlend::Multiply)).expect("blend");
        s.layer_action(LayerAction::Remove(top)).expect("remove");
        assert_eq!(samples(&s), before);
        assert!(s.layer_action(LayerAction::SetOpacity(s.canvas.active_layer().expect("active"), 2.0)).is_err());
    }

    /// The mask view carries the selected layer's mask in the planes, follows the selection,
    /// and other views carry none (nor planes, for the base color view).
    #[test]
    fn the_mask_view_shows_the_selected_layers_mask() {
        use meshcolors::layers::Plane;
        use meshcolors_render::{ChannelView, ViewMode};
        let mut s = studio();
        s.layer_action(LayerAction::AddPaint).expect("add");
        let top = s.selected_layer.expect("selected");
        s.layer_action(LayerAction::AddMask(top, false)).expect("black mask");
        s.view.view = ViewMode::Channel(ChannelView::Mask);
        s.follow_view();
        assert!(!s.take_gpu_work().changes.is_empty(), "the planes go to the viewport");
        let alpha = |s: &Studio| {
            let planes = s.canvas.material_planes().expect("planes kept");
            planes.chain(Plane::Material).base().vertex_samples()[0].0[3]
        };
        assert_eq!((s.canvas.shown_mask(), alpha(&s)), (Some(top), 0), "the black mask shows black");
        let background = s.canvas.layers().expect("layers").layers()[0].id();
        assert_ne!(background, top);
        s.selected_layer = Some(background);
        s.follow_view();
        assert_eq!((s.canvas.shown_mask(), alpha(&s)), (Some(background), u16::MAX), "no mask: white");
        s.view.view = ViewMode::Channel(ChannelView::Roughness);
        s.follow_view();
        assert_eq!(s.canvas.shown_mask(), None);
        s.view.view = ViewMode::Color;
        s.follow_view();
        assert!(s.canvas.material_planes().is_none(), "the base color view keeps no planes");
    }
}
