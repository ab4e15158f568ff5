//! The material view's cost: frame time of the lit glTF metallic-roughness view (three planes
//! of the atlas read per pixel, the height's gradient from four more lookups) against the
//! unlit and headlight views, and what keeping the material planes adds to a stamp (time and
//! bytes sent to the GPU) and to memory (CPU planes, GPU texture).

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat, TexelStore};
use meshcolors::layers::{Channel, ChannelSet, LayerStack, Material, MaterialPlanes};
use meshcolors::paint::{Brush, Canvas, Ray};
use meshcolors::rng::SplitMix64;
use meshcolors::{DVec3, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};
use meshcolors_render::{
    Camera, ChannelView, FilterMode, GpuContext, MeshRenderer, RenderSettings, SceneSource, Shading, ViewMode, bounds,
    offscreen_target,
};

use crate::Report;
use crate::machine::percentile;

/// One view's frame times.
#[derive(Debug, Clone)]
pub struct FrameRow {
    /// The mesh's name.
    pub mesh: String,
    /// Its faces.
    pub faces: usize,
    /// The view.
    pub mode: String,
    /// Seconds per frame.
    pub frames: Vec<f64>,
    /// Per round, this frame over the unlit frame of the same round.
    pub ratios: Vec<f64>,
    /// Bytes of the atlas texture on the GPU for this view.
    pub gpu_bytes: u64,
}

/// The views timed: name, settings, whether the scene holds the material planes.
fn views(bump: f32) -> Vec<(&'static str, RenderSettings, bool)> {
    let base = RenderSettings { filter: FilterMode::Trilinear, ..RenderSettings::default() };
    vec![
        ("unlit", RenderSettings { lighting: false, ..base }, false),
        ("headlight", base, false),
        ("PBR, constant material", RenderSettings { shading: Shading::Pbr, ..base }, false),
        ("PBR, material planes", RenderSettings { shading: Shading::Pbr, bump_height: bump, ..base }, true),
        (
            "normal view, material planes",
            RenderSettings { view: ViewMode::Channel(ChannelView::Normal), bump_height: bump, ..base },
            true,
        ),
    ]
}

/// A document over `mesh` at `resolution` and a stack whose paint layer sets every channel
/// from smooth fields of the position.
pub fn painted_scene(mesh: &Arc<Mesh>, resolution: Resolution) -> (MipChain<Rgba16>, LayerStack) {
    let (center, radius) = bounds(mesh);
    let q = move |p: DVec3| (p - center) / radius;
    let field = |f: &dyn Fn(DVec3) -> LinearRgba| {
        let mut colors = MeshColors::<Rgba16>::new(mesh.clone(), resolution, LinearRgba::ZERO).expect("colors");
        colors.fill_with(|p| f(q(p))).expect("a finite field");
        colors
    };
    let s = |k: f64, x: f64| 0.5 + 0.45 * (k * x).sin();
    let document = field(&|p| LinearRgba::new(s(23.0, p.x), s(19.0, p.y), s(29.0, p.z), 1.0));
    let mut stack = LayerStack::new(Material::default()).expect("stack");
    let layer = stack.add_paint("material", None).expect("layer");
    let gray = |v: f64| LinearRgba::new(v, v, v, 1.0);
    let channels: [(Channel, MeshColors<Rgba16>); 4] = [
        (Channel::Roughness, field(&|p| gray(0.1 + 0.8 * s(17.0, p.x + p.y)))),
        (Channel::Metallic, field(&|p| gray(s(13.0, p.z)))),
        (Channel::Emissive, field(&|p| LinearRgba::new(0.1 * s(11.0, p.y), 0.0, 0.05, 1.0))),
        (Channel::Height, field(&|p| gray(s(31.0, p.x - p.z)))),
    ];
    let mut keys = Vec::new();
    document.for_each_key(|k| keys.push(k));
    for (channel, values) in channels {
        let store = stack.layer_mut(layer).expect("layer").paint_mut().expect("paint").get_mut(channel);
        for &k in &keys {
            store.set(&document, k, values.get(k).expect("key")).expect("set");
        }
    }
    (MipChain::new(document).expect("chain"), stack)
}

