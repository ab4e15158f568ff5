//! The studio's panels and bars: tools and brush, resolution, history, the status bar, the
//! job in progress and the file bar.

use crate::studio::Tool;
use egui::{Color32, Key, Modifiers, Sense, Vec2 as EVec2};
use meshcolors::paint::BlendMode;
use meshcolors_render::{ChannelView, FilterMode, Shading, ViewMode};

use super::{EguiApp, blend_name};

impl EguiApp {
    pub(super) fn tool_panel(&mut self, ui: &mut egui::Ui) {
        let Some(studio) = &mut self.studio else { return };
        ui.heading("Tools");
        ui.horizontal_wrapped(|ui| {
            for tool in Tool::ALL {
                ui.selectable_value(&mut studio.tool, tool, tool.name())
                    .on_hover_text(format!("shortcut {}", tool.key()));
            }
        });
        ui.separator();
        ui.heading("Brush");
        let b = &mut studio.brush;
        egui::ComboBox::from_label("blend")
            .selected_text(blend_name(b.blend))
            .show_ui(ui, |ui| {
                for mode in [BlendMode::Normal, BlendMode::Multiply] {
                    ui.selectable_value(&mut b.blend, mode, blend_name(mode));
                }
            })
            .response
            .on_hover_text("how the paint tool's color combines with the surface");
        ui.add(egui::Slider::new(&mut b.radius_px, 1.0..=300.0).logarithmic(true).text("radius (px)"))
            .on_hover_text("brush radius in screen pixels where it touches ([ and ])");
        ui.add(egui::Slider::new(&mut b.hardness, 0.0..=1.0).text("hardness"))
            .on_hover_text("the share of the radius painted at full strength");
        ui.add(egui::Slider::new(&mut b.opacity, 0.0..=1.0).text("opacity"))
            .on_hover_text("the most one stroke changes the surface");
        ui.add(egui::Slider::new(&mut b.flow, 0.0..=1.0).text("flow"))
            .on_hover_text("how much of the way to the opacity one stamp goes");
        ui.add(egui::Slider::new(&mut b.spacing, 0.02..=2.0).logarithmic(true).text("spacing"))
            .on_hover_text("distance between stamps, in radii");
        ui.add(egui::Slider::new(&mut b.stabilizer_px, 0.0..=200.0).text("stabiliser (px)"))
            .on_hover_text("lazy mouse: the brush trails the pointer by this many pixels");
        ui.checkbox(&mut b.pressure_size, "pressure: size").on_hover_text("pen pressure scales the brush radius");
        ui.checkbox(&mut b.pressure_opacity, "pressure: opacity").on_hover_text("pen pressure scales the opacity");
        ui.add(egui::Slider::new(&mut b.pressure_gamma, 0.25..=4.0).logarithmic(true).text("pressure curve"))
            .on_hover_text("pressure^curve: below 1 light strokes count more, above 1 less");
        ui.checkbox(&mut b.front_only, "front faces only").on_hover_text("paint only surfaces facing the view");
        // Always there (enabled with Fill), so that choosing a tool never moves the controls.
        ui.add_enabled(
            studio.tool == Tool::Fill,
            egui::Slider::new(&mut b.fill_tolerance, 0.0..=1.0).text("fill tolerance"),
        );
        ui.separator();
        ui.heading("Color");
        ui.horizontal(|ui| {
            let mut c = studio.brush.color;
            if ui.color_edit_button_srgb(&mut c).changed() {
                studio.brush.color = c;
            }
            if ui.button("eyedropper").clicked() {
                studio.tool = Tool::Eyedropper;
            }
        });
        ui.horizontal_wrapped(|ui| {
            let recent = studio.recent_colors.clone();
            for c in recent {
                let (rect, resp) = ui.allocate_exact_size(EVec2::splat(18.0), Sense::click());
                ui.painter().rect_filled(rect, 3.0, Color32::from_rgb(c[0], c[1], c[2]));
                if resp.clicked() {
                    studio.set_color(c);
                }
            }
        });
        ui.separator();
        ui.heading("Symmetry");
        ui.horizontal(|ui| {
            ui.checkbox(&mut studio.symmetry[0], "X");
            ui.checkbox(&mut studio.symmetry[1], "Y");
            ui.checkbox(&mut studio.symmetry[2], "Z");
        });
        ui.separator();
        ui.horizontal(|ui| {
            if ui.button("Undo").clicked() {
                let r = studio.undo().map(|_| ());
                if let Err(e) = r {
                    studio.message = format!("{e:#}");
                }
            }
            if ui.button("Redo").clicked() {
                let r = studio.redo().map(|_| ());
                if let Err(e) = r {
                    studio.message = format!("{e:#}");
                }
            }
            if ui.button("Help").clicked() {
                self.show_help = true;
            }
        });
    }

