//! Rendering, run time against error: every filter of the atlas in three texel formats, the
//! in-shader software mesh color filter and the plain UV-texture baseline, on the bunny (R =
//! 16, and at mixed R = 2 / 16 in patches), and the 871k dragon (R = 2), each from three views
//! (close-up, about 1:1, minified; [`crate::render_truth`]) at about one megapixel.
//!
//! Frame time: median of frames rendered round-robin over the modes (so that they are measured
//! side by side), each a render pass into an offscreen target submitted and waited for.
//! Ratios: the median over rounds of the ratio of the two modes' frames in the same round,
//! which a load that drifts during the run (a shared machine) moves far less than a ratio of
//! medians.
//!
//! Error: every mode is scored against the same ground truth per view (f64, 16 × 16 jittered
//! rays per pixel, the mesh colors linear filter at the finest level), at the pixels it scores;
//! per pixel the largest error over R, G and B, in linear light and in 8-bit sRGB display units
//! (both sides rounded to bytes as a display shows them); max, mean, RMS and 99th percentile
//! over those pixels. Nothing the GPU wrote goes into the truth; its coverage only leaves out
//! pixels the rasteriser did not cover.

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::paint::Bvh;
use meshcolors::{LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16, linear_to_srgb8};
use meshcolors_render::{
    Camera, DEPTH_FORMAT, FilterMode, GpuContext, GpuScene, IMAGE_FORMAT, LodMode, MeshRenderer, RenderSettings,
    bounds, offscreen_target,
};

use crate::render_truth::{BenchView, ErrorStats, TRUTH_PIXELS, ViewTruth, pinhole, view_truth, views};

/// One measured mode in one view.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderRow {
    /// Mesh name.
    pub mesh: String,
    /// Triangles.
    pub faces: usize,
    /// View name ("close", "1:1", "minified").
    pub view: String,
    /// Median pixels per texel of the view, measured from the geometry.
    pub pixels_per_texel: f64,
    /// Mode name ("atlas trilinear rgba16float", "software mesh colors (in shader)", ...).
    pub mode: String,
    /// Median frame time, seconds.
    pub frame_s: f64,
    /// Median over rounds of frame / the same round's plain-texture frame of the same texel
    /// format (RGBA16F for the software filter).
    pub to_plain: f64,
    /// Median over rounds of frame / the same round's RGBA16F atlas trilinear frame.
    pub to_trilinear: f64,
    /// Error against the ground truth in linear light, over the scored pixels.
    pub linear: ErrorStats,
    /// Error against the ground truth in 8-bit sRGB units (1 = one step of 255).
    pub srgb8: ErrorStats,
    /// Mean linear error over every fully covered pixel the truth was computed for, occluding
    /// edges included.
    pub mean_all: f64,
    /// Pixels scored.
    pub scored: usize,
    /// Pixels whose truth was computed but which are left out (partly covered, across an
    /// occluding edge, or not covered by the rasteriser).
    pub left_out: usize,
}

/// The error of one mode on the faces of one kind of neighbourhood (mixed resolutions only).
#[derive(Debug, Clone, PartialEq)]
pub struct NeighbourRow {
    /// Mesh name.
    pub mesh: String,
    /// View name.
    pub view: String,
    /// Mode name.
    pub mode: String,
    /// "coarse beside finer", "coarse among equal", "fine beside coarser", "fine among equal".
    pub class: &'static str,
    /// Error in linear light over the scored pixels on such faces.
    pub linear: ErrorStats,
    /// Error in 8-bit sRGB units.
    pub srgb8: ErrorStats,
    /// Pixels.
    pub pixels: usize,
}

