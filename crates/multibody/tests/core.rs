//! Core checks against physics stated independently of the code.

use dycurv_multibody::elements::{CombinationTerm, CoulombDef, ElementDef, LinearCombinationDef};
use dycurv_multibody::linear::linearise;
use dycurv_multibody::{
    CircularPath, CouplingDef, CouplingTerm, Dir, EvalOut, JacobianMode, MbsSystem, ModelBuilder,
    ModelError, Path, SpeedProfile, StraightPath,
};
use std::sync::Arc;

mod common;
use common::{body, marker, oscillator, spring_damper, Spiral};

fn rhs(sys: &mut MbsSystem, t: f64, x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut dx = vec![0.0; n];
    let mut alg = vec![0.0; sys.model().n_alg()];
    sys.model_mut()
        .evaluate(
            t,
            x,
            None,
            EvalOut {
                deriv: &mut dx,
                alg: &mut alg,
                switches: None,
                outputs: None,
            },
        )
        .unwrap();
    dx
}

#[test]
fn oscillator_eigenvalues_match_closed_form() {
    let (m, k, c) = (2.0, 800.0, 8.0);
    let mut sys = oscillator(m, k, c);
    let lin = linearise(&mut sys, 0.0, &[0.0, 0.0]).unwrap();
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    for mode in &lin.modes {
        assert!((mode.re + zeta * wn).abs() < 1e-5 * wn, "re {}", mode.re);
        assert!((mode.im.abs() - wn * (1.0 - zeta * zeta).sqrt()).abs() < 1e-5 * wn);
        assert!((mode.damping_ratio - zeta).abs() < 1e-6);
    }
}

#[test]
fn oscillator_free_response_matches_closed_form_under_rk4() {
    // Classical RK4 written out here on the model's right-hand side: this checks the
    // assembled equations (the solvers crate has its own integrator tests).
    let (m, k, c) = (2.0, 800.0, 8.0);
    let mut sys = oscillator(m, k, c);
    let wn = (k / m).sqrt();
    let zeta = c / (2.0 * (k * m).sqrt());
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let (y0, h) = (0.01, 1e-4);
    let mut x = vec![y0, 0.0];
    let mut t = 0.0;
    for _ in 0..5000 {
        let k1 = rhs(&mut sys, t, &x);
        let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
        let k2 = rhs(&mut sys, t + 0.5 * h, &x2);
        let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
        let k3 = rhs(&mut sys, t + 0.5 * h, &x3);
        let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
        let k4 = rhs(&mut sys, t + h, &x4);
        for i in 0..2 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t += h;
    }
    let exact = y0 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin());
    assert!((x[0] - exact).abs() < 1e-9, "{} vs {}", x[0], exact);
}

#[test]
fn two_mass_chain_frequencies() {
    // ground -k- m -k- m : frequencies sqrt(k/m (3 -+ sqrt5)/2)
    let (m, k) = (3.0, 1200.0);
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b.add_body(body("ground", 1.0, &[]));
    b.add_body(body("m1", m, &[Dir::Y]));
    b.add_body(body("m2", m, &[Dir::Y]));
    for (n, a, c) in [("s1", "ground", "m1"), ("s2", "m1", "m2")] {
        let e = spring_damper(
            n,
            marker(a, [0.0; 3]),
            marker(c, [0.0; 3]),
            [0.0, k, 0.0],
            [0.0; 3],
        )
        .build(&b)
        .unwrap();
        b.add_force(e);
    }
    let mut sys = MbsSystem::new(b.build().unwrap(), JacobianMode::Dense);
    let lin = linearise(&mut sys, 0.0, &[0.0; 4]).unwrap();
    let mut f: Vec<f64> = lin.modes.iter().map(|m| m.im.abs()).collect();
    f.sort_by(|a, b| a.total_cmp(b));
    let w1 = (k / m * (3.0 - 5f64.sqrt()) / 2.0).sqrt();
    let w2 = (k / m * (3.0 + 5f64.sqrt()) / 2.0).sqrt();
    assert!(
        (f[0] - w1).abs() < 1e-5 * w1 && (f[2] - w2).abs() < 1e-5 * w2,
        "{f:?}"
    );
    for md in &lin.modes {
        assert!(md.damping_ratio.abs() < 1e-6);
    }
}

