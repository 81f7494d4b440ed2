//! Low-pass filtering of a run's histories for their maxima.
//!
//! The model's flange contact is rigid and its rails are massless spring-dampers, so a flange
//! impact shows as a force spike a few milliseconds long whose height the model does not
//! represent: it depends on the contact's compliance and the rail's mass, which the model
//! leaves out (the wheelset rings on the rail spring at about 45 Hz). Measured wheel/rail
//! forces are low-pass filtered before their maxima are assessed (20 Hz is the cut-off of the
//! running-safety quantities in EN 14363 and UIC 518), so the summary gives every maximum both
//! as computed and filtered the same way.
//!
//! The filter (a named choice): a second-order Butterworth low-pass (bilinear transform,
//! prewarped at the cut-off) run forwards and then backwards over the whole history, so that
//! it has zero phase (a filtered peak keeps its time) and its magnitude response is the
//! square of the Butterworth's: `1 / (1 + (f/fc)^4)`, -6 dB at the cut-off. Each pass starts
//! from the filter's steady state at the first value it sees (no start-up transient). The
//! history is first interpolated linearly onto a uniform grid, at most 1 ms apart and at
//! least 20 points per cut-off period (the recorded samples are unevenly spaced: denser after
//! every contact event).
//!
//! [`sliding_mean`] then averages filtered histories over a window of track (the summary's
//! 2 m means of the track shift force and Y/Q).

use biquad::{Biquad, Coefficients, DirectForm2Transposed, ToHertz, Type, Q_BUTTERWORTH_F64};

/// Largest spacing of the uniform grid the history is filtered on (s).
pub const MAX_GRID_STEP: f64 = 1e-3;
/// Least number of grid points per period of the cut-off frequency.
pub const POINTS_PER_CUTOFF_PERIOD: f64 = 20.0;
/// The default cut-off frequency (Hz), that of the running-safety quantities of EN 14363.
pub const DEFAULT_CUTOFF_HZ: f64 = 20.0;

/// Histories [`LowPass::apply_many`] filters side by side.
const LANES: usize = 4;

/// A zero-phase low-pass filter for the histories of one run (one time grid).
#[derive(Debug, Clone)]
pub struct LowPass {
    cutoff_hz: f64,
    grid: Vec<f64>,
    /// For each grid time: the recorded sample at or before it and the fraction towards the
    /// next one.
    weights: Vec<(usize, f64)>,
    coefficients: Coefficients<f64>,
}

