//! `dycurv compare`: one scenario with every solver, against a reference solution, and the
//! stiffness report of the linearised car along the run.
//!
//! # Methods
//! - **reference**: CVODE BDF with located events at `--reference-rtol` (default 1e-9).
//! - **RK4 report**: the 1983 DYCURV scheme, classical RK4 at 0.75 ms without flange contact
//!   and 0.5 ms with it ([`StepSchedule::ByModeClass`] `[7.5e-4, 5e-4]`).
//! - **RK4 largest stable**: fixed-step RK4 at the largest step found stable by
//!   [`find_largest_stable_rk4_step`].
//! - **CVODE-BDF**, **CVODE-Adams**, **IDA**: the variable-step solvers at the scenario's
//!   `rtol`, with events located. All three go through [`super::simulate`]
//!   (CVODE-Adams as [`SolverChoice::CvodeAdams`]).
//!
//! # Columns of `compare.csv`
//! - `steps`: internal steps; `fevals`: right-hand-side (or residual) evaluations, those
//!   spent on difference-quotient Jacobians included (the larger of the solver's count and
//!   the model's own count, as in `summary.json`); `jevals`: Jacobian evaluations; `events`:
//!   transitions applied; `wall_s`: the solver's wall time (integration only, not the output
//!   re-evaluation).
//! - `peak_force_error`: `|P - P_ref| / |P_ref|`, `P` the largest lateral force of the
//!   flanging (leading outer) wheel on the rail over the output samples.
//! - `rms_force_error`: the RMS over time (trapezoidal in the method's output samples) of
//!   `F(t) - F_ref(t)`, the reference force history interpolated **linearly** at the method's
//!   sample times (both are sampled on the scenario's output grid, so the interpolation is
//!   exact at grid points; each adds finer samples after its own events), divided by `|P_ref|`
//!   (relative to the reference's peak, not to the local value).
//! - A run that did not reach the end time has its error cells left empty.
//!
//! # Stability of fixed-step RK4
//! A fixed step `h` is **stable** when the RK4 run on the whole scenario reaches the end time
//! (no solver error; a non-finite state or right-hand side is such an error) **and** its peak
//! flanging force is within [`STABLE_PEAK_TOLERANCE`] (1 %) of the reference. Above the
//! linear stability limit the stiffest mode grows by `|R(h lambda)| > 1` per step, thousands
//! of times per run, so in practice the accuracy clause only separates a run that diverges
//! late or settles on a wrong branch; the verdict of each trial names which clause failed.
//! The search assumes stability is monotone in `h` (stable below some `h*`, unstable above):
//! from [`RK4_START_STEP`] the step is multiplied by 1.5 until a trial fails (or divided by
//! 1.5 until one passes), then the bracket is bisected geometrically until
//! `h_fail / h_stable <= ` [`BISECTION_RATIO`].
//!
//! # Stiffness report
//! The car (built as for RK4: centre-plate friction kinks not located) is linearised by
//! forward differences ([`linearise`]) at the reference run's states on a uniform grid of
//! [`STIFFNESS_INSTANTS`] instants, plus the instant of the peak flanging force; the contact
//! modes at each instant are chosen from the state (`init_modes`), and an instant counts as
//! [`TWO_POINT`] when some wheel is in two-point contact (the 1983 scheme's flange step
//! class), else [`SINGLE_POINT`]. A truck-yaw mode is "in the friction band" when the
//! mode is faster than half the band's rate `k_o / I_t` (band slope over truck yaw
//! inertia; outside the band the plate torque is constant and no truck-yaw mode comes near
//! that rate). Each eigenvalue is given
//! the mode of the state group holding the largest share of its eigenvector's squared norm
//! (groups: wheelset spin, rail lateral, wheelset lateral, wheelset yaw, truck lateral,
//! truck yaw, carbody lateral/yaw/roll; position and rate of one coordinate form one group).
//! The shares mix units (m, rad, m/s, rad/s in SI), so the label is a guide, not a modal
//! energy. The step bound of a decaying eigenvalue is `r(arg lambda) / |lambda|`, with
//! `r(theta)` the distance from the origin to the boundary of the RK4 stability region along
//! the ray at angle `theta` ([`rk4_stability_radius`]); the bound of an instant is the
//! smallest over its decaying eigenvalues (eigenvalues with `Re >= 0` give no step bound:
//! a growing or neutral mode is not a step-size matter). The *divergence bound*
//! ([`divergence_bound`]) leaves out the friction-band truck-yaw modes: their torque is
//! bounded by `T_o`, so past their bound RK4 chatters across the band (a bounded error in the
//! centre-plate torque, hence in the curving forces) instead of diverging. The report lists
//! the smallest bound of both kinds along the run next to the observed failing step.

use super::{input_err, scenario, simulate, RunData};
use crate::commands::{CompareArgs, SolverChoice};
use crate::error::CliError;
use crate::output::{Figure, OutputError, Panel, RunDir};
use dycurv_multibody::linear::linearise;
use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_multibody::{JacobianMode, MbsSystem, Path as _};
use dycurv_rail::track::{Section, Track};

use dycurv_solvers::{SimResult, StepSchedule};
use serde::Serialize;
use serde_json::json;
use std::path::Path;
use std::sync::Arc;

/// Step sizes of the 1983 DYCURV RK4 scheme (s): without flange contact, with it.
pub const RK4_REPORT_STEPS: [f64; 2] = [7.5e-4, 5e-4];
/// Largest relative peak-force error of a fixed-step RK4 run still counted as stable.
pub const STABLE_PEAK_TOLERANCE: f64 = 0.01;
/// First step tried by the stable-step search (s).
pub const RK4_START_STEP: f64 = 5e-4;
/// The search stops when the failing and the stable step differ by at most this ratio.
pub const BISECTION_RATIO: f64 = 1.02;
/// Factor by which the search widens its bracket.
const EXPAND: f64 = 1.5;
/// Bounds of the search (s): below the smallest the car is not expected to be unstable,
/// above the largest the run has too few steps to mean anything.
const RK4_STEP_RANGE: (f64, f64) = (1e-6, 0.05);
/// Contact label of an instant with some wheel in two-point contact.
pub const TWO_POINT: &str = "two-point (flange)";
/// Contact label of an instant with every wheel in single-point contact.
pub const SINGLE_POINT: &str = "single-point";
/// Fraction of the smallest eigenvalue bound along the run at which one more fixed-step RK4
/// run is made (the `RK4 fixed ... x eigenvalue bound` row): RK4 inside the linear stability
/// region of every mode.
pub const BOUND_FRACTION: f64 = 0.9;
/// Number of uniformly spaced linearisation instants of the stiffness report.
pub const STIFFNESS_INSTANTS: usize = 37;
/// Eigenvalues (largest magnitude first) listed per instant in `stiffness.csv`.
pub const LISTED_EIGENVALUES: usize = 8;
/// Real-axis limit of the RK4 stability region, `|h lambda| <= 2.785` (root of
/// `R(-x) = -1`), for reference.
pub const RK4_REAL_AXIS_LIMIT: f64 = 2.785_293_563_405_282;

// ---------------------------------------------------------------------------------------
// RK4 stability region
// ---------------------------------------------------------------------------------------

