//! The track as travelled: the designed geometry ([`Track`]) plus its alignment and cross-level
//! irregularities, as the core's moving reference path.
//!
//! The vehicle's bodies are measured in frames that follow this path, so the irregularities
//! reach the model the way the designed curvature and cant do: the rails (and the wheelset
//! frames they are measured in) follow the irregular centre line, the suspension elements
//! between bodies at different stations see the relative pose of the irregular frames, and the
//! frames' accelerations (centripetal, yaw and roll) load every body. No element has to know
//! about irregularities.
//!
//! With `a(s)` the alignment (m, positive left) and `c(s)` the cross-level (m, left rail above
//! right rail), over the lateral distance `2 h` between the rails' contact points:
//!
//! ```text
//! heading   theta = theta_design + a'            curvature  kappa = kappa_design + a''
//! heading integral  = design + a(s) - a(0)        d kappa/ds       = design + a'''
//! bank      phi   = phi_design + c / (2 h)       and its derivatives c', c'' over 2 h
//! ```
//!
//! Named approximations: small irregularity angles (`a'` added to the heading, `c / 2h` to the
//! bank, no arcsine); the cross-level rotates the frame about the designed bank axis (the
//! centre line or the designed low rail), not about the lower rail of the irregular
//! cross-level; irregularities are measured along the designed arc length. A table
//! irregularity is a clamped cubic spline (C2), so heading and curvature stay continuous.

use std::sync::Arc;

use dycurv_multibody::path::PathPoint;
use dycurv_multibody::{Path, RateJump};

use crate::track::Track;

/// A [`Track`] with its irregularities applied (see the module docs).
#[derive(Debug, Clone)]
pub struct IrregularTrack {
    track: Arc<Track>,
    half_distance: f64,
    a0: f64,
    /// Curvature kinks of the alignment (a table's ends): `(s, jump of a'')`, sorted.
    kinks: Vec<(f64, f64)>,
}

impl IrregularTrack {
    /// The track travelled on rails whose contact points are `2 half_distance` apart (m, > 0),
    /// the distance over which the cross-level height turns into a roll angle.
    ///
    /// # Errors
    /// A message naming the value when `half_distance` is not finite and positive.
    pub fn new(track: Arc<Track>, half_distance: f64) -> Result<Self, String> {
        if !(half_distance.is_finite() && half_distance > 0.0) {
            return Err(format!(
                "rail half distance {half_distance} m must be finite and positive"
            ));
        }
        let a0 = track.alignment(0.0);
        // a table's two ends, in order
        let kinks = track.alignment_second_derivative_jumps();
        Ok(IrregularTrack {
            track,
            half_distance,
            a0,
            kinks,
        })
    }

    /// The designed track.
    pub fn track(&self) -> &Arc<Track> {
        &self.track
    }

    #[inline]
    fn bank_irr(&self, s: f64) -> [f64; 4] {
        let c = self.track.cross_level_derivatives(s);
        let k = 0.5 / self.half_distance;
        [c[0] * k, c[1] * k, c[2] * k, c[3] * k]
    }
}

impl Path for IrregularTrack {
    fn heading(&self, s: f64) -> f64 {
        self.track.heading(s) + self.track.alignment_derivatives(s)[1]
    }
    fn heading_integral(&self, s: f64) -> f64 {
        self.track.heading_integral(s) + self.track.alignment(s) - self.a0
    }
    fn curvature(&self, s: f64) -> f64 {
        self.track.curvature(s) + self.track.alignment_derivatives(s)[2]
    }
    fn curvature_ds(&self, s: f64) -> f64 {
        self.track.curvature_ds(s) + self.track.alignment_derivatives(s)[3]
    }
    fn bank(&self, s: f64) -> f64 {
        self.track.bank(s) + self.bank_irr(s)[0]
    }
    fn bank_ds(&self, s: f64) -> f64 {
        self.track.bank_ds(s) + self.bank_irr(s)[1]
    }
    fn bank_ds2(&self, s: f64) -> f64 {
        self.track.bank_ds2(s) + self.bank_irr(s)[2]
    }
    fn bank_axis_y(&self, s: f64) -> f64 {
        self.track.bank_axis_y(s)
    }
    /// The designed track's breakpoints and the ends of an alignment table.
    fn breakpoints(&self, s0: f64, s1: f64) -> Vec<f64> {
        let mut b = self.track.breakpoints(s0, s1);
        b.extend(
            self.kinks
                .iter()
                .map(|k| k.0)
                .filter(|&s| s > s0 && s <= s1),
        );
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
    }
    /// The designed track's kinks plus the curvature kinks at the ends of an alignment table
    /// (the spline's end curvature against the held end value); sines and the cross-level add
    /// no rate jump (the bank slope `c'` is continuous).
    fn rate_jump(&self, s: f64) -> RateJump {
        let mut j = self.track.rate_jump(s);
        for &(sk, dk) in &self.kinks {
            if sk == s {
                j.kappa += dk;
            }
        }
        j
    }
    fn point(&self, s: f64) -> PathPoint {
        let mut p = self.track.point(s);
        let a = self.track.alignment_derivatives(s);
        let b = self.bank_irr(s);
        p.theta += a[1];
        p.theta_int += a[0] - self.a0;
        p.kappa += a[2];
        p.kappa_ds += a[3];
        p.bank += b[0];
        p.bank_ds += b[1];
        p.bank_ds2 += b[2];
        p
    }
}
