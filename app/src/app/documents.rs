//! Opening documents: dropped and chosen files, paths, opening on a worker with progress,
//! and asking before unsaved work is replaced.

use crate::studio::Studio;
use egui::{Key, Modifiers};
use meshcolors::atlas::AtlasLimits;

use super::{EguiApp, PendingFile, PendingReplace, ReplaceChoice, dropped_name};

impl EguiApp {
    /// Opens a file dropped on the window (natively at once; in the browser once it is read,
    /// with the other files dropped with it as what it refers to).
    pub(super) fn open_dropped_files(&mut self, ctx: &egui::Context) {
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
    pub(super) fn choose_file_to_open(&mut self, ctx: &egui::Context) {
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
            let r = crate::storage::pick_files(move |files| {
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

    /// [`EguiApp::open_bytes`]; `recovered` marks the document unsaved once it is open (a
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
    pub(super) fn atlas_limits(&self) -> AtlasLimits {
        self.studio.as_ref().map_or(AtlasLimits::WEBGL2, Studio::limits)
    }

    /// Makes an opened studio the document, or reports why opening failed (the current
    /// document stays open then). Returns the error message, if any.
    /// With unsaved changes in the current document, the opened one waits for the user's
    /// answer ([`EguiApp::replace_window`]) instead.
    pub(super) fn install(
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

    /// Makes `p` the document. The brush, tool, recent colors, symmetry and view settings stay
    /// as the painter set them; the camera frames the new mesh.
    pub(super) fn replace_document(&mut self, p: PendingReplace) {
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
    pub(super) fn replace_window(&mut self, ctx: &egui::Context) {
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
    /// thread; `poll_opening` installs it when it is ready. The current document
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
    pub(super) fn refuse_second_open(&mut self, name: &str) -> bool {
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
    pub(super) fn poll_opening(&mut self, ctx: &egui::Context) {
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
    pub(super) fn finish_opening(&mut self) -> Option<Result<(), String>> {
        let result = self.opening.as_mut()?.poll()?;
        let o = self.opening.take()?;
        // Recent files gain it once it is the document (it may wait for an answer first).
        match self.install(&o.name, result, o.path, o.recovered) {
            None => Some(Ok(())),
            Some(message) => Some(Err(message)),
        }
    }
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::super::EguiApp;
    use crate::studio::Studio;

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
