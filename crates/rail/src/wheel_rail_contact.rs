//! Wheel/rail contact of one wheelset on two flexible rails (report Appendix A), as a
//! constraint element of the multibody core.
//!
//! The element
//! - prescribes the wheelset's height and roll from the contact geometry (functions of the net
//!   lateral excursion `e = y_wheelset - y_rail`, report 2.4.2);
//! - owns two first-order states, the lateral displacements of the left and right rails, each a
//!   massless spring-damper `c_r (y - y_0)' + k_r (y - y_0) = F_rail` (A-53, A-54; the rail mass
//!   is neglected as in the report, A.7) about its rest position `y_0`, zero on the designed
//!   gauge and `+/- g / 2` (left / right) under a gauge irregularity `g`
//!   ([`WheelRailParams::gauge`]);
//! - owns four algebraic unknowns, the normal forces at the left tread, left flange, right tread
//!   and right flange patches; those not in contact in the current mode are zero;
//! - solves them from the wheelset's vertical and roll equilibrium, plus, for a wheel in
//!   two-point contact, the flanging rail's equation with the rail following the wheelset
//!   `y_w - y_rail = y_fc` — inside the right-hand side in the ODE form, as
//!   unknowns of the DAE in the IDA form; both forms use the same residual function; or, with
//!   a compliant flange ([`WheelRailParams::flange_hertz`]), takes the flange force from
//!   Hertz's law of the overlap beyond the clearance, the rail keeping its own equation;
//! - computes creepages in vector form (A-28..A-35), creep forces with a pluggable creep law
//!   (A-22..A-27), and the contact-patch work;
//! - exposes the contact-mode changes as switching functions: flange contact begins when the
//!   net excursion reaches the flange clearance, ends when the flange normal force falls to
//!   zero; a tread normal force reaching zero in two-point contact starts flange-only contact
//!   (wheel climb); a wheel unloading completely (lift-off) is reported as an error, since
//!   continuous contact is a modelling assumption.
//!
//! Named approximations: small wheelset yaw and roll (rotations linearised); quasi-static
//! vertical and roll equilibrium (the wheelset's vertical and roll inertia due to the geometric
//! height and roll motion is neglected; the track-induced terms are kept through the frame
//! loads); the rails' lateral velocity is neglected in the wheelset's prescribed roll and height
//! rates and in the creepages (report A.7), except that a flanging rail in two-point contact
//! moves with the wheelset; the contact geometry of each wheel is that of the fixed-gauge
//! profile pair at that wheel's own net excursion (report 2.4.2); the wheelset roll and height
//! follow the mean excursion `y_w - (y_rail_L + y_rail_R)/2` (tread geometry, smoothly continued
//! past the flange clearance) with tread contact on both wheels, and the flanging wheel's
//! excursion (flange geometry) when a wheel runs on its flange only.

use crate::creep::{
    contact_work, ContactFrame, CreepForces, CreepModel, Creepages, LoadedPatch, NominalPatch,
};
use crate::elastic_contact::ElasticGeometry;
use crate::track::Track;
use dycurv_hybrid::{Direction, EvalError, LimitCode, Transition, ValidityLimit};
use dycurv_multibody::{
    Algebraic, BodyLoads, ConstraintElement, ConstraintLayout, Dir, ElementSwitch, EvalCtx,
    OutputChannel, Quantity,
};
use nalgebra::Vector3;
use std::sync::Arc;

mod geometries;
mod modes;
mod motion;
pub use geometries::ConicalGeometry;
use modes::pack;
pub use modes::{wheel_modes, ContactGuard, WheelMode};
pub(crate) use motion::WheelsetMotion;

/// A wheel of the wheelset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Left wheel (positive y).
    Left,
    /// Right wheel.
    Right,
}

impl Side {
    /// Both sides, left first.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
    /// `+1` for the left wheel, `-1` for the right.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
    /// `"left"` or `"right"`, as the output channels spell the wheel.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// Geometry of one contact point for a given net excursion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointGeometry {
    /// Rolling radius (m).
    pub r: f64,
    /// Contact angle relative to the wheelset axis (rad), positive where the wheel surface
    /// rises towards its flange (both wheels).
    pub delta: f64,
    /// Lateral position of the contact point relative to the wheelset centre, track frame (m).
    pub y: f64,
    /// Vertical position of the contact point relative to the wheelset centre (m, about `-r`).
    pub z: f64,
}

/// A contact-geometry look-up failed (excursion outside the tabulated range, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryLookupError(pub String);

/// Contact geometry of a wheelset on its rails as functions of the net lateral excursion
/// `e = y_wheelset - y_rail` of each wheel (positive towards the left).
pub trait WheelsetGeometry: Send + Sync {
    /// The tread contact point of `side` (for a single-point profile, the only contact point),
    /// smoothly continued beyond the flange clearance.
    fn tread(&self, side: Side, e: f64) -> Result<PointGeometry, GeometryLookupError>;
    /// The flange contact point of `side`, `None` for single-point profiles.
    fn flange(&self, side: Side, e: f64) -> Option<Result<PointGeometry, GeometryLookupError>>;
    /// Flange clearance of `side` (m, positive): the left wheel reaches two-point contact at
    /// `e = +y_fc`, the right at `e = -y_fc`. `None` for single-point profiles.
    fn flange_clearance(&self, side: Side) -> Option<f64>;
    /// Wheelset roll relative to the track plane (rad) and its slope d/de, with the tread in
    /// contact on both wheels (`flange_only = None`) or with one wheel on its flange only.
    fn roll(&self, flange_only: Option<Side>, e: f64) -> Result<(f64, f64), GeometryLookupError>;
    /// Wheelset centre height relative to its centred position (m) and its slope.
    fn height(&self, flange_only: Option<Side>, e: f64) -> Result<(f64, f64), GeometryLookupError>;
    /// [`WheelsetGeometry::roll`] and [`WheelsetGeometry::height`] together (an implementation
    /// may share the work of the two).
    #[allow(clippy::type_complexity)]
    fn roll_height(
        &self,
        flange_only: Option<Side>,
        e: f64,
    ) -> Result<((f64, f64), (f64, f64)), GeometryLookupError> {
        Ok((self.roll(flange_only, e)?, self.height(flange_only, e)?))
    }
    /// Nominal (centred) rolling radius (m): the left tread radius at zero excursion.
    fn nominal_radius(&self) -> Result<f64, GeometryLookupError> {
        self.tread(Side::Left, 0.0).map(|p| p.r)
    }
    /// The same wheelset's undeformed gap geometry for an elastic contact
    /// ([`crate::elastic_contact`]), where this geometry can give it (from the profiles it was
    /// computed from); an error saying why not otherwise.
    fn elastic(&self) -> Result<Arc<dyn ElasticGeometry>, String> {
        Err(
            "this contact geometry carries no gap geometry for an elastic contact (give the \
             profiles through a geometry spec, or a conical geometry)"
                .into(),
        )
    }
}

