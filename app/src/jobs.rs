//! Long file operations, *Export glTF* and *Save project*, run beside the UI: on a thread on
//! the desktop, and in the browser in a Web Worker that runs its own instance of this wasm
//! module (`web/worker.js`), so the page never freezes. Each works on its own copy of the
//! document taken when it starts, so the painter goes on meanwhile; the UI shows its stage and
//! fraction and can cancel it (the thread stops at its next progress report, the worker is
//! terminated at once).

use meshcolors_io::{ExportOptions, ExportedFile, IoError, Progress, ProjectRef};

/// What a job makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobKind {
    /// The glTF export (its files).
    Export,
    /// The project file (one file, `<name>.meshcolor.glb`).
    Save,
}

impl JobKind {
    /// What the UI calls it while it runs.
    pub fn doing(self) -> &'static str {
        match self {
            Self::Export => "Exporting glTF",
            Self::Save => "Saving the project",
        }
    }

    fn code(self) -> &'static str {
        match self {
            Self::Export => "export",
            Self::Save => "save",
        }
    }

    #[cfg_attr(not(target_arch = "wasm32"), allow(dead_code, reason = "the worker's (tested natively)"))]
    fn from_code(code: &str) -> Option<Self> {
        match code {
            "export" => Some(Self::Export),
            "save" => Some(Self::Save),
            _ => None,
        }
    }
}

/// The glTF export of `project` (its mip chain when at hand, else built): a layered document
/// exports its material channels too, as glTF PBR textures beside the base color.
pub fn export(
    project: ProjectRef<'_>,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<meshcolors_io::Export, IoError> {
    export_with_planes(project, None, options, progress)
}

/// [`export`] with the layer stack's material planes when they are at hand (a painting
/// canvas keeps them up to date with its stack), else composited from the stack.
pub fn export_with_planes(
    project: ProjectRef<'_>,
    planes: Option<&meshcolors::layers::MaterialPlanes>,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<meshcolors_io::Export, IoError> {
    let built;
    let chain = match project.chain {
        Some(chain) => chain,
        None => {
            progress.at("mip chain", 0.0)?;
            built = meshcolors::MipChain::new(project.colors.clone())?;
            &built
        }
    };
    let composited;
    let planes = match (project.layers, planes) {
        (Some(_), _) if !matches!(options.content, meshcolors_io::ExportContent::Atlas { .. }) => None,
        (Some(_), Some(planes)) => Some(planes),
        (Some((stack, _)), None) => {
            progress.at("material planes", 0.0)?;
            composited = meshcolors::layers::MaterialPlanes::build(stack, chain)?;
            Some(&composited)
        }
        (None, _) => None,
    };
    let material = planes.map(|planes| meshcolors_io::MaterialSource {
        planes,
        bump_depth: meshcolors::layers::bump_depth(chain.base().mesh()),
    });
    meshcolors_io::export_gltf_of_chain_with(chain, material.as_ref(), project.name, options, progress)
}

/// Runs a job on `project` (what both the thread and the worker call): the export's files, or
/// the project file named after the document.
pub fn run(
    kind: JobKind,
    project: ProjectRef<'_>,
    options: &ExportOptions,
    progress: &mut Progress<'_>,
) -> Result<Vec<ExportedFile>, IoError> {
    match kind {
        JobKind::Export => Ok(export(project, options, progress)?.files),
        JobKind::Save => {
            let bytes = meshcolors_io::write_project_ref_with(project, options, progress)?;
            Ok(vec![ExportedFile { name: crate::storage::project_file_name(project.name), bytes }])
        }
    }
}

/// How a job ended.
#[derive(Debug)]
pub enum JobOutcome {
    /// Its files.
    Done(Vec<ExportedFile>),
    /// Why it failed.
    Failed(String),
    /// Cancelled by the painter.
    Cancelled,
}

/// A running job.
pub struct Job {
    /// What it makes.
    pub kind: JobKind,
    /// The document revision it copied.
    pub revision: u64,
    /// Which document it copied (see `EguiApp`'s document generation).
    pub generation: u64,
    /// When it started.
    pub started: web_time::Instant,
    runner: Runner,
}

impl std::fmt::Debug for Job {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Job").field("kind", &self.kind).field("revision", &self.revision).finish_non_exhaustive()
    }
}

