//! Errors of the renderer.

use thiserror::Error;

/// Why a GPU operation failed.
#[derive(Debug, Error)]
pub enum RenderError {
    /// No adapter matched the request.
    #[error("no GPU adapter found: {0}")]
    NoAdapter(String),
    /// The device could not be created.
    #[error("could not create the GPU device: {0}")]
    RequestDevice(String),
    /// The adapter lacks a feature this operation needs.
    #[error("the GPU adapter does not support {0}")]
    MissingFeature(&'static str),
    /// An atlas coordinate does not fit the 16-bit vertex attribute.
    #[error("atlas coordinate {0} does not fit 16 bits; use smaller pages")]
    CoordinateOverflow(u32),
    /// The atlas is larger than the device allows.
    #[error("the atlas needs {needed} for {what}, the device allows {allowed}")]
    DeviceLimit {
        /// What was limited.
        what: &'static str,
        /// What was needed.
        needed: u32,
        /// What the device allows.
        allowed: u32,
    },
    /// Reading an image back from the GPU failed.
    #[error("reading back from the GPU failed: {0}")]
    Readback(String),
    /// A comparison path was drawn before its data was uploaded.
    #[error("{0} was not uploaded for this scene")]
    NotEnabled(&'static str),
    /// A mesh with nothing to draw.
    #[error("nothing to draw: {0}")]
    Empty(&'static str),
    /// The atlas's texels could not be made.
    #[error("the atlas: {0}")]
    Atlas(String),
}
