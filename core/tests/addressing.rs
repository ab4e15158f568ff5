//! Counts and addressing: every lattice point maps to the right stored sample, and shared
//! samples are shared between faces.

mod support;

use meshcolors::lattice::lattice_points;
use std::collections::HashMap;
use std::sync::Arc;

use meshcolors::{ColorsError, LatticeRef, LinearRgba, MeshColors, Resolution, SampleKey, lattice, procedural};
use support::{Rng, bunny, random_resolutions, sample_position, test_mesh};

/// Expected stored sample count: `V + sum(R_e - 1) + sum((R_f-1)(R_f-2)/2)`.
fn expected_count(colors: &MeshColors) -> u64 {
    let m = colors.mesh();
    m.vertex_count() as u64
        + colors.edge_resolutions().iter().map(|r| u64::from(r.segments() - 1)).sum::<u64>()
        + colors.face_resolutions().iter().map(|r| u64::from(lattice::interior_count(r.segments()))).sum::<u64>()
}

#[test]
fn uniform_resolution_every_lattice_point_has_exactly_one_sample() {
    for mesh in [procedural::icosphere(1), procedural::grid(3, 2, 1.0), procedural::torus(6, 4, 1.0, 0.3)] {
        let mesh = Arc::new(mesh);
        for k in 0..=6u8 {
            let r = Resolution::from_log2(k).unwrap();
            let colors = MeshColors::<meshcolors::Rgba16>::new(mesh.clone(), r, LinearRgba::ZERO).unwrap();
            assert_eq!(colors.sample_count(), expected_count(&colors));
            // How many (face, lattice point) pairs reach each key.
            let mut hits: HashMap<SampleKey, usize> = HashMap::new();
            for f in 0..mesh.face_count() {
                let n = r.segments();
                let mut in_face = std::collections::HashSet::new();
                for (a, b) in lattice_points(n) {
                    let LatticeRef::Stored(key) = colors.lattice_ref(f, a, b).unwrap() else {
                        panic!("uniform resolution must never interpolate");
                    };
                    assert!(in_face.insert(key), "two lattice points of face {f} share {key:?}");
                    // The sample sits where the lattice point is.
                    let [p0, p1, p2] = mesh.face_positions(f);
                    let rf = f64::from(n);
                    let p = p0 + (p1 - p0) * (f64::from(a) / rf) + (p2 - p0) * (f64::from(b) / rf);
                    assert!((sample_position(&colors, key) - p).length() < 1e-12);
                    *hits.entry(key).or_default() += 1;
                }
            }
            let mut stored = 0u64;
            colors.for_each_key(|key| {
                stored += 1;
                let expected = match key {
                    SampleKey::Vertex(v) => mesh.faces().iter().filter(|f| f.contains(&v)).count(),
                    SampleKey::Edge { edge, .. } => mesh.edge_uses(edge as usize).len(),
                    SampleKey::Face { .. } => 1,
                };
                assert_eq!(hits.get(&key).copied().unwrap_or(0), expected, "{key:?} at R = {}", r.segments());
            });
            assert_eq!(stored, colors.sample_count());
            assert_eq!(hits.len() as u64, stored, "every stored sample is reached by some lattice point");
        }
    }
}

