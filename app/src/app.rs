//! The egui application: panels, the viewport, navigation and painting input, shortcuts.

use egui::{Color32, Key, Modifiers, PointerButton, Pos2, Sense, Stroke, Vec2 as EVec2};
use glam::{Vec2, Vec3};
use meshcolors::atlas::AtlasLimits;
use meshcolors::paint::BlendMode;
use meshcolors_render::{FilterMode, RenderSettings, ViewMode};

use crate::files::FileState;
use crate::studio::{Studio, Tool};
use crate::viewport::{ViewportCallback, ViewportResources};

/// Keyboard shortcuts, listed in the help window.
pub const SHORTCUTS: &[(&str, &str)] = &[
    ("Left drag", "paint with the current tool"),
    ("Shift + click", "a straight line from where the last stroke ended"),
    ("Middle drag / Alt + left drag", "orbit"),
    ("Shift + middle drag / Alt + middle drag", "pan"),
    ("Wheel / Alt + right drag / pinch", "zoom"),
    ("F", "frame the mesh"),
    ("Ctrl + Z", "undo"),
    ("Ctrl + Shift + Z / Ctrl + Y", "redo"),
    ("Ctrl + O", "open a mesh or a project"),
    ("Ctrl + S", "save the project (<name>.meshcolor.glb)"),
    ("Ctrl + Shift + S", "save the project as (desktop)"),
    ("Ctrl + Shift + E", "export glTF"),
    ("B E R S G I", "paint, erase, blur, smudge, fill, eyedropper"),
    ("[ and ]", "brush smaller / larger"),
    ("W", "wireframe"),
    ("H", "resolution heat map"),
    ("F1", "this help"),
];

/// Meshcolor Studio.
pub struct StudioApp {
    studio: Option<Studio>,
    error: Option<String>,
    show_help: bool,
    density: f64,
    optimise_error: f64,
    frame_ms: f32,
    cursor: Option<(Vec3, Vec3, f32)>,
    backend: String,
    /// The viewport's rectangle in points (for tests driving the page).
    viewport_rect: egui::Rect,
    /// A dropped file read but not opened yet (the browser reads files asynchronously).
    pending_open: PendingOpen,
    /// A file being opened beside the UI (a thread, or the browser's Web Worker and then
    /// steps on the page), so that the window stays responsive.
    opening: Option<crate::opening::Opening>,
    /// Set when the scene has been drawn once (the web page's readiness signal).
    pub drawn: bool,
    /// Bytes of the atlas texture on the GPU as allocated (for the status bar).
    pub gpu_atlas_bytes: u64,
    /// Open, save, export, autosave.
    pub files: FileState,
    /// Pen samples from the page's pointer events (browser; see [`crate::pen`]).
    pub pen: crate::pen::PenInput,
    /// The CPU time from reading a stroke's pointer input to submitting its atlas upload,
    /// per frame that painted (for the status and the browser tests).
    pub stroke_latency: LatencyStats,
    /// Of [`StudioApp::stroke_latency`], the share from the edits taken to the upload
    /// submitted (the renderer's; the rest is the core's painting).
    pub upload_latency: LatencyStats,
    /// The page's pointer samples pressed the primary button in the viewport (a press that
    /// began elsewhere, on a panel, never paints).
    pen_pressing: bool,
    /// A document opened while the current one had unsaved changes, waiting for the user's
    /// answer (save first, replace, or cancel).
    pending_replace: Option<PendingReplace>,
    /// The export or save running beside the UI, if any, and where its files go.
    job: Option<(crate::jobs::Job, JobTarget)>,
    /// Counts the documents opened, so that a save that ends after another document was
    /// opened does not mark that one saved.
    generation: u64,
    /// The UI's context (a job asks it for a repaint when it has news).
    ctx: egui::Context,
}

/// Where a finished job's files go.
#[derive(Debug, Clone)]
enum JobTarget {
    /// Downloads (browser).
    #[cfg(target_arch = "wasm32")]
    Downloads,
    /// The project file at this path (desktop).
    #[cfg(not(target_arch = "wasm32"))]
    ProjectFile(std::path::PathBuf),
    /// The export's files in this folder (desktop).
    #[cfg(not(target_arch = "wasm32"))]
    ExportFolder(std::path::PathBuf),
    /// The save "Save, then open" asked for: once it went through, the waiting document opens.
    ThenOpen(Box<JobTarget>),
}

impl JobTarget {
    /// The project file this target writes (none for downloads and export folders).
    fn project_path(&self) -> Option<&std::path::Path> {
        match self {
            #[cfg(not(target_arch = "wasm32"))]
            JobTarget::ProjectFile(path) => Some(path),
            JobTarget::ThenOpen(t) => t.project_path(),
            _ => None,
        }
    }
}

/// An opened document waiting to replace one with unsaved changes.
struct PendingReplace {
    name: String,
    studio: Studio,
    /// The file it came from (the file bar shows it once it is open).
    path: Option<String>,
    /// A recovered journal: it stays marked unsaved once open.
    recovered: bool,
}

/// A blend mode's name in the brush panel.
fn blend_name(mode: BlendMode) -> &'static str {
    match mode {
        BlendMode::Normal => "normal",
        BlendMode::Multiply => "multiply",
        BlendMode::Erase => "erase",
        BlendMode::Blur => "blur",
        BlendMode::Smudge => "smudge",
    }
}

