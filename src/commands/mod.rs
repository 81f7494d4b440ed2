//! Subcommands of the `dycurv` program: their arguments (parsed by clap in `main.rs`) and
//! entry points.
//!
//! Every entry point takes its argument struct and returns `Result<(), CliError>`; `main`
//! turns the error into a message and an exit code ([`crate::error`]).

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use clap::{Args, ValueEnum};
use dycurv_multibody::units::{Quantity, UnitSystem};

use crate::error::CliError;

pub mod batch;
pub mod describe;
pub mod expand;
pub mod geometry;
pub mod track;

/// Ends a command's output folder: complete (manifest written) when `result` is `Ok`,
/// otherwise marked failed with the error (what was written is kept), and the error returned.
pub fn finish_dir(
    dir: crate::output::RunDir,
    result: Result<(), CliError>,
) -> Result<(), CliError> {
    close_dir(dir, result).map(|_| ())
}

/// [`finish_dir`] returning the manifest's path when `result` is `Ok`: the folder is complete
/// (manifest written); otherwise `INCOMPLETE` names the error and lists the files written
/// before it (kept), and the error is returned. Every command ends its folder through this
/// (or [`finish_dir`]), so that a failure after the folder was opened is named in the marker
/// rather than left to [`crate::output::RunDir`]'s generic "ended without finishing" text.
pub fn close_dir(
    dir: crate::output::RunDir,
    result: Result<(), CliError>,
) -> Result<PathBuf, CliError> {
    match result {
        Ok(()) => Ok(dir.finish()?),
        Err(e) => {
            // keep what was written and say why the rest is missing
            let _ = dir.fail(&e);
            Err(e)
        }
    }
}

/// Unit system of printed and written results (`--units`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum UnitsArg {
    /// SI: m, kg, s, N, rad (small lengths in mm, vehicle speeds in km/h).
    Si,
    /// US customary: ft, slug, s, lb, rad (small lengths in in, vehicle speeds in mph).
    Us,
}

impl UnitsArg {
    /// `"si"` or `"us"`, as in files and JSON summaries.
    pub fn name(self) -> &'static str {
        match self {
            UnitsArg::Si => "si",
            UnitsArg::Us => "us",
        }
    }
}

impl From<UnitsArg> for UnitSystem {
    fn from(u: UnitsArg) -> UnitSystem {
        match u {
            UnitsArg::Si => UnitSystem::Si,
            UnitsArg::Us => UnitSystem::Us,
        }
    }
}

/// A table format (`--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TableFormatArg {
    /// CSV with `name [unit]` headers.
    Csv,
    /// Apache Parquet with the unit in each column's metadata.
    Parquet,
}

/// The `--format` option of every subcommand that writes tables.
#[derive(Debug, Clone, Args)]
pub struct FormatArgs {
    /// Table formats: `csv` (headers `name [unit]`, 10 significant digits), `parquet`
    /// (typed columns, full precision, the unit in each column's metadata; pandas, polars and
    /// pyarrow read it without parsing text) or both, `csv,parquet`. Every table of the
    /// folder is written in each format (`NAME.csv`, `NAME.parquet`).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "csv",
        value_name = "LIST"
    )]
    pub format: Vec<TableFormatArg>,
}

impl FormatArgs {
    /// The table formats the `--format` list names.
    pub fn formats(&self) -> Result<crate::output::TableFormats, CliError> {
        table_formats(&self.format)
    }
}

/// The table formats a `--format` list names.
pub fn table_formats(list: &[TableFormatArg]) -> Result<crate::output::TableFormats, CliError> {
    let names: Vec<&str> = list
        .iter()
        .map(|f| match f {
            TableFormatArg::Csv => "csv",
            TableFormatArg::Parquet => "parquet",
        })
        .collect();
    crate::output::TableFormats::from_names(&names)
        .map_err(|e| CliError::Usage(format!("--format: {e}")))
}

/// Time integrator of a transient run (`--solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverChoice {
    /// Classical 4th-order Runge-Kutta, fixed step, on the ODE form (explicit).
    Rk4,
    /// SUNDIALS CVODE (variable-order BDF, Newton iteration) on the ODE form.
    Cvode,
    /// SUNDIALS CVODE with the Adams-Moulton formulas (variable order 1-12, Newton iteration)
    /// on the ODE form: for comparison; BDF is the choice for this stiff model.
    CvodeAdams,
    /// SUNDIALS IDA (variable-order BDF) on the DAE form, with contact constraints kept as
    /// algebraic equations.
    Ida,
}

