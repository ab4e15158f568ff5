//! GPU pixels against the true surface, at every level. For each pixel the CPU casts the
//! pixel centre's ray (f64, the same pinhole camera), finds the face and barycentrics it hits,
//! computes the consistent level of detail from the geometry (each corner's eye distance,
//! view angle and sample spacing, interpolated at the hit, plus the bias) and evaluates the
//! f64 reference there: bilinear on the face's atlas cell, trilinear between the two levels.
//! Nothing expected comes from what the GPU wrote; its face id is used only to leave out the
//! pixels whose centre the rasteriser gave to another face (within an ulp of an edge), which
//! must be rare. A wrong 4D vertex coordinate, a wrong level, a dropped clamp or an inverted
//! blend factor fails here (`scripts/mutants.sh` breaks the shaders on purpose to show it).
//!
//! Bounds, per pixel, derived and stated: the texel format's rounding (RGBA16F: 2^-11 of a
//! value at most 1, twice: the texel and the blend), the device's measured sub-texel weight
//! error (`measure_subtexel_precision`) and position error of the interpolated coordinate
//! (f32 attributes of at most 2^13 texels interpolated in a few operations: 1e-2 texel) times
//! the largest neighbouring-texel difference there, a level error of 1e-3 (f32 logarithms)
//! times the difference between the two levels, and 1e-6.
#![expect(clippy::print_stderr, reason = "the measured figures are reported")]

use std::sync::Arc;

use meshcolors::atlas::{Atlas, AtlasLimits, LayoutOptions, TexelFormat, face_spacing_attribute, vertex_spacing};
use meshcolors::paint::Bvh;
use meshcolors::{DVec3, Filter, LinearRgba, Mesh, MeshColors, MipChain, Resolution, Rgba16};
use meshcolors_render::{
    Camera, FilterMode, GpuContext, LevelPacking, LodMode, MeshRenderer, RenderSettings, bounds,
    measure_subtexel_precision, wanted_features,
};
use meshcolors_tests::mirror::gradients;
use meshcolors_tests::{PixelHit, gpu, hits_on_the_gpus_faces};

/// The bunny at mixed resolutions (R = 1 … 16) with a high-contrast random color per sample,
/// so that neighbouring texels and neighbouring levels differ everywhere.
fn painted_bunny() -> (Arc<Mesh>, MipChain<Rgba16>) {
    let mesh = Arc::new(meshcolors::assets::stanford_bunny());
    let mut next = meshcolors_tests::xorshift(0x243f_6a88_85a3_08d3u64);
    let res: Vec<Resolution> =
        (0..mesh.face_count()).map(|_| Resolution::from_log2((next() % 5) as u8).unwrap()).collect();
    let mut colors = MeshColors::<Rgba16>::with_resolutions(mesh.clone(), res, LinearRgba::ZERO).unwrap();
    let mut keys = Vec::new();
    colors.for_each_key(|k| keys.push(k));
    for k in keys {
        let mut bit = || if next().is_multiple_of(2) { 0.1 } else { 0.9 };
        colors.set(k, LinearRgba::new(bit(), bit(), bit(), 1.0)).unwrap();
    }
    (mesh, MipChain::new(colors).unwrap())
}

/// What the consistent level of detail depends on: the geometry and the camera.
struct LevelGeometry<'a> {
    mesh: &'a Mesh,
    normals: &'a [DVec3],
    spacing: &'a [f32],
    face_spacing: &'a [f32],
    eye: DVec3,
    radians_per_pixel: f64,
    bias: f64,
    top: f64,
}

impl LevelGeometry<'_> {
    /// The consistent level of detail at a surface point, from the geometry: per corner
    /// `log2(distance · radians per pixel / max(|cos view angle|, 1/8)) − log2(spacing)`,
    /// interpolated with the barycentrics (as the rasteriser interpolates the corner values);
    /// inside the face the corners' interpolated `log2(spacing)` moves towards the face's own
    /// by `clamp(12 · min weight, 0, 1)` (0 on the edges, which neighbours share); plus the
    /// bias, clamped to the chain.
    fn level(&self, face: usize, weights: [f64; 3]) -> f64 {
        let mut level = 0.0;
        let mut corners_log_spacing = 0.0;
        for (k, &v) in self.mesh.faces()[face].iter().enumerate() {
            corners_log_spacing += weights[k] * f64::from(self.spacing[v as usize]).log2();
            let p = self.mesh.positions()[v as usize];
            let to_eye = self.eye - p;
            let dist = to_eye.length();
            let cos = (self.normals[v as usize].normalize().dot(to_eye).abs() / dist).max(0.125);
            let corner = (dist * self.radians_per_pixel / cos).log2() - f64::from(self.spacing[v as usize]).log2();
            level += weights[k] * corner;
        }
        let own = (12.0 * weights.iter().copied().fold(f64::INFINITY, f64::min)).clamp(0.0, 1.0);
        level -= own * (f64::from(self.face_spacing[face]).log2() - corners_log_spacing);
        (level + self.bias).clamp(0.0, self.top)
    }
}

