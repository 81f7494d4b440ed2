//! The contract between a hybrid ODE/DAE model and the integrators that solve it, kept apart
//! from the integrators themselves so that a model crate (the multibody core) builds and
//! tests without compiling SUNDIALS. Nothing here knows about bodies, rails or any solver:
//! [`system`] defines what a model is ([`OdeModel`], [`DaeModel`], [`HybridModel`]), how its
//! callbacks fail ([`EvalError`]) and how the driver changes its modes ([`Transition`]);
//! `dycurv-solvers` implements RK4, CVODE and IDA against it and re-exports all of it.
#![warn(missing_docs)]

pub mod system;
pub mod vector_state;

pub use system::*;
pub use vector_state::clear_upper_vector_state;
