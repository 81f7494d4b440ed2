//! The solvers' fixed-step RK4 on a model of the multibody core (a body on a spring), checked
//! against the closed-form motion. It lives here, not in `crates/multibody/tests`, because it
//! needs an integrator: the core builds and tests without `dycurv-solvers` (and SUNDIALS).

#[path = "../crates/multibody/tests/common/mod.rs"]
mod common;
use common::oscillator;
use dycurv_solvers::{Options, Solver, StepSchedule};

/// Undamped oscillator under the solvers' fixed-step RK4: the global state error falls 16 times
/// when the step is halved (fourth order), and the energy error 32 times (for a linear system
/// RK4's only energy error is its amplitude factor `1 - (w h)^6 / 144` per step, i.e. `h^5`
/// over a fixed time).
#[test]
fn rk4_conserves_energy_to_its_order() {
    let (m, k): (f64, f64) = (2.0, 800.0);
    let w = (k / m).sqrt();
    let t_end = 2.0;
    let errors = |h: f64| {
        let mut sys = oscillator(m, k, 0.0);
        let x0 = [0.01, 0.0];
        let o = Options {
            t_end,
            output_interval: Some(t_end),
            ..Options::default()
        };
        let r = Solver::Rk4 {
            schedule: StepSchedule::Fixed(h),
        }
        .simulate_ode(&mut sys, 0.0, &x0, &o, None);
        assert!(r.error.is_none());
        let x = &r.final_state;
        let exact = 0.01 * (w * t_end).cos();
        let e0 = 0.5 * k * 0.01f64.powi(2);
        let e = 0.5 * k * x[0] * x[0] + 0.5 * m * x[1] * x[1];
        ((x[0] - exact).abs(), (e - e0).abs() / e0)
    };
    let (s1, e1) = errors(2e-3);
    let (s2, e2) = errors(1e-3);
    assert!(e1 > 0.0 && e2 > 0.0);
    let (rs, re) = (s1 / s2, e1 / e2);
    assert!((14.0..18.5).contains(&rs), "state error ratio {rs}");
    assert!((28.0..36.0).contains(&re), "energy error ratio {re}");
}
