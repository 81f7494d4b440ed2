//! The elastic wheel/rail contact element of one wheelset.
//!
//! The wheelset's height and roll are free coordinates (the body must free `Z` and `Roll`
//! besides `Y`, `Yaw` and its spin). Each patch region of each wheel (tread, and flange for a
//! two-point profile pair) has its own gap from the undeformed geometry
//! ([`ElasticGeometry`]); its normal approach is `d = -gap cos(g)` with `g` the patch's
//! contact angle to the track plane (named approximation: the vertical interpenetration of the
//! undeformed profiles projected on the contact normal, valid while the approach is small
//! against the profiles' radii), and its normal force is Hertz's law with Hunt and Crossley's
//! damping ([`hunt_crossley`]). Two-point contact therefore emerges from the geometry; contact
//! onset and loss at each patch are switching functions (the approach), so a wheel that
//! unloads lifts off, flies and lands as located events.
//!
//! The element owns the rails' states: each rail's lateral displacement, a massless
//! spring-damper as in the rigid contact (report ), and optionally its vertical
//! displacement under the wheel, either a massless spring-damper or a rail mass on a
//! foundation ([`RailVertical`]), in series with the contact.
//!
//! Named approximations besides those of the geometry: the rails' lateral velocity is neglected
//! in the approach rate and in the creepages (report A.7, as in the rigid contact), and so is a
//! massless vertical rail's velocity in the approach rate (a rail mass's is kept); a rail
//! mass is measured from its rest under its own weight; creep forces and contact work are the
//! rigid contact's, at the elastic normal force (creep coefficients scaled with the load by the
//! file's law).

use super::geometry::{ElasticGeometry, TabulatedPatch};
use super::hertz::{hunt_crossley, HertzLaw, PatchStiffness};
use super::modes::{
    pack, patch_states, slot, slot_side, wheel_code, GuardKind, PatchGuard, PatchState, SLOTS,
};
use crate::creep::{
    contact_work, ContactEllipse, ContactFrame, CreepCoefficients, CreepForces, CreepLaw,
    Creepages, LoadedPatch, PatchProperties,
};
use crate::wheel_rail_contact::{
    contact_outputs, patch_frame_force, rail_rest, GeometryLookupError, Side, WheelRailParams,
    WheelsetMotion, WHEEL_OUTPUTS,
};
use dycurv_hybrid::{Direction, EvalError, Transition};
use dycurv_multibody::{
    Algebraic, BodyLoads, ConstraintElement, ConstraintLayout, ElementSwitch, EvalCtx,
    OutputChannel, Quantity,
};
use nalgebra::Vector3;
use std::sync::Arc;

/// Vertical flexibility of each rail under its wheel, in series with the contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailVertical {
    /// Stiffness of the track foundation per rail (N/m, > 0).
    pub stiffness: f64,
    /// Its damping (N s/m, >= 0; > 0 for a massless rail).
    pub damping: f64,
    /// Moving rail mass per wheel (kg); 0 for a massless rail (then a first-order state).
    pub mass: f64,
}

/// Parameters of one wheelset's elastic contact.
#[derive(Clone)]
pub struct ElasticParams {
    /// What the elastic contact shares with the rigid one: creep law, patches, friction,
    /// lateral rails, drive torque, load scale, gauge irregularity (its rigid geometry is not
    /// used by this element).
    pub base: WheelRailParams,
    /// The undeformed gap geometry.
    pub geometry: Arc<dyn ElasticGeometry>,
    /// Hertz's law of every patch.
    pub hertz: HertzLaw,
    /// Factor on every patch's Hertz constant (1 for the physical contact; raised to
    /// approach the rigid contact).
    pub stiffness_scale: f64,
    /// Hunt and Crossley's damping coefficient `alpha` (s/m, >= 0).
    pub damping: f64,
    /// Vertical rail flexibility, if any (else the rails are vertically rigid).
    pub rail_vertical: Option<RailVertical>,
}

/// Gap scale (m) of the switching functions (they read in tenths of a millimetre).
const GAP_SCALE: f64 = 1e-4;

/// The elastic wheel/rail contact element of one wheelset.
pub struct ElasticWheelRail {
    name: String,
    body: usize,
    p: ElasticParams,
    tread: LoadedPatch,
    flange: LoadedPatch,
}

/// Everything about one patch slot at one evaluation.
#[derive(Debug, Clone, Copy)]
struct Slot {
    exists: bool,
    side: Side,
    gap: f64,
    approach: f64,
    approach_rate: f64,
    frame: ContactFrame,
    rho: Vector3<f64>,
    xi: Creepages,
    stiffness: Option<PatchStiffness>,
    normal: f64,
    creep: CreepForces,
    force: Vector3<f64>,
}

