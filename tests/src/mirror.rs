//! The shader's lookups redone on the CPU with the core's sampler, from what the capture
//! pass recorded per pixel: the same f32 coordinate arithmetic, the same level, the same
//! taps. What remains between GPU and CPU is then the texture unit's own arithmetic.

use meshcolors::LinearRgba;
use meshcolors::atlas::{Atlas, WeightPrecision};
use meshcolors_render::{FilterMode, SubTexelPrecision};

/// One pixel's expected color and its error bound.
#[derive(Debug, Clone, Copy)]
pub struct Expected {
    /// The CPU's color.
    pub color: LinearRgba,
    /// The largest |GPU - CPU| the measured sampler precision allows here.
    pub bound: f64,
}

/// Redoes the shader's lookups.
pub struct Mirror<'a> {
    /// The atlas the GPU sampled.
    pub atlas: &'a Atlas,
    /// The device's measured precision for this atlas's format.
    pub precision: SubTexelPrecision,
    /// The anisotropic filter's tap limit (as in the render settings).
    pub max_anisotropy: u32,
    /// Width and height of the texture the GPU sampled (every level packed into one:
    /// `AtlasGpu::packing`), the magnitude its f32 coordinates round at.
    pub texture_size: [u32; 2],
}

/// f32 slack of one lookup: the position a texture unit computes from a normalised f32
/// coordinate may differ from ours by a few f32 ulps of `x * size`, `size` the sampled
/// texture's (the shader adds the level's origin there, then normalises, then the unit scales
/// back: three roundings at that magnitude, plus ours).
fn position_slack(size: f32) -> f64 {
    4.0 * f64::from(size) * f64::from(f32::EPSILON)
}

