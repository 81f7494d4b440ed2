//! `dycurv batch`: every model on every scenario, in parallel, with one results table.
//!
//! Every input file is read and checked, and every case (model x scenario x `--vary`
//! combination) built as its run will build it, before anything runs: a bad file or invalid
//! data in any case is bad input, exit 2, naming the file, the field and the case, and nothing
//! is written. Each case then runs as `dycurv run` would and writes its own
//! output folder `cases/<model>--<scenario>/`; a case whose solver fails keeps its results up
//! to the failure there (marked `INCOMPLETE`) and the batch goes on. The batch folder holds
//! `batch.csv`, `batch.json` and `batch.md`, one row per case, and the batch exits 3 if any
//! case failed.

use super::{choose_solver, scenario, simulate, summary};
use crate::commands::BatchArgs;
use crate::error::CliError;
use crate::output::RunDir;
use dycurv_multibody::units::UnitSystem;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// One row of the batch table (values in the batch's unit system).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchRow {
    /// Model file.
    pub model: String,
    /// Scenario file.
    pub scenario: String,
    /// The case's changes to the model's numbers (`--vary`), `PATH=VALUE; ...` in the model
    /// file's units; empty without `--vary`.
    pub parameters: String,
    /// Solver used.
    pub solver: String,
    /// `ok`, or `solver failure` / `error` with `message`.
    pub status: String,
    /// Whether the run settled in the main curve (see `summary.json`).
    pub settled: Option<bool>,
    /// Flanging wheel lateral force: steady, peak, time of the peak.
    pub force_steady: Option<f64>,
    /// Peak flanging wheel lateral force.
    pub force_peak: Option<f64>,
    /// Time of that peak (s).
    pub t_force_peak: Option<f64>,
    /// Peak of the low-pass filtered flanging wheel lateral force (the scenario's
    /// `lowpass_cutoff`, see `summary.json`'s `lowpass`).
    pub force_peak_lowpass: Option<f64>,
    /// Largest L/V of the flanging wheel.
    pub l_over_v_peak: Option<f64>,
    /// Largest derailment quotient (L/V over Nadal's limit) of any wheel over the run.
    pub nadal_ratio_max: Option<f64>,
    /// Largest ratio of a wheelset's 2 m mean track shift force (filtered forces) to
    /// Prud'homme's limit, over the wheelsets.
    pub prudhomme_ratio_max: Option<f64>,
    /// Leading outer wheel contact work: steady, peak.
    pub work_steady: Option<f64>,
    /// Peak leading outer wheel work.
    pub work_peak: Option<f64>,
    /// Vehicle contact work, steady.
    pub vehicle_work_steady: Option<f64>,
    /// First flange contact of the leading wheelset's outer wheel (s), if any.
    pub first_flange_contact: Option<f64>,
    /// Solver wall time (s).
    pub wall_time_s: Option<f64>,
    /// The case's output folder, relative to the batch folder.
    pub folder: String,
    /// Failure message, if any.
    pub message: String,
}

/// One case of a batch: a model on a scenario with the case's `--vary` values (in
/// `scenario.overrides`).
#[derive(Debug, Clone)]
pub struct Case {
    /// The vehicle file the case reads (a plan's copy of it, for a planned case).
    pub model: PathBuf,
    /// The vehicle file as the batch tables name it (as typed on the command line).
    pub model_label: String,
    /// The scenario with the case's overrides; its `path` is the file as typed (a planned
    /// case reads the plan's copy, checked to be the same bytes).
    pub scenario: scenario::Scenario,
    /// The case's folder under `cases/`.
    pub folder: String,
}

/// How every case of a batch runs and writes (the batch's options other than its files).
#[derive(Debug, Clone, Copy)]
pub struct CaseSettings {
    /// `--solver`.
    pub solver: Option<crate::commands::SolverChoice>,
    /// `--rk4-step-auto`.
    pub rk4_step_auto: bool,
    /// `--summary-only`.
    pub summary_only: bool,
    /// The unit system of the results.
    pub units: UnitSystem,
    /// The formats tables are written in.
    pub formats: crate::output::TableFormats,
}

