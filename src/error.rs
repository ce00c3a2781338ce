//! Errors and the exit codes they map to: 2 for bad input, 1 for a failed run.

use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The user's input is wrong: names the file, the key and what was expected.
    #[error("{file}: {message}")]
    Input { file: String, message: String },
    /// The work failed (I/O while writing results, an engine failure).
    #[error("{0}")]
    Run(String),
}

impl Error {
    pub fn input(file: &Path, message: impl Into<String>) -> Self {
        Error::Input {
            file: file.display().to_string(),
            message: message.into(),
        }
    }
    /// Exit status for the command line (ripgrep's convention: 1 failure, 2 bad input).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input { .. } => 2,
            Error::Run(_) => 1,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
