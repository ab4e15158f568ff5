//! Undo and redo of the canvas history, with the atlas kept in step.

use crate::color::Rgba16;
use crate::error::PaintError;
use crate::layers::LayerStack;
use crate::mesh_colors::MeshColors;
use crate::paint::history::History;
use crate::resample::ResolutionReport;

use super::{Canvas, Edit};

impl Canvas {
    /// Undoes the last step (ending a stroke in progress first). When the atlas has no room
    /// for the state it goes back to, the step stays done and the error is returned.
    pub fn undo(&mut self) -> Result<Option<Edit>, PaintError> {
        self.step_history(true)
    }

    /// Redoes the last undone step (as [`Canvas::undo`] when the atlas has no room).
    pub fn redo(&mut self) -> Result<Option<Edit>, PaintError> {
        self.step_history(false)
    }

    pub(super) fn step_history(&mut self, undo: bool) -> Result<Option<Edit>, PaintError> {
        self.check_not_optimising()?;
        let _ = self.end_stroke()?;
        let step = |h: &mut History, colors: &mut MeshColors<Rgba16>, stack: Option<&mut LayerStack>, back: bool| {
            if back { h.undo(colors, stack) } else { h.redo(colors, stack) }
        };
        let stack = self.layers.as_deref_mut().map(|l| &mut l.stack);
        let Some((res, faces)) = step(&mut self.history, self.chain.base_mut(), stack, undo)? else { return Ok(None) };
        self.keep_active_layer();
        match self.refresh(faces.clone(), res.then(ResolutionReport::default), &faces, f64::INFINITY) {
            Err(PaintError::Atlas(e)) => {
                let stack = self.layers.as_deref_mut().map(|l| &mut l.stack);
                if let Some((res, back)) = step(&mut self.history, self.chain.base_mut(), stack, !undo)? {
                    self.keep_active_layer();
                    self.refresh(back.clone(), res.then(ResolutionReport::default), &back, f64::INFINITY)?;
                }
                Err(PaintError::Atlas(e))
            }
            result => result.map(|edit| Some(self.with_compaction(edit))),
        }
    }
}
