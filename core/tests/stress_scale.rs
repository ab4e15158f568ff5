//! Stress at scale: a million random triangles (with degenerate and extreme ones) through
//! picking, evaluation, mip generation and atlas sampling; repeated refine/coarsen cycles
//! that must not drift.
#![expect(clippy::print_stderr, reason = "stress tests report their measured figures")]

mod support;

use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat, WeightPrecision};
use meshcolors::paint::{Bvh, Ray, closest_point_on_triangle};
use meshcolors::{DVec3, Filter, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16, Rgba32F, Rgba64F};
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
    // Float storage keeps a NaN or an infinity that any stage computes (Rgba16 would store 0).
    let mut colors = MeshColors::<Rgba32F>::with_resolutions(mesh.clone(), res, LinearRgba::ZERO).unwrap();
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
    // Rays and neighbourhood queries aimed at the degenerate and extreme faces (every 10th:
    // slivers, collinear, coincident, needles, far, tiny), against testing every face.
    let mut degenerate_hits = 0;
    for _ in 0..240 {
        let f = (rng.below(TRIANGLES as u64 / 10) * 10) as usize;
        let [p0, p1, p2] = mesh.face_positions(f);
        let target = (p0 + p1 + p2) / 3.0;
        let dir = DVec3::new(0.3, 0.5, 1.0).normalize() * (0.5 + (p1 - p0).length().min(1e3));
        let ray = Ray { origin: target + dir, direction: -dir };
        let (got, want) = (bvh.intersect(&mesh, &ray), Bvh::intersect_brute_force(&mesh, &ray));
        match (got, want) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                assert!(a.t == b.t && a.face == b.face, "face {f}: hierarchy {a:?}, every face {b:?}");
                degenerate_hits += 1;
            }
            (a, b) => panic!("face {f}: hierarchy {a:?}, every face {b:?}"),
        }
    }
    let mut near_checked = 0;
    for _ in 0..40 {
        let f = (rng.below(TRIANGLES as u64 / 10) * 10) as usize;
        let [p0, p1, p2] = mesh.face_positions(f);
        let center = (p0 + p1 + p2) / 3.0;
        let radius = 0.8;
        let mut got = Vec::new();
        bvh.faces_near(&mesh, center, radius, |g| got.push(g));
        got.sort_unstable();
        let want: Vec<u32> = (0..TRIANGLES)
            .filter(|&g| {
                let [a, b, c] = mesh.face_positions(g);
                closest_point_on_triangle(center, a, b, c).distance_squared(center) <= radius * radius
            })
            .map(|g| g as u32)
            .collect();
        assert_eq!(got, want, "faces near face {f}");
        near_checked += want.len();
    }
    assert!(degenerate_hits > 100 && near_checked > 40, "{degenerate_hits} hits, {near_checked} faces near");
    let miss = Ray { origin: DVec3::new(-1e3, -1e3, -1e3), direction: DVec3::new(-1.0, 0.0, 0.0) };
    assert!(bvh.intersect(&mesh, &miss).is_none());
    eprintln!(
        "1e6 triangles: eval, mips, atlas ({} x {} x {} pages), 200k atlas samples (worst {worst:.2e}), {hits} picks, \
         {degenerate_hits} hits and {near_checked} faces near at degenerate faces as every face gives them, in {:.1} s",
        atlas.layout().level_size(0)[0],
        atlas.layout().level_size(0)[1],
        atlas.layout().page_count(),
        t.elapsed().as_secs_f64()
    );
}

/// The largest channel difference between two mesh colors of the same resolutions.
fn max_difference<S: meshcolors::ColorStorage>(a: &MeshColors<S>, b: &MeshColors<S>) -> f64 {
    let mut worst = 0.0f64;
    a.for_each_key(|k| worst = worst.max(a.get(k).unwrap().max_abs_diff(b.get(k).unwrap())));
    worst
}

