//! The classical linear equations (Wickens) of a conical wheelset with lateral and yaw springs
//! to a frame moving with the track, and their Routh-Hurwitz stability condition:
//!
//! - `m y'' + 2 f11 ((1 + r0 lambda / a) y' / V - psi) + (k_y + W lambda / a) y = 0`
//! - `I_z psi'' + 2 f33 a^2 psi' / V + 2 f33 a lambda y / r0 + k_psi psi = 0`
//!
//! with `k_psi = 2 k_x d^2` and `f11 = f33 = f`. Included beyond the textbook form: the
//! lateral slip of the contact point from the roll rate of the kinematic roll
//! `phi = lambda y / a` (the `r0 lambda / a` term, which the report's creepage keeps, see
//! `crates/rail/tests/wheelset.rs`), and the gravitational stiffness `W lambda / a`. Spin creep
//! coefficients are zero. The spin degree of freedom decouples at linear order: a spin-rate
//! change gives equal longitudinal creep on both wheels (a net longitudinal force, no yaw
//! moment), and the lateral/yaw motion gives antisymmetric creep (no spin torque, the mean
//! rolling radius being `r0` for a cone).

use dycurv_multibody::STANDARD_GRAVITY;

/// A suspended conical wheelset (SI).
#[derive(Debug, Clone, Copy)]
pub struct Wickens {
    /// Mass (kg).
    pub m: f64,
    /// Yaw inertia (kg m^2).
    pub iz: f64,
    /// Creep coefficient `f11 = f33` (N).
    pub f: f64,
    /// Lateral spring (N/m).
    pub ky: f64,
    /// Each of the two longitudinal springs (N/m).
    pub kx: f64,
    /// Their half-spacing (m).
    pub d: f64,
    /// Rolling radius (m).
    pub r0: f64,
    /// Half contact distance (m).
    pub a: f64,
    /// Conicity.
    pub lambda: f64,
}

impl Wickens {
    /// Coefficients `[a4, a3, a2, a1, a0]` of the characteristic polynomial at speed `v`.
    pub fn polynomial(&self, v: f64) -> [f64; 5] {
        let Wickens {
            m,
            iz,
            f,
            ky,
            kx,
            d,
            r0,
            a,
            lambda,
        } = *self;
        let w = m * STANDARD_GRAVITY;
        let cy = 2.0 * f * (1.0 + r0 * lambda / a) / v;
        let ky = ky + w * lambda / a;
        let cpsi = 2.0 * f * a * a / v;
        let kpsi = 2.0 * kx * d * d;
        let kc = 2.0 * f * a * lambda / r0;
        // det [[m s^2 + cy s + ky, -2 f11], [kc, Iz s^2 + cpsi s + kpsi]]
        [
            m * iz,
            m * cpsi + iz * cy,
            m * kpsi + cy * cpsi + iz * ky,
            cy * kpsi + cpsi * ky,
            ky * kpsi + 2.0 * f * kc,
        ]
    }

    /// Routh-Hurwitz margin for the quartic (positive coefficients): stable iff
    /// `a3 a2 a1 - a4 a1^2 - a3^2 a0 > 0`; returned relative to `a3 a2 a1`.
    pub fn hurwitz_margin(&self, v: f64) -> f64 {
        let [a4, a3, a2, a1, a0] = self.polynomial(v);
        assert!([a4, a3, a2, a1, a0].iter().all(|&c| c > 0.0));
        (a3 * a2 * a1 - a4 * a1 * a1 - a3 * a3 * a0) / (a3 * a2 * a1)
    }

    /// The critical speed (m/s) of the Routh-Hurwitz condition.
    pub fn critical_speed(&self) -> f64 {
        bisect(1.0, 1000.0, |v| self.hurwitz_margin(v) > 0.0)
    }
}

/// Bisection for the speed where `stable` turns false (true at `lo`, false at `hi`), to 1e-4
/// relative.
pub fn bisect(mut lo: f64, mut hi: f64, stable: impl Fn(f64) -> bool) -> f64 {
    assert!(stable(lo), "not stable at {lo}");
    assert!(!stable(hi), "not unstable at {hi}");
    while hi - lo > 1e-4 * hi {
        let mid = 0.5 * (lo + hi);
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
