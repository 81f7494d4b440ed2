//! The undeformed geometry an elastic contact needs: for each wheel and each patch region of
//! its profile (tread, and flange for a two-point pair), the vertical gap between the wheel and
//! its rail as a function of the wheel's lateral excursion and the wheelset's roll, with the
//! contact point's position, angle, rolling radius and profile curvatures.
//!
//! # Convention
//! For wheel `side` (track frame: `y` positive left, `z` up), with the wheel's net lateral
//! excursion `e = y_wheelset - y_rail(side)` and the wheelset roll `phi` relative to the track
//! plane (positive raises the left wheel), [`GapPoint::gap`] is the vertical distance from the
//! rail surface up to the lowest point of the wheel's region when the wheelset centre sits at
//! its *reference height*: the height of the centred rigid contact (`e = 0`, `phi = 0`, both
//! tread gaps zero). With the wheelset displaced by `z` (up) from that height and the rail by
//! `z_rail`, the gap is `gap + z - z_rail`; negative is an interpenetration. Named
//! approximation: the vertical cross-section through the axle (no yaw lead of the contact
//! point), as for the rigid geometry.

use crate::wheel_rail_contact::{GeometryLookupError, Side};

/// The undeformed geometry of one patch region at one `(e, phi)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapPoint {
    /// Vertical gap at the reference height (m; see the module docs).
    pub gap: f64,
    /// Its partial derivative with respect to the excursion `e` (dimensionless).
    pub dgap_de: f64,
    /// Its partial derivative with respect to the roll `phi` (m/rad).
    pub dgap_dphi: f64,
    /// Lateral position of the contact point (the gap's minimiser) relative to the wheelset
    /// centre, track frame (m), as [`crate::wheel_rail_contact::PointGeometry::y`].
    pub y: f64,
    /// Its vertical position relative to the wheelset centre (m, about `-r`).
    pub z: f64,
    /// Contact angle relative to the wheelset axis (rad), positive where the wheel surface
    /// rises towards its flange, as [`crate::wheel_rail_contact::PointGeometry::delta`].
    pub delta: f64,
    /// Rolling radius (m).
    pub r: f64,
    /// Lateral profile curvatures of wheel and rail at the point (1/m, convex positive), where
    /// the geometry knows them (`None` for a conical wheel on a knife-edge rail).
    pub curvatures: Option<(f64, f64)>,
    /// The patch's tabulated contact data, where the geometry is a contact table that gives
    /// them (an RSGEO table, [`super::rsgeo_gap`]); `None` for a geometry from profiles.
    pub tabulated: Option<TabulatedPatch>,
}

/// A patch's contact data as a contact table gives them at the static load: the Hertz law
/// through the static point and the ellipse and Kalker coefficients there
/// ([`super::rsgeo_gap`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TabulatedPatch {
    /// Static normal force `N0` (N).
    pub normal_force: f64,
    /// Static penetration `q0` (m): `N = N0 (d / q0)^{3/2}`.
    pub penetration: f64,
    /// Semi-axes `(a, b)` at `N0` (m), scaling as `(N / N0)^{1/3}`.
    pub semi_axes: (f64, f64),
    /// Kalker's `C11`, `C22`, `C23`.
    pub kalker: (f64, f64, f64),
    /// Shear modulus the coefficients are scaled with (Pa).
    pub shear_modulus: f64,
    /// Whether the creep law's spin moment is applied (DYTSI applies none).
    pub spin_moment: bool,
}

/// Undeformed wheel/rail gap geometry of a wheelset (see the module docs).
pub trait ElasticGeometry: Send + Sync {
    /// Number of patch regions per wheel: 1 (single-point pair) or 2 (tread `0`, flange `1`).
    fn regions(&self) -> usize;
    /// The gap geometry of region `region` of wheel `side` at excursion `e` (m) and roll `phi`
    /// (rad). Continuous with a continuous first derivative in `(e, phi)` (so that a contact
    /// onset is a clean root of the gap). An error outside the tabulated range.
    fn gap_point(
        &self,
        side: Side,
        region: usize,
        e: f64,
        phi: f64,
    ) -> Result<GapPoint, GeometryLookupError>;
    /// Nominal (centred) rolling radius (m).
    fn nominal_radius(&self) -> f64;
    /// The range of excursions and of rolls it covers: `((e_min, e_max), (phi_min, phi_max))`.
    fn range(&self) -> ((f64, f64), (f64, f64));
}

