//! Export seams before and after the viewer layout:
//! `cargo run --release -p meshcolors-bench --bin export_seams -- [DRAGON.ply]`.
//! Prints Markdown, writes `docs/bench/export-seams.md` and `export-seams.csv`.
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "a benchmark prints its report")]

fn main() {
    let dragon = std::env::args().nth(1).map(std::path::PathBuf::from);
    let command = if dragon.is_some() {
        "cargo run --release -p meshcolors-bench --bin export_seams -- $(bash scripts/fetch-dragon.sh res2)"
    } else {
        "cargo run --release -p meshcolors-bench --bin export_seams"
    };
    match meshcolors_bench::export_seams::run(dragon.as_deref(), command) {
        Ok(report) => {
            print!("{}", report.markdown);
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/bench");
            if let Err(e) = report.write(&dir, "export-seams") {
                eprintln!("export seams: {e}");
                std::process::exit(1);
            }
        }
        Err(e) => {
            eprintln!("export seams: {e}");
            std::process::exit(1);
        }
    }
}
