//! Seams on the GPU: pixels on either side of shared edges between faces of very different
//! resolution and size, at several mip levels and with trilinear filtering, differ no more
//! than the f64 reference says they should (plus the measured sampler bound), and the level
//! of detail does not jump at edges more than it varies inside faces. Also: every GPU pixel
//! is the f64 reference at its surface point, within the coordinate precision of f32.
#![expect(clippy::print_stderr, reason = "the measured figures are reported")]

use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::{Barycentric, DVec3, Filter, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};
use meshcolors_render::{
    Camera, FilterMode, LodMode, MeshRenderer, RenderSettings, bounds, measure_subtexel_precision,
};
use meshcolors_tests::gpu;
use meshcolors_tests::mirror::{Mirror, gradients};

/// A planar strip: thin faces at R = 32 beside wide faces at R = 1, sharing edges.
fn strip() -> (Arc<Mesh>, MipChain<Rgba16>) {
    let xs = [0.0, 0.05, 0.1, 0.15, 0.2, 1.2, 2.2, 2.25, 2.3, 3.3];
    let ys = [0.0, 0.5, 1.0, 1.5];
    let mut positions = Vec::new();
    for &y in &ys {
        for &x in &xs {
            positions.push(DVec3::new(x, y, 0.0));
        }
    }
    let n = xs.len() as u32;
    let mut faces = Vec::new();
    let mut res = Vec::new();
    for j in 0..(ys.len() as u32 - 1) {
        for i in 0..n - 1 {
            let (a, b, c, d) = (j * n + i, j * n + i + 1, (j + 1) * n + i + 1, (j + 1) * n + i);
            let thin = xs[i as usize + 1] - xs[i as usize] < 0.5;
            let r = Resolution::from_segments(if thin { 32 } else { 1 }).unwrap();
            faces.push([a, b, c]);
            faces.push([a, c, d]);
            res.extend([r, r]);
        }
    }
    let mesh = Arc::new(Mesh::new(positions, faces).unwrap());
    let mut colors = MeshColors::<Rgba16>::with_resolutions(mesh.clone(), res, LinearRgba::ZERO).unwrap();
    colors
        .fill_with(|p| {
            LinearRgba::new(
                0.5 + 0.45 * (40.0 * p.x).sin(),
                0.5 + 0.45 * (30.0 * p.y).cos(),
                0.5 + 0.3 * (7.0 * (p.x + p.y)).sin(),
                1.0,
            )
        })
        .expect("a finite field");
    (mesh, MipChain::new(colors).unwrap())
}

fn bary_of(ids: [u32; 4]) -> Barycentric {
    let (w1, w2) = (f64::from(f32::from_bits(ids[2])), f64::from(f32::from_bits(ids[3])));
    Barycentric::new(1.0 - w1 - w2, w1, w2).unwrap_or(Barycentric::CENTROID)
}

