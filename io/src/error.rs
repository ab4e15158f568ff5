//! Import and export errors.

use thiserror::Error;

/// Why a file could not be read or written. A failed import returns nothing partial.
#[derive(Debug, Error)]
pub enum IoError {
    /// The file is not in the format it claims, or is damaged.
    #[error("{format} file is malformed: {detail}")]
    Malformed {
        /// The format ("PLY", "OBJ", "glTF", ...).
        format: &'static str,
        /// What is wrong, with a position where one is known.
        detail: String,
    },
    /// The file ends before the data it announces.
    #[error("{format} file is truncated: {detail}")]
    Truncated {
        /// The format.
        format: &'static str,
        /// What was expected.
        detail: String,
    },
    /// A feature of the format this reader does not support.
    #[error("{format}: unsupported {detail}")]
    Unsupported {
        /// The format.
        format: &'static str,
        /// What is unsupported.
        detail: String,
    },
    /// The mesh the file describes is not valid (NaN position, index out of range, ...).
    #[error("the mesh is invalid: {0}")]
    Mesh(#[from] meshcolors::MeshError),
    /// An error of the mesh colors.
    #[error(transparent)]
    Colors(#[from] meshcolors::ColorsError),
    /// The export could not be made (an atlas over the limits, a level that does not exist, ...).
    #[error("export failed: {0}")]
    Export(String),
    /// The caller asked the operation to stop (see [`crate::Progress`]); nothing was written.
    #[error("cancelled")]
    Cancelled,
    /// An operating-system I/O error.
    #[error("I/O error: {0}")]
    Os(#[from] std::io::Error),
}
