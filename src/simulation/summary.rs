//! The curving summary of a run (what an engineer looks at), and its files: time histories,
//! `summary.json`, plots in the manner of the report's Figures 3.1 and 3.2.

use super::lowpass::{self, LowPass};
use super::running_safety::{
    flight_and_climb, sliding_mean_maxima, wheelset_maxima, SLIDING_MEAN_WINDOW_M,
};
pub use super::running_safety::{FlightAndClimb, SlidingMeanMaxima, WheelsetMaxima};
use super::RunData;
use crate::error::CliError;
use crate::output::RunDir;
use crate::output::{Column, TimeHistory};
use crate::output::{Figure, Panel};
use dycurv_multibody::units::{Quantity, UnitSystem};
use serde::Serialize;
use std::ops::Range;

/// A run counts as settled when, over the steady window, its flanging force varies by at most
/// this fraction of its mean ...
pub const SETTLED_FORCE_FRACTION: f64 = 0.02;
/// ... or by this fraction of the flanging wheelset's mean wheel load, where that is larger.
pub const SETTLED_LOAD_FRACTION: f64 = 0.005;

/// The unit-system quantity an output channel is printed in: lengths of output channels
/// (deflections, excursions) as small lengths (mm / in); `None` for codes (contact modes).
fn display_quantity(q: dycurv_multibody::Quantity) -> Option<Quantity> {
    use dycurv_multibody::Quantity as C;
    Some(match q {
        C::Ratio => Quantity::Dimensionless,
        C::Length => Quantity::SmallLength,
        C::Angle => Quantity::Angle,
        C::Force => Quantity::Force,
        C::Moment => Quantity::Moment,
        C::Speed => Quantity::Speed,
        C::AngularRate => Quantity::AngularSpeed,
        C::PerLength => Quantity::Curvature,
        C::WorkPerDistance => Quantity::WorkPerDistance,
        C::Power => Quantity::Power,
        C::Code => return None,
    })
}

/// Steady-state value and peak of a quantity.
#[derive(Debug, Clone, Serialize)]
pub struct SteadyPeak {
    /// Mean over the steady window.
    pub steady_state: f64,
    /// Largest value over the run.
    pub peak: f64,
    /// Time of the peak (s).
    pub t_peak: f64,
    /// Largest value of the low-pass filtered history (see `Summary::lowpass`): without the
    /// milliseconds-long spikes of a rigid flange impact on massless rails.
    pub peak_lowpass: f64,
    /// Time of that (s).
    pub t_peak_lowpass: f64,
}

/// Per-wheelset steady values.
#[derive(Debug, Clone, Serialize)]
pub struct WheelsetSummary {
    /// Name.
    pub name: String,
    /// Lateral excursion towards the outer rail, steady state.
    pub lateral_excursion_ss: f64,
    /// Angle of attack (positive: leading end towards the outer rail), steady state, in the
    /// unit system's angle unit.
    pub angle_of_attack_ss: f64,
    /// The same in degrees.
    pub angle_of_attack_ss_deg: f64,
    /// Running-safety maxima over the whole run.
    pub maxima: WheelsetMaxima,
    /// The same from the low-pass filtered wheel forces (see `Summary::lowpass`; L/V as the
    /// ratio of the filtered forces): the values a running-safety assessment of measured
    /// forces compares with its limits.
    pub maxima_lowpass: WheelsetMaxima,
    /// The filtered forces averaged over 2 m of track, against Prud'homme's limit.
    pub sliding_mean_2m: SlidingMeanMaxima,
    /// Wheel lift (elastic contact), flange climb and Weinstock's axle-sum L/V.
    pub flight_and_climb: FlightAndClimb,
}

/// A contact event.
#[derive(Debug, Clone, Serialize)]
pub struct ContactEvent {
    /// Time (s).
    pub t: f64,
    /// Distance of the leading wheelset into the first spiral (display length unit).
    pub s: f64,
    /// Wheelset name.
    pub wheelset: String,
    /// `left` or `right` (and `outer`/`inner` in `wheel_role`).
    pub wheel: String,
    /// Outer or inner wheel in the curve.
    pub wheel_role: String,
    /// Contact mode before.
    pub from: String,
    /// Contact mode after.
    pub to: String,
}

/// Work summaries.
#[derive(Debug, Clone, Serialize)]
pub struct WorkSummary {
    /// Leading outer (flanging) wheel.
    pub leading_outer_wheel: SteadyPeak,
    /// Sum over the front truck's wheels.
    pub front_truck: SteadyPeak,
    /// Sum over all wheels.
    pub vehicle: SteadyPeak,
}

/// Flanging wheel.
#[derive(Debug, Clone, Serialize)]
pub struct FlangingWheel {
    /// Lateral force on the rail (positive outward).
    pub lateral_force: SteadyPeak,
    /// L/V ratio.
    pub l_over_v: SteadyPeak,
}

