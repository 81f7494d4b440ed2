//! Index-1 DAE with IDA: `x' = -z`, `0 = z - c x^3`, with `c = 1` until `x` falls to `0.3` and
//! `c = 2` afterwards (a mode change that makes the algebraic variable jump).
//!
//! Closed form: with `c = 1`, `x' = -x^3`, so `x = x0 / sqrt(1 + 2 x0^2 t)`; from `x0 = 1` the
//! switch `x = 0.3` happens at `t_s = (1 / 0.09 - 1) / 2`; afterwards
//! `x = 0.3 / sqrt(1 + 4 * 0.09 (t - t_s))`. At the switch `z` jumps from `0.3^3` to
//! `2 * 0.3^3`, which only a consistent-IC computation after the event can provide.

use dycurv_solvers::*;

mod common;
use common::{mode_change, tolerances};

const XS: f64 = 0.3;

fn t_switch() -> f64 {
    (1.0 / (XS * XS) - 1.0) / 2.0
}

fn x_exact(t: f64) -> f64 {
    let ts = t_switch();
    if t <= ts {
        1.0 / (1.0 + 2.0 * t).sqrt()
    } else {
        XS / (1.0 + 4.0 * XS * XS * (t - ts)).sqrt()
    }
}

struct Cubic {
    c: f64,
}

impl DaeModel for Cubic {
    fn dae_dim(&self) -> usize {
        2
    }
    fn residual(&mut self, _t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> Result<(), EvalError> {
        r[0] = yp[0] + y[1];
        r[1] = y[1] - self.c * y[0].powi(3);
        Ok(())
    }
    fn differential_flags(&self, id: &mut [bool]) {
        id.copy_from_slice(&[true, false]);
    }
    fn dae_switches(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), EvalError> {
        g[0] = y[0] - XS;
        Ok(())
    }
}

impl HybridModel for Cubic {
    fn num_switches(&self) -> usize {
        usize::from(self.c == 1.0)
    }
    fn switch_info(&self, _i: usize) -> SwitchInfo {
        SwitchInfo {
            name: "x reaches 0.3".into(),
            direction: Direction::Falling,
        }
    }
    fn mode_label(&self) -> String {
        format!("c = {}", self.c)
    }
    fn transition(
        &mut self,
        _t: f64,
        _f: &[usize],
        _s: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        self.c = 2.0;
        Ok(mode_change(Some("c: 1 -> 2")))
    }
}

#[test]
fn calc_ic_repairs_inconsistent_start_and_constraint_holds_through_a_mode_change() {
    let opts = Options {
        output_interval: Some(0.1),
        record_event_samples: true,
        ..tolerances(10.0, 1e-9, 1e-11)
    };
    let mut m = Cubic { c: 1.0 };
    // z0 = 5 and x'(0) = 0 are inconsistent (consistent: z0 = 1, x'(0) = -1).
    let r = Solver::Ida.simulate_dae(&mut m, 0.0, &[1.0, 5.0], &[0.0, 0.0], &opts, None);
    assert!(r.is_ok(), "{:?}", r.error);
    let tr = &r.trajectory;
    assert_eq!(tr.times()[0], 0.0);
    assert!(
        (tr.state(0)[1] - 1.0).abs() < 1e-10,
        "z(0) = {}",
        tr.state(0)[1]
    );
    assert!(
        (tr.derivative(0).unwrap()[0] + 1.0).abs() < 1e-8,
        "x'(0) = {:?}",
        tr.derivative(0)
    );

    // One event, at the closed-form switching time.
    assert_eq!(r.events.len(), 1);
    let ev = &r.events[0];
    let ts = t_switch();
    assert!((ev.t - ts).abs() < 1e-7 * ts, "switch at {} vs {ts}", ev.t);
    assert_eq!(ev.note.as_deref(), Some("c: 1 -> 2"));
    assert!(
        (ev.state_after[1] - XS.powi(3)).abs() < 1e-8,
        "z before CalcIC is the old branch"
    );

    // Constraint and closed form along the run; at the event the trajectory holds the state
    // before (c = 1 branch) and after the consistent-IC computation (c = 2 branch).
    let mut seen_event_pair = 0;
    for (i, (t, y)) in tr.iter().enumerate() {
        let after = t > ev.t || (t == ev.t && i > 0 && tr.times()[i - 1] == t);
        let c = if after { 2.0 } else { 1.0 };
        assert!(
            (y[1] - c * y[0].powi(3)).abs() < 1e-9,
            "constraint at t = {t}: {y:?}"
        );
        assert!(
            (y[0] - x_exact(t)).abs() < 1e-7 * x_exact(t),
            "x({t}) = {} vs {}",
            y[0],
            x_exact(t)
        );
        let yp = tr.derivative(i).unwrap();
        assert!((yp[0] + y[1]).abs() < 1e-7, "x' = -z at t = {t}");
        if t == ev.t {
            seen_event_pair += 1;
        }
    }
    assert_eq!(seen_event_pair, 2);
    assert!(r.stats.calc_ic_calls >= 2);
    assert_eq!(r.final_mode, "c = 2");
}

#[test]
fn consistent_start_without_calc_ic() {
    let opts = Options {
        calc_ic_at_start: false,
        ..tolerances(2.0, 1e-9, 1e-11)
    };
    let r = Solver::Ida.simulate_dae(
        &mut Cubic { c: 1.0 },
        0.0,
        &[1.0, 1.0],
        &[-1.0, 3.0],
        &opts,
        None,
    );
    assert!(r.is_ok(), "{:?}", r.error);
    assert_eq!(r.stats.calc_ic_calls, 0);
    assert!((r.final_state[0] - x_exact(2.0)).abs() < 1e-7);
}
