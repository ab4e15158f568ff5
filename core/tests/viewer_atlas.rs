//! The atlas for other viewers: every face's lattice points hold its colors at the texels its
//! corner coordinates name, plain bilinear lookups reproduce the linear filter, blocks keep
//! apart through the protected box mips, and small faces take their resolution from the
//! density.

mod support;

use meshcolors::lattice::lattice_points;
use std::sync::Arc;

use glam::DVec2;
use meshcolors::atlas::viewer::{ViewerAtlas, ViewerAtlasOptions, ViewerGutter};
use meshcolors::{Barycentric, ColorStorage as _, LinearRgba, MeshColors, Resolution, Rgba16, srgb_to_linear};
use support::{Rng, random_test_colors, test_mesh};

/// Half an 8-bit sRGB step in linear light, at the steepest slope of the sRGB decode on
/// [0, 1] (2.4 / 1.055 < 2.3).
const HALF_STEP: f64 = 0.5 / 255.0 * 2.3;

fn texel(atlas: &ViewerAtlas, page: u32, x: u32, y: u32) -> LinearRgba {
    let w = atlas.page_sizes[page as usize][0];
    let at = ((y * w + x) * 4) as usize;
    let b = &atlas.pages[page as usize][at..at + 4];
    let f = |v: u8| f64::from(v) / 255.0;
    LinearRgba([srgb_to_linear(f(b[0])), srgb_to_linear(f(b[1])), srgb_to_linear(f(b[2])), f(b[3])])
}

/// Bilinear lookup at texel-index position `p` (texel centres at integers).
fn bilinear(atlas: &ViewerAtlas, page: u32, p: DVec2) -> LinearRgba {
    let (x0, y0) = (p.x.floor(), p.y.floor());
    let (fx, fy) = (p.x - x0, p.y - y0);
    let t = |dx: f64, dy: f64| texel(atlas, page, (x0 + dx) as u32, (y0 + dy) as u32);
    (t(0.0, 0.0) * (1.0 - fx) + t(1.0, 0.0) * fx) * (1.0 - fy) + (t(0.0, 1.0) * (1.0 - fx) + t(1.0, 1.0) * fx) * fy
}

fn corner_positions(atlas: &ViewerAtlas, face: usize) -> [DVec2; 3] {
    atlas.corner_texels[face].map(|[x, y]| DVec2::new(f64::from(x), f64::from(y)))
}

/// Colors squeezed into [0.34, 0.66]: then every extrapolated texel `c1 + c2 - c0` is in
/// [0, 1] and nothing is clamped, so the bounds below are the quantisation's alone.
fn squeezed(mut colors: MeshColors<Rgba16>) -> MeshColors<Rgba16> {
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in keys {
        let c = colors.get(k).unwrap();
        colors.set(k, LinearRgba(c.0.map(|x| 0.34 + 0.32 * x))).unwrap();
    }
    colors
}

fn vertex_colored(mesh: meshcolors::Mesh, rng: &mut Rng) -> MeshColors<Rgba16> {
    let mut c = MeshColors::<Rgba16>::new(Arc::new(mesh), Resolution::ONE, LinearRgba::ZERO).unwrap();
    for s in c.vertex_samples_mut() {
        *s = Rgba16::from_linear(rng.color());
    }
    c
}

#[test]
fn every_lattice_point_is_at_its_texel() {
    let mut rng = Rng::new(41);
    for kind in 0..5 {
        for gutter in [ViewerGutter::Extended, ViewerGutter::Unfolded] {
            let colors = squeezed(random_test_colors::<Rgba16>(&mut rng, kind, 4));
            let options = ViewerAtlasOptions { gutter, ..ViewerAtlasOptions::default() };
            let atlas = ViewerAtlas::build(&colors, &options).unwrap();
            assert_eq!(atlas.clamped_texels, 0, "kind {kind}");
            let mut worst = 0.0f64;
            for f in 0..colors.mesh().face_count() {
                let r = atlas.export_resolutions[f].segments();
                assert!(r >= colors.face_resolution(f).segments());
                let t = corner_positions(&atlas, f);
                let [page, bx, by, side] = atlas.face_blocks[f];
                for (a, b) in lattice_points(r) {
                    let bary = Barycentric::from_lattice(r, a, b);
                    let w = bary.weights();
                    let p = t[0] * w[0] + t[1] * w[1] + t[2] * w[2];
                    assert_eq!(p, p.round(), "face {f}: lattice ({a}, {b}) off the texel centres");
                    assert!((bx..bx + side).contains(&(p.x as u32)) && (by..by + side).contains(&(p.y as u32)));
                    let got = texel(&atlas, page, p.x as u32, p.y as u32);
                    worst = worst.max(got.max_abs_diff(colors.eval_linear(f, bary)));
                }
            }
            assert!(worst <= HALF_STEP, "kind {kind} {gutter:?}: {worst}");
        }
    }
}

