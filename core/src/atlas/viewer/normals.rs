//! Tangent-space normal textures baked from a painted height, in a viewer atlas's layout
//! (`core/docs/atlas.md`, "Normal textures from height").
//!
//! The normal a texel holds is the one our renderer shades with at the texel's point: the
//! height's gradient from two central differences half a texel long in the block, their ends
//! clamped into the face's triangle (as `height_derivatives` in `shaders/mesh_atlas.wgsl`
//! does at level 0), made a surface gradient `g` perpendicular to the interpolated vertex
//! normal `n` (Mikkelsen 2010), and the bumped normal `normalize(n - depth · g)`.
//!
//! It is written in the tangent frame a viewer builds from the exported `TANGENT` attribute
//! (three.js and the glTF sample viewer alike): per face corner the tangent `T_i` along
//! `+u` made perpendicular to the vertex normal `N_i`, its sign `w` (+1 where `+v` points
//! against `cross(N, T)`, since glTF's `v` runs down the image and the normal texture's `+Y`
//! up), the bitangent `B_i = w · normalize(cross(N_i, T_i))`; at a point the viewer
//! normalizes the interpolated `T`, `B` and `N` and shades with `normalize(T x + B y + N z)`.
//! The texel holds the `(x, y, z)` that gives the bumped normal in exactly that frame
//! (normalized, then `0.5 + 0.5 x` in linear 8-bit), so a viewer reproduces the normal at
//! every texel centre up to the 8-bit step. Gutter texels hold the normal of the point they
//! clamp to in the face.

use glam::{DVec2, DVec3};

use crate::mesh::Mesh;

use super::ViewerAtlas;

/// What a normal texture is baked from, besides the height field.
#[derive(Debug, Clone, Copy)]
pub struct NormalBake<'a> {
    /// Per vertex, the unit normal the export writes (and a viewer interpolates).
    pub normals: &'a [DVec3],
    /// The height's channel in the field's RGBA (2: the material plane's blue).
    pub channel: usize,
    /// World units of displacement per unit of height (the renderer's bump depth).
    pub depth: f64,
}

/// One face's tangent frame as a viewer builds it from the exported attributes.
#[derive(Debug, Clone, Copy)]
pub(super) struct FaceFrame {
    /// Per corner: unit normal, unit tangent, unit bitangent.
    corners: [[DVec3; 3]; 3],
    /// World position change per block texel along `x` and `y`.
    dp: [DVec3; 2],
    /// Their Gram matrix `(dx·dx, dx·dy, dy·dy)` and its determinant.
    gram: [f64; 4],
    /// The face's unit geometric normal.
    face_normal: DVec3,
}

/// Per face corner of a layout, the tangent a viewer is given: `xyz` the unit tangent along
/// `+u` made perpendicular to the corner's normal, `w` the handedness (see the module's text).
/// The two faces of a paired block share their diagonal's texels, so they take the same `+u`
/// direction (the sum of both faces' `dP/dx`): their frames then agree at the shared corners
/// and along the diagonal, and the texels there mean the same normal on both sides.
pub(super) fn layout_tangents(
    mesh: &Mesh,
    corner_texels: &[[[u32; 2]; 3]],
    face_blocks: &[[u32; 4]],
    normals: &[DVec3],
) -> Vec<[[f64; 4]; 3]> {
    let derivatives: Vec<([DVec3; 2], DVec3)> = (0..mesh.face_count())
        .map(|f| {
            let texels = corner_texels[f].map(|[x, y]| DVec2::new(f64::from(x), f64::from(y)));
            texel_derivatives(mesh.face_positions(f), texels)
        })
        .collect();
    let mut partner = vec![usize::MAX; mesh.face_count()];
    let mut first_in_block: std::collections::HashMap<[u32; 4], usize> = std::collections::HashMap::new();
    for (f, block) in face_blocks.iter().enumerate().take(mesh.face_count()) {
        if let Some(&g) = first_in_block.get(block) {
            partner[f] = g;
            partner[g] = f;
        } else {
            first_in_block.insert(*block, f);
        }
    }
    (0..mesh.face_count())
        .map(|f| {
            let ([dx, dy], n_f) = derivatives[f];
            let along = match partner.get(f) {
                Some(&g) if g != usize::MAX => dx + derivatives[g].0[0],
                _ => dx,
            };
            // +v runs down the image; the normal texture's +Y is up: B goes along -dP/dy.
            let w = cross_sign(n_f, dx, dy);
            mesh.faces()[f].map(|v| {
                let n = normals.get(v as usize).copied().unwrap_or(DVec3::Z);
                let t = perpendicular_unit(along, n);
                [t.x, t.y, t.z, w]
            })
        })
        .collect()
}

/// `+1` where `cross(n, dx)` points along `-dy` (or nothing decides), else `-1`.
fn cross_sign(n: DVec3, dx: DVec3, dy: DVec3) -> f64 {
    let s = n.cross(dx).dot(-dy);
    if s < 0.0 { -1.0 } else { 1.0 }
}

/// `v` made perpendicular to the unit `n` and normalized; an arbitrary perpendicular where
/// nothing of `v` is left.
fn perpendicular_unit(v: DVec3, n: DVec3) -> DVec3 {
    let t = v - n * n.dot(v);
    if t.length_squared() > 1e-24 * v.length_squared().max(1e-300) {
        return t.normalize();
    }
    n.any_orthonormal_vector()
}

