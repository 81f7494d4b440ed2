//! The DAE iteration matrix `dF/dy + cj dF/dy'` that [`MbsSystem`] supplies to IDA, on a small
//! index-1 model: a mass on a nonlinear contact spring against a massless rail held by a
//! spring and a damper. The contact force `N` is the algebraic unknown (`0 = N - P(y - w)`),
//! the rail displacement `w` an own state (`c_r w' = N - k_r w`).
//!
//! Checked against central differences of the residual in both `y` and `y'` (formed here,
//! independently of the wrapper), and by integrating with IDA using the supplied matrix and
//! IDA's own difference quotients: both must reproduce the same motion, and it must conserve
//! the energy balance `E(t) + dissipated(t) = E(0)` stated independently below.

use dycurv_multibody::element::{
    Algebraic, BodyLoads, ConstraintElement, ConstraintLayout, EvalCtx,
};
use dycurv_multibody::{
    consistent_dae_start, BodyDef, Dir, JacobianMode, MbsSystem, ModelBuilder, SpeedProfile,
    StraightPath,
};
use dycurv_solvers::{DaeModel, EvalError, Options, Solver, Tolerance};
use faer::Mat;
use std::sync::Arc;

const M: f64 = 50.0; // kg
const KC: f64 = 2.0e5; // N/m, linear contact stiffness
const KC3: f64 = 4.0e9; // N/m^3, cubic hardening
const KR: f64 = 1.0e5; // N/m, rail support stiffness
const CR: f64 = 2.0e3; // N s/m, rail support damping

/// Contact force law `P(d) = KC d + KC3 d^3`.
fn contact(d: f64) -> f64 {
    KC * d + KC3 * d * d * d
}

/// Potential energy of the contact spring, `int_0^d P`.
fn contact_energy(d: f64) -> f64 {
    0.5 * KC * d * d + 0.25 * KC3 * d.powi(4)
}

struct RailContact;

impl ConstraintElement for RailContact {
    fn name(&self) -> &str {
        "contact"
    }
    fn layout(&self) -> ConstraintLayout {
        ConstraintLayout {
            prescribes: vec![],
            states: vec!["w".into()],
            algebraic: vec!["N".into()],
            algebraic_scale: vec![1.0e3],
            state_scale: vec![1.0e-3],
        }
    }
    fn kinematics(
        &self,
        _ctx: &EvalCtx<'_>,
        _mode: u32,
        _own: &[f64],
        _out_q: &mut [f64],
        _out_v: &mut [f64],
    ) -> Result<(), EvalError> {
        Ok(())
    }
    fn reactions(
        &self,
        ctx: &EvalCtx<'_>,
        _mode: u32,
        own: &[f64],
        alg: Algebraic<'_>,
        loads: &mut [BodyLoads],
        own_deriv: &mut [f64],
        _switches: Option<&mut [f64]>,
        _outputs: Option<&mut [f64]>,
    ) -> Result<(), EvalError> {
        let y = ctx.bodies[0].q[1];
        let w = own[0];
        let law = contact(y - w);
        let n = match alg {
            Algebraic::Solve(a) => {
                a[0] = law;
                law
            }
            Algebraic::Given { values, residual } => {
                residual[0] = values[0] - law;
                values[0]
            }
        };
        loads[0].f[1] -= n;
        own_deriv[0] = (n - KR * w) / CR;
        Ok(())
    }
}

fn system(mode: JacobianMode) -> MbsSystem {
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b.add_body(BodyDef {
        name: "mass".into(),
        mass: M,
        inertia: [1.0; 3],
        station: 0.0,
        height: 0.0,
        dofs: vec![Dir::Y],
        spin: false,
        couplings: vec![],
    });
    b.add_constraint(Box::new(RailContact));
    MbsSystem::new(b.build().unwrap(), mode)
}

/// ODE state `[y, v, w]` (the model's order: positions, rates, own states).
fn start() -> Vec<f64> {
    vec![4.0e-3, 0.3, -1.0e-3]
}

