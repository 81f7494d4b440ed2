//! Solver choice and run options.

/// Step schedule of the fixed-step RK4 scheme.
#[derive(Debug, Clone, PartialEq)]
pub enum StepSchedule {
    /// One step size `h` (s) for every mode.
    Fixed(f64),
    /// Step size `table[model.mode_class()]` (s), re-read at the start and after every event.
    /// The 1983 DYCURV scheme is `vec![7.5e-4, 5e-4]` (no flange contact / flange contact).
    ByModeClass(Vec<f64>),
}

impl StepSchedule {
    /// The step (s) for a model in mode class `class`; `None` when the table has no entry
    /// for it (the RK4 engine then stops with [`crate::ErrorKind::StepClass`]).
    pub fn step(&self, class: usize) -> Option<f64> {
        match self {
            StepSchedule::Fixed(h) => Some(*h),
            StepSchedule::ByModeClass(table) => table.get(class).copied(),
        }
    }
}

/// Finer sampling after an event (see [`Options::event_window`]). Times in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventWindow {
    /// Length of the window after the event (> 0).
    pub duration: f64,
    /// Sample spacing inside it (> 0).
    pub interval: f64,
}

/// Which integrator drives the hybrid simulation.
#[derive(Debug, Clone, PartialEq)]
pub enum Solver {
    /// Classical fixed-step fourth-order Runge–Kutta with event localisation inside the step
    /// (ODE form only).
    Rk4 {
        /// Step sizes.
        schedule: StepSchedule,
    },
    /// CVODE, variable-order BDF (orders 1–5) with Newton iteration and a dense direct linear
    /// solver (ODE form only). For stiff problems.
    CvodeBdf,
    /// CVODE, variable-order Adams–Moulton (orders 1–12) with Newton iteration and a dense
    /// direct linear solver (ODE form only). For non-stiff problems.
    CvodeAdams,
    /// IDA, variable-order BDF on the residual form `F(t, y, y') = 0` with a dense direct linear
    /// solver. Takes the DAE form, or the ODE form through the residual `y' - f(t, y)`.
    Ida,
}

impl Solver {
    /// Short name, for reports.
    pub fn name(&self) -> &'static str {
        match self {
            Solver::Rk4 { .. } => "RK4",
            Solver::CvodeBdf => "CVODE-BDF",
            Solver::CvodeAdams => "CVODE-Adams",
            Solver::Ida => "IDA",
        }
    }
}

/// Absolute tolerance: one value for all components or one per component.
#[derive(Debug, Clone, PartialEq)]
pub enum Tolerance {
    /// The same absolute tolerance for every component.
    Scalar(f64),
    /// One absolute tolerance per state component (length = state dimension).
    Vector(Vec<f64>),
}

