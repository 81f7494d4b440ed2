//! Apache Parquet tables (through the `arrow` and `parquet` crates): the same columns as the
//! CSV files, typed, with each column's unit in its field metadata (key [`UNIT_KEY`]), so that
//! pandas, polars and pyarrow read a long history without parsing text.
//!
//! A time history's columns are `Float64` in the column's display unit at full double
//! precision (the CSV rounds to 10 significant digits); a table given as CSV text has, per
//! column, `Int64`, `Float64` or `Boolean` where every non-empty cell reads as one (an empty
//! cell is then a null; `Int64` only in a column without a unit), else `Utf8` (an empty cell an empty text). Snappy-compressed.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;

use super::{OutputError, TimeHistory};

/// Field-metadata key of a column's unit (`"mm"`, `"kN"`, `"1"`; absent for a column
/// without one).
pub const UNIT_KEY: &str = "unit";
/// Field-metadata key of the size of a history column's unit in SI (`"0.001"` for mm).
pub const SI_PER_UNIT_KEY: &str = "si_per_unit";

fn perr(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::Data(format!("cannot write Parquet {}: {e}", path.display()))
}

fn field(name: &str, unit: &str, ty: DataType, nullable: bool) -> Field {
    let f = Field::new(name, ty, nullable);
    if unit.is_empty() {
        f
    } else {
        f.with_metadata(HashMap::from([(UNIT_KEY.to_string(), unit.to_string())]))
    }
}

fn write_batch(path: &Path, schema: Schema, columns: Vec<ArrayRef>) -> Result<(), OutputError> {
    let schema = Arc::new(schema.with_metadata(HashMap::from([(
        "dycurv.version".to_string(),
        env!("CARGO_PKG_VERSION").to_string(),
    )])));
    let batch = RecordBatch::try_new(schema.clone(), columns).map_err(|e| perr(path, e))?;
    let file = std::fs::File::create(path).map_err(|e| OutputError::io("create", path, e))?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .build();
    let mut w = ArrowWriter::try_new(file, schema, Some(props)).map_err(|e| perr(path, e))?;
    w.write(&batch).map_err(|e| perr(path, e))?;
    let file = w.into_inner().map_err(|e| perr(path, e))?;
    file.sync_all()
        .map_err(|e| OutputError::io("sync", path, e))?;
    Ok(())
}

/// Writes `history` to `path` as Parquet: one `Float64` column per history column, in its
/// display unit, with [`UNIT_KEY`] and [`SI_PER_UNIT_KEY`] in the field metadata.
pub fn write_history(history: &TimeHistory, path: &Path) -> Result<(), OutputError> {
    let cols = history.columns();
    let n = history.len();
    let mut fields = Vec::with_capacity(cols.len());
    let mut arrays: Vec<ArrayRef> = Vec::with_capacity(cols.len());
    for (j, c) in cols.iter().enumerate() {
        let mut f = field(&c.name, &c.unit, DataType::Float64, false);
        let mut md = f.metadata().clone();
        md.insert(SI_PER_UNIT_KEY.to_string(), format!("{:e}", c.si_per_unit));
        f = f.with_metadata(md);
        fields.push(f);
        let values: Vec<f64> = (0..n)
            .map(|i| history.row(i).map_or(0.0, |r| r[j] / c.si_per_unit))
            .collect();
        arrays.push(Arc::new(Float64Array::from(values)));
    }
    write_batch(path, Schema::new(fields), arrays)
}

/// Splits a CSV header cell `name [unit]` into name and unit (empty without a unit).
pub fn split_header(h: &str) -> (&str, &str) {
    match h.strip_suffix(']').and_then(|s| s.rsplit_once(" [")) {
        Some((name, unit)) => (name, unit),
        None => (h, ""),
    }
}

/// Writes the CSV table `csv_text` (header line `name [unit]`) to `path` as Parquet, with
/// the column types of the module documentation.
pub fn write_csv_text(csv_text: &str, path: &Path) -> Result<(), OutputError> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(csv_text.as_bytes());
    let headers: Vec<String> = r
        .headers()
        .map_err(|e| perr(path, e))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut cells: Vec<Vec<String>> = vec![Vec::new(); headers.len()];
    for rec in r.records() {
        let rec = rec.map_err(|e| perr(path, e))?;
        for (j, c) in cells.iter_mut().enumerate() {
            c.push(rec.get(j).unwrap_or("").to_string());
        }
    }
    let mut fields = Vec::new();
    let mut arrays: Vec<ArrayRef> = Vec::new();
    for (h, col) in headers.iter().zip(&cells) {
        let (name, unit) = split_header(h);
        let filled = || col.iter().filter(|c| !c.is_empty());
        let any = filled().next().is_some();
        // integers only in a column without a unit (counts, codes): a quantity stays a
        // float whatever values it happens to take
        let (ty, array): (DataType, ArrayRef) =
            if any && unit.is_empty() && filled().all(|c| c.parse::<i64>().is_ok()) {
                let v: Int64Array = col.iter().map(|c| c.parse::<i64>().ok()).collect();
                (DataType::Int64, Arc::new(v))
            } else if any && filled().all(|c| c.parse::<f64>().is_ok()) {
                let v: Float64Array = col.iter().map(|c| c.parse::<f64>().ok()).collect();
                (DataType::Float64, Arc::new(v))
            } else if any && filled().all(|c| c == "true" || c == "false") {
                let v: BooleanArray = col
                    .iter()
                    .map(|c| (!c.is_empty()).then_some(c == "true"))
                    .collect();
                (DataType::Boolean, Arc::new(v))
            } else {
                let v = StringArray::from_iter_values(col.iter());
                (DataType::Utf8, Arc::new(v))
            };
        fields.push(field(name, unit, ty, array.null_count() > 0 || !any));
        arrays.push(array);
    }
    write_batch(path, Schema::new(fields), arrays)
}

