//! Memory of a painting document, by part: samples, mip chain, CPU atlas, GPU texture (the
//! packed texture as the renderer allocates it), undo; fresh and after a scripted painting
//! run, against the static layout of the same document (what `meshcolor-studio info`
//! reports: a mip chain of the levels the resolutions need and an atlas without reserve).

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::atlas::{Atlas, AtlasLimits, LayoutOptions, TexelFormat, TexelStore};
use meshcolors::paint::script::{ScriptOptions, ScriptStep, painting_script, run_step};
use meshcolors::paint::{Canvas, CanvasMemory};
use meshcolors::{Mesh, MeshColors, MipChain, Resolution, Rgba16};
use meshcolors_render::{packed_bytes, plan_packing};

use crate::report::Report;

/// The texel format the app paints in.
pub const FORMAT: TexelFormat = TexelFormat::Rgba16Float;

/// The device limits the GPU bytes assume (WebGPU's defaults; Vulkan on lavapipe has more).
pub const GPU_MAX_DIMENSION: u32 = 8192;
/// Array layers the GPU bytes assume.
pub const GPU_MAX_LAYERS: u32 = 256;

/// One row of the table.
#[derive(Debug, Clone)]
pub struct MemoryRow {
    /// The document.
    pub document: String,
    /// Faces of its mesh.
    pub faces: usize,
    /// "fresh", "painted" or "static".
    pub state: String,
    /// Bytes by part.
    pub memory: CanvasMemory,
    /// Bytes of the packed GPU texture as allocated.
    pub gpu: u64,
    /// Level-0 page size and page count of the atlas.
    pub atlas_size: [u32; 3],
    /// Mip levels.
    pub levels: usize,
    /// Seconds the state took to reach (setup, or the painting run).
    pub seconds: f64,
    /// Total bytes of the static layout of the same document, for the ratio.
    pub static_total: Option<u64>,
}

impl MemoryRow {
    /// Samples + mip chain + CPU atlas + GPU texture + undo.
    pub fn total(&self) -> u64 {
        self.memory.total() + self.gpu
    }
}

/// The packed texture the renderer allocates for `atlas`: the room it needs when fresh,
/// an eighth more rows per level once it grew (`grown`).
fn gpu_bytes(atlas: &Atlas, grown: bool) -> u64 {
    plan_packing(atlas, [GPU_MAX_DIMENSION, GPU_MAX_LAYERS, 1], grown)
        .map_or(0, |p| packed_bytes(&p, atlas.format(), 1))
}

/// The row of a canvas as it is now.
pub fn canvas_row(document: &str, state: &str, canvas: &Canvas, seconds: f64) -> MemoryRow {
    let atlas = canvas.atlas();
    MemoryRow {
        document: document.into(),
        faces: canvas.mesh().face_count(),
        state: state.into(),
        memory: canvas.memory(),
        gpu: atlas.map_or(0, |a| gpu_bytes(a, state != "fresh")),
        atlas_size: atlas.map_or([0; 3], |a| {
            let [w, h] = a.layout().level_size(0);
            [w, h, a.layout().page_count()]
        }),
        levels: canvas.chain().level_count(),
        seconds,
        static_total: None,
    }
}

/// The static layout of `colors` (no reserve, the levels its resolutions need), as a row.
pub fn static_row(document: &str, colors: &MeshColors<Rgba16>) -> MemoryRow {
    let t = Instant::now();
    let chain = MipChain::new(colors.clone()).expect("mip chain");
    let atlas = Atlas::build(&chain, LayoutOptions::default(), FORMAT).expect("static atlas");
    let [w, h] = atlas.layout().level_size(0);
    MemoryRow {
        document: document.into(),
        faces: colors.mesh().face_count(),
        state: "static".into(),
        memory: CanvasMemory {
            samples: colors.heap_bytes(),
            mip_chain: chain.coarse_heap_bytes(),
            atlas: atlas.allocated_bytes(),
            history: 0,
            layers: 0,
        },
        // As `info` counts it: one copy of the texels (here the CPU atlas's), none on a GPU.
        gpu: 0,
        atlas_size: [w, h, atlas.layout().page_count()],
        levels: chain.level_count(),
        seconds: t.elapsed().as_secs_f64(),
        static_total: None,
    }
}

/// A canvas as the app makes one: adaptive refinement up to R = 64, the atlas in [`FORMAT`]
/// with painting options within WebGPU's limits, its texels streamed to the GPU (none kept
/// on the CPU).
pub fn app_canvas(colors: MeshColors<Rgba16>) -> Canvas {
    let mut canvas = Canvas::new(colors).expect("canvas");
    canvas.settings.adaptive_cap = Resolution::from_segments(64).ok();
    canvas
        .enable_atlas_with(
            LayoutOptions { limits: AtlasLimits::WEBGPU, ..LayoutOptions::for_painting() },
            FORMAT,
            TexelStore::Streamed,
        )
        .expect("atlas");
    canvas
}

/// Runs the scripted session `options` on `canvas`; returns (seconds, strokes, stamps).
pub fn paint_session(canvas: &mut Canvas, options: &ScriptOptions) -> (f64, usize, usize) {
    let script = painting_script(canvas, options);
    let t = Instant::now();
    let (mut strokes, mut stamps) = (0, 0);
    for step in &script {
        let edits = run_step(canvas, step).expect("a scripted step");
        if matches!(step, ScriptStep::Stroke { .. }) {
            strokes += 1;
        }
        stamps += edits.iter().map(|e| e.stamps.len()).sum::<usize>();
    }
    (t.elapsed().as_secs_f64(), strokes, stamps)
}

