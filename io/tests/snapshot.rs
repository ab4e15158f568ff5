//! Recovery journals and exports from a painting canvas: a journal of a base and the deltas
//! of a painting session restores the document bit for bit (also from a second generation,
//! and with a torn last record), and an export or project written from the canvas's own mip
//! chain is byte for byte the one a fresh rebuild writes.

use std::sync::Arc;

use meshcolors::paint::Canvas;
use meshcolors::paint::script::{ScriptOptions, painting_script, run_step};
use meshcolors::{LinearRgba, MeshColors, Resolution, Rgba16};
use meshcolors_io::export_gltf_of_chain;
use meshcolors_io::{ExportContent, ExportOptions, Project, ProjectRef, export_gltf, write_project_ref};
use meshcolors_io::{JournalWriter, SnapshotRecord, read_journal};

fn canvas() -> Canvas {
    let mesh = Arc::new(meshcolors::assets::stanford_bunny());
    let mut colors = MeshColors::<Rgba16>::new(mesh, Resolution::from_segments(2).unwrap(), LinearRgba::ZERO).unwrap();
    colors
        .fill_with(|p| LinearRgba::new((9.0 * p.x).sin().abs(), (7.0 * p.y).cos().abs(), 0.3, 1.0))
        .expect("a finite field");
    let mut c = Canvas::new(colors).unwrap();
    c.settings.adaptive_cap = Resolution::from_segments(32).ok();
    c
}

fn project(c: &Canvas) -> ProjectRef<'_> {
    ProjectRef {
        colors: c.colors(),
        chain: Some(c.chain()),
        name: "bunny",
        base_color: c.settings.base_color,
        adaptive_cap: c.settings.adaptive_cap,
        layers: None,
    }
}

fn assert_same(restored: &Project, c: &Canvas, what: &str) {
    let (a, b) = (&restored.colors, c.colors());
    assert_eq!(a.face_resolutions(), b.face_resolutions(), "{what}: face resolutions");
    assert_eq!(a.edge_resolutions(), b.edge_resolutions(), "{what}: edge resolutions");
    assert_eq!(a.vertex_samples(), b.vertex_samples(), "{what}: vertex samples");
    let mesh = b.mesh();
    assert_eq!(a.mesh().positions(), mesh.positions(), "{what}: positions");
    assert_eq!(a.mesh().faces(), mesh.faces(), "{what}: faces");
    for e in 0..mesh.edge_count() {
        assert_eq!(a.edge_samples(e), b.edge_samples(e), "{what}: edge {e}");
    }
    for f in 0..mesh.face_count() {
        assert_eq!(a.face_samples(f), b.face_samples(f), "{what}: face {f}");
    }
    assert_eq!(restored.name, "bunny");
    assert_eq!(restored.adaptive_cap, c.settings.adaptive_cap);
    assert_eq!(restored.base_color, c.settings.base_color);
}

fn bytes_of(records: &[SnapshotRecord]) -> Vec<u8> {
    records.iter().flat_map(|r| r.bytes.iter().copied()).collect()
}

/// Keeps records as the page and the desktop autosave do: a new base (index 0) replaces what
/// was kept.
fn keep(stored: &mut Vec<SnapshotRecord>, new: Vec<SnapshotRecord>) {
    for r in new {
        if r.index == 0 {
            stored.clear();
        }
        stored.push(r);
    }
}