/// The views and filters checked: a name, the camera's distance (1: the whole mesh fills
/// the view), the level-of-detail bias and the filter.
type View = (&'static str, f32, f32, FilterMode);

/// Renders `views` of the painted bunny on `ctx` with an atlas of `layout` and checks every
/// pixel against the true surface; returns the pixels compared per nearest level.
fn check_views(ctx: &GpuContext, layout: LayoutOptions, views: &[View]) -> ([usize; 8], LevelPacking) {
    let (mesh, chain) = painted_bunny();
    let format = TexelFormat::Rgba16Float;
    let atlas = Atlas::build(&chain, layout, format).unwrap();
    // Measured on the shared device: the same adapter and driver (the probe's target is wider
    // than a small-texture device allows).
    let precision = measure_subtexel_precision(gpu(), format).unwrap();
    let renderer = MeshRenderer::new(&ctx.device);
    let mut scene =
        renderer.create_scene(&ctx.device, &ctx.queue, &atlas, &mesh, chain.base().face_resolutions()).unwrap();
    renderer.enable_software(&ctx.device, &ctx.queue, &mut scene, &chain).unwrap();
    let (center, radius) = bounds(&mesh);
    let bvh = Bvh::new(&mesh);
    let normals = mesh.vertex_normals();
    let spacing = vertex_spacing(&mesh, chain.base().face_resolutions());
    let face_spacing: Vec<f32> =
        (0..mesh.face_count()).map(|f| face_spacing_attribute(&mesh, chain.base().face_resolutions(), f)).collect();
    #[expect(clippy::cast_precision_loss, reason = "few levels")]
    let top = (chain.level_count() - 1) as f64;
    let size = [192u32, 160u32];
    let texel_rounding = 2f64.powi(-11);
    let weight_error = precision.max_error + precision.result_step.map_or(0.0, |s| s / 2.0);
    let mut levels_seen = [0usize; 8];
    // Close (magnified, level 0), whole mesh (about 1:1 for the finest faces), small on
    // screen (minified), and small with a bias, so that every level is shown.
    for &(name, dolly, bias, filter) in views {
        let software = filter == FilterMode::Software;
        #[expect(clippy::cast_possible_truncation, reason = "render space")]
        let camera = Camera::framing(radius as f32, glam::Vec3::new(0.3, 0.25, 1.0)).dolly(dolly, radius as f32);
        let settings = RenderSettings {
            filter,
            lighting: false,
            lod_mode: LodMode::Consistent,
            lod_bias: bias,
            ..RenderSettings::default()
        };
        let cap = renderer.capture(ctx, &scene, &camera, &settings, size).unwrap();
        let pinhole = camera.pinhole(center, size).unwrap();
        let eye = pinhole.eye();
        let geometry = LevelGeometry {
            mesh: &mesh,
            normals: &normals,
            spacing: &spacing,
            face_spacing: &face_spacing,
            eye,
            radians_per_pixel: f64::from(camera.fov_y) / f64::from(size[1]),
            bias: f64::from(bias),
            top,
        };
        let (mut compared, mut worst, mut worst_ratio) = (0usize, 0.0f64, 0.0f64);
        let (hits, other_face) = hits_on_the_gpus_faces(&mesh, &bvh, &pinhole, &cap.ids);
        for PixelHit { x, y, index: i, hit } in hits {
            let face = hit.face as usize;
            let level = if filter == FilterMode::Bilinear { 0.0 } else { geometry.level(face, hit.bary.weights()) };
            // The atlas shows bilinear on the face's cells; the software path evaluates the
            // mesh colors linear filter in the shader.
            let frame = atlas.layout().face(face).frame;
            let surface = if software { Filter::Linear } else { Filter::AtlasBilinear(frame) };
            let expected = chain.eval_trilinear(level, face, hit.bary, surface).unwrap();
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "a small level")]
            let l0 = level.floor() as usize;
            let frac = level - level.floor();
            let page = atlas.layout().blocks()[atlas.layout().face(face).block as usize].page;
            let mut bound = 2.0 * texel_rounding + 1e-6;
            if software {
                // Samples read as 16-bit unorm and f32 barycentrics (1e-5 of a face, times
                // R <= 16 lattice steps of at most 0.8): 5e-4.
                bound += 5e-4;
            }
            for (l, w) in [(l0, 1.0 - frac), ((l0 + 1).min(top as usize), frac)] {
                if w > 0.0 && !software {
                    let [px, py] = atlas.face_position(face, hit.bary, l);
                    let (gx, gy) = gradients(&atlas, l, page, px, py);
                    bound += w * (1e-2 + weight_error) * (gx + gy);
                }
            }
            if frac > 0.0 {
                let c0 = chain.eval(l0, face, hit.bary, surface).unwrap();
                let c1 = chain.eval((l0 + 1).min(top as usize), face, hit.bary, surface).unwrap();
                bound += 1e-3 * c0.max_abs_diff(c1);
            }
            let got = cap.color.pixels[i];
            let err = (0..4).map(|c| (f64::from(got[c]) - expected.0[c]).abs()).fold(0.0, f64::max);
            assert!(
                err <= bound,
                "{name}: pixel ({x}, {y}) face {face} level {level:.3}: GPU {got:?}, true surface {:?}, error {err:.4} over {bound:.4}",
                expected.0
            );
            worst = worst.max(err);
            worst_ratio = worst_ratio.max(err / bound);
            levels_seen[(level.round() as usize).min(7)] += 1;
            compared += 1;
        }
        eprintln!(
            "{name}: {compared} pixels against the true surface, worst error {worst:.2e} ({:.0} % of its bound), {other_face} left out (centre on another face or off the mesh)",
            worst_ratio * 100.0
        );
        assert!(compared > 800, "{name}: only {compared} pixels compared");
        assert!(other_face * 100 <= compared, "{name}: {other_face} pixels on another face than the ray's");
    }
    (levels_seen, scene.atlas.packing().clone())
}

