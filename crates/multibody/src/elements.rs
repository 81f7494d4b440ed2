//! The generic force elements, and their serde descriptions.
//!
//! Deflections of two-marker elements are measured in the station frame of the first marker's
//! body (axes x along the path, y lateral, z up; the body's own small rotation does not turn
//! the element's axes — linearised). The force on the second marker is
//! `F = preload - k (d - d0) - c d'` per axis and its reaction acts on the first marker.

use crate::body::{Dir, Marker, MarkerDef};
use crate::element::{
    apply_along, apply_force, apply_force_rel, apply_moment, force_partials, moment_partials,
    relative_along, BodyLoads, ElementSwitch, EvalCtx, ForceElement, LoadPartial, OutputChannel,
    Quantity, RelFrame, Wrt,
};
use crate::error::ModelError;
use crate::model::ModelBuilder;
use dycurv_hybrid::{Direction, EvalError};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

fn check(item: &str, field: &'static str, v: f64, nonneg: bool) -> Result<(), ModelError> {
    if !v.is_finite() {
        return Err(ModelError::InvalidParameter {
            item: item.into(),
            field,
            value: v,
            reason: "must be finite",
        });
    }
    if nonneg && v < 0.0 {
        return Err(ModelError::InvalidParameter {
            item: item.into(),
            field,
            value: v,
            reason: "must not be negative",
        });
    }
    Ok(())
}

/// Description of a generic force element (RON: `SpringDamper((name: "...", ...))`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ElementDef {
    /// Linear spring-damper per axis with preload.
    SpringDamper(SpringDamperDef),
    /// Six-axis bushing.
    Bushing(BushingDef),
    /// Rotational spring-damper about one axis.
    RotationalSpringDamper(RotationalDef),
    /// Coulomb friction with a linear viscous band.
    CoulombFriction(CoulombDef),
    /// Nonlinear spring from a force-deflection table.
    TableSpring(TableSpringDef),
    /// Bump stop with clearance.
    BumpStop(BumpStopDef),
    /// Spring-damper on a linear combination of coordinates.
    LinearCombination(LinearCombinationDef),
}

impl ElementDef {
    /// Build the element against the bodies already added to `b`.
    pub fn build(&self, b: &ModelBuilder) -> Result<Box<dyn ForceElement>, ModelError> {
        Ok(match self {
            ElementDef::SpringDamper(d) => Box::new(SpringDamper::new(d, b)?),
            ElementDef::Bushing(d) => Box::new(Bushing::new(d, b)?),
            ElementDef::RotationalSpringDamper(d) => Box::new(Bushing::rotational(d, b)?),
            ElementDef::CoulombFriction(d) => Box::new(Coulomb::new(d, b)?),
            ElementDef::TableSpring(d) => Box::new(TableSpring::new(d, b)?),
            ElementDef::BumpStop(d) => Box::new(BumpStop::new(d, b)?),
            ElementDef::LinearCombination(d) => Box::new(LinearCombination::new(d, b)?),
        })
    }

    /// The element's name.
    pub fn name(&self) -> &str {
        match self {
            ElementDef::SpringDamper(d) => &d.name,
            ElementDef::Bushing(d) => &d.name,
            ElementDef::RotationalSpringDamper(d) => &d.name,
            ElementDef::CoulombFriction(d) => &d.name,
            ElementDef::TableSpring(d) => &d.name,
            ElementDef::BumpStop(d) => &d.name,
            ElementDef::LinearCombination(d) => &d.name,
        }
    }

    /// The two bodies the element acts between (`from`, `to`); `None` for a linear
    /// combination, which acts on the coordinates of its terms.
    pub fn bodies(&self) -> Option<(&str, &str)> {
        match self {
            ElementDef::SpringDamper(d) => Some((&d.from.body, &d.to.body)),
            ElementDef::Bushing(d) => Some((&d.from.body, &d.to.body)),
            ElementDef::RotationalSpringDamper(d) => Some((&d.from, &d.to)),
            ElementDef::CoulombFriction(d) => Some((&d.from, &d.to)),
            ElementDef::TableSpring(d) => Some((&d.from.body, &d.to.body)),
            ElementDef::BumpStop(d) => Some((&d.from.body, &d.to.body)),
            ElementDef::LinearCombination(_) => None,
        }
    }
}

/// Linear spring-damper per axis with preload, between two markers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringDamperDef {
    /// Name.
    pub name: String,
    /// First marker (reaction side; its body's station frame gives the axes).
    pub from: MarkerDef,
    /// Second marker.
    pub to: MarkerDef,
    /// Stiffness per axis (N/m).
    #[serde(default)]
    pub k: [f64; 3],
    /// Damping per axis (N s/m).
    #[serde(default)]
    pub c: [f64; 3],
    /// Force on `to` at zero deflection (N).
    #[serde(default)]
    pub preload: [f64; 3],
    /// Deflection at which the spring is relaxed, relative to the nominal geometry (m).
    #[serde(default)]
    pub d0: [f64; 3],
}

/// Built spring-damper.
pub struct SpringDamper {
    name: String,
    a: Marker,
    b: Marker,
    k: [f64; 3],
    c: [f64; 3],
    preload: [f64; 3],
    d0: Vector3<f64>,
    nominal: Vector3<f64>,
}

