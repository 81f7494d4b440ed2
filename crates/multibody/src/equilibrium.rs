//! Equilibrium (steady state) of a model in its moving reference frame, with the discrete modes
//! of its hybrid elements found consistently, and continuation in a model parameter.
//!
//! # The equations
//! In the moving frame a steady state of the ODE form `x' = f(t, x)` (layout
//! `[q, u, spin rates, element states]`, see [`crate::Model`]) has every velocity `u` zero and
//! every other derivative zero: `u' = 0`, `spin' = 0`, `element state' = 0`. The unknowns are
//! the positions `q`, the spin rates and the element-owned states (the velocities are held at
//! zero, so the rows `q' = u` hold exactly); the equations are the matching rows of `f`. There
//! are no spin-angle states in the model, so nothing has to be excluded for them.
//!
//! **Co-moving states.** An element state whose derivative, in the current mode, is exactly a
//! coordinate's velocity (`s' = c u_k`, e.g. a flanging rail that moves with its wheelset in
//! two-point contact) has a zero row: `s - c q_k` is constant in that mode, its value set by the
//! mode's entry transition (a projection). Its equation is replaced by that invariant,
//! `s - c q_k = (s - c q_k)` at the start of the solve in that mode. These states are detected
//! from the Jacobian (a zero row) and one probe of each velocity; a zero row that is not of this
//! form is reported as [`EquilibriumError::Singular`], naming the states.
//!
//! # Newton's method
//! The Jacobian of the reduced system is formed by forward differences, one evaluation per
//! unknown (increment `1e-7 max(|x_j|, s_j)` with the typical magnitude `s_j`: 1e-3 for
//! positions, 1 rad/s for spin rates, the element's own scale for element states), every
//! iteration, and factorised by a full-pivoting LU ([`faer`]). Each step is damped by a
//! backtracking line search on the 2-norm of the scaled residual (halving up to
//! [`EquilibriumOptions::max_halvings`] times; a trial state where the model cannot be
//! evaluated counts as a failed trial). The residual is scaled per row: acceleration and spin
//! rows by the model's gravity (so the residual of a body reads as a fraction of its weight),
//! element-state rows by the element's state scale per second. Converged when the scaled
//! max-norm is at most [`EquilibriumOptions::tolerance`], or when the iteration stagnates at
//! the evaluation's round-off within [`NOISE_FACTOR`] times it (see there).
//!
//! # Modes
//! After convergence every switching function of the current modes
//! ([`HybridModel::switch_info`], values from [`OdeModel::ode_switches`]) is checked against
//! its valid side: a `Falling` guard must be `>= -guard_tolerance`, a `Rising` guard
//! `<= guard_tolerance`; `Both` guards define no side and are not checked. The violated guards
//! are fired together through the model's own [`HybridModel::transition`] (with its
//! projections) and the equilibrium is solved again in the new modes. A mode set met a second
//! time at the same parameter is a cycle: [`EquilibriumError::ModeCycle`] names the guards
//! fired along it. Elements named in [`EquilibriumOptions::frozen_elements`] keep their modes
//! (their guards are not checked), e.g. a friction element held saturated.
//!
//! # Continuation
//! [`solve_continuation`] solves a family of models `build(p)` for `p` from 0 to 1 (e.g. the
//! track curvature and cant scaled by `p`), each from the previous solution and modes, with a
//! step that grows by half after a success and halves after a failure, down to
//! [`EquilibriumOptions::min_step`]. At the first failure after an accepted step (typically a
//! fold of the solution branch: the equilibrium jumps to another branch, as the time
//! simulation's state does), the model's own dynamics are followed from the previous solution
//! by [`pseudo_transient`] continuation at the new parameter before Newton's method resumes.
//! Where the step has then shrunk below [`EquilibriumOptions::min_step`] and
//! [`EquilibriumOptions::relaxation`] allows it, as a last resort before giving up, the
//! dynamics are followed by [`relax_with_events`]: a time integration (the caller's integrator,
//! [`Relaxation`], events located) in which
//! the modes change as the run's do (a wheel grazing its flange, say, whose modes the
//! equilibrium iteration only cycles through), and Newton's method resumes from its end.

use crate::assembly::MbsSystem;
use crate::Model;
use dycurv_hybrid::{Direction, EvalError, HybridModel, HybridOdeModel, OdeModel, StateMut};
use faer::linalg::solvers::Solve;
use faer::Mat;
use thiserror::Error;

/// A solve whose line search cannot reduce the residual any more, with a negligible Newton
/// step (below 1e-9 of every unknown's scale), is accepted as converged when its residual is
/// within this factor of [`EquilibriumOptions::tolerance`] (round-off of the evaluation, e.g.
/// with very stiff elements); the reported residual is the one reached.
pub const NOISE_FACTOR: f64 = 1e3;

/// Settings of the equilibrium solver.
#[derive(Debug, Clone)]
pub struct EquilibriumOptions {
    /// Convergence limit on the scaled residual max-norm (see the module documentation).
    pub tolerance: f64,
    /// Newton iterations per solve in one mode set.
    pub max_iterations: usize,
    /// Step halvings of the line search per iteration.
    pub max_halvings: usize,
    /// Mode changes per parameter value.
    pub max_mode_changes: usize,
    /// Slack of the guard sign check (in the guard's own units).
    pub guard_tolerance: f64,
    /// Names of elements whose modes are held: their guards are not checked.
    pub frozen_elements: Vec<String>,
    /// Switching functions fired once through the model's transition before the first solve
    /// of [`solve_continuation`]; their elements are then frozen.
    pub initial_transitions: Vec<GuardRef>,
    /// First continuation step in the parameter (0 < step <= 1).
    pub first_step: f64,
    /// Smallest continuation step before giving up.
    pub min_step: f64,
    /// The time integration [`relax_with_events`] tried where the continuation would
    /// otherwise stall (the step below `min_step`); `None`: not tried. The model's path must
    /// extend far enough for the bodies to travel that long.
    pub relaxation: Option<Relaxation>,
}

/// One switching function of one element: the element's name and the switch's name within
/// it ([`crate::ElementSwitch::name`]), each an identifier compared whole. Shown as
/// `"element: guard"`, the model's full name of the switch.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GuardRef {
    /// The element's name.
    pub element: String,
    /// The switch's name within the element.
    pub guard: String,
}

impl std::fmt::Display for GuardRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.element, self.guard)
    }
}

/// The components ([`Model::switch_owner`]) of the elements named in `names`; a name no
/// element has is an input error.
fn frozen_components(m: &Model, names: &[String]) -> Result<Vec<usize>, EquilibriumError> {
    names
        .iter()
        .map(|n| {
            m.component_named(n).ok_or_else(|| {
                EquilibriumError::Input(format!("no element named {n:?} to hold in its mode"))
            })
        })
        .collect()
}