#[test]
fn bilinear_lookups_reproduce_the_linear_filter_of_vertex_colors() {
    // Vertex colors are one plane per face; the export samples it at the export resolution,
    // so a plain bilinear lookup anywhere in an unpaired face, and outside the diagonal
    // cells of a paired one (whose fourth texel is the partner's), is the linear filter up to
    // the quantisation: the three texel values of the lower triangle (HALF_STEP) and the
    // rounding of an extrapolated fourth texel, which has weight at most 1/4.
    let mut rng = Rng::new(5);
    let bound = 1.25 * HALF_STEP + 1e-9;
    for mesh in [support::bunny(), test_mesh(0, &mut rng), test_mesh(3, &mut rng)] {
        let colors = squeezed(vertex_colored(mesh, &mut rng));
        let atlas = ViewerAtlas::build(&colors, &ViewerAtlasOptions::default()).unwrap();
        let paired = |f: usize| {
            let fb = atlas.face_blocks[f];
            (0..colors.mesh().face_count()).any(|g| g != f && atlas.face_blocks[g] == fb)
        };
        let mut worst = 0.0f64;
        let mut checked = 0;
        let n = colors.mesh().face_count();
        for f in (0..n).step_by((n / 300).max(1)) {
            let r = f64::from(atlas.export_resolutions[f].segments());
            let is_paired = paired(f);
            let t = corner_positions(&atlas, f);
            for _ in 0..16 {
                let bary = rng.bary();
                let w = bary.weights();
                // The right-angle corner is the one whose legs are axis-aligned: its weight
                // measures the distance to the diagonal in lattice steps.
                let right = (0..3)
                    .find(|&c| {
                        let (a, b) = (t[(c + 1) % 3] - t[c], t[(c + 2) % 3] - t[c]);
                        a.dot(b).abs() < 1e-9
                    })
                    .unwrap();
                if is_paired && w[right] * r < 1.0 {
                    continue;
                }
                let p = t[0] * w[0] + t[1] * w[1] + t[2] * w[2];
                let got = bilinear(&atlas, atlas.face_page[f], p);
                worst = worst.max(got.max_abs_diff(colors.eval_linear(f, bary)));
                checked += 1;
            }
        }
        assert!(checked >= 8 * n.min(300) / 2, "{checked}");
        assert!(worst <= bound, "{worst} > {bound}");
    }
}

#[test]
fn no_other_block_reaches_into_the_protected_box_mips() {
    // A mask that is 1 on one face's block and 0 elsewhere, box-filtered down as a viewer
    // does and looked up bilinearly at the face's corners: at every protected mip the lookup
    // must weigh only the block.
    let mut rng = Rng::new(9);
    let colors = vertex_colored(support::bunny(), &mut rng);
    let atlas = ViewerAtlas::build(&colors, &ViewerAtlasOptions::default()).unwrap();
    // The design: a block protects the mips down to where it is 4 texels wide, at least one.
    let protected = |f: usize| {
        let r = atlas.export_resolutions[f].segments();
        let m = r.ilog2().saturating_sub(2).max(1);
        assert_eq!(atlas.classes.iter().find(|c| c.class.resolution == r).unwrap().class.protected_mips, m);
        m
    };
    for f in (0..colors.mesh().face_count()).step_by(97) {
        let [page, bx, by, side] = atlas.face_blocks[f].map(|v| v as usize);
        let [w, h] = atlas.page_sizes[page].map(|v| v as usize);
        let mut img: Vec<f64> = (0..w * h)
            .map(|i| f64::from(u8::from((bx..bx + side).contains(&(i % w)) && (by..by + side).contains(&(i / w)))))
            .collect();
        let (mut mw, mut mh) = (w, h);
        for m in 0..=protected(f) {
            if m > 0 {
                let (nw, nh) = (mw / 2, mh / 2);
                img = (0..nw * nh)
                    .map(|i| {
                        let (x, y) = (2 * (i % nw), 2 * (i / nw));
                        (img[y * mw + x] + img[y * mw + x + 1] + img[(y + 1) * mw + x] + img[(y + 1) * mw + x + 1])
                            / 4.0
                    })
                    .collect();
                (mw, mh) = (nw, nh);
            }
            let scale = f64::from(1u32 << m);
            for [cx, cy] in atlas.corner_texels[f] {
                let (px, py) = ((f64::from(cx) + 0.5) / scale - 0.5, (f64::from(cy) + 0.5) / scale - 0.5);
                let (x0, y0) = (px.floor(), py.floor());
                let (fx, fy) = (px - x0, py - y0);
                let at = |x: f64, y: f64| {
                    img[(y.clamp(0.0, mh as f64 - 1.0) as usize) * mw + x.clamp(0.0, mw as f64 - 1.0) as usize]
                };
                let v = (at(x0, y0) * (1.0 - fx) + at(x0 + 1.0, y0) * fx) * (1.0 - fy)
                    + (at(x0, y0 + 1.0) * (1.0 - fx) + at(x0 + 1.0, y0 + 1.0) * fx) * fy;
                assert!((v - 1.0).abs() < 1e-12, "face {f} at mip {m}: own weight {v}");
            }
        }
    }
}

