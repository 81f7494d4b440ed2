//! Jacobians: the hybrid (analytic partials + finite differences) Jacobian against hand-derived
//! stiffness and damping matrices and against dense finite differences, and its cost.

use dycurv_hybrid::OdeModel;
use dycurv_multibody::elements::{
    BushingDef, CombinationTerm, CoulombDef, ElementDef, LinearCombinationDef, RotationalDef,
    TableSpringDef,
};
use dycurv_multibody::{
    CouplingDef, CouplingTerm, Dir, JacobianMode, MbsSystem, ModelBuilder, Path, SpeedProfile,
    StraightPath,
};
use faer::Mat;
use std::sync::Arc;

mod common;
use common::{body, marker, spring_damper, Spiral};

/// Jacobian in the system's own mode at `(t, x)`.
fn jac(sys: &mut MbsSystem, t: f64, x: &[f64]) -> Mat<f64> {
    let n = x.len();
    let mut fx = vec![0.0; n];
    sys.rhs(t, x, &mut fx).unwrap();
    let mut j = Mat::<f64>::zeros(n, n);
    assert!(sys.ode_jacobian(t, x, &fx, j.as_mut()).unwrap());
    j
}

const B: f64 = 1.143;
const DP: f64 = 0.585;
const KPX: f64 = 1.97e6;
const KPY: f64 = 1.09e7;
const CPX: f64 = 2.0e4;
const CPY: f64 = 5.0e4;

/// The truck of `tests/core.rs`: a frame and two wheelsets at `+-B` (y and yaw free), primary
/// springs at `+-DP` with stiffness `(KPX, KPY)` and damping `(CPX, CPY)` per side.
fn truck(path: Arc<dyn Path>, speed: f64) -> ModelBuilder {
    let mut b = ModelBuilder::new(path, SpeedProfile::Constant(speed), 10.0);
    let mut frame = body("frame", 2000.0, &[Dir::Y, Dir::Yaw]);
    frame.inertia = [1500.0, 1500.0, 1700.0];
    b.add_body(frame);
    for (n, st) in [("ws1", B), ("ws2", -B)] {
        let mut w = body(n, 1800.0, &[Dir::Y, Dir::Yaw]);
        w.station = st;
        w.inertia = [700.0, 100.0, 700.0];
        b.add_body(w);
    }
    for (n, st) in [("ws1", B), ("ws2", -B)] {
        for side in [1.0, -1.0] {
            let e = spring_damper(
                &format!("{n}.primary.{side}"),
                marker("frame", [st, side * DP, 0.0]),
                marker(n, [0.0, side * DP, 0.0]),
                [KPX, KPY, 0.0],
                [CPX, CPY, 0.0],
            )
            .build(&b)
            .unwrap();
            b.add_force(e);
        }
    }
    b
}

/// Per-wheelset hand matrix of the truck for per-side coefficients `(px, py)` (stiffness or
/// damping): lateral `2 py`, yaw `2 DP^2 px`, frame couplings through the lever `B`.
fn hand(px: f64, py: f64) -> [[f64; 6]; 6] {
    let (ky, kb, kd) = (2.0 * py, 2.0 * B * py, 2.0 * DP * DP * px);
    [
        [2.0 * ky, 0.0, -ky, 0.0, -ky, 0.0],
        [0.0, 2.0 * B * kb + 2.0 * kd, -kb, -kd, kb, -kd],
        [-ky, -kb, ky, 0.0, 0.0, 0.0],
        [0.0, -kd, 0.0, kd, 0.0, 0.0],
        [-ky, kb, 0.0, 0.0, ky, 0.0],
        [0.0, -kd, 0.0, 0.0, 0.0, kd],
    ]
}

#[test]
fn hybrid_jacobian_of_linear_truck_is_the_hand_system_matrix() {
    let mut sys = MbsSystem::new(
        truck(Arc::new(StraightPath), 0.0).build().unwrap(),
        JacobianMode::Hybrid,
    );
    let n = sys.model().ode_len();
    let nq = sys.model().nq();
    let masses = sys.model().free_masses();
    // away from the origin: the loads are affine, so the matrix may not depend on the state
    let x: Vec<f64> = (0..n).map(|i| 1e-3 * (i as f64 - 4.5)).collect();
    let j = jac(&mut sys, 0.0, &x);
    assert!(
        sys.analytic_elements().iter().all(|u| *u),
        "all elements analytic"
    );
    let (hk, hc) = (hand(KPX, KPY), hand(CPX, CPY));
    for i in 0..nq {
        for c in 0..nq {
            // x' = [u; -M^-1 (K q + C u)]
            let k = -masses[i] * j[(nq + i, c)];
            let d = -masses[i] * j[(nq + i, nq + c)];
            assert!(
                (k - hk[i][c]).abs() <= 1e-9 * KPY,
                "K[{i}][{c}] = {k} vs {}",
                hk[i][c]
            );
            assert!(
                (d - hc[i][c]).abs() <= 1e-9 * CPY,
                "C[{i}][{c}] = {d} vs {}",
                hc[i][c]
            );
            assert_eq!(j[(i, c)], 0.0);
            assert_eq!(j[(i, nq + c)], if i == c { 1.0 } else { 0.0 });
        }
    }
}

