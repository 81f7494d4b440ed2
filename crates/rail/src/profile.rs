//! Wheel and rail cross-section profiles: the in-memory type, the dycurv profile file format
//! (documented in `profiles/README.md`), validation with named errors, and constructors that
//! build standard profiles from their published defining geometry ([`standard`]).
//!
//! # Coordinate convention (in memory, SI)
//!
//! A [`Profile`] is a cross-section curve drawn as seen along the track, wheel standing on its
//! rail, with
//! - `y` lateral, **positive towards the field side** (away from the track centre; for a wheel,
//!   away from the flange),
//! - `z` vertical, **positive up** (away from the rail foot; for a wheel, towards the axle),
//!
//! both in metres. The curve must be a graph `z(y)` (strictly monotone `y`). For a **wheel** the
//! origin is on the tape (nominal rolling) circle: `z = 0` there, so the wheel radius at lateral
//! position `y` is `R(y) = r_tape − z(y)` (the flange, which reaches down towards the rail, has
//! negative `z`). For a **rail** the origin is free: the mounting places the rail by its gauge
//! point and its top (see `contact_geometry`).
//!
//! # Interpolation
//!
//! Between the points the profile is an interpolating **natural cubic spline** `z(y)` (C2,
//! zero second derivative at both ends); no smoothing is applied, so measured profiles should
//! be smoothed before use. Outside `[y_min, y_max]` the profile is undefined
//! ([`Profile::eval`] returns `None`); nothing is extrapolated.

use std::fmt;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use dycurv_multibody::units::{FOOT, INCH};
use serde::{Deserialize, Serialize};

/// Minimum number of points of a profile (a cubic spline needs at least four).
pub const MIN_POINTS: usize = 4;

/// Wheel or rail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProfileKind {
    /// A wheel profile (origin on the tape circle).
    Wheel,
    /// A rail profile.
    Rail,
}

impl fmt::Display for ProfileKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ProfileKind::Wheel => "wheel",
            ProfileKind::Rail => "rail",
        })
    }
}

/// A unit of length used in profile files, geometry specs and displayed tables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Metre.
    #[serde(rename = "m", alias = "M")]
    M,
    /// Millimetre.
    #[serde(rename = "mm", alias = "Mm")]
    Mm,
    /// Inch (exactly 0.0254 m).
    #[serde(rename = "in", alias = "In")]
    In,
    /// Foot (exactly 0.3048 m).
    #[serde(rename = "ft", alias = "Ft")]
    Ft,
}

impl LengthUnit {
    /// Metres per one of this unit.
    pub fn metres(self) -> f64 {
        match self {
            LengthUnit::M => 1.0,
            LengthUnit::Mm => 1e-3,
            LengthUnit::In => INCH,
            LengthUnit::Ft => FOOT,
        }
    }

    /// Short name as written in files (`m`, `mm`, `in`, `ft`).
    pub fn name(self) -> &'static str {
        match self {
            LengthUnit::M => "m",
            LengthUnit::Mm => "mm",
            LengthUnit::In => "in",
            LengthUnit::Ft => "ft",
        }
    }

    /// Parses `m`, `mm`, `in` (or `inch`), `ft` (case-insensitive).
    pub fn parse(s: &str) -> Option<LengthUnit> {
        match s.trim().to_ascii_lowercase().as_str() {
            "m" => Some(LengthUnit::M),
            "mm" => Some(LengthUnit::Mm),
            "in" | "inch" | "inches" => Some(LengthUnit::In),
            "ft" | "foot" | "feet" => Some(LengthUnit::Ft),
            _ => None,
        }
    }

    /// Converts a value in this unit to metres.
    pub fn to_si(self, v: f64) -> f64 {
        v * self.metres()
    }

    /// Converts a value in metres to this unit.
    pub fn from_si(self, v: f64) -> f64 {
        v / self.metres()
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Errors reading, parsing or validating a profile. Every variant names the source (file path,
/// or `<builtin:NAME>` for a constructed profile) and, where it applies, the line and field.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read.
    #[error("{source_name}: cannot read profile file: {error}")]
    Io {
        /// File path.
        source_name: String,
        /// Underlying error.
        #[source]
        error: std::io::Error,
    },
    /// A line could not be understood.
    #[error("{source_name}:{line}: field `{field}`: {message}")]
    Syntax {
        /// File path.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// Field (key, or `y`/`z` for a point).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A mandatory field is absent.
    #[error("{source_name}: missing mandatory field `{field}` ({hint})")]
    MissingField {
        /// File path.
        source_name: String,
        /// Field name.
        field: String,
        /// What the field is for.
        hint: String,
    },
    /// A coordinate is NaN or infinite.
    #[error("{source_name}:{line}: field `{field}`: value is not a finite number")]
    NotFinite {
        /// File path.
        source_name: String,
        /// 1-based line number (0 for a constructed profile: point index instead).
        line: usize,
        /// `y` or `z`.
        field: String,
    },
    /// The lateral coordinate does not progress strictly in one direction.
    #[error(
        "{source_name}:{line}: field `y`: lateral coordinate not strictly monotone \
         ({prev} then {value}; the profile must be a graph z(y), points ordered along y)"
    )]
    NonMonotone {
        /// File path.
        source_name: String,
        /// 1-based line number of the offending point.
        line: usize,
        /// Previous `y` (in file units).
        prev: f64,
        /// This `y` (in file units).
        value: f64,
    },
    /// Two consecutive points are identical.
    #[error("{source_name}:{line}: field `y`,`z`: duplicate point ({y}, {z}) repeats the previous point")]
    DuplicatePoint {
        /// File path.
        source_name: String,
        /// 1-based line number of the repeated point.
        line: usize,
        /// `y` in file units.
        y: f64,
        /// `z` in file units.
        z: f64,
    },
    /// Fewer points than [`MIN_POINTS`].
    #[error("{source_name}: field `points`: only {found} points, at least {min} needed")]
    TooFewPoints {
        /// File path.
        source_name: String,
        /// Number found.
        found: usize,
        /// Minimum.
        min: usize,
    },
    /// A coordinate beyond [`MAX_COORDINATE`] (10 m) from the profile's origin: no wheel or
    /// rail cross-section is that large (a unit mistake, or a corrupted point).
    #[error("{source_name}:{line}: field `{field}`: {value} is more than 10 m from the profile's origin (in the file's units; a unit mistake?)")]
    OutOfRange {
        /// File path.
        source_name: String,
        /// 1-based line number.
        line: usize,
        /// `y` or `z`.
        field: String,
        /// The value in file units.
        value: f64,
    },
    /// One point sticks out of the profile: the slopes on both sides of it are steeper than
    /// [`SPIKE_SLOPE`] and of opposite sign.
    #[error("{source_name}:{line}: field `z`: the point ({y}, {z}) is a spike: the profile climbs to it and falls back (or the reverse) at slopes steeper than 50 (89 deg) on both sides; a point out of place?")]
    Spike {
        /// File path.
        source_name: String,
        /// 1-based line number of the point.
        line: usize,
        /// `y` in file units.
        y: f64,
        /// `z` in file units.
        z: f64,
    },
    /// A transformation (e.g. the rail inclination) made the curve fold back on itself.
    #[error("{source_name}: {what} makes the profile fold back (y not monotone near y = {y_m} m)")]
    FoldsBack {
        /// Profile name.
        source_name: String,
        /// Which transformation.
        what: String,
        /// Where (m).
        y_m: f64,
    },
}

/// Largest distance (m) of a profile point from the profile's origin: 10 m.
pub const MAX_COORDINATE: f64 = 10.0;

/// Slope (|dz/dy|) beyond which a point that the profile rises to and falls back from is a
/// spike: 50, about 89 degrees (the shipped profiles' flange backs reach 320, but monotonically).
pub const SPIKE_SLOPE: f64 = 50.0;

/// A point of the interpolated profile: height and its first two derivatives with respect to y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfilePoint {
    /// Height z (m).
    pub z: f64,
    /// Slope dz/dy.
    pub dz: f64,
    /// Second derivative d²z/dy² (1/m).
    pub d2z: f64,
}

/// A wheel or rail cross-section profile in the canonical frame (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    kind: ProfileKind,
    name: String,
    description: Vec<String>,
    source_name: String,
    origin: Option<String>,
    flange_back: Option<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    /// Second derivatives of the natural cubic spline at the knots.
    m: Vec<f64>,
}

/// A point as read, with the line it came from and its value in file units (for error messages).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RawPoint {
    pub(crate) y: f64,
    pub(crate) z: f64,
    pub(crate) line: usize,
    pub(crate) y_file: f64,
    pub(crate) z_file: f64,
}

