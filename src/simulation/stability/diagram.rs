//! `dycurv stability --nonlinear --speed-step`: the continuation's arguments, its run and its
//! outputs (`bifurcation.csv`, `bifurcation.json`, the diagram `bifurcation.png/svg`).

use super::continuation::{
    down_branch, nonlinear_critical_speed, up_branch, Branch, BranchKind, BranchPoint,
    AMPLITUDE_TAIL, DOWN_START_OFFSET, ON_BRANCH_FRACTION, OUTPUT_INTERVAL, RTOL, UP_PERTURBATION,
};
use crate::commands::{BranchesArg, StabilityArgs};
use crate::error::CliError;
use crate::output::{Column, Figure, Panel, RunDir, TimeHistory};
use dycurv_multibody::units::{Quantity, UnitSystem};
use serde_json::json;

/// Default dwell per speed (s), DYTSI's examples'.
pub const DEFAULT_DWELL: f64 = 10.0;

/// The continuation's speeds (m/s, increasing), dwell and branches, checked.
#[derive(Debug, Clone)]
pub struct ContinuationPlan {
    /// Speeds (m/s), from the lowest listed to the highest in the step.
    pub speeds: Vec<f64>,
    /// Step (m/s).
    pub step: f64,
    /// Seconds per speed.
    pub dwell: f64,
    /// Which branches.
    pub branches: BranchesArg,
}

/// The plan of `args` over the sorted `speeds` (m/s), or a usage error: a positive step no
/// wider than the range, a positive dwell longer than the amplitude window, two different
/// speeds, and the simulated time within the limits.
pub fn plan(
    args: &StabilityArgs,
    speeds: &[f64],
    units: UnitSystem,
) -> Result<Option<ContinuationPlan>, CliError> {
    let Some(m) = &args.speed_step else {
        return Ok(None);
    };
    let step = m.to_si(Quantity::VehicleSpeed, units, "speed-step")?;
    let (lo, hi) = match (speeds.first(), speeds.last()) {
        (Some(&lo), Some(&hi)) if hi > lo => (lo, hi),
        _ => {
            return Err(CliError::Usage(
                "--speed-step needs two different speeds in --speeds (the continuation runs \
                 between the lowest and the highest)"
                    .into(),
            ))
        }
    };
    if !(step.is_finite() && step > 0.0 && step <= hi - lo) {
        return Err(CliError::Usage(format!(
            "--speed-step {m}: must be positive and at most the range of --speeds"
        )));
    }
    let dwell = args.dwell.unwrap_or(DEFAULT_DWELL);
    if !(dwell.is_finite() && dwell > AMPLITUDE_TAIL) {
        return Err(CliError::Usage(format!(
            "--dwell {dwell}: must be longer than the {AMPLITUDE_TAIL} s the amplitude is measured over"
        )));
    }
    let n = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    let grid: Vec<f64> = (0..n).map(|k| lo + step * k as f64).collect();
    let branches = match args.branches {
        BranchesArg::Both => 2.0,
        _ => 1.0,
    };
    // each dwell is a run of its own: its simulated time and the number of runs are limited
    crate::limits::check(
        crate::limits::MAX_DURATION,
        dwell,
        "--dwell",
        "the simulated time of each speed",
    )?;
    crate::limits::check(
        crate::limits::MAX_CASES,
        branches * n as f64,
        "--speed-step",
        &format!("{n} speeds on {branches} branch(es)"),
    )?;
    // each dwell's samples are held only while it runs
    crate::limits::check(
        crate::limits::MAX_SAMPLES,
        dwell / OUTPUT_INTERVAL,
        "--dwell",
        &format!("{dwell} s sampled every {OUTPUT_INTERVAL} s"),
    )?;
    Ok(Some(ContinuationPlan {
        speeds: grid,
        step,
        dwell,
        branches: args.branches,
    }))
}

/// Runs the plan's branches on `args.model`, writes the outputs into `dir` and prints the
/// result; a failure of a branch's solver is returned after everything traced is written.
pub fn run(
    dir: &mut RunDir,
    args: &StabilityArgs,
    units: UnitSystem,
    plan: &ContinuationPlan,
    linear_critical: Option<f64>,
) -> Result<(), CliError> {
    let vu = units.unit(Quantity::VehicleSpeed);
    let su = units.unit(Quantity::SmallLength);
    let progress = |kind: BranchKind, p: &BranchPoint| {
        let a = p.amplitudes.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "continuation {} {:.2} {}: largest wheelset amplitude {:.3} {}",
            kind.name(),
            p.speed / vu.factor_to_si,
            vu.label,
            a / su.factor_to_si,
            su.label
        );
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut branches = Vec::new();
    if plan.branches != BranchesArg::Down {
        eprintln!(
            "continuation up: {} speeds, {} s each, on {threads} threads",
            plan.speeds.len(),
            plan.dwell
        );
        branches.push(up_branch(
            &args.model,
            &plan.speeds,
            plan.dwell,
            &args.set,
            threads,
            &progress,
        ));
    }
    if plan.branches != BranchesArg::Up {
        eprintln!(
            "continuation down: {} speeds, {} s each",
            plan.speeds.len(),
            plan.dwell
        );
        branches.push(down_branch(
            &args.model,
            &plan.speeds,
            plan.dwell,
            &args.set,
            &progress,
        ));
    }
    let nonlinear = branches
        .iter()
        .find(|b| b.kind == BranchKind::Down)
        .and_then(|b| nonlinear_critical_speed(&b.points));
    write(dir, units, plan, &branches, nonlinear, linear_critical)?;
    match nonlinear {
        Some(v) => println!(
            "nonlinear critical speed (continuation down, {} s per {:.3} {} step): {:.2} {} ({:.3} m/s)",
            plan.dwell,
            plan.step / vu.factor_to_si,
            vu.label,
            v / vu.factor_to_si,
            vu.label,
            v
        ),
        None if plan.branches != BranchesArg::Up => {
            println!("nonlinear critical speed: no hunting limit cycle on the down branch")
        }
        None => {}
    }
    for b in branches {
        if let Some((v, e)) = b.failure {
            eprintln!(
                "continuation {} stopped at {:.2} {}: {e}",
                b.kind.name(),
                v / vu.factor_to_si,
                vu.label
            );
            return Err(e);
        }
    }
    Ok(())
}

