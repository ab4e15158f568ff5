//! Long painting runs on a real-size mesh: hundreds of scripted strokes of varied radius,
//! blend mode and color, with refinement, resolution changes, optimise, undo and redo in
//! between (`meshcolors::paint::script`). After every step the atlas shows exactly what the
//! samples hold at every lattice point of the faces the step changed, on every level, and
//! every opaque stamp left its color within its hard core; every few steps the whole atlas
//! and the mip chain are checked against ones built from scratch.
//!
//! The mesh: the PLY file named by `MESHCOLOR_LARGE_PLY` (`scripts/test.sh` sets it to the
//! Stanford dragon's 202 520-triangle scan, `scripts/fetch-dragon.sh res2`), else the bunny
//! subdivided three times (235 136 faces).
#![expect(clippy::print_stderr, reason = "the run reports what it did")]

use std::sync::Arc;
use std::time::Instant;

use meshcolors::PaintError;
use meshcolors::atlas::{Atlas, AtlasLimits, LayoutOptions, TexelFormat};
use meshcolors::paint::Canvas;
use meshcolors::paint::script::{ScriptOptions, ScriptStep, painting_script, run_step};
use meshcolors::{ColorStorage as _, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16, procedural};
use meshcolors_tests::painting_checks::{atlas_matches_chain, chain_matches_rebuild, is_opaque, opaque_stamps_landed};

fn large_mesh() -> (String, Arc<Mesh>) {
    if let Some(path) = std::env::var_os("MESHCOLOR_LARGE_PLY") {
        let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("reading {}: {e}", path.to_string_lossy()));
        let mut imported = meshcolors_io::read_ply(&bytes).expect("a PLY mesh");
        imported.drop_repeated_vertex_faces();
        let name = std::path::Path::new(&path).file_name().map_or_else(String::new, |n| n.to_string_lossy().into());
        return (name, Arc::new(imported.to_mesh().expect("a valid mesh")));
    }
    let bunny = meshcolors::assets::stanford_bunny();
    let big = procedural::subdivide(&procedural::subdivide(&procedural::subdivide(&bunny)));
    ("the bunny subdivided 3x".into(), Arc::new(big))
}