/// Frame times of every view of `mesh` at `resolution`, `size` pixels, the framing camera,
/// `frames` rounds (each view once per round, the unlit one first).
pub fn frame_runs(
    ctx: &GpuContext,
    name: &str,
    mesh: &Arc<Mesh>,
    resolution: Resolution,
    size: [u32; 2],
    frames: usize,
) -> Vec<FrameRow> {
    let renderer = MeshRenderer::new(&ctx.device);
    let (chain, stack) = painted_scene(mesh, resolution);
    let planes = MaterialPlanes::build(&stack, &chain).expect("planes");
    let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba16Float).expect("atlas");
    let res = chain.base().face_resolutions();
    let source = |planes| SceneSource { mesh, resolutions: res, atlas: &atlas, chain: None, planes };
    let plain = renderer.create_scene_from(&ctx.device, &ctx.queue, &source(None)).expect("scene");
    let with_planes = renderer.create_scene_from(&ctx.device, &ctx.queue, &source(Some(&planes))).expect("scene");
    let (_, radius) = bounds(mesh);
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let (radius, bump) = (radius as f32, radius as f32 * 0.02);
    let camera = Camera::framing(radius, glam::Vec3::new(0.3, 0.25, 1.0));
    let color =
        offscreen_target(ctx, meshcolors_render::IMAGE_FORMAT, size, "bench color").create_view(&Default::default());
    let depth =
        offscreen_target(ctx, meshcolors_render::DEPTH_FORMAT, size, "bench depth").create_view(&Default::default());
    let views = views(bump);
    let mut rows: Vec<FrameRow> = views
        .iter()
        .map(|(mode, _, p)| FrameRow {
            mesh: name.to_owned(),
            faces: mesh.face_count(),
            mode: (*mode).to_owned(),
            frames: Vec::new(),
            ratios: Vec::new(),
            gpu_bytes: if *p { with_planes.atlas.byte_size() } else { plain.atlas.byte_size() },
        })
        .collect();
    for round in 0..=frames {
        let mut unlit = 0.0;
        for (i, (_, settings, p)) in views.iter().enumerate() {
            let scene = if *p { &with_planes } else { &plain };
            renderer.prepare(&ctx.queue, scene, &camera, settings, size);
            let t = Instant::now();
            renderer.draw_offscreen(ctx, scene, settings.filter, (&color, &depth), [0.0, 0.0, 0.0, 1.0]).expect("draw");
            let _ = ctx.device.poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(std::time::Duration::from_secs(120)),
            });
            let dt = t.elapsed().as_secs_f64();
            if round == 0 {
                continue; // warm-up: pipelines compiled, caches filled
            }
            if i == 0 {
                unlit = dt;
            }
            rows[i].frames.push(dt);
            rows[i].ratios.push(dt / unlit);
        }
    }
    rows
}

/// Stamps on a layered canvas with the material planes off or kept.
#[derive(Debug, Clone)]
pub struct StampRow {
    /// The mesh's name.
    pub mesh: String,
    /// Its faces.
    pub faces: usize,
    /// Whether the canvas kept the material planes.
    pub planes: bool,
    /// Seconds per stamp.
    pub stamps: Vec<f64>,
    /// Bytes per stamp for the GPU (the base color's rectangles and the planes').
    pub upload_bytes: Vec<f64>,
    /// Heap bytes of the planes (0 when off), and of the document's chain.
    pub plane_bytes: u64,
    /// Heap bytes of the document's samples and coarser levels.
    pub document_bytes: u64,
}

/// Stamps (`strokes` strokes of `stamps` stamps, roughness and height with the base color) on
/// a canvas over `mesh` at `resolution` (no refinement), layers on, planes `planes`.
pub fn stamp_run(
    name: &str,
    mesh: &Arc<Mesh>,
    resolution: Resolution,
    planes: bool,
    strokes: u32,
    stamps: u32,
) -> StampRow {
    let mut colors =
        MeshColors::<Rgba16>::new(mesh.clone(), resolution, LinearRgba::new(0.8, 0.8, 0.8, 1.0)).expect("colors");
    colors.fill_with(|p| LinearRgba::new(0.5 + 0.4 * (3.0 * p.x).sin(), 0.6, 0.5, 1.0)).expect("a finite field");
    let mut canvas = Canvas::new(colors).expect("canvas");
    canvas.settings.adaptive_cap = None;
    canvas
        .enable_atlas_with(LayoutOptions::for_painting(), TexelFormat::Rgba16Float, TexelStore::Streamed)
        .expect("atlas");
    canvas.enable_layers().expect("layers");
    canvas.add_paint_layer("material").expect("layer");
    canvas.settings.paint_channels =
        ChannelSet::only(Channel::BaseColor).with(Channel::Roughness, true).with(Channel::Height, true);
    canvas.settings.paint_material.roughness = 0.2;
    canvas.settings.paint_material.height = 0.8;
    canvas.set_material_planes(planes).expect("planes");
    let (lo, hi) = mesh.bounding_box();
    let diag = lo.distance(hi);
    let brush = Brush { radius: 0.02 * diag, hardness: 0.6, flow: 0.6, spacing: 0.25, ..Brush::default() };
    let mut row = StampRow {
        mesh: name.to_owned(),
        faces: mesh.face_count(),
        planes,
        stamps: Vec::new(),
        upload_bytes: Vec::new(),
        plane_bytes: canvas.material_planes().map_or(0, MaterialPlanes::heap_bytes),
        document_bytes: canvas.memory().samples + canvas.memory().mip_chain,
    };
    let mut rng = SplitMix64(99);
    for _ in 0..strokes {
        let (a, b) = (DVec3::new(rng.unit(), rng.unit(), 0.0), DVec3::new(rng.unit(), rng.unit(), 0.0));
        canvas.begin_stroke(brush, 0.0).expect("stroke");
        for i in 0..stamps {
            let s = a.lerp(b, f64::from(i) / f64::from(stamps.max(2) - 1));
            let origin = DVec3::new(lo.x + s.x * (hi.x - lo.x), lo.y + s.y * (hi.y - lo.y), hi.z + diag);
            let Some(hit) = canvas.pick(&Ray { origin, direction: DVec3::NEG_Z }) else { continue };
            let normal = canvas.surface_normal(hit.face, hit.bary);
            let start = Instant::now();
            let edit = canvas.stamp(hit.position, normal, 1.0).expect("stamp");
            row.stamps.push(start.elapsed().as_secs_f64());
            let bytes = edit.atlas.update.as_ref().map_or(0, |u| u.bytes)
                + edit.atlas.planes.iter().map(|u| u.bytes).sum::<u64>();
            #[expect(clippy::cast_precision_loss, reason = "byte counts")]
            row.upload_bytes.push(bytes as f64);
        }
        canvas.end_stroke().expect("end");
    }
    row
}