fn free_body_on(path: Arc<dyn Path>, v: f64) -> MbsSystem {
    let mut b = ModelBuilder::new(path, SpeedProfile::Constant(v), 0.0);
    let mut d = body("car", 1000.0, &[Dir::Y, Dir::Yaw]);
    d.height = 1.5;
    b.add_body(d);
    MbsSystem::new(b.build().unwrap(), JacobianMode::Dense)
}

#[test]
fn centripetal_load_on_circular_path() {
    let (r, v, m) = (200.0, 20.0, 1000.0);
    // left-hand curve: centre to the left, the d'Alembert load pushes right (-y)
    let mut sys = free_body_on(
        Arc::new(CircularPath {
            kappa: 1.0 / r,
            bank: 0.0,
        }),
        v,
    );
    let dx = rhs(&mut sys, 0.0, &[0.0; 4]);
    let fy = dx[2] * m;
    assert!((fy + m * v * v / r).abs() < 1e-9 * m * v * v / r, "fy {fy}");
    // constant speed on a constant curve: no yaw acceleration
    assert!(dx[3].abs() < 1e-12);
}

#[test]
fn balance_speed_on_banked_path_cancels_lateral_load() {
    let (r, bank) = (300.0, 0.1);
    let g = dycurv_multibody::STANDARD_GRAVITY;
    let v = (g * r * f64::tan(bank)).sqrt();
    // left-hand curve banked with the right side high (bank < 0)
    let mut sys = free_body_on(
        Arc::new(CircularPath {
            kappa: 1.0 / r,
            bank: -bank,
        }),
        v,
    );
    let dx = rhs(&mut sys, 0.0, &[0.0; 4]);
    assert!(dx[2].abs() < 1e-12, "lateral acceleration {}", dx[2]);
    // below balance speed the body is pulled to the low side (right, -y)... wait: low side is
    // the inside (left) for a left-hand curve banked right-high.
    let mut slow = free_body_on(
        Arc::new(CircularPath {
            kappa: 1.0 / r,
            bank: -bank,
        }),
        0.5 * v,
    );
    let d2 = rhs(&mut slow, 0.0, &[0.0; 4]);
    assert!(d2[2] > 0.0);
}

#[test]
fn relative_heading_on_spiral_is_integral_of_curvature() {
    let p = Spiral {
        k1: 1.0 / 175.0,
        l: 45.0,
        bank_slope: 0.0,
    };
    let (s0, s1) = (5.0, 29.0);
    // trapezoidal quadrature of kappa, fine grid
    let n = 20000;
    let h = (s1 - s0) / n as f64;
    let mut integral = 0.0;
    for i in 0..n {
        let a = s0 + i as f64 * h;
        integral += 0.5 * h * (p.curvature(a) + p.curvature(a + h));
    }
    let (_, _, dth) = p.relative_pose(s0, s1);
    assert!((dth - integral).abs() < 1e-12);
    // and a yaw coupling between two bodies at these stations carries exactly that heading
    let mut b = ModelBuilder::new(
        Arc::new(Spiral {
            k1: 1.0 / 175.0,
            l: 45.0,
            bank_slope: 0.0,
        }),
        SpeedProfile::Constant(10.0),
        s0,
    );
    b.add_body(body("a", 1.0, &[Dir::Yaw]));
    let mut follower = body("b", 1.0, &[]);
    follower.station = s1 - s0;
    follower.couplings = vec![CouplingDef {
        dir: Dir::Yaw,
        terms: vec![CouplingTerm {
            body: "a".into(),
            dir: Dir::Yaw,
            coef: 1.0,
        }],
    }];
    b.add_body(follower);
    let mut sys = MbsSystem::new(b.build().unwrap(), JacobianMode::Dense);
    let kin = sys.model_mut().body_motion(0.0, &[0.0, 0.0]).unwrap();
    assert!(
        (kin[1].q[5] + integral).abs() < 1e-12,
        "follower yaw in its own frame {}",
        kin[1].q[5]
    );
}