#[test]
fn small_faces_take_their_resolution_from_the_density() {
    let mut rng = Rng::new(3);
    let colors = vertex_colored(support::bunny(), &mut rng);
    let mesh = colors.mesh().clone();
    for density in [5.0, 20.0, 80.0] {
        let options = ViewerAtlasOptions { texel_density: Some(density), ..ViewerAtlasOptions::default() };
        let atlas = ViewerAtlas::build(&colors, &options).unwrap();
        for f in 0..mesh.face_count() {
            let want = mesh.longest_edge(f) * density;
            let r = f64::from(atlas.export_resolutions[f].segments());
            // The nearest power of two in log2, within 1 ..= 64.
            assert!(r == 64.0 || r == 1.0 || (r / want).log2().abs() <= 0.5 + 1e-9, "face {f}: {r} for {want}");
        }
    }
    // Painted faces (R > 4) keep theirs.
    let painted = MeshColors::<Rgba16>::new(mesh, Resolution::from_segments(16).unwrap(), LinearRgba::ZERO).unwrap();
    let atlas = ViewerAtlas::build(&painted, &ViewerAtlasOptions::default()).unwrap();
    assert!(atlas.export_resolutions.iter().all(|r| r.segments() == 16));
    // Bad densities are errors.
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let options = ViewerAtlasOptions { texel_density: Some(bad), ..ViewerAtlasOptions::default() };
        assert!(ViewerAtlas::build(&painted, &options).is_err(), "{bad}");
    }
}

#[test]
fn matching_the_runtime_frames_reproduces_what_our_renderer_shows() {
    // With the runtime atlas's frames, the texels hold each face's atlas-bilinear field, which
    // is bilinear per runtime cell in the face's frame; the export resolution refines those
    // cells in the same frame, so a plain bilinear lookup anywhere in a face is that field up
    // to the quantisation of its four texels (HALF_STEP each, weights summing to one; 1.25 for
    // margin with an extrapolated texel).
    use meshcolors::MipChain;
    use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
    let mut rng = Rng::new(77);
    let bound = 1.25 * HALF_STEP + 1e-9;
    let mut cases: Vec<MeshColors<Rgba16>> = (0..5).map(|k| squeezed(random_test_colors(&mut rng, k, 4))).collect();
    cases.push(squeezed(vertex_colored(support::bunny(), &mut rng)));
    for colors in cases {
        let chain = MipChain::new(colors.clone()).unwrap();
        let layout = Atlas::plan_layout(&chain, LayoutOptions::default(), TexelFormat::Rgba32Float).unwrap();
        let frames: Vec<_> = (0..colors.mesh().face_count()).map(|f| layout.face(f).frame).collect();
        let atlas = ViewerAtlas::build_matching(&colors, &ViewerAtlasOptions::default(), &frames).unwrap();
        let n = colors.mesh().face_count();
        let mut worst = 0.0f64;
        for f in (0..n).step_by((n / 300).max(1)) {
            let t = corner_positions(&atlas, f);
            for _ in 0..12 {
                let bary = rng.bary();
                let w = bary.weights();
                let p = t[0] * w[0] + t[1] * w[1] + t[2] * w[2];
                let got = bilinear(&atlas, atlas.face_page[f], p);
                worst = worst.max(got.max_abs_diff(colors.eval_atlas_bilinear(f, bary, frames[f])));
            }
        }
        assert!(worst <= bound, "{worst} > {bound}");
    }
    // Frames that do not fit the colors are refused.
    let colors = vertex_colored(support::bunny(), &mut rng);
    assert!(ViewerAtlas::build_matching(&colors, &ViewerAtlasOptions::default(), &[]).is_err());
}

