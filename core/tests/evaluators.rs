//! The reference evaluators: exact at lattice points, linear reproduces linear fields, and
//! atlas bilinear differs from linear by exactly `s t D` (`(1-s)(1-t) D` on the upper
//! triangle), hence by at most `|D| / 4` per cell.

mod support;

use meshcolors::lattice::lattice_points;
use meshcolors::{AtlasFrame, Barycentric, Filter, LinearRgba, MeshColors, Rgba16, Rgba64F, diagonal_local_edge};
use support::{Rng, bary_position, random_colors, random_test_colors};

/// Every valid atlas frame of `face`: three extrapolated corners, plus the paired frame of
/// each manifold edge shared with a face of the same resolution.
fn frames<S: meshcolors::ColorStorage>(colors: &MeshColors<S>, face: usize) -> Vec<AtlasFrame> {
    let mut out: Vec<AtlasFrame> = (0..3).map(|corner| AtlasFrame { corner, partner: None }).collect();
    let mesh = colors.mesh();
    for corner in 0..3u8 {
        let edge = mesh.face_edges(face)[diagonal_local_edge(corner)] as usize;
        let uses = mesh.edge_uses(edge);
        if uses.len() == 2 {
            let other = if uses[0].face as usize == face { uses[1].face } else { uses[0].face };
            if other as usize != face && colors.face_resolution(other as usize) == colors.face_resolution(face) {
                out.push(AtlasFrame { corner, partner: Some(other) });
            }
        }
    }
    out
}

#[test]
fn every_filter_returns_the_stored_value_at_lattice_points() {
    let mut rng = Rng::new(1);
    for kind in 0..5 {
        let colors: MeshColors<Rgba16> = random_test_colors(&mut rng, kind, 4);
        for f in 0..colors.mesh().face_count().min(300) {
            let r = colors.face_resolution(f).segments();
            let frames = frames(&colors, f);
            for (a, b) in lattice_points(r) {
                let expected = colors.lattice_value(f, a, b);
                let bary = Barycentric::from_lattice(r, a, b);
                let mut filters = vec![Filter::Nearest, Filter::Linear];
                filters.extend(frames.iter().map(|&fr| Filter::AtlasBilinear(fr)));
                for filter in filters {
                    let got = colors.eval(f, bary, filter).unwrap();
                    assert!(
                        got.max_abs_diff(expected) < 1e-12,
                        "face {f} ({a},{b}) {filter:?}: {got:?} vs {expected:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn linear_and_unpaired_bilinear_reproduce_linear_fields_exactly() {
    let mut rng = Rng::new(2);
    let field = |p: meshcolors::DVec3| {
        LinearRgba::new(
            0.2 + 0.3 * p.x - 0.1 * p.y,
            -0.4 * p.z + 0.7,
            0.05 * p.x + 0.9 * p.y + 0.2 * p.z,
            1.0 - 0.25 * p.y,
        )
    };
    for kind in 0..5 {
        let mut colors: MeshColors<Rgba64F> = random_test_colors(&mut rng, kind, 5);
        colors.fill_with(field).expect("a finite field");
        let mesh = colors.mesh().clone();
        for f in 0..mesh.face_count() {
            for _ in 0..4 {
                let bary = rng.bary();
                let expected = field(bary_position(&mesh, f, bary));
                let linear = colors.eval(f, bary, Filter::Linear).unwrap();
                assert!(linear.max_abs_diff(expected) < 1e-12, "linear: {linear:?} vs {expected:?}");
                for corner in 0..3 {
                    let frame = AtlasFrame { corner, partner: None };
                    let bil = colors.eval(f, bary, Filter::AtlasBilinear(frame)).unwrap();
                    assert!(bil.max_abs_diff(expected) < 1e-12, "bilinear: {bil:?} vs {expected:?}");
                }
            }
        }
    }
}

#[test]
fn atlas_bilinear_minus_linear_is_s_t_d_and_bounded_by_a_quarter_of_d() {
    let mut rng = Rng::new(3);
    let mut worst_ratio = 0.0f64;
    for kind in 0..5 {
        let colors: MeshColors<Rgba16> = random_test_colors(&mut rng, kind, 4);
        for f in 0..colors.mesh().face_count().min(500) {
            for frame in frames(&colors, f) {
                for _ in 0..6 {
                    let bary = rng.bary();
                    let (cell, [c00, c10, c01, c11]) = colors.atlas_cell(f, bary, frame);
                    let d = c00 + c11 - c10 - c01;
                    let bil = colors.eval_atlas_bilinear(f, bary, frame);
                    let lin = colors.eval_linear(f, bary);
                    let weight = if cell.upper { (1.0 - cell.s) * (1.0 - cell.t) } else { cell.s * cell.t };
                    assert!(weight <= 0.25 + 1e-15);
                    for ch in 0..4 {
                        let diff = bil.0[ch] - lin.0[ch];
                        assert!(
                            (diff - weight * d.0[ch]).abs() < 1e-12,
                            "identity fails: {diff} vs {}",
                            weight * d.0[ch]
                        );
                        assert!(diff.abs() <= d.0[ch].abs() / 4.0 + 1e-12);
                        if d.0[ch].abs() > 1e-3 {
                            worst_ratio = worst_ratio.max(diff.abs() / d.0[ch].abs());
                        }
                    }
                    if frame.partner.is_none() && cell.a + cell.b + 1 == colors.face_resolution(f).segments() {
                        assert!(d.max_abs_diff(LinearRgba::ZERO) < 1e-12, "extrapolated texel makes D vanish");
                    }
                }
            }
        }
    }
    // The bound is reached in the limit: random points come within a few percent of it.
    assert!(worst_ratio > 0.2 && worst_ratio <= 0.25 + 1e-12, "worst |bil - lin| / |D| = {worst_ratio}");
}

#[test]
fn invalid_frames_and_barycentrics_are_errors() {
    let mut rng = Rng::new(4);
    let colors: MeshColors<Rgba16> = random_colors(&mut rng, support::bunny(), 2);
    let bad_corner = Filter::AtlasBilinear(AtlasFrame { corner: 3, partner: None });
    assert!(colors.eval(0, Barycentric::CENTROID, bad_corner).is_err());
    // A partner that does not share the diagonal.
    let far = Filter::AtlasBilinear(AtlasFrame { corner: 0, partner: Some(3000) });
    assert!(colors.eval(0, Barycentric::CENTROID, far).is_err());
    assert!(
        colors
            .eval(0, Barycentric::CENTROID, Filter::AtlasBilinear(AtlasFrame { corner: 0, partner: Some(0) }))
            .is_err()
    );
    assert!(colors.eval(999_999, Barycentric::CENTROID, Filter::Linear).is_err());
    assert!(Barycentric::new(f64::NAN, 0.5, 0.5).is_err());
    assert!(Barycentric::new(0.0, 0.0, 0.0).is_err());
    assert!(Barycentric::new(-1.0, -1.0, -1.0).is_err());
    assert!(Barycentric::new(f64::MAX, f64::MAX, f64::MAX).is_err());
    // Slightly outside the triangle: projected back in.
    let b = Barycentric::new(-1e-17, 0.5, 0.5).unwrap();
    assert_eq!(b.weights(), [0.0, 0.5, 0.5]);
}