#[test]
fn coulomb_saturates_and_is_linear_in_band() {
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b.add_body(body("ground", 1.0, &[]));
    b.add_body(body("disc", 1.0, &[Dir::Yaw]));
    let (t0, k0) = (7500.0, 1e7);
    let e = ElementDef::CoulombFriction(CoulombDef {
        name: "pad".into(),
        from: "ground".into(),
        to: "disc".into(),
        axis: Dir::Yaw,
        breakaway: t0,
        band_slope: k0,
        locate_kinks: false,
        rate: Default::default(),
    })
    .build(&b)
    .unwrap();
    b.add_force(e);
    let mut sys = MbsSystem::new(b.build().unwrap(), JacobianMode::Dense);
    let izz = 10.0;
    for w in [-1.0, -1e-3, -2e-4, 0.0, 3e-4, 7e-4, 1e-2, 5.0] {
        let dx = rhs(&mut sys, 0.0, &[0.0, w]);
        let torque = dx[1] * izz;
        let expect = -(k0 * w).clamp(-t0, t0);
        assert!(
            (torque - expect).abs() < 1e-9 * t0,
            "w {w}: {torque} vs {expect}"
        );
    }
}

#[test]
fn coulomb_kinks_are_switching_functions() {
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b.add_body(body("ground", 1.0, &[]));
    b.add_body(body("disc", 1.0, &[Dir::Yaw]));
    let e = ElementDef::CoulombFriction(CoulombDef {
        name: "pad".into(),
        from: "ground".into(),
        to: "disc".into(),
        axis: Dir::Yaw,
        breakaway: 100.0,
        band_slope: 1e4,
        locate_kinks: true,
        rate: Default::default(),
    })
    .build(&b)
    .unwrap();
    b.add_force(e);
    let mut m = b.build().unwrap();
    m.init_modes(0.0, &[0.0, 0.0]).unwrap();
    assert_eq!(m.n_switches(), 2);
    let mut sw = vec![0.0; 2];
    let mut dx = vec![0.0; 2];
    m.evaluate(
        0.0,
        &[0.0, 0.005],
        None,
        EvalOut {
            deriv: &mut dx,
            alg: &mut [],
            switches: Some(&mut sw),
            outputs: None,
        },
    )
    .unwrap();
    // band half-width 0.01 rad/s: guards 0.01 - 0.005 and 0.005 + 0.01
    assert!((sw[0] - 0.005).abs() < 1e-15 && (sw[1] - 0.015).abs() < 1e-15);
    let mut x = vec![0.0, 0.02];
    let tr = m.transition(0.0, &[0], &mut x).unwrap();
    assert!(tr.mode_changed);
    assert_eq!(m.mode_label(), "pad:slip+");
}

