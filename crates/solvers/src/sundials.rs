//! A small safe layer over `sundials-sys` (which vendors SUNDIALS 7.1.1, double precision,
//! 64-bit `sunindextype`).
//!
//! - [`Context`]: one `SUNContext` per solver instance (never global). Its default error handler
//!   (which prints to `stderr`) is replaced by one that stores the last message, so that errors
//!   reach the caller as [`SundialsError::message`]; the warning log (which SUNDIALS 7 writes to
//!   `stdout`) is switched off so that a program's standard output stays clean.
//! - [`NVector`]: an owned serial `N_Vector`, readable and writable as a slice.
//! - [`DenseMatrix`], [`DenseLinearSolver`]: `SUNDenseMatrix` and `SUNLinSol_Dense`.
//! - Every object keeps its context alive (reference counted) and frees its SUNDIALS memory on
//!   `Drop`, so drop order cannot free a context before the objects built on it.
//! - [`SundialsError`]: every failing return flag, with the flag's name (e.g. `CV_CONV_FAILURE`),
//!   the function that returned it and the solver time.
//!
//! The `unsafe` slice views used inside `extern "C"` callbacks are crate-private.

use std::cell::RefCell;
use std::ffi::{c_char, c_int, c_long, c_void, CStr};
use std::fmt;
use std::rc::Rc;

use sundials_sys as sys;

use crate::options::{Options, Tolerance};
use crate::result::Stats;

/// A failing SUNDIALS return flag.
#[derive(Debug, Clone, PartialEq)]
pub struct SundialsError {
    /// The SUNDIALS function that failed, e.g. `"CVode"`.
    pub function: &'static str,
    /// The raw return flag.
    pub flag: i32,
    /// The flag's symbolic name, e.g. `"CV_CONV_FAILURE"`.
    pub name: &'static str,
    /// Solver time when the flag was returned (s).
    pub t: f64,
    /// The message SUNDIALS attached to the error, if any.
    pub message: Option<String>,
}

impl fmt::Display for SundialsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} returned {} ({}) at t = {:e} s",
            self.function, self.name, self.flag, self.t
        )?;
        if let Some(m) = &self.message {
            write!(f, ": {}", m.trim())?;
        }
        Ok(())
    }
}

impl std::error::Error for SundialsError {}

/// Which family of return codes a function uses (the same number means different things in
/// each family).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlagFamily {
    /// `CV_*` (CVODE integrator functions).
    Cvode,
    /// `CVLS_*` (CVODE linear-solver interface).
    CvodeLs,
    /// `IDA_*` (IDA integrator functions).
    Ida,
    /// `IDALS_*` (IDA linear-solver interface).
    IdaLs,
    /// `SUN_ERR_*` (`SUNErrCode` of the shared infrastructure).
    Core,
}

macro_rules! flag_match {
    ($flag:expr; $($name:ident),* $(,)?) => {{
        let f: i64 = $flag as i64;
        $( if f == sys::$name as i64 { return stringify!($name); } )*
        "UNKNOWN_FLAG"
    }};
}

