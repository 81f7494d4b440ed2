//! `dycurv run`: one transient simulation with its summary, time histories and plots.

use super::{choose_solver, prepare, scenario, summary, RunData, RK4_AUTO_SAFETY};
use crate::commands::RunArgs;
use crate::error::CliError;
use crate::output::Progress;
use crate::output::RunDir;
use dycurv_multibody::units::UnitSystem;
use dycurv_solvers::StepSchedule;
use std::path::{Path, PathBuf};

/// Default scenario when none is given.
pub const DEFAULT_SCENARIO: &str = "models/scenarios/curve-entry-10deg.ron";

/// The scenario a run of `model` uses when none is given: [`DEFAULT_SCENARIO`] relative to the
/// working directory if it is there (the README's commands, run from the project folder),
/// otherwise the same file beside the model (`<model folder>/scenarios/curve-entry-10deg.ron`,
/// so that a shipped model named by any path finds it). When neither exists it returns
/// [`DEFAULT_SCENARIO`], whose loading then fails naming that file.
pub fn default_scenario(model: &Path) -> PathBuf {
    let here = PathBuf::from(DEFAULT_SCENARIO);
    if here.is_file() {
        return here;
    }
    let file = Path::new(DEFAULT_SCENARIO)
        .file_name()
        .unwrap_or_default()
        .to_owned();
    match model.parent() {
        Some(dir) if dir.join("scenarios").join(&file).is_file() => {
            dir.join("scenarios").join(file)
        }
        _ => here,
    }
}

/// Entry point of `dycurv run`.
pub fn run_main(args: &RunArgs) -> Result<(), CliError> {
    let scn_path = args
        .scenario
        .clone()
        .unwrap_or_else(|| default_scenario(&args.model));
    let scn = scenario::load(&scn_path)?;
    let vehicle = dycurv_rail::topology::VehicleFile::load(&args.model)
        .map_err(|e| CliError::Input(Box::new(e)))?;
    // the --set paths and numbers are checked before any output folder exists
    super::overrides::apply(&vehicle, &args.set, &args.model)?;
    let scn = super::overrides::with_scenario_overrides(&scn, &args.set)?;
    let units = args.units.map(UnitSystem::from).unwrap_or(vehicle.units());
    let solver = choose_solver(&scn, args.solver);
    let rk4_schedule = args.rk4_schedule()?;
    if (rk4_schedule.is_some() || args.rk4_step_auto)
        && solver != crate::commands::SolverChoice::Rk4
    {
        return Err(CliError::Usage(format!(
            "--rk4-step and --rk4-step-auto apply to --solver rk4 only (this run uses {solver:?})"
        )));
    }
    if solver == crate::commands::SolverChoice::Rk4 && !args.rk4_step_auto {
        super::check_rk4_work(scn.def.duration, rk4_schedule.as_ref(), "--rk4-step")?;
    }
    let out = args.out_dir();
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    // the run is prepared (the vehicle built) before any output folder exists, so that
    // invalid model data (a negative stiffness, an unknown body) is bad input with no folder
    // left behind
    let duration = scn.def.duration;
    let mut prepared = prepare(&args.model, scn, solver, None)?;
    let formats = args.format.formats()?;
    let mut dir = RunDir::create(&out, command)?;
    dir.set_formats(formats);
    dir.set_metadata("model", args.model.display().to_string());
    dir.set_metadata("scenario", scn_path.display().to_string());
    dir.set_metadata("units", units.name());
    super::overrides::record(&mut dir, &args.set);
    // everything after the folder exists ends it: an error here (the RK4 step's eigenvalues,
    // the solver setup, writing the outputs) is named in INCOMPLETE, the files written kept
    let outcome = (|| -> Result<RunData, CliError> {
        let mut progress = Progress::new("simulating", duration, "s");
        let mut cb = |t: f64| progress.set(t);
        let schedule = if args.rk4_step_auto {
            let (h, check) = prepared.stable_rk4_step(RK4_AUTO_SAFETY)?;
            super::check_rk4_work(duration, Some(&StepSchedule::Fixed(h)), "--rk4-step-auto")?;
            eprintln!(
                "RK4 step {:.4} ms: {RK4_AUTO_SAFETY} of the stability bound {:.4} ms at t = 0 \
                 (eigenvalue {:.1} {:+.1}i 1/s, mostly {})",
                h * 1e3,
                check.bound_s.unwrap_or(f64::NAN) * 1e3,
                check.limiting_eigenvalue.map_or(f64::NAN, |e| e[0]),
                check.limiting_eigenvalue.map_or(f64::NAN, |e| e[1]),
                check.limiting_state.as_deref().unwrap_or("?")
            );
            Some(StepSchedule::Fixed(h))
        } else {
            rk4_schedule
        };
        let result = prepared.solve(schedule, Some(&mut cb))?;
        let run = prepared.finish(result)?;
        progress.finish();
        for w in run.rk4_checks.iter().filter_map(|c| c.warning()) {
            eprintln!("warning: {w}");
        }
        dir.set_metadata("solver", run.result.solver);
        let s = summary::write_outputs(&run, units, &mut dir, &args.model.display().to_string())?;
        summary::print_summary(&s);
        Ok(run)
    })();
    let run = match outcome {
        Ok(run) => run,
        Err(e) => return crate::commands::finish_dir(dir, Err(e)),
    };
    match &run.result.error {
        None => {
            let p = dir.finish()?;
            println!("\nresults in {}", p.display());
            Ok(())
        }
        Some(e) => {
            let msg = format!("{e}");
            dir.fail(&msg)?;
            let stiff = run
                .stiffest
                .as_ref()
                .map(|s| {
                    format!(
                        ", stiffest state {} (eigenvalue {:.3e} {:+.3e}i 1/s)",
                        s.state, s.eigenvalue[0], s.eigenvalue[1]
                    )
                })
                .unwrap_or_default();
            Err(CliError::Solver {
                context: format!(
                    "{} at t = {:.6} s in mode {}{stiff}",
                    run.result.solver, e.t, e.mode
                ),
                source: Box::new(e.clone()),
            })
        }
    }
}
