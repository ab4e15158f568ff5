//! Layer blend modes: how a layer's color combines with the stack below it, in linear light.
//!
//! The modes are those of W3C Compositing and Blending Level 1 (normal, multiply, screen,
//! overlay, darken, lighten, color-dodge, color-burn, hard-light, soft-light, difference,
//! exclusion, hue, saturation, color, luminosity) and four that painters add (add, subtract,
//! divide, linear light; see `core/docs/layers.md`). Every formula is written once, here:
//!
//! * [`LayerBlend::blend_channel`] is the separable function `B(cb, cs)` of one channel in
//!   [0, 1] (backdrop `cb`, source `cs`), which scalar channels (roughness, metallic, height)
//!   use too;
//! * [`LayerBlend::blend_rgb`] is `B(Cb, Cs)` for a color, separable or not;
//! * [`LayerBlend::composite`] places a source with straight alpha over a backdrop: the W3C
//!   "blending then source-over compositing", `Cs' = (1 - αb) Cs + αb B(Cb, Cs)` followed by
//!   `co = αs Cs' + (1 - αs) αb Cb`, `αo = αs + (1 - αs) αb`, with the layer's opacity
//!   multiplying `αs`.
//!
//! The non-separable modes weigh luminance with the Rec. 709 coefficients (0.2126, 0.7152,
//! 0.0722), the luminance of linear light, where the W3C text, written for gamma-encoded
//! values, uses (0.3, 0.59, 0.11); their structure (`Lum`, `ClipColor`, `SetLum`, `Sat`,
//! `SetSat`) is the spec's.

use crate::color::LinearRgba;

/// How a layer blends with what is below it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LayerBlend {
    /// The layer's color (W3C normal; Substance's Normal, Mix in `ArmorPaint`).
    #[default]
    Normal,
    /// The darker of the two, per channel.
    Darken,
    /// The product.
    Multiply,
    /// Darkens the backdrop to reflect the source (W3C color-burn).
    ColorBurn,
    /// The lighter of the two, per channel.
    Lighten,
    /// The complement of the product of the complements.
    Screen,
    /// Brightens the backdrop to reflect the source (W3C color-dodge).
    ColorDodge,
    /// The sum, clamped to 1 (linear dodge).
    Add,
    /// Multiply or screen, by the backdrop (hard light with the two swapped).
    Overlay,
    /// A soft spotlight: darkens or lightens by the source (W3C soft-light).
    SoftLight,
    /// A harsh spotlight: multiply or screen, by the source.
    HardLight,
    /// The backdrop plus twice the source minus 1, clamped (linear burn or dodge by the
    /// source).
    LinearLight,
    /// The absolute difference.
    Difference,
    /// Like difference, lower in contrast.
    Exclusion,
    /// The backdrop minus the source, clamped to 0.
    Subtract,
    /// The backdrop divided by the source, clamped to 1 (1 where the source is 0).
    Divide,
    /// The source's hue with the backdrop's saturation and luminosity.
    Hue,
    /// The source's saturation with the backdrop's hue and luminosity.
    Saturation,
    /// The source's hue and saturation with the backdrop's luminosity.
    Color,
    /// The source's luminosity with the backdrop's hue and saturation (Value in `ArmorPaint`).
    Luminosity,
}

/// Rec. 709 luminance weights of linear RGB.
pub const LUMINANCE: [f64; 3] = [0.2126, 0.7152, 0.0722];

impl LayerBlend {
    /// Every mode, in the order a blend-mode menu lists them.
    pub const ALL: [Self; 20] = [
        Self::Normal,
        Self::Darken,
        Self::Multiply,
        Self::ColorBurn,
        Self::Lighten,
        Self::Screen,
        Self::ColorDodge,
        Self::Add,
        Self::Overlay,
        Self::SoftLight,
        Self::HardLight,
        Self::LinearLight,
        Self::Difference,
        Self::Exclusion,
        Self::Subtract,
        Self::Divide,
        Self::Hue,
        Self::Saturation,
        Self::Color,
        Self::Luminosity,
    ];

