//! Pairing faces that share a diagonal (`core/docs/rules.md` §5): a matching on the face adjacency graph.
//!
//! Two faces can share one square atlas block along a diagonal when they share a manifold
//! edge and have the same resolution. The matching is greedy by minimum degree (a face with
//! few unmatched candidates is matched first, to its candidate with the fewest options; the
//! degrees are 1 to 3, kept in a bucket queue),
//! then improved by augmenting paths of length three (`u - v = w - x` becomes `u = v - w = x`)
//! until none is left. On triangle meshes this pairs nearly every face.

use crate::mesh::{EdgeKind, Mesh};
use crate::resolution::Resolution;

/// A face's partner and the local edge (of this face) they share.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Partner {
    /// The partner face.
    pub face: u32,
    /// This face's local edge that is the shared diagonal.
    pub local_edge: u8,
}

/// No candidate across this local edge.
const NONE: u32 = u32::MAX;

/// Per face and local edge, the face it could pair with across that edge ([`NONE`] if none:
/// not a manifold edge, or another resolution), found once so that the matching reads three
/// numbers per face instead of the mesh's edge tables.
fn candidate_table(mesh: &Mesh, res: &[Resolution]) -> Vec<[u32; 3]> {
    (0..mesh.face_count())
        .map(|face| {
            let r = res[face];
            std::array::from_fn(|j| {
                let e = mesh.face_edges(face)[j] as usize;
                if mesh.edge_kind(e) != EdgeKind::Manifold {
                    return NONE;
                }
                let uses = mesh.edge_uses(e);
                let other = if uses[0].face as usize == face { uses[1].face } else { uses[0].face };
                if other as usize != face && res[other as usize] == r { other } else { NONE }
            })
        })
        .collect()
}

/// The faces `face` could pair with: (neighbour, this face's local edge).
fn candidates(table: &[[u32; 3]], face: usize) -> impl Iterator<Item = (u32, u8)> + '_ {
    #[expect(clippy::cast_possible_truncation, reason = "j < 3")]
    table[face].iter().enumerate().filter(|&(_, &g)| g != NONE).map(|(j, &g)| (g, j as u8))
}

/// Faces waiting to be matched, by their number of unmatched candidates (1 to 3): a bucket
/// queue, since the degree of a face in a triangle mesh is at most 3. Entries go stale when a
/// face's degree drops; the pop checks and re-files them.
struct DegreeQueue {
    buckets: [Vec<u32>; 4],
}

impl DegreeQueue {
    fn push(&mut self, degree: usize, face: u32) {
        self.buckets[degree.min(3)].push(face);
    }

    /// A face of the lowest degree filed, with that degree.
    fn pop(&mut self) -> Option<(usize, u32)> {
        (1..4).find_map(|d| self.buckets[d].pop().map(|f| (d, f)))
    }
}

/// A maximal (near-maximum) matching of faces that can share a diagonal.
pub fn pair_faces(mesh: &Mesh, res: &[Resolution]) -> Vec<Option<Partner>> {
    let n = mesh.face_count();
    let table = candidate_table(mesh, res);
    let mut partner: Vec<Option<Partner>> = vec![None; n];
    let degree = |f: usize, partner: &[Option<Partner>]| {
        candidates(&table, f).filter(|&(g, _)| partner[g as usize].is_none()).count()
    };
    let mut queue = DegreeQueue { buckets: Default::default() };
    // Filed in reverse, so that within a degree the lowest face comes out first.
    for f in (0..n).rev() {
        let d = degree(f, &partner);
        if d > 0 {
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            queue.push(d, f as u32);
        }
    }
    while let Some((d, f)) = queue.pop() {
        let f = f as usize;
        if partner[f].is_some() {
            continue;
        }
        let now = degree(f, &partner);
        if now == 0 {
            continue;
        }
        if now != d {
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            queue.push(now, f as u32);
            continue;
        }
        let best = candidates(&table, f)
            .filter(|&(g, _)| partner[g as usize].is_none())
            .min_by_key(|&(g, _)| (degree(g as usize, &partner), g));
        if let Some((g, j)) = best {
            link(mesh, &mut partner, f, g as usize, j);
            // Neighbours of both lost a candidate: file them again with their new degree.
            for h in [f, g as usize] {
                for (k, _) in candidates(&table, h) {
                    let k = k as usize;
                    if partner[k].is_none() {
                        let dk = degree(k, &partner);
                        if dk > 0 {
                            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
                            queue.push(dk, k as u32);
                        }
                    }
                }
            }
        }
    }
    augment(mesh, &table, &mut partner);
    partner
}

/// Pairs `f` with `g` across `f`'s local edge `j`.
fn link(mesh: &Mesh, partner: &mut [Option<Partner>], f: usize, g: usize, j: u8) {
    let e = mesh.face_edges(f)[j as usize];
    let k = (0..3u8).find(|&k| mesh.face_edges(g)[k as usize] == e).expect("g shares the edge");
    #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
    {
        partner[f] = Some(Partner { face: g as u32, local_edge: j });
        partner[g] = Some(Partner { face: f as u32, local_edge: k });
    }
}

