//! The WGSL sources in `shaders/`, embedded so that every build (native and wasm) carries them.

/// The atlas pipeline: nearest, bilinear, trilinear and anisotropic filtering, views, capture.
pub const MESH_ATLAS: &str = include_str!("../../shaders/mesh_atlas.wgsl");

/// Every shader source with its file name, for validation.
pub const ALL: &[(&str, &str)] = &[("mesh_atlas.wgsl", MESH_ATLAS)];
