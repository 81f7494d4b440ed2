//! Internal interface between the hybrid driver and the three integrators, plus the helpers
//! that call model code safely (panics caught, non-finite output rejected).

use std::ffi::c_int;
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::error::ErrorKind;
use crate::result::Stats;
use crate::sundials::{panic_message, Context, SundialsError};
use crate::system::{DaeModel, EvalError, HybridModel, OdeModel, StateMut, SwitchInfo, Transition};

/// An ODE model with its hybrid part, as a trait object.
pub(crate) trait OdeSystem: OdeModel + HybridModel {
    fn as_hybrid(&mut self) -> &mut dyn HybridModel;
}

impl<T: OdeModel + HybridModel> OdeSystem for T {
    fn as_hybrid(&mut self) -> &mut dyn HybridModel {
        self
    }
}

/// A DAE model with its hybrid part, as a trait object.
pub(crate) trait DaeSystem: DaeModel + HybridModel {
    fn as_hybrid(&mut self) -> &mut dyn HybridModel;
}

impl<T: DaeModel + HybridModel> DaeSystem for T {
    fn as_hybrid(&mut self) -> &mut dyn HybridModel {
        self
    }
}

/// A failure inside an engine, before the driver adds the mode label.
#[derive(Debug, Clone)]
pub(crate) struct Failure {
    /// Boxed: keeps `Result<_, Failure>` small on the hot paths.
    pub kind: Box<ErrorKind>,
    pub t: f64,
    /// The offending state, when known (else the driver uses the engine's state).
    pub state: Option<Vec<f64>>,
}

impl Failure {
    pub fn new(kind: ErrorKind, t: f64, state: Option<Vec<f64>>) -> Self {
        Failure {
            kind: Box::new(kind),
            t,
            state,
        }
    }
}

/// Index of the first non-finite entry.
pub(crate) fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// Call model code, catching panics. `Err` carries callback name, time and state.
pub(crate) fn guarded<R>(
    callback: &'static str,
    t: f64,
    state: &[f64],
    f: impl FnOnce() -> Result<R, EvalError>,
) -> Result<R, Failure> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(error)) => Err(Failure::new(
            ErrorKind::Model { callback, error },
            t,
            Some(state.to_vec()),
        )),
        Err(p) => Err(Failure::new(
            ErrorKind::Panic {
                callback,
                message: panic_message(p.as_ref()),
            },
            t,
            Some(state.to_vec()),
        )),
    }
}

/// Call an infallible model method, catching panics.
pub(crate) fn guarded_plain<R>(
    callback: &'static str,
    t: f64,
    f: impl FnOnce() -> R,
) -> Result<R, Failure> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        Failure::new(
            ErrorKind::Panic {
                callback,
                message: panic_message(p.as_ref()),
            },
            t,
            None,
        )
    })
}

/// Reject non-finite callback output.
pub(crate) fn check_finite(
    callback: &'static str,
    t: f64,
    state: &[f64],
    out: &[f64],
) -> Result<(), Failure> {
    match first_non_finite(out) {
        None => Ok(()),
        Some(index) => Err(Failure::new(
            ErrorKind::NonFinite { callback, index },
            t,
            Some(state.to_vec()),
        )),
    }
}

/// What an `advance` call ended with.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Advance {
    /// `tout` was reached; the engine state is the (interpolated) state at `tout`.
    Reached,
    /// Switching functions (indices) crossed zero at the engine's current time.
    Root(Vec<usize>),
}

