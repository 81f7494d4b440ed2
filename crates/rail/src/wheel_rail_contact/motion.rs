//! The wheelset's motion at its contact patches, shared by the rigid and the elastic contact:
//! the absolute angular velocity and the centre-of-mass velocity in track-frame components, and
//! from them each patch's frame, lever arm and creepages.

use super::Side;
use crate::creep::{ContactFrame, Creepages};
use dycurv_hybrid::EvalError;
use dycurv_multibody::EvalCtx;
use nalgebra::Vector3;

/// The wheelset's motion, formed once per evaluation for all its patches.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WheelsetMotion {
    inv_v: f64,
    w_abs: Vector3<f64>,
    v_cg: Vector3<f64>,
    phi: f64,
    psi: f64,
}

impl WheelsetMotion {
    /// The motion of body `body` in `ctx` (`name` is the element's, for the error).
    pub(crate) fn new(ctx: &EvalCtx<'_>, body: usize, name: &str) -> Result<Self, EvalError> {
        let b = &ctx.bodies[body];
        let f = &b.frame;
        let v = ctx.speed;
        // creepages as `creep::creepages` (reference speed `max(V, 1 mm/s)`), with the
        // reciprocal speed formed once for all patches
        let v_ref = v.max(1e-3);
        if !v_ref.is_finite() {
            return Err(EvalError::Fatal(format!(
                "{name}: reference speed {v} is not finite"
            )));
        }
        let (phi, psi) = (b.q[3], b.q[5]);
        // absolute angular velocity of the wheelset (track-frame components), spin about the
        // yawed and rolled axle a = (-psi, 1, phi)
        let om = b.spin;
        let w_abs = Vector3::new(
            b.v[3] + v * f.bank_ds - psi * om,
            om,
            b.v[5] + v * f.kappa + phi * om,
        );
        // inertial velocity of the centre of mass, track-frame components
        let h_cg = b.height + b.q[2];
        let v_cg = Vector3::new(
            v * (1.0 - f.kappa * b.q[1]),
            b.v[1] - v * f.bank_ds * h_cg,
            b.v[2] + v * f.bank_ds * (b.q[1] - f.bank_axis_y),
        );
        Ok(WheelsetMotion {
            inv_v: 1.0 / v_ref,
            w_abs,
            v_cg,
            phi,
            psi,
        })
    }

    /// Frame, lever arm from the centre of mass and creepages of a patch of wheel `side` at
    /// contact angle `delta` (relative to the axle, positive where the wheel rises towards its
    /// flange) and contact point `(y, z)` relative to the wheelset centre.
    #[inline]
    pub(crate) fn patch(
        &self,
        side: Side,
        delta: f64,
        y: f64,
        z: f64,
    ) -> (ContactFrame, Vector3<f64>, Creepages) {
        // contact angle in the track frame and the patch frame (report Fig. A.4)
        let angle = match side {
            Side::Left => delta + self.phi,
            Side::Right => -(delta - self.phi),
        };
        let frame = ContactFrame::rotated_about_x(angle);
        let n = frame.normal;
        // contact point relative to the centre of mass: yawed lever plus the longitudinal
        // shift of the contact point with yaw (report Fig. A.6: r psi tan(delta + phi))
        let dx = z * self.psi * n.y / n.z;
        let rho = Vector3::new(-self.psi * y + dx, y, z);
        let v_rel = self.v_cg + self.w_abs.cross(&rho);
        let xi = Creepages {
            xi_x: v_rel.dot(&frame.longitudinal) * self.inv_v,
            xi_y: v_rel.dot(&frame.lateral) * self.inv_v,
            xi_sp: self.w_abs.dot(&frame.normal) * self.inv_v,
        };
        (frame, rho, xi)
    }
}