#[test]
fn the_automatic_density_follows_the_painted_faces_and_halves_until_the_budget_holds() {
    use meshcolors::atlas::viewer::{ViewerClass, export_resolutions};
    let mesh = Arc::new(support::bunny());
    let n = mesh.face_count();
    // Every third face painted at R = 16, the others vertex colors.
    let res: Vec<Resolution> =
        (0..n).map(|f| Resolution::from_segments(if f % 3 == 0 { 16 } else { 1 }).unwrap()).collect();
    let colors = MeshColors::<Rgba16>::with_resolutions(mesh.clone(), res, LinearRgba::ZERO).unwrap();
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    // The painted faces' density (R / longest edge), here well above the floor of 4 samples
    // along the median longest edge, so the documented rule picks it.
    let painted = median((0..n).step_by(3).map(|f| 16.0 / mesh.longest_edge(f)).collect());
    let floor = 4.0 / median((0..n).map(|f| mesh.longest_edge(f)).collect());
    assert!(painted > 2.0 * floor, "{painted} vs {floor}");
    let options = ViewerAtlasOptions { small_face_samples: 4, ..ViewerAtlasOptions::default() };
    let (res, density) = export_resolutions(&colors, &options).unwrap();
    assert_eq!(density, painted);
    for (f, r) in res.iter().enumerate() {
        let r = r.segments();
        if f % 3 == 0 {
            assert_eq!(r, 16, "face {f}: a painted face keeps its resolution");
        } else {
            let want = mesh.longest_edge(f) * density;
            assert!(r == 1 || r == 64 || (f64::from(r) / want).log2().abs() <= 0.5 + 1e-9, "face {f}: {r} for {want}");
        }
    }
    // The budget, in the texels of the blocks (half a square per face, as the pairing packs
    // two faces into one): a third of the way from what the stored resolutions need to what
    // that density needs. The density halves until the blocks fit, and no further.
    let texels = |res: &[Resolution]| -> u64 {
        res.iter().map(|r| u64::from(ViewerClass::new(r.segments(), options.min_block_texels).side).pow(2) / 2).sum()
    };
    let at_stored = texels(colors.face_resolutions());
    let budget = at_stored + (texels(&res) - at_stored) / 3;
    let tight = ViewerAtlasOptions { max_auto_texels: budget, ..options };
    let (res_tight, density_tight) = export_resolutions(&colors, &tight).unwrap();
    let halvings = (painted / density_tight).log2();
    assert!(halvings >= 1.0 && (halvings - halvings.round()).abs() < 1e-12, "{painted} → {density_tight}");
    assert!(texels(&res_tight) <= budget, "{} > {budget}", texels(&res_tight));
    let explicit =
        |d: f64| export_resolutions(&colors, &ViewerAtlasOptions { texel_density: Some(d), ..options }).unwrap();
    let (res_twice, _) = explicit(2.0 * density_tight);
    assert!(texels(&res_twice) > budget, "the density before the last halving fitted too");
    assert_eq!(explicit(density_tight).0, res_tight);
}

/// One triangle at R = 1 whose vertices hold the grays `v`.
fn single_triangle(v: [f64; 3]) -> MeshColors<Rgba16> {
    use meshcolors::DVec3;
    let mesh = meshcolors::Mesh::new(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1, 2]]).unwrap();
    let mut c = MeshColors::<Rgba16>::new(Arc::new(mesh), Resolution::ONE, LinearRgba::ZERO).unwrap();
    for (s, x) in c.vertex_samples_mut().iter_mut().zip(v) {
        *s = Rgba16::from_linear(LinearRgba::new(x, x, x, 1.0));
    }
    c
}

#[test]
fn an_unpaired_face_takes_the_frame_whose_extrapolated_texels_stay_in_range() {
    // Gray 0 at corner 0 and 1 at the others: with the right angle at corner 0, the texels
    // beyond the diagonal extrapolate to 1 + 1/R (clamped); at corner 1 or 2 they stay in
    // [0, 1]. Rotating the colors moves the corner to avoid; every rotation has a clean one.
    for rotation in 0..3 {
        let mut v = [1.0; 3];
        v[rotation] = 0.0;
        let colors = single_triangle(v);
        for density in [1.0, 4.0, 16.0] {
            let options = ViewerAtlasOptions { texel_density: Some(density), ..ViewerAtlasOptions::default() };
            let atlas = ViewerAtlas::build(&colors, &options).unwrap();
            assert_eq!(atlas.paired_faces, 0);
            assert_eq!(atlas.clamped_texels, 0, "rotation {rotation}, density {density}");
            // The right angle (axis-aligned legs) is not at the dark corner.
            let t = corner_positions(&atlas, 0);
            let right = (0..3).find(|&c| (t[(c + 1) % 3] - t[c]).dot(t[(c + 2) % 3] - t[c]).abs() < 1e-9).unwrap();
            assert_ne!(right, rotation, "density {density}");
        }
    }
    // A painted face whose only out-of-range extrapolation is in the middle of one frame's
    // diagonal (not at its ends, where a plane's extremes are): every diagonal cell counts.
    let ridge = support::ridge_triangle();
    let atlas = ViewerAtlas::build(&ridge, &ViewerAtlasOptions::default()).unwrap();
    assert_eq!(atlas.export_resolutions[0].segments(), 8);
    assert_eq!(atlas.clamped_texels, 0, "the ridge's extrapolated texels were clamped");
}

