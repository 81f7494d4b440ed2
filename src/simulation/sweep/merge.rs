//! `dycurv batch merge DIR`: the cases' rows gathered into the batch tables, as a local
//! `dycurv batch` writes them.

use super::plan;
use super::shard::{result, some_folders, state, CaseState};
use crate::commands::batch::DirArgs;
use crate::error::CliError;
use crate::output::{parquet_name, RunDir};
use crate::simulation::batch::{self, BatchRow};

/// The table files a merge (re)writes.
const TABLES: [&str; 3] = ["batch.csv", "batch.json", "batch.md"];

/// `dycurv batch merge`.
pub fn merge_main(args: &DirArgs) -> Result<(), CliError> {
    let plan = plan::load(&args.dir)?;
    let mut rows = Vec::with_capacity(plan.plan.cases.len());
    let mut missing = Vec::new();
    for (i, c) in plan.plan.cases.iter().enumerate() {
        match (result(&plan, c), state(&plan, c)) {
            (Some(r), CaseState::Done | CaseState::Failed) => rows.push(r.row),
            _ => {
                missing.push(i);
                let case = plan.case(c)?;
                rows.push(BatchRow {
                    status: "missing".into(),
                    message: "not run yet (or interrupted)".into(),
                    ..BatchRow::empty(&case)
                });
            }
        }
    }
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let parquet = TABLES[0];
    let pq = parquet_name(parquet);
    let replacing: Vec<&str> = TABLES.iter().copied().chain([pq.as_str()]).collect();
    let mut dir = RunDir::reopen(&args.dir, command, &replacing)?;
    dir.set_formats(plan.settings.formats);
    dir.set_metadata("units", plan.settings.units.name());
    dir.set_metadata("cases", plan.plan.cases.len());
    let md = match batch::write_tables(&mut dir, &rows, plan.settings.units) {
        Ok(md) => md,
        Err(e) => {
            let _ = dir.fail(&e);
            return Err(e);
        }
    };
    print!("{md}");
    if !missing.is_empty() {
        let why = format!(
            "{} of {} cases are missing: {}; run them (`dycurv batch run {}`) and merge again",
            missing.len(),
            rows.len(),
            some_folders(&plan, &missing),
            args.dir.display()
        );
        dir.fail(&why)?;
        return Err(CliError::Solver {
            context: format!("batch merge of {}", args.dir.display()),
            source: Box::new(std::io::Error::other(why)),
        });
    }
    dir.set_metadata("batch", "merged");
    let p = dir.finish()?;
    println!("\nresults in {}", p.display());
    let failed = rows.iter().filter(|r| r.status != "ok").count();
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