#[test]
fn mixed_resolutions_interpolate_only_on_finer_sides_of_coarser_edges() {
    let mut rng = Rng::new(7);
    for kind in 0..5 {
        let mesh = Arc::new(test_mesh(kind, &mut rng));
        let res = random_resolutions(&mut rng, &mesh, 5);
        let mut colors =
            MeshColors::<meshcolors::Rgba16>::with_resolutions(mesh.clone(), res, LinearRgba::ZERO).unwrap();
        assert_eq!(colors.sample_count(), expected_count(&colors));
        for e in 0..mesh.edge_count() {
            let min = mesh.edge_uses(e).iter().map(|u| colors.face_resolution(u.face as usize)).min().unwrap();
            assert_eq!(colors.edge_resolution(e), min);
        }
        for f in 0..mesh.face_count().min(400) {
            let n = colors.face_resolution(f).segments();
            for (a, b) in lattice_points(n) {
                match colors.lattice_ref(f, a, b).unwrap() {
                    LatticeRef::Stored(key) => {
                        let [p0, p1, p2] = mesh.face_positions(f);
                        let rf = f64::from(n);
                        let p = p0 + (p1 - p0) * (f64::from(a) / rf) + (p2 - p0) * (f64::from(b) / rf);
                        assert!((sample_position(&colors, key) - p).length() < 1e-9);
                    }
                    LatticeRef::Interpolated { lo, hi, t } => {
                        assert!(t > 0.0 && t < 1.0);
                        let lattice::LatticeSite::Edge { edge, .. } = lattice::classify(n, a, b) else {
                            panic!("only edge points interpolate");
                        };
                        let e = mesh.face_edges(f)[edge as usize] as usize;
                        assert!(colors.edge_resolution(e) < colors.face_resolution(f));
                        let p = sample_position(&colors, lo).lerp(sample_position(&colors, hi), t);
                        let [p0, p1, p2] = mesh.face_positions(f);
                        let rf = f64::from(n);
                        let q = p0 + (p1 - p0) * (f64::from(a) / rf) + (p2 - p0) * (f64::from(b) / rf);
                        assert!((p - q).length() < 1e-9);
                        assert_eq!(
                            colors.set_lattice(f, a, b, LinearRgba::ZERO),
                            Err(ColorsError::NotStored { face: f, a, b })
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn get_and_set_round_trip_and_reject_bad_addresses() {
    let mesh = Arc::new(bunny());
    let mut colors =
        MeshColors::<meshcolors::Rgba16>::new(mesh.clone(), Resolution::from_log2(3).unwrap(), LinearRgba::ZERO)
            .unwrap();
    let key = SampleKey::Face { face: 10, index: 20 };
    colors.set(key, LinearRgba::new(0.25, 0.5, 0.75, 1.0)).unwrap();
    assert!(colors.get(key).unwrap().max_abs_diff(LinearRgba::new(0.25, 0.5, 0.75, 1.0)) <= 0.5 / 65535.0);
    // R = 8 has (7 * 6) / 2 = 21 interior samples: indices 0..=20.
    assert!(matches!(
        colors.get(SampleKey::Face { face: 10, index: 21 }),
        Err(ColorsError::FaceSampleOutOfRange { .. })
    ));
    assert!(matches!(
        colors.get(SampleKey::Face { face: u32::MAX, index: 0 }),
        Err(ColorsError::FaceOutOfRange { .. })
    ));
    assert!(matches!(colors.get(SampleKey::Edge { edge: 0, index: 0 }), Err(ColorsError::EdgeSampleOutOfRange { .. })));
    assert!(matches!(colors.get(SampleKey::Edge { edge: 0, index: 8 }), Err(ColorsError::EdgeSampleOutOfRange { .. })));
    assert!(matches!(colors.get(SampleKey::Vertex(1_000_000)), Err(ColorsError::VertexOutOfRange { .. })));
    assert!(matches!(
        colors.set(key, LinearRgba::new(f64::NAN, 0.0, 0.0, 1.0)),
        Err(ColorsError::NonFiniteColor { .. })
    ));
    assert!(matches!(colors.lattice_ref(0, 5, 4), Err(ColorsError::LatticePointOutOfRange { .. })));
    assert!(matches!(colors.lattice_ref(0, u32::MAX, u32::MAX), Err(ColorsError::LatticePointOutOfRange { .. })));
    // A lattice corner is the vertex sample.
    let v = mesh.faces()[3][1];
    colors.set_lattice(3, 8, 0, LinearRgba::new(1.0, 0.0, 0.0, 1.0)).unwrap();
    assert_eq!(colors.get(SampleKey::Vertex(v)).unwrap(), LinearRgba::new(1.0, 0.0, 0.0, 1.0));
}
