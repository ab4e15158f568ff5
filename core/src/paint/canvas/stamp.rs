//! One stamp: the samples under it, refining the faces it needs finer, the blend modes
//! (paint, blur, smudge) and the refresh of mips and atlas for what it changed.

use crate::color::{ColorStorage, LinearRgba, Rgba16};
use crate::error::PaintError;
use crate::lattice::lattice_points;
use crate::layers::Channel;
use crate::mesh_colors::{LatticeRef, SampleKey};
use crate::mip::faces_seeing;
use crate::paint::brush::{BlendMode, Brush};
use crate::resample::ResolutionReport;
use crate::resolution::Resolution;
use glam::DVec3;
use std::collections::HashMap;

use super::{Canvas, Edit, StampRecord, StampUndo, StrokeState, Under};

impl Canvas {
    /// The samples of `faces` within `radius` of `center` (deduplicated), with strength.
    pub(super) fn samples_under(
        &self,
        faces: &[u32],
        center: DVec3,
        normal: DVec3,
        radius: f64,
        brush: &Brush,
    ) -> Vec<Under> {
        let colors = self.chain.base();
        let mesh = colors.mesh();
        let mut out: Vec<Under> = Vec::new();
        for &f in faces {
            let fu = f as usize;
            let r = colors.face_resolution(fu).segments();
            let [p0, p1, p2] = mesh.face_positions(fu);
            let fv = mesh.faces()[fu];
            let rf = f64::from(r);
            for (a, b) in lattice_points(r) {
                let Ok(LatticeRef::Stored(key)) = colors.lattice_ref(fu, a, b) else { continue };
                let (wa, wb) = (f64::from(a) / rf, f64::from(b) / rf);
                let position = p0 + (p1 - p0) * wa + (p2 - p0) * wb;
                let d = position.distance(center);
                if d > radius {
                    continue;
                }
                if let Some(cutoff) = brush.normal_cutoff {
                    let n = self.normals[fv[0] as usize] * (1.0 - wa - wb)
                        + self.normals[fv[1] as usize] * wa
                        + self.normals[fv[2] as usize] * wb;
                    if n.try_normalize().unwrap_or(normal).dot(normal.try_normalize().unwrap_or(DVec3::Z)) < cutoff {
                        continue;
                    }
                }
                out.push(Under { key, position, strength: brush.falloff(d, radius) });
            }
        }
        out.sort_unstable_by_key(|u| u.key);
        out.dedup_by_key(|u| u.key);
        out
    }

    /// Raises faces under a stamp whose sample spacing is coarser than the brush needs.
    pub(super) fn refine_for(
        &mut self,
        st: &mut StrokeState,
        faces: &[u32],
        radius: f64,
        mut undo: Option<&mut StampUndo>,
    ) -> Result<Option<(ResolutionReport, Vec<u32>)>, PaintError> {
        let Some(cap) = self.settings.adaptive_cap else { return Ok(None) };
        let needed = st.brush.needed_spacing(radius);
        let mesh = self.mesh().clone();
        let colors = self.chain.base();
        let targets: Vec<(usize, Resolution)> = faces
            .iter()
            .filter_map(|&f| {
                let longest = mesh.longest_edge(f as usize);
                let want = Resolution::at_least(longest / needed).min(cap);
                (want > colors.face_resolution(f as usize)).then_some((f as usize, want))
            })
            .collect();
        if targets.is_empty() {
            return Ok(None);
        }
        for &(f, _) in &targets {
            #[expect(clippy::cast_possible_truncation, reason = "face index")]
            st.before.record_face_with_boundary(self.chain.base(), f as u32);
            if let Some(u) = undo.as_deref_mut() {
                #[expect(clippy::cast_possible_truncation, reason = "face index")]
                u.before.record_face_with_boundary(self.chain.base(), f as u32);
            }
        }
        let report = self.chain.base_mut().set_resolutions(&targets)?;
        #[expect(clippy::cast_possible_truncation, reason = "face index")]
        let changed = targets.iter().map(|&(f, _)| f as u32).collect();
        Ok(Some((report, changed)))
    }