    pub(super) fn resolution_panel(&mut self, ui: &mut egui::Ui) {
        let Some(studio) = &mut self.studio else { return };
        ui.heading("Resolution");
        let mut heat = studio.view.view == ViewMode::ResolutionHeatMap;
        if ui.checkbox(&mut heat, "heat map").changed() {
            studio.view.view = if heat { ViewMode::ResolutionHeatMap } else { ViewMode::Color };
        }
        let mut result = Ok(());
        ui.horizontal(|ui| {
            if ui.button("refine all x2").clicked() {
                result = studio.change_all_resolutions(true);
            }
            if ui.button("coarsen all /2").clicked() {
                result = studio.change_all_resolutions(false);
            }
        });
        ui.horizontal(|ui| {
            ui.add(egui::DragValue::new(&mut self.density).range(0.01..=1e5).speed(0.5).prefix("density "));
            if ui.button("apply").on_hover_text("samples per world unit").clicked() {
                result = studio.apply_texel_density(self.density);
            }
        });
        ui.horizontal(|ui| {
            ui.add(egui::DragValue::new(&mut self.optimise_error).range(0.0..=0.5).speed(0.0005).prefix("max error "));
            let optimising = studio.optimise_progress().is_some();
            let button = ui.add_enabled(!optimising, egui::Button::new("optimise"));
            if button
                .on_hover_text("lower every face's resolution where the colors stay within the max error")
                .clicked()
            {
                result = studio.begin_optimise(self.optimise_error);
            }
        });
        if let Err(e) = result {
            log::error!("{e:#}");
            studio.message = format!("{e:#}");
        }
        let s = studio.stats();
        #[expect(clippy::cast_precision_loss, reason = "sizes in MiB")]
        ui.label(format!(
            "samples: {} ({:.2} MiB)\natlas: {:.2} MiB",
            s.samples,
            s.sample_bytes as f64 / 1_048_576.0,
            s.atlas_bytes as f64 / 1_048_576.0
        ));
        ui.separator();
        ui.heading("View");
        egui::ComboBox::from_label("filter").selected_text(studio.view.filter.name()).show_ui(ui, |ui| {
            for f in FilterMode::ALL {
                ui.selectable_value(&mut studio.view.filter, f, f.name());
            }
        });
        ui.checkbox(&mut studio.view.lighting, "lighting");
        let shading_name = |s: Shading| match s {
            Shading::Headlight => "headlight",
            Shading::Pbr => "material (PBR)",
        };
        egui::ComboBox::from_label("shading")
            .selected_text(shading_name(studio.view.shading))
            .show_ui(ui, |ui| {
                for s in [Shading::Headlight, Shading::Pbr] {
                    ui.selectable_value(&mut studio.view.shading, s, shading_name(s));
                }
            })
            .response
            .on_hover_text("headlight: the colors, softly lit; material: glTF metallic-roughness with every channel");
        let shown = match studio.view.view {
            ViewMode::Channel(c) => c.name(),
            _ => "base color",
        };
        egui::ComboBox::from_label("channel")
            .selected_text(shown)
            .show_ui(ui, |ui| {
                if ui.selectable_label(!matches!(studio.view.view, ViewMode::Channel(_)), "base color").clicked() {
                    studio.view.view = ViewMode::Color;
                }
                for c in ChannelView::ALL {
                    ui.selectable_value(&mut studio.view.view, ViewMode::Channel(c), c.name());
                }
            })
            .response
            .on_hover_text("show one material channel, unlit (normal: with the height's bumps)");
        ui.checkbox(&mut studio.view.wireframe, "wireframe");
        let mut mips = studio.view.view == ViewMode::MipLevel;
        if ui.checkbox(&mut mips, "mip level").changed() {
            studio.view.view = if mips { ViewMode::MipLevel } else { ViewMode::Color };
        }
    }

