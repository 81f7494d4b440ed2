//! The contact-geometry preprocessor: rigid wheelset–track contact as a function of the lateral
//! shift, for a wheel/rail profile pair named by a geometry spec (RON).
//!
//! - [`GeometrySpec::load`] reads the spec (profiles, mounting, shift range, display unit,
//!   conicity amplitude); [`compute`] (or [`compute_cached`]) produces a [`GeometryTable`]:
//!   per shift the wheelset roll and vertical position and, on each wheel, the contact point(s):
//!   rolling radius, contact angle, lateral position on wheel and rail, position relative to the
//!   wheelset centre; a second contact point on the same wheel (a second local minimum of the
//!   gap within a tolerance, separated from the first by a hump) and the shift at which the
//!   contact jumps from tread to flange (the flange clearance, isolated by bisection); the
//!   equivalent conicity (EN 15302 linear regression, see [`Conicity`]); [`conicity_function`]
//!   gives it against the amplitude of the motion, with `Δr / (2y)`.
//! - [`ContactTables`] is the fast look-up for the vehicle model, built from a table or from
//!   user-supplied tabulated functions ([`ContactFunctions`], RON).
//! - [`RsgeoTable`] reads DYTSI's tabulated contact (`RSGEO.dat`: normal force, ellipse,
//!   Kalker coefficients and penetration per shift) and interpolates it.
//!
//! The solver and its approximations are described in [`solver`]; the interpolation in
//! [`interp`].
//!
//! # Modes
//!
//! For a two-point (jump) profile the single-point contact of each wheel belongs to one of two
//! regions of the wheel profile, tread or flange, separated at the gap hump of the two-point
//! configuration. The wheelset modes are [`ContactMode::Tread`] (both wheels on their treads),
//! [`ContactMode::LeftFlange`] and [`ContactMode::RightFlange`]. Each mode's geometry is computed
//! with the wheels restricted to their regions, so it is a smooth function that continues past
//! the flange clearance (as far as the restricted contact stays inside its region), as the
//! vehicle model needs to evaluate a mode smoothly extended across its switching surface.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub mod conicity;
pub mod gap_table;
pub mod interp;
pub mod lookup;
pub mod rsgeo;
pub mod solver;
pub mod spec;
pub mod table;

pub use conicity::{conicity_function, AmplitudeLimit, ConicityFunction, ConicityPoint};
pub use gap_table::GapTable;
pub use lookup::{
    ContactFunctions, ContactTables, Interpolation, LookupError, PointFunction, PointGeometry,
    ScalarFunction, ValueSlope, WheelFunctions, WheelView,
};
pub use rsgeo::{RsgeoError, RsgeoInterpolation, RsgeoLookupError, RsgeoRow, RsgeoTable};
pub use solver::{ContactPoint, Side};
pub use spec::{GeometrySpec, GeometrySpecFile, NominalRadius, Numerics, ShiftRange, WheelSpacing};
pub use table::{
    compute, compute_cached, Branch, BranchRow, CacheStatus, Conicity, GeometryRow, GeometryTable,
    SideRow, TwoPoint, CSV_COLUMNS,
};

/// Which wheel, if any, rides on its flange region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ContactMode {
    /// Both wheels in tread contact (for a single-point pair: the whole continuous contact).
    Tread,
    /// Left wheel on its flange, right wheel on its tread.
    LeftFlange,
    /// Right wheel on its flange, left wheel on its tread.
    RightFlange,
}

/// Errors of the geometry preprocessor; each names the file and, where it applies, the field.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    /// A file could not be read or written.
    #[error("{}: {error}", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Underlying error.
        #[source]
        error: std::io::Error,
    },
    /// The RON file could not be parsed.
    #[error("{}:{line}:{column}: {message}", path.display())]
    SpecSyntax {
        /// File.
        path: PathBuf,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A spec value is invalid.
    #[error("{}: field `{field}`: {message}", path.display())]
    InvalidSpec {
        /// File.
        path: PathBuf,
        /// Field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A profile named by the spec is invalid (the profile's error names its file, line and
    /// point).
    #[error("{}: profile named by field `{field}`: {error}", spec.display())]
    Profile {
        /// The spec file.
        spec: PathBuf,
        /// Spec field naming the profile.
        field: String,
        /// The profile error.
        #[source]
        error: Box<crate::profile::ProfileError>,
    },
    /// The rail could not be mounted.
    #[error("{}: mounting the {side} rail: {message}", path.display())]
    Mount {
        /// Spec file.
        path: PathBuf,
        /// Side.
        side: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The contact reached the edge of a profile (flange back, field edge, or the end of the
    /// rail profile): the shift range is too large for these profiles.
    #[error(
        "{}: at shift {shift} m the {side} contact reaches the edge of a profile (wheel y = \
         {y_wheel} m): reduce the shift range",
        path.display()
    )]
    ContactAtEdge {
        /// Spec file.
        path: PathBuf,
        /// Shift (m).
        shift: f64,
        /// Side.
        side: &'static str,
        /// Wheel coordinate of the contact (m).
        y_wheel: f64,
    },
    /// The solver failed.
    #[error("{}: {message}", path.display())]
    Solve {
        /// Spec file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// Writing the CSV failed.
    #[error("{}: writing CSV: {message}", path.display())]
    Csv {
        /// File.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// User-supplied functions are invalid.
    #[error("{}: field `{field}`: {message}", path.display())]
    Functions {
        /// File.
        path: PathBuf,
        /// Field.
        field: String,
        /// What is wrong.
        message: String,
    },
}
