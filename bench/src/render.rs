//! Rendering, run time against error: every filter of the atlas in three texel formats, the
//! in-shader software mesh color filter and the plain UV-texture baseline, on a low-poly and
//! a dense mesh at about one megapixel. Frame time: median of frames rendered round-robin over
//! the modes (so that they are measured side by side), each a render pass into an offscreen
//! target submitted and waited for. Ratios: the median over rounds of the ratio of the two
//! modes' frames in the same round, which a load that drifts during the run (a shared
//! machine) moves far less than a ratio of medians. Error: per covered pixel, the captured linear color
//! against the f64 mesh colors reference (`MipChain::eval_trilinear`, linear filter, at the
//! level of detail the shader chose), max and mean over pixels and channels.

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::{Barycentric, Filter, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};
use meshcolors_render::{
    Camera, DEPTH_FORMAT, FilterMode, GpuContext, GpuScene, IMAGE_FORMAT, MeshRenderer, RenderSettings, bounds,
    offscreen_target,
};

/// One measured mode.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderRow {
    /// Mesh name.
    pub mesh: String,
    /// Triangles.
    pub faces: usize,
    /// Mode name ("trilinear rgba16float", "software", "plain texture", ...).
    pub mode: String,
    /// Median frame time, seconds.
    pub frame_s: f64,
    /// Median over rounds of frame / the same round's plain-texture frame of the same texel
    /// format (RGBA16F for the software filter).
    pub to_plain: f64,
    /// Median over rounds of frame / the same round's RGBA16F atlas trilinear frame.
    pub to_trilinear: f64,
    /// Max error against the f64 reference.
    pub max_error: f64,
    /// Mean error.
    pub mean_error: f64,
    /// Covered pixels.
    pub pixels: usize,
}

struct Mode {
    name: String,
    scene: usize,
    filter: FilterMode,
}

fn frame(
    ctx: &GpuContext,
    renderer: &MeshRenderer,
    scene: &GpuScene,
    filter: FilterMode,
    views: (&wgpu::TextureView, &wgpu::TextureView),
) -> f64 {
    let t = Instant::now();
    renderer.draw_offscreen(ctx, scene, filter, views, [0.0, 0.0, 0.0, 1.0]).expect("draw");
    let _ = ctx
        .device
        .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(std::time::Duration::from_secs(120)) });
    t.elapsed().as_secs_f64()
}

fn view(ctx: &GpuContext, format: wgpu::TextureFormat, size: [u32; 2]) -> wgpu::TextureView {
    offscreen_target(ctx, format, size, "bench target").create_view(&wgpu::TextureViewDescriptor::default())
}

