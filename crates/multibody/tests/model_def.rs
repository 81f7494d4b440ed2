//! A model described as a value ([`ModelDef`], read here from RON text) builds into the same
//! dynamics as one assembled by hand, names plug-in element kinds through a [`Registry`], and
//! refuses bad descriptions with errors that name the item.

use dycurv_multibody::elements::{ElementDef, SpringDamperDef};
use dycurv_multibody::linear::linearise;
use dycurv_multibody::model_def::{
    BuiltElement, ElementFactory, ElementHandle, ModelDef, Registry,
};
use dycurv_multibody::{
    JacobianMode, MarkerDef, MbsSystem, ModelBuilder, ModelError, SpeedProfile, StraightPath,
};
use serde::Deserialize;
use std::sync::Arc;

fn builder() -> ModelBuilder {
    ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0)
}

/// Ground, two masses of 3 kg in a lateral chain on springs of 1200 N/m, and (as a plug-in
/// kind) a lateral spring of 600 N/m from the second mass to the ground.
const CHAIN: &str = r#"(
    bodies: [
        (name: "ground", mass: 1.0, inertia: (1.0, 1.0, 1.0)),
        (name: "m1", mass: 3.0, inertia: (1.0, 1.0, 1.0), dofs: [Y]),
        (name: "m2", mass: 3.0, inertia: (1.0, 1.0, 1.0), dofs: [Y]),
    ],
    elements: [
        Force(SpringDamper((name: "s1", from: (body: "ground", pos: (0, 0, 0)),
            to: (body: "m1", pos: (0, 0, 0)), k: (0, 1200, 0)))),
        Force(SpringDamper((name: "s2", from: (body: "m1", pos: (0, 0, 0)),
            to: (body: "m2", pos: (0, 0, 0)), k: (0, 1200, 0)))),
        Plugin((name: "anchor", kind: "GroundSpring", params: (body: "m2", k: 600.0))),
    ],
)"#;

/// A plug-in kind of the test: a lateral spring from a body to the ground body.
struct GroundSpring;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GroundSpringParams {
    body: String,
    k: f64,
}

impl ElementFactory for GroundSpring {
    fn build(
        &self,
        name: &str,
        params: &ron::Value,
        builder: &ModelBuilder,
    ) -> Result<BuiltElement, ModelError> {
        let p: GroundSpringParams =
            params
                .clone()
                .into_rust()
                .map_err(|e: ron::Error| ModelError::Plugin {
                    item: name.into(),
                    message: e.to_string(),
                })?;
        let at = |body: &str| MarkerDef {
            body: body.into(),
            pos: [0.0; 3],
        };
        let def = ElementDef::SpringDamper(SpringDamperDef {
            name: name.into(),
            from: at("ground"),
            to: at(&p.body),
            k: [0.0, p.k, 0.0],
            c: [0.0; 3],
            preload: [0.0; 3],
            d0: [0.0; 3],
        });
        Ok(BuiltElement::Force(def.build(builder)?))
    }
}

fn registry() -> Registry {
    let mut r = Registry::new();
    r.register("GroundSpring", Arc::new(GroundSpring)).unwrap();
    r
}

/// The chain's natural frequencies from the description equal those of the stiffness and
/// mass matrices written by hand: K = [[2k, -k], [-k, k + ka]], M = m I, so
/// w^2 = (3k + ka -+ sqrt((3k + ka)^2 - 4 (2k (k + ka) - k^2))) / (2m).
#[test]
fn a_described_chain_has_the_closed_form_frequencies() {
    let def: ModelDef = ron::from_str(CHAIN).unwrap();
    let built = def.build(builder(), &registry()).unwrap();
    assert_eq!(built.body("m2"), Some(2));
    assert_eq!(built.element("s2"), Some(ElementHandle::Force(1)));
    assert_eq!(built.element("anchor"), Some(ElementHandle::Force(2)));
    let mut sys = MbsSystem::new(built.model, JacobianMode::Dense);
    let lin = linearise(&mut sys, 0.0, &[0.0; 4]).unwrap();
    let mut w: Vec<f64> = lin.modes.iter().map(|m| m.im.abs()).collect();
    w.sort_by(|a, b| a.total_cmp(b));
    let (m, k, ka): (f64, f64, f64) = (3.0, 1200.0, 600.0);
    let tr = 3.0 * k + ka;
    let det = 2.0 * k * (k + ka) - k * k;
    let disc = (tr * tr - 4.0 * det).sqrt();
    let w1 = ((tr - disc) / (2.0 * m)).sqrt();
    let w2 = ((tr + disc) / (2.0 * m)).sqrt();
    assert!((w[0] - w1).abs() < 1e-6 * w1, "{w:?} against {w1}");
    assert!((w[2] - w2).abs() < 1e-6 * w2, "{w:?} against {w2}");
}

/// A kind nobody registered is refused naming the element, the kind and the kinds known.
#[test]
fn an_unknown_kind_names_the_element_and_the_known_kinds() {
    let def: ModelDef =
        ron::from_str(&CHAIN.replace("\"GroundSpring\"", "\"GrundSpring\"")).unwrap();
    let e = def.build(builder(), &registry()).err().unwrap();
    let msg = e.to_string();
    assert!(matches!(e, ModelError::UnknownElementKind { .. }), "{msg}");
    assert!(
        msg.contains("anchor") && msg.contains("GrundSpring") && msg.contains("GroundSpring"),
        "{msg}"
    );
    let e = def.build(builder(), &Registry::new()).err().unwrap();
    assert!(e.to_string().contains("none registered"), "{e}");
}

/// Bad descriptions: a plug-in's unreadable parameter, an element between a body and
/// itself, a duplicate element name, a free direction with zero inertia, a kind registered
/// twice; each a named error.
#[test]
fn bad_descriptions_are_named_errors() {
    let build = |text: &str| {
        let def: ModelDef = ron::from_str(text).unwrap();
        def.build(builder(), &registry())
            .err()
            .map(|e| e.to_string())
    };
    let e = build(&CHAIN.replace("k: 600.0", "stiffness: 600.0")).unwrap();
    assert!(e.contains("anchor") && e.contains("stiffness"), "{e}");
    let e = build(&CHAIN.replace(
        "from: (body: \"m1\", pos: (0, 0, 0))",
        "from: (body: \"m2\", pos: (0, 0, 0))",
    ))
    .unwrap();
    assert!(e.contains("s2") && e.contains("itself"), "{e}");
    let e = build(&CHAIN.replace("\"s2\"", "\"s1\"")).unwrap();
    assert!(e.contains("duplicate element name `s1`"), "{e}");
    let e = build(&CHAIN.replace(
        "(name: \"m1\", mass: 3.0, inertia: (1.0, 1.0, 1.0), dofs: [Y])",
        "(name: \"m1\", mass: 3.0, inertia: (1.0, 0.0, 1.0), dofs: [Y, Pitch])",
    ))
    .unwrap();
    assert!(e.contains("m1"), "{e}");
    let mut r = registry();
    let again = r
        .register("GroundSpring", Arc::new(GroundSpring))
        .unwrap_err();
    assert!(again.to_string().contains("GroundSpring"), "{again}");
}