    /// The mode's name, as the layer panel shows it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Normal => "Normal",
            Self::Darken => "Darken",
            Self::Multiply => "Multiply",
            Self::ColorBurn => "Color Burn",
            Self::Lighten => "Lighten",
            Self::Screen => "Screen",
            Self::ColorDodge => "Color Dodge",
            Self::Add => "Add",
            Self::Overlay => "Overlay",
            Self::SoftLight => "Soft Light",
            Self::HardLight => "Hard Light",
            Self::LinearLight => "Linear Light",
            Self::Difference => "Difference",
            Self::Exclusion => "Exclusion",
            Self::Subtract => "Subtract",
            Self::Divide => "Divide",
            Self::Hue => "Hue",
            Self::Saturation => "Saturation",
            Self::Color => "Color",
            Self::Luminosity => "Luminosity",
        }
    }

    /// Whether the mode acts on each channel alone, so that it also blends a scalar channel
    /// (roughness, metallic, height). Hue, saturation, color and luminosity need three.
    pub fn is_separable(self) -> bool {
        !matches!(self, Self::Hue | Self::Saturation | Self::Color | Self::Luminosity)
    }

    /// The mode called `name` ([`LayerBlend::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }

    /// The separable blend `B(cb, cs)` of one channel, backdrop `cb` and source `cs` in
    /// [0, 1]. A non-separable mode on one channel is [`LayerBlend::Normal`] (`cs`): a
    /// scalar has no hue or saturation.
    pub fn blend_channel(self, cb: f64, cs: f64) -> f64 {
        match self {
            Self::Normal | Self::Hue | Self::Saturation | Self::Color | Self::Luminosity => cs,
            Self::Darken => cb.min(cs),
            Self::Multiply => cb * cs,
            Self::ColorBurn => {
                if cb >= 1.0 {
                    1.0
                } else if cs <= 0.0 {
                    0.0
                } else {
                    1.0 - ((1.0 - cb) / cs).min(1.0)
                }
            }
            Self::Lighten => cb.max(cs),
            Self::Screen => screen(cb, cs),
            Self::ColorDodge => {
                if cb <= 0.0 {
                    0.0
                } else if cs >= 1.0 {
                    1.0
                } else {
                    (cb / (1.0 - cs)).min(1.0)
                }
            }
            Self::Add => (cb + cs).min(1.0),
            Self::Overlay => hard_light(cs, cb),
            Self::SoftLight => {
                if cs <= 0.5 {
                    cb - (1.0 - 2.0 * cs) * cb * (1.0 - cb)
                } else {
                    let d = if cb <= 0.25 { ((16.0 * cb - 12.0) * cb + 4.0) * cb } else { cb.sqrt() };
                    cb + (2.0 * cs - 1.0) * (d - cb)
                }
            }
            Self::HardLight => hard_light(cb, cs),
            Self::LinearLight => (cb + 2.0 * cs - 1.0).clamp(0.0, 1.0),
            Self::Difference => (cb - cs).abs(),
            Self::Exclusion => cb + cs - 2.0 * cb * cs,
            Self::Subtract => (cb - cs).max(0.0),
            Self::Divide => {
                if cs <= 0.0 {
                    1.0
                } else {
                    (cb / cs).min(1.0)
                }
            }
        }
    }

    /// `B(Cb, Cs)` of linear RGB colors with channels in [0, 1].
    pub fn blend_rgb(self, cb: [f64; 3], cs: [f64; 3]) -> [f64; 3] {
        match self {
            Self::Hue => set_lum(set_sat(cs, sat(cb)), lum(cb)),
            Self::Saturation => set_lum(set_sat(cb, sat(cs)), lum(cb)),
            Self::Color => set_lum(cs, lum(cb)),
            Self::Luminosity => set_lum(cb, lum(cs)),
            _ => std::array::from_fn(|i| self.blend_channel(cb[i], cs[i])),
        }
    }

    /// `source` (straight alpha) blended and composited over `backdrop` (straight alpha)
    /// with the layer's `opacity` in [0, 1]; the result has straight alpha (transparent
    /// black where nothing is left).
    pub fn composite(self, backdrop: LinearRgba, source: LinearRgba, opacity: f64) -> LinearRgba {
        let [rb, gb, bb, ab] = backdrop.0;
        let [rs, gs, bs, a] = source.0;
        let a_s = a * opacity;
        let (cb, cs) = ([rb, gb, bb], [rs, gs, bs]);
        let mixed = self.blend_rgb(cb, cs);
        let a_o = a_s + (1.0 - a_s) * ab;
        if a_o <= 0.0 {
            return LinearRgba::ZERO;
        }
        let c: [f64; 3] = std::array::from_fn(|i| {
            let source_blended = (1.0 - ab) * cs[i] + ab * mixed[i];
            (a_s * source_blended + (1.0 - a_s) * ab * cb[i]) / a_o
        });
        LinearRgba([c[0], c[1], c[2], a_o])
    }

    /// A scalar channel's value `source` (with coverage `alpha` times `opacity`) over
    /// `backdrop`: the separable blend, then a linear mix by the coverage. A scalar layer has
    /// no alpha of its own: where it is painted it covers, and the mask and opacity weigh it.
    pub fn composite_scalar(self, backdrop: f64, source: f64, coverage: f64) -> f64 {
        let blended = self.blend_channel(backdrop, source);
        backdrop + coverage * (blended - backdrop)
    }
}

fn screen(cb: f64, cs: f64) -> f64 {
    cb + cs - cb * cs
}

fn hard_light(cb: f64, cs: f64) -> f64 {
    if cs <= 0.5 { cb * (2.0 * cs) } else { screen(cb, 2.0 * cs - 1.0) }
}

/// Luminance of linear RGB ([`LUMINANCE`]).
fn lum(c: [f64; 3]) -> f64 {
    LUMINANCE[0] * c[0] + LUMINANCE[1] * c[1] + LUMINANCE[2] * c[2]
}

/// Brings a color whose luminance is in [0, 1] back into the unit cube along the line to its
/// gray, keeping the luminance.
fn clip_color(c: [f64; 3]) -> [f64; 3] {
    let l = lum(c);
    let n = c[0].min(c[1]).min(c[2]);
    let x = c[0].max(c[1]).max(c[2]);
    let mut out = c;
    if n < 0.0 {
        out = out.map(|v| l + (v - l) * l / (l - n));
    }
    if x > 1.0 {
        out = out.map(|v| l + (v - l) * (1.0 - l) / (x - l));
    }
    out
}

/// `c` moved to luminance `l` (clipped into the cube).
fn set_lum(c: [f64; 3], l: f64) -> [f64; 3] {
    let d = l - lum(c);
    clip_color(c.map(|v| v + d))
}

/// Saturation: the largest channel less the smallest.
fn sat(c: [f64; 3]) -> f64 {
    c[0].max(c[1]).max(c[2]) - c[0].min(c[1]).min(c[2])
}

/// `c` with saturation `s`: its largest channel becomes `s`, its smallest 0, the middle one
/// in proportion (all 0 for a gray).
fn set_sat(c: [f64; 3], s: f64) -> [f64; 3] {
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| c[i].total_cmp(&c[j]));
    let [min, mid, max] = idx;
    let mut out = [0.0; 3];
    if c[max] > c[min] {
        out[mid] = (c[mid] - c[min]) * s / (c[max] - c[min]);
        out[max] = s;
    }
    out
}
