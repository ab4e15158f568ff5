//! The f64 reference evaluators (`core/docs/rules.md` §3): nearest, linear, and atlas bilinear.
//!
//! For a point with barycentric weights `(w0, w1, w2)` in a face of resolution `R`:
//! `x = R w1`, `y = R w2`, cell `(a, b) = (floor x, floor y)` (clamped so the cell stays in
//! the face), `s = x - a`, `t = y - b`. The cell's lower triangle is `s + t <= 1`.
//!
//! * **Linear** (mesh colors 2010): barycentric interpolation on the lattice sub-triangle.
//! * **Nearest**: the sub-triangle's corner with the largest weight.
//! * **Atlas bilinear**: bilinear on the cell's four texels, in the face's *atlas frame*
//!   (which corner sits at the block's right angle; see [`AtlasFrame`]). Where the cell's
//!   fourth texel lies beyond the diagonal edge it is either the extrapolated texel
//!   `c3 = c1 + c2 - c0` (then bilinear equals linear on that cell) or the partner face's
//!   sample when two faces share the diagonal in one block. On the lower triangle
//!   `bilinear - linear = s t D` and on the upper `(1-s)(1-t) D` with
//!   `D = C00 + C11 - C10 - C01`, hence `|bilinear - linear| <= |D| / 4`.

use crate::color::{ColorStorage, LinearRgba};
use crate::error::ColorsError;
use crate::mesh::EdgeKind;
use crate::mesh_colors::MeshColors;

/// Barycentric weights `(w0, w1, w2)` of a point in a face, relative to its corners
/// `(v0, v1, v2)`: finite, non-negative and summing to one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Barycentric([f64; 3]);

impl Barycentric {
    /// The face's centroid.
    pub const CENTROID: Self = Self([1.0 / 3.0; 3]);

    /// Weights from three numbers: negative ones are clamped to zero (the point is projected
    /// into the triangle) and the rest normalised. Errors on non-finite input or a zero sum.
    pub fn new(w0: f64, w1: f64, w2: f64) -> Result<Self, ColorsError> {
        let w = [w0, w1, w2];
        if !w.iter().all(|x| x.is_finite()) {
            return Err(ColorsError::InvalidBarycentric { weights: w });
        }
        let c = w.map(|x| x.max(0.0));
        let sum = c[0] + c[1] + c[2];
        if sum > 0.0 && sum.is_finite() {
            Ok(Self(c.map(|x| x / sum)))
        } else {
            Err(ColorsError::InvalidBarycentric { weights: w })
        }
    }

    /// The weights of lattice point `(a, b)` at resolution `r`.
    pub fn from_lattice(r: u32, a: u32, b: u32) -> Self {
        let r = f64::from(r);
        let (wa, wb) = (f64::from(a) / r, f64::from(b) / r);
        Self([1.0 - wa - wb, wa, wb])
    }

    /// The weights.
    #[inline]
    pub fn weights(self) -> [f64; 3] {
        self.0
    }

    /// The same point with the weights rotated so that corner `corner` comes first.
    #[inline]
    pub fn rotated(self, corner: u8) -> Self {
        let c = corner as usize;
        Self([self.0[c], self.0[(c + 1) % 3], self.0[(c + 2) % 3]])
    }
}

/// A lattice cell located for a point: lower-left `(a, b)`, fractions `(s, t)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    /// Cell column.
    pub a: u32,
    /// Cell row.
    pub b: u32,
    /// Fraction along `a`.
    pub s: f64,
    /// Fraction along `b`.
    pub t: f64,
    /// True when the point is in the upper triangle (`s + t > 1`) of an inner cell.
    pub upper: bool,
}

/// Locates the cell of `bary` in a face of resolution `r` (`core/docs/rules.md` §3, with clamping).
#[inline]
pub fn locate(r: u32, bary: Barycentric) -> Cell {
    let rf = f64::from(r);
    let (x, y) = (rf * bary.0[1], rf * bary.0[2]);
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "x, y in [0, r]")]
    let a = (x as u32).min(r - 1);
    #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "x, y in [0, r]")]
    let b = (y as u32).min(r - 1 - a);
    let (s, t) = ((x - f64::from(a)).clamp(0.0, 1.0), (y - f64::from(b)).clamp(0.0, 1.0));
    // In the diagonal cell s + t <= 1 up to rounding (the weights sum to one): its lower
    // triangle is the only one.
    let diagonal_cell = a + b == r - 1;
    Cell { a, b, s, t, upper: !diagonal_cell && s + t > 1.0 }
}

