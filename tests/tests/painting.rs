//! Painting with adaptive refinement keeps the GPU scene exact: after many stamps applied
//! incrementally (dirty rectangles, moved vertices, a texture that grows by a GPU copy), the
//! scene draws exactly what a scene built from scratch from the same canvas draws, with the
//! atlas's texels kept on the CPU and with them streamed (the app's way).
#![expect(clippy::print_stderr, reason = "the measured figures are reported")]

use meshcolors::atlas::{LayoutOptions, TexelFormat, TexelStore};
use meshcolors::paint::{Brush, Canvas, Ray};
use meshcolors::{DVec3, LinearRgba, MeshColors, Resolution, Rgba16};
use meshcolors_render::{Camera, FilterMode, MeshRenderer, RenderSettings, SceneSource, bounds};
use meshcolors_tests::gpu;

/// What the renderer draws `canvas` from (its atlas enabled).
fn source(canvas: &Canvas) -> SceneSource<'_> {
    SceneSource {
        mesh: canvas.mesh(),
        resolutions: canvas.colors().face_resolutions(),
        atlas: canvas.atlas().expect("the atlas is enabled"),
        chain: Some(canvas.chain()),
        planes: canvas.material_planes(),
    }
}

#[test]
fn incremental_scene_updates_equal_a_fresh_scene() {
    for store in [TexelStore::Kept, TexelStore::Streamed] {
        incremental_updates_equal_a_fresh_scene(store);
    }
}

fn incremental_updates_equal_a_fresh_scene(store: TexelStore) {
    let ctx = gpu();
    let mesh = std::sync::Arc::new(meshcolors::assets::stanford_bunny());
    let colors = MeshColors::<Rgba16>::new(
        mesh.clone(),
        Resolution::from_segments(2).unwrap(),
        LinearRgba::new(0.7, 0.7, 0.7, 1.0),
    )
    .unwrap();
    let mut canvas = Canvas::new(colors).unwrap();
    canvas.settings.adaptive_cap = Some(Resolution::from_segments(16).unwrap());
    canvas.enable_atlas_with(LayoutOptions::for_painting(), TexelFormat::Rgba16Float, store).unwrap();
    let renderer = MeshRenderer::new(&ctx.device);
    let mut scene = renderer.create_scene_from(&ctx.device, &ctx.queue, &source(&canvas)).unwrap();
    let (center, radius) = bounds(&mesh);
    let (mut sent, mut relayouts, mut moved, mut grown) = (0u64, 0, 0usize, 0);
    let brush = Brush {
        radius: 0.15 * radius,
        hardness: 0.7,
        flow: 0.8,
        color: LinearRgba::new(0.9, 0.2, 0.1, 1.0),
        ..Brush::default()
    };
    for stroke in 0..4 {
        canvas.begin_stroke(brush, 0.0).unwrap();
        for i in 0..12 {
            let t = f64::from(i) / 11.0 - 0.5;
            let origin = center + DVec3::new(t * radius, (f64::from(stroke) - 1.5) * 0.3 * radius, 3.0 * radius);
            let Some(hit) = canvas.pick(&Ray { origin, direction: DVec3::NEG_Z }) else { continue };
            let normal = canvas.surface_normal(hit.face, hit.bary);
            let edit = canvas.stamp(hit.position, normal, 1.0).unwrap();
            relayouts += usize::from(edit.atlas.relayout);
            moved += edit.atlas.moved.len();
            let size = scene.atlas.byte_size();
            sent += renderer.apply_change(&ctx.device, &ctx.queue, &mut scene, &source(&canvas), &edit.atlas).unwrap();
            grown += usize::from(scene.atlas.byte_size() != size);
        }
        canvas.end_stroke().unwrap();
    }
    let undo = canvas.undo().unwrap().unwrap();
    sent += renderer.apply_change(&ctx.device, &ctx.queue, &mut scene, &source(&canvas), &undo.atlas).unwrap();
    assert!(moved > 0, "the strokes refined faces");
    assert!(grown > 0, "the texture grew while painting");
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let camera = Camera::framing(radius as f32, glam::Vec3::new(0.0, 0.0, 1.0));
    let settings = RenderSettings { filter: FilterMode::Trilinear, lighting: false, ..RenderSettings::default() };
    let a = renderer.capture(ctx, &scene, &camera, &settings, [160, 160]).unwrap();
    let fresh = renderer.create_scene_from(&ctx.device, &ctx.queue, &source(&canvas)).unwrap();
    let b = renderer.capture(ctx, &fresh, &camera, &settings, [160, 160]).unwrap();
    assert!(a.ids.pixels == b.ids.pixels, "incremental vertices differ from fresh ones");
    assert!(a.coord.pixels == b.coord.pixels, "incremental atlas coordinates differ");
    assert!(a.color.pixels == b.color.pixels, "incremental atlas texels differ");
    eprintln!(
        "painting ({store:?} texels): {moved} face moves, {grown} texture growths, {relayouts} new layouts, {sent} bytes sent incrementally"
    );
}
