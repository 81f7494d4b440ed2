//! Scenario files: the track, speed, duration, solver and outputs of a run.

use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_rail::track::{BankAxis, CurveRadius, Irregularity, Section, Superelevation, TrackSpec};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::error::CliError;

/// Solver named in a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub enum ScenarioSolver {
    /// The 1983 scheme: classical RK4, 0.75 ms without flange contact, 0.5 ms with it.
    Rk4Report,
    /// CVODE BDF with located events.
    #[default]
    Cvode,
    /// IDA on the DAE form (normal forces as algebraic unknowns).
    Ida,
}

/// A scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(rename = "Scenario")]
pub struct ScenarioDef {
    /// Description.
    pub name: String,
    /// Units of the values in this file.
    pub units: UnitSystem,
    /// Track sections, lengths in the file's units (a curve's `Radius` too; cant heights and
    /// their lateral distance as well).
    pub track: TrackSpec,
    /// Constant speed.
    pub speed: f64,
    /// Arc length at which the leading wheelset starts (t = 0).
    #[serde(default)]
    pub leading_wheelset_start: f64,
    /// Duration (s).
    pub duration: f64,
    /// Default solver.
    #[serde(default)]
    pub solver: ScenarioSolver,
    /// Output sampling interval (s).
    #[serde(default = "default_interval")]
    pub output_interval: f64,
    /// Relative tolerance of the variable-step solvers.
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Highest BDF order of CVODE (BDF) and IDA (1 to 5); CVODE-Adams is not limited by it. The default 2 is the highest A-stable
    /// order: orders 3 to 5 damp a lightly damped oscillation (the carbody on its secondary
    /// suspension) less than the equations do when the steps grow long, and at amplitudes
    /// below the error tolerances it can ring on instead of decaying.
    #[serde(default = "default_max_order")]
    pub max_order: usize,
    /// Time over which the run must have settled to count as steady state: the last this many
    /// seconds of the run, all with every vehicle station in the constant-radius curve.
    #[serde(default = "default_settle")]
    pub steady_window: f64,
    /// Cut-off frequency (Hz) of the low-pass filter the summary's filtered maxima are taken
    /// from (`peak_lowpass`, `maxima_lowpass`; see `simulation::lowpass`). The same in every
    /// unit system.
    #[serde(default = "default_lowpass")]
    pub lowpass_cutoff: f64,
    /// Lateral displacements (lengths in the file's units) added at t = 0 to the named
    /// wheelsets (`ws1` the leading, as `dycurv describe` lists them) of the start state: a
    /// transient from offset wheelsets. Default none (the vehicle starts centred).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub initial_lateral: std::collections::BTreeMap<String, f64>,
}

fn default_interval() -> f64 {
    0.005
}
fn default_rtol() -> f64 {
    1e-6
}
fn default_max_order() -> usize {
    2
}
fn default_settle() -> f64 {
    1.0
}
fn default_lowpass() -> f64 {
    super::lowpass::DEFAULT_CUTOFF_HZ
}

/// A scenario converted to SI.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file.
    pub path: PathBuf,
    /// The definition, as read.
    pub def: ScenarioDef,
    /// Track in SI.
    pub track: TrackSpec,
    /// Speed (m/s).
    pub speed: f64,
    /// Start arc length of the leading wheelset (m).
    pub lead_start: f64,
    /// Lateral displacements (m) added to the named wheelsets at t = 0.
    pub initial_lateral: Vec<(String, f64)>,
    /// Changes this case runs with (`dycurv run --set`, `dycurv batch --vary`): those of the
    /// scenario are already applied to `def` (see
    /// [`super::overrides::with_scenario_overrides`]), those of the vehicle are applied when
    /// the vehicle is built; none from a file.
    pub overrides: Vec<super::overrides::Override>,
    /// Implausible but usable values of the scenario (a speed above any rail vehicle's, a start
    /// far outside the track), each a sentence naming file and field; printed on stderr and
    /// listed in `summary.json`'s `warnings`.
    pub warnings: Vec<String>,
}

