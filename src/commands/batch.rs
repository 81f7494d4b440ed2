//! Arguments of `dycurv batch`'s subcommands: a planned batch run in shards (on one machine
//! or as a Slurm job array), merged, its state counted.

use std::path::PathBuf;
use std::str::FromStr;

use clap::{Args, Subcommand};

use super::BatchArgs;

/// `dycurv batch`: the local form (`dycurv batch MODELS... --out DIR`, as before) or one of
/// the subcommands of a planned batch.
#[derive(Debug, Clone, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct BatchCommand {
    /// A step of a planned batch; without one, the models are run here and now.
    #[command(subcommand)]
    pub action: Option<BatchAction>,
    /// The local batch's arguments.
    #[command(flatten)]
    pub local: Option<BatchArgs>,
}

/// The steps of a planned batch.
#[derive(Debug, Clone, Subcommand)]
pub enum BatchAction {
    /// Check and build every case, and write the plan (as `dycurv batch ... --plan-only`).
    ///
    /// Writes DIR/plan.json (every case: model, scenario, --vary values; the options; the
    /// SHA-256 of every input file) and a copy of the inputs under DIR/inputs/, which the
    /// shards run (a copy that no longer matches its hash is refused, naming the file).
    ///
    /// Example: dycurv batch plan models/*-new-aar.ron --scenarios
    /// models/scenarios/curve-entry-10deg.ron --vary scenario.speed=10,15,20 --summary-only
    /// --out out/sweep
    Plan(BatchArgs),

    /// Run a plan's cases, or one shard of them, into DIR/cases/.
    ///
    /// Idempotent: a case already done is skipped, an interrupted one is run again, a failed
    /// one (solver failure or error) only with --retry-failed. Exits 3 if a case it ran failed.
    ///
    /// Example: dycurv batch run out/sweep --shard 2/8
    Run(ShardArgs),

    /// Merge the cases' results into DIR/batch.csv|json|md (as a local `dycurv batch`).
    ///
    /// A case not yet done is a `missing` row and named; the folder then stays INCOMPLETE and
    /// the merge exits 3 (as it does when a case failed).
    ///
    /// Example: dycurv batch merge out/sweep
    Merge(DirArgs),

    /// Count a plan's cases: done, failed, running, interrupted, missing.
    ///
    /// Example: dycurv batch status out/sweep
    Status(DirArgs),

    /// Write a Slurm job array over the plan's shards and a merge job after it; --submit
    /// submits both with sbatch.
    ///
    /// Writes DIR/submit.sbatch (an array of --shards tasks, each `dycurv batch run DIR
    /// --shard K/N` on --cpus-per-task CPUs, its resource lines meant to be edited) and
    /// DIR/merge.sbatch (`dycurv batch merge DIR`), submitted with
    /// `--dependency=afterany:<array job>`. DIR must be on a file system all nodes share; the
    /// jobs run this same dycurv executable, by its absolute path.
    ///
    /// Example: dycurv batch slurm out/sweep --shards 16 --cpus-per-task 8 --time 01:00:00
    /// --submit
    Slurm(SlurmArgs),
}

/// `K/N`: shard `K` (from 1) of `N`; case `i` (from 1) belongs to shard `(i - 1) % N + 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1 to `count`.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("`{s}`: expected K/N with 1 <= K <= N, e.g. 3/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || count == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Whether case number `i` (from 1) belongs to this shard.
    pub fn holds(&self, i: usize) -> bool {
        i >= 1 && (i - 1) % self.count + 1 == self.index
    }
}

/// `A..B` (cases `A` to `B`, both included, numbered from 1 as in `plan.json`) or `A`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CaseRange {
    /// First case.
    pub first: usize,
    /// Last case (included).
    pub last: usize,
}

impl FromStr for CaseRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("`{s}`: expected A..B (cases A to B, both included, from 1) or A");
        let (a, b) = s.split_once("..").unwrap_or((s, s));
        let first: usize = a.trim().parse().map_err(|_| bad())?;
        let last: usize = b.trim().parse().map_err(|_| bad())?;
        if first == 0 || last < first {
            return Err(bad());
        }
        Ok(CaseRange { first, last })
    }
}

/// Arguments of `dycurv batch run`.
#[derive(Debug, Clone, Args)]
pub struct ShardArgs {
    /// The plan's folder (made by `dycurv batch ... --plan-only --out DIR`).
    pub dir: PathBuf,
    /// Run only shard K of N (`K/N`, K from 1): case i (from 1) is in shard (i - 1) % N + 1,
    /// so every shard gets a share of every model and scenario.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Run only cases A to B (both included, numbered from 1 as in plan.json); with --shard,
    /// those of the shard's cases.
    #[arg(long, value_name = "A..B")]
    pub cases: Option<CaseRange>,
    /// Cases run at the same time; default: the CPUs Slurm gave the task
    /// (SLURM_CPUS_PER_TASK), else every CPU.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(usize))]
    pub jobs: Option<usize>,
    /// Run the failed cases (solver failure or error) again as well.
    #[arg(long)]
    pub retry_failed: bool,
}

/// Arguments of `dycurv batch merge` and `dycurv batch status`.
#[derive(Debug, Clone, Args)]
pub struct DirArgs {
    /// The plan's folder.
    pub dir: PathBuf,
}

/// Arguments of `dycurv batch slurm`.
#[derive(Debug, Clone, Args)]
pub struct SlurmArgs {
    /// The plan's folder, on a file system every node shares.
    pub dir: PathBuf,
    /// Array tasks (shards); default: one per 50 cases, at most 100 (and no more than cases).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(usize))]
    pub shards: Option<usize>,
    /// CPUs of each array task (`#SBATCH --cpus-per-task`); the cases of a shard run that many
    /// at a time.
    #[arg(long, default_value_t = 1, value_name = "N", value_parser = clap::value_parser!(usize))]
    pub cpus_per_task: usize,
    /// Time limit of each array task (`#SBATCH --time`, e.g. `01:00:00`).
    #[arg(long, default_value = "01:00:00", value_name = "TIME")]
    pub time: String,
    /// Partition (`#SBATCH --partition`); default: the cluster's.
    #[arg(long, value_name = "NAME")]
    pub partition: Option<String>,
    /// Account (`#SBATCH --account`); default: the user's.
    #[arg(long, value_name = "NAME")]
    pub account: Option<String>,
    /// Submit the array and the merge job with `sbatch` and print their job ids.
    #[arg(long)]
    pub submit: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_cases() {
        let shards: Vec<Shard> = (1..=3).map(|k| format!("{k}/3").parse().unwrap()).collect();
        for i in 1..=10 {
            assert_eq!(shards.iter().filter(|s| s.holds(i)).count(), 1, "case {i}");
        }
        assert!("0/3".parse::<Shard>().is_err());
        assert!("4/3".parse::<Shard>().is_err());
        assert!("3".parse::<Shard>().is_err());
        assert_eq!(
            "2..5".parse::<CaseRange>().unwrap(),
            CaseRange { first: 2, last: 5 }
        );
        assert_eq!(
            "7".parse::<CaseRange>().unwrap(),
            CaseRange { first: 7, last: 7 }
        );
        assert!("5..2".parse::<CaseRange>().is_err());
        assert!("0..2".parse::<CaseRange>().is_err());
    }
}