impl Profile {
    /// Builds a profile from points already in the canonical frame and in metres (`y` towards the
    /// field side, `z` up; for a wheel, origin on the tape circle). The points may be ordered with
    /// increasing or decreasing `y` but must be strictly monotone, distinct, finite, and at
    /// least [`MIN_POINTS`].
    pub fn from_points(
        kind: ProfileKind,
        name: &str,
        description: &[&str],
        points: &[(f64, f64)],
    ) -> Result<Profile, ProfileError> {
        let raw: Vec<RawPoint> = points
            .iter()
            .enumerate()
            .map(|(i, &(y, z))| RawPoint {
                y,
                z,
                line: i + 1,
                y_file: y,
                z_file: z,
            })
            .collect();
        Profile::from_raw(
            kind,
            name.to_string(),
            description.iter().map(|s| s.to_string()).collect(),
            format!("<builtin:{name}>"),
            raw,
        )
    }

    pub(crate) fn from_raw(
        kind: ProfileKind,
        name: String,
        description: Vec<String>,
        source_name: String,
        raw: Vec<RawPoint>,
    ) -> Result<Profile, ProfileError> {
        for p in &raw {
            if !p.y.is_finite() {
                return Err(ProfileError::NotFinite {
                    source_name,
                    line: p.line,
                    field: "y".into(),
                });
            }
            if !p.z.is_finite() {
                return Err(ProfileError::NotFinite {
                    source_name,
                    line: p.line,
                    field: "z".into(),
                });
            }
        }
        if let Some((p, field, v)) = raw.iter().find_map(|p| {
            if p.y.abs() > MAX_COORDINATE {
                Some((p, "y", p.y_file))
            } else if p.z.abs() > MAX_COORDINATE {
                Some((p, "z", p.z_file))
            } else {
                None
            }
        }) {
            return Err(ProfileError::OutOfRange {
                source_name,
                line: p.line,
                field: field.into(),
                value: v,
            });
        }
        if raw.len() < MIN_POINTS {
            return Err(ProfileError::TooFewPoints {
                source_name,
                found: raw.len(),
                min: MIN_POINTS,
            });
        }
        // Direction fixed by the first two distinct-y points.
        let mut dir = 0.0;
        for w in raw.windows(2) {
            let (a, b) = (w[0], w[1]);
            if a.y == b.y && a.z == b.z {
                return Err(ProfileError::DuplicatePoint {
                    source_name,
                    line: b.line,
                    y: b.y_file,
                    z: b.z_file,
                });
            }
            let d = b.y - a.y;
            if dir == 0.0 {
                dir = d.signum();
            }
            if d == 0.0 || d.signum() != dir {
                return Err(ProfileError::NonMonotone {
                    source_name,
                    line: b.line,
                    prev: a.y_file,
                    value: b.y_file,
                });
            }
        }
        // a spike: one point that the profile climbs to and falls back from (or the other way)
        // at slopes steeper than SPIKE_SLOPE on both sides; a real profile's flange tip or
        // gauge corner turns over several points, so that its slopes pass through zero
        for w in raw.windows(3) {
            let s1 = (w[1].z - w[0].z) / (w[1].y - w[0].y);
            let s2 = (w[2].z - w[1].z) / (w[2].y - w[1].y);
            if s1.abs() > SPIKE_SLOPE && s2.abs() > SPIKE_SLOPE && s1.signum() != s2.signum() {
                return Err(ProfileError::Spike {
                    source_name,
                    line: w[1].line,
                    y: w[1].y_file,
                    z: w[1].z_file,
                });
            }
        }
        let mut pts: Vec<(f64, f64)> = raw.iter().map(|p| (p.y, p.z)).collect();
        if dir < 0.0 {
            pts.reverse();
        }
        let y: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let z: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let m = natural_spline_second_derivatives(&y, &z);
        Ok(Profile {
            kind,
            name,
            description,
            source_name,
            origin: None,
            flange_back: None,
            y,
            z,
            m,
        })
    }

    /// Sets the lateral position (m, canonical frame) of the wheel's flange back face, used by a
    /// back-to-back mounting.
    pub fn with_flange_back(mut self, y: f64) -> Profile {
        self.flange_back = Some(y);
        self
    }

    /// Sets the free-text origin description (e.g. `tape circle`).
    pub fn with_origin(mut self, origin: &str) -> Profile {
        self.origin = Some(origin.to_string());
        self
    }

    /// Appends lines to the description (how the profile was built).
    pub fn with_description_lines(mut self, lines: &[String]) -> Profile {
        self.description.extend(lines.iter().cloned());
        self
    }

    /// Loads a profile file: SIMPACK `.prw`/`.prr` by extension, otherwise the dycurv format.
    pub fn load(path: impl AsRef<Path>) -> Result<Profile, ProfileError> {
        let path = path.as_ref();
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref()
        {
            Some("prw") | Some("prr") => crate::simpack::read(path),
            _ => {
                let text = read_text(path)?;
                Profile::parse_native(&text, &path.display().to_string())
            }
        }
    }

    /// Parses the dycurv profile format (see `profiles/README.md`); `source_name` is used in
    /// error messages.
    pub fn parse_native(text: &str, source_name: &str) -> Result<Profile, ProfileError> {
        parse_native(text, source_name)
    }

