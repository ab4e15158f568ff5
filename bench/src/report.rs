//! A benchmark's outputs: a Markdown table, the same rows as CSV, and optionally a plot.

use std::path::{Path, PathBuf};

/// What one benchmark run produced.
#[derive(Debug, Clone)]
pub struct Report {
    /// The Markdown report (machine, adapter, command, table).
    pub markdown: String,
    /// The rows as CSV.
    pub csv: String,
    /// The plot as PNG, or why there is none.
    pub plot: Option<Result<Vec<u8>, String>>,
}

impl Report {
    /// Writes `NAME.md`, `NAME.csv` and, when there is one, `NAME.png` into `dir` (created if
    /// missing), each atomically; returns the paths written. A plot that failed is reported
    /// in the error after the tables are written.
    pub fn write(&self, dir: &Path, name: &str) -> Result<Vec<PathBuf>, String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
        let mut written = Vec::new();
        let mut files: Vec<(String, &[u8])> =
            vec![(format!("{name}.md"), self.markdown.as_bytes()), (format!("{name}.csv"), self.csv.as_bytes())];
        if let Some(Ok(png)) = &self.plot {
            files.push((format!("{name}.png"), png));
        }
        for (file, bytes) in files {
            let path = dir.join(file);
            meshcolors_io::save_atomic(&path, bytes, &mut |_| {})
                .map_err(|e| format!("writing {}: {e}", path.display()))?;
            written.push(path);
        }
        match &self.plot {
            Some(Err(e)) => Err(format!("no plot: {e}")),
            _ => Ok(written),
        }
    }

    /// Writes the report as [`Report::write`] does into the committed figures' folder,
    /// `docs/bench` (or `$MESHCOLOR_BENCH_OUT`), and says on stderr what it wrote or why not.
    pub fn write_to_bench_dir(&self, name: &str) {
        let dir = std::env::var_os("MESHCOLOR_BENCH_OUT").map_or_else(|| PathBuf::from("docs/bench"), Into::into);
        match self.write(&dir, name) {
            Ok(paths) => {
                eprintln!("wrote {}", paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
            }
            Err(e) => eprintln!("{e}"),
        }
    }
}
