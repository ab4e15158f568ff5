//! # meshcolors-io — reading and writing meshes and mesh colors
//!
//! Pure Rust, wasm-ready, no platform code (except [`save_atomic`] and [`remove_stale_temps`], native only): importers
//! return [`ImportedMesh`] (positions, optional normals and linear vertex colors, triangles,
//! UVs and base-color textures) and never panic on bad input; every failure is an
//! [`IoError`] with a message that says what is wrong. [`import_mesh`] turns any supported
//! file into mesh colors (welding, cleaning, baking); [`export_gltf`] writes the atlas as
//! glTF for standard viewers; [`write_project`] and [`read_project`] keep the lossless document inside such a GLB.
//!
//! Conventions are those of `meshcolors` (right-handed, Y up, counter-clockwise faces,
//! linear-light colors); file colors in 8-bit or [0, 1] sRGB are converted to linear.
//! Texture coordinates follow glTF: `(0, 0)` is the top-left corner of the image's first
//! row (OBJ's `v` is flipped on import).

mod any_format;
mod bake;
mod error;
mod export;
pub mod fuzz;
mod glb;
mod gltf_read;
mod handover;
mod imported_mesh;
mod multigrid;
mod normal_height;
mod obj;
mod ply;
mod progress;
mod project;
mod project_layers;
#[cfg(not(target_arch = "wasm32"))]
mod save;
mod snapshot;
mod uri;

pub use any_format::{Format, ImportOptions, ImportReport, ResolutionChoice, import_document, import_mesh, read_any};
pub use bake::ImportedChannels;
pub use error::IoError;
pub use export::{
    COORD_ATTRIBUTE, DEFAULT_EXPORT_PADDING, EXACT_FILTERING_EXTENSION, Export, ExportContent, ExportLayout,
    ExportOptions, ExportReport, ExportedFile, LOD_ATTRIBUTE, MaterialReport, MaterialSource, ViewerReport,
    corner_bleed, encode_png, export_atlas, export_gltf, export_gltf_of_chain, export_gltf_of_chain_with, image_size,
    level_png, mip_bleed,
};
pub use glb::{Glb, read_glb, write_glb};
pub use gltf_read::{GltfOptions, read_gltf, read_gltf_with};
pub use handover::ProjectParts;
pub use imported_mesh::{CornerFrame, FaceMaterial, FacePbr, ImportedMesh, Texture, Wrap};
pub use normal_height::{HeightReport, SCREEN_LENGTH_OF_RADIUS};
pub use obj::read_obj;
pub use ply::read_ply;
pub use progress::Progress;
pub use project::{
    Project, ProjectRef, fnv1a64, is_project, read_project, write_project, write_project_ref, write_project_ref_with,
};
#[cfg(not(target_arch = "wasm32"))]
pub use save::{remove_stale_temps, save_atomic};
pub use snapshot::{JournalWriter, SnapshotRecord, is_journal, read_journal};