/// A time integrator as the continuation's last resort ([`Relaxation`]): integrates `model`
/// from `x0` at `t0` to `t_end`, locating its events and applying its transitions, and returns
/// the final state, or a description of the failure. The core supplies none itself (it does not
/// depend on any integrator); a caller passes e.g. one that runs CVODE from `dycurv-solvers`.
pub type Integrator =
    fn(model: &mut dyn HybridOdeModel, t0: f64, x0: &[f64], t_end: f64) -> Result<Vec<f64>, String>;

/// The time integration [`relax_with_events`] performs.
#[derive(Debug, Clone, Copy)]
pub struct Relaxation {
    /// How long to follow the dynamics (s).
    pub duration: f64,
    /// The integrator that follows them.
    pub integrator: Integrator,
}

impl Default for EquilibriumOptions {
    fn default() -> Self {
        EquilibriumOptions {
            tolerance: 1e-10,
            max_iterations: 40,
            max_halvings: 12,
            max_mode_changes: 24,
            guard_tolerance: 1e-9,
            frozen_elements: Vec::new(),
            initial_transitions: Vec::new(),
            first_step: 0.125,
            min_step: 1.0 / 4096.0,
            relaxation: None,
        }
    }
}

/// A converged equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// ODE-form state (velocities zero).
    pub x: Vec<f64>,
    /// Newton iterations of the last solve (final parameter, final modes).
    pub iterations: usize,
    /// Newton iterations over every mode set and continuation step.
    pub total_iterations: usize,
    /// Scaled residual max-norm at the solution.
    pub residual_norm: f64,
    /// Label of the modes at the solution ([`HybridModel::mode_label`]).
    pub mode_label: String,
    /// Transitions applied, in order: `(parameter, guard names fired together)`.
    pub transitions: Vec<(f64, Vec<String>)>,
    /// Accepted continuation steps (0 for a single solve).
    pub continuation_steps: usize,
    /// Of these, steps reached by [`pseudo_transient`] continuation (across a fold).
    pub pseudo_transient_steps: usize,
    /// Of these, steps reached by [`relax_with_events`] (time integration with mode changes).
    pub relaxation_steps: usize,
    /// Right-hand-side evaluations over all solves.
    pub evaluations: u64,
    /// Co-moving element states at the solution and the coordinate each follows.
    pub comoving: Vec<(String, String)>,
}

/// Failure of the equilibrium solver.
#[derive(Debug, Clone, Error)]
pub enum EquilibriumError {
    /// The model could not be evaluated (not in a line-search trial).
    #[error("model evaluation failed at parameter {parameter}: {source}")]
    Eval {
        /// Continuation parameter.
        parameter: f64,
        /// The failure.
        #[source]
        source: EvalError,
    },
    /// Newton's method did not reach the tolerance.
    #[error(
        "no convergence at parameter {parameter} in modes [{modes}]: scaled residual {residual:.3e} \
         after {iterations} iterations (largest in the equation of {worst})"
    )]
    NoConvergence {
        /// Continuation parameter.
        parameter: f64,
        /// Mode label.
        modes: String,
        /// Iterations made.
        iterations: usize,
        /// Scaled residual max-norm reached.
        residual: f64,
        /// State whose equation has the largest residual.
        worst: String,
    },
    /// The reduced Jacobian is singular.
    #[error("singular equilibrium equations at parameter {parameter}: no determining equation for {states:?}")]
    Singular {
        /// Continuation parameter.
        parameter: f64,
        /// States whose equations vanish (or the whole system when none was identified).
        states: Vec<String>,
    },
    /// The mode search returned to a mode set already tried at this parameter.
    #[error(
        "modes cycle at parameter {parameter}: guards fired {guards:?}, modes visited {modes:?}"
    )]
    ModeCycle {
        /// Continuation parameter.
        parameter: f64,
        /// Guards fired along the cycle, in order.
        guards: Vec<String>,
        /// Mode labels visited.
        modes: Vec<String>,
    },
    /// More mode changes than [`EquilibriumOptions::max_mode_changes`].
    #[error("more than {limit} mode changes at parameter {parameter}; last guards {guards:?}")]
    TooManyModeChanges {
        /// Continuation parameter.
        parameter: f64,
        /// The limit.
        limit: usize,
        /// Last guards fired.
        guards: Vec<String>,
    },
    /// A switching function named in [`EquilibriumOptions::initial_transitions`] does not exist
    /// in the initial modes.
    #[error("no switching function named {name:?} in the initial modes (have: {available:?})")]
    UnknownGuard {
        /// The name asked for.
        name: String,
        /// The names available.
        available: Vec<String>,
    },
    /// The model family could not be built.
    #[error("building the model at parameter {parameter}: {message}")]
    Build {
        /// Continuation parameter.
        parameter: f64,
        /// Why.
        message: String,
    },
    /// The continuation step fell below [`EquilibriumOptions::min_step`].
    #[error("continuation stalled at parameter {parameter} (step {step:.2e}): {last}")]
    Stalled {
        /// Last accepted parameter.
        parameter: f64,
        /// Step that failed.
        step: f64,
        /// The failure at the smallest step.
        last: Box<EquilibriumError>,
    },
    /// Bad options or state length.
    #[error("equilibrium input: {0}")]
    Input(String),
}

impl EquilibriumError {
    /// The validity limit of the model behind this failure (a wheel lifting off, say), if a
    /// model evaluation reported one, here or in the failure a stalled continuation ended on.
    pub fn limit(&self) -> Option<&dycurv_hybrid::ValidityLimit> {
        match self {
            EquilibriumError::Eval { source, .. } => source.limit(),
            EquilibriumError::Stalled { last, .. } => last.limit(),
            _ => None,
        }
    }
}

/// Reduced-system layout of a model.
struct Layout {
    n: usize,
    nq: usize,
    /// Unknown (and equation) indices into the ODE state.
    idx: Vec<usize>,
    /// Typical magnitude of each unknown.
    scale: Vec<f64>,
    /// Residual scale of each equation.
    rscale: Vec<f64>,
    names: Vec<String>,
}

