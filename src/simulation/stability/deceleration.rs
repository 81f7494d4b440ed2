//! `dycurv stability --nonlinear` by a decelerating run: a hunting limit cycle built at the
//! highest listed speed, then a constant deceleration to where the oscillation dies out
//! (the nonlinear critical speed); its outputs (`nonlinear.json`, `nonlinear.csv`,
//! `nonlinear_history.csv`, `nonlinear.png|svg`). The stepped continuation is
//! [`super::continuation`].

use super::{cvode_run, tangent_vehicle, time_domain_options, START_STATION};
use crate::commands::StabilityArgs;
use crate::error::CliError;
use crate::output::{Column, Figure, Panel, RunDir, TimeHistory};
use crate::simulation::overrides::Override;
use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_multibody::{JacobianMode, MbsSystem, SpeedProfile};
use dycurv_rail::vehicle;
use dycurv_solvers::SimResult;
use serde_json::json;
use std::path::Path;

/// Sampling interval of the nonlinear critical-speed run's history (s).
pub const NONLINEAR_OUTPUT_INTERVAL: f64 = 0.002;

/// Default deceleration of the nonlinear critical-speed run (m/s^2).
pub const NONLINEAR_DECELERATION: f64 = 0.5;
/// Duration of the nonlinear run's constant-speed phase in which the limit cycle builds up (s).
pub const LIMIT_CYCLE_BUILD_TIME: f64 = 6.0;
/// Length of the windows over which the hunting amplitude is measured (s).
pub const AMPLITUDE_WINDOW: f64 = 0.5;
/// The oscillation counts as died out when the leading wheelset's amplitude falls below this
/// fraction of the limit cycle's amplitude at the start of the deceleration.
pub const DIED_OUT_FRACTION: f64 = 0.05;

/// Result of the nonlinear critical-speed run.
#[derive(Debug, Clone)]
pub struct NonlinearRun {
    /// Speed at which the deceleration started (m/s).
    pub start_speed: f64,
    /// Deceleration (m/s^2).
    pub deceleration: f64,
    /// Amplitude (half peak-to-peak) of the leading wheelset's lateral displacement over the
    /// last window of the constant-speed phase (m).
    pub limit_cycle_amplitude: f64,
    /// Per window of the decelerating phase: mid-window speed (m/s) and amplitude (m).
    pub envelope: Vec<(f64, f64)>,
    /// Speed at the middle of the first window whose amplitude is below
    /// [`DIED_OUT_FRACTION`] of the limit cycle's; `None` when no limit cycle formed or it
    /// never died out above the end speed.
    pub critical_speed: Option<f64>,
    /// Contact events during the whole run.
    pub events: usize,
}

/// Phase of the nonlinear critical-speed run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NonlinearPhase {
    /// At constant speed, for [`LIMIT_CYCLE_BUILD_TIME`], building the limit cycle.
    LimitCycle,
    /// Decelerating from the start speed to the end speed.
    Deceleration,
}

impl NonlinearPhase {
    /// `"limit cycle"` or `"deceleration"`, as in `nonlinear.json`.
    pub fn name(self) -> &'static str {
        match self {
            NonlinearPhase::LimitCycle => "limit cycle",
            NonlinearPhase::Deceleration => "deceleration",
        }
    }
}

/// Where and why the nonlinear run's solver stopped (a wheel lifting off its rail, typically:
/// the continuous-contact model cannot follow it).
#[derive(Debug)]
pub struct NonlinearFailure {
    /// The phase it stopped in.
    pub phase: NonlinearPhase,
    /// Time since the start of the nonlinear run (s).
    pub t: f64,
    /// Speed then (m/s).
    pub speed: f64,
    /// Contact and friction modes then.
    pub mode: String,
    /// The offending state by name (SI: m, rad, m/s, rad/s).
    pub state: Vec<(String, f64)>,
    /// The failure as the program reports it (exit 3).
    pub error: CliError,
}

