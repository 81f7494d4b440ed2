//! Prothero–Robinson stiff test problem `y' = lambda (y - phi(t)) + phi'(t)`, `phi = sin`,
//! `lambda = -1e4`, exact solution `y = sin t` for `y(0) = 0`.
//!
//! Classical RK4 is stable only for `h |lambda| < 2.785` (the real stability interval of RK4),
//! so it needs `h < 2.8e-4` whatever the accuracy wanted; BDF is A(alpha)-stable and its step
//! follows the smooth solution. Both are run to the same accuracy and the function evaluations
//! (all of them, including difference-quotient Jacobians) are compared.

use dycurv_solvers::*;

mod common;
use common::tolerances;

const LAMBDA: f64 = -1e4;
const T_END: f64 = 10.0;

struct ProtheroRobinson;

impl OdeModel for ProtheroRobinson {
    fn ode_dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), EvalError> {
        dy[0] = LAMBDA * (y[0] - t.sin()) + t.cos();
        Ok(())
    }
}
impl HybridModel for ProtheroRobinson {}

fn max_error(r: &SimResult) -> f64 {
    r.trajectory
        .iter()
        .map(|(t, y)| (y[0] - t.sin()).abs())
        .fold(0.0, f64::max)
}

fn opts(rtol: f64, atol: f64) -> Options {
    Options {
        output_interval: Some(0.01),
        ..tolerances(T_END, rtol, atol)
    }
}

#[test]
fn bdf_needs_ten_times_fewer_evaluations_than_rk4_for_equal_accuracy() {
    let rk4 = Solver::Rk4 {
        schedule: StepSchedule::Fixed(2.5e-4),
    };
    let r_rk4 = rk4.simulate_ode(&mut ProtheroRobinson, 0.0, &[0.0], &opts(1e-6, 1e-8), None);
    assert!(r_rk4.is_ok(), "{:?}", r_rk4.error);
    let e_rk4 = max_error(&r_rk4);

    let r_bdf =
        Solver::CvodeBdf.simulate_ode(&mut ProtheroRobinson, 0.0, &[0.0], &opts(1e-9, 1e-11), None);
    assert!(r_bdf.is_ok(), "{:?}", r_bdf.error);
    let e_bdf = max_error(&r_bdf);
    println!(
        "RK4 error {e_rk4:e}, {} evals; BDF error {e_bdf:e}, {} evals ({} for DQ Jacobians)",
        r_rk4.stats.rhs_evals, r_bdf.stats.rhs_evals, r_bdf.stats.rhs_evals_jacobian
    );

    assert!(
        e_bdf <= e_rk4,
        "BDF error {e_bdf:e} must not exceed RK4 error {e_rk4:e}"
    );
    assert!(!r_bdf.stats.analytic_jacobian);
    assert!(
        r_bdf.stats.rhs_evals_jacobian > 0,
        "difference-quotient Jacobian evaluations are counted"
    );
    assert!(
        r_rk4.stats.rhs_evals >= 10 * r_bdf.stats.rhs_evals,
        "RK4 {} vs BDF {} evaluations",
        r_rk4.stats.rhs_evals,
        r_bdf.stats.rhs_evals
    );
}

#[test]
fn rk4_beyond_its_stability_limit_blows_up() {
    // h |lambda| = 3 > 2.785: the amplification factor is 1.375 per step.
    let rk4 = Solver::Rk4 {
        schedule: StepSchedule::Fixed(3e-4),
    };
    let r = rk4.simulate_ode(&mut ProtheroRobinson, 0.0, &[0.0], &opts(1e-6, 1e-8), None);
    let e = r.error.expect("unstable RK4 must stop with an error");
    assert!(matches!(e.kind, ErrorKind::NonFinite { .. }), "{e}");
    assert!(e.t < T_END);
    // Everything up to the failure is kept.
    assert!(!r.trajectory.is_empty());
}
