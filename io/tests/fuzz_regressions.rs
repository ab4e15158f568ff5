//! Inputs that once made a reader panic (found by `bench/src/bin/fuzz_io.rs`): each must now
//! give a result or an error, never a panic. Files are named `TARGET-HASH.bin`.

#[test]
fn no_saved_fuzz_input_panics() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    let Ok(entries) = std::fs::read_dir(&dir) else { return };
    let mut failures = Vec::new();
    let mut count = 0;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some((target, _)) = name.split_once('-') else { continue };
        let data = std::fs::read(entry.path()).unwrap();
        count += 1;
        let target = target.to_string();
        assert!(meshcolors_io::fuzz::TARGETS.contains(&target.as_str()), "{name}: unknown fuzz target");
        if let Err(e) = std::panic::catch_unwind(move || meshcolors_io::fuzz::run_target(&target, &data)) {
            let msg =
                e.downcast_ref::<String>().cloned().or_else(|| e.downcast_ref::<&str>().map(|s| (*s).to_string()));
            failures.push(format!("{name}: {}", msg.unwrap_or_default()));
        }
    }
    assert!(failures.is_empty(), "{} of {count} saved inputs panic:\n{}", failures.len(), failures.join("\n"));
}