impl SpringDamper {
    /// Build from its description.
    pub fn new(d: &SpringDamperDef, b: &ModelBuilder) -> Result<Self, ModelError> {
        for i in 0..3 {
            check(&d.name, ["k.x", "k.y", "k.z"][i], d.k[i], true)?;
            check(&d.name, ["c.x", "c.y", "c.z"][i], d.c[i], true)?;
            check(
                &d.name,
                ["preload.x", "preload.y", "preload.z"][i],
                d.preload[i],
                false,
            )?;
            check(&d.name, ["d0.x", "d0.y", "d0.z"][i], d.d0[i], false)?;
        }
        let a = b.marker(&d.name, &d.from)?;
        let m = b.marker(&d.name, &d.to)?;
        let nominal = nominal_offset(b, &a, &m);
        Ok(SpringDamper {
            name: d.name.clone(),
            a,
            b: m,
            k: d.k,
            c: d.c,
            preload: d.preload,
            d0: Vector3::from(d.d0),
            nominal,
        })
    }

    /// A spring-damper without stiffness or damping, used by other elements to measure the
    /// deflection between two markers.
    fn measuring(
        name: &str,
        from: &MarkerDef,
        to: &MarkerDef,
        b: &ModelBuilder,
    ) -> Result<Self, ModelError> {
        Self::new(
            &SpringDamperDef {
                name: name.to_string(),
                from: from.clone(),
                to: to.clone(),
                k: [0.0; 3],
                c: [0.0; 3],
                preload: [0.0; 3],
                d0: [0.0; 3],
            },
            b,
        )
    }

    /// Pose of the `to` marker's station frame in the `from` marker's (`None` on one body).
    #[inline]
    fn rel_frame(&self, ctx: &EvalCtx<'_>) -> Option<RelFrame> {
        (self.b.body != self.a.body).then(|| ctx.rel(self.a.body, self.b.body))
    }

    fn deflection(&self, ctx: &EvalCtx<'_>) -> (Vector3<f64>, Vector3<f64>) {
        self.deflection_rel(ctx, self.rel_frame(ctx).as_ref())
    }

    fn force(&self, ctx: &EvalCtx<'_>) -> (Vector3<f64>, Vector3<f64>) {
        self.force_rel(ctx, self.rel_frame(ctx).as_ref())
    }

    /// Deflection and its rate with the stations' relative frame `rf` from
    /// [`SpringDamper::rel_frame`].
    #[inline]
    fn deflection_rel(
        &self,
        ctx: &EvalCtx<'_>,
        rf: Option<&RelFrame>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (pa, va) = ctx.marker_local(&self.a);
        let (pb, vb) = match rf {
            None => ctx.marker_local(&self.b),
            Some(rf) => ctx.marker_in_rel(&self.b, rf),
        };
        (pb - pa - self.nominal, vb - va)
    }

    /// Force on the `to` marker (frame of the `from` body) and the deflection, with `rf` from
    /// [`SpringDamper::rel_frame`].
    #[inline]
    fn force_rel(&self, ctx: &EvalCtx<'_>, rf: Option<&RelFrame>) -> (Vector3<f64>, Vector3<f64>) {
        let (d, dd) = self.deflection_rel(ctx, rf);
        let mut fo = Vector3::zeros();
        for i in 0..3 {
            fo[i] = self.preload[i] - self.k[i] * (d[i] - self.d0[i]) - self.c[i] * dd[i];
        }
        (fo, d)
    }
}

impl SpringDamper {
    /// Append the exact partials of this element's loads (linear in the deflection and its rate
    /// under the linearised kinematics): for every direction of both markers' bodies, the change
    /// of the deflection through [`EvalCtx::marker_in_partials`], times `-k` and `-c`, applied
    /// at both markers like [`apply_force`].
    fn push_load_partials(&self, ctx: &EvalCtx<'_>, out: &mut Vec<LoadPartial>) {
        let fr = self.a.body;
        let k = Vector3::from(self.k);
        let c = Vector3::from(self.c);
        if k == Vector3::zeros() && c == Vector3::zeros() {
            return;
        }
        for (m, sign) in [(&self.b, 1.0), (&self.a, -1.0)] {
            for d in Dir::ALL {
                let (gp, gvq, gvv) = ctx.marker_in_partials(m, fr, d);
                // force on `to` per unit q_d and per unit v_d
                let dfq = -(k.component_mul(&gp) + c.component_mul(&gvq)) * sign;
                let dfv = -c.component_mul(&gvv) * sign;
                for (df, wrt) in [(dfq, Wrt::Position), (dfv, Wrt::Velocity)] {
                    if df == Vector3::zeros() {
                        continue;
                    }
                    force_partials(out, ctx, &self.b, fr, df, m.body, d, wrt);
                    force_partials(out, ctx, &self.a, fr, -df, m.body, d, wrt);
                }
            }
        }
    }
}

/// Nominal (undeflected) offset between two markers: the difference of their station offsets
/// along x and of their positions relative to the centres of mass, at zero motion on a
/// straight path. Springs are relaxed (apart from preload) in that configuration.
fn nominal_offset(b: &ModelBuilder, a: &Marker, m: &Marker) -> Vector3<f64> {
    let ba = &b.bodies()[a.body];
    let bm = &b.bodies()[m.body];
    Vector3::new(
        (bm.station - ba.station) + m.pos[0] - a.pos[0],
        m.pos[1] - a.pos[1],
        (bm.height + m.pos[2]) - (ba.height + a.pos[2]),
    )
}

/// The moment of a preload `p` (components in the station frame of marker `m`'s body) from
/// its arm turning with the body: `(w x r) x p`, `w` the body's small rotation and `r` the
/// marker's offset. The forces proportional to a deflection act at the nominal arm (their
/// change of arm is of second order), but a preload is finite at zero deflection, and the
/// turning of its arm is the first-order geometric stiffness of a carried weight: the
/// destabilising roll moment of a carbody whose weight rests on springs below its centre of
/// mass, which a static or modal result needs (lower sway).
#[inline]
fn preload_turning_moment(loads: &mut [BodyLoads], ctx: &EvalCtx<'_>, m: &Marker, p: Vector3<f64>) {
    let q = &ctx.bodies[m.body].q;
    let w = Vector3::new(q[3], q[4], q[5]);
    let r = Vector3::new(m.pos[0], m.pos[1], m.pos[2]);
    let mo = w.cross(&r).cross(&p);
    let l = &mut loads[m.body].f;
    l[3] += mo.x;
    l[4] += mo.y;
    l[5] += mo.z;
}

