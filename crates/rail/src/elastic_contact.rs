//! Elastic wheel/rail normal contact: the normal force of each contact patch follows from the
//! penetration of wheel into rail (Hertz), so a wheel can unload, lift off, fly and land.

pub mod element;
pub mod file;
pub mod from_spec;
pub mod geometry;
pub mod hertz;
pub mod modes;
pub mod rsgeo_gap;

pub use element::{ElasticParams, ElasticWheelRail, RailVertical};
pub use geometry::{ConicalGap, ElasticGeometry, GapPoint, TabulatedPatch};
pub use hertz::{hunt_crossley, HertzLaw, PatchStiffness, ShapeTable};
pub use modes::{wheel_label, GuardKind, PatchGuard, PatchState};
pub use rsgeo_gap::RsgeoGeometry;
