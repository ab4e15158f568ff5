//! What the user chose: the tool, the brush settings and the view settings (all plain data,
//! shown and edited by the panels).

use meshcolors::paint::BlendMode;
use meshcolors_render::{FilterMode, RenderSettings, Shading, ViewMode};

/// What the left mouse button does in the viewport.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tool {
    /// Paint the brush color.
    #[default]
    Paint,
    /// Paint back to the base color.
    Erase,
    /// Blur.
    Blur,
    /// Smudge.
    Smudge,
    /// Fill the connected region of similar color.
    Fill,
    /// Pick the color under the pointer.
    Eyedropper,
}

impl Tool {
    /// Every tool, in toolbar order.
    pub const ALL: [Self; 6] = [Self::Paint, Self::Erase, Self::Blur, Self::Smudge, Self::Fill, Self::Eyedropper];

    /// The tool's name.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Paint => "Paint",
            Self::Erase => "Erase",
            Self::Blur => "Blur",
            Self::Smudge => "Smudge",
            Self::Fill => "Fill",
            Self::Eyedropper => "Eyedropper",
        }
    }

    /// Its keyboard shortcut.
    pub const fn key(self) -> &'static str {
        match self {
            Self::Paint => "B",
            Self::Erase => "E",
            Self::Blur => "R",
            Self::Smudge => "S",
            Self::Fill => "G",
            Self::Eyedropper => "I",
        }
    }
}

/// Brush settings as the user sets them (radius in screen pixels, color in sRGB).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrushSettings {
    /// Radius in screen pixels.
    pub radius_px: f32,
    /// 0 soft, 1 hard.
    pub hardness: f32,
    /// Most a stroke changes a sample.
    pub opacity: f32,
    /// Per-stamp amount.
    pub flow: f32,
    /// Stamp spacing as a fraction of the radius.
    pub spacing: f32,
    /// Pressure scales size.
    pub pressure_size: bool,
    /// Pressure scales opacity.
    pub pressure_opacity: bool,
    /// The pressure curve's exponent ([`crate::pen::pressure_curve`]; 1: linear).
    pub pressure_gamma: f32,
    /// Lazy-mouse string length in screen pixels (0: off).
    pub stabilizer_px: f32,
    /// Brush color, sRGB.
    pub color: [u8; 3],
    /// Region fill tolerance (largest channel difference, linear).
    pub fill_tolerance: f32,
    /// Paint only surfaces facing the stroke.
    pub front_only: bool,
    /// How the paint tool's color combines with the surface (Normal or Multiply; erase, blur
    /// and smudge are tools of their own).
    pub blend: BlendMode,
}

impl Default for BrushSettings {
    fn default() -> Self {
        Self {
            radius_px: 24.0,
            hardness: 0.6,
            opacity: 1.0,
            flow: 0.6,
            spacing: 0.2,
            pressure_size: false,
            pressure_opacity: true,
            pressure_gamma: 1.0,
            stabilizer_px: 0.0,
            color: [210, 40, 40],
            fill_tolerance: 0.05,
            front_only: true,
            blend: BlendMode::Normal,
        }
    }
}

/// What the viewport shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewSettings {
    /// Filter mode.
    pub filter: FilterMode,
    /// Color, resolution heat map or mip level.
    pub view: ViewMode,
    /// Lit (off: the raw colors).
    pub lighting: bool,
    /// How a lit view shades: the colors under a headlight, or the material (PBR).
    pub shading: Shading,
    /// Triangle edges.
    pub wireframe: bool,
}

impl ViewSettings {
    /// Whether the view shows the material channels (lit with the material, or one channel):
    /// then the canvas keeps its material planes.
    pub fn shows_material(&self) -> bool {
        RenderSettings { lighting: self.lighting, shading: self.shading, view: self.view, ..RenderSettings::default() }
            .shows_material()
    }
}

impl Default for ViewSettings {
    fn default() -> Self {
        Self {
            filter: FilterMode::Trilinear,
            view: ViewMode::Color,
            lighting: true,
            shading: Shading::Headlight,
            wireframe: false,
        }
    }
}