/// `|R(z)|` of classical RK4, `R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`, at `z = re + i im`.
pub fn rk4_amplification(re: f64, im: f64) -> f64 {
    // Horner in complex arithmetic: R = 1 + z(1 + z/2(1 + z/3(1 + z/4)))
    let mul = |(a, b): (f64, f64), (c, d): (f64, f64)| (a * c - b * d, a * d + b * c);
    let mut p = (1.0, 0.0);
    for k in [4.0, 3.0, 2.0, 1.0] {
        let zp = mul((re / k, im / k), p);
        p = (1.0 + zp.0, zp.1);
    }
    p.0.hypot(p.1)
}

/// Distance `r(theta)` from the origin to the boundary of the RK4 stability region
/// `|R(z)| <= 1` along the ray `z = r e^{i theta}`: the first `r > 0` where `|R|` rises
/// through 1. `None` for rays into the open right half-plane (`cos theta > 0`, where
/// `|R| > 1` next to the origin) or a non-finite angle.
///
/// Computed, not tabulated: `g(r) = |R(r e^{i theta})|^2 - 1` is scanned from `r = 1e-3` in
/// steps of 1e-3 for the first sign change to `>= 0` (the region lies within `|z| < 3.2`), and
/// the root is then bisected to round-off. On the negative real axis this gives 2.7853; on
/// the imaginary axis `g(y) = y^8/576 - y^6/72`, whose root is `2 sqrt 2 = 2.8284`.
pub fn rk4_stability_radius(theta: f64) -> Option<f64> {
    if !theta.is_finite() {
        return None;
    }
    let (c, s) = (theta.cos(), theta.sin());
    // a ray within round-off of the imaginary axis counts as the axis itself
    if c > 1e-12 {
        return None;
    }
    let c = c.min(0.0);
    // g(r) = |R(r w)|^2 - 1 = sum over (j, k) != (0, 0), j, k <= 4, of
    // r^(j+k) Re(w^(j-k)) / (j! k!), w = e^(i theta): the constant 1 cancels exactly, so g
    // keeps its sign next to the origin (where |R|^2 - 1 evaluated directly is round-off).
    let mut re_pow = [1.0; 5]; // Re(w^n), n = 0..4
    let (mut pr, mut pi) = (1.0, 0.0);
    for v in re_pow.iter_mut().skip(1) {
        (pr, pi) = (pr * c - pi * s, pr * s + pi * c);
        *v = pr;
    }
    let fact = [1.0, 1.0, 2.0, 6.0, 24.0];
    let mut coef = [0.0; 9];
    for j in 0..5usize {
        for k in 0..5usize {
            if j + k > 0 {
                coef[j + k] += re_pow[j.abs_diff(k)] / (fact[j] * fact[k]);
            }
        }
    }
    let g = |r: f64| coef.iter().rev().fold(0.0, |acc, &cm| acc * r + cm);
    let dr = 1e-3;
    let mut lo = dr;
    if g(lo) >= 0.0 {
        return None;
    }
    let mut hi = None;
    let mut r = lo;
    while r < 5.0 {
        let next = r + dr;
        if g(next) >= 0.0 {
            lo = r;
            hi = Some(next);
            break;
        }
        r = next;
    }
    let mut hi = hi?;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) >= 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Largest RK4 step (s) for which `h lambda` stays in the stability region along the ray
/// of `lambda = re + i im` (1/s): `r(arg lambda) / |lambda|`. `None` for `Re lambda > 0`
/// (growing mode), `lambda = 0`, or non-finite input.
pub fn rk4_step_bound(re: f64, im: f64) -> Option<f64> {
    let mag = re.hypot(im);
    if !(mag.is_finite() && mag > 0.0) || re > 0.0 {
        return None;
    }
    rk4_stability_radius(im.atan2(re)).map(|r| r / mag)
}

// ---------------------------------------------------------------------------------------
// Flanging force histories and their errors
// ---------------------------------------------------------------------------------------

/// The lateral force of the flanging (leading outer) wheel on its rail, per output sample.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceHistory {
    /// Sample times (s), non-decreasing.
    pub times: Vec<f64>,
    /// Force (N), positive outward.
    pub force: Vec<f64>,
    /// Whether the run reached its end time.
    pub completed: bool,
}

impl ForceHistory {
    /// Largest force and its time; `None` without samples.
    pub fn peak(&self) -> Option<(f64, f64)> {
        self.times
            .iter()
            .zip(&self.force)
            .fold(None, |acc: Option<(f64, f64)>, (&t, &f)| match acc {
                Some((p, _)) if p >= f => acc,
                _ => Some((f, t)),
            })
    }

    /// The force at `t` by linear interpolation between the bracketing samples (at a
    /// repeated sample time, e.g. an event, the later sample); `None` outside the sampled
    /// interval.
    pub fn at(&self, t: f64) -> Option<f64> {
        let n = self.times.len();
        if n == 0 || !(t >= self.times[0] && t <= self.times[n - 1]) {
            return None;
        }
        let i = self.times.partition_point(|&x| x <= t);
        if i == 0 {
            return Some(self.force[0]);
        }
        if i >= n {
            return Some(self.force[n - 1]);
        }
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        let (f0, f1) = (self.force[i - 1], self.force[i]);
        if t1 <= t0 {
            return Some(f1);
        }
        Some(f0 + (f1 - f0) * (t - t0) / (t1 - t0))
    }

    /// Relative peak error against `reference` (see the module documentation); `None` when
    /// this run did not complete or either history is empty or the reference peak is zero.
    pub fn peak_error(&self, reference: &ForceHistory) -> Option<f64> {
        if !self.completed {
            return None;
        }
        let (p, _) = self.peak()?;
        let (r, _) = reference.peak()?;
        (r != 0.0).then(|| (p - r).abs() / r.abs())
    }

    /// RMS of the difference to `reference` over this run's samples inside the reference's
    /// interval, relative to the reference's peak (see the module documentation); `None` when
    /// this run did not complete or no sample can be compared. The mean is over time
    /// (trapezoidal in this run's samples, which are denser after events), so that the finer
    /// sampling after contact changes does not weigh those moments more.
    pub fn rms_error(&self, reference: &ForceHistory) -> Option<f64> {
        if !self.completed {
            return None;
        }
        let (r, _) = reference.peak()?;
        if r == 0.0 {
            return None;
        }
        let (times, sq): (Vec<f64>, Vec<f64>) = self
            .times
            .iter()
            .zip(&self.force)
            .filter_map(|(&t, &f)| reference.at(t).map(|fr| (t, (f - fr) * (f - fr))))
            .unzip();
        if sq.is_empty() {
            return None;
        }
        let mean = super::time_mean(&times, &sq)
            .unwrap_or_else(|| sq.iter().sum::<f64>() / sq.len() as f64);
        Some(mean.sqrt() / r.abs())
    }
}

/// Name of the flanging wheel's lateral force channel: `ws1.contact.<outer side>.lateral_force`,
/// the outer side taken from the curvature at the end of the track (as in the run summary).
fn flanging_channel(track: &Track) -> String {
    let k = track.curvature(track.length() - 1e-6);
    let side = if k > 0.0 { "right" } else { "left" };
    format!("ws1.contact.{side}.lateral_force")
}

