//! The two comparison paths: the software mesh color filter in the shader agrees with the
//! f64 linear reference, and with the hardware atlas path within the derived |D|/4 per cell;
//! the plain UV baseline samples the same level-0 texels.
#![expect(clippy::print_stderr, reason = "the measured figures are reported")]

use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::{Barycentric, Filter, LinearRgba, MeshColors, MipChain, Resolution, Rgba16, procedural};
use meshcolors_render::{Camera, FilterMode, MeshRenderer, RenderSettings, bounds, measure_subtexel_precision};
use meshcolors_tests::gpu;

fn bary_of(ids: [u32; 4]) -> Barycentric {
    let (w1, w2) = (f64::from(f32::from_bits(ids[2])), f64::from(f32::from_bits(ids[3])));
    Barycentric::new(1.0 - w1 - w2, w1, w2).unwrap_or(Barycentric::CENTROID)
}

fn mixed_sphere() -> (Arc<meshcolors::Mesh>, MipChain<Rgba16>) {
    let mesh = Arc::new(procedural::icosphere(2));
    let res: Vec<Resolution> =
        (0..mesh.face_count()).map(|f| Resolution::from_log2(((f * 7) % 5) as u8).unwrap()).collect();
    let mut colors = MeshColors::<Rgba16>::with_resolutions(mesh.clone(), res, LinearRgba::ZERO).unwrap();
    colors
        .fill_with(|p| {
            LinearRgba::new(
                0.5 + 0.5 * (11.0 * p.x).sin(),
                0.5 + 0.5 * (9.0 * p.y).cos(),
                0.5 + 0.5 * (13.0 * p.z).sin(),
                1.0,
            )
        })
        .expect("a finite field");
    (mesh, MipChain::new(colors).unwrap())
}

#[test]
fn software_filter_matches_the_reference_and_the_atlas_within_d_over_4() {
    let ctx = gpu();
    let (mesh, chain) = mixed_sphere();
    let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba16Float).unwrap();
    let renderer = MeshRenderer::new(&ctx.device);
    let mut scene =
        renderer.create_scene(&ctx.device, &ctx.queue, &atlas, &mesh, chain.base().face_resolutions()).unwrap();
    renderer.enable_software(&ctx.device, &ctx.queue, &mut scene, &chain).unwrap();
    let (_, radius) = bounds(&mesh);
    for (name, distance) in [("near", 1.0f32), ("far", 2.5)] {
        #[expect(clippy::cast_possible_truncation, reason = "render space")]
        let mut camera = Camera::framing(radius as f32, glam::Vec3::new(0.3, 0.5, 1.0));
        camera.eye *= distance;
        camera.far *= distance;
        let soft = RenderSettings { filter: FilterMode::Software, lighting: false, ..RenderSettings::default() };
        let hard = RenderSettings { filter: FilterMode::Trilinear, ..soft };
        let size = [160, 160];
        let sw = renderer.capture(ctx, &scene, &camera, &soft, size).unwrap();
        let hw = renderer.capture(ctx, &scene, &camera, &hard, size).unwrap();
        let (mut max_ref, mut max_hw, mut max_ratio, mut pixels) = (0.0f64, 0.0f64, 0.0f64, 0usize);
        for i in 0..sw.ids.pixels.len() {
            let Some(face) = sw.ids.pixels[i][0].checked_sub(1) else { continue };
            let face = face as usize;
            assert_eq!(sw.ids.pixels[i], hw.ids.pixels[i], "both paths see the same fragment and level");
            let level = f64::from(f32::from_bits(sw.ids.pixels[i][1]));
            let bary = bary_of(sw.ids.pixels[i]);
            let reference = chain.eval_trilinear(level, face, bary, Filter::Linear).unwrap();
            let gpu_sw = LinearRgba(sw.color.pixels[i].map(f64::from));
            let err_ref = gpu_sw.max_abs_diff(reference);
            assert!(err_ref < 2e-5, "{name}: software path {err_ref} from the f64 linear reference at pixel {i}");
            max_ref = max_ref.max(err_ref);
            // |atlas bilinear - linear| <= |D| / 4 per cell and level; blended by the same weights.
            let frame = atlas.layout().face(face).frame;
            let lo = level.floor();
            let d_bound = |l: usize| {
                let lv = chain.level(l).unwrap();
                let (_, [c00, c10, c01, c11]) = lv.atlas_cell(face, bary, frame);
                (c00 + c11 - c10 - c01).max_abs_diff(LinearRgba::ZERO) / 4.0
            };
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "a level index")]
            let l0 = lo as usize;
            let bound = if level > lo { d_bound(l0).max(d_bound(l0 + 1)) } else { d_bound(l0) };
            let diff = gpu_sw.max_abs_diff(LinearRgba(hw.color.pixels[i].map(f64::from)));
            // f16 texels on the hardware path: 2^-11 relative.
            assert!(
                diff <= bound + 2f64.powi(-11) + 2e-5,
                "{name}: pixel {i}: software vs atlas {diff} above |D|/4 = {bound}"
            );
            max_hw = max_hw.max(diff);
            if bound > 1e-3 {
                max_ratio = max_ratio.max(diff / bound);
            }
            pixels += 1;
        }
        eprintln!(
            "{name}: {pixels} pixels; software vs f64 linear reference max {max_ref:.2e}; software vs hardware atlas max {max_hw:.2e} (at most {max_ratio:.2} of |D|/4)"
        );
        assert!(pixels > 500);
    }
}