    /// One stamp. A stamp that refines faces records what it changes: when the atlas has no
    /// room for the refined faces (its texture limits), the stamp is taken back and painted
    /// again at the resolution the faces had, with a warning, so that painting goes on and
    /// the atlas always matches the samples.
    pub(super) fn apply_stamp(
        &mut self,
        st: &mut StrokeState,
        center: DVec3,
        normal: DVec3,
        pressure: f64,
    ) -> Result<Edit, PaintError> {
        let refining = self.settings.adaptive_cap.is_some();
        let mut undo = refining.then(StampUndo::default);
        let smudge_before = st.smudge.clone();
        match self.paint_stamp(st, center, normal, pressure, refining, undo.as_mut()) {
            Err(PaintError::Atlas(e)) if undo.as_ref().is_some_and(|u| !u.refined.is_empty()) => {
                let undo = undo.expect("checked");
                for (key, entry) in undo.touched.into_iter().rev() {
                    match entry {
                        Some(e) => st.touched.insert(key, e),
                        None => st.touched.remove(&key),
                    };
                }
                st.smudge = smudge_before;
                let stack = self.layers.as_deref_mut().map(|l| &mut l.stack);
                let (_, mut faces) = undo.before.restore_with(self.chain.base_mut(), stack)?;
                faces.extend(&undo.refined);
                faces.sort_unstable();
                faces.dedup();
                // What went back to the GPU too, then the stamp painted at the resolution it has.
                let mut edit = self.refresh(faces, Some(ResolutionReport::default()), &undo.refined, f64::INFINITY)?;
                edit.resolution = None;
                edit.merge(self.paint_stamp(st, center, normal, pressure, false, None)?);
                edit.warning =
                    Some(format!("no room in the atlas to refine here ({e}): painted at the current resolution"));
                Ok(edit)
            }
            result => result,
        }
    }

    pub(super) fn paint_stamp(
        &mut self,
        st: &mut StrokeState,
        center: DVec3,
        normal: DVec3,
        pressure: f64,
        refining: bool,
        mut undo: Option<&mut StampUndo>,
    ) -> Result<Edit, PaintError> {
        let brush = st.brush;
        let radius = brush.radius * if brush.pressure_size { pressure.max(1e-3) } else { 1.0 };
        let alpha = if brush.pressure_opacity { pressure } else { 1.0 };
        let mut changed: Vec<SampleKey> = Vec::new();
        let mut structure = None::<ResolutionReport>;
        let mut refined: Vec<u32> = Vec::new();
        for (image, (c, n)) in self.settings.symmetry.images(center, normal).into_iter().enumerate() {
            let faces = self.faces_near(c, radius);
            if refining && let Some((report, faces)) = self.refine_for(st, &faces, radius, undo.as_deref_mut())? {
                structure = Some(match structure {
                    None => report,
                    Some(mut total) => {
                        total.faces_changed += report.faces_changed;
                        total.edges_changed += report.edges_changed;
                        total.samples_after = report.samples_after;
                        total
                    }
                });
                refined.extend(faces);
            }
            let under = self.samples_under(&faces, c, n, radius, &brush);
            if self.layers.is_some() && self.settings.paint_mask.is_some() {
                for (key, value) in self.mask_updates(st, &under, alpha, undo.as_deref_mut()) {
                    self.mask_write(&mut st.before, undo.as_deref_mut().map(|u| &mut u.before), key, value)?;
                    changed.push(key);
                }
                continue;
            }
            if self.layers.is_some() {
                let updates: Vec<(Channel, SampleKey, LinearRgba)> = match brush.mode {
                    BlendMode::Normal | BlendMode::Multiply | BlendMode::Erase => {
                        self.layer_blend_updates(st, &under, alpha, undo.as_deref_mut())
                    }
                    BlendMode::Blur => self
                        .blur_updates(&brush, &under, c, n, radius, alpha)?
                        .into_iter()
                        .map(|(k, v)| (Channel::BaseColor, k, v))
                        .collect(),
                    BlendMode::Smudge => self
                        .smudge_updates(st, image, &under, c, radius, alpha)?
                        .into_iter()
                        .map(|(k, v)| (Channel::BaseColor, k, v))
                        .collect(),
                };
                for (channel, key, value) in updates {
                    self.layer_write(&mut st.before, undo.as_deref_mut().map(|u| &mut u.before), channel, key, value)?;
                    changed.push(key);
                }
                continue;
            }
            let updates = match brush.mode {
                BlendMode::Normal | BlendMode::Multiply | BlendMode::Erase => {
                    self.blend_updates(st, &under, alpha, undo.as_deref_mut())?
                }
                BlendMode::Blur => self.blur_updates(&brush, &under, c, n, radius, alpha)?,
                BlendMode::Smudge => self.smudge_updates(st, image, &under, c, radius, alpha)?,
            };
            for (key, value) in updates {
                st.before.record_key(self.chain.base(), key);
                if let Some(u) = undo.as_deref_mut() {
                    u.before.record_key(self.chain.base(), key);
                }
                self.chain.base_mut().set(key, value)?;
                changed.push(key);
            }
        }
        if let Some(u) = undo {
            u.refined.clone_from(&refined);
        }
        let mut edit = self.finish(&changed, structure, &refined)?;
        edit.stamps = self
            .settings
            .symmetry
            .images(center, normal)
            .into_iter()
            .map(|(center, normal)| StampRecord { center, normal, radius })
            .collect();
        Ok(edit)
    }