impl Case {
    fn parameters(&self) -> String {
        super::overrides::labels(&self.scenario.overrides).join("; ")
    }
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "case".into())
}

/// Checks `args` and lists the batch's cases (every model on every scenario at every `--vary`
/// combination, in the tables' order) with the unit system of the results; every file is read
/// and checked, but no case is built yet ([`check_cases`]).
pub(crate) fn list_cases(args: &BatchArgs) -> Result<(Vec<Case>, UnitSystem), CliError> {
    if args.rk4_step_auto && args.solver != Some(crate::commands::SolverChoice::Rk4) {
        return Err(CliError::Usage(
            "--rk4-step-auto applies to --solver rk4 only".into(),
        ));
    }
    if args.jobs == Some(0) {
        return Err(CliError::Usage(
            "--jobs 0: at least one case must run at a time (without --jobs, as many run at a \
             time as there are CPUs)"
                .into(),
        ));
    }
    super::overrides::distinct_variations(&args.vary)?;
    let scenarios: Vec<PathBuf> = if args.scenarios.is_empty() {
        vec![super::command::default_scenario(&args.models[0])]
    } else {
        args.scenarios.clone()
    };
    // read and check every input first
    let mut first_units = None;
    for m in &args.models {
        let v = dycurv_rail::topology::VehicleFile::load(m)
            .map_err(|e| CliError::Input(Box::new(e)))?;
        // the files the model refers to (contact geometry) as well
        v.geometries(m).map_err(|e| CliError::Input(Box::new(e)))?;
        first_units.get_or_insert(v.units());
    }
    let scenarios: Vec<scenario::Scenario> = scenarios
        .iter()
        .map(|s| scenario::load(s))
        .collect::<Result<_, _>>()?;
    // the case count, from the list lengths before any combination is formed
    let n_cases = args
        .vary
        .iter()
        .map(|v| v.values.len() as f64)
        .product::<f64>()
        * args.models.len() as f64
        * scenarios.len() as f64;
    crate::limits::check(
        crate::limits::MAX_CASES,
        n_cases,
        "--vary",
        "every model on every scenario at every combination of the --vary values",
    )?;
    let combos = super::overrides::combinations(&args.vary);
    let units = args
        .units
        .map(UnitSystem::from)
        .unwrap_or_else(|| first_units.unwrap_or(UnitSystem::Si));
    let mut cases = Vec::new();
    for m in &args.models {
        for s in &scenarios {
            for combo in &combos {
                let mut base = format!("{}--{}", stem(m), stem(&s.path));
                if !combo.is_empty() {
                    let tag: Vec<String> = combo
                        .iter()
                        .map(|o| {
                            let field = o.path.rsplit('.').next().unwrap_or(&o.path);
                            format!("{field}={}", o.value.tag())
                        })
                        .collect();
                    base = format!("{base}--{}", tag.join("_"));
                }
                let mut folder = base.clone();
                let mut k = 2;
                while cases.iter().any(|c: &Case| c.folder == folder) {
                    folder = format!("{base}-{k}");
                    k += 1;
                }
                let scenario = super::overrides::with_scenario_overrides(s, combo)
                    .map_err(|e| case_error(&folder, m, &s.path, combo, e))?;
                cases.push(Case {
                    model: m.clone(),
                    model_label: m.display().to_string(),
                    scenario,
                    folder,
                });
            }
        }
    }
    Ok((cases, units))
}

/// The number of cases run at a time: `--jobs`, else the CPUs Slurm gave the task
/// (`SLURM_CPUS_PER_TASK`), else every CPU; at most one per case, at least one.
pub(crate) fn default_jobs(jobs: Option<usize>, cases: usize) -> usize {
    jobs.or_else(|| {
        std::env::var("SLURM_CPUS_PER_TASK")
            .ok()
            .and_then(|v| v.trim().parse::<usize>().ok())
            .filter(|&n| n > 0)
    })
    .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    .min(cases)
    .max(1)
}

