//! What a viewer atlas block's texels hold: the faces of a block in its frame, the field
//! (linear or atlas-bilinear) continued into the gutters as the face's own plane
//! ([`super::ViewerGutter::Extended`]) or as the unfolded neighbours
//! ([`super::ViewerGutter::Unfolded`]), and the writing of one block.

use glam::{DVec2, DVec3};

use crate::color::{ColorStorage, LinearRgba};
use crate::eval::{AtlasFrame, Barycentric, locate};
use crate::mesh::{EdgeKind, Mesh};
use crate::mesh_colors::MeshColors;

use super::normals::{FLAT, FaceFrame, height_gradient};
use super::{NONE, ViewerClass, ViewerGutter, ViewerTexels};

/// The faces of one block and their corners' positions in the block's frame (texel units
/// from the face's first texel, `y` down): face A with its frame corner at `(0, 0)` and
/// the next corners at `(R, 0)` and `(0, R)`; a partner B with its far corner at `(R, R)`.
pub(super) struct BlockFaces {
    r: u32,
    a: usize,
    b: Option<usize>,
    /// Corner positions per face, in that face's corner order.
    t: [[DVec2; 3]; 2],
}

impl BlockFaces {
    pub(super) fn new(mesh: &Mesh, r: u32, a: usize, b: u32, corner: u8) -> Self {
        let rf = f64::from(r);
        let c = corner as usize;
        let mut ta = [DVec2::ZERO; 3];
        ta[(c + 1) % 3] = DVec2::new(rf, 0.0);
        ta[(c + 2) % 3] = DVec2::new(0.0, rf);
        let mut tb = [DVec2::splat(rf); 3];
        let b = (b != NONE).then_some(b as usize);
        if let Some(b) = b {
            let fa = mesh.faces()[a];
            for (i, v) in mesh.faces()[b].iter().enumerate() {
                if *v == fa[(c + 1) % 3] {
                    tb[i] = DVec2::new(rf, 0.0);
                } else if *v == fa[(c + 2) % 3] {
                    tb[i] = DVec2::new(0.0, rf);
                }
            }
        }
        Self { r, a, b, t: [ta, tb] }
    }

    pub(super) fn faces(&self) -> impl Iterator<Item = (usize, [DVec2; 3])> + '_ {
        std::iter::once((self.a, self.t[0])).chain(self.b.map(|b| (b, self.t[1])))
    }
}

/// Barycentric coordinates of `p` in the triangle `t` (`None` when it is degenerate).
fn barycentric_2d(t: &[DVec2; 3], p: DVec2) -> Option<[f64; 3]> {
    let (e1, e2, d) = (t[1] - t[0], t[2] - t[0], p - t[0]);
    let det = e1.perp_dot(e2);
    if det.abs() < 1e-12 * e1.length_squared().max(e2.length_squared()).max(1e-300) {
        return None;
    }
    let w1 = d.perp_dot(e2) / det;
    let w2 = e1.perp_dot(d) / det;
    Some([1.0 - w1 - w2, w1, w2])
}

/// Which field of the mesh colors the texels hold.
#[derive(Debug, Clone, Copy)]
pub(super) enum Field<'a> {
    /// The linear filter.
    Linear,
    /// The atlas-bilinear filter in each face's runtime frame.
    Atlas(&'a [AtlasFrame]),
}

/// One face's atlas cells in its runtime frame, each with its four texels
/// `[C00, C10, C01, C11]` read once ([`MeshColors::atlas_cell`]'s values): a block's texels
/// (and a normal texel's four height lookups) then read them from here instead of the
/// lattice every time.
pub(super) struct FrameCells {
    r: u32,
    frame: AtlasFrame,
    /// Row `b` from index `b · r - b (b - 1) / 2`, column `a` after it (`a + b < r`).
    cells: Vec<[LinearRgba; 4]>,
}

