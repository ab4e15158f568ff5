//! The lit viewport (glTF metallic-roughness under the headlight and the environment) and the
//! one-channel views on lavapipe, against the f64 BRDF of the core (`meshcolors::brdf`).
//!
//! For each pixel the CPU casts the pixel centre's ray (f64, the same pinhole camera), finds
//! the face and barycentrics it hits, evaluates the base color and both material planes there
//! (bilinear on the face's atlas cell at level 0, the level the render is forced to), the
//! interpolated smooth normal and the view direction, and shades with
//! [`meshcolors::brdf::shade_viewport`]. Nothing expected comes from what the GPU wrote; its
//! face id only leaves out the pixels whose centre the rasteriser gave to another face.
//!
//! Bound per pixel, derived: one step of the 8-bit sRGB target, plus how far the f64 shade
//! moves (in target steps) when each input moves by its error on the GPU: the texels' RGBA16F
//! rounding twice (the texel and the bilinear blend, 2 · 2^-11 of a value at most 1) on each of
//! base color, roughness, metallic and emissive, and 2e-4 on the normal (snorm16 vertex
//! normals, f32 interpolation and normalisation).
#![expect(clippy::print_stderr, reason = "the measured figures are reported")]

use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::brdf::{PbrMaterial, ViewportLighting, shade_viewport};
use meshcolors::layers::{Channel, LayerStack, Material, MaterialPlanes, Plane};
use meshcolors::paint::Bvh;
use meshcolors::{DVec3, Filter, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16, SampleKey};
use meshcolors_render::{
    Camera, ChannelView, FilterMode, GpuScene, MeshRenderer, RenderSettings, SceneSource, Shading, ViewMode, bounds,
};
use meshcolors_tests::{PixelHit, gpu, hits_on_the_gpus_faces, write_png};

/// A document and a stack whose paint layer sets roughness, metallic and emissive from
/// smooth fields of the position (and height from `height`), over the base color `color`.
fn painted(
    mesh: &Arc<Mesh>,
    resolution: u64,
    color: impl Fn(DVec3) -> LinearRgba,
    fields: impl Fn(Channel, DVec3) -> Option<LinearRgba>,
) -> (MipChain<Rgba16>, LayerStack) {
    let r = Resolution::from_segments(resolution).unwrap();
    let mut document = MeshColors::<Rgba16>::new(mesh.clone(), r, LinearRgba::ZERO).unwrap();
    document.fill_with(&color).unwrap();
    let mut stack = LayerStack::new(Material::default()).unwrap();
    let layer = stack.add_paint("material", None).unwrap();
    for channel in [Channel::Roughness, Channel::Metallic, Channel::Emissive, Channel::Height] {
        // A scratch field over the same lattice gives each stored sample its value.
        let mut field = MeshColors::<Rgba16>::new(mesh.clone(), r, LinearRgba::ZERO).unwrap();
        if fields(channel, DVec3::ZERO).is_none() {
            continue;
        }
        field.fill_with(|p| fields(channel, p).unwrap()).unwrap();
        let mut keys: Vec<SampleKey> = Vec::new();
        document.for_each_key(|k| keys.push(k));
        let store = stack.layer_mut(layer).unwrap().paint_mut().unwrap().get_mut(channel);
        for k in keys {
            store.set(&document, k, field.get(k).unwrap()).unwrap();
        }
    }
    (MipChain::new(document).unwrap(), stack)
}

fn scene(
    renderer: &MeshRenderer,
    mesh: &Mesh,
    chain: &MipChain<Rgba16>,
    planes: &MaterialPlanes,
    format: TexelFormat,
) -> (Atlas, GpuScene) {
    let ctx = gpu();
    let atlas = Atlas::build(chain, LayoutOptions::default(), format).unwrap();
    let source = SceneSource {
        mesh,
        resolutions: chain.base().face_resolutions(),
        atlas: &atlas,
        chain: None,
        planes: Some(planes),
    };
    let scene = renderer.create_scene_from(&ctx.device, &ctx.queue, &source).unwrap();
    (atlas, scene)
}

fn srgb8(x: f64) -> f64 {
    meshcolors::linear_to_srgb(x.clamp(0.0, 1.0)) * 255.0
}

