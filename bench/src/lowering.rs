//! The lowering filters (`meshcolors::LoweringFilter`) measured against the f64 box average:
//! the bunny's faces are halved (uniform R = 16 → 8, and mixed R = 4 / 8 / 16 → 2 / 4 / 8)
//! under three paints (a high-contrast random color per sample, a smooth field, thin lines),
//! and every new interior sample is compared with the mean of the old field over its cell
//! (the part of the six new sub-triangles around it nearer to it than to their other
//! corners), integrated in f64 on a 6 × 6 centroid rule per sub-triangle. Also measured: the
//! range of the new values (f64 storage, nothing clipped), how far the mean of the field
//! moves (Rgba16, the surface integral from the geometry), what lowering a raise gives back,
//! and the run time.

use meshcolors::lattice::lattice_points;
use std::fmt::Write as _;
use std::sync::Arc;

use meshcolors::{
    Barycentric, ColorStorage, DVec3, LinearRgba, LoweringFilter, Mesh, MeshColors, Resolution, Rgba16, Rgba64F,
};

use crate::rng::XorShift64;

/// One filter on one case.
#[derive(Debug, Clone, PartialEq)]
pub struct LoweringRow {
    /// The resolutions and the paint.
    pub case: String,
    /// The filter.
    pub filter: &'static str,
    /// Max, mean and RMS difference from the box average over new interior samples (RGB).
    pub box_max: f64,
    /// Mean difference.
    pub box_mean: f64,
    /// RMS difference.
    pub box_rms: f64,
    /// The smallest and the largest new value (f64 storage).
    pub range: (f64, f64),
    /// How far the mean of the field moved, Rgba16 storage (largest channel).
    pub mean_drift: f64,
    /// Largest change after raising every face and lowering it again (Rgba16).
    pub raise_lower: f64,
    /// Milliseconds for the lowering (f64 storage).
    pub millis: f64,
}

/// The filters compared, with their names.
pub const FILTERS: [(LoweringFilter, &str); 4] = [
    (LoweringFilter::LiftedHat, "lifted hat (default)"),
    (LoweringFilter::LimitedLifting, "limited lifting"),
    (LoweringFilter::Lifting, "lifting"),
    (LoweringFilter::Hat, "area-weighted hat"),
];

/// The paints: a high-contrast random color per lattice point, a smooth field, thin lines.
fn paint(kind: usize, p: DVec3, diagonal: f64, rng: &mut XorShift64) -> LinearRgba {
    match kind {
        0 => {
            let mut bit = || if rng.fraction() < 0.5 { 0.0 } else { 1.0 };
            LinearRgba::new(bit(), bit(), bit(), 1.0)
        }
        1 => {
            let q = p * (12.0 / diagonal);
            LinearRgba::new(0.5 + 0.5 * q.x.sin(), 0.5 + 0.5 * (q.y + 1.0).sin(), 0.5 + 0.5 * (q.z * 0.7).cos(), 1.0)
        }
        _ => {
            // Lines about a fifth of an R = 16 cell wide on the bunny, in three directions.
            let line = |t: f64| if (t * 40.0 / diagonal).rem_euclid(1.0) < 0.04 { 1.0 } else { 0.0 };
            LinearRgba::new(line(p.x + p.y), line(p.y - 0.5 * p.z), line(p.z + 0.3 * p.x), 1.0)
        }
    }
}

const PAINTS: [&str; 3] = ["random color per sample", "smooth field", "thin lines"];

