//! Driver features: known stop times met exactly, a guard that demands a change at a stop
//! time, extra output times, mode-dependent guard counts.

use dycurv_solvers::*;

mod common;
use common::{every_solver, mode_change, tolerances};

/// `x' = +1` in mode A, `x' = -1` in mode B; mode A's guard is a schedule that turns negative
/// just after `t = 1` (discontinuous in t), declared as a stop time. Exact: `x = t` up to 1, then
/// `x = 2 - t`.
struct Schedule {
    b: bool,
    declare_stop: bool,
}

impl OdeModel for Schedule {
    fn ode_dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        dx[0] = if self.b { -1.0 } else { 1.0 };
        Ok(())
    }
    fn ode_switches(&mut self, t: f64, _x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = if t <= 1.0 { 1.0 } else { -1.0 };
        Ok(())
    }
}

impl HybridModel for Schedule {
    fn num_switches(&self) -> usize {
        usize::from(!self.b)
    }
    fn switch_info(&self, _i: usize) -> SwitchInfo {
        SwitchInfo {
            name: "schedule".into(),
            direction: Direction::Falling,
        }
    }
    fn mode_label(&self) -> String {
        if self.b {
            "B".into()
        } else {
            "A".into()
        }
    }
    fn transition(
        &mut self,
        _t: f64,
        _f: &[usize],
        _s: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        self.b = true;
        Ok(mode_change(None))
    }
    fn stop_times(&self, t0: f64, t1: f64) -> Vec<f64> {
        if self.declare_stop && t0 < 1.0 && 1.0 <= t1 {
            vec![1.0]
        } else {
            Vec::new()
        }
    }
}

fn all_ode_solvers() -> Vec<Solver> {
    every_solver(0.03)
}

#[test]
fn stop_time_is_met_exactly_and_its_guard_fires_there() {
    let opts = Options {
        output_times: vec![0.5, 1.5],
        ..tolerances(2.0, 1e-10, 1e-12)
    };
    for s in all_ode_solvers() {
        let mut m = Schedule {
            b: false,
            declare_stop: true,
        };
        let r = s.simulate_ode(&mut m, 0.0, &[0.0], &opts, None);
        assert!(r.is_ok(), "{}: {:?}", s.name(), r.error);
        assert_eq!(r.events.len(), 1, "{}", s.name());
        let ev = &r.events[0];
        assert_eq!(ev.t, 1.0, "{}: the stop time is met exactly", s.name());
        assert_eq!(ev.kind, EventKind::StopTime);
        assert_eq!(
            (ev.mode_before.as_str(), ev.mode_after.as_str()),
            ("A", "B")
        );
        assert!(
            (ev.state_before[0] - 1.0).abs() < 1e-12,
            "{}: x(1) = {}",
            s.name(),
            ev.state_before[0]
        );
        let tr = &r.trajectory;
        assert_eq!(tr.times(), &[0.0, 0.5, 1.5, 2.0], "{}", s.name());
        assert!((tr.state(1)[0] - 0.5).abs() < 1e-12);
        assert!(
            (tr.state(2)[0] - 0.5).abs() < 1e-12,
            "{}: x(1.5) = {}",
            s.name(),
            tr.state(2)[0]
        );
        assert!(
            r.final_state[0].abs() < 1e-12,
            "{}: x(2) = {}",
            s.name(),
            r.final_state[0]
        );
        assert_eq!(r.t_final, 2.0);
        assert_eq!(r.final_mode, "B");
    }
}

#[test]
fn without_stop_time_root_finding_locates_the_discontinuous_guard() {
    let opts = tolerances(2.0, 1e-10, 1e-12);
    for s in all_ode_solvers() {
        let mut m = Schedule {
            b: false,
            declare_stop: false,
        };
        let r = s.simulate_ode(&mut m, 0.0, &[0.0], &opts, None);
        assert!(r.is_ok(), "{}: {:?}", s.name(), r.error);
        assert_eq!(r.events.len(), 1);
        assert_eq!(r.events[0].kind, EventKind::State);
        assert!(
            (r.events[0].t - 1.0).abs() < 1e-9,
            "{}: {}",
            s.name(),
            r.events[0].t
        );
        assert!(
            r.final_state[0].abs() < 1e-8,
            "{}: x(2) = {}",
            s.name(),
            r.final_state[0]
        );
    }
}

/// A caller-side trait object combining both model traits.
trait AnyOdeModel: OdeModel + HybridModel {}
impl<T: OdeModel + HybridModel> AnyOdeModel for T {}

#[test]
fn trait_objects_can_be_simulated() {
    let mut concrete = Schedule {
        b: false,
        declare_stop: true,
    };
    let model: &mut dyn AnyOdeModel = &mut concrete;
    let opts = Options {
        t_end: 2.0,
        ..Options::default()
    };
    let r = Solver::CvodeBdf.simulate_ode(model, 0.0, &[0.0], &opts, None);
    assert!(r.is_ok(), "{:?}", r.error);
    assert_eq!(r.final_mode, "B");
    assert!(r.final_state[0].abs() < 1e-6);
}
