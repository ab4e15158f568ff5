//! The application's state and logic, without a window: tools, brush settings, camera,
//! painting through the core's [`Canvas`], undo, resolution operations, and the GPU work an
//! edit leaves for the viewport. The egui layer only maps input to these calls.

use anyhow::Context as _;
use glam::Vec2;
use meshcolors::atlas::{AtlasChange, AtlasLimits, LayoutOptions, TexelFormat, TexelStore};
use meshcolors::paint::{Brush, Canvas, Edit};
use meshcolors::{DVec3, LinearRgba, MeshColors, Resolution, Rgba16, linear_to_srgb, srgb_to_linear};

use crate::camera::OrbitCamera;

mod layers;
mod settings;
mod stroke;

pub use layers::LayerAction;
pub use settings::{BrushSettings, Tool, ViewSettings};

/// Figures for the status bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Faces.
    pub faces: usize,
    /// Stored samples.
    pub samples: u64,
    /// Bytes of samples.
    pub sample_bytes: u64,
    /// Atlas texel bytes.
    pub atlas_bytes: u64,
    /// Atlas level-0 size and pages.
    pub atlas_size: [u32; 3],
    /// Mip levels.
    pub levels: usize,
    /// Undo steps.
    pub undo: usize,
    /// Redo steps.
    pub redo: usize,
    /// Layers in the stack (0: layers off).
    pub layers: usize,
    /// Bytes of the layers' samples and masks.
    pub layer_bytes: u64,
}

/// GPU work left by edits, for the viewport to apply.
#[derive(Debug, Default)]
pub struct GpuWork {
    /// The atlas's changes since the last call, in order (a new document is
    /// [`AtlasChange::whole`]).
    pub changes: Vec<AtlasChange>,
    /// A new document: the viewport builds it at once (a relayout of the same document is
    /// uploaded over several frames while the scene before it is drawn).
    pub new_document: bool,
}

impl GpuWork {
    /// Everything again: a new document.
    fn whole() -> Self {
        Self { changes: vec![AtlasChange::whole()], new_document: true }
    }
}

/// The application state.
pub struct Studio {
    /// The painting engine with the document's colors.
    pub canvas: Canvas,
    /// The document's name.
    pub name: String,
    /// Current tool.
    pub tool: Tool,
    /// Brush settings.
    pub brush: BrushSettings,
    /// View settings.
    pub view: ViewSettings,
    /// The camera.
    pub camera: OrbitCamera,
    /// Recently used colors, newest first (sRGB).
    pub recent_colors: Vec<[u8; 3]>,
    /// Mirror painting across X, Y, Z.
    pub symmetry: [bool; 3],
    /// A message for the status bar (last error or result).
    pub message: String,
    /// The layer the layer panel shows the settings of (with layers on).
    pub selected_layer: Option<meshcolors::layers::LayerId>,
    center: DVec3,
    work: GpuWork,
    /// The primary button is down with a brush tool: a stroke is armed, and begun at the
    /// first point on the mesh (so a stroke that starts off the mesh paints once it enters).
    stroking: bool,
    /// The armed stroke has begun on the canvas (its first point hit the mesh).
    stroke_begun: bool,
    /// The viewport height of the armed stroke (brush size in pixels is per viewport).
    stroke_height_px: f32,
    /// Where the last brush stroke ended on screen, and the camera it was seen with (Shift +
    /// click draws a straight line from there while the view stays).
    last_stroke_end: Option<(Vec2, OrbitCamera)>,
    limits: AtlasLimits,
    revision: u64,
    /// The recovery journal: what the next snapshot records.
    journal: meshcolors_io::JournalWriter,
}

/// The atlas format the app renders with (signed, so extrapolated texels are exact).
pub const ATLAS_FORMAT: TexelFormat = TexelFormat::Rgba16Float;

/// How deep the height channel's bumps are shown: a height of 1 stands this fraction of the
/// scene's radius above a height of 0 (a height of 0.5 is the surface); the core's rule, which
/// the export's normal texture follows too.
#[expect(clippy::cast_possible_truncation, reason = "render space")]
pub const BUMP_DEPTH: f32 = meshcolors::layers::BUMP_DEPTH_OF_RADIUS as f32;

/// sRGB bytes to a linear color.
pub fn srgb8_to_linear(c: [u8; 3]) -> LinearRgba {
    LinearRgba::new(
        srgb_to_linear(f64::from(c[0]) / 255.0),
        srgb_to_linear(f64::from(c[1]) / 255.0),
        srgb_to_linear(f64::from(c[2]) / 255.0),
        1.0,
    )
}

