//! Failure handling: panics in callbacks, fatal and recoverable model errors, chattering, event
//! iteration limits, step budgets, bad input. Every failure must come back as a `SimResult`
//! with an error (never an abort or an unwinding panic), keeping everything computed before it.

use dycurv_solvers::*;

mod common;
use common::{every_solver, mode_change};

/// x' = -x, with switchable misbehaviour after t = 0.5.
struct Decay {
    panic_in: &'static str,
    fatal: bool,
    recoverable: bool,
}

impl Decay {
    fn new() -> Self {
        Decay {
            panic_in: "",
            fatal: false,
            recoverable: false,
        }
    }
}

impl OdeModel for Decay {
    fn ode_dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        if t > 0.5 {
            if self.panic_in == "rhs" {
                panic!("boom in rhs at t = {t}");
            }
            if self.fatal {
                return Err(EvalError::Fatal("table lookup out of range".into()));
            }
            if self.recoverable {
                return Err(EvalError::Recoverable("contact state outside table".into()));
            }
        }
        dx[0] = -x[0];
        Ok(())
    }
    fn ode_switches(&mut self, t: f64, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        if t > 0.5 && self.panic_in == "switches" {
            panic!("boom in switches");
        }
        g[0] = x[0] - 0.1; // never reached before t = 2.3
        Ok(())
    }
}

impl HybridModel for Decay {
    fn num_switches(&self) -> usize {
        1
    }
    fn switch_info(&self, _i: usize) -> SwitchInfo {
        SwitchInfo {
            name: "x above 0.1".into(),
            direction: Direction::Falling,
        }
    }
}

impl DaeModel for Decay {
    fn dae_dim(&self) -> usize {
        1
    }
    fn residual(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> Result<(), EvalError> {
        self.rhs(t, y, r)?;
        r[0] = yp[0] - r[0];
        Ok(())
    }
    fn differential_flags(&self, id: &mut [bool]) {
        id[0] = true;
    }
    fn dae_switches(
        &mut self,
        t: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), EvalError> {
        self.ode_switches(t, y, g)
    }
}

/// Declares a switching function but never writes it (a model bug).
struct Forgetful;

impl OdeModel for Forgetful {
    fn ode_dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        dx[0] = -x[0];
        Ok(())
    }
}

impl HybridModel for Forgetful {
    fn num_switches(&self) -> usize {
        1
    }
}

#[test]
fn unwritten_switch_output_is_reported_not_read_as_garbage() {
    for s in solvers() {
        let r = s.simulate_ode(&mut Forgetful, 0.0, &[1.0], &opts(), None);
        match r.error.map(|e| e.kind) {
            Some(ErrorKind::NonFinite { callback, index: 0 }) => {
                assert!(callback.ends_with("switches"), "{}: {callback}", s.name())
            }
            k => panic!("{}: {k:?}", s.name()),
        }
    }
}

fn opts() -> Options {
    Options {
        t_end: 1.0,
        output_interval: Some(0.1),
        ..Options::default()
    }
}

fn solvers() -> Vec<Solver> {
    every_solver(1e-3)
}

#[test]
fn panicking_rhs_yields_error_result_for_every_solver() {
    for s in solvers() {
        let mut m = Decay {
            panic_in: "rhs",
            ..Decay::new()
        };
        let r = s.simulate_ode(&mut m, 0.0, &[1.0], &opts(), None);
        let e = r
            .error
            .clone()
            .unwrap_or_else(|| panic!("{}: expected an error", s.name()));
        match &e.kind {
            ErrorKind::Panic { callback, message } => {
                // IDA calls the ODE right-hand side through its residual callback.
                let expect = if s == Solver::Ida { "residual" } else { "rhs" };
                assert_eq!(*callback, expect, "{}", s.name());
                assert!(message.contains("boom in rhs"), "{}: {message}", s.name());
            }
            k => panic!("{}: expected a panic error, got {k}", s.name()),
        }
        assert!(e.t > 0.5, "{}: panic reported at t = {}", s.name(), e.t);
        // Samples at 0, 0.1, ..., 0.4 survive (0.5 too unless a stage beyond 0.5 was needed to
        // reach it), and follow exp(-t).
        let tr = &r.trajectory;
        assert!(tr.len() >= 5, "{}: {:?}", s.name(), tr.times());
        for (t, x) in tr.iter() {
            assert!(t <= 0.5 + 1e-12);
            assert!((x[0] - (-t).exp()).abs() < 1e-5, "{}", s.name());
        }
        assert!(!e.state.is_empty());
    }
}

