//! `dycurv stability`: linearised hunting stability of a vehicle on straight (tangent) track
//! over a list of speeds.
//!
//! For each speed the vehicle is built on a 20 km tangent, started centred with the wheelsets
//! spinning at the pure-rolling rate `V / r0`, and run for [`SETTLE_TIME`] with CVODE: the
//! drive torque (if any) makes the centred state not exactly an equilibrium (it carries a
//! small longitudinal creep and spin-rate offset), and the settled state is the operating
//! point. On symmetric tangent track nothing excites the lateral motion, so the settling run
//! stays laterally centred even above the critical speed. The ODE form is then linearised
//! there by forward differences ([`dycurv_multibody::linear::linearise`]) at `t = 0` (the
//! track is uniform, so the time of linearisation does not matter).
//!
//! **Centre plate.** The truck-to-carbody yaw friction (Coulomb with a viscous band, B-29) has
//! no unique linearisation. `sliding` (the default) linearises it about sliding, where its
//! torque is the constant `T_o` and its slope zero: the trucks are free to yaw relative to the
//! carbody (built with `SecondaryYawDef::Free`). This is the assumption that makes the six
//! baseline cars share one critical speed as the report's design intends (the interim
//! report's analyses assume breakaway at the centre plates). `band` linearises inside the
//! viscous band: the band slope `k_o` (1e7 ft-lb-s/rad in the baseline, a numerical
//! regularisation of "stuck") then acts as a yaw damper and sets the result (measured: the
//! conventional car with new wheels 168 mph either way; the others move by factors of two
//! between `k_o` = 1e6 and 1e8).
//!
//! **Critical speed.** The least-damped mode of a speed is the one of smallest damping ratio
//! among *all* eigenvalues (any frequency; a real eigenvalue counts as `+1` when stable and
//! `-1` when divergent); the linear critical speed is where its damping ratio crosses zero from
//! above, by linear interpolation between the two bracketing speeds of the list (sorted by
//! speed); the first crossing is reported, or none when it does not change sign within the
//! range. The mode that crosses is named.
//!
//! **Mode selection rule (tables and plots).** A mode is *oscillatory* when its eigenvalue has a positive
//! imaginary part (one of each complex-conjugate pair) and its damped frequency lies in
//! [`MIN_FREQUENCY_HZ`, `MAX_FREQUENCY_HZ`] = [0.1, 30] Hz. This keeps the fast, heavily
//! damped contact, rail and spin modes (hundreds of Hz or real) out of the "least damped"
//! listing. The least-damped mode of a speed is the oscillatory mode of smallest damping ratio;
//! a warning is printed when a mode outside that set has the largest real part.

use super::overrides::Override;
use super::{input_err, ode_tolerances};
use crate::commands::{CentrePlateLinear, StabilityArgs};
use crate::error::CliError;
use crate::output::{Column, Figure, Panel, RunDir, TimeHistory};
use dycurv_multibody::linear::{linearise, Mode};
use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_multibody::{JacobianMode, MbsSystem, SpeedProfile};
use dycurv_rail::track::{Section, Track, TrackSpec};
use dycurv_rail::vehicle::{self, BuildOptions};
use dycurv_solvers::{Options, SimResult, Solver, Tolerance};
use faer::c64;
use serde_json::json;
use std::path::Path;
use std::sync::Arc;

mod branches;
pub mod continuation;
pub mod deceleration;
pub mod diagram;
pub use branches::{follow_branches, BranchLink, MAC_THRESHOLD};
use deceleration::{nonlinear_arguments, print_nonlinear, write_nonlinear};
pub use deceleration::{
    nonlinear_critical_speed, nonlinear_run, NonlinearFailure, NonlinearOutcome, NonlinearPhase,
    NonlinearRun, AMPLITUDE_WINDOW, DIED_OUT_FRACTION, LIMIT_CYCLE_BUILD_TIME,
    NONLINEAR_DECELERATION, NONLINEAR_OUTPUT_INTERVAL,
};

/// Lowest damped frequency of a mode counted as oscillatory (Hz).
pub const MIN_FREQUENCY_HZ: f64 = 0.1;
/// Damping ratio below which (in magnitude) a mode is neutral and left out of the stability
/// decision: a mode no dissipation acts on (an undamped suspension mode, such as a bogie's
/// pitch on primary springs without dampers over an undamped contact; a rigid-body mode),
/// whose damping ratio is the linearisation's round-off (some 1e-7) and changes sign from
/// speed to speed without meaning instability.
pub const NEUTRAL_DAMPING: f64 = 1e-5;
/// Highest damped frequency of a mode counted as oscillatory (Hz).
pub const MAX_FREQUENCY_HZ: f64 = 30.0;
/// Duration of the CVODE settling run before the linearisation (s).
pub const SETTLE_TIME: f64 = 0.5;
/// Length of the tangent track (m).
const TRACK_LENGTH: f64 = 20_000.0;
/// Arc length of the carbody centre at t = 0 (m): far enough from the start that every
/// wheelset is on the track.
const START_STATION: f64 = 200.0;
/// Number of least-damped oscillatory modes written per speed.
const MODES_PER_SPEED: usize = 10;

/// The linear modes of a vehicle at one speed.
#[derive(Debug, Clone)]
pub struct SpeedModes {
    /// Speed (m/s).
    pub speed: f64,
    /// All modes, least damped first.
    pub modes: Vec<Mode>,
    /// Number of generalised coordinates: the first `nq` components of each mode's
    /// [`Mode::vector`] are the position-like ones (compared by [`follow_branches`]).
    pub nq: usize,
    /// The system matrix `A = df/dx` the modes are of, and the names of its states (rows
    /// and columns), for `--write-matrix`; `None` where not kept.
    pub system_matrix: Option<(Vec<String>, faer::Mat<f64>)>,
}

