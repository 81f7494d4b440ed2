//! The stick-slip friction element (`SpringSlider`: a spring in series with a Coulomb slider)
//! against closed-form motions of a mass on it: a load below breakaway is held without
//! creeping, a load above it breaks the slider away where the stuck spring reaches `T_o` and
//! then slides at `(F - T_o) / m`, and a mass thrown against it slides, sticks where its
//! velocity vanishes and comes to rest displaced by the slider's travel (the element's
//! memory). Located stick/slip events, RK4, CVODE and IDA.

use dycurv_multibody::elements::{CoulombDef, ElementDef, SpringDamperDef};
use dycurv_multibody::{
    Dir, JacobianMode, MbsSystem, ModelBuilder, SpeedProfile, SpringSlider, SpringSliderDef,
    StraightPath,
};
use dycurv_solvers::{Options, SimResult, Solver, StepSchedule};
use std::sync::Arc;

#[path = "../crates/multibody/tests/common/mod.rs"]
mod common;
use common::{body, marker};

const M: f64 = 50.0;
const K: f64 = 2.0e5;
const T0: f64 = 1000.0;

/// A mass free laterally on a slider (breakaway `T0`, spring `K`, damping `c`) to a fixed
/// ground body, with a constant lateral force `f` on it and an optional viscous damper `c_par`
/// to ground in parallel.
fn mass_on_slider(f: f64, c: f64, c_par: f64) -> MbsSystem {
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b.add_body(body("ground", 1.0, &[]));
    b.add_body(body("mass", M, &[Dir::Y]));
    let load = ElementDef::SpringDamper(SpringDamperDef {
        name: "load".into(),
        from: marker("ground", [0.0; 3]),
        to: marker("mass", [0.0; 3]),
        k: [0.0; 3],
        c: [0.0, c_par, 0.0],
        preload: [0.0, f, 0.0],
        d0: [0.0; 3],
    });
    let e = load.build(&b).unwrap();
    b.add_force(e);
    let s = SpringSlider::new(
        &SpringSliderDef {
            name: "slider".into(),
            from: "ground".into(),
            to: "mass".into(),
            axis: Dir::Y,
            breakaway: T0,
            stiffness: K,
            damping: c,
        },
        &b,
    )
    .unwrap();
    b.add_constraint(Box::new(s));
    MbsSystem::new(b.build().unwrap(), JacobianMode::Dense)
}

fn run(sys: &mut MbsSystem, solver: &Solver, x0: &[f64], t_end: f64) -> SimResult {
    let o = Options {
        t_end,
        rtol: 1e-10,
        output_interval: Some(t_end / 100.0),
        ..Options::default()
    };
    let r = solver.simulate_ode(sys, 0.0, x0, &o, None);
    assert!(r.error.is_none(), "{}: {:?}", solver.name(), r.error);
    r
}

fn solvers() -> [Solver; 3] {
    [
        Solver::Rk4 {
            schedule: StepSchedule::Fixed(2e-5),
        },
        Solver::CvodeBdf,
        Solver::Ida,
    ]
}

/// Mode changes recorded in a run: `(t, mode after)`.
fn mode_changes(r: &SimResult) -> Vec<(f64, String)> {
    r.events
        .iter()
        .filter(|e| e.mode_changed)
        .map(|e| (e.t, e.mode_after.clone()))
        .collect()
}

