//! Stress at scale: a million random triangles (with degenerate and extreme ones) through
//! picking, evaluation, mip generation and atlas sampling; repeated refine/coarsen cycles
//! that must not drift.
#![expect(clippy::print_stderr, reason = "stress tests report their measured figures")]

mod support;

use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat, WeightPrecision};
use meshcolors::paint::{Bvh, Ray};
use meshcolors::{DVec3, Filter, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};
use support::Rng;

const TRIANGLES: usize = 1_000_000;

/// `TRIANGLES` disjoint triangles: most ordinary, and every 10th degenerate or extreme (a
/// sliver of height 1e-12, three collinear points, three coincident points, a 1e9 : 1 needle,
/// a triangle 1e6 units away, one of size 1e-9).
fn random_soup(rng: &mut Rng) -> Mesh {
    let mut positions = Vec::with_capacity(TRIANGLES * 3);
    let mut faces = Vec::with_capacity(TRIANGLES);
    for i in 0..TRIANGLES {
        let c = DVec3::new(rng.f64(), rng.f64(), rng.f64()) * 100.0;
        let mut r = || DVec3::new(rng.f64() - 0.5, rng.f64() - 0.5, rng.f64() - 0.5);
        let tri = match (i % 10, i / 10 % 6) {
            (0, 0) => [c, c + DVec3::X, c + DVec3::new(0.5, 1e-12, 0.0)],
            (0, 1) => [c, c + DVec3::X, c + DVec3::X * 2.0],
            (0, 2) => [c, c, c],
            (0, 3) => [c, c + DVec3::X * 1e9, c + DVec3::Y],
            (0, 4) => {
                let far = c + DVec3::splat(1e6);
                [far, far + r(), far + r()]
            }
            (0, _) => [c, c + r() * 1e-9, c + r() * 1e-9],
            _ => [c + r(), c + r(), c + r()],
        };
        let base = u32::try_from(positions.len()).unwrap();
        positions.extend(tri);
        faces.push([base, base + 1, base + 2]);
    }
    Mesh::new(positions, faces).unwrap()
}

fn finite(c: LinearRgba) -> bool {
    c.0.iter().all(|x| x.is_finite())
}

#[test]
fn a_million_random_triangles_through_every_stage() {
    let t = std::time::Instant::now();
    let mut rng = Rng::new(0x5eed_0001);
    let mesh = Arc::new(random_soup(&mut rng));
    // Resolutions 1, 2 and 4 in turn; random colors.
    let res: Vec<Resolution> = (0..TRIANGLES).map(|f| Resolution::from_log2((f % 3) as u8).unwrap()).collect();
    let mut colors = MeshColors::<Rgba16>::with_resolutions(mesh.clone(), res, LinearRgba::ZERO).unwrap();
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in keys {
        colors.set(k, rng.color()).unwrap();
    }
    // Evaluation: every face at a random point, both filters, finite and within [0, 1].
    for f in 0..TRIANGLES {
        let b = rng.bary();
        for filter in [Filter::Nearest, Filter::Linear] {
            let c = colors.eval(f, b, filter).unwrap();
            assert!(finite(c) && c.0.iter().all(|x| (-1e-12..=1.0 + 1e-12).contains(x)), "face {f}: {c:?}");
        }
    }
    // Mip generation.
    let chain = MipChain::new(colors.clone()).unwrap();
    assert_eq!(chain.level_count(), 3);
    for level in chain.levels() {
        level.for_each_key(|k| assert!(finite(level.get(k).unwrap())));
    }
    // Atlas: built, and its CPU sampler agrees with the atlas-bilinear reference of the
    // face's frame at random points (float texels: to 1e-6).
    let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba32Float).unwrap();
    let mut worst = 0.0f64;
    for _ in 0..200_000 {
        let f = rng.below(TRIANGLES as u64) as usize;
        let b = rng.bary();
        let got = atlas.sample_face(f, b, 0, WeightPrecision::Exact);
        let frame = atlas.layout().face(f).frame;
        let want = colors.eval(f, b, Filter::AtlasBilinear(frame)).unwrap();
        assert!(finite(got), "face {f}");
        worst = worst.max(got.max_abs_diff(want));
    }
    assert!(worst < 1e-6, "atlas sampler vs reference: {worst}");
    // Picking: rays at random faces' centroids hit a face at the same distance (a coincident
    // or overlapping face may win), with valid barycentrics; rays into empty space miss.
    let bvh = Bvh::new(&mesh);
    let mut hits = 0;
    for _ in 0..20_000 {
        let f = rng.below(TRIANGLES as u64) as usize;
        let [p0, p1, p2] = mesh.face_positions(f);
        let n = (p1 - p0).cross(p2 - p0);
        if n.length() < 1e-6 || (p1 - p0).length() > 10.0 || p0.length() > 1e4 {
            continue; // degenerate or extreme: no well-defined ray from its normal
        }
        let target = (p0 + p1 + p2) / 3.0;
        let dir = n.normalize();
        let ray = Ray { origin: target + dir * 1e-3, direction: -dir };
        let hit = bvh.intersect(&mesh, &ray).expect("a ray at a face's centroid hits something");
        let w = hit.bary.weights();
        assert!(w.iter().all(|x| (-1e-9..=1.0 + 1e-9).contains(x)), "{w:?}");
        assert!(hit.t.is_finite() && hit.t <= 1e-3 + 1e-9, "t {}", hit.t);
        hits += 1;
    }
    assert!(hits > 15_000, "{hits}");
    let miss = Ray { origin: DVec3::new(-1e3, -1e3, -1e3), direction: DVec3::new(-1.0, 0.0, 0.0) };
    assert!(bvh.intersect(&mesh, &miss).is_none());
    eprintln!(
        "1e6 triangles: eval, mips, atlas ({} x {} x {} pages), 200k atlas samples (worst {worst:.2e}), {hits} picks in {:.1} s",
        atlas.layout().level_size(0)[0],
        atlas.layout().level_size(0)[1],
        atlas.layout().page_count(),
        t.elapsed().as_secs_f64()
    );
}