fn layout(sys: &MbsSystem) -> Layout {
    let m = sys.model();
    let nq = m.nq();
    let n = m.ode_len();
    let ns = m.n_spin();
    let g = if m.gravity() > 0.0 { m.gravity() } else { 1.0 };
    let own = m.own_state_scales();
    let mut idx = Vec::new();
    let mut scale = Vec::new();
    let mut rscale = Vec::new();
    for j in 0..nq {
        idx.push(j);
        scale.push(1e-3);
        rscale.push(g);
    }
    for j in 0..ns {
        idx.push(2 * nq + j);
        scale.push(1.0);
        rscale.push(g);
    }
    for (j, s) in own.iter().enumerate() {
        idx.push(2 * nq + ns + j);
        let s = if s.is_finite() && *s > 0.0 { *s } else { 1.0 };
        scale.push(s);
        rscale.push(s);
    }
    Layout {
        n,
        nq,
        idx,
        scale,
        rscale,
        names: m.state_names(),
    }
}

/// Equation row of the reduced system for unknown `k`: positions `q_k` pair with the
/// acceleration rows `nq + k`; spin rates and element states with their own rows.
fn row_of(l: &Layout, k: usize) -> usize {
    let i = l.idx[k];
    if i < l.nq {
        l.nq + i
    } else {
        i
    }
}

fn residual(
    sys: &mut MbsSystem,
    l: &Layout,
    t: f64,
    x: &[f64],
    dx: &mut [f64],
    r: &mut [f64],
) -> Result<(), EvalError> {
    sys.rhs(t, x, dx)?;
    for k in 0..l.idx.len() {
        let v = dx[row_of(l, k)] / l.rscale[k];
        if !v.is_finite() {
            return Err(EvalError::Recoverable(format!(
                "non-finite derivative of {}",
                l.names[row_of(l, k)]
            )));
        }
        r[k] = v;
    }
    Ok(())
}

fn max_norm(r: &[f64]) -> f64 {
    r.iter().fold(0.0, |a, v| a.max(v.abs()))
}

fn two_norm(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// A co-moving state: unknown position `k`, coordinate `q` (ODE index), coefficient `c`,
/// invariant value.
#[derive(Debug, Clone, Copy)]
struct Comoving {
    k: usize,
    q: usize,
    c: f64,
    value: f64,
}

/// Find the zero rows of the Jacobian and classify them as co-moving states.
fn comoving_states(
    sys: &mut MbsSystem,
    l: &Layout,
    t: f64,
    x: &[f64],
    jac: &Mat<f64>,
    parameter: f64,
) -> Result<Vec<Comoving>, EquilibriumError> {
    let m = l.idx.len();
    let big = (0..m)
        .flat_map(|i| (0..m).map(move |j| (i, j)))
        .fold(0.0_f64, |a, (i, j)| a.max(jac[(i, j)].abs()));
    let zero_rows: Vec<usize> = (0..m)
        .filter(|&i| (0..m).all(|j| jac[(i, j)].abs() <= 1e-14 * big.max(1e-300)))
        .collect();
    if zero_rows.is_empty() {
        return Ok(Vec::new());
    }
    let eval = |source| EquilibriumError::Eval { parameter, source };
    let mut dx0 = vec![0.0; l.n];
    sys.rhs(t, x, &mut dx0).map_err(eval)?;
    // the derivative of each zero row with respect to each velocity
    let mut dep = vec![vec![0.0; l.nq]; zero_rows.len()];
    let mut xp = x.to_vec();
    let mut dx = vec![0.0; l.n];
    let h = 1e-6;
    for k in 0..l.nq {
        xp[l.nq + k] = h;
        sys.rhs(t, &xp, &mut dx).map_err(eval)?;
        xp[l.nq + k] = 0.0;
        for (zi, &i) in zero_rows.iter().enumerate() {
            let r = row_of(l, i);
            dep[zi][k] = (dx[r] - dx0[r]) / h;
        }
    }
    let mut out = Vec::new();
    let mut bad = Vec::new();
    for (zi, &i) in zero_rows.iter().enumerate() {
        let d = &dep[zi];
        let top = d.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let hits: Vec<usize> = (0..l.nq).filter(|&k| d[k].abs() > 1e-6 * top).collect();
        if top > 0.0 && hits.len() == 1 && l.idx[i] >= 2 * l.nq {
            let q = hits[0];
            let c = d[q];
            // the invariant is kept at the value the iteration starts from
            out.push(Comoving {
                k: i,
                q,
                c,
                value: x[l.idx[i]] - c * x[q],
            });
        } else {
            bad.push(l.names[l.idx[i]].clone());
        }
    }
    if !bad.is_empty() {
        return Err(EquilibriumError::Singular {
            parameter,
            states: bad,
        });
    }
    Ok(out)
}

/// Reduced Jacobian by forward differences (rows scaled as the residual).
fn jacobian(
    sys: &mut MbsSystem,
    l: &Layout,
    t: f64,
    x: &[f64],
    r0: &[f64],
) -> Result<Mat<f64>, EvalError> {
    let m = l.idx.len();
    let mut jac = Mat::<f64>::zeros(m, m);
    let mut xp = x.to_vec();
    let mut dx = vec![0.0; l.n];
    let mut r = vec![0.0; m];
    for j in 0..m {
        let i = l.idx[j];
        let h = 1e-7 * x[i].abs().max(l.scale[j]);
        xp[i] = x[i] + h;
        let res = residual(sys, l, t, &xp, &mut dx, &mut r);
        xp[i] = x[i];
        res?;
        for k in 0..m {
            jac[(k, j)] = (r[k] - r0[k]) / h;
        }
    }
    Ok(jac)
}

/// `build(p)` in the force and constraint modes of `sys` (the previous solution's).
fn build_in_modes<B>(build: &mut B, p: f64, sys: &MbsSystem) -> Result<MbsSystem, EquilibriumError>
where
    B: FnMut(f64) -> Result<MbsSystem, String>,
{
    let (fm, cm) = sys.model().modes();
    let mut s = build(p).map_err(|message| EquilibriumError::Build {
        parameter: p,
        message,
    })?;
    s.model_mut().set_modes(&fm, &cm);
    Ok(s)
}

/// How an attempt moves the start before Newton's method: nothing, a pseudo-transient, a
/// relaxation with events.
type Approach<'a> = dyn FnMut(&mut MbsSystem, &mut Vec<f64>) -> Result<(), EquilibriumError> + 'a;

/// The model at parameter `p`, in `sys`'s modes, brought from `x0` by `approach` (nothing,
/// [`pseudo_transient`] or [`relax_with_events`]) and then solved there by [`solve`]; its
/// evaluations are added to `evals` whether or not it succeeds.
#[allow(clippy::too_many_arguments)]
fn attempt_at<B>(
    build: &mut B,
    p: f64,
    sys: &MbsSystem,
    x0: &[f64],
    t: f64,
    opts: &EquilibriumOptions,
    evals: &mut u64,
    approach: &mut Approach<'_>,
) -> Result<(MbsSystem, Equilibrium), EquilibriumError>
where
    B: FnMut(f64) -> Result<MbsSystem, String>,
{
    let mut s = build_in_modes(build, p, sys)?;
    let mut x = x0.to_vec();
    let r = approach(&mut s, &mut x).and_then(|_| solve(&mut s, t, &x, opts, p));
    *evals += s.rhs_evals();
    r.map(|e| (s, e))
}

/// How a continuation step reached its solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reached {
    /// Newton's method from the previous solution.
    Newton,
    /// Newton's method after [`pseudo_transient`] continuation.
    PseudoTransient,
    /// Newton's method after [`relax_with_events`].
    Relaxation,
}

