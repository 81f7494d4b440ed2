//! A planned batch (`dycurv batch ... --plan-only`) run in shards and merged: the merged
//! tables do not depend on how the plan was cut (1, 3 or 7 shards) and equal a local
//! `dycurv batch` of the same cases; a shard killed part-way leaves no case folder that looks
//! complete, and running it again completes only the missing cases; a changed input is
//! refused; the Parquet tables read back equal the CSV ones. The cases are short runs
//! (`scenario.duration` varied, a 0.1 s steady window, `--summary-only`), so that each test takes a second or two.

use std::path::Path;
use std::process::{Command, Stdio};

mod common;

use common::{dycurv, scratch, text};

const MODEL: &str = "models/conventional-new-aar.ron";
const TEN: &str = "models/scenarios/curve-entry-10deg.ron";
const FIVE: &str = "models/scenarios/curve-entry-5deg.ron";

/// The batch arguments of the small plan: 2 scenarios x 7 durations = 14 cases.
fn small_batch(out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "batch",
        MODEL,
        "--scenarios",
        &format!("{TEN},{FIVE}"),
        "--summary-only",
        "--vary",
        "scenario.duration=0.2,0.25,0.3,0.35,0.4,0.45,0.5",
        "--vary",
        "scenario.steady_window=0.1",
        "--out",
        out.to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

fn ok(args: &[String]) -> String {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = dycurv(&a);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{args:?}: {}{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    text(&o.stderr)
}

fn run(args: &[&str]) -> std::process::Output {
    dycurv(args)
}

/// `batch.csv` with the wall-time column emptied (the one value that differs between runs).
fn csv_without_wall_times(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("batch.csv")).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let headers = r.headers().unwrap().clone();
    let wall = headers.iter().position(|h| h == "wall_time [s]").unwrap();
    let mut out = headers.iter().collect::<Vec<_>>().join(",");
    out.push('\n');
    for rec in r.records() {
        let rec = rec.unwrap();
        let cells: Vec<&str> = rec
            .iter()
            .enumerate()
            .map(|(i, c)| if i == wall { "" } else { c })
            .collect();
        out.push_str(&cells.join("|"));
        out.push('\n');
    }
    out
}

/// `batch.json` without the cases' wall times.
fn json_without_wall_times(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("batch.json")).unwrap()).unwrap();
    for c in v["cases"].as_array_mut().unwrap() {
        c.as_object_mut().unwrap().remove("wall_time_s");
    }
    v
}

fn tables(dir: &Path) -> (String, serde_json::Value, String) {
    (
        csv_without_wall_times(dir),
        json_without_wall_times(dir),
        std::fs::read_to_string(dir.join("batch.md")).unwrap(),
    )
}

