//! Numerical stress: slivers, zero-area faces, huge coordinate offsets, extreme aspect
//! ratios and the maximum resolution give no panic and no NaN; bad input returns errors.

mod support;

use std::sync::Arc;

use meshcolors::{
    AtlasFrame, Barycentric, ColorsError, DVec3, Filter, LinearRgba, Mesh, MeshColors, MeshError, MipChain, Resolution,
    Rgba16, Rgba64F, resolutions_for_density,
};
use support::{Rng, random_colors};

/// Triangles that stress geometry-dependent code (density, boundary angles), all in one mesh.
fn nasty_mesh(offset: DVec3) -> Mesh {
    let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z) + offset;
    let positions = vec![
        // a sliver
        p(0.0, 0.0, 0.0),
        p(1.0, 0.0, 0.0),
        p(0.5, 1e-12, 0.0),
        // collinear (zero area)
        p(2.0, 0.0, 0.0),
        p(3.0, 0.0, 0.0),
        p(4.0, 0.0, 0.0),
        // three coincident points
        p(5.0, 5.0, 5.0),
        p(5.0, 5.0, 5.0),
        p(5.0, 5.0, 5.0),
        // extreme aspect ratio, 1e9 : 1
        p(0.0, 10.0, 0.0),
        p(1e9, 10.0, 0.0),
        p(0.0, 11.0, 0.0),
        p(1e-9, 10.0, 1e-9),
    ];
    let faces = vec![[0, 1, 2], [1, 0, 3], [3, 4, 5], [6, 7, 8], [7, 6, 2], [9, 10, 11], [9, 12, 10], [0, 2, 12]];
    Mesh::new(positions, faces).unwrap()
}

fn exercise(mesh: Mesh, max_log2: u8, seed: u64) {
    let mut rng = Rng::new(seed);
    let colors: MeshColors<Rgba16> = random_colors(&mut rng, mesh, max_log2);
    let mesh = colors.mesh().clone();
    let chain = MipChain::new(colors).unwrap();
    for level in chain.levels() {
        for f in 0..mesh.face_count() {
            for _ in 0..20 {
                let bary = rng.bary();
                for corner in 0..3 {
                    let c = level.eval(f, bary, Filter::AtlasBilinear(AtlasFrame { corner, partner: None })).unwrap();
                    assert!(c.is_finite());
                }
                assert!(level.eval(f, bary, Filter::Linear).unwrap().is_finite());
                assert!(level.eval(f, bary, Filter::Nearest).unwrap().is_finite());
            }
        }
        level.for_each_key(|k| assert!(level.get(k).unwrap().is_finite()));
    }
    for density in [1e-300, 1e-3, 1.0, 1e3, 1e300] {
        let res = resolutions_for_density(&mesh, density).unwrap();
        assert_eq!(res.len(), mesh.face_count());
    }
    let mut colors = chain.into_base();
    let all: Vec<usize> = (0..mesh.face_count()).collect();
    colors.double_faces(&all).unwrap();
    colors.halve_faces(&all).unwrap();
    colors.halve_faces(&all).unwrap();
    colors.for_each_key(|k| assert!(colors.get(k).unwrap().is_finite()));
}

#[test]
fn degenerate_and_extreme_triangles_give_no_nan() {
    for offset in [DVec3::ZERO, DVec3::splat(1e6), DVec3::new(-1e6, 3e6, 1e6), DVec3::splat(1e12)] {
        exercise(nasty_mesh(offset), 5, 1);
    }
}