/// The latest timings of one kind, in milliseconds (the last 512).
#[derive(Debug, Clone, Default)]
pub struct LatencyStats {
    values: std::collections::VecDeque<f64>,
}

impl LatencyStats {
    /// Adds a timing.
    pub fn record(&mut self, ms: f64) {
        if self.values.len() == 512 {
            self.values.pop_front();
        }
        self.values.push_back(ms);
    }

    /// How many timings are kept, their median and their largest (0 when none).
    pub fn summary(&self) -> (usize, f64, f64) {
        let mut v: Vec<f64> = self.values.iter().copied().collect();
        v.sort_by(f64::total_cmp);
        let median = v.get(v.len() / 2).copied().unwrap_or(0.0);
        (v.len(), median, v.last().copied().unwrap_or(0.0))
    }

    /// Forgets every timing.
    pub fn clear(&mut self) {
        self.values.clear();
    }
}

/// The answers to "the current document has unsaved changes".
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ReplaceChoice {
    SaveFirst,
    Discard,
    Cancel,
}

type PendingOpen = std::sync::Arc<std::sync::Mutex<Option<PendingFile>>>;

/// The file name of a dropped file.
fn dropped_name(file: &dyn egui::DroppedFile) -> String {
    file.path().file_name().map_or_else(|| "mesh".to_string(), |n| n.to_string_lossy().into_owned())
}

/// A file dropped or chosen in the browser, read and waiting to be opened, with the files
/// chosen with it (what a mesh refers to: `.mtl`, textures, `.bin`).
struct PendingFile {
    name: String,
    bytes: Result<Vec<u8>, String>,
    companions: Vec<(String, Vec<u8>)>,
}

impl PendingFile {
    /// The main file of several read together ([`crate::document::main_file`]), the others
    /// as its companions.
    fn from_files(mut files: Vec<(String, Vec<u8>)>) -> Option<Self> {
        if files.is_empty() {
            return None;
        }
        let names: Vec<String> = files.iter().map(|(n, _)| n.clone()).collect();
        let (name, bytes) = files.remove(crate::document::main_file(&names));
        Some(Self { name, bytes: Ok(bytes), companions: files })
    }
}