impl LowPass {
    /// A filter at `cutoff_hz` for histories recorded at the times `t` (non-decreasing; a time
    /// recorded twice, before and after an event, takes the later sample).
    pub fn new(t: &[f64], cutoff_hz: f64) -> Result<Self, String> {
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
            return Err(format!(
                "the low-pass cut-off must be a positive frequency, not {cutoff_hz} Hz"
            ));
        }
        if t.iter().any(|x| !x.is_finite()) || t.windows(2).any(|w| w[1] < w[0]) {
            return Err("the history's times are not finite and non-decreasing".into());
        }
        let (t0, t1) = match (t.first(), t.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => return Err("the history has no samples".into()),
        };
        let step_max = MAX_GRID_STEP.min(1.0 / (POINTS_PER_CUTOFF_PERIOD * cutoff_hz));
        let intervals = ((t1 - t0) / step_max).ceil().max(1.0) as usize;
        let step = (t1 - t0) / intervals as f64;
        let grid: Vec<f64> = if t1 > t0 {
            (0..=intervals).map(|i| t0 + step * i as f64).collect()
        } else {
            vec![t0]
        };
        let mut weights = Vec::with_capacity(grid.len());
        let mut k = 0;
        for &g in &grid {
            while k + 1 < t.len() && t[k + 1] <= g {
                k += 1;
            }
            let frac = if k + 1 < t.len() {
                (g - t[k]) / (t[k + 1] - t[k])
            } else {
                0.0
            };
            weights.push((k, frac));
        }
        // a run of a single instant is a constant: any sampling rate above twice the cut-off
        let fs = if t1 > t0 { 1.0 / step } else { 4.0 * cutoff_hz };
        let coefficients = Coefficients::<f64>::from_params(
            Type::LowPass,
            fs.hz(),
            cutoff_hz.hz(),
            Q_BUTTERWORTH_F64,
        )
        .map_err(|e| format!("low-pass filter at {cutoff_hz} Hz: {e:?}"))?;
        Ok(LowPass {
            cutoff_hz,
            grid,
            weights,
            coefficients,
        })
    }

    /// The cut-off frequency (Hz).
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// The uniform grid the filtered histories are given on (s).
    pub fn times(&self) -> &[f64] {
        &self.grid
    }

    /// `v` (recorded at the times this filter was made for) interpolated onto the grid and
    /// filtered forwards and backwards.
    pub fn apply(&self, v: &[f64]) -> Vec<f64> {
        let mut x = self.resample(v);
        self.pass(&mut x);
        x.reverse();
        self.pass(&mut x);
        x.reverse();
        x
    }

    /// [`LowPass::apply`] of each of `histories`, the same numbers bit for bit, four
    /// histories filtered side by side: each pass is a chain of dependent multiply-adds, and
    /// four independent chains run in the time of about one.
    pub fn apply_many(&self, histories: &[&[f64]]) -> Vec<Vec<f64>> {
        let mut out: Vec<Vec<f64>> = histories.iter().map(|v| self.resample(v)).collect();
        for group in out.chunks_mut(LANES) {
            if group.len() == LANES {
                let [a, b, c, d] = group else { continue };
                let mut lanes = [
                    a.as_mut_slice(),
                    b.as_mut_slice(),
                    c.as_mut_slice(),
                    d.as_mut_slice(),
                ];
                self.pass_lanes(&mut lanes, false);
                self.pass_lanes(&mut lanes, true);
            } else {
                for x in group {
                    self.pass(x);
                    x.reverse();
                    self.pass(x);
                    x.reverse();
                }
            }
        }
        out
    }

    /// `v` interpolated linearly onto the grid.
    fn resample(&self, v: &[f64]) -> Vec<f64> {
        let at = |k: usize| v.get(k).or(v.last()).copied().unwrap_or(0.0);
        self.weights
            .iter()
            .map(|&(k, frac)| {
                if frac > 0.0 {
                    at(k) + frac * (at(k + 1) - at(k))
                } else {
                    at(k)
                }
            })
            .collect()
    }

    /// [`LowPass::pass`] of four histories of the grid's length at once, in place; backwards
    /// (from the last value to the first) when `backwards`. The arithmetic of each history is
    /// that of [`DirectForm2Transposed::run`], in its order.
    fn pass_lanes(&self, x: &mut [&mut [f64]; LANES], backwards: bool) {
        let n = self.grid.len();
        if n == 0 || x.iter().any(|v| v.len() != n) {
            for v in x.iter_mut() {
                if backwards {
                    v.reverse();
                    self.pass(v);
                    v.reverse();
                } else {
                    self.pass(v);
                }
            }
            return;
        }
        let c = &self.coefficients;
        let start = if backwards { n - 1 } else { 0 };
        let mut s1 = [0.0; LANES];
        let mut s2 = [0.0; LANES];
        for j in 0..LANES {
            let first = x[j][start];
            s2[j] = (c.b2 - c.a2) * first;
            s1[j] = (c.b1 - c.a1) * first + s2[j];
        }
        let mut step = |i: usize| {
            for j in 0..LANES {
                let input = x[j][i];
                let out = s1[j] + c.b0 * input;
                s1[j] = s2[j] + c.b1 * input - c.a1 * out;
                s2[j] = c.b2 * input - c.a2 * out;
                x[j][i] = out;
            }
        };
        if backwards {
            (0..n).rev().for_each(&mut step);
        } else {
            (0..n).for_each(&mut step);
        }
    }

    /// A history `filtered` on this filter's grid (an output of [`LowPass::apply`]),
    /// interpolated linearly at the times `t` (e.g. the recorded ones, for a plot with as
    /// many points as the history's).
    pub fn at_times(&self, filtered: &[f64], t: &[f64]) -> Vec<f64> {
        let g = &self.grid;
        let (Some(&g0), Some(&last)) = (g.first(), filtered.last()) else {
            return vec![0.0; t.len()];
        };
        let step = if g.len() > 1 { g[1] - g0 } else { 0.0 };
        t.iter()
            .map(|&x| {
                if step <= 0.0 || x >= g0 + step * (filtered.len() - 1) as f64 {
                    return if x <= g0 { filtered[0] } else { last };
                }
                let u = ((x - g0) / step).max(0.0);
                let k = (u.floor() as usize).min(filtered.len() - 2);
                let frac = u - k as f64;
                filtered[k] + frac * (filtered[k + 1] - filtered[k])
            })
            .collect()
    }

    /// One pass in place, from the filter's steady state at the first value.
    fn pass(&self, x: &mut [f64]) {
        let Some(&first) = x.first() else {
            return;
        };
        let c = &self.coefficients;
        let mut f = DirectForm2Transposed::<f64>::new(*c);
        // steady state of the transposed direct form 2 at a constant input equal to its output
        f.s2 = (c.b2 - c.a2) * first;
        f.s1 = (c.b1 - c.a1) * first + f.s2;
        for v in x.iter_mut() {
            *v = f.run(*v);
        }
    }
}

