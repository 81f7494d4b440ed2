//! The hybrid driver: one event/mode loop over RK4, CVODE and IDA.
//!
//! Loop: integrate to the next output sample, known stop time or root; at a root, filter out
//! repeats (a reported guard must still "demand a change", judged at the look-ahead point), call
//! [`HybridModel::transition`], then evaluate the new mode's guards at the same state and keep
//! applying transitions while any demands a change (event iteration, bounded); re-initialise the
//! solver (CVODE `ReInit`, IDA `ReInit` + `CalcIC`, RK4 restart) and continue. Every transition
//! is recorded; too many events in a short window stop the run with a chattering error naming
//! the guards.
//!
//! "Demands a change": guard `g` with direction `Falling` (valid while `g > 0`) demands a change
//! when its look-ahead value `g(t + tau, x + tau x')` is negative; `Rising` when positive;
//! guards with direction `Both` only fire on crossings, never in the event iteration.
//!
//! At a stop time from [`HybridModel::stop_times`] the driver first calls `transition` with no
//! fired guard if the model has jump conditions there (`jumps_at_stop_times`, e.g. velocities
//! relative to a frame whose angular velocity jumps), then calls it with guards only if a guard demands a change; it always
//! re-initialises the solver there.

use std::collections::VecDeque;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

use crate::cvode::{CvodeEngine, Lmm};
use crate::engine::{
    guarded_plain, Advance, DaeSystem, Engine, Failure, Forward, OdeAsDae, OdeSystem,
};
use crate::error::{ErrorKind, SolverError};
use crate::ida::IdaEngine;
use crate::options::{EventWindow, Options, Solver, StepSchedule, Tolerance};
use crate::result::{EventKind, EventRecord, FiredGuard, SimResult, Stats, Trajectory};
use crate::rk4::{close, Rk4Engine};
use crate::sundials::panic_message;
use crate::system::{DaeModel, Direction, HybridModel, OdeModel};

impl Solver {
    /// Simulate an ODE-form model from `(t0, x0)` to `options.t_end`.
    ///
    /// `Solver::Ida` integrates the ODE as the residual `x' - f(t, x) = 0` (all components
    /// differential; the samples then also carry `x'`). `progress` is called with the time of
    /// every output sample. The result keeps everything up to a failure.
    pub fn simulate_ode<M: OdeModel + HybridModel + ?Sized>(
        &self,
        model: &mut M,
        t0: f64,
        x0: &[f64],
        options: &Options,
        progress: Option<&mut dyn FnMut(f64)>,
    ) -> SimResult {
        crate::vector_state::clear_upper_vector_state();
        let start = Instant::now();
        let n = model.ode_dim();
        let with_yp = matches!(self, Solver::Ida);
        let mut run = Run::new(self.name(), n, with_yp, t0, x0, options, progress);
        if let Err(e) = validate(self, t0, x0, None, n, options) {
            return run.fail_early(e, start);
        }
        let mut fwd = Forward(model);
        let model: &mut dyn OdeSystem = &mut fwd;
        let outcome = catch_unwind(AssertUnwindSafe(|| match self {
            Solver::Rk4 { schedule } => {
                let eng = Rk4Engine::new(model, schedule.clone(), options.event_time_tol, t0, x0);
                run.go(eng)
            }
            Solver::CvodeBdf | Solver::CvodeAdams => {
                let lmm = if matches!(self, Solver::CvodeBdf) {
                    Lmm::Bdf
                } else {
                    Lmm::Adams
                };
                let eng = CvodeEngine::new(model, lmm, t0, x0, options);
                run.go(eng)
            }
            Solver::Ida => {
                let mut adapter = OdeAsDae::new(model);
                // y' from the model at t0 (CalcIC recomputes it anyway).
                let mut yp0 = vec![0.0; n];
                let first = run.first_target();
                let ok =
                    crate::engine::guarded("rhs", t0, x0, || adapter.inner.rhs(t0, x0, &mut yp0));
                match ok {
                    Err(f) => run.go::<IdaEngine<'_>>(Err(f)),
                    Ok(()) => {
                        let eng = IdaEngine::new(&mut adapter, t0, x0, &yp0, options, true, first);
                        run.go(eng)
                    }
                }
            }
        }));
        run.finish(outcome, start)
    }