impl CaseSettings {
    /// The settings `args` give, with results in `units`.
    pub(crate) fn of(args: &BatchArgs, units: UnitSystem) -> Result<CaseSettings, CliError> {
        Ok(CaseSettings {
            solver: args.solver,
            rk4_step_auto: args.rk4_step_auto,
            summary_only: args.summary_only,
            units,
            formats: crate::commands::table_formats(&args.format)?,
        })
    }
}

/// Entry point of `dycurv batch`.
pub fn batch_main(args: &BatchArgs) -> Result<(), CliError> {
    let (cases, units) = list_cases(args)?;
    let settings = CaseSettings::of(args, units)?;
    let jobs = default_jobs(args.jobs, cases.len());
    // every case built on its scenario as `dycurv run` builds it before its output folder
    // exists (vehicle, contact geometry, track, model, initial state and modes): invalid data
    // in any case is bad input, exit 2, with nothing run or written
    check_cases(&cases, settings.solver, jobs)?;
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    if args.plan_only {
        return super::sweep::plan::write_plan(args, &cases, &settings, &command);
    }
    let mut dir = RunDir::create(&args.out, command.clone())?;
    dir.set_formats(settings.formats);
    dir.set_metadata("units", units.name());
    dir.set_metadata("cases", cases.len());
    let done = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<BatchRow>>> = Mutex::new(vec![None; cases.len()]);
    let root = dir.root().to_path_buf();
    in_parallel(cases.len(), jobs, |k| {
        let case = &cases[k];
        // a panic in one case (a bug) is that case's error row, not the batch's end
        let row = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run_case(case, &root, &settings, &command)
        }))
        .unwrap_or_else(|p| BatchRow {
            status: "error".into(),
            message: format!("internal error (panic): {}", panic_text(p.as_ref())),
            ..BatchRow::empty(case)
        });
        let n = done.fetch_add(1, Ordering::SeqCst) + 1;
        eprintln!("{}", progress_line(n, cases.len(), case, &row));
        if let Ok(mut r) = rows.lock() {
            r[k] = Some(row);
        }
        true
    });
    let rows: Vec<BatchRow> = rows
        .into_inner()
        .map_err(|_| CliError::Internal("a batch worker panicked".into()))?
        .into_iter()
        .flatten()
        .collect();
    if rows.len() != cases.len() {
        return Err(CliError::Internal(format!(
            "{} of {} batch cases gave no result",
            cases.len() - rows.len(),
            cases.len()
        )));
    }
    let md = write_tables(&mut dir, &rows, units)?;
    print!("{md}");
    let failed = rows.iter().filter(|r| r.status != "ok").count();
    let p = dir.finish()?;
    println!("\nresults in {}", p.display());
    if failed > 0 {
        return Err(CliError::Solver {
            context: format!("{failed} of {} batch cases failed", rows.len()),
            source: Box::new(std::io::Error::other(
                "see batch.md and the cases' INCOMPLETE files",
            )),
        });
    }
    Ok(())
}

/// `[n/total] MODEL on SCENARIO: STATUS (WALL ms)`, the line printed as a case ends.
pub(crate) fn progress_line(n: usize, total: usize, case: &Case, row: &BatchRow) -> String {
    format!(
        "[{n}/{total}] {} on {}: {}{}",
        case.model_label,
        case.scenario.path.display(),
        row.status,
        row.wall_time_s
            .map(|w| format!(" ({:.0} ms)", 1e3 * w))
            .unwrap_or_default()
    )
}

/// Writes `batch.csv` (and `batch.parquet` where the folder's formats ask), `batch.json` and
/// `batch.md` of `rows` (values in `units`) into `dir`; returns the Markdown table.
pub(crate) fn write_tables(
    dir: &mut RunDir,
    rows: &[BatchRow],
    units: UnitSystem,
) -> Result<String, CliError> {
    let fu = units.label(dycurv_multibody::units::Quantity::Force);
    let wu = units.label(dycurv_multibody::units::Quantity::WorkPerDistance);
    dir.write_table(
        "batch.csv",
        "one row per case: status, settled, flanging force, L/V, derailment quotient, \
         Prud'homme ratio, work, first flange contact",
        &csv_table(rows, fu, wu),
    )?;
    dir.write_json(
        "batch.json",
        "the batch table with its unit system",
        &serde_json::json!({
            "units": units.name(),
            "force_unit": fu,
            "work_unit": wu,
            "cases": rows,
        }),
    )?;
    let md = markdown(rows, fu, wu);
    dir.write_bytes("batch.md", "the batch table as Markdown", md.as_bytes())?;
    Ok(md)
}

