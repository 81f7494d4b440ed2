//! Track geometry: a sequence of tangents, transition spirals and constant-radius curves with
//! superelevation, implementing the core's moving reference path
//! ([`dycurv_multibody::Path`]), plus optional lateral-alignment, cross-level and gauge
//! irregularities and the usual railway conversions (degree of curve, cant, balance speed, cant
//! deficiency).
//!
//! # Sign conventions
//! Those of [`dycurv_multibody::Path`]: `y` to the left of the direction of travel, curvature
//! `kappa > 0` for a left-hand curve, bank angle `phi > 0` raises the left side. A curve's
//! superelevation is given as a magnitude towards the inside of the curve (positive raises the
//! outer rail), so a right-hand curve (`kappa < 0`) with positive superelevation has `phi > 0`
//! and a left-hand curve has `phi < 0`.
//!
//! # Section model (report section 2.3)
//! - Tangent: `kappa = 0`, `phi = 0`.
//! - Curve: constant `kappa = ±1/R` and constant `phi`.
//! - Spiral: curvature and bank go from the values at the end of the preceding section to the
//!   values at the start of the following one (a missing neighbour at either end of the track
//!   counts as a tangent). Two spirals may not be adjacent. Three shapes:
//!   - [`SpiralShape::Linear`]: the clothoid, `kappa` and `phi` linear in arc length.
//!   - [`SpiralShape::Smooth`]: a transition smooth at both ends. The report says curvature
//!     and superelevation "vary quadratically ... approximated by second order polynomial
//!     functions fitted between tangent and constant radius curve" (its Figure 2.2 is lost). A
//!     single quadratic cannot have zero slope at both ends, so a spiral that is smooth where it
//!     meets both neighbours needs two quadratic pieces. With `x = u / L` (`u` distance into the
//!     spiral of length `L`) and `D = q1 - q0` the change of the quantity `q` (`kappa` or `phi`):
//!
//!     ```text
//!     q(x) = q0 + 2 D x^2             for 0   <= x <= 1/2
//!     q(x) = q1 - 2 D (1 - x)^2       for 1/2 <= x <= 1
//!     ```
//!
//!     This is C1 (value and slope continuous everywhere, slope zero at both ends, maximum
//!     slope `2 D / L` at mid-spiral, twice the clothoid's). The second derivative jumps
//!     (`0 -> 4D/L^2 -> -4D/L^2 -> 0`) at the ends and at mid-spiral. Among two-quadratic C1
//!     shapes with zero end slopes the join can sit anywhere; the midpoint is the choice
//!     symmetric under reversing the direction of travel, so curve entry and exit are mirror
//!     images.
//!   - [`SpiralShape::Quadratic`]: one quadratic, tangent to the neighbour of smaller
//!     curvature magnitude (the tangent track) and with a kink where it meets the curve:
//!
//!     ```text
//!     q(x) = q0 + D x^2               (entry: |kappa0| <= |kappa1|)
//!     q(x) = q1 - D (1 - x)^2         (exit)
//!     ```
//!
//!     The slope is zero at the tangent and `2 D / L` (twice the clothoid's) at the curve.
//!     This is the literal reading of the report's spiral (its Figure 2.2 is lost): the
//!     report speaks of one "second order polynomial" per quantity fitted between tangent
//!     and curve, calls the entry smooth, and places the peak flanging forces of all three
//!     cars just before the constant-radius curve (146, 146 and 144 ft into the 150 ft spiral,
//!     section 3.2), where this shape has its largest curvature rate; the two-halves shape has
//!     it at mid-spiral. It is *not* the baseline: see below.
//!
//! **Kinks.** Where the bank angle has a kink (both ends of a [`SpiralShape::Linear`] spiral,
//! the curve end of a [`SpiralShape::Quadratic`] one) the frame's roll rate jumps and its roll
//! acceleration contains a Dirac impulse; where a curve follows a tangent without a spiral the
//! yaw rate jumps. The piecewise-smooth second derivatives do not carry the impulse;
//! [`Path::rate_jump`] reports the jumps and the multibody core applies them at the stop times
//! as jumps of the relative velocities (spring-supported bodies keep their absolute velocity;
//! bodies whose height and roll follow the rails are carried by the frame, a named
//! approximation of the core). A kink is a real jolt to the vehicle all the same: the wheelsets
//! and the truck frames coupled to their roll change roll rate at once.
//! Measured on the baseline curve entry (conventional, radial, FSR I cars, new wheels): the
//! leading outer wheel meets its flange at 1.03, 1.03, 1.04 s with `Smooth`, 1.32, 1.26,
//! 1.27 s with `Quadratic` and 0.66, 0.69, 0.70 s with `Linear`. With `Quadratic` the peak
//! flanging force of the three cars is 5822, 6050, 5547 lb, in the jolt just after the kink at
//! the start of the curve (`Smooth`: 5616, 5405, 4825 lb; before the core applied the jump
//! conditions, 6400, 6456, 6047 lb). The baseline scenario uses `Smooth`.
//!
//! Heading and its integral are exact polynomial integrals on each piece, with constants
//! accumulated piece by piece. Beyond the end of the track the geometry continues with the
//! curvature and bank it has at its end (for a final tangent or curve: that section continued);
//! before `s = 0` it continues with the values at `s = 0`. All quantities are finite for every
//! finite `s`.

use dycurv_multibody::{
    path::{PathPoint, RateJump},
    Path, SpeedProfile,
};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Standard gravity in m/s^2 (for callers that want it; every function here takes `g`
/// explicitly).
pub const STANDARD_GRAVITY: f64 = 9.806_65;
/// One international foot in metres (exact).
const FOOT: f64 = 0.3048;
/// The 100 ft chord (or arc) of the degree-of-curve definitions, in metres (exact).
pub const DEGREE_OF_CURVE_BASE: f64 = 100.0 * FOOT;

// ---------------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------------

/// An invalid argument to one of the conversion functions.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{function}: argument `{argument}` = {value}: {reason}")]
pub struct ConversionError {
    /// The function that rejected the argument.
    pub function: &'static str,
    /// Name of the rejected argument.
    pub argument: &'static str,
    /// Its value.
    pub value: f64,
    /// Why it was rejected.
    pub reason: &'static str,
}

fn conv_err(
    function: &'static str,
    argument: &'static str,
    value: f64,
    reason: &'static str,
) -> ConversionError {
    ConversionError {
        function,
        argument,
        value,
        reason,
    }
}

/// Why a track description was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrackError {
    /// The text could not be parsed (RON syntax or schema error).
    #[error("{source_name}:{line}:{column}: {message}")]
    Parse {
        /// File name (or other label) of the text.
        source_name: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// The file could not be read.
    #[error("{source_name}: {message}")]
    Io {
        /// File name.
        source_name: String,
        /// The operating system's message.
        message: String,
    },
    /// The track has no sections.
    #[error("track: field `sections`: the track has no sections")]
    Empty,
    /// A section field is out of range.
    #[error("track: sections[{index}] ({kind}): field `{field}`: {reason}")]
    InvalidSection {
        /// Index of the section (0-based).
        index: usize,
        /// Kind of the section (`Tangent`, `Spiral`, `Curve`).
        kind: &'static str,
        /// Offending field.
        field: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Two spirals follow each other, so neither has a defined end state.
    #[error(
        "track: sections[{first}] and sections[{second}] are both spirals; a spiral needs a \
         tangent, a curve or the track end on each side"
    )]
    AdjacentSpirals {
        /// Index of the first spiral.
        first: usize,
        /// Index of the second spiral.
        second: usize,
    },
    /// Two sections with different superelevation meet without a spiral between them.
    #[error(
        "track: sections[{first}] and sections[{second}] meet with different superelevation \
         ({from} and {to} rad) and no spiral between them: a step in the bank angle is a step \
         in the rails, which no track has; put a Spiral between them (its length is the \
         superelevation run-off). A step in curvature alone is allowed"
    )]
    BankStep {
        /// Index of the first section.
        first: usize,
        /// Index of the second section.
        second: usize,
        /// Bank angle at the end of the first (rad, positive raises the left rail).
        from: f64,
        /// Bank angle at the start of the second (rad).
        to: f64,
    },
    /// The bank axis is invalid.
    #[error("track: field `bank_axis`: {reason}")]
    InvalidBankAxis {
        /// What is wrong.
        reason: String,
    },
    /// An irregularity description is invalid.
    #[error("track: field `{which}`: {field}: {reason}")]
    InvalidIrregularity {
        /// `alignment`, `cross_level` or `gauge`.
        which: &'static str,
        /// Offending sub-field (with index where relevant).
        field: String,
        /// What is wrong.
        reason: String,
    },
}