    /// Simulate a DAE-form model from `(t0, y0, yp0)` to `options.t_end` (IDA only; other
    /// solvers return an [`ErrorKind::Unsupported`] error). With
    /// [`Options::calc_ic_at_start`], inconsistent algebraic `y` and differential `y'` are
    /// repaired first (`IDACalcIC`, `IDA_YA_YDP_INIT`).
    pub fn simulate_dae<M: DaeModel + HybridModel + ?Sized>(
        &self,
        model: &mut M,
        t0: f64,
        y0: &[f64],
        yp0: &[f64],
        options: &Options,
        progress: Option<&mut dyn FnMut(f64)>,
    ) -> SimResult {
        crate::vector_state::clear_upper_vector_state();
        let start = Instant::now();
        let n = model.dae_dim();
        let mut run = Run::new(self.name(), n, true, t0, y0, options, progress);
        if !matches!(self, Solver::Ida) {
            let e = SolverError {
                t: t0,
                mode: model.mode_label(),
                state: y0.to_vec(),
                kind: ErrorKind::Unsupported {
                    solver: self.name(),
                    form: "DAE",
                },
            };
            return run.fail_early(e, start);
        }
        if let Err(e) = validate(self, t0, y0, Some(yp0), n, options) {
            return run.fail_early(e, start);
        }
        let mut fwd = Forward(model);
        let model: &mut dyn DaeSystem = &mut fwd;
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let first = run.first_target();
            let eng = IdaEngine::new(model, t0, y0, yp0, options, options.calc_ic_at_start, first);
            run.go(eng)
        }));
        run.finish(outcome, start)
    }
}

fn bad(field: impl Into<String>, reason: impl Into<String>, t0: f64, x0: &[f64]) -> SolverError {
    SolverError {
        t: t0,
        mode: String::new(),
        state: x0.to_vec(),
        kind: ErrorKind::InvalidInput {
            field: field.into(),
            reason: reason.into(),
        },
    }
}

