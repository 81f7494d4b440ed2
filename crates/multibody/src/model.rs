//! The assembled model: bodies, elements, state layout and the evaluation pipeline.

use crate::body::{BodyDef, Dir, Marker, MarkerDef};
use crate::element::{
    Algebraic, BodyKin, BodyLoads, ConstraintElement, ConstraintLayout, ElementSwitch, EvalCtx,
    ForceElement, LoadPartial, OutputChannel, StationFrame, Wrt,
};
use crate::error::ModelError;
use crate::path::{Path, SpeedProfile};
use dycurv_hybrid::{EvalError, SwitchInfo, SwitchOwner};
use std::collections::HashMap;
use std::sync::Arc;

/// Standard gravity (m/s^2).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// How one direction of a body moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirKind {
    /// Fixed at zero; loads on it are dropped (reacted by the frame).
    Fixed,
    /// Free: index into the generalised coordinates.
    Free(usize),
    /// Prescribed by constraint element `elem`, slot `slot` of its `prescribes` list.
    Prescribed {
        /// Constraint element index.
        elem: usize,
        /// Slot in its layout.
        slot: usize,
    },
    /// Coupled: index into the model's couplings.
    Coupled(usize),
}

/// A body after resolution.
#[derive(Debug, Clone)]
pub struct BodyInfo {
    /// The definition.
    pub def: BodyDef,
    /// Kind of each direction.
    pub dirs: [DirKind; 6],
    /// Index of the spin among the spin states, if any.
    pub spin: Option<usize>,
}

#[derive(Debug, Clone)]
struct Coupling {
    body: usize,
    dir: Dir,
    terms: Vec<(usize, Dir, f64)>,
}

struct ConstraintSlot {
    elem: Box<dyn ConstraintElement>,
    layout: ConstraintLayout,
    state_offset: usize,
    alg_offset: usize,
    output_offset: usize,
}

/// Incrementally builds a [`Model`].
pub struct ModelBuilder {
    path: Arc<dyn Path>,
    speed: SpeedProfile,
    gravity: f64,
    s0: f64,
    bodies: Vec<BodyDef>,
    forces: Vec<Box<dyn ForceElement>>,
    constraints: Vec<Box<dyn ConstraintElement>>,
}

impl ModelBuilder {
    /// Start a model travelling along `path` with `speed`; the reference station starts at
    /// arc length `s0`.
    pub fn new(path: Arc<dyn Path>, speed: SpeedProfile, s0: f64) -> Self {
        ModelBuilder {
            path,
            speed,
            gravity: STANDARD_GRAVITY,
            s0,
            bodies: Vec::new(),
            forces: Vec::new(),
            constraints: Vec::new(),
        }
    }

    /// Set the gravitational acceleration (default standard gravity).
    pub fn gravity(mut self, g: f64) -> Self {
        self.gravity = g;
        self
    }

    /// Add a body; returns its index.
    pub fn add_body(&mut self, def: BodyDef) -> usize {
        self.bodies.push(def);
        self.bodies.len() - 1
    }

    /// Index of a body by name, for element construction.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Body definitions added so far.
    pub fn bodies(&self) -> &[BodyDef] {
        &self.bodies
    }

    /// Resolve a marker definition against the bodies added so far.
    pub fn marker(&self, item: &str, m: &MarkerDef) -> Result<Marker, ModelError> {
        let body = self
            .body_index(&m.body)
            .ok_or_else(|| ModelError::UnknownBody {
                item: item.to_string(),
                body: m.body.clone(),
            })?;
        for (k, v) in m.pos.iter().enumerate() {
            if !v.is_finite() {
                return Err(ModelError::InvalidParameter {
                    item: item.to_string(),
                    field: ["pos.x", "pos.y", "pos.z"][k],
                    value: *v,
                    reason: "must be finite",
                });
            }
        }
        Ok(Marker { body, pos: m.pos })
    }

    /// Add a force element.
    pub fn add_force(&mut self, e: Box<dyn ForceElement>) {
        self.forces.push(e);
    }

    /// Add a constraint element; returns its index among the constraint elements (the index
    /// [`Model::constraint`], [`Model::constraint_mode`] and the mode vectors use).
    pub fn add_constraint(&mut self, e: Box<dyn ConstraintElement>) -> usize {
        self.constraints.push(e);
        self.constraints.len() - 1
    }

