//! Speed of the pieces of the baseline curve entry (issue #6 targets): the 42-state car's
//! right-hand side and Jacobian, its DAE residual and iteration matrix (the form IDA solves),
//! a contact-geometry look-up, the creep law, and whole runs.
//!
//! ```sh
//! cargo bench --bench curving
//! ```
//!
//! Besides criterion's timings, the run prints once, for each solver on the baseline curve
//! entry: steps, function evaluations (the solver's own and the model's, the latter including
//! those of the model's difference-quotient Jacobians), Jacobian evaluations, events, the
//! solve's wall time, and the peak flanging-wheel lateral force with its error against a
//! tight-tolerance CVODE reference (`rtol = 1e-9`). With `DYCURV_RHS_CPU=<calls>` the
//! right-hand sides are also timed by thread CPU time (printed before criterion's runs). The whole-run benchmarks time the solve
//! alone (model built outside the timing) and, separately, the whole `simulate` call
//! (loading, contact geometry, build, solve and the output replay).

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkGroup, Criterion};
use dycurv::commands::SolverChoice;
use dycurv::simulation::overrides::{with_scenario_overrides, Override, Setting};
use dycurv::simulation::scenario::Scenario;
use dycurv::simulation::{build_vehicle, prepare, scenario, simulate, BuiltVehicle};
use dycurv_multibody::{EvalOut, JacobianMode, MbsSystem, Model};
use dycurv_rail::creep::{
    CreepCoefficients, CreepLaw, CreepModel, Creepages, LoadScaling, NominalPatch,
};
use dycurv_rail::vehicle;
use dycurv_solvers::{
    DaeModel, EvalError, HybridModel, OdeModel, Options, Solver, StateMut, Transition,
};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

const MODEL: &str = "models/conventional-new-aar.ron";
const SCENARIO: &str = "models/scenarios/curve-entry-10deg.ron";
/// The same car with elastic wheel/rail contact.
const ELASTIC: &str = "models/conventional-new-aar-elastic.ron";

/// Time and ODE state of one sample.
type Sample = (f64, Vec<f64>);

/// Forwards everything to the car and records the `(t, x)` of every right-hand side the
/// solver asks for (its own, not the model's difference-quotient columns).
struct Recorder<'a> {
    inner: &'a mut MbsSystem,
    calls: Vec<Call>,
    /// The distinct `(force, constraint)` modes the calls were made in.
    modes: Vec<(Vec<u32>, Vec<u32>)>,
}

/// Time, ODE state and index into [`Recorder::modes`] of one recorded right-hand side.
type Call = (f64, Vec<f64>, usize);

impl OdeModel for Recorder<'_> {
    fn ode_dim(&self) -> usize {
        self.inner.ode_dim()
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        let m = self.inner.model().modes();
        let k = match self.modes.iter().position(|q| *q == m) {
            Some(k) => k,
            None => {
                self.modes.push(m);
                self.modes.len() - 1
            }
        };
        self.calls.push((t, x.to_vec(), k));
        self.inner.rhs(t, x, dx)
    }
    fn ode_jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        fx: &[f64],
        jac: faer::MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        self.inner.ode_jacobian(t, x, fx, jac)
    }
    fn ode_switches(&mut self, t: f64, x: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.inner.ode_switches(t, x, out)
    }
}

impl HybridModel for Recorder<'_> {
    dycurv_solvers::forward_hybrid_queries!(inner);
    fn transition(
        &mut self,
        t: f64,
        fired: &[usize],
        state: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        self.inner.transition(t, fired, state)
    }
}

