//! The CPU sampler: what texture hardware computes on the atlas, in f64 arithmetic on the
//! stored texels. Bilinear with clamp-to-edge within a page, the texel coordinate optionally
//! quantised to `bits` fractional bits first (GPUs use 8), explicit-level trilinear.

use crate::color::LinearRgba;
use crate::eval::Barycentric;

use super::Atlas;

/// How exactly bilinear weights are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightPrecision {
    /// Unquantised: the exact reference of the layout.
    Exact,
    /// The texel coordinate rounded to the nearest multiple of `2^-bits` before the weights
    /// are taken, as fixed-point texture units do.
    Bits(u32),
}

impl WeightPrecision {
    #[inline]
    fn quantise(self, x: f64) -> f64 {
        match self {
            Self::Exact => x,
            Self::Bits(bits) => {
                let scale = f64::from(1u32 << bits.min(24));
                (x * scale).round() / scale
            }
        }
    }
}

impl Atlas {
    /// Texel `(x, y)` of `page` at `level`, clamped to the page's edge.
    #[inline]
    pub fn texel(&self, level: usize, page: u32, x: i64, y: i64) -> LinearRgba {
        let t = &self.levels[level];
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped into the texture")]
        let (x, y) = (x.clamp(0, i64::from(t.width) - 1) as u32, y.clamp(0, i64::from(t.height) - 1) as u32);
        let bpp = self.format.bytes_per_texel();
        let at = t.offset(page, x, y, bpp);
        self.format.decode(&t.data[at..at + bpp])
    }

    /// Bilinear sample at `(x, y)` in texel-centre units (texel `i`'s centre at `i`).
    pub fn sample_bilinear(&self, level: usize, page: u32, x: f64, y: f64, precision: WeightPrecision) -> LinearRgba {
        let (x, y) = (precision.quantise(x), precision.quantise(y));
        let (x0, y0) = (x.floor(), y.floor());
        let (s, t) = (x - x0, y - y0);
        #[expect(clippy::cast_possible_truncation, reason = "texture coordinates are small")]
        let (i, j) = (x0 as i64, y0 as i64);
        let c00 = self.texel(level, page, i, j);
        let c10 = self.texel(level, page, i + 1, j);
        let c01 = self.texel(level, page, i, j + 1);
        let c11 = self.texel(level, page, i + 1, j + 1);
        c00 * ((1.0 - s) * (1.0 - t)) + c10 * (s * (1.0 - t)) + c01 * ((1.0 - s) * t) + c11 * (s * t)
    }

    /// The texel-centre position of `bary` in `face` at `level` (clamped to the face's class).
    pub fn face_position(&self, face: usize, bary: Barycentric, level: usize) -> [f64; 2] {
        #[expect(clippy::cast_possible_truncation, reason = "few levels")]
        let le = (level as u32).min(self.layout.face_max_level(face));
        let w = bary.weights();
        let mut p = [0.0; 2];
        for (corner, c) in self.layout.face_coords(face).iter().enumerate() {
            let at = c.at_level(le);
            p[0] += w[corner] * f64::from(at[0]);
            p[1] += w[corner] * f64::from(at[1]);
        }
        p
    }

    /// Bilinear sample of `face` at `bary` on `level`.
    pub fn sample_face(&self, face: usize, bary: Barycentric, level: usize, precision: WeightPrecision) -> LinearRgba {
        let [x, y] = self.face_position(face, bary, level);
        let page = self.layout.blocks()[self.layout.face(face).block as usize].page;
        self.sample_bilinear(level, page, x, y, precision)
    }

    /// Explicit-level trilinear: bilinear on the two levels around `level` (clamped to the
    /// atlas), linearly blended.
    pub fn sample_face_trilinear(
        &self,
        face: usize,
        bary: Barycentric,
        level: f64,
        precision: WeightPrecision,
    ) -> LinearRgba {
        #[expect(clippy::cast_precision_loss, reason = "few levels")]
        let top = (self.levels.len() - 1) as f64;
        let level = if level.is_nan() { 0.0 } else { level.clamp(0.0, top) };
        #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped")]
        let lo = level.floor() as usize;
        let frac = level - level.floor();
        let c0 = self.sample_face(face, bary, lo, precision);
        if frac == 0.0 {
            return c0;
        }
        c0.lerp(self.sample_face(face, bary, lo + 1, precision), frac)
    }
}