/// Newton's failure after `iterations` iterations at the reduced residual `r` (max norm
/// `residual`), naming the unknown whose equation is worst.
fn no_convergence(
    sys: &MbsSystem,
    l: &Layout,
    r: &[f64],
    parameter: f64,
    iterations: usize,
    residual: f64,
) -> EquilibriumError {
    let worst = (0..r.len())
        .max_by(|a, b| r[*a].abs().total_cmp(&r[*b].abs()))
        .map(|k| l.names[l.idx[k]].clone())
        .unwrap_or_default();
    EquilibriumError::NoConvergence {
        parameter,
        modes: sys.mode_label(),
        iterations,
        residual,
        worst,
    }
}

/// Newton's method in the current modes; returns (iterations, residual norm).
fn newton(
    sys: &mut MbsSystem,
    t: f64,
    x: &mut [f64],
    opts: &EquilibriumOptions,
    parameter: f64,
    comoving_out: &mut Vec<Comoving>,
) -> Result<(usize, f64), EquilibriumError> {
    let l = layout(sys);
    let m = l.idx.len();
    for v in &mut x[l.nq..2 * l.nq] {
        *v = 0.0;
    }
    let eval = |source| EquilibriumError::Eval { parameter, source };
    let mut dx = vec![0.0; l.n];
    let mut r = vec![0.0; m];
    residual(sys, &l, t, x, &mut dx, &mut r).map_err(eval)?;
    let mut comoving: Option<Vec<Comoving>> = None;
    let mut iters = 0;
    loop {
        let norm = max_norm(&r);
        if norm <= opts.tolerance {
            *comoving_out = comoving.unwrap_or_default();
            return Ok((iters, norm));
        }
        if iters >= opts.max_iterations {
            return Err(no_convergence(sys, &l, &r, parameter, iters, norm));
        }
        iters += 1;
        let mut jac = jacobian(sys, &l, t, x, &r).map_err(eval)?;
        let cm = match &comoving {
            Some(c) => c.clone(),
            None => {
                let c = comoving_states(sys, &l, t, x, &jac, parameter)?;
                comoving = Some(c.clone());
                c
            }
        };
        // replace the equations of co-moving states by their invariants (scaled by the
        // state's magnitude)
        let mut rhs = Mat::<f64>::zeros(m, 1);
        for k in 0..m {
            rhs[(k, 0)] = r[k];
        }
        for c in &cm {
            let kq = l.idx.iter().position(|&i| i == c.q).unwrap_or(0);
            for j in 0..m {
                jac[(c.k, j)] = 0.0;
            }
            let s = l.scale[c.k];
            jac[(c.k, c.k)] = 1.0 / s;
            jac[(c.k, kq)] -= c.c / s;
            rhs[(c.k, 0)] = (x[l.idx[c.k]] - c.c * x[c.q] - c.value) / s;
        }
        let lu = jac.full_piv_lu();
        let mut step = rhs.clone();
        lu.solve_in_place(step.as_mut());
        dycurv_hybrid::clear_upper_vector_state();
        // singularity check: the step must be finite and solve the linear system
        let mut lin_res: f64 = 0.0;
        let mut finite = true;
        for i in 0..m {
            let mut s = -rhs[(i, 0)];
            for j in 0..m {
                s += jac[(i, j)] * step[(j, 0)];
            }
            lin_res = lin_res.max(s.abs());
            finite &= step[(i, 0)].is_finite();
        }
        let rhs_norm = (0..m).fold(0.0_f64, |a, i| a.max(rhs[(i, 0)].abs()));
        if !finite || lin_res > 1e-6 * rhs_norm.max(1e-300) {
            return Err(EquilibriumError::Singular {
                parameter,
                states: Vec::new(),
            });
        }
        // line search
        let merit0 = {
            let mut v = r.clone();
            for c in &cm {
                v[c.k] = rhs[(c.k, 0)];
            }
            two_norm(&v)
        };
        let mut alpha = 1.0;
        let mut xt = x.to_vec();
        let mut rt = vec![0.0; m];
        let mut accepted = false;
        for _ in 0..=opts.max_halvings {
            for k in 0..m {
                xt[l.idx[k]] = x[l.idx[k]] - alpha * step[(k, 0)];
            }
            if residual(sys, &l, t, &xt, &mut dx, &mut rt).is_ok() {
                let mut v = rt.clone();
                for c in &cm {
                    v[c.k] = (xt[l.idx[c.k]] - c.c * xt[c.q] - c.value) / l.scale[c.k];
                }
                if two_norm(&v) <= (1.0 - 1e-4 * alpha) * merit0 {
                    accepted = true;
                    break;
                }
            }
            alpha *= 0.5;
        }
        if !accepted {
            // stagnation at the evaluation's round-off level (e.g. very stiff elements): the
            // full step is negligible against every unknown's scale and the residual is
            // within NOISE_FACTOR of the tolerance
            let step_size = (0..m).fold(0.0_f64, |a, k| a.max(step[(k, 0)].abs() / l.scale[k]));
            if step_size <= 1e-9 && norm <= NOISE_FACTOR * opts.tolerance {
                *comoving_out = cm;
                return Ok((iters, norm));
            }
            return Err(no_convergence(sys, &l, &r, parameter, iters, norm));
        }
        x.copy_from_slice(&xt);
        r.copy_from_slice(&rt);
    }
}

/// Guards violated at `x` (indices), ignoring frozen elements.
fn violated_guards(
    sys: &mut MbsSystem,
    t: f64,
    x: &[f64],
    opts: &EquilibriumOptions,
    parameter: f64,
) -> Result<Vec<usize>, EquilibriumError> {
    let ns = sys.num_switches();
    let mut g = vec![0.0; ns];
    sys.ode_switches(t, x, &mut g)
        .map_err(|source| EquilibriumError::Eval { parameter, source })?;
    let frozen = frozen_components(sys.model(), &opts.frozen_elements)?;
    let mut out = Vec::new();
    for (i, v) in g.iter().enumerate() {
        let info = sys.switch_info(i);
        if frozen.contains(&sys.model().switch_owner(i).component) {
            continue;
        }
        let bad = match info.direction {
            Direction::Falling => *v < -opts.guard_tolerance,
            Direction::Rising => *v > opts.guard_tolerance,
            Direction::Both => false,
        };
        if bad || !v.is_finite() {
            out.push(i);
        }
    }
    Ok(out)
}

