//! The ground-truth image of a view, in f64: what a pixel of an ideal renderer shows.
//!
//! Each pixel is the mean, in linear light, of `n × n` rays through its footprint (one per
//! stratum of an `n × n` grid over the pixel, jittered inside it), each cast from the eye
//! through the camera's image plane against the mesh ([`Bvh`], watertight ray test) and
//! evaluated at the finest level with a [`SurfaceFilter`]: the mesh colors **linear filter**
//! ([`MeshColors::eval_linear`], the surface itself), or the **atlas-bilinear** field in given
//! atlas frames (what a hardware-filtered atlas displays when magnified; it differs from the
//! linear filter by up to `|D|/4` per lattice cell, see [`crate::Filter`]); rays that miss take
//! the background. This is the pixel's box average of the surface, the reference that
//! renders with any filter (nearest, bilinear, trilinear, a viewer's mips) are measured
//! against. Nothing in it comes from an atlas's texels or a GPU.
//!
//! The camera is a pinhole with a vertical field of view, as glTF's and three.js's perspective
//! camera: pixel `(x, y)` (from the top-left corner, `y` down, continuous) maps to
//! `ndc = (2x/W - 1, 1 - 2y/H)` and to the direction
//! `forward + ndc.x · tan(fov/2) · W/H · right + ndc.y · tan(fov/2) · up`.
//! Geometry in front of the near plane is clipped as a rasteriser clips it: rays start on
//! the near plane.
//!
//! The jitter is deterministic (the R2 low-discrepancy sequence over the pixel's strata), so
//! an image depends only on its inputs.

use glam::DVec3;
use thiserror::Error;

use crate::color::ColorStorage;
use crate::eval::AtlasFrame;
use crate::mesh_colors::MeshColors;
use crate::paint::{Bvh, Ray};
pub use crate::parallel::parallel_map;

/// The most rays per pixel side (`n`), 64² rays per pixel.
pub const MAX_RAYS_PER_SIDE: u32 = 64;

/// Bad camera or sampling parameters.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum GroundTruthError {
    /// A parameter is not finite or out of its range.
    #[error("invalid camera: {0}")]
    InvalidCamera(String),
    /// The ray count per pixel side is 0 or above [`MAX_RAYS_PER_SIDE`].
    #[error("rays per pixel side must be 1..={MAX_RAYS_PER_SIDE}, got {0}")]
    InvalidRays(u32),
    /// The atlas frames do not fit the mesh colors.
    #[error("invalid atlas frames: {0}")]
    InvalidFrames(String),
}

/// How a ray's hit point is evaluated (at the finest level).
#[derive(Debug, Clone, Copy)]
pub enum SurfaceFilter<'a> {
    /// The mesh colors linear filter: the surface's own field.
    Linear,
    /// Bilinear on each face's atlas cell in its frame (`frames[f]` for face `f`, e.g. from
    /// [`crate::atlas::AtlasLayout::face`]): what the atlas shows at level 0.
    AtlasBilinear(&'a [AtlasFrame]),
}

/// A pinhole perspective camera with a vertical field of view (world units, Y up as the
/// mesh). See the module doc for the pixel convention.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    eye: DVec3,
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    tan_half_y: f64,
    near: f64,
    width: u32,
    height: u32,
}

impl PinholeCamera {
    /// A camera at `eye` looking at `target`, `up` giving the image's up direction (need not be
    /// orthogonal to the view), vertical field of view `fov_y_degrees` in (0, 180), near plane
    /// distance `near > 0` along the view axis, image `width × height` pixels (1..=16384 each).
    pub fn new(
        eye: DVec3,
        target: DVec3,
        up: DVec3,
        fov_y_degrees: f64,
        near: f64,
        [width, height]: [u32; 2],
    ) -> Result<Self, GroundTruthError> {
        let bad = |what: &str| Err(GroundTruthError::InvalidCamera(what.to_owned()));
        if !(eye.is_finite() && target.is_finite() && up.is_finite()) {
            return bad("eye, target and up must be finite");
        }
        if !(fov_y_degrees.is_finite() && fov_y_degrees > 0.0 && fov_y_degrees < 180.0) {
            return bad("the field of view must be in (0, 180) degrees");
        }
        if !(near.is_finite() && near > 0.0) {
            return bad("the near distance must be positive");
        }
        if !(1..=16384).contains(&width) || !(1..=16384).contains(&height) {
            return bad("width and height must be 1..=16384 pixels");
        }
        let forward = (target - eye).normalize_or_zero();
        let right = forward.cross(up).normalize_or_zero();
        if forward == DVec3::ZERO || right == DVec3::ZERO {
            return bad("eye and target must differ and up must not be parallel to the view");
        }
        let up = right.cross(forward);
        let tan_half_y = (fov_y_degrees.to_radians() / 2.0).tan();
        Ok(Self { eye, forward, right, up, tan_half_y, near, width, height })
    }

