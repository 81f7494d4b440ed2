//! Hostile input, run as a user would (issue 24): inputs that are finite, of the right sign and
//! absurd in size, odd command lines, and output folders of earlier runs.
//!
//! Every example of the issue ends as a named error (exit 2), a warning, or a solver failure
//! with its report (exit 3); none ends as an internal error (exit 1), a panic, or a run that
//! goes on for minutes. The limits are those of `src/limits.rs` (README "Exit codes").

use std::path::{Path, PathBuf};

mod common;

use common::{dycurv, scratch, text};

const MODEL: &str = "models/conventional-new-aar.ron";
const SHORT: &str = "tests/data/curve-entry-short.ron";

/// A variant of the 2 s curve entry written under the test target's temporary directory.
fn scenario_variant(name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut t = std::fs::read_to_string(SHORT).unwrap();
    for (from, to) in edits {
        assert!(t.contains(from), "no `{from}` in {SHORT}");
        t = t.replace(from, to);
    }
    let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.ron"));
    // written under a name of its own and renamed into place: two tests write the same
    // variant, and a test reading it while the other truncates it read an empty file
    let tmp = p.with_extension(format!("ron.{:?}.tmp", std::thread::current().id()));
    std::fs::write(&tmp, t).unwrap();
    std::fs::rename(&tmp, &p).unwrap();
    p
}

/// A 0.3 s run of the short curve entry (its steady window 0.1 s): a fraction of a second.
fn quick_scenario() -> PathBuf {
    scenario_variant(
        "hostile-quick",
        &[
            ("duration: 2.0", "duration: 0.3"),
            ("steady_window: 0.5", "steady_window: 0.1"),
        ],
    )
}

fn profiles() -> PathBuf {
    std::fs::canonicalize("profiles").unwrap()
}

/// A geometry spec variant of `profiles/aar-new-worn-rail.geometry.ron` (profile paths made
/// absolute).
fn spec_variant(name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let mut t = std::fs::read_to_string("profiles/aar-new-worn-rail.geometry.ron")
        .unwrap()
        .replace("wheel: \"", &format!("wheel: \"{}/", profiles().display()))
        .replace("rail: \"", &format!("rail: \"{}/", profiles().display()));
    for (from, to) in edits {
        assert!(t.contains(from), "no `{from}` in the spec");
        t = t.replace(from, to);
    }
    let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.geometry.ron"));
    std::fs::write(&p, t).unwrap();
    p
}

/// `args` (with `--out` added) exits with 2, naming each of `named`, and writes no folder.
fn refused(tag: &str, args: &[&str], named: &[&str]) -> String {
    let out = scratch(tag);
    let mut a: Vec<&str> = args.to_vec();
    a.extend(["--out", out.to_str().unwrap()]);
    let o = dycurv(&a);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    for n in named {
        assert!(err.contains(n), "{args:?}: {n:?} not named in: {err}");
    }
    assert!(!err.contains("internal error"), "{err}");
    assert!(!out.exists(), "{args:?} created its output folder");
    err
}