#[test]
fn lit_render_matches_the_f64_brdf() {
    let ctx = gpu();
    let renderer = MeshRenderer::new(&ctx.device);
    let mesh = Arc::new(meshcolors::assets::stanford_bunny());
    let (center, radius) = bounds(&mesh);
    // High-contrast base colors, roughness over its whole range (down to glossy), metal and
    // dielectric regions, a faint emission.
    let (chain, stack) = painted(
        &mesh,
        4,
        |p| {
            LinearRgba::new(
                0.5 + 0.45 * (40.0 * p.x).sin(),
                0.5 + 0.45 * (33.0 * p.y).cos(),
                0.5 + 0.4 * (27.0 * p.z).sin(),
                1.0,
            )
        },
        |channel, p| {
            let s = |k: f64, x: f64| 0.5 + 0.5 * (k * x).sin();
            let v = match channel {
                Channel::Roughness => 0.08 + 0.9 * s(25.0, p.x + p.z),
                Channel::Metallic => s(19.0, p.y),
                Channel::Emissive => return Some(LinearRgba::new(0.15 * s(31.0, p.z), 0.0, 0.1 * s(23.0, p.x), 1.0)),
                _ => return None,
            };
            Some(LinearRgba::new(v, v, v, 1.0))
        },
    );
    let planes = MaterialPlanes::build(&stack, &chain).unwrap();
    let (atlas, scene) = scene(&renderer, &mesh, &chain, &planes, TexelFormat::Rgba16Float);
    let size = [192u32, 160u32];
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let camera = Camera::framing(radius as f32, glam::Vec3::new(0.3, 0.25, 1.0));
    let settings = RenderSettings {
        filter: FilterMode::Trilinear,
        forced_level: Some(0.0),
        shading: Shading::Pbr,
        ..RenderSettings::default()
    };
    let image = renderer.render_image(ctx, &scene, &camera, &settings, size, [0.0; 4]).unwrap();
    let cap = renderer.capture(ctx, &scene, &camera, &settings, size).unwrap();
    let pinhole = camera.pinhole(center, size).unwrap();
    let eye = pinhole.eye();
    let bvh = Bvh::new(&mesh);
    let normals = mesh.vertex_normals();
    let lighting = ViewportLighting::DEFAULT;
    let eval = |chain: &MipChain<Rgba16>, face: usize, bary| {
        chain.eval(0, face, bary, Filter::AtlasBilinear(atlas.layout().face(face).frame)).unwrap().0
    };
    let shade = |base: [f64; 4], mat: [f64; 4], em: [f64; 4], n: DVec3, v: DVec3| {
        let m = PbrMaterial { base_color: [base[0], base[1], base[2]], roughness: mat[0], metallic: mat[1] };
        shade_viewport(n, v, &m, [em[0], em[1], em[2]], &lighting).map(srgb8)
    };
    let (mut compared, mut worst, mut worst_ratio, mut sum) = (0usize, 0.0f64, 0.0f64, 0.0f64);
    let mut expected_image = image.clone();
    let (hits, other) = hits_on_the_gpus_faces(&mesh, &bvh, &pinhole, &cap.ids);
    for PixelHit { x, y, index: i, hit } in hits {
        let face = hit.face as usize;
        let w = hit.bary.weights();
        let corners = mesh.faces()[face];
        let n = (0..3).fold(DVec3::ZERO, |a, c| a + normals[corners[c] as usize] * w[c]).normalize();
        let v = (eye - hit.position).normalize();
        let (base, mat, em) = (
            eval(&chain, face, hit.bary),
            eval(planes.chain(Plane::Material), face, hit.bary),
            eval(planes.chain(Plane::Emissive), face, hit.bary),
        );
        let expected = shade(base, mat, em, n, v);
        // The derived bound: each input moved by its GPU error.
        let texel = 2.0 * 2f64.powi(-11);
        let mut bound = [1.0f64; 3];
        let mut moved = |e: [f64; 3]| {
            for c in 0..3 {
                bound[c] += (e[c] - expected[c]).abs();
            }
        };
        for k in 0..3 {
            let bump = |mut a: [f64; 4]| {
                a[k] += texel * a[k].abs().max(1.0);
                a
            };
            moved(shade(bump(base), mat, em, n, v));
            moved(shade(base, mat, bump(em), n, v));
            if k < 2 {
                moved(shade(base, bump(mat), em, n, v));
            }
        }
        let tilt = n.any_orthonormal_vector();
        moved(shade(base, mat, em, (n + 2e-4 * tilt).normalize(), v));
        let got = image.pixels[i];
        for c in 0..3 {
            let err = (f64::from(got[c]) - expected[c]).abs();
            assert!(
                err <= bound[c],
                "pixel ({x}, {y}) face {face}, channel {c}: GPU {} against the f64 BRDF {:.2} (bound {:.2}); base {base:?}, material {mat:?}, emissive {em:?}",
                got[c],
                expected[c],
                bound[c]
            );
            worst = worst.max(err);
            worst_ratio = worst_ratio.max(err / bound[c]);
            sum += err;
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0..=255")]
            let e = expected[c].round() as u8;
            expected_image.pixels[i][c] = e;
        }
        compared += 1;
    }
    write_png("lit-pbr-gpu", &image);
    write_png("lit-pbr-f64", &expected_image);
    #[expect(clippy::cast_precision_loss, reason = "pixel counts")]
    let mean = sum / (3 * compared.max(1)) as f64;
    eprintln!(
        "lit PBR, bunny: {compared} pixels against the f64 BRDF, worst {worst:.2} of 255 ({:.0} % of its bound), mean {mean:.3}; {other} left out (centre on another face or off the mesh)",
        worst_ratio * 100.0
    );
    assert!(compared > 4000, "only {compared} pixels compared");
    assert!(other * 50 <= compared, "{other} pixels on another face than the ray's");
}

