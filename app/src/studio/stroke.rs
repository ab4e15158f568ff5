//! Painting input on the studio: the ray under a viewport point, the brush in world units
//! there, press, drag, the Shift line, release, and the brush cursor.

use glam::{Vec2, Vec3};
use meshcolors::DVec3;
use meshcolors::paint::{BlendMode, Brush, FillTarget, Ray, Symmetry};

use super::{Studio, Tool, linear_to_srgb8, srgb8_to_linear};

impl Studio {
    /// The world-space ray through a viewport point.
    pub fn world_ray(&self, ndc: Vec2, aspect: f32) -> Ray {
        let (o, d) = self.camera.ray(ndc, aspect);
        Ray {
            origin: DVec3::new(f64::from(o.x), f64::from(o.y), f64::from(o.z)) + self.center,
            direction: DVec3::new(f64::from(d.x), f64::from(d.y), f64::from(d.z)),
        }
    }

    fn brush_for(&self, hit_distance: f64, height_px: f32) -> Brush {
        #[expect(clippy::cast_possible_truncation, reason = "screen-space sizes")]
        let px = f64::from(self.camera.pixel_size_at(hit_distance as f32, height_px));
        let b = &self.brush;
        let mode = match self.tool {
            Tool::Erase => BlendMode::Erase,
            Tool::Blur => BlendMode::Blur,
            Tool::Smudge => BlendMode::Smudge,
            Tool::Paint => b.blend,
            _ => BlendMode::Normal,
        };
        Brush {
            radius: f64::from(b.radius_px.max(0.5)) * px,
            hardness: f64::from(b.hardness),
            opacity: f64::from(b.opacity),
            flow: f64::from(b.flow),
            color: srgb8_to_linear(b.color),
            mode,
            spacing: f64::from(b.spacing.clamp(0.02, 4.0)),
            normal_cutoff: b.front_only.then_some(0.0),
            pressure_size: b.pressure_size,
            pressure_opacity: b.pressure_opacity,
        }
    }

    /// The left button went down at `ndc` (viewport height `height_px`, pen `pressure`):
    /// the eyedropper and fill act on the point hit; a brush tool arms a stroke that paints
    /// from the first point on the mesh, this one or a later one.
    pub fn press(&mut self, ndc: Vec2, aspect: f32, height_px: f32, pressure: f32) -> anyhow::Result<()> {
        let ray = self.world_ray(ndc, aspect);
        match self.tool {
            Tool::Eyedropper => {
                let Some(hit) = self.canvas.pick(&ray) else { return Ok(()) };
                let c = self.canvas.eyedropper(hit.face, hit.bary)?;
                self.set_color(linear_to_srgb8(c));
            }
            Tool::Fill => {
                let Some(hit) = self.canvas.pick(&ray) else { return Ok(()) };
                let target = FillTarget::Region {
                    face: hit.face,
                    bary: hit.bary,
                    tolerance: f64::from(self.brush.fill_tolerance),
                };
                let edit =
                    self.canvas.fill(target, srgb8_to_linear(self.brush.color), f64::from(self.brush.opacity))?;
                self.remember_color();
                self.push(edit);
            }
            _ => {
                self.stroking = true;
                self.stroke_begun = false;
                self.stroke_height_px = height_px;
                self.last_stroke_end = Some((ndc, self.camera));
                self.stroke_point(&ray, pressure)?;
            }
        }
        Ok(())
    }

    /// The distance of world point `p` from the eye along the view axis (what a pixel's
    /// world size scales with).
    fn view_depth(&self, p: DVec3) -> f64 {
        let c = self.camera.camera();
        let eye = DVec3::new(f64::from(c.eye.x), f64::from(c.eye.y), f64::from(c.eye.z)) + self.center;
        let target = DVec3::new(f64::from(c.target.x), f64::from(c.target.y), f64::from(c.target.z)) + self.center;
        (p - eye).dot((target - eye).normalize_or_zero()).max(0.0)
    }