#[test]
fn gpu_pixels_match_the_true_surface_at_every_level() {
    // Close (magnified, level 0), whole mesh (about 1:1 for the finest faces), small on
    // screen (minified), and small with a bias, so that every level is shown.
    let views: [View; 8] = [
        ("close, bilinear", 0.35, 0.0, FilterMode::Bilinear),
        ("close, trilinear", 0.35, 0.0, FilterMode::Trilinear),
        ("whole, trilinear", 1.0, 0.0, FilterMode::Trilinear),
        ("small, trilinear", 2.5, 0.0, FilterMode::Trilinear),
        ("whole, trilinear, bias 1.5", 1.0, 1.5, FilterMode::Trilinear),
        ("small, trilinear, bias 2.3", 2.5, 2.3, FilterMode::Trilinear),
        ("whole, software", 1.0, 0.0, FilterMode::Software),
        ("small, software, bias 1.5", 2.5, 1.5, FilterMode::Software),
    ];
    let (levels_seen, _) = check_views(gpu(), LayoutOptions::default(), &views);
    eprintln!("pixels per nearest level: {levels_seen:?}");
    assert!(levels_seen[..5].iter().all(|&n| n > 0), "every level shown: {levels_seen:?}");
}

/// A lavapipe device that allows textures of at most `size` texels a side.
fn small_texture_device(size: u32) -> GpuContext {
    pollster::block_on(async {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::VULKAN;
        let instance = wgpu::Instance::new(desc);
        let adapter = instance
            .enumerate_adapters(wgpu::Backends::VULKAN)
            .await
            .into_iter()
            .find(|a| a.get_info().device_type == wgpu::DeviceType::Cpu)
            .expect("lavapipe");
        let mut limits = adapter.limits();
        limits.max_texture_dimension_2d = size;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("small textures"),
                required_features: wanted_features(adapter.features()),
                required_limits: limits,
                ..Default::default()
            })
            .await
            .expect("a lavapipe device with small textures");
        GpuContext::from_parts(device, queue, adapter.get_info())
    })
}

#[test]
fn levels_packed_into_further_layers_and_pages_match_the_true_surface() {
    // Pages of at most 256 texels and textures of at most 512: the atlas has several pages,
    // and the coarser levels do not fit beside level 0, so they go into further layers.
    let ctx = small_texture_device(512);
    let layout =
        LayoutOptions { limits: AtlasLimits { max_page_size: 256, ..AtlasLimits::WEBGPU }, ..LayoutOptions::default() };
    let views: [View; 3] = [
        ("whole, trilinear, several pages", 1.0, 0.0, FilterMode::Trilinear),
        ("whole, trilinear, bias 1.5, several pages", 1.0, 1.5, FilterMode::Trilinear),
        ("small, trilinear, bias 2.3, several pages", 2.5, 2.3, FilterMode::Trilinear),
    ];
    let (levels_seen, packing) = check_views(&ctx, layout, &views);
    eprintln!("several pages: pixels per nearest level {levels_seen:?}, packing {packing:?}");
    assert!(packing.levels.iter().any(|l| l.first_layer > 0), "a level in further layers: {packing:?}");
    assert!(levels_seen[..5].iter().all(|&n| n > 0), "every level shown: {levels_seen:?}");
}