const SLOT_NONE: Slot = Slot {
    exists: false,
    side: Side::Left,
    gap: f64::INFINITY,
    approach: 0.0,
    approach_rate: 0.0,
    frame: ContactFrame {
        longitudinal: Vector3::new(1.0, 0.0, 0.0),
        lateral: Vector3::new(0.0, 1.0, 0.0),
        normal: Vector3::new(0.0, 0.0, 1.0),
    },
    rho: Vector3::new(0.0, 0.0, 0.0),
    xi: Creepages {
        xi_x: 0.0,
        xi_y: 0.0,
        xi_sp: 0.0,
    },
    stiffness: None,
    normal: 0.0,
    creep: CreepForces {
        fx: 0.0,
        fy: 0.0,
        mz: 0.0,
    },
    force: Vector3::new(0.0, 0.0, 0.0),
};

/// Creep forces of a patch whose contact table gives its Kalker coefficients (DYTSI's linear
/// Kalker, [`super::rsgeo_gap`]): at normal force `n` the ellipse is `(a, b)` of `st`, and
/// `f33 = G a b C11`, `f11 = G a b C22`, `f12 = G (a b)^{3/2} C23`, `f22 = 0`, under the file's
/// creep law and friction (`law`); the spin moment is dropped unless the table keeps it.
fn tabulated_creep(
    t: &TabulatedPatch,
    st: &PatchStiffness,
    law: &LoadedPatch,
    xi: &Creepages,
    n: f64,
) -> CreepForces {
    let Some((a, b)) = st.semi_axes(n) else {
        return CreepForces::ZERO;
    };
    let gab = t.shear_modulus * a * b;
    let (c11, c22, c23) = t.kalker;
    let props = PatchProperties {
        coefficients: CreepCoefficients {
            f11: gab * c22,
            f12: gab * (a * b).sqrt() * c23,
            f22: 0.0,
            f33: gab * c11,
        },
        ellipse: Some(ContactEllipse { a, b }),
    };
    let mut f = law.law().forces(xi, n, law.mu(), &props);
    if !t.spin_moment {
        f.mz = 0.0;
    }
    f
}

/// Output channels of the elastic contact beyond the rigid contact's (per wheel).
const ELASTIC_OUTPUTS: [(&str, Quantity); 7] = [
    ("penetration_tread", Quantity::Length),
    ("penetration_flange", Quantity::Length),
    ("gap", Quantity::Length),
    ("semi_axis_a_tread", Quantity::Length),
    ("semi_axis_b_tread", Quantity::Length),
    ("semi_axis_a_flange", Quantity::Length),
    ("semi_axis_b_flange", Quantity::Length),
];

impl ElasticWheelRail {
    /// An elastic contact named `name` for the wheelset body with index `body`.
    pub fn new(name: impl Into<String>, body: usize, params: ElasticParams) -> Self {
        let b = &params.base;
        ElasticWheelRail {
            name: name.into(),
            body,
            tread: LoadedPatch::new(b.tread_patch, b.creep, b.mu_tread),
            flange: LoadedPatch::new(b.flange_patch, b.creep, b.mu_flange),
            p: params,
        }
    }

    /// Index of the first vertical rail state.
    const VERTICAL: usize = 2;

    /// Number of states per rail of the vertical flexibility.
    fn vertical_states(&self) -> usize {
        match self.p.rail_vertical {
            None => 0,
            Some(r) if r.mass > 0.0 => 2,
            Some(_) => 1,
        }
    }

    /// Vertical displacement and velocity of `side`'s rail (velocity 0 for a massless rail:
    /// neglected, see the module docs).
    fn rail_z(&self, own: &[f64], side: Side) -> (f64, f64) {
        let i = usize::from(side == Side::Right);
        match self.vertical_states() {
            0 => (0.0, 0.0),
            1 => (own[Self::VERTICAL + i], 0.0),
            _ => (own[Self::VERTICAL + 2 * i], own[Self::VERTICAL + 2 * i + 1]),
        }
    }

    /// Rest positions of the rails' lateral springs and their rates (as the rigid contact's).
    fn rail_rest(&self, ctx: &EvalCtx<'_>) -> ([f64; 2], [f64; 2]) {
        rail_rest(self.p.base.gauge.as_deref(), ctx, self.body)
    }

    fn lookup_err(&self, e: GeometryLookupError) -> EvalError {
        EvalError::Recoverable(format!("{}: contact geometry: {}", self.name, e.0))
    }

