//! Opening a file without freezing the UI. The file is read and imported beside the UI (on
//! the desktop a thread, in the browser the Web Worker of `web/worker.js`, which hands the
//! document back as transferred typed arrays, [`meshcolors_io::ProjectParts`]); then the
//! studio is made from it in steps ([`StudioBuild`]: the mesh's topology, the canvas, the
//! atlas), which the browser's page runs one per frame. Meanwhile the current document stays
//! open and editable, and the UI shows the step and can cancel.

use meshcolors::atlas::AtlasLimits;
use meshcolors::layers::{LayerId, LayerStack};
use meshcolors::paint::Canvas;
use meshcolors::{LinearRgba, MeshColors, Resolution, Rgba16};
use meshcolors_io::{ImportReport, ProjectParts};

use crate::document::Document;
use crate::studio::Studio;

/// The status-bar line after an import (its warnings are also logged).
pub fn import_message(name: &str, r: &ImportReport) -> String {
    let mut message = format!(
        "imported {} {name}: {} faces ({} welded vertices, {} textured faces baked), {} samples",
        r.format.name(),
        r.faces,
        r.welded,
        r.bake.textured_faces,
        r.samples
    );
    for w in &r.warnings {
        log::warn!("{name}: {w}");
    }
    match r.warnings.as_slice() {
        [] => {}
        [only] => message.push_str(&format!("; warning: {only}")),
        [first, rest @ ..] => message.push_str(&format!("; warning: {first} (and {} more)", rest.len())),
    }
    message
}

/// What is left to do of a [`StudioBuild`].
enum BuildStage {
    /// The document as flat arrays (its mesh's topology is not built yet).
    Parts(ProjectParts),
    /// The mesh colors.
    Colors(MeshColors<Rgba16>),
    /// The canvas, without its atlas.
    Canvas(Box<Canvas>),
    /// Done (or failed).
    Done,
}

/// An opened document made into a [`Studio`] in steps, each a bounded piece of work: reading
/// the mesh (its edges and neighbours), preparing the canvas (mip chain, picking hierarchy),
/// building the atlas.
pub struct StudioBuild {
    stage: BuildStage,
    name: String,
    base_color: LinearRgba,
    adaptive_cap: Option<Resolution>,
    /// The layer stack and its active layer, when the document has layers.
    layers: Option<(LayerStack, LayerId)>,
    message: String,
    limits: AtlasLimits,
}

impl StudioBuild {
    /// The steps from an opened document.
    pub fn from_document(doc: Document, limits: AtlasLimits) -> Self {
        let project = doc.project;
        let message = doc.import.as_ref().map(|r| import_message(&project.name, r)).unwrap_or_default();
        Self {
            stage: BuildStage::Colors(project.colors),
            name: project.name,
            base_color: project.base_color,
            adaptive_cap: project.adaptive_cap,
            layers: project.layers,
            message,
            limits,
        }
    }

    /// The steps from a document handed over as flat arrays, with its status-bar `message`.
    pub fn from_parts(parts: ProjectParts, message: String, limits: AtlasLimits) -> Self {
        let (name, adaptive_cap) = (parts.name.clone(), parts.adaptive_cap.and_then(|k| Resolution::from_log2(k).ok()));
        Self {
            base_color: LinearRgba(parts.base_color),
            stage: BuildStage::Parts(parts),
            name,
            adaptive_cap,
            layers: None,
            message,
            limits,
        }
    }

    /// What the next step does, and the fraction of the steps done before it.
    pub fn next_step(&self) -> (&'static str, f64) {
        match self.stage {
            BuildStage::Parts(_) => ("reading the mesh", 0.0),
            BuildStage::Colors(_) => ("preparing the canvas", 1.0 / 3.0),
            BuildStage::Canvas(_) | BuildStage::Done => ("building the atlas", 2.0 / 3.0),
        }
    }

