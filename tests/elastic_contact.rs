//! The elastic wheel/rail contact against closed forms: a wheelset resting on crowned rails
//! (Hertz's circle), its bounce and roll frequencies on the linearised contact springs, a
//! dropped wheelset (free fall, located landings, energy), and a wheel lifted by a growing roll
//! moment (a pivot about the other wheel, computed by hand).

use dycurv_multibody::equilibrium::{solve, EquilibriumOptions};
use dycurv_multibody::linear::linearise;
use dycurv_multibody::{
    BodyDef, BodyLoads, Dir, ElementSwitch, EvalCtx, ForceElement, JacobianMode, MbsSystem, Model,
    ModelBuilder, SpeedProfile, StraightPath,
};
use dycurv_rail::creep::{CreepCoefficients, CreepModel, LoadScaling, Material, NominalPatch};
use dycurv_rail::elastic_contact::{
    ConicalGap, ElasticParams, ElasticWheelRail, GuardKind, HertzLaw, PatchGuard, RailVertical,
};
use dycurv_rail::wheel_rail_contact::{ConicalGeometry, Side, WheelRailParams};
use dycurv_solvers::{Direction, EvalError, Options, SimResult, Solver, Tolerance};
use std::sync::Arc;

const R0: f64 = 0.46;
const A: f64 = 0.75;
const MASS: f64 = 1500.0;
const ROLL_INERTIA: f64 = 700.0;
/// The models' gravity (the builder's default, standard gravity).
const G: f64 = 9.80665;
const STEEL: Material = Material {
    youngs_modulus: 2.1e11,
    poisson_ratio: 0.3,
};

/// A moment about the wheelset's roll axis growing at `rate` (N m/s) until `t_off`, then
/// zero; the step is a switching function of time so the solver stops at it.
struct RollMomentRamp {
    body: usize,
    rate: f64,
    t_off: f64,
}

impl ForceElement for RollMomentRamp {
    fn name(&self) -> &str {
        "roll moment"
    }
    fn eval(&self, ctx: &EvalCtx<'_>, mode: u32, loads: &mut [BodyLoads]) -> Result<(), EvalError> {
        if mode == 0 {
            loads[self.body].f[3] += self.rate * ctx.t;
        }
        Ok(())
    }
    fn switches(&self, mode: u32) -> Vec<ElementSwitch> {
        if mode == 0 {
            vec![ElementSwitch {
                name: "off".into(),
                direction: Direction::Falling,
                tag: 0,
            }]
        } else {
            Vec::new()
        }
    }
    fn switch_values(&self, ctx: &EvalCtx<'_>, _mode: u32, out: &mut [f64]) {
        if let Some(v) = out.first_mut() {
            *v = self.t_off - ctx.t;
        }
    }
    fn next_mode(&self, _mode: u32, _fired: usize) -> u32 {
        1
    }
}

/// What the elastic contact shares with the rigid one, for conical wheels (`lambda`,
/// `flange`) of the test wheelset: creep law `creep` with coefficients `f` (N) at 7.5 kN,
/// friction 0.3, rails of 1e8 N/m and 1e5 N s/m laterally.
fn shared_params(
    lambda: f64,
    flange: Option<(f64, f64, f64, f64)>,
    creep: CreepModel,
    f: f64,
) -> WheelRailParams {
    let coeff = CreepCoefficients::new(f, 0.0, 0.0, f).unwrap();
    let patch = NominalPatch::new(coeff, None, 7500.0, LoadScaling::ReportA24).unwrap();
    WheelRailParams {
        geometry: Arc::new(ConicalGeometry {
            r0: R0,
            a: A,
            lambda,
            flange,
        }),
        creep,
        tread_patch: patch,
        flange_patch: patch,
        mu_tread: 0.3,
        mu_flange: 0.3,
        rail_stiffness: 1e8,
        rail_damping: 1e5,
        drive_torque: 0.0,
        load_scale: 7500.0,
        flange_hertz: None,
        gauge: None,
    }
}

