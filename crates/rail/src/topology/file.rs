//! The vehicle topology file: the value a `Topology(...)` RON file deserialises into, in the
//! file's own units. [`super::expand()`] turns it into the SI [`super::VehicleModel`].

use crate::vehicle::{RailsDef, WheelsetDef};
use dycurv_multibody::elements::{
    BumpStopDef, BushingDef, CoulombDef, ElementDef, LinearCombinationDef, RotationalDef,
    SpringDamperDef, TableSpringDef,
};
use dycurv_multibody::units::UnitSystem;
use dycurv_multibody::{CouplingDef, Dir, SpringSliderDef};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What a body is in the vehicle: the program finds a vehicle's bogie frames, carbodies and
/// the rest by these roles (wheelsets are declared as wheelsets, see [`WheelsetEntry`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Role {
    /// An axle box (between a wheelset and its frame).
    AxleBox,
    /// A bogie (truck) frame: the wheelsets declared in the same assembly belong to it.
    Frame,
    /// A bolster.
    Bolster,
    /// A carbody.
    Carbody,
    /// Any other body (a reference frame, a ballast mass, a test rig).
    Other,
}

impl Role {
    /// The role's name as a file writes it.
    pub fn name(self) -> &'static str {
        match self {
            Role::AxleBox => "AxleBox",
            Role::Frame => "Frame",
            Role::Bolster => "Bolster",
            Role::Carbody => "Carbody",
            Role::Other => "Other",
        }
    }
}

/// A rigid body of a topology file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyEntry {
    /// Name, unique in the vehicle once placed (`{name}` stands for the placement's name).
    pub name: String,
    /// Role.
    pub role: Role,
    /// Mass (give this or `weight`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Weight (give this or `mass`); the mass is weight / gravity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<f64>,
    /// Moments of inertia about roll, pitch and yaw.
    pub inertia: [f64; 3],
    /// Station of the centre of mass ahead of the assembly's origin.
    #[serde(default)]
    pub station: f64,
    /// Height of the centre of mass above the top of rail.
    #[serde(default)]
    pub height: f64,
    /// Free directions (the others are fixed at zero or coupled).
    #[serde(default)]
    pub free: Vec<Dir>,
    /// Directions that follow a linear combination of other bodies' directions.
    #[serde(default)]
    pub couplings: Vec<CouplingDef>,
}

/// A wheelset: a body with lateral and yaw freedom, spin, and the wheel/rail contact of its
/// type, whose height and roll follow the contact geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelsetEntry {
    /// Local name (elements of the assembly refer to the wheelset by it; the built wheelset
    /// is named `ws1`, `ws2`, ... front to rear over the whole vehicle).
    pub name: String,
    /// Its type, a key of the file's `wheelset_types`.
    #[serde(rename = "type")]
    pub kind: String,
    /// Station ahead of the assembly's origin.
    pub station: f64,
    /// The bogie frame it belongs to (a body name), where that is not the one body with
    /// `role: Frame` of its own assembly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<String>,
}

/// An element of a topology file: every element of the core's library, with its markers on
/// named bodies, in the file's units. A marker's position is relative to its body's centre of
/// mass; on a body outside the assembly that declares the element, relative to the point of
/// that body at the assembly's origin station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ElementEntry {
    /// Linear spring-damper per axis with preload.
    SpringDamper(SpringDamperDef),
    /// Six-axis bushing.
    Bushing(BushingDef),
    /// Rotational spring-damper about one axis.
    RotationalSpringDamper(RotationalDef),
    /// Coulomb friction with a viscous band.
    CoulombFriction(CoulombDef),
    /// Nonlinear spring from a force-deflection table.
    TableSpring(TableSpringDef),
    /// Bump stop with clearance.
    BumpStop(BumpStopDef),
    /// Spring-damper on a linear combination of coordinates (steering linkages). In a file
    /// with `units: us`, each coefficient is converted from its term's direction to the first
    /// term's (a length for a rotation term in a translation combination), and `k`, `c`, `d0`
    /// take the first term's kind.
    LinearCombination(LinearCombinationDef),
    /// Stick-slip friction (a spring in series with a Coulomb slider).
    SpringSlider(SpringSliderDef),
}

