//! Elastic wheel/rail normal contact: the normal force of each contact patch follows from the
//! penetration of wheel into rail (Hertz), so a wheel can unload, lift off, fly and land.

pub mod geometry;

pub use geometry::{ConicalGap, ElasticGeometry, GapPoint};
