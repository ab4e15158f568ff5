//! `cargo run --release -p meshcolors-bench --bin memory_bench [-- MESH.ply …]`: memory of a
//! painting document by part (samples, mip chain, CPU atlas, GPU texture, undo), fresh and
//! after a scripted painting run, against the static layout; on the bunny and on each PLY
//! given (`scripts/fetch-dragon.sh` prints the Stanford dragon's). Writes
//! `docs/bench/memory.md` and `.csv` (`MESHCOLOR_BENCH_OUT` overrides the folder).
#![expect(clippy::print_stdout, reason = "a report on stdout")]

use std::sync::Arc;

use meshcolors_bench::{machine_description, memory};

fn main() {
    let mut extra = Vec::new();
    for path in std::env::args().skip(1) {
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
        let mut imported = meshcolors_io::read_ply(&bytes).expect("a PLY mesh");
        imported.drop_repeated_vertex_faces();
        let mesh = Arc::new(imported.to_mesh().expect("a valid mesh"));
        let name = std::path::Path::new(&path).file_stem().map_or(path.clone(), |s| s.to_string_lossy().into_owned());
        eprintln!("{name}: {} faces", mesh.face_count());
        extra.push((name, mesh));
    }
    let strokes = |var: &str, default: usize| std::env::var(var).ok().and_then(|s| s.parse().ok()).unwrap_or(default);
    let rows =
        memory::run(&extra, strokes("MESHCOLOR_MEMORY_BUNNY_STROKES", 120), strokes("MESHCOLOR_MEMORY_STROKES", 40));
    let command = "cargo run --release -p meshcolors-bench --bin memory_bench -- $(bash scripts/fetch-dragon.sh)";
    let report = memory::report(&rows, &machine_description(), command);
    println!("{}", report.markdown);
    report.write_to_bench_dir("memory");
}
