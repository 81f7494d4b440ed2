//! Stick-slip oscillator: mass `m` on a belt moving at `v_b`, tied to a wall by a spring `k`,
//! Coulomb friction with static level `F_s` and kinetic level `F_k < F_s`. Modes: stick (mass
//! moves with the belt) and slip. Leaving stick is triggered by the force demand `k x`
//! exceeding the breakaway value `F_s` (Modelica style), entering stick by the relative velocity
//! reaching zero with a demand within `F_s`.
//!
//! Analytic solution (independent of the code): starting in stick at `x = 0`, breakaway at
//! `t1 = F_s / (k v_b)`. In slip `x'' = -(k/m)(x - x_k)`, `x_k = F_k / k`: an ellipse in
//! `(u, v/w)` with `u = x - x_k`, `w = sqrt(k/m)`, from `(u0, v_b/w)`, `u0 = (F_s - F_k)/k`, to
//! the mirror point `(-u0, v_b/w)`, sweeping the angle `pi + 2 atan2(v_b/w, u0)`, so
//! `T_slip = (pi + 2 atan2(v_b / w, u0)) / w`. Re-sticking happens at `x = x_k - u0`, where the
//! demand `2 F_k - F_s` is within `F_s`; the belt then carries the mass back to `x = F_s / k`,
//! taking `T_stick = 2 u0 / v_b`.

use dycurv_solvers::*;

mod common;
use common::tolerances;

const M: f64 = 1.0;
const K: f64 = 100.0;
const FS: f64 = 10.0;
const FK: f64 = 6.0;
const VB: f64 = 0.5;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Stick,
    SlipBack,
    SlipFwd,
}

struct Oscillator {
    mode: Mode,
}

impl OdeModel for Oscillator {
    fn ode_dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        match self.mode {
            Mode::Stick => {
                dx[0] = VB;
                dx[1] = 0.0;
            }
            Mode::SlipBack => {
                dx[0] = x[1];
                dx[1] = (-K * x[0] + FK) / M;
            }
            Mode::SlipFwd => {
                dx[0] = x[1];
                dx[1] = (-K * x[0] - FK) / M;
            }
        }
        Ok(())
    }
    fn ode_switches(&mut self, _t: f64, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        match self.mode {
            Mode::Stick => {
                g[0] = FS - K * x[0];
                g[1] = FS + K * x[0];
            }
            Mode::SlipBack => g[0] = VB - x[1],
            Mode::SlipFwd => g[0] = x[1] - VB,
        }
        Ok(())
    }
}

impl HybridModel for Oscillator {
    fn num_switches(&self) -> usize {
        if self.mode == Mode::Stick {
            2
        } else {
            1
        }
    }
    fn switch_info(&self, i: usize) -> SwitchInfo {
        let name = match (self.mode, i) {
            (Mode::Stick, 0) => "breakaway backward",
            (Mode::Stick, _) => "breakaway forward",
            _ => "relative velocity zero",
        };
        SwitchInfo {
            name: name.into(),
            direction: Direction::Falling,
        }
    }
    fn mode_label(&self) -> String {
        format!("{:?}", self.mode)
    }
    fn mode_class(&self) -> usize {
        usize::from(self.mode != Mode::Stick)
    }
    fn transition(
        &mut self,
        _t: f64,
        fired: &[usize],
        state: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        let x = match state {
            StateMut::Ode(x) => x,
            StateMut::Dae { y, .. } => y,
        };
        let changed = |state_changed| Transition {
            mode_changed: true,
            state_changed,
            note: None,
        };
        match self.mode {
            Mode::Stick => {
                self.mode = if fired.contains(&0) {
                    Mode::SlipBack
                } else {
                    Mode::SlipFwd
                };
                Ok(changed(false))
            }
            Mode::SlipBack | Mode::SlipFwd => {
                let demand = K * x[0];
                if demand.abs() <= FS {
                    self.mode = Mode::Stick;
                    x[1] = VB;
                    Ok(changed(true))
                } else {
                    self.mode = if self.mode == Mode::SlipBack {
                        Mode::SlipFwd
                    } else {
                        Mode::SlipBack
                    };
                    Ok(changed(false))
                }
            }
        }
    }
}

