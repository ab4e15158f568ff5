//! Painting on the surface (pure, wasm-ready): picking through a BVH, brush stamps in world
//! space with falloff, flow and opacity, blend modes (normal, multiply, erase, blur, smudge),
//! fills, strokes with spacing and a lazy-mouse stabiliser, mirror symmetry, the eyedropper,
//! adaptive resolution while painting, coarsening, and undo/redo under a memory cap.
//!
//! **Flow and opacity.** Within a stroke every sample keeps its value from before the stroke
//! and a coverage `c` that each stamp raises by `(1 - c) * flow * falloff * pressure`; the
//! sample becomes `blend(before, brush, opacity * c)`. Overlapping stamps therefore approach
//! `opacity` and never pass it: no darker joins where stamps overlap, and a hard brush at full
//! flow paints its color exactly on the first stamp.
//!
//! **Adaptive resolution.** Before a stamp writes, every face within its radius whose sample
//! spacing (longest edge / R) is coarser than the brush needs — half the width of its soft
//! edge, at most a sixteenth of its diameter ([`Brush::needed_spacing`]) — is raised to the
//! smallest resolution that is fine enough, up to the canvas's cap. Raising is exact
//! (`MeshColors::set_resolutions`), and all faces under the brush refine together, so their
//! shared edges refine too.

mod brush;
mod bvh;
mod canvas;
mod history;
mod region;
pub mod script;

pub use brush::{BlendMode, Brush};
pub use bvh::{Bvh, Hit, Ray, closest_point_on_triangle};
pub use canvas::{Canvas, CanvasMemory, CanvasSettings, Edit, FillTarget, OptimiseProgress, StampRecord, Symmetry};
pub use history::{DEFAULT_HISTORY_BYTES, History, Snapshot};
pub use region::fill_region;