/// One integrator as seen by the hybrid driver. The engine holds the "current point" (time and
/// state), which is what `transition` acts on and what `restart` restarts from.
pub(crate) trait Engine {
    /// Current time.
    fn t(&self) -> f64;
    /// Current state (ODE x, DAE y).
    fn y(&self) -> &[f64];
    /// Current derivative (DAE only).
    fn yp(&self) -> Option<&[f64]>;
    /// The model's hybrid part.
    fn hybrid(&mut self) -> &mut dyn HybridModel;
    /// Integrate toward `tout <= tstop`, never past `tstop`, with at most `max_steps` steps.
    fn advance(&mut self, tout: f64, tstop: f64, max_steps: u64) -> Result<Advance, Failure>;
    /// Switching functions of the current mode at the current point (`lookahead == 0`) or at
    /// the explicit-Euler look-ahead point `t + lookahead`. `out` is resized.
    fn switches(&mut self, lookahead: f64, out: &mut Vec<f64>) -> Result<(), Failure>;
    /// Apply the model's transition at the current point.
    fn transition(&mut self, fired: &[usize]) -> Result<Transition, Failure>;
    /// Re-initialise from the current point in the current mode. `next_target` is the next
    /// time the driver will ask for (used by IDA's consistent-IC computation).
    fn restart(&mut self, next_target: f64) -> Result<(), Failure>;
    /// Counters so far (steps, evaluations, ...); events/reinits are counted by the driver.
    fn stats(&self) -> Stats;
}

/// Adapter presenting an ODE `x' = f(t, x)` as the residual `F = y' - f(t, y)` for IDA.
pub(crate) struct OdeAsDae<'a> {
    pub inner: &'a mut dyn OdeSystem,
    f: Vec<f64>,
}

impl<'a> OdeAsDae<'a> {
    pub fn new(inner: &'a mut dyn OdeSystem) -> Self {
        let n = inner.ode_dim();
        OdeAsDae {
            inner,
            f: vec![0.0; n],
        }
    }
}

impl DaeModel for OdeAsDae<'_> {
    fn dae_dim(&self) -> usize {
        self.inner.ode_dim()
    }
    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        res: &mut [f64],
    ) -> Result<(), EvalError> {
        self.inner.rhs(t, y, res)?;
        for (r, d) in res.iter_mut().zip(yp) {
            *r = d - *r;
        }
        Ok(())
    }
    fn differential_flags(&self, id: &mut [bool]) {
        id.fill(true);
    }
    fn dae_jacobian(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        res: &[f64],
        mut jac: faer::MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        // f = yp - res
        for ((f, d), r) in self.f.iter_mut().zip(yp).zip(res) {
            *f = d - r;
        }
        if !self.inner.ode_jacobian(t, y, &self.f, jac.as_mut())? {
            return Ok(false);
        }
        // dF/dy + cj dF/dyp = -J + cj I
        let n = jac.nrows();
        for j in 0..jac.ncols() {
            for i in 0..n {
                let v = -jac[(i, j)];
                jac[(i, j)] = if i == j { v + cj } else { v };
            }
        }
        Ok(true)
    }
    fn dae_switches(
        &mut self,
        t: f64,
        y: &[f64],
        _yp: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.inner.ode_switches(t, y, out)
    }
}

impl HybridModel for OdeAsDae<'_> {
    crate::forward_hybrid_queries!(inner);
    fn transition(
        &mut self,
        t: f64,
        fired: &[usize],
        state: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        match state {
            StateMut::Dae { y, .. } | StateMut::Ode(y) => {
                self.inner.transition(t, fired, StateMut::Ode(y))
            }
        }
    }
}

/// Bookkeeping shared by the C callbacks of one solver: counters and deferred failures.
#[derive(Debug, Default)]
pub(crate) struct CallbackLog {
    /// Number of switching functions of the current mode (length of `gout`).
    pub nsw: usize,
    /// Calls of rhs/residual.
    pub rhs_evals: u64,
    /// Calls of the switching functions.
    pub switch_evals: u64,
    /// A fatal failure or panic inside a callback (reported after SUNDIALS returns).
    pub failure: Option<Failure>,
    /// The last recoverable failure (SUNDIALS retried).
    pub last_recoverable: Option<EvalError>,
}

