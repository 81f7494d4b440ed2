//! Transient runs of a vehicle model on a scenario: building the model, running a solver,
//! evaluating the per-sample outputs, and the curving summary.

pub mod batch;
pub mod command;
pub mod compare;
pub mod lowpass;
pub mod overrides;
pub mod running_safety;
pub mod scenario;
pub mod stability;
pub mod steady;
pub mod summary;
pub mod sweep;

use crate::commands::SolverChoice;
use crate::error::CliError;
use dycurv_multibody::{consistent_dae_start, JacobianMode, MbsSystem, Model, Path as _};
use dycurv_rail::irregular_track::IrregularTrack;
use dycurv_rail::topology::VehicleFile;
use dycurv_rail::track::Track;
use dycurv_rail::vehicle::{self, BuildOptions, VehicleParts};
use dycurv_solvers::{
    EventWindow, HybridModel, Options, SimResult, Solver, StateMut, StepSchedule, Tolerance,
};
use scenario::{Scenario, ScenarioSolver};
use serde::Serialize;
use std::path::Path;
use std::sync::Arc;

/// Everything a finished (or failed) run produced.
pub struct RunData {
    /// The vehicle file as read (with the run's `--set` changes).
    pub vehicle: VehicleFile,
    /// Indices of its parts.
    pub parts: VehicleParts,
    /// The scenario.
    pub scenario: Scenario,
    /// The track.
    pub track: Arc<Track>,
    /// The solver's result (samples up to a failure, events, statistics).
    pub result: SimResult,
    /// Solver used.
    pub solver: SolverChoice,
    /// Names of the ODE-form states.
    pub state_names: Vec<String>,
    /// Output channel names.
    pub channel_names: Vec<String>,
    /// Quantity of each output channel (for units), in the order of `channel_names`.
    pub channel_quantities: Vec<dycurv_multibody::Quantity>,
    /// Per sample: output channel values.
    pub channels: Vec<Vec<f64>>,
    /// Per sample: ODE-form state.
    pub states: Vec<Vec<f64>>,
    /// Sample times.
    pub times: Vec<f64>,
    /// Arc length of the reference (carbody) station at t = 0.
    pub s0: f64,
    /// Station of each wheelset relative to the carbody (m).
    pub wheelset_stations: Vec<f64>,
    /// Right-hand-side evaluations including the model's own difference-quotient Jacobians.
    pub model_evals: u64,
    /// RK4 runs: the step of the initial mode checked at the initial state and, when the run
    /// ends in a mode with another step, that step at the final state.
    pub rk4_checks: Vec<Rk4StepCheck>,
    /// For a run stopped by its work limit (steps per simulated second): the stiffest state
    /// there, see [`StiffestState`].
    pub stiffest: Option<StiffestState>,
}

/// The eigenvalue of largest magnitude of the car linearised at a state, and the state with
/// the largest share of its eigenvector: what limits an explicit step, and what a stiff
/// solver creeps on when its Newton iteration fails there.
#[derive(Debug, Clone, Serialize)]
pub struct StiffestState {
    /// The state's name.
    pub state: String,
    /// The eigenvalue, `[re, im]` (1/s).
    pub eigenvalue: [f64; 2],
    /// Its magnitude (1/s): the time scale `1 / magnitude` is what the steps resolve.
    pub magnitude: f64,
}

/// [`StiffestState`] of `sys` at `(t, x)` in its current mode; `None` when the linearisation
/// fails (the failure report then goes without it).
fn stiffest_state(sys: &mut MbsSystem, t: f64, x: &[f64]) -> Option<StiffestState> {
    let lin = dycurv_multibody::linear::linearise(sys, t, x).ok()?;
    let m = lin
        .modes
        .iter()
        .filter(|m| m.re.is_finite() && m.im.is_finite())
        .max_by(|a, b| a.re.hypot(a.im).total_cmp(&b.re.hypot(b.im)))?;
    Some(StiffestState {
        state: m.dominant.first().map(|d| d.0.clone())?,
        eigenvalue: [m.re, m.im],
        magnitude: m.re.hypot(m.im),
    })
}

/// Length (s) of the finer sampling after every contact-mode change: a flange impact on the
/// massless rail's spring and damper rings at about 45 Hz (wheelset mass on `k_r`), and its
/// force peak comes some 5 ms after the contact, between samples of a 5 ms grid.
pub const EVENT_WINDOW_DURATION: f64 = 0.02;
/// Sample spacing (s) in that window: 0.5 ms, which puts a 45 Hz peak within 0.25 % (at most
/// half an interval, 0.25 ms, from a sample).
pub const EVENT_WINDOW_INTERVAL: f64 = 0.0005;

