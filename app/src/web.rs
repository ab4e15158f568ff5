//! The browser entry point: `index.html` creates a [`WebHandle`] and starts it on a canvas.

use eframe::wasm_bindgen::{self, prelude::*};

use crate::EguiApp;

/// One record of the recovery journal, for the page.
#[wasm_bindgen]
pub struct SnapshotRecordJs {
    generation: u32,
    index: u32,
    complete: bool,
    bytes: Vec<u8>,
}

#[wasm_bindgen]
impl SnapshotRecordJs {
    /// The generation (a base and what follows it).
    #[wasm_bindgen(getter)]
    pub fn generation(&self) -> u32 {
        self.generation
    }

    /// The place in the generation, from 0.
    #[wasm_bindgen(getter)]
    pub fn index(&self) -> u32 {
        self.index
    }

    /// True when the generation restores the document from this record on.
    #[wasm_bindgen(getter)]
    pub fn complete(&self) -> bool {
        self.complete
    }

    /// The record's bytes.
    #[wasm_bindgen(getter)]
    pub fn bytes(&self) -> Vec<u8> {
        self.bytes.clone()
    }
}

/// The app in a page.
#[wasm_bindgen]
pub struct WebHandle {
    runner: eframe::WebRunner,
}

#[wasm_bindgen]
impl WebHandle {
    /// Installs the logger and panic hook.
    #[wasm_bindgen(constructor)]
    pub fn new() -> Self {
        eframe::WebLogger::init(log::LevelFilter::Info).ok();
        Self { runner: eframe::WebRunner::new() }
    }

    /// Starts the app on `canvas`. `backend`: "webgpu", "webgl2" or anything else for WebGPU
    /// where the browser has it and WebGL2 otherwise.
    pub async fn start(&self, canvas: web_sys::HtmlCanvasElement, backend: String) -> Result<(), JsValue> {
        let mut options = eframe::WebOptions::default();
        match backend.as_str() {
            "webgl2" => crate::viewport::choose_backends(&mut options.wgpu_options, wgpu::Backends::GL),
            "webgpu" => crate::viewport::choose_backends(&mut options.wgpu_options, wgpu::Backends::BROWSER_WEBGPU),
            _ => {}
        }
        self.runner.start(canvas, options, Box::new(|cc| Ok(Box::new(EguiApp::new(cc))))).await
    }

    /// Stops the app.
    pub fn destroy(&self) {
        self.runner.destroy();
    }

    /// True after a panic.
    pub fn has_panicked(&self) -> bool {
        self.runner.has_panicked()
    }

    /// The panic message, if there was one.
    pub fn panic_message(&self) -> Option<String> {
        self.runner.panic_summary().map(|s| s.message())
    }

