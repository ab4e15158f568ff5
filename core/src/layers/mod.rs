//! Layers: a stack of paint and fill layers over the mesh colors, each with a blend mode,
//! an opacity and a mask, composited into what the atlas shows. This module starts with the
//! blend modes ([`LayerBlend`]); the rules are in `core/docs/layers.md`.

mod blend;

pub use blend::{LUMINANCE, LayerBlend};
