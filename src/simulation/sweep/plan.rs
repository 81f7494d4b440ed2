//! `plan.json`: a batch's cases, options and input files (each with its SHA-256), and the
//! copy of those files under `DIR/inputs/` that the shards run.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::commands::{BatchArgs, SolverChoice};
use crate::error::CliError;
use crate::output::{RunDir, TableFormats};
use crate::simulation::batch::{Case, CaseSettings};
use crate::simulation::{overrides, scenario};
use dycurv_multibody::units::UnitSystem;

/// `format` of a plan file.
pub const PLAN_FORMAT: &str = "dycurv batch plan";
/// Version of the plan file's layout.
pub const PLAN_VERSION: u32 = 1;
/// The plan file in a plan's folder.
pub const PLAN_FILE: &str = "plan.json";
/// The folder of the input copies in a plan's folder.
pub const INPUTS: &str = "inputs";

/// The options every case of a plan runs with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSettings {
    /// `--solver` (`rk4`, `cvode`, `cvode-adams`, `ida`), or none: each scenario's.
    pub solver: Option<String>,
    /// `--rk4-step-auto`.
    pub rk4_step_auto: bool,
    /// `--summary-only`.
    pub summary_only: bool,
    /// Unit system of the results (`si`, `us`).
    pub units: String,
    /// Table formats (`csv`, `parquet`).
    pub formats: Vec<String>,
}

/// One input file of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanInput {
    /// The copy, relative to the plan's folder (`inputs/...`).
    pub file: String,
    /// The file it was copied from (absolute, as the planning machine saw it).
    pub original: String,
    /// SHA-256 of its bytes, hexadecimal.
    pub sha256: String,
    /// Its size in bytes.
    pub bytes: u64,
}

/// One case of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanCase {
    /// Case number, from 1, in the batch tables' order.
    pub number: usize,
    /// Its folder under `cases/`.
    pub folder: String,
    /// The vehicle file as typed (as the tables name it).
    pub model: String,
    /// The scenario file as typed.
    pub scenario: String,
    /// The copy of the vehicle file the case reads, relative to the plan's folder.
    pub model_input: String,
    /// The copy of the scenario file.
    pub scenario_input: String,
    /// The case's `--vary` values, `PATH=VALUE` in the files' units.
    pub overrides: Vec<String>,
}

/// The content of `plan.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// [`PLAN_FORMAT`].
    pub format: String,
    /// [`PLAN_VERSION`].
    pub version: u32,
    /// The dycurv version that planned it.
    pub program_version: String,
    /// The planning command line.
    pub command: String,
    /// The options.
    pub settings: PlanSettings,
    /// Every input file, copied.
    pub inputs: Vec<PlanInput>,
    /// The cases.
    pub cases: Vec<PlanCase>,
}

/// SHA-256 of `bytes`, hexadecimal.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

fn solver_name(s: SolverChoice) -> String {
    use clap::ValueEnum;
    s.to_possible_value()
        .map(|v| v.get_name().to_string())
        .unwrap_or_default()
}

fn canonical(p: &Path) -> Result<PathBuf, CliError> {
    std::fs::canonicalize(p).map_err(|e| CliError::read(p, e))
}

/// The deepest folder holding every one of `files` (absolute paths).
fn common_folder(files: &[PathBuf]) -> PathBuf {
    let mut common: Option<PathBuf> = None;
    for f in files {
        let dir = f.parent().unwrap_or(Path::new("/")).to_path_buf();
        common = Some(match common {
            None => dir,
            Some(c) => {
                let mut out = PathBuf::new();
                for (a, b) in c.components().zip(dir.components()) {
                    if a != b {
                        break;
                    }
                    out.push(a);
                }
                out
            }
        });
    }
    common.unwrap_or_else(|| PathBuf::from("/"))
}