    /// A one-line JSON status for tests: whether the scene was drawn, the backend, the
    /// viewport rectangle (CSS pixels), the CPU time per frame, history counts, the brush
    /// (sRGB color and radius in pixels), a document waiting to replace unsaved work, and the
    /// export or save running in the worker (`job`: what, stage, fraction; null when none), and
    /// the file being opened (`opening`: name, step, fraction; null when none), and the
    /// optimisation under way (`optimising`: pass, fraction, faces lowered; null when none),
    /// whether a relayout's scene is still being uploaded (`gpu_building`).
    pub fn status(&self) -> String {
        let Some(app) = self.runner.app_mut::<EguiApp>() else { return "{}".into() };
        let (drawn, backend) = (app.drawn, app.backend().to_string());
        let (rect, frame_ms) = app.viewport_and_frame_time();
        let viewport = if rect.is_finite() {
            format!("[{},{},{},{}]", rect.left(), rect.top(), rect.width(), rect.height())
        } else {
            "[0,0,0,0]".to_string()
        };
        match app.studio() {
            Some(s) => {
                let st = s.stats();
                let b = &s.brush;
                let pending = app.pending_replace().map_or_else(|| "null".to_string(), |n| format!("{n:?}"));
                let (n, median, max) = app.stroke_latency.summary();
                let (_, upload_median, upload_max) = app.upload_latency.summary();
                let latency = format!(
                    "{{\"frames\":{n},\"median_ms\":{median},\"max_ms\":{max},\"upload_median_ms\":{upload_median},\"upload_max_ms\":{upload_max}}}"
                );
                let pen = app.pen.latest().map_or_else(
                    || "null".to_string(),
                    |p| {
                        format!(
                            "{{\"pressure\":{},\"tilt\":[{},{}],\"kind\":\"{:?}\"}}",
                            p.pressure, p.tilt[0], p.tilt[1], p.kind
                        )
                    },
                );
                let job = app.job_progress().map_or_else(
                    || "null".to_string(),
                    |(doing, stage, fraction)| {
                        format!("{{\"doing\":{doing:?},\"stage\":{stage:?},\"fraction\":{fraction}}}")
                    },
                );
                let optimising = s.optimise_progress().map_or_else(
                    || "null".to_string(),
                    |p| {
                        format!(
                            "{{\"pass\":{},\"fraction\":{},\"faces_lowered\":{}}}",
                            p.pass, p.fraction, p.faces_lowered
                        )
                    },
                );
                let opening = app.opening_progress().map_or_else(
                    || "null".to_string(),
                    |(name, step, fraction)| format!("{{\"name\":{name:?},\"step\":{step:?},\"fraction\":{fraction}}}"),
                );
                format!(
                    "{{\"drawn\":{drawn},\"backend\":{backend:?},\"viewport\":{viewport},\"frame_ms\":{frame_ms},\"job\":{job},\"opening\":{opening},\"optimising\":{optimising},\"gpu_building\":{},\"faces\":{},\"samples\":{},\"sample_bytes\":{},\"atlas_bytes\":{},\"gpu_atlas_bytes\":{},\"levels\":{},\"undo\":{},\"redo\":{},\"layers\":{},\"brush\":[{},{},{},{}],\"pending_replace\":{pending},\"pen\":{pen},\"stroke_input_to_upload\":{latency},\"message\":{:?}}}",
                    app.gpu_building,
                    st.faces,
                    st.samples,
                    st.sample_bytes,
                    st.atlas_bytes,
                    app.gpu_atlas_bytes,
                    st.levels,
                    st.undo,
                    st.redo,
                    st.layers,
                    b.color[0],
                    b.color[1],
                    b.color[2],
                    b.radius_px,
                    s.message
                )
            }
            None => format!("{{\"drawn\":false,\"backend\":{backend:?},\"error\":true}}"),
        }
    }

    /// Sets the brush color (sRGB bytes) and radius in pixels (a hook for tests and scripts).
    pub fn set_brush(&self, r: u8, g: u8, b: u8, radius_px: f32) {
        if let Some(mut app) = self.runner.app_mut::<EguiApp>()
            && let Some(studio) = app.studio_mut()
        {
            studio.brush.color = [r, g, b];
            studio.brush.radius_px = radius_px;
            studio.brush.hardness = 0.9;
            studio.brush.flow = 1.0;
        }
    }

    /// One pointer sample from the page's own listener on the canvas (`pointerdown`,
    /// `pointermove` with `getCoalescedEvents()`, `pointerup`): position in CSS pixels from
    /// the canvas's top-left corner, pressure, tilt in degrees, `pointerType` and whether the
    /// primary button or the pen's tip is down. egui's own events carry none of this.
    #[expect(clippy::too_many_arguments, reason = "one Pointer Events sample, field by field")]
    pub fn pen_sample(&self, x: f32, y: f32, pressure: f32, tilt_x: f32, tilt_y: f32, pointer_type: &str, down: bool) {
        if let Some(mut app) = self.runner.app_mut::<EguiApp>() {
            app.pen.push(crate::pen::PenSample {
                pos: [x, y],
                pressure,
                tilt: [tilt_x, tilt_y],
                kind: crate::pen::PointerKind::parse(pointer_type),
                down,
            });
        }
    }

    /// Forgets the stroke latency timings (a hook for benchmarks: time one stroke).
    pub fn clear_latency(&self) {
        if let Some(mut app) = self.runner.app_mut::<EguiApp>() {
            app.stroke_latency.clear();
            app.upload_latency.clear();
        }
    }

