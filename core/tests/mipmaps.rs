//! Mipmaps: level structure, the hat filter's weights, constants stay constant on any mesh,
//! and linear fields stay exactly linear on a planar regular grid.

mod support;

use meshcolors::lattice::lattice_points;
use std::sync::Arc;

use meshcolors::{
    Barycentric, ColorStorage, Filter, LinearRgba, MeshColors, MipChain, Resolution, Rgba16, Rgba64F, VertexRule,
    procedural,
};
use support::{Rng, bary_position, random_colors, sample_position, test_mesh};

#[test]
fn levels_halve_down_to_vertex_colors() {
    let mut rng = Rng::new(5);
    let colors: MeshColors<Rgba16> = random_colors(&mut rng, procedural::icosphere(1), 5);
    let top = colors.face_resolutions().iter().max().unwrap().log2() as usize;
    let chain = MipChain::new(colors).unwrap();
    assert_eq!(chain.level_count(), top + 1);
    for (l, level) in chain.levels().iter().enumerate() {
        for f in 0..level.mesh().face_count() {
            assert_eq!(level.face_resolution(f), chain.base().face_resolution(f).at_level(l));
        }
    }
    let last = chain.levels().last().unwrap();
    assert!(last.face_resolutions().iter().all(|&r| r == Resolution::ONE));
    assert_eq!(last.sample_count(), last.mesh().vertex_count() as u64);
    assert!(chain.level(top + 1).is_err());
}

#[test]
fn constant_fields_stay_constant_at_every_level_on_any_mesh() {
    let mut rng = Rng::new(6);
    let c = LinearRgba::new(0.3, 0.6, 0.9, 1.0);
    for kind in 0..5 {
        let mesh = test_mesh(kind, &mut rng);
        let res = support::random_resolutions(&mut rng, &mesh, 5);
        let mesh = Arc::new(mesh);
        let chain =
            MipChain::new(MeshColors::<Rgba16>::with_resolutions(mesh.clone(), res.clone(), c).unwrap()).unwrap();
        let stored = Rgba16::from_linear(c);
        for level in chain.levels() {
            level.for_each_key(|k| assert_eq!(Rgba16::from_linear(level.get(k).unwrap()), stored, "{k:?}"));
        }
        let chain = MipChain::new(MeshColors::<Rgba64F>::with_resolutions(mesh, res, c).unwrap()).unwrap();
        for level in chain.levels() {
            level.for_each_key(|k| assert!(level.get(k).unwrap().max_abs_diff(c) < 1e-14, "{k:?}"));
        }
    }
}

#[test]
fn linear_fields_stay_exactly_linear_on_a_planar_regular_grid() {
    let field = |p: meshcolors::DVec3| LinearRgba::new(0.1 + 0.5 * p.x - 0.3 * p.y, 2.0 - p.y, 0.25 * p.x, -p.x - p.y);
    let mesh = Arc::new(procedural::grid(6, 5, 0.5));
    // Boundary corners are fixed, straight boundary vertices use the 1D rule, the rest are smooth.
    let rules: Vec<VertexRule> = (0..mesh.vertex_count()).map(|v| VertexRule::classify(&mesh, v)).collect();
    assert_eq!(rules.iter().filter(|r| **r == VertexRule::Fixed).count(), 4);
    assert_eq!(rules.iter().filter(|r| matches!(r, VertexRule::Boundary(_))).count(), 2 * (6 - 1) + 2 * (5 - 1));
    for log2 in [3u8, 5] {
        let mut base =
            MeshColors::<Rgba64F>::new(mesh.clone(), Resolution::from_log2(log2).unwrap(), LinearRgba::ZERO).unwrap();
        base.fill_with(field).expect("a finite field");
        let chain = MipChain::new(base).unwrap();
        assert_eq!(chain.level_count(), log2 as usize + 1);
        let mut rng = Rng::new(8);
        for level in chain.levels() {
            level.for_each_key(|k| {
                let expected = field(sample_position(level, k));
                assert!(
                    level.get(k).unwrap().max_abs_diff(expected) < 1e-12,
                    "{k:?}: {:?} vs {expected:?}",
                    level.get(k)
                );
            });
            for f in 0..mesh.face_count() {
                let bary = rng.bary();
                let got = level.eval(f, bary, Filter::Linear).unwrap();
                assert!(got.max_abs_diff(field(bary_position(&mesh, f, bary))) < 1e-12);
            }
        }
    }
}