/// `inputs/<file relative to root>` with `/` separators.
fn copy_name(root: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(root).unwrap_or(file);
    let parts: Vec<String> = rel
        .components()
        .filter_map(|c| match c {
            std::path::Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect();
    format!("{INPUTS}/{}", parts.join("/"))
}

/// Writes the plan of the checked `cases` into `args.out` (`dycurv batch --plan-only`):
/// `plan.json` and the copies of every file the cases read, each hashed.
pub fn write_plan(
    args: &BatchArgs,
    cases: &[Case],
    settings: &CaseSettings,
    command: &str,
) -> Result<(), CliError> {
    // every file the cases read: each model and the files it names, each scenario
    let mut model_files: HashMap<PathBuf, Vec<PathBuf>> = HashMap::new();
    let mut all: Vec<PathBuf> = Vec::new();
    let push = |p: PathBuf, all: &mut Vec<PathBuf>| {
        if !all.contains(&p) {
            all.push(p);
        }
    };
    for c in cases {
        if !model_files.contains_key(&c.model) {
            let def = dycurv_rail::topology::VehicleFile::load(&c.model)
                .map_err(|e| CliError::Input(Box::new(e)))?;
            let files = def
                .input_files(&c.model)
                .map_err(|e| CliError::Input(Box::new(e)))?;
            let files = files
                .iter()
                .map(|f| canonical(f))
                .collect::<Result<Vec<_>, _>>()?;
            for f in &files {
                push(f.clone(), &mut all);
            }
            model_files.insert(c.model.clone(), files);
        }
        push(canonical(&c.scenario.path)?, &mut all);
    }
    let root = common_folder(&all);
    let mut dir = RunDir::create(&args.out, command)?;
    let result = (|| -> Result<Plan, CliError> {
        let mut inputs = Vec::new();
        for f in &all {
            let bytes = std::fs::read(f).map_err(|e| CliError::read(f, e))?;
            let file = copy_name(&root, f);
            dir.write_bytes(&file, "a copy of an input file of the plan", &bytes)?;
            inputs.push(PlanInput {
                file,
                original: f.display().to_string(),
                sha256: sha256_hex(&bytes),
                bytes: bytes.len() as u64,
            });
        }
        let plan_cases = cases
            .iter()
            .enumerate()
            .map(|(i, c)| {
                Ok(PlanCase {
                    number: i + 1,
                    folder: c.folder.clone(),
                    model: c.model_label.clone(),
                    scenario: c.scenario.path.display().to_string(),
                    model_input: copy_name(&root, &canonical(&c.model)?),
                    scenario_input: copy_name(&root, &canonical(&c.scenario.path)?),
                    overrides: overrides::labels(&c.scenario.overrides),
                })
            })
            .collect::<Result<Vec<_>, CliError>>()?;
        let plan = Plan {
            format: PLAN_FORMAT.into(),
            version: PLAN_VERSION,
            program_version: env!("CARGO_PKG_VERSION").into(),
            command: command.into(),
            settings: PlanSettings {
                solver: settings.solver.map(solver_name),
                rk4_step_auto: settings.rk4_step_auto,
                summary_only: settings.summary_only,
                units: settings.units.name().into(),
                formats: settings
                    .formats
                    .names()
                    .into_iter()
                    .map(String::from)
                    .collect(),
            },
            inputs,
            cases: plan_cases,
        };
        dir.set_metadata("batch", "planned");
        dir.set_metadata("cases", cases.len());
        dir.write_json(
            PLAN_FILE,
            "the batch plan: every case (model, scenario, --vary values), the options, and the \
             SHA-256 of every input file (copied under inputs/)",
            &plan,
        )?;
        Ok(plan)
    })();
    let plan = match result {
        Ok(p) => p,
        Err(e) => {
            let _ = dir.fail(&e);
            return Err(e);
        }
    };
    let p = dir.finish()?;
    println!(
        "planned {} cases ({} input files copied) in {}\n\
         run them with `dycurv batch run {dir}` (or `--shard K/N`, or `dycurv batch slurm {dir}`), \
         then `dycurv batch merge {dir}`",
        plan.cases.len(),
        plan.inputs.len(),
        p.parent().unwrap_or(Path::new(".")).display(),
        dir = args.out.display()
    );
    Ok(())
}

/// A plan's input file whose bytes no longer match the plan: refused, since a shard would
/// otherwise run other inputs than the ones planned.
#[derive(Debug, thiserror::Error)]
#[error(
    "input file {file} of the plan in {dir} has changed since it was planned (SHA-256 {found}, \
     planned {planned}); plan the batch again"
)]
pub struct ChangedInput {
    /// The plan's folder.
    pub dir: String,
    /// The file.
    pub file: String,
    /// Its hash now (or `missing`).
    pub found: String,
    /// Its hash in the plan.
    pub planned: String,
}

/// A plan read back from its folder, its inputs checked against their hashes.
#[derive(Debug)]
pub struct LoadedPlan {
    /// The plan's folder.
    pub dir: PathBuf,
    /// `plan.json`.
    pub plan: Plan,
    /// SHA-256 of `plan.json`'s bytes: a case's results record it, so that results of an
    /// earlier plan in the same folder are never merged into this one's tables.
    pub id: String,
    /// The options as the runs take them.
    pub settings: CaseSettings,
}

fn bad_plan(dir: &Path, message: String) -> CliError {
    CliError::Model {
        path: Some(dir.join(PLAN_FILE)),
        line: None,
        field: "plan".into(),
        message,
    }
}