    /// Does the next step: `Ok(None)` while steps remain, the studio after the last.
    pub fn step(&mut self) -> anyhow::Result<Option<Studio>> {
        match std::mem::replace(&mut self.stage, BuildStage::Done) {
            BuildStage::Parts(parts) => {
                let project = parts.into_project().map_err(|e| anyhow::anyhow!("opening {}: {e}", self.name))?;
                self.layers = project.layers;
                self.stage = BuildStage::Colors(project.colors);
                Ok(None)
            }
            BuildStage::Colors(colors) => {
                let mut canvas = Studio::prepare_canvas(colors)?;
                if let Some((stack, active)) = self.layers.take() {
                    canvas.install_layers(stack, active).map_err(|e| anyhow::anyhow!("opening {}: {e}", self.name))?;
                }
                self.stage = BuildStage::Canvas(Box::new(canvas));
                Ok(None)
            }
            BuildStage::Canvas(canvas) => {
                let mut studio = Studio::with_canvas(*canvas, &self.name, self.limits)?;
                studio.canvas.settings.base_color = self.base_color;
                studio.canvas.settings.adaptive_cap = self.adaptive_cap;
                studio.message = std::mem::take(&mut self.message);
                Ok(Some(studio))
            }
            BuildStage::Done => Err(anyhow::anyhow!("{} was already opened", self.name)),
        }
    }
}

/// A file being opened beside the UI.
pub struct Opening {
    /// The file's name.
    pub name: String,
    /// Its path (desktop), for the file bar and the recent files.
    pub path: Option<String>,
    /// A recovery journal (the document stays marked unsaved once open).
    pub recovered: bool,
    /// When it started.
    pub started: web_time::Instant,
    runner: platform::Runner,
}

impl std::fmt::Debug for Opening {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Opening").field("name", &self.name).finish_non_exhaustive()
    }
}

impl Opening {
    /// Starts opening the file at `path` (with the files it refers to beside it) on a thread,
    /// for a device with atlas `limits`; `repaint` is called when there is news.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn start_path(
        path: &std::path::Path,
        limits: AtlasLimits,
        repaint: impl Fn() + Send + Sync + 'static,
    ) -> Result<Self, String> {
        let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let runner = platform::Runner::start(path.to_path_buf(), name.clone(), limits, repaint)?;
        Ok(Self {
            name,
            path: Some(path.display().to_string()),
            recovered: false,
            started: web_time::Instant::now(),
            runner,
        })
    }

    /// Starts opening `bytes` named `name` (with the files chosen with it; `recovered`: a
    /// recovery journal) in a Web Worker, for a device with atlas `limits`; `repaint` is
    /// called when there is news.
    #[cfg(target_arch = "wasm32")]
    pub fn start_bytes(
        name: &str,
        bytes: Vec<u8>,
        companions: Vec<(String, Vec<u8>)>,
        recovered: bool,
        limits: AtlasLimits,
        repaint: impl Fn() + 'static,
    ) -> Result<Self, String> {
        let runner = platform::Runner::start(name, bytes, companions, limits, repaint)?;
        Ok(Self { name: name.to_string(), path: None, recovered, started: web_time::Instant::now(), runner })
    }

    /// The step it is in and the fraction of the whole open done.
    pub fn progress(&self) -> (String, f64) {
        self.runner.progress()
    }

    /// The studio (or why opening failed) once it is ready, once. In the browser each call
    /// does at most one step of the page's share.
    pub fn poll(&mut self) -> Option<anyhow::Result<Studio>> {
        self.runner.poll()
    }
}

/// The import's share of the progress bar (the rest is the [`StudioBuild`] steps).
const IMPORT_SHARE: f64 = 0.5;

/// The overall fraction when `build` is next.
fn build_progress(build: &StudioBuild) -> (String, f64) {
    let (step, done) = build.next_step();
    (step.to_string(), IMPORT_SHARE + (1.0 - IMPORT_SHARE) * done)
}

#[cfg(not(target_arch = "wasm32"))]
mod platform {
    use std::sync::{Arc, Mutex, PoisonError, mpsc};

    use meshcolors::atlas::AtlasLimits;

    use super::{StudioBuild, build_progress};
    use crate::studio::Studio;

    /// A thread that reads, imports and builds the studio.
    pub struct Runner {
        progress: Arc<Mutex<(String, f64)>>,
        done: mpsc::Receiver<anyhow::Result<Studio>>,
    }