/// Measures every mode on `mesh` with uniform resolution `r`, `frames` frames per mode.
pub fn measure(
    ctx: &GpuContext,
    name: &str,
    mesh: &Arc<Mesh>,
    r: Resolution,
    size: [u32; 2],
    frames: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<Vec<RenderRow>, String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let mut colors = MeshColors::<Rgba16>::new(mesh.clone(), r, LinearRgba::ZERO).map_err(|e| err(&e))?;
    let (center, radius) = bounds(mesh);
    colors
        .fill_with(|p| {
            let q = (p - center) / radius;
            LinearRgba::new(
                0.5 + 0.45 * (23.0 * q.x).sin(),
                0.5 + 0.45 * (19.0 * q.y + 3.0 * q.z).cos(),
                0.5 + 0.45 * (29.0 * q.z).sin(),
                1.0,
            )
        })
        .expect("a finite field");
    let chain = MipChain::new(colors).map_err(|e| err(&e))?;
    let renderer = MeshRenderer::new(&ctx.device);
    let mut scenes = Vec::new();
    for format in TexelFormat::ALL {
        let atlas = Atlas::build(&chain, LayoutOptions::default(), format).map_err(|e| err(&e))?;
        let mut scene = renderer
            .create_scene(&ctx.device, &ctx.queue, &atlas, mesh, chain.base().face_resolutions())
            .map_err(|e| err(&e))?;
        if format == TexelFormat::Rgba16Float {
            renderer.enable_software(&ctx.device, &ctx.queue, &mut scene, &chain).map_err(|e| err(&e))?;
        }
        renderer.enable_plain_texture(&ctx.device, &ctx.queue, &mut scene, &atlas);
        scenes.push((format, scene));
    }
    let mut modes = Vec::new();
    for (i, (format, _)) in scenes.iter().enumerate() {
        for (filter, fname) in [
            (FilterMode::Nearest, "nearest"),
            (FilterMode::Bilinear, "bilinear"),
            (FilterMode::Trilinear, "trilinear"),
            (FilterMode::Anisotropic, "anisotropic"),
        ] {
            modes.push(Mode { name: format!("atlas {fname} {}", format.name()), scene: i, filter });
        }
        if *format == TexelFormat::Rgba16Float {
            modes.push(Mode {
                name: "software mesh colors (in shader)".into(),
                scene: i,
                filter: FilterMode::Software,
            });
        }
        modes.push(Mode {
            name: format!("plain UV texture trilinear {} (baseline)", format.name()),
            scene: i,
            filter: FilterMode::PlainTexture,
        });
    }
    // For investigating one path: MESHCOLOR_RENDER_BENCH_ONLY=sub1,sub2 keeps the modes whose
    // names contain one of the substrings (ratios to modes left out print as NaN).
    if let Ok(only) = std::env::var("MESHCOLOR_RENDER_BENCH_ONLY") {
        let keep: Vec<&str> = only.split(',').filter(|s| !s.is_empty()).collect();
        modes.retain(|m| keep.iter().any(|k| m.name.contains(k)));
    }
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let camera = Camera::framing(radius as f32, glam::Vec3::new(0.35, 0.25, 1.0)).dolly(0.8, radius as f32);
    let (color, depth) = (view(ctx, IMAGE_FORMAT, size), view(ctx, DEPTH_FORMAT, size));
    let views = (&color, &depth);
    let settings = |filter| RenderSettings { filter, lighting: false, ..RenderSettings::default() };
    // Warm-up (pipelines, caches), then round-robin frames.
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); modes.len()];
    for m in &modes {
        let scene = &scenes[m.scene].1;
        renderer.prepare(&ctx.queue, scene, &camera, &settings(m.filter), size);
        frame(ctx, &renderer, scene, m.filter, views);
    }
    // MESHCOLOR_RENDER_BENCH_FRAMES=N: N frames per mode instead of the default.
    let frames = std::env::var("MESHCOLOR_RENDER_BENCH_FRAMES").ok().and_then(|f| f.parse().ok()).unwrap_or(frames);
    progress(&format!("{name}: timing {} modes x {frames} frames", modes.len()));
    for _ in 0..frames {
        for (k, m) in modes.iter().enumerate() {
            let scene = &scenes[m.scene].1;
            renderer.prepare(&ctx.queue, scene, &camera, &settings(m.filter), size);
            times[k].push(frame(ctx, &renderer, scene, m.filter, views));
        }
    }
    progress(&format!("{name}: errors against the f64 reference"));
    let position = |prefix: &str| modes.iter().position(|m| m.name.starts_with(prefix));
    let round_ratio = |k: usize, base: Option<usize>| {
        base.map_or(f64::NAN, |b| {
            let mut r: Vec<f64> = times[k].iter().zip(&times[b]).map(|(a, b)| a / b).collect();
            r.sort_by(f64::total_cmp);
            r[r.len() / 2]
        })
    };
    let trilinear = position("atlas trilinear rgba16float");
    let mut rows = Vec::new();
    for (k, m) in modes.iter().enumerate() {
        let scene = &scenes[m.scene].1;
        let cap = renderer.capture(ctx, scene, &camera, &settings(m.filter), size).map_err(|e| err(&e))?;
        let (mut max, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
        for (i, ids) in cap.ids.pixels.iter().enumerate() {
            let Some(face) = ids[0].checked_sub(1) else { continue };
            let level = f64::from(f32::from_bits(ids[1]));
            let (w1, w2) = (f64::from(f32::from_bits(ids[2])), f64::from(f32::from_bits(ids[3])));
            let bary = Barycentric::new(1.0 - w1 - w2, w1, w2).unwrap_or(Barycentric::CENTROID);
            let Ok(reference) = chain.eval_trilinear(level, face as usize, bary, Filter::Linear) else { continue };
            let got = cap.color.pixels[i];
            for (g, r) in got.iter().zip(reference.0).take(3) {
                let e = (f64::from(*g) - r).abs();
                max = max.max(e);
                sum += e;
            }
            n += 1;
        }
        let mut t = times[k].clone();
        t.sort_by(f64::total_cmp);
        let format = mode_format(&m.name).unwrap_or(TexelFormat::Rgba16Float.name());
        let plain = position(&format!("plain UV texture trilinear {format}"));
        #[expect(clippy::cast_precision_loss, reason = "pixel counts")]
        let mean = if n > 0 { sum / (3 * n) as f64 } else { f64::NAN };
        rows.push(RenderRow {
            mesh: name.into(),
            faces: mesh.face_count(),
            mode: m.name.clone(),
            frame_s: t[t.len() / 2],
            to_plain: round_ratio(k, plain),
            to_trilinear: round_ratio(k, trilinear),
            max_error: max,
            mean_error: mean,
            pixels: n,
        });
    }
    Ok(rows)
}

/// CSV of the rows.
pub fn csv(rows: &[RenderRow]) -> String {
    let mut s = String::from("mesh,faces,mode,frame_s,to_plain,to_trilinear,max_error,mean_error,pixels\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            r.mesh, r.faces, r.mode, r.frame_s, r.to_plain, r.to_trilinear, r.max_error, r.mean_error, r.pixels
        );
    }
    s
}

