//! The hardware-filtered atlas: the exact CPU sampler reproduces the f64 atlas-bilinear
//! reference at every level, shared edges agree through the atlas, incremental updates equal
//! a full rewrite, and the layout respects the texture limits.

mod support;

use meshcolors::atlas::{Atlas, AtlasLayout, AtlasLimits, LayoutOptions, TexelFormat, WeightPrecision, measure};
use meshcolors::{
    AtlasError, Filter, LinearRgba, MipChain, Resolution, Rgba16, faces_seeing, faces_seeing_resolution_change,
    procedural,
};
use support::{Rng, edge_bary, random_test_colors};

fn chain(seed: u64, kind: u32, max_log2: u8) -> MipChain<Rgba16> {
    let mut rng = Rng::new(seed);
    MipChain::new(random_test_colors::<Rgba16>(&mut rng, kind, max_log2)).unwrap()
}

/// Max |sampler - reference| over random points of every face at every level.
fn max_sampler_error(atlas: &Atlas, chain: &MipChain<Rgba16>, rng: &mut Rng, precision: WeightPrecision) -> f64 {
    let mut worst = 0.0f64;
    for (l, level) in chain.levels().iter().enumerate() {
        for f in 0..level.mesh().face_count() {
            let frame = atlas.layout().face(f).frame;
            for _ in 0..8 {
                let bary = rng.bary();
                let reference = level.eval(f, bary, Filter::AtlasBilinear(frame)).unwrap();
                let got = atlas.sample_face(f, bary, l, precision);
                worst = worst.max(got.max_abs_diff(reference));
            }
        }
    }
    worst
}

#[test]
fn exact_sampler_of_f32_data_matches_the_reference_at_every_level() {
    let mut rng = Rng::new(1);
    for kind in 0..5 {
        for (max_log2, pairing) in [(0, true), (4, true), (4, false)] {
            let chain = chain(100 + u64::from(kind), kind, max_log2);
            let options = LayoutOptions { pairing, ..LayoutOptions::default() };
            let atlas = Atlas::build(&chain, options, TexelFormat::Rgba32Float).unwrap();
            let err = max_sampler_error(&atlas, &chain, &mut rng, WeightPrecision::Exact);
            assert!(err < 1e-6, "mesh {kind}, max R 2^{max_log2}, pairing {pairing}: error {err}");
        }
    }
}

#[test]
fn half_and_unorm_data_match_the_reference_within_their_rounding() {
    let mut rng = Rng::new(2);
    for kind in [0, 2, 4] {
        let chain = chain(200 + u64::from(kind), kind, 3);
        let half = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba16Float).unwrap();
        // Each texel is rounded once (c3 from rounded texels, then rounded): relative 2^-11
        // of values below 2 (|c3| <= 2), and bilinear weights sum to one.
        let err = max_sampler_error(&half, &chain, &mut rng, WeightPrecision::Exact);
        assert!(err <= 2.0 * 2f64.powi(-11), "rgba16float error {err}");
        // RGBA8 on smooth colors, where no extrapolated texel leaves [0, 1]: half a step.
        let mut smooth = chain.base().clone();
        smooth
            .fill_with(|p| LinearRgba::new(0.5 + 0.1 * p.x.sin(), 0.5 + 0.1 * p.y.cos(), 0.5, 1.0))
            .expect("a finite field");
        let smooth = MipChain::new(smooth).unwrap();
        let unorm = Atlas::build(&smooth, LayoutOptions::default(), TexelFormat::Rgba8Unorm).unwrap();
        let err = max_sampler_error(&unorm, &smooth, &mut rng, WeightPrecision::Exact);
        assert!(err <= 0.5 / 255.0 + 1e-9, "rgba8unorm error {err}");
    }
}

/// The largest difference between neighbouring texels around `(x, y)`, horizontally and vertically.
fn local_gradients(atlas: &Atlas, level: usize, page: u32, x: f64, y: f64) -> (f64, f64) {
    let (i, j) = (x.floor() as i64, y.floor() as i64);
    let (mut gx, mut gy) = (0.0f64, 0.0f64);
    for dj in -1..=2 {
        for di in -1..=2 {
            let c = atlas.texel(level, page, i + di, j + dj);
            gx = gx.max(c.max_abs_diff(atlas.texel(level, page, i + di + 1, j + dj)));
            gy = gy.max(c.max_abs_diff(atlas.texel(level, page, i + di, j + dj + 1)));
        }
    }
    (gx, gy)
}

