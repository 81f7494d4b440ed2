//! One row of an `RSGEO.dat` table (tabulated or interpolated) and the Hertz quantities a
//! contact model derives from it.
//!
//! A row describes the contact of one wheel at its static load: the static normal force `N0`
//! presses the wheel `q0` into the rail and makes a Hertz ellipse of semi-axes `a`, `b`. At
//! fixed geometry (fixed curvatures) Hertz's theory gives, for another normal force `N`,
//!
//! ```text
//! N = C q^{3/2},   C = N0 / q0^{3/2}       (the penetration q for the force N)
//! (a, b)(N) = (a, b) (N / N0)^{1/3}
//! ```
//!
//! ([`RsgeoRow::hertz_constant`], [`RsgeoRow::normal_force_at`], [`RsgeoRow::semi_axes_at`]).

/// The contact of one wheel at one lateral displacement (SI units, angles in rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RsgeoRow {
    /// Wheelset lateral displacement `y` (m), the table's abscissa: the wheelset's `y` for the
    /// left wheel, its negation for the right wheel (see [`super::RsgeoTable::right`]).
    pub y: f64,
    /// Static normal force `N0` (N), > 0.
    pub normal_force: f64,
    /// Contact angle `delta` (rad).
    pub contact_angle: f64,
    /// Semi-axis `a` of the contact ellipse along the rolling direction (m), > 0.
    pub semi_axis_a: f64,
    /// Semi-axis `b` of the contact ellipse across the rail (m), > 0.
    pub semi_axis_b: f64,
    /// Lateral distance from the wheelset centre to the contact point on the wheel (m),
    /// measured towards this wheel.
    pub lateral_distance: f64,
    /// Rolling radius `r` (m), > 0.
    pub rolling_radius: f64,
    /// Kalker's coefficient `C11` (longitudinal), > 0.
    pub c11: f64,
    /// Kalker's coefficient `C22` (lateral), > 0.
    pub c22: f64,
    /// Kalker's coefficient `C23` (lateral/spin).
    pub c23: f64,
    /// Vertical coordinate of the contact point (m), as tabulated (DYTSI reads it but does not
    /// use it in the dynamics).
    pub vertical_position: f64,
    /// Static penetration `q0` (m) at `N0`, > 0.
    pub penetration: f64,
}

impl RsgeoRow {
    /// The row from the 12 used columns, in the file's order.
    pub(super) fn from_columns(v: [f64; 12]) -> RsgeoRow {
        RsgeoRow {
            y: v[0],
            normal_force: v[1],
            contact_angle: v[2],
            semi_axis_a: v[3],
            semi_axis_b: v[4],
            lateral_distance: v[5],
            rolling_radius: v[6],
            c11: v[7],
            c22: v[8],
            c23: v[9],
            vertical_position: v[10],
            penetration: v[11],
        }
    }

    /// Hertz's constant `C = N0 / q0^{3/2}` (N/m^{3/2}), so that `N = C q^{3/2}`.
    pub fn hertz_constant(&self) -> f64 {
        self.normal_force / (self.penetration * self.penetration.sqrt())
    }

    /// Normal force `N0 (q / q0)^{3/2}` (N) at the penetration `q` (m); zero for `q <= 0`
    /// (no contact). NaN for a NaN `q`.
    pub fn normal_force_at(&self, q: f64) -> f64 {
        if q <= 0.0 {
            return 0.0;
        }
        let s = q / self.penetration;
        self.normal_force * s * s.sqrt()
    }

    /// Semi-axes `(a, b) (N / N0)^{1/3}` (m) at the normal force `n` (N) and the row's
    /// geometry; `(0, 0)` at `n = 0`, `None` for a negative or non-finite force.
    pub fn semi_axes_at(&self, n: f64) -> Option<(f64, f64)> {
        if !(n.is_finite() && n >= 0.0) {
            return None;
        }
        let s = (n / self.normal_force).cbrt();
        Some((self.semi_axis_a * s, self.semi_axis_b * s))
    }
}