impl ForceElement for SpringDamper {
    fn name(&self) -> &str {
        &self.name
    }
    fn eval(
        &self,
        ctx: &EvalCtx<'_>,
        _mode: u32,
        loads: &mut [BodyLoads],
    ) -> Result<(), EvalError> {
        // the relative frame of the two stations, formed once for the deflection and the force
        let rf = self.rel_frame(ctx);
        let (f, _) = self.force_rel(ctx, rf.as_ref());
        apply_force_rel(loads, &self.b, rf.as_ref(), f);
        apply_force_rel(loads, &self.a, None, -f);
        if self.preload != [0.0; 3] {
            let p = Vector3::from(self.preload);
            let pb = match &rf {
                Some(rf) => rf.rotate_back(p),
                None => p,
            };
            preload_turning_moment(loads, ctx, &self.b, pb);
            preload_turning_moment(loads, ctx, &self.a, -p);
        }
        Ok(())
    }
    fn outputs(&self) -> Vec<OutputChannel> {
        ["fx", "fy", "fz", "dx", "dy", "dz"]
            .iter()
            .enumerate()
            .map(|(i, n)| {
                OutputChannel::new(
                    *n,
                    if i < 3 {
                        Quantity::Force
                    } else {
                        Quantity::Length
                    },
                )
            })
            .collect()
    }
    fn output_values(&self, ctx: &EvalCtx<'_>, _mode: u32, out: &mut [f64]) {
        let (f, d) = self.force(ctx);
        out[..3].copy_from_slice(f.as_slice());
        out[3..6].copy_from_slice(d.as_slice());
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn load_partials(&self, ctx: &EvalCtx<'_>, _mode: u32, out: &mut Vec<LoadPartial>) -> bool {
        self.push_load_partials(ctx, out);
        true
    }
}

/// Six-axis bushing between two markers: translational and rotational stiffness and damping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BushingDef {
    /// Name.
    pub name: String,
    /// First marker (reaction side).
    pub from: MarkerDef,
    /// Second marker.
    pub to: MarkerDef,
    /// Translational stiffness per axis (N/m).
    #[serde(default)]
    pub k: [f64; 3],
    /// Translational damping per axis (N s/m).
    #[serde(default)]
    pub c: [f64; 3],
    /// Rotational stiffness about x, y, z (N m/rad).
    #[serde(default)]
    pub k_rot: [f64; 3],
    /// Rotational damping (N m s/rad).
    #[serde(default)]
    pub c_rot: [f64; 3],
}

/// Rotational spring-damper about one axis between two bodies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationalDef {
    /// Name.
    pub name: String,
    /// First body (reaction side).
    pub from: String,
    /// Second body.
    pub to: String,
    /// Axis: `Roll`, `Pitch` or `Yaw`.
    pub axis: Dir,
    /// Stiffness (N m/rad).
    #[serde(default)]
    pub k: f64,
    /// Damping (N m s/rad).
    #[serde(default)]
    pub c: f64,
}

/// Built bushing (also the rotational spring-damper).
pub struct Bushing {
    trans: SpringDamper,
    k_rot: [f64; 3],
    c_rot: [f64; 3],
}

impl Bushing {
    /// Build from its description.
    pub fn new(d: &BushingDef, b: &ModelBuilder) -> Result<Self, ModelError> {
        for i in 0..3 {
            check(
                &d.name,
                ["k_rot.x", "k_rot.y", "k_rot.z"][i],
                d.k_rot[i],
                true,
            )?;
            check(
                &d.name,
                ["c_rot.x", "c_rot.y", "c_rot.z"][i],
                d.c_rot[i],
                true,
            )?;
        }
        let trans = SpringDamper::new(
            &SpringDamperDef {
                name: d.name.clone(),
                from: d.from.clone(),
                to: d.to.clone(),
                k: d.k,
                c: d.c,
                preload: [0.0; 3],
                d0: [0.0; 3],
            },
            b,
        )?;
        Ok(Bushing {
            trans,
            k_rot: d.k_rot,
            c_rot: d.c_rot,
        })
    }

    /// Build a rotational spring-damper about one axis.
    pub fn rotational(d: &RotationalDef, b: &ModelBuilder) -> Result<Self, ModelError> {
        if !d.axis.is_rotation() {
            return Err(ModelError::Structure {
                item: d.name.clone(),
                reason: "axis must be Roll, Pitch or Yaw".into(),
            });
        }
        let mut k_rot = [0.0; 3];
        let mut c_rot = [0.0; 3];
        k_rot[d.axis.index() - 3] = d.k;
        c_rot[d.axis.index() - 3] = d.c;
        Self::new(
            &BushingDef {
                name: d.name.clone(),
                from: MarkerDef {
                    body: d.from.clone(),
                    pos: [0.0; 3],
                },
                to: MarkerDef {
                    body: d.to.clone(),
                    pos: [0.0; 3],
                },
                k: [0.0; 3],
                c: [0.0; 3],
                k_rot,
                c_rot,
            },
            b,
        )
    }