#[test]
fn shared_edges_agree_through_the_atlas_exactly_and_within_the_8_bit_bound() {
    let mut rng = Rng::new(3);
    for kind in 0..5 {
        let chain = chain(300 + u64::from(kind), kind, 4);
        let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba32Float).unwrap();
        let mesh = chain.base().mesh().clone();
        let (mut worst_exact, mut worst_ratio) = (0.0f64, 0.0f64);
        for l in 0..chain.level_count() {
            for e in 0..mesh.edge_count() {
                let uses = mesh.edge_uses(e);
                if uses.len() < 2 {
                    continue;
                }
                for _ in 0..2 {
                    let t = rng.f64();
                    let mut exact = Vec::new();
                    let mut quantised = Vec::new();
                    for u in uses {
                        let f = u.face as usize;
                        let lt = if mesh.is_forward(f, u.local_edge) { t } else { 1.0 - t };
                        let bary = edge_bary(u.local_edge, lt);
                        exact.push(atlas.sample_face(f, bary, l, WeightPrecision::Exact));
                        let q = atlas.sample_face(f, bary, l, WeightPrecision::Bits(8));
                        // Rounding the coordinate to 1/256 moves it by at most 1/512 per axis.
                        let [x, y] = atlas.face_position(f, bary, l);
                        let page = atlas.layout().blocks()[atlas.layout().face(f).block as usize].page;
                        let (gx, gy) = local_gradients(&atlas, l, page, x, y);
                        quantised.push((q, (gx + gy) / 512.0));
                    }
                    for i in 1..exact.len() {
                        let d = exact[i].max_abs_diff(exact[0]);
                        worst_exact = worst_exact.max(d);
                        let bound = quantised[i].1 + quantised[0].1 + 1e-6;
                        let dq = quantised[i].0.max_abs_diff(quantised[0].0);
                        assert!(dq <= bound, "8-bit seam {dq} above bound {bound}");
                        worst_ratio = worst_ratio.max(dq / bound);
                    }
                }
            }
        }
        assert!(worst_exact < 1e-6, "mesh {kind}: seam through the exact sampler {worst_exact}");
    }
}

#[test]
fn incremental_updates_write_the_same_bytes_as_a_full_rewrite() {
    let mut rng = Rng::new(4);
    for kind in 0..5 {
        let mut chain = chain(400 + u64::from(kind), kind, 4);
        for format in TexelFormat::ALL {
            let mut atlas = Atlas::build(&chain, LayoutOptions::default(), format).unwrap();
            for _ in 0..4 {
                let mesh = chain.base().mesh().clone();
                let mut keys = Vec::new();
                chain.base().for_each_key(|k| keys.push(k));
                let (mut vs, mut es, mut fs) = (Vec::new(), Vec::new(), Vec::new());
                for _ in 0..10 {
                    let key = keys[rng.below(keys.len() as u64) as usize];
                    chain.base_mut().set(key, rng.color()).unwrap();
                    match key {
                        meshcolors::SampleKey::Vertex(v) => vs.push(v),
                        meshcolors::SampleKey::Edge { edge, .. } => es.push(edge),
                        meshcolors::SampleKey::Face { face, .. } => fs.push(face),
                    }
                }
                let update = atlas.apply_edit(&mut chain, &faces_seeing(&mesh, &vs, &es, &fs)).unwrap();
                assert!(!update.rects.is_empty());
                let bpp = format.bytes_per_texel() as u64;
                assert_eq!(update.bytes, update.rects.iter().map(|r| u64::from(r.width * r.height) * bpp).sum::<u64>());
                let mut full = atlas.clone();
                full.rebuild_texels(&chain).unwrap();
                for l in 0..atlas.levels().len() {
                    assert!(atlas.level(l).data == full.level(l).data, "mesh {kind} {format:?} level {l} differs");
                }
            }
        }
    }
}

#[test]
fn dirty_rectangles_cover_every_changed_texel() {
    let mut rng = Rng::new(5);
    let mut chain = chain(500, 4, 3);
    let mut atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba8Unorm).unwrap();
    let before = atlas.clone();
    let mesh = chain.base().mesh().clone();
    let faces: Vec<u32> = (0..20).map(|_| rng.below(mesh.face_count() as u64) as u32).collect();
    for &f in &faces {
        let n = chain.base().face_samples(f as usize).len();
        for i in 0..n {
            chain.base_mut().set(meshcolors::SampleKey::Face { face: f, index: i as u32 }, rng.color()).unwrap();
        }
    }
    let update = atlas.apply_edit(&mut chain, &faces).unwrap();
    for (l, (a, b)) in atlas.levels().iter().zip(before.levels()).enumerate() {
        for page in 0..a.layers {
            for y in 0..a.height {
                for x in 0..a.width {
                    let o = a.offset(page, x, y, 4);
                    if a.data[o..o + 4] != b.data[o..o + 4] {
                        let inside = update.rects.iter().any(|r| {
                            r.level as usize == l
                                && r.page == page
                                && (r.x..r.x + r.width).contains(&x)
                                && (r.y..r.y + r.height).contains(&y)
                        });
                        assert!(inside, "level {l} page {page} texel ({x}, {y}) changed outside the dirty rectangles");
                    }
                }
            }
        }
    }
}

