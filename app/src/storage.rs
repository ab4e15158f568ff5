//! Where the app's files go: open, save the project, export glTF, autosave and recovery.
//!
//! Natively every save goes through [`meshcolors_io::save_atomic`] (temporary file,
//! flush, rename), and autosave keeps a recovery journal ([`meshcolors_io::JournalWriter`]) every N
//! minutes while there are unsaved changes: a base written atomically, then the faces changed
//! since appended; the next start offers it. In the browser, saving and exporting are
//! downloads, and the same journal's records live in `IndexedDB` (written by `index.html`
//! from [`crate::EguiApp::snapshot_record`], one short record at a time, after strokes and
//! on `pagehide`).

use meshcolors_io::{ExportContent, ExportOptions};

use crate::studio::Studio;

/// How a project file's name ends: a project is a GLB (any glTF viewer shows its mesh), named
/// apart from exports so that the two are never mistaken or overwrite each other.
pub const PROJECT_SUFFIX: &str = ".meshcolor.glb";

/// The project file name for a document named or opened as `name` (a file name or path):
/// `name` itself when it already ends in [`PROJECT_SUFFIX`], else `<stem>.meshcolor.glb`
/// beside it (`bunny.ply` and `bunny.glb` both save to `bunny.meshcolor.glb`).
pub fn project_file_name(name: &str) -> String {
    if name.to_ascii_lowercase().ends_with(PROJECT_SUFFIX) {
        return name.to_string();
    }
    let base = name.rsplit(['/', '\\']).next().unwrap_or(name);
    let dir = &name[..name.len() - base.len()];
    format!("{dir}{}{PROJECT_SUFFIX}", crate::document::stem(base))
}

/// What "Export" writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// The atlas as a base-color texture.
    Atlas,
    /// Vertex colors (`COLOR_0`).
    VertexColors,
    /// The mesh only.
    Plain,
}

impl ExportFormat {
    /// Every format, in menu order.
    pub const ALL: [Self; 3] = [Self::Atlas, Self::VertexColors, Self::Plain];

    /// Its name in the menu.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Atlas => "atlas texture",
            Self::VertexColors => "vertex colors",
            Self::Plain => "plain mesh",
        }
    }
}

/// The file state of the app.
#[derive(Debug, Clone)]
pub struct FileState {
    /// The path typed in the file bar (native).
    pub path: String,
    /// Export format.
    pub export_format: ExportFormat,
    /// Export with `KHR_materials_unlit`.
    pub export_unlit: bool,
    /// Also export every level as PNG.
    pub export_all_levels: bool,
    /// Autosave interval in minutes (0: off).
    pub autosave_minutes: f32,
    /// The studio revision last saved (by the user).
    pub saved_revision: u64,
    /// When the last autosave happened (egui time, seconds).
    pub last_autosave: f64,
    /// A recovery file found at start, offered to the user.
    pub recovery_offer: Option<String>,
    /// Where the desktop recovery file goes (`None`: [`recovery_path`]'s default).
    pub recovery_file: Option<std::path::PathBuf>,
    /// The files opened and saved lately (desktop).
    #[cfg(not(target_arch = "wasm32"))]
    pub recent: RecentFiles,
}

impl Default for FileState {
    fn default() -> Self {
        Self {
            path: String::new(),
            export_format: ExportFormat::Atlas,
            export_unlit: false,
            export_all_levels: false,
            autosave_minutes: 2.0,
            saved_revision: 0,
            last_autosave: 0.0,
            recovery_offer: None,
            recovery_file: None,
            #[cfg(not(target_arch = "wasm32"))]
            recent: RecentFiles::default(),
        }
    }
}

impl FileState {
    /// At start: on the desktop, looks for a recovery file an earlier session left and reads
    /// the recent files; in the browser the page offers its own recovery (nothing here).
    pub fn restore_session(&mut self) {
        #[cfg(not(target_arch = "wasm32"))]
        {
            self.check_recovery();
            self.load_recent();
        }
    }

    /// Forgets the revisions of the previous document (after opening another).
    pub fn opened(&mut self) {
        self.saved_revision = 0;
    }

    /// What follows once `revision` of `studio`'s document is in a project file (written at
    /// `path` on the desktop; `None` for a download): that revision counts as saved, the file
    /// becomes the current path and the first of the recent files, the recovery copy is no
    /// longer needed, and the next snapshot starts a fresh journal.
    pub fn project_saved(&mut self, studio: &mut Studio, revision: u64, path: Option<&std::path::Path>) {
        self.saved_revision = revision;
        #[cfg(not(target_arch = "wasm32"))]
        if let Some(path) = path {
            self.path = path.display().to_string();
            if let Err(e) = self.recent.add(path) {
                log::warn!("the recent files were not kept: {e:#}");
            }
            let _ = std::fs::remove_file(self.recovery());
        }
        #[cfg(target_arch = "wasm32")]
        let _ = path;
        studio.restart_snapshots();
    }

