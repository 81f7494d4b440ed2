//! Running-safety values of a wheelset from its wheel/rail force histories: the extremes
//! (lateral force, Y/Q, track shift force, wheel unloading, Nadal's derailment quotient) and
//! the means over a sliding 2 m of track against Prud'homme's limit, as EN 14363 processes
//! measured forces. The summary (`summary.rs`) takes them from the forces as computed and as
//! low-pass filtered (`lowpass.rs`).

use super::lowpass;
use serde::Serialize;

/// Length of track the running-safety means are taken over (m), as EN 14363 takes the track
/// shift force and Y/Q.
pub const SLIDING_MEAN_WINDOW_M: f64 = 2.0;
/// Prud'homme's coefficient `alpha` of the track shift force limit: 1 for passenger vehicles
/// and locomotives (EN 14363 takes 0.85 for freight wagons).
pub const PRUDHOMME_ALPHA: f64 = 1.0;

/// Prud'homme's limit of the track shift force, `alpha (10 kN + P0 / 3)` for the static axle
/// load `P0` (N), in N.
pub fn prudhomme_limit(axle_load: f64) -> f64 {
    PRUDHOMME_ALPHA * (10e3 + axle_load / 3.0)
}

/// A wheelset's low-pass filtered wheel forces averaged over a sliding window of
/// [`SLIDING_MEAN_WINDOW_M`] of track (the window's time at the run's speed), in the manner of
/// EN 14363's processing of the track shift force and Y/Q, with their largest values.
#[derive(Debug, Clone, Serialize)]
pub struct SlidingMeanMaxima {
    /// The window's length, in the summary's length unit.
    pub window: f64,
    /// Largest magnitude of the mean track shift force.
    pub track_shift_force: f64,
    /// Prud'homme's limit for the wheelset's axle load (its time-mean vertical load over the
    /// run, the sum of its wheels'), [`prudhomme_limit`].
    pub prudhomme_limit: f64,
    /// `track_shift_force / prudhomme_limit`.
    pub prudhomme_ratio: f64,
    /// Time of the largest mean track shift force (s).
    pub t_track_shift_force: f64,
    /// Largest mean L/V (Y/Q) of either wheel.
    pub l_over_v: f64,
    /// Time of that (s).
    pub t_l_over_v: f64,
}

/// A wheel's L/V, as the contact element's L/V channel gives it: 0 without vertical load.
fn l_over_v(y: f64, q: f64) -> f64 {
    if q.abs() > 0.0 {
        y / q
    } else {
        0.0
    }
}

/// The time mean of `v` over the run (the dense rows after a mode change must not weigh);
/// its first value when the run has no time span, 0 when it has no sample.
fn run_mean(t: &[f64], v: &[f64]) -> f64 {
    super::time_mean(t, v)
        .or_else(|| v.first().copied())
        .unwrap_or(0.0)
}

/// [`SlidingMeanMaxima`] (SI) from a wheelset's filtered lateral forces `y` and vertical forces
/// `q` (left, right) on the uniform grid `t`, with the window's time `window_s`.
pub(crate) fn sliding_mean_maxima(
    t: &[f64],
    y: [&[f64]; 2],
    q: [&[f64]; 2],
    window_s: f64,
) -> SlidingMeanMaxima {
    let dt = if t.len() > 1 { t[1] - t[0] } else { 0.0 };
    let mean = |v: &[f64]| lowpass::sliding_mean(v, dt, window_s);
    let shift: Vec<f64> = y[0].iter().zip(y[1]).map(|(a, b)| (a - b).abs()).collect();
    let (sy, t_sy) = lowpass::maximum(t, &mean(&shift));
    let ratio = |y: &[f64], q: &[f64]| -> Vec<f64> {
        let r: Vec<f64> = y.iter().zip(q).map(|(y, q)| l_over_v(*y, *q)).collect();
        mean(&r)
    };
    let (lvl, tl) = lowpass::maximum(t, &ratio(y[0], q[0]));
    let (lvr, tr) = lowpass::maximum(t, &ratio(y[1], q[1]));
    let (l_over_v, t_l_over_v) = if lvl >= lvr { (lvl, tl) } else { (lvr, tr) };
    let axle: Vec<f64> = q[0].iter().zip(q[1]).map(|(a, b)| a + b).collect();
    let p0 = run_mean(t, &axle);
    let limit = prudhomme_limit(p0);
    SlidingMeanMaxima {
        window: SLIDING_MEAN_WINDOW_M,
        track_shift_force: sy,
        prudhomme_limit: limit,
        prudhomme_ratio: sy / limit,
        t_track_shift_force: t_sy,
        l_over_v,
        t_l_over_v,
    }
}

