//! Time histories: named columns with units, written as CSV.

use std::io::Write;
use std::path::Path;

use super::OutputError;

/// One column of a [`TimeHistory`]: its name, the unit it is written in, and the size of that
/// unit in SI (values are stored in SI and divided by `si_per_unit` when written).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Column name, e.g. `"y_w1"`. Must not be empty or contain `[`, `]`, `,` or a newline.
    pub name: String,
    /// Unit label as written in the header, e.g. `"mm"`; `"1"` or `""` for pure numbers.
    pub unit: String,
    /// Size of one display unit in SI (e.g. `1e-3` for mm, `0.3048` for ft). Positive, finite.
    pub si_per_unit: f64,
}

impl Column {
    /// A column whose values are written as stored (display unit = SI unit).
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Column {
        Column {
            name: name.into(),
            unit: unit.into(),
            si_per_unit: 1.0,
        }
    }

    /// A column stored in SI and written in a unit of size `si_per_unit` SI units
    /// (e.g. `Column::scaled("y", "in", 0.0254)`).
    pub fn scaled(name: impl Into<String>, unit: impl Into<String>, si_per_unit: f64) -> Column {
        Column {
            name: name.into(),
            unit: unit.into(),
            si_per_unit,
        }
    }

    /// The CSV header of this column: `name [unit]`, or just `name` when the unit is empty.
    pub fn header(&self) -> String {
        if self.unit.is_empty() {
            self.name.clone()
        } else {
            format!("{} [{}]", self.name, self.unit)
        }
    }
}

/// A table of results against time (or distance, or lateral shift: the first column is the
/// independent variable by convention), stored row-major in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeHistory {
    columns: Vec<Column>,
    data: Vec<f64>,
}

impl TimeHistory {
    /// A table with `columns` and no rows. Names must be unique and well formed and every
    /// `si_per_unit` positive and finite.
    pub fn new(columns: Vec<Column>) -> Result<TimeHistory, OutputError> {
        if columns.is_empty() {
            return Err(OutputError::Data(
                "a time history needs at least one column".into(),
            ));
        }
        for (i, c) in columns.iter().enumerate() {
            if c.name.is_empty() || c.name.contains(['[', ']', ',', '\n', '\r']) {
                return Err(OutputError::Data(format!(
                    "column {i}: name {:?} is empty or contains one of [ ] , or a newline",
                    c.name
                )));
            }
            if c.unit.contains(['[', ']', ',', '\n', '\r']) {
                return Err(OutputError::Data(format!(
                    "column {:?}: unit {:?} contains one of [ ] , or a newline",
                    c.name, c.unit
                )));
            }
            if !(c.si_per_unit.is_finite() && c.si_per_unit > 0.0) {
                return Err(OutputError::Data(format!(
                    "column {:?}: unit size {} must be positive and finite",
                    c.name, c.si_per_unit
                )));
            }
            if columns[..i].iter().any(|o| o.name == c.name) {
                return Err(OutputError::Data(format!("duplicate column {:?}", c.name)));
            }
        }
        Ok(TimeHistory {
            columns,
            data: Vec::new(),
        })
    }

    /// The columns.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.len() / self.columns.len()
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Appends a row of SI values, one per column. Refuses a row of the wrong length or with
    /// a NaN or infinite value (naming the column), leaving the table unchanged.
    pub fn push_row(&mut self, row: &[f64]) -> Result<(), OutputError> {
        if row.len() != self.columns.len() {
            return Err(OutputError::Data(format!(
                "row {} has {} values for {} columns",
                self.len(),
                row.len(),
                self.columns.len()
            )));
        }
        if let Some(i) = row.iter().position(|v| !v.is_finite()) {
            return Err(OutputError::Data(format!(
                "row {}: column {:?} is {} (not finite)",
                self.len(),
                self.columns[i].name,
                row[i]
            )));
        }
        self.data.extend_from_slice(row);
        Ok(())
    }

    /// Row `i` in SI, if it exists.
    pub fn row(&self, i: usize) -> Option<&[f64]> {
        let n = self.columns.len();
        self.data.get(i * n..(i + 1) * n)
    }