/// The message for an empty entry of a comma-separated list.
const EMPTY_ENTRY: &str =
    "an empty entry was given (two commas in a row, or a comma at either end of the list)";

/// A file named in a comma-separated list (`--scenarios A,B`): any path but an empty one,
/// which is refused saying that an empty entry was given.
pub fn list_path(s: &str) -> Result<PathBuf, String> {
    if s.trim().is_empty() {
        Err(EMPTY_ENTRY.into())
    } else {
        Ok(PathBuf::from(s))
    }
}

/// A number with an optional unit suffix, as typed on the command line: `575`, `575ft`,
/// `45ft/s`, `30mph`, `6.2deg`. Without a suffix the unit is the one `--units` gives for
/// the argument's quantity (documented on each argument).
#[derive(Debug, Clone, PartialEq)]
pub struct Measure {
    /// The number, finite.
    pub value: f64,
    /// The unit suffix as typed (e.g. `"ft/s"`), if any; not yet checked against the
    /// argument's quantity.
    pub unit: Option<String>,
}

impl FromStr for Measure {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim();
        if s.is_empty() {
            return Err(EMPTY_ENTRY.into());
        }
        // The longest prefix that parses as a number is the value; the rest is the unit.
        let split = (1..=s.len())
            .rev()
            .filter(|&i| s.is_char_boundary(i))
            .find(|&i| s[..i].parse::<f64>().is_ok())
            .ok_or_else(|| format!("{s:?} does not start with a number"))?;
        let value: f64 = s[..split]
            .parse()
            .map_err(|_| format!("{s:?}: bad number"))?;
        if !value.is_finite() {
            return Err(format!("{s:?} is not a finite number"));
        }
        let unit = s[split..].trim();
        Ok(Measure {
            value,
            unit: (!unit.is_empty()).then(|| unit.to_string()),
        })
    }
}

/// A comma-separated list of [`Measure`]s with the unit written once, at its end, for every
/// value: `--speeds 40,60,80mph` is 40, 60 and 80 mph (a list whose values all carry their
/// unit, or none does, is returned as it is).
///
/// # Errors
/// A usage error naming `--arg` when some values carry a unit and others do not, other than
/// the last alone: which unit the bare ones are in would be a guess.
pub fn shared_unit(list: &[Measure], arg: &str) -> Result<Vec<Measure>, CliError> {
    let with_unit = list.iter().filter(|m| m.unit.is_some()).count();
    let last = list.last().and_then(|m| m.unit.clone());
    match (with_unit, last) {
        (0, _) => Ok(list.to_vec()),
        (n, _) if n == list.len() => Ok(list.to_vec()),
        (1, Some(u)) => Ok(list
            .iter()
            .map(|m| Measure {
                value: m.value,
                unit: Some(u.clone()),
            })
            .collect()),
        _ => {
            let typed: Vec<String> = list.iter().map(|m| m.to_string()).collect();
            Err(CliError::Usage(format!(
                "--{arg} {}: give every value its unit, or none, or the unit once after the \
                 last value (it then applies to all)",
                typed.join(",")
            )))
        }
    }
}

/// Quantities whose units may be used for each other on the command line (a radius may be
/// typed in mm or ft, a speed in ft/s or mph, an angle in deg or rad).
fn family(q: Quantity) -> &'static [Quantity] {
    use Quantity as Q;
    match q {
        Q::Length | Q::SmallLength => &[Q::Length, Q::SmallLength],
        Q::Speed | Q::VehicleSpeed => &[Q::Speed, Q::VehicleSpeed],
        Q::Angle | Q::AngleDeg => &[Q::Angle, Q::AngleDeg],
        Q::Dimensionless => &[Q::Dimensionless],
        Q::Time => &[Q::Time],
        Q::Frequency => &[Q::Frequency],
        Q::Mass => &[Q::Mass],
        Q::MassPerLength => &[Q::MassPerLength],
        Q::Inertia => &[Q::Inertia],
        Q::Force => &[Q::Force],
        Q::Moment => &[Q::Moment],
        Q::Stiffness => &[Q::Stiffness],
        Q::RotationalStiffness => &[Q::RotationalStiffness],
        Q::Damping => &[Q::Damping],
        Q::RotationalDamping => &[Q::RotationalDamping],
        Q::AngularSpeed => &[Q::AngularSpeed],
        Q::Acceleration => &[Q::Acceleration],
        Q::Curvature => &[Q::Curvature],
        Q::WorkPerDistance => &[Q::WorkPerDistance],
        Q::WorkPerDistanceArea => &[Q::WorkPerDistanceArea],
        Q::Energy => &[Q::Energy],
        Q::Power => &[Q::Power],
        Q::Stress => &[Q::Stress],
        Q::Area => &[Q::Area],
    }
}