fn analytic_events(t_end: f64) -> Vec<(f64, &'static str)> {
    let w = (K / M).sqrt();
    let u0 = (FS - FK) / K;
    let t_slip = (std::f64::consts::PI + 2.0 * (VB / w).atan2(u0)) / w;
    let t_stick = 2.0 * u0 / VB;
    let mut out = vec![(FS / (K * VB), "SlipBack")];
    loop {
        let (t, m) = *out.last().unwrap();
        let next = if m == "SlipBack" {
            (t + t_slip, "Stick")
        } else {
            (t + t_stick, "SlipBack")
        };
        if next.0 >= t_end {
            return out;
        }
        out.push(next);
    }
}

fn check(r: &SimResult, label: &str, tol: f64) {
    assert!(r.is_ok(), "{label}: {:?}", r.error);
    let expect = analytic_events(3.0);
    assert_eq!(expect.len(), 9);
    assert_eq!(r.events.len(), expect.len(), "{label}: {:#?}", r.events);
    for (ev, (t, mode)) in r.events.iter().zip(&expect) {
        assert!(
            (ev.t - t).abs() < tol * t,
            "{label}: event to {mode} at {} vs {t}",
            ev.t
        );
        assert_eq!(ev.mode_after, *mode, "{label}");
        assert_eq!(
            ev.kind,
            EventKind::State,
            "{label}: no chained or repeated transitions"
        );
        if *mode == "Stick" {
            // Re-sticking at x = (2 F_k - F_s) / k.
            let x_expect = (2.0 * FK - FS) / K;
            assert!(
                (ev.state_before[0] - x_expect).abs() < 1e3 * tol * x_expect,
                "{label}: x {}",
                ev.state_before[0]
            );
        }
    }
    assert_eq!(r.stats.suppressed_roots, 0, "{label}");
    // Stick phases keep the mass on the belt: every sample in a stick interval has v = v_b.
    for (t, x) in r.trajectory.iter() {
        let in_stick = r
            .events
            .iter()
            .rev()
            .find(|e| e.t < t)
            .map(|e| e.mode_after == "Stick")
            .unwrap_or(true);
        if in_stick && r.events.iter().all(|e| (e.t - t).abs() > 1e-9) {
            assert!((x[1] - VB).abs() < 1e-12, "{label}: v({t}) = {}", x[1]);
        }
    }
}

fn options() -> Options {
    Options {
        output_interval: Some(0.01),
        chatter_window: 0.01,
        chatter_max_events: 3,
        ..tolerances(3.0, 1e-10, 1e-12)
    }
}

#[test]
fn cvode_stick_slip_matches_analytic_phases() {
    let r = Solver::CvodeBdf.simulate_ode(
        &mut Oscillator { mode: Mode::Stick },
        0.0,
        &[0.0, VB],
        &options(),
        None,
    );
    check(&r, "CVODE", 1e-7);
}

#[test]
fn rk4_by_mode_class_stick_slip() {
    let s = Solver::Rk4 {
        schedule: StepSchedule::ByModeClass(vec![1e-3, 5e-4]),
    };
    let r = s.simulate_ode(
        &mut Oscillator { mode: Mode::Stick },
        0.0,
        &[0.0, VB],
        &options(),
        None,
    );
    check(&r, "RK4", 1e-7);
    // The step follows the mode class: ~ 0.5 ms while slipping, 1 ms while sticking.
    let w = 10.0;
    let u0 = (FS - FK) / K;
    let t_slip = (std::f64::consts::PI + 2.0 * (VB / w).atan2(u0)) / w;
    let slip_time = 4.0 * t_slip + (3.0 - analytic_events(3.0)[8].0);
    let stick_time = 3.0 - slip_time;
    let expect_steps = slip_time / 5e-4 + stick_time / 1e-3;
    let steps = r.stats.steps as f64;
    // Plus one redone step per event and shortened steps at events.
    assert!(
        steps > expect_steps && steps < expect_steps + 40.0,
        "steps {steps} vs {expect_steps}"
    );
}

#[test]
fn ida_stick_slip_ode_form() {
    let r = Solver::Ida.simulate_ode(
        &mut Oscillator { mode: Mode::Stick },
        0.0,
        &[0.0, VB],
        &options(),
        None,
    );
    check(&r, "IDA", 1e-7);
}