    /// Whether `studio` has changes that were not saved.
    pub fn unsaved(&self, studio: &Studio) -> bool {
        studio.revision() != self.saved_revision
    }

    /// The export options chosen.
    pub fn export_options(&self, binary: bool) -> ExportOptions {
        ExportOptions {
            content: match self.export_format {
                ExportFormat::Atlas => ExportContent::Atlas { level: 0 },
                ExportFormat::VertexColors => ExportContent::VertexColors,
                ExportFormat::Plain => ExportContent::PlainMesh,
            },
            unlit: self.export_unlit,
            all_levels: self.export_all_levels,
            binary,
            ..ExportOptions::default()
        }
    }
}

#[cfg(not(target_arch = "wasm32"))]
pub use native::{RECENT_MAX, RecentFiles, recovery_path, save_delay_for_tests, write_file};

#[cfg(not(target_arch = "wasm32"))]
mod native {
    use std::path::{Path, PathBuf};

    use anyhow::Context as _;
    use meshcolors_io::save_atomic;

    use super::FileState;
    use crate::studio::Studio;

    /// Where autosave writes: `$MESHCOLOR_RECOVERY_DIR`, else `$XDG_DATA_HOME/meshcolor-studio`,
    /// else `~/.local/share/meshcolor-studio`; the file is `recovery.mcsnap` (a journal).
    pub fn recovery_path() -> PathBuf {
        let dir = std::env::var_os("MESHCOLOR_RECOVERY_DIR").map(PathBuf::from).unwrap_or_else(|| {
            std::env::var_os("XDG_DATA_HOME")
                .map(PathBuf::from)
                .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")))
                .unwrap_or_else(std::env::temp_dir)
                .join("meshcolor-studio")
        });
        dir.join("recovery.mcsnap")
    }

    /// Writes `bytes` to `path` atomically, creating its folder.
    pub fn write_file(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        save_atomic(path, bytes, &mut |_| save_delay_for_tests()).with_context(|| format!("writing {}", path.display()))
    }

    /// A hook for tests: `MESHCOLOR_TEST_SAVE_DELAY_MS` sleeps after every written chunk, so
    /// that a test can kill the process in the middle of a save. Every save of the app and
    /// the CLI calls it.
    pub fn save_delay_for_tests() {
        if let Some(ms) = std::env::var("MESHCOLOR_TEST_SAVE_DELAY_MS").ok().and_then(|v| v.parse::<u64>().ok()) {
            std::thread::sleep(std::time::Duration::from_millis(ms));
        }
    }

    /// How many recent files the file bar lists.
    pub const RECENT_MAX: usize = 8;

    /// The files opened or saved lately, newest first (at most [`RECENT_MAX`]), kept one path
    /// per line in `recent.txt` beside the recovery file, so the next session lists them.
    #[derive(Debug, Clone, Default)]
    pub struct RecentFiles {
        /// The paths, newest first.
        pub paths: Vec<PathBuf>,
        /// Where they are kept (`None`: not kept).
        file: Option<PathBuf>,
    }

    impl RecentFiles {
        /// The list kept in `file` (empty when it does not exist or cannot be read).
        pub fn load(file: PathBuf) -> Self {
            let paths = std::fs::read_to_string(&file)
                .map(|text| text.lines().filter(|l| !l.trim().is_empty()).map(PathBuf::from).take(RECENT_MAX).collect())
                .unwrap_or_default();
            Self { paths, file: Some(file) }
        }

        /// Puts `path` first (as an absolute path; once in the list) and keeps the list.
        pub fn add(&mut self, path: &Path) -> anyhow::Result<()> {
            let path = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
            self.paths.retain(|p| *p != path);
            self.paths.insert(0, path);
            self.paths.truncate(RECENT_MAX);
            self.store()
        }

        /// Drops `path` from the list (a file that is gone) and keeps the list.
        pub fn remove(&mut self, path: &Path) -> anyhow::Result<()> {
            self.paths.retain(|p| p != path);
            self.store()
        }

        fn store(&self) -> anyhow::Result<()> {
            let Some(file) = &self.file else { return Ok(()) };
            let mut text = String::new();
            for p in &self.paths {
                text.push_str(&p.to_string_lossy());
                text.push('\n');
            }
            write_file(file, text.as_bytes())
        }
    }

    impl FileState {
        /// Reads the recent files kept beside the recovery file (call once at start).
        pub fn load_recent(&mut self) {
            self.recent = RecentFiles::load(self.recovery().with_file_name("recent.txt"));
        }

        /// The recovery file this state writes.
        pub fn recovery(&self) -> PathBuf {
            self.recovery_file.clone().unwrap_or_else(recovery_path)
        }