/// The time average of the samples `v` at times `t` (trapezoidal rule; samples may be
/// unevenly spaced, as they are after events). `None` with fewer than two samples or no time
/// between the first and the last.
pub fn time_mean(t: &[f64], v: &[f64]) -> Option<f64> {
    let n = t.len().min(v.len());
    let span = t.get(n.checked_sub(1)?)? - t.first()?;
    if n < 2 || span <= 0.0 {
        return None;
    }
    let area: f64 = t[..n]
        .windows(2)
        .zip(v[..n].windows(2))
        .map(|(tt, vv)| 0.5 * (vv[0] + vv[1]) * (tt[1] - tt[0]))
        .sum();
    Some(area / span)
}

fn input_err(e: impl std::error::Error + Send + Sync + 'static) -> CliError {
    CliError::Input(Box::new(e))
}

/// The solver the scenario names, unless the command line overrides it.
pub fn choose_solver(scn: &Scenario, over: Option<SolverChoice>) -> SolverChoice {
    over.unwrap_or(match scn.def.solver {
        ScenarioSolver::Rk4Report => SolverChoice::Rk4,
        ScenarioSolver::Cvode => SolverChoice::Cvode,
        ScenarioSolver::Ida => SolverChoice::Ida,
    })
}

/// Absolute tolerances per ODE state at the scenarios' usual relative tolerance 1e-6:
/// [`ode_tolerances_at`] with `rtol = 1e-6`.
pub fn ode_tolerances(model: &Model) -> Vec<f64> {
    ode_tolerances_at(model, 1e-6)
}

/// Absolute tolerances per ODE state for relative tolerance `rtol`: `rtol` times a reference
/// magnitude per kind of state, so that tightening `rtol` (a reference solution) tightens them
/// too. At `rtol = 1e-6`: 1 um (or 1 urad) for positions, 0.1 mm/s (or mrad/s) for rates,
/// 1 mrad/s for spin rates and 0.1 um for the massless rails' lateral displacements. These are
/// below what the results resolve: the contact geometry varies on the scale of 0.1 mm, a
/// 0.1 mm/s velocity error is a creepage error of about 1e-5 at the baseline speed (creepages
/// in curving are of order 1e-3), a 1 mrad/s spin-rate error a longitudinal creepage error of
/// about 3e-5, and 0.1 um of rail displacement is about 15 N of rail force on the report's rail
/// stiffness. On the baseline curve entry they give a peak flanging force within 0.01 % of a
/// `rtol = 1e-9` reference (benches/curving.rs prints the comparison).
pub fn ode_tolerances_at(model: &Model, rtol: f64) -> Vec<f64> {
    let nq = model.nq();
    let mut a = vec![0.0; model.ode_len()];
    for (i, v) in a.iter_mut().enumerate() {
        let reference = if i < nq {
            1.0
        } else if i < 2 * nq {
            100.0
        } else if i < 2 * nq + model.n_spin() {
            1000.0
        } else {
            0.1
        };
        *v = rtol * reference;
    }
    a
}

/// A run built and ready for its solver: the model wrapped for the solvers with its initial
/// modes set, the initial state and the solver options. [`simulate`] is [`prepare`],
/// [`PreparedRun::solve`] and [`PreparedRun::finish`] (the output replay) in turn; the parts
/// are public so that the solve alone can be timed.
pub struct PreparedRun {
    vehicle: VehicleFile,
    parts: VehicleParts,
    scenario: Scenario,
    track: Arc<Track>,
    solver: SolverChoice,
    sys: MbsSystem,
    x0: Vec<f64>,
    options: Options,
    state_names: Vec<String>,
    channel_names: Vec<String>,
    channel_quantities: Vec<dycurv_multibody::Quantity>,
    s0: f64,
    wheelset_stations: Vec<f64>,
    rk4_schedule: Option<StepSchedule>,
    rk4_checks: Vec<Rk4StepCheck>,
    check_evals: u64,
}

/// The linear stability check of a fixed RK4 step at one state of a run: the step the
/// schedule gives that state's contact mode against the smallest step bound
/// `r(arg lambda) / |lambda|` over the decaying eigenvalues of the linearised car there
/// (see [`compare::rk4_step_bound`]). A step beyond the bound does not always diverge (a
/// friction element's viscous band, bounded by its breakaway torque, chatters instead), but
/// the solution is then not the model's.
#[derive(Debug, Clone, Serialize)]
pub struct Rk4StepCheck {
    /// Time of the state (s).
    pub t: f64,
    /// Contact mode of the state (the model's mode label).
    pub mode: String,
    /// The RK4 step used in that mode (s); `None` when the schedule has none for it.
    pub step_s: Option<f64>,
    /// Smallest RK4 step bound over the decaying eigenvalues (s); `None` if there is none.
    pub bound_s: Option<f64>,
    /// The eigenvalue giving the bound, `[re, im]` (1/s).
    pub limiting_eigenvalue: Option<[f64; 2]>,
    /// The state with the largest share of that eigenvalue's eigenvector.
    pub limiting_state: Option<String>,
    /// Why the check could not be made (the linearisation failed), if it could not; the run's
    /// results are kept either way.
    pub error: Option<String>,
}