    /// Validate and assemble.
    pub fn build(self) -> Result<Model, ModelError> {
        let mut names: HashMap<&str, usize> = HashMap::new();
        for (i, b) in self.bodies.iter().enumerate() {
            if names.insert(b.name.as_str(), i).is_some() {
                return Err(ModelError::Duplicate {
                    kind: "body",
                    name: b.name.clone(),
                });
            }
            validate_body(b)?;
        }
        {
            let mut en: HashMap<&str, ()> = HashMap::new();
            for n in self
                .forces
                .iter()
                .map(|e| e.name())
                .chain(self.constraints.iter().map(|e| e.name()))
            {
                if en.insert(n, ()).is_some() {
                    return Err(ModelError::Duplicate {
                        kind: "element",
                        name: n.to_string(),
                    });
                }
            }
        }
        let nb = self.bodies.len();
        let mut dirs = vec![[DirKind::Fixed; 6]; nb];
        let mut nq = 0;
        let mut free = Vec::new();
        for (i, b) in self.bodies.iter().enumerate() {
            for d in &b.dofs {
                if dirs[i][d.index()] != DirKind::Fixed {
                    return Err(ModelError::Structure {
                        item: b.name.clone(),
                        reason: format!("direction {} listed twice", d.name()),
                    });
                }
                if *d == Dir::Pitch && b.spin {
                    return Err(ModelError::Structure {
                        item: b.name.clone(),
                        reason: "a body with spin cannot also have a free pitch".into(),
                    });
                }
                dirs[i][d.index()] = DirKind::Free(nq);
                free.push((i, *d));
                nq += 1;
            }
        }
        let mut spins = Vec::new();
        let mut spin_idx = vec![None; nb];
        for (i, b) in self.bodies.iter().enumerate() {
            if b.spin {
                spin_idx[i] = Some(spins.len());
                spins.push(i);
            }
        }
        // constraint elements
        let mut constraints = Vec::new();
        let (mut n_own, mut n_alg) = (0, 0);
        for (ci, e) in self.constraints.into_iter().enumerate() {
            let layout = e.layout();
            if layout.algebraic.len() != layout.algebraic_scale.len()
                || layout.states.len() != layout.state_scale.len()
            {
                return Err(ModelError::Structure {
                    item: e.name().to_string(),
                    reason: "layout scales do not match names".into(),
                });
            }
            for (slot, (b, d)) in layout.prescribes.iter().enumerate() {
                if *b >= nb {
                    return Err(ModelError::Structure {
                        item: e.name().to_string(),
                        reason: format!("prescribes unknown body index {b}"),
                    });
                }
                if dirs[*b][d.index()] != DirKind::Fixed {
                    return Err(ModelError::Structure {
                        item: e.name().to_string(),
                        reason: format!(
                            "prescribes {}.{} which is already free or prescribed",
                            self.bodies[*b].name,
                            d.name()
                        ),
                    });
                }
                dirs[*b][d.index()] = DirKind::Prescribed { elem: ci, slot };
            }
            constraints.push(ConstraintSlot {
                elem: e,
                state_offset: n_own,
                alg_offset: n_alg,
                output_offset: 0,
                layout,
            });
            n_own += constraints.last().map_or(0, |c| c.layout.states.len());
            n_alg += constraints.last().map_or(0, |c| c.layout.algebraic.len());
        }
        // couplings, resolved in definition order; masters must be defined (free, prescribed,
        // or coupled earlier) so the forward pass is a simple loop.
        let mut couplings: Vec<Coupling> = Vec::new();
        for (i, b) in self.bodies.iter().enumerate() {
            for c in &b.couplings {
                if dirs[i][c.dir.index()] != DirKind::Fixed {
                    return Err(ModelError::Structure {
                        item: b.name.clone(),
                        reason: format!(
                            "coupled direction {} is also free or prescribed",
                            c.dir.name()
                        ),
                    });
                }
                let mut terms = Vec::new();
                for t in &c.terms {
                    let m = *names
                        .get(t.body.as_str())
                        .ok_or_else(|| ModelError::UnknownBody {
                            item: format!("{} coupling {}", b.name, c.dir.name()),
                            body: t.body.clone(),
                        })?;
                    if !t.coef.is_finite() {
                        return Err(ModelError::InvalidParameter {
                            item: format!("{} coupling {}", b.name, c.dir.name()),
                            field: "coef",
                            value: t.coef,
                            reason: "must be finite",
                        });
                    }
                    terms.push((m, t.dir, t.coef));
                }
                dirs[i][c.dir.index()] = DirKind::Coupled(couplings.len());
                couplings.push(Coupling {
                    body: i,
                    dir: c.dir,
                    terms,
                });
            }
        }
        for c in &couplings {
            for (m, d, _) in &c.terms {
                match dirs[*m][d.index()] {
                    DirKind::Fixed => {
                        return Err(ModelError::MissingDof {
                            item: format!("{} coupling {}", self.bodies[c.body].name, c.dir.name()),
                            body: self.bodies[*m].name.clone(),
                            dir: d.name(),
                        })
                    }
                    DirKind::Coupled(k)
                        if k >= couplings
                            .iter()
                            .position(|x| x.body == c.body && x.dir == c.dir)
                            .unwrap_or(0) =>
                    {
                        return Err(ModelError::Structure {
                            item: format!("{} coupling {}", self.bodies[c.body].name, c.dir.name()),
                            reason:
                                "a coupled master must be defined before the coupling that uses it"
                                    .into(),
                        })
                    }
                    _ => {}
                }
            }
        }
        // force elements' outputs and constraint outputs
        let mut n_out = 0;
        let mut force_out_offsets = Vec::new();
        let mut output_names = Vec::new();
        for f in &self.forces {
            force_out_offsets.push(n_out);
            for o in f.outputs() {
                output_names.push(OutputChannel {
                    name: format!("{}.{}", f.name(), o.name),
                    quantity: o.quantity,
                });
                n_out += 1;
            }
        }
        for c in constraints.iter_mut() {
            c.output_offset = n_out;
            for o in c.elem.outputs() {
                output_names.push(OutputChannel {
                    name: format!("{}.{}", c.elem.name(), o.name),
                    quantity: o.quantity,
                });
                n_out += 1;
            }
        }
        let bodies: Vec<BodyInfo> = self
            .bodies
            .into_iter()
            .enumerate()
            .map(|(i, def)| BodyInfo {
                def,
                dirs: dirs[i],
                spin: spin_idx[i],
            })
            .collect();
        let nf = self.forces.len();
        let ncs = constraints.len();
        let mut model = Model {
            path: self.path,
            speed: self.speed,
            gravity: self.gravity,
            s0: self.s0,
            kin: vec![BodyKin::default(); nb],
            loads: vec![BodyLoads::default(); nb],
            bodies,
            forces: self.forces,
            force_modes: vec![0; nf],
            force_out_offsets,
            constraints,
            constraint_modes: vec![0; ncs],
            couplings,
            free,
            spins,
            nq,
            n_own,
            n_alg,
            n_out,
            output_names,
            switch_map: Vec::new(),
            force_sw_n: Vec::new(),
            cons_sw_n: Vec::new(),
            force_out_n: Vec::new(),
            cons_out_n: Vec::new(),
            frame_cache_t: f64::NAN,
            pre_q: Vec::new(),
            pre_v: Vec::new(),
            eval_count: 0,
            force_skip: vec![false; nf],
            free_expansion: Vec::new(),
            partial_buf: Vec::new(),
        };
        model.free_expansion = model.build_free_expansion();
        let maxp = model
            .constraints
            .iter()
            .map(|c| c.layout.prescribes.len())
            .max()
            .unwrap_or(0);
        model.pre_q = vec![0.0; maxp];
        model.pre_v = vec![0.0; maxp];
        model.rebuild_switch_map();
        Ok(model)
    }
}

fn validate_body(b: &BodyDef) -> Result<(), ModelError> {
    let bad =
        |field: &'static str, value: f64, reason: &'static str| ModelError::InvalidParameter {
            item: b.name.clone(),
            field,
            value,
            reason,
        };
    if !(b.mass.is_finite() && b.mass > 0.0) {
        return Err(bad("mass", b.mass, "must be positive and finite"));
    }
    for (k, field) in ["inertia.roll", "inertia.pitch", "inertia.yaw"]
        .iter()
        .enumerate()
    {
        let v = b.inertia[k];
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(field, v, "must be non-negative and finite"));
        }
        let dir = [Dir::Roll, Dir::Pitch, Dir::Yaw][k];
        if v <= 0.0 && (b.dofs.contains(&dir) || (k == 1 && b.spin)) {
            return Err(bad(
                field,
                v,
                "must be positive for a free rotation or spin",
            ));
        }
    }
    if !b.station.is_finite() {
        return Err(bad("station", b.station, "must be finite"));
    }
    if !b.height.is_finite() {
        return Err(bad("height", b.height, "must be finite"));
    }
    Ok(())
}

