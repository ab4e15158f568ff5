//! The layer stack's cost: stamp time against the number of layers (the stamp writes the
//! active layer and composites the faces it changed through every layer), the memory of a
//! sparse layer against a full one, and the memory of a whole stack against `ArmorPaint`'s
//! model (every layer a set of full textures at the export resolution).

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::atlas::{LayoutOptions, TexelFormat, TexelStore};
use meshcolors::layers::{LayerBlend, SparseSamples, element_keys};
use meshcolors::paint::{Brush, Canvas, Ray};
use meshcolors::{DVec3, LinearRgba, Mesh, MeshColors, Resolution, Rgba16};

use crate::Report;
use crate::machine::percentile;
use meshcolors::rng::SplitMix64;

/// One stamp-time run.
#[derive(Debug, Clone)]
pub struct StampRow {
    /// The mesh's name.
    pub mesh: String,
    /// Its faces.
    pub faces: usize,
    /// Layers in the stack (0: layers off).
    pub layers: usize,
    /// Seconds per timed stamp.
    pub stamps: Vec<f64>,
    /// Faces each timed stamp composited.
    pub faces_per_stamp: Vec<f64>,
    /// Bytes of the stack's samples after the run.
    pub stack_bytes: u64,
    /// Samples of the document (the composite) after the run.
    pub document_samples: u64,
}

/// A canvas over `mesh` at `start` with refinement up to `cap` and a streamed atlas, with
/// `layers` layers (0: off), each above the background painted with `setup_strokes`
/// strokes of random blend modes; then `strokes` timed strokes of `stamps` stamps on the top
/// layer.
#[expect(clippy::too_many_arguments, reason = "the benchmark's parameters")]
pub fn stamp_run(
    name: &str,
    mesh: &Arc<Mesh>,
    start: Resolution,
    cap: Resolution,
    radius_fraction: f64,
    layers: usize,
    setup_strokes: u32,
    strokes: u32,
    stamps: u32,
) -> StampRow {
    let mut colors =
        MeshColors::<Rgba16>::new(mesh.clone(), start, LinearRgba::new(0.8, 0.8, 0.8, 1.0)).expect("colors");
    colors
        .fill_with(|p| LinearRgba::new(0.5 + 0.4 * (3.0 * p.x).sin(), 0.5 + 0.4 * (3.0 * p.y).sin(), 0.6, 1.0))
        .expect("a finite field");
    let mut canvas = Canvas::new(colors).expect("canvas");
    canvas.settings.adaptive_cap = Some(cap);
    canvas
        .enable_atlas_with(LayoutOptions::for_painting(), TexelFormat::Rgba16Float, TexelStore::Streamed)
        .expect("atlas");
    let (lo, hi) = mesh.bounding_box();
    let diag = lo.distance(hi);
    let brush = Brush { radius: radius_fraction * diag, hardness: 0.6, flow: 0.6, spacing: 0.25, ..Brush::default() };
    let mut rng = SplitMix64(17);
    if layers > 0 {
        canvas.enable_layers().expect("layers");
        for i in 1..layers {
            canvas.add_paint_layer(&format!("layer {i}")).expect("add");
            let blend = LayerBlend::ALL[(rng.next_u64() % 20) as usize];
            let id = canvas.active_layer().expect("active");
            canvas
                .change_layer(id, "blend", |l, _| {
                    l.blend = blend;
                    l.set_opacity(0.8)
                })
                .expect("settings");
            for _ in 0..setup_strokes {
                let color = LinearRgba::new(rng.unit(), rng.unit(), rng.unit(), 1.0);
                paint_stroke(&mut canvas, &mut rng, Brush { color, ..brush }, stamps, None);
            }
        }
    }
    let mut row = StampRow {
        mesh: name.to_owned(),
        faces: mesh.face_count(),
        layers,
        stamps: Vec::new(),
        faces_per_stamp: Vec::new(),
        stack_bytes: 0,
        document_samples: 0,
    };
    // The timed strokes are the same in every run, whatever the setup drew.
    let mut timed = SplitMix64(99);
    for _ in 0..strokes {
        paint_stroke(&mut canvas, &mut timed, brush, stamps, Some(&mut row));
    }
    row.stack_bytes = canvas.layers().map_or(0, meshcolors::layers::LayerStack::heap_bytes);
    row.document_samples = canvas.colors().sample_count();
    row
}

