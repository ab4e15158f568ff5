//! The core benchmark: `cargo run --release -p meshcolors-bench --bin core_bench -- [DRAGON.ply]`.
//! Prints Markdown, writes `docs/bench/core.md` and `core.csv`.
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a benchmark prints its report")]

fn main() {
    let dragon = std::env::args().nth(1).map(std::path::PathBuf::from);
    let rows = match meshcolors_bench::core_bench::run(dragon.as_deref(), &mut |s| eprintln!("core bench: {s}")) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("core bench failed: {e}");
            std::process::exit(1);
        }
    };
    let command = format!(
        "cargo run --release -p meshcolors-bench --bin core_bench{}",
        dragon.as_ref().map_or(String::new(), |_| " -- $(bash scripts/fetch-dragon.sh)".into())
    );
    let report = meshcolors_bench::Report {
        markdown: meshcolors_bench::core_bench::markdown(&rows, &command),
        csv: meshcolors_bench::core_bench::csv(&rows),
        plot: None,
    };
    print!("{}", report.markdown);
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/bench");
    if let Err(e) = report.write(&dir, "core") {
        eprintln!("core bench: {e}");
    }
}
