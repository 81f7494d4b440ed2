//! The bifurcation diagram of hunting on tangent track by stepped continuation in speed:
//! the limit-cycle amplitude of every wheelset against speed, on a branch traced down from a
//! hunting limit cycle and on a branch traced up from the centred car.
//!
//! - **Down branch**: at the highest speed the car starts with every wheelset displaced by
//!   [`DOWN_START_OFFSET`] and runs `dwell` seconds; then the speed steps down by `step`, and
//!   each speed runs `dwell` seconds from the state the last one ended in (the spin
//!   perturbations kept: each wheelset's spin rate is moved by the change of the rolling rate).
//!   Below the nonlinear critical speed the limit cycle cannot persist and the amplitude
//!   collapses.
//! - **Up branch**: every speed from the car at rest with its leading wheelset displaced by
//!   [`UP_PERTURBATION`], `dwell` seconds each; the speeds are independent and run in parallel
//!   on the machine's cores. Above the linear critical speed the small perturbation grows into
//!   the limit cycle.
//!
//! A speed's amplitude of a wheelset is half the peak-to-peak range of its lateral
//! displacement over the last [`AMPLITUDE_TAIL`] seconds of the dwell. The nonlinear critical
//! speed is the lowest speed of the down branch reached while its largest amplitude stays at
//! least [`ON_BRANCH_FRACTION`] of the branch's largest ([`nonlinear_critical_speed`]).
//!
//! This is the time-domain continuation DYTSI's bifurcation driver makes (`StartingValues
//! type="first"` down, `type="all"` up), so the two programs' diagrams compare point by point
//! with the same dwell and step.

use super::{cvode_run, tangent_vehicle, time_domain_options, START_STATION};
use crate::error::CliError;
use crate::simulation::overrides::Override;
use dycurv_multibody::assembly::JacobianMode;
use dycurv_multibody::{MbsSystem, SpeedProfile};
use dycurv_rail::vehicle;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Lateral displacement (m) of every wheelset at the start of the down branch.
pub const DOWN_START_OFFSET: f64 = 0.005;
/// Lateral displacement (m) of the leading wheelset at the start of each up-branch speed
/// (DYTSI's shipped straight-track sweep: 0.1 mm).
pub const UP_PERTURBATION: f64 = 1e-4;
/// The amplitude is measured over the last this many seconds of each dwell (s).
pub const AMPLITUDE_TAIL: f64 = 2.0;
/// A speed is on the hunting branch while its largest amplitude is at least this fraction of
/// the branch's largest.
pub const ON_BRANCH_FRACTION: f64 = 0.1;
/// Output interval of the continuation runs (s): 25 samples per period at 20 Hz.
pub const OUTPUT_INTERVAL: f64 = 0.002;
/// Relative tolerance of the continuation runs.
pub const RTOL: f64 = 1e-6;

/// Which branch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BranchKind {
    /// From the centred car, each speed on its own.
    Up,
    /// From a limit cycle at the highest speed, each speed from the last.
    Down,
}

impl BranchKind {
    /// `"up"` or `"down"`.
    pub fn name(self) -> &'static str {
        match self {
            BranchKind::Up => "up",
            BranchKind::Down => "down",
        }
    }
}

/// One speed of a branch.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchPoint {
    /// Speed (m/s).
    pub speed: f64,
    /// Each wheelset's amplitude (m), in the vehicle's wheelset order.
    pub amplitudes: Vec<f64>,
    /// Contact events during the dwell.
    pub events: usize,
}

/// A traced branch, up to a solver failure if there was one.
#[derive(Debug)]
pub struct Branch {
    /// Which branch.
    pub kind: BranchKind,
    /// Its speeds, in the order traced (down: decreasing; up: increasing).
    pub points: Vec<BranchPoint>,
    /// The speed (m/s) whose run failed and the failure; the points before it are kept (on
    /// the up branch, every other speed is kept as well).
    pub failure: Option<(f64, CliError)>,
}