/// Symbolic name of a SUNDIALS return flag in the given family.
pub fn flag_name(family: FlagFamily, flag: i32) -> &'static str {
    match family {
        FlagFamily::Cvode => flag_match!(flag;
            CV_SUCCESS, CV_TSTOP_RETURN, CV_ROOT_RETURN, CV_WARNING, CV_TOO_MUCH_WORK,
            CV_TOO_MUCH_ACC, CV_ERR_FAILURE, CV_CONV_FAILURE, CV_LINIT_FAIL, CV_LSETUP_FAIL,
            CV_LSOLVE_FAIL, CV_RHSFUNC_FAIL, CV_FIRST_RHSFUNC_ERR, CV_REPTD_RHSFUNC_ERR,
            CV_UNREC_RHSFUNC_ERR, CV_RTFUNC_FAIL, CV_NLS_INIT_FAIL, CV_NLS_SETUP_FAIL,
            CV_CONSTR_FAIL, CV_NLS_FAIL, CV_MEM_FAIL, CV_MEM_NULL, CV_ILL_INPUT, CV_NO_MALLOC,
            CV_BAD_K, CV_BAD_T, CV_BAD_DKY, CV_TOO_CLOSE, CV_VECTOROP_ERR, CV_PROJ_MEM_NULL,
            CV_PROJFUNC_FAIL, CV_REPTD_PROJFUNC_ERR, CV_CONTEXT_ERR, CV_UNRECOGNIZED_ERR),
        FlagFamily::CvodeLs => flag_match!(flag;
            CVLS_SUCCESS, CVLS_MEM_NULL, CVLS_LMEM_NULL, CVLS_ILL_INPUT, CVLS_MEM_FAIL,
            CVLS_PMEM_NULL, CVLS_JACFUNC_UNRECVR, CVLS_JACFUNC_RECVR, CVLS_SUNMAT_FAIL,
            CVLS_SUNLS_FAIL),
        FlagFamily::Ida => flag_match!(flag;
            IDA_SUCCESS, IDA_TSTOP_RETURN, IDA_ROOT_RETURN, IDA_WARNING, IDA_TOO_MUCH_WORK,
            IDA_TOO_MUCH_ACC, IDA_ERR_FAIL, IDA_CONV_FAIL, IDA_LINIT_FAIL, IDA_LSETUP_FAIL,
            IDA_LSOLVE_FAIL, IDA_RES_FAIL, IDA_REP_RES_ERR, IDA_RTFUNC_FAIL, IDA_CONSTR_FAIL,
            IDA_FIRST_RES_FAIL, IDA_LINESEARCH_FAIL, IDA_NO_RECOVERY, IDA_NLS_INIT_FAIL,
            IDA_NLS_SETUP_FAIL, IDA_NLS_FAIL, IDA_MEM_NULL, IDA_MEM_FAIL, IDA_ILL_INPUT,
            IDA_NO_MALLOC, IDA_BAD_EWT, IDA_BAD_K, IDA_BAD_T, IDA_BAD_DKY, IDA_VECTOROP_ERR,
            IDA_CONTEXT_ERR, IDA_UNRECOGNIZED_ERROR),
        FlagFamily::IdaLs => flag_match!(flag;
            IDALS_SUCCESS, IDALS_MEM_NULL, IDALS_LMEM_NULL, IDALS_ILL_INPUT, IDALS_MEM_FAIL,
            IDALS_PMEM_NULL, IDALS_JACFUNC_UNRECVR, IDALS_JACFUNC_RECVR, IDALS_SUNMAT_FAIL,
            IDALS_SUNLS_FAIL),
        FlagFamily::Core => flag_match!(flag;
            SUN_SUCCESS, SUN_ERR_ARG_CORRUPT, SUN_ERR_ARG_INCOMPATIBLE, SUN_ERR_ARG_OUTOFRANGE,
            SUN_ERR_ARG_WRONGTYPE, SUN_ERR_ARG_DIMSMISMATCH, SUN_ERR_GENERIC, SUN_ERR_CORRUPT,
            SUN_ERR_OUTOFRANGE, SUN_ERR_FILE_OPEN, SUN_ERR_OP_FAIL, SUN_ERR_MEM_FAIL,
            SUN_ERR_MALLOC_FAIL, SUN_ERR_EXT_FAIL, SUN_ERR_DESTROY_FAIL, SUN_ERR_NOT_IMPLEMENTED,
            SUN_ERR_USER_FCN_FAIL, SUN_ERR_SUNCTX_CORRUPT, SUN_ERR_MPI_FAIL, SUN_ERR_UNREACHABLE,
            SUN_ERR_UNKNOWN),
    }
}

/// Storage for the last error message of one context (written by the C error handler).
struct ErrorSink {
    last: RefCell<Option<String>>,
}

struct ContextInner {
    raw: sys::SUNContext,
    sink: *mut ErrorSink,
}

impl Drop for ContextInner {
    fn drop(&mut self) {
        // SAFETY: `raw` was created by SUNContext_Create and every object using it holds an
        // `Rc` to this inner value, so none is alive any more. The sink is freed after the
        // context, which is the only user of the pointer.
        unsafe {
            sys::SUNContext_Free(&mut self.raw);
            drop(Box::from_raw(self.sink));
        }
    }
}

/// One `SUNContext` (cheaply clonable handle; the context lives while any clone or any object
/// built on it lives).
#[derive(Clone)]
pub struct Context {
    inner: Rc<ContextInner>,
}