impl Rk4StepCheck {
    /// Whether the step exceeds the bound.
    pub fn exceeded(&self) -> bool {
        matches!((self.step_s, self.bound_s), (Some(h), Some(b)) if h > b)
    }

    /// A check that could not be made at time `t`, with the reason.
    fn failed(t: f64, step_s: Option<f64>, reason: String) -> Rk4StepCheck {
        Rk4StepCheck {
            t,
            mode: String::new(),
            step_s,
            bound_s: None,
            limiting_eigenvalue: None,
            limiting_state: None,
            error: Some(reason),
        }
    }

    /// A warning for the user when the step exceeds the bound, or the check failed.
    pub fn warning(&self) -> Option<String> {
        if let Some(e) = &self.error {
            return Some(format!(
                "the RK4 step check at t = {:.4} s could not be made: {e}",
                self.t
            ));
        }
        if !self.exceeded() {
            return None;
        }
        let (h, b) = (
            self.step_s.unwrap_or_default(),
            self.bound_s.unwrap_or_default(),
        );
        let l = self.limiting_eigenvalue.unwrap_or_default();
        Some(format!(
            "the RK4 step {:.3} ms in mode {} exceeds the linear stability bound {:.3} ms of the \
             state at t = {:.4} s (eigenvalue {:.4e} {:+.4e}i 1/s, mostly {}); the results are \
             not the model's solution (a friction band chatters, other modes diverge): use \
             --rk4-step below the bound or --solver cvode",
            1e3 * h,
            self.mode,
            1e3 * b,
            self.t,
            l[0],
            l[1],
            self.limiting_state.as_deref().unwrap_or("?"),
        ))
    }
}

/// Linearise `sys` at `(t, x)` in its current mode and check the RK4 step of that mode.
fn check_rk4_step(
    sys: &mut MbsSystem,
    t: f64,
    x: &[f64],
    schedule: &StepSchedule,
) -> Result<Rk4StepCheck, CliError> {
    let lin = dycurv_multibody::linear::linearise(sys, t, x)
        .map_err(|e| CliError::Internal(format!("RK4 step check at t = {t}: {e}")))?;
    let limiting = lin
        .modes
        .iter()
        .filter_map(|m| compare::rk4_step_bound(m.re, m.im).map(|b| (b, m)))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    Ok(Rk4StepCheck {
        t,
        mode: sys.model().mode_label(),
        step_s: schedule.step(sys.model().mode_class()),
        bound_s: limiting.map(|(b, _)| b),
        limiting_eigenvalue: limiting.map(|(_, m)| [m.re, m.im]),
        limiting_state: limiting.and_then(|(_, m)| m.dominant.first().map(|d| d.0.clone())),
        error: None,
    })
}

/// [`check_rk4_step`] that keeps a failure as the check's `error` instead of returning it:
/// the check is a diagnosis of a run already made, and must not cost its results.
fn check_rk4_step_or_note(
    sys: &mut MbsSystem,
    t: f64,
    x: &[f64],
    schedule: &StepSchedule,
) -> Rk4StepCheck {
    let step = schedule.step(sys.model().mode_class());
    check_rk4_step(sys, t, x, schedule)
        .unwrap_or_else(|e| Rk4StepCheck::failed(t, step, e.to_string()))
}

/// A vehicle model placed on a scenario's track, before any solver set-up.
pub struct BuiltVehicle {
    /// The vehicle file as read (with the scenario's `--set` changes).
    pub def: VehicleFile,
    /// Indices of its parts.
    pub parts: VehicleParts,
    /// The model.
    pub model: Model,
    /// The designed track.
    pub track: Arc<Track>,
    /// Station of each wheelset relative to the carbody (m).
    pub wheelset_stations: Vec<f64>,
    /// Arc length of the carbody centre at t = 0 (m).
    pub s0: f64,
}

/// Load a vehicle and place it on the scenario's track, its leading wheelset at the
/// scenario's start. The bodies' frames follow the designed track plus its alignment and
/// cross-level irregularities ([`IrregularTrack`]; the cross-level turns into roll over the
/// wheelset's centred contact distance); a gauge irregularity moves the rails under the
/// wheelsets ([`BuildOptions::gauge`]). `locate_friction_kinks`: see [`BuildOptions`].
pub fn build_vehicle(
    vehicle_path: &Path,
    scn: &Scenario,
    locate_friction_kinks: bool,
) -> Result<BuiltVehicle, CliError> {
    let def = overrides::load_vehicle(vehicle_path, &scn.overrides)?;
    for w in vehicle_warnings(&def, vehicle_path)
        .iter()
        .chain(&scn.warnings)
    {
        warn_once(w);
    }
    build_loaded_vehicle(def, vehicle_path, scn, locate_friction_kinks)
}