    /// The four slots' geometry and approach, and the forces of the patches in contact in
    /// `mode`.
    fn slots(&self, ctx: &EvalCtx<'_>, mode: u32, own: &[f64]) -> Result<[Slot; SLOTS], EvalError> {
        let b = &ctx.bodies[self.body];
        let motion = WheelsetMotion::new(ctx, self.body, &self.name)?;
        let phi = b.q[3];
        let states = patch_states(mode);
        let regions = self.p.geometry.regions();
        let mut out = [SLOT_NONE; SLOTS];
        for side in Side::BOTH {
            let i = usize::from(side == Side::Right);
            let e = b.q[1] - own[i];
            let (zr, vzr) = self.rail_z(own, side);
            let s = if side == Side::Left { 1.0 } else { -1.0 };
            for region in 0..regions.min(2) {
                let k = slot(side, region);
                let g = self
                    .p
                    .geometry
                    .gap_point(side, region, e, phi)
                    .map_err(|e| self.lookup_err(e))?;
                let gap = g.gap + b.q[2] - zr;
                let gap_rate = g.dgap_de * b.v[1] + g.dgap_dphi * b.v[3] + b.v[2] - vzr;
                let cg = (g.delta + s * phi).cos();
                let (frame, rho, xi) = motion.patch(side, g.delta, g.y, g.z);
                let mut sl = Slot {
                    exists: true,
                    side,
                    gap,
                    approach: -gap * cg,
                    approach_rate: -gap_rate * cg,
                    frame,
                    rho,
                    xi,
                    ..SLOT_NONE
                };
                if states[k] == PatchState::Contact {
                    let st = match (self.p.hertz, &g.tabulated) {
                        (HertzLaw::Tabulated, Some(t)) => {
                            Ok(PatchStiffness::tabulated(t, self.p.stiffness_scale))
                        }
                        (law, _) => {
                            law.stiffness(g.r, g.delta, g.curvatures, self.p.stiffness_scale)
                        }
                    }
                    .map_err(|m| {
                        EvalError::Fatal(format!(
                            "{}: {} {} patch: {m}",
                            self.name,
                            side.name(),
                            if region == 0 { "tread" } else { "flange" }
                        ))
                    })?;
                    sl.stiffness = Some(st);
                    sl.normal =
                        hunt_crossley(st.constant, self.p.damping, sl.approach, sl.approach_rate);
                    let law = if region == 0 {
                        &self.tread
                    } else {
                        &self.flange
                    };
                    sl.creep = match &g.tabulated {
                        Some(t) => tabulated_creep(t, &st, law, &sl.xi, sl.normal),
                        None => law.forces(&sl.xi, sl.normal),
                    };
                    sl.force = patch_frame_force(&sl.frame, sl.normal, &sl.creep);
                }
                out[k] = sl;
            }
        }
        Ok(out)
    }

    /// The guards of `mode`, at most two per patch, without allocating.
    fn guards(&self, mode: u32) -> ([PatchGuard; 2 * SLOTS], usize) {
        let states = patch_states(mode);
        let regions = self.p.geometry.regions().min(2);
        let mut g = [PatchGuard {
            side: Side::Left,
            region: 0,
            kind: GuardKind::Touch,
        }; 2 * SLOTS];
        let mut n = 0;
        for (k, st) in states.iter().enumerate() {
            let (side, region) = slot_side(k);
            if region >= regions {
                continue;
            }
            let mut push = |kind| {
                g[n] = PatchGuard { side, region, kind };
                n += 1;
            };
            match st {
                PatchState::Free => push(GuardKind::Touch),
                PatchState::Contact => {
                    push(GuardKind::Release);
                    if self.p.damping > 0.0 {
                        push(GuardKind::Pull);
                    }
                }
                PatchState::Separating => {
                    push(GuardKind::Clear);
                    push(GuardKind::Push);
                }
            }
        }
        (g, n)
    }

    /// Value of guard `g` (positive while its mode holds).
    fn guard_value(&self, g: &PatchGuard, s: &Slot) -> f64 {
        let pull = 1.0 + self.p.damping * s.approach_rate;
        match g.kind {
            GuardKind::Touch => s.gap / GAP_SCALE,
            GuardKind::Release | GuardKind::Clear => s.approach / GAP_SCALE,
            GuardKind::Pull => pull,
            GuardKind::Push => -pull,
        }
    }
}

impl ConstraintElement for ElasticWheelRail {
    fn name(&self) -> &str {
        &self.name
    }

