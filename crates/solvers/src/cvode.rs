//! CVODE engine: BDF or Adams with Newton iteration and the dense direct linear solver.

use std::ffi::{c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use sundials_sys as sys;

use crate::engine::{
    check_finite, first_non_finite, first_non_finite_mat, guarded, guarded_plain,
    jacobian_supplied, no_steps_left, root_directions, stalled, sundials_failure, Advance,
    CallbackLog, Engine, Failure, OdeSystem, STALL_CHUNK,
};
use crate::options::Options;
use crate::result::Stats;
use crate::sundials::{
    dense_view_mut, root_view_mut, vec_view, vec_view_mut, Context, DenseLinearSolver, DenseMatrix,
    FlagFamily, NVector, Setup, SundialsError, CVODE,
};
use crate::system::{HybridModel, StateMut, Transition};

/// Linear multistep family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Lmm {
    Bdf,
    Adams,
}

/// Data reachable from the C callbacks (through `user_data`) and from the engine between
/// CVODE calls (never at the same time).
pub(crate) struct OdeUserData<'m> {
    pub model: &'m mut dyn OdeSystem,
    pub log: CallbackLog,
    /// The model's last Jacobian (column-major, `n x n`), empty before the first.
    pub jac_cache: Vec<f64>,
    /// Serve the next Jacobian request from `jac_cache` instead of the model (set after a
    /// restart in which the model's mode and state did not change).
    pub reuse_next_jac: bool,
}

unsafe extern "C" fn cv_rhs(
    t: sys::sunrealtype,
    y: sys::N_Vector,
    ydot: sys::N_Vector,
    data: *mut c_void,
) -> c_int {
    // Nothing here may unwind: all model code runs inside catch_unwind, and the bookkeeping
    // outside it does not panic.
    let ud = &mut *(data as *mut OdeUserData);
    let y = vec_view(y);
    let ydot = vec_view_mut(ydot);
    ud.log.rhs_evals += 1;
    let model = &mut *ud.model;
    ydot.fill(f64::NAN); // a component the model leaves unwritten is caught as non-finite
    let r = catch_unwind(AssertUnwindSafe(|| model.rhs(t, y, ydot)));
    let bad = first_non_finite(ydot);
    ud.log.settle("rhs", t, y, r, bad, true)
}

unsafe extern "C" fn cv_root(
    t: sys::sunrealtype,
    y: sys::N_Vector,
    gout: *mut sys::sunrealtype,
    data: *mut c_void,
) -> c_int {
    let ud = &mut *(data as *mut OdeUserData);
    let y = vec_view(y);
    let g = root_view_mut(gout, ud.log.nsw);
    ud.log.switch_evals += 1;
    let model = &mut *ud.model;
    g.fill(f64::NAN);
    let r = catch_unwind(AssertUnwindSafe(|| model.ode_switches(t, y, g)));
    let bad = first_non_finite(g);
    ud.log.settle("ode_switches", t, y, r, bad, false)
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn cv_jac(
    t: sys::sunrealtype,
    y: sys::N_Vector,
    fy: sys::N_Vector,
    jac: sys::SUNMatrix,
    data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    let ud = &mut *(data as *mut OdeUserData);
    let y = vec_view(y);
    let fy = vec_view(fy);
    let mut j = dense_view_mut(jac);
    let n = j.nrows();
    if std::mem::take(&mut ud.reuse_next_jac) && ud.jac_cache.len() == n * n {
        for c in 0..n {
            for (r, v) in ud.jac_cache[c * n..(c + 1) * n].iter().enumerate() {
                j[(r, c)] = *v;
            }
        }
        return 0;
    }
    j.fill(0.0);
    let model = &mut *ud.model;
    let r = catch_unwind(AssertUnwindSafe(|| {
        jacobian_supplied("ode_jacobian", model.ode_jacobian(t, y, fy, j.as_mut()))
    }));
    let bad = first_non_finite_mat(j.as_ref());
    let ok = r.as_ref().is_ok_and(|v| v.is_ok()) && bad.is_none();
    let flag = ud.log.settle("ode_jacobian", t, y, r, bad, true);
    if ok && flag == 0 {
        store_jacobian(&mut ud.jac_cache, j.as_ref());
    } else {
        ud.jac_cache.clear();
    }
    flag
}

/// Keep a copy of a Jacobian (column-major) for [`OdeUserData::reuse_next_jac`].
fn store_jacobian(cache: &mut Vec<f64>, j: faer::MatRef<'_, f64>) {
    let (m, n) = (j.nrows(), j.ncols());
    cache.resize(m * n, 0.0);
    for c in 0..n {
        for r in 0..m {
            cache[c * m + r] = j[(r, c)];
        }
    }
}

/// A root CVODE returned at `t` (switching functions `idx`, state `y`) beyond the output time
/// asked for.
struct DeferredRoot {
    t: f64,
    idx: Vec<usize>,
    y: Vec<f64>,
}

/// CVODE integrator over one model.
pub(crate) struct CvodeEngine<'m> {
    mem: *mut c_void,
    ud: *mut OdeUserData<'m>,
    _ls: DenseLinearSolver,
    _mat: DenseMatrix,
    y: NVector,
    _abstol: Option<NVector>,
    ctx: Context,
    t: f64,
    rootdir: Vec<c_int>,
    rootsfound: Vec<c_int>,
    /// Counters of finished segments (SUNDIALS resets its own at ReInit).
    acc: Stats,
    analytic_jacobian: bool,
    /// The last `advance` returned at a root inside a step: the solver's next call finishes
    /// that step's root check before any interpolation beyond the root.
    root_pending: bool,
    /// A root found by a step that also passed output times still to be reported.
    deferred_root: Option<DeferredRoot>,
    /// A transition changed the model's mode or state since the last (re)start.
    changed_since_restart: bool,
}