unsafe extern "C" fn capture_error(
    _line: c_int,
    func: *const c_char,
    _file: *const c_char,
    msg: *const c_char,
    _err_code: sys::SUNErrCode,
    err_user_data: *mut c_void,
    _sunctx: sys::SUNContext,
) {
    // Never unwind into C.
    let _ = std::panic::catch_unwind(|| {
        if err_user_data.is_null() {
            return;
        }
        // SAFETY: `err_user_data` is the `ErrorSink` registered with this handler, alive for
        // the lifetime of the context.
        let sink = unsafe { &*(err_user_data as *const ErrorSink) };
        let text = |p: *const c_char| {
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: SUNDIALS passes NUL-terminated strings.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        let m = format!("{}: {}", text(func), text(msg));
        if let Ok(mut slot) = sink.last.try_borrow_mut() {
            *slot = Some(m);
        }
    });
}

impl Context {
    /// Create a context with the capturing error handler and silenced warning log.
    pub fn new() -> Result<Self, SundialsError> {
        let mut raw: sys::SUNContext = std::ptr::null_mut();
        // SAFETY: plain FFI call with a valid out-pointer.
        let flag = unsafe { sys::SUNContext_Create(sys::SUN_COMM_NULL as _, &mut raw) };
        if flag != 0 || raw.is_null() {
            return Err(SundialsError {
                function: "SUNContext_Create",
                flag,
                name: flag_name(FlagFamily::Core, flag),
                t: f64::NAN,
                message: None,
            });
        }
        let sink = Box::into_raw(Box::new(ErrorSink {
            last: RefCell::new(None),
        }));
        let inner = ContextInner { raw, sink };
        // SAFETY: `raw` is a valid context; the sink outlives it (freed in ContextInner::drop).
        unsafe {
            let f = sys::SUNContext_ClearErrHandlers(raw);
            check_core(f, "SUNContext_ClearErrHandlers")?;
            let f = sys::SUNContext_PushErrHandler(raw, Some(capture_error), sink as *mut c_void);
            check_core(f, "SUNContext_PushErrHandler")?;
            let mut logger: sys::SUNLogger = std::ptr::null_mut();
            let f = sys::SUNContext_GetLogger(raw, &mut logger);
            check_core(f, "SUNContext_GetLogger")?;
            if !logger.is_null() {
                let empty = c"".as_ptr();
                let f = sys::SUNLogger_SetWarningFilename(logger, empty);
                check_core(f, "SUNLogger_SetWarningFilename")?;
            }
        }
        Ok(Context {
            inner: Rc::new(inner),
        })
    }

    /// The raw context pointer (valid while `self` lives).
    pub fn raw(&self) -> sys::SUNContext {
        self.inner.raw
    }

    /// Take the last error message SUNDIALS reported on this context, if any.
    pub fn take_message(&self) -> Option<String> {
        // SAFETY: the sink is valid while the context lives.
        let sink = unsafe { &*self.inner.sink };
        sink.last.try_borrow_mut().ok().and_then(|mut s| s.take())
    }

    /// Map a `CV_*`/`IDA_*`/... flag to `Ok(flag)` (when non-negative) or a [`SundialsError`]
    /// carrying the flag name, the function, the time `t` and the captured message.
    pub fn check(
        &self,
        flag: c_int,
        family: FlagFamily,
        function: &'static str,
        t: f64,
    ) -> Result<c_int, SundialsError> {
        if flag >= 0 {
            Ok(flag)
        } else {
            Err(SundialsError {
                function,
                flag,
                name: flag_name(family, flag),
                t,
                message: self.take_message(),
            })
        }
    }

    /// Error for a constructor that returned a null pointer.
    pub fn null_error(&self, function: &'static str, t: f64) -> SundialsError {
        SundialsError {
            function,
            flag: sys::SUN_ERR_MALLOC_FAIL,
            name: "SUN_ERR_MALLOC_FAIL",
            t,
            message: self
                .take_message()
                .or_else(|| Some("returned a null pointer".into())),
        }
    }
}

fn check_core(flag: sys::SUNErrCode, function: &'static str) -> Result<(), SundialsError> {
    if flag == 0 {
        Ok(())
    } else {
        Err(SundialsError {
            function,
            flag,
            name: flag_name(FlagFamily::Core, flag),
            t: f64::NAN,
            message: None,
        })
    }
}

/// An owned serial `N_Vector`.
pub struct NVector {
    raw: sys::N_Vector,
    len: usize,
    _ctx: Context,
}

impl NVector {
    /// A new vector of length `len >= 1`, filled with zeros.
    pub fn new(len: usize, ctx: &Context) -> Result<Self, SundialsError> {
        // SAFETY: plain constructor; null is checked.
        let raw = unsafe { sys::N_VNew_Serial(len as sys::sunindextype, ctx.raw()) };
        if raw.is_null() || len == 0 {
            if !raw.is_null() {
                // SAFETY: created just above.
                unsafe { sys::N_VDestroy(raw) };
            }
            return Err(ctx.null_error("N_VNew_Serial", f64::NAN));
        }
        let mut v = NVector {
            raw,
            len,
            _ctx: ctx.clone(),
        };
        v.as_mut_slice().fill(0.0);
        Ok(v)
    }

    /// A new vector holding a copy of `data` (`data.len() >= 1`).
    pub fn from_slice(data: &[f64], ctx: &Context) -> Result<Self, SundialsError> {
        let mut v = Self::new(data.len(), ctx)?;
        v.as_mut_slice().copy_from_slice(data);
        Ok(v)
    }

    /// Length of the vector.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always `false`: vectors have at least one element.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Read access to the data.
    pub fn as_slice(&self) -> &[f64] {
        // SAFETY: serial vector with `len` contiguous elements, owned by `self`.
        unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(self.raw), self.len) }
    }

    /// Write access to the data.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as above, with exclusive access through `&mut self`.
        unsafe { std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(self.raw), self.len) }
    }

    /// The raw pointer (valid while `self` lives).
    pub fn raw(&self) -> sys::N_Vector {
        self.raw
    }
}

