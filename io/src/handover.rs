//! A document as flat arrays, for handing it between two instances of the wasm module (the
//! browser's import Web Worker and its page): each array becomes one typed array that
//! `postMessage` transfers without copying, and nothing is encoded or checksummed on either
//! side. Reading it back checks everything a file would be checked for (lengths, indices,
//! resolutions, the sample count), so a damaged hand-over is an error, never a panic.
//!
//! Order: positions and normals `x, y, z` per vertex; faces three vertex indices each
//! (counter-clockwise); one `log2 R` per face; samples `r, g, b, a` (the [`Rgba16`] words) in
//! document order: the vertex samples, then each edge's, then each face's interior.

use std::sync::Arc;

use meshcolors::{DVec3, LinearRgba, Mesh, MeshColors, Resolution, Rgba16};

use crate::IoError;
use crate::project::Project;

/// A [`Project`] as flat arrays (see the module's documentation for their order).
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectParts {
    /// Vertex positions, three per vertex.
    pub positions: Vec<f64>,
    /// Vertex normals as the file gave them, three per vertex.
    pub normals: Option<Vec<f64>>,
    /// Triangles, three vertex indices each.
    pub faces: Vec<u32>,
    /// Each face's resolution as `log2 R`.
    pub resolutions: Vec<u8>,
    /// The stored samples' 16-bit words, four per sample, in document order.
    pub samples: Vec<u16>,
    /// The document's name.
    pub name: String,
    /// The canvas's base color (linear RGBA).
    pub base_color: [f64; 4],
    /// The adaptive-resolution cap as `log2 R`, if any.
    pub adaptive_cap: Option<u8>,
    /// The layer stack, when the document has one: its JSON (as in the project file) and the
    /// bytes of its stores.
    pub layers: Option<(String, Vec<u8>)>,
}

impl ProjectParts {
    /// Flattens `project` (its samples are copied once).
    pub fn of(project: &Project) -> Self {
        let colors = &project.colors;
        let mesh = colors.mesh();
        let flat = |v: &[DVec3]| v.iter().flat_map(DVec3::to_array).collect::<Vec<f64>>();
        let mut samples = Vec::with_capacity(usize::try_from(colors.sample_count()).unwrap_or(0) * 4);
        let mut push = |s: &[Rgba16]| samples.extend(s.iter().flat_map(|c| c.0));
        push(colors.vertex_samples());
        for e in 0..mesh.edge_count() {
            push(colors.edge_samples(e));
        }
        for f in 0..mesh.face_count() {
            push(colors.face_samples(f));
        }
        Self {
            positions: flat(mesh.positions()),
            normals: mesh.normals().map(flat),
            faces: mesh.faces().iter().flatten().copied().collect(),
            resolutions: colors.face_resolutions().iter().map(|r| r.log2()).collect(),
            samples,
            name: project.name.clone(),
            base_color: project.base_color.0,
            adaptive_cap: project.adaptive_cap.map(Resolution::log2),
            layers: project.layers.as_ref().map(|(stack, active)| {
                let (json, bytes) = crate::project_layers::layers_with_bytes(stack, *active);
                (json.to_string(), bytes)
            }),
        }
    }

    /// The project back (the mesh's topology is rebuilt here), or what is wrong with the parts.
    pub fn into_project(self) -> Result<Project, IoError> {
        let bad = |detail: String| IoError::Malformed { format: "document hand-over", detail };
        let vectors = |v: &[f64], what: &str| {
            if !v.len().is_multiple_of(3) {
                return Err(bad(format!("{} {what} values, not three per vertex", v.len())));
            }
            Ok(v.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect::<Vec<_>>())
        };
        let positions = vectors(&self.positions, "position")?;
        let normals = self.normals.as_deref().map(|n| vectors(n, "normal")).transpose()?;
        if normals.as_ref().is_some_and(|n| n.len() != positions.len()) {
            return Err(bad("the normals are not one per vertex".into()));
        }
        if !self.faces.len().is_multiple_of(3) {
            return Err(bad(format!("{} face indices, not three per face", self.faces.len())));
        }
        let faces: Vec<[u32; 3]> = self.faces.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        if self.resolutions.len() != faces.len() {
            return Err(bad(format!("{} resolutions for {} faces", self.resolutions.len(), faces.len())));
        }
        let res = self.resolutions.iter().map(|&k| Resolution::from_log2(k)).collect::<Result<Vec<_>, _>>()?;
        let mesh = Arc::new(Mesh::with_normals(positions, normals, faces)?);
        let mut colors = MeshColors::with_resolutions(mesh.clone(), res, LinearRgba::ZERO)?;
        if self.samples.len() as u64 != colors.sample_count() * 4 {
            return Err(bad(format!(
                "{} sample words, the resolutions need {} samples of four",
                self.samples.len(),
                colors.sample_count()
            )));
        }
        let mut words = self.samples.chunks_exact(4).map(|c| Rgba16([c[0], c[1], c[2], c[3]]));
        let mut fill = |dst: &mut [Rgba16]| {
            for (d, s) in dst.iter_mut().zip(&mut words) {
                *d = s;
            }
        };
        fill(colors.vertex_samples_mut());
        for e in 0..mesh.edge_count() {
            fill(colors.edge_samples_mut(e));
        }
        for f in 0..mesh.face_count() {
            fill(colors.face_samples_mut(f));
        }
        let base_color = LinearRgba(self.base_color);
        if !base_color.is_finite() {
            return Err(bad("the base color is not finite".into()));
        }
        let adaptive_cap = self.adaptive_cap.map(Resolution::from_log2).transpose()?;
        let layers = match &self.layers {
            None => None,
            Some((json, bytes)) => {
                let v: serde_json::Value = serde_json::from_str(json)
                    .map_err(|e| IoError::Malformed { format: "hand-over", detail: format!("the layers: {e}") })?;
                Some(crate::project_layers::read_layers(&v, bytes, &mesh)?)
            }
        };
        Ok(Project { colors, name: self.name, base_color, adaptive_cap, layers })
    }
}
