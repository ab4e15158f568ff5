//! Adaptive resolution against error: `cargo run --release -p meshcolors-bench --bin adaptive_bench`.
//! Prints Markdown, writes `docs/bench/adaptive.md`, `adaptive.csv` and `adaptive.png`.
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a benchmark prints its report")]

fn main() {
    let mesh = std::sync::Arc::new(meshcolors::assets::stanford_bunny());
    let t = std::time::Instant::now();
    let rows = meshcolors_bench::adaptive::run(&mesh, &[0.002, 0.005, 0.01, 0.02, 0.05, 0.1]);
    let header = format!(
        "# Adaptive resolution against error\n\nMachine: {}; {:.1} s. Command: `cargo run --release -p meshcolors-bench --bin adaptive_bench`.\n\n\
         The Stanford bunny (3 674 faces) on a smooth base at R = 2, painted with 12 random strokes \
         (radius 0.6–2.6 % of the diagonal, hardness 0.8) with adaptive refinement up to R = 32. \
         Uniform: the same painting raised to R = 32 everywhere (exact). Optimise: `Canvas::optimise(bound)` \
         (lowering by the lifting scheme, kept where the face's error stays within the bound). Error: \
         against the painted document, 64 random points per face, linear filter, RGB.",
        meshcolors_bench::machine_description(),
        t.elapsed().as_secs_f64()
    );
    let report = meshcolors_bench::adaptive::report(&rows, &header);
    print!("{}", report.markdown);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/bench");
    if let Err(e) = report.write(&dir, "adaptive") {
        eprintln!("adaptive bench: {e}");
    }
}