fn conv(u: UnitSystem, path: &Path, field: &str, v: f64, q: Quantity) -> Result<f64, CliError> {
    u.to_si(v, q).map_err(|e| CliError::Model {
        path: Some(path.to_path_buf()),
        line: None,
        field: field.into(),
        message: e.to_string(),
    })
}

fn conv_irregularity(
    u: UnitSystem,
    path: &Path,
    field: &str,
    irr: &Irregularity,
) -> Result<Irregularity, CliError> {
    let l = |f: &str, v: f64| conv(u, path, &format!("{field}.{f}"), v, Quantity::Length);
    Ok(match irr {
        Irregularity::Sines(c) => Irregularity::Sines(
            c.iter()
                .map(|s| {
                    Ok(dycurv_rail::track::SineComponent {
                        amplitude: l("amplitude", s.amplitude)?,
                        wavelength: l("wavelength", s.wavelength)?,
                        phase: s.phase,
                    })
                })
                .collect::<Result<_, CliError>>()?,
        ),
        Irregularity::Spectrum {
            psd,
            wavelengths: (lmin, lmax),
            components,
            seed,
        } => {
            // spatial frequency: cycles per length; PSD: length^2 per (cycle per length)
            let unit = l("psd", 1.0)?;
            Irregularity::Spectrum {
                psd: psd
                    .iter()
                    .map(|(f, v)| (f / unit, v * unit.powi(3)))
                    .collect(),
                wavelengths: (l("wavelengths.0", *lmin)?, l("wavelengths.1", *lmax)?),
                components: *components,
                seed: *seed,
            }
        }
        Irregularity::Table { s, value } => Irregularity::Table {
            s: s.iter().map(|v| l("s", *v)).collect::<Result<_, _>>()?,
            value: value
                .iter()
                .map(|v| l("value", *v))
                .collect::<Result<_, _>>()?,
        },
    })
}

/// Read and convert a scenario file.
pub fn load(path: &Path) -> Result<Scenario, CliError> {
    let text = dycurv_rail::text::read_to_string(path).map_err(|source| CliError::Io {
        action: crate::error::IoAction::Read,
        path: path.to_path_buf(),
        source,
    })?;
    let def: ScenarioDef = ron::from_str(&text).map_err(|e| CliError::Parse {
        path: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    })?;
    from_def(def, path)
}