    fn moment(&self, ctx: &EvalCtx<'_>) -> Vector3<f64> {
        let f = self.trans.a.body;
        let (wa, wda) = ctx.rotation_in(self.trans.a.body, f);
        let (wb, wdb) = ctx.rotation_in(self.trans.b.body, f);
        let (dw, dwd) = (wb - wa, wdb - wda);
        Vector3::new(
            -self.k_rot[0] * dw.x - self.c_rot[0] * dwd.x,
            -self.k_rot[1] * dw.y - self.c_rot[1] * dwd.y,
            -self.k_rot[2] * dw.z - self.c_rot[2] * dwd.z,
        )
    }
}

impl ForceElement for Bushing {
    fn name(&self) -> &str {
        &self.trans.name
    }
    fn eval(&self, ctx: &EvalCtx<'_>, mode: u32, loads: &mut [BodyLoads]) -> Result<(), EvalError> {
        self.trans.eval(ctx, mode, loads)?;
        let m = self.moment(ctx);
        let f = self.trans.a.body;
        apply_moment(loads, ctx, self.trans.b.body, f, m);
        apply_moment(loads, ctx, self.trans.a.body, f, -m);
        Ok(())
    }
    fn outputs(&self) -> Vec<OutputChannel> {
        let mut o = self.trans.outputs();
        o.extend(
            ["mx", "my", "mz"]
                .iter()
                .map(|n| OutputChannel::new(*n, Quantity::Moment)),
        );
        o
    }
    fn output_values(&self, ctx: &EvalCtx<'_>, mode: u32, out: &mut [f64]) {
        self.trans.output_values(ctx, mode, &mut out[..6]);
        out[6..9].copy_from_slice(self.moment(ctx).as_slice());
    }
    fn is_linear(&self) -> bool {
        true
    }
    /// Exact: the translational part as [`SpringDamper`]; the moment
    /// `-k_rot (w_b - w_a) - c_rot (w_b' - w_a')` depends on the rotations of the two bodies
    /// with unit weight ([`EvalCtx::rotation_in`] adds only path terms), applied like
    /// [`apply_moment`].
    fn load_partials(&self, ctx: &EvalCtx<'_>, _mode: u32, out: &mut Vec<LoadPartial>) -> bool {
        self.trans.push_load_partials(ctx, out);
        let fr = self.trans.a.body;
        let (a, b) = (self.trans.a.body, self.trans.b.body);
        if a == b {
            // the relative rotation of a body with itself is zero
            return true;
        }
        for (body, sign) in [(b, 1.0), (a, -1.0)] {
            for (k, d) in [Dir::Roll, Dir::Pitch, Dir::Yaw].into_iter().enumerate() {
                for (g, wrt) in [
                    (self.k_rot[k], Wrt::Position),
                    (self.c_rot[k], Wrt::Velocity),
                ] {
                    if g == 0.0 {
                        continue;
                    }
                    let mut dm = Vector3::zeros();
                    dm[k] = -g * sign;
                    moment_partials(out, ctx, b, fr, dm, body, d, wrt);
                    moment_partials(out, ctx, a, fr, -dm, body, d, wrt);
                }
            }
        }
        true
    }
}

/// Names of the breakaway switches of the friction elements ([`CoulombFriction`] in its band
/// mode, [`crate::SpringSlider`] sticking): the friction reaches `+T_o`, resp. `-T_o`.
pub const REACHES_BREAKAWAY: [&str; 2] = ["reaches +breakaway", "reaches -breakaway"];

/// Coulomb friction (force along or torque about one axis) with a linear viscous band at the
/// origin (report eq. B-29): `T = k_o w` for `|w| < T_o / k_o`, `T = T_o sign(w)` beyond, where
/// `w` is the relative rate of `to` with respect to `from`; the torque on `to` is `-T`.
///
/// With `locate_kinks` (default) the element has three modes (band, saturated positive,
/// saturated negative) and its two kinks are switching functions, so an event-locating solver
/// stops exactly at them; each mode's law is extended smoothly across its kinks. Without it, the
/// piecewise law is evaluated directly in one mode (the 1983 fixed-step practice).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoulombDef {
    /// Name.
    pub name: String,
    /// First body (reaction side).
    pub from: String,
    /// Second body.
    pub to: String,
    /// Axis: a rotation (`Roll`, `Pitch`, `Yaw`) for a torque, or `X`, `Y`, `Z` for a force
    /// between the centres of mass.
    pub axis: Dir,
    /// Breakaway value `T_o` (N m or N), > 0.
    pub breakaway: f64,
    /// Band slope `k_o` (N m s/rad or N s/m), > 0.
    pub band_slope: f64,
    /// Expose the kinks as switching functions.
    #[serde(default = "yes")]
    pub locate_kinks: bool,
    /// Which relative rate the friction acts on (default: the exact one).
    #[serde(default)]
    pub rate: RelativeRate,
}

fn yes() -> bool {
    true
}

/// The relative rate `w` a friction element acts on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum RelativeRate {
    /// The exact relative rate of the two bodies, including the relative turning of their
    /// stations' path frames (`V (kappa_to - kappa_from)` for a yaw element on a path whose
    /// curvature differs between the two stations, as in a transition spiral).
    #[default]
    Exact,
    /// The difference of the two bodies' own coordinate rates, each measured in its own
    /// station frame: the relative turning of the frames is left out. On a path of constant
    /// curvature, and on straight track, this equals `Exact`; it differs where the curvature
    /// changes between the two stations. A named approximation (a reading of the DYCURV
    /// report's centre-plate law, whose text speaks of "truck and carbody yaw rates"), not
    /// physics: it is offered to reproduce that reading, not as a default.
    OwnFrames,
}

/// Built Coulomb element.
pub struct Coulomb {
    name: String,
    from: usize,
    to: usize,
    axis: Dir,
    t0: f64,
    k0: f64,
    locate: bool,
    own_frames: bool,
}

