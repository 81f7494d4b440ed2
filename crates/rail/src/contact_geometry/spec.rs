//! The geometry spec: a RON file naming the profiles and the mounting.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::GeometryError;
use crate::profile::{resolve_relative, LengthUnit, Profile, ProfileKind};

/// Largest number of rows of a geometry table (one contact solve each): 200 000 rows, a
/// range of +-1 m at 0.01 mm, far beyond any use; a larger table is refused naming the
/// estimate (the remedy is the spec's own `shift.step` or range).
pub const MAX_ROWS: u64 = 200_000;

/// Smallest `numerics.sample_step` (m): 0.1 um. The contact search samples the wheel profile
/// every step; below this the samples resolve nothing a profile's points define and their
/// number (profile width over step) grows without bound.
pub const MIN_SAMPLE_STEP: f64 = 1e-7;

/// Largest number of samples of a wheel profile in the contact search (its width over
/// `numerics.sample_step`): 100 000, a 10 m wide profile at the 0.1 mm default.
pub const MAX_PROFILE_SAMPLES: u64 = 100_000;

/// Smallest conicity amplitude (m): 1 um.
pub const MIN_CONICITY_AMPLITUDE: f64 = 1e-6;

/// Lateral placement of the wheels on the axle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum WheelSpacing {
    /// Distance between the flange back faces. Each wheel's flange back is taken from
    /// `flange_back` (in the wheel profile's coordinates, spec units) if given, otherwise from the
    /// profile file's `flange_back`, otherwise the profile's innermost point.
    BackToBack {
        /// Back-to-back distance.
        distance: f64,
        /// Flange back position in the wheel profile's lateral coordinate (negative: the
        /// flange side), overriding the profile's.
        #[serde(default)]
        flange_back: Option<f64>,
    },
    /// Distance between the tape circles (the wheel profiles' origins).
    TapeCircles(f64),
}

/// How the wheel radius is fixed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum NominalRadius {
    /// Radius of the tape circle (the wheel profile origin).
    TapeCircle(f64),
    /// Rolling radius of the centred wheelset: the tape-circle radius of each wheel is adjusted
    /// until the rolling radius at zero shift equals this value (the report's "centered rolling
    /// radius of 14.0 in").
    CentredRollingRadius(f64),
}

/// Lateral shift range of the table (spec units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftRange {
    /// Largest shift (towards the left flange, positive).
    pub max: f64,
    /// Smallest shift (defaults to `-max`).
    #[serde(default)]
    pub min: Option<f64>,
    /// Step of the uniform grid.
    pub step: f64,
}

/// Numerical settings (all optional in the file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Sampling step (m) of the wheel profile in the contact search (default 0.1 mm).
    #[serde(default = "default_sample")]
    pub sample_step: f64,
    /// A second local minimum of the gap counts as a second contact point when its gap is below
    /// this (m, default 1 µm).
    #[serde(default = "default_point_tol")]
    pub second_point_tolerance: f64,
    /// Two minima are distinct contact points only when the gap between them rises by more than
    /// this above both (m, default 1 µm).
    #[serde(default = "default_hump")]
    pub hump_tolerance: f64,
}

fn default_sample() -> f64 {
    1.0e-4
}
fn default_point_tol() -> f64 {
    1.0e-6
}
fn default_hump() -> f64 {
    1.0e-6
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            sample_step: default_sample(),
            second_point_tolerance: default_point_tol(),
            hump_tolerance: default_hump(),
        }
    }
}