#[test]
fn interior_weights_are_the_lattice_hat() {
    // One face at R = 16 on its own; a unit impulse at an interior lattice point.
    let mesh = Arc::new(
        meshcolors::Mesh::new(
            vec![meshcolors::DVec3::ZERO, meshcolors::DVec3::X, meshcolors::DVec3::Y],
            vec![[0, 1, 2]],
        )
        .unwrap(),
    );
    let r = 16;
    let impulse = |a: u32, b: u32| {
        let mut c =
            MeshColors::<Rgba64F>::new(mesh.clone(), Resolution::from_segments(r).unwrap(), LinearRgba::ZERO).unwrap();
        c.set_lattice(0, a, b, LinearRgba::new(1.0, 1.0, 1.0, 1.0)).unwrap();
        MipChain::new(c).unwrap()
    };
    let red = |chain: &MipChain<Rgba64F>, a: u32, b: u32| chain.level(1).unwrap().lattice_value(0, a, b).0[0];
    // At an even point: the coarse sample there gets 2/8, no other coarse sample sees it.
    let chain = impulse(6, 4);
    assert_eq!(red(&chain, 3, 2), 0.25);
    assert_eq!(red(&chain, 4, 2), 0.0);
    assert_eq!(red(&chain, 3, 3), 0.0);
    // At an odd point between two coarse samples: each of them gets 1/8.
    let chain = impulse(7, 4);
    assert_eq!(red(&chain, 3, 2), 0.125);
    assert_eq!(red(&chain, 4, 2), 0.125);
    assert_eq!(red(&chain, 3, 3), 0.0);
    // Along the anti-diagonal direction (1, -1).
    let chain = impulse(7, 3);
    assert_eq!(red(&chain, 4, 1), 0.125);
    assert_eq!(red(&chain, 3, 2), 0.125);
    assert_eq!(red(&chain, 3, 1), 0.0);
    // Every fine sample, even or odd, gives the coarse level a total weight of 1/4 (2/8 to one
    // coarse sample, or 1/8 to each of two): with 4x fewer samples, the mean is preserved.
    for (a, b) in [(8, 4), (7, 4), (7, 3), (6, 5)] {
        let chain = impulse(a, b);
        let level1 = chain.level(1).unwrap();
        let mut total = 0.0;
        level1.for_each_key(|k| total += level1.get(k).unwrap().0[0]);
        assert_eq!(total, 0.25, "impulse at ({a}, {b})");
    }
}

#[test]
fn trilinear_is_the_lerp_of_two_levels() {
    let mut rng = Rng::new(9);
    let chain = MipChain::new(random_colors::<Rgba16>(&mut rng, procedural::torus(6, 4, 1.0, 0.3), 4)).unwrap();
    for f in 0..chain.base().mesh().face_count() {
        let bary: Barycentric = rng.bary();
        let level = rng.f64() * (chain.level_count() - 1) as f64;
        let lo = level.floor() as usize;
        let a = chain.eval(lo, f, bary, Filter::Linear).unwrap();
        let b = chain.eval((lo + 1).min(chain.level_count() - 1), f, bary, Filter::Linear).unwrap();
        let got = chain.eval_trilinear(level, f, bary, Filter::Linear).unwrap();
        assert!(got.max_abs_diff(a.lerp(b, level - level.floor())) < 1e-15);
        // Out-of-range levels clamp; NaN means level 0.
        assert_eq!(
            chain.eval_trilinear(-3.0, f, bary, Filter::Linear).unwrap(),
            chain.eval(0, f, bary, Filter::Linear).unwrap()
        );
        assert_eq!(
            chain.eval_trilinear(f64::NAN, f, bary, Filter::Linear).unwrap(),
            chain.eval(0, f, bary, Filter::Linear).unwrap()
        );
        let top = chain.level_count() - 1;
        assert_eq!(
            chain.eval_trilinear(1e9, f, bary, Filter::Linear).unwrap(),
            chain.eval(top, f, bary, Filter::Linear).unwrap()
        );
    }
}