const BAND: u32 = 0;
const SAT_POS: u32 = 1;
const SAT_NEG: u32 = 2;

impl Coulomb {
    /// Build from its description.
    pub fn new(d: &CoulombDef, b: &ModelBuilder) -> Result<Self, ModelError> {
        for (f, v) in [("breakaway", d.breakaway), ("band_slope", d.band_slope)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ModelError::InvalidParameter {
                    item: d.name.clone(),
                    field: f,
                    value: v,
                    reason: "must be positive and finite",
                });
            }
        }
        let from = b
            .body_index(&d.from)
            .ok_or_else(|| ModelError::UnknownBody {
                item: d.name.clone(),
                body: d.from.clone(),
            })?;
        let to = b.body_index(&d.to).ok_or_else(|| ModelError::UnknownBody {
            item: d.name.clone(),
            body: d.to.clone(),
        })?;
        Ok(Coulomb {
            name: d.name.clone(),
            from,
            to,
            axis: d.axis,
            t0: d.breakaway,
            k0: d.band_slope,
            locate: d.locate_kinks,
            own_frames: d.rate == RelativeRate::OwnFrames,
        })
    }

    /// Relative rate `w` of `to` with respect to `from` (see [`RelativeRate`]).
    pub fn rate(&self, ctx: &EvalCtx<'_>) -> f64 {
        if self.own_frames {
            let i = self.axis.index();
            return ctx.bodies[self.to].v[i] - ctx.bodies[self.from].v[i];
        }
        relative_along(ctx, self.from, self.to, self.axis).1
    }

    /// Friction value `T(w)` in `mode` (in the single-mode variant, the piecewise law).
    pub fn law(&self, w: f64, mode: u32) -> f64 {
        if !self.locate {
            return (self.k0 * w).clamp(-self.t0, self.t0);
        }
        match mode {
            SAT_POS => self.t0,
            SAT_NEG => -self.t0,
            _ => self.k0 * w,
        }
    }

    fn band(&self) -> f64 {
        self.t0 / self.k0
    }
}

impl ForceElement for Coulomb {
    fn name(&self) -> &str {
        &self.name
    }
    fn eval(&self, ctx: &EvalCtx<'_>, mode: u32, loads: &mut [BodyLoads]) -> Result<(), EvalError> {
        let w = self.rate(ctx);
        let t = self.law(w, mode);
        apply_along(loads, ctx, self.from, self.to, self.axis, t);
        Ok(())
    }
    fn initial_mode(&self, ctx: &EvalCtx<'_>) -> u32 {
        let w = self.rate(ctx);
        if !self.locate || w.abs() < self.band() {
            BAND
        } else if w > 0.0 {
            SAT_POS
        } else {
            SAT_NEG
        }
    }
    fn switches(&self, mode: u32) -> Vec<ElementSwitch> {
        if !self.locate {
            return Vec::new();
        }
        let s = |n: &str| ElementSwitch {
            name: n.into(),
            direction: Direction::Falling,
            tag: 0,
        };
        match mode {
            BAND => vec![s(REACHES_BREAKAWAY[0]), s(REACHES_BREAKAWAY[1])],
            SAT_POS => vec![s("re-enters band from +")],
            _ => vec![s("re-enters band from -")],
        }
    }
    fn switch_values(&self, ctx: &EvalCtx<'_>, mode: u32, out: &mut [f64]) {
        if !self.locate {
            return;
        }
        let w = self.rate(ctx);
        let b = self.band();
        match mode {
            BAND => {
                out[0] = b - w;
                out[1] = w + b;
            }
            SAT_POS => out[0] = w - b,
            _ => out[0] = -b - w,
        }
    }
    fn next_mode(&self, mode: u32, fired: usize) -> u32 {
        match (mode, fired) {
            (BAND, 0) => SAT_POS,
            (BAND, _) => SAT_NEG,
            _ => BAND,
        }
    }
    fn mode_name(&self, mode: u32) -> String {
        if !self.locate {
            return String::new();
        }
        match mode {
            BAND => "band",
            SAT_POS => "slip+",
            _ => "slip-",
        }
        .into()
    }
    fn outputs(&self) -> Vec<OutputChannel> {
        let q = if self.axis.is_rotation() {
            (Quantity::Moment, Quantity::AngularRate)
        } else {
            (Quantity::Force, Quantity::Speed)
        };
        vec![
            OutputChannel::new("friction", q.0),
            OutputChannel::new("rate", q.1),
        ]
    }
    fn output_values(&self, ctx: &EvalCtx<'_>, mode: u32, out: &mut [f64]) {
        let w = self.rate(ctx);
        out[0] = self.law(w, mode);
        out[1] = w;
    }
}

/// Nonlinear spring along one axis between two markers, force from a deflection table with
/// monotone piecewise-cubic (Fritsch–Carlson) interpolation; beyond the table the end slope
/// continues linearly (stated, not clamped). Optional linear damping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableSpringDef {
    /// Name.
    pub name: String,
    /// First marker (reaction side).
    pub from: MarkerDef,
    /// Second marker.
    pub to: MarkerDef,
    /// Axis (`X`, `Y` or `Z`).
    pub axis: Dir,
    /// Deflections (m), strictly increasing, at least two.
    pub deflection: Vec<f64>,
    /// Restoring force on `to` at each deflection (N): the force is `-table(d)`.
    pub force: Vec<f64>,
    /// Linear damping (N s/m).
    #[serde(default)]
    pub c: f64,
}

/// Monotone cubic interpolant (Fritsch–Carlson), linear extrapolation with end slopes.
#[derive(Debug, Clone, PartialEq)]
pub struct MonotoneCubic {
    x: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
}

