//! Lowering resolutions (`core/src/lowering.rs`): the stored range is never left, the mean
//! of the field (its surface integral, taken from the geometry) is kept up to the storage's
//! rounding, and the unlimited lifting, which the limiter replaces, does leave the range on
//! the same paint (so these checks can fail).

mod support;

use meshcolors::{
    ColorStorage, LinearRgba, LoweringFilter, MeshColors, Resolution, Rgba16, Rgba32F, Rgba64F, SampleKey,
};
use support::{Rng, contrast_color, surface_area, surface_integral};

/// Mesh colors on test mesh `kind` with random resolutions up to `2^max_log2` and a
/// high-contrast random color (every channel 0 or 1) in every sample.
fn contrast_colors<S: ColorStorage>(rng: &mut Rng, kind: u32, max_log2: u8) -> MeshColors<S> {
    let mut colors: MeshColors<S> = support::random_test_colors(rng, kind, max_log2);
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in keys {
        colors.set(k, contrast_color(rng)).unwrap();
    }
    colors
}

/// The smallest and largest stored channel value.
fn stored_range<S: ColorStorage>(colors: &MeshColors<S>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    colors.for_each_key(|k| {
        for c in colors.get(k).unwrap().0 {
            lo = lo.min(c);
            hi = hi.max(c);
        }
    });
    (lo, hi)
}

/// Some faces to halve: every face, or a random third.
fn batches(rng: &mut Rng, faces: usize) -> [Vec<usize>; 2] {
    [(0..faces).collect(), (0..faces).filter(|_| rng.below(3) == 0).collect()]
}

#[test]
fn halving_high_contrast_paint_stays_in_range() {
    let mut rng = Rng::new(41);
    let mut lifting_left_range = false;
    for kind in 0..5 {
        // Float storage holds whatever the filter computes, so nothing is clipped for us.
        let colors: MeshColors<Rgba32F> = contrast_colors(&mut rng, kind, 4);
        for batch in batches(&mut rng, colors.mesh().face_count()) {
            let mut limited = colors.clone();
            limited.halve_faces(&batch).unwrap();
            let (lo, hi) = stored_range(&limited);
            assert!(lo >= 0.0 && hi <= 1.0, "mesh {kind}: the default filter gave [{lo}, {hi}]");
            for filter in [LoweringFilter::LimitedLifting, LoweringFilter::Hat] {
                let mut other = colors.clone();
                other.halve_faces_with(&batch, filter).unwrap();
                let (lo, hi) = stored_range(&other);
                assert!(lo >= 0.0 && hi <= 1.0, "mesh {kind}: {filter:?} gave [{lo}, {hi}]");
            }
            let mut lifting = colors.clone();
            lifting.halve_faces_with(&batch, LoweringFilter::Lifting).unwrap();
            let (lo, hi) = stored_range(&lifting);
            lifting_left_range |= lo < -0.01 || hi > 1.01;
        }
    }
    assert!(lifting_left_range, "the unlimited lifting stayed in range: this paint does not test the limiter");
}

#[test]
fn halving_keeps_the_mean_up_to_the_storage_rounding() {
    let mut rng = Rng::new(42);
    let mut worst_limited = 0.0f64;
    let mut worst_clipped_lifting = 0.0f64;
    for kind in 0..5 {
        let colors: MeshColors<Rgba16> = contrast_colors(&mut rng, kind, 4);
        let area = surface_area(colors.mesh());
        let mean = |c: &MeshColors<Rgba16>| surface_integral(c) * (1.0 / area);
        let before = mean(&colors);
        for batch in batches(&mut rng, colors.mesh().face_count()) {
            let mut limited = colors.clone();
            limited.halve_faces(&batch).unwrap();
            let drift = mean(&limited).max_abs_diff(before);
            // Every stored sample rounds by at most half a step of 1/65535, so the mean
            // (a weighted average of samples) by at most as much; 1e-9 for the f64 sums.
            assert!(drift <= 0.5 / 65535.0 + 1e-9, "mesh {kind}: the mean moved by {drift:.3e}");
            worst_limited = worst_limited.max(drift);
            let mut lifting = colors.clone();
            lifting.halve_faces_with(&batch, LoweringFilter::Lifting).unwrap();
            worst_clipped_lifting = worst_clipped_lifting.max(mean(&lifting).max_abs_diff(before));
        }
    }
    eprintln!(
        "mean moved by {worst_limited:.2e} (limited lifting), {worst_clipped_lifting:.2e} (lifting, clipped by Rgba16)"
    );
    assert!(worst_clipped_lifting > 4.0 / 65535.0, "clipping the lifting kept the mean: the check cannot fail");
}