/// `dF/dy + cj dF/dy'` by central differences of the residual, formed here.
fn central_iteration_matrix(
    sys: &mut MbsSystem,
    t: f64,
    cj: f64,
    y: &[f64],
    yp: &[f64],
) -> Mat<f64> {
    let m = y.len();
    let mut j = Mat::<f64>::zeros(m, m);
    let (mut rp, mut rm) = (vec![0.0; m], vec![0.0; m]);
    for c in 0..m {
        for (which, weight) in [(0, 1.0), (1, cj)] {
            let (mut ya, mut ypa) = (y.to_vec(), yp.to_vec());
            let base = if which == 0 { y[c] } else { yp[c] };
            let h = 1e-5 * base.abs().max(if c < 3 { 1e-3 } else { 1e2 });
            let v = if which == 0 { &mut ya } else { &mut ypa };
            v[c] = base + h;
            sys.residual(t, &ya, &ypa, &mut rp).unwrap();
            let v = if which == 0 { &mut ya } else { &mut ypa };
            v[c] = base - h;
            sys.residual(t, &ya, &ypa, &mut rm).unwrap();
            for i in 0..m {
                j[(i, c)] += weight * (rp[i] - rm[i]) / (2.0 * h);
            }
        }
    }
    j
}

#[test]
fn supplied_iteration_matrix_equals_difference_quotients_of_the_residual() {
    for grouped in [false, true] {
        let mut sys = system(JacobianMode::Dense);
        sys.set_dae_grouping(grouped);
        assert_eq!(sys.dae_dim(), 4);
        let (y, mut yp) = consistent_dae_start(&mut sys, 0.0, &start()).unwrap();
        // off the solution manifold too: the matrix must not assume F = 0
        yp[0] += 0.1;
        let mut y = y;
        y[3] *= 1.2;
        let mut res = vec![0.0; 4];
        sys.residual(0.0, &y, &yp, &mut res).unwrap();
        let cj = 850.0;
        let evals0 = sys.rhs_evals();
        let mut jac = Mat::<f64>::zeros(4, 4);
        assert!(sys
            .dae_jacobian(0.0, cj, &y, &yp, &res, jac.as_mut())
            .unwrap());
        assert!(
            sys.rhs_evals() > evals0,
            "grouped = {grouped}: evaluations not counted"
        );
        let want = central_iteration_matrix(&mut sys, 0.0, cj, &y, &yp);
        // closed-form entries: dF_y/dy = cj (F_y = y' - v), dF_v/dN = 1/M, dF_N/dN = 1
        assert!((want[(0, 0)] - cj).abs() < 1e-6 * cj);
        assert!((want[(1, 3)] - 1.0 / M).abs() < 1e-8);
        assert!((want[(3, 3)] - 1.0).abs() < 1e-8);
        for i in 0..4 {
            let scale = (0..4).map(|c| want[(i, c)].abs()).fold(0.0, f64::max);
            for c in 0..4 {
                let err = (jac[(i, c)] - want[(i, c)]).abs();
                assert!(
                    err <= 1e-5 * scale,
                    "grouped = {grouped}: J[{i},{c}] = {} vs {} (row scale {scale})",
                    jac[(i, c)],
                    want[(i, c)]
                );
            }
        }
    }
    let mut sys = system(JacobianMode::Solver);
    let (y, yp) = consistent_dae_start(&mut sys, 0.0, &start()).unwrap();
    let mut jac = Mat::<f64>::zeros(4, 4);
    let res = vec![0.0; 4];
    assert!(!sys
        .dae_jacobian(0.0, 1.0, &y, &yp, &res, jac.as_mut())
        .unwrap());
}

/// Kinetic + contact energy minus nothing: the rail is massless and its spring stores
/// `KR w^2 / 2`; the damper dissipates `CR w'^2` per second.
fn energy(s: &[f64]) -> f64 {
    let (y, v, w) = (s[0], s[1], s[2]);
    0.5 * M * v * v + contact_energy(y - w) + 0.5 * KR * w * w
}