impl MonotoneCubic {
    /// Build; `x` strictly increasing, at least two points, all finite.
    pub fn new(item: &str, x: &[f64], y: &[f64]) -> Result<Self, ModelError> {
        if x.len() != y.len() || x.len() < 2 {
            return Err(ModelError::Structure {
                item: item.into(),
                reason: format!(
                    "table needs at least two (x, y) pairs of equal length, got {} and {}",
                    x.len(),
                    y.len()
                ),
            });
        }
        for w in x.windows(2) {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(ModelError::InvalidParameter {
                    item: item.into(),
                    field: "deflection",
                    value: w[1],
                    reason: "table abscissae must be strictly increasing",
                });
            }
        }
        for v in x.iter().chain(y.iter()) {
            check(item, "table", *v, false)?;
        }
        let n = x.len();
        let d: Vec<f64> = (0..n - 1)
            .map(|i| (y[i + 1] - y[i]) / (x[i + 1] - x[i]))
            .collect();
        let mut m = vec![0.0; n];
        m[0] = d[0];
        m[n - 1] = d[n - 2];
        for i in 1..n - 1 {
            m[i] = if d[i - 1] * d[i] <= 0.0 {
                0.0
            } else {
                (d[i - 1] + d[i]) / 2.0
            };
        }
        for i in 0..n - 1 {
            if d[i] == 0.0 {
                m[i] = 0.0;
                m[i + 1] = 0.0;
                continue;
            }
            let a = m[i] / d[i];
            let b = m[i + 1] / d[i];
            let s = a * a + b * b;
            if s > 9.0 {
                let t = 3.0 / s.sqrt();
                m[i] = t * a * d[i];
                m[i + 1] = t * b * d[i];
            }
        }
        Ok(MonotoneCubic {
            x: x.to_vec(),
            y: y.to_vec(),
            m,
        })
    }

    /// Value and slope at `t`.
    pub fn eval(&self, t: f64) -> (f64, f64) {
        let n = self.x.len();
        if t <= self.x[0] {
            return (self.y[0] + self.m[0] * (t - self.x[0]), self.m[0]);
        }
        if t >= self.x[n - 1] {
            return (
                self.y[n - 1] + self.m[n - 1] * (t - self.x[n - 1]),
                self.m[n - 1],
            );
        }
        let i = match self.x.binary_search_by(|v| v.total_cmp(&t)) {
            Ok(i) => i.min(n - 2),
            Err(i) => i - 1,
        };
        let h = self.x[i + 1] - self.x[i];
        let s = (t - self.x[i]) / h;
        let (h00, h10, h01, h11) = (
            (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s),
            s * (1.0 - s) * (1.0 - s),
            s * s * (3.0 - 2.0 * s),
            s * s * (s - 1.0),
        );
        let v =
            h00 * self.y[i] + h10 * h * self.m[i] + h01 * self.y[i + 1] + h11 * h * self.m[i + 1];
        let dv = (6.0 * s * s - 6.0 * s) / h * self.y[i]
            + (3.0 * s * s - 4.0 * s + 1.0) * self.m[i]
            + (6.0 * s - 6.0 * s * s) / h * self.y[i + 1]
            + (3.0 * s * s - 2.0 * s) * self.m[i + 1];
        (v, dv)
    }
}

/// Built table spring.
pub struct TableSpring {
    base: SpringDamper,
    axis: usize,
    table: MonotoneCubic,
    c: f64,
}

impl TableSpring {
    /// Build from its description.
    pub fn new(d: &TableSpringDef, b: &ModelBuilder) -> Result<Self, ModelError> {
        if d.axis.is_rotation() {
            return Err(ModelError::Structure {
                item: d.name.clone(),
                reason: "axis must be X, Y or Z".into(),
            });
        }
        check(&d.name, "c", d.c, true)?;
        let table = MonotoneCubic::new(&d.name, &d.deflection, &d.force)?;
        let base = SpringDamper::measuring(&d.name, &d.from, &d.to, b)?;
        Ok(TableSpring {
            base,
            axis: d.axis.index(),
            table,
            c: d.c,
        })
    }

    fn force(&self, ctx: &EvalCtx<'_>) -> (f64, f64) {
        let (d, dd) = self.base.deflection(ctx);
        let (f, _) = self.table.eval(d[self.axis]);
        (-f - self.c * dd[self.axis], d[self.axis])
    }
}

impl ForceElement for TableSpring {
    fn name(&self) -> &str {
        &self.base.name
    }
    fn eval(
        &self,
        ctx: &EvalCtx<'_>,
        _mode: u32,
        loads: &mut [BodyLoads],
    ) -> Result<(), EvalError> {
        let (f, _) = self.force(ctx);
        let mut v = Vector3::zeros();
        v[self.axis] = f;
        let fr = self.base.a.body;
        apply_force(loads, ctx, &self.base.b, fr, v);
        apply_force(loads, ctx, &self.base.a, fr, -v);
        Ok(())
    }
    fn outputs(&self) -> Vec<OutputChannel> {
        vec![
            OutputChannel::new("force", Quantity::Force),
            OutputChannel::new("deflection", Quantity::Length),
        ]
    }
    fn output_values(&self, ctx: &EvalCtx<'_>, _mode: u32, out: &mut [f64]) {
        let (f, d) = self.force(ctx);
        out[0] = f;
        out[1] = d;
    }
}

/// Bump stop along one axis: free within `±clearance`, linear spring (and damper) beyond.
/// The two contact kinks are switching functions (modes free / contact + / contact -).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BumpStopDef {
    /// Name.
    pub name: String,
    /// First marker (reaction side).
    pub from: MarkerDef,
    /// Second marker.
    pub to: MarkerDef,
    /// Axis (`X`, `Y` or `Z`).
    pub axis: Dir,
    /// Clearance (m), >= 0.
    pub clearance: f64,
    /// Contact stiffness (N/m), > 0.
    pub k: f64,
    /// Contact damping (N s/m), acting only in contact.
    #[serde(default)]
    pub c: f64,
}