/// [`build_vehicle`] for a vehicle file already read (`def`, from `vehicle_path`, the
/// scenario's vehicle overrides applied).
pub fn build_loaded_vehicle(
    def: VehicleFile,
    vehicle_path: &Path,
    scn: &Scenario,
    locate_friction_kinks: bool,
) -> Result<BuiltVehicle, CliError> {
    let geometries = def.geometries(vehicle_path).map_err(input_err)?;
    let vm = def.expand(vehicle_path, &geometries).map_err(input_err)?;
    let track_err = |field: &str, message: String| CliError::Model {
        path: Some(scn.path.clone()),
        line: None,
        field: field.into(),
        message,
    };
    let track =
        Arc::new(Track::new(scn.track.clone()).map_err(|e| track_err("track", e.to_string()))?);
    // the carbody centre starts where the leading wheelset is ahead of it by its station
    let wheelset_stations: Vec<f64> = vm.wheelsets.iter().map(|w| w.station).collect();
    let lead = wheelset_stations
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let s0 = scn.lead_start - lead;
    let speed = dycurv_multibody::SpeedProfile::Constant(scn.speed);
    let path: Arc<dyn dycurv_multibody::Path> = if track.has_irregularities() {
        // the cross-level turns into roll over the leading wheelset's contact distance
        let half = geometries[&vm.wheelsets[0].kind]
            .tread(dycurv_rail::wheel_rail_contact::Side::Left, 0.0)
            .map_err(|e| CliError::Internal(format!("centred contact point: {e:?}")))?
            .y
            .abs();
        Arc::new(
            IrregularTrack::new(track.clone(), half)
                .map_err(|m| track_err("track.cross_level", m))?,
        )
    } else {
        track.clone()
    };
    let opts = BuildOptions {
        locate_friction_kinks,
        gauge: track.has_gauge_irregularity().then(|| track.clone()),
    };
    let (model, parts) =
        vehicle::build_model(&vm, &geometries, vehicle_path, path, speed, s0, &opts)
            .map_err(input_err)?;
    Ok(BuiltVehicle {
        def,
        parts,
        model,
        track,
        wheelset_stations,
        s0,
    })
}

/// Build one vehicle on one scenario for one solver (loading, contact geometry, track, model,
/// initial state and modes, solver options); `rtol` overrides the scenario's.
pub fn prepare(
    vehicle_path: &Path,
    scn: Scenario,
    solver: SolverChoice,
    rtol: Option<f64>,
) -> Result<PreparedRun, CliError> {
    let BuiltVehicle {
        def,
        parts,
        mut model,
        track,
        wheelset_stations,
        s0,
    } = build_vehicle(vehicle_path, &scn, solver != SolverChoice::Rk4)?;
    let x0 = start_state(&mut model, &parts, scn.speed)?;
    let state_names = model.state_names()[..model.ode_len()].to_vec();
    let channel_names: Vec<String> = model
        .output_channels()
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let channel_quantities: Vec<dycurv_multibody::Quantity> =
        model.output_channels().iter().map(|c| c.quantity).collect();
    let mut sys = MbsSystem::new(model, JacobianMode::Dense);
    sys.model_mut()
        .init_modes(0.0, &x0)
        .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
    let x0 = settled_on_elastic_contacts(&mut sys, &parts, x0, &def, vehicle_path, &scn)?;
    let x0 = offset_wheelsets(&mut sys, &parts, x0, &scn)?;
    let rtol = rtol.unwrap_or(scn.def.rtol);
    let options = Options {
        t_end: scn.def.duration,
        rtol,
        atol: Tolerance::Vector(ode_tolerances_at(sys.model(), rtol)),
        output_interval: Some(scn.def.output_interval),
        event_window: Some(EventWindow {
            duration: EVENT_WINDOW_DURATION,
            interval: EVENT_WINDOW_INTERVAL.min(scn.def.output_interval),
        }),
        // the BDF order limit (CVODE BDF and IDA); Adams keeps its own orders up to 12
        max_order: (solver != SolverChoice::CvodeAdams).then_some(scn.def.max_order),
        max_steps: 20_000_000,
        // the variable-step solvers stop with a report when their work per simulated second
        // explodes (RK4's fixed steps are estimated before the run, see `limits`)
        max_steps_per_second: (solver != SolverChoice::Rk4).then(crate::limits::steps_per_second),
        step_rate_grace: crate::limits::STEP_RATE_GRACE,
        chatter_window: 0.01,
        chatter_max_events: 12,
        ..Options::default()
    };
    Ok(PreparedRun {
        vehicle: def,
        parts,
        scenario: scn,
        track,
        solver,
        sys,
        x0,
        options,
        state_names,
        channel_names,
        channel_quantities,
        s0,
        wheelset_stations,
        rk4_schedule: None,
        rk4_checks: Vec::new(),
        check_evals: 0,
    })
}

