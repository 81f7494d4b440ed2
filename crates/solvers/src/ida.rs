//! IDA engine: variable-order BDF on `F(t, y, y') = 0` with the dense direct linear solver.

use std::ffi::{c_int, c_long, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};

use sundials_sys as sys;

use crate::engine::{
    check_finite, first_non_finite, first_non_finite_mat, guarded, guarded_plain,
    jacobian_supplied, no_steps_left, root_directions, stalled, sundials_failure, Advance,
    CallbackLog, DaeSystem, Engine, Failure, STALL_CHUNK,
};
use crate::options::Options;
use crate::result::Stats;
use crate::sundials::{
    dense_view_mut, root_view_mut, vec_view, vec_view_mut, Context, DenseLinearSolver, DenseMatrix,
    FlagFamily, NVector, Setup, SundialsError, IDA,
};
use crate::system::{HybridModel, StateMut, Transition};

/// Data reachable from the C callbacks and from the engine between IDA calls.
pub(crate) struct DaeUserData<'m> {
    pub model: &'m mut dyn DaeSystem,
    pub log: CallbackLog,
}

unsafe extern "C" fn ida_res(
    t: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    data: *mut c_void,
) -> c_int {
    let ud = &mut *(data as *mut DaeUserData);
    let y = vec_view(yy);
    let yp = vec_view(yp);
    let r = vec_view_mut(rr);
    ud.log.rhs_evals += 1;
    let model = &mut *ud.model;
    r.fill(f64::NAN); // a component the model leaves unwritten is caught as non-finite
    let out = catch_unwind(AssertUnwindSafe(|| model.residual(t, y, yp, r)));
    let bad = first_non_finite(r);
    ud.log.settle("residual", t, y, out, bad, true)
}

unsafe extern "C" fn ida_root(
    t: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    gout: *mut sys::sunrealtype,
    data: *mut c_void,
) -> c_int {
    let ud = &mut *(data as *mut DaeUserData);
    let y = vec_view(yy);
    let yp = vec_view(yp);
    let g = root_view_mut(gout, ud.log.nsw);
    ud.log.switch_evals += 1;
    let model = &mut *ud.model;
    g.fill(f64::NAN);
    let out = catch_unwind(AssertUnwindSafe(|| model.dae_switches(t, y, yp, g)));
    let bad = first_non_finite(g);
    ud.log.settle("dae_switches", t, y, out, bad, false)
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn ida_jac(
    t: sys::sunrealtype,
    cj: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    jac: sys::SUNMatrix,
    data: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    let ud = &mut *(data as *mut DaeUserData);
    let y = vec_view(yy);
    let yp = vec_view(yp);
    let r = vec_view(rr);
    let mut j = dense_view_mut(jac);
    j.fill(0.0);
    let model = &mut *ud.model;
    let out = catch_unwind(AssertUnwindSafe(|| {
        jacobian_supplied(
            "dae_jacobian",
            model.dae_jacobian(t, cj, y, yp, r, j.as_mut()),
        )
    }));
    let bad = first_non_finite_mat(j.as_ref());
    ud.log.settle("dae_jacobian", t, y, out, bad, true)
}

/// IDA integrator over one model.
pub(crate) struct IdaEngine<'m> {
    mem: *mut c_void,
    ud: *mut DaeUserData<'m>,
    ls: DenseLinearSolver,
    mat: DenseMatrix,
    yy: NVector,
    yp: NVector,
    id: NVector,
    _abstol: Option<NVector>,
    ctx: Context,
    t: f64,
    rootdir: Vec<c_int>,
    rootsfound: Vec<c_int>,
    acc: Stats,
    calc_ic_calls: u64,
    analytic_jacobian: bool,
}

impl Drop for IdaEngine<'_> {
    fn drop(&mut self) {
        // SAFETY: `mem` from IDACreate, freed once; `ud` from Box::into_raw, unreachable from C
        // after IDAFree. Vectors, matrix, solver and context are dropped afterwards (fields).
        unsafe {
            sys::IDAFree(&mut self.mem);
            drop(Box::from_raw(self.ud));
        }
    }
}