    /// Writes the profile in the dycurv format with lengths in `unit` and `decimals` decimals.
    pub fn to_native_string(&self, unit: LengthUnit, decimals: usize) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# dycurv profile file (format described in profiles/README.md)"
        );
        let _ = writeln!(s, "kind: {}", self.kind);
        let _ = writeln!(s, "name: {}", self.name);
        let _ = writeln!(s, "units: {}", unit.name());
        let _ = writeln!(s, "y_positive: field_side");
        let _ = writeln!(s, "z_positive: up");
        if let Some(o) = &self.origin {
            let _ = writeln!(s, "origin: {o}");
        }
        if let Some(fb) = self.flange_back {
            let _ = writeln!(s, "flange_back: {:.*}", decimals, unit.from_si(fb));
        }
        for d in &self.description {
            let _ = writeln!(s, "description: {d}");
        }
        let _ = writeln!(s, "points:");
        for (y, z) in self.y.iter().zip(&self.z) {
            let _ = writeln!(
                s,
                "{:.*} {:.*}",
                decimals,
                unit.from_si(*y),
                decimals,
                unit.from_si(*z)
            );
        }
        let _ = writeln!(s, "end");
        s
    }

    /// Wheel or rail.
    pub fn kind(&self) -> ProfileKind {
        self.kind
    }

    /// Profile name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Description lines (how the profile was built).
    pub fn description(&self) -> &[String] {
        &self.description
    }

    /// Where the profile came from (file path or `<builtin:NAME>`).
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// Free-text description of the origin, if given.
    pub fn origin(&self) -> Option<&str> {
        self.origin.as_deref()
    }

    /// Lateral position (m) of the flange back face, if declared.
    pub fn flange_back(&self) -> Option<f64> {
        self.flange_back
    }

    /// Smallest lateral coordinate (m).
    pub fn y_min(&self) -> f64 {
        self.y[0]
    }

    /// Largest lateral coordinate (m).
    pub fn y_max(&self) -> f64 {
        self.y[self.y.len() - 1]
    }

    /// The knots `(y, z)` in metres, increasing `y`.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.y.iter().copied().zip(self.z.iter().copied())
    }

    /// Number of knots.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// Always false (a valid profile has at least [`MIN_POINTS`] points).
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// Height and derivatives of the spline at `y` (m); `None` outside `[y_min, y_max]`.
    #[inline]
    pub fn eval(&self, y: f64) -> Option<ProfilePoint> {
        let n = self.y.len();
        if !(y >= self.y[0] && y <= self.y[n - 1]) {
            return None;
        }
        // Interval index i with y[i] <= y <= y[i+1].
        let i = match self.y.partition_point(|&v| v <= y) {
            0 => 0,
            k if k >= n => n - 2,
            k => k - 1,
        };
        Some(self.eval_in(i, y))
    }

    #[inline]
    fn eval_in(&self, i: usize, y: f64) -> ProfilePoint {
        let (y0, y1) = (self.y[i], self.y[i + 1]);
        let h = y1 - y0;
        let a = (y1 - y) / h;
        let b = (y - y0) / h;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let (z0, z1) = (self.z[i], self.z[i + 1]);
        let z = a * z0 + b * z1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let dz =
            (z1 - z0) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0 + (3.0 * b * b - 1.0) / 6.0 * h * m1;
        let d2z = a * m0 + b * m1;
        ProfilePoint { z, dz, d2z }
    }

    /// Like [`Profile::eval`], but starts the interval search at `*hint` and updates it: O(1)
    /// for a sequence of nearby abscissae (used by the contact search).
    #[inline]
    pub(crate) fn eval_hint(&self, y: f64, hint: &mut usize) -> Option<ProfilePoint> {
        let n = self.y.len();
        if !(y >= self.y[0] && y <= self.y[n - 1]) {
            return None;
        }
        let mut i = (*hint).min(n - 2);
        if y < self.y[i] || y > self.y[i + 1] {
            if y > self.y[i + 1] && i + 2 < n && y <= self.y[i + 2] {
                i += 1;
            } else if y < self.y[i] && i > 0 && y >= self.y[i - 1] {
                i -= 1;
            } else {
                i = match self.y.partition_point(|&v| v <= y) {
                    0 => 0,
                    k if k >= n => n - 2,
                    k => k - 1,
                };
            }
        }
        *hint = i;
        Some(self.eval_in(i, y))
    }

    /// Height at `y` (m); `None` outside the profile.
    pub fn z_at(&self, y: f64) -> Option<f64> {
        self.eval(y).map(|p| p.z)
    }

    /// The profile rotated about its origin by `angle` (rad, counter-clockwise in the (y, z)
    /// plane: a positive angle turns +z towards −y, i.e. a rail's top towards the track centre),
    /// re-interpolated through the rotated knots.
    pub fn rotated(&self, angle: f64, what: &str) -> Result<Profile, ProfileError> {
        let (s, c) = angle.sin_cos();
        let pts: Vec<(f64, f64)> = self
            .points()
            .map(|(y, z)| (y * c - z * s, y * s + z * c))
            .collect();
        self.with_points(pts, what)
    }

    /// The profile translated by `(dy, dz)` (m).
    pub fn shifted(&self, dy: f64, dz: f64) -> Profile {
        let mut p = self.clone();
        for v in &mut p.y {
            *v += dy;
        }
        for v in &mut p.z {
            *v += dz;
        }
        if let Some(fb) = &mut p.flange_back {
            *fb += dy;
        }
        p
    }

    fn with_points(&self, pts: Vec<(f64, f64)>, what: &str) -> Result<Profile, ProfileError> {
        for w in pts.windows(2) {
            if w[1].0 <= w[0].0 {
                return Err(ProfileError::FoldsBack {
                    source_name: self.source_name.clone(),
                    what: what.to_string(),
                    y_m: w[0].0,
                });
            }
        }
        let y: Vec<f64> = pts.iter().map(|p| p.0).collect();
        let z: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let m = natural_spline_second_derivatives(&y, &z);
        Ok(Profile {
            y,
            z,
            m,
            ..self.clone()
        })
    }

    /// Highest point of the spline (y, z) in metres, searched on the knots and refined on the
    /// spline (used to find the top of a mounted rail).
    pub fn highest_point(&self) -> (f64, f64) {
        let mut best = 0;
        for i in 1..self.z.len() {
            if self.z[i] > self.z[best] {
                best = i;
            }
        }
        // Refine in the neighbouring intervals with a few Newton steps on dz = 0.
        let lo = self.y[best.saturating_sub(1)];
        let hi = self.y[(best + 1).min(self.y.len() - 1)];
        let mut y = self.y[best];
        for _ in 0..50 {
            let p = match self.eval(y) {
                Some(p) => p,
                None => break,
            };
            if p.d2z >= 0.0 {
                break;
            }
            let step = p.dz / p.d2z;
            let yn = (y - step).clamp(lo, hi);
            if (yn - y).abs() < 1e-15 {
                y = yn;
                break;
            }
            y = yn;
        }
        let zb = self.z[best];
        match self.z_at(y) {
            Some(z) if z >= zb => (y, z),
            _ => (self.y[best], zb),
        }
    }
}

/// Reads a file to a string with a named error.
pub(crate) fn read_text(path: &Path) -> Result<String, ProfileError> {
    crate::text::read_to_string(path).map_err(|error| ProfileError::Io {
        source_name: path.display().to_string(),
        error,
    })
}

/// Second derivatives of the natural cubic spline through (x, y) (x strictly increasing).
pub(crate) fn natural_spline_second_derivatives(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Tridiagonal system for interior m[1..n-1] (Thomas algorithm).
    let mut c_prime = vec![0.0; n];
    let mut d_prime = vec![0.0; n];
    for i in 1..n - 1 {
        let h0 = x[i] - x[i - 1];
        let h1 = x[i + 1] - x[i];
        let a = h0 / 6.0;
        let b = (h0 + h1) / 3.0;
        let c = h1 / 6.0;
        let d = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
        let denom = b - a * c_prime[i - 1];
        c_prime[i] = c / denom;
        d_prime[i] = (d - a * d_prime[i - 1]) / denom;
    }
    for i in (1..n - 1).rev() {
        m[i] = d_prime[i] - c_prime[i] * m[i + 1];
    }
    m
}

/// Which way +y or +z points in a file.
#[derive(Clone, Copy, PartialEq)]
enum Sense {
    Canonical,
    Flipped,
}

fn syntax(source: &str, line: usize, field: &str, message: impl Into<String>) -> ProfileError {
    ProfileError::Syntax {
        source_name: source.to_string(),
        line,
        field: field.to_string(),
        message: message.into(),
    }
}

fn parse_native(text: &str, source: &str) -> Result<Profile, ProfileError> {
    let mut kind: Option<ProfileKind> = None;
    let mut name: Option<String> = None;
    let mut units: Option<LengthUnit> = None;
    let mut y_sense: Option<Sense> = None;
    let mut z_sense: Option<Sense> = None;
    let mut origin: Option<String> = None;
    let mut flange_back: Option<(f64, usize)> = None;
    let mut description: Vec<String> = Vec::new();
    let mut in_points = false;
    let mut ended = false;
    let mut points_line = 0usize;
    let mut raw_file: Vec<(f64, f64, usize)> = Vec::new();

    for (idx, full_line) in text.lines().enumerate() {
        let line_no = idx + 1;
        let line = full_line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if ended {
            return Err(syntax(source, line_no, "end", "text after `end`"));
        }
        if in_points {
            if line.eq_ignore_ascii_case("end") {
                ended = true;
                in_points = false;
                continue;
            }
            let body = line.split('#').next().unwrap_or("").trim();
            let fields: Vec<&str> = body
                .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
                .filter(|s| !s.is_empty())
                .collect();
            if fields.len() != 2 {
                return Err(syntax(
                    source,
                    line_no,
                    "points",
                    format!("expected two numbers `y z`, found {} fields", fields.len()),
                ));
            }
            let yv: f64 = fields[0].parse().map_err(|_| {
                syntax(
                    source,
                    line_no,
                    "y",
                    format!("`{}` is not a number", fields[0]),
                )
            })?;
            let zv: f64 = fields[1].parse().map_err(|_| {
                syntax(
                    source,
                    line_no,
                    "z",
                    format!("`{}` is not a number", fields[1]),
                )
            })?;
            raw_file.push((yv, zv, line_no));
            continue;
        }
        let Some((key, value)) = line.split_once(':') else {
            return Err(syntax(
                source,
                line_no,
                line,
                "expected `key: value` (or `points:` followed by the points)",
            ));
        };
        let key = key.trim().to_ascii_lowercase();
        let value = value.trim();
        match key.as_str() {
            "kind" => {
                kind = Some(match value.to_ascii_lowercase().as_str() {
                    "wheel" => ProfileKind::Wheel,
                    "rail" => ProfileKind::Rail,
                    _ => {
                        return Err(syntax(
                            source,
                            line_no,
                            "kind",
                            format!("`{value}`: expected `wheel` or `rail`"),
                        ))
                    }
                })
            }
            "name" => name = Some(value.to_string()),
            "units" => {
                units = Some(LengthUnit::parse(value).ok_or_else(|| {
                    syntax(
                        source,
                        line_no,
                        "units",
                        format!("`{value}`: expected mm, m, in or ft"),
                    )
                })?)
            }
            "y_positive" => {
                y_sense = Some(match value.to_ascii_lowercase().as_str() {
                    "field_side" | "field" => Sense::Canonical,
                    "gauge_side" | "gauge" | "flange_side" | "flange" => Sense::Flipped,
                    _ => {
                        return Err(syntax(
                            source,
                            line_no,
                            "y_positive",
                            format!("`{value}`: expected `field_side` or `gauge_side`"),
                        ))
                    }
                })
            }
            "z_positive" => {
                z_sense = Some(match value.to_ascii_lowercase().as_str() {
                    "up" => Sense::Canonical,
                    "down" => Sense::Flipped,
                    _ => {
                        return Err(syntax(
                            source,
                            line_no,
                            "z_positive",
                            format!("`{value}`: expected `up` or `down`"),
                        ))
                    }
                })
            }
            "origin" => origin = Some(value.to_string()),
            "flange_back" => {
                let v: f64 = value.parse().map_err(|_| {
                    syntax(
                        source,
                        line_no,
                        "flange_back",
                        format!("`{value}` is not a number"),
                    )
                })?;
                if !v.is_finite() {
                    return Err(ProfileError::NotFinite {
                        source_name: source.to_string(),
                        line: line_no,
                        field: "flange_back".into(),
                    });
                }
                flange_back = Some((v, line_no));
            }
            "description" => description.push(value.to_string()),
            "points" => {
                if !value.is_empty() {
                    return Err(syntax(
                        source,
                        line_no,
                        "points",
                        "points start on the next line",
                    ));
                }
                in_points = true;
                points_line = line_no;
            }
            other => {
                return Err(syntax(
                    source,
                    line_no,
                    other,
                    "unknown field (allowed: kind, name, units, y_positive, z_positive, origin, \
                     flange_back, description, points)",
                ))
            }
        }
    }
    let missing = |field: &str, hint: &str| ProfileError::MissingField {
        source_name: source.to_string(),
        field: field.to_string(),
        hint: hint.to_string(),
    };
    let kind = kind.ok_or_else(|| missing("kind", "`wheel` or `rail`"))?;
    let units =
        units.ok_or_else(|| missing("units", "length unit of all numbers: mm, m, in or ft"))?;
    let y_sense = y_sense.ok_or_else(|| missing("y_positive", "`field_side` or `gauge_side`"))?;
    let z_sense = z_sense.ok_or_else(|| missing("z_positive", "`up` or `down`"))?;
    if description.is_empty() {
        return Err(missing(
            "description",
            "free text: how the profile was built (source, calibration)",
        ));
    }
    if points_line == 0 {
        return Err(missing(
            "points",
            "`points:` line followed by `y z` pairs and `end`",
        ));
    }
    if !ended {
        return Err(syntax(
            source,
            points_line,
            "points",
            "the point list is not closed by `end`",
        ));
    }
    if flange_back.is_some() && kind == ProfileKind::Rail {
        return Err(syntax(
            source,
            flange_back.map(|f| f.1).unwrap_or(0),
            "flange_back",
            "only a wheel profile has a flange back",
        ));
    }
    let ys = if y_sense == Sense::Canonical {
        1.0
    } else {
        -1.0
    };
    let zs = if z_sense == Sense::Canonical {
        1.0
    } else {
        -1.0
    };
    let raw: Vec<RawPoint> = raw_file
        .iter()
        .map(|&(yf, zf, line)| RawPoint {
            y: ys * units.to_si(yf),
            z: zs * units.to_si(zf),
            line,
            y_file: yf,
            z_file: zf,
        })
        .collect();
    let name = name.unwrap_or_else(|| {
        Path::new(source)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| source.to_string())
    });
    let mut p = Profile::from_raw(kind, name, description, source.to_string(), raw)?;
    p.origin = origin;
    p.flange_back = flange_back.map(|(v, _)| ys * units.to_si(v));
    Ok(p)
}

