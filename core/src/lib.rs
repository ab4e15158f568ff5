//! # meshcolors — mesh colors and their hardware-filtered texture atlas
//!
//! Mesh colors (Yuksel, Keyser, House 2010) put color samples directly on a mesh's
//! vertices, edges and faces, with a resolution chosen per face, so painting needs no UV
//! unwrapping and has no seams. This crate owns them: the mesh and its topology
//! ([`Mesh`]), the samples ([`MeshColors`]), the f64 reference filters ([`Filter`]),
//! mipmaps down to vertex colors ([`MipChain`]) and per-face resolution changes.
//! It is pure Rust with no platform code and compiles to `wasm32-unknown-unknown`; it must
//! never depend on wgpu, egui, eframe or winit (`scripts/check-dependencies.sh` checks).
//!
//! The rules it implements are written out in `core/docs/rules.md` (cited as
//! `core/docs/rules.md` §N); the math that is not obvious is in the other `core/docs/` files
//! and in the module docs beside the code.
//!
//! ## Conventions
//!
//! * **Coordinates**: right-handed, Y up (as glTF); positions in the mesh's own world
//!   units (glTF: meters), stored in f64.
//! * **Faces**: vertex index triples `(v0, v1, v2)`, counter-clockwise seen from the front.
//! * **Edges**: stored once, in the canonical direction from the lower vertex index to the
//!   higher; edge samples are numbered `1 ..= R_e - 1` from the lower vertex. A face's local
//!   edge `j` runs from its corner `j` to corner `(j+1) % 3`.
//! * **Lattice**: point `(a, b)`, `a + b <= R`, sits at `v0 + (a/R)(v1-v0) + (b/R)(v2-v0)`.
//! * **Barycentric order**: `(w0, w1, w2)` weigh `(v0, v1, v2)`; lattice `(a, b)` has
//!   weights `(1 - (a+b)/R, a/R, b/R)`.
//! * **Resolution**: segments per edge, `R = 2^k`, `1 <= R <= 1024` ([`Resolution`]).
//!   An edge's resolution is the minimum of its faces'.
//! * **Mip levels**: level 0 is the finest; level `l` has face resolutions `max(R/2^l, 1)`.
//! * **Color**: linear light, sRGB/Rec. 709 primaries, straight alpha; stored by default as
//!   [`Rgba16`] (four 16-bit unorm channels, 8 bytes per sample, error <= 1/131070).
//! * **Units of density**: texel density is in samples per world unit along an edge.

pub mod assets;
pub mod atlas;
pub mod brdf;
mod color;
mod error;
mod eval;
pub mod ground_truth;
pub mod lattice;
pub mod layers;
mod lowering;
mod mesh;
mod mesh_colors;
mod mip;
pub mod paint;
mod parallel;
pub mod procedural;
mod resample;
mod resolution;
pub mod rng;

pub use color::{ColorStorage, LinearRgba, Rgba16, Rgba32F, Rgba64F, linear_to_srgb, linear_to_srgb8, srgb_to_linear};
pub use error::{AtlasError, ColorsError, LayerError, MeshError, PaintError};
pub use eval::{AtlasFrame, Barycentric, Cell, Filter, diagonal_local_edge, locate, unrotate};
pub use glam::DVec3;
pub use lowering::LoweringFilter;
pub use mesh::{EdgeKind, EdgeUse, Mesh};
pub use mesh_colors::{DEFAULT_SAMPLE_LIMIT, LatticeRef, MeshColors, SampleKey};
pub use mip::{MipChain, VertexRule, faces_seeing, faces_seeing_resolution_change};
pub use resample::{ResolutionReport, resolutions_for_density};
pub use resolution::{MAX_LOG2_RESOLUTION, MAX_RESOLUTION, Resolution};