/// The car in the constant-radius curve, settled, with two-point contact at the flanging
/// wheels (state taken from a CVODE run to t = 6 s); the samples of that run's last 40 ms
/// (5 ms apart), for evaluations at a changing state; and every right-hand side CVODE asks
/// for on the curve entry from t = 0 to 7 s (time, state and the modes then), for evaluations
/// in the order an integrator makes them.
fn settled_car() -> (Model, Vec<f64>, f64, Vec<Sample>, Recorded) {
    let scn = scenario::load(Path::new(SCENARIO)).unwrap();
    let BuiltVehicle {
        model: m, parts, ..
    } = build_vehicle(Path::new(MODEL), &scn, true).unwrap();
    let x0 = vehicle::centred_state(&m, &parts, scn.speed);
    let mut sys = MbsSystem::new(m, JacobianMode::Dense);
    sys.model_mut().init_modes(0.0, &x0).unwrap();
    let o = Options {
        t_end: 6.0,
        rtol: 1e-6,
        output_interval: Some(0.005),
        ..Options::default()
    };
    let mut rec = Recorder {
        inner: &mut sys,
        calls: Vec::new(),
        modes: Vec::new(),
    };
    let r = Solver::CvodeBdf.simulate_ode(&mut rec, 0.0, &x0, &o, None);
    assert!(r.error.is_none());
    let (mut calls, modes) = (rec.calls, rec.modes);
    let n = sys.model().ode_len();
    let samples: Vec<Sample> = r
        .trajectory
        .iter()
        .filter(|(t, _)| *t > 5.96 - 1e-9)
        .map(|(t, x)| (t, x[..n].to_vec()))
        .collect();
    assert!(samples.len() >= 8);
    let o2 = Options { t_end: 7.0, ..o };
    let mut rec = Recorder {
        inner: &mut sys,
        calls: Vec::new(),
        modes,
    };
    let r2 = Solver::CvodeBdf.simulate_ode(&mut rec, 6.0, &r.final_state[..n], &o2, None);
    assert!(r2.error.is_none() && r2.events.is_empty());
    calls.extend(rec.calls);
    let modes = rec.modes;
    let m = sys.into_model();
    let last = m.modes();
    (
        m,
        r.final_state,
        6.0,
        samples,
        Recorded { calls, modes, last },
    )
}

/// One right-hand side of `m` at `(t, x)` into `dx` (algebraic unknowns solved into `alg`),
/// its inputs hidden from the optimiser.
#[inline]
fn rhs_into(m: &mut Model, t: f64, x: &[f64], dx: &mut [f64], alg: &mut [f64]) {
    m.evaluate(
        black_box(t),
        black_box(x),
        None,
        EvalOut {
            deriv: dx,
            alg,
            switches: None,
            outputs: None,
        },
    )
    .unwrap();
}

/// Right-hand sides recorded from a CVODE run (see [`settled_car`]).
struct Recorded {
    calls: Vec<Call>,
    modes: Vec<(Vec<u32>, Vec<u32>)>,
    /// The modes the model is left in (restored after a replay).
    last: (Vec<u32>, Vec<u32>),
}

impl Recorded {
    /// Evaluate call `k` on `m`, switching the model's modes first when call `k` was made in
    /// other modes than the previous one (`*mode` tracks the modes `m` is in).
    fn eval(&self, m: &mut Model, k: usize, mode: &mut usize, dx: &mut [f64], alg: &mut [f64]) {
        let (t, x, mk) = &self.calls[k];
        if *mk != *mode {
            let (f, c) = &self.modes[*mk];
            m.set_modes(f, c);
            *mode = *mk;
        }
        rhs_into(m, *t, x, dx, alg);
    }
    fn restore(&self, m: &mut Model) {
        m.set_modes(&self.last.0, &self.last.1);
    }
}

