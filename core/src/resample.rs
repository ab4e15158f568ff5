//! Per-face resolution changes (`core/docs/rules.md` §2): set, double, halve, and by texel density.
//!
//! Raising a resolution samples the linear evaluator at the finer lattice. The finer
//! triangle lattice refines every coarse sub-triangle, so the piecewise-linear color is
//! reproduced exactly (up to the storage's rounding). Lowering a resolution halves it one
//! step at a time with a [`LoweringFilter`] (`core/docs/lowering.md`): by default the
//! lifted hat, which keeps the surface integral of the color, never leaves the range of the
//! values it filters, and gives back exactly what a raise made. It rewrites the lowered faces,
//! all their edges and their vertices (see [`crate::faces_seeing_resolution_change`]).

use std::collections::{BTreeSet, HashMap};

use crate::color::{ColorStorage, LinearRgba};
use crate::error::ColorsError;
use crate::eval::Barycentric;
use crate::lattice::{for_each_interior, interior_count};
use crate::lowering::{LoweringFilter, lower};
use crate::mesh::Mesh;
use crate::mesh_colors::{MeshColors, SampleKey, check_budget};
use crate::resolution::Resolution;

/// What a resolution change did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ResolutionReport {
    /// Faces whose resolution changed.
    pub faces_changed: usize,
    /// Edges whose resolution changed.
    pub edges_changed: usize,
    /// Stored samples before.
    pub samples_before: u64,
    /// Stored samples after.
    pub samples_after: u64,
}

/// Per-face resolutions that give at least `density` samples per world unit along each
/// face's longest edge: `R = 2^ceil(log2(longest * density))`, clamped to `1 ..= MAX`.
pub fn resolutions_for_density(mesh: &Mesh, density: f64) -> Result<Vec<Resolution>, ColorsError> {
    if !(density.is_finite() && density > 0.0) {
        return Err(ColorsError::InvalidDensity { density });
    }
    Ok((0..mesh.face_count()).map(|f| Resolution::at_least(mesh.longest_edge(f) * density)).collect())
}

impl<S: ColorStorage> MeshColors<S> {
    /// Sets the resolution of one face.
    pub fn set_resolution(&mut self, face: usize, resolution: Resolution) -> Result<ResolutionReport, ColorsError> {
        self.set_resolutions(&[(face, resolution)])
    }

    /// Sets the resolutions of several faces at once (a face listed twice takes its last
    /// entry). Either every change is made or, on error, none.
    pub fn set_resolutions(&mut self, targets: &[(usize, Resolution)]) -> Result<ResolutionReport, ColorsError> {
        self.set_resolutions_with(targets, LoweringFilter::default())
    }

    /// [`Self::set_resolutions`], lowering with `filter`.
    pub fn set_resolutions_with(
        &mut self,
        targets: &[(usize, Resolution)],
        filter: LoweringFilter,
    ) -> Result<ResolutionReport, ColorsError> {
        for &(f, _) in targets {
            self.check_face(f)?;
        }
        // The last entry per face wins: sort by (face, position) and keep each face's last.
        let mut ordered: Vec<(usize, usize, Resolution)> =
            targets.iter().enumerate().map(|(i, &(f, r))| (f, i, r)).collect();
        ordered.sort_unstable_by_key(|&(f, i, _)| (f, i));
        let mut target: Vec<(usize, Resolution)> = ordered
            .iter()
            .enumerate()
            .filter(|&(k, x)| ordered.get(k + 1).is_none_or(|next| next.0 != x.0))
            .map(|(_, &(f, _, r))| (f, r))
            .collect();
        target.retain(|&(f, r)| self.face_resolution(f) != r);
        let samples_before = self.sample_count();
        if target.is_empty() {
            return Ok(ResolutionReport { samples_before, samples_after: samples_before, ..Default::default() });
        }

        // Check the final state against the budget before touching anything: intermediate
        // states hold no more samples than the larger of the start and the end. Only the
        // changed faces and their edges count, so this costs in proportion to the change.
        let target_of: HashMap<usize, Resolution> = target.iter().copied().collect();
        let res_after = |f: usize| target_of.get(&f).copied().unwrap_or_else(|| self.face_resolution(f));
        let edges = self.touched_edges(&target.iter().map(|&(f, _)| f).collect::<Vec<_>>());
        let mut samples_final = samples_before;
        for &(f, r) in &target {
            samples_final = samples_final + u64::from(interior_count(r.segments()))
                - u64::from(interior_count(self.face_resolution(f).segments()));
        }
        let mut edges_changed = 0;
        for &e in &edges {
            let r =
                self.mesh().edge_uses(e).iter().map(|u| res_after(u.face as usize)).min().unwrap_or(Resolution::ONE);
            let old = self.edge_resolution(e);
            if r != old {
                edges_changed += 1;
            }
            samples_final = samples_final + u64::from(r.segments() - 1) - u64::from(old.segments() - 1);
        }
        check_budget(samples_final, self.sample_limit())?;

        // Lower first, one halving at a time, then raise in one step.
        loop {
            let batch: Vec<usize> =
                target.iter().filter(|&&(f, r)| self.face_resolution(f) > r).map(|&(f, _)| f).collect();
            if batch.is_empty() {
                break;
            }
            self.halve_once(&batch, filter)?;
        }
        let raise: Vec<(usize, Resolution)> =
            target.iter().copied().filter(|&(f, r)| self.face_resolution(f) < r).collect();
        if !raise.is_empty() {
            self.raise(&raise)?;
        }
        Ok(ResolutionReport {
            faces_changed: target.len(),
            edges_changed,
            samples_before,
            samples_after: self.sample_count(),
        })
    }

