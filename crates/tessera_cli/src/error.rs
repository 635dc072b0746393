//! How the command fails, and the exit code of each way.

/// A failure of a `tessera` command.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: a scene, a flag or a file the user named (exit code 2).
    #[error("{0}")]
    BadInput(String),
    /// The simulation went unstable (exit code 3).
    #[error("simulation unstable: {0}")]
    Unstable(String),
    /// Anything else: an interrupted run, a disk error (exit code 1).
    #[error("{0}")]
    Other(String),
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            Self::BadInput(_) => 2,
            Self::Unstable(_) => 3,
            Self::Other(_) => 1,
        }
    }
}

impl From<tessera_scene::SceneError> for CliError {
    fn from(e: tessera_scene::SceneError) -> Self {
        Self::BadInput(e.to_string())
    }
}

/// An I/O failure on `path`.
pub fn io(path: &std::path::Path, e: impl std::fmt::Display) -> CliError {
    CliError::Other(format!("{}: {e}", path.display()))
}
