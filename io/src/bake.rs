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

/// Texels a face's longest UV edge spans in its base-color texture, or `None` if it has none.
pub fn face_texel_extent(source: &ImportedMesh, face: usize) -> Option<f64> {
    let material = source.face_materials.as_ref()?.get(face)?;
    let texture = source.textures.get(material.texture? as usize)?;
    texel_extent(texture, source.corner_uvs.as_ref()?.get(face)?)
}

/// Fills `colors` (whose mesh has `source`'s faces, in order) from `source`'s vertex
/// colors, materials and textures. Faces without any color source get `fallback`.
pub fn bake(
    source: &ImportedMesh,
    colors: &mut MeshColors<Rgba16>,
    fallback: LinearRgba,
) -> Result<BakeReport, IoError> {
    let material = |f: usize| source.face_materials.as_ref().and_then(|m| m.get(f)).map(|m| (m.factor, m.texture));
    bake_with(source, colors, fallback, &material, true)
}

/// The glTF metallic-roughness channels of an import, baked as mesh colors with the
/// document's resolutions.
#[derive(Debug, Clone)]
pub struct ImportedChannels {
    /// Green roughness, blue metallic (glTF's layout; red and alpha 1).
    pub metallic_roughness: MeshColors<Rgba16>,
    /// The emitted color, linear (alpha 1).
    pub emissive: MeshColors<Rgba16>,
    /// The height whose bumps give the file's normal texture (a gray, alpha 1), where a
    /// material has one, and how its solve went.
    pub height: Option<(MeshColors<Rgba16>, crate::normal_height::HeightReport)>,
}

/// Bakes `source`'s glTF metallic-roughness channels (factor times texture through the face's
/// texture coordinates, as [`bake`] does the base color) into mesh colors with the resolutions
/// of `colors`; `None` when no face's material has more than a base color (a
/// metallic-roughness, emissive or normal texture, or an emission). Faces without such a
/// material take glTF's defaults (fully rough, fully metallic, no emission). A normal texture
/// becomes the height channel at the viewport's bump depth
/// ([`meshcolors::layers::bump_depth`]; `crate::normal_height`).
pub fn bake_channels(
    source: &ImportedMesh,
    colors: &MeshColors<Rgba16>,
) -> Result<Option<(ImportedChannels, BakeReport)>, IoError> {
    let pbr = |f: usize| source.face_materials.as_ref().and_then(|m| m.get(f)).and_then(|m| m.pbr);
    let faces = source.faces.len();
    let more_than_base = (0..faces).any(|f| {
        pbr(f).is_some_and(|p| {
            p.metallic_roughness.is_some()
                || p.emissive_texture.is_some()
                || p.emissive != [0.0; 3]
                || p.normal_texture.is_some()
        })
    });
    if !more_than_base {
        return Ok(None);
    }
    let defaults = crate::imported_mesh::FacePbr::GLTF_DEFAULT;
    let mut metallic_roughness = colors.clone();
    let [r, m] = defaults.factors;
    let mr = |f: usize| {
        let p = pbr(f).unwrap_or(defaults);
        Some((LinearRgba::new(1.0, p.factors[0], p.factors[1], 1.0), p.metallic_roughness))
    };
    let mut report = bake_with(source, &mut metallic_roughness, LinearRgba::new(1.0, r, m, 1.0), &mr, false)?;
    let mut emissive = colors.clone();
    let e = |f: usize| {
        let p = pbr(f).unwrap_or(defaults);
        Some((LinearRgba::new(p.emissive[0], p.emissive[1], p.emissive[2], 1.0), p.emissive_texture))
    };
    let more = bake_with(source, &mut emissive, LinearRgba::new(0.0, 0.0, 0.0, 1.0), &e, false)?;
    report.textured_faces += more.textured_faces;
    report.texture_lookups += more.texture_lookups;
    let height =
        crate::normal_height::height_from_normals(source, colors, meshcolors::layers::bump_depth(colors.mesh()))?;
    Ok(Some((ImportedChannels { metallic_roughness, emissive, height }, report)))
}

/// What [`bake`] does, each face's source being `face(f)`: a factor and optionally a texture
/// (through the face's texture coordinates), times the vertex colors where
/// `use_vertex_colors`; faces with nothing of these get `fallback`.
fn bake_with(
    source: &ImportedMesh,
    colors: &mut MeshColors<Rgba16>,
    fallback: LinearRgba,
    face: &dyn Fn(usize) -> Option<(LinearRgba, Option<u32>)>,
    use_vertex_colors: bool,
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
    for (f, corners) in mesh.faces().iter().enumerate() {
        let r = colors.face_resolution(f).segments();
        let material = face(f);
        let factor = material.map_or(LinearRgba::new(1.0, 1.0, 1.0, 1.0), |m| m.0);
        let texture = material
            .and_then(|m| m.1)
            .and_then(|t| source.textures.get(t as usize))
            .zip(source.corner_uvs.as_ref().and_then(|uvs| uvs.get(f)));
        let vertex_colors =
            source.colors.as_ref().filter(|_| use_vertex_colors).map(|c| corners.map(|v| c[v as usize]));
        if texture.is_some() {
            report.textured_faces += 1;
        }
        let subsamples = texture.map_or(1, |(tex, uv)| subsamples(texel_extent(tex, uv), r));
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

/// Texels the longest of a face's UV edges spans in `texture` (`None` if not finite).
pub(crate) fn texel_extent(texture: &Texture, uv: &[[f64; 2]; 3]) -> Option<f64> {
    let (w, h) = (f64::from(texture.width), f64::from(texture.height));
    let len = |p: [f64; 2], q: [f64; 2]| ((p[0] - q[0]) * w).hypot((p[1] - q[1]) * h);
    let extent = len(uv[0], uv[1]).max(len(uv[1], uv[2])).max(len(uv[2], uv[0]));
    extent.is_finite().then_some(extent)
}

/// How many subsamples per lattice step (squared) a face's texture lookups take: enough that
/// every texel under the face is seen (its texel extent over `r` segments), 1 to
/// [`MAX_SUBSAMPLES`].
pub(crate) fn subsamples(extent: Option<f64>, r: u32) -> u32 {
    extent.map_or(1, |texels| {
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
pub(crate) fn texture_at(tex: &Texture, uv: &[[f64; 2]; 3], w: [f64; 3], rf: f64, subsamples: u32) -> LinearRgba {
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