impl Measure {
    /// The value in SI. Without a suffix the value is in `system`'s unit of `quantity`
    /// (e.g. ft for a [`Quantity::Length`] with [`UnitSystem::Us`]); with one, the suffix must
    /// be the label of a unit of that quantity (or of its small/large sibling: `mm`, `m`, `in`,
    /// `ft` for lengths; `m/s`, `ft/s`, `km/h`, `mph` for speeds; `rad`, `deg` for angles),
    /// compared case-insensitively. `arg` names the command-line option in the error.
    pub fn to_si(
        &self,
        quantity: Quantity,
        system: UnitSystem,
        arg: &str,
    ) -> Result<f64, CliError> {
        let bad = |msg: String| CliError::Usage(format!("--{arg} {self}: {msg}"));
        let factor = match &self.unit {
            None => system.factor_to_si(quantity),
            Some(u) => {
                let mut known: Vec<(&'static str, f64)> = Vec::new();
                for sys in UnitSystem::ALL {
                    for &q in family(quantity) {
                        let unit = sys.unit(q);
                        if !known.iter().any(|(l, _)| *l == unit.label) {
                            known.push((unit.label, unit.factor_to_si));
                        }
                    }
                }
                match known.iter().find(|(l, _)| l.eq_ignore_ascii_case(u)) {
                    Some((_, f)) => *f,
                    None => {
                        let list: Vec<&str> = known.iter().map(|(l, _)| *l).collect();
                        return Err(bad(format!(
                            "unknown unit {u:?}: not a unit of {quantity}; use one of {}",
                            list.join(", ")
                        )));
                    }
                }
            }
        };
        let si = self.value * factor;
        if si.is_finite() {
            Ok(si)
        } else {
            Err(bad("the value is out of range".into()))
        }
    }
}

impl fmt::Display for Measure {
    /// As typed, the number in exponent form when it is very large or very small (`1e308`,
    /// not its 309 digits).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.value;
        let number = if v != 0.0 && !(1e-6..1e15).contains(&v.abs()) {
            format!("{v:e}")
        } else {
            format!("{v}")
        };
        write!(f, "{number}{}", self.unit.as_deref().unwrap_or(""))
    }
}

/// Arguments of `dycurv run`: one transient simulation.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Vehicle model file (RON), e.g. `models/conventional-new-aar.ron`.
    pub model: PathBuf,
    /// Scenario file (RON): track layout and irregularities, speed, start, duration, solver,
    /// output interval (format: `models/README.md`). Default:
    /// `models/scenarios/curve-entry-10deg.ron` relative to the working directory, or else
    /// `scenarios/curve-entry-10deg.ron` beside the model file.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Time integrator; default: the one the scenario names.
    #[arg(long, value_enum)]
    pub solver: Option<SolverChoice>,
    /// Output folder; default `out/<scenario or model file stem>`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Unit system of the results; default: that of the model file.
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// Fixed step(s) of `--solver rk4`, in s (`ms` suffix allowed): one value for every
    /// contact mode, or two, `TREAD,FLANGE`, for runs without and with flange contact.
    /// Default: the report's 1983 scheme, 0.75 ms without and 0.5 ms with flange contact. On
    /// the conventional car those steps exceed the stability bound of the centre-plate
    /// friction's viscous band (about 0.35 ms), whose torque then chatters across the band
    /// without diverging; `dycurv compare` finds the largest stable step.
    #[arg(long, value_delimiter = ',', num_args = 1..=2, value_name = "H", conflicts_with = "rk4_step_auto", allow_negative_numbers = true)]
    pub rk4_step: Vec<Measure>,
    /// For `--solver rk4`: one fixed step for the whole run, chosen as 0.8 of the smallest
    /// stable RK4 step of the car linearised at its initial state (the centre-plate band's
    /// decay, about 0.35 ms, on the baseline cars); printed, and checked again at the final
    /// state.
    #[arg(long)]
    pub rk4_step_auto: bool,
    /// Table formats (`--format`).
    #[command(flatten)]
    pub format: FormatArgs,
    /// Change one value of the vehicle definition for this run, `PATH=VALUE` (repeatable):
    /// `PATH` is the field's dotted path as `models/README.md` names it, through enums and by
    /// list index or name (`truck.primary.kx`, `wheelset.contact.mu_flange`,
    /// `truck.secondary.yaw.breakaway`, `trucks.truck1.station`), `VALUE` a number in the model
    /// file's units or another value as the file writes it (`truck.secondary.yaw.rate=OwnFrames`,
    /// `wheelset.contact.creep_law=LinearKalker`); a path starting `scenario.` changes the
    /// scenario file's value instead (`scenario.speed`, `scenario.duration`,
    /// `scenario.track.sections.1.shape=Linear`), in its units. Recorded in the run's manifest
    /// and summary (`overrides`).
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = crate::simulation::overrides::parse_override)]
    pub set: Vec<crate::simulation::overrides::Override>,
}

