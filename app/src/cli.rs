//! The command line: `meshcolor-studio <command> ...`. Without a command the binary opens
//! the painting window. Progress goes to stderr, results to stdout; bad input is a clear
//! message and exit status 1, usage errors status 2.
#![expect(clippy::print_stdout, clippy::print_stderr, reason = "the command line prints")]

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context as _, anyhow, bail};
use meshcolors::atlas::viewer::ViewerGutter;
use meshcolors::atlas::{Atlas, LayoutOptions};
use meshcolors::{MipChain, Resolution};
use meshcolors_io::{ExportContent, ExportLayout, ExportOptions, ImportOptions, ResolutionChoice};

use crate::document::{self, Document};

/// The usage text.
pub const USAGE: &str = "\
Meshcolor Studio — paint mesh colors on 3D meshes.

usage: meshcolor-studio                      open the painting window
       meshcolor-studio info FILE            faces, samples, resolutions, atlas, memory
       meshcolor-studio convert INPUT -o OUTPUT [options]
       meshcolor-studio render FILE -o IMAGE.png [options]
       meshcolor-studio ground-truth FILE --camera-json CAMERA.json -o IMAGE.png [options]
       meshcolor-studio help

FILE / INPUT: .ply, .obj, .gltf, .glb, a Meshcolor Studio project (.glb),
              or builtin:bunny / builtin:torus / builtin:material.