/// Every block's padded square at every level lies inside its page and overlaps no other.
fn assert_blocks_disjoint(layout: &AtlasLayout) {
    for l in 0..layout.level_count() {
        let [w, h] = layout.level_size(l);
        assert!(w <= layout.options().limits.max_page_size && h <= layout.options().limits.max_page_size);
        let mut owner = vec![u32::MAX; (w * h * layout.page_count()) as usize];
        for (bi, b) in layout.blocks().iter().enumerate() {
            let [x, y, s] = layout.block_rect(bi, l);
            assert!(x + s <= w && y + s <= h, "block {bi} at level {l} leaves the page");
            for yy in y..y + s {
                for xx in x..x + s {
                    let i = ((b.page * h + yy) * w + xx) as usize;
                    assert_eq!(owner[i], u32::MAX, "blocks {} and {bi} overlap at level {l}", owner[i]);
                    owner[i] = bi as u32;
                }
            }
        }
    }
}

#[test]
fn layout_respects_limits_and_spills_into_pages() {
    let chain = chain(600, 4, 4);
    let base = chain.base();
    let default = AtlasLayout::new(base.mesh(), base.face_resolutions(), LayoutOptions::default()).unwrap();
    assert_eq!(default.page_count(), 1);
    assert_blocks_disjoint(&default);
    let small = LayoutOptions {
        limits: AtlasLimits { max_page_size: 128, max_pages: 256, max_bytes: 1 << 30 },
        ..LayoutOptions::default()
    };
    let paged = AtlasLayout::new(base.mesh(), base.face_resolutions(), small).unwrap();
    assert!(paged.page_count() > 1, "the bunny at up to R = 16 spills past one 128² page");
    assert_blocks_disjoint(&paged);
    // The paged atlas still samples exactly.
    let atlas = Atlas::from_layout(&chain, paged, TexelFormat::Rgba32Float).unwrap();
    let err = max_sampler_error(&atlas, &chain, &mut Rng::new(6), WeightPrecision::Exact);
    assert!(err < 1e-6, "paged atlas error {err}");

    // Impossible requests are clear errors.
    let tiny = LayoutOptions {
        limits: AtlasLimits { max_page_size: 8, max_pages: 256, max_bytes: 1 << 30 },
        ..LayoutOptions::default()
    };
    let e = AtlasLayout::new(base.mesh(), base.face_resolutions(), tiny).unwrap_err();
    assert!(matches!(e, AtlasError::BlockTooLarge { .. }), "{e}");
    let few = LayoutOptions {
        limits: AtlasLimits { max_page_size: 64, max_pages: 3, max_bytes: 1 << 30 },
        ..LayoutOptions::default()
    };
    let e = AtlasLayout::new(base.mesh(), base.face_resolutions(), few).unwrap_err();
    assert!(matches!(e, AtlasError::TooManyPages { max_pages: 3 }), "{e}");
    let poor =
        LayoutOptions { limits: AtlasLimits { max_bytes: 1000, ..AtlasLimits::WEBGPU }, ..LayoutOptions::default() };
    let e = Atlas::build(&chain, poor, TexelFormat::Rgba32Float).unwrap_err();
    assert!(e.to_string().contains("budget"), "{e}");
    let zero =
        LayoutOptions { limits: AtlasLimits { max_pages: 0, ..AtlasLimits::WEBGPU }, ..LayoutOptions::default() };
    assert!(matches!(
        AtlasLayout::new(base.mesh(), base.face_resolutions(), zero),
        Err(AtlasError::InvalidLimits { .. })
    ));
}

#[test]
fn a_million_faces_at_r16_fit_the_webgpu_and_webgl2_limits() {
    let mesh = procedural::grid(708, 707, 1.0);
    assert!(mesh.face_count() >= 1_000_000);
    let res = vec![Resolution::from_segments(16).unwrap(); mesh.face_count()];
    for limits in [AtlasLimits::WEBGPU, AtlasLimits::WEBGL2] {
        let layout = AtlasLayout::new(&mesh, &res, LayoutOptions { limits, ..LayoutOptions::default() }).unwrap();
        assert!(layout.page_count() <= limits.max_pages);
        for l in 0..layout.level_count() {
            let [w, h] = layout.level_size(l);
            assert!(w <= limits.max_page_size && h <= limits.max_page_size);
        }
        assert_eq!(layout.paired_faces(), mesh.face_count(), "a grid pairs every face");
        // Every face's page index is that of its block; the last block's rect lies in its page.
        let last = layout.blocks().len() - 1;
        let [x, y, s] = layout.block_rect(last, 0);
        let [w, h] = layout.level_size(0);
        assert!(x + s <= w && y + s <= h);
        assert!(layout.blocks()[last].page + 1 == layout.page_count());
    }
}

