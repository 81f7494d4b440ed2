//! A kink of the path (a jump of the frame's roll or yaw rate) must leave a force-free body's
//! absolute motion unchanged: Newton's first law, independent of the code's frame bookkeeping.
//!
//! The path is straight; its bank angle is zero up to `S_K` and grows linearly after it
//! (`phi = C (s - S_K)`), so the frame travelled at speed `V` starts rolling at the rate
//! `C V` at the kink. A body free in lateral, vertical, roll and yaw, with no forces and no
//! gravity, stays still in absolute space; seen from the rolling frame, under the model's small
//! angles, its relative roll is `-phi` and its lateral position `+phi h` (`h` its height above
//! the bank axis). With the jump conditions applied at the kink this holds exactly after it;
//! without them the body would keep its relative velocities and be carried along with the
//! frame (absolute roll `phi`), which the control case below shows.

use dycurv_multibody::{
    BodyDef, Dir, JacobianMode, MbsSystem, ModelBuilder, Path, RateJump, SpeedProfile,
};
use dycurv_solvers::{Options, Solver, StepSchedule};
use std::sync::Arc;

const S_K: f64 = 5.0;
const C: f64 = 0.01;
const V: f64 = 10.0;
const H: f64 = 1.8;
const T_END: f64 = 1.5;

/// Straight path whose bank angle has a kink at `S_K`; `report` says whether the path reports
/// the kink's rate jump (the control case does not).
struct BankKink {
    report: bool,
    /// Also a curvature kink: a curve of curvature `kappa` entered without a spiral at `S_K`.
    kappa: f64,
}

impl Path for BankKink {
    fn heading(&self, s: f64) -> f64 {
        self.kappa * (s - S_K).max(0.0)
    }
    fn heading_integral(&self, s: f64) -> f64 {
        0.5 * self.kappa * (s - S_K).max(0.0).powi(2)
    }
    fn curvature(&self, s: f64) -> f64 {
        if s >= S_K {
            self.kappa
        } else {
            0.0
        }
    }
    fn curvature_ds(&self, _s: f64) -> f64 {
        0.0
    }
    fn bank(&self, s: f64) -> f64 {
        C * (s - S_K).max(0.0)
    }
    fn bank_ds(&self, s: f64) -> f64 {
        if s >= S_K {
            C
        } else {
            0.0
        }
    }
    fn bank_ds2(&self, _s: f64) -> f64 {
        0.0
    }
    fn breakpoints(&self, s0: f64, s1: f64) -> Vec<f64> {
        if s0 < S_K && S_K <= s1 {
            vec![S_K]
        } else {
            Vec::new()
        }
    }
    fn rate_jump(&self, s: f64) -> RateJump {
        if self.report && s == S_K {
            RateJump {
                kappa: self.kappa,
                bank_ds: C,
            }
        } else {
            RateJump::default()
        }
    }
}

fn free_body(path: BankKink) -> MbsSystem {
    let mut b = ModelBuilder::new(Arc::new(path), SpeedProfile::Constant(V), 0.0).gravity(0.0);
    b.add_body(BodyDef {
        name: "free".into(),
        mass: 500.0,
        inertia: [80.0, 60.0, 90.0],
        station: 0.0,
        height: H,
        dofs: vec![Dir::Y, Dir::Z, Dir::Roll, Dir::Yaw],
        spin: false,
        couplings: vec![],
    });
    MbsSystem::new(b.build().unwrap(), JacobianMode::Dense)
}

/// Final `(y, roll, yaw)` relative to the frame, and the number of jump events recorded.
fn run(path: BankKink, solver: Solver) -> (f64, f64, f64, usize) {
    let mut sys = free_body(path);
    let m = sys.model();
    let iy = m.q_index(0, Dir::Y).unwrap();
    let ir = m.q_index(0, Dir::Roll).unwrap();
    let iw = m.q_index(0, Dir::Yaw).unwrap();
    let x0 = vec![0.0; m.ode_len()];
    let o = Options {
        t_end: T_END,
        rtol: 1e-10,
        output_interval: Some(0.1),
        ..Options::default()
    };
    let r = solver.simulate_ode(&mut sys, 0.0, &x0, &o, None);
    assert!(r.error.is_none(), "{}: {:?}", solver.name(), r.error);
    let jumps = r
        .events
        .iter()
        .filter(|e| e.guards.is_empty() && e.state_changed)
        .count();
    let x = &r.final_state;
    (x[iy], x[ir], x[iw], jumps)
}

#[test]
fn force_free_body_keeps_its_absolute_motion_across_a_bank_kink() {
    let t_k = S_K / V;
    let phi_end = C * V * (T_END - t_k);
    for solver in [
        Solver::Rk4 {
            schedule: StepSchedule::Fixed(1e-3),
        },
        Solver::CvodeBdf,
        Solver::Ida,
    ] {
        let (y, roll, _, jumps) = run(
            BankKink {
                report: true,
                kappa: 0.0,
            },
            solver.clone(),
        );
        assert_eq!(jumps, 1, "{}: one jump at the kink", solver.name());
        assert!(
            (roll + phi_end).abs() < 1e-8 * phi_end,
            "{}: relative roll {roll}, expected {}",
            solver.name(),
            -phi_end
        );
        assert!(
            (y - phi_end * H).abs() < 1e-8 * phi_end * H,
            "{}: relative lateral {y}, expected {}",
            solver.name(),
            phi_end * H
        );
    }
}

#[test]
fn force_free_body_keeps_its_heading_across_a_curvature_kink() {
    // a curve entered without a spiral: the frame's yaw rate jumps by kappa V
    let kappa = 1.0 / 300.0;
    let theta_end = kappa * V * (T_END - S_K / V);
    let (_, _, yaw, jumps) = run(
        BankKink {
            report: true,
            kappa,
        },
        Solver::CvodeBdf,
    );
    assert_eq!(jumps, 1);
    assert!(
        (yaw + theta_end).abs() < 1e-8 * theta_end,
        "relative yaw {yaw}, expected {}",
        -theta_end
    );
}

#[test]
fn without_the_jump_conditions_the_body_is_carried_by_the_frame() {
    // control: the same test fails when the kink is not reported (the body keeps its relative
    // velocity, i.e. is given the frame's roll rate without a force acting)
    let (_, roll, _, jumps) = run(
        BankKink {
            report: false,
            kappa: 0.0,
        },
        Solver::CvodeBdf,
    );
    assert_eq!(jumps, 0);
    assert!(roll.abs() < 1e-9, "relative roll {roll}");
}
