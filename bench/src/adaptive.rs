//! Adaptive resolution against error: the same strokes painted on a mesh at uniform
//! resolutions (R = 8, 16, 32, 64: every face at R, what a fixed-resolution painter keeps),
//! and adaptively (from R = 2 on a smooth base, refined under the brush up to R = 32), then
//! the adaptive painting optimised at several error bounds (`Canvas::optimise`).
//!
//! Every variant is scored against the **ground truth** of the painting: the smooth base and
//! each stroke's stamps composed analytically at the surface point in f64 (per stroke the
//! coverage `c ← c + (1 − c) · flow · falloff(distance)` over its stamps, then
//! `color ← lerp(color, brush color, opacity · c)`; what the canvas does to each sample, at any
//! point). The error is what the atlas displays at level 0 (bilinear on each face's texels, in
//! the frames of the layout each variant gets) against it, at 64 random points per face, the
//! largest channel difference (RGB): max and mean. The stamps are the same in every variant
//! (checked: placement depends on the surface, not on the resolution). Memory is stored
//! samples × 8 bytes; atlas texels of a fresh padding-1 layout, all levels.
//!
//! "At equal max error": the adaptive variant with the fewest samples whose max error is not
//! above uniform R = 32's, against uniform R = 32's memory.

use std::fmt::Write as _;
use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::paint::{Brush, Canvas, Ray, StampRecord};
use meshcolors::{AtlasFrame, DVec3, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};

use crate::rng::XorShift64;

/// One point of the curve.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveRow {
    /// What this is ("uniform R = 32", "adaptive painting", "adaptive + optimise 0.01", ...).
    pub variant: String,
    /// Stored samples.
    pub samples: u64,
    /// Sample bytes.
    pub bytes: u64,
    /// Atlas texels, all levels.
    pub atlas_texels: u64,
    /// Max error of the level-0 display against the ground truth.
    pub max_error: f64,
    /// Mean error.
    pub mean_error: f64,
}

/// The smooth base color every variant starts from.
fn base(p: DVec3) -> LinearRgba {
    LinearRgba::new(0.55 + 0.3 * (2.0 * p.x).sin(), 0.5 + 0.3 * (2.0 * p.y).cos(), 0.45, 1.0)
}

/// The strokes: a brush and the points (fractions of the bounding box in x and y) it is
/// dragged through, picked from above.
fn strokes(mesh: &Mesh) -> Vec<(Brush, Vec<(f64, f64)>)> {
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
    (0..12)
        .map(|s| {
            let brush = Brush {
                radius: diag * (0.006 + 0.02 * next()),
                hardness: 0.8,
                flow: 0.9,
                color: palette[s % palette.len()],
                spacing: 0.25,
                normal_cutoff: None,
                ..Brush::default()
            };
            let (a, b) = ((next(), next()), (next(), next()));
            let path = (0..60)
                .map(|i| {
                    let t = f64::from(i) / 59.0;
                    (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
                })
                .collect();
            (brush, path)
        })
        .collect()
}

/// Paints `strokes` on `canvas`; returns each stroke's brush and stamps.
fn paint(canvas: &mut Canvas, strokes: &[(Brush, Vec<(f64, f64)>)]) -> Vec<(Brush, Vec<StampRecord>)> {
    let (lo, hi) = canvas.colors().mesh().bounding_box();
    let diag = lo.distance(hi);
    let mut out = Vec::new();
    for (brush, path) in strokes {
        let mut stamps = canvas.begin_stroke(*brush, 0.0).expect("stroke").stamps;
        for &(x, y) in path {
            let origin = DVec3::new(lo.x + x * (hi.x - lo.x), lo.y + y * (hi.y - lo.y), hi.z + diag);
            if let Some(hit) = canvas.pick(&Ray { origin, direction: DVec3::NEG_Z }) {
                let n = canvas.surface_normal(hit.face, hit.bary);
                stamps.extend(canvas.stroke_to(hit.position, n, 1.0).expect("stroke point").stamps);
            }
        }
        stamps.extend(canvas.end_stroke().expect("end").stamps);
        out.push((*brush, stamps));
    }
    out
}

/// The painting's color at surface point `p`, in f64 (module doc).
fn truth(p: DVec3, painted: &[(Brush, Vec<StampRecord>)]) -> LinearRgba {
    let mut color = base(p);
    for (brush, stamps) in painted {
        // A stroke whose stamps' box (grown by the largest radius) misses the point leaves it.
        let grow = stamps.iter().map(|s| s.radius).fold(0.0, f64::max);
        let (lo, hi) =
            stamps.iter().fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(lo, hi), s| {
                (lo.min(s.center), hi.max(s.center))
            });
        if p.cmplt(lo - grow).any() || p.cmpgt(hi + grow).any() {
            continue;
        }
        let mut coverage = 0.0f64;
        for s in stamps {
            let a = brush.flow * brush.falloff(p.distance(s.center), s.radius);
            if a > 0.0 {
                coverage += (1.0 - coverage) * a;
            }
        }
        if coverage > 0.0 {
            color = color.lerp(brush.color, brush.opacity * coverage);
        }
    }
    color
}