/// The steepest contact angle (rad, relative to the wheelset axis) that `side`'s wheel can
/// reach on its rail: the largest angle of its flange contact (or, for a single-point
/// profile, of its only contact) over the tabulated excursions towards its flange, up to where
/// the geometry ends (or 100 mm). Scanned every 0.1 mm, then refined every 1 um around the
/// largest sample and at the end of the table (located by bisection to 1 nm), so a maximum
/// at the table's end (a conformal flange) is found as well as one on a flat face. `None` if
/// no excursion has a contact point.
pub fn steepest_contact_angle(geometry: &dyn WheelsetGeometry, side: Side) -> Option<f64> {
    const STEP: f64 = 1e-4;
    const REACH: f64 = 0.1;
    // the largest angle of the flange and tread points at `u` towards the flange (the flange's
    // table may start only near the clearance; the tread's is continued past it)
    let angle = |u: f64| -> Option<f64> {
        let e = side.sign() * u;
        [geometry.flange(side, e), Some(geometry.tread(side, e))]
            .into_iter()
            .flatten()
            .filter_map(|r| r.ok().map(|p| p.delta))
            .filter(|d| d.is_finite())
            .reduce(f64::max)
    };
    let mut best: Option<(f64, f64)> = None; // (angle, u)
    let mut last_valid = None;
    let mut first_invalid = None;
    let n = (REACH / STEP) as usize;
    for k in 0..=n {
        let u = STEP * k as f64;
        match angle(u) {
            Some(d) => {
                last_valid = Some(u);
                if best.is_none_or(|(b, _)| d > b) {
                    best = Some((d, u));
                }
            }
            None => {
                first_invalid = Some(u);
                break;
            }
        }
    }
    let (mut top, u_best) = best?;
    // refine around the largest sample
    for k in -100..=100 {
        let u = u_best + STEP * 0.01 * k as f64;
        if u >= 0.0 {
            if let Some(d) = angle(u) {
                top = top.max(d);
            }
        }
    }
    // and at the end of the table
    if let (Some(mut lo), Some(mut hi)) = (last_valid, first_invalid) {
        while hi - lo > 1e-9 {
            let mid = 0.5 * (lo + hi);
            if angle(mid).is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        if let Some(d) = angle(lo) {
            top = top.max(d);
        }
    }
    Some(top)
}

/// The words of every lift-off message (the switching function's name and the error that
/// ends the run). Callers recognise a lift-off by its typed code, [`LIFT_OFF_LIMIT`], not by
/// these words.
pub const LIFT_OFF: &str = "unloads completely";

/// The validity limit a rigid contact reports when a wheel lifts off
/// ([`EvalError::Limit`]): continuous wheel/rail contact is the model's assumption.
pub const LIFT_OFF_LIMIT: LimitCode = LimitCode {
    domain: "wheel-rail",
    code: 1,
};

/// Nadal's flange-climb limit of L/V, `(tan g - mu) / (1 + mu tan g)`, at contact angle `g`
/// (rad) with friction `mu`: a wheel whose L/V exceeds it at that angle climbs. Not positive
/// where `tan g <= mu` (no limit there).
pub fn nadal_limit(gamma: f64, mu: f64) -> f64 {
    let t = gamma.tan();
    (t - mu) / (1.0 + mu * t)
}

/// Parameters of one wheelset's contact with its rails.
#[derive(Clone)]
pub struct WheelRailParams {
    /// Contact geometry.
    pub geometry: Arc<dyn WheelsetGeometry>,
    /// Creep law.
    pub creep: CreepModel,
    /// Tread patch creep coefficients at a nominal load.
    pub tread_patch: NominalPatch,
    /// Flange patch creep coefficients at a nominal load.
    pub flange_patch: NominalPatch,
    /// Friction coefficient at the tread.
    pub mu_tread: f64,
    /// Friction coefficient at the flange.
    pub mu_flange: f64,
    /// Lateral rail stiffness (N/m) per rail.
    pub rail_stiffness: f64,
    /// Lateral rail damping (N s/m) per rail.
    pub rail_damping: f64,
    /// Drive (+) or brake (-) torque on the axle (N m).
    pub drive_torque: f64,
    /// Typical normal force (N), for tolerances.
    pub load_scale: f64,
    /// Flange contact: `None` rigid (the report's: in two-point contact the flanging rail
    /// follows the wheelset, `y_w - y_rail = y_fc`, and the rail equation gives the flange
    /// force), or `Some(K)` compliant with Hertz's law `N = K d^{3/2}` (`K` in N/m^1.5; see
    /// [`hertz_flange_force`]), the rail then keeping its own equation.
    pub flange_hertz: Option<f64>,
    /// Gauge irregularity, if any: the track whose [`Track::gauge_derivatives`] give, at the
    /// wheelset's station `s`, the rest positions `+/- g(s) / 2` of the left and right rails'
    /// lateral springs (each rail outward by half the widening) and their rates
    /// `+/- g'(s) V / 2`. Named approximation: the contact geometry stays that of the designed
    /// gauge at each wheel's own net excursion (report 2.4.2), as for the rails' elastic
    /// displacement.
    pub gauge: Option<Arc<Track>>,
}

/// Normal force (N) of a compliant flange contact whose net excursion is `p` (m) beyond the
/// flange clearance, at flange contact angle `delta`: Hertz's law `N = K d^{3/2}` on the
/// normal approach `d = p sin(delta)`. Named approximation, first order in the overlap: the
/// approach is the lateral overlap projected on the contact normal, and the flange patch
/// keeps the contact point, angle and rolling radius it has at the clearance (the overlap of
/// a loaded flange is some 0.1 mm; the rigid profiles' contact, were the wheelset to climb by
/// as much, would move along a conformal throat several times further than the overlap's
/// rotation of the contact normal, `p cos(delta) / (R_wheel - R_rail)`, moves it).
/// For `p < 0` the law is continued as `-K |d|^{3/2}` (odd, C1 at zero), so that an
/// event-locating solver finds the flange gap opening as the zero of `p`: the mode
/// changes there, and no tension is ever carried beyond it.
pub fn hertz_flange_force(k: f64, p: f64, delta: f64) -> f64 {
    let d = p * delta.sin().abs();
    k * d.signum() * d.abs().powf(1.5)
}

/// Rest positions of the left and right rails' lateral springs at the station of body `body`
/// and their rates (m, m/s): zero on the designed gauge, `+/- g / 2` (left / right) under the
/// gauge irregularity of `gauge` ([`WheelRailParams::gauge`]). Shared by the rigid and the
/// elastic contact.
pub(crate) fn rail_rest(
    gauge: Option<&Track>,
    ctx: &EvalCtx<'_>,
    body: usize,
) -> ([f64; 2], [f64; 2]) {
    match gauge {
        None => ([0.0; 2], [0.0; 2]),
        Some(track) => {
            let g = track.gauge_derivatives(ctx.bodies[body].frame.s);
            let (y, v) = (0.5 * g[0], 0.5 * g[1] * ctx.speed);
            ([y, -y], [v, -v])
        }
    }
}

/// The rigid contact's output channels (sixteen per wheel, left first, then the two net
/// excursions), which the elastic contact writes too.
pub(crate) fn contact_outputs() -> Vec<OutputChannel> {
    let mut o = Vec::new();
    for s in ["left", "right"] {
        for (name, q) in WHEEL_OUTPUTS {
            o.push(OutputChannel::new(format!("{s}.{name}"), q));
        }
    }
    o.push(OutputChannel::new("left.net_excursion", Quantity::Length));
    o.push(OutputChannel::new("right.net_excursion", Quantity::Length));
    o
}

/// The wheel/rail contact element of one wheelset.
pub struct WheelRailContact {
    name: String,
    body: usize,
    p: WheelRailParams,
    /// Tread and flange patches with their creep law and friction, prepared for the
    /// normal-force iteration.
    tread: LoadedPatch,
    flange: LoadedPatch,
}

/// Index of each patch in the algebraic unknowns.
const LT: usize = 0;
const LF: usize = 1;
const RT: usize = 2;
const RF: usize = 3;

/// Everything about one patch for a given normal force.
#[derive(Debug, Clone, Copy)]
struct Patch {
    active: bool,
    side: Side,
    flange: bool,
    frame: ContactFrame,
    rho: Vector3<f64>,
    /// Creepages (independent of the normal force, so formed once per evaluation).
    xi: Creepages,
    /// Normal force given by the state (a compliant flange patch), not an unknown of the
    /// equilibrium equations.
    given: Option<f64>,
}

/// A patch slot before [`WheelRailContact::patches`] fills it.
const PATCH_NONE: Patch = Patch {
    active: false,
    side: Side::Left,
    flange: false,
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
    given: None,
};

/// Per-patch results: the contact force on the wheel (track frame) and the patch-frame creep
/// forces it contains (the spin moment acts about the patch normal).
#[derive(Debug, Clone, Copy, Default)]
struct PatchOut {
    force: Vector3<f64>,
    creep: CreepForces,
}

impl PatchOut {
    /// Spin moment on the wheel, track frame.
    #[inline]
    fn moment(&self, p: &Patch) -> Vector3<f64> {
        p.frame.normal * self.creep.mz
    }
}

/// Contact force on the wheel in the track frame from normal force `nk` and the patch-frame
/// creep forces `c`: `k_C nk + i_C Fx + j_C Fy` with `i_C = (1, 0, 0)`,
/// `j_C = (0, cos, sin)`, `k_C = (0, -sin, cos)` ([`ContactFrame::rotated_about_x`]).
#[inline]
pub(crate) fn patch_frame_force(fr: &ContactFrame, nk: f64, c: &CreepForces) -> Vector3<f64> {
    Vector3::new(
        c.fx,
        fr.normal.y * nk + fr.lateral.y * c.fy,
        fr.normal.z * nk + fr.lateral.z * c.fy,
    )
}

impl WheelRailContact {
    /// A contact element named `name` for the wheelset body with index `body` (which must
    /// have free lateral and yaw directions and a spin, and leave height and roll to this
    /// element).
    pub fn new(name: impl Into<String>, body: usize, params: WheelRailParams) -> Self {
        WheelRailContact {
            name: name.into(),
            body,
            tread: LoadedPatch::new(params.tread_patch, params.creep, params.mu_tread),
            flange: LoadedPatch::new(params.flange_patch, params.creep, params.mu_flange),
            p: params,
        }
    }

    /// Rest positions of the left and right rails' springs at the wheelset's station and
    /// their rates (m, m/s): zero on the designed gauge.
    fn rail_rest(&self, ctx: &EvalCtx<'_>) -> ([f64; 2], [f64; 2]) {
        rail_rest(self.p.gauge.as_deref(), ctx, self.body)
    }

    /// Each rail's spring-damper force `c_r (y - y_0)' + k_r (y - y_0)` (N) with the rate
    /// `y' = y_w'` of a flanging rail in two-point contact (the only case whose equation uses
    /// it: the rail slot of the normal-force equations), for rest positions `y0` and rates
    /// `v0` ([`Self::rail_rest`]). Formed once per evaluation: it does not depend on the
    /// normal forces the iteration solves for.
    fn rail_springs(
        &self,
        ctx: &EvalCtx<'_>,
        own: &[f64],
        y0: &[f64; 2],
        v0: &[f64; 2],
    ) -> [f64; 2] {
        let vy = ctx.bodies[self.body].v[1];
        [0, 1]
            .map(|i| self.p.rail_damping * (vy - v0[i]) + self.p.rail_stiffness * (own[i] - y0[i]))
    }

    fn excursions(&self, ctx: &EvalCtx<'_>, own: &[f64]) -> (f64, f64) {
        let y = ctx.bodies[self.body].q[1];
        (y - own[0], y - own[1])
    }

    fn roll_excursion(&self, mode: u32, e: (f64, f64)) -> f64 {
        let (ml, mr) = wheel_modes(mode);
        match (ml, mr) {
            (WheelMode::Flange, _) => e.0,
            (_, WheelMode::Flange) => e.1,
            _ => 0.5 * (e.0 + e.1),
        }
    }

    /// Guards of `mode` (at most two per wheel), without allocating: the array and the
    /// number of entries in use.
    fn guards(&self, mode: u32) -> ([ContactGuard; 4], usize) {
        let (ml, mr) = wheel_modes(mode);
        let mut g = [ContactGuard::Clearance(Side::Left); 4];
        let mut n = 0;
        for (side, m) in [(Side::Left, ml), (Side::Right, mr)] {
            // in two-point contact each patch has its own guard; a wheel lifts off only
            // from a single patch
            if m != WheelMode::TwoPoint {
                g[n] = ContactGuard::Lift(side);
                n += 1;
            }
            if self.p.geometry.flange_clearance(side).is_none() {
                continue;
            }
            match m {
                WheelMode::Tread => {
                    g[n] = ContactGuard::Clearance(side);
                    n += 1;
                }
                WheelMode::TwoPoint => {
                    g[n] = if self.p.flange_hertz.is_some() {
                        ContactGuard::FlangeOpens(side)
                    } else {
                        ContactGuard::FlangeLoad(side)
                    };
                    g[n + 1] = ContactGuard::TreadLoad(side);
                    n += 2;
                }
                WheelMode::Flange => {
                    g[n] = ContactGuard::ClearanceFromFlange(side);
                    n += 1;
                }
            }
        }
        (g, n)
    }

    fn lookup_err(e: GeometryLookupError) -> EvalError {
        EvalError::Recoverable(format!("contact geometry: {}", e.0))
    }

    /// Set up the active patches (geometry, frames, relative velocities).
    fn patches(
        &self,
        ctx: &EvalCtx<'_>,
        mode: u32,
        own: &[f64],
        out: &mut [Patch; 4],
    ) -> Result<(), EvalError> {
        let (ml, mr) = wheel_modes(mode);
        let (el, er) = self.excursions(ctx, own);
        let motion = WheelsetMotion::new(ctx, self.body, &self.name)?;
        for (k, (side, flange)) in [
            (Side::Left, false),
            (Side::Left, true),
            (Side::Right, false),
            (Side::Right, true),
        ]
        .into_iter()
        .enumerate()
        {
            let (m, e) = if side == Side::Left {
                (ml, el)
            } else {
                (mr, er)
            };
            let active = match m {
                WheelMode::Tread => !flange,
                WheelMode::TwoPoint => true,
                WheelMode::Flange => flange,
            };
            if !active {
                out[k].active = false;
                out[k].side = side;
                out[k].flange = flange;
                continue;
            }
            // the patch geometry, and a compliant flange's normal force from its overlap
            // beyond the clearance; its contact point, angle and radius are those at the
            // clearance (first order in the overlap, as its approach; see
            // `hertz_flange_force`)
            let (g, given) = if flange {
                let (e_flange, hertz) = match self.p.flange_hertz {
                    Some(kh) => {
                        let c = self.p.geometry.flange_clearance(side).unwrap_or(0.0);
                        (side.sign() * c, Some((kh, side.sign() * e - c)))
                    }
                    None => (e, None),
                };
                let g = match self.p.geometry.flange(side, e_flange) {
                    Some(r) => r.map_err(Self::lookup_err)?,
                    None => {
                        return Err(EvalError::Fatal(format!(
                            "{}: flange contact on a single-point profile",
                            self.name
                        )))
                    }
                };
                let given = hertz.map(|(kh, overlap)| hertz_flange_force(kh, overlap, g.delta));
                (g, given)
            } else {
                let g = self.p.geometry.tread(side, e).map_err(Self::lookup_err)?;
                (g, None)
            };
            let (frame, rho, xi) = motion.patch(side, g.delta, g.y, g.z);
            out[k] = Patch {
                active,
                side,
                flange,
                frame,
                rho,
                xi,
                given,
            };
        }
        Ok(())
    }

    /// Contact forces of the active patches for given normal forces `n`.
    fn patch_forces(&self, patches: &[Patch; 4], n: &[f64; 4]) -> [PatchOut; 4] {
        let mut out = [PatchOut::default(); 4];
        for k in 0..4 {
            let p = &patches[k];
            if p.active {
                out[k] = self.patch_force(p, n[k]);
            }
        }
        out
    }

    /// Contact force and creep forces of one patch at normal force `nk`.
    #[inline]
    fn patch_force(&self, p: &Patch, nk: f64) -> PatchOut {
        let law = if p.flange { &self.flange } else { &self.tread };
        let c = law.forces(&p.xi, nk);
        PatchOut {
            force: patch_frame_force(&p.frame, nk, &c),
            creep: c,
        }
    }

    /// Which equation each slot of the algebraic unknowns carries in `mode`: the two
    /// equilibrium equations go to the first two active patches, the rail equations of
    /// two-point wheels to their flange slots; inactive slots carry `N = 0`.
    fn slots(&self, mode: u32, patches: &[Patch; 4]) -> [Slot; 4] {
        let (ml, mr) = wheel_modes(mode);
        let two = [ml == WheelMode::TwoPoint, mr == WheelMode::TwoPoint];
        let mut slots = [Slot::Zero; 4];
        let mut next_eq = [Slot::VerticalForce, Slot::RollMoment].into_iter();
        for k in 0..4 {
            let p = &patches[k];
            let i = if p.side == Side::Left { 0 } else { 1 };
            slots[k] = if !p.active {
                Slot::Inactive
            } else if p.given.is_some() {
                Slot::Given
            } else if p.flange && two[i] {
                Slot::Rail(i)
            } else {
                next_eq.next().unwrap_or(Slot::Zero)
            };
        }
        slots
    }

    /// Residuals of the normal-force equations for normal forces `n` with the patch results
    /// `out` at those forces; `rail` holds each rail's spring-damper force ([`Self::rail_springs`]).
    #[allow(clippy::too_many_arguments)]
    fn assemble(
        &self,
        rail: &[f64; 2],
        patches: &[Patch; 4],
        slots: &[Slot; 4],
        loads: &BodyLoads,
        n: &[f64; 4],
        out: &[PatchOut; 4],
    ) -> [f64; 4] {
        let mut fz = loads.f[2];
        let mut mx = loads.f[3];
        let mut fy = [0.0, 0.0];
        for k in 0..4 {
            if patches[k].active {
                fz += out[k].force.z;
                // the spin moment about the patch normal has no x component
                mx += patches[k].rho.cross(&out[k].force).x;
                fy[if patches[k].side == Side::Left { 0 } else { 1 }] += out[k].force.y;
            }
        }
        let inv = 1.0 / self.p.load_scale;
        let mut res = [0.0; 4];
        for k in 0..4 {
            res[k] = match slots[k] {
                Slot::Inactive => n[k] * inv,
                Slot::VerticalForce => fz * inv,
                Slot::RollMoment => mx * inv,
                // c_r (y - y_0)' + k_r (y - y_0) = F_rail with F_rail = -(F_y tread + F_y flange)
                Slot::Rail(i) => (rail[i] + fy[i]) * inv,
                Slot::Given => (n[k] - patches[k].given.unwrap_or(0.0)) * inv,
                Slot::Zero => 0.0,
            };
        }
        res
    }

    /// Residuals of the normal-force equations for normal forces `n`.
    #[allow(clippy::too_many_arguments)]
    fn residuals(
        &self,
        rail: &[f64; 2],
        mode: u32,
        patches: &[Patch; 4],
        loads: &BodyLoads,
        n: &[f64; 4],
        res: &mut [f64; 4],
    ) -> [PatchOut; 4] {
        let out = self.patch_forces(patches, n);
        let slots = self.slots(mode, patches);
        *res = self.assemble(rail, patches, &slots, loads, n, &out);
        out
    }

    /// Initial guess of the normal forces: vertical load shared between the treads.
    fn initial_guess(&self, patches: &[Patch; 4], loads: &BodyLoads) -> [f64; 4] {
        let w = (-loads.f[2]).max(0.0);
        let mut n = [0.0; 4];
        let n_active = patches.iter().filter(|p| p.active).count();
        let share = w / n_active.max(1) as f64;
        for k in 0..4 {
            if patches[k].active {
                n[k] = patches[k]
                    .given
                    .unwrap_or(share / patches[k].frame.normal.z.max(0.2));
            }
        }
        n
    }

    /// Contact force and creep forces of one patch at normal force `nk`, with their
    /// derivative with respect to `nk`: analytic where the creep law provides it
    /// ([`LoadedPatch::forces_with_load_derivative`]), otherwise a forward difference with
    /// increment `1e-7` times the load scale.
    #[inline]
    fn patch_force_d(&self, p: &Patch, nk: f64) -> (PatchOut, PatchOut) {
        let law = if p.flange { &self.flange } else { &self.tread };
        let fr = &p.frame;
        if let (c, Some(dc)) = law.forces_with_load_derivative(&p.xi, nk) {
            let out = PatchOut {
                force: patch_frame_force(fr, nk, &c),
                creep: c,
            };
            let d = PatchOut {
                force: patch_frame_force(fr, 1.0, &dc),
                creep: dc,
            };
            return (out, d);
        }
        let out = self.patch_force(p, nk);
        let h = 1e-7 * self.p.load_scale;
        let op = self.patch_force(p, nk + h);
        let inv_h = 1.0 / h;
        let d = PatchOut {
            force: (op.force - out.force) * inv_h,
            creep: CreepForces {
                fx: (op.creep.fx - out.creep.fx) * inv_h,
                fy: (op.creep.fy - out.creep.fy) * inv_h,
                mz: (op.creep.mz - out.creep.mz) * inv_h,
            },
        };
        (out, d)
    }

    /// Jacobian of the residuals with respect to the normal forces from each active patch's
    /// force and moment derivatives (each patch's forces depend on its own normal force only
    /// and enter the equations linearly).
    fn normal_force_jacobian(
        &self,
        patches: &[Patch; 4],
        slots: &[Slot; 4],
        d: &[PatchOut; 4],
    ) -> [[f64; 4]; 4] {
        let inv = 1.0 / self.p.load_scale;
        let mut j = [[0.0; 4]; 4];
        for c in 0..4 {
            let p = &patches[c];
            if !p.active {
                j[c][c] = inv;
                continue;
            }
            let df = d[c].force;
            let dfz = df.z * inv;
            // the spin moment acts about the patch normal, which has no x component
            let dmx = p.rho.cross(&df).x * inv;
            let dfy = df.y * inv;
            let side = if p.side == Side::Left { 0 } else { 1 };
            for i in 0..4 {
                j[i][c] = match slots[i] {
                    Slot::VerticalForce => dfz,
                    Slot::RollMoment => dmx,
                    Slot::Rail(s) if s == side => dfy,
                    Slot::Given if i == c => inv,
                    _ => 0.0,
                };
            }
        }
        j
    }

    /// Patch results at normal forces `n`, with the force and moment derivatives when
    /// `derivatives` is set (else those are left zero).
    #[inline]
    fn patch_results(
        &self,
        patches: &[Patch; 4],
        n: &[f64; 4],
        derivatives: bool,
        out: &mut [PatchOut; 4],
        d: &mut [PatchOut; 4],
    ) {
        for k in 0..4 {
            if patches[k].active {
                if derivatives {
                    let (o, dk) = self.patch_force_d(&patches[k], n[k]);
                    out[k] = o;
                    d[k] = dk;
                } else {
                    out[k] = self.patch_force(&patches[k], n[k]);
                }
            }
        }
    }

    /// Solve the normal forces by Newton's method from `start`. Converged when every scaled
    /// residual is below [`NEWTON_TOLERANCE`], measured or predicted.
    ///
    /// The Jacobian is formed (from the patch-force derivatives) and factored at the start;
    /// later iterates reuse it (chord steps, forces only) as long as each step reduces the
    /// residual norm by at least the factor [`CHORD_CONTRACTION`], and form a new one where a
    /// step contracted less. From a warm start the first step leaves a residual of about
    /// 1e-12 and the chord step from there one at rounding level, so the forces need their
    /// derivatives once per evaluation; from a cold start the iteration is full Newton.
    ///
    /// Last step: once a step has been taken with the current Jacobian, its contraction
    /// `theta = |r_k| / |r_k-1|` is known, and the residual after the next chord step is
    /// predicted as `2 theta |r_k|` (after a Newton step that contracted by `theta`, the
    /// Jacobian's error at the new iterate is about `2 theta` relative, and a chord step
    /// contracts by that much). When [`PREDICTION_MARGIN`] times the prediction is below the
    /// tolerance, the step is taken and the forces at the new normal forces are formed to
    /// first order from the patch-force derivatives already at hand, instead of evaluating the
    /// creep laws again: the named approximation is that the returned forces equal the creep
    /// laws at the returned normal forces to within the predicted residual (below
    /// [`NEWTON_TOLERANCE`] of the load scale; checked against the DAE residual in
    /// `tests/wheelset.rs`).
    #[allow(clippy::too_many_arguments)]
    fn newton(
        &self,
        rail: &[f64; 2],
        mode: u32,
        patches: &[Patch; 4],
        loads: &BodyLoads,
        n: &mut [f64; 4],
        out: &mut [PatchOut; 4],
    ) -> Result<(), EvalError> {
        let slots = self.slots(mode, patches);
        let mut lu: Option<Lu4> = None;
        let mut prev_norm = f64::INFINITY;
        let mut d = [PatchOut::default(); 4];
        for _iter in 0..40 {
            let fresh = lu.is_none();
            self.patch_results(patches, n, fresh, out, &mut d);
            let r = self.assemble(rail, patches, &slots, loads, n, out);
            let norm = r.iter().map(|v| v.abs()).fold(0.0, f64::max);
            if norm < NEWTON_TOLERANCE {
                return Ok(());
            }
            if !norm.is_finite() {
                break;
            }
            let contraction = norm / prev_norm;
            // the step about to be taken reuses the Jacobian of an earlier iterate
            let chord = !fresh && contraction <= CHORD_CONTRACTION;
            if !fresh && !chord {
                // the chord step contracted too little: a new Jacobian at this iterate
                self.patch_results(patches, n, true, out, &mut d);
                lu = None;
            }
            let f = match lu {
                Some(f) => f,
                None => {
                    let j = self.normal_force_jacobian(patches, &slots, &d);
                    let f = Lu4::factor(j).ok_or_else(|| {
                        EvalError::Recoverable(format!(
                            "{}: singular normal-force equations in mode {}",
                            self.name,
                            self.mode_name(mode)
                        ))
                    })?;
                    lu = Some(f);
                    f
                }
            };
            let dn = f.solve(r);
            for k in 0..4 {
                n[k] -= dn[k];
            }
            if !n.iter().all(|v| v.is_finite()) {
                return Err(EvalError::Recoverable(format!(
                    "{}: normal-force iteration diverged",
                    self.name
                )));
            }
            if chord && PREDICTION_MARGIN * 2.0 * contraction * norm < NEWTON_TOLERANCE {
                // predicted converged: forces at the new normal forces to first order
                for k in 0..4 {
                    if patches[k].active {
                        let s = -dn[k];
                        out[k].force += d[k].force * s;
                        out[k].creep.fx += d[k].creep.fx * s;
                        out[k].creep.fy += d[k].creep.fy * s;
                        out[k].creep.mz += d[k].creep.mz * s;
                    }
                }
                return Ok(());
            }
            prev_norm = norm;
        }
        Err(EvalError::Recoverable(format!(
            "{}: normal-force iteration did not converge in mode {}",
            self.name,
            self.mode_name(mode)
        )))
    }

    /// Solve the normal forces. `previous` holds the caller's last values of the unknowns
    /// (the solution of the previous evaluation, when the caller keeps its buffer): when
    /// every active patch's value is finite and positive, Newton starts there (a nearby state
    /// converges in one or two iterations), and falls back to the cold start (vertical load
    /// shared between the treads) if that fails. The solution is the same to the convergence
    /// tolerance whichever start is used.
    #[allow(clippy::too_many_arguments)]
    fn solve(
        &self,
        rail: &[f64; 2],
        mode: u32,
        patches: &[Patch; 4],
        loads: &BodyLoads,
        previous: &[f64],
        n: &mut [f64; 4],
        out: &mut [PatchOut; 4],
    ) -> Result<(), EvalError> {
        let warm = previous.len() == 4
            && (0..4).all(|k| {
                !patches[k].active
                    || patches[k].given.is_some()
                    || (previous[k].is_finite() && previous[k] > 0.0)
            });
        if warm {
            for k in 0..4 {
                n[k] = match patches[k].given {
                    _ if !patches[k].active => 0.0,
                    Some(g) => g,
                    None => previous[k],
                };
            }
            if self.newton(rail, mode, patches, loads, n, out).is_ok() {
                return Ok(());
            }
        }
        *n = self.initial_guess(patches, loads);
        self.newton(rail, mode, patches, loads, n, out)
    }
}

/// The equation a slot of the algebraic unknowns carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    /// Patch not in contact: `N = 0`.
    Inactive,
    /// Vertical equilibrium of the wheelset.
    VerticalForce,
    /// Roll equilibrium of the wheelset.
    RollMoment,
    /// Rail equation of the two-point wheel (0 left, 1 right).
    Rail(usize),
    /// The normal force given by the state (compliant flange): `N = N_given`.
    Given,
    /// No equation left (cannot occur for the modes here; the system is then singular).
    Zero,
}

