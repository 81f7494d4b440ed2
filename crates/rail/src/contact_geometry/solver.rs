//! Rigid wheelset–track contact in the vertical cross-section through the axle (zero yaw).
//!
//! # Frames and the constraint
//!
//! Track frame: `Y` lateral, positive to the **left**, `Z` up, origin on the track centre line at
//! rail-top level. Wheelset: lateral shift `y` (positive left), vertical position `zc` of the
//! axle centre, roll `φ` (rotation about the forward axis, positive **left side up**). A wheel
//! profile point at lateral coordinate `y_w` (canonical wheel frame) lies on the axle at
//! `s = σ (a + y_w)` (σ = +1 left, −1 right; `a` = distance of the tape circle from the wheelset
//! centre) with radius `R = r_tape − z_w(y_w)`. Its lowest point in the cross-section is at
//!
//! `Y = y + s cos φ + R sin φ`,  `Z = zc + s sin φ − R cos φ`,
//!
//! exactly (no small-angle approximation). The rail surface height is `H(Y)` from the mounted
//! rail profile. The vertical gap is `g(y_w) = Z − H(Y)`; rigid contact means both wheels touch:
//! `min g_L = min g_R = 0`. For a given `φ`, `M(φ) = min_{y_w} [s sin φ − R cos φ − H(Y)]`, so
//! the two conditions are `M_L(φ) = M_R(φ)` (solved for `φ` by safeguarded Newton, with the
//! envelope-theorem derivative) and `zc = −M_L`.
//!
//! The minimum over `y_w` is found on samples every `sample_step` and refined by safeguarded
//! Newton iteration on `dg/dy_w = 0` using the splines' exact derivatives (golden section as a
//! fallback). Only the vertical cross-section through the axle is considered (no yaw, so no
//! contact-point lead), and wheel and rails are rigid.

use crate::profile::{Profile, ProfileError};

/// Which wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Side {
    /// Left wheel / rail (positive Y).
    Left,
    /// Right wheel / rail.
    Right,
}