/// A wheelset free in height and roll (and laterally and in yaw when `lateral`) on rails
/// crowned to the centred rolling radius, so that the tread patch of a cylindrical wheel
/// (`lambda = 0`) is Hertz's circle of radius `R0`. The contact is frictionless (linear creep
/// with zero coefficients), as the closed forms assume: at standstill any creep law acts as a
/// stiff lateral damper at the patches.
fn wheelset(lambda: f64, lateral: bool, hertz: HertzLaw, extra: Option<RollMomentRamp>) -> Model {
    wheelset_on_rails(lambda, lateral, hertz, extra, None)
}

/// [`wheelset`] with the vertical rail flexibility `rail_vertical`.
fn wheelset_on_rails(
    lambda: f64,
    lateral: bool,
    hertz: HertzLaw,
    extra: Option<RollMomentRamp>,
    rail_vertical: Option<RailVertical>,
) -> Model {
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    let dofs = if lateral {
        vec![Dir::Y, Dir::Z, Dir::Roll, Dir::Yaw]
    } else {
        vec![Dir::Z, Dir::Roll]
    };
    let ws = b.add_body(BodyDef {
        name: "ws".into(),
        mass: MASS,
        inertia: [ROLL_INERTIA, 100.0, 700.0],
        station: 0.0,
        height: R0,
        dofs,
        spin: false,
        couplings: vec![],
    });
    let base = shared_params(lambda, None, CreepModel::LinearKalker, 0.0);
    let params = ElasticParams {
        base,
        geometry: Arc::new(ConicalGap {
            r0: R0,
            a: A,
            lambda,
            flange: None,
            rail_crown_radius: Some(R0),
            limits: (0.05, 0.05),
        }),
        hertz,
        stiffness_scale: 1.0,
        damping: 0.0,
        rail_vertical,
    };
    if let Some(mut e) = extra {
        e.body = ws;
        b.add_force(Box::new(e));
    }
    b.add_constraint(Box::new(ElasticWheelRail::new("ws.contact", ws, params)));
    b.build().unwrap()
}

/// Hertz's circle, Johnson eq. 4.22-4.23: `N = (4/3) E* sqrt(R) d^{3/2}`.
fn hertz_circle_constant() -> f64 {
    4.0 / 3.0 * STEEL.contact_modulus() * R0.sqrt()
}

fn output(m: &Model, name: &str) -> usize {
    m.output_channels()
        .iter()
        .position(|c| c.name.ends_with(name))
        .unwrap_or_else(|| panic!("no output {name}"))
}

fn outputs_at(sys: &mut MbsSystem, x: &[f64]) -> Vec<f64> {
    let m = sys.model_mut();
    let mut dx = vec![0.0; x.len()];
    let mut alg = vec![0.0; m.n_alg()];
    let mut o = vec![0.0; m.n_outputs()];
    m.evaluate(
        0.0,
        x,
        None,
        dycurv_multibody::EvalOut {
            deriv: &mut dx,
            alg: &mut alg,
            switches: None,
            outputs: Some(&mut o),
        },
    )
    .unwrap();
    o
}

fn rest(lambda: f64) -> (MbsSystem, Vec<f64>) {
    let m = wheelset(lambda, false, HertzLaw::Curvatures(STEEL), None);
    let mut sys = MbsSystem::new(m, JacobianMode::Dense);
    let x0 = vec![0.0; sys.model().ode_len()];
    sys.model_mut().init_modes(0.0, &x0).unwrap();
    let eq = solve(&mut sys, 0.0, &x0, &EquilibriumOptions::default(), 0.0).unwrap();
    (sys, eq.x)
}

