//! Runs the `dycurv` binary as a user would: help, version, bad input and its exit codes.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

use common::{dycurv, scratch, text};

/// `dycurv run` of the conventional new-AAR car on the baseline scenario with its text
/// edited by `edit` (which must change it), written as `file` in the scratch folder `tag`.
/// Returns the exit code, stderr, and whether the run's output folder exists afterwards.
fn run_edited_scenario(
    tag: &str,
    file: &str,
    edit: impl Fn(&str) -> String,
) -> (Option<i32>, String, bool) {
    let dir = scratch(tag);
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string("models/scenarios/curve-entry-10deg.ron").unwrap();
    let edited = edit(&base);
    assert_ne!(edited, base, "the edit did not change the scenario");
    let scn = dir.join(file);
    std::fs::write(&scn, edited).unwrap();
    let out = dir.join("out");
    let o = dycurv(&[
        "run",
        "models/conventional-new-aar.ron",
        "--scenario",
        scn.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let exists = out.exists();
    let _ = std::fs::remove_dir_all(&dir);
    (o.status.code(), text(&o.stderr), exists)
}

/// [`run_edited_scenario`] must be bad input (exit 2) whose message names `file` and each of
/// `named`, with no output folder written.
fn assert_bad_scenario(tag: &str, file: &str, edit: impl Fn(&str) -> String, named: &[&str]) {
    let (code, err, out) = run_edited_scenario(tag, file, edit);
    assert_eq!(code, Some(2), "{err}");
    for n in std::iter::once(&file).chain(named) {
        assert!(err.contains(n), "{n} not named: {err}");
    }
    assert!(!out, "{file}: an output folder was written");
}

#[test]
fn help_explains_every_subcommand_and_the_exit_codes() {
    let out = dycurv(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    let help = text(&out.stdout);
    for word in [
        "geometry",
        "run",
        "compare",
        "steady",
        "stability",
        "Exit codes",
        "Examples",
    ] {
        assert!(help.contains(word), "--help lacks {word:?}:\n{help}");
    }
    for code in [
        "0  success",
        "1  internal error",
        "2  bad input",
        "3  solver failure",
    ] {
        assert!(help.contains(code), "--help lacks exit code {code:?}");
    }
    let out = dycurv(&["steady", "--help"]);
    assert_eq!(out.status.code(), Some(0));
    let help = text(&out.stdout);
    assert!(
        help.contains("--superelevation") && help.contains("--degree"),
        "{help}"
    );
}

#[test]
fn version_names_the_package_version() {
    let out = dycurv(&["--version"]);
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(
        text(&out.stdout).trim(),
        format!("dycurv {}", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn missing_files_are_bad_input_and_named() {
    let out_dir = scratch("missing");
    let out_arg = out_dir.to_string_lossy().into_owned();
    for args in [
        vec!["geometry", "no-such-spec.ron", "--out", &out_arg],
        vec!["run", "no-such-model.ron", "--out", &out_arg],
        vec![
            "run",
            "Cargo.toml",
            "--scenario",
            "no-such-scenario.ron",
            "--out",
            &out_arg,
        ],
    ] {
        let out = dycurv(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        let missing = args.iter().find(|a| a.starts_with("no-such")).unwrap();
        assert!(
            err.contains(missing),
            "{args:?}: message does not name the file: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
    assert!(!out_dir.exists(), "no output folder is made for bad input");
}

#[test]
fn usage_errors_exit_with_2() {
    // steady needs --radius or --degree.
    let out = dycurv(&[
        "steady",
        "Cargo.toml",
        "--speed",
        "45ft/s",
        "--superelevation",
        "6.2",
        "--out",
        "x",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    // A speed that is not a number.
    let out = dycurv(&["stability", "Cargo.toml", "--speeds", "fast", "--out", "x"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("fast"));
    // An unknown solver.
    let out = dycurv(&["run", "Cargo.toml", "--solver", "euler"]);
    assert_eq!(out.status.code(), Some(2));
}

/// Writes a wheel profile file (`wheel.profile`, built by the rail crate), the UIC60 rail
/// profile and a geometry spec for that wheel on UIC60 1:40, 1435 mm gauge, 1360 mm
/// back-to-back.
fn write_spec(dir: &std::path::Path, wheel: dycurv_rail::profile::Profile, name: &str) -> PathBuf {
    use dycurv_rail::profile::{standard, LengthUnit};
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(
        dir.join("wheel.profile"),
        wheel.to_native_string(LengthUnit::Mm, 6),
    )
    .unwrap();
    std::fs::write(
        dir.join("uic60.profile"),
        standard::uic60().to_native_string(LengthUnit::Mm, 6),
    )
    .unwrap();
    let spec = dir.join("spec.ron");
    std::fs::write(
        &spec,
        r#"(
    name: "NAME",
    units: mm,
    wheel: "wheel.profile",
    rail: "uic60.profile",
    wheel_spacing: BackToBack(distance: 1360.0),
    radius: TapeCircle(460.0),
    gauge: 1435.0,
    gauge_height: 14.0,
    rail_inclination: Some(40.0),
    shift: (max: 10.0, step: 0.25),
    display_unit: mm,
    conicity_amplitude: 3.0,
)
"#
        .replace("NAME", name),
    )
    .unwrap();
    spec
}

#[test]
fn geometry_writes_table_summary_plots_and_manifest() {
    let work = scratch("geometry");
    let spec = write_spec(
        &work.join("spec"),
        dycurv_rail::profile::standard::s1002(),
        "S1002 on UIC60 1:40",
    );
    let out = work.join("out");
    let res = dycurv(&[
        "geometry",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));

    for f in [
        "geometry.csv",
        "geometry.json",
        "geometry-radii.png",
        "geometry-radii.svg",
        "geometry-angles.png",
        "geometry-angles.svg",
        "geometry-positions.png",
        "geometry-positions.svg",
        "geometry-conicity.png",
        "geometry-conicity.svg",
        "conicity.csv",
        "manifest.json",
    ] {
        let len = std::fs::metadata(out.join(f))
            .unwrap_or_else(|_| panic!("{f} missing"))
            .len();
        assert!(len > 100, "{f} is only {len} bytes");
    }
    assert!(!out.join("INCOMPLETE").exists());

    // Symmetric pair: the flange clearances (outermost contact jump) of both wheels are equal,
    // and close to the nominal free play (1435 - 1360 - 2 x 32.5 mm flange thickness) / 2 =
    // 5 mm (gauge and flange thickness are measured at different heights, hence the margin).
    // At the jump the contact moves towards the flange: a larger contact angle and radius.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("geometry.json")).unwrap()).unwrap();
    assert_eq!(json["units"], "si");
    assert_eq!(json["length_unit"], "mm");
    let fl = json["flange_clearance_left"]["value"].as_f64().unwrap();
    let fr = json["flange_clearance_right"]["value"].as_f64().unwrap();
    assert!((fl - fr).abs() < 0.05, "left {fl} vs right {fr}");
    assert!((4.0..7.0).contains(&fl), "flange clearance {fl} mm");
    let tp = &json["two_point_left"];
    let as_f = |k: &str| tp[k].as_f64().unwrap();
    assert!(
        as_f("flange_contact_angle") > as_f("tread_contact_angle"),
        "{tp}"
    );
    assert!(
        as_f("flange_rolling_radius") > as_f("tread_rolling_radius"),
        "{tp}"
    );
    let cone = json["conicity"]["equivalent"].as_f64().unwrap();
    assert!(cone > 0.0 && cone < 0.6, "equivalent conicity {cone}");
    assert_eq!(json["conicity"]["amplitude"]["value"], 3.0);

    // Symmetry of the table: delta r(-y) = -delta r(y).
    let mut rdr = csv::Reader::from_path(out.join("geometry.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let ix = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (is, idr) = (ix("shift"), ix("delta_r"));
    let rows: Vec<(f64, f64)> = rdr
        .records()
        .map(|r| {
            let r = r.unwrap();
            (r[is].parse().unwrap(), r[idr].parse().unwrap())
        })
        .collect();
    let at = |y: f64| {
        rows.iter()
            .find(|(s, _)| (s - y).abs() < 1e-9)
            .map(|r| r.1)
            .unwrap()
    };
    for y in [1.0, 2.5, 4.0] {
        assert!((at(y) + at(-y)).abs() < 1e-3, "delta r at ±{y} mm");
        assert!(
            at(y) > 0.0,
            "left wheel rolls on a larger radius when shifted left"
        );
    }

    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["status"], "complete");
    assert_eq!(manifest["files"].as_array().unwrap().len(), 11);
    // The conicity function stops short of the flange clearance, from 0.5 mm in 0.5 mm steps,
    // and at the spec's amplitude (3 mm) it is the single conicity of the summary.
    let cf = &json["conicity_function"];
    assert_eq!(cf["limit_set_by"], "flange clearance");
    assert!((cf["limit"].as_f64().unwrap() - fl.min(fr)).abs() < 1e-9);
    let pts = cf["points"].as_array().unwrap();
    let amps: Vec<f64> = pts
        .iter()
        .map(|p| p["amplitude"].as_f64().unwrap())
        .collect();
    assert!((amps[0] - 0.5).abs() < 1e-12, "{amps:?}");
    assert!(*amps.last().unwrap() < fl.min(fr) && amps.last().unwrap() + 0.5 >= fl.min(fr));
    let at3 = pts
        .iter()
        .find(|p| (p["amplitude"].as_f64().unwrap() - 3.0).abs() < 1e-9)
        .unwrap();
    assert!((at3["tan_gamma_e"].as_f64().unwrap() - cone).abs() < 1e-12);
    if std::env::var_os("DYCURV_KEEP_TEST_PLOTS").is_none() {
        std::fs::remove_dir_all(&work).unwrap();
    }
}

#[test]
fn malformed_spec_names_file_and_line() {
    let work = scratch("bad-spec");
    std::fs::create_dir_all(&work).unwrap();
    let spec = work.join("bad.ron");
    std::fs::write(&spec, "(\n    name: \"x\",\n    units: furlongs,\n)\n").unwrap();
    let res = dycurv(&[
        "geometry",
        spec.to_str().unwrap(),
        "--out",
        work.join("out").to_str().unwrap(),
    ]);
    let err = text(&res.stderr);
    assert_eq!(res.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.ron:3:"), "{err}");
    std::fs::remove_dir_all(&work).unwrap();
}

#[test]
fn geometry_of_a_cone_has_its_taper_as_conicity() {
    // A cone of taper l rolls on radii r0 - l y_w, y_w the contact's lateral coordinate on the
    // wheel. Shifting the wheelset by y moves y_w by y, plus the roll phi = l y / a (a: half the
    // contact spacing) moves it by r0 phi (rotation about the axle, contact r0 below it) and by
    // R_r phi (the contact rolls around the rail crown of radius R_r). So, to first order,
    // delta r = 2 l y (1 + l (r0 + R_r) / a). For a 1:20 cone with r0 = 0.459 m on the UIC60
    // crown (R_r = 0.300 m, contact there for a 1:20 cone on a 1:40 rail) at a = 0.745 m:
    // equivalent conicity 0.05 x 1.0509 = 0.05255. No two-point contact.
    let work = scratch("cone");
    let cone = dycurv_rail::profile::standard::cone(0.05, -0.05, 0.07, 241).unwrap();
    let spec = write_spec(&work.join("spec"), cone, "1:20 cone on UIC60 1:40");
    let out = work.join("out");
    let res = dycurv(&[
        "geometry",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--units",
        "us",
    ]);
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("geometry.json")).unwrap()).unwrap();
    assert_eq!(json["units"], "us");
    assert_eq!(json["length_unit"], "in");
    let cone = json["conicity"]["equivalent"].as_f64().unwrap();
    let l = 0.05;
    let expected = l * (1.0 + l * (0.459 + 0.300) / 0.745);
    assert!(
        (cone - expected).abs() < 0.003 * expected,
        "equivalent conicity {cone}, expected {expected}"
    );
    assert!(
        json["flange_clearance_left"].is_string(),
        "{}",
        json["flange_clearance_left"]
    );
    // 3 mm amplitude written in inches.
    let amp = json["conicity"]["amplitude"]["value"].as_f64().unwrap();
    assert!((amp - 3.0 / 25.4).abs() < 1e-9, "{amp}");
    // A cone has the same conicity at every amplitude, and so has delta r / (2 y): the
    // first-order result above holds at every amplitude up to the end of the shift range
    // (10 mm; no flange), its nonlinear terms being of order (y / a)^2 ~ 2e-4. The csv is in
    // the chosen unit system: amplitudes from 0.5 mm = 0.019685 in.
    let mut rdr = csv::Reader::from_path(out.join("conicity.csv")).unwrap();
    assert_eq!(
        rdr.headers().unwrap().iter().collect::<Vec<_>>(),
        ["amplitude", "tan_gamma_e", "intercept", "delta_r_over_2y"]
    );
    let rows: Vec<Vec<f64>> = rdr
        .records()
        .map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 19, "0.5 to 9.5 mm");
    assert!((rows[0][0] - 0.5 / 25.4).abs() < 1e-9, "{}", rows[0][0]);
    for r in &rows {
        for (what, v) in [("tan gamma_e", r[1]), ("delta r / 2y", r[3])] {
            assert!(
                (v - expected).abs() < 0.003 * expected,
                "{what} {v} at {} in, expected {expected}",
                r[0]
            );
        }
    }
    let spread = rows.iter().map(|r| r[1]).fold(f64::NEG_INFINITY, f64::max)
        - rows.iter().map(|r| r[1]).fold(f64::INFINITY, f64::min);
    assert!(spread < 1e-3 * expected, "conicity varies by {spread}");
    assert_eq!(
        json["conicity_function"]["limit_set_by"],
        "shift range of the spec (single-point pair)"
    );
    assert!(out.join("geometry-conicity.svg").exists());
    std::fs::remove_dir_all(&work).unwrap();
}

#[test]
fn shipped_aar_spec_reproduces_the_report_clearance_and_conicity() {
    // The DYCURV report's new AAR 1:20 wheel on worn rail: flange clearance 0.32 in, conicity
    // 0.05 (report, section 2.4.2).
    let spec =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("profiles/aar-new-worn-rail.geometry.ron");
    let out = scratch("aar");
    let res = dycurv(&[
        "geometry",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(res.status.code(), Some(0), "{}", text(&res.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("geometry.json")).unwrap()).unwrap();
    assert_eq!(json["units"], "us");
    assert_eq!(json["flange_clearance_left"]["unit"], "in");
    let fc = json["flange_clearance_left"]["value"].as_f64().unwrap();
    assert!((fc - 0.32).abs() < 0.01, "flange clearance {fc} in");
    let cone = json["conicity"]["equivalent"].as_f64().unwrap();
    assert!((cone - 0.05).abs() < 0.005, "conicity {cone}");
    assert!(out.join("manifest.json").is_file());
    std::fs::remove_dir_all(&out).unwrap();
}

/// `dycurv run` on the first 1.5 s of the baseline curve entry (the front truck breaks away at
/// its centre plate near 0.9 s): every history column carries its unit except the contact-mode
/// codes, and the centre-plate torque printed in the model's US units never exceeds the
/// breakaway torque `T_o` = 7500 ft-lb (a Coulomb bound; written in N m it would reach 10 169).
#[test]
fn run_writes_every_history_column_with_its_unit() {
    let dir = scratch("run-units");
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string("models/scenarios/curve-entry-10deg.ron").unwrap();
    assert!(base.contains("duration: 9.0"));
    let scn = dir.join("short.ron");
    std::fs::write(&scn, base.replace("duration: 9.0", "duration: 1.5")).unwrap();
    let out = dir.join("out");
    let o = dycurv(&[
        "run",
        "models/conventional-new-aar.ron",
        "--scenario",
        scn.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(!out.join("INCOMPLETE").exists());
    for f in [
        "excursions.png",
        "flanging_force_and_work.svg",
        "running_safety.png",
        "running_safety.svg",
        "centre_plate.png",
        "centre_plate.svg",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for h in &header {
        assert!(
            h.ends_with(".mode") || (h.contains(" [") && h.ends_with(']')),
            "column without a unit: {h}"
        );
    }
    let col = header
        .iter()
        .position(|h| *h == "truck1.centre_plate.friction [ft*lb]")
        .expect("front centre-plate torque in ft*lb");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    let peak = rows.iter().map(|r| r[col].abs()).fold(0.0, f64::max);
    assert!(peak <= 7500.0 * (1.0 + 1e-9), "torque {peak} ft-lb");
    // each truck's contact work is the sum over its wheels, the vehicle's over all of them
    let at_unit = |name: &str, unit: &str| {
        header
            .iter()
            .position(|h| *h == format!("{name} [{unit}]"))
            .unwrap_or_else(|| panic!("no column {name} [{unit}]"))
    };
    let at = |name: &str| {
        header
            .iter()
            .position(|h| *h == format!("{name} [ft*lb/ft]"))
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let wheels = |wss: &[u32]| -> Vec<usize> {
        wss.iter()
            .flat_map(|w| ["left", "right"].map(|s| at(&format!("ws{w}.contact.{s}.work"))))
            .collect()
    };
    for (name, wss) in [
        ("truck1.work", vec![1, 2]),
        ("truck2.work", vec![3, 4]),
        ("vehicle.work", vec![1, 2, 3, 4]),
    ] {
        let (c, ws) = (at(name), wheels(&wss));
        for r in &rows {
            let sum: f64 = ws.iter().map(|&i| r[i]).sum();
            assert!(
                (r[c] - sum).abs() <= 1e-6 * (1.0 + sum.abs()),
                "{name}: {} vs {sum}",
                r[c]
            );
        }
    }
    assert!(
        rows.last().unwrap()[at("truck1.work")] > 10.0,
        "the front truck flanges by 1.5 s"
    );
    // the flanging wheel's steepest loaded patch in two-point contact is the flange, at the
    // profile pair's two-point contact angle (1.0997 rad, profiles/README.md, plus the
    // wheelset's roll of about 0.0006 rad)
    let last = rows.last().unwrap();
    let g = last[at_unit("ws1.contact.left.contact_angle", "rad")];
    assert!((g - 1.0997).abs() < 0.002, "flange contact angle {g} rad");
    // Nadal's limit in the summary is taken at the steepest angle the pair can reach: the AAR
    // wheel's 70 degree flange face, with the flange friction 0.3
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let m = &s["wheelsets"][0]["maxima"];
    let lim = m["nadal_limit"].as_f64().unwrap();
    let face = 70_f64.to_radians();
    let nadal = (face.tan() - 0.3) / (1.0 + 0.3 * face.tan());
    assert!(
        (lim - nadal).abs() < 0.02 * nadal,
        "{lim} vs {nadal} at 70 deg"
    );
    let ratio = m["nadal_ratio"].as_f64().unwrap();
    let lv = m["l_over_v"].as_f64().unwrap();
    assert!(
        (ratio - lv / lim).abs() < 1e-9 && ratio < 1.0,
        "{ratio} vs {lv} / {lim}"
    );
    assert!(
        peak > 0.9 * 7500.0,
        "front truck should break away by 1.5 s: {peak}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A malformed irregularity (a negative wavelength) is refused with exit 2, naming the file and
/// the field, before anything runs.
#[test]
fn scenario_with_bad_irregularity_names_the_field() {
    let needle = "bank_axis: LowRail(half_distance: 2.32),";
    let (code, err, out) = run_edited_scenario("irregular", "irregular.ron", |base| {
        base.replace(
            needle,
            &format!("{needle}\n        alignment: Some(Sines([(amplitude: 0.01, wavelength: -60.0, phase: 0.0)])),"),
        )
    });
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("irregular.ron") && err.contains("alignment") && err.contains("wavelength"),
        "{err}"
    );
    assert!(!out, "an output folder was written");
}

/// `--rk4-step`: below the stability bound of the centre-plate friction band (about 0.35 ms on
/// this car) fixed-step RK4 settles on the same curving equilibrium as CVODE (its steady
/// flanging force within 0.1 %), which the report's 0.75 / 0.5 ms steps do not reach (see
/// `tests/curve_entry.rs`); bad steps, a third step and the option with another solver are
/// usage errors (exit 2) that write no output folder.
#[test]
fn rk4_step_below_the_friction_band_bound_settles_like_cvode() {
    let steady = |dir: &PathBuf| -> (f64, bool) {
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        (
            s["flanging_wheel"]["lateral_force"]["steady_state"]
                .as_f64()
                .unwrap(),
            s["steady_state"]["settled"].as_bool().unwrap(),
        )
    };
    let model = "models/conventional-new-aar.ron";
    let (rk, cv) = (scratch("rk4-step"), scratch("rk4-step-cvode"));
    let out = dycurv(&[
        "run",
        model,
        "--solver",
        "rk4",
        "--rk4-step",
        "0.3ms",
        "--out",
        rk.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let out = dycurv(&[
        "run",
        model,
        "--solver",
        "cvode",
        "--out",
        cv.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let ((fr, sr), (fc, sc)) = (steady(&rk), steady(&cv));
    assert!(sr && sc, "settled: RK4 {sr}, CVODE {sc}");
    assert!(((fr - fc) / fc).abs() < 1e-3, "RK4 {fr} vs CVODE {fc}");
    for bad in [
        vec!["--solver", "rk4", "--rk4-step", "0"],
        vec!["--solver", "rk4", "--rk4-step=-1ms"],
        vec!["--solver", "rk4", "--rk4-step", "1ms,1ms,1ms"],
        vec!["--solver", "rk4", "--rk4-step", "1kg"],
        vec!["--solver", "cvode", "--rk4-step", "0.3ms"],
    ] {
        let dir = scratch("rk4-step-bad");
        let mut args = vec!["run", model, "--out", dir.to_str().unwrap()];
        args.extend(bad.iter());
        let out = dycurv(&args);
        assert_eq!(out.status.code(), Some(2), "{bad:?}: {}", text(&out.stderr));
        assert!(text(&out.stderr).contains("--rk4-step"), "{bad:?}");
        assert!(!dir.exists(), "{bad:?} wrote {}", dir.display());
    }
}

/// `dycurv run --solver rk4` checks each fixed step against the linear stability bound of
/// the car at the initial state (and at the final state when its mode has another step). The
/// centre-plate friction's viscous band makes the truck yaw a pure damper there,
/// `lambda = -k_o / I_FZ`, so RK4's real-axis limit gives `h <= 2.785 I_FZ / k_o` (Table 2.1:
/// `I_FZ` = 1251 slug-ft^2, `k_o` = 1e7 ft-lb-s/rad: 0.348 ms). The report's 0.75 / 0.5 ms
/// steps exceed it, and the run says so on stderr and in `summary.json`; at 0.3 ms there is no
/// warning and, on the 2.5 degree curve at 90 ft/s, RK4 meets CVODE's peak and steady
/// flanging force within 1 %; so does `--rk4-step-auto`, whose one step is 0.8 of the bound
/// and is checked at the final (flange-contact) state too.
#[test]
fn rk4_warns_when_its_step_exceeds_the_linear_stability_bound() {
    let summary = |dir: &PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let model = "models/conventional-new-aar.ron";
    let scn = "models/scenarios/curve-entry-2.5deg.ron";
    let run = |dir: &PathBuf, extra: &[&str]| -> String {
        let mut args = vec![
            "run",
            model,
            "--scenario",
            scn,
            "--out",
            dir.to_str().unwrap(),
        ];
        args.extend(extra.iter());
        let out = dycurv(&args);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        text(&out.stderr)
    };
    let (report, fine, cvode) = (
        scratch("rk4-check-report"),
        scratch("rk4-check-fine"),
        scratch("rk4-check-cvode"),
    );
    let err = run(&report, &["--solver", "rk4"]);
    assert!(
        err.contains("warning: the RK4 step 0.750 ms"),
        "no warning for the report's steps: {err}"
    );
    let s = summary(&report);
    let checks = s["solver"]["rk4_step_checks"].as_array().unwrap();
    assert_eq!(checks.len(), 2, "initial and final (flange-contact) mode");
    let band_bound = 2.785_293_563 * 1251.0 / 1.0e7;
    for c in checks {
        let b = c["bound_s"].as_f64().unwrap();
        assert!(
            ((b - band_bound) / band_bound).abs() < 0.03,
            "bound {b} vs 2.785 I_FZ / k_o = {band_bound}"
        );
        assert!(c["limiting_state"].as_str().unwrap().contains("yaw"));
    }
    assert_eq!(s["solver"]["warnings"].as_array().unwrap().len(), 2);
    let err = run(&fine, &["--solver", "rk4", "--rk4-step", "0.3ms"]);
    assert!(!err.contains("warning"), "{err}");
    assert!(summary(&fine)["solver"]["warnings"]
        .as_array()
        .unwrap()
        .is_empty());
    run(&cvode, &["--solver", "cvode"]);
    // --rk4-step-auto: one fixed step, 0.8 of the bound at the start, checked at the end too
    let auto = scratch("rk4-check-auto");
    let err = run(&auto, &["--solver", "rk4", "--rk4-step-auto"]);
    assert!(
        err.contains("RK4 step") && !err.contains("warning"),
        "{err}"
    );
    let checks = summary(&auto)["solver"]["rk4_step_checks"].clone();
    let checks = checks.as_array().unwrap();
    assert_eq!(checks.len(), 2, "initial and final (flange-contact) mode");
    let h = checks[0]["step_s"].as_f64().unwrap();
    assert!(
        ((h - 0.8 * band_bound) / band_bound).abs() < 0.03,
        "step {h} vs 0.8 x {band_bound}"
    );
    let f =
        |s: &serde_json::Value, k: &str| s["flanging_wheel"]["lateral_force"][k].as_f64().unwrap();
    let b = summary(&cvode);
    for (name, a) in [("RK4 0.3 ms", summary(&fine)), ("RK4 auto", summary(&auto))] {
        for k in ["peak", "steady_state"] {
            assert!(
                ((f(&a, k) - f(&b, k)) / f(&b, k)).abs() < 0.01,
                "{k}: {name} {} vs CVODE {}",
                f(&a, k),
                f(&b, k)
            );
        }
    }
    // the batch's --rk4-step-auto gives the same case
    let lean = scratch("rk4-check-batch");
    let cases = batch_cases(
        &[
            model,
            "--scenarios",
            scn,
            "--solver",
            "rk4",
            "--rk4-step-auto",
            "--summary-only",
        ],
        &lean,
        0,
    );
    assert_eq!(
        cases[0]["force_peak"].as_f64().unwrap(),
        f(&summary(&auto), "peak")
    );
    let o = dycurv(&[
        "batch",
        model,
        "--scenarios",
        scn,
        "--rk4-step-auto",
        "--out",
        lean.join("no").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let _ = std::fs::remove_dir_all(&lean);
    // only with RK4, and not together with a given step: usage errors
    for extra in [
        &["--solver", "cvode", "--rk4-step-auto"][..],
        &["--solver", "rk4", "--rk4-step-auto", "--rk4-step", "0.3ms"][..],
    ] {
        let mut args = vec!["run", model, "--out", auto.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = dycurv(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", text(&o.stderr));
    }
    for d in [report, fine, cvode, auto] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// A BDF order outside 1 to 5 in a scenario is bad input naming the file and `max_order`,
/// and no output folder is written.
#[test]
fn scenario_with_bad_bdf_order_names_the_field() {
    for bad in ["0", "6"] {
        let file = format!("order-{bad}.ron");
        assert_bad_scenario(
            "max-order",
            &file,
            |base| {
                base.replace(
                    "rtol: 1e-6,",
                    &format!("rtol: 1e-6,\n    max_order: {bad},"),
                )
            },
            &["max_order"],
        );
    }
}

/// A steady window longer than the run (whose steady values are the means over its last
/// `steady_window` seconds) is bad input naming the field, before anything is written.
#[test]
fn steady_window_longer_than_the_run_is_bad_input() {
    assert_bad_scenario(
        "long-window",
        "window.ron",
        |base| base.replace("steady_window: 1.0,", "steady_window: 20.0,"),
        &["steady_window"],
    );
}

/// A curve entered without a spiral may not step in superelevation (a step in the rails; the
/// report's Figure 3.20 "no spiral entry" cannot be built on real track geometry): bad input,
/// exit 2, naming the scenario file and the sections, before any output folder is made.
#[test]
fn superelevation_step_without_a_spiral_is_bad_input() {
    assert_bad_scenario(
        "bank-step",
        "no-spiral.ron",
        |base| base.replace("Spiral(length: 150.0, shape: Smooth),", ""),
        &["sections[0] and sections[1]"],
    );
}

/// `dycurv batch` with `args` into `dir`, expecting exit code `code`; the cases of its
/// `batch.json`.
fn batch_cases(args: &[&str], dir: &Path, code: i32) -> Vec<serde_json::Value> {
    let mut all = vec!["batch"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", dir.to_str().unwrap()]);
    let out = dycurv(&all);
    assert_eq!(out.status.code(), Some(code), "{}", text(&out.stderr));
    let table: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("batch.json")).unwrap()).unwrap();
    table["cases"].as_array().unwrap().clone()
}

/// `dycurv batch` of `models` on the 5 degree curve into `dir`, two at a time, with `extra`
/// arguments, expecting exit code `code`; the cases of its `batch.json` (asserted to be two).
fn batch_of_two_on_5_degrees(
    dir: &Path,
    models: [&str; 2],
    extra: &[&str],
    code: i32,
) -> Vec<serde_json::Value> {
    let mut args = vec![
        models[0],
        models[1],
        "--scenarios",
        "models/scenarios/curve-entry-5deg.ron",
        "--jobs",
        "2",
    ];
    args.extend_from_slice(extra);
    let cases = batch_cases(&args, dir, code);
    assert_eq!(cases.len(), 2);
    cases
}

/// `dycurv batch`: every model on every scenario, two at a time. The table has a row per
/// case, each case folder holds the `dycurv run` outputs, and a case run in the batch gives
/// the same summary as the same case run alone (the cases share nothing); `--summary-only`
/// gives the same table with only each case's summary written. A missing input file is bad
/// input (exit 2) before anything runs or is written.
#[test]
fn batch_runs_every_model_on_every_scenario_as_run_does() {
    let dir = scratch("batch");
    let models = ["models/conventional-new-aar.ron", "models/fsr1-new-aar.ron"];
    let cases = batch_of_two_on_5_degrees(&dir, models, &[], 0);
    let csv = std::fs::read_to_string(dir.join("batch.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(dir.join("batch.md").exists() && dir.join("manifest.json").exists());
    for (case, model) in cases.iter().zip(models) {
        assert_eq!(case["status"], "ok");
        assert_eq!(case["model"], model);
        let folder = dir.join(case["folder"].as_str().unwrap());
        let in_batch: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap())
                .unwrap();
        assert!(folder.join("history.csv").exists());
        let alone_dir = scratch("batch-alone");
        let o = dycurv(&[
            "run",
            model,
            "--scenario",
            "models/scenarios/curve-entry-5deg.ron",
            "--out",
            alone_dir.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let alone: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(alone_dir.join("summary.json")).unwrap())
                .unwrap();
        for k in ["steady_state", "peak"] {
            let a = alone["flanging_wheel"]["lateral_force"][k]
                .as_f64()
                .unwrap();
            assert_eq!(
                in_batch["flanging_wheel"]["lateral_force"][k]
                    .as_f64()
                    .unwrap(),
                a,
                "{model} {k}"
            );
        }
        assert_eq!(
            case["force_steady"].as_f64().unwrap(),
            alone["flanging_wheel"]["lateral_force"]["steady_state"]
                .as_f64()
                .unwrap()
        );
        // the row's derailment quotient is the largest of the case's wheelsets
        let q = alone["wheelsets"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w["maxima"]["nadal_ratio"].as_f64().unwrap())
            .fold(0.0, f64::max);
        assert_eq!(case["nadal_ratio_max"].as_f64().unwrap(), q);
        assert!(q > 0.0 && q < 1.0, "{model}: derailment quotient {q}");
        let _ = std::fs::remove_dir_all(&alone_dir);
    }
    // --summary-only: the same table, each case folder with its summary and manifest only
    let lean = scratch("batch-lean");
    let lean_cases = batch_of_two_on_5_degrees(&lean, models, &["--summary-only"], 0);
    for (a, b) in lean_cases.iter().zip(&cases) {
        for k in [
            "force_steady",
            "force_peak",
            "work_steady",
            "first_flange_contact",
        ] {
            assert_eq!(a[k], b[k], "{k}");
        }
        let folder = lean.join(a["folder"].as_str().unwrap());
        let mut files: Vec<String> = std::fs::read_dir(&folder)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        assert_eq!(
            files,
            ["manifest.json", "summary.json"],
            "{}",
            folder.display()
        );
    }
    let _ = std::fs::remove_dir_all(&lean);
    let _ = std::fs::remove_dir_all(&dir);
    let bad = scratch("batch-bad");
    let out = dycurv(&[
        "batch",
        models[0],
        "--scenarios",
        "models/scenarios/curve-entry-5deg.ron,models/scenarios/no-such-file.ron",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", text(&out.stderr));
    assert!(text(&out.stderr).contains("no-such-file.ron"));
    assert!(
        !bad.exists(),
        "a batch with a missing file wrote {}",
        bad.display()
    );
}

/// A batch case that cannot run (here: its output folder holds a file dycurv did not write)
/// is reported in the table with its message while the other cases run to the end; the
/// batch then exits 3 and its table is complete.
#[test]
fn batch_keeps_going_past_a_failing_case() {
    let dir = scratch("batch-failing");
    // a previous batch made the folder dycurv's
    let first = dycurv(&[
        "batch",
        "models/conventional-new-aar.ron",
        "--scenarios",
        "models/scenarios/curve-entry-5deg.ron",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(first.status.code(), Some(0), "{}", text(&first.stderr));
    let blocked = dir.join("cases/fsr1-new-aar--curve-entry-5deg");
    std::fs::create_dir_all(&blocked).unwrap();
    std::fs::write(blocked.join("notes.txt"), "not dycurv's").unwrap();
    let cases = batch_of_two_on_5_degrees(
        &dir,
        ["models/conventional-new-aar.ron", "models/fsr1-new-aar.ron"],
        &[],
        3,
    );
    assert_eq!(cases[0]["status"], "ok");
    assert!(dir
        .join(cases[0]["folder"].as_str().unwrap())
        .join("summary.json")
        .exists());
    assert_eq!(cases[1]["status"], "error");
    assert!(
        cases[1]["message"].as_str().unwrap().contains("notes.txt")
            || cases[1]["message"]
                .as_str()
                .unwrap()
                .contains("fsr1-new-aar--curve-entry-5deg"),
        "{}",
        cases[1]["message"]
    );
    assert!(
        blocked.join("notes.txt").exists(),
        "the foreign file was removed"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A case that fails in the solver (here: the 20 degree curve at 95 ft/s instead of its
/// balance speed of 30 ft/s, an unbalance of about 0.87 g, where the leading wheelset's inner
/// wheel lifts off its rail, which the continuous-contact model cannot follow) keeps its
/// results up to the failure in a folder marked `INCOMPLETE`, with the failure (wheelset,
/// wheel, time) in its `summary.json`; the lift-off is located where the wheel's normal force
/// is zero. In a batch the case gets an error row while the other case runs to the end, and
/// the batch exits 3.
#[test]
fn a_wheel_lifting_off_fails_the_run_and_keeps_its_results() {
    let dir = scratch("lift-off");
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string("models/scenarios/curve-entry-20deg.ron").unwrap();
    let fast = base.replace("speed: 30.0,", "speed: 95.0,");
    assert_ne!(fast, base);
    let scn = dir.join("overturning.ron");
    std::fs::write(&scn, fast).unwrap();
    let out = dir.join("out");
    let scenarios = format!("models/scenarios/curve-entry-5deg.ron,{}", scn.display());
    let cases = batch_cases(
        &["models/conventional-new-aar.ron", "--scenarios", &scenarios],
        &out,
        3,
    );
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0]["status"], "ok");
    assert_eq!(cases[1]["status"], "solver failure", "{}", cases[1]);
    let msg = cases[1]["message"].as_str().unwrap();
    assert!(msg.contains("unloads completely"), "{msg}");
    let folder = out.join(cases[1]["folder"].as_str().unwrap());
    assert!(folder.join("INCOMPLETE").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["solver"]["completed"], false);
    let err = summary["solver"]["error"].as_str().unwrap();
    assert!(err.contains("unloads completely"), "{err}");
    let t_fail = summary["solver"]["t_final"].as_f64().unwrap();
    assert!(t_fail > 0.0 && t_fail < 14.0, "{t_fail}");
    // the failure's time, mode and offending state, by name
    let failure = &summary["solver"]["failure"];
    assert_eq!(failure["t"].as_f64().unwrap(), t_fail);
    assert!(
        failure["mode"].as_str().unwrap().contains("2pt"),
        "{failure}"
    );
    let state = failure["state"].as_object().unwrap();
    assert_eq!(state.len(), 42, "the 42 states of the report's Table B.2");
    assert!(state["ws1.y [in]"].as_f64().unwrap() > 0.3, "{failure}");
    // the history stops at the failure, where the lifting wheel's normal force is zero
    let hist = std::fs::read_to_string(folder.join("history.csv")).unwrap();
    let mut lines = hist.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let last = rows.last().unwrap();
    assert!((last[0] - t_fail).abs() < 1e-9, "{} vs {t_fail}", last[0]);
    let wheel = if err.contains("the right wheel") {
        "right"
    } else {
        "left"
    };
    let ws = err
        .split(".contact")
        .next()
        .unwrap()
        .rsplit(' ')
        .next()
        .unwrap();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h.starts_with(name))
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let n = last[col(&format!("{ws}.contact.{wheel}.normal_tread"))]
        + last[col(&format!("{ws}.contact.{wheel}.normal_flange"))];
    let static_load = rows[0][col(&format!("{ws}.contact.{wheel}.vertical_force"))];
    assert!(static_load > 5000.0, "{static_load} lb");
    assert!(
        n.abs() < 1e-3 * static_load,
        "{ws} {wheel}: normal force {n} lb at the lift-off (static {static_load} lb)"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `dycurv run --set PATH=VALUE` is the model file with that number edited: the same summary
/// as a copy of the file with the value written into it (the profile path made absolute), and
/// the override recorded. Doubling the primary longitudinal stiffness stiffens the truck in
/// yaw, so its wheelsets steer less and the flanging force rises (the rigid-truck limit of
/// curving). `dycurv batch --vary` runs every combination, first variation slowest, with the
/// values in its table; a path the model does not have is bad input naming it, before
/// anything is written. Values that are not numbers (an enum variant: the centre plate's rate
/// reading, the spiral's shape) are written as the file writes them and act as the edited
/// file does; a variant the field does not have is refused naming the ones it has.
#[test]
fn set_and_vary_change_model_values_as_an_edited_file_does() {
    let dir = scratch("set-vary");
    std::fs::create_dir_all(&dir).unwrap();
    let model = "models/conventional-new-aar.ron";
    let five = "models/scenarios/curve-entry-5deg.ron";
    // `dycurv run` with `args` into `dir/out`, its summary
    let summary = |args: &[&str], out: &str| -> serde_json::Value {
        let out = dir.join(out);
        let mut all = vec!["run"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let o = dycurv(&all);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
    };
    let force = |s: &serde_json::Value| {
        s["flanging_wheel"]["lateral_force"]["steady_state"]
            .as_f64()
            .unwrap()
    };
    let base = summary(&[model, "--scenario", five], "base");
    let set = summary(
        &[
            model,
            "--scenario",
            five,
            "--set",
            "truck.primary.kx=270000",
        ],
        "set",
    );
    // the same change written into a copy of the file
    let file = common::model_variant(model, "set-vary-stiff", &[("kx: 135000.0", "kx: 270000.0")]);
    let from_file = summary(&[file.to_str().unwrap(), "--scenario", five], "file");
    assert_eq!(set["flanging_wheel"], from_file["flanging_wheel"]);
    assert_eq!(set["contact_work"], from_file["contact_work"]);
    assert_eq!(
        set["overrides"],
        serde_json::json!(["truck.primary.kx=270000"])
    );
    assert_eq!(base["overrides"], serde_json::json!([]));
    assert!(
        force(&set) > 1.02 * force(&base),
        "{} vs {}",
        force(&set),
        force(&base)
    );
    // a value that is not a number, an enum variant, as the file writes it: the same again
    let own = summary(
        &[
            model,
            "--scenario",
            five,
            "--set",
            "truck.secondary.yaw.rate=OwnFrames",
        ],
        "own",
    );
    let file = common::model_variant(
        model,
        "set-vary-own",
        &[("band_slope: 1.0e7)", "band_slope: 1.0e7, rate: OwnFrames)")],
    );
    let own_file = summary(&[file.to_str().unwrap(), "--scenario", five], "own-file");
    assert_eq!(own["flanging_wheel"], own_file["flanging_wheel"]);
    assert_eq!(own["events"], own_file["events"]);
    assert_ne!(own["events"], base["events"]);
    // a scenario number likewise: `scenario.speed` is the scenario file with that speed
    let scn = std::fs::read_to_string(five).unwrap();
    assert!(scn.contains("speed: 60.0,"));
    let fast_file = dir.join("fast.ron");
    std::fs::write(&fast_file, scn.replace("speed: 60.0,", "speed: 70.0,")).unwrap();
    let by_set = summary(
        &[model, "--scenario", five, "--set", "scenario.speed=70"],
        "fast-set",
    );
    let by_file = summary(
        &[model, "--scenario", fast_file.to_str().unwrap()],
        "fast-file",
    );
    assert_eq!(by_set["flanging_wheel"], by_file["flanging_wheel"]);
    // above the 60 ft/s balance speed of the 5 degree curve the flanging force is larger
    assert!(
        force(&by_set) > force(&base),
        "{} vs {}",
        force(&by_set),
        force(&base)
    );
    // batch: 2 x 2 combinations, the first --vary slowest
    let cases = batch_cases(
        &[
            model,
            "--scenarios",
            "models/scenarios/curve-entry-5deg.ron",
            "--summary-only",
            "--vary",
            "truck.primary.kx=135000,270000",
            "--vary",
            "wheelset.contact.mu_flange=0.3,0.4",
        ],
        &dir.join("batch"),
        0,
    );
    // the `parameters` column of a batch's rows
    let parameters = |cases: &[serde_json::Value]| -> Vec<String> {
        cases
            .iter()
            .map(|c| c["parameters"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(
        parameters(&cases),
        [
            "truck.primary.kx=135000; wheelset.contact.mu_flange=0.3",
            "truck.primary.kx=135000; wheelset.contact.mu_flange=0.4",
            "truck.primary.kx=270000; wheelset.contact.mu_flange=0.3",
            "truck.primary.kx=270000; wheelset.contact.mu_flange=0.4",
        ]
    );
    let f = |c: &serde_json::Value| c["force_steady"].as_f64().unwrap();
    assert_eq!(f(&cases[0]), force(&base));
    assert_eq!(f(&cases[2]), force(&set));
    // bad input: exit 2, the message naming what is wrong, no output folder
    let refused = |args: &[&str], out: &Path, needles: &[&str]| {
        let mut all = args.to_vec();
        all.extend(["--out", out.to_str().unwrap()]);
        let o = dycurv(&all);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: no `{n}` in {err}");
        }
        assert!(!out.exists(), "{args:?}: {} was written", out.display());
    };
    // a field the model does not have
    refused(
        &["batch", model, "--vary", "truck.primary.kz=1,2"],
        &dir.join("bad"),
        &["truck.primary.kz", "`kx`"],
    );
    let o = dycurv(&["run", model, "--set", "truck.primary.kx=1,2"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    // --vary takes such values too: the spiral's shape, smooth (the file's) and quadratic
    let shapes = batch_cases(
        &[
            model,
            "--scenarios",
            five,
            "--vary",
            "scenario.track.sections.1.shape=Smooth,Quadratic",
            "--summary-only",
        ],
        &dir.join("shapes"),
        0,
    );
    assert_eq!(
        parameters(&shapes),
        [
            "scenario.track.sections.1.shape=Smooth",
            "scenario.track.sections.1.shape=Quadratic"
        ]
    );
    assert_eq!(f(&shapes[0]), force(&base));
    let peak = |c: &serde_json::Value| c["force_peak"].as_f64().unwrap();
    assert!(peak(&shapes[1]) > peak(&shapes[0]), "{shapes:?}");
    // a variant the field does not have, named with those it has
    refused(
        &["run", model, "--set", "truck.secondary.yaw.rate=Sideways"],
        &dir.join("sideways"),
        &["truck.secondary.yaw.rate", "`Exact` or `OwnFrames`"],
    );
    // a filter cut-off the 5 ms output grid cannot carry (its Nyquist frequency is 100 Hz)
    refused(
        &["run", model, "--set", "scenario.lowpass_cutoff=150"],
        &dir.join("fast-filter"),
        &["lowpass_cutoff", "100 Hz"],
    );
    // a scenario path where there is no scenario file
    refused(
        &[
            "stability",
            model,
            "--speeds",
            "60mph",
            "--set",
            "scenario.speed=30",
        ],
        &dir.join("stab"),
        &["scenario.speed"],
    );
    // dycurv steady takes --set too: its equilibrium (zero centre-plate torque) is the settled
    // run's, with the change recorded in its manifest
    let out = dir.join("steady");
    let o = dycurv(&[
        "steady",
        model,
        "--degree",
        "5",
        "--speed",
        "60ft/s",
        "--superelevation",
        "6.19",
        "--set",
        "truck.primary.kx=270000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let steady: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let steady_force = steady["flanging_wheel"]["lateral_force"]["steady_state"]
        .as_f64()
        .unwrap_or_else(|| panic!("{steady}"));
    assert!(
        (steady_force - force(&set)).abs() < 0.01 * force(&set),
        "steady {steady_force} vs settled {}",
        force(&set)
    );
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(manifest.contains("truck.primary.kx=270000"), "{manifest}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Without `--scenario`, a model named by a path from another working directory finds the
/// default scenario beside it (`<model folder>/scenarios/curve-entry-10deg.ron`); the run's
/// manifest names the file it used.
#[test]
fn default_scenario_is_found_beside_the_model_from_any_directory() {
    let dir = scratch("default-scenario");
    std::fs::create_dir_all(&dir).unwrap();
    assert!(!dir.join("models/scenarios/curve-entry-10deg.ron").exists());
    let model = std::fs::canonicalize("models/conventional-new-aar.ron").unwrap();
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_dycurv"))
        .current_dir(&dir)
        .args(["run", model.to_str().unwrap(), "--out", "out"])
        .env("CI", "true")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    let expected = model
        .parent()
        .unwrap()
        .join("scenarios")
        .join("curve-entry-10deg.ron");
    assert!(
        manifest.contains(&expected.display().to_string().replace('\\', "\\\\")),
        "{manifest}"
    );
    // and a model in a folder without one still fails, naming the file it looked for
    let lone = dir.join("lone.ron");
    std::fs::copy(&model, &lone).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_dycurv"))
        .current_dir(&dir)
        .args(["run", "lone.ron", "--out", "out2"])
        .env("CI", "true")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("models/scenarios/curve-entry-10deg.ron"),
        "{}",
        text(&o.stderr)
    );
}

/// `dycurv track` on the baseline scenario: the table, summary, plot and manifest, and the
/// geometry against closed forms: the heading at the end of the spiral is `L_s / (2 R)` (any
/// spiral whose curvature rises antisymmetrically about its middle turns the track by half
/// the curve's rate over its length), the plan chord across the 600 ft curve is
/// `2 R sin(600 / (2 R))`, and the bank in the curve is `asin(0.5 / 4.64)`; no irregularity.
#[test]
fn track_tabulates_the_scenario_against_its_closed_forms() {
    let dir = scratch("track");
    let o = dycurv(&[
        "track",
        "models/scenarios/curve-entry-10deg.ron",
        "--out",
        dir.to_str().unwrap(),
        "--step",
        "0.5ft",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in [
        "track.csv",
        "track.json",
        "track.png",
        "track.svg",
        "manifest.json",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("track.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "s [ft]");
    let col = |name: &str| header.iter().position(|h| h.starts_with(name)).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let at = |s: f64| rows.iter().find(|r| (r[0] - s).abs() < 1e-9).unwrap();
    let r = 50.0 / 5.0_f64.to_radians().sin(); // degree of curve, chord definition
    let (h, x, y, bank) = (col("heading"), col("x "), col("y "), col("bank"));
    let turn = at(250.0)[h] - at(100.0)[h];
    assert!(
        (turn + 150.0 / (2.0 * r)).abs() < 1e-6,
        "spiral turns {turn} rad"
    );
    let (a, b) = (at(250.0), at(850.0));
    let chord = ((b[x] - a[x]).powi(2) + (b[y] - a[y]).powi(2)).sqrt();
    let expected = 2.0 * r * (600.0 / (2.0 * r)).sin();
    assert!(
        (chord - expected).abs() < 1e-3,
        "chord {chord} ft, {expected}"
    );
    assert!(
        (b[bank] - (0.5_f64 / 4.64).asin()).abs() < 1e-9,
        "{}",
        b[bank]
    );
    assert!(rows.iter().all(|r| r[col("alignment ")] == 0.0));
    assert!(rows.iter().all(|r| r[col("gauge ")] == 0.0));
    let json = std::fs::read_to_string(dir.join("track.json")).unwrap();
    assert!(json.contains("\"kind\": \"spiral\""), "{json}");
}

/// `dycurv compare --set` checks its changes before running anything: an unknown path is bad
/// input naming the field, and no output folder is left behind.
#[test]
fn compare_set_with_an_unknown_field_is_bad_input() {
    let dir = scratch("compare-set");
    let o = dycurv(&[
        "compare",
        "models/conventional-new-aar.ron",
        "--set",
        "truck.primary.kq=1",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("kq"), "{}", text(&o.stderr));
    assert!(!dir.exists());
}

/// Invalid model data (here a negative centre-plate stiffness given with `--set`) is bad
/// input naming the field, found before any output folder exists.
#[test]
fn invalid_model_data_leaves_no_output_folder() {
    let dir = scratch("invalid-model");
    let o = dycurv(&[
        "run",
        "models/conventional-new-aar.ron",
        "--set",
        "truck.secondary.yaw=SpringSlider(breakaway: 7500.0, stiffness: -5.0, damping: 0.0)",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("truck.secondary.yaw.stiffness"),
        "{}",
        text(&o.stderr)
    );
    assert!(!dir.exists(), "an output folder was left behind");
}

/// `dycurv steady` and `dycurv stability` check the vehicle before any output folder exists:
/// invalid model data is bad input naming the field, with no folder left behind (including a
/// stick-slip plate's stiffness, which the steady analysis replaces by the plate's limits).
#[test]
fn steady_and_stability_report_invalid_model_data_before_writing() {
    for (tag, set) in [
        ("weight", "truck.weight=-5"),
        (
            "slider",
            "truck.secondary.yaw=SpringSlider(breakaway: 7500.0, stiffness: -5.0, damping: 0.0)",
        ),
    ] {
        let dir = scratch(&format!("steady-invalid-{tag}"));
        let d = dir.to_str().unwrap();
        let model = "models/conventional-new-aar.ron";
        for args in [
            vec![
                "steady",
                model,
                "--degree",
                "10",
                "--speed",
                "45ft/s",
                "--superelevation",
                "6",
                "--set",
                set,
                "--out",
                d,
            ],
            vec![
                "stability",
                model,
                "--speeds",
                "50",
                "--centre-plate",
                "band",
                "--set",
                set,
                "--out",
                d,
            ],
        ] {
            let o = dycurv(&args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
            let field = set.split('=').next().unwrap();
            let field = if tag == "slider" {
                "truck.secondary.yaw.stiffness"
            } else {
                field
            };
            assert!(text(&o.stderr).contains(field), "{}", text(&o.stderr));
            assert!(!dir.exists(), "{args:?} left an output folder");
        }
    }
}

/// A model or geometry-spec text with its relative file references made absolute, so that a
/// modified copy can be written outside the repository (tests must not add files to
/// `models/` or `profiles/`, which other tests list).
fn absolute_refs(text: &str) -> String {
    let root = std::env::current_dir().unwrap();
    let profiles = root.join("profiles");
    text.replace("\"../profiles/", &format!("\"{}/", profiles.display()))
        .replace("wheel: \"", &format!("wheel: \"{}/", profiles.display()))
        .replace("rail: \"", &format!("rail: \"{}/", profiles.display()))
}

/// A misspelt or unknown field in a vehicle, scenario or geometry-spec file is bad input
/// naming the file, its line and the field (before, serde ignored it and the run went on with
/// the default in its place); no output folder is made.
#[test]
fn unknown_fields_in_input_files_are_bad_input_with_their_line() {
    let tmp = scratch("unknown-fields");
    std::fs::create_dir_all(&tmp).unwrap();
    let model = absolute_refs(&std::fs::read_to_string("models/conventional-new-aar.ron").unwrap());
    let scenario = std::fs::read_to_string("models/scenarios/curve-entry-10deg.ron").unwrap();
    let spec =
        absolute_refs(&std::fs::read_to_string("profiles/aar-new-worn-rail.geometry.ron").unwrap());
    // each text with an unknown field put before the first `key: `, and that line
    let add = |text: &str, key: &str, field: &str| -> (String, usize) {
        let at = text.find(key).unwrap_or_else(|| panic!("no {key}"));
        let line = text[..at].lines().count();
        (format!("{}{field} {}", &text[..at], &text[at..]), line)
    };
    let (m, ml) = add(&model, "roll_inertia: ", "colour: 3.0,");
    let (s, sl) = add(&scenario, "rtol: ", "lowpass_cutof: 5.0,");
    let (g, gl) = add(&spec, "gauge: ", "gauge_colour: 1.0,");
    let mpath = tmp.join("model.ron");
    let gpath = tmp.join("spec.geometry.ron");
    let spath = tmp.join("scenario.ron");
    std::fs::write(&mpath, m).unwrap();
    std::fs::write(&gpath, g).unwrap();
    std::fs::write(&spath, s).unwrap();
    let cases: [(&Path, usize, &str, Vec<&str>); 3] = [
        (&mpath, ml, "colour", vec!["run", mpath.to_str().unwrap()]),
        (
            &spath,
            sl,
            "lowpass_cutof",
            vec!["track", spath.to_str().unwrap()],
        ),
        (
            &gpath,
            gl,
            "gauge_colour",
            vec!["geometry", gpath.to_str().unwrap()],
        ),
    ];
    let mut failures = Vec::new();
    for (file, line, field, mut args) in cases {
        let out = tmp.join(field);
        args.extend(["--out", out.to_str().unwrap()]);
        let o = dycurv(&args);
        let err = text(&o.stderr);
        if o.status.code() != Some(2)
            || !err.contains(&format!("{}:{line}:", file.display()))
            || !err.contains(&format!("`{field}`"))
            || out.exists()
        {
            failures.push(format!("{field}: exit {:?}, {err}", o.status.code()));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Values a file may hold but the model cannot use are bad input named by their field, found
/// before anything runs: a truck name that would break the channel names and `--set` paths
/// (before, `"tr,uck1"` failed after the whole run with an internal error, and `""` ran with
/// channels named `.y`), and wheels mounted with their flange backs wider apart than the
/// gauge (before, a single-point "profile pair" with negative conicity).
#[test]
fn unusable_names_and_mountings_are_bad_input() {
    let tmp = scratch("unusable-values");
    std::fs::create_dir_all(&tmp).unwrap();
    let model = absolute_refs(&std::fs::read_to_string("models/conventional-new-aar.ron").unwrap());
    let spec =
        absolute_refs(&std::fs::read_to_string("profiles/aar-new-worn-rail.geometry.ron").unwrap());
    let mut failures = Vec::new();
    let mut check = |what: &str, file: &Path, args: &[&str], field: &str| {
        let out = tmp.join(what);
        let mut a = args.to_vec();
        a.extend(["--out", out.to_str().unwrap()]);
        let o = dycurv(&a);
        let err = text(&o.stderr);
        if o.status.code() != Some(2) || !err.contains(field) || out.exists() {
            failures.push(format!("{what}: exit {:?}, {err}", o.status.code()));
        }
        assert!(file.exists());
    };
    for (k, name) in ["tr,uck1", "", "truck 1", "tr.uck1"]
        .into_iter()
        .enumerate()
    {
        let m = tmp.join(format!("bad-truck-name-{k}.ron"));
        std::fs::write(
            &m,
            model.replacen("name: \"truck1\"", &format!("name: {name:?}"), 1),
        )
        .unwrap();
        check(
            &format!("name-{k}"),
            &m,
            &["run", m.to_str().unwrap()],
            "trucks[0].name",
        );
    }
    // two trucks of one name: the second is named
    let m = tmp.join("same-truck-names.ron");
    std::fs::write(
        &m,
        model.replacen("name: \"truck2\"", "name: \"truck1\"", 1),
    )
    .unwrap();
    check(
        "same-names",
        &m,
        &["run", m.to_str().unwrap()],
        "trucks[1].name",
    );
    let g = tmp.join("bad-back-to-back.geometry.ron");
    std::fs::write(
        &g,
        spec.replacen(
            "BackToBack(distance: 53.375)",
            "BackToBack(distance: 60.0)",
            1,
        ),
    )
    .unwrap();
    check(
        "back-to-back",
        &g,
        &["geometry", g.to_str().unwrap()],
        "wheel_spacing.distance",
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A unit written once after the last value of a list applies to every value: on the SI
/// example car (km/h by default) `--speeds 40,60,80mph` is the same sweep as
/// `40mph,60mph,80mph`, and 64.37, 96.56 and 128.75 km/h are its rows; a list mixing bare
/// values with units elsewhere is a usage error, since the bare values' unit would be a guess.
#[test]
fn a_unit_after_the_last_value_of_a_list_applies_to_all() {
    let speeds_of = |list: &str| -> Vec<f64> {
        let dir = scratch(&format!("shared-unit-{}", list.replace([',', '/'], "_")));
        let o = dycurv(&[
            "stability",
            "models/conventional-new-aar.ron",
            "--units",
            "si",
            "--speeds",
            list,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{list}: {}", text(&o.stderr));
        let csv = std::fs::read_to_string(dir.join("stability.csv")).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let c = header.iter().position(|h| h.starts_with("speed")).unwrap();
        lines
            .map(|l| l.split(',').nth(c).unwrap().parse::<f64>().unwrap())
            .collect()
    };
    let shared = speeds_of("40,60,80mph");
    let each = speeds_of("40mph,60mph,80mph");
    assert_eq!(shared, each);
    for (got, mph) in shared.iter().zip([40.0, 60.0, 80.0]) {
        assert!((got - mph * 1.609_344).abs() < 0.01, "{got} km/h");
    }
    let dir = scratch("shared-unit-mixed");
    let o = dycurv(&[
        "stability",
        "models/conventional-new-aar.ron",
        "--speeds",
        "40mph,60,80",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("--speeds"));
    assert!(!dir.exists());
}

/// A profile pair without a valid contact (here one wheel point 1e300 in high, which the
/// profile reader accepts as a finite number) is bad input for `dycurv geometry`, as for
/// `dycurv run`: exit 2 naming the spec, and no output folder (it was exit 3, "results kept",
/// with nothing written).
#[test]
fn geometry_of_a_profile_pair_without_contact_is_bad_input() {
    let tmp = scratch("geometry-no-contact");
    std::fs::create_dir_all(&tmp).unwrap();
    let wheel = std::fs::read_to_string("profiles/aar-1in20-new.profile").unwrap();
    let mut in_points = false;
    let mut k = 0;
    let bad: Vec<String> = wheel
        .lines()
        .map(|l| {
            if l.starts_with("points:") {
                in_points = true;
            } else if in_points && l.split_whitespace().count() == 2 {
                k += 1;
                if k == 200 {
                    return format!("{} 1e300", l.split_whitespace().next().unwrap());
                }
            }
            l.to_string()
        })
        .collect();
    let wpath = tmp.join("wheel.profile");
    std::fs::write(&wpath, bad.join("\n") + "\n").unwrap();
    let spec =
        absolute_refs(&std::fs::read_to_string("profiles/aar-new-worn-rail.geometry.ron").unwrap())
            .replace(
                &format!(
                    "{}",
                    std::env::current_dir()
                        .unwrap()
                        .join("profiles/aar-1in20-new.profile")
                        .display()
                ),
                wpath.to_str().unwrap(),
            );
    let spath = tmp.join("spec.geometry.ron");
    std::fs::write(&spath, spec).unwrap();
    let out = tmp.join("out");
    let o = dycurv(&[
        "geometry",
        spath.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains(spath.to_str().unwrap()));
    // and the profile file with the line of the point (issue 24)
    assert!(
        text(&o.stderr).contains(&format!("{}:", wpath.display())),
        "{}",
        text(&o.stderr)
    );
    assert!(!out.exists());
}
