//! A model as a value: its bodies and elements described as data ([`ModelDef`]), element
//! kinds that plug-in crates add through a [`Registry`], and one build step that turns the
//! description into a [`Model`] and the typed handles of its elements ([`BuiltModel`]).
//!
//! The description holds everything the core's library offers by its own types (bodies with
//! their free, coupled or fixed directions, spring-dampers, bushings, friction, table
//! springs, bump stops, linear-combination linkages, stick-slip sliders) and, for every other
//! kind, a [`PluginElement`]: a kind name and its parameters as a RON value. The core knows
//! nothing of what a plug-in kind means; the plug-in registers an [`ElementFactory`] under the
//! kind's name, and the build looks it up. An unknown kind is a named error listing the
//! registered ones.
//!
//! All quantities of a `ModelDef` are SI. A file format that declares another unit system
//! converts at load, before the description exists, so that building never converts.
//!
//! ```
//! use dycurv_multibody::model_def::{ElementSpec, ModelDef, Registry};
//! use dycurv_multibody::elements::{ElementDef, SpringDamperDef};
//! use dycurv_multibody::{BodyDef, Dir, MarkerDef, ModelBuilder, SpeedProfile, StraightPath};
//! use std::sync::Arc;
//!
//! let body = |name: &str, mass: f64, dofs: Vec<Dir>| BodyDef {
//!     name: name.into(), mass, inertia: [1.0; 3], station: 0.0, height: 0.0, dofs,
//!     spin: false, couplings: vec![],
//! };
//! let at = |body: &str| MarkerDef { body: body.into(), pos: [0.0; 3] };
//! let def = ModelDef {
//!     bodies: vec![body("ground", 1.0, vec![]), body("mass", 2.0, vec![Dir::Y])],
//!     elements: vec![ElementSpec::Force(ElementDef::SpringDamper(SpringDamperDef {
//!         name: "spring".into(), from: at("ground"), to: at("mass"),
//!         k: [0.0, 800.0, 0.0], c: [0.0; 3], preload: [0.0; 3], d0: [0.0; 3],
//!     }))],
//! };
//! let builder = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
//! let built = def.build(builder, &Registry::new()).unwrap();
//! assert_eq!(built.model.nq(), 1);
//! assert!(built.element("spring").is_some());
//! ```

use crate::body::BodyDef;
use crate::element::{ConstraintElement, ForceElement};
use crate::elements::ElementDef;
use crate::error::ModelError;
use crate::model::{Model, ModelBuilder};
use crate::spring_slider::{SpringSlider, SpringSliderDef};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A model described as a value: bodies and elements, in SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelDef {
    /// The bodies, in the order their states are laid out.
    pub bodies: Vec<BodyDef>,
    /// The elements acting between them, in the order they are built.
    #[serde(default)]
    pub elements: Vec<ElementSpec>,
}

/// One element of a [`ModelDef`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ElementSpec {
    /// A force element of the core's library.
    Force(ElementDef),
    /// A stick-slip friction element (a spring in series with a Coulomb slider; a constraint
    /// element with its own state).
    SpringSlider(SpringSliderDef),
    /// An element of a kind registered by a plug-in.
    Plugin(PluginElement),
}

impl ElementSpec {
    /// The element's name.
    pub fn name(&self) -> &str {
        match self {
            ElementSpec::Force(d) => d.name(),
            ElementSpec::SpringSlider(d) => &d.name,
            ElementSpec::Plugin(p) => &p.name,
        }
    }
}

/// An element of a kind the core does not know: its registered kind and its parameters, as
/// the file wrote them (in SI), for the kind's [`ElementFactory`] to read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PluginElement {
    /// Name, unique among the model's elements.
    pub name: String,
    /// Kind, as registered in the [`Registry`].
    pub kind: String,
    /// Parameters, read by the kind's factory.
    #[serde(default = "unit_value")]
    pub params: ron::Value,
}

fn unit_value() -> ron::Value {
    ron::Value::Unit
}

/// An element built by a factory: a force element, or a constraint element (one that
/// prescribes directions, holds algebraic unknowns or states of its own).
pub enum BuiltElement {
    /// A force element.
    Force(Box<dyn ForceElement>),
    /// A constraint element.
    Constraint(Box<dyn ConstraintElement>),
}

/// Builds the elements of one plug-in kind from their parameters.
pub trait ElementFactory: Send + Sync {
    /// Build the element `name` from `params` against the bodies already added to `builder`.
    /// A parameter that cannot be read is [`ModelError::Plugin`], naming the field.
    fn build(
        &self,
        name: &str,
        params: &ron::Value,
        builder: &ModelBuilder,
    ) -> Result<BuiltElement, ModelError>;
}

/// The element kinds a build can name: the core's own, plus those plug-ins registered.
#[derive(Clone, Default)]
pub struct Registry {
    kinds: BTreeMap<String, Arc<dyn ElementFactory>>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Registry")
            .field("kinds", &self.kinds.keys().collect::<Vec<_>>())
            .finish()
    }
}