impl Job {
    /// Starts `kind` on a copy of `studio`'s document, with export `options`: an export's
    /// files are named after `name`, a project keeps the document's name. `repaint` is
    /// called whenever there is news (progress, the end).
    pub fn start(
        kind: JobKind,
        studio: &crate::studio::Studio,
        name: &str,
        options: ExportOptions,
        generation: u64,
        repaint: impl Fn() + Send + Sync + 'static,
    ) -> Result<Self, String> {
        let name = if kind == JobKind::Save { studio.name.clone() } else { name.to_string() };
        let runner = Runner::start(kind, studio, name, options, repaint)?;
        Ok(Self { kind, revision: studio.revision(), generation, started: web_time::Instant::now(), runner })
    }

    /// The stage it is in and the fraction of it done.
    pub fn progress(&self) -> (String, f64) {
        self.runner.progress()
    }

    /// Its outcome once it has ended (once).
    pub fn poll(&mut self) -> Option<JobOutcome> {
        self.runner.poll()
    }

    /// Stops it; [`Job::poll`] then says [`JobOutcome::Cancelled`].
    pub fn cancel(&mut self) {
        self.runner.cancel();
    }
}

#[cfg(not(target_arch = "wasm32"))]
mod platform {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, Mutex, PoisonError, mpsc};

    use super::{JobKind, JobOutcome, run};
    use meshcolors_io::{ExportOptions, IoError, Progress, ProjectRef};

    /// A thread with its own copy of the document.
    pub struct Runner {
        progress: Arc<Mutex<(String, f64)>>,
        cancel: Arc<AtomicBool>,
        done: mpsc::Receiver<JobOutcome>,
        ended: bool,
    }

    impl Runner {
        pub fn start(
            kind: JobKind,
            studio: &crate::studio::Studio,
            name: String,
            options: ExportOptions,
            repaint: impl Fn() + Send + Sync + 'static,
        ) -> Result<Self, String> {
            let chain = studio.canvas.chain().clone();
            let (base_color, adaptive_cap) = (studio.canvas.settings.base_color, studio.canvas.settings.adaptive_cap);
            let layers = studio.canvas.layers().cloned().zip(studio.canvas.active_layer());
            let progress = Arc::new(Mutex::new(("starting".to_string(), 0.0)));
            let cancel = Arc::new(AtomicBool::new(false));
            let (send, done) = mpsc::channel();
            let (p, c) = (Arc::clone(&progress), Arc::clone(&cancel));
            std::thread::Builder::new()
                .name(format!("{} {name}", kind.code()))
                .spawn(move || {
                    let project = ProjectRef {
                        colors: chain.base(),
                        chain: Some(&chain),
                        name: &name,
                        base_color,
                        adaptive_cap,
                        layers: layers.as_ref().map(|(stack, active)| (stack, *active)),
                    };
                    let mut report = Progress::new(|stage, fraction| {
                        *p.lock().unwrap_or_else(PoisonError::into_inner) = (stage.to_string(), fraction);
                        repaint();
                        !c.load(Ordering::Relaxed)
                    });
                    let outcome = match run(kind, project, &options, &mut report) {
                        Ok(files) => JobOutcome::Done(files),
                        Err(IoError::Cancelled) => JobOutcome::Cancelled,
                        Err(e) => JobOutcome::Failed(e.to_string()),
                    };
                    drop(send.send(outcome));
                    repaint();
                })
                .map_err(|e| format!("could not start a thread: {e}"))?;
            Ok(Self { progress, cancel, done, ended: false })
        }

        pub fn progress(&self) -> (String, f64) {
            self.progress.lock().unwrap_or_else(PoisonError::into_inner).clone()
        }

        pub fn poll(&mut self) -> Option<JobOutcome> {
            if self.ended {
                return None;
            }
            let outcome = match self.done.try_recv() {
                Ok(o) => o,
                Err(mpsc::TryRecvError::Empty) => return None,
                Err(mpsc::TryRecvError::Disconnected) => JobOutcome::Failed("the job's thread stopped".into()),
            };
            self.ended = true;
            Some(outcome)
        }

        pub fn cancel(&mut self) {
            self.cancel.store(true, Ordering::Relaxed);
        }
    }
}

#[cfg(target_arch = "wasm32")]
mod platform {
    use std::cell::RefCell;
    use std::rc::Rc;

    use wasm_bindgen::JsCast as _;
    use wasm_bindgen::prelude::*;