/// The f64 reference of the anisotropic filter at a surface point: the shader's taps along
/// the footprint's major axis (from the pixel's coordinate derivatives, as the shader takes
/// them), each clamped into the face as the shader clamps it, evaluated on the mesh colors
/// (atlas-bilinear in the face's frame, blended between the two levels), and averaged. The
/// values come from the mesh colors, not from the atlas's texels, so a seam in the atlas shows.
fn anisotropic_reference(
    mirror: &Mirror<'_>,
    chain: &MipChain<Rgba16>,
    face: usize,
    bary: Barycentric,
    level: f64,
    derivatives: [f32; 4],
) -> LinearRgba {
    let atlas = mirror.atlas;
    let frame = atlas.layout().face(face).frame;
    let (dx, dy) = (
        [f64::from(derivatives[0]), f64::from(derivatives[1])],
        [f64::from(derivatives[2]), f64::from(derivatives[3])],
    );
    let (lx, ly) = (dx[0].hypot(dx[1]), dy[0].hypot(dy[1]));
    let major = if ly > lx { dy } else { dx };
    let ratio = lx.max(ly) / lx.min(ly).max(1e-30);
    let taps = ratio.ceil().clamp(1.0, f64::from(mirror.max_anisotropy.max(1)));
    #[expect(clippy::cast_precision_loss, reason = "few levels")]
    let top = (chain.level_count() - 1) as f64;
    let level = level.clamp(0.0, top);
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "a small level")]
    let (l0, frac) = (level.floor() as usize, level - level.floor());
    let corners = |l: usize| {
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
            .map(|w| atlas.face_position(face, Barycentric::new(w[0], w[1], w[2]).unwrap(), l))
    };
    // Barycentric weights of texel position `p` at level `l` (any, inside or not).
    let weights_at = |p: [f64; 2], l: usize| {
        let [c0, c1, c2] = corners(l);
        let (ax, ay, bx, by) = (c1[0] - c0[0], c1[1] - c0[1], c2[0] - c0[0], c2[1] - c0[1]);
        let det = ax * by - ay * bx;
        let (px, py) = (p[0] - c0[0], p[1] - c0[1]);
        let (w1, w2) = ((px * by - py * bx) / det, (ax * py - ay * px) / det);
        [1.0 - w1 - w2, w1, w2]
    };
    let position_at = |w: [f64; 3], l: usize| {
        let [c0, c1, c2] = corners(l);
        [w[0] * c0[0] + w[1] * c1[0] + w[2] * c2[0], w[0] * c0[1] + w[1] * c1[1] + w[2] * c2[1]]
    };
    let p0 = atlas.face_position(face, bary, 0);
    let mut sum = LinearRgba::ZERO;
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "a tap count")]
    let n = taps as u32;
    for i in 0..n {
        let t = (f64::from(i) + 0.5) / taps - 0.5;
        let w = weights_at([p0[0] + t * major[0], p0[1] + t * major[1]], 0);
        let mut tap = LinearRgba::ZERO;
        for (l, share) in [(l0, 1.0 - frac), ((l0 + 1).min(top as usize), frac)] {
            if share == 0.0 {
                continue;
            }
            #[expect(clippy::cast_possible_truncation, reason = "texel positions")]
            let p = position_at(w, l).map(|x| x as f32);
            #[expect(clippy::cast_possible_truncation, reason = "a small level")]
            let clamped = mirror.clamp_to_face(p, face, l as u32);
            let wc = weights_at(clamped.map(f64::from), l).map(|x| x.max(0.0));
            let b = Barycentric::new(wc[0], wc[1], wc[2]).unwrap_or(Barycentric::CENTROID);
            tap += chain.eval(l, face, b, Filter::AtlasBilinear(frame)).unwrap() * share;
        }
        sum += tap;
    }
    sum * (1.0 / taps)
}

fn shares_edge(mesh: &Mesh, a: usize, b: usize) -> bool {
    let (ea, eb) = (mesh.face_edges(a), mesh.face_edges(b));
    ea.iter().any(|e| eb.contains(e))
}

