//! The central view: navigation and painting input, the keyboard shortcuts, the brush cursor
//! and the paint callback that draws the mesh.

use egui::{Color32, Key, Modifiers, PointerButton, Pos2, Rect, Response, Sense, Stroke};
use glam::{Vec2, Vec3};
use meshcolors_render::{Camera, RenderSettings, ViewMode};

use crate::pen::PenInput;
use crate::studio::{Studio, Tool};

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
        // Photoshop's and Substance's: a new layer, and show or hide the selected one.
        let (new_layer, toggle_layer) = ctx.input_mut(|i| {
            (
                i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::N),
                i.consume_key(Modifiers::COMMAND, Key::Comma),
            )
        });
        if new_layer || toggle_layer {
            let action = if new_layer {
                Some(crate::studio::LayerAction::AddPaint)
            } else {
                studio.selected_layer.and_then(|id| {
                    let visible = studio.canvas.layers()?.layer(id).ok()?.visible;
                    Some(crate::studio::LayerAction::SetVisible(id, !visible))
                })
            };
            if let Some(a) = action {
                let r = studio.layer_action(a);
                self.report(r);
            }
            return;
        }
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

    /// The central view, one frame: navigation, painting input, the upload of what changed,
    /// the paint callback and the brush cursor.
    pub(super) fn viewport(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        self.viewport_rect = rect;
        let Some(studio) = &mut self.studio else { return };
        let view = ViewRect::new(rect);
        let input = PointerInput::read(ui);
        if response.hovered() || response.dragged() {
            navigate(studio, ui, &input, view.height);
        }
        // The CPU side of a pointer move: from here (input read) to the atlas upload submitted.
        let input_started = web_time::Instant::now();
        let revision_before = studio.revision();
        // Painting with the primary button (not while navigating with Alt).
        let painting = !input.modifiers.alt
            && ui.input(|i| i.multi_touch().is_none_or(|t| t.num_touches < 2))
            && studio.optimise_progress().is_none();
        let mut result = if self.pen.active() {
            pen_strokes(studio, &mut self.pen, &mut self.pen_pressing, &response, &view, &input, painting)
        } else if painting {
            pointer_strokes(studio, ui, &response, &view, &input)
        } else {
            Ok(())
        };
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
        // A relayout's scene is uploaded over the next frames.
        self.gpu_building = crate::viewport::is_building(frame);
        if self.gpu_building {
            ui.ctx().request_repaint();
        }
        studio.follow_view();
        let settings = RenderSettings {
            filter: studio.view.filter,
            view: studio.view.view,
            wireframe: studio.view.wireframe,
            lighting: studio.view.lighting,
            shading: studio.view.shading,
            bump_height: studio.camera.scene_radius * crate::studio::BUMP_DEPTH,
            ..RenderSettings::default()
        };
        let ppp = ui.ctx().pixels_per_point();
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "pixel sizes")]
        let size = [(rect.width() * ppp).round().max(1.0) as u32, (rect.height() * ppp).round().max(1.0) as u32];
        let camera = studio.camera.camera();
        crate::viewport::paint(ui, rect, camera, settings, size);
        self.drawn = true;
        self.cursor = response.hover_pos().and_then(|p| studio.cursor(view.to_ndc(p), view.aspect, view.height));
        if let Some(cursor) = self.cursor
            && matches!(studio.tool, Tool::Paint | Tool::Erase | Tool::Blur | Tool::Smudge)
        {
            draw_brush_cursor(ui, &view, &camera, cursor, studio.brush.hardness);
        }
        // Reactive: egui repaints on input; only a stroke in progress asks for more frames
        // (the stabiliser's brush keeps moving toward the pointer).
        if studio.is_stroking() {
            ui.ctx().request_repaint();
        }
    }
}

/// Where the view is on screen: its rectangle, aspect ratio and height in points.
struct ViewRect {
    rect: Rect,
    aspect: f32,
    height: f32,
}

impl ViewRect {
    fn new(rect: Rect) -> Self {
        let height = rect.height().max(1.0);
        Self { rect, aspect: rect.width().max(1.0) / height, height }
    }

    /// A screen point in normalised device coordinates (x right, y up, −1 ..= 1).
    fn to_ndc(&self, p: Pos2) -> Vec2 {
        let r = self.rect;
        Vec2::new((p.x - r.left()) / r.width() * 2.0 - 1.0, 1.0 - (p.y - r.top()) / r.height() * 2.0)
    }

    /// Normalised device coordinates on screen.
    fn to_screen(&self, c: Vec3) -> Pos2 {
        let r = self.rect;
        Pos2::new(r.left() + (c.x + 1.0) * 0.5 * r.width(), r.top() + (1.0 - c.y) * 0.5 * r.height())
    }
}

/// What the view reads from egui's pointer this frame.
struct PointerInput {
    modifiers: Modifiers,
    delta: Vec2,
    scroll: f32,
    primary_down: bool,
    middle: bool,
    secondary: bool,
    /// A touch's force (1 without one).
    pressure: f32,
}

impl PointerInput {
    fn read(ui: &egui::Ui) -> Self {
        ui.input(|i| {
            let delta = i.pointer.delta();
            Self {
                modifiers: i.modifiers,
                delta: Vec2::new(delta.x, delta.y),
                scroll: i.smooth_scroll_delta.y,
                primary_down: i.pointer.button_down(PointerButton::Primary),
                middle: i.pointer.button_down(PointerButton::Middle),
                secondary: i.pointer.button_down(PointerButton::Secondary),
                pressure: i.multi_touch().map_or(1.0, |t| t.force.clamp(0.05, 1.0)),
            }
        })
    }
}

