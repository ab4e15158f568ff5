//! The layer panel: the stack top to bottom (groups indented), each row with its visibility;
//! buttons to add, duplicate, move, merge and remove; the selected layer's name, blend mode,
//! opacity, channels and mask; and the material the brush paints on layers.

use meshcolors::layers::{Channel, LayerBlend, LayerContent, LayerId, LayerStack};
use meshcolors_render::{ChannelView, ViewMode};

use super::EguiApp;
use crate::studio::LayerAction;

/// One row of the list: a layer, its depth in groups.
struct Row {
    id: LayerId,
    depth: usize,
    name: String,
    visible: bool,
    kind: &'static str,
}

fn rows(stack: &LayerStack) -> Vec<Row> {
    fn walk(layers: &[meshcolors::layers::Layer], depth: usize, out: &mut Vec<Row>) {
        for l in layers.iter().rev() {
            let kind = match &l.content {
                LayerContent::Paint(_) => "paint",
                LayerContent::Fill(_) => "fill",
                LayerContent::Group(_) => "group",
            };
            out.push(Row { id: l.id(), depth, name: l.name.clone(), visible: l.visible, kind });
            if let LayerContent::Group(children) = &l.content {
                walk(children, depth + 1, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(stack.layers(), 0, &mut out);
    out
}

impl EguiApp {
    /// The layer panel (see the module's documentation).
    pub(super) fn layers_panel(&mut self, ui: &mut egui::Ui) {
        let Some(studio) = &mut self.studio else { return };
        let mut action = None;
        egui::CollapsingHeader::new("Layers").default_open(true).show(ui, |ui| {
            let Some(stack) = studio.canvas.layers() else {
                ui.label("One layer: the document's colors.");
                if ui
                    .button("+ Add layer")
                    .on_hover_text("turns layers on: the colors become the Background layer")
                    .clicked()
                {
                    action = Some(LayerAction::AddPaint);
                }
                return;
            };
            let active = studio.canvas.active_layer();
            let selected = studio.selected_layer;
            egui::ScrollArea::vertical().max_height(200.0).id_salt("layers").show(ui, |ui| {
                for row in rows(stack) {
                    ui.horizontal(|ui| {
                        ui.add_space(12.0 * row.depth as f32);
                        let mut visible = row.visible;
                        if ui.checkbox(&mut visible, "").on_hover_text("show or hide").changed() {
                            action = Some(LayerAction::SetVisible(row.id, visible));
                        }
                        let brush = if Some(row.id) == active { " (brush)" } else { "" };
                        let text = format!("{}{brush}", row.name);
                        // Drag a row onto another to move the layer there (onto a group: into it).
                        let source = ui.dnd_drag_source(egui::Id::unique(("layer row", row.id.0)), row.id, |ui| {
                            ui.selectable_label(Some(row.id) == selected, text)
                                .on_hover_text(format!("{}; drag onto another layer to move it there", row.kind))
                        });
                        if source.inner.clicked() {
                            action = Some(LayerAction::Select(row.id));
                        }
                        let target = source.response.union(source.inner);
                        if target.dnd_hover_payload::<LayerId>().is_some_and(|d| *d != row.id) {
                            let stroke = ui.visuals().selection.stroke;
                            ui.painter().hline(target.rect.x_range(), target.rect.top(), stroke);
                        }
                        if let Some(dragged) = target.dnd_release_payload::<LayerId>() {
                            action = Some(LayerAction::DropOn(*dragged, row.id));
                        }
                    });
                }
            });
            ui.horizontal_wrapped(|ui| {
                if ui.button("+ Paint").on_hover_text("a new paint layer above the active one").clicked() {
                    action = Some(LayerAction::AddPaint);
                }
                if ui.button("+ Fill").on_hover_text("the brush's material, behind a black mask").clicked() {
                    action = Some(LayerAction::AddFill);
                }
                if ui.button("+ Group").clicked() {
                    action = Some(LayerAction::AddGroup);
                }
                if ui.button("Flatten").clicked() {
                    action = Some(LayerAction::Flatten);
                }
            });
            let Some(id) = selected.filter(|&id| stack.layer(id).is_ok()) else { return };
            let layer = stack.layer(id).expect("checked");
            ui.horizontal_wrapped(|ui| {
                if ui.button("Up").on_hover_text("move up").clicked() {
                    action = Some(LayerAction::Move(id, true));
                }
                if ui.button("Down").on_hover_text("move down").clicked() {
                    action = Some(LayerAction::Move(id, false));
                }
                if ui.button("Duplicate").clicked() {
                    action = Some(LayerAction::Duplicate(id));
                }
                if ui.button("Merge down").clicked() {
                    action = Some(LayerAction::MergeDown(id));
                }
                if ui.button("Remove").on_hover_text("remove the layer").clicked() {
                    action = Some(LayerAction::Remove(id));
                }
            });
            let mut name = layer.name.clone();
            let r = ui.add(egui::TextEdit::singleline(&mut name).desired_width(160.0));
            if r.lost_focus() && name != layer.name {
                action = Some(LayerAction::Rename(id, name));
            }
            let mut blend = layer.blend;
            egui::ComboBox::from_label("blend").selected_text(blend.name()).show_ui(ui, |ui| {
                for b in LayerBlend::ALL {
                    ui.selectable_value(&mut blend, b, b.name());
                }
            });
            if blend != layer.blend {
                action = Some(LayerAction::SetBlend(id, blend));
            }
            // The opacity is one undo step when the slider is let go.
            let mut opacity = self.layer_opacity_drag.filter(|(d, _)| *d == id).map_or(layer.opacity(), |(_, o)| o);
            let r = ui.add(egui::Slider::new(&mut opacity, 0.0..=1.0).text("opacity"));
            if r.dragged() {
                self.layer_opacity_drag = Some((id, opacity));
            } else if r.drag_stopped() || (r.changed() && !r.dragged()) {
                self.layer_opacity_drag = None;
                action = Some(LayerAction::SetOpacity(id, opacity));
            }
            ui.horizontal_wrapped(|ui| {
                for ch in Channel::ALL {
                    let mut on = layer.channels.contains(ch);
                    if ui.checkbox(&mut on, ch.name()).changed() {
                        action = Some(LayerAction::SetChannel(id, ch, on));
                    }
                }
            });
            let mut paint_mask = studio.canvas.settings.paint_mask == Some(id);
            let mut mask_value = studio.canvas.settings.mask_value;
            let has_mask = layer.mask.is_some();
            ui.horizontal_wrapped(|ui| match &layer.mask {
                None => {
                    if ui.button("Mask: white").on_hover_text("a mask that shows the layer").clicked() {
                        action = Some(LayerAction::AddMask(id, true));
                    }
                    if ui.button("Mask: black").on_hover_text("a mask that hides the layer").clicked() {
                        action = Some(LayerAction::AddMask(id, false));
                    }
                }
                Some(m) => {
                    ui.label(if m.inverted { "mask (inverted)" } else { "mask" });
                    if ui.button("Invert").clicked() {
                        action = Some(LayerAction::InvertMask(id));
                    }
                    if ui.button("Apply").on_hover_text("bake the mask into the layer").clicked() {
                        action = Some(LayerAction::ApplyMask(id));
                    }
                    if ui.button("Remove").clicked() {
                        action = Some(LayerAction::RemoveMask(id));
                    }
                    ui.checkbox(&mut paint_mask, "paint it").on_hover_text(
                        "strokes paint this mask instead of the layer's channels: white shows the layer, black hides it",
                    );
                    let mask_view = ViewMode::Channel(ChannelView::Mask);
                    let mut view_it = studio.view.view == mask_view;
                    if ui
                        .checkbox(&mut view_it, "view it")
                        .on_hover_text("show this mask as a gray, unlit (the channel view \"mask\")")
                        .changed()
                    {
                        studio.view.view = if view_it { mask_view } else { ViewMode::Color };
                    }
                    if paint_mask {
                        ui.add(egui::Slider::new(&mut mask_value, 0.0..=1.0).text("gray"))
                            .on_hover_text("the gray the brush paints on the mask (erase: back to the mask's start)");
                    }
                }
            });
            let settings = &mut studio.canvas.settings;
            // The mask strokes paint belongs to the selected layer: choosing another stops it.
            if paint_mask && has_mask {
                settings.paint_mask = Some(id);
                settings.mask_value = mask_value;
            } else if settings.paint_mask.is_some() {
                settings.paint_mask = None;
            }
            ui.separator();
            ui.label("The brush paints on the layer marked (brush), on:");
            let settings = &mut studio.canvas.settings;
            ui.horizontal_wrapped(|ui| {
                for ch in Channel::ALL {
                    let mut on = settings.paint_channels.contains(ch);
                    if ui.checkbox(&mut on, ch.name()).changed() {
                        settings.paint_channels = settings.paint_channels.with(ch, on);
                    }
                }
            });
            let m = &mut settings.paint_material;
            ui.add(egui::Slider::new(&mut m.roughness, 0.0..=1.0).text("roughness"));
            ui.add(egui::Slider::new(&mut m.metallic, 0.0..=1.0).text("metallic"));
            ui.add(egui::Slider::new(&mut m.height, 0.0..=1.0).text("height"));
            let mut emissive = [m.emissive[0] as f32, m.emissive[1] as f32, m.emissive[2] as f32];
            ui.horizontal(|ui| {
                if ui.color_edit_button_rgb(&mut emissive).changed() {
                    m.emissive = emissive.map(f64::from);
                }
                ui.label("emissive (linear)");
            });
        });
        if let Some(a) = action {
            let r = studio.layer_action(a);
            self.report(r);
        }
    }
}
