//! The rendering benchmark's views and their ground truth: what each mode's pixels are scored
//! against.
//!
//! A view is a camera and the texel scale it shows, measured from the geometry (pixels per
//! texel: a face's lattice spacing, its mean edge length over `R`, divided by the pixel's
//! footprint at the hit, eye distance times the angle of a pixel; the median over a grid of
//! rays). The *1:1* view dollies the framing camera until that median is 1; the *close* view
//! moves 4× closer to the surface point at the image centre (about 4 pixels per texel); the
//! *minified* view is the 1:1 view 8× farther (about 1/8).
//!
//! The ground truth is [`GroundTruth`] in f64: per pixel the mean of `16 × 16` jittered rays
//! through the pixel, each evaluated with the mesh colors linear filter at the finest level.
//! It is computed on an even subset of the covered pixels (every `k`-th pixel whose centre ray
//! hits, at most [`TRUTH_PIXELS`]). A pixel is *scored* when all its rays hit the mesh and it
//! lies on one smooth piece of surface: the hits of rays through its four corners lie within
//! 30° of the tangent plane of the face its centre hits, seen from the centre hit (a pixel
//! across an occluding edge mixes two surfaces, which no texture filter can show: such pixels
//! count as left out, the same ones for every mode).

use std::sync::Arc;

use meshcolors::ground_truth::{GroundTruth, PinholeCamera, SurfaceFilter, TruthPixel, parallel_map};
use meshcolors::paint::{Bvh, Hit};
use meshcolors::{ColorStorage, DVec3, Mesh, MeshColors};
use meshcolors_render::Camera;

/// Rays per pixel side of the ground truth.
pub const TRUTH_RAYS_PER_SIDE: u32 = 16;

/// The most pixels of a view the ground truth is computed for (`MESHCOLOR_RENDER_BENCH_PIXELS`
/// overrides it).
pub const TRUTH_PIXELS: usize = 12_000;

/// One benchmark view.
#[derive(Debug, Clone, Copy)]
pub struct BenchView {
    /// "close", "1:1" or "minified".
    pub name: &'static str,
    /// The GPU camera (render space: world minus the bounding-box centre).
    pub camera: Camera,
    /// Median pixels per texel at the surface, measured.
    pub pixels_per_texel: f64,
}

/// The f64 pinhole camera of a GPU camera, in world space ([`Camera::pinhole`]).
pub fn pinhole(camera: &Camera, center: DVec3, size: [u32; 2]) -> PinholeCamera {
    camera.pinhole(center, size).expect("a benchmark camera is valid")
}

/// The hit of the ray through image point `(x, y)`, and its distance from the eye.
fn cast(mesh: &Mesh, bvh: &Bvh, camera: &PinholeCamera, x: f64, y: f64) -> Option<(Hit, f64)> {
    bvh.intersect(mesh, &camera.ray(x, y)).map(|hit| (hit, (hit.position - camera.eye()).length()))
}

/// Median pixels per texel over a 48 × 48 grid of rays (NaN if none hits).
pub fn pixels_per_texel(mesh: &Mesh, bvh: &Bvh, resolutions: &[u32], camera: &PinholeCamera, fov_y: f64) -> f64 {
    let [w, h] = camera.size();
    let radians_per_pixel = fov_y / f64::from(h);
    let mut ratios = Vec::new();
    for j in 0..48 {
        for i in 0..48 {
            let (x, y) = ((f64::from(i) + 0.5) * f64::from(w) / 48.0, (f64::from(j) + 0.5) * f64::from(h) / 48.0);
            let Some((hit, distance)) = cast(mesh, bvh, camera, x, y) else { continue };
            let face = hit.face as usize;
            let [a, b, c] = mesh.face_positions(face);
            let edge = ((b - a).length() + (c - b).length() + (a - c).length()) / 3.0;
            let spacing = edge / f64::from(resolutions[face]);
            ratios.push(spacing / (distance * radians_per_pixel));
        }
    }
    if ratios.is_empty() {
        return f64::NAN;
    }
    ratios.sort_by(f64::total_cmp);
    ratios[ratios.len() / 2]
}

/// The three views of a mesh (see the module doc).
pub fn views(mesh: &Mesh, resolutions: &[u32], center: DVec3, radius: f64, size: [u32; 2]) -> Vec<BenchView> {
    let bvh = Bvh::new(mesh);
    #[expect(clippy::cast_possible_truncation, reason = "render space")]
    let r = radius as f32;
    let measure = |camera: &Camera| {
        pixels_per_texel(mesh, &bvh, resolutions, &pinhole(camera, center, size), f64::from(camera.fov_y))
    };
    let mut one = Camera::framing(r, glam::Vec3::new(0.35, 0.25, 1.0));
    for _ in 0..4 {
        let m = measure(&one);
        if !m.is_finite() {
            break;
        }
        #[expect(clippy::cast_possible_truncation, reason = "a dolly factor")]
        let factor = m as f32;
        one = one.dolly(factor, r);
    }
    let mut close = one;
    let p = pinhole(&one, center, size);
    if let Some((hit, _)) = cast(mesh, &bvh, &p, f64::from(size[0]) / 2.0, f64::from(size[1]) / 2.0) {
        #[expect(clippy::cast_possible_truncation, reason = "render space")]
        let target = {
            let t = hit.position - center;
            glam::Vec3::new(t.x as f32, t.y as f32, t.z as f32)
        };
        close.eye = target + (one.eye - target) / 4.0;
        close.target = target;
        close = close.dolly(1.0, r);
    }
    let minified = one.dolly(8.0, r);
    [("close", close), ("1:1", one), ("minified", minified)]
        .into_iter()
        .map(|(name, camera)| BenchView { name, camera, pixels_per_texel: measure(&camera) })
        .collect()
}

