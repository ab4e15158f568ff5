//! A perspective camera in render space (the mesh's world space minus its bounding-box centre).

use glam::{Mat4, Vec3};

/// A look-at perspective camera; right-handed, Y up, depth 0..1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Up direction.
    pub up: Vec3,
    /// Vertical field of view in radians.
    pub fov_y: f32,
    /// Near plane distance.
    pub near: f32,
    /// Far plane distance.
    pub far: f32,
}

impl Camera {
    /// A camera that frames a sphere of `radius` around the origin from direction `dir`.
    pub fn framing(radius: f32, dir: Vec3) -> Self {
        let fov_y = 40f32.to_radians();
        let dist = radius / (fov_y * 0.5).sin() * 1.05;
        let mut camera =
            Self { eye: dir.normalize_or(Vec3::Z) * dist, target: Vec3::ZERO, up: Vec3::Y, fov_y, near: 0.0, far: 0.0 };
        camera.fit_planes(radius);
        camera
    }

    /// The camera with its eye `factor` times as far from the target (a zoom that keeps the
    /// view direction), near and far planes refitted to a sphere of `radius` around the origin.
    #[must_use]
    pub fn dolly(mut self, factor: f32, radius: f32) -> Self {
        self.eye = self.target + (self.eye - self.target) * factor;
        self.fit_planes(radius);
        self
    }

    /// Near and far planes that hold a sphere of `radius` around the origin, with margin.
    fn fit_planes(&mut self, radius: f32) {
        let dist = self.eye.length();
        self.near = (dist - radius * 1.5).max(dist * 1e-3);
        self.far = dist + radius * 1.5;
    }

    /// The same camera as an f64 pinhole camera in world space (`center`: the mesh's
    /// bounding-box centre, which render space is relative to), for an image of `size` pixels:
    /// what the CPU casts rays through to check or score this camera's renders.
    pub fn pinhole(
        &self,
        center: glam::DVec3,
        size: [u32; 2],
    ) -> Result<meshcolors::ground_truth::PinholeCamera, meshcolors::ground_truth::GroundTruthError> {
        let d = |v: Vec3| glam::DVec3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z));
        meshcolors::ground_truth::PinholeCamera::new(
            d(self.eye) + center,
            d(self.target) + center,
            d(self.up),
            f64::from(self.fov_y).to_degrees(),
            f64::from(self.near),
            size,
        )
    }

    /// The view-projection matrix for an image of `aspect` (width / height).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect, self.near, self.far)
            * glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up)
    }
}