/// Check a scenario definition and convert it to SI, as [`load`] does for a file; `path`
/// names it in errors (for a definition built in code, the file it was derived from).
pub fn from_def(def: ScenarioDef, path: &Path) -> Result<Scenario, CliError> {
    let u = def.units;
    let mut sections = Vec::new();
    for (i, s) in def.track.sections.iter().enumerate() {
        let f = |n: &str| format!("track.sections[{i}].{n}");
        sections.push(match *s {
            Section::Tangent { length } => Section::Tangent {
                length: conv(u, path, &f("length"), length, Quantity::Length)?,
            },
            Section::Spiral { length, shape } => Section::Spiral {
                length: conv(u, path, &f("length"), length, Quantity::Length)?,
                shape,
            },
            Section::Curve {
                length,
                radius,
                hand,
                superelevation,
            } => Section::Curve {
                length: conv(u, path, &f("length"), length, Quantity::Length)?,
                radius: match radius {
                    CurveRadius::Radius(r) => {
                        CurveRadius::Radius(conv(u, path, &f("radius"), r, Quantity::Length)?)
                    }
                    other => other,
                },
                hand,
                superelevation: match superelevation {
                    Superelevation::Cant {
                        height,
                        lateral_distance,
                    } => Superelevation::Cant {
                        height: conv(
                            u,
                            path,
                            &f("superelevation.height"),
                            height,
                            Quantity::Length,
                        )?,
                        lateral_distance: conv(
                            u,
                            path,
                            &f("superelevation.lateral_distance"),
                            lateral_distance,
                            Quantity::Length,
                        )?,
                    },
                    other => other,
                },
            },
        });
    }
    let bank_axis = match def.track.bank_axis {
        BankAxis::LowRail { half_distance } => BankAxis::LowRail {
            half_distance: conv(
                u,
                path,
                "track.bank_axis.half_distance",
                half_distance,
                Quantity::Length,
            )?,
        },
        other => other,
    };
    let track = TrackSpec {
        sections,
        bank_axis,
        alignment: def
            .track
            .alignment
            .as_ref()
            .map(|a| conv_irregularity(u, path, "track.alignment", a))
            .transpose()?,
        cross_level: def
            .track
            .cross_level
            .as_ref()
            .map(|a| conv_irregularity(u, path, "track.cross_level", a))
            .transpose()?,
        gauge: def
            .track
            .gauge
            .as_ref()
            .map(|a| conv_irregularity(u, path, "track.gauge", a))
            .transpose()?,
    };
    let speed = conv(u, path, "speed", def.speed, Quantity::Speed)?;
    if speed.is_nan() || speed <= 0.0 {
        return Err(CliError::Model {
            path: Some(path.to_path_buf()),
            line: None,
            field: "speed".into(),
            message: format!("must be positive, got {}", def.speed),
        });
    }
    for (field, v) in [
        ("duration", def.duration),
        ("output_interval", def.output_interval),
        ("rtol", def.rtol),
        ("steady_window", def.steady_window),
        ("lowpass_cutoff", def.lowpass_cutoff),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CliError::Model {
                path: Some(path.to_path_buf()),
                line: None,
                field: field.into(),
                message: format!("must be positive, got {v}"),
            });
        }
    }
    if def.lowpass_cutoff > 0.5 / def.output_interval {
        return Err(CliError::Model {
            path: Some(path.to_path_buf()),
            line: None,
            field: "lowpass_cutoff".into(),
            message: format!(
                "{} Hz is above the output's Nyquist frequency, {} Hz (the history is sampled \
                 every output_interval = {} s)",
                def.lowpass_cutoff,
                0.5 / def.output_interval,
                def.output_interval
            ),
        });
    }
    if def.steady_window > def.duration {
        return Err(CliError::Model {
            path: Some(path.to_path_buf()),
            line: None,
            field: "steady_window".into(),
            message: format!(
                "{} s is longer than the run (duration {} s): the steady values are the means \
                 over the last steady_window seconds, in the constant-radius curve",
                def.steady_window, def.duration
            ),
        });
    }
    if !(1..=5).contains(&def.max_order) {
        return Err(CliError::Model {
            path: Some(path.to_path_buf()),
            line: None,
            field: "max_order".into(),
            message: format!("must be 1 to 5, got {}", def.max_order),
        });
    }
    let lead_start = conv(
        u,
        path,
        "leading_wheelset_start",
        def.leading_wheelset_start,
        Quantity::Length,
    )?;
    let warnings = plausibility(&def, path, &track, speed, lead_start)?;
    let initial_lateral = def
        .initial_lateral
        .iter()
        .map(|(w, y)| {
            conv(
                u,
                path,
                &format!("initial_lateral.{w}"),
                *y,
                Quantity::Length,
            )
            .map(|y| (w.clone(), y))
        })
        .collect::<Result<Vec<_>, _>>()?;
    // the track's own checks (section fields, superelevation steps, irregularities) now, so
    // that bad input is reported before any output folder exists
    if let Err(e) = dycurv_rail::track::Track::new(track.clone()) {
        return Err(CliError::Model {
            path: Some(path.to_path_buf()),
            line: None,
            field: "track".into(),
            message: e.to_string(),
        });
    }
    Ok(Scenario {
        path: path.to_path_buf(),
        def,
        track,
        speed,
        lead_start,
        initial_lateral,
        overrides: Vec::new(),
        warnings,
    })
}

/// Largest arc length (m) a run may reach, in magnitude: 10 000 km. Arc lengths are doubles;
/// at 1e7 m one resolves 2 nm, beyond 1e9 m less than the 0.1 um the contact resolves, and at
/// 1e308 nothing moves at all.
pub const MAX_ARC_LENGTH: f64 = 1e7;