/// Extremes of a wheelset's wheel/rail forces over the whole run (the quantities of
/// running-safety assessments in the manner of EN 14363: Y/Q, the track shift force, wheel
/// unloading), in the summary's force unit.
#[derive(Debug, Clone, Serialize)]
pub struct WheelsetMaxima {
    /// Largest lateral force of either wheel on its rail (positive outward).
    pub lateral_force: f64,
    /// Largest L/V (Y/Q) of either wheel.
    pub l_over_v: f64,
    /// Time of the largest L/V (s).
    pub t_l_over_v: f64,
    /// Largest magnitude of the track shift force (the wheelset's net lateral force on the
    /// track, left wheel minus right wheel, both positive outward).
    pub track_shift_force: f64,
    /// Smallest vertical force of either wheel on its rail.
    pub vertical_force_min: f64,
    /// Largest wheel unloading `1 - Q / Q_mean` (`Q_mean` the wheelset's time-mean wheel load
    /// over the run).
    pub unloading: f64,
    /// Largest derailment quotient: a wheel's L/V over Nadal's flange-climb limit
    /// `(tan g - mu) / (1 + mu tan g)` at the steepest contact angle `g` its profile pair can
    /// reach (the flange face; the flange friction `mu`), the usual reading of Nadal's
    /// criterion; 0 when that limit is not positive.
    pub nadal_ratio: f64,
    /// Time of the largest derailment quotient (s).
    pub t_nadal_ratio: f64,
    /// The Nadal limit of that wheel.
    pub nadal_limit: f64,
}

/// A wheelset's running-safety maxima from its wheels' lateral forces `y` and vertical forces
/// `q` (left, right; SI) at the times `t`, with the wheels' Nadal limits.
pub(crate) fn wheelset_maxima(
    t: &[f64],
    y: [&[f64]; 2],
    q: [&[f64]; 2],
    nadal: [f64; 2],
) -> WheelsetMaxima {
    let load: Vec<f64> = q[0].iter().zip(q[1]).map(|(a, b)| 0.5 * (a + b)).collect();
    let q_mean = run_mean(t, &load);
    let mut mx = WheelsetMaxima {
        lateral_force: f64::NEG_INFINITY,
        l_over_v: f64::NEG_INFINITY,
        t_l_over_v: 0.0,
        track_shift_force: 0.0,
        vertical_force_min: f64::INFINITY,
        unloading: f64::NEG_INFINITY,
        nadal_ratio: 0.0,
        t_nadal_ratio: 0.0,
        nadal_limit: 0.0,
    };
    for (k, &tk) in t.iter().enumerate() {
        let (yl, yr, ql, qr) = (y[0][k], y[1][k], q[0][k], q[1][k]);
        let (lvl, lvr) = (l_over_v(yl, ql), l_over_v(yr, qr));
        mx.lateral_force = mx.lateral_force.max(yl).max(yr);
        if lvl.max(lvr) > mx.l_over_v {
            mx.l_over_v = lvl.max(lvr);
            mx.t_l_over_v = tk;
        }
        mx.track_shift_force = mx.track_shift_force.max((yl - yr).abs());
        let qmin = ql.min(qr);
        mx.vertical_force_min = mx.vertical_force_min.min(qmin);
        if q_mean > 0.0 {
            mx.unloading = mx.unloading.max(1.0 - qmin / q_mean);
        }
        for (lv, lim) in [(lvl, nadal[0]), (lvr, nadal[1])] {
            if lim > 0.0 && lv / lim > mx.nadal_ratio {
                mx.nadal_ratio = lv / lim;
                mx.t_nadal_ratio = tk;
                mx.nadal_limit = lim;
            }
        }
    }
    mx
}