impl Registry {
    /// A registry with no plug-in kinds.
    pub fn new() -> Self {
        Registry::default()
    }

    /// Register `factory` under `kind`. A kind registered twice is an error naming it (two
    /// plug-ins claiming one name would make a file mean different things).
    pub fn register(
        &mut self,
        kind: &str,
        factory: Arc<dyn ElementFactory>,
    ) -> Result<(), ModelError> {
        if kind.is_empty() || self.kinds.contains_key(kind) {
            return Err(ModelError::Duplicate {
                kind: "element kind",
                name: kind.to_string(),
            });
        }
        self.kinds.insert(kind.to_string(), factory);
        Ok(())
    }

    /// The registered kinds, sorted.
    pub fn kinds(&self) -> Vec<&str> {
        self.kinds.keys().map(String::as_str).collect()
    }

    fn factory(&self, item: &str, kind: &str) -> Result<&dyn ElementFactory, ModelError> {
        self.kinds
            .get(kind)
            .map(|f| f.as_ref())
            .ok_or_else(|| ModelError::UnknownElementKind {
                item: item.to_string(),
                kind: kind.to_string(),
                known: if self.kinds.is_empty() {
                    "none registered".to_string()
                } else {
                    self.kinds().join(", ")
                },
            })
    }
}

/// Where a built element sits in the [`Model`]: a typed handle, in place of its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ElementHandle {
    /// Index among the force elements ([`Model::n_forces`]).
    Force(usize),
    /// Index among the constraint elements ([`Model::constraint`],
    /// [`Model::constraint_mode`]).
    Constraint(usize),
}

/// A built model with the handle of every element and the index of every body.
pub struct BuiltModel {
    /// The model.
    pub model: Model,
    /// Body index of each body of the description, by name.
    pub bodies: BTreeMap<String, usize>,
    /// Handle of each element of the description, by name.
    pub elements: BTreeMap<String, ElementHandle>,
}

impl BuiltModel {
    /// Index of a body of the description.
    pub fn body(&self, name: &str) -> Option<usize> {
        self.bodies.get(name).copied()
    }
    /// Handle of an element of the description.
    pub fn element(&self, name: &str) -> Option<ElementHandle> {
        self.elements.get(name).copied()
    }
}

impl ModelDef {
    /// Add the bodies and elements to `builder` (which holds the path, the speed and
    /// gravity), building each plug-in element by its kind's factory in `registry`, and
    /// assemble the model. Bad data (an unknown body or kind, a duplicate name, an element
    /// between a body and itself, an invalid parameter) is a [`ModelError`] naming the item.
    pub fn build(
        &self,
        mut builder: ModelBuilder,
        registry: &Registry,
    ) -> Result<BuiltModel, ModelError> {
        let mut bodies = BTreeMap::new();
        for b in &self.bodies {
            let i = builder.add_body(b.clone());
            if bodies.insert(b.name.clone(), i).is_some() {
                return Err(ModelError::Duplicate {
                    kind: "body",
                    name: b.name.clone(),
                });
            }
        }
        let mut elements = BTreeMap::new();
        let mut n_forces = 0;
        for e in &self.elements {
            self_connection(e)?;
            let built = match e {
                ElementSpec::Force(d) => BuiltElement::Force(d.build(&builder)?),
                ElementSpec::SpringSlider(d) => {
                    BuiltElement::Constraint(Box::new(SpringSlider::new(d, &builder)?))
                }
                ElementSpec::Plugin(p) => registry
                    .factory(&p.name, &p.kind)?
                    .build(&p.name, &p.params, &builder)?,
            };
            let handle = match built {
                BuiltElement::Force(f) => {
                    builder.add_force(f);
                    n_forces += 1;
                    ElementHandle::Force(n_forces - 1)
                }
                BuiltElement::Constraint(c) => ElementHandle::Constraint(builder.add_constraint(c)),
            };
            if elements.insert(e.name().to_string(), handle).is_some() {
                return Err(ModelError::Duplicate {
                    kind: "element",
                    name: e.name().to_string(),
                });
            }
        }
        Ok(BuiltModel {
            model: builder.build()?,
            bodies,
            elements,
        })
    }
}

/// An element of the core's library whose two ends are on one body acts on nothing (its
/// deflection is identically zero): refused, as a file error.
fn self_connection(e: &ElementSpec) -> Result<(), ModelError> {
    let ends: Option<(&str, &str)> = match e {
        ElementSpec::Force(d) => d.bodies(),
        ElementSpec::SpringSlider(d) => Some((&d.from, &d.to)),
        ElementSpec::Plugin(_) => None,
    };
    match ends {
        Some((a, b)) if a == b => Err(ModelError::Structure {
            item: e.name().to_string(),
            reason: format!("connects body `{a}` to itself"),
        }),
        _ => Ok(()),
    }
}