/// What the nonlinear run produced: all of it, or what it had up to a solver failure.
#[derive(Debug)]
pub struct NonlinearOutcome {
    /// The measurements, from the samples up to the failure if there was one (then the
    /// envelope is that of the decelerating phase up to the failure, empty when it failed in
    /// the constant-speed phase, and the limit cycle's amplitude that of the last complete
    /// window).
    pub run: NonlinearRun,
    /// The leading wheelset's lateral displacement at every output sample of both phases:
    /// `(t, speed, y)` in s, m/s, m, `t` from the start of the run.
    pub history: Vec<(f64, f64, f64)>,
    /// The solver failure, if the run stopped early.
    pub failure: Option<NonlinearFailure>,
}

/// Nonlinear critical speed by a decelerating run from a hunting limit cycle (the usual
/// time-domain procedure): the car starts on tangent at `start_speed` with every wheelset
/// displaced laterally by half the flange clearance (or 5 mm for profiles without one), runs at
/// constant speed for [`LIMIT_CYCLE_BUILD_TIME`] so that a limit cycle forms if one exists at
/// that speed, then decelerates at `deceleration` down to `end_speed`. The centre-plate
/// friction is the model file's (Coulomb with its band), not linearised. The leading
/// wheelset's hunting amplitude is measured per [`AMPLITUDE_WINDOW`]; the nonlinear critical
/// speed is where it falls below [`DIED_OUT_FRACTION`] of the limit cycle's amplitude. The
/// deceleration makes the result slightly low (the oscillation needs time to die out); a
/// slower deceleration converges to the quasi-static value.
///
/// A solver failure (a wheel lifting off as the hunting strikes the flanges) is an error here;
/// [`nonlinear_run`] keeps what the run produced up to it.
pub fn nonlinear_critical_speed(
    vehicle_path: &Path,
    start_speed: f64,
    end_speed: f64,
    deceleration: f64,
    overrides: &[Override],
) -> Result<NonlinearRun, CliError> {
    let outcome = nonlinear_run(
        vehicle_path,
        start_speed,
        end_speed,
        deceleration,
        overrides,
    )?;
    match outcome.failure {
        Some(f) => Err(f.error),
        None => Ok(outcome.run),
    }
}

