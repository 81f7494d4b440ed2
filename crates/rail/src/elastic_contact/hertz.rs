//! The normal force of an elastic contact patch: Hertz's law `N = C d^{3/2}` on the normal
//! approach `d`, with the constant `C` from the patch's curvatures and the elastic constants
//! (or given), and Hunt and Crossley's damping.
//!
//! # Hertz's constant from the curvatures
//! For the curvature sums `c_l` (rolling direction) and `c_t` (lateral) of the two bodies and
//! the contact modulus `E*`, Hertz's solution scales as (Johnson, *Contact Mechanics*, 1985,
//! sec. 4.2): semi-axes `a, b = L f_a(r), L f_b(r)` with `L = (N / (E* c_l))^{1/3}`, approach
//! `d = (N / E*)^{2/3} c_l^{1/3} f_d(r)`, where the shape functions depend only on the ratio
//! `r = c_t / c_l`. Hence `C = N / d^{3/2} = E* c_l^{-1/2} f_d(r)^{-3/2}`. The approach of the
//! elliptical contact is `d = 3 N K(m) / (2 pi a_maj E*)` with `m = 1 - (a_min / a_maj)^2`
//! (Johnson eq. 4.40 with `p0 = 3N / (2 pi a b)`; for the circle `d = a^2 / R`).
//!
//! [`ShapeTable`] tabulates `ln f_a, ln f_b, ln f_d` against `ln r` once (from
//! [`crate::creep::hertz_contact`] and the complete elliptic integral), every 1/100 in `ln r`
//! over `r` in `[1e-3, 1e3]`, and interpolates linearly (relative error below 2e-6, measured
//! in the tests against the direct solution). Named limit: a curvature ratio outside that
//! range (a nearly conformal or knife-edge patch) is an error of the evaluation, not clamped.

use crate::creep::{complete_elliptic_integrals, hertz_contact, ContactCurvatures, Material};
use std::f64::consts::PI;
use std::sync::OnceLock;

/// Smallest and largest tabulated `ln(c_t / c_l)`.
const LN_RATIO_MAX: f64 = 6.907_755_278_982_137; // ln 1000
/// Nodes per unit of `ln r`.
const NODES_PER_UNIT: f64 = 100.0;

/// Hertz's shape functions against the curvature ratio (see the module docs).
pub struct ShapeTable {
    rows: Vec<[f64; 3]>,
}

/// Semi-axes and approach of the Hertz contact at unit load, unit contact modulus and unit
/// longitudinal curvature sum, for the lateral sum `ratio`: `(f_a, f_b, f_d)`.
fn unit_shape(ratio: f64) -> Option<[f64; 3]> {
    // E* = E / (2 (1 - nu^2)) = 1
    let material = Material {
        youngs_modulus: 2.0,
        poisson_ratio: 0.0,
    };
    let c = ContactCurvatures {
        longitudinal: 1.0,
        lateral: ratio,
    };
    let h = hertz_contact(&c, &material, 1.0).ok()?;
    let (amaj, amin) = if h.a >= h.b { (h.a, h.b) } else { (h.b, h.a) };
    let g = amin / amaj;
    let (k, _) = complete_elliptic_integrals(1.0 - g * g);
    let d = 3.0 * k / (2.0 * PI * amaj);
    Some([h.a, h.b, d])
}

impl ShapeTable {
    /// The table, built on first use.
    pub fn get() -> &'static ShapeTable {
        static TABLE: OnceLock<ShapeTable> = OnceLock::new();
        TABLE.get_or_init(|| {
            let n = (2.0 * LN_RATIO_MAX * NODES_PER_UNIT).ceil() as usize + 1;
            let h = 2.0 * LN_RATIO_MAX / (n - 1) as f64;
            let rows = (0..n)
                .map(|i| {
                    let lr = -LN_RATIO_MAX + h * i as f64;
                    // the ratios of the table are all Hertzian: the solution exists
                    let f = unit_shape(lr.exp()).unwrap_or([1.0; 3]);
                    [f[0].ln(), f[1].ln(), f[2].ln()]
                })
                .collect();
            ShapeTable { rows }
        })
    }

    /// `(f_a, f_b, f_d)` at the curvature ratio `ratio = c_t / c_l`; `None` outside
    /// `[1e-3, 1e3]` or for a non-positive or non-finite ratio.
    pub fn shape(&self, ratio: f64) -> Option<[f64; 3]> {
        if !(ratio.is_finite() && ratio > 0.0) {
            return None;
        }
        let lr = ratio.ln();
        if lr.abs() > LN_RATIO_MAX {
            return None;
        }
        let n = self.rows.len();
        let h = 2.0 * LN_RATIO_MAX / (n - 1) as f64;
        let x = (lr + LN_RATIO_MAX) / h;
        let i = (x.floor() as usize).min(n - 2);
        let t = x - i as f64;
        let (p, q) = (&self.rows[i], &self.rows[i + 1]);
        Some([0, 1, 2].map(|k| (p[k] + t * (q[k] - p[k])).exp()))
    }
}

