//! Colors: [`LinearRgba`], the f64 working color of every computation, and the
//! [`ColorStorage`] types that mesh colors are stored in.
//!
//! All colors are linear-light RGB with the sRGB/Rec. 709 primaries and straight (not
//! premultiplied) alpha. Conversion to sRGB happens only at the edges (export, display).

use std::ops::{Add, AddAssign, Mul, Sub};

/// A linear-light RGBA color in f64: the working type of filters and evaluators.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinearRgba(pub [f64; 4]);

impl LinearRgba {
    /// Transparent black.
    pub const ZERO: Self = Self([0.0; 4]);

    /// A color from its four channels.
    #[inline]
    pub const fn new(r: f64, g: f64, b: f64, a: f64) -> Self {
        Self([r, g, b, a])
    }

    /// True when every channel is finite.
    #[inline]
    pub fn is_finite(self) -> bool {
        self.0.iter().all(|c| c.is_finite())
    }

    /// Largest absolute channel difference to `other`.
    #[inline]
    pub fn max_abs_diff(self, other: Self) -> f64 {
        (0..4).map(|i| (self.0[i] - other.0[i]).abs()).fold(0.0, f64::max)
    }

    /// Linear interpolation `self + t (other - self)`.
    #[inline]
    pub fn lerp(self, other: Self, t: f64) -> Self {
        self + (other - self) * t
    }
}

impl Add for LinearRgba {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2], self.0[3] + o.0[3]])
    }
}

impl AddAssign for LinearRgba {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl Sub for LinearRgba {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2], self.0[3] - o.0[3]])
    }
}

impl Mul<f64> for LinearRgba {
    type Output = Self;
    #[inline]
    fn mul(self, k: f64) -> Self {
        Self([self.0[0] * k, self.0[1] * k, self.0[2] * k, self.0[3] * k])
    }
}

/// How one mesh color sample is stored. Conversion to the f64 working color is exact;
/// conversion from it rounds to the storage's precision (and clamps, for bounded types).
pub trait ColorStorage: Copy + PartialEq + std::fmt::Debug + Default + Send + Sync + 'static {
    /// Bytes per stored sample.
    const BYTES: usize;
    /// Largest error of a round trip `to_linear(from_linear(c))` for `c` in the storable range.
    const ROUND_TRIP_ERROR: f64;
    /// The stored value as a working color (exact).
    fn to_linear(self) -> LinearRgba;
    /// The nearest storable value. [`Rgba16`] stores a non-finite channel as 0 (it has no
    /// such value); the float storages keep it, so that a NaN computed anywhere shows in
    /// them (every public entry refuses non-finite colors, `ColorsError::NonFiniteColor`).
    fn from_linear(color: LinearRgba) -> Self;
}

/// The product's storage type: four 16-bit unsigned normalised channels (`q / 65535`),
/// linear light, straight alpha. 8 bytes per sample; uniform precision of 1/65535 over
/// [0, 1], so dark linear values keep as much precision as bright ones and low-flow brush
/// accumulation does not stall. Values outside [0, 1] are clamped (no HDR).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
pub struct Rgba16(pub [u16; 4]);

impl Rgba16 {
    const SCALE: f64 = 65535.0;
}

impl ColorStorage for Rgba16 {
    const BYTES: usize = 8;
    const ROUND_TRIP_ERROR: f64 = 0.5 / Self::SCALE;

    #[inline]
    fn to_linear(self) -> LinearRgba {
        LinearRgba(self.0.map(|q| f64::from(q) / Self::SCALE))
    }

    #[inline]
    fn from_linear(color: LinearRgba) -> Self {
        Self(color.0.map(|c| {
            if c.is_finite() {
                // In range after the clamp, so the cast neither truncates nor wraps.
                #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped to [0, 65535]")]
                let q = (c.clamp(0.0, 1.0) * Self::SCALE).round() as u16;
                q
            } else {
                0
            }
        }))
    }
}

/// Four f32 channels (16 bytes): for HDR work and as a lossless mirror of f32 atlases.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rgba32F(pub [f32; 4]);

impl ColorStorage for Rgba32F {
    const BYTES: usize = 16;
    // Relative rounding of f32 (2^-24) at the largest in-range magnitude 1.
    const ROUND_TRIP_ERROR: f64 = 1.0 / 16_777_216.0;

    #[inline]
    fn to_linear(self) -> LinearRgba {
        LinearRgba(self.0.map(f64::from))
    }

    #[inline]
    fn from_linear(color: LinearRgba) -> Self {
        #[expect(clippy::cast_possible_truncation, reason = "rounding to f32 is the point")]
        Self(color.0.map(|c| c as f32))
    }
}

/// Four f64 channels (32 bytes): exact storage for reference computations and tests.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rgba64F(pub [f64; 4]);

impl ColorStorage for Rgba64F {
    const BYTES: usize = 32;
    const ROUND_TRIP_ERROR: f64 = 0.0;

    #[inline]
    fn to_linear(self) -> LinearRgba {
        LinearRgba(self.0)
    }

    #[inline]
    fn from_linear(color: LinearRgba) -> Self {
        Self(color.0)
    }
}

/// sRGB transfer function: linear light to encoded value, both in [0, 1].
pub fn linear_to_srgb(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 }
}

