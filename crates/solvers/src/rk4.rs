//! Fixed-step classical RK4 with event localisation inside the step.
//!
//! Approximations (named, as the project rules require):
//! - Dense output between step ends is the cubic Hermite interpolant built from the step's end
//!   values and derivatives (local error `O(h^4)`, one order below RK4's local `O(h^5)`).
//! - A zero crossing is only seen if the guard has opposite signs at the two ends of a step; two
//!   crossings inside one step cancel and are missed.
//! - The crossing time is the root of the guard evaluated along the Hermite interpolant
//!   (Illinois regula falsi, tolerance `event_time_tol * max(|t|, h)`), returned on the far side
//!   of the crossing; the step is then redone with RK4 to exactly that time.

use crate::engine::{check_finite, guarded, guarded_plain, Advance, Engine, Failure, OdeSystem};
use crate::error::ErrorKind;
use crate::options::StepSchedule;
use crate::result::Stats;
use crate::system::{Direction, EvalError, HybridModel, StateMut, Transition};

/// Whether guard values `a` (step start) and `b` (later) show a crossing in direction `d`.
/// A guard starting exactly at zero never counts as crossing (it was handled, or it is judged
/// by the driver's event iteration).
pub(crate) fn crossed(d: Direction, a: f64, b: f64) -> bool {
    match d {
        Direction::Falling => a > 0.0 && b <= 0.0,
        Direction::Rising => a < 0.0 && b >= 0.0,
        Direction::Both => (a > 0.0 && b <= 0.0) || (a < 0.0 && b >= 0.0),
    }
}

/// Two times equal up to round-off.
pub(crate) fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 64.0 * f64::EPSILON * a.abs().max(b.abs())
}

/// Cubic Hermite interpolation on `[ta, tb]` at `s`.
#[allow(clippy::too_many_arguments)]
fn hermite(
    ta: f64,
    xa: &[f64],
    fa: &[f64],
    tb: f64,
    xb: &[f64],
    fb: &[f64],
    s: f64,
    out: &mut [f64],
) {
    let h = tb - ta;
    let th = (s - ta) / h;
    let th2 = th * th;
    let th3 = th2 * th;
    let h00 = 2.0 * th3 - 3.0 * th2 + 1.0;
    let h10 = th3 - 2.0 * th2 + th;
    let h01 = -2.0 * th3 + 3.0 * th2;
    let h11 = th3 - th2;
    for i in 0..out.len() {
        out[i] = h00 * xa[i] + h10 * h * fa[i] + h01 * xb[i] + h11 * h * fb[i];
    }
}

/// Fixed-step RK4 engine.
pub(crate) struct Rk4Engine<'m> {
    model: &'m mut dyn OdeSystem,
    schedule: StepSchedule,
    h: f64,
    event_tol: f64,
    // Last integrated interval (ta, tb]; (tb, xb) is the internal point.
    ta: f64,
    xa: Vec<f64>,
    fa: Vec<f64>,
    tb: f64,
    xb: Vec<f64>,
    fb: Vec<f64>,
    gb: Vec<f64>,
    dirs: Vec<Direction>,
    /// A located root at `tb`, not yet reported.
    pending: Option<Vec<usize>>,
    // Current (returned) point.
    t: f64,
    x: Vec<f64>,
    // Scratch.
    k: [Vec<f64>; 4],
    xt: Vec<f64>,
    sx: Vec<f64>,
    sf: Vec<f64>,
    sg: Vec<f64>,
    steps: u64,
    rhs_evals: u64,
    switch_evals: u64,
}

impl<'m> Rk4Engine<'m> {
    pub fn new(
        model: &'m mut dyn OdeSystem,
        schedule: StepSchedule,
        event_time_tol: f64,
        t0: f64,
        x0: &[f64],
    ) -> Result<Self, Failure> {
        let n = x0.len();
        let mut e = Rk4Engine {
            model,
            schedule,
            h: 0.0,
            event_tol: event_time_tol,
            ta: t0,
            xa: x0.to_vec(),
            fa: vec![0.0; n],
            tb: t0,
            xb: x0.to_vec(),
            fb: vec![0.0; n],
            gb: Vec::new(),
            dirs: Vec::new(),
            pending: None,
            t: t0,
            x: x0.to_vec(),
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            xt: vec![0.0; n],
            sx: vec![0.0; n],
            sf: vec![0.0; n],
            sg: Vec::new(),
            steps: 0,
            rhs_evals: 0,
            switch_evals: 0,
        };
        e.restart(t0)?;
        Ok(e)
    }

