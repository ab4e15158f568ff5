//! Rendering, run time against error: every filter of the atlas in three texel formats, the
//! in-shader software mesh color filter and the plain UV-texture baseline, on a low-poly and
//! a dense mesh at about one megapixel. Frame time: median of frames rendered round-robin over
//! the modes (so that they are measured side by side), each a render pass into an offscreen
//! target submitted and waited for. Error: per covered pixel, the captured linear color
//! against the f64 mesh colors reference (`MipChain::eval_trilinear`, linear filter, at the
//! level of detail the shader chose), max and mean over pixels and channels.

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::{Barycentric, Filter, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};
use meshcolors_render::{
    Camera, DEPTH_FORMAT, FilterMode, GpuContext, GpuScene, IMAGE_FORMAT, MeshRenderer, RenderSettings, Target, bounds,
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
    views: &(wgpu::TextureView, wgpu::TextureView),
) -> f64 {
    let t = Instant::now();
    let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("bench frame") });
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("bench"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &views.0,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &views.1,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let target = Target::Display { color: IMAGE_FORMAT, depth: Some(DEPTH_FORMAT) };
        renderer.draw(&ctx.device, &mut pass, scene, filter, target).expect("draw");
    }
    ctx.queue.submit([encoder.finish()]);
    let _ = ctx
        .device
        .poll(wgpu::PollType::Wait { submission_index: None, timeout: Some(std::time::Duration::from_secs(120)) });
    t.elapsed().as_secs_f64()
}

fn texture(ctx: &GpuContext, format: wgpu::TextureFormat, size: [u32; 2]) -> wgpu::TextureView {
    ctx.device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("bench target"),
            size: wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&wgpu::TextureViewDescriptor::default())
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
    colors.fill_with(|p| {
        let q = (p - center) / radius;
        LinearRgba::new(
            0.5 + 0.45 * (23.0 * q.x).sin(),
            0.5 + 0.45 * (19.0 * q.y + 3.0 * q.z).cos(),
            0.5 + 0.45 * (29.0 * q.z).sin(),
            1.0,
        )
    });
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
            renderer.enable_plain_texture(&ctx.device, &ctx.queue, &mut scene, &atlas);
        }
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
            modes.push(Mode {
                name: "plain UV texture trilinear (baseline)".into(),
                scene: i,
                filter: FilterMode::PlainTexture,
            });
        }
    }
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let mut camera = Camera::framing(radius as f32, glam::Vec3::new(0.35, 0.25, 1.0));
    camera.eye *= 0.8;
    camera.near = (camera.eye.length() - radius as f32 * 1.5).max(camera.eye.length() * 1e-3);
    let views = (texture(ctx, IMAGE_FORMAT, size), texture(ctx, DEPTH_FORMAT, size));
    let settings = |filter| RenderSettings { filter, lighting: false, ..RenderSettings::default() };
    // Warm-up (pipelines, caches), then round-robin frames.
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); modes.len()];
    for m in &modes {
        let scene = &scenes[m.scene].1;
        renderer.prepare(&ctx.queue, scene, &camera, &settings(m.filter), size);
        frame(ctx, &renderer, scene, m.filter, &views);
    }
    progress(&format!("{name}: timing {} modes x {frames} frames", modes.len()));
    for _ in 0..frames {
        for (k, m) in modes.iter().enumerate() {
            let scene = &scenes[m.scene].1;
            renderer.prepare(&ctx.queue, scene, &camera, &settings(m.filter), size);
            times[k].push(frame(ctx, &renderer, scene, m.filter, &views));
        }
    }
    progress(&format!("{name}: errors against the f64 reference"));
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
        #[expect(clippy::cast_precision_loss, reason = "pixel counts")]
        let mean = if n > 0 { sum / (3 * n) as f64 } else { f64::NAN };
        rows.push(RenderRow {
            mesh: name.into(),
            faces: mesh.face_count(),
            mode: m.name.clone(),
            frame_s: t[t.len() / 2],
            max_error: max,
            mean_error: mean,
            pixels: n,
        });
    }
    Ok(rows)
}

/// CSV of the rows.
pub fn csv(rows: &[RenderRow]) -> String {
    let mut s = String::from("mesh,faces,mode,frame_s,max_error,mean_error,pixels\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            r.mesh, r.faces, r.mode, r.frame_s, r.max_error, r.mean_error, r.pixels
        );
    }
    s
}

/// Markdown of the rows, with each frame time as a ratio to the plain-texture baseline and to
/// the trilinear RGBA16F atlas of the same mesh.
pub fn markdown(rows: &[RenderRow], header: &str) -> String {
    let mut s = format!(
        "{header}\n\n| mesh | mode | frame (median) | × plain texture | × atlas trilinear rgba16f | max error | mean error |\n|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        let find =
            |prefix: &str| rows.iter().find(|x| x.mesh == r.mesh && x.mode.starts_with(prefix)).map(|x| x.frame_s);
        let plain = find("plain").unwrap_or(f64::NAN);
        let tri = find("atlas trilinear rgba16float").unwrap_or(f64::NAN);
        let _ = writeln!(
            s,
            "| {} ({} faces) | {} | {:.1} ms | {:.2} | {:.2} | {:.2e} | {:.2e} |",
            r.mesh,
            r.faces,
            r.mode,
            r.frame_s * 1e3,
            r.frame_s / plain,
            r.frame_s / tri,
            r.max_error,
            r.mean_error
        );
    }
    s
}

/// Runs the rendering benchmark on the bunny (R = 16) and, given its PLY, the dragon (R = 2),
/// at 1024 × 1024 on the first adapter wgpu finds (lavapipe on a machine without a GPU).
/// Returns the Markdown report and the CSV.
pub fn run(
    dragon: Option<&std::path::Path>,
    command: &str,
    progress: &mut dyn FnMut(&str),
) -> Result<(String, String), String> {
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
        15,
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
            7,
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
    Ok((markdown(&rows, &header), csv(&rows)))
}

/// The plot of frame time against mean error, one series per mesh.
pub fn plot_csv(csv_text: &str) -> Result<Vec<u8>, String> {
    let mut series: Vec<crate::plot::Series> = Vec::new();
    for line in csv_text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let [mesh, _, mode, frame, _, mean, _] = f.as_slice() else { continue };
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
        "Frame time against error (1024x1024, lavapipe)",
        "frame time (ms, median)",
        "mean error vs f64 reference",
        &series,
        (1100, 700),
        1e-8,
    )
}
