//! The README's generated figure blocks are what the committed benchmark files give
//! (`cargo run -p meshcolors-bench --bin readme_figures` rewrites them).

#[test]
fn the_readme_figures_are_those_of_the_committed_benchmark_files() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let fresh = meshcolors_bench::readme::regenerate(&readme, &root.join("docs/bench")).unwrap();
    if fresh != readme {
        let line = fresh.lines().zip(readme.lines()).position(|(a, b)| a != b).unwrap_or(0);
        panic!(
            "README.md line {}: a generated block differs from docs/bench; run `cargo run -p meshcolors-bench --bin readme_figures`\n  README:    {:?}\n  generated: {:?}",
            line + 1,
            readme.lines().nth(line).unwrap_or(""),
            fresh.lines().nth(line).unwrap_or("")
        );
    }
}

#[test]
fn a_hand_edit_inside_a_block_is_found() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let open = "<!-- generated:core -->\n";
    let at = readme.find(open).unwrap() + open.len();
    let mut edited = readme.clone();
    edited.insert_str(at, "| a hand-edited row |\n");
    let fresh = meshcolors_bench::readme::regenerate(&edited, &root.join("docs/bench")).unwrap();
    assert_ne!(fresh, edited);
    assert!(!fresh.contains("a hand-edited row"));
}