/// A speed given on the command line (m/s) against the plausible range of rail vehicles
/// ([`scenario::PLAUSIBLE_SPEED`]): more than 1000 times beyond it (or not finite) is a usage
/// error naming `what` (the option as typed); beyond it a warning on stderr.
pub fn check_speed(v: f64, what: &str) -> Result<(), CliError> {
    let hi = scenario::PLAUSIBLE_SPEED;
    if !v.is_finite() || v > hi * 1000.0 {
        return Err(CliError::Usage(format!(
            "{what}: the speed is more than 1000 times any rail vehicle's (up to {hi} m/s)"
        )));
    }
    if v > hi {
        warn_once(&format!(
            "{what}: {v:.1} m/s is above the plausible range of rail vehicles (up to {hi} m/s, \
            540 km/h); it runs"
        ));
    }
    Ok(())
}

/// Prints `warning: {message}` on stderr, once per process for each message (a batch builds
/// each model many times).
pub fn warn_once(message: &str) {
    static SEEN: std::sync::Mutex<Vec<String>> = std::sync::Mutex::new(Vec::new());
    let mut seen = SEEN.lock().unwrap_or_else(|p| p.into_inner());
    if !seen.iter().any(|m| m == message) {
        eprintln!("warning: {message}");
        seen.push(message.to_string());
    }
}

/// The plausibility warnings of a vehicle definition (see [`dycurv_rail::plausibility`]),
/// each naming the file, the field's line in it (when the file reads) and the field:
/// `FILE:LINE: field `PATH`: ...`, as the errors of invalid values.
pub fn vehicle_warnings(def: &VehicleFile, path: &Path) -> Vec<String> {
    let Some(def) = def.template() else {
        return Vec::new();
    };
    let findings: Vec<_> = dycurv_rail::plausibility::check(def)
        .into_iter()
        .filter(|f| f.severity == dycurv_rail::plausibility::Severity::Warning)
        .collect();
    if findings.is_empty() {
        return Vec::new();
    }
    let map = dycurv_rail::text::read_to_string(path)
        .ok()
        .map(|t| dycurv_rail::ron_source::SourceMap::new(&t));
    findings
        .into_iter()
        .map(|f| match map.as_ref().and_then(|m| m.line_of(&f.field)) {
            Some(line) => format!("{}:{line}: {f}", path.display()),
            None => format!("{}: {f}", path.display()),
        })
        .collect()
}

/// The RK4 work of a run of `duration` seconds with `schedule` (`None`: the report's
/// scheme) against [`crate::limits::MAX_RK4_STEPS`], estimated at the schedule's smallest
/// step; `origin` names the option that set the step.
pub fn check_rk4_work(
    duration: f64,
    schedule: Option<&StepSchedule>,
    origin: &str,
) -> Result<(), CliError> {
    let h = match schedule {
        Some(StepSchedule::Fixed(h)) => *h,
        Some(StepSchedule::ByModeClass(v)) => v.iter().cloned().fold(f64::INFINITY, f64::min),
        None => compare::RK4_REPORT_STEPS
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min),
    };
    crate::limits::check(
        crate::limits::MAX_RK4_STEPS,
        duration / h,
        origin,
        &format!("{duration} s of simulated time at a step of {h:e} s"),
    )
}

/// Share of the linear stability bound that `--rk4-step-auto` takes as its fixed step: the
/// bound holds for the linearised car at the start; the margin covers its drift over the run
/// (the check at the final state says whether it sufficed).
pub const RK4_AUTO_SAFETY: f64 = 0.8;

impl PreparedRun {
    /// A fixed RK4 step for this run: `safety` times the smallest stable RK4 step over the
    /// decaying eigenvalues of the car linearised at its initial state (in its initial
    /// modes), with that check. The linearisation's evaluations do not count as the run's.
    pub fn stable_rk4_step(&mut self, safety: f64) -> Result<(f64, Rk4StepCheck), CliError> {
        let before = self.sys.rhs_evals();
        self.sys
            .model_mut()
            .init_modes(0.0, &self.x0)
            .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
        let check = check_rk4_step(&mut self.sys, 0.0, &self.x0, &StepSchedule::Fixed(0.0));
        self.check_evals += self.sys.rhs_evals() - before;
        let mut check = check?;
        match check.bound_s {
            Some(b) if b.is_finite() && b > 0.0 => {
                check.step_s = Some(safety * b);
                Ok((safety * b, check))
            }
            _ => Err(CliError::Internal(
                "--rk4-step-auto: the linearised car at t = 0 has no decaying eigenvalue to \
                 bound the RK4 step; give --rk4-step"
                    .into(),
            )),
        }
    }