#[test]
fn a_journal_of_a_base_and_deltas_restores_the_document_bit_for_bit() {
    let mut c = canvas();
    // Small records, so that the base takes many of them.
    let mut writer = JournalWriter::new();
    writer.record_bytes = 8 << 10;
    let mut records = writer.drain(project(&c)).unwrap();
    assert!(records.len() > 10, "the base is written in {} records", records.len());
    assert!(records.last().unwrap().complete && !records[0].complete);
    assert!(records.iter().all(|r| r.bytes.len() <= 64 << 10), "every record stays small");
    let base_len = records.len();
    let script =
        painting_script(&c, &ScriptOptions { strokes: 30, seed: 4, radius: [0.01, 0.05], ..ScriptOptions::default() });
    for (i, step) in script.iter().enumerate() {
        for edit in run_step(&mut c, step).unwrap() {
            writer.mark_dirty(&edit.faces);
        }
        if i % 4 == 3 {
            keep(&mut records, writer.drain(project(&c)).unwrap());
            assert_same(&read_journal(&bytes_of(&records)).unwrap(), &c, &format!("after step {i}"));
        }
    }
    keep(&mut records, writer.drain(project(&c)).unwrap());
    assert!(records.len() > base_len, "the strokes were appended as deltas");
    let generation = records[0].generation;
    assert!(records.iter().all(|r| r.generation == generation));
    assert_same(&read_journal(&bytes_of(&records)).unwrap(), &c, "at the end");

    // A crash while the last record was appended: the torn record is left out.
    let faces: Vec<(usize, Resolution)> = (0..40).map(|f| (f, Resolution::from_segments(8).unwrap())).collect();
    writer.mark_dirty(&c.set_resolutions(&faces).unwrap().faces);
    let delta = writer.drain(project(&c)).unwrap();
    assert!(!delta.is_empty() && delta[0].index > 0, "a delta after a complete base");
    keep(&mut records, delta);
    assert_same(&read_journal(&bytes_of(&records)).unwrap(), &c, "after a resolution change");
    let mut torn = bytes_of(&records);
    let before_last = read_journal(&torn[..torn.len() - records.last().unwrap().bytes.len()]).unwrap();
    torn.truncate(torn.len() - 7);
    let restored = read_journal(&torn).unwrap();
    assert_eq!(restored.colors.face_resolutions(), before_last.colors.face_resolutions());
    assert_eq!(restored.colors.vertex_samples(), before_last.colors.vertex_samples());
    // Damage elsewhere is an error, and so is a base that never completed.
    let mut damaged = bytes_of(&records);
    damaged[records[0].bytes.len() + 40] ^= 0x55;
    assert!(read_journal(&damaged).unwrap_err().to_string().contains("damaged"));
    let partial = bytes_of(&records[..base_len - 1]);
    assert!(read_journal(&partial).unwrap_err().to_string().contains("incomplete"));
    assert!(read_journal(b"MCSNAP").is_err() && read_journal(&[]).is_err());

    // A second generation restores the document on its own.
    writer.restart();
    let second = writer.drain(project(&c)).unwrap();
    assert!(second.iter().all(|r| r.generation == generation + 1) && second[0].index == 0);
    assert_same(&read_journal(&bytes_of(&second)).unwrap(), &c, "a second generation");
}

#[test]
fn exports_from_the_canvas_chain_equal_a_fresh_rebuild_byte_for_byte() {
    let mut c = canvas();
    let levels_before = c.chain().level_count();
    let script =
        painting_script(&c, &ScriptOptions { strokes: 20, seed: 8, radius: [0.005, 0.03], ..ScriptOptions::default() });
    for step in &script {
        run_step(&mut c, step).unwrap();
    }
    assert!(c.chain().level_count() > levels_before, "the painting refined faces to new levels");
    for options in [
        ExportOptions::default(),
        ExportOptions {
            content: ExportContent::Atlas { level: 1 },
            all_levels: true,
            binary: false,
            ..ExportOptions::default()
        },
        ExportOptions { content: ExportContent::VertexColors, ..ExportOptions::default() },
    ] {
        let reused = export_gltf_of_chain(c.chain(), "bunny", &options).unwrap();
        let fresh = export_gltf(c.colors(), "bunny", &options).unwrap();
        assert_eq!(reused.files.len(), fresh.files.len());
        for (a, b) in reused.files.iter().zip(&fresh.files) {
            assert_eq!(a.name, b.name);
            assert!(a.bytes == b.bytes, "{}: the export from the canvas differs from a fresh one", a.name);
        }
    }
    let reused = write_project_ref(project(&c), &ExportOptions::default()).unwrap();
    let fresh = write_project_ref(ProjectRef { chain: None, ..project(&c) }, &ExportOptions::default()).unwrap();
    assert!(reused == fresh, "the project from the canvas differs from a fresh one");
}