/// A random color per vertex: the highest contrast vertex colors can have.
fn random_vertex_colors(mesh: Arc<Mesh>, seed: u64) -> MeshColors<Rgba16> {
    let mut colors = MeshColors::<Rgba16>::new(mesh, Resolution::ONE, LinearRgba::ZERO).unwrap();
    let mut x = seed;
    let mut next = || {
        x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for s in colors.vertex_samples_mut() {
        *s = Rgba16::from_linear(LinearRgba::new(next(), next(), next(), 1.0));
    }
    colors
}

/// Runs the stroke of `step` one stamp per point (`Canvas::stamp`), checking every opaque
/// stamp right after it: a later stamp that refines faces where an earlier one painted
/// (possible where a refinement was refused) changes which samples lie in that core. Other
/// steps may be refused for want of room in the atlas: then the document must be as it was.
fn stamp_by_stamp(
    canvas: &mut Canvas,
    step: &ScriptStep,
    landed: &mut usize,
    refused: &mut usize,
) -> Vec<meshcolors::paint::Edit> {
    let ScriptStep::Stroke { brush, points } = step else {
        let before = canvas.colors().clone();
        return match run_step(canvas, step) {
            Ok(edits) => edits,
            Err(PaintError::Atlas(e)) => {
                *refused += 1;
                let after = canvas.colors();
                assert_eq!(
                    after.face_resolutions(),
                    before.face_resolutions(),
                    "a refused step changed resolutions ({e})"
                );
                assert_eq!(after.vertex_samples(), before.vertex_samples(), "a refused step changed samples ({e})");
                Vec::new()
            }
            Err(e) => panic!("{}: {e}", step_name(step)),
        };
    };
    let mut edits = vec![canvas.begin_stroke(*brush, 0.0).unwrap()];
    for &(p, n) in points {
        let edit = canvas.stamp(p, n, 1.0).unwrap();
        if is_opaque(brush) {
            let (seen, _) = opaque_stamps_landed(canvas, brush, &edit.stamps)
                .unwrap_or_else(|e| panic!("right after an opaque stamp: {e}"));
            *landed += seen;
        }
        edits.push(edit);
    }
    edits.push(canvas.end_stroke().unwrap());
    edits
}

/// A canvas of `mesh` with a random color per vertex (`seed`), adaptive refinement up to
/// R = `cap`, and an atlas for painting within WebGPU's limits.
fn painting_canvas(mesh: Arc<Mesh>, seed: u64, cap: u64) -> Canvas {
    let mut canvas = Canvas::new(random_vertex_colors(mesh, seed)).unwrap();
    canvas.settings.adaptive_cap = Resolution::from_segments(cap).ok();
    let options = LayoutOptions { limits: AtlasLimits::WEBGPU, ..LayoutOptions::for_painting() };
    canvas.enable_atlas(options, TexelFormat::Rgba16Float).unwrap();
    canvas
}

/// Runs `script` on `canvas`, checking after every step (and, with `per_stamp`, after every
/// stamp). Returns (strokes, stamps, opaque stamps that had a sample in their core, opaque
/// stamps, compactions between steps, warnings).
fn run_checked(canvas: &mut Canvas, steps: &[ScriptStep], full_check_every: usize, per_stamp: bool) -> [usize; 6] {
    let [mut strokes, mut stamps, mut landed, mut opaque, mut relayouts, mut warnings] = [0usize; 6];
    for (i, step) in steps.iter().enumerate() {
        let edits = if per_stamp {
            stamp_by_stamp(canvas, step, &mut landed, &mut warnings)
        } else {
            run_step(canvas, step).unwrap_or_else(|e| panic!("step {i} ({step:?}): {e}"))
        };
        // A stamp never lays the atlas out again; between steps the atlas may be compacted.
        assert!(
            !edits.iter().any(|e| e.atlas.relayout && !e.stamps.is_empty()),
            "step {i}: a stamp laid the atlas out again"
        );
        relayouts += edits.iter().filter(|e| e.atlas.relayout).count();
        warnings += edits.iter().filter(|e| e.warning.is_some()).count();
        let mut faces: Vec<u32> = edits.iter().flat_map(|e| e.faces.iter().copied()).collect();
        faces.sort_unstable();
        faces.dedup();
        let atlas = canvas.atlas().expect("the atlas is enabled");
        if let Err(e) = atlas_matches_chain(atlas, canvas.chain(), faces.iter().copied()) {
            panic!("after step {i} ({}): {e}", step_name(step));
        }
        if let ScriptStep::Stroke { brush, .. } = step {
            strokes += 1;
            let records: Vec<_> = edits.iter().flat_map(|e| e.stamps.iter().copied()).collect();
            stamps += records.len();
            if is_opaque(brush) {
                if !per_stamp {
                    let (seen, _) = opaque_stamps_landed(canvas, brush, &records)
                        .unwrap_or_else(|e| panic!("after step {i} (an opaque stroke): {e}"));
                    landed += seen;
                }
                opaque += records.len();
            }
        }
        if (i + 1) % full_check_every == 0 || i + 1 == steps.len() {
            chain_matches_rebuild(canvas).unwrap_or_else(|e| panic!("after step {i}: the mip chain: {e}"));
            let all = 0..u32::try_from(canvas.mesh().face_count()).unwrap();
            atlas_matches_chain(canvas.atlas().unwrap(), canvas.chain(), all)
                .unwrap_or_else(|e| panic!("after step {i}: the whole atlas: {e}"));
        }
    }
    [strokes, stamps, landed, opaque, relayouts, warnings]
}

fn step_name(step: &ScriptStep) -> &'static str {
    match step {
        ScriptStep::Stroke { .. } => "a stroke",
        ScriptStep::Undo => "undo",
        ScriptStep::Redo => "redo",
        ScriptStep::Optimise { .. } => "optimise",
        ScriptStep::Refine { .. } => "a resolution change",
    }
}