/// Mesh colors at `res` with paint `kind` at every stored lattice point.
fn painted(mesh: &Arc<Mesh>, res: &[Resolution], kind: usize) -> MeshColors<Rgba64F> {
    let mut colors =
        MeshColors::<Rgba64F>::with_resolutions(mesh.clone(), res.to_vec(), LinearRgba::ZERO).expect("colors");
    let (lo, hi) = mesh
        .positions()
        .iter()
        .fold((DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    let diagonal = (hi - lo).length();
    let mut rng = XorShift64(0x9e37_79b9_7f4a_7c15 ^ kind as u64);
    for f in 0..mesh.face_count() {
        let r = colors.face_resolution(f).segments();
        let [p0, p1, p2] = mesh.face_positions(f);
        for (a, b) in lattice_points(r) {
            let (u, v) = (f64::from(a) / f64::from(r), f64::from(b) / f64::from(r));
            let p = p0 + (p1 - p0) * u + (p2 - p0) * v;
            // Points interpolated from a coarser edge have no sample of their own.
            let _ = colors.set_lattice(f, a, b, paint(kind, p, diagonal, &mut rng));
        }
    }
    colors
}

/// The mean of `old` over the cell of interior lattice point `(a, b)` of face `f` at
/// resolution `r` (the new lattice).
fn box_average(old: &MeshColors<Rgba64F>, f: usize, r: u32, a: u32, b: u32) -> LinearRgba {
    const N: u32 = 6;
    let x = (f64::from(a), f64::from(b));
    let around: [(f64, f64); 6] = [(1.0, 0.0), (0.0, 1.0), (-1.0, 1.0), (-1.0, 0.0), (0.0, -1.0), (1.0, -1.0)];
    let (mut sum, mut n) = (LinearRgba::ZERO, 0u32);
    for k in 0..6 {
        let (y, z) = (around[k], around[(k + 1) % 6]);
        for j in 0..N {
            for i in 0..N - j {
                // The upward and (where it exists) the downward small triangle's centroid.
                let mut centroids = vec![(f64::from(i) + 1.0 / 3.0, f64::from(j) + 1.0 / 3.0)];
                if i + j + 1 < N {
                    centroids.push((f64::from(i) + 2.0 / 3.0, f64::from(j) + 2.0 / 3.0));
                }
                for (s, t) in centroids {
                    let (l1, l2) = (s / f64::from(N), t / f64::from(N));
                    let l0 = 1.0 - l1 - l2;
                    if l0 < l1 || l0 < l2 {
                        continue;
                    }
                    let pa = x.0 + l1 * y.0 + l2 * z.0;
                    let pb = x.1 + l1 * y.1 + l2 * z.1;
                    let (u, v) = (pa / f64::from(r), pb / f64::from(r));
                    let bary = Barycentric::new(1.0 - u - v, u, v).expect("inside the face");
                    sum += old.eval_linear(f, bary);
                    n += 1;
                }
            }
        }
    }
    sum * (1.0 / f64::from(n))
}

/// The integral of the field over the surface (each face's lattice, sub-triangle by
/// sub-triangle), per unit area.
fn surface_mean<S: ColorStorage>(colors: &MeshColors<S>) -> LinearRgba {
    let mesh = colors.mesh();
    let (mut total, mut area) = (LinearRgba::ZERO, 0.0);
    for f in 0..mesh.face_count() {
        let [p0, p1, p2] = mesh.face_positions(f);
        let face_area = 0.5 * (p1 - p0).cross(p2 - p0).length();
        area += face_area;
        let r = colors.face_resolution(f).segments();
        let cell = face_area / f64::from(r * r) / 3.0;
        let at = |a: u32, b: u32| colors.lattice_value(f, a, b);
        for b in 0..r {
            for a in 0..r - b {
                total += (at(a, b) + at(a + 1, b) + at(a, b + 1)) * cell;
                if a + b + 2 <= r {
                    total += (at(a + 1, b) + at(a + 1, b + 1) + at(a, b + 1)) * cell;
                }
            }
        }
    }
    total * (1.0 / area)
}

fn largest_difference<S: ColorStorage>(a: &MeshColors<S>, b: &MeshColors<S>) -> f64 {
    let mut worst = 0.0f64;
    a.for_each_key(|k| worst = worst.max(a.get(k).expect("key").max_abs_diff(b.get(k).expect("key"))));
    worst
}

/// Every case and filter on `mesh`.
pub fn run(mesh: &Arc<Mesh>) -> Vec<LoweringRow> {
    let n = mesh.face_count();
    let r = |s: u64| Resolution::from_segments(s).expect("resolution");
    let uniform = vec![r(16); n];
    let mixed: Vec<Resolution> = (0..n).map(|f| r([4, 8, 16][(f * 7 + f / 5) % 3])).collect();
    let all: Vec<usize> = (0..n).collect();
    let mut rows = Vec::new();
    for (res, res_name) in [(&uniform, "R = 16 → 8"), (&mixed, "R = 4/8/16 → 2/4/8")] {
        for (kind, paint_name) in PAINTS.iter().enumerate() {
            let old = painted(mesh, res, kind);
            // The box averages of every new interior sample.
            let mut targets = Vec::new();
            for (f, r) in res.iter().enumerate() {
                let rn = r.halved().segments();
                for b in 1..rn {
                    for a in 1..rn - b {
                        targets.push((f, a, b, box_average(&old, f, rn, a, b)));
                    }
                }
            }
            let old16: MeshColors<Rgba16> = old.convert();
            let mean_before = surface_mean(&old16);
            for (filter, name) in FILTERS {
                let mut new = old.clone();
                let t = std::time::Instant::now();
                new.halve_faces_with(&all, filter).expect("halve");
                let millis = t.elapsed().as_secs_f64() * 1e3;
                let (mut max, mut sum, mut sq, mut count) = (0.0f64, 0.0, 0.0, 0u64);
                for &(f, a, b, reference) in &targets {
                    let v = new.lattice_value(f, a, b);
                    for c in 0..3 {
                        let e = (v.0[c] - reference.0[c]).abs();
                        max = max.max(e);
                        sum += e;
                        sq += e * e;
                        count += 1;
                    }
                }
                #[expect(clippy::cast_precision_loss, reason = "counts")]
                let (mean, rms) = (sum / count as f64, (sq / count as f64).sqrt());
                let mut range = (f64::INFINITY, f64::NEG_INFINITY);
                new.for_each_key(|k| {
                    for c in new.get(k).expect("key").0 {
                        range = (range.0.min(c), range.1.max(c));
                    }
                });
                let mut new16 = old16.clone();
                new16.halve_faces_with(&all, filter).expect("halve");
                let mean_drift = surface_mean(&new16).max_abs_diff(mean_before);
                let mut cycled = old16.clone();
                cycled.double_faces(&all).expect("double");
                cycled.halve_faces_with(&all, filter).expect("halve");
                let raise_lower = largest_difference(&old16, &cycled);
                rows.push(LoweringRow {
                    case: format!("{res_name}, {paint_name}"),
                    filter: name,
                    box_max: max,
                    box_mean: mean,
                    box_rms: rms,
                    range,
                    mean_drift,
                    raise_lower,
                    millis,
                });
            }
        }
    }
    rows
}

/// The benchmark on the bundled bunny, as Markdown and CSV.
pub fn run_bunny(command: &str) -> crate::Report {
    let mesh = Arc::new(meshcolors::assets::stanford_bunny());
    let t = std::time::Instant::now();
    let rows = run(&mesh);
    let mut md = format!(
        "# Lowering filters against the f64 box average\n\nMachine: {}; {:.1} s. Command: `{command}`.\n\n\
         The Stanford bunny ({} faces), every face halved once. Box error: each new interior sample \
         against the mean of the old field over its cell (f64, 6 × 6 centroid rule per sub-triangle), \
         RGB. Range: the smallest and largest new value in f64 storage (nothing clipped). Mean drift: \
         the surface integral of the field per unit area before and after, in Rgba16 (rounding alone \
         allows 7.6e-6). Raise + lower: the largest change when every face is doubled and halved \
         again (Rgba16; one step is 1.5e-5). Time: the lowering in f64 storage.\n\n\
         | case | filter | box max | box mean | box RMS | range | mean drift | raise + lower | ms |\n\
         |---|---|---|---|---|---|---|---|---|\n",
        crate::machine_description(),
        t.elapsed().as_secs_f64(),
        mesh.face_count()
    );
    let mut csv = String::from("case,filter,box_max,box_mean,box_rms,min,max,mean_drift,raise_lower,ms\n");
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {:.3} | {:.4} | {:.4} | [{:.3}, {:.3}] | {:.1e} | {:.1e} | {:.0} |",
            r.case,
            r.filter,
            r.box_max,
            r.box_mean,
            r.box_rms,
            r.range.0,
            r.range.1,
            r.mean_drift,
            r.raise_lower,
            r.millis
        );
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{:.1}",
            r.case,
            r.filter,
            r.box_max,
            r.box_mean,
            r.box_rms,
            r.range.0,
            r.range.1,
            r.mean_drift,
            r.raise_lower,
            r.millis
        );
    }
    crate::Report { markdown: md, csv, plot: None }
}
