//! Errors a user can cause, and the exit codes the CLI gives them.

use std::borrow::Cow;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The error that caused another (an I/O, image, TOML, mesh, wgpu or
/// windowing error), kept so that [`std::error::Error::source`] reaches it.
/// What users read is the one line of the holder's message, which mostly
/// quotes the cause's text already.
pub type Cause = Box<dyn std::error::Error + Send + Sync + 'static>;

/// A [`Cause`] that can be shared, for the errors that are `Clone`.
pub type SharedCause = Arc<dyn std::error::Error + Send + Sync + 'static>;

/// Everything that can stop a glint command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file that cannot be read, parsed or validated.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A bad command-line value (zero image size, unknown output format...),
    /// or a window that cannot open (with the windowing error behind it).
    #[error("{message}")]
    Usage {
        /// What is wrong, on one line.
        message: String,
        /// The error behind it, if any.
        #[source]
        source: Option<Cause>,
    },
    /// No Vulkan adapter, when the GPU path was demanded with `--gpu`.
    #[error("{0}")]
    NoAdapter(String),
    /// A scene that validates but does not fit the device (buffer limits).
    #[error("{0}")]
    DeviceLimits(String),
    /// A wgpu error: device lost, out of memory, shader failure (with
    /// wgpu's or the windowing system's error behind it, if any).
    #[error("GPU error: {message}")]
    Gpu {
        /// What failed, on one line.
        message: String,
        /// The error behind it, if any.
        #[source]
        source: Option<Cause>,
    },
    /// The device failed while rendering: out of memory, lost, or a buffer
    /// that cannot be mapped (the stage and sizes in the message).
    #[error("GPU device failed {stage}: {message}")]
    Device {
        /// What was being done (`mapping the tile readback buffer (65536 bytes)`).
        stage: String,
        /// What the driver said.
        message: String,
    },
    /// The render was interrupted (Ctrl-C) before it finished: no output
    /// was written.
    #[error("interrupted: no output written")]
    Interrupted,
    /// An I/O failure writing output (the I/O, image or mesh error behind it).
    #[error("{message}")]
    Io {
        /// What could not be written or read, on one line.
        message: String,
        /// The error behind it.
        #[source]
        source: Cause,
    },
}

impl Error {
    /// A usage error of glint's own.
    pub fn usage(message: impl Into<String>) -> Self {
        Error::Usage { message: message.into(), source: None }
    }

    /// A usage error caused by `source`.
    pub fn usage_caused(message: impl Into<String>, source: impl Into<Cause>) -> Self {
        Error::Usage { message: message.into(), source: Some(source.into()) }
    }

    /// A GPU error found by glint itself.
    pub fn gpu(message: impl Into<String>) -> Self {
        Error::Gpu { message: message.into(), source: None }
    }

    /// A GPU error caused by `source`.
    pub fn gpu_caused(message: impl Into<String>, source: impl Into<Cause>) -> Self {
        Error::Gpu { message: message.into(), source: Some(source.into()) }
    }

    /// An I/O error caused by `source`.
    pub fn io(message: impl Into<String>, source: impl Into<Cause>) -> Self {
        Error::Io { message: message.into(), source: source.into() }
    }

    /// The process exit code: 2 for bad input (scene, flags, a demanded
    /// device that does not exist), 1 for failures of the machine.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Scene(_) | Error::Usage { .. } | Error::NoAdapter(_) | Error::DeviceLimits(_) => 2,
            Error::Device { .. } => 2,
            Error::Gpu { .. } | Error::Io { .. } => 1,
            // 128 + SIGINT, as shells report a process a Ctrl-C ended
            Error::Interrupted => 130,
        }
    }
}

/// A problem in a scene file, located by line and column where the input
/// has them. Displays as `file:line:col: message` on one line.
///
/// Two scene errors are equal when they say the same thing at the same
/// place: the cause's text is part of the message.
#[derive(Debug, Clone)]
pub struct SceneError {
    /// The scene file.
    pub path: PathBuf,
    /// 1-based line and column, when known.
    pub location: Option<(usize, usize)>,
    /// What is wrong and, where it helps, what to write instead.
    pub message: String,
    /// The error behind it (reading the file, the TOML parser, a mesh
    /// file), if any; see [`SceneError::caused_by`].
    pub source: Option<SharedCause>,
}

impl SceneError {
    /// An error at byte offset `offset` of `source`, or with no location.
    pub fn at(path: &Path, source: &str, offset: Option<usize>, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            location: offset.map(|o| line_column(source, o)),
            message: message.into(),
            source: None,
        }
    }

    /// The same error, caused by `cause` (whose text the message includes).
    pub fn caused_by(self, cause: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self { source: Some(Arc::new(cause)), ..self }
    }
}

impl PartialEq for SceneError {
    fn eq(&self, other: &Self) -> bool {
        (&self.path, self.location, &self.message) == (&other.path, other.location, &other.message)
    }
}

impl Eq for SceneError {}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The path and the message quote what the file says: keep them on one line
        let path = self.path.display().to_string();
        let (path, message) = (one_line(&path), one_line(&self.message));
        match self.location {
            Some((line, col)) => write!(f, "{path}:{line}:{col}: {message}"),
            None => write!(f, "{path}: {message}"),
        }
    }
}

/// `text` on one line: line breaks and other control characters (which a
/// name, key or string quoted from a file may hold) written as escapes,
/// `\n` for a newline.
pub fn one_line(text: &str) -> Cow<'_, str> {
    let breaks = |c: char| c.is_control() || c == '\u{2028}' || c == '\u{2029}';
    if !text.contains(breaks) {
        return Cow::Borrowed(text);
    }
    Cow::Owned(text.chars().map(|c| if breaks(c) { c.escape_default().to_string() } else { c.to_string() }).collect())
}

impl std::error::Error for SceneError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.source.as_deref().map(|e| e as _)
    }
}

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

    #[test]
    fn errors_quoting_line_breaks_stay_on_one_line() {
        let e = SceneError::at(Path::new("a\nb.toml"), "x = 1\n", Some(6), "unknown object type `line\r\none`\u{2028}");
        assert_eq!(e.to_string(), "a\\nb.toml:2:1: unknown object type `line\\r\\none`\\u{2028}");
        assert_eq!(one_line("tab\tand \u{1b}[31m"), "tab\\tand \\u{1b}[31m");
        assert!(matches!(one_line("plain `text`, é"), Cow::Borrowed(_)));
    }

    #[test]
    fn wrapped_errors_keep_their_cause() {
        use std::error::Error as _;
        let missing = std::fs::read("/nonexistent/glint/out.png").unwrap_err();
        let text = format!("cannot write out.png: {missing}");
        let e = Error::io(text.clone(), missing);
        assert_eq!(e.to_string(), text, "the message is what users read");
        let cause = e.source().expect("an I/O error keeps its cause");
        assert_eq!(cause.downcast_ref::<std::io::Error>().map(|e| e.kind()), Some(std::io::ErrorKind::NotFound));

        let missing = std::fs::read("/nonexistent/glint/scene.toml").unwrap_err();
        let e = SceneError::at(Path::new("scene.toml"), "", None, format!("cannot read scene file: {missing}"))
            .caused_by(missing);
        assert!(e.source().is_some_and(|c| c.is::<std::io::Error>()));
        // Error::Scene is transparent: its source is the scene error's
        assert!(Error::from(e).source().is_some_and(|c| c.is::<std::io::Error>()));
        assert!(Error::usage("--spp must be between 1 and 65536, not 0").source().is_none());
    }
}