impl CallbackLog {
    /// Map a callback outcome to the SUNDIALS return convention (0 ok, 1 recoverable, -1 fatal),
    /// recording failures.
    pub(crate) fn settle(
        &mut self,
        callback: &'static str,
        t: f64,
        state: &[f64],
        outcome: std::thread::Result<Result<(), EvalError>>,
        non_finite: Option<usize>,
        non_finite_recoverable: bool,
    ) -> c_int {
        match outcome {
            Ok(Ok(())) => match non_finite {
                None => 0,
                Some(index) if non_finite_recoverable => {
                    self.last_recoverable = Some(EvalError::Recoverable(format!(
                        "{callback} produced a non-finite value (or left it unwritten) in \
                         component {index}"
                    )));
                    1
                }
                Some(index) => {
                    self.failure = Some(Failure::new(
                        ErrorKind::NonFinite { callback, index },
                        t,
                        Some(state.to_vec()),
                    ));
                    -1
                }
            },
            Ok(Err(EvalError::Recoverable(m))) => {
                self.last_recoverable = Some(EvalError::Recoverable(m));
                1
            }
            Ok(Err(error)) => {
                self.failure = Some(Failure::new(
                    ErrorKind::Model { callback, error },
                    t,
                    Some(state.to_vec()),
                ));
                -1
            }
            Err(p) => {
                self.failure = Some(Failure::new(
                    ErrorKind::Panic {
                        callback,
                        message: panic_message(p.as_ref()),
                    },
                    t,
                    Some(state.to_vec()),
                ));
                -1
            }
        }
    }
}

impl CallbackLog {
    /// Forget the failures of earlier solver calls (before a new one).
    pub(crate) fn clear_failures(&mut self) {
        self.failure = None;
        self.last_recoverable = None;
    }

    /// The outcome of a solver call that returned `flag` at `t` with `state`: a failure a
    /// callback recorded comes first; then a failing flag, as the error `error` makes of it,
    /// with the last recoverable model error (the likely cause) attached.
    pub(crate) fn after_solve(
        &mut self,
        flag: c_int,
        t: f64,
        state: &[f64],
        error: impl FnOnce() -> SundialsError,
    ) -> Result<(), Failure> {
        if let Some(f) = self.failure.take() {
            return Err(f);
        }
        if flag < 0 {
            let last = self.last_recoverable.take();
            return Err(sundials_failure(error(), last, t, state));
        }
        Ok(())
    }

    /// The failure for `steps` steps that left the time `t` unchanged (the last recoverable
    /// model error attached; the context's pending message dropped).
    pub(crate) fn stalled_failure(
        &mut self,
        ctx: &Context,
        steps: u64,
        t: f64,
        state: &[f64],
    ) -> Failure {
        let last = self.last_recoverable.take();
        let _ = ctx.take_message();
        Failure::new(
            ErrorKind::Stalled {
                steps,
                last_model_error: last,
            },
            t,
            Some(state.to_vec()),
        )
    }
}

/// The SUNDIALS root directions of the model's switching functions in its current mode (one
/// per function).
pub(crate) fn root_directions<M: HybridModel + ?Sized>(model: &M) -> Vec<c_int> {
    (0..model.num_switches())
        .map(|i| model.switch_info(i).direction.as_sundials() as c_int)
        .collect()
}

/// The failure for an `advance` call given no steps at all (`steps` taken so far).
pub(crate) fn no_steps_left(steps: u64, t: f64) -> Failure {
    Failure::new(ErrorKind::MaxSteps { max_steps: steps }, t, None)
}

/// A Jacobian callback's model result: `Ok(false)` is an error once the model offered a
/// Jacobian at set-up.
pub(crate) fn jacobian_supplied(
    callback: &'static str,
    r: Result<bool, EvalError>,
) -> Result<(), EvalError> {
    match r {
        Ok(true) => Ok(()),
        Ok(false) => Err(EvalError::Fatal(format!(
            "{callback} returned Ok(false) after offering a Jacobian at setup"
        ))),
        Err(e) => Err(e),
    }
}