/// The flanging-wheel force history of a finished (or failed) run.
pub fn flanging_force(run: &RunData) -> Result<ForceHistory, CliError> {
    let name = flanging_channel(&run.track);
    let ch = run
        .channel(&name)
        .ok_or_else(|| CliError::Internal(format!("missing output channel {name}")))?;
    Ok(ForceHistory {
        times: run.times.clone(),
        force: run.channels.iter().map(|c| c[ch]).collect(),
        completed: run.result.error.is_none() && run.times.len() == run.result.trajectory.len(),
    })
}

// ---------------------------------------------------------------------------------------
// Method runs
// ---------------------------------------------------------------------------------------

/// One row of the comparison.
#[derive(Debug, Clone, Serialize)]
pub struct MethodRow {
    /// Method name.
    pub method: String,
    /// Internal steps.
    pub steps: u64,
    /// Right-hand-side/residual evaluations, Jacobian evaluations included.
    pub fevals: u64,
    /// Jacobian evaluations.
    pub jevals: u64,
    /// Transitions applied.
    pub events: u64,
    /// Solver wall time (s).
    pub wall_s: f64,
    /// Relative peak flanging-force error; `None` if the run did not complete.
    pub peak_force_error: Option<f64>,
    /// RMS force-history error relative to the reference peak; `None` if the run did not
    /// complete.
    pub rms_force_error: Option<f64>,
    /// Peak flanging force (N).
    pub peak_force: Option<f64>,
    /// Time of the peak (s).
    pub t_peak: Option<f64>,
    /// Whether the run reached the end time.
    pub completed: bool,
    /// The solver's error, if it stopped early.
    pub error: Option<String>,
}

fn row_of(
    method: String,
    result: &SimResult,
    model_evals: u64,
    hist: &ForceHistory,
    reference: Option<&ForceHistory>,
) -> MethodRow {
    let st = &result.stats;
    let (peak_force_error, rms_force_error) = match reference {
        Some(r) => (hist.peak_error(r), hist.rms_error(r)),
        None => (Some(0.0), Some(0.0)),
    };
    let peak = hist.peak();
    MethodRow {
        method,
        steps: st.steps,
        fevals: st.rhs_evals.max(model_evals),
        jevals: st.jacobian_evals,
        events: st.events,
        wall_s: st.wall_time.as_secs_f64(),
        peak_force_error,
        rms_force_error,
        peak_force: peak.map(|p| p.0),
        t_peak: peak.map(|p| p.1),
        completed: hist.completed,
        error: result.error.as_ref().map(|e| e.to_string()),
    }
}

/// A run's row and force history.
struct MethodRun {
    row: MethodRow,
    hist: ForceHistory,
}

fn run_simulate(
    name: String,
    vehicle_path: &Path,
    scn: &scenario::Scenario,
    solver: SolverChoice,
    schedule: Option<StepSchedule>,
    rtol: Option<f64>,
    reference: Option<&ForceHistory>,
) -> Result<(MethodRun, RunData), CliError> {
    let run = simulate(vehicle_path, scn.clone(), solver, schedule, rtol, None)?;
    let hist = flanging_force(&run)?;
    let row = row_of(name, &run.result, run.model_evals, &hist, reference);
    Ok((MethodRun { row, hist }, run))
}

/// The car of `vehicle_path` on the scenario's track, as [`super::simulate`] builds it:
/// the system (dense difference-quotient Jacobian), its initial state and modes set, and the
/// track.
fn build_system(
    vehicle_path: &Path,
    scn: &scenario::Scenario,
    locate_friction_kinks: bool,
) -> Result<(MbsSystem, Vec<StateGroup>, Arc<Track>), CliError> {
    let super::BuiltVehicle {
        mut model,
        parts,
        track,
        ..
    } = super::build_vehicle(vehicle_path, scn, locate_friction_kinks)?;
    let x0 = super::start_state(&mut model, &parts, scn.speed)?;
    let groups = state_groups(&model, &parts);
    let mut sys = MbsSystem::new(model, JacobianMode::Dense);
    sys.model_mut()
        .init_modes(0.0, &x0)
        .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
    Ok((sys, groups, track))
}

// ---------------------------------------------------------------------------------------
// Largest stable RK4 step
// ---------------------------------------------------------------------------------------

/// One trial of the stable-step search.
#[derive(Debug, Clone, Serialize)]
pub struct Rk4Trial {
    /// Step (s).
    pub h: f64,
    /// Whether the run reached the end time.
    pub completed: bool,
    /// Relative peak-force error (completed runs).
    pub peak_force_error: Option<f64>,
    /// Verdict: stable by the module's definition.
    pub stable: bool,
    /// Why (`"stable"`, `"solver stopped at t = ...: ..."`, `"peak force off by ..."`).
    pub verdict: String,
}

/// Result of the stable-step search.
#[derive(Debug, Clone, Serialize)]
pub struct Rk4Search {
    /// Largest step found stable (s).
    pub h_stable: f64,
    /// Smallest step found unstable (s): the observed failing step.
    pub h_fail: f64,
    /// Every trial, in order.
    pub trials: Vec<Rk4Trial>,
}

