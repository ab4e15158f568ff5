//! The GPU test harness: one shared lavapipe device, adapter logging, and image output
//! (actual and difference images) next to the expected data when a comparison fails.
#![expect(clippy::print_stderr, reason = "tests log the adapter and where they wrote images")]

pub mod mirror;
pub mod painting_checks;

use std::path::PathBuf;
use std::sync::OnceLock;

use meshcolors::Mesh;
use meshcolors::ground_truth::PinholeCamera;
use meshcolors::paint::{Bvh, Hit};
use meshcolors_render::{GpuContext, Image};

/// The shared device: a CPU adapter (lavapipe) on Vulkan, created once per test binary.
pub fn gpu() -> &'static GpuContext {
    static CONTEXT: OnceLock<GpuContext> = OnceLock::new();
    CONTEXT.get_or_init(|| {
        let ctx = pollster::block_on(GpuContext::headless(wgpu::Backends::VULKAN, true))
            .expect("a Vulkan adapter (install mesa-vulkan-drivers for lavapipe)");
        eprintln!("GPU tests on: {}", ctx.describe());
        assert_eq!(
            ctx.adapter_info.device_type,
            wgpu::DeviceType::Cpu,
            "the GPU tests expect lavapipe (a CPU adapter), got {}",
            ctx.describe()
        );
        ctx
    })
}

/// A seeded xorshift64 generator (`x ^= x << 13; x ^= x >> 7; x ^= x << 17`): reproducible
/// random resolutions and colors for the GPU tests.
pub fn xorshift(seed: u64) -> impl FnMut() -> u64 {
    let mut rng = meshcolors::rng::XorShift64(seed);
    move || rng.next_u64()
}

/// Where tests write images: `$CARGO_TARGET_TMPDIR`-like folder under the target directory.
pub fn output_dir() -> PathBuf {
    let dir = std::env::var_os("MESHCOLORS_TEST_OUTPUT")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/test-output"), PathBuf::from);
    std::fs::create_dir_all(&dir).expect("create the test output folder");
    dir
}

/// Writes an RGBA8 image as PNG and returns its path.
pub fn write_png(name: &str, image: &Image<[u8; 4]>) -> PathBuf {
    let path = output_dir().join(format!("{name}.png"));
    let bytes: Vec<u8> = image.pixels.iter().flatten().copied().collect();
    image::save_buffer(&path, &bytes, image.width, image.height, image::ExtendedColorType::Rgba8).expect("write png");
    path
}

/// Writes a linear float image (RGB, clamped to [0, 1], scaled by `gain`) as an sRGB PNG.
pub fn write_float_png(name: &str, width: u32, height: u32, pixels: &[[f32; 4]], gain: f32) -> PathBuf {
    let image = Image {
        width,
        height,
        pixels: pixels
            .iter()
            .map(|p| {
                let enc = |c: f32| {
                    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped to 0..=255")]
                    let v = (meshcolors::linear_to_srgb(f64::from((c * gain).clamp(0.0, 1.0))) * 255.0).round() as u8;
                    v
                };
                [enc(p[0]), enc(p[1]), enc(p[2]), 255]
            })
            .collect(),
    };
    write_png(name, &image)
}

/// Error statistics of a comparison.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ErrorStats {
    /// Pixels compared.
    pub pixels: usize,
    /// Largest error.
    pub max: f64,
    /// Mean error.
    pub mean: f64,
    /// Pixels whose error exceeded their bound.
    pub over_bound: usize,
}

/// Compares GPU pixels with expected values under per-pixel bounds; on failure writes the
/// actual image, the expected image and a difference image (scaled to its maximum).
pub fn compare(name: &str, size: [u32; 2], actual: &[[f32; 4]], expected: &[Option<([f32; 4], f64)>]) -> ErrorStats {
    let mut stats = ErrorStats::default();
    let mut diff = vec![[0.0f32; 4]; actual.len()];
    let mut sum = 0.0;
    for (i, e) in expected.iter().enumerate() {
        let Some((value, bound)) = e else { continue };
        let err = (0..4).map(|c| (f64::from(actual[i][c]) - f64::from(value[c])).abs()).fold(0.0, f64::max);
        stats.pixels += 1;
        stats.max = stats.max.max(err);
        sum += err;
        if err > *bound {
            stats.over_bound += 1;
        }
        #[expect(clippy::cast_possible_truncation, reason = "an image")]
        let d = err as f32;
        diff[i] = [d, d, d, 1.0];
    }
    #[expect(clippy::cast_precision_loss, reason = "a mean")]
    {
        stats.mean = if stats.pixels > 0 { sum / stats.pixels as f64 } else { 0.0 };
    }
    if stats.over_bound > 0 {
        let expected_pixels: Vec<[f32; 4]> = expected.iter().map(|e| e.map_or([0.0; 4], |(v, _)| v)).collect();
        write_float_png(&format!("{name}-actual"), size[0], size[1], actual, 1.0);
        write_float_png(&format!("{name}-expected"), size[0], size[1], &expected_pixels, 1.0);
        #[expect(clippy::cast_possible_truncation, reason = "an image gain")]
        let gain = if stats.max > 0.0 { (1.0 / stats.max) as f32 } else { 1.0 };
        let path = write_float_png(&format!("{name}-difference"), size[0], size[1], &diff, gain);
        eprintln!(
            "{name}: {} of {} pixels over their bound; images written next to {}",
            stats.over_bound,
            stats.pixels,
            path.display()
        );
    }
    stats
}

/// A pixel whose centre ray hits the face the GPU drew there.
#[derive(Debug, Clone, Copy)]
pub struct PixelHit {
    /// Column.
    pub x: u32,
    /// Row (top to bottom).
    pub y: u32,
    /// Index into the image's pixels.
    pub index: usize,
    /// The f64 ray's closest hit.
    pub hit: Hit,
}

/// Casts the f64 ray through every pixel centre of `ids` (a capture's face ids: face + 1,
/// 0 for the background) and keeps the pixels where its closest hit on `mesh` is the face
/// the GPU drew; also returns how many pixels were left out because the two disagree (a
/// silhouette pixel the rasteriser gave to a face the ray misses, or another face).
pub fn hits_on_the_gpus_faces(
    mesh: &Mesh,
    bvh: &Bvh,
    pinhole: &PinholeCamera,
    ids: &Image<[u32; 4]>,
) -> (Vec<PixelHit>, usize) {
    let (mut hits, mut other_face) = (Vec::new(), 0);
    for y in 0..ids.height {
        for x in 0..ids.width {
            let index = (y * ids.width + x) as usize;
            let ray = pinhole.ray(f64::from(x) + 0.5, f64::from(y) + 0.5);
            let gpu_face = ids.pixels[index][0].checked_sub(1);
            match bvh.intersect(mesh, &ray) {
                Some(hit) if gpu_face == Some(hit.face) => hits.push(PixelHit { x, y, index, hit }),
                None if gpu_face.is_none() => {}
                _ => other_face += 1,
            }
        }
    }
    (hits, other_face)
}