/// Bad input found in one batch case before anything ran: the case (its folder name, model,
/// scenario and `--vary` values) and the error, which names the file and the field.
#[derive(Debug, thiserror::Error)]
#[error("batch case `{folder}` ({model} on {scenario}{parameters}): {source}")]
pub struct CaseInputError {
    /// The case's folder name under `cases/`.
    pub folder: String,
    /// Its model file.
    pub model: String,
    /// Its scenario file.
    pub scenario: String,
    /// `, PATH=VALUE; ...` of its `--vary` values, empty without.
    pub parameters: String,
    /// What is wrong.
    #[source]
    pub source: CliError,
}

/// `e`, met while building the case `folder` (`model` on `scenario` with `overrides`), with
/// the case named: bad input stays bad input (exit 2), an internal error internal (exit 1).
fn case_error(
    folder: &str,
    model: &Path,
    scenario: &Path,
    overrides: &[super::overrides::Override],
    e: CliError,
) -> CliError {
    let labels = super::overrides::labels(overrides).join("; ");
    let what = CaseInputError {
        folder: folder.to_string(),
        model: model.display().to_string(),
        scenario: scenario.display().to_string(),
        parameters: if labels.is_empty() {
            String::new()
        } else {
            format!(", {labels}")
        },
        source: e,
    };
    match what.source.exit_code() {
        crate::error::EXIT_BAD_INPUT => CliError::Input(Box::new(what)),
        _ => CliError::Internal(what.to_string()),
    }
}

/// Build every case as its run will ([`super::prepare`]: the vehicle with the case's
/// overrides, its contact geometry, the scenario's track, the model, the initial state and
/// contact modes, with the solver the case runs), `jobs` at a time, and drop it again. The
/// first failing case in the batch's order is the error, naming the case; the cases after a
/// failure are not built. A build takes a few milliseconds against the tens of a case's run.
pub(crate) fn check_cases(
    cases: &[Case],
    solver: Option<crate::commands::SolverChoice>,
    jobs: usize,
) -> Result<(), CliError> {
    let errors: Mutex<Vec<(usize, CliError)>> = Mutex::new(Vec::new());
    in_parallel(cases.len(), jobs, |k| {
        let case = &cases[k];
        let solver = choose_solver(&case.scenario, solver);
        let built = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            super::prepare(&case.model, case.scenario.clone(), solver, None).map(drop)
        }))
        .unwrap_or_else(|p| {
            Err(CliError::Internal(format!(
                "building the case panicked: {}",
                panic_text(p.as_ref())
            )))
        });
        let Err(e) = built else { return true };
        let e = case_error(
            &case.folder,
            &case.model,
            &case.scenario.path,
            &case.scenario.overrides,
            e,
        );
        if let Ok(mut all) = errors.lock() {
            all.push((k, e));
        }
        false
    });
    // the cases are taken in order, so every case before the first failure was built
    let errors = errors
        .into_inner()
        .map_err(|_| CliError::Internal("a batch check worker panicked".into()))?;
    match errors.into_iter().min_by_key(|(k, _)| *k) {
        Some((_, e)) => Err(e),
        None => Ok(()),
    }
}

/// `work(k)` for `k` in `0..n`, taken in order by `jobs` threads (at least one); `work`
/// returning `false` stops every thread before its next index (those under way finish).
pub(crate) fn in_parallel(n: usize, jobs: usize, work: impl Fn(usize) -> bool + Sync) {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| {
                while !stop.load(Ordering::SeqCst) {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= n {
                        break;
                    }
                    if !work(k) {
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            });
        }
    });
}