/// Static penetration and normal force equal Hertz's circle for the wheel load (cylindrical
/// wheels, contact angle zero: each wheel carries half the weight normally).
#[test]
fn resting_wheelset_is_hertz() {
    let (mut sys, x) = rest(0.0);
    let m = sys.model();
    let z = x[m.q_index(0, Dir::Z).unwrap()];
    let (it, ip, ir) = (
        output(m, "left.normal_tread"),
        output(m, "left.penetration_tread"),
        output(m, "right.normal_tread"),
    );
    let o = outputs_at(&mut sys, &x);
    let n = MASS * G / 2.0;
    // Johnson eq. 4.23: d = (9 N^2 / (16 E*^2 R))^{1/3}
    let es = STEEL.contact_modulus();
    let d = (9.0 * n * n / (16.0 * es * es * R0)).cbrt();
    eprintln!(
        "static: N {} vs {n} N, d {} vs {d} m, sink {}",
        o[it], o[ip], -z
    );
    assert!((o[it] / n - 1.0).abs() < 5e-3, "N {} vs {n}", o[it]);
    assert!((o[ip] / d - 1.0).abs() < 5e-3, "d {} vs {d}", o[ip]);
    assert!((-z / d - 1.0).abs() < 5e-3, "sink {} vs {d}", -z);
    assert!((o[ir] / n - 1.0).abs() < 5e-3, "right wheel");
}

/// Bounce and roll on the linearised contact springs: each patch's stiffness is
/// `dN/dd = 3/2 N / d` at the static point, so bounce `w^2 = 2 k / m` and roll
/// `w^2 = 2 k a^2 / I_roll`.
#[test]
fn bounce_and_roll_frequencies_are_the_contact_springs() {
    let (mut sys, x) = rest(0.0);
    let n = MASS * G / 2.0;
    let es = STEEL.contact_modulus();
    let d = (9.0 * n * n / (16.0 * es * es * R0)).cbrt();
    let k = 1.5 * n / d;
    let f_bounce = (2.0 * k / MASS).sqrt() / (2.0 * std::f64::consts::PI);
    let f_roll = (2.0 * k * A * A / ROLL_INERTIA).sqrt() / (2.0 * std::f64::consts::PI);
    let lin = linearise(&mut sys, 0.0, &x).unwrap();
    let mode_of = |state: &str| {
        lin.modes
            .iter()
            .find(|m| m.frequency_hz > 1.0 && m.dominant[0].0.starts_with(state))
            .unwrap_or_else(|| panic!("no mode of {state}: {:?}", lin.modes))
            .frequency_hz
    };
    let (fb, fr) = (mode_of("ws.z"), mode_of("ws.roll"));
    eprintln!("bounce {fb} vs {f_bounce} Hz, roll {fr} vs {f_roll} Hz");
    assert!(
        (fb / f_bounce - 1.0).abs() < 0.01,
        "bounce {fb} vs {f_bounce} Hz"
    );
    assert!((fr / f_roll - 1.0).abs() < 0.01, "roll {fr} vs {f_roll} Hz");
}

/// Times of the events of `r` in which a guard of kind `kind` of the left tread patch fired
/// (read from the guards' typed tags).
fn left_tread_events(r: &SimResult, kind: GuardKind) -> Vec<f64> {
    r.events
        .iter()
        .filter(|e| {
            e.guards.iter().any(|g| {
                g.owner
                    .and_then(|o| PatchGuard::from_tag(o.tag))
                    .is_some_and(|p| p.side == Side::Left && p.region == 0 && p.kind == kind)
            })
        })
        .map(|e| e.t)
        .collect()
}

fn run(sys: &mut MbsSystem, x0: &[f64], t_end: f64, interval: f64) -> SimResult {
    let o = Options {
        t_end,
        rtol: 1e-10,
        atol: Tolerance::Scalar(1e-13),
        output_interval: Some(interval),
        max_steps: 5_000_000,
        ..Options::default()
    };
    let r = Solver::CvodeBdf.simulate_ode(sys, 0.0, x0, &o, None);
    assert!(r.error.is_none(), "{:?}", r.error);
    r
}