#[test]
fn every_corner_coordinate_is_exact_in_f32_and_affine_in_the_level() {
    let chain = chain(700, 4, 5);
    let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba32Float).unwrap();
    let layout = atlas.layout();
    for f in 0..layout.face_count() {
        let k = layout.face_max_level(f);
        for c in layout.face_coords(f) {
            for axis in 0..2 {
                assert!(c.scaled[axis] % (1 << k) == 0, "scaled part divisible by 2^k");
                assert!(c.scaled[axis] < (1 << 24) && c.offset[axis] < (1 << 24), "exact in f32");
            }
            for l in 0..layout.level_count() as u32 {
                let le = l.min(k);
                let at = c.at_level(le);
                let by_formula = [
                    f64::from(c.scaled[0]) / 2f64.powi(le as i32) + f64::from(c.offset[0]),
                    f64::from(c.scaled[1]) / 2f64.powi(le as i32) + f64::from(c.offset[1]),
                ];
                assert_eq!([f64::from(at[0]), f64::from(at[1])], by_formula);
            }
        }
    }
}

#[test]
fn padding_of_one_texel_removes_leaks_from_neighbouring_blocks() {
    let chain = chain(800, 4, 3);
    for delta in [1e-3, 1.0 / 512.0, 0.05, 0.49] {
        let leak = |padding| {
            let options = LayoutOptions { padding, ..LayoutOptions::default() };
            measure::leg_leak(&Atlas::build(&chain, options, TexelFormat::Rgba32Float).unwrap(), delta, 4)
        };
        let (p0, p1) = (leak(0), leak(1));
        // With a clamp gutter the texel beyond a leg is a copy of the leg's: nothing changes.
        assert!(p1 < 1e-12, "padding 1, delta {delta}: {p1}");
        // Without one, the neighbouring block's unrelated texels are read with weight delta.
        assert!(p0 > 0.3 * delta, "padding 0, delta {delta}: {p0}");
    }
}

#[test]
fn resolution_changes_grow_the_layout_and_never_move_what_stays() {
    let mut rng = Rng::new(13);
    for kind in [0u32, 2, 4] {
        let colors = random_test_colors::<Rgba16>(&mut rng, kind, 3);
        let mut chain = MipChain::new(colors).unwrap();
        let mut atlas = Atlas::build(&chain, LayoutOptions::for_painting(), TexelFormat::Rgba32Float).unwrap();
        let (mut grown, mut level_changes) = (0u32, 0);
        for _ in 0..12 {
            let mesh = chain.base().mesh().clone();
            let n = mesh.face_count() as u64;
            // Resolutions up to R = 32, so that the finest class (and the level count) changes.
            let targets: Vec<(usize, Resolution)> = (0..1 + n / 40)
                .map(|_| (rng.below(n) as usize, Resolution::from_log2(rng.below(6) as u8).unwrap()))
                .collect();
            let levels_before = chain.level_count();
            let rects_before: Vec<Vec<[u32; 3]>> = (0..mesh.face_count())
                .map(|f| {
                    let b = atlas.layout().face(f).block as usize;
                    (0..atlas.layout().level_count()).map(|l| atlas.layout().block_rect(b, l)).collect()
                })
                .collect();
            chain.base_mut().set_resolutions(&targets).unwrap();
            let changed: Vec<u32> = targets.iter().map(|&(f, _)| f as u32).collect();
            let per_level = chain.update(&faces_seeing_resolution_change(&mesh, &changed)).unwrap();
            assert_eq!(per_level.len(), chain.level_count(), "mesh {kind}: one dirty list per level");
            level_changes += usize::from(chain.level_count() != levels_before);
            let s = atlas.update_structure(&chain, &changed, &per_level).unwrap();
            assert!(!s.relayout, "mesh {kind}: the layout grows, it is not laid out again");
            grown += s.grown;
            // Faces that did not move keep their blocks where they were, at every level.
            for (f, rects) in rects_before.iter().enumerate() {
                if s.moved.binary_search(&(f as u32)).is_err() {
                    let b = atlas.layout().face(f).block as usize;
                    for (l, rect) in rects.iter().enumerate().take(atlas.layout().level_count()) {
                        assert_eq!(atlas.layout().block_rect(b, l), *rect, "mesh {kind}: face {f} moved at level {l}");
                    }
                }
            }
            // Whatever happened, the atlas is exact and equals a full rewrite of its layout.
            assert_blocks_disjoint(atlas.layout());
            let mut full = atlas.clone();
            full.rebuild_texels(&chain).unwrap();
            for l in 0..atlas.levels().len() {
                assert!(
                    atlas.level(l).data == full.level(l).data,
                    "mesh {kind}: level {l} differs from a full rewrite"
                );
            }
            let err = max_sampler_error(&atlas, &chain, &mut rng, WeightPrecision::Exact);
            assert!(err < 1e-6, "mesh {kind}: sampler error {err} after a resolution change");
            for f in 0..mesh.face_count() {
                let b = atlas.layout().blocks()[atlas.layout().face(f).block as usize];
                assert_eq!(b.log2, chain.base().face_resolution(f).log2(), "face {f} in a block of another class");
            }
        }
        assert!(grown > 0, "mesh {kind}: the changes needed new blocks");
        assert!(level_changes > 0, "mesh {kind}: the finest class changed");
    }
}

