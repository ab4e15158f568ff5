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
                    out[2 * i..2 * i + 2].copy_from_slice(&f64_to_f16_bits(*c).to_le_bytes());
                }
            }
            Self::Rgba8Unorm => {
                for (i, c) in color.0.iter().enumerate() {
                    out[i] = crate::color::unit_to_byte(*c);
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

/// `x` as IEEE binary16 bits, rounded to nearest, ties to even. (`half::f16::from_f64` is
/// not always correctly rounded: it gives 1.0493168481618365 as 15410 where the nearest is
/// 15411; and this is faster, which matters as the atlas converts every texel it writes.)
#[inline]
pub(crate) fn f64_to_f16_bits(x: f64) -> u16 {
    let bits = x.to_bits();
    let sign = ((bits >> 48) & 0x8000) as u16;
    let exp = ((bits >> 52) & 0x7ff) as i32 - 1023;
    let mantissa = bits & ((1u64 << 52) - 1);
    if exp == 1024 {
        return sign | if mantissa == 0 { 0x7c00 } else { 0x7e00 };
    }
    if exp > 15 {
        return sign | 0x7c00;
    }
    let round = |value: u64, shift: u32| -> u64 {
        let q = value >> shift;
        let rest = value & ((1u64 << shift) - 1);
        let half = 1u64 << (shift - 1);
        q + u64::from(rest > half || (rest == half && q & 1 == 1))
    };
    if exp >= -14 {
        // Normal: 10 mantissa bits; a carry out of them raises the exponent (to infinity at
        // the top), as it should.
        #[expect(clippy::cast_sign_loss, reason = "exp + 15 is in 1..=30")]
        let biased = ((exp + 15) as u64) << 10;
        #[expect(clippy::cast_possible_truncation, reason = "at most 0x7c00")]
        let v = (biased + round(mantissa, 42)) as u16;
        return sign | v;
    }
    // Subnormal (units of 2^-24), or zero.
    #[expect(clippy::cast_sign_loss, reason = "exp <= -15, so 28 - exp >= 43")]
    let shift = (28 - exp) as u32;
    if shift > 53 {
        return sign;
    }
    #[expect(clippy::cast_possible_truncation, reason = "at most 0x400")]
    let v = round(mantissa | (1u64 << 52), shift) as u16;
    sign | v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The binary16 nearest to `v` (ties to even), by comparing the neighbours of a guess
    /// through exact decoding.
    fn nearest_f16(v: f64) -> u16 {
        if v.is_nan() {
            return 0x7e00;
        }
        let guess = half::f16::from_f64(v).to_bits();
        let value = |b: u16| half::f16::from_bits(b).to_f64();
        let sign = guess & 0x8000;
        let mut best = guess;
        for d in [-2i32, -1, 1, 2] {
            let Ok(b) = u16::try_from(i32::from(guess & 0x7fff) + d) else { continue };
            if b > 0x7c00 {
                continue;
            }
            let c = sign | b;
            let (dc, db) = ((value(c) - v).abs(), (value(best) - v).abs());
            if dc < db || (dc == db && c & 1 == 0) {
                best = c;
            }
        }
        // Values beyond the largest finite one round to infinity once past its half-way point.
        if v.abs() >= 65520.0 {
            return sign | 0x7c00;
        }
        best
    }

    #[test]
    fn f16_rounding_is_to_nearest_even() {
        let mut values = vec![0.0, -0.0, 1.0, -1.0, 0.5, 65504.0, 65519.99, 65520.0, 1e10, -1e10, f64::INFINITY];
        values.extend([f64::NEG_INFINITY, 6.0e-8, 2.9e-8, 3.0e-8, 6.1e-5, 6.103515625e-5, 5.96e-8, 1e-300]);
        // Ties at every exponent, and just beside them.
        for e in -30..16 {
            let ulp = 2f64.powi(e - 10);
            for m in [1.0, 1.5, 1.25, 1.0009765625, 1.9990234375] {
                let base = m * 2f64.powi(e);
                values.extend([base, base + ulp / 2.0, base - ulp / 2.0, base + ulp / 2.0 + 1e-20 * base]);
            }
        }
        let mut x = 0x1234_5678_9abc_def0u64;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if v.is_finite() {
                values.push(v);
                values.push(v * 1e-300);
            }
            values.push(((x >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0);
        }
        for v in values {
            assert_eq!(f64_to_f16_bits(v), nearest_f16(v), "{v:e}");
        }
        assert_eq!(f64_to_f16_bits(f64::NAN) & 0x7c00, 0x7c00);
        assert_ne!(f64_to_f16_bits(f64::NAN) & 0x3ff, 0);
    }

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
