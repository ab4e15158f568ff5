//! The rendering benchmark: `cargo run --release -p meshcolors-bench --bin render_bench -- [DRAGON.ply]`.
//! Prints Markdown, writes `docs/bench/render.md`,
//! `render.csv` and `render.png` (`--plot-only` redraws the plot from the CSV). The environment
//! variable `MESHCOLOR_RENDER_BENCH_ONLY=sub1,sub2` times only the modes whose names contain one,
//! and `MESHCOLOR_RENDER_BENCH_FRAMES=N` times N frames per mode.
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a benchmark prints its report")]

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/bench");
    if std::env::args().nth(1).as_deref() == Some("--plot-only") {
        let csv = std::fs::read_to_string(dir.join("render.csv")).expect("docs/bench/render.csv");
        let md = std::fs::read_to_string(dir.join("render.md")).unwrap_or_default();
        let adapter = meshcolors_bench::render::adapter_of_markdown(&md).unwrap_or("unknown adapter");
        let png = meshcolors_bench::render::plot_csv(&csv, adapter).expect("plot");
        std::fs::write(dir.join("render.png"), png).expect("write the plot");
        return;
    }
    let dragon = std::env::args().nth(1).map(std::path::PathBuf::from);
    let command = format!(
        "cargo run --release -p meshcolors-bench --bin render_bench{}",
        dragon.as_ref().map_or(String::new(), |_| " -- $(bash scripts/fetch-dragon.sh)".into())
    );
    match meshcolors_bench::render::run(dragon.as_deref(), &command, &mut |s| eprintln!("render bench: {s}")) {
        Ok(report) => {
            print!("{}", report.markdown);
            if std::env::var_os("MESHCOLOR_RENDER_BENCH_ONLY").is_some() {
                eprintln!("render bench: a partial run (MESHCOLOR_RENDER_BENCH_ONLY): docs/bench left as they are");
            } else if let Err(e) = report.write(&dir, "render") {
                eprintln!("render bench: {e}");
            }
        }
        Err(e) => {
            eprintln!("render bench failed: {e}");
            std::process::exit(1);
        }
    }
}
