//! The WGSL sources in `shaders/`, embedded so that every build (native and wasm) carries them.
//! The mesh pipelines are `common.wgsl` followed by one path's file.

/// The atlas pipeline: nearest, bilinear, trilinear and anisotropic filtering.
pub const MESH_ATLAS: &str =
    concat!(include_str!("../../shaders/common.wgsl"), include_str!("../../shaders/mesh_atlas.wgsl"));

/// The software mesh color filter (comparison path).
pub const MESH_SOFTWARE: &str =
    concat!(include_str!("../../shaders/common.wgsl"), include_str!("../../shaders/mesh_software.wgsl"));

/// The plain UV texture with hardware trilinear (baseline).
pub const PLAIN_UV: &str =
    concat!(include_str!("../../shaders/common.wgsl"), include_str!("../../shaders/plain_uv.wgsl"));

/// Copies a viewport image into a render pass.
pub const BLIT: &str = include_str!("../../shaders/blit.wgsl");

/// The sub-texel precision probe.
pub const PRECISION_PROBE: &str = include_str!("../../shaders/precision_probe.wgsl");

/// Every shader module with a name, for validation.
pub const MODULES: &[(&str, &str)] = &[
    ("mesh_atlas", MESH_ATLAS),
    ("mesh_software", MESH_SOFTWARE),
    ("plain_uv", PLAIN_UV),
    ("precision_probe", PRECISION_PROBE),
    ("blit", BLIT),
];

/// Every file in `shaders/` that the modules are made of.
pub const FILES: &[&str] =
    &["blit.wgsl", "common.wgsl", "mesh_atlas.wgsl", "mesh_software.wgsl", "plain_uv.wgsl", "precision_probe.wgsl"];
