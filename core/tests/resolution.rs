//! Resolution changes: raising is exact under the linear evaluator, lowering is the mip
//! filter, texel density picks the documented resolution, and failures change nothing.

mod support;

use std::sync::Arc;

use meshcolors::{
    ColorStorage, ColorsError, Filter, LinearRgba, MeshColors, MipChain, Resolution, Rgba16, Rgba64F, procedural,
    resolutions_for_density,
};
use support::{Rng, random_colors, random_test_colors};

/// Linear evaluations at fixed random points of every face.
fn snapshot<S: ColorStorage>(colors: &MeshColors<S>, seed: u64) -> Vec<LinearRgba> {
    let mut rng = Rng::new(seed);
    (0..colors.mesh().face_count())
        .flat_map(|f| (0..5).map(move |_| f).collect::<Vec<_>>())
        .map(|f| colors.eval(f, rng.bary(), Filter::Linear).unwrap())
        .collect()
}

fn max_diff(a: &[LinearRgba], b: &[LinearRgba]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x.max_abs_diff(*y)).fold(0.0, f64::max)
}

#[test]
fn raising_resolution_changes_nothing_under_the_linear_evaluator() {
    let mut rng = Rng::new(10);
    for kind in 0..5 {
        let mut exact: MeshColors<Rgba64F> = random_test_colors(&mut rng, kind, 3);
        let mut product: MeshColors<Rgba16> = exact.convert();
        let (before_exact, before_product) = (snapshot(&exact, 1), snapshot(&product, 1));
        let n = exact.mesh().face_count();
        // Double a random third of the faces, then raise a few others by three steps at once.
        let doubled: Vec<usize> = (0..n).filter(|_| rng.below(3) == 0).collect();
        let report = exact.double_faces(&doubled).unwrap();
        product.double_faces(&doubled).unwrap();
        // Rgba16 rounds each new sample to the nearest 1/65535: at most half a step per change.
        let d_product = max_diff(&before_product, &snapshot(&product, 1));
        assert!(d_product <= Rgba16::ROUND_TRIP_ERROR + 1e-12, "Rgba16 storage, one change: {d_product}");
        assert!(report.samples_after > report.samples_before || doubled.is_empty());
        let raised: Vec<(usize, Resolution)> = (0..n)
            .filter(|_| rng.below(7) == 0)
            .map(|f| (f, Resolution::from_log2(exact.face_resolution(f).log2() + 3).unwrap()))
            .collect();
        exact.set_resolutions(&raised).unwrap();
        product.set_resolutions(&raised).unwrap();
        assert_eq!(exact.face_resolutions(), product.face_resolutions());
        let d_exact = max_diff(&before_exact, &snapshot(&exact, 1));
        let d_product = max_diff(&before_product, &snapshot(&product, 1));
        assert!(d_exact < 1e-12, "f64 storage: doubling moved a color by {d_exact}");
        // Two successive changes: two roundings at most (a raise by several steps rounds once).
        assert!(d_product <= 2.0 * Rgba16::ROUND_TRIP_ERROR + 1e-12, "Rgba16 storage, two changes: {d_product}");
    }
}

#[test]
fn raising_changes_no_vertex_and_no_edge_it_does_not_refine() {
    let mut rng = Rng::new(11);
    let mut colors: MeshColors<Rgba16> = random_colors(&mut rng, support::bunny(), 2);
    let before = colors.clone();
    let faces: Vec<usize> = (0..200).collect();
    colors.double_faces(&faces).unwrap();
    assert_eq!(colors.vertex_samples(), before.vertex_samples());
    for e in 0..colors.mesh().edge_count() {
        if colors.edge_resolution(e) == before.edge_resolution(e) {
            assert_eq!(colors.edge_samples(e), before.edge_samples(e));
        }
    }
    for f in 200..colors.mesh().face_count() {
        assert_eq!(colors.face_samples(f), before.face_samples(f));
    }
}

#[test]
fn halving_undoes_doubling_and_keeps_constants_and_means() {
    let mut rng = Rng::new(12);
    for kind in 0..5 {
        // Halving what a doubling made gives back the samples exactly (the lifting has no
        // detail to remove and stays within bounds), on every test mesh, including soups and
        // boundaries, at mixed resolutions.
        let colors: MeshColors<Rgba16> = random_test_colors(&mut rng, kind, 4);
        let all: Vec<usize> = (0..colors.mesh().face_count()).collect();
        let mut cycled = colors.clone();
        cycled.double_faces(&all).unwrap();
        cycled.halve_faces(&all).unwrap();
        assert_eq!(cycled.face_resolutions(), colors.face_resolutions());
        for (v, (a, b)) in cycled.vertex_samples().iter().zip(colors.vertex_samples()).enumerate() {
            assert_eq!(a, b, "kind {kind} vertex {v} valence {}", cycled.mesh().vertex_edges(v).len());
        }
        for e in 0..colors.mesh().edge_count() {
            assert_eq!(cycled.edge_samples(e), colors.edge_samples(e), "kind {kind} edge {e}");
        }
        for f in 0..colors.mesh().face_count() {
            assert_eq!(cycled.face_samples(f), colors.face_samples(f), "kind {kind} face {f}");
        }
        // Halving random detail gives the mip chain's resolutions.
        let chain = MipChain::new(colors.clone()).unwrap();
        let mut halved = colors.clone();
        halved.halve_faces(&all).unwrap();
        let Ok(level1) = chain.level(1) else { continue };
        assert_eq!(halved.face_resolutions(), level1.face_resolutions());
        // A constant stays constant.
        let mut constant = colors.clone();
        constant.fill_with(|_| LinearRgba::new(0.25, 0.5, 0.75, 1.0)).expect("a finite field");
        constant.halve_faces(&all).unwrap();
        constant.for_each_key(|k| {
            assert!(constant.get(k).unwrap().max_abs_diff(LinearRgba::new(0.25, 0.5, 0.75, 1.0)) < 2e-5);
        });
    }
}