#[test]
fn a_long_painting_run_on_a_large_mesh_keeps_the_atlas_equal_to_the_samples() {
    let (name, mesh) = large_mesh();
    assert!(mesh.face_count() >= 200_000, "{name} has {} faces; the run needs 200k or more", mesh.face_count());
    let started = Instant::now();
    let mut canvas = painting_canvas(mesh.clone(), 5, 64);
    let fresh_texels = canvas.atlas().unwrap().layout().texel_count();
    let script = painting_script(
        &canvas,
        &ScriptOptions {
            strokes: 250,
            seed: 2026,
            radius: [0.002, 0.03],
            optimise_every: 100,
            ..ScriptOptions::default()
        },
    );
    let [strokes, stamps, landed, opaque, relayouts, warnings] = run_checked(&mut canvas, &script, 40, false);
    let atlas = canvas.atlas().unwrap();
    let layout = atlas.layout();
    let fresh = Atlas::build(
        &MipChain::new(canvas.colors().clone()).unwrap(),
        LayoutOptions::default(),
        TexelFormat::Rgba16Float,
    )
    .unwrap();
    #[expect(clippy::cast_precision_loss, reason = "a ratio")]
    let ratio = layout.texel_count() as f64 / fresh.layout().texel_count() as f64;
    eprintln!(
        "{name} ({} faces): {} steps ({strokes} strokes, {stamps} stamps, {landed} of {opaque} opaque stamps with samples in their core) in {:.1} s; {} levels, {} bands, {relayouts} compactions, {warnings} warnings; atlas {} -> {} texels, {ratio:.2}x the static layout of the painted document; {} samples",
        mesh.face_count(),
        script.len(),
        started.elapsed().as_secs_f64(),
        layout.level_count(),
        layout.band_count(),
        fresh_texels,
        layout.texel_count(),
        canvas.colors().sample_count(),
    );
    assert!(strokes >= 200, "the script made {strokes} strokes");
    assert!(canvas.chain().level_count() >= 6, "the run refined up to R = 32 or more");
    assert!(landed * 10 >= opaque * 8, "only {landed} of {opaque} opaque stamps had a sample in their core");
    assert!(
        relayouts * 50 <= script.len(),
        "{relayouts} compactions in {} steps: the layout grows, it is rarely laid out again",
        script.len()
    );
    assert_eq!(warnings, 0, "no refinement was refused");
    assert!(ratio <= 1.5, "the grown atlas is {ratio:.2}x the static layout of the same document");
}

#[test]
fn an_atlas_at_its_size_limit_paints_at_the_resolution_it_has_and_stays_equal_to_the_samples() {
    // The bunny as vertex colors, with an atlas budget of twelve times its fresh size: the small
    // brushes below ask for much finer resolutions than that holds.
    let mesh = Arc::new(meshcolors::assets::stanford_bunny());
    let colors = random_vertex_colors(mesh, 9);
    let fresh =
        Atlas::build(&MipChain::new(colors.clone()).unwrap(), LayoutOptions::for_painting(), TexelFormat::Rgba16Float)
            .unwrap();
    let limits = AtlasLimits { max_bytes: 12 * fresh.byte_size(), ..AtlasLimits::WEBGPU };
    let mut canvas = Canvas::new(colors).unwrap();
    canvas.settings.adaptive_cap = Resolution::from_segments(64).ok();
    canvas.enable_atlas(LayoutOptions { limits, ..LayoutOptions::for_painting() }, TexelFormat::Rgba16Float).unwrap();
    let script = painting_script(
        &canvas,
        &ScriptOptions { strokes: 40, seed: 3, radius: [0.004, 0.02], ..ScriptOptions::default() },
    );
    let [strokes, stamps, landed, opaque, _, warnings] = run_checked(&mut canvas, &script, 10, true);
    let bytes = canvas.atlas().unwrap().byte_size();
    eprintln!(
        "budget {} bytes: {strokes} strokes, {stamps} stamps ({landed} of {opaque} opaque ones with samples in their core), {warnings} warnings; atlas {bytes} bytes",
        limits.max_bytes
    );
    assert!(warnings > 0, "the budget was reached and the painter told");
    assert!(bytes <= limits.max_bytes, "the atlas stays within its budget");
    assert!(landed > 0, "opaque stamps still paint");
}