impl Mirror<'_> {
    fn level_position(coord: [f32; 4], l: u32, k: u32) -> [f32; 2] {
        let scale = (-(l.min(k) as f32)).exp2();
        [coord[0] * scale + coord[2], coord[1] * scale + coord[3]]
    }

    fn uv(&self, p: [f32; 2], l: u32) -> [f32; 2] {
        let t = self.atlas.level(l as usize);
        #[expect(clippy::cast_precision_loss, reason = "texture sizes are exact in f32")]
        let inv = [1.0 / t.width as f32, 1.0 / t.height as f32];
        [(p[0] + 0.5) * inv[0], (p[1] + 0.5) * inv[1]]
    }

    /// Bilinear lookup at texel-centre position `p` of level `l`, with its bound.
    fn lookup(&self, p: [f32; 2], l: u32, page: u32) -> (LinearRgba, f64) {
        let [u, v] = self.uv(p, l);
        let t = self.atlas.level(l as usize);
        #[expect(clippy::cast_precision_loss, reason = "texture sizes are exact in f32")]
        let (w, h) = (t.width as f32, t.height as f32);
        // The texture unit's position: u * size - 0.5, in f32.
        let (x, y) = (u * w - 0.5, v * h - 0.5);
        let weights: WeightPrecision = self.precision.weight_precision();
        let c = self.atlas.sample_bilinear(l as usize, page, f64::from(x), f64::from(y), weights);
        let (gx, gy) = gradients(self.atlas, l as usize, page, f64::from(x), f64::from(y));
        #[expect(clippy::cast_precision_loss, reason = "texture sizes are exact in f32")]
        let (tw, th) = (self.texture_size[0].max(t.width) as f32, self.texture_size[1].max(t.height) as f32);
        let bound = self.precision.error_bound(gx, gy) + (position_slack(tw) * gx + position_slack(th) * gy);
        (c, bound)
    }

    /// The texel-centre position clamped into the face, as the shader's `clamp_to_face`.
    /// Clamps texel-centre position `p` at level `l` into `face`'s triangle in its block, as
    /// the anisotropic filter clamps each tap.
    pub fn clamp_to_face(&self, p: [f32; 2], face: usize, l: u32) -> [f32; 2] {
        let layout = self.atlas.layout();
        let place = layout.face(face);
        let b = layout.blocks()[place.block as usize];
        let k = u32::from(b.log2);
        let le = l.min(k);
        let pad = layout.options().padding;
        #[expect(clippy::cast_precision_loss, reason = "atlas coordinates are exact in f32")]
        let origin = {
            let s = (-(le as f32)).exp2();
            [b.scaled[0] as f32 * s + (b.offset[0] + pad) as f32, b.scaled[1] as f32 * s + (b.offset[1] + pad) as f32]
        };
        let r = ((k - le) as f32).exp2();
        let mut q = [(p[0] - origin[0]).clamp(0.0, r), (p[1] - origin[1]).clamp(0.0, r)];
        let s = q[0] + q[1];
        if place.side == 0 {
            if s > r {
                q = [q[0] - 0.5 * (s - r), q[1] - 0.5 * (s - r)];
            }
        } else if s < r {
            q = [q[0] + 0.5 * (r - s), q[1] + 0.5 * (r - s)];
        }
        [origin[0] + q[0], origin[1] + q[1]]
    }

    /// The expected color of a captured pixel of an atlas filter mode, or `None` for
    /// background and for the comparison paths (tested against their own references).
    pub fn pixel(&self, filter: FilterMode, coord: [f32; 4], ids: [u32; 4], derivatives: [f32; 4]) -> Option<Expected> {
        let face = ids[0].checked_sub(1)? as usize;
        let layout = self.atlas.layout();
        let page = layout.blocks()[layout.face(face).block as usize].page;
        let k = layout.face_max_level(face);
        let level = f32::from_bits(ids[1]);
        #[expect(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            reason = "levels are small and non-negative"
        )]
        let (l0, f) = (level.floor() as u32, level - level.floor());
        match filter {
            FilterMode::Nearest => {
                let [u, v] = self.uv(Self::level_position(coord, 0, k), 0);
                let t = self.atlas.level(0);
                #[expect(clippy::cast_precision_loss, clippy::cast_possible_truncation, reason = "texel indices")]
                let (x, y) = ((u * t.width as f32).floor() as i64, (v * t.height as f32).floor() as i64);
                Some(Expected {
                    color: self.atlas.texel(0, page, x, y),
                    bound: self.precision.result_step.map_or(0.0, |s| s / 2.0),
                })
            }
            FilterMode::Bilinear => {
                let (color, bound) = self.lookup(Self::level_position(coord, 0, k), 0, page);
                Some(Expected { color, bound })
            }
            FilterMode::Trilinear => {
                let (c0, b0) = self.lookup(Self::level_position(coord, l0, k), l0, page);
                if f > 0.0 {
                    let (c1, b1) = self.lookup(Self::level_position(coord, l0 + 1, k), l0 + 1, page);
                    Some(Expected { color: c0.lerp(c1, f64::from(f)), bound: b0.max(b1) })
                } else {
                    Some(Expected { color: c0, bound: b0 })
                }
            }
            FilterMode::Anisotropic => {
                let (dx, dy) = ([derivatives[0], derivatives[1]], [derivatives[2], derivatives[3]]);
                let (lx, ly) = (dx[0].hypot(dx[1]), dy[0].hypot(dy[1]));
                let major = if ly > lx { dy } else { dx };
                let ratio = lx.max(ly) / lx.min(ly).max(1e-30);
                #[expect(
                    clippy::cast_precision_loss,
                    clippy::cast_possible_truncation,
                    clippy::cast_sign_loss,
                    reason = "a tap count"
                )]
                let taps = ratio.ceil().clamp(1.0, self.max_anisotropy.max(1) as f32) as u32;
                #[expect(clippy::cast_possible_truncation, reason = "few levels")]
                let top = (self.atlas.levels().len() - 1) as u32;
                let l1 = (l0 + 1).min(top);
                let (mut sum, mut bound) = (LinearRgba::ZERO, 0.0f64);
                for i in 0..taps {
                    #[expect(clippy::cast_precision_loss, reason = "a tap index")]
                    let t = (i as f32 + 0.5) / taps as f32 - 0.5;
                    let c = [coord[0] + t * major[0], coord[1] + t * major[1], coord[2], coord[3]];
                    let p0 = self.clamp_to_face(Self::level_position(c, l0, k), face, l0);
                    let (mut tap, mut b) = self.lookup(p0, l0, page);
                    if f > 0.0 {
                        let p1 = self.clamp_to_face(Self::level_position(c, l1, k), face, l1);
                        let (c1, b1) = self.lookup(p1, l1, page);
                        tap = tap.lerp(c1, f64::from(f));
                        b = b.max(b1);
                    }
                    sum += tap;
                    bound = bound.max(b);
                }
                Some(Expected { color: sum * (1.0 / f64::from(taps)), bound })
            }
            FilterMode::Software | FilterMode::PlainTexture => None,
        }
    }
}

/// Largest neighbouring-texel differences (x, y) in the 4x4 texels around position (x, y).
pub fn gradients(atlas: &Atlas, level: usize, page: u32, x: f64, y: f64) -> (f64, f64) {
    #[expect(clippy::cast_possible_truncation, reason = "texel indices")]
    let (i, j) = (x.floor() as i64, y.floor() as i64);
    let (mut gx, mut gy) = (0.0f64, 0.0f64);
    for dj in -1..=2 {
        for di in -1..=2 {
            let c = atlas.texel(level, page, i + di, j + dj);
            gx = gx.max(c.max_abs_diff(atlas.texel(level, page, i + di + 1, j + dj)));
            gy = gy.max(c.max_abs_diff(atlas.texel(level, page, i + di, j + dj + 1)));
        }
    }
    (gx, gy)
}
