//! The central view: navigation and painting input, the keyboard shortcuts, the brush cursor
//! and the paint callback that draws the mesh.

use crate::studio::Tool;
use egui::{Color32, Key, Modifiers, PointerButton, Pos2, Sense, Stroke};
use glam::{Vec2, Vec3};
use meshcolors_render::{RenderSettings, ViewMode};

use super::EguiApp;

impl EguiApp {
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
        let Some(studio) = &mut self.studio else { return };
        // Redo first: egui matches Ctrl + Z logically, ignoring an extra Shift, so the undo
        // shortcut would also take Ctrl + Shift + Z.
        let (redo, redo_y, undo) = ctx.input_mut(|i| {
            (
                i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z),
                i.consume_key(Modifiers::COMMAND, Key::Y),
                i.consume_key(Modifiers::COMMAND, Key::Z),
            )
        });
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let pressed = |k| ctx.input(|i| i.key_pressed(k) && i.modifiers.is_none());
        for (tool, key) in Tool::ALL.iter().zip([Key::B, Key::E, Key::R, Key::S, Key::G, Key::I]) {
            if pressed(key) {
                studio.tool = *tool;
            }
        }
        if pressed(Key::F) {
            studio.camera.frame();
        }
        if pressed(Key::W) {
            studio.view.wireframe = !studio.view.wireframe;
        }
        if pressed(Key::H) {
            studio.view.view = if studio.view.view == ViewMode::ResolutionHeatMap {
                ViewMode::Color
            } else {
                ViewMode::ResolutionHeatMap
            };
        }
        if pressed(Key::OpenBracket) {
            studio.brush.radius_px = (studio.brush.radius_px / 1.2).max(1.0);
        }
        if pressed(Key::CloseBracket) {
            studio.brush.radius_px = (studio.brush.radius_px * 1.2).min(500.0);
        }
        if pressed(Key::F1) {
            self.show_help = !self.show_help;
        }
        let result = if redo || redo_y {
            studio.redo().map(|_| ())
        } else if undo {
            studio.undo().map(|_| ())
        } else {
            Ok(())
        };
        self.report(result);
    }

    pub(super) fn viewport(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        self.viewport_rect = rect;
        let Some(studio) = &mut self.studio else { return };
        let ppp = ui.ctx().pixels_per_point();
        let height = rect.height().max(1.0);
        let aspect = rect.width().max(1.0) / height;
        let to_ndc = |p: Pos2| {
            Vec2::new((p.x - rect.left()) / rect.width() * 2.0 - 1.0, 1.0 - (p.y - rect.top()) / rect.height() * 2.0)
        };
        let (modifiers, delta, scroll, primary_down, middle, secondary, pressure) = ui.input(|i| {
            (
                i.modifiers,
                i.pointer.delta(),
                i.smooth_scroll_delta.y,
                i.pointer.button_down(PointerButton::Primary),
                i.pointer.button_down(PointerButton::Middle),
                i.pointer.button_down(PointerButton::Secondary),
                i.multi_touch().map_or(1.0, |t| t.force.clamp(0.05, 1.0)),
            )
        });
        let d = Vec2::new(delta.x, delta.y);
        // Navigation: Blender's middle-button conventions, and Alt + buttons.
        let nav = response.hovered() || response.dragged();
        if nav {
            if (middle && !modifiers.shift && !modifiers.alt) || (primary_down && modifiers.alt) {
                studio.camera.orbit(d);
            } else if (middle && (modifiers.shift || modifiers.alt)) || (secondary && modifiers.shift) {
                studio.camera.pan(d, height);
            } else if secondary && modifiers.alt {
                studio.camera.zoom((d.y * 0.01).exp());
            }
            if scroll != 0.0 {
                studio.camera.zoom((-scroll * 0.002).exp());
            }
            if let Some(t) = ui.input(egui::InputState::multi_touch)
                && t.num_touches >= 2
            {
                studio.camera.zoom(1.0 / t.zoom_delta.max(1e-3));
                studio.camera.pan(Vec2::new(t.translation_delta.x, t.translation_delta.y), height);
            }
        }
        // The page's pointer samples since the last frame (pressure, coalesced moves).
        // The CPU side of a pointer move: from here (input read) to the atlas upload submitted.
        let input_started = web_time::Instant::now();
        let revision_before = studio.revision();
        // Painting with the primary button (not while navigating with Alt).
        let painting = !modifiers.alt
            && ui.input(|i| i.multi_touch().is_none_or(|t| t.num_touches < 2))
            && studio.optimise_progress().is_none();
        let mut result = Ok(());
        if self.pen.active() {
            // In the browser the page forwards every pointer sample (app/src/pen.rs): strokes
            // follow them exactly, from the press point on, through the coalesced samples of
            // fast moves, each with its own pressure.
            let over_viewport = response.contains_pointer();
            // Every stroked sample costs an atlas update: after a slow frame (more than 4
            // samples waiting) only the newest move is stroked, as egui's own pointer would.
            let samples = self.pen.drain();
            let busy = samples.len() > 4;
            let newest_down = samples.iter().rposition(|s| s.down);
            for (i, s) in samples.into_iter().enumerate() {
                let p = to_ndc(Pos2::new(s.pos[0], s.pos[1]));
                if s.down && !self.pen_pressing {
                    if painting && over_viewport {
                        self.pen_pressing = true;
                        result = if modifiers.shift && studio.can_draw_line() {
                            result.and_then(|()| studio.line_to(p, aspect, height, s.stroke_pressure()))
                        } else {
                            result.and_then(|()| studio.press(p, aspect, height, s.stroke_pressure()))
                        };
                    }
                } else if s.down {
                    if studio.is_stroking() && (!busy || Some(i) == newest_down) {
                        result = result.and_then(|()| studio.drag(p, aspect, s.stroke_pressure()));
                    }
                } else if self.pen_pressing {
                    self.pen_pressing = false;
                    result = result.and_then(|()| studio.release());
                }
            }
            // The button went up where the page saw no pointerup (outside the canvas).
            if self.pen_pressing && !primary_down {
                self.pen_pressing = false;
                result = result.and_then(|()| studio.release());
            }
        } else if painting {
            if response.drag_started_by(PointerButton::Primary) || response.clicked_by(PointerButton::Primary) {
                // egui reports a drag once the pointer has moved a few pixels: the stroke
                // starts where the button went down and continues to where it is now.
                let origin = ui.input(|i| i.pointer.press_origin());
                if let Some(p) = origin.or_else(|| response.interact_pointer_pos()) {
                    result = if modifiers.shift && studio.can_draw_line() {
                        studio.line_to(to_ndc(p), aspect, height, pressure)
                    } else {
                        studio.press(to_ndc(p), aspect, height, pressure)
                    };
                }
                if response.drag_started_by(PointerButton::Primary)
                    && studio.is_stroking()
                    && let Some(p) = response.interact_pointer_pos()
                {
                    result = result.and_then(|()| studio.drag(to_ndc(p), aspect, pressure));
                }
            } else if response.dragged_by(PointerButton::Primary)
                && studio.is_stroking()
                && let Some(p) = response.interact_pointer_pos()
            {
                result = studio.drag(to_ndc(p), aspect, pressure);
            }
        }
        if !self.pen.active() && (response.drag_stopped() || response.clicked()) && studio.is_stroking() {
            result = result.and(studio.release());
        }
        if let Err(e) = result {
            log::error!("{e:#}");
            studio.message = format!("{e:#}");
        }
        // Upload what the edits changed, then draw.
        let upload_started = web_time::Instant::now();
        if let Some(synced) = crate::viewport::sync(frame, studio) {
            match synced {
                Ok(bytes) => self.gpu_atlas_bytes = bytes,
                Err(e) => {
                    log::error!("{e:#}");
                    studio.message = format!("{e:#}");
                }
            }
            if studio.is_stroking() && studio.revision() != revision_before {
                self.stroke_latency.record(input_started.elapsed().as_secs_f64() * 1e3);
                self.upload_latency.record(upload_started.elapsed().as_secs_f64() * 1e3);
            }
        }
        let settings = RenderSettings {
            filter: studio.view.filter,
            view: studio.view.view,
            wireframe: studio.view.wireframe,
            lighting: studio.view.lighting,
            ..RenderSettings::default()
        };
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "pixel sizes")]
        let size = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
        let camera = studio.camera.camera();
        crate::viewport::paint(ui, rect, camera, settings, size);
        self.drawn = true;
        // The brush cursor: a circle on the surface with the brush's radius, and its hard core.
        self.cursor = response.hover_pos().and_then(|p| studio.cursor(to_ndc(p), aspect, height));
        if let Some((center, normal, radius)) = self.cursor
            && matches!(studio.tool, Tool::Paint | Tool::Erase | Tool::Blur | Tool::Smudge)
        {
            let vp = camera.view_proj(aspect);
            let tangent = normal.any_orthonormal_vector();
            let bitangent = normal.cross(tangent);
            let project = |q: Vec3| {
                let c = vp.project_point3(q);
                Pos2::new(
                    rect.left() + (c.x + 1.0) * 0.5 * rect.width(),
                    rect.top() + (1.0 - c.y) * 0.5 * rect.height(),
                )
            };
            for (scale, color) in [(1.0, Color32::WHITE), (studio.brush.hardness, Color32::from_white_alpha(110))] {
                if scale <= 0.01 {
                    continue;
                }
                let points: Vec<Pos2> = (0..=48)
                    .map(|i| {
                        let a = std::f32::consts::TAU * i as f32 / 48.0;
                        project(center + (tangent * a.cos() + bitangent * a.sin()) * radius * scale)
                    })
                    .collect();
                ui.painter().add(egui::Shape::line(points, Stroke::new(1.2, color)));
            }
        }
        // Reactive: egui repaints on input; only a stroke in progress asks for more frames
        // (the stabiliser's brush keeps moving toward the pointer).
        if studio.is_stroking() {
            ui.ctx().request_repaint();
        }
    }
}