impl Drop for NVector {
    fn drop(&mut self) {
        // SAFETY: created by N_VNew_Serial; the context is kept alive by `_ctx`.
        unsafe { sys::N_VDestroy(self.raw) }
    }
}

/// A dense `n x n` `SUNMatrix` (column-major storage).
pub struct DenseMatrix {
    raw: sys::SUNMatrix,
    n: usize,
    _ctx: Context,
}

impl DenseMatrix {
    /// A new `n x n` dense matrix.
    pub fn new(n: usize, ctx: &Context) -> Result<Self, SundialsError> {
        let ni = n as sys::sunindextype;
        // SAFETY: plain constructor; null is checked.
        let raw = unsafe { sys::SUNDenseMatrix(ni, ni, ctx.raw()) };
        if raw.is_null() {
            return Err(ctx.null_error("SUNDenseMatrix", f64::NAN));
        }
        Ok(DenseMatrix {
            raw,
            n,
            _ctx: ctx.clone(),
        })
    }

    /// Number of rows (= columns).
    pub fn n(&self) -> usize {
        self.n
    }

    /// The raw pointer (valid while `self` lives).
    pub fn raw(&self) -> sys::SUNMatrix {
        self.raw
    }
}

impl Drop for DenseMatrix {
    fn drop(&mut self) {
        // SAFETY: created by SUNDenseMatrix.
        unsafe { sys::SUNMatDestroy(self.raw) }
    }
}

/// `SUNLinSol_Dense`: LU factorisation with partial pivoting of a [`DenseMatrix`].
pub struct DenseLinearSolver {
    raw: sys::SUNLinearSolver,
    _ctx: Context,
}

impl DenseLinearSolver {
    /// A dense direct solver for systems shaped like `a`, with template vector `y`.
    pub fn new(y: &NVector, a: &DenseMatrix, ctx: &Context) -> Result<Self, SundialsError> {
        // SAFETY: valid vector and matrix from the same context; null is checked.
        let raw = unsafe { sys::SUNLinSol_Dense(y.raw(), a.raw(), ctx.raw()) };
        if raw.is_null() {
            return Err(ctx.null_error("SUNLinSol_Dense", f64::NAN));
        }
        Ok(DenseLinearSolver {
            raw,
            _ctx: ctx.clone(),
        })
    }

    /// The raw pointer (valid while `self` lives).
    pub fn raw(&self) -> sys::SUNLinearSolver {
        self.raw
    }
}

impl Drop for DenseLinearSolver {
    fn drop(&mut self) {
        // SAFETY: created by SUNLinSol_Dense.
        unsafe {
            sys::SUNLinSolFree(self.raw);
        }
    }
}

/// A SUNDIALS function with its name (for error messages).
#[derive(Clone, Copy)]
pub(crate) struct Named<F> {
    pub f: F,
    pub name: &'static str,
}

macro_rules! named {
    ($name:ident) => {
        Named {
            f: sys::$name,
            name: stringify!($name),
        }
    };
}