/// Wheel lift and flange climb of a wheelset over the run, and Weinstock's axle-sum L/V.
#[derive(Debug, Clone, Serialize)]
pub struct FlightAndClimb {
    /// Total time with a wheel of the wheelset off its rail (s); 0 for a rigid contact, which
    /// ends the run where a wheel lifts.
    pub lifted_time_s: f64,
    /// Largest height of a wheel above its rail (the smallest gap of its patches; the
    /// summary's small-length unit); 0 for a rigid contact or where no wheel lifted.
    pub lift_height: f64,
    /// Distance travelled with a wheel on its flange only, its tread unloaded: the wheel-climb
    /// distance (the summary's length unit).
    pub flange_only_distance: f64,
    /// Largest axle-sum L/V, `|L/V|` of the left wheel plus that of the right (Weinstock).
    pub axle_sum_l_over_v: f64,
    /// Time of that maximum (s).
    pub t_axle_sum: f64,
    /// Weinstock's limit for the wheel flanging at that time: its Nadal limit plus the tread
    /// friction.
    pub weinstock_limit: f64,
}

/// Code of a wheel on its flange only in the contact elements' `mode` channels.
const FLANGE_ONLY: f64 = 2.0;
/// Code of a lifted wheel (elastic contact).
const LIFTED: f64 = 3.0;