#[allow(clippy::result_large_err)] // cold path, once per run
fn validate(
    solver: &Solver,
    t0: f64,
    x0: &[f64],
    yp0: Option<&[f64]>,
    n: usize,
    o: &Options,
) -> Result<(), SolverError> {
    let b = |f: &str, r: String| Err(bad(f, r, t0, x0));
    if n == 0 {
        return b("model dimension", "the model has no state variables".into());
    }
    if x0.len() != n {
        return b(
            "initial state",
            format!("length {} but the model dimension is {n}", x0.len()),
        );
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return b(
            &format!("initial state[{i}]"),
            format!("not finite ({})", x0[i]),
        );
    }
    if let Some(yp) = yp0 {
        if yp.len() != n {
            return b(
                "initial derivative",
                format!("length {} but dimension is {n}", yp.len()),
            );
        }
        if let Some(i) = yp.iter().position(|v| !v.is_finite()) {
            return b(
                &format!("initial derivative[{i}]"),
                format!("not finite ({})", yp[i]),
            );
        }
    }
    if !t0.is_finite() {
        return b("t0", format!("not finite ({t0})"));
    }
    if !(o.t_end.is_finite() && o.t_end > t0) {
        return b(
            "Options::t_end",
            format!("{} must be finite and greater than t0 = {t0}", o.t_end),
        );
    }
    if !(o.rtol.is_finite() && o.rtol > 0.0) {
        return b(
            "Options::rtol",
            format!("{} must be finite and positive", o.rtol),
        );
    }
    if let Some(d) = o.ida_delta_cj {
        // IDA would silently use its default outside (0, 1)
        if !(d > 0.0 && d < 1.0) {
            return b(
                "Options::ida_delta_cj",
                format!("{d} must lie strictly between 0 and 1"),
            );
        }
    }
    match &o.atol {
        Tolerance::Scalar(a) => {
            if !(a.is_finite() && *a >= 0.0) {
                return b(
                    "Options::atol",
                    format!("{a} must be finite and non-negative"),
                );
            }
        }
        Tolerance::Vector(v) => {
            if v.len() != n {
                return b(
                    "Options::atol",
                    format!("{} entries for dimension {n}", v.len()),
                );
            }
            if let Some(i) = v.iter().position(|a| !(a.is_finite() && *a >= 0.0)) {
                return b(
                    &format!("Options::atol[{i}]"),
                    format!("{} must be >= 0", v[i]),
                );
            }
        }
    }
    let pos = |f: &str, v: Option<f64>| -> Result<(), SolverError> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                Err(bad(f, format!("{x} must be finite and positive"), t0, x0))
            }
            _ => Ok(()),
        }
    };
    pos("Options::h0", o.h0)?;
    pos("Options::hmax", o.hmax)?;
    pos("Options::hmin", o.hmin)?;
    if let (Some(lo), Some(hi)) = (o.hmin, o.hmax) {
        if lo > hi {
            return b(
                "Options::hmin",
                format!("{lo} exceeds Options::hmax = {hi}"),
            );
        }
    }
    pos("Options::output_interval", o.output_interval)?;
    if let Some(w) = o.event_window {
        pos("Options::event_window.duration", Some(w.duration))?;
        pos("Options::event_window.interval", Some(w.interval))?;
        if w.duration / w.interval > MAX_WINDOW_SAMPLES {
            return b(
                "Options::event_window",
                format!(
                    "duration / interval = {} exceeds {MAX_WINDOW_SAMPLES} samples per event",
                    w.duration / w.interval
                ),
            );
        }
    }
    if let Some(q) = o.max_order {
        let lim = match solver {
            Solver::CvodeAdams => 12,
            _ => 5,
        };
        if q == 0 || q > lim {
            return b("Options::max_order", format!("{q} outside 1..={lim}"));
        }
    }
    for (i, &ts) in o.output_times.iter().enumerate() {
        if !(ts.is_finite() && ts >= t0 && ts <= o.t_end) {
            return b(
                &format!("Options::output_times[{i}]"),
                format!("{ts} outside [t0, t_end]"),
            );
        }
    }
    if o.max_steps == 0 {
        return b("Options::max_steps", "must be at least 1".into());
    }
    if let Some(r) = o.max_steps_per_second {
        if !(r.is_finite() && r > 0.0) {
            return b(
                "Options::max_steps_per_second",
                format!("must be positive and finite, got {r}"),
            );
        }
    }
    if o.max_event_iterations == 0 {
        return b("Options::max_event_iterations", "must be at least 1".into());
    }
    if !(o.chatter_window.is_finite() && o.chatter_window >= 0.0) {
        return b(
            "Options::chatter_window",
            format!("{} must be >= 0", o.chatter_window),
        );
    }
    if !(o.event_time_tol.is_finite() && o.event_time_tol > 0.0) {
        return b(
            "Options::event_time_tol",
            format!("{} must be > 0", o.event_time_tol),
        );
    }
    if !(o.guard_lookahead.is_finite() && o.guard_lookahead > 0.0) {
        return b(
            "Options::guard_lookahead",
            format!("{} must be > 0", o.guard_lookahead),
        );
    }
    if let Solver::Rk4 { schedule } = solver {
        let steps: Vec<f64> = match schedule {
            StepSchedule::Fixed(h) => vec![*h],
            StepSchedule::ByModeClass(v) => v.clone(),
        };
        if steps.is_empty() {
            return b("StepSchedule::ByModeClass", "empty step table".into());
        }
        if let Some(i) = steps.iter().position(|h| !(h.is_finite() && *h > 0.0)) {
            return b(
                &format!("StepSchedule step[{i}]"),
                format!("{} must be > 0", steps[i]),
            );
        }
    }
    Ok(())
}

