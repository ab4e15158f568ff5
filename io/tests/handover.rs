//! The document hand-over between the browser's import worker and its page
//! (`meshcolors_io::ProjectParts`): a painted document with mixed resolutions and normals comes
//! back bit for bit, and every kind of damaged part is refused with a reason.

use std::sync::Arc;

use meshcolors::paint::Canvas;
use meshcolors::paint::script::{ScriptOptions, painting_script, run_step};
use meshcolors::{LinearRgba, Mesh, MeshColors, Resolution, Rgba16};
use meshcolors_io::{IoError, Project, ProjectParts};

/// The bunny (with vertex normals), painted by 20 strokes that raise resolutions adaptively.
fn painted() -> Project {
    let bunny = meshcolors::assets::stanford_bunny();
    let normals = bunny.vertex_normals();
    let mesh = Arc::new(Mesh::with_normals(bunny.positions().to_vec(), Some(normals), bunny.faces().to_vec()).unwrap());
    let mut colors = MeshColors::<Rgba16>::new(mesh, Resolution::from_segments(2).unwrap(), LinearRgba::ZERO).unwrap();
    colors
        .fill_with(|p| LinearRgba::new((9.0 * p.x).sin().abs(), (7.0 * p.y).cos().abs(), 0.3, 1.0))
        .expect("a finite field");
    let mut c = Canvas::new(colors).unwrap();
    c.settings.adaptive_cap = Resolution::from_segments(32).ok();
    let script =
        painting_script(&c, &ScriptOptions { strokes: 20, seed: 9, radius: [0.01, 0.05], ..ScriptOptions::default() });
    for step in &script {
        run_step(&mut c, step).unwrap();
    }
    Project {
        colors: c.colors().clone(),
        name: "bunny".into(),
        base_color: LinearRgba::new(0.2, 0.3, 0.4, 1.0),
        adaptive_cap: c.settings.adaptive_cap,
        layers: None,
    }
}

#[test]
fn a_painted_document_comes_back_bit_for_bit() {
    let project = painted();
    let (a, parts) = (&project.colors, ProjectParts::of(&project));
    let resolutions: std::collections::BTreeSet<u8> = parts.resolutions.iter().copied().collect();
    assert!(resolutions.len() > 2, "mixed resolutions: {resolutions:?}");
    assert_eq!(parts.samples.len() as u64, 4 * a.sample_count());
    let back = parts.into_project().unwrap();
    let b = &back.colors;
    assert_eq!(b.mesh().positions(), a.mesh().positions());
    assert_eq!(b.mesh().normals(), a.mesh().normals());
    assert!(b.mesh().normals().is_some());
    assert_eq!(b.mesh().faces(), a.mesh().faces());
    assert_eq!(b.face_resolutions(), a.face_resolutions());
    assert_eq!(b.edge_resolutions(), a.edge_resolutions());
    assert_eq!(b.vertex_samples(), a.vertex_samples());
    for e in 0..a.mesh().edge_count() {
        assert_eq!(b.edge_samples(e), a.edge_samples(e), "edge {e}");
    }
    for f in 0..a.mesh().face_count() {
        assert_eq!(b.face_samples(f), a.face_samples(f), "face {f}");
    }
    assert_eq!(
        (back.name.as_str(), back.base_color, back.adaptive_cap),
        (project.name.as_str(), project.base_color, project.adaptive_cap)
    );
}

/// A way to damage the parts.
type Damage = Box<dyn Fn(&mut ProjectParts)>;

#[test]
fn damaged_parts_are_refused_with_a_reason() {
    let good = ProjectParts::of(&painted());
    let faces = good.resolutions.len();
    let cases: Vec<(&str, Damage, &str)> = vec![
        ("a position short", Box::new(|p| p.positions.truncate(p.positions.len() - 1)), "three per vertex"),
        ("normals short", Box::new(|p| p.normals.as_mut().unwrap().truncate(9)), "one per vertex"),
        ("a face index short", Box::new(|p| p.faces.truncate(p.faces.len() - 1)), "three per face"),
        ("a vertex out of range", Box::new(|p| p.faces[4] = u32::MAX), ""),
        ("a resolution missing", Box::new(|p| p.resolutions.truncate(p.resolutions.len() - 1)), "resolutions for"),
        ("an absurd resolution", Box::new(|p| p.resolutions[3] = 200), ""),
        ("a sample missing", Box::new(|p| p.samples.truncate(p.samples.len() - 4)), "sample words"),
        ("a sample too many", Box::new(|p| p.samples.extend([0; 4])), "sample words"),
        ("a NaN base color", Box::new(|p| p.base_color[1] = f64::NAN), "base color"),
        ("an absurd cap", Box::new(|p| p.adaptive_cap = Some(99)), ""),
    ];
    for (what, damage, says) in cases {
        let mut parts = good.clone();
        damage(&mut parts);
        match parts.into_project() {
            Ok(_) => panic!("{what}: accepted"),
            Err(e @ IoError::Malformed { .. }) => assert!(e.to_string().contains(says), "{what}: {e}"),
            Err(e) => assert!(says.is_empty(), "{what}: {e}"),
        }
    }
    assert_eq!(faces, good.faces.len() / 3);
}