    /// New values of the samples `under` a normal, multiply or erase stamp: each keeps its
    /// value from before the stroke and a coverage that the stamp raises by its flow.
    pub(super) fn blend_updates(
        &self,
        st: &mut StrokeState,
        under: &[Under],
        alpha: f64,
        mut undo: Option<&mut StampUndo>,
    ) -> Result<Vec<(SampleKey, LinearRgba)>, PaintError> {
        let brush = st.brush;
        let mut out = Vec::with_capacity(under.len());
        for u in under {
            if brush.flow * u.strength * alpha <= 0.0 {
                continue;
            }
            let current = Rgba16::from_linear(self.chain.base().get(u.key)?);
            let Some((orig, k)) = stamp_weight(st, undo.as_deref_mut(), u, alpha, current) else { continue };
            let orig = orig.to_linear();
            out.push((u.key, brush.mode.apply(orig, brush.color, self.settings.base_color, k)));
        }
        Ok(out)
    }

    /// New values of the samples `under` a blur stamp at `c`: each moves towards the mean of
    /// the samples within a quarter of the radius.
    pub(super) fn blur_updates(
        &self,
        brush: &Brush,
        under: &[Under],
        c: DVec3,
        n: DVec3,
        radius: f64,
        alpha: f64,
    ) -> Result<Vec<(SampleKey, LinearRgba)>, PaintError> {
        let wide = self.samples_under(
            &self.faces_near(c, radius * 1.25),
            c,
            n,
            radius * 1.25,
            &Brush { normal_cutoff: brush.normal_cutoff, ..*brush },
        );
        let reach = radius / 4.0;
        let grid = SpatialHash::new(&wide, reach);
        let mut updates = Vec::with_capacity(under.len());
        for u in under {
            let a = brush.flow * u.strength * alpha;
            if a <= 0.0 {
                continue;
            }
            let (mut sum, mut count) = (LinearRgba::ZERO, 0.0);
            grid.for_each_near(u.position, reach, |i| {
                sum += self.paint_target_value(wide[i].key).unwrap_or(LinearRgba::ZERO);
                count += 1.0;
            });
            if count > 1.0 {
                let current = self.paint_target_value(u.key)?;
                updates.push((u.key, current.lerp(sum * (1.0 / count), a)));
            }
        }
        Ok(updates)
    }