/// Output sample times: the regular grid `t0 + k dt`, the extra times and `t_end`.
struct Clock {
    t0: f64,
    dt: Option<f64>,
    k: u64,
    extra: Vec<f64>,
    next_extra: usize,
    t_end: f64,
    /// The sample at `t_end` has been taken.
    done: bool,
}

impl Clock {
    fn new(t0: f64, o: &Options) -> Self {
        let mut extra: Vec<f64> = o.output_times.iter().copied().filter(|&t| t > t0).collect();
        extra.sort_by(f64::total_cmp);
        extra.dedup();
        Clock {
            t0,
            dt: o.output_interval,
            k: 1,
            extra,
            next_extra: 0,
            t_end: o.t_end,
            done: false,
        }
    }

    fn next(&self) -> f64 {
        if self.done {
            return f64::INFINITY;
        }
        let mut t = self.t_end;
        if let Some(dt) = self.dt {
            t = t.min(self.t0 + self.k as f64 * dt);
        }
        if let Some(&e) = self.extra.get(self.next_extra) {
            t = t.min(e);
        }
        t
    }

    /// Add the samples of an event window: `t` itself (unless `sampled_at_t`: the instant was
    /// already sampled, e.g. a stop time on the grid) and every `w.interval` after it up to
    /// `t + w.duration` (not beyond `t_end`), keeping the extra times sorted and unique.
    fn add_window(&mut self, t: f64, w: EventWindow, sampled_at_t: bool) {
        let n = (w.duration / w.interval).floor() as u64;
        let first = u64::from(sampled_at_t);
        let mut times: Vec<f64> = (first..=n)
            .map(|k| t + k as f64 * w.interval)
            .filter(|&s| s <= self.t_end)
            .collect();
        let mut rest = self.extra.split_off(self.next_extra);
        self.extra.clear();
        self.next_extra = 0;
        rest.append(&mut times);
        rest.sort_by(f64::total_cmp);
        rest.dedup_by(|a, b| close(*a, *b));
        self.extra = rest;
    }

    /// Drop every sample time up to `t` (inclusive, up to round-off).
    fn pass(&mut self, t: f64) {
        if t >= self.t_end || close(t, self.t_end) {
            self.done = true;
        }
        if let Some(dt) = self.dt {
            while {
                let s = self.t0 + self.k as f64 * dt;
                s < t || close(s, t)
            } {
                self.k += 1;
            }
        }
        while let Some(&e) = self.extra.get(self.next_extra) {
            if e < t || close(e, t) {
                self.next_extra += 1;
            } else {
                break;
            }
        }
    }
}

/// Most samples one event window may add ([`Options::event_window`]).
const MAX_WINDOW_SAMPLES: f64 = 1e6;

/// State of one run (everything the result keeps, plus loop bookkeeping).
struct Run<'p> {
    result: SimResult,
    opts: Options,
    t0: f64,
    clock: Clock,
    progress: Option<&'p mut dyn FnMut(f64)>,
    chatter: VecDeque<(f64, Vec<String>)>,
    reinits: u64,
    suppressed: u64,
    events: u64,
    next_stop: f64,
}

impl<'p> Run<'p> {
    fn new(
        solver: &'static str,
        n: usize,
        with_yp: bool,
        t0: f64,
        x0: &[f64],
        opts: &Options,
        progress: Option<&'p mut dyn FnMut(f64)>,
    ) -> Self {
        Run {
            result: SimResult {
                solver,
                trajectory: Trajectory::new(n, with_yp),
                events: Vec::new(),
                stats: Stats::default(),
                error: None,
                t_final: t0,
                final_state: x0.to_vec(),
                final_derivative: None,
                final_mode: String::new(),
            },
            opts: opts.clone(),
            t0,
            clock: Clock::new(t0, opts),
            progress,
            chatter: VecDeque::new(),
            reinits: 0,
            suppressed: 0,
            events: 0,
            next_stop: opts.t_end,
        }
    }