/// The message of a caught panic.
pub(crate) fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `case` into `root/cases/<folder>` (as `dycurv run` would, with `settings`) and returns
/// its row; never fails: whatever goes wrong is the row's status and message, and the case's
/// folder is then marked `INCOMPLETE`.
pub(crate) fn run_case(
    case: &Case,
    root: &Path,
    settings: &CaseSettings,
    command: &str,
) -> BatchRow {
    run_case_recorded(case, root, settings, command, |_| Ok(()))
}

/// [`run_case`], handing the row to `record` before the case's folder is finished: a folder
/// that looks complete (its manifest written) then always has its row recorded. A failure
/// of `record` is the case's error (its folder then stays `INCOMPLETE`).
pub(crate) fn run_case_recorded(
    case: &Case,
    root: &Path,
    settings: &CaseSettings,
    command: &str,
    record: impl Fn(&BatchRow) -> Result<(), CliError>,
) -> BatchRow {
    let units = settings.units;
    let folder = format!("cases/{}", case.folder);
    let mut row = BatchRow::empty(case);
    // the case's folder first: a previous run's results there are cleared, and whatever goes
    // wrong below leaves it marked INCOMPLETE with the reason
    let mut rd = match RunDir::create(root.join(&folder), command) {
        Ok(mut rd) => {
            rd.set_formats(settings.formats);
            rd
        }
        Err(e) => {
            row.status = "error".into();
            row.message = CliError::from(e).report();
            return row;
        }
    };
    let result = (|| -> Result<(), CliError> {
        let scn = case.scenario.clone();
        let solver = choose_solver(&scn, settings.solver);
        let data = if settings.rk4_step_auto && solver == crate::commands::SolverChoice::Rk4 {
            super::simulate_rk4_auto(&case.model, scn, None, |_, _| {})?
        } else {
            simulate(&case.model, scn, solver, None, None, None)?
        };
        row.solver = data.result.solver.to_string();
        rd.set_metadata("model", case.model_label.clone());
        rd.set_metadata("scenario", case.scenario.path.display().to_string());
        rd.set_metadata("units", units.name());
        rd.set_metadata("solver", data.result.solver);
        super::overrides::record(&mut rd, &case.scenario.overrides);
        let outputs = if settings.summary_only {
            summary::RunOutputs::SummaryOnly
        } else {
            summary::RunOutputs::Full
        };
        let s = summary::write_outputs_as(&data, units, &mut rd, &case.model_label, outputs)?;
        let f = &s.flanging_wheel.lateral_force;
        row.settled = s.steady_state["settled"].as_bool();
        row.force_steady = Some(f.steady_state);
        row.force_peak = Some(f.peak);
        row.t_force_peak = Some(f.t_peak);
        row.force_peak_lowpass = Some(f.peak_lowpass);
        row.l_over_v_peak = Some(s.flanging_wheel.l_over_v.peak);
        row.nadal_ratio_max = s
            .wheelsets
            .iter()
            .map(|w| w.maxima.nadal_ratio)
            .reduce(f64::max);
        row.prudhomme_ratio_max = s
            .wheelsets
            .iter()
            .map(|w| w.sliding_mean_2m.prudhomme_ratio)
            .reduce(f64::max);
        row.work_steady = Some(s.contact_work.leading_outer_wheel.steady_state);
        row.work_peak = Some(s.contact_work.leading_outer_wheel.peak);
        row.vehicle_work_steady = Some(s.contact_work.vehicle.steady_state);
        row.first_flange_contact = s.first_flange_contact("ws1");
        row.wall_time_s = Some(data.result.stats.wall_time.as_secs_f64());
        if let Some(e) = &data.result.error {
            row.status = "solver failure".into();
            row.message = format!(
                "{} at t = {:.6} s in mode {}: {e}",
                data.result.solver, e.t, e.mode
            );
        }
        Ok(())
    })();
    if let Err(e) = &result {
        row.status = "error".into();
        row.message = e.report();
    }
    if let Err(e) = record(&row) {
        row.status = "error".into();
        row.message = e.report();
        let _ = rd.fail(&row.message);
        return row;
    }
    let closed = if row.status == "ok" {
        rd.finish().map(|_| ())
    } else {
        rd.fail(&row.message).map(|_| ())
    };
    if let Err(e) = closed {
        if result.is_ok() && row.status == "ok" {
            row.status = "error".into();
            row.message = CliError::from(e).report();
        }
    }
    row
}

