//! The contract between a model and the integrators.
//!
//! Nothing here knows what a body, a wheel or a rail is: a model is a state vector, a right-hand
//! side (or a residual), a set of switching functions active in its current discrete mode, and a
//! transition rule applied by the driver when a switching function crosses zero.
//!
//! Conventions
//! - Every callback returns `Result<(), EvalError>`. [`EvalError::Recoverable`] asks the solver
//!   to retry with a smaller step (e.g. a contact state outside a tabulated range);
//!   [`EvalError::Fatal`] stops the run, and the driver reports it with time, mode and state.
//! - A model never switches modes inside `rhs`/`residual`/`switches`: it evaluates its current
//!   mode, smoothly extended across the switching surface. Only the driver flips the mode, by
//!   calling [`HybridModel::transition`].
//! - Switching function `i` of the current mode is a guard: it is positive while the mode is
//!   valid with respect to that guard, and the event fires when it crosses zero in the
//!   direction given by [`SwitchInfo::direction`] (normally `Falling`: positive to negative).

use std::fmt;

/// Failure of a model callback.
#[derive(Debug, Clone, PartialEq)]
pub enum EvalError {
    /// The solver may retry with a smaller step (SUNDIALS: return value > 0).
    Recoverable(String),
    /// The run cannot continue (SUNDIALS: return value < 0).
    Fatal(String),
    /// The model left the range in which it is valid (a wheel lifting off a model that
    /// assumes continuous contact, say): the run cannot continue, and the cause is a typed
    /// [`ValidityLimit`] a caller can match on, not a message to be parsed. Treated as
    /// [`EvalError::Fatal`] by the solvers.
    Limit(Box<ValidityLimit>),
}

/// Which limit of its validity a model reached: a code defined by the component that reports
/// it (a plug-in crate publishes its codes as constants), with the component's index in the
/// model's own numbering (as [`SwitchOwner::component`]) and a message for people.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidityLimit {
    /// The limit, compared by value ([`LimitCode`]).
    pub code: LimitCode,
    /// Index of the component that reached it, if the model numbers its components.
    pub component: Option<usize>,
    /// What happened, in words.
    pub message: String,
}

/// A limit's identity: the domain that defines it (the plug-in's name) and a number within it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct LimitCode {
    /// The defining domain, e.g. `"wheel-rail"`.
    pub domain: &'static str,
    /// The code within the domain.
    pub code: u32,
}

impl EvalError {
    /// The validity limit this error reports, if it is one.
    pub fn limit(&self) -> Option<&ValidityLimit> {
        match self {
            EvalError::Limit(l) => Some(l),
            _ => None,
        }
    }
    /// Whether the solver may retry with a smaller step.
    pub fn is_recoverable(&self) -> bool {
        matches!(self, EvalError::Recoverable(_))
    }
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EvalError::Recoverable(m) => write!(f, "recoverable evaluation failure: {m}"),
            EvalError::Fatal(m) => write!(f, "evaluation failure: {m}"),
            EvalError::Limit(l) => write!(f, "evaluation failure: {}", l.message),
        }
    }
}

impl std::error::Error for EvalError {}

/// Direction of a zero crossing that fires an event.
///
/// `Falling` and `Rising` guards also define a valid side (positive resp. negative), which the
/// driver's event iteration uses to chain transitions; `Both` guards only fire on crossings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// From positive to negative (the usual guard: "this mode stops being valid").
    Falling,
    /// From negative to positive.
    Rising,
    /// Either way.
    Both,
}

impl Direction {
    /// SUNDIALS encoding for `CVodeSetRootDirection` / `IDASetRootDirection`.
    pub fn as_sundials(self) -> i32 {
        match self {
            Direction::Falling => -1,
            Direction::Rising => 1,
            Direction::Both => 0,
        }
    }
}

/// Description of one switching function of the current mode.
#[derive(Debug, Clone, PartialEq)]
pub struct SwitchInfo {
    /// Human-readable name, e.g. `"ws1.left: flange clearance"`.
    pub name: String,
    /// Which crossing fires the event.
    pub direction: Direction,
}

