//! The material channels a layer can paint, and a material: one value per channel.
//!
//! Every channel is stored and composited as a [`LinearRgba`] whose alpha is the coverage:
//! base color and emissive use their three color channels, the scalar channels (roughness,
//! metallic, height) hold their value in all three (so a separable blend treats them as a
//! gray), and read it back from red.

use crate::color::LinearRgba;

/// One material channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Channel {
    /// Base color (linear light) with alpha: glTF `baseColorFactor`/`baseColorTexture`.
    BaseColor,
    /// Perceptual roughness in [0, 1].
    Roughness,
    /// Metalness in [0, 1].
    Metallic,
    /// Emitted color (linear light).
    Emissive,
    /// Height in [0, 1], 0.5 is the surface; its surface gradient gives the shading normal.
    Height,
}

impl Channel {
    /// Every channel, in storage order.
    pub const ALL: [Self; 5] = [Self::BaseColor, Self::Roughness, Self::Metallic, Self::Emissive, Self::Height];

    /// Number of channels.
    pub const COUNT: usize = Self::ALL.len();

    /// The channel's position in [`Channel::ALL`].
    #[inline]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The name shown to the painter.
    pub const fn name(self) -> &'static str {
        match self {
            Self::BaseColor => "base color",
            Self::Roughness => "roughness",
            Self::Metallic => "metallic",
            Self::Emissive => "emissive",
            Self::Height => "height",
        }
    }

    /// Whether the channel holds one value (roughness, metallic, height) rather than a color.
    pub const fn is_scalar(self) -> bool {
        matches!(self, Self::Roughness | Self::Metallic | Self::Height)
    }
}

/// A set of channels (which a layer enables, which a brush paints).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ChannelSet(u8);

impl ChannelSet {
    /// No channel.
    pub const NONE: Self = Self(0);
    /// Every channel.
    pub const ALL: Self = Self((1 << Channel::COUNT) - 1);

    /// The set of one channel.
    pub const fn only(channel: Channel) -> Self {
        Self(1 << channel.index())
    }

    /// Whether `channel` is in the set.
    #[inline]
    pub const fn contains(self, channel: Channel) -> bool {
        self.0 & (1 << channel.index()) != 0
    }

    /// The set with `channel` added or taken out.
    #[must_use]
    pub const fn with(self, channel: Channel, on: bool) -> Self {
        if on { Self(self.0 | (1 << channel.index())) } else { Self(self.0 & !(1 << channel.index())) }
    }

    /// The channels in the set, in [`Channel::ALL`] order.
    pub fn iter(self) -> impl Iterator<Item = Channel> {
        Channel::ALL.into_iter().filter(move |c| self.contains(*c))
    }
}

/// One value per channel: what a fill layer holds, what the brush paints, and the base
/// material under the whole stack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Base color, linear light, straight alpha.
    pub base_color: LinearRgba,
    /// Perceptual roughness.
    pub roughness: f64,
    /// Metalness.
    pub metallic: f64,
    /// Emitted color, linear light.
    pub emissive: [f64; 3],
    /// Height (0.5 is the surface).
    pub height: f64,
}

impl Default for Material {
    /// glTF's defaults for a material without textures (white, roughness 1, metallic 1)
    /// would make a freshly painted surface a rough metal; a painter starts from a white,
    /// half-rough dielectric with no emission at the surface's height.
    fn default() -> Self {
        Self {
            base_color: LinearRgba::new(1.0, 1.0, 1.0, 1.0),
            roughness: 0.5,
            metallic: 0.0,
            emissive: [0.0; 3],
            height: 0.5,
        }
    }
}

impl Material {
    /// The value of `channel` as the stack composites it, fully covering (alpha 1; the base
    /// color keeps its own alpha).
    pub fn value(&self, channel: Channel) -> LinearRgba {
        let gray = |x: f64| LinearRgba::new(x, x, x, 1.0);
        match channel {
            Channel::BaseColor => self.base_color,
            Channel::Roughness => gray(self.roughness),
            Channel::Metallic => gray(self.metallic),
            Channel::Emissive => LinearRgba::new(self.emissive[0], self.emissive[1], self.emissive[2], 1.0),
            Channel::Height => gray(self.height),
        }
    }

    /// Sets `channel` from a composited value (a scalar channel reads red).
    pub fn set_value(&mut self, channel: Channel, value: LinearRgba) {
        let [r, g, b, _] = value.0;
        match channel {
            Channel::BaseColor => self.base_color = value,
            Channel::Roughness => self.roughness = r,
            Channel::Metallic => self.metallic = r,
            Channel::Emissive => self.emissive = [r, g, b],
            Channel::Height => self.height = r,
        }
    }

    /// Whether every value is finite and in [0, 1].
    pub fn is_valid(&self) -> bool {
        Channel::ALL.iter().all(|&c| self.value(c).0.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)))
    }
}