    use super::{JobKind, JobOutcome};
    use meshcolors_io::{ExportOptions, ExportedFile};

    #[derive(Default)]
    struct State {
        progress: (String, f64),
        outcome: Option<JobOutcome>,
    }

    /// A Web Worker running this module's [`super::run_job_in_worker`].
    pub struct Runner {
        worker: web_sys::Worker,
        state: Rc<RefCell<State>>,
        _on_message: Closure<dyn FnMut(web_sys::MessageEvent)>,
        _on_error: Closure<dyn FnMut(web_sys::ErrorEvent)>,
        ended: bool,
    }

    impl Runner {
        pub fn start(
            kind: JobKind,
            studio: &crate::studio::Studio,
            name: String,
            options: ExportOptions,
            repaint: impl Fn() + Send + Sync + 'static,
        ) -> Result<Self, String> {
            let err = |e: JsValue| format!("{e:?}");
            // The document as the recovery journal writes it (a few milliseconds per record).
            let journal = studio.journal_bytes().map_err(|e| format!("{e:#}"))?;
            let worker_options = web_sys::WorkerOptions::new();
            worker_options.set_type(web_sys::WorkerType::Module);
            let worker = web_sys::Worker::new_with_options("./web/worker.js", &worker_options).map_err(err)?;
            let state = Rc::new(RefCell::new(State { progress: ("starting".into(), 0.0), outcome: None }));
            let repaint = Rc::new(repaint);
            let (s, r) = (Rc::clone(&state), Rc::clone(&repaint));
            let on_message = Closure::<dyn FnMut(web_sys::MessageEvent)>::new(move |e: web_sys::MessageEvent| {
                let data = e.data();
                let get = |k: &str| js_sys::Reflect::get(&data, &JsValue::from_str(k)).unwrap_or(JsValue::UNDEFINED);
                let mut st = s.borrow_mut();
                if let Some(p) = get("progress").dyn_ref::<js_sys::Array>() {
                    st.progress = (p.get(0).as_string().unwrap_or_default(), p.get(1).as_f64().unwrap_or(0.0));
                } else if let Some(files) = get("files").dyn_ref::<js_sys::Array>() {
                    let files = files
                        .iter()
                        .map(|f| {
                            let f: js_sys::Array = f.unchecked_into();
                            ExportedFile {
                                name: f.get(0).as_string().unwrap_or_default(),
                                bytes: js_sys::Uint8Array::new(&f.get(1)).to_vec(),
                            }
                        })
                        .collect();
                    st.outcome = Some(JobOutcome::Done(files));
                } else {
                    let message = get("error").as_string().unwrap_or_else(|| "the worker sent nothing".into());
                    st.outcome = Some(JobOutcome::Failed(message));
                }
                drop(st);
                r();
            });
            let (s, r) = (Rc::clone(&state), Rc::clone(&repaint));
            let on_error = Closure::<dyn FnMut(web_sys::ErrorEvent)>::new(move |e: web_sys::ErrorEvent| {
                e.prevent_default();
                s.borrow_mut().outcome = Some(JobOutcome::Failed(format!("the worker failed: {}", e.message())));
                r();
            });
            worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
            worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
            let message = js_sys::Object::new();
            let set = |k: &str, v: &JsValue| js_sys::Reflect::set(&message, &JsValue::from_str(k), v).map(drop);
            let bytes = js_sys::Uint8Array::from(journal.as_slice());
            set("module", &wasm_bindgen::module())
                .and_then(|()| set("kind", &JsValue::from_str(kind.code())))
                .and_then(|()| set("name", &JsValue::from(name)))
                .and_then(|()| set("options", &JsValue::from_str(&super::options_code(&options))))
                .and_then(|()| set("journal", &bytes))
                .map_err(err)?;
            worker.post_message_with_transfer(&message, &js_sys::Array::of1(&bytes.buffer())).map_err(err)?;
            Ok(Self { worker, state, _on_message: on_message, _on_error: on_error, ended: false })
        }

        pub fn progress(&self) -> (String, f64) {
            self.state.borrow().progress.clone()
        }

        pub fn poll(&mut self) -> Option<JobOutcome> {
            if self.ended {
                return None;
            }
            let outcome = self.state.borrow_mut().outcome.take()?;
            self.ended = true;
            self.worker.terminate();
            Some(outcome)
        }

