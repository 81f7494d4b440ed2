//! The element interface: what force and constraint elements see and produce.
//!
//! Evaluation of a model at `(t, state)` runs in phases:
//! 1. kinematics: free directions from the state; directions prescribed by constraint elements
//!    ([`ConstraintElement::kinematics`]); coupled directions;
//! 2. loads: frame-induced inertial loads and gravity on every body, then every
//!    [`ForceElement::eval`];
//! 3. loads on coupled directions are passed to their masters;
//! 4. every [`ConstraintElement::reactions`] reads the loads accumulated on the directions it
//!    prescribes, solves (ODE form) or checks (DAE form) its algebraic unknowns, adds its
//!    reaction loads and the derivatives of its own states;
//! 5. accelerations of free directions.
//!
//! Elements never change their own mode while being evaluated: the mode is passed in, and only
//! the driver changes it through `transition`.

use crate::body::{Dir, Marker};
use dycurv_hybrid::{Direction, EvalError, Transition};
use nalgebra::Vector3;

/// Path-frame values at one body's station.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StationFrame {
    /// Arc length of the station (m).
    pub s: f64,
    /// Heading (rad).
    pub theta: f64,
    /// Heading integral (rad m).
    pub theta_int: f64,
    /// Curvature (1/m).
    pub kappa: f64,
    /// d kappa / ds (1/m^2).
    pub kappa_ds: f64,
    /// Bank angle (rad).
    pub bank: f64,
    /// d bank / ds (rad/m).
    pub bank_ds: f64,
    /// d^2 bank / ds^2 (rad/m^2).
    pub bank_ds2: f64,
    /// Lateral position of the bank axis (m).
    pub bank_axis_y: f64,
    /// cos and sin of the heading.
    pub cos_theta: f64,
    /// sin of the heading.
    pub sin_theta: f64,
    /// cos of the bank.
    pub cos_bank: f64,
    /// sin of the bank.
    pub sin_bank: f64,
}

/// Motion of one body: all six directions (free, prescribed, coupled or fixed at zero) and spin.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyKin {
    /// Displacements `[x, y, z, roll, pitch, yaw]` in the station frame (m, rad).
    pub q: [f64; 6],
    /// Their rates.
    pub v: [f64; 6],
    /// Spin rate about the body y axis (rad/s), 0 without spin.
    pub spin: f64,
    /// Height of the centre of mass above the reference plane (m).
    pub height: f64,
    /// Path frame at the station.
    pub frame: StationFrame,
}

/// Generalised loads on one body: forces (N) and moments about the centre of mass (N m) along
/// the six directions of its station frame, and the moment about the spin axis.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyLoads {
    /// `[Fx, Fy, Fz, Mx, My, Mz]`.
    pub f: [f64; 6],
    /// Moment about the spin axis (N m).
    pub spin: f64,
}

/// Pose of the station frame of body `j` seen from that of body `i`, and its rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelFrame {
    /// Longitudinal offset (m).
    pub dx: f64,
    /// Lateral offset (m).
    pub dy: f64,
    /// Relative heading (rad).
    pub dtheta: f64,
    /// Relative bank (rad).
    pub dbank: f64,
    /// Rate of `dy` (m/s).
    pub dy_dot: f64,
    /// Rate of `dtheta` (rad/s).
    pub dtheta_dot: f64,
    /// Rate of `dbank` (rad/s).
    pub dbank_dot: f64,
    cth: f64,
    sth: f64,
    cb: f64,
    sb: f64,
}