impl RunArgs {
    /// The RK4 step schedule `--rk4-step` asks for (`None`: the scenario's default, the
    /// report's scheme); each step must be positive and finite.
    pub fn rk4_schedule(&self) -> Result<Option<dycurv_solvers::StepSchedule>, CliError> {
        if self.rk4_step.len() > 2 {
            return Err(CliError::Usage(format!(
                "--rk4-step takes one step or two (TREAD,FLANGE), got {}",
                self.rk4_step.len()
            )));
        }
        let mut h = Vec::with_capacity(self.rk4_step.len());
        for m in &self.rk4_step {
            let v = match m.unit.as_deref() {
                Some(u) if u.eq_ignore_ascii_case("ms") => m.value * 1e-3,
                _ => m.to_si(Quantity::Time, UnitSystem::Si, "rk4-step")?,
            };
            if !(v > 0.0 && v.is_finite()) {
                return Err(CliError::Usage(format!(
                    "--rk4-step {m}: a step must be positive"
                )));
            }
            h.push(v);
        }
        Ok(match h.len() {
            0 => None,
            1 => Some(dycurv_solvers::StepSchedule::Fixed(h[0])),
            _ => Some(dycurv_solvers::StepSchedule::ByModeClass(h)),
        })
    }

    /// The output folder: `--out`, or `out/<stem of the scenario file, else the model file>`.
    pub fn out_dir(&self) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| default_out(self.scenario.as_deref().unwrap_or(&self.model)))
    }
}

/// `out/<file stem>`.
pub fn default_out(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".to_string());
    PathBuf::from("out").join(stem)
}

/// Arguments of `dycurv compare`: the same scenario with each solver, compared.
#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    /// Vehicle model file (RON).
    pub model: PathBuf,
    /// Scenario file (RON); default: `models/scenarios/curve-entry-10deg.ron` relative to the
    /// working directory, or else `scenarios/curve-entry-10deg.ron` beside the model file.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Unit system of the results; default: that of the model file.
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// Relative tolerance of the reference solution (CVODE BDF, events located).
    #[arg(
        long,
        default_value_t = 1e-9,
        value_name = "RTOL",
        allow_negative_numbers = true
    )]
    pub reference_rtol: f64,
    /// Table formats (`--format`).
    #[command(flatten)]
    pub format: FormatArgs,
    /// Change one value of the model or scenario, `PATH=VALUE` (repeatable), as for
    /// `dycurv run --set`; every solver runs with it.
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = crate::simulation::overrides::parse_override)]
    pub set: Vec<crate::simulation::overrides::Override>,
}

/// Secondary-yaw (centre-plate) torque assumed in a steady-state solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CentrePlateArg {
    /// Zero torque at the centre plate: the dynamic model's limit at rest (the viscous band
    /// of the Coulomb friction gives no torque without relative yaw rate).
    Zero,
    /// The breakaway torque `T_o` acting, opposing the truck's yaw relative to the carbody
    /// (the assumption of the report's interim steady-state analysis, Table 3.5).
    Breakaway,
}

/// How centre-plate Coulomb friction is linearised for `dycurv stability`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CentrePlateLinear {
    /// Broken away (sliding): Coulomb friction linearised about sliding has zero slope, so the
    /// trucks are free to yaw relative to the carbody.
    Sliding,
    /// Stuck in the viscous band: the band slope acts as a yaw damper between truck and
    /// carbody (depends on the band slope, a numerical regularisation of the friction).
    Band,
}

impl CentrePlateLinear {
    /// `"sliding"` or `"band"`, as on the command line and in `stability.json`.
    pub fn name(self) -> &'static str {
        match self {
            CentrePlateLinear::Sliding => "sliding",
            CentrePlateLinear::Band => "band",
        }
    }
}