/// Find the largest fixed RK4 step that is stable on the scenario (definition and search in
/// the module documentation). Returns the search record and the run at `h_stable`.
fn search_rk4(
    vehicle_path: &Path,
    scn: &scenario::Scenario,
    reference: &ForceHistory,
) -> Result<(Rk4Search, MethodRun), CliError> {
    let mut trials = Vec::new();
    let mut best: Option<MethodRun> = None;
    let mut try_h = |h: f64, best: &mut Option<MethodRun>| -> Result<bool, CliError> {
        let (mr, run) = run_simulate(
            format!("RK4 fixed {:.4} ms (largest stable)", h * 1e3),
            vehicle_path,
            scn,
            SolverChoice::Rk4,
            Some(StepSchedule::Fixed(h)),
            None,
            Some(reference),
        )?;
        let err = mr.hist.peak_error(reference);
        let (stable, verdict) = match (&run.result.error, err) {
            (Some(e), _) => (
                false,
                format!("solver stopped at t = {:.4} s: {e}", run.result.t_final),
            ),
            (None, None) => (false, "no comparable samples".to_string()),
            (None, Some(e)) if e > STABLE_PEAK_TOLERANCE => (
                false,
                format!(
                    "peak force off by {:.3} % (> {:.1} %)",
                    100.0 * e,
                    100.0 * STABLE_PEAK_TOLERANCE
                ),
            ),
            (None, Some(_)) => (true, "stable".to_string()),
        };
        eprintln!("  RK4 h = {:.5} ms: {verdict}", h * 1e3);
        trials.push(Rk4Trial {
            h,
            completed: run.result.error.is_none(),
            peak_force_error: err,
            stable,
            verdict,
        });
        if stable && best.as_ref().is_none_or(|b| b.row.steps > mr.row.steps) {
            *best = Some(mr);
        }
        Ok(stable)
    };
    let (mut lo, mut hi);
    if try_h(RK4_START_STEP, &mut best)? {
        lo = RK4_START_STEP;
        hi = lo * EXPAND;
        while try_h(hi, &mut best)? {
            lo = hi;
            hi *= EXPAND;
            if hi > RK4_STEP_RANGE.1 {
                return Err(CliError::Internal(format!(
                    "fixed-step RK4 stays stable up to {} s; no failing step found",
                    RK4_STEP_RANGE.1
                )));
            }
        }
    } else {
        hi = RK4_START_STEP;
        lo = hi / EXPAND;
        while !try_h(lo, &mut best)? {
            hi = lo;
            lo /= EXPAND;
            if lo < RK4_STEP_RANGE.0 {
                return Err(CliError::Internal(format!(
                    "fixed-step RK4 is unstable down to {} s",
                    RK4_STEP_RANGE.0
                )));
            }
        }
    }
    while hi / lo > BISECTION_RATIO {
        let mid = (lo * hi).sqrt();
        if try_h(mid, &mut best)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let best = best.ok_or_else(|| CliError::Internal("no stable RK4 run kept".into()))?;
    Ok((
        Rk4Search {
            h_stable: lo,
            h_fail: hi,
            trials,
        },
        best,
    ))
}

/// Largest stable fixed RK4 step on a scenario (see the module documentation), with its
/// search record: runs the reference (CVODE BDF at `reference_rtol`) first.
pub fn find_largest_stable_rk4_step(
    vehicle_path: &Path,
    scn: &scenario::Scenario,
    reference_rtol: f64,
) -> Result<Rk4Search, CliError> {
    let (reference, _) = run_reference(vehicle_path, scn, reference_rtol)?;
    Ok(search_rk4(vehicle_path, scn, &reference.hist)?.0)
}

/// Checks a reference relative tolerance: finite and in (0, 1) (a relative tolerance of 1 or
/// more asks for no correct digit). `dycurv compare` checks it before its output folder exists.
pub fn check_reference_rtol(rtol: f64) -> Result<(), CliError> {
    if rtol.is_finite() && rtol > 0.0 && rtol < 1.0 {
        Ok(())
    } else {
        Err(CliError::Usage(format!(
            "--reference-rtol {rtol:?}: a relative tolerance must be a number in (0, 1), e.g. 1e-9"
        )))
    }
}

fn run_reference(
    vehicle_path: &Path,
    scn: &scenario::Scenario,
    rtol: f64,
) -> Result<(MethodRun, RunData), CliError> {
    check_reference_rtol(rtol)?;
    let (mr, run) = run_simulate(
        format!("reference CVODE-BDF rtol {rtol:e}"),
        vehicle_path,
        scn,
        SolverChoice::Cvode,
        None,
        Some(rtol),
        None,
    )?;
    if let Some(e) = &run.result.error {
        return Err(CliError::Solver {
            context: format!("reference run at t = {:.6} s", e.t),
            source: Box::new(e.clone()),
        });
    }
    Ok((mr, run))
}

// ---------------------------------------------------------------------------------------
// Stiffness
// ---------------------------------------------------------------------------------------

/// A state's group: the kind of mode it belongs to and its body.
type StateGroup = (String, String);

/// The group (mode kind, body) of every ODE state, from the vehicle's typed parts: its
/// wheelsets, trucks (bogie frames) and carbody, the wheelsets' spins and the rails of their
/// contacts; any other state is its own group, named by the state.
fn state_groups(
    m: &dycurv_multibody::Model,
    parts: &dycurv_rail::vehicle::VehicleParts,
) -> Vec<StateGroup> {
    let names = m.state_names();
    let n = m.ode_len();
    let mut groups: Vec<StateGroup> = names[..n]
        .iter()
        .map(|s| {
            let base = s.strip_suffix("_dot").unwrap_or(s);
            (base.to_string(), base.to_string())
        })
        .collect();
    let role = |b: usize| -> Option<&'static str> {
        if parts.wheelsets.contains(&b) {
            Some("wheelset")
        } else if parts.trucks.contains(&b) {
            Some("truck")
        } else if parts.carbody == Some(b) {
            Some("carbody")
        } else {
            None
        }
    };
    for (b, body) in m.bodies().iter().enumerate() {
        let name = &body.def.name;
        for d in dycurv_multibody::Dir::ALL {
            let kind = match (role(b), d) {
                (Some(r), dycurv_multibody::Dir::Y) => format!("{r} lateral"),
                (Some(r), d) => format!("{r} {}", d.name()),
                (None, d) => format!("{name}.{}", d.name()),
            };
            for i in [m.q_index(b, d), m.u_index(b, d)].into_iter().flatten() {
                groups[i] = (kind.clone(), name.clone());
            }
        }
        if let Some(i) = m.spin_index(b) {
            groups[i] = ("wheelset spin".into(), name.clone());
        }
    }
    // the rails of each contact: its own states up to the next element's
    for (k, &ci) in parts.contacts.iter().enumerate() {
        let Some(start) = m.own_state_index(ci) else {
            continue;
        };
        let end = (ci + 1..m.n_constraints())
            .filter_map(|e| m.own_state_index(e))
            .next()
            .unwrap_or(n);
        for g in groups.iter_mut().take(end.min(n)).skip(start) {
            *g = ("rail lateral".into(), parts.wheelset_names[k].clone());
        }
    }
    groups
}

/// One eigenvalue of a linearisation with its mode label and RK4 bound.
#[derive(Debug, Clone, Serialize)]
pub struct EigenEntry {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
    /// `|lambda|` (1/s).
    pub magnitude: f64,
    /// Damped frequency (Hz).
    pub frequency_hz: f64,
    /// Mode kind (e.g. `wheelset spin`, `rail lateral`, `truck yaw (friction band)`).
    pub kind: String,
    /// Body of the dominant group (e.g. `ws1`).
    pub body: String,
    /// Share of the eigenvector's squared norm in that group.
    pub share: f64,
    /// RK4 step bound (s); `None` for `Re lambda >= 0`.
    pub rk4_bound_s: Option<f64>,
}

/// The linearisation at one instant.
#[derive(Debug, Clone, Serialize)]
pub struct StiffnessInstant {
    /// Time (s).
    pub t: f64,
    /// Distance of the leading wheelset from the track start (m).
    pub s_lead: f64,
    /// Track section of the leading wheelset (`tangent`, `spiral`, `curve`).
    pub section: String,
    /// [`TWO_POINT`] when some wheel is in two-point (tread and flange) contact, the
    /// model's flange step class of the 1983 scheme; else [`SINGLE_POINT`] (on the tread, or
    /// on the flange root of a profile whose contact migrates continuously).
    pub contact: String,
    /// The model's mode label.
    pub mode_label: String,
    /// The eigenvalues, largest magnitude first ([`LISTED_EIGENVALUES`] of them).
    pub largest: Vec<EigenEntry>,
    /// The eigenvalue giving the smallest RK4 bound.
    pub limiting: Option<EigenEntry>,
    /// Smallest RK4 bound over the decaying eigenvalues (s).
    pub rk4_bound_s: Option<f64>,
    /// Smallest RK4 bound over the decaying eigenvalues other than the truck-yaw modes in
    /// the centre-plate friction band (s): see [`divergence_bound`].
    pub rk4_divergence_bound_s: Option<f64>,
    /// Smallest RK4 bound without the friction-band and the wheelset spin modes (s): see
    /// [`unsaturated_bound`].
    pub rk4_unsaturated_bound_s: Option<f64>,
    /// The eigenvalue giving `rk4_unsaturated_bound_s`.
    pub unsaturated_limiting: Option<EigenEntry>,
    /// Largest `|lambda|` of each mode kind (1/s).
    pub max_by_kind: Vec<(String, f64)>,
    /// The oscillatory eigenvalue (`|Im| > 1e-3 |Re|`, positive imaginary part) of largest
    /// magnitude, with its bound along its own ray of the stability region.
    pub largest_oscillatory: Option<EigenEntry>,
}