/// The values of one column read back from a Parquet table.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnValues {
    /// `Float64` (nulls as `None`).
    Float(Vec<Option<f64>>),
    /// `Int64`.
    Int(Vec<Option<i64>>),
    /// `Boolean`.
    Bool(Vec<Option<bool>>),
    /// `Utf8`.
    Text(Vec<Option<String>>),
}

/// One column read back from a Parquet table: its name, unit (from the field metadata) and
/// values.
#[derive(Debug, Clone, PartialEq)]
pub struct TableColumn {
    /// Column name (without the unit).
    pub name: String,
    /// The [`UNIT_KEY`] metadata, empty when absent.
    pub unit: String,
    /// The values.
    pub values: ColumnValues,
}

/// Reads a Parquet table written by this module (every row group) back into columns.
pub fn read_table(path: &Path) -> Result<Vec<TableColumn>, OutputError> {
    let rerr = |e: &dyn std::fmt::Display| {
        OutputError::Data(format!("cannot read Parquet {}: {e}", path.display()))
    };
    let file = std::fs::File::open(path).map_err(|e| OutputError::io("open", path, e))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| rerr(&e))?;
    let schema = builder.schema().clone();
    let reader = builder.build().map_err(|e| rerr(&e))?;
    let mut out: Vec<TableColumn> = schema
        .fields()
        .iter()
        .map(|f| TableColumn {
            name: f.name().clone(),
            unit: f.metadata().get(UNIT_KEY).cloned().unwrap_or_default(),
            values: match f.data_type() {
                DataType::Float64 => ColumnValues::Float(Vec::new()),
                DataType::Int64 => ColumnValues::Int(Vec::new()),
                DataType::Boolean => ColumnValues::Bool(Vec::new()),
                _ => ColumnValues::Text(Vec::new()),
            },
        })
        .collect();
    for batch in reader {
        let batch = batch.map_err(|e| rerr(&e))?;
        for (col, a) in out.iter_mut().zip(batch.columns()) {
            let any = a.as_any();
            match &mut col.values {
                ColumnValues::Float(v) => {
                    let a = any
                        .downcast_ref::<Float64Array>()
                        .ok_or_else(|| rerr(&"type"))?;
                    v.extend(a.iter());
                }
                ColumnValues::Int(v) => {
                    let a = any
                        .downcast_ref::<Int64Array>()
                        .ok_or_else(|| rerr(&"type"))?;
                    v.extend(a.iter());
                }
                ColumnValues::Bool(v) => {
                    let a = any
                        .downcast_ref::<BooleanArray>()
                        .ok_or_else(|| rerr(&"type"))?;
                    v.extend(a.iter());
                }
                ColumnValues::Text(v) => {
                    let a = any
                        .downcast_ref::<StringArray>()
                        .ok_or_else(|| rerr(&"type"))?;
                    v.extend(a.iter().map(|s| s.map(str::to_string)));
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::Column;

    fn scratch(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("dycurv-parquet-{}-{name}", std::process::id()))
    }

    #[test]
    fn history_round_trips_with_units() {
        let mut th =
            TimeHistory::new(vec![Column::new("t", "s"), Column::scaled("y", "mm", 1e-3)]).unwrap();
        th.push_row(&[0.0, 0.001]).unwrap();
        th.push_row(&[0.5, -0.0025]).unwrap();
        let p = scratch("h.parquet");
        write_history(&th, &p).unwrap();
        let cols = read_table(&p).unwrap();
        std::fs::remove_file(&p).unwrap();
        assert_eq!(cols[1].name, "y");
        assert_eq!(cols[1].unit, "mm");
        // 1 mm and -2.5 mm, in the display unit
        assert_eq!(
            cols[1].values,
            ColumnValues::Float(vec![Some(1.0), Some(-2.5)])
        );
    }

    #[test]
    fn csv_text_columns_get_their_types() {
        let text = "name,n,x [kN],ok,note\n\"a, b\",1,2.5,true,\nc,2,,false,hi\n";
        let p = scratch("t.parquet");
        write_csv_text(text, &p).unwrap();
        let cols = read_table(&p).unwrap();
        std::fs::remove_file(&p).unwrap();
        assert_eq!(
            cols[0].values,
            ColumnValues::Text(vec![Some("a, b".into()), Some("c".into())])
        );
        assert_eq!(cols[1].values, ColumnValues::Int(vec![Some(1), Some(2)]));
        assert_eq!((cols[2].name.as_str(), cols[2].unit.as_str()), ("x", "kN"));
        assert_eq!(cols[2].values, ColumnValues::Float(vec![Some(2.5), None]));
        assert_eq!(
            cols[3].values,
            ColumnValues::Bool(vec![Some(true), Some(false)])
        );
        assert_eq!(
            cols[4].values,
            ColumnValues::Text(vec![Some(String::new()), Some("hi".into())])
        );
    }
}