/// Arguments of `dycurv steady`: steady-state curving on constant-radius curves; every
/// combination of the listed radii (or degrees of curve), speeds and superelevations is
/// solved (a sweep).
#[derive(Debug, Clone, Args)]
#[command(group(clap::ArgGroup::new("curvature").required(true).args(["radius", "degree"])))]
#[command(group(clap::ArgGroup::new("running").required(true).args(["speed", "cant_deficiency"])))]
pub struct SteadyArgs {
    /// Vehicle model file (RON).
    pub model: PathBuf,
    /// Curve radii, comma-separated; m (`--units si`) or ft (`--units us`) unless suffixed,
    /// e.g. `575ft,1146ft` or `575,1146ft` (a unit after the last value applies to all).
    #[arg(long, value_delimiter = ',', num_args = 1.., value_name = "R", allow_negative_numbers = true)]
    pub radius: Vec<Measure>,
    /// Degrees of curve (chord definition, 100 ft chord), comma-separated, e.g. `5,10,20`.
    #[arg(long, value_delimiter = ',', num_args = 1.., value_name = "D", allow_negative_numbers = true)]
    pub degree: Vec<Measure>,
    /// Vehicle speeds, comma-separated; km/h (`--units si`) or mph (`--units us`) unless
    /// suffixed, e.g. `45ft/s` or `30,45ft/s` (a unit after the last value applies to all).
    #[arg(long, value_delimiter = ',', num_args = 1.., value_name = "V", allow_negative_numbers = true)]
    pub speed: Vec<Measure>,
    /// Instead of speeds: cant deficiencies `phi_d = V^2 / (g R) - phi_se` (report eq. 2-2),
    /// comma-separated, degrees unless suffixed; each case runs at the speed that gives it on
    /// its curve and superelevation (0 = balance speed; negative = cant excess, down to
    /// minus the superelevation, i.e. standing).
    #[arg(long, value_delimiter = ',', num_args = 1.., value_name = "PHI_D", allow_negative_numbers = true)]
    pub cant_deficiency: Vec<Measure>,
    /// Superelevation (bank) angles, comma-separated; degrees unless suffixed; below 28.6 deg
    /// (0.5 rad) in magnitude.
    #[arg(long, value_delimiter = ',', num_args = 1.., required = true, value_name = "E", allow_negative_numbers = true)]
    pub superelevation: Vec<Measure>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Unit system of unsuffixed inputs and of the results; default: that of the model file.
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// Centre-plate (secondary yaw) torque: `zero` or `breakaway` (`T_o` acting).
    #[arg(long, value_enum, default_value = "zero")]
    pub centre_plate: CentrePlateArg,
    /// Table formats (`--format`).
    #[command(flatten)]
    pub format: FormatArgs,
    /// Change one value of the vehicle definition, `PATH=VALUE` (repeatable), as for
    /// `dycurv run --set`.
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = crate::simulation::overrides::parse_override)]
    pub set: Vec<crate::simulation::overrides::Override>,
}