impl SpeedModes {
    /// The oscillatory modes (see the module's selection rule), least damped first.
    pub fn oscillatory(&self) -> Vec<&Mode> {
        oscillatory(&self.modes)
    }
}

/// The oscillatory modes of `modes` by the module's rule (imaginary part > 0, damped
/// frequency in [`MIN_FREQUENCY_HZ`, `MAX_FREQUENCY_HZ`]), least damped first.
pub fn oscillatory(modes: &[Mode]) -> Vec<&Mode> {
    let mut v: Vec<&Mode> = modes
        .iter()
        .filter(|m| {
            m.im > 0.0 && m.frequency_hz >= MIN_FREQUENCY_HZ && m.frequency_hz <= MAX_FREQUENCY_HZ
        })
        .collect();
    v.sort_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio));
    v
}

/// The least-damped mode of all (any frequency; a real eigenvalue has damping ratio `+1`
/// when stable and `-1` when divergent), the one that decides stability; neutral modes
/// (`|damping ratio| <` [`NEUTRAL_DAMPING`]) are left out.
pub fn least_stable(modes: &[Mode]) -> Option<&Mode> {
    modes
        .iter()
        .filter(|m| m.im >= 0.0 && m.damping_ratio.abs() >= NEUTRAL_DAMPING)
        .min_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio))
}

/// First speed where `damping` (pairs of speed and damping ratio) crosses from `>= 0` to `< 0`, by linear interpolation between
/// the bracketing pair, after sorting by speed. `None` when there is no such crossing (or
/// fewer than two points). A first point already below zero gives `None` too (the vehicle is
/// unstable at the lowest speed; no crossing was bracketed).
pub fn critical_speed(damping: &[(f64, f64)]) -> Option<f64> {
    let mut p: Vec<(f64, f64)> = damping
        .iter()
        .copied()
        .filter(|(v, z)| v.is_finite() && z.is_finite())
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    p.windows(2).find_map(|w| {
        let ((v0, z0), (v1, z1)) = (w[0], w[1]);
        (z0 >= 0.0 && z1 < 0.0).then(|| v0 + (v1 - v0) * z0 / (z0 - z1))
    })
}

/// Real part (1/s) below which, in magnitude, a real eigenvalue is neutral (a rigid-body or
/// integrator mode whose sign is round-off) and left out of the stability decision.
pub const NEUTRAL_REAL: f64 = 1e-6;

/// The linear critical speed and the mode that crosses there: the lowest speed at which a
/// mode becomes unstable, interpolated linearly along that mode's own branch. Every complex
/// mode (any frequency) is followed from speed to speed by [`follow_branches`] on the
/// position-like part of its eigenvector; a branch crosses between two consecutive speeds
/// where its damping ratio goes from `>= 0` to `< 0`, and the crossing is interpolated in
/// that ratio (neutral values, `|zeta| <` [`NEUTRAL_DAMPING`], do not count). A real
/// eigenvalue crossing zero (divergence) is interpolated in the largest non-neutral real part
/// ([`NEUTRAL_REAL`]). `None` without a crossing, or when a mode is already unstable at the
/// lowest speed (the crossing is not bracketed). Interpolating along a branch, not in the
/// smallest damping ratio of each speed, keeps two different modes from being joined: a
/// lightly damped stable mode that is the least damped below the crossing would otherwise
/// pull the interpolated speed to the speed listed below it.
pub fn branch_crossing(results: &[SpeedModes]) -> Option<(f64, &Mode)> {
    let mut order: Vec<usize> = (0..results.len()).collect();
    order.sort_by(|&a, &b| results[a].speed.total_cmp(&results[b].speed));
    let first = results.get(*order.first()?)?;
    if least_stable(&first.modes).is_some_and(|m| m.damping_ratio < 0.0) {
        return None;
    }
    let complex: Vec<Vec<&Mode>> = order
        .iter()
        .map(|&k| results[k].modes.iter().filter(|m| m.im > 0.0).collect())
        .collect();
    let vectors: Vec<Vec<&[c64]>> = complex
        .iter()
        .zip(&order)
        .map(|(ms, &k)| {
            ms.iter()
                .map(|m| &m.vector[..results[k].nq.min(m.vector.len())])
                .collect()
        })
        .collect();
    let links = follow_branches(&vectors, MAC_THRESHOLD);
    let neutral = |z: f64| z.abs() < NEUTRAL_DAMPING;
    let mut best: Option<(f64, &Mode)> = None;
    for s in 1..order.len() {
        let (v0, v1) = (results[order[s - 1]].speed, results[order[s]].speed);
        let prev: std::collections::HashMap<usize, &Mode> = complex[s - 1]
            .iter()
            .zip(&links[s - 1])
            .map(|(m, l)| (l.branch, *m))
            .collect();
        for (m, l) in complex[s].iter().zip(&links[s]) {
            let Some(p) = l.mac.and_then(|_| prev.get(&l.branch)) else {
                continue;
            };
            let (z0, z1) = (p.damping_ratio, m.damping_ratio);
            if neutral(z0) || neutral(z1) {
                continue;
            }
            if let Some(vc) = critical_speed(&[(v0, z0), (v1, z1)]) {
                if best.is_none_or(|b| vc < b.0) {
                    best = Some((vc, *m));
                }
            }
        }
        // divergence: the largest non-neutral real eigenvalue
        let real = |k: usize| {
            results[order[k]]
                .modes
                .iter()
                .filter(|m| m.im == 0.0 && m.re.abs() >= NEUTRAL_REAL)
                .max_by(|a, b| a.re.total_cmp(&b.re))
        };
        // (its negated real part crosses from >= 0 to < 0 where it turns positive)
        if let (Some(a), Some(b)) = (real(s - 1), real(s)) {
            if let Some(vc) = critical_speed(&[(v0, -a.re), (v1, -b.re)]) {
                if best.is_none_or(|x| vc < x.0) {
                    best = Some((vc, b));
                }
            }
        }
    }
    best
}

