//! `cargo run --release -p meshcolors-bench --bin material_bench [-- DRAGON.ply]`: frame time
//! of the lit material view against the unlit and headlight views, and a stamp's time, bytes
//! and memory with the material planes off and kept, on the bunny and (given its PLY,
//! `scripts/fetch-dragon.sh`) the Stanford dragon, on lavapipe. Writes
//! `docs/bench/material.md` and `.csv` (`MESHCOLOR_BENCH_OUT` overrides the folder).
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a report on stdout")]

use std::sync::Arc;

use meshcolors::Resolution;
use meshcolors_bench::{machine_description, material_view};

fn main() {
    let ctx = pollster::block_on(meshcolors_render::GpuContext::headless(wgpu::Backends::VULKAN, true))
        .expect("a Vulkan adapter (lavapipe: mesa-vulkan-drivers)");
    let r = |s: u64| Resolution::from_segments(s).expect("a resolution");
    let size = [1024, 1024];
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    eprintln!("bunny frames");
    let mut frames = material_view::frame_runs(&ctx, "bunny", &bunny, r(16), size, 12);
    eprintln!("bunny stamps");
    let mut stamps = vec![
        material_view::stamp_run("bunny", &bunny, r(8), false, 4, 40),
        material_view::stamp_run("bunny", &bunny, r(8), true, 4, 40),
    ];
    if let Some(path) = std::env::args().nth(1) {
        let bytes = std::fs::read(&path).expect("read the dragon");
        let mut imported = meshcolors_io::read_ply(&bytes).expect("parse the dragon");
        imported.drop_repeated_vertex_faces();
        let dragon = Arc::new(imported.to_mesh().expect("a valid mesh"));
        eprintln!("dragon frames");
        frames.extend(material_view::frame_runs(&ctx, "dragon", &dragon, r(2), size, 8));
        eprintln!("dragon stamps");
        stamps.push(material_view::stamp_run("dragon", &dragon, r(2), false, 3, 40));
        stamps.push(material_view::stamp_run("dragon", &dragon, r(2), true, 3, 40));
    }
    let command = "cargo run --release -p meshcolors-bench --bin material_bench -- $(bash scripts/fetch-dragon.sh)";
    let report = material_view::report(&frames, &stamps, &machine_description(), &ctx.describe(), command);
    println!("{}", report.markdown);
    report.write_to_bench_dir("material");
}
