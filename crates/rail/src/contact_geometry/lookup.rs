//! Fast contact-geometry look-ups for the vehicle model ([`ContactTables`]), built from a
//! computed [`GeometryTable`] or from user-supplied tabulated functions ([`ContactFunctions`]).
//!
//! Every quantity is a function of the **net excursion** `e = y_wheelset − y_rail` of the wheel's
//! own rail (m, positive to the left, i.e. towards the left wheel's flange), stored on a uniform
//! grid and interpolated by cubic Hermite polynomials (see [`super::interp`]): O(1), no
//! allocation. A look-up outside a table's range returns [`LookupError::OutOfRange`]; nothing is
//! clamped, and the only extrapolation is the one-step extension of a flange branch that ends at
//! its flange clearance ([`ContactTables::from_geometry`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::interp::{hermite_eval, pchip_slopes, spline_slopes, UniformHermite};
use super::solver::Side;
use super::table::{Branch, GeometryTable};
use super::{ContactMode, GeometryError};
use crate::profile::LengthUnit;

/// Geometry of one contact point at an excursion (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointGeometry {
    /// Rolling radius (m).
    pub r: f64,
    /// Contact angle (rad) between the contact plane and the axle, positive where the radius
    /// grows towards the flange (report convention: the contact plane makes `delta + roll` with
    /// the track plane on the left wheel and `delta − roll` on the right).
    pub delta: f64,
    /// Lateral position of the contact point relative to the wheelset centre (m, track frame,
    /// positive left).
    pub y: f64,
    /// Vertical position of the contact point relative to the wheelset centre (m, track frame,
    /// up; about −r).
    pub z: f64,
    /// d r / d e.
    pub dr_de: f64,
    /// d delta / d e (rad/m).
    pub ddelta_de: f64,
}

/// A scalar and its slope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueSlope {
    /// Value.
    pub value: f64,
    /// d value / d e.
    pub d_de: f64,
}

/// A failed look-up (recoverable).
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum LookupError {
    /// The excursion is outside the table's range.
    #[error("{table}: excursion {e} m outside the table range [{min}, {max}] m")]
    OutOfRange {
        /// Which table.
        table: &'static str,
        /// Requested excursion (m).
        e: f64,
        /// Range (m).
        min: f64,
        /// Range (m).
        max: f64,
    },
    /// The excursion is NaN or infinite.
    #[error("{table}: excursion is not a finite number")]
    NotFinite {
        /// Which table.
        table: &'static str,
    },
    /// The mode asked for does not exist (single-point profile has no flange mode).
    #[error("no {mode:?} mode: the profile pair has single-point contact on that wheel")]
    NoSuchMode {
        /// Mode asked for.
        mode: ContactMode,
    },
}

/// Tables of one mode: each wheel's point `[r, delta, y, z]` and the wheelset `[roll, z]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModeTables {
    left: UniformHermite<4>,
    right: UniformHermite<4>,
    wheelset: UniformHermite<2>,
}

/// Fast look-up tables of the contact geometry for the vehicle model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactTables {
    name: String,
    tread: ModeTables,
    left_flange: Option<ModeTables>,
    right_flange: Option<ModeTables>,
    flange_clearance_left: Option<f64>,
    flange_clearance_right: Option<f64>,
}

const NAMES: [[&str; 3]; 3] = [
    [
        "left wheel, tread mode",
        "right wheel, tread mode",
        "wheelset, tread mode",
    ],
    [
        "left wheel, left-flange mode",
        "right wheel, left-flange mode",
        "wheelset, left-flange mode",
    ],
    [
        "left wheel, right-flange mode",
        "right wheel, right-flange mode",
        "wheelset, right-flange mode",
    ],
];

fn mode_index(m: ContactMode) -> usize {
    match m {
        ContactMode::Tread => 0,
        ContactMode::LeftFlange => 1,
        ContactMode::RightFlange => 2,
    }
}