/// Shortest track section (m): 1 mm. A spiral's curvature rate is `1 / (R L)`, and a shorter
/// section is no track but a kink, which the kinked-track jump conditions model exactly.
pub const MIN_SECTION_LENGTH: f64 = 1e-3;

/// Largest plausible speed (m/s): 150 m/s, 540 km/h; a speed beyond it is a warning, and one
/// more than 1000 times beyond it refused.
pub const PLAUSIBLE_SPEED: f64 = 150.0;

/// The limits and plausibility of a scenario in SI (see [`crate::limits`]): its simulated time
/// and samples against their limits, its arc lengths against [`MAX_ARC_LENGTH`], its sections'
/// lengths and its speed; returns the warnings (implausible but usable values).
fn plausibility(
    def: &ScenarioDef,
    path: &Path,
    track: &TrackSpec,
    speed: f64,
    lead_start: f64,
) -> Result<Vec<String>, CliError> {
    let bad = |field: &str, message: String| CliError::Model {
        path: Some(path.to_path_buf()),
        line: None,
        field: field.into(),
        message,
    };
    let origin = |field: &str| format!("{}: field `{field}`", path.display());
    let mut warnings = Vec::new();
    if speed > PLAUSIBLE_SPEED * 1000.0 {
        return Err(bad(
            "speed",
            format!(
                "{speed:e} m/s is more than 1000 times any rail vehicle's speed (up to \
                {PLAUSIBLE_SPEED} m/s)"
            ),
        ));
    }
    if speed > PLAUSIBLE_SPEED {
        warnings.push(format!(
            "{}: field `speed`: {speed:.1} m/s is above the plausible range of rail vehicles (up \
            to {PLAUSIBLE_SPEED} m/s, 540 km/h); the run goes on",
            path.display()
        ));
    }
    crate::limits::check(
        crate::limits::MAX_DURATION,
        def.duration,
        &origin("duration"),
        "the run's simulated time",
    )?;
    // the regular grid (the finer sampling after events adds 40 samples per contact-mode
    // change, a few hundred on the baseline runs)
    let samples = def.duration / def.output_interval;
    crate::limits::check(
        crate::limits::MAX_SAMPLES,
        samples,
        &origin("output_interval"),
        &format!("{} s sampled every {} s", def.duration, def.output_interval),
    )?;
    let end = lead_start + speed * def.duration;
    if lead_start.abs().max(end.abs()) > MAX_ARC_LENGTH || end.is_nan() {
        return Err(bad(
            "leading_wheelset_start",
            format!(
                "the run goes from arc length {lead_start:.4e} m to {end:.4e} m: beyond \
                {MAX_ARC_LENGTH:e} m in magnitude arc lengths (doubles) no longer resolve the \
                wheelsets' motion"
            ),
        ));
    }
    let mut total = 0.0;
    for (i, s) in track.sections.iter().enumerate() {
        let length = match *s {
            Section::Tangent { length }
            | Section::Spiral { length, .. }
            | Section::Curve { length, .. } => length,
        };
        let field = format!("track.sections[{i}].length");
        if length.is_finite() && length > 0.0 && length < MIN_SECTION_LENGTH {
            return Err(bad(
                &field,
                format!(
                    "{length:.4e} m is shorter than {MIN_SECTION_LENGTH} m: a section that short \
                    is a kink, its spiral's curvature rate 1/(R L) beyond any track"
                ),
            ));
        }
        if length > MAX_ARC_LENGTH {
            return Err(bad(
                &field,
                format!("{length:.4e} m is longer than {MAX_ARC_LENGTH:e} m (10 000 km)"),
            ));
        }
        total += length;
    }
    if lead_start < -1000.0 || lead_start > total + 1000.0 {
        warnings.push(format!(
            "{}: field `leading_wheelset_start`: the leading wheelset starts at {lead_start:.1} m, \
            more than 1 km outside the track (0 to {total:.1} m); the track is continued \
            straight beyond its ends",
            path.display()
        ));
    }
    Ok(warnings)
}
