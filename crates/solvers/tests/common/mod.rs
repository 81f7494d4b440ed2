//! Set-up shared by the solver integration tests (each test crate uses a part of it).
#![allow(dead_code)]

use dycurv_solvers::*;

/// Every solver: RK4 with the fixed step `rk4_step` (s), CVODE BDF and Adams, IDA.
pub fn every_solver(rk4_step: f64) -> Vec<Solver> {
    vec![
        Solver::Rk4 {
            schedule: StepSchedule::Fixed(rk4_step),
        },
        Solver::CvodeBdf,
        Solver::CvodeAdams,
        Solver::Ida,
    ]
}

/// Default options but the end time `t_end` (s), the relative tolerance `rtol` and the scalar
/// absolute tolerance `atol`.
pub fn tolerances(t_end: f64, rtol: f64, atol: f64) -> Options {
    Options {
        t_end,
        rtol,
        atol: Tolerance::Scalar(atol),
        ..Options::default()
    }
}

/// A transition that changed the discrete mode and left the state alone.
pub fn mode_change(note: Option<&str>) -> Transition {
    Transition {
        mode_changed: true,
        state_changed: false,
        note: note.map(str::to_owned),
    }
}