#[test]
fn plain_texture_baseline_samples_the_same_level_zero_texels_when_magnified() {
    let ctx = gpu();
    let (mesh, chain) = mixed_sphere();
    let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba16Float).unwrap();
    let renderer = MeshRenderer::new(&ctx.device);
    let mut scene =
        renderer.create_scene(&ctx.device, &ctx.queue, &atlas, &mesh, chain.base().face_resolutions()).unwrap();
    renderer.enable_plain_texture(&ctx.device, &ctx.queue, &mut scene, &atlas);
    let (_, radius) = bounds(&mesh);
    // Close enough that a texel covers several pixels: hardware level of detail 0.
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let mut camera = Camera::framing(radius as f32, glam::Vec3::new(0.0, 0.0, 1.0));
    camera.eye *= 0.3 / camera.eye.length() * radius as f32 * 3.0;
    camera.near = 1e-3;
    let plain = RenderSettings { filter: FilterMode::PlainTexture, lighting: false, ..RenderSettings::default() };
    let bilinear = RenderSettings { filter: FilterMode::Bilinear, ..plain };
    let size = [64, 64];
    let a = renderer.capture(ctx, &scene, &camera, &plain, size).unwrap();
    let b = renderer.capture(ctx, &scene, &camera, &bilinear, size).unwrap();
    let mut max = 0.0f32;
    let mut pixels = 0;
    for i in 0..a.color.pixels.len() {
        if a.ids.pixels[i][0] == 0 {
            continue;
        }
        pixels += 1;
        for c in 0..4 {
            max = max.max((a.color.pixels[i][c] - b.color.pixels[i][c]).abs());
        }
    }
    // The two paths normalise the same texel position by different texture widths (the plain
    // texture is level 0 alone, the atlas packs every level). Each path rounds the position
    // in f32 at most three times (the offset, the normalisation, the sampler's u * width),
    // each by 2^-24 of a coordinate below the texture size S: the positions differ by at most
    // 6 * 2^-24 * S per axis, moving the result by that times the largest difference g of
    // neighbouring level-0 texels per axis; and a quantised weight may round the other way in
    // each path: twice the device's bound.
    let precision = measure_subtexel_precision(ctx, TexelFormat::Rgba16Float).unwrap();
    let level0 = atlas.level(0);
    let texel = |layer: u32, x: u32, y: u32| {
        let at = level0.offset(layer, x, y, 8);
        TexelFormat::Rgba16Float.decode(&level0.data[at..at + 8])
    };
    let mut g = 0.0f64;
    for layer in 0..level0.layers {
        for y in 0..level0.height {
            for x in 0..level0.width {
                let c = texel(layer, x, y);
                for n in [
                    (x + 1 < level0.width).then(|| texel(layer, x + 1, y)),
                    (y + 1 < level0.height).then(|| texel(layer, x, y + 1)),
                ]
                .into_iter()
                .flatten()
                {
                    g = g.max(n.max_abs_diff(c));
                }
            }
        }
    }
    let packed = scene.atlas.packing().size;
    let extent = f64::from(packed[0].max(packed[1]).max(level0.width).max(level0.height));
    let bound = 2.0 * 6.0 * 2f64.powi(-24) * extent * g + 2.0 * precision.error_bound(g, g) + 1e-6;
    eprintln!(
        "plain baseline vs atlas bilinear when magnified: {pixels} pixels, max {max:.2e} (bound {bound:.2e}, neighbour difference {g:.3})"
    );
    assert!(pixels > 1000);
    assert!(f64::from(max) <= bound, "magnified, the plain texture is level 0 sampled bilinearly: {max} > {bound}");
    // Drawing a comparison path without its data is an error, not a panic.
    let bare = renderer.create_scene(&ctx.device, &ctx.queue, &atlas, &mesh, chain.base().face_resolutions()).unwrap();
    assert!(
        renderer.capture(ctx, &bare, &camera, &RenderSettings { filter: FilterMode::Software, ..plain }, size).is_err()
    );
}
