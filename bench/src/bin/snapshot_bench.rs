//! `cargo run --release -p meshcolors-bench --bin snapshot_bench [-- MESH.ply …]`: what a
//! save and a recovery snapshot cost on the bunny and on each PLY given (`scripts/fetch-dragon.sh`
//! prints the Stanford dragon's), fresh and after a scripted painting session. Writes
//! `docs/bench/snapshot.md` and `.csv` (`MESHCOLOR_BENCH_OUT` overrides the folder).
#![expect(clippy::print_stdout, reason = "a report on stdout")]

use std::sync::Arc;

use meshcolors::paint::script::ScriptOptions;
use meshcolors::{LinearRgba, MeshColors, Resolution, Rgba16};
use meshcolors_bench::{machine_description, memory, snapshot};

fn main() {
    let mut documents: Vec<(String, MeshColors<Rgba16>, usize)> = Vec::new();
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let mut colors = MeshColors::<Rgba16>::new(
        bunny,
        Resolution::from_segments(4).expect("R = 4"),
        LinearRgba::new(0.8, 0.8, 0.8, 1.0),
    )
    .expect("colors");
    colors
        .fill_with(|p| LinearRgba::new(0.5 + 0.4 * (30.0 * p.x).sin(), 0.5 + 0.4 * (30.0 * p.y).sin(), 0.6, 1.0))
        .expect("a finite field");
    documents.push(("bunny (R = 4)".into(), colors, 60));
    for path in std::env::args().skip(1) {
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
        let mut imported = meshcolors_io::read_ply(&bytes).expect("a PLY mesh");
        imported.drop_repeated_vertex_faces();
        let mesh = Arc::new(imported.to_mesh().expect("a valid mesh"));
        let name = std::path::Path::new(&path).file_stem().map_or(path.clone(), |s| s.to_string_lossy().into_owned());
        let colors =
            MeshColors::<Rgba16>::new(mesh, Resolution::ONE, LinearRgba::new(0.8, 0.8, 0.8, 1.0)).expect("colors");
        documents.push((name, colors, 20));
    }
    let one_stroke = ScriptOptions {
        strokes: 1,
        seed: 99,
        undo_every: 0,
        optimise_every: 0,
        refine_every: 0,
        ..ScriptOptions::default()
    };
    let mut rows = Vec::new();
    for (name, colors, strokes) in documents {
        let mut canvas = memory::app_canvas(colors);
        rows.push(snapshot::measure(&format!("{name}, fresh"), &mut canvas, &one_stroke));
        memory::paint_session(
            &mut canvas,
            &ScriptOptions { strokes, seed: 5, radius: [0.002, 0.03], ..ScriptOptions::default() },
        );
        rows.push(snapshot::measure(&format!("{name}, painted ({strokes} strokes)"), &mut canvas, &one_stroke));
    }
    let command = "cargo run --release -p meshcolors-bench --bin snapshot_bench -- $(bash scripts/fetch-dragon.sh)";
    let report = snapshot::report(&rows, &machine_description(), command);
    println!("{}", report.markdown);
    report.write_to_bench_dir("snapshot");
}