fn write(
    dir: &mut RunDir,
    units: UnitSystem,
    plan: &ContinuationPlan,
    branches: &[Branch],
    nonlinear: Option<f64>,
    linear: Option<f64>,
) -> Result<(), CliError> {
    let vu = units.unit(Quantity::VehicleSpeed);
    let su = units.unit(Quantity::SmallLength);
    let n_ws = branches
        .iter()
        .flat_map(|b| b.points.first())
        .map(|p| p.amplitudes.len())
        .max()
        .unwrap_or(0);
    let mut cols = vec![
        Column::scaled("speed", vu.label, vu.factor_to_si),
        Column::new("branch", "1"),
    ];
    for k in 0..n_ws {
        cols.push(Column::scaled(
            format!("ws{}.amplitude", k + 1),
            su.label,
            su.factor_to_si,
        ));
    }
    cols.push(Column::new("contact_events", "1"));
    let mut th = TimeHistory::new(cols)?;
    for b in branches {
        for p in &b.points {
            let mut row = vec![p.speed, f64::from(u8::from(b.kind == BranchKind::Down))];
            row.extend(p.amplitudes.iter().copied());
            row.push(p.events as f64);
            th.push_row(&row)?;
        }
    }
    dir.write_csv(
        "bifurcation.csv",
        "continuation: each wheelset's hunting amplitude (half peak-to-peak over the last 2 s of a dwell) per speed; branch 0 up, 1 down",
        &th,
    )?;
    let doc = json!({
        "units": units.name(),
        "speed_unit": vu.label,
        "rule": format!(
            "stepped continuation, {} s per speed; down branch from every wheelset displaced {} m at the highest speed, each speed from the last state; \
             up branch from the car at rest with the leading wheelset displaced {} m at every speed; amplitude: half peak-to-peak lateral displacement over the \
             last {AMPLITUDE_TAIL} s of a dwell; nonlinear critical speed: the lowest speed of the down branch before its largest amplitude falls below \
             {ON_BRANCH_FRACTION} of the branch's largest; CVODE BDF, rtol {RTOL}",
            plan.dwell, DOWN_START_OFFSET, UP_PERTURBATION
        ),
        "dwell_s": plan.dwell,
        "speed_step": plan.step / vu.factor_to_si,
        "nonlinear_critical_speed": nonlinear.map(|v| v / vu.factor_to_si),
        "nonlinear_critical_speed_m_per_s": nonlinear,
        "linear_critical_speed": linear.map(|v| v / vu.factor_to_si),
        "linear_critical_speed_m_per_s": linear,
        "branches": branches.iter().map(|b| json!({
            "branch": b.kind.name(),
            "completed": b.failure.is_none(),
            "failure": b.failure.as_ref().map(|(v, e)| json!({
                "speed": v / vu.factor_to_si,
                "speed_m_per_s": v,
                "error": e.to_string(),
            })),
            "points": b.points.iter().map(|p| json!({
                "speed": p.speed / vu.factor_to_si,
                "speed_m_per_s": p.speed,
                "amplitudes_m": p.amplitudes,
                "contact_events": p.events,
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    dir.write_json(
        "bifurcation.json",
        "continuation: branches, amplitudes per wheelset and speed, nonlinear and linear critical speeds",
        &doc,
    )?;
    let mut panel = Panel::new(
        "Hunting limit cycles: up branch (points) and down branch (lines)",
        format!("speed [{}]", vu.label),
        format!("wheelset amplitude [{}]", su.label),
    );
    for b in branches {
        for k in 0..n_ws {
            let pts: Vec<(f64, f64)> = b
                .points
                .iter()
                .filter_map(|p| {
                    p.amplitudes
                        .get(k)
                        .map(|a| (p.speed / vu.factor_to_si, a / su.factor_to_si))
                })
                .collect();
            let name = format!("ws{} {}", k + 1, b.kind.name());
            panel = match b.kind {
                BranchKind::Up => panel.points(name, pts, Vec::new()),
                BranchKind::Down => panel.series(name, pts),
            };
        }
    }
    if let Some(v) = nonlinear {
        panel = panel.marker(v / vu.factor_to_si, "nonlinear critical speed");
    }
    if let Some(v) = linear {
        panel = panel.marker(v / vu.factor_to_si, "linear critical speed");
    }
    let fig = Figure::new("Bifurcation diagram (stepped continuation)").panel(panel);
    dir.write_figure(
        "bifurcation",
        "bifurcation diagram: each wheelset's hunting amplitude against speed, up and down branches, critical speeds marked",
        &fig,
    )?;
    Ok(())
}