    /// The undo history: every step kept, the current one marked; a click goes back (or
    /// forward) to just after that step.
    pub(super) fn history_panel(&mut self, ui: &mut egui::Ui) {
        let Some(studio) = &mut self.studio else { return };
        let (done, undone) = studio.history_steps();
        let mut target = None;
        egui::CollapsingHeader::new(format!("History ({} steps)", done.len() + undone.len())).default_open(true).show(
            ui,
            |ui| {
                egui::ScrollArea::vertical().max_height(180.0).id_salt("history").stick_to_bottom(true).show(
                    ui,
                    |ui| {
                        if ui
                            .selectable_label(done.is_empty(), "opened")
                            .on_hover_text("before the first step kept")
                            .clicked()
                        {
                            target = Some(0);
                        }
                        for (i, label) in done.iter().enumerate() {
                            if ui.selectable_label(i + 1 == done.len(), format!("{}. {label}", i + 1)).clicked() {
                                target = Some(i + 1);
                            }
                        }
                        for (i, label) in undone.iter().enumerate() {
                            let n = done.len() + i + 1;
                            let text = egui::RichText::new(format!("{n}. {label}")).weak();
                            if ui
                                .selectable_label(false, text)
                                .on_hover_text("undone: a click redoes up to here")
                                .clicked()
                            {
                                target = Some(n);
                            }
                        }
                    },
                );
            },
        );
        if let Some(n) = target {
            let r = studio.go_to_step(n);
            self.report(r);
        }
    }

    pub(super) fn status_bar(&self, ui: &mut egui::Ui) {
        let Some(studio) = &self.studio else { return };
        let s = studio.stats();
        #[expect(clippy::cast_precision_loss, reason = "sizes in MiB")]
        let mib = |b: u64| b as f64 / f64::from(1u32 << 20);
        ui.horizontal(|ui| {
            ui.label(format!(
                "{} · {} faces · {} samples ({:.2} MiB) · atlas {}×{}×{}, {} levels, {:.1} MiB on the GPU · {:.1} ms CPU/frame · undo {} redo {}",
                studio.name,
                s.faces,
                s.samples,
                mib(s.sample_bytes),
                s.atlas_size[0],
                s.atlas_size[1],
                s.atlas_size[2],
                s.levels,
                mib(self.gpu_atlas_bytes),
                self.frame_ms,
                s.undo,
                s.redo
            ));
            if s.layers > 0 {
                ui.separator();
                ui.label(format!("{} layers, {:.2} MiB", s.layers, mib(s.layer_bytes)));
            }
            if !studio.message.is_empty() {
                ui.separator();
                ui.label(&studio.message);
            }
        });
    }

    /// The running job's progress and its Cancel button (Escape), above the status bar.
    pub(super) fn job_panel(&mut self, ui: &mut egui::Ui) {
        let Some((job, _)) = &mut self.job else { return };
        let (stage, fraction) = job.progress();
        let mut cancel = ui.input_mut(|i| i.consume_key(Modifiers::NONE, Key::Escape));
        ui.horizontal(|ui| {
            ui.label(format!("{}: {stage}", job.kind.doing()));
            #[expect(clippy::cast_possible_truncation, reason = "a fraction")]
            ui.add(egui::ProgressBar::new(fraction as f32).desired_width(200.0).show_percentage());
            ui.label(format!("{:.0} s", job.started.elapsed().as_secs_f64()));
            cancel |= ui.button("Cancel").on_hover_text("Escape: stop it; the document stays as it is").clicked();
        });
        if cancel {
            job.cancel();
        }
        ui.ctx().request_repaint_after(std::time::Duration::from_millis(250));
    }