/// Most pseudo-time steps of [`pseudo_transient`].
pub const PSEUDO_MAX_STEPS: usize = 400;

/// Pseudo-transient continuation: follow the model's own dynamics `x' = f(t, x)` (the full ODE
/// form, velocities included) from `x` towards a stable equilibrium by implicit Euler steps
/// `(I / tau - J) dx = f(x)` (linearly implicit Euler) with the dense Jacobian `J` re-formed
/// every step and the pseudo time step `tau` grown by half after every accepted step (up to
/// 1e4 s); a step where the model cannot be evaluated, or whose residual exceeds 1e3 times the
/// starting one, is retried with `tau / 4`. The transient's residual may grow on the way (the
/// bodies accelerate), so it is not used to control `tau`. Starts at `tau = 1 ms`;
/// stops when the scaled max-norm of the full residual is at most `1e-6` (Newton finishes from
/// there) or after [`PSEUDO_MAX_STEPS`]. Used by [`solve_continuation`] where the
/// natural-parameter continuation fails (a fold of the solution branch, across which the
/// dynamics jump to the other branch as the time simulation does). Returns the steps taken.
/// The modes are not changed on the way; [`solve`] checks them afterwards.
pub fn pseudo_transient(
    sys: &mut MbsSystem,
    t: f64,
    x: &mut [f64],
    parameter: f64,
) -> Result<usize, EquilibriumError> {
    let n = x.len();
    let l = layout(sys);
    // row scales of the full state: velocity rows 1e-2 m/s (or rad/s), the others as in the
    // reduced residual
    let mut rs = vec![1e-2; n];
    for k in 0..l.idx.len() {
        rs[row_of(&l, k)] = l.rscale[k];
    }
    let norm = |f: &[f64]| (0..n).fold(0.0_f64, |a, i| a.max((f[i] / rs[i]).abs()));
    let eval = |source| EquilibriumError::Eval { parameter, source };
    let mut f = vec![0.0; n];
    sys.rhs(t, x, &mut f).map_err(eval)?;
    let mut fn0 = norm(&f);
    let f_start = fn0;
    let mut tau = 1e-3;
    let mut ft = vec![0.0; n];
    let mut xt = x.to_vec();
    for step in 0..PSEUDO_MAX_STEPS {
        if fn0 <= 1e-6 {
            return Ok(step);
        }
        let jac = sys.jacobian_at(t, x).map_err(eval)?;
        let mut accepted = false;
        for _ in 0..20 {
            let mut a = Mat::<f64>::zeros(n, n);
            for i in 0..n {
                for j in 0..n {
                    a[(i, j)] = -jac[(i, j)];
                }
                a[(i, i)] += 1.0 / tau;
            }
            let mut d = Mat::<f64>::zeros(n, 1);
            for i in 0..n {
                d[(i, 0)] = f[i];
            }
            a.full_piv_lu().solve_in_place(d.as_mut());
            dycurv_hybrid::clear_upper_vector_state();
            for i in 0..n {
                xt[i] = x[i] + d[(i, 0)];
            }
            let ok = (0..n).all(|i| xt[i].is_finite()) && sys.rhs(t, &xt, &mut ft).is_ok();
            let fnt = if ok { norm(&ft) } else { f64::INFINITY };
            if fnt.is_finite() && fnt <= 1e3 * f_start.max(1e-6) {
                x.copy_from_slice(&xt);
                f.copy_from_slice(&ft);
                tau = (tau * 1.5).min(1e4);
                fn0 = fnt;
                accepted = true;
                break;
            }
            tau *= 0.25;
        }
        if !accepted {
            break;
        }
    }
    if fn0 <= 1e-6 {
        Ok(PSEUDO_MAX_STEPS)
    } else {
        Err(EquilibriumError::NoConvergence {
            parameter,
            modes: sys.mode_label(),
            iterations: PSEUDO_MAX_STEPS,
            residual: fn0,
            worst: "pseudo-transient continuation".into(),
        })
    }
}

/// Follow the model's dynamics from `x` at time `t` for [`Relaxation::duration`] seconds with
/// the caller's [`Relaxation::integrator`] (events located, the modes changing as a time
/// simulation's do) and leave its
/// final state in `x` and its final modes in `sys`: where a continuation step's Newton
/// iterations cycle through modes at a grazing contact, the run settles in the modes the
/// equilibrium has. The equilibrium must then be confirmed by [`solve`] (a run that ends in
/// a limit cycle, not at rest, is not one). The elements named in `frozen` keep their modes
/// (their assumption, e.g. a friction held broken away, is not the dynamics'): their
/// switching functions are held positive during the run, and a run that changed their modes
/// all the same is refused.
pub fn relax_with_events(
    sys: &mut MbsSystem,
    t: f64,
    x: &mut Vec<f64>,
    relaxation: &Relaxation,
    parameter: f64,
    frozen: &[String],
) -> Result<(), EquilibriumError> {
    let duration = relaxation.duration;
    if !(duration.is_finite() && duration > 0.0) {
        return Err(EquilibriumError::Input(format!(
            "relaxation duration {duration} s must be positive"
        )));
    }
    // the frozen elements' modes
    let components = frozen_components(sys.model(), frozen)?;
    let held = |sys: &MbsSystem| -> Vec<u32> {
        let modes = sys.model().component_modes();
        components.iter().map(|&c| modes[c]).collect()
    };
    let before = held(sys);
    let mut model = HeldModes::new(sys, &components);
    let r = (relaxation.integrator)(&mut model, t, x, t + duration);
    drop(model);
    let after = held(sys);
    let failed = |why: String| EquilibriumError::NoConvergence {
        parameter,
        modes: sys.mode_label(),
        iterations: 0,
        residual: f64::INFINITY,
        worst: format!("relaxation by time integration{why}"),
    };
    if before != after {
        return Err(failed(format!(
            " changed the modes of held elements {frozen:?} from {before:?} to {after:?}"
        )));
    }
    *x = r.map_err(|e| failed(format!(": {e}")))?;
    Ok(())
}

/// `sys` with the switching functions of the components in `frozen` held at +1 (they never
/// fire), for [`relax_with_events`]; everything else forwarded.
struct HeldModes<'a> {
    sys: &'a mut MbsSystem,
    frozen: &'a [usize],
    /// Indices of the held switching functions in the current mode.
    held: Vec<usize>,
}

