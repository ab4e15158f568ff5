//! What a save and a recovery snapshot cost: the earlier snapshot (the whole project file
//! from a copy of the samples: a new mip chain, an RGBA32F atlas of every level, a PNG),
//! the project file written from the canvas's own mip chain (what saving does now), and the
//! recovery journal's records (a base in bounded records, then the faces a stroke changed).

use std::fmt::Write as _;
use std::time::Instant;

use meshcolors::paint::Canvas;
use meshcolors::paint::script::{ScriptOptions, painting_script, run_step};
use meshcolors_io::JournalWriter;
use meshcolors_io::{ExportOptions, ProjectRef, write_project_ref};

use crate::machine::percentile;
use crate::report::Report;

/// One document's figures.
#[derive(Debug, Clone)]
pub struct SnapshotRow {
    /// The document and its state.
    pub document: String,
    /// Faces.
    pub faces: usize,
    /// Seconds of the earlier snapshot: the project file rebuilt from a copy of the samples.
    pub full_project_s: f64,
    /// Seconds of the project file written from the canvas's chain.
    pub project_from_chain_s: f64,
    /// Bytes of the project file.
    pub project_bytes: usize,
    /// Seconds of each record of a journal's base.
    pub base_record_s: Vec<f64>,
    /// Bytes of the base.
    pub base_bytes: usize,
    /// Seconds of each record written after one more stroke.
    pub delta_record_s: Vec<f64>,
    /// Bytes written after that stroke.
    pub delta_bytes: usize,
}

fn project(canvas: &Canvas, with_chain: bool) -> ProjectRef<'_> {
    ProjectRef {
        colors: canvas.colors(),
        chain: with_chain.then(|| canvas.chain()),
        name: "document",
        base_color: canvas.settings.base_color,
        adaptive_cap: canvas.settings.adaptive_cap,
        layers: None,
    }
}

/// The figures of `canvas` as it is, then after one more stroke of `script`.
pub fn measure(document: &str, canvas: &mut Canvas, stroke: &ScriptOptions) -> SnapshotRow {
    let t = Instant::now();
    let full = write_project_ref(project(canvas, false), &ExportOptions::default()).expect("a project");
    let full_project_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let from_chain = write_project_ref(project(canvas, true), &ExportOptions::default()).expect("a project");
    let project_from_chain_s = t.elapsed().as_secs_f64();
    assert!(full == from_chain, "the project from the canvas's chain equals a fresh one");
    let mut writer = JournalWriter::new();
    let (mut base_record_s, mut base_bytes) = (Vec::new(), 0);
    loop {
        let t = Instant::now();
        let Some(r) = writer.next_record(project(canvas, false)).expect("a record") else { break };
        base_record_s.push(t.elapsed().as_secs_f64());
        base_bytes += r.bytes.len();
    }
    for step in painting_script(canvas, stroke) {
        for edit in run_step(canvas, &step).expect("a step") {
            writer.mark_dirty(&edit.faces);
        }
    }
    let (mut delta_record_s, mut delta_bytes) = (Vec::new(), 0);
    loop {
        let t = Instant::now();
        let Some(r) = writer.next_record(project(canvas, false)).expect("a record") else { break };
        delta_record_s.push(t.elapsed().as_secs_f64());
        delta_bytes += r.bytes.len();
    }
    SnapshotRow {
        document: document.into(),
        faces: canvas.mesh().face_count(),
        full_project_s,
        project_from_chain_s,
        project_bytes: full.len(),
        base_record_s,
        base_bytes,
        delta_record_s,
        delta_bytes,
    }
}

/// The report of `rows`.
pub fn report(rows: &[SnapshotRow], machine: &str, command: &str) -> Report {
    let ms = |s: f64| s * 1e3;
    let mib = |b: usize| {
        #[expect(clippy::cast_precision_loss, reason = "sizes in MiB")]
        let x = b as f64 / f64::from(1u32 << 20);
        x
    };
    let stats = |v: &[f64]| {
        if v.is_empty() {
            (0.0, 0.0, 0.0)
        } else {
            (ms(percentile(v, 50.0)), ms(percentile(v, 100.0)), ms(v.iter().sum()))
        }
    };
    let mut md = String::new();
    writeln!(md, "# Saves and recovery snapshots\n\nMachine: {machine}; native, single-threaded, release build. Command: `{command}`.\n").ok();
    md.push_str(
        "*Earlier snapshot*: what a recovery snapshot did before (and what saving did): the whole project \
         file from a copy of the samples, with a new mip chain, an RGBA32F atlas of every level and the \
         PNG, on the UI thread. *Project from the canvas*: the project file written from the canvas's own \
         mip chain, one level's texels (what saving does now; the same bytes, checked). *Journal*: the \
         recovery snapshot now: a base in records of about 1 MiB each, then, after one more stroke \
         (`meshcolors::paint::script`), the faces it changed; each record is one task on the UI thread in \
         the browser (median / longest / all).\n\n",
    );
    md.push_str(
        "| document | faces | earlier snapshot | project from the canvas | project file | journal base: records | base record (median / longest / all) | base | after a stroke: records | record (median / longest) | written |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from(
        "document,faces,full_project_ms,project_from_chain_ms,project_bytes,base_records,base_record_median_ms,base_record_max_ms,base_total_ms,base_bytes,delta_records,delta_record_median_ms,delta_record_max_ms,delta_bytes\n",
    );
    for r in rows {
        let (bm, bx, bt) = stats(&r.base_record_s);
        let (dm, dx, _) = stats(&r.delta_record_s);
        writeln!(
            md,
            "| {} | {} | {:.0} ms | {:.0} ms | {:.2} MiB | {} | {:.1} / {:.1} / {:.0} ms | {:.2} MiB | {} | {:.2} / {:.2} ms | {:.1} KiB |",
            r.document,
            r.faces,
            ms(r.full_project_s),
            ms(r.project_from_chain_s),
            mib(r.project_bytes),
            r.base_record_s.len(),
            bm,
            bx,
            bt,
            mib(r.base_bytes),
            r.delta_record_s.len(),
            dm,
            dx,
            {
                #[expect(clippy::cast_precision_loss, reason = "KiB")]
                let k = r.delta_bytes as f64 / 1024.0;
                k
            },
        )
        .ok();
        writeln!(
            csv,
            "{},{},{:.3},{:.3},{},{},{:.3},{:.3},{:.3},{},{},{:.3},{:.3},{}",
            r.document,
            r.faces,
            ms(r.full_project_s),
            ms(r.project_from_chain_s),
            r.project_bytes,
            r.base_record_s.len(),
            bm,
            bx,
            bt,
            r.base_bytes,
            r.delta_record_s.len(),
            dm,
            dx,
            r.delta_bytes
        )
        .ok();
    }
    Report { markdown: md, csv, plot: None }
}