#[inline]
fn eval_table<const N: usize>(
    t: &UniformHermite<N>,
    e: f64,
    name: &'static str,
) -> Result<[[f64; 2]; N], LookupError> {
    if !e.is_finite() {
        return Err(LookupError::NotFinite { table: name });
    }
    let mut out = [[0.0; 2]; N];
    if t.eval(e, &mut out) {
        Ok(out)
    } else {
        Err(LookupError::OutOfRange {
            table: name,
            e,
            min: t.e_min(),
            max: t.e_max(),
        })
    }
}

/// Adds one row to `rows` by linear extrapolation of the two at its start (`below`) or at its
/// end; `rows` has at least two rows.
fn extend_linearly<const N: usize>(rows: &mut Vec<[f64; N]>, below: bool) {
    let n = rows.len();
    let (a, b) = if below {
        (rows[0], rows[1])
    } else {
        (rows[n - 1], rows[n - 2])
    };
    let mut x = [0.0; N];
    for q in 0..N {
        x[q] = 2.0 * a[q] - b[q];
    }
    if below {
        rows.insert(0, x);
    } else {
        rows.push(x);
    }
}

impl ContactTables {
    /// Builds the tables from a computed geometry table (its smooth branches).
    ///
    /// Named approximation: a flange branch that the contact solver could not continue past
    /// the flange clearance (no flange-region contact there, so the branch starts within half
    /// a grid step of the clearance) is extended by one grid step beyond it by linear
    /// extrapolation of its first two rows. Two-point contact evaluates the flange branch at
    /// the clearance, which its constraint holds only to rounding (and an implicit solver's
    /// Newton iterates only approximately); without the extension such a look-up a few
    /// picometres short of the table fails. Farther than one step a look-up is refused as
    /// everywhere else.
    pub fn from_geometry(t: &GeometryTable) -> Result<ContactTables, GeometryError> {
        // `extend`: `Some(true)` prepends a row below the first, `Some(false)` appends one
        // after the last
        let mk = |b: &Branch, extend: Option<bool>| -> ModeTables {
            let mut e0 = b.shift(0);
            let mut l: Vec<[f64; 4]> = b
                .rows
                .iter()
                .map(|r| [r.left.r, r.left.delta, r.left.y, r.left.z])
                .collect();
            let mut rr: Vec<[f64; 4]> = b
                .rows
                .iter()
                .map(|r| [r.right.r, r.right.delta, r.right.y, r.right.z])
                .collect();
            let mut w: Vec<[f64; 2]> = b.rows.iter().map(|r| [r.roll, r.z]).collect();
            if let (Some(below), true) = (extend, b.rows.len() >= 2) {
                if below {
                    e0 -= b.step;
                }
                extend_linearly(&mut l, below);
                extend_linearly(&mut rr, below);
                extend_linearly(&mut w, below);
            }
            ModeTables {
                left: UniformHermite::from_values(e0, b.step, &l),
                right: UniformHermite::from_values(e0, b.step, &rr),
                wheelset: UniformHermite::from_values(e0, b.step, &w),
            }
        };
        // whether a flange branch stops within half a step of its clearance (left: its first
        // shift at or above `c`; right: its last shift at or below `-c`)
        let short = |b: &Branch, c: Option<f64>, left: bool| -> Option<bool> {
            let c = c?;
            let n = b.rows.len();
            if n == 0 {
                return None;
            }
            if left {
                (b.shift(0) > c - 0.5 * b.step).then_some(true)
            } else {
                (b.shift(n - 1) < -c + 0.5 * b.step).then_some(false)
            }
        };
        let tread = t
            .branch(ContactMode::Tread)
            .ok_or_else(|| GeometryError::Functions {
                path: Default::default(),
                field: "branches".into(),
                message: "the geometry table has no tread branch".into(),
            })?;
        Ok(ContactTables {
            name: t.name.clone(),
            tread: mk(tread, None),
            left_flange: t
                .branch(ContactMode::LeftFlange)
                .map(|b| mk(b, short(b, t.flange_clearance_left, true))),
            right_flange: t
                .branch(ContactMode::RightFlange)
                .map(|b| mk(b, short(b, t.flange_clearance_right, false))),
            flange_clearance_left: t.flange_clearance_left,
            flange_clearance_right: t.flange_clearance_right,
        })
    }