impl StudioApp {
    /// Creates the app with its default scene on `cc`'s wgpu device.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let Some(rs) = cc.wgpu_render_state.as_ref() else {
            return Self::failed("this build needs a wgpu (WebGPU, WebGL2, Vulkan, Metal or DX12) device".into());
        };
        let limits = rs.device.limits();
        let atlas_limits = AtlasLimits {
            max_page_size: limits.max_texture_dimension_2d.min(8192),
            max_pages: limits.max_texture_array_layers.min(256),
            max_bytes: 1 << 30,
        };
        rs.renderer.write().callback_resources.insert(ViewportResources::new(&rs.device, rs.target_format));
        // Dark by default, as Blender and Substance 3D Painter.
        cc.egui_ctx.set_theme(egui::ThemePreference::Dark);
        let info = rs.adapter.get_info();
        log::info!("Meshcolor Studio on {} ({:?})", info.name, info.backend);
        let backend = format!("{:?}", info.backend);
        match Studio::default_scene(atlas_limits) {
            Ok(studio) => {
                #[cfg_attr(target_arch = "wasm32", expect(unused_mut, reason = "recovery is the page's on the web"))]
                let mut app =
                    Self { studio: Some(studio), backend, ctx: cc.egui_ctx.clone(), ..Self::failed(String::new()) }
                        .ok();
                #[cfg(not(target_arch = "wasm32"))]
                app.files.check_recovery();
                #[cfg(not(target_arch = "wasm32"))]
                app.files.load_recent();
                app
            }
            Err(e) => Self::failed(format!("could not create the default scene: {e:#}")),
        }
    }

    fn failed(error: String) -> Self {
        Self {
            studio: None,
            error: (!error.is_empty()).then_some(error),
            show_help: false,
            density: 40.0,
            optimise_error: 0.004,
            frame_ms: 0.0,
            pending_replace: None,
            job: None,
            generation: 0,
            ctx: egui::Context::default(),
            pen: crate::pen::PenInput::default(),
            pen_pressing: false,
            stroke_latency: LatencyStats::default(),
            upload_latency: LatencyStats::default(),
            cursor: None,
            backend: String::new(),
            viewport_rect: egui::Rect::NOTHING,
            pending_open: PendingOpen::default(),
            opening: None,
            drawn: false,
            gpu_atlas_bytes: 0,
            files: FileState::default(),
        }
    }

    /// The viewport's rectangle in points and the smoothed frame time in milliseconds.
    pub fn viewport_and_frame_time(&self) -> (egui::Rect, f32) {
        (self.viewport_rect, self.frame_ms)
    }

    /// The application state, mutable (for the web page's test hooks).
    pub fn studio_mut(&mut self) -> Option<&mut Studio> {
        self.studio.as_mut()
    }

    /// The graphics backend in use (`Vulkan`, `Gl`, `BrowserWebGpu`, ...).
    pub fn backend(&self) -> &str {
        &self.backend
    }

    fn ok(mut self) -> Self {
        self.error = None;
        self
    }

    /// The application state (for tests and the web handle).
    pub fn studio(&self) -> Option<&Studio> {
        self.studio.as_ref()
    }

    fn report<T>(&mut self, r: anyhow::Result<T>) -> Option<T> {
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                if let Some(s) = &mut self.studio {
                    s.message = format!("{e:#}");
                }
                log::error!("{e:#}");
                None
            }
        }
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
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

    fn tool_panel(&mut self, ui: &mut egui::Ui) {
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

    fn resolution_panel(&mut self, ui: &mut egui::Ui) {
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
        ui.checkbox(&mut studio.view.wireframe, "wireframe");
        let mut mips = studio.view.view == ViewMode::MipLevel;
        if ui.checkbox(&mut mips, "mip level").changed() {
            studio.view.view = if mips { ViewMode::MipLevel } else { ViewMode::Color };
        }
    }

    /// The undo history: every step kept, the current one marked; a click goes back (or
    /// forward) to just after that step.
    fn history_panel(&mut self, ui: &mut egui::Ui) {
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

    fn status_bar(&self, ui: &mut egui::Ui) {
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
            if !studio.message.is_empty() {
                ui.separator();
                ui.label(&studio.message);
            }
        });
    }

    fn viewport(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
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
        if let Some(rs) = frame.wgpu_render_state() {
            let work = studio.take_gpu_work();
            if work.rebuild || !work.edits.is_empty() {
                let upload_started = web_time::Instant::now();
                let mut renderer = rs.renderer.write();
                if let Some(res) = renderer.callback_resources.get_mut::<ViewportResources>() {
                    if let Err(e) = res.apply(&rs.device, &rs.queue, studio, &work) {
                        log::error!("{e:#}");
                        studio.message = format!("{e:#}");
                    }
                    self.gpu_atlas_bytes = res.scene.as_ref().map_or(0, |s| s.atlas.byte_size());
                }
                if studio.is_stroking() && studio.revision() != revision_before {
                    self.stroke_latency.record(input_started.elapsed().as_secs_f64() * 1e3);
                    self.upload_latency.record(upload_started.elapsed().as_secs_f64() * 1e3);
                }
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
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(rect, ViewportCallback { camera, settings, size }));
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

impl eframe::App for StudioApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // The CPU time of the previous frame (the app's update and its rendering, not the
        // idle time between frames), smoothed.
        if let Some(seconds) = frame.info().cpu_usage {
            let ms = seconds * 1e3;
            self.frame_ms = if self.frame_ms == 0.0 { ms } else { 0.9 * self.frame_ms + 0.1 * ms };
        }
        if let Some(error) = &self.error {
            egui::CentralPanel::default().show(ui, |ui| {
                ui.heading("Meshcolor Studio could not start");
                ui.label(error);
            });
            return;
        }
        self.open_dropped_files(&ctx);
        self.poll_opening(&ctx);
        self.shortcuts(&ctx);
        #[cfg(not(target_arch = "wasm32"))]
        self.autosave(&ctx, ctx.input(|i| i.time));
        egui::Panel::top("file").show(ui, |ui| self.file_bar(ui));
        self.recovery_window(&ctx);
        self.replace_window(&ctx);
        self.finish_job();
        self.run_optimisation(&ctx);
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        if self.job.is_some() {
            egui::Panel::bottom("job").show(ui, |ui| self.job_panel(ui));
        }
        egui::Panel::left("tools").resizable(false).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| self.tool_panel(ui));
        });
        egui::Panel::right("resolution").resizable(false).show(ui, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                self.resolution_panel(ui);
                ui.separator();
                self.history_panel(ui);
            });
        });
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport(ui, frame));
        let mut open = self.show_help;
        egui::Window::new("Shortcuts").open(&mut open).collapsible(false).show(&ctx, |ui| {
            egui::Grid::new("shortcuts").striped(true).show(ui, |ui| {
                for (keys, what) in SHORTCUTS {
                    ui.label(*keys);
                    ui.label(*what);
                    ui.end_row();
                }
            });
            ui.label("Open a mesh or project: drop a .ply, .obj, .gltf or .glb file on the window, or type its path in the file bar (desktop).");
            ui.label("Ctrl + S saves the project (desktop: to the path in the file bar; browser: a download).");
        });
        self.show_help = open;
    }

    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(&mut *self)
    }
}