/// Navigation: Blender's middle-button conventions, Alt + buttons, the wheel and two-finger
/// pinch and pan.
fn navigate(studio: &mut Studio, ui: &egui::Ui, input: &PointerInput, height: f32) {
    let (m, d) = (input.modifiers, input.delta);
    if (input.middle && !m.shift && !m.alt) || (input.primary_down && m.alt) {
        studio.camera.orbit(d);
    } else if (input.middle && (m.shift || m.alt)) || (input.secondary && m.shift) {
        studio.camera.pan(d, height);
    } else if input.secondary && m.alt {
        studio.camera.zoom((d.y * 0.01).exp());
    }
    if input.scroll != 0.0 {
        studio.camera.zoom((-input.scroll * 0.002).exp());
    }
    if let Some(t) = ui.input(egui::InputState::multi_touch)
        && t.num_touches >= 2
    {
        studio.camera.zoom(1.0 / t.zoom_delta.max(1e-3));
        studio.camera.pan(Vec2::new(t.translation_delta.x, t.translation_delta.y), height);
    }
}

/// Strokes from the page's pointer samples (browser, `app/src/pen.rs`): they follow every
/// sample exactly, from the press point on, through the coalesced samples of fast moves, each
/// with its own pressure. `pressing` is whether the pen is down in a stroke.
fn pen_strokes(
    studio: &mut Studio,
    pen: &mut PenInput,
    pressing: &mut bool,
    response: &Response,
    view: &ViewRect,
    input: &PointerInput,
    painting: bool,
) -> anyhow::Result<()> {
    let over_viewport = response.contains_pointer();
    // Every stroked sample costs an atlas update: after a slow frame (more than 4 samples
    // waiting) only the newest move is stroked, as egui's own pointer would.
    let samples = pen.drain();
    let busy = samples.len() > 4;
    let newest_down = samples.iter().rposition(|s| s.down);
    let mut result = Ok(());
    for (i, s) in samples.into_iter().enumerate() {
        let p = view.to_ndc(Pos2::new(s.pos[0], s.pos[1]));
        if s.down && !*pressing {
            if painting && over_viewport {
                *pressing = true;
                result = if input.modifiers.shift && studio.can_draw_line() {
                    result.and_then(|()| studio.line_to(p, view.aspect, view.height, s.stroke_pressure()))
                } else {
                    result.and_then(|()| studio.press(p, view.aspect, view.height, s.stroke_pressure()))
                };
            }
        } else if s.down {
            if studio.is_stroking() && (!busy || Some(i) == newest_down) {
                result = result.and_then(|()| studio.drag(p, view.aspect, s.stroke_pressure()));
            }
        } else if *pressing {
            *pressing = false;
            result = result.and_then(|()| studio.release());
        }
    }
    // The button went up where the page saw no pointerup (outside the canvas).
    if *pressing && !input.primary_down {
        *pressing = false;
        result = result.and_then(|()| studio.release());
    }
    result
}

/// Strokes from egui's pointer (the desktop): press or a Shift line on the first drag or a
/// click, then drags.
fn pointer_strokes(
    studio: &mut Studio,
    ui: &egui::Ui,
    response: &Response,
    view: &ViewRect,
    input: &PointerInput,
) -> anyhow::Result<()> {
    let (aspect, height, pressure) = (view.aspect, view.height, input.pressure);
    let mut result = Ok(());
    if response.drag_started_by(PointerButton::Primary) || response.clicked_by(PointerButton::Primary) {
        // egui reports a drag once the pointer has moved a few pixels: the stroke starts
        // where the button went down and continues to where it is now.
        let origin = ui.input(|i| i.pointer.press_origin());
        if let Some(p) = origin.or_else(|| response.interact_pointer_pos()) {
            result = if input.modifiers.shift && studio.can_draw_line() {
                studio.line_to(view.to_ndc(p), aspect, height, pressure)
            } else {
                studio.press(view.to_ndc(p), aspect, height, pressure)
            };
        }
        if response.drag_started_by(PointerButton::Primary)
            && studio.is_stroking()
            && let Some(p) = response.interact_pointer_pos()
        {
            result = result.and_then(|()| studio.drag(view.to_ndc(p), aspect, pressure));
        }
    } else if response.dragged_by(PointerButton::Primary)
        && studio.is_stroking()
        && let Some(p) = response.interact_pointer_pos()
    {
        result = studio.drag(view.to_ndc(p), aspect, pressure);
    }
    result
}

/// The brush cursor: a circle on the surface (`center`, `normal`) with the brush's radius,
/// and its hard core at `hardness` of it.
fn draw_brush_cursor(
    ui: &egui::Ui,
    view: &ViewRect,
    camera: &Camera,
    (center, normal, radius): (Vec3, Vec3, f32),
    hardness: f32,
) {
    let vp = camera.view_proj(view.aspect);
    let tangent = normal.any_orthonormal_vector();
    let bitangent = normal.cross(tangent);
    for (scale, color) in [(1.0, Color32::WHITE), (hardness, Color32::from_white_alpha(110))] {
        if scale <= 0.01 {
            continue;
        }
        let points: Vec<Pos2> = (0..=48)
            .map(|i| {
                let a = std::f32::consts::TAU * i as f32 / 48.0;
                view.to_screen(vp.project_point3(center + (tangent * a.cos() + bitangent * a.sin()) * radius * scale))
            })
            .collect();
        ui.painter().add(egui::Shape::line(points, Stroke::new(1.2, color)));
    }
}