#[test]
fn unfolded_gutters_hold_the_neighbours_colors_where_the_surface_is_flat() {
    // On a flat grid the unfolding is exact: a texel one step beyond a face's leg lies on the
    // neighbouring face, whose linear filter the gutter must hold (quantised once). Found
    // from the geometry: the texel's position through the face's affine map, then the face
    // of the grid that contains it.
    use meshcolors::DVec3;
    let mut rng = Rng::new(23);
    let mesh = meshcolors::procedural::grid(5, 5, 1.0);
    let colors = vertex_colored(mesh, &mut rng);
    let mesh = colors.mesh().clone();
    let bary_of = |f: usize, p: DVec3| -> [f64; 3] {
        let [a, b, c] = mesh.faces()[f].map(|v| mesh.positions()[v as usize]);
        let (e1, e2, d) = (b - a, c - a, p - a);
        let den = e1.x * e2.y - e1.y * e2.x;
        let w1 = (d.x * e2.y - d.y * e2.x) / den;
        let w2 = (e1.x * d.y - e1.y * d.x) / den;
        [1.0 - w1 - w2, w1, w2]
    };
    let mut checked = 0;
    for gutter in [ViewerGutter::Unfolded, ViewerGutter::Extended] {
        let options = ViewerAtlasOptions { gutter, texel_density: Some(4.0), ..ViewerAtlasOptions::default() };
        let atlas = ViewerAtlas::build(&colors, &options).unwrap();
        let mut worst = 0.0f64;
        for f in 0..mesh.face_count() {
            let t = corner_positions(&atlas, f);
            let r = atlas.export_resolutions[f].segments();
            let corners = mesh.faces()[f].map(|v| mesh.positions()[v as usize]);
            for c in 0..3 {
                let (p, q) = (t[(c + 1) % 3], t[(c + 2) % 3]);
                let d = q - p;
                // Legs only: the diagonal's far side is the partner's block, not a gutter.
                if d.x != 0.0 && d.y != 0.0 {
                    continue;
                }
                let out = if d.x == 0.0 { DVec2::X } else { DVec2::Y };
                let out = if out.dot(t[c] - p) > 0.0 { -out } else { out };
                for i in 1..r {
                    let texel_at = p + d * (f64::from(i) / f64::from(r)) + out;
                    let w = {
                        let (e1, e2, dd) = (t[1] - t[0], t[2] - t[0], texel_at - t[0]);
                        let den = e1.x * e2.y - e1.y * e2.x;
                        let w1 = (dd.x * e2.y - dd.y * e2.x) / den;
                        let w2 = (e1.x * dd.y - e1.y * dd.x) / den;
                        [1.0 - w1 - w2, w1, w2]
                    };
                    let point = corners[0] * w[0] + corners[1] * w[1] + corners[2] * w[2];
                    let Some((g, wg)) = (0..mesh.face_count())
                        .filter(|&g| g != f)
                        .map(|g| (g, bary_of(g, point)))
                        .find(|(_, wg)| wg.iter().all(|&x| x >= 1e-6))
                    else {
                        continue; // beyond the mesh's boundary
                    };
                    let want = colors.eval_linear(g, Barycentric::new(wg[0], wg[1], wg[2]).unwrap());
                    let got = texel(&atlas, atlas.face_page[f], texel_at.x as u32, texel_at.y as u32);
                    worst = worst.max(got.max_abs_diff(want));
                    checked += 1;
                }
            }
        }
        match gutter {
            ViewerGutter::Unfolded => assert!(worst <= HALF_STEP, "unfolded: {worst}"),
            // The plane of the face itself: not the neighbour's colors (the test tells them apart).
            ViewerGutter::Extended => assert!(worst > 0.05, "extended: {worst}"),
        }
    }
    assert!(checked > 200, "{checked}");
}

#[test]
fn shelves_are_filled_before_the_next_row_of_their_class_begins() {
    // Blocks go in rows of one class across the page: a row ends only where the next block of
    // its class would not fit beside it (or the class changes), and rows never overlap. With
    // small pages, no page is wider or taller than allowed.
    let mut rng = Rng::new(19);
    let colors = random_test_colors::<Rgba16>(&mut rng, 4, 3);
    for max_page_size in [8192, 256] {
        let options = ViewerAtlasOptions { max_page_size, ..ViewerAtlasOptions::default() };
        let atlas = ViewerAtlas::build(&colors, &options).unwrap();
        assert!(
            atlas.page_sizes.iter().all(|&[w, h]| w <= max_page_size && h <= max_page_size),
            "{:?}",
            atlas.page_sizes
        );
        if max_page_size == 256 {
            assert!(atlas.page_sizes.len() > 1, "the small pages spill");
        }
        check_shelves(&atlas);
    }
}