impl RelFrame {
    /// Rotate a vector given in frame j into frame i (`Rz(dtheta) Rx(dbank) v`).
    #[inline]
    pub fn rotate(&self, v: Vector3<f64>) -> Vector3<f64> {
        let y = self.cb * v.y - self.sb * v.z;
        let z = self.sb * v.y + self.cb * v.z;
        Vector3::new(
            self.cth * v.x - self.sth * y,
            self.sth * v.x + self.cth * y,
            z,
        )
    }
    /// Rate of the rotated components of a fixed vector `p` (given in frame j) in frame i:
    /// `d/dt [Rz Rx] p = dtheta_dot ez x (Rz Rx p) + Rz (dbank_dot ex x (Rx p))`; `pr` must be
    /// `self.rotate(p)`. Linear in `p`.
    #[inline]
    pub fn rotation_rate(&self, p: Vector3<f64>, pr: Vector3<f64>) -> Vector3<f64> {
        let ex_rx_p = {
            let rxp_y = self.cb * p.y - self.sb * p.z;
            let rxp_z = self.sb * p.y + self.cb * p.z;
            Vector3::new(0.0, -rxp_z, rxp_y) * self.dbank_dot
        };
        let rz_ex = Vector3::new(
            self.cth * ex_rx_p.x - self.sth * ex_rx_p.y,
            self.sth * ex_rx_p.x + self.cth * ex_rx_p.y,
            ex_rx_p.z,
        );
        Vector3::new(-pr.y, pr.x, 0.0) * self.dtheta_dot + rz_ex
    }
    /// Rotate a vector given in frame i into frame j (inverse of [`RelFrame::rotate`]).
    #[inline]
    pub fn rotate_back(&self, v: Vector3<f64>) -> Vector3<f64> {
        let x = self.cth * v.x + self.sth * v.y;
        let y = -self.sth * v.x + self.cth * v.y;
        Vector3::new(x, self.cb * y + self.sb * v.z, -self.sb * y + self.cb * v.z)
    }
}

/// Everything an element can read during evaluation.
#[derive(Debug, Clone, Copy)]
pub struct EvalCtx<'a> {
    /// Time (s).
    pub t: f64,
    /// Arc length of the reference station (m).
    pub s: f64,
    /// Speed along the path (m/s).
    pub speed: f64,
    /// Its rate (m/s^2).
    pub accel: f64,
    /// Gravitational acceleration (m/s^2).
    pub gravity: f64,
    /// Motion of every body.
    pub bodies: &'a [BodyKin],
}

impl EvalCtx<'_> {
    /// Pose of body `j`'s station frame in body `i`'s, under the small-relative-heading
    /// approximation of [`crate::Path::relative_pose`]; the relative bank is a rotation about
    /// the forward axis (its axis offset moves points only vertically, to first order).
    #[inline]
    pub fn rel(&self, i: usize, j: usize) -> RelFrame {
        let fi = &self.bodies[i].frame;
        let fj = &self.bodies[j].frame;
        let dx = fj.s - fi.s;
        let dtheta = fj.theta - fi.theta;
        let dbank = fj.bank - fi.bank;
        // cos/sin of differences from the cached per-station values
        let cth = fj.cos_theta * fi.cos_theta + fj.sin_theta * fi.sin_theta;
        let sth = fj.sin_theta * fi.cos_theta - fj.cos_theta * fi.sin_theta;
        let cb = fj.cos_bank * fi.cos_bank + fj.sin_bank * fi.sin_bank;
        let sb = fj.sin_bank * fi.cos_bank - fj.cos_bank * fi.sin_bank;
        RelFrame {
            dx,
            dy: fj.theta_int - fi.theta_int - fi.theta * dx,
            dtheta,
            dbank,
            dy_dot: self.speed * (dtheta - fi.kappa * dx),
            dtheta_dot: self.speed * (fj.kappa - fi.kappa),
            dbank_dot: self.speed * (fj.bank_ds - fi.bank_ds),
            cth,
            sth,
            cb,
            sb,
        }
    }

    /// Position and velocity of a marker in its own body's station frame (linearised rotation).
    #[inline]
    pub fn marker_local(&self, m: &Marker) -> (Vector3<f64>, Vector3<f64>) {
        let b = &self.bodies[m.body];
        let r = Vector3::new(m.pos[0], m.pos[1], m.pos[2]);
        let w = Vector3::new(b.q[3], b.q[4], b.q[5]);
        let wd = Vector3::new(b.v[3], b.v[4], b.v[5]);
        let p = Vector3::new(b.q[0], b.q[1], b.q[2] + b.height) + r + w.cross(&r);
        let v = Vector3::new(b.v[0], b.v[1], b.v[2]) + wd.cross(&r);
        (p, v)
    }

    /// Position and velocity (rate of its components) of a marker expressed in the station
    /// frame of body `frame`.
    #[inline]
    pub fn marker_in(&self, m: &Marker, frame: usize) -> (Vector3<f64>, Vector3<f64>) {
        if m.body == frame {
            return self.marker_local(m);
        }
        self.marker_in_rel(m, &self.rel(frame, m.body))
    }

    /// [`EvalCtx::marker_in`] for a marker on another body than `frame`, with
    /// `rf = self.rel(frame, m.body)` already formed (an element applying a force at the
    /// same marker reuses it in [`apply_force_rel`]).
    #[inline]
    pub fn marker_in_rel(&self, m: &Marker, rf: &RelFrame) -> (Vector3<f64>, Vector3<f64>) {
        let (p, v) = self.marker_local(m);
        let pr = rf.rotate(p);
        let pos = Vector3::new(rf.dx, rf.dy, 0.0) + pr;
        let vel = Vector3::new(0.0, rf.dy_dot, 0.0) + rf.rotation_rate(p, pr) + rf.rotate(v);
        (pos, vel)
    }

    /// Partial derivatives of [`EvalCtx::marker_in`] with respect to direction `d` of the
    /// marker's body: `(d pos / d q_d, d vel / d q_d, d vel / d v_d)`. Exact for the linearised
    /// kinematics (the marker's position and velocity are affine in the body's motion); the
    /// middle term is non-zero only when the two stations' frames turn relative to each other.
    #[inline]
    pub fn marker_in_partials(
        &self,
        m: &Marker,
        frame: usize,
        d: Dir,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let i = d.index();
        let mut g = Vector3::zeros();
        if i < 3 {
            g[i] = 1.0;
        } else {
            // d (w x r) / d w_k = e_k x r
            let mut e = Vector3::zeros();
            e[i - 3] = 1.0;
            let r = Vector3::new(m.pos[0], m.pos[1], m.pos[2]);
            g = e.cross(&r);
        }
        if m.body == frame {
            return (g, Vector3::zeros(), g);
        }
        let rf = self.rel(frame, m.body);
        let gr = rf.rotate(g);
        (gr, rf.rotation_rate(g, gr), gr)
    }

    /// Rotation of body `i` (roll, pitch, yaw) expressed in the station frame of body `frame`
    /// (adds the relative bank and heading between the stations), and its rate.
    #[inline]
    pub fn rotation_in(&self, i: usize, frame: usize) -> (Vector3<f64>, Vector3<f64>) {
        let b = &self.bodies[i];
        let mut w = Vector3::new(b.q[3], b.q[4], b.q[5]);
        let mut wd = Vector3::new(b.v[3], b.v[4], b.v[5]);
        if i != frame {
            let rf = self.rel(frame, i);
            w += Vector3::new(rf.dbank, 0.0, rf.dtheta);
            wd += Vector3::new(rf.dbank_dot, 0.0, rf.dtheta_dot);
        }
        (w, wd)
    }
}

