//! Output layer: run folders, CSV time histories, JSON summaries, plots, progress.
//!
//! Every subcommand that produces results writes them through this module, so that all
//! output folders look alike and no half-written file is ever presented as complete:
//!
//! - [`RunDir`]: one output folder per run. Files are written under temporary names
//!   (`.partial-NAME`) and renamed when complete. From creation until [`RunDir::finish`] the
//!   folder holds an `INCOMPLETE` marker; `finish` replaces it by `manifest.json` listing every
//!   file. A run that fails ([`RunDir::fail`], or a `RunDir` dropped without finishing) keeps
//!   the files completed so far and leaves `INCOMPLETE` naming the failure.
//! - [`TimeHistory`]: named columns with units, rows appended in SI and written as CSV with a
//!   header `name [unit]`, converted to the display unit of each column.
//! - [`Summary`]: a pretty-printed JSON object for scalar results, naming the unit system.
//! - [`Figure`]: one or more vertically stacked [`Panel`]s with line series, a legend,
//!   vertical [`Marker`]s and shaded [`Span`]s (track sections), rendered to PNG and SVG from
//!   the same description with an embedded font (no fontconfig needed).
//! - [`TableFormats`]: tables as CSV and/or Apache Parquet ([`parquet`]: typed columns, the
//!   unit in each column's metadata), chosen per folder with [`RunDir::set_formats`].
//! - [`Progress`]: a progress bar on stderr for long runs, or a line every 10 % when stderr is
//!   not a terminal or `CI` is set.
//!
//! A typical run:
//!
//! ```no_run
//! use dycurv::output::{Column, Figure, Panel, RunDir, Summary, TimeHistory};
//! # fn main() -> Result<(), dycurv::output::OutputError> {
//! let mut dir = RunDir::create("out/example", "dycurv run example.ron")?;
//! let mut th = TimeHistory::new(vec![
//!     Column::new("t", "s"),
//!     Column::scaled("y_w1", "mm", 1e-3), // stored in m, written in mm
//! ])?;
//! th.push_row(&[0.0, 0.0])?;
//! th.push_row(&[0.1, 0.002])?;
//! dir.write_csv("time-history.csv", "wheelset lateral displacement", &th)?;
//! let mut s = Summary::new("si");
//! s.set_value("max_y_w1", 2.0, "mm")?;
//! dir.write_json("summary.json", "peak values", &s)?;
//! let fig = Figure::new("Curve entry").panel(
//!     Panel::new("Leading wheelset", "time [s]", "lateral displacement [mm]")
//!         .series("y_w1", th.display_xy("t", "y_w1")?)
//!         .span(0.0, 0.05, "tangent"),
//! );
//! dir.write_figure("lateral", "lateral displacement", &fig)?;
//! dir.finish()?;
//! # Ok(()) }
//! ```

mod history;
mod number;
pub mod parquet;
mod plot;
mod progress;
mod run_dir;
mod summary;
mod tables;

use std::path::PathBuf;

pub use history::{Column, TimeHistory};
pub(crate) use number::{format_number, push_number};
pub(crate) use plot::{register_font, FAMILY};
pub use plot::{Figure, Marker, Panel, Rgb, Series, Span};
pub use progress::{Progress, ProgressMode};
pub use run_dir::{FileJob, FileRecord, FileWriter, RunDir, INCOMPLETE_MARKER, MANIFEST};
pub use summary::{write_json_pretty, Summary};
pub use tables::{figure_jobs, parquet_name, TableFormats};

/// Errors of the output layer.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The operating system refused a file operation.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done (e.g. `"write"`, `"create folder"`, `"rename"`).
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// The output folder exists, is not empty and is not a dycurv output folder; dycurv
    /// refuses to mix its results with other files.
    #[error(
        "output folder {} is not empty and holds no dycurv manifest.json or INCOMPLETE marker; \
         choose an empty or new folder",
        .0.display()
    )]
    ForeignDirectory(PathBuf),

    /// A file name given to [`RunDir`] is unusable (absolute, `..`, reserved, duplicate).
    #[error("invalid output file name {name:?}: {reason}")]
    BadFileName {
        /// The name given.
        name: String,
        /// Why it cannot be used.
        reason: &'static str,
    },

    /// Data handed to the output layer are inconsistent (wrong row length, NaN, unknown
    /// column, duplicate column...).
    #[error("{0}")]
    Data(String),

    /// The CSV writer failed.
    #[error("cannot write CSV {}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The CSV crate's error.
        #[source]
        source: csv::Error,
    },

    /// JSON serialization failed.
    #[error("cannot serialize JSON for {}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },

    /// The plotting backend failed.
    #[error("cannot draw figure {}: {message}", path.display())]
    Plot {
        /// The image file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
}

impl OutputError {
    /// Exit code: 2 (bad input) when the output folder is unusable (permissions, a foreign
    /// folder, a full disk), 1 (internal error) otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            OutputError::Io { .. } | OutputError::ForeignDirectory(_) => {
                crate::error::EXIT_BAD_INPUT
            }
            _ => crate::error::EXIT_INTERNAL,
        }
    }

    pub(crate) fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
        source: std::io::Error,
    ) -> Self {
        OutputError::Io {
            action,
            path: path.into(),
            source,
        }
    }
}
