//! The egui application: panels, the viewport, navigation and painting input, shortcuts.

use egui::{Key, Modifiers};
use glam::Vec3;
use meshcolors::paint::BlendMode;

use crate::storage::FileState;
use crate::studio::Studio;

mod documents;
mod panels;
mod saving;
mod view;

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
pub struct EguiApp {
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
}

impl eframe::App for EguiApp {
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

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;

    /// Polls until the worker has finished (at most 60 s).
    fn wait(app: &mut EguiApp) -> Result<(), String> {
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
        let limits = meshcolors::atlas::AtlasLimits::WEBGL2;
        let mut app =
            EguiApp { studio: Some(Studio::default_scene(limits).unwrap()), ..EguiApp::failed(String::new()) };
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