        /// Looks for a recovery file left by an earlier session (call once at start).
        pub fn check_recovery(&mut self) {
            let path = self.recovery();
            if let Some(dir) = path.parent() {
                meshcolors_io::remove_stale_temps(dir);
            }
            if path.is_file() {
                self.recovery_offer = Some(path.display().to_string());
            }
        }

        /// Saves `studio` as a project at `path` on this thread (the app runs it as a job) and
        /// does [`FileState::project_saved`]'s bookkeeping.
        pub fn save_project(&mut self, studio: &mut Studio, path: &Path) -> anyhow::Result<()> {
            let bytes = studio.project_bytes()?;
            write_file(path, &bytes)?;
            self.project_saved(studio, studio.revision(), Some(path));
            studio.message = format!("saved {} ({} bytes)", path.display(), bytes.len());
            Ok(())
        }

        /// Writes the recovery file when the interval has passed and there are changes.
        pub fn autosave(&mut self, studio: &mut Studio, now: f64) -> anyhow::Result<()> {
            if self.autosave_minutes <= 0.0 || now - self.last_autosave < f64::from(self.autosave_minutes) * 60.0 {
                return Ok(());
            }
            self.last_autosave = now;
            if !self.unsaved(studio) {
                return Ok(());
            }
            let path = self.recovery();
            if !path.is_file() {
                studio.restart_snapshots();
            }
            // A new base replaces the file atomically; later records are appended to it.
            let (mut base, mut appended) = (Vec::new(), Vec::new());
            while let Some(r) = studio.snapshot_record()? {
                if r.index == 0 {
                    appended.clear();
                    base.clone_from(&r.bytes);
                } else if base.is_empty() {
                    appended.extend_from_slice(&r.bytes);
                } else {
                    base.extend_from_slice(&r.bytes);
                }
            }
            if !base.is_empty() {
                write_file(&path, &base)?;
            }
            if !appended.is_empty() {
                use std::io::Write as _;
                let mut file = std::fs::OpenOptions::new()
                    .append(true)
                    .open(&path)
                    .with_context(|| format!("appending to {}", path.display()))?;
                file.write_all(&appended)
                    .and_then(|()| file.sync_all())
                    .with_context(|| format!("appending to {}", path.display()))?;
            }
            studio.message = format!("autosaved to {}", path.display());
            Ok(())
        }
    }
}

/// Downloads `bytes` as a file named `name` (browser).
#[cfg(target_arch = "wasm32")]
pub fn download(name: &str, bytes: &[u8], mime: &str) -> Result<(), String> {
    use wasm_bindgen::JsCast as _;
    let err = |e: wasm_bindgen::JsValue| format!("{e:?}");
    let array = js_sys::Uint8Array::from(bytes);
    let parts = js_sys::Array::of1(&array);
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options).map_err(err)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(err)?;
    let document = web_sys::window().and_then(|w| w.document()).ok_or("no document")?;
    let a: web_sys::HtmlAnchorElement =
        document.create_element("a").map_err(err)?.dyn_into().map_err(|_| "no anchor")?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    Ok(())
}

/// Opens the browser's file chooser (several files may be chosen: a mesh with its `.mtl`,
/// textures or `.bin`) and hands their names and bytes to `on_pick` once read. Call it from
/// a click or key press: browsers open a chooser only during user activation.
#[cfg(target_arch = "wasm32")]
pub fn pick_files(on_pick: impl FnOnce(Vec<(String, Vec<u8>)>) + 'static) -> Result<(), String> {
    use wasm_bindgen::JsCast as _;
    let err = |e: wasm_bindgen::JsValue| format!("{e:?}");
    let document = web_sys::window().and_then(|w| w.document()).ok_or("no document")?;
    let input: web_sys::HtmlInputElement =
        document.create_element("input").map_err(err)?.dyn_into().map_err(|_| "no input element")?;
    input.set_type("file");
    input.set_multiple(true);
    input.set_accept(".ply,.obj,.mtl,.gltf,.glb,.bin,.png,.jpg,.jpeg,.mcsnap");
    let picked = input.clone();
    let on_change = wasm_bindgen::closure::Closure::once(move || {
        let Some(list) = picked.files() else { return };
        let files: Vec<web_sys::File> = (0..list.length()).filter_map(|i| list.get(i)).collect();
        wasm_bindgen_futures::spawn_local(async move {
            let mut out = Vec::with_capacity(files.len());
            for f in files {
                match wasm_bindgen_futures::JsFuture::from(f.array_buffer()).await {
                    Ok(buffer) => out.push((f.name(), js_sys::Uint8Array::new(&buffer).to_vec())),
                    Err(e) => log::error!("reading {}: {e:?}", f.name()),
                }
            }
            on_pick(out);
        });
    });
    input.set_onchange(Some(on_change.as_ref().unchecked_ref()));
    // The chooser may be cancelled (no change event): the closure then stays, a few bytes.
    on_change.forget();
    input.click();
    Ok(())
}