/// `int f(void *mem, A a)`: the shape of most integrator set-up and query functions.
type MemFn<A> = unsafe extern "C" fn(*mut c_void, A) -> c_int;

/// The entry points that CVODE and IDA both have with the same arguments (and different
/// names), so that one piece of code drives either integrator's set-up, root registration
/// and counters.
pub(crate) struct IntegratorApi {
    /// Return codes of the integrator functions.
    pub family: FlagFamily,
    /// Return codes of the linear-solver interface.
    pub ls_family: FlagFamily,
    pub ss_tolerances: Named<unsafe extern "C" fn(*mut c_void, f64, f64) -> c_int>,
    pub sv_tolerances: Named<unsafe extern "C" fn(*mut c_void, f64, sys::N_Vector) -> c_int>,
    pub set_user_data: Named<MemFn<*mut c_void>>,
    pub set_linear_solver:
        Named<unsafe extern "C" fn(*mut c_void, sys::SUNLinearSolver, sys::SUNMatrix) -> c_int>,
    pub set_max_ord: Named<MemFn<c_int>>,
    pub set_init_step: Named<MemFn<f64>>,
    pub set_max_step: Named<MemFn<f64>>,
    pub set_min_step: Named<MemFn<f64>>,
    pub set_stop_time: Named<MemFn<f64>>,
    pub set_root_direction: Named<MemFn<*mut c_int>>,
    pub set_no_inactive_root_warn: Named<unsafe extern "C" fn(*mut c_void) -> c_int>,
    pub get_root_info: Named<MemFn<*mut c_int>>,
    /// Counters, in the order of [`IntegratorApi::segment_stats`]: steps, linear-solver
    /// set-ups, error-test failures, nonlinear iterations, nonlinear convergence failures,
    /// Jacobian evaluations, rhs/residual evaluations for difference-quotient Jacobians.
    pub counters: [MemFn<*mut c_long>; 7],
}

/// CVODE's entry points.
pub(crate) const CVODE: IntegratorApi = IntegratorApi {
    family: FlagFamily::Cvode,
    ls_family: FlagFamily::CvodeLs,
    ss_tolerances: named!(CVodeSStolerances),
    sv_tolerances: named!(CVodeSVtolerances),
    set_user_data: named!(CVodeSetUserData),
    set_linear_solver: named!(CVodeSetLinearSolver),
    set_max_ord: named!(CVodeSetMaxOrd),
    set_init_step: named!(CVodeSetInitStep),
    set_max_step: named!(CVodeSetMaxStep),
    set_min_step: named!(CVodeSetMinStep),
    set_stop_time: named!(CVodeSetStopTime),
    set_root_direction: named!(CVodeSetRootDirection),
    set_no_inactive_root_warn: named!(CVodeSetNoInactiveRootWarn),
    get_root_info: named!(CVodeGetRootInfo),
    counters: [
        sys::CVodeGetNumSteps,
        sys::CVodeGetNumLinSolvSetups,
        sys::CVodeGetNumErrTestFails,
        sys::CVodeGetNumNonlinSolvIters,
        sys::CVodeGetNumNonlinSolvConvFails,
        sys::CVodeGetNumJacEvals,
        sys::CVodeGetNumLinRhsEvals,
    ],
};

/// IDA's entry points.
pub(crate) const IDA: IntegratorApi = IntegratorApi {
    family: FlagFamily::Ida,
    ls_family: FlagFamily::IdaLs,
    ss_tolerances: named!(IDASStolerances),
    sv_tolerances: named!(IDASVtolerances),
    set_user_data: named!(IDASetUserData),
    set_linear_solver: named!(IDASetLinearSolver),
    set_max_ord: named!(IDASetMaxOrd),
    set_init_step: named!(IDASetInitStep),
    set_max_step: named!(IDASetMaxStep),
    set_min_step: named!(IDASetMinStep),
    set_stop_time: named!(IDASetStopTime),
    set_root_direction: named!(IDASetRootDirection),
    set_no_inactive_root_warn: named!(IDASetNoInactiveRootWarn),
    get_root_info: named!(IDAGetRootInfo),
    counters: [
        sys::IDAGetNumSteps,
        sys::IDAGetNumLinSolvSetups,
        sys::IDAGetNumErrTestFails,
        sys::IDAGetNumNonlinSolvIters,
        sys::IDAGetNumNonlinSolvConvFails,
        sys::IDAGetNumJacEvals,
        sys::IDAGetNumLinResEvals,
    ],
};