    /// The eye position.
    pub fn eye(&self) -> DVec3 {
        self.eye
    }

    /// The image size in pixels.
    pub fn size(&self) -> [u32; 2] {
        [self.width, self.height]
    }

    /// The ray through image point `(x, y)` (pixels from the top-left corner, continuous),
    /// starting on the near plane; its direction has unit length along the view axis.
    pub fn ray(&self, x: f64, y: f64) -> Ray {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        let ndc_x = 2.0 * x / w - 1.0;
        let ndc_y = 1.0 - 2.0 * y / h;
        let direction =
            self.forward + self.right * (ndc_x * self.tan_half_y * w / h) + self.up * (ndc_y * self.tan_half_y);
        Ray { origin: self.eye + direction * self.near, direction }
    }
}

/// One pixel of a ground-truth image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthPixel {
    /// Linear RGB, the mean over the pixel's rays (background for the rays that missed).
    pub rgb: [f64; 3],
    /// The fraction of the pixel's rays that hit the mesh, in [0, 1].
    pub coverage: f64,
}

/// The ground truth of one view: a mesh's colors, its ray hierarchy and a camera.
#[derive(Debug)]
pub struct GroundTruth<'a, S: ColorStorage> {
    colors: &'a MeshColors<S>,
    bvh: &'a Bvh,
    camera: PinholeCamera,
    rays_per_side: u32,
    background: [f64; 3],
    filter: SurfaceFilter<'a>,
}

impl<'a, S: ColorStorage> GroundTruth<'a, S> {
    /// The view of `colors` (whose mesh `bvh` was built for) through `camera`, with
    /// `rays_per_side²` rays per pixel, evaluated with `filter`, and a linear-light RGB
    /// `background` for missed rays.
    pub fn new(
        colors: &'a MeshColors<S>,
        bvh: &'a Bvh,
        camera: PinholeCamera,
        rays_per_side: u32,
        filter: SurfaceFilter<'a>,
        background: [f64; 3],
    ) -> Result<Self, GroundTruthError> {
        if !(1..=MAX_RAYS_PER_SIDE).contains(&rays_per_side) {
            return Err(GroundTruthError::InvalidRays(rays_per_side));
        }
        if !background.iter().all(|c| c.is_finite()) {
            return Err(GroundTruthError::InvalidCamera("the background must be finite".into()));
        }
        if let SurfaceFilter::AtlasBilinear(frames) = filter {
            let faces = colors.mesh().face_count();
            if frames.len() != faces {
                return Err(GroundTruthError::InvalidFrames(format!("{} frames for {faces} faces", frames.len())));
            }
            for (f, frame) in frames.iter().enumerate() {
                colors.check_frame(f, *frame).map_err(|e| GroundTruthError::InvalidFrames(format!("face {f}: {e}")))?;
            }
        }
        Ok(Self { colors, bvh, camera, rays_per_side, background, filter })
    }

    /// The camera.
    pub fn camera(&self) -> &PinholeCamera {
        &self.camera
    }