struct Mode {
    name: String,
    scene: usize,
    filter: FilterMode,
    lod: LodMode,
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

/// The benchmark's color field: smooth sines of about 20 periods across the mesh.
fn paint(colors: &mut MeshColors<Rgba16>, center: meshcolors::DVec3, radius: f64) {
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
}

/// The modes measured on scenes in [`TexelFormat::ALL`] order; on a mesh of mixed resolutions
/// also the RGBA16F trilinear atlas and the software filter with the level of detail from the
/// vertices' spacing alone ([`LodMode::VertexSpacing`], the renderer before the face's own
/// spacing went in), for comparison.
fn modes(mixed: bool) -> Vec<Mode> {
    let lod = LodMode::Consistent;
    let mut modes = Vec::new();
    for (i, format) in TexelFormat::ALL.into_iter().enumerate() {
        for (filter, fname) in [
            (FilterMode::Nearest, "nearest"),
            (FilterMode::Bilinear, "bilinear"),
            (FilterMode::Trilinear, "trilinear"),
            (FilterMode::Anisotropic, "anisotropic"),
        ] {
            modes.push(Mode { name: format!("atlas {fname} {}", format.name()), scene: i, filter, lod });
        }
        if format == TexelFormat::Rgba16Float {
            modes.push(Mode {
                name: "software mesh colors (in shader)".into(),
                scene: i,
                filter: FilterMode::Software,
                lod,
            });
        }
        modes.push(Mode {
            name: format!("plain UV texture trilinear {} (baseline)", format.name()),
            scene: i,
            filter: FilterMode::PlainTexture,
            lod,
        });
        if mixed && format == TexelFormat::Rgba16Float {
            for (filter, name) in [
                (FilterMode::Trilinear, "atlas trilinear rgba16float"),
                (FilterMode::Software, "software mesh colors (in shader)"),
            ] {
                modes.push(Mode {
                    name: format!("{name} (vertex spacing only)"),
                    scene: i,
                    filter,
                    lod: LodMode::VertexSpacing,
                });
            }
        }
    }
    // For investigating one path: MESHCOLOR_RENDER_BENCH_ONLY=sub1,sub2 keeps the modes whose
    // names contain one of the substrings (ratios to modes left out print as NaN).
    if let Ok(only) = std::env::var("MESHCOLOR_RENDER_BENCH_ONLY") {
        let keep: Vec<&str> = only.split(',').filter(|s| !s.is_empty()).collect();
        modes.retain(|m| keep.iter().any(|k| m.name.contains(k)));
    }
    modes
}

/// The kind of neighbourhood of each face: 0 coarse beside finer, 1 coarse among equal, 2 fine
/// beside coarser, 3 fine among equal (coarse: below the mesh's finest resolution), through
/// shared vertices (the level of detail's spacing is per vertex).
fn neighbourhoods(mesh: &Mesh, res: &[u32]) -> Vec<usize> {
    let (mut lo, mut hi) = (vec![u32::MAX; mesh.vertex_count()], vec![0u32; mesh.vertex_count()]);
    for (f, face) in mesh.faces().iter().enumerate() {
        for &v in face {
            lo[v as usize] = lo[v as usize].min(res[f]);
            hi[v as usize] = hi[v as usize].max(res[f]);
        }
    }
    let finest = res.iter().copied().max().unwrap_or(1);
    mesh.faces()
        .iter()
        .enumerate()
        .map(|(f, face)| {
            let coarse = res[f] < finest;
            let finer = face.iter().any(|&v| hi[v as usize] > res[f]);
            let coarser = face.iter().any(|&v| lo[v as usize] < res[f]);
            match (coarse, finer || coarser) {
                (true, true) => 0,
                (true, false) => 1,
                (false, true) => 2,
                (false, false) => 3,
            }
        })
        .collect()
}

const NEIGHBOURHOODS: [&str; 4] =
    ["coarse beside finer", "coarse among equal", "fine beside coarser", "fine among equal"];

/// Errors of one capture against a view's truth: per scored pixel the largest channel error,
/// linear and 8-bit sRGB; the mean linear error over every fully covered pixel; left out.
fn score(color: &[[f32; 4]], ids: &[[u32; 4]], truth: &ViewTruth) -> (Vec<(f64, f64, u32)>, f64, usize) {
    let (mut scored, mut all_sum, mut all_n, mut left_out) = (Vec::new(), 0.0, 0usize, 0usize);
    for (&i, (t, smooth, face)) in truth.pixels.iter().zip(&truth.truth) {
        // Left out where the rasteriser gave the pixel centre to another face than the CPU ray
        // hits (off the mesh, or within an ulp of an edge): the same pixels for every mode.
        if ids[i][0].checked_sub(1) != Some(*face) {
            left_out += 1;
            continue;
        }
        let got = color[i];
        let mut linear = 0.0f64;
        let mut srgb = 0.0f64;
        for (&g, &want) in got.iter().zip(&t.rgb) {
            let g = f64::from(g);
            linear = linear.max((g - want).abs());
            srgb = srgb.max((f64::from(linear_to_srgb8(g)) - f64::from(linear_to_srgb8(want))).abs());
        }
        if t.coverage == 1.0 {
            all_sum += linear;
            all_n += 1;
        }
        if *smooth {
            scored.push((linear, srgb, *face));
        } else {
            left_out += 1;
        }
    }
    #[expect(clippy::cast_precision_loss, reason = "pixel counts")]
    let mean_all = all_sum / all_n.max(1) as f64;
    (scored, mean_all, left_out)
}

/// Measures every mode on `mesh` at resolutions `res`, from each of its views, `frames` frames
/// per mode and view.
pub fn measure(
    ctx: &GpuContext,
    name: &str,
    mesh: &Arc<Mesh>,
    res: Vec<Resolution>,
    size: [u32; 2],
    frames: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<(Vec<RenderRow>, Vec<NeighbourRow>), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let segments: Vec<u32> = res.iter().map(|r| r.segments()).collect();
    let mixed = segments.iter().any(|&s| s != segments[0]);
    let mut colors =
        MeshColors::<Rgba16>::with_resolutions(mesh.clone(), res, LinearRgba::ZERO).map_err(|e| err(&e))?;
    let (center, radius) = bounds(mesh);
    paint(&mut colors, center, radius);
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
        scenes.push(scene);
    }
    let modes = modes(mixed);
    let bvh = Bvh::new(mesh);
    let classes = neighbourhoods(mesh, &segments);
    let most = std::env::var("MESHCOLOR_RENDER_BENCH_PIXELS").ok().and_then(|p| p.parse().ok()).unwrap_or(TRUTH_PIXELS);
    // MESHCOLOR_RENDER_BENCH_FRAMES=N: N frames per mode instead of the default.
    let frames = std::env::var("MESHCOLOR_RENDER_BENCH_FRAMES").ok().and_then(|f| f.parse().ok()).unwrap_or(frames);
    // MESHCOLOR_RENDER_BENCH_VIEWS=a,b keeps the views of those names.
    let keep_views = std::env::var("MESHCOLOR_RENDER_BENCH_VIEWS").ok();
    let (color, depth) = (view(ctx, IMAGE_FORMAT, size), view(ctx, DEPTH_FORMAT, size));
    let targets = (&color, &depth);
    let settings =
        |m: &Mode| RenderSettings { filter: m.filter, lighting: false, lod_mode: m.lod, ..RenderSettings::default() };
    let (mut rows, mut neighbour_rows) = (Vec::new(), Vec::new());
    // The views of the finest resolution everywhere: a mixed mesh is seen as its uniform twin.
    let finest = vec![segments.iter().copied().max().unwrap_or(1); segments.len()];
    for BenchView { name: view_name, camera, pixels_per_texel } in views(mesh, &finest, center, radius, size) {
        if keep_views.as_deref().is_some_and(|k| !k.split(',').any(|v| v == view_name)) {
            continue;
        }
        let camera: Camera = camera;
        progress(&format!("{name}, {view_name} ({pixels_per_texel:.2} pixels per texel): ground truth"));
        let t = Instant::now();
        let truth = view_truth(chain.base(), &bvh, pinhole(&camera, center, size), most);
        progress(&format!(
            "{name}, {view_name}: truth at {} pixels in {:.1} s",
            truth.pixels.len(),
            t.elapsed().as_secs_f64()
        ));
        // Warm-up (pipelines, caches), then round-robin frames.
        let mut times: Vec<Vec<f64>> = vec![Vec::new(); modes.len()];
        for m in &modes {
            renderer.prepare(&ctx.queue, &scenes[m.scene], &camera, &settings(m), size);
            frame(ctx, &renderer, &scenes[m.scene], m.filter, targets);
        }
        progress(&format!("{name}, {view_name}: timing {} modes x {frames} frames", modes.len()));
        for _ in 0..frames {
            for (k, m) in modes.iter().enumerate() {
                renderer.prepare(&ctx.queue, &scenes[m.scene], &camera, &settings(m), size);
                times[k].push(frame(ctx, &renderer, &scenes[m.scene], m.filter, targets));
            }
        }
        let position = |prefix: &str| modes.iter().position(|m| m.name.starts_with(prefix));
        let round_ratio = |k: usize, base: Option<usize>| {
            base.map_or(f64::NAN, |b| {
                let mut r: Vec<f64> = times[k].iter().zip(&times[b]).map(|(a, b)| a / b).collect();
                r.sort_by(f64::total_cmp);
                r.get(r.len() / 2).copied().unwrap_or(f64::NAN)
            })
        };
        let trilinear = position("atlas trilinear rgba16float");
        for (k, m) in modes.iter().enumerate() {
            let cap = renderer.capture(ctx, &scenes[m.scene], &camera, &settings(m), size).map_err(|e| err(&e))?;
            let (scored, mean_all, left_out) = score(&cap.color.pixels, &cap.ids.pixels, &truth);
            let mut t = times[k].clone();
            t.sort_by(f64::total_cmp);
            let format = mode_format(&m.name).unwrap_or(TexelFormat::Rgba16Float.name());
            let plain = position(&format!("plain UV texture trilinear {format}"));
            rows.push(RenderRow {
                mesh: name.into(),
                faces: mesh.face_count(),
                view: view_name.into(),
                pixels_per_texel,
                mode: m.name.clone(),
                frame_s: t.get(t.len() / 2).copied().unwrap_or(f64::NAN),
                to_plain: round_ratio(k, plain),
                to_trilinear: round_ratio(k, trilinear),
                linear: ErrorStats::of(scored.iter().map(|e| e.0).collect()),
                srgb8: ErrorStats::of(scored.iter().map(|e| e.1).collect()),
                mean_all,
                scored: scored.len(),
                left_out,
            });
            let by_neighbourhood =
                [FilterMode::Bilinear, FilterMode::Trilinear, FilterMode::Anisotropic, FilterMode::Software];
            if mixed
                && (m.name.contains("rgba16float") || m.filter == FilterMode::Software)
                && by_neighbourhood.contains(&m.filter)
            {
                for (c, class) in NEIGHBOURHOODS.iter().enumerate() {
                    let on: Vec<&(f64, f64, u32)> =
                        scored.iter().filter(|e| classes.get(e.2 as usize) == Some(&c)).collect();
                    neighbour_rows.push(NeighbourRow {
                        mesh: name.into(),
                        view: view_name.into(),
                        mode: m.name.clone(),
                        class,
                        linear: ErrorStats::of(on.iter().map(|e| e.0).collect()),
                        srgb8: ErrorStats::of(on.iter().map(|e| e.1).collect()),
                        pixels: on.len(),
                    });
                }
            }
        }
    }
    Ok((rows, neighbour_rows))
}