    /// New values of the samples `under` a smudge stamp at `c`: the brush carries a picture
    /// of the surface (the samples under the last stamp, at their offsets from its centre),
    /// and each sample moves towards the carried color at its own offset from this centre:
    /// the surface is dragged along the stroke, an edge stays an edge. The carried picture
    /// then picks up [`SMUDGE_PICKUP`] of what is under the brush now. (It used to carry one
    /// color, the mean under the brush, which every sample moved towards: a smudge along an
    /// edge washed both sides out to their mean.)
    pub(super) fn smudge_updates(
        &self,
        st: &mut StrokeState,
        image: usize,
        under: &[Under],
        c: DVec3,
        radius: f64,
        alpha: f64,
    ) -> Result<Vec<(SampleKey, LinearRgba)>, PaintError> {
        let brush = st.brush;
        if st.smudge.len() <= image {
            st.smudge.resize(image + 1, None);
        }
        let carried = st.smudge[image].take();
        let mut updates = Vec::new();
        let mut picture = Vec::with_capacity(under.len());
        for u in under {
            let current = self.paint_target_value(u.key)?;
            let offset = u.position - c;
            let Some(from) = carried.as_ref().and_then(|p| p.at(offset)) else {
                picture.push((offset, current));
                continue;
            };
            let a = brush.flow * u.strength * alpha;
            let after = if a > 0.0 {
                let v = current.lerp(from, a.min(1.0));
                updates.push((u.key, v));
                v
            } else {
                current
            };
            picture.push((offset, from.lerp(after, SMUDGE_PICKUP)));
        }
        st.smudge[image] = (!picture.is_empty()).then(|| SmudgePatch::new(picture, radius));
        Ok(updates)
    }

    /// Refreshes the mip chain and the atlas after base samples `changed` (and possibly the
    /// resolutions of `refined` faces) changed.
    pub(super) fn finish(
        &mut self,
        changed: &[SampleKey],
        resolution: Option<ResolutionReport>,
        refined: &[u32],
    ) -> Result<Edit, PaintError> {
        let (mut vs, mut es, mut fs) = (Vec::new(), Vec::new(), Vec::new());
        for &k in changed {
            match k {
                SampleKey::Vertex(v) => vs.push(v),
                SampleKey::Edge { edge, .. } => es.push(edge),
                SampleKey::Face { face, .. } => fs.push(face),
            }
        }
        vs.sort_unstable();
        vs.dedup();
        es.sort_unstable();
        es.dedup();
        fs.extend(refined);
        fs.sort_unstable();
        fs.dedup();
        let mesh = self.mesh().clone();
        es.extend(refined.iter().flat_map(|&f| mesh.face_edges(f as usize)));
        es.sort_unstable();
        es.dedup();
        let faces = faces_seeing(&mesh, &vs, &es, &fs);
        self.refresh(faces, resolution, refined, f64::INFINITY)
    }

    /// Brings the mip chain and the atlas up to date: `faces` see changed samples (and
    /// include every face of `changed`, whose resolution changed). A resolution change that
    /// leaves the atlas more than `max_waste` times larger than its blocks need compacts it
    /// at once (infinite within a stroke, whose compaction waits for its end).
    pub(super) fn refresh(
        &mut self,
        faces: Vec<u32>,
        resolution: Option<ResolutionReport>,
        changed: &[u32],
        max_waste: f64,
    ) -> Result<Edit, PaintError> {
        if faces.is_empty() {
            return Ok(Edit::default());
        }
        self.composite(&faces)?;
        let levels_before = self.chain.level_count();
        let per_level = self.chain.update(&faces)?;
        let mut edit = Edit { faces, resolution, ..Edit::default() };
        if let Some((atlas, _, _)) = &mut self.atlas {
            if resolution.is_some() || levels_before != self.chain.level_count() {
                let s = atlas.update_structure_within(&self.chain, changed, &per_level, max_waste)?;
                edit.atlas = s.into();
            } else {
                edit.atlas.update = Some(atlas.update(&self.chain, &per_level)?);
            }
        }
        let faces = std::mem::take(&mut edit.faces);
        self.refresh_planes(&faces, &mut edit)?;
        edit.faces = faces;
        Ok(edit)
    }
}

