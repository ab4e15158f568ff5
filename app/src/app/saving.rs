//! Saving and exporting beside the UI (jobs with progress and Cancel), where the files go,
//! autosave and the recovery of unsaved work.

use super::EguiApp;

/// Where a finished job's files go.
#[derive(Debug, Clone)]
pub(super) enum JobTarget {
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
    pub(super) fn project_path(&self) -> Option<&std::path::Path> {
        match self {
            #[cfg(not(target_arch = "wasm32"))]
            JobTarget::ProjectFile(path) => Some(path),
            JobTarget::ThenOpen(t) => t.project_path(),
            _ => None,
        }
    }
}

impl EguiApp {
    /// The next record of the recovery journal, if any (the browser's page stores them in
    /// `IndexedDB` after strokes and on `pagehide`, one record per task).
    pub fn snapshot_record(&mut self) -> Option<meshcolors_io::SnapshotRecord> {
        let studio = self.studio.as_mut()?;
        match studio.snapshot_record() {
            Ok(r) => r,
            Err(e) => {
                log::error!("recovery snapshot failed: {e:#}");
                None
            }
        }
    }

    /// Browser: nothing here, the page keeps the recovery journal in `IndexedDB`.
    #[cfg(target_arch = "wasm32")]
    pub(super) fn autosave(&mut self, _ctx: &egui::Context, _now: f64) {}

    /// Desktop: writes the recovery journal when the interval has passed, and asks for a
    /// repaint when the next one is due.
    #[cfg(not(target_arch = "wasm32"))]
    pub(super) fn autosave(&mut self, ctx: &egui::Context, now: f64) {
        let Some(studio) = &mut self.studio else { return };
        if self.files.unsaved(studio) && self.files.autosave_minutes > 0.0 {
            let due = self.files.last_autosave + f64::from(self.files.autosave_minutes) * 60.0 - now;
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(due.clamp(0.5, 3600.0)));
        }
        let r = self.files.autosave(studio, now);
        self.report(r);
    }

    pub(super) fn save(&mut self) {
        self.save_then(false);
    }

    /// Starts saving the project (beside the file in the file bar on the desktop, a download in
    /// the browser); `then_open`: the document waiting for the answer about unsaved work opens
    /// once the save went through.
    pub(super) fn save_then(&mut self, then_open: bool) {
        let Some(studio) = &self.studio else { return };
        #[cfg(not(target_arch = "wasm32"))]
        let target =
            {
                // The project goes beside the file in the file bar as `<stem>.meshcolor.glb` (never
                // over an imported mesh or an export).
                let typed = self.files.path.trim();
                JobTarget::ProjectFile(std::path::PathBuf::from(crate::storage::project_file_name(
                    if typed.is_empty() { &studio.name } else { typed },
                )))
            };
        #[cfg(target_arch = "wasm32")]
        let target = JobTarget::Downloads;
        let target = if then_open { JobTarget::ThenOpen(Box::new(target)) } else { target };
        let name = studio.name.clone();
        self.start_job(crate::jobs::JobKind::Save, &name, meshcolors_io::ExportOptions::default(), target);
    }

    /// Starts `kind` on a copy of the document (files named after `name`), unless a job runs.
    pub(super) fn start_job(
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

    /// The running job, if any: what it does, its stage and the fraction of it done.
    pub fn job_progress(&self) -> Option<(&'static str, String, f64)> {
        self.job.as_ref().map(|(job, _)| {
            let (stage, fraction) = job.progress();
            (job.kind.doing(), stage, fraction)
        })
    }

    /// Takes a finished job's files where they go.
    pub(super) fn finish_job(&mut self) {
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
    pub(super) fn place_files(
        &self,
        files: &[meshcolors_io::ExportedFile],
        target: &JobTarget,
    ) -> anyhow::Result<String> {
        let bytes: usize = files.iter().map(|f| f.bytes.len()).sum();
        match target {
            #[cfg(target_arch = "wasm32")]
            JobTarget::Downloads => {
                for f in files {
                    let mime = if f.name.ends_with(".png") { "image/png" } else { "model/gltf-binary" };
                    crate::storage::download(&f.name, &f.bytes, mime)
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
                crate::storage::write_file(path, &f.bytes)?;
                Ok(format!("saved {} ({bytes} bytes)", path.display()))
            }
            #[cfg(not(target_arch = "wasm32"))]
            JobTarget::ExportFolder(dir) => {
                for f in files {
                    crate::storage::write_file(&dir.join(&f.name), &f.bytes)?;
                }
                Ok(format!("exported {} file(s) ({bytes} bytes) to {}", files.len(), dir.display()))
            }
            JobTarget::ThenOpen(t) => self.place_files(files, t),
        }
    }

    /// Saves the project where the system's save dialog says (desktop).
    #[cfg(not(target_arch = "wasm32"))]
    pub(super) fn save_as(&mut self) {
        let Some(studio) = &self.studio else { return };
        let typed = std::path::PathBuf::from(self.files.path.trim());
        let mut dialog = rfd::FileDialog::new()
            .set_title("Save the project")
            .set_file_name(crate::storage::project_file_name(&studio.name))
            .add_filter("Meshcolor project", &["glb"]);
        if let Some(dir) = typed.parent().filter(|d| d.is_dir()) {
            dialog = dialog.set_directory(dir);
        }
        let Some(mut path) = dialog.save_file() else { return };
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        path.set_file_name(crate::storage::project_file_name(&name));
        self.files.path = path.display().to_string();
        self.save();
    }

    pub(super) fn export(&mut self) {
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

    pub(super) fn recovery_window(&mut self, ctx: &egui::Context) {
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