/// Where a switching function comes from, in the model's own numbering: which component (an
/// element of a multibody model, say) owns it, its index in that component's list, and the
/// component's own code for what it guards ([`HybridModel::switch_owner`]). With it an event
/// record says which component changed mode and why without its name being parsed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SwitchOwner {
    /// The owning component, indexing [`HybridModel::component_modes`].
    pub component: usize,
    /// Index of the switching function within the component's current list.
    pub local: usize,
    /// The component's code for what the switching function guards (its meaning is the
    /// component's; 0 where it defines none).
    pub tag: u32,
}

/// Which form of the state a transition acts on.
pub enum StateMut<'a> {
    /// ODE state `x` (RK4, CVODE).
    Ode(&'a mut [f64]),
    /// DAE state `y` and derivative `yp` (IDA).
    Dae {
        /// Variables.
        y: &'a mut [f64],
        /// Their time derivatives.
        yp: &'a mut [f64],
    },
}

/// What the model did when told that switching functions fired.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    /// Whether the discrete mode changed.
    pub mode_changed: bool,
    /// Whether the state was reset or projected (the driver must re-initialise the solver).
    pub state_changed: bool,
    /// Optional note recorded with the event (e.g. the projected constraint).
    pub note: Option<String>,
}

/// An ODE `x' = f(t, x)` in its current mode.
pub trait OdeModel {
    /// Length of the state vector.
    fn ode_dim(&self) -> usize;
    /// Evaluate `dx = f(t, x)`.
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError>;
    /// Analytic Jacobian `df/dx` into `jac` (dense, `jac[(i, j)] = d f_i / d x_j`).
    /// Return `Ok(false)` when the model offers none (the solver then uses finite differences).
    fn ode_jacobian(
        &mut self,
        _t: f64,
        _x: &[f64],
        _fx: &[f64],
        _jac: faer::MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        Ok(false)
    }
    /// Values of the current mode's switching functions at `(t, x)`; `out.len()` equals
    /// [`HybridModel::num_switches`].
    fn ode_switches(&mut self, _t: f64, _x: &[f64], _out: &mut [f64]) -> Result<(), EvalError> {
        Ok(())
    }
}

/// A DAE `F(t, y, y') = 0` in its current mode.
pub trait DaeModel {
    /// Length of `y`.
    fn dae_dim(&self) -> usize;
    /// Evaluate the residual `res = F(t, y, yp)`.
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], res: &mut [f64])
        -> Result<(), EvalError>;
    /// `id[i] = true` when `y[i]` is differential, `false` when algebraic.
    fn differential_flags(&self, id: &mut [bool]);
    /// Analytic iteration matrix `dF/dy + cj dF/dyp` into `jac`; `Ok(false)` when not offered.
    fn dae_jacobian(
        &mut self,
        _t: f64,
        _cj: f64,
        _y: &[f64],
        _yp: &[f64],
        _res: &[f64],
        _jac: faer::MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        Ok(false)
    }
    /// Values of the current mode's switching functions at `(t, y, yp)`.
    fn dae_switches(
        &mut self,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        _out: &mut [f64],
    ) -> Result<(), EvalError> {
        Ok(())
    }
}

