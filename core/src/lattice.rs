//! The sample lattice of one face (`core/docs/rules.md` §1) and its addressing.
//!
//! A face `(v0, v1, v2)` at resolution `R` has lattice points `(a, b)`, `a, b >= 0`,
//! `a + b <= R`, at `v0 + (a/R)(v1 - v0) + (b/R)(v2 - v0)`; their barycentric weights are
//! `(1 - (a+b)/R, a/R, b/R)`. Corners: `(0,0)` is `v0`, `(R,0)` is `v1`, `(0,R)` is `v2`.
//!
//! Local edge `j` runs from corner `j` to corner `(j+1) % 3`; step `k` (`1..R`) along it is
//! the lattice point at parameter `k/R` from its start:
//! edge 0: `(k, 0)`, edge 1: `(R-k, k)`, edge 2: `(0, R-k)`.
//!
//! Interior points (`a, b >= 1`, `a + b <= R-1`) are numbered row by row in `b`, then `a`:
//! row `b` holds `a = 1 ..= R-1-b`, so `index = (b-1)(R-1) - (b-1)b/2 + (a-1)`.

/// Number of lattice points of a face at resolution `r`: `(r+1)(r+2)/2`.
#[inline]
pub const fn lattice_point_count(r: u32) -> u64 {
    (r as u64 + 1) * (r as u64 + 2) / 2
}

/// Number of interior (face-owned) samples at resolution `r`: `(r-1)(r-2)/2`, 0 for `r <= 2`.
#[inline]
pub const fn interior_count(r: u32) -> u32 {
    if r < 2 { 0 } else { (r - 1) * (r - 2) / 2 }
}

/// Where a lattice point sits on its face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LatticeSite {
    /// A corner: the face's vertex `0`, `1` or `2`.
    Corner(u8),
    /// On local edge `edge`, `step` (`1..R`) lattice steps from the edge's start corner.
    Edge {
        /// Local edge index `j` (from corner `j` to corner `(j+1) % 3`).
        edge: u8,
        /// Steps from the edge's start, `1 ..= R-1`.
        step: u32,
    },
    /// Strictly inside: the face's own sample `index`.
    Interior(u32),
}

/// Classifies lattice point `(a, b)` of a face at resolution `r`. `a + b <= r` is required.
#[inline]
pub fn classify(r: u32, a: u32, b: u32) -> LatticeSite {
    debug_assert!(a + b <= r);
    match (a, b) {
        (0, 0) => LatticeSite::Corner(0),
        _ if a == r => LatticeSite::Corner(1),
        _ if b == r => LatticeSite::Corner(2),
        (_, 0) => LatticeSite::Edge { edge: 0, step: a },
        (0, _) => LatticeSite::Edge { edge: 2, step: r - b },
        _ if a + b == r => LatticeSite::Edge { edge: 1, step: b },
        _ => LatticeSite::Interior(interior_index(r, a, b)),
    }
}

/// The index of interior lattice point `(a, b)` (`a, b >= 1`, `a + b <= r - 1`).
#[inline]
pub const fn interior_index(r: u32, a: u32, b: u32) -> u32 {
    let row = b - 1;
    row * (r - 1) - row * (row + 1) / 2 + (a - 1)
}

/// The lattice point `(a, b)` of step `step` along local edge `edge` at resolution `r`.
#[inline]
pub const fn edge_point(r: u32, edge: u8, step: u32) -> (u32, u32) {
    match edge {
        0 => (step, 0),
        1 => (r - step, step),
        _ => (0, r - step),
    }
}

/// The lattice point of corner `corner` at resolution `r`.
#[inline]
pub const fn corner_point(r: u32, corner: u8) -> (u32, u32) {
    match corner {
        0 => (0, 0),
        1 => (r, 0),
        _ => (0, r),
    }
}

/// Every lattice point `(a, b)` of a face at resolution `r` (`a + b <= r`), row by row in
/// `b`, then `a`: `(0, 0), (1, 0), …, (r, 0), (0, 1), …, (0, r)`.
#[inline]
pub fn lattice_points(r: u32) -> LatticePoints {
    LatticePoints { r, a: 0, b: 0 }
}