impl Side {
    /// σ = +1 (left) or −1 (right).
    pub fn sigma(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    /// `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// A contact point found by the solver (SI).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactPoint {
    /// Lateral coordinate on the wheel profile (canonical wheel frame, from the tape circle).
    pub y_wheel: f64,
    /// Lateral coordinate on the rail, in the rail profile file's own frame (before the
    /// inclination), positive towards the field side.
    pub y_rail: f64,
    /// Rolling radius.
    pub r: f64,
    /// Contact angle (rad) between the contact plane and the axle, positive where the radius
    /// grows towards the flange.
    pub delta: f64,
    /// Lateral position relative to the wheelset centre, track frame (positive left).
    pub y: f64,
    /// Vertical position relative to the wheelset centre, track frame (≈ −r).
    pub z: f64,
    /// Vertical gap at this point (0 for the active contact).
    pub gap: f64,
}

/// A wheel mounted on the axle and its rail mounted on the track.
#[derive(Debug, Clone)]
pub struct MountedSide {
    /// Which side.
    pub side: Side,
    pub(crate) sigma: f64,
    wheel: Profile,
    /// Tape-circle radius (m).
    pub r_tape: f64,
    /// Tape-circle distance from the wheelset centre (m).
    pub a: f64,
    pub(crate) rail: Profile,
    inclination: f64,
    /// Gauge point in the mounted rail's coordinates.
    pub y_gauge: f64,
    /// Rail top height in the mounted rail's coordinates.
    pub z_top: f64,
    half_gauge: f64,
    samples: Vec<f64>,
    wz: Vec<f64>,
}

/// Error of the rail mounting.
#[derive(Debug, thiserror::Error)]
pub enum MountError {
    /// The inclined rail profile is not a graph.
    #[error(transparent)]
    Profile(#[from] ProfileError),
    /// No gauge point.
    #[error("rail {rail}: no gauge face point {depth_m} m below the top on the gauge side (profile too shallow)")]
    NoGaugePoint {
        /// Rail name.
        rail: String,
        /// Gauge depth (m).
        depth_m: f64,
    },
}

impl MountedSide {
    /// Mounts a wheel and its rail. `inclination` (rad) turns the rail top towards the track
    /// centre; the rail is placed with its gauge point (at `gauge_height` below its top) at
    /// `|Y| = gauge / 2` and its top at `Z = 0`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        side: Side,
        wheel: &Profile,
        r_tape: f64,
        a: f64,
        rail: &Profile,
        inclination: f64,
        gauge: f64,
        gauge_height: f64,
        sample_step: f64,
    ) -> Result<MountedSide, MountError> {
        let mounted = if inclination != 0.0 {
            rail.rotated(inclination, "the rail inclination")?
        } else {
            rail.clone()
        };
        let (y_top, z_top) = mounted.highest_point();
        let target = z_top - gauge_height;
        // Walk from the top towards the gauge side (−y) to the first crossing of `target`.
        let pts: Vec<(f64, f64)> = mounted.points().collect();
        let i_top = pts.partition_point(|p| p.0 < y_top).min(pts.len() - 1);
        let mut found = None;
        let mut i = i_top;
        while i > 0 {
            let (ya, za) = pts[i - 1];
            if za <= target {
                found = Some((ya, pts[i].0));
                break;
            }
            i -= 1;
        }
        let (mut lo, mut hi) = found.ok_or_else(|| MountError::NoGaugePoint {
            rail: rail.name().to_string(),
            depth_m: gauge_height,
        })?;
        // Bisection on the spline: z(lo) <= target < z(hi).
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            match mounted.z_at(mid) {
                Some(z) if z <= target => lo = mid,
                _ => hi = mid,
            }
        }
        let y_gauge = 0.5 * (lo + hi);
        let n = ((wheel.y_max() - wheel.y_min()) / sample_step)
            .ceil()
            .max(2.0) as usize;
        let samples: Vec<f64> = (0..=n)
            .map(|k| wheel.y_min() + (wheel.y_max() - wheel.y_min()) * k as f64 / n as f64)
            .collect();
        let wz: Vec<f64> = samples
            .iter()
            .map(|&y| wheel.z_at(y).unwrap_or(0.0))
            .collect();
        Ok(MountedSide {
            side,
            sigma: side.sigma(),
            wheel: wheel.clone(),
            r_tape,
            a,
            rail: mounted,
            inclination,
            y_gauge,
            z_top,
            half_gauge: 0.5 * gauge,
            samples,
            wz,
        })
    }

    /// The wheel profile.
    pub fn wheel(&self) -> &Profile {
        &self.wheel
    }

    /// Sample positions of the wheel profile used in the search.
    pub fn samples(&self) -> &[f64] {
        &self.samples
    }

    /// Index range of the samples inside the wheel region `[lo, hi]`.
    pub fn region_indices(&self, region: Region) -> (usize, usize) {
        let n = self.samples.len();
        let i0 = self.samples.partition_point(|&v| v < region.lo);
        let i1 = self.samples.partition_point(|&v| v <= region.hi);
        if i1 == 0 || i0 >= n {
            return (1, 0);
        }
        (i0, i1 - 1)
    }

    /// Gap-function pieces at a continuous wheel coordinate: `(v, dv/dy_w, d²v/dy_w², rail y)`
    /// with `v = s sin φ − R cos φ − H(Y)`; `None` where the point has no rail below it.
    #[inline]
    pub(crate) fn pieces(
        &self,
        yw: f64,
        y: f64,
        sp: f64,
        cp: f64,
        hint: &mut usize,
    ) -> Option<(f64, f64, f64, f64)> {
        let w = self.wheel.eval(yw)?;
        let r = self.r_tape - w.z;
        let r1 = -w.dz;
        let r2 = -w.d2z;
        let s = self.sigma * (self.a + yw);
        let yy = y + s * cp + r * sp;
        let dy = self.sigma * cp + r1 * sp;
        let d2y = r2 * sp;
        let zz = s * sp - r * cp;
        let dz = self.sigma * sp - r1 * cp;
        let d2z = -r2 * cp;
        let yr = self.y_gauge + self.sigma * yy - self.half_gauge;
        let rp = self.rail.eval_hint(yr, hint)?;
        let h = rp.z - self.z_top;
        let h1 = self.sigma * rp.dz; // dH/dY
        let h2 = rp.d2z; // d²H/dY²
        Some((zz - h, dz - h1 * dy, d2z - h2 * dy * dy - h1 * d2y, yr))
    }

