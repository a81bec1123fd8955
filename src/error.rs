//! The one error type of the library: every failure names what was wrong and
//! where, and its kind can be matched (ripgrep's `Error { kind }` in spirit).
//!
//! A caller that needs the kind behind any added context matches
//! [`Error::root`]:
//!
//! ```
//! use spw::Error;
//! use spw::error::Context as _;
//!
//! let e: spw::Result<()> = Err(Error::invalid("sim.control_rate", -1.0, "must be positive"));
//! let e = e.context("scenario.toml").unwrap_err();
//! assert!(matches!(e.root(), Error::InvalidParameter { key, .. } if key == "sim.control_rate"));
//! assert_eq!(
//!     e.to_string(),
//!     "scenario.toml: invalid value for `sim.control_rate`: -1 (must be positive)"
//! );
//! ```

use std::fmt;
use std::path::{Path, PathBuf};

/// A failure of the library, by kind.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Invalid input at a key path: a parameter has a value the model cannot use.
    #[error("invalid value for `{key}`: {value} ({reason})")]
    InvalidParameter {
        key: String,
        value: String,
        reason: String,
    },
    /// Invalid input that is not one key: a malformed file, a combination of
    /// settings that does not fit, a bad command-line value. The message says
    /// where (file, line, key) when that is known.
    #[error("{0}")]
    InvalidInput(String),
    /// A geometry that is not the spheroid (mirror) design this crate models.
    #[error("unsupported mechanism: {0}")]
    Unsupported(String),
    /// A point outside the reach of a leg: `distance` is a first-order estimate
    /// (m) of how far the point lies beyond the leg's reach, never below the
    /// exact bound `|p| - 2 (R + l)`.
    #[error("unreachable point {point}: leg {leg} cannot reach it, out of reach by about {}", length_mm(*distance))]
    Unreachable {
        point: String,
        leg: usize,
        distance: f64,
    },
    /// A configuration at or too close to a singularity.
    #[error("singular configuration: {measure} = {value:.6e} (limit {limit:.1e}); {meaning}")]
    Singular {
        measure: &'static str,
        value: f64,
        limit: f64,
        meaning: &'static str,
    },
    /// A configuration where the kinematics has no defined answer (the
    /// spherical joints collinear, the platform centre at the base centre).
    #[error("degenerate configuration: {0}")]
    Degenerate(String),
    /// A number that is NaN or infinite where a finite one is required.
    #[error("non-finite number in `{0}`")]
    NonFinite(String),
    /// A numerical failure of the model (for example a mass matrix that is not positive definite).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A file or folder could not be read or written.
    #[error("{action} {}: {message}", path.display())]
    Io {
        /// What was being done ("reading", "creating folder", ...).
        action: String,
        path: PathBuf,
        kind: std::io::ErrorKind,
        message: String,
    },
    /// A `.fis` file that cannot be read as a fuzzy inference system; `line`
    /// is 1-based, 0 when the fault is not on one line.
    #[error("{}: {}{message}", path.display(), if *line > 0 { format!("line {line}: ") } else { String::new() })]
    Fis {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// A figure could not be drawn or encoded.
    #[error("drawing failed: {0}")]
    Drawing(String),
    /// An output folder that spw refuses to replace (it did not write it, or
    /// it holds the working folder).
    #[error("{0}")]
    OutputRefused(String),
    /// Another error, with what was being done when it happened.
    #[error("{context}: {inner}")]
    Context { context: String, inner: Box<Error> },
}

/// A length for a message: in mm, or in m in scientific notation beyond a
/// kilometre (where fixed notation would print hundreds of digits).
fn length_mm(metres: f64) -> String {
    if metres.abs() < 1e3 {
        format!("{:.4} mm", metres * 1e3)
    } else {
        format!("{metres:.4e} m")
    }
}

/// Shorthand used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An [`Error::InvalidParameter`] from anything printable.
    pub fn invalid(
        key: impl Into<String>,
        value: impl fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            key: key.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// An [`Error::InvalidInput`] (the constructor of the former catch-all
    /// `Error::Input`, kept so that code written against it still builds;
    /// prefer [`Error::invalid`] with the key, or a specific kind).
    #[allow(non_snake_case)]
    pub fn Input(message: String) -> Self {
        Error::InvalidInput(message)
    }

    /// An [`Error::Io`]: `action` on `path` failed with `e`.
    pub fn io(action: impl Into<String>, path: &Path, e: std::io::Error) -> Self {
        Error::Io {
            action: action.into(),
            path: path.to_path_buf(),
            kind: e.kind(),
            message: e.to_string(),
        }
    }

    /// This error with what was being done when it happened.
    pub fn context(self, context: impl fmt::Display) -> Self {
        Error::Context {
            context: context.to_string(),
            inner: Box::new(self),
        }
    }

    /// The error behind any [`Error::Context`]: the one whose kind to match.
    pub fn root(&self) -> &Error {
        let mut e = self;
        while let Error::Context { inner, .. } = e {
            e = inner;
        }
        e
    }
}