/// [`FlightAndClimb`] from the wheels' mode codes `mode` (left, right), their smallest gaps
/// `gap` where the contact has them (SI), lateral and vertical forces `y`, `q`, at the times
/// `t` of a run at `speed` (m/s), with Weinstock's limits per flanging wheel. Each sample
/// holds until the next (left-point rule).
pub(crate) fn flight_and_climb(
    t: &[f64],
    speed: f64,
    mode: [&[f64]; 2],
    gap: Option<[&[f64]; 2]>,
    y: [&[f64]; 2],
    q: [&[f64]; 2],
    weinstock: [f64; 2],
) -> FlightAndClimb {
    let mut out = FlightAndClimb {
        lifted_time_s: 0.0,
        lift_height: 0.0,
        flange_only_distance: 0.0,
        axle_sum_l_over_v: 0.0,
        t_axle_sum: 0.0,
        weinstock_limit: 0.0,
    };
    for k in 0..t.len() {
        let dt = if k + 1 < t.len() {
            t[k + 1] - t[k]
        } else {
            0.0
        };
        let lifted = (0..2).any(|i| mode[i][k] == LIFTED);
        if lifted {
            out.lifted_time_s += dt;
        }
        if (0..2).any(|i| mode[i][k] == FLANGE_ONLY) {
            out.flange_only_distance += dt * speed;
        }
        if let Some(g) = gap {
            for i in 0..2 {
                if mode[i][k] == LIFTED {
                    out.lift_height = out.lift_height.max(g[i][k]);
                }
            }
        }
        let (lvl, lvr) = (l_over_v(y[0][k], q[0][k]), l_over_v(y[1][k], q[1][k]));
        let sum = lvl.abs() + lvr.abs();
        if sum > out.axle_sum_l_over_v {
            out.axle_sum_l_over_v = sum;
            out.t_axle_sum = t[k];
            // the flanging wheel is the one with the larger (outward) L/V
            out.weinstock_limit = if lvl >= lvr {
                weinstock[0]
            } else {
                weinstock[1]
            };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prudhommes_limit_is_alpha_10_kn_plus_a_third_of_the_axle_load() {
        // 100 kN axle load: 10 + 33.3 kN
        assert!((prudhomme_limit(100e3) - 43_333.333_333).abs() < 1e-3);
        assert_eq!(prudhomme_limit(0.0), 10e3);
    }

    #[test]
    fn flight_climb_and_axle_sum_of_a_known_history() {
        // 1 s at 1 ms, 10 m/s: the left wheel lifted from 0.2 to 0.3 s, 2 mm at most; the
        // right wheel on its flange from 0.5 to 0.7 s; L/V 0.8 right and -0.3 left at 0.6 s
        let t: Vec<f64> = (0..=1000).map(|i| i as f64 * 1e-3).collect();
        let within = |x: f64, a: f64, b: f64| x >= a - 1e-9 && x < b - 1e-9;
        let ml: Vec<f64> = t
            .iter()
            .map(|&x| if within(x, 0.2, 0.3) { 3.0 } else { 0.0 })
            .collect();
        let mr: Vec<f64> = t
            .iter()
            .map(|&x| if within(x, 0.5, 0.7) { 2.0 } else { 0.0 })
            .collect();
        let gl: Vec<f64> = t
            .iter()
            .map(|&x| {
                if within(x, 0.2, 0.3) {
                    2e-3 * (1.0 - (20.0 * (x - 0.25)).abs())
                } else {
                    -1e-4
                }
            })
            .collect();
        let gr = vec![-1e-4; t.len()];
        let yl: Vec<f64> = t
            .iter()
            .map(|&x| if (x - 0.6).abs() < 1e-9 { -15e3 } else { 0.0 })
            .collect();
        let yr: Vec<f64> = t
            .iter()
            .map(|&x| if (x - 0.6).abs() < 1e-9 { 40e3 } else { 0.0 })
            .collect();
        let q = vec![50e3; t.len()];
        let f = flight_and_climb(
            &t,
            10.0,
            [&ml, &mr],
            Some([&gl, &gr]),
            [&yl, &yr],
            [&q, &q],
            [1.4, 1.5],
        );
        assert!((f.lifted_time_s - 0.1).abs() < 1e-9, "{}", f.lifted_time_s);
        assert!((f.lift_height - 2e-3).abs() < 1e-9);
        assert!((f.flange_only_distance - 2.0).abs() < 1e-6);
        assert!((f.axle_sum_l_over_v - 1.1).abs() < 1e-12 && (f.t_axle_sum - 0.6).abs() < 1e-9);
        assert_eq!(f.weinstock_limit, 1.5, "the right wheel flanges");
    }

    #[test]
    fn extremes_and_means_of_a_known_history() {
        // 1 s at 1 ms; left wheel: 10 kN lateral with a 20 ms pulse to 30 kN at 0.5 s on
        // 50 kN vertical; right wheel: -2 kN lateral on 50 kN, dipping to 40 kN at 0.5 s
        let t: Vec<f64> = (0..=1000).map(|i| i as f64 * 1e-3).collect();
        let pulse = |x: f64| (x - 0.5).abs() < 0.0101;
        let yl: Vec<f64> = t
            .iter()
            .map(|&x| if pulse(x) { 30e3 } else { 10e3 })
            .collect();
        let yr = vec![-2e3; t.len()];
        let ql = vec![50e3; t.len()];
        let qr: Vec<f64> = t
            .iter()
            .map(|&x| if pulse(x) { 40e3 } else { 50e3 })
            .collect();
        let m = wheelset_maxima(&t, [&yl, &yr], [&ql, &qr], [1.0, 2.0]);
        assert_eq!(m.lateral_force, 30e3);
        assert!((m.l_over_v - 0.6).abs() < 1e-12 && (m.t_l_over_v - 0.49).abs() < 1.5e-3);
        assert_eq!(m.track_shift_force, 32e3);
        assert_eq!(m.vertical_force_min, 40e3);
        // mean wheel load: 50 kN less the dip's area (21 ms of -5 kN on the mean of two)
        let q_mean = 50e3 - 0.5 * 10e3 * 0.021;
        assert!(
            (m.unloading - (1.0 - 40e3 / q_mean)).abs() < 1e-3,
            "{}",
            m.unloading
        );
        assert!((m.nadal_ratio - 0.6).abs() < 1e-12 && m.nadal_limit == 1.0);
        // over a 0.2 s window the 21 ms pulse is spread: 10 + 20 * 21/201 kN less -2 kN
        let s = sliding_mean_maxima(&t, [&yl, &yr], [&ql, &qr], 0.2);
        let expect = 12e3 + 20e3 * 21.0 / 201.0;
        assert!(
            (s.track_shift_force - expect).abs() < 1.0,
            "{}",
            s.track_shift_force
        );
        // a plateau while the window holds the whole pulse: its first instant
        assert!((s.t_track_shift_force - (0.5 - 0.1 + 0.01)).abs() < 2e-3);
        let p0 = 100e3 - 10e3 * 0.021;
        assert!((s.prudhomme_limit - prudhomme_limit(p0)).abs() < 1.0);
        assert!(s.l_over_v < m.l_over_v && s.l_over_v > 10e3 / 50e3);
    }
}