/// The summary written to `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Unit system of all values.
    pub units: String,
    /// Units of the main quantities.
    pub unit_labels: serde_json::Value,
    /// Model file.
    pub model: String,
    /// Scenario.
    pub scenario: String,
    /// Changes to the model's and the scenario's numbers this run was made with (`--set`,
    /// `--vary`), as `PATH=VALUE` in the files' units; empty for the files as they are.
    pub overrides: Vec<String>,
    /// The flanging wheel (leading wheelset, outer wheel).
    pub flanging_wheel: FlangingWheel,
    /// Contact work.
    pub contact_work: WorkSummary,
    /// Wheelsets, front to rear.
    pub wheelsets: Vec<WheelsetSummary>,
    /// Contact events.
    pub events: Vec<ContactEvent>,
    /// The low-pass filter of the `*_lowpass` maxima: cut-off, kind, grid.
    pub lowpass: serde_json::Value,
    /// How steady state was decided, and whether the run met it.
    pub steady_state: serde_json::Value,
    /// Solver statistics.
    pub solver: serde_json::Value,
    /// Every warning of the run, each a sentence with its reason: implausible values of the
    /// vehicle or scenario (outside the range of rail vehicles, friction above 1, zero creep
    /// coefficients; [`dycurv_rail::plausibility`]) and the RK4 step checks (also in
    /// `solver.warnings`). Printed on stderr too.
    pub warnings: Vec<String>,
}

impl Summary {
    /// Time of the first event at which `wheelset`'s outer (flanging) wheel goes from
    /// single-point tread to two-point contact: where it meets its flange.
    pub fn first_flange_contact(&self, wheelset: &str) -> Option<f64> {
        self.events
            .iter()
            .find(|e| e.wheelset == wheelset && e.wheel_role == "outer" && e.to == "2pt")
            .map(|e| e.t)
    }
}

/// Write `run`'s outputs into a new output folder `dir` (history, summary, plots, manifest;
/// as `dycurv run` does; `command` goes into the manifest in place of a command line, and
/// `model_path` into the summary) and return its summary.
pub fn write_run_folder(
    run: &RunData,
    units: UnitSystem,
    dir: &std::path::Path,
    command: &str,
    model_path: &str,
) -> Result<Summary, CliError> {
    let mut rd = RunDir::create(dir, command)?;
    let s = write_outputs(run, units, &mut rd, model_path)?;
    rd.finish()?;
    Ok(s)
}

fn series(run: &RunData, f: impl Fn(&[f64], &[f64]) -> f64) -> Vec<f64> {
    run.channels
        .iter()
        .zip(&run.states)
        .map(|(c, s)| f(c, s))
        .collect()
}

/// The time average of `v` over the samples `window` (the samples are denser after events);
/// a window of one sample, or none (a run that stopped early), gives its last value (the
/// run's last, when the window is empty).
fn steady_mean(t: &[f64], v: &[f64], window: &Range<usize>) -> f64 {
    let end = window.end.min(v.len()).min(t.len());
    let start = window.start.min(end);
    super::time_mean(&t[start..end], &v[start..end])
        .or_else(|| v[..end].last().copied())
        .unwrap_or_else(|| v.last().copied().unwrap_or(0.0))
}

/// Steady value over the samples `window`, and the peaks of `v` over the run as recorded and
/// as filtered by `lp` (`filtered`, [`LowPass::apply`] of `v`).
fn steady_peak(
    t: &[f64],
    v: &[f64],
    window: &Range<usize>,
    lp: &LowPass,
    filtered: &[f64],
) -> SteadyPeak {
    let (peak, t_peak) = lowpass::maximum(t, v);
    let (peak_lowpass, t_peak_lowpass) = lowpass::maximum(lp.times(), filtered);
    SteadyPeak {
        steady_state: steady_mean(t, v, window),
        peak,
        t_peak,
        peak_lowpass,
        t_peak_lowpass,
    }
}

/// The display quantity of an ODE state, from its name (rates, angles, small lengths).
fn state_quantity(n: &str) -> Quantity {
    if n.ends_with("spin_rate") || n.ends_with("yaw_dot") || n.ends_with("roll_dot") {
        Quantity::AngularSpeed
    } else if n.ends_with("_dot") {
        Quantity::Speed
    } else if n.ends_with(".yaw") || n.ends_with(".roll") || n.ends_with(".slider_angle") {
        Quantity::Angle
    } else {
        Quantity::SmallLength
    }
}

fn ch(run: &RunData, name: &str) -> Result<usize, CliError> {
    run.channel(name)
        .ok_or_else(|| CliError::Internal(format!("missing output channel {name}")))
}

/// Which files a run writes into its folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RunOutputs {
    /// `history.csv`, `summary.json` and the plots.
    #[default]
    Full,
    /// `summary.json` only (large sweeps: the history of a 9 s run is about 6 MB).
    SummaryOnly,
}

/// Compute the summary and write every output file into `dir`.
pub fn write_outputs(
    run: &RunData,
    units: UnitSystem,
    dir: &mut RunDir,
    model_path: &str,
) -> Result<Summary, CliError> {
    write_outputs_as(run, units, dir, model_path, RunOutputs::Full)
}