/// Linear light to 8-bit sRGB, `round(255 * linear_to_srgb(c))` (0 for NaN), without a
/// `powf`: a binary search among the 255 linear values where the byte steps up, found once
/// by bisection on the `f64` bit patterns, so every input gives exactly the byte the formula
/// does (exports encode tens of millions of texels; `powf` was a third of their time).
pub fn linear_to_srgb8(c: f64) -> u8 {
    static STEPS: std::sync::OnceLock<[f64; 255]> = std::sync::OnceLock::new();
    let steps = STEPS.get_or_init(|| {
        std::array::from_fn(|k| {
            // The least c in [0, 1] whose byte is at least k + 1 (positive doubles order as
            // their bits do).
            #[expect(clippy::cast_possible_truncation, reason = "k < 255")]
            let target = k as u8 + 1;
            let (mut lo, mut hi) = (0.0f64.to_bits(), 1.0f64.to_bits());
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if linear_to_srgb8_by_formula(f64::from_bits(mid)) >= target {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            f64::from_bits(hi)
        })
    });
    if c.is_nan() {
        return 0;
    }
    #[expect(clippy::cast_possible_truncation, reason = "at most 255 steps")]
    let byte = steps.partition_point(|&t| t <= c) as u8;
    byte
}

/// `round(255 · clamp(x, 0, 1))` as a byte (0 for NaN): exactly what `f64::round` gives
/// (halves away from zero), from the truncating conversion instead of a call to libm's
/// `round`, since the export encodes every texel of every texture with it.
#[inline]
pub fn unit_to_byte(x: f64) -> u8 {
    let v = x.clamp(0.0, 1.0) * 255.0;
    // For 0 <= v <= 255 the truncation is the floor and `v - floor` is exact.
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0 ..= 255 (NaN: 0)")]
    let whole = v as u8;
    whole + u8::from(v - f64::from(whole) >= 0.5)
}

/// [`linear_to_srgb8`] by the formula (the reference it matches).
pub fn linear_to_srgb8_by_formula(c: f64) -> u8 {
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped to 0..=255")]
    let b = (linear_to_srgb(c).clamp(0.0, 1.0) * 255.0).round() as u8;
    b
}

/// Inverse sRGB transfer function: encoded value to linear light, both in [0, 1].
pub fn srgb_to_linear(c: f64) -> f64 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.040_45 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_to_byte_is_the_rounded_formula() {
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped")]
        let formula = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
        let mut checked = 0;
        // Every tie k + 1/2 and its neighbouring doubles, and a dense sweep past both ends.
        for k in 0..=255u32 {
            let tie = (f64::from(k) + 0.5) / 255.0;
            let mut x = tie;
            for _ in 0..8 {
                x = x.next_down();
            }
            for _ in 0..17 {
                assert_eq!(unit_to_byte(x), formula(x), "x = {x:e}");
                x = x.next_up();
                checked += 1;
            }
        }
        for i in -1000..=101_000 {
            let x = f64::from(i) / 100_000.0;
            assert_eq!(unit_to_byte(x), formula(x), "x = {x}");
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0, 0.0, 1.0, 1.0 + f64::EPSILON, f64::MIN_POSITIVE] {
            assert_eq!(unit_to_byte(x), formula(x), "x = {x}");
        }
        assert!(checked > 4000);
    }

    #[test]
    fn the_srgb8_table_gives_the_formulas_byte_everywhere() {
        // Dense sweep, every step's neighbourhood to the ulp, out of range and NaN.
        for i in 0..=1_000_000 {
            let c = f64::from(i) / 1_000_000.0;
            assert_eq!(linear_to_srgb8(c), linear_to_srgb8_by_formula(c), "{c}");
        }
        for k in 0..=255u8 {
            let c = srgb_to_linear((f64::from(k) + 0.5) / 255.0);
            for d in -3i64..=3 {
                let x = f64::from_bits(c.to_bits().wrapping_add_signed(d));
                assert_eq!(linear_to_srgb8(x), linear_to_srgb8_by_formula(x), "{x}");
            }
        }
        for c in [-1.0, -0.0, 1.0, 1.5, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1e-300] {
            assert_eq!(linear_to_srgb8(c), linear_to_srgb8_by_formula(c), "{c}");
        }
    }

    #[test]
    fn rgba16_round_trip_is_within_half_a_step() {
        for i in 0..=1000 {
            let v = f64::from(i) / 1000.0;
            let c = LinearRgba::new(v, 1.0 - v, v * 0.5, 1.0);
            let back = Rgba16::from_linear(c).to_linear();
            assert!(back.max_abs_diff(c) <= Rgba16::ROUND_TRIP_ERROR + 1e-15);
        }
    }

    #[test]
    fn rgba16_stores_non_finite_as_zero_and_clamps_while_floats_keep_it() {
        let c = LinearRgba::new(f64::NAN, f64::INFINITY, -3.0, 7.0);
        assert_eq!(Rgba16::from_linear(c).0, [0, 0, 0, 65535]);
        let wide = Rgba64F::from_linear(c).0;
        assert!(wide[0].is_nan() && wide[1] == f64::INFINITY && wide[2..] == [-3.0, 7.0]);
        let narrow = Rgba32F::from_linear(c).0;
        assert!(narrow[0].is_nan() && narrow[1] == f32::INFINITY && narrow[2..] == [-3.0, 7.0]);
    }

    #[test]
    fn srgb_round_trip() {
        for i in 0..=255 {
            let e = f64::from(i) / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(e)) - e).abs() < 1e-12);
        }
    }
}