/// Built bump stop.
pub struct BumpStop {
    base: SpringDamper,
    axis: usize,
    gap: f64,
    k: f64,
    c: f64,
}

impl BumpStop {
    /// Build from its description.
    pub fn new(d: &BumpStopDef, b: &ModelBuilder) -> Result<Self, ModelError> {
        if d.axis.is_rotation() {
            return Err(ModelError::Structure {
                item: d.name.clone(),
                reason: "axis must be X, Y or Z".into(),
            });
        }
        check(&d.name, "clearance", d.clearance, true)?;
        check(&d.name, "c", d.c, true)?;
        if !(d.k.is_finite() && d.k > 0.0) {
            return Err(ModelError::InvalidParameter {
                item: d.name.clone(),
                field: "k",
                value: d.k,
                reason: "must be positive and finite",
            });
        }
        let base = SpringDamper::measuring(&d.name, &d.from, &d.to, b)?;
        Ok(BumpStop {
            base,
            axis: d.axis.index(),
            gap: d.clearance,
            k: d.k,
            c: d.c,
        })
    }

    fn force(&self, ctx: &EvalCtx<'_>, mode: u32) -> (f64, f64) {
        let (d, dd) = self.base.deflection(ctx);
        let (x, v) = (d[self.axis], dd[self.axis]);
        let f = match mode {
            1 => -self.k * (x - self.gap) - self.c * v,
            2 => -self.k * (x + self.gap) - self.c * v,
            _ => 0.0,
        };
        (f, x)
    }
}

impl ForceElement for BumpStop {
    fn name(&self) -> &str {
        &self.base.name
    }
    fn eval(&self, ctx: &EvalCtx<'_>, mode: u32, loads: &mut [BodyLoads]) -> Result<(), EvalError> {
        let (f, _) = self.force(ctx, mode);
        let mut v = Vector3::zeros();
        v[self.axis] = f;
        let fr = self.base.a.body;
        apply_force(loads, ctx, &self.base.b, fr, v);
        apply_force(loads, ctx, &self.base.a, fr, -v);
        Ok(())
    }
    fn initial_mode(&self, ctx: &EvalCtx<'_>) -> u32 {
        let (d, _) = self.base.deflection(ctx);
        let x = d[self.axis];
        if x > self.gap {
            1
        } else if x < -self.gap {
            2
        } else {
            0
        }
    }
    fn switches(&self, mode: u32) -> Vec<ElementSwitch> {
        let s = |n: &str| ElementSwitch {
            name: n.into(),
            direction: Direction::Falling,
            tag: 0,
        };
        match mode {
            0 => vec![s("closes +"), s("closes -")],
            1 => vec![s("opens +")],
            _ => vec![s("opens -")],
        }
    }
    fn switch_values(&self, ctx: &EvalCtx<'_>, mode: u32, out: &mut [f64]) {
        let (d, _) = self.base.deflection(ctx);
        let x = d[self.axis];
        match mode {
            0 => {
                out[0] = self.gap - x;
                out[1] = x + self.gap;
            }
            1 => out[0] = x - self.gap,
            _ => out[0] = -self.gap - x,
        }
    }
    fn next_mode(&self, mode: u32, fired: usize) -> u32 {
        match (mode, fired) {
            (0, 0) => 1,
            (0, _) => 2,
            _ => 0,
        }
    }
    fn mode_name(&self, mode: u32) -> String {
        ["free", "contact+", "contact-"][mode.min(2) as usize].into()
    }
    fn outputs(&self) -> Vec<OutputChannel> {
        vec![
            OutputChannel::new("force", Quantity::Force),
            OutputChannel::new("deflection", Quantity::Length),
        ]
    }
    fn output_values(&self, ctx: &EvalCtx<'_>, mode: u32, out: &mut [f64]) {
        let (f, x) = self.force(ctx, mode);
        out[0] = f;
        out[1] = x;
    }
}

/// One term of a linear combination: `coef * q(body, dir)`, the coordinate expressed in the
/// combination's reference frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CombinationTerm {
    /// Body name.
    pub body: String,
    /// Direction.
    pub dir: Dir,
    /// Coefficient (1/m for translations when the deflection is an angle, etc.).
    pub coef: f64,
}

/// Spring-damper acting on the generalised deflection `delta = sum c_i q_i + d0`, each `q_i`
/// expressed in the station frame of the reference body `frame` (yaw adds the relative path
/// heading, roll the relative bank, lateral the path's lateral offset between the stations).
/// The generalised force `Q = -k delta - c delta'` is applied by virtual work: `Q_i += c_i Q`.
/// This is the building block of interaxle bending/shear springs and steering linkages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearCombinationDef {
    /// Name.
    pub name: String,
    /// Reference body whose station frame the coordinates are expressed in.
    pub frame: String,
    /// Terms.
    pub terms: Vec<CombinationTerm>,
    /// Constant offset `d0`.
    #[serde(default)]
    pub d0: f64,
    /// Stiffness (units of the generalised force per unit deflection).
    #[serde(default)]
    pub k: f64,
    /// Damping.
    #[serde(default)]
    pub c: f64,
}

/// Built linear combination.
pub struct LinearCombination {
    name: String,
    frame: usize,
    terms: Vec<(usize, Dir, f64)>,
    d0: f64,
    k: f64,
    c: f64,
}