/// Arguments of `dycurv stability`: linearised hunting stability (eigenvalues) on tangent
/// track over a list of speeds.
#[derive(Debug, Clone, Args)]
pub struct StabilityArgs {
    /// Vehicle model file (RON).
    pub model: PathBuf,
    /// Speeds, comma-separated; km/h (`--units si`) or mph (`--units us`) unless suffixed
    /// (`40,60,80mph`: a unit after the last value applies to all).
    #[arg(long, value_delimiter = ',', num_args = 1.., required = true, value_name = "LIST", allow_negative_numbers = true)]
    pub speeds: Vec<Measure>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Unit system of unsuffixed inputs and of the results; default: that of the model file.
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// How the centre-plate (truck-to-carbody yaw) Coulomb friction enters the linearisation:
    /// `sliding` (broken away: no yaw restraint, the interim report's assumption) or `band`
    /// (stuck: its viscous band linearised; the result then depends on the band slope, a
    /// numerical regularisation).
    #[arg(long, value_enum, default_value = "sliding")]
    pub centre_plate: CentrePlateLinear,
    /// Also find the nonlinear critical speed: build a hunting limit cycle at the highest
    /// listed speed (every wheelset displaced by half the flange clearance, 6 s), then
    /// decelerate to the lowest listed speed and report where the oscillation dies out (the
    /// centre-plate friction as in the model file). Needs two different speeds. Writes
    /// nonlinear.json, nonlinear.csv, nonlinear_history.csv and nonlinear.png/svg after the
    /// linear results; a solver failure (a wheel lifting off as the hunting strikes the
    /// flanges) keeps those and the run up to the failure (exit 3).
    #[arg(long)]
    pub nonlinear: bool,
    /// Deceleration of the nonlinear critical-speed run; m/s^2 (`si`) or ft/s^2 (`us`)
    /// unless suffixed; default 0.5 m/s^2.
    #[arg(
        long,
        value_name = "A",
        requires = "nonlinear",
        allow_hyphen_values = true
    )]
    pub deceleration: Option<Measure>,
    /// With `--nonlinear`: trace the bifurcation diagram by stepped continuation instead of a
    /// decelerating run, every STEP between the lowest and the highest listed speed (km/h or
    /// mph unless suffixed). Down branch: a hunting limit cycle built at the highest speed
    /// (every wheelset displaced 5 mm), then `--dwell` seconds per speed stepping down, each
    /// from the last state. Up branch: each speed from the car at rest with its leading
    /// wheelset displaced 0.1 mm, in parallel on all cores. Each wheelset's amplitude is half
    /// its peak-to-peak lateral displacement over the last 2 s of a dwell; the nonlinear
    /// critical speed is the lowest speed of the down branch before its amplitude falls below
    /// a tenth of the branch's largest. The linear analysis is made at every speed of the
    /// continuation. Writes bifurcation.csv, bifurcation.json and the diagram
    /// bifurcation.png/svg with the linear and nonlinear critical speeds marked.
    #[arg(
        long,
        value_name = "STEP",
        requires = "nonlinear",
        conflicts_with = "deceleration"
    )]
    pub speed_step: Option<Measure>,
    /// Seconds at each speed of the continuation (`--speed-step`); default 10 (DYTSI's).
    #[arg(long, value_name = "T", requires = "speed_step")]
    pub dwell: Option<f64>,
    /// Which branches of the continuation to trace (`--speed-step`).
    #[arg(long, value_enum, default_value = "both", requires = "speed_step")]
    pub branches: BranchesArg,
    /// Also write each speed's linearised system matrix `A = df/dx` (SI, states named as in
    /// the results) as `system_matrix_K.csv`, for comparing with another program's Jacobian.
    #[arg(long)]
    pub write_matrix: bool,
    /// Table formats (`--format`).
    #[command(flatten)]
    pub format: FormatArgs,
    /// Change one value of the vehicle definition, `PATH=VALUE` (repeatable), as for
    /// `dycurv run --set`.
    #[arg(long = "set", value_name = "PATH=VALUE", value_parser = crate::simulation::overrides::parse_override)]
    pub set: Vec<crate::simulation::overrides::Override>,
}

/// The branches of `dycurv stability --nonlinear --speed-step`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BranchesArg {
    /// Both: the up branch, then the down branch.
    Both,
    /// From the centred car at each speed.
    Up,
    /// From a limit cycle at the highest speed, stepping down.
    Down,
}