impl ElementEntry {
    /// The element's name as written.
    pub fn name(&self) -> &str {
        match self {
            ElementEntry::SpringDamper(d) => &d.name,
            ElementEntry::Bushing(d) => &d.name,
            ElementEntry::RotationalSpringDamper(d) => &d.name,
            ElementEntry::CoulombFriction(d) => &d.name,
            ElementEntry::TableSpring(d) => &d.name,
            ElementEntry::BumpStop(d) => &d.name,
            ElementEntry::LinearCombination(d) => &d.name,
            ElementEntry::SpringSlider(d) => &d.name,
        }
    }
}

impl From<ElementDef> for ElementEntry {
    fn from(d: ElementDef) -> Self {
        match d {
            ElementDef::SpringDamper(d) => ElementEntry::SpringDamper(d),
            ElementDef::Bushing(d) => ElementEntry::Bushing(d),
            ElementDef::RotationalSpringDamper(d) => ElementEntry::RotationalSpringDamper(d),
            ElementDef::CoulombFriction(d) => ElementEntry::CoulombFriction(d),
            ElementDef::TableSpring(d) => ElementEntry::TableSpring(d),
            ElementDef::BumpStop(d) => ElementEntry::BumpStop(d),
            ElementDef::LinearCombination(d) => ElementEntry::LinearCombination(d),
        }
    }
}

/// A per-instance change of a placed assembly: an item of it replaced by this one of the
/// same (local) name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Replacement {
    /// A body.
    Body(BodyEntry),
    /// A wheelset.
    Wheelset(WheelsetEntry),
    /// An element.
    Element(ElementEntry),
}

/// An assembly placed at a station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    /// The assembly, a key of the file's `assemblies`.
    pub assembly: String,
    /// The instance's name (what `{name}` stands for inside it).
    pub name: String,
    /// Station of the assembly's origin ahead of the enclosing assembly's.
    pub station: f64,
    /// Items of this instance that differ from the assembly's.
    #[serde(default)]
    pub replace: Vec<Replacement>,
}

/// A reusable group of bodies, wheelsets, elements and placed sub-assemblies (a bogie: its
/// frame, wheelsets and primary suspension).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AssemblyDef {
    /// Bodies.
    #[serde(default)]
    pub bodies: Vec<BodyEntry>,
    /// Wheelsets.
    #[serde(default)]
    pub wheelsets: Vec<WheelsetEntry>,
    /// Elements.
    #[serde(default)]
    pub elements: Vec<ElementEntry>,
    /// Sub-assemblies.
    #[serde(default)]
    pub place: Vec<Placement>,
}

/// A vehicle topology file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(rename = "Topology")]
pub struct TopologyDef {
    /// Description.
    pub name: String,
    /// Unit system of every value in the file.
    pub units: UnitSystem,
    /// Gravitational acceleration in the file's units (standard gravity when absent).
    #[serde(default)]
    pub gravity: Option<f64>,
    /// Rails under every wheelset.
    pub rails: RailsDef,
    /// Wheelset types by name (mass, inertias, drive torque, profiles, contact and creep).
    pub wheelset_types: BTreeMap<String, WheelsetDef>,
    /// Reusable assemblies by name.
    #[serde(default)]
    pub assemblies: BTreeMap<String, AssemblyDef>,
    /// The vehicle's own bodies.
    #[serde(default)]
    pub bodies: Vec<BodyEntry>,
    /// The vehicle's own wheelsets.
    #[serde(default)]
    pub wheelsets: Vec<WheelsetEntry>,
    /// The vehicle's own elements.
    #[serde(default)]
    pub elements: Vec<ElementEntry>,
    /// Assemblies placed in the vehicle.
    #[serde(default)]
    pub place: Vec<Placement>,
}

impl TopologyDef {
    /// The vehicle's own contents as an assembly (the root of the placement tree).
    pub fn root(&self) -> AssemblyDef {
        AssemblyDef {
            bodies: self.bodies.clone(),
            wheelsets: self.wheelsets.clone(),
            elements: self.elements.clone(),
            place: self.place.clone(),
        }
    }
}