/// What [`IntegratorApi::configure`] sets on an initialised integrator.
pub(crate) struct Setup<'a> {
    pub ctx: &'a Context,
    pub user_data: *mut c_void,
    pub ls: &'a DenseLinearSolver,
    pub mat: &'a DenseMatrix,
    pub opts: &'a Options,
    /// Solver time, for error messages (s).
    pub t: f64,
}

impl IntegratorApi {
    /// `flag` through [`Context::check`] in the integrator's family.
    fn check(
        &self,
        ctx: &Context,
        flag: c_int,
        f: &'static str,
        t: f64,
    ) -> Result<(), SundialsError> {
        ctx.check(flag, self.family, f, t).map(|_| ())
    }

    /// The set-up both integrators share, in this order: tolerances (scalar or per component),
    /// user data, linear solver and matrix, then the maximum order and the initial, largest and
    /// smallest step where `opts` gives them. Returns the absolute-tolerance vector, if any.
    ///
    /// # Safety
    /// `mem` must be this integrator's memory after its `Init`; `s.ls`, `s.mat` and the
    /// returned vector must belong to `s.ctx` and outlive `mem`.
    pub(crate) unsafe fn configure(
        &self,
        mem: *mut c_void,
        s: Setup<'_>,
    ) -> Result<Option<NVector>, SundialsError> {
        let (ctx, opts, t) = (s.ctx, s.opts, s.t);
        let mut abstol = None;
        match &opts.atol {
            Tolerance::Scalar(a) => {
                let f = (self.ss_tolerances.f)(mem, opts.rtol, *a);
                self.check(ctx, f, self.ss_tolerances.name, t)?;
            }
            Tolerance::Vector(v) => {
                let av = NVector::from_slice(v, ctx)?;
                let f = (self.sv_tolerances.f)(mem, opts.rtol, av.raw());
                self.check(ctx, f, self.sv_tolerances.name, t)?;
                abstol = Some(av);
            }
        }
        let f = (self.set_user_data.f)(mem, s.user_data);
        self.check(ctx, f, self.set_user_data.name, t)?;
        let f = (self.set_linear_solver.f)(mem, s.ls.raw(), s.mat.raw());
        ctx.check(f, self.ls_family, self.set_linear_solver.name, t)?;
        if let Some(q) = opts.max_order {
            let f = (self.set_max_ord.f)(mem, q as c_int);
            self.check(ctx, f, self.set_max_ord.name, t)?;
        }
        let steps = [
            (opts.h0, self.set_init_step),
            (opts.hmax, self.set_max_step),
            (opts.hmin, self.set_min_step),
        ];
        for (value, set) in steps {
            if let Some(h) = value {
                let f = (set.f)(mem, h);
                self.check(ctx, f, set.name, t)?;
            }
        }
        Ok(abstol)
    }

    /// After the integrator's `RootInit` with `rootdir.len() > 0` functions: their directions,
    /// and no warning about functions that are zero at the start.
    ///
    /// # Safety
    /// `mem` must be this integrator's memory with `rootdir.len()` root functions registered.
    pub(crate) unsafe fn set_root_directions(
        &self,
        ctx: &Context,
        mem: *mut c_void,
        rootdir: &mut [c_int],
        t: f64,
    ) -> Result<(), SundialsError> {
        let f = (self.set_root_direction.f)(mem, rootdir.as_mut_ptr());
        self.check(ctx, f, self.set_root_direction.name, t)?;
        let f = (self.set_no_inactive_root_warn.f)(mem);
        self.check(ctx, f, self.set_no_inactive_root_warn.name, t)
    }

    /// After a root return: the indices of the switching functions that crossed zero
    /// (`rootsfound` has one entry per registered function).
    ///
    /// # Safety
    /// `mem` must be this integrator's memory with `rootsfound.len()` root functions.
    pub(crate) unsafe fn fired_roots(
        &self,
        ctx: &Context,
        mem: *mut c_void,
        rootsfound: &mut [c_int],
        t: f64,
    ) -> Result<Vec<usize>, SundialsError> {
        let f = (self.get_root_info.f)(mem, rootsfound.as_mut_ptr());
        self.check(ctx, f, self.get_root_info.name, t)?;
        Ok(rootsfound
            .iter()
            .enumerate()
            .filter(|(_, r)| **r != 0)
            .map(|(i, _)| i)
            .collect())
    }