/// Smallest factor by which a chord step (Newton step with the Jacobian of an earlier
/// iterate) must reduce the residual norm of the normal-force equations; a step that
/// contracts less makes the next step form a new Jacobian.
const CHORD_CONTRACTION: f64 = 1e-2;

/// Convergence tolerance of the normal-force iteration: largest scaled residual (force
/// residuals over the load scale, the rail equation's likewise).
const NEWTON_TOLERANCE: f64 = 1e-13;

/// Safety factor on the predicted residual of the last chord step (see `newton`).
const PREDICTION_MARGIN: f64 = 10.0;

/// LU factors of a 4x4 matrix (Gaussian elimination with partial pivoting), for solves with
/// several right-hand sides.
#[derive(Debug, Clone, Copy)]
struct Lu4 {
    /// Unit lower triangle (below the diagonal) and upper triangle of the permuted matrix.
    lu: [[f64; 4]; 4],
    /// Row `i` of the factors is row `perm[i]` of the matrix.
    perm: [usize; 4],
    /// Reciprocals of the pivots.
    inv_pivot: [f64; 4],
}

impl Lu4 {
    /// Factors of `a`; `None` when a pivot is zero or not finite (singular matrix).
    fn factor(mut a: [[f64; 4]; 4]) -> Option<Self> {
        let mut perm = [0, 1, 2, 3];
        let mut inv_pivot = [0.0; 4];
        for k in 0..4 {
            let mut p = k;
            let mut best = a[k][k].abs();
            for (i, row) in a.iter().enumerate().skip(k + 1) {
                if row[k].abs() > best {
                    best = row[k].abs();
                    p = i;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return None;
            }
            a.swap(p, k);
            perm.swap(p, k);
            let inv = 1.0 / a[k][k];
            inv_pivot[k] = inv;
            let pivot_row = a[k];
            for row in a.iter_mut().skip(k + 1) {
                let l = row[k] * inv;
                row[k] = l;
                if l != 0.0 {
                    for j in k + 1..4 {
                        row[j] -= l * pivot_row[j];
                    }
                }
            }
        }
        Some(Lu4 {
            lu: a,
            perm,
            inv_pivot,
        })
    }

    /// Solution of `a x = b`.
    fn solve(&self, b: [f64; 4]) -> [f64; 4] {
        let a = &self.lu;
        let mut y = [
            b[self.perm[0]],
            b[self.perm[1]],
            b[self.perm[2]],
            b[self.perm[3]],
        ];
        for i in 1..4 {
            for j in 0..i {
                y[i] -= a[i][j] * y[j];
            }
        }
        for i in (0..4).rev() {
            for j in i + 1..4 {
                y[i] -= a[i][j] * y[j];
            }
            y[i] *= self.inv_pivot[i];
        }
        y
    }
}

/// Per-wheel output channels, in the order `reactions` writes them (sixteen per wheel, left wheel
/// first, then the two net excursions).
pub(crate) const WHEEL_OUTPUTS: [(&str, Quantity); 16] = [
    ("lateral_force", Quantity::Force),
    ("vertical_force", Quantity::Force),
    ("normal_tread", Quantity::Force),
    ("normal_flange", Quantity::Force),
    ("l_over_v", Quantity::Ratio),
    ("mode", Quantity::Code),
    ("work_tread", Quantity::WorkPerDistance),
    ("work_flange", Quantity::WorkPerDistance),
    ("work", Quantity::WorkPerDistance),
    ("tread_xi_x", Quantity::Ratio),
    ("tread_xi_y", Quantity::Ratio),
    ("tread_xi_sp", Quantity::PerLength),
    ("flange_xi_x", Quantity::Ratio),
    ("flange_xi_y", Quantity::Ratio),
    ("flange_xi_sp", Quantity::PerLength),
    ("contact_angle", Quantity::Angle),
];

impl ConstraintElement for WheelRailContact {
    fn name(&self) -> &str {
        &self.name
    }