/// The largest channel difference after doubling every face and halving it again, and where.
fn raise_and_lower<S: ColorStorage>(colors: &MeshColors<S>) -> (f64, Option<SampleKey>) {
    let all: Vec<usize> = (0..colors.mesh().face_count()).collect();
    let mut cycled = colors.clone();
    cycled.double_faces(&all).unwrap();
    cycled.halve_faces(&all).unwrap();
    let mut diff = (0.0f64, None);
    colors.for_each_key(|k| {
        let d = colors.get(k).unwrap().max_abs_diff(cycled.get(k).unwrap());
        if d > diff.0 {
            diff = (d, Some(k));
        }
    });
    diff
}

#[test]
fn halving_keeps_constants_and_what_a_raise_made() {
    let mut rng = Rng::new(43);
    for kind in 0..5 {
        let colors: MeshColors<Rgba16> = contrast_colors(&mut rng, kind, 3);
        let all: Vec<usize> = (0..colors.mesh().face_count()).collect();
        for filter in [LoweringFilter::LimitedLifting, LoweringFilter::Lifting, LoweringFilter::Hat] {
            let mut constant = colors.clone();
            constant.fill_with(|_| LinearRgba::new(0.25, 0.5, 0.75, 1.0)).expect("a finite field");
            constant.halve_faces_with(&all, filter).unwrap();
            constant.for_each_key(|k| {
                assert!(constant.get(k).unwrap().max_abs_diff(LinearRgba::new(0.25, 0.5, 0.75, 1.0)) < 2e-5);
            });
        }
        // A raise adds no detail: the default filter gives back the samples (the hat would
        // not): in f64 storage to rounding, in Rgba16 to one step (the raise rounds the values
        // it interpolates, and high-contrast paint puts them on half steps).
        let wide: MeshColors<Rgba64F> = colors.convert();
        for (name, step, diff) in
            [("Rgba64F", 1e-12, raise_and_lower(&wide)), ("Rgba16", 1.0 / 65535.0, raise_and_lower(&colors))]
        {
            assert!(diff.0 <= step + 1e-12, "mesh {kind} in {name}: halving what a doubling made moved {diff:?}");
        }
        let mut hat = colors.clone();
        hat.double_faces(&all).unwrap();
        hat.halve_faces_with(&all, LoweringFilter::Hat).unwrap();
        let mut moved = 0.0f64;
        colors.for_each_key(|k| moved = moved.max(colors.get(k).unwrap().max_abs_diff(hat.get(k).unwrap())));
        assert!(moved > 0.01, "mesh {kind}: the hat kept a raised field ({moved}), so the check above proves little");
    }
}

#[test]
fn lowering_one_face_changes_only_what_its_neighbours_share() {
    // Samples of faces that share no vertex with the lowered face are untouched.
    let mut rng = Rng::new(44);
    let colors: MeshColors<Rgba16> = contrast_colors(&mut rng, 4, 3);
    let mesh = colors.mesh().clone();
    let f =
        (0..mesh.face_count()).find(|&f| colors.face_resolution(f) >= Resolution::from_segments(4).unwrap()).unwrap();
    let mut lowered = colors.clone();
    lowered.halve_faces(&[f]).unwrap();
    let corners = mesh.faces()[f];
    for g in 0..mesh.face_count() {
        if g == f || mesh.faces()[g].iter().any(|v| corners.contains(v)) {
            continue;
        }
        assert_eq!(lowered.face_samples(g), colors.face_samples(g), "face {g}");
    }
    for v in 0..mesh.vertex_count() {
        if !corners.contains(&(v as u32)) {
            assert_eq!(lowered.vertex_samples()[v], colors.vertex_samples()[v], "vertex {v}");
        }
    }
}