import options (info, convert, render):
  --resolution R          every face R segments (a power of two, 1..=1024)
  --texel-density D       at least D samples per world unit along each face's longest edge
  --max-auto-resolution R most segments the automatic choice gives a textured face (64)
  --mesh N                glTF: only mesh N (default: all meshes of the scene, merged)
  --paint-material M      paint a material over the whole mesh in a new top layer, every
                          channel on: demo (builtin:material's patterns, scaled to the mesh)
                          | random[:SEED] (a random value of every channel per vertex, linear
                          over each face; seed 1 unless given)

convert options:
  -o OUTPUT               .glb (one file) or .gltf (+ .bin + PNGs beside it)
  --format F              atlas (default) | vertex-colors | plain | project
  --level L               export atlas level L (0: finest)
  --layout L              viewer (default: aligned blocks, gutters that continue the surface)
                          | runtime (our renderer's atlas level, gutters copying the edge)
  --export-density D      viewer layout: samples per world unit along the longest edge of
                          faces stored at R <= 4 (default: from the mesh)
  --min-block-texels T    viewer layout: block width at its last protected viewer mip (4)
  --gutter G              viewer layout: extended (default: each face's field continued past
                          its edges) | unfolded (the neighbouring faces unfolded)
  --padding P             runtime layout: gutter texels per atlas block (default 2)
  --all-levels            also write every runtime atlas level as PNG
  --no-exact-filtering    leave out the MESHCOLOR_filtered_atlas extension (every runtime level
                          and the 4D coordinates, for the three.js plugin in web/three/)
  --unlit                 mark the material KHR_materials_unlit

Benchmarks have their own binaries (cargo run --release -p meshcolors-bench --bin
core_bench | render_bench | adaptive_bench ...; scripts/bench-all.sh runs them all).

render options:
  -o IMAGE.png            the image
  --size WxH              image size (default 800x600)
  --filter F              nearest | bilinear | trilinear (default) | anisotropic
  --camera AZ,EL[,ZOOM]   orbit angles in degrees and a distance factor (default 30,20,1)
  --unlit                 raw colors, no headlight
  --shading S             headlight (default) | pbr: the glTF metallic-roughness model with a
                          layered document's material channels (bumped by its height)
  --no-environment        pbr without the sky/ground environment: the headlight alone
  --camera-json PATH      also write the camera (world space) as JSON

ground-truth options (the view's f64 reference image, computed on the CPU):
  --camera-json PATH      the camera, as render --camera-json writes it
  -o IMAGE.png            the image (8-bit sRGB)
  --rays N                N x N jittered rays per pixel, each evaluated at the finest level and
                          averaged in linear light (default 4)
  --filter F              linear (default: the mesh colors linear filter, the surface itself)
                          | atlas-bilinear (bilinear in the faces' frames of our atlas: what
                          the atlas shows when magnified)
";

/// Runs the command line `args` (without the program name); returns the exit status.
pub fn run(args: &[String]) -> i32 {
    let result = match args.first().map(String::as_str) {
        Some("info") => info(&args[1..]),
        Some("convert") => convert(&args[1..]),
        Some("render") => render(&args[1..]),
        Some("ground-truth") => ground_truth(&args[1..]),
        Some("help" | "--help" | "-h") => {
            print!("{USAGE}");
            return 0;
        }
        Some(other) => {
            eprintln!("meshcolor-studio: unknown command {other:?}\n\n{USAGE}");
            return 2;
        }
        None => return 0,
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("meshcolor-studio: error: {e:#}");
            1
        }
    }
}

/// Parsed flags: positional arguments and `--name value` / `--switch` options.
struct Args {
    positional: Vec<String>,
    options: Vec<(String, Option<String>)>,
}

/// Switches that take no value.
const SWITCHES: [&str; 5] = ["--all-levels", "--unlit", "--verbose", "--no-exact-filtering", "--no-environment"];

impl Args {
    fn parse(args: &[String]) -> anyhow::Result<Self> {
        let mut positional = Vec::new();
        let mut options = Vec::new();
        let mut it = args.iter();
        while let Some(a) = it.next() {
            if a.starts_with('-') && a.len() > 1 {
                if SWITCHES.contains(&a.as_str()) {
                    options.push((a.clone(), None));
                } else {
                    let v = it.next().ok_or_else(|| anyhow!("{a} needs a value"))?;
                    options.push((a.clone(), Some(v.clone())));
                }
            } else {
                positional.push(a.clone());
            }
        }
        Ok(Self { positional, options })
    }

    fn get(&self, name: &str) -> Option<&str> {
        self.options.iter().rev().find(|(n, _)| n == name).and_then(|(_, v)| v.as_deref())
    }

    fn has(&self, name: &str) -> bool {
        self.options.iter().any(|(n, _)| n == name)
    }

    fn check_known(&self, known: &[&str]) -> anyhow::Result<()> {
        for (n, _) in &self.options {
            if !known.contains(&n.as_str()) {
                bail!("unknown option {n}");
            }
        }
        Ok(())
    }

    fn number<T: std::str::FromStr>(&self, name: &str) -> anyhow::Result<Option<T>> {
        self.get(name).map(|v| v.parse::<T>().map_err(|_| anyhow!("{name} {v:?} is not a valid number"))).transpose()
    }

    fn input(&self) -> anyhow::Result<PathBuf> {
        match self.positional.as_slice() {
            [one] => Ok(PathBuf::from(one)),
            [] => bail!("no input file"),
            more => bail!("one input file expected, got {}", more.len()),
        }
    }
}

const IMPORT_OPTIONS: [&str; 5] =
    ["--resolution", "--texel-density", "--max-auto-resolution", "--mesh", "--paint-material"];

fn resolution(v: u64, name: &str) -> anyhow::Result<Resolution> {
    Resolution::from_segments(v).map_err(|e| anyhow!("{name} {v}: {e}"))
}

fn import_options(args: &Args) -> anyhow::Result<ImportOptions> {
    let mut o = ImportOptions::default();
    match (args.number::<u64>("--resolution")?, args.number::<f64>("--texel-density")?) {
        (Some(_), Some(_)) => bail!("--resolution and --texel-density exclude each other"),
        (Some(r), None) => o.resolution = ResolutionChoice::Fixed(resolution(r, "--resolution")?),
        (None, Some(d)) => {
            if !(d.is_finite() && d > 0.0) {
                bail!("--texel-density must be a positive number, got {d}");
            }
            o.resolution = ResolutionChoice::TexelDensity(d);
        }
        (None, None) => {}
    }
    if let Some(r) = args.number::<u64>("--max-auto-resolution")? {
        o.max_auto_resolution = resolution(r, "--max-auto-resolution")?;
    }
    o.mesh = args.number::<usize>("--mesh")?;
    Ok(o)
}

/// Opens the command's input with its import options, and paints `--paint-material` over it.
fn open_input(args: &Args) -> anyhow::Result<Document> {
    let material = args.get("--paint-material").map(document::PaintedMaterial::parse).transpose()?;
    let mut doc = load(&args.input()?, &import_options(args)?)?;
    if let Some(material) = material {
        let t = Instant::now();
        document::paint_material(&mut doc.project, material).context("painting the material")?;
        eprintln!(
            "painted {material:?} over {} faces in {:.2} s",
            doc.project.colors.mesh().face_count(),
            t.elapsed().as_secs_f64()
        );
    }
    Ok(doc)
}

/// Reads and opens `path`, reporting progress on stderr.
pub fn load(path: &Path, options: &ImportOptions) -> anyhow::Result<Document> {
    let t = Instant::now();
    if let Some(name) = path.to_str().and_then(|p| p.strip_prefix("builtin:")) {
        let mut doc = document::builtin(name).ok_or_else(|| {
            anyhow!("no built-in document {name:?} (try builtin:bunny, builtin:torus or builtin:material)")
        })?;
        let mesh = doc.project.colors.mesh().clone();
        let res = match options.resolution {
            ResolutionChoice::Auto => None,
            ResolutionChoice::Fixed(r) => Some(vec![r; mesh.face_count()]),
            ResolutionChoice::TexelDensity(d) => Some(meshcolors::resolutions_for_density(&mesh, d)?),
        };
        if let Some(res) = res {
            let targets: Vec<(usize, Resolution)> = res.into_iter().enumerate().collect();
            doc.project.colors.set_resolutions(&targets).context("changing the built-in document's resolutions")?;
        }
        return Ok(doc);
    }
    eprintln!("reading {}", path.display());
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let resolve = document::resolver(path);
    let doc =
        document::open(&name, &bytes, &resolve, options).with_context(|| format!("opening {}", path.display()))?;
    match &doc.import {
        Some(r) => eprintln!(
            "imported {} ({}): {} vertices read, {} welded, {} degenerate faces dropped, {} faces, {} textured faces baked ({} texture lookups), {} samples, {:.2} s",
            path.display(),
            r.format.name(),
            r.vertices_read,
            r.welded,
            r.dropped_faces,
            r.faces,
            r.bake.textured_faces,
            r.bake.texture_lookups,
            r.samples,
            t.elapsed().as_secs_f64()
        ),
        None => eprintln!("opened project {:?} in {:.2} s", doc.project.name, t.elapsed().as_secs_f64()),
    }
    for w in doc.import.iter().flat_map(|r| &r.warnings) {
        eprintln!("warning: {w}");
    }
    Ok(doc)
}

fn mib(bytes: u64) -> f64 {
    #[expect(clippy::cast_precision_loss, reason = "a display value")]
    let x = bytes as f64 / f64::from(1u32 << 20);
    x
}

fn info(args: &[String]) -> anyhow::Result<()> {
    let args = Args::parse(args)?;
    args.check_known(&IMPORT_OPTIONS)?;
    let doc = open_input(&args)?;
    let colors = &doc.project.colors;
    let mesh = colors.mesh();
    let (boundary, manifold, non_manifold) = mesh.edge_kind_counts();
    println!("name: {}", doc.project.name);
    println!("vertices: {}  edges: {}  faces: {}", mesh.vertex_count(), mesh.edge_count(), mesh.face_count());
    println!("edges: {boundary} boundary, {manifold} manifold, {non_manifold} non-manifold");
    println!("samples: {} ({:.2} MiB as RGBA16)", colors.sample_count(), mib(colors.sample_bytes()));
    let mut histogram = [0usize; meshcolors::MAX_LOG2_RESOLUTION as usize + 1];
    for r in colors.face_resolutions() {
        histogram[r.log2() as usize] += 1;
    }
    println!("face resolutions:");
    for (k, n) in histogram.iter().enumerate().filter(|(_, n)| **n > 0) {
        println!("  R = {:>4}: {n} faces", 1u32 << k);
    }
    let t = Instant::now();
    let chain = MipChain::new(colors.clone())?;
    let atlas = Atlas::build(&chain, LayoutOptions::default(), crate::studio::ATLAS_FORMAT)?;
    let layout = atlas.layout();
    println!(
        "atlas ({}, padding {}, {} pages, {} of {} faces paired, built in {:.2} s):",
        atlas.format().name(),
        layout.options().padding,
        layout.page_count(),
        layout.paired_faces(),
        mesh.face_count(),
        t.elapsed().as_secs_f64()
    );
    for (l, tex) in atlas.levels().iter().enumerate() {
        let texels = u64::from(tex.width) * u64::from(tex.height) * u64::from(tex.layers);
        println!(
            "  level {l}: {} x {} x {} pages = {texels} texels, {:.2} MiB",
            tex.width,
            tex.height,
            tex.layers,
            mib(tex.data.len() as u64)
        );
    }
    println!(
        "memory: samples {:.2} MiB, mip chain {:.2} MiB, atlas {:.2} MiB",
        mib(colors.sample_bytes()),
        mib(chain.levels().iter().map(meshcolors::MeshColors::sample_bytes).sum()),
        mib(atlas.byte_size())
    );
    Ok(())
}

fn convert(args: &[String]) -> anyhow::Result<()> {
    let args = Args::parse(args)?;
    let mut known = IMPORT_OPTIONS.to_vec();
    known.extend([
        "-o",
        "--format",
        "--level",
        "--layout",
        "--export-density",
        "--min-block-texels",
        "--gutter",
        "--padding",
        "--all-levels",
        "--no-exact-filtering",
        "--unlit",
    ]);
    args.check_known(&known)?;
    args.input()?; // no input is the first error, before the others
    let out = PathBuf::from(args.get("-o").ok_or_else(|| anyhow!("convert needs -o OUTPUT"))?);
    let ext = out.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    let binary = match ext.as_str() {
        "glb" => true,
        "gltf" => false,
        _ => bail!("the output must be a .glb or a .gltf file, got {}", out.display()),
    };
    let format = args.get("--format").unwrap_or("atlas");
    let options = export_options(&args, format, binary)?;
    let doc = open_input(&args)?;
    let t = Instant::now();
    eprintln!("building the atlas and writing {}", out.display());
    let dir = out.parent().map(Path::to_path_buf).unwrap_or_default();
    let name = document::stem(&out.to_string_lossy());
    let files = if format == "project" {
        let doc = Document { project: meshcolors_io::Project { name: name.clone(), ..doc.project }, ..doc };
        vec![meshcolors_io::ExportedFile { name: format!("{name}.glb"), bytes: doc.project_bytes()? }]
    } else {
        let project = meshcolors_io::ProjectRef { name: &name, ..doc.project.as_ref() };
        let export = crate::jobs::export(project, &options, &mut meshcolors_io::Progress::none())?;
        if matches!(options.content, ExportContent::Atlas { .. }) {
            print_atlas_report(&export.report, doc.project.colors.mesh().face_count());
        }
        export.files
    };
    let mut total = 0;
    for f in &files {
        let path = dir.join(&f.name);
        meshcolors_io::save_atomic(&path, &f.bytes, &mut |_| crate::storage::save_delay_for_tests())
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {} ({} bytes)", path.display(), f.bytes.len());
        total += f.bytes.len();
    }
    eprintln!("done: {} file(s), {total} bytes in {:.2} s", files.len(), t.elapsed().as_secs_f64());
    Ok(())
}

/// The export options `convert`'s arguments ask for (`format`: atlas, vertex-colors, plain or
/// project; `binary`: a `.glb`), each checked with a message that says what is wrong.
fn export_options(args: &Args, format: &str, binary: bool) -> anyhow::Result<ExportOptions> {
    let level = args.number::<usize>("--level")?.unwrap_or(0);
    let content = match format {
        "atlas" | "project" => ExportContent::Atlas { level },
        "vertex-colors" => ExportContent::VertexColors,
        "plain" => ExportContent::PlainMesh,
        other => bail!("--format {other:?}: expected atlas, vertex-colors, plain or project"),
    };
    if format == "project" && !binary {
        bail!("a project file is a .glb");
    }
    let padding = args.number::<u32>("--padding")?.unwrap_or(meshcolors_io::DEFAULT_EXPORT_PADDING);
    if padding > 64 {
        bail!("--padding {padding} is absurd (at most 64)");
    }
    let texel_density = args.number::<f64>("--export-density")?;
    if let Some(d) = texel_density
        && !(d.is_finite() && d > 0.0)
    {
        bail!("--export-density must be a positive number, got {d}");
    }
    let min_block_texels = args.number::<u32>("--min-block-texels")?.unwrap_or(4);
    if !min_block_texels.is_power_of_two() || min_block_texels > 64 {
        bail!("--min-block-texels must be a power of two up to 64, got {min_block_texels}");
    }
    let layout = match args.get("--layout").unwrap_or("viewer") {
        "viewer" => ExportLayout::Viewer {
            texel_density,
            min_block_texels,
            gutter: match args.get("--gutter").unwrap_or("extended") {
                "extended" => ViewerGutter::Extended,
                "unfolded" => ViewerGutter::Unfolded,
                other => bail!("--gutter {other:?}: expected extended or unfolded"),
            },
        },
        "runtime" => ExportLayout::Runtime,
        other => bail!("--layout {other:?}: expected viewer or runtime"),
    };
    Ok(ExportOptions {
        content,
        layout,
        padding,
        all_levels: args.has("--all-levels"),
        exact_filtering: !args.has("--no-exact-filtering"),
        binary,
        unlit: args.has("--unlit"),
        ..ExportOptions::default()
    })
}

/// An atlas export's figures on stderr: the viewer atlas's pages, texels, pairing and classes,
/// or the runtime atlas's pages and viewer-mip bleeding.
fn print_atlas_report(r: &meshcolors_io::ExportReport, face_count: usize) {
    if let Some(v) = &r.viewer {
        eprintln!(
            "viewer atlas: {} page(s), {} texels ({:.2}x the runtime layout's {} page(s) of {} x {}), {} vertices; \
             small faces at {:.4} samples per unit; {} of {} faces paired; {} extrapolated texels clamped",
            r.pages,
            v.texels,
            v.texels as f64 / r.runtime_texels.max(1) as f64,
            r.runtime_texels / (u64::from(r.runtime_image_size[0]) * u64::from(r.runtime_image_size[1])).max(1),
            r.runtime_image_size[0],
            r.runtime_image_size[1],
            r.vertices,
            v.texel_density,
            v.paired_faces,
            face_count,
            v.clamped_texels
        );
        for line in v.lines() {
            eprintln!("  {line}");
        }
        if let Some(m) = &r.material {
            eprintln!(
                "PBR material: textures {:?}, roughness/metallic factors {:?}, emissive factor {:?}, normals baked at bump depth {:.5}",
                m.textures, m.factors, m.emissive_factor, m.bump_depth
            );
        }
        if r.exact_levels > 0 {
            eprintln!(
                "exact filtering ({}): {} runtime atlas levels and the 4D coordinates",
                meshcolors_io::EXACT_FILTERING_EXTENSION,
                r.exact_levels
            );
        }
    } else {
        eprintln!(
            "atlas: {} page(s) of {} x {}, {} vertices; viewer mips without bleeding: {} (foreign weight per mip: {:?})",
            r.pages, r.image_size[0], r.image_size[1], r.vertices, r.protected_levels, r.bleed
        );
    }
}

fn render(args: &[String]) -> anyhow::Result<()> {
    use meshcolors_render::{Camera, FilterMode, GpuContext, MeshRenderer, RenderSettings};
    let args = Args::parse(args)?;
    let mut known = IMPORT_OPTIONS.to_vec();
    known.extend(["-o", "--size", "--filter", "--camera", "--unlit", "--camera-json", "--shading", "--no-environment"]);
    args.check_known(&known)?;
    args.input()?; // no input is the first error, before the others
    let out = PathBuf::from(args.get("-o").ok_or_else(|| anyhow!("render needs -o IMAGE.png"))?);
    let size = match args.get("--size") {
        None => [800, 600],
        Some(s) => {
            let (w, h) = s.split_once('x').ok_or_else(|| anyhow!("--size {s:?}: expected WxH"))?;
            let p = |x: &str| x.parse::<u32>().ok().filter(|v| (1..=8192).contains(v));
            [p(w), p(h)]
                .into_iter()
                .collect::<Option<Vec<_>>>()
                .and_then(|v| <[u32; 2]>::try_from(v).ok())
                .ok_or_else(|| anyhow!("--size {s:?}: width and height must be 1..=8192"))?
        }
    };
    let filter = match args.get("--filter").unwrap_or("trilinear") {
        "nearest" => FilterMode::Nearest,
        "bilinear" => FilterMode::Bilinear,
        "trilinear" => FilterMode::Trilinear,
        "anisotropic" => FilterMode::Anisotropic,
        f => bail!("--filter {f:?}: expected nearest, bilinear, trilinear or anisotropic"),
    };
    let cam: Vec<f32> = args
        .get("--camera")
        .unwrap_or("30,20,1")
        .split(',')
        .map(|x| x.trim().parse::<f32>().map_err(|_| anyhow!("--camera: {x:?} is not a number")))
        .collect::<anyhow::Result<_>>()?;
    let (az, el, zoom) = match cam.as_slice() {
        [a, e] => (*a, *e, 1.0),
        [a, e, z] if *z > 0.0 && z.is_finite() => (*a, *e, *z),
        _ => bail!("--camera expects AZ,EL or AZ,EL,ZOOM (ZOOM > 0)"),
    };
    let shading = match args.get("--shading").unwrap_or("headlight") {
        "headlight" => meshcolors_render::Shading::Headlight,
        "pbr" => meshcolors_render::Shading::Pbr,
        s => bail!("--shading {s:?}: expected headlight or pbr"),
    };
    let doc = open_input(&args)?;
    let t = Instant::now();
    let chain = MipChain::new(doc.project.colors.clone())?;
    let atlas = Atlas::build(&chain, LayoutOptions::default(), crate::studio::ATLAS_FORMAT)?;
    // The material shading of a layered document reads its material planes.
    let planes = match (&doc.project.layers, shading) {
        (Some((stack, _)), meshcolors_render::Shading::Pbr) => Some(
            meshcolors::layers::MaterialPlanes::build(stack, &chain).context("compositing the material channels")?,
        ),
        _ => None,
    };
    let ctx = pollster::block_on(GpuContext::headless(
        wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12,
        false,
    ))
    .context("no GPU adapter (on Linux without a GPU, install mesa-vulkan-drivers for lavapipe)")?;
    eprintln!("rendering on {}", ctx.describe());
    let renderer = MeshRenderer::new(&ctx.device);
    let mesh = doc.project.colors.mesh();
    let source = meshcolors_render::SceneSource {
        mesh,
        resolutions: doc.project.colors.face_resolutions(),
        atlas: &atlas,
        chain: None,
        planes: planes.as_ref(),
    };
    let scene = renderer.create_scene_from(&ctx.device, &ctx.queue, &source)?;
    let (center, radius) = meshcolors_render::bounds(mesh);
    let (az, el) = (az.to_radians(), el.to_radians());
    let dir = glam::Vec3::new(el.cos() * az.sin(), el.sin(), el.cos() * az.cos());
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let camera = Camera::framing(radius as f32, dir).dolly(zoom, radius as f32);
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let settings = RenderSettings {
        filter,
        lighting: !args.has("--unlit"),
        shading,
        bump_height: meshcolors::layers::bump_depth(mesh) as f32,
        environment: !args.has("--no-environment"),
        ..RenderSettings::default()
    };
    let background = [0.02, 0.02, 0.025, 1.0];
    let image = renderer.render_image(&ctx, &scene, &camera, &settings, size, background)?;
    let bytes: Vec<u8> = image.pixels.iter().flatten().copied().collect();
    let png = meshcolors_io::encode_png(image.width, image.height, &bytes)?;
    meshcolors_io::save_atomic(&out, &png, &mut |_| {}).with_context(|| format!("writing {}", out.display()))?;
    println!("wrote {} ({} x {}) in {:.2} s", out.display(), size[0], size[1], t.elapsed().as_secs_f64());
    if let Some(json_path) = args.get("--camera-json") {
        #[expect(clippy::cast_possible_truncation, reason = "f32 camera")]
        let c = glam::Vec3::new(center.x as f32, center.y as f32, center.z as f32);
        let bg: Vec<u8> = background[..3]
            .iter()
            .map(|&x| {
                #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0..=255")]
                let b = (meshcolors::linear_to_srgb(x) * 255.0).round() as u8;
                b
            })
            .collect();
        let json = format!(
            "{{\"width\":{},\"height\":{},\"eye\":[{},{},{}],\"target\":[{},{},{}],\"up\":[{},{},{}],\"fovYDegrees\":{},\"near\":{},\"far\":{},\"background\":[{},{},{}],\"headlight\":{}}}\n",
            size[0],
            size[1],
            camera.eye.x + c.x,
            camera.eye.y + c.y,
            camera.eye.z + c.z,
            camera.target.x + c.x,
            camera.target.y + c.y,
            camera.target.z + c.z,
            camera.up.x,
            camera.up.y,
            camera.up.z,
            camera.fov_y.to_degrees(),
            camera.near,
            camera.far,
            bg[0],
            bg[1],
            bg[2],
            meshcolors::brdf::ViewportLighting::DEFAULT.light[0]
        );
        std::fs::write(json_path, json).with_context(|| format!("writing {json_path}"))?;
    }
    Ok(())
}

/// Reads a camera written by `render --camera-json`: the camera and the background (sRGB bytes).
fn read_camera_json(path: &str) -> anyhow::Result<(meshcolors::ground_truth::PinholeCamera, [u8; 3])> {
    use meshcolors::DVec3;
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {path}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("{path}: not valid JSON"))?;
    let number = |k: &str| {
        v.get(k).and_then(serde_json::Value::as_f64).ok_or_else(|| anyhow!("{path}: \"{k}\" must be a number"))
    };
    let vector = |k: &str| -> anyhow::Result<DVec3> {
        match v
            .get(k)
            .and_then(serde_json::Value::as_array)
            .map(|a| a.iter().map(serde_json::Value::as_f64).collect::<Option<Vec<_>>>())
        {
            Some(Some(a)) if a.len() == 3 => Ok(DVec3::new(a[0], a[1], a[2])),
            _ => bail!("{path}: \"{k}\" must be an array of 3 numbers"),
        }
    };
    let size = |k: &str| -> anyhow::Result<u32> {
        v.get(k)
            .and_then(serde_json::Value::as_u64)
            .and_then(|n| u32::try_from(n).ok())
            .ok_or_else(|| anyhow!("{path}: \"{k}\" must be a positive integer"))
    };
    let bg = vector("background")?;
    let byte = |x: f64| -> anyhow::Result<u8> {
        if (0.0..=255.0).contains(&x) && x.fract() == 0.0 {
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "checked 0..=255")]
            let b = x as u8;
            Ok(b)
        } else {
            bail!("{path}: \"background\" must hold integers in 0..=255")
        }
    };
    let camera = meshcolors::ground_truth::PinholeCamera::new(
        vector("eye")?,
        vector("target")?,
        vector("up")?,
        number("fovYDegrees")?,
        number("near")?,
        [size("width")?, size("height")?],
    )
    .with_context(|| path.to_owned())?;
    Ok((camera, [byte(bg.x)?, byte(bg.y)?, byte(bg.z)?]))
}