    /// The integrator's counters since its last (re)initialisation (a counter it cannot
    /// report counts zero).
    pub(crate) fn segment_stats(&self, mem: *mut c_void) -> Stats {
        let get = |f: MemFn<*mut c_long>| -> u64 {
            let mut v: c_long = 0;
            // SAFETY: `mem` is this integrator's valid memory (callers' contract) and `v` a
            // valid out-pointer.
            let flag = unsafe { f(mem, &mut v) };
            if flag < 0 {
                0
            } else {
                v.max(0) as u64
            }
        };
        let [steps, setups, err_fails, nl_iters, nl_fails, jac_evals, fd_evals] = self.counters;
        Stats {
            steps: get(steps),
            linear_setups: get(setups),
            error_test_failures: get(err_fails),
            nonlinear_iterations: get(nl_iters),
            nonlinear_conv_failures: get(nl_fails),
            jacobian_evals: get(jac_evals),
            rhs_evals_jacobian: get(fd_evals),
            ..Stats::default()
        }
    }
}

/// Borrowed write view of the switching-function output passed to a root callback.
///
/// # Safety
/// `gout` must point to `n` writable values (or `n == 0`), not aliased while the view lives.
pub(crate) unsafe fn root_view_mut<'a>(gout: *mut sys::sunrealtype, n: usize) -> &'a mut [f64] {
    if n == 0 {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(gout, n)
    }
}

/// Borrowed read view of a serial vector passed to a callback.
///
/// # Safety
/// `v` must be a valid serial `N_Vector` that is not written while the view lives.
pub(crate) unsafe fn vec_view<'a>(v: sys::N_Vector) -> &'a [f64] {
    let n = sys::N_VGetLength(v) as usize;
    let p = sys::N_VGetArrayPointer(v);
    if p.is_null() || n == 0 {
        &[]
    } else {
        std::slice::from_raw_parts(p, n)
    }
}

/// Borrowed write view of a serial vector passed to a callback.
///
/// # Safety
/// `v` must be a valid serial `N_Vector` not aliased by any other live view.
pub(crate) unsafe fn vec_view_mut<'a>(v: sys::N_Vector) -> &'a mut [f64] {
    let n = sys::N_VGetLength(v) as usize;
    let p = sys::N_VGetArrayPointer(v);
    if p.is_null() || n == 0 {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(p, n)
    }
}

/// Borrowed write view of a dense matrix passed to a Jacobian callback, as a faer matrix.
///
/// # Safety
/// `a` must be a valid dense `SUNMatrix` not aliased by any other live view.
pub(crate) unsafe fn dense_view_mut<'a>(a: sys::SUNMatrix) -> faer::MatMut<'a, f64> {
    let m = sys::SUNDenseMatrix_Rows(a) as usize;
    let n = sys::SUNDenseMatrix_Columns(a) as usize;
    let p = sys::SUNDenseMatrix_Data(a);
    let data: &mut [f64] = if p.is_null() || m * n == 0 {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(p, m * n)
    };
    faer::MatMut::from_column_major_slice_mut(data, m, n)
}

/// Text of a panic payload.
pub(crate) fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flag_names_resolve() {
        assert_eq!(
            flag_name(FlagFamily::Cvode, sys::CV_CONV_FAILURE),
            "CV_CONV_FAILURE"
        );
        assert_eq!(
            flag_name(FlagFamily::Ida, sys::IDA_LINESEARCH_FAIL),
            "IDA_LINESEARCH_FAIL"
        );
        assert_eq!(flag_name(FlagFamily::CvodeLs, -6), "CVLS_JACFUNC_UNRECVR");
        assert_eq!(flag_name(FlagFamily::Cvode, -12345), "UNKNOWN_FLAG");
    }

    #[test]
    fn vectors_round_trip_and_free() {
        let ctx = Context::new().unwrap();
        let mut v = NVector::from_slice(&[1.0, 2.0, 3.0], &ctx).unwrap();
        v.as_mut_slice()[1] = 5.0;
        assert_eq!(v.as_slice(), &[1.0, 5.0, 3.0]);
        let a = DenseMatrix::new(3, &ctx).unwrap();
        let _ls = DenseLinearSolver::new(&v, &a, &ctx).unwrap();
        drop(ctx); // objects keep the context alive
        assert_eq!(v.len(), 3);
    }
}