/// How a face sits in its atlas block: which of its corners is at the block's right angle,
/// and whether the diagonal edge opposite that corner is shared with a partner face in the
/// same square block.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AtlasFrame {
    /// The face's corner (0, 1, 2) at the block's right-angle corner; the diagonal edge is
    /// the one opposite it, from corner `corner+1` to corner `corner+2`.
    pub corner: u8,
    /// The face sharing the diagonal in the same block, or `None` (extrapolated texels).
    pub partner: Option<u32>,
}

/// A reference filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Filter {
    /// The nearest lattice point of the containing sub-triangle.
    Nearest,
    /// Barycentric interpolation on the lattice (mesh colors 2010).
    Linear,
    /// Bilinear on the atlas block's texels, in the given frame.
    AtlasBilinear(AtlasFrame),
}

impl<S: ColorStorage> MeshColors<S> {
    /// Evaluates the color at `bary` in `face` with `filter`.
    pub fn eval(&self, face: usize, bary: Barycentric, filter: Filter) -> Result<LinearRgba, ColorsError> {
        self.check_face(face)?;
        Ok(match filter {
            Filter::Nearest => self.eval_nearest(face, bary),
            Filter::Linear => self.eval_linear(face, bary),
            Filter::AtlasBilinear(frame) => {
                self.check_frame(face, frame)?;
                self.eval_atlas_bilinear(face, bary, frame)
            }
        })
    }

    /// Nearest-sample evaluation (`face` must exist).
    pub fn eval_nearest(&self, face: usize, bary: Barycentric) -> LinearRgba {
        let r = self.face_resolution(face).segments();
        let c = locate(r, bary);
        let (a, b) = if c.upper {
            let w = [c.s + c.t - 1.0, 1.0 - c.t, 1.0 - c.s];
            [(c.a + 1, c.b + 1), (c.a + 1, c.b), (c.a, c.b + 1)][argmax(w)]
        } else {
            let w = [1.0 - c.s - c.t, c.s, c.t];
            [(c.a, c.b), (c.a + 1, c.b), (c.a, c.b + 1)][argmax(w)]
        };
        self.lattice_value(face, a, b)
    }

    /// Linear (barycentric) evaluation on the lattice sub-triangle (`face` must exist).
    pub fn eval_linear(&self, face: usize, bary: Barycentric) -> LinearRgba {
        let r = self.face_resolution(face).segments();
        let c = locate(r, bary);
        let at = |a, b| self.lattice_value(face, a, b);
        if c.upper {
            at(c.a + 1, c.b + 1) * (c.s + c.t - 1.0) + at(c.a + 1, c.b) * (1.0 - c.t) + at(c.a, c.b + 1) * (1.0 - c.s)
        } else {
            at(c.a, c.b) * (1.0 - c.s - c.t) + at(c.a + 1, c.b) * c.s + at(c.a, c.b + 1) * c.t
        }
    }

    /// Checks that `frame` is valid for `face`: a corner in 0..3 and, with a partner, a
    /// manifold diagonal edge shared with it at the same resolution.
    pub fn check_frame(&self, face: usize, frame: AtlasFrame) -> Result<(), ColorsError> {
        if frame.corner > 2 {
            return Err(ColorsError::InvalidPairing { face, partner: face, reason: "corner must be 0, 1 or 2" });
        }
        if let Some(partner) = frame.partner {
            let p = partner as usize;
            self.check_face(p)?;
            let edge = self.mesh().face_edges(face)[diagonal_local_edge(frame.corner)] as usize;
            let mesh = self.mesh();
            if mesh.edge_kind(edge) != EdgeKind::Manifold {
                return Err(ColorsError::InvalidPairing {
                    face,
                    partner: p,
                    reason: "the diagonal edge is not manifold",
                });
            }
            if !mesh.edge_uses(edge).iter().any(|u| u.face == partner) || p == face {
                return Err(ColorsError::InvalidPairing {
                    face,
                    partner: p,
                    reason: "the faces do not share the diagonal edge",
                });
            }
            if self.face_resolution(face) != self.face_resolution(p) {
                return Err(ColorsError::InvalidPairing { face, partner: p, reason: "the faces differ in resolution" });
            }
        }
        Ok(())
    }