/// Where a profile file lives, for callers that resolve paths relative to a spec.
pub fn resolve_relative(base_file: &Path, rel: &Path) -> PathBuf {
    if rel.is_absolute() {
        rel.to_path_buf()
    } else {
        base_file
            .parent()
            .map(|d| d.join(rel))
            .unwrap_or_else(|| rel.to_path_buf())
    }
}

/// Standard and report profiles constructed from their defining geometry (see
/// `profiles/README.md` for the sources and for what was calibrated). The shipped files in
/// `profiles/` are written by these functions (test `regenerate_shipped_profiles`, ignored by
/// default) and checked against them by the profile tests.
pub mod standard {
    use super::{Profile, ProfileError, ProfileKind};
    use dycurv_multibody::units::INCH;

    /// Arc-length sampling step used for the constructed profiles (m).
    pub const SAMPLE_STEP: f64 = 1.0e-4;

    /// A point in the profile plane (y, z).
    type P = (f64, f64);

    /// Samples a circular arc `c + r (cos a, sin a)` from angle `a0` to `a1` (either direction)
    /// with arc-length step about `ds`, excluding the start point.
    fn arc(out: &mut Vec<P>, c: P, r: f64, a0: f64, a1: f64, ds: f64) {
        let n = ((r * (a1 - a0).abs()) / ds).ceil().max(1.0) as usize;
        for k in 1..=n {
            let a = a0 + (a1 - a0) * k as f64 / n as f64;
            out.push((c.0 + r * a.cos(), c.1 + r * a.sin()));
        }
    }

    /// Samples a straight line from `p0` to `p1`, excluding the start point.
    fn line(out: &mut Vec<P>, p0: P, p1: P, ds: f64) {
        let len = ((p1.0 - p0.0).powi(2) + (p1.1 - p0.1).powi(2)).sqrt();
        let n = (len / ds).ceil().max(1.0) as usize;
        for k in 1..=n {
            let t = k as f64 / n as f64;
            out.push((p0.0 + t * (p1.0 - p0.0), p0.1 + t * (p1.1 - p0.1)));
        }
    }

    fn scale(points: &[P], f: f64) -> Vec<P> {
        points.iter().map(|&(y, z)| (y * f, z * f)).collect()
    }

    // ---------------------------------------------------------------------------------------
    // S1002 wheel

    /// The S1002 wheel profile (EN 13715 / UIC 510-2), from its defining sections A–H
    /// (straight lines, circular arcs and the two polynomials B and C). Returned in the canonical
    /// frame: `y` = the standard's lateral coordinate (mm, positive towards the field side,
    /// origin on the tape circle 70 mm from the flange back), `z` = minus the standard's radial
    /// coordinate (which is positive towards larger radius). Domain −70 mm (flange back) to
    /// +60 mm.
    pub fn s1002() -> Profile {
        let ds = SAMPLE_STEP * 1e3; // mm
        let mut pts: Vec<P> = Vec::new();
        let y0 = -70.0;
        let y1 = 60.0;
        let mut y = y0;
        pts.push((y, -s1002_radial_mm(y)));
        while y < y1 {
            // Arc-length step from the local slope (finite difference), at most `ds` in y.
            let h = 1e-4;
            let ya = (y + h).min(y1);
            let slope = (s1002_radial_mm(ya) - s1002_radial_mm(y)) / (ya - y);
            let dy = (ds / (1.0 + slope * slope).sqrt()).clamp(1e-3, ds);
            y = (y + dy).min(y1);
            pts.push((y, -s1002_radial_mm(y)));
        }
        let pts = scale(&pts, 1e-3);
        Profile::from_points(
            ProfileKind::Wheel,
            "S1002",
            &[
                "S1002 wheel profile built by dycurv from the defining geometry of EN 13715 \
                 (sections A: line, B: 8th-degree polynomial, C: 7th-degree polynomial, D: arc \
                 R13, E: line, F: arc R20, G: arc R12 (flange tip), H: arc R20.5 (flange back)).",
                "Coordinates: y = lateral distance from the tape circle (70 mm from the flange \
                 back), positive towards the field side; z = -(radial offset), so the flange tip \
                 is at z = -28 mm. Sampled by arc length every 0.1 mm; interpolated by a natural \
                 cubic spline.",
            ],
            &pts,
        )
        .expect("S1002 construction yields a valid profile")
        .with_flange_back(-0.070)
        .with_origin("tape circle (70 mm from the flange back)")
    }

    /// Radial coordinate of S1002 (mm, positive = larger radius) at lateral position `s` (mm,
    /// positive towards the field side), EN 13715 sections. Valid for −70 ≤ s ≤ 60.
    pub fn s1002_radial_mm(s: f64) -> f64 {
        let sq = |b: f64, c: f64| (b * b - (s + c) * (s + c)).max(0.0).sqrt();
        if s >= 32.157_96 {
            // A: straight line (field-side chamfer)
            1.364_323_640 - 0.066_666_667 * s
        } else if s >= -26.0 {
            // B: tread polynomial
            let c = [
                0.0,
                -3.358_537_058e-2,
                1.565_681_624e-3,
                -2.810_427_944e-5,
                5.844_240_864e-8,
                -1.562_379_023e-8,
                5.309_217_349e-15,
                -5.957_839_843e-12,
                2.646_656_573e-13,
            ];
            c.iter().rev().fold(0.0, |acc, &k| acc * s + k)
        } else if s >= -35.0 {
            // C: throat polynomial
            let c = [
                -4.320_221_063e3,
                -1.038_384_026e3,
                -1.065_501_873e2,
                -6.051_367_875,
                -2.054_332_446e-1,
                -4.169_739_389e-3,
                -4.687_195_829e-5,
                -2.252_755_540e-7,
            ];
            c.iter().rev().fold(0.0, |acc, &k| acc * s + k)
        } else if s >= -38.426_669_071 {
            // D: arc R13
            16.446 - sq(13.0, 26.210_665)
        } else if s >= -39.764_473_993 {
            // E: straight flank (70 degrees)
            -93.576_667_419 - 2.747_477_419 * s
        } else if s >= -49.662_510_381 {
            // F: arc R20
            8.834_924_130 + sq(20.0, 58.558_326_413)
        } else if s >= -62.764_705_882 {
            // G: flange tip arc R12
            16.0 + sq(12.0, 55.0)
        } else {
            // H: flange back arc R20.5
            9.519_259_302 + sq(20.5, 49.5)
        }
    }