/// The means of `v`, sampled every `dt`, over a window of `window` (same unit as `dt`)
/// centred on each sample: the samples within half a window either side (fewer at the ends
/// of the history, where the window is cut short).
pub fn sliding_mean(v: &[f64], dt: f64, window: f64) -> Vec<f64> {
    let n = v.len();
    if n == 0 {
        return Vec::new();
    }
    let half = if dt > 0.0 {
        ((0.5 * window / dt).round().max(0.0) as usize).min(n)
    } else {
        0
    };
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for x in v {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + x);
    }
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(half), (k + half + 1).min(n));
            (prefix[b] - prefix[a]) / (b - a) as f64
        })
        .collect()
}

/// The largest value of `v` and the time of its first occurrence (`-inf` and 0 for no values).
pub fn maximum(t: &[f64], v: &[f64]) -> (f64, f64) {
    let mut peak = (f64::NEG_INFINITY, 0.0);
    for (&tk, &vk) in t.iter().zip(v) {
        if vk > peak.0 {
            peak = (vk, tk);
        }
    }
    peak
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn uniform(dt: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 * dt).collect()
    }

    /// Amplitude of a filtered sine, away from the ends.
    fn gain(f: f64, fc: f64) -> f64 {
        let t = uniform(1e-3, 4001);
        let v: Vec<f64> = t.iter().map(|x| (2.0 * PI * f * x).sin()).collect();
        let lp = LowPass::new(&t, fc).unwrap();
        let y = lp.apply(&v);
        let n = y.len();
        y[n / 4..3 * n / 4]
            .iter()
            .fold(0.0_f64, |a, b| a.max(b.abs()))
    }

    #[test]
    fn filtering_side_by_side_gives_the_same_bits() {
        let mut t: Vec<f64> = uniform(5e-3, 400);
        t.extend((0..=20).map(|i| 1.0 + i as f64 * 5e-4));
        t.sort_by(f64::total_cmp);
        let histories: Vec<Vec<f64>> = (0..7)
            .map(|k| {
                t.iter()
                    .map(|x| (k as f64 + 1.0) * (7.0 * x + k as f64).sin() + 0.1 * k as f64)
                    .collect()
            })
            .collect();
        let lp = LowPass::new(&t, 20.0).unwrap();
        let refs: Vec<&[f64]> = histories.iter().map(Vec::as_slice).collect();
        let many = lp.apply_many(&refs);
        assert_eq!(many.len(), histories.len());
        for (m, v) in many.iter().zip(&histories) {
            let one = lp.apply(v);
            assert!(m.iter().zip(&one).all(|(a, b)| a.to_bits() == b.to_bits()));
        }
        assert!(lp.apply_many(&[]).is_empty());
    }

    #[test]
    fn sliding_means_keep_constants_and_lines_and_spread_a_pulse_over_the_window() {
        let dt = 1e-3;
        for y in sliding_mean(&[2.0; 50], dt, 0.01) {
            assert!((y - 2.0).abs() < 1e-12);
        }
        // a line is its own centred mean (away from the cut-short ends)
        let line: Vec<f64> = (0..100).map(|i| 3.0 * i as f64).collect();
        let m = sliding_mean(&line, dt, 0.02);
        for k in 10..90 {
            assert!((m[k] - line[k]).abs() < 1e-9, "{k}: {}", m[k]);
        }
        // one sample of 1 among zeros: 1 / (points in the window) wherever the window holds it
        let mut pulse = vec![0.0; 101];
        pulse[50] = 1.0;
        let m = sliding_mean(&pulse, dt, 0.02);
        assert!((m[50] - 1.0 / 21.0).abs() < 1e-12 && (m[40] - 1.0 / 21.0).abs() < 1e-12);
        assert_eq!((m[39], m[61]), (0.0, 0.0));
        assert!(sliding_mean(&[], dt, 0.02).is_empty());
        assert_eq!(sliding_mean(&[1.0, 5.0], dt, 0.0), vec![1.0, 5.0]);
    }

    #[test]
    fn the_magnitude_response_is_the_squared_butterworth() {
        // 1 / (1 + (f/fc)^4): pass band, cut-off (-6 dB), stop band; the bilinear transform's
        // warping is below 0.2 % at these frequencies and 1 kHz
        for (f, tol) in [(2.0, 1e-3), (10.0, 5e-3), (20.0, 1e-2)] {
            let expect = 1.0 / (1.0 + (f / 20.0_f64).powi(4));
            let g = gain(f, 20.0);
            assert!((g - expect).abs() < tol, "{f} Hz: {g} against {expect}");
        }
        let g = gain(100.0, 20.0);
        assert!(g < 2.0 / (1.0 + 5.0_f64.powi(4)), "100 Hz: {g}");
    }

    #[test]
    fn constants_pass_unchanged_and_a_slow_pulse_keeps_its_peak_and_time() {
        let t = uniform(5e-3, 2001);
        let lp = LowPass::new(&t, 20.0).unwrap();
        for y in lp.apply(&vec![3.5; t.len()]) {
            assert!((y - 3.5).abs() < 1e-12);
        }
        // a Gaussian pulse 0.2 s wide: its spectrum lies far below 20 Hz
        let v: Vec<f64> = t
            .iter()
            .map(|x| (-((x - 4.0) / 0.2).powi(2)).exp())
            .collect();
        let y = lp.apply(&v);
        let (p, tp) = maximum(lp.times(), &y);
        assert!((p - 1.0).abs() < 1e-3, "{p}");
        assert!((tp - 4.0).abs() <= 1e-3, "{tp}");
        // back at the recorded times it is the pulse again
        for (a, b) in lp.at_times(&y, &t).iter().zip(&v) {
            assert!((a - b).abs() < 1e-3, "{a} against {b}");
        }
    }

    #[test]
    fn a_spike_of_a_few_milliseconds_is_cut_down_and_uneven_samples_are_resampled() {
        // an impact-like half sine of 5 ms on a constant, sampled every 5 ms except 0.5 ms
        // around the spike, one time recorded twice (before and after an event)
        let mut t: Vec<f64> = uniform(5e-3, 200);
        t.extend((0..=20).map(|i| 1.0 + i as f64 * 5e-4));
        t.push(1.0);
        t.sort_by(f64::total_cmp);
        let v: Vec<f64> = t
            .iter()
            .map(|&x| {
                let u = (x - 1.0) / 5e-3;
                1.0 + if (0.0..=1.0).contains(&u) {
                    (PI * u).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let lp = LowPass::new(&t, 20.0).unwrap();
        let (p, _) = maximum(lp.times(), &lp.apply(&v));
        // the half sine's area is 2 A T / pi; a 20 Hz filter spreads it over about 1/(2 fc)
        assert!(p > 1.05 && p < 1.5, "filtered peak {p}");
        assert!(LowPass::new(&t, 0.0).is_err());
        assert!(LowPass::new(&[1.0, 0.5], 20.0).is_err());
        assert!(LowPass::new(&[], 20.0).is_err());
        // one instant: a constant
        let one = LowPass::new(&[2.0], 20.0).unwrap().apply(&[7.0]);
        assert!(one.len() == 1 && (one[0] - 7.0).abs() < 1e-12, "{one:?}");
    }
}
