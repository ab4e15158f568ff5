//! Filling a face, a region or the whole mesh with one color.

use crate::color::LinearRgba;
use crate::error::PaintError;
use crate::lattice::lattice_points;
use crate::layers::Channel;
use crate::mesh_colors::LatticeRef;
use crate::paint::brush::BlendMode;
use crate::paint::history::Snapshot;

use super::{Canvas, Edit, FillTarget};

impl Canvas {
    /// Fills a face, a region or the whole mesh with `color` at `opacity` (one undo step).
    pub fn fill(&mut self, target: FillTarget, color: LinearRgba, opacity: f64) -> Result<Edit, PaintError> {
        self.check_not_optimising()?;
        if !(color.is_finite() && opacity.is_finite() && (0.0..=1.0).contains(&opacity)) {
            return Err(PaintError::InvalidInput("fill color must be finite and opacity within [0, 1]"));
        }
        let mesh = self.mesh().clone();
        let faces: Vec<u32> = match target {
            FillTarget::Face(f) => {
                self.chain.base().check_face(f as usize)?;
                vec![f]
            }
            FillTarget::Region { face, .. } => {
                self.chain.base().check_face(face as usize)?;
                Vec::new()
            }
            #[expect(clippy::cast_possible_truncation, reason = "face count < u32::MAX")]
            FillTarget::Mesh => (0..mesh.face_count() as u32).collect(),
        };
        let mut keys = match target {
            FillTarget::Region { face, bary, tolerance } => {
                if !tolerance.is_finite() {
                    return Err(PaintError::InvalidInput("the fill tolerance must be a finite number"));
                }
                crate::paint::region::fill_region(self.chain.base(), face, bary, tolerance)
            }
            _ => Vec::new(),
        };
        for &f in &faces {
            let r = self.chain.base().face_resolution(f as usize).segments();
            for (a, b) in lattice_points(r) {
                if let Ok(LatticeRef::Stored(k)) = self.chain.base().lattice_ref(f as usize, a, b) {
                    keys.push(k);
                }
            }
        }
        keys.sort_unstable();
        keys.dedup();
        let _ = self.end_stroke()?;
        let mut before = Snapshot::default();
        for &k in &keys {
            if self.layers.is_some() {
                let current = self.layer_value(Channel::BaseColor, k);
                let value = BlendMode::Normal.apply_on_layer(current, color, opacity);
                self.layer_write(&mut before, None, Channel::BaseColor, k, value)?;
                continue;
            }
            before.record_key(self.chain.base(), k);
            let current = self.chain.base().get(k)?;
            self.chain.base_mut().set(k, current.lerp(color, opacity))?;
        }
        self.history.push("fill", before);
        self.finish(&keys, None, &[])
    }
}