/// Compute the summary and write the files `outputs` names into `dir`.
pub fn write_outputs_as(
    run: &RunData,
    units: UnitSystem,
    dir: &mut RunDir,
    model_path: &str,
    outputs: RunOutputs,
) -> Result<Summary, CliError> {
    let t = &run.times;
    if t.is_empty() {
        // not a bug but a model that cannot be evaluated where the run starts (values the
        // checks let through, whose products are not finite): a solver failure with its report
        return Err(match &run.result.error {
            Some(e) => CliError::Solver {
                context: format!(
                    "{} at t = {:.6} s in mode {}, before the first sample",
                    run.result.solver, e.t, e.mode
                ),
                source: Box::new(e.clone()),
            },
            None => CliError::Solver {
                context: format!("{}: evaluating the outputs at t = 0", run.result.solver),
                source: Box::new(std::io::Error::other(
                    "the model's output channels are not finite at the initial state (check the \
                    vehicle's values against the warnings above)",
                )),
            },
        });
    }
    let outer = run.outer_sign();
    let outer_side = if outer > 0.0 { "left" } else { "right" };
    let nws = run.parts.wheelsets.len();
    let ws_names = run.parts.wheelset_names.clone();
    debug_assert_eq!(ws_names.len(), nws);
    let lead_ws = run.parts.wheelset_names[0].as_str();
    // steady window: the last `steady_window` s of the run in the main curve (the last
    // constant-radius curve section): ending where the run ends or, where the run goes on
    // beyond the curve, where the leading wheelset leaves it; settled only if every wheelset
    // is in the curve throughout it
    let ends = run.track.section_ends().to_vec();
    let (curve_start, curve_end) = run.main_curve();
    let rear = run
        .wheelset_stations
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    let lead = run
        .wheelset_stations
        .iter()
        .cloned()
        .fold(f64::NEG_INFINITY, f64::max);
    let t_end = *t.last().unwrap_or(&0.0);
    let t_rear_in_curve = (curve_start - (run.s0 + rear)) / run.scenario.speed;
    let t_lead_leaves_curve = (curve_end - (run.s0 + lead)) / run.scenario.speed;
    let window_end = t_end.min(t_lead_leaves_curve);
    let window_start = window_end - run.scenario.def.steady_window;
    let settled_in_curve = window_start >= t_rear_in_curve;
    let from = t.iter().position(|x| *x >= window_start).unwrap_or(t.len());
    let to = t
        .iter()
        .position(|x| *x > window_end)
        .unwrap_or(t.len())
        .max(from);
    let window = from..to;

    let lat_ch = ch(
        run,
        &format!("{lead_ws}.contact.{outer_side}.lateral_force"),
    )?;
    let lv_ch = ch(run, &format!("{lead_ws}.contact.{outer_side}.l_over_v"))?;
    let lat = series(run, |c, _| c[lat_ch]);
    let lv = series(run, |c, _| c[lv_ch]);
    let lp = LowPass::new(t, run.scenario.def.lowpass_cutoff).map_err(CliError::Internal)?;
    let work_of = |ws: &str, side: &str| -> Result<usize, CliError> {
        ch(run, &format!("{ws}.contact.{side}.work"))
    };
    let w_lo = work_of(lead_ws, outer_side)?;
    // the work channels of each truck's wheels, front first, and last of all wheels
    let n_trucks = run.parts.trucks.len();
    let mut work_groups: Vec<Vec<usize>> = vec![Vec::new(); n_trucks + 1];
    for (k, w) in ws_names.iter().enumerate() {
        for side in ["left", "right"] {
            let c = work_of(w, side)?;
            if let Some(g) = run.parts.truck_of_wheelset[k].and_then(|t| work_groups.get_mut(t)) {
                g.push(c);
            }
            work_groups[n_trucks].push(c);
        }
    }
    let group_sum = |g: &[usize], c: &[f64]| g.iter().map(|&i| c[i]).sum::<f64>();
    let work_lo = series(run, |c, _| c[w_lo]);
    // a vehicle without bogies: its front "truck" is the whole vehicle (wheelsets suspended
    // from the carbody form one group)
    let work_truck = series(run, |c, _| group_sum(&work_groups[0], c));
    let work_veh = series(run, |c, _| group_sum(&work_groups[n_trucks], c));
    // check settling: over the window the flanging force varies by at most 2 % of its mean,
    // or by 0.5 % of the flanging wheelset's mean wheel load where that is larger (a nearly
    // balanced car has a flanging force of tens of lb, and 2 % of it would ask for a
    // stillness of 0.01 % of the wheel load)
    let wlat = &lat[window.clone()];
    let vl1 = ch(run, &format!("{lead_ws}.contact.left.vertical_force"))?;
    let vr1 = ch(run, &format!("{lead_ws}.contact.right.vertical_force"))?;
    // a time mean, like the steady values: the dense rows after a mode change must not weigh
    let load = series(run, |c, _| 0.5 * (c[vl1] + c[vr1]));
    let wheel_load = steady_mean(t, &load, &window);
    let (mn, mx) = wlat
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    let mean = steady_mean(t, &lat, &window);
    let tolerance = (SETTLED_FORCE_FRACTION * mean.abs()).max(SETTLED_LOAD_FRACTION * wheel_load);
    // the window must hold samples to judge by: at least two, spanning half of it or more
    let tw = &t[window.clone()];
    let spanned = tw.len() >= 2
        && tw.last().unwrap_or(&0.0) - tw.first().unwrap_or(&0.0)
            >= 0.5 * run.scenario.def.steady_window;
    let settled = settled_in_curve && spanned && (mx - mn) <= tolerance;

    let f = |v: f64, q: Quantity| units.from_si(v, q);
    // the flanging force filtered once, for its peak and its plot
    let [lat_lp, lv_lp, work_lo_lp, work_truck_lp, work_veh_lp]: [Vec<f64>; 5] = lp
        .apply_many(&[&lat, &lv, &work_lo, &work_truck, &work_veh])
        .try_into()
        .map_err(|_| CliError::Internal("filtered histories missing".into()))?;
    let filtered_peak = |v: &[f64], v_lp: &[f64]| steady_peak(t, v, &window, &lp, v_lp);
    let sp = |s: SteadyPeak, q: Quantity| SteadyPeak {
        steady_state: f(s.steady_state, q),
        peak: f(s.peak, q),
        t_peak: s.t_peak,
        peak_lowpass: f(s.peak_lowpass, q),
        t_peak_lowpass: s.t_peak_lowpass,
    };
    let maxima_in_units = |mut m: WheelsetMaxima| {
        m.lateral_force = f(m.lateral_force, Quantity::Force);
        m.track_shift_force = f(m.track_shift_force, Quantity::Force);
        m.vertical_force_min = f(m.vertical_force_min, Quantity::Force);
        m
    };
    let mut wheelsets = Vec::new();
    for w in &ws_names {
        let iy = run
            .state(&format!("{w}.y"))
            .ok_or_else(|| CliError::Internal(format!("missing state {w}.y")))?;
        let ip = run
            .state(&format!("{w}.yaw"))
            .ok_or_else(|| CliError::Internal(format!("missing state {w}.yaw")))?;
        let y = series(run, |_, s| outer * s[iy]);
        let a = series(run, |_, s| outer * s[ip]);
        let yss = steady_mean(t, &y, &window);
        let ass = steady_mean(t, &a, &window);
        let c = |side: &str, q: &str| ch(run, &format!("{w}.contact.{side}.{q}"));
        let (ll, lr) = (c("left", "lateral_force")?, c("right", "lateral_force")?);
        let (vl, vr) = (c("left", "vertical_force")?, c("right", "vertical_force")?);
        let [yl, yr, ql, qr] = [ll, lr, vl, vr].map(|i| series(run, |x, _| x[i]));
        let nadal = run.parts.nadal_limit;
        let mx = wheelset_maxima(t, [&yl, &yr], [&ql, &qr], nadal);
        let (ml, mr) = (c("left", "mode")?, c("right", "mode")?);
        let [ml, mr] = [ml, mr].map(|i| series(run, |x, _| x[i]));
        // the elastic contact's gap channels (none for a rigid contact)
        let gaps = match (c("left", "gap").ok(), c("right", "gap").ok()) {
            (Some(a), Some(b)) => Some([a, b].map(|i| series(run, |x, _| x[i]))),
            _ => None,
        };
        let mut fc = flight_and_climb(
            t,
            run.scenario.speed,
            [&ml, &mr],
            gaps.as_ref().map(|g| [&g[0][..], &g[1][..]]),
            [&yl, &yr],
            [&ql, &qr],
            run.parts.weinstock_limit,
        );
        fc.lift_height = f(fc.lift_height, Quantity::SmallLength);
        fc.flange_only_distance = f(fc.flange_only_distance, Quantity::Length);
        let [yl, yr, ql, qr]: [Vec<f64>; 4] = lp
            .apply_many(&[&yl, &yr, &ql, &qr])
            .try_into()
            .map_err(|_| CliError::Internal("filtered wheel forces missing".into()))?;
        let mx_lp = wheelset_maxima(lp.times(), [&yl, &yr], [&ql, &qr], nadal);
        let window_s = SLIDING_MEAN_WINDOW_M / run.scenario.speed;
        let mut sm = sliding_mean_maxima(lp.times(), [&yl, &yr], [&ql, &qr], window_s);
        sm.window = f(sm.window, Quantity::Length);
        sm.track_shift_force = f(sm.track_shift_force, Quantity::Force);
        sm.prudhomme_limit = f(sm.prudhomme_limit, Quantity::Force);
        wheelsets.push(WheelsetSummary {
            maxima: maxima_in_units(mx),
            maxima_lowpass: maxima_in_units(mx_lp),
            sliding_mean_2m: sm,
            flight_and_climb: fc,
            name: w.clone(),
            lateral_excursion_ss: f(yss, Quantity::SmallLength),
            angle_of_attack_ss: f(ass, Quantity::Angle),
            angle_of_attack_ss_deg: ass.to_degrees(),
        });
    }
    // contact events from the solver's event records
    let spiral_start = ends.first().copied().unwrap_or(0.0);
    let mut events = Vec::new();
    for e in &run.result.events {
        for g in &e.guards {
            // typed: the owning component is a wheelset's contact, its tag the contact guard
            let Some(owner) = g.owner else { continue };
            let Some(k) = run
                .parts
                .contact_components
                .iter()
                .position(|&c| c == owner.component)
            else {
                continue;
            };
            let kind = run.parts.contact_kinds[k];
            let Some(side) = kind.guard_side(owner.tag) else {
                continue;
            };
            let wheel = side.name();
            let wheel_mode = |modes: &[u32]| -> String {
                modes
                    .get(owner.component)
                    .map(|&m| kind.wheel_label(m, side).to_string())
                    .unwrap_or_default()
            };
            events.push(ContactEvent {
                t: e.t,
                s: f(run.lead_s(e.t) - spiral_start, Quantity::Length),
                wheelset: run.parts.wheelset_names[k].clone(),
                wheel: wheel.into(),
                wheel_role: if wheel == outer_side {
                    "outer".into()
                } else {
                    "inner".into()
                },
                from: wheel_mode(&e.modes_before),
                to: wheel_mode(&e.modes_after),
            });
        }
    }
    let st = &run.result.stats;
    let summary = Summary {
        units: units.name().into(),
        unit_labels: serde_json::json!({
            "force": units.label(Quantity::Force),
            "work_per_distance": units.label(Quantity::WorkPerDistance),
            "lateral_excursion": units.label(Quantity::SmallLength),
            "angle": units.label(Quantity::Angle),
            "distance": units.label(Quantity::Length),
            "time": "s",
        }),
        model: model_path.into(),
        scenario: run.scenario.path.display().to_string(),
        overrides: super::overrides::labels(&run.scenario.overrides),
        flanging_wheel: FlangingWheel {
            lateral_force: sp(steady_peak(t, &lat, &window, &lp, &lat_lp), Quantity::Force),
            l_over_v: filtered_peak(&lv, &lv_lp),
        },
        contact_work: WorkSummary {
            leading_outer_wheel: sp(
                filtered_peak(&work_lo, &work_lo_lp),
                Quantity::WorkPerDistance,
            ),
            front_truck: sp(
                filtered_peak(&work_truck, &work_truck_lp),
                Quantity::WorkPerDistance,
            ),
            vehicle: sp(
                filtered_peak(&work_veh, &work_veh_lp),
                Quantity::WorkPerDistance,
            ),
        },
        wheelsets,
        events,
        lowpass: serde_json::json!({
            "cutoff_hz": lp.cutoff_hz(),
            "filter": "second-order Butterworth low-pass run forwards and backwards (zero phase; magnitude 1/(1+(f/fc)^4), -6 dB at the cut-off), on the history interpolated linearly onto a uniform grid",
            "grid_step_s": lp.times().get(1).map_or(0.0, |t1| t1 - lp.times()[0]),
            "applies_to": "peak_lowpass of every steady/peak quantity, wheelsets[].maxima_lowpass and wheelsets[].sliding_mean_2m (the filtered forces averaged over 2 m of track)",
        }),
        steady_state: serde_json::json!({
            "criterion": "mean over the last steady_window seconds of the run in the main (last constant-radius) curve, ending where the run ends or where the leading wheelset leaves the curve; settled when every wheelset is in the curve for the whole window and the flanging force varies over it by at most 2 % of its mean or 0.5 % of the flanging wheelset's mean wheel load, whichever is larger",
            "window_s": run.scenario.def.steady_window,
            "window_start_s": window_start,
            "window_end_s": window_end,
            "rear_wheelset_enters_curve_s": t_rear_in_curve,
            "settled": settled,
        }),
        warnings: run
            .rk4_checks
            .iter()
            .filter_map(|c| c.warning())
            .chain(super::vehicle_warnings(
                &run.vehicle,
                std::path::Path::new(model_path),
            ))
            .chain(run.scenario.warnings.iter().cloned())
            .collect(),
        solver: serde_json::json!({
            "name": run.result.solver,
            "completed": run.result.error.is_none(),
            "error": run.result.error.as_ref().map(|e| e.to_string()),
            // where it failed: time, mode and the offending state, by name, in the history's
            // units (the state of the ODE form; an IDA state carries the normal forces after)
            "failure": run.result.error.as_ref().map(|e| serde_json::json!({
                "t": e.t,
                "mode": e.mode,
                "stiffest_state": run.stiffest,
                "state": run
                    .state_names
                    .iter()
                    .zip(&e.state)
                    .map(|(n, &v)| {
                        let q = state_quantity(n);
                        (format!("{n} [{}]", units.label(q)), serde_json::json!(units.from_si(v, q)))
                    })
                    .collect::<serde_json::Map<_, _>>(),
            })),
            "t_final": run.result.t_final,
            "steps": st.steps,
            "rhs_evals": st.rhs_evals.max(run.model_evals),
            "rhs_evals_model_total": run.model_evals,
            "rhs_evals_jacobian": st.rhs_evals_jacobian,
            "jacobian_evals": st.jacobian_evals,
            "linear_setups": st.linear_setups,
            "error_test_failures": st.error_test_failures,
            "nonlinear_conv_failures": st.nonlinear_conv_failures,
            "events": st.events,
            "reinits": st.reinits,
            "wall_time_s": st.wall_time.as_secs_f64(),
            "rk4_step_checks": run.rk4_checks,
            "warnings": run.rk4_checks.iter().filter_map(|c| c.warning()).collect::<Vec<_>>(),
        }),
    };
    if outputs == RunOutputs::SummaryOnly {
        dir.write_json("summary.json", "curving summary", &summary)?;
        return Ok(summary);
    }
    // time histories
    let mut cols = vec![
        Column::new("t", "s"),
        Column::scaled(
            "s_lead",
            units.label(Quantity::Length),
            units.factor_to_si(Quantity::Length),
        ),
    ];
    for n in &run.state_names {
        let q = state_quantity(n);
        cols.push(Column::scaled(
            n.clone(),
            units.label(q),
            units.factor_to_si(q),
        ));
    }
    for (n, q) in run.channel_names.iter().zip(&run.channel_quantities) {
        cols.push(match display_quantity(*q) {
            Some(q) => Column::scaled(n.clone(), units.label(q), units.factor_to_si(q)),
            None => Column::new(n.clone(), ""),
        });
    }
    // contact work per truck (its wheels' sum) and of the vehicle (all wheels)
    let wq = Quantity::WorkPerDistance;
    for tr in &run.parts.truck_names {
        cols.push(Column::scaled(
            format!("{tr}.work"),
            units.label(wq),
            units.factor_to_si(wq),
        ));
    }
    cols.push(Column::scaled(
        "vehicle.work",
        units.label(wq),
        units.factor_to_si(wq),
    ));
    let mut hist = TimeHistory::new(cols).map_err(CliError::Output)?;
    for (i, &ti) in t.iter().enumerate() {
        let mut row = vec![ti, run.lead_s(ti)];
        row.extend_from_slice(&run.states[i]);
        row.extend_from_slice(&run.channels[i]);
        row.extend(work_groups.iter().map(|g| group_sum(g, &run.channels[i])));
        hist.push_row(&row).map_err(CliError::Output)?;
    }
    // the figures are drawn, and every file written, in parallel at the end
    let mut figures: Vec<(&str, &str, Figure)> = Vec::new();
    // plots
    let spans = section_spans(run);
    let lu = units.label(Quantity::SmallLength);
    let mut exc = Panel::new(
        "Wheelset lateral excursions (towards the outer rail)",
        "time [s]",
        format!("excursion [{lu}]"),
    );
    let mut aoa = Panel::new(
        "Wheelset angles of attack",
        "time [s]",
        "angle of attack [deg]",
    );
    for w in &ws_names {
        let iy = run.state(&format!("{w}.y")).unwrap_or(0);
        let ip = run.state(&format!("{w}.yaw")).unwrap_or(0);
        exc = exc.series_xy(
            w.clone(),
            t,
            &series(run, |_, s| f(outer * s[iy], Quantity::SmallLength)),
        );
        aoa = aoa.series_xy(
            w.clone(),
            t,
            &series(run, |_, s| (outer * s[ip]).to_degrees()),
        );
    }
    let mut fig1 = Figure::new("Wheelset excursions and angles of attack (cf. report Figure 3.1)")
        .panel(exc)
        .panel(aoa);
    let fu = units.label(Quantity::Force);
    let wu = units.label(Quantity::WorkPerDistance);
    let force = Panel::new(
        "Leading outer (flanging) wheel lateral force",
        "time [s]",
        format!("force [{fu}]"),
    )
    .series_xy(
        format!("{lead_ws} outer wheel"),
        t,
        &lat.iter()
            .map(|v| f(*v, Quantity::Force))
            .collect::<Vec<_>>(),
    )
    .series_xy(
        format!("low-pass {} Hz", lp.cutoff_hz()),
        t,
        &lp.at_times(&lat_lp, t)
            .iter()
            .map(|v| f(*v, Quantity::Force))
            .collect::<Vec<_>>(),
    );
    let work = Panel::new("Contact work", "time [s]", format!("work [{wu}]"))
        .series_xy(
            "leading outer wheel",
            t,
            &work_lo
                .iter()
                .map(|v| f(*v, Quantity::WorkPerDistance))
                .collect::<Vec<_>>(),
        )
        .series_xy(
            "front truck",
            t,
            &work_truck
                .iter()
                .map(|v| f(*v, Quantity::WorkPerDistance))
                .collect::<Vec<_>>(),
        )
        .series_xy(
            "vehicle",
            t,
            &work_veh
                .iter()
                .map(|v| f(*v, Quantity::WorkPerDistance))
                .collect::<Vec<_>>(),
        );
    let mut fig2 =
        Figure::new("Flanging wheel lateral force and contact work (cf. report Figure 3.2)")
            .panel(force)
            .panel(work);
    for (a, b, l) in &spans {
        fig1 = fig1.span(*a, *b, l.clone());
        fig2 = fig2.span(*a, *b, l.clone());
    }
    // the steady window, where it lies within the run
    if window_start >= t[0] && window_end > window_start {
        for (x, label) in [(window_start, "steady window"), (window_end, "")] {
            fig1 = fig1.marker(x, label);
            fig2 = fig2.marker(x, label);
        }
    }
    figures.push((
        "excursions",
        "wheelset excursions and angles of attack",
        fig1,
    ));
    figures.push((
        "flanging_force_and_work",
        "flanging wheel force and contact work",
        fig2,
    ));
    // running safety: each wheelset's outer-wheel L/V against its Nadal limit, and its inner
    // wheel's vertical force (the unloading side in a curve at cant deficiency)
    let inner_side = if outer > 0.0 { "right" } else { "left" };
    let outer_index = usize::from(outer <= 0.0);
    let nadal = run.parts.nadal_limit[outer_index];
    let mut lv_panel = Panel::new("L/V of each wheelset's outer wheel", "time [s]", "L/V [1]");
    let mut q_panel = Panel::new(
        "Vertical force of each wheelset's inner wheel",
        "time [s]",
        format!("force [{}]", units.label(Quantity::Force)),
    );
    for w in &ws_names {
        let lv = ch(run, &format!("{w}.contact.{outer_side}.l_over_v"))?;
        let q = ch(run, &format!("{w}.contact.{inner_side}.vertical_force"))?;
        lv_panel = lv_panel.series_xy(w.clone(), t, &series(run, |c, _| c[lv]));
        q_panel = q_panel.series_xy(w.clone(), t, &series(run, |c, _| f(c[q], Quantity::Force)));
    }
    if nadal > 0.0 {
        let ends = [t[0], t[t.len() - 1]];
        lv_panel = lv_panel.series_xy(format!("Nadal limit {nadal:.2}"), &ends, &[nadal, nadal]);
    }
    let mut fig3 = Figure::new("Running safety: L/V and wheel unloading")
        .panel(lv_panel)
        .panel(q_panel);
    for (a, b, l) in &spans {
        fig3 = fig3.span(*a, *b, l.clone());
    }
    figures.push((
        "running_safety",
        "outer-wheel L/V against Nadal's limit, inner-wheel vertical force",
        fig3,
    ));
    // the centre plates' torques, where the car has friction there (banded or stick-slip)
    let plates: Vec<(String, usize)> = run
        .channel_names
        .iter()
        .enumerate()
        .filter(|(_, n)| n.ends_with(".centre_plate.friction"))
        .map(|(i, n)| (n.trim_end_matches(".centre_plate.friction").to_string(), i))
        .collect();
    if !plates.is_empty() {
        let mu = units.label(Quantity::Moment);
        let mut panel = Panel::new(
            "Centre-plate friction torque (acting on the truck as minus this)",
            "time [s]",
            format!("torque [{mu}]"),
        );
        for (truck, i) in &plates {
            panel = panel.series_xy(
                truck.clone(),
                t,
                &series(run, |c, _| f(c[*i], Quantity::Moment)),
            );
        }
        let mut fig4 = Figure::new("Centre-plate friction").panel(panel);
        for (a, b, l) in &spans {
            fig4 = fig4.span(*a, *b, l.clone());
        }
        figures.push((
            "centre_plate",
            "centre-plate friction torque of each truck",
            fig4,
        ));
    }
    let mut jobs = dir.history_jobs(
        "history.csv",
        "time histories: every state, every wheel's forces, mode and contact work, and the \
         contact work of each truck and of the vehicle",
        &hist,
    );
    let summary_ref = &summary;
    jobs.push(crate::output::FileJob {
        name: "summary.json".into(),
        description: "curving summary".into(),
        write: Box::new(move |p: &std::path::Path| {
            crate::output::write_json_pretty(p, summary_ref)
        }),
    });
    for (stem, description, fig) in &figures {
        jobs.extend(crate::output::figure_jobs(stem, description, fig));
    }
    dir.write_all(jobs)?;
    Ok(summary)
}