    impl Runner {
        pub fn start(
            path: std::path::PathBuf,
            name: String,
            limits: AtlasLimits,
            repaint: impl Fn() + Send + Sync + 'static,
        ) -> Result<Self, String> {
            let progress = Arc::new(Mutex::new(("reading and importing".to_string(), 0.0)));
            let (send, done) = mpsc::channel();
            let p = Arc::clone(&progress);
            std::thread::Builder::new()
                .name("open".into())
                .spawn(move || {
                    let opened = (|| {
                        let bytes =
                            std::fs::read(&path).map_err(|e| anyhow::anyhow!("reading {}: {e}", path.display()))?;
                        let doc = crate::document::open(
                            &name,
                            &bytes,
                            &crate::document::resolver(&path),
                            &meshcolors_io::ImportOptions::default(),
                        )
                        .map_err(|e| anyhow::anyhow!("opening {name}: {e}"))?;
                        let mut build = StudioBuild::from_document(doc, limits);
                        loop {
                            *p.lock().unwrap_or_else(PoisonError::into_inner) = build_progress(&build);
                            repaint();
                            if let Some(studio) = build.step()? {
                                return Ok(studio);
                            }
                        }
                    })();
                    // The receiver is gone when the painter cancelled: what was made is dropped.
                    drop(send.send(opened));
                    repaint();
                })
                .map_err(|e| format!("could not start a thread to open it: {e}"))?;
            Ok(Self { progress, done })
        }

        pub fn progress(&self) -> (String, f64) {
            self.progress.lock().unwrap_or_else(PoisonError::into_inner).clone()
        }

        pub fn poll(&mut self) -> Option<anyhow::Result<Studio>> {
            match self.done.try_recv() {
                Ok(result) => Some(result),
                Err(mpsc::TryRecvError::Empty) => None,
                Err(mpsc::TryRecvError::Disconnected) => {
                    Some(Err(anyhow::anyhow!("the importer stopped unexpectedly")))
                }
            }
        }
    }
}

#[cfg(target_arch = "wasm32")]
mod platform {
    use std::cell::RefCell;
    use std::rc::Rc;

    use meshcolors::atlas::AtlasLimits;
    use meshcolors_io::ProjectParts;
    use wasm_bindgen::JsCast as _;
    use wasm_bindgen::prelude::*;

    use super::{IMPORT_SHARE, StudioBuild, build_progress};
    use crate::studio::Studio;

    /// What the worker sent so far.
    enum Received {
        Nothing,
        Parts(ProjectParts, String),
        Failed(String),
    }

    struct State {
        progress: (String, f64),
        received: Received,
    }

    /// The import worker, then the page's steps.
    pub struct Runner {
        worker: web_sys::Worker,
        state: Rc<RefCell<State>>,
        build: Option<StudioBuild>,
        limits: AtlasLimits,
        repaint: Rc<dyn Fn()>,
        _on_message: Closure<dyn FnMut(web_sys::MessageEvent)>,
        _on_error: Closure<dyn FnMut(web_sys::ErrorEvent)>,
        ended: bool,
    }

    /// The field `key` of the JavaScript object `parts` (undefined when it has none).
    fn field(parts: &JsValue, key: &str) -> JsValue {
        js_sys::Reflect::get(parts, &JsValue::from_str(key)).unwrap_or(JsValue::UNDEFINED)
    }

    /// The worker's `parts` message read back (see [`super::open_in_worker`]).
    fn parts_from_js(parts: &JsValue) -> Result<(ProjectParts, String), String> {
        let f64s = |k: &str| field(parts, k).dyn_into::<js_sys::Float64Array>().map(|a| a.to_vec());
        let missing = |k: &str| format!("the import worker's document has no {k}");
        let normals = field(parts, "normals");
        let parts_out = ProjectParts {
            positions: f64s("positions").map_err(|_| missing("positions"))?,
            normals: if normals.is_null() || normals.is_undefined() {
                None
            } else {
                Some(f64s("normals").map_err(|_| missing("normals"))?)
            },
            faces: field(parts, "faces").dyn_into::<js_sys::Uint32Array>().map_err(|_| missing("faces"))?.to_vec(),
            resolutions: field(parts, "resolutions")
                .dyn_into::<js_sys::Uint8Array>()
                .map_err(|_| missing("resolutions"))?
                .to_vec(),
            samples: field(parts, "samples")
                .dyn_into::<js_sys::Uint16Array>()
                .map_err(|_| missing("samples"))?
                .to_vec(),
            name: field(parts, "name").as_string().ok_or_else(|| missing("name"))?,
            base_color: {
                let c = f64s("baseColor").map_err(|_| missing("base color"))?;
                <[f64; 4]>::try_from(c.as_slice()).map_err(|_| missing("four base color channels"))?
            },
            adaptive_cap: field(parts, "adaptiveCap").as_f64().and_then(|k| u8::try_from(k as i64).ok()),
            layers: match field(parts, "layers").as_string() {
                None => None,
                Some(json) => Some((
                    json,
                    field(parts, "layerSamples")
                        .dyn_into::<js_sys::Uint8Array>()
                        .map_err(|_| missing("layer samples"))?
                        .to_vec(),
                )),
            },
        };
        Ok((parts_out, field(parts, "message").as_string().unwrap_or_default()))
    }

