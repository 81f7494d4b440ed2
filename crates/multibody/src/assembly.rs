//! The model in the solvers' forms: ODE `x' = f(t, x)` (algebraic unknowns solved inside the
//! right-hand side) and semi-explicit index-1 DAE `F(t, y, y') = [x' - f(t, x, z); g(t, x, z)]`
//! with `y = [x, z]` (algebraic unknowns `z` solved by IDA with the motion), plus Jacobians by
//! finite differences with optional column grouping.

use crate::model::{EvalOut, Model};
use dycurv_hybrid::{DaeModel, EvalError, HybridModel, OdeModel, StateMut, SwitchInfo, Transition};
use faer::{Mat, MatMut};

/// How the ODE Jacobian is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JacobianMode {
    /// Let the solver form it (SUNDIALS difference quotients).
    Solver,
    /// Dense forward differences, one evaluation per column.
    Dense,
    /// Forward differences with structurally independent columns perturbed together; the
    /// sparsity pattern is probed (two states, one column at a time) whenever the discrete mode
    /// changes.
    Grouped,
    /// Analytic partials of the force elements that provide them
    /// ([`crate::ForceElement::load_partials`], mapped onto the free coordinates by
    /// [`Model::force_partials`]; elements touching prescribed directions fall back), plus
    /// forward differences of the rest of the model with those elements left out, columns
    /// grouped by a probed sparsity pattern of that rest (re-probed whenever the discrete mode
    /// or the set of analytic elements changes). Columns on which the rest does not depend cost
    /// no evaluation; the `q' = u` rows are set exactly. The probe, like
    /// [`JacobianMode::Grouped`]'s, samples two states: a dependence that vanishes at both (for
    /// instance a saturated single-mode friction law) is missed until the next re-probe.
    Hybrid,
}

/// Column groups of the grouped Jacobian: the mode label they were probed in, the groups, and
/// the rows each column touches.
type ColumnGroups = (String, Vec<Vec<usize>>, Vec<Vec<usize>>);

/// Column groups and the rows each column touches.
type Pattern = (Vec<Vec<usize>>, Vec<Vec<usize>>);

/// Borrowed [`Pattern`].
type PatternRef<'a> = (&'a [Vec<usize>], &'a [Vec<usize>]);

/// The function a difference quotient differentiates.
#[derive(Clone, Copy)]
enum Differentiated<'a> {
    /// The ODE right-hand side `f(t, x)`.
    Rhs,
    /// The DAE residual `F(t, y, y')` at this fixed `y'`.
    Residual(&'a [f64]),
}

/// Greedy colouring of the columns of a square pattern (`pattern[j]`: rows column `j`
/// touches, `rows` rows in all): each column joins the first group whose rows it does not
/// touch; with `drop_empty`, columns that touch no row are in no group.
fn colour_columns(pattern: &[Vec<usize>], rows: usize, drop_empty: bool) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut rows_of_group: Vec<Vec<bool>> = Vec::new();
    for (j, rows_j) in pattern.iter().enumerate() {
        if drop_empty && rows_j.is_empty() {
            continue;
        }
        let mut placed = false;
        for (g, taken) in groups.iter_mut().zip(rows_of_group.iter_mut()) {
            if rows_j.iter().all(|&i| !taken[i]) {
                g.push(j);
                for &i in rows_j {
                    taken[i] = true;
                }
                placed = true;
                break;
            }
        }
        if !placed {
            let mut taken = vec![false; rows];
            for &i in rows_j {
                taken[i] = true;
            }
            groups.push(vec![j]);
            rows_of_group.push(taken);
        }
    }
    groups
}

/// Hybrid-mode groups: mode label, analytic-element mask, groups, rows of each column.
type HybridGroups = (String, Vec<bool>, Vec<Vec<usize>>, Vec<Vec<usize>>);

