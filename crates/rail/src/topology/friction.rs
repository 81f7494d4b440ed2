//! The friction elements of an expanded vehicle and the smooth stand-ins analyses put in their
//! place: a steady-state solve takes a stick-slip slider at its banded-friction limit, a
//! linear stability analysis takes it stuck (its spring-damper) or every friction element
//! released. These work on the element kinds, for any vehicle, not on a vehicle's fields.

use super::expand::VehicleModel;
use dycurv_multibody::elements::{ElementDef, RelativeRate, RotationalDef, SpringDamperDef};
use dycurv_multibody::model_def::ElementSpec;
use dycurv_multibody::{Dir, MarkerDef};

impl VehicleModel {
    /// Whether the vehicle has a friction element (Coulomb friction or a stick-slip slider).
    pub fn has_friction(&self) -> bool {
        self.model.elements.iter().any(|e| {
            matches!(
                e,
                ElementSpec::Force(ElementDef::CoulombFriction(_)) | ElementSpec::SpringSlider(_)
            )
        })
    }

    /// Whether the vehicle has a stick-slip slider.
    pub fn has_sliders(&self) -> bool {
        self.model
            .elements
            .iter()
            .any(|e| matches!(e, ElementSpec::SpringSlider(_)))
    }

    /// Breakaway torque (N m) of the first yaw Coulomb friction element (the report's centre
    /// plates), if any.
    pub fn yaw_breakaway(&self) -> Option<f64> {
        self.model.elements.iter().find_map(|e| match e {
            ElementSpec::Force(ElementDef::CoulombFriction(d)) if d.axis == Dir::Yaw => {
                Some(d.breakaway)
            }
            _ => None,
        })
    }

    /// Rate scale `k_o / I` (1/s) of the first yaw Coulomb friction element: its band slope
    /// over the yaw inertia of the body it acts on (`to`).
    pub fn yaw_friction_band_rate(&self) -> Option<f64> {
        self.model.elements.iter().find_map(|e| match e {
            ElementSpec::Force(ElementDef::CoulombFriction(d)) if d.axis == Dir::Yaw => {
                let body = self.model.bodies.iter().find(|b| b.name == d.to)?;
                (body.inertia[2] > 0.0).then(|| d.band_slope / body.inertia[2])
            }
            _ => None,
        })
    }

    /// Every stick-slip slider replaced by Coulomb friction of its breakaway with a viscous
    /// band of `band_width` (rad/s or m/s) and the exact relative rate; whether there was one.
    pub fn sliders_as_banded_friction(&mut self, band_width: f64) -> bool {
        let mut any = false;
        for e in &mut self.model.elements {
            if let ElementSpec::SpringSlider(d) = e {
                *e = ElementSpec::Force(ElementDef::CoulombFriction(
                    dycurv_multibody::elements::CoulombDef {
                        name: d.name.clone(),
                        from: d.from.clone(),
                        to: d.to.clone(),
                        axis: d.axis,
                        breakaway: d.breakaway,
                        band_slope: d.breakaway / band_width,
                        locate_kinks: true,
                        rate: RelativeRate::Exact,
                    },
                ));
                any = true;
            }
        }
        any
    }

    /// Every stick-slip slider replaced by its spring-damper (stuck: the slider's own state,
    /// constant while stuck, would only add a zero eigenvalue).
    pub fn sliders_stuck(&mut self) {
        for e in &mut self.model.elements {
            if let ElementSpec::SpringSlider(d) = e {
                *e = ElementSpec::Force(if d.axis.is_rotation() {
                    ElementDef::RotationalSpringDamper(RotationalDef {
                        name: d.name.clone(),
                        from: d.from.clone(),
                        to: d.to.clone(),
                        axis: d.axis,
                        k: d.stiffness,
                        c: d.damping,
                    })
                } else {
                    let mut k = [0.0; 3];
                    let mut c = [0.0; 3];
                    k[d.axis.index()] = d.stiffness;
                    c[d.axis.index()] = d.damping;
                    let at = |body: &str| MarkerDef {
                        body: body.into(),
                        pos: [0.0; 3],
                    };
                    ElementDef::SpringDamper(SpringDamperDef {
                        name: d.name.clone(),
                        from: at(&d.from),
                        to: at(&d.to),
                        k,
                        c,
                        preload: [0.0; 3],
                        d0: [0.0; 3],
                    })
                });
            }
        }
    }

    /// Every friction element (Coulomb friction and stick-slip sliders) removed.
    pub fn release_friction(&mut self) {
        self.model.elements.retain(|e| {
            !matches!(
                e,
                ElementSpec::Force(ElementDef::CoulombFriction(_)) | ElementSpec::SpringSlider(_)
            )
        });
    }
}
