//! The errors of the `RSGEO.dat` reader ([`RsgeoError`]) and of a look-up in a table that was
//! read ([`RsgeoLookupError`]). Each names the file; a reading error names the 1-based line
//! and, where it applies, the column (by its meaning, see [`super::COLUMNS`]).

use std::path::PathBuf;

/// An `RSGEO.dat` file that cannot be read or does not describe a valid contact table.
#[derive(Debug, thiserror::Error)]
pub enum RsgeoError {
    /// The file could not be read (missing, unreadable, not UTF-8).
    #[error("{}: {error}", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Underlying error.
        #[source]
        error: std::io::Error,
    },
    /// The file is empty or holds only blank lines.
    #[error("{}: the file is empty (expected a `#` line, a header and rows)", path.display())]
    Empty {
        /// File.
        path: PathBuf,
    },
    /// The first non-blank line does not start with `#` (the mark that opens a table).
    #[error(
        "{}:{line}: expected the `#` line that opens a table, found `{found}`",
        path.display()
    )]
    MissingTableMark {
        /// File.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// The text found instead (shortened).
        found: String,
    },
    /// The `#` line is not followed by a header line of double-quoted names.
    #[error(
        "{}:{line}: expected the header line of double-quoted, tab-separated column names \
         after the `#` line, found {found}",
        path.display()
    )]
    MissingHeader {
        /// File.
        path: PathBuf,
        /// Line (1-based) examined; at the end of the file, the `#` line.
        line: usize,
        /// What was found instead (`end of file` or the text, shortened).
        found: String,
    },
    /// The header does not have the 13 names of the format.
    #[error(
        "{}:{line}: the header has {found} column names, the format has {expected}",
        path.display()
    )]
    HeaderColumns {
        /// File.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Names found.
        found: usize,
        /// Names required.
        expected: usize,
    },
    /// A second `#` line: a further contact-point table, which this reader does not support.
    #[error(
        "{}:{line}: a second table (`#` line); only files with one contact-point table are \
         supported",
        path.display()
    )]
    MultipleTables {
        /// File.
        path: PathBuf,
        /// Line (1-based) of the second `#`.
        line: usize,
    },
    /// A row does not have as many fields as the header has names.
    #[error("{}:{line}: {found} fields, the header has {expected} columns", path.display())]
    FieldCount {
        /// File.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Fields found.
        found: usize,
        /// Fields required.
        expected: usize,
    },
    /// A field is not a number.
    #[error("{}:{line}: column {column}: `{text}` is not a number", path.display())]
    NotANumber {
        /// File.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (by meaning).
        column: &'static str,
        /// The field (shortened).
        text: String,
    },
    /// A field is infinite or NaN.
    #[error("{}:{line}: column {column}: `{text}` is not finite", path.display())]
    NonFinite {
        /// File.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (by meaning).
        column: &'static str,
        /// The field (shortened).
        text: String,
    },
    /// The lateral displacement does not increase strictly from the previous row.
    #[error(
        "{}:{line}: column {column}: {value} does not increase from the previous row's \
         {previous}",
        path.display()
    )]
    NotIncreasing {
        /// File.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (the abscissa).
        column: &'static str,
        /// The previous row's value.
        previous: f64,
        /// This row's value.
        value: f64,
    },
    /// A quantity that must be positive (N0, a, b, r, C11, C22, q0) is zero or negative.
    #[error("{}:{line}: column {column}: {value} must be positive", path.display())]
    NotPositive {
        /// File.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (by meaning).
        column: &'static str,
        /// The value.
        value: f64,
    },
    /// Fewer than two rows: nothing to interpolate.
    #[error(
        "{}:{line}: the table has {rows} row(s), at least 2 are needed",
        path.display()
    )]
    TooFewRows {
        /// File.
        path: PathBuf,
        /// Line (1-based) where the table ends (its last line).
        line: usize,
        /// Rows read.
        rows: usize,
    },
}

/// A look-up outside the table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RsgeoLookupError {
    /// The lateral displacement is outside the tabulated range (or NaN); the table is not
    /// extrapolated or clamped.
    #[error(
        "{}: lateral displacement y = {y} m is outside the table's range [{min}, {max}] m",
        path.display()
    )]
    OutOfRange {
        /// The table's file.
        path: PathBuf,
        /// The requested displacement (m); for the right wheel, the table's abscissa `-y`.
        y: f64,
        /// Smallest tabulated displacement (m).
        min: f64,
        /// Largest tabulated displacement (m).
        max: f64,
    },
}