#[expect(clippy::cast_precision_loss, reason = "sizes in MiB")]
fn mib(b: u64) -> f64 {
    b as f64 / 1_048_576.0
}

/// The Markdown and CSV report.
pub fn report(frames: &[FrameRow], stamps: &[StampRow], machine: &str, adapter: &str, command: &str) -> Report {
    let mut md = format!(
        "# The material view\n\nMachine: {machine}; adapter: {adapter}. Command: `{command}`.\n\n\
         Frame time of the lit glTF metallic-roughness view against the unlit and headlight views \
         (1024 × 1024, trilinear RGBA16F, the framing camera; one render pass submitted and waited \
         for; median over rounds that draw every view once, ratio the median of per-round ratios \
         to the unlit frame). *Material planes*: the atlas texture holds the base color, material \
         and emissive planes and the shader reads all three, plus four lookups for the height's \
         gradient; *constant material*: the base color only, roughness 0.5, metallic 0.\n\n\
         | mesh | faces | view | frame (median) | × unlit | atlas texture on the GPU |\n|---|---|---|---|---|---|\n"
    );
    let mut csv =
        String::from("table,mesh,faces,mode,median_ms,ratio,gpu_bytes,upload_bytes,plane_bytes,document_bytes\n");
    for r in frames {
        let ms = percentile(&r.frames, 50.0) * 1e3;
        let ratio = percentile(&r.ratios, 50.0);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {ms:.1} ms | {ratio:.2} | {:.1} MiB |",
            r.mesh,
            r.faces,
            r.mode,
            mib(r.gpu_bytes)
        );
        let _ = writeln!(csv, "frame,{},{},{},{ms:.3},{ratio:.4},{},,,", r.mesh, r.faces, r.mode, r.gpu_bytes);
    }
    md.push_str(
        "\nA stamp on a layered canvas (base color, roughness and height painted; no refinement) with \
         the material planes dropped (what the headlight view needs) and kept (what the material \
         views need): the time of `Canvas::stamp` (median), the bytes it hands the renderer, and \
         the planes' memory against the document's (samples and coarser levels).\n\n\
         | mesh | faces | planes | stamp (median) | sent to the GPU per stamp (median) | planes' memory | document's memory |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in stamps {
        let ms = percentile(&r.stamps, 50.0) * 1e3;
        let up = percentile(&r.upload_bytes, 50.0);
        let _ = writeln!(
            md,
            "| {} | {} | {} | {ms:.2} ms | {:.1} KiB | {:.1} MiB | {:.1} MiB |",
            r.mesh,
            r.faces,
            if r.planes { "kept" } else { "off" },
            up / 1024.0,
            mib(r.plane_bytes),
            mib(r.document_bytes)
        );
        let _ = writeln!(
            csv,
            "stamp,{},{},{},{ms:.4},,,{up:.0},{},{}",
            r.mesh,
            r.faces,
            if r.planes { "planes" } else { "no planes" },
            r.plane_bytes,
            r.document_bytes
        );
    }
    Report { markdown: md, csv, plot: None }
}
