//! Errors and exit codes of the `dycurv` program.
//!
//! Every failure of a subcommand is a [`CliError`]; `main` prints it (with its chain of
//! causes) on stderr and exits with [`CliError::exit_code`]:
//!
//! | code | meaning |
//! |------|---------|
//! | 0 | success |
//! | 1 | internal error (a bug in dycurv, or a feature not implemented yet) |
//! | 2 | bad input: command-line usage, a missing, unreadable or malformed file, invalid model data, an input beyond a work limit ([`crate::limits`]), an unusable output folder |
//! | 3 | solver failure: the integration stopped; results up to the failure are kept in the output folder, which is marked `INCOMPLETE` (a `steady` sweep or a `batch` with failed cases finishes its folder, every case with its row, and still exits 3) |

use std::error::Error as StdError;
use std::fmt;
use std::path::{Path, PathBuf};

use crate::output::OutputError;

/// Exit code of a successful run.
pub const EXIT_OK: i32 = 0;
/// Exit code of an internal error (a bug, or a feature not implemented yet).
pub const EXIT_INTERNAL: i32 = 1;
/// Exit code of bad input (usage, missing or malformed file, invalid model data).
pub const EXIT_BAD_INPUT: i32 = 2;
/// Exit code of a solver failure (results up to the failure are kept).
pub const EXIT_SOLVER: i32 = 3;

/// A boxed error from another crate (solver, model assembly), kept generic so the program
/// does not depend on those crates' error types.
pub type BoxedError = Box<dyn StdError + Send + Sync + 'static>;

/// What the program was doing with a file when an I/O error happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IoAction {
    /// Reading an input file.
    Read,
    /// Writing an output file.
    Write,
    /// Creating a folder.
    CreateDir,
}

impl fmt::Display for IoAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            IoAction::Read => "read",
            IoAction::Write => "write",
            IoAction::CreateDir => "create folder",
        })
    }
}

/// Every error a `dycurv` subcommand can end with.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Wrong use of the command line that clap could not catch (e.g. conflicting values).
    #[error("usage: {0}")]
    Usage(String),

    /// A file could not be read, written or created.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done.
        action: IoAction,
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// A file could not be parsed (syntax error or wrong type of a value).
    #[error("{}:{line}:{column}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Line, counted from 1.
        line: usize,
        /// Column, counted from 1.
        column: usize,
        /// What is wrong there, including the field name where known.
        message: String,
    },

    /// A file parsed, but its data describe an invalid model (negative mass, unknown body,
    /// missing profile...).
    #[error("{}invalid model data in field `{field}`: {message}", location_prefix(path.as_deref(), *line))]
    Model {
        /// The file, where known.
        path: Option<PathBuf>,
        /// Line of the field, counted from 1, where known.
        line: Option<usize>,
        /// Dotted path of the offending field, e.g. `trucks[0].primary.k_px`.
        field: String,
        /// What is wrong with it.
        message: String,
    },

    /// An input whose estimated cost (samples, steps, rows, cases) is beyond a stated limit
    /// (see [`crate::limits`]); the message gives the estimate, the limit and `--allow-large`.
    #[error("{origin}: {message}")]
    Limit {
        /// The field or option that sets the cost, e.g. `scenario.duration` or `--rk4-step`.
        origin: String,
        /// The estimate, how it was formed, the limit and how to lift it.
        message: String,
    },

    /// Bad input reported by another crate's loader (its message names file, line and field).
    #[error("{0}")]
    Input(#[source] BoxedError),

    /// The solver stopped before the end of the run.
    #[error("solver failure: {context}: {source}")]
    Solver {
        /// Where it happened, e.g. `"CVODE at t = 1.375 s"`.
        context: String,
        /// The solver's own error.
        #[source]
        source: BoxedError,
    },

    /// Writing results failed.
    #[error(transparent)]
    Output(#[from] OutputError),

    /// A subcommand that is not implemented yet.
    #[error("`dycurv {0}` is not implemented yet")]
    NotImplemented(&'static str),

    /// A bug: an invariant of dycurv itself did not hold.
    #[error("internal error: {0}")]
    Internal(String),
}

fn location_prefix(path: Option<&Path>, line: Option<usize>) -> String {
    match (path, line) {
        (Some(p), Some(l)) => format!("{}:{l}: ", p.display()),
        (Some(p), None) => format!("{}: ", p.display()),
        (None, Some(l)) => format!("line {l}: "),
        (None, None) => String::new(),
    }
}

impl CliError {
    /// The process exit code for this error (see the module docs for the table).
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage(_)
            | CliError::Io { .. }
            | CliError::Parse { .. }
            | CliError::Model { .. }
            | CliError::Limit { .. }
            | CliError::Input(_) => EXIT_BAD_INPUT,
            CliError::Solver { .. } => EXIT_SOLVER,
            CliError::Output(e) => e.exit_code(),
            CliError::NotImplemented(_) | CliError::Internal(_) => EXIT_INTERNAL,
        }
    }

    /// An I/O error while reading `path`.
    pub fn read(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        CliError::Io {
            action: IoAction::Read,
            path: path.into(),
            source,
        }
    }

    /// A RON parse error in `path`, with its line and column.
    pub fn ron(path: impl Into<PathBuf>, err: &ron::error::SpannedError) -> Self {
        CliError::Parse {
            path: path.into(),
            line: err.span.start.line,
            column: err.span.start.col,
            message: err.code.to_string(),
        }
    }

    /// Invalid model data in `field` of `path`.
    pub fn model(
        path: Option<impl Into<PathBuf>>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        CliError::Model {
            path: path.map(Into::into),
            line: None,
            field: field.into(),
            message: message.into(),
        }
    }

    /// Bad input found by another crate's loader, wrapping its error.
    pub fn input(source: impl StdError + Send + Sync + 'static) -> Self {
        CliError::Input(Box::new(source))
    }

    /// A solver failure, wrapping the solver's own error.
    pub fn solver(
        context: impl Into<String>,
        source: impl StdError + Send + Sync + 'static,
    ) -> Self {
        CliError::Solver {
            context: context.into(),
            source: Box::new(source),
        }
    }

    /// The message and all its causes, one per line (`caused by: ...`), for printing.
    pub fn report(&self) -> String {
        let mut s = format!("error: {self}");
        let mut cause = self.source();
        // `Output(transparent)` shares its source chain with the inner error; skip a cause
        // whose text is already in the message.
        while let Some(c) = cause {
            let text = c.to_string();
            if !s.contains(&text) {
                s.push_str("\n  caused by: ");
                s.push_str(&text);
            }
            cause = c.source();
        }
        s
    }
}