    // ---------------------------------------------------------------------------------------
    // Rail heads from tangent circular arcs

    /// One side of a rail head: tangent circular arcs starting at the crown top, each given by
    /// its radius and the surface angle (rad, from horizontal, growing away from the crown) at
    /// which it ends; the last arc ends on a straight flank of slope `flank_slope` (dz/dy
    /// magnitude, e.g. 20 for a 1:20 flank) which runs down to `depth` below the crown top.
    #[derive(Debug, Clone)]
    pub struct HeadSide {
        /// `(radius, end angle)` of each arc after the crown arc, in order (m, rad). The end
        /// angle of the last arc is ignored: it ends where its tangent reaches the flank.
        pub arcs: Vec<(f64, f64)>,
        /// Angle (rad) at which the crown arc ends on this side.
        pub crown_end: f64,
        /// Flank slope |dz/dy| below the last arc.
        pub flank_slope: f64,
        /// Depth (m) below the crown top to which the flank is drawn.
        pub depth: f64,
    }

    /// Samples one side of a head (towards +y), starting after the crown top (0, 0).
    fn head_side(crown_r: f64, side: &HeadSide, ds: f64) -> Vec<P> {
        let mut out = Vec::new();
        // Surface point at angle t on an arc with centre c (centre below the surface):
        // p = c + r (sin t, cos t).
        let mut c = (0.0, -crown_r);
        let mut r = crown_r;
        let mut t: f64 = 0.0;
        let flank_angle = side.flank_slope.atan();
        let mut ends: Vec<(f64, f64)> = vec![(crown_r, side.crown_end)];
        for (k, &(rk, ek)) in side.arcs.iter().enumerate() {
            let e = if k + 1 == side.arcs.len() {
                flank_angle
            } else {
                ek
            };
            ends.push((rk, e));
        }
        if side.arcs.is_empty() {
            ends[0].1 = flank_angle;
        }
        for (k, &(rk, end)) in ends.iter().enumerate() {
            if k > 0 {
                // New centre on the common normal at the current point.
                let p = (c.0 + r * t.sin(), c.1 + r * t.cos());
                c = (p.0 - rk * t.sin(), p.1 - rk * t.cos());
                r = rk;
            }
            // arc from angle t to `end` in "surface angle": a = pi/2 - t in the usual param.
            let a0 = std::f64::consts::FRAC_PI_2 - t;
            let a1 = std::f64::consts::FRAC_PI_2 - end;
            arc(&mut out, c, r, a0, a1, ds);
            t = end;
        }
        let p = (c.0 + r * t.sin(), c.1 + r * t.cos());
        let dz = -side.depth - p.1;
        if dz < 0.0 {
            let dy = -dz / side.flank_slope;
            line(&mut out, p, (p.0 + dy, -side.depth), ds);
        }
        out
    }

    /// A rail head built from tangent arcs: the crown arc of radius `crown_r` with its top at
    /// the origin, `gauge` side towards −y and `field` side towards +y.
    pub fn rail_head(
        name: &str,
        description: &[&str],
        crown_r: f64,
        gauge: &HeadSide,
        field: &HeadSide,
    ) -> Result<Profile, ProfileError> {
        let ds = SAMPLE_STEP;
        let g = head_side(crown_r, gauge, ds);
        let f = head_side(crown_r, field, ds);
        let mut pts: Vec<P> = g.iter().rev().map(|&(y, z)| (-y, z)).collect();
        pts.push((0.0, 0.0));
        pts.extend(f);
        Ok(
            Profile::from_points(ProfileKind::Rail, name, description, &pts)?
                .with_origin("crown top of the unmounted rail"),
        )
    }

    /// The UIC60 (60E1, EN 13674-1) rail head, unmounted (vertical axis): crown R300 to
    /// y = ±10.228 mm, R80 to y = ±26.0265 mm, R13 to the 1:20 head flanks, flanks drawn to 35 mm
    /// below the crown. Head width 72 mm at the end of the R13 arcs.
    pub fn uic60() -> Profile {
        // End angles of the R300 and R80 arcs from their end abscissae.
        let t1 = (10.228_f64 / 300.0).asin();
        // The R80 centre lies on the common normal: c80 = p1 - 80 (sin t1, cos t1).
        let p1y = 300.0 * t1.sin();
        let c80y = p1y - 80.0 * t1.sin();
        let t2 = ((26.0265 - c80y) / 80.0).asin();
        let side = HeadSide {
            arcs: vec![(80.0e-3, t2), (13.0e-3, 0.0)],
            crown_end: t1,
            flank_slope: 20.0,
            depth: 35.0e-3,
        };
        rail_head(
            "UIC60",
            &[
                "UIC60 (60E1, EN 13674-1) rail head built by dycurv from its defining circular \
                 arcs: crown R300 to y = +-10.228 mm, R80 to y = +-26.0265 mm, R13 blending into \
                 the 1:20 head flanks (head width 72 mm), flanks drawn to 35 mm below the crown.",
                "Unmounted (rail axis vertical); the 1:40 inclination is applied by the geometry \
                 spec's mounting. y positive towards the field side, z up, origin on the crown top.",
            ],
            300.0e-3,
            &side,
            &side,
        )
        .expect("the UIC60 construction yields a valid profile")
    }

    // ---------------------------------------------------------------------------------------
    // Worn rail (report: "worn rail of standard gage")

    /// Shape of the worn rail used with the report's two wheels (inches in the comments).
    #[derive(Debug, Clone)]
    pub struct WornRail {
        /// Crown radius (10 in).
        pub crown_r: f64,
        /// Gauge side: crown end angle, shoulder radius and end angle, corner radius.
        pub gauge: HeadSide,
        /// Field side.
        pub field: HeadSide,
    }

    impl Default for WornRail {
        fn default() -> Self {
            WornRail {
                crown_r: 10.0 * INCH,
                gauge: HeadSide {
                    arcs: vec![(2.0 * INCH, 0.40), (0.5 * INCH, 0.0)],
                    crown_end: 0.08,
                    flank_slope: 20.0,
                    depth: 1.5 * INCH,
                },
                field: HeadSide {
                    arcs: vec![(0.75 * INCH, 0.0)],
                    crown_end: 0.12,
                    flank_slope: 20.0,
                    depth: 1.5 * INCH,
                },
            }
        }
    }

    /// The worn rail head (see [`WornRail`]), in the track plane as installed (no further
    /// inclination).
    pub fn worn_rail(p: &WornRail) -> Result<Profile, ProfileError> {
        let desc = format!(
            "Worn rail head of standard-gauge track, as installed (measured in the track plane, \
             no further inclination), constructed by dycurv because the report's tables are \
             lost: crown radius {:.3} in to {:.3} rad each side of the crown top; gauge side: \
             shoulder R{:.3} in to {:.3} rad, gauge corner R{:.3} in; field side: corner R{:.3} \
             in; 1:{} flanks to {:.2} in below the crown.",
            p.crown_r / INCH,
            p.gauge.crown_end,
            p.gauge.arcs[0].0 / INCH,
            p.gauge.arcs[0].1,
            p.gauge.arcs[p.gauge.arcs.len() - 1].0 / INCH,
            p.field.arcs[p.field.arcs.len() - 1].0 / INCH,
            p.gauge.flank_slope,
            p.gauge.depth / INCH
        );
        rail_head(
            "worn rail (standard gauge)",
            &[
                desc.as_str(),
                "Design rule: the head is a chain of tangent arcs whose radius falls from the \
                 crown to the gauge corner, like a rail worn to the shape of the wheels that \
                 run on it; a conformal (worn) wheel has, at every contact angle, a larger \
                 radius than this rail and so a single contact point, a new wheel with a tight \
                 throat does not.",
            ],
            p.crown_r,
            &p.gauge,
            &p.field,
        )
    }

