//! Brushes: size, falloff, opacity, flow, color and blend mode.

use crate::color::LinearRgba;
use crate::error::PaintError;

/// How a brush combines with what is painted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum BlendMode {
    /// Paint the brush color over the surface.
    #[default]
    Normal,
    /// Multiply the surface by the brush color.
    Multiply,
    /// Paint back towards the canvas's base color.
    Erase,
    /// Average each sample with its neighbours within a quarter of the radius.
    Blur,
    /// Drag color along the stroke: the brush carries the color it picks up.
    Smudge,
}

impl BlendMode {
    /// Every mode.
    pub const ALL: [Self; 5] = [Self::Normal, Self::Multiply, Self::Erase, Self::Blur, Self::Smudge];

    /// A sample's new value when a stamp of `color` covers it by `k` (opacity times the
    /// stroke's coverage, 0 to 1), from its value `orig` before the stroke: Normal mixes
    /// towards `color`, Multiply multiplies by the color mixed from white, Erase mixes towards
    /// the canvas's `base` color. Blur and Smudge get their color from the neighbourhood
    /// instead (the canvas's stamp computes it); here they mix like Erase.
    pub fn apply(self, orig: LinearRgba, color: LinearRgba, base: LinearRgba, k: f64) -> LinearRgba {
        match self {
            Self::Normal => orig.lerp(color, k),
            Self::Multiply => {
                let m = LinearRgba::new(1.0, 1.0, 1.0, 1.0).lerp(color, k);
                LinearRgba([orig.0[0] * m.0[0], orig.0[1] * m.0[1], orig.0[2] * m.0[2], orig.0[3] * m.0[3]])
            }
            Self::Erase | Self::Blur | Self::Smudge => orig.lerp(base, k),
        }
    }
}

/// A brush, in world units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Brush {
    /// Radius in world units (the caller converts screen pixels).
    pub radius: f64,
    /// Fraction of the radius painted at full strength, 0 (soft) to 1 (hard).
    pub hardness: f64,
    /// The most a stroke changes a sample, 0 to 1: overlapping stamps of one stroke never
    /// go beyond it.
    pub opacity: f64,
    /// How much of the remaining way to `opacity` one stamp covers, 0 to 1.
    pub flow: f64,
    /// The color (linear; alpha is painted like the other channels).
    pub color: LinearRgba,
    /// The blend mode.
    pub mode: BlendMode,
    /// Distance between stamps along a stroke, as a fraction of the radius.
    pub spacing: f64,
    /// Only samples whose normal is within this cosine of the stroke's surface normal are
    /// painted (stops a brush from painting through a thin wall); `None` paints all.
    pub normal_cutoff: Option<f64>,
    /// Pen pressure scales the radius.
    pub pressure_size: bool,
    /// Pen pressure scales the opacity.
    pub pressure_opacity: bool,
}

impl Default for Brush {
    fn default() -> Self {
        Self {
            radius: 0.05,
            hardness: 0.5,
            opacity: 1.0,
            flow: 0.5,
            color: LinearRgba::new(0.8, 0.1, 0.1, 1.0),
            mode: BlendMode::Normal,
            spacing: 0.25,
            normal_cutoff: Some(0.0),
            pressure_size: false,
            pressure_opacity: true,
        }
    }
}

impl Brush {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), PaintError> {
        let unit = |x: f64| x.is_finite() && (0.0..=1.0).contains(&x);
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(PaintError::InvalidBrush("the radius must be a positive finite number"));
        }
        if !unit(self.hardness) || !unit(self.opacity) || !unit(self.flow) {
            return Err(PaintError::InvalidBrush("hardness, opacity and flow must be between 0 and 1"));
        }
        if !(self.spacing.is_finite() && (0.01..=4.0).contains(&self.spacing)) {
            return Err(PaintError::InvalidBrush("spacing must be between 0.01 and 4 radii"));
        }
        if !self.color.is_finite() {
            return Err(PaintError::InvalidBrush("the color has a non-finite channel"));
        }
        if self.normal_cutoff.is_some_and(|c| !(c.is_finite() && (-1.0..=1.0).contains(&c))) {
            return Err(PaintError::InvalidBrush("the normal cutoff must be a cosine between -1 and 1"));
        }
        Ok(())
    }

    /// Strength at distance `d` from the centre of a stamp of radius `radius`: 1 inside
    /// `hardness * radius`, then a smoothstep down to 0 at `radius`, 0 beyond.
    pub fn falloff(&self, d: f64, radius: f64) -> f64 {
        if d.is_nan() || d > radius {
            return 0.0;
        }
        let x = d / radius;
        if x <= self.hardness {
            return 1.0;
        }
        let t = ((x - self.hardness) / (1.0 - self.hardness)).clamp(0.0, 1.0);
        1.0 - t * t * (3.0 - 2.0 * t)
    }

    /// The sample spacing (world units) the brush needs to show its falloff: half the width
    /// of its soft edge, at most a sixteenth of its diameter for hard brushes.
    pub fn needed_spacing(&self, radius: f64) -> f64 {
        radius * ((1.0 - self.hardness) / 2.0).max(1.0 / 8.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falloff_is_one_inside_hardness_and_zero_outside() {
        let b = Brush { hardness: 0.5, ..Brush::default() };
        assert_eq!(b.falloff(0.0, 1.0), 1.0);
        assert_eq!(b.falloff(0.5, 1.0), 1.0);
        assert!((b.falloff(0.75, 1.0) - 0.5).abs() < 1e-12);
        assert_eq!(b.falloff(1.0, 1.0), 0.0);
        assert_eq!(b.falloff(1.5, 1.0), 0.0);
        assert_eq!(b.falloff(f64::NAN, 1.0), 0.0);
        let hard = Brush { hardness: 1.0, ..Brush::default() };
        assert_eq!(hard.falloff(0.999, 1.0), 1.0);
        assert!(Brush { radius: 0.0, ..Brush::default() }.validate().is_err());
        assert!(Brush { flow: 1.5, ..Brush::default() }.validate().is_err());
        assert!(Brush::default().validate().is_ok());
    }
}