/// Dropped from `h` above the rails: it lands at the free-fall time `sqrt(2 h / g)`, each
/// landing and lift-off is one located event (both wheels together), the rebounds return to
/// the drop height, and with no contact damping the energy `m g z + m z'^2 / 2 +
/// sum (2/5) C d^{5/2}` (Hertz's circle constant, Johnson eq. 4.22) stays that of the drop.
#[test]
fn dropped_wheelset_lands_and_conserves_energy() {
    let h = 1e-3;
    let m = wheelset(0.0, false, HertzLaw::Curvatures(STEEL), None);
    let mut sys = MbsSystem::new(m, JacobianMode::Dense);
    let n = sys.model().ode_len();
    let iz = sys.model().q_index(0, Dir::Z).unwrap();
    let ivz = sys.model().u_index(0, Dir::Z).unwrap();
    let mut x0 = vec![0.0; n];
    x0[iz] = h;
    sys.model_mut().init_modes(0.0, &x0).unwrap();
    let r = run(&mut sys, &x0, 0.1, 1e-4);
    let t_fall = (2.0 * h / G).sqrt();
    // events: landing, lift-off, landing, ... one record each (both tread patches fire together)
    let times: Vec<f64> = r.events.iter().map(|e| e.t).collect();
    assert!(times.len() >= 5, "events {times:?}");
    assert!(
        (times[0] - t_fall).abs() < 1e-6,
        "landing {} vs {t_fall}",
        times[0]
    );
    for e in &r.events {
        assert_eq!(e.guards.len(), 2, "both wheels together: {e:?}");
    }
    for w in times.windows(2) {
        assert!(w[1] - w[0] > 1e-4, "chatter: events at {times:?}");
    }
    // the bounce period repeats: landing to landing
    let p1 = times[2] - times[0];
    let p2 = times[4] - times[2];
    assert!((p1 / p2 - 1.0).abs() < 1e-5, "periods {p1} {p2}");
    let c = hertz_circle_constant();
    let e0 = MASS * G * h;
    let mut worst: f64 = 0.0;
    let mut apex: f64 = 0.0;
    for (i, &t) in r.trajectory.times().iter().enumerate() {
        let x = r.trajectory.state(i);
        let (z, vz) = (x[iz], x[ivz]);
        let d = (-z).max(0.0); // both patches: cylindrical wheels, no roll
        let e = MASS * G * z + 0.5 * MASS * vz * vz + 2.0 * 0.4 * c * d.powf(2.5);
        worst = worst.max((e - e0).abs() / e0);
        if t > times[1] {
            apex = apex.max(z);
        }
    }
    eprintln!(
        "drop: landing {} vs {t_fall} s, {} events, energy drift {worst:e}, rebound {apex} vs {h}",
        times[0],
        times.len()
    );
    assert!(worst < 1e-5, "energy drift {worst}");
    assert!((apex / h - 1.0).abs() < 1e-3, "rebound {apex} vs {h}");
}