    /// Pixel `(x, y)` (`x < width`, `y < height`).
    pub fn pixel(&self, x: u32, y: u32) -> TruthPixel {
        let n = self.rays_per_side;
        let mesh = self.colors.mesh();
        let first = (u64::from(y) * u64::from(self.camera.width) + u64::from(x)) * u64::from(n * n);
        let mut sum = [0.0f64; 3];
        let mut hits = 0u32;
        for j in 0..n {
            for i in 0..n {
                let (u, v) = r2_jitter(first + u64::from(j * n + i));
                let px = f64::from(x) + (f64::from(i) + u) / f64::from(n);
                let py = f64::from(y) + (f64::from(j) + v) / f64::from(n);
                let c = match self.bvh.intersect(mesh, &self.camera.ray(px, py)) {
                    Some(hit) => {
                        hits += 1;
                        let face = hit.face as usize;
                        let c = match self.filter {
                            SurfaceFilter::Linear => self.colors.eval_linear(face, hit.bary),
                            SurfaceFilter::AtlasBilinear(frames) => {
                                self.colors.eval_atlas_bilinear(face, hit.bary, frames[face])
                            }
                        }
                        .0;
                        [c[0], c[1], c[2]]
                    }
                    None => self.background,
                };
                for k in 0..3 {
                    sum[k] += c[k];
                }
            }
        }
        let count = f64::from(n * n);
        TruthPixel { rgb: sum.map(|s| s / count), coverage: f64::from(hits) / count }
    }

    /// Rows `rows` of the image, row by row, left to right.
    pub fn rows(&self, rows: std::ops::Range<u32>) -> Vec<TruthPixel> {
        let rows = rows.start.min(self.camera.height)..rows.end.min(self.camera.height);
        rows.flat_map(|y| (0..self.camera.width).map(move |x| (x, y))).map(|(x, y)| self.pixel(x, y)).collect()
    }
}

/// The `index`-th point of the R2 sequence (Roberts 2018) in `[0, 1)²`.
fn r2_jitter(index: u64) -> (f64, f64) {
    const A1: f64 = 0.754_877_666_246_692_7; // 1/g, g the plastic number
    const A2: f64 = 0.569_840_290_998_053_3; // 1/g²
    #[expect(clippy::cast_precision_loss, reason = "exact below 2^53 samples")]
    let k = index as f64;
    ((0.5 + A1 * k).fract(), (0.5 + A2 * k).fract())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(eye: DVec3, fov: f64, size: [u32; 2]) -> PinholeCamera {
        PinholeCamera::new(eye, DVec3::ZERO, DVec3::Y, fov, 0.01, size).expect("camera")
    }

    #[test]
    fn the_image_centre_looks_at_the_target_and_corners_at_the_field_of_view() {
        let c = camera(DVec3::new(0.0, 0.0, 5.0), 90.0, [200, 100]);
        let r = c.ray(100.0, 50.0);
        assert!((r.direction.normalize() - DVec3::NEG_Z).length() < 1e-15);
        // Top edge: 45 degrees up (tan = 1); right edge: tan = aspect 2.
        let top = c.ray(100.0, 0.0).direction;
        assert!((top.y / -top.z - 1.0).abs() < 1e-12, "{top}");
        let right = c.ray(200.0, 50.0).direction;
        assert!((right.x / -right.z - 2.0).abs() < 1e-12, "{right}");
        // Rays start on the near plane.
        assert!((r.origin.z - (5.0 - 0.01)).abs() < 1e-15);
    }

    #[test]
    fn bad_cameras_are_errors() {
        let e = DVec3::new(0.0, 0.0, 1.0);
        assert!(PinholeCamera::new(e, e, DVec3::Y, 60.0, 0.1, [4, 4]).is_err());
        assert!(PinholeCamera::new(e, DVec3::ZERO, DVec3::Z, 60.0, 0.1, [4, 4]).is_err());
        assert!(PinholeCamera::new(e, DVec3::ZERO, DVec3::Y, 180.0, 0.1, [4, 4]).is_err());
        assert!(PinholeCamera::new(e, DVec3::ZERO, DVec3::Y, 60.0, 0.0, [4, 4]).is_err());
        assert!(PinholeCamera::new(e, DVec3::ZERO, DVec3::Y, 60.0, 0.1, [0, 4]).is_err());
        assert!(PinholeCamera::new(DVec3::NAN, DVec3::ZERO, DVec3::Y, 60.0, 0.1, [4, 4]).is_err());
    }

    #[test]
    fn the_jitter_fills_the_unit_square_evenly() {
        // 4096 points: every cell of a 16 x 16 grid gets 16 +- 4 of them.
        let mut cells = [0u32; 256];
        for k in 0..4096 {
            let (u, v) = r2_jitter(k);
            assert!((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v));
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0..16")]
            let cell = (v * 16.0) as usize * 16 + (u * 16.0) as usize;
            cells[cell] += 1;
        }
        assert!(cells.iter().all(|&c| (12..=20).contains(&c)), "{cells:?}");
    }
}