// ---------------------------------------------------------------------------------------------
// Conversions
// ---------------------------------------------------------------------------------------------

/// Curve radius (m) from the degree of curve `d_deg` (degrees) by the chord definition of the
/// report's eq. (2-1): `D` is the angle subtended at the centre by a 100 ft chord, so
/// `R = 50 ft / sin(D / 2)`. Exact (no small-angle approximation). `D` must be in (0, 180].
pub fn radius_from_degree_chord(d_deg: f64) -> Result<f64, ConversionError> {
    const F: &str = "radius_from_degree_chord";
    if !(d_deg.is_finite() && d_deg > 0.0 && d_deg <= 180.0) {
        return Err(conv_err(F, "d_deg", d_deg, "must be in (0, 180] degrees"));
    }
    Ok(0.5 * DEGREE_OF_CURVE_BASE / (0.5 * d_deg.to_radians()).sin())
}

/// Degree of curve (degrees) by the chord definition (eq. 2-1, `D = (360/pi) asin(50 ft / R)`)
/// of a curve of radius `radius` (m). The radius must be at least 50 ft (15.24 m).
pub fn degree_chord_from_radius(radius: f64) -> Result<f64, ConversionError> {
    const F: &str = "degree_chord_from_radius";
    if !(radius.is_finite() && radius >= 0.5 * DEGREE_OF_CURVE_BASE) {
        return Err(conv_err(
            F,
            "radius",
            radius,
            "must be finite and at least 50 ft (15.24 m)",
        ));
    }
    Ok(2.0 * (0.5 * DEGREE_OF_CURVE_BASE / radius).asin().to_degrees())
}

/// Curve radius (m) from the degree of curve `d_deg` (degrees) by the arc definition: `D` is
/// the angle subtended by a 100 ft arc, so `R = 100 ft / D[rad]`. `D` must be positive.
pub fn radius_from_degree_arc(d_deg: f64) -> Result<f64, ConversionError> {
    const F: &str = "radius_from_degree_arc";
    if !(d_deg.is_finite() && d_deg > 0.0) {
        return Err(conv_err(F, "d_deg", d_deg, "must be finite and positive"));
    }
    Ok(DEGREE_OF_CURVE_BASE / d_deg.to_radians())
}

/// Degree of curve (degrees) by the arc definition of a curve of radius `radius` (m):
/// `D = (100 ft / R) rad`. The radius must be positive.
pub fn degree_arc_from_radius(radius: f64) -> Result<f64, ConversionError> {
    const F: &str = "degree_arc_from_radius";
    if !(radius.is_finite() && radius > 0.0) {
        return Err(conv_err(F, "radius", radius, "must be finite and positive"));
    }
    Ok((DEGREE_OF_CURVE_BASE / radius).to_degrees())
}

/// Bank angle (rad) of a cant (superelevation height difference) `height` (m) measured over
/// the lateral distance `lateral_distance` (m) between the two rail reference points:
/// `phi = asin(h / d)` (exact for a rigid, straight cross-section). `|h| <= d` required.
pub fn bank_from_cant(height: f64, lateral_distance: f64) -> Result<f64, ConversionError> {
    const F: &str = "bank_from_cant";
    if !(lateral_distance.is_finite() && lateral_distance > 0.0) {
        return Err(conv_err(
            F,
            "lateral_distance",
            lateral_distance,
            "must be finite and > 0",
        ));
    }
    if !(height.is_finite() && height.abs() <= lateral_distance) {
        return Err(conv_err(
            F,
            "height",
            height,
            "must be finite with |height| <= lateral_distance",
        ));
    }
    Ok((height / lateral_distance).asin())
}

/// Cant height (m) over `lateral_distance` (m) of the bank angle `bank` (rad):
/// `h = d sin(phi)`, the inverse of [`bank_from_cant`].
pub fn cant_from_bank(bank: f64, lateral_distance: f64) -> Result<f64, ConversionError> {
    const F: &str = "cant_from_bank";
    if !(lateral_distance.is_finite() && lateral_distance > 0.0) {
        return Err(conv_err(
            F,
            "lateral_distance",
            lateral_distance,
            "must be finite and > 0",
        ));
    }
    if !(bank.is_finite() && bank.abs() <= std::f64::consts::FRAC_PI_2) {
        return Err(conv_err(
            F,
            "bank",
            bank,
            "must be finite with |bank| <= pi/2",
        ));
    }
    Ok(lateral_distance * bank.sin())
}

/// Which balance-speed relation to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BalanceForm {
    /// `V^2 / (g R) = tan(phi)`: the resultant of gravity and the centripetal acceleration is
    /// normal to the track plane exactly (rigid vehicle, no small-angle approximation).
    #[default]
    Exact,
    /// `V^2 / (g R) = phi`: the report's eq. (2-2) with zero cant deficiency, which replaces
    /// `tan(phi)` by `phi` (small bank angle; 0.4 % speed difference at 6.2 degrees).
    SmallAngle,
}

/// Balance (equilibrium) speed (m/s) on a curve of radius `radius` (m, positive) with bank
/// magnitude `bank` (rad, towards the inside of the curve, `0 <= bank < pi/2`) under gravity
/// `g` (m/s^2), by the chosen [`BalanceForm`].
pub fn balance_speed(
    radius: f64,
    bank: f64,
    g: f64,
    form: BalanceForm,
) -> Result<f64, ConversionError> {
    const F: &str = "balance_speed";
    if !(radius.is_finite() && radius > 0.0) {
        return Err(conv_err(F, "radius", radius, "must be finite and positive"));
    }
    if !(bank.is_finite() && (0.0..std::f64::consts::FRAC_PI_2).contains(&bank)) {
        return Err(conv_err(F, "bank", bank, "must be in [0, pi/2) rad"));
    }
    if !(g.is_finite() && g > 0.0) {
        return Err(conv_err(F, "g", g, "must be finite and positive"));
    }
    let t = match form {
        BalanceForm::Exact => bank.tan(),
        BalanceForm::SmallAngle => bank,
    };
    Ok((g * radius * t).sqrt())
}