/// CPU time this thread has run (ns), from `/proc/thread-self/schedstat` (Linux); `None`
/// elsewhere.
fn thread_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// With `DYCURV_RHS_CPU=<calls>` set: time `<calls>` right-hand sides at the same state and
/// as many at a changing state by the thread's CPU time instead of wall time, and print the
/// time per call (on a shared machine CPU time is not inflated by other processes' use of
/// the cores; it still includes their cache pollution). Best of five rounds.
fn rhs_cpu_time(m: &mut Model, x: &[f64], t: f64, samples: &[Sample], rec: &Recorded) {
    let Some(n_calls) = std::env::var("DYCURV_RHS_CPU")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
    else {
        return;
    };
    let mut dx = vec![0.0; m.ode_len()];
    let mut alg = vec![0.0; m.n_alg()];
    let mut mode = usize::MAX;
    for (kind, label) in [
        (0, "same state"),
        (1, "state and time changing"),
        (
            2,
            "every rhs CVODE asks for on the curve entry 0-7 s, in its order",
        ),
    ] {
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let (mut k, t0) = (0, thread_cpu_ns().unwrap_or(0));
            for _ in 0..n_calls {
                match kind {
                    0 => rhs_into(m, t, x, &mut dx, &mut alg),
                    1 => {
                        k = (k + 1) % samples.len();
                        rhs_into(m, samples[k].0, &samples[k].1, &mut dx, &mut alg);
                    }
                    _ => {
                        k = (k + 1) % rec.calls.len();
                        rec.eval(m, k, &mut mode, &mut dx, &mut alg);
                    }
                }
            }
            let dt = thread_cpu_ns().unwrap_or(0).saturating_sub(t0) as f64 / n_calls as f64;
            best = best.min(dt);
        }
        println!("rhs CPU time per call ({label}): {best:.0} ns");
        rec.restore(m);
        mode = usize::MAX;
    }
}

fn bench_model(c: &mut Criterion) {
    let (mut m, x, t, samples, rec) = settled_car();
    rhs_cpu_time(&mut m, &x, t, &samples, &rec);
    println!(
        "rhs calls CVODE makes on the curve entry 0-7 s: {} in {} mode combinations",
        rec.calls.len(),
        rec.modes.len()
    );
    let n = m.ode_len();
    let mut dx = vec![0.0; n];
    let mut alg = vec![0.0; m.n_alg()];
    c.bench_function("rhs 42-state car (two-point contact, curve)", |b| {
        b.iter(|| rhs_into(&mut m, t, &x, &mut dx, &mut alg))
    });
    // The same car at a new time and state on every call (cycling through 5 ms samples of the
    // settled run): the path and frames are re-evaluated and the normal-force iteration starts
    // from the previous call's solution, as in an integration step.
    let mut k = 0;
    c.bench_function(
        "rhs 42-state car (state and time changing every call)",
        |b| {
            b.iter(|| {
                k = (k + 1) % samples.len();
                let (ts, xs) = &samples[k];
                rhs_into(&mut m, *ts, xs, &mut dx, &mut alg);
            })
        },
    );
    // Every right-hand side CVODE asked for on the curve entry from 0 to 7 s, replayed in its
    // order (predictor, Newton iterates, error-test retries, across the mode changes, which
    // are applied as they occurred: a handful of calls out of over a thousand).
    let (mut k, mut mode) = (0, usize::MAX);
    c.bench_function(
        "rhs 42-state car (every rhs CVODE asks for on the curve entry, in its order)",
        |b| {
            b.iter(|| {
                k = (k + 1) % rec.calls.len();
                rec.eval(&mut m, k, &mut mode, &mut dx, &mut alg);
            })
        },
    );
    rec.restore(&mut m);
    let mut sys = MbsSystem::new(m, JacobianMode::Dense);
    let mut fx = vec![0.0; n];
    sys.rhs(t, &x, &mut fx).unwrap();
    let mut jac = faer::Mat::<f64>::zeros(n, n);
    for (name, mode) in [
        ("dense forward differences", JacobianMode::Dense),
        ("grouped forward differences", JacobianMode::Grouped),
        ("hybrid: analytic partials + grouped", JacobianMode::Hybrid),
    ] {
        sys.set_jacobian_mode(mode);
        // first call probes the sparsity pattern (outside the timing)
        sys.ode_jacobian(t, &x, &fx, jac.as_mut()).unwrap();
        let e0 = sys.rhs_evals();
        sys.ode_jacobian(t, &x, &fx, jac.as_mut()).unwrap();
        println!(
            "jacobian 42-state car ({name}): {} evaluations per Jacobian",
            sys.rhs_evals() - e0
        );
        c.bench_function(&format!("jacobian 42-state car ({name})"), |b| {
            b.iter(|| {
                sys.ode_jacobian(black_box(t), &x, &fx, jac.as_mut())
                    .unwrap();
            })
        });
    }
    // The DAE form IDA solves: the residual `F(t, y, y')` (normal forces and two-point rail
    // constraints as algebraic unknowns, so no normal-force iteration inside) at the settled
    // state with consistent `(y, y')`, and its iteration matrix `dF/dy + cj dF/dy'` by grouped
    // differences (one residual per column group; `cj` as IDA would pass it at a 1 ms step).
    let (y, yp) = dycurv_multibody::consistent_dae_start(&mut sys, t, &x).unwrap();
    let nd = y.len();
    let mut res = vec![0.0; nd];
    c.bench_function("residual 42-state car (DAE form)", |b| {
        b.iter(|| DaeModel::residual(&mut sys, black_box(t), &y, &yp, &mut res).unwrap())
    });
    DaeModel::residual(&mut sys, t, &y, &yp, &mut res).unwrap();
    let mut jd = faer::Mat::<f64>::zeros(nd, nd);
    let cj = 1.0 / 1e-3;
    // first call probes the sparsity pattern (outside the timing)
    assert!(sys.dae_jacobian(t, cj, &y, &yp, &res, jd.as_mut()).unwrap());
    println!(
        "DAE iteration matrix 42-state car: {} columns in {} groups",
        nd,
        sys.dae_jacobian_groups().unwrap_or(nd)
    );
    c.bench_function(
        "DAE iteration matrix 42-state car (grouped differences)",
        |b| {
            b.iter(|| {
                sys.dae_jacobian(black_box(t), cj, &y, &yp, &res, jd.as_mut())
                    .unwrap();
            })
        },
    );
}