/// Free coordinates `(index, coefficient)` a direction equals, `None` when it involves a
/// prescribed direction.
type FreeExpansion = Option<Vec<(usize, f64)>>;

/// Where a switching function of the model comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SwitchSource {
    Force(usize, usize),
    Constraint(usize, usize),
}

/// A multibody model in a moving reference frame.
///
/// State layout (ODE form): `[q (nq), u (nq), spin rates (ns), element states (n_own)]`; the DAE
/// form appends the algebraic unknowns `(n_alg)`.
pub struct Model {
    path: Arc<dyn Path>,
    speed: SpeedProfile,
    gravity: f64,
    s0: f64,
    bodies: Vec<BodyInfo>,
    forces: Vec<Box<dyn ForceElement>>,
    force_modes: Vec<u32>,
    force_out_offsets: Vec<usize>,
    constraints: Vec<ConstraintSlot>,
    constraint_modes: Vec<u32>,
    couplings: Vec<Coupling>,
    free: Vec<(usize, Dir)>,
    spins: Vec<usize>,
    nq: usize,
    n_own: usize,
    n_alg: usize,
    n_out: usize,
    output_names: Vec<OutputChannel>,
    switch_map: Vec<(SwitchSource, ElementSwitch)>,
    /// Switching-function counts per force / constraint element in the current modes, and
    /// output counts (cached so the evaluation allocates nothing).
    force_sw_n: Vec<usize>,
    cons_sw_n: Vec<usize>,
    force_out_n: Vec<usize>,
    cons_out_n: Vec<usize>,
    kin: Vec<BodyKin>,
    loads: Vec<BodyLoads>,
    frame_cache_t: f64,
    pre_q: Vec<f64>,
    pre_v: Vec<f64>,
    eval_count: u64,
    /// Force elements left out of the load phase (for split Jacobians).
    force_skip: Vec<bool>,
    /// Per body and direction: the free coordinates `(index, coefficient)` it equals (free:
    /// itself; fixed: none; coupled: the chain of coupling coefficients down to free masters),
    /// or `None` when a prescribed direction is involved.
    free_expansion: Vec<[FreeExpansion; 6]>,
    partial_buf: Vec<LoadPartial>,
}

/// Buffers an evaluation writes into.
pub struct EvalOut<'a> {
    /// Derivative of the ODE-form state (length `ode_dim`).
    pub deriv: &'a mut [f64],
    /// Algebraic unknowns (ODE form: solved values written here) or their residuals (DAE
    /// form), length `n_alg`.
    pub alg: &'a mut [f64],
    /// Switching-function values of the current modes.
    pub switches: Option<&'a mut [f64]>,
    /// Output channels.
    pub outputs: Option<&'a mut [f64]>,
}

