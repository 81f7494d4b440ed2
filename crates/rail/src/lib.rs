//! Rail plug-in for the dycurv multibody core: track geometry (implementing the core's moving
//! reference path), wheel and rail profiles, the contact-geometry preprocessor, creep laws and
//! contact work, and the vehicle elements (wheelset contact on flexible rails, steering
//! linkages) that plug into the core's model.
#![warn(missing_docs)]

pub mod contact_geometry;
pub mod creep;
pub mod elastic_contact;
pub mod irregular_track;
pub mod plausibility;
pub mod profile;
pub mod ron_source;
pub mod simpack;
pub mod text;
pub mod topology;
pub mod track;
pub mod vehicle;
pub mod wheel_rail_contact;