impl StudioApp {
    /// Opens a file dropped on the window (natively at once; in the browser once it is read,
    /// with the other files dropped with it as what it refers to).
    fn open_dropped_files(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| i.raw.dropped_files.clone());
        if !dropped.is_empty() {
            #[cfg(not(target_arch = "wasm32"))]
            {
                let paths: Vec<std::path::PathBuf> =
                    dropped.iter().map(|f| f.path().to_path_buf()).filter(|p| p.is_file()).collect();
                if !paths.is_empty() {
                    let names: Vec<String> = paths
                        .iter()
                        .map(|p| p.file_name().unwrap_or_default().to_string_lossy().into_owned())
                        .collect();
                    self.open_path(&paths[crate::document::main_file(&names)]);
                    return;
                }
                let files: Vec<(String, Vec<u8>)> =
                    dropped.iter().filter_map(|f| f.bytes().ok().map(|b| (dropped_name(&**f), b))).collect();
                *self.pending_open.lock().unwrap_or_else(std::sync::PoisonError::into_inner) =
                    PendingFile::from_files(files);
            }
            #[cfg(target_arch = "wasm32")]
            {
                let slot = std::sync::Arc::clone(&self.pending_open);
                let ctx = ctx.clone();
                wasm_bindgen_futures::spawn_local(async move {
                    let mut files = Vec::with_capacity(dropped.len());
                    for file in dropped {
                        let name = dropped_name(&*file);
                        match file.bytes_async().await {
                            Ok(bytes) => files.push((name, bytes)),
                            Err(e) => log::error!("reading {name}: {e}"),
                        }
                    }
                    *slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = PendingFile::from_files(files);
                    ctx.request_repaint();
                });
            }
        }
        let pending = self.pending_open.lock().unwrap_or_else(std::sync::PoisonError::into_inner).take();
        let Some(PendingFile { name, bytes, companions }) = pending else { return };
        #[cfg(target_arch = "wasm32")]
        match bytes {
            Ok(bytes) => self.open_in_background(&name, bytes, companions, false),
            Err(e) => drop(self.open_bytes(&name, Err(e), &|_| None)),
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            let resolve = crate::document::companion_resolver(companions);
            let _ = self.open_bytes(&name, bytes, &resolve);
        }
    }

    /// Asks for files to open: the system's file dialog on the desktop, the browser's file
    /// chooser in the browser (Open…, Ctrl + O).
    fn choose_file_to_open(&mut self, ctx: &egui::Context) {
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = ctx;
            let picked = rfd::FileDialog::new()
                .set_title("Open a mesh or a project")
                .add_filter("meshes and projects", &["ply", "obj", "gltf", "glb", "mcsnap"])
                .add_filter("every file", &["*"])
                .pick_file();
            if let Some(path) = picked {
                self.open_path(&path);
            }
        }
        #[cfg(target_arch = "wasm32")]
        {
            let slot = std::sync::Arc::clone(&self.pending_open);
            let ctx = ctx.clone();
            let r = crate::files::pick_files(move |files| {
                *slot.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = PendingFile::from_files(files);
                ctx.request_repaint();
            });
            if let Err(e) = r {
                self.report(Err::<(), _>(anyhow::anyhow!("the file chooser did not open: {e}")));
            }
        }
    }

    /// Opens a file's bytes as the new document (reporting failure in the status bar; the
    /// current document stays open then). Returns the error message, if any.
    pub fn open_bytes(
        &mut self,
        name: &str,
        bytes: Result<Vec<u8>, String>,
        resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
    ) -> Option<String> {
        self.open_bytes_as(name, bytes, resolve, false)
    }

    /// [`StudioApp::open_bytes`]; `recovered` marks the document unsaved once it is open (a
    /// recovery journal, not a file of the user's).
    pub fn open_bytes_as(
        &mut self,
        name: &str,
        bytes: Result<Vec<u8>, String>,
        resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
        recovered: bool,
    ) -> Option<String> {
        let limits = self.atlas_limits();
        let opened = bytes.map_err(|e| anyhow::anyhow!(e)).and_then(|b| Studio::open(&b, name, resolve, limits));
        self.install(name, opened, None, recovered)
    }

    /// The name of a document waiting for the user to confirm replacing unsaved work.
    pub fn pending_replace(&self) -> Option<&str> {
        self.pending_replace.as_ref().map(|p| p.name.as_str())
    }

    /// The atlas limits of this device (kept from the open document).
    fn atlas_limits(&self) -> AtlasLimits {
        self.studio.as_ref().map_or(AtlasLimits::WEBGL2, Studio::limits)
    }

    /// Makes an opened studio the document, or reports why opening failed (the current
    /// document stays open then). Returns the error message, if any.
    /// With unsaved changes in the current document, the opened one waits for the user's
    /// answer ([`StudioApp::replace_window`]) instead.
    fn install(
        &mut self,
        name: &str,
        opened: anyhow::Result<Studio>,
        path: Option<String>,
        recovered: bool,
    ) -> Option<String> {
        match opened {
            Ok(studio) => {
                let pending = PendingReplace { name: name.to_string(), studio, path, recovered };
                match &mut self.studio {
                    Some(current) if self.files.unsaved(current) => {
                        current.message =
                            format!("{name} is open and waits: the changes to {} are not saved", current.name);
                        self.pending_replace = Some(pending);
                    }
                    _ => self.replace_document(pending),
                }
                None
            }
            Err(e) => {
                let message = format!("could not open {name}: {e:#}");
                log::error!("{message}");
                if let Some(s) = &mut self.studio {
                    s.message.clone_from(&message);
                }
                Some(message)
            }
        }
    }
}