/// Adds what was being done to a failure (anyhow's `Context`, for the typed
/// error): on a `Result` whose error converts into [`Error`], and on an
/// `Option` (whose `None` becomes [`Error::InvalidInput`] with the message).
pub trait Context<T> {
    /// Wraps the error with `context`.
    fn context(self, context: impl fmt::Display) -> Result<T>;
    /// Wraps the error with the context `f` builds (only on failure).
    fn with_context<C: fmt::Display>(self, f: impl FnOnce() -> C) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context(self, context: impl fmt::Display) -> Result<T> {
        self.map_err(|e| e.into().context(context))
    }
    fn with_context<C: fmt::Display>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.map_err(|e| e.into().context(f()))
    }
}

impl<T> Context<T> for Option<T> {
    fn context(self, context: impl fmt::Display) -> Result<T> {
        self.ok_or_else(|| Error::InvalidInput(context.to_string()))
    }
    fn with_context<C: fmt::Display>(self, f: impl FnOnce() -> C) -> Result<T> {
        self.ok_or_else(|| Error::InvalidInput(f().to_string()))
    }
}

/// Names the path of a failed file-system call.
pub trait IoContext<T> {
    /// An [`Error::Io`] saying that `action` on `path` failed.
    fn io(self, action: &str, path: &Path) -> Result<T>;
}

impl<T> IoContext<T> for std::io::Result<T> {
    fn io(self, action: &str, path: &Path) -> Result<T> {
        self.map_err(|e| Error::io(action, path, e))
    }
}

impl From<std::num::ParseFloatError> for Error {
    fn from(e: std::num::ParseFloatError) -> Self {
        Error::InvalidInput(format!("not a number: {e}"))
    }
}

impl From<std::str::Utf8Error> for Error {
    fn from(e: std::str::Utf8Error) -> Self {
        Error::InvalidInput(format!("not UTF-8 text: {e}"))
    }
}

impl From<toml::ser::Error> for Error {
    fn from(e: toml::ser::Error) -> Self {
        Error::InvalidInput(format!("cannot write TOML: {e}"))
    }
}

impl From<png::EncodingError> for Error {
    fn from(e: png::EncodingError) -> Self {
        Error::Drawing(format!("PNG encoding: {e}"))
    }
}

impl From<rayon::ThreadPoolBuildError> for Error {
    fn from(e: rayon::ThreadPoolBuildError) -> Self {
        Error::InvalidInput(format!("cannot start the thread pool: {e}"))
    }
}

impl From<argmin::core::Error> for Error {
    fn from(e: argmin::core::Error) -> Self {
        Error::Numerical(format!("optimiser: {e}"))
    }
}

impl From<std::fmt::Error> for Error {
    fn from(_: std::fmt::Error) -> Self {
        Error::Numerical("formatting into a string failed".into())
    }
}

impl From<serde_json::Error> for Error {
    fn from(e: serde_json::Error) -> Self {
        Error::InvalidInput(format!("JSON: {e}"))
    }
}

impl From<csv::Error> for Error {
    fn from(e: csv::Error) -> Self {
        Error::InvalidInput(format!("CSV: {e}"))
    }
}

impl<W> From<csv::IntoInnerError<W>> for Error {
    fn from(e: csv::IntoInnerError<W>) -> Self {
        Error::InvalidInput(format!("CSV: {}", e.error()))
    }
}

/// Returns early with an [`Error::InvalidInput`] built like `format!`.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err($crate::error::Error::InvalidInput(format!($($arg)*)))
    };
}

/// Returns early with an [`Error::InvalidInput`] unless the condition holds.
macro_rules! ensure {
    ($cond:expr, $($arg:tt)*) => {
        let holds: bool = $cond;
        if !holds {
            $crate::error::bail!($($arg)*);
        }
    };
}

/// An [`Error::InvalidInput`] built like `format!`.
macro_rules! err {
    ($($arg:tt)*) => {
        $crate::error::Error::InvalidInput(format!($($arg)*))
    };
}

pub(crate) use {bail, ensure, err};

/// Checks that every component of a slice is finite, naming the slice otherwise.
pub fn ensure_finite(name: &str, values: &[f64]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite(name.to_string()))
    }
}