/// A roll moment growing at `k` unloads the left wheel where it reaches `m g a` (quasi-static:
/// the ramp is slow against the contact's 200 Hz); the wheelset then pivots about the right
/// contact with `(I + m a^2) phi'' = k t - m g a`, so `phi = k (t - t_l)^3 / (6 I_p)`; the
/// moment is removed at `t_off`, after which `phi'' = -m g a / I_p` until the left wheel lands.
/// The left wheel's lift is `2 a phi`. Tolerances 1 % (lift-off time, landing time) and 2 %
/// (height): the pivot sinks into its contact by its (changing) static approach, some 0.1 mm
/// against a lift of several millimetres.
#[test]
fn a_roll_moment_lifts_the_wheel_which_lands_where_the_pivot_says() {
    let k = 20_000.0;
    let mga = MASS * G * A;
    let t_l = mga / k;
    let t_off = t_l + 0.1;
    let ip = ROLL_INERTIA + MASS * A * A;
    let phi_off = k * (t_off - t_l).powi(3) / (6.0 * ip);
    let w_off = k * (t_off - t_l).powi(2) / (2.0 * ip);
    let beta = mga / ip;
    let tau = (w_off + (w_off * w_off + 2.0 * beta * phi_off).sqrt()) / beta;
    let t_land = t_off + tau;
    let lift_max = 2.0 * A * (phi_off + w_off * w_off / (2.0 * beta));
    let m = wheelset(
        0.0,
        false,
        HertzLaw::Curvatures(STEEL),
        Some(RollMomentRamp {
            body: 0,
            rate: k,
            t_off,
        }),
    );
    let mut sys = MbsSystem::new(m, JacobianMode::Dense);
    let (_, x_rest) = rest(0.0);
    sys.model_mut().init_modes(0.0, &x_rest).unwrap();
    let r = run(&mut sys, &x_rest, t_land + 0.01, 1e-4);
    let m = sys.model();
    let lifts = left_tread_events(&r, GuardKind::Release);
    let lands = left_tread_events(&r, GuardKind::Touch);
    assert!(!lifts.is_empty() && !lands.is_empty(), "{:?}", r.events);
    assert!(
        (lifts[0] / t_l - 1.0).abs() < 0.01,
        "lift-off {} vs {t_l}",
        lifts[0]
    );
    assert!(
        ((lands[0] - t_l) / (t_land - t_l) - 1.0).abs() < 0.01,
        "landing {} vs {t_land}",
        lands[0]
    );
    let iz = m.q_index(0, Dir::Z).unwrap();
    let iphi = m.q_index(0, Dir::Roll).unwrap();
    let top = (0..r.trajectory.len())
        .map(|i| {
            let x = r.trajectory.state(i);
            x[iz] + A * x[iphi] - (x_rest[iz] + A * x_rest[iphi])
        })
        .fold(f64::MIN, f64::max);
    eprintln!(
        "lift: off {} vs {t_l} s, landing {} vs {t_land} s, height {top} vs {lift_max} m",
        lifts[0], lands[0]
    );
    assert!(
        (top / lift_max - 1.0).abs() < 0.02,
        "lift {top} vs {lift_max}"
    );
}

/// A lateral force on the wheelset growing at `rate` (N/s), dampers to ground that keep the
/// motion quasi-static (lateral, vertical and roll: the undamped contact would ring at
/// 150 Hz), and the yaw held at `psi0` by a stiff torsional spring-damper (the angle of
/// attack).
struct PushAtAngle {
    body: usize,
    rate: f64,
    psi0: f64,
}

impl ForceElement for PushAtAngle {
    fn name(&self) -> &str {
        "push"
    }
    fn eval(
        &self,
        ctx: &EvalCtx<'_>,
        _mode: u32,
        loads: &mut [BodyLoads],
    ) -> Result<(), EvalError> {
        let b = &ctx.bodies[self.body];
        loads[self.body].f[1] += self.rate * ctx.t - 2e5 * b.v[1];
        loads[self.body].f[2] += -5e5 * b.v[2];
        loads[self.body].f[3] += -3e5 * b.v[3];
        loads[self.body].f[5] += -1e8 * (b.q[5] - self.psi0) - 1e5 * b.v[5];
        Ok(())
    }
}

