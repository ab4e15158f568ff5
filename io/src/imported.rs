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
}

impl ImportedMesh {
    /// Drops triangles that repeat a vertex (degenerate in topology; zero-area triangles with
    /// distinct vertices are kept) and returns how many were dropped.
    pub fn drop_repeated_vertex_faces(&mut self) -> usize {
        let before = self.faces.len();
        self.faces.retain(|f| f[0] != f[1] && f[1] != f[2] && f[0] != f[2]);
        before - self.faces.len()
    }

    /// The validated mesh (positions, normals, faces).
    pub fn to_mesh(&self) -> Result<Mesh, IoError> {
        Ok(Mesh::with_normals(self.positions.clone(), self.normals.clone(), self.faces.clone())?)
    }
}
