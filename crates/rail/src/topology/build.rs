//! Building an expanded vehicle: its model description with a contact element per wheelset,
//! assembled by the core through a registry that holds the rail crate's contact kind, and
//! the typed handles of its parts.

use super::contact::{ContactFactory, ContactParams, CONTACT_KIND};
use super::expand::VehicleModel;
use super::file::Role;
use crate::vehicle::{BuildOptions, ContactKind, VehicleParts};
use crate::wheel_rail_contact::{nadal_limit, steepest_contact_angle, Side, WheelsetGeometry};
use dycurv_multibody::elements::ElementDef;
use dycurv_multibody::model_def::{ElementHandle, ElementSpec, PluginElement};
use dycurv_multibody::{Model, ModelBuilder, ModelError, Path, SpeedProfile};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Why an expanded vehicle could not be built.
#[derive(Debug)]
pub enum BuildError {
    /// The contact geometry of a wheelset type is missing or unusable.
    Geometry(String),
    /// The core refused the model.
    Model(ModelError),
}

/// The contact parameters of wheelset `body` of type `kind` as a RON value.
fn contact_value(p: &ContactParams) -> ron::Value {
    let mut m = ron::Map::new();
    m.insert(
        ron::Value::String("body".into()),
        ron::Value::String(p.body.clone()),
    );
    m.insert(
        ron::Value::String("type".into()),
        ron::Value::String(p.kind.clone()),
    );
    ron::Value::Map(m)
}

/// Build `vm` travelling along `track` at `speed`, its origin at arc length `s0` at t = 0,
/// with the prepared contact geometry of each wheelset type.
pub fn build(
    vm: &VehicleModel,
    geometries: &BTreeMap<String, Arc<dyn WheelsetGeometry>>,
    track: Arc<dyn Path>,
    speed: SpeedProfile,
    s0: f64,
    opts: &BuildOptions,
) -> Result<(Model, VehicleParts), BuildError> {
    let mut def = vm.model.clone();
    if !opts.locate_friction_kinks {
        for e in &mut def.elements {
            if let ElementSpec::Force(ElementDef::CoulombFriction(d)) = e {
                d.locate_kinks = false;
            }
        }
    }
    for w in &vm.wheelsets {
        def.elements.push(ElementSpec::Plugin(PluginElement {
            name: format!("{}.contact", w.body),
            kind: CONTACT_KIND.into(),
            params: contact_value(&ContactParams {
                body: w.body.clone(),
                kind: w.kind.clone(),
            }),
        }));
    }
    // the weight the wheelsets carry: their own and that of every body whose height is free
    // or coupled (a body fixed vertically, such as a frame moving with the track, is carried
    // by the track frame, not by the wheels)
    let carried = |b: &dycurv_multibody::BodyDef| {
        vm.wheelsets.iter().any(|w| w.body == b.name)
            || b.dofs.contains(&dycurv_multibody::Dir::Z)
            || b.couplings
                .iter()
                .any(|c| c.dir == dycurv_multibody::Dir::Z)
    };
    let total_weight = vm.gravity
        * def
            .bodies
            .iter()
            .filter(|b| carried(b))
            .map(|b| b.mass)
            .sum::<f64>();
    let registry = ContactFactory::new(
        &vm.wheelset_types,
        geometries,
        vm.rail_stiffness,
        vm.rail_damping,
        total_weight / (2.0 * vm.wheelsets.len() as f64),
        opts.gauge.clone(),
    )
    .map_err(BuildError::Geometry)?
    .registry();
    let builder = ModelBuilder::new(track, speed, s0).gravity(vm.gravity);
    let built = def.build(builder, &registry).map_err(BuildError::Model)?;
    let body = |n: &str| {
        built
            .body(n)
            .expect("every body of the description is built")
    };
    let frames: Vec<&str> = vm
        .roles
        .iter()
        .filter(|(_, r)| *r == Role::Frame)
        .map(|(n, _)| n.as_str())
        .collect();
    let contacts: Vec<usize> = vm
        .wheelsets
        .iter()
        .map(|w| match built.element(&format!("{}.contact", w.body)) {
            Some(ElementHandle::Constraint(i)) => i,
            _ => unreachable!("the contact of every wheelset is a constraint element"),
        })
        .collect();
    let lead = &vm.wheelsets[0];
    let geometry = geometries
        .get(&lead.kind)
        .ok_or_else(|| BuildError::Geometry(format!("no geometry for {:?}", lead.kind)))?;
    let radius = |kind: &str| -> Result<f64, BuildError> {
        geometries
            .get(kind)
            .ok_or_else(|| BuildError::Geometry(format!("no geometry for {kind:?}")))?
            .nominal_radius()
            .map_err(|e| BuildError::Geometry(e.0))
    };
    let gamma_max =
        Side::BOTH.map(|side| steepest_contact_angle(geometry.as_ref(), side).unwrap_or(0.0));
    let mu_flange = vm.wheelset_types[&lead.kind].mu_flange;
    let mu_tread = vm.wheelset_types[&lead.kind].mu_tread;
    let parts = VehicleParts {
        carbody: vm
            .roles
            .iter()
            .find(|(_, r)| *r == Role::Carbody)
            .map(|(n, _)| body(n)),
        trucks: frames.iter().map(|n| body(n)).collect(),
        truck_names: frames.iter().map(|n| n.to_string()).collect(),
        wheelsets: vm.wheelsets.iter().map(|w| body(&w.body)).collect(),
        wheelset_names: vm.wheelsets.iter().map(|w| w.body.clone()).collect(),
        wheelset_stations: vm.wheelsets.iter().map(|w| w.station).collect(),
        wheel_radius: vm
            .wheelsets
            .iter()
            .map(|w| radius(&w.kind))
            .collect::<Result<_, _>>()?,
        contact_components: contacts
            .iter()
            .map(|&i| built.model.constraint_component(i))
            .collect(),
        contact_kinds: vm
            .wheelsets
            .iter()
            .map(|w| {
                if vm.wheelset_types[&w.kind].elastic.is_some() {
                    ContactKind::Elastic
                } else {
                    ContactKind::Rigid
                }
            })
            .collect(),
        contacts,
        truck_of_wheelset: vm
            .wheelsets
            .iter()
            .map(|w| {
                w.frame
                    .as_ref()
                    .and_then(|f| frames.iter().position(|n| n == f))
            })
            .collect(),
        r0: radius(&lead.kind)?,
        flange_clearance: geometry.flange_clearance(Side::Left),
        gravity: vm.gravity,
        steepest_contact_angle: gamma_max,
        nadal_limit: gamma_max.map(|gm| nadal_limit(gm, mu_flange)),
        weinstock_limit: gamma_max.map(|gm| nadal_limit(gm, mu_flange) + mu_tread),
    };
    Ok((built.model, parts))
}
