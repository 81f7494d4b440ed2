//! The two wheelset geometries of the rigid contact besides a user's own: conical wheels on
//! knife-edge rails ([`ConicalGeometry`]), and the contact-geometry preprocessor's tables
//! ([`crate::contact_geometry::ContactTables`]) as a [`WheelsetGeometry`].

use super::{GeometryLookupError, PointGeometry, Side, WheelsetGeometry};
use crate::elastic_contact::{ConicalGap, ElasticGeometry};
use std::sync::Arc;

/// Contact geometry of conical wheels on knife-edge rails, with an optional steep flange cone
/// (a two-conicity profile in the manner of Marcotte et al., report 1.3). Linearised in the
/// excursion; for tests and quick studies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConicalGeometry {
    /// Centred rolling radius (m).
    pub r0: f64,
    /// Half the lateral distance between the contact points (m).
    pub a: f64,
    /// Tread conicity.
    pub lambda: f64,
    /// Optional flange: `(clearance y_fc, flange contact angle, radius of the flange point
    /// above the tread point at the clearance, lateral inboard offset of the flange point)`.
    pub flange: Option<(f64, f64, f64, f64)>,
}

impl WheelsetGeometry for ConicalGeometry {
    fn tread(&self, side: Side, e: f64) -> Result<PointGeometry, GeometryLookupError> {
        let s = side.sign();
        // knife-edge rails at fixed height: the contact points stay at rail level, r0 below the
        // centre (the wheelset's roll tilts the axle so that the radius difference appears
        // through the rolled spin axis)
        Ok(PointGeometry {
            r: self.r0 + s * self.lambda * e,
            delta: self.lambda.atan(),
            y: s * self.a - e,
            z: -self.r0,
        })
    }
    fn flange(&self, side: Side, e: f64) -> Option<Result<PointGeometry, GeometryLookupError>> {
        let (yfc, ang, dr, dy) = self.flange?;
        let s = side.sign();
        let over = s * e - yfc;
        let r = self.r0 + self.lambda * yfc + dr + ang.tan() * over;
        // the flange point lies `dr` below the tread point (on the rail's gauge face)
        Some(Ok(PointGeometry {
            r,
            delta: ang,
            y: s * (self.a - dy) - e,
            z: -self.r0 - dr,
        }))
    }
    fn flange_clearance(&self, _side: Side) -> Option<f64> {
        self.flange.map(|f| f.0)
    }
    /// The conical gap of the same cones, its range 50 mm and 50 mrad; no curvatures (knife-edge
    /// rails), so its Hertz law must be a fixed one.
    fn elastic(&self) -> Result<Arc<dyn ElasticGeometry>, String> {
        Ok(Arc::new(ConicalGap {
            r0: self.r0,
            a: self.a,
            lambda: self.lambda,
            flange: self.flange,
            rail_crown_radius: None,
            limits: (0.05, 0.05),
        }))
    }
    fn roll(&self, flange_only: Option<Side>, e: f64) -> Result<(f64, f64), GeometryLookupError> {
        match (flange_only, self.flange) {
            (Some(side), Some((yfc, ang, _, _))) => {
                // tread of the other wheel drops by lambda |e|, the flanging wheel climbs its flange
                let s = side.sign();
                let climb = self.lambda * yfc + ang.tan() * (s * e - yfc);
                let drop = self.lambda * s * e;
                Ok((
                    s * (climb + drop) / (2.0 * self.a),
                    (ang.tan() + self.lambda) / (2.0 * self.a),
                ))
            }
            _ => Ok((self.lambda * e / self.a, self.lambda / self.a)),
        }
    }
    fn height(
        &self,
        _flange_only: Option<Side>,
        _e: f64,
    ) -> Result<(f64, f64), GeometryLookupError> {
        Ok((0.0, 0.0))
    }
}

impl WheelsetGeometry for crate::contact_geometry::ContactTables {
    #[inline]
    fn tread(&self, side: Side, e: f64) -> Result<PointGeometry, GeometryLookupError> {
        let v = match side {
            Side::Left => self.left().tread(e),
            Side::Right => self.right().tread(e),
        };
        v.map(|p| PointGeometry {
            r: p.r,
            delta: p.delta,
            y: p.y,
            z: p.z,
        })
        .map_err(|e| GeometryLookupError(e.to_string()))
    }
    #[inline]
    fn flange(&self, side: Side, e: f64) -> Option<Result<PointGeometry, GeometryLookupError>> {
        let v = match side {
            Side::Left => self.left().flange(e),
            Side::Right => self.right().flange(e),
        };
        match v {
            Ok(None) => None,
            Ok(Some(p)) => Some(Ok(PointGeometry {
                r: p.r,
                delta: p.delta,
                y: p.y,
                z: p.z,
            })),
            Err(err) => Some(Err(GeometryLookupError(err.to_string()))),
        }
    }
    fn flange_clearance(&self, side: Side) -> Option<f64> {
        match side {
            Side::Left => self.flange_clearance_left(),
            Side::Right => self.flange_clearance_right(),
        }
    }
    #[inline]
    fn roll(&self, flange_only: Option<Side>, e: f64) -> Result<(f64, f64), GeometryLookupError> {
        self.roll_in(geometry_mode(flange_only), e)
            .map(|v| (v.value, v.d_de))
            .map_err(|e| GeometryLookupError(e.to_string()))
    }
    #[inline]
    fn height(&self, flange_only: Option<Side>, e: f64) -> Result<(f64, f64), GeometryLookupError> {
        self.z_in(geometry_mode(flange_only), e)
            .map(|v| (v.value, v.d_de))
            .map_err(|e| GeometryLookupError(e.to_string()))
    }
    #[inline]
    fn roll_height(
        &self,
        flange_only: Option<Side>,
        e: f64,
    ) -> Result<((f64, f64), (f64, f64)), GeometryLookupError> {
        self.roll_z_in(geometry_mode(flange_only), e)
            .map(|(r, z)| ((r.value, r.d_de), (z.value, z.d_de)))
            .map_err(|e| GeometryLookupError(e.to_string()))
    }
}

fn geometry_mode(flange_only: Option<Side>) -> crate::contact_geometry::ContactMode {
    use crate::contact_geometry::ContactMode;
    match flange_only {
        None => ContactMode::Tread,
        Some(Side::Left) => ContactMode::LeftFlange,
        Some(Side::Right) => ContactMode::RightFlange,
    }
}