    /// Atlas-bilinear evaluation in `frame` (`face` must exist and `frame` be valid).
    pub fn eval_atlas_bilinear(&self, face: usize, bary: Barycentric, frame: AtlasFrame) -> LinearRgba {
        let (cell, [c00, c10, c01, c11]) = self.atlas_cell(face, bary, frame);
        let (s, t) = (cell.s, cell.t);
        c00 * ((1.0 - s) * (1.0 - t)) + c10 * (s * (1.0 - t)) + c01 * ((1.0 - s) * t) + c11 * (s * t)
    }

    /// The atlas cell that `bary` falls in, in `frame`, and its four texels
    /// `[C00, C10, C01, C11]`; beyond the diagonal, `C11` is the extrapolated texel or the
    /// partner's sample. `face` must exist and `frame` be valid.
    pub fn atlas_cell(&self, face: usize, bary: Barycentric, frame: AtlasFrame) -> (Cell, [LinearRgba; 4]) {
        let r = self.face_resolution(face).segments();
        let c = locate(r, bary.rotated(frame.corner));
        let at = |a, b| self.rotated_lattice_value(face, frame.corner, a, b);
        let c00 = at(c.a, c.b);
        let c10 = at(c.a + 1, c.b);
        let c01 = at(c.a, c.b + 1);
        let c11 = if c.a + c.b + 2 <= r {
            at(c.a + 1, c.b + 1)
        } else {
            match frame.partner {
                None => c10 + c01 - c00,
                Some(p) => self.partner_value(face, frame.corner, p as usize, c.a, c.b),
            }
        };
        (c, [c00, c10, c01, c11])
    }

    /// The value at lattice point `(a, b)` of the frame whose first corner is `corner`.
    #[inline]
    pub fn rotated_lattice_value(&self, face: usize, corner: u8, a: u32, b: u32) -> LinearRgba {
        let r = self.face_resolution(face).segments();
        let (oa, ob) = unrotate(r, corner, a, b);
        self.lattice_value(face, oa, ob)
    }

    /// The partner's sample across the diagonal from diagonal cell `(a, b)` (rotated frame):
    /// weight 1 on the partner's far corner, `a` and `b` on the shared edge's two vertices.
    pub(crate) fn partner_value(&self, face: usize, corner: u8, partner: usize, a: u32, b: u32) -> LinearRgba {
        let f = self.mesh().faces()[face];
        let v1 = f[(corner as usize + 1) % 3];
        let v2 = f[(corner as usize + 2) % 3];
        let pf = self.mesh().faces()[partner];
        let mut triple = [1u32; 3];
        for (i, &v) in pf.iter().enumerate() {
            if v == v1 {
                triple[i] = a;
            } else if v == v2 {
                triple[i] = b;
            }
        }
        self.lattice_value(partner, triple[1], triple[2])
    }
}

/// The local edge index of the diagonal when `corner` is at the block's right angle.
#[inline]
pub const fn diagonal_local_edge(corner: u8) -> usize {
    (corner as usize + 1) % 3
}

/// Maps lattice point `(a, b)` of the frame starting at `corner` to the face's own lattice.
#[inline]
pub const fn unrotate(r: u32, corner: u8, a: u32, b: u32) -> (u32, u32) {
    // Rotated triple (R-a-b, a, b) belongs to corners (c, c+1, c+2).
    match corner {
        0 => (a, b),
        1 => (r - a - b, a), // corners (1, 2, 0): t1 = R-a-b, t2 = a, t0 = b
        _ => (b, r - a - b), // corners (2, 0, 1): t2 = R-a-b, t0 = a, t1 = b
    }
}

fn argmax(w: [f64; 3]) -> usize {
    let mut best = 0;
    for i in 1..3 {
        if w[i] > w[best] {
            best = i;
        }
    }
    best
}