#[test]
fn no_seams_across_edges_between_very_different_faces() {
    let ctx = gpu();
    let (mesh, chain) = strip();
    // RGBA32F where the device filters it, so that texel rounding does not hide a seam.
    let format = if ctx.device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
        TexelFormat::Rgba32Float
    } else {
        TexelFormat::Rgba16Float
    };
    let texel_rounding = if format == TexelFormat::Rgba32Float { 1e-7 } else { 2f64.powi(-11) };
    let atlas = Atlas::build(&chain, LayoutOptions::default(), format).unwrap();
    let precision = measure_subtexel_precision(ctx, format).unwrap();
    let renderer = MeshRenderer::new(&ctx.device);
    let scene = renderer.create_scene(&ctx.device, &ctx.queue, &atlas, &mesh, chain.base().face_resolutions()).unwrap();
    let (_, radius) = bounds(&mesh);
    let size = [256u32, 160u32];
    let mut report = String::new();
    // Coarser levels through a level-of-detail bias, so that the strip stays large on screen.
    for (distance, lod_bias, lod_mode, filter) in [
        (1.0f32, 0.0f32, LodMode::Consistent, FilterMode::Trilinear),
        (1.0, 2.5, LodMode::Consistent, FilterMode::Trilinear),
        (1.5, 4.5, LodMode::Consistent, FilterMode::Trilinear),
        (1.0, 1.5, LodMode::Derivatives, FilterMode::Trilinear),
        (1.0, 0.0, LodMode::Consistent, FilterMode::Anisotropic),
        (1.0, 2.5, LodMode::Consistent, FilterMode::Anisotropic),
    ] {
        #[expect(clippy::cast_possible_truncation, reason = "render space")]
        let mut camera = Camera::framing(radius as f32, glam::Vec3::new(0.15, -0.35, 1.0));
        camera.eye *= distance;
        camera.far *= distance * 2.0;
        let settings = RenderSettings { filter, lighting: false, lod_mode, lod_bias, ..RenderSettings::default() };
        let cap = renderer.capture(ctx, &scene, &camera, &settings, size).unwrap();
        let mirror = Mirror {
            atlas: &atlas,
            precision,
            max_anisotropy: settings.max_anisotropy,
            texture_size: scene.atlas.packing().size,
        };
        let (w, h) = (size[0] as usize, size[1] as usize);
        let (mut worst_excess, mut cross_pairs) = (0.0f64, 0usize);
        let (mut max_jump_cross, mut max_jump_inside) = (0.0f32, 0.0f32);
        let mut levels = (f32::MAX, 0.0f32);
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let Some(fa) = cap.ids.pixels[i][0].checked_sub(1) else { continue };
                let la = f32::from_bits(cap.ids.pixels[i][1]);
                levels = (levels.0.min(la), levels.1.max(la));
                for j in [i + 1, i + w] {
                    if (j == i + 1 && x + 1 == w) || j >= w * h {
                        continue;
                    }
                    let Some(fb) = cap.ids.pixels[j][0].checked_sub(1) else { continue };
                    let jump = (la - f32::from_bits(cap.ids.pixels[j][1])).abs();
                    if fa == fb {
                        max_jump_inside = max_jump_inside.max(jump);
                        continue;
                    }
                    if !shares_edge(&mesh, fa as usize, fb as usize) {
                        continue;
                    }
                    cross_pairs += 1;
                    max_jump_cross = max_jump_cross.max(jump);
                    // What the reference says the two pixels differ by, at their own surface points and levels.
                    let reference = |k: usize, face: usize| {
                        let level = f64::from(f32::from_bits(cap.ids.pixels[k][1]));
                        let frame = atlas.layout().face(face).frame;
                        let bary = bary_of(cap.ids.pixels[k]);
                        if filter == FilterMode::Anisotropic {
                            anisotropic_reference(&mirror, &chain, face, bary, level, cap.derivatives.pixels[k])
                        } else {
                            chain.eval_trilinear(level, face, bary, Filter::AtlasBilinear(frame)).unwrap()
                        }
                    };
                    let ref_diff = reference(i, fa as usize).max_abs_diff(reference(j, fb as usize));
                    let gpu_diff = (0..4)
                        .map(|c| f64::from((cap.color.pixels[i][c] - cap.color.pixels[j][c]).abs()))
                        .fold(0.0, f64::max);
                    let bound_of = |k: usize| {
                        mirror
                            .pixel(filter, cap.coord.pixels[k], cap.ids.pixels[k], cap.derivatives.pixels[k])
                            .map_or(0.0, |e| e.bound)
                    };
                    // The captured barycentrics are f32: 1e-3 texel of position, times the local texel differences.
                    let page = 0;
                    let [px, py] = atlas.face_position(fa as usize, bary_of(cap.ids.pixels[i]), 0);
                    let (gx, gy) = gradients(&atlas, 0, page, px, py);
                    let slack = 1e-3 * (gx + gy) + 2.0 * texel_rounding + 1e-6;
                    let excess = gpu_diff - (ref_diff + bound_of(i) + bound_of(j) + slack);
                    worst_excess = worst_excess.max(excess);
                }
            }
        }
        let line = format!(
            "{filter:?}, distance x{distance} bias {lod_bias} {lod_mode:?}: levels {:.2}..{:.2}, {cross_pairs} pixel pairs across edges, level jump across edges {max_jump_cross:.4} vs inside faces {max_jump_inside:.4}, worst excess of the GPU's cross-edge difference over the reference's {worst_excess:.2e}\n",
            levels.0, levels.1
        );
        eprint!("{line}");
        report.push_str(&line);
        assert!(cross_pairs > 100, "the view must straddle many edges");
        assert!(worst_excess <= 0.0, "{line}");
        if lod_mode == LodMode::Consistent && filter == FilterMode::Trilinear {
            // The consistent level is a smooth function of the surface point: an edge adds no
            // jump. (The anisotropic filter's level also drops by log2 of its tap count, which
            // changes in steps.)
            assert!(max_jump_cross <= 1.5 * max_jump_inside + 1e-3, "{line}");
        }
    }
    std::fs::write(meshcolors_tests::output_dir().join("seams.md"), report).unwrap();
}