/// Cant deficiency (rad) by the report's eq. (2-2): `phi_d = V^2 / (R g) - phi_SE`, the
/// small-angle measure of lateral unbalance (positive: centrifugal excess towards the outer
/// rail). `radius` (m) must be positive; `bank` is the superelevation magnitude towards the
/// inside of the curve (rad).
pub fn cant_deficiency(speed: f64, radius: f64, bank: f64, g: f64) -> Result<f64, ConversionError> {
    const F: &str = "cant_deficiency";
    check_deficiency_args(F, speed, radius, bank, g)?;
    Ok(speed * speed / (radius * g) - bank)
}

/// Cant deficiency (rad) without the small-angle approximation: the angle between the track
/// plane and the plane normal to the resultant of gravity and centripetal acceleration,
/// `atan(V^2 / (R g)) - phi_SE`. Zero exactly at the [`BalanceForm::Exact`] balance speed.
pub fn cant_deficiency_exact(
    speed: f64,
    radius: f64,
    bank: f64,
    g: f64,
) -> Result<f64, ConversionError> {
    const F: &str = "cant_deficiency_exact";
    check_deficiency_args(F, speed, radius, bank, g)?;
    Ok((speed * speed / (radius * g)).atan() - bank)
}

fn check_deficiency_args(
    f: &'static str,
    speed: f64,
    radius: f64,
    bank: f64,
    g: f64,
) -> Result<(), ConversionError> {
    if !speed.is_finite() {
        return Err(conv_err(f, "speed", speed, "must be finite"));
    }
    if !(radius.is_finite() && radius > 0.0) {
        return Err(conv_err(f, "radius", radius, "must be finite and positive"));
    }
    if !(bank.is_finite() && bank.abs() < std::f64::consts::FRAC_PI_2) {
        return Err(conv_err(
            f,
            "bank",
            bank,
            "must be finite with |bank| < pi/2",
        ));
    }
    if !(g.is_finite() && g > 0.0) {
        return Err(conv_err(f, "g", g, "must be finite and positive"));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Track description (serde)
// ---------------------------------------------------------------------------------------------

/// Hand of a curve, seen in the direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Hand {
    /// Curving to the left: `kappa > 0`, the right rail is the outer (high) rail.
    Left,
    /// Curving to the right: `kappa < 0`, the left rail is the outer (high) rail.
    Right,
}

impl Hand {
    /// Sign of the curvature: `+1` for left, `-1` for right.
    pub fn curvature_sign(self) -> f64 {
        match self {
            Hand::Left => 1.0,
            Hand::Right => -1.0,
        }
    }
    /// The other hand.
    pub fn mirrored(self) -> Hand {
        match self {
            Hand::Left => Hand::Right,
            Hand::Right => Hand::Left,
        }
    }
}

/// Superelevation of a curve, as a magnitude towards the inside of the curve (positive raises
/// the outer rail; negative values describe adverse cant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Superelevation {
    /// Bank angle in rad.
    Angle(f64),
    /// Cant height difference (m) measured over a lateral distance (m), converted with
    /// [`bank_from_cant`].
    Cant {
        /// Height of the outer rail above the inner rail (m).
        height: f64,
        /// Lateral distance over which the height is measured (m), e.g. the distance between
        /// rail-head centres or nominal contact points.
        lateral_distance: f64,
    },
}

impl Default for Superelevation {
    fn default() -> Self {
        Superelevation::Angle(0.0)
    }
}

impl Superelevation {
    /// The bank angle magnitude in rad.
    pub fn angle(&self) -> Result<f64, ConversionError> {
        match *self {
            Superelevation::Angle(a) => {
                if a.is_finite() && a.abs() < std::f64::consts::FRAC_PI_2 {
                    Ok(a)
                } else {
                    Err(conv_err(
                        "Superelevation::angle",
                        "Angle",
                        a,
                        "must be finite with |angle| < pi/2",
                    ))
                }
            }
            Superelevation::Cant {
                height,
                lateral_distance,
            } => bank_from_cant(height, lateral_distance),
        }
    }
}

/// How a curve's radius is given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum CurveRadius {
    /// Radius in m.
    Radius(f64),
    /// Degree of curve in degrees, chord definition (eq. 2-1), see [`radius_from_degree_chord`].
    DegreeChord(f64),
    /// Degree of curve in degrees, arc definition, see [`radius_from_degree_arc`].
    DegreeArc(f64),
}

impl CurveRadius {
    /// The radius in m.
    pub fn radius(&self) -> Result<f64, ConversionError> {
        match *self {
            CurveRadius::Radius(r) => {
                if r.is_finite() && r > 0.0 {
                    Ok(r)
                } else {
                    Err(conv_err(
                        "CurveRadius::radius",
                        "Radius",
                        r,
                        "must be finite and positive",
                    ))
                }
            }
            CurveRadius::DegreeChord(d) => radius_from_degree_chord(d),
            CurveRadius::DegreeArc(d) => radius_from_degree_arc(d),
        }
    }
}

/// Shape of a transition spiral (see the module documentation for the exact formulas).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SpiralShape {
    /// Clothoid: curvature and bank linear in arc length (C0 at the ends).
    Linear,
    /// Two quadratic halves, C1 everywhere, zero slope at both ends.
    #[default]
    Smooth,
    /// One quadratic polynomial, tangent (zero slope) at the end with the smaller curvature
    /// magnitude (the tangent side) and meeting the other neighbour with a kink (slope `2 D / L`
    /// there). The literal reading of the report's "second order polynomial functions fitted
    /// between tangent and constant radius curve".
    Quadratic,
}

/// One section of track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Section {
    /// Straight, level track.
    Tangent {
        /// Length in m (> 0).
        length: f64,
    },
    /// Transition spiral between its neighbours.
    Spiral {
        /// Length in m (> 0).
        length: f64,
        /// Shape of the transition.
        #[serde(default)]
        shape: SpiralShape,
    },
    /// Constant-radius curve.
    Curve {
        /// Length in m (> 0).
        length: f64,
        /// Radius.
        radius: CurveRadius,
        /// Hand of the curve.
        hand: Hand,
        /// Superelevation towards the inside of the curve (default level).
        #[serde(default)]
        superelevation: Superelevation,
    },
}

impl Section {
    /// Length of the section in m.
    pub fn length(&self) -> f64 {
        match *self {
            Section::Tangent { length }
            | Section::Spiral { length, .. }
            | Section::Curve { length, .. } => length,
        }
    }
    fn kind(&self) -> &'static str {
        match self {
            Section::Tangent { .. } => "Tangent",
            Section::Spiral { .. } => "Spiral",
            Section::Curve { .. } => "Curve",
        }
    }
    /// The section's kind as results name it: `"tangent"`, `"spiral"` or `"curve"`.
    pub fn label(&self) -> &'static str {
        match self {
            Section::Tangent { .. } => "tangent",
            Section::Spiral { .. } => "spiral",
            Section::Curve { .. } => "curve",
        }
    }
}

/// The axis about which the track is banked.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum BankAxis {
    /// The track centre line (`bank_axis_y = 0`).
    #[default]
    CentreLine,
    /// The low rail, at lateral distance `half_distance` (m) from the centre line (the report's
    /// `a`, half the distance between the rails' contact points; its eq. A-7 has the term
    /// `a phi_SE''` from this choice). The low rail is the right one (`y = -a`) when
    /// `phi > 0` and the left one (`y = +a`) when `phi < 0`.
    LowRail {
        /// Half the lateral distance between the rails (m, > 0).
        half_distance: f64,
    },
}

