//! Replays one saved fuzz input without catching its panic (for a backtrace):
//! `cargo run -p meshcolors-io --example replay -- io/tests/fuzz-regressions/FILE.bin`.
fn main() {
    let path = std::env::args().nth(1).expect("a saved fuzz input");
    let data = std::fs::read(&path).expect("read the input");
    let name = std::path::Path::new(&path).file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let target = name.split('-').next().unwrap_or_default();
    if let Err(e) = meshcolors_io::fuzz::run_target(target, &data) {
        eprintln!("{e}");
        std::process::exit(2);
    }
}