    // ---------------------------------------------------------------------------------------
    // AAR 1-in-20 (new) wheel

    /// Parameters of the new AAR 1-in-20 wheel contour (report's "new wheel"). Lengths in m.
    #[derive(Debug, Clone)]
    pub struct Aar1in20 {
        /// Tread taper dz/dy (1/20).
        pub taper: f64,
        /// Flange height below the tape line (1 in).
        pub flange_height: f64,
        /// Flange face angle from the horizontal (rad).
        pub flange_angle: f64,
        /// Flange thickness (m) measured at `thickness_height` below the tape line, from the
        /// flange back. **Calibrated** (see `profiles/README.md`).
        pub flange_thickness: f64,
        /// Height below the tape line at which the flange thickness is measured (5/8 in).
        pub thickness_height: f64,
        /// Throat radius (m).
        pub throat_radius: f64,
        /// Distance from the flange back to the tape line (2.75 in).
        pub back_to_tape: f64,
        /// Lateral position of the field-side rim edge (m, from the tape line).
        pub field_edge: f64,
    }

    impl Default for Aar1in20 {
        fn default() -> Self {
            Aar1in20 {
                taper: 1.0 / 20.0,
                flange_height: 1.0 * INCH,
                flange_angle: 70.0_f64.to_radians(),
                flange_thickness: AAR_CALIBRATED_FLANGE_THICKNESS_IN * INCH,
                thickness_height: 0.625 * INCH,
                throat_radius: 0.6875 * INCH,
                back_to_tape: 2.75 * INCH,
                field_edge: 3.0 * INCH,
            }
        }
    }

    /// Flange thickness (in) of the AAR 1:20 wheel calibrated so that, on the worn rail at
    /// standard gauge with back-to-back 53 3/8 in, two-point contact occurs at the report's
    /// flange clearance of 0.32 in (test `aar_two_point_at_report_flange_clearance`).
    pub const AAR_CALIBRATED_FLANGE_THICKNESS_IN: f64 = 1.208;

    /// Builds the AAR 1-in-20 wheel: flange back (vertical, at −`back_to_tape`), flange tip arc
    /// tangent to the back face, bottom at −`flange_height`, tangent to the flange face; straight
    /// flange face at `flange_angle` through the thickness point; throat arc tangent to the face
    /// and to the 1:20 cone through the tape point; cone to the field edge.
    pub fn aar_1in20(p: &Aar1in20) -> Result<Profile, ProfileError> {
        let ds = SAMPLE_STEP;
        let (sa, ca) = p.flange_angle.sin_cos();
        let yb = -p.back_to_tape;
        let hf = p.flange_height;
        let ht = p.thickness_height;
        let t = p.flange_thickness;
        // Tip arc radius from tangency to back face, face line and the bottom level.
        let rho = (t * sa - ca * (hf - ht)) / (1.0 + sa - ca);
        let ctip = (yb + rho, -hf + rho);
        // Face line through f0 with direction (ca, sa); air-side normal (sa, -ca).
        let f0 = (yb + t, -ht);
        // Throat centre: n_f . (c - f0) = r and n_t . (c - 0) = r, n_t = (k, -1)/sqrt(1+k^2).
        let k = p.taper;
        let nk = (1.0 + k * k).sqrt();
        let nt = (k / nk, -1.0 / nk);
        let nf = (sa, -ca);
        let r = p.throat_radius;
        // Solve [nf; nt] c = [r + nf.f0; r].
        let b1 = r + nf.0 * f0.0 + nf.1 * f0.1;
        let b2 = r;
        let det = nf.0 * nt.1 - nf.1 * nt.0;
        let cth = ((b1 * nt.1 - nf.1 * b2) / det, (nf.0 * b2 - nt.0 * b1) / det);
        let mut pts: Vec<P> = vec![(yb, ctip.1)];
        // Tip arc from angle pi to 3pi/2 + alpha (through the bottom).
        let a_end = 1.5 * std::f64::consts::PI + p.flange_angle;
        arc(&mut pts, ctip, rho, std::f64::consts::PI, a_end, ds);
        let tface = *pts.last().expect("tip arc has points");
        // Face line to the throat tangent point.
        let th0 = (cth.0 - r * nf.0, cth.1 - r * nf.1);
        line(&mut pts, tface, th0, ds);
        // Throat arc from angle pi/2 + alpha down to pi/2 + atan(k).
        let a0 = std::f64::consts::FRAC_PI_2 + p.flange_angle;
        let a1 = std::f64::consts::FRAC_PI_2 + k.atan();
        arc(&mut pts, cth, r, a0, a1, ds);
        let tt = *pts.last().expect("throat arc has points");
        line(&mut pts, tt, (p.field_edge, k * p.field_edge), ds);
        let desc1 = format!(
            "New AAR 1-in-20 wheel (the report's \"new wheel\"), constructed by dycurv from the \
             published description of the AAR standard contour (the report's tables are lost): \
             1:20 tread cone through the tape line, throat radius {:.4} in, straight flange \
             face at {:.1} deg, flange height {:.3} in below the tape line, flange tip arc \
             tangent to a vertical flange back (tip radius {:.4} in follows), flange back {:.3} \
             in from the tape line, rim edge {:.3} in field side of the tape line.",
            r / INCH,
            p.flange_angle.to_degrees(),
            hf / INCH,
            rho / INCH,
            p.back_to_tape / INCH,
            p.field_edge / INCH
        );
        let desc2 = format!(
            "Calibrated: flange thickness {:.4} in (measured {:.3} in below the tape line) so \
             that on the worn rail at standard gauge 56.5 in (5/8 in below the top) and \
             back-to-back 53.375 in the tread-to-flange two-point contact occurs at the \
             report's flange clearance of 0.32 in.",
            t / INCH,
            ht / INCH
        );
        Ok(Profile::from_points(
            ProfileKind::Wheel,
            "AAR 1-in-20 (new)",
            &[desc1.as_str(), desc2.as_str()],
            &pts,
        )?
        .with_flange_back(yb)
        .with_origin("tape line"))
    }

    // ---------------------------------------------------------------------------------------
    // Heumann wheel

    /// Parameters of the Heumann-type worn-shape wheel. Lengths in m, angles in rad.
    #[derive(Debug, Clone)]
    pub struct Heumann {
        /// Slope of the tread at the tape line (1/20).
        pub tape_slope: f64,
        /// Tread arc radius (used when `tread_design` is `None`, and on the field side when
        /// `field_angle` is below the tape slope).
        pub tread_radius: f64,
        /// Surface angle at which the tread arc ends towards the flange.
        pub tread_end: f64,
        /// Throat arcs towards the flange: `(radius, end angle)`; the last ends on the flange face.
        /// Default: R2.5 in to 0.45 rad, then the flange-root arc
        /// [`HEUMANN_CALIBRATED_ROOT_RADIUS_IN`] to the flange face.
        pub throat: Vec<(f64, f64)>,
        /// Flange face angle (rad from horizontal). Default 1.1 rad (63.0°), the steepest
        /// contact angle of the single-point migration.
        pub flange_angle: f64,
        /// Flange height below the tape line. Default 1.1 in (28 mm, as the European
        /// worn-shape profiles, e.g. S1002): the wide conformal flange root needs the room.
        pub flange_height: f64,
        /// Flange tip radius (default from [`HEUMANN_FLANGE_BACK_IN`] by [`heumann_tip_radius`]).
        pub tip_radius: f64,
        /// Field side: the tread arc ends at this surface angle and the tread continues as a
        /// cone of that slope (default atan(1/20): a 1:20 cone from the tape line, no hollow;
        /// 0 gives the first reconstruction's flat field side).
        pub field_angle: f64,
        /// Lateral position of the field-side rim edge (m, from the tape line).
        pub field_edge: f64,
        /// When set, the flange-side tread (tape slope to `tread_end`) is not the arc of
        /// `tread_radius` but the curve designed for a constant rolling-radius rate on the
        /// given rail ([`TreadDesign`]).
        pub tread_design: Option<TreadDesign>,
    }