/// The geometry spec as written in RON (lengths in `units`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometrySpecFile {
    /// Name of the pair.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Unit of every length in this file (mandatory): `mm`, `m`, `in` or `ft`.
    pub units: LengthUnit,
    /// Wheel profile file (path relative to the spec); left wheel, and right wheel unless
    /// `wheel_right` is given (the right wheel is the mirror image).
    pub wheel: PathBuf,
    /// Right wheel profile file, for an asymmetric pair.
    #[serde(default)]
    pub wheel_right: Option<PathBuf>,
    /// Rail profile file (left rail, and right rail unless `rail_right`).
    pub rail: PathBuf,
    /// Right rail profile file, for an asymmetric pair.
    #[serde(default)]
    pub rail_right: Option<PathBuf>,
    /// Wheel lateral placement.
    pub wheel_spacing: WheelSpacing,
    /// Wheel radius (left and right).
    pub radius: NominalRadius,
    /// Right wheel radius if different (asymmetric pair).
    #[serde(default)]
    pub radius_right: Option<NominalRadius>,
    /// Track gauge.
    pub gauge: f64,
    /// Depth below the rail top at which the gauge is measured.
    pub gauge_height: f64,
    /// Rail inclination as "1 in N" (e.g. 40.0 for 1:40, top towards the track centre); `None`
    /// for a profile already given in the track plane.
    #[serde(default)]
    pub rail_inclination: Option<f64>,
    /// Shift range and step of the table.
    pub shift: ShiftRange,
    /// Unit of lengths in the written table and the plotted series.
    pub display_unit: LengthUnit,
    /// Amplitude of the equivalent-conicity calculation.
    pub conicity_amplitude: f64,
    /// Numerical settings (SI, optional).
    #[serde(default)]
    pub numerics: Numerics,
}

/// One side (left or right) of the mounted pair, in SI.
#[derive(Debug, Clone)]
pub struct SideSpec {
    /// Wheel profile (canonical frame).
    pub wheel: Profile,
    /// Rail profile as read (unmounted).
    pub rail: Profile,
    /// Path of the wheel file.
    pub wheel_path: PathBuf,
    /// Path of the rail file.
    pub rail_path: PathBuf,
    /// Distance (m) from the wheelset centre to the tape circle (wheel profile origin).
    pub tape_offset: f64,
    /// Radius setting (SI).
    pub radius: NominalRadius,
}

/// A loaded, validated geometry spec in SI.
#[derive(Debug, Clone)]
pub struct GeometrySpec {
    /// The file as read (spec units).
    pub file: GeometrySpecFile,
    /// Where it was read from.
    pub path: PathBuf,
    /// Left side.
    pub left: SideSpec,
    /// Right side.
    pub right: SideSpec,
    /// Gauge (m).
    pub gauge: f64,
    /// Gauge measuring depth (m).
    pub gauge_height: f64,
    /// Rail inclination angle (rad, top towards the track centre).
    pub inclination: f64,
    /// Shift grid: smallest index, largest index, step (m); shifts are `k * step`.
    pub k_min: i64,
    /// Largest grid index.
    pub k_max: i64,
    /// Grid step (m).
    pub step: f64,
    /// Conicity amplitude (m).
    pub conicity_amplitude: f64,
    /// Implausible but usable values (a wheel radius or gauge outside rail vehicles'), each a
    /// sentence naming the file and field.
    pub warnings: Vec<String>,
}

fn nominal_value(r: NominalRadius) -> f64 {
    match r {
        NominalRadius::TapeCircle(v) | NominalRadius::CentredRollingRadius(v) => v,
    }
}

