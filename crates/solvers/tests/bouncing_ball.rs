//! Bouncing ball with restitution `e`, dropped from rest at height `h0`.
//!
//! Closed form (independent of any solver): first impact at `t1 = sqrt(2 h0 / g)` with speed
//! `v1 = sqrt(2 g h0)`; after impact `k` the ball leaves at `e^k v1`, so consecutive impacts are
//! `2 e^k v1 / g` apart, apex `k` is reached `e^k v1 / g` after impact `k` at height
//! `h0 e^(2k)`, and the mechanical energy per unit mass after impact `k` is `g h0 e^(2k)`.

use dycurv_solvers::*;

mod common;
use common::tolerances;

const G: f64 = 9.81;
const H0: f64 = 10.0;
const E: f64 = 0.8;
const T_END: f64 = 8.0;

/// Closed-form impact and apex times/heights up to `T_END`.
fn closed_form() -> (Vec<f64>, Vec<(f64, f64)>) {
    let v1 = (2.0 * G * H0).sqrt();
    let mut impacts = vec![(2.0 * H0 / G).sqrt()];
    let mut apexes = vec![(0.0, H0)];
    let mut k = 1;
    loop {
        let tk = impacts[k - 1];
        let vk = E.powi(k as i32) * v1;
        let apex = (tk + vk / G, H0 * E.powi(2 * k as i32));
        if apex.0 < T_END {
            apexes.push(apex);
        }
        let next = tk + 2.0 * vk / G;
        if next >= T_END {
            break;
        }
        impacts.push(next);
        k += 1;
    }
    (impacts, apexes)
}

/// Closed-form height at time `t`.
fn height(t: f64, impacts: &[f64]) -> f64 {
    let v1 = (2.0 * G * H0).sqrt();
    let mut last = 0.0;
    let mut v0 = 0.0;
    let mut h_start = H0;
    for (k, &tk) in impacts.iter().enumerate() {
        if t < tk {
            break;
        }
        last = tk;
        v0 = E.powi(k as i32 + 1) * v1;
        h_start = 0.0;
    }
    let s = t - last;
    h_start + v0 * s - 0.5 * G * s * s
}

struct Ball {
    bounces: usize,
}

impl OdeModel for Ball {
    fn ode_dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        dx[0] = x[1];
        dx[1] = -G;
        Ok(())
    }
    fn ode_switches(&mut self, _t: f64, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g[0] = x[0];
        g[1] = x[1];
        Ok(())
    }
}

fn info(i: usize) -> SwitchInfo {
    SwitchInfo {
        name: if i == 0 {
            "floor".into()
        } else {
            "apex".into()
        },
        direction: Direction::Falling,
    }
}

/// The transition of both forms: at an impact (guard 0) `impact` reverses the velocity and the
/// flight count rises (new mode and state); at the apex (guard 1) only a note.
fn bounce_or_apex(
    bounces: &mut usize,
    fired: &[usize],
    impact: impl FnOnce() -> Result<(), EvalError>,
) -> Result<Transition, EvalError> {
    if fired.contains(&0) {
        impact()?;
        *bounces += 1;
        return Ok(Transition {
            mode_changed: true,
            state_changed: true,
            note: None,
        });
    }
    Ok(Transition {
        mode_changed: false,
        state_changed: false,
        note: Some("apex".into()),
    })
}

impl HybridModel for Ball {
    fn num_switches(&self) -> usize {
        2
    }
    fn switch_info(&self, i: usize) -> SwitchInfo {
        info(i)
    }
    fn mode_label(&self) -> String {
        format!("flight {}", self.bounces)
    }
    fn transition(
        &mut self,
        _t: f64,
        fired: &[usize],
        state: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        bounce_or_apex(&mut self.bounces, fired, || {
            let StateMut::Ode(x) = state else {
                return Err(EvalError::Fatal("form".into()));
            };
            x[1] *= -E;
            Ok(())
        })
    }
}

/// DAE form with the specific energy as an algebraic variable: y = (h, v, E),
/// 0 = h' - v, 0 = v' + g, 0 = E - (g h + v^2 / 2).
struct BallDae {
    bounces: usize,
}

impl DaeModel for BallDae {
    fn dae_dim(&self) -> usize {
        3
    }
    fn residual(&mut self, _t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) -> Result<(), EvalError> {
        r[0] = yp[0] - y[1];
        r[1] = yp[1] + G;
        r[2] = y[2] - (G * y[0] + 0.5 * y[1] * y[1]);
        Ok(())
    }
    fn differential_flags(&self, id: &mut [bool]) {
        id.copy_from_slice(&[true, true, false]);
    }
    fn dae_switches(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), EvalError> {
        g[0] = y[0];
        g[1] = y[1];
        Ok(())
    }
}

impl HybridModel for BallDae {
    fn num_switches(&self) -> usize {
        2
    }
    fn switch_info(&self, i: usize) -> SwitchInfo {
        info(i)
    }
    fn mode_label(&self) -> String {
        format!("flight {}", self.bounces)
    }
    fn transition(
        &mut self,
        _t: f64,
        fired: &[usize],
        state: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        bounce_or_apex(&mut self.bounces, fired, || {
            let StateMut::Dae { y, yp } = state else {
                return Err(EvalError::Fatal("form".into()));
            };
            y[1] *= -E;
            yp[0] = y[1];
            // y[2] (energy) is left stale on purpose: IDACalcIC must repair it.
            Ok(())
        })
    }
}