    /// Name of the pair.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Left flange clearance (m): excursion of two-point contact on the left wheel.
    pub fn flange_clearance_left(&self) -> Option<f64> {
        self.flange_clearance_left
    }

    /// Right flange clearance (m, positive magnitude: two-point contact at `e = −value`).
    pub fn flange_clearance_right(&self) -> Option<f64> {
        self.flange_clearance_right
    }

    /// The single-point mode of the rigid geometry at `e`: left flange at or beyond the left
    /// flange clearance, right flange at or beyond minus the right one, tread otherwise.
    #[inline]
    pub fn mode_at(&self, e: f64) -> ContactMode {
        if let Some(c) = self.flange_clearance_left {
            if e >= c {
                return ContactMode::LeftFlange;
            }
        }
        if let Some(c) = self.flange_clearance_right {
            if e <= -c {
                return ContactMode::RightFlange;
            }
        }
        ContactMode::Tread
    }

    #[inline]
    fn mode(&self, m: ContactMode) -> Result<&ModeTables, LookupError> {
        match m {
            ContactMode::Tread => Ok(&self.tread),
            ContactMode::LeftFlange => self
                .left_flange
                .as_ref()
                .ok_or(LookupError::NoSuchMode { mode: m }),
            ContactMode::RightFlange => self
                .right_flange
                .as_ref()
                .ok_or(LookupError::NoSuchMode { mode: m }),
        }
    }

    /// Contact point of `side` in `mode` at excursion `e`, smoothly extended across the mode
    /// switch as far as the table reaches.
    #[inline]
    pub fn point(
        &self,
        side: Side,
        mode: ContactMode,
        e: f64,
    ) -> Result<PointGeometry, LookupError> {
        let t = self.mode(mode)?;
        let (tab, name) = match side {
            Side::Left => (&t.left, NAMES[mode_index(mode)][0]),
            Side::Right => (&t.right, NAMES[mode_index(mode)][1]),
        };
        let v = eval_table(tab, e, name)?;
        Ok(PointGeometry {
            r: v[0][0],
            delta: v[1][0],
            y: v[2][0],
            z: v[3][0],
            dr_de: v[0][1],
            ddelta_de: v[1][1],
        })
    }

    /// Wheelset roll (rad, left side up) and its slope in `mode`.
    #[inline]
    pub fn roll_in(&self, mode: ContactMode, e: f64) -> Result<ValueSlope, LookupError> {
        let v = eval_table(&self.mode(mode)?.wheelset, e, NAMES[mode_index(mode)][2])?;
        Ok(ValueSlope {
            value: v[0][0],
            d_de: v[0][1],
        })
    }

    /// Wheelset vertical displacement from the centred position (m, up) and its slope in `mode`.
    #[inline]
    pub fn z_in(&self, mode: ContactMode, e: f64) -> Result<ValueSlope, LookupError> {
        let v = eval_table(&self.mode(mode)?.wheelset, e, NAMES[mode_index(mode)][2])?;
        Ok(ValueSlope {
            value: v[1][0],
            d_de: v[1][1],
        })
    }

    /// Wheelset roll and vertical displacement with their slopes in `mode` (one table
    /// evaluation for both; equal to [`ContactTables::roll_in`] and [`ContactTables::z_in`]).
    #[inline]
    pub fn roll_z_in(
        &self,
        mode: ContactMode,
        e: f64,
    ) -> Result<(ValueSlope, ValueSlope), LookupError> {
        let v = eval_table(&self.mode(mode)?.wheelset, e, NAMES[mode_index(mode)][2])?;
        Ok((
            ValueSlope {
                value: v[0][0],
                d_de: v[0][1],
            },
            ValueSlope {
                value: v[1][0],
                d_de: v[1][1],
            },
        ))
    }

