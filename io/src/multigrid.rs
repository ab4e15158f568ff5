//! An aggregation multigrid for the screened Poisson systems of the normal-texture import
//! (`normal_height`): a preconditioner for conjugate gradients whose iteration count does not
//! grow with the mesh, where the Jacobi preconditioner's grows with its resolution (thousands
//! of iterations on a 200k-face scan).
//!
//! Levels are built by greedy aggregation (Vaněk, Mandel and Brezina 1996, without the
//! smoothing of the prolongation): a sample and its not yet aggregated neighbours form an
//! aggregate, the samples left over join the neighbouring aggregate they are most strongly
//! connected to. The coarse matrix is `Pᵀ A P` for the piecewise constant `P`, again
//! symmetric with non-positive off-diagonal entries. One application is a V-cycle with
//! damped Jacobi smoothing before and after the coarse correction (the same sweeps, so the
//! preconditioner is symmetric) and a dense Cholesky solve on the coarsest level.

/// A symmetric matrix: its diagonal and its off-diagonal entries `(i, j, a_ij)`, `i != j`,
/// each pair once in either order (repeated pairs add up).
#[derive(Debug, Clone)]
pub(crate) struct SymmetricMatrix {
    /// The diagonal entries.
    pub diagonal: Vec<f64>,
    /// The off-diagonal entries.
    pub entries: Vec<(u32, u32, f64)>,
}

impl SymmetricMatrix {
    /// `y = A x`.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        for ((y, d), x) in y.iter_mut().zip(&self.diagonal).zip(x) {
            *y = d * x;
        }
        for &(i, j, a) in &self.entries {
            y[i as usize] += a * x[j as usize];
            y[j as usize] += a * x[i as usize];
        }
    }

    fn len(&self) -> usize {
        self.diagonal.len()
    }
}

/// Levels stop coarsening at this many unknowns (then solved densely).
const COARSEST: usize = 400;

/// Most levels.
const MAX_LEVELS: usize = 24;

/// Jacobi sweeps before and after the coarse correction.
const SWEEPS: usize = 2;

/// The Jacobi damping.
const DAMPING: f64 = 0.6;

/// The multigrid hierarchy of one matrix.
#[derive(Debug, Clone)]
pub(crate) struct Multigrid {
    /// Level 0 is the matrix itself.
    levels: Vec<SymmetricMatrix>,
    /// Per level but the last: each unknown's aggregate on the next level.
    aggregates: Vec<Vec<u32>>,
    /// The coarsest level's Cholesky factor (lower, row-major), `None` when it is not
    /// positive definite (then it is smoothed instead).
    coarsest: Option<Vec<f64>>,
}

impl Multigrid {
    /// The hierarchy of `matrix` (symmetric positive definite, non-positive off-diagonal).
    pub fn new(matrix: SymmetricMatrix) -> Self {
        let mut levels = vec![matrix];
        let mut aggregates = Vec::new();
        while levels.len() < MAX_LEVELS {
            let fine = levels.last().expect("one level");
            if fine.len() <= COARSEST {
                break;
            }
            let (map, count) = aggregate(fine);
            // Stop where aggregation no longer shrinks the problem (isolated samples).
            if count * 10 > fine.len() * 9 {
                break;
            }
            let coarse = galerkin(fine, &map, count);
            aggregates.push(map);
            levels.push(coarse);
        }
        let coarsest = cholesky(levels.last().expect("one level"));
        Self { levels, aggregates, coarsest }
    }

    /// The matrix it was built for.
    pub fn matrix(&self) -> &SymmetricMatrix {
        &self.levels[0]
    }

    /// Levels in the hierarchy.
    #[cfg(test)]
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// `z ≈ A⁻¹ r`: one V-cycle from zero.
    pub fn precondition(&self, r: &[f64], z: &mut [f64]) {
        let x = self.cycle(0, r);
        z.copy_from_slice(&x);
    }