/// One sine component of an irregularity: `amplitude sin(2 pi s / wavelength + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineComponent {
    /// Amplitude (m).
    pub amplitude: f64,
    /// Wavelength (m, > 0).
    pub wavelength: f64,
    /// Phase (rad).
    #[serde(default)]
    pub phase: f64,
}

/// An irregularity as a function of arc length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Irregularity {
    /// Sum of sines.
    Sines(Vec<SineComponent>),
    /// Table of values at strictly increasing arc lengths, interpolated by the cubic spline
    /// with zero slope at both ends (clamped): C2 inside the table, so the track travelled
    /// (design plus irregularity, [`crate::irregular_track`]) has continuous heading and
    /// curvature; its third derivative is piecewise constant. Outside the table the end values
    /// are held (value and slope continuous at the table ends, the second derivative jumps
    /// there).
    Table {
        /// Arc lengths (m), strictly increasing, at least two.
        s: Vec<f64>,
        /// Values (m), one per arc length.
        value: Vec<f64>,
    },
    /// A random irregularity of a given one-sided power spectral density: the sum of
    /// `components` sines (see [`Irregularity::to_sines`]) whose spatial frequencies are the
    /// geometric centres of equal log-width bands covering the wavelength band, with
    /// amplitudes `sqrt(2 S(f_k) df_k)` (so that the mean square over a long length is the
    /// integral of the PSD over the band) and phases drawn uniformly from `[0, 2 pi)` by the
    /// ChaCha8 generator seeded with `seed` (the same seed gives the same track).
    Spectrum {
        /// `(spatial frequency f (cycles/m), S(f) (m^2 per cycle/m))` pairs, frequency
        /// strictly increasing and positive, `S` positive; interpolated linearly in
        /// `log S` against `log f` (power-law segments). It must cover the band.
        psd: Vec<(f64, f64)>,
        /// Shortest and longest wavelength of the band (m), `0 < min < max`.
        wavelengths: (f64, f64),
        /// Number of sine components (1 to 100 000).
        components: usize,
        /// Seed of the random phases.
        seed: u64,
    },
}

/// Largest number of sine components of a [`Irregularity::Spectrum`].
pub const MAX_SPECTRUM_COMPONENTS: usize = 100_000;

/// `S(f)` of a tabulated PSD by log-log linear interpolation; `None` outside the table.
fn psd_at(psd: &[(f64, f64)], f: f64) -> Option<f64> {
    let (first, last) = (psd.first()?, psd.last()?);
    // the band edges are computed, so allow rounding at the table's ends
    let tol = 1e-12 * f;
    if f < first.0 - tol || f > last.0 + tol {
        return None;
    }
    let f = f.clamp(first.0, last.0);
    let i = psd.partition_point(|p| p.0 <= f).clamp(1, psd.len() - 1);
    let ((f0, s0), (f1, s1)) = (psd[i - 1], psd[i]);
    let x = (f / f0).ln() / (f1 / f0).ln();
    Some((s0.ln() + x * (s1 / s0).ln()).exp())
}

impl Irregularity {
    fn validate(&self, which: &'static str) -> Result<(), TrackError> {
        let bad = |field: String, reason: &str| TrackError::InvalidIrregularity {
            which,
            field,
            reason: reason.to_string(),
        };
        match self {
            Irregularity::Sines(c) => {
                for (i, k) in c.iter().enumerate() {
                    if !k.amplitude.is_finite() {
                        return Err(bad(format!("Sines[{i}].amplitude"), "must be finite"));
                    }
                    if !(k.wavelength.is_finite() && k.wavelength > 0.0) {
                        return Err(bad(
                            format!("Sines[{i}].wavelength"),
                            "must be finite and positive",
                        ));
                    }
                    if !k.phase.is_finite() {
                        return Err(bad(format!("Sines[{i}].phase"), "must be finite"));
                    }
                }
            }
            Irregularity::Spectrum {
                psd,
                wavelengths: (lmin, lmax),
                components,
                ..
            } => {
                if psd.len() < 2 {
                    return Err(bad("Spectrum.psd".into(), "needs at least two points"));
                }
                for (i, (f, v)) in psd.iter().enumerate() {
                    if !(f.is_finite() && *f > 0.0) {
                        return Err(bad(
                            format!("Spectrum.psd[{i}].0"),
                            "frequency must be finite and positive",
                        ));
                    }
                    if !(v.is_finite() && *v > 0.0) {
                        return Err(bad(
                            format!("Spectrum.psd[{i}].1"),
                            "PSD must be finite and positive (log-log interpolation)",
                        ));
                    }
                    if i > 0 && *f <= psd[i - 1].0 {
                        return Err(bad(
                            format!("Spectrum.psd[{i}].0"),
                            "frequencies must be strictly increasing",
                        ));
                    }
                }
                if !(lmin.is_finite() && lmax.is_finite() && *lmin > 0.0 && lmax > lmin) {
                    return Err(bad(
                        "Spectrum.wavelengths".into(),
                        "must be (min, max) with 0 < min < max",
                    ));
                }
                if psd_at(psd, 1.0 / lmax).is_none() || psd_at(psd, 1.0 / lmin).is_none() {
                    return Err(bad(
                        "Spectrum.psd".into(),
                        "must cover the band: from 1 / wavelengths.max to 1 / wavelengths.min \
                         (it is not extrapolated)",
                    ));
                }
                if *components == 0 || *components > MAX_SPECTRUM_COMPONENTS {
                    return Err(bad(
                        "Spectrum.components".into(),
                        "must be between 1 and 100000",
                    ));
                }
            }
            Irregularity::Table { s, value } => {
                if s.len() < 2 {
                    return Err(bad("Table.s".into(), "needs at least two points"));
                }
                if s.len() != value.len() {
                    return Err(bad(
                        "Table.value".into(),
                        "must have as many entries as `s`",
                    ));
                }
                for (i, w) in s.windows(2).enumerate() {
                    if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]) {
                        return Err(bad(
                            format!("Table.s[{}]", i + 1),
                            "must be finite and strictly increasing",
                        ));
                    }
                }
                if let Some(i) = value.iter().position(|v| !v.is_finite()) {
                    return Err(bad(format!("Table.value[{i}]"), "must be finite"));
                }
            }
        }
        Ok(())
    }

    /// The sine components of a [`Irregularity::Spectrum`] (of `Sines`, its own), `None` for
    /// a table. Assumes a validated irregularity.
    pub fn to_sines(&self) -> Option<Vec<SineComponent>> {
        use rand::{Rng, SeedableRng};
        match self {
            Irregularity::Sines(c) => Some(c.clone()),
            Irregularity::Table { .. } => None,
            Irregularity::Spectrum {
                psd,
                wavelengths: (lmin, lmax),
                components,
                seed,
            } => {
                let (f0, f1) = (1.0 / lmax, 1.0 / lmin);
                let n = *components;
                let ratio = (f1 / f0).powf(1.0 / n as f64);
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(*seed);
                Some(
                    (0..n)
                        .map(|k| {
                            let lo = f0 * ratio.powi(k as i32);
                            let hi = if k + 1 == n { f1 } else { lo * ratio };
                            let f = (lo * hi).sqrt();
                            let s = psd_at(psd, f).unwrap_or(0.0);
                            let phase: f64 = rng.random::<f64>() * std::f64::consts::TAU;
                            SineComponent {
                                amplitude: (2.0 * s * (hi - lo)).sqrt(),
                                wavelength: 1.0 / f,
                                phase,
                            }
                        })
                        .collect(),
                )
            }
        }
    }

    /// The irregularity prepared for evaluation (a table's spline solved once, a spectrum's
    /// sines drawn once).
    pub fn prepare(&self) -> IrregularityFn {
        match self {
            Irregularity::Sines(c) => IrregularityFn::Sines(c.clone()),
            Irregularity::Spectrum { .. } => {
                IrregularityFn::Sines(self.to_sines().unwrap_or_default())
            }
            Irregularity::Table { s, value } => IrregularityFn::Spline {
                m: clamped_spline_second_derivatives(s, value),
                s: s.clone(),
                v: value.clone(),
            },
        }
    }
}

