//! Brush stamp latency, with the atlas kept up to date, on a mesh.

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::atlas::{LayoutOptions, TexelFormat, TexelStore};
use meshcolors::paint::{Brush, Canvas, Ray};
use meshcolors::{DVec3, LinearRgba, Mesh, MeshColors, Resolution, Rgba16};

use crate::machine::percentile;

/// Timings of one run.
#[derive(Debug, Clone, Default)]
pub struct StampTimes {
    /// Seconds per stamp, every stamp.
    pub all: Vec<f64>,
    /// Seconds per stamp that refined resolutions (faces moved into free or grown blocks).
    pub refining: Vec<f64>,
    /// Seconds per stamp that laid the atlas out again (the texture limits allowed no growth).
    pub relayout: Vec<f64>,
    /// Bytes of atlas data each non-refining stamp rewrote.
    pub bytes: Vec<f64>,
    /// Seconds to build the canvas and the atlas.
    pub setup: f64,
}

/// SplitMix64.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    #[expect(clippy::cast_precision_loss, reason = "random floats")]
    fn f64(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Paints `strokes` strokes of `stamps` stamps each across the front of `mesh`, with a
/// brush of `radius_fraction` of the bounding-box diagonal, starting at resolution `start`
/// with adaptive refinement up to `cap` (or none), an atlas of `format` kept up to date
/// (its texels stored as `store` says).
#[expect(clippy::too_many_arguments, reason = "the benchmark's parameters")]
pub fn stamp_times(
    mesh: &Arc<Mesh>,
    start: Resolution,
    cap: Option<Resolution>,
    radius_fraction: f64,
    strokes: u32,
    stamps: u32,
    format: TexelFormat,
    store: TexelStore,
) -> StampTimes {
    let t0 = Instant::now();
    let mut colors =
        MeshColors::<Rgba16>::new(mesh.clone(), start, LinearRgba::new(0.8, 0.8, 0.8, 1.0)).expect("colors");
    colors
        .fill_with(|p| LinearRgba::new(0.5 + 0.4 * (3.0 * p.x).sin(), 0.5 + 0.4 * (3.0 * p.y).sin(), 0.6, 1.0))
        .expect("a finite field");
    let mut canvas = Canvas::new(colors).expect("canvas");
    canvas.settings.adaptive_cap = cap;
    canvas.enable_atlas_with(LayoutOptions::for_painting(), format, store).expect("atlas");
    let mut times = StampTimes { setup: t0.elapsed().as_secs_f64(), ..StampTimes::default() };
    let (lo, hi) = mesh.bounding_box();
    let diag = lo.distance(hi);
    let mut rng = Rng(17);
    let brush = Brush { radius: radius_fraction * diag, hardness: 0.6, flow: 0.6, spacing: 0.25, ..Brush::default() };
    for _ in 0..strokes {
        // A straight screen-space path across the mesh, seen along -Z.
        let (a, b) = (DVec3::new(rng.f64(), rng.f64(), 0.0), DVec3::new(rng.f64(), rng.f64(), 0.0));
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
            times.all.push(dt);
            if edit.atlas.relayout {
                times.relayout.push(dt);
            } else if edit.resolution.is_some() {
                times.refining.push(dt);
            } else if let Some(u) = &edit.atlas.update {
                #[expect(clippy::cast_precision_loss, reason = "a byte count")]
                times.bytes.push(u.bytes as f64);
            }
        }
        canvas.end_stroke().expect("end");
    }
    times
}

/// A Markdown table row of a run.
pub fn row(name: &str, faces: usize, times: &StampTimes) -> String {
    let ms = |v: &[f64], p: f64| if v.is_empty() { f64::NAN } else { 1e3 * percentile(v, p) };
    let mut s = String::new();
    write!(
        s,
        "| {name} | {faces} | {:.0} ms | {} | {:.2} ms | {:.2} ms | {} | {:.1} ms | {} | {:.0} ms | {:.1} KiB |",
        times.setup * 1e3,
        times.all.len(),
        ms(&times.all, 50.0),
        ms(&times.all, 90.0),
        times.refining.len(),
        ms(&times.refining, 50.0),
        times.relayout.len(),
        ms(&times.relayout, 50.0),
        if times.bytes.is_empty() { f64::NAN } else { percentile(&times.bytes, 50.0) / 1024.0 },
    )
    .expect("write to a String");
    s
}