/// Raises the stroke's coverage of `key` by a stamp of flow `a` (recording the previous
/// state in `undo`); `before` is the sample's value from before the stroke, kept on its first
/// stamp. Returns the value before the stroke and the coverage now.
pub(super) fn raise_coverage(
    st: &mut StrokeState,
    undo: Option<&mut StampUndo>,
    key: SampleKey,
    a: f64,
    before: Rgba16,
) -> (Rgba16, f64) {
    if let Some(undo) = undo {
        undo.touched.push((key, st.touched.get(&key).copied()));
    }
    let entry = st.touched.entry(key).or_insert((before, 0.0));
    entry.1 += (1.0 - entry.1) * a;
    *entry
}

/// What a normal, multiply or erase stamp does to the sample `u`: raises the stroke's coverage
/// there by the brush's flow times `u`'s strength and `alpha` ([`raise_coverage`], `before`
/// being the sample's value from before the stroke) and returns that value and the brush's
/// opacity times the coverage now; `None` where the stamp does not reach.
pub(super) fn stamp_weight(
    st: &mut StrokeState,
    undo: Option<&mut StampUndo>,
    u: &Under,
    alpha: f64,
    before: Rgba16,
) -> Option<(Rgba16, f64)> {
    let a = st.brush.flow * u.strength * alpha;
    if a <= 0.0 {
        return None;
    }
    let (orig, coverage) = raise_coverage(st, undo, u.key, a, before);
    Some((orig, st.brush.opacity * coverage))
}

/// How much of what is under the smudge brush its carried picture takes on at each stamp.
const SMUDGE_PICKUP: f64 = 0.3;

/// The picture a smudge brush carries: colors at offsets from the centre of the stamp
/// that picked them up.
#[derive(Debug, Clone)]
pub(super) struct SmudgePatch {
    colors: Vec<LinearRgba>,
    grid: SpatialHash,
    reach: f64,
}

impl SmudgePatch {
    pub(super) fn new(picture: Vec<(DVec3, LinearRgba)>, radius: f64) -> Self {
        let reach = radius / 4.0;
        let (offsets, colors): (Vec<DVec3>, Vec<LinearRgba>) = picture.into_iter().unzip();
        Self { colors, grid: SpatialHash::over(offsets, reach), reach }
    }

    /// The carried color nearest `offset` (within a quarter of the radius), if any.
    pub(super) fn at(&self, offset: DVec3) -> Option<LinearRgba> {
        let mut best: Option<(f64, usize)> = None;
        self.grid.for_each_near(offset, self.reach, |i| {
            let d = self.grid.positions[i].distance_squared(offset);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, i));
            }
        });
        best.map(|(_, i)| self.colors[i])
    }
}

/// A uniform grid over sample positions for radius queries.
#[derive(Debug, Clone)]
pub(super) struct SpatialHash {
    cell: f64,
    cells: HashMap<(i64, i64, i64), Vec<usize>>,
    positions: Vec<DVec3>,
}

impl SpatialHash {
    pub(super) fn new(samples: &[Under], cell: f64) -> Self {
        Self::over(samples.iter().map(|s| s.position).collect(), cell)
    }

    pub(super) fn over(positions: Vec<DVec3>, cell: f64) -> Self {
        let cell = cell.max(1e-12);
        let mut cells: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
        for (i, p) in positions.iter().enumerate() {
            cells.entry(Self::key(*p, cell)).or_default().push(i);
        }
        Self { cell, cells, positions }
    }

    #[expect(clippy::cast_possible_truncation, reason = "grid cell indices")]
    pub(super) fn key(p: DVec3, cell: f64) -> (i64, i64, i64) {
        ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64, (p.z / cell).floor() as i64)
    }

    pub(super) fn for_each_near(&self, p: DVec3, r: f64, mut visit: impl FnMut(usize)) {
        let (x, y, z) = Self::key(p, self.cell);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = self.cells.get(&(x + dx, y + dy, z + dz)) {
                        for &i in list {
                            if self.positions[i].distance(p) <= r {
                                visit(i);
                            }
                        }
                    }
                }
            }
        }
    }
}