    /// Scans the samples of `region` at (y, φ): fills `vals` (∞ where no rail) and returns the
    /// index of the smallest value and the first/last valid indices.
    pub(crate) fn scan(
        &self,
        reg: (usize, usize),
        y: f64,
        sp: f64,
        cp: f64,
        vals: &mut Vec<f64>,
    ) -> Option<(usize, usize, usize)> {
        vals.clear();
        let mut hint = 0usize;
        let mut best = f64::INFINITY;
        let mut ib = usize::MAX;
        let mut first = usize::MAX;
        let mut last = 0usize;
        for i in reg.0..=reg.1 {
            let yw = self.samples[i];
            let r = self.r_tape - self.wz[i];
            let s = self.sigma * (self.a + yw);
            let yy = y + s * cp + r * sp;
            let yr = self.y_gauge + self.sigma * yy - self.half_gauge;
            let v = match self.rail.eval_hint(yr, &mut hint) {
                Some(rp) => s * sp - r * cp - (rp.z - self.z_top),
                None => f64::INFINITY,
            };
            if v.is_finite() {
                if first == usize::MAX {
                    first = i;
                }
                last = i;
                if v < best {
                    best = v;
                    ib = i;
                }
            }
            vals.push(v);
        }
        if ib == usize::MAX {
            None
        } else {
            Some((ib, first, last))
        }
    }

    /// Refines a sampled minimum at index `i` (within `[first, last]`) to the continuous
    /// minimiser; returns `(y_w, v)`.
    pub(crate) fn refine(
        &self,
        i: usize,
        first: usize,
        last: usize,
        y: f64,
        sp: f64,
        cp: f64,
    ) -> (f64, f64) {
        let lo0 = self.samples[i.saturating_sub(1).max(first)];
        let hi0 = self.samples[(i + 1).min(last)];
        let mut hint = 0usize;
        let f = |yw: f64, hint: &mut usize| self.pieces(yw, y, sp, cp, hint);
        let (mut lo, mut hi) = (lo0, hi0);
        let glo = f(lo, &mut hint);
        let ghi = f(hi, &mut hint);
        let mut x = self.samples[i];
        if let (Some(a), Some(b)) = (glo, ghi) {
            if a.1 < 0.0 && b.1 > 0.0 {
                // Safeguarded Newton (rtsafe) on v' = 0.
                for _ in 0..100 {
                    let Some(p) = f(x, &mut hint) else { break };
                    if p.1 < 0.0 {
                        lo = x;
                    } else {
                        hi = x;
                    }
                    let newton = if p.2 > 0.0 { x - p.1 / p.2 } else { f64::NAN };
                    let xn = if newton > lo && newton < hi {
                        newton
                    } else {
                        0.5 * (lo + hi)
                    };
                    if (xn - x).abs() <= 1e-15 * (1.0 + x.abs()) || hi - lo < 1e-15 {
                        x = xn;
                        break;
                    }
                    x = xn;
                }
                if let Some(p) = f(x, &mut hint) {
                    return (x, p.0);
                }
            }
        }
        // Golden section on v over [lo0, hi0].
        let g = |yw: f64, hint: &mut usize| f(yw, hint).map(|p| p.0).unwrap_or(f64::INFINITY);
        let (mut a, mut b) = (lo0, hi0);
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        let mut c = b - phi * (b - a);
        let mut d = a + phi * (b - a);
        let mut fc = g(c, &mut hint);
        let mut fd = g(d, &mut hint);
        for _ in 0..200 {
            if b - a < 1e-14 {
                break;
            }
            if fc < fd {
                b = d;
                d = c;
                fd = fc;
                c = b - phi * (b - a);
                fc = g(c, &mut hint);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + phi * (b - a);
                fd = g(d, &mut hint);
            }
        }
        x = 0.5 * (a + b);
        let v = g(x, &mut hint);
        let vs = g(self.samples[i], &mut hint);
        if vs < v {
            (self.samples[i], vs)
        } else {
            (x, v)
        }
    }

