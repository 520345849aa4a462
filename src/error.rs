//! Errors a user can cause, and the exit codes the CLI gives them.

use std::fmt;
use std::path::{Path, PathBuf};

/// Everything that can stop a glint command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file that cannot be read, parsed or validated.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A bad command-line value (zero image size, unknown output format...).
    #[error("{0}")]
    Usage(String),
    /// No Vulkan adapter, when the GPU path was demanded with `--gpu`.
    #[error("{0}")]
    NoAdapter(String),
    /// A scene that validates but does not fit the device (buffer limits).
    #[error("{0}")]
    DeviceLimits(String),
    /// A wgpu error: device lost, out of memory, shader failure.
    #[error("GPU error: {0}")]
    Gpu(String),
    /// An I/O failure writing output.
    #[error("{0}")]
    Io(String),
}

impl Error {
    /// The process exit code: 2 for bad input (scene, flags, a demanded
    /// device that does not exist), 1 for failures of the machine.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Scene(_) | Error::Usage(_) | Error::NoAdapter(_) | Error::DeviceLimits(_) => 2,
            Error::Gpu(_) | Error::Io(_) => 1,
        }
    }
}

/// A problem in a scene file, located by line and column where the input
/// has them. Displays as `file:line:col: message` on one line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError {
    /// The scene file.
    pub path: PathBuf,
    /// 1-based line and column, when known.
    pub location: Option<(usize, usize)>,
    /// What is wrong and, where it helps, what to write instead.
    pub message: String,
}

impl SceneError {
    /// An error at byte offset `offset` of `source`, or with no location.
    pub fn at(path: &Path, source: &str, offset: Option<usize>, message: impl Into<String>) -> Self {
        Self { path: path.to_path_buf(), location: offset.map(|o| line_column(source, o)), message: message.into() }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Some((line, col)) => write!(f, "{}:{}:{}: {}", self.path.display(), line, col, self.message),
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for SceneError {}

/// 1-based line and column (in characters) of byte offset `offset`.
pub fn line_column(source: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(source.len());
    while !source.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before[line_start..].chars().count() + 1;
    (line, col)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based() {
        let s = "a = 1\nbb = 2\n";
        assert_eq!(line_column(s, 0), (1, 1));
        assert_eq!(line_column(s, 6), (2, 1));
        assert_eq!(line_column(s, 9), (2, 4));
    }
}