    /// Continues the armed stroke to where `ray` meets the mesh (nothing where it misses);
    /// the first such point begins the stroke with the brush sized at its depth.
    fn stroke_point(&mut self, ray: &Ray, pressure: f32) -> anyhow::Result<()> {
        let Some(hit) = self.canvas.pick(ray) else { return Ok(()) };
        if !self.stroke_begun {
            let depth = self.view_depth(hit.position);
            let brush = self.brush_for(depth, self.stroke_height_px);
            #[expect(clippy::cast_possible_truncation, reason = "screen-space sizes")]
            let px = f64::from(self.camera.pixel_size_at(depth as f32, self.stroke_height_px));
            self.canvas.settings.symmetry =
                Symmetry { x: self.symmetry[0], y: self.symmetry[1], z: self.symmetry[2], center: self.center };
            let edit = self.canvas.begin_stroke(brush, f64::from(self.brush.stabilizer_px) * px)?;
            self.push(edit);
            self.stroke_begun = true;
            self.remember_color();
        }
        let n = self.canvas.surface_normal(hit.face, hit.bary);
        let pressure = crate::pen::pressure_curve(pressure, self.brush.pressure_gamma);
        let edit = self.canvas.stroke_to(hit.position, n, f64::from(pressure))?;
        self.push(edit);
        Ok(())
    }

    /// The pointer moved with the left button down.
    pub fn drag(&mut self, ndc: Vec2, aspect: f32, pressure: f32) -> anyhow::Result<()> {
        if !self.stroking {
            return Ok(());
        }
        let ray = self.world_ray(ndc, aspect);
        self.last_stroke_end = Some((ndc, self.camera));
        self.stroke_point(&ray, pressure)
    }

    /// True when Shift + click can draw a straight line: a brush tool, and a stroke ended
    /// before in the same view.
    pub fn can_draw_line(&self) -> bool {
        matches!(self.tool, Tool::Paint | Tool::Erase | Tool::Blur | Tool::Smudge)
            && self.last_stroke_end.is_some_and(|(_, camera)| camera == self.camera)
    }

    /// A stroke straight on screen from where the last one ended to `ndc` (Shift + click),
    /// through points a pixel apart; one undo step.
    pub fn line_to(&mut self, ndc: Vec2, aspect: f32, height_px: f32, pressure: f32) -> anyhow::Result<()> {
        let Some((from, _)) = self.last_stroke_end.filter(|_| self.can_draw_line()) else {
            self.press(ndc, aspect, height_px, pressure)?;
            return self.release();
        };
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "1..=4096 steps")]
        let steps = ((ndc - from).length() * height_px / 2.0).ceil().clamp(1.0, 4096.0) as u32;
        self.press(from, aspect, height_px, pressure)?;
        for i in 1..=steps {
            #[expect(clippy::cast_precision_loss, reason = "at most 4096")]
            let t = i as f32 / steps as f32;
            self.drag(from.lerp(ndc, t), aspect, pressure)?;
        }
        self.release()
    }

    /// The left button went up.
    pub fn release(&mut self) -> anyhow::Result<()> {
        if self.stroking {
            self.stroking = false;
            if std::mem::take(&mut self.stroke_begun) {
                let edit = self.canvas.end_stroke()?;
                self.push(edit);
            }
        }
        Ok(())
    }

    /// True while a stroke is in progress.
    pub fn is_stroking(&self) -> bool {
        self.stroking
    }

    /// A point of the surface under `ndc`, in render space, with the brush radius there in
    /// world units (for the brush cursor).
    pub fn cursor(&self, ndc: Vec2, aspect: f32, height_px: f32) -> Option<(Vec3, Vec3, f32)> {
        let ray = self.world_ray(ndc, aspect);
        let hit = self.canvas.pick(&ray)?;
        let distance = (hit.position - ray.origin).length() / ray.direction.length();
        let p = hit.position - self.center;
        let n = self.canvas.surface_normal(hit.face, hit.bary);
        #[expect(clippy::cast_possible_truncation, reason = "render space")]
        let radius = self.brush.radius_px * self.camera.pixel_size_at(distance as f32, height_px);
        #[expect(clippy::cast_possible_truncation, reason = "render space")]
        Some((Vec3::new(p.x as f32, p.y as f32, p.z as f32), Vec3::new(n.x as f32, n.y as f32, n.z as f32), radius))
    }
}