impl<'a> HeldModes<'a> {
    fn new(sys: &'a mut MbsSystem, frozen: &'a [usize]) -> Self {
        let mut m = HeldModes {
            sys,
            frozen,
            held: Vec::new(),
        };
        m.refresh();
        m
    }
    /// The held indices of the current mode (the switching functions change with the mode).
    fn refresh(&mut self) {
        self.held = (0..self.sys.num_switches())
            .filter(|&i| {
                self.frozen
                    .contains(&self.sys.model().switch_owner(i).component)
            })
            .collect();
    }
}

impl OdeModel for HeldModes<'_> {
    fn ode_dim(&self) -> usize {
        self.sys.ode_dim()
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        self.sys.rhs(t, x, dx)
    }
    fn ode_jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        fx: &[f64],
        jac: faer::MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        self.sys.ode_jacobian(t, x, fx, jac)
    }
    fn ode_switches(&mut self, t: f64, x: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.sys.ode_switches(t, x, out)?;
        for &i in &self.held {
            out[i] = 1.0;
        }
        Ok(())
    }
}

impl HybridModel for HeldModes<'_> {
    dycurv_hybrid::forward_hybrid_queries!(sys);
    fn transition(
        &mut self,
        t: f64,
        fired: &[usize],
        state: StateMut<'_>,
    ) -> Result<dycurv_hybrid::Transition, EvalError> {
        let r = self.sys.transition(t, fired, state);
        self.refresh();
        r
    }
}

/// Solve the equilibrium of `sys` at time `t` from `x0` (ODE form), in the model's current
/// modes and then in the modes its transitions lead to, until every checked guard is on its
/// valid side (see the module documentation). `parameter` only labels errors.
pub fn solve(
    sys: &mut MbsSystem,
    t: f64,
    x0: &[f64],
    opts: &EquilibriumOptions,
    parameter: f64,
) -> Result<Equilibrium, EquilibriumError> {
    let n = sys.model().ode_len();
    if x0.len() != n {
        return Err(EquilibriumError::Input(format!(
            "state has {} entries, the model {n}",
            x0.len()
        )));
    }
    if x0.iter().any(|v| !v.is_finite()) {
        return Err(EquilibriumError::Input(
            "the starting state is not finite".into(),
        ));
    }
    let evals0 = sys.rhs_evals();
    let mut x = x0.to_vec();
    let mut visited = vec![sys.mode_label()];
    let mut fired_names: Vec<String> = Vec::new();
    let mut transitions = Vec::new();
    let mut total = 0;
    loop {
        let mut cm = Vec::new();
        let (it, norm) = newton(sys, t, &mut x, opts, parameter, &mut cm)?;
        total += it;
        let bad = violated_guards(sys, t, &x, opts, parameter)?;
        if bad.is_empty() {
            let names = sys.model().state_names();
            return Ok(Equilibrium {
                x,
                iterations: it,
                total_iterations: total,
                residual_norm: norm,
                mode_label: sys.mode_label(),
                transitions,
                continuation_steps: 0,
                pseudo_transient_steps: 0,
                relaxation_steps: 0,
                evaluations: sys.rhs_evals() - evals0,
                comoving: cm
                    .iter()
                    .map(|c| {
                        let l = layout(sys);
                        (names[l.idx[c.k]].clone(), names[c.q].clone())
                    })
                    .collect(),
            });
        }
        let names: Vec<String> = bad.iter().map(|&i| sys.switch_info(i).name).collect();
        if transitions.len() >= opts.max_mode_changes {
            return Err(EquilibriumError::TooManyModeChanges {
                parameter,
                limit: opts.max_mode_changes,
                guards: names,
            });
        }
        HybridModel::transition(sys, t, &bad, StateMut::Ode(&mut x))
            .map_err(|source| EquilibriumError::Eval { parameter, source })?;
        fired_names.extend(names.iter().cloned());
        transitions.push((parameter, names));
        let label = sys.mode_label();
        if let Some(pos) = visited.iter().position(|v| *v == label) {
            let cycle_guards = transitions[pos..]
                .iter()
                .flat_map(|(_, g)| g.iter().cloned())
                .collect();
            visited.push(label);
            return Err(EquilibriumError::ModeCycle {
                parameter,
                guards: cycle_guards,
                modes: visited[pos..].to_vec(),
            });
        }
        visited.push(label);
    }
}

