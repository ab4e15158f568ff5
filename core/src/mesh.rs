//! [`Mesh`]: an indexed triangle mesh with its edge table and adjacency.
//!
//! Edges are stored once, in the canonical direction from the lower vertex index to the
//! higher. A face's local edge `j` runs from its corner `j` to corner `(j+1) % 3`; it is
//! *forward* when that direction is the canonical one. An edge with one face is a boundary
//! edge, with three or more a non-manifold edge: both are kept and handled, never rejected.

use glam::DVec3;

use crate::error::MeshError;

/// One use of an edge by a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EdgeUse {
    /// The face.
    pub face: u32,
    /// The face's local edge index (0, 1 or 2).
    pub local_edge: u8,
}

/// How many faces share an edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeKind {
    /// One face.
    Boundary,
    /// Two faces.
    Manifold,
    /// Three or more faces.
    NonManifold,
}

/// An indexed triangle mesh with its topology, validated on construction.
#[derive(Debug, Clone)]
pub struct Mesh {
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    faces: Vec<[u32; 3]>,
    /// `[lo, hi]` vertex indices of every edge, `lo < hi`.
    edges: Vec<[u32; 2]>,
    /// Edge index of each face's local edges.
    face_edges: Vec<[u32; 3]>,
    /// CSR: the faces using edge `e` are `edge_uses[edge_use_start[e]..edge_use_start[e+1]]`.
    edge_use_start: Vec<u32>,
    edge_uses: Vec<EdgeUse>,
    /// CSR: the edges at vertex `v` are `vertex_edge_list[vertex_edge_start[v]..vertex_edge_start[v+1]]`.
    vertex_edge_start: Vec<u32>,
    vertex_edge_list: Vec<u32>,
}

