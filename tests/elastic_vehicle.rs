//! The elastic contact on the report's baseline car: with its contact stiffness raised it
//! converges to the rigid contact on the baseline curve entry, and over a cross-level
//! irregularity severe enough to lift a wheel (which ends a rigid-contact run) the wheels lift
//! and land as events and the run reaches its end.

use dycurv::commands::SolverChoice;
use dycurv::simulation::summary::Summary;
use dycurv::simulation::{scenario, simulate};
use std::path::Path;

mod common;

const ENTRY: &str = "models/scenarios/curve-entry-10deg.ron";
const DIP: &str = "models/scenarios/curve-entry-10deg-cross-level-dip.ron";
const RIGID: &str = "models/conventional-new-aar.ron";
const ELASTIC: &str = "models/conventional-new-aar-elastic.ron";

fn summary(model: &Path, scenario: &str, name: &str) -> Summary {
    let data = common::simulate_file(
        &model.to_string_lossy(),
        Path::new(scenario),
        SolverChoice::Cvode,
    );
    common::summarise(&data, name)
}

/// The elastic car with every Hertz constant scaled by `scale`.
fn stiffened(scale: f64) -> std::path::PathBuf {
    common::model_variant(
        ELASTIC,
        &format!("elastic-x{scale}"),
        &[(
            "hertz: Curvatures(youngs_modulus: 3.0e7, poisson_ratio: 0.3),",
            &format!(
                "hertz: Curvatures(youngs_modulus: 3.0e7, poisson_ratio: 0.3),\n                stiffness_scale: {scale:?},"
            ),
        )],
    )
}

/// The leading outer wheel's lateral force and contact work (steady values) approach the
/// rigid contact's as the contact stiffness grows: the difference falls with every tenfold
/// stiffness (roughly as the approach, `C^{-2/3}`), and is within 1 % of the rigid values at
/// a hundred times the Hertz constants of steel (measured: 0.04 % and 0.3 %).
#[test]
fn elastic_contact_converges_to_the_rigid_contact() {
    let rigid = summary(Path::new(RIGID), ENTRY, "rigid");
    let (f0, w0) = (
        rigid.flanging_wheel.lateral_force.steady_state,
        rigid.contact_work.leading_outer_wheel.steady_state,
    );
    let mut last = (f64::INFINITY, f64::INFINITY);
    for scale in [1.0, 10.0, 100.0] {
        let s = summary(&stiffened(scale), ENTRY, &format!("elastic-x{scale}"));
        let df = (s.flanging_wheel.lateral_force.steady_state / f0 - 1.0).abs();
        let dw = (s.contact_work.leading_outer_wheel.steady_state / w0 - 1.0).abs();
        eprintln!("stiffness x{scale}: flanging force {df:.5}, work {dw:.5} (relative)");
        assert!(
            df < last.0 && dw < last.1,
            "x{scale}: no convergence: {df} {dw} after {last:?}"
        );
        last = (df, dw);
    }
    assert!(last.0 < 0.01 && last.1 < 0.01, "x100: {last:?}");
}

/// Over the severe cross-level dip the rigid contact ends the run where the first wheel
/// unloads (a typed lift-off limit); the elastic contact lifts that wheel at the same moment
/// (within 1 ms), lands it, and completes the run with its lift in the summary.
#[test]
fn a_lifted_wheel_flies_and_lands_instead_of_ending_the_run() {
    let scn = scenario::load(Path::new(DIP)).expect("scenario");
    let rigid =
        simulate(Path::new(RIGID), scn, SolverChoice::Cvode, None, None, None).expect("run");
    let err = rigid
        .result
        .error
        .as_ref()
        .expect("the rigid contact stops at the lift-off");
    let t_rigid = err.t;
    assert!(
        err.to_string()
            .contains(dycurv_rail::wheel_rail_contact::LIFT_OFF),
        "{err}"
    );
    let s = summary(Path::new(ELASTIC), DIP, "elastic-dip");
    let lifts: Vec<_> = s.events.iter().filter(|e| e.to == "lifted").collect();
    let lands: Vec<_> = s.events.iter().filter(|e| e.from == "lifted").collect();
    assert!(
        !lifts.is_empty() && lands.len() >= lifts.len() - 1,
        "{:?}",
        s.events
    );
    assert!(
        (lifts[0].t - t_rigid).abs() < 1e-3,
        "lift at {} s, rigid stops at {t_rigid} s",
        lifts[0].t
    );
    assert!(lands[0].t > lifts[0].t);
    let lifted: f64 = s
        .wheelsets
        .iter()
        .map(|w| w.flight_and_climb.lifted_time_s)
        .sum();
    let height = s
        .wheelsets
        .iter()
        .map(|w| w.flight_and_climb.lift_height)
        .fold(0.0, f64::max);
    eprintln!(
        "{} lifts, {lifted:.4} s lifted in all, highest {height:.4} in",
        lifts.len()
    );
    assert!(lifted > 0.0 && height > 0.0);
}

/// The wagon with conical wheels and an elastic contact: `normal` edited into its wheelset
/// type after `mu_flange`.
fn wagon_with(normal: &str, name: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string("models/two-axle-wagon.ron").expect("wagon");
    let anchor = "mu_flange: 0.3,";
    assert!(text.contains(anchor), "the wagon file has no `{anchor}`");
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.ron"));
    std::fs::write(
        &path,
        text.replacen(
            anchor,
            &format!("{anchor}\n                normal: {normal},"),
            1,
        ),
    )
    .expect("variant");
    path
}

/// A vehicle file's elastic contact: a conical geometry (no curvatures) with a fixed Hertz law
/// runs; with a law from curvatures it is refused before anything runs (exit 2, the type
/// named), and a massless vertical rail without damping is refused naming the file's line
/// and field.
#[test]
fn elastic_contact_from_a_file_and_its_bad_input() {
    let run = |model: &std::path::Path, name: &str| {
        let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-out"));
        let o = common::dycurv(&[
            "run",
            model.to_str().unwrap(),
            "--scenario",
            "models/scenarios/curve-entry-3000m.ron",
            "--out",
            out.to_str().unwrap(),
        ]);
        (o.status.code(), common::text(&o.stderr))
    };
    let ok = wagon_with(
        "Elastic((hertz: Fixed(load: 50000.0, approach: 1.0e-4)))",
        "wagon-fixed",
    );
    let (code, err) = run(&ok, "wagon-fixed");
    assert_eq!(code, Some(0), "{err}");
    let bad = wagon_with(
        "Elastic((hertz: Curvatures(youngs_modulus: 2.1e11, poisson_ratio: 0.3)))",
        "wagon-curv",
    );
    let (code, err) = run(&bad, "wagon-curv");
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("needs the profile curvatures"), "{err}");
    let bad = wagon_with(
        "Elastic((hertz: Fixed(load: 50000.0, approach: 1.0e-4), rail_vertical: Some((stiffness: 1.0e8, damping: 0.0))))",
        "wagon-rail",
    );
    let (code, err) = run(&bad, "wagon-rail");
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("rail_vertical") && err.contains("wagon-rail.ron:"),
        "{err}"
    );
}