/// CSV of the rows.
pub fn csv(rows: &[RenderRow]) -> String {
    let mut s = String::from(
        "mesh,faces,view,pixels_per_texel,mode,frame_s,to_plain,to_trilinear,max,mean,rms,p99,max_srgb8,mean_srgb8,rms_srgb8,p99_srgb8,mean_all,scored,left_out\n",
    );
    for r in rows {
        let (l, e) = (r.linear, r.srgb8);
        let _ = writeln!(
            s,
            "{},{},{},{:.4},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.mesh,
            r.faces,
            r.view,
            r.pixels_per_texel,
            r.mode,
            r.frame_s,
            r.to_plain,
            r.to_trilinear,
            l.max,
            l.mean,
            l.rms,
            l.p99,
            e.max,
            e.mean,
            e.rms,
            e.p99,
            r.mean_all,
            r.scored,
            r.left_out
        );
    }
    s
}

/// The texel format a mode name ends in or names ("... rgba8unorm ..."), if any.
fn mode_format(mode: &str) -> Option<&'static str> {
    TexelFormat::ALL.into_iter().map(TexelFormat::name).find(|f| mode.split(' ').any(|w| w == *f))
}

/// Markdown of the rows, one table per mesh and view, with each frame time as a ratio to the
/// plain-texture baseline of the same texel format (RGBA16F for the software filter) and to the
/// trilinear RGBA16F atlas, each the median of per-round ratios; then the errors by
/// neighbourhood on the mixed-resolution mesh.
pub fn markdown(rows: &[RenderRow], neighbours: &[NeighbourRow], header: &str) -> String {
    let mut s = format!("{header}\n");
    let mut last = None;
    for r in rows {
        if last != Some((&r.mesh, &r.view)) {
            last = Some((&r.mesh, &r.view));
            let _ = write!(
                s,
                "\n### {} ({} faces), {} view ({:.2} pixels per texel): {} pixels scored, {} left out\n\n\
                 | mode | frame (median) | × plain texture, same format | × atlas trilinear rgba16f | max | mean | RMS | p99 | max /255 | mean /255 | RMS /255 | p99 /255 |\n\
                 |---|---|---|---|---|---|---|---|---|---|---|---|\n",
                r.mesh, r.faces, r.view, r.pixels_per_texel, r.scored, r.left_out
            );
        }
        let (l, e) = (r.linear, r.srgb8);
        let _ = writeln!(
            s,
            "| {} | {:.1} ms | {:.2} | {:.2} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.0} | {:.2} | {:.2} | {:.0} |",
            r.mode,
            r.frame_s * 1e3,
            r.to_plain,
            r.to_trilinear,
            l.max,
            l.mean,
            l.rms,
            l.p99,
            e.max,
            e.mean,
            e.rms,
            e.p99
        );
    }
    if !neighbours.is_empty() {
        s.push_str(
            "\n## Coarse faces beside fine ones\n\nOn the mixed-resolution bunny, the scored pixels by the \
             neighbourhood of the face their centre ray hits (through shared vertices: the level of detail's \
             sample spacing is per vertex, the smallest of its faces'). Linear light, then 8-bit sRGB units.\n\n\
             | view | mode | faces | pixels | mean | p99 | max | mean /255 | p99 /255 | max /255 |\n\
             |---|---|---|---|---|---|---|---|---|---|\n",
        );
        for n in neighbours {
            let (l, e) = (n.linear, n.srgb8);
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2} | {:.0} | {:.0} |",
                n.view, n.mode, n.class, n.pixels, l.mean, l.p99, l.max, e.mean, e.p99, e.max
            );
        }
    }
    s
}