/// A [`Model`] with the buffers the solver interfaces need.
pub struct MbsSystem {
    model: Model,
    alg: Vec<f64>,
    fx: Vec<f64>,
    xp: Vec<f64>,
    fp: Vec<f64>,
    jac_mode: JacobianMode,
    groups: Option<ColumnGroups>,
    scales: Vec<f64>,
    rhs_evals: u64,
    jac_evals: u64,
    /// Hybrid mode: mode label and analytic-element mask the groups were probed for, the
    /// groups (columns with an empty pattern left out) and each column's rows.
    hybrid_groups: Option<HybridGroups>,
    analytic_used: Vec<bool>,
    triplets: Vec<(usize, usize, f64)>,
    hs: Vec<f64>,
    /// DAE Jacobian, grouped modes: mode label the residual's column groups were probed in,
    /// the groups and the rows of each column.
    dae_groups: Option<ColumnGroups>,
    /// DAE Jacobian scratch: perturbed `y` and its residual.
    dae_y: Vec<f64>,
    dae_r: Vec<f64>,
    /// Typical magnitudes of the algebraic unknowns (from the constraint layouts).
    alg_scales: Vec<f64>,
    /// DAE Jacobian: group structurally independent columns (default) or one per column.
    dae_grouping: bool,
}

impl MbsSystem {
    /// Wrap a model.
    pub fn new(model: Model, jac_mode: JacobianMode) -> Self {
        let n = model.ode_len();
        let na = model.n_alg();
        let mut scales = vec![0.0; n];
        let nq = model.nq();
        // typical magnitudes: 1 mm or 1 mrad for positions, ten times that per second for rates
        for j in 0..nq {
            scales[j] = 1e-3;
            scales[nq + j] = 1e-2;
        }
        for j in 0..model.n_spin() {
            scales[2 * nq + j] = 1.0;
        }
        let own = model.own_state_scales();
        for (j, s) in own.iter().enumerate() {
            scales[2 * nq + model.n_spin() + j] = *s;
        }
        let alg_scales = model.algebraic_scales();
        MbsSystem {
            model,
            alg: vec![0.0; na],
            fx: vec![0.0; n],
            xp: vec![0.0; n],
            fp: vec![0.0; n],
            jac_mode,
            groups: None,
            scales,
            rhs_evals: 0,
            jac_evals: 0,
            hybrid_groups: None,
            analytic_used: Vec::new(),
            triplets: Vec::new(),
            hs: Vec::new(),
            dae_groups: None,
            dae_y: Vec::new(),
            dae_r: Vec::new(),
            alg_scales,
            dae_grouping: true,
        }
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Mutable access to the model.
    pub fn model_mut(&mut self) -> &mut Model {
        &mut self.model
    }

    /// Unwrap.
    pub fn into_model(self) -> Model {
        self.model
    }

    /// Right-hand-side evaluations made by this wrapper (including those for Jacobians).
    pub fn rhs_evals(&self) -> u64 {
        self.rhs_evals
    }

    /// Jacobian evaluations made by this wrapper.
    pub fn jac_evals(&self) -> u64 {
        self.jac_evals
    }

    /// How the ODE Jacobian is formed from now on (forgets probed sparsity patterns).
    pub fn set_jacobian_mode(&mut self, mode: JacobianMode) {
        self.jac_mode = mode;
        self.groups = None;
        self.hybrid_groups = None;
        self.dae_groups = None;
    }

    /// How the ODE Jacobian is formed.
    pub fn jacobian_mode(&self) -> JacobianMode {
        self.jac_mode
    }

    /// Typical magnitude of each ODE state, used for difference-quotient increments.
    pub fn set_state_scales(&mut self, scales: Vec<f64>) {
        assert_eq!(scales.len(), self.model.ode_len());
        self.scales = scales;
    }

    /// Evaluate the right-hand side and also return the solved algebraic unknowns and outputs.
    pub fn eval_full(
        &mut self,
        t: f64,
        x: &[f64],
        dx: &mut [f64],
        alg: &mut [f64],
        outputs: &mut [f64],
    ) -> Result<(), EvalError> {
        self.rhs_evals += 1;
        self.model.evaluate(
            t,
            x,
            None,
            EvalOut {
                deriv: dx,
                alg,
                switches: None,
                outputs: Some(outputs),
            },
        )
    }

    fn f(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        self.rhs_evals += 1;
        self.model.evaluate(
            t,
            x,
            None,
            EvalOut {
                deriv: dx,
                alg: &mut self.alg,
                switches: None,
                outputs: None,
            },
        )
    }

    /// [`MbsSystem::f`] with the algebraic buffer cleared first (NaN), so that elements that
    /// start their iterations from the previous solution ([`crate::Algebraic::Solve`]) start
    /// cold: the result is then a function of `(t, x)` alone, bit for bit, as the sparsity
    /// probe's exact comparisons need.
    fn f_cold(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        self.alg.fill(f64::NAN);
        self.f(t, x, dx)
    }

    /// Forward-difference increment for unknown `j` (ODE state, or DAE unknown `y = [x, z]`)
    /// at value `vj`: `sqrt(eps) max(|v_j|, typical_j)` ([`MbsSystem::dae_scale`]), rounded to
    /// be exactly representable.
    fn increment(&self, j: usize, vj: f64) -> f64 {
        let typ = vj.abs().max(self.dae_scale(j)).max(1e-12);
        let h = f64::EPSILON.sqrt() * typ;
        // make the increment exactly representable
        (vj + h) - vj
    }

    /// `which` at `(t, v)` into `out`.
    fn eval_at(
        &mut self,
        which: Differentiated<'_>,
        t: f64,
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        match which {
            Differentiated::Rhs => self.f(t, v, out),
            Differentiated::Residual(yp) => self.residual(t, v, yp, out),
        }
    }

    /// `which` at `(t, v)` as a function of `v` alone (the right-hand side started cold, see
    /// [`MbsSystem::f_cold`]; the residual takes its algebraic unknowns from `v`), for the
    /// sparsity probe's exact comparisons.
    fn eval_cold(
        &mut self,
        which: Differentiated<'_>,
        t: f64,
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        match which {
            Differentiated::Rhs => self.f_cold(t, v, out),
            Differentiated::Residual(yp) => self.residual(t, v, yp, out),
        }
    }

    /// Size of the probe's shift of unknown `j` (value `vj`) for its second sample: the
    /// state's typical magnitude; for the DAE residual at least `1e-3 |y_j|`.
    fn probe_shift_scale(&self, which: Differentiated<'_>, j: usize, vj: f64) -> f64 {
        match which {
            Differentiated::Rhs => self.scales[j],
            Differentiated::Residual(_) => self.dae_scale(j).max(1e-3 * vj.abs()),
        }
    }

    /// The column groups of `which` (the ODE's or the DAE's slot).
    fn group_slot(&mut self, which: Differentiated<'_>) -> &mut Option<ColumnGroups> {
        match which {
            Differentiated::Rhs => &mut self.groups,
            Differentiated::Residual(_) => &mut self.dae_groups,
        }
    }

    /// Rows (at or beyond `first_row`) of `which` each column's perturbation changes, sampled
    /// at `x` and at a shifted state, and a greedy colouring of the columns into groups with
    /// disjoint rows; with `drop_empty`, columns that touch no row are in no group.
    fn probe_pattern(
        &mut self,
        which: Differentiated<'_>,
        t: f64,
        x: &[f64],
        first_row: usize,
        drop_empty: bool,
    ) -> Result<Pattern, EvalError> {
        let n = x.len();
        let mut pattern: Vec<Vec<usize>> = vec![Vec::new(); n]; // rows touched by column j
        let mut f0 = vec![0.0; n];
        let mut f1 = vec![0.0; n];
        let mut xs = x.to_vec();
        for pass in 0..2 {
            if pass == 1 {
                for (j, v) in xs.iter_mut().enumerate() {
                    let typ = self.probe_shift_scale(which, j, x[j]);
                    *v = x[j] + 0.37 * typ * (((j * 7919) % 13) as f64 / 13.0 - 0.5);
                }
            }
            self.eval_cold(which, t, &xs, &mut f0)?;
            for j in 0..n {
                let h = self.increment(j, xs[j]);
                let keep = xs[j];
                xs[j] = keep + h;
                self.eval_cold(which, t, &xs, &mut f1)?;
                xs[j] = keep;
                for i in first_row..n {
                    if f1[i] != f0[i] && !pattern[j].contains(&i) {
                        pattern[j].push(i);
                    }
                }
            }
        }
        let groups = colour_columns(&pattern, n, drop_empty);
        Ok((groups, pattern))
    }

    /// Forward-difference Jacobian of the ODE right-hand side at `(t, x)` with `fx = f(t, x)`
    /// (grouped columns in [`JacobianMode::Grouped`], one column per evaluation otherwise).
    /// Increments `sqrt(eps) max(|x_j|, typical_j)` (typical magnitudes from
    /// [`MbsSystem::set_state_scales`]), rounded to be exactly representable.
    pub fn fd_jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        fx: &[f64],
        jac: MatMut<'_, f64>,
    ) -> Result<(), EvalError> {
        self.jac_evals += 1;
        if self.jac_mode == JacobianMode::Grouped {
            self.fd_grouped(Differentiated::Rhs, t, x, fx, jac)
        } else {
            self.fd_columns(Differentiated::Rhs, t, x, fx, None, jac)
        }
    }