/// Conical wheels on knife-edge rails, with an optional flange cone: the elastic counterpart
/// of [`crate::wheel_rail_contact::ConicalGeometry`] (same parameters, same rigid contact:
/// both tread gaps vanish at `z = 0`, `phi = lambda e / a`).
///
/// Tread gap of wheel `s = +1` (left) / `-1` (right): `-s lambda e + s a phi`, contact point at
/// `y = s a - e`, `z = -r0`; flange gap
/// `-(s e - y_fc) tan(g_f) + (a - dy) (s phi - lambda y_fc / a)`, zero with the tread gap at
/// the rigid rest at the clearance (`s e = y_fc`, `phi = lambda e / a`), contact point `dr`
/// below and `dy` inboard of the tread point. Linear in `e` and `phi` (small excursions and rolls,
/// as the rigid conical geometry); the curvatures are those given (a crowned rail of radius
/// `rail_crown_radius` under a straight cone), or unknown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConicalGap {
    /// Centred rolling radius (m).
    pub r0: f64,
    /// Half the lateral distance between the contact points (m).
    pub a: f64,
    /// Tread conicity.
    pub lambda: f64,
    /// Optional flange `(clearance, angle rad, dr, dy)` as in
    /// [`crate::wheel_rail_contact::ConicalGeometry::flange`].
    pub flange: Option<(f64, f64, f64, f64)>,
    /// Crown radius of the rail head (m), if the rail is crowned; the cone is straight.
    pub rail_crown_radius: Option<f64>,
    /// Range of excursions (m) and rolls (rad) accepted, symmetric about zero.
    pub limits: (f64, f64),
}

impl ElasticGeometry for ConicalGap {
    fn regions(&self) -> usize {
        if self.flange.is_some() {
            2
        } else {
            1
        }
    }

    fn gap_point(
        &self,
        side: Side,
        region: usize,
        e: f64,
        phi: f64,
    ) -> Result<GapPoint, GeometryLookupError> {
        let (emax, pmax) = self.limits;
        if !(e.abs() <= emax && phi.abs() <= pmax) {
            return Err(GeometryLookupError(format!(
                "excursion {e} m or roll {phi} rad outside the conical gap's range \
                 (|e| <= {emax} m, |phi| <= {pmax} rad)"
            )));
        }
        let s = if side == Side::Left { 1.0 } else { -1.0 };
        let curvatures = self.rail_crown_radius.map(|rc| (0.0, 1.0 / rc));
        match (region, self.flange) {
            (0, _) => Ok(GapPoint {
                gap: -s * self.lambda * e + s * self.a * phi,
                dgap_de: -s * self.lambda,
                dgap_dphi: s * self.a,
                y: s * self.a - e,
                z: -self.r0,
                delta: self.lambda.atan(),
                r: self.r0 + s * self.lambda * e,
                curvatures,
                tabulated: None,
            }),
            (1, Some((yfc, ang, dr, dy))) => {
                let t = ang.tan();
                Ok(GapPoint {
                    gap: -(s * e - yfc) * t
                        + (self.a - dy) * (s * phi - self.lambda * yfc / self.a),
                    dgap_de: -s * t,
                    dgap_dphi: s * (self.a - dy),
                    y: s * (self.a - dy) - e,
                    z: -self.r0 - dr,
                    delta: ang,
                    r: self.r0 + self.lambda * yfc + dr + t * (s * e - yfc),
                    curvatures,
                    tabulated: None,
                })
            }
            _ => Err(GeometryLookupError(format!(
                "region {region} of a conical wheel with {} region(s)",
                self.regions()
            ))),
        }
    }

    fn nominal_radius(&self) -> f64 {
        self.r0
    }

    fn range(&self) -> ((f64, f64), (f64, f64)) {
        let (e, p) = self.limits;
        ((-e, e), (-p, p))
    }
}