/// Apply a force `f` (expressed in the station frame of body `frame`) at marker `m`: adds the
/// force and its moment about the centre of mass (undeformed lever arm) to the marker's body.
#[inline]
pub fn apply_force(
    loads: &mut [BodyLoads],
    ctx: &EvalCtx<'_>,
    m: &Marker,
    frame: usize,
    f: Vector3<f64>,
) {
    let rf = (m.body != frame).then(|| ctx.rel(frame, m.body));
    apply_force_rel(loads, m, rf.as_ref(), f);
}

/// [`apply_force`] with the relative frame `rf = ctx.rel(frame, m.body)` already formed, or
/// `None` when the marker's body is `frame`.
#[inline]
pub fn apply_force_rel(
    loads: &mut [BodyLoads],
    m: &Marker,
    rf: Option<&RelFrame>,
    f: Vector3<f64>,
) {
    let fl = match rf {
        None => f,
        Some(rf) => rf.rotate_back(f),
    };
    let r = Vector3::new(m.pos[0], m.pos[1], m.pos[2]);
    let mo = r.cross(&fl);
    let l = &mut loads[m.body].f;
    l[0] += fl.x;
    l[1] += fl.y;
    l[2] += fl.z;
    l[3] += mo.x;
    l[4] += mo.y;
    l[5] += mo.z;
}

/// Displacement and rate along `axis` of body `to` relative to body `from`, in `from`'s
/// station frame: for a rotation the relative angle, for a translation that of the centres
/// of mass; exact in the frames' relative heading and bank (the stations' turning included).
pub fn relative_along(ctx: &EvalCtx<'_>, from: usize, to: usize, axis: Dir) -> (f64, f64) {
    if axis.is_rotation() {
        let i = axis.index() - 3;
        let (qa, wa) = ctx.rotation_in(from, from);
        let (qb, wb) = ctx.rotation_in(to, from);
        (qb[i] - qa[i], wb[i] - wa[i])
    } else {
        let i = axis.index();
        let at = |body| Marker {
            body,
            pos: [0.0; 3],
        };
        let (pa, va) = ctx.marker_in(&at(from), from);
        let (pb, vb) = ctx.marker_in(&at(to), from);
        (pb[i] - pa[i], vb[i] - va[i])
    }
}