#[test]
fn panicking_dae_residual_and_root_function() {
    let mut m = Decay {
        panic_in: "rhs",
        ..Decay::new()
    };
    let r = Solver::Ida.simulate_dae(&mut m, 0.0, &[1.0], &[-1.0], &opts(), None);
    assert!(
        matches!(
            r.error.as_ref().map(|e| &e.kind),
            Some(ErrorKind::Panic {
                callback: "residual",
                ..
            })
        ),
        "{:?}",
        r.error
    );

    let mut m = Decay {
        panic_in: "switches",
        ..Decay::new()
    };
    let r = Solver::CvodeBdf.simulate_ode(&mut m, 0.0, &[1.0], &opts(), None);
    assert!(
        matches!(
            r.error.as_ref().map(|e| &e.kind),
            Some(ErrorKind::Panic {
                callback: "ode_switches",
                ..
            })
        ),
        "{:?}",
        r.error
    );
}

#[test]
fn fatal_model_error_stops_with_model_error() {
    for s in solvers() {
        let mut m = Decay {
            fatal: true,
            ..Decay::new()
        };
        let r = s.simulate_ode(&mut m, 0.0, &[1.0], &opts(), None);
        let e = r.error.expect("error");
        match e.kind {
            ErrorKind::Model {
                callback: "rhs" | "residual",
                error: EvalError::Fatal(m),
            } => {
                assert!(m.contains("out of range"))
            }
            k => panic!("{}: {k}", s.name()),
        }
        assert!(e.t > 0.5);
    }
}

#[test]
fn persistent_recoverable_error_stops_without_hanging() {
    // The model refuses every evaluation beyond t = 0.5: SUNDIALS shrinks the step until
    // t + h == t. The engine notices that time no longer advances and stops.
    for s in [Solver::CvodeBdf, Solver::Ida] {
        let mut m = Decay {
            recoverable: true,
            ..Decay::new()
        };
        let r = s.simulate_ode(&mut m, 0.0, &[1.0], &opts(), None);
        let e = r.error.expect("error");
        let last = match &e.kind {
            ErrorKind::Stalled {
                last_model_error, ..
            } => last_model_error,
            ErrorKind::Sundials {
                error,
                last_model_error,
            } => {
                assert!(error.name.starts_with("CV_") || error.name.starts_with("IDA_"));
                last_model_error
            }
            k => panic!("{}: {k}", s.name()),
        };
        assert!(
            matches!(last, Some(EvalError::Recoverable(_))),
            "{}",
            s.name()
        );
        assert!(e.t > 0.49 && e.t <= 0.5 + 1e-9, "{}: t = {}", s.name(), e.t);
        assert!(
            r.stats.steps < 100_000,
            "{}: {} steps",
            s.name(),
            r.stats.steps
        );
        let text = e.to_string();
        assert!(text.contains("contact state outside table"), "{text}");
    }
}

#[test]
fn step_budget_gives_too_much_work() {
    let o = Options {
        max_steps: 5,
        ..opts()
    };
    let r = Solver::CvodeBdf.simulate_ode(&mut Decay::new(), 0.0, &[1.0], &o, None);
    match r.error.map(|e| e.kind) {
        Some(ErrorKind::Sundials { error, .. }) => assert_eq!(error.name, "CV_TOO_MUCH_WORK"),
        k => panic!("{k:?}"),
    }
    let r = Solver::Ida.simulate_ode(&mut Decay::new(), 0.0, &[1.0], &o, None);
    match r.error.map(|e| e.kind) {
        Some(ErrorKind::Sundials { error, .. }) => assert_eq!(error.name, "IDA_TOO_MUCH_WORK"),
        k => panic!("{k:?}"),
    }
    let s = Solver::Rk4 {
        schedule: StepSchedule::Fixed(1e-3),
    };
    let r = s.simulate_ode(&mut Decay::new(), 0.0, &[1.0], &o, None);
    assert!(matches!(
        r.error.map(|e| e.kind),
        Some(ErrorKind::MaxSteps { .. })
    ));
}

#[test]
fn bad_input_names_the_field() {
    let s = Solver::CvodeBdf;
    let field = |r: SimResult| match r.error.map(|e| e.kind) {
        Some(ErrorKind::InvalidInput { field, .. }) => field,
        k => panic!("{k:?}"),
    };
    assert_eq!(
        field(s.simulate_ode(&mut Decay::new(), 0.0, &[1.0, 2.0], &opts(), None)),
        "initial state"
    );
    let o = Options {
        rtol: -1.0,
        ..opts()
    };
    assert_eq!(
        field(s.simulate_ode(&mut Decay::new(), 0.0, &[1.0], &o, None)),
        "Options::rtol"
    );
    let o = Options {
        atol: Tolerance::Vector(vec![1.0, 1.0]),
        ..opts()
    };
    assert_eq!(
        field(s.simulate_ode(&mut Decay::new(), 0.0, &[1.0], &o, None)),
        "Options::atol"
    );
    let o = Options {
        t_end: -1.0,
        ..opts()
    };
    assert_eq!(
        field(s.simulate_ode(&mut Decay::new(), 0.0, &[1.0], &o, None)),
        "Options::t_end"
    );
    assert_eq!(
        field(s.simulate_ode(&mut Decay::new(), 0.0, &[f64::NAN], &opts(), None)),
        "initial state[0]"
    );
    let rk = Solver::Rk4 {
        schedule: StepSchedule::ByModeClass(vec![1e-3, 0.0]),
    };
    assert_eq!(
        field(rk.simulate_ode(&mut Decay::new(), 0.0, &[1.0], &opts(), None)),
        "StepSchedule step[1]"
    );
}

