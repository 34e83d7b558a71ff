//! The library's error type: every error a user can cause names its place.

use std::fmt;
use std::path::{Path, PathBuf};

/// A place in a source file: 1-based line and column.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Span {
    /// The file the text came from.
    pub file: PathBuf,
    /// 1-based line.
    pub line: u32,
    /// 1-based column (in characters).
    pub col: u32,
}

impl Span {
    /// A span at `line:col` of `file`.
    pub fn new(file: &Path, line: u32, col: u32) -> Self {
        Span { file: file.to_path_buf(), line, col }
    }
}

impl fmt::Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file.display(), self.line, self.col)
    }
}

/// Everything the library can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene or mesh file says something wrong at a known place.
    #[error("{span}: {message}")]
    Syntax {
        /// Where.
        span: Span,
        /// What was expected and found.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// A job file is wrong (TOML syntax, unknown key, bad value).
    #[error("{}: {message}", path.display())]
    Job {
        /// The job file.
        path: PathBuf,
        /// What is wrong, with line/column and key where known.
        message: String,
    },
    /// Settings that cannot be rendered (sizes, limits, values out of range).
    #[error("{0}")]
    Settings(String),
    /// An image could not be encoded or written.
    #[error("{}: {message}", path.display())]
    Output {
        /// The output file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl Error {
    /// A syntax or semantic error at `span`.
    pub fn at(span: &Span, message: impl Into<String>) -> Self {
        Error::Syntax { span: span.clone(), message: message.into() }
    }

    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io { path: path.to_path_buf(), source }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