/// The ground truth of one view at the pixels scored.
#[derive(Debug, Clone)]
pub struct ViewTruth {
    /// Pixel indices (`y · width + x`) the truth was computed for.
    pub pixels: Vec<usize>,
    /// The truth at each, with whether it is scored (fully covered and smooth) and the face
    /// its centre ray hits.
    pub truth: Vec<(TruthPixel, bool, u32)>,
}

/// Whether the pixel `(x, y)` lies on one smooth piece of surface (module doc).
fn smooth(mesh: &Mesh, bvh: &Bvh, camera: &PinholeCamera, x: u32, y: u32, centre: &Hit) -> bool {
    let [a, b, c] = mesh.face_positions(centre.face as usize);
    let normal = (b - a).cross(c - a).normalize_or_zero();
    [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)].iter().all(|(dx, dy)| {
        match bvh.intersect(mesh, &camera.ray(f64::from(x) + dx, f64::from(y) + dy)) {
            Some(hit) => {
                let chord = hit.position - centre.position;
                let length = chord.length();
                length == 0.0 || normal.dot(chord).abs() <= 0.5 * length
            }
            None => false,
        }
    })
}

/// The ground truth of a view (module doc).
pub fn view_truth<S: ColorStorage + Sync>(
    colors: &MeshColors<S>,
    bvh: &Bvh,
    camera: PinholeCamera,
    most: usize,
) -> ViewTruth {
    let mesh: &Arc<Mesh> = colors.mesh();
    let [w, h] = camera.size();
    let (w, h) = (w as usize, h as usize);
    // Centre rays of every pixel, by rows.
    let rows: Vec<Vec<usize>> = parallel_map(h, 8, |y| {
        (0..w)
            .filter(|&x| {
                #[expect(clippy::cast_precision_loss, reason = "pixel coordinates")]
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                bvh.intersect(mesh, &camera.ray(px, py)).is_some()
            })
            .map(|x| y * w + x)
            .collect()
    })
    .expect("a ground-truth worker");
    let covered: Vec<usize> = rows.into_iter().flatten().collect();
    let step = covered.len().div_ceil(most.max(1)).max(1);
    let pixels: Vec<usize> = covered.into_iter().step_by(step).collect();
    let truth = GroundTruth::new(colors, bvh, camera, TRUTH_RAYS_PER_SIDE, SurfaceFilter::Linear, [0.0; 3])
        .expect("valid ground-truth parameters");
    let truth = parallel_map(pixels.len(), 64, |k| {
        #[expect(clippy::cast_possible_truncation, reason = "pixel coordinates")]
        let (x, y) = ((pixels[k] % w) as u32, (pixels[k] / w) as u32);
        let t = truth.pixel(x, y);
        let centre = bvh.intersect(mesh, &camera.ray(f64::from(x) + 0.5, f64::from(y) + 0.5));
        let face = centre.map_or(u32::MAX, |c| c.face);
        let scored = t.coverage == 1.0 && centre.is_some_and(|c| smooth(mesh, bvh, &camera, x, y, &c));
        (t, scored, face)
    })
    .expect("a ground-truth worker");
    ViewTruth { pixels, truth }
}

/// Max, mean, RMS and 99th percentile of a set of errors.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// Largest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
    /// Root mean square.
    pub rms: f64,
    /// 99th percentile (the smallest value at least 99 % of the errors do not exceed).
    pub p99: f64,
}

impl ErrorStats {
    /// The statistics of `errors` (all NaN when empty).
    pub fn of(mut errors: Vec<f64>) -> Self {
        if errors.is_empty() {
            return Self { max: f64::NAN, mean: f64::NAN, rms: f64::NAN, p99: f64::NAN };
        }
        errors.sort_by(f64::total_cmp);
        #[expect(clippy::cast_precision_loss, reason = "pixel counts")]
        let n = errors.len() as f64;
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "an index")]
        let p99 = errors[((0.99 * n).ceil() as usize).clamp(1, errors.len()) - 1];
        Self {
            max: errors[errors.len() - 1],
            mean: errors.iter().sum::<f64>() / n,
            rms: (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            p99,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_known_errors() {
        let s = ErrorStats::of((1..=100).map(f64::from).collect());
        assert_eq!((s.max, s.mean, s.p99), (100.0, 50.5, 99.0));
        assert!((s.rms - (338_350.0f64 / 100.0).sqrt()).abs() < 1e-12);
        assert!(ErrorStats::of(Vec::new()).max.is_nan());
    }
}
