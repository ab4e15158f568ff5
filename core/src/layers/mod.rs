//! Layers: a stack of paint, fill and group layers over a base material, each with a blend
//! mode, an opacity, its channels and a mask, composited into the samples the atlas shows.
//! The rules are in `core/docs/layers.md`.
//!
//! - [`LayerBlend`]: the blend modes, in linear light.
//! - [`Channel`], [`ChannelSet`], [`Material`]: the material channels and one value of each.
//! - [`SparseSamples`]: one channel of one layer, stored only where it was written.
//! - [`Layer`], [`Mask`]: one layer; [`LayerStack`]: the stack and its operations.
//! - [`MaterialPlanes`]: the composite of the other channels, laid out as the base color.
//! - [`paint_layer_from_field`], [`paint_layer_from_vertices`]: a procedural material over a
//!   whole paint layer.
//! - [`LayerUndo`]: before-images of written elements and of the stack, for undo.

mod blend;
mod channel;
mod layer;
mod planes;
mod procedural;
mod sparse;
mod stack;
mod undo;

pub use blend::{LUMINANCE, LayerBlend};
pub use channel::{Channel, ChannelSet, Material};
pub use layer::{Layer, LayerContent, LayerId, Mask, PaintChannels, blend_for, composite_over};
pub use planes::{BUMP_DEPTH_OF_RADIUS, MaterialPlanes, Plane, bump_depth};
pub use procedural::{ChannelValues, paint_layer_from_field, paint_layer_from_vertices, random_vertex_values};
pub use sparse::{SparseSamples, element_keys};
pub use stack::LayerStack;
pub use undo::{LayerUndo, StackSnapshot, StoreSnapshot};