    fn rhs(&mut self, t: f64, x: &[f64], out: &mut [f64]) -> Result<(), Failure> {
        self.rhs_evals += 1;
        let model = &mut *self.model;
        out.fill(f64::NAN); // a component the model leaves unwritten is caught as non-finite
        guarded("rhs", t, x, || model.rhs(t, x, out)).map_err(recoverable_is_fatal)?;
        check_finite("rhs", t, x, out)
    }

    fn guards(&mut self, t: f64, x: &[f64], out: &mut [f64]) -> Result<(), Failure> {
        if out.is_empty() {
            return Ok(());
        }
        self.switch_evals += 1;
        let model = &mut *self.model;
        out.fill(f64::NAN);
        guarded("ode_switches", t, x, || model.ode_switches(t, x, out))
            .map_err(recoverable_is_fatal)?;
        check_finite("ode_switches", t, x, out)
    }

    /// One RK4 step of length `h` from `(t, x)` with `f = f(t, x)` given; result in `out`.
    fn step(
        &mut self,
        t: f64,
        x: &[f64],
        f: &[f64],
        h: f64,
        out: &mut [f64],
    ) -> Result<(), Failure> {
        let n = x.len();
        let mut k = std::mem::take(&mut self.k);
        let mut xt = std::mem::take(&mut self.xt);
        let r = (|| {
            for i in 0..n {
                xt[i] = x[i] + 0.5 * h * f[i];
            }
            self.rhs(t + 0.5 * h, &xt, &mut k[1])?;
            for i in 0..n {
                xt[i] = x[i] + 0.5 * h * k[1][i];
            }
            self.rhs(t + 0.5 * h, &xt, &mut k[2])?;
            for i in 0..n {
                xt[i] = x[i] + h * k[2][i];
            }
            self.rhs(t + h, &xt, &mut k[3])?;
            for i in 0..n {
                out[i] = x[i] + h / 6.0 * (f[i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
            }
            Ok(())
        })();
        self.k = k;
        self.xt = xt;
        self.steps += 1;
        r?;
        check_finite("rk4 step (state)", t + h, x, out)
    }

    fn schedule_step(&mut self) -> Result<f64, Failure> {
        match &self.schedule {
            StepSchedule::Fixed(h) => Ok(*h),
            StepSchedule::ByModeClass(table) => {
                let model = &*self.model;
                let class = guarded_plain("mode_class", self.t, || model.mode_class())?;
                self.schedule.step(class).ok_or_else(|| {
                    Failure::new(
                        ErrorKind::StepClass {
                            len: table.len(),
                            class,
                        },
                        self.t,
                        None,
                    )
                })
            }
        }
    }

    /// Guard `i` along the Hermite interpolant of the interval `(t0, x0, f0) .. (t1, x1, f1)`.
    #[allow(clippy::too_many_arguments)]
    fn guard_on_hermite(
        &mut self,
        iv: &Interval<'_>,
        s: f64,
        xs: &mut [f64],
        g: &mut [f64],
    ) -> Result<(), Failure> {
        hermite(iv.t0, iv.x0, iv.f0, iv.t1, iv.x1, iv.f1, s, xs);
        self.guards(s, xs, g)
    }

    /// Locate the crossing of guard `i` in `(lo, hi]`; returns a time on the far side.
    fn locate(
        &mut self,
        iv: &Interval<'_>,
        i: usize,
        g_start: f64,
        g_end: f64,
        tol: f64,
    ) -> Result<f64, Failure> {
        let d = self.dirs[i];
        let (mut lo, mut hi) = (iv.t0, iv.t1);
        let (mut flo, mut fhi) = (g_start, g_end);
        let mut xs = vec![0.0; iv.x0.len()];
        let mut g = vec![0.0; self.gb.len()];
        let mut side = 0i8;
        for _ in 0..200 {
            if hi - lo <= tol {
                break;
            }
            let mut s = if fhi != flo {
                hi - fhi * (hi - lo) / (fhi - flo)
            } else {
                0.5 * (lo + hi)
            };
            if !(s > lo && s < hi) {
                s = 0.5 * (lo + hi);
            }
            self.guard_on_hermite(iv, s, &mut xs, &mut g)?;
            let fs = g[i];
            if crossed(d, g_start, fs) {
                hi = s;
                fhi = fs;
                if side == -1 {
                    flo *= 0.5; // Illinois: damp the retained end
                }
                side = -1;
            } else {
                lo = s;
                flo = fs;
                if side == 1 {
                    fhi *= 0.5;
                }
                side = 1;
            }
        }
        Ok(hi)
    }
}

/// A step interval with end values and derivatives.
struct Interval<'a> {
    t0: f64,
    x0: &'a [f64],
    f0: &'a [f64],
    t1: f64,
    x1: &'a [f64],
    f1: &'a [f64],
}

/// A fixed-step scheme cannot retry a step: a recoverable model error stops the run.
fn recoverable_is_fatal(f: Failure) -> Failure {
    match *f.kind {
        ErrorKind::Model {
            callback,
            error: EvalError::Recoverable(m),
        } => Failure::new(
            ErrorKind::Model {
                callback,
                error: EvalError::Fatal(format!("{m} (RK4 has a fixed step and cannot retry)")),
            },
            f.t,
            f.state,
        ),
        _ => f,
    }
}

impl<'m> Engine for Rk4Engine<'m> {
    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &[f64] {
        &self.x
    }

