//! The host's one error type: every message names the file, the line and what was expected.

use std::fmt;
use std::path::{Path, PathBuf};

/// A place in a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file.
    pub path: PathBuf,
    /// 1-based line, 0 when unknown.
    pub line: usize,
    /// 1-based column, 0 when unknown.
    pub column: usize,
}

impl Location {
    /// A whole file, no line.
    pub fn file(path: &Path) -> Self {
        Location {
            path: path.to_path_buf(),
            line: 0,
            column: 0,
        }
    }
    /// The line and column of byte `offset` in `text`.
    pub fn from_offset(path: &Path, text: &str, offset: usize) -> Self {
        let before = text.get(..offset.min(text.len())).unwrap_or(text);
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        Location {
            path: path.to_path_buf(),
            line,
            column,
        }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}", self.path.display())
        } else {
            write!(f, "{}:{}:{}", self.path.display(), self.line, self.column)
        }
    }
}

/// Everything that can go wrong in the host.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    Io {
        /// The file.
        path: PathBuf,
        /// What we tried.
        what: &'static str,
        /// Why it failed.
        source: std::io::Error,
    },
    /// TOML syntax, an unknown key, or a value of the wrong type.
    Syntax {
        /// Where.
        location: Location,
        /// The parser's message.
        message: String,
    },
    /// A value out of range.
    Invalid {
        /// Where.
        location: Location,
        /// The field.
        field: String,
        /// What would have been accepted.
        expected: String,
    },
    /// A required key that is not given.
    Missing {
        /// Where: the table that lacks it.
        location: Location,
        /// The field.
        field: String,
        /// What it takes.
        expected: String,
    },
    /// A name that is not defined.
    UnknownName {
        /// Where it is used.
        location: Location,
        /// `material`, `mesh` or `map`.
        what: String,
        /// The name.
        name: String,
    },
    /// A file that is referred to could not be used.
    Referenced {
        /// The line that refers to it.
        location: Option<Location>,
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// Work or memory beyond a limit.
    Limit {
        /// The line that asks for it, where one does.
        location: Option<Location>,
        /// What was asked for.
        what: String,
        /// The limit.
        limit: String,
        /// The flag that raises it.
        flag: &'static str,
    },
    /// The kernel refused the scene.
    Kernel(strahl::Error),
    /// The kernel refused one record of the scene in the number type asked for (a value
    /// the file's range allows that the type cannot carry).
    Refused {
        /// `object`, `material`, `light` or `map`.
        kind: &'static str,
        /// Its index among its kind, in file order (groups flattened).
        index: usize,
        /// Its name, where it has one.
        name: Option<String>,
        /// Where it is written, where known.
        location: Option<Location>,
        /// Why.
        source: strahl::Error,
    },
    /// A bad command line.
    Usage(String),
}

impl Error {
    /// Work or memory beyond a limit, not yet tied to a line.
    pub fn limit(what: String, limit: String, flag: &'static str) -> Self {
        Error::Limit {
            location: None,
            what,
            limit,
            flag,
        }
    }

    /// Adds the referring line to an error about a referenced file.
    pub fn with_location(self, at: Location) -> Self {
        match self {
            Error::Referenced { path, message, .. } => Error::Referenced {
                location: Some(at),
                path,
                message,
            },
            Error::Io { path, what, source } => Error::Referenced {
                location: Some(at),
                path,
                message: format!("cannot {what}: {source}"),
            },
            Error::Limit {
                location: None,
                what,
                limit,
                flag,
            } => Error::Limit {
                location: Some(at),
                what,
                limit,
                flag,
            },
            other => other,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io { path, what, source } => {
                write!(f, "{}: cannot {what}: {source}", path.display())
            }
            Error::Syntax { location, message } => write!(f, "{location}: {}", message.trim_end()),
            Error::Invalid {
                location,
                field,
                expected,
            } => write!(f, "{location}: invalid `{field}`: expected {expected}"),
            Error::Missing {
                location,
                field,
                expected,
            } => write!(f, "{location}: missing `{field}`: expected {expected}"),
            Error::UnknownName {
                location,
                what,
                name,
            } => {
                write!(f, "{location}: no {what} named `{name}` is defined")
            }
            Error::Referenced {
                location,
                path,
                message,
            } => match location {
                Some(l) => write!(f, "{l}: file {}: {message}", path.display()),
                None => write!(f, "{}: {message}", path.display()),
            },
            Error::Limit {
                location,
                what,
                limit,
                flag,
            } => {
                if let Some(l) = location {
                    write!(f, "{l}: ")?;
                }
                write!(
                    f,
                    "{what} is beyond the limit of {limit}; raise it with {flag}"
                )
            }
            Error::Kernel(e) => write!(f, "the kernel refused the scene: {e}"),
            Error::Refused {
                kind,
                index,
                name,
                location,
                source,
            } => {
                if let Some(l) = location {
                    write!(f, "{l}: ")?;
                }
                match name {
                    Some(n) => write!(f, "the kernel refused {kind} `{n}`: {source}"),
                    None => write!(
                        f,
                        "the kernel refused {kind} {} of the scene: {source}",
                        index + 1
                    ),
                }
            }
            Error::Usage(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for Error {}

impl From<strahl::Error> for Error {
    fn from(e: strahl::Error) -> Self {
        Error::Kernel(e)
    }
}