/// The vehicle of `vehicle_path` on a straight tangent of [`TRACK_LENGTH`] at `speed`, its
/// carbody centre at `s0`; with `free_centre_plates` the centre-plate friction is replaced by
/// no yaw restraint.
fn tangent_vehicle(
    vehicle_path: &Path,
    speed: SpeedProfile,
    s0: f64,
    free_centre_plates: bool,
    overrides: &[Override],
) -> Result<(dycurv_multibody::Model, vehicle::VehicleParts), CliError> {
    let def = super::overrides::load_vehicle(vehicle_path, overrides)?;
    for w in super::vehicle_warnings(&def, vehicle_path) {
        super::warn_once(&w);
    }
    def.check_secondary_yaw(vehicle_path).map_err(input_err)?;
    let geometries = def.geometries(vehicle_path).map_err(input_err)?;
    let mut vm = def.expand(vehicle_path, &geometries).map_err(input_err)?;
    if free_centre_plates {
        // sliding: the friction elements hold a constant torque, no linear restraint
        vm.release_friction();
    } else {
        vm.sliders_stuck();
    }
    let spec = TrackSpec {
        sections: vec![Section::Tangent {
            length: TRACK_LENGTH,
        }],
        bank_axis: Default::default(),
        alignment: None,
        cross_level: None,
        gauge: None,
    };
    let track = Arc::new(Track::new(spec).map_err(input_err)?);
    vehicle::build_model(
        &vm,
        &geometries,
        vehicle_path,
        track,
        speed,
        s0,
        &BuildOptions {
            locate_friction_kinks: true,
            gauge: None,
        },
    )
    .map_err(input_err)
}

/// The CVODE options of the time-domain stability runs (the decelerating run, the
/// continuation's dwells): `t_end`, `rtol`, samples every `output_interval`, the BDF order
/// limit `max_order`, the program's step-rate limit and the chatter guard.
fn time_domain_options(
    t_end: f64,
    rtol: f64,
    output_interval: f64,
    max_order: Option<usize>,
) -> Options {
    Options {
        t_end,
        rtol,
        max_order,
        output_interval: Some(output_interval),
        max_steps: 20_000_000,
        max_steps_per_second: Some(crate::limits::steps_per_second()),
        step_rate_grace: crate::limits::STEP_RATE_GRACE,
        chatter_window: 0.01,
        chatter_max_events: 40,
        ..Options::default()
    }
}

/// `model` in ODE form with a dense Jacobian, its modes initialised at `x0` (an error reads
/// `modes_context: error`), simulated by CVODE BDF from `x0` with `options` and the model's
/// per-state absolute tolerances. The result is returned whether or not the solver failed
/// (its `error` says).
fn cvode_run(
    model: dycurv_multibody::Model,
    x0: &[f64],
    options: Options,
    modes_context: &str,
) -> Result<(MbsSystem, SimResult), CliError> {
    let mut sys = MbsSystem::new(model, JacobianMode::Dense);
    sys.model_mut()
        .init_modes(0.0, x0)
        .map_err(|e| CliError::Internal(format!("{modes_context}: {e}")))?;
    let options = Options {
        atol: Tolerance::Vector(ode_tolerances(sys.model())),
        ..options
    };
    let r = Solver::CvodeBdf.simulate_ode(&mut sys, 0.0, x0, &options, None);
    Ok((sys, r))
}

/// [`cvode_run`], with a solver failure at time `t` as the error, naming the run as
/// `run_context(t, solver name)`.
fn cvode_from(
    model: dycurv_multibody::Model,
    x0: &[f64],
    options: Options,
    modes_context: &str,
    run_context: impl FnOnce(f64, &str) -> String,
) -> Result<(MbsSystem, SimResult), CliError> {
    let (sys, r) = cvode_run(model, x0, options, modes_context)?;
    if let Some(e) = &r.error {
        return Err(CliError::Solver {
            context: run_context(e.t, r.solver),
            source: Box::new(e.clone()),
        });
    }
    Ok((sys, r))
}

/// Linear modes of the vehicle in `vehicle_path` on tangent track at `speed` (m/s, > 0),
/// linearised about the state after the settling run, with the centre plate treated as
/// `centre_plate` says (see the module documentation).
pub fn modes_at(
    vehicle_path: &Path,
    speed: f64,
    centre_plate: CentrePlateLinear,
    overrides: &[Override],
) -> Result<SpeedModes, CliError> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(CliError::Usage(format!(
            "--speeds: {speed} m/s is not a positive speed"
        )));
    }
    let (model, parts) = tangent_vehicle(
        vehicle_path,
        SpeedProfile::Constant(speed),
        START_STATION,
        centre_plate == CentrePlateLinear::Sliding,
        overrides,
    )?;
    let x0 = vehicle::centred_state(&model, &parts, speed);
    // a car on elastic contacts settles from its static equilibrium (else its wheelsets drop
    // into their rails and ring, undamped, through the settling run)
    let (model, x0) = {
        let mut sys = MbsSystem::new(model, JacobianMode::Dense);
        sys.model_mut()
            .init_modes(0.0, &x0)
            .map_err(|e| CliError::Internal(format!("initial modes at {speed} m/s: {e}")))?;
        let x = super::at_rest(&mut sys, &parts, x0)?;
        (sys.into_model(), x)
    };
    let options = Options {
        t_end: SETTLE_TIME,
        rtol: 1e-6,
        // BDF order 2 (A-stable): a lightly damped stiff mode (a wheelset's bounce on elastic
        // contacts) is not excited by the integrator before the linearisation
        max_order: Some(2),
        output_interval: Some(SETTLE_TIME),
        max_steps: 2_000_000,
        ..Options::default()
    };
    let modes_context = format!("initial modes at {speed} m/s");
    let (mut sys, settled) = cvode_from(model, &x0, options, &modes_context, |t, solver| {
        format!("settling run at {speed} m/s: {solver} at t = {t:.6} s")
    })?;
    let n = sys.model().ode_len();
    let x = settled.final_state[..n].to_vec();
    sys.model_mut()
        .init_modes(0.0, &x)
        .map_err(|e| CliError::Internal(format!("contact modes at {speed} m/s: {e}")))?;
    let lin = linearise(&mut sys, 0.0, &x)
        .map_err(|e| CliError::Internal(format!("linearisation at {speed} m/s: {e}")))?;
    if lin
        .modes
        .iter()
        .any(|m| !(m.re.is_finite() && m.im.is_finite()))
    {
        return Err(CliError::Internal(format!(
            "linearisation at {speed} m/s gave a non-finite eigenvalue"
        )));
    }
    let names = sys.model().state_names()[..n].to_vec();
    Ok(SpeedModes {
        speed,
        modes: lin.modes,
        nq: lin.nq,
        system_matrix: Some((names, lin.a)),
    })
}