    /// Run the solver from the initial state (RK4 with `rk4_schedule`, by default the report's
    /// 0.75 ms / 0.5 ms scheme). May be called once per prepared run.
    pub fn solve(
        &mut self,
        rk4_schedule: Option<StepSchedule>,
        progress: Option<&mut dyn FnMut(f64)>,
    ) -> Result<SimResult, CliError> {
        let sys = &mut self.sys;
        let x0 = &self.x0;
        let options = &self.options;
        Ok(match self.solver {
            SolverChoice::Rk4 => {
                let schedule = rk4_schedule.unwrap_or(StepSchedule::ByModeClass(
                    compare::RK4_REPORT_STEPS.to_vec(),
                ));
                self.rk4_schedule = Some(schedule.clone());
                let result = Solver::Rk4 {
                    schedule: schedule.clone(),
                }
                .simulate_ode(sys, 0.0, x0, options, progress);
                // the step of the initial mode against the initial state's eigenvalues, after
                // the run so that the run's model is untouched by the linearisation (its
                // evaluations do not count as the run's)
                let before = sys.rhs_evals();
                let check = match sys.model_mut().init_modes(0.0, x0) {
                    Ok(()) => check_rk4_step_or_note(sys, 0.0, x0, &schedule),
                    Err(e) => {
                        Rk4StepCheck::failed(0.0, schedule.step(0), format!("initial modes: {e}"))
                    }
                };
                self.rk4_checks = vec![check];
                self.check_evals += sys.rhs_evals() - before;
                result
            }
            SolverChoice::Cvode => Solver::CvodeBdf.simulate_ode(sys, 0.0, x0, options, progress),
            SolverChoice::CvodeAdams => {
                Solver::CvodeAdams.simulate_ode(sys, 0.0, x0, options, progress)
            }
            SolverChoice::Ida => {
                let (y0, yp0) = consistent_dae_start(sys, 0.0, x0)
                    .map_err(|e| CliError::Internal(format!("consistent start: {e}")))?;
                let mut atol = ode_tolerances_at(sys.model(), options.rtol);
                atol.extend(sys.model().algebraic_scales().iter().map(|s| 1e-8 * s));
                // The start is already consistent (algebraics solved as in the ODE form), and
                // IDA's CalcIC at t0 was seen to leave a start from which the error test fails
                // at once; the normal forces jump where the track's bank acceleration does
                // (section ends of the smooth spiral), so they are kept out of the error test.
                // The iteration matrix is kept until c_j changes by half (SUNDIALS: a quarter):
                // on the baseline run 305 instead of 445 Jacobians, 13 193 instead of 17 285
                // residuals, the same peak force to 0.04 %.
                let o = Options {
                    atol: Tolerance::Vector(atol),
                    calc_ic_at_start: false,
                    ida_suppress_algebraic: true,
                    ida_delta_cj: Some(0.5),
                    ..options.clone()
                };
                Solver::Ida.simulate_dae(sys, 0.0, &y0, &yp0, &o, progress)
            }
        })
    }

    /// The solver options the run will use (tolerances, output grid, ...), to adjust before
    /// [`PreparedRun::solve`].
    pub fn options_mut(&mut self) -> &mut Options {
        &mut self.options
    }

    /// The state the run starts from (ODE form).
    pub fn initial_state(&self) -> &[f64] {
        &self.x0
    }

    /// The model in its solver wrapper (Jacobian mode, ...), to adjust before
    /// [`PreparedRun::solve`].
    pub fn system_mut(&mut self) -> &mut MbsSystem {
        &mut self.sys
    }

    /// Right-hand-side evaluations made so far, including the model's own difference-quotient
    /// Jacobians.
    pub fn model_evals(&self) -> u64 {
        self.sys.rhs_evals() - self.check_evals
    }

    /// Jacobian evaluations made so far by the model's own Jacobian.
    pub fn jacobian_evals(&self) -> u64 {
        self.sys.jac_evals()
    }

