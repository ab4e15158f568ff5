//! The README's measured figures, generated from the committed benchmark files.
//!
//! Every figure block of `README.md` sits between `<!-- generated:NAME -->` and
//! `<!-- /generated:NAME -->` and is written here from a file in `docs/bench/` (a benchmark's
//! CSV or Markdown, itself written by the benchmark's committed script). `readme_figures`
//! rewrites the blocks; the test suite fails when a block differs from what its file gives,
//! so no figure in them lives only in a hand edit.

use std::fmt::Write as _;
use std::path::Path;

/// A generated block: its name in the markers and how it is made from `docs/bench/`.
struct Block {
    name: &'static str,
    make: fn(&Path) -> Result<String, String>,
}

const BLOCKS: [Block; 29] = [
    Block { name: "render", make: render_summary },
    Block { name: "render-neighbours", make: render_neighbours },
    Block { name: "core", make: |d| markdown_table(d, "core.md", 0, |_| true) },
    Block { name: "wasm", make: |d| markdown_table(d, "wasm.md", 0, |_| true) },
    Block { name: "adaptive", make: adaptive_summary },
    Block { name: "atlas-pairing", make: |d| markdown_table(d, "atlas.md", 0, |_| true) },
    Block { name: "memory", make: |d| markdown_table(d, "memory.md", 0, |_| true) },
    Block { name: "layers", make: |d| markdown_table(d, "layers.md", 0, |_| true) },
    Block { name: "layers-sparse", make: |d| markdown_table(d, "layers.md", 1, |_| true) },
    Block { name: "material-frames", make: |d| markdown_table(d, "material.md", 0, |_| true) },
    Block { name: "material-stamps", make: |d| markdown_table(d, "material.md", 1, |_| true) },
    Block { name: "material-export", make: |d| markdown_table(d, "material-export.md", 0, |_| true) },
    Block { name: "atlas-padding", make: |d| markdown_table(d, "atlas.md", 1, |_| true) },
    Block { name: "paint", make: |d| markdown_table(d, "paint.md", 0, |_| true) },
    Block { name: "atlas-build", make: |d| markdown_table(d, "atlas.md", 2, |_| true) },
    Block { name: "gpu-accuracy", make: gpu_accuracy_summary },
    Block { name: "browser-large", make: |d| markdown_table(d, "browser-large.md", 0, |_| true) },
    Block { name: "browser-dragon", make: |d| markdown_table(d, "browser-dragon.md", 0, |_| true) },
    Block { name: "wasm-size", make: |d| markdown_table(d, "wasm-size.md", 0, |_| true) },
    Block { name: "export-seams", make: |d| markdown_table(d, "export-seams.md", 0, |_| true) },
    Block { name: "export-three", make: |d| markdown_table(d, "export-three.md", 0, |_| true) },
    Block { name: "export-three-truth", make: |d| markdown_table(d, "export-three.md", 3, |_| true) },
    Block { name: "export-three-pbr", make: |d| markdown_table(d, "export-three.md", 4, |_| true) },
    Block { name: "project", make: |d| markdown_table(d, "project.md", 0, |_| true) },
    Block { name: "criterion", make: |d| markdown_table(d, "criterion.md", 0, |_| true) },
    Block { name: "stress", make: stress_lines },
    Block { name: "fuzz", make: |d| markdown_table(d, "fuzz.md", 0, |_| true) },
    Block { name: "cargo-fuzz", make: |d| markdown_table(d, "cargo-fuzz.md", 0, |_| true) },
    Block { name: "mutants", make: mutants_summary },
];

fn read(dir: &Path, file: &str) -> Result<String, String> {
    std::fs::read_to_string(dir.join(file)).map_err(|e| format!("reading docs/bench/{file}: {e}"))
}