impl Drop for CvodeEngine<'_> {
    fn drop(&mut self) {
        // SAFETY: `mem` came from CVodeCreate and is freed once; `ud` from Box::into_raw and is
        // no longer reachable from C once the memory is freed. Vectors, matrix and solver are
        // dropped after this (fields), and the context after them.
        unsafe {
            sys::CVodeFree(&mut self.mem);
            drop(Box::from_raw(self.ud));
        }
    }
}

impl<'m> CvodeEngine<'m> {
    pub fn new(
        model: &'m mut dyn OdeSystem,
        lmm: Lmm,
        t0: f64,
        x0: &[f64],
        opts: &Options,
    ) -> Result<Self, Failure> {
        let n = x0.len();
        let sund = |e: SundialsError| sundials_failure(e, None, t0, x0);
        let ctx = Context::new().map_err(sund)?;
        let y = NVector::from_slice(x0, &ctx).map_err(sund)?;
        let mat = DenseMatrix::new(n, &ctx).map_err(sund)?;
        let ls = DenseLinearSolver::new(&y, &mat, &ctx).map_err(sund)?;
        let kind = match lmm {
            Lmm::Bdf => sys::CV_BDF,
            Lmm::Adams => sys::CV_ADAMS,
        };
        // SAFETY: valid context; null checked.
        let mem = unsafe { sys::CVodeCreate(kind, ctx.raw()) };
        if mem.is_null() {
            return Err(sund(ctx.null_error("CVodeCreate", t0)));
        }
        let ud = Box::into_raw(Box::new(OdeUserData {
            model,
            log: CallbackLog::default(),
            jac_cache: Vec::new(),
            reuse_next_jac: false,
        }));
        let mut eng = CvodeEngine {
            mem,
            ud,
            _ls: ls,
            _mat: mat,
            y,
            _abstol: None,
            ctx,
            t: t0,
            rootdir: Vec::new(),
            rootsfound: Vec::new(),
            acc: Stats::default(),
            analytic_jacobian: false,
            root_pending: false,
            deferred_root: None,
            changed_since_restart: false,
        };
        eng.setup(t0, opts)?;
        if lmm == Lmm::Bdf && opts.cvode_stability_limit_detection {
            // SAFETY: valid memory of a BDF integrator.
            let f = unsafe { sys::CVodeSetStabLimDet(eng.mem, 1) };
            eng.check(f, FlagFamily::Cvode, "CVodeSetStabLimDet")?;
        }
        Ok(eng)
    }

