//! What changed in an atlas, as a renderer needs it to bring its copy up to date.

use super::{AtlasUpdate, StructureUpdate};

/// A change of an atlas since a renderer last saw it: texels rewritten in place, faces whose
/// atlas coordinates moved, or a new layout. Changes are applied in order; [`AtlasChange::merge`]
/// folds a later one into an earlier one.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AtlasChange {
    /// The dirty rectangles (and, for a streamed atlas, their texels) when the atlas was
    /// updated in place.
    pub update: Option<AtlasUpdate>,
    /// Faces whose atlas coordinates changed (their vertices need rewriting), sorted; after a
    /// relayout, every face.
    pub moved: Vec<u32>,
    /// The atlas was laid out again, or is new: upload it whole and rebuild the vertices.
    pub relayout: bool,
    /// The material planes' rectangles with their texels ([`crate::layers::MaterialPlanes`],
    /// in [`crate::layers::Plane::ALL`] order, made by [`super::Atlas::carried_update`]), when
    /// the scene shows them; empty when they did not change.
    pub planes: Vec<AtlasUpdate>,
}

impl AtlasChange {
    /// A new atlas (or a new document): everything is uploaded again.
    pub fn whole() -> Self {
        Self { relayout: true, ..Self::default() }
    }

    /// A relayout that moved every one of `face_count` faces.
    pub fn relayout_of(face_count: usize) -> Self {
        let all = (0..u32::try_from(face_count).unwrap_or(u32::MAX)).collect();
        Self { relayout: true, moved: all, update: None, planes: Vec::new() }
    }

    /// True when nothing changed.
    pub fn is_empty(&self) -> bool {
        !self.relayout
            && self.moved.is_empty()
            && self.update.as_ref().is_none_or(|u| u.rects.is_empty() && u.whole_levels.is_empty())
            && self.planes.iter().all(|u| u.rects.is_empty())
    }

    /// Folds `later` into this change: rectangles appended in order, moved faces united, a
    /// relayout kept, the planes' rectangles appended plane by plane.
    pub fn merge(&mut self, later: Self) {
        if self.planes.is_empty() {
            self.planes = later.planes;
        } else {
            for (mine, theirs) in self.planes.iter_mut().zip(later.planes) {
                mine.append(theirs);
            }
        }
        self.relayout |= later.relayout;
        self.moved.extend(later.moved);
        self.moved.sort_unstable();
        self.moved.dedup();
        if let Some(u) = later.update {
            self.update.get_or_insert_with(AtlasUpdate::default).append(u);
        }
    }
}

impl From<StructureUpdate> for AtlasChange {
    /// After a new layout the rectangles are dropped: everything is uploaded.
    fn from(s: StructureUpdate) -> Self {
        Self { update: (!s.relayout).then_some(s.update), moved: s.moved, relayout: s.relayout, planes: Vec::new() }
    }
}