impl<'m> IdaEngine<'m> {
    /// Set up IDA at `(t0, y0, yp0)`; with `calc_ic`, compute consistent initial values using
    /// `first_target` as IDA's `tout1`.
    pub fn new(
        model: &'m mut dyn DaeSystem,
        t0: f64,
        y0: &[f64],
        yp0: &[f64],
        opts: &Options,
        calc_ic: bool,
        first_target: f64,
    ) -> Result<Self, Failure> {
        let n = y0.len();
        let sund = |e: SundialsError| sundials_failure(e, None, t0, y0);
        let ctx = Context::new().map_err(sund)?;
        let yy = NVector::from_slice(y0, &ctx).map_err(sund)?;
        let yp = NVector::from_slice(yp0, &ctx).map_err(sund)?;
        let id = NVector::new(n, &ctx).map_err(sund)?;
        let mat = DenseMatrix::new(n, &ctx).map_err(sund)?;
        let ls = DenseLinearSolver::new(&yy, &mat, &ctx).map_err(sund)?;
        // SAFETY: valid context; null checked.
        let mem = unsafe { sys::IDACreate(ctx.raw()) };
        if mem.is_null() {
            return Err(sund(ctx.null_error("IDACreate", t0)));
        }
        let ud = Box::into_raw(Box::new(DaeUserData {
            model,
            log: CallbackLog::default(),
        }));
        let mut eng = IdaEngine {
            mem,
            ud,
            ls,
            mat,
            yy,
            yp,
            id,
            _abstol: None,
            ctx,
            t: t0,
            rootdir: Vec::new(),
            rootsfound: Vec::new(),
            acc: Stats::default(),
            calc_ic_calls: 0,
            analytic_jacobian: false,
        };
        eng.setup(opts)?;
        if calc_ic {
            eng.calc_ic(first_target)?;
        }
        Ok(eng)
    }