#[test]
fn a_thousand_refine_coarsen_cycles_do_not_drift() {
    // Every cycle starts from a new state: a few samples are painted a high-contrast color
    // first, so that no cycle repeats the one before. The same cycles run in Rgba16 and in
    // f64 storage, which has no rounding to hide behind.
    let mesh = Arc::new(meshcolors::procedural::icosphere(2));
    let faces = mesh.face_count();
    let area = support::surface_area(&mesh);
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
    let mut wide: MeshColors<Rgba64F> = colors.convert();
    let all = |r: Resolution| (0..faces).map(|f| (f, r)).collect::<Vec<_>>();
    let mixed = |r: Resolution| (0..faces).filter(|f| f % 2 == 0).map(|f| (f, r)).collect::<Vec<_>>();
    let step = 1.0 / 65535.0 + 1e-12;
    let (mut worst_cycle, mut worst_mean, mut worst_range) = (0.0f64, 0.0f64, (f64::INFINITY, f64::NEG_INFINITY));
    for cycle in 0..1000 {
        for _ in 0..16 {
            let k = keys[rng.below(keys.len() as u64) as usize];
            let c = support::contrast_color(&mut rng);
            colors.set(k, c).unwrap();
            wide.set(k, c).unwrap();
        }
        // Refine to 8 and back to 4 (every other cycle only every other face, through mixed
        // edges): the R = 4 lattice is a subset of R = 8's, so each cycle gives back what it
        // started from: exactly in f64; in Rgba16 to one step, as the raise rounds what it
        // interpolates (high-contrast paint puts that on half steps).
        let there = if cycle % 2 == 0 { all(r8) } else { mixed(r8) };
        let back = if cycle % 2 == 0 { all(r4) } else { mixed(r4) };
        let (start, start_wide) = (colors.clone(), wide.clone());
        colors.set_resolutions(&there).unwrap();
        colors.set_resolutions(&back).unwrap();
        wide.set_resolutions(&there).unwrap();
        wide.set_resolutions(&back).unwrap();
        let moved = max_difference(&start, &colors);
        assert!(moved <= step, "cycle {cycle}: refine and coarsen moved Rgba16 colors by {moved:.3e}");
        worst_cycle = worst_cycle.max(moved);
        let moved = max_difference(&start_wide, &wide);
        assert!(moved <= 1e-12, "cycle {cycle}: refine and coarsen moved f64 colors by {moved:.3e}");
        // Every tenth cycle also goes down to 2 and up again: detail is lost (by design),
        // but the mean stays to the storage's rounding (down and up) and the colors stay
        // within those painted.
        if cycle % 10 == 0 {
            let mean_before = support::surface_integral(&colors) * (1.0 / area);
            colors.set_resolutions(&all(r2)).unwrap();
            wide.set_resolutions(&all(r2)).unwrap();
            let mean_low = support::surface_integral(&colors) * (1.0 / area);
            colors.set_resolutions(&all(r4)).unwrap();
            wide.set_resolutions(&all(r4)).unwrap();
            let mean_after = support::surface_integral(&colors) * (1.0 / area);
            let drift = mean_low.max_abs_diff(mean_before).max(mean_after.max_abs_diff(mean_before));
            assert!(drift <= 1.0 / 65535.0 + 1e-9, "cycle {cycle}: the mean moved by {drift:.3e}");
            worst_mean = worst_mean.max(drift);
            colors.for_each_key(|k| {
                for c in colors.get(k).unwrap().0 {
                    worst_range = (worst_range.0.min(c), worst_range.1.max(c));
                }
            });
        }
    }
    // No systematic drift: the Rgba16 run differs from the f64 one by the raises' rounding,
    // at most a step per cycle in either direction: a random walk, about sqrt(1000) = 32
    // steps after 1000 cycles; a bias of a step per cycle would be 1000.
    let mut apart = 0.0f64;
    colors.for_each_key(|k| apart = apart.max(colors.get(k).unwrap().max_abs_diff(wide.get(k).unwrap())));
    eprintln!(
        "1000 painted refine/coarsen cycles: Rgba16 moved at most {worst_cycle:.2e} per cycle, {apart:.2e} from f64 at the end; \
         100 lowerings to R = 2: mean moved by at most {worst_mean:.2e}, colors in [{:.4}, {:.4}]",
        worst_range.0, worst_range.1
    );
    assert!(worst_range.0 >= 0.0 && worst_range.1 <= 1.0);
    assert!(apart <= 64.0 / 65535.0, "Rgba16 drifted {apart:.3e} from f64 over the cycles");
}
