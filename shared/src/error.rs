//! Errors for bad input: each names the file, line or field at fault.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The OS error is part of the message and deliberately not a `source`, so that a
    /// printed error chain does not repeat it.
    #[error("{path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{0}")]
    Invalid(String),
    #[error("unknown scene `{0}`; built-in scenes: {1}")]
    UnknownScene(String, String),
}

impl SceneError {
    /// The same error, attributed to a file when it names none yet.
    pub fn in_file(self, path: &std::path::Path) -> SceneError {
        match self {
            SceneError::Invalid(message) => SceneError::Parse {
                path: path.into(),
                message,
            },
            other => other,
        }
    }
}