    fn ud(&mut self) -> &mut OdeUserData<'m> {
        // SAFETY: `ud` is valid for the engine's lifetime and no callback runs while the
        // engine is borrowed mutably here (CVODE is only entered through `&mut self` methods
        // that do not hold this reference across the call).
        unsafe { &mut *self.ud }
    }

    fn check(
        &self,
        flag: c_int,
        family: FlagFamily,
        function: &'static str,
    ) -> Result<c_int, Failure> {
        self.ctx
            .check(flag, family, function, self.t)
            .map_err(|e| sundials_failure(e, None, self.t, self.y.as_slice()))
    }

    fn setup(&mut self, t0: f64, opts: &Options) -> Result<(), Failure> {
        let n = self.y.len();
        let mem = self.mem;
        // SAFETY (whole block): `mem` is a valid CVODE memory; vectors/matrices belong to the
        // same context and outlive `mem` (see Drop).
        unsafe {
            let f = sys::CVodeInit(mem, Some(cv_rhs), t0, self.y.raw());
            self.check(f, FlagFamily::Cvode, "CVodeInit")?;
            let setup = Setup {
                ctx: &self.ctx,
                user_data: self.ud as *mut c_void,
                ls: &self._ls,
                mat: &self._mat,
                opts,
                t: self.t,
            };
            self._abstol = CVODE
                .configure(mem, setup)
                .map_err(|e| sundials_failure(e, None, t0, self.y.as_slice()))?;
            let f = sys::CVodeSetMaxHnilWarns(mem, -1);
            self.check(f, FlagFamily::Cvode, "CVodeSetMaxHnilWarns")?;
        }
        // Probe for an analytic Jacobian once: f(t0, x0), then ode_jacobian into scratch.
        let x0 = self.y.as_slice().to_vec();
        let mut f0 = vec![f64::NAN; n];
        let ud = self.ud();
        ud.log.rhs_evals += 1;
        let model = &mut *ud.model;
        guarded("rhs", t0, &x0, || model.rhs(t0, &x0, &mut f0))?;
        check_finite("rhs", t0, &x0, &f0)?;
        let mut scratch = faer::Mat::<f64>::zeros(n, n);
        let ud = self.ud();
        let model = &mut *ud.model;
        let offered = guarded("ode_jacobian", t0, &x0, || {
            model.ode_jacobian(t0, &x0, &f0, scratch.as_mut())
        })?;
        if offered {
            // SAFETY: valid memory with a linear solver attached.
            let f = unsafe { sys::CVodeSetJacFn(self.mem, Some(cv_jac)) };
            self.check(f, FlagFamily::CvodeLs, "CVodeSetJacFn")?;
            self.analytic_jacobian = true;
            // The probe's Jacobian at (t0, x0) serves the solver's first request, which is
            // made at the start of the first step, at the same point.
            if first_non_finite_mat(scratch.as_ref()).is_none() {
                let ud = self.ud();
                store_jacobian(&mut ud.jac_cache, scratch.as_ref());
                ud.reuse_next_jac = true;
            }
        }
        self.setup_roots()
    }

    /// (Re)register the current mode's switching functions and their directions.
    fn setup_roots(&mut self) -> Result<(), Failure> {
        let t = self.t;
        let ud = self.ud();
        let model = &mut *ud.model;
        let dirs = guarded_plain("num_switches/switch_info", t, || root_directions(model))?;
        let nsw = dirs.len();
        ud.log.nsw = nsw;
        self.rootdir = dirs;
        self.rootsfound = vec![0; nsw];
        // SAFETY: valid memory; `rootdir` has `nsw` entries (CVODE copies it).
        unsafe {
            let g: sys::CVRootFn = if nsw > 0 { Some(cv_root) } else { None };
            let f = sys::CVodeRootInit(self.mem, nsw as c_int, g);
            self.check(f, FlagFamily::Cvode, "CVodeRootInit")?;
            if nsw > 0 {
                CVODE
                    .set_root_directions(&self.ctx, self.mem, &mut self.rootdir, t)
                    .map_err(|e| sundials_failure(e, None, t, self.y.as_slice()))?;
            }
        }
        Ok(())
    }

    /// SUNDIALS counters of the current segment.
    fn segment_stats(&self) -> Stats {
        CVODE.segment_stats(self.mem)
    }
}

impl<'m> Engine for CvodeEngine<'m> {
    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &[f64] {
        self.y.as_slice()
    }

    fn yp(&self) -> Option<&[f64]> {
        None
    }

