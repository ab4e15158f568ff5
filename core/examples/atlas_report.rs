//! Measures the atlas and prints a Markdown report: faces paired, texels per stored sample,
//! full build time (against a memcpy of the same bytes), incremental update per brush stamp,
//! the padding measurement and the RGBA8 policy for extrapolated texels.
//!
//! `cargo run --release -p meshcolors --example atlas_report [-- OUT.md]`
#![expect(clippy::print_stdout, reason = "a report printed on stdout")]
#![expect(clippy::cast_precision_loss, clippy::cast_possible_truncation, reason = "report arithmetic")]

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::rng::SplitMix64;

use meshcolors::atlas::{Atlas, AtlasLayout, LayoutOptions, TexelFormat, WeightPrecision, measure};
use meshcolors::{
    DVec3, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16, SampleKey, faces_seeing, procedural,
};

fn median_secs(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn painted(mesh: &Arc<Mesh>, r: u32) -> MipChain<Rgba16> {
    let mut colors =
        MeshColors::<Rgba16>::new(mesh.clone(), Resolution::from_segments(u64::from(r)).unwrap(), LinearRgba::ZERO)
            .unwrap();
    colors
        .fill_with(|p| {
            LinearRgba::new(
                0.5 + 0.5 * (7.0 * p.x).sin(),
                0.5 + 0.5 * (5.0 * p.y).cos(),
                0.5 + 0.5 * (3.0 * p.z).sin(),
                1.0,
            )
        })
        .expect("a finite field");
    MipChain::new(colors).unwrap()
}

/// Faces whose centroid lies within `radius` of `center`.
fn stamp_faces(mesh: &Mesh, center: DVec3, radius: f64) -> Vec<u32> {
    (0..mesh.face_count())
        .filter(|&f| {
            let [a, b, c] = mesh.face_positions(f);
            ((a + b + c) / 3.0).distance(center) <= radius
        })
        .map(|f| f as u32)
        .collect()
}

fn bbox_diagonal(mesh: &Mesh) -> f64 {
    let (lo, hi) = mesh.bounding_box();
    lo.distance(hi)
}

fn main() {
    let out_path = std::env::args().nth(1);
    let mut md = String::new();
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    writeln!(md, "# Atlas report\n\nMachine: {cpu}, {cores} cores; single-threaded CPU code, release build.\n")
        .unwrap();

    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let big = Arc::new(procedural::subdivide(&procedural::subdivide(&procedural::subdivide(&bunny))));
    let meshes = [("bunny", bunny.clone(), 16u32), ("bunny subdivided 3x", big.clone(), 8u32)];

    writeln!(md, "## Faces paired\n\n| mesh | faces | uniform R | paired | mixed R (random 1..16) paired |\n|---|---|---|---|---|").unwrap();
    for (name, mesh, r) in &meshes {
        let uniform = vec![Resolution::from_segments(u64::from(*r)).unwrap(); mesh.face_count()];
        let l = AtlasLayout::new(mesh, &uniform, LayoutOptions::default()).unwrap();
        let mut rng = SplitMix64(7);
        let mixed: Vec<Resolution> =
            (0..mesh.face_count()).map(|_| Resolution::from_log2((rng.next_u64() % 5) as u8).unwrap()).collect();
        let lm = AtlasLayout::new(mesh, &mixed, LayoutOptions::default()).unwrap();
        let pct = |n: usize| 100.0 * n as f64 / mesh.face_count() as f64;
        writeln!(
            md,
            "| {name} | {} | {r} | {:.2} % | {:.2} % |",
            mesh.face_count(),
            pct(l.paired_faces()),
            pct(lm.paired_faces())
        )
        .unwrap();
    }

    writeln!(md, "\n## Atlas texels per stored sample (bunny, uniform R, pairing on)\n").unwrap();
    writeln!(
        md,
        "| R | samples | padding 1: level 0 | padding 1: all levels | padding 0: all levels |\n|---|---|---|---|---|"
    )
    .unwrap();
    for k in 0..=6u8 {
        let r = Resolution::from_log2(k).unwrap();
        let colors = MeshColors::<Rgba16>::new(bunny.clone(), r, LinearRgba::ZERO).unwrap();
        let samples = colors.sample_count() as f64;
        let res = colors.face_resolutions().to_vec();
        let l1 = AtlasLayout::new(&bunny, &res, LayoutOptions::default()).unwrap();
        let l0 = AtlasLayout::new(&bunny, &res, LayoutOptions { padding: 0, ..LayoutOptions::default() }).unwrap();
        let [w, h] = l1.level_size(0);
        let level0 = f64::from(w) * f64::from(h) * f64::from(l1.page_count());
        writeln!(
            md,
            "| {} | {} | {:.2} | {:.2} | {:.2} |",
            r.segments(),
            samples,
            level0 / samples,
            l1.texel_count() as f64 / samples,
            l0.texel_count() as f64 / samples
        )
        .unwrap();
    }

    writeln!(md, "\n## Full build and incremental update\n").unwrap();
    writeln!(md, "A stamp repaints every sample of the faces whose centroid is within 3 % of the bounding-box diagonal of a random point, then refreshes the mip chain and rewrites the affected blocks at every level (`Atlas::apply_edit`). Medians of 5 builds and 41 stamps.\n").unwrap();
    writeln!(md, "| mesh | R | format | atlas | texels per sample (all levels) | build | Mtexel/s | memcpy of same bytes | build / memcpy | stamp faces | stamp update | bytes per stamp |\n|---|---|---|---|---|---|---|---|---|---|---|---|").unwrap();
    for (name, mesh, r) in &meshes {
        let mut chain = painted(mesh, *r);
        for format in TexelFormat::ALL {
            let mut atlas = Atlas::build(&chain, LayoutOptions::default(), format).unwrap();
            let build = median_secs(5, || {
                std::hint::black_box(Atlas::build(&chain, LayoutOptions::default(), format).unwrap());
            });
            let bytes = atlas.byte_size();
            let src: Vec<u8> = vec![1; bytes as usize];
            let mut dst: Vec<u8> = vec![0; bytes as usize];
            let memcpy = median_secs(5, || {
                dst.copy_from_slice(std::hint::black_box(&src));
                std::hint::black_box(&dst);
            });
            let texels = atlas.layout().texel_count() as f64;
            let mut rng = SplitMix64(11);
            let radius = 0.03 * bbox_diagonal(mesh);
            let (mut times, mut stamp_bytes, mut stamp_faces_n) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..41 {
                let f = (rng.next_u64() % mesh.face_count() as u64) as usize;
                let [a, b, c] = mesh.face_positions(f);
                let faces = stamp_faces(mesh, (a + b + c) / 3.0, radius);
                let color = LinearRgba::new(rng.unit(), rng.unit(), rng.unit(), 1.0);
                let start = Instant::now();
                let (mut vs, mut es) = (Vec::new(), Vec::new());
                for &f in &faces {
                    let fu = f as usize;
                    vs.extend(mesh.faces()[fu]);
                    es.extend(mesh.face_edges(fu));
                    let base = chain.base_mut();
                    for i in 0..base.face_samples(fu).len() {
                        base.set(SampleKey::Face { face: f, index: i as u32 }, color).unwrap();
                    }
                }
                for &v in &vs {
                    chain.base_mut().set(SampleKey::Vertex(v), color).unwrap();
                }
                for &e in &es {
                    for i in 1..chain.base().edge_resolution(e as usize).segments() {
                        chain.base_mut().set(SampleKey::Edge { edge: e, index: i }, color).unwrap();
                    }
                }
                let dirty = faces_seeing(mesh, &vs, &es, &faces);
                let update = atlas.apply_edit(&mut chain, &dirty).unwrap();
                times.push(start.elapsed().as_secs_f64());
                stamp_bytes.push(update.bytes as f64);
                stamp_faces_n.push(faces.len() as f64);
            }
            let med = |v: &[f64]| measure::percentile(v, 50.0);
            writeln!(
                md,
                "| {name} | {r} | {} | {:.1} MiB | {:.2} | {:.1} ms | {:.1} | {:.2} ms | {:.0}x | {:.0} | {:.2} ms | {:.1} KiB |",
                format.name(),
                bytes as f64 / f64::from(1 << 20),
                texels / chain.base().sample_count() as f64,
                build * 1e3,
                texels / build / 1e6,
                memcpy * 1e3,
                build / memcpy,
                med(&stamp_faces_n),
                med(&times) * 1e3,
                med(&stamp_bytes) / 1024.0
            )
            .unwrap();
        }
    }

    writeln!(md, "\n## Padding between blocks\n").unwrap();
    writeln!(md, "Largest change of the exact sampler when points on the axis-aligned edges of every face are pushed `delta` texels out of the face (bunny, R = 8, random colors, 4 points per edge). Interpolated texture coordinates land a little outside the triangle at its border; f32 coordinates on an 8192-texel page are good to about 1e-3 texel.\n").unwrap();
    writeln!(md, "| delta (texels) | padding 0 | padding 1 |\n|---|---|---|").unwrap();
    let mut noisy =
        MeshColors::<Rgba16>::new(bunny.clone(), Resolution::from_segments(8).unwrap(), LinearRgba::ZERO).unwrap();
    let mut rng = SplitMix64(3);
    let mut keys = Vec::new();
    noisy.for_each_key(|k| keys.push(k));
    for k in keys {
        noisy.set(k, LinearRgba::new(rng.unit(), rng.unit(), rng.unit(), 1.0)).unwrap();
    }
    let noisy = MipChain::new(noisy).unwrap();
    for delta in [1e-4, 1e-3, 1.0 / 512.0, 0.01, 0.1, 0.49] {
        let leak = |padding| {
            measure::leg_leak(
                &Atlas::build(&noisy, LayoutOptions { padding, ..LayoutOptions::default() }, TexelFormat::Rgba32Float)
                    .unwrap(),
                delta,
                4,
            )
        };
        writeln!(md, "| {delta:.4} | {:.2e} | {:.2e} |", leak(0), leak(1)).unwrap();
    }

    writeln!(md, "\n## RGBA8: extrapolated texels outside [0, 1]\n").unwrap();
    writeln!(md, "Seam along shared edges through an RGBA8 (linear) atlas, exact weights, 16 points per edge, level 0, in units of 1/255. *Naive*: no pairing, the same diagonal for every face, `c3` clamped. *Policy*: pairing, and per unpaired face the diagonal that keeps `c3` in range best, then clamped.\n").unwrap();
    writeln!(md, "| colors | R | naive p50 | naive p99 | naive max | policy p50 | policy p99 | policy max | faces paired |\n|---|---|---|---|---|---|---|---|---|").unwrap();
    for (label, random) in [("random per sample", true), ("smooth", false)] {
        for r in [1u32, 4] {
            let mut colors = MeshColors::<Rgba16>::new(
                bunny.clone(),
                Resolution::from_segments(u64::from(r)).unwrap(),
                LinearRgba::ZERO,
            )
            .unwrap();
            if random {
                let mut rng = SplitMix64(5);
                let mut keys = Vec::new();
                colors.for_each_key(|k| keys.push(k));
                for k in keys {
                    colors.set(k, LinearRgba::new(rng.unit(), rng.unit(), rng.unit(), 1.0)).unwrap();
                }
            } else {
                colors
                    .fill_with(|p| {
                        LinearRgba::new(
                            0.5 + 0.5 * (2.0 * p.x).sin(),
                            0.5 + 0.5 * (2.0 * p.y).cos(),
                            0.5 + 0.5 * p.z.sin(),
                            1.0,
                        )
                    })
                    .expect("a finite field");
            }
            let chain = MipChain::new(colors).unwrap();
            let naive_layout = AtlasLayout::new(
                &bunny,
                chain.base().face_resolutions(),
                LayoutOptions { pairing: false, ..LayoutOptions::default() },
            )
            .unwrap();
            let naive = Atlas::from_layout(&chain, naive_layout, TexelFormat::Rgba8Unorm).unwrap();
            let policy = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba8Unorm).unwrap();
            let n = measure::seam_differences(&naive, &bunny, 0, 16, WeightPrecision::Exact);
            let p = measure::seam_differences(&policy, &bunny, 0, 16, WeightPrecision::Exact);
            let q = |v: &[f64], pc: f64| 255.0 * measure::percentile(v, pc);
            writeln!(
                md,
                "| {label} | {r} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} % |",
                q(&n, 50.0),
                q(&n, 99.0),
                q(&n, 100.0),
                q(&p, 50.0),
                q(&p, 99.0),
                q(&p, 100.0),
                100.0 * policy.layout().paired_faces() as f64 / bunny.face_count() as f64
            )
            .unwrap();
        }
    }
    print!("{md}");
    if let Some(path) = out_path {
        std::fs::write(&path, &md).unwrap();
        eprintln!("wrote {path}");
    }
}