    impl Runner {
        pub fn start(
            name: &str,
            bytes: Vec<u8>,
            companions: Vec<(String, Vec<u8>)>,
            limits: AtlasLimits,
            repaint: impl Fn() + 'static,
        ) -> Result<Self, String> {
            let err = |e: JsValue| format!("{e:?}");
            let worker_options = web_sys::WorkerOptions::new();
            worker_options.set_type(web_sys::WorkerType::Module);
            let worker = web_sys::Worker::new_with_options("./web/worker.js", &worker_options).map_err(err)?;
            let state = Rc::new(RefCell::new(State {
                progress: ("reading and importing".into(), 0.0),
                received: Received::Nothing,
            }));
            let repaint: Rc<dyn Fn()> = Rc::new(repaint);
            let (s, r) = (Rc::clone(&state), Rc::clone(&repaint));
            let on_message = Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |e: web_sys::MessageEvent| {
                let data = e.data();
                let mut st = s.borrow_mut();
                if let Some(p) = field(&data, "progress").dyn_ref::<js_sys::Array>() {
                    let fraction = p.get(1).as_f64().unwrap_or(0.0);
                    st.progress = (p.get(0).as_string().unwrap_or_default(), IMPORT_SHARE * fraction);
                } else {
                    let parts = field(&data, "parts");
                    st.received = if parts.is_object() {
                        match parts_from_js(&parts) {
                            Ok((p, message)) => Received::Parts(p, message),
                            Err(e) => Received::Failed(e),
                        }
                    } else {
                        Received::Failed(
                            field(&data, "error").as_string().unwrap_or_else(|| "the worker sent nothing".into()),
                        )
                    };
                }
                drop(st);
                r();
            });
            let (s, r) = (Rc::clone(&state), Rc::clone(&repaint));
            let on_error = Closure::<dyn FnMut(web_sys::ErrorEvent)>::new(move |e: web_sys::ErrorEvent| {
                e.prevent_default();
                s.borrow_mut().received = Received::Failed(format!("the import worker failed: {}", e.message()));
                r();
            });
            worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
            worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
            let message = js_sys::Object::new();
            let set = |k: &str, v: &JsValue| js_sys::Reflect::set(&message, &JsValue::from_str(k), v).map(drop);
            let transfer = js_sys::Array::new();
            let main = js_sys::Uint8Array::from(bytes.as_slice());
            drop(bytes);
            transfer.push(&main.buffer());
            let others = js_sys::Array::new();
            for (n, b) in companions {
                let b = js_sys::Uint8Array::from(b.as_slice());
                transfer.push(&b.buffer());
                others.push(&js_sys::Array::of2(&JsValue::from_str(&n), &b));
            }
            set("module", &wasm_bindgen::module())
                .and_then(|()| set("open", &JsValue::from_str(name)))
                .and_then(|()| set("bytes", &main))
                .and_then(|()| set("companions", &others))
                .map_err(err)?;
            worker.post_message_with_transfer(&message, &transfer).map_err(err)?;
            Ok(Self {
                worker,
                state,
                build: None,
                limits,
                repaint,
                _on_message: on_message,
                _on_error: on_error,
                ended: false,
            })
        }

        pub fn progress(&self) -> (String, f64) {
            match &self.build {
                Some(b) => build_progress(b),
                None => self.state.borrow().progress.clone(),
            }
        }

