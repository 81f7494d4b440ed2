//! Set-up shared by the top-level integration tests (each test crate uses a part of it).
#![allow(dead_code)]

pub mod wickens;

use dycurv_multibody::{BodyDef, Dir};
use dycurv_rail::creep::{CreepCoefficients, CreepModel, LoadScaling, NominalPatch};
use dycurv_rail::wheel_rail_contact::{ConicalGeometry, WheelRailParams};
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::Arc;

/// Runs the `dycurv` binary with `args` as a user would (`CI` set: no progress bars).
pub fn dycurv(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dycurv"))
        .args(args)
        .env("CI", "true")
        .output()
        .expect("the dycurv binary runs")
}

/// A command's output as text.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A scratch path `name` for this test crate and process, removed if it exists (not created).
pub fn scratch(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!(
        "dycurv-{}-{}-{name}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&p);
    p
}

/// A spinning wheelset body `ws` of `mass` (kg) and principal `inertia` (kg m^2) at station 0,
/// axle height `r0` (m), free laterally and in yaw.
pub fn wheelset_body(mass: f64, inertia: [f64; 3], r0: f64) -> BodyDef {
    BodyDef {
        name: "ws".into(),
        mass,
        inertia,
        station: 0.0,
        height: r0,
        dofs: vec![Dir::Y, Dir::Yaw],
        spin: true,
        couplings: vec![],
    }
}

/// A conical wheelset on very stiff knife-edge rails (no flange): rolling radius `r0` (m),
/// half contact distance `a` (m), conicity `lambda`; lateral and longitudinal creep
/// coefficients `f` (N, no spin terms) at the nominal wheel load `n` (N), scaled with the load
/// as `scaling` says; friction 0.3 on tread and flange; no drive torque. The rails' lateral
/// stiffness (1e10 N/m) makes their deflection under the creep forces negligible.
pub fn conical_contact(
    r0: f64,
    a: f64,
    lambda: f64,
    f: f64,
    n: f64,
    creep: CreepModel,
    scaling: LoadScaling,
) -> WheelRailParams {
    let coeff = CreepCoefficients::new(f, 0.0, 0.0, f).unwrap();
    let patch = NominalPatch::new(coeff, None, n, scaling).unwrap();
    WheelRailParams {
        geometry: Arc::new(ConicalGeometry {
            r0,
            a,
            lambda,
            flange: None,
        }),
        creep,
        tread_patch: patch,
        flange_patch: patch,
        mu_tread: 0.3,
        mu_flange: 0.3,
        rail_stiffness: 1e10,
        rail_damping: 1e6,
        drive_torque: 0.0,
        load_scale: n,
        flange_hertz: None,
        gauge: None,
    }
}

/// Run `model` on the scenario file `scenario` with `solver`, asserting that the run
/// completed.
pub fn simulate_file(
    model: &str,
    scenario: &std::path::Path,
    solver: dycurv::commands::SolverChoice,
) -> dycurv::simulation::RunData {
    let scn = dycurv::simulation::scenario::load(scenario).expect("scenario");
    let data =
        dycurv::simulation::simulate(std::path::Path::new(model), scn, solver, None, None, None)
            .expect("run");
    assert!(
        data.result.error.is_none(),
        "{model} on {} with {solver:?}: {:?}",
        scenario.display(),
        data.result.error.as_ref().map(|e| e.to_string())
    );
    data
}

/// Write a run's outputs (US units) into a fresh folder `name-<k>` under the test target's
/// temporary directory (one per call: tests run in parallel and may run the same car) and
/// return its summary.
pub fn summarise(
    data: &dycurv::simulation::RunData,
    name: &str,
) -> dycurv::simulation::summary::Summary {
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{k}"));
    dycurv::simulation::summary::write_run_folder(
        data,
        dycurv_multibody::units::UnitSystem::Us,
        &dir,
        "test",
        name,
    )
    .expect("outputs")
}

/// A variant of the shipped model file `model` written under the test target's temporary
/// directory as `name.ron`: each `(from, to)` text edit applied (each must match), the
/// profile paths made absolute so that the copy loads from there.
pub fn model_variant(model: &str, name: &str, edits: &[(&str, &str)]) -> std::path::PathBuf {
    let mut text = std::fs::read_to_string(model).expect("model file");
    for (from, to) in edits {
        assert!(text.contains(from), "{model}: no `{from}` to edit");
        text = text.replace(from, to);
    }
    let profiles = std::fs::canonicalize("profiles").expect("profiles folder");
    let text = text.replace(
        "Spec(\"../profiles/",
        &format!("Spec(\"{}/", profiles.display()),
    );
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.ron"));
    std::fs::write(&path, text).expect("variant file");
    path
}

/// A steady case that is the car at rest on practically straight track (radius 1e6 m,
/// 1 m/s, no superelevation, no centre-plate torque).
pub fn at_rest_case() -> dycurv::simulation::steady::SteadyCase {
    dycurv::simulation::steady::SteadyCase {
        radius: 1.0e6,
        hand: dycurv_rail::track::Hand::Right,
        speed: 1.0,
        superelevation: 0.0,
        bank_axis: dycurv_rail::track::BankAxis::CentreLine,
        centre_plate: dycurv::commands::CentrePlateArg::Zero,
        overrides: vec![],
    }
}

/// The channel `name` of a steady solution (a test failure naming it if there is none).
pub fn steady_channel(s: &dycurv::simulation::steady::SteadySolution, name: &str) -> f64 {
    let i = s
        .channel_names
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no channel {name}"));
    s.channels[i]
}