/// A steady load of 0.5 `T_o` (applied at once: with the stuck spring half-critically damped
/// the element's value, spring plus damper, overshoots to about 1.3 `F`, below `T_o`) deflects
/// the stuck spring to `F / K` and is held there: the slider never moves and no mode changes. The viscous-band law with the same breakaway
/// creeps instead, at `F / k_o`, for as long as the load acts.
#[test]
fn load_below_breakaway_is_held_without_creep() {
    let f = 0.5 * T0;
    let c = 2.0 * 0.5 * (K * M).sqrt(); // half-critical damping of the stuck spring
    for solver in solvers() {
        let mut sys = mass_on_slider(f, c, 0.0);
        let m = sys.model();
        let (iy, n) = (m.q_index(1, Dir::Y).unwrap(), m.ode_len());
        let r = run(&mut sys, &solver, &vec![0.0; n], 1.0);
        let x = &r.final_state;
        assert!(
            ((x[iy] - f / K) / (f / K)).abs() < 1e-6,
            "{}: y {} against F/K {}",
            solver.name(),
            x[iy],
            f / K
        );
        assert_eq!(x[n - 1], 0.0, "{}: the slider moved", solver.name());
        assert!(mode_changes(&r).is_empty(), "{:?}", mode_changes(&r));
    }
    // the banded law under the same load: terminal creep rate F / k_o
    let k0 = 1.0e5;
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b.add_body(body("ground", 1.0, &[]));
    b.add_body(body("mass", M, &[Dir::Y]));
    for e in [
        ElementDef::SpringDamper(SpringDamperDef {
            name: "load".into(),
            from: marker("ground", [0.0; 3]),
            to: marker("mass", [0.0; 3]),
            k: [0.0; 3],
            c: [0.0; 3],
            preload: [0.0, f, 0.0],
            d0: [0.0; 3],
        }),
        ElementDef::CoulombFriction(CoulombDef {
            name: "band".into(),
            from: "ground".into(),
            to: "mass".into(),
            axis: Dir::Y,
            breakaway: T0,
            band_slope: k0,
            locate_kinks: true,
            rate: Default::default(),
        }),
    ] {
        let built = e.build(&b).unwrap();
        b.add_force(built);
    }
    let mut sys = MbsSystem::new(b.build().unwrap(), JacobianMode::Dense);
    let r = run(&mut sys, &Solver::CvodeBdf, &[0.0, 0.0], 1.0);
    let creep = r.final_state[1];
    assert!(
        ((creep - f / k0) / (f / k0)).abs() < 1e-6,
        "band creep rate {creep} against {}",
        f / k0
    );
}

/// A step load of 1.5 `T_o` on the undamped stuck spring: `y = (F/K)(1 - cos wt)` until the
/// spring force reaches `T_o` at `t1 = acos(1 - T_o/F) / w`, located as the one event
/// (stick to slip+); from there the mass slides under `F - T_o` with the spring holding
/// `T_o / K`: `y = T_o/K + v1 (t - t1) + (F - T_o)/(2m) (t - t1)^2`, the slider at `y - T_o/K`.
#[test]
fn load_above_breakaway_slides_after_the_located_breakaway() {
    let f = 1.5 * T0;
    let w = (K / M).sqrt();
    let t1 = (1.0 - T0 / f).acos() / w;
    let v1 = f / K * w * (w * t1).sin();
    let t_end = 0.2;
    let tau = t_end - t1;
    let y_end = T0 / K + v1 * tau + 0.5 * (f - T0) / M * tau * tau;
    for solver in solvers() {
        let mut sys = mass_on_slider(f, 0.0, 0.0);
        let m = sys.model();
        let (iy, n) = (m.q_index(1, Dir::Y).unwrap(), m.ode_len());
        let r = run(&mut sys, &solver, &vec![0.0; n], t_end);
        let ch = mode_changes(&r);
        assert_eq!(ch.len(), 1, "{}: {ch:?}", solver.name());
        assert!(ch[0].1.contains("slip+"), "{ch:?}");
        assert!(
            (ch[0].0 - t1).abs() < 1e-7,
            "{}: breakaway at {} s, closed form {t1} s",
            solver.name(),
            ch[0].0
        );
        let x = &r.final_state;
        assert!(
            ((x[iy] - y_end) / y_end).abs() < 1e-6,
            "{}: y {} against {y_end}",
            solver.name(),
            x[iy]
        );
        assert!(
            ((x[n - 1] - (y_end - T0 / K)) / y_end).abs() < 1e-6,
            "{}: slider {} against {}",
            solver.name(),
            x[n - 1],
            y_end - T0 / K
        );
    }
}

