//! `--format csv,parquet`: a run's history and a steady sweep's table read back from Parquet
//! (by this crate's reader, the `parquet` crate's arrow reader) hold what their CSV twins
//! hold: the same columns in the same order, named without the unit, the unit in the column's
//! metadata as the CSV header gives it, and the same values (the history's to the CSV's 10
//! significant digits, since the CSV rounds and the Parquet file keeps the full double).

use std::path::Path;

mod common;

use common::{dycurv, scratch, text};
use dycurv::output::parquet::{read_table, split_header, ColumnValues, TableColumn};

const MODEL: &str = "models/conventional-new-aar.ron";

fn csv_of(path: &Path) -> (Vec<String>, Vec<csv::StringRecord>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let headers = r.headers().unwrap().iter().map(String::from).collect();
    (headers, r.records().map(Result::unwrap).collect())
}

/// Every column of `cols` against the CSV: names, units, and each value within `rel` of the
/// CSV's number (exactly equal text for text columns, null for an empty cell).
fn same_table(cols: &[TableColumn], headers: &[String], rows: &[csv::StringRecord], rel: f64) {
    assert_eq!(cols.len(), headers.len());
    for (j, (c, h)) in cols.iter().zip(headers).enumerate() {
        let (name, unit) = split_header(h);
        assert_eq!((c.name.as_str(), c.unit.as_str()), (name, unit), "{h}");
        for (i, r) in rows.iter().enumerate() {
            let cell = &r[j];
            match &c.values {
                ColumnValues::Float(v) => match (v[i], cell.parse::<f64>().ok()) {
                    (Some(a), Some(b)) => assert!(
                        (a - b).abs() <= rel * b.abs().max(1e-300),
                        "{h} row {i}: {a} vs {cell}"
                    ),
                    (a, b) => assert_eq!(a, b, "{h} row {i}"),
                },
                ColumnValues::Int(v) => assert_eq!(v[i], cell.parse().ok(), "{h} row {i}"),
                ColumnValues::Bool(v) => assert_eq!(v[i], cell.parse().ok(), "{h} row {i}"),
                ColumnValues::Text(v) => assert_eq!(v[i].as_deref(), Some(cell), "{h} row {i}"),
            }
        }
    }
}

/// A short run's `history.parquet`: every column `Float64`, as many rows as `history.csv`,
/// values equal to the CSV's to its 10 significant digits (half a unit in the 10th digit),
/// each column's unit that of its CSV header; `summary.json` is written either way, and
/// `--format parquet` alone writes no CSV history.
#[test]
fn a_run_history_reads_back_as_its_csv() {
    let out = scratch("run");
    let o = dycurv(&[
        "run",
        MODEL,
        "--set",
        "scenario.duration=0.3",
        "--set",
        "scenario.steady_window=0.1",
        "--format",
        "csv,parquet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let cols = read_table(&out.join("history.parquet")).unwrap();
    let (headers, rows) = csv_of(&out.join("history.csv"));
    assert!(rows.len() > 50, "{} rows", rows.len());
    assert!(cols
        .iter()
        .all(|c| matches!(&c.values, ColumnValues::Float(v) if v.len() == rows.len())));
    same_table(&cols, &headers, &rows, 5e-10);
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(manifest.contains("history.parquet") && manifest.contains("history.csv"));

    let only = scratch("run-parquet-only");
    let o = dycurv(&[
        "run",
        MODEL,
        "--set",
        "scenario.duration=0.3",
        "--set",
        "scenario.steady_window=0.1",
        "--format",
        "parquet",
        "--out",
        only.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(only.join("history.parquet").is_file() && only.join("summary.json").is_file());
    assert!(!only.join("history.csv").exists());
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&only);
}

/// `steady.parquet` of a small sweep equals `steady.csv` cell for cell (the table is made from
/// the CSV text, so numbers are the CSV's exactly).
#[test]
fn a_steady_table_reads_back_as_its_csv() {
    let out = scratch("steady");
    let o = dycurv(&[
        "steady",
        MODEL,
        "--degree",
        "5,10",
        "--speed",
        "45ft/s",
        "--superelevation",
        "6.2",
        "--format",
        "csv,parquet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let cols = read_table(&out.join("steady.parquet")).unwrap();
    let (headers, rows) = csv_of(&out.join("steady.csv"));
    assert_eq!(rows.len(), 2);
    same_table(&cols, &headers, &rows, 0.0);
    let _ = std::fs::remove_dir_all(&out);
}
