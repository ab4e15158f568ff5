//! Texel formats of the atlas and their exact encodings (little-endian, as GPUs read them).

use crate::color::LinearRgba;

/// A texture format the atlas can produce. All hold linear-light values (no sRGB decode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TexelFormat {
    /// Four f32 channels, 16 bytes per texel: exact for the stored samples and for `c3`.
    Rgba32Float,
    /// Four f16 channels, 8 bytes per texel: signed, so `c3` outside [0, 1] is kept;
    /// relative precision 2^-11.
    Rgba16Float,
    /// Four 8-bit unsigned normalised channels, 4 bytes per texel: `c3` is clamped to [0, 1]
    /// (see the atlas docs for the measured error of that policy).
    Rgba8Unorm,
}

impl TexelFormat {
    /// Every format, widest first.
    pub const ALL: [Self; 3] = [Self::Rgba32Float, Self::Rgba16Float, Self::Rgba8Unorm];

    /// Bytes per texel.
    #[inline]
    pub const fn bytes_per_texel(self) -> usize {
        match self {
            Self::Rgba32Float => 16,
            Self::Rgba16Float => 8,
            Self::Rgba8Unorm => 4,
        }
    }

    /// True when values outside [0, 1] are clamped (the unsigned normalised format).
    #[inline]
    pub const fn clamps(self) -> bool {
        matches!(self, Self::Rgba8Unorm)
    }

    /// A short name, as wgpu spells the format.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Rgba32Float => "rgba32float",
            Self::Rgba16Float => "rgba16float",
            Self::Rgba8Unorm => "rgba8unorm",
        }
    }

    /// Writes `color` into `out` (`bytes_per_texel` bytes), rounding to the nearest value.
    #[inline]
    pub fn encode(self, color: LinearRgba, out: &mut [u8]) {
        match self {
            Self::Rgba32Float => {
                for (i, c) in color.0.iter().enumerate() {
                    #[expect(clippy::cast_possible_truncation, reason = "rounding to f32 is the point")]
                    out[4 * i..4 * i + 4].copy_from_slice(&(*c as f32).to_le_bytes());
                }
            }
            Self::Rgba16Float => {
                for (i, c) in color.0.iter().enumerate() {
                    out[2 * i..2 * i + 2].copy_from_slice(&half::f16::from_f64(*c).to_le_bytes());
                }
            }
            Self::Rgba8Unorm => {
                for (i, c) in color.0.iter().enumerate() {
                    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped to [0, 255]")]
                    let q = (c.clamp(0.0, 1.0) * 255.0).round() as u8;
                    out[i] = if c.is_nan() { 0 } else { q };
                }
            }
        }
    }

    /// Reads a texel back as the GPU's sampler sees it.
    #[inline]
    pub fn decode(self, bytes: &[u8]) -> LinearRgba {
        let mut c = [0.0; 4];
        match self {
            Self::Rgba32Float => {
                for (i, x) in c.iter_mut().enumerate() {
                    *x = f64::from(f32::from_le_bytes(bytes[4 * i..4 * i + 4].try_into().expect("4 bytes")));
                }
            }
            Self::Rgba16Float => {
                for (i, x) in c.iter_mut().enumerate() {
                    *x = half::f16::from_le_bytes(bytes[2 * i..2 * i + 2].try_into().expect("2 bytes")).to_f64();
                }
            }
            Self::Rgba8Unorm => {
                for (i, x) in c.iter_mut().enumerate() {
                    *x = f64::from(bytes[i]) / 255.0;
                }
            }
        }
        LinearRgba(c)
    }

    /// `decode(encode(color))`: the value this format stores for `color`.
    #[inline]
    pub fn round(self, color: LinearRgba) -> LinearRgba {
        let mut buf = [0u8; 16];
        self.encode(color, &mut buf);
        self.decode(&buf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encodings_round_to_nearest() {
        let c = LinearRgba::new(0.1, 0.5, 1.25, -0.25);
        let f32c = TexelFormat::Rgba32Float.round(c);
        assert!(f32c.max_abs_diff(c) < 1e-7);
        let f16c = TexelFormat::Rgba16Float.round(c);
        assert!(f16c.max_abs_diff(c) <= 1.25 * 2f64.powi(-11));
        assert_eq!(f16c.0[3], -0.25);
        let u8c = TexelFormat::Rgba8Unorm.round(c);
        assert_eq!(u8c.0, [26.0 / 255.0, 128.0 / 255.0, 1.0, 0.0]);
        assert_eq!(TexelFormat::Rgba8Unorm.round(LinearRgba::new(f64::NAN, 0.0, 0.0, 0.0)).0[0], 0.0);
    }
}