    /// Roll in the rigid-geometry mode at `e` ([`ContactTables::mode_at`]).
    #[inline]
    pub fn roll(&self, e: f64) -> Result<ValueSlope, LookupError> {
        self.roll_in(self.mode_at(e), e)
    }

    /// z in the rigid-geometry mode at `e`.
    #[inline]
    pub fn z(&self, e: f64) -> Result<ValueSlope, LookupError> {
        self.z_in(self.mode_at(e), e)
    }

    /// The left wheel's view (`tread`, `flange`, `flange_clearance`).
    pub fn left(&self) -> WheelView<'_> {
        WheelView {
            t: self,
            side: Side::Left,
        }
    }

    /// The right wheel's view.
    pub fn right(&self) -> WheelView<'_> {
        WheelView {
            t: self,
            side: Side::Right,
        }
    }

    /// Excursion range `(min, max)` of the table of `side` in `mode`.
    pub fn range(&self, side: Side, mode: ContactMode) -> Result<(f64, f64), LookupError> {
        let t = self.mode(mode)?;
        let tab = match side {
            Side::Left => &t.left,
            Side::Right => &t.right,
        };
        Ok((tab.e_min(), tab.e_max()))
    }

    /// Reads user-supplied tabulated functions (RON, see [`ContactFunctions`]).
    pub fn load_functions(path: impl AsRef<Path>) -> Result<ContactTables, GeometryError> {
        ContactFunctions::load(path.as_ref())?.to_tables(path.as_ref())
    }
}

/// One wheel's functions of the excursion.
#[derive(Debug, Clone, Copy)]
pub struct WheelView<'a> {
    t: &'a ContactTables,
    side: Side,
}

impl WheelView<'_> {
    /// Tread contact (tread mode), valid up to the flange clearance and smoothly extended beyond
    /// it (computed from the tread region only); for a single-point profile, the full
    /// continuous contact.
    #[inline]
    pub fn tread(&self, e: f64) -> Result<PointGeometry, LookupError> {
        self.t.point(self.side, ContactMode::Tread, e)
    }

    /// Flange contact (this wheel's flange mode), valid from the flange clearance onwards and
    /// smoothly extended below it; `Ok(None)` for a single-point profile.
    #[inline]
    pub fn flange(&self, e: f64) -> Result<Option<PointGeometry>, LookupError> {
        let mode = match self.side {
            Side::Left => ContactMode::LeftFlange,
            Side::Right => ContactMode::RightFlange,
        };
        match self.t.mode(mode) {
            Ok(_) => self.t.point(self.side, mode, e).map(Some),
            Err(_) => Ok(None),
        }
    }

    /// Flange clearance (m, positive magnitude), `None` for a single-point profile.
    pub fn flange_clearance(&self) -> Option<f64> {
        match self.side {
            Side::Left => self.t.flange_clearance_left,
            Side::Right => self.t.flange_clearance_right,
        }
    }
}

/// Interpolation of user-supplied (possibly non-uniform, digitised) data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Interpolation {
    /// Fritsch–Carlson monotone cubic Hermite (PCHIP): no overshoot; the default.
    #[default]
    Pchip,
    /// Natural C2 cubic spline.
    Spline,
}

/// A tabulated contact point function of the excursion (lengths in the file's units, angles rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointFunction {
    /// Excursions, strictly increasing.
    pub e: Vec<f64>,
    /// Rolling radius.
    pub r: Vec<f64>,
    /// Contact angle (rad).
    pub delta: Vec<f64>,
    /// Lateral contact position relative to the wheelset centre (track frame, positive left);
    /// default: ± `contact_half_distance`.
    #[serde(default)]
    pub y: Option<Vec<f64>>,
    /// Vertical contact position relative to the wheelset centre; default `−r` (small roll and
    /// contact-angle approximation).
    #[serde(default)]
    pub z: Option<Vec<f64>>,
}