    fn ud(&mut self) -> &mut DaeUserData<'m> {
        // SAFETY: valid for the engine's lifetime; never held across an IDA call.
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
            .map_err(|e| sundials_failure(e, None, self.t, self.yy.as_slice()))
    }

    fn setup(&mut self, opts: &Options) -> Result<(), Failure> {
        let t0 = self.t;
        let n = self.yy.len();
        let mem = self.mem;
        // SAFETY (whole block): valid IDA memory; all objects share the context and outlive it.
        unsafe {
            let f = sys::IDAInit(mem, Some(ida_res), t0, self.yy.raw(), self.yp.raw());
            self.check(f, FlagFamily::Ida, "IDAInit")?;
            let setup = Setup {
                ctx: &self.ctx,
                user_data: self.ud as *mut c_void,
                ls: &self.ls,
                mat: &self.mat,
                opts,
                t: self.t,
            };
            self._abstol = IDA
                .configure(mem, setup)
                .map_err(|e| sundials_failure(e, None, t0, self.yy.as_slice()))?;
            // Algebraic variables take part in the error test (the IDA default) unless the
            // options suppress them (the id vector is set before the first solve).
            let sup = if opts.ida_suppress_algebraic {
                sys::SUNTRUE
            } else {
                sys::SUNFALSE
            };
            let f = sys::IDASetSuppressAlg(mem, sup as _);
            self.check(f, FlagFamily::Ida, "IDASetSuppressAlg")?;
            if let Some(d) = opts.ida_delta_cj {
                let f = sys::IDASetDeltaCjLSetup(mem, d);
                self.check(f, FlagFamily::Ida, "IDASetDeltaCjLSetup")?;
            }
        }
        // Probe for an analytic iteration matrix once, at (t0, y0, yp0) with cj = 1.
        let y0 = self.yy.as_slice().to_vec();
        let yp0 = self.yp.as_slice().to_vec();
        let mut r0 = vec![f64::NAN; n];
        let ud = self.ud();
        ud.log.rhs_evals += 1;
        let model = &mut *ud.model;
        guarded("residual", t0, &y0, || {
            model.residual(t0, &y0, &yp0, &mut r0)
        })?;
        check_finite("residual", t0, &y0, &r0)?;
        let mut scratch = faer::Mat::<f64>::zeros(n, n);
        let ud = self.ud();
        let model = &mut *ud.model;
        let offered = guarded("dae_jacobian", t0, &y0, || {
            model.dae_jacobian(t0, 1.0, &y0, &yp0, &r0, scratch.as_mut())
        })?;
        if offered {
            // SAFETY: valid memory with a linear solver attached.
            let f = unsafe { sys::IDASetJacFn(self.mem, Some(ida_jac)) };
            self.check(f, FlagFamily::IdaLs, "IDASetJacFn")?;
            self.analytic_jacobian = true;
        }
        self.setup_mode()
    }

    /// Register the current mode's id vector, switching functions and directions.
    fn setup_mode(&mut self) -> Result<(), Failure> {
        let t = self.t;
        let n = self.yy.len();
        let ud = self.ud();
        let model = &mut *ud.model;
        let (flags, dirs) = guarded_plain("differential_flags/switch_info", t, || {
            let mut flags = vec![true; n];
            model.differential_flags(&mut flags);
            (flags, root_directions(model))
        })?;
        let nsw = dirs.len();
        ud.log.nsw = nsw;
        for (v, d) in self.id.as_mut_slice().iter_mut().zip(&flags) {
            *v = if *d { 1.0 } else { 0.0 };
        }
        self.rootdir = dirs;
        self.rootsfound = vec![0; nsw];
        // SAFETY: valid memory; IDA copies the id vector and the directions.
        unsafe {
            let f = sys::IDASetId(self.mem, self.id.raw());
            self.check(f, FlagFamily::Ida, "IDASetId")?;
            let g: sys::IDARootFn = if nsw > 0 { Some(ida_root) } else { None };
            let f = sys::IDARootInit(self.mem, nsw as c_int, g);
            self.check(f, FlagFamily::Ida, "IDARootInit")?;
            if nsw > 0 {
                IDA.set_root_directions(&self.ctx, self.mem, &mut self.rootdir, t)
                    .map_err(|e| sundials_failure(e, None, t, self.yy.as_slice()))?;
            }
        }
        Ok(())
    }

    /// `IDACalcIC(IDA_YA_YDP_INIT)`: algebraic `y` and differential `y'` from differential `y`.
    fn calc_ic(&mut self, next_target: f64) -> Result<(), Failure> {
        let t = self.t;
        // IDA needs tout1 clearly away from t (it sets the IC step to 1e-3 (tout1 - t)).
        let min_dist = 1e-6 * t.abs().max(1e-3);
        let tout1 = if next_target - t > min_dist {
            next_target
        } else {
            t + min_dist
        };
        self.ud().log.clear_failures();
        self.calc_ic_calls += 1;
        // SAFETY: valid memory and vectors.
        let flag = unsafe { sys::IDACalcIC(self.mem, sys::IDA_YA_YDP_INIT, tout1) };
        self.after_solve(flag, "IDACalcIC", t)?;
        // SAFETY: valid memory and vectors of the right length.
        let f = unsafe { sys::IDAGetConsistentIC(self.mem, self.yy.raw(), self.yp.raw()) };
        self.check(f, FlagFamily::Ida, "IDAGetConsistentIC")?;
        Ok(())
    }

    fn segment_stats(&self) -> Stats {
        IDA.segment_stats(self.mem)
    }

    /// [`CallbackLog::after_solve`] for `function`'s return `flag` at `t`.
    fn after_solve(&mut self, flag: c_int, function: &'static str, t: f64) -> Result<(), Failure> {
        // SAFETY: no callback runs now; `ud` is a separate allocation.
        let log = unsafe { &mut (*self.ud).log };
        log.after_solve(flag, t, self.yy.as_slice(), || {
            let e = self.ctx.check(flag, FlagFamily::Ida, function, t);
            e.unwrap_err()
        })
    }
}

impl<'m> Engine for IdaEngine<'m> {
    fn t(&self) -> f64 {
        self.t
    }

    fn y(&self) -> &[f64] {
        self.yy.as_slice()
    }

    fn yp(&self) -> Option<&[f64]> {
        Some(self.yp.as_slice())
    }

    fn hybrid(&mut self) -> &mut dyn HybridModel {
        self.ud().model.as_hybrid()
    }