/// Arguments of `dycurv expand`: a vehicle file as the flat topology the program builds.
#[derive(Debug, Clone, Args)]
pub struct ExpandArgs {
    /// Vehicle file (RON): a report-car template (`Vehicle(...)`) or a topology
    /// (`Topology(...)`, in SI).
    pub model: PathBuf,
    /// Write the expansion to this file instead of standard output (its folder is made if
    /// missing).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Arguments of `dycurv describe`: a vehicle file's topology as a picture and tables.
#[derive(Debug, Clone, Args)]
pub struct DescribeArgs {
    /// Vehicle file (RON): a report-car template (`Vehicle(...)`, shown as the flat topology
    /// it expands into) or a topology (`Topology(...)`, its assemblies placed).
    pub model: PathBuf,
    /// Output folder: `topology.png|svg`, `bodies.csv`, `elements.csv`, `describe.json` and
    /// `manifest.json`. Nothing is written when the file is bad input.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Unit system of the tables, the summary and the picture's axes; default: the model
    /// file's. Angles are in rad; a wheelset's pitch inertia is its spin inertia.
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// Table formats (`--format`).
    #[command(flatten)]
    pub format: FormatArgs,
}

/// Arguments of `dycurv geometry`: the wheel/rail contact-geometry preprocessor.
#[derive(Debug, Clone, Args)]
pub struct GeometryArgs {
    /// Geometry specification (RON): wheel and rail profiles, gauge, rail cant, shift range.
    pub spec: PathBuf,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Unit of the lengths in the results: mm (`si`) or in (`us`); default: the spec's
    /// `display_unit`. Angles are always in rad in the CSV (degrees in the plots).
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// Table formats (`--format`).
    #[command(flatten)]
    pub format: FormatArgs,
}

/// Arguments of `dycurv track`: a scenario's track as a table and plots.
#[derive(Debug, Clone, Args)]
pub struct TrackArgs {
    /// Scenario file (RON) whose `track` is tabulated (sections, bank axis, irregularities).
    pub scenario: PathBuf,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Unit system of the results; default: the scenario's.
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// Arc length between rows, with an optional unit suffix (`1ft`, `0.5m`); default one
    /// length unit of the chosen system (1 ft or 1 m).
    #[arg(long, value_name = "LENGTH", allow_hyphen_values = true)]
    pub step: Option<Measure>,
    /// Table formats (`--format`).
    #[command(flatten)]
    pub format: FormatArgs,
}

/// Arguments of `dycurv batch`: every model on every scenario.
#[derive(Debug, Clone, Args)]
pub struct BatchArgs {
    /// Vehicle model files (RON), one or more, e.g. `models/*.ron`.
    #[arg(required = true, num_args = 1..)]
    pub models: Vec<PathBuf>,
    /// Scenario files (RON), comma-separated or repeated; every model runs on every one.
    /// Default: `models/scenarios/curve-entry-10deg.ron` relative to the working directory,
    /// or else `scenarios/curve-entry-10deg.ron` beside the first model file.
    #[arg(long, value_delimiter = ',', value_name = "FILE", value_parser = list_path)]
    pub scenarios: Vec<PathBuf>,
    /// Time integrator for every case; default: the one each scenario names.
    #[arg(long, value_enum)]
    pub solver: Option<SolverChoice>,
    /// Batch output folder: `batch.csv|json|md` and `cases/<model>--<scenario>/`.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Unit system of the results; default: that of the first model file.
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// Cases run at the same time (threads); default: the CPUs Slurm gave the task
    /// (`SLURM_CPUS_PER_TASK`), else the number of CPUs.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(usize))]
    pub jobs: Option<usize>,
    /// Write only each case's `summary.json` (and its manifest), not its `history.csv` and
    /// plots: for sweeps of many cases (a 9 s case's history is about 6 MB, and writing it
    /// and the plots takes most of a case's time). The batch tables are the same.
    #[arg(long)]
    pub summary_only: bool,
    /// With `--solver rk4`: each case at one fixed step, 0.8 of its linearised car's stability
    /// bound at the start (as `dycurv run --rk4-step-auto`) instead of the report's 1983 steps.
    #[arg(long)]
    pub rk4_step_auto: bool,
    /// Vary one value of the vehicle definitions, `PATH=V1,V2,...` (repeatable; the field
    /// paths and values as for `dycurv run --set`, numbers in each model file's units, commas
    /// inside a value's brackets not separating values): every model runs
    /// on every scenario at every combination of the values, the first `--vary` varying
    /// slowest; the batch tables gain a `parameters` column. `scenario.` paths vary every
    /// scenario's values (`scenario.speed=30,45,60`). E.g. `--vary
    /// truck.primary.kx=67500,135000,270000 --vary wheelset.contact.mu_flange=0.2,0.3,0.4`
    /// (9 cases per model and scenario).
    #[arg(long, value_name = "PATH=V1,V2,...", value_parser = crate::simulation::overrides::parse_variation)]
    pub vary: Vec<crate::simulation::overrides::Variation>,
    // not a flattened `FormatArgs`: `dycurv batch` holds these arguments as an optional
    // flattened group (the legacy form beside its steps), and a group nested in it would
    // change when clap takes the legacy form as given
    /// Table formats: `csv` (headers `name [unit]`, 10 significant digits), `parquet`
    /// (typed columns, full precision, the unit in each column's metadata; pandas, polars and
    /// pyarrow read it without parsing text) or both, `csv,parquet`. Every table of the
    /// folder is written in each format (`NAME.csv`, `NAME.parquet`).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "csv",
        value_name = "LIST"
    )]
    pub format: Vec<TableFormatArg>,
    /// Check and build every case, then write the plan instead of running it:
    /// `DIR/plan.json` (every case with its model, scenario and `--vary` values, the options,
    /// and the SHA-256 of every input file: models, scenarios, geometry specs, profiles,
    /// functions files) and a copy of those files under `DIR/inputs/`. Run it with
    /// `dycurv batch run DIR [--shard K/N]`, merge with `dycurv batch merge DIR`.
    #[arg(long)]
    pub plan_only: bool,
}

/// Entry points of the simulation subcommands (implemented in [`crate::simulation`]).
pub mod run {
    use super::batch::{BatchAction, BatchCommand};
    use super::{CompareArgs, RunArgs, StabilityArgs, SteadyArgs};
    use crate::error::CliError;