    fn cycle(&self, level: usize, b: &[f64]) -> Vec<f64> {
        let a = &self.levels[level];
        let n = a.len();
        if level + 1 == self.levels.len()
            && let Some(factor) = &self.coarsest
        {
            return cholesky_solve(factor, n, b);
        }
        // The first sweep from zero needs no product.
        let mut x: Vec<f64> = b.iter().zip(&a.diagonal).map(|(b, d)| DAMPING * b / d).collect();
        let mut ax = vec![0.0; n];
        let smooth = |x: &mut Vec<f64>, ax: &mut Vec<f64>, sweeps: usize| {
            for _ in 0..sweeps {
                a.apply(x, ax);
                for i in 0..n {
                    x[i] += DAMPING * (b[i] - ax[i]) / a.diagonal[i];
                }
            }
        };
        smooth(&mut x, &mut ax, SWEEPS - 1);
        if let Some(map) = self.aggregates.get(level) {
            a.apply(&x, &mut ax);
            let mut coarse_b = vec![0.0; self.levels[level + 1].len()];
            for i in 0..n {
                coarse_b[map[i] as usize] += b[i] - ax[i];
            }
            let coarse_x = self.cycle(level + 1, &coarse_b);
            for i in 0..n {
                x[i] += coarse_x[map[i] as usize];
            }
        }
        smooth(&mut x, &mut ax, SWEEPS);
        x
    }
}

