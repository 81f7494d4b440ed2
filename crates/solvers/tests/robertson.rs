//! Robertson's chemical kinetics (stiff), with CVODE-BDF (ODE form, analytic Jacobian) and IDA
//! (DAE form with the conservation law y1 + y2 + y3 = 1 as algebraic equation).
//!
//! References:
//! - Intermediate values: the SUNDIALS example output `examples/cvode/serial/cvRoberts_dns.out`
//!   (LLNL/sundials; printed to 7 digits, computed with rtol = 1e-4, so compared here to 1e-3
//!   relative).
//! - End value at t = 1e11: "Test Set for IVP Solvers" (F. Mazzia, F. Iavernaro, C. Magherini,
//!   University of Bari), problem ROBER reference solution
//!   y = (0.2083340149701255e-7, 0.8333360770334713e-13, 0.9999999791665050).
//! - At t = 4e10: the quasi-steady asymptotics. For large t, y3 -> 1 and y2 is quasi-steady,
//!   0.04 y1 = 1e4 y2 y3 + 3e7 y2^2, so y2 ~ 4e-6 y1 and y1' ~ -3e7 y2^2 = -4.8e-4 y1^2, i.e.
//!   y1 ~ 1 / (4.8e-4 t) (relative error of the asymptotic form below 1e-4 at t = 4e10).

use dycurv_solvers::*;

const K1: f64 = 0.04;
const K2: f64 = 1e4;
const K3: f64 = 3e7;

/// (t, y1, y2, y3) from cvRoberts_dns.out.
const SUNDIALS_EXAMPLE: [(f64, f64, f64, f64); 7] = [
    (4.0e-1, 9.851641e-01, 3.386242e-05, 1.480205e-02),
    (4.0e+00, 9.055097e-01, 2.240338e-05, 9.446793e-02),
    (4.0e+01, 7.158017e-01, 9.185037e-06, 2.841892e-01),
    (4.0e+02, 4.505360e-01, 3.223271e-06, 5.494608e-01),
    (4.0e+03, 1.832066e-01, 8.942601e-07, 8.167925e-01),
    (4.0e+04, 3.898824e-02, 1.621985e-07, 9.610116e-01),
    (4.0e+05, 4.937043e-03, 1.984465e-08, 9.950629e-01),
];
const T_REF: f64 = 1e11;
#[allow(clippy::excessive_precision)] // the published digits, verbatim
const Y_REF: [f64; 3] = [
    0.2083340149701255e-7,
    0.8333360770334713e-13,
    0.9999999791665050,
];

fn f(y: &[f64], dy: &mut [f64]) {
    dy[0] = -K1 * y[0] + K2 * y[1] * y[2];
    dy[2] = K3 * y[1] * y[1];
    dy[1] = -dy[0] - dy[2];
}

struct RobertsonOde;

impl OdeModel for RobertsonOde {
    fn ode_dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), EvalError> {
        f(y, dy);
        Ok(())
    }
    fn ode_jacobian(
        &mut self,
        _t: f64,
        y: &[f64],
        _fy: &[f64],
        mut j: faer::MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        j[(0, 0)] = -K1;
        j[(0, 1)] = K2 * y[2];
        j[(0, 2)] = K2 * y[1];
        j[(2, 0)] = 0.0;
        j[(2, 1)] = 2.0 * K3 * y[1];
        j[(2, 2)] = 0.0;
        for c in 0..3 {
            j[(1, c)] = -j[(0, c)] - j[(2, c)];
        }
        Ok(true)
    }
}
impl HybridModel for RobertsonOde {}

struct RobertsonDae {
    analytic: bool,
}