/// Augmenting paths of length three: an unmatched `u` next to `v`, matched to `w`, which is
/// next to an unmatched `x`: re-match as `u - v` and `w - x`, one more pair.
fn augment(mesh: &Mesh, table: &[[u32; 3]], partner: &mut [Option<Partner>]) {
    for _pass in 0..8 {
        let mut improved = false;
        for u in 0..partner.len() {
            if partner[u].is_some() {
                continue;
            }
            let found = candidates(table, u).find_map(|(v, j_uv)| {
                let w = partner[v as usize]?.face;
                candidates(table, w as usize)
                    .find(|&(x, _)| x as usize != u && partner[x as usize].is_none())
                    .map(|(x, j_wx)| (v, j_uv, w, x, j_wx))
            });
            if let Some((v, j_uv, w, x, j_wx)) = found {
                link(mesh, partner, u, v as usize, j_uv);
                link(mesh, partner, w as usize, x as usize, j_wx);
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural;

    #[test]
    fn pairs_are_mutual_and_share_a_manifold_edge() {
        let mesh = procedural::icosphere(3);
        let res = vec![Resolution::ONE; mesh.face_count()];
        let p = pair_faces(&mesh, &res);
        let paired = p.iter().filter(|x| x.is_some()).count();
        assert!(paired * 100 >= mesh.face_count() * 95, "paired {paired} of {}", mesh.face_count());
        for (f, q) in p.iter().enumerate() {
            if let Some(q) = q {
                let back = p[q.face as usize].expect("mutual");
                assert_eq!(back.face as usize, f);
                assert_eq!(
                    mesh.face_edges(f)[q.local_edge as usize],
                    mesh.face_edges(q.face as usize)[back.local_edge as usize]
                );
            }
        }
    }

    /// An unmatched face next to a matched one whose partner has another unmatched
    /// neighbour (an augmenting path of length three), found by brute force over the mesh's
    /// edges.
    fn augmenting_path(mesh: &Mesh, res: &[Resolution], p: &[Option<Partner>]) -> Option<[usize; 4]> {
        let neighbours = |f: usize| {
            mesh.face_edges(f)
                .iter()
                .filter(|&&e| mesh.edge_kind(e as usize) == EdgeKind::Manifold)
                .flat_map(move |&e| mesh.edge_uses(e as usize).iter().map(|u| u.face as usize))
                .filter(move |&g| g != f && res[g] == res[f])
                .collect::<Vec<_>>()
        };
        (0..mesh.face_count()).filter(|&u| p[u].is_none()).find_map(|u| {
            neighbours(u).into_iter().find_map(|v| {
                let w = p[v]?.face as usize;
                neighbours(w).into_iter().find(|&x| x != u && p[x].is_none()).map(|x| [u, v, w, x])
            })
        })
    }

    #[test]
    fn no_augmenting_path_of_length_three_is_left() {
        // Mixed resolutions leave many faces with one or two candidates and a quarter to a
        // half of them unmatched; none of them may start an augmenting path.
        let mut rng = crate::rng::SplitMix64(7);
        let mut next = |classes: u64| rng.below(classes);
        let meshes = [procedural::icosphere(3), procedural::torus(24, 16, 1.0, 0.4), crate::assets::stanford_bunny()];
        for (m, mesh) in meshes.iter().enumerate() {
            for classes in [1, 2, 3] {
                #[expect(clippy::cast_possible_truncation, reason = "< 3")]
                let res: Vec<Resolution> =
                    (0..mesh.face_count()).map(|_| Resolution::from_log2(next(classes) as u8).unwrap()).collect();
                let p = pair_faces(mesh, &res);
                assert_eq!(augmenting_path(mesh, &res, &p), None, "mesh {m}, {classes} classes");
            }
        }
    }

    #[test]
    fn augmenting_rematches_a_middle_pair_into_two() {
        // A strip of four triangles (a path a - b - c - d in the face graph) with only b = c
        // matched: one augmenting pass pairs a = b and c = d.
        let mesh = procedural::grid(2, 1, 1.0);
        let res = vec![Resolution::ONE; mesh.face_count()];
        let table = candidate_table(&mesh, &res);
        let ends: Vec<usize> = (0..4).filter(|&f| candidates(&table, f).count() == 1).collect();
        assert_eq!(ends.len(), 2, "a strip: {table:?}");
        let a = ends[0];
        let (b, j) = candidates(&table, a).next().unwrap();
        let (c, k) = candidates(&table, b as usize).find(|&(x, _)| x as usize != a).unwrap();
        let mut partner = vec![None; 4];
        link(&mesh, &mut partner, b as usize, c as usize, k);
        augment(&mesh, &table, &mut partner);
        assert!(partner.iter().all(Option::is_some), "{partner:?}");
        assert_eq!(partner[a], Some(Partner { face: b, local_edge: j }));
    }

    #[test]
    fn a_grid_pairs_completely_and_different_resolutions_never_pair() {
        let mesh = procedural::grid(10, 10, 1.0);
        let res = vec![Resolution::ONE; mesh.face_count()];
        assert!(pair_faces(&mesh, &res).iter().all(Option::is_some));
        let res: Vec<Resolution> =
            (0..mesh.face_count()).map(|f| Resolution::from_log2((f % 2) as u8).unwrap()).collect();
        let p = pair_faces(&mesh, &res);
        for (f, q) in p.iter().enumerate() {
            if let Some(q) = q {
                assert_eq!(res[f], res[q.face as usize]);
            }
        }
    }
}
