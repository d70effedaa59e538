//! Located errors of a spec file: `FILE:line:col: message`, the position of the offending
//! token as a compiler prints it (line and column from 1, the column counted in characters).

use model_spec::SpecError;
use proc_macro2::Span;

/// A position in a spec text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Default)]
pub struct Location {
    /// The line, from 1 (0: unknown, e.g. the end of the input).
    pub line: usize,
    /// The column in characters, from 1.
    pub column: usize,
}

impl Location {
    /// Where a token of text parsed by proc-macro2 (with `span-locations`) starts.
    pub fn of(span: Span) -> Location {
        let lc = span.start();
        Location {
            line: lc.line,
            column: lc.column + 1,
        }
    }
}

/// What went wrong at a location.
#[derive(Clone, Debug, PartialEq)]
pub enum Cause {
    /// The text does not follow the grammar (the message says what was expected).
    Syntax(String),
    /// The spec parses but is invalid, or cannot be derived.
    Spec(SpecError),
}

impl std::fmt::Display for Cause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Cause::Syntax(m) => f.write_str(m),
            Cause::Spec(e) => e.fmt(f),
        }
    }
}

/// An error of loading, parsing, validating or deriving a spec, naming the file and the
/// token. Its `Display` is the one line a command-line tool prints.
#[derive(Debug, thiserror::Error)]
pub enum Diagnostic {
    /// The file could not be read (missing, unreadable, not UTF-8).
    #[error("{file}: cannot read the spec: {source}")]
    Io {
        /// The file as named by the caller.
        file: String,
        /// The reason.
        source: std::io::Error,
    },
    /// A mistake in the spec at a token.
    #[error("{}: {cause}", position(file, location))]
    Spec {
        /// The file as named by the caller.
        file: String,
        /// Where the offending token starts.
        location: Location,
        /// What is wrong.
        cause: Cause,
    },
    /// A mistake in a device expression given on its own (e.g. on a command line), at a
    /// column of that expression.
    #[error("device expression, {}: {cause}", column_of(location))]
    Device {
        /// Where the offending token starts within the expression.
        location: Location,
        /// What is wrong.
        cause: Cause,
    },
}

fn column_of(at: &Location) -> String {
    match at.line {
        0 => "at the end".to_string(),
        1 => format!("column {}", at.column),
        line => format!("line {line}, column {}", at.column),
    }
}

fn position(file: &str, at: &Location) -> String {
    if at.line == 0 {
        format!("{file}: at the end")
    } else {
        format!("{file}:{}:{}", at.line, at.column)
    }
}

impl Diagnostic {
    /// Where the offending token starts (`None` for a file that could not be read).
    pub fn location(&self) -> Option<Location> {
        match self {
            Diagnostic::Io { .. } => None,
            Diagnostic::Spec { location, .. } | Diagnostic::Device { location, .. } => {
                Some(*location)
            }
        }
    }

    /// The message without the position: the same text the `model!` macro reports.
    pub fn message(&self) -> String {
        match self {
            Diagnostic::Io { source, .. } => format!("cannot read the spec: {source}"),
            Diagnostic::Spec { cause, .. } | Diagnostic::Device { cause, .. } => cause.to_string(),
        }
    }

    /// The typed spec error, if the mistake is one of validation or derivation.
    pub fn spec_error(&self) -> Option<&SpecError> {
        match self {
            Diagnostic::Spec {
                cause: Cause::Spec(e),
                ..
            }
            | Diagnostic::Device {
                cause: Cause::Spec(e),
                ..
            } => Some(e),
            _ => None,
        }
    }

    /// The first error of a syn parse, at its token.
    pub(crate) fn syntax(file: &str, e: &syn::Error) -> Diagnostic {
        Diagnostic::Spec {
            file: file.to_string(),
            location: Location::of(e.span()),
            cause: Cause::Syntax(e.to_string()),
        }
    }
}