    fn layout(&self) -> ConstraintLayout {
        let mut states = vec!["rail_left.y".to_string(), "rail_right.y".to_string()];
        let mut scale = vec![1e-4; 2];
        match self.vertical_states() {
            1 => {
                states.extend(["rail_left.z".into(), "rail_right.z".into()]);
                scale.extend([1e-4; 2]);
            }
            2 => {
                for s in ["left", "right"] {
                    states.extend([format!("rail_{s}.z"), format!("rail_{s}.vz")]);
                    scale.extend([1e-4, 1e-2]);
                }
            }
            _ => {}
        }
        ConstraintLayout {
            prescribes: Vec::new(),
            states,
            algebraic: Vec::new(),
            algebraic_scale: Vec::new(),
            state_scale: scale,
        }
    }

    fn kinematics(
        &self,
        _ctx: &EvalCtx<'_>,
        _mode: u32,
        _own: &[f64],
        _out_q: &mut [f64],
        _out_v: &mut [f64],
    ) -> Result<(), EvalError> {
        Ok(())
    }

    fn reactions(
        &self,
        ctx: &EvalCtx<'_>,
        mode: u32,
        own: &[f64],
        _alg: Algebraic<'_>,
        loads: &mut [BodyLoads],
        own_deriv: &mut [f64],
        switches: Option<&mut [f64]>,
        outputs: Option<&mut [f64]>,
    ) -> Result<(), EvalError> {
        let slots = self.slots(ctx, mode, own)?;
        let b = &ctx.bodies[self.body];
        let axle = Vector3::new(-b.q[5], 1.0, b.q[3]);
        let mut f = Vector3::zeros();
        let mut m = Vector3::zeros();
        let mut my = self.p.base.drive_torque;
        let mut rail = [Vector3::zeros(); 2];
        for s in slots.iter().filter(|s| s.exists && s.normal != 0.0) {
            let mk = s.rho.cross(&s.force) + s.frame.normal * s.creep.mz;
            f += s.force;
            m += mk;
            my += mk.dot(&axle);
            rail[usize::from(s.side == Side::Right)] -= s.force;
        }
        let l = &mut loads[self.body];
        l.f[1] += f.y;
        l.f[2] += f.z;
        l.f[3] += m.x;
        l.f[5] += m.z;
        l.spin += my;
        // rails: lateral massless spring-dampers, vertical flexibility if declared
        let (y0, v0) = self.rail_rest(ctx);
        let (kr, cr) = (self.p.base.rail_stiffness, self.p.base.rail_damping);
        for i in 0..2 {
            own_deriv[i] = v0[i] + (rail[i].y - kr * (own[i] - y0[i])) / cr;
        }
        if let Some(rv) = self.p.rail_vertical {
            for i in 0..2 {
                if rv.mass > 0.0 {
                    let (z, vz) = (own[Self::VERTICAL + 2 * i], own[Self::VERTICAL + 2 * i + 1]);
                    own_deriv[Self::VERTICAL + 2 * i] = vz;
                    own_deriv[Self::VERTICAL + 2 * i + 1] =
                        (rail[i].z - rv.stiffness * z - rv.damping * vz) / rv.mass;
                } else {
                    let z = own[Self::VERTICAL + i];
                    own_deriv[Self::VERTICAL + i] = (rail[i].z - rv.stiffness * z) / rv.damping;
                }
            }
        }
        if let Some(sw) = switches {
            let (guards, n) = self.guards(mode);
            for (i, g) in guards[..n].iter().enumerate() {
                sw[i] = self.guard_value(g, &slots[slot(g.side, g.region)]);
            }
        }
        if let Some(o) = outputs {
            self.write_outputs(ctx, mode, own, &slots, o);
        }
        Ok(())
    }

    fn relaxed_state(&self, ctx: &EvalCtx<'_>, own: &mut [f64]) {
        let (y0, _) = self.rail_rest(ctx);
        own[..2].copy_from_slice(&y0);
    }

    /// Every overlapping patch (gap at most zero) in contact, the others free; a patch whose
    /// damped law would pull is separating.
    fn initial_mode(&self, ctx: &EvalCtx<'_>, own: &[f64]) -> u32 {
        // a geometry that cannot be evaluated here fails the first evaluation with its
        // reason; the mode returned for it does not matter
        let Ok(slots) = self.slots(ctx, 0, own) else {
            return 0;
        };
        let states = slots.map(|s| {
            if !s.exists || s.gap > 0.0 {
                PatchState::Free
            } else if 1.0 + self.p.damping * s.approach_rate < 0.0 {
                PatchState::Separating
            } else {
                PatchState::Contact
            }
        });
        pack(&states)
    }