    fn first_target(&self) -> f64 {
        self.clock.next()
    }

    fn fail_early(mut self, e: SolverError, start: Instant) -> SimResult {
        self.result.error = Some(e);
        self.result.stats.wall_time = start.elapsed();
        self.result
    }

    fn finish(mut self, outcome: std::thread::Result<()>, start: Instant) -> SimResult {
        if let Err(p) = outcome {
            // A panic outside the guarded callbacks (a bug, or model code reached through an
            // unguarded path): report it instead of unwinding into the caller.
            if self.result.error.is_none() {
                self.result.error = Some(SolverError {
                    t: self.result.t_final,
                    mode: self.result.final_mode.clone(),
                    state: self.result.final_state.clone(),
                    kind: ErrorKind::Panic {
                        callback: "driver",
                        message: panic_message(p.as_ref()),
                    },
                });
            }
        }
        self.result.stats.wall_time = start.elapsed();
        self.result
    }

    /// Run the loop on an engine (or report its construction failure), then collect results.
    fn go<E: Engine>(&mut self, eng: Result<E, Failure>) {
        let mut eng = match eng {
            Ok(e) => e,
            Err(f) => {
                self.result.error = Some(SolverError {
                    t: f.t,
                    mode: String::new(),
                    state: f.state.unwrap_or_else(|| self.result.final_state.clone()),
                    kind: *f.kind,
                });
                return;
            }
        };
        let r = self.main_loop(&mut eng);
        self.collect(&mut eng);
        if let Err(f) = r {
            let mode = mode_label(&mut eng);
            self.result.error = Some(SolverError {
                t: f.t,
                mode,
                state: f.state.unwrap_or_else(|| eng.y().to_vec()),
                kind: *f.kind,
            });
        }
    }

    fn collect<E: Engine>(&mut self, eng: &mut E) {
        let s = eng.stats();
        let st = &mut self.result.stats;
        *st = Stats {
            wall_time: st.wall_time,
            ..s
        };
        st.events = self.events;
        st.reinits = self.reinits;
        st.suppressed_roots = self.suppressed;
        self.result.t_final = eng.t();
        self.result.final_state = eng.y().to_vec();
        self.result.final_derivative = eng.yp().map(|d| d.to_vec());
        self.result.final_mode = mode_label(eng);
    }

    fn sample<E: Engine>(&mut self, eng: &E) {
        let t = eng.t();
        self.result.trajectory.push(t, eng.y(), eng.yp());
        self.result.t_final = t;
        if let Some(p) = self.progress.as_mut() {
            p(t);
        }
    }

    fn refresh_next_stop<E: Engine>(&mut self, eng: &mut E) -> Result<(), Failure> {
        let t = eng.t();
        let t_end = self.opts.t_end;
        let h = eng.hybrid();
        let stops = guarded_plain("stop_times", t, || h.stop_times(t, t_end))?;
        self.next_stop = stops
            .into_iter()
            .filter(|s| s.is_finite() && *s > t && !close(*s, t) && *s < t_end)
            .fold(t_end, f64::min);
        Ok(())
    }

    fn lookahead(&self, t: f64) -> f64 {
        self.opts.guard_lookahead.max(1e4 * f64::EPSILON * t.abs())
    }

    /// Guards of the current mode that demand a change at the current point.
    fn demanding<E: Engine>(&mut self, eng: &mut E) -> Result<Vec<usize>, Failure> {
        let tau = self.lookahead(eng.t());
        let mut g = Vec::new();
        eng.switches(tau, &mut g)?;
        let dirs = directions(eng, g.len())?;
        Ok((0..g.len()).filter(|&i| demands(dirs[i], g[i])).collect())
    }