#[test]
fn ida_with_supplied_matrix_matches_ida_own_difference_quotients() {
    let t_end = 0.2;
    let run = |mode: JacobianMode, grouped: bool| {
        let mut sys = system(mode);
        sys.set_dae_grouping(grouped);
        let (y0, yp0) = consistent_dae_start(&mut sys, 0.0, &start()).unwrap();
        let opts = Options {
            t_end,
            rtol: 1e-8,
            atol: Tolerance::Vector(vec![1e-11, 1e-10, 1e-11, 1e-5]),
            output_interval: Some(2e-4),
            ..Options::default()
        };
        let r = Solver::Ida.simulate_dae(&mut sys, 0.0, &y0, &yp0, &opts, None);
        assert!(r.error.is_none(), "{mode:?}: {:?}", r.error);
        (r, sys.rhs_evals())
    };
    let (own, _) = run(JacobianMode::Solver, false);
    let (grp, grp_evals) = run(JacobianMode::Dense, true);
    let (sup, model_evals) = run(JacobianMode::Dense, false);
    assert!(!own.stats.analytic_jacobian);
    // grouped: {y, v} share a residual evaluation, so 3 per Jacobian
    assert!(grp.stats.analytic_jacobian);
    assert!(grp_evals >= grp.stats.rhs_evals + 3 * grp.stats.jacobian_evals);
    assert!(grp_evals < grp.stats.rhs_evals + 4 * grp.stats.jacobian_evals);
    assert!(sup.stats.analytic_jacobian);
    assert!(sup.stats.jacobian_evals > 0);
    // each supplied Jacobian costs one residual per column, counted by the model
    assert!(model_evals >= sup.stats.rhs_evals + 4 * sup.stats.jacobian_evals);

    // energy balance along the supplied-Jacobian run (trapezoidal dissipation integral)
    let samples: Vec<(f64, Vec<f64>)> = sup
        .trajectory
        .iter()
        .map(|(t, s)| (t, s.to_vec()))
        .collect();
    assert!(samples.len() > 10);
    let e0 = energy(&samples[0].1);
    let wdot = |s: &[f64]| (s[3] - KR * s[2]) / CR;
    // trapezoid rule on the 0.2 ms output grid (error ~ (0.2 ms / 20 ms)^2 of the integral)
    let mut dissipated = 0.0;
    for k in 1..samples.len() {
        let (ta, a) = (&samples[k - 1].0, &samples[k - 1].1);
        let (tb, b) = (&samples[k].0, &samples[k].1);
        dissipated += 0.5 * (tb - ta) * CR * (wdot(a).powi(2) + wdot(b).powi(2));
    }
    let e_end = energy(&samples.last().unwrap().1);
    assert!(dissipated > 0.01 * e0, "the test must exercise the damper");
    assert!(
        (e_end + dissipated - e0).abs() < 2e-3 * e0,
        "energy balance: E0 = {e0}, E = {e_end}, dissipated = {dissipated}"
    );

    // same motion with either matrix, to the integration tolerance
    let last_own = own.trajectory.iter().last().unwrap().1.to_vec();
    let last_sup = sup.trajectory.iter().last().unwrap().1.to_vec();
    let tol = [1e-7, 1e-5, 1e-7, 1e-1];
    for (i, (a, b)) in last_own.iter().zip(&last_sup).enumerate() {
        assert!((a - b).abs() < tol[i], "y[{i}]: {a} vs {b}");
    }
    for other in [&sup, &grp] {
        for ((ta, a), (tb, b)) in own.trajectory.iter().zip(other.trajectory.iter()) {
            assert_eq!(ta, tb);
            assert!((a[0] - b[0]).abs() < 1e-7, "t = {ta}: {} vs {}", a[0], b[0]);
        }
    }
}