/// The level-of-detail spacing of a vertex comes from its faces' geometry, and a face whose
/// corners coincide (zero spacing) does not make it zero: before, one such face at a vertex
/// gave it `f32::MIN_POSITIVE`, 126 levels too coarse for every face around it.
#[test]
fn vertex_spacing_follows_the_geometry_and_ignores_faces_with_coincident_corners() {
    use meshcolors::DVec3;
    use meshcolors::atlas::{vertex_spacing, vertex_spacing_at};
    // A unit quad (two faces) and, at vertex 0, a face whose three corners are at its position.
    let p = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y, DVec3::ZERO, DVec3::ZERO];
    let faces = vec![[0, 1, 2], [0, 2, 3], [0, 4, 5]];
    let mesh = meshcolors::Mesh::new(p, faces).unwrap();
    let r = |n: u64| Resolution::from_segments(n).unwrap();
    let res = vec![r(4), r(2), r(8)];
    // Mean edge length of each quad face: (1 + 1 + sqrt 2) / 3, over its R.
    let mean = (2.0 + 2f64.sqrt()) / 3.0;
    let spacing = vertex_spacing(&mesh, &res);
    let expected = [mean / 4.0, mean / 4.0, mean / 4.0, mean / 2.0];
    for (v, e) in expected.iter().enumerate() {
        #[expect(clippy::cast_possible_truncation, reason = "f32 attribute")]
        let e = *e as f32;
        assert!((spacing[v] - e).abs() <= e * 1e-6, "vertex {v}: {} instead of {e}", spacing[v]);
    }
    // The vertices that only the collapsed face uses get level 0's spacing (they cover no pixel).
    assert_eq!(&spacing[4..], &[f32::MAX, f32::MAX]);
    // One vertex at a time (an incremental update) gives the same values.
    for v in 0..6u32 {
        assert_eq!(vertex_spacing_at(&mesh, &res, v), spacing[v as usize], "vertex {v}");
    }
}

#[test]
fn an_unpaired_face_in_a_clamping_format_takes_the_diagonal_whose_extrapolation_stays_in_range() {
    // support::ridge_triangle: with the right angle at corner 0, two extrapolated texels in
    // the middle of the diagonal are 1.5, which RGBA8 clamps; at corner 1 or 2 none leaves
    // [0, 1], and the display is the f64 reference within half an 8-bit step.
    let chain = MipChain::new(support::ridge_triangle()).unwrap();
    let unorm = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba8Unorm).unwrap();
    let frame = unorm.layout().face(0).frame;
    assert_eq!(frame.partner, None);
    assert_ne!(frame.corner, 0, "the frame whose extrapolated texels leave [0, 1]");
    let err = max_sampler_error(&unorm, &chain, &mut Rng::new(4), WeightPrecision::Exact);
    assert!(err <= 0.5 / 255.0 + 1e-9, "rgba8unorm error {err}");
    // A float atlas keeps any frame (nothing is clamped) and is exact.
    let float = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba32Float).unwrap();
    assert!(max_sampler_error(&float, &chain, &mut Rng::new(4), WeightPrecision::Exact) < 1e-6);
}