    fn layout(&self) -> ConstraintLayout {
        ConstraintLayout {
            prescribes: vec![(self.body, Dir::Z), (self.body, Dir::Roll)],
            states: vec!["rail_left.y".into(), "rail_right.y".into()],
            algebraic: vec![
                "n_left_tread".into(),
                "n_left_flange".into(),
                "n_right_tread".into(),
                "n_right_flange".into(),
            ],
            algebraic_scale: vec![self.p.load_scale; 4],
            state_scale: vec![1e-4; 2],
        }
    }

    fn kinematics(
        &self,
        ctx: &EvalCtx<'_>,
        mode: u32,
        own: &[f64],
        out_q: &mut [f64],
        out_v: &mut [f64],
    ) -> Result<(), EvalError> {
        let e = self.excursions(ctx, own);
        let (ml, mr) = wheel_modes(mode);
        let er = self.roll_excursion(mode, e);
        let fo = match (ml, mr) {
            (WheelMode::Flange, _) => Some(Side::Left),
            (_, WheelMode::Flange) => Some(Side::Right),
            _ => None,
        };
        let ((phi, dphi), (z, dz)) = self
            .p
            .geometry
            .roll_height(fo, er)
            .map_err(Self::lookup_err)?;
        // rate of the mean excursion: a flanging rail in two-point contact moves with the
        // wheelset; the other rails' velocities are neglected (named above)
        let held = if self.p.flange_hertz.is_some() {
            0
        } else {
            usize::from(ml == WheelMode::TwoPoint) + usize::from(mr == WheelMode::TwoPoint)
        };
        let rate = ctx.bodies[self.body].v[1] * (1.0 - 0.5 * held as f64);
        out_q[0] = z;
        out_q[1] = phi;
        out_v[0] = dz * rate;
        out_v[1] = dphi * rate;
        Ok(())
    }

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
    ) -> Result<(), EvalError> {
        let mut patches = [PATCH_NONE; 4];
        self.patches(ctx, mode, own, &mut patches)?;
        let lb = &loads[self.body];
        let (y0, v0) = self.rail_rest(ctx);
        let rail = self.rail_springs(ctx, own, &y0, &v0);
        let mut n = [0.0; 4];
        let mut out = [PatchOut::default(); 4];
        match alg {
            Algebraic::Solve(sol) => {
                self.solve(&rail, mode, &patches, lb, sol, &mut n, &mut out)?;
                sol.copy_from_slice(&n);
            }
            Algebraic::Given { values, residual } => {
                n.copy_from_slice(values);
                let mut r = [0.0; 4];
                out = self.residuals(&rail, mode, &patches, lb, &n, &mut r);
                residual.copy_from_slice(&r);
            }
        }
        let b = &ctx.bodies[self.body];
        let axle = Vector3::new(-b.q[5], 1.0, b.q[3]);
        let mut fy = 0.0;
        let mut mz = 0.0;
        let mut my = self.p.drive_torque;
        let mut rail_force = [0.0, 0.0];
        for k in 0..4 {
            if !patches[k].active {
                continue;
            }
            let m = patches[k].rho.cross(&out[k].force) + out[k].moment(&patches[k]);
            fy += out[k].force.y;
            mz += m.z;
            my += m.dot(&axle);
            rail_force[if patches[k].side == Side::Left { 0 } else { 1 }] -= out[k].force.y;
        }
        let l = &mut loads[self.body];
        l.f[1] += fy;
        l.f[5] += mz;
        l.spin += my;
        let (ml, mr) = wheel_modes(mode);
        for (i, m) in [ml, mr].into_iter().enumerate() {
            own_deriv[i] = if m == WheelMode::TwoPoint && self.p.flange_hertz.is_none() {
                b.v[1]
            } else {
                v0[i]
                    + (rail_force[i] - self.p.rail_stiffness * (own[i] - y0[i]))
                        / self.p.rail_damping
            };
        }
        if let Some(sw) = switches {
            let (el, er) = self.excursions(ctx, own);
            let (guards, ng) = self.guards(mode);
            for (i, g) in guards[..ng].iter().copied().enumerate() {
                sw[i] = match g {
                    ContactGuard::Clearance(s) => {
                        self.p.geometry.flange_clearance(s).unwrap_or(f64::INFINITY)
                            - if s == Side::Left { el } else { -er }
                    }
                    ContactGuard::ClearanceFromFlange(s) | ContactGuard::FlangeOpens(s) => {
                        (if s == Side::Left { el } else { -er })
                            - self.p.geometry.flange_clearance(s).unwrap_or(0.0)
                    }
                    ContactGuard::FlangeLoad(s) => {
                        n[if s == Side::Left { LF } else { RF }] / self.p.load_scale
                    }
                    ContactGuard::TreadLoad(s) => {
                        n[if s == Side::Left { LT } else { RT }] / self.p.load_scale
                    }
                    ContactGuard::Lift(s) => {
                        let (t, f) = if s == Side::Left { (LT, LF) } else { (RT, RF) };
                        (n[t] + n[f]) / self.p.load_scale
                    }
                };
            }
        }
        if let Some(o) = outputs {
            // per wheel: lateral force on the rail (positive outward), vertical force on the rail
            // (positive down), normal forces tread/flange, L/V, mode code, dissipated contact work
            // tread/flange/total (positive), creepages of the tread and flange patches, contact
            // angle of the steepest loaded patch
            for (i, side) in Side::BOTH.into_iter().enumerate() {
                let (t, fl) = (2 * i, 2 * i + 1);
                let lat = -(out[t].force.y + out[fl].force.y) * side.sign();
                let vert = out[t].force.z + out[fl].force.z;
                let base = i * WHEEL_OUTPUTS.len();
                o[base] = lat;
                o[base + 1] = vert;
                o[base + 2] = n[t];
                o[base + 3] = n[fl];
                o[base + 4] = if vert.abs() > 0.0 { lat / vert } else { 0.0 };
                o[base + 5] = [ml, mr][i].code() as f64;
                let (wt, wf) = (
                    contact_work(&out[t].creep, &patches[t].xi),
                    contact_work(&out[fl].creep, &patches[fl].xi),
                );
                o[base + 6] = -wt;
                o[base + 7] = -wf;
                o[base + 8] = -(wt + wf);
                // creepages of the tread and flange patches in their patch frames (zero where
                // the patch is not in contact)
                for (j, k) in [t, fl].into_iter().enumerate() {
                    let xi = if patches[k].active {
                        patches[k].xi
                    } else {
                        Creepages::default()
                    };
                    o[base + 9 + 3 * j] = xi.xi_x;
                    o[base + 10 + 3 * j] = xi.xi_y;
                    o[base + 11 + 3 * j] = xi.xi_sp;
                }
                // the contact angle to the track plane of the wheel's steepest loaded patch
                // (the patch normal's tilt, wheelset roll included)
                o[base + 15] = [t, fl]
                    .into_iter()
                    .filter(|&k| patches[k].active)
                    .map(|k| {
                        let nrm = patches[k].frame.normal;
                        nrm.y.abs().atan2(nrm.z.abs())
                    })
                    .fold(0.0_f64, f64::max);
            }
            let (el, er) = self.excursions(ctx, own);
            o[2 * WHEEL_OUTPUTS.len()] = el;
            o[2 * WHEEL_OUTPUTS.len() + 1] = er;
        }
        Ok(())
    }

