//! Errors with source locations (miette diagnostics).

use crate::bdd::Exhausted;
use crate::model::Span;
use miette::{Diagnostic, NamedSource, SourceSpan};

/// A named input text, kept for diagnostics.
#[derive(Clone, Debug)]
pub struct Source {
    /// File name as given on the command line.
    pub name: String,
    /// The text (lossy UTF-8 for binary files).
    pub text: String,
}

impl Source {
    /// A source from a name and text.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Self {
        Source {
            name: name.into(),
            text: text.into(),
        }
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let mut line = 1;
        let mut col = 1;
        for (i, ch) in self.text.char_indices() {
            if i >= offset {
                break;
            }
            if ch == '\n' {
                line += 1;
                col = 1;
            } else {
                col += 1;
            }
        }
        (line, col)
    }

    /// An error at `span` with a message and a label under the code.
    pub fn error(&self, span: Span, message: impl Into<String>, label: impl Into<String>) -> Error {
        let (line, col) = self.line_col(span.start);
        Error::Input(Box::new(InputError {
            message: message.into(),
            label: label.into(),
            help: None,
            location: format!("{}:{}:{}", self.name, line, col),
            src: NamedSource::new(self.name.clone(), self.text.clone()),
            span: span.into(),
        }))
    }
}

/// Bad input: a message at a place in a file.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{location}: {message}")]
pub struct InputError {
    /// What is wrong.
    pub message: String,
    /// Short text under the highlighted code.
    pub label: String,
    /// Optional hint.
    #[help]
    pub help: Option<String>,
    /// `file:line:col`.
    pub location: String,
    /// The source text.
    #[source_code]
    pub src: NamedSource<String>,
    /// The highlighted range.
    #[label("{label}")]
    pub span: SourceSpan,
}

/// Every error the library reports.
#[derive(Debug, thiserror::Error, Diagnostic)]
pub enum Error {
    /// Bad input, with `file:line:col`.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Input(Box<InputError>),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A resource limit (node limit or time budget) stopped the computation.
    #[error("resource limit reached: {0}")]
    #[diagnostic(help("raise --max-nodes / --timeout, or simplify the model"))]
    Exhausted(#[from] Exhausted),
    /// The game has no controller of the asked lookahead form
    /// ([`crate::Extraction::Lookahead`]).
    #[error(transparent)]
    #[diagnostic(transparent)]
    Lookahead(crate::LookaheadError),
}

impl From<crate::LookaheadError> for Error {
    fn from(e: crate::LookaheadError) -> Self {
        match e {
            crate::LookaheadError::Exhausted(x) => Error::Exhausted(x),
            other => Error::Lookahead(other),
        }
    }
}

impl Error {
    /// Attach a help line to an input error (no effect on other kinds).
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        if let Error::Input(e) = &mut self {
            e.help = Some(help.into());
        }
        self
    }

    /// The process exit status the command-line tools use for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Input(_) | Error::Io { .. } | Error::Lookahead(_) => 1,
            Error::Exhausted(_) => 3,
        }
    }
}

/// Result with the library's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