#[test]
fn dae_form_needs_ida() {
    let rk = Solver::Rk4 {
        schedule: StepSchedule::Fixed(1e-3),
    };
    let r = rk.simulate_dae(&mut Decay::new(), 0.0, &[1.0], &[-1.0], &opts(), None);
    assert!(matches!(
        r.error.map(|e| e.kind),
        Some(ErrorKind::Unsupported { form: "DAE", .. })
    ));
}

/// Relay `x' = -1` (mode Down) / `x' = +1` (mode Up) switching at `x = -band` / `x = +band`.
/// With `band > 0` it oscillates with period `4 band` (chattering); with `band = 0` the new
/// mode's guard demands an immediate switch back (an endless event iteration).
struct Relay {
    up: bool,
    band: f64,
}

impl OdeModel for Relay {
    fn ode_dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        dx[0] = if self.up { 1.0 } else { -1.0 };
        Ok(())
    }
    fn ode_switches(&mut self, _t: f64, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = if self.up {
            self.band - x[0]
        } else {
            x[0] + self.band
        };
        Ok(())
    }
}

impl HybridModel for Relay {
    fn num_switches(&self) -> usize {
        1
    }
    fn switch_info(&self, _i: usize) -> SwitchInfo {
        let name = if self.up {
            "relay: x reaches +band"
        } else {
            "relay: x reaches -band"
        };
        SwitchInfo {
            name: name.into(),
            direction: Direction::Falling,
        }
    }
    fn mode_label(&self) -> String {
        if self.up {
            "up".into()
        } else {
            "down".into()
        }
    }
    fn transition(
        &mut self,
        _t: f64,
        _f: &[usize],
        _s: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        self.up = !self.up;
        Ok(mode_change(None))
    }
}

#[test]
fn chattering_is_detected_and_names_the_guards() {
    let o = Options {
        t_end: 2.0,
        chatter_window: 1e-3,
        chatter_max_events: 50,
        ..Options::default()
    };
    for s in [
        Solver::CvodeBdf,
        Solver::Ida,
        Solver::Rk4 {
            schedule: StepSchedule::Fixed(1e-3),
        },
    ] {
        let mut m = Relay {
            up: false,
            band: 1e-6,
        };
        let r = s.simulate_ode(&mut m, 0.0, &[1.0], &o, None);
        let e = r
            .error
            .clone()
            .unwrap_or_else(|| panic!("{}: no error", s.name()));
        match &e.kind {
            ErrorKind::Chattering { count, guards, .. } => {
                assert!(*count > 50);
                assert!(
                    guards.iter().any(|g| g == "relay: x reaches -band"),
                    "{guards:?}"
                );
                assert!(
                    guards.iter().any(|g| g == "relay: x reaches +band"),
                    "{guards:?}"
                );
            }
            k => panic!("{}: {k}", s.name()),
        }
        // First switch when x reaches -band at t = 1 + band; chattering stops the run soon after.
        assert!(
            (r.events[0].t - (1.0 + 1e-6)).abs() < 1e-9,
            "{}: {}",
            s.name(),
            r.events[0].t
        );
        assert!(e.t > 1.0 && e.t < 1.0 + 1e-3, "{}: {}", s.name(), e.t);
        // Successive switches are 2 band apart.
        let dt = r.events[2].t - r.events[1].t;
        assert!((dt - 2e-6).abs() < 1e-9, "{}: {dt}", s.name());
        assert!(e.to_string().contains("relay: x reaches"));
    }
}

#[test]
fn endless_event_iteration_is_bounded_and_names_the_guards() {
    let o = Options {
        t_end: 2.0,
        max_event_iterations: 7,
        ..Options::default()
    };
    for s in [
        Solver::CvodeBdf,
        Solver::Rk4 {
            schedule: StepSchedule::Fixed(1e-3),
        },
    ] {
        let mut m = Relay {
            up: false,
            band: 0.0,
        };
        let r = s.simulate_ode(&mut m, 0.0, &[1.0], &o, None);
        match r.error.map(|e| e.kind) {
            Some(ErrorKind::EventIteration { limit, guards }) => {
                assert_eq!(limit, 7);
                assert!(guards[0].starts_with("relay: x reaches"), "{guards:?}");
            }
            k => panic!("{}: {k:?}", s.name()),
        }
        assert_eq!(r.events.len(), 7);
        assert!(r.events.iter().all(|e| (e.t - 1.0).abs() < 1e-9));
        assert_eq!(r.events[1].kind, EventKind::Chained);
    }
}
