//! Criterion micro-benchmarks of the core on the bundled Stanford bunny (3 674 faces):
//! `bash scripts/bench-criterion.sh` (runs `cargo bench -p meshcolors-bench --bench
//! core_criterion`, then tabulates `docs/bench/criterion.md`; criterion's reports and history
//! stay in `target/criterion/`). The whole-scene figures with machine and ratios are `core_bench`'s
//! (`docs/bench/core.md`); these track the same operations with criterion's statistics.
#![expect(clippy::unwrap_used, clippy::missing_docs_in_private_items, reason = "a benchmark harness")]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::paint::{Brush, Canvas};
use meshcolors::{Barycentric, DVec3, Filter, Mesh, MeshColors, MipChain, Rgba16};

fn bunny() -> Arc<Mesh> {
    Arc::new(meshcolors::assets::stanford_bunny())
}

fn painted(mesh: &Arc<Mesh>, r: u64) -> MeshColors<Rgba16> {
    meshcolors_bench_wasm::painted_on(mesh.clone(), r)
}

fn building(c: &mut Criterion) {
    let mesh = bunny();
    let colors = painted(&mesh, 16);
    let chain = MipChain::new(colors.clone()).unwrap();
    let mut g = c.benchmark_group("bunny R=16");
    g.sample_size(20);
    g.measurement_time(std::time::Duration::from_secs(10));
    g.throughput(Throughput::Elements(colors.sample_count()));
    g.bench_function("mip chain (per sample)", |b| {
        b.iter_batched(|| colors.clone(), |c| black_box(MipChain::new(c).unwrap()), BatchSize::LargeInput);
    });
    let texels =
        Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba16Float).unwrap().layout().texel_count();
    g.throughput(Throughput::Elements(texels));
    for format in TexelFormat::ALL {
        g.bench_function(format!("atlas build {} (per texel)", format.name()), |b| {
            b.iter(|| black_box(Atlas::build(&chain, LayoutOptions::default(), format).unwrap()));
        });
    }
    g.finish();
}

fn evaluating(c: &mut Criterion) {
    let mesh = bunny();
    let chain = MipChain::new(painted(&mesh, 16)).unwrap();
    let points: Vec<(usize, Barycentric)> = (0..1000usize)
        .map(|k| {
            let (a, b) = ((k * 37 % 100) as f64 / 200.0, (k * 61 % 100) as f64 / 200.0);
            (k * 7 % mesh.face_count(), Barycentric::new(1.0 - a - b, a, b).unwrap())
        })
        .collect();
    let mut g = c.benchmark_group("bunny R=16 f64 reference");
    g.throughput(Throughput::Elements(points.len() as u64));
    for (name, filter) in [("nearest", Filter::Nearest), ("linear", Filter::Linear)] {
        g.bench_function(format!("eval {name} (per point)"), |b| {
            b.iter(|| points.iter().map(|&(f, w)| chain.base().eval(f, w, filter).unwrap().0[0]).sum::<f64>());
        });
    }
    g.bench_function("eval trilinear at level 1.5 (per point)", |b| {
        b.iter(|| {
            points.iter().map(|&(f, w)| chain.eval_trilinear(1.5, f, w, Filter::Linear).unwrap().0[0]).sum::<f64>()
        });
    });
    g.finish();
}

fn painting(c: &mut Criterion) {
    let mesh = bunny();
    let rays = meshcolors_bench_wasm::grid_rays(&mesh);
    let mut canvas = Canvas::new(painted(&mesh, 4)).unwrap();
    let mut g = c.benchmark_group("bunny R=4 painting");
    g.throughput(Throughput::Elements(rays.len() as u64));
    g.bench_function("pick (per ray)", |b| {
        b.iter(|| rays.iter().filter_map(|r| canvas.pick(r)).map(|h| h.t).sum::<f64>());
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function("canvas creation (BVH build)", |b| {
        b.iter_batched(|| painted(&mesh, 4), |c| black_box(Canvas::new(c).unwrap()), BatchSize::LargeInput);
    });
    // Stamps at 64 points in turn, within one stroke, with the RGBA8 atlas kept up to date.
    canvas.enable_atlas(LayoutOptions::for_painting(), TexelFormat::Rgba8Unorm).unwrap();
    let hits: Vec<(DVec3, DVec3)> = rays
        .iter()
        .step_by(7)
        .filter_map(|r| canvas.pick(r))
        .take(64)
        .map(|h| (h.position, canvas.surface_normal(h.face, h.bary)))
        .collect();
    let diag = {
        let (lo, hi) = mesh.bounding_box();
        lo.distance(hi)
    };
    let brush = Brush { radius: 0.015 * diag, hardness: 0.6, flow: 0.6, spacing: 0.25, ..Brush::default() };
    canvas.begin_stroke(brush, 0.0).unwrap();
    let mut k = 0;
    g.bench_function("stamp with atlas update (radius 1.5 % of the diagonal)", |b| {
        b.iter(|| {
            let (p, n) = hits[k % hits.len()];
            k += 1;
            black_box(canvas.stamp(p, n, 1.0).unwrap())
        });
    });
    canvas.end_stroke().unwrap();
    g.finish();
}

criterion_group!(benches, building, evaluating, painting);
criterion_main!(benches);
