//! The formats a result table is written in: CSV (`name [unit]` headers, 10 significant
//! digits) and Apache Parquet (typed columns, the unit in each column's metadata), chosen per
//! output folder ([`RunDir::set_formats`]).

use std::path::{Path, PathBuf};

use super::{parquet, Figure, FileJob, OutputError, RunDir, TimeHistory};

/// The formats an output folder writes its tables in (at least one).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TableFormats {
    /// `NAME.csv`.
    pub csv: bool,
    /// `NAME.parquet`.
    pub parquet: bool,
}

impl Default for TableFormats {
    /// CSV only.
    fn default() -> Self {
        TableFormats::CSV
    }
}

impl TableFormats {
    /// CSV only (the default).
    pub const CSV: TableFormats = TableFormats {
        csv: true,
        parquet: false,
    };

    /// The formats named in `list` (`csv`, `parquet`), or an error naming an unknown one or
    /// an empty list.
    pub fn from_names<S: AsRef<str>>(list: &[S]) -> Result<TableFormats, String> {
        let mut f = TableFormats {
            csv: false,
            parquet: false,
        };
        for n in list {
            match n.as_ref().trim() {
                "csv" => f.csv = true,
                "parquet" => f.parquet = true,
                other => {
                    return Err(format!(
                        "unknown table format {other:?}: use csv, parquet or csv,parquet"
                    ))
                }
            }
        }
        if !(f.csv || f.parquet) {
            return Err("no table format given: use csv, parquet or csv,parquet".into());
        }
        Ok(f)
    }

    /// The names, as `--format` takes them (`csv,parquet`).
    pub fn names(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.csv {
            v.push("csv");
        }
        if self.parquet {
            v.push("parquet");
        }
        v
    }
}

/// `name` with its `.csv` extension replaced by `.parquet` (or `.parquet` appended).
pub fn parquet_name(csv_name: &str) -> String {
    match csv_name.strip_suffix(".csv") {
        Some(stem) => format!("{stem}.parquet"),
        None => format!("{csv_name}.parquet"),
    }
}

impl RunDir {
    /// Writes a table given as CSV text (a header line `name [unit]`, then rows) as
    /// `name` (`NAME.csv`) and/or `NAME.parquet`, as the folder's formats ask; the Parquet
    /// file has the same columns, each numeric, boolean or text as its cells are (an empty
    /// cell of a numeric column is a null), with the unit in the column's metadata. Returns
    /// the path of the first file written.
    pub fn write_table(
        &mut self,
        name: &str,
        description: &str,
        csv_text: &str,
    ) -> Result<PathBuf, OutputError> {
        let formats = self.formats();
        let mut first = None;
        if formats.csv {
            let p = self.write_bytes(name, description, csv_text.as_bytes())?;
            first.get_or_insert(p);
        }
        if formats.parquet {
            let p = self.write_with(&parquet_name(name), description, |p| {
                parquet::write_csv_text(csv_text, p)
            })?;
            first.get_or_insert(p);
        }
        first.ok_or_else(|| OutputError::Data("no table format chosen".into()))
    }

    /// Writes a table through `write_csv` (which writes CSV to the path it is given) in the
    /// folder's formats, as [`RunDir::write_table`]; the Parquet file is made from the CSV.
    pub fn write_table_with<F>(
        &mut self,
        name: &str,
        description: &str,
        write_csv: F,
    ) -> Result<PathBuf, OutputError>
    where
        F: FnOnce(&Path) -> Result<(), OutputError>,
    {
        let formats = self.formats();
        if formats.csv && !formats.parquet {
            return self.write_with(name, description, write_csv);
        }
        // through a scratch file beside the folder's own: the CSV text is what both hold
        let scratch = self
            .root()
            .join(format!(".partial-table-{}", std::process::id()));
        let text = (|| {
            write_csv(&scratch)?;
            std::fs::read_to_string(&scratch).map_err(|e| OutputError::io("read", &scratch, e))
        })();
        let _ = std::fs::remove_file(&scratch);
        self.write_table(name, description, &text?)
    }

    /// Writes a time history as `name` (CSV) and/or its Parquet twin, as the folder's formats
    /// ask (see [`TimeHistory::write_csv`] and [`parquet::write_history`]). Returns the path of
    /// the first file written.
    pub(crate) fn write_history(
        &mut self,
        name: &str,
        description: &str,
        history: &TimeHistory,
    ) -> Result<PathBuf, OutputError> {
        let formats = self.formats();
        let mut first = None;
        if formats.csv {
            let p = self.write_with(name, description, |p| history.write_csv_file(p))?;
            first.get_or_insert(p);
        }
        if formats.parquet {
            let p = self.write_with(&parquet_name(name), description, |p| {
                parquet::write_history(history, p)
            })?;
            first.get_or_insert(p);
        }
        first.ok_or_else(|| OutputError::Data("no table format chosen".into()))
    }
}

impl RunDir {
    /// The files [`RunDir::write_csv`] would write for `history` (`name` as CSV and/or its
    /// Parquet twin, as the folder's formats ask), as jobs for [`RunDir::write_all`].
    pub fn history_jobs<'a>(
        &self,
        name: &str,
        description: &str,
        history: &'a TimeHistory,
    ) -> Vec<FileJob<'a>> {
        let formats = self.formats();
        let mut jobs = Vec::new();
        if formats.csv {
            jobs.push(FileJob {
                name: name.to_string(),
                description: description.to_string(),
                write: Box::new(move |p: &Path| history.write_csv_file(p)),
            });
        }
        if formats.parquet {
            jobs.push(FileJob {
                name: parquet_name(name),
                description: description.to_string(),
                write: Box::new(move |p: &Path| parquet::write_history(history, p)),
            });
        }
        jobs
    }
}

/// The files [`RunDir::write_figure`] writes for `figure` (`STEM.png`, `STEM.svg`), as jobs
/// for [`RunDir::write_all`].
pub fn figure_jobs<'a>(stem: &str, description: &str, figure: &'a Figure) -> Vec<FileJob<'a>> {
    vec![
        FileJob {
            name: format!("{stem}.png"),
            description: description.to_string(),
            write: Box::new(move |p: &Path| figure.render_png(p)),
        },
        FileJob {
            name: format!("{stem}.svg"),
            description: description.to_string(),
            write: Box::new(move |p: &Path| figure.render_svg(p)),
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_lists_parse() {
        assert_eq!(
            TableFormats::from_names(&["csv"]).unwrap(),
            TableFormats::CSV
        );
        let both = TableFormats::from_names(&["csv", "parquet"]).unwrap();
        assert!(both.csv && both.parquet);
        assert_eq!(both.names(), vec!["csv", "parquet"]);
        assert!(TableFormats::from_names(&["xlsx"]).is_err());
        assert!(TableFormats::from_names::<&str>(&[]).is_err());
        assert_eq!(parquet_name("history.csv"), "history.parquet");
        assert_eq!(parquet_name("sub/x.csv"), "sub/x.parquet");
    }
}