    pub(super) fn file_bar(&mut self, ui: &mut egui::Ui) {
        // Ctrl + Shift + E, as Substance 3D Painter's "Export textures".
        let export_key = ui.ctx().input_mut(|i| i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::E));
        let open_key = ui.ctx().input_mut(|i| i.consume_key(Modifiers::COMMAND, Key::O));
        #[cfg(not(target_arch = "wasm32"))]
        let save_as_key = ui.ctx().input_mut(|i| i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::S));
        // After Ctrl + Shift + S (consume_key ignores extra Shift).
        let save_key = ui.ctx().input_mut(|i| i.consume_key(Modifiers::COMMAND, Key::S));
        ui.horizontal(|ui| {
            if ui
                .button("Open…")
                .on_hover_text("Ctrl + O: a mesh (.ply .obj .gltf .glb) or a project; choose an .obj with its .mtl and textures, a .gltf with its .bin and images")
                .clicked()
                || open_key
            {
                self.choose_file_to_open(ui.ctx());
            }
            #[cfg(not(target_arch = "wasm32"))]
            self.recent_and_path(ui);
            if ui
                .button("Save project")
                .on_hover_text("Ctrl + S: the lossless project, <name>.meshcolor.glb (opens again here)")
                .clicked()
                || save_key
            {
                self.save();
            }
            #[cfg(not(target_arch = "wasm32"))]
            if ui.button("Save as…").on_hover_text("Ctrl + Shift + S: save the project under another name").clicked()
                || save_as_key
            {
                self.save_as();
            }
            ui.separator();
            if ui
                .button("Export glTF")
                .on_hover_text("Ctrl + Shift + E: a glTF with the texture atlas, for other apps and viewers")
                .clicked()
                || export_key
            {
                self.export();
            }
            egui::ComboBox::from_id_salt("export format").selected_text(self.files.export_format.name()).show_ui(
                ui,
                |ui| {
                    for f in crate::storage::ExportFormat::ALL {
                        ui.selectable_value(&mut self.files.export_format, f, f.name());
                    }
                },
            );
            ui.checkbox(&mut self.files.export_unlit, "unlit");
            ui.checkbox(&mut self.files.export_all_levels, "all levels as PNG");
            #[cfg(not(target_arch = "wasm32"))]
            {
                ui.separator();
                ui.add(
                    egui::DragValue::new(&mut self.files.autosave_minutes).range(0.0..=120.0).speed(0.1).suffix(" min"),
                )
                .on_hover_text("autosave interval (0: off)");
                ui.label("autosave");
            }
            if let Some(studio) = &self.studio
                && self.files.unsaved(studio)
            {
                ui.separator();
                ui.colored_label(Color32::from_rgb(230, 180, 80), "unsaved changes");
            }
        });
    }

    /// The desktop's part of the file bar: the recent files and the typed path.
    #[cfg(not(target_arch = "wasm32"))]
    fn recent_and_path(&mut self, ui: &mut egui::Ui) {
        let mut reopen = None;
        ui.add_enabled_ui(!self.files.recent.paths.is_empty(), |ui| {
            ui.menu_button("Recent", |ui| {
                for p in &self.files.recent.paths {
                    let name =
                        p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned());
                    if ui.button(name).on_hover_text(p.display().to_string()).clicked() {
                        reopen = Some(p.clone());
                        ui.close();
                    }
                }
            })
            .response
            .on_hover_text("files opened and saved lately");
        });
        if let Some(p) = reopen {
            if p.is_file() {
                self.open_path(&p);
            } else {
                let r = self.files.recent.remove(&p);
                self.report(
                    r.and(Err::<(), _>(anyhow::anyhow!("{} is gone (taken off the recent files)", p.display()))),
                );
            }
        }
        ui.label("File:");
        ui.add(
            egui::TextEdit::singleline(&mut self.files.path)
                .desired_width(260.0)
                .hint_text("path of a mesh or project"),
        )
        .on_hover_text("where Save project and Export write (beside this file)");
        if ui.button("Open path").on_hover_text("open the path typed here").clicked() {
            let path = std::path::PathBuf::from(self.files.path.trim());
            self.open_path(&path);
        }
    }
}