impl BatchRow {
    /// A row for `case` with no results yet (status `ok` until something fails).
    pub(crate) fn empty(case: &Case) -> BatchRow {
        BatchRow {
            model: case.model_label.clone(),
            scenario: case.scenario.path.display().to_string(),
            parameters: case.parameters(),
            solver: String::new(),
            status: "ok".into(),
            settled: None,
            force_steady: None,
            force_peak: None,
            t_force_peak: None,
            force_peak_lowpass: None,
            l_over_v_peak: None,
            nadal_ratio_max: None,
            prudhomme_ratio_max: None,
            work_steady: None,
            work_peak: None,
            vehicle_work_steady: None,
            first_flange_contact: None,
            wall_time_s: None,
            folder: format!("cases/{}", case.folder),
            message: String::new(),
        }
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}")).unwrap_or_default()
}

fn csv_table(rows: &[BatchRow], fu: &str, wu: &str) -> String {
    let mut s = format!(
        "model,scenario,parameters,solver,status,settled,force_steady [{fu}],force_peak [{fu}],t_force_peak [s],\
         force_peak_lowpass [{fu}],l_over_v_peak [1],nadal_ratio_max [1],\
         prudhomme_ratio_max [1],work_steady [{wu}],work_peak [{wu}],\
         vehicle_work_steady [{wu}],\
         first_flange_contact [s],wall_time [s],folder,message\n"
    );
    let q = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            q(&r.model),
            q(&r.scenario),
            q(&r.parameters),
            q(&r.solver),
            r.status,
            r.settled.map(|b| b.to_string()).unwrap_or_default(),
            opt(r.force_steady, 3),
            opt(r.force_peak, 3),
            opt(r.t_force_peak, 4),
            opt(r.force_peak_lowpass, 3),
            opt(r.l_over_v_peak, 4),
            opt(r.nadal_ratio_max, 4),
            opt(r.prudhomme_ratio_max, 4),
            opt(r.work_steady, 4),
            opt(r.work_peak, 4),
            opt(r.vehicle_work_steady, 4),
            opt(r.first_flange_contact, 4),
            opt(r.wall_time_s, 4),
            q(&r.folder),
            q(&r.message),
        ));
    }
    s
}

fn markdown(rows: &[BatchRow], fu: &str, wu: &str) -> String {
    // a parameters column only when the batch varies parameters
    let varied = rows.iter().any(|r| !r.parameters.is_empty());
    let (ph, pr) = if varied {
        (" parameters |", "---|")
    } else {
        ("", "")
    };
    let mut s = format!(
        "| model | scenario |{ph} status | settled | force steady [{fu}] | force peak [{fu}] | \
         force peak, low-pass [{fu}] | L/V peak | L/V / Nadal | \
         track shift 2 m / Prud'homme | work steady [{wu}] | work peak [{wu}] | \
         flange contact [s] |\n\
         |---|---|{pr}---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for r in rows {
        let p = if varied {
            format!(" {} |", r.parameters)
        } else {
            String::new()
        };
        s.push_str(&format!(
            "| {} | {} |{p} {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            stem(Path::new(&r.model)),
            stem(Path::new(&r.scenario)),
            r.status,
            r.settled.map(|b| b.to_string()).unwrap_or_default(),
            opt(r.force_steady, 0),
            opt(r.force_peak, 0),
            opt(r.force_peak_lowpass, 0),
            opt(r.l_over_v_peak, 3),
            opt(r.nadal_ratio_max, 3),
            opt(r.prudhomme_ratio_max, 3),
            opt(r.work_steady, 1),
            opt(r.work_peak, 1),
            r.first_flange_contact
                .map(|t| format!("{t:.3}"))
                .unwrap_or_else(|| "none".into()),
        ));
    }
    s
}