/// Wheel climb: a wheelset rolling at 10 m/s with an angle of attack of 30 mrad, pushed
/// against its left flange (a 65 degree cone) by a growing lateral force, climbs where the
/// flanging wheel's L/V reaches Nadal's limit `(tan g - mu) / (1 + mu tan g)` (1.122 at
/// mu = 0.3). The climb is taken to begin where the wheel has ridden 1 mm up its flange
/// beyond the two-point position (ten times the flange patch's approach). Tolerance 3 %:
/// Nadal assumes the flange's friction saturated and wholly lateral; at 30 mrad the
/// flange's longitudinal creepage (the radius difference across the axle, about 0.1 %) takes
/// a share of 0.05 % of the saturated force, the spin creepage none (the heuristic law here
/// has no spin terms), and the patch frame turns with the wheelset's roll (a few mrad).
#[test]
fn a_pushed_wheel_climbs_at_nadal_limit() {
    let (yfc, gamma, mu, v) = (0.008, 65f64.to_radians(), 0.3, 10.0);
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(v), 0.0);
    let ws = b.add_body(BodyDef {
        name: "ws".into(),
        mass: MASS,
        inertia: [ROLL_INERTIA, 100.0, 700.0],
        station: 0.0,
        height: R0,
        dofs: vec![Dir::Y, Dir::Z, Dir::Roll, Dir::Yaw],
        spin: true,
        couplings: vec![],
    });
    let flange = Some((yfc, gamma, 0.0, 0.0));
    let mut base = shared_params(0.05, flange, CreepModel::Heuristic, 7e6);
    (base.mu_tread, base.mu_flange) = (mu, mu);
    let params = ElasticParams {
        base,
        geometry: Arc::new(ConicalGap {
            r0: R0,
            a: A,
            lambda: 0.05,
            flange,
            rail_crown_radius: None,
            limits: (0.05, 0.05),
        }),
        hertz: HertzLaw::Fixed {
            load: 7500.0,
            approach: 5e-5,
        },
        stiffness_scale: 1.0,
        damping: 0.0,
        rail_vertical: None,
    };
    b.add_force(Box::new(PushAtAngle {
        body: ws,
        rate: 5000.0,
        psi0: 0.03,
    }));
    b.add_constraint(Box::new(ElasticWheelRail::new("ws.contact", ws, params)));
    let m = b.build().unwrap();
    let mut sys = MbsSystem::new(m, JacobianMode::Dense);
    let n = sys.model().ode_len();
    let mut x0 = vec![0.0; n];
    x0[sys.model().spin_index(0).unwrap()] = v / R0;
    x0[sys.model().q_index(0, Dir::Yaw).unwrap()] = 0.03;
    sys.model_mut().init_modes(0.0, &x0).unwrap();
    let o = Options {
        t_end: 4.0,
        rtol: 1e-8,
        output_interval: Some(1e-3),
        max_steps: 5_000_000,
        ..Options::default()
    };
    let r = Solver::CvodeBdf.simulate_ode(&mut sys, 0.0, &x0, &o, None);
    let (ie, ilv) = (
        output(sys.model(), "left.net_excursion"),
        output(sys.model(), "left.l_over_v"),
    );
    let mut climb = None;
    for i in 0..r.trajectory.len() {
        let x = r.trajectory.state(i).to_vec();
        // the sample's modes: every overlapping patch in contact (no damping: no separating)
        sys.model_mut()
            .init_modes(r.trajectory.times()[i], &x)
            .unwrap();
        let out = outputs_at(&mut sys, &x);
        if out[ie] - yfc > 1e-3 {
            climb = Some((r.trajectory.times()[i], out[ilv]));
            break;
        }
    }
    let (t, lv) = climb.unwrap_or_else(|| panic!("no climb by {} s: {:?}", r.t_final, r.error));
    let nadal = (gamma.tan() - mu) / (1.0 + mu * gamma.tan());
    eprintln!("climb at {t} s: L/V {lv} vs Nadal {nadal}");
    assert!((lv / nadal - 1.0).abs() < 0.03, "L/V {lv} vs {nadal}");
    // the climb follows the tread's unloading (a located lift-off of the left tread)
    let tread_off = *left_tread_events(&r, GuardKind::Release)
        .first()
        .expect("the left tread unloads");
    assert!(tread_off < t, "tread off at {tread_off} s, climb at {t} s");
}