    /// A wheel tread designed backwards from the rolling-radius difference it is to give on a
    /// given rail (the way target-conicity profiles are drawn, e.g. O. Polach, "Wheel profile
    /// design for target conicity and wide tread wear spreading", Wear 271 (2011) 195-202):
    /// at every contact angle δ the wheel's transverse radius is chosen so that the flanging
    /// wheel's rolling radius grows at the constant rate `rate` per unit of excursion. By the
    /// small-amplitude relation of circular-arc profiles (Wickens; see `crates/rail/tests/
    /// conicity.rs`) a wheel of radius `R_w` on a rail of radius `R_r` at angle δ gives
    /// `dr/dy = κ(δ) R_w / (R_w − R_r)` with `κ(δ) = sinδ (l0 + R_r sinδ) / (l0 cosδ − r0 sinδ)`,
    /// so `R_w = R_r q / (q − 1)`, `q = rate / κ(δ)` (defined while `κ < rate`). The curve is
    /// integrated in δ (arc length `R_w dδ`).
    #[derive(Debug, Clone)]
    pub struct TreadDesign {
        /// Rolling-radius rate `dr/dy` of the flanging wheel to hold (1).
        pub rate: f64,
        /// The rail's gauge side as `(radius, end angle)` bands from the crown (m, rad).
        pub rail: Vec<(f64, f64)>,
        /// Centred contact half-distance `l0` (m).
        pub half_distance: f64,
        /// Centred rolling radius `r0` (m).
        pub rolling_radius: f64,
    }

    impl TreadDesign {
        /// Rail radius at contact angle `d`.
        fn rail_radius(&self, d: f64) -> f64 {
            self.rail
                .iter()
                .find(|b| d < b.1)
                .or(self.rail.last())
                .map_or(f64::INFINITY, |b| b.0)
        }

        /// Wheel radius at contact angle `d` (m), or `None` where the rate cannot be held.
        pub fn wheel_radius(&self, d: f64) -> Option<f64> {
            let rr = self.rail_radius(d);
            let (l0, r0) = (self.half_distance, self.rolling_radius);
            let kappa = d.sin() * (l0 + rr * d.sin()) / (l0 * d.cos() - r0 * d.sin());
            let q = self.rate / kappa;
            (q > 1.0).then(|| rr * q / (q - 1.0))
        }
    }

    /// The report's conicity of the Heumann wheel (Table 2.1).
    pub const HEUMANN_CONICITY: f64 = 0.20;
    /// Net excursion (in) to which the Heumann tread holds the report's conicity: the end of
    /// the range the wheelsets of the report's cars use in a 10 degree curve (0.2 to 0.6 in).
    pub const HEUMANN_TREAD_RANGE_IN: f64 = 0.6;
    /// Contact angle (rad) at which the Heumann wheel's designed tread ends and its throat
    /// begins: the angle the constant-rate tread reaches at [`HEUMANN_TREAD_RANGE_IN`]
    /// (integrating `dy/dδ = (R_w − R_r) / (cosδ + φ' (R_w + r0 cosδ + l0 sinδ))`, the
    /// circular-arc kinematics with the centred roll rate `φ' = 0.00174`, gives 0.2508 rad).
    pub const HEUMANN_TREAD_END: f64 = 0.25;
    /// Lateral position (in) of the Heumann wheel's flange back from the tape line. With
    /// back-to-back 53 3/8 in at standard gauge on the worn rail this puts the centred
    /// contact on the tape line (where the wheel's slope is 1:20, the rail point of that slope
    /// is fixed by the rail and the gauge, so the distance does not depend on the tread's
    /// shape); the flange tip radius follows from it ([`heumann_tip_radius`]).
    pub const HEUMANN_FLANGE_BACK_IN: f64 = -2.786_273_319_6;
    /// Radius (in) of the Heumann wheel's flange-root arc (from 0.45 rad to the flange face),
    /// kept from the first reconstruction's flange rework (**calibrated** there for a
    /// continuous tread-to-flange migration of the contact; see `profiles/README.md`).
    pub const HEUMANN_CALIBRATED_ROOT_RADIUS_IN: f64 = 1.27;

    /// Tread arc radius (in) of the first Heumann reconstruction (2025, kept as
    /// `profiles/heumann-2025.profile`), calibrated to an equivalent conicity of 0.20 at 0.1 in.
    pub const HEUMANN_2025_TREAD_RADIUS_IN: f64 = 13.525;
    /// Flange tip radius (in) of the first Heumann reconstruction.
    pub const HEUMANN_2025_TIP_RADIUS_IN: f64 = 0.352902;

    impl Default for Heumann {
        /// The shipped Heumann wheel: a 1:20 cone on the field side of the tape line; towards
        /// the flange a tread designed ([`TreadDesign`]) on the worn rail for the conicity 0.20
        /// (the flanging wheel's rolling radius growing at `2 λ` less the cone's rate) to
        /// [`HEUMANN_TREAD_END`], then the first reconstruction's throat R2.5 in to 0.45 rad
        /// and R1.27 in root to the 63° (1.1 rad) face; tip radius from the flange back.
        fn default() -> Self {
            let t0 = (1.0f64 / 20.0).atan();
            let rail = WornRail::default();
            let mut bands = vec![(rail.crown_r, rail.gauge.crown_end)];
            bands.extend(rail.gauge.arcs.iter().copied());
            if let Some(last) = bands.last_mut() {
                last.1 = f64::INFINITY;
            }
            let (l0, r0) = (29.474 * INCH, 14.0 * INCH);
            let cone = t0.sin() * (l0 + rail.crown_r * t0.sin()) / (l0 * t0.cos() - r0 * t0.sin());
            let design = TreadDesign {
                rate: 2.0 * HEUMANN_CONICITY - cone,
                rail: bands,
                half_distance: l0,
                rolling_radius: r0,
            };
            let mut p = Heumann {
                tape_slope: 1.0 / 20.0,
                tread_radius: design.wheel_radius(t0).unwrap_or(f64::INFINITY),
                tread_end: HEUMANN_TREAD_END,
                throat: vec![
                    (2.5 * INCH, 0.45),
                    (HEUMANN_CALIBRATED_ROOT_RADIUS_IN * INCH, 0.0),
                ],
                flange_angle: 1.1,
                flange_height: 1.1 * INCH,
                tip_radius: 0.0,
                field_angle: t0,
                field_edge: 3.0 * INCH,
                tread_design: Some(design),
            };
            p.tip_radius = heumann_tip_radius(&p, HEUMANN_FLANGE_BACK_IN * INCH);
            p
        }
    }

    impl Heumann {
        /// The first reconstruction (2025; `profiles/heumann-2025.profile`): tread arc R13.525 in
        /// (calibrated to the conicity 0.20 at 0.1 in) through the tape line on both sides, to
        /// 0.10 rad towards the flange and to its top (flat tread) on the field side; throat
        /// R2.5 in to 0.45 rad; R1.27 in root to the 63° face; flange height 1.1 in.
        pub fn v2025() -> Heumann {
            Heumann {
                tape_slope: 1.0 / 20.0,
                tread_radius: HEUMANN_2025_TREAD_RADIUS_IN * INCH,
                tread_end: 0.10,
                throat: vec![
                    (2.5 * INCH, 0.45),
                    (HEUMANN_CALIBRATED_ROOT_RADIUS_IN * INCH, 0.0),
                ],
                flange_angle: 1.1,
                flange_height: 1.1 * INCH,
                tip_radius: HEUMANN_2025_TIP_RADIUS_IN * INCH,
                field_angle: 0.0,
                field_edge: 3.0 * INCH,
                tread_design: None,
            }
        }
    }

    /// The flange side of a Heumann wheel from the tape point (excluded) towards −y: the
    /// tread (arc or designed curve) to `tread_end`, then the throat arcs, the last one ending
    /// at the flange angle. Points on arcs with centre below, parameter angle `π/2 + t`
    /// (t = surface angle).
    fn heumann_flange_side(p: &Heumann, ds: f64) -> Vec<P> {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let t0 = p.tape_slope.atan();
        let mut out: Vec<P> = Vec::new();
        match &p.tread_design {
            None => {
                let rw = p.tread_radius;
                let cw = (rw * t0.sin(), -rw * t0.cos());
                arc(&mut out, cw, rw, half_pi + t0, half_pi + p.tread_end, ds);
            }
            Some(d) => {
                // midpoint rule in the surface angle, a point about every `ds` of arc length
                let n = 20_000usize;
                let h = (p.tread_end - t0) / n as f64;
                let (mut y, mut z, mut s_acc) = (0.0f64, 0.0f64, 0.0f64);
                for k in 0..n {
                    let t = t0 + (k as f64 + 0.5) * h;
                    // past the angle where the rate cannot be held the tread would have to
                    // turn convex: the spec's tread end must lie below it
                    let rw = d.wheel_radius(t).unwrap_or(f64::INFINITY).min(1.0e3);
                    y -= rw * t.cos() * h;
                    z -= rw * t.sin() * h;
                    s_acc += rw * h;
                    if s_acc >= ds || k + 1 == n {
                        out.push((y, z));
                        s_acc = 0.0;
                    }
                }
            }
        }
        let mut pt = out.last().copied().unwrap_or((0.0, 0.0));
        let mut t = p.tread_end;
        for (k, &(rk, ek)) in p.throat.iter().enumerate() {
            let end = if k + 1 == p.throat.len() {
                p.flange_angle
            } else {
                ek
            };
            let a = half_pi + t;
            let c = (pt.0 - rk * a.cos(), pt.1 - rk * a.sin());
            arc(&mut out, c, rk, half_pi + t, half_pi + end, ds);
            pt = out.last().copied().unwrap_or(pt);
            t = end;
        }
        out
    }