/// Time spans during which the leading wheelset is on each track section.
fn section_spans(run: &RunData) -> Vec<(f64, f64, String)> {
    let t_end = run.times.last().copied().unwrap_or(0.0);
    let mut out = Vec::new();
    let mut s_prev = 0.0;
    let names = run.track.spec().sections.iter().map(|s| s.label());
    for (end, name) in run.track.section_ends().iter().zip(names) {
        let t0 = ((s_prev - run.scenario.lead_start) / run.scenario.speed).max(0.0);
        let t1 = ((end - run.scenario.lead_start) / run.scenario.speed).min(t_end);
        if t1 > t0 {
            out.push((t0, t1, name.to_string()));
        }
        s_prev = *end;
    }
    out
}

/// Print the summary as a table.
pub fn print_summary(s: &Summary) {
    let l = &s.unit_labels;
    let fu = l["force"].as_str().unwrap_or("");
    let wu = l["work_per_distance"].as_str().unwrap_or("");
    let lu = l["lateral_excursion"].as_str().unwrap_or("");
    let hz = s.lowpass["cutoff_hz"].as_f64().unwrap_or(0.0);
    println!(
        "\n{:<40} {:>12} {:>12} {:>8} {:>12} {:>8}",
        "quantity",
        "steady",
        "peak",
        "t_peak",
        format!("peak {hz} Hz"),
        "t_peak"
    );
    let row = |n: &str, v: &SteadyPeak, u: &str| {
        println!(
            "{:<40} {:>12.1} {:>12.1} {:>8.3} {:>12.1} {:>8.3}",
            format!("{n} [{u}]"),
            v.steady_state,
            v.peak,
            v.t_peak,
            v.peak_lowpass,
            v.t_peak_lowpass
        )
    };
    row(
        "flanging wheel lateral force",
        &s.flanging_wheel.lateral_force,
        fu,
    );
    row(
        "leading outer wheel work",
        &s.contact_work.leading_outer_wheel,
        wu,
    );
    row("front truck work", &s.contact_work.front_truck, wu);
    row("vehicle work", &s.contact_work.vehicle, wu);
    println!(
        "\n{:<8} {:>16} {:>16}",
        "wheelset",
        format!("excursion [{lu}]"),
        "attack [deg]"
    );
    for w in &s.wheelsets {
        println!(
            "{:<8} {:>16.4} {:>16.4}",
            w.name, w.lateral_excursion_ss, w.angle_of_attack_ss_deg
        );
    }
    let filtered = format!("(the same, forces low-pass filtered at {hz} Hz)");
    for (title, pick) in [("(maxima over the run)", false), (filtered.as_str(), true)] {
        println!(
            "\n{:<8} {:>18} {:>8} {:>18} {:>11} {:>12}   {title}",
            "wheelset",
            format!("lateral [{fu}]"),
            "L/V",
            format!("track shift [{fu}]"),
            "unloading",
            "L/V / Nadal"
        );
        for w in &s.wheelsets {
            let m = if pick { &w.maxima_lowpass } else { &w.maxima };
            println!(
                "{:<8} {:>18.1} {:>8.3} {:>18.1} {:>11.3} {:>12.3}",
                w.name,
                m.lateral_force,
                m.l_over_v,
                m.track_shift_force,
                m.unloading,
                m.nadal_ratio
            );
        }
    }
    if let Some(w0) = s.wheelsets.first() {
        println!(
            "\n{:<8} {:>18} {:>18} {:>12} {:>10}   (filtered forces, means over {:.3} {})",
            "wheelset",
            format!("track shift [{fu}]"),
            format!("Prud'homme [{fu}]"),
            "ratio",
            "L/V",
            w0.sliding_mean_2m.window,
            l["distance"].as_str().unwrap_or("")
        );
    }
    for w in &s.wheelsets {
        let m = &w.sliding_mean_2m;
        println!(
            "{:<8} {:>18.1} {:>18.1} {:>12.3} {:>10.3}",
            w.name, m.track_shift_force, m.prudhomme_limit, m.prudhomme_ratio, m.l_over_v
        );
    }
    println!(
        "\n{:<8} {:>11} {:>12} {:>20} {:>14} {:>16}   (lift: elastic contact only)",
        "wheelset",
        "lifted [s]",
        format!("lift [{}]", l["lateral_excursion"].as_str().unwrap_or("")),
        format!("flange only [{}]", l["distance"].as_str().unwrap_or("")),
        "axle-sum L/V",
        "Weinstock limit"
    );
    for w in &s.wheelsets {
        let m = &w.flight_and_climb;
        println!(
            "{:<8} {:>11.4} {:>12.4} {:>20.2} {:>14.3} {:>16.3}",
            w.name,
            m.lifted_time_s,
            m.lift_height,
            m.flange_only_distance,
            m.axle_sum_l_over_v,
            m.weinstock_limit
        );
    }
    println!("\ncontact events:");
    for e in &s.events {
        println!(
            "  t = {:7.4} s  s = {:7.2}  {} {} ({}) {} -> {}",
            e.t, e.s, e.wheelset, e.wheel, e.wheel_role, e.from, e.to
        );
    }
    println!("steady state settled: {}", s.steady_state["settled"]);
}