/// The root-locus branches of the shown modes of `results` (per speed, the
/// [`MODES_PER_SPEED`] least-damped oscillatory modes, least damped first, each with its
/// [`BranchLink`]) and the number of branches. All oscillatory modes are followed by
/// [`follow_branches`] on the generalised-coordinate part of their eigenvectors (so that a
/// mode leaving the shown set for a speed keeps its branch); the branches of the shown modes
/// are then renumbered 0, 1, ... in order of first appearance.
fn shown_branches(results: &[SpeedModes]) -> (Vec<Vec<(&Mode, BranchLink)>>, usize) {
    let osc: Vec<Vec<&Mode>> = results.iter().map(|r| r.oscillatory()).collect();
    let vectors: Vec<Vec<&[c64]>> = osc
        .iter()
        .zip(results)
        .map(|(ms, r)| {
            ms.iter()
                .map(|m| &m.vector[..r.nq.min(m.vector.len())])
                .collect()
        })
        .collect();
    let links = follow_branches(&vectors, MAC_THRESHOLD);
    let mut renumber = std::collections::HashMap::new();
    let shown = osc
        .iter()
        .zip(&links)
        .map(|(ms, ls)| {
            ms.iter()
                .zip(ls)
                .take(MODES_PER_SPEED)
                .map(|(m, l)| {
                    let n = renumber.len();
                    let branch = *renumber.entry(l.branch).or_insert(n);
                    (*m, BranchLink { branch, mac: l.mac })
                })
                .collect()
        })
        .collect();
    (shown, renumber.len())
}

fn mode_json(m: &Mode) -> serde_json::Value {
    json!({
        "re_per_s": m.re,
        "im_rad_per_s": m.im,
        "frequency_hz": m.frequency_hz,
        "damping_ratio": m.damping_ratio,
        "dominant": m.dominant.iter().map(|(n, s)| json!({"state": n, "share": s})).collect::<Vec<_>>(),
    })
}

/// Entry point of `dycurv stability`.
pub fn stability_main(args: &StabilityArgs) -> Result<(), CliError> {
    let def = dycurv_rail::topology::VehicleFile::load(&args.model).map_err(input_err)?;
    super::overrides::vehicle_only(&args.set)?;
    let def = super::overrides::apply(&def, &args.set, &args.model)?;
    let units = args.units.map(UnitSystem::from).unwrap_or(def.units());
    let mut speeds = Vec::with_capacity(args.speeds.len());
    for m in &crate::commands::shared_unit(&args.speeds, "speeds")? {
        let v = m.to_si(Quantity::VehicleSpeed, units, "speeds")?;
        if v <= 0.0 {
            return Err(CliError::Usage(format!(
                "--speeds {m}: speeds must be positive"
            )));
        }
        super::check_speed(v, &format!("--speeds {m}"))?;
        speeds.push(v);
    }
    speeds.sort_by(|a, b| a.total_cmp(b));
    // the nonlinear run's arguments, checked before the output folder is opened
    let continuation = diagram::plan(args, &speeds, units)?;
    // a continuation's linear analysis is made at each of its speeds, so that the diagram's
    // linear critical speed is resolved to its step
    if let Some(plan) = &continuation {
        speeds.clone_from(&plan.speeds);
    }
    let deceleration = if args.nonlinear && continuation.is_none() {
        Some(nonlinear_arguments(args, &speeds, units)?)
    } else {
        None
    };
    // the vehicle is built once before any output folder exists (as linearised and, for
    // --nonlinear, with the model file's centre plate): invalid model data is bad input with
    // no folder left behind
    if let Some(&v) = speeds.first() {
        tangent_vehicle(
            &args.model,
            SpeedProfile::Constant(v),
            START_STATION,
            args.centre_plate == CentrePlateLinear::Sliding,
            &args.set,
        )?;
        if args.nonlinear && args.centre_plate == CentrePlateLinear::Sliding {
            tangent_vehicle(
                &args.model,
                SpeedProfile::Constant(v),
                START_STATION,
                false,
                &args.set,
            )?;
        }
    }

    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let formats = args.format.formats()?;
    let mut dir = RunDir::create(&args.out, command)?;
    dir.set_formats(formats);
    dir.set_metadata("model", args.model.display().to_string());
    super::overrides::record(&mut dir, &args.set);
    dir.set_metadata("units", units.name());
    let result = stability_into(
        &mut dir,
        args,
        units,
        &speeds,
        deceleration,
        continuation.as_ref(),
    );
    let p = crate::commands::close_dir(dir, result)?;
    println!("\nresults in {}", p.display());
    Ok(())
}