    /// Of the roots a solver reported, those that still demand a change (repeats dropped).
    fn filter_roots<E: Engine>(
        &mut self,
        eng: &mut E,
        idx: Vec<usize>,
    ) -> Result<Vec<usize>, Failure> {
        let tau = self.lookahead(eng.t());
        let mut g = Vec::new();
        eng.switches(tau, &mut g)?;
        let dirs = directions(eng, g.len())?;
        Ok(idx
            .into_iter()
            .filter(|&i| i < g.len() && (dirs[i] == Direction::Both || demands(dirs[i], g[i])))
            .collect())
    }

    fn main_loop<E: Engine>(&mut self, eng: &mut E) -> Result<(), Failure> {
        let t_end = self.opts.t_end;
        // Event iteration at the start: a guard may already demand a change.
        let fired = self.demanding(eng)?;
        if !fired.is_empty() {
            self.handle_event(eng, fired, EventKind::Initial)?;
        }
        self.refresh_next_stop(eng)?;
        self.sample(eng);
        self.clock.pass(self.t0);
        loop {
            let t = eng.t();
            if t >= t_end || close(t, t_end) {
                // Reached the end (possibly through an event exactly at t_end).
                if !self.clock.done {
                    self.sample(eng);
                    self.clock.pass(t);
                }
                return Ok(());
            }
            let t_stop = self.next_stop;
            let t_sample = self.clock.next();
            let tout = t_sample.min(t_stop);
            if tout <= t || close(tout, t) {
                // A sample (or stop) coincides with the current point, e.g. right after an event.
                if t_sample <= t || close(t_sample, t) {
                    self.sample(eng);
                    self.clock.pass(t);
                }
                if t_stop <= t || close(t_stop, t) {
                    self.at_stop(eng)?;
                }
                continue;
            }
            let used = eng.stats().steps;
            let left = self.opts.max_steps.saturating_sub(used);
            if left == 0 {
                return Err(Failure::new(
                    ErrorKind::MaxSteps {
                        max_steps: self.opts.max_steps,
                    },
                    t,
                    None,
                ));
            }
            // the work limit per simulated second: the steps allowed up to `tout`
            let (budget, rate_limited) = match self.opts.max_steps_per_second {
                Some(rate) => {
                    let allowed = (rate * (tout - self.t0)).max(0.0) as u64;
                    let allowed = allowed.max(self.opts.step_rate_grace);
                    let room = allowed.saturating_sub(used);
                    if room < left {
                        (room, true)
                    } else {
                        (left, false)
                    }
                }
                None => (left, false),
            };
            if rate_limited && budget == 0 {
                return Err(self.step_rate_failure(eng, used));
            }
            let advanced = match eng.advance(tout, t_stop, budget) {
                Err(_) if rate_limited && eng.stats().steps >= used + budget => {
                    return Err(self.step_rate_failure(eng, eng.stats().steps));
                }
                other => other?,
            };
            match advanced {
                Advance::Reached => {
                    let t = eng.t();
                    let ts = self.clock.next();
                    if ts <= t || close(ts, t) {
                        self.sample(eng);
                        self.clock.pass(t);
                    }
                    if t >= t_stop || close(t, t_stop) {
                        if t_stop >= t_end || close(t_stop, t_end) {
                            return Ok(());
                        }
                        self.at_stop(eng)?;
                    }
                }
                Advance::Root(idx) => {
                    let names = guard_names(eng, &idx)?;
                    let fired = self.filter_roots(eng, idx)?;
                    if fired.is_empty() {
                        self.suppressed += 1;
                        self.note_chatter(eng.t(), names)?;
                        continue;
                    }
                    self.handle_event(eng, fired, EventKind::State)?;
                }
            }
        }
    }