/// The world position's derivatives per texel along `x` and `y` of a face mapped to
/// `texels`, and its unit geometric normal (`+Z` for a degenerate face).
fn texel_derivatives(p: [DVec3; 3], t: [DVec2; 3]) -> ([DVec3; 2], DVec3) {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (t[1] - t[0], t[2] - t[0]);
    let det = d1.perp_dot(d2);
    let n_f = e1.cross(e2).try_normalize().unwrap_or(DVec3::Z);
    if det.abs() < 1e-300 {
        return ([DVec3::ZERO; 2], n_f);
    }
    let dx = (e1 * d2.y - e2 * d1.y) / det;
    let dy = (e2 * d1.x - e1 * d2.x) / det;
    ([dx, dy], n_f)
}

impl FaceFrame {
    /// The frame of `face`, whose corners sit at block positions `t`, with its corners'
    /// `tangents` (from [`layout_tangents`]).
    pub(super) fn new(mesh: &Mesh, bake: &NormalBake<'_>, face: usize, t: [DVec2; 3], tangents: [[f64; 4]; 3]) -> Self {
        let vs = mesh.faces()[face].map(|v| v as usize);
        let normals = vs.map(|v| bake.normals.get(v).copied().unwrap_or(DVec3::Z));
        let (dp, face_normal) = texel_derivatives(mesh.face_positions(face), t);
        let corners = std::array::from_fn(|i| {
            let n = normals[i];
            let [x, y, z, w] = tangents[i];
            let tan = DVec3::new(x, y, z);
            let b = n.cross(tan).try_normalize().unwrap_or(DVec3::ZERO) * w;
            [n, tan, b]
        });
        let [a, c] = dp;
        let (aa, ac, cc) = (a.dot(a), a.dot(c), c.dot(c));
        Self { corners, dp, gram: [aa, ac, cc, aa * cc - ac * ac], face_normal }
    }

    /// The texel value at barycentric weights `w` (inside the face) where the height's
    /// gradient per block texel is `grad`: the bumped normal in the viewer's frame there,
    /// as linear 8-bit `0.5 + 0.5 x`.
    pub(super) fn texel(&self, w: [f64; 3], grad: DVec2, depth: f64) -> [u8; 4] {
        let mix = |k: usize| (0..3).map(|i| self.corners[i][k] * w[i]).sum::<DVec3>().try_normalize();
        let (Some(n), Some(t), Some(b)) = (mix(0), mix(1), mix(2)) else {
            return FLAT;
        };
        // The gradient in the face's plane: g_f · dP/dx = grad.x, g_f · dP/dy = grad.y.
        let [a, c] = self.dp;
        let [aa, ac, cc, gram] = self.gram;
        let g_f = if gram > 1e-300 {
            a * ((cc * grad.x - ac * grad.y) / gram) + c * ((aa * grad.y - ac * grad.x) / gram)
        } else {
            DVec3::ZERO
        };
        // The surface gradient perpendicular to n with the same derivatives along the face.
        let along = self.face_normal.dot(n);
        let g = if along.abs() > 1e-12 { g_f - self.face_normal * (g_f.dot(n) / along) } else { g_f };
        let Some(bumped) = (n - g * depth).try_normalize() else {
            return FLAT;
        };
        // Solve T x + B y + N z = bumped (Cramer's rule).
        let det = t.dot(b.cross(n));
        if det.abs() < 1e-12 {
            return FLAT;
        }
        let m = DVec3::new(bumped.dot(b.cross(n)), t.dot(bumped.cross(n)), t.dot(b.cross(bumped))) / det;
        let Some(m) = m.try_normalize() else { return FLAT };
        let q = |x: f64| crate::color::unit_to_byte(0.5 + 0.5 * x);
        [q(m.x), q(m.y), q(m.z), 255]
    }
}

/// The texel of an unbumped normal: `(0, 0, 1)`.
pub(super) const FLAT: [u8; 4] = [128, 128, 255, 255];

/// Clamps a block position into a face's triangle as the renderer does (`clamp_to_face`):
/// into `[0, r]²`, then along `(1, 1)` onto the diagonal from the side the face is not on
/// (`upper`: the partner's half, `x + y >= r`).
pub(super) fn clamp_to_face(p: DVec2, r: f64, upper: bool) -> DVec2 {
    let mut q = p.clamp(DVec2::ZERO, DVec2::splat(r));
    let s = q.x + q.y;
    if !upper && s > r {
        q -= DVec2::splat(0.5 * (s - r));
    } else if upper && s < r {
        q += DVec2::splat(0.5 * (r - s));
    }
    q
}

/// The height's gradient per block texel at block position `p` of a face (clamped into it
/// first): two central differences half a texel long with their ends clamped into the face,
/// solved for the gradient; zero where the face is too small for two independent ones (the
/// renderer's threshold). `height(q)` is the field at a point of the face.
pub(super) fn height_gradient(p: DVec2, r: f64, upper: bool, height: &dyn Fn(DVec2) -> f64) -> DVec2 {
    let c = |q: DVec2| clamp_to_face(q, r, upper);
    let p = c(p);
    let (a0, a1) = (c(p - DVec2::new(0.5, 0.0)), c(p + DVec2::new(0.5, 0.0)));
    let (b0, b1) = (c(p - DVec2::new(0.0, 0.5)), c(p + DVec2::new(0.0, 0.5)));
    let (da, db) = (a1 - a0, b1 - b0);
    let det = da.perp_dot(db);
    if det.abs() < 0.05 {
        return DVec2::ZERO;
    }
    let ha = height(a1) - height(a0);
    let hb = height(b1) - height(b0);
    DVec2::new(ha * db.y - hb * da.y, hb * da.x - ha * db.x) / det
}

impl ViewerAtlas {
    /// Per face and corner, the `TANGENT` a viewer needs for this atlas's normal texture
    /// (see the module's text), with `normals` per vertex.
    pub fn corner_tangents(&self, mesh: &Mesh, normals: &[DVec3]) -> Vec<[[f64; 4]; 3]> {
        layout_tangents(mesh, &self.corner_texels, &self.face_blocks, normals)
    }
}