    /// Unloaded rails at their rest positions (on the designed gauge, or moved by the gauge
    /// irregularity at the wheelset's station).
    fn relaxed_state(&self, ctx: &EvalCtx<'_>, own: &mut [f64]) {
        let (y0, _) = self.rail_rest(ctx);
        own[..2].copy_from_slice(&y0);
    }

    /// Two-point contact where the net excursion is at (or beyond) the flange clearance,
    /// within [`INITIAL_MODE_TOLERANCE`]: a state taken from a run in two-point contact holds
    /// `e = y_fc` only to rounding, which may fall on either side.
    fn initial_mode(&self, ctx: &EvalCtx<'_>, own: &[f64]) -> u32 {
        let (el, er) = self.excursions(ctx, own);
        // a compliant flange's force is continuous at the clearance: no tolerance needed
        let tol = if self.p.flange_hertz.is_some() {
            0.0
        } else {
            INITIAL_MODE_TOLERANCE
        };
        let l = match self.p.geometry.flange_clearance(Side::Left) {
            Some(c) if el >= c - tol => WheelMode::TwoPoint,
            _ => WheelMode::Tread,
        };
        let r = match self.p.geometry.flange_clearance(Side::Right) {
            Some(c) if -er >= c - tol => WheelMode::TwoPoint,
            _ => WheelMode::Tread,
        };
        pack(l, r)
    }

