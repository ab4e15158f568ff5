//! Core benchmarks: import, full atlas build (texels per second and as a multiple of a memcpy
//! of the same bytes, measured side by side), BVH build and picking, stamp latency with the
//! incremental atlas update. Single-threaded; medians of repetitions.

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::paint::{Bvh, Ray};
use meshcolors::{DVec3, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};

use crate::machine::{machine_description, percentile};

/// One mesh's figures.
#[derive(Debug, Clone, PartialEq)]
pub struct CoreRow {
    /// Mesh name.
    pub mesh: String,
    /// Faces.
    pub faces: usize,
    /// Face resolution used.
    pub resolution: u32,
    /// Import (parse, weld, validate) seconds, when the mesh came from a file.
    pub import_s: Option<f64>,
    /// Mip chain build seconds.
    pub mip_s: f64,
    /// Full atlas build seconds (layout + texels, RGBA16F), median.
    pub atlas_s: f64,
    /// Atlas texels over all levels.
    pub atlas_texels: u64,
    /// Atlas bytes.
    pub atlas_bytes: u64,
    /// Median seconds to copy the same number of bytes (`Vec::clone`: allocation and first
    /// touch included), measured alternately.
    pub memcpy_s: f64,
    /// Median seconds to copy them into buffers already allocated and touched (a warm memcpy).
    pub warm_memcpy_s: f64,
    /// BVH build seconds.
    pub bvh_s: f64,
    /// Median seconds per pick (a ray at a random face's centroid).
    pub pick_s: f64,
    /// Median seconds per brush stamp (samples, mip chain, RGBA8 atlas update).
    pub stamp_s: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    percentile(&v, 50.0)
}

/// Measures one mesh at uniform resolution `r`.
pub fn measure(name: &str, mesh: &Arc<Mesh>, r: Resolution, import_s: Option<f64>, reps: usize) -> CoreRow {
    let mut colors = MeshColors::<Rgba16>::new(mesh.clone(), r, LinearRgba::ZERO).expect("mesh colors");
    colors
        .fill_with(|p| LinearRgba::new(0.5 + 0.5 * (9.0 * p.x).sin(), 0.5 + 0.5 * (7.0 * p.y).cos(), 0.5, 1.0))
        .expect("a finite field");
    let t = Instant::now();
    let chain = MipChain::new(colors).expect("mip chain");
    let mip_s = t.elapsed().as_secs_f64();
    let mut atlas_times = Vec::new();
    let mut copy_times = Vec::new();
    let mut warm_times = Vec::new();
    let mut atlas = None;
    for _ in 0..reps {
        let t = Instant::now();
        let a = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba16Float).expect("atlas");
        atlas_times.push(t.elapsed().as_secs_f64());
        // The same bytes copied, right after (side by side in the same run).
        let t = Instant::now();
        let mut copies: Vec<Vec<u8>> = a.levels().iter().map(|l| l.data.clone()).collect();
        copy_times.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        for (c, l) in copies.iter_mut().zip(a.levels()) {
            c.copy_from_slice(&l.data);
        }
        warm_times.push(t.elapsed().as_secs_f64());
        std::hint::black_box(&copies);
        atlas = Some(a);
    }
    let atlas = atlas.expect("at least one repetition");
    let atlas_texels =
        atlas.levels().iter().map(|l| u64::from(l.width) * u64::from(l.height) * u64::from(l.layers)).sum();
    let t = Instant::now();
    let bvh = Bvh::new(mesh);
    let bvh_s = t.elapsed().as_secs_f64();
    let mut rng = crate::rng::XorShift64(0x9e37_79b9_7f4a_7c15);
    let mut next = || rng.next_u64();
    let mut picks = Vec::new();
    for _ in 0..20 {
        let t = Instant::now();
        for _ in 0..500 {
            let f = usize::try_from(next() % mesh.face_count() as u64).unwrap_or(0);
            let [p0, p1, p2] = mesh.face_positions(f);
            let c = (p0 + p1 + p2) / 3.0;
            let n = (p1 - p0).cross(p2 - p0).try_normalize().unwrap_or(DVec3::Z);
            std::hint::black_box(bvh.intersect(mesh, &Ray { origin: c + n * 10.0, direction: -n }));
        }
        picks.push(t.elapsed().as_secs_f64() / 500.0);
    }
    let stamps = crate::paint::stamp_times(
        mesh,
        r,
        None,
        0.015,
        3,
        30,
        TexelFormat::Rgba8Unorm,
        meshcolors::atlas::TexelStore::Kept,
    );
    CoreRow {
        mesh: name.into(),
        faces: mesh.face_count(),
        resolution: r.segments(),
        import_s,
        mip_s,
        atlas_s: median(atlas_times),
        atlas_texels,
        atlas_bytes: atlas.byte_size(),
        memcpy_s: median(copy_times),
        warm_memcpy_s: median(warm_times),
        bvh_s,
        pick_s: median(picks),
        stamp_s: median(stamps.all),
    }
}

