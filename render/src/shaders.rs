//! The WGSL sources in `shaders/`, embedded so that every build (native and wasm) carries them.

/// The atlas pipeline: nearest, bilinear, trilinear and anisotropic filtering, views, capture.
pub const MESH_ATLAS: &str = include_str!("../../shaders/mesh_atlas.wgsl");

/// The sub-texel precision probe.
pub const PRECISION_PROBE: &str = include_str!("../../shaders/precision_probe.wgsl");

/// Every shader source with its file name, for validation.
pub const ALL: &[(&str, &str)] = &[("mesh_atlas.wgsl", MESH_ATLAS), ("precision_probe.wgsl", PRECISION_PROBE)];
