//! The last stage: files reviewers and structural tools take away. GLB for viewers
//! ([`gltf`]), CSV of nodes and bars for analysis programs ([`csv`]).

pub mod csv;
pub mod gltf;
pub mod members;
#[cfg(not(target_arch = "wasm32"))]
pub mod meshopt;
pub mod metadata;
pub mod read;
pub mod read_ext;

use thiserror::Error;

pub use self::csv::{
    model_parts, read_bars_csv, read_nodes_csv, write_bars_csv, write_nodes_csv, BarRow, NodeRow,
};
pub use self::gltf::{frame_glb, model_glb, write_glb, ColorBy, GlbModel, GlbOptions, Members};
pub use self::read::{read_gltf, Imported, PropertyTable, ReadError};

/// Errors of the export stage.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ExportError {
    /// Nothing to write.
    #[error("the frame has no nodes")]
    Empty,
    /// GLB lengths are 32-bit.
    #[error("the GLB would be {bytes} bytes, more than the 4 GiB the format allows")]
    TooLarge {
        /// Size it would have.
        bytes: usize,
    },
    /// Not available in this build.
    #[error("{0}")]
    Unsupported(String),
    /// Serialising failed.
    #[error("serialising: {0}")]
    Json(String),
    /// CSV writing or reading failed.
    #[error("csv line {line}: {message}")]
    Csv {
        /// 1-based line (0 when unknown).
        line: u64,
        /// What went wrong.
        message: String,
    },
}
