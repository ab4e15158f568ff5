//! `cargo run --release -p meshcolors-bench --bin paint_bench [-- DRAGON.ply]`: stamp latency
//! on the bunny and, given its PLY (`scripts/fetch-dragon.sh`), the Stanford dragon.
#![expect(clippy::print_stdout, reason = "a report on stdout")]

use std::sync::Arc;

use meshcolors::Resolution;
use meshcolors_bench::{machine_description, paint};

fn main() {
    let dragon = std::env::args().nth(1);
    println!("# Stamp latency\n\nMachine: {}; single-threaded; release build.\n", machine_description());
    println!(
        "Each stamp: brush radius 2 % (bunny) / 1 % (dragon) of the bounding-box diagonal, hardness 0.6, flow 0.6; the stamp's samples, the mip chain and an RGBA8 atlas are updated (`Canvas::stamp`). Adaptive refinement on (bunny from R = 4 up to 32, dragon from R = 1 up to 8): a stamp that refines moves its faces into blocks the atlas reserved (`LayoutOptions::for_painting`); when a class runs out, the atlas is laid out again with twice the reserve. Setup: canvas, mip chain, BVH and atlas.\n"
    );
    println!(
        "| mesh | faces | setup | stamps | median | p90 | refining stamps | median refining | new layouts | median new layout | atlas bytes per plain stamp (median) |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let t = paint::stamp_times(
        &bunny,
        Resolution::from_segments(4).unwrap(),
        Some(Resolution::from_segments(32).unwrap()),
        0.02,
        10,
        40,
    );
    println!("{}", paint::row("bunny", bunny.face_count(), &t));
    if let Some(path) = dragon {
        let bytes = std::fs::read(&path).expect("read the dragon");
        let mut imported = meshcolors_io::read_ply(&bytes).expect("parse the dragon");
        let dropped = imported.drop_repeated_vertex_faces();
        let mesh = Arc::new(imported.to_mesh().expect("a valid mesh"));
        eprintln!("dragon: {} faces ({dropped} with a repeated vertex dropped)", mesh.face_count());
        let t = paint::stamp_times(&mesh, Resolution::ONE, Some(Resolution::from_segments(8).unwrap()), 0.01, 5, 40);
        println!("{}", paint::row("dragon", mesh.face_count(), &t));
    }
}
