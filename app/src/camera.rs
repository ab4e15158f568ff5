//! The orbit camera of the viewport and the navigation conventions (Blender's).

use glam::{Vec2, Vec3};
use meshcolors_render::Camera;

/// An orbit camera around a target point, in render space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// The point orbited.
    pub target: Vec3,
    /// Rotation around Y, radians.
    pub yaw: f32,
    /// Elevation, radians, within ±89°.
    pub pitch: f32,
    /// Distance from the target.
    pub distance: f32,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Radius of the scene (for near/far planes and framing).
    pub scene_radius: f32,
}

impl OrbitCamera {
    /// A camera framing a scene of `radius` around the origin, slightly from above.
    pub fn framing(radius: f32) -> Self {
        let mut c = Self {
            target: Vec3::ZERO,
            yaw: 0.5,
            pitch: 0.25,
            distance: 1.0,
            fov_y: 40f32.to_radians(),
            scene_radius: radius.max(1e-6),
        };
        c.frame();
        c
    }

    /// Frames the whole scene (the F key).
    pub fn frame(&mut self) {
        self.target = Vec3::ZERO;
        self.distance = self.scene_radius / (self.fov_y * 0.5).sin() * 1.1;
    }

    fn direction(&self) -> Vec3 {
        Vec3::new(self.pitch.cos() * self.yaw.sin(), self.pitch.sin(), self.pitch.cos() * self.yaw.cos())
    }

    /// The camera for rendering.
    pub fn camera(&self) -> Camera {
        let eye = self.target + self.direction() * self.distance;
        let near = (self.distance - 2.0 * self.scene_radius).max(self.distance * 1e-3).max(1e-6);
        Camera {
            eye,
            target: self.target,
            up: Vec3::Y,
            fov_y: self.fov_y,
            near,
            far: self.distance + 2.0 * self.scene_radius,
        }
    }

    /// Rotates by a pointer motion of `delta` pixels.
    pub fn orbit(&mut self, delta: Vec2) {
        self.yaw -= delta.x * 0.008;
        self.pitch = (self.pitch + delta.y * 0.008).clamp(-1.55, 1.55);
    }

    /// Moves the target by a pointer motion of `delta` pixels in a viewport `height` pixels tall.
    pub fn pan(&mut self, delta: Vec2, height: f32) {
        let per_pixel = 2.0 * self.distance * (self.fov_y * 0.5).tan() / height.max(1.0);
        let forward = -self.direction();
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let up = right.cross(forward);
        self.target += (-right * delta.x + up * delta.y) * per_pixel;
    }

    /// Zooms by `factor` (> 1 moves away).
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance * factor).clamp(self.scene_radius * 1e-3, self.scene_radius * 100.0);
        }
    }

    /// The ray through a viewport point (`ndc` in [-1, 1], y up) for an image of `aspect`.
    pub fn ray(&self, ndc: Vec2, aspect: f32) -> (Vec3, Vec3) {
        let inv = self.camera().view_proj(aspect).inverse();
        let near = inv.project_point3(Vec3::new(ndc.x, ndc.y, 0.0));
        let far = inv.project_point3(Vec3::new(ndc.x, ndc.y, 1.0));
        (near, (far - near).normalize_or(Vec3::NEG_Z))
    }

    /// World-space size of one pixel at distance `depth` from the eye, for an image `height` pixels tall.
    pub fn pixel_size_at(&self, depth: f32, height: f32) -> f32 {
        2.0 * depth * (self.fov_y * 0.5).tan() / height.max(1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_ray_looks_at_the_target() {
        let c = OrbitCamera::framing(1.0);
        let (origin, dir) = c.ray(Vec2::ZERO, 1.5);
        let to_target = (c.target - origin).normalize();
        assert!(dir.dot(to_target) > 0.9999, "{dir} vs {to_target}");
    }

    #[test]
    fn navigation_moves_the_camera_as_expected() {
        let mut c = OrbitCamera::framing(1.0);
        let d0 = c.distance;
        c.zoom(2.0);
        assert!((c.distance - 2.0 * d0).abs() < 1e-5);
        c.pan(Vec2::new(100.0, 0.0), 500.0);
        assert!(c.target.length() > 0.0);
        c.frame();
        assert_eq!(c.target, Vec3::ZERO);
        c.orbit(Vec2::new(0.0, 1e6));
        assert!(c.pitch <= 1.55);
    }
}