/// A truck frame with two wheelsets at +-b, primary longitudinal springs at +-dp and lateral
/// springs `k_py` per side, on a straight path: the stiffness matrix against the hand
/// derivation (per wheelset: lateral `2 k_py`, yaw `2 d_p^2 k_px`, couplings through `b`).
#[test]
fn truck_stiffness_matrix_matches_hand_derivation() {
    let (b_, dp, kpx, kpy) = (1.143, 0.585, 1.97e6, 1.09e7);
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    let mut frame = body("frame", 2000.0, &[Dir::Y, Dir::Yaw]);
    frame.inertia = [1500.0, 1500.0, 1700.0];
    b.add_body(frame);
    for (n, st) in [("ws1", b_), ("ws2", -b_)] {
        let mut w = body(n, 1800.0, &[Dir::Y, Dir::Yaw]);
        w.station = st;
        w.inertia = [700.0, 100.0, 700.0];
        b.add_body(w);
    }
    for (n, st) in [("ws1", b_), ("ws2", -b_)] {
        for side in [1.0, -1.0] {
            let e = spring_damper(
                &format!("{n}.primary.{side}"),
                marker("frame", [st, side * dp, 0.0]),
                marker(n, [0.0, side * dp, 0.0]),
                [kpx, kpy, 0.0],
                [0.0; 3],
            )
            .build(&b)
            .unwrap();
            b.add_force(e);
        }
    }
    let mut sys = MbsSystem::new(b.build().unwrap(), JacobianMode::Dense);
    let masses = sys.model().free_masses();
    let n = sys.model().ode_len();
    let nq = sys.model().nq();
    let jac = sys.jacobian_at(0.0, &vec![0.0; n]).unwrap();
    // K = -M d(udot)/dq ; coordinates: frame.y, frame.yaw, ws1.y, ws1.yaw, ws2.y, ws2.yaw
    let k = |i: usize, j: usize| -masses[i] * jac[(nq + i, j)];
    let tol = 1e-6 * kpy;
    let (ky, kb, kd) = (2.0 * kpy, 2.0 * b_ * kpy, 2.0 * dp * dp * kpx);
    let hand = [
        [2.0 * ky, 0.0, -ky, 0.0, -ky, 0.0],
        [0.0, 2.0 * b_ * kb + 2.0 * kd, -kb, -kd, kb, -kd],
        [-ky, -kb, ky, 0.0, 0.0, 0.0],
        [0.0, -kd, 0.0, kd, 0.0, 0.0],
        [-ky, kb, 0.0, 0.0, ky, 0.0],
        [0.0, -kd, 0.0, 0.0, 0.0, kd],
    ];
    for (i, row) in hand.iter().enumerate() {
        for (j, h) in row.iter().enumerate() {
            assert!(
                (k(i, j) - h).abs() < 10.0 * tol,
                "K[{i}][{j}] = {} vs {h}",
                k(i, j)
            );
        }
    }
}

#[test]
fn interaxle_shear_is_zero_for_radial_wheelsets_in_a_curve() {
    let (b_, r) = (1.143, 175.0);
    let mut b = ModelBuilder::new(
        Arc::new(CircularPath {
            kappa: 1.0 / r,
            bank: 0.0,
        }),
        SpeedProfile::Constant(10.0),
        0.0,
    );
    b.add_body(body("frame", 1.0, &[Dir::Y, Dir::Yaw]));
    for (n, st) in [("ws1", b_), ("ws2", -b_)] {
        let mut w = body(n, 1.0, &[Dir::Y, Dir::Yaw]);
        w.station = st;
        b.add_body(w);
    }
    let t = |body: &str, dir: Dir, coef: f64| CombinationTerm {
        body: body.into(),
        dir,
        coef,
    };
    let shear = ElementDef::LinearCombination(LinearCombinationDef {
        name: "shear".into(),
        frame: "frame".into(),
        terms: vec![
            t("ws1", Dir::Y, 1.0),
            t("ws2", Dir::Y, -1.0),
            t("ws1", Dir::Yaw, -b_),
            t("ws2", Dir::Yaw, -b_),
        ],
        d0: 0.0,
        k: 1e6,
        c: 0.0,
    })
    .build(&b)
    .unwrap();
    b.add_force(shear);
    let mut m = b.build().unwrap();
    let mut dx = vec![0.0; 12];
    let mut out = vec![0.0; m.n_outputs()];
    // wheelsets radial (zero yaw in their own frames) on the centre line
    m.evaluate(
        0.0,
        &[0.0; 12],
        None,
        EvalOut {
            deriv: &mut dx,
            alg: &mut [],
            switches: None,
            outputs: Some(&mut out),
        },
    )
    .unwrap();
    assert!(out[0].abs() < 1e-9, "shear deflection {}", out[0]);
}

#[test]
fn bad_model_data_gives_named_errors() {
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b.add_body(body("ground", 1.0, &[]));
    let e = spring_damper(
        "s",
        marker("ground", [0.0; 3]),
        marker("nobody", [0.0; 3]),
        [1.0; 3],
        [0.0; 3],
    );
    match e.build(&b) {
        Err(ModelError::UnknownBody { item, body }) => {
            assert_eq!((item.as_str(), body.as_str()), ("s", "nobody"))
        }
        other => panic!("expected UnknownBody, got {:?}", other.err()),
    }
    let mut b2 = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b2.add_body(body("heavy", -5.0, &[Dir::Y]));
    match b2.build() {
        Err(ModelError::InvalidParameter { item, field, .. }) => {
            assert_eq!((item.as_str(), field), ("heavy", "mass"))
        }
        other => panic!("expected InvalidParameter, got {:?}", other.err()),
    }
    let mut b3 = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    let mut d = body("spinner", 5.0, &[Dir::Yaw]);
    d.inertia = [1.0, 1.0, 0.0];
    b3.add_body(d);
    match b3.build() {
        Err(ModelError::InvalidParameter { item, field, .. }) => {
            assert_eq!((item.as_str(), field), ("spinner", "inertia.yaw"))
        }
        other => panic!("expected InvalidParameter, got {:?}", other.err()),
    }
}