fn options() -> Options {
    Options {
        output_interval: Some(0.05),
        ..tolerances(T_END, 1e-11, 1e-11)
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Check event times and apex heights against the closed form.
fn check(result: &SimResult, label: &str) {
    assert!(result.is_ok(), "{label}: {:?}", result.error);
    let (impacts, apexes) = closed_form();
    let got_impacts: Vec<&EventRecord> = result
        .events
        .iter()
        .filter(|e| e.guards.iter().any(|g| g.name == "floor"))
        .collect();
    let got_apexes: Vec<&EventRecord> = result
        .events
        .iter()
        .filter(|e| e.guards.iter().any(|g| g.name == "apex"))
        .collect();
    assert_eq!(
        got_impacts.len(),
        impacts.len(),
        "{label}: impacts {:?}",
        got_impacts
    );
    assert_eq!(got_apexes.len(), apexes.len(), "{label}: apexes");
    for (k, (ev, t)) in got_impacts.iter().zip(&impacts).enumerate() {
        assert!(
            rel(ev.t, *t) < 1e-8,
            "{label}: impact {k} at {} vs {}",
            ev.t,
            t
        );
        assert_eq!(ev.mode_before, format!("flight {k}"));
        assert_eq!(ev.mode_after, format!("flight {}", k + 1));
    }
    for (k, (ev, (t, h))) in got_apexes.iter().zip(&apexes).enumerate() {
        if k == 0 {
            // Dropped from rest: the apex guard starts exactly at zero and heads negative; the
            // driver's initial event iteration must catch it at t0.
            assert_eq!(ev.t, 0.0, "{label}");
            assert_eq!(ev.kind, EventKind::Initial);
        } else {
            assert!(
                rel(ev.t, *t) < 1e-8,
                "{label}: apex {k} at {} vs {}",
                ev.t,
                t
            );
        }
        assert!(
            rel(ev.state_before[0], *h) < 1e-8,
            "{label}: apex {k} h {} vs {h}",
            ev.state_before[0]
        );
    }
    // Dense output on the sample grid follows the closed form.
    let traj = &result.trajectory;
    assert_eq!(
        traj.len(),
        161,
        "{label}: samples at 0.05 s steps incl. both ends"
    );
    for (t, x) in traj.iter() {
        assert!(
            (x[0] - height(t, &impacts)).abs() < 1e-7,
            "{label}: h({t}) = {} vs {}",
            x[0],
            height(t, &impacts)
        );
    }
    assert_eq!(result.stats.events as usize, result.events.len());
    assert!(result.stats.reinits as usize >= impacts.len());
}

#[test]
fn cvode_bdf_bouncing_ball() {
    let r =
        Solver::CvodeBdf.simulate_ode(&mut Ball { bounces: 0 }, 0.0, &[H0, 0.0], &options(), None);
    check(&r, "CVODE-BDF");
}

#[test]
fn cvode_adams_bouncing_ball() {
    let r = Solver::CvodeAdams.simulate_ode(
        &mut Ball { bounces: 0 },
        0.0,
        &[H0, 0.0],
        &options(),
        None,
    );
    check(&r, "CVODE-Adams");
}

#[test]
fn rk4_bouncing_ball_with_localisation() {
    let solver = Solver::Rk4 {
        schedule: StepSchedule::Fixed(1e-2),
    };
    let mut progress_calls = 0usize;
    let mut progress = |_t: f64| progress_calls += 1;
    let r = solver.simulate_ode(
        &mut Ball { bounces: 0 },
        0.0,
        &[H0, 0.0],
        &options(),
        Some(&mut progress),
    );
    check(&r, "RK4");
    assert_eq!(progress_calls, r.trajectory.len());
}

#[test]
fn ida_bouncing_ball_dae_with_energy_constraint() {
    let mut model = BallDae { bounces: 0 };
    let y0 = [H0, 0.0, 0.0]; // energy deliberately inconsistent: CalcIC repairs it at t0
    let r = Solver::Ida.simulate_dae(&mut model, 0.0, &y0, &[0.0; 3], &options(), None);
    check(&r, "IDA");
    // After CalcIC (at the start and after every impact) the algebraic energy matches
    // g h0 e^(2k) at apex k.
    let apexes: Vec<&EventRecord> = r
        .events
        .iter()
        .filter(|e| e.guards.iter().any(|g| g.name == "apex"))
        .collect();
    for (k, ev) in apexes.iter().enumerate() {
        let expect = G * H0 * E.powi(2 * k as i32);
        assert!(
            rel(ev.state_before[2], expect) < 1e-8,
            "apex {k}: E {} vs {expect}",
            ev.state_before[2]
        );
    }
    assert!(
        r.stats.calc_ic_calls >= 5,
        "CalcIC at start and after each of 4 impacts"
    );
    assert!(r.trajectory.derivative(0).is_some());
}

#[test]
fn ida_on_ode_form_bouncing_ball() {
    let r = Solver::Ida.simulate_ode(&mut Ball { bounces: 0 }, 0.0, &[H0, 0.0], &options(), None);
    check(&r, "IDA (ODE form)");
}
