//! The `dycurv` command-line program.

use std::path::Path;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use dycurv::commands::{
    self, batch::BatchAction, batch::BatchCommand, CompareArgs, DescribeArgs, ExpandArgs,
    GeometryArgs, RunArgs, StabilityArgs, SteadyArgs, TrackArgs,
};
use dycurv::error::CliError;

const ABOUT: &str = "Rail vehicle dynamics: dynamic curving, steady curving and hunting \
stability of rail vehicles described in text (RON) files, in the spirit of the 1983 DYCURV \
program.";

const LONG_ABOUT: &str = "\
dycurv simulates rail vehicles: a generic multibody DAE core with a rail plug-in (track \
geometry, wheel/rail profiles and contact geometry, creep forces, flexible rails, steering \
linkages), integrated by RK4 or SUNDIALS CVODE/IDA. A vehicle is a RON text file; so is a \
scenario (track, speed, duration).

Results go to an output folder: CSV time histories with `name [unit]` headers, a JSON \
summary, PNG and SVG plots and a manifest.json listing every file. While a run is in progress, \
or after it failed, the folder holds an INCOMPLETE file naming the failure.";

const AFTER_HELP: &str = "\
Examples:
  dycurv geometry profiles/aar-new-worn-rail.geometry.ron --out out/geometry
  dycurv track models/scenarios/curve-entry-10deg.ron --out out/track
  dycurv describe models/conventional-new-aar.ron --out out/describe
  dycurv run models/conventional-new-aar.ron --scenario models/scenarios/curve-entry-10deg.ron --out out/curve-entry
  dycurv steady models/conventional-new-aar.ron --degree 2.5,5,10,20 --speed 45ft/s --superelevation 6.2 --out out/steady
  dycurv stability models/conventional-new-aar.ron --speeds 40,60,80,100 --units us --out out/stability
  dycurv batch models/*-new-aar.ron --scenarios models/scenarios/curve-entry-5deg.ron,models/scenarios/curve-entry-10deg.ron --out out/batch

Exit codes:
  0  success
  1  internal error (a bug in dycurv, or a subcommand not implemented yet)
  2  bad input: usage, a missing, unreadable or malformed file (the message names file, line \
and field), invalid model data, an input beyond a work limit (the message gives the estimate; \
--allow-large lifts the limits), an unusable output folder
  3  solver failure: results up to the failure are kept, the output folder is marked INCOMPLETE
     (a steady sweep or a batch with failed cases finishes its folder, the failed rows saying why)";

/// The `dycurv` program.
#[derive(Debug, Parser)]
#[command(
    name = "dycurv",
    version,
    about = ABOUT,
    long_about = LONG_ABOUT,
    after_help = AFTER_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Raise every limit on the work and memory of a command (samples, simulated time, RK4
    /// steps, batch cases, track rows, the variable-step solvers' steps per simulated
    /// second) a million times. Without it, an input beyond a limit is refused before
    /// anything runs, naming the estimate (README, "Exit codes").
    #[arg(long, global = true)]
    allow_large: bool,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Tabulate wheel/rail contact geometry against lateral wheelset shift.
    ///
    /// Reads a geometry spec (wheel and rail profiles, gauge, cant, shift range) and writes
    /// geometry.csv (rolling radii, contact angles, wheelset roll and height, contact
    /// positions), geometry.json (flange clearance, equivalent conicity) and plots.
    ///
    /// Example: dycurv geometry profiles/aar-new-worn-rail.geometry.ron --out out/geometry
    Geometry(GeometryArgs),

    /// Tabulate and plot the track of a scenario: plan, curvature, bank, irregularities.
    ///
    /// Writes track.csv (one row per --step of arc length: plan position, heading, design
    /// curvature, bank, lateral alignment, cross-level, the alignment's curvature and the gauge irregularity),
    /// track.json (sections, largest curvature and bank, RMS of each irregularity) and
    /// track.png/svg, to check what a run on that scenario will see.
    ///
    /// Example: dycurv track models/scenarios/curve-entry-10deg-random.ron --out out/track
    Track(TrackArgs),

    /// Simulate one transient scenario (e.g. curve entry through a spiral).
    ///
    /// Writes time histories of wheelset displacements, angles of attack, wheel/rail forces
    /// and contact work, a summary (steady values in the curve and peaks, contact events,
    /// running-safety maxima: L/V, Nadal's derailment quotient, track shift force,
    /// unloading; every maximum also from forces low-pass filtered at the scenario's
    /// lowpass_cutoff, 20 Hz by default, and the track shift force and Y/Q as means over 2 m
    /// of track, against Prud'homme's limit), and plots with the track sections shaded. A wheel
    /// lifting off its rail ends the run (exit 3), keeping the results up to that instant.
    ///
    /// Example: dycurv run models/conventional-new-aar.ron --scenario
    /// models/scenarios/curve-entry-10deg.ron --out out/curve-entry
    Run(RunArgs),

    /// Run one scenario with every solver (RK4, CVODE, IDA) and compare results and cost.
    ///
    /// Example: dycurv compare models/conventional-new-aar.ron --scenario
    /// models/scenarios/curve-entry-10deg.ron --out out/compare
    Compare(CompareArgs),

    /// Solve steady-state curving for a sweep of curvatures, speeds and superelevations.
    ///
    /// Every combination of the listed values is solved; lists are comma-separated and values
    /// may carry a unit suffix (575ft, 45ft/s, 30mph, 6.2deg).
    ///
    /// Example: dycurv steady models/conventional-new-aar.ron --degree 5,10 --speed 45ft/s
    /// --superelevation 6.2 --out out/steady
    Steady(SteadyArgs),

    /// Linearised hunting stability on tangent track: eigenvalues and damping over speeds.
    ///
    /// Example: dycurv stability models/conventional-new-aar.ron --speeds 40,60,80mph --out
    /// out/stability
    Stability(StabilityArgs),

    /// Print a vehicle file as the flat topology the program builds (SI): a report-car
    /// template expanded into bodies, wheelsets and elements, a topology with its assemblies
    /// placed and its names resolved. The text reads back as a vehicle file.
    Expand(ExpandArgs),

    /// Draw and tabulate the topology a vehicle file declares, to see it before running it.
    ///
    /// Reads the file as `dycurv run` does (a report-car template expanded into its flat
    /// topology, a topology's assemblies placed, every name resolved, the model built once to
    /// check it) and writes topology.png/svg (a side view, station along x and height above
    /// rail along y, equal scales: each body a labelled box at its centre of mass with its role,
    /// mass and free directions, each wheelset a circle of its nominal rolling radius labelled
    /// with its type and contact-geometry source, each element a line between its markers, or
    /// between the bodies' centres for friction, rotational and linkage elements, coloured by
    /// kind and labelled with its name), bodies.csv (mass, inertias, station, height, free
    /// directions, couplings), elements.csv (kind, bodies, markers and parameters as text) and
    /// describe.json (counts of bodies, wheelsets, free coordinates, elements by kind; roles).
    /// Bad input is reported naming the file and the field, and nothing is written.
    ///
    /// Example: dycurv describe models/conventional-new-aar.ron --units si --out out/describe
    Describe(DescribeArgs),

    /// Run every model on every scenario, in parallel, and tabulate the results; or plan such a
    /// batch, run it in shards (on this machine or as a Slurm job array), and merge it.
    ///
    /// Every file is read and every case built (as `dycurv run` builds it) before anything
    /// runs: invalid data in any case is bad input and nothing is written. Each case writes its own output folder
    /// (as `dycurv run`) under `cases/`; the batch folder holds `batch.csv`, `batch.json` and
    /// `batch.md` with one row per case. A case whose solver fails keeps its results up to
    /// the failure and the others go on; the batch then exits with 3.
    ///
    /// A planned batch: `dycurv batch MODELS... --plan-only --out DIR` (or `dycurv batch plan
    /// MODELS... --out DIR`) checks and builds every case and writes DIR/plan.json with a copy
    /// of every input file; `dycurv batch run DIR --shard K/N` runs a share of the cases
    /// (skipping those done), `dycurv batch status DIR` counts them, `dycurv batch merge DIR`
    /// writes the same batch.csv|json|md as a local batch, and `dycurv batch slurm DIR
    /// --submit` runs the shards as a Slurm job array with the merge after it. (A model file
    /// named like a subcommand, e.g. `run`, is written `./run`.)
    ///
    /// Example: dycurv batch models/conventional-new-aar.ron models/radial-new-aar.ron
    /// --scenarios models/scenarios/curve-entry-5deg.ron,models/scenarios/curve-entry-10deg.ron
    /// --out out/batch
    #[command(
        subcommand_value_name = "STEP",
        subcommand_help_heading = "Steps of a planned batch"
    )]
    Batch(BatchCommand),
}

/// Checks that every input file named on the command line exists and is a file, so that a
/// typo is reported as bad input naming the file before any work starts.
fn check_inputs(command: &Command) -> Result<(), CliError> {
    let mut files: Vec<&Path> = Vec::new();
    match command {
        Command::Geometry(a) => files.push(&a.spec),
        Command::Track(a) => files.push(&a.scenario),
        Command::Run(a) => {
            files.push(&a.model);
            files.extend(a.scenario.as_deref());
        }
        Command::Compare(a) => {
            files.push(&a.model);
            files.extend(a.scenario.as_deref());
        }
        Command::Steady(a) => files.push(&a.model),
        Command::Stability(a) => files.push(&a.model),
        Command::Expand(a) => files.push(&a.model),
        Command::Describe(a) => files.push(&a.model),
        Command::Batch(b) => {
            let local = match &b.action {
                Some(BatchAction::Plan(a)) => Some(a),
                Some(_) => None,
                None => b.local.as_ref(),
            };
            if let Some(a) = local {
                files.extend(a.models.iter().map(|p| p.as_path()));
                files.extend(a.scenarios.iter().map(|p| p.as_path()));
            }
        }
    }
    for f in files {
        if let Err(e) = std::fs::File::open(f) {
            return Err(CliError::read(f, e));
        }
        if f.is_dir() {
            return Err(CliError::read(
                f,
                std::io::Error::other("is a folder, not a file"),
            ));
        }
    }
    Ok(())
}

fn dispatch(command: &Command) -> Result<(), CliError> {
    check_inputs(command)?;
    match command {
        Command::Geometry(a) => commands::geometry::main(a),
        Command::Track(a) => commands::track::main(a),
        Command::Run(a) => commands::run::main(a),
        Command::Compare(a) => commands::run::compare(a),
        Command::Steady(a) => commands::run::steady(a),
        Command::Stability(a) => commands::run::stability(a),
        Command::Expand(a) => commands::expand::main(a),
        Command::Describe(a) => commands::describe::main(a),
        Command::Batch(b) => commands::run::batch(b),
    }
}

fn main() -> ExitCode {
    // clap prints usage errors itself and exits with code 2 (bad input); --help and
    // --version exit with 0.
    dycurv::memory::keep_freed_memory();
    let cli = Cli::parse();
    dycurv::limits::set_allow_large(cli.allow_large);
    match dispatch(&cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", e.report());
            let code = u8::try_from(e.exit_code()).unwrap_or(1);
            ExitCode::from(code)
        }
    }
}