    /// Re-evaluate the outputs at every sample of `result` (replaying the mode changes) and
    /// collect everything into [`RunData`].
    pub fn finish(self, result: SimResult) -> Result<RunData, CliError> {
        let PreparedRun {
            vehicle: def,
            parts,
            scenario: scn,
            track,
            solver,
            sys,
            x0,
            state_names,
            channel_names,
            channel_quantities,
            s0,
            wheelset_stations,
            rk4_schedule,
            mut rk4_checks,
            check_evals,
            ..
        } = self;
        let n = sys.model().ode_len();
        let model_evals = sys.rhs_evals() - check_evals;
        // re-evaluate the outputs at every sample, replaying the mode changes
        let mut model = sys;
        let (f0, c0) = {
            model
                .model_mut()
                .init_modes(0.0, &x0)
                .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
            model.model().modes()
        };
        model.model_mut().set_modes(&f0, &c0);
        let mut ev = result.events.iter().peekable();
        let mut channels = Vec::with_capacity(result.trajectory.len());
        let mut states = Vec::with_capacity(result.trajectory.len());
        let mut times = Vec::with_capacity(result.trajectory.len());
        let mut dx = vec![0.0; n];
        let mut alg = vec![0.0; model.model().n_alg()];
        let mut out = vec![0.0; model.model().n_outputs()];
        for (t, st) in result.trajectory.iter() {
            while let Some(e) = ev.peek() {
                if e.t <= t {
                    if !e.guards.is_empty() {
                        let mut s = e.state_before[..n].to_vec();
                        let idx: Vec<usize> = e.guards.iter().map(|g| g.index).collect();
                        HybridModel::transition(&mut model, e.t, &idx, StateMut::Ode(&mut s))
                            .map_err(|er| {
                                CliError::Internal(format!("replaying event at t = {}: {er}", e.t))
                            })?;
                    }
                    ev.next();
                } else {
                    break;
                }
            }
            let x = &st[..n];
            if model.eval_full(t, x, &mut dx, &mut alg, &mut out).is_err() {
                break;
            }
            channels.push(out.clone());
            states.push(x.to_vec());
            times.push(t);
        }
        // the step of the final mode too, when the run ended in another mode (another step,
        // or the same step against the eigenvalues of another contact or friction mode)
        if let (Some(schedule), Some(t), Some(x)) = (&rk4_schedule, times.last(), states.last()) {
            let first = rk4_checks.first();
            let first_step = first.and_then(|c| c.step_s);
            let first_mode = first.map(|c| c.mode.clone());
            if first_step != schedule.step(model.model().mode_class())
                || first_mode.as_deref() != Some(model.model().mode_label().as_str())
            {
                rk4_checks.push(check_rk4_step_or_note(&mut model, *t, x, schedule));
            }
        }
        // a run stopped by its work limit: which state makes it stiff, from the eigenvalue of
        // largest magnitude of the car linearised where it stopped (in its last mode)
        let stiffest = match &result.error {
            Some(e) if matches!(e.kind, dycurv_solvers::ErrorKind::StepRate { .. }) => {
                stiffest_state(&mut model, e.t, &e.state[..n.min(e.state.len())])
            }
            _ => None,
        };
        Ok(RunData {
            vehicle: def,
            parts,
            scenario: scn,
            track,
            stiffest,
            result,
            solver,
            state_names,
            channel_names,
            channel_quantities,
            channels,
            states,
            times,
            s0,
            wheelset_stations,
            model_evals,
            rk4_checks,
        })
    }
}

/// [`simulate`] with RK4 at one fixed step, [`RK4_AUTO_SAFETY`] of the stability bound of
/// the car linearised at its initial state ([`PreparedRun::stable_rk4_step`]);
/// `on_step` is told the step and its check before the run starts.
pub fn simulate_rk4_auto(
    vehicle_path: &Path,
    scn: Scenario,
    progress: Option<&mut dyn FnMut(f64)>,
    on_step: impl FnOnce(f64, &Rk4StepCheck),
) -> Result<RunData, CliError> {
    let mut run = prepare(vehicle_path, scn, SolverChoice::Rk4, None)?;
    let (h, check) = run.stable_rk4_step(RK4_AUTO_SAFETY)?;
    on_step(h, &check);
    let result = run.solve(Some(StepSchedule::Fixed(h)), progress)?;
    run.finish(result)
}

/// The state a run starts from: every body centred in its track frame, the wheelsets rolling
/// at `speed`, and the elements' own states relaxed there (a stick-slip centre plate
/// unloaded).
pub fn start_state(
    model: &mut dycurv_multibody::Model,
    parts: &vehicle::VehicleParts,
    speed: f64,
) -> Result<Vec<f64>, CliError> {
    let mut x0 = vehicle::centred_state(model, parts, speed);
    model
        .relax_own_states(0.0, &mut x0)
        .map_err(|e| CliError::Internal(format!("initial element states: {e}")))?;
    Ok(x0)
}

/// The static equilibrium of a vehicle with elastic contacts on the track of `sys` from
/// `x0` ([`vehicle::centred_state`], which starts each elastic wheelset a little into its
/// rails), with the modes set there; `x0` as it is for a vehicle with rigid contacts only
/// (its centred state is on its contact constraints already).
pub fn at_rest(
    sys: &mut MbsSystem,
    parts: &vehicle::VehicleParts,
    x0: Vec<f64>,
) -> Result<Vec<f64>, CliError> {
    if !parts
        .contact_kinds
        .contains(&dycurv_rail::vehicle::ContactKind::Elastic)
    {
        return Ok(x0);
    }
    let eq = dycurv_multibody::equilibrium::solve(
        sys,
        0.0,
        &x0,
        &dycurv_multibody::equilibrium::EquilibriumOptions::default(),
        0.0,
    )
    .map_err(|e| CliError::Internal(format!("static equilibrium on the elastic contacts: {e}")))?;
    sys.model_mut()
        .init_modes(0.0, &eq.x)
        .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
    Ok(eq.x)
}

