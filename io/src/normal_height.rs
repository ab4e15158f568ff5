//! The height channel from an imported tangent-space normal texture (`io/docs/export.md`,
//! "Normal textures as height").
//!
//! At every lattice point of a face whose material has a normal texture, the texel (linear
//! data, box-filtered as the base color is) gives a normal in the frame the file's `NORMAL` and
//! `TANGENT` make (interpolated, `B = sign · normalize(N × T)`, as viewers build it). The
//! height whose bumps give that normal has, by the viewport's rule `n = normalize(N − depth ·
//! ∇h)` (`meshcolors::layers::bump_depth`), the surface gradient `∇h = (N − n / (n · N)) /
//! depth` projected onto the tangent plane. The heights are then the least-squares fit of
//! those gradients along every lattice segment (`h_j − h_i ≈ ½ (∇h_i + ∇h_j) · (p_j − p_i)`),
//! screened towards the neutral 0.5 over [`SCREEN_LENGTH_OF_RADIUS`] of the scene's radius so
//! that the system is definite and a normal map's drift does not pile up: a screened Poisson
//! equation, solved with conjugate gradients preconditioned by an aggregation multigrid
//! (`multigrid`). Faces without a normal
//! texture contribute gradient 0 (flat). Heights outside [0, 1] are clamped and counted.

use std::collections::HashMap;

use meshcolors::lattice::lattice_points;
use meshcolors::{DVec3, LatticeRef, LinearRgba, MeshColors, Rgba16, SampleKey};

use crate::bake::{subsamples, texel_extent, texture_at};
use crate::error::IoError;
use crate::imported_mesh::ImportedMesh;
use crate::multigrid::{Multigrid, SymmetricMatrix};

/// The screening length, as a fraction of the scene's radius (half its bounding box's
/// diagonal): height features much wider than it are flattened towards 0.5, narrower ones
/// are kept (a feature of wavenumber `k` keeps `1 / (1 + 1 / (k ℓ)²)` of its amplitude).
pub const SCREEN_LENGTH_OF_RADIUS: f64 = 4.0;

/// Most conjugate-gradient iterations.
const MAX_ITERATIONS: usize = 20_000;

/// The solve stops when the residual's norm is this fraction of the right-hand side's.
const TOLERANCE: f64 = 1e-7;

/// What turning a normal texture into height did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeightReport {
    /// Stored samples solved for.
    pub samples: usize,
    /// Lattice segments fitted.
    pub segments: usize,
    /// Conjugate-gradient iterations taken.
    pub iterations: usize,
    /// The final residual's norm over the right-hand side's.
    pub relative_residual: f64,
    /// Samples whose height fell outside [0, 1] and was clamped.
    pub clamped: usize,
}