/// Steps per CVode/IDASolve call; between calls the engine checks that time advances.
pub(crate) const STALL_CHUNK: u64 = 5000;

/// Whether `STALL_CHUNK` steps left the time unchanged up to round-off (step size underflow,
/// e.g. a model that fails just beyond some time whatever the step).
pub(crate) fn stalled(t_before: f64, t_after: f64) -> bool {
    (t_after - t_before).abs() <= 1e3 * f64::EPSILON * t_after.abs()
}

/// Turn a SUNDIALS error into an engine failure.
pub(crate) fn sundials_failure(
    error: SundialsError,
    last_model_error: Option<EvalError>,
    t: f64,
    state: &[f64],
) -> Failure {
    let t = if error.t.is_finite() { error.t } else { t };
    Failure::new(
        ErrorKind::Sundials {
            error: Box::new(error),
            last_model_error,
        },
        t,
        Some(state.to_vec()),
    )
}

/// Column-major index of the first non-finite entry of a matrix.
pub(crate) fn first_non_finite_mat(m: faer::MatRef<'_, f64>) -> Option<usize> {
    for jj in 0..m.ncols() {
        for ii in 0..m.nrows() {
            if !m[(ii, jj)].is_finite() {
                return Some(jj * m.nrows() + ii);
            }
        }
    }
    None
}

/// Forwards every trait method to a borrowed, possibly unsized model (`dyn` trait objects), so
/// that the driver can work with `&mut dyn OdeSystem` / `&mut dyn DaeSystem`. Any method added
/// to the traits must be forwarded here too.
pub(crate) struct Forward<'a, M: ?Sized>(pub &'a mut M);

impl<M: OdeModel + ?Sized> OdeModel for Forward<'_, M> {
    fn ode_dim(&self) -> usize {
        self.0.ode_dim()
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        self.0.rhs(t, x, dx)
    }
    fn ode_jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        fx: &[f64],
        jac: faer::MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        self.0.ode_jacobian(t, x, fx, jac)
    }
    fn ode_switches(&mut self, t: f64, x: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.0.ode_switches(t, x, out)
    }
}

impl<M: DaeModel + ?Sized> DaeModel for Forward<'_, M> {
    fn dae_dim(&self) -> usize {
        self.0.dae_dim()
    }
    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        res: &mut [f64],
    ) -> Result<(), EvalError> {
        self.0.residual(t, y, yp, res)
    }
    fn differential_flags(&self, id: &mut [bool]) {
        self.0.differential_flags(id)
    }
    fn dae_jacobian(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        res: &[f64],
        jac: faer::MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        self.0.dae_jacobian(t, cj, y, yp, res, jac)
    }
    fn dae_switches(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.0.dae_switches(t, y, yp, out)
    }
}

impl<M: HybridModel + ?Sized> HybridModel for Forward<'_, M> {
    fn num_switches(&self) -> usize {
        self.0.num_switches()
    }
    fn switch_info(&self, i: usize) -> SwitchInfo {
        self.0.switch_info(i)
    }
    fn mode_label(&self) -> String {
        self.0.mode_label()
    }
    fn switch_owner(&self, i: usize) -> Option<crate::system::SwitchOwner> {
        self.0.switch_owner(i)
    }
    fn component_modes(&self) -> Vec<u32> {
        self.0.component_modes()
    }
    fn transition(
        &mut self,
        t: f64,
        fired: &[usize],
        state: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        self.0.transition(t, fired, state)
    }
    fn mode_class(&self) -> usize {
        self.0.mode_class()
    }
    fn stop_times(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.0.stop_times(t0, t1)
    }
    fn jumps_at_stop_times(&self) -> bool {
        self.0.jumps_at_stop_times()
    }
}