    fn switches(&self, mode: u32) -> Vec<ElementSwitch> {
        let (guards, ng) = self.guards(mode);
        guards[..ng]
            .iter()
            .map(|&g| {
                let name = match g {
                    ContactGuard::Clearance(s) => {
                        format!("{} wheel reaches flange clearance", s.name())
                    }
                    ContactGuard::FlangeLoad(s) => {
                        format!("{} flange normal force falls to zero", s.name())
                    }
                    ContactGuard::TreadLoad(s) => {
                        format!("{} tread normal force falls to zero", s.name())
                    }
                    ContactGuard::ClearanceFromFlange(s) => {
                        format!("{} wheel returns to flange clearance", s.name())
                    }
                    ContactGuard::FlangeOpens(s) => format!(
                        "{} flange normal force falls to zero (compliant flange: the net \
                         excursion returns to the clearance)",
                        s.name()
                    ),
                    ContactGuard::Lift(s) => format!("{} wheel {LIFT_OFF} (lift-off)", s.name()),
                };
                ElementSwitch {
                    name,
                    direction: Direction::Falling,
                    tag: g.tag(),
                }
            })
            .collect()
    }

    fn transition(
        &self,
        ctx: &EvalCtx<'_>,
        mode: &mut u32,
        fired: &[usize],
        own: &mut [f64],
    ) -> Result<Transition, EvalError> {
        let (guards, ng) = self.guards(*mode);
        let guards = &guards[..ng];
        let (mut ml, mut mr) = wheel_modes(*mode);
        let mut state_changed = false;
        let mut notes = Vec::new();
        let y = ctx.bodies[self.body].q[1];
        for &f in fired {
            let Some(g) = guards.get(f) else { continue };
            match *g {
                ContactGuard::Clearance(s) if self.p.flange_hertz.is_some() => {
                    // compliant flange: its force grows from zero with the overlap, the rail
                    // keeps its own equation; no projection
                    if s == Side::Left {
                        ml = WheelMode::TwoPoint
                    } else {
                        mr = WheelMode::TwoPoint
                    }
                }
                ContactGuard::FlangeOpens(s) => {
                    if s == Side::Left {
                        ml = WheelMode::Tread
                    } else {
                        mr = WheelMode::Tread
                    }
                }
                ContactGuard::TreadLoad(s) if self.p.flange_hertz.is_some() => {
                    return Err(EvalError::Fatal(format!(
                        "{}: the {} wheel's tread unloads in two-point contact (the start of \
                         flange climb); the compliant flange contact does not follow a wheel \
                         running on its flange alone (the rigid one does)",
                        self.name,
                        s.name(),
                    )));
                }
                ContactGuard::Clearance(s) | ContactGuard::ClearanceFromFlange(s) => {
                    let c = self.p.geometry.flange_clearance(s).unwrap_or(0.0);
                    let i = if s == Side::Left { 0 } else { 1 };
                    // project the rail onto the two-point constraint y_w - y_rail = +-y_fc
                    let target = y - s.sign() * c;
                    notes.push(format!(
                        "{} rail projected by {:.3e} m",
                        s.name(),
                        target - own[i]
                    ));
                    own[i] = target;
                    state_changed = true;
                    if s == Side::Left {
                        ml = WheelMode::TwoPoint
                    } else {
                        mr = WheelMode::TwoPoint
                    }
                }
                ContactGuard::FlangeLoad(s) => {
                    // release at zero flange force: wheel and rail part at zero relative
                    // speed, so place the rail MODE_CHANGE_GAP clear of the flange (else
                    // rounding decides whether tread contact finds itself at the flange)
                    let c = self.p.geometry.flange_clearance(s).unwrap_or(0.0);
                    let i = if s == Side::Left { 0 } else { 1 };
                    own[i] = y - s.sign() * (c - MODE_CHANGE_GAP);
                    state_changed = true;
                    if s == Side::Left {
                        ml = WheelMode::Tread
                    } else {
                        mr = WheelMode::Tread
                    }
                }
                ContactGuard::TreadLoad(s) => {
                    // the tread lifts at zero tread force: start flange-only contact
                    // MODE_CHANGE_GAP beyond the clearance, for the same reason
                    let c = self.p.geometry.flange_clearance(s).unwrap_or(0.0);
                    let i = if s == Side::Left { 0 } else { 1 };
                    own[i] = y - s.sign() * (c + MODE_CHANGE_GAP);
                    state_changed = true;
                    if s == Side::Left {
                        ml = WheelMode::Flange
                    } else {
                        mr = WheelMode::Flange
                    }
                }
                ContactGuard::Lift(s) => {
                    return Err(EvalError::Limit(Box::new(ValidityLimit {
                        code: LIFT_OFF_LIMIT,
                        component: None,
                        message: format!(
                            "{}: the {} wheel {LIFT_OFF} (its normal force reaches zero: wheel \
                             lift, the onset of overturning or derailment); continuous \
                             wheel/rail contact is an assumption of this model, which cannot \
                             follow a wheel off its rail",
                            self.name,
                            s.name(),
                        ),
                    })));
                }
            }
        }
        let new = pack(ml, mr);
        let changed = new != *mode;
        *mode = new;
        Ok(Transition {
            mode_changed: changed,
            state_changed,
            note: if notes.is_empty() {
                None
            } else {
                Some(notes.join("; "))
            },
        })
    }

