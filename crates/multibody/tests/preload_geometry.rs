//! The geometric stiffness of a preload: a body carried by preloaded springs attached below
//! its centre of mass. Its roll stiffness about the centre of mass is the springs' `2 k b^2`
//! less `2 P h`, the preloads `P` turning with the body at the height `h` below the centre
//! (for a preload carrying the weight, `2 P = m g`: the classic `-m g h` of a carbody on its
//! secondary springs, which makes its lower sway). Checked against the closed form of the
//! roll frequency `sqrt((2 k b^2 - 2 P h) / I) / (2 pi)`, and with no preload the springs'
//! alone.

use dycurv_multibody::elements::{SpringDamper, SpringDamperDef};
use dycurv_multibody::linear::linearise;
use dycurv_multibody::{
    BodyDef, Dir, JacobianMode, MarkerDef, MbsSystem, ModelBuilder, SpeedProfile, StraightPath,
};
use std::sync::Arc;

const K: f64 = 3.0e5;
const B: f64 = 0.8;
const H: f64 = 0.6;
const ROLL_INERTIA: f64 = 2.0e4;

fn roll_frequency(preload: f64) -> f64 {
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(10.0), 0.0);
    for (name, dofs, height) in [("ground", vec![], 0.0), ("body", vec![Dir::Roll], 1.5)] {
        b.add_body(BodyDef {
            name: name.into(),
            mass: 8000.0,
            inertia: [ROLL_INERTIA, 1.0, 1.0],
            station: 0.0,
            height,
            dofs,
            spin: false,
            couplings: vec![],
        });
    }
    for side in [1.0, -1.0] {
        let s = SpringDamper::new(
            &SpringDamperDef {
                name: format!("spring{side}"),
                from: MarkerDef {
                    body: "ground".into(),
                    pos: [0.0, side * B, 1.5 - H - 0.3],
                },
                to: MarkerDef {
                    body: "body".into(),
                    pos: [0.0, side * B, -H],
                },
                k: [0.0, 0.0, K],
                c: [0.0; 3],
                preload: [0.0, 0.0, preload],
                d0: [0.0; 3],
            },
            &b,
        )
        .unwrap();
        b.add_force(Box::new(s));
    }
    let mut sys = MbsSystem::new(b.build().unwrap(), JacobianMode::Dense);
    let x = vec![0.0; sys.model().ode_len()];
    sys.model_mut().init_modes(0.0, &x).unwrap();
    let lin = linearise(&mut sys, 0.0, &x).unwrap();
    lin.modes
        .iter()
        .find(|m| m.im > 0.0)
        .expect("a roll oscillation")
        .frequency_hz
}

#[test]
fn a_preload_below_the_centre_of_mass_softens_the_roll() {
    let f = |k_roll: f64| (k_roll / ROLL_INERTIA).sqrt() / (2.0 * std::f64::consts::PI);
    let springs = 2.0 * K * B * B;
    let f0 = roll_frequency(0.0);
    assert!(
        (f0 / f(springs) - 1.0).abs() < 1e-6,
        "{f0} vs {}",
        f(springs)
    );
    // half the weight of an 8 t body on each spring
    let p = 0.5 * 8000.0 * 9.81;
    let fp = roll_frequency(p);
    let expected = f(springs - 2.0 * p * H);
    assert!((fp / expected - 1.0).abs() < 1e-6, "{fp} vs {expected}");
    assert!(fp < 0.95 * f0, "{fp} vs {f0}");
}
