//! Time integrators for hybrid ODE/DAE models: fixed-step RK4 and SUNDIALS CVODE/IDA with
//! root-finding events. Nothing here knows about rails or bodies; see [`system`] (from
//! `dycurv-hybrid`) for the contract a model implements.
//!
//! # Overview
//! - A model implements [`OdeModel`] (for RK4, CVODE, and IDA through the residual
//!   `x' - f(t, x)`) and/or [`DaeModel`] (IDA), plus [`HybridModel`] for its discrete modes.
//! - [`Solver`] picks the integrator; [`Options`] holds tolerances, step limits, output and event
//!   settings; [`Solver::simulate_ode`] / [`Solver::simulate_dae`] run the hybrid driver and
//!   return a [`SimResult`] holding the sampled [`Trajectory`], every [`EventRecord`], the
//!   [`Stats`] and, if the run stopped early, the [`SolverError`] (time, mode, state, cause).
//! - SUNDIALS 7.1.1 is vendored by `sundials-sys` 0.6; [`sundials`] is the small safe layer
//!   (context per solver, owned vectors, dense matrix and linear solver, typed flag errors).
//! - Model callbacks never unwind into C: panics are caught and reported as
//!   [`ErrorKind::Panic`]; [`EvalError::Recoverable`] makes SUNDIALS retry with a smaller step
//!   (return value 1), [`EvalError::Fatal`] stops the run (return value -1).
//!
//! # Example: a bouncing ball
//! ```
//! use dycurv_solvers::*;
//!
//! /// Ball under gravity; the floor reverses the velocity with restitution 0.5.
//! struct Ball;
//! impl OdeModel for Ball {
//!     fn ode_dim(&self) -> usize { 2 }
//!     fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
//!         dx[0] = x[1];
//!         dx[1] = -9.81;
//!         Ok(())
//!     }
//!     fn ode_switches(&mut self, _t: f64, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
//!         g[0] = x[0]; // height above the floor; falls through zero at impact
//!         Ok(())
//!     }
//! }
//! impl HybridModel for Ball {
//!     fn num_switches(&self) -> usize { 1 }
//!     fn switch_info(&self, _i: usize) -> SwitchInfo {
//!         SwitchInfo { name: "floor".into(), direction: Direction::Falling }
//!     }
//!     fn transition(&mut self, _t: f64, _fired: &[usize], state: StateMut<'_>)
//!         -> Result<Transition, EvalError> {
//!         if let StateMut::Ode(x) = state { x[1] = -0.5 * x[1]; }
//!         Ok(Transition { mode_changed: false, state_changed: true, note: None })
//!     }
//! }
//!
//! let options = Options { t_end: 2.0, rtol: 1e-9, atol: Tolerance::Scalar(1e-12),
//!                         output_interval: Some(0.1), ..Options::default() };
//! let result = Solver::CvodeBdf.simulate_ode(&mut Ball, 0.0, &[1.0, 0.0], &options, None);
//! assert!(result.is_ok(), "{:?}", result.error);
//! // First impact after sqrt(2 h / g) s.
//! let t1 = (2.0_f64 / 9.81).sqrt();
//! assert!((result.events[0].t - t1).abs() < 1e-8);
//! assert_eq!(result.trajectory.times().last(), Some(&2.0));
//! ```
#![warn(missing_docs)]

mod cvode;
mod driver;
mod engine;
pub mod error;
mod ida;
pub mod options;
pub mod result;
mod rk4;
pub mod sundials;

/// The model contract ([`OdeModel`], [`DaeModel`], [`HybridModel`], ...), defined in
/// `dycurv-hybrid` so that model crates need not build SUNDIALS; re-exported here whole.
pub use dycurv_hybrid::system;
pub use dycurv_hybrid::vector_state;
pub use dycurv_hybrid::*;
pub use error::{ErrorKind, SolverError};
pub use options::{EventWindow, Options, Solver, StepSchedule, Tolerance};
pub use result::{EventKind, EventRecord, FiredGuard, SimResult, Stats, Trajectory};