/// The nonlinear critical speed of a down branch (see the module docs); `None` when the
/// branch is empty or never hunted.
pub fn nonlinear_critical_speed(points: &[BranchPoint]) -> Option<f64> {
    let largest = |p: &BranchPoint| p.amplitudes.iter().copied().fold(0.0, f64::max);
    let top = points.iter().map(largest).fold(0.0, f64::max);
    if top <= 0.0 {
        return None;
    }
    points
        .iter()
        .take_while(|p| largest(p) >= ON_BRANCH_FRACTION * top)
        .last()
        .map(|p| p.speed)
}

/// Half the peak-to-peak range of component `i` over the samples at `t >= t_from`.
fn amplitude(r: &dycurv_solvers::SimResult, i: usize, t_from: f64) -> f64 {
    let (t, y) = (r.trajectory.times(), r.trajectory.component(i));
    let (lo, hi) = t
        .iter()
        .zip(&y)
        .filter(|(t, _)| **t >= t_from - 1e-9)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, y)| {
            (lo.min(*y), hi.max(*y))
        });
    if hi >= lo {
        0.5 * (hi - lo)
    } else {
        0.0
    }
}

/// The spin states of the vehicle a dwell ran: each wheelset's spin-rate index and wheel
/// radius.
struct Layout {
    spin: Vec<(usize, f64)>,
}