    /// The failure of a run stopped by [`Options::max_steps_per_second`] after `steps` steps.
    fn step_rate_failure<E: Engine>(&self, eng: &mut E, steps: u64) -> Failure {
        let t = eng.t();
        let elapsed = t - self.t0;
        Failure::new(
            ErrorKind::StepRate {
                steps,
                elapsed,
                limit: self.opts.max_steps_per_second.unwrap_or(f64::INFINITY),
                mean_step: elapsed / steps.max(1) as f64,
            },
            t,
            Some(eng.y().to_vec()),
        )
    }

    fn at_stop<E: Engine>(&mut self, eng: &mut E) -> Result<(), Failure> {
        // a state changed by the jump conditions is picked up by the restart below (CVODE and
        // RK4 restart from it, IDA recomputes y' with CalcIC)
        self.jump_conditions(eng)?;
        let fired = self.demanding(eng)?;
        let restarted = if fired.is_empty() {
            false
        } else {
            self.handle_event(eng, fired, EventKind::StopTime)?
        };
        if !restarted {
            let target = self.clock.next().min(self.opts.t_end);
            eng.restart(target)?;
            self.reinits += 1;
        }
        self.refresh_next_stop(eng)
    }

    /// The model's jump conditions at a stop time: `transition` with no fired guard. A state
    /// change is recorded as a `StopTime` event without guards.
    fn jump_conditions<E: Engine>(&mut self, eng: &mut E) -> Result<(), Failure> {
        if !eng.hybrid().jumps_at_stop_times() {
            return Ok(());
        }
        let t = eng.t();
        let mode_before = mode_label(eng);
        let modes_before = component_modes(eng);
        let state_before = eng.y().to_vec();
        let tr = eng.transition(&[])?;
        if !(tr.mode_changed || tr.state_changed) {
            return Ok(());
        }
        self.result.events.push(EventRecord {
            t,
            kind: EventKind::StopTime,
            guards: Vec::new(),
            mode_before,
            mode_after: mode_label(eng),
            modes_before,
            modes_after: component_modes(eng),
            note: tr.note,
            mode_changed: tr.mode_changed,
            state_changed: tr.state_changed,
            iteration: 0,
            state_before,
            state_after: eng.y().to_vec(),
        });
        Ok(())
    }

    fn note_chatter(&mut self, t: f64, names: Vec<String>) -> Result<(), Failure> {
        let w = self.opts.chatter_window;
        self.chatter.push_back((t, names));
        while let Some((t_old, _)) = self.chatter.front() {
            if t - *t_old > w {
                self.chatter.pop_front();
            } else {
                break;
            }
        }
        if self.chatter.len() > self.opts.chatter_max_events {
            let mut guards: Vec<String> = Vec::new();
            for (_, ns) in &self.chatter {
                for n in ns {
                    if !guards.contains(n) {
                        guards.push(n.clone());
                    }
                }
            }
            return Err(Failure::new(
                ErrorKind::Chattering {
                    count: self.chatter.len(),
                    window: w,
                    guards,
                },
                t,
                None,
            ));
        }
        Ok(())
    }