impl StudioApp {
    /// Makes `p` the document. The brush, tool, recent colors, symmetry and view settings stay
    /// as the painter set them; the camera frames the new mesh.
    fn replace_document(&mut self, p: PendingReplace) {
        let mut studio = p.studio;
        if let Some(old) = &self.studio {
            studio.brush = old.brush;
            studio.tool = old.tool;
            studio.recent_colors.clone_from(&old.recent_colors);
            studio.symmetry = old.symmetry;
            studio.view = old.view;
        }
        self.studio = Some(studio);
        self.generation += 1;
        self.files.opened();
        if let Some(path) = p.path {
            #[cfg(not(target_arch = "wasm32"))]
            if !p.recovered
                && let Err(e) = self.files.recent.add(std::path::Path::new(&path))
            {
                log::warn!("the recent files were not kept: {e:#}");
            }
            self.files.path = path;
        }
        if p.recovered {
            self.files.saved_revision = u64::MAX;
            if let Some(s) = &mut self.studio {
                s.message = format!("recovered unsaved work: {}", s.name);
            }
        }
    }

    /// Asks what to do with unsaved work when another document was opened: save it first
    /// (Enter), replace it, or keep it and drop the other (Escape).
    fn replace_window(&mut self, ctx: &egui::Context) {
        let Some(p) = &self.pending_replace else { return };
        let current = self.studio.as_ref().map_or_else(String::new, |s| s.name.clone());
        let (enter, escape) = ctx
            .input_mut(|i| (i.consume_key(Modifiers::NONE, Key::Enter), i.consume_key(Modifiers::NONE, Key::Escape)));
        let mut choice = if enter {
            Some(ReplaceChoice::SaveFirst)
        } else if escape {
            Some(ReplaceChoice::Cancel)
        } else {
            None
        };
        egui::Window::new("Unsaved changes")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
            .show(ctx, |ui| {
                ui.label(format!("The changes to {current} are not saved. Open {} instead?", p.name));
                ui.horizontal(|ui| {
                    if ui.button("Save, then open").on_hover_text("Enter").clicked() {
                        choice = Some(ReplaceChoice::SaveFirst);
                    }
                    if ui.button("Open without saving").clicked() {
                        choice = Some(ReplaceChoice::Discard);
                    }
                    if ui.button("Cancel").on_hover_text("Escape: keep working on the current document").clicked() {
                        choice = Some(ReplaceChoice::Cancel);
                    }
                });
            });
        match choice {
            Some(ReplaceChoice::SaveFirst) => {
                // Opens only once the save went through (the file or the download; see
                // `finish_job`); else the status bar says why and the question stays.
                self.save_then(true);
            }
            Some(ReplaceChoice::Discard) => {
                if let Some(p) = self.pending_replace.take() {
                    self.replace_document(p);
                }
            }
            Some(ReplaceChoice::Cancel) => {
                if let (Some(p), Some(s)) = (self.pending_replace.take(), &mut self.studio) {
                    s.message = format!("{} was not opened", p.name);
                }
            }
            None => {}
        }
    }