#[test]
fn growth_into_a_new_page_keeps_every_texel_and_compacts_to_the_texture_size() {
    // Pages of 128 texels: raising faces to R = 8 soon needs another page (a new array
    // layer in the same allocation per page), while every texel already written stays.
    let mut rng = Rng::new(31);
    let mut chain = MipChain::new(support::random_colors::<Rgba16>(&mut rng, procedural::icosphere(2), 1)).unwrap();
    let mesh = chain.base().mesh().clone();
    let limits = AtlasLimits { max_page_size: 128, ..AtlasLimits::default() };
    let options = LayoutOptions { limits, ..LayoutOptions::default() };
    let mut atlas = Atlas::build(&chain, options, TexelFormat::Rgba32Float).unwrap();
    let pages_before = atlas.layout().page_count();
    let bpp = TexelFormat::Rgba32Float.bytes_per_texel();
    let mut grew = false;
    for round in 0..40 {
        let targets: Vec<(usize, Resolution)> = (0..16)
            .map(|_| (rng.below(mesh.face_count() as u64) as usize, Resolution::from_segments(8).unwrap()))
            .collect();
        chain.base_mut().set_resolutions(&targets).unwrap();
        let changed: Vec<u32> = targets.iter().map(|&(f, _)| f as u32).collect();
        let per_level = chain.update(&faces_seeing_resolution_change(&mesh, &changed)).unwrap();
        let s = atlas.update_structure(&chain, &changed, &per_level).unwrap();
        assert!(!s.relayout, "round {round}: the layout grows, it is not laid out again");
        let mut full = atlas.clone();
        full.rebuild_texels(&chain).unwrap();
        for l in 0..atlas.levels().len() {
            assert!(atlas.level(l).data == full.level(l).data, "round {round}: level {l} differs from a full rewrite");
        }
        let err = max_sampler_error(&atlas, &chain, &mut rng, WeightPrecision::Exact);
        assert!(err < 1e-6, "round {round}: sampler error {err}");
        if atlas.layout().page_count() > pages_before {
            grew = true;
            break;
        }
    }
    assert!(grew, "the layout never needed another page");
    // The textures a renderer uploads: exactly width x height x pages texels per level, read
    // from the allocation (`layers * rows * stride` texels, layer after layer, row after row).
    let mut spare = false;
    for l in 0..atlas.levels().len() {
        let tex = atlas.level(l);
        let ([w, h], pages) = (atlas.layout().level_size(l), atlas.layout().page_count());
        assert_eq!([tex.width, tex.height, tex.layers], [w, h, pages], "level {l}");
        spare |= tex.rows > h || tex.stride > w;
        let mut want = Vec::new();
        for page in 0..pages as usize {
            for y in 0..h as usize {
                let at = ((page * tex.rows as usize + y) * tex.stride as usize) * bpp;
                want.extend_from_slice(&tex.data[at..at + w as usize * bpp]);
            }
        }
        assert!(tex.compact(bpp) == want, "level {l}: compacted texels differ");
    }
    assert!(spare, "no level kept spare rows or columns to drop");
}

#[test]
fn the_seam_measure_sees_clamped_diagonals_of_unpaired_faces_at_its_points() {
    // Vertex colors at random: every face is one cell whose extrapolated texel often leaves
    // [0, 1]. Without pairing, RGBA8 clamps it, and the two faces of an edge disagree between
    // its ends (never at them: both hold the vertex colors). Paired blocks share the texels.
    let mut rng = Rng::new(8);
    let mesh = procedural::icosphere(2);
    let mut colors =
        meshcolors::MeshColors::<Rgba16>::new(std::sync::Arc::new(mesh), Resolution::ONE, LinearRgba::ZERO).unwrap();
    for s in colors.vertex_samples_mut() {
        *s = meshcolors::ColorStorage::from_linear(rng.color());
    }
    let chain = MipChain::new(colors).unwrap();
    let mesh = chain.base().mesh().clone();
    let naive_layout = AtlasLayout::new(
        &mesh,
        chain.base().face_resolutions(),
        LayoutOptions { pairing: false, ..LayoutOptions::default() },
    )
    .unwrap();
    let naive = Atlas::from_layout(&chain, naive_layout, TexelFormat::Rgba8Unorm).unwrap();
    let points = 4;
    let measured = measure::seam_differences(&naive, &mesh, 0, points, WeightPrecision::Exact);
    // The same at the centres of `points` equal sections of every shared edge, by hand.
    let mut want = Vec::new();
    for e in 0..mesh.edge_count() {
        let uses = mesh.edge_uses(e);
        if uses.len() < 2 {
            continue;
        }
        for i in 0..points {
            let t = (f64::from(i) + 0.5) / f64::from(points);
            let values: Vec<LinearRgba> = uses
                .iter()
                .map(|u| {
                    let t = if mesh.is_forward(u.face as usize, u.local_edge) { t } else { 1.0 - t };
                    naive.sample_face(u.face as usize, edge_bary(u.local_edge, t), 0, WeightPrecision::Exact)
                })
                .collect();
            want.push(values[1..].iter().map(|v| v.max_abs_diff(values[0])).fold(0.0, f64::max));
        }
    }
    assert_eq!(measured, want);
    assert!(measured.iter().copied().fold(0.0, f64::max) > 0.1, "the clamped diagonals show");
    let paired = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba8Unorm).unwrap();
    let p = measure::seam_differences(&paired, &mesh, 0, points, WeightPrecision::Exact);
    // Only an unpaired face's diagonal can still differ: at most `points` values each.
    let unpaired = mesh.face_count() - paired.layout().paired_faces();
    let differing = p.iter().filter(|&&d| d > 1e-12).count();
    assert!(differing <= unpaired * points as usize, "{differing} differences, {unpaired} unpaired faces");
}