/// Fresh, painted and static rows of one document.
pub fn document_rows(name: &str, colors: MeshColors<Rgba16>, options: &ScriptOptions) -> Vec<MemoryRow> {
    let t = Instant::now();
    let fresh_static = static_row(name, &colors);
    let mut canvas = app_canvas(colors);
    let mut fresh = canvas_row(name, "fresh", &canvas, t.elapsed().as_secs_f64());
    fresh.static_total = Some(fresh_static.total());
    let (seconds, strokes, stamps) = paint_session(&mut canvas, options);
    let mut painted = canvas_row(name, &format!("painted ({strokes} strokes, {stamps} stamps)"), &canvas, seconds);
    let painted_static = static_row(&format!("{name}, painted"), canvas.colors());
    painted.static_total = Some(painted_static.total());
    vec![fresh_static, fresh, painted, painted_static]
}

#[expect(clippy::cast_precision_loss, reason = "sizes in MiB")]
fn mib(bytes: u64) -> f64 {
    bytes as f64 / f64::from(1u32 << 20)
}

/// The report of `rows`: a Markdown table and the same rows as CSV.
pub fn report(rows: &[MemoryRow], machine: &str, command: &str) -> Report {
    let mut md = String::new();
    writeln!(md, "# Memory of a painting document\n\nMachine: {machine}. Command: `{command}`.\n").ok();
    md.push_str(
        "Bytes as allocated, in MiB. *samples*: level 0 (samples, resolutions, offsets); *mip chain*: \
         levels 1 and up; *CPU atlas*: every level's texels; *GPU*: the packed texture of all levels as \
         the renderer allocates it (`render::plan_packing`, WebGPU limits, RGBA16F); *undo*: the history. \
         *static*: the same document laid out as `meshcolor-studio info` does (a fresh mip chain, a fresh \
         atlas with its texels on the CPU, no GPU copy: one copy of the texels, as the app holds them on the \
         GPU only). *÷ static* compares the total with the static row of the same document. The app keeps no \
         texels on the CPU (a streamed atlas): its CPU atlas column is the layout alone. The \
         painting run is `meshcolors::paint::script` (strokes of varied radius, blend modes, undo, redo, \
         resolution changes, optimise) with adaptive refinement up to R = 64.\n\n",
    );
    md.push_str(
        "| document | faces | state | levels | atlas page | samples | mip chain | CPU atlas | GPU | undo | total | total ÷ samples | ÷ static | time |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from(
        "document,faces,state,levels,page_width,page_height,pages,samples_bytes,mip_chain_bytes,cpu_atlas_bytes,gpu_bytes,undo_bytes,total_bytes,seconds\n",
    );
    for r in rows {
        let versus = r.static_total.map_or_else(
            || "—".to_string(),
            |s| {
                #[expect(clippy::cast_precision_loss, reason = "a ratio")]
                let x = r.total() as f64 / s.max(1) as f64;
                format!("{x:.2}×")
            },
        );
        #[expect(clippy::cast_precision_loss, reason = "a ratio")]
        let per_sample = r.total() as f64 / r.memory.samples.max(1) as f64;
        writeln!(
            md,
            "| {} | {} | {} | {} | {}×{}×{} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {} | {:.2} s |",
            r.document,
            r.faces,
            r.state,
            r.levels,
            r.atlas_size[0],
            r.atlas_size[1],
            r.atlas_size[2],
            mib(r.memory.samples),
            mib(r.memory.mip_chain),
            mib(r.memory.atlas),
            mib(r.gpu),
            mib(r.memory.history),
            mib(r.total()),
            per_sample,
            versus,
            r.seconds,
        )
        .ok();
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{:.4}",
            r.document,
            r.faces,
            r.state,
            r.levels,
            r.atlas_size[0],
            r.atlas_size[1],
            r.atlas_size[2],
            r.memory.samples,
            r.memory.mip_chain,
            r.memory.atlas,
            r.gpu,
            r.memory.history,
            r.total(),
            r.seconds
        )
        .ok();
    }
    Report { markdown: md, csv, plot: None }
}

/// Rows of the bunny (R = 4, as the app's default scene) and, given one, of another mesh at
/// R = 1 (vertex colors, as an imported scan).
pub fn run(extra: &[(String, Arc<Mesh>)], bunny_strokes: usize, extra_strokes: usize) -> Vec<MemoryRow> {
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let mut colors = MeshColors::<Rgba16>::new(
        bunny,
        Resolution::from_segments(4).expect("R = 4"),
        meshcolors::LinearRgba::new(0.8, 0.8, 0.8, 1.0),
    )
    .expect("colors");
    colors
        .fill_with(|p| {
            meshcolors::LinearRgba::new(0.5 + 0.4 * (30.0 * p.x).sin(), 0.5 + 0.4 * (30.0 * p.y).sin(), 0.6, 1.0)
        })
        .expect("a finite field");
    let mut rows = document_rows(
        "bunny (R = 4)",
        colors,
        &ScriptOptions { strokes: bunny_strokes, seed: 7, ..ScriptOptions::default() },
    );
    for (name, mesh) in extra {
        let colors =
            MeshColors::<Rgba16>::new(mesh.clone(), Resolution::ONE, meshcolors::LinearRgba::new(0.8, 0.8, 0.8, 1.0))
                .expect("colors");
        rows.extend(document_rows(
            name,
            colors,
            &ScriptOptions { strokes: extra_strokes, seed: 11, radius: [0.002, 0.02], ..ScriptOptions::default() },
        ));
    }
    rows
}