/// Apply `-value` along `axis` (a moment for a rotation, a force at the centre of mass for a
/// translation, in `from`'s station frame) to body `to`, and its reaction `+value` to `from`:
/// the load of an element whose value opposes [`relative_along`].
pub fn apply_along(
    loads: &mut [BodyLoads],
    ctx: &EvalCtx<'_>,
    from: usize,
    to: usize,
    axis: Dir,
    value: f64,
) {
    let mut v = Vector3::zeros();
    if axis.is_rotation() {
        v[axis.index() - 3] = -value;
        apply_moment(loads, ctx, to, from, v);
        apply_moment(loads, ctx, from, from, -v);
    } else {
        v[axis.index()] = -value;
        let at = |body| Marker {
            body,
            pos: [0.0; 3],
        };
        apply_force(loads, ctx, &at(to), from, v);
        apply_force(loads, ctx, &at(from), from, -v);
    }
}

/// Apply a moment `mo` (expressed in the station frame of body `frame`) to body `body`.
#[inline]
pub fn apply_moment(
    loads: &mut [BodyLoads],
    ctx: &EvalCtx<'_>,
    body: usize,
    frame: usize,
    mo: Vector3<f64>,
) {
    let ml = if body == frame {
        mo
    } else {
        ctx.rel(frame, body).rotate_back(mo)
    };
    let l = &mut loads[body].f;
    l[3] += ml.x;
    l[4] += ml.y;
    l[5] += ml.z;
}

/// The motion quantity a load partial derivative is taken with respect to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrt {
    /// The displacement `BodyKin::q[dir]`.
    Position,
    /// The rate `BodyKin::v[dir]`.
    Velocity,
}

/// One entry of a force element's load Jacobian:
/// `d loads[load_body].f[load_dir] / d bodies[wrt_body].{q|v}[wrt_dir] = value`.
/// Entries for the same pair may repeat; they are summed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadPartial {
    /// Body receiving the load.
    pub load_body: usize,
    /// Load direction on it.
    pub load_dir: Dir,
    /// Body whose motion the load depends on.
    pub wrt_body: usize,
    /// Direction of that motion.
    pub wrt_dir: Dir,
    /// Displacement or rate.
    pub wrt: Wrt,
    /// Partial derivative (load units per m, rad, m/s or rad/s).
    pub value: f64,
}

/// Partial-derivative counterpart of [`apply_force`]: for a change `df` of the force (frame of
/// body `frame`) applied at marker `m` per unit change of `(wrt_body, wrt_dir, wrt)`, append the
/// resulting load partials (force and moment about the centre of mass, undeformed lever arm).
/// Exactly-zero entries are left out.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn force_partials(
    out: &mut Vec<LoadPartial>,
    ctx: &EvalCtx<'_>,
    m: &Marker,
    frame: usize,
    df: Vector3<f64>,
    wrt_body: usize,
    wrt_dir: Dir,
    wrt: Wrt,
) {
    let fl = if m.body == frame {
        df
    } else {
        ctx.rel(frame, m.body).rotate_back(df)
    };
    let r = Vector3::new(m.pos[0], m.pos[1], m.pos[2]);
    let mo = r.cross(&fl);
    let vals = [fl.x, fl.y, fl.z, mo.x, mo.y, mo.z];
    push_partials(out, m.body, &vals, wrt_body, wrt_dir, wrt);
}

/// Partial-derivative counterpart of [`apply_moment`] (see [`force_partials`]).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn moment_partials(
    out: &mut Vec<LoadPartial>,
    ctx: &EvalCtx<'_>,
    body: usize,
    frame: usize,
    dm: Vector3<f64>,
    wrt_body: usize,
    wrt_dir: Dir,
    wrt: Wrt,
) {
    let ml = if body == frame {
        dm
    } else {
        ctx.rel(frame, body).rotate_back(dm)
    };
    let vals = [0.0, 0.0, 0.0, ml.x, ml.y, ml.z];
    push_partials(out, body, &vals, wrt_body, wrt_dir, wrt);
}