    /// Contact point data at the wheel coordinate `yw`.
    pub(crate) fn point(&self, yw: f64, y: f64, phi: f64, zc: f64) -> Option<ContactPoint> {
        let (sp, cp) = phi.sin_cos();
        let mut hint = 0usize;
        let w = self.wheel.eval(yw)?;
        let p = self.pieces(yw, y, sp, cp, &mut hint)?;
        let r = self.r_tape - w.z;
        let s = self.sigma * (self.a + yw);
        let yy = s * cp + r * sp;
        let zz = s * sp - r * cp;
        let yr = p.3;
        let zr = self.rail.z_at(yr)?;
        let (sb, cb) = self.inclination.sin_cos();
        Some(ContactPoint {
            y_wheel: yw,
            y_rail: yr * cb + zr * sb,
            r,
            delta: w.dz.atan(),
            y: yy,
            z: zz,
            gap: zc + p.0,
        })
    }

    /// d v / d φ at the wheel coordinate `yw` (envelope-theorem derivative of M).
    pub(crate) fn dv_dphi(&self, yw: f64, y: f64, sp: f64, cp: f64) -> f64 {
        let Some(w) = self.wheel.eval(yw) else {
            return 0.0;
        };
        let r = self.r_tape - w.z;
        let s = self.sigma * (self.a + yw);
        let yy = y + s * cp + r * sp;
        let yr = self.y_gauge + self.sigma * yy - self.half_gauge;
        let h1 = match self.rail.eval(yr) {
            Some(rp) => self.sigma * rp.dz,
            None => 0.0,
        };
        (s * cp + r * sp) - h1 * (-s * sp + r * cp)
    }
}

/// A region of a wheel profile (its lateral coordinate), e.g. the tread or the flange.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Region {
    /// Lower bound (m).
    pub lo: f64,
    /// Upper bound (m).
    pub hi: f64,
}

impl Region {
    /// The whole line.
    pub const ALL: Region = Region {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
}

/// Result for one wheel.
#[derive(Debug, Clone, PartialEq)]
pub struct SideSolution {
    /// The active contact (global minimum of the gap).
    pub contact: ContactPoint,
    /// A second contact point (a distinct local minimum with gap below the tolerance).
    pub second: Option<ContactPoint>,
    /// All distinct local minima `(y_w, gap)` (separated by humps above the tolerance),
    /// including the active one.
    pub minima: Vec<(f64, f64)>,
    /// The active contact lies on the first or last usable sample of the region (edge of the
    /// wheel region or of the rail): not a genuine interior contact.
    pub at_boundary: bool,
    /// For each distinct local minimum, the sample index (into the region's samples).
    minima_idx: Vec<usize>,
    /// Gap on the samples of the region (∞ where no rail).
    gaps: Vec<f64>,
    /// First sample index of the region.
    i0: usize,
}

impl SideSolution {
    /// Wheel coordinate of the largest gap between two sampled minima (for the region split).
    pub fn hump_location(&self, a: f64, b: f64, samples: &[f64]) -> f64 {
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let mut best = f64::NEG_INFINITY;
        let mut at = 0.5 * (lo + hi);
        for (k, g) in self.gaps.iter().enumerate() {
            let yw = samples[self.i0 + k];
            if yw > lo && yw < hi && g.is_finite() && *g > best {
                best = *g;
                at = yw;
            }
        }
        at
    }

