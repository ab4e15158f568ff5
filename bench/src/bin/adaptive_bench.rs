//! Adaptive resolution against error: `cargo run --release -p meshcolors-bench --bin adaptive_bench`.
//! Prints Markdown, writes `docs/bench/adaptive.md`, `adaptive.csv` and `adaptive.png`.
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a benchmark prints its report")]

fn main() {
    let report = meshcolors_bench::adaptive::run_bunny("cargo run --release -p meshcolors-bench --bin adaptive_bench");
    print!("{}", report.markdown);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/bench");
    if let Err(e) = report.write(&dir, "adaptive") {
        eprintln!("adaptive bench: {e}");
    }
}