    /// Apply transitions at the current instant until no guard demands a change. Returns
    /// whether the solver was re-initialised.
    fn handle_event<E: Engine>(
        &mut self,
        eng: &mut E,
        mut fired: Vec<usize>,
        kind: EventKind,
    ) -> Result<bool, Failure> {
        let t = eng.t();
        let mut restarted = false;
        let mut iteration = 0usize;
        if self.opts.record_event_samples {
            self.result.trajectory.push(t, eng.y(), eng.yp());
        }
        while !fired.is_empty() {
            let names = guard_names(eng, &fired)?;
            if iteration >= self.opts.max_event_iterations {
                return Err(Failure::new(
                    ErrorKind::EventIteration {
                        limit: self.opts.max_event_iterations,
                        guards: names,
                    },
                    t,
                    None,
                ));
            }
            let mode_before = mode_label(eng);
            let modes_before = component_modes(eng);
            let owners = switch_owners(eng, &fired);
            let state_before = eng.y().to_vec();
            let tr = match eng.transition(&fired) {
                Ok(tr) => tr,
                Err(e) => {
                    // keep the offending state: the results end with the instant whose
                    // transition failed (the state as the guards found it)
                    let recorded = self.result.trajectory.times().last() == Some(&t);
                    if !recorded {
                        let yp = eng.yp().map(<[f64]>::to_vec);
                        self.result.trajectory.push(t, &state_before, yp.as_deref());
                    }
                    return Err(e);
                }
            };
            let mode_after = mode_label(eng);
            self.result.events.push(EventRecord {
                t,
                kind: if iteration == 0 {
                    kind
                } else {
                    EventKind::Chained
                },
                guards: fired
                    .iter()
                    .zip(&names)
                    .zip(&owners)
                    .map(|((&index, name), &owner)| FiredGuard {
                        index,
                        name: name.clone(),
                        owner,
                    })
                    .collect(),
                mode_before,
                mode_after,
                modes_before,
                modes_after: component_modes(eng),
                note: tr.note.clone(),
                mode_changed: tr.mode_changed,
                state_changed: tr.state_changed,
                iteration,
                state_before,
                state_after: eng.y().to_vec(),
            });
            self.events += 1;
            self.note_chatter(t, names)?;
            if !(tr.mode_changed || tr.state_changed) {
                break;
            }
            let target = self.clock.next().min(self.next_stop);
            eng.restart(target)?;
            self.reinits += 1;
            restarted = true;
            fired = self.demanding(eng)?;
            iteration += 1;
        }
        if self.opts.record_event_samples {
            self.result.trajectory.push(t, eng.y(), eng.yp());
        }
        if restarted {
            if let Some(w) = self.opts.event_window {
                let sampled = self
                    .result
                    .trajectory
                    .times()
                    .last()
                    .is_some_and(|&s| close(s, t));
                self.clock.add_window(t, w, sampled);
            }
            self.refresh_next_stop(eng)?;
        }
        Ok(restarted)
    }
}

fn demands(d: Direction, g_ahead: f64) -> bool {
    match d {
        Direction::Falling => g_ahead < 0.0,
        Direction::Rising => g_ahead > 0.0,
        Direction::Both => false,
    }
}

fn directions<E: Engine>(eng: &mut E, n: usize) -> Result<Vec<Direction>, Failure> {
    let t = eng.t();
    let h = eng.hybrid();
    guarded_plain("switch_info", t, || {
        (0..n).map(|i| h.switch_info(i).direction).collect()
    })
}

fn guard_names<E: Engine>(eng: &mut E, idx: &[usize]) -> Result<Vec<String>, Failure> {
    let t = eng.t();
    let h = eng.hybrid();
    guarded_plain("switch_info", t, || {
        idx.iter().map(|&i| h.switch_info(i).name).collect()
    })
}

/// The owners of the fired switching functions (none where the model does not say, or its
/// query panicked: an event record is never lost to a report query).
fn switch_owners<E: Engine>(eng: &mut E, idx: &[usize]) -> Vec<Option<crate::SwitchOwner>> {
    let h = eng.hybrid();
    catch_unwind(AssertUnwindSafe(|| {
        idx.iter().map(|&i| h.switch_owner(i)).collect()
    }))
    .unwrap_or_else(|_| vec![None; idx.len()])
}

/// Each component's mode (empty where the query panicked).
fn component_modes<E: Engine>(eng: &mut E) -> Vec<u32> {
    let h = eng.hybrid();
    catch_unwind(AssertUnwindSafe(|| h.component_modes())).unwrap_or_default()
}

fn mode_label<E: Engine>(eng: &mut E) -> String {
    let h = eng.hybrid();
    catch_unwind(AssertUnwindSafe(|| h.mode_label()))
        .unwrap_or_else(|_| "<mode_label panicked>".to_string())
}