    /// Sample index (global) of each distinct minimum.
    pub fn minima_indices(&self) -> &[usize] {
        &self.minima_idx
    }
}

/// Rigid contact of the wheelset at one lateral shift.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Lateral shift of the wheelset relative to the track (m, positive left).
    pub y: f64,
    /// Roll angle (rad, left side up).
    pub phi: f64,
    /// Axle-centre height (m, track frame).
    pub zc: f64,
    /// Left wheel.
    pub left: SideSolution,
    /// Right wheel.
    pub right: SideSolution,
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The wheel region has no point above its rail.
    #[error("{side} wheel has no point above its rail at shift {y} m")]
    NoRailBelow {
        /// Side.
        side: &'static str,
        /// Shift (m).
        y: f64,
    },
    /// The roll iteration did not converge.
    #[error("roll iteration did not converge at shift {y} m (residual {residual} m)")]
    NoConvergence {
        /// Shift (m).
        y: f64,
        /// Final residual (m).
        residual: f64,
    },
}

/// The mounted pair and the solver settings.
#[derive(Debug, Clone)]
pub struct Pair {
    /// Left side.
    pub left: MountedSide,
    /// Right side.
    pub right: MountedSide,
    /// Second-point gap tolerance (m).
    pub point_tol: f64,
    /// Hump tolerance (m).
    pub hump_tol: f64,
}

struct Scratch {
    vl: Vec<f64>,
    vr: Vec<f64>,
}