    fn index(&self, name: &str) -> Result<usize, OutputError> {
        self.columns
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| OutputError::Data(format!("no column named {name:?}")))
    }

    /// The values of column `name` in SI.
    pub fn column_si(&self, name: &str) -> Result<Vec<f64>, OutputError> {
        let j = self.index(name)?;
        let n = self.columns.len();
        Ok(self.data.iter().skip(j).step_by(n).copied().collect())
    }

    /// The values of column `name` in its display unit (as written to CSV).
    pub fn column_display(&self, name: &str) -> Result<Vec<f64>, OutputError> {
        let j = self.index(name)?;
        let s = self.columns[j].si_per_unit;
        Ok(self.column_si(name)?.into_iter().map(|v| v / s).collect())
    }

    /// Pairs `(x, y)` of two columns in their display units, ready for [`super::Panel::series`].
    pub fn display_xy(&self, x: &str, y: &str) -> Result<Vec<(f64, f64)>, OutputError> {
        let xs = self.column_display(x)?;
        let ys = self.column_display(y)?;
        Ok(xs.into_iter().zip(ys).collect())
    }

    /// Writes the table as CSV: one header line `name [unit]` per column, then one line per
    /// row with each value in its column's display unit (10 significant digits).
    pub fn write_csv<W: Write>(&self, mut writer: W) -> Result<(), csv::Error> {
        // the header through the csv crate (it quotes a name that needs it); the numbers,
        // which never need quoting, laid out directly, a block of rows at a time
        {
            let mut w = csv::Writer::from_writer(&mut writer);
            w.write_record(self.columns.iter().map(Column::header))?;
            w.flush()?;
        }
        let n = self.columns.len();
        let scale: Vec<f64> = self.columns.iter().map(|c| c.si_per_unit).collect();
        let mut line = String::with_capacity(64 * 1024);
        for row in self.data.chunks_exact(n) {
            for (j, (v, s)) in row.iter().zip(&scale).enumerate() {
                if j > 0 {
                    line.push(',');
                }
                super::push_number(&mut line, v / s);
            }
            line.push('\n');
            if line.len() > 60 * 1024 {
                writer.write_all(line.as_bytes())?;
                line.clear();
            }
        }
        writer.write_all(line.as_bytes())?;
        writer.flush()?;
        Ok(())
    }

    /// Writes the table as CSV to `path` (see [`TimeHistory::write_csv`]).
    pub fn write_csv_file(&self, path: &Path) -> Result<(), OutputError> {
        let file = std::fs::File::create(path).map_err(|e| OutputError::io("create", path, e))?;
        let mut buf = std::io::BufWriter::new(file);
        self.write_csv(&mut buf)
            .map_err(|source| OutputError::Csv {
                path: path.to_path_buf(),
                source,
            })?;
        let file = buf
            .into_inner()
            .map_err(|e| OutputError::io("write", path, e.into_error()))?;
        file.sync_all()
            .map_err(|e| OutputError::io("sync", path, e))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_names_units_and_values_are_converted() {
        let mut th = TimeHistory::new(vec![
            Column::new("t", "s"),
            Column::scaled("y_w1", "in", 0.0254),
            Column::new("ratio", ""),
        ])
        .unwrap();
        th.push_row(&[0.0, 0.0, 1.0]).unwrap();
        // 0.0127 m is exactly half an inch.
        th.push_row(&[0.5, 0.0127, 0.25]).unwrap();
        let mut out = Vec::new();
        th.write_csv(&mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<_> = text.lines().collect();
        assert_eq!(lines[0], "t [s],y_w1 [in],ratio");
        assert_eq!(lines[1], "0,0,1");
        assert_eq!(lines[2], "0.5,0.5,0.25");
        assert_eq!(lines.len(), 3);

        // The csv crate reads it back with the same header.
        let mut r = csv::Reader::from_reader(text.as_bytes());
        let h = r.headers().unwrap().clone();
        assert_eq!(&h[1], "y_w1 [in]");
        assert_eq!(th.column_si("y_w1").unwrap(), vec![0.0, 0.0127]);
        assert_eq!(th.display_xy("t", "y_w1").unwrap()[1], (0.5, 0.5));
    }

    #[test]
    fn bad_rows_and_columns_are_refused() {
        assert!(TimeHistory::new(vec![]).is_err());
        assert!(TimeHistory::new(vec![Column::new("a", "s"), Column::new("a", "m")]).is_err());
        assert!(TimeHistory::new(vec![Column::new("a [x]", "s")]).is_err());
        assert!(TimeHistory::new(vec![Column::scaled("a", "s", 0.0)]).is_err());
        let mut th = TimeHistory::new(vec![Column::new("t", "s"), Column::new("y", "m")]).unwrap();
        assert!(th.push_row(&[1.0]).is_err());
        let e = th.push_row(&[1.0, f64::NAN]).unwrap_err();
        assert!(e.to_string().contains("\"y\""), "{e}");
        assert!(th.is_empty(), "refused rows leave the table unchanged");
        assert!(th.column_si("z").is_err());
    }
}
