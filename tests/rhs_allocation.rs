//! A right-hand-side evaluation of the 42-state car allocates no heap memory (issue #6): the
//! evaluation pipeline, the force elements and the wheel/rail contact (normal-force iteration
//! included) work in buffers owned by the model. Checked with a counting global allocator that
//! counts only the allocations of the thread that asks for it.

use dycurv::simulation::{build_vehicle, scenario, BuiltVehicle};
use dycurv_multibody::{EvalOut, JacobianMode, MbsSystem, Model};
use dycurv_rail::vehicle;
use dycurv_solvers::{HybridModel, OdeModel, Options, Solver};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static BYTES: Cell<u64> = const { Cell::new(0) };
}

fn note(size: usize) {
    // `try_with`: the thread-locals may already be gone while a thread shuts down
    if COUNTING.try_with(|c| c.get()).unwrap_or(false) {
        let _ = ALLOCATIONS.try_with(|a| a.set(a.get() + 1));
        let _ = BYTES.try_with(|b| b.set(b.get() + size as u64));
    }
}

// SAFETY: forwards to the system allocator unchanged; the bookkeeping touches only
// const-initialised thread-locals without destructors (no allocation, no re-entry).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note(layout.size());
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note(new_size);
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// `(allocations, bytes)` made by this thread while `f` runs.
fn count<R>(f: impl FnOnce() -> R) -> (R, u64, u64) {
    ALLOCATIONS.with(|a| a.set(0));
    BYTES.with(|b| b.set(0));
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (r, ALLOCATIONS.with(|a| a.get()), BYTES.with(|b| b.get()))
}

const MODEL: &str = "models/conventional-new-aar.ron";
const SCENARIO: &str = "models/scenarios/curve-entry-10deg.ron";

/// The baseline car run into the constant-radius curve (CVODE to t = 6 s), with the samples of
/// its last 40 ms.
fn settled_car() -> (MbsSystem, Vec<(f64, Vec<f64>)>) {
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
    let r = Solver::CvodeBdf.simulate_ode(&mut sys, 0.0, &x0, &o, None);
    assert!(r.error.is_none(), "{:?}", r.error.map(|e| e.to_string()));
    let n = sys.model().ode_len();
    let samples: Vec<(f64, Vec<f64>)> = r
        .trajectory
        .iter()
        .filter(|(t, _)| *t > 5.96 - 1e-9)
        .map(|(t, x)| (t, x[..n].to_vec()))
        .collect();
    (sys, samples)
}

fn evaluate(m: &mut Model, t: f64, x: &[f64], dx: &mut [f64], alg: &mut [f64]) {
    m.evaluate(
        t,
        x,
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

#[test]
fn steady_state_rhs_of_the_42_state_car_allocates_nothing() {
    let (mut sys, samples) = settled_car();
    assert!(samples.len() >= 8);
    let label = sys.mode_label();
    assert!(
        label.contains("2pt"),
        "the settled car should have two-point contact at its flanging wheels: {label}"
    );
    let n = sys.model().ode_len();
    assert_eq!(n, 42);
    let mut dx = vec![0.0; n];
    let mut alg = vec![0.0; sys.model().n_alg()];
    let m = sys.model_mut();
    // first evaluation: cold start of the normal-force iteration
    evaluate(m, samples[0].0, &samples[0].1, &mut dx, &mut alg);
    // the same state again, then a new time and state on every call (the iteration restarts
    // from the previous solution and the frames are re-evaluated), and a garbage start
    let ((), allocs, bytes) = count(|| {
        for _ in 0..3 {
            for (t, x) in &samples {
                evaluate(m, *t, x, &mut dx, &mut alg);
                evaluate(m, *t, x, &mut dx, &mut alg);
            }
        }
        alg.fill(f64::NAN);
        evaluate(m, samples[1].0, &samples[1].1, &mut dx, &mut alg);
    });
    assert!(dx.iter().all(|v| v.is_finite()));
    assert!(alg.iter().all(|v| v.is_finite()));
    assert_eq!(
        (allocs, bytes),
        (0, 0),
        "rhs evaluations allocated {allocs} times, {bytes} bytes"
    );
    // the solver-facing right-hand side and switching functions, too
    let nsw = sys.num_switches();
    let mut sw = vec![0.0; nsw];
    let ((), allocs, bytes) = count(|| {
        for (t, x) in &samples {
            sys.rhs(*t, x, &mut dx).unwrap();
            sys.ode_switches(*t, x, &mut sw).unwrap();
        }
    });
    assert!(sw.iter().all(|v| v.is_finite()));
    assert_eq!(
        (allocs, bytes),
        (0, 0),
        "rhs/switch evaluations allocated {allocs} times, {bytes} bytes"
    );
}

/// The counter itself works: a test that cannot fail would be a defect.
#[test]
fn the_counting_allocator_sees_an_allocation() {
    let (v, allocs, bytes) = count(|| vec![1.0_f64; 16]);
    assert_eq!(v.len(), 16);
    assert_eq!(allocs, 1);
    assert_eq!(bytes, 128);
}