#[test]
fn the_maximum_resolution_works_on_a_few_faces() {
    let mesh = Arc::new(nasty_mesh(DVec3::splat(1e6)));
    let mut res = vec![Resolution::ONE; mesh.face_count()];
    res[0] = Resolution::MAX;
    res[3] = Resolution::MAX;
    let mut colors =
        MeshColors::<Rgba16>::with_resolutions(mesh.clone(), res, LinearRgba::new(0.5, 0.5, 0.5, 1.0)).unwrap();
    assert_eq!(colors.face_samples(0).len(), 1023 * 1022 / 2);
    let mut rng = Rng::new(2);
    for _ in 0..2000 {
        let key = meshcolors::SampleKey::Face { face: 0, index: rng.below(1023 * 1022 / 2) as u32 };
        colors.set(key, rng.color()).unwrap();
    }
    let chain = MipChain::new(colors).unwrap();
    assert_eq!(chain.level_count(), 11);
    for level in chain.levels() {
        for _ in 0..1000 {
            assert!(level.eval(0, rng.bary(), Filter::Linear).unwrap().is_finite());
        }
    }
    let mut colors = chain.into_base();
    assert!(matches!(colors.double_faces(&[0]), Ok(r) if r.faces_changed == 0), "doubling saturates at the maximum");
    assert!(Resolution::from_segments(2048).is_err());
    colors.set_resolution(1, Resolution::MAX).unwrap();
    assert!(colors.eval(1, Barycentric::CENTROID, Filter::Linear).unwrap().is_finite());
}

#[test]
fn points_far_outside_or_on_corners_are_clamped_into_the_face() {
    let mut rng = Rng::new(3);
    let colors: MeshColors<Rgba64F> = random_colors(&mut rng, support::bunny(), 4);
    for f in 0..200 {
        for w in [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [5.0, -3.0, -1.0],
            [-1.0, 1e300, 1e-300],
            [0.0, 0.5, 0.5],
        ] {
            let bary = Barycentric::new(w[0], w[1], w[2]).unwrap();
            for filter in [Filter::Nearest, Filter::Linear, Filter::AtlasBilinear(AtlasFrame::default())] {
                assert!(colors.eval(f, bary, filter).unwrap().is_finite());
            }
        }
    }
}

#[test]
fn bad_input_returns_clear_errors() {
    let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
    let cases: Vec<(Result<Mesh, MeshError>, &str)> = vec![
        (Mesh::new(vec![DVec3::new(f64::NAN, 0.0, 0.0), DVec3::X, DVec3::Y], vec![[0, 1, 2]]), "non-finite position"),
        (
            Mesh::new(vec![DVec3::new(f64::INFINITY, 0.0, 0.0), DVec3::X, DVec3::Y], vec![[0, 1, 2]]),
            "non-finite position",
        ),
        (Mesh::new(p.clone(), vec![[0, 1, 7]]), "refers to vertex 7"),
        (Mesh::new(p.clone(), vec![[2, 1, 2]]), "more than once"),
        (Mesh::new(p.clone(), vec![]), "no faces"),
    ];
    for (result, needle) in cases {
        let message = result.unwrap_err().to_string();
        assert!(message.contains(needle), "{message:?} should mention {needle:?}");
    }
    let mesh = Arc::new(Mesh::new(p, vec![[0, 1, 2]]).unwrap());
    let e =
        MeshColors::<Rgba16>::with_resolutions(mesh.clone(), vec![Resolution::ONE; 2], LinearRgba::ZERO).unwrap_err();
    assert!(matches!(e, ColorsError::MeshMismatch { .. }));
    let e =
        MeshColors::<Rgba16>::new(mesh.clone(), Resolution::ONE, LinearRgba::new(f64::NAN, 0.0, 0.0, 0.0)).unwrap_err();
    assert!(matches!(e, ColorsError::NonFiniteColor { .. }));
    let e =
        MeshColors::<Rgba16>::with_resolutions_and_limit(mesh.clone(), vec![Resolution::MAX], LinearRgba::ZERO, 1000)
            .unwrap_err();
    assert!(e.to_string().contains("budget"), "{e}");
    for bad in [0u64, 3, 6, 2048, u64::MAX] {
        assert!(Resolution::from_segments(bad).unwrap_err().to_string().contains("power of two"));
    }
    let colors = MeshColors::<Rgba16>::new(mesh, Resolution::ONE, LinearRgba::ZERO).unwrap();
    assert!(colors.eval(1, Barycentric::CENTROID, Filter::Linear).unwrap_err().to_string().contains("does not exist"));
}