/// Table number `nth` (0: the first) of a Markdown file, header and separator kept, the body
/// rows `keep` accepts.
fn markdown_table(dir: &Path, file: &str, nth: usize, keep: fn(&str) -> bool) -> Result<String, String> {
    let text = read(dir, file)?;
    let mut tables: Vec<Vec<&str>> = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        if line.starts_with('|') {
            if !inside {
                tables.push(Vec::new());
                inside = true;
            }
            if let Some(t) = tables.last_mut() {
                t.push(line);
            }
        } else {
            inside = false;
        }
    }
    // A run of lines that merely starts with '|' (a caption opening with "|difference|") is
    // not a table: a table's second line is its |---| rule.
    tables.retain(|t| t.get(1).is_some_and(|l| l.starts_with("|-")));
    let table = tables.get(nth).ok_or_else(|| format!("docs/bench/{file} has no table {nth}"))?;
    let mut s = format!("From [`docs/bench/{file}`](docs/bench/{file}):\n\n");
    for (i, line) in table.iter().enumerate() {
        if i < 2 || keep(line) {
            s.push_str(line);
            s.push('\n');
        }
    }
    Ok(s)
}

/// The rows of `render.csv`, as maps from column name to value.
fn render_rows(dir: &Path) -> Result<Vec<std::collections::HashMap<String, String>>, String> {
    let text = read(dir, "render.csv")?;
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap_or_default().split(',').map(str::to_owned).collect();
    Ok(lines
        .filter(|l| !l.is_empty())
        .map(|l| head.iter().cloned().zip(l.split(',').map(str::to_owned)).collect())
        .collect())
}

fn number(row: &std::collections::HashMap<String, String>, key: &str) -> f64 {
    row.get(key).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
}

/// The rendering summary: per uniform mesh and view, the trilinear and anisotropic atlas, the
/// software filter and the plain texture (RGBA16F), with a sentence of the trilinear atlas's
/// frame-time ratios.
fn render_summary(dir: &Path) -> Result<String, String> {
    let rows = render_rows(dir)?;
    let field = |r: &std::collections::HashMap<String, String>, k: &str| r.get(k).cloned().unwrap_or_default();
    let shown = [
        "atlas trilinear rgba16float",
        "atlas anisotropic rgba16float",
        "software mesh colors (in shader)",
        "plain UV texture trilinear rgba16float (baseline)",
    ];
    let mut s = String::from("From [`docs/bench/render.csv`](docs/bench/render.csv) ");
    let mut ratios = Vec::new();
    for r in &rows {
        if field(r, "mode").starts_with("atlas trilinear") && !field(r, "mesh").contains("mixed") {
            let format = field(r, "mode").rsplit(' ').next().unwrap_or_default().to_owned();
            ratios.push(format!(
                "{} {} {}: {:.2}×",
                field(r, "mesh").trim_start_matches("Stanford "),
                field(r, "view"),
                format,
                number(r, "to_plain")
            ));
        }
    }
    let _ = write!(
        s,
        "(RGBA16F rows; every mode and format is in [`docs/bench/render.md`](docs/bench/render.md)). The \
         trilinear atlas's frame time over the plain UV texture's of the same format, per mesh, view and \
         format: {}.\n\n\
         | mesh | view | pixels per texel | mode | frame | × plain texture | mean | RMS | p99 | p99 /255 | max /255 |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
        ratios.join(", ")
    );
    for r in rows.iter().filter(|r| !field(r, "mesh").contains("mixed") && shown.contains(&field(r, "mode").as_str())) {
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {} | {:.1} ms | {:.2} | {:.2e} | {:.2e} | {:.2e} | {:.0} | {:.0} |",
            field(r, "mesh").trim_start_matches("Stanford "),
            field(r, "view"),
            number(r, "pixels_per_texel"),
            crate::plot::short_mode(&field(r, "mode")),
            number(r, "frame_s") * 1e3,
            number(r, "to_plain"),
            number(r, "mean"),
            number(r, "rms"),
            number(r, "p99"),
            number(r, "p99_srgb8"),
            number(r, "max_srgb8"),
        );
    }
    Ok(s)
}

/// The mixed-resolution bunny's errors by neighbourhood, trilinear RGBA16F and the software
/// filter, from `render.md`'s last table.
fn render_neighbours(dir: &Path) -> Result<String, String> {
    let text = read(dir, "render.md")?;
    let start = text.find("## Coarse faces beside fine ones").ok_or("render.md has no neighbourhood table")?;
    let section = &text[start..];
    let mut s = String::from("From [`docs/bench/render.md`](docs/bench/render.md) (mixed R = 2 / 16 bunny):\n\n");
    for line in section.lines().filter(|l| l.starts_with('|')) {
        let keep = line.starts_with("| view")
            || line.starts_with("|---")
            || line.contains("atlas trilinear rgba16float")
            || line.contains("software");
        if keep {
            s.push_str(line);
            s.push('\n');
        }
    }
    Ok(s)
}

