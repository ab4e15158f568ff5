//! Adaptive resolution against error: a painted mesh (strokes with adaptive refinement from
//! R = 2 up to R = 32, on a smooth base) is compared with the same painting at uniform
//! resolution (every face at 32, what a fixed-resolution painter would need for the same
//! detail), and with `Canvas::optimise` at several error bounds. Memory is stored samples ×
//! 8 bytes; atlas texels of a fresh padding-1 layout; the error is measured against the
//! painted document at 64 random points per face (linear filter), max and mean over RGB.

use std::fmt::Write as _;
use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::paint::{Brush, Canvas, Ray};
use meshcolors::{Barycentric, DVec3, Filter, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};

use crate::rng::XorShift64;

/// One point of the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveRow {
    /// What this is ("uniform R = 32", "adaptive painting", "optimise 0.01", ...).
    pub variant: String,
    /// Stored samples.
    pub samples: u64,
    /// Sample bytes.
    pub bytes: u64,
    /// Atlas texels, all levels.
    pub atlas_texels: u64,
    /// Max error against the painted document.
    pub max_error: f64,
    /// Mean error.
    pub mean_error: f64,
}

fn atlas_texels(colors: &MeshColors<Rgba16>) -> u64 {
    let chain = MipChain::new(colors.clone()).expect("chain");
    let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba8Unorm).expect("atlas");
    atlas.levels().iter().map(|l| u64::from(l.width) * u64::from(l.height) * u64::from(l.layers)).sum()
}

fn error(reference: &MeshColors<Rgba16>, other: &MeshColors<Rgba16>) -> (f64, f64) {
    let mut rng = XorShift64(0x2545_f491_4f6c_dd1d);
    let mut next = || rng.fraction();
    let (mut max, mut sum, mut n) = (0.0f64, 0.0f64, 0u64);
    for f in 0..reference.mesh().face_count() {
        for _ in 0..64 {
            let (u, v) = (next(), next());
            let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
            let b = Barycentric::new(1.0 - u - v, u, v).unwrap_or(Barycentric::CENTROID);
            let (a, c) = (reference.eval(f, b, Filter::Linear), other.eval(f, b, Filter::Linear));
            if let (Ok(a), Ok(c)) = (a, c) {
                for k in 0..3 {
                    let e = (a.0[k] - c.0[k]).abs();
                    max = max.max(e);
                    sum += e;
                }
                n += 3;
            }
        }
    }
    #[expect(clippy::cast_precision_loss, reason = "counts")]
    let mean = sum / n.max(1) as f64;
    (max, mean)
}

fn row(variant: &str, reference: &MeshColors<Rgba16>, colors: &MeshColors<Rgba16>) -> AdaptiveRow {
    let (max_error, mean_error) = error(reference, colors);
    AdaptiveRow {
        variant: variant.into(),
        samples: colors.sample_count(),
        bytes: colors.sample_bytes(),
        atlas_texels: atlas_texels(colors),
        max_error,
        mean_error,
    }
}

/// Paints `mesh` and measures the curve.
pub fn run(mesh: &Arc<Mesh>, bounds: &[f64]) -> Vec<AdaptiveRow> {
    let start = Resolution::from_segments(2).expect("R");
    let cap = Resolution::from_segments(32).expect("R");
    let mut colors = MeshColors::<Rgba16>::new(mesh.clone(), start, LinearRgba::ZERO).expect("colors");
    colors
        .fill_with(|p| LinearRgba::new(0.55 + 0.3 * (2.0 * p.x).sin(), 0.5 + 0.3 * (2.0 * p.y).cos(), 0.45, 1.0))
        .expect("a finite field");
    let mut canvas = Canvas::new(colors).expect("canvas");
    canvas.settings.adaptive_cap = Some(cap);
    let (lo, hi) = mesh.bounding_box();
    let diag = lo.distance(hi);
    let mut rng = XorShift64(99);
    let mut next = || rng.fraction();
    let palette = [
        LinearRgba::new(0.8, 0.05, 0.05, 1.0),
        LinearRgba::new(0.05, 0.1, 0.7, 1.0),
        LinearRgba::new(0.95, 0.9, 0.2, 1.0),
        LinearRgba::new(0.02, 0.02, 0.02, 1.0),
    ];
    for s in 0..12 {
        let brush = Brush {
            radius: diag * (0.006 + 0.02 * next()),
            hardness: 0.8,
            flow: 0.9,
            color: palette[s % palette.len()],
            spacing: 0.25,
            ..Brush::default()
        };
        let (a, b) = (DVec3::new(next(), next(), 0.0), DVec3::new(next(), next(), 0.0));
        canvas.begin_stroke(brush, 0.0).expect("stroke");
        for i in 0..60 {
            let t = f64::from(i) / 59.0;
            let q = a.lerp(b, t);
            let origin = DVec3::new(lo.x + q.x * (hi.x - lo.x), lo.y + q.y * (hi.y - lo.y), hi.z + diag);
            if let Some(hit) = canvas.pick(&Ray { origin, direction: DVec3::NEG_Z }) {
                let n = canvas.surface_normal(hit.face, hit.bary);
                canvas.stroke_to(hit.position, n, 1.0).expect("stroke point");
            }
        }
        canvas.end_stroke().expect("end");
    }
    let painted = canvas.colors().clone();
    let mut rows = Vec::new();
    // Uniform: every face at the cap, by raising (exact: the same painting).
    let mut uniform = painted.clone();
    let all: Vec<(usize, Resolution)> = (0..mesh.face_count()).map(|f| (f, cap)).collect();
    uniform.set_resolutions(&all).expect("uniform");
    rows.push(row("uniform R = 32", &painted, &uniform));
    rows.push(row("adaptive painting (R = 2 … 32)", &painted, &painted));
    for &bound in bounds {
        let mut c = Canvas::new(painted.clone()).expect("canvas");
        c.optimise(bound).expect("optimise");
        rows.push(row(&format!("adaptive + optimise {bound}"), &painted, c.colors()));
    }
    rows
}