/// An [`Irregularity`] ready for evaluation: its value and first three derivatives with
/// respect to arc length at any `s`.
#[derive(Debug, Clone, PartialEq)]
pub enum IrregularityFn {
    /// Sum of sines (analytic derivatives).
    Sines(Vec<SineComponent>),
    /// Clamped cubic spline through the table: knots `s`, values `v`, second derivatives `m`.
    Spline {
        /// Knots (m).
        s: Vec<f64>,
        /// Values at the knots (m).
        v: Vec<f64>,
        /// Second derivatives at the knots (1/m).
        m: Vec<f64>,
    },
}

impl IrregularityFn {
    /// Arc lengths where the second derivative jumps, with the jump (right minus left limit,
    /// 1/m): a table's two ends, where the spline's end curvature meets the held end value.
    /// Sines have none.
    pub fn second_derivative_jumps(&self) -> Vec<(f64, f64)> {
        match self {
            IrregularityFn::Sines(_) => Vec::new(),
            IrregularityFn::Spline { s, m, .. } => {
                let n = s.len();
                [(s[0], m[0]), (s[n - 1], -m[n - 1])]
                    .into_iter()
                    .filter(|(_, j)| *j != 0.0)
                    .collect()
            }
        }
    }

    /// `[value (m), d/ds (1), d2/ds2 (1/m), d3/ds3 (1/m^2)]` at `s`; finite for every finite
    /// `s`.
    pub fn eval(&self, s: f64) -> [f64; 4] {
        match self {
            IrregularityFn::Sines(c) => {
                let mut out = [0.0; 4];
                for k in c {
                    let w = std::f64::consts::TAU / k.wavelength;
                    let (sn, cs) = (w * s + k.phase).sin_cos();
                    out[0] += k.amplitude * sn;
                    out[1] += k.amplitude * w * cs;
                    out[2] -= k.amplitude * w * w * sn;
                    out[3] -= k.amplitude * w * w * w * cs;
                }
                out
            }
            IrregularityFn::Spline { s: xs, v, m } => {
                let n = xs.len();
                if s <= xs[0] {
                    return [v[0], 0.0, 0.0, 0.0];
                }
                if s >= xs[n - 1] {
                    return [v[n - 1], 0.0, 0.0, 0.0];
                }
                let i = xs.partition_point(|&x| x <= s) - 1;
                let h = xs[i + 1] - xs[i];
                let a = (xs[i + 1] - s) / h;
                let b = (s - xs[i]) / h;
                let (m0, m1) = (m[i], m[i + 1]);
                [
                    a * v[i]
                        + b * v[i + 1]
                        + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0,
                    (v[i + 1] - v[i]) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0
                        + (3.0 * b * b - 1.0) / 6.0 * h * m1,
                    a * m0 + b * m1,
                    (m1 - m0) / h,
                ]
            }
        }
    }
}

/// Second derivatives at the knots of the cubic spline through `(x, y)` with zero slope at both
/// ends (`x` strictly increasing, at least two points): the tridiagonal system of the spline's
/// C2 conditions with the clamped end rows, solved by the Thomas algorithm (diagonally
/// dominant, so no pivoting is needed).
fn clamped_spline_second_derivatives(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let (mut sub, mut diag, mut sup, mut rhs) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        if i > 0 {
            let h = x[i] - x[i - 1];
            sub[i] = h / 6.0;
            diag[i] += h / 3.0;
            rhs[i] -= (y[i] - y[i - 1]) / h;
        }
        if i + 1 < n {
            let h = x[i + 1] - x[i];
            sup[i] = h / 6.0;
            diag[i] += h / 3.0;
            rhs[i] += (y[i + 1] - y[i]) / h;
        }
    }
    for i in 1..n {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = rhs[n - 1] / diag[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (rhs[i] - sup[i] * m[i + 1]) / diag[i];
    }
    m
}

/// A complete, serde-deserialisable track description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackSpec {
    /// The sections in order of travel, starting at `s = 0`.
    pub sections: Vec<Section>,
    /// Axis about which the track banks (default: centre line).
    #[serde(default)]
    pub bank_axis: BankAxis,
    /// Lateral-alignment irregularity (m, positive to the left), if any.
    #[serde(default)]
    pub alignment: Option<Irregularity>,
    /// Cross-level irregularity (m, height of the left rail above the right rail, added to the
    /// designed cant), if any.
    #[serde(default)]
    pub cross_level: Option<Irregularity>,
    /// Gauge irregularity (m, widening positive), if any: each rail stands `gauge / 2` outward
    /// of its designed place (left rail to the left, right rail to the right), so the
    /// alignment stays the mean of the two rails. It moves the rails, not the path: the
    /// wheel/rail contact element takes it as the rest position of each rail's lateral
    /// spring ([`crate::wheel_rail_contact::WheelRailParams::gauge`]).
    #[serde(default)]
    pub gauge: Option<Irregularity>,
}

// ---------------------------------------------------------------------------------------------
// Track
// ---------------------------------------------------------------------------------------------

/// A polynomial piece: `kappa(u) = k[0] + k[1] u + k[2] u^2`, `phi(u) = b[0] + b[1] u + b[2] u^2`
/// for `u = s - s0` in `[0, len)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    s0: f64,
    len: f64,
    k: [f64; 3],
    b: [f64; 3],
    theta0: f64,
    h0: f64,
}

#[inline]
fn poly(c: &[f64; 3], u: f64) -> f64 {
    c[0] + u * (c[1] + u * c[2])
}
#[inline]
fn poly_d(c: &[f64; 3], u: f64) -> f64 {
    c[1] + 2.0 * c[2] * u
}
/// `int_0^u poly`.
#[inline]
fn poly_int(c: &[f64; 3], u: f64) -> f64 {
    u * (c[0] + u * (c[1] / 2.0 + u * c[2] / 3.0))
}
/// `int_0^u int_0^v poly dv' dv`.
#[inline]
fn poly_int2(c: &[f64; 3], u: f64) -> f64 {
    u * u * (c[0] / 2.0 + u * (c[1] / 6.0 + u * c[2] / 12.0))
}

/// Local evaluation state: which region `s` falls in.
enum Locus<'a> {
    /// Before `s = 0` (`u = s < 0`): constant start values.
    Before(f64),
    /// Inside a piece at local `u`.
    In(&'a Piece, f64),
    /// After the end (`u = s - length >= 0`): constant end values.
    After(f64),
}

/// Track geometry built from a [`TrackSpec`]; implements [`Path`].
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    spec: TrackSpec,
    pieces: Vec<Piece>,
    /// Arc length at the end of each section.
    section_ends: Vec<f64>,
    length: f64,
    k_start: f64,
    b_start: f64,
    k_end: f64,
    b_end: f64,
    theta_end: f64,
    h_end: f64,
    /// Sorted arc lengths where derivatives of curvature or bank (or the bank axis) jump.
    breaks: Vec<f64>,
    alignment_fn: Option<IrregularityFn>,
    cross_level_fn: Option<IrregularityFn>,
    gauge_fn: Option<IrregularityFn>,
}

