//! # meshcolors-io — reading and writing meshes and mesh colors
//!
//! Pure Rust, wasm-ready, no platform code (except [`save`], native only): importers
//! return [`ImportedMesh`] (positions, optional normals and linear vertex colors, triangles,
//! UVs and base-color textures) and never panic on bad input; every failure is an
//! [`IoError`] with a message that says what is wrong. [`import_mesh`] turns any supported
//! file into mesh colors (welding, cleaning, baking); [`export_gltf`] writes the atlas as
//! glTF for standard viewers; [`project`] is the lossless document inside such a GLB.
//!
//! Conventions are those of `meshcolors` (right-handed, Y up, counter-clockwise faces,
//! linear-light colors); file colors in 8-bit or [0, 1] sRGB are converted to linear.
//! Texture coordinates follow glTF: `(0, 0)` is the top-left corner of the image's first
//! row (OBJ's `v` is flipped on import).

pub mod bake;
mod error;
pub mod export;
pub mod fuzz;
pub mod glb;
pub mod gltf_read;
pub mod handover;
pub mod import;
mod imported;
pub mod obj;
pub mod ply;
mod progress;
pub mod project;
#[cfg(not(target_arch = "wasm32"))]
pub mod save;
pub mod snapshot;
mod uri;

pub use error::IoError;
pub use export::{
    Export, ExportContent, ExportLayout, ExportOptions, ExportReport, ExportedFile, ViewerReport, export_gltf,
};
pub use gltf_read::{GltfOptions, read_gltf, read_gltf_with};
pub use handover::ProjectParts;
pub use import::{Format, ImportOptions, ImportReport, ResolutionChoice, import_mesh, read_any};
pub use imported::{FaceMaterial, ImportedMesh, Texture, Wrap};
pub use obj::read_obj;
pub use ply::read_ply;
pub use progress::Progress;
pub use project::{Project, ProjectRef, read_project, write_project, write_project_ref, write_project_ref_with};
