//! What a run returns: samples, events, statistics and the failure, if any.

use std::time::Duration;

use crate::error::SolverError;

/// Sampled trajectory, stored flat: sample `i` is `(times()[i], state(i))`, and for IDA also
/// `derivative(i)`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    dim: usize,
    t: Vec<f64>,
    y: Vec<f64>,
    yp: Option<Vec<f64>>,
}

impl Trajectory {
    pub(crate) fn new(dim: usize, with_derivative: bool) -> Self {
        Trajectory {
            dim,
            t: Vec::new(),
            y: Vec::new(),
            yp: with_derivative.then(Vec::new),
        }
    }

    pub(crate) fn push(&mut self, t: f64, y: &[f64], yp: Option<&[f64]>) {
        self.t.push(t);
        self.y.extend_from_slice(y);
        if let Some(store) = &mut self.yp {
            match yp {
                Some(d) => store.extend_from_slice(d),
                None => store.extend(std::iter::repeat_n(f64::NAN, self.dim)),
            }
        }
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// State of sample `i` (ODE: `x`; IDA: `y`). Panics if `i >= len()`.
    pub fn state(&self, i: usize) -> &[f64] {
        &self.y[i * self.dim..(i + 1) * self.dim]
    }

    /// Derivative `y'` of sample `i` (IDA runs only; `None` for RK4/CVODE).
    pub fn derivative(&self, i: usize) -> Option<&[f64]> {
        self.yp
            .as_ref()
            .map(|d| &d[i * self.dim..(i + 1) * self.dim])
    }

    /// Time history of component `j` (a copy).
    pub fn component(&self, j: usize) -> Vec<f64> {
        (0..self.len()).map(|i| self.y[i * self.dim + j]).collect()
    }

    /// Iterate over `(t, state)`.
    pub fn iter(&self) -> impl Iterator<Item = (f64, &[f64])> + '_ {
        self.t
            .iter()
            .copied()
            .zip(self.y.chunks_exact(self.dim.max(1)))
    }
}

/// What triggered an event record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// Event iteration at the start time (a guard already demanded a change).
    Initial,
    /// A switching function crossed zero (found by root finding or RK4 localisation).
    State,
    /// A known discontinuity time from [`crate::HybridModel::stop_times`], after which a guard
    /// demanded a change.
    StopTime,
    /// A transition chained inside the event iteration (a guard of the new mode demanded a
    /// further change at the same instant).
    Chained,
}

/// A switching function that fired.
#[derive(Debug, Clone, PartialEq)]
pub struct FiredGuard {
    /// Index in the mode's switching-function list.
    pub index: usize,
    /// Its name ([`crate::SwitchInfo::name`]).
    pub name: String,
    /// The component that owns it, in the model's numbering ([`crate::HybridModel::switch_owner`]).
    pub owner: Option<crate::SwitchOwner>,
}

/// One call of [`crate::HybridModel::transition`].
#[derive(Debug, Clone, PartialEq)]
pub struct EventRecord {
    /// Event time (s).
    pub t: f64,
    /// What triggered it.
    pub kind: EventKind,
    /// The switching functions passed to `transition` (indices refer to `mode_before`).
    pub guards: Vec<FiredGuard>,
    /// Mode label before the transition.
    pub mode_before: String,
    /// Mode label after the transition.
    pub mode_after: String,
    /// Each component's mode before the transition ([`crate::HybridModel::component_modes`];
    /// empty for a model without numbered components).
    pub modes_before: Vec<u32>,
    /// Each component's mode after the transition.
    pub modes_after: Vec<u32>,
    /// The model's note ([`crate::Transition::note`]).
    pub note: Option<String>,
    /// Whether the mode changed.
    pub mode_changed: bool,
    /// Whether the state was reset.
    pub state_changed: bool,
    /// Iteration number within the event instant (0 = the triggering transition).
    pub iteration: usize,
    /// State just before the transition (ODE `x`; IDA `y`).
    pub state_before: Vec<f64>,
    /// State just after the transition (for IDA before the consistent-IC computation).
    pub state_after: Vec<f64>,
}

/// Run statistics, accumulated over all segments between re-initialisations.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Stats {
    /// Internal steps taken.
    pub steps: u64,
    /// Every call of `rhs` (ODE) or `residual` (DAE), counted in the callbacks: integration,
    /// difference-quotient Jacobians, consistent-IC iterations, Jacobian probes, look-ahead.
    pub rhs_evals: u64,
    /// Of `rhs_evals`, the calls SUNDIALS reports as spent on difference-quotient Jacobians.
    pub rhs_evals_jacobian: u64,
    /// Jacobian evaluations (analytic or difference quotient).
    pub jacobian_evals: u64,
    /// Whether the model's analytic Jacobian is used.
    pub analytic_jacobian: bool,
    /// Linear-solver setups (factorisations).
    pub linear_setups: u64,
    /// Local error-test failures.
    pub error_test_failures: u64,
    /// Nonlinear (Newton) iterations.
    pub nonlinear_iterations: u64,
    /// Nonlinear convergence failures.
    pub nonlinear_conv_failures: u64,
    /// Switching-function evaluations (root finding, localisation, event iteration).
    pub switch_evals: u64,
    /// Transitions applied (event records).
    pub events: u64,
    /// Solver re-initialisations (after events and at stop times).
    pub reinits: u64,
    /// Roots reported by the solver but discarded because the guard does not demand a change at
    /// the look-ahead time (a repeat of a root just handled).
    pub suppressed_roots: u64,
    /// Consistent-initial-condition computations (IDA).
    pub calc_ic_calls: u64,
    /// Wall-clock time of the run.
    pub wall_time: Duration,
}

impl Stats {
    pub(crate) fn add_solver_counters(&mut self, o: &Stats) {
        self.steps += o.steps;
        self.rhs_evals_jacobian += o.rhs_evals_jacobian;
        self.jacobian_evals += o.jacobian_evals;
        self.linear_setups += o.linear_setups;
        self.error_test_failures += o.error_test_failures;
        self.nonlinear_iterations += o.nonlinear_iterations;
        self.nonlinear_conv_failures += o.nonlinear_conv_failures;
    }
}

/// Result of a run. Everything up to a failure is kept: check [`SimResult::error`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult {
    /// Name of the solver ([`crate::Solver::name`]).
    pub solver: &'static str,
    /// Samples: the start, the output grid, extra output times and the end (or the failure).
    pub trajectory: Trajectory,
    /// Every transition applied, in order.
    pub events: Vec<EventRecord>,
    /// Statistics.
    pub stats: Stats,
    /// `None` when `t_end` was reached.
    pub error: Option<SolverError>,
    /// Time reached (s): `t_end`, or the last good time before a failure.
    pub t_final: f64,
    /// State at `t_final`.
    pub final_state: Vec<f64>,
    /// Derivative at `t_final` (IDA only).
    pub final_derivative: Option<Vec<f64>>,
    /// Mode label at `t_final`.
    pub final_mode: String,
}

impl SimResult {
    /// Whether the run reached `t_end`.
    pub fn is_ok(&self) -> bool {
        self.error.is_none()
    }

    /// `Ok(self)` when the run reached `t_end`, else the error.
    pub fn into_result(self) -> Result<SimResult, SolverError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self),
        }
    }
}