/// Largest magnitude in each row (for relative comparisons).
fn row_scale(j: &Mat<f64>, i: usize) -> f64 {
    (0..j.ncols()).map(|c| j[(i, c)].abs()).fold(0.0, f64::max)
}

/// Compare two Jacobians entry by entry relative to the row's largest entry.
fn assert_close(a: &Mat<f64>, b: &Mat<f64>, rel: f64, what: &str) {
    for i in 0..a.nrows() {
        let s = row_scale(a, i).max(row_scale(b, i)).max(1e-300);
        for c in 0..a.ncols() {
            assert!(
                (a[(i, c)] - b[(i, c)]).abs() <= rel * s,
                "{what}: J[{i}][{c}] {} vs {} (row scale {s})",
                a[(i, c)],
                b[(i, c)]
            );
        }
    }
}

/// The truck on a banked spiral with a bushing, a rotational spring, an interaxle shear
/// combination and a body whose yaw is coupled to free masters (all linear), plus optionally
/// a Coulomb yaw damper and a table spring (nonlinear).
fn rich_truck(nonlinear: bool) -> ModelBuilder {
    let path = Arc::new(Spiral {
        k1: 1.0 / 150.0,
        l: 40.0,
        bank_slope: 2e-3,
    });
    let mut b = truck(path, 15.0);
    let mut bolster = body("bolster", 500.0, &[Dir::Y]);
    bolster.height = 0.4;
    bolster.couplings = vec![CouplingDef {
        dir: Dir::Yaw,
        terms: vec![
            CouplingTerm {
                body: "ws1".into(),
                dir: Dir::Yaw,
                coef: 0.5,
            },
            CouplingTerm {
                body: "ws2".into(),
                dir: Dir::Yaw,
                coef: 0.5,
            },
        ],
    }];
    b.add_body(bolster);
    let mut els = vec![
        ElementDef::Bushing(BushingDef {
            name: "centre".into(),
            from: marker("frame", [0.3, 0.2, 0.5]),
            to: marker("bolster", [0.0, 0.1, 0.1]),
            k: [1e5, 3e5, 2e5],
            c: [1e3, 4e3, 2e3],
            k_rot: [1e5, 2e5, 3e5],
            c_rot: [1e3, 2e3, 3e3],
        }),
        ElementDef::RotationalSpringDamper(RotationalDef {
            name: "warp".into(),
            from: "ws2".into(),
            to: "ws1".into(),
            axis: Dir::Yaw,
            k: 4e5,
            c: 3e3,
        }),
        ElementDef::LinearCombination(LinearCombinationDef {
            name: "shear".into(),
            frame: "frame".into(),
            terms: vec![
                CombinationTerm {
                    body: "ws1".into(),
                    dir: Dir::Y,
                    coef: 1.0,
                },
                CombinationTerm {
                    body: "ws2".into(),
                    dir: Dir::Y,
                    coef: -1.0,
                },
                CombinationTerm {
                    body: "ws1".into(),
                    dir: Dir::Yaw,
                    coef: -B,
                },
                CombinationTerm {
                    body: "ws2".into(),
                    dir: Dir::Yaw,
                    coef: -B,
                },
            ],
            d0: 0.0,
            k: 2e6,
            c: 1e4,
        }),
    ];
    if nonlinear {
        els.push(ElementDef::CoulombFriction(CoulombDef {
            name: "yaw friction".into(),
            from: "frame".into(),
            to: "bolster".into(),
            axis: Dir::Yaw,
            breakaway: 5e3,
            band_slope: 1e6,
            locate_kinks: true,
            rate: Default::default(),
        }));
        els.push(ElementDef::TableSpring(TableSpringDef {
            name: "lateral stop".into(),
            from: marker("frame", [0.0, 0.0, 0.3]),
            to: marker("bolster", [0.0, 0.0, -0.1]),
            axis: Dir::Y,
            deflection: vec![-0.03, -0.01, 0.0, 0.01, 0.03],
            force: vec![-9e4, -1e4, 0.0, 1e4, 9e4],
            c: 500.0,
        }));
    }
    for e in els {
        let el = e.build(&b).unwrap();
        b.add_force(el);
    }
    b
}

fn state(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 2e-3 * ((i * 37 % 11) as f64 / 11.0 - 0.4))
        .collect()
}