impl DaeModel for RobertsonDae {
    fn dae_dim(&self) -> usize {
        3
    }
    fn residual(&mut self, _t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> Result<(), EvalError> {
        r[0] = yp[0] - (-K1 * y[0] + K2 * y[1] * y[2]);
        r[1] = yp[1] - (K1 * y[0] - K2 * y[1] * y[2] - K3 * y[1] * y[1]);
        r[2] = y[0] + y[1] + y[2] - 1.0;
        Ok(())
    }
    fn differential_flags(&self, id: &mut [bool]) {
        id.copy_from_slice(&[true, true, false]);
    }
    fn dae_jacobian(
        &mut self,
        _t: f64,
        cj: f64,
        y: &[f64],
        _yp: &[f64],
        _res: &[f64],
        mut j: faer::MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        if !self.analytic {
            return Ok(false);
        }
        j[(0, 0)] = K1 + cj;
        j[(0, 1)] = -K2 * y[2];
        j[(0, 2)] = -K2 * y[1];
        j[(1, 0)] = -K1;
        j[(1, 1)] = K2 * y[2] + 2.0 * K3 * y[1] + cj;
        j[(1, 2)] = K2 * y[1];
        j[(2, 0)] = 1.0;
        j[(2, 1)] = 1.0;
        j[(2, 2)] = 1.0;
        Ok(true)
    }
}
impl HybridModel for RobertsonDae {}

fn options() -> Options {
    let mut times: Vec<f64> = SUNDIALS_EXAMPLE.iter().map(|r| r.0).collect();
    times.push(4e10);
    Options {
        t_end: T_REF,
        rtol: 1e-8,
        atol: Tolerance::Vector(vec![1e-14, 1e-20, 1e-14]),
        output_times: times,
        max_steps: 100_000,
        ..Options::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn check(r: &SimResult, label: &str) {
    assert!(r.is_ok(), "{label}: {:?}", r.error);
    let tr = &r.trajectory;
    // t0, 7 example times, 4e10, t_end
    assert_eq!(tr.len(), 10, "{label}: {:?}", tr.times());
    for (k, &(t, y1, y2, y3)) in SUNDIALS_EXAMPLE.iter().enumerate() {
        let i = k + 1;
        assert_eq!(tr.times()[i], t);
        let y = tr.state(i);
        assert!(rel(y[0], y1) < 1e-3, "{label} t={t}: y1 {} vs {y1}", y[0]);
        assert!(rel(y[1], y2) < 1e-3, "{label} t={t}: y2 {} vs {y2}", y[1]);
        assert!(rel(y[2], y3) < 1e-3, "{label} t={t}: y3 {} vs {y3}", y[2]);
    }
    // t = 4e10: quasi-steady asymptotics.
    let y = tr.state(8);
    assert_eq!(tr.times()[8], 4e10);
    let t = 4e10;
    assert!(
        (y[0] * 4.8e-4 * t - 1.0).abs() < 1e-4,
        "{label}: y1(4e10) = {}",
        y[0]
    );
    let y2_qss = K1 * y[0] / (K2 * y[2] + K3 * y[1]);
    assert!(
        rel(y[1], y2_qss) < 1e-4,
        "{label}: y2(4e10) = {} vs QSS {y2_qss}",
        y[1]
    );
    // t = 1e11: Bari test-set reference.
    let y = tr.state(9);
    assert_eq!(tr.times()[9], T_REF);
    assert!(
        rel(y[0], Y_REF[0]) < 1e-5,
        "{label}: y1(1e11) {} vs {}",
        y[0],
        Y_REF[0]
    );
    assert!(
        rel(y[1], Y_REF[1]) < 1e-5,
        "{label}: y2(1e11) {} vs {}",
        y[1],
        Y_REF[1]
    );
    assert!(
        (y[2] - Y_REF[2]).abs() < 1e-12,
        "{label}: y3(1e11) {} vs {}",
        y[2],
        Y_REF[2]
    );
    // Mass conservation along the run.
    for (t, y) in tr.iter() {
        assert!(
            (y[0] + y[1] + y[2] - 1.0).abs() < 1e-10,
            "{label}: sum at {t}"
        );
    }
}

#[test]
fn cvode_bdf_robertson() {
    let r =
        Solver::CvodeBdf.simulate_ode(&mut RobertsonOde, 0.0, &[1.0, 0.0, 0.0], &options(), None);
    check(&r, "CVODE");
    assert!(r.stats.analytic_jacobian);
    assert_eq!(
        r.stats.rhs_evals_jacobian, 0,
        "analytic Jacobian: no difference quotients"
    );
}

/// IDA on the DAE form from the consistent start `y = (1, 0, 0)`, `y' = (-k1, k1, 0)`, with the
/// analytic iteration matrix or IDA's difference quotients.
fn ida_robertson(analytic: bool) -> SimResult {
    let mut m = RobertsonDae { analytic };
    Solver::Ida.simulate_dae(
        &mut m,
        0.0,
        &[1.0, 0.0, 0.0],
        &[-K1, K1, 0.0],
        &options(),
        None,
    )
}

#[test]
fn ida_robertson_dae_dq_jacobian() {
    let r = ida_robertson(false);
    check(&r, "IDA (DQ)");
    assert!(!r.stats.analytic_jacobian);
    assert!(r.stats.rhs_evals_jacobian > 0);
    // Residual evaluations counted in the callbacks include the difference quotients.
    assert!(r.stats.rhs_evals >= r.stats.rhs_evals_jacobian + r.stats.steps);
}

#[test]
fn ida_robertson_dae_analytic_jacobian() {
    let r = ida_robertson(true);
    check(&r, "IDA (analytic)");
    assert!(r.stats.analytic_jacobian);
    assert_eq!(r.stats.rhs_evals_jacobian, 0);
}

/// `Options::ida_delta_cj` reaches IDA: keeping the iteration matrix until `c_j` changes by
/// 90 % (SUNDIALS' default: 25 %) forms fewer matrices on the stiff Robertson problem, and the
/// solution still meets the published values.
#[test]
fn ida_delta_cj_keeps_the_iteration_matrix_longer() {
    let run = |dcj: Option<f64>| {
        let mut m = RobertsonDae { analytic: true };
        let o = Options {
            ida_delta_cj: dcj,
            ..options()
        };
        Solver::Ida.simulate_dae(&mut m, 0.0, &[1.0, 0.0, 0.0], &[-K1, K1, 0.0], &o, None)
    };
    let (d, w) = (run(None), run(Some(0.9)));
    check(&d, "IDA default dcj");
    check(&w, "IDA dcj 0.9");
    assert!(
        w.stats.jacobian_evals < d.stats.jacobian_evals,
        "Jacobians: {} with dcj 0.9, {} by default",
        w.stats.jacobian_evals,
        d.stats.jacobian_evals
    );
    for bad in [-1.0, 0.0, 1.0, f64::NAN] {
        let r = run(Some(bad));
        let e = r.error.expect("refused");
        assert!(e.to_string().contains("ida_delta_cj"), "{e}");
    }
}