#[test]
fn lowering_by_several_steps_is_repeated_halving() {
    let mut rng = Rng::new(13);
    let colors: MeshColors<Rgba64F> = random_colors(&mut rng, procedural::icosphere(1), 0);
    let mut base = colors.clone();
    base.set_resolutions(&(0..80).map(|f| (f, Resolution::from_segments(16).unwrap())).collect::<Vec<_>>()).unwrap();
    let mut k = base.clone();
    for f in 0..80 {
        k.set_lattice(f, 1, 1, LinearRgba::new(0.9, 0.1, 0.5, 1.0)).unwrap();
    }
    let mut once = k.clone();
    once.set_resolutions(&[(5, Resolution::from_segments(2).unwrap())]).unwrap();
    let mut stepwise = k.clone();
    for r in [8, 4, 2] {
        stepwise.set_resolution(5, Resolution::from_segments(r).unwrap()).unwrap();
    }
    assert_eq!(once.vertex_samples(), stepwise.vertex_samples());
    for e in 0..once.mesh().edge_count() {
        assert_eq!(once.edge_samples(e), stepwise.edge_samples(e));
    }
    for f in 0..80 {
        assert_eq!(once.face_samples(f), stepwise.face_samples(f));
    }
}

#[test]
fn texel_density_gives_the_smallest_power_of_two_that_is_dense_enough() {
    let mesh = support::bunny();
    for density in [0.5, 3.0, 10.0, 40.0] {
        let res = resolutions_for_density(&mesh, density).unwrap();
        for (f, r) in res.iter().enumerate() {
            let needed = mesh.longest_edge(f) * density;
            let seg = f64::from(r.segments());
            assert!(seg >= needed || *r == Resolution::MAX, "face {f}: R = {seg} < {needed}");
            assert!(seg / 2.0 < needed || *r == Resolution::ONE, "face {f}: R = {seg} is more than needed {needed}");
        }
    }
    let mut colors = MeshColors::<Rgba16>::new(Arc::new(mesh), Resolution::ONE, LinearRgba::ZERO).unwrap();
    let report = colors.set_texel_density(10.0).unwrap();
    assert!(report.faces_changed > 0 && report.samples_after > report.samples_before);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(colors.set_texel_density(bad), Err(ColorsError::InvalidDensity { .. })));
    }
}

#[test]
fn a_change_beyond_the_budget_is_an_error_and_changes_nothing() {
    let mut rng = Rng::new(14);
    let mut colors: MeshColors<Rgba16> = random_colors(&mut rng, support::bunny(), 2);
    colors.set_sample_limit(200_000);
    let before = colors.clone();
    let all: Vec<(usize, Resolution)> = (0..colors.mesh().face_count()).map(|f| (f, Resolution::MAX)).collect();
    let err = colors.set_resolutions(&all).unwrap_err();
    assert!(matches!(err, ColorsError::TooManySamples { .. }), "{err}");
    assert_eq!(colors.face_resolutions(), before.face_resolutions());
    assert_eq!(colors.vertex_samples(), before.vertex_samples());
    for f in 0..colors.mesh().face_count() {
        assert_eq!(colors.face_samples(f), before.face_samples(f));
    }
    // Out-of-range faces are errors too, and also change nothing.
    assert!(matches!(
        colors.set_resolutions(&[(0, Resolution::MAX), (1 << 30, Resolution::ONE)]),
        Err(ColorsError::FaceOutOfRange { .. })
    ));
    assert_eq!(colors.face_resolutions(), before.face_resolutions());
    // The default budget refuses the whole bunny at R = 1024 (1.9e9 samples) with an error.
    let mut colors = before.clone();
    colors.set_sample_limit(meshcolors::DEFAULT_SAMPLE_LIMIT);
    assert!(matches!(colors.set_resolutions(&all), Err(ColorsError::TooManySamples { .. })));
}

#[test]
fn many_random_changes_keep_storage_consistent() {
    let mut rng = Rng::new(15);
    let mut colors: MeshColors<Rgba64F> = random_colors(&mut rng, procedural::torus(10, 6, 1.0, 0.4), 3);
    let n = colors.mesh().face_count() as u64;
    for round in 0..300 {
        let faces: Vec<(usize, Resolution)> =
            (0..4).map(|_| (rng.below(n) as usize, Resolution::from_log2(rng.below(6) as u8).unwrap())).collect();
        colors.set_resolutions(&faces).unwrap();
        // Storage invariants after every change: counts, edge resolutions, bounded garbage.
        let expected = colors.mesh().vertex_count() as u64
            + colors.edge_resolutions().iter().map(|r| u64::from(r.segments() - 1)).sum::<u64>()
            + colors
                .face_resolutions()
                .iter()
                .map(|r| u64::from(meshcolors::lattice::interior_count(r.segments())))
                .sum::<u64>();
        assert_eq!(colors.sample_count(), expected, "round {round}");
        assert!(colors.garbage_samples() <= 4096 || colors.garbage_samples() <= colors.sample_count());
        for e in 0..colors.mesh().edge_count() {
            let min = colors.mesh().edge_uses(e).iter().map(|u| colors.face_resolution(u.face as usize)).min().unwrap();
            assert_eq!(colors.edge_resolution(e), min);
        }
    }
    let mut rng2 = Rng::new(3);
    for f in 0..n as usize {
        let c = colors.eval(f, rng2.bary(), Filter::Linear).unwrap();
        assert!(c.is_finite());
    }
}