/// A tabulated scalar function of the excursion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalarFunction {
    /// Excursions, strictly increasing.
    pub e: Vec<f64>,
    /// Values.
    pub value: Vec<f64>,
}

/// One wheel's tabulated functions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelFunctions {
    /// Tread contact (for a single-point profile the whole continuous contact).
    pub tread: PointFunction,
    /// Flange contact, for a two-point profile.
    #[serde(default)]
    pub flange: Option<PointFunction>,
    /// Flange clearance (positive magnitude, file length units); required with `flange`.
    #[serde(default)]
    pub flange_clearance: Option<f64>,
}

/// User-supplied contact functions (e.g. the report's Figures 2.6–2.8, or another tool's
/// output), read from RON.
///
/// The right wheel, if not given, is the mirror image of the left:
/// `r_R(e) = r_L(−e)`, `δ_R(e) = δ_L(−e)`, `y_R(e) = −y_L(−e)`, `z_R(e) = z_L(−e)`, and the
/// roll of the right-flange mode `φ(e) = −φ_leftflange(−e)`. Each function must cover the range
/// in which the model will use it (the mirror of the left table's range for the right wheel).
/// In a flange mode the other wheel uses its tread function (the report's assumption that the
/// non-flanging wheel's geometry changes little), and the wheelset uses `roll_left_flange` /
/// `z_left_flange` when given, otherwise `roll` / `z`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactFunctions {
    /// Name.
    pub name: String,
    /// Free text (source of the data).
    #[serde(default)]
    pub description: Option<String>,
    /// Unit of all lengths (e, r, y, z, flange clearance, contact half distance); angles in rad.
    pub units: LengthUnit,
    /// Interpolation of the given points.
    #[serde(default)]
    pub interpolation: Interpolation,
    /// Lateral distance of the contact points from the wheelset centre, used when `y` is absent.
    #[serde(default)]
    pub contact_half_distance: Option<f64>,
    /// Left wheel.
    pub left: WheelFunctions,
    /// Right wheel; `None` for a symmetric pair (mirror image of the left).
    #[serde(default)]
    pub right: Option<WheelFunctions>,
    /// Wheelset roll (rad) in tread mode (and in the flange modes unless given below).
    pub roll: ScalarFunction,
    /// Roll in left-flange mode.
    #[serde(default)]
    pub roll_left_flange: Option<ScalarFunction>,
    /// Wheelset vertical displacement from the centred position; default
    /// `(r_L + r_R)/2 − (r_L(0) + r_R(0))/2` (small-angle approximation).
    #[serde(default)]
    pub z: Option<ScalarFunction>,
    /// z in left-flange mode.
    #[serde(default)]
    pub z_left_flange: Option<ScalarFunction>,
    /// Grid step of the internal uniform tables (file length units); default: a fifth of the
    /// smallest spacing of the given points.
    #[serde(default)]
    pub grid_step: Option<f64>,
}

/// A function prepared for resampling: nodes and slopes.
struct Prepared {
    x: Vec<f64>,
    y: Vec<f64>,
    d: Vec<f64>,
}

impl Prepared {
    fn at(&self, t: f64) -> (f64, f64) {
        hermite_eval(&self.x, &self.y, &self.d, t)
    }
}