/// Smallest RK4 step bound over `entries`, leaving out the truck-yaw modes whose centre
/// plate is in its friction band. Those modes are linear only inside the band: the
/// centre-plate torque is bounded by the breakaway torque, so when RK4 is past their bound the
/// growing mode leaves the band and saturates into a bounded torque chatter across it instead
/// of diverging. The remaining modes (spin, creep, rails) have no such bound over the range a
/// run can reach before it fails, so this is the bound at which fixed-step RK4 is expected
/// to fail outright.
pub fn divergence_bound(entries: &[EigenEntry]) -> Option<f64> {
    entries
        .iter()
        .filter(|e| e.kind != "truck yaw (friction band)")
        .filter_map(|e| e.rk4_bound_s)
        .min_by(f64::total_cmp)
}

/// Smallest RK4 step bound over `entries`, leaving out, besides the friction-band truck-yaw
/// modes of [`divergence_bound`], the wheelset spin modes: their restoring force is the
/// longitudinal creep force, which saturates at the adhesion limit, so their RK4 instability
/// (real eigenvalues: `R(h lambda) > 1`, monotone growth) can end in a bounded spin-rate
/// offset rather than divergence. What remains (rails, lateral and yaw creep modes, bodies)
/// has no such saturation. The observed failing step is expected between
/// [`divergence_bound`] and this bound: at the first when the spin-mode growth ends the run
/// (e.g. through contact-event chattering at flange contact), at the second when it does not.
pub fn unsaturated_bound(entries: &[EigenEntry]) -> Option<f64> {
    entries
        .iter()
        .filter(|e| e.kind != "truck yaw (friction band)" && e.kind != "wheelset spin")
        .filter_map(|e| e.rk4_bound_s)
        .min_by(f64::total_cmp)
}

/// Rate scale `k_o / I_t` (1/s) of the centre-plate friction band (band slope over truck yaw
/// inertia) from the vehicle file; `None` for a free secondary yaw. In the band the truck yaw
/// relative to the carbody is a first-order mode with `|lambda|` close to it (plus the
/// carbody's share `2 k_o / I_c`); outside the band the plate torque is constant and the truck
/// yaw modes are the slow suspension modes.
fn friction_band_rate(
    vehicle_path: &Path,
    overrides: &[super::overrides::Override],
) -> Result<Option<f64>, CliError> {
    let def = super::overrides::load_vehicle(vehicle_path, overrides)?;
    let geometries = def.geometries(vehicle_path).map_err(input_err)?;
    // stuck sliders have no viscous band: the plate is a spring-damper, whose modes the
    // eigenvalues of the linearised car already contain
    Ok(def
        .expand(vehicle_path, &geometries)
        .map_err(input_err)?
        .yaw_friction_band_rate())
}

fn section_of(scn: &scenario::Scenario, track: &Track, s: f64) -> String {
    let ends = track.section_ends();
    let i = ends
        .iter()
        .position(|&e| s <= e)
        .unwrap_or(ends.len().saturating_sub(1));
    scn.track
        .sections
        .get(i)
        .map_or("beyond track", Section::label)
        .into()
}

/// Linearise the car (built as for RK4) at the reference run's samples nearest to `times`.
fn stiffness_along_run(
    vehicle_path: &Path,
    reference: &RunData,
    times: &[f64],
) -> Result<Vec<StiffnessInstant>, CliError> {
    let scn = &reference.scenario;
    let (mut sys, state_group, track) = build_system(vehicle_path, scn, false)?;
    let n = sys.model().ode_len();
    let band_rate = friction_band_rate(vehicle_path, &scn.overrides)?;
    let mut out = Vec::with_capacity(times.len());
    for &tq in times {
        // nearest reference sample
        let k = reference
            .times
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - tq).abs().total_cmp(&(b.1 - tq).abs()))
            .map(|(k, _)| k)
            .ok_or_else(|| CliError::Internal("the reference run has no samples".into()))?;
        let t = reference.times[k];
        let x = &reference.states[k][..n];
        sys.model_mut()
            .init_modes(t, x)
            .map_err(|e| CliError::Internal(format!("modes at t = {t}: {e}")))?;
        let contact = if sys.model().mode_class() > 0 {
            TWO_POINT
        } else {
            SINGLE_POINT
        };
        let mode_label = sys.model().mode_label();
        let lin = linearise(&mut sys, t, x)
            .map_err(|e| CliError::Internal(format!("linearisation at t = {t}: {e}")))?;
        let eig = lin
            .a
            .eigen()
            .map_err(|e| CliError::Internal(format!("eigen-decomposition at t = {t}: {e:?}")))?;
        dycurv_solvers::clear_upper_vector_state();
        let s = eig.S();
        let u = eig.U();
        let mut entries = Vec::with_capacity(n);
        for j in 0..n {
            let l = s[j];
            let (re, im) = (l.re, l.im);
            if !(re.is_finite() && im.is_finite()) {
                return Err(CliError::Internal(format!(
                    "linearisation at t = {t} gave a non-finite eigenvalue"
                )));
            }
            // group shares of the eigenvector
            let mut groups: Vec<((String, String), f64)> = Vec::new();
            let mut total = 0.0;
            for (i, group) in state_group.iter().enumerate().take(n) {
                let w = u[(i, j)].norm().powi(2);
                total += w;
                let g = group.clone();
                match groups.iter_mut().find(|(k, _)| *k == g) {
                    Some((_, v)) => *v += w,
                    None => groups.push((g, w)),
                }
            }
            let ((mut kind, body), w) = groups
                .into_iter()
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap_or((("none".into(), String::new()), 0.0));
            // a truck-yaw mode at least half as fast as k_o / I_t is the band's
            if kind == "truck yaw" && band_rate.is_some_and(|r| re.hypot(im) > 0.5 * r) {
                kind = "truck yaw (friction band)".into();
            }
            entries.push(EigenEntry {
                re,
                im,
                magnitude: re.hypot(im),
                frequency_hz: im.abs() / (2.0 * std::f64::consts::PI),
                kind,
                body,
                share: if total > 0.0 { w / total } else { 0.0 },
                rk4_bound_s: rk4_step_bound(re, im),
            });
        }
        entries.sort_by(|a, b| b.magnitude.total_cmp(&a.magnitude));
        let limiting = entries
            .iter()
            .filter(|e| e.rk4_bound_s.is_some())
            .min_by(|a, b| {
                a.rk4_bound_s
                    .unwrap_or(f64::INFINITY)
                    .total_cmp(&b.rk4_bound_s.unwrap_or(f64::INFINITY))
            })
            .cloned();
        let mut max_by_kind: Vec<(String, f64)> = Vec::new();
        for e in &entries {
            if !max_by_kind.iter().any(|(k, _)| *k == e.kind) {
                max_by_kind.push((e.kind.clone(), e.magnitude));
            }
        }
        let s_lead = reference.lead_s(t);
        let rk4_divergence_bound_s = divergence_bound(&entries);
        let rk4_unsaturated_bound_s = unsaturated_bound(&entries);
        let unsaturated_limiting = entries
            .iter()
            .find(|e| e.rk4_bound_s.is_some() && e.rk4_bound_s == rk4_unsaturated_bound_s)
            .cloned();
        let largest_oscillatory = entries.iter().find(|e| e.im > 1e-3 * e.re.abs()).cloned();
        out.push(StiffnessInstant {
            rk4_divergence_bound_s,
            rk4_unsaturated_bound_s,
            unsaturated_limiting,
            largest_oscillatory,
            t,
            s_lead,
            section: section_of(scn, &track, s_lead),
            contact: contact.into(),
            mode_label,
            largest: entries.iter().take(LISTED_EIGENVALUES).cloned().collect(),
            rk4_bound_s: limiting.as_ref().and_then(|l| l.rk4_bound_s),
            limiting,
            max_by_kind,
        });
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------
// Output
// ---------------------------------------------------------------------------------------

