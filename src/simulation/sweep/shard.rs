//! `dycurv batch run DIR [--shard K/N] [--cases A..B]` and `dycurv batch status DIR`: a plan's
//! cases run into `DIR/cases/`, and their state.
//!
//! Each case writes its folder `cases/<folder>/` as a local batch does (`INCOMPLETE` until it
//! is finished or failed), then its table row, `cases/<folder>.row.json` (written under a
//! temporary name and renamed, with the plan's id): a case is *done* when its row says `ok`
//! and its folder holds its manifest, *failed* when its row says otherwise. While it runs,
//! `cases/<folder>.running` names the host and process; a case with that claim and no row is
//! *running* (or *interrupted*, when that process on this host is gone); with neither it is
//! *missing*.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

use super::plan::{self, LoadedPlan, PlanCase};
use crate::commands::batch::{DirArgs, ShardArgs};
use crate::error::CliError;
use crate::output::{INCOMPLETE_MARKER, MANIFEST};
use crate::simulation::batch::{self, BatchRow};

/// A case's result as a shard records it: the plan it belongs to and its table row.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CaseResult {
    /// [`LoadedPlan::id`] of the plan the case ran in.
    pub plan: String,
    /// Case number (from 1).
    pub number: usize,
    /// The row of the batch tables.
    pub row: BatchRow,
}

/// The state of one case of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CaseState {
    /// Finished with status `ok`, its folder complete.
    Done,
    /// Finished with a solver failure or an error (its row says which).
    Failed,
    /// Claimed by a process that is (as far as this host can tell) still running it.
    Running,
    /// Claimed by a process on this host that is gone, and not finished.
    Interrupted,
    /// Not run (or its results are from another plan, or its folder was removed).
    Missing,
}

fn cases_dir(dir: &Path) -> PathBuf {
    dir.join("cases")
}

fn row_path(dir: &Path, c: &PlanCase) -> PathBuf {
    cases_dir(dir).join(format!("{}.row.json", c.folder))
}

fn claim_path(dir: &Path, c: &PlanCase) -> PathBuf {
    cases_dir(dir).join(format!("{}.running", c.folder))
}

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_default()
}

/// The recorded result of case `c` of `plan`, if it ran in this plan.
pub fn result(plan: &LoadedPlan, c: &PlanCase) -> Option<CaseResult> {
    let text = std::fs::read_to_string(row_path(&plan.dir, c)).ok()?;
    let r: CaseResult = serde_json::from_str(&text).ok()?;
    (r.plan == plan.id && r.number == c.number).then_some(r)
}

/// The state of case `c` of `plan`.
pub fn state(plan: &LoadedPlan, c: &PlanCase) -> CaseState {
    if let Some(r) = result(plan, c) {
        let folder = cases_dir(&plan.dir).join(&c.folder);
        return if r.row.status != "ok" {
            CaseState::Failed
        } else if folder.join(MANIFEST).is_file() && !folder.join(INCOMPLETE_MARKER).exists() {
            CaseState::Done
        } else {
            CaseState::Missing
        };
    }
    match std::fs::read_to_string(claim_path(&plan.dir, c)) {
        Ok(text) => {
            let field = |k: &str| {
                text.lines()
                    .find_map(|l| l.strip_prefix(k))
                    .map(|v| v.trim().to_string())
            };
            let same_host = field("host:").is_some_and(|h| h == host());
            let alive = field("process:").is_some_and(|p| Path::new("/proc").join(p).exists());
            if same_host && !alive {
                CaseState::Interrupted
            } else {
                CaseState::Running
            }
        }
        Err(_) => CaseState::Missing,
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".partial-{name}-{}", std::process::id()));
    let io = |action, p: &Path, e| CliError::Output(crate::output::OutputError::io(action, p, e));
    std::fs::write(&tmp, bytes).map_err(|e| io("write", &tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| io("rename", &tmp, e))?;
    Ok(())
}