/// Runs the core benchmark on the bunny (R = 16) and, given its PLY, the dragon (R = 2).
pub fn run(dragon: Option<&Path>, progress: &mut dyn FnMut(&str)) -> Result<Vec<CoreRow>, String> {
    let mut rows = Vec::new();
    progress("bunny");
    let t = Instant::now();
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let import = t.elapsed().as_secs_f64();
    rows.push(measure(
        "Stanford bunny",
        &bunny,
        Resolution::from_segments(16).map_err(|e| e.to_string())?,
        Some(import),
        7,
    ));
    if let Some(path) = dragon {
        progress("dragon: import");
        let t = Instant::now();
        let bytes = std::fs::read(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
        let mut imported = meshcolors_io::read_ply(&bytes).map_err(|e| e.to_string())?;
        imported.weld();
        imported.drop_repeated_vertex_faces();
        let mesh = Arc::new(imported.to_mesh().map_err(|e| e.to_string())?);
        let import = t.elapsed().as_secs_f64();
        progress("dragon: measuring");
        rows.push(measure(
            "Stanford dragon",
            &mesh,
            Resolution::from_segments(2).map_err(|e| e.to_string())?,
            Some(import),
            3,
        ));
    }
    Ok(rows)
}

/// The rows as CSV (seconds and counts).
pub fn csv(rows: &[CoreRow]) -> String {
    let mut s = String::from(
        "mesh,faces,R,import_s,mip_s,atlas_s,atlas_texels,atlas_bytes,memcpy_s,warm_memcpy_s,bvh_s,pick_s,stamp_s\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.mesh,
            r.faces,
            r.resolution,
            r.import_s.map_or(String::new(), |x| format!("{x:.6}")),
            r.mip_s,
            r.atlas_s,
            r.atlas_texels,
            r.atlas_bytes,
            r.memcpy_s,
            r.warm_memcpy_s,
            r.bvh_s,
            r.pick_s,
            r.stamp_s
        );
    }
    s
}

/// The rows as a Markdown report naming the machine.
pub fn markdown(rows: &[CoreRow], command: &str) -> String {
    #[expect(clippy::cast_precision_loss, reason = "display values")]
    let rate = |n: u64, s: f64| n as f64 / s / 1e6;
    let mut s = format!(
        "# Core benchmark\n\nMachine: {}; single-threaded; native release build. Command: `{command}`.\n\n\
         Atlas build: layout and texels of every level, RGBA16F, median of repetitions; memcpy: a copy \
         of the same bytes measured right after each build, into new buffers (`Vec::clone`, allocation and \
         first touch included) and into buffers already touched (warm). Stamp: samples, mip chain and an \
         RGBA8 atlas kept on the CPU, no refinement.\n\n\
         | mesh | faces | R | import | mip chain | atlas build | atlas texels | Mtexel/s | × memcpy | × warm memcpy | BVH build | pick | stamp |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        machine_description()
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.1} ms | {:.1} ms | {} | {:.1} | {:.0}× | {:.0}× | {:.1} ms | {:.1} µs | {:.2} ms |",
            r.mesh,
            r.faces,
            r.resolution,
            r.import_s.map_or("–".into(), |x| format!("{:.1} ms", x * 1e3)),
            r.mip_s * 1e3,
            r.atlas_s * 1e3,
            r.atlas_texels,
            rate(r.atlas_texels, r.atlas_s),
            r.atlas_s / r.memcpy_s.max(1e-9),
            r.atlas_s / r.warm_memcpy_s.max(1e-9),
            r.bvh_s * 1e3,
            r.pick_s * 1e6,
            r.stamp_s * 1e3
        );
    }
    s
}