    fn advance(&mut self, tout: f64, tstop: f64, max_steps: u64) -> Result<Advance, Failure> {
        if max_steps == 0 {
            return Err(no_steps_left(self.stats().steps, self.t));
        }
        self.ud().log.clear_failures();
        let mut left = max_steps;
        let (flag, tret) = loop {
            let chunk = left.min(STALL_CHUNK);
            let t_before = self.t;
            let mut tret = self.t;
            // SAFETY: valid memory and vectors; callbacks reach `ud` while the solver runs and
            // no Rust reference to it is held across the call.
            let flag = unsafe {
                let f = (IDA.set_stop_time.f)(self.mem, tstop);
                self.check(f, FlagFamily::Ida, IDA.set_stop_time.name)?;
                let f = sys::IDASetMaxNumSteps(self.mem, chunk as c_long);
                self.check(f, FlagFamily::Ida, "IDASetMaxNumSteps")?;
                sys::IDASolve(
                    self.mem,
                    tout,
                    &mut tret,
                    self.yy.raw(),
                    self.yp.raw(),
                    sys::IDA_NORMAL,
                )
            };
            self.t = tret;
            if flag == sys::IDA_TOO_MUCH_WORK && self.ud().log.failure.is_none() && left > chunk {
                left -= chunk;
                if stalled(t_before, tret) {
                    // SAFETY: no callback runs now; `ud` is a separate allocation.
                    let log = unsafe { &mut (*self.ud).log };
                    return Err(log.stalled_failure(&self.ctx, chunk, tret, self.yy.as_slice()));
                }
                continue; // the solver may be called again after IDA_TOO_MUCH_WORK
            }
            break (flag, tret);
        };
        self.after_solve(flag, "IDASolve", tret)?;
        if flag == sys::IDA_ROOT_RETURN {
            // SAFETY: `rootsfound` has `nsw` entries.
            let idx = unsafe { IDA.fired_roots(&self.ctx, self.mem, &mut self.rootsfound, self.t) }
                .map_err(|e| sundials_failure(e, None, self.t, self.yy.as_slice()))?;
            return Ok(Advance::Root(idx));
        }
        Ok(Advance::Reached)
    }

    fn switches(&mut self, lookahead: f64, out: &mut Vec<f64>) -> Result<(), Failure> {
        let t = self.t;
        let y = self.yy.as_slice().to_vec();
        let yp = self.yp.as_slice().to_vec();
        let ud = self.ud();
        let model = &mut *ud.model;
        let nsw = guarded_plain("num_switches", t, || model.num_switches())?;
        out.clear();
        out.resize(nsw, 0.0);
        if nsw == 0 {
            return Ok(());
        }
        let (ts, ys) = if lookahead > 0.0 {
            (
                t + lookahead,
                y.iter().zip(&yp).map(|(a, b)| a + lookahead * b).collect(),
            )
        } else {
            (t, y)
        };
        ud.log.switch_evals += 1;
        out.fill(f64::NAN);
        guarded("dae_switches", ts, &ys, || {
            model.dae_switches(ts, &ys, &yp, out)
        })?;
        check_finite("dae_switches", ts, &ys, out)
    }

    fn transition(&mut self, fired: &[usize]) -> Result<Transition, Failure> {
        let t = self.t;
        let before = self.yy.as_slice().to_vec();
        // SAFETY: no callback runs now; `ud`, `yy` and `yp` are disjoint allocations.
        let ud = unsafe { &mut *self.ud };
        let model = &mut *ud.model;
        let y = self.yy.as_mut_slice();
        let yp = self.yp.as_mut_slice();
        let tr = guarded("transition", t, &before, || {
            model.transition(t, fired, StateMut::Dae { y, yp })
        })?;
        check_finite("transition", t, &before, self.yy.as_slice())?;
        check_finite("transition", t, &before, self.yp.as_slice())?;
        Ok(tr)
    }

    fn restart(&mut self, next_target: f64) -> Result<(), Failure> {
        let seg = self.segment_stats();
        self.acc.add_solver_counters(&seg);
        // SAFETY: valid memory and vectors.
        unsafe {
            let f = sys::IDAReInit(self.mem, self.t, self.yy.raw(), self.yp.raw());
            self.check(f, FlagFamily::Ida, "IDAReInit")?;
            let f = sys::IDASetInitStep(self.mem, 0.0);
            self.check(f, FlagFamily::Ida, "IDASetInitStep")?;
        }
        self.setup_mode()?;
        self.calc_ic(next_target)
    }

    fn stats(&self) -> Stats {
        let mut s = self.acc.clone();
        s.add_solver_counters(&self.segment_stats());
        // SAFETY: read-only access to counters.
        let ud = unsafe { &*self.ud };
        s.rhs_evals = ud.log.rhs_evals;
        s.switch_evals = ud.log.switch_evals;
        s.analytic_jacobian = self.analytic_jacobian;
        s.calc_ic_calls = self.calc_ic_calls;
        s
    }
}