/// One dwell at `speed` from `x0` (or, for `None`, from the car at rest with `offsets`
/// added to its wheelsets' lateral displacements): the point, the final state and the
/// layout; a solver failure is the error.
fn dwell_at(
    vehicle_path: &Path,
    speed: f64,
    dwell: f64,
    x0: Option<Vec<f64>>,
    offsets: &dyn Fn(usize) -> f64,
    overrides: &[Override],
) -> Result<(BranchPoint, Vec<f64>, Layout), CliError> {
    let (model, parts) = tangent_vehicle(
        vehicle_path,
        SpeedProfile::Constant(speed),
        START_STATION,
        false,
        overrides,
    )?;
    let lateral = parts
        .wheelsets
        .iter()
        .map(|&w| {
            model
                .q_index(w, dycurv_multibody::Dir::Y)
                .ok_or_else(|| CliError::Internal("a wheelset has no lateral freedom".into()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let spin = parts
        .wheelsets
        .iter()
        .zip(&parts.wheel_radius)
        .filter_map(|(&w, &r)| model.spin_index(w).map(|i| (i, r)))
        .collect();
    let (model, x0) = match x0 {
        Some(x) => (model, x),
        None => {
            let x = vehicle::centred_state(&model, &parts, speed);
            let mut sys = MbsSystem::new(model, JacobianMode::Dense);
            sys.model_mut()
                .init_modes(0.0, &x)
                .map_err(|e| CliError::Internal(format!("initial modes: {e}")))?;
            let mut x = crate::simulation::at_rest(&mut sys, &parts, x)?;
            for (k, &i) in lateral.iter().enumerate() {
                x[i] += offsets(k);
            }
            (sys.into_model(), x)
        }
    };
    // BDF order 2, the highest A-stable one: the wheelsets' bounce on the elastic contact
    // (some 270 Hz) is damped only by the creep (damping ratio 2e-5), and orders 3 to 5
    // amplify it once the steps grow long
    let options = time_domain_options(dwell, RTOL, OUTPUT_INTERVAL, Some(2));
    let (_, r) = cvode_run(model, &x0, options, "initial modes")?;
    if let Some(e) = &r.error {
        return Err(CliError::Solver {
            context: format!(
                "continuation at {speed:.2} m/s: {} at t = {:.6} s of the dwell",
                r.solver, e.t
            ),
            source: Box::new(e.clone()),
        });
    }
    let t_from = dwell - AMPLITUDE_TAIL.min(dwell);
    let point = BranchPoint {
        speed,
        amplitudes: lateral.iter().map(|&i| amplitude(&r, i, t_from)).collect(),
        events: r.events.len(),
    };
    Ok((point, r.final_state.clone(), Layout { spin }))
}

/// The down branch over `speeds` (m/s, traced from the highest to the lowest), `dwell`
/// seconds each; `progress` is told each finished point.
pub fn down_branch(
    vehicle_path: &Path,
    speeds: &[f64],
    dwell: f64,
    overrides: &[Override],
    progress: &(dyn Fn(BranchKind, &BranchPoint) + Sync),
) -> Branch {
    let mut order = speeds.to_vec();
    order.sort_by(|a, b| b.total_cmp(a));
    let mut branch = Branch {
        kind: BranchKind::Down,
        points: Vec::new(),
        failure: None,
    };
    // the speed, final state and spin layout of the last dwell
    let mut last: Option<(f64, Vec<f64>, Layout)> = None;
    let start = |_k: usize| DOWN_START_OFFSET;
    for &v in &order {
        let x0 = last.take().map(|(v_prev, mut x, layout)| {
            // keep each wheelset's spin perturbation: move its spin rate by the change of
            // the rolling rate
            for (i, r) in layout.spin {
                x[i] += (v - v_prev) / r;
            }
            x
        });
        match dwell_at(vehicle_path, v, dwell, x0, &start, overrides) {
            Ok((p, x, layout)) => {
                progress(BranchKind::Down, &p);
                branch.points.push(p);
                last = Some((v, x, layout));
            }
            Err(e) => {
                branch.failure = Some((v, e));
                break;
            }
        }
    }
    branch
}

/// The up branch over `speeds` (m/s), `dwell` seconds each, on `threads` threads (each
/// speed on its own); `progress` is told each finished point, in the order they finish.
pub fn up_branch(
    vehicle_path: &Path,
    speeds: &[f64],
    dwell: f64,
    overrides: &[Override],
    threads: usize,
    progress: &(dyn Fn(BranchKind, &BranchPoint) + Sync),
) -> Branch {
    let mut order = speeds.to_vec();
    order.sort_by(f64::total_cmp);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, Result<BranchPoint, CliError>)>> = Mutex::new(Vec::new());
    let perturb = |k: usize| if k == 0 { UP_PERTURBATION } else { 0.0 };
    std::thread::scope(|s| {
        for _ in 0..threads.max(1).min(order.len().max(1)) {
            s.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(&v) = order.get(k) else { break };
                let r = dwell_at(vehicle_path, v, dwell, None, &perturb, overrides).map(|x| x.0);
                if let Ok(p) = &r {
                    progress(BranchKind::Up, p);
                }
                if let Ok(mut g) = results.lock() {
                    g.push((k, r));
                }
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_default();
    results.sort_by_key(|(k, _)| *k);
    let mut branch = Branch {
        kind: BranchKind::Up,
        points: Vec::new(),
        failure: None,
    };
    for (k, r) in results {
        match r {
            Ok(p) => branch.points.push(p),
            Err(e) => {
                // the lowest failing speed is reported; the others are kept
                if branch.failure.is_none() {
                    branch.failure = Some((order[k], e));
                }
            }
        }
    }
    branch
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(speed: f64, a: f64) -> BranchPoint {
        BranchPoint {
            speed,
            amplitudes: vec![a, 0.5 * a],
            events: 0,
        }
    }

    /// The branch holds while the amplitude is a tenth of its largest or more; the speed
    /// before the collapse is the critical one, not a later speed where it rises again.
    #[test]
    fn critical_speed_is_the_last_speed_before_the_collapse() {
        let pts = [
            point(100.0, 6e-3),
            point(99.0, 5e-3),
            point(98.0, 0.7e-3),
            point(97.0, 0.5e-3),
            point(96.0, 1e-3),
        ];
        assert_eq!(nonlinear_critical_speed(&pts), Some(98.0));
        assert_eq!(nonlinear_critical_speed(&[point(50.0, 0.0)]), None);
        assert_eq!(nonlinear_critical_speed(&[]), None);
    }
}