fn section_err(
    index: usize,
    sec: &Section,
    field: &'static str,
    reason: impl Into<String>,
) -> TrackError {
    TrackError::InvalidSection {
        index,
        kind: sec.kind(),
        field,
        reason: reason.into(),
    }
}

impl Track {
    /// Build and validate a track.
    pub fn new(spec: TrackSpec) -> Result<Track, TrackError> {
        if spec.sections.is_empty() {
            return Err(TrackError::Empty);
        }
        if let BankAxis::LowRail { half_distance } = spec.bank_axis {
            if !(half_distance.is_finite() && half_distance > 0.0) {
                return Err(TrackError::InvalidBankAxis {
                    reason: format!(
                        "LowRail.half_distance = {half_distance} must be finite and positive"
                    ),
                });
            }
        }
        if let Some(a) = &spec.alignment {
            a.validate("alignment")?;
        }
        if let Some(c) = &spec.cross_level {
            c.validate("cross_level")?;
        }
        if let Some(g) = &spec.gauge {
            g.validate("gauge")?;
        }
        // End states (kappa, phi) of each non-spiral section.
        let n = spec.sections.len();
        let mut states: Vec<Option<(f64, f64)>> = Vec::with_capacity(n);
        for (i, sec) in spec.sections.iter().enumerate() {
            let len = sec.length();
            if !(len.is_finite() && len > 0.0) {
                return Err(section_err(
                    i,
                    sec,
                    "length",
                    format!("{len} must be finite and positive"),
                ));
            }
            states.push(match *sec {
                Section::Tangent { .. } => Some((0.0, 0.0)),
                Section::Spiral { .. } => {
                    if i > 0 && matches!(spec.sections[i - 1], Section::Spiral { .. }) {
                        return Err(TrackError::AdjacentSpirals {
                            first: i - 1,
                            second: i,
                        });
                    }
                    None
                }
                Section::Curve {
                    radius,
                    hand,
                    superelevation,
                    ..
                } => {
                    let r = radius
                        .radius()
                        .map_err(|e| section_err(i, sec, "radius", e.to_string()))?;
                    let phi = superelevation
                        .angle()
                        .map_err(|e| section_err(i, sec, "superelevation", e.to_string()))?;
                    let sign = hand.curvature_sign();
                    // Outer rail raised: right-hand curve (sign -1) raises the left side (phi > 0).
                    Some((sign / r, -sign * phi))
                }
            });
        }
        for i in 1..n {
            if let (Some((_, from)), Some((_, to))) = (states[i - 1], states[i]) {
                if from != to {
                    return Err(TrackError::BankStep {
                        first: i - 1,
                        second: i,
                        from,
                        to,
                    });
                }
            }
        }
        let mut pieces = Vec::with_capacity(n + 4);
        let mut section_ends = Vec::with_capacity(n);
        let mut s = 0.0;
        for (i, sec) in spec.sections.iter().enumerate() {
            let len = sec.length();
            match (*sec, states[i]) {
                (Section::Spiral { shape, .. }, _) => {
                    let (k0, b0) = if i > 0 {
                        states[i - 1].unwrap_or((0.0, 0.0))
                    } else {
                        (0.0, 0.0)
                    };
                    let (k1, b1) = if i + 1 < n {
                        states[i + 1].unwrap_or((0.0, 0.0))
                    } else {
                        (0.0, 0.0)
                    };
                    match shape {
                        SpiralShape::Linear => pieces.push(Piece {
                            s0: s,
                            len,
                            k: [k0, (k1 - k0) / len, 0.0],
                            b: [b0, (b1 - b0) / len, 0.0],
                            theta0: 0.0,
                            h0: 0.0,
                        }),
                        SpiralShape::Quadratic => {
                            let l2 = len * len;
                            let (dk, db) = (k1 - k0, b1 - b0);
                            if k0.abs() <= k1.abs() {
                                // tangent side first: q = q0 + D x^2
                                pieces.push(Piece {
                                    s0: s,
                                    len,
                                    k: [k0, 0.0, dk / l2],
                                    b: [b0, 0.0, db / l2],
                                    theta0: 0.0,
                                    h0: 0.0,
                                });
                            } else {
                                // tangent side last: q = q1 - D (1 - x)^2
                                pieces.push(Piece {
                                    s0: s,
                                    len,
                                    k: [k0, 2.0 * dk / len, -dk / l2],
                                    b: [b0, 2.0 * db / len, -db / l2],
                                    theta0: 0.0,
                                    h0: 0.0,
                                });
                            }
                        }
                        SpiralShape::Smooth => {
                            let l2 = len * len;
                            let (dk, db) = (k1 - k0, b1 - b0);
                            pieces.push(Piece {
                                s0: s,
                                len: 0.5 * len,
                                k: [k0, 0.0, 2.0 * dk / l2],
                                b: [b0, 0.0, 2.0 * db / l2],
                                theta0: 0.0,
                                h0: 0.0,
                            });
                            pieces.push(Piece {
                                s0: s + 0.5 * len,
                                len: 0.5 * len,
                                k: [0.5 * (k0 + k1), 2.0 * dk / len, -2.0 * dk / l2],
                                b: [0.5 * (b0 + b1), 2.0 * db / len, -2.0 * db / l2],
                                theta0: 0.0,
                                h0: 0.0,
                            });
                        }
                    }
                }
                (_, Some((k, b))) => pieces.push(Piece {
                    s0: s,
                    len,
                    k: [k, 0.0, 0.0],
                    b: [b, 0.0, 0.0],
                    theta0: 0.0,
                    h0: 0.0,
                }),
                (_, None) => unreachable!("only spirals have no fixed state"),
            }
            s += len;
            section_ends.push(s);
        }
        // Accumulate heading and its integral.
        let (mut th, mut h) = (0.0, 0.0);
        for p in pieces.iter_mut() {
            p.theta0 = th;
            p.h0 = h;
            h += th * p.len + poly_int2(&p.k, p.len);
            th += poly_int(&p.k, p.len);
        }
        let first = pieces[0];
        let last = *pieces.last().expect("non-empty");
        let length = s;
        let mut breaks: Vec<f64> = pieces.iter().map(|p| p.s0).collect();
        breaks.push(length);
        if let BankAxis::LowRail { .. } = spec.bank_axis {
            for p in &pieces {
                for u in quadratic_roots_in(&p.b, p.len) {
                    breaks.push(p.s0 + u);
                }
            }
        }
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        Ok(Track {
            k_start: first.k[0],
            b_start: first.b[0],
            k_end: poly(&last.k, last.len),
            b_end: poly(&last.b, last.len),
            theta_end: th,
            h_end: h,
            alignment_fn: spec.alignment.as_ref().map(Irregularity::prepare),
            cross_level_fn: spec.cross_level.as_ref().map(Irregularity::prepare),
            gauge_fn: spec.gauge.as_ref().map(Irregularity::prepare),
            spec,
            pieces,
            section_ends,
            length,
            breaks,
        })
    }