    /// `dycurv run`: one transient simulation (see [`crate::simulation::command`]).
    pub fn main(args: &RunArgs) -> Result<(), CliError> {
        crate::simulation::command::run_main(args)
    }

    /// `dycurv compare`: every solver on one scenario (see [`crate::simulation::compare`]).
    pub fn compare(args: &CompareArgs) -> Result<(), CliError> {
        crate::simulation::compare::compare_main(args)
    }

    /// `dycurv steady`: steady-state curving (see [`crate::simulation::steady`]).
    pub fn steady(args: &SteadyArgs) -> Result<(), CliError> {
        crate::simulation::steady::steady_main(args)
    }

    /// `dycurv stability`: linearised hunting stability on tangent track (see
    /// [`crate::simulation::stability`]).
    pub fn stability(args: &StabilityArgs) -> Result<(), CliError> {
        crate::simulation::stability::stability_main(args)
    }

    /// `dycurv batch`: every model on every scenario, in parallel (see
    /// [`crate::simulation::batch`]), or a step of a planned batch (see
    /// [`crate::simulation::sweep`]).
    pub fn batch(cmd: &BatchCommand) -> Result<(), CliError> {
        use crate::simulation::{batch, sweep};
        match &cmd.action {
            None => match &cmd.local {
                Some(args) => batch::batch_main(args),
                None => Err(CliError::Usage(
                    "dycurv batch: give the model files and --out DIR, or a step (plan, run, \
                     merge, status, slurm); see `dycurv batch --help`"
                        .into(),
                )),
            },
            Some(BatchAction::Plan(args)) => {
                let mut args = args.clone();
                args.plan_only = true;
                batch::batch_main(&args)
            }
            Some(BatchAction::Run(a)) => sweep::shard::run_main(a),
            Some(BatchAction::Merge(a)) => sweep::merge::merge_main(a),
            Some(BatchAction::Status(a)) => sweep::shard::status_main(a),
            Some(BatchAction::Slurm(a)) => sweep::slurm::slurm_main(a),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measures_parse_value_and_suffix() {
        let m: Measure = "45ft/s".parse().unwrap();
        assert_eq!(m.value, 45.0);
        assert_eq!(m.unit.as_deref(), Some("ft/s"));
        let m: Measure = "1.5e3".parse().unwrap();
        assert_eq!(m.value, 1500.0);
        assert_eq!(m.unit, None);
        let m: Measure = "-6.2 deg".parse().unwrap();
        assert_eq!((m.value, m.unit.as_deref()), (-6.2, Some("deg")));
        // "5e" is not a number, so "5" is the value and "e" the unit... which the argument's
        // quantity check will reject later; "575m" must not read "575" + "m" wrongly.
        let m: Measure = "575m".parse().unwrap();
        assert_eq!((m.value, m.unit.as_deref()), (575.0, Some("m")));
        assert!("ft".parse::<Measure>().is_err());
        assert!("inf".parse::<Measure>().is_err());
        assert!("NaN".parse::<Measure>().is_err());
    }

    #[test]
    fn measures_convert_with_suffix_or_default_system() {
        let m = |s: &str| s.parse::<Measure>().unwrap();
        let v = m("45ft/s")
            .to_si(Quantity::VehicleSpeed, UnitSystem::Si, "speed")
            .unwrap();
        assert!((v - 45.0 * 0.3048).abs() < 1e-12);
        // Unsuffixed: mph in US units (30 mph = 13.4112 m/s exactly).
        let v = m("30")
            .to_si(Quantity::VehicleSpeed, UnitSystem::Us, "speed")
            .unwrap();
        assert!((v - 13.4112).abs() < 1e-12);
        let v = m("575FT")
            .to_si(Quantity::Length, UnitSystem::Si, "radius")
            .unwrap();
        assert!((v - 175.26).abs() < 1e-9);
        let v = m("6.2")
            .to_si(Quantity::AngleDeg, UnitSystem::Us, "superelevation")
            .unwrap();
        assert!((v - 6.2_f64.to_radians()).abs() < 1e-15);
        let e = m("45kg")
            .to_si(Quantity::VehicleSpeed, UnitSystem::Si, "speed")
            .unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(
            e.to_string().contains("--speed 45kg") && e.to_string().contains("mph"),
            "{e}"
        );
    }

    #[test]
    fn default_out_uses_file_stem() {
        assert_eq!(
            default_out(Path::new("models/scenarios/curve-entry-10deg.ron")),
            PathBuf::from("out/curve-entry-10deg")
        );
    }
}
