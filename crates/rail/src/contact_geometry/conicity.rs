//! The equivalent conicity as a function of the amplitude of a sinusoidal lateral motion of
//! the wheelset (EN 15302), and the rolling-radius difference ratio `Δr / (2y)`.
//!
//! **Method.** EN 15302:2008+A1:2010, Annex C ("linear regression of the Δr-function"): for an
//! amplitude ŷ the rolling-radius difference of the rigid contact, `Δr(y) = r_left − r_right`,
//! is sampled along one period of the motion `y = ŷ sin θ` at [`CONICITY_SAMPLES`] points
//! uniform in θ (the time a sinusoidal motion spends at each shift is its weight) and fitted by
//! least squares with `Δr = 2 tanγe · y + c`. For a symmetric pair `c = 0` and the slope is
//! the first Fourier coefficient of `Δr(ŷ sin θ)`, i.e. the harmonic linearisation
//! `tanγe = (1 / (2π ŷ)) ∫ Δr(ŷ sin θ) sin θ dθ`. The same computation gives
//! [`super::Conicity`] at the spec's single amplitude.
//!
//! The amplitudes run from [`FIRST_AMPLITUDE`] in steps of [`AMPLITUDE_STEP`] up to the
//! flange: the smaller flange clearance of a two-point pair (a motion that reaches it meets
//! the flange, and EN 15302 stops there), or for a single-point pair the spec's shift range
//! (a motion larger than that is outside the computed geometry).

use serde::{Deserialize, Serialize};

use super::solver::{Pair, Region};
use super::spec::GeometrySpec;
use super::table::{build_pair, geom_err, GeometryTable};
use super::GeometryError;

/// Number of samples over one period of the sinusoidal motion.
pub const CONICITY_SAMPLES: usize = 128;
/// Smallest amplitude of the conicity function (m): 0.5 mm.
pub const FIRST_AMPLITUDE: f64 = 0.5e-3;
/// Step of the amplitudes of the conicity function (m): 0.5 mm.
pub const AMPLITUDE_STEP: f64 = 0.5e-3;

/// One amplitude of the conicity function (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConicityPoint {
    /// Amplitude ŷ (m).
    pub amplitude: f64,
    /// Equivalent conicity tan γe (EN 15302 regression over the sinusoidal motion).
    pub equivalent: f64,
    /// Intercept of the regression (m): the Δr offset of an asymmetric pair.
    pub intercept: f64,
    /// Rolling-radius difference ratio `Δr(ŷ) / (2ŷ)` at the shift ŷ towards the left rail
    /// (the secant conicity of the static shift, no averaging).
    pub delta_r_ratio: f64,
}

/// Where the amplitudes of a [`ConicityFunction`] end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AmplitudeLimit {
    /// The smaller flange clearance of a two-point pair.
    FlangeClearance,
    /// The spec's shift range (a single-point pair).
    ShiftRange,
}

/// The equivalent conicity against amplitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConicityFunction {
    /// Points in increasing amplitude.
    pub points: Vec<ConicityPoint>,
    /// Largest admissible amplitude (m).
    pub limit: f64,
    /// What sets `limit`.
    pub limit_kind: AmplitudeLimit,
    /// The method, in words.
    pub method: String,
}

/// Equivalent conicity at amplitude `amp` (m): `(tanγe, intercept)`. `phi_at(y)` gives a
/// starting roll for the contact solve at shift `y`.
pub(super) fn regression(
    pair: &Pair,
    spec: &GeometrySpec,
    amp: f64,
    phi_at: &dyn Fn(f64) -> f64,
) -> Result<(f64, f64), GeometryError> {
    let n = CONICITY_SAMPLES;
    let mut xs = Vec::with_capacity(n);
    let mut ds = Vec::with_capacity(n);
    for k in 0..n {
        let th = 2.0 * std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
        let y = amp * th.sin();
        let s = pair
            .solve(y, Region::ALL, Region::ALL, phi_at(y))
            .map_err(|e| geom_err(spec, e))?;
        xs.push(y);
        ds.push(s.left.contact.r - s.right.contact.r);
    }
    let xm = xs.iter().sum::<f64>() / n as f64;
    let dm = ds.iter().sum::<f64>() / n as f64;
    let sxx: f64 = xs.iter().map(|x| (x - xm) * (x - xm)).sum();
    let sxd: f64 = xs.iter().zip(&ds).map(|(x, d)| (x - xm) * (d - dm)).sum();
    let slope = sxd / sxx;
    if !(slope.is_finite() && dm.is_finite()) {
        return Err(GeometryError::InvalidSpec {
            path: spec.path.clone(),
            field: "conicity_amplitude".into(),
            message: format!(
                "the regression of the rolling-radius difference over +-{amp} m is not finite \
                (slope {slope}): the amplitude is too small for the profiles"
            ),
        });
    }
    Ok((slope / 2.0, dm - slope * xm))
}