/// Discrete modes, events and known-time discontinuities; shared by the ODE and DAE forms.
pub trait HybridModel {
    /// Number of switching functions in the current mode (may change with the mode).
    fn num_switches(&self) -> usize {
        0
    }
    /// Name and direction of switching function `i` of the current mode.
    fn switch_info(&self, i: usize) -> SwitchInfo {
        SwitchInfo {
            name: format!("g{i}"),
            direction: Direction::Falling,
        }
    }
    /// Short label of the current mode, for reports (e.g. `"ws1:L2pt R1pt | ws2:..."`).
    fn mode_label(&self) -> String {
        String::from("continuous")
    }
    /// Which component owns switching function `i` of the current mode, if the model numbers
    /// its components (default: none).
    fn switch_owner(&self, _i: usize) -> Option<SwitchOwner> {
        None
    }
    /// The discrete mode of each component, in the numbering of [`SwitchOwner::component`]
    /// (default: empty, a model without numbered components).
    fn component_modes(&self) -> Vec<u32> {
        Vec::new()
    }
    /// Apply the transition for the switching functions in `fired` (indices into the
    /// current mode's list), at time `t`, possibly resetting or projecting the state.
    ///
    /// Driver contract (see the crate docs): after a transition that changed the mode or the
    /// state, the driver re-initialises the solver (IDA: with a consistent-IC computation) and
    /// evaluates the new mode's guards at the same instant; any guard that "demands a change"
    /// (judged at the look-ahead point `t + tau`, see `Options::guard_lookahead`) triggers a
    /// further, chained call. A transition that reports neither change ends the event
    /// iteration.
    ///
    /// **Empty `fired`: jump conditions at a stop time.** For a model whose
    /// [`HybridModel::jumps_at_stop_times`] is `true`, at every time from
    /// [`HybridModel::stop_times`] the driver first calls `transition` with an empty `fired`
    /// list, before any guard is examined (otherwise `fired` is never empty). The model applies there the jump conditions of its
    /// known discontinuity, if it has any (e.g. velocities measured relative to a moving frame
    /// whose angular velocity jumps at a track kink), and reports `state_changed`; the
    /// default, like most models, changes nothing. The driver records a state change as an
    /// event of kind `StopTime` with no guards.
    fn transition(
        &mut self,
        _t: f64,
        _fired: &[usize],
        _state: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        Ok(Transition {
            mode_changed: false,
            state_changed: false,
            note: None,
        })
    }
    /// Step-size class of the current mode for fixed-step schemes that change step with the
    /// mode (the 1983 scheme: class 0 = no flange contact, 0.75 ms; class 1 = flange contact,
    /// 0.5 ms). Variable-step solvers ignore it.
    fn mode_class(&self) -> usize {
        0
    }
    /// Times in `(t0, t1]` at which the model has known discontinuities (e.g. track section
    /// ends). The driver integrates exactly to each, calls [`HybridModel::transition`] with an
    /// empty `fired` list if the model has jump conditions
    /// ([`HybridModel::jumps_at_stop_times`]), re-initialises the solver there, and calls
    /// `transition` with guards only if a guard demands a change just after it (a guard that
    /// is already violated *at* the stop time is reported as an ordinary state event there).
    /// Queried at the start and after every event or stop.
    fn stop_times(&self, _t0: f64, _t1: f64) -> Vec<f64> {
        Vec::new()
    }
    /// Whether the model has jump conditions at its stop times, i.e. wants
    /// [`HybridModel::transition`] called with an empty `fired` list there. Default `false`.
    fn jumps_at_stop_times(&self) -> bool {
        false
    }
}

/// Inside an `impl HybridModel for Wrapper` block: forward every query of [`HybridModel`]
/// (`num_switches`, `switch_info`, `mode_label`, `switch_owner`, `component_modes`, `mode_class`, `stop_times`,
/// `jumps_at_stop_times`) to the wrapped model `self.$inner`, leaving `transition` (the one
/// method that wrappers adapt: converting the state, refreshing a cache) to the block.
#[macro_export]
macro_rules! forward_hybrid_queries {
    ($inner:ident) => {
        fn num_switches(&self) -> usize {
            self.$inner.num_switches()
        }
        fn switch_info(&self, i: usize) -> $crate::SwitchInfo {
            self.$inner.switch_info(i)
        }
        fn mode_label(&self) -> String {
            self.$inner.mode_label()
        }
        fn switch_owner(&self, i: usize) -> Option<$crate::SwitchOwner> {
            self.$inner.switch_owner(i)
        }
        fn component_modes(&self) -> Vec<u32> {
            self.$inner.component_modes()
        }
        fn mode_class(&self) -> usize {
            self.$inner.mode_class()
        }
        fn stop_times(&self, t0: f64, t1: f64) -> Vec<f64> {
            self.$inner.stop_times(t0, t1)
        }
        fn jumps_at_stop_times(&self) -> bool {
            self.$inner.jumps_at_stop_times()
        }
    };
}

/// A hybrid model in ODE form: [`OdeModel`] and [`HybridModel`] together, as one trait so
/// that it can be passed as `&mut dyn HybridOdeModel` (the integrators accept any such model,
/// sized or not). Implemented for every type that implements both.
pub trait HybridOdeModel: OdeModel + HybridModel {}

impl<T: OdeModel + HybridModel + ?Sized> HybridOdeModel for T {}