/// `dycurv batch run`.
pub fn run_main(args: &ShardArgs) -> Result<(), CliError> {
    if args.jobs == Some(0) {
        return Err(CliError::Usage(
            "--jobs 0: at least one case must run at a time".into(),
        ));
    }
    let plan = plan::load(&args.dir)?;
    plan.check_model_inputs()?;
    let total = plan.plan.cases.len();
    let chosen: Vec<&PlanCase> = plan
        .plan
        .cases
        .iter()
        .filter(|c| args.shard.is_none_or(|s| s.holds(c.number)))
        .filter(|c| {
            args.cases
                .is_none_or(|r| (r.first..=r.last).contains(&c.number))
        })
        .collect();
    let mut todo = Vec::new();
    let (mut done, mut failed, mut running) = (0, 0, 0);
    for c in &chosen {
        match state(&plan, c) {
            CaseState::Done => done += 1,
            CaseState::Failed if !args.retry_failed => failed += 1,
            CaseState::Running => {
                running += 1;
                todo.push(*c);
            }
            _ => todo.push(*c),
        }
    }
    let what = match (args.shard, args.cases) {
        (Some(s), _) => format!("shard {}/{}", s.index, s.count),
        (None, Some(r)) => format!("cases {}..{}", r.first, r.last),
        (None, None) => "every case".to_string(),
    };
    eprintln!(
        "{what}: {} of the plan's {total} cases; {done} done, {failed} failed (not run again \
         without --retry-failed){}; running {}",
        chosen.len(),
        if running > 0 {
            format!(", {running} claimed by another process (run again)")
        } else {
            String::new()
        },
        todo.len()
    );
    std::fs::create_dir_all(cases_dir(&plan.dir)).map_err(|e| {
        CliError::Output(crate::output::OutputError::io(
            "create folder",
            cases_dir(&plan.dir),
            e,
        ))
    })?;
    let jobs = batch::default_jobs(args.jobs, todo.len());
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let finished = AtomicUsize::new(0);
    let failures = AtomicUsize::new(0);
    let errors: std::sync::Mutex<Vec<CliError>> = std::sync::Mutex::new(Vec::new());
    let me = format!("host: {}\nprocess: {}\n", host(), std::process::id());
    batch::in_parallel(todo.len(), jobs, |k| {
        let c = todo[k];
        let outcome = (|| -> Result<BatchRow, CliError> {
            let case = plan.case(c)?;
            write_atomic(&claim_path(&plan.dir, c), me.as_bytes())?;
            // the row is recorded before the case's folder is finished (and again if the
            // finish failed), so that a folder that looks complete always has its row
            let record = |row: &BatchRow| {
                let record = CaseResult {
                    plan: plan.id.clone(),
                    number: c.number,
                    row: row.clone(),
                };
                let json = serde_json::to_vec_pretty(&record)
                    .map_err(|e| CliError::Internal(format!("a case's row as JSON: {e}")))?;
                write_atomic(&row_path(&plan.dir, c), &json)
            };
            let row = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                batch::run_case_recorded(&case, &plan.dir, &plan.settings, &command, record)
            }))
            .unwrap_or_else(|p| BatchRow {
                status: "error".into(),
                message: format!("internal error (panic): {}", batch::panic_text(p.as_ref())),
                ..BatchRow::empty(&case)
            });
            if row.status != "ok" {
                record(&row)?;
            }
            let _ = std::fs::remove_file(claim_path(&plan.dir, c));
            let n = finished.fetch_add(1, Ordering::SeqCst) + 1;
            eprintln!("{}", batch::progress_line(n, todo.len(), &case, &row));
            Ok(row)
        })();
        match outcome {
            Ok(row) => {
                if row.status != "ok" {
                    failures.fetch_add(1, Ordering::SeqCst);
                }
                true
            }
            Err(e) => {
                if let Ok(mut all) = errors.lock() {
                    all.push(e);
                }
                false
            }
        }
    });
    if let Some(e) = errors.into_inner().ok().and_then(|v| v.into_iter().next()) {
        return Err(e);
    }
    let failed_now = failures.load(Ordering::SeqCst);
    if failed_now > 0 {
        return Err(CliError::Solver {
            context: format!("{failed_now} of the {} cases run failed", todo.len()),
            source: Box::new(std::io::Error::other(
                "see `dycurv batch status` and the cases' INCOMPLETE files",
            )),
        });
    }
    Ok(())
}

/// The plan's cases by state.
#[derive(Debug, Default, Clone)]
pub struct Census {
    /// Done.
    pub done: Vec<usize>,
    /// Failed.
    pub failed: Vec<usize>,
    /// Running.
    pub running: Vec<usize>,
    /// Interrupted.
    pub interrupted: Vec<usize>,
    /// Missing.
    pub missing: Vec<usize>,
}

/// Every case of `plan` by its state (indices into `plan.plan.cases`).
pub fn census(plan: &LoadedPlan) -> Census {
    let mut c = Census::default();
    for (i, case) in plan.plan.cases.iter().enumerate() {
        match state(plan, case) {
            CaseState::Done => c.done.push(i),
            CaseState::Failed => c.failed.push(i),
            CaseState::Running => c.running.push(i),
            CaseState::Interrupted => c.interrupted.push(i),
            CaseState::Missing => c.missing.push(i),
        }
    }
    c
}

/// `a, b, c and N more` of the folders of `cases`.
pub fn some_folders(plan: &LoadedPlan, cases: &[usize]) -> String {
    let shown: Vec<String> = cases
        .iter()
        .take(10)
        .map(|&i| {
            let c = &plan.plan.cases[i];
            format!("{} ({})", c.number, c.folder)
        })
        .collect();
    let mut s = shown.join(", ");
    if cases.len() > shown.len() {
        s.push_str(&format!(" and {} more", cases.len() - shown.len()));
    }
    s
}

/// `dycurv batch status`.
pub fn status_main(args: &DirArgs) -> Result<(), CliError> {
    let plan = plan::load(&args.dir)?;
    let c = census(&plan);
    println!(
        "{}: {} cases: {} done, {} failed, {} running, {} interrupted, {} missing",
        args.dir.display(),
        plan.plan.cases.len(),
        c.done.len(),
        c.failed.len(),
        c.running.len(),
        c.interrupted.len(),
        c.missing.len()
    );
    for (what, list) in [
        ("failed", &c.failed),
        ("running", &c.running),
        ("interrupted", &c.interrupted),
        ("missing", &c.missing),
    ] {
        if !list.is_empty() {
            println!("{what}: {}", some_folders(&plan, list));
        }
    }
    Ok(())
}