    fn switches(&self, mode: u32) -> Vec<ElementSwitch> {
        let (guards, n) = self.guards(mode);
        guards[..n]
            .iter()
            .map(|g| ElementSwitch {
                name: g.describe(),
                direction: Direction::Falling,
                tag: g.tag(),
            })
            .collect()
    }

    fn transition(
        &self,
        _ctx: &EvalCtx<'_>,
        mode: &mut u32,
        fired: &[usize],
        _own: &mut [f64],
    ) -> Result<Transition, EvalError> {
        let (guards, n) = self.guards(*mode);
        let mut states = patch_states(*mode);
        for &f in fired {
            if let Some(g) = guards[..n].get(f) {
                states[slot(g.side, g.region)] = g.target();
            }
        }
        let new = pack(&states);
        let changed = new != *mode;
        *mode = new;
        Ok(Transition {
            mode_changed: changed,
            state_changed: false,
            note: None,
        })
    }

    fn mode_name(&self, mode: u32) -> String {
        format!(
            "L{} R{}",
            super::modes::wheel_label(mode, Side::Left),
            super::modes::wheel_label(mode, Side::Right)
        )
    }

    fn outputs(&self) -> Vec<OutputChannel> {
        let mut o = contact_outputs();
        for s in ["left", "right"] {
            for (name, q) in ELASTIC_OUTPUTS {
                o.push(OutputChannel::new(format!("{s}.{name}"), q));
            }
        }
        o
    }
}

impl ElasticWheelRail {
    /// The rigid contact's channels (same names and meaning, the mode code extended by 3 for
    /// a lifted wheel), then the elastic ones.
    fn write_outputs(
        &self,
        ctx: &EvalCtx<'_>,
        mode: u32,
        own: &[f64],
        slots: &[Slot; SLOTS],
        o: &mut [f64],
    ) {
        let nw = WHEEL_OUTPUTS.len();
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let (t, fl) = (slot(side, 0), slot(side, 1));
            let (st, sf) = (&slots[t], &slots[fl]);
            let lat = -(st.force.y + sf.force.y) * if i == 0 { 1.0 } else { -1.0 };
            let vert = st.force.z + sf.force.z;
            let base = i * nw;
            o[base] = lat;
            o[base + 1] = vert;
            o[base + 2] = st.normal;
            o[base + 3] = sf.normal;
            o[base + 4] = if vert.abs() > 0.0 { lat / vert } else { 0.0 };
            o[base + 5] = wheel_code(mode, side) as f64;
            let (wt, wf) = (
                contact_work(&st.creep, &st.xi),
                contact_work(&sf.creep, &sf.xi),
            );
            o[base + 6] = -wt;
            o[base + 7] = -wf;
            o[base + 8] = -(wt + wf);
            for (j, s) in [st, sf].into_iter().enumerate() {
                let xi = if s.normal > 0.0 {
                    s.xi
                } else {
                    Creepages::default()
                };
                o[base + 9 + 3 * j] = xi.xi_x;
                o[base + 10 + 3 * j] = xi.xi_y;
                o[base + 11 + 3 * j] = xi.xi_sp;
            }
            o[base + 15] = [st, sf]
                .into_iter()
                .filter(|s| s.normal > 0.0)
                .map(|s| s.frame.normal.y.abs().atan2(s.frame.normal.z.abs()))
                .fold(0.0_f64, f64::max);
        }
        let y = ctx.bodies[self.body].q[1];
        o[2 * nw] = y - own[0];
        o[2 * nw + 1] = y - own[1];
        let base = 2 * nw + 2;
        let ne = ELASTIC_OUTPUTS.len();
        for (i, side) in Side::BOTH.into_iter().enumerate() {
            let (st, sf) = (&slots[slot(side, 0)], &slots[slot(side, 1)]);
            let b = base + i * ne;
            let pen = |s: &Slot| if s.exists { s.approach.max(0.0) } else { 0.0 };
            o[b] = pen(st);
            o[b + 1] = pen(sf);
            let g = [st, sf]
                .into_iter()
                .filter(|s| s.exists)
                .map(|s| s.gap)
                .fold(f64::INFINITY, f64::min);
            o[b + 2] = if g.is_finite() { g } else { 0.0 };
            for (j, s) in [st, sf].into_iter().enumerate() {
                let (a, bb) = s
                    .stiffness
                    .and_then(|k| k.semi_axes(s.normal))
                    .unwrap_or((0.0, 0.0));
                o[b + 3 + 2 * j] = a;
                o[b + 4 + 2 * j] = bb;
            }
        }
    }
}
