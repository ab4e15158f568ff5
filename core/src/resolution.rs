//! [`Resolution`]: the number of segments per edge of a face, always a power of two.

use crate::error::ColorsError;

/// log2 of the largest supported resolution. `R = 1024` gives 523 776 face samples and a
/// 1025-texel atlas block: still one block per 8192² texture page row of seven.
pub const MAX_LOG2_RESOLUTION: u8 = 10;

/// The largest supported resolution, `2^MAX_LOG2_RESOLUTION`.
pub const MAX_RESOLUTION: u32 = 1 << MAX_LOG2_RESOLUTION;

/// Segments per edge of a face (or an edge): `R = 2^k`, `0 <= k <= MAX_LOG2_RESOLUTION`.
/// Stored as `k` in one byte. `R = 1` is plain vertex colors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Resolution(u8);

impl Resolution {
    /// `R = 1`: vertex colors only.
    pub const ONE: Self = Self(0);
    /// The largest supported resolution.
    pub const MAX: Self = Self(MAX_LOG2_RESOLUTION);
    /// `R = 64`: the finest a stroke refines faces to unless told otherwise (the canvas's and
    /// the studio's default adaptive cap).
    pub const ADAPTIVE_CAP: Self = Self(6);

    /// The resolution `2^log2`, or an error beyond the maximum.
    pub fn from_log2(log2: u8) -> Result<Self, ColorsError> {
        if log2 <= MAX_LOG2_RESOLUTION {
            Ok(Self(log2))
        } else {
            Err(ColorsError::InvalidResolution {
                requested: 1u64.checked_shl(u32::from(log2)).unwrap_or(u64::MAX),
                max: MAX_RESOLUTION,
            })
        }
    }

    /// The resolution with `segments` per edge, which must be a power of two up to the maximum.
    pub fn from_segments(segments: u64) -> Result<Self, ColorsError> {
        if segments.is_power_of_two() && segments <= u64::from(MAX_RESOLUTION) {
            #[expect(clippy::cast_possible_truncation, reason = "trailing_zeros of a u64 is at most 63")]
            Ok(Self(segments.trailing_zeros() as u8))
        } else {
            Err(ColorsError::InvalidResolution { requested: segments, max: MAX_RESOLUTION })
        }
    }

    /// The smallest resolution whose segments are at least `segments` (saturating at the maximum).
    pub fn at_least(segments: f64) -> Self {
        let mut k = 0u8;
        while k < MAX_LOG2_RESOLUTION && f64::from(1u32 << k) < segments {
            k += 1;
        }
        Self(k)
    }

    /// `k` in `R = 2^k`.
    #[inline]
    pub const fn log2(self) -> u8 {
        self.0
    }

    /// `R`, the number of segments per edge.
    #[inline]
    pub const fn segments(self) -> u32 {
        1 << self.0
    }

    /// Half the resolution, saturating at `R = 1`.
    #[inline]
    pub const fn halved(self) -> Self {
        Self(self.0.saturating_sub(1))
    }

    /// Twice the resolution, or `None` at the maximum.
    #[inline]
    pub const fn doubled(self) -> Option<Self> {
        if self.0 < MAX_LOG2_RESOLUTION { Some(Self(self.0 + 1)) } else { None }
    }

    /// The resolution at mip level `level`: halved `level` times, saturating at `R = 1`.
    #[inline]
    pub const fn at_level(self, level: usize) -> Self {
        if level >= self.0 as usize { Self(0) } else { Self(self.0 - level as u8) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructors_validate() {
        assert_eq!(Resolution::from_segments(16).unwrap().log2(), 4);
        assert!(Resolution::from_segments(12).is_err());
        assert!(Resolution::from_segments(0).is_err());
        assert!(Resolution::from_segments(2048).is_err());
        assert!(Resolution::from_log2(11).is_err());
        assert_eq!(Resolution::at_least(3.2).segments(), 4);
        assert_eq!(Resolution::at_least(4.0).segments(), 4);
        assert_eq!(Resolution::at_least(0.0).segments(), 1);
        assert_eq!(Resolution::at_least(f64::INFINITY), Resolution::MAX);
        assert_eq!(Resolution::from_log2(3).unwrap().at_level(5), Resolution::ONE);
    }
}