    /// End of the flange-side chain of a Heumann wheel (tread and throat arcs): the point
    /// where the last arc meets the flange face (m).
    fn heumann_face_start(p: &Heumann) -> P {
        heumann_flange_side(p, SAMPLE_STEP)
            .last()
            .copied()
            .unwrap_or((0.0, 0.0))
    }

    /// Flange back position (m) of a Heumann wheel with tip radius `rho`.
    fn heumann_flange_back(p: &Heumann, rho: f64) -> f64 {
        let pfc = heumann_face_start(p);
        let (sa, ca) = p.flange_angle.sin_cos();
        let lam = (pfc.1 + rho * ca + p.flange_height - rho) / sa;
        let tface = (pfc.0 - lam * ca, pfc.1 - lam * sa);
        tface.0 - rho * sa - rho
    }

    /// The flange tip radius (m) that puts the flange back of the Heumann wheel `p` at
    /// `flange_back` (m from the tape line; the back position is linear in the radius).
    pub fn heumann_tip_radius(p: &Heumann, flange_back: f64) -> f64 {
        let y0 = heumann_flange_back(p, 0.0);
        let y1 = heumann_flange_back(p, INCH);
        (flange_back - y0) / (y1 - y0) * INCH
    }

    /// Builds the Heumann-type wheel: a chain of tangent arcs whose radius falls from the tread
    /// to the throat (a worn, conformal shape), the flange face, the flange tip arc and a
    /// vertical flange back whose position follows from the tip radius.
    pub fn heumann(p: &Heumann) -> Result<Profile, ProfileError> {
        let ds = SAMPLE_STEP;
        let half_pi = std::f64::consts::FRAC_PI_2;
        // Tread arc through (0,0) with slope angle t0; centre below: c = r (sin t0, -cos t0).
        let t0 = p.tape_slope.atan();
        let rw = p.tread_radius;
        let cw = (rw * t0.sin(), -rw * t0.cos());
        // Points on arcs with centre below, param angle a = pi/2 + t (t = surface angle).
        // Field side: from the tape point to the field angle, then flat to the rim edge.
        let mut field: Vec<P> = Vec::new();
        // (no arc when the field side is the cone tangent at the tape line itself)
        if p.field_angle < t0 {
            arc(
                &mut field,
                cw,
                rw,
                half_pi + t0,
                half_pi + p.field_angle,
                ds,
            );
        }
        let pf = field.last().copied().unwrap_or((0.0, 0.0));
        let fslope = p.field_angle.tan();
        line(
            &mut field,
            pf,
            (p.field_edge, pf.1 + fslope * (p.field_edge - pf.0)),
            ds,
        );
        // Flange side: tread to tread_end, then throat arcs, built towards -y.
        let mut flange = heumann_flange_side(p, ds);
        // Flange face from the throat end, down-left at the flange angle, to the tip tangent.
        let pfc = *flange.last().expect("throat has points");
        let (sa, ca) = p.flange_angle.sin_cos();
        let rho = p.tip_radius;
        let hf = p.flange_height;
        let lam = (pfc.1 + rho * ca + hf - rho) / sa;
        let tface = (pfc.0 - lam * ca, pfc.1 - lam * sa);
        line(&mut flange, pfc, tface, ds);
        let ctip = (tface.0 - rho * sa, tface.1 + rho * ca);
        // Tip arc from the face tangent (angle alpha - pi/2) back through the bottom to pi.
        let a_face = p.flange_angle - half_pi;
        arc(&mut flange, ctip, rho, a_face, -std::f64::consts::PI, ds);
        let yb = ctip.0 - rho;
        let mut pts: Vec<P> = flange.iter().rev().copied().collect();
        pts.push((0.0, 0.0));
        pts.extend(field);
        let throat_desc: Vec<String> = p
            .throat
            .iter()
            .map(|(rk, ek)| format!("R{:.3} in to {:.3} rad", rk / INCH, ek))
            .collect();
        let tread_desc = match &p.tread_design {
            None => format!(
                "Tread arc R{:.3} in through the tape line with slope 1:{:.0} there, to {:.3} rad",
                rw / INCH,
                1.0 / p.tape_slope,
                p.tread_end
            ),
            Some(d) => format!(
                "Tread from the tape line (slope 1:{:.0}) to {:.3} rad designed on the worn rail \
                 for a constant rate dr/dy = {:.4} of the flanging wheel's rolling radius \
                 (transverse radius {:.3} in at the tape line, {:.3} in where the rail's crown \
                 ends at {:.2} rad, {:.3} in at the tread's end)",
                1.0 / p.tape_slope,
                p.tread_end,
                d.rate,
                d.wheel_radius(p.tape_slope.atan()).unwrap_or(f64::INFINITY) / INCH,
                d.wheel_radius(d.rail[0].1 + 1e-9).unwrap_or(f64::INFINITY) / INCH,
                d.rail[0].1,
                d.wheel_radius(p.tread_end).unwrap_or(f64::INFINITY) / INCH
            ),
        };
        let desc1 = format!(
            "Heumann-type wheel (single-point contact at all excursions), constructed by dycurv \
             following Heumann's worn-shape design principle (the report's tables are lost): \
             each part of the wheel larger in radius than the worn rail at the same contact \
             angle, so that the contact point moves continuously from tread to flange. {}; \
             throat {} (last one ends on the flange face); flange face {:.1} deg; flange height \
             {:.3} in; tip radius {:.4} in tangent to a vertical flange back at {:.4} in; field \
             side: tread arc to the surface angle {:.4} rad, then a straight line of that slope \
             to the rim edge at {:.3} in.",
            tread_desc,
            throat_desc.join(", "),
            p.flange_angle.to_degrees(),
            hf / INCH,
            rho / INCH,
            yb / INCH,
            p.field_angle,
            p.field_edge / INCH
        );
        let root = p.throat.last().map_or(0.0, |a| a.0);
        let desc2 = if p.tread_design.is_some() {
            format!(
                "Derived from the report's statements, not calibrated to results: the rate \
                 2 x 0.20 less the 1:20 cone's (field side, inner wheel) holds the report's \
                 conicity 0.20 as Delta r / (2 y) up to about {:.1} in of excursion (the range \
                 the wheelsets use in a 10 degree curve), by the small-amplitude relation of \
                 circular-arc profiles at each contact angle; throat and flange-root radii \
                 {} in kept from the first reconstruction (continuous migration to the face); \
                 tip radius {:.4} in from the flange back position that puts the centred contact \
                 on the tape line (back-to-back 53.375 in, gauge 56.5 in); centred rolling radius \
                 14.0 in set by the geometry spec.",
                HEUMANN_TREAD_RANGE_IN,
                p.throat
                    .iter()
                    .map(|t| format!("{:.3}", t.0 / INCH))
                    .collect::<Vec<_>>()
                    .join(" / "),
                rho / INCH
            )
        } else {
            format!(
                "Calibrated: tread radius {:.3} in (equivalent conicity 0.20 at 0.1 in amplitude \
                 on the worn rail), flange-root radius {:.3} in (continuous tread-to-flange \
                 migration of the contact to 0.8 in net excursion, contact angle above 1.0 rad \
                 there) and tip radius {:.4} in (moves the flange back so that with back-to-back \
                 53.375 in at gauge 56.5 in the centred contact lies on the tape line).",
                rw / INCH,
                root / INCH,
                rho / INCH
            )
        };
        Ok(Profile::from_points(
            ProfileKind::Wheel,
            "Heumann",
            &[desc1.as_str(), desc2.as_str()],
            &pts,
        )?
        .with_flange_back(yb)
        .with_origin("tape line"))
    }

    /// Uniform conical wheel `z = taper · y` over `[y0, y1]` (m), for tests (flange back at y0).
    pub fn cone(taper: f64, y0: f64, y1: f64, n: usize) -> Result<Profile, ProfileError> {
        let n = n.max(2);
        let pts: Vec<P> = (0..n)
            .map(|i| {
                let y = y0 + (y1 - y0) * i as f64 / (n - 1) as f64;
                (y, taper * y)
            })
            .collect();
        Ok(
            Profile::from_points(ProfileKind::Wheel, "cone", &["conical test wheel"], &pts)?
                .with_flange_back(y0),
        )
    }
}