/// Solve the equilibria of the model family `build(p)` for `p` from 0 to 1 (see the module
/// documentation): the model at `p = 0` starts from `x_start` with modes chosen by
/// [`crate::Model::init_modes`] and then [`EquilibriumOptions::initial_transitions`]; every
/// later model starts from the previous solution and its modes. Returns the model at `p = 1`
/// (in the solution's modes) and the solution.
pub fn solve_continuation<B>(
    mut build: B,
    t: f64,
    x_start: &[f64],
    opts: &EquilibriumOptions,
) -> Result<(MbsSystem, Equilibrium), EquilibriumError>
where
    B: FnMut(f64) -> Result<MbsSystem, String>,
{
    if !(opts.first_step > 0.0 && opts.first_step <= 1.0 && opts.min_step > 0.0) {
        return Err(EquilibriumError::Input(format!(
            "continuation steps must satisfy 0 < min_step, 0 < first_step <= 1 (got {}, {})",
            opts.min_step, opts.first_step
        )));
    }
    let mut opts = opts.clone();
    let mut sys = build(0.0).map_err(|message| EquilibriumError::Build {
        parameter: 0.0,
        message,
    })?;
    let mut x = x_start.to_vec();
    sys.model_mut()
        .init_modes(t, &x)
        .map_err(|source| EquilibriumError::Eval {
            parameter: 0.0,
            source,
        })?;
    let mut transitions = Vec::new();
    if !opts.initial_transitions.is_empty() {
        let available: Vec<String> = (0..sys.num_switches())
            .map(|i| sys.switch_info(i).name)
            .collect();
        let mut fire = Vec::new();
        for g in &opts.initial_transitions {
            let m = sys.model();
            let found = m.component_named(&g.element).and_then(|c| {
                (0..m.n_switches()).find(|&i| {
                    m.switch_owner(i).component == c && m.switch_local_name(i) == g.guard
                })
            });
            match found {
                Some(i) => fire.push(i),
                None => {
                    return Err(EquilibriumError::UnknownGuard {
                        name: g.to_string(),
                        available,
                    })
                }
            }
            opts.frozen_elements.push(g.element.clone());
        }
        HybridModel::transition(&mut sys, t, &fire, StateMut::Ode(&mut x)).map_err(|source| {
            EquilibriumError::Eval {
                parameter: 0.0,
                source,
            }
        })?;
        transitions.push((
            0.0,
            opts.initial_transitions
                .iter()
                .map(ToString::to_string)
                .collect(),
        ));
    }
    let mut sol = solve(&mut sys, t, &x, &opts, 0.0)?;
    let mut evals = sol.evaluations;
    let mut total = sol.total_iterations;
    transitions.append(&mut sol.transitions);
    let mut p = 0.0;
    let mut step = opts.first_step;
    let mut steps = 0;
    let mut pseudo_steps = 0;
    let mut relax_steps = 0;
    let mut tried_pseudo = false;
    while p < 1.0 {
        let p_try = (p + step).min(1.0);
        // Newton's method at p_try from the last solution, after `approach` has moved it
        let mut attempt_from_last = |approach: &mut Approach<'_>| {
            attempt_at(
                &mut build, p_try, &sys, &sol.x, t, &opts, &mut evals, approach,
            )
        };
        let attempt = attempt_from_last(&mut |_, _| Ok(()));
        // the accepted solution at p_try, and how it was reached
        let accepted = match attempt {
            Ok(found) => Some((found, Reached::Newton)),
            Err(err @ (EquilibriumError::Build { .. } | EquilibriumError::Input(_))) => {
                return Err(err)
            }
            Err(err) => {
                // once per accepted step: the dynamics from the previous solution to the
                // equilibrium at p_try (a fold of the branch, see `pseudo_transient`)
                let mut jump = None;
                if !tried_pseudo {
                    tried_pseudo = true;
                    jump =
                        attempt_from_last(&mut |s, x| pseudo_transient(s, t, x, p_try).map(|_| ()))
                            .ok()
                            .map(|found| (found, Reached::PseudoTransient));
                }
                if jump.is_none() {
                    step *= 0.5;
                    if step < opts.min_step {
                        // the last resort before giving up: the dynamics with their mode
                        // changes, from the last solution to the next parameter
                        if let Some(relaxation) = &opts.relaxation {
                            let frozen = &opts.frozen_elements;
                            jump = attempt_from_last(&mut |s, x| {
                                relax_with_events(s, t, x, relaxation, p_try, frozen)
                            })
                            .ok()
                            .map(|found| (found, Reached::Relaxation));
                        }
                        if jump.is_none() {
                            return Err(EquilibriumError::Stalled {
                                parameter: p,
                                step,
                                last: Box::new(err),
                            });
                        }
                    }
                }
                jump
            }
        };
        if let Some(((s, mut e), how)) = accepted {
            sys = s;
            total += e.total_iterations;
            transitions.append(&mut e.transitions);
            sol = e;
            p = p_try;
            steps += 1;
            tried_pseudo = false;
            match how {
                Reached::Newton => step = (step * 1.5).min(1.0),
                Reached::PseudoTransient => pseudo_steps += 1,
                Reached::Relaxation => relax_steps += 1,
            }
        }
    }
    sol.total_iterations = total;
    sol.transitions = transitions;
    sol.continuation_steps = steps;
    sol.pseudo_transient_steps = pseudo_steps;
    sol.relaxation_steps = relax_steps;
    sol.evaluations = evals;
    Ok((sys, sol))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{BodyDef, Dir, MarkerDef};
    use crate::element::{BodyLoads, ElementSwitch, EvalCtx, ForceElement};
    use crate::elements::{BumpStop, BumpStopDef, SpringDamper, SpringDamperDef};
    use crate::model::ModelBuilder;
    use crate::path::{SpeedProfile, StraightPath};
    use crate::JacobianMode;
    use std::sync::Arc;

    const K: f64 = 2.0e5;
    const MASS: f64 = 100.0;

    fn builder() -> ModelBuilder {
        let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(10.0), 0.0);
        b.add_body(BodyDef {
            name: "ground".into(),
            mass: 1.0,
            inertia: [1.0; 3],
            station: 0.0,
            height: 0.0,
            dofs: vec![],
            spin: false,
            couplings: vec![],
        });
        b.add_body(BodyDef {
            name: "m".into(),
            mass: MASS,
            inertia: [1.0; 3],
            station: 0.0,
            height: 0.0,
            dofs: vec![Dir::Y],
            spin: false,
            couplings: vec![],
        });
        b
    }

    fn marker(body: &str) -> MarkerDef {
        MarkerDef {
            body: body.into(),
            pos: [0.0; 3],
        }
    }

    /// Adds the lateral spring `K` from the ground to the mass, with damping `c` (N s/m) and
    /// preload `p` (N).
    fn add_spring(b: &mut ModelBuilder, c: f64, p: f64) {
        let s = SpringDamper::new(
            &SpringDamperDef {
                name: "spring".into(),
                from: marker("ground"),
                to: marker("m"),
                k: [0.0, K, 0.0],
                c: [0.0, c, 0.0],
                preload: [0.0, p, 0.0],
                d0: [0.0; 3],
            },
            b,
        )
        .unwrap();
        b.add_force(Box::new(s));
    }

    /// A lateral spring `K` to the ground with preload `p` (force on the mass at zero
    /// deflection), optionally a bump stop of clearance `gap` and stiffness `k2`.
    fn spring_system(p: f64, stop: Option<(f64, f64)>) -> MbsSystem {
        let mut b = builder();
        add_spring(&mut b, 10.0, p);
        if let Some((gap, k2)) = stop {
            let e = BumpStop::new(
                &BumpStopDef {
                    name: "stop".into(),
                    from: marker("ground"),
                    to: marker("m"),
                    axis: Dir::Y,
                    clearance: gap,
                    k: k2,
                    c: 0.0,
                },
                &b,
            )
            .unwrap();
            b.add_force(Box::new(e));
        }
        MbsSystem::new(b.build().unwrap(), JacobianMode::Dense)
    }

    #[test]
    fn linear_spring_with_preload_settles_at_p_over_k() {
        let p = 500.0;
        let mut sys = spring_system(p, None);
        let x0 = vec![0.0; sys.model().ode_len()];
        sys.model_mut().init_modes(0.0, &x0).unwrap();
        let e = solve(&mut sys, 0.0, &x0, &EquilibriumOptions::default(), 1.0).unwrap();
        assert!((e.x[0] - p / K).abs() < 1e-12, "{}", e.x[0]);
        assert_eq!(e.x[1], 0.0);
        // a linear problem: one Newton step, and at most one more to remove the error of the
        // difference-quotient Jacobian
        assert!(e.iterations <= 2, "{}", e.iterations);
        assert!(e.transitions.is_empty());
    }

    #[test]
    fn bump_stop_contact_is_found_through_its_transition() {
        // free: y = p / K = 5 mm beyond the 2 mm clearance, so the stop closes; in contact
        // K y = p - k2 (y - gap) gives y = (p + k2 gap) / (K + k2)
        let (p, gap, k2) = (1000.0, 2e-3, 3e5);
        let mut sys = spring_system(p, Some((gap, k2)));
        let x0 = vec![0.0; sys.model().ode_len()];
        sys.model_mut().init_modes(0.0, &x0).unwrap();
        assert_eq!(sys.mode_label(), "stop:free");
        let e = solve(&mut sys, 0.0, &x0, &EquilibriumOptions::default(), 1.0).unwrap();
        let y = (p + k2 * gap) / (K + k2);
        assert!((e.x[0] - y).abs() < 1e-12, "{} vs {y}", e.x[0]);
        assert_eq!(e.mode_label, "stop:contact+");
        assert_eq!(e.transitions.len(), 1);
        assert_eq!(e.transitions[0].1, vec!["stop: closes +".to_string()]);
        // a frozen element keeps its mode (and the free solution)
        let mut sys = spring_system(p, Some((gap, k2)));
        sys.model_mut().init_modes(0.0, &x0).unwrap();
        let o = EquilibriumOptions {
            frozen_elements: vec!["stop".into()],
            ..Default::default()
        };
        let e = solve(&mut sys, 0.0, &x0, &o, 1.0).unwrap();
        assert!((e.x[0] - p / K).abs() < 1e-12);
        assert_eq!(e.mode_label, "stop:free");
    }

    #[test]
    fn continuation_reaches_the_end_of_the_family() {
        let (p, gap, k2) = (1000.0, 2e-3, 3e5);
        let x0 = vec![0.0; 2];
        let (sys, e) = solve_continuation(
            |s| Ok(spring_system(p * s, Some((gap, k2)))),
            0.0,
            &x0,
            &EquilibriumOptions::default(),
        )
        .unwrap();
        let y = (p + k2 * gap) / (K + k2);
        assert!((e.x[0] - y).abs() < 1e-12);
        assert_eq!(sys.mode_label(), "stop:contact+");
        assert!(e.continuation_steps >= 1);
        // the stop closed on the way, where p s / K first exceeded the clearance
        let (ps, _) = &e.transitions[0];
        assert!(p * ps / K > gap, "closed at s = {ps}");
        // named inputs
        let bad = EquilibriumOptions {
            initial_transitions: vec![GuardRef {
                element: "stop".into(),
                guard: "nothing".into(),
            }],
            ..Default::default()
        };
        let err = solve_continuation(|s| Ok(spring_system(p * s, None)), 0.0, &x0, &bad);
        assert!(matches!(err, Err(EquilibriumError::UnknownGuard { .. })));
    }

    #[test]
    fn pseudo_transient_follows_the_dynamics_to_the_equilibrium() {
        // a lightly damped oscillator released 10 mm from its equilibrium p / K
        let p = 500.0;
        let mut sys = spring_system(p, None);
        let mut x = vec![1e-2, 0.0];
        sys.model_mut().init_modes(0.0, &x).unwrap();
        let steps = pseudo_transient(&mut sys, 0.0, &mut x, 1.0).unwrap();
        assert!(steps > 0 && steps < PSEUDO_MAX_STEPS, "{steps}");
        assert!((x[0] - p / K).abs() < 1e-6 * 1e-2, "{}", x[0]);
        let e = solve(&mut sys, 0.0, &x, &EquilibriumOptions::default(), 1.0).unwrap();
        assert!((e.x[0] - p / K).abs() < 1e-12);
    }

    /// A force `+F` in mode 0 (valid while `y <= 0`) and `-F` in mode 1 (valid while `y >= 0`):
    /// with the spring, mode 0 settles at `y = F / K > 0` and mode 1 at `-F / K < 0`, so no mode
    /// set is consistent (like a Coulomb force whose sign follows the motion it causes).
    struct Contrary;

    impl ForceElement for Contrary {
        fn name(&self) -> &str {
            "contrary"
        }
        fn eval(
            &self,
            _ctx: &EvalCtx<'_>,
            mode: u32,
            loads: &mut [BodyLoads],
        ) -> Result<(), EvalError> {
            loads[1].f[1] += if mode == 0 { 100.0 } else { -100.0 };
            Ok(())
        }
        fn switches(&self, mode: u32) -> Vec<ElementSwitch> {
            vec![ElementSwitch {
                name: if mode == 0 { "y rises" } else { "y falls" }.into(),
                direction: Direction::Falling,
                tag: 0,
            }]
        }
        fn switch_values(&self, ctx: &EvalCtx<'_>, mode: u32, out: &mut [f64]) {
            let y = ctx.bodies[1].q[1];
            out[0] = if mode == 0 { -y } else { y };
        }
        fn next_mode(&self, mode: u32, _fired: usize) -> u32 {
            1 - mode.min(1)
        }
        fn mode_name(&self, mode: u32) -> String {
            format!("m{mode}")
        }
    }

    #[test]
    fn inconsistent_modes_are_reported_as_a_cycle_naming_the_guards() {
        let mut b = builder();
        add_spring(&mut b, 0.0, 0.0);
        b.add_force(Box::new(Contrary));
        let mut sys = MbsSystem::new(b.build().unwrap(), JacobianMode::Dense);
        let x0 = vec![0.0; 2];
        sys.model_mut().init_modes(0.0, &x0).unwrap();
        match solve(&mut sys, 0.0, &x0, &EquilibriumOptions::default(), 0.5) {
            Err(EquilibriumError::ModeCycle {
                parameter, guards, ..
            }) => {
                assert_eq!(parameter, 0.5);
                assert_eq!(
                    guards,
                    vec!["contrary: y rises".to_string(), "contrary: y falls".into()]
                );
            }
            other => panic!("expected a mode cycle, got {other:?}"),
        }
    }

    #[test]
    fn a_loaded_coordinate_without_stiffness_is_singular() {
        // a constant force (the contrary element held in one mode) and nothing to resist it
        let mut b = builder();
        b.add_force(Box::new(Contrary));
        let mut sys = MbsSystem::new(b.build().unwrap(), JacobianMode::Dense);
        let x0 = vec![0.0; 2];
        sys.model_mut().init_modes(0.0, &x0).unwrap();
        let o = EquilibriumOptions {
            frozen_elements: vec!["contrary".into()],
            ..Default::default()
        };
        match solve(&mut sys, 0.0, &x0, &o, 0.0) {
            Err(EquilibriumError::Singular { states, .. }) => {
                assert_eq!(states, vec!["m.y".to_string()])
            }
            other => panic!("expected singular equations, got {other:?}"),
        }
        let err = solve(&mut sys, 0.0, &[f64::NAN, 0.0], &o, 0.0);
        assert!(matches!(err, Err(EquilibriumError::Input(_))));
    }
}
