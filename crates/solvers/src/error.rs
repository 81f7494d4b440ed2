//! Error types of a simulation run.

use crate::sundials::SundialsError;
use crate::system::EvalError;

/// Why a run stopped early. Carried inside [`SolverError`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ErrorKind {
    /// An option, initial value or model dimension is unusable.
    #[error("invalid input `{field}`: {reason}")]
    InvalidInput {
        /// The offending field, e.g. `"Options::rtol"` or `"x0[3]"`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A SUNDIALS function returned a failure flag.
    #[error("{error}{}", last_model_error.as_ref().map(|e| format!(" (last model report: {e})")).unwrap_or_default())]
    Sundials {
        /// The flag, its name, the function and the time.
        error: Box<SundialsError>,
        /// The last recoverable failure the model reported before SUNDIALS gave up, if any.
        last_model_error: Option<EvalError>,
    },
    /// A model callback returned [`EvalError::Fatal`] (or a recoverable error a fixed-step
    /// scheme cannot retry).
    #[error("model callback `{callback}` failed: {error}")]
    Model {
        /// Which callback, e.g. `"rhs"`, `"transition"`.
        callback: &'static str,
        /// What the model reported.
        error: EvalError,
    },
    /// A model callback panicked; the panic was caught (it never crossed the C boundary).
    #[error("model callback `{callback}` panicked: {message}")]
    Panic {
        /// Which callback.
        callback: &'static str,
        /// The panic message.
        message: String,
    },
    /// A model callback produced NaN or infinity, or did not write an output component (outputs
    /// are pre-filled with NaN).
    #[error("model callback `{callback}` produced a non-finite value (or left it unwritten) in component {index}")]
    NonFinite {
        /// Which callback.
        callback: &'static str,
        /// Index of the first non-finite component.
        index: usize,
    },
    /// The event iteration at one instant did not settle.
    #[error("event iteration did not settle after {limit} transitions; guards still demanding a change: {}", guards.join(", "))]
    EventIteration {
        /// The configured limit ([`crate::Options::max_event_iterations`]).
        limit: usize,
        /// Names of the switching functions that still demanded a transition.
        guards: Vec<String>,
    },
    /// Too many events in a short time window.
    #[error("chattering: {count} events within {window:e} s; guards involved: {}", guards.join(", "))]
    Chattering {
        /// Number of events in the window.
        count: usize,
        /// Window length (s).
        window: f64,
        /// Names of the switching functions that fired in the window (deduplicated).
        guards: Vec<String>,
    },
    /// The step budget [`crate::Options::max_steps`] is exhausted (fixed-step scheme; CVODE and
    /// IDA report `CV_TOO_MUCH_WORK` / `IDA_TOO_MUCH_WORK`).
    #[error("step budget of {max_steps} steps exhausted")]
    MaxSteps {
        /// The budget.
        max_steps: u64,
    },
    /// The work per simulated second exceeded [`crate::Options::max_steps_per_second`]: the
    /// step size collapsed (or the model is so stiff that the solver creeps).
    #[error("work limit: {steps} steps in {elapsed:.3e} s of simulated time, more than {limit:e} steps per simulated second (mean step {mean_step:.3e} s)")]
    StepRate {
        /// Steps taken.
        steps: u64,
        /// Simulated time elapsed (s).
        elapsed: f64,
        /// The limit (steps per simulated second).
        limit: f64,
        /// Mean step over the run so far (s).
        mean_step: f64,
    },
    /// The solver took many steps without advancing time (step size below round-off), e.g.
    /// because the model fails just beyond some time whatever the step.
    #[error("solver stalled: {steps} steps without advancing t{}", last_model_error.as_ref().map(|e| format!(" (last model report: {e})")).unwrap_or_default())]
    Stalled {
        /// Steps taken without progress.
        steps: u64,
        /// The last recoverable failure the model reported, if any.
        last_model_error: Option<EvalError>,
    },
    /// The chosen solver cannot integrate this form of the model.
    #[error("{solver} cannot integrate the {form} form of a model")]
    Unsupported {
        /// The solver's name.
        solver: &'static str,
        /// `"DAE"` or `"ODE"`.
        form: &'static str,
    },
    /// The RK4 step table does not cover the model's mode class.
    #[error("the RK4 step table has {len} entries but the model reports mode class {class}")]
    StepClass {
        /// Table length.
        len: usize,
        /// Class reported by [`crate::HybridModel::mode_class`].
        class: usize,
    },
}

/// A failed run: where (time, mode, state) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{kind} (t = {t:e} s, mode `{mode}`)")]
pub struct SolverError {
    /// Time of the failure (s): the solver time, or the time a failing callback was called at.
    pub t: f64,
    /// Label of the discrete mode at the failure ([`crate::HybridModel::mode_label`]).
    pub mode: String,
    /// The offending state: the argument of a failing callback when a callback failed, else the
    /// solver's last state (for IDA: `y`).
    pub state: Vec<f64>,
    /// The cause.
    pub kind: ErrorKind,
}