/// The iterator of [`lattice_points`].
#[derive(Debug, Clone)]
pub struct LatticePoints {
    r: u32,
    a: u32,
    /// `r + 1` once every point was visited.
    b: u32,
}

impl Iterator for LatticePoints {
    type Item = (u32, u32);

    #[inline]
    fn next(&mut self) -> Option<(u32, u32)> {
        if self.b > self.r {
            return None;
        }
        let point = (self.a, self.b);
        if self.a + self.b == self.r {
            (self.a, self.b) = (0, self.b + 1);
        } else {
            self.a += 1;
        }
        Some(point)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = if self.b > self.r {
            0
        } else {
            // Rows b+1..=r hold (r-b)(r-b+1)/2 points; this row has r-b-a+1 left.
            let rows = u64::from(self.r - self.b);
            rows * (rows + 1) / 2 + u64::from(self.r - self.b - self.a + 1)
        };
        let left = usize::try_from(left).unwrap_or(usize::MAX);
        (left, Some(left))
    }
}

impl ExactSizeIterator for LatticePoints {}

/// Calls `visit(a, b, index)` for every interior point in index order.
pub fn for_each_interior(r: u32, mut visit: impl FnMut(u32, u32, u32)) {
    let mut index = 0;
    for b in 1..r.saturating_sub(1) {
        for a in 1..r - b {
            visit(a, b, index);
            index += 1;
        }
    }
}

/// The six lattice neighbours of `(a, b)` on the triangle lattice, as signed offsets.
/// Together they form a centrally symmetric hexagon, whatever the face's corner order.
pub const NEIGHBOUR_OFFSETS: [(i32, i32); 6] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interior_index_is_a_bijection() {
        for k in 0..=7 {
            let r = 1u32 << k;
            let mut seen = vec![false; interior_count(r) as usize];
            let mut expected = 0;
            for_each_interior(r, |a, b, index| {
                assert_eq!(index, expected);
                assert_eq!(interior_index(r, a, b), index);
                assert_eq!(classify(r, a, b), LatticeSite::Interior(index));
                assert!(!seen[index as usize]);
                seen[index as usize] = true;
                expected += 1;
            });
            assert!(seen.iter().all(|&s| s));
        }
    }

    #[test]
    fn lattice_points_visit_every_point_once_in_row_order() {
        for r in [1u32, 2, 3, 5, 16, 64] {
            let points: Vec<(u32, u32)> = lattice_points(r).collect();
            assert_eq!(points.len() as u64, lattice_point_count(r));
            assert_eq!(lattice_points(r).len() as u64, lattice_point_count(r));
            assert!(points.windows(2).all(|w| (w[0].1, w[0].0) < (w[1].1, w[1].0)), "row by row in b, then a");
            assert!(points.iter().all(|&(a, b)| a + b <= r));
            assert_eq!((points[0], points[r as usize], *points.last().unwrap()), ((0, 0), (r, 0), (0, r)));
            let mut it = lattice_points(r);
            for seen in 0..points.len() {
                assert_eq!(it.len(), points.len() - seen);
                it.next();
            }
            assert_eq!((it.len(), it.next()), (0, None));
        }
    }

    #[test]
    fn classification_counts_match_the_spec() {
        for k in 0..=6 {
            let r = 1u32 << k;
            let (mut corners, mut edges, mut interior) = (0, 0, 0);
            for (a, b) in lattice_points(r) {
                match classify(r, a, b) {
                    LatticeSite::Corner(c) => {
                        assert_eq!(corner_point(r, c), (a, b));
                        corners += 1;
                    }
                    LatticeSite::Edge { edge, step } => {
                        assert!((1..r).contains(&step));
                        assert_eq!(edge_point(r, edge, step), (a, b));
                        edges += 1;
                    }
                    LatticeSite::Interior(_) => interior += 1,
                }
            }
            assert_eq!(corners, 3);
            assert_eq!(edges, 3 * (r - 1));
            assert_eq!(interior, interior_count(r));
            assert_eq!(u64::from(corners + edges + interior), lattice_point_count(r));
        }
    }
}