#[test]
fn the_byte_budget_admits_exactly_its_bytes_for_kept_streamed_and_single_levels() {
    let chain = chain(61, 1, 3);
    let format = TexelFormat::Rgba8Unorm;
    let bpp = format.bytes_per_texel();
    let planned = Atlas::plan_layout(&chain, LayoutOptions::default(), format).unwrap();
    let all = planned.texel_count() * bpp as u64;
    let with_budget = |max_bytes: u64| LayoutOptions {
        limits: AtlasLimits { max_bytes, ..AtlasLimits::default() },
        ..LayoutOptions::default()
    };
    for (max, fits) in [(all, true), (all - 1, false)] {
        let kept = Atlas::build(&chain, with_budget(max), format);
        let streamed = Atlas::build_streamed(&chain, with_budget(max), format);
        assert_eq!(kept.is_ok(), fits, "kept atlas, budget {max} for {all} bytes");
        assert_eq!(streamed.is_ok(), fits, "streamed atlas, budget {max} for {all} bytes");
        if !fits {
            assert!(matches!(kept, Err(AtlasError::TooLarge { bytes, max_bytes }) if bytes == all && max_bytes == max));
        }
    }
    // One level written for a streamed atlas: the kept atlas's texels, and its own bytes
    // against the budget.
    let kept = Atlas::build(&chain, LayoutOptions::default(), format).unwrap();
    let [w, h] = planned.level_size(0);
    let level0 = u64::from(w) * u64::from(h) * u64::from(planned.page_count()) * bpp as u64;
    for (max, fits) in [(level0, true), (level0 - 1, false)] {
        let layout = Atlas::plan_layout(&chain, with_budget(max), format).unwrap();
        let tex = Atlas::level_texture(&chain, &layout, format, 0);
        assert_eq!(tex.is_ok(), fits, "level 0, budget {max} for {level0} bytes");
        if let Ok(tex) = tex {
            assert!(tex.compact(bpp) == kept.level(0).compact(bpp), "level 0 differs from the kept atlas's");
        }
    }
    // A level the layout lacks, and a layout made for another chain, are refused.
    let levels = planned.level_count();
    assert!(matches!(Atlas::level_texture(&chain, &planned, format, levels), Err(AtlasError::Mismatch { .. })));
    let other = MipChain::new(support::random_colors::<Rgba16>(&mut Rng::new(3), procedural::icosphere(1), 0)).unwrap();
    assert_ne!(other.level_count(), levels);
    assert!(matches!(Atlas::level_texture(&other, &planned, format, 0), Err(AtlasError::Mismatch { .. })));
}