    fn mode_name(&self, mode: u32) -> String {
        let (l, r) = wheel_modes(mode);
        format!("L{} R{}", l.label(), r.label())
    }

    fn mode_class(&self, mode: u32) -> usize {
        let (l, r) = wheel_modes(mode);
        usize::from(l != WheelMode::Tread || r != WheelMode::Tread)
    }

    fn outputs(&self) -> Vec<OutputChannel> {
        contact_outputs()
    }
}

/// Tolerance (m) with which [`ConstraintElement::initial_mode`] counts a net excursion as at
/// the flange clearance: 0.1 nm, far above the rounding of a two-point state (about 1e-18 m)
/// and below [`MODE_CHANGE_GAP`], so a wheel just released from its flange starts on its tread.
pub const INITIAL_MODE_TOLERANCE: f64 = 1e-10;

/// Offset (m) by which the rail is placed clear of the flange when two-point contact ends at
/// zero flange force, or beyond the clearance when it turns into flange-only contact at zero
/// tread force. At both mode changes the guard of the new mode starts exactly at zero (the
/// net excursion equals the flange clearance) and its first-order look-ahead is zero too
/// (wheel and rail part at zero relative speed), so without an offset rounding decides
/// whether the new mode already demands the old one back (an endless event iteration at one
/// instant). 1 nm is far below every tolerance and changes the rail force by `k_r * 1 nm`.
pub const MODE_CHANGE_GAP: f64 = 1e-9;