impl LinearCombination {
    /// Build from its description.
    pub fn new(d: &LinearCombinationDef, b: &ModelBuilder) -> Result<Self, ModelError> {
        check(&d.name, "k", d.k, true)?;
        check(&d.name, "c", d.c, true)?;
        check(&d.name, "d0", d.d0, false)?;
        let frame = b
            .body_index(&d.frame)
            .ok_or_else(|| ModelError::UnknownBody {
                item: d.name.clone(),
                body: d.frame.clone(),
            })?;
        let mut terms = Vec::new();
        for t in &d.terms {
            check(&d.name, "terms.coef", t.coef, false)?;
            let i = b
                .body_index(&t.body)
                .ok_or_else(|| ModelError::UnknownBody {
                    item: d.name.clone(),
                    body: t.body.clone(),
                })?;
            if t.dir == Dir::X || t.dir == Dir::Pitch {
                return Err(ModelError::Structure {
                    item: d.name.clone(),
                    reason: "terms support Y, Z, Roll and Yaw".into(),
                });
            }
            terms.push((i, t.dir, t.coef));
        }
        if terms.is_empty() {
            return Err(ModelError::Structure {
                item: d.name.clone(),
                reason: "no terms".into(),
            });
        }
        Ok(LinearCombination {
            name: d.name.clone(),
            frame,
            terms,
            d0: d.d0,
            k: d.k,
            c: d.c,
        })
    }

    /// Generalised deflection and its rate.
    pub fn deflection(&self, ctx: &EvalCtx<'_>) -> (f64, f64) {
        let (mut q, mut v) = (self.d0, 0.0);
        for &(b, d, coef) in &self.terms {
            let (qi, vi) = coordinate_in(ctx, b, d, self.frame);
            q += coef * qi;
            v += coef * vi;
        }
        (q, v)
    }
}

/// Coordinate `dir` of body `b` expressed in the station frame of body `frame` (position of the
/// centre of mass for translations, rotation for rotations), and its rate.
pub fn coordinate_in(ctx: &EvalCtx<'_>, b: usize, dir: Dir, frame: usize) -> (f64, f64) {
    if dir.is_rotation() {
        let (w, wd) = ctx.rotation_in(b, frame);
        (w[dir.index() - 3], wd[dir.index() - 3])
    } else {
        let m = Marker {
            body: b,
            pos: [0.0; 3],
        };
        let (p, v) = ctx.marker_in(&m, frame);
        let h = if dir == Dir::Z {
            ctx.bodies[b].height
        } else {
            0.0
        };
        (p[dir.index()] - h, v[dir.index()])
    }
}

impl ForceElement for LinearCombination {
    fn name(&self) -> &str {
        &self.name
    }
    fn eval(
        &self,
        ctx: &EvalCtx<'_>,
        _mode: u32,
        loads: &mut [BodyLoads],
    ) -> Result<(), EvalError> {
        let (q, v) = self.deflection(ctx);
        let gf = -self.k * q - self.c * v;
        for &(b, d, coef) in &self.terms {
            // virtual work: the load acts along the term's direction of the frame body's axes,
            // passed to body b's own axes (same component under the small relative rotation).
            loads[b].f[d.index()] += coef * gf;
        }
        Ok(())
    }
    fn outputs(&self) -> Vec<OutputChannel> {
        vec![
            OutputChannel::new("deflection", Quantity::Ratio),
            OutputChannel::new("force", Quantity::Ratio),
        ]
    }
    fn output_values(&self, ctx: &EvalCtx<'_>, _mode: u32, out: &mut [f64]) {
        let (q, v) = self.deflection(ctx);
        out[0] = q;
        out[1] = -self.k * q - self.c * v;
    }
    fn is_linear(&self) -> bool {
        true
    }
    /// Exact: `d delta / d x = sum_i c_i d coordinate_in(b_i, dir_i) / d x` (unit weight for a
    /// rotation's own direction; for a translation the centre of mass through
    /// [`EvalCtx::marker_in_partials`], which also gives the rate's dependence on positions
    /// between turning stations), and the load `c_j Q` on each term.
    fn load_partials(&self, ctx: &EvalCtx<'_>, _mode: u32, out: &mut Vec<LoadPartial>) -> bool {
        if self.k == 0.0 && self.c == 0.0 {
            return true;
        }
        for &(bi, di, ci) in &self.terms {
            // derivatives of coordinate_in(bi, di) with respect to bi's directions
            if di.is_rotation() {
                self.push_terms(out, bi, di, -self.k * ci, -self.c * ci);
            } else {
                let m = Marker {
                    body: bi,
                    pos: [0.0; 3],
                };
                for d in [Dir::X, Dir::Y, Dir::Z] {
                    let (gp, gvq, gvv) = ctx.marker_in_partials(&m, self.frame, d);
                    let k = di.index();
                    let dq = -self.k * gp[k] - self.c * gvq[k];
                    let dv = -self.c * gvv[k];
                    self.push_terms(out, bi, d, ci * dq, ci * dv);
                }
            }
        }
        true
    }
}

impl LinearCombination {
    /// Loads `c_j dQ` on every term for a change `dq` (per unit position) and `dv` (per unit
    /// rate) of the generalised force with respect to `(wrt_body, wrt_dir)`.
    fn push_terms(
        &self,
        out: &mut Vec<LoadPartial>,
        wrt_body: usize,
        wrt_dir: Dir,
        dq: f64,
        dv: f64,
    ) {
        for &(bj, dj, cj) in &self.terms {
            for (g, wrt) in [(dq, Wrt::Position), (dv, Wrt::Velocity)] {
                let value = cj * g;
                if value != 0.0 {
                    out.push(LoadPartial {
                        load_body: bj,
                        load_dir: dj,
                        wrt_body,
                        wrt_dir,
                        wrt,
                        value,
                    });
                }
            }
        }
    }
}
