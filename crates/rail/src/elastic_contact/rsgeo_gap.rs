//! A wheelset geometry from a DYTSI contact table (`RSGEO.dat`,
//! [`crate::contact_geometry::RsgeoTable`]) for the elastic contact: one patch per wheel whose
//! normal force, ellipse and Kalker coefficients are the table's at the wheel's lateral
//! displacement, as DYTSI computes them (issue #21).
//!
//! # The penetration
//! A row gives the contact of the left wheel at the wheelset's lateral displacement `y` (the
//! right wheel uses the row at `-y`) in the table's static state: normal force `N0`, static
//! penetration `q0`, contact angle `delta`, rolling radius `r` and the lateral distance `a_w`
//! from the wheelset centre to the contact point. The wheelset's height `z` (up) and roll `phi`
//! (positive raises the left wheel) are measured from that static state, and the change of
//! penetration of wheel `s` (`+1` left, `-1` right) is DYTSI's (`WheelSetComponent::dynamic_aux`,
//! rewritten for both wheels with `phi_s = s phi`):
//!
//! ```text
//! dq = -u(phi_s) sin(delta + phi_s) - (z + phi_s a_w) cos(delta + phi_s)
//! u(p) = (r - a_w tan p) sin p + a_w / cos p - a_w - p r        (second order in p)
//! N = N0 (1 + dq / q0)^{3/2}                                    (zero once dq <= -q0)
//! ```
//!
//! In the elastic element's terms ([`super::element`]), whose approach is
//! `d = -(gap + z) cos(delta + phi_s)`, this is the gap
//! `gap = -q0 / cos(delta + phi_s) + u tan(delta + phi_s) + phi_s a_w`, and the Hertz constant
//! `N0 / q0^{3/2}` ([`super::HertzLaw::Tabulated`]), so that `d = q0 + dq`.
//!
//! Named approximations (DYTSI's, kept so that both programs solve the same equations):
//! - the wheelset's height and roll are measured from the table's static state at each `y`
//!   (the rigid kinematic rise and roll of the profiles are not separate: they are in the
//!   table's `N0`, `delta` and `r` at `y`);
//! - one contact point per wheel: the flange contact is the table's row past the angle jump,
//!   not a second patch;
//! - the contact point is the table's (lateral distance, rolling radius) turned with the
//!   wheelset's roll (it stays on the same wheel circle, so that the roll, like the height,
//!   leaves the rolling radius the undeformed wheel's);
//! - the ellipse scales as `(N / N0)^{1/3}` with the table's Kalker coefficients at `y`:
//!   `f33 = G a b C11`, `f11 = G a b C22`, `f12 = G (a b)^{3/2} C23`, `f22 = 0`;
//! - the gap's partials in `e` are central differences over 1e-7 m (they enter only the
//!   approach rate, used by a contact damping).

use super::geometry::{ElasticGeometry, GapPoint, TabulatedPatch};
use crate::contact_geometry::{RsgeoRow, RsgeoTable};
use crate::wheel_rail_contact::{GeometryLookupError, PointGeometry, Side, WheelsetGeometry};
use std::sync::Arc;

/// Step of the central differences in the lateral excursion (m).
const DE: f64 = 1e-7;

/// A wheelset's contact geometry from an RSGEO table (see the module docs).
#[derive(Debug, Clone)]
pub struct RsgeoGeometry {
    table: Arc<RsgeoTable>,
    shear_modulus: f64,
    spin_moment: bool,
}

impl RsgeoGeometry {
    /// The geometry of `table`, its Kalker coefficients scaled with `shear_modulus` (Pa), with
    /// or without the creep law's spin moment.
    pub fn new(table: RsgeoTable, shear_modulus: f64, spin_moment: bool) -> Self {
        RsgeoGeometry {
            table: Arc::new(table),
            shear_modulus,
            spin_moment,
        }
    }

    /// The table.
    pub fn table(&self) -> &RsgeoTable {
        &self.table
    }

    fn row(&self, side: Side, e: f64) -> Result<RsgeoRow, GeometryLookupError> {
        match side {
            Side::Left => self.table.left(e),
            Side::Right => self.table.right(e),
        }
        .map_err(|err| GeometryLookupError(err.to_string()))
    }

    /// The gap of the module docs for `row`, wheel sign `s` and roll `phi`.
    fn gap(row: &RsgeoRow, s: f64, phi: f64) -> f64 {
        let p = s * phi;
        let (r, aw) = (row.rolling_radius, row.lateral_distance);
        let u = (r - aw * p.tan()) * p.sin() + aw / p.cos() - aw - p * r;
        let t = row.contact_angle + p;
        -row.penetration / t.cos() + u * t.tan() + p * aw
    }
}

impl WheelsetGeometry for RsgeoGeometry {
    /// The table's contact point at the static load (one point per wheel).
    fn tread(&self, side: Side, e: f64) -> Result<PointGeometry, GeometryLookupError> {
        let row = self.row(side, e)?;
        Ok(PointGeometry {
            r: row.rolling_radius,
            delta: row.contact_angle,
            y: side.sign() * row.lateral_distance,
            z: -row.rolling_radius,
        })
    }
    fn flange(&self, _side: Side, _e: f64) -> Option<Result<PointGeometry, GeometryLookupError>> {
        None
    }
    fn flange_clearance(&self, _side: Side) -> Option<f64> {
        None
    }
    fn roll(&self, _flange_only: Option<Side>, _e: f64) -> Result<(f64, f64), GeometryLookupError> {
        Err(no_rigid())
    }
    fn height(
        &self,
        _flange_only: Option<Side>,
        _e: f64,
    ) -> Result<(f64, f64), GeometryLookupError> {
        Err(no_rigid())
    }
    fn elastic(&self) -> Result<Arc<dyn ElasticGeometry>, String> {
        Ok(Arc::new(self.clone()))
    }
}