/// A linear color to sRGB bytes.
pub fn linear_to_srgb8(c: LinearRgba) -> [u8; 3] {
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped to 0..=255")]
    let enc = |x: f64| (linear_to_srgb(x) * 255.0).round() as u8;
    [enc(c.0[0]), enc(c.0[1]), enc(c.0[2])]
}

impl Studio {
    /// A studio painting `colors` (named `name`), with an atlas within `limits`.
    pub fn new(colors: MeshColors<Rgba16>, name: &str, limits: AtlasLimits) -> anyhow::Result<Self> {
        Self::with_canvas(Self::prepare_canvas(colors)?, name, limits)
    }

    /// The first half of [`Studio::new`]: the canvas over `colors` (mip chain, picking
    /// hierarchy, vertex normals; the canvas's default adaptive cap), before its atlas.
    pub fn prepare_canvas(colors: MeshColors<Rgba16>) -> anyhow::Result<Canvas> {
        Canvas::new(colors).context("preparing the canvas")
    }

    /// The second half of [`Studio::new`]: builds `canvas`'s atlas within `limits` and the
    /// studio around it.
    pub fn with_canvas(mut canvas: Canvas, name: &str, limits: AtlasLimits) -> anyhow::Result<Self> {
        let (center, radius) = meshcolors_render::bounds(canvas.mesh());
        canvas
            .enable_atlas_with(
                LayoutOptions { limits, ..LayoutOptions::for_painting() },
                ATLAS_FORMAT,
                TexelStore::Streamed,
            )
            .context("building the atlas")?;
        #[expect(clippy::cast_possible_truncation, reason = "render space")]
        let camera = OrbitCamera::framing(radius as f32);
        let selected_layer = canvas.active_layer();
        Ok(Self {
            canvas,
            name: name.to_string(),
            tool: Tool::default(),
            brush: BrushSettings::default(),
            view: ViewSettings::default(),
            camera,
            recent_colors: vec![[210, 40, 40], [40, 90, 200], [250, 200, 40], [30, 30, 30], [245, 245, 245]],
            symmetry: [false; 3],
            message: String::new(),
            selected_layer,
            center,
            work: GpuWork::whole(),
            stroking: false,
            stroke_begun: false,
            stroke_height_px: 1.0,
            last_stroke_end: None,
            limits,
            revision: 0,
            journal: new_journal(),
        })
    }

    /// The default scene: the Stanford bunny, lightly pre-painted.
    pub fn default_scene(limits: AtlasLimits) -> anyhow::Result<Self> {
        // A soft two-tone glaze with fine stripes, so that the first frame shows detail.
        let mut studio = Self::new(crate::document::glazed_bunny()?, "Stanford bunny", limits)?;
        // A painted stroke across the front with the default brush.
        let r = studio.camera.scene_radius;
        let brush = Brush {
            radius: f64::from(r) * 0.06,
            hardness: 0.7,
            flow: 0.9,
            color: LinearRgba::new(0.62, 0.05, 0.05, 1.0),
            ..Brush::default()
        };
        studio.canvas.begin_stroke(brush, 0.0)?;
        for i in 0..=24 {
            let t = f32::from(u8::try_from(i).unwrap_or(0)) / 24.0;
            let ndc = Vec2::new(-0.35 + 0.5 * t, 0.1 + 0.15 * (t * 6.0).sin());
            if let Some(hit) = studio.canvas.pick(&studio.world_ray(ndc, 1.5)) {
                let n = studio.canvas.surface_normal(hit.face, hit.bary);
                studio.canvas.stroke_to(hit.position, n, 1.0)?;
            }
        }
        studio.canvas.end_stroke()?;
        // The default scene's own strokes are not the user's to undo.
        studio.canvas.set_history(meshcolors::paint::History::default());
        studio.work = GpuWork::whole();
        Ok(studio)
    }

    /// Opens a file from its bytes: a project is restored exactly; PLY, OBJ, glTF and GLB
    /// are imported (welded, color baked). `resolve` gives the files it refers to.
    pub fn open(
        bytes: &[u8],
        name: &str,
        resolve: &dyn Fn(&str) -> Option<Vec<u8>>,
        limits: AtlasLimits,
    ) -> anyhow::Result<Self> {
        let doc = crate::document::open(name, bytes, resolve, &meshcolors_io::ImportOptions::default())
            .with_context(|| format!("opening {name}"))?;
        Self::from_document(doc, limits)
    }

