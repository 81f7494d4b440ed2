//! The `dycurv` binary's argument checks and output folders, run as a user would.
//!
//! README "Exit codes" and "Output folder": bad input or usage is exit 2 and is found before
//! the output folder is touched (an earlier complete result in it stays intact, a new path is
//! not created); a solver failure is exit 3 and keeps the results up to it.

use std::path::PathBuf;

const MODEL: &str = "models/conventional-new-aar.ron";

mod common;

use common::{dycurv, scratch, text};

/// The names of the entries of folder `dir`, sorted.
fn listing(dir: &std::path::Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A folder `tag` holding a complete earlier result (a one-case steady solution, which takes
/// a fraction of a second), with its file listing and manifest text.
fn complete_result(tag: &str) -> (PathBuf, Vec<String>, String) {
    let dir = scratch(tag);
    let o = dycurv(&[
        "steady",
        MODEL,
        "--degree",
        "5",
        "--speed",
        "45ft/s",
        "--superelevation",
        "6.2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let manifest = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    (dir.clone(), listing(&dir), manifest)
}

/// `args` (without `--out`) is a usage error (exit 2) whose message contains each of `named`,
/// found before the output folder is touched: a folder holding a complete earlier result is
/// left exactly as it was, and a new output path is not created. Returns the message.
fn assert_refused_before_output(tag: &str, args: &[&str], named: &[&str]) -> String {
    let (dir, files, manifest) = complete_result(tag);
    let mut with_out: Vec<&str> = args.to_vec();
    with_out.extend(["--out", dir.to_str().unwrap()]);
    let o = dycurv(&with_out);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains("error: usage: "), "{args:?}: {err}");
    assert!(!err.contains("usage: usage:"), "doubled prefix: {err}");
    for n in named {
        assert!(err.contains(n), "{args:?}: {n:?} not named in {err}");
    }
    assert_eq!(listing(&dir), files, "{args:?} changed the earlier result");
    assert_eq!(
        std::fs::read_to_string(dir.join("manifest.json")).unwrap(),
        manifest,
        "{args:?} rewrote the manifest"
    );
    let _ = std::fs::remove_dir_all(&dir);

    let fresh = scratch(&format!("{tag}-fresh"));
    let mut with_out: Vec<&str> = args.to_vec();
    with_out.extend(["--out", fresh.to_str().unwrap()]);
    let o = dycurv(&with_out);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
    assert!(!fresh.exists(), "{args:?} created its output folder");
    err
}

#[test]
fn stability_deceleration_is_checked_before_the_output_folder() {
    for (k, (arg, named)) in [
        (["--deceleration", "0"].as_slice(), "--deceleration 0"),
        (["--deceleration=-1"].as_slice(), "--deceleration -1"),
        // a speed where an acceleration is expected
        (["--deceleration", "1mph"].as_slice(), "mph"),
    ]
    .into_iter()
    .enumerate()
    {
        let mut args = vec!["stability", MODEL, "--speeds", "100,200", "--nonlinear"];
        args.extend(arg);
        assert_refused_before_output(&format!("decel-{k}"), &args, &[named]);
    }
}

#[test]
fn stability_nonlinear_with_one_speed_is_checked_before_the_output_folder() {
    for (k, speeds) in ["100", "100,100"].into_iter().enumerate() {
        assert_refused_before_output(
            &format!("nonlinear-one-speed-{k}"),
            &["stability", MODEL, "--speeds", speeds, "--nonlinear"],
            &["--nonlinear", "two different speeds"],
        );
    }
}

#[test]
fn compare_reference_rtol_is_checked_before_the_output_folder() {
    for (k, arg) in [
        ["--reference-rtol", "0"].as_slice(),
        ["--reference-rtol=-1e-9"].as_slice(),
        ["--reference-rtol", "NaN"].as_slice(),
        ["--reference-rtol", "10"].as_slice(),
    ]
    .into_iter()
    .enumerate()
    {
        let mut args = vec!["compare", MODEL];
        args.extend(arg);
        assert_refused_before_output(&format!("rtol-{k}"), &args, &["--reference-rtol", "(0, 1)"]);
    }
}

/// The superelevation limit is stated in the unit the user typed: degrees for a plain number
/// (the option's default unit) or `deg`, radians for `rad`.
#[test]
fn steady_superelevation_out_of_range_is_checked_before_the_output_folder() {
    let steady = |e: &'static str| {
        [
            "steady",
            MODEL,
            "--degree",
            "5",
            "--speed",
            "45ft/s",
            "--superelevation",
            e,
        ]
    };
    let err = assert_refused_before_output(
        "superelevation-deg",
        &steady("95"),
        &["--superelevation 95", "28.6 deg"],
    );
    assert!(
        !err.contains("rad"),
        "typed in degrees, answered in rad: {err}"
    );
    let err = assert_refused_before_output(
        "superelevation-deg-suffix",
        &steady("40deg"),
        &["--superelevation 40deg", "28.6 deg"],
    );
    assert!(
        !err.contains("rad"),
        "typed in degrees, answered in rad: {err}"
    );
    assert_refused_before_output(
        "superelevation-rad",
        &steady("0.9rad"),
        &["--superelevation 0.9rad", "0.5 rad"],
    );
}

/// `dycurv steady` on the conventional car (US units) with `extra` arguments into a fresh
/// folder `tag`: exit code, stdout, stderr, the folder.
fn steady(tag: &str, extra: &[&str]) -> (Option<i32>, String, String, PathBuf) {
    let dir = scratch(tag);
    let mut args = vec!["steady", MODEL];
    args.extend(extra);
    args.extend(["--out", dir.to_str().unwrap()]);
    let o = dycurv(&args);
    (o.status.code(), text(&o.stdout), text(&o.stderr), dir)
}

/// steady.csv as (header, rows), every cell a string.
fn steady_csv(dir: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(dir.join("steady.csv")).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// No file of folder `dir` (and no printed text) holds a NaN.
fn assert_no_nan(dir: &std::path::Path, printed: &str) {
    assert!(!printed.contains("NaN"), "NaN printed:\n{printed}");
    for f in listing(dir) {
        if f.ends_with(".csv") || f.ends_with(".json") || f == "INCOMPLETE" {
            let t = std::fs::read_to_string(dir.join(&f)).unwrap();
            assert!(!t.contains("NaN"), "NaN in {f}");
        }
    }
}

/// Cant deficiency `V^2/(g R) - phi_se` (report eq. 2-2) in degrees, for a speed in mph, a
/// radius in ft and a superelevation in degrees (standard gravity, 9.80665 m/s^2).
fn cant_deficiency_deg(v_mph: f64, r_ft: f64, e_deg: f64) -> f64 {
    let v = v_mph * 5280.0 / 3600.0;
    (v * v / (9.80665 / 0.3048 * r_ft)).to_degrees() - e_deg
}

/// A sweep with a failing case: every case has its row in steady.csv (a failed one with
/// status `failed`, the reason, and its result columns empty, not NaN or 0), in summary.json
/// and in the printed table; the manifest counts the failed case; exit 3.
#[test]
fn steady_sweep_keeps_a_row_for_every_case_failed_or_not() {
    let (code, out, err, dir) = steady(
        "sweep-failed-row",
        &[
            "--degree",
            "5",
            "--speed",
            "30,1e5", // 1e5 mph: a warning (above any rail vehicle), and no equilibrium
            "--superelevation",
            "6.2",
        ],
    );
    assert_eq!(code, Some(3), "{err}");
    let (header, rows) = steady_csv(&dir);
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name || h.starts_with(&format!("{name} [")))
            .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
    };
    assert_eq!(rows.len(), 2, "one row per case: {rows:?}");
    let (status, reason) = (col("status"), col("reason"));
    let results = [
        "flanging_force",
        "flanging_l_over_v",
        "work_leading_outer_wheel",
        "work_front_truck",
        "work_vehicle",
        "newton_iterations",
        "residual_norm",
    ];
    // 5 degrees of curve (100 ft chord): R = 50 ft / sin 2.5 deg
    let r_ft = 50.0 / 2.5_f64.to_radians().sin();
    for (row, v_mph) in rows.iter().zip([30.0, 1e5]) {
        let num = |name: &str| row[col(name)].parse::<f64>().unwrap();
        assert!((num("radius") - r_ft).abs() < 1e-6 * r_ft, "{row:?}");
        assert!((num("degree_of_curve") - 5.0).abs() < 1e-9, "{row:?}");
        assert_eq!(num("speed"), v_mph);
        let cd = cant_deficiency_deg(v_mph, r_ft, 6.2);
        assert!(
            (num("cant_deficiency") - cd).abs() < 1e-6 * cd.abs(),
            "{row:?}: cant deficiency {cd} deg"
        );
    }
    assert_eq!(rows[0][status], "ok");
    assert!(rows[0][reason].is_empty(), "{:?}", rows[0]);
    for r in results {
        let v: f64 = rows[0][col(r)].parse().unwrap();
        assert!(v.is_finite(), "{r} = {v}");
    }
    assert_eq!(rows[1][status], "failed");
    assert!(rows[1][reason].contains("solver failure"), "{:?}", rows[1]);
    for r in results {
        assert!(
            rows[1][col(r)].is_empty(),
            "{r} of the failed case: {:?}",
            rows[1]
        );
    }
    // the printed table has both cases, the failed one saying why
    assert_eq!(out.matches("1146.3").count(), 2, "{out}");
    assert!(out.contains("failed: solver failure"), "{out}");
    // summary.json: both cases with their status
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let cases = s["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0]["status"], "ok");
    assert_eq!(cases[1]["status"], "failed");
    assert_eq!(cases[1]["solver"]["completed"], false);
    // the manifest describes what is there
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["metadata"]["cases"], 2);
    assert_eq!(m["metadata"]["failed_cases"], 1);
    let csv = m["files"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == "steady.csv")
        .unwrap();
    assert!(
        csv["description"].as_str().unwrap().contains("failed"),
        "{csv}"
    );
    assert_no_nan(&dir, &out);
    let _ = std::fs::remove_dir_all(&dir);

    // a single failing case: its row, not a header-only table
    let (code, out, err, dir) = steady(
        "sweep-one-failed",
        &["--degree", "5", "--speed", "1e5", "--superelevation", "6.2"],
    );
    assert_eq!(code, Some(3), "{err}");
    let (header, rows) = steady_csv(&dir);
    assert_eq!(rows.len(), 1, "{rows:?}");
    let status = header.iter().position(|h| h == "status").unwrap();
    assert_eq!(rows[0][status], "failed");
    assert_no_nan(&dir, &out);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Below a 50 ft radius no 100 ft chord fits, so there is no degree of curve (chord
/// definition): the column is empty (printed `-`), never NaN, and the case is still solved
/// (10 m) or fails as a solver failure with its row (1 mm).
#[test]
fn steady_radius_below_the_chord_has_no_degree_of_curve_and_no_nan() {
    let (code, out, err, dir) = steady(
        "radius-10m",
        &["--radius", "10m", "--speed", "10", "--superelevation", "0"],
    );
    assert_eq!(code, Some(0), "{err}");
    let (header, rows) = steady_csv(&dir);
    assert_eq!(rows.len(), 1);
    let col = |name: &str| header.iter().position(|h| h.starts_with(name)).unwrap();
    assert_eq!(rows[0][col("status")], "ok");
    assert!(rows[0][col("degree_of_curve")].is_empty(), "{:?}", rows[0]);
    let r_ft: f64 = rows[0][col("radius")].parse().unwrap();
    assert!((r_ft - 10.0 / 0.3048).abs() < 1e-6, "{r_ft}");
    assert_no_nan(&dir, &out);
    let _ = std::fs::remove_dir_all(&dir);

    let (code, out, err, dir) = steady(
        "radius-1mm",
        &["--radius", "1mm", "--speed", "10", "--superelevation", "0"],
    );
    assert_eq!(code, Some(3), "{err}");
    let (header, rows) = steady_csv(&dir);
    assert_eq!(rows.len(), 1);
    let col = |name: &str| header.iter().position(|h| h.starts_with(name)).unwrap();
    assert_eq!(rows[0][col("status")], "failed");
    assert!(rows[0][col("degree_of_curve")].is_empty(), "{:?}", rows[0]);
    assert_no_nan(&dir, &out);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A CSV file of folder `dir` as (header, rows of numbers).
fn numeric_csv(dir: &std::path::Path, file: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(dir.join(file)).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn json_file(dir: &std::path::Path, file: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(file)).unwrap()).unwrap()
}

/// From 200 mph the conventional car's hunting strikes the flanges and unloads a wheel
/// completely (README, stability section): the nonlinear run fails (exit 3), and the linear
/// results, written before it, are kept with what the nonlinear run produced up to the
/// failure; `INCOMPLETE` names the failure and the kept files, `nonlinear.json` its time,
/// mode and state, which are the last sample of `nonlinear_history.csv`.
#[test]
fn stability_keeps_the_linear_results_when_the_nonlinear_run_fails() {
    let dir = scratch("nonlinear-lift-off");
    let o = dycurv(&[
        "stability",
        MODEL,
        "--speeds",
        "100,200",
        "--nonlinear",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("unloads completely"), "{err}");
    let files = listing(&dir);
    for f in [
        "stability.csv",
        "stability.json",
        "damping.png",
        "damping.svg",
        "root_locus.png",
        "root_locus.svg",
        "nonlinear_history.csv",
        "nonlinear.json",
        "nonlinear.png",
        "nonlinear.svg",
        "INCOMPLETE",
    ] {
        assert!(files.contains(&f.to_string()), "{f} missing: {files:?}");
    }
    assert!(!files.contains(&"manifest.json".to_string()), "{files:?}");
    let marker = std::fs::read_to_string(dir.join("INCOMPLETE")).unwrap();
    assert!(marker.contains("unloads completely"), "{marker}");
    assert!(!marker.contains("panicked"), "generic reason: {marker}");
    for f in ["stability.json", "stability.csv", "nonlinear_history.csv"] {
        assert!(
            marker.contains(&format!("file: {f}")),
            "{f} not listed: {marker}"
        );
    }
    // the linear results cover both speeds
    let s = json_file(&dir, "stability.json");
    let speeds: Vec<f64> = s["speeds"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["speed"].as_f64().unwrap())
        .collect();
    assert_eq!(speeds, vec![100.0, 200.0]);
    let (_, rows) = numeric_csv(&dir, "stability.csv");
    assert_eq!(rows.len(), 2);
    // the failure: where, in which mode, with the state; the history ends there
    let nl = json_file(&dir, "nonlinear.json");
    assert_eq!(nl["completed"], false);
    let f = &nl["failure"];
    assert_eq!(f["phase"], "limit cycle", "{f}");
    assert!(f["mode"].as_str().unwrap().contains("ws1.contact"), "{f}");
    let t_fail = f["t"].as_f64().unwrap();
    let y_fail = f["state_si"]["ws1.y"].as_f64().unwrap();
    let (header, hist) = numeric_csv(&dir, "nonlinear_history.csv");
    assert_eq!(header, ["time [s]", "speed [mph]", "ws1_lateral [in]"]);
    let last = hist.last().unwrap();
    assert!(
        (last[0] - t_fail).abs() < 1e-6,
        "history ends at {} s",
        last[0]
    );
    assert!(
        (last[2] * 0.0254 - y_fail).abs() < 1e-6 * y_fail.abs(),
        "{} in against {y_fail} m",
        last[2]
    );
    assert!(hist.iter().all(|r| r[1] == 200.0), "constant-speed phase");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A nonlinear run that completes: its history spans the constant-speed phase and the
/// deceleration, `6 s + (V_start - V_end) / a` (here 30 mph at 1 ft/s^2: 44 s), ending at the
/// lowest listed speed; `nonlinear.json` has no failure and the folder is complete.
#[test]
fn stability_nonlinear_run_that_completes_spans_both_phases() {
    let dir = scratch("nonlinear-complete");
    let o = dycurv(&[
        "stability",
        MODEL,
        "--speeds",
        "150,180",
        "--nonlinear",
        "--deceleration",
        "1ft/s^2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let m = json_file(&dir, "manifest.json");
    assert_eq!(m["status"], "complete");
    let nl = json_file(&dir, "nonlinear.json");
    assert_eq!(nl["completed"], true);
    assert!(nl["failure"].is_null());
    assert_eq!(
        json_file(&dir, "stability.json")["nonlinear"],
        "nonlinear.json"
    );
    let (_, hist) = numeric_csv(&dir, "nonlinear_history.csv");
    let last = hist.last().unwrap();
    let t_end = 6.0 + 30.0 * 5280.0 / 3600.0 / 1.0;
    assert!(
        (last[0] - t_end).abs() < 1e-6,
        "ends at {} s, not {t_end}",
        last[0]
    );
    assert!((last[1] - 150.0).abs() < 1e-6, "ends at {} mph", last[1]);
    let (_, env) = numeric_csv(&dir, "nonlinear.csv");
    assert!(!env.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}