/// A mass thrown at `v0` with a parallel damper `c_p` (the slider's spring undamped): stuck,
/// `y = (v0/wd) e^(-z w t) sin(wd t)` until `K y = T_o` (at `t1`, speed `v1`); sliding, `m v' =
/// -T_o - c_p v`, so `v = (v1 + T_o/c_p) e^(-c_p tau/m) - T_o/c_p` stops after `tau_s = (m/c_p)
/// ln(1 + c_p v1/T_o)`, the slider having travelled `d = (m/c_p)(v1 + T_o/c_p)(1 -
/// e^(-c_p tau_s/m)) - (T_o/c_p) tau_s`; then it sticks (the second event) and the mass,
/// ringing down on the stuck spring, comes to rest at `d`: displaced for good.
#[test]
fn thrown_mass_sticks_where_it_stops_and_keeps_the_slider_travel() {
    let v0 = 2.0;
    let c_p = 0.2 * (K * M).sqrt();
    let w = (K / M).sqrt();
    let z = c_p / (2.0 * (K * M).sqrt());
    let wd = w * (1.0 - z * z).sqrt();
    let y = |t: f64| v0 / wd * (-z * w * t).exp() * (wd * t).sin();
    let v = |t: f64| v0 / wd * (-z * w * t).exp() * (wd * (wd * t).cos() - z * w * (wd * t).sin());
    // first time K y reaches T_o (bisection on the rising first quarter period)
    let (mut lo, mut hi) = (0.0, 0.5 * std::f64::consts::PI / wd);
    assert!(K * y(hi) > T0, "the throw must break the slider away");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if K * y(mid) < T0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let t1 = 0.5 * (lo + hi);
    let v1 = v(t1);
    let tau_s = M / c_p * (1.0 + c_p * v1 / T0).ln();
    let travel = M / c_p * (v1 + T0 / c_p) * (1.0 - (-c_p * tau_s / M).exp()) - T0 / c_p * tau_s;
    for solver in solvers() {
        let mut sys = mass_on_slider(0.0, 0.0, c_p);
        let m = sys.model();
        let (iy, iv, n) = (
            m.q_index(1, Dir::Y).unwrap(),
            m.nq() + m.q_index(1, Dir::Y).unwrap(),
            m.ode_len(),
        );
        let mut x0 = vec![0.0; n];
        x0[iv] = v0;
        let r = run(&mut sys, &solver, &x0, 2.0);
        let ch = mode_changes(&r);
        assert_eq!(ch.len(), 2, "{}: {ch:?}", solver.name());
        assert!(
            ch[0].1.contains("slip+") && ch[1].1.contains("stick"),
            "{ch:?}"
        );
        assert!(
            (ch[0].0 - t1).abs() < 1e-7,
            "{}: {ch:?} t1 {t1}",
            solver.name()
        );
        assert!(
            (ch[1].0 - (t1 + tau_s)).abs() < 1e-6,
            "{}: sticks at {} s, closed form {} s",
            solver.name(),
            ch[1].0,
            t1 + tau_s
        );
        let x = &r.final_state;
        assert!(
            ((x[n - 1] - travel) / travel).abs() < 1e-6,
            "{}: slider {} against {travel}",
            solver.name(),
            x[n - 1]
        );
        assert!(
            ((x[iy] - travel) / travel).abs() < 1e-5,
            "{}: rest at {} against {travel}",
            solver.name(),
            x[iy]
        );
    }
}

/// Bad parameters are named.
#[test]
fn bad_parameters_are_named() {
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b.add_body(body("ground", 1.0, &[]));
    b.add_body(body("mass", M, &[Dir::Y]));
    let def = SpringSliderDef {
        name: "plate".into(),
        from: "ground".into(),
        to: "mass".into(),
        axis: Dir::Y,
        breakaway: T0,
        stiffness: K,
        damping: 0.0,
    };
    for (d, field) in [
        (
            SpringSliderDef {
                breakaway: 0.0,
                ..def.clone()
            },
            "breakaway",
        ),
        (
            SpringSliderDef {
                stiffness: f64::NAN,
                ..def.clone()
            },
            "stiffness",
        ),
        (
            SpringSliderDef {
                damping: -1.0,
                ..def.clone()
            },
            "damping",
        ),
        (
            SpringSliderDef {
                to: "nobody".into(),
                ..def.clone()
            },
            "nobody",
        ),
    ] {
        let e = SpringSlider::new(&d, &b).unwrap_err().to_string();
        assert!(e.contains("plate") && e.contains(field), "{e}");
    }
}

/// A start away from the slider's zero: `Model::relax_own_states` puts the slider where the
/// mass is, so a mass at rest 2 `T_o / K` off (which, unrelaxed, would break the slider away
/// at once) stays at rest with no mode change.
#[test]
fn relaxed_start_puts_the_slider_where_the_bodies_are() {
    let mut sys = mass_on_slider(0.0, 0.0, 0.0);
    let m = sys.model();
    let (iy, n) = (m.q_index(1, Dir::Y).unwrap(), m.ode_len());
    let mut x0 = vec![0.0; n];
    x0[iy] = 2.0 * T0 / K;
    sys.model_mut().relax_own_states(0.0, &mut x0).unwrap();
    assert_eq!(x0[n - 1], x0[iy]);
    let r = run(&mut sys, &Solver::CvodeBdf, &x0, 0.5);
    assert!(mode_changes(&r).is_empty(), "{:?}", mode_changes(&r));
    assert!((r.final_state[iy] - x0[iy]).abs() < 1e-12 * x0[iy]);
    // unrelaxed, the same start slides back
    let mut sys = mass_on_slider(0.0, 0.0, 0.0);
    let mut x1 = vec![0.0; n];
    x1[iy] = 2.0 * T0 / K;
    let r = run(&mut sys, &Solver::CvodeBdf, &x1, 0.5);
    assert!(!mode_changes(&r).is_empty());
}