/// The texel format a mode name ends in or names ("... rgba8unorm ..."), if any.
fn mode_format(mode: &str) -> Option<&'static str> {
    TexelFormat::ALL.into_iter().map(TexelFormat::name).find(|f| mode.split(' ').any(|w| w == *f))
}

/// Markdown of the rows, with each frame time as a ratio to the plain-texture baseline of the
/// same texel format (RGBA16F for the software filter) and to the trilinear RGBA16F atlas of
/// the same mesh, each the median of per-round ratios.
pub fn markdown(rows: &[RenderRow], header: &str) -> String {
    let mut s = format!(
        "{header}\n\n| mesh | mode | frame (median) | × plain texture, same format | × atlas trilinear rgba16f | max error | mean error |\n|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "| {} ({} faces) | {} | {:.1} ms | {:.2} | {:.2} | {:.2e} | {:.2e} |",
            r.mesh,
            r.faces,
            r.mode,
            r.frame_s * 1e3,
            r.to_plain,
            r.to_trilinear,
            r.max_error,
            r.mean_error
        );
    }
    s
}

/// Runs the rendering benchmark on the bunny (R = 16) and, given its PLY, the dragon (R = 2),
/// at 1024 × 1024 on the first adapter wgpu finds (lavapipe on a machine without a GPU).
/// Returns the Markdown report, the CSV and the plot.
pub fn run(
    dragon: Option<&std::path::Path>,
    command: &str,
    progress: &mut dyn FnMut(&str),
) -> Result<crate::Report, String> {
    let ctx = pollster::block_on(GpuContext::headless(
        wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12,
        false,
    ))
    .map_err(|e| format!("no GPU adapter (install mesa-vulkan-drivers for lavapipe): {e}"))?;
    progress(&format!("adapter: {}", ctx.describe()));
    let size = [1024, 1024];
    let mut rows = Vec::new();
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    rows.extend(measure(
        &ctx,
        "Stanford bunny",
        &bunny,
        Resolution::from_segments(16).map_err(|e| e.to_string())?,
        size,
        40,
        progress,
    )?);
    if let Some(path) = dragon {
        let bytes = std::fs::read(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
        let mut imported = meshcolors_io::read_ply(&bytes).map_err(|e| e.to_string())?;
        imported.weld();
        imported.drop_repeated_vertex_faces();
        let mesh = Arc::new(imported.to_mesh().map_err(|e| e.to_string())?);
        rows.extend(measure(
            &ctx,
            "Stanford dragon",
            &mesh,
            Resolution::from_segments(2).map_err(|e| e.to_string())?,
            size,
            15,
            progress,
        )?);
    }
    let header = format!(
        "# Rendering: frame time against error\n\nMachine: {}; adapter: {}. Command: `{command}`.\n\n\
         {} × {} pixels, unlit, camera framing the mesh; frame = one render pass into an offscreen target, \
         submitted and waited for (median of frames rendered round-robin over the modes). Error: captured \
         linear color against the f64 mesh colors reference (linear filter, trilinear between the two \
         levels the shader chose), over covered pixels and RGB channels. Bunny at R = 16, dragon at R = 2.",
        crate::machine_description(),
        ctx.describe(),
        size[0],
        size[1]
    );
    let csv = csv(&rows);
    let plot = Some(plot_csv(&csv, &ctx.adapter_info.name));
    Ok(crate::Report { markdown: markdown(&rows, &header), csv, plot })
}

/// The adapter's name in a report's header ("adapter: NAME (backend, ..."), for redrawing the
/// plot of a stored report.
pub fn adapter_of_markdown(md: &str) -> Option<&str> {
    let rest = &md[md.find("adapter: ")? + "adapter: ".len()..];
    // The name ends where the description's last parenthesised group (backend, type, driver) opens.
    let end = rest
        .find(" (Vulkan")
        .or_else(|| rest.find(" (Metal"))
        .or_else(|| rest.find(" (Dx12"))
        .or_else(|| rest.find(" (Gl"))?;
    Some(&rest[..end])
}

/// The plot of frame time against mean error, one series per mesh, titled with the adapter.
pub fn plot_csv(csv_text: &str, adapter: &str) -> Result<Vec<u8>, String> {
    let mut series: Vec<crate::plot::Series> = Vec::new();
    for line in csv_text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let [mesh, _, mode, frame, _, _, _, mean, _] = f.as_slice() else { continue };
        let (Ok(frame), Ok(mean)) = (frame.parse::<f64>(), mean.parse::<f64>()) else { continue };
        let name = (*mesh).to_string();
        if !series.iter().any(|s| s.name == name) {
            series.push(crate::plot::Series { name: name.clone(), points: Vec::new() });
        }
        if let Some(s) = series.iter_mut().find(|s| s.name == name) {
            s.points.push((frame * 1e3, mean, crate::plot::short_mode(mode)));
        }
    }
    crate::plot::scatter(
        &format!("Frame time against error (1024x1024, {adapter})"),
        "frame time (ms, median)",
        "mean error vs f64 reference",
        &series,
        (1100, 700),
        1e-8,
    )
}