fn opt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.6e}")).unwrap_or_default()
}

fn csv_err(path: &Path) -> impl Fn(csv::Error) -> OutputError + '_ {
    move |source| OutputError::Csv {
        path: path.to_path_buf(),
        source,
    }
}

fn write_compare_csv(path: &Path, rows: &[MethodRow]) -> Result<(), OutputError> {
    let mut w = csv::Writer::from_path(path).map_err(csv_err(path))?;
    w.write_record([
        "method",
        "steps",
        "fevals",
        "jevals",
        "events",
        "wall_s",
        "peak_force_error",
        "rms_force_error",
    ])
    .map_err(csv_err(path))?;
    for r in rows {
        w.write_record([
            r.method.clone(),
            r.steps.to_string(),
            r.fevals.to_string(),
            r.jevals.to_string(),
            r.events.to_string(),
            format!("{:.6}", r.wall_s),
            opt(r.peak_force_error),
            opt(r.rms_force_error),
        ])
        .map_err(csv_err(path))?;
    }
    w.flush().map_err(|e| OutputError::io("write", path, e))?;
    Ok(())
}

fn pct(v: Option<f64>) -> String {
    v.map(|x| format!("{:.4} %", 100.0 * x))
        .unwrap_or_else(|| "—".into())
}

fn markdown(rows: &[MethodRow], units: UnitSystem) -> String {
    let fl = units.label(Quantity::Force);
    let mut s = format!(
        "| method | steps | fevals | jevals | events | wall_s | peak force [{fl}] | peak_force_error | rms_force_error |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for r in rows {
        s += &format!(
            "| {} | {} | {} | {} | {} | {:.4} | {} | {} | {} |\n",
            r.method,
            r.steps,
            r.fevals,
            r.jevals,
            r.events,
            r.wall_s,
            r.peak_force
                .map(|p| format!("{:.1}", units.from_si(p, Quantity::Force)))
                .unwrap_or_else(|| "—".into()),
            pct(r.peak_force_error),
            pct(r.rms_force_error),
        );
    }
    s
}

/// Entry point of `dycurv compare`.
pub fn compare_main(args: &CompareArgs) -> Result<(), CliError> {
    // every argument is checked before the output folder is opened (exit 2 leaves an earlier
    // result in it intact)
    check_reference_rtol(args.reference_rtol)?;
    let scn_path = args
        .scenario
        .clone()
        .unwrap_or_else(|| super::command::default_scenario(&args.model));
    let scn = scenario::load(&scn_path)?;
    // the --set paths and values are checked before any output folder exists
    let def = super::overrides::apply(
        &dycurv_rail::topology::VehicleFile::load(&args.model).map_err(input_err)?,
        &args.set,
        &args.model,
    )?;
    let scn = super::overrides::with_scenario_overrides(&scn, &args.set)?;
    let units = args.units.map(UnitSystem::from).unwrap_or(def.units());
    super::build_vehicle(&args.model, &scn, true)?;
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let formats = args.format.formats()?;
    let mut dir = RunDir::create(&args.out, command)?;
    dir.set_formats(formats);
    dir.set_metadata("model", args.model.display().to_string());
    dir.set_metadata("scenario", scn_path.display().to_string());
    dir.set_metadata("units", units.name());
    dir.set_metadata("reference_rtol", args.reference_rtol);
    super::overrides::record(&mut dir, &args.set);
    let result = compare_into(&mut dir, args, &scn, &scn_path, units);
    let p = crate::commands::close_dir(dir, result)?;
    println!("\nresults in {}", p.display());
    Ok(())
}