/// The height channel (a gray, alpha 1) with `colors`'s resolutions from `source`'s normal
/// textures at bump depth `depth` (world units per unit of height); `None` when no face's
/// material has one.
pub(crate) fn height_from_normals(
    source: &ImportedMesh,
    colors: &MeshColors<Rgba16>,
    depth: f64,
) -> Result<Option<(MeshColors<Rgba16>, HeightReport)>, IoError> {
    let normal_of = |f: usize| {
        let pbr = source.face_materials.as_ref()?.get(f)?.pbr?;
        let texture = source.textures.get(pbr.normal_texture? as usize)?;
        Some((texture, pbr.normal_scale, source.corner_uvs.as_ref()?.get(f)?, source.corner_frames.as_ref()?.get(f)?))
    };
    let mesh = colors.mesh().clone();
    if !(0..mesh.face_count()).any(|f| normal_of(f).is_some()) {
        return Ok(None);
    }
    if !(depth > 0.0 && depth.is_finite()) {
        return Err(IoError::Malformed { format: "normal texture", detail: format!("a bump depth of {depth}") });
    }
    let (lo, hi) = mesh.bounding_box();
    let screen = SCREEN_LENGTH_OF_RADIUS * (hi - lo).length() * 0.5;
    // Unknowns: vertices first, then the other stored samples as met.
    let mut index: HashMap<SampleKey, usize> = HashMap::new();
    let mut keys: Vec<SampleKey> = (0..mesh.vertex_count()).map(|v| SampleKey::Vertex(v as u32)).collect();
    // The normal equations' off-diagonal entries: -1 per segment.
    let mut segments: Vec<(u32, u32, f64)> = Vec::new();
    let mut length_sum = vec![0.0f64; keys.len()];
    let mut degree = vec![0u32; keys.len()];
    let mut b = vec![0.0f64; keys.len()];
    let mut points: Vec<Option<(usize, DVec3, DVec3)>> = Vec::new();
    let positions = mesh.positions();
    for (f, corners) in mesh.faces().iter().enumerate() {
        let r = colors.face_resolution(f).segments();
        let rf = f64::from(r);
        let corner = corners.map(|v| positions[v as usize]);
        let normal = normal_of(f);
        let lookups = normal.map_or(1, |(tex, _, uv, _)| subsamples(texel_extent(tex, uv), r));
        let side = r as usize + 1;
        points.clear();
        points.resize(side * side, None);
        for (a, bb) in lattice_points(r) {
            let key = match colors.lattice_ref(f, a, bb)? {
                LatticeRef::Stored(key) => key,
                LatticeRef::Interpolated { .. } => continue,
            };
            let i = match key {
                SampleKey::Vertex(v) => v as usize,
                _ => *index.entry(key).or_insert_with(|| {
                    keys.push(key);
                    length_sum.push(0.0);
                    degree.push(0);
                    b.push(0.0);
                    keys.len() - 1
                }),
            };
            let w = [1.0 - f64::from(a + bb) / rf, f64::from(a) / rf, f64::from(bb) / rf];
            let p = corner[0] * w[0] + corner[1] * w[1] + corner[2] * w[2];
            let gradient = normal.map_or(DVec3::ZERO, |(tex, scale, uv, frames)| {
                let texel = texture_at(tex, uv, w, rf, lookups);
                let n = (0..3).fold(DVec3::ZERO, |s, c| s + frames[c].normal * w[c]).normalize_or(DVec3::Z);
                let t = (0..3).fold(DVec3::ZERO, |s, c| s + frames[c].tangent * w[c]);
                let t = t.normalize_or(n.any_orthonormal_vector());
                let sign = if (0..3).map(|c| frames[c].sign * w[c]).sum::<f64>() < 0.0 { -1.0 } else { 1.0 };
                let bitangent = sign * n.cross(t).normalize_or(n.cross(n.any_orthonormal_vector()));
                let x = (2.0 * texel.0[0] - 1.0) * scale;
                let y = (2.0 * texel.0[1] - 1.0) * scale;
                let z = 2.0 * texel.0[2] - 1.0;
                let shown = (t * x + bitangent * y + n * z).normalize_or(n);
                // Normals at or past the horizon are read as steep as 1:20.
                let g = (n - shown / shown.dot(n).max(0.05)) / depth;
                g - n * g.dot(n)
            });
            if !gradient.is_finite() {
                return Err(IoError::Malformed {
                    format: "normal texture",
                    detail: format!("a non-finite normal on face {f}"),
                });
            }
            points[a as usize * side + bb as usize] = Some((i, p, gradient));
        }
        let at = |a: u32, bb: u32| points[a as usize * side + bb as usize];
        for (a, bb) in lattice_points(r) {
            let mut neighbours = vec![(a + 1, bb), (a, bb + 1)];
            if bb > 0 {
                neighbours.push((a + 1, bb - 1));
            }
            for (na, nb) in neighbours {
                if na + nb > r {
                    continue;
                }
                let (Some((i, p, gi)), Some((j, q, gj))) = (at(a, bb), at(na, nb)) else { continue };
                let d = 0.5 * (gi + gj).dot(q - p);
                let len = (q - p).length();
                #[expect(clippy::cast_possible_truncation, reason = "sample count < u32::MAX")]
                segments.push((i as u32, j as u32, -1.0));
                // Minimising (h_j − h_i − d)²: the normal equations' right-hand side.
                b[i] -= d;
                b[j] += d;
                for k in [i, j] {
                    length_sum[k] += len;
                    degree[k] += 1;
                }
            }
        }
    }
    let n = keys.len();
    // The screening weight per sample: (its mean segment length / the screening length)².
    let screening: Vec<f64> = (0..n)
        .map(|i| if degree[i] == 0 { 1.0 } else { (length_sum[i] / f64::from(degree[i]) / screen).powi(2) })
        .collect();
    let diagonal: Vec<f64> = (0..n).map(|i| f64::from(degree[i]) + screening[i]).collect();
    for i in 0..n {
        b[i] += screening[i] * 0.5;
    }
    let segment_count = segments.len();
    let multigrid = Multigrid::new(SymmetricMatrix { diagonal, entries: segments });
    let (h, iterations, relative_residual) = conjugate_gradients(
        &|x, y| multigrid.matrix().apply(x, y),
        &|r, z| multigrid.precondition(r, z),
        &b,
        vec![0.5; n],
    );
    let mut height = colors.clone();
    let mut clamped = 0;
    for (key, h) in keys.iter().zip(h) {
        let c = h.clamp(0.0, 1.0);
        clamped += usize::from((c - h).abs() > 1e-9);
        height.set(*key, LinearRgba::new(c, c, c, 1.0))?;
    }
    let report = HeightReport { samples: n, segments: segment_count, iterations, relative_residual, clamped };
    Ok(Some((height, report)))
}

/// Solves `A x = b` (`apply` computes `A x`; `A` symmetric positive definite) from `x`, with
/// the symmetric preconditioner `precondition` (`z ≈ A⁻¹ r`); returns `x`, the iterations and
/// the final relative residual.
fn conjugate_gradients(
    apply: &dyn Fn(&[f64], &mut [f64]),
    precondition: &dyn Fn(&[f64], &mut [f64]),
    b: &[f64],
    mut x: Vec<f64>,
) -> (Vec<f64>, usize, f64) {
    let n = b.len();
    let dot = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
    let b_norm = dot(b, b).sqrt().max(f64::MIN_POSITIVE);
    let mut ax = vec![0.0; n];
    apply(&x, &mut ax);
    let mut r: Vec<f64> = b.iter().zip(&ax).map(|(b, a)| b - a).collect();
    let mut z = vec![0.0; n];
    precondition(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut ap = vec![0.0; n];
    for iteration in 0..MAX_ITERATIONS {
        let residual = dot(&r, &r).sqrt() / b_norm;
        if residual <= TOLERANCE {
            return (x, iteration, residual);
        }
        apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if pap <= 0.0 || !pap.is_finite() {
            return (x, iteration, residual);
        }
        let alpha = rz / pap;
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        precondition(&r, &mut z);
        let rz_next = dot(&r, &z);
        let beta = rz_next / rz;
        rz = rz_next;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    let residual = dot(&r, &r).sqrt() / b_norm;
    (x, MAX_ITERATIONS, residual)
}