#[test]
fn a_streamed_update_carries_each_rectangles_texels_at_its_offset() {
    // The same edits on a kept and a streamed atlas: the streamed update's data holds, at each
    // rectangle's offset, exactly the kept atlas's texels of that rectangle, row by row.
    let mut rng = Rng::new(45);
    let mut chain = chain(46, 2, 3);
    let format = TexelFormat::Rgba16Float;
    let bpp = format.bytes_per_texel();
    let mut kept = Atlas::build(&chain, LayoutOptions::default(), format).unwrap();
    let mut streamed = Atlas::build_streamed(&chain, LayoutOptions::default(), format).unwrap();
    let mesh = chain.base().mesh().clone();
    let mut keys = Vec::new();
    chain.base().for_each_key(|k| keys.push(k));
    let mut faces = Vec::new();
    for _ in 0..12 {
        let key = keys[rng.below(keys.len() as u64) as usize];
        chain.base_mut().set(key, rng.color()).unwrap();
        if let meshcolors::SampleKey::Face { face, .. } = key {
            faces.push(face);
        }
    }
    let (vs, es): (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
    let dirty = faces_seeing(&mesh, &vs, &es, &faces);
    let per_level = chain.update(&dirty).unwrap();
    let from_kept = kept.update(&chain, &per_level).unwrap();
    let update = streamed.update(&chain, &per_level).unwrap();
    let key = |r: &meshcolors::atlas::DirtyRect| (r.level, r.page, r.y, r.x);
    let (mut a, mut b) = (update.rects.clone(), from_kept.rects.clone());
    a.sort_by_key(key);
    b.sort_by_key(key);
    assert_eq!(a, b, "the same rectangles");
    assert!(update.rects.len() > 1, "several rectangles");
    let offsets = update.offsets(format);
    assert_eq!(offsets.len(), update.rects.len());
    for (r, &at) in update.rects.iter().zip(&offsets) {
        let tex = kept.level(r.level as usize);
        let row = r.width as usize * bpp;
        for y in 0..r.height {
            let from = tex.offset(r.page, r.x, r.y + y, bpp);
            let to = at + y as usize * row;
            assert!(update.data[to..to + row] == tex.data[from..from + row], "rect {r:?} row {y}");
        }
    }
    let last = update.rects.last().unwrap();
    let end = offsets.last().unwrap() + (last.width * last.height) as usize * bpp;
    assert_eq!(end, update.data.len(), "the rectangles fill the data");
}

#[test]
fn every_texel_of_a_used_block_is_written_at_every_level() {
    // Opaque colors: every texel a block holds (lattice values, extrapolated texels, gutter and
    // the unused corner beyond an unpaired diagonal, all copies) has alpha 1; a texel left
    // unwritten would read as 0.
    let mut rng = Rng::new(52);
    let mut colors = random_test_colors::<Rgba16>(&mut rng, 4, 3);
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in keys {
        let c = colors.get(k).unwrap();
        colors.set(k, LinearRgba::new(c.0[0], c.0[1], c.0[2], 1.0)).unwrap();
    }
    let chain = MipChain::new(colors).unwrap();
    let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba32Float).unwrap();
    let layout = atlas.layout();
    let mut blocks: Vec<usize> = (0..layout.face_count()).map(|f| layout.face(f).block as usize).collect();
    blocks.sort_unstable();
    blocks.dedup();
    let (mut checked, mut unwritten) = (0usize, 0usize);
    for l in 0..layout.level_count() {
        let tex = atlas.level(l);
        for &b in &blocks {
            let [x0, y0, size] = layout.block_rect(b, l);
            let page = layout.blocks()[b].page;
            for y in y0..y0 + size {
                for x in x0..x0 + size {
                    let at = tex.offset(page, x, y, 16) + 12;
                    let alpha = f32::from_le_bytes(tex.data[at..at + 4].try_into().unwrap());
                    unwritten += usize::from(alpha != 1.0);
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 100_000, "{checked}");
    assert_eq!(unwritten, 0, "of {checked} texels");
}

#[test]
fn a_resolution_change_that_leaves_the_atlas_sparse_compacts_at_once_as_a_compaction_after_would() {
    // Setting a third of the faces of a sphere of random resolutions (R <= 8) to R = 2 frees
    // blocks. Within a waste of
    // 1 the update compacts at once instead of writing the moved blocks: the layout and every
    // texel are those of the update followed by a compaction, and the texels are those of a
    // whole fill of that layout; the sampler still matches the mesh colors.
    let mut rng = Rng::new(5);
    let mut chain = MipChain::new(support::random_colors::<Rgba16>(&mut rng, procedural::icosphere(2), 3)).unwrap();
    let mesh = chain.base().mesh().clone();
    let mut atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba32Float).unwrap();
    let targets: Vec<(usize, Resolution)> =
        (0..mesh.face_count()).step_by(3).map(|f| (f, Resolution::from_segments(2).unwrap())).collect();
    chain.base_mut().set_resolutions(&targets).unwrap();
    let changed: Vec<u32> = targets.iter().map(|&(f, _)| f as u32).collect();
    let per_level = chain.update(&faces_seeing_resolution_change(&mesh, &changed)).unwrap();
    let mut after = atlas.clone();
    let s = after.update_structure(&chain, &changed, &per_level).unwrap();
    assert!(!s.relayout && after.waste_ratio() > 1.05, "the lowered faces leave free blocks ({})", after.waste_ratio());
    assert!(after.compact(&chain, 1.0).unwrap());
    let s = atlas.update_structure_within(&chain, &changed, &per_level, 1.0).unwrap();
    assert!(s.relayout && s.update.rects.is_empty(), "compacted at once, nothing written block by block");
    assert_eq!(s.moved.len(), mesh.face_count(), "every face moved");
    assert!((atlas.waste_ratio() - 1.0).abs() < 1e-12);
    let whole = Atlas::from_layout(&chain, atlas.layout().clone(), TexelFormat::Rgba32Float).unwrap();
    for l in 0..atlas.levels().len() {
        assert_eq!(atlas.layout().level_size(l), after.layout().level_size(l), "level {l}");
        assert!(atlas.level(l).data == after.level(l).data, "level {l}: not the compaction's texels");
        assert!(atlas.level(l).data == whole.level(l).data, "level {l}: not a whole fill's texels");
    }
    for f in 0..mesh.face_count() {
        assert_eq!(atlas.layout().face_coords(f), after.layout().face_coords(f), "face {f}");
    }
    let err = max_sampler_error(&atlas, &chain, &mut rng, WeightPrecision::Exact);
    assert!(err < 1e-6, "sampler error {err}");
    // Within an infinite waste nothing is compacted.
    let mut lowered = chain.clone();
    let targets: Vec<(usize, Resolution)> = (1..mesh.face_count()).step_by(3).map(|f| (f, Resolution::ONE)).collect();
    lowered.base_mut().set_resolutions(&targets).unwrap();
    let changed: Vec<u32> = targets.iter().map(|&(f, _)| f as u32).collect();
    let per_level = lowered.update(&faces_seeing_resolution_change(&mesh, &changed)).unwrap();
    assert!(!atlas.update_structure_within(&lowered, &changed, &per_level, f64::INFINITY).unwrap().relayout);
}