/// The analyses of `dycurv stability` into the open folder `dir`: the linear results are
/// written as soon as they are known, before the nonlinear run (`deceleration`, m/s^2, or
/// the stepped `continuation`, if asked for); a solver failure keeps what was written and what the failing part produced
/// up to it, and is returned (the caller marks the folder `INCOMPLETE` with it).
fn stability_into(
    dir: &mut RunDir,
    args: &StabilityArgs,
    units: UnitSystem,
    speeds: &[f64],
    deceleration: Option<f64>,
    continuation: Option<&diagram::ContinuationPlan>,
) -> Result<(), CliError> {
    let vu = units.unit(Quantity::VehicleSpeed);
    let mut results = Vec::with_capacity(speeds.len());
    let mut linear_failure = None;
    for &v in speeds {
        eprintln!("linearising at {:.1} {}", v / vu.factor_to_si, vu.label);
        match modes_at(&args.model, v, args.centre_plate, &args.set) {
            Ok(r) => results.push(r),
            Err(e) => {
                linear_failure = Some((v, e));
                break;
            }
        }
    }
    // the speeds linearised before a failure are written, with the failure
    let v_crit = if results.is_empty() {
        None
    } else {
        if args.write_matrix {
            write_matrices(dir, units, &results)?;
        }
        write_linear(dir, args, units, speeds, &results, linear_failure.as_ref())?
    };
    if let Some((_, e)) = linear_failure {
        return Err(e);
    }
    if let Some(plan) = continuation {
        return diagram::run(dir, args, units, plan, v_crit);
    }
    let Some(decel) = deceleration else {
        return Ok(());
    };
    let (lo, hi) = (speeds[0], speeds[speeds.len() - 1]);
    eprintln!(
        "nonlinear run: limit cycle at {:.1} {}, then decelerating at {decel} m/s^2 to {:.1} {}",
        hi / vu.factor_to_si,
        vu.label,
        lo / vu.factor_to_si,
        vu.label
    );
    let outcome = nonlinear_run(&args.model, hi, lo, decel, &args.set)?;
    write_nonlinear(dir, units, lo, &outcome, v_crit)?;
    print_nonlinear(units, &outcome);
    match outcome.failure {
        Some(f) => Err(f.error),
        None => Ok(()),
    }
}

/// Writes each speed's system matrix `A = df/dx` (SI, the states as the model names them) as
/// `system_matrix_K.csv`, K = 1, 2, ... in the order of the speeds: a header row of state
/// names, then one row per state, for comparing the linearisation with another program's.
fn write_matrices(
    dir: &mut RunDir,
    units: UnitSystem,
    results: &[SpeedModes],
) -> Result<(), CliError> {
    let vu = units.unit(Quantity::VehicleSpeed);
    for (k, r) in results.iter().enumerate() {
        let Some((names, a)) = &r.system_matrix else {
            continue;
        };
        let mut text = String::from("state");
        for n in names {
            text.push(',');
            text.push_str(n);
        }
        text.push('\n');
        for (i, n) in names.iter().enumerate() {
            text.push_str(n);
            for j in 0..a.ncols() {
                text.push_str(&format!(",{:e}", a[(i, j)]));
            }
            text.push('\n');
        }
        dir.write_bytes(
            &format!("system_matrix_{}.csv", k + 1),
            &format!(
                "system matrix A = df/dx at {:.3} {} (SI; row i, column j: d f_i / d x_j)",
                r.speed / vu.factor_to_si,
                vu.label
            ),
            text.as_bytes(),
        )?;
    }
    Ok(())
}