fn layout_frames(colors: &MeshColors<Rgba16>) -> (Vec<AtlasFrame>, u64) {
    let chain = MipChain::new(colors.clone()).expect("chain");
    let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba8Unorm).expect("atlas");
    let frames = (0..colors.mesh().face_count()).map(|f| atlas.layout().face(f).frame).collect();
    let texels = atlas.levels().iter().map(|l| u64::from(l.width) * u64::from(l.height) * u64::from(l.layers)).sum();
    (frames, texels)
}

/// Max and mean error of `colors`' level-0 display against the ground truth.
fn error(colors: &MeshColors<Rgba16>, frames: &[AtlasFrame], painted: &[(Brush, Vec<StampRecord>)]) -> (f64, f64) {
    let mesh = colors.mesh();
    let mut rng = XorShift64(0x2545_f491_4f6c_dd1d);
    let mut next = || rng.fraction();
    let (mut max, mut sum, mut n) = (0.0f64, 0.0f64, 0u64);
    for (f, frame) in frames.iter().enumerate() {
        let [p0, p1, p2] = mesh.face_positions(f);
        for _ in 0..64 {
            let (u, v) = (next(), next());
            let (u, v) = if u + v > 1.0 { (1.0 - u, 1.0 - v) } else { (u, v) };
            let Ok(b) = meshcolors::Barycentric::new(1.0 - u - v, u, v) else { continue };
            let shown = colors.eval_atlas_bilinear(f, b, *frame);
            let want = truth(p0 * (1.0 - u - v) + p1 * u + p2 * v, painted);
            let e = (0..3).map(|k| (shown.0[k] - want.0[k]).abs()).fold(0.0, f64::max);
            max = max.max(e);
            sum += e;
            n += 1;
        }
    }
    #[expect(clippy::cast_precision_loss, reason = "counts")]
    let mean = sum / n.max(1) as f64;
    (max, mean)
}

fn row(variant: &str, colors: &MeshColors<Rgba16>, painted: &[(Brush, Vec<StampRecord>)]) -> AdaptiveRow {
    let (frames, atlas_texels) = layout_frames(colors);
    let (max_error, mean_error) = error(colors, &frames, painted);
    AdaptiveRow {
        variant: variant.into(),
        samples: colors.sample_count(),
        bytes: colors.sample_bytes(),
        atlas_texels,
        max_error,
        mean_error,
    }
}

/// Paints `mesh` every way and measures the curve.
pub fn run(mesh: &Arc<Mesh>, bounds: &[f64]) -> Vec<AdaptiveRow> {
    let strokes = strokes(mesh);
    let painted_at = |r: u64, cap: Option<u64>| {
        let r = Resolution::from_segments(r).expect("R");
        let mut colors = MeshColors::<Rgba16>::new(mesh.clone(), r, LinearRgba::ZERO).expect("colors");
        colors.fill_with(base).expect("a finite field");
        let mut canvas = Canvas::new(colors).expect("canvas");
        canvas.settings.adaptive_cap = cap.map(|c| Resolution::from_segments(c).expect("R"));
        let stamps = paint(&mut canvas, &strokes);
        (canvas, stamps)
    };
    let (adaptive, painted) = painted_at(2, Some(32));
    let mut rows = Vec::new();
    for r in [8, 16, 32, 64] {
        let (uniform, stamps) = painted_at(r, None);
        let same = stamps.len() == painted.len()
            && stamps.iter().zip(&painted).all(|(a, b)| {
                a.1.len() == b.1.len()
                    && a.1.iter().zip(&b.1).all(|(s, t)| s.center == t.center && s.radius == t.radius)
            });
        assert!(same, "the stamps at uniform R = {r} differ from the adaptive painting's");
        rows.push(row(&format!("uniform R = {r}"), uniform.colors(), &painted));
    }
    rows.push(row("adaptive painting (R = 2 … 32)", adaptive.colors(), &painted));
    for &bound in bounds {
        let mut c = Canvas::new(adaptive.colors().clone()).expect("canvas");
        c.optimise(bound).expect("optimise");
        rows.push(row(&format!("adaptive + optimise {bound}"), c.colors(), &painted));
    }
    rows
}