/// How a patch's Hertz constant is found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HertzLaw {
    /// From the patch's curvatures (rolling radius and contact angle lengthwise, wheel and
    /// rail profile curvatures across) and the elastic constants of wheel and rail.
    Curvatures(Material),
    /// A fixed law through one point: `N = load (d / approach)^{3/2}` (N, m).
    Fixed {
        /// Normal force (N) at `approach`.
        load: f64,
        /// Normal approach (m) at `load`.
        approach: f64,
    },
    /// Each patch's law through its contact table's static point, `N = N0 (d / q0)^{3/2}`,
    /// with the table's ellipse scaled as `(N / N0)^{1/3}` (an RSGEO table,
    /// [`super::rsgeo_gap`]); [`PatchStiffness::tabulated`].
    Tabulated,
}

/// Hertz's constant of a patch and, where the curvatures are known, what its semi-axes need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchStiffness {
    /// `C` in `N = C d^{3/2}` (N/m^1.5).
    pub constant: f64,
    /// `(E* c_l, f_a, f_b)`: the semi-axes at load `N` are `(N / (E* c_l))^{1/3} (f_a, f_b)`.
    pub ellipse: Option<(f64, f64, f64)>,
}

impl PatchStiffness {
    /// The stiffness of a tabulated patch, times `scale`: `C = N0 / q0^{3/2}` and the ellipse
    /// `(a0, b0) (N / N0)^{1/3}`.
    pub fn tabulated(t: &super::geometry::TabulatedPatch, scale: f64) -> PatchStiffness {
        PatchStiffness {
            constant: scale * t.normal_force / (t.penetration * t.penetration.sqrt()),
            ellipse: Some((t.normal_force, t.semi_axes.0, t.semi_axes.1)),
        }
    }

    /// Semi-axes `(a, b)` (m) at normal force `n` (N, > 0), where known.
    pub fn semi_axes(&self, n: f64) -> Option<(f64, f64)> {
        let (ec, fa, fb) = self.ellipse?;
        (n > 0.0).then(|| {
            let l = (n / ec).cbrt();
            (l * fa, l * fb)
        })
    }
}

impl HertzLaw {
    /// The patch's Hertz constant at rolling radius `r`, contact angle `delta` (relative to
    /// the axle) and lateral profile curvatures `curvatures` (wheel, rail; convex positive),
    /// times `scale`. An error (a message) for a law from curvatures where they are unknown
    /// or not Hertzian.
    pub fn stiffness(
        &self,
        r: f64,
        delta: f64,
        curvatures: Option<(f64, f64)>,
        scale: f64,
    ) -> Result<PatchStiffness, String> {
        match *self {
            HertzLaw::Tabulated => Err("`hertz: Tabulated` needs a contact table (an RSGEO \
                                        geometry) that gives the patch's static load and \
                                        penetration"
                .to_string()),
            HertzLaw::Fixed { load, approach } => Ok(PatchStiffness {
                constant: scale * load / approach.powf(1.5),
                ellipse: None,
            }),
            HertzLaw::Curvatures(m) => {
                let (kw, kr) = curvatures.ok_or_else(|| {
                    "the contact geometry gives no profile curvatures for a Hertz law from \
                     curvatures (use a fixed law)"
                        .to_string()
                })?;
                let cl = delta.cos() / r;
                let ct = kw + kr;
                let ratio = ct / cl;
                let f = ShapeTable::get().shape(ratio).ok_or_else(|| {
                    format!(
                        "curvature sums (rolling {cl} 1/m, lateral {ct} 1/m) outside Hertz's \
                         tabulated range (ratio 1e-3 .. 1e3): a conformal or concave patch"
                    )
                })?;
                let es = m.contact_modulus();
                Ok(PatchStiffness {
                    constant: scale * es / (cl.sqrt() * f[2].powf(1.5)),
                    ellipse: Some((es * cl, f[0], f[1])),
                })
            }
        }
    }
}

