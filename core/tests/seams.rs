//! Seams: on random meshes with random per-face resolutions (and random resolution changes),
//! the color at random points of every shared edge, evaluated from each of its faces, agrees
//! to 1e-12 at every mip level, for the linear filter and for atlas bilinear (extrapolated
//! diagonals in any frame, and paired diagonals seen from both faces of the pair).

mod support;

use meshcolors::{
    AtlasFrame, Filter, LinearRgba, MeshColors, MipChain, Resolution, Rgba16, Rgba64F, diagonal_local_edge,
};
use proptest::prelude::*;
use support::{Rng, edge_bary, random_test_colors};

/// The edge's own function: linear interpolation of its samples at canonical parameter `t`.
fn edge_function<S: meshcolors::ColorStorage>(colors: &MeshColors<S>, edge: usize, t: f64) -> LinearRgba {
    let re = colors.edge_resolution(edge).segments();
    let x = t * f64::from(re);
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let i = (x.floor() as u32).min(re - 1);
    colors.edge_point_value(edge, i).lerp(colors.edge_point_value(edge, i + 1), x - f64::from(i))
}

fn check_level<S: meshcolors::ColorStorage>(colors: &MeshColors<S>, rng: &mut Rng) -> usize {
    let mesh = colors.mesh();
    let mut checks = 0;
    for e in 0..mesh.edge_count() {
        let uses = mesh.edge_uses(e);
        for _ in 0..3 {
            let t = rng.f64();
            let expected = edge_function(colors, e, t);
            for u in uses {
                let f = u.face as usize;
                let local_t = if mesh.is_forward(f, u.local_edge) { t } else { 1.0 - t };
                let bary = edge_bary(u.local_edge, local_t);
                let lin = colors.eval(f, bary, Filter::Linear).unwrap();
                assert!(lin.max_abs_diff(expected) < 1e-12, "edge {e} face {f}: linear {lin:?} vs edge {expected:?}");
                for corner in 0..3 {
                    let filter = Filter::AtlasBilinear(AtlasFrame { corner, partner: None });
                    let bil = colors.eval(f, bary, filter).unwrap();
                    assert!(
                        bil.max_abs_diff(expected) < 1e-12,
                        "edge {e} face {f} corner {corner}: {bil:?} vs {expected:?}"
                    );
                }
                checks += 4;
            }
            // A manifold edge between faces of equal resolution can be a shared diagonal: the
            // function along it is then bilinear across the pair, the same from both sides.
            if let [ua, ub] = uses {
                let (fa, fb) = (ua.face as usize, ub.face as usize);
                if fa != fb && colors.face_resolution(fa) == colors.face_resolution(fb) {
                    let value = |u: &meshcolors::EdgeUse, partner: u32| {
                        let f = u.face as usize;
                        let corner = (u.local_edge + 2) % 3;
                        assert_eq!(diagonal_local_edge(corner), u.local_edge as usize);
                        let local_t = if mesh.is_forward(f, u.local_edge) { t } else { 1.0 - t };
                        let frame = AtlasFrame { corner, partner: Some(partner) };
                        colors.eval(f, edge_bary(u.local_edge, local_t), Filter::AtlasBilinear(frame)).unwrap()
                    };
                    let (va, vb) = (value(ua, ub.face), value(ub, ua.face));
                    assert!(va.max_abs_diff(vb) < 1e-12, "paired diagonal {e}: {va:?} vs {vb:?}");
                    checks += 1;
                }
            }
        }
    }
    checks
}

fn check_all_levels<S: meshcolors::ColorStorage>(seed: u64, kind: u32, max_log2: u8, changes: u32) {
    let mut rng = Rng::new(seed);
    let mut colors: MeshColors<S> = random_test_colors(&mut rng, kind, max_log2);
    // Random resolution changes on random faces, so edges of every resolution mix appear.
    for _ in 0..changes {
        let n = colors.mesh().face_count() as u64;
        let faces: Vec<usize> = (0..1 + n / 8).map(|_| rng.below(n) as usize).collect();
        let targets: Vec<(usize, Resolution)> = faces
            .iter()
            .map(|&f| (f, Resolution::from_log2(rng.below(u64::from(max_log2) + 1) as u8).unwrap()))
            .collect();
        colors.set_resolutions(&targets).unwrap();
    }
    let chain = MipChain::new(colors).unwrap();
    let mut checks = 0;
    for level in chain.levels() {
        checks += check_level(level, &mut rng);
    }
    assert!(checks > 0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn shared_edges_are_seam_free_at_every_level(seed in any::<u64>(), kind in 0u32..4, max_log2 in 0u8..=5, changes in 0u32..3) {
        check_all_levels::<Rgba16>(seed, kind, max_log2, changes);
    }

    #[test]
    fn shared_edges_are_seam_free_in_f64_storage(seed in any::<u64>(), kind in 0u32..4, max_log2 in 0u8..=4, changes in 0u32..3) {
        check_all_levels::<Rgba64F>(seed, kind, max_log2, changes);
    }
}

#[test]
fn bunny_is_seam_free_at_every_level() {
    check_all_levels::<Rgba16>(11, 4, 4, 2);
}