fn bench_contact(c: &mut Criterion) {
    let spec = dycurv_rail::contact_geometry::GeometrySpec::load(Path::new(
        "profiles/aar-new-worn-rail.geometry.ron",
    ))
    .unwrap();
    let table = dycurv_rail::contact_geometry::compute(&spec).unwrap();
    let tabs = dycurv_rail::contact_geometry::ContactTables::from_geometry(&table).unwrap();
    let mut e = 0.001;
    c.bench_function("contact geometry look-up (tread point)", |b| {
        b.iter(|| {
            e = if e > 0.006 { 0.001 } else { e + 1e-5 };
            black_box(tabs.left().tread(black_box(e)).unwrap())
        })
    });
    let patch = NominalPatch::new(
        CreepCoefficients::new(4.85e6, 3.5e3, 1.1e1, 5.25e6).unwrap(),
        None,
        66723.0,
        LoadScaling::ReportA24,
    )
    .unwrap();
    let law = CreepModel::Heuristic;
    let xi = Creepages {
        xi_x: 1e-3,
        xi_y: -2e-3,
        xi_sp: 0.1,
    };
    c.bench_function("creep law (heuristic saturation, load scaling)", |b| {
        b.iter(|| {
            let props = patch.at_load(black_box(53000.0));
            black_box(law.forces(black_box(&xi), 53000.0, 0.3, &props))
        })
    });
}