/// Runs the rendering benchmark on the bunny (R = 16, and mixed R = 2 / 16) and, given its
/// PLY, the dragon (R = 2), at 1024 × 1024 on the first adapter wgpu finds (lavapipe on a
/// machine without a GPU). Returns the Markdown report, the CSV and the plot.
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
    let r = |s: u64| Resolution::from_segments(s).map_err(|e| e.to_string());
    let (mut rows, mut neighbours) = (Vec::new(), Vec::new());
    let bunny = Arc::new(meshcolors::assets::stanford_bunny());
    let (a, b) = measure(&ctx, "Stanford bunny", &bunny, vec![r(16)?; bunny.face_count()], size, 30, progress)?;
    rows.extend(a);
    neighbours.extend(b);
    // Mixed: R = 16 and R = 2 in a 3D checkerboard of cells a quarter of the radius wide.
    let (center, radius) = bounds(&bunny);
    let mixed: Vec<Resolution> = (0..bunny.face_count())
        .map(|f| {
            let [p, q, s] = bunny.face_positions(f);
            let c = ((p + q + s) / 3.0 - center) / radius * 4.0;
            #[expect(clippy::cast_possible_truncation, reason = "small cell indices")]
            let parity = (c.x.floor() as i64 + c.y.floor() as i64 + c.z.floor() as i64).rem_euclid(2);
            if parity == 0 { r(16) } else { r(2) }
        })
        .collect::<Result<_, _>>()?;
    let (a, b) = measure(&ctx, "Stanford bunny (mixed R = 2 / 16)", &bunny, mixed, size, 30, progress)?;
    rows.extend(a);
    neighbours.extend(b);
    if let Some(path) = dragon {
        let bytes = std::fs::read(path).map_err(|e| format!("reading {}: {e}", path.display()))?;
        let mut imported = meshcolors_io::read_ply(&bytes).map_err(|e| e.to_string())?;
        imported.weld();
        imported.drop_repeated_vertex_faces();
        let mesh = Arc::new(imported.to_mesh().map_err(|e| e.to_string())?);
        let (a, b) = measure(&ctx, "Stanford dragon", &mesh, vec![r(2)?; mesh.face_count()], size, 10, progress)?;
        rows.extend(a);
        neighbours.extend(b);
    }
    let header = format!(
        "# Rendering: frame time against error\n\nMachine: {}; adapter: {}. Command: `{command}`.\n\n\
         {} × {} pixels, unlit, three views per mesh: *close* (about 4 pixels per texel at the image centre), \
         *1:1* (the framing camera dollied until the median pixels per texel is 1) and *minified* (1:1 eight \
         times farther); pixels per texel measured from the geometry (a face's mean edge length over R, divided \
         by the pixel's footprint at the hit; median over 48 × 48 rays). Frame = one render pass into an \
         offscreen target, submitted and waited for (median of frames rendered round-robin over the modes; \
         ratios the median of per-round ratios).\n\n\
         Error against one ground truth per view: f64, {rays} × {rays} jittered rays per pixel, each evaluated \
         with the mesh colors linear filter at the finest level, averaged in linear light; computed at an even \
         subset of the covered pixels (at most {most}). Scored: the pixels whose rays all hit and whose corner \
         rays stay within 30° of the centre face's plane (no occluding edge inside); per pixel the largest error \
         over R, G, B, in linear light and in 8-bit sRGB units (both sides rounded to bytes). The same pixels \
         for every mode. Bunny at R = 16 and at R = 2 / 16 in patches (a 3D checkerboard of cells a quarter of the radius wide, seen \
         through the R = 16 bunny's cameras, pixels per texel of R = 16), dragon at R = 2; the field is smooth \
         sines of about 20 periods across the mesh.",
        crate::machine_description(),
        ctx.describe(),
        size[0],
        size[1],
        rays = crate::render_truth::TRUTH_RAYS_PER_SIDE,
        most = TRUTH_PIXELS,
    );
    let csv = csv(&rows);
    let plot = Some(plot_csv(&csv, &ctx.adapter_info.name));
    Ok(crate::Report { markdown: markdown(&rows, &neighbours, &header), csv, plot })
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

