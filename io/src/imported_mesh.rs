//! [`ImportedMesh`]: what an importer read, before it becomes a [`meshcolors::Mesh`].

use meshcolors::{DVec3, LinearRgba, Mesh};

use crate::error::IoError;

/// Geometry and optional per-vertex attributes read from a file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImportedMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Per-vertex normals, when the file has them.
    pub normals: Option<Vec<DVec3>>,
    /// Per-vertex colors in linear light, when the file has them.
    pub colors: Option<Vec<LinearRgba>>,
    /// Triangles (polygons are fan-triangulated).
    pub faces: Vec<[u32; 3]>,
    /// Texture coordinates per face corner (for baking a texture), when every face has them.
    pub corner_uvs: Option<Vec<[[f64; 2]; 3]>>,
    /// The tangent frame per face corner, as the file's vertices had it before welding (for
    /// turning a normal texture into height), when some face's material has a normal texture;
    /// faces without one hold zeros.
    pub corner_frames: Option<Vec<[CornerFrame; 3]>>,
    /// Base-color textures the file uses (for baking).
    pub textures: Vec<Texture>,
    /// Per face: its material's base color factor (linear) and texture index into
    /// `textures`, when the file has materials.
    pub face_materials: Option<Vec<FaceMaterial>>,
    /// What the reader skipped and why (a missing material file or texture, an attribute
    /// the file never defines): the mesh loads, the user is told.
    pub warnings: Vec<String>,
}

/// A face's material: its base color, and its glTF metallic-roughness channels where the file
/// has them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceMaterial {
    /// Base color factor, linear (multiplies the texture).
    pub factor: LinearRgba,
    /// Index into [`ImportedMesh::textures`], if textured.
    pub texture: Option<u32>,
    /// Roughness, metallic and emission (glTF materials only).
    pub pbr: Option<FacePbr>,
}

/// A face's glTF metallic-roughness channels beyond the base color, for baking into the
/// material channels (textures through the same texture coordinates as the base color's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacePbr {
    /// `[roughness, metallic]` factors (multiply the texture's green and blue).
    pub factors: [f64; 2],
    /// Index into [`ImportedMesh::textures`] of the `metallicRoughnessTexture` (decoded as
    /// linear data).
    pub metallic_roughness: Option<u32>,
    /// Emissive factor, linear (multiplies the texture).
    pub emissive: [f64; 3],
    /// Index into [`ImportedMesh::textures`] of the `emissiveTexture` (sRGB decoded).
    pub emissive_texture: Option<u32>,
    /// Index into [`ImportedMesh::textures`] of the tangent-space `normalTexture` (decoded as
    /// linear data), through the same texture coordinates.
    pub normal_texture: Option<u32>,
    /// The normal texture's `scale` (multiplies its x and y).
    pub normal_scale: f64,
}

/// A face corner's tangent frame (world space): the vertex normal, the tangent and the
/// bitangent's sign, glTF's `NORMAL` and `TANGENT` (`B = sign · N × T`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CornerFrame {
    /// Unit normal.
    pub normal: DVec3,
    /// Unit tangent (along +u).
    pub tangent: DVec3,
    /// +1 or −1.
    pub sign: f64,
}

impl FacePbr {
    /// glTF's defaults: fully rough, fully metallic (the factors of a material without
    /// textures), no emission.
    pub const GLTF_DEFAULT: Self = Self {
        factors: [1.0, 1.0],
        metallic_roughness: None,
        emissive: [0.0; 3],
        emissive_texture: None,
        normal_texture: None,
        normal_scale: 1.0,
    };
}

/// An RGBA texture in linear light, rows top to bottom, for baking into mesh colors.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Linear RGBA texels, row-major.
    pub texels: Vec<LinearRgba>,
    /// How coordinates outside [0, 1] wrap, in u and v.
    pub wrap: [Wrap; 2],
}

/// Texture coordinate wrapping (glTF sampler `wrapS`/`wrapT`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrap {
    /// Repeat (the glTF default).
    Repeat,
    /// Clamp to the edge texel.
    Clamp,
    /// Mirrored repeat.
    Mirror,
}

impl Texture {
    /// Bilinear lookup at `uv` (glTF convention: `(0, 0)` is the first texel's corner of
    /// the first row), with the texture's wrap modes.
    pub fn sample(&self, uv: [f64; 2]) -> LinearRgba {
        let size = [self.width, self.height];
        let mut idx = [[0usize; 2]; 2];
        let mut frac = [0.0; 2];
        for axis in 0..2 {
            let n = i64::from(size[axis]);
            let x = uv[axis] * f64::from(size[axis]) - 0.5;
            let x = if x.is_finite() { x.clamp(-1e9, 1e9) } else { 0.0 };
            let x0 = x.floor();
            frac[axis] = x - x0;
            #[expect(clippy::cast_possible_truncation, reason = "clamped to +-1e9")]
            let x0 = x0 as i64;
            for (k, i) in [x0, x0 + 1].into_iter().enumerate() {
                let wrapped = match self.wrap[axis] {
                    Wrap::Repeat => i.rem_euclid(n),
                    Wrap::Clamp => i.clamp(0, n - 1),
                    Wrap::Mirror => {
                        let m = i.rem_euclid(2 * n);
                        if m < n { m } else { 2 * n - 1 - m }
                    }
                };
                #[expect(clippy::cast_sign_loss, clippy::cast_possible_truncation, reason = "wrapped into 0..n")]
                {
                    idx[axis][k] = wrapped as usize;
                }
            }
        }
        let w = self.width as usize;
        let t = |x: usize, y: usize| self.texels[y * w + x];
        let top = t(idx[0][0], idx[1][0]).lerp(t(idx[0][1], idx[1][0]), frac[0]);
        let bottom = t(idx[0][0], idx[1][1]).lerp(t(idx[0][1], idx[1][1]), frac[0]);
        top.lerp(bottom, frac[1])
    }
}