/// One straight stroke across the mesh seen along -Z; with `row`, each stamp is timed.
fn paint_stroke(canvas: &mut Canvas, rng: &mut SplitMix64, brush: Brush, stamps: u32, mut row: Option<&mut StampRow>) {
    let (lo, hi) = canvas.mesh().bounding_box();
    let diag = lo.distance(hi);
    let (a, b) = (DVec3::new(rng.unit(), rng.unit(), 0.0), DVec3::new(rng.unit(), rng.unit(), 0.0));
    canvas.begin_stroke(brush, 0.0).expect("stroke");
    for i in 0..stamps {
        let t = f64::from(i) / f64::from(stamps.max(2) - 1);
        let s = a.lerp(b, t);
        let origin = DVec3::new(lo.x + s.x * (hi.x - lo.x), lo.y + s.y * (hi.y - lo.y), hi.z + diag);
        let Some(hit) = canvas.pick(&Ray { origin, direction: DVec3::NEG_Z }) else { continue };
        let normal = canvas.surface_normal(hit.face, hit.bary);
        let start = Instant::now();
        let edit = canvas.stamp(hit.position, normal, 1.0).expect("stamp");
        let dt = start.elapsed().as_secs_f64();
        if let Some(r) = row.as_deref_mut() {
            r.stamps.push(dt);
            #[expect(clippy::cast_precision_loss, reason = "a face count")]
            r.faces_per_stamp.push(edit.faces.len() as f64);
        }
    }
    canvas.end_stroke().expect("end");
}

/// Memory of one channel painted on a patch of `fraction` of the faces (the faces nearest a
/// point, as a brush paints) against the same channel painted on every face, at resolution
/// `resolution`; and against dense mesh colors of the same samples.
#[derive(Debug, Clone)]
pub struct SparseRow {
    /// The mesh's name.
    pub mesh: String,
    /// Its faces.
    pub faces: usize,
    /// The document's resolution.
    pub resolution: u32,
    /// The painted fraction of the faces.
    pub fraction: f64,
    /// Bytes of the sparse channel painted on the patch.
    pub patch_bytes: u64,
    /// Bytes of the sparse channel painted everywhere.
    pub full_bytes: u64,
    /// Bytes of dense mesh colors (`MeshColors<Rgba16>`) of the same document.
    pub dense_bytes: u64,
}

/// Measures [`SparseRow`] on `mesh`.
pub fn sparse_run(name: &str, mesh: &Arc<Mesh>, resolution: Resolution, fraction: f64) -> SparseRow {
    let document = MeshColors::<Rgba16>::new(mesh.clone(), resolution, LinearRgba::ZERO).expect("colors");
    let mut rng = SplitMix64(5);
    let mut paint = |faces: &[u32]| {
        let mut store = SparseSamples::transparent();
        for k in element_keys(&document, faces).expect("keys") {
            store.set(&document, k, LinearRgba::new(rng.unit(), rng.unit(), rng.unit(), 1.0)).expect("set");
        }
        store.heap_bytes()
    };
    let (lo, hi) = mesh.bounding_box();
    let target = lo.lerp(hi, 0.5) + DVec3::new(0.0, 0.0, (hi.z - lo.z) * 0.5);
    let mut by_distance: Vec<(f64, u32)> = (0..mesh.face_count())
        .map(|f| {
            let [a, b, c] = mesh.face_positions(f);
            (((a + b + c) / 3.0).distance(target), u32::try_from(f).expect("face index"))
        })
        .collect();
    by_distance.sort_by(|x, y| x.0.total_cmp(&y.0));
    #[expect(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        clippy::cast_precision_loss,
        reason = "a face count"
    )]
    let count = (mesh.face_count() as f64 * fraction).round() as usize;
    let patch: Vec<u32> = by_distance.iter().take(count).map(|x| x.1).collect();
    let all: Vec<u32> = by_distance.iter().map(|x| x.1).collect();
    let patch_bytes = paint(&patch);
    let full_bytes = paint(&all);
    SparseRow {
        mesh: name.to_owned(),
        faces: mesh.face_count(),
        resolution: resolution.segments(),
        fraction,
        patch_bytes,
        full_bytes,
        dense_bytes: document.heap_bytes(),
    }
}

/// `ArmorPaint`'s memory for `layers` layers: three RGBA8 textures per layer (base color with
/// opacity, normal, and occlusion-roughness-metallic-height packed), 12 bytes per texel, on a
/// square power-of-two texture with at least one texel per sample of the document.
pub fn armorpaint_bytes(layers: usize, document_samples: u64) -> (u64, u64) {
    let mut side = 1u64;
    while side * side < document_samples {
        side *= 2;
    }
    (side, layers as u64 * 12 * side * side)
}

#[expect(clippy::cast_precision_loss, reason = "sizes in MiB")]
fn mib(bytes: u64) -> f64 {
    bytes as f64 / 1_048_576.0
}

