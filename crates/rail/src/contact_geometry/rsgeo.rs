//! A reader for DYTSI's tabulated wheel/rail contact, `RSGEO.dat`, and its interpolation in the
//! wheelset's lateral displacement.
//!
//! # Layout
//! - A line starting with `#` opens a table.
//! - The next non-blank line is the header: double-quoted, whitespace (tab) separated column
//!   names. Its token count sets the number of columns, which must be 13. The names are not
//!   used: the columns are taken by position, with the meanings of [`COLUMNS`].
//! - Then rows of 13 whitespace-separated numbers (Rust's `f64` syntax, e.g. `%.10e`) until the
//!   end of the file.
//! - Blank lines are skipped anywhere; a leading byte-order mark is ignored.
//!
//! The columns, in order (see [`RsgeoRow`]): lateral displacement `y` (m), static normal force
//! `N0` (N), contact angle `delta` (rad), semi-axes `a` (rolling direction) and `b` (m), the
//! lateral distance from the wheelset centre to the contact point (m), the rolling radius `r`
//! (m), Kalker's `C11`, `C22`, `C23`, the vertical contact-point coordinate (m) and the static
//! penetration `q0` (m). The 13th column (zeros in DYTSI's file; DYTSI recomputes it at run
//! time) must hold finite numbers and is then ignored.
//!
//! # Checks
//! Every failure is a named [`RsgeoError`] with the file, the 1-based line and the column where
//! they apply; no input makes the reader panic. Refused: an unreadable file, an empty one, a
//! missing `#` line, a missing header or one without 13 names, a row with a different number
//! of fields, a field that is not a number or not finite, `y` not strictly increasing, a zero
//! or negative `N0`, `a`, `b`, `r`, `C11`, `C22` or `q0`, and fewer than two rows.
//!
//! # Differences from DYTSI's reader
//! - **Every row is read.** DYTSI counts the rows as (lines read) − 1 and so relies on the
//!   trailing blank line: a file without one loses its last row there. Here the last row is
//!   read whether or not the file ends with a blank line.
//! - **One table only.** In DYTSI further `#` blocks add further contact-point tables (a
//!   second contact point); this reader does not support them and refuses the file at the
//!   second `#` line ([`RsgeoError::MultipleTables`]) rather than silently drop a contact.
//! - GSL's `akima` interpolation is not offered; `linear` and `cspline` are
//!   ([`RsgeoInterpolation`]).
//!
//! # Interpolation and the two wheels
//! Each column is interpolated against `y`, linearly or with the natural cubic spline (DYTSI's
//! `cspline`, which its examples use; the default here). A displacement outside the table's
//! range is an error ([`RsgeoLookupError::OutOfRange`]), not clamped or extrapolated. Note that
//! the spline rings near the flange jump of the contact angle (and of `a`, `b`, `r`), as
//! DYTSI's does.
//!
//! A row gives the **left** wheel at the wheelset displacement `y` (positive towards the left:
//! the left flange contact is at positive `y`); the **right** wheel uses the row at `-y`
//! (mirror symmetry of the track and wheelset), see [`RsgeoTable::left`] and
//! [`RsgeoTable::right`].

use std::path::{Path, PathBuf};

use super::interp::spline_slopes;

pub mod error;
mod parse;
pub mod row;
#[cfg(test)]
mod tests;

pub use error::{RsgeoError, RsgeoLookupError};
pub use row::RsgeoRow;

/// Number of columns in the file (the header's names and each row's fields).
pub const FILE_COLUMNS: usize = 13;

/// Number of columns used (all but the 13th).
pub const USED_COLUMNS: usize = 12;

/// The columns by meaning, as they are named in errors.
pub const COLUMNS: [&str; FILE_COLUMNS] = [
    "1 (y, lateral displacement)",
    "2 (N0, static normal force)",
    "3 (delta, contact angle)",
    "4 (a, longitudinal semi-axis)",
    "5 (b, lateral semi-axis)",
    "6 (lateral distance, wheelset centre to contact point)",
    "7 (r, rolling radius)",
    "8 (C11)",
    "9 (C22)",
    "10 (C23)",
    "11 (vertical contact-point coordinate)",
    "12 (q0, static penetration)",
    "13 (unused)",
];

/// How the columns are interpolated between the rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum RsgeoInterpolation {
    /// Piecewise linear (GSL `linear`).
    Linear,
    /// Natural cubic spline, zero second derivative at both ends (GSL `cspline`); C2.
    #[default]
    CubicSpline,
}

/// An `RSGEO.dat` contact table: the rows as read, and their interpolation in `y`.
#[derive(Debug, Clone, PartialEq)]
pub struct RsgeoTable {
    path: PathBuf,
    interpolation: RsgeoInterpolation,
    /// Column-major values; column 0 is `y`.
    columns: [Vec<f64>; USED_COLUMNS],
    /// Slopes d/dy of the natural spline of each column (column 0: ones).
    slopes: [Vec<f64>; USED_COLUMNS],
}