/// The run of [`nonlinear_critical_speed`], keeping its results up to a solver failure: the
/// error is for bad arguments or a vehicle that cannot be built; a solver failure is in
/// [`NonlinearOutcome::failure`], with the samples and measurements up to it.
pub fn nonlinear_run(
    vehicle_path: &Path,
    start_speed: f64,
    end_speed: f64,
    deceleration: f64,
    overrides: &[Override],
) -> Result<NonlinearOutcome, CliError> {
    if !(start_speed.is_finite() && end_speed > 0.0 && start_speed > end_speed) {
        return Err(CliError::Usage(format!(
            "--nonlinear: needs a start speed above the end speed ({start_speed} and {end_speed} m/s)"
        )));
    }
    if !(deceleration.is_finite() && deceleration > 0.0) {
        return Err(CliError::Usage(format!(
            "--deceleration: {deceleration} m/s^2 must be positive"
        )));
    }
    // one phase: the simulation (kept whether or not it failed), the leading wheelset's
    // lateral state and the state names
    let run = |speed: SpeedProfile, s0: f64, x0: Option<Vec<f64>>, t_end: f64| {
        let (model, parts) = tangent_vehicle(vehicle_path, speed.clone(), s0, false, overrides)?;
        let ws1 = parts.wheelsets[0];
        let iy = model
            .q_index(ws1, dycurv_multibody::Dir::Y)
            .ok_or_else(|| CliError::Internal("leading wheelset has no lateral freedom".into()))?;
        let (model, x0) = match x0 {
            Some(x) => (model, x),
            None => {
                // at rest on its contacts (a car on elastic contacts sunk into its rails),
                // then every wheelset displaced laterally
                let x = vehicle::centred_state(&model, &parts, speed.speed(0.0));
                let mut sys = MbsSystem::new(model, JacobianMode::Dense);
                sys.model_mut()
                    .init_modes(0.0, &x)
                    .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
                let mut x = crate::simulation::at_rest(&mut sys, &parts, x)?;
                let model = sys.into_model();
                let y0 = 0.5 * parts.flange_clearance.unwrap_or(0.01);
                for &w in &parts.wheelsets {
                    if let Some(i) = model.q_index(w, dycurv_multibody::Dir::Y) {
                        x[i] = y0;
                    }
                }
                (model, x)
            }
        };
        let options = time_domain_options(t_end, 1e-5, NONLINEAR_OUTPUT_INTERVAL, None);
        let (sys, r) = cvode_run(model, &x0, options, "initial modes")?;
        let names = sys.model().state_names().to_vec();
        Ok::<_, CliError>((r, iy, names))
    };
    // amplitude (half peak-to-peak) of component iy per window of AMPLITUDE_WINDOW; a final
    // partial window is dropped
    let windows = |r: &dycurv_solvers::SimResult, iy: usize| -> Vec<(f64, f64)> {
        let (t, y) = (r.trajectory.times(), r.trajectory.component(iy));
        let t_last = t.last().copied().unwrap_or(0.0);
        let mut out = Vec::new();
        let mut k = 0;
        let mut w0 = 0.0;
        while w0 + AMPLITUDE_WINDOW <= t_last + 1e-9 {
            let w1 = w0 + AMPLITUDE_WINDOW;
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            while k < t.len() && t[k] < w1 {
                lo = lo.min(y[k]);
                hi = hi.max(y[k]);
                k += 1;
            }
            if hi >= lo {
                out.push((0.5 * (w0 + w1), 0.5 * (hi - lo)));
            }
            w0 = w1;
        }
        out
    };
    // the failure of a phase starting at `t0` of the run, at speed `speed(t)` (phase time)
    let failure = |r: &SimResult,
                   names: &[String],
                   phase: NonlinearPhase,
                   t0: f64,
                   speed: &SpeedProfile|
     -> Option<NonlinearFailure> {
        r.error.as_ref().map(|e| {
            let v = speed.speed(e.t);
            NonlinearFailure {
                phase,
                t: t0 + e.t,
                speed: v,
                mode: e.mode.clone(),
                state: names.iter().cloned().zip(e.state.iter().copied()).collect(),
                error: CliError::Solver {
                    context: format!(
                        "nonlinear critical-speed run at {v:.2} m/s: {} at t = {:.6} s",
                        r.solver, e.t
                    ),
                    source: Box::new(e.clone()),
                },
            }
        })
    };
    let mut history: Vec<(f64, f64, f64)> = Vec::new();
    // constant-speed phase
    let speed1 = SpeedProfile::Constant(start_speed);
    let (r1, iy, names) = run(speed1.clone(), START_STATION, None, LIMIT_CYCLE_BUILD_TIME)?;
    let build = windows(&r1, iy);
    let limit_cycle_amplitude = build.last().map(|w| w.1).unwrap_or(0.0);
    for (&t, &y) in r1
        .trajectory
        .times()
        .iter()
        .zip(&r1.trajectory.component(iy))
    {
        history.push((t, start_speed, y));
    }
    let mut outcome = NonlinearOutcome {
        run: NonlinearRun {
            start_speed,
            deceleration,
            limit_cycle_amplitude,
            envelope: Vec::new(),
            critical_speed: None,
            events: r1.events.len(),
        },
        history,
        failure: failure(&r1, &names, NonlinearPhase::LimitCycle, 0.0, &speed1),
    };
    if outcome.failure.is_some() {
        return Ok(outcome);
    }
    // decelerating phase, continuing from the final state further along the track
    let s1 = START_STATION + start_speed * LIMIT_CYCLE_BUILD_TIME;
    let t2 = (start_speed - end_speed) / deceleration;
    let speed2 = SpeedProfile::Linear {
        v0: start_speed,
        accel: -deceleration,
    };
    let (r2, iy2, names2) = run(speed2.clone(), s1, Some(r1.final_state.clone()), t2)?;
    // its first sample is the constant-speed phase's last
    for (&t, &y) in r2
        .trajectory
        .times()
        .iter()
        .zip(&r2.trajectory.component(iy2))
        .skip(1)
    {
        outcome
            .history
            .push((LIMIT_CYCLE_BUILD_TIME + t, speed2.speed(t), y));
    }
    let envelope: Vec<(f64, f64)> = windows(&r2, iy2)
        .into_iter()
        .map(|(t, a)| (start_speed - deceleration * t, a))
        .collect();
    let threshold = DIED_OUT_FRACTION * limit_cycle_amplitude;
    let formed = limit_cycle_amplitude > 1e-5;
    outcome.run.critical_speed = if formed {
        envelope
            .iter()
            .find(|(_, a)| *a < threshold)
            .map(|(v, _)| *v)
    } else {
        None
    };
    outcome.run.envelope = envelope;
    outcome.run.events += r2.events.len();
    outcome.failure = failure(
        &r2,
        &names2,
        NonlinearPhase::Deceleration,
        LIMIT_CYCLE_BUILD_TIME,
        &speed2,
    );
    Ok(outcome)
}