/// Yaw friction between two yawing bodies at stations 20 m apart on a spiral whose curvature
/// grows linearly (`kappa = k1 s / l`), moving at speed `v`, in its linear band: the torque on
/// `to` is `-k0 w`. With the exact rate, `w` includes the frames' relative turning
/// `v (kappa_to - kappa_from)`; with `OwnFrames` it is the difference of the two bodies' own
/// yaw rates alone. On a circular path (constant curvature) the two readings agree.
#[test]
fn coulomb_rate_readings_differ_by_the_frames_turning_in_a_spiral() {
    use dycurv_multibody::elements::RelativeRate;
    let (k1, l, v, k0, izz) = (1.0 / 175.0, 45.0, 10.0, 1e4, 10.0);
    let (s_from, s_to) = (5.0, 25.0);
    let build = |path: Arc<dyn Path>, rate: Option<RelativeRate>| {
        let mut b = ModelBuilder::new(path, SpeedProfile::Constant(v), s_from);
        b.add_body(body("a", 1.0, &[Dir::Yaw]));
        let mut other = body("b", 1.0, &[Dir::Yaw]);
        other.station = s_to - s_from;
        b.add_body(other);
        let Some(rate) = rate else {
            return MbsSystem::new(b.build().unwrap(), JacobianMode::Dense);
        };
        let e = ElementDef::CoulombFriction(CoulombDef {
            name: "pad".into(),
            from: "a".into(),
            to: "b".into(),
            axis: Dir::Yaw,
            breakaway: 1e9,
            band_slope: k0,
            locate_kinks: false,
            rate,
        })
        .build(&b)
        .unwrap();
        b.add_force(e);
        MbsSystem::new(b.build().unwrap(), JacobianMode::Dense)
    };
    let spiral = || -> Arc<dyn Path> {
        Arc::new(Spiral {
            k1,
            l,
            bank_slope: 0.0,
        })
    };
    let turning = v * k1 * (s_to - s_from) / l;
    // state [yaw_a, yaw_b, yaw_rate_a, yaw_rate_b]
    let (wa, wb) = (0.003, -0.001);
    let x = [0.0, 0.0, wa, wb];
    // the element's torque: the yaw acceleration with it less that without it (the frames'
    // own turning puts inertial terms into both), times the yaw inertia (10, `common::body`)
    let torque_on_b = |path: &dyn Fn() -> Arc<dyn Path>, rate| {
        let with = rhs(&mut build(path(), Some(rate)), 0.0, &x)[3];
        let without = rhs(&mut build(path(), None), 0.0, &x)[3];
        (with - without) * izz
    };
    let exact = torque_on_b(&spiral, RelativeRate::Exact);
    let own = torque_on_b(&spiral, RelativeRate::OwnFrames);
    assert!(
        (exact + k0 * (wb - wa + turning)).abs() < 1e-9 * k0 * turning,
        "exact {exact}, expected {}",
        -k0 * (wb - wa + turning)
    );
    assert!(
        (own + k0 * (wb - wa)).abs() < 1e-9 * k0 * turning,
        "own {own}"
    );
    let circle = || -> Arc<dyn Path> {
        Arc::new(CircularPath {
            kappa: k1,
            bank: 0.0,
        })
    };
    let exact = torque_on_b(&circle, RelativeRate::Exact);
    let own = torque_on_b(&circle, RelativeRate::OwnFrames);
    assert!((exact - own).abs() < 1e-9 * k0 * turning && (own + k0 * (wb - wa)).abs() < 1e-6);
}