    /// Parse a track from RON text; `source_name` labels errors (e.g. the file name).
    pub fn from_ron_str(text: &str, source_name: &str) -> Result<Track, TrackError> {
        let spec: TrackSpec = ron::from_str(text).map_err(|e| TrackError::Parse {
            source_name: source_name.to_string(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })?;
        Track::new(spec)
    }

    /// Read and parse a track from a RON file.
    pub fn from_ron_file(path: &std::path::Path) -> Result<Track, TrackError> {
        let name = path.display().to_string();
        let text = crate::text::read_to_string(path).map_err(|e| TrackError::Io {
            source_name: name.clone(),
            message: e.to_string(),
        })?;
        Track::from_ron_str(&text, &name)
    }

    /// The description this track was built from.
    pub fn spec(&self) -> &TrackSpec {
        &self.spec
    }

    /// Total length of the described sections (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Arc length at the end of each section (m), in order.
    pub fn section_ends(&self) -> &[f64] {
        &self.section_ends
    }

    /// The same track with every curve's hand reversed (a mirror image about the vertical
    /// plane through the initial tangent): curvature, bank, heading, alignment and cross-level
    /// change sign; the gauge, the same for either hand, does not.
    pub fn mirrored(&self) -> Track {
        let mut spec = self.spec.clone();
        for sec in spec.sections.iter_mut() {
            if let Section::Curve { hand, .. } = sec {
                *hand = hand.mirrored();
            }
        }
        let neg = |irr: &mut Option<Irregularity>| {
            if let Some(i) = irr {
                match i {
                    Irregularity::Sines(c) => c.iter_mut().for_each(|k| k.amplitude = -k.amplitude),
                    Irregularity::Table { value, .. } => value.iter_mut().for_each(|v| *v = -*v),
                    Irregularity::Spectrum { .. } => {
                        let mut c = i.to_sines().unwrap_or_default();
                        c.iter_mut().for_each(|k| k.amplitude = -k.amplitude);
                        *i = Irregularity::Sines(c);
                    }
                }
            }
        };
        neg(&mut spec.alignment);
        neg(&mut spec.cross_level);
        Track::new(spec).expect("mirror of a valid track is valid")
    }

    #[inline]
    /// [`Path::bank_axis_y`] from the bank angle `phi` and its derivative `d` at the station.
    fn bank_axis_from(&self, phi: f64, d: f64) -> f64 {
        match self.spec.bank_axis {
            BankAxis::CentreLine => 0.0,
            BankAxis::LowRail { half_distance } => {
                let sgn = if phi > 0.0 {
                    1.0
                } else if phi < 0.0 {
                    -1.0
                } else if d > 0.0 {
                    1.0
                } else if d < 0.0 {
                    -1.0
                } else {
                    0.0
                };
                -half_distance * sgn
            }
        }
    }

    fn locate(&self, s: f64) -> Locus<'_> {
        if s < 0.0 {
            return Locus::Before(s);
        }
        if s >= self.length {
            return Locus::After(s - self.length);
        }
        let i = self.pieces.partition_point(|p| p.s0 <= s).saturating_sub(1);
        let p = &self.pieces[i];
        Locus::In(p, s - p.s0)
    }

    /// Lateral-alignment irregularity at `s` (m, positive to the left); zero without one.
    pub fn alignment(&self, s: f64) -> f64 {
        self.alignment_derivatives(s)[0]
    }

    /// `d alignment / ds` at `s`.
    pub fn alignment_ds(&self, s: f64) -> f64 {
        self.alignment_derivatives(s)[1]
    }

    /// Alignment irregularity and its first three derivatives at `s` (see
    /// [`IrregularityFn::eval`]); zeros without one.
    pub fn alignment_derivatives(&self, s: f64) -> [f64; 4] {
        self.alignment_fn.as_ref().map_or([0.0; 4], |f| f.eval(s))
    }

    /// Cross-level irregularity at `s` (m, left rail above right rail); zero without one.
    pub fn cross_level(&self, s: f64) -> f64 {
        self.cross_level_derivatives(s)[0]
    }

    /// `d cross_level / ds` at `s`.
    pub fn cross_level_ds(&self, s: f64) -> f64 {
        self.cross_level_derivatives(s)[1]
    }

    /// Cross-level irregularity and its first three derivatives at `s`; zeros without one.
    pub fn cross_level_derivatives(&self, s: f64) -> [f64; 4] {
        self.cross_level_fn.as_ref().map_or([0.0; 4], |f| f.eval(s))
    }

    /// Gauge irregularity at `s` (m, widening positive); zero without one.
    pub fn gauge(&self, s: f64) -> f64 {
        self.gauge_derivatives(s)[0]
    }

    /// Gauge irregularity and its first three derivatives at `s`; zeros without one.
    pub fn gauge_derivatives(&self, s: f64) -> [f64; 4] {
        self.gauge_fn.as_ref().map_or([0.0; 4], |f| f.eval(s))
    }

    /// Whether the track has a gauge irregularity.
    pub fn has_gauge_irregularity(&self) -> bool {
        self.gauge_fn.is_some()
    }

    /// Arc lengths where the alignment's second derivative jumps, with the jump (see
    /// [`IrregularityFn::second_derivative_jumps`]); empty without an alignment.
    pub fn alignment_second_derivative_jumps(&self) -> Vec<(f64, f64)> {
        self.alignment_fn
            .as_ref()
            .map(IrregularityFn::second_derivative_jumps)
            .unwrap_or_default()
    }

    /// Whether the track has an alignment or cross-level irregularity (those that move the
    /// path; a gauge irregularity moves the rails only, see [`Track::has_gauge_irregularity`]).
    pub fn has_irregularities(&self) -> bool {
        self.alignment_fn.is_some() || self.cross_level_fn.is_some()
    }

    /// Every breakpoint of the geometry (section ends, smooth-spiral midpoints, the track start,
    /// and for a low-rail bank axis the points where the bank changes sign), sorted.
    pub fn all_breakpoints(&self) -> &[f64] {
        &self.breaks
    }