impl RsgeoTable {
    /// Reads and checks the file `path` (see the module docs for the layout and the checks).
    pub fn load(path: impl AsRef<Path>) -> Result<RsgeoTable, RsgeoError> {
        let path = path.as_ref();
        let text = crate::text::read_to_string(path).map_err(|error| RsgeoError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        RsgeoTable::parse(&text, path)
    }

    /// Reads and checks the text of a table; `path_for_messages` names it in errors and in
    /// [`RsgeoTable::path`]. The interpolation is [`RsgeoInterpolation::CubicSpline`].
    pub fn parse(
        text: &str,
        path_for_messages: impl AsRef<Path>,
    ) -> Result<RsgeoTable, RsgeoError> {
        let path = path_for_messages.as_ref();
        let columns = parse::parse_columns(text, path)?;
        let x = &columns[0];
        let slopes = std::array::from_fn(|k| {
            if k == 0 {
                vec![1.0; x.len()]
            } else {
                spline_slopes(x, &columns[k])
            }
        });
        Ok(RsgeoTable {
            path: path.to_path_buf(),
            interpolation: RsgeoInterpolation::default(),
            columns,
            slopes,
        })
    }

    /// The table with the interpolation `interpolation`.
    pub fn with_interpolation(mut self, interpolation: RsgeoInterpolation) -> RsgeoTable {
        self.interpolation = interpolation;
        self
    }

    /// The interpolation in use.
    pub fn interpolation(&self) -> RsgeoInterpolation {
        self.interpolation
    }

    /// The file the table was read from (or the name given to [`RsgeoTable::parse`]).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of rows (at least 2).
    pub fn len(&self) -> usize {
        self.columns[0].len()
    }

    /// Always `false`: a table has at least two rows.
    pub fn is_empty(&self) -> bool {
        self.columns[0].is_empty()
    }

    /// Smallest and largest tabulated displacement `y` (m).
    pub fn y_range(&self) -> (f64, f64) {
        let y = &self.columns[0];
        (y[0], y[y.len() - 1])
    }

    /// Row `k` (0-based) as read, `None` past the end.
    pub fn row(&self, k: usize) -> Option<RsgeoRow> {
        (k < self.len())
            .then(|| RsgeoRow::from_columns(std::array::from_fn(|c| self.columns[c][k])))
    }

    /// The rows as read, in increasing `y`.
    pub fn rows(&self) -> impl Iterator<Item = RsgeoRow> + '_ {
        (0..self.len()).filter_map(|k| self.row(k))
    }

    /// Every column interpolated at the displacement `y` (m); `y` of the result is `y`. At a
    /// tabulated `y` both interpolations return the row exactly. An error outside
    /// [`RsgeoTable::y_range`] or for a NaN.
    pub fn at(&self, y: f64) -> Result<RsgeoRow, RsgeoLookupError> {
        let (min, max) = self.y_range();
        if !(min..=max).contains(&y) {
            return Err(RsgeoLookupError::OutOfRange {
                path: self.path.clone(),
                y,
                min,
                max,
            });
        }
        let x = &self.columns[0];
        let n = x.len();
        let i = match x.partition_point(|&v| v <= y) {
            0 => 0,
            k if k >= n => n - 2,
            k => k - 1,
        };
        let h = x[i + 1] - x[i];
        let s = (y - x[i]) / h;
        let mut v = [0.0; USED_COLUMNS];
        v[0] = y;
        match self.interpolation {
            RsgeoInterpolation::Linear => {
                for (k, out) in v.iter_mut().enumerate().skip(1) {
                    let c = &self.columns[k];
                    *out = if s == 0.0 {
                        c[i]
                    } else if s == 1.0 {
                        c[i + 1]
                    } else {
                        c[i] + s * (c[i + 1] - c[i])
                    };
                }
            }
            RsgeoInterpolation::CubicSpline => {
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = (s3 - 2.0 * s2 + s) * h;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = (s3 - s2) * h;
                for (k, out) in v.iter_mut().enumerate().skip(1) {
                    let (c, d) = (&self.columns[k], &self.slopes[k]);
                    *out = if s == 0.0 {
                        c[i]
                    } else if s == 1.0 {
                        c[i + 1]
                    } else {
                        h00 * c[i] + h10 * d[i] + h01 * c[i + 1] + h11 * d[i + 1]
                    };
                }
            }
        }
        Ok(RsgeoRow::from_columns(v))
    }

    /// The left wheel's contact at the wheelset displacement `y` (m): the row at `y`.
    pub fn left(&self, y: f64) -> Result<RsgeoRow, RsgeoLookupError> {
        self.at(y)
    }

    /// The right wheel's contact at the wheelset displacement `y` (m): the row at `-y` (its
    /// `y` field is `-y`), by the mirror symmetry of the wheelset and the track.
    ///
    /// The row is in the right wheel's mirrored frame: the magnitudes (`N0`, `a`, `b`, `r`,
    /// the Kalker coefficients, `q0`) and the vertical coordinate apply as they are; the
    /// lateral distance is measured from the wheelset centre towards the right wheel, so in
    /// the wheelset frame (lateral axis to the left) the contact point is at
    /// `-lateral_distance`, and the contact angle (the tilt of the normal towards the flange,
    /// i.e. towards the track centre) changes sign in that frame, as does the lateral/spin
    /// coupling of `C23` when spin and lateral creep are expressed in it.
    pub fn right(&self, y: f64) -> Result<RsgeoRow, RsgeoLookupError> {
        self.at(-y)
    }
}
