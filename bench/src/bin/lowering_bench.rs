//! Lowering filters against the f64 box average: `cargo run --release -p meshcolors-bench --bin lowering_bench`.
//! Prints Markdown, writes `docs/bench/lowering.md` and `lowering.csv`.
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a benchmark prints its report")]

fn main() {
    let report = meshcolors_bench::lowering::run_bunny("cargo run --release -p meshcolors-bench --bin lowering_bench");
    print!("{}", report.markdown);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/bench");
    if let Err(e) = report.write(&dir, "lowering") {
        eprintln!("lowering bench: {e}");
    }
}
