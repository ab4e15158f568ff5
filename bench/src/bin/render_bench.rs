//! The rendering benchmark: `cargo run --release -p meshcolors-bench --bin render_bench -- [DRAGON.ply]`
//! (also `meshcolor-studio bench render`). Prints Markdown, writes `docs/bench/render.md`,
//! `render.csv` and `render.png` (`--plot-only` redraws the plot from the CSV).
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a benchmark prints its report")]

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/bench");
    if std::env::args().nth(1).as_deref() == Some("--plot-only") {
        let csv = std::fs::read_to_string(dir.join("render.csv")).expect("docs/bench/render.csv");
        let png = meshcolors_bench::render::plot_csv(&csv).expect("plot");
        std::fs::write(dir.join("render.png"), png).expect("write the plot");
        return;
    }
    let dragon = std::env::args().nth(1).map(std::path::PathBuf::from);
    let command = format!(
        "cargo run --release -p meshcolors-bench --bin render_bench{}",
        dragon.as_ref().map_or(String::new(), |_| " -- $(bash scripts/fetch-dragon.sh)".into())
    );
    match meshcolors_bench::render::run(dragon.as_deref(), &command, &mut |s| eprintln!("render bench: {s}")) {
        Ok((md, csv)) => {
            print!("{md}");
            if std::fs::create_dir_all(&dir).is_ok() {
                let _ = std::fs::write(dir.join("render.md"), &md);
                match meshcolors_bench::render::plot_csv(&csv) {
                    Ok(png) => drop(std::fs::write(dir.join("render.png"), png)),
                    Err(e) => eprintln!("render bench: no plot: {e}"),
                }
                let _ = std::fs::write(dir.join("render.csv"), csv);
            }
        }
        Err(e) => {
            eprintln!("render bench failed: {e}");
            std::process::exit(1);
        }
    }
}