    fn hybrid(&mut self) -> &mut dyn HybridModel {
        self.ud().model.as_hybrid()
    }

    /// Steps one at a time (`CV_ONE_STEP`) and interpolates the output at `tout` from the
    /// step that passed it (`CVodeGetDky`). Unlike `CV_NORMAL` mode, which evaluates the
    /// switching functions once more at every output time, roots are then checked only over
    /// each step (once per step, plus the root localisation): the output grid costs no
    /// model evaluations. The step budget and the stall check count the steps of this call.
    fn advance(&mut self, tout: f64, tstop: f64, max_steps: u64) -> Result<Advance, Failure> {
        if max_steps == 0 {
            return Err(no_steps_left(self.stats().steps, self.t));
        }
        self.ud().log.clear_failures();
        // SAFETY: valid memory.
        let f = unsafe { (CVODE.set_stop_time.f)(self.mem, tstop) };
        self.check(f, FlagFamily::Cvode, CVODE.set_stop_time.name)?;
        let mut steps: u64 = 0;
        let mut t_chunk = self.t;
        loop {
            if let Some(root) = self.deferred_root.take() {
                if root.t <= tout || crate::rk4::close(root.t, tout) {
                    self.y.as_mut_slice().copy_from_slice(&root.y);
                    self.t = root.t;
                    return Ok(Advance::Root(root.idx));
                }
                // the output time comes first; it lies inside the step that found the root
                // SAFETY: valid memory; `y` has the solver's length.
                let f = unsafe { sys::CVodeGetDky(self.mem, tout, 0, self.y.raw()) };
                self.check(f, FlagFamily::Cvode, "CVodeGetDky")?;
                self.t = tout;
                self.deferred_root = Some(root);
                return Ok(Advance::Reached);
            }
            // the solver's own time: the end of its last step (ahead of `self.t` after an
            // interpolated output or a root inside the step)
            let mut tn = self.t;
            // SAFETY: valid memory and out-pointer.
            let f = unsafe { sys::CVodeGetCurrentTime(self.mem, &mut tn) };
            self.check(f, FlagFamily::Cvode, "CVodeGetCurrentTime")?;
            if !self.root_pending && (tn >= tout || crate::rk4::close(tn, tout)) {
                let tq = tout.min(tn);
                // SAFETY: valid memory; `y` has the solver's length.
                let f = unsafe { sys::CVodeGetDky(self.mem, tq, 0, self.y.raw()) };
                self.check(f, FlagFamily::Cvode, "CVodeGetDky")?;
                self.t = tq;
                return Ok(Advance::Reached);
            }
            if steps >= max_steps {
                let e = self
                    .ctx
                    .check(sys::CV_TOO_MUCH_WORK, FlagFamily::Cvode, "CVode", self.t)
                    .unwrap_err();
                return Err(sundials_failure(e, None, self.t, self.y.as_slice()));
            }
            if steps > 0 && steps % STALL_CHUNK == 0 {
                if stalled(t_chunk, self.t) {
                    // SAFETY: no callback runs now; `ud` is a separate allocation.
                    let log = unsafe { &mut (*self.ud).log };
                    return Err(log.stalled_failure(
                        &self.ctx,
                        STALL_CHUNK,
                        self.t,
                        self.y.as_slice(),
                    ));
                }
                t_chunk = self.t;
            }
            let mut tret = self.t;
            // SAFETY: valid memory and vectors; callbacks reach `ud` while the solver runs and
            // no Rust reference to it is held across the call.
            let flag =
                unsafe { sys::CVode(self.mem, tout, self.y.raw(), &mut tret, sys::CV_ONE_STEP) };
            // a call right after a root return finishes that step's root check (no new step)
            if !self.root_pending {
                steps += 1;
            }
            self.root_pending = false;
            self.t = tret;
            // SAFETY: no callback runs now; `ud` is a separate allocation.
            let log = unsafe { &mut (*self.ud).log };
            log.after_solve(flag, tret, self.y.as_slice(), || {
                let e = self.ctx.check(flag, FlagFamily::Cvode, "CVode", tret);
                e.unwrap_err()
            })?;
            if flag == sys::CV_ROOT_RETURN {
                self.root_pending = true;
                // SAFETY: `rootsfound` has `nsw` entries.
                let idx =
                    unsafe { CVODE.fired_roots(&self.ctx, self.mem, &mut self.rootsfound, self.t) }
                        .map_err(|e| sundials_failure(e, None, self.t, self.y.as_slice()))?;
                if tret > tout && !crate::rk4::close(tret, tout) {
                    // one step may pass several output times before its root: report those
                    // first (interpolated), then the root
                    self.deferred_root = Some(DeferredRoot {
                        t: tret,
                        idx,
                        y: self.y.as_slice().to_vec(),
                    });
                    continue;
                }
                return Ok(Advance::Root(idx));
            }
        }
    }