/// A height ramp on a flat grid: the normal view shows the bumped normal, which for a height
/// affine in the position is exact: `normalize(n - bump_height · ∇h)`.
#[test]
fn normal_view_shows_the_height_gradient() {
    let ctx = gpu();
    if !ctx.device.features().contains(wgpu::Features::FLOAT32_FILTERABLE) {
        panic!("lavapipe filters rgba32float; this adapter does not: {}", ctx.describe());
    }
    let renderer = MeshRenderer::new(&ctx.device);
    let mesh = Arc::new(meshcolors::procedural::grid(12, 12, 1.0 / 12.0));
    let (slope_x, slope_y) = (0.6, -0.3);
    let (chain, stack) = painted(
        &mesh,
        4,
        |_| LinearRgba::new(0.8, 0.8, 0.8, 1.0),
        |channel, p| {
            (channel == Channel::Height).then(|| {
                let h = 0.5 + 0.4 * (slope_x * (p.x - 0.5) + slope_y * (p.y - 0.5));
                LinearRgba::new(h, h, h, 1.0)
            })
        },
    );
    let planes = MaterialPlanes::build(&stack, &chain).unwrap();
    let (_, scene) = scene(&renderer, &mesh, &chain, &planes, TexelFormat::Rgba32Float);
    let size = [128u32, 128u32];
    // Straight down the +z axis at the grid, filling most of the view.
    let camera = Camera::framing(0.5, glam::Vec3::new(0.1, -0.15, 1.0)).dolly(0.55, 0.5);
    let bump = 0.5f32;
    let settings = RenderSettings {
        view: ViewMode::Channel(ChannelView::Normal),
        bump_height: bump,
        // Level 0: coarser levels of a linear height are linear only away from the boundary.
        forced_level: Some(0.0),
        ..RenderSettings::default()
    };
    let image = renderer.render_image(ctx, &scene, &camera, &settings, size, [0.0; 4]).unwrap();
    // ∇(bump · h) = bump · 0.4 · (slope_x, slope_y); the grid's normal is +z (towards the eye).
    let g = f64::from(bump) * 0.4;
    let n = DVec3::new(-g * slope_x, -g * slope_y, 1.0).normalize();
    let expected = [n.x, n.y, n.z].map(|c| (0.5 + 0.5 * c) * 255.0);
    let (mut compared, mut worst, mut off) = (0usize, 0.0f64, Vec::new());
    for (i, p) in image.pixels.iter().enumerate() {
        if p[3] == 0 {
            continue;
        }
        let err = (0..3).map(|c| (f64::from(p[c]) - expected[c]).abs()).fold(0.0, f64::max);
        // One step of the target, and the sRGB round trip of `display_value` (under one).
        if err > 2.0 {
            off.push((i as u32 % size[0], i as u32 / size[0], *p));
        }
        worst = worst.max(err);
        compared += 1;
    }
    write_png("lit-normal-view", &image);
    assert!(
        off.is_empty(),
        "{} pixels off the exact normal {expected:.1?}, first: {:?}",
        off.len(),
        &off[..off.len().min(8)]
    );
    eprintln!("normal view of a height ramp: {compared} pixels, worst {worst:.2} of 255 from the exact normal");
    assert!(compared > 5000, "only {compared} pixels on the grid");

    // The other channel views show their values (the stack's base: roughness 0.5, metallic 0).
    for (view, value) in [(ChannelView::Roughness, 0.5), (ChannelView::Metallic, 0.0)] {
        let s = RenderSettings { view: ViewMode::Channel(view), ..settings };
        let img = renderer.render_image(ctx, &scene, &camera, &s, size, [0.0; 4]).unwrap();
        let want = value * 255.0;
        for p in img.pixels.iter().filter(|p| p[3] != 0) {
            assert!((f64::from(p[0]) - want).abs() <= 1.0, "{} view: {} against {want}", view.name(), p[0]);
        }
    }
}