/// Largest flanging-wheel lateral force over the samples (N): the maximum of every wheel's
/// `lateral_force` channel (positive outward).
fn peak_lateral_force(run: &dycurv::simulation::RunData) -> f64 {
    let cols: Vec<usize> = run
        .channel_names
        .iter()
        .enumerate()
        .filter(|(_, n)| n.ends_with(".lateral_force"))
        .map(|(i, _)| i)
        .collect();
    run.channels
        .iter()
        .flat_map(|row| cols.iter().map(move |&i| row[i]))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Statistics of one run per solver, printed once (not timed by criterion).
fn print_run_statistics() {
    let scn = scenario::load(Path::new(SCENARIO)).unwrap();
    let reference = simulate(
        Path::new(MODEL),
        scn.clone(),
        SolverChoice::Cvode,
        None,
        Some(1e-9),
        None,
    )
    .unwrap();
    assert!(reference.result.error.is_none());
    let p_ref = peak_lateral_force(&reference);
    println!(
        "reference (CVODE rtol 1e-9): peak flanging force {:.1} N, {} steps, {} model evaluations",
        p_ref, reference.result.stats.steps, reference.model_evals
    );
    for (name, s) in [
        ("CVODE", SolverChoice::Cvode),
        ("IDA", SolverChoice::Ida),
        ("RK4 1983 scheme", SolverChoice::Rk4),
    ] {
        let mut run = prepare(Path::new(MODEL), scn.clone(), s, None).unwrap();
        let t0 = Instant::now();
        let r = run.solve(None, None).unwrap();
        let wall = t0.elapsed().as_secs_f64();
        assert!(r.error.is_none());
        let st = r.stats.clone();
        let (model_evals, jac_evals) = (run.model_evals(), run.jacobian_evals());
        let data = run.finish(r).unwrap();
        let p = peak_lateral_force(&data);
        println!(
            "{name}: {} steps, solver rhs evals {} (+{} for its own Jacobians), switch evals {}, model evals (incl. Jacobian columns) {}, \
             jevals {} (model {}), events {}, solve wall {:.1} ms, peak flanging force {:.1} N \
             (error {:+.3} % vs reference)",
            st.steps,
            st.rhs_evals,
            st.rhs_evals_jacobian,
            st.switch_evals,
            model_evals,
            st.jacobian_evals,
            jac_evals,
            data.result.events.len(),
            wall * 1e3,
            p,
            100.0 * (p - p_ref) / p_ref
        );
    }
}

/// Benchmark `name` in `g`: the solve alone of `model` on `scn` with `solver`, each iteration
/// on a run prepared afresh (the preparation is not timed).
fn solve_only(
    g: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    model: &str,
    scn: &Scenario,
    solver: SolverChoice,
) {
    g.bench_function(name, |b| {
        b.iter_batched(
            || prepare(Path::new(model), scn.clone(), solver, None).unwrap(),
            |mut run| {
                let r = run.solve(None, None).unwrap();
                assert!(r.error.is_none());
                black_box(r.stats.steps)
            },
            BatchSize::PerIteration,
        )
    });
}

fn bench_runs(c: &mut Criterion) {
    print_run_statistics();
    let mut g = c.benchmark_group("baseline curve entry (9 s)");
    g.sample_size(10);
    for (name, s) in [
        ("CVODE", SolverChoice::Cvode),
        ("IDA", SolverChoice::Ida),
        ("RK4 1983 scheme", SolverChoice::Rk4),
    ] {
        let scn = scenario::load(Path::new(SCENARIO)).unwrap();
        solve_only(&mut g, &format!("{name}: solve only"), MODEL, &scn, s);
        g.bench_function(
            format!("{name}: whole run (load, build, solve, output replay)"),
            |b| {
                b.iter(|| {
                    let scn = scenario::load(Path::new(SCENARIO)).unwrap();
                    let r = simulate(Path::new(MODEL), scn, s, None, None, None).unwrap();
                    assert!(r.result.error.is_none());
                    black_box(r.result.stats.steps)
                })
            },
        );
    }
    // one run's summary (steady values, peaks, the 20 Hz filtered maxima) as `dycurv batch
    // --summary-only` writes it, folder and manifest included
    let scn = scenario::load(Path::new(SCENARIO)).unwrap();
    let data = simulate(Path::new(MODEL), scn, SolverChoice::Cvode, None, None, None).unwrap();
    let dir = std::env::temp_dir().join("dycurv-bench-summary");
    g.bench_function(
        "summary.json only (steady values, peaks, filtered maxima)",
        |b| {
            b.iter(|| {
                let _ = std::fs::remove_dir_all(&dir);
                let mut rd = dycurv::output::RunDir::create(&dir, "bench").unwrap();
                let s = dycurv::simulation::summary::write_outputs_as(
                    &data,
                    dycurv_multibody::units::UnitSystem::Us,
                    &mut rd,
                    MODEL,
                    dycurv::simulation::summary::RunOutputs::SummaryOnly,
                )
                .unwrap();
                rd.finish().unwrap();
                black_box(s.flanging_wheel.lateral_force.peak_lowpass)
            })
        },
    );
    // the same run with one value of the model changed, as `dycurv run --set` gives it: the
    // compliant (Hertz) flange contact of `flange_contact: Hertz` (0.004 in approach at
    // 15 000 lb), and centre plates that stick (`yaw: SpringSlider`, stick/slip events)
    for (name, path, value) in [
        (
            "CVODE, compliant flange (Hertz): solve only",
            "wheelset.contact.flange_contact",
            "Hertz(load: 15000.0, approach: 3.333e-4)",
        ),
        (
            "CVODE, stick-slip centre plates: solve only",
            "truck.secondary.yaw",
            "SpringSlider(breakaway: 7500.0, stiffness: 5.0e6, damping: 3.0e4)",
        ),
    ] {
        let change = Override {
            path: path.into(),
            value: Setting::Ron(value.into()),
        };
        let scn = scenario::load(Path::new(SCENARIO)).unwrap();
        let scn = with_scenario_overrides(&scn, &[change]).unwrap();
        solve_only(&mut g, name, MODEL, &scn, SolverChoice::Cvode);
    }
    g.finish();
}

/// The elastic contact against the rigid one on the same car: one right-hand side at each
/// car's start state (tangent track, tread contact; the elastic car settled on its
/// contacts), and the 9 s curve entry's solve with CVODE; the solver statistics of both are
/// printed first.
fn bench_elastic(c: &mut Criterion) {
    for (name, model) in [("rigid", MODEL), ("elastic", ELASTIC)] {
        let scn = scenario::load(Path::new(SCENARIO)).unwrap();
        let mut run = prepare(Path::new(model), scn, SolverChoice::Cvode, None).unwrap();
        let r = run.solve(None, None).unwrap();
        assert!(r.error.is_none());
        println!(
            "curve entry, CVODE, {name} contact: {} states, {} steps, {} model evaluations, \
             {} Jacobians, {} events",
            run.initial_state().len(),
            r.stats.steps,
            run.model_evals(),
            run.jacobian_evals(),
            r.events.len()
        );
    }
    let mut g = c.benchmark_group("elastic against rigid contact");
    for (name, model) in [("rigid", MODEL), ("elastic", ELASTIC)] {
        let scn = scenario::load(Path::new(SCENARIO)).unwrap();
        let mut run = prepare(Path::new(model), scn.clone(), SolverChoice::Cvode, None).unwrap();
        let x = run.initial_state().to_vec();
        let mut dx = vec![0.0; x.len()];
        let sys = run.system_mut();
        g.bench_function(format!("rhs, {name} contact (start state)"), |b| {
            b.iter(|| sys.rhs(0.0, black_box(&x), &mut dx).unwrap())
        });
        let label = format!("curve entry 9 s, CVODE, {name} contact: solve only");
        solve_only(&mut g, &label, model, &scn, SolverChoice::Cvode);
    }
    g.finish();
}

criterion_group! {
    name = benches;
    // no plots: the machine has no system fonts for criterion's plotting backend
    config = Criterion::default().without_plots();
    targets = bench_model, bench_contact, bench_runs, bench_elastic
}
criterion_main!(benches);