        pub fn poll(&mut self) -> Option<anyhow::Result<Studio>> {
            if self.ended {
                return None;
            }
            if let Some(build) = &mut self.build {
                // One step per frame, so that the page draws between them.
                let stepped = build.step();
                (self.repaint)();
                return match stepped {
                    Ok(None) => None,
                    Ok(Some(studio)) => {
                        self.ended = true;
                        Some(Ok(studio))
                    }
                    Err(e) => {
                        self.ended = true;
                        Some(Err(e))
                    }
                };
            }
            match std::mem::replace(&mut self.state.borrow_mut().received, Received::Nothing) {
                Received::Nothing => None,
                Received::Parts(parts, message) => {
                    self.worker.terminate();
                    self.build = Some(StudioBuild::from_parts(parts, message, self.limits));
                    (self.repaint)();
                    None
                }
                Received::Failed(e) => {
                    self.ended = true;
                    self.worker.terminate();
                    Some(Err(anyhow::anyhow!(e)))
                }
            }
        }
    }

    impl Drop for Runner {
        fn drop(&mut self) {
            self.worker.terminate();
        }
    }
}

/// The import worker's entry (`web/worker.js`): opens `bytes` named `name` (a mesh file, a
/// project or a journal; `companions` are `[name, bytes]` pairs of the files chosen with it)
/// and returns the document as an object of typed arrays (`positions`, `normals` or null,
/// `faces`, `resolutions`, `samples`, `baseColor`) with its `name`, `adaptiveCap` (absent
/// when none) and the status-bar `message`. `progress(stage, fraction)` hears how far it is.
#[cfg(target_arch = "wasm32")]
#[wasm_bindgen::prelude::wasm_bindgen]
pub fn open_in_worker(
    name: &str,
    bytes: &[u8],
    companions: &js_sys::Array,
    progress: &js_sys::Function,
) -> Result<js_sys::Object, wasm_bindgen::JsValue> {
    use wasm_bindgen::JsValue;
    let report = |stage: &str, fraction: f64| {
        drop(progress.call2(&JsValue::NULL, &JsValue::from_str(stage), &JsValue::from_f64(fraction)));
    };
    let others: Vec<(String, Vec<u8>)> = companions
        .iter()
        .map(|pair| {
            let pair: js_sys::Array = wasm_bindgen::JsCast::unchecked_into(pair);
            (pair.get(0).as_string().unwrap_or_default(), js_sys::Uint8Array::new(&pair.get(1)).to_vec())
        })
        .collect();
    report("reading and importing", 0.0);
    let resolve = crate::document::companion_resolver(others);
    let doc = crate::document::open(name, bytes, &resolve, &meshcolors_io::ImportOptions::default())
        .map_err(|e| JsValue::from_str(&format!("opening {name}: {e}")))?;
    report("handing the document over", 0.9);
    let message = doc.import.as_ref().map(|r| import_message(&doc.project.name, r)).unwrap_or_default();
    let parts = ProjectParts::of(&doc.project);
    drop(doc);
    let out = js_sys::Object::new();
    let set = |k: &str, v: &JsValue| drop(js_sys::Reflect::set(&out, &JsValue::from_str(k), v));
    set("positions", &js_sys::Float64Array::from(parts.positions.as_slice()));
    set("normals", &parts.normals.as_deref().map_or(JsValue::NULL, |n| js_sys::Float64Array::from(n).into()));
    set("faces", &js_sys::Uint32Array::from(parts.faces.as_slice()));
    set("resolutions", &js_sys::Uint8Array::from(parts.resolutions.as_slice()));
    set("samples", &js_sys::Uint16Array::from(parts.samples.as_slice()));
    set("baseColor", &js_sys::Float64Array::from(parts.base_color.as_slice()));
    set("name", &JsValue::from_str(&parts.name));
    if let Some(k) = parts.adaptive_cap {
        set("adaptiveCap", &JsValue::from(k));
    }
    if let Some((json, bytes)) = &parts.layers {
        set("layers", &JsValue::from_str(json));
        set("layerSamples", &js_sys::Uint8Array::from(bytes.as_slice()));
    }
    set("message", &JsValue::from_str(&message));
    Ok(out)
}