/// The contact in series with a rail mass on its foundation: the wheelset sinks by Hertz's
/// approach plus the foundation's deflection `N / k_f`, and its bounce and roll are the
/// two-mass chains `M z'' = -2 k_c (z - r)`, `m_r r'' = k_c (z - r) - k_f r` (and the same in
/// roll, with `I` and the lever `a`), `k_c = 3 N / (2 d)`; the frequencies of each chain are the
/// roots of its 2x2 eigenproblem.
#[test]
fn a_rail_mass_on_its_foundation_is_in_series_with_the_contact() {
    let rv = RailVertical {
        stiffness: 2e8,
        damping: 0.0,
        mass: 150.0,
    };
    let (mut sys, x, z, sink) = rest_on_rails(rv);
    let (n, d) = static_patch();
    let kc = 1.5 * n / d;
    // eigenfrequencies (Hz) of [[a, -b], [-c, e]]
    let chain = |a: f64, b: f64, c: f64, e: f64| {
        let (tr, det) = (a + e, a * e - b * c);
        let disc = (tr * tr / 4.0 - det).sqrt();
        [tr / 2.0 - disc, tr / 2.0 + disc].map(|w2: f64| w2.sqrt() / (2.0 * std::f64::consts::PI))
    };
    let mr = rv.mass;
    let bounce = chain(
        2.0 * kc / MASS,
        2.0 * kc / MASS,
        kc / mr,
        (kc + rv.stiffness) / mr,
    );
    let roll = chain(
        2.0 * kc * A * A / ROLL_INERTIA,
        2.0 * kc * A / ROLL_INERTIA,
        kc * A / mr,
        (kc + rv.stiffness) / mr,
    );
    let lin = linearise(&mut sys, 0.0, &x).unwrap();
    let freqs: Vec<f64> = lin
        .modes
        .iter()
        .filter(|m| m.im > 0.0)
        .map(|m| m.frequency_hz)
        .collect();
    eprintln!(
        "rail mass: sink {} vs {sink} m; bounce {bounce:?}, roll {roll:?} Hz; model {freqs:?}",
        -z
    );
    for f in bounce.into_iter().chain(roll) {
        assert!(
            freqs.iter().any(|g| (g / f - 1.0).abs() < 0.01),
            "no mode at {f} Hz among {freqs:?}"
        );
    }
}

/// A massless rail on its foundation (a first-order state): the same static sink, Hertz's
/// approach plus `N / k_f`.
#[test]
fn a_massless_rail_deflects_by_the_wheel_load_over_its_stiffness() {
    let rv = RailVertical {
        stiffness: 2e8,
        damping: 1e5,
        mass: 0.0,
    };
    rest_on_rails(rv);
}

/// A resting wheel's normal force and Hertz approach (Johnson eq. 4.23).
fn static_patch() -> (f64, f64) {
    let n = MASS * G / 2.0;
    let es = STEEL.contact_modulus();
    (n, (9.0 * n * n / (16.0 * es * es * R0)).cbrt())
}

/// The cylindrical wheelset at rest on rails of vertical flexibility `rv`, its sink asserted
/// to be Hertz's approach plus the foundation's deflection `N / k_f` (0.5 %): the system, the
/// equilibrium state, the sink and its closed form.
fn rest_on_rails(rv: RailVertical) -> (MbsSystem, Vec<f64>, f64, f64) {
    let m = wheelset_on_rails(0.0, false, HertzLaw::Curvatures(STEEL), None, Some(rv));
    let mut sys = MbsSystem::new(m, JacobianMode::Dense);
    let mut start = vec![0.0; sys.model().ode_len()];
    start[sys.model().q_index(0, Dir::Z).unwrap()] = -2e-5;
    sys.model_mut().init_modes(0.0, &start).unwrap();
    let eq = solve(&mut sys, 0.0, &start, &EquilibriumOptions::default(), 0.0).unwrap();
    let (n, d) = static_patch();
    let z = eq.x[sys.model().q_index(0, Dir::Z).unwrap()];
    let sink = d + n / rv.stiffness;
    assert!((-z / sink - 1.0).abs() < 5e-3, "sink {} vs {sink}", -z);
    (sys, eq.x, z, sink)
}