/// Reads `dir/plan.json` and checks every input copy against its hash (a changed or missing
/// copy is [`ChangedInput`], bad input).
pub fn load(dir: &Path) -> Result<LoadedPlan, CliError> {
    let path = dir.join(PLAN_FILE);
    let bytes = std::fs::read(&path).map_err(|e| {
        CliError::read(
            &path,
            std::io::Error::new(
                e.kind(),
                format!(
                    "{e} (a plan's folder holds plan.json: make one with `dycurv batch MODELS... \
                     --plan-only --out DIR`)"
                ),
            ),
        )
    })?;
    let plan: Plan = serde_json::from_slice(&bytes).map_err(|e| CliError::Parse {
        path: path.clone(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    if plan.format != PLAN_FORMAT || plan.version != PLAN_VERSION {
        return Err(bad_plan(
            dir,
            format!(
                "format {:?} version {}: this dycurv reads {PLAN_FORMAT:?} version {PLAN_VERSION}",
                plan.format, plan.version
            ),
        ));
    }
    for input in &plan.inputs {
        let p = dir.join(&input.file);
        let found = std::fs::read(&p)
            .map(|b| sha256_hex(&b))
            .unwrap_or_else(|_| "missing".into());
        if found != input.sha256 {
            return Err(CliError::Input(Box::new(ChangedInput {
                dir: dir.display().to_string(),
                file: input.file.clone(),
                found,
                planned: input.sha256.clone(),
            })));
        }
    }
    let solver = match &plan.settings.solver {
        None => None,
        Some(s) => Some(
            <SolverChoice as clap::ValueEnum>::from_str(s, false)
                .map_err(|_| bad_plan(dir, format!("unknown solver {s:?}")))?,
        ),
    };
    let units = match plan.settings.units.as_str() {
        "si" => UnitSystem::Si,
        "us" => UnitSystem::Us,
        u => return Err(bad_plan(dir, format!("unknown unit system {u:?}"))),
    };
    let formats = TableFormats::from_names(&plan.settings.formats).map_err(|e| bad_plan(dir, e))?;
    let settings = CaseSettings {
        solver,
        rk4_step_auto: plan.settings.rk4_step_auto,
        summary_only: plan.settings.summary_only,
        units,
        formats,
    };
    Ok(LoadedPlan {
        dir: dir.to_path_buf(),
        id: sha256_hex(&bytes),
        plan,
        settings,
    })
}

impl LoadedPlan {
    /// The plan's case `c` as a run takes it: the copies of its files, its overrides applied
    /// (the scenario named as typed at planning; its copy holds the same bytes).
    pub fn case(&self, c: &PlanCase) -> Result<Case, CliError> {
        let mut scn = scenario::load(&self.dir.join(&c.scenario_input))?;
        scn.path = PathBuf::from(&c.scenario);
        let ovs = c
            .overrides
            .iter()
            .map(|o| overrides::parse_override(o))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| bad_plan(&self.dir, format!("case {}: {e}", c.number)))?;
        let scenario = overrides::with_scenario_overrides(&scn, &ovs)?;
        Ok(Case {
            model: self.dir.join(&c.model_input),
            model_label: c.model.clone(),
            scenario,
            folder: c.folder.clone(),
        })
    }

    /// Checks that every file the plan's models read is one of the plan's copies, unchanged:
    /// a model whose geometry file is named by an absolute path reads that file, which must
    /// then still hold the planned bytes.
    pub fn check_model_inputs(&self) -> Result<(), CliError> {
        let mut known: HashMap<PathBuf, &PlanInput> = HashMap::new();
        for i in &self.plan.inputs {
            if let Ok(p) = std::fs::canonicalize(self.dir.join(&i.file)) {
                known.insert(p, i);
            }
            known.insert(PathBuf::from(&i.original), i);
        }
        let mut models: Vec<&str> = self
            .plan
            .cases
            .iter()
            .map(|c| c.model_input.as_str())
            .collect();
        models.sort_unstable();
        models.dedup();
        for m in models {
            let path = self.dir.join(m);
            let def = dycurv_rail::topology::VehicleFile::load(&path)
                .map_err(|e| CliError::Input(Box::new(e)))?;
            let files = def
                .input_files(&path)
                .map_err(|e| CliError::Input(Box::new(e)))?;
            for f in files {
                let c = canonical(&f)?;
                let found = std::fs::read(&c)
                    .map(|b| sha256_hex(&b))
                    .unwrap_or_else(|_| "missing".into());
                match known.get(&c) {
                    Some(i) if i.sha256 == found => {}
                    Some(i) => {
                        return Err(CliError::Input(Box::new(ChangedInput {
                            dir: self.dir.display().to_string(),
                            file: c.display().to_string(),
                            found,
                            planned: i.sha256.clone(),
                        })))
                    }
                    None => {
                        return Err(bad_plan(
                            &self.dir,
                            format!(
                                "the model {m} reads {}, which is not one of the plan's inputs",
                                c.display()
                            ),
                        ))
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_known_text() {
        // FIPS 180-2 example: SHA-256("abc")
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn copies_keep_the_files_relative_layout() {
        let files = vec![
            PathBuf::from("/a/models/m.ron"),
            PathBuf::from("/a/profiles/w.txt"),
            PathBuf::from("/a/models/scenarios/s.ron"),
        ];
        let root = common_folder(&files);
        assert_eq!(root, PathBuf::from("/a"));
        assert_eq!(copy_name(&root, &files[0]), "inputs/models/m.ron");
        assert_eq!(copy_name(&root, &files[2]), "inputs/models/scenarios/s.ron");
    }
}