/// The deceleration (m/s^2) of `--nonlinear`, from `--deceleration` (default
/// [`NONLINEAR_DECELERATION`]), checked with the speeds (m/s, sorted) it runs between: a
/// positive acceleration, and two different speeds (the limit cycle is built at the highest,
/// the run decelerates to the lowest).
pub(super) fn nonlinear_arguments(
    args: &StabilityArgs,
    speeds: &[f64],
    units: UnitSystem,
) -> Result<f64, CliError> {
    let decel = match &args.deceleration {
        Some(m) => {
            let a = m.to_si(Quantity::Acceleration, units, "deceleration")?;
            if !(a.is_finite() && a > 0.0) {
                return Err(CliError::Usage(format!(
                    "--deceleration {m}: must be positive (the rate at which the nonlinear run \
                     slows down, in {} unless suffixed)",
                    units.label(Quantity::Acceleration)
                )));
            }
            a
        }
        None => NONLINEAR_DECELERATION,
    };
    match (speeds.first(), speeds.last()) {
        (Some(lo), Some(hi)) if hi > lo => {
            // the run's length: the limit cycle, then the deceleration between the speeds
            let duration = LIMIT_CYCLE_BUILD_TIME + (hi - lo) / decel;
            let how = format!(
                "{LIMIT_CYCLE_BUILD_TIME} s of limit cycle, then {:.4} to {:.4} m/s at {decel:.4e} \
                m/s^2",
                lo, hi
            );
            crate::limits::check(
                crate::limits::MAX_DURATION,
                duration,
                "--deceleration",
                &how,
            )?;
            crate::limits::check(
                crate::limits::MAX_SAMPLES,
                duration / NONLINEAR_OUTPUT_INTERVAL,
                "--deceleration",
                &format!("{how}, sampled every {NONLINEAR_OUTPUT_INTERVAL} s"),
            )?;
            Ok(decel)
        }
        _ => Err(CliError::Usage(format!(
            "--nonlinear needs two different speeds in --speeds (the limit cycle is built at the \
             highest and the run decelerates to the lowest); got {}",
            args.speeds
                .iter()
                .map(|m| m.to_string())
                .collect::<Vec<_>>()
                .join(",")
        ))),
    }
}

/// Most points of the time-history panel of `nonlinear.png`: the history is reduced to the
/// lowest and highest sample of each of `MAX_PLOT_POINTS / 2` equal buckets (which keeps the
/// oscillation's envelope; the CSV has every sample).
const MAX_PLOT_POINTS: usize = 4000;