impl Model {
    /// Number of free generalised coordinates.
    pub fn nq(&self) -> usize {
        self.nq
    }
    /// Number of spin degrees of freedom.
    pub fn n_spin(&self) -> usize {
        self.spins.len()
    }
    /// Number of element-owned first-order states.
    pub fn n_own(&self) -> usize {
        self.n_own
    }
    /// Number of algebraic unknowns.
    pub fn n_alg(&self) -> usize {
        self.n_alg
    }
    /// Length of the ODE-form state.
    pub fn ode_len(&self) -> usize {
        2 * self.nq + self.spins.len() + self.n_own
    }
    /// Length of the DAE-form state.
    pub fn dae_len(&self) -> usize {
        self.ode_len() + self.n_alg
    }
    /// Bodies.
    pub fn bodies(&self) -> &[BodyInfo] {
        &self.bodies
    }
    /// Body index by name.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.def.name == name)
    }
    /// The path.
    pub fn path(&self) -> &Arc<dyn Path> {
        &self.path
    }
    /// The speed profile.
    pub fn speed_profile(&self) -> &SpeedProfile {
        &self.speed
    }
    /// Arc length of the reference station at time `t`.
    pub fn station(&self, t: f64) -> f64 {
        self.s0 + self.speed.distance(t)
    }
    /// Gravitational acceleration.
    pub fn gravity(&self) -> f64 {
        self.gravity
    }
    /// Free coordinates `(body, direction)` in state order.
    pub fn free_coordinates(&self) -> &[(usize, Dir)] {
        &self.free
    }
    /// Index in the ODE state of the position of a free direction.
    pub fn q_index(&self, body: usize, dir: Dir) -> Option<usize> {
        match self.bodies.get(body)?.dirs[dir.index()] {
            DirKind::Free(k) => Some(k),
            _ => None,
        }
    }
    /// Index in the ODE state of the velocity of a free direction.
    pub fn u_index(&self, body: usize, dir: Dir) -> Option<usize> {
        self.q_index(body, dir).map(|k| k + self.nq)
    }
    /// Index in the ODE state of a body's spin rate.
    pub fn spin_index(&self, body: usize) -> Option<usize> {
        self.bodies.get(body)?.spin.map(|k| 2 * self.nq + k)
    }
    /// Index in the ODE state of constraint element `elem`'s first own state.
    pub fn own_state_index(&self, elem: usize) -> Option<usize> {
        self.constraints
            .get(elem)
            .map(|c| 2 * self.nq + self.spins.len() + c.state_offset)
    }
    /// Index of constraint element `elem`'s first algebraic unknown in the DAE state.
    pub fn alg_index(&self, elem: usize) -> Option<usize> {
        self.constraints
            .get(elem)
            .map(|c| self.ode_len() + c.alg_offset)
    }
    /// Constraint element by index.
    pub fn constraint(&self, elem: usize) -> &dyn ConstraintElement {
        self.constraints[elem].elem.as_ref()
    }
    /// Number of constraint elements.
    pub fn n_constraints(&self) -> usize {
        self.constraints.len()
    }
    /// Constraint element index by name.
    pub fn constraint_index(&self, name: &str) -> Option<usize> {
        self.constraints.iter().position(|c| c.elem.name() == name)
    }
    /// Names of the DAE-form state variables (the ODE form is the prefix).
    pub fn state_names(&self) -> Vec<String> {
        let mut n = Vec::with_capacity(self.dae_len());
        for (b, d) in &self.free {
            n.push(format!("{}.{}", self.bodies[*b].def.name, d.name()));
        }
        for (b, d) in &self.free {
            n.push(format!("{}.{}_dot", self.bodies[*b].def.name, d.name()));
        }
        for b in &self.spins {
            n.push(format!("{}.spin_rate", self.bodies[*b].def.name));
        }
        for c in &self.constraints {
            for s in &c.layout.states {
                n.push(format!("{}.{}", c.elem.name(), s));
            }
        }
        for c in &self.constraints {
            for s in &c.layout.algebraic {
                n.push(format!("{}.{}", c.elem.name(), s));
            }
        }
        n
    }
    /// Typical magnitudes of the algebraic unknowns.
    pub fn algebraic_scales(&self) -> Vec<f64> {
        self.constraints
            .iter()
            .flat_map(|c| c.layout.algebraic_scale.iter().copied())
            .collect()
    }
    /// Typical magnitudes of the element-owned states.
    pub fn own_state_scales(&self) -> Vec<f64> {
        self.constraints
            .iter()
            .flat_map(|c| c.layout.state_scale.iter().copied())
            .collect()
    }
    /// Output channels (element outputs), in order.
    pub fn output_channels(&self) -> &[OutputChannel] {
        &self.output_names
    }
    /// Number of output channels.
    pub fn n_outputs(&self) -> usize {
        self.n_out
    }
    /// Total number of evaluations of the pipeline so far.
    pub fn eval_count(&self) -> u64 {
        self.eval_count
    }
    /// Mass (or inertia) of each free coordinate, in state order.
    pub fn free_masses(&self) -> Vec<f64> {
        self.free
            .iter()
            .map(|(b, d)| self.mass_of(*b, *d))
            .collect()
    }

    fn mass_of(&self, b: usize, d: Dir) -> f64 {
        let def = &self.bodies[b].def;
        match d {
            Dir::X | Dir::Y | Dir::Z => def.mass,
            Dir::Roll => def.inertia[0],
            Dir::Pitch => def.inertia[1],
            Dir::Yaw => def.inertia[2],
        }
    }

    fn build_free_expansion(&self) -> Vec<[FreeExpansion; 6]> {
        let mut out: Vec<[FreeExpansion; 6]> = Vec::with_capacity(self.bodies.len());
        for b in &self.bodies {
            out.push(std::array::from_fn(|d| match b.dirs[d] {
                DirKind::Free(k) => Some(vec![(k, 1.0)]),
                DirKind::Fixed => Some(Vec::new()),
                DirKind::Prescribed { .. } | DirKind::Coupled(_) => None,
            }));
        }
        // couplings in definition order: masters are free, prescribed or coupled earlier
        for c in &self.couplings {
            let mut exp: Option<Vec<(usize, f64)>> = Some(Vec::new());
            for &(m, d, coef) in &c.terms {
                let me = match self.bodies[m].dirs[d.index()] {
                    DirKind::Coupled(_) | DirKind::Free(_) | DirKind::Fixed => {
                        out[m][d.index()].clone()
                    }
                    DirKind::Prescribed { .. } => None,
                };
                exp = match (exp, me) {
                    (Some(mut e), Some(me)) => {
                        for (k, cm) in me {
                            match e.iter_mut().find(|(j, _)| *j == k) {
                                Some((_, v)) => *v += coef * cm,
                                None => e.push((k, coef * cm)),
                            }
                        }
                        Some(e)
                    }
                    _ => None,
                };
            }
            out[c.body][c.dir.index()] = exp;
        }
        out
    }

    /// Leave the force elements marked `true` out of the load phase of every following
    /// evaluation (until cleared); `mask` has one entry per force element, in the order they
    /// were added. Used to split a Jacobian into difference quotients of the rest of the model
    /// and the analytic partials of the skipped elements.
    ///
    /// # Panics
    /// If `mask` does not have one entry per force element.
    pub fn set_skipped_forces(&mut self, mask: &[bool]) {
        assert_eq!(
            mask.len(),
            self.force_skip.len(),
            "one entry per force element"
        );
        self.force_skip.copy_from_slice(mask);
    }

    /// Evaluate every force element again (undo [`Model::set_skipped_forces`]).
    pub fn clear_skipped_forces(&mut self) {
        self.force_skip.iter_mut().for_each(|v| *v = false);
    }

    /// Number of force elements.
    pub fn n_forces(&self) -> usize {
        self.forces.len()
    }

    /// Analytic partials of the force elements' loads, mapped onto the ODE state: appends
    /// `(row, column, value)` entries of `d x' / d x` (rows are the acceleration rows
    /// `nq + i`, values already divided by the mass or inertia; repeated entries are summed)
    /// and sets `used[e]` for every force element `e` whose partials were taken.
    ///
    /// An element's partials are used only when it provides them
    /// ([`ForceElement::load_partials`]) and every entry maps exactly onto free coordinates:
    /// the motion it depends on and the loads it produces lie on free or fixed directions, or
    /// on coupled directions whose masters (recursively) are free or fixed, through the
    /// coupling coefficients (the couplings' path terms do not depend on the state). An element
    /// touching a prescribed direction (non-zero entry) is not used: its loads feed the
    /// constraint elements' reactions, and the prescribed motion depends nonlinearly on the
    /// state. Assumes, as the evaluation pipeline documents, that constraint elements read the
    /// accumulated loads only on the directions they prescribe.
    pub fn force_partials(
        &mut self,
        t: f64,
        x: &[f64],
        used: &mut [bool],
        out: &mut Vec<(usize, usize, f64)>,
    ) -> Result<(), EvalError> {
        assert_eq!(used.len(), self.forces.len(), "one entry per force element");
        self.kinematics(t, x)?;
        let nq = self.nq;
        let mut buf = std::mem::take(&mut self.partial_buf);
        let ctx = ctx_at(t, self.station(t), &self.speed, self.gravity, &self.kin);
        let mut bad = false;
        for (e, f) in self.forces.iter().enumerate() {
            buf.clear();
            used[e] = false;
            if !f.load_partials(&ctx, self.force_modes[e], &mut buf) {
                continue;
            }
            let start = out.len();
            let mut ok = true;
            'entries: for p in &buf {
                if !p.value.is_finite() {
                    bad = true;
                    ok = false;
                    break;
                }
                let (Some(rows), Some(cols)) = (
                    self.free_expansion
                        .get(p.load_body)
                        .and_then(|d| d[p.load_dir.index()].as_ref()),
                    self.free_expansion
                        .get(p.wrt_body)
                        .and_then(|d| d[p.wrt_dir.index()].as_ref()),
                ) else {
                    ok = false;
                    break 'entries;
                };
                let off = match p.wrt {
                    Wrt::Position => 0,
                    Wrt::Velocity => nq,
                };
                for &(i, ci) in rows {
                    let (b, d) = self.free[i];
                    let m = self.mass_of(b, d);
                    for &(j, cj) in cols {
                        out.push((nq + i, off + j, p.value * ci * cj / m));
                    }
                }
            }
            if ok {
                used[e] = true;
            } else {
                out.truncate(start);
            }
        }
        self.partial_buf = buf;
        if bad {
            return Err(EvalError::Recoverable(format!(
                "non-finite analytic load partial at t = {t}"
            )));
        }
        Ok(())
    }

    // ----- modes and switching functions -------------------------------------------------

    fn rebuild_switch_map(&mut self) {
        self.switch_map.clear();
        self.force_sw_n = self
            .forces
            .iter()
            .enumerate()
            .map(|(i, f)| f.switches(self.force_modes[i]).len())
            .collect();
        self.cons_sw_n = self
            .constraints
            .iter()
            .enumerate()
            .map(|(i, c)| c.elem.switches(self.constraint_modes[i]).len())
            .collect();
        self.force_out_n = self.forces.iter().map(|f| f.outputs().len()).collect();
        self.cons_out_n = self
            .constraints
            .iter()
            .map(|c| c.elem.outputs().len())
            .collect();
        for (i, f) in self.forces.iter().enumerate() {
            for (k, s) in f.switches(self.force_modes[i]).into_iter().enumerate() {
                self.switch_map.push((SwitchSource::Force(i, k), s));
            }
        }
        for (i, c) in self.constraints.iter().enumerate() {
            for (k, s) in c
                .elem
                .switches(self.constraint_modes[i])
                .into_iter()
                .enumerate()
            {
                self.switch_map.push((SwitchSource::Constraint(i, k), s));
            }
        }
    }

    /// Number of switching functions in the current modes.
    pub fn n_switches(&self) -> usize {
        self.switch_map.len()
    }

    /// Name and direction of switching function `i`.
    pub fn switch_info(&self, i: usize) -> SwitchInfo {
        let (src, s) = &self.switch_map[i];
        let owner = match src {
            SwitchSource::Force(e, _) => self.forces[*e].name(),
            SwitchSource::Constraint(e, _) => self.constraints[*e].elem.name(),
        };
        SwitchInfo {
            name: format!("{owner}: {}", s.name),
            direction: s.direction,
        }
    }

    /// Owner of switching function `i`: its element as a component (force elements numbered
    /// first, then constraint elements: [`Model::force_component`],
    /// [`Model::constraint_component`]), its index in the element's list and the element's tag.
    pub fn switch_owner(&self, i: usize) -> SwitchOwner {
        let (src, s) = &self.switch_map[i];
        let (component, local) = match *src {
            SwitchSource::Force(e, k) => (self.force_component(e), k),
            SwitchSource::Constraint(e, k) => (self.constraint_component(e), k),
        };
        SwitchOwner {
            component,
            local,
            tag: s.tag,
        }
    }

    /// The switch's own name within its element ([`crate::ElementSwitch::name`]; the full
    /// name of [`Model::switch_info`] prefixes the element's name).
    pub fn switch_local_name(&self, i: usize) -> &str {
        &self.switch_map[i].1.name
    }

    /// Component number of the element named `name` (force elements first, then constraint
    /// elements), if there is one.
    pub fn component_named(&self, name: &str) -> Option<usize> {
        if let Some(i) = self.forces.iter().position(|f| f.name() == name) {
            return Some(self.force_component(i));
        }
        self.constraints
            .iter()
            .position(|c| c.elem.name() == name)
            .map(|i| self.constraint_component(i))
    }

    /// Component number of force element `elem` (indexing [`Model::component_modes`]).
    pub fn force_component(&self, elem: usize) -> usize {
        elem
    }

    /// Component number of constraint element `elem` (indexing [`Model::component_modes`]).
    pub fn constraint_component(&self, elem: usize) -> usize {
        self.forces.len() + elem
    }

    /// The modes of every element as components: force elements, then constraint elements.
    pub fn component_modes(&self) -> Vec<u32> {
        let mut m = self.force_modes.clone();
        m.extend_from_slice(&self.constraint_modes);
        m
    }

    /// Current modes of force elements and constraint elements.
    pub fn modes(&self) -> (Vec<u32>, Vec<u32>) {
        (self.force_modes.clone(), self.constraint_modes.clone())
    }

    /// Current mode of constraint element `elem`.
    pub fn constraint_mode(&self, elem: usize) -> u32 {
        self.constraint_modes[elem]
    }

    /// Set all modes (e.g. to restore a saved configuration).
    pub fn set_modes(&mut self, force: &[u32], constraint: &[u32]) {
        self.force_modes.copy_from_slice(force);
        self.constraint_modes.copy_from_slice(constraint);
        self.rebuild_switch_map();
    }

    /// Readable label of the current modes (only elements with a named mode).
    pub fn mode_label(&self) -> String {
        let mut parts = Vec::new();
        for (i, c) in self.constraints.iter().enumerate() {
            let n = c.elem.mode_name(self.constraint_modes[i]);
            if !n.is_empty() {
                parts.push(format!("{}:{}", c.elem.name(), n));
            }
        }
        for (i, f) in self.forces.iter().enumerate() {
            let n = f.mode_name(self.force_modes[i]);
            if !n.is_empty() {
                parts.push(format!("{}:{}", f.name(), n));
            }
        }
        if parts.is_empty() {
            "continuous".into()
        } else {
            parts.join(" ")
        }
    }

    /// Largest fixed-step class of the constraint elements' modes.
    pub fn mode_class(&self) -> usize {
        self.constraints
            .iter()
            .enumerate()
            .map(|(i, c)| c.elem.mode_class(self.constraint_modes[i]))
            .max()
            .unwrap_or(0)
    }

    /// Set every constraint element's own states in `x` to their relaxed values at the motion
    /// of `x` at time `t` ([`ConstraintElement::relaxed_state`]; call before
    /// [`Model::init_modes`] for a start at rest).
    pub fn relax_own_states(&mut self, t: f64, x: &mut [f64]) -> Result<(), EvalError> {
        self.kinematics(t, x)?;
        let base = 2 * self.nq + self.spins.len();
        let ctx = ctx_at(t, self.station(t), &self.speed, self.gravity, &self.kin);
        for c in &self.constraints {
            let own = &mut x[base + c.state_offset..base + c.state_offset + c.layout.states.len()];
            c.elem.relaxed_state(&ctx, own);
        }
        Ok(())
    }

    /// Choose every element's initial mode from the ODE-form state `x` at time `t`.
    pub fn init_modes(&mut self, t: f64, x: &[f64]) -> Result<(), EvalError> {
        // The kinematics that the elements' `initial_mode` sees are evaluated with every
        // element in its mode 0 (so the result does not depend on the mode a previous run
        // ended in); if mode 0 cannot be evaluated at `x` (e.g. a contact table that ends at
        // the flange), with the current modes.
        let (fm, cm) = (self.force_modes.clone(), self.constraint_modes.clone());
        self.force_modes.iter_mut().for_each(|m| *m = 0);
        self.constraint_modes.iter_mut().for_each(|m| *m = 0);
        if self.kinematics(t, x).is_err() {
            self.force_modes = fm;
            self.constraint_modes = cm;
            self.kinematics(t, x)?;
        }
        let ctx = ctx_at(t, self.station(t), &self.speed, self.gravity, &self.kin);
        for (i, f) in self.forces.iter().enumerate() {
            self.force_modes[i] = f.initial_mode(&ctx);
        }
        let base = 2 * self.nq + self.spins.len();
        for (i, c) in self.constraints.iter().enumerate() {
            let own = &x[base + c.state_offset..base + c.state_offset + c.layout.states.len()];
            self.constraint_modes[i] = c.elem.initial_mode(&ctx, own);
        }
        self.rebuild_switch_map();
        Ok(())
    }

    /// Apply the transitions for the fired switching functions (model-wide indices) at `t`
    /// on the ODE-form state `x` (projections act on element-owned states).
    pub fn transition(
        &mut self,
        t: f64,
        fired: &[usize],
        x: &mut [f64],
    ) -> Result<dycurv_hybrid::Transition, EvalError> {
        if fired.is_empty() {
            return self.frame_rate_jumps(t, x);
        }
        self.kinematics(t, x)?;
        let mut out = dycurv_hybrid::Transition {
            mode_changed: false,
            state_changed: false,
            note: None,
        };
        let mut notes = Vec::new();
        // group by element
        let mut by_force: Vec<(usize, Vec<usize>)> = Vec::new();
        let mut by_con: Vec<(usize, Vec<usize>)> = Vec::new();
        for &i in fired {
            let Some((src, _)) = self.switch_map.get(i) else {
                return Err(EvalError::Fatal(format!(
                    "switching function {i} does not exist"
                )));
            };
            match *src {
                SwitchSource::Force(e, k) => match by_force.iter_mut().find(|(x, _)| *x == e) {
                    Some((_, v)) => v.push(k),
                    None => by_force.push((e, vec![k])),
                },
                SwitchSource::Constraint(e, k) => match by_con.iter_mut().find(|(x, _)| *x == e) {
                    Some((_, v)) => v.push(k),
                    None => by_con.push((e, vec![k])),
                },
            }
        }
        for (e, ks) in by_force {
            let mut m = self.force_modes[e];
            for k in ks {
                m = self.forces[e].next_mode(m, k);
            }
            if m != self.force_modes[e] {
                out.mode_changed = true;
                self.force_modes[e] = m;
            }
        }
        let base = 2 * self.nq + self.spins.len();
        let ctx = ctx_at(t, self.station(t), &self.speed, self.gravity, &self.kin);
        for (e, ks) in by_con {
            let c = &self.constraints[e];
            let own = &mut x[base + c.state_offset..base + c.state_offset + c.layout.states.len()];
            let mut m = self.constraint_modes[e];
            let component = self.forces.len() + e;
            let tr = c
                .elem
                .transition(&ctx, &mut m, &ks, own)
                .map_err(|err| with_component(err, component))?;
            self.constraint_modes[e] = m;
            out.mode_changed |= tr.mode_changed;
            out.state_changed |= tr.state_changed;
            if let Some(n) = tr.note {
                notes.push(n);
            }
        }
        if !notes.is_empty() {
            out.note = Some(notes.join("; "));
        }
        self.rebuild_switch_map();
        Ok(out)
    }

    /// Jump conditions where a body's station passes a kink of the path (the driver calls
    /// [`Model::transition`] with no fired guard at every stop time).
    ///
    /// At a kink the frame's roll rate jumps by `dw_x = V dphi'` (and its yaw rate by
    /// `dw_z = V dkappa`): the frame-induced loads of [`Model::evaluate`] would contain the
    /// Dirac impulse `-m (dw x r)` that the path's piecewise-smooth second derivatives do not
    /// carry. Integrated across the kink it changes each **free** coordinate's velocity so
    /// that the body's absolute velocity stays continuous:
    /// `dy' = +dw_x z`, `dz' = -dw_x (y - y_axis)`, `d roll' = -dw_x`, `d yaw' = -dw_z`
    /// (`z` the body's height above the frame origin, `y_axis` the bank axis; the same lever
    /// arms as the frame loads, whose neglected terms are neglected here too).
    ///
    /// Named approximation: a body with a direction prescribed by a constraint element (a
    /// wheelset whose height and roll follow the rails) is carried by the frame: all its
    /// relative velocities are kept, i.e. the constraint's impulsive reactions (normal loads,
    /// and the creep and flange forces they allow) are assumed to give it the frame's jump in
    /// every direction. Coupled directions follow their masters, whose couplings carry the
    /// frame terms. Exact for force-free and spring-supported bodies (truck frames, carbody).
    fn frame_rate_jumps(
        &mut self,
        t: f64,
        x: &mut [f64],
    ) -> Result<dycurv_hybrid::Transition, EvalError> {
        let mut out = dycurv_hybrid::Transition {
            mode_changed: false,
            state_changed: false,
            note: None,
        };
        let s = self.station(t);
        let v = self.speed.speed(t);
        let nq = self.nq;
        let mut kinematics_done = false;
        let mut notes = Vec::new();
        for i in 0..self.bodies.len() {
            if self.bodies[i]
                .dirs
                .iter()
                .any(|d| matches!(d, DirKind::Prescribed { .. }))
            {
                // carried by its constraint (a wheelset on the rails): see the doc comment
                continue;
            }
            let si = s + self.bodies[i].def.station;
            let tol = 1e-9 * (1.0 + si.abs());
            for bp in self.path.breakpoints(si - tol, si + tol) {
                let jump = self.path.rate_jump(bp);
                if jump.is_zero() {
                    continue;
                }
                if !kinematics_done {
                    self.kinematics(t, x)?;
                    kinematics_done = true;
                }
                let (wx, wz) = (v * jump.bank_ds, v * jump.kappa);
                let k = &self.kin[i];
                let z_b = k.height + k.q[2];
                let y_rel = k.q[1] - k.frame.bank_axis_y;
                let b = &self.bodies[i];
                let mut changed = Vec::new();
                for (d, dv) in [
                    (Dir::Y, wx * z_b),
                    (Dir::Z, -wx * y_rel),
                    (Dir::Roll, -wx),
                    (Dir::Yaw, -wz),
                ] {
                    if let DirKind::Free(j) = b.dirs[d.index()] {
                        if dv != 0.0 {
                            x[nq + j] += dv;
                            changed.push(format!("{} {:+.3e}", d.name(), dv));
                        }
                    }
                }
                if !changed.is_empty() {
                    out.state_changed = true;
                    notes.push(format!(
                        "{} at path kink s = {bp:.3} m: {}",
                        b.def.name,
                        changed.join(", ")
                    ));
                }
            }
        }
        if !notes.is_empty() {
            out.note = Some(notes.join("; "));
        }
        Ok(out)
    }

    // ----- evaluation ---------------------------------------------------------------------

    fn frames(&mut self, t: f64) {
        if t == self.frame_cache_t {
            return;
        }
        let s = self.station(t);
        for (k, b) in self.kin.iter_mut().zip(self.bodies.iter()) {
            let si = s + b.def.station;
            let pt = self.path.point(si);
            let (theta, bank) = (pt.theta, pt.bank);
            k.frame = StationFrame {
                s: si,
                theta,
                theta_int: pt.theta_int,
                kappa: pt.kappa,
                kappa_ds: pt.kappa_ds,
                bank,
                bank_ds: pt.bank_ds,
                bank_ds2: pt.bank_ds2,
                bank_axis_y: pt.bank_axis_y,
                cos_theta: theta.cos(),
                sin_theta: theta.sin(),
                cos_bank: bank.cos(),
                sin_bank: bank.sin(),
            };
            k.height = b.def.height;
        }
        self.frame_cache_t = t;
    }

    /// Phase 1: motion of every direction from the ODE-form prefix of `x`.
    fn kinematics(&mut self, t: f64, x: &[f64]) -> Result<(), EvalError> {
        self.frames(t);
        let nq = self.nq;
        for (i, b) in self.bodies.iter().enumerate() {
            let k = &mut self.kin[i];
            for d in 0..6 {
                match b.dirs[d] {
                    DirKind::Free(j) => {
                        k.q[d] = x[j];
                        k.v[d] = x[nq + j];
                    }
                    _ => {
                        k.q[d] = 0.0;
                        k.v[d] = 0.0;
                    }
                }
            }
            k.spin = b.spin.map_or(0.0, |j| x[2 * nq + j]);
        }
        let base = 2 * nq + self.spins.len();
        let ctx_s = self.station(t);
        let (speed, accel, g) = (self.speed.speed(t), self.speed.accel(t), self.gravity);
        for ci in 0..self.constraints.len() {
            let c = &self.constraints[ci];
            let np = c.layout.prescribes.len();
            if np == 0 {
                continue;
            }
            let own = &x[base + c.state_offset..base + c.state_offset + c.layout.states.len()];
            {
                let ctx = EvalCtx {
                    t,
                    s: ctx_s,
                    speed,
                    accel,
                    gravity: g,
                    bodies: &self.kin,
                };
                c.elem.kinematics(
                    &ctx,
                    self.constraint_modes[ci],
                    own,
                    &mut self.pre_q[..np],
                    &mut self.pre_v[..np],
                )?;
            }
            for (slot, (b, d)) in c.layout.prescribes.iter().enumerate() {
                self.kin[*b].q[d.index()] = self.pre_q[slot];
                self.kin[*b].v[d.index()] = self.pre_v[slot];
            }
        }
        for c in &self.couplings {
            let (mut q, mut v) = (0.0, 0.0);
            for &(m, d, coef) in &c.terms {
                let (mut qm, mut vm) = (self.kin[m].q[d.index()], self.kin[m].v[d.index()]);
                if m != c.body {
                    let fi = &self.kin[c.body].frame;
                    let fj = &self.kin[m].frame;
                    match d {
                        Dir::Yaw => {
                            qm += fj.theta - fi.theta;
                            vm += speed * (fj.kappa - fi.kappa);
                        }
                        Dir::Roll => {
                            qm += fj.bank - fi.bank;
                            vm += speed * (fj.bank_ds - fi.bank_ds);
                        }
                        Dir::Y => {
                            let dx = fj.s - fi.s;
                            qm += fj.theta_int - fi.theta_int - fi.theta * dx;
                            vm += speed * (fj.theta - fi.theta - fi.kappa * dx);
                        }
                        _ => {}
                    }
                }
                q += coef * qm;
                v += coef * vm;
            }
            self.kin[c.body].q[c.dir.index()] = q;
            self.kin[c.body].v[c.dir.index()] = v;
        }
        for k in &self.kin {
            if k.q.iter().chain(k.v.iter()).any(|v| !v.is_finite()) || !k.spin.is_finite() {
                return Err(EvalError::Recoverable("non-finite body motion".into()));
            }
        }
        Ok(())
    }

    /// Frame-induced inertial loads and gravity (phase 2a).
    ///
    /// Named approximations: the frame's second-order terms `Omega^2 q`, Coriolis terms and
    /// `(bank rate)^2` terms are neglected; gravity and the centripetal acceleration use the
    /// exact bank angle; the bank rotates about the path's bank axis.
    fn frame_loads(&mut self, t: f64) {
        let v = self.speed.speed(t);
        let vd = self.speed.accel(t);
        let g = self.gravity;
        for (i, b) in self.bodies.iter().enumerate() {
            let k = &self.kin[i];
            let f = &k.frame;
            let m = b.def.mass;
            let bank_dd = v * v * f.bank_ds2 + vd * f.bank_ds;
            let yaw_dd = vd * f.kappa + v * v * f.kappa_ds;
            let z_b = k.height + k.q[2];
            let y_b = k.q[1];
            let ay = v * v * f.kappa * f.cos_bank - bank_dd * z_b;
            let az = -v * v * f.kappa * f.sin_bank + bank_dd * (y_b - f.bank_axis_y);
            let l = &mut self.loads[i];
            *l = BodyLoads::default();
            l.f[0] = -m * vd;
            l.f[1] = -m * g * f.sin_bank - m * ay;
            l.f[2] = -m * g * f.cos_bank - m * az;
            l.f[3] = -b.def.inertia[0] * bank_dd;
            l.f[5] = -b.def.inertia[2] * yaw_dd;
            if b.spin.is_some() {
                // gyroscopic moments of the spinning body: d/dt (I_s Omega a_y), a_y the axle
                let is = b.def.inertia[1];
                let wx = k.v[3] + v * f.bank_ds;
                let wz = k.v[5] + v * f.kappa;
                l.f[3] += is * k.spin * wz;
                l.f[5] -= is * k.spin * wx;
            }
        }
    }

    /// Run the whole pipeline on the ODE-form state prefix `x` (length `ode_len`); when `alg`
    /// is `Some`, the algebraic unknowns are given (DAE form) and `out.alg` receives their
    /// residuals, otherwise they are solved and written to `out.alg`.
    pub fn evaluate(
        &mut self,
        t: f64,
        x: &[f64],
        alg: Option<&[f64]>,
        out: EvalOut<'_>,
    ) -> Result<(), EvalError> {
        self.eval_count += 1;
        self.kinematics(t, x)?;
        self.frame_loads(t);
        let ctx_s = self.station(t);
        let (speed, accel, g) = (self.speed.speed(t), self.speed.accel(t), self.gravity);
        let EvalOut {
            deriv,
            alg: alg_out,
            mut switches,
            mut outputs,
        } = out;
        // switch offsets
        let mut sw_off = 0;
        {
            let ctx = EvalCtx {
                t,
                s: ctx_s,
                speed,
                accel,
                gravity: g,
                bodies: &self.kin,
            };
            for (i, f) in self.forces.iter().enumerate() {
                let mode = self.force_modes[i];
                if !self.force_skip[i] {
                    f.eval(&ctx, mode, &mut self.loads)?;
                }
                let ns = self.force_sw_n[i];
                if let Some(sw) = switches.as_deref_mut() {
                    f.switch_values(&ctx, mode, &mut sw[sw_off..sw_off + ns]);
                }
                sw_off += ns;
                if let Some(o) = outputs.as_deref_mut() {
                    let off = self.force_out_offsets[i];
                    let n = self.force_out_n[i];
                    f.output_values(&ctx, mode, &mut o[off..off + n]);
                }
            }
        }
        // pass loads of coupled directions to their masters (reverse order)
        for c in self.couplings.iter().rev() {
            let ld = self.loads[c.body].f[c.dir.index()];
            for &(m, d, coef) in &c.terms {
                self.loads[m].f[d.index()] += coef * ld;
            }
            self.loads[c.body].f[c.dir.index()] = 0.0;
        }
        let nq = self.nq;
        let base = 2 * nq + self.spins.len();
        {
            let ctx = EvalCtx {
                t,
                s: ctx_s,
                speed,
                accel,
                gravity: g,
                bodies: &self.kin,
            };
            for (ci, c) in self.constraints.iter().enumerate() {
                let mode = self.constraint_modes[ci];
                let ns_own = c.layout.states.len();
                let na = c.layout.algebraic.len();
                let own = &x[base + c.state_offset..base + c.state_offset + ns_own];
                let own_d = &mut deriv[base + c.state_offset..base + c.state_offset + ns_own];
                let a_out = &mut alg_out[c.alg_offset..c.alg_offset + na];
                let algebraic = match alg {
                    Some(a) => Algebraic::Given {
                        values: &a[c.alg_offset..c.alg_offset + na],
                        residual: a_out,
                    },
                    None => Algebraic::Solve(a_out),
                };
                let nsw = self.cons_sw_n[ci];
                let sw = switches
                    .as_deref_mut()
                    .map(|s| &mut s[sw_off..sw_off + nsw]);
                sw_off += nsw;
                let no = self.cons_out_n[ci];
                let o = outputs
                    .as_deref_mut()
                    .map(|o| &mut o[c.output_offset..c.output_offset + no]);
                c.elem
                    .reactions(&ctx, mode, own, algebraic, &mut self.loads, own_d, sw, o)?;
            }
        }
        // accelerations of free directions
        for (j, (b, d)) in self.free.iter().enumerate() {
            deriv[j] = x[nq + j];
            deriv[nq + j] = self.loads[*b].f[d.index()] / self.mass_of(*b, *d);
        }
        for (j, b) in self.spins.iter().enumerate() {
            deriv[2 * nq + j] = self.loads[*b].spin / self.bodies[*b].def.inertia[1];
        }
        if deriv.iter().any(|v| !v.is_finite()) {
            return Err(EvalError::Recoverable(format!(
                "non-finite derivative at t = {t}"
            )));
        }
        Ok(())
    }

    /// Motion of every body after the kinematics phase at `(t, x)` (for outputs and checks).
    pub fn body_motion(&mut self, t: f64, x: &[f64]) -> Result<&[BodyKin], EvalError> {
        self.kinematics(t, x)?;
        Ok(&self.kin)
    }

    /// Loads accumulated on each body after the last evaluation (reaction phase included).
    pub fn last_loads(&self) -> &[BodyLoads] {
        &self.loads
    }
}

/// The evaluation context at time `t` for the bodies' motion `kin` (station `s` of the path
/// reference, the speed profile, gravity).
fn ctx_at<'a>(
    t: f64,
    s: f64,
    speed: &SpeedProfile,
    gravity: f64,
    kin: &'a [BodyKin],
) -> EvalCtx<'a> {
    EvalCtx {
        t,
        s,
        speed: speed.speed(t),
        accel: speed.accel(t),
        gravity,
        bodies: kin,
    }
}

/// A validity limit an element reported without knowing its place, given its component
/// number ([`Model::switch_owner`]); other errors unchanged.
fn with_component(err: EvalError, component: usize) -> EvalError {
    match err {
        EvalError::Limit(mut l) if l.component.is_none() => {
            l.component = Some(component);
            EvalError::Limit(l)
        }
        e => e,
    }
}