    /// Times in `(0, t_end]` at which any of the vehicle stations reaches a breakpoint, sorted
    /// and without duplicates. Station `j` is at arc length
    /// `s_at_t0 + station_offsets[j] + speed.distance(t)` (offsets positive forward). Times are
    /// those of [`SpeedProfile::time_at_distance`] (the first time the distance is reached).
    pub fn breakpoint_times(
        &self,
        s_at_t0: f64,
        station_offsets: &[f64],
        speed: &SpeedProfile,
        t_end: f64,
    ) -> Vec<f64> {
        let mut out = Vec::new();
        for &x in station_offsets {
            for &b in &self.breaks {
                let d = b - s_at_t0 - x;
                if d <= 0.0 || d.is_nan() {
                    continue;
                }
                if let Some(t) = speed.time_at_distance(d) {
                    if t.is_finite() && t > 0.0 && t <= t_end {
                        out.push(t);
                    }
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1.0));
        out
    }
}

/// Roots of `c0 + c1 u + c2 u^2` strictly inside `(0, len)` where the polynomial changes sign.
fn quadratic_roots_in(c: &[f64; 3], len: f64) -> Vec<f64> {
    let mut r = Vec::new();
    let [c0, c1, c2] = *c;
    let mut push = |u: f64| {
        if u.is_finite() && u > 0.0 && u < len {
            r.push(u);
        }
    };
    if c2 == 0.0 {
        if c1 != 0.0 {
            push(-c0 / c1);
        }
    } else {
        let disc = c1 * c1 - 4.0 * c2 * c0;
        if disc > 0.0 {
            // Numerically stable form.
            let q = -0.5 * (c1 + c1.signum() * disc.sqrt());
            if q != 0.0 {
                push(q / c2);
                push(c0 / q);
            } else {
                push(0.0);
            }
        }
    }
    r
}

impl Path for Track {
    fn heading(&self, s: f64) -> f64 {
        match self.locate(s) {
            Locus::Before(u) => self.k_start * u,
            Locus::In(p, u) => p.theta0 + poly_int(&p.k, u),
            Locus::After(u) => self.theta_end + self.k_end * u,
        }
    }
    fn heading_integral(&self, s: f64) -> f64 {
        match self.locate(s) {
            Locus::Before(u) => 0.5 * self.k_start * u * u,
            Locus::In(p, u) => p.h0 + p.theta0 * u + poly_int2(&p.k, u),
            Locus::After(u) => self.h_end + self.theta_end * u + 0.5 * self.k_end * u * u,
        }
    }
    fn curvature(&self, s: f64) -> f64 {
        match self.locate(s) {
            Locus::Before(_) => self.k_start,
            Locus::In(p, u) => poly(&p.k, u),
            Locus::After(_) => self.k_end,
        }
    }
    fn curvature_ds(&self, s: f64) -> f64 {
        match self.locate(s) {
            Locus::In(p, u) => poly_d(&p.k, u),
            _ => 0.0,
        }
    }
    fn bank(&self, s: f64) -> f64 {
        match self.locate(s) {
            Locus::Before(_) => self.b_start,
            Locus::In(p, u) => poly(&p.b, u),
            Locus::After(_) => self.b_end,
        }
    }
    fn bank_ds(&self, s: f64) -> f64 {
        match self.locate(s) {
            Locus::In(p, u) => poly_d(&p.b, u),
            _ => 0.0,
        }
    }
    fn bank_ds2(&self, s: f64) -> f64 {
        match self.locate(s) {
            Locus::In(p, _) => 2.0 * p.b[2],
            _ => 0.0,
        }
    }
    /// Centre line: 0. Low rail: `-a` when `phi > 0` (right rail low), `+a` when `phi < 0`;
    /// where `phi = 0` exactly, the side given by the sign of `phi'` (the rail that is about to
    /// become the low one, so the value is right-continuous in `s`), and 0 on level track.
    fn bank_axis_y(&self, s: f64) -> f64 {
        match self.spec.bank_axis {
            BankAxis::CentreLine => 0.0,
            BankAxis::LowRail { .. } => self.bank_axis_from(self.bank(s), self.bank_ds(s)),
        }
    }
    /// The same values as the single-quantity methods, from one piece search.
    fn point(&self, s: f64) -> PathPoint {
        let mut pt = match self.locate(s) {
            Locus::Before(u) => PathPoint {
                theta: self.k_start * u,
                theta_int: 0.5 * self.k_start * u * u,
                kappa: self.k_start,
                kappa_ds: 0.0,
                bank: self.b_start,
                bank_ds: 0.0,
                bank_ds2: 0.0,
                bank_axis_y: 0.0,
            },
            Locus::In(p, u) => PathPoint {
                theta: p.theta0 + poly_int(&p.k, u),
                theta_int: p.h0 + p.theta0 * u + poly_int2(&p.k, u),
                kappa: poly(&p.k, u),
                kappa_ds: poly_d(&p.k, u),
                bank: poly(&p.b, u),
                bank_ds: poly_d(&p.b, u),
                bank_ds2: 2.0 * p.b[2],
                bank_axis_y: 0.0,
            },
            Locus::After(u) => PathPoint {
                theta: self.theta_end + self.k_end * u,
                theta_int: self.h_end + self.theta_end * u + 0.5 * self.k_end * u * u,
                kappa: self.k_end,
                kappa_ds: 0.0,
                bank: self.b_end,
                bank_ds: 0.0,
                bank_ds2: 0.0,
                bank_axis_y: 0.0,
            },
        };
        pt.bank_axis_y = self.bank_axis_from(pt.bank, pt.bank_ds);
        pt
    }
    /// Right minus left limit of curvature and bank slope at `s`, from the polynomial pieces
    /// on either side evaluated exactly at `s`. Differences below `1e-9` of the values'
    /// magnitude are rounding between two pieces that join smoothly (the smooth spiral's
    /// midpoint) and are returned as zero.
    fn rate_jump(&self, s: f64) -> RateJump {
        let eps = 1e-9 * (1.0 + s.abs());
        let side = |probe: f64| -> (f64, f64) {
            match self.locate(probe) {
                Locus::Before(_) => (self.k_start, 0.0),
                Locus::In(p, _) => {
                    let u = s - p.s0;
                    (poly(&p.k, u), poly_d(&p.b, u))
                }
                Locus::After(_) => (self.k_end, 0.0),
            }
        };
        let (k_l, b_l) = side(s - eps);
        let (k_r, b_r) = side(s + eps);
        let jump = |l: f64, r: f64| {
            let d = r - l;
            if d.abs() <= 1e-9 * (l.abs() + r.abs()) {
                0.0
            } else {
                d
            }
        };
        RateJump {
            kappa: jump(k_l, k_r),
            bank_ds: jump(b_l, b_r),
        }
    }
    fn breakpoints(&self, s0: f64, s1: f64) -> Vec<f64> {
        let lo = self.breaks.partition_point(|&b| b <= s0);
        let hi = self.breaks.partition_point(|&b| b <= s1);
        self.breaks[lo..hi].to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`Path::point`] (one piece search) returns exactly the single-quantity methods' values
    /// before, inside every kind of section (tangent, both spirals, curves of either hand, a
    /// bank sign change) and after the track, banked about the centre line and the low rail.
    #[test]
    fn point_equals_single_methods() {
        let curve = |length, radius, hand, bank| Section::Curve {
            length,
            radius: CurveRadius::Radius(radius),
            hand,
            superelevation: Superelevation::Angle(bank),
        };
        for axis in [
            BankAxis::CentreLine,
            BankAxis::LowRail {
                half_distance: 0.75,
            },
        ] {
            let t = Track::new(TrackSpec {
                sections: vec![
                    Section::Tangent { length: 30.0 },
                    Section::Spiral {
                        length: 45.72,
                        shape: SpiralShape::Smooth,
                    },
                    curve(60.0, 174.87, Hand::Left, 0.108),
                    Section::Spiral {
                        length: 40.0,
                        shape: SpiralShape::Linear,
                    },
                    curve(50.0, 300.0, Hand::Right, 0.05),
                ],
                bank_axis: axis,
                alignment: None,
                cross_level: None,
                gauge: None,
            })
            .unwrap();
            let mut s = -20.0;
            while s < t.length() + 20.0 {
                let p = t.point(s);
                assert_eq!(p.theta, t.heading(s), "s = {s}");
                assert_eq!(p.theta_int, t.heading_integral(s), "s = {s}");
                assert_eq!(p.kappa, t.curvature(s), "s = {s}");
                assert_eq!(p.kappa_ds, t.curvature_ds(s), "s = {s}");
                assert_eq!(p.bank, t.bank(s), "s = {s}");
                assert_eq!(p.bank_ds, t.bank_ds(s), "s = {s}");
                assert_eq!(p.bank_ds2, t.bank_ds2(s), "s = {s}");
                assert_eq!(p.bank_axis_y, t.bank_axis_y(s), "s = {s}");
                s += 0.37;
            }
        }
    }
}
