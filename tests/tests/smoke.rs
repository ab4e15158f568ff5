//! The renderer draws the bunny on lavapipe: something is drawn, the background stays, and the
//! image is written for people to look at.

use std::sync::Arc;

use meshcolors::atlas::{Atlas, LayoutOptions, TexelFormat};
use meshcolors::{LinearRgba, MeshColors, MipChain, Resolution, Rgba16};
use meshcolors_render::{Camera, FilterMode, MeshRenderer, RenderSettings, ViewMode, bounds};
use meshcolors_tests::{gpu, write_png};

#[test]
fn the_bunny_renders_in_every_mode() {
    let ctx = gpu();
    let mesh = Arc::new(meshcolors::assets::stanford_bunny());
    let mut colors =
        MeshColors::<Rgba16>::new(mesh.clone(), Resolution::from_segments(8).unwrap(), LinearRgba::ZERO).unwrap();
    colors
        .fill_with(|p| {
            LinearRgba::new(
                0.5 + 0.5 * (6.0 * p.x).sin(),
                0.5 + 0.5 * (6.0 * p.y).sin(),
                0.5 + 0.5 * (6.0 * p.z).sin(),
                1.0,
            )
        })
        .expect("a finite field");
    let chain = MipChain::new(colors).unwrap();
    let atlas = Atlas::build(&chain, LayoutOptions::default(), TexelFormat::Rgba16Float).unwrap();
    let renderer = MeshRenderer::new(&ctx.device);
    let scene = renderer.create_scene(&ctx.device, &ctx.queue, &atlas, &mesh, chain.base().face_resolutions()).unwrap();
    let (_, radius) = bounds(&mesh);
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let camera = Camera::framing(radius as f32, glam::Vec3::new(0.3, 0.2, 1.0));
    for (filter, view, wireframe) in [
        (FilterMode::Trilinear, ViewMode::Color, false),
        (FilterMode::Nearest, ViewMode::Color, false),
        (FilterMode::Bilinear, ViewMode::Color, true),
        (FilterMode::Anisotropic, ViewMode::Color, false),
        (FilterMode::Trilinear, ViewMode::MipLevel, false),
        (FilterMode::Trilinear, ViewMode::ResolutionHeatMap, false),
    ] {
        let settings = RenderSettings { filter, view, wireframe, ..RenderSettings::default() };
        let image = renderer.render_image(ctx, &scene, &camera, &settings, [256, 256], [0.0, 0.0, 0.0, 1.0]).unwrap();
        let path = write_png(&format!("smoke-{}-{view:?}-{wireframe}", filter.name()), &image);
        let covered = image.pixels.iter().filter(|p| p[..3] != [0, 0, 0]).count();
        assert!(covered > 256 * 256 / 10, "{}: only {covered} pixels drawn ({})", filter.name(), path.display());
        assert_eq!(image.pixels[0], [0, 0, 0, 255], "the corner stays background");
    }
}