#[test]
fn geometry_ranges_steps_and_sizes_are_named_errors() {
    for (k, (edit, named)) in [
        (
            (
                "shift: (max: 0.5, step: 0.0025)",
                "shift: (max: 1e23, step: 0.0025)",
            ),
            "shift",
        ),
        (
            (
                "shift: (max: 0.5, step: 0.0025)",
                "shift: (max: 0.5, step: 1e-30)",
            ),
            "shift",
        ),
        (
            ("conicity_amplitude: 0.1", "conicity_amplitude: 1e-300"),
            "conicity_amplitude",
        ),
        (
            ("CentredRollingRadius(14.0)", "CentredRollingRadius(1e-320)"),
            "radius",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let spec = spec_variant(&format!("hostile-{k}"), &[edit]);
        let err = refused(
            &format!("geometry-{k}"),
            &["geometry", spec.to_str().unwrap()],
            &[&format!("field `{named}`")],
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn a_spiked_profile_point_is_reported_against_the_profile_file_and_point() {
    // the 800th point of the wheel profile raised by half an inch
    let text = std::fs::read_to_string("profiles/aar-1in20-new.profile").unwrap();
    let first = text.lines().position(|l| l == "points:").unwrap() + 1;
    let spiked = first + 800;
    let lines: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == spiked {
                let mut it = l.split_whitespace();
                let (y, z): (f64, f64) = (
                    it.next().unwrap().parse().unwrap(),
                    it.next().unwrap().parse().unwrap(),
                );
                format!("{y:.10} {:.10}", z + 0.5)
            } else {
                l.to_string()
            }
        })
        .collect();
    let profile = Path::new(env!("CARGO_TARGET_TMPDIR")).join("spiked.profile");
    std::fs::write(&profile, lines.join("\n") + "\n").unwrap();
    let shipped = format!("{}/aar-1in20-new.profile", profiles().display());
    let spiked_path = profile.display().to_string();
    let spec = spec_variant(
        "hostile-spiked",
        &[(shipped.as_str(), spiked_path.as_str())],
    );
    let err = refused(
        "spiked",
        &["geometry", spec.to_str().unwrap()],
        &[&format!("spiked.profile:{}:", spiked + 1), "spike"],
    );
    assert!(err.contains("field `wheel`"), "{err}");
}

#[test]
fn work_beyond_the_limits_is_refused_with_the_estimate_and_the_option() {
    let s = ["--scenario", SHORT];
    for (k, (extra, named)) in [
        (
            vec!["--set", "scenario.duration=1e308"],
            vec!["duration", "--allow-large"],
        ),
        (
            vec!["--set", "scenario.duration=1e30"],
            vec!["duration", "seconds of simulated time"],
        ),
        (
            vec!["--set", "scenario.output_interval=1e-9"],
            vec!["output_interval", "samples", "--allow-large"],
        ),
        (
            vec!["--solver", "rk4", "--rk4-step", "1e-12"],
            vec!["--rk4-step", "2.000e12 RK4 steps", "--allow-large"],
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let mut a = vec!["run", MODEL];
        a.extend(s);
        a.extend(extra.iter().copied());
        refused(&format!("limit-{k}"), &a, &named);
    }
    // --allow-large lifts a limit a million times, not without end
    let mut a = vec![
        "run",
        MODEL,
        "--allow-large",
        "--set",
        "scenario.duration=1e308",
    ];
    a.extend(s);
    refused("limit-lifted", &a, &["beyond even --allow-large"]);
}

#[test]
fn nonlinear_continuation_and_batch_sizes_are_refused_before_running() {
    refused(
        "decel",
        &[
            "stability",
            MODEL,
            "--speeds",
            "40,80mph",
            "--nonlinear",
            "--deceleration",
            "1e-300",
        ],
        &["--deceleration", "seconds of simulated time"],
    );
    // a million cases
    let values: Vec<String> = (0..1000).map(|i| format!("{}", 1.0e5 + i as f64)).collect();
    let kx = format!("truck.primary.kx={}", values.join(","));
    let mu: Vec<String> = (0..1000)
        .map(|i| format!("{}", 0.1 + 1e-4 * i as f64))
        .collect();
    let mu = format!("wheelset.contact.mu_flange={}", mu.join(","));
    refused(
        "batch-cases",
        &[
            "batch",
            MODEL,
            "--scenarios",
            SHORT,
            "--vary",
            &kx,
            "--vary",
            &mu,
            "--summary-only",
        ],
        &["--vary", "1.000e6 batch cases"],
    );
    refused(
        "track-step",
        &["track", SHORT, "--step", "1e308m"],
        &["--step", "longer than the track"],
    );
    refused(
        "steady-speed",
        &[
            "steady",
            MODEL,
            "--degree",
            "5",
            "--speed",
            "1e308",
            "--superelevation",
            "6.2",
        ],
        &["--speed 1e308", "1000 times"],
    );
    refused(
        "cant-deficiency",
        &[
            "steady",
            MODEL,
            "--degree",
            "5",
            "--cant-deficiency",
            "1e308",
            "--superelevation",
            "6.2",
        ],
        &["--cant-deficiency 1e308"],
    );
}

#[test]
fn values_that_gave_internal_errors_are_named() {
    for (k, (set, field)) in [
        ("truck.secondary_height=1e30", "truck.secondary_height"),
        (
            "truck.secondary.yaw.band_slope=1e-320",
            "truck.secondary.yaw.band_slope",
        ),
        ("wheelset.roll_inertia=1e308", "wheelset.roll_inertia"),
        (
            "wheelset.contact.mu_flange=1e308",
            "wheelset.contact.mu_flange",
        ),
        ("truck.half_wheelbase=1e-30", "truck.half_wheelbase"),
        (
            "carbody.height_above_secondary=2.9e6",
            "carbody.height_above_secondary",
        ),
        (
            "scenario.track.sections.0.length=1e30",
            "track.sections[0].length",
        ),
        (
            "scenario.track.sections.1.length=1e-300",
            "track.sections[1].length",
        ),
        (
            "scenario.leading_wheelset_start=-1e308",
            "leading_wheelset_start",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        refused(
            &format!("value-{k}"),
            &["run", MODEL, "--scenario", SHORT, "--set", set],
            &[field],
        );
    }
}

/// Runs the quick scenario with `sets`, returning exit code, stderr and summary.json.
fn quick_run(tag: &str, sets: &[&str]) -> (Option<i32>, String, serde_json::Value) {
    let out = scratch(tag);
    let scn = quick_scenario();
    let mut a = vec!["run", MODEL, "--scenario", scn.to_str().unwrap()];
    for s in sets {
        a.extend(["--set", s]);
    }
    a.extend(["--out", out.to_str().unwrap()]);
    let o = dycurv(&a);
    let err = text(&o.stderr);
    let summary = std::fs::read_to_string(out.join("summary.json"))
        .unwrap_or_else(|e| panic!("{sets:?}: no summary ({e}): {err}"));
    let _ = std::fs::remove_dir_all(&out);
    (
        o.status.code(),
        err,
        serde_json::from_str(&summary).unwrap(),
    )
}

#[test]
fn implausible_values_are_warnings_with_their_reason() {
    let (code, err, summary) = quick_run(
        "warn",
        &[
            "wheelset.contact.mu_flange=5",
            "wheelset.contact.flange.f11=0",
            "carbody.height_above_secondary=20",
            "wheelset.contact.creep_law=LinearKalker",
        ],
    );
    assert!(matches!(code, Some(0) | Some(3)), "{err}");
    let warnings: Vec<String> = summary["warnings"]
        .as_array()
        .expect("a warnings list")
        .iter()
        .map(|w| w.as_str().unwrap().to_string())
        .collect();
    for field in [
        "wheelset.contact.mu_flange",
        "wheelset.contact.flange.f11",
        "carbody.height_above_secondary",
        // a parameter the model does not use with Kalker's linear theory
        "wheelset.contact.mu_tread",
    ] {
        let w = warnings
            .iter()
            .find(|w| w.contains(&format!("`{field}`")))
            .unwrap_or_else(|| panic!("no warning for {field}: {warnings:?}"));
        assert!(
            err.contains(&format!("warning: {w}")),
            "{field} not on stderr: {err}"
        );
    }
    // the shipped car has none
    let (code, err, summary) = quick_run("nowarn", &[]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(summary["warnings"], serde_json::json!([]), "{err}");
}

#[test]
fn messages_name_the_position_the_option_and_the_empty_entry() {
    // invalid UTF-8: line and column
    let mut bytes = std::fs::read(SHORT).unwrap();
    bytes.splice(0..0, b"// 10\xb0 curve\n".iter().copied());
    let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join("latin1-scenario.ron");
    std::fs::write(&p, bytes).unwrap();
    refused(
        "utf8",
        &["run", MODEL, "--scenario", p.to_str().unwrap()],
        &["latin1-scenario.ron", "line 1, column 6"],
    );
    refused(
        "empty-entry",
        &["batch", MODEL, "--scenarios", &format!("{SHORT},,{SHORT}")],
        &["empty entry"],
    );
    refused(
        "empty-speed",
        &["stability", MODEL, "--speeds", "40,,80"],
        &["empty entry"],
    );
    // a negative value as a separate argument is a value, not an option
    let out = scratch("negative");
    let o = dycurv(&[
        "steady",
        MODEL,
        "--degree",
        "5",
        "--speed",
        "45ft/s",
        "--superelevation",
        "-6.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let _ = std::fs::remove_dir_all(&out);
}

/// The names in folder `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

#[test]
fn a_run_owns_its_folder_and_removes_an_earlier_runs_files() {
    let out = scratch("owned");
    let o_s = out.to_str().unwrap();
    let scn = quick_scenario();
    let scn = scn.to_str().unwrap();
    let batch = |speeds: &str| {
        let o = dycurv(&[
            "batch",
            MODEL,
            "--scenarios",
            scn,
            "--vary",
            speeds,
            "--summary-only",
            "--jobs",
            "2",
            "--out",
            o_s,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    };
    batch("scenario.speed=40,45");
    assert_eq!(listing(&out.join("cases")).len(), 2);
    // a smaller batch into the larger one's folder: only its own case is left
    batch("scenario.speed=45");
    assert_eq!(
        listing(&out.join("cases")).len(),
        1,
        "{:?}",
        listing(&out.join("cases"))
    );
    // a run into the batch's folder: no batch table, no cases
    let o = dycurv(&["run", MODEL, "--scenario", scn, "--out", o_s]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let files = listing(&out);
    assert!(
        !files
            .iter()
            .any(|f| f == "cases" || f.starts_with("batch.")),
        "{files:?}"
    );
    assert!(files.iter().any(|f| f == "history.csv"), "{files:?}");
    // a track table into the run's folder: the run's files go
    let o = dycurv(&["track", scn, "--out", o_s]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let files = listing(&out);
    assert!(
        !files
            .iter()
            .any(|f| f == "history.csv" || f == "summary.json"),
        "{files:?}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_run_stopped_by_its_work_limit_reports_time_mode_and_stiffest_state() {
    // the baseline car with a limit of 10 steps per simulated second after 50 steps: CVODE
    // needs hundreds per second on the curve entry, so it stops early, keeping its samples
    let scn = dycurv::simulation::scenario::load(Path::new(SHORT)).unwrap();
    let mut run = dycurv::simulation::prepare(
        Path::new(MODEL),
        scn,
        dycurv::commands::SolverChoice::Cvode,
        None,
    )
    .unwrap();
    run.options_mut().max_steps_per_second = Some(10.0);
    run.options_mut().step_rate_grace = 50;
    let result = run.solve(None, None).unwrap();
    let data = run.finish(result).unwrap();
    let e = data
        .result
        .error
        .as_ref()
        .expect("stopped by the work limit");
    assert!(
        matches!(e.kind, dycurv_solvers::ErrorKind::StepRate { .. }),
        "{e}"
    );
    assert!(e.t > 0.0 && e.t < 2.0, "{e}");
    assert!(
        !data.times.is_empty(),
        "the samples up to the stop are kept"
    );
    let s = data.stiffest.as_ref().expect("the stiffest state");
    assert!(data.state_names.contains(&s.state), "{}", s.state);
    assert!(s.magnitude > 0.0 && s.magnitude.is_finite());
}

/// A scenario's `initial_lateral` naming a wheelset the vehicle does not have is a named
/// error of the scenario's field, listing the vehicle's wheelsets, before any output exists; a
/// non-finite displacement is refused naming the field too.
#[test]
fn initial_displacements_of_unknown_wheelsets_are_named_errors() {
    let scn = scenario_variant(
        "hostile-initial-unknown",
        &[(
            "steady_window: 0.5,",
            "steady_window: 0.5,\n    initial_lateral: {\"ws9\": 0.01},",
        )],
    );
    refused(
        "initial-unknown",
        &["run", MODEL, "--scenario", scn.to_str().unwrap()],
        &["initial_lateral.ws9", "ws1, ws2, ws3, ws4"],
    );
    let scn = scenario_variant(
        "hostile-initial-nan",
        &[(
            "steady_window: 0.5,",
            "steady_window: 0.5,\n    initial_lateral: {\"ws1\": NaN},",
        )],
    );
    refused(
        "initial-nan",
        &["run", MODEL, "--scenario", scn.to_str().unwrap()],
        &["initial_lateral.ws1"],
    );
}