#[cfg(test)]
mod tests {
    use super::Lu4;

    /// The factors solve a system that needs row exchanges (zero leading entry) to rounding:
    /// the residual `A x - b` of the solution is at rounding level, and a singular matrix is
    /// refused.
    #[test]
    fn lu4_solves_with_pivoting_and_refuses_singular() {
        let a = [
            [0.0, 2.0, 1.0, 0.0],
            [3.0, 1.0, 0.0, 1.0],
            [1.0, 0.0, 4.0, 2.0],
            [0.0, 1.0, 1.0, 5.0],
        ];
        let b = [1.0, -2.0, 0.5, 3.0];
        let x = Lu4::factor(a).unwrap().solve(b);
        for i in 0..4 {
            let ax: f64 = (0..4).map(|j| a[i][j] * x[j]).sum();
            assert!((ax - b[i]).abs() < 1e-14, "row {i}: {ax} vs {}", b[i]);
        }
        let mut s = a;
        s[3] = [3.0, 3.0, 1.0, 1.0]; // row 0 + row 1
        assert!(
            Lu4::factor(s).is_none() || {
                // rounding may leave a tiny pivot instead of zero; then the solution is huge
                let x = Lu4::factor(s).unwrap().solve(b);
                x.iter().any(|v| v.abs() > 1e12)
            }
        );
    }
}