impl ContactFunctions {
    /// Reads the RON file.
    pub fn load(path: &Path) -> Result<ContactFunctions, GeometryError> {
        let text = crate::text::read_to_string(path).map_err(|error| GeometryError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        ron::from_str(&text).map_err(|e| GeometryError::SpecSyntax {
            path: path.to_path_buf(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })
    }

    /// Builds the look-up tables (`path` is used in error messages).
    pub fn to_tables(&self, path: &Path) -> Result<ContactTables, GeometryError> {
        let u = self.units;
        let err = |field: &str, message: String| GeometryError::Functions {
            path: path.to_path_buf(),
            field: field.to_string(),
            message,
        };
        let interp = self.interpolation;
        // errors about the excursions name `{base}.e`, about the values `{base}.{name}`
        let prep = |base: &str,
                    name: &str,
                    e: &[f64],
                    v: &[f64],
                    scale: f64|
         -> Result<Prepared, GeometryError> {
            let fe = format!("{base}.e");
            let fv = format!("{base}.{name}");
            if e.len() < 2 {
                return Err(err(
                    &fe,
                    format!("needs at least 2 points, has {}", e.len()),
                ));
            }
            if e.len() != v.len() {
                return Err(err(
                    &fv,
                    format!("{} values for {} excursions", v.len(), e.len()),
                ));
            }
            for (k, (a, b)) in e.iter().zip(v).enumerate() {
                if !a.is_finite() {
                    return Err(err(&fe, format!("point {} is not finite", k + 1)));
                }
                if !b.is_finite() {
                    return Err(err(&fv, format!("point {} is not finite", k + 1)));
                }
            }
            for k in 1..e.len() {
                if e[k] <= e[k - 1] {
                    return Err(err(
                        &fe,
                        format!("excursions not strictly increasing at point {}", k + 1),
                    ));
                }
            }
            let x: Vec<f64> = e.iter().map(|&t| u.to_si(t)).collect();
            let y: Vec<f64> = v.iter().map(|&t| t * scale).collect();
            let d = match interp {
                Interpolation::Pchip => pchip_slopes(&x, &y),
                Interpolation::Spline => spline_slopes(&x, &y),
            };
            Ok(Prepared { x, y, d })
        };
        let lm = u.metres();
        // Grid step.
        let mut min_dx = f64::INFINITY;
        let mut all_e: Vec<&Vec<f64>> = vec![&self.left.tread.e, &self.roll.e];
        if let Some(f) = &self.left.flange {
            all_e.push(&f.e);
        }
        if let Some(r) = &self.right {
            all_e.push(&r.tread.e);
            if let Some(f) = &r.flange {
                all_e.push(&f.e);
            }
        }
        for e in &all_e {
            for w in e.windows(2) {
                min_dx = min_dx.min((w[1] - w[0]) * lm);
            }
        }
        let h = match self.grid_step {
            Some(s) if s.is_finite() && s > 0.0 => s * lm,
            Some(s) => return Err(err("grid_step", format!("must be positive, found {s}"))),
            None => (min_dx / 5.0).max(1e-7),
        };
        // Resample a point function on the uniform grid over its own range.
        let half = self.contact_half_distance.map(|v| v * lm);
        let point_table = |field: &str,
                           f: &PointFunction,
                           sigma: f64,
                           mirror: bool|
         -> Result<UniformHermite<4>, GeometryError> {
            let pr = prep(field, "r", &f.e, &f.r, lm)?;
            let pd = prep(field, "delta", &f.e, &f.delta, 1.0)?;
            let py = match &f.y {
                Some(y) => Some(prep(field, "y", &f.e, y, lm)?),
                None => None,
            };
            let pz = match &f.z {
                Some(z) => Some(prep(field, "z", &f.e, z, lm)?),
                None => None,
            };
            if py.is_none() && half.is_none() {
                return Err(err(
                    field,
                    "no `y` given and no `contact_half_distance`".into(),
                ));
            }
            let (a, b) = (pr.x[0], pr.x[pr.x.len() - 1]);
            let n = (((b - a) / h).floor() as usize).max(1);
            let step = (b - a) / n as f64;
            let mut vals = Vec::with_capacity(n + 1);
            let mut slopes = Vec::with_capacity(n + 1);
            for k in 0..=n {
                let t = a + step * k as f64;
                let (r, dr) = pr.at(t);
                let (d, dd) = pd.at(t);
                let (y, dy) = match &py {
                    Some(p) => p.at(t),
                    None => (sigma * half.unwrap_or(0.0), 0.0),
                };
                let (z, dz) = match &pz {
                    Some(p) => p.at(t),
                    None => (-r, -dr),
                };
                vals.push([r, d, y, z]);
                slopes.push([dr, dd, dy, dz]);
            }
            if mirror {
                // e -> -e: values at reversed nodes; slopes change sign; y changes sign.
                let vals_m: Vec<[f64; 4]> = vals
                    .iter()
                    .rev()
                    .map(|v| [v[0], v[1], -v[2], v[3]])
                    .collect();
                let slopes_m: Vec<[f64; 4]> = slopes
                    .iter()
                    .rev()
                    .map(|s| [-s[0], -s[1], s[2], -s[3]])
                    .collect();
                Ok(UniformHermite::new(-b, step, &vals_m, &slopes_m))
            } else {
                Ok(UniformHermite::new(a, step, &vals, &slopes))
            }
        };
        let scalar_table = |field: &str,
                            f: &ScalarFunction,
                            scale: f64,
                            odd_mirror: Option<bool>|
         -> Result<UniformHermite<1>, GeometryError> {
            let p = prep(field, "value", &f.e, &f.value, scale)?;
            let (a, b) = (p.x[0], p.x[p.x.len() - 1]);
            let n = (((b - a) / h).floor() as usize).max(1);
            let step = (b - a) / n as f64;
            let vals: Vec<[f64; 1]> = (0..=n).map(|k| [p.at(a + step * k as f64).0]).collect();
            let slopes: Vec<[f64; 1]> = (0..=n).map(|k| [p.at(a + step * k as f64).1]).collect();
            match odd_mirror {
                None => Ok(UniformHermite::new(a, step, &vals, &slopes)),
                Some(odd) => {
                    let sgn = if odd { -1.0 } else { 1.0 };
                    let vm: Vec<[f64; 1]> = vals.iter().rev().map(|v| [sgn * v[0]]).collect();
                    let sm: Vec<[f64; 1]> = slopes.iter().rev().map(|s| [-sgn * s[0]]).collect();
                    Ok(UniformHermite::new(-b, step, &vm, &sm))
                }
            }
        };
        let left_tread = point_table("left.tread", &self.left.tread, 1.0, false)?;
        let (right_tread, right_wf) = match &self.right {
            Some(r) => (
                point_table("right.tread", &r.tread, -1.0, false)?,
                r.clone(),
            ),
            None => (
                point_table("left.tread", &self.left.tread, 1.0, true)?,
                self.left.clone(),
            ),
        };
        // Wheelset tables: roll and z on the roll grid.
        let centre = {
            let mut a = [[0.0; 2]; 4];
            let mut b = [[0.0; 2]; 4];
            if left_tread.eval(0.0, &mut a) && right_tread.eval(0.0, &mut b) {
                Some(0.5 * (a[0][0] + b[0][0]))
            } else {
                None
            }
        };
        let combine = |roll: UniformHermite<1>,
                       z: Option<UniformHermite<1>>,
                       lt: &UniformHermite<4>,
                       rt: &UniformHermite<4>|
         -> Result<UniformHermite<2>, GeometryError> {
            let n = roll.len();
            let e0 = roll.e_min();
            let st = roll.step();
            let mut vals = Vec::with_capacity(n);
            let mut slopes = Vec::with_capacity(n);
            let mut o1 = [[0.0; 2]; 1];
            let mut o4 = [[0.0; 2]; 4];
            for k in 0..n {
                let e = e0 + st * k as f64;
                roll.eval(e, &mut o1);
                let (zv, zs) = match &z {
                    Some(zt) => {
                        let mut oz = [[0.0; 2]; 1];
                        if !zt.eval(e, &mut oz) {
                            return Err(err(
                                "z",
                                format!("does not cover the roll range at e = {e} m"),
                            ));
                        }
                        (oz[0][0], oz[0][1])
                    }
                    None => {
                        let c = centre.ok_or_else(|| {
                            err("z", "tread tables must cover e = 0 to derive z".into())
                        })?;
                        let mut b = [[0.0; 2]; 4];
                        if !(lt.eval(e, &mut o4) && rt.eval(e, &mut b)) {
                            return Err(err(
                                "z",
                                format!("tread tables do not cover e = {e} m to derive z"),
                            ));
                        }
                        (0.5 * (o4[0][0] + b[0][0]) - c, 0.5 * (o4[0][1] + b[0][1]))
                    }
                };
                vals.push([o1[0][0], zv]);
                slopes.push([o1[0][1], zs]);
            }
            Ok(UniformHermite::new(e0, st, &vals, &slopes))
        };
        let roll_t = scalar_table("roll", &self.roll, 1.0, None)?;
        let z_t = match &self.z {
            Some(z) => Some(scalar_table("z", z, lm, None)?),
            None => None,
        };
        let tread = ModeTables {
            wheelset: combine(roll_t, z_t, &left_tread, &right_tread)?,
            left: left_tread.clone(),
            right: right_tread.clone(),
        };
        let fc = |w: &WheelFunctions, field: &str| -> Result<Option<f64>, GeometryError> {
            match (&w.flange, w.flange_clearance) {
                (Some(_), Some(c)) if c.is_finite() && c > 0.0 => Ok(Some(c * lm)),
                (Some(_), _) => Err(err(
                    &format!("{field}.flange_clearance"),
                    "required (positive) with a flange table".into(),
                )),
                (None, _) => Ok(None),
            }
        };
        let fcl = fc(&self.left, "left")?;
        let fcr = fc(
            &right_wf,
            if self.right.is_some() {
                "right"
            } else {
                "left"
            },
        )?;
        let left_flange = match &self.left.flange {
            Some(f) => {
                let lf = point_table("left.flange", f, 1.0, false)?;
                let roll = scalar_table(
                    "roll_left_flange",
                    self.roll_left_flange.as_ref().unwrap_or(&self.roll),
                    1.0,
                    None,
                )?;
                let z = match self.z_left_flange.as_ref().or(self.z.as_ref()) {
                    Some(z) => Some(scalar_table("z_left_flange", z, lm, None)?),
                    None => None,
                };
                Some(ModeTables {
                    wheelset: combine(roll, z, &lf, &right_tread)?,
                    left: lf,
                    right: right_tread.clone(),
                })
            }
            None => None,
        };
        let right_flange = match (&self.right, &right_wf.flange) {
            (Some(_), Some(f)) => {
                let rf = point_table("right.flange", f, -1.0, false)?;
                let roll = scalar_table("roll", &self.roll, 1.0, None)?;
                let z = match &self.z {
                    Some(z) => Some(scalar_table("z", z, lm, None)?),
                    None => None,
                };
                Some(ModeTables {
                    wheelset: combine(roll, z, &left_tread, &rf)?,
                    left: left_tread.clone(),
                    right: rf,
                })
            }
            (None, Some(f)) => {
                let rf = point_table("left.flange", f, 1.0, true)?;
                let roll = scalar_table(
                    "roll_left_flange",
                    self.roll_left_flange.as_ref().unwrap_or(&self.roll),
                    1.0,
                    Some(true),
                )?;
                let z = match self.z_left_flange.as_ref().or(self.z.as_ref()) {
                    Some(z) => Some(scalar_table("z_left_flange", z, lm, Some(false))?),
                    None => None,
                };
                Some(ModeTables {
                    wheelset: combine(roll, z, &left_tread, &rf)?,
                    left: left_tread.clone(),
                    right: rf,
                })
            }
            _ => None,
        };
        Ok(ContactTables {
            name: self.name.clone(),
            tread,
            left_flange,
            right_flange,
            flange_clearance_left: fcl,
            flange_clearance_right: fcr,
        })
    }
}