#[test]
fn incremental_update_equals_a_full_rebuild() {
    let mut rng = Rng::new(21);
    for kind in 0..5 {
        let colors: MeshColors<Rgba16> = support::random_test_colors(&mut rng, kind, 4);
        let mut chain = MipChain::new(colors).unwrap();
        for _ in 0..5 {
            // Change a few random samples of every kind, then report the faces that see them.
            let mesh = chain.base().mesh().clone();
            let before = chain.clone();
            let mut keys = Vec::new();
            chain.base().for_each_key(|k| keys.push(k));
            let (mut vs, mut es, mut fs) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..6 {
                let key = keys[rng.below(keys.len() as u64) as usize];
                chain.base_mut().set(key, rng.color()).unwrap();
                match key {
                    meshcolors::SampleKey::Vertex(v) => vs.push(v),
                    meshcolors::SampleKey::Edge { edge, .. } => es.push(edge),
                    meshcolors::SampleKey::Face { face, .. } => fs.push(face),
                }
            }
            let dirty = meshcolors::faces_seeing(&mesh, &vs, &es, &fs);
            let per_level = chain.update(&dirty).unwrap();
            assert_eq!(per_level.len(), chain.level_count());
            let fresh = MipChain::new(chain.base().clone()).unwrap();
            for (l, (a, b)) in chain.levels().iter().zip(fresh.levels()).enumerate() {
                assert_eq!(a.vertex_samples(), b.vertex_samples(), "level {l}");
                for e in 0..mesh.edge_count() {
                    assert_eq!(a.edge_samples(e), b.edge_samples(e), "level {l} edge {e}");
                }
                for f in 0..mesh.face_count() {
                    if a.face_samples(f) != b.face_samples(f) {
                        panic!("level {l} face {f} differs");
                    }
                }
                // Faces outside the reported set really did not change at this level.
                for f in 0..mesh.face_count() {
                    if per_level[l].binary_search(&(f as u32)).is_err() {
                        let r = a.face_resolution(f).segments();
                        for (aa, bb) in lattice_points(r) {
                            let old = before.level(l).unwrap().lattice_value(f, aa, bb);
                            assert_eq!(a.lattice_value(f, aa, bb), old, "level {l} face {f} changed unreported");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn incremental_update_after_resolution_changes_equals_a_full_rebuild() {
    let mut rng = Rng::new(31);
    for kind in 0..5 {
        let colors: MeshColors<Rgba16> = support::random_test_colors(&mut rng, kind, 4);
        let mut chain = MipChain::new(colors).unwrap();
        for round in 0..6 {
            let mesh = chain.base().mesh().clone();
            let n = mesh.face_count() as u64;
            // Change some resolutions (keeping the top class, so the level count stays) and paint a bit.
            let top = chain.base().face_resolutions().iter().max().copied().unwrap();
            let targets: Vec<(usize, Resolution)> = (0..1 + n / 10)
                .map(|_| {
                    (rng.below(n) as usize, Resolution::from_log2(rng.below(u64::from(top.log2()) + 1) as u8).unwrap())
                })
                .collect();
            chain.base_mut().set_resolutions(&targets).unwrap();
            let changed: Vec<u32> = targets.iter().map(|&(f, _)| f as u32).collect();
            let dirty = meshcolors::faces_seeing_resolution_change(&mesh, &changed);
            if chain.base().face_resolutions().iter().max().copied().unwrap() != top {
                continue;
            }
            chain.update(&dirty).unwrap();
            let fresh = MipChain::new(chain.base().clone()).unwrap();
            assert_eq!(chain.level_count(), fresh.level_count());
            for (l, (a, b)) in chain.levels().iter().zip(fresh.levels()).enumerate() {
                assert_eq!(a.face_resolutions(), b.face_resolutions(), "mesh {kind} round {round} level {l}");
                assert_eq!(a.edge_resolutions(), b.edge_resolutions(), "mesh {kind} round {round} level {l}");
                assert_eq!(a.vertex_samples(), b.vertex_samples(), "mesh {kind} round {round} level {l}");
                for e in 0..mesh.edge_count() {
                    assert_eq!(a.edge_samples(e), b.edge_samples(e), "mesh {kind} round {round} level {l} edge {e}");
                }
                for f in 0..mesh.face_count() {
                    assert_eq!(a.face_samples(f), b.face_samples(f), "mesh {kind} round {round} level {l} face {f}");
                }
            }
        }
    }
}

#[test]
fn levels_are_added_and_dropped_incrementally_and_equal_a_full_rebuild() {
    let mut rng = Rng::new(77);
    for kind in 0..5 {
        let colors: MeshColors<Rgba16> = support::random_test_colors(&mut rng, kind, 1);
        let mut chain = MipChain::new(colors).unwrap();
        let mut seen_levels = std::collections::BTreeSet::new();
        for round in 0..10 {
            let mesh = chain.base().mesh().clone();
            let n = mesh.face_count() as u64;
            // Up and down across classes 0..=5: the finest class rises and falls.
            let top = if round % 3 == 2 { 0 } else { rng.below(6) as u8 };
            let targets: Vec<(usize, Resolution)> = if top == 0 {
                (0..mesh.face_count()).map(|f| (f, Resolution::ONE)).collect()
            } else {
                (0..1 + n / 8)
                    .map(|_| {
                        (rng.below(n) as usize, Resolution::from_log2(rng.below(u64::from(top) + 1) as u8).unwrap())
                    })
                    .collect()
            };
            chain.base_mut().set_resolutions(&targets).unwrap();
            let changed: Vec<u32> = targets.iter().map(|&(f, _)| f as u32).collect();
            let per_level = chain.update(&meshcolors::faces_seeing_resolution_change(&mesh, &changed)).unwrap();
            assert_eq!(per_level.len(), chain.level_count());
            seen_levels.insert(chain.level_count());
            let fresh = MipChain::new(chain.base().clone()).unwrap();
            assert_eq!(chain.level_count(), fresh.level_count(), "mesh {kind} round {round}");
            for (l, (a, b)) in chain.levels().iter().zip(fresh.levels()).enumerate() {
                assert_eq!(a.face_resolutions(), b.face_resolutions(), "mesh {kind} round {round} level {l}");
                assert_eq!(a.vertex_samples(), b.vertex_samples(), "mesh {kind} round {round} level {l}");
                for e in 0..mesh.edge_count() {
                    assert_eq!(a.edge_samples(e), b.edge_samples(e), "mesh {kind} round {round} level {l} edge {e}");
                }
                for f in 0..mesh.face_count() {
                    assert_eq!(a.face_samples(f), b.face_samples(f), "mesh {kind} round {round} level {l} face {f}");
                }
            }
        }
        assert!(seen_levels.len() >= 3, "mesh {kind}: levels {seen_levels:?}");
    }
}

#[test]
fn the_memory_report_counts_the_coarse_levels_and_the_vertex_rules() {
    let mut rng = Rng::new(12);
    let chain = MipChain::new(random_colors::<Rgba16>(&mut rng, procedural::icosphere(2), 4)).unwrap();
    let levels: u64 = chain.levels()[1..].iter().map(MeshColors::heap_bytes).sum();
    let stored: u64 = chain.levels()[1..].iter().map(|l| l.sample_count() * size_of::<Rgba16>() as u64).sum();
    assert!(levels >= stored, "{levels} < {stored}");
    // One filter rule per vertex, on top of the levels.
    let rules = (chain.base().mesh().vertex_count() * size_of::<VertexRule>()) as u64;
    assert!(chain.coarse_heap_bytes() >= levels + rules, "{} < {levels} + {rules}", chain.coarse_heap_bytes());
}