impl FrameCells {
    /// Every cell of `face` in `frame`.
    pub(super) fn new<S: ColorStorage>(colors: &MeshColors<S>, face: usize, frame: AtlasFrame) -> Self {
        let r = colors.face_resolution(face).segments();
        let mut cells = Vec::with_capacity(r as usize * (r as usize + 1) / 2);
        let at = |a, b| colors.rotated_lattice_value(face, frame.corner, a, b);
        for b in 0..r {
            for a in 0..r - b {
                let (c00, c10, c01) = (at(a, b), at(a + 1, b), at(a, b + 1));
                let c11 = if a + b + 2 <= r {
                    at(a + 1, b + 1)
                } else {
                    match frame.partner {
                        None => c10 + c01 - c00,
                        Some(p) => colors.partner_value(face, frame.corner, p as usize, a, b),
                    }
                };
                cells.push([c00, c10, c01, c11]);
            }
        }
        Self { r, frame, cells }
    }

    /// The cell of weights `w` (which may lie outside the face): its texels and the point's
    /// position in it, `x` along `a` and `y` along `b` (outside `[0, 1]` beyond the face).
    fn cell(&self, w: [f64; 3]) -> Option<(&[LinearRgba; 4], f64, f64)> {
        let inside = Barycentric::new(w[0], w[1], w[2]).ok()?;
        let cell = locate(self.r, inside.rotated(self.frame.corner));
        let (a, b) = (cell.a as usize, cell.b as usize);
        let r = self.r as usize;
        let texels = &self.cells[b * r - b * b.saturating_sub(1) / 2 + a];
        let rf = f64::from(self.r);
        let c = self.frame.corner as usize;
        Some((texels, w[(c + 1) % 3] * rf - f64::from(cell.a), w[(c + 2) % 3] * rf - f64::from(cell.b)))
    }

    /// The face's atlas-bilinear field at weights `w`, which may lie outside it: the bilinear
    /// function of the nearest atlas cell, extended.
    pub(super) fn extended(&self, w: [f64; 3]) -> LinearRgba {
        let Some((&[c00, c10, c01, c11], x, y)) = self.cell(w) else {
            return LinearRgba::ZERO;
        };
        c00 * ((1.0 - x) * (1.0 - y)) + c10 * (x * (1.0 - y)) + c01 * ((1.0 - x) * y) + c11 * (x * y)
    }

    /// Channel `k` of [`FrameCells::extended`] (the same number, computed alone).
    fn extended_channel(&self, w: [f64; 3], k: usize) -> f64 {
        let Some((texels, x, y)) = self.cell(w) else {
            return 0.0;
        };
        let [c00, c10, c01, c11] = texels.map(|t| t.0[k]);
        c00 * ((1.0 - x) * (1.0 - y)) + c10 * (x * (1.0 - y)) + c01 * ((1.0 - x) * y) + c11 * (x * y)
    }

    /// Channel `k` of the field at block position `q` of the face whose corners sit at `t`.
    pub(super) fn channel_at(&self, t: &[DVec2; 3], q: DVec2, k: usize) -> f64 {
        barycentric_2d(t, q).map_or(0.0, |w| self.extended_channel(w, k))
    }
}

/// `face`'s field at barycentric weights `w`, which may lie outside it: the plane of the
/// lattice sub-triangle nearest to the point, extended (inside the face: the linear filter).
fn extended<S: ColorStorage>(colors: &MeshColors<S>, face: usize, w: [f64; 3]) -> LinearRgba {
    let Ok(inside) = Barycentric::new(w[0], w[1], w[2]) else {
        return LinearRgba::ZERO;
    };
    let r = colors.face_resolution(face).segments();
    let c = locate(r, inside);
    let rf = f64::from(r);
    let (x, y) = (w[1] * rf - f64::from(c.a), w[2] * rf - f64::from(c.b));
    let at = |a, b| colors.lattice_value(face, a, b);
    if c.upper {
        let (f11, f10, f01) = (at(c.a + 1, c.b + 1), at(c.a + 1, c.b), at(c.a, c.b + 1));
        f11 + (f11 - f01) * (x - 1.0) + (f11 - f10) * (y - 1.0)
    } else {
        let (f00, f10, f01) = (at(c.a, c.b), at(c.a + 1, c.b), at(c.a, c.b + 1));
        f00 + (f10 - f00) * x + (f01 - f00) * y
    }
}

/// Faces a gutter texel's walk over the surface crosses at most, away from its own face.
const MAX_UNFOLDED_FACES: usize = 6;

