//! Coulomb friction with genuine stick: a spring-damper in series with a Coulomb slider (the
//! elasto-plastic, or Prandtl, friction element).
//!
//! Between two bodies, along one axis (a rotation for a torque, a translation for a force
//! between the centres of mass), the element carries the value
//!
//! - **stick**: `T = k (u - a) + c u'`, the slider at rest (`a' = 0`);
//! - **slip** (`+` or `-`): `T = +-T_o`, the slider moving at `a' = u' - (+-T_o - k (u - a)) / c`
//!   (with `c = 0`: `a' = u'`, the spring holding `+-T_o / k`),
//!
//! where `u` is the exact relative displacement (or rotation) of `to` with respect to `from`
//! in `from`'s station frame, including the relative heading of the two stations' path frames
//! (so on a curve the slider comes to rest where the two bodies' frames are), `u'` its rate,
//! and `a` the slider's position, the element's own state. `T` acts as `-T` on `to` and `+T`
//! on `from`. The mode changes are switching functions, located by the solvers as events:
//! stick to slip when `T` reaches `+-T_o`, slip to stick when the slider's velocity `a'`
//! falls to zero. `T` is continuous across both (on sticking the slider is placed so that the
//! stuck value is `(1 - 1e-9) T_o`, see [`STICK_MARGIN`], so that rounding cannot make it read
//! as an immediate breakaway).
//!
//! Unlike a Coulomb law with a viscous band (`CoulombDef`), a stuck slider holds a steady
//! load below `T_o` without creeping: the element has memory (the torque left in the spring
//! when sliding stopped).
//!
//! The element has an internal state, so it is written as a [`ConstraintElement`] that
//! prescribes no direction and has no algebraic unknown.

use crate::body::Dir;
use crate::element::{
    apply_along, relative_along, Algebraic, BodyLoads, ConstraintElement, ConstraintLayout,
    ElementSwitch, EvalCtx, OutputChannel, Quantity,
};
use crate::error::ModelError;
use crate::model::ModelBuilder;
use dycurv_hybrid::{Direction, EvalError, Transition};
use serde::{Deserialize, Serialize};

/// Description of a [`SpringSlider`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSliderDef {
    /// Name.
    pub name: String,
    /// First body (reaction side; its station frame gives the axis).
    pub from: String,
    /// Second body.
    pub to: String,
    /// Axis: `Roll`, `Pitch` or `Yaw` for a torque, `X`, `Y` or `Z` for a force.
    pub axis: Dir,
    /// Breakaway value `T_o` (N m or N), > 0.
    pub breakaway: f64,
    /// Stiffness `k` of the spring in series with the slider (N m/rad or N/m), > 0.
    pub stiffness: f64,
    /// Damping `c` in parallel with that spring (N m s/rad or N s/m), >= 0.
    #[serde(default)]
    pub damping: f64,
}

/// The built element (see the module documentation).
#[derive(Debug, Clone)]
pub struct SpringSlider {
    name: String,
    from: usize,
    to: usize,
    axis: Dir,
    t0: f64,
    k: f64,
    c: f64,
}

/// Relative margin below `T_o` at which a slider that has just stopped is held (see
/// [`SpringSlider`]'s transition): the value is `(1 - STICK_MARGIN) T_o`.
pub const STICK_MARGIN: f64 = 1e-9;

/// Mode: the slider at rest.
pub const STICK: u32 = 0;
/// Mode: sliding with `T = +T_o`.
pub const SLIP_POS: u32 = 1;
/// Mode: sliding with `T = -T_o`.
pub const SLIP_NEG: u32 = 2;

impl SpringSlider {
    /// Build from its description against the bodies already added to `b`.
    pub fn new(d: &SpringSliderDef, b: &ModelBuilder) -> Result<Self, ModelError> {
        for (field, v, ok) in [
            ("breakaway", d.breakaway, d.breakaway > 0.0),
            ("stiffness", d.stiffness, d.stiffness > 0.0),
            ("damping", d.damping, d.damping >= 0.0),
        ] {
            if !(v.is_finite() && ok) {
                return Err(ModelError::InvalidParameter {
                    item: d.name.clone(),
                    field,
                    value: v,
                    reason: if field == "damping" {
                        "must be finite and not negative"
                    } else {
                        "must be positive and finite"
                    },
                });
            }
        }
        let body = |n: &str| {
            b.body_index(n).ok_or_else(|| ModelError::UnknownBody {
                item: d.name.clone(),
                body: n.to_string(),
            })
        };
        let (from, to) = (body(&d.from)?, body(&d.to)?);
        if from == to {
            return Err(ModelError::Structure {
                item: d.name.clone(),
                reason: "from and to are the same body".into(),
            });
        }
        Ok(SpringSlider {
            name: d.name.clone(),
            from,
            to,
            axis: d.axis,
            t0: d.breakaway,
            k: d.stiffness,
            c: d.damping,
        })
    }