/// Every face's frame, side and corners in the canvas's atlas (what the display depends on
/// besides the samples).
fn atlas_frames(c: &Canvas) -> Vec<(meshcolors::AtlasFrame, u8, [u8; 3])> {
    let layout = c.atlas().unwrap().layout();
    (0..c.mesh().face_count())
        .map(|f| {
            let p = layout.face(f);
            (p.frame, p.side, p.corners)
        })
        .collect()
}

/// Every stored sample's bits and every face's resolution.
fn sample_state(c: &Canvas) -> (Vec<(meshcolors::SampleKey, [u16; 4])>, Vec<Resolution>) {
    let colors = c.colors();
    let mut out = Vec::new();
    colors.for_each_key(|k| out.push((k, Rgba16::from_linear(colors.get(k).unwrap()).0)));
    (out, colors.face_resolutions().to_vec())
}

#[test]
fn undoing_every_step_on_a_large_mesh_with_random_vertex_colors_gives_back_the_atlas() {
    // What the browser test shows on the bunny (undo-all within 1/255 over the viewport), here
    // on a real-size mesh with a random color per vertex: strokes of radii 0.3–3 % of the
    // diagonal refine faces to different resolutions, with resolution changes between them;
    // undoing them all gives back every sample and every face's partner, side and corners,
    // and the atlas shows the samples at every lattice point; redoing them gives the layout
    // the steps had.
    let (name, mesh) = large_mesh();
    let mut canvas = painting_canvas(mesh, 11, 32);
    let (frames_before, samples_before) = (atlas_frames(&canvas), sample_state(&canvas));
    let script = painting_script(
        &canvas,
        &ScriptOptions {
            strokes: 16,
            seed: 4242,
            radius: [0.003, 0.03],
            undo_every: 0,
            optimise_every: 0,
            refine_every: 4,
            ..ScriptOptions::default()
        },
    );
    for (i, step) in script.iter().enumerate() {
        run_step(&mut canvas, step).unwrap_or_else(|e| panic!("step {i} ({step:?}): {e}"));
    }
    let frames_after = atlas_frames(&canvas);
    let moved = (0..frames_before.len()).filter(|&f| frames_after[f] != frames_before[f]).count();
    assert!(moved > 100, "{name}: the steps moved only {moved} faces in the atlas");
    let mut undone = 0;
    while canvas.undo().unwrap().is_some() {
        undone += 1;
    }
    assert!(undone >= 8, "{name}: only {undone} steps to undo");
    let frames = atlas_frames(&canvas);
    let differing: Vec<usize> = (0..frames.len()).filter(|&f| frames[f] != frames_before[f]).take(8).collect();
    assert!(differing.is_empty(), "{name}: after undoing {undone} steps these faces sit differently: {differing:?}");
    assert!(sample_state(&canvas) == samples_before, "{name}: undoing every step gives back every sample");
    let all = 0..u32::try_from(canvas.mesh().face_count()).unwrap();
    atlas_matches_chain(canvas.atlas().unwrap(), canvas.chain(), all).unwrap_or_else(|e| panic!("{name}: {e}"));
    while canvas.redo().unwrap().is_some() {}
    let redone = atlas_frames(&canvas);
    let differing = (0..redone.len()).filter(|&f| redone[f] != frames_after[f]).count();
    assert_eq!(differing, 0, "{name}: redoing every step gives back the layout the steps had");
}
