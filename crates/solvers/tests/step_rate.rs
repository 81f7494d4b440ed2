//! The work limit per simulated second (`Options::max_steps_per_second`): a run whose steps
//! must be far shorter than the limit allows stops early with `ErrorKind::StepRate`, keeping
//! its results up to there, instead of running on until the step budget.
//!
//! The model is an undamped oscillator `x'' = -w^2 x`: a variable-step method must resolve
//! every period, so it takes at least a few steps per period, `w / (2 pi)` periods per second:
//! its step rate is known independently of the solver.

use dycurv_solvers::*;

struct Oscillator {
    w: f64,
}

impl OdeModel for Oscillator {
    fn ode_dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        dx[0] = x[1];
        dx[1] = -self.w * self.w * x[0];
        Ok(())
    }
}

impl HybridModel for Oscillator {
    fn mode_label(&self) -> String {
        "oscillating".into()
    }
}

fn options(limit: Option<f64>) -> Options {
    Options {
        t_end: 1.0,
        rtol: 1e-6,
        atol: Tolerance::Scalar(1e-9),
        output_interval: Some(1e-3),
        max_steps_per_second: limit,
        step_rate_grace: 200,
        ..Options::default()
    }
}

#[test]
fn a_run_needing_more_steps_per_second_than_allowed_stops_with_a_report() {
    // 1e5 rad/s: about 16 000 periods per second, far more than 1000 steps per second
    for solver in [Solver::CvodeBdf, Solver::CvodeAdams, Solver::Ida] {
        let mut m = Oscillator { w: 1e5 };
        let r = solver.simulate_ode(&mut m, 0.0, &[1.0, 0.0], &options(Some(1000.0)), None);
        let e = r
            .error
            .as_ref()
            .unwrap_or_else(|| panic!("{}: no failure", solver.name()));
        match &e.kind {
            ErrorKind::StepRate {
                steps,
                elapsed,
                limit,
                mean_step,
            } => {
                assert_eq!(*limit, 1000.0);
                // stopped as soon as the grace and the rate were used up: the steps taken are
                // about 1000 per second of simulated time, or the grace
                assert!(
                    *steps as f64 <= (1000.0 * elapsed).max(200.0) + 1.0,
                    "{}: {steps} steps in {elapsed} s",
                    solver.name()
                );
                assert!((mean_step * *steps as f64 - elapsed).abs() < 1e-12);
                assert!(*elapsed < 0.9, "{}: ran to {elapsed} s", solver.name());
            }
            k => panic!("{}: {k:?}", solver.name()),
        }
        assert_eq!(e.mode, "oscillating");
        assert!(e.t > 0.0 && e.t < 1.0);
        assert_eq!(e.state.len(), 2);
        // the results up to the failure are kept
        assert!(!r.trajectory.is_empty(), "{}", solver.name());
        assert!(e.to_string().contains("steps per simulated second"), "{e}");
    }
}

#[test]
fn a_run_within_the_limit_is_untouched() {
    // 1 rad/s needs a few hundred steps over the second: the same result with and without
    // a limit of 1e5 steps per second
    for solver in [Solver::CvodeBdf, Solver::Ida] {
        let run = |limit| {
            let mut m = Oscillator { w: 1.0 };
            solver.simulate_ode(&mut m, 0.0, &[1.0, 0.0], &options(limit), None)
        };
        let (a, b) = (run(None), run(Some(1e5)));
        assert!(a.error.is_none() && b.error.is_none(), "{}", solver.name());
        assert_eq!(a.final_state, b.final_state, "{}", solver.name());
        assert!((b.final_state[0] - 1.0_f64.cos()).abs() < 1e-4);
    }
}

#[test]
fn the_limit_must_be_positive() {
    let mut m = Oscillator { w: 1.0 };
    let r = Solver::CvodeBdf.simulate_ode(&mut m, 0.0, &[1.0, 0.0], &options(Some(0.0)), None);
    match r.error.map(|e| e.kind) {
        Some(ErrorKind::InvalidInput { field, .. }) => {
            assert_eq!(field, "Options::max_steps_per_second")
        }
        k => panic!("{k:?}"),
    }
}
