//! The region a fill covers: a flood over the surface's samples, not its triangles.
//!
//! Starting at the lattice point nearest the clicked point, the flood walks the triangular
//! lattice of each face (six neighbours per point) to every point whose color is within the
//! tolerance of the clicked color (largest channel difference, linear light), and crosses to
//! the neighbouring faces through the samples they share (edge and vertex samples; a point
//! of a finer face on a coarser edge has no sample of its own, so it is walked but not
//! painted). The region's border therefore follows the painted colors at the samples'
//! resolution, whatever the triangles are, and stops at any line of other colors at least
//! one sample wide.

use std::collections::HashSet;

use crate::color::ColorStorage;
use crate::eval::{Barycentric, locate};
use crate::mesh_colors::{LatticeRef, MeshColors, SampleKey};

/// The stored samples of the region of `seed_face` around `seed` whose colors are within
/// `tolerance` of the color at `seed` and connected to it; sorted. The nearest lattice point
/// to `seed` is always in it.
pub fn fill_region<S: ColorStorage>(
    colors: &MeshColors<S>,
    seed_face: u32,
    seed: Barycentric,
    tolerance: f64,
) -> Vec<SampleKey> {
    let reference = colors.eval_linear(seed_face as usize, seed);
    let inside = |f: u32, a: u32, b: u32| colors.lattice_value(f as usize, a, b).max_abs_diff(reference) <= tolerance;
    let start = nearest_point(colors.face_resolution(seed_face as usize).segments(), seed);
    let mut seen: HashSet<(u32, u32, u32)> = HashSet::new();
    let mut keys: HashSet<SampleKey> = HashSet::new();
    let mut stack = vec![(seed_face, start.0, start.1)];
    seen.insert(stack[0]);
    while let Some((f, a, b)) = stack.pop() {
        let r = colors.face_resolution(f as usize).segments();
        if let Ok(LatticeRef::Stored(key)) = colors.lattice_ref(f as usize, a, b)
            && keys.insert(key)
        {
            // The same sample in the other faces that hold it: continue there too.
            let on_boundary = a == 0 || b == 0 || a + b == r;
            if on_boundary {
                for g in faces_sharing(colors, f, key) {
                    if let Some((ga, gb)) = boundary_point_of(colors, g, key)
                        && seen.insert((g, ga, gb))
                    {
                        stack.push((g, ga, gb));
                    }
                }
            }
        }
        // The six lattice neighbours inside the face.
        let (ai, bi, ri) = (i64::from(a), i64::from(b), i64::from(r));
        for (da, db) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)] {
            let (na, nb) = (ai + da, bi + db);
            if na < 0 || nb < 0 || na + nb > ri {
                continue;
            }
            #[expect(clippy::cast_possible_truncation, clippy::cast_sign_loss, reason = "0..=R")]
            let (na, nb) = (na as u32, nb as u32);
            if !seen.contains(&(f, na, nb)) && inside(f, na, nb) {
                seen.insert((f, na, nb));
                stack.push((f, na, nb));
            }
        }
    }
    let mut out: Vec<SampleKey> = keys.into_iter().collect();
    out.sort_unstable();
    out
}

/// The lattice point of a face of resolution `r` nearest to `bary` (in the lattice's own
/// metric: the nearest corner of the containing sub-triangle).
fn nearest_point(r: u32, bary: Barycentric) -> (u32, u32) {
    let c = locate(r, bary);
    let corners = if c.upper {
        [(c.a + 1, c.b + 1, c.s + c.t - 1.0), (c.a + 1, c.b, 1.0 - c.t), (c.a, c.b + 1, 1.0 - c.s)]
    } else {
        [(c.a, c.b, 1.0 - c.s - c.t), (c.a + 1, c.b, c.s), (c.a, c.b + 1, c.t)]
    };
    let best = corners.iter().fold(corners[0], |best, &p| if p.2 > best.2 { p } else { best });
    (best.0, best.1)
}

/// The other faces that hold sample `key` (a vertex or edge sample of face `f`).
fn faces_sharing<S: ColorStorage>(colors: &MeshColors<S>, f: u32, key: SampleKey) -> Vec<u32> {
    let mesh = colors.mesh();
    let mut out: Vec<u32> = match key {
        SampleKey::Vertex(v) => mesh
            .vertex_edges(v as usize)
            .iter()
            .flat_map(|&e| mesh.edge_uses(e as usize).iter().map(|u| u.face))
            .collect(),
        SampleKey::Edge { edge, .. } => mesh.edge_uses(edge as usize).iter().map(|u| u.face).collect(),
        SampleKey::Face { .. } => Vec::new(),
    };
    out.sort_unstable();
    out.dedup();
    out.retain(|&g| g != f);
    out
}

/// The boundary lattice point of face `g` that holds `key`, if any.
fn boundary_point_of<S: ColorStorage>(colors: &MeshColors<S>, g: u32, key: SampleKey) -> Option<(u32, u32)> {
    let r = colors.face_resolution(g as usize).segments();
    let is_key = |a: u32, b: u32| matches!(colors.lattice_ref(g as usize, a, b), Ok(LatticeRef::Stored(k)) if k == key);
    (0..=r).flat_map(|i| [(i, 0), (0, i), (i, r - i)]).find(|&(a, b)| is_key(a, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_point_is_the_sub_triangles_heaviest_corner() {
        assert_eq!(nearest_point(4, Barycentric::new(1.0, 0.0, 0.0).unwrap()), (0, 0));
        assert_eq!(nearest_point(4, Barycentric::new(0.0, 1.0, 0.0).unwrap()), (4, 0));
        assert_eq!(nearest_point(4, Barycentric::new(0.0, 0.0, 1.0).unwrap()), (0, 4));
        // x = 4 * 0.3 = 1.2, y = 4 * 0.45 = 1.8: cell (1, 1), s = 0.2, t = 0.8, upper
        // (s + t = 1.0 is the diagonal: lower), nearest (1, 2).
        assert_eq!(nearest_point(4, Barycentric::new(0.25, 0.3, 0.45).unwrap()), (1, 2));
    }
}