/// Hertz's law with Hunt and Crossley's damping, `N = C d^{3/2} (1 + alpha d')`, on the normal
/// approach `d` (m) and its rate `d'` (m/s); continued oddly, `-C |d|^{3/2}`, for `d < 0` so
/// that the contact mode's switching function (the approach) has a clean root where an event
/// locator overshoots it. The force falls to zero with the approach, so contact loss and onset
/// are both located at `d = 0`; it pulls only where `1 + alpha d' < 0`, which the contact
/// element guards as its own event.
#[inline]
pub fn hunt_crossley(c: f64, alpha: f64, d: f64, d_rate: f64) -> f64 {
    c * d.signum() * d.abs().powf(1.5) * (1.0 + alpha * d_rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The circle: `d = (9 N^2 / (16 E*^2 R))^{1/3}` with `1/R = c` (Johnson eq. 4.23).
    #[test]
    fn circular_contact_matches_the_closed_form() {
        let m = Material {
            youngs_modulus: 2.1e11,
            poisson_ratio: 0.3,
        };
        let r = 0.46;
        let s = HertzLaw::Curvatures(m)
            .stiffness(r, 0.0, Some((0.0, 1.0 / r)), 1.0)
            .unwrap();
        let es = m.contact_modulus();
        for n in [1e4, 6e4, 1.2e5] {
            let d = (9.0 * n * n / (16.0 * es * es * r)).cbrt();
            let dn = (n / s.constant).powf(2.0 / 3.0);
            assert!((dn / d - 1.0).abs() < 1e-5, "{n}: {dn} vs {d}");
            // a = (3 N R / (4 E*))^{1/3}
            let a = (3.0 * n * r / (4.0 * es)).cbrt();
            let (aa, bb) = s.semi_axes(n).unwrap();
            assert!((aa / a - 1.0).abs() < 1e-5 && (bb / a - 1.0).abs() < 1e-5);
        }
    }

    /// Off the nodes the table agrees with the direct solution.
    #[test]
    fn table_interpolation_is_accurate() {
        let t = ShapeTable::get();
        let mut worst: f64 = 0.0;
        for i in 0..400 {
            let ratio = (-6.8 + 0.034 * i as f64 + 0.0037).exp();
            let f = t.shape(ratio).unwrap();
            let g = unit_shape(ratio).unwrap();
            for k in 0..3 {
                worst = worst.max((f[k] / g[k] - 1.0).abs());
            }
        }
        assert!(worst < 2e-6, "worst relative error {worst}");
        assert!(t.shape(2e3).is_none() && t.shape(-1.0).is_none());
    }

    /// Elliptical contact: the approach equals Greenwood's approximation (Johnson 1985,
    /// eq. 4.37-4.39): `d = (9 N^2 / (16 E*^2 R_e))^{1/3} F_2` with `R_e = sqrt(R' R'')` and
    /// `F_2 = 1 - ((R'/R'')^0.0602 - 1)^1.456`, which Johnson quotes as accurate to a few
    /// tenths of a percent for moderate ratios.
    #[test]
    fn elliptical_approach_is_near_the_equivalent_sphere() {
        let m = Material {
            youngs_modulus: 2.1e11,
            poisson_ratio: 0.3,
        };
        let (r, rail) = (0.46, 0.3);
        let s = HertzLaw::Curvatures(m)
            .stiffness(r, 0.0, Some((0.0, 1.0 / rail)), 1.0)
            .unwrap();
        let n = 6e4;
        let es = m.contact_modulus();
        let (a_rel, b_rel) = (0.5 / r, 0.5 / rail);
        let re = 0.5 / (a_rel * b_rel).sqrt();
        let f2 = 1.0 - ((r / rail).powf(0.0602) - 1.0).powf(1.456);
        let d_greenwood = (9.0 * n * n / (16.0 * es * es * re)).cbrt() * f2;
        let d = (n / s.constant).powf(2.0 / 3.0);
        assert!((d / d_greenwood - 1.0).abs() < 5e-3, "{d} vs {d_greenwood}");
    }

    #[test]
    fn hunt_crossley_is_odd_and_damped() {
        // 2 (1e-4)^1.5 = 2e-6, the rate without effect when alpha = 0
        assert!((hunt_crossley(2.0, 0.0, 1e-4, 5.0) - 2e-6).abs() < 1e-18);
        assert!((hunt_crossley(2.0, 0.0, -1e-4, 0.0) + 2e-6).abs() < 1e-18);
        assert!(hunt_crossley(2.0, 0.5, 1e-4, 1.0) > hunt_crossley(2.0, 0.0, 1e-4, 1.0));
    }
}