fn no_rigid() -> GeometryLookupError {
    GeometryLookupError(
        "an RSGEO table tabulates the elastic (penetration) contact only, not the rigid \
         contact's roll and height: use `normal: Elastic((hertz: Tabulated))`"
            .into(),
    )
}

impl ElasticGeometry for RsgeoGeometry {
    fn regions(&self) -> usize {
        1
    }

    fn gap_point(
        &self,
        side: Side,
        region: usize,
        e: f64,
        phi: f64,
    ) -> Result<GapPoint, GeometryLookupError> {
        if region != 0 {
            return Err(GeometryLookupError(format!(
                "an RSGEO table has one contact region per wheel, not region {region}"
            )));
        }
        let s = side.sign();
        let row = self.row(side, e)?;
        let gap = Self::gap(&row, s, phi);
        let (lo, hi) = self.table.y_range();
        let (emin, emax) = if side == Side::Left {
            (lo, hi)
        } else {
            (-hi, -lo)
        };
        // one-sided at the table's ends
        let (ea, eb) = ((e - DE).max(emin), (e + DE).min(emax));
        let dgap_de = if eb > ea {
            (Self::gap(&self.row(side, eb)?, s, phi) - Self::gap(&self.row(side, ea)?, s, phi))
                / (eb - ea)
        } else {
            0.0
        };
        let dp = 1e-7;
        let dgap_dphi = (Self::gap(&row, s, phi + dp) - Self::gap(&row, s, phi - dp)) / (2.0 * dp);
        // the table's contact point (lateral distance, rolling radius) turned with the
        // wheelset's roll: it stays on the same wheel circle, so that the roll does not
        // change the rolling radius (the radius is the undeformed wheel's, as DYTSI's, and as
        // a change of height leaves it too), and its lateral place is DYTSI's `a_w + r phi`
        let (sp, cp) = phi.sin_cos();
        let (aw, r) = (s * row.lateral_distance, row.rolling_radius);
        Ok(GapPoint {
            gap,
            dgap_de,
            dgap_dphi,
            y: aw * cp + r * sp,
            z: aw * sp - r * cp,
            delta: row.contact_angle,
            r: row.rolling_radius,
            curvatures: None,
            tabulated: Some(TabulatedPatch {
                normal_force: row.normal_force,
                penetration: row.penetration,
                semi_axes: (row.semi_axis_a, row.semi_axis_b),
                kalker: (row.c11, row.c22, row.c23),
                shear_modulus: self.shear_modulus,
                spin_moment: self.spin_moment,
            }),
        })
    }

    fn nominal_radius(&self) -> f64 {
        self.table
            .left(0.0)
            .map(|r| r.rolling_radius)
            .unwrap_or(f64::NAN)
    }

    fn range(&self) -> ((f64, f64), (f64, f64)) {
        let (lo, hi) = self.table.y_range();
        // both wheels must be inside: the left at e, the right at -e
        ((lo.max(-hi), hi.min(-lo)), (-0.1, 0.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> RsgeoTable {
        // two rows 1 mm apart, constant values: N0 60 kN, q0 70 um, delta 0.02, a, b 6 mm,
        // lateral distance 0.75 m, r 0.425 m
        let text = "#\n\"y\"\t\"N\"\t\"d\"\t\"a\"\t\"b\"\t\"l\"\t\"r\"\t\"c11\"\t\"c22\"\t\"c23\"\t\"z\"\t\"q\"\t\"x\"\n\
            -1e-3 6e4 0.02 6e-3 6e-3 0.75 0.425 4 3.5 1.4 0 7e-5 0\n\
            1e-3 6e4 0.02 6e-3 6e-3 0.75 0.425 4 3.5 1.4 0 7e-5 0\n";
        RsgeoTable::parse(text, std::path::Path::new("t.dat")).unwrap()
    }

    /// At the static state the approach is the table's q0 on both wheels; a rise `z` lowers it
    /// by `z cos(delta)`, a roll by `phi a_w cos(delta)` on the raised wheel.
    #[test]
    fn approach_is_the_static_penetration_plus_dytsi_dq() {
        let g = RsgeoGeometry::new(table(), 8e10, false);
        for side in Side::BOTH {
            let p = g.gap_point(side, 0, 0.0, 0.0).unwrap();
            let d = -p.gap * p.delta.cos();
            assert!((d - 7e-5).abs() < 1e-15, "{d}");
            assert_eq!(p.y, side.sign() * 0.75);
        }
        let (z, phi) = (1e-5, 1e-5);
        let l = g.gap_point(Side::Left, 0, 0.0, phi).unwrap();
        let c = (0.02f64 + phi).cos();
        let d = -(l.gap + z) * c;
        // DYTSI: q0 - u sin - (z + phi a_w) cos, u of second order
        let expect = 7e-5 - (z + phi * 0.75) * c;
        assert!((d - expect).abs() < 1e-11, "{d} vs {expect}");
        assert!((l.dgap_dphi - 0.75).abs() < 1e-3, "{}", l.dgap_dphi);
    }

    #[test]
    fn it_has_no_rigid_contact() {
        let g = RsgeoGeometry::new(table(), 8e10, false);
        assert!(g.roll(None, 0.0).is_err() && g.height(None, 0.0).is_err());
        assert!(g.gap_point(Side::Left, 1, 0.0, 0.0).is_err());
        assert!(g.gap_point(Side::Left, 0, 2e-3, 0.0).is_err());
        assert_eq!(ElasticGeometry::nominal_radius(&g), 0.425);
    }
}
