//! # meshcolors-io — reading and writing meshes and mesh colors
//!
//! Pure Rust, wasm-ready, no platform code: importers return [`ImportedMesh`] (positions,
//! optional normals and linear vertex colors, triangles) and never panic on bad input; every
//! failure is an [`IoError`] with a message that says what is wrong.
//!
//! Conventions are those of `meshcolors` (right-handed, Y up, counter-clockwise faces,
//! linear-light colors); file colors in 8-bit or [0, 1] sRGB are converted to linear.

mod error;
pub mod gltf_read;
mod imported;
pub mod obj;
pub mod ply;

pub use error::IoError;
pub use gltf_read::{GltfOptions, read_gltf, read_gltf_with};
pub use imported::{FaceMaterial, ImportedMesh, Texture, Wrap};
pub use obj::read_obj;
pub use ply::read_ply;
