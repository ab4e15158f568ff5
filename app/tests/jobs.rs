//! Export and save as jobs beside the UI (the desktop's thread; the browser's worker runs the
//! same `jobs::run`): they write what the direct calls write, from the document as it was when
//! they started, report their progress and stop at any report when cancelled.

use glam::Vec2;
use meshcolor_studio::jobs::{Job, JobKind, JobOutcome, run};
use meshcolor_studio::studio::{Studio, Tool};
use meshcolors::atlas::AtlasLimits;
use meshcolors_io::{ExportOptions, IoError, Progress};

fn painted_studio() -> Studio {
    let mut s = Studio::default_scene(AtlasLimits::WEBGL2).unwrap();
    s.tool = Tool::Paint;
    s.brush.color = [200, 30, 40];
    s.press(Vec2::new(-0.1, 0.0), 1.5, 600.0, 1.0).unwrap();
    s.drag(Vec2::new(0.1, 0.05), 1.5, 1.0).unwrap();
    s.release().unwrap();
    s
}

/// Waits for a job's end (a few seconds at most on the default scene).
fn wait(job: &mut Job) -> JobOutcome {
    let start = std::time::Instant::now();
    loop {
        if let Some(o) = job.poll() {
            return o;
        }
        assert!(start.elapsed().as_secs() < 120, "the job did not end");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

#[test]
fn jobs_write_what_the_direct_calls_write_from_the_document_as_it_was() {
    let mut s = painted_studio();
    let options = ExportOptions::default();
    let export = s.export_named("bunny-export", &options).unwrap();
    let project = s.project_bytes().unwrap();
    let mut exporting = Job::start(JobKind::Export, &s, "bunny-export", options, 0, || {}).unwrap();
    let mut saving = Job::start(JobKind::Save, &s, "ignored", options, 0, || {}).unwrap();
    assert_eq!(saving.revision, s.revision());
    // The painter goes on while they run: they work on the document as it was.
    s.brush.color = [10, 10, 250];
    s.press(Vec2::new(0.0, 0.1), 1.5, 600.0, 1.0).unwrap();
    s.release().unwrap();
    assert_ne!(s.project_bytes().unwrap(), project, "the second stroke changed the document");
    let JobOutcome::Done(files) = wait(&mut exporting) else { panic!("the export did not finish") };
    assert_eq!(files, export.files, "the export job's files are the direct export's");
    let JobOutcome::Done(files) = wait(&mut saving) else { panic!("the save did not finish") };
    assert_eq!(files.len(), 1);
    assert_eq!(files[0].name, meshcolor_studio::storage::project_file_name(&s.name));
    assert!(files[0].bytes == project, "the save job's project file is the one from before the second stroke");
    assert!(exporting.poll().is_none() && saving.poll().is_none(), "an outcome is told once");
}

#[test]
fn a_job_reports_its_stages_and_stops_at_whichever_report_it_is_cancelled() {
    let s = painted_studio();
    let options = ExportOptions { exact_filtering: true, all_levels: true, ..ExportOptions::default() };
    for kind in [JobKind::Export, JobKind::Save] {
        let mut reports: Vec<(String, f64)> = Vec::new();
        let files = run(
            kind,
            s.project_ref(true),
            &options,
            &mut Progress::new(|stage, x| {
                reports.push((stage.into(), x));
                true
            }),
        )
        .unwrap();
        assert!(!files.is_empty());
        assert!(reports.len() >= 5, "{kind:?}: only {} reports", reports.len());
        for w in reports.windows(2) {
            assert!((0.0..=1.0).contains(&w[1].1), "{kind:?}: fraction {} of {}", w[1].1, w[1].0);
            if w[0].0 == w[1].0 {
                assert!(w[1].1 >= w[0].1, "{kind:?}: {} went back from {} to {}", w[0].0, w[0].1, w[1].1);
            }
        }
        if kind == JobKind::Export {
            for stage in ["atlas layout", "viewer atlas", "texture page 1 of 1", "runtime levels", "packing"] {
                assert!(reports.iter().any(|(s, _)| s == stage), "no report of {stage}: {reports:?}");
            }
        }
        let n = reports.len();
        for stop_at in [0, 1, n / 3, n / 2, n - 1] {
            let mut calls = 0;
            let r = run(
                kind,
                s.project_ref(true),
                &options,
                &mut Progress::new(|_, _| {
                    calls += 1;
                    calls <= stop_at
                }),
            );
            assert!(matches!(r, Err(IoError::Cancelled)), "{kind:?} cancelled at report {stop_at} of {n}: {r:?}");
            assert_eq!(calls, stop_at + 1, "{kind:?}: nothing is reported after the cancel");
        }
    }
}

#[test]
fn a_cancelled_job_ends_cancelled() {
    let s = painted_studio();
    let mut job = Job::start(JobKind::Export, &s, "bunny", ExportOptions::default(), 0, || {}).unwrap();
    job.cancel();
    assert!(matches!(wait(&mut job), JobOutcome::Cancelled));
}
