//! `cargo run --release -p meshcolors-bench --bin layer_bench [-- DRAGON.ply]`: stamp time
//! with 0, 1, 8 and 32 layers, a sparse layer's memory against a full one, and the stack
//! against `ArmorPaint`'s model, on the bunny and (given its PLY, `scripts/fetch-dragon.sh`)
//! the Stanford dragon. Writes `docs/bench/layers.md` and `.csv` (`MESHCOLOR_BENCH_OUT`
//! overrides the folder).
#![expect(clippy::print_stdout, reason = "a report on stdout")]

use std::sync::Arc;

use meshcolors::Resolution;
use meshcolors_bench::{layers, machine_description};

fn main() {
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let r = |s: u64| Resolution::from_segments(s).expect("a resolution");
    let mut stamps = Vec::new();
    let mut sparse = Vec::new();
    for count in [0, 1, 8, 32] {
        eprintln!("bunny, {count} layers");
        stamps.push(layers::stamp_run("bunny", &bunny, r(4), r(32), 0.02, count, 2, 8, 40));
    }
    sparse.push(layers::sparse_run("bunny", &bunny, r(8), 0.01));
    if let Some(path) = std::env::args().nth(1) {
        let bytes = std::fs::read(&path).expect("read the dragon");
        let mut imported = meshcolors_io::read_ply(&bytes).expect("parse the dragon");
        imported.drop_repeated_vertex_faces();
        let dragon = Arc::new(imported.to_mesh().expect("a valid mesh"));
        for count in [0, 1, 8, 32] {
            eprintln!("dragon, {count} layers");
            stamps.push(layers::stamp_run("dragon", &dragon, r(1), r(8), 0.01, count, 1, 5, 40));
        }
        sparse.push(layers::sparse_run("dragon", &dragon, r(8), 0.01));
    }
    let command = "cargo run --release -p meshcolors-bench --bin layer_bench -- $(bash scripts/fetch-dragon.sh)";
    let report = layers::report(&stamps, &sparse, &machine_description(), command);
    println!("{}", report.markdown);
    report.write_to_bench_dir("layers");
}