impl GeometrySpec {
    /// Reads and validates a spec file and the profiles it names.
    pub fn load(path: impl AsRef<Path>) -> Result<GeometrySpec, GeometryError> {
        let path = path.as_ref();
        let text = crate::text::read_to_string(path).map_err(|error| GeometryError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        let file: GeometrySpecFile =
            ron::from_str(&text).map_err(|e| GeometryError::SpecSyntax {
                path: path.to_path_buf(),
                line: e.span.start.line,
                column: e.span.start.col,
                message: e.code.to_string(),
            })?;
        GeometrySpec::from_file(file, path)
    }

    /// Validates an in-memory spec; profile paths are resolved relative to `path`.
    pub fn from_file(file: GeometrySpecFile, path: &Path) -> Result<GeometrySpec, GeometryError> {
        let u = file.units;
        let bad = |field: &str, message: String| GeometryError::InvalidSpec {
            path: path.to_path_buf(),
            field: field.to_string(),
            message,
        };
        let pos = |field: &str, v: f64| -> Result<f64, GeometryError> {
            if v.is_finite() && v > 0.0 {
                Ok(u.to_si(v))
            } else {
                Err(bad(field, format!("must be a positive number, found {v}")))
            }
        };
        let gauge = pos("gauge", file.gauge)?;
        let gauge_height = pos("gauge_height", file.gauge_height)?;
        let step = pos("shift.step", file.shift.step)?;
        let smax = pos("shift.max", file.shift.max)?;
        let smin = match file.shift.min {
            None => -smax,
            Some(v) if v.is_finite() && v < 0.0 => u.to_si(v),
            Some(v) => return Err(bad("shift.min", format!("must be negative, found {v}"))),
        };
        // the number of rows, estimated in floating point before any integer is formed: a
        // range of 1e23 or a step of 1e-30 must be refused here, not overflow a row index
        let rows_estimate = (smax - smin) / step + 1.0;
        if rows_estimate.is_nan() || rows_estimate > MAX_ROWS as f64 {
            return Err(bad(
                "shift",
                format!(
                    "the range {} to {} in steps of {} is about {rows_estimate:.3e} rows, above \
                    the limit of {MAX_ROWS} rows (a contact solve each): choose a larger step \
                    or a smaller range (a wheelset's lateral shift on its rails is a few tens \
                    of mm)",
                    u.from_si(smin),
                    u.from_si(smax),
                    file.shift.step
                ),
            ));
        }
        let k_max = (smax / step + 1e-9).floor() as i64;
        let k_min = (smin / step - 1e-9).ceil() as i64;
        if k_max < 2 || k_min > -2 {
            return Err(bad(
                "shift",
                "the range must hold at least two steps each side of zero".into(),
            ));
        }
        let conicity_amplitude = pos("conicity_amplitude", file.conicity_amplitude)?;
        if conicity_amplitude < MIN_CONICITY_AMPLITUDE {
            return Err(bad(
                "conicity_amplitude",
                format!(
                    "{} is below {MIN_CONICITY_AMPLITUDE} m (1 um): the equivalent conicity is \
                    a regression of the rolling-radius difference over the amplitude, which \
                    below the profiles' resolution is round-off (EN 15302 uses 1 to 6 mm)",
                    file.conicity_amplitude
                ),
            ));
        }
        let inclination = match file.rail_inclination {
            None => 0.0,
            Some(n) if n.is_finite() && n > 1.0 => (1.0 / n).atan(),
            Some(n) => {
                return Err(bad(
                    "rail_inclination",
                    format!("expected N of 1:N (> 1), found {n}"),
                ))
            }
        };
        let nm = file.numerics;
        for (f, v) in [
            ("numerics.sample_step", nm.sample_step),
            ("numerics.second_point_tolerance", nm.second_point_tolerance),
            ("numerics.hump_tolerance", nm.hump_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(f, format!("must be a positive number (m), found {v}")));
            }
        }
        if nm.sample_step < MIN_SAMPLE_STEP {
            return Err(bad(
                "numerics.sample_step",
                format!(
                    "{} m is below {MIN_SAMPLE_STEP} m (0.1 um): the contact search evaluates \
                    the wheel profile at every sample, and a profile's points are not known to \
                    that precision (the default is 0.1 mm)",
                    nm.sample_step
                ),
            ));
        }
        let load = |rel: &Path,
                    kind: ProfileKind,
                    field: &str|
         -> Result<(Profile, PathBuf), GeometryError> {
            let p = resolve_relative(path, rel);
            let prof = Profile::load(&p).map_err(|e| GeometryError::Profile {
                spec: path.to_path_buf(),
                field: field.to_string(),
                error: Box::new(e),
            })?;
            if prof.kind() != kind {
                return Err(bad(
                    field,
                    format!(
                        "{} is a {} profile, expected {kind}",
                        p.display(),
                        prof.kind()
                    ),
                ));
            }
            Ok((prof, p))
        };
        let (wl, wl_path) = load(&file.wheel, ProfileKind::Wheel, "wheel")?;
        let (wr, wr_path) = match &file.wheel_right {
            Some(p) => load(p, ProfileKind::Wheel, "wheel_right")?,
            None => (wl.clone(), wl_path.clone()),
        };
        for (w, p) in [(&wl, &wl_path), (&wr, &wr_path)] {
            let samples = (w.y_max() - w.y_min()) / nm.sample_step;
            if samples.is_nan() || samples > MAX_PROFILE_SAMPLES as f64 {
                return Err(bad(
                    "numerics.sample_step",
                    format!(
                        "the wheel profile {} is {} m wide: at a sample step of {} m that is \
                        about {samples:.3e} samples per contact solve, above the limit of \
                        {MAX_PROFILE_SAMPLES}",
                        p.display(),
                        w.y_max() - w.y_min(),
                        nm.sample_step
                    ),
                ));
            }
        }
        let (rl, rl_path) = load(&file.rail, ProfileKind::Rail, "rail")?;
        let (rr, rr_path) = match &file.rail_right {
            Some(p) => load(p, ProfileKind::Rail, "rail_right")?,
            None => (rl.clone(), rl_path.clone()),
        };
        let tape_offset = |w: &Profile, field: &str| -> Result<f64, GeometryError> {
            match file.wheel_spacing {
                WheelSpacing::TapeCircles(d) => Ok(pos("wheel_spacing", d)? / 2.0),
                WheelSpacing::BackToBack {
                    distance,
                    flange_back,
                } => {
                    let b = pos("wheel_spacing.distance", distance)?;
                    // the flanges run inside the rails: their backs must be closer together
                    // than the rails' gauge points
                    if b >= gauge {
                        return Err(bad(
                            "wheel_spacing.distance",
                            format!(
                                "back-to-back distance {distance} is not less than the gauge \
                                 {} (the flanges would stand outside the rails)",
                                file.gauge
                            ),
                        ));
                    }
                    let fb = match flange_back {
                        Some(v) if v.is_finite() => u.to_si(v),
                        Some(v) => {
                            return Err(bad(
                                "wheel_spacing.flange_back",
                                format!("not finite: {v}"),
                            ))
                        }
                        None => w.flange_back().unwrap_or_else(|| w.y_min()),
                    };
                    if fb >= 0.0 {
                        return Err(bad(
                            field,
                            format!("flange back at y = {fb} m is not on the flange side (y < 0) of the tape circle"),
                        ));
                    }
                    Ok(b / 2.0 - fb)
                }
            }
        };
        let radius = |r: NominalRadius, field: &str| -> Result<NominalRadius, GeometryError> {
            Ok(match r {
                NominalRadius::TapeCircle(v) => NominalRadius::TapeCircle(pos(field, v)?),
                NominalRadius::CentredRollingRadius(v) => {
                    NominalRadius::CentredRollingRadius(pos(field, v)?)
                }
            })
        };
        let rad_l = radius(file.radius, "radius")?;
        let rad_r = match file.radius_right {
            Some(r) => radius(r, "radius_right")?,
            None => rad_l,
        };
        // the wheel radii and the gauge against rail vehicles' (a wheel radius of 1e-320 m is
        // refused, one of 2 m a warning)
        let mut warnings = Vec::new();
        for (field, v) in [
            ("radius", nominal_value(rad_l)),
            ("radius_right", nominal_value(rad_r)),
            ("gauge", gauge),
        ] {
            if let Some(f) = crate::plausibility::check_value(field, v) {
                match f.severity {
                    crate::plausibility::Severity::Refusal => return Err(bad(field, f.message)),
                    crate::plausibility::Severity::Warning => {
                        warnings.push(format!("{}: {f}", path.display()))
                    }
                }
            }
        }
        let left = SideSpec {
            tape_offset: tape_offset(&wl, "wheel")?,
            wheel: wl,
            rail: rl,
            wheel_path: wl_path,
            rail_path: rl_path,
            radius: rad_l,
        };
        let right = SideSpec {
            tape_offset: tape_offset(&wr, "wheel_right")?,
            wheel: wr,
            rail: rr,
            wheel_path: wr_path,
            rail_path: rr_path,
            radius: rad_r,
        };
        if conicity_amplitude > smax.min(-smin) {
            return Err(bad(
                "conicity_amplitude",
                "larger than the shift range".to_string(),
            ));
        }
        Ok(GeometrySpec {
            file,
            path: path.to_path_buf(),
            left,
            right,
            gauge,
            gauge_height,
            inclination,
            k_min,
            k_max,
            step,
            conicity_amplitude,
            warnings,
        })
    }

    /// Display unit of the table.
    pub fn display_unit(&self) -> LengthUnit {
        self.file.display_unit
    }
}