fn check_shelves(atlas: &ViewerAtlas) {
    // Every block inside its page, and no page taller than its lowest block needs (up to the
    // viewer alignment, 2^VIEWER_ALIGN_LOG2).
    let align = 1u32 << meshcolors::atlas::viewer::VIEWER_ALIGN_LOG2;
    for (page, &[w, h]) in atlas.page_sizes.iter().enumerate() {
        let on_page = atlas.face_blocks.iter().filter(|b| b[0] as usize == page);
        let bottom = on_page.clone().map(|b| b[2] + b[3]).max().unwrap_or(0);
        assert!(on_page.clone().all(|b| b[1] + b[3] <= w), "page {page}: a block beyond the width {w}");
        assert!(bottom <= h && h < bottom + align, "page {page}: height {h} for blocks down to {bottom}");
    }
    let mut blocks: Vec<[u32; 4]> = atlas.face_blocks.clone();
    blocks.sort_unstable_by_key(|&[page, x, y, _]| (page, y, x));
    blocks.dedup();
    let mut rows: Vec<Vec<[u32; 4]>> = Vec::new();
    for b in blocks {
        match rows.last_mut() {
            Some(row) if row[0][0] == b[0] && row[0][2] == b[2] => row.push(b),
            _ => rows.push(vec![b]),
        }
    }
    assert!(rows.len() > 3, "{} rows", rows.len());
    for pair in rows.windows(2) {
        let (row, next) = (&pair[0], &pair[1]);
        let [page, _, top, side] = row[0];
        let width = atlas.page_sizes[page as usize][0];
        for (i, b) in row.iter().enumerate() {
            assert_eq!(b[3], side, "one class per row");
            assert_eq!(b[1], i as u32 * side, "blocks side by side from the left");
        }
        if next[0][0] == page {
            assert!(next[0][2] >= top + side, "rows overlap");
            if next[0][3] == side {
                let end = row.len() as u32 * side;
                assert!(end + side > width, "row at {top} ended at {end} of {width} with room for another block");
            }
        }
    }
}

#[test]
fn extended_gutters_hold_each_faces_own_plane_beyond_its_edges() {
    // Vertex colors: every face's field is one plane. The Extended gutter continues it, so
    // every texel of a block outside its faces (except an unpaired face's extrapolated
    // diagonal texels, checked elsewhere) holds the plane of the face on its side, clamped to
    // [0, 1] and quantised once. Positions come from the face's corner texels (affine).
    let mut rng = Rng::new(27);
    let colors = squeezed(vertex_colored(support::bunny(), &mut rng));
    let options = ViewerAtlasOptions { texel_density: Some(60.0), ..ViewerAtlasOptions::default() };
    let atlas = ViewerAtlas::build(&colors, &options).unwrap();
    let mesh = colors.mesh().clone();
    let n = mesh.face_count();
    let mut partner_of = std::collections::HashMap::new();
    for f in 0..n {
        partner_of.entry(atlas.face_blocks[f]).or_insert_with(Vec::new).push(f);
    }
    let (mut checked, mut worst) = (0usize, 0.0f64);
    for f in (0..n).step_by(7) {
        let t = corner_positions(&atlas, f);
        let r = f64::from(atlas.export_resolutions[f].segments());
        let paired = partner_of[&atlas.face_blocks[f]].len() == 2;
        let right = (0..3).find(|&c| (t[(c + 1) % 3] - t[c]).dot(t[(c + 2) % 3] - t[c]).abs() < 1e-9).unwrap();
        let v = mesh.faces()[f].map(|i| colors.vertex_samples()[i as usize].to_linear());
        let [page, bx, by, side] = atlas.face_blocks[f];
        let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
        let den = e1.x * e2.y - e1.y * e2.x;
        for py in by..by + side {
            for px in bx..bx + side {
                let d = DVec2::new(f64::from(px), f64::from(py)) - t[0];
                let w1 = (d.x * e2.y - d.y * e2.x) / den;
                let w2 = (e1.x * d.y - e1.y * d.x) / den;
                let w = [1.0 - w1 - w2, w1, w2];
                if w.iter().all(|&x| x >= -1e-9) || (paired && w[right] < -1e-9) {
                    continue; // the face's own texels, or the partner's side
                }
                let others = [(right + 1) % 3, (right + 2) % 3];
                let c3 = (w[right] + 1.0 / r).abs() < 1e-9 && others.iter().all(|&o| w[o] >= 1.0 / r - 1e-9);
                if !paired && c3 {
                    continue;
                }
                let plane = v[0] * w[0] + v[1] * w[1] + v[2] * w[2];
                let want = LinearRgba(plane.0.map(|x| x.clamp(0.0, 1.0)));
                worst = worst.max(texel(&atlas, page, px, py).max_abs_diff(want));
                checked += 1;
            }
        }
    }
    assert!(checked > 10_000, "{checked}");
    assert!(worst <= HALF_STEP + 1e-9, "{worst}");
}