    /// Relative displacement `u` and rate `u'` of `to` with respect to `from`.
    pub fn relative(&self, ctx: &EvalCtx<'_>) -> (f64, f64) {
        relative_along(ctx, self.from, self.to, self.axis)
    }

    /// The element's value `T` and the slider's velocity `a'` in `mode`, for relative motion
    /// `(u, u')` and slider position `a`.
    pub fn law(&self, mode: u32, u: f64, du: f64, a: f64) -> (f64, f64) {
        let spring = self.k * (u - a);
        match mode {
            STICK => (spring + self.c * du, 0.0),
            _ => {
                let t = if mode == SLIP_POS { self.t0 } else { -self.t0 };
                let da = if self.c > 0.0 {
                    du - (t - spring) / self.c
                } else {
                    du
                };
                (t, da)
            }
        }
    }
}

impl ConstraintElement for SpringSlider {
    fn name(&self) -> &str {
        &self.name
    }
    fn layout(&self) -> ConstraintLayout {
        ConstraintLayout {
            prescribes: Vec::new(),
            // named by quantity: an angle for a rotation axis, a length otherwise
            states: vec![if self.axis.is_rotation() {
                "slider_angle".into()
            } else {
                "slider".into()
            }],
            algebraic: Vec::new(),
            algebraic_scale: Vec::new(),
            state_scale: vec![self.t0 / self.k],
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
        let (u, du) = self.relative(ctx);
        let (t, da) = self.law(mode, u, du, own[0]);
        own_deriv[0] = da;
        apply_along(loads, ctx, self.from, self.to, self.axis, t);
        if let Some(sw) = switches {
            match mode {
                STICK => {
                    sw[0] = self.t0 - t;
                    sw[1] = t + self.t0;
                }
                SLIP_POS => sw[0] = da,
                _ => sw[0] = -da,
            }
        }
        if let Some(o) = outputs {
            o[0] = t;
            o[1] = da;
            o[2] = t * da;
        }
        Ok(())
    }
    fn relaxed_state(&self, ctx: &EvalCtx<'_>, own: &mut [f64]) {
        // the slider where the bodies are: no spring deflection
        own[0] = self.relative(ctx).0;
    }
    fn initial_mode(&self, ctx: &EvalCtx<'_>, own: &[f64]) -> u32 {
        let (u, du) = self.relative(ctx);
        let (t, _) = self.law(STICK, u, du, own[0]);
        if t >= self.t0 {
            SLIP_POS
        } else if t <= -self.t0 {
            SLIP_NEG
        } else {
            STICK
        }
    }
    fn switches(&self, mode: u32) -> Vec<ElementSwitch> {
        let s = |n: &str| ElementSwitch {
            name: n.into(),
            direction: Direction::Falling,
            tag: 0,
        };
        match mode {
            STICK => vec![
                s(crate::elements::REACHES_BREAKAWAY[0]),
                s(crate::elements::REACHES_BREAKAWAY[1]),
            ],
            SLIP_POS => vec![s("sticks from +")],
            _ => vec![s("sticks from -")],
        }
    }
    fn transition(
        &self,
        ctx: &EvalCtx<'_>,
        mode: &mut u32,
        fired: &[usize],
        own: &mut [f64],
    ) -> Result<Transition, EvalError> {
        let before = *mode;
        *mode = match (before, fired.first()) {
            (STICK, Some(0)) => SLIP_POS,
            (STICK, Some(_)) => SLIP_NEG,
            (_, Some(_)) => STICK,
            (m, None) => m,
        };
        let mut state_changed = false;
        if *mode == STICK && before != STICK {
            // Sticking where the slider stops, the spring holds +-T_o, to rounding: a value a
            // hair above T_o would read as an immediate breakaway. The slider is placed so that
            // the stuck value is (1 - STICK_MARGIN) T_o (a named approximation, 1e-9 of T_o).
            let (u, du) = self.relative(ctx);
            let target = if before == SLIP_POS {
                self.t0
            } else {
                -self.t0
            } * (1.0 - STICK_MARGIN);
            own[0] = u - (target - self.c * du) / self.k;
            state_changed = true;
        }
        Ok(Transition {
            mode_changed: *mode != before,
            state_changed,
            note: None,
        })
    }
    fn mode_name(&self, mode: u32) -> String {
        match mode {
            STICK => "stick",
            SLIP_POS => "slip+",
            _ => "slip-",
        }
        .into()
    }
    fn outputs(&self) -> Vec<OutputChannel> {
        // (the slider's position is the element's state, recorded as such)
        let (value, rate) = if self.axis.is_rotation() {
            (Quantity::Moment, Quantity::AngularRate)
        } else {
            (Quantity::Force, Quantity::Speed)
        };
        vec![
            OutputChannel::new("friction", value),
            OutputChannel::new("slider_rate", rate),
            OutputChannel::new("power", Quantity::Power),
        ]
    }
}
