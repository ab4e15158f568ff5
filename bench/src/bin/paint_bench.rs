//! `cargo run --release -p meshcolors-bench --bin paint_bench [-- DRAGON.ply]`: stamp latency
//! on the bunny and, given its PLY (`scripts/fetch-dragon.sh`), the Stanford dragon.
#![expect(clippy::print_stdout, reason = "a report on stdout")]

use std::sync::Arc;

use meshcolors::Resolution;
use meshcolors::atlas::{TexelFormat, TexelStore};
use meshcolors_bench::{machine_description, paint};

fn main() {
    let dragon = std::env::args().nth(1);
    println!("# Stamp latency\n\nMachine: {}; single-threaded; release build.\n", machine_description());
    println!(
        "Each stamp: brush radius 2 % (bunny) / 1 % (dragon) of the bounding-box diagonal, hardness 0.6, flow 0.6; the stamp's samples, the mip chain and the atlas are updated (`Canvas::stamp`). Adaptive refinement on (bunny from R = 4 up to 32, dragon from R = 1 up to 8): a stamp that refines moves its faces into free blocks of their new class, and the layout grows by rows of blocks when a class has none (nothing else moves). *RGBA8, kept*: the texels kept on the CPU (as in the earlier runs of this table); *RGBA16F, streamed*: as the app paints, the texels of each rewritten block produced for the GPU and none kept. Setup: canvas, mip chain, BVH and atlas.\n"
    );
    println!(
        "| mesh | faces | setup | stamps | median | p90 | refining stamps | median refining | new layouts | median new layout | atlas bytes per plain stamp (median) |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let configs = [
        ("RGBA8, kept", TexelFormat::Rgba8Unorm, TexelStore::Kept),
        ("RGBA16F, streamed", TexelFormat::Rgba16Float, TexelStore::Streamed),
    ];
    for (name, format, store) in configs {
        let t = paint::stamp_times(
            &bunny,
            Resolution::from_segments(4).unwrap(),
            Some(Resolution::from_segments(32).unwrap()),
            0.02,
            10,
            40,
            format,
            store,
        );
        println!("{}", paint::row(&format!("bunny ({name})"), bunny.face_count(), &t));
    }
    if let Some(path) = dragon {
        let bytes = std::fs::read(&path).expect("read the dragon");
        let mut imported = meshcolors_io::read_ply(&bytes).expect("parse the dragon");
        let dropped = imported.drop_repeated_vertex_faces();
        let mesh = Arc::new(imported.to_mesh().expect("a valid mesh"));
        eprintln!("dragon: {} faces ({dropped} with a repeated vertex dropped)", mesh.face_count());
        for (name, format, store) in configs {
            let t = paint::stamp_times(
                &mesh,
                Resolution::ONE,
                Some(Resolution::from_segments(8).unwrap()),
                0.01,
                5,
                40,
                format,
                store,
            );
            println!("{}", paint::row(&format!("dragon ({name})"), mesh.face_count(), &t));
        }
    }
}