/// `(x, y)` points reduced to at most about [`MAX_PLOT_POINTS`]: each bucket's lowest and
/// highest `y`, in order of `x`.
fn min_max_points(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let buckets = MAX_PLOT_POINTS / 2;
    if points.len() <= MAX_PLOT_POINTS {
        return points.to_vec();
    }
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets);
    for chunk in points.chunks(size) {
        let lo = chunk.iter().min_by(|a, b| a.1.total_cmp(&b.1));
        let hi = chunk.iter().max_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some(&lo), Some(&hi)) = (lo, hi) {
            if lo.0 <= hi.0 {
                out.extend([lo, hi]);
            } else {
                out.extend([hi, lo]);
            }
        }
    }
    out
}

/// Writes what the nonlinear run produced (all of it, or up to its failure):
/// `nonlinear_history.csv` (the leading wheelset's lateral displacement at every sample),
/// `nonlinear.csv` (the decelerating phase's amplitude per window; not written when the run
/// failed before it started), `nonlinear.json` (the result, or the failure's phase, time,
/// speed, mode and state) and the `nonlinear` plot. `end_speed` is the lowest listed speed,
/// `v_crit` the linear critical speed (m/s).
pub(super) fn write_nonlinear(
    dir: &mut RunDir,
    units: UnitSystem,
    end_speed: f64,
    outcome: &NonlinearOutcome,
    v_crit: Option<f64>,
) -> Result<(), CliError> {
    let nl = &outcome.run;
    let vu = units.unit(Quantity::VehicleSpeed);
    let su = units.unit(Quantity::SmallLength);
    let failure = outcome.failure.as_ref();
    let mut th = TimeHistory::new(vec![
        Column::new("time", "s"),
        Column::scaled("speed", vu.label, vu.factor_to_si),
        Column::scaled("ws1_lateral", su.label, su.factor_to_si),
    ])?;
    for &(t, v, y) in &outcome.history {
        th.push_row(&[t, v, y])?;
    }
    dir.write_csv(
        "nonlinear_history.csv",
        if failure.is_some() {
            "nonlinear run: leading wheelset's lateral displacement at every output sample, up to the solver failure"
        } else {
            "nonlinear run: leading wheelset's lateral displacement at every output sample"
        },
        &th,
    )?;
    let decelerated = failure.is_none_or(|f| f.phase == NonlinearPhase::Deceleration);
    if decelerated {
        let mut th = TimeHistory::new(vec![
            Column::scaled("speed", vu.label, vu.factor_to_si),
            Column::scaled("ws1_amplitude", su.label, su.factor_to_si),
        ])?;
        for (v, a) in &nl.envelope {
            th.push_row(&[*v, *a])?;
        }
        dir.write_csv(
            "nonlinear.csv",
            if failure.is_some() {
                "decelerating run: leading wheelset's hunting amplitude (half peak-to-peak) per window, up to the solver failure"
            } else {
                "decelerating run: leading wheelset's hunting amplitude (half peak-to-peak) per window"
            },
            &th,
        )?;
    }
    let doc = json!({
        "units": units.name(),
        "speed_unit": vu.label,
        "rule": format!(
            "limit cycle built for {LIMIT_CYCLE_BUILD_TIME} s at the start speed from every wheelset displaced by half the flange clearance, \
             then constant deceleration; critical speed where the leading wheelset's amplitude over {AMPLITUDE_WINDOW} s windows \
             falls below {DIED_OUT_FRACTION} of the limit cycle's; centre-plate friction as in the model file"
        ),
        "completed": failure.is_none(),
        "start_speed": nl.start_speed / vu.factor_to_si,
        "end_speed": end_speed / vu.factor_to_si,
        "deceleration_m_per_s2": nl.deceleration,
        "limit_cycle_amplitude_m": nl.limit_cycle_amplitude,
        "critical_speed": nl.critical_speed.map(|v| v / vu.factor_to_si),
        "critical_speed_m_per_s": nl.critical_speed,
        "contact_events": nl.events,
        // where the solver stopped: phase, time from the start of the run, speed, mode and
        // the offending state by name (SI)
        "failure": failure.map(|f| json!({
            "phase": f.phase.name(),
            "t": f.t,
            "speed": f.speed / vu.factor_to_si,
            "speed_m_per_s": f.speed,
            "mode": f.mode,
            "error": f.error.to_string(),
            "state_si": f.state.iter().map(|(n, v)| (n.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        })),
    });
    dir.write_json(
        "nonlinear.json",
        if failure.is_some() {
            "nonlinear critical-speed run: what it measured up to the solver failure, and the failure"
        } else {
            "nonlinear critical-speed run: limit cycle, deceleration and the nonlinear critical speed"
        },
        &doc,
    )?;
    // plot: amplitude against speed (when the deceleration gave any window) and the
    // leading wheelset's displacement against time
    let mut fig = Figure::new(if failure.is_some() {
        "Nonlinear critical speed (run stopped by a solver failure)"
    } else {
        "Nonlinear critical speed"
    });
    fig.shared_x = false;
    if !nl.envelope.is_empty() {
        let pts: Vec<(f64, f64)> = nl
            .envelope
            .iter()
            .map(|(v, a)| (v / vu.factor_to_si, a / su.factor_to_si))
            .collect();
        let mut panel = Panel::new(
            "Decelerating run from a hunting limit cycle",
            format!("speed [{}]", vu.label),
            format!("leading wheelset amplitude [{}]", su.label),
        )
        .series("amplitude", pts);
        if let Some(v) = nl.critical_speed {
            panel = panel.marker(v / vu.factor_to_si, "nonlinear critical speed");
        }
        if let Some(v) = v_crit {
            panel = panel.marker(v / vu.factor_to_si, "linear critical speed");
        }
        fig = fig.panel(panel);
    }
    let pts: Vec<(f64, f64)> = outcome
        .history
        .iter()
        .map(|&(t, _, y)| (t, y / su.factor_to_si))
        .collect();
    let mut panel = Panel::new(
        "Leading wheelset lateral displacement",
        "time [s]",
        format!("lateral [{}]", su.label),
    )
    .series("ws1", min_max_points(&pts))
    .marker(LIMIT_CYCLE_BUILD_TIME, "deceleration starts");
    if let Some(f) = failure {
        panel = panel.marker(f.t, "solver failure");
    }
    fig = fig.panel(panel);
    dir.write_figure(
        "nonlinear",
        "nonlinear run: hunting amplitude against speed in the deceleration, and the leading wheelset's displacement against time",
        &fig,
    )?;
    Ok(())
}

/// Prints the nonlinear run's result (or, after a failure, what it measured and where it
/// stopped).
pub(super) fn print_nonlinear(units: UnitSystem, outcome: &NonlinearOutcome) {
    let nl = &outcome.run;
    let vu = units.unit(Quantity::VehicleSpeed);
    let su = units.unit(Quantity::SmallLength);
    let what = match &outcome.failure {
        Some(f) if f.phase == NonlinearPhase::LimitCycle => {
            "amplitude over the last complete window before the failure"
        }
        _ => "limit-cycle amplitude",
    };
    println!(
        "nonlinear run: {what} {:.3} {} at {:.1} {}, {} contact events",
        nl.limit_cycle_amplitude / su.factor_to_si,
        su.label,
        nl.start_speed / vu.factor_to_si,
        vu.label,
        nl.events
    );
    if let Some(f) = &outcome.failure {
        println!(
            "nonlinear run stopped in its {} phase at t = {:.3} s ({:.1} {}): {}",
            f.phase.name(),
            f.t,
            f.speed / vu.factor_to_si,
            vu.label,
            f.error
        );
        return;
    }
    match (nl.critical_speed, nl.limit_cycle_amplitude > 1e-5) {
        (Some(v), _) => println!(
            "nonlinear critical speed: {:.2} {} ({:.3} m/s; deceleration {} m/s^2)",
            v / vu.factor_to_si,
            vu.label,
            v,
            nl.deceleration
        ),
        (None, false) => println!(
            "nonlinear critical speed: no limit cycle formed at the start speed (the car is stable there)"
        ),
        (None, true) => println!(
            "nonlinear critical speed: the limit cycle persisted down to the lowest listed speed"
        ),
    }
}