    fn switches(&mut self, lookahead: f64, out: &mut Vec<f64>) -> Result<(), Failure> {
        let t = self.t;
        let x = self.y.as_slice().to_vec();
        let ud = self.ud();
        let model = &mut *ud.model;
        let nsw = guarded_plain("num_switches", t, || model.num_switches())?;
        out.clear();
        out.resize(nsw, 0.0);
        if nsw == 0 {
            return Ok(());
        }
        let (ts, xs) = if lookahead > 0.0 {
            let mut f = vec![f64::NAN; x.len()];
            ud.log.rhs_evals += 1;
            guarded("rhs", t, &x, || model.rhs(t, &x, &mut f))?;
            check_finite("rhs", t, &x, &f)?;
            let xa: Vec<f64> = x
                .iter()
                .zip(&f)
                .map(|(xi, fi)| xi + lookahead * fi)
                .collect();
            (t + lookahead, xa)
        } else {
            (t, x)
        };
        ud.log.switch_evals += 1;
        out.fill(f64::NAN);
        guarded("ode_switches", ts, &xs, || model.ode_switches(ts, &xs, out))?;
        check_finite("ode_switches", ts, &xs, out)
    }

    fn transition(&mut self, fired: &[usize]) -> Result<Transition, Failure> {
        let t = self.t;
        let before = self.y.as_slice().to_vec();
        // SAFETY: no callback runs now; `ud` and `y` are disjoint allocations.
        let ud = unsafe { &mut *self.ud };
        let x = self.y.as_mut_slice();
        let model = &mut *ud.model;
        let tr = guarded("transition", t, &before, || {
            model.transition(t, fired, StateMut::Ode(x))
        })?;
        check_finite("transition", t, &before, self.y.as_slice())?;
        if tr.mode_changed || tr.state_changed {
            self.changed_since_restart = true;
        }
        Ok(tr)
    }

    /// Re-initialises CVODE at the current point. When no transition changed the model's
    /// mode or state since the last (re)start (a restart at a stop time of the input, such as
    /// a track section end), the model is the same function of a continuous state, and the
    /// solver's first Jacobian request after the restart is served with the model's last
    /// Jacobian (at most `msbj` steps old, as CVODE would keep it without the restart)
    /// instead of a new evaluation. The approximation only affects the Newton iteration
    /// matrix, not the solution's error control; if the iteration then fails, CVODE asks again
    /// and gets a fresh Jacobian.
    fn restart(&mut self, _next_target: f64) -> Result<(), Failure> {
        let reuse = !std::mem::take(&mut self.changed_since_restart);
        {
            let ud = self.ud();
            ud.reuse_next_jac = reuse && !ud.jac_cache.is_empty();
        }
        let seg = self.segment_stats();
        self.acc.add_solver_counters(&seg);
        // SAFETY: valid memory and vector.
        unsafe {
            let f = sys::CVodeReInit(self.mem, self.t, self.y.raw());
            self.check(f, FlagFamily::Cvode, "CVodeReInit")?;
            self.root_pending = false;
            self.deferred_root = None;
            // After an event the solver estimates its own first step.
            let f = sys::CVodeSetInitStep(self.mem, 0.0);
            self.check(f, FlagFamily::Cvode, "CVodeSetInitStep")?;
        }
        self.setup_roots()
    }

    fn stats(&self) -> Stats {
        let mut s = self.acc.clone();
        s.add_solver_counters(&self.segment_stats());
        // SAFETY: read-only access to counters.
        let ud = unsafe { &*self.ud };
        s.rhs_evals = ud.log.rhs_evals;
        s.switch_evals = ud.log.switch_evals;
        s.analytic_jacobian = self.analytic_jacobian;
        s
    }
}