/// `x0` with the scenario's initial lateral displacements added to its wheelsets (named as
/// the vehicle names them), and the modes set again there; an unknown wheelset name is an
/// error of the scenario file naming the field and the names there are.
pub fn offset_wheelsets(
    sys: &mut MbsSystem,
    parts: &vehicle::VehicleParts,
    mut x0: Vec<f64>,
    scn: &Scenario,
) -> Result<Vec<f64>, CliError> {
    if scn.initial_lateral.is_empty() {
        return Ok(x0);
    }
    for (name, y) in &scn.initial_lateral {
        let k = parts
            .wheelset_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| CliError::Model {
                path: Some(scn.path.clone()),
                line: None,
                field: format!("initial_lateral.{name}"),
                message: format!(
                    "no wheelset {name:?} in this vehicle (its wheelsets: {})",
                    parts.wheelset_names.join(", ")
                ),
            })?;
        let i = sys
            .model()
            .q_index(parts.wheelsets[k], dycurv_multibody::Dir::Y)
            .ok_or_else(|| CliError::Internal(format!("wheelset {name} has no lateral freedom")))?;
        x0[i] += y;
    }
    sys.model_mut()
        .init_modes(0.0, &x0)
        .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
    Ok(x0)
}

/// The start state of a vehicle with elastic contacts: its static equilibrium at the start
/// on the designed track (each wheel sunk into its rail by its static approach, the
/// suspension deflected accordingly), so that a run starts at rest instead of dropping every
/// wheelset by its approach; the modes are set there. The equilibrium is solved on the
/// scenario's track without its irregularities (the moving frame of an irregular track has
/// no steady state), as a rigid-contact run starts centred on the designed track; the
/// elements' own states are then relaxed on the actual track (a rail at its rest under a
/// gauge irregularity). `def` is the vehicle file as read for the run (not read again). A
/// vehicle with rigid contacts only is returned as it is.
pub fn settled_on_elastic_contacts(
    sys: &mut MbsSystem,
    parts: &vehicle::VehicleParts,
    x0: Vec<f64>,
    def: &VehicleFile,
    vehicle_path: &Path,
    scn: &Scenario,
) -> Result<Vec<f64>, CliError> {
    if !parts
        .contact_kinds
        .contains(&dycurv_rail::vehicle::ContactKind::Elastic)
    {
        return Ok(x0);
    }
    let mut designed = scn.clone();
    designed.track.alignment = None;
    designed.track.cross_level = None;
    designed.track.gauge = None;
    let built = build_loaded_vehicle(def.clone(), vehicle_path, &designed, true)?;
    let mut clean = MbsSystem::new(built.model, JacobianMode::Dense);
    clean
        .model_mut()
        .init_modes(0.0, &x0)
        .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
    let mut x = at_rest(&mut clean, parts, x0)?;
    sys.model_mut()
        .relax_own_states(0.0, &mut x)
        .map_err(|e| CliError::Internal(format!("initial element states: {e}")))?;
    sys.model_mut()
        .init_modes(0.0, &x)
        .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
    Ok(x)
}

/// Build and run one vehicle on one scenario with one solver.
pub fn simulate(
    vehicle_path: &Path,
    scn: Scenario,
    solver: SolverChoice,
    rk4_schedule: Option<StepSchedule>,
    rtol: Option<f64>,
    progress: Option<&mut dyn FnMut(f64)>,
) -> Result<RunData, CliError> {
    let mut run = prepare(vehicle_path, scn, solver, rtol)?;
    let result = run.solve(rk4_schedule, progress)?;
    run.finish(result)
}

impl RunData {
    /// Index of a channel by name.
    pub fn channel(&self, name: &str) -> Option<usize> {
        self.channel_names.iter().position(|c| c == name)
    }
    /// Index of a state by name.
    pub fn state(&self, name: &str) -> Option<usize> {
        self.state_names.iter().position(|c| c == name)
    }
    /// +1 when the run's main curve is right-handed (outer rail on the left, +y), -1 when
    /// left-handed; taken from the curvature in the middle of [`RunData::main_curve`].
    pub fn outer_sign(&self) -> f64 {
        let (a, b) = self.main_curve();
        let mid = if b.is_finite() {
            0.5 * (a + b)
        } else {
            a + 1e-6
        };
        let k = self.track.curvature(mid);
        if k > 0.0 {
            -1.0
        } else {
            1.0
        }
    }
    /// Arc lengths `(start, end)` of the run's main curve: the last constant-radius curve
    /// section of the track (the last section when the track has no curve). When it is the
    /// last section its end is infinite (the track continues it beyond its end).
    pub fn main_curve(&self) -> (f64, f64) {
        let ends = self.track.section_ends();
        let sections = &self.track.spec().sections;
        let last = sections.len().saturating_sub(1);
        let k = sections
            .iter()
            .rposition(|s| matches!(s, dycurv_rail::track::Section::Curve { .. }))
            .unwrap_or(last);
        let start = if k == 0 { 0.0 } else { ends[k - 1] };
        let end = if k == last { f64::INFINITY } else { ends[k] };
        (start, end)
    }
    /// Arc length of the leading wheelset at time `t`.
    pub fn lead_s(&self, t: f64) -> f64 {
        self.scenario.lead_start + self.scenario.speed * t
    }
}
