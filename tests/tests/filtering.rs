//! Every filter mode and atlas format on lavapipe against the core's CPU sampler: the capture
//! pass records per pixel what the shader looked up, the CPU redoes those lookups on the same
//! atlas, and the difference must stay within the bound derived from the measured sub-texel
//! precision of this device (`measure_subtexel_precision`).
#![expect(clippy::print_stderr, reason = "the measured errors are reported")]
#![expect(clippy::cast_precision_loss, reason = "percentages")]

use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::{LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16, SampleKey, procedural};
use meshcolors_render::{Camera, FilterMode, MeshRenderer, RenderSettings, bounds, measure_subtexel_precision};
use meshcolors_tests::mirror::Mirror;
use meshcolors_tests::{compare, gpu};

struct Case {
    name: &'static str,
    mesh: Arc<Mesh>,
    chain: MipChain<Rgba16>,
}

fn cases() -> Vec<Case> {
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let mut smooth =
        MeshColors::<Rgba16>::new(bunny.clone(), Resolution::from_segments(8).unwrap(), LinearRgba::ZERO).unwrap();
    smooth
        .fill_with(|p| {
            LinearRgba::new(
                0.5 + 0.5 * (9.0 * p.x).sin(),
                0.5 + 0.5 * (7.0 * p.y).cos(),
                0.5 + 0.4 * (5.0 * p.z).sin(),
                1.0,
            )
        })
        .expect("a finite field");
    // Mixed resolutions (1 to 16) and random colors on an icosphere: unpaired diagonals and R = 1 faces.
    let sphere = Arc::new(procedural::icosphere(2));
    let mut next = meshcolors_tests::xorshift(0x1234_5678_u64);
    let res: Vec<Resolution> =
        (0..sphere.face_count()).map(|_| Resolution::from_log2((next() % 5) as u8).unwrap()).collect();
    let mut mixed = MeshColors::<Rgba16>::with_resolutions(sphere.clone(), res, LinearRgba::ZERO).unwrap();
    let mut keys = Vec::new();
    mixed.for_each_key(|k| keys.push(k));
    for k in keys {
        #[expect(clippy::cast_precision_loss, reason = "random colors")]
        let mut c = || (next() % 1000) as f64 / 999.0;
        let color = LinearRgba::new(c(), c(), c(), 1.0);
        mixed.set(k, color).unwrap();
    }
    vec![
        Case { name: "bunny-r8", mesh: bunny, chain: MipChain::new(smooth).unwrap() },
        Case { name: "sphere-mixed", mesh: sphere, chain: MipChain::new(mixed).unwrap() },
    ]
}

