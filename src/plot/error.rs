//! Errors of the figure module.

use std::path::PathBuf;

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Creating, writing or renaming a file failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The drawing library failed (or panicked) while rendering.
    #[error("rendering failed: {0}")]
    Render(String),
    /// Nothing drawable: every series (and polygon) is empty once non-finite values (and
    /// non-positive values on log axes) are skipped.
    #[error("no drawable data: {0}")]
    EmptyData(String),
}

impl PlotError {
    /// Wraps any displayable drawing error as [`PlotError::Render`].
    pub(crate) fn render(e: impl std::fmt::Display) -> Self {
        PlotError::Render(e.to_string())
    }
}