/// The surface color at block-frame position `p` of `face` (corner positions `t`): its own
/// field inside it, else found by walking over the surface: across the edge the point is
/// furthest beyond into the neighbour, unfolded into the plane of the face before it and
/// mapped by the same texel map, and on while the point lies beyond that face too (around a
/// vertex, through its fan). At a boundary, a non-manifold edge or a degenerate triangle, and
/// after [`MAX_UNFOLDED_FACES`], the last face's field is clamped into it. `cells`: the
/// face's atlas cells, for the atlas field.
fn surface_at<S: ColorStorage>(
    colors: &MeshColors<S>,
    (field, gutter): (Field<'_>, ViewerGutter),
    face: usize,
    cells: Option<&FrameCells>,
    t: &[DVec2; 3],
    p: DVec2,
) -> LinearRgba {
    let eval = |f: usize, w: [f64; 3]| {
        Barycentric::new(w[0], w[1], w[2]).map_or(LinearRgba::ZERO, |b| match field {
            Field::Linear => colors.eval_linear(f, b),
            Field::Atlas(frames) => colors.eval_atlas_bilinear(f, b, frames[f]),
        })
    };
    let (mut f, mut tf) = (face, *t);
    let Some(mut w) = barycentric_2d(&tf, p) else {
        return eval(face, [1.0, 0.0, 0.0]);
    };
    if gutter == ViewerGutter::Extended {
        return match (field, cells) {
            (Field::Atlas(_), Some(cells)) => cells.extended(w),
            (Field::Atlas(frames), None) => FrameCells::new(colors, face, frames[face]).extended(w),
            (Field::Linear, _) => extended(colors, face, w),
        };
    }
    for _ in 0..MAX_UNFOLDED_FACES {
        let j = (0..3).min_by(|&x, &y| w[x].total_cmp(&w[y])).unwrap_or(0);
        if w[j] >= -1e-9 {
            break;
        }
        let Some((g, tg)) = unfold_across(colors.mesh(), f, &tf, j) else { break };
        let Some(wg) = barycentric_2d(&tg, p) else { break };
        (f, tf, w) = (g, tg, wg);
    }
    eval(f, w)
}

/// The neighbour of `face` across the edge opposite its corner `j`, and its corners'
/// positions in the frame where `face`'s corners are at `t`: the neighbour rotated about
/// the shared edge into `face`'s plane (on the other side) and mapped by `face`'s affine map.
/// `None` at a boundary, a non-manifold edge or a degenerate triangle.
fn unfold_across(mesh: &Mesh, face: usize, t: &[DVec2; 3], j: usize) -> Option<(usize, [DVec2; 3])> {
    let (i1, i2) = ((j + 1) % 3, (j + 2) % 3);
    let edge = mesh.face_edges(face)[i1] as usize;
    if mesh.edge_kind(edge) != EdgeKind::Manifold {
        return None;
    }
    let uses = mesh.edge_uses(edge);
    let g = if uses[0].face as usize == face { uses[1].face } else { uses[0].face } as usize;
    if g == face {
        return None;
    }
    let fv = mesh.faces()[face];
    let gv = mesh.faces()[g];
    let far = (0..3).find(|&i| gv[i] != fv[i1] && gv[i] != fv[i2])?;
    let pos = mesh.positions();
    let (p0, p1, p2, w) = (pos[fv[j] as usize], pos[fv[i1] as usize], pos[fv[i2] as usize], pos[gv[far] as usize]);
    let along = p2 - p1;
    let len = along.length();
    if !(len > 0.0 && len.is_finite()) {
        return None;
    }
    let e = along / len;
    let perp0: DVec3 = (p0 - p1) - e * (p0 - p1).dot(e);
    let h0 = perp0.length();
    if h0.is_nan() || h0 <= 1e-12 * len {
        return None;
    }
    let (t0, tw) = ((p0 - p1).dot(e), (w - p1).dot(e));
    let hw = ((w - p1) - e * tw).length();
    // Barycentric coordinates of the unfolded far vertex (tw, -hw) in (p0, p1, p2).
    let l0 = -hw / h0;
    let l2 = (tw - l0 * t0) / len;
    let l1 = 1.0 - l0 - l2;
    let mut tg = [DVec2::ZERO; 3];
    for (i, v) in gv.iter().enumerate() {
        tg[i] = if *v == fv[i1] {
            t[i1]
        } else if *v == fv[i2] {
            t[i2]
        } else {
            t[j] * l0 + t[i1] * l1 + t[i2] * l2
        };
    }
    barycentric_2d(&tg, tg[0]).map(|_| (g, tg))
}

/// Of an unpaired face's three frames, the one whose extrapolated texels leave [0, 1] least
/// (ties: the lowest corner).
pub(super) fn best_unpaired_corner<S: ColorStorage>(colors: &MeshColors<S>, face: usize, r: u32) -> u8 {
    let overflow = |corner: u8| {
        let c = corner as usize;
        let rf = f64::from(r);
        let at = |x: u32, y: u32| {
            let (a, b) = (f64::from(x) / rf, f64::from(y) / rf);
            let mut w = [0.0; 3];
            w[c] = 1.0 - a - b;
            w[(c + 1) % 3] = a;
            w[(c + 2) % 3] = b;
            Barycentric::new(w[0], w[1], w[2]).map_or(LinearRgba::ZERO, |bc| colors.eval_linear(face, bc))
        };
        let mut total = 0.0;
        for y in 1..=r {
            let x = r + 1 - y;
            let c3 = at(x, y - 1) + at(x - 1, y) - at(x - 1, y - 1);
            total += c3.0.iter().take(3).map(|&v| (v - 1.0).max(0.0) + (-v).max(0.0)).sum::<f64>();
        }
        total
    };
    let scores = [0u8, 1, 2].map(|c| (overflow(c), c));
    scores.iter().min_by(|a, b| a.0.total_cmp(&b.0)).map_or(0, |s| s.1)
}

/// Every texel of one block into `scratch` (`side²`, rows top to bottom), encoded as
/// `texels` says (a normal texture with every face's corner `tangents`); returns how many
/// extrapolated texels were clamped.
pub(super) fn block_texels<S: ColorStorage>(
    colors: &MeshColors<S>,
    field: Field<'_>,
    block: &BlockFaces,
    class: ViewerClass,
    gutter: ViewerGutter,
    (texels, tangents): (ViewerTexels<'_>, &[[[f64; 4]; 3]]),
    scratch: &mut Vec<[u8; 4]>,
) -> usize {
    match (texels, field) {
        (ViewerTexels::Normals(bake), Field::Atlas(frames)) => {
            write_normals(colors, frames, block, class, (&bake, tangents), scratch);
            0
        }
        (ViewerTexels::Normals(_), Field::Linear) => {
            scratch.clear();
            scratch.resize(class.side as usize * class.side as usize, FLAT);
            0
        }
        _ => fill_block(colors, field, block, class, gutter, texels, scratch),
    }
}

/// Copies a block's `side²` texels (rows top to bottom) to `[ox, oy]` of `page`, `width`
/// texels wide.
pub(super) fn copy_block(texels: &[[u8; 4]], side: usize, (page, width, [ox, oy]): (&mut [u8], usize, [u32; 2])) {
    for by in 0..side {
        let row = ((oy as usize + by) * width + ox as usize) * 4;
        for bx in 0..side {
            page[row + bx * 4..row + bx * 4 + 4].copy_from_slice(&texels[bx + by * side]);
        }
    }
}

/// Every texel of a block's normal texture into `scratch` (`side²`, rows top to bottom):
/// each texel's owner face, the point it clamps to there, the height's gradient and the
/// bumped normal in the viewer's frame ([`super::normals`]).
fn write_normals<S: ColorStorage>(
    colors: &MeshColors<S>,
    frames: &[AtlasFrame],
    block: &BlockFaces,
    class: ViewerClass,
    (bake, tangents): (&super::NormalBake<'_>, &[[[f64; 4]; 3]]),
    scratch: &mut Vec<[u8; 4]>,
) {
    let side = class.side as usize;
    let before = f64::from(class.gutter_before);
    let rf = f64::from(block.r);
    let mesh = colors.mesh();
    let face_frames: Vec<([DVec2; 3], FaceFrame, FrameCells)> = block
        .faces()
        .map(|(face, t)| {
            (t, FaceFrame::new(mesh, bake, face, t, tangents[face]), FrameCells::new(colors, face, frames[face]))
        })
        .collect();
    let channel = bake.channel.min(3);
    scratch.clear();
    scratch.resize(side * side, FLAT);
    for by in 0..side {
        for bx in 0..side {
            #[expect(clippy::cast_precision_loss, reason = "block coordinates < 2^24")]
            let p = DVec2::new(bx as f64 - before, by as f64 - before);
            let upper = face_frames.len() == 2 && p.x + p.y > rf;
            let (t, frame, cells) = if upper { &face_frames[1] } else { &face_frames[0] };
            let height = |q: DVec2| cells.channel_at(t, q, channel);
            let grad = height_gradient(p, rf, upper, &height);
            let at = super::normals::clamp_to_face(p, rf, upper);
            let w = barycentric_2d(t, at).unwrap_or([1.0, 0.0, 0.0]);
            scratch[bx + by * side] = frame.texel(w, grad, bake.depth);
        }
    }
}

/// Every texel of a color or data block into `scratch` (`side²`, rows top to bottom), each
/// encoded as `texels` says; returns how many extrapolated texels were clamped.
fn fill_block<S: ColorStorage>(
    colors: &MeshColors<S>,
    field: Field<'_>,
    block: &BlockFaces,
    class: ViewerClass,
    gutter: ViewerGutter,
    texels: ViewerTexels<'_>,
    scratch: &mut Vec<[u8; 4]>,
) -> usize {
    let encode = |c: LinearRgba| texels.encode(c);
    let r = block.r;
    let n = (r + 1) as usize;
    let side = class.side as usize;
    let before = i64::from(class.gutter_before);
    let ri = i64::from(r);
    scratch.clear();
    scratch.resize(side * side, [0; 4]);
    let cells: Vec<FrameCells> = match field {
        Field::Atlas(frames) => block.faces().map(|(face, _)| FrameCells::new(colors, face, frames[face])).collect(),
        Field::Linear => Vec::new(),
    };
    let owner = |x: i64, y: i64| -> (usize, usize, &[DVec2; 3]) {
        match block.b {
            Some(b) if x + y > ri => (b, 1, &block.t[1]),
            _ => (block.a, 0, &block.t[0]),
        }
    };
    #[expect(clippy::cast_precision_loss, reason = "block coordinates < 2^24")]
    let value = |x: i64, y: i64| {
        let (face, i, t) = owner(x, y);
        surface_at(colors, (field, gutter), face, cells.get(i), t, DVec2::new(x as f64, y as f64))
    };
    let index = |x: i64, y: i64| -> usize {
        #[expect(clippy::cast_sign_loss, clippy::cast_possible_truncation, reason = "inside the block")]
        let i = (x + before) as usize + (y + before) as usize * side;
        i
    };
    let unpaired = block.b.is_none();
    let is_c3 = |x: i64, y: i64| unpaired && x >= 1 && y >= 1 && x + y == ri + 1;
    // The faces' own texels first, then the extrapolated ones from them, then the rest.
    for y in 0..n as i64 {
        let end = if unpaired { n as i64 - y } else { n as i64 };
        for x in 0..end {
            scratch[index(x, y)] = encode(value(x, y));
        }
    }
    let mut clamped = 0;
    if unpaired {
        for y in 1..=ri {
            let x = ri + 1 - y;
            let d = |x, y| texels.decode(scratch[index(x, y)]);
            // The linear filter's c3, from the rounded texels; the atlas field's own extension
            // (its c3, or the runtime partner's sample where that partner has another
            // export resolution).
            let c3 = match field {
                Field::Linear => d(x, y - 1) + d(x - 1, y) - d(x - 1, y - 1),
                Field::Atlas(_) => {
                    #[expect(clippy::cast_precision_loss, reason = "block coordinates < 2^24")]
                    let w = barycentric_2d(&block.t[0], DVec2::new(x as f64, y as f64)).unwrap_or([1.0, 0.0, 0.0]);
                    cells[0].extended(w)
                }
            };
            if c3.0.iter().take(3).any(|v| !(-1e-9..=1.0 + 1e-9).contains(v)) {
                clamped += 1;
            }
            scratch[index(x, y)] = encode(c3);
        }
    }
    for by in 0..side as i64 {
        for bx in 0..side as i64 {
            let (x, y) = (bx - before, by - before);
            let inside = (0..=ri).contains(&x) && (0..=ri).contains(&y) && (!unpaired || x + y <= ri);
            if !inside && !is_c3(x, y) {
                scratch[index(x, y)] = encode(value(x, y));
            }
        }
    }
    clamped
}