impl Pair {
    /// Solves the rigid contact at shift `y` with wheel regions `reg_l`, `reg_r`, starting the
    /// roll iteration at `phi0`.
    pub fn solve(
        &self,
        y: f64,
        reg_l: Region,
        reg_r: Region,
        phi0: f64,
    ) -> Result<Solution, SolveError> {
        let il = self.left.region_indices(reg_l);
        let ir = self.right.region_indices(reg_r);
        let mut sc = Scratch {
            vl: Vec::with_capacity(il.1.saturating_sub(il.0) + 1),
            vr: Vec::with_capacity(ir.1.saturating_sub(ir.0) + 1),
        };
        if il.0 > il.1 {
            return Err(SolveError::NoRailBelow { side: "left", y });
        }
        if ir.0 > ir.1 {
            return Err(SolveError::NoRailBelow { side: "right", y });
        }
        // M and dM/dphi for one side.
        let side_m = |ms: &MountedSide,
                      reg: (usize, usize),
                      phi: f64,
                      vals: &mut Vec<f64>|
         -> Option<(f64, f64, f64)> {
            let (sp, cp) = phi.sin_cos();
            let (ib, first, last) = ms.scan(reg, y, sp, cp, vals)?;
            let (yw, v) = ms.refine(ib, first, last, y, sp, cp);
            Some((v, ms.dv_dphi(yw, y, sp, cp), yw))
        };
        let eval = |phi: f64, sc: &mut Scratch| -> Result<(f64, f64), SolveError> {
            let l = side_m(&self.left, il, phi, &mut sc.vl)
                .ok_or(SolveError::NoRailBelow { side: "left", y })?;
            let r = side_m(&self.right, ir, phi, &mut sc.vr)
                .ok_or(SolveError::NoRailBelow { side: "right", y })?;
            Ok((l.0 - r.0, l.1 - r.1))
        };
        let mut phi = phi0;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut res = f64::INFINITY;
        let mut converged = false;
        for _ in 0..200 {
            let (f, df) = eval(phi, &mut sc)?;
            res = f;
            if f.abs() < 1e-14 {
                converged = true;
                break;
            }
            if f < 0.0 {
                lo = lo.max(phi);
            } else {
                hi = hi.min(phi);
            }
            let mut next = if df > 0.0 { phi - f / df } else { f64::NAN };
            if lo.is_finite() && hi.is_finite() {
                if !(next > lo && next < hi) {
                    next = 0.5 * (lo + hi);
                }
                if hi - lo < 1e-16 {
                    converged = true;
                    break;
                }
            } else if !next.is_finite() || (next - phi).abs() > 0.05 {
                next = phi + if f < 0.0 { 0.05 } else { -0.05 };
            }
            if (next - phi).abs() < 1e-17 {
                converged = true;
                break;
            }
            phi = next;
        }
        if !converged {
            return Err(SolveError::NoConvergence { y, residual: res });
        }
        // Final evaluation at phi: vals filled, M_L.
        let (sp, cp) = phi.sin_cos();
        let (ibl, fl, ll) = self
            .left
            .scan(il, y, sp, cp, &mut sc.vl)
            .ok_or(SolveError::NoRailBelow { side: "left", y })?;
        let (ywl, vl) = self.left.refine(ibl, fl, ll, y, sp, cp);
        let zc = -vl;
        let left = self.side_solution(&self.left, il, &sc.vl, (ibl, fl, ll), ywl, y, phi, zc);
        let (ibr, fr, lr) = self
            .right
            .scan(ir, y, sp, cp, &mut sc.vr)
            .ok_or(SolveError::NoRailBelow { side: "right", y })?;
        let (ywr, _) = self.right.refine(ibr, fr, lr, y, sp, cp);
        let right = self.side_solution(&self.right, ir, &sc.vr, (ibr, fr, lr), ywr, y, phi, zc);
        Ok(Solution {
            y,
            phi,
            zc,
            left,
            right,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn side_solution(
        &self,
        ms: &MountedSide,
        reg: (usize, usize),
        vals: &[f64],
        scan: (usize, usize, usize),
        yw_best: f64,
        y: f64,
        phi: f64,
        zc: f64,
    ) -> SideSolution {
        let (ib, first, last) = scan;
        let (sp, cp) = phi.sin_cos();
        let gaps: Vec<f64> = vals.iter().map(|v| zc + v).collect();
        let i0 = reg.0;
        let g = |i: usize| gaps[i - i0];
        // Discrete local minima (plateaus: take the first index).
        let mut mins: Vec<usize> = Vec::new();
        for i in first..=last {
            let gi = g(i);
            if !gi.is_finite() {
                continue;
            }
            let left_ok = i == first || g(i - 1) > gi;
            let right_ok = i == last || g(i + 1) >= gi;
            if left_ok && right_ok {
                mins.push(i);
            }
        }
        if !mins.contains(&ib) {
            mins.push(ib);
            mins.sort_unstable();
        }
        // Keep minima distinct from the global one by a hump, merging neighbours without one.
        let hump = |a: usize, b: usize| -> f64 {
            let (p, q) = if a < b { (a, b) } else { (b, a) };
            let mut m = f64::NEG_INFINITY;
            for i in p..=q {
                let gi = g(i);
                if gi.is_finite() {
                    m = m.max(gi);
                } else {
                    return f64::INFINITY;
                }
            }
            m - g(a).max(g(b))
        };
        // Greedy clustering in order of increasing gap.
        let mut order = mins.clone();
        order.sort_by(|&a, &b| g(a).partial_cmp(&g(b)).unwrap_or(std::cmp::Ordering::Equal));
        let mut distinct: Vec<usize> = Vec::new();
        for &m in &order {
            if distinct.iter().all(|&d| hump(d, m) > self.hump_tol) {
                distinct.push(m);
            }
        }
        let contact = ms.point(yw_best, y, phi, zc).unwrap_or(ContactPoint {
            y_wheel: yw_best,
            y_rail: 0.0,
            r: ms.r_tape,
            delta: 0.0,
            y: 0.0,
            z: -ms.r_tape,
            gap: 0.0,
        });
        let mut minima = vec![(yw_best, contact.gap)];
        let mut minima_idx = vec![ib];
        let mut second: Option<ContactPoint> = None;
        for &m in distinct.iter().filter(|&&m| m != ib) {
            let (yw, v) = ms.refine(m, first, last, y, sp, cp);
            let gap = zc + v;
            minima.push((yw, gap));
            minima_idx.push(m);
            if gap <= self.point_tol {
                if let Some(p) = ms.point(yw, y, phi, zc) {
                    let better = match &second {
                        None => true,
                        Some(s) => p.gap < s.gap,
                    };
                    if better {
                        second = Some(p);
                    }
                }
            }
        }
        SideSolution {
            contact,
            second,
            minima,
            at_boundary: ib == first || ib == last,
            minima_idx,
            gaps,
            i0,
        }
    }
}