/// The GPU accuracy report's largest error per filter and texel format, over its cases and
/// views (the default sampler mode's table).
fn gpu_accuracy_summary(dir: &Path) -> Result<String, String> {
    let text = read(dir, "gpu-accuracy.md")?;
    let mut worst: Vec<(String, String, f64, String)> = Vec::new();
    for line in text.lines().take_while(|l| !l.starts_with("## Sampler mode: no_aos")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | case | view | filter | format | weights | pixels | max error | mean error |
        let [_, _, _, filter, format, weights, _, max, _, _] = cells.as_slice() else { continue };
        let Ok(max) = max.parse::<f64>() else { continue };
        match worst.iter_mut().find(|w| w.0 == *filter && w.1 == *format) {
            Some(w) if w.2 < max => w.2 = max,
            Some(_) => {}
            None => worst.push(((*filter).to_owned(), (*format).to_owned(), max, (*weights).to_owned())),
        }
    }
    if worst.is_empty() {
        return Err("docs/bench/gpu-accuracy.md has no rows".into());
    }
    let mut s = String::from(
        "From [`docs/bench/gpu-accuracy.md`](docs/bench/gpu-accuracy.md), the largest error over its cases and views:\n\n\
         | filter | format | weights | max error |\n|---|---|---|---|\n",
    );
    for (filter, format, max, weights) in worst {
        let _ = writeln!(s, "| {filter} | {format} | {weights} | {max:.2e} |");
    }
    Ok(s)
}

/// The stress tests' printed lines.
fn stress_lines(dir: &Path) -> Result<String, String> {
    let text = read(dir, "stress.md")?;
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("- ")).collect();
    if lines.is_empty() {
        return Err("docs/bench/stress.md has no results".into());
    }
    Ok(format!("From [`docs/bench/stress.md`](docs/bench/stress.md):\n\n{}\n", lines.join("\n")))
}

/// The adaptive benchmark's comparison at equal error and its table.
fn adaptive_summary(dir: &Path) -> Result<String, String> {
    let text = read(dir, "adaptive.md")?;
    let sentence = text
        .lines()
        .find(|l| l.starts_with("At equal max error"))
        .ok_or("docs/bench/adaptive.md has no comparison at equal error")?;
    Ok(format!("{sentence}\n\n{}", markdown_table(dir, "adaptive.md", 0, |_| true)?))
}

/// The WGSL mutations' count and the core's cargo-mutants sample, per file.
fn mutants_summary(dir: &Path) -> Result<String, String> {
    let wgsl = read(dir, "mutants-wgsl.md")?;
    let counts =
        wgsl.lines().rev().find(|l| l.ends_with(" missed.")).ok_or("docs/bench/mutants-wgsl.md has no count")?;
    let core = read(dir, "mutants-core.md")?;
    let sample = core
        .lines()
        .find(|l| l.contains(" mutants in these files;"))
        .ok_or("docs/bench/mutants-core.md has no sample size")?;
    Ok(format!(
        "Hand-written WGSL mutations ([`docs/bench/mutants-wgsl.md`](docs/bench/mutants-wgsl.md)): {counts}\n\n\
         cargo-mutants over the core: {sample}\n\n{}",
        markdown_table(dir, "mutants-core.md", 0, |_| true)?
    ))
}

/// `readme` with every generated block rewritten from `docs` (the `docs/bench` folder).
pub fn regenerate(readme: &str, docs: &Path) -> Result<String, String> {
    let mut out = readme.to_owned();
    for block in &BLOCKS {
        let open = format!("<!-- generated:{} -->\n", block.name);
        let close = format!("<!-- /generated:{} -->", block.name);
        let (Some(a), Some(b)) = (out.find(&open), out.find(&close)) else {
            return Err(format!("README.md lacks the markers of block {}", block.name));
        };
        if b < a {
            return Err(format!("README.md: block {}'s markers are out of order", block.name));
        }
        let body = (block.make)(docs)?;
        out.replace_range(a + open.len()..b, &body);
    }
    Ok(out)
}