/// Writes and prints the linear results (`stability.csv`, `stability.json`, the damping and
/// root-locus plots) of the speeds in `results` (the first of `speeds`, all of them unless
/// `failure` names the speed whose linearisation failed); returns the linear critical speed.
fn write_linear(
    dir: &mut RunDir,
    args: &StabilityArgs,
    units: UnitSystem,
    speeds: &[f64],
    results: &[SpeedModes],
    failure: Option<&(f64, CliError)>,
) -> Result<Option<f64>, CliError> {
    let vu = units.unit(Quantity::VehicleSpeed);
    let least: Vec<(f64, Option<&Mode>)> = results
        .iter()
        .map(|r| (r.speed, oscillatory(&r.modes).first().copied()))
        .collect();
    let damping: Vec<(f64, f64)> = least
        .iter()
        .filter_map(|(v, m)| m.map(|m| (*v, m.damping_ratio)))
        .collect();
    // the least-damped mode of all, at any frequency: it decides stability
    let margin: Vec<(f64, &Mode)> = results
        .iter()
        .filter_map(|r| least_stable(&r.modes).map(|m| (r.speed, m)))
        .collect();
    let crossing = branch_crossing(results);
    let v_crit = crossing.map(|c| c.0);
    let crossing_mode = crossing.map(|c| c.1);
    for ((v, m), (_, osc)) in margin.iter().zip(&least) {
        let outside = match osc {
            Some(o) => m.damping_ratio < o.damping_ratio - 1e-12,
            None => true,
        };
        if outside {
            eprintln!(
                "warning: at {:.1} {} the least-damped mode (zeta = {:.4}, {:.2} Hz, {}) is \
                 outside the oscillatory {MIN_FREQUENCY_HZ}-{MAX_FREQUENCY_HZ} Hz set",
                v / vu.factor_to_si,
                vu.label,
                m.damping_ratio,
                m.frequency_hz,
                m.dominant.first().map(|d| d.0.as_str()).unwrap_or("?")
            );
        }
    }

    // Root-locus branches: every oscillatory mode followed from speed to speed by the MAC of
    // the position-like part of its eigenvector; the shown modes (the MODES_PER_SPEED least
    // damped of a speed) keep the branch of their mode, renumbered 0, 1, ... in order of first
    // appearance among the shown ones
    let (branches, n_branches) = shown_branches(results);

    // CSV
    let mut th = TimeHistory::new(vec![
        Column::scaled("speed", vu.label, vu.factor_to_si),
        Column::new("frequency", "Hz"),
        Column::new("damping_ratio", "1"),
        Column::new("least_damping_ratio_all_modes", "1"),
    ])?;
    for ((v, m), (_, ls)) in least.iter().zip(&margin) {
        if let Some(m) = m {
            th.push_row(&[*v, m.frequency_hz, m.damping_ratio, ls.damping_ratio])?;
        }
    }
    dir.write_csv(
        "stability.csv",
        "least-damped oscillatory mode per speed",
        &th,
    )?;

    let mut th = TimeHistory::new(vec![
        Column::scaled("speed", vu.label, vu.factor_to_si),
        Column::new("branch", "1"),
        Column::new("re", "1/s"),
        Column::new("im", "rad/s"),
        Column::new("frequency", "Hz"),
        Column::new("damping_ratio", "1"),
    ])?;
    for (r, shown) in results.iter().zip(&branches) {
        for (m, link) in shown {
            th.push_row(&[
                r.speed,
                link.branch as f64,
                m.re,
                m.im,
                m.frequency_hz,
                m.damping_ratio,
            ])?;
        }
    }
    dir.write_csv(
        "root_locus.csv",
        "root locus: the least-damped oscillatory modes per speed with their branch (followed by eigenvector MAC)",
        &th,
    )?;

    // JSON
    let per_speed: Vec<serde_json::Value> = results
        .iter()
        .zip(&branches)
        .map(|(r, shown)| {
            json!({
                "speed": r.speed / vu.factor_to_si,
                "speed_m_per_s": r.speed,
                "modes": shown.iter().map(|(m, link)| {
                    let mut v = mode_json(m);
                    v["branch"] = json!(link.branch);
                    v["mac_to_previous"] = json!(link.mac);
                    v
                }).collect::<Vec<_>>(),
                "least_stable": least_stable(&r.modes).map(mode_json),
            })
        })
        .collect();
    let doc = json!({
        "units": units.name(),
        "speed_unit": vu.label,
        "model": args.model.display().to_string(),
        "mode_rule": format!(
            "oscillatory: Im > 0 and {MIN_FREQUENCY_HZ} Hz <= frequency <= {MAX_FREQUENCY_HZ} Hz; \
             linearised after a {SETTLE_TIME} s CVODE settling run on tangent track"
        ),
        "centre_plate": args.centre_plate.name(),
        "branch_rule": format!(
            "root-locus branches: oscillatory modes followed from speed to speed by the modal \
             assurance criterion (MAC) of the generalised-coordinate part of their eigenvectors, \
             matched one to one greedily (largest MAC first); a branch ends where its mode has \
             no partner with MAC >= {MAC_THRESHOLD} at the next speed, and a new one starts; \
             mac_to_previous is the MAC with the mode it continues"
        ),
        "critical_speed_rule": "lowest zero crossing of a mode's damping ratio along its own branch (modes of any frequency followed from speed to speed by the MAC of their eigenvectors; neutral modes, |damping ratio| < 1e-5, left out), linear interpolation between the two listed speeds around it; a real eigenvalue crossing zero interpolated in its real part",
        "critical_speed": v_crit.map(|v| v / vu.factor_to_si),
        "critical_mode": crossing_mode.map(mode_json),
        // the nonlinear run comes after this file is written: its results are nonlinear.json
        "nonlinear": args.nonlinear.then_some("nonlinear.json"),
        "critical_speed_m_per_s": v_crit,
        "speeds": per_speed,
        // a linearisation that failed: the speeds above it are missing
        "failure": failure.map(|(v, e)| json!({
            "speed": v / vu.factor_to_si,
            "speed_m_per_s": v,
            "error": e.to_string(),
            "speeds_not_linearised": speeds.iter().filter(|s| *s >= v).map(|s| s / vu.factor_to_si).collect::<Vec<_>>(),
        })),
    });
    dir.write_json(
        "stability.json",
        "least-damped oscillatory modes per speed and the linear critical speed",
        &doc,
    )?;

    // Plots
    let pts: Vec<(f64, f64)> = damping
        .iter()
        .map(|(v, z)| (v / vu.factor_to_si, *z))
        .collect();
    let mut panel = Panel::new(
        "Least-damped oscillatory mode",
        format!("speed [{}]", vu.label),
        "damping ratio [1]",
    )
    .series("damping ratio", pts.clone());
    if let (Some(a), Some(b)) = (pts.first(), pts.last()) {
        panel = panel.series("zero", vec![(a.0, 0.0), (b.0, 0.0)]);
    }
    if let Some(v) = v_crit {
        panel = panel.marker(v / vu.factor_to_si, "critical speed");
    }
    dir.write_figure(
        "damping",
        "damping ratio of the least-damped mode vs speed",
        &Figure::new("Linear stability on tangent track").panel(panel),
    )?;

    // Root locus: at each speed the MODES_PER_SPEED least-damped oscillatory modes, each on
    // its branch (`branches`), the points of a branch joined into one line in order of speed,
    // with a small cross at each eigenvalue (the plot layer draws lines only).
    let mut panel = Panel::new(
        format!(
            "Root locus, {:.0} to {:.0} {} (oscillatory modes, followed by eigenvector similarity (MAC))",
            results.first().map_or(0.0, |r| r.speed) / vu.factor_to_si,
            results.last().map_or(0.0, |r| r.speed) / vu.factor_to_si,
            vu.label
        ),
        "Re [1/s]",
        "Im [rad/s]",
    );
    let d = 0.005 * 2.0 * std::f64::consts::PI * MAX_FREQUENCY_HZ;
    for b in 0..n_branches {
        let mut path = Vec::new();
        for shown in &branches {
            for (m, _) in shown.iter().filter(|(_, l)| l.branch == b) {
                let (x, y) = (m.re, m.im);
                path.extend([
                    (x, y),
                    (x - d, y),
                    (x + d, y),
                    (x, y),
                    (x, y - d),
                    (x, y + d),
                    (x, y),
                ]);
            }
        }
        if !path.is_empty() {
            panel = panel.series(format!("branch {b}"), path);
        }
    }
    panel = panel.marker(0.0, "Re = 0");
    dir.write_figure(
        "root_locus",
        "eigenvalues of the oscillatory modes at every speed",
        &Figure::new("Root locus").panel(panel),
    )?;

    // Table
    println!(
        "{:>10}  {:>10}  {:>10}  dominant states",
        format!("V [{}]", vu.label),
        "f [Hz]",
        "zeta"
    );
    for (v, m) in &least {
        match m {
            Some(m) => println!(
                "{:>10.2}  {:>10.3}  {:>10.4}  {}",
                v / vu.factor_to_si,
                m.frequency_hz,
                m.damping_ratio,
                m.dominant
                    .iter()
                    .take(3)
                    .map(|(n, _)| n.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => println!(
                "{:>10.2}  (no oscillatory mode in {MIN_FREQUENCY_HZ}-{MAX_FREQUENCY_HZ} Hz)",
                v / vu.factor_to_si
            ),
        }
    }
    match v_crit {
        Some(v) => println!(
            "linear critical speed: {:.2} {} ({:.3} m/s)",
            v / vu.factor_to_si,
            vu.label,
            v
        ),
        None => println!("linear critical speed: not crossed in the range"),
    }
    if let Some(m) = crossing_mode {
        println!(
            "  crossing mode: {:.3} Hz, dominant states {}",
            m.frequency_hz,
            m.dominant
                .iter()
                .take(3)
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    println!("  centre plate: {}", args.centre_plate.name());
    Ok(v_crit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use dycurv_multibody::linear::mac;

    #[test]
    fn neutral_modes_do_not_decide_stability() {
        let mode = |re: f64, im: f64| {
            let mag = (re * re + im * im).sqrt();
            Mode {
                re,
                im,
                frequency_hz: im / (2.0 * std::f64::consts::PI),
                damping_ratio: -re / mag,
                dominant: Vec::new(),
                vector: Vec::new(),
            }
        };
        // an undamped pitch mode whose round-off damping is -1e-7, and a hunting mode damped
        // by 1 %: the hunting mode decides, the car is stable
        let modes = [mode(5e-6, 50.0), mode(-0.3, 30.0)];
        let m = least_stable(&modes).unwrap();
        assert!((m.damping_ratio - 0.01).abs() < 1e-4, "{}", m.damping_ratio);
        // a real instability is not neutral
        let modes = [mode(5e-6, 50.0), mode(0.3, 30.0)];
        assert!(least_stable(&modes).unwrap().damping_ratio < -1e-3);
    }

    #[test]
    fn critical_speed_interpolates_the_first_crossing() {
        let z = [(30.0, -0.1), (10.0, 0.2), (20.0, 0.1), (40.0, 0.05)];
        // sorted: 10: 0.2, 20: 0.1, 30: -0.1 -> crossing halfway between 20 and 30
        let v = critical_speed(&z).unwrap();
        assert!((v - 25.0).abs() < 1e-12, "{v}");
        assert_eq!(critical_speed(&[(10.0, 0.1), (20.0, 0.05)]), None);
        assert_eq!(critical_speed(&[(10.0, 0.1)]), None);
    }

    fn cv(xs: &[(f64, f64)]) -> Vec<c64> {
        xs.iter().map(|&(re, im)| c64::new(re, im)).collect()
    }

    /// Two synthetic modes A and B with nearly orthogonal eigenvectors (each turning a little
    /// with speed and carrying an arbitrary complex phase) whose frequencies swap order
    /// between the speeds: A rises from 2.0 to 3.2 Hz, B falls from 3.0 to 1.8 Hz.
    fn crossing_pair() -> Vec<[(f64, Vec<c64>); 2]> {
        (0..3)
            .map(|s| {
                let t = s as f64;
                let ca = c64::from_polar(1.0 + t, 0.7 * t);
                let cb = c64::from_polar(2.0 - 0.5 * t, -1.1 * t + 0.3);
                let a: Vec<c64> = cv(&[(1.0, 0.0), (0.1 * t, 0.0), (0.0, 0.05)])
                    .into_iter()
                    .map(|x| x * ca)
                    .collect();
                let b: Vec<c64> = cv(&[(-0.1 * t, 0.0), (1.0, 0.0), (0.2, 0.0)])
                    .into_iter()
                    .map(|x| x * cb)
                    .collect();
                [(2.0 + 0.6 * t, a), (3.0 - 0.6 * t, b)]
            })
            .collect()
    }

    #[test]
    fn branches_follow_eigenvectors_where_frequencies_cross() {
        let speeds = crossing_pair();
        // each speed lists its modes by frequency, as the frequency rank did
        let lists: Vec<Vec<(f64, &[c64], char)>> = speeds
            .iter()
            .map(|p| {
                let mut l = vec![(p[0].0, &p[0].1[..], 'A'), (p[1].0, &p[1].1[..], 'B')];
                l.sort_by(|x, y| x.0.total_cmp(&y.0));
                l
            })
            .collect();
        // frequency rank joins the lowest of each speed: A, then B (the frequencies crossed)
        let rank0: Vec<char> = lists.iter().map(|l| l[0].2).collect();
        assert_eq!(rank0, ['A', 'B', 'B']);
        let vectors: Vec<Vec<&[c64]>> = lists
            .iter()
            .map(|l| l.iter().map(|m| m.1).collect())
            .collect();
        let links = follow_branches(&vectors, MAC_THRESHOLD);
        let branch_of = |name: char| -> Vec<usize> {
            lists
                .iter()
                .zip(&links)
                .map(|(l, ls)| ls[l.iter().position(|m| m.2 == name).unwrap()].branch)
                .collect()
        };
        let (a, b) = (branch_of('A'), branch_of('B'));
        assert!(a.iter().all(|&x| x == a[0]), "A: {a:?}");
        assert!(b.iter().all(|&x| x == b[0]), "B: {b:?}");
        assert_ne!(a[0], b[0]);
        // the links carry the MAC of the continued pair, none at the start
        assert!(links[0].iter().all(|l| l.mac.is_none()));
        for l in links[1..].iter().flatten() {
            assert!(l.mac.unwrap() > 0.9, "{l:?}");
        }
    }

    #[test]
    fn a_branch_ends_below_the_threshold_and_matching_is_one_to_one() {
        let e = |k: usize| -> Vec<c64> {
            (0..3)
                .map(|i| c64::new(if i == k { 1.0 } else { 0.0 }, 0.0))
                .collect()
        };
        let (e0, e1, e2) = (e(0), e(1), e(2));
        // 0.6 e0 + 0.8 e1 has MAC 0.36 with e0 and 0.64 with e1
        let mix = cv(&[(0.6, 0.0), (0.0, 0.8), (0.0, 0.0)]);
        let speeds: Vec<Vec<&[c64]>> = vec![
            vec![&e0, &e1],
            // e2 is new; mix continues e1 (0.64 >= 0.5), e0 ends (0.36 < 0.5)
            vec![&e2, &mix],
            // both resemble mix, only the better one (the copy, MAC 1) takes its branch
            vec![&e1, &mix, &e2],
        ];
        let links = follow_branches(&speeds, MAC_THRESHOLD);
        let ids: Vec<Vec<usize>> = links
            .iter()
            .map(|l| l.iter().map(|x| x.branch).collect())
            .collect();
        assert_eq!(ids, vec![vec![0, 1], vec![2, 1], vec![3, 1, 2]]);
        assert!((links[1][1].mac.unwrap() - 0.64).abs() < 1e-12);
        assert!(links[1][0].mac.is_none());
        assert!((links[2][1].mac.unwrap() - 1.0).abs() < 1e-12);
        assert!(links[2][0].mac.is_none());
    }

    /// The crossing is interpolated along the crossing mode's own branch: below it a lightly
    /// damped stable mode (a wheelset's bounce on its contact, damping ratio 2e-5) is the
    /// least damped of all, and interpolating the smallest damping ratio of each speed would
    /// put the crossing at 10.02 instead of the hunting mode's 15.
    #[test]
    fn critical_speed_follows_the_crossing_modes_branch() {
        let mode = |zeta: f64, f_hz: f64, v: Vec<c64>| {
            let w = 2.0 * std::f64::consts::PI * f_hz;
            let wn = w / (1.0 - zeta * zeta).sqrt();
            Mode {
                re: -zeta * wn,
                im: w,
                frequency_hz: f_hz,
                damping_ratio: zeta,
                dominant: Vec::new(),
                vector: v,
            }
        };
        let bounce = cv(&[(1.0, 0.0), (0.0, 0.0)]);
        let hunting = cv(&[(0.0, 0.0), (1.0, 0.0)]);
        let results: Vec<SpeedModes> = [(10.0, 0.01), (20.0, -0.01)]
            .iter()
            .map(|&(v, z)| SpeedModes {
                speed: v,
                modes: vec![
                    mode(2e-5, 266.0, bounce.clone()),
                    mode(z, 4.7, hunting.clone()),
                ],
                nq: 2,
                system_matrix: None,
            })
            .collect();
        let (v, m) = branch_crossing(&results).unwrap();
        assert!((v - 15.0).abs() < 1e-9, "{v}");
        assert_eq!(m.frequency_hz, 4.7);
        // the old rule, for the record
        let least: Vec<(f64, f64)> = results
            .iter()
            .map(|r| (r.speed, least_stable(&r.modes).unwrap().damping_ratio))
            .collect();
        assert!(critical_speed(&least).unwrap() < 10.1);
        // unstable at the lowest speed: no bracketed crossing
        let unstable = [SpeedModes {
            speed: 5.0,
            modes: vec![mode(-0.02, 4.7, hunting.clone())],
            nq: 2,
            system_matrix: None,
        }];
        assert!(branch_crossing(&unstable).is_none());
    }

    /// `shown_branches` compares the generalised coordinates only: here the modes' positions
    /// are orthogonal and constant, their velocity-like parts swap between the speeds, so
    /// that over all components each mode would resemble the other one of the next speed.
    #[test]
    fn shown_branches_compare_the_position_part() {
        let mode = |f: f64, pos: [f64; 2], vel: [f64; 2]| Mode {
            re: -0.1,
            im: 2.0 * std::f64::consts::PI * f,
            frequency_hz: f,
            damping_ratio: 0.1 / (2.0 * std::f64::consts::PI * f),
            dominant: vec![],
            vector: cv(&[(pos[0], 0.0), (pos[1], 0.0), (vel[0], 0.0), (vel[1], 0.0)]),
        };
        let results: Vec<SpeedModes> = [(2.0, 3.0, [5.0, 0.0]), (3.0, 2.0, [0.0, 5.0])]
            .iter()
            .enumerate()
            .map(|(s, &(fa, fb, va))| SpeedModes {
                speed: 10.0 * (s + 1) as f64,
                modes: vec![
                    mode(fa, [1.0, 0.0], va),
                    mode(fb, [0.0, 1.0], [va[1], va[0]]),
                ],
                nq: 2,
                system_matrix: None,
            })
            .collect();
        // over all components A would continue as B
        let all = |s: usize, k: usize| &results[s].modes[k].vector[..];
        assert!(mac(all(0, 0), all(1, 1)) > 0.9 && mac(all(0, 0), all(1, 0)) < 0.01);
        let (shown, n) = shown_branches(&results);
        assert_eq!(n, 2);
        let branch_at = |s: usize, pos0: f64| {
            shown[s]
                .iter()
                .find(|(m, _)| m.vector[0].re == pos0)
                .unwrap()
                .1
                .branch
        };
        assert_eq!(branch_at(0, 1.0), branch_at(1, 1.0));
        assert_eq!(branch_at(0, 0.0), branch_at(1, 0.0));
        assert_ne!(branch_at(0, 1.0), branch_at(0, 0.0));
    }
}