        pub fn cancel(&mut self) {
            self.worker.terminate();
            self.state.borrow_mut().outcome = Some(JobOutcome::Cancelled);
        }
    }

    impl Drop for Runner {
        fn drop(&mut self) {
            self.worker.terminate();
        }
    }
}

use platform::Runner;

/// The export options a worker is given, as text: the fields the app sets
/// ([`crate::storage::FileState::export_options`]); the rest are the defaults.
#[cfg_attr(not(target_arch = "wasm32"), allow(dead_code, reason = "the worker's (tested natively)"))]
fn options_code(o: &ExportOptions) -> String {
    let content = match o.content {
        meshcolors_io::ExportContent::Atlas { level } => format!("atlas{level}"),
        meshcolors_io::ExportContent::VertexColors => "vertex".into(),
        meshcolors_io::ExportContent::PlainMesh => "plain".into(),
    };
    format!("{content} {} {} {}", u8::from(o.unlit), u8::from(o.all_levels), u8::from(o.binary))
}

/// [`options_code`] read back.
#[cfg_attr(not(target_arch = "wasm32"), allow(dead_code, reason = "the worker's (tested natively)"))]
fn options_from_code(code: &str) -> Option<ExportOptions> {
    let mut it = code.split(' ');
    let content = match it.next()? {
        "vertex" => meshcolors_io::ExportContent::VertexColors,
        "plain" => meshcolors_io::ExportContent::PlainMesh,
        a => meshcolors_io::ExportContent::Atlas { level: a.strip_prefix("atlas")?.parse().ok()? },
    };
    let mut flag = || it.next().map(|f| f == "1");
    Some(ExportOptions { content, unlit: flag()?, all_levels: flag()?, binary: flag()?, ..ExportOptions::default() })
}

/// The worker's entry (`web/worker.js`): runs `kind` ("export" or "save") on the document in
/// `journal` (recovery journal records) named `name` with the export options `options` (see
/// [`options_code`]), telling `progress(stage, fraction)` how far it is (at most about a
/// hundred times a stage). Returns the files as `[name, bytes]` pairs.
#[cfg(target_arch = "wasm32")]
#[wasm_bindgen::prelude::wasm_bindgen]
pub fn run_job_in_worker(
    kind: &str,
    name: &str,
    journal: &[u8],
    options: &str,
    progress: &js_sys::Function,
) -> Result<js_sys::Array, wasm_bindgen::JsValue> {
    use wasm_bindgen::JsValue;
    let fail = |e: &dyn std::fmt::Display| JsValue::from_str(&e.to_string());
    let kind = JobKind::from_code(kind).ok_or_else(|| fail(&format!("unknown job {kind}")))?;
    let options = options_from_code(options).ok_or_else(|| fail(&format!("bad export options {options}")))?;
    let mut project = meshcolors_io::read_journal(journal).map_err(|e| fail(&e))?;
    name.clone_into(&mut project.name);
    let mut last = (String::new(), -1.0);
    let mut report = Progress::new(|stage, fraction| {
        if stage != last.0 || fraction - last.1 >= 0.01 {
            last = (stage.to_string(), fraction);
            drop(progress.call2(&JsValue::NULL, &JsValue::from_str(stage), &JsValue::from_f64(fraction)));
        }
        true
    });
    let files = run(kind, project.as_ref(), &options, &mut report).map_err(|e| fail(&e))?;
    let out = js_sys::Array::new();
    for f in files {
        out.push(&js_sys::Array::of2(&JsValue::from_str(&f.name), &js_sys::Uint8Array::from(f.bytes.as_slice())));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn export_options_survive_the_trip_to_the_worker() {
        for content in [
            meshcolors_io::ExportContent::Atlas { level: 0 },
            meshcolors_io::ExportContent::Atlas { level: 3 },
            meshcolors_io::ExportContent::VertexColors,
            meshcolors_io::ExportContent::PlainMesh,
        ] {
            for bits in 0..8u8 {
                let o = ExportOptions {
                    content,
                    unlit: bits & 1 != 0,
                    all_levels: bits & 2 != 0,
                    binary: bits & 4 != 0,
                    ..ExportOptions::default()
                };
                assert_eq!(options_from_code(&options_code(&o)), Some(o));
            }
        }
        assert_eq!(options_from_code("atlas 1 1"), None);
        assert_eq!(options_from_code("mesh 0 0 0"), None);
    }
}