/// The report: stamp times per mesh and layer count, the sparse memory, the stack against
/// `ArmorPaint`'s model.
pub fn report(stamps: &[StampRow], sparse: &[SparseRow], machine: &str, command: &str) -> Report {
    let mut md = String::new();
    let mut csv = String::from(
        "table,mesh,faces,layers,stamps,median_ms,p90_ms,faces_per_stamp,stack_mib,armorpaint_mib,fraction,patch_mib,full_mib,dense_mib\n",
    );
    writeln!(md, "# Layers: stamp time, sparse memory, the stack against ArmorPaint's model\n").expect("string");
    writeln!(md, "Machine: {machine}; single-threaded; release build. Command: `{command}`.\n").expect("string");
    writeln!(md, "## Stamp time against the number of layers\n").expect("string");
    writeln!(md, "A stamp writes the top layer and composites the faces it changed through every layer into the mesh colors (then the mip chain and the streamed RGBA16F atlas, as the app paints). Each layer above the background has a random blend mode at opacity 0.8 and was painted with strokes of random colors across the mesh first; 0 layers is the canvas without layers. Brush radius 2 % (bunny) / 1 % (dragon) of the bounding-box diagonal, hardness 0.6, flow 0.6, adaptive refinement on (bunny from R = 4 up to 32, dragon from R = 1 up to 8). *Stack*: the bytes of every layer's samples at the end; *ArmorPaint's model*: every layer three RGBA8 textures (base color with opacity, normal, occlusion-roughness-metallic-height), 12 bytes per texel, on the smallest square power-of-two texture with one texel per sample of the document — its undo copies not counted.\n").expect("string");
    writeln!(md, "| mesh | faces | layers | stamps | median | p90 | faces composited per stamp (median) | stack | ArmorPaint's model |\n|---|---|---|---|---|---|---|---|---|").expect("string");
    for r in stamps {
        let (side, armor) = armorpaint_bytes(r.layers, r.document_samples);
        let (p50, p90) = (1e3 * percentile(&r.stamps, 50.0), 1e3 * percentile(&r.stamps, 90.0));
        let fps = percentile(&r.faces_per_stamp, 50.0);
        let armor_cell =
            if r.layers == 0 { "-".to_owned() } else { format!("{:.1} MiB ({side}² texels)", mib(armor)) };
        writeln!(
            md,
            "| {} | {} | {} | {} | {p50:.2} ms | {p90:.2} ms | {fps:.0} | {:.1} MiB | {armor_cell} |",
            r.mesh,
            r.faces,
            r.layers,
            r.stamps.len(),
            mib(r.stack_bytes)
        )
        .expect("string");
        writeln!(
            csv,
            "stamp,{},{},{},{},{p50:.4},{p90:.4},{fps:.0},{:.3},{:.3},,,,",
            r.mesh,
            r.faces,
            r.layers,
            r.stamps.len(),
            mib(r.stack_bytes),
            mib(armor)
        )
        .expect("string");
    }
    writeln!(md, "\n## A layer painted on part of the mesh\n").expect("string");
    writeln!(md, "One channel (`SparseSamples`, `Rgba16`) painted on the faces nearest a point (a patch, as a brush paints) against the same channel painted on every face, and against dense mesh colors of the same document. Bytes allocated: the sample arena and the maps at their capacity. The issue's target: a layer on 1 % of the faces costs at most 2 % of a full one.\n").expect("string");
    writeln!(md, "| mesh | faces | R | painted | patch | full | patch / full | dense mesh colors |\n|---|---|---|---|---|---|---|---|").expect("string");
    for r in sparse {
        #[expect(clippy::cast_precision_loss, reason = "a ratio")]
        let ratio = r.patch_bytes as f64 / r.full_bytes as f64;
        writeln!(
            md,
            "| {} | {} | {} | {:.0} % | {:.2} MiB | {:.1} MiB | {:.2} % | {:.1} MiB |",
            r.mesh,
            r.faces,
            r.resolution,
            100.0 * r.fraction,
            mib(r.patch_bytes),
            mib(r.full_bytes),
            100.0 * ratio,
            mib(r.dense_bytes)
        )
        .expect("string");
        writeln!(
            csv,
            "sparse,{},{},,,,,,,,{},{:.4},{:.3},{:.3}",
            r.mesh,
            r.faces,
            r.fraction,
            mib(r.patch_bytes),
            mib(r.full_bytes),
            mib(r.dense_bytes)
        )
        .expect("string");
    }
    Report { markdown: md, csv, plot: None }
}