/// The largest channel difference between two mesh colors of the same resolutions.
fn max_difference(a: &MeshColors<Rgba16>, b: &MeshColors<Rgba16>) -> f64 {
    let mut worst = 0.0f64;
    a.for_each_key(|k| worst = worst.max(a.get(k).unwrap().max_abs_diff(b.get(k).unwrap())));
    worst
}

#[test]
fn a_thousand_refine_coarsen_cycles_do_not_drift() {
    let mesh = Arc::new(meshcolors::procedural::icosphere(2));
    let faces = mesh.face_count();
    let r4 = Resolution::from_segments(4).unwrap();
    let r8 = Resolution::from_segments(8).unwrap();
    let r2 = Resolution::from_segments(2).unwrap();
    let mut colors = MeshColors::<Rgba16>::new(mesh, r4, LinearRgba::ZERO).unwrap();
    let mut rng = Rng::new(7);
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in &keys {
        colors.set(*k, rng.color()).unwrap();
    }
    let original = colors.clone();
    let all = |r: Resolution| (0..faces).map(|f| (f, r)).collect::<Vec<_>>();
    // `n` round trips: first to resolutions `there`, then back to `back`.
    let cycle =
        |colors: &mut MeshColors<Rgba16>, there: &[(usize, Resolution)], back: &[(usize, Resolution)], n: usize| {
            for _ in 0..n {
                colors.set_resolutions(there).unwrap();
                colors.set_resolutions(back).unwrap();
            }
        };
    // Refine to 8 and back to 4, 1000 times: the R = 4 lattice is a subset of R = 8's, so
    // nothing may change at all.
    cycle(&mut colors, &all(r8), &all(r4), 1000);
    let drift = max_difference(&original, &colors);
    eprintln!("1000 refine/coarsen cycles 4 -> 8 -> 4: max drift {drift:.3e}");
    assert_eq!(drift, 0.0);
    // Coarsen to 2 and refine to 4: the first cycle loses detail (by design); after it the
    // cycle is a projection and 1000 more cycles stay within one Rgba16 step of it.
    cycle(&mut colors, &all(r2), &all(r4), 1);
    let after_one = colors.clone();
    cycle(&mut colors, &all(r2), &all(r4), 1000);
    let drift = max_difference(&after_one, &colors);
    eprintln!("1000 more cycles 4 -> 2 -> 4 after the first: max drift {drift:.3e}");
    assert!(drift <= 1.0 / 65535.0 + 1e-12, "drift {drift}");
    // Also through a mixed state: half the faces refined at a time (edges between R = 4 and
    // R = 8 faces take the coarser side's samples).
    let mixed = |r: Resolution| (0..faces).filter(|f| f % 2 == 0).map(|f| (f, r)).collect::<Vec<_>>();
    let before = colors.clone();
    cycle(&mut colors, &mixed(r8), &mixed(r4), 1000);
    let drift = max_difference(&before, &colors);
    eprintln!("1000 cycles on every other face 4 -> 8 -> 4: max drift {drift:.3e}");
    assert_eq!(drift, 0.0);
}