/// Options common to all solvers. Times in seconds.
///
/// Variable-step solvers use `rtol`, `atol`, `max_order`, `h0`, `hmax`, `hmin`; RK4 ignores them (its
/// step comes from [`StepSchedule`]). Every solver honours `t_end`, `max_steps`, the output
/// options and the event options.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// End time (must be greater than the start time; integration runs forward only).
    pub t_end: f64,
    /// Relative tolerance (> 0).
    pub rtol: f64,
    /// Absolute tolerance (>= 0).
    pub atol: Tolerance,
    /// Budget of internal steps for the whole run (all segments between events together).
    pub max_steps: u64,
    /// Limit on the work per simulated second: `Some(rate)` stops the run with
    /// [`crate::ErrorKind::StepRate`] as soon as, beyond the first [`Options::step_rate_grace`]
    /// steps, more than `rate` steps have been taken per second of simulated time elapsed (a
    /// step size that collapsed, a model so stiff that the solver creeps): a report with the
    /// time, mode and state instead of running on until `max_steps`. `None` = no limit.
    pub max_steps_per_second: Option<f64>,
    /// Steps taken before [`Options::max_steps_per_second`] is applied (a start-up transient
    /// or a first impact may take many short steps).
    pub step_rate_grace: u64,
    /// Maximum method order (CVODE BDF <= 5, Adams <= 12, IDA <= 5); `None` = solver default.
    pub max_order: Option<usize>,
    /// Initial step size for the first step of the run; `None` = solver's estimate. After
    /// events the solver always estimates its own first step.
    pub h0: Option<f64>,
    /// Largest step size; `None` = unbounded.
    pub hmax: Option<f64>,
    /// Smallest step size (CVODE/IDA); `None` = no bound. A step that would need to be smaller
    /// makes the solver fail with a named flag instead of creeping on.
    pub hmin: Option<f64>,
    /// Sample the state at `t0 + k * dt` (dense interpolation); `None` = no regular grid.
    pub output_interval: Option<f64>,
    /// Extra sample times (each in `[t0, t_end]`); merged with the regular grid.
    pub output_times: Vec<f64>,
    /// Also record a sample just before and just after every event instant (the trajectory then
    /// contains two samples with the same time at each event).
    pub record_event_samples: bool,
    /// Finer sampling after every event that changed the mode or the state: a sample at the
    /// event instant (after the transition) and every [`EventWindow::interval`] for
    /// [`EventWindow::duration`] after it, merged with the regular grid. Transients set off by
    /// a mode change (an impact) can be shorter than the regular grid, whose samples would
    /// then miss their peak. `None` = only the regular grid.
    pub event_window: Option<EventWindow>,
    /// Limit of chained transitions at one instant (FMI-style event iteration).
    pub max_event_iterations: usize,
    /// Chattering detection: window length (s).
    pub chatter_window: f64,
    /// Chattering detection: more than this many events (transitions, and roots discarded as
    /// repeats) inside one window stop the run with [`crate::ErrorKind::Chattering`]. With a
    /// fixed step `h` at most about `chatter_window / h` events fit in a window, so for RK4
    /// choose the limit below that to catch step-by-step flicker.
    pub chatter_max_events: usize,
    /// RK4 event localisation tolerance, relative in `t` (absolute tolerance
    /// `event_time_tol * max(|t|, step)`).
    pub event_time_tol: f64,
    /// First-order look-ahead (s) used to decide whether a guard "demands a change": a guard is
    /// judged on its value at `t + tau`, estimated by one explicit Euler step of length
    /// `tau = max(guard_lookahead, 1e4 * EPSILON * |t|)` along the current derivative. A guard
    /// that starts exactly at zero is thus judged by the direction it moves in.
    pub guard_lookahead: f64,
    /// CVODE BDF: stability limit detection (`CVodeSetStabLimDet`). BDF orders 3 to 5 are not
    /// stable next to the imaginary axis: on a lightly damped oscillatory mode with steps
    /// long enough for order 5, the method damps it less than the equations do, or feeds it,
    /// and a mode that should decay keeps ringing. With detection CVODE watches for that and
    /// lowers the order. Default on (SUNDIALS' own default is off).
    pub cvode_stability_limit_detection: bool,
    /// IDA: compute consistent initial values (`IDACalcIC`, `IDA_YA_YDP_INIT`) at the start.
    /// After events this is always done.
    pub calc_ic_at_start: bool,
    /// IDA: leave the algebraic variables out of the local error test
    /// (`IDASetSuppressAlg`). Recommended for index-1 models whose algebraic unknowns jump
    /// where the input is only piecewise smooth (the error test would otherwise see the jump
    /// at every step size); their accuracy then follows from the differential variables.
    pub ida_suppress_algebraic: bool,
    /// IDA: relative change of the method coefficient `c_j` beyond which the iteration matrix
    /// is re-formed (`IDASetDeltaCjLSetup`), strictly between 0 and 1 (other values are refused
    /// by the driver; IDA itself would silently use its default); `None` keeps SUNDIALS'
    /// default, 0.25. A larger
    /// value re-forms less often at the price of more Newton convergence failures (each of
    /// which re-forms anyway).
    pub ida_delta_cj: Option<f64>,
}

impl Default for Options {
    /// `t_end = 1 s`, `rtol = 1e-6`, `atol = 1e-8`, 10 million steps (no limit per simulated
    /// second; 10 000 steps of grace if one is set), no output grid, 20 event
    /// iterations, chattering = more than 50 events within 10 ms, RK4 localisation to 1e-12
    /// relative, look-ahead 1e-9 s, CalcIC at start, CVODE BDF stability limit detection on.
    fn default() -> Self {
        Options {
            t_end: 1.0,
            rtol: 1e-6,
            atol: Tolerance::Scalar(1e-8),
            max_steps: 10_000_000,
            max_steps_per_second: None,
            step_rate_grace: 10_000,
            max_order: None,
            h0: None,
            hmax: None,
            hmin: None,
            output_interval: None,
            output_times: Vec::new(),
            record_event_samples: false,
            event_window: None,
            max_event_iterations: 20,
            chatter_window: 1e-2,
            chatter_max_events: 50,
            event_time_tol: 1e-12,
            guard_lookahead: 1e-9,
            calc_ic_at_start: true,
            cvode_stability_limit_detection: true,
            ida_suppress_algebraic: false,
            ida_delta_cj: None,
        }
    }
}