    fn yp(&self) -> Option<&[f64]> {
        None
    }

    fn hybrid(&mut self) -> &mut dyn HybridModel {
        self.model.as_hybrid()
    }

    fn advance(&mut self, tout: f64, tstop: f64, max_steps: u64) -> Result<Advance, Failure> {
        let mut taken = 0u64;
        loop {
            if self.pending.is_some() {
                if tout < self.tb && !close(tout, self.tb) {
                    self.interpolate(tout);
                    return Ok(Advance::Reached);
                }
                let idx = self.pending.take().unwrap_or_default();
                self.t = self.tb;
                self.x.copy_from_slice(&self.xb);
                return Ok(Advance::Root(idx));
            }
            if tout <= self.tb || close(tout, self.tb) {
                if close(tout, self.tb) || tout >= self.tb {
                    self.t = tout;
                    self.x.copy_from_slice(&self.xb);
                } else {
                    self.interpolate(tout);
                }
                return Ok(Advance::Reached);
            }
            if taken >= max_steps {
                return Err(Failure::new(
                    ErrorKind::MaxSteps {
                        max_steps: self.steps,
                    },
                    self.tb,
                    Some(self.xb.clone()),
                ));
            }
            taken += 1;
            let h = self.h;
            let mut t_new = self.tb + h;
            if t_new >= tstop || tstop - t_new <= 1e-6 * h {
                t_new = tstop;
            }
            let hh = t_new - self.tb;
            let n = self.xb.len();
            let tb = self.tb;
            // Work on owned buffers (no allocation on the event-free path).
            let xb = std::mem::take(&mut self.xb);
            let fb = std::mem::take(&mut self.fb);
            let mut xn = std::mem::take(&mut self.sx);
            let mut fnew = std::mem::take(&mut self.sf);
            let mut gn = std::mem::take(&mut self.sg);
            xn.resize(n, 0.0);
            fnew.resize(n, 0.0);
            gn.resize(self.gb.len(), 0.0);
            let r = self
                .step(tb, &xb, &fb, hh, &mut xn)
                .and_then(|_| self.rhs(t_new, &xn, &mut fnew))
                .and_then(|_| self.guards(t_new, &xn, &mut gn));
            if let Err(e) = r {
                self.xb = xb;
                self.fb = fb;
                return Err(e);
            }
            let any_crossing = (0..gn.len()).any(|i| crossed(self.dirs[i], self.gb[i], gn[i]));
            if !any_crossing {
                // (ta, xa) <- (tb, xb) <- (t_new, xn); the old xa/fa/gb become scratch.
                self.sx = std::mem::replace(&mut self.xa, xb);
                self.sf = std::mem::replace(&mut self.fa, fb);
                self.xb = xn;
                self.fb = fnew;
                self.sg = std::mem::replace(&mut self.gb, gn);
                self.ta = tb;
                self.tb = t_new;
                continue;
            }
            let crossing: Vec<usize> = (0..gn.len())
                .filter(|&i| crossed(self.dirs[i], self.gb[i], gn[i]))
                .collect();
            // Localise the earliest crossing along the Hermite interpolant of this step.
            let tol = self.event_tol * t_new.abs().max(hh);
            let located = {
                let iv = Interval {
                    t0: tb,
                    x0: &xb,
                    f0: &fb,
                    t1: t_new,
                    x1: &xn,
                    f1: &fnew,
                };
                let mut roots = Vec::with_capacity(crossing.len());
                let mut res = Ok(());
                for &i in &crossing {
                    match self.locate(&iv, i, self.gb[i], gn[i], tol) {
                        Ok(r) => roots.push((i, r)),
                        Err(e) => {
                            res = Err(e);
                            break;
                        }
                    }
                }
                res.map(|_| roots)
            };
            let roots = match located {
                Ok(r) => r,
                Err(e) => {
                    self.xb = xb;
                    self.fb = fb;
                    return Err(e);
                }
            };
            let te = roots.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
            let fired: Vec<usize> = roots
                .iter()
                .filter(|r| r.1 <= te + tol)
                .map(|r| r.0)
                .collect();
            // Redo the step with RK4 to exactly the event time.
            let mut xe = vec![0.0; n];
            let mut fe = vec![0.0; n];
            let mut ge = vec![0.0; self.gb.len()];
            let r = self
                .step(tb, &xb, &fb, te - tb, &mut xe)
                .and_then(|_| self.rhs(te, &xe, &mut fe))
                .and_then(|_| self.guards(te, &xe, &mut ge));
            if let Err(e) = r {
                self.xb = xb;
                self.fb = fb;
                return Err(e);
            }
            for &i in &fired {
                // The RK4 state may sit a round-off short of the crossing the Hermite
                // interpolant located; mark the guard as handled so it is not found again.
                if !crossed(self.dirs[i], self.gb[i], ge[i]) {
                    ge[i] = 0.0;
                }
            }
            self.sx = std::mem::replace(&mut self.xa, xb);
            self.sf = std::mem::replace(&mut self.fa, fb);
            self.xb = xe;
            self.fb = fe;
            self.sg = std::mem::replace(&mut self.gb, ge);
            self.ta = tb;
            self.tb = te;
            self.pending = Some(fired);
        }
    }