    /// Sets what pen pressure does to the brush and its curve's exponent (a hook for tests).
    pub fn set_pressure(&self, size: bool, opacity: bool, gamma: f32) {
        if let Some(mut app) = self.runner.app_mut::<EguiApp>()
            && let Some(studio) = app.studio_mut()
        {
            studio.brush.pressure_size = size;
            studio.brush.pressure_opacity = opacity;
            studio.brush.pressure_gamma = gamma;
        }
    }

    /// The next record of the recovery journal, or `undefined` when everything is recorded
    /// (the page stores records in `IndexedDB`, keyed by generation and index, and drops
    /// older generations once a record says its generation is complete). Each call does a
    /// bounded amount of work: call it once per task.
    pub fn snapshot_record(&self) -> Option<SnapshotRecordJs> {
        let r = self.runner.app_mut::<EguiApp>()?.snapshot_record()?;
        Some(SnapshotRecordJs { generation: r.generation, index: r.index, complete: r.complete, bytes: r.bytes })
    }

    /// Writes the project file of the document and returns its length (a benchmark hook: the
    /// page times it): from the canvas's mip chain (what saving does), or, with `from_chain`
    /// false, rebuilt from a copy of the samples (what every snapshot did before the journal).
    pub fn project_file_len(&self, from_chain: bool) -> usize {
        self.runner
            .app_mut::<EguiApp>()
            .and_then(|a| a.studio().and_then(|s| s.project_file(from_chain).ok()))
            .map_or(0, |b| b.len())
    }

    /// True when the document has changes that were not saved (downloaded as a project):
    /// the page offers its recovery journal on the next load only then.
    pub fn unsaved(&self) -> bool {
        self.runner.app_mut::<EguiApp>().is_some_and(|a| a.studio().is_some_and(|s| a.files.unsaved(s)))
    }

    /// The current document's name.
    pub fn document_name(&self) -> String {
        self.runner.app_mut::<EguiApp>().and_then(|a| a.studio().map(|s| s.name.clone())).unwrap_or_default()
    }

    /// Doubles every face's resolution, as the panel's *refine all x2* does (a test hook).
    pub fn refine_all(&self) -> String {
        let Some(mut app) = self.runner.app_mut::<EguiApp>() else { return "the app is not running".into() };
        let Some(studio) = app.studio_mut() else { return "no document".into() };
        let r = studio.change_all_resolutions(true).err().map(|e| format!("{e:#}")).unwrap_or_default();
        app.request_repaint();
        r
    }

    /// Starts *optimise* to `max_error` as the panel's button does (a test hook); it runs in
    /// slices between frames (`status().optimising`).
    pub fn optimise(&self, max_error: f64) -> String {
        let Some(mut app) = self.runner.app_mut::<EguiApp>() else { return "the app is not running".into() };
        let Some(studio) = app.studio_mut() else { return "no document".into() };
        let r = studio.begin_optimise(max_error).err().map(|e| format!("{e:#}")).unwrap_or_default();
        app.request_repaint();
        r
    }

    /// Opens a file's bytes as a dropped file is: read and imported in the import Web Worker,
    /// then built in steps on the page (`status().opening` says how far it is; a failure is
    /// logged and shown in the status bar). `recovered`: a recovery journal, which stays
    /// marked unsaved once open.
    pub fn open_file(&self, name: &str, bytes: Vec<u8>, recovered: bool) {
        if let Some(mut app) = self.runner.app_mut::<EguiApp>() {
            app.open_in_background(name, bytes, Vec::new(), recovered);
            app.request_repaint();
        }
    }

    /// Opens a file's bytes (a mesh or a project, e.g. a recovery snapshot); returns an
    /// empty string on success, else the error. `recovered` marks the document unsaved.
    pub fn open_bytes(&self, name: &str, bytes: Vec<u8>, recovered: bool) -> String {
        let Some(mut app) = self.runner.app_mut::<EguiApp>() else { return "the app is not running".into() };
        app.open_bytes_as(name, Ok(bytes), &|_| None, recovered).unwrap_or_default()
    }
}
