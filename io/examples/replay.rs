//! Replays one saved fuzz input without catching its panic (for a backtrace):
//! `cargo run -p meshcolors-io --example replay -- io/tests/fuzz-regressions/FILE.bin`.
fn main() {
    let path = std::env::args().nth(1).expect("a saved fuzz input");
    let data = std::fs::read(&path).expect("read the input");
    let name = std::path::Path::new(&path).file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let file = match name.split('-').next() {
        Some("ply") => "f.ply",
        Some("obj") => "f.obj",
        Some("project") => {
            let _ = meshcolors_io::read_project(&data);
            return;
        }
        _ => "f.glb",
    };
    let options = meshcolors_io::ImportOptions { sample_limit: 1 << 20, ..meshcolors_io::ImportOptions::default() };
    let _ = meshcolors_io::import_mesh(file, &data, &|_| None, &options);
}