/// The checks of [`Mesh::with_normals`]: faces present, sizes within the index range, finite
/// positions and normals (one per position), indices in range, no face repeating a vertex.
fn validate(positions: &[DVec3], normals: Option<&[DVec3]>, faces: &[[u32; 3]]) -> Result<(), MeshError> {
    const LIMIT: usize = (u32::MAX / 4) as usize;
    if faces.is_empty() {
        return Err(MeshError::NoFaces);
    }
    if positions.len() > LIMIT {
        return Err(MeshError::TooLarge { what: "vertex", count: positions.len(), limit: LIMIT });
    }
    if faces.len() > LIMIT {
        return Err(MeshError::TooLarge { what: "face", count: faces.len(), limit: LIMIT });
    }
    if let Some((vertex, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
        return Err(MeshError::NonFinitePosition { vertex, position: p.to_array() });
    }
    if let Some(normals) = normals {
        if normals.len() != positions.len() {
            return Err(MeshError::NormalCountMismatch { normals: normals.len(), vertices: positions.len() });
        }
        if let Some((vertex, n)) = normals.iter().enumerate().find(|(_, n)| !n.is_finite()) {
            return Err(MeshError::NonFiniteNormal { vertex, normal: n.to_array() });
        }
    }
    for (face, f) in faces.iter().enumerate() {
        for &index in f {
            if index as usize >= positions.len() {
                return Err(MeshError::IndexOutOfRange { face, index, vertex_count: positions.len() });
            }
        }
        if f[0] == f[1] || f[0] == f[2] {
            return Err(MeshError::RepeatedVertex { face, vertex: f[0] });
        }
        if f[1] == f[2] {
            return Err(MeshError::RepeatedVertex { face, vertex: f[1] });
        }
    }
    Ok(())
}

/// The edges of a validated face list and their uses, as [`Mesh`] stores them.
struct EdgeTable {
    edges: Vec<[u32; 2]>,
    face_edges: Vec<[u32; 3]>,
    edge_use_start: Vec<u32>,
    edge_uses: Vec<EdgeUse>,
}

impl EdgeTable {
    /// Every (lo, hi, face, local) ordered by (lo, hi, face, local), equal keys grouped into
    /// one edge. A counting sort by `lo` (stable, so each bucket keeps face order), then each
    /// small bucket sorted by `hi` (stable): the order of a full sort, in linear time.
    fn build(vertex_count: usize, faces: &[[u32; 3]]) -> Self {
        let mut lo_start = vec![0u32; vertex_count + 1];
        for f in faces {
            for local in 0..3 {
                let (p, q) = (f[local], f[(local + 1) % 3]);
                lo_start[p.min(q) as usize + 1] += 1;
            }
        }
        for v in 0..vertex_count {
            lo_start[v + 1] += lo_start[v];
        }
        let mut next = lo_start.clone();
        let mut uses: Vec<(u32, u32, EdgeUse)> = vec![(0, 0, EdgeUse { face: 0, local_edge: 0 }); faces.len() * 3];
        for (face, f) in faces.iter().enumerate() {
            for local in 0..3u8 {
                let (p, q) = (f[local as usize], f[(local as usize + 1) % 3]);
                let slot = &mut next[p.min(q) as usize];
                #[expect(clippy::cast_possible_truncation, reason = "face count checked by validate")]
                {
                    uses[*slot as usize] = (p.min(q), p.max(q), EdgeUse { face: face as u32, local_edge: local });
                }
                *slot += 1;
            }
        }
        for v in 0..vertex_count {
            uses[lo_start[v] as usize..lo_start[v + 1] as usize].sort_by_key(|&(_, hi, _)| hi);
        }
        let mut table = Self {
            edges: Vec::new(),
            face_edges: vec![[0u32; 3]; faces.len()],
            edge_use_start: Vec::new(),
            edge_uses: Vec::with_capacity(uses.len()),
        };
        for (i, &(lo, hi, u)) in uses.iter().enumerate() {
            if i == 0 || (uses[i - 1].0, uses[i - 1].1) != (lo, hi) {
                #[expect(clippy::cast_possible_truncation, reason = "at most 3 * face count < u32::MAX")]
                table.edge_use_start.push(table.edge_uses.len() as u32);
                table.edges.push([lo, hi]);
            }
            #[expect(clippy::cast_possible_truncation, reason = "edge count <= 3 * face count")]
            let edge = (table.edges.len() - 1) as u32;
            table.face_edges[u.face as usize][u.local_edge as usize] = edge;
            table.edge_uses.push(u);
        }
        #[expect(clippy::cast_possible_truncation, reason = "at most 3 * face count < u32::MAX")]
        table.edge_use_start.push(table.edge_uses.len() as u32);
        table
    }
}

/// Vertex-to-edge adjacency (CSR): per vertex the start of its run, and the runs.
fn vertex_edges(vertex_count: usize, edges: &[[u32; 2]]) -> (Vec<u32>, Vec<u32>) {
    let mut vertex_edge_start = vec![0u32; vertex_count + 1];
    for e in edges {
        vertex_edge_start[e[0] as usize + 1] += 1;
        vertex_edge_start[e[1] as usize + 1] += 1;
    }
    for v in 0..vertex_count {
        vertex_edge_start[v + 1] += vertex_edge_start[v];
    }
    let mut fill = vertex_edge_start.clone();
    let mut vertex_edge_list = vec![0u32; edges.len() * 2];
    for (ei, e) in edges.iter().enumerate() {
        for &v in e {
            #[expect(clippy::cast_possible_truncation, reason = "edge count < u32::MAX")]
            {
                vertex_edge_list[fill[v as usize] as usize] = ei as u32;
            }
            fill[v as usize] += 1;
        }
    }
    (vertex_edge_start, vertex_edge_list)
}

impl Mesh {
    /// A mesh from positions and counter-clockwise faces. Rejects non-finite positions,
    /// out-of-range indices and faces that repeat a vertex; keeps zero-area faces.
    pub fn new(positions: Vec<DVec3>, faces: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        Self::with_normals(positions, None, faces)
    }

    /// Like [`Mesh::new`], with optional per-vertex normals (one per position).
    pub fn with_normals(
        positions: Vec<DVec3>,
        normals: Option<Vec<DVec3>>,
        faces: Vec<[u32; 3]>,
    ) -> Result<Self, MeshError> {
        validate(&positions, normals.as_deref(), &faces)?;
        let EdgeTable { edges, face_edges, edge_use_start, edge_uses } = EdgeTable::build(positions.len(), &faces);
        let (vertex_edge_start, vertex_edge_list) = vertex_edges(positions.len(), &edges);
        Ok(Self {
            positions,
            normals,
            faces,
            edges,
            face_edges,
            edge_use_start,
            edge_uses,
            vertex_edge_start,
            vertex_edge_list,
        })
    }

    /// Vertex positions in world units.
    #[inline]
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// The axis-aligned bounding box of the vertex positions, `(min, max)`, in world units.
    pub fn bounding_box(&self) -> (DVec3, DVec3) {
        self.positions
            .iter()
            .fold((DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)), |(lo, hi), p| (lo.min(*p), hi.max(*p)))
    }

    /// Per-vertex normals, if the mesh has them.
    #[inline]
    pub fn normals(&self) -> Option<&[DVec3]> {
        self.normals.as_deref()
    }

    /// Faces as counter-clockwise vertex index triples.
    #[inline]
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// Number of vertices.
    #[inline]
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of faces.
    #[inline]
    pub fn face_count(&self) -> usize {
        self.faces.len()
    }

    /// Number of distinct edges.
    #[inline]
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// `[lo, hi]` vertices of every edge (`lo < hi`, the canonical direction).
    #[inline]
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }

    /// The edge index of each of a face's local edges.
    #[inline]
    pub fn face_edges(&self, face: usize) -> [u32; 3] {
        self.face_edges[face]
    }

    /// True when the face's local edge `local_edge` runs in the edge's canonical direction.
    #[inline]
    pub fn is_forward(&self, face: usize, local_edge: u8) -> bool {
        let f = self.faces[face];
        f[local_edge as usize] < f[(local_edge as usize + 1) % 3]
    }

    /// The faces that use edge `edge`, in increasing face order.
    #[inline]
    pub fn edge_uses(&self, edge: usize) -> &[EdgeUse] {
        &self.edge_uses[self.edge_use_start[edge] as usize..self.edge_use_start[edge + 1] as usize]
    }

    /// Boundary, manifold or non-manifold.
    #[inline]
    pub fn edge_kind(&self, edge: usize) -> EdgeKind {
        match self.edge_uses(edge).len() {
            1 => EdgeKind::Boundary,
            2 => EdgeKind::Manifold,
            _ => EdgeKind::NonManifold,
        }
    }

    /// The edges incident to vertex `vertex`.
    #[inline]
    pub fn vertex_edges(&self, vertex: usize) -> &[u32] {
        &self.vertex_edge_list[self.vertex_edge_start[vertex] as usize..self.vertex_edge_start[vertex + 1] as usize]
    }

    /// The vertex at the other end of `edge` from `vertex`.
    #[inline]
    pub fn other_vertex(&self, edge: usize, vertex: u32) -> u32 {
        let [lo, hi] = self.edges[edge];
        if lo == vertex { hi } else { lo }
    }

    /// The three corner positions of a face.
    #[inline]
    pub fn face_positions(&self, face: usize) -> [DVec3; 3] {
        self.faces[face].map(|v| self.positions[v as usize])
    }

    /// Length of the face's longest edge, in world units.
    pub fn longest_edge(&self, face: usize) -> f64 {
        let [p0, p1, p2] = self.face_positions(face);
        p0.distance(p1).max(p1.distance(p2)).max(p2.distance(p0))
    }

    /// Unit vertex normals: the given normals, or area-weighted face normals summed per
    /// vertex; `(0, 0, 1)` where they vanish (isolated vertices, zero-area fans).
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        if let Some(n) = &self.normals {
            return n.iter().map(|n| n.try_normalize().unwrap_or(DVec3::Z)).collect();
        }
        let mut acc = vec![DVec3::ZERO; self.positions.len()];
        for (f, face) in self.faces.iter().enumerate() {
            let [a, b, c] = self.face_positions(f);
            let n = (b - a).cross(c - a);
            for &v in face {
                acc[v as usize] += n;
            }
        }
        acc.into_iter().map(|n| n.try_normalize().unwrap_or(DVec3::Z)).collect()
    }

    /// Counts of boundary, manifold and non-manifold edges.
    pub fn edge_kind_counts(&self) -> (usize, usize, usize) {
        let mut counts = (0, 0, 0);
        for e in 0..self.edges.len() {
            match self.edge_kind(e) {
                EdgeKind::Boundary => counts.0 += 1,
                EdgeKind::Manifold => counts.1 += 1,
                EdgeKind::NonManifold => counts.2 += 1,
            }
        }
        counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad() -> Mesh {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        Mesh::new(p, vec![[0, 1, 2], [0, 2, 3]]).unwrap()
    }

    #[test]
    fn edge_table_and_adjacency() {
        let m = quad();
        assert_eq!(m.edge_count(), 5);
        assert_eq!(m.edge_kind_counts(), (4, 1, 0));
        let shared = m.face_edges(0)[2];
        assert_eq!(m.edges()[shared as usize], [0, 2]);
        assert_eq!(m.face_edges(1)[0], shared);
        assert!(!m.is_forward(0, 2));
        assert!(m.is_forward(1, 0));
        assert_eq!(m.edge_uses(shared as usize).len(), 2);
        assert_eq!(m.vertex_edges(0).len(), 3);
        assert_eq!(m.vertex_edges(1).len(), 2);
    }

    #[test]
    fn rejects_bad_input_with_errors() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
        assert_eq!(Mesh::new(p.clone(), vec![]).unwrap_err(), MeshError::NoFaces);
        assert!(matches!(Mesh::new(p.clone(), vec![[0, 1, 3]]), Err(MeshError::IndexOutOfRange { index: 3, .. })));
        assert!(matches!(Mesh::new(p.clone(), vec![[0, 1, 1]]), Err(MeshError::RepeatedVertex { vertex: 1, .. })));
        let mut bad = p.clone();
        bad[1].y = f64::NAN;
        assert!(matches!(Mesh::new(bad, vec![[0, 1, 2]]), Err(MeshError::NonFinitePosition { vertex: 1, .. })));
        assert!(matches!(
            Mesh::with_normals(p.clone(), Some(vec![DVec3::Z]), vec![[0, 1, 2]]),
            Err(MeshError::NormalCountMismatch { .. })
        ));
        let n = vec![DVec3::Z, DVec3::Z, DVec3::new(0.0, f64::INFINITY, 0.0)];
        assert!(matches!(
            Mesh::with_normals(p, Some(n), vec![[0, 1, 2]]),
            Err(MeshError::NonFiniteNormal { vertex: 2, .. })
        ));
    }

    #[test]
    fn non_manifold_edges_are_kept() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::NEG_Y];
        let m = Mesh::new(p, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]).unwrap();
        assert_eq!(m.edge_kind_counts(), (6, 0, 1));
    }

    /// The edge table is what sorting every face edge by (lo, hi, face, local) and grouping
    /// equal (lo, hi) gives (the order the file format and the journal rely on), on the bunny
    /// with its faces shuffled and a non-manifold fan added.
    #[test]
    fn edge_table_is_the_sorted_order() {
        let bunny = crate::assets::stanford_bunny();
        let mut faces = bunny.faces().to_vec();
        let mut rng = crate::rng::XorShift64(0x9e37_79b9_7f4a_7c15);
        for i in (1..faces.len()).rev() {
            faces.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
        }
        let [a, b, _] = faces[0];
        faces.push([b, a, faces[5][2]]);
        let m = Mesh::new(bunny.positions().to_vec(), faces.clone()).unwrap();
        let mut uses: Vec<(u32, u32, u32, u8)> = Vec::new();
        for (f, t) in faces.iter().enumerate() {
            for l in 0..3u8 {
                let (p, q) = (t[l as usize], t[(l as usize + 1) % 3]);
                uses.push((p.min(q), p.max(q), f as u32, l));
            }
        }
        uses.sort_unstable();
        let mut expected_edges: Vec<[u32; 2]> = uses.iter().map(|u| [u.0, u.1]).collect();
        expected_edges.dedup();
        assert_eq!(m.edges(), expected_edges.as_slice());
        let mut listed: Vec<(u32, u32, u32, u8)> = Vec::new();
        for e in 0..m.edge_count() {
            let [p, q] = m.edges()[e];
            listed.extend(m.edge_uses(e).iter().map(|u| (p, q, u.face, u.local_edge)));
        }
        assert_eq!(listed, uses);
        for (f, t) in faces.iter().enumerate() {
            for l in 0..3 {
                let [p, q] = m.edges()[m.face_edges(f)[l] as usize];
                assert_eq!([p, q], [t[l].min(t[(l + 1) % 3]), t[l].max(t[(l + 1) % 3])]);
            }
        }
    }
}