fn ground_truth(args: &[String]) -> anyhow::Result<()> {
    use meshcolors::ground_truth::{GroundTruth, SurfaceFilter};
    let args = Args::parse(args)?;
    let mut known = IMPORT_OPTIONS.to_vec();
    known.extend(["-o", "--camera-json", "--rays", "--filter"]);
    args.check_known(&known)?;
    args.input()?; // no input is the first error, before the others
    let out = PathBuf::from(args.get("-o").ok_or_else(|| anyhow!("ground-truth needs -o IMAGE.png"))?);
    let camera_path =
        args.get("--camera-json").ok_or_else(|| anyhow!("ground-truth needs --camera-json CAMERA.json"))?;
    let rays = args.number::<u32>("--rays")?.unwrap_or(4);
    let most = meshcolors::ground_truth::MAX_RAYS_PER_SIDE;
    if !(1..=most).contains(&rays) {
        bail!("--rays {rays}: rays per pixel side must be 1..={most}");
    }
    let bilinear = match args.get("--filter").unwrap_or("linear") {
        "linear" => false,
        "atlas-bilinear" => true,
        f => bail!("--filter {f:?}: expected linear or atlas-bilinear"),
    };
    let (camera, background) = read_camera_json(camera_path)?;
    let doc = open_input(&args)?;
    let t = Instant::now();
    let colors = &doc.project.colors;
    // The frames of the atlas `render` draws (the same layout options and format).
    let frames: Vec<meshcolors::AtlasFrame> = if bilinear {
        let chain = MipChain::new(colors.clone())?;
        let layout = Atlas::plan_layout(&chain, LayoutOptions::default(), crate::studio::ATLAS_FORMAT)?;
        (0..colors.mesh().face_count()).map(|f| layout.face(f).frame).collect()
    } else {
        Vec::new()
    };
    let filter = if bilinear { SurfaceFilter::AtlasBilinear(&frames) } else { SurfaceFilter::Linear };
    let bvh = meshcolors::paint::Bvh::new(colors.mesh());
    let bg_linear = background.map(|b| meshcolors::srgb_to_linear(f64::from(b) / 255.0));
    let truth = GroundTruth::new(colors, &bvh, camera, rays, filter, bg_linear)?;
    let [width, height] = camera.size();
    let threads = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    // Rows handed out 8 at a time, so that every thread gets near and far parts.
    #[expect(clippy::cast_possible_truncation, reason = "a row of the image")]
    let rows = meshcolors::ground_truth::parallel_map(height as usize, 8, |y| truth.rows(y as u32..y as u32 + 1))
        .ok_or_else(|| anyhow!("ground truth: a worker thread failed"))?;
    let mut rgba = Vec::with_capacity(width as usize * height as usize * 4);
    let mut covered = 0u64;
    for p in rows.iter().flatten() {
        for c in p.rgb {
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0..=255")]
            let b = (meshcolors::linear_to_srgb(c) * 255.0).round() as u8;
            rgba.push(b);
        }
        rgba.push(255);
        covered += u64::from(p.coverage > 0.0);
    }
    let png = meshcolors_io::encode_png(width, height, &rgba)?;
    meshcolors_io::save_atomic(&out, &png, &mut |_| {}).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "wrote {} ({width} x {height}, {rays} x {rays} rays per pixel, {covered} pixels touch the mesh) in {:.2} s on {threads} threads",
        out.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}