/// The sentence comparing memory at equal max error (module doc), if uniform R = 32 is there.
pub fn equal_error_summary(rows: &[AdaptiveRow]) -> Option<String> {
    let uniform = rows.iter().find(|r| r.variant == "uniform R = 32")?;
    let best = rows
        .iter()
        .filter(|r| r.variant.starts_with("adaptive") && r.max_error <= uniform.max_error)
        .min_by_key(|r| r.samples)?;
    #[expect(clippy::cast_precision_loss, reason = "display")]
    let ratio = best.bytes as f64 / uniform.bytes.max(1) as f64;
    Some(format!(
        "At equal max error against the ground truth: *{}* (max {:.2e}) holds the painting in {:.1} % of uniform R = 32's \
         memory (max {:.2e}).",
        best.variant,
        best.max_error,
        ratio * 100.0,
        uniform.max_error
    ))
}

/// The whole benchmark on the bundled bunny at the standard error bounds, with its header
/// (machine, run time, `command`, what was measured): what `adaptive_bench` writes.
pub fn run_bunny(command: &str) -> crate::Report {
    let mesh = Arc::new(meshcolors::assets::stanford_bunny());
    let t = std::time::Instant::now();
    let rows = run(&mesh, &[0.002, 0.005, 0.01, 0.02, 0.05, 0.1]);
    let header = format!(
        "# Adaptive resolution against error\n\nMachine: {}; {:.1} s. Command: `{command}`.\n\n\
         The Stanford bunny (3 674 faces) on a smooth base, painted with the same 12 random strokes (radius \
         0.6–2.6 % of the diagonal, hardness 0.8, flow 0.9) at uniform R = 8 … 64 and adaptively (from R = 2, \
         refined under the brush up to R = 32). Optimise: `Canvas::optimise(bound)` (lowering by the lifted hat of \
         `core/docs/lowering.md`, kept where the level-0 display moves by at most the bound). Error: the atlas's \
         level-0 display (bilinear on each face's texels, in its layout) against the ground truth (the base and \
         every stamp composed analytically in f64 at the point), 64 random points per face, largest RGB \
         difference.\n\n{}",
        crate::machine_description(),
        t.elapsed().as_secs_f64(),
        equal_error_summary(&rows).unwrap_or_default()
    );
    report(&rows, &header)
}

/// Markdown, CSV and plot of the curve.
pub fn report(rows: &[AdaptiveRow], header: &str) -> crate::Report {
    let uniform = rows.iter().find(|r| r.variant == "uniform R = 32").map_or(1, |r| r.bytes.max(1));
    let mut md = format!(
        "{header}\n\n| variant | samples | memory | × uniform R = 32 | atlas texels | max error | mean error |\n|---|---|---|---|---|---|---|\n"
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

/// The plot of memory against max error: the uniform resolutions and the adaptive variants.
pub fn plot(rows: &[AdaptiveRow]) -> Result<Vec<u8>, String> {
    #[expect(clippy::cast_precision_loss, reason = "display")]
    let point = |r: &AdaptiveRow| {
        let label = if r.variant.starts_with("adaptive painting") {
            "adaptive".to_string()
        } else {
            r.variant.replace("adaptive + optimise ", "optimise ")
        };
        (r.bytes as f64 / f64::from(1u32 << 20), r.max_error, label)
    };
    let series = vec![
        crate::plot::Series {
            name: "uniform R".into(),
            points: rows.iter().filter(|r| r.variant.starts_with("uniform")).map(point).collect(),
        },
        crate::plot::Series {
            name: "adaptive (+ optimise)".into(),
            points: rows.iter().filter(|r| r.variant.starts_with("adaptive")).map(point).collect(),
        },
    ];
    crate::plot::scatter(
        "Memory against error: painted bunny, level-0 display vs f64 ground truth",
        "sample memory (MiB)",
        "max error vs ground truth",
        &series,
        (1000, 620),
        1e-6,
    )
}