    /// Starts opening the file at `path` (with the files it refers to beside it) on a worker
    /// thread; [`StudioApp::poll_opening`] installs it when it is ready. The current document
    /// stays open and editable meanwhile; a second open while one runs is refused.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn open_path(&mut self, path: &std::path::Path) {
        if self.refuse_second_open(&path.display().to_string()) {
            return;
        }
        let ctx = self.ctx.clone();
        match crate::opening::Opening::start_path(path, self.atlas_limits(), move || ctx.request_repaint()) {
            Ok(o) => self.opening = Some(o),
            Err(e) => {
                let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
                drop(self.install(&name, Err(anyhow::anyhow!(e)), None, false));
            }
        }
    }

    /// Starts opening a file's bytes (with the files chosen with it; `recovered`: a recovery
    /// journal, which stays marked unsaved) in the page's import Web Worker, then in steps on
    /// the page; the current document stays open meanwhile.
    #[cfg(target_arch = "wasm32")]
    pub fn open_in_background(
        &mut self,
        name: &str,
        bytes: Vec<u8>,
        companions: Vec<(String, Vec<u8>)>,
        recovered: bool,
    ) {
        if self.refuse_second_open(name) {
            return;
        }
        let ctx = self.ctx.clone();
        match crate::opening::Opening::start_bytes(name, bytes, companions, recovered, self.atlas_limits(), move || {
            ctx.request_repaint();
        }) {
            Ok(o) => self.opening = Some(o),
            Err(e) => {
                drop(self.install(name, Err(anyhow::anyhow!("the import worker did not start: {e}")), None, false));
            }
        }
    }

    /// While a file is opening, says that `name` was not opened and returns true.
    fn refuse_second_open(&mut self, name: &str) -> bool {
        let Some(o) = &self.opening else { return false };
        if let Some(s) = &mut self.studio {
            s.message = format!("still opening {}; {name} was not opened", o.name);
        }
        true
    }

    /// The file being opened, if any: its name, step and the fraction done.
    pub fn opening_progress(&self) -> Option<(String, String, f64)> {
        self.opening.as_ref().map(|o| {
            let (step, fraction) = o.progress();
            (o.name.clone(), step, fraction)
        })
    }

    /// Shows that a file is opening (its step, a progress bar, Cancel) until it is ready,
    /// then installs it.
    fn poll_opening(&mut self, ctx: &egui::Context) {
        if self.finish_opening().is_some() {
            return;
        }
        let Some(o) = &self.opening else { return };
        let seconds = o.started.elapsed().as_secs_f32();
        let (step, fraction) = o.progress();
        let mut cancel = ctx.input_mut(|i| i.consume_key(Modifiers::NONE, Key::Escape));
        egui::Window::new("Opening")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
            .show(ctx, |ui| {
                ui.label(format!("Opening {}: {step}", o.name));
                ui.horizontal(|ui| {
                    #[expect(clippy::cast_possible_truncation, reason = "a fraction")]
                    ui.add(
                        egui::ProgressBar::new(fraction as f32).desired_width(200.0).show_percentage().animate(true),
                    );
                    ui.label(format!("{seconds:.0} s"));
                    cancel |= ui.button("Cancel").on_hover_text("Escape: keep the document open now").clicked();
                });
            });
        if cancel {
            // A thread finishes on its own (what it makes is dropped with the channel); the
            // browser's worker is terminated.
            if let (Some(o), Some(s)) = (self.opening.take(), &mut self.studio) {
                s.message = format!("{} was not opened", o.name);
            }
            return;
        }
        ctx.request_repaint_after(std::time::Duration::from_millis(100));
    }

    /// When the opening file is ready: installs it and returns `Ok`, or returns why it failed
    /// (the current document stays). `None` while it runs or when no file is opening.
    fn finish_opening(&mut self) -> Option<Result<(), String>> {
        let result = self.opening.as_mut()?.poll()?;
        let o = self.opening.take()?;
        // Recent files gain it once it is the document (it may wait for an answer first).
        match self.install(&o.name, result, o.path, o.recovered) {
            None => Some(Ok(())),
            Some(message) => Some(Err(message)),
        }
    }

    /// The next record of the recovery journal, if any (the browser's page stores them in
    /// `IndexedDB` after strokes and on `pagehide`, one record per task).
    pub fn snapshot_record(&mut self) -> Option<meshcolors_io::snapshot::SnapshotRecord> {
        let studio = self.studio.as_mut()?;
        match studio.snapshot_record() {
            Ok(r) => r,
            Err(e) => {
                log::error!("recovery snapshot failed: {e:#}");
                None
            }
        }
    }

    #[cfg(not(target_arch = "wasm32"))]
    fn autosave(&mut self, ctx: &egui::Context, now: f64) {
        let Some(studio) = &mut self.studio else { return };
        if self.files.unsaved(studio) && self.files.autosave_minutes > 0.0 {
            let due = self.files.last_autosave + f64::from(self.files.autosave_minutes) * 60.0 - now;
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(due.clamp(0.5, 3600.0)));
        }
        let r = self.files.autosave(studio, now);
        self.report(r);
    }

    fn save(&mut self) {
        self.save_then(false);
    }

    /// Starts saving the project (beside the file in the file bar on the desktop, a download in
    /// the browser); `then_open`: the document waiting for the answer about unsaved work opens
    /// once the save went through.
    fn save_then(&mut self, then_open: bool) {
        let Some(studio) = &self.studio else { return };
        #[cfg(not(target_arch = "wasm32"))]
        let target = {
            // The project goes beside the file in the file bar as `<stem>.meshcolor.glb` (never
            // over an imported mesh or an export).
            let typed = self.files.path.trim();
            JobTarget::ProjectFile(std::path::PathBuf::from(crate::files::project_file_name(if typed.is_empty() {
                &studio.name
            } else {
                typed
            })))
        };
        #[cfg(target_arch = "wasm32")]
        let target = JobTarget::Downloads;
        let target = if then_open { JobTarget::ThenOpen(Box::new(target)) } else { target };
        let name = studio.name.clone();
        self.start_job(crate::jobs::JobKind::Save, &name, meshcolors_io::ExportOptions::default(), target);
    }

    /// Starts `kind` on a copy of the document (files named after `name`), unless a job runs.
    fn start_job(
        &mut self,
        kind: crate::jobs::JobKind,
        name: &str,
        options: meshcolors_io::ExportOptions,
        target: JobTarget,
    ) {
        let Some(studio) = &mut self.studio else { return };
        if let Some((job, _)) = &self.job {
            studio.message = format!("{} first: it is still running", job.kind.doing());
            return;
        }
        if studio.optimise_progress().is_some() {
            studio.message = format!("{}: the optimisation under way comes first", kind.doing());
            return;
        }
        let ctx = self.ctx.clone();
        match crate::jobs::Job::start(kind, studio, name, options, self.generation, move || ctx.request_repaint()) {
            Ok(job) => self.job = Some((job, target)),
            Err(e) => studio.message = format!("{} could not start: {e}", kind.doing()),
        }
    }

    /// Runs the optimisation under way for about a frame's worth of work (so that the window
    /// keeps drawing) and shows how far it is, with Cancel (also Escape).
    fn run_optimisation(&mut self, ctx: &egui::Context) {
        /// Lattice points compared per slice: a few milliseconds natively.
        const SLICE_POINTS: u64 = 20_000;
        /// The work per frame: the window still draws 20 times a second on a fast GPU.
        const FRAME_BUDGET: std::time::Duration = std::time::Duration::from_millis(50);
        let Some(studio) = &mut self.studio else { return };
        if studio.optimise_progress().is_none() {
            return;
        }
        let started = web_time::Instant::now();
        let mut result = Ok(false);
        while started.elapsed() < FRAME_BUDGET {
            result = studio.optimise_slice(SLICE_POINTS);
            if !matches!(result, Ok(false)) {
                break;
            }
        }
        let mut cancel = ctx.input_mut(|i| i.consume_key(Modifiers::NONE, Key::Escape));
        if let Some(p) = studio.optimise_progress() {
            egui::Window::new("Optimising")
                .collapsible(false)
                .resizable(false)
                .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
                .show(ctx, |ui| {
                    ui.label(format!("pass {}: {} faces lowered so far", p.pass, p.faces_lowered));
                    ui.horizontal(|ui| {
                        #[expect(clippy::cast_possible_truncation, reason = "a fraction")]
                        ui.add(egui::ProgressBar::new(p.fraction as f32).desired_width(200.0).show_percentage());
                        cancel |= ui.button("Cancel").on_hover_text("Escape: put every face back").clicked();
                    });
                });
            if cancel {
                result = studio.cancel_optimise().map(|()| true);
            }
            ctx.request_repaint();
        }
        if let Err(e) = result {
            log::error!("{e:#}");
            studio.message = format!("{e:#}");
        }
    }

    /// Asks for a frame (after a change from outside the UI, such as the page's test hooks).
    pub fn request_repaint(&self) {
        self.ctx.request_repaint();
    }

    /// The running job, if any: what it does, its stage and the fraction of it done.
    pub fn job_progress(&self) -> Option<(&'static str, String, f64)> {
        self.job.as_ref().map(|(job, _)| {
            let (stage, fraction) = job.progress();
            (job.kind.doing(), stage, fraction)
        })
    }

    /// Takes a finished job's files where they go.
    fn finish_job(&mut self) {
        let Some((job, _)) = &mut self.job else { return };
        let Some(outcome) = job.poll() else { return };
        let Some((job, target)) = self.job.take() else { return };
        let same_document = job.generation == self.generation;
        let (then_open, target) = match target {
            JobTarget::ThenOpen(t) => (true, *t),
            t => (false, t),
        };
        let seconds = job.started.elapsed().as_secs_f64();
        let files = match outcome {
            crate::jobs::JobOutcome::Done(files) => files,
            crate::jobs::JobOutcome::Failed(e) => {
                self.report(Err::<(), _>(anyhow::anyhow!("{} failed: {e}", job.kind.doing())));
                return;
            }
            crate::jobs::JobOutcome::Cancelled => {
                if let Some(s) = &mut self.studio {
                    s.message = format!("{}: cancelled", job.kind.doing());
                }
                return;
            }
        };
        let r = self.place_files(&files, &target);
        if r.is_ok()
            && job.kind == crate::jobs::JobKind::Save
            && same_document
            && let Some(s) = &mut self.studio
        {
            self.files.project_saved(s, job.revision, target.project_path());
        }
        if let (Ok(message), Some(s)) = (&r, &mut self.studio) {
            s.message = format!("{message} in {seconds:.1} s");
        }
        self.report(r);
        if then_open
            && self.studio.as_ref().is_none_or(|s| !self.files.unsaved(s))
            && let Some(p) = self.pending_replace.take()
        {
            self.replace_document(p);
        }
    }

    /// Writes or downloads `files`; what happened, for the status bar.
    fn place_files(&self, files: &[meshcolors_io::ExportedFile], target: &JobTarget) -> anyhow::Result<String> {
        let bytes: usize = files.iter().map(|f| f.bytes.len()).sum();
        match target {
            #[cfg(target_arch = "wasm32")]
            JobTarget::Downloads => {
                for f in files {
                    let mime = if f.name.ends_with(".png") { "image/png" } else { "model/gltf-binary" };
                    crate::files::download(&f.name, &f.bytes, mime)
                        .map_err(|e| anyhow::anyhow!("download failed: {e}"))?;
                }
                Ok(format!(
                    "downloaded {} ({bytes} bytes)",
                    files.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(", ")
                ))
            }
            #[cfg(not(target_arch = "wasm32"))]
            JobTarget::ProjectFile(path) => {
                let f = files.first().ok_or_else(|| anyhow::anyhow!("the save made no file"))?;
                crate::files::write_file(path, &f.bytes)?;
                Ok(format!("saved {} ({bytes} bytes)", path.display()))
            }
            #[cfg(not(target_arch = "wasm32"))]
            JobTarget::ExportFolder(dir) => {
                for f in files {
                    crate::files::write_file(&dir.join(&f.name), &f.bytes)?;
                }
                Ok(format!("exported {} file(s) ({bytes} bytes) to {}", files.len(), dir.display()))
            }
            JobTarget::ThenOpen(t) => self.place_files(files, t),
        }
    }

    /// The running job's progress and its Cancel button (Escape), above the status bar.
    fn job_panel(&mut self, ui: &mut egui::Ui) {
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

    /// Saves the project where the system's save dialog says (desktop).
    #[cfg(not(target_arch = "wasm32"))]
    fn save_as(&mut self) {
        let Some(studio) = &self.studio else { return };
        let typed = std::path::PathBuf::from(self.files.path.trim());
        let mut dialog = rfd::FileDialog::new()
            .set_title("Save the project")
            .set_file_name(crate::files::project_file_name(&studio.name))
            .add_filter("Meshcolor project", &["glb"]);
        if let Some(dir) = typed.parent().filter(|d| d.is_dir()) {
            dialog = dialog.set_directory(dir);
        }
        let Some(mut path) = dialog.save_file() else { return };
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        path.set_file_name(crate::files::project_file_name(&name));
        self.files.path = path.display().to_string();
        self.save();
    }

    fn export(&mut self) {
        let Some(studio) = &self.studio else { return };
        #[cfg(not(target_arch = "wasm32"))]
        {
            let base = if self.files.path.trim().is_empty() {
                studio.name.clone()
            } else {
                self.files.path.trim().to_string()
            };
            let mut path = std::path::PathBuf::from(base);
            if !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf")) {
                path.set_extension("glb");
            }
            let stem = crate::document::stem(&path.to_string_lossy());
            let binary = !path.extension().is_some_and(|e| e.eq_ignore_ascii_case("gltf"));
            let dir = path.parent().map(std::path::Path::to_path_buf).unwrap_or_default();
            let options = self.files.export_options(binary);
            self.start_job(
                crate::jobs::JobKind::Export,
                &format!("{stem}-export"),
                options,
                JobTarget::ExportFolder(dir),
            );
        }
        #[cfg(target_arch = "wasm32")]
        {
            let name = studio.name.clone();
            let options = self.files.export_options(true);
            self.start_job(crate::jobs::JobKind::Export, &name, options, JobTarget::Downloads);
        }
    }

    fn file_bar(&mut self, ui: &mut egui::Ui) {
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
            {
                let mut reopen = None;
                ui.add_enabled_ui(!self.files.recent.paths.is_empty(), |ui| {
                    ui.menu_button("Recent", |ui| {
                        for p in &self.files.recent.paths {
                            let name = p.file_name().map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into_owned());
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
                        self.report(r.and(Err::<(), _>(anyhow::anyhow!(
                            "{} is gone (taken off the recent files)",
                            p.display()
                        ))));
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
                    for f in crate::files::ExportFormat::ALL {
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

    fn recovery_window(&mut self, ctx: &egui::Context) {
        let Some(path) = self.files.recovery_offer.clone() else { return };
        let mut choice = None;
        egui::Window::new("Recover unsaved work?").collapsible(false).resizable(false).show(ctx, |ui| {
            ui.label(format!("An earlier session left unsaved work in {path}."));
            ui.horizontal(|ui| {
                if ui.button("Recover").clicked() {
                    choice = Some(true);
                }
                if ui.button("Discard").clicked() {
                    choice = Some(false);
                }
            });
        });
        match choice {
            Some(true) => {
                self.files.recovery_offer = None;
                #[cfg(not(target_arch = "wasm32"))]
                {
                    let p = std::path::PathBuf::from(&path);
                    let name = "recovered.glb".to_string();
                    let bytes = std::fs::read(&p).map_err(|e| format!("reading {path}: {e}"));
                    // Still unsaved once open: the recovered work is not in a file of the user's yet.
                    let _ = self.open_bytes_as(&name, bytes, &|_| None, true);
                }
            }
            Some(false) => {
                self.files.recovery_offer = None;
                #[cfg(not(target_arch = "wasm32"))]
                let _ = std::fs::remove_file(&path);
            }
            None => {}
        }
    }
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;

    /// Polls until the worker has finished (at most 60 s).
    fn wait(app: &mut StudioApp) -> Result<(), String> {
        let start = std::time::Instant::now();
        loop {
            if let Some(done) = app.finish_opening() {
                return done;
            }
            assert!(start.elapsed().as_secs() < 60, "opening did not finish");
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }

    #[test]
    fn files_open_on_a_worker_thread_and_failures_keep_the_document() {
        let limits = AtlasLimits::WEBGL2;
        let mut app =
            StudioApp { studio: Some(Studio::default_scene(limits).unwrap()), ..StudioApp::failed(String::new()) };
        let dir = std::env::temp_dir().join(format!("meshcolor-open-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let torus = crate::document::builtin("torus").unwrap();
        let path = dir.join("torus.glb");
        std::fs::write(&path, torus.project_bytes().unwrap()).unwrap();

        app.open_path(&path);
        assert!(app.opening.is_some(), "the open runs in the background");
        // A second open while the first runs is refused, not queued.
        app.open_path(&dir.join("other.glb"));
        assert_eq!(wait(&mut app), Ok(()));
        let studio = app.studio.as_ref().unwrap();
        assert_eq!(studio.name, "torus");
        assert_eq!(studio.canvas.colors().mesh().face_count(), torus.project.colors.mesh().face_count());
        assert_eq!(app.files.path, path.display().to_string());

        // A broken file: an error naming it, and the torus stays open.
        let broken = dir.join("broken.glb");
        std::fs::write(&broken, b"glTF\x02\x00\x00\x00garbage").unwrap();
        app.open_path(&broken);
        let error = wait(&mut app).unwrap_err();
        assert!(error.contains("broken.glb"), "{error}");
        assert_eq!(app.studio.as_ref().unwrap().name, "torus");
        assert!(app.opening.is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