/// The runs and outputs of `dycurv compare` into the open folder `dir` (which the caller
/// finishes, or marks failed with the error returned here).
fn compare_into(
    dir: &mut RunDir,
    args: &CompareArgs,
    scn: &scenario::Scenario,
    scn_path: &Path,
    units: UnitSystem,
) -> Result<(), CliError> {
    eprintln!("reference: CVODE-BDF, rtol {:e}", args.reference_rtol);
    let (reference, ref_run) = run_reference(&args.model, scn, args.reference_rtol)?;
    let rh = reference.hist.clone();
    let mut rows = vec![reference.row.clone()];
    // --- stiffness
    eprintln!("stiffness: linearising along the reference run");
    let t_end = scn.def.duration;
    let mut times: Vec<f64> = (0..STIFFNESS_INSTANTS)
        .map(|i| t_end * i as f64 / (STIFFNESS_INSTANTS - 1) as f64)
        .collect();
    if let Some((_, tp)) = rh.peak() {
        times.push(tp);
    }
    times.sort_by(f64::total_cmp);
    let instants = stiffness_along_run(&args.model, &ref_run, &times)?;
    eprintln!("RK4, the 1983 scheme (0.75 ms tread / 0.5 ms flange)");
    let (rk4_report, _) = run_simulate(
        "RK4 report (0.75/0.5 ms)".into(),
        &args.model,
        scn,
        SolverChoice::Rk4,
        Some(StepSchedule::ByModeClass(RK4_REPORT_STEPS.to_vec())),
        None,
        Some(&rh),
    )?;
    rows.push(rk4_report.row);
    eprintln!("RK4, search for the largest stable fixed step");
    let (search, rk4_best) = search_rk4(&args.model, scn, &rh)?;
    rows.push(rk4_best.row);
    let smallest_bound = instants
        .iter()
        .filter_map(|s| s.rk4_bound_s)
        .min_by(f64::total_cmp);
    if let Some(b) = smallest_bound {
        let h = BOUND_FRACTION * b;
        eprintln!(
            "RK4 at {BOUND_FRACTION} x the smallest eigenvalue bound: {:.4} ms",
            h * 1e3
        );
        let (r, _) = run_simulate(
            format!(
                "RK4 fixed {:.4} ms ({BOUND_FRACTION} x eigenvalue bound)",
                h * 1e3
            ),
            &args.model,
            scn,
            SolverChoice::Rk4,
            Some(StepSchedule::Fixed(h)),
            None,
            Some(&rh),
        )?;
        rows.push(r.row);
    }
    eprintln!("CVODE-BDF, rtol {:e}", scn.def.rtol);
    let (bdf, _) = run_simulate(
        "CVODE-BDF".into(),
        &args.model,
        scn,
        SolverChoice::Cvode,
        None,
        None,
        Some(&rh),
    )?;
    rows.push(bdf.row);
    eprintln!("CVODE-Adams, rtol {:e}", scn.def.rtol);
    let (adams, _) = run_simulate(
        "CVODE-Adams".into(),
        &args.model,
        scn,
        SolverChoice::CvodeAdams,
        None,
        None,
        Some(&rh),
    )?;
    rows.push(adams.row);
    eprintln!("IDA, rtol {:e}", scn.def.rtol);
    let (ida, _) = run_simulate(
        "IDA".into(),
        &args.model,
        scn,
        SolverChoice::Ida,
        None,
        None,
        Some(&rh),
    )?;
    rows.push(ida.row);

    // --- comparison outputs
    let md = markdown(&rows, units);
    println!("\n{md}");
    dir.write_table_with(
        "compare.csv",
        "per method: steps, function evaluations (Jacobian ones included), Jacobian evaluations, events, solver wall time, peak and RMS flanging-force errors relative to the reference",
        |p| write_compare_csv(p, &rows),
    )?;
    let md_doc = format!(
        "# Solver comparison\n\nModel `{}`, scenario `{}`.\n\n{md}\n\
         Errors: peak flanging force relative to the reference's peak; RMS of the flanging-wheel \
         lateral-force history difference (reference interpolated linearly at each method's \
         output samples) relative to the reference's peak. fevals include the evaluations spent \
         on difference-quotient Jacobians.\n",
        args.model.display(),
        scn_path.display()
    );
    dir.write_bytes(
        "compare.md",
        "the comparison as a Markdown table",
        md_doc.as_bytes(),
    )?;
    let plotted: Vec<&MethodRow> = rows
        .iter()
        .skip(1)
        .filter(|r| r.peak_force_error.is_some_and(|e| e > 0.0) && r.fevals > 0)
        .collect();
    if !plotted.is_empty() {
        let fig = Figure::new(format!("Error against cost: {}", scn.def.name)).panel(
            Panel::new(
                "Peak flanging-force error against function evaluations",
                "function evaluations (Jacobian ones included)",
                "relative peak force error [-]",
            )
            .points(
                "methods",
                plotted
                    .iter()
                    .map(|r| (r.fevals as f64, r.peak_force_error.unwrap_or(1.0)))
                    .collect(),
                plotted.iter().map(|r| r.method.clone()).collect(),
            )
            .log_x()
            .log_y(),
        );
        dir.write_figure(
            "error_vs_cost",
            "peak force error against function evaluations, log-log",
            &fig,
        )?;
    }

    write_stiffness(dir, &instants, &search, units)?;
    let fmt_h = |h: Option<f64>| {
        h.map(|h| format!("{:.4} ms", h * 1e3))
            .unwrap_or("none".into())
    };
    println!(
        "Stiffness (largest |lambda| of the linearised car, RK4 bound r(arg lambda)/|lambda|):"
    );
    let pick = select_instants(&instants);
    for (why, i) in pick {
        let si = &instants[i];
        println!(
            "  t = {:.3} s ({why}; lead wheelset on {}, {} contact): RK4 bound {}",
            si.t,
            si.section,
            si.contact,
            fmt_h(si.rk4_bound_s)
        );
        for e in si.largest.iter().take(5) {
            println!(
                "      {:>10.1} {:+10.1}i 1/s  |l| = {:>9.1}  {} {}  ({:.0} %), bound {}",
                e.re,
                e.im,
                e.magnitude,
                e.kind,
                e.body,
                100.0 * e.share,
                fmt_h(e.rk4_bound_s)
            );
        }
        if let Some(o) = &si.largest_oscillatory {
            println!(
                "      largest oscillatory: {:.1} {:+.1}i 1/s ({:.1} Hz, {} {}), bound {}",
                o.re,
                o.im,
                o.frequency_hz,
                o.kind,
                o.body,
                fmt_h(o.rk4_bound_s)
            );
        }
        if let Some(l) = &si.limiting {
            println!(
                "      limiting: {:.1} {:+.1}i ({} {})",
                l.re, l.im, l.kind, l.body
            );
        }
    }
    let smallest = |f: &dyn Fn(&StiffnessInstant) -> Option<f64>| {
        instants
            .iter()
            .filter_map(|s| f(s).map(|b| (b, s)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    };
    if let Some((b, s)) = smallest(&|s| s.rk4_bound_s) {
        println!(
            "  smallest RK4 bound along the run: {} at t = {:.3} s ({}, {} contact; {})",
            fmt_h(Some(b)),
            s.t,
            s.section,
            s.contact,
            s.limiting
                .as_ref()
                .map(|l| format!("{} {}", l.kind, l.body))
                .unwrap_or_default()
        );
    }
    if let Some((b, s)) = smallest(&|s| s.rk4_divergence_bound_s) {
        println!(
            "  smallest bound without the friction-band truck-yaw modes: {} at t = {:.3} s ({}, {} contact)",
            fmt_h(Some(b)),
            s.t,
            s.section,
            s.contact
        );
        if let Some((u, us)) = smallest(&|s| s.rk4_unsaturated_bound_s) {
            println!(
                "  smallest bound without friction-band and spin modes: {} at t = {:.3} s ({})",
                fmt_h(Some(u)),
                us.t,
                us.unsaturated_limiting
                    .as_ref()
                    .map(|l| format!("{} {}", l.kind, l.body))
                    .unwrap_or_default()
            );
        }
        println!(
            "  observed: fixed-step RK4 stable at {}, fails at {} (failing / bound = {:.3})",
            fmt_h(Some(search.h_stable)),
            fmt_h(Some(search.h_fail)),
            search.h_fail / b
        );
    }
    dir.write_json(
        "compare.json",
        "method rows in SI, the RK4 stable-step search and the definitions",
        &json!({
            "units": "si",
            "reference_rtol": args.reference_rtol,
            "scenario_rtol": scn.def.rtol,
            "rows": rows,
            "rk4_search": search,
            "definitions": {
                "peak_force_error": "|P - P_ref| / |P_ref|, P the largest lateral force of the flanging (leading outer) wheel over the output samples",
                "rms_force_error": "RMS over the method's output samples of F - F_ref (reference linearly interpolated at the sample times), divided by |P_ref|",
                "fevals": "right-hand-side/residual evaluations including those of difference-quotient Jacobians",
                "stable_rk4": format!("the fixed-step RK4 run reaches the end time (no solver error, all values finite) and its peak force is within {} % of the reference; search from {} s by factors of {EXPAND} then geometric bisection to a ratio of {BISECTION_RATIO}", 100.0 * STABLE_PEAK_TOLERANCE, RK4_START_STEP),
            },
        }),
    )?;
    Ok(())
}

/// The instants printed: the first, the first in the spiral, the first in flange contact,
/// the one with the smallest RK4 bound, and the last.
fn select_instants(inst: &[StiffnessInstant]) -> Vec<(&'static str, usize)> {
    let mut v: Vec<(&'static str, usize)> = Vec::new();
    let mut add = |why, i: Option<usize>| {
        if let Some(i) = i {
            if !v.iter().any(|(_, j)| *j == i) {
                v.push((why, i));
            }
        }
    };
    add("start", (!inst.is_empty()).then_some(0));
    add(
        "spiral, single-point",
        inst.iter()
            .position(|s| s.section == "spiral" && s.contact == SINGLE_POINT),
    );
    add(
        "first two-point (flange) contact",
        inst.iter().position(|s| s.contact == TWO_POINT),
    );
    add(
        "smallest bound",
        inst.iter()
            .enumerate()
            .filter_map(|(i, s)| s.rk4_bound_s.map(|b| (i, b)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i),
    );
    add("end", inst.len().checked_sub(1));
    v.sort_by_key(|(_, i)| *i);
    v
}

fn write_stiffness(
    dir: &mut RunDir,
    inst: &[StiffnessInstant],
    search: &Rk4Search,
    units: UnitSystem,
) -> Result<(), CliError> {
    // stiffness.csv: one row per listed eigenvalue
    let path_rows: Vec<Vec<String>> = inst
        .iter()
        .flat_map(|s| {
            s.largest.iter().enumerate().map(move |(rank, e)| {
                vec![
                    format!("{:.4}", s.t),
                    format!("{:.4}", units.from_si(s.s_lead, Quantity::Length)),
                    s.section.clone(),
                    s.contact.clone(),
                    (rank + 1).to_string(),
                    format!("{:.6e}", e.re),
                    format!("{:.6e}", e.im),
                    format!("{:.6e}", e.magnitude),
                    format!("{:.4}", e.frequency_hz),
                    e.kind.clone(),
                    e.body.clone(),
                    format!("{:.3}", e.share),
                    opt(e.rk4_bound_s),
                ]
            })
        })
        .collect();
    let header = [
        "t [s]".to_string(),
        format!("s_lead [{}]", units.label(Quantity::Length)),
        "section".into(),
        "contact".into(),
        "rank".into(),
        "re [1/s]".into(),
        "im [rad/s]".into(),
        "abs [1/s]".into(),
        "frequency [Hz]".into(),
        "mode".into(),
        "body".into(),
        "share".into(),
        "rk4_bound [s]".into(),
    ];
    dir.write_table_with(
        "stiffness.csv",
        "largest-magnitude eigenvalues of the linearised car along the run, with mode and RK4 step bound",
        |p| {
            let mut w = csv::Writer::from_path(p).map_err(csv_err(p))?;
            w.write_record(&header).map_err(csv_err(p))?;
            for r in &path_rows {
                w.write_record(r).map_err(csv_err(p))?;
            }
            w.flush().map_err(|e| OutputError::io("write", p, e))
        },
    )?;
    let min_bound = inst
        .iter()
        .filter_map(|s| s.rk4_bound_s)
        .fold(f64::INFINITY, f64::min);
    let min_div = inst
        .iter()
        .filter_map(|s| s.rk4_divergence_bound_s)
        .fold(f64::INFINITY, f64::min);
    let min_unsat = inst
        .iter()
        .filter_map(|s| s.rk4_unsaturated_bound_s)
        .fold(f64::INFINITY, f64::min);
    dir.write_json(
        "stiffness.json",
        "linearisations along the run (SI): eigenvalues, modes, RK4 bounds, and the observed RK4 failing step",
        &json!({
            "units": "si",
            "rk4_real_axis_limit": RK4_REAL_AXIS_LIMIT,
            "rk4_imaginary_axis_limit": rk4_stability_radius(std::f64::consts::FRAC_PI_2),
            "smallest_rk4_bound_s": min_bound.is_finite().then_some(min_bound),
            "observed_rk4_stable_s": search.h_stable,
            "observed_rk4_failing_s": search.h_fail,
            "smallest_rk4_divergence_bound_s": min_div.is_finite().then_some(min_div),
            "smallest_rk4_unsaturated_bound_s": min_unsat.is_finite().then_some(min_unsat),
            "failing_over_unsaturated_bound": min_unsat.is_finite().then(|| search.h_fail / min_unsat),
            "failing_over_divergence_bound": min_div.is_finite().then(|| search.h_fail / min_div),
            "failing_over_bound": min_bound.is_finite().then(|| search.h_fail / min_bound),
            "notes": "rk4 bound = r(arg lambda)/|lambda| with r the distance to the RK4 stability boundary along the eigenvalue's ray; the divergence bound leaves out the truck-yaw modes in the centre-plate friction band, whose torque is bounded by the breakaway torque (beyond their bound RK4 chatters across the band instead of diverging)",
            "instants": inst,
        }),
    )?;
    // plot: largest |lambda| per kind, and the RK4 bound, against time
    let mut kinds: Vec<String> = Vec::new();
    for s in inst {
        for (k, _) in &s.max_by_kind {
            if !kinds.contains(k) {
                kinds.push(k.clone());
            }
        }
    }
    // keep the kinds that are ever among the listed (largest) eigenvalues
    kinds.retain(|k| inst.iter().any(|s| s.largest.iter().any(|e| &e.kind == k)));
    let mut lam = Panel::new(
        "Largest eigenvalue magnitude of each mode kind",
        "time [s]",
        "|lambda| [1/s]",
    )
    .log_y();
    for k in &kinds {
        let pts: Vec<(f64, f64)> = inst
            .iter()
            .filter_map(|s| {
                s.max_by_kind
                    .iter()
                    .find(|(kk, _)| kk == k)
                    .map(|(_, m)| (s.t, *m))
            })
            .filter(|(_, m)| *m > 0.0)
            .collect();
        // points, not lines: a kind may be absent at some instants
        lam = lam.points(k.clone(), pts, Vec::new());
    }
    let bound: Vec<(f64, f64)> = inst
        .iter()
        .filter_map(|s| s.rk4_bound_s.map(|b| (s.t, b * 1e3)))
        .collect();
    let (t0, t1) = (
        inst.first().map(|s| s.t).unwrap_or(0.0),
        inst.last().map(|s| s.t).unwrap_or(1.0),
    );
    let flat = |v: f64| vec![(t0, v), (t1, v)];
    let hp = Panel::new(
        "RK4 step bound from the eigenvalues, and observed steps",
        "time [s]",
        "step [ms]",
    )
    .series("bound, all modes", bound)
    .series(
        "bound w/o friction band",
        inst.iter()
            .filter_map(|s| s.rk4_divergence_bound_s.map(|b| (s.t, b * 1e3)))
            .collect(),
    )
    .series("observed failing", flat(search.h_fail * 1e3))
    .series("largest stable", flat(search.h_stable * 1e3))
    .series("report tread 0.75 ms", flat(RK4_REPORT_STEPS[0] * 1e3))
    .series("report flange 0.5 ms", flat(RK4_REPORT_STEPS[1] * 1e3));
    let mut fig = Figure::new("Stiffness along the run").panel(lam).panel(hp);
    fig.shared_x = true;
    dir.write_figure(
        "stiffness",
        "largest |lambda| per mode kind and the RK4 bound along the run",
        &fig,
    )?;
    Ok(())
}