    /// [`MbsSystem::fd_columns`] grouped by the pattern of `which`, probed again when the
    /// discrete mode changed since the last probe.
    fn fd_grouped(
        &mut self,
        which: Differentiated<'_>,
        t: f64,
        x: &[f64],
        fx: &[f64],
        jac: MatMut<'_, f64>,
    ) -> Result<(), EvalError> {
        let label = self.model.mode_label();
        let fresh = matches!(self.group_slot(which), Some((l, _, _)) if *l == label);
        if !fresh {
            let (g, p) = self.probe_pattern(which, t, x, 0, false)?;
            *self.group_slot(which) = Some((label, g, p));
        }
        let Some((label, groups, pattern)) = self.group_slot(which).take() else {
            unreachable!("groups were just probed");
        };
        let r = self.fd_columns(which, t, x, fx, Some((&groups, &pattern)), jac);
        *self.group_slot(which) = Some((label, groups, pattern));
        r
    }

    /// Difference quotients of `which` (value `fx` at `(t, x)`) of the columns in `grouped`
    /// (groups and the rows of each column; other entries of those columns are set to zero)
    /// or of every column (`None`).
    fn fd_columns(
        &mut self,
        which: Differentiated<'_>,
        t: f64,
        x: &[f64],
        fx: &[f64],
        grouped: Option<PatternRef<'_>>,
        mut jac: MatMut<'_, f64>,
    ) -> Result<(), EvalError> {
        let n = x.len();
        let (mut xp, mut fp) = match which {
            Differentiated::Rhs => (std::mem::take(&mut self.xp), std::mem::take(&mut self.fp)),
            Differentiated::Residual(_) => {
                let mut r = std::mem::take(&mut self.dae_r);
                r.clear();
                r.resize(n, 0.0);
                (std::mem::take(&mut self.dae_y), r)
            }
        };
        let mut hs = std::mem::take(&mut self.hs);
        xp.clear();
        xp.extend_from_slice(x);
        let mut r = Ok(());
        match grouped {
            Some((groups, pattern)) => {
                for g in groups {
                    hs.clear();
                    for &j in g {
                        let h = self.increment(j, x[j]);
                        xp[j] = x[j] + h;
                        hs.push(h);
                    }
                    r = self.eval_at(which, t, &xp, &mut fp);
                    for (k, &j) in g.iter().enumerate() {
                        xp[j] = x[j];
                        for i in 0..n {
                            jac[(i, j)] = 0.0;
                        }
                        for &i in &pattern[j] {
                            jac[(i, j)] = (fp[i] - fx[i]) / hs[k];
                        }
                    }
                    if r.is_err() {
                        break;
                    }
                }
            }
            None => {
                for j in 0..n {
                    let h = self.increment(j, x[j]);
                    xp[j] = x[j] + h;
                    r = self.eval_at(which, t, &xp, &mut fp);
                    xp[j] = x[j];
                    if r.is_err() {
                        break;
                    }
                    for i in 0..n {
                        jac[(i, j)] = (fp[i] - fx[i]) / h;
                    }
                }
            }
        }
        match which {
            Differentiated::Rhs => {
                self.fp = fp;
                self.xp = xp;
            }
            Differentiated::Residual(_) => {
                self.dae_y = xp;
                self.dae_r = fp;
            }
        }
        self.hs = hs;
        r
    }