#[inline]
fn push_partials(
    out: &mut Vec<LoadPartial>,
    load_body: usize,
    vals: &[f64; 6],
    wrt_body: usize,
    wrt_dir: Dir,
    wrt: Wrt,
) {
    for (k, &value) in vals.iter().enumerate() {
        if value != 0.0 {
            out.push(LoadPartial {
                load_body,
                load_dir: Dir::ALL[k],
                wrt_body,
                wrt_dir,
                wrt,
                value,
            });
        }
    }
}

/// Description of a switching function of an element's current mode.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementSwitch {
    /// Name, unique within the element (the model prefixes the element name).
    pub name: String,
    /// Crossing direction that fires.
    pub direction: Direction,
    /// The element's own code for what the switch guards, reported with every event it fires
    /// ([`dycurv_hybrid::SwitchOwner::tag`]) so that a caller knows what happened without
    /// parsing the name; 0 where the element defines none.
    pub tag: u32,
}

/// A force element: produces loads from the motion; may have discrete modes whose switching
/// functions expose its kinks (friction saturation, bump-stop contact).
pub trait ForceElement: Send + Sync {
    /// Element name (unique in the model).
    fn name(&self) -> &str;
    /// Add this element's loads. `mode` is the element's current discrete mode.
    fn eval(&self, ctx: &EvalCtx<'_>, mode: u32, loads: &mut [BodyLoads]) -> Result<(), EvalError>;
    /// Initial mode for the given motion.
    fn initial_mode(&self, _ctx: &EvalCtx<'_>) -> u32 {
        0
    }
    /// Switching functions of `mode`.
    fn switches(&self, _mode: u32) -> Vec<ElementSwitch> {
        Vec::new()
    }
    /// Values of the switching functions of `mode` (positive while the mode is valid).
    fn switch_values(&self, _ctx: &EvalCtx<'_>, _mode: u32, _out: &mut [f64]) {}
    /// Mode after switching function `fired` of `mode` crossed.
    fn next_mode(&self, mode: u32, _fired: usize) -> u32 {
        mode
    }
    /// Label of a mode for reports.
    fn mode_name(&self, _mode: u32) -> String {
        String::new()
    }
    /// Names (with units) of output channels.
    fn outputs(&self) -> Vec<OutputChannel> {
        Vec::new()
    }
    /// Values of the output channels.
    fn output_values(&self, _ctx: &EvalCtx<'_>, _mode: u32, _out: &mut [f64]) {}
    /// Linear stiffness of the element, if it is linear in the coordinates; used only by
    /// structure checks. `None` by default.
    fn is_linear(&self) -> bool {
        false
    }
    /// Analytic partial derivatives of the loads [`ForceElement::eval`] adds, with respect to
    /// the displacements and rates (`BodyKin::q`, `BodyKin::v`) of body directions, at the
    /// motion in `ctx` and in `mode`. Returns `false` (the default) when not provided; then
    /// nothing may be appended.
    ///
    /// When it returns `true`, the appended entries must be the *complete* derivative of the
    /// element's loads: the loads may depend on the state only through `BodyKin::q` and
    /// `BodyKin::v` (not on spin rates), and must not load the spin (`BodyLoads::spin`), since
    /// a Jacobian that uses the partials leaves the element out of its difference quotients.
    /// Entries may be appended in any order and repeat (they are summed); `out` is not cleared.
    fn load_partials(&self, _ctx: &EvalCtx<'_>, _mode: u32, _out: &mut Vec<LoadPartial>) -> bool {
        false
    }
}

/// Physical quantity of an output channel (used for unit conversion when printing).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Dimensionless.
    Ratio,
    /// Length (m).
    Length,
    /// Angle (rad).
    Angle,
    /// Force (N).
    Force,
    /// Moment (N m).
    Moment,
    /// Speed (m/s).
    Speed,
    /// Angular rate (rad/s).
    AngularRate,
    /// Reciprocal length (1/m): a curvature, a spin creepage.
    PerLength,
    /// Work per unit distance (N).
    WorkPerDistance,
    /// Power (W).
    Power,
    /// A discrete label encoded as a number.
    Code,
}

/// A named output channel.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputChannel {
    /// Name, unique within the element.
    pub name: String,
    /// Quantity, for units.
    pub quantity: Quantity,
}

impl OutputChannel {
    /// Convenience constructor.
    pub fn new(name: impl Into<String>, quantity: Quantity) -> Self {
        OutputChannel {
            name: name.into(),
            quantity,
        }
    }
}

/// How a constraint element's algebraic unknowns are handled in this evaluation.
pub enum Algebraic<'a> {
    /// ODE form: solve for them inside the evaluation and write the solution. On entry the
    /// slice holds whatever the caller's buffer held, usually the solution of the previous
    /// evaluation: an element may use it as a starting guess for its iteration, but must
    /// reach the same solution (to its convergence tolerance) from any content, garbage
    /// included.
    Solve(&'a mut [f64]),
    /// DAE form: they are given; write the residuals of their equations.
    Given {
        /// The unknowns.
        values: &'a [f64],
        /// Residuals of their defining equations.
        residual: &'a mut [f64],
    },
}

/// Structure of a constraint element, reported once at build time.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintLayout {
    /// Directions this element prescribes: `(body index, direction)`.
    pub prescribes: Vec<(usize, Dir)>,
    /// Names of the element's own first-order states (e.g. massless rail displacements).
    pub states: Vec<String>,
    /// Names of its algebraic unknowns (e.g. contact normal forces).
    pub algebraic: Vec<String>,
    /// Typical magnitude of each algebraic unknown (for tolerances and scaling).
    pub algebraic_scale: Vec<f64>,
    /// Typical magnitude of each own state.
    pub state_scale: Vec<f64>,
}