    fn switches(&mut self, lookahead: f64, out: &mut Vec<f64>) -> Result<(), Failure> {
        let model = &*self.model;
        let nsw = guarded_plain("num_switches", self.t, || model.num_switches())?;
        out.clear();
        out.resize(nsw, 0.0);
        if nsw == 0 {
            return Ok(());
        }
        let t = self.t;
        let x = self.x.clone();
        if lookahead > 0.0 {
            let mut f = vec![0.0; x.len()];
            self.rhs(t, &x, &mut f)?;
            let xa: Vec<f64> = x.iter().zip(&f).map(|(a, b)| a + lookahead * b).collect();
            self.guards(t + lookahead, &xa, out)
        } else {
            self.guards(t, &x, out)
        }
    }

    fn transition(&mut self, fired: &[usize]) -> Result<Transition, Failure> {
        let t = self.t;
        let before = self.x.clone();
        let model = &mut *self.model;
        let x = &mut self.x;
        let tr = guarded("transition", t, &before, || {
            model.transition(t, fired, StateMut::Ode(x))
        })?;
        check_finite("transition", t, &before, &self.x)?;
        Ok(tr)
    }

    fn restart(&mut self, _next_target: f64) -> Result<(), Failure> {
        let t = self.t;
        let x = self.x.clone();
        let mut f = vec![0.0; x.len()];
        self.rhs(t, &x, &mut f)?;
        let model = &*self.model;
        let (nsw, dirs) = guarded_plain("num_switches/switch_info", t, || {
            let k = model.num_switches();
            (
                k,
                (0..k)
                    .map(|i| model.switch_info(i).direction)
                    .collect::<Vec<_>>(),
            )
        })?;
        let mut g = vec![0.0; nsw];
        self.guards(t, &x, &mut g)?;
        self.dirs = dirs;
        self.ta = t;
        self.tb = t;
        self.xa.copy_from_slice(&x);
        self.xb.copy_from_slice(&x);
        self.fa.copy_from_slice(&f);
        self.fb = f;
        self.gb = g;
        self.pending = None;
        self.h = self.schedule_step()?;
        Ok(())
    }

    fn stats(&self) -> Stats {
        Stats {
            steps: self.steps,
            rhs_evals: self.rhs_evals,
            switch_evals: self.switch_evals,
            ..Stats::default()
        }
    }
}

impl Rk4Engine<'_> {
    fn interpolate(&mut self, s: f64) {
        self.t = s;
        if self.tb > self.ta {
            hermite(
                self.ta,
                &self.xa,
                &self.fa,
                self.tb,
                &self.xb,
                &self.fb,
                s,
                &mut self.x,
            );
        } else {
            self.x.copy_from_slice(&self.xb);
        }
    }
}