    /// The ODE Jacobian at `(t, x)` with `fx = f(t, x)` in this system's [`JacobianMode`]
    /// ([`JacobianMode::Solver`] forms it by dense differences here).
    pub fn jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        fx: &[f64],
        jac: MatMut<'_, f64>,
    ) -> Result<(), EvalError> {
        match self.jac_mode {
            JacobianMode::Hybrid => self.hybrid_jacobian(t, x, jac),
            _ => self.fd_jacobian(t, x, fx, jac),
        }
    }

    /// [`JacobianMode::Hybrid`]: analytic partials of the elements that provide them plus
    /// difference quotients of the rest (see the mode's documentation).
    fn hybrid_jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        mut jac: MatMut<'_, f64>,
    ) -> Result<(), EvalError> {
        self.jac_evals += 1;
        let n = x.len();
        let nq = self.model.nq();
        let mut used = std::mem::take(&mut self.analytic_used);
        used.clear();
        used.resize(self.model.n_forces(), false);
        let mut trip = std::mem::take(&mut self.triplets);
        trip.clear();
        let r = self.model.force_partials(t, x, &mut used, &mut trip);
        let r = r.and_then(|_| {
            self.model.set_skipped_forces(&used);
            let r = self.hybrid_rest(t, x, &used, jac.as_mut());
            self.model.clear_skipped_forces();
            r
        });
        self.analytic_used = used;
        if r.is_ok() {
            for i in 0..nq {
                for j in 0..n {
                    jac[(i, j)] = 0.0;
                }
                jac[(i, nq + i)] = 1.0;
            }
            for &(i, j, v) in &trip {
                jac[(i, j)] += v;
            }
        }
        self.triplets = trip;
        r
    }

    /// Difference quotients of the model with the elements in `used` skipped (already set on
    /// the model), rows `nq..` only, grouped by the probed pattern of that reduced model.
    fn hybrid_rest(
        &mut self,
        t: f64,
        x: &[f64],
        used: &[bool],
        mut jac: MatMut<'_, f64>,
    ) -> Result<(), EvalError> {
        let n = x.len();
        let nq = self.model.nq();
        let label = self.model.mode_label();
        let fresh = matches!(&self.hybrid_groups, Some((l, m, _, _)) if *l == label && m == used);
        if !fresh {
            let (g, p) = self.probe_pattern(Differentiated::Rhs, t, x, nq, true)?;
            self.hybrid_groups = Some((label, used.to_vec(), g, p));
        }
        let Some((label, mask, groups, pattern)) = self.hybrid_groups.take() else {
            unreachable!("groups were just probed");
        };
        // columns outside every group: the reduced model does not depend on them
        for j in 0..n {
            if pattern[j].is_empty() {
                for i in 0..n {
                    jac[(i, j)] = 0.0;
                }
            }
        }
        let r = if groups.is_empty() {
            Ok(())
        } else {
            let mut f0 = std::mem::take(&mut self.fx);
            f0.resize(n, 0.0);
            let r = self.f(t, x, &mut f0).and_then(|_| {
                let grouped = Some((&groups[..], &pattern[..]));
                self.fd_columns(Differentiated::Rhs, t, x, &f0, grouped, jac.as_mut())
            });
            self.fx = f0;
            r
        };
        self.hybrid_groups = Some((label, mask, groups, pattern));
        r
    }

    /// Dense ODE Jacobian `df/dx` at `(t, x)` (forward differences, all columns).
    pub fn jacobian_at(&mut self, t: f64, x: &[f64]) -> Result<Mat<f64>, EvalError> {
        let n = x.len();
        let mut fx = vec![0.0; n];
        self.f(t, x, &mut fx)?;
        let mut j = Mat::<f64>::zeros(n, n);
        let keep = self.jac_mode;
        self.jac_mode = JacobianMode::Dense;
        let r = self.fd_jacobian(t, x, &fx, j.as_mut());
        self.jac_mode = keep;
        r.map(|_| j)
    }

    /// The ODE form's Jacobian `df/dx` at `(t, x)` by central differences, column by column,
    /// with increments `eps^(1/3)` times each state's typical magnitude (truncation and
    /// round-off errors both about `eps^(2/3)`, 4e-11 relative, where the solvers' forward
    /// differences make some 1e-8: enough to blur the damping ratio of an undamped mode), at
    /// twice the evaluations. For linearisations, not for the solvers.
    pub fn jacobian_central_at(&mut self, t: f64, x: &[f64]) -> Result<Mat<f64>, EvalError> {
        let n = x.len();
        let mut xp = x.to_vec();
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        let mut j_mat = Mat::<f64>::zeros(n, n);
        for j in 0..n {
            let typ = x[j].abs().max(self.dae_scale(j)).max(1e-12);
            let h = (x[j] + f64::EPSILON.cbrt() * typ) - x[j];
            xp[j] = x[j] + h;
            self.f(t, &xp, &mut fp)?;
            xp[j] = x[j] - h;
            self.f(t, &xp, &mut fm)?;
            xp[j] = x[j];
            for i in 0..n {
                j_mat[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        Ok(j_mat)
    }

    /// Number of column groups of the last grouped Jacobian (n when dense).
    pub fn jacobian_groups(&self) -> Option<usize> {
        self.groups.as_ref().map(|g| g.1.len())
    }

    /// Hybrid mode: number of column groups (evaluations beyond the base one) of the
    /// difference-quotient part, from the last probe.
    pub fn hybrid_groups(&self) -> Option<usize> {
        self.hybrid_groups.as_ref().map(|g| g.2.len())
    }

    /// Hybrid mode: which force elements' analytic partials the last Jacobian used (in the
    /// order the elements were added).
    pub fn analytic_elements(&self) -> &[bool] {
        &self.analytic_used
    }
}

impl MbsSystem {
    /// Typical magnitude of DAE unknown `j` (`y = [x, z]`): the state scales, then the
    /// constraint elements' `algebraic_scale`.
    fn dae_scale(&self, j: usize) -> f64 {
        match self.scales.get(j) {
            Some(s) => *s,
            None => self.alg_scales[j - self.scales.len()],
        }
    }

    /// Iteration matrix `dF/dy + cj dF/dy'` of the semi-explicit DAE residual
    /// `F = [x' - f(t, x, z); g(t, x, z)]` at `(t, y, yp)` with `res = F(t, y, yp)`.
    ///
    /// `dF/dy` by forward differences of the residual (`y'` held fixed), increments
    /// `sqrt(eps) max(|y_j|, typical_j)` (states: [`MbsSystem::set_state_scales`]; algebraic
    /// unknowns: the constraints' `algebraic_scale`): one residual evaluation per group of
    /// structurally independent columns (the default, [`MbsSystem::set_dae_grouping`]; the
    /// pattern is probed at two states whenever the discrete mode changes, and a dependence
    /// that vanishes at both is missed until the next re-probe) or per column. The ODE
    /// [`JacobianMode`] does not select this (IDA re-forms its matrix at every linear-solver
    /// setup, far more often than CVODE, so the cheaper form is the default); only
    /// [`JacobianMode::Solver`] leaves the matrix to IDA's own difference quotients.
    /// `dF/dy'` is exact: the identity on the differential rows, zero on the algebraic ones.
    pub fn dae_iteration_matrix(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        res: &[f64],
        mut jac: MatMut<'_, f64>,
    ) -> Result<(), EvalError> {
        self.jac_evals += 1;
        let n = self.model.ode_len();
        // the probe leaves the `y'` part out: in semi-explicit form it only adds to the
        // diagonal of the differential rows
        let which = Differentiated::Residual(yp);
        if self.dae_grouping {
            self.fd_grouped(which, t, y, res, jac.as_mut())?;
        } else {
            self.fd_columns(which, t, y, res, None, jac.as_mut())?;
        }
        for i in 0..n {
            jac[(i, i)] += cj;
        }
        Ok(())
    }

    /// Whether the DAE iteration matrix groups structurally independent columns (`true`, the
    /// default) or perturbs one column per residual evaluation (`false`). Independent of the
    /// ODE [`JacobianMode`], except that [`JacobianMode::Solver`] leaves the DAE matrix to IDA.
    pub fn set_dae_grouping(&mut self, grouped: bool) {
        self.dae_grouping = grouped;
        self.dae_groups = None;
    }

    /// DAE: number of column groups of the residual's Jacobian, from the last
    /// probe.
    pub fn dae_jacobian_groups(&self) -> Option<usize> {
        self.dae_groups.as_ref().map(|g| g.1.len())
    }
}

impl OdeModel for MbsSystem {
    fn ode_dim(&self) -> usize {
        self.model.ode_len()
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), EvalError> {
        self.f(t, x, dx)
    }
    fn ode_jacobian(
        &mut self,
        t: f64,
        x: &[f64],
        fx: &[f64],
        jac: MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        if self.jac_mode == JacobianMode::Solver {
            return Ok(false);
        }
        self.jacobian(t, x, fx, jac)?;
        Ok(true)
    }
    fn ode_switches(&mut self, t: f64, x: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        let n = self.model.ode_len();
        let mut dx = std::mem::take(&mut self.fx);
        dx.resize(n, 0.0);
        let r = self.model.evaluate(
            t,
            x,
            None,
            EvalOut {
                deriv: &mut dx,
                alg: &mut self.alg,
                switches: Some(out),
                outputs: None,
            },
        );
        self.fx = dx;
        r
    }
}

impl DaeModel for MbsSystem {
    fn dae_dim(&self) -> usize {
        self.model.dae_len()
    }
    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        res: &mut [f64],
    ) -> Result<(), EvalError> {
        self.rhs_evals += 1;
        let n = self.model.ode_len();
        let (x, z) = y.split_at(n);
        let (rx, rz) = res.split_at_mut(n);
        self.model.evaluate(
            t,
            x,
            Some(z),
            EvalOut {
                deriv: rx,
                alg: rz,
                switches: None,
                outputs: None,
            },
        )?;
        for i in 0..n {
            rx[i] = yp[i] - rx[i];
        }
        Ok(())
    }
    fn differential_flags(&self, id: &mut [bool]) {
        let n = self.model.ode_len();
        for (i, v) in id.iter_mut().enumerate() {
            *v = i < n;
        }
    }
    fn dae_jacobian(
        &mut self,
        t: f64,
        cj: f64,
        y: &[f64],
        yp: &[f64],
        res: &[f64],
        jac: MatMut<'_, f64>,
    ) -> Result<bool, EvalError> {
        if self.jac_mode == JacobianMode::Solver {
            return Ok(false);
        }
        self.dae_iteration_matrix(t, cj, y, yp, res, jac)?;
        Ok(true)
    }
    fn dae_switches(
        &mut self,
        t: f64,
        y: &[f64],
        _yp: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        let n = self.model.ode_len();
        let (x, z) = y.split_at(n);
        let mut dx = std::mem::take(&mut self.fx);
        dx.resize(n, 0.0);
        let mut res = vec![0.0; self.model.n_alg()];
        let r = self.model.evaluate(
            t,
            x,
            Some(z),
            EvalOut {
                deriv: &mut dx,
                alg: &mut res,
                switches: Some(out),
                outputs: None,
            },
        );
        self.fx = dx;
        r
    }
}

impl HybridModel for MbsSystem {
    fn num_switches(&self) -> usize {
        self.model.n_switches()
    }
    fn switch_info(&self, i: usize) -> SwitchInfo {
        self.model.switch_info(i)
    }
    fn mode_label(&self) -> String {
        self.model.mode_label()
    }
    fn switch_owner(&self, i: usize) -> Option<dycurv_hybrid::SwitchOwner> {
        Some(self.model.switch_owner(i))
    }
    fn component_modes(&self) -> Vec<u32> {
        self.model.component_modes()
    }
    fn mode_class(&self) -> usize {
        self.model.mode_class()
    }
    fn transition(
        &mut self,
        t: f64,
        fired: &[usize],
        state: StateMut<'_>,
    ) -> Result<Transition, EvalError> {
        let n = self.model.ode_len();
        match state {
            StateMut::Ode(x) => self.model.transition(t, fired, x),
            StateMut::Dae { y, .. } => self.model.transition(t, fired, &mut y[..n]),
        }
    }
    /// Always: the path's kinks (see [`Path::rate_jump`](crate::Path::rate_jump)) are applied
    /// as jumps of the relative velocities at the stop times (`Model::transition` with no
    /// fired guard).
    fn jumps_at_stop_times(&self) -> bool {
        true
    }
    fn stop_times(&self, t0: f64, t1: f64) -> Vec<f64> {
        let m = &self.model;
        let s0 = m.station(t0);
        let s1 = m.station(t1);
        let mut out = Vec::new();
        for b in m.bodies() {
            let off = b.def.station;
            for s in m.path().breakpoints(s0 + off, s1 + off) {
                let sref = s - off - m.station(0.0);
                if let Some(t) = m.speed_profile().time_at_distance(sref) {
                    if t > t0 && t <= t1 {
                        out.push(t);
                    }
                }
            }
        }
        out.sort_by(|a, b| a.total_cmp(b));
        out.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        out
    }
}

/// Initial DAE state `(y, yp)` from an ODE state: solves the algebraic unknowns inside the
/// right-hand side (the ODE form), so the start is consistent.
pub fn consistent_dae_start(
    sys: &mut MbsSystem,
    t: f64,
    x: &[f64],
) -> Result<(Vec<f64>, Vec<f64>), EvalError> {
    let n = sys.model().ode_len();
    let na = sys.model().n_alg();
    let mut dx = vec![0.0; n];
    let mut z = vec![0.0; na];
    let mut o = vec![0.0; sys.model().n_outputs()];
    sys.eval_full(t, x, &mut dx, &mut z, &mut o)?;
    let mut y = x.to_vec();
    y.extend_from_slice(&z);
    let mut yp = dx;
    yp.extend(std::iter::repeat_n(0.0, na));
    Ok((y, yp))
}