/// One plan run as 1, 3 and 7 shards (each into its own copy of the plan) merges to the same
/// tables, byte for byte apart from the wall times, and those equal the tables of a local
/// `dycurv batch` of the same arguments: the cases share nothing, so how they are grouped
/// into processes cannot change a result.
#[test]
fn shards_merge_to_the_local_batch_tables() {
    let local = scratch("local");
    ok(&small_batch(&local, &[]));
    let want = tables(&local);
    assert_eq!(want.1["cases"].as_array().unwrap().len(), 14);
    for n in [1, 3, 7] {
        let dir = scratch(&format!("plan-{n}"));
        ok(&small_batch(&dir, &["--plan-only"]));
        assert!(dir.join("plan.json").is_file());
        assert!(!dir.join("cases").exists(), "planning ran a case");
        for k in 1..=n {
            let shard = format!("{k}/{n}");
            let d = dir.to_str().unwrap();
            let o = run(&["batch", "run", d, "--shard", &shard, "--jobs", "2"]);
            assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        }
        let o = run(&["batch", "status", dir.to_str().unwrap()]);
        assert!(
            text(&o.stdout).contains("14 cases: 14 done, 0 failed"),
            "{}",
            text(&o.stdout)
        );
        let o = run(&["batch", "merge", dir.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let got = tables(&dir);
        assert_eq!(got.0, want.0, "batch.csv, {n} shards");
        assert_eq!(got.1, want.1, "batch.json, {n} shards");
        assert_eq!(got.2, want.2, "batch.md, {n} shards");
        let _ = std::fs::remove_dir_all(&dir);
    }
    let _ = std::fs::remove_dir_all(&local);
}

/// `--shard K/N` and `--cases A..B` select disjoint shares that together make the plan, and a
/// second run of a finished share runs nothing; a merge before every case is done names the
/// missing ones, exits 3 and leaves the folder INCOMPLETE.
#[test]
fn shares_are_disjoint_and_runs_idempotent() {
    let dir = scratch("shares");
    ok(&small_batch(&dir, &["--plan-only"]));
    let d = dir.to_str().unwrap();
    let ran = |args: &[&str]| -> usize {
        let o = run(args);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        text(&o.stderr)
            .lines()
            .filter(|l| l.starts_with('['))
            .count()
    };
    assert_eq!(ran(&["batch", "run", d, "--cases", "1..4"]), 4);
    assert_eq!(
        ran(&["batch", "run", d, "--cases", "3..6"]),
        2,
        "3 and 4 are done"
    );
    let o = run(&["batch", "merge", d]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("8 of 14 cases are missing"), "{err}");
    assert!(dir.join("INCOMPLETE").is_file());
    assert!(
        std::fs::read_to_string(dir.join("batch.csv"))
            .unwrap()
            .contains(",missing,"),
        "missing rows are marked"
    );
    assert_eq!(ran(&["batch", "run", d, "--shard", "2/2"]), 4);
    assert_eq!(ran(&["batch", "run", d, "--shard", "1/2"]), 4);
    assert_eq!(ran(&["batch", "run", d]), 0, "everything is done");
    let o = run(&["batch", "merge", d]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(dir.join("manifest.json").is_file() && !dir.join("INCOMPLETE").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A shard killed (SIGKILL) part-way leaves every case folder it started either complete
/// with its row recorded or marked INCOMPLETE; `status` counts the complete ones as done;
/// running the shard again runs exactly the cases not done, and the merged tables equal those
/// of an uninterrupted run of the same plan.
#[test]
fn a_killed_shard_resumes_where_it_stopped() {
    let whole = scratch("uninterrupted");
    ok(&small_batch(&whole, &["--plan-only"]));
    let w = whole.to_str().unwrap();
    assert_eq!(run(&["batch", "run", w]).status.code(), Some(0));
    assert_eq!(run(&["batch", "merge", w]).status.code(), Some(0));

    let dir = scratch("killed");
    ok(&small_batch(&dir, &["--plan-only"]));
    let d = dir.to_str().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_dycurv"))
        .args(["batch", "run", d, "--jobs", "1"])
        .env("CI", "true")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let cases = dir.join("cases");
    let rows = || {
        std::fs::read_dir(&cases)
            .map(|r| {
                r.filter_map(Result::ok)
                    .filter(|e| e.file_name().to_string_lossy().ends_with(".row.json"))
                    .count()
            })
            .unwrap_or(0)
    };
    let t0 = std::time::Instant::now();
    while rows() < 3 && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let mut complete = 0;
    for e in std::fs::read_dir(&cases).unwrap() {
        let p = e.unwrap().path();
        if !p.is_dir() {
            continue;
        }
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.join("manifest.json").is_file() {
            complete += 1;
            assert!(!p.join("INCOMPLETE").exists(), "{name}");
            assert!(
                cases.join(format!("{name}.row.json")).is_file(),
                "{name} looks complete without its row"
            );
        } else {
            // marked, or killed at the instant its folder was made, before the marker was in
            // place: then it holds nothing but (at most) the marker being written, under its
            // temporary name, and no result that could look complete
            let held: Vec<String> = std::fs::read_dir(&p)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            assert!(
                p.join("INCOMPLETE").is_file()
                    || held
                        .iter()
                        .all(|f| f.starts_with(".partial-") && f.ends_with("INCOMPLETE")),
                "{name}: neither complete nor marked, holding {held:?}"
            );
        }
    }
    assert!(complete < 14, "the shard was not killed part-way");
    let o = run(&["batch", "status", d]);
    assert!(
        text(&o.stdout).contains(&format!("14 cases: {complete} done")),
        "{}",
        text(&o.stdout)
    );
    let o = run(&["batch", "run", d]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let again = text(&o.stderr)
        .lines()
        .filter(|l| l.starts_with('['))
        .count();
    assert_eq!(again, 14 - complete, "only the missing cases ran again");
    assert_eq!(run(&["batch", "merge", d]).status.code(), Some(0));
    assert_eq!(tables(&dir), tables(&whole));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&whole);
}

/// A plan's input copy changed after planning is refused with exit 2, naming the file, before
/// any case runs; so is a folder without a plan.
#[test]
fn a_changed_input_is_refused() {
    let dir = scratch("changed");
    ok(&small_batch(&dir, &["--plan-only"]));
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("plan.json")).unwrap()).unwrap();
    let inputs = plan["inputs"].as_array().unwrap();
    // the model, its geometry spec and four profiles (two distinct here), two scenarios
    assert!(inputs.len() >= 4, "{inputs:?}");
    let scn = inputs
        .iter()
        .find(|i| {
            i["file"]
                .as_str()
                .unwrap()
                .ends_with("curve-entry-5deg.ron")
        })
        .unwrap();
    let file = dir.join(scn["file"].as_str().unwrap());
    let mut t = std::fs::read_to_string(&file).unwrap();
    t.push_str("\n// edited\n");
    std::fs::write(&file, t).unwrap();
    let o = run(&["batch", "run", dir.to_str().unwrap()]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("curve-entry-5deg.ron") && err.contains("changed"),
        "{err}"
    );
    assert!(!dir.join("cases").exists());
    let empty = scratch("no-plan");
    std::fs::create_dir_all(&empty).unwrap();
    let o = run(&["batch", "status", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("plan.json"));
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&empty);
}

/// `--format csv,parquet`: `batch.parquet` read back by the Rust reader holds the columns of
/// `batch.csv` (names without the unit, the unit in the column's metadata) with the same
/// values, numbers as numbers, empty cells as nulls; and, where python3 with pyarrow is
/// importable, pyarrow reads the same.
#[test]
fn parquet_tables_read_back_as_the_csv() {
    use dycurv::output::parquet::{read_table, split_header, ColumnValues};
    let dir = scratch("parquet");
    ok(&small_batch(&dir, &["--format", "csv,parquet"]));
    let cols = read_table(&dir.join("batch.parquet")).unwrap();
    let text_csv = std::fs::read_to_string(dir.join("batch.csv")).unwrap();
    let mut r = csv::Reader::from_reader(text_csv.as_bytes());
    let headers = r.headers().unwrap().clone();
    let records: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(cols.len(), headers.len());
    for (j, (h, col)) in headers.iter().zip(&cols).enumerate() {
        let (name, unit) = split_header(h);
        assert_eq!((col.name.as_str(), col.unit.as_str()), (name, unit));
        for (i, rec) in records.iter().enumerate() {
            let cell = &rec[j];
            match &col.values {
                ColumnValues::Float(v) => {
                    assert_eq!(v[i], cell.parse::<f64>().ok(), "{h} row {i}: {cell}")
                }
                ColumnValues::Int(v) => {
                    assert_eq!(v[i], cell.parse::<i64>().ok(), "{h} row {i}")
                }
                ColumnValues::Bool(v) => assert_eq!(v[i], cell.parse::<bool>().ok(), "{h}"),
                ColumnValues::Text(v) => assert_eq!(v[i].as_deref(), Some(cell), "{h}"),
            }
        }
    }
    let force = cols.iter().find(|c| c.name == "force_peak").unwrap();
    assert!(matches!(force.values, ColumnValues::Float(_)));
    assert_eq!(force.unit, "lb", "the model's US units");
    pyarrow_reads(&dir.join("batch.parquet"), &headers, &records);
    let _ = std::fs::remove_dir_all(&dir);
}

/// pyarrow's view of `file` equals the CSV table, where python3 can import pyarrow.
fn pyarrow_reads(file: &Path, headers: &csv::StringRecord, records: &[csv::StringRecord]) {
    let probe = Command::new("python3")
        .args(["-c", "import pyarrow"])
        .output();
    if !probe.is_ok_and(|o| o.status.success()) {
        println!("skipped the pyarrow check: python3 with pyarrow is not importable here");
        return;
    }
    let script = r#"
import json, sys
import pyarrow.parquet as pq
t = pq.read_table(sys.argv[1])
out = []
for f in t.schema:
    unit = (f.metadata or {}).get(b"unit", b"").decode()
    out.append({"name": f.name, "unit": unit, "values": t.column(f.name).to_pylist()})
print(json.dumps(out))
"#;
    let o = Command::new("python3")
        .args(["-c", script, file.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let cols: Vec<serde_json::Value> = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(cols.len(), headers.len());
    for (j, (h, c)) in headers.iter().zip(&cols).enumerate() {
        let name = dycurv::output::parquet::split_header(h).0;
        assert_eq!(c["name"], name);
        for (i, rec) in records.iter().enumerate() {
            let v = &c["values"][i];
            let cell = &rec[j];
            match v {
                serde_json::Value::Null => assert_eq!(cell, "", "{h} row {i}"),
                serde_json::Value::Number(n) => {
                    assert_eq!(n.as_f64(), cell.parse::<f64>().ok(), "{h} row {i}")
                }
                serde_json::Value::Bool(b) => assert_eq!(b.to_string(), cell, "{h}"),
                serde_json::Value::String(s) => assert_eq!(s, cell, "{h}"),
                other => panic!("{h}: {other}"),
            }
        }
    }
    println!("pyarrow read {} columns equal to the CSV", cols.len());
}
