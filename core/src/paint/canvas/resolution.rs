//! Resolution changes of faces and the atlas that follows them (growing, compacting).

use crate::atlas::AtlasChange;
use crate::error::PaintError;
use crate::mip::faces_seeing_resolution_change;
use crate::paint::history::Snapshot;
use crate::resample::ResolutionReport;
use crate::resolution::Resolution;

use super::{Canvas, Edit};

impl Canvas {
    /// Repacks the atlas's blocks ([`Atlas::compact`]) when resolution changes left it more
    /// than [`CanvasSettings::max_atlas_waste`] times larger than they need (a relayout:
    /// every face moves, keeping its partner). Called between steps, never within a stroke.
    pub(super) fn compact_atlas(&mut self) -> Edit {
        let max_waste = self.settings.max_atlas_waste;
        let Some((atlas, _, _)) = &mut self.atlas else { return Edit::default() };
        match atlas.compact(&self.chain, max_waste) {
            Ok(true) => {
                Edit { atlas: AtlasChange::relayout_of(self.chain.base().mesh().face_count()), ..Edit::default() }
            }
            Ok(false) => Edit::default(),
            Err(e) => Edit { warning: Some(format!("the atlas could not be compacted ({e})")), ..Edit::default() },
        }
    }

    /// `edit` and, when the atlas was compacted after it, the relayout.
    pub(super) fn with_compaction(&mut self, mut edit: Edit) -> Edit {
        let compaction = self.compact_atlas();
        if compaction.atlas.relayout || compaction.warning.is_some() {
            edit.merge(compaction);
        }
        edit
    }

    /// Sets face resolutions (one undo step).
    pub fn set_resolutions(&mut self, targets: &[(usize, Resolution)]) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        let _ = self.end_stroke()?;
        let mut before = Snapshot::default();
        for &(f, _) in targets {
            self.chain.base().check_face(f)?;
            #[expect(clippy::cast_possible_truncation, reason = "face index")]
            before.record_face_with_boundary(self.chain.base(), f as u32);
        }
        let report = self.chain.base_mut().set_resolutions(targets)?;
        if report.faces_changed == 0 {
            return Ok(Edit::default());
        }
        #[expect(clippy::cast_possible_truncation, reason = "face index")]
        let faces: Vec<u32> = targets.iter().map(|&(f, _)| f as u32).collect();
        let edit = self.refresh_structure(&faces, report, &before)?;
        self.history.push("resolution", before);
        Ok(self.with_compaction(edit))
    }

    /// Brings the chain and the atlas up to date after the resolutions of `faces` changed,
    /// compacting the atlas at once where the step's compaction would (without writing the
    /// moved blocks first); when the atlas cannot take the change, restores `before` (the state before it), brings
    /// them back to it and returns the error: the document is then as it was.
    pub(super) fn refresh_structure(
        &mut self,
        faces: &[u32],
        report: ResolutionReport,
        before: &Snapshot,
    ) -> Result<Edit, PaintError> {
        let mesh = self.mesh().clone();
        let seeing = faces_seeing_resolution_change(&mesh, faces);
        match self.refresh(seeing, Some(report), faces, self.settings.max_atlas_waste) {
            Err(PaintError::Atlas(e)) => {
                let (_, mut back) = before.restore(self.chain.base_mut())?;
                back.extend(faces);
                back.sort_unstable();
                back.dedup();
                self.refresh(back, Some(ResolutionReport::default()), faces, f64::INFINITY)?;
                Err(PaintError::Atlas(e))
            }
            result => result,
        }
    }
}