/// The plot of frame time against RMS error in linear light, one series per mesh and view,
/// titled with the adapter.
pub fn plot_csv(csv_text: &str, adapter: &str) -> Result<Vec<u8>, String> {
    let mut lines = csv_text.lines();
    let head: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).ok_or_else(|| format!("no column {name}"));
    let (mesh_c, view_c, mode_c, frame_c, rms_c) =
        (col("mesh")?, col("view")?, col("mode")?, col("frame_s")?, col("rms")?);
    let mut series: Vec<crate::plot::Series> = Vec::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != head.len() {
            continue;
        }
        let (Ok(frame), Ok(rms)) = (f[frame_c].parse::<f64>(), f[rms_c].parse::<f64>()) else { continue };
        let mesh = f[mesh_c].trim_start_matches("Stanford ");
        let name = format!("{mesh}, {}", f[view_c]);
        if !series.iter().any(|s| s.name == name) {
            series.push(crate::plot::Series { name: name.clone(), points: Vec::new() });
        }
        if let Some(s) = series.iter_mut().find(|s| s.name == name) {
            s.points.push((frame * 1e3, rms, crate::plot::short_mode(f[mode_c])));
        }
    }
    crate::plot::scatter(
        &format!("Frame time against error (1024x1024, {adapter})"),
        "frame time (ms, median)",
        "RMS error vs f64 ground truth (linear)",
        &series,
        (1400, 900),
        1e-6,
    )
}
