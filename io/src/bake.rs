//! Baking an imported mesh's existing color (vertex colors, material factors, a base-color
//! texture through its UVs) into mesh colors.
//!
//! Every face's lattice point `(a, b)` gets the color of the source surface at its
//! barycentric weights `(1 - (a+b)/R, a/R, b/R)`: the product of the interpolated vertex
//! color, the face's material factor and the texture at the interpolated UV. Where a
//! lattice segment spans more than 1.5 texels, the texture is box-averaged over the lattice
//! cell (`n × n` sub-samples, `n = ceil(texels per segment)`, at most 8) so that the bake
//! is the texture's low-pass at the mesh colors' resolution, not a point sample of it.
//! Samples shared by several faces (vertices, edges) take the mean of what each face's
//! source says: across a UV seam the two sides of the texture are averaged.

use meshcolors::lattice::lattice_points;
use meshcolors::{LatticeRef, LinearRgba, MeshColors, Rgba16, SampleKey};

use crate::error::IoError;
use crate::imported_mesh::{ImportedMesh, Texture};

/// Most sub-samples per axis of the texture box filter.
const MAX_SUBSAMPLES: u32 = 8;

/// What the bake did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct BakeReport {
    /// Faces whose color came from a texture.
    pub textured_faces: usize,
    /// Texture lookups made.
    pub texture_lookups: u64,
}

/// Texels a face's longest UV edge spans in its texture, or `None` if it has no texture.
pub fn face_texel_extent(source: &ImportedMesh, face: usize) -> Option<f64> {
    let material = source.face_materials.as_ref()?.get(face)?;
    let texture = source.textures.get(material.texture? as usize)?;
    let uv = source.corner_uvs.as_ref()?.get(face)?;
    let (w, h) = (f64::from(texture.width), f64::from(texture.height));
    let len = |p: [f64; 2], q: [f64; 2]| ((p[0] - q[0]) * w).hypot((p[1] - q[1]) * h);
    let extent = len(uv[0], uv[1]).max(len(uv[1], uv[2])).max(len(uv[2], uv[0]));
    extent.is_finite().then_some(extent)
}

/// Fills `colors` (whose mesh has `source`'s faces, in order) from `source`'s vertex
/// colors, materials and textures. Faces without any color source get `fallback`.
pub fn bake(
    source: &ImportedMesh,
    colors: &mut MeshColors<Rgba16>,
    fallback: LinearRgba,
) -> Result<BakeReport, IoError> {
    let mesh = colors.mesh().clone();
    if mesh.face_count() != source.faces.len() {
        return Err(IoError::Malformed {
            format: "bake",
            detail: format!("{} faces to bake into a mesh of {}", source.faces.len(), mesh.face_count()),
        });
    }
    let mut report = BakeReport::default();
    let mut sums: std::collections::HashMap<SampleKey, ([f64; 4], u32)> = std::collections::HashMap::new();
    let mut vertex_sums = vec![([0.0f64; 4], 0u32); mesh.vertex_count()];
    for (f, face) in mesh.faces().iter().enumerate() {
        let r = colors.face_resolution(f).segments();
        let material = source.face_materials.as_ref().and_then(|m| m.get(f)).copied();
        let factor = material.map_or(LinearRgba::new(1.0, 1.0, 1.0, 1.0), |m| m.factor);
        let texture = material
            .and_then(|m| m.texture)
            .and_then(|t| source.textures.get(t as usize))
            .zip(source.corner_uvs.as_ref().and_then(|uvs| uvs.get(f)));
        let vertex_colors = source.colors.as_ref().map(|c| face.map(|v| c[v as usize]));
        if texture.is_some() {
            report.textured_faces += 1;
        }
        let subsamples = subsamples(source, f, r);
        let rf = f64::from(r);
        for (a, b) in lattice_points(r) {
            let color = if texture.is_none() && vertex_colors.is_none() && material.is_none() {
                fallback
            } else {
                let w = [1.0 - f64::from(a + b) / rf, f64::from(a) / rf, f64::from(b) / rf];
                let mut c = factor;
                if let Some(vc) = vertex_colors {
                    c = mul(c, weighted(&vc, w));
                }
                if let Some((tex, uv)) = texture {
                    report.texture_lookups += u64::from(subsamples * subsamples);
                    c = mul(c, texture_at(tex, uv, w, rf, subsamples));
                }
                c
            };
            if !color.is_finite() {
                return Err(IoError::Malformed { format: "bake", detail: format!("a non-finite color on face {f}") });
            }
            let key = match colors.lattice_ref(f, a, b)? {
                LatticeRef::Stored(key) => key,
                LatticeRef::Interpolated { .. } => continue,
            };
            let slot = match key {
                SampleKey::Vertex(v) => &mut vertex_sums[v as usize],
                _ => sums.entry(key).or_insert(([0.0; 4], 0)),
            };
            for k in 0..4 {
                slot.0[k] += color.0[k];
            }
            slot.1 += 1;
        }
    }
    #[expect(clippy::cast_possible_truncation, reason = "vertex count < u32::MAX")]
    let vertex_keys = vertex_sums.into_iter().enumerate().map(|(v, s)| (SampleKey::Vertex(v as u32), s));
    for (key, (sum, n)) in vertex_keys.chain(sums) {
        if n > 0 {
            let n = f64::from(n);
            colors.set(key, LinearRgba(sum.map(|x| x / n)))?;
        }
    }
    Ok(report)
}

