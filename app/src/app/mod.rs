//! The egui application: panels, the viewport, navigation and painting input, shortcuts.

use egui::{Key, Modifiers};
use glam::Vec3;
use meshcolors::paint::BlendMode;

use crate::storage::FileState;
use crate::studio::Studio;

mod documents;
mod frame;
mod layers_panel;
mod panels;
mod saving;
mod view;

use saving::JobTarget;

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
    ("Ctrl + Shift + N", "new paint layer (turns layers on)"),
    ("Ctrl + ,", "show or hide the selected layer"),
    ("B E R S G I", "paint, erase, blur, smudge, fill, eyedropper"),
    ("[ and ]", "brush smaller / larger"),
    ("W", "wireframe"),
    ("H", "resolution heat map"),
    ("F1", "this help"),
];

/// Meshcolor Studio.
pub struct EguiApp {
    studio: Option<Studio>,
    /// The layer opacity slider being dragged (one undo step when it is let go).
    layer_opacity_drag: Option<(meshcolors::layers::LayerId, f64)>,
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
    /// Whether the viewport is uploading a relayout's scene over several frames.
    pub gpu_building: bool,
    /// Open, save, export, autosave.
    pub files: FileState,
    /// Pen samples from the page's pointer events (browser; see [`crate::pen`]).
    pub pen: crate::pen::PenInput,
    /// The CPU time from reading a stroke's pointer input to submitting its atlas upload,
    /// per frame that painted (for the status and the browser tests).
    pub stroke_latency: LatencyStats,
    /// Of [`EguiApp::stroke_latency`], the share from the edits taken to the upload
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

impl EguiApp {
    /// Creates the app with its default scene on `cc`'s wgpu device.
    pub fn new(cc: &eframe::CreationContext<'_>) -> Self {
        let Some(device) = crate::viewport::install(cc) else {
            return Self::failed("this build needs a wgpu (WebGPU, WebGL2, Vulkan, Metal or DX12) device".into());
        };
        // Dark by default, as Blender and Substance 3D Painter.
        cc.egui_ctx.set_theme(egui::ThemePreference::Dark);
        let backend = device.backend;
        match Studio::default_scene(device.atlas_limits) {
            Ok(studio) => {
                let mut app =
                    Self { studio: Some(studio), backend, ctx: cc.egui_ctx.clone(), ..Self::failed(String::new()) }
                        .ok();
                app.files.restore_session();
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
            gpu_building: false,
            layer_opacity_drag: None,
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
}

impl EguiApp {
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
}