#[test]
fn gpu_filtering_matches_the_cpu_sampler_within_the_measured_bound() {
    let ctx = gpu();
    let renderer = MeshRenderer::new(&ctx.device);
    let size = [160u32, 160u32];
    let mut report = String::from(
        "| case | view | filter | format | weights | pixels | max error | mean error |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut failures = Vec::new();
    for case in cases() {
        let (_, radius) = bounds(&case.mesh);
        #[expect(clippy::cast_possible_truncation, reason = "render space")]
        let radius = radius as f32;
        let near = Camera::framing(radius, glam::Vec3::new(0.4, 0.3, 1.0));
        let mut far = Camera::framing(radius, glam::Vec3::new(-1.0, 0.6, 0.2));
        far.eye *= 2.0;
        far.far *= 4.0;
        for format in TexelFormat::ALL {
            if format == TexelFormat::Rgba32Float && !ctx.device.features().contains(wgpu::Features::FLOAT32_FILTERABLE)
            {
                continue;
            }
            let precision = measure_subtexel_precision(ctx, format).unwrap();
            let atlas = Atlas::build(&case.chain, LayoutOptions::default(), format).unwrap();
            let scene = renderer
                .create_scene(&ctx.device, &ctx.queue, &atlas, &case.mesh, case.chain.base().face_resolutions())
                .unwrap();
            for (view, camera) in [("near", &near), ("far", &far)] {
                for filter in FilterMode::ALL {
                    let settings = RenderSettings { filter, lighting: false, ..RenderSettings::default() };
                    let cap = renderer.capture(ctx, &scene, camera, &settings, size).unwrap();
                    let mirror = Mirror {
                        atlas: &atlas,
                        precision,
                        max_anisotropy: settings.max_anisotropy,
                        texture_size: scene.atlas.packing().size,
                    };
                    let expected: Vec<Option<([f32; 4], f64)>> = (0..cap.color.pixels.len())
                        .map(|i| {
                            mirror.pixel(filter, cap.coord.pixels[i], cap.ids.pixels[i], cap.derivatives.pixels[i]).map(
                                |e| {
                                    #[expect(clippy::cast_possible_truncation, reason = "compared as f32")]
                                    let c = e.color.0.map(|x| x as f32);
                                    (c, e.bound + 2e-6)
                                },
                            )
                        })
                        .collect();
                    let label = format!("filtering-{}-{view}-{}-{}", case.name, filter.name(), format.name());
                    let stats = compare(&label, size, &cap.color.pixels, &expected);
                    let weights = precision.bits.map_or("exact".to_string(), |b| format!("{b} bits"));
                    report.push_str(&format!(
                        "| {} | {view} | {} | {} | {weights} | {} | {:.2e} | {:.2e} |\n",
                        case.name,
                        filter.name(),
                        format.name(),
                        stats.pixels,
                        stats.max,
                        stats.mean
                    ));
                    assert!(stats.pixels > 500, "{label}: only {} pixels covered", stats.pixels);
                    if stats.over_bound > 0 {
                        failures.push(format!(
                            "{label}: {} of {} pixels over the bound (max {:.3e})",
                            stats.over_bound, stats.pixels, stats.max
                        ));
                    }
                }
            }
        }
    }
    eprintln!("{report}");
    std::fs::write(meshcolors_tests::output_dir().join("filtering.md"), &report).unwrap();
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn partial_uploads_after_an_edit_equal_a_full_upload() {
    let ctx = gpu();
    let renderer = MeshRenderer::new(&ctx.device);
    let Case { mesh, mut chain, .. } = cases().remove(0);
    let mut atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba8Unorm).unwrap();
    let scene = renderer.create_scene(&ctx.device, &ctx.queue, &atlas, &mesh, chain.base().face_resolutions()).unwrap();
    let (_, radius) = bounds(&mesh);
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let camera = Camera::framing(radius as f32, glam::Vec3::new(0.4, 0.3, 1.0));
    let settings = RenderSettings { filter: FilterMode::Trilinear, lighting: false, ..RenderSettings::default() };
    let before = renderer.capture(ctx, &scene, &camera, &settings, [128, 128]).unwrap();
    // Paint every sample of the faces near one point red (a brush stamp), then upload only what changed.
    let centroid = |f: usize| {
        let [a, b, c] = mesh.face_positions(f);
        (a + b + c) / 3.0
    };
    let center = centroid(100);
    let faces: Vec<u32> = (0..mesh.face_count())
        .filter(|&f| centroid(f).distance(center) < 0.1 * radius)
        .map(|f| u32::try_from(f).unwrap())
        .collect();
    assert!(faces.len() > 5);
    let red = LinearRgba::new(1.0, 0.0, 0.0, 1.0);
    let (mut vs, mut es) = (Vec::new(), Vec::new());
    for &f in &faces {
        vs.extend(mesh.faces()[f as usize]);
        es.extend(mesh.face_edges(f as usize));
        for i in 0..chain.base().face_samples(f as usize).len() {
            chain.base_mut().set(SampleKey::Face { face: f, index: u32::try_from(i).unwrap() }, red).unwrap();
        }
    }
    for &v in &vs {
        chain.base_mut().set(SampleKey::Vertex(v), red).unwrap();
    }
    let update = atlas.apply_edit(&mut chain, &meshcolors::faces_seeing(&mesh, &vs, &es, &faces)).unwrap();
    let sent = scene.atlas.update(&ctx.queue, &atlas, &update);
    assert_eq!(sent, update.bytes);
    assert!(sent < atlas.byte_size(), "a partial update sends less than the whole atlas");
    let partial = renderer.capture(ctx, &scene, &camera, &settings, [128, 128]).unwrap();
    let fresh = renderer.create_scene(&ctx.device, &ctx.queue, &atlas, &mesh, chain.base().face_resolutions()).unwrap();
    let full = renderer.capture(ctx, &fresh, &camera, &settings, [128, 128]).unwrap();
    assert!(partial.color.pixels == full.color.pixels, "partial upload differs from a full upload");
    assert!(partial.color.pixels != before.color.pixels, "the edit is visible");
    eprintln!(
        "partial upload: {} rectangles, {sent} bytes of {} ({:.1} %)",
        update.rects.len(),
        atlas.byte_size(),
        100.0 * sent as f64 / atlas.byte_size() as f64
    );
}
