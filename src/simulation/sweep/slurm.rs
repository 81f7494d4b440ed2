//! `dycurv batch slurm DIR`: a Slurm job array over a plan's shards and a merge job after it.
//!
//! The stated assumption: `DIR` is on a file system every node of the cluster shares, and the
//! dycurv executable is at the same absolute path on each.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::plan;
use crate::commands::batch::SlurmArgs;
use crate::error::CliError;
use crate::output::RunDir;

/// The array script in a plan's folder.
pub const SUBMIT: &str = "submit.sbatch";
/// The merge job's script.
pub const MERGE: &str = "merge.sbatch";
/// The folder of the jobs' logs.
pub const LOGS: &str = "slurm-logs";

/// A text as one shell word (single-quoted).
fn sh(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The number of shards: `--shards`, else one per 50 cases (at most 100); never more than
/// there are cases, at least one.
pub fn shard_count(asked: Option<usize>, cases: usize) -> usize {
    asked
        .unwrap_or_else(|| cases.div_ceil(50).min(100))
        .min(cases)
        .max(1)
}

fn header_lines(args: &SlurmArgs) -> String {
    let mut s = String::new();
    if let Some(p) = &args.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(a) = &args.account {
        s.push_str(&format!("#SBATCH --account={a}\n"));
    }
    s
}

/// The job array script: `shards` tasks, each `dycurv batch run DIR --shard K/N`.
pub fn submit_script(
    args: &SlurmArgs,
    exe: &Path,
    dir: &Path,
    shards: usize,
    cases: usize,
) -> String {
    let d = dir.display().to_string();
    format!(
        "#!/bin/bash\n\
         # dycurv batch plan {d}: {cases} cases in {shards} shards, one Slurm array task each.\n\
         # Each task runs its share of the cases, as many at a time as it has CPUs; a case\n\
         # already done is skipped, so resubmitting the array reruns only what is missing.\n\
         # {d} must be on a file system every node shares.\n\
         #SBATCH --job-name=dycurv-batch\n\
         #SBATCH --array=1-{shards}\n\
         #SBATCH --output={d}/{LOGS}/shard-%a.out\n\
         # resources of one shard (edit these lines to suit the cluster):\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --time={time}\n\
         {extra}\
         set -eu\n\
         exec {exe} batch run {dq} --shard \"${{SLURM_ARRAY_TASK_ID}}/{shards}\" --jobs \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n",
        cpus = args.cpus_per_task,
        time = args.time,
        extra = header_lines(args),
        exe = sh(&exe.display().to_string()),
        dq = sh(&d),
    )
}

/// The merge job's script.
pub fn merge_script(args: &SlurmArgs, exe: &Path, dir: &Path) -> String {
    let d = dir.display().to_string();
    format!(
        "#!/bin/bash\n\
         # Merges the cases of the dycurv batch plan {d} into {d}/batch.csv|json|md;\n\
         # submitted to run after the array has ended (afterany), whatever its tasks' states.\n\
         #SBATCH --job-name=dycurv-merge\n\
         #SBATCH --output={d}/{LOGS}/merge.out\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --time=00:30:00\n\
         {extra}\
         set -eu\n\
         exec {exe} batch merge {dq}\n",
        extra = header_lines(args),
        exe = sh(&exe.display().to_string()),
        dq = sh(&d),
    )
}

fn sbatch(args: &[&str]) -> Result<String, CliError> {
    let out = Command::new("sbatch").args(args).output().map_err(|e| {
        CliError::Usage(format!(
            "--submit: cannot run sbatch ({e}); is this a Slurm login node? The scripts are \
             written; submit them by hand"
        ))
    })?;
    if !out.status.success() {
        return Err(CliError::Usage(format!(
            "sbatch {} failed ({}): {}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    // --parsable: `jobid` or `jobid;cluster`
    let text = String::from_utf8_lossy(&out.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(CliError::Internal(format!(
            "sbatch printed no job id: {text:?}"
        )));
    }
    Ok(id)
}

/// `dycurv batch slurm`.
pub fn slurm_main(args: &SlurmArgs) -> Result<(), CliError> {
    if args.cpus_per_task == 0 {
        return Err(CliError::Usage("--cpus-per-task must be at least 1".into()));
    }
    if args.shards == Some(0) {
        return Err(CliError::Usage("--shards must be at least 1".into()));
    }
    let plan = plan::load(&args.dir)?;
    let dir: PathBuf =
        std::fs::canonicalize(&args.dir).map_err(|e| CliError::read(&args.dir, e))?;
    let exe = std::env::current_exe()
        .and_then(std::fs::canonicalize)
        .map_err(|e| CliError::Internal(format!("the path of this dycurv executable: {e}")))?;
    let cases = plan.plan.cases.len();
    let shards = shard_count(args.shards, cases);
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let mut rd = RunDir::reopen(&dir, command, &[SUBMIT, MERGE])?;
    let written = (|| -> Result<(), CliError> {
        rd.write_bytes(
            SUBMIT,
            "Slurm job array over the plan's shards (sbatch script)",
            submit_script(args, &exe, &dir, shards, cases).as_bytes(),
        )?;
        rd.write_bytes(
            MERGE,
            "Slurm job merging the cases after the array (sbatch script)",
            merge_script(args, &exe, &dir).as_bytes(),
        )?;
        Ok(())
    })();
    crate::commands::finish_dir(rd, written)?;
    let logs = dir.join(LOGS);
    std::fs::create_dir_all(&logs)
        .map_err(|e| CliError::Output(crate::output::OutputError::io("create folder", &logs, e)))?;
    let submit = dir.join(SUBMIT);
    let merge = dir.join(MERGE);
    println!(
        "wrote {} ({shards} array tasks over {cases} cases) and {}",
        submit.display(),
        merge.display()
    );
    if !args.submit {
        println!(
            "submit with:\n  jobid=$(sbatch --parsable {})\n  sbatch --dependency=afterany:$jobid {}",
            sh(&submit.display().to_string()),
            sh(&merge.display().to_string())
        );
        return Ok(());
    }
    let array = sbatch(&["--parsable", &submit.display().to_string()])?;
    let dep = format!("--dependency=afterany:{array}");
    let merged = sbatch(&["--parsable", &dep, &merge.display().to_string()])?;
    println!("array job {array} ({shards} tasks)\nmerge job {merged} (after the array)");
    Ok(())
}