/// The whole benchmark on the bundled bunny at the standard error bounds, with its header
/// (machine, run time, `command`, what was measured): what `adaptive_bench` and
/// `meshcolor-studio bench adaptive` both write.
pub fn run_bunny(command: &str) -> crate::Report {
    let mesh = Arc::new(meshcolors::assets::stanford_bunny());
    let t = std::time::Instant::now();
    let rows = run(&mesh, &[0.002, 0.005, 0.01, 0.02, 0.05, 0.1]);
    let header = format!(
        "# Adaptive resolution against error\n\nMachine: {}; {:.1} s. Command: `{command}`.\n\n\
         The Stanford bunny (3 674 faces) on a smooth base at R = 2, painted with 12 random strokes \
         (radius 0.6–2.6 % of the diagonal, hardness 0.8) with adaptive refinement up to R = 32. \
         Uniform: the same painting raised to R = 32 everywhere (exact). Optimise: `Canvas::optimise(bound)` \
         (lowering by the lifted hat of `core/docs/lowering.md`, kept where the error stays within the bound). Error: \
         against the painted document, 64 random points per face, linear filter, RGB.",
        crate::machine_description(),
        t.elapsed().as_secs_f64()
    );
    report(&rows, &header)
}

/// Markdown, CSV and plot of the curve.
pub fn report(rows: &[AdaptiveRow], header: &str) -> crate::Report {
    let uniform = rows.first().map_or(1, |r| r.bytes.max(1));
    let mut md = format!(
        "{header}\n\n| variant | samples | memory | × uniform | atlas texels | max error | mean error |\n|---|---|---|---|---|---|---|\n"
    );
    let mut csv = String::from("variant,samples,bytes,atlas_texels,max_error,mean_error\n");
    for r in rows {
        #[expect(clippy::cast_precision_loss, reason = "display")]
        let ratio = r.bytes as f64 / uniform as f64;
        #[expect(clippy::cast_precision_loss, reason = "display")]
        let mib = r.bytes as f64 / f64::from(1u32 << 20);
        let _ = writeln!(
            md,
            "| {} | {} | {mib:.2} MiB | {ratio:.3} | {} | {:.2e} | {:.2e} |",
            r.variant, r.samples, r.atlas_texels, r.max_error, r.mean_error
        );
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{}",
            r.variant, r.samples, r.bytes, r.atlas_texels, r.max_error, r.mean_error
        );
    }
    crate::Report { markdown: md, csv, plot: Some(plot(rows)) }
}

/// The plot of memory against max error.
pub fn plot(rows: &[AdaptiveRow]) -> Result<Vec<u8>, String> {
    #[expect(clippy::cast_precision_loss, reason = "display")]
    let points = rows
        .iter()
        .map(|r| {
            let label = if r.variant.starts_with("uniform") {
                "uniform R = 32".to_string()
            } else if r.variant.starts_with("adaptive painting") {
                "adaptive (exact)".to_string()
            } else {
                r.variant.replace("adaptive + optimise ", "optimise ")
            };
            (r.bytes as f64 / f64::from(1u32 << 20), r.max_error, label)
        })
        .collect();
    crate::plot::scatter(
        "Memory against error: painted bunny (errors below 1e-6 drawn at 1e-6)",
        "sample memory (MiB)",
        "max error vs the painted document",
        &[crate::plot::Series { name: "Stanford bunny".into(), points }],
        (1000, 620),
        1e-6,
    )
}
