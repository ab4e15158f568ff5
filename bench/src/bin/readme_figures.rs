//! Rewrites the generated figure blocks of `README.md` from `docs/bench/`
//! (`cargo run -p meshcolors-bench --bin readme_figures`; `--check` only reports whether
//! they are up to date, exit status 1 if not). See `meshcolors_bench::readme`.
#![expect(clippy::print_stderr, reason = "a tool reports what it did")]

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let path = root.join("README.md");
    let readme = std::fs::read_to_string(&path).expect("README.md");
    let fresh = match meshcolors_bench::readme::regenerate(&readme, &root.join("docs/bench")) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("readme_figures: {e}");
            std::process::exit(1);
        }
    };
    if std::env::args().nth(1).as_deref() == Some("--check") {
        if fresh != readme {
            eprintln!("readme_figures: README.md's generated blocks differ from docs/bench (run the tool)");
            std::process::exit(1);
        }
        return;
    }
    if fresh != readme {
        std::fs::write(&path, fresh).expect("writing README.md");
        eprintln!("readme_figures: README.md rewritten");
    }
}