#[test]
fn gpu_pixels_are_the_f64_reference_at_their_surface_points() {
    let ctx = gpu();
    let (mesh, chain) = strip();
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let mut b =
        MeshColors::<Rgba16>::new(bunny.clone(), Resolution::from_segments(4).unwrap(), LinearRgba::ZERO).unwrap();
    b.fill_with(|p| LinearRgba::new(0.5 + 0.5 * (5.0 * p.x).sin(), 0.5 + 0.5 * (5.0 * p.y).sin(), 0.5, 1.0))
        .expect("a finite field");
    let renderer = MeshRenderer::new(&ctx.device);
    for (name, mesh, chain) in [("strip", mesh, chain), ("bunny", bunny, MipChain::new(b).unwrap())] {
        let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba16Float).unwrap();
        let scene =
            renderer.create_scene(&ctx.device, &ctx.queue, &atlas, &mesh, chain.base().face_resolutions()).unwrap();
        let (_, radius) = bounds(&mesh);
        #[expect(clippy::cast_possible_truncation, reason = "render space")]
        let camera = Camera::framing(radius as f32, glam::Vec3::new(0.2, 0.3, 1.0));
        let settings = RenderSettings { filter: FilterMode::Bilinear, lighting: false, ..RenderSettings::default() };
        let cap = renderer.capture(ctx, &scene, &camera, &settings, [160, 160]).unwrap();
        let (mut max_pos, mut max_err, mut pixels) = (0.0f64, 0.0f64, 0usize);
        for i in 0..cap.ids.pixels.len() {
            let Some(face) = cap.ids.pixels[i][0].checked_sub(1) else { continue };
            let face = face as usize;
            let bary = bary_of(cap.ids.pixels[i]);
            // Where the f64 layout puts this surface point, against where the GPU sampled.
            let [x, y] = atlas.face_position(face, bary, 0);
            let c = cap.coord.pixels[i];
            let (gx, gy) = (f64::from(c[0] + c[2]), f64::from(c[1] + c[3]));
            let dpos = (x - gx).abs().max((y - gy).abs());
            max_pos = max_pos.max(dpos);
            let reference = chain.eval(0, face, bary, Filter::AtlasBilinear(atlas.layout().face(face).frame)).unwrap();
            let err = (0..4).map(|k| (f64::from(cap.color.pixels[i][k]) - reference.0[k]).abs()).fold(0.0, f64::max);
            let page = atlas.layout().blocks()[atlas.layout().face(face).block as usize].page;
            let (tx, ty) = gradients(&atlas, 0, page, x, y);
            // f16 texels (relative 2^-11) plus the position difference times the texel differences.
            let bound = 2f64.powi(-11) + dpos * (tx + ty) + 1e-6;
            assert!(err <= bound, "{name}: pixel {i} error {err} above {bound} (position off by {dpos} texels)");
            max_err = max_err.max(err);
            pixels += 1;
        }
        eprintln!(
            "{name}: {pixels} pixels, GPU position vs f64 layout within {max_pos:.2e} texels, GPU vs f64 reference within {max_err:.2e}"
        );
        assert!(max_pos < 1e-2, "{name}: interpolated coordinates off by {max_pos} texels");
        assert!(pixels > 1000);
    }
}