/// How many subsamples per lattice step (squared) a face's texture lookups take: enough that
/// every texel under the face is seen (its texel extent over `r` segments), 1 to
/// [`MAX_SUBSAMPLES`].
fn subsamples(source: &ImportedMesh, f: usize, r: u32) -> u32 {
    face_texel_extent(source, f).map_or(1, |texels| {
        let per_segment = texels / f64::from(r);
        if per_segment > 1.5 {
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "clamped to 1..=8")]
            let n = per_segment.ceil().clamp(1.0, f64::from(MAX_SUBSAMPLES)) as u32;
            n
        } else {
            1
        }
    })
}

/// The texture at the lattice point of barycentric weights `w` (a face of `rf` segments with
/// corner coordinates `uv`): one lookup, or the mean of `n × n` over the lattice cell around
/// the point.
fn texture_at(tex: &Texture, uv: &[[f64; 2]; 3], w: [f64; 3], rf: f64, subsamples: u32) -> LinearRgba {
    if subsamples == 1 {
        return tex.sample(interp_uv(uv, w));
    }
    let n = f64::from(subsamples);
    let mut acc = [0.0; 4];
    for i in 0..subsamples {
        for j in 0..subsamples {
            // Offsets over the lattice cell around the point, in lattice steps.
            let da = (f64::from(i) + 0.5) / n - 0.5;
            let db = (f64::from(j) + 0.5) / n - 0.5;
            let ws = clamp_bary([w[0] - (da + db) / rf, w[1] + da / rf, w[2] + db / rf]);
            let s = tex.sample(interp_uv(uv, ws));
            for (a, x) in acc.iter_mut().zip(s.0) {
                *a += x;
            }
        }
    }
    LinearRgba(acc.map(|x| x / (n * n)))
}

fn mul(a: LinearRgba, b: LinearRgba) -> LinearRgba {
    LinearRgba([a.0[0] * b.0[0], a.0[1] * b.0[1], a.0[2] * b.0[2], a.0[3] * b.0[3]])
}

fn weighted(c: &[LinearRgba; 3], w: [f64; 3]) -> LinearRgba {
    LinearRgba(std::array::from_fn(|k| w[0] * c[0].0[k] + w[1] * c[1].0[k] + w[2] * c[2].0[k]))
}

fn interp_uv(uv: &[[f64; 2]; 3], w: [f64; 3]) -> [f64; 2] {
    std::array::from_fn(|k| w[0] * uv[0][k] + w[1] * uv[1][k] + w[2] * uv[2][k])
}

/// Barycentric weights moved onto the triangle (negative weights dropped, renormalised), so
/// that sub-samples near an edge read this face's part of the texture.
fn clamp_bary(w: [f64; 3]) -> [f64; 3] {
    let c = w.map(|x| x.max(0.0));
    let s = c[0] + c[1] + c[2];
    if s > 0.0 { c.map(|x| x / s) } else { [1.0 / 3.0; 3] }
}