/// Reads a whole text file, naming it in the error.
pub fn read_to_string(path: &Path) -> Result<String, CliError> {
    dycurv_rail::text::read_to_string(path).map_err(|e| CliError::read(path, e))
}

/// Reads and parses a RON file into `T`, with file, line, column and the serde message
/// (which names the field) in the error.
pub fn load_ron<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, CliError> {
    let text = read_to_string(path)?;
    ron::from_str(&text).map_err(|e| CliError::ron(path, &e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_follow_the_documented_table() {
        assert_eq!(CliError::Usage("x".into()).exit_code(), 2);
        let io = CliError::read("m.ron", std::io::Error::from(std::io::ErrorKind::NotFound));
        assert_eq!(io.exit_code(), 2);
        assert!(io.to_string().contains("m.ron"));
        assert_eq!(
            CliError::model(Some("m.ron"), "mass", "must be positive").exit_code(),
            2
        );
        let solver = CliError::solver("CVODE", std::fmt::Error);
        assert_eq!(solver.exit_code(), 3);
        assert_eq!(CliError::NotImplemented("run").exit_code(), 1);
        assert_eq!(CliError::Internal("x".into()).exit_code(), 1);
    }

    #[derive(Debug, serde::Deserialize)]
    #[allow(dead_code)]
    struct Car {
        mass: f64,
        name: String,
    }

    #[test]
    fn ron_errors_name_file_line_and_field() {
        let dir = std::env::temp_dir().join(format!("dycurv-err-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("car.ron");
        std::fs::write(&p, "(\n  mass: 1.0,\n  name: 3,\n)\n").unwrap();
        let e = load_ron::<Car>(&p).unwrap_err();
        let msg = e.to_string();
        assert_eq!(e.exit_code(), 2);
        assert!(msg.contains("car.ron:3:"), "{msg}");
        std::fs::write(&p, "(\n  mass: 1.0,\n)\n").unwrap();
        let msg = load_ron::<Car>(&p).unwrap_err().to_string();
        assert!(msg.contains("name"), "{msg}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
