//! How a vehicle file chooses a wheelset's normal contact (`contact.normal`): `Rigid`, the
//! report's (default), or `Elastic(...)`, and the elastic law's parameters in the file's units,
//! converted once to SI ([`ElasticType`]).

use super::element::RailVertical;
use super::hertz::HertzLaw;
use crate::creep::Material;
use crate::topology::conv::{Conv, FieldError};
use dycurv_multibody::units::Quantity;
use serde::{Deserialize, Serialize};

/// The normal contact of a wheelset type.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum NormalContactDef {
    /// Rigid contact (the report's): height and roll follow the contact geometry, the normal
    /// forces are the unknowns of the wheelset's equilibrium.
    #[default]
    Rigid,
    /// Elastic contact: every patch's normal force from Hertz's law on its penetration; the
    /// wheelset's height and roll become free coordinates.
    Elastic(ElasticContactDef),
}

impl NormalContactDef {
    /// Whether it is the default (left out when a file is written back).
    pub fn is_rigid(&self) -> bool {
        *self == NormalContactDef::Rigid
    }
}

/// Hertz's law of the elastic contact, in the file's units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum HertzDef {
    /// From each patch's curvatures (the profile pair's) and the elastic constants of wheel
    /// and rail (a stress; Poisson's ratio).
    Curvatures {
        /// Young's modulus.
        youngs_modulus: f64,
        /// Poisson's ratio.
        poisson_ratio: f64,
    },
    /// One law for every patch through a point: `N = load (d / approach)^{3/2}`.
    Fixed {
        /// A normal force of the law.
        load: f64,
        /// The normal approach at that force (a length).
        approach: f64,
    },
    /// Each patch's law through its contact table's static load and penetration (a
    /// `Rsgeo` geometry; DYTSI's `N = N0 (1 + dq/q0)^{3/2}`).
    Tabulated,
}

/// The elastic contact's parameters, in the file's units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElasticContactDef {
    /// Hertz's law.
    pub hertz: HertzDef,
    /// Hunt and Crossley's damping coefficient `alpha` (time per length: s/m or s/ft),
    /// `N = C d^{3/2} (1 + alpha d')`; 0 (default) for none.
    #[serde(default)]
    pub damping: f64,
    /// Factor on every Hertz constant (default 1; raised to approach the rigid contact).
    #[serde(default = "one")]
    pub stiffness_scale: f64,
    /// Vertical flexibility of each rail under its wheel, in series with the contact;
    /// default none (rails vertically rigid).
    #[serde(default)]
    pub rail_vertical: Option<RailVerticalDef>,
}

fn one() -> f64 {
    1.0
}

/// A rail's vertical flexibility under its wheel, in the file's units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailVerticalDef {
    /// Foundation stiffness per rail.
    pub stiffness: f64,
    /// Foundation damping per rail (positive for a massless rail).
    pub damping: f64,
    /// Moving rail mass per wheel; 0 (default) for a massless rail.
    #[serde(default)]
    pub mass: f64,
}

/// The elastic contact of a wheelset type in SI, checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElasticType {
    /// Hertz's law.
    pub hertz: HertzLaw,
    /// Hunt and Crossley's `alpha` (s/m).
    pub damping: f64,
    /// Factor on the Hertz constants.
    pub stiffness_scale: f64,
    /// Vertical rail flexibility.
    pub rail_vertical: Option<RailVertical>,
}

/// `d` in SI, checked; fields named under `field` (`...contact.normal`).
pub fn elastic_type(
    c: &Conv,
    field: &str,
    d: &ElasticContactDef,
) -> Result<ElasticType, FieldError> {
    let f = |s: &str| format!("{field}.{s}");
    let hertz = match d.hertz {
        HertzDef::Curvatures {
            youngs_modulus,
            poisson_ratio,
        } => {
            let m = Material {
                youngs_modulus: c.pos(
                    &f("hertz.youngs_modulus"),
                    youngs_modulus,
                    Quantity::Stress,
                )?,
                poisson_ratio,
            };
            m.validate()
                .map_err(|e| FieldError::new(f("hertz.poisson_ratio"), e.to_string()))?;
            HertzLaw::Curvatures(m)
        }
        HertzDef::Tabulated => HertzLaw::Tabulated,
        HertzDef::Fixed { load, approach } => HertzLaw::Fixed {
            load: c.pos(&f("hertz.load"), load, Quantity::Force)?,
            approach: c.pos(&f("hertz.approach"), approach, Quantity::Length)?,
        },
    };
    // alpha is a reciprocal speed
    let per_speed = c.v(&f("damping"), 1.0, Quantity::Speed)?;
    if !(d.damping.is_finite() && d.damping >= 0.0) {
        return Err(FieldError::new(
            f("damping"),
            format!("must not be negative, got {}", d.damping),
        ));
    }
    if !(d.stiffness_scale.is_finite() && d.stiffness_scale > 0.0) {
        return Err(FieldError::new(
            f("stiffness_scale"),
            format!("must be positive, got {}", d.stiffness_scale),
        ));
    }
    let rail_vertical = match d.rail_vertical {
        None => None,
        Some(r) => {
            let rv = RailVertical {
                stiffness: c.pos(
                    &f("rail_vertical.stiffness"),
                    r.stiffness,
                    Quantity::Stiffness,
                )?,
                damping: c.nonneg(&f("rail_vertical.damping"), r.damping, Quantity::Damping)?,
                mass: c.nonneg(&f("rail_vertical.mass"), r.mass, Quantity::Mass)?,
            };
            if rv.mass == 0.0 && rv.damping == 0.0 {
                return Err(FieldError::new(
                    f("rail_vertical"),
                    "a massless rail needs a positive damping (its displacement is a \
                     first-order state); give a mass or a damping",
                ));
            }
            Some(rv)
        }
    };
    Ok(ElasticType {
        hertz,
        damping: d.damping / per_speed,
        stiffness_scale: d.stiffness_scale,
        rail_vertical,
    })
}

/// `d` with every value converted to SI (the template writes its topology in SI); checks are
/// left to [`elastic_type`].
pub fn def_in_si(
    c: &Conv,
    field: &str,
    d: &ElasticContactDef,
) -> Result<ElasticContactDef, FieldError> {
    let f = |s: &str| format!("{field}.{s}");
    Ok(ElasticContactDef {
        hertz: match d.hertz {
            HertzDef::Curvatures {
                youngs_modulus,
                poisson_ratio,
            } => HertzDef::Curvatures {
                youngs_modulus: c.v(
                    &f("hertz.youngs_modulus"),
                    youngs_modulus,
                    Quantity::Stress,
                )?,
                poisson_ratio,
            },
            HertzDef::Tabulated => HertzDef::Tabulated,
            HertzDef::Fixed { load, approach } => HertzDef::Fixed {
                load: c.v(&f("hertz.load"), load, Quantity::Force)?,
                approach: c.v(&f("hertz.approach"), approach, Quantity::Length)?,
            },
        },
        damping: d.damping / c.v(&f("damping"), 1.0, Quantity::Speed)?,
        stiffness_scale: d.stiffness_scale,
        rail_vertical: match d.rail_vertical {
            None => None,
            Some(r) => Some(RailVerticalDef {
                stiffness: c.v(
                    &f("rail_vertical.stiffness"),
                    r.stiffness,
                    Quantity::Stiffness,
                )?,
                damping: c.v(&f("rail_vertical.damping"), r.damping, Quantity::Damping)?,
                mass: c.v(&f("rail_vertical.mass"), r.mass, Quantity::Mass)?,
            }),
        },
    })
}