    /// A studio painting an opened document (the steps of [`crate::opening::StudioBuild`], all at once).
    pub fn from_document(doc: crate::document::Document, limits: AtlasLimits) -> anyhow::Result<Self> {
        let mut build = crate::opening::StudioBuild::from_document(doc, limits);
        loop {
            if let Some(studio) = build.step()? {
                return Ok(studio);
            }
        }
    }

    /// The project file of the document as it is now, from the canvas's mip chain.
    pub fn project_bytes(&self) -> anyhow::Result<Vec<u8>> {
        self.project_file(true)
    }

    /// The document, borrowed for writing: with the canvas's mip chain (`with_chain`) or without.
    pub fn project_ref(&self, with_chain: bool) -> meshcolors_io::ProjectRef<'_> {
        document_ref(&self.canvas, &self.name, with_chain)
    }

    /// The project file, from the canvas's mip chain or (`from_chain` false: what every save
    /// and snapshot did before, kept for benchmarks) from a copy of the samples with a mip
    /// chain built again. The bytes are the same.
    pub fn project_file(&self, from_chain: bool) -> anyhow::Result<Vec<u8>> {
        let project = document_ref(&self.canvas, &self.name, from_chain);
        meshcolors_io::write_project_ref(project, &meshcolors_io::ExportOptions::default())
            .context("writing the project")
    }

    /// The next record of the recovery journal (a base of the whole document first, then the
    /// faces changed since the record before; each record bounded in size, so writing one
    /// takes a few milliseconds even on a large mesh), or `None` when all is recorded.
    pub fn snapshot_record(&mut self) -> anyhow::Result<Option<meshcolors_io::SnapshotRecord>> {
        if self.canvas.optimise_progress().is_some() {
            // Its samples are half lowered until it ends; the journal waits for the edit.
            return Ok(None);
        }
        let project = document_ref(&self.canvas, &self.name, false);
        self.journal.next_record(project).context("writing a recovery snapshot")
    }

    /// The whole document as one recovery journal (its records concatenated; what a Web
    /// Worker is given to export or save it: `meshcolors_io::read_journal` reads it).
    pub fn journal_bytes(&self) -> anyhow::Result<Vec<u8>> {
        let project = document_ref(&self.canvas, &self.name, false);
        let records = meshcolors_io::JournalWriter::new().drain(project).context("writing the document")?;
        Ok(records.into_iter().flat_map(|r| r.bytes).collect())
    }

    /// True when the recovery journal has records to write.
    pub fn snapshot_pending(&self) -> bool {
        self.journal.pending()
    }

    /// Makes the next recovery record start a new base (after the recovery file was removed).
    pub fn restart_snapshots(&mut self) {
        self.journal.restart();
    }

    /// A glTF export of the document as it is now (from the canvas's mip chain, which is
    /// up to date: nothing is filtered again).
    pub fn export(&self, options: &meshcolors_io::ExportOptions) -> anyhow::Result<meshcolors_io::Export> {
        self.export_named(&self.name, options)
    }

    /// [`Studio::export`] with files named after `name`.
    pub fn export_named(
        &self,
        name: &str,
        options: &meshcolors_io::ExportOptions,
    ) -> anyhow::Result<meshcolors_io::Export> {
        crate::jobs::export_with_planes(
            document_ref(&self.canvas, name, true),
            self.canvas.material_planes(),
            options,
            &mut meshcolors_io::Progress::none(),
        )
        .context("exporting")
    }

    /// A counter that changes with every edit, undo and redo (for autosave and "unsaved" marks).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The world-space centre of the mesh's bounding box (render space is world minus this).
    pub fn center(&self) -> DVec3 {
        self.center
    }

    fn push(&mut self, edit: Edit) {
        if let Some(w) = &edit.warning {
            log::warn!("{w}");
            self.message.clone_from(w);
        }
        self.journal.mark_dirty(&edit.faces);
        if !edit.faces.is_empty() || edit.atlas.relayout {
            self.work.changes.push(edit.atlas);
            self.revision += 1;
        }
    }

    /// Undoes the last step.
    pub fn undo(&mut self) -> anyhow::Result<bool> {
        self.stroking = false;
        self.stroke_begun = false;
        match self.canvas.undo()? {
            Some(edit) => {
                self.push(edit);
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// Redoes the last undone step.
    pub fn redo(&mut self) -> anyhow::Result<bool> {
        self.stroking = false;
        self.stroke_begun = false;
        match self.canvas.redo()? {
            Some(edit) => {
                self.push(edit);
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// The steps of the history: the labels of those that can be undone (oldest first),
    /// then of those that can be redone (the next redo first).
    pub fn history_steps(&self) -> (Vec<&'static str>, Vec<&'static str>) {
        let h = self.canvas.history();
        (h.undo_labels().collect(), h.redo_labels().collect())
    }

    /// Undoes or redoes until `done` steps are done (the history list: a click on a step goes
    /// back or forward to just after it; 0 is the state before the first step kept). Stops
    /// at the first step that fails, with its error.
    pub fn go_to_step(&mut self, done: usize) -> anyhow::Result<()> {
        loop {
            let now = self.canvas.history().undo_len();
            let moved = match now.cmp(&done) {
                std::cmp::Ordering::Equal => return Ok(()),
                std::cmp::Ordering::Greater => self.undo()?,
                std::cmp::Ordering::Less => self.redo()?,
            };
            if !moved {
                return Ok(());
            }
        }
    }

    /// Sets the brush color and remembers it.
    pub fn set_color(&mut self, c: [u8; 3]) {
        self.brush.color = c;
        self.remember_color();
    }

    fn remember_color(&mut self) {
        let c = self.brush.color;
        self.recent_colors.retain(|&r| r != c);
        self.recent_colors.insert(0, c);
        self.recent_colors.truncate(10);
    }

    /// Doubles (`up`) or halves every face's resolution.
    pub fn change_all_resolutions(&mut self, up: bool) -> anyhow::Result<()> {
        let colors = self.canvas.colors();
        let targets: Vec<(usize, Resolution)> = (0..colors.mesh().face_count())
            .map(|f| {
                let r = colors.face_resolution(f);
                (f, if up { r.doubled().unwrap_or(r) } else { r.halved() })
            })
            .collect();
        self.set_resolutions(&targets)
    }

    /// Sets every face's resolution from a texel density (samples per world unit).
    pub fn apply_texel_density(&mut self, density: f64) -> anyhow::Result<()> {
        let res = meshcolors::resolutions_for_density(self.canvas.mesh(), density)?;
        let targets: Vec<(usize, Resolution)> = res.into_iter().enumerate().collect();
        self.set_resolutions(&targets)
    }

    /// Sets the resolutions of `targets` as one undo step and says how many faces changed.
    fn set_resolutions(&mut self, targets: &[(usize, Resolution)]) -> anyhow::Result<()> {
        let edit = self.canvas.set_resolutions(targets)?;
        self.message = edit.resolution.map_or_else(String::new, |r| {
            format!("{} faces changed, {} -> {} samples", r.faces_changed, r.samples_before, r.samples_after)
        });
        self.push(edit);
        Ok(())
    }

    /// Coarsens faces that a lower resolution reproduces within `max_error`, at once (the app
    /// runs it in slices: [`Studio::begin_optimise`]).
    pub fn optimise(&mut self, max_error: f64) -> anyhow::Result<()> {
        self.begin_optimise(max_error)?;
        while !self.optimise_slice(u64::MAX)? {}
        Ok(())
    }

    /// Starts coarsening faces that a lower resolution reproduces within `max_error`; the
    /// work is done by [`Studio::optimise_slice`], and until it ends the canvas takes no edit.
    pub fn begin_optimise(&mut self, max_error: f64) -> anyhow::Result<()> {
        self.canvas.begin_optimise(max_error)?;
        self.message = format!("optimising to a max error of {max_error}");
        Ok(())
    }

    /// Whether an optimisation is under way, and how far it is.
    pub fn optimise_progress(&self) -> Option<meshcolors::paint::OptimiseProgress> {
        self.canvas.optimise_progress()
    }

    /// Works on the optimisation under way for about `budget` lattice points compared;
    /// returns true once it is done (its edit is then the GPU's work and one undo step).
    pub fn optimise_slice(&mut self, budget: u64) -> anyhow::Result<bool> {
        let Some(edit) = self.canvas.optimise_slice(budget)? else { return Ok(false) };
        #[expect(clippy::cast_precision_loss, reason = "sizes in MiB")]
        let mib = |samples: u64| (samples * 8) as f64 / 1_048_576.0;
        self.message = match edit.resolution {
            Some(r) => format!(
                "optimised {} faces: {:.2} -> {:.2} MiB",
                r.faces_changed,
                mib(r.samples_before),
                mib(r.samples_after)
            ),
            None => "nothing to optimise within that error".into(),
        };
        self.push(edit);
        Ok(true)
    }

    /// Stops the optimisation under way; every face it lowered is put back.
    pub fn cancel_optimise(&mut self) -> anyhow::Result<()> {
        let edit = self.canvas.cancel_optimise()?;
        // The document is as it was: the edit only brings the GPU back to it.
        let revision = self.revision;
        self.push(edit);
        self.revision = revision;
        self.message = "optimise cancelled: the document is as it was".into();
        Ok(())
    }

    /// Keeps the canvas's material planes while the view shows the material (and drops them
    /// when it no longer does: nothing computed that the view does not need). Called before
    /// the viewport draws. The mask view shows the selected layer's mask (white without one);
    /// other views carry no mask, so that selecting layers costs nothing there.
    pub fn follow_view(&mut self) {
        let mask_view = self.view.view == meshcolors_render::ViewMode::Channel(meshcolors_render::ChannelView::Mask);
        let shown = if mask_view { self.selected_layer } else { None };
        // Planes dropped first and a mask shown first: neither is composited for nothing.
        let result = if self.view.shows_material() {
            self.canvas.show_mask(shown).and_then(|a| Ok([a, self.canvas.set_material_planes(true)?]))
        } else {
            self.canvas.set_material_planes(false).and_then(|a| Ok([a, self.canvas.show_mask(None)?]))
        };
        match result {
            Ok(edits) => {
                for edit in edits {
                    if !edit.atlas.is_empty() {
                        self.work.changes.push(edit.atlas);
                    }
                }
            }
            Err(e) => {
                log::error!("{e}");
                self.message = format!("the material view could not be made: {e}");
            }
        }
    }

    /// True when edits left GPU work since the last [`Studio::take_gpu_work`].
    pub fn has_gpu_work(&self) -> bool {
        !self.work.changes.is_empty()
    }

    /// GPU work since the last call.
    pub fn take_gpu_work(&mut self) -> GpuWork {
        std::mem::take(&mut self.work)
    }

    /// Atlas limits of the device.
    pub fn limits(&self) -> AtlasLimits {
        self.limits
    }

    /// Status bar figures.
    pub fn stats(&self) -> Stats {
        let colors = self.canvas.colors();
        let atlas = self.canvas.atlas();
        Stats {
            faces: colors.mesh().face_count(),
            samples: colors.sample_count(),
            sample_bytes: colors.sample_bytes(),
            atlas_bytes: atlas.map_or(0, meshcolors::atlas::Atlas::allocated_bytes),
            atlas_size: atlas.map_or([0; 3], |a| {
                let [w, h] = a.layout().level_size(0);
                [w, h, a.layout().page_count()]
            }),
            levels: self.canvas.chain().level_count(),
            undo: self.canvas.history().undo_len(),
            redo: self.canvas.history().redo_len(),
            layers: self.canvas.layers().map_or(0, |s| s.all_layers().len()),
            layer_bytes: self.canvas.memory().layers,
        }
    }
}

/// The recovery journal's writer. In the browser every record is one task on the UI thread
/// (the record and its `IndexedDB` request): records of 256 KiB keep each task to a few
/// milliseconds on the 871k dragon under software rendering, where 1 MiB ones took up to
/// 21 ms (`tests/browser/large.mjs`). The desktop appends to a file on a worker and keeps
/// the default.
fn new_journal() -> meshcolors_io::JournalWriter {
    let mut journal = meshcolors_io::JournalWriter::new();
    if cfg!(target_arch = "wasm32") {
        journal.record_bytes = 1 << 18;
    }
    journal
}

/// `canvas`'s document named `name`, borrowed for writing (a free function, so that a
/// caller may borrow the studio's other fields mutably beside it).
fn document_ref<'a>(canvas: &'a Canvas, name: &'a str, with_chain: bool) -> meshcolors_io::ProjectRef<'a> {
    meshcolors_io::ProjectRef {
        colors: canvas.colors(),
        chain: with_chain.then(|| canvas.chain()),
        name,
        base_color: canvas.settings.base_color,
        adaptive_cap: canvas.settings.adaptive_cap,
        layers: canvas.layers().zip(canvas.active_layer()),
    }
}