#[test]
fn normal_texture_gives_the_bumped_normal_of_a_height_ramp_in_the_viewers_frame() {
    // A height linear in world space on the curved bunny (vertex normals, random
    // resolutions): the bake's clamped central differences of a linear field are exact where
    // they read the face's own texels only (everywhere but the diagonal a paired block's two
    // faces share, whose cells blend both faces' samples, folded), so every such lattice
    // texel must give, in the frame a viewer builds from the exported tangents
    // (three.js: normalized interpolations of T, B = w·normalize(N × T) and N), the bumped
    // normal normalize(n − depth·g) with g the world gradient made perpendicular to the
    // interpolated normal n along the face, up to the quantisation. Bound per texel: the
    // 8-bit step (|δm| ≤ √3/255 on the unit m, times the frame's condition), plus the 16-bit
    // heights (half a step of 1/65535 each, two per difference, per the face's smallest
    // stored texel spacing).
    use meshcolors::DVec3;
    use meshcolors::MipChain;
    use meshcolors::atlas::viewer::{NormalBake, ViewerTexels};
    use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
    let mut rng = Rng::new(91);
    let mesh = support::bunny();
    let res = support::random_resolutions(&mut rng, &mesh, 4);
    let mut colors = MeshColors::<Rgba16>::with_resolutions(Arc::new(mesh), res, LinearRgba::ZERO).unwrap();
    let dir = DVec3::new(0.6, 0.64, 0.48).normalize();
    let along: Vec<f64> = colors.mesh().positions().iter().map(|p| p.dot(dir)).collect();
    let lo = along.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = along.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let slope = 0.45 / (hi - lo); // heights in [0.52, 0.97]
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in keys {
        let h = 0.52 + slope * (support::sample_position(&colors, k).dot(dir) - lo);
        colors.set(k, LinearRgba([0.5, 0.0, h, 1.0])).unwrap();
    }
    let depth = 0.6 / slope; // a tilt of up to atan(0.6) where the ramp runs along the surface
    let normals: Vec<DVec3> = colors.mesh().vertex_normals().iter().map(|n| n.normalize()).collect();
    let chain = MipChain::new(colors.clone()).unwrap();
    let layout = Atlas::plan_layout(&chain, LayoutOptions::default(), TexelFormat::Rgba32Float).unwrap();
    let frames: Vec<_> = (0..colors.mesh().face_count()).map(|f| layout.face(f).frame).collect();
    let bake = NormalBake { normals: &normals, channel: 2, depth };
    let options = ViewerAtlasOptions::default();
    let atlas =
        ViewerAtlas::build_matching_texels(&colors, &options, &frames, ViewerTexels::Normals(bake), &mut |_| true)
            .unwrap();
    // The same layout as the colors' own.
    let plain = ViewerAtlas::build_matching(&colors, &options, &frames).unwrap();
    assert_eq!((&atlas.corner_texels, &atlas.page_sizes), (&plain.corner_texels, &plain.page_sizes));
    let tangents = atlas.corner_tangents(colors.mesh(), &normals);
    let mesh = colors.mesh();
    let mut partner = vec![usize::MAX; mesh.face_count()];
    let mut block_face = std::collections::HashMap::new();
    for (f, block) in atlas.face_blocks.iter().enumerate() {
        if let Some(&g) = block_face.get(block) {
            (partner[f], partner[g]) = (g, f);
        }
        block_face.insert(*block, f);
    }
    let (mut shared, mut paired) = (0usize, 0usize); // runtime-paired faces, texels left out
    let (mut worst, mut worst_ratio, mut count) = (0.0f64, 0.0f64, 0usize);
    for f in 0..mesh.face_count() {
        let vs = mesh.faces()[f].map(|v| v as usize);
        let p = vs.map(|v| mesh.positions()[v]);
        let uv: [DVec2; 3] = std::array::from_fn(|c| DVec2::from(atlas.corner_uv(f, c)));
        // The tangent convention, from the geometry: T along +u, perpendicular to N, unit;
        // w·(N × T) along −v (glTF's v runs down the image, the normal texture's +Y up).
        let (e1, e2, d1, d2) = (p[1] - p[0], p[2] - p[0], uv[1] - uv[0], uv[2] - uv[0]);
        let det = d1.perp_dot(d2);
        let (dpdu, dpdv) = ((e1 * d2.y - e2 * d1.y) / det, (e2 * d1.x - e1 * d2.x) / det);
        let n_face = e1.cross(e2).normalize();
        let corners: [[DVec3; 3]; 3] = std::array::from_fn(|c| {
            let [x, y, z, w] = tangents[f][c];
            let (n, t) = (normals[vs[c]], DVec3::new(x, y, z));
            assert!((t.length() - 1.0).abs() < 1e-12 && t.dot(n).abs() < 1e-12 && w.abs() == 1.0);
            // A paired block's faces share one +u direction (the sum of both faces' dP/du).
            let along = if partner[f] == usize::MAX { dpdu } else { dpdu + pair_dpdu(&atlas, mesh, partner[f]) };
            assert!(t.dot(along) > 0.0, "face {f}: tangent against +u");
            assert!(n_face.cross(dpdu).dot(-dpdv) * w > 0.0, "face {f}: bitangent against -v");
            [n, t, n.cross(t).normalize() * w]
        });
        let n_f = e1.cross(e2).normalize();
        let g_f = (dir - n_f * dir.dot(n_f)) * slope;
        let spacing = {
            // The face's smallest texel spacing: the smaller singular value of dP/d(texel).
            let [w, h] = atlas.page_sizes[atlas.face_page[f] as usize];
            let (a, b) = (dpdu / f64::from(w), dpdv / f64::from(h));
            let (aa, ab, bb) = (a.dot(a), a.dot(b), b.dot(b));
            (0.5 * (aa + bb - ((aa - bb).powi(2) + 4.0 * ab * ab).sqrt())).sqrt()
        };
        let r = atlas.export_resolutions[f].segments();
        let t = corner_positions(&atlas, f);
        let page = atlas.face_page[f];
        let width = atlas.page_sizes[page as usize][0];
        // The corner a face does not share with its runtime partner: the runtime cells along
        // the diagonal opposite it blend both faces' samples. At the stored resolution only
        // the diagonal's texels read them; a small face exported finer reads them within
        // `1 + R_stored / R_export` stored texels of it.
        let stored = colors.face_resolution(f).segments();
        let lone = frames[f].partner.map(|p| {
            paired += 1;
            (0..3).find(|&c| !mesh.faces()[p as usize].contains(&mesh.faces()[f][c])).unwrap()
        });
        let reach = if stored == r { 0.0 } else { 1.0 + f64::from(stored) / f64::from(r) };
        for (a, b) in lattice_points(r) {
            let w = Barycentric::from_lattice(r, a, b).weights();
            if lone.is_some_and(|c| w[c] * f64::from(stored) <= reach) {
                shared += 1;
                continue;
            }
            let q = t[0] * w[0] + t[1] * w[1] + t[2] * w[2];
            let at = ((q.y as u32 * width + q.x as u32) * 4) as usize;
            let m =
                DVec3::from_array(std::array::from_fn(|i| f64::from(atlas.pages[page as usize][at + i]) / 127.5 - 1.0));
            let mix = |k: usize| (corners[0][k] * w[0] + corners[1][k] * w[1] + corners[2][k] * w[2]).normalize();
            let (n, tan, bit) = (mix(0), mix(1), mix(2));
            let got = (tan * m.x + bit * m.y + n * m.z).normalize();
            let g = g_f - n_f * (g_f.dot(n) / n_f.dot(n));
            let want = (n - g * depth).normalize();
            let err = got.dot(want).clamp(-1.0, 1.0).acos();
            // The frame's condition: |M⁻¹| ≤ 1/σ_min, σ_min ≥ 1 − the frame's worst skew.
            let skew = tan.dot(bit).abs() + tan.dot(n).abs() + bit.dot(n).abs();
            let quantised = 3f64.sqrt() / 255.0 / (1.0 - skew).max(0.5);
            // Per stored texel (a finer export interpolates the stored samples).
            let stored_spacing = spacing * f64::from(r) / f64::from(stored);
            let heights = depth * 2.0 * (0.5 / 65535.0) * 2f64.sqrt() / stored_spacing / n_f.dot(n).abs();
            let bound = quantised + heights + 1e-9;
            worst = worst.max(err);
            worst_ratio = worst_ratio.max(err / bound);
            count += 1;
        }
    }
    eprintln!(
        "normal texture: {count} texels, worst {worst:.5} rad, {:.0} % of its bound ({paired} runtime-paired faces, {shared} texels by their diagonals left out)",
        100.0 * worst_ratio
    );
    assert!(paired > 0 && count > 2 * shared);
    assert!(worst_ratio <= 1.0, "worst {worst} at {:.2} of the bound", worst_ratio);
}

/// A face's `dP/du` in its viewer atlas's texture coordinates.
fn pair_dpdu(atlas: &ViewerAtlas, mesh: &meshcolors::Mesh, f: usize) -> meshcolors::DVec3 {
    let p = mesh.face_positions(f);
    let uv: [DVec2; 3] = std::array::from_fn(|c| DVec2::from(atlas.corner_uv(f, c)));
    let (e1, e2, d1, d2) = (p[1] - p[0], p[2] - p[0], uv[1] - uv[0], uv[2] - uv[0]);
    (e1 * d2.y - e2 * d1.y) / d1.perp_dot(d2)
}