/// The mask view shows the weight of the mask the planes carry: a hidden layer's inverted mask
/// with a high-contrast field (a fine checker of sines, and every seventh face black), on the
/// bunny, against the mask's value evaluated here (bilinear on the face's atlas cell, level 0)
/// at the pixel centre's ray hit. The view writes the weight as the displayed value, so the
/// bound is one step of the target plus the RGBA16F rounding twice (texel and blend).
#[test]
fn mask_view_shows_the_shown_layers_mask() {
    use meshcolors::layers::Mask;
    let ctx = gpu();
    let renderer = MeshRenderer::new(&ctx.device);
    let mesh = Arc::new(meshcolors::assets::stanford_bunny());
    let (center, radius) = bounds(&mesh);
    let (chain, mut stack) = painted(&mesh, 4, |_| LinearRgba::new(0.6, 0.5, 0.4, 1.0), |_, _| None);
    // The weight the view must show, per stored sample: 1 − stored (the mask is inverted).
    let mut weight =
        MeshColors::<Rgba16>::new(mesh.clone(), Resolution::from_segments(4).unwrap(), LinearRgba::ZERO).unwrap();
    weight
        .fill_with(|p| {
            let w = 0.5 + 0.5 * (9.0 * p.x).sin() * (8.0 * p.y).cos();
            LinearRgba::new(w, w, w, 1.0)
        })
        .unwrap();
    let black: Vec<u32> = (0..mesh.face_count() as u32).step_by(7).collect();
    for k in meshcolors::layers::element_keys(&weight, &black).unwrap() {
        weight.set(k, LinearRgba::new(0.0, 0.0, 0.0, 1.0)).unwrap();
    }
    let hidden = stack.add_paint("hidden", None).unwrap();
    let mut mask = Mask::white();
    mask.inverted = true;
    let mut keys: Vec<SampleKey> = Vec::new();
    chain.base().for_each_key(|k| keys.push(k));
    for &k in &keys {
        let w = weight.get(k).unwrap().0[0];
        mask.samples.set(chain.base(), k, LinearRgba::new(1.0 - w, 1.0 - w, 1.0 - w, 1.0)).unwrap();
    }
    let layer = stack.layer_mut(hidden).unwrap();
    layer.visible = false;
    layer.mask = Some(mask);
    let planes = MaterialPlanes::build_showing(&stack, &chain, Some(hidden)).unwrap();
    let (atlas, scene) = scene(&renderer, &mesh, &chain, &planes, TexelFormat::Rgba16Float);
    let size = [192u32, 160u32];
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let camera = Camera::framing(radius as f32, glam::Vec3::new(-0.4, 0.2, 1.0));
    let settings = RenderSettings {
        filter: FilterMode::Trilinear,
        forced_level: Some(0.0),
        view: ViewMode::Channel(ChannelView::Mask),
        ..RenderSettings::default()
    };
    let image = renderer.render_image(ctx, &scene, &camera, &settings, size, [0.0; 4]).unwrap();
    let cap = renderer.capture(ctx, &scene, &camera, &settings, size).unwrap();
    let pinhole = camera.pinhole(center, size).unwrap();
    let bvh = Bvh::new(&mesh);
    let weight = MipChain::new(weight).unwrap();
    let bound = 1.0 + 255.0 * 2.0 * 2f64.powi(-11);
    let (mut compared, mut worst, mut dark, mut light) = (0usize, 0.0f64, 0usize, 0usize);
    for PixelHit { x, y, index: i, hit } in hits_on_the_gpus_faces(&mesh, &bvh, &pinhole, &cap.ids).0 {
        let face = hit.face as usize;
        let frame = atlas.layout().face(face).frame;
        let w = weight.eval(0, face, hit.bary, Filter::AtlasBilinear(frame)).unwrap().0[0];
        let got = image.pixels[i];
        for &shown in &got[..3] {
            let err = (f64::from(shown) - w * 255.0).abs();
            assert!(err <= bound, "pixel ({x}, {y}) face {face}: shown {shown} against the mask's {:.2}", w * 255.0);
            worst = worst.max(err);
        }
        dark += usize::from(w < 0.1);
        light += usize::from(w > 0.9);
        compared += 1;
    }
    write_png("lit-mask-view", &image);
    eprintln!("mask view, bunny: {compared} pixels against the mask, worst {worst:.2} of 255 (bound {bound:.2})");
    assert!(compared > 4000, "only {compared} pixels compared");
    assert!(dark > 100 && light > 100, "the field spans black ({dark}) and white ({light}) pixels");
}