#[test]
fn hybrid_equals_dense_on_a_linear_truck_in_a_banked_spiral() {
    let mk = |mode| MbsSystem::new(rich_truck(false).build().unwrap(), mode);
    let mut dense = mk(JacobianMode::Dense);
    let mut hybrid = mk(JacobianMode::Hybrid);
    let x = state(dense.model().ode_len());
    let t = 0.7;
    let jd = jac(&mut dense, t, &x);
    let jh = jac(&mut hybrid, t, &x);
    assert!(hybrid.analytic_elements().iter().all(|u| *u));
    // forward differences of an affine map carry only rounding error, but the deflections are
    // differences of marker positions of order L = 1 m: the noise is ~ eps L k / (m h) with
    // h = sqrt(eps) 1e-3, about 3e-6 of the row scale here
    assert_close(&jh, &jd, 2e-5, "linear spiral");
    // the model is affine in the state at fixed t (linear elements, linearised frame loads):
    // an exact Jacobian reproduces a large secant, which forward differences cannot
    let n = x.len();
    let dx: Vec<f64> = (0..n)
        .map(|i| 1e-2 * ((i * 53 % 7) as f64 / 7.0 - 0.45))
        .collect();
    let x1: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
    let (mut f0, mut f1) = (vec![0.0; n], vec![0.0; n]);
    hybrid.rhs(t, &x, &mut f0).unwrap();
    hybrid.rhs(t, &x1, &mut f1).unwrap();
    for i in 0..n {
        let jdx: f64 = (0..n).map(|c| jh[(i, c)] * dx[c]).sum();
        let scale: f64 = (0..n).map(|c| (jh[(i, c)] * dx[c]).abs()).sum::<f64>() + 1e-12;
        assert!(
            (f1[i] - f0[i] - jdx).abs() <= 1e-9 * scale,
            "row {i}: secant {} vs J dx {jdx}",
            f1[i] - f0[i]
        );
    }
}

#[test]
fn hybrid_agrees_with_dense_on_a_mixed_model() {
    let mk = |mode| {
        let mut m = rich_truck(true).build().unwrap();
        let n = m.ode_len();
        m.init_modes(0.0, &state(n)).unwrap();
        MbsSystem::new(m, mode)
    };
    let mut dense = mk(JacobianMode::Dense);
    let mut hybrid = mk(JacobianMode::Hybrid);
    let n = dense.model().ode_len();
    let x = state(n);
    let t = 0.7;
    let jd = jac(&mut dense, t, &x);
    let jh = jac(&mut hybrid, t, &x);
    // the five linear elements analytic, the Coulomb and table elements by differences
    let used = hybrid.analytic_elements().to_vec();
    assert_eq!(used.len(), 9);
    assert!(used[..7].iter().all(|u| *u), "{used:?}");
    assert!(!used[7] && !used[8], "{used:?}");
    // the Coulomb element is in its band (linear), the table spring smooth: forward
    // differences are accurate to ~sqrt(eps) times the curvature scale and the rounding
    assert!(hybrid.model().mode_label().contains("band"));
    // (noise as in the linear spiral test, plus the nonlinear elements' curvature)
    assert_close(&jh, &jd, 3e-5, "mixed");
    // the nonlinear elements do contribute: the bolster's lateral row differs from the
    // linear-only model's
    let mut lin = MbsSystem::new(rich_truck(false).build().unwrap(), JacobianMode::Hybrid);
    let jl = jac(&mut lin, t, &x);
    let q = hybrid.model().q_index(3, Dir::Y).unwrap();
    let row = hybrid.model().nq() + q;
    assert!((jh[(row, q)] - jl[(row, q)]).abs() > 1e-3 * row_scale(&jh, row));
}

#[test]
fn hybrid_uses_fewer_evaluations_than_dense() {
    let jacs = 10;
    for (name, nonlinear) in [("linear truck", false), ("mixed truck", true)] {
        let mut counts = Vec::new();
        for mode in [JacobianMode::Dense, JacobianMode::Hybrid] {
            let mut m = rich_truck(nonlinear).build().unwrap();
            let n = m.ode_len();
            m.init_modes(0.0, &state(n)).unwrap();
            let mut sys = MbsSystem::new(m, mode);
            let mut fx = vec![0.0; n];
            let mut j = Mat::<f64>::zeros(n, n);
            let mut x = state(n);
            let e0 = sys.rhs_evals();
            for k in 0..jacs {
                x[0] += 1e-5 * k as f64;
                sys.rhs(0.1 * k as f64, &x, &mut fx).unwrap();
                sys.ode_jacobian(0.1 * k as f64, &x, &fx, j.as_mut())
                    .unwrap();
            }
            let evals = sys.rhs_evals() - e0 - jacs as u64;
            if mode == JacobianMode::Dense {
                // one evaluation per column
                assert_eq!(evals, (jacs * n) as u64, "{name}");
            } else {
                let g = sys.hybrid_groups().unwrap() as u64;
                // one probe (two sweeps of n + 1), then per Jacobian the base evaluation of
                // the reduced model and one per group (none when nothing is left to difference)
                let per = if g == 0 { 0 } else { 1 + g };
                assert_eq!(evals, 2 * (n as u64 + 1) + jacs as u64 * per, "{name}");
                assert!(2 * per < n as u64, "{name}: {per} per Jacobian vs n = {n}");
            }
            counts.push(evals);
        }
        eprintln!(
            "{name}: {} states, {jacs} Jacobians: dense {} evaluations, hybrid {}",
            rich_truck(nonlinear).build().unwrap().ode_len(),
            counts[0],
            counts[1]
        );
        assert!(counts[1] < counts[0], "{name}: {counts:?}");
    }
}