/// A constraint element: prescribes some directions of bodies as functions of the state, owns
/// first-order states and algebraic unknowns, and produces reaction loads (wheel/rail contact on
/// flexible rails is one).
pub trait ConstraintElement: Send + Sync {
    /// Element name.
    fn name(&self) -> &str;
    /// Structure (fixed for the model's lifetime).
    fn layout(&self) -> ConstraintLayout;
    /// Write the position and rate of each prescribed direction (in `layout().prescribes`
    /// order) given the motion of the free directions and the element's own states.
    fn kinematics(
        &self,
        ctx: &EvalCtx<'_>,
        mode: u32,
        own: &[f64],
        out_q: &mut [f64],
        out_v: &mut [f64],
    ) -> Result<(), EvalError>;
    /// Reaction loads and own-state derivatives. `loads` already holds every other load,
    /// including those on the prescribed directions. `switches`, when given, receives the
    /// current mode's switching-function values; `outputs` the output channels.
    #[allow(clippy::too_many_arguments)]
    fn reactions(
        &self,
        ctx: &EvalCtx<'_>,
        mode: u32,
        own: &[f64],
        alg: Algebraic<'_>,
        loads: &mut [BodyLoads],
        own_deriv: &mut [f64],
        switches: Option<&mut [f64]>,
        outputs: Option<&mut [f64]>,
    ) -> Result<(), EvalError>;
    /// Initial mode for a state.
    fn initial_mode(&self, _ctx: &EvalCtx<'_>, _own: &[f64]) -> u32 {
        0
    }
    /// The element's own states for a start at rest and relaxed at the motion in `ctx` (a
    /// friction slider where the two bodies are, so that it starts unloaded), written into
    /// `own`; the default leaves them as given (zero for a massless rail at its place).
    fn relaxed_state(&self, _ctx: &EvalCtx<'_>, _own: &mut [f64]) {}
    /// Switching functions of `mode`.
    fn switches(&self, _mode: u32) -> Vec<ElementSwitch> {
        Vec::new()
    }
    /// Apply the transition after switching functions `fired` (indices into
    /// `switches(mode)`) crossed: update `mode` and possibly project the element's own states
    /// (`own`, e.g. put a flanging rail on the constraint). Body coordinates are read from `ctx`.
    fn transition(
        &self,
        _ctx: &EvalCtx<'_>,
        _mode: &mut u32,
        _fired: &[usize],
        _own: &mut [f64],
    ) -> Result<Transition, EvalError> {
        Ok(Transition {
            mode_changed: false,
            state_changed: false,
            note: None,
        })
    }
    /// Mode label.
    fn mode_name(&self, _mode: u32) -> String {
        String::new()
    }
    /// Fixed-step class of the mode (see `HybridModel::mode_class`).
    fn mode_class(&self, _mode: u32) -> usize {
        0
    }
    /// Output channels.
    fn outputs(&self) -> Vec<OutputChannel> {
        Vec::new()
    }
}