    /// Doubles the resolution of `faces` (saturating at the maximum).
    pub fn double_faces(&mut self, faces: &[usize]) -> Result<ResolutionReport, ColorsError> {
        let mut t = Vec::with_capacity(faces.len());
        for &f in faces {
            self.check_face(f)?;
            t.push((f, self.face_resolution(f).doubled().unwrap_or(Resolution::MAX)));
        }
        self.set_resolutions(&t)
    }

    /// Halves the resolution of `faces` (saturating at `R = 1`) with the default
    /// [`LoweringFilter`] (the lifted hat): the mean is kept, no sample leaves the old values'
    /// range, and what a raise made comes back exactly.
    pub fn halve_faces(&mut self, faces: &[usize]) -> Result<ResolutionReport, ColorsError> {
        self.halve_faces_with(faces, LoweringFilter::default())
    }

    /// [`Self::halve_faces`] with another lowering filter (to compare them).
    pub fn halve_faces_with(
        &mut self,
        faces: &[usize],
        filter: LoweringFilter,
    ) -> Result<ResolutionReport, ColorsError> {
        let mut t = Vec::with_capacity(faces.len());
        for &f in faces {
            self.check_face(f)?;
            t.push((f, self.face_resolution(f).halved()));
        }
        self.set_resolutions_with(&t, filter)
    }

    /// Sets every face's resolution from a texel density in samples per world unit
    /// (see [`resolutions_for_density`]).
    pub fn set_texel_density(&mut self, density: f64) -> Result<ResolutionReport, ColorsError> {
        let res = resolutions_for_density(self.mesh(), density)?;
        let t: Vec<(usize, Resolution)> = res.into_iter().enumerate().collect();
        self.set_resolutions(&t)
    }

    /// Halves each face of `batch` once (all above `R = 1`, distinct), filtering from the
    /// current state with `filter`.
    fn halve_once(&mut self, batch: &[usize], filter: LoweringFilter) -> Result<(), ColorsError> {
        let lowered = lower(self, batch, filter);
        let store = |v: Vec<LinearRgba>| v.into_iter().map(S::from_linear).collect::<Vec<S>>();
        let faces = lowered.faces.into_iter().map(|(f, r, v)| (f, r, store(v))).collect();
        let edges = lowered.edges.into_iter().map(|(e, r, v)| (e, r, store(v))).collect();
        self.install(faces, edges)?;
        for (v, color) in lowered.vertices {
            *self.stored_mut(SampleKey::Vertex(v)) = S::from_linear(color);
        }
        Ok(())
    }

    /// Raises each face of `raise` to its target, sampling the linear evaluator.
    fn raise(&mut self, raise: &[(usize, Resolution)]) -> Result<(), ColorsError> {
        let raised: HashMap<usize, Resolution> = raise.iter().copied().collect();
        let new_res = |f: usize| raised.get(&f).copied().unwrap_or_else(|| self.face_resolution(f));
        let mut faces = Vec::with_capacity(raise.len());
        for &(f, r) in raise {
            let mut values = Vec::new();
            for_each_interior(r.segments(), |a, b, _| {
                let bary = Barycentric::from_lattice(r.segments(), a, b);
                values.push(S::from_linear(self.eval_linear(f, bary)));
            });
            faces.push((f, r, values));
        }
        let batch: Vec<usize> = raise.iter().map(|&(f, _)| f).collect();
        let mut edges = Vec::new();
        for e in self.touched_edges(&batch) {
            let re = self.mesh().edge_uses(e).iter().map(|u| new_res(u.face as usize)).min().unwrap_or(Resolution::ONE);
            let old = self.edge_resolution(e);
            if re > old {
                let m = re.segments() / old.segments();
                let values = (1..re.segments())
                    .map(|i| {
                        let (idx, rem) = (i / m, i % m);
                        let lo = self.edge_point_value(e, idx);
                        let value: LinearRgba = if rem == 0 {
                            lo
                        } else {
                            lo.lerp(self.edge_point_value(e, idx + 1), f64::from(rem) / f64::from(m))
                        };
                        S::from_linear(value)
                    })
                    .collect();
                edges.push((e, re, values));
            }
        }
        self.install(faces, edges)
    }

    /// The distinct edges of `faces`, in increasing order.
    fn touched_edges(&self, faces: &[usize]) -> BTreeSet<usize> {
        faces.iter().flat_map(|&f| self.mesh().face_edges(f)).map(|e| e as usize).collect()
    }
}
