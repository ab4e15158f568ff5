//! Procedural test and demo meshes: a planar grid, an icosphere and a torus.

use std::collections::HashMap;

use glam::DVec3;

use crate::mesh::Mesh;

/// A planar regular grid of `nx` by `ny` squares in the XY plane, `size` world units per
/// square, each square split along the same diagonal: interior vertices have valence 6.
pub fn grid(nx: u32, ny: u32, size: f64) -> Mesh {
    let (nx, ny) = (nx.max(1), ny.max(1));
    let mut positions = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            positions.push(DVec3::new(f64::from(i) * size, f64::from(j) * size, 0.0));
        }
    }
    let id = |i: u32, j: u32| j * (nx + 1) + i;
    let mut faces = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (v00, v10, v11, v01) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            faces.push([v00, v10, v11]);
            faces.push([v00, v11, v01]);
        }
    }
    Mesh::new(positions, faces).expect("a grid is a valid mesh")
}

/// A unit icosphere: the icosahedron with each face split into 4, `subdivisions` times.
pub fn icosphere(subdivisions: u32) -> Mesh {
    let t = f64::midpoint(1.0, 5f64.sqrt());
    let mut positions: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoint: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<DVec3>| -> u32 {
            *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                #[expect(clippy::cast_possible_truncation, reason = "small procedural mesh")]
                let index = (positions.len() - 1) as u32;
                index
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    Mesh::new(positions, faces).expect("an icosphere is a valid mesh")
}

/// A torus around the Y axis with `major` by `minor` quads (each split in two), ring radius
/// `major_radius` and tube radius `minor_radius`.
pub fn torus(major: u32, minor: u32, major_radius: f64, minor_radius: f64) -> Mesh {
    let (major, minor) = (major.max(3), minor.max(3));
    let mut positions = Vec::new();
    for i in 0..major {
        let u = std::f64::consts::TAU * f64::from(i) / f64::from(major);
        for j in 0..minor {
            let v = std::f64::consts::TAU * f64::from(j) / f64::from(minor);
            let ring = major_radius + minor_radius * v.cos();
            positions.push(DVec3::new(ring * u.cos(), minor_radius * v.sin(), ring * u.sin()));
        }
    }
    let id = |i: u32, j: u32| (i % major) * minor + (j % minor);
    let mut faces = Vec::new();
    for i in 0..major {
        for j in 0..minor {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            faces.push([a, c, b]);
            faces.push([a, d, c]);
        }
    }
    Mesh::new(positions, faces).expect("a torus is a valid mesh")
}

/// The mesh with every face split into four at its edge midpoints (positions only, flat).
pub fn subdivide(mesh: &Mesh) -> Mesh {
    let mut positions = mesh.positions().to_vec();
    let first_midpoint = positions.len();
    for [lo, hi] in mesh.edges() {
        positions.push((mesh.positions()[*lo as usize] + mesh.positions()[*hi as usize]) * 0.5);
    }
    #[expect(clippy::cast_possible_truncation, reason = "checked by Mesh::new below")]
    let mid = |e: u32| (first_midpoint + e as usize) as u32;
    let mut faces = Vec::with_capacity(mesh.face_count() * 4);
    for (f, &[a, b, c]) in mesh.faces().iter().enumerate() {
        let [e0, e1, e2] = mesh.face_edges(f).map(mid);
        faces.extend([[a, e0, e2], [e0, b, e1], [e2, e1, c], [e0, e1, e2]]);
    }
    Mesh::new(positions, faces).expect("subdividing a valid mesh gives a valid mesh")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_meshes_have_no_boundary() {
        let s = icosphere(2);
        assert_eq!(s.face_count(), 320);
        assert_eq!(s.edge_kind_counts(), (0, 480, 0));
        let t = torus(12, 8, 1.0, 0.3);
        assert_eq!(t.edge_kind_counts().0, 0);
        assert_eq!(t.vertex_count() + t.face_count(), t.edge_count()); // Euler characteristic 0
        let s2 = subdivide(&s);
        assert_eq!(s2.face_count(), 4 * s.face_count());
        assert_eq!(s2.edge_kind_counts(), (0, 2 * 480 + 3 * 320, 0));
        let g = grid(4, 3, 1.0);
        assert_eq!(g.face_count(), 24);
        assert_eq!(g.edge_kind_counts().0, 14);
    }
}