/// The method description used in [`ConicityFunction::method`] and [`super::Conicity`].
pub(super) fn method_text() -> String {
    format!(
        "EN 15302 (2008+A1:2010, Annex C) linear regression of the rolling-radius difference: \
         least-squares line Δr = 2·tanγe·y + c fitted to Δr(y) of the rigid contact at \
         {CONICITY_SAMPLES} points y_k = ŷ·sin(θ_k), θ_k uniform over a period (the \
         sinusoidal-motion weighting; for a symmetric pair identical to harmonic linearisation)"
    )
}

/// Computes the equivalent conicity against amplitude for the pair of `spec`, whose table is
/// `table` (used for its tape radii, flange clearances and as the starting roll of each
/// solve). Amplitudes `FIRST_AMPLITUDE + k · AMPLITUDE_STEP` up to the limit (see the module
/// documentation); an empty function when the limit is below the first amplitude.
pub fn conicity_function(
    spec: &GeometrySpec,
    table: &GeometryTable,
) -> Result<ConicityFunction, GeometryError> {
    let pair = build_pair(spec, table.tape_radius[0], table.tape_radius[1])?;
    let clearance = match (table.flange_clearance_left, table.flange_clearance_right) {
        (Some(l), Some(r)) => Some(l.min(r)),
        (Some(v), None) | (None, Some(v)) => Some(v),
        (None, None) => None,
    };
    let range = table
        .rows
        .first()
        .zip(table.rows.last())
        .map_or(0.0, |(a, b)| (-a.shift).min(b.shift));
    let (limit, limit_kind) = match clearance {
        Some(c) if c <= range => (c, AmplitudeLimit::FlangeClearance),
        _ => (range, AmplitudeLimit::ShiftRange),
    };
    let phi_at = |y: f64| table.row_near(y).roll;
    let mut points = Vec::new();
    let mut k = 0usize;
    loop {
        let amp = FIRST_AMPLITUDE + k as f64 * AMPLITUDE_STEP;
        // a motion that reaches the flange clearance is in two-point contact there: stop
        // short of it (1 nm guards against the rounding of the grid)
        if amp > limit - 1e-9 {
            break;
        }
        let (equivalent, intercept) = regression(&pair, spec, amp, &phi_at)?;
        let s = pair
            .solve(amp, Region::ALL, Region::ALL, phi_at(amp))
            .map_err(|e| geom_err(spec, e))?;
        points.push(ConicityPoint {
            amplitude: amp,
            equivalent,
            intercept,
            delta_r_ratio: (s.left.contact.r - s.right.contact.r) / (2.0 * amp),
        });
        k += 1;
    }
    Ok(ConicityFunction {
        points,
        limit,
        limit_kind,
        method: method_text(),
    })
}

impl ConicityFunction {
    /// Writes `conicity.csv`: `amplitude, tan_gamma_e, intercept, delta_r_over_2y`, lengths in
    /// `unit`.
    pub fn write_csv(
        &self,
        path: impl AsRef<std::path::Path>,
        unit: crate::profile::LengthUnit,
    ) -> Result<(), GeometryError> {
        let path = path.as_ref();
        let io = |e: csv::Error| GeometryError::Csv {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let mut w = csv::Writer::from_path(path).map_err(io)?;
        w.write_record(CONICITY_CSV_COLUMNS).map_err(io)?;
        for p in &self.points {
            w.write_record([
                format!("{:.10}", unit.from_si(p.amplitude)),
                format!("{:.8}", p.equivalent),
                format!("{:.10}", unit.from_si(p.intercept)),
                format!("{:.8}", p.delta_r_ratio),
            ])
            .map_err(io)?;
        }
        w.flush().map_err(|error| GeometryError::Io {
            path: path.to_path_buf(),
            error,
        })
    }
}

/// Column names of `conicity.csv`.
pub const CONICITY_CSV_COLUMNS: [&str; 4] =
    ["amplitude", "tan_gamma_e", "intercept", "delta_r_over_2y"];
