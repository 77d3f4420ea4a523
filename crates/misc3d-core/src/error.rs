//! The one error type of the core.

use thiserror::Error;

/// Everything that can go wrong in the core. Each variant names the argument at fault, so the
/// Python layer can turn it into a `ValueError` whose message a user can act on.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// An argument has the wrong shape or length.
    #[error("{arg}: {msg}")]
    Shape {
        /// The argument's name as the user wrote it.
        arg: &'static str,
        /// What was expected and what came.
        msg: String,
    },
    /// An argument holds a value outside its domain.
    #[error("{arg}: {msg}")]
    Value {
        /// The argument's name.
        arg: &'static str,
        /// What was expected and what came.
        msg: String,
    },
    /// An input/output failure (exporters, image writers).
    #[error("{0}")]
    Io(String),
}

impl Error {
    /// A shape error for `arg`.
    pub fn shape(arg: &'static str, msg: impl Into<String>) -> Self {
        Error::Shape {
            arg,
            msg: msg.into(),
        }
    }
    /// A value error for `arg`.
    pub fn value(arg: &'static str, msg: impl Into<String>) -> Self {
        Error::Value {
            arg,
            msg: msg.into(),
        }
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Io(e.to_string())
    }
}

/// The core's result type.
pub type Result<T> = std::result::Result<T, Error>;