impl ImportedMesh {
    /// Checks that every face's vertex indices exist and that the per-vertex and per-face
    /// attributes have the right lengths (before [`Self::weld`], which relies on it).
    pub fn check_indices(&self) -> Result<(), IoError> {
        let n = self.positions.len();
        if let Some((f, v)) =
            self.faces.iter().enumerate().find_map(|(f, t)| t.iter().find(|&&v| v as usize >= n).map(|v| (f, *v)))
        {
            return Err(IoError::Malformed {
                format: "mesh",
                detail: format!("face {f} refers to vertex {v}, but there are {n} vertices"),
            });
        }
        let bad = |what: &str, len: usize, want: usize| IoError::Malformed {
            format: "mesh",
            detail: format!("{len} {what} for {want} elements"),
        };
        if let Some(x) = &self.normals
            && x.len() != n
        {
            return Err(bad("normals", x.len(), n));
        }
        if let Some(x) = &self.colors
            && x.len() != n
        {
            return Err(bad("vertex colors", x.len(), n));
        }
        if let Some(x) = &self.corner_uvs
            && x.len() != self.faces.len()
        {
            return Err(bad("UV triples", x.len(), self.faces.len()));
        }
        if let Some(x) = &self.face_materials
            && x.len() != self.faces.len()
        {
            return Err(bad("face materials", x.len(), self.faces.len()));
        }
        if let Some(x) = &self.corner_frames
            && x.len() != self.faces.len()
        {
            return Err(bad("corner frames", x.len(), self.faces.len()));
        }
        Ok(())
    }

    /// Merges vertices at exactly the same position (after transforms), so that faces split
    /// along UV seams share their vertices and edges again. Normals and colors of merged
    /// vertices are averaged. Returns how many vertices were merged away.
    pub fn weld(&mut self) -> usize {
        use std::collections::HashMap;
        let mut index: HashMap<[u64; 3], u32> = HashMap::new();
        let mut remap = Vec::with_capacity(self.positions.len());
        let mut positions = Vec::new();
        let mut counts: Vec<f64> = Vec::new();
        let mut normals = self.normals.as_ref().map(|_| Vec::new());
        let mut colors = self.colors.as_ref().map(|_| Vec::new());
        for (i, p) in self.positions.iter().enumerate() {
            // +0.0 and -0.0 weld; NaN never equals, and is rejected later by Mesh::new.
            let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f64::to_bits);
            let next = u32::try_from(positions.len()).unwrap_or(u32::MAX);
            let j = *index.entry(key).or_insert(next);
            if j == next {
                positions.push(*p);
                counts.push(0.0);
                if let Some(out) = &mut normals {
                    out.push(DVec3::ZERO);
                }
                if let Some(out) = &mut colors {
                    out.push(LinearRgba::ZERO);
                }
            }
            counts[j as usize] += 1.0;
            if let (Some(out), Some(src)) = (&mut normals, &self.normals) {
                out[j as usize] += src[i];
            }
            if let (Some(out), Some(src)) = (&mut colors, &self.colors) {
                out[j as usize] += src[i];
            }
            remap.push(j);
        }
        let merged = self.positions.len() - positions.len();
        if let Some(c) = &mut colors {
            for (c, n) in c.iter_mut().zip(&counts) {
                *c = *c * (1.0 / n);
            }
        }
        self.positions = positions;
        self.normals = normals.map(|n| n.into_iter().map(|v: DVec3| v.try_normalize().unwrap_or(DVec3::Z)).collect());
        self.colors = colors;
        for f in &mut self.faces {
            *f = f.map(|v| remap[v as usize]);
        }
        merged
    }

    /// Drops triangles that repeat a vertex (degenerate in topology; zero-area triangles with
    /// distinct vertices are kept) and returns how many were dropped.
    pub fn drop_repeated_vertex_faces(&mut self) -> usize {
        let before = self.faces.len();
        let keep: Vec<bool> = self.faces.iter().map(|f| f[0] != f[1] && f[1] != f[2] && f[0] != f[2]).collect();
        let mut k = keep.iter();
        self.faces.retain(|_| *k.next().unwrap_or(&true));
        if let Some(uvs) = &mut self.corner_uvs {
            let mut k = keep.iter();
            uvs.retain(|_| *k.next().unwrap_or(&true));
        }
        if let Some(m) = &mut self.face_materials {
            let mut k = keep.iter();
            m.retain(|_| *k.next().unwrap_or(&true));
        }
        if let Some(m) = &mut self.corner_frames {
            let mut k = keep.iter();
            m.retain(|_| *k.next().unwrap_or(&true));
        }
        before - self.faces.len()
    }

    /// The validated mesh (positions, normals, faces).
    pub fn to_mesh(&self) -> Result<Mesh, IoError> {
        Ok(Mesh::with_normals(self.positions.clone(), self.normals.clone(), self.faces.clone())?)
    }
}
