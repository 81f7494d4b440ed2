//! Generic multibody core: rigid bodies whose small displacements are measured in a moving
//! reference frame, markers, force elements, couplings and element-owned states and algebraic
//! variables, assembled into an ODE `x' = f(t, x)` or a DAE `F(t, y, y') = 0`.
//!
//! Nothing here knows about rails: a path is any [`Path`]; a wheel/rail contact is one
//! [`ConstraintElement`] among others, supplied by a plug-in crate.
#![warn(missing_docs)]

pub mod assembly;
pub mod body;
pub mod element;
pub mod elements;
pub mod equilibrium;
pub mod error;
pub mod linear;
pub mod model;
pub mod model_def;
pub mod path;
pub mod spring_slider;
pub mod units;

pub use assembly::{consistent_dae_start, JacobianMode, MbsSystem};
pub use body::{BodyDef, CouplingDef, CouplingTerm, Dir, Marker, MarkerDef};
pub use element::{
    apply_along, apply_force, apply_moment, relative_along, Algebraic, BodyKin, BodyLoads,
    ConstraintElement, ConstraintLayout, ElementSwitch, EvalCtx, ForceElement, OutputChannel,
    Quantity, RelFrame, StationFrame,
};
pub use error::ModelError;
pub use model::{EvalOut, Model, ModelBuilder, STANDARD_GRAVITY};
pub use path::{CircularPath, Path, RateJump, SpeedProfile, StraightPath};
pub use spring_slider::{SpringSlider, SpringSliderDef};
