//! A batch planned once and run in parts: `dycurv batch ... --plan-only` writes the plan
//! ([`plan`]), `dycurv batch run DIR --shard K/N` runs a share of it ([`shard`]), on one
//! machine or as the tasks of a Slurm job array ([`slurm`]), and `dycurv batch merge DIR`
//! gathers the same tables a local `dycurv batch` writes ([`merge`]).
//!
//! A plan's folder: `plan.json` and `inputs/` (the planned files, each hashed), `cases/`
//! (each case's folder and its row), after the merge `batch.csv|json|md`, and for Slurm
//! `submit.sbatch`, `merge.sbatch` and `slurm-logs/`.

pub mod merge;
pub mod plan;
pub mod shard;
pub mod slurm;