/// Greedy aggregation of `a`'s graph: each unknown's aggregate and the aggregates' count.
fn aggregate(a: &SymmetricMatrix) -> (Vec<u32>, usize) {
    let n = a.len();
    // Neighbours with their connection strength, as compressed rows.
    let mut start = vec![0usize; n + 1];
    for &(i, j, _) in &a.entries {
        if i != j {
            start[i as usize + 1] += 1;
            start[j as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut neighbours = vec![(0u32, 0.0f64); start[n]];
    for &(i, j, v) in &a.entries {
        if i != j {
            neighbours[fill[i as usize]] = (j, -v);
            fill[i as usize] += 1;
            neighbours[fill[j as usize]] = (i, -v);
            fill[j as usize] += 1;
        }
    }
    const NONE: u32 = u32::MAX;
    let mut map = vec![NONE; n];
    let mut count = 0u32;
    // Roots: an unknown whose neighbours are all free takes them all.
    for i in 0..n {
        let row = &neighbours[start[i]..start[i + 1]];
        if map[i] != NONE || row.is_empty() || row.iter().any(|&(j, _)| map[j as usize] != NONE) {
            continue;
        }
        map[i] = count;
        for &(j, _) in row {
            map[j as usize] = count;
        }
        count += 1;
    }
    // The rest join the aggregate they are most strongly connected to, or stay alone.
    for i in 0..n {
        if map[i] != NONE {
            continue;
        }
        let row = &neighbours[start[i]..start[i + 1]];
        let best = row
            .iter()
            .filter(|&&(j, _)| map[j as usize] != NONE)
            .max_by(|x, y| x.1.total_cmp(&y.1))
            .map(|&(j, _)| map[j as usize]);
        map[i] = best.unwrap_or_else(|| {
            count += 1;
            count - 1
        });
    }
    (map, count as usize)
}

/// `Pᵀ A P` for the piecewise constant prolongation of `map`.
fn galerkin(a: &SymmetricMatrix, map: &[u32], count: usize) -> SymmetricMatrix {
    let mut diagonal = vec![0.0; count];
    for (i, d) in a.diagonal.iter().enumerate() {
        diagonal[map[i] as usize] += d;
    }
    let mut entries: Vec<(u32, u32, f64)> = Vec::with_capacity(a.entries.len() / 2);
    for &(i, j, v) in &a.entries {
        let (ci, cj) = (map[i as usize], map[j as usize]);
        if ci == cj {
            diagonal[ci as usize] += 2.0 * v;
        } else {
            entries.push((ci.min(cj), ci.max(cj), v));
        }
    }
    entries.sort_unstable_by_key(|&(i, j, _)| (i, j));
    let mut merged: Vec<(u32, u32, f64)> = Vec::with_capacity(entries.len() / 2);
    for (i, j, v) in entries {
        match merged.last_mut() {
            Some(last) if last.0 == i && last.1 == j => last.2 += v,
            _ => merged.push((i, j, v)),
        }
    }
    SymmetricMatrix { diagonal, entries: merged }
}

/// The dense Cholesky factor of `a` (lower triangle, row-major), `None` unless it is
/// positive definite.
fn cholesky(a: &SymmetricMatrix) -> Option<Vec<f64>> {
    let n = a.len();
    if n > 4 * COARSEST {
        return None;
    }
    let mut m = vec![0.0; n * n];
    for (i, d) in a.diagonal.iter().enumerate() {
        m[i * n + i] = *d;
    }
    for &(i, j, v) in &a.entries {
        let (i, j) = (i as usize, j as usize);
        m[i * n + j] += v;
        m[j * n + i] += v;
    }
    for j in 0..n {
        let mut d = m[j * n + j];
        for k in 0..j {
            d -= m[j * n + k] * m[j * n + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        m[j * n + j] = d;
        for i in j + 1..n {
            let mut s = m[i * n + j];
            for k in 0..j {
                s -= m[i * n + k] * m[j * n + k];
            }
            m[i * n + j] = s / d;
        }
    }
    Some(m)
}

/// Solves `L Lᵀ x = b` with the factor from [`cholesky`].
fn cholesky_solve(l: &[f64], n: usize, b: &[f64]) -> Vec<f64> {
    let mut y = b.to_vec();
    for i in 0..n {
        for k in 0..i {
            y[i] -= l[i * n + k] * y[k];
        }
        y[i] /= l[i * n + i];
    }
    for i in (0..n).rev() {
        for k in i + 1..n {
            y[i] -= l[k * n + i] * y[k];
        }
        y[i] /= l[i * n + i];
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The screened Laplacian of an `s × s` grid (4 neighbours, screening `eps`).
    fn grid(s: u32, eps: f64) -> SymmetricMatrix {
        let id = |x: u32, y: u32| y * s + x;
        let mut entries = Vec::new();
        let mut degree = vec![0.0; (s * s) as usize];
        for y in 0..s {
            for x in 0..s {
                for (nx, ny) in [(x + 1, y), (x, y + 1)] {
                    if nx < s && ny < s {
                        entries.push((id(x, y), id(nx, ny), -1.0));
                        degree[id(x, y) as usize] += 1.0;
                        degree[id(nx, ny) as usize] += 1.0;
                    }
                }
            }
        }
        SymmetricMatrix { diagonal: degree.iter().map(|d| d + eps).collect(), entries }
    }

    #[test]
    fn coarse_matrices_keep_the_row_sums() {
        // Pᵀ A P with a piecewise constant P: a coarse row sums the fine rows of its aggregate,
        // so the screening (every row's sum) is kept level by level.
        let a = grid(64, 1e-3);
        let mg = Multigrid::new(a.clone());
        assert!(mg.level_count() >= 3, "{} levels", mg.level_count());
        let row_sums = |m: &SymmetricMatrix| {
            let ones = vec![1.0; m.len()];
            let mut y = vec![0.0; m.len()];
            m.apply(&ones, &mut y);
            y.iter().sum::<f64>()
        };
        for level in &mg.levels {
            assert!((row_sums(level) - 64.0 * 64.0 * 1e-3).abs() < 1e-9, "{}", row_sums(level));
        }
    }

    #[test]
    fn the_cycle_reduces_every_error_component() {
        // The preconditioned error e - M⁻¹ A e of a random e shrinks well below e.
        let a = grid(80, 1e-4);
        let n = a.len();
        let mg = Multigrid::new(a.clone());
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let e: Vec<f64> = (0..n)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let mut ae = vec![0.0; n];
        a.apply(&e, &mut ae);
        let mut z = vec![0.0; n];
        mg.precondition(&ae, &mut z);
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let left: Vec<f64> = e.iter().zip(&z).map(|(e, z)| e - z).collect();
        let ratio = norm(&left) / norm(&e);
        assert!(ratio < 0.9, "error kept {ratio:.3} of its norm");
    }
}
