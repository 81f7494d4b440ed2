//! Wheelset types in SI and the wheel/rail contact as an element kind of the core's
//! [`Registry`]: the rail crate registers [`CONTACT_KIND`], so a model description names the
//! contact of a wheelset like any other element while the core knows nothing of rails.

use super::conv::{Conv, FieldError};
use crate::creep::{CreepCoefficients, CreepLaw, CreepModel, NominalPatch};
use crate::elastic_contact::file::{elastic_type, ElasticType, NormalContactDef};
use crate::elastic_contact::{ElasticParams, ElasticWheelRail, HertzLaw};
use crate::track::Track;
use crate::vehicle::{CoefficientsDef, FlangeContactDef, GeometrySource, WheelsetDef};
use crate::wheel_rail_contact::Side;
use crate::wheel_rail_contact::{WheelRailContact, WheelRailParams, WheelsetGeometry};
use dycurv_multibody::model_def::{BuiltElement, ElementFactory, Registry};
use dycurv_multibody::units::Quantity;
use dycurv_multibody::{ModelBuilder, ModelError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The element kind under which the rail crate registers the wheel/rail contact.
pub const CONTACT_KIND: &str = "WheelRailContact";

/// A wheelset type in SI, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelsetType {
    /// Mass (kg).
    pub mass: f64,
    /// Roll, spin and yaw moments of inertia (kg m^2).
    pub inertia: [f64; 3],
    /// Drive (+) or brake (-) torque (N m).
    pub drive_torque: f64,
    /// Where the contact geometry comes from (lengths of a conical geometry in SI).
    pub geometry: GeometrySource,
    /// Creep law.
    pub creep_law: CreepModel,
    /// Tread patch at the nominal load.
    pub tread: NominalPatch,
    /// Flange patch at the nominal load.
    pub flange: NominalPatch,
    /// Tread friction coefficient.
    pub mu_tread: f64,
    /// Flange friction coefficient.
    pub mu_flange: f64,
    /// Hertz constant `K` of a compliant flange (N/m^1.5); `None` for the rigid flange.
    pub flange_hertz: Option<f64>,
    /// The elastic normal contact; `None` for the rigid contact.
    pub elastic: Option<ElasticType>,
}

/// Creep coefficients of `d` in SI (`f22` is a moment times a length).
fn coefficients(
    c: &Conv,
    field: &str,
    d: &CoefficientsDef,
) -> Result<CreepCoefficients, FieldError> {
    CreepCoefficients::new(
        c.nonneg(&format!("{field}.f11"), d.f11, Quantity::Force)?,
        c.nonneg(&format!("{field}.f12"), d.f12, Quantity::Moment)?,
        c.nonneg(&format!("{field}.f22"), d.f22, Quantity::Moment)?
            * c.v(&format!("{field}.f22"), 1.0, Quantity::Length)?,
        c.nonneg(&format!("{field}.f33"), d.f33, Quantity::Force)?,
    )
    .map_err(|e| FieldError::new(field, e.to_string()))
}

/// The wheelset type `w` of a file in `c`'s units, in SI, checked; fields named under
/// `field` (`wheelset` for a template, `wheelset_types.NAME` for a topology file).
pub fn wheelset_type(
    c: &Conv,
    field: &str,
    w: &WheelsetDef,
    gravity: f64,
) -> Result<WheelsetType, FieldError> {
    let cd = &w.contact;
    let f = |s: &str| format!("{field}.{s}");
    let n_star = c.pos(&f("contact.nominal_load"), cd.nominal_load, Quantity::Force)?;
    let patch = |name: &str, d: &CoefficientsDef| -> Result<NominalPatch, FieldError> {
        let field = f(&format!("contact.{name}"));
        NominalPatch::new(coefficients(c, &field, d)?, None, n_star, cd.load_scaling)
            .map_err(|e| FieldError::new(&field, e.to_string()))
    };
    let tread = patch("tread", &cd.tread)?;
    let flange = patch("flange", &cd.flange)?;
    cd.creep_law
        .validate()
        .map_err(|e| FieldError::new(f("contact.creep_law"), e.to_string()))?;
    // the patches are built from the creep coefficients alone (no contact ellipse): a law that
    // needs the ellipse (Polach with spin) would silently lose that part
    if cd.creep_law.needs_ellipse() {
        return Err(FieldError::new(
            f("contact.creep_law"),
            "this law needs the contact ellipse (Polach with spin), which the vehicle's \
             contact patches do not carry (they are given by creep coefficients); use \
             `spin: false` or another law",
        ));
    }
    for (name, v) in [("mu_tread", cd.mu_tread), ("mu_flange", cd.mu_flange)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(FieldError::new(
                f(&format!("contact.{name}")),
                format!("must be positive, got {v}"),
            ));
        }
    }
    let flange_hertz = match cd.flange_contact {
        FlangeContactDef::Rigid => None,
        FlangeContactDef::Hertz { load, approach } => {
            let n = c.pos(&f("contact.flange_contact.load"), load, Quantity::Force)?;
            let d = c.pos(
                &f("contact.flange_contact.approach"),
                approach,
                Quantity::Length,
            )?;
            Some(n / d.powf(1.5))
        }
    };
    let elastic = match &cd.normal {
        NormalContactDef::Rigid => None,
        NormalContactDef::Elastic(d) => {
            if cd.flange_contact != FlangeContactDef::Rigid {
                return Err(FieldError::new(
                    f("contact.flange_contact"),
                    "an elastic normal contact has its own flange law (every patch is \
                     elastic); leave `flange_contact` out",
                ));
            }
            Some(elastic_type(c, &f("contact.normal.Elastic"), d)?)
        }
    };
    Ok(WheelsetType {
        elastic,
        mass: c.pos(&f("weight"), w.weight, Quantity::Force)? / gravity,
        inertia: [
            c.pos(&f("roll_inertia"), w.roll_inertia, Quantity::Inertia)?,
            c.pos(&f("spin_inertia"), w.spin_inertia, Quantity::Inertia)?,
            c.pos(&f("yaw_inertia"), w.yaw_inertia, Quantity::Inertia)?,
        ],
        drive_torque: c.v(&f("drive_torque"), w.drive_torque, Quantity::Moment)?,
        geometry: geometry_si(c, &f("contact.geometry"), &cd.geometry)?,
        creep_law: cd.creep_law,
        tread,
        flange,
        mu_tread: cd.mu_tread,
        mu_flange: cd.mu_flange,
        flange_hertz,
    })
}

/// A geometry source with a conical geometry's lengths in SI, checked; files unchanged.
pub fn geometry_si(
    c: &Conv,
    field: &str,
    g: &GeometrySource,
) -> Result<GeometrySource, FieldError> {
    Ok(match g {
        GeometrySource::Conical {
            r0,
            a,
            lambda,
            flange,
        } => GeometrySource::Conical {
            r0: c.pos(&format!("{field}.r0"), *r0, Quantity::Length)?,
            a: c.pos(&format!("{field}.a"), *a, Quantity::Length)?,
            lambda: if lambda.is_finite() && *lambda >= 0.0 {
                *lambda
            } else {
                return Err(FieldError::new(
                    format!("{field}.lambda"),
                    format!("must be finite and not negative, got {lambda}"),
                ));
            },
            flange: match flange {
                Some((yfc, ang, dr, dy)) => Some((
                    c.pos(&format!("{field}.flange.0"), *yfc, Quantity::Length)?,
                    if ang.is_finite() && *ang > 0.0 && *ang < std::f64::consts::FRAC_PI_2 {
                        *ang
                    } else {
                        return Err(FieldError::new(
                            format!("{field}.flange.1"),
                            format!(
                                "flange angle must lie strictly between 0 and pi/2 rad, got {ang}"
                            ),
                        ));
                    },
                    c.nonneg(&format!("{field}.flange.2"), *dr, Quantity::Length)?,
                    c.nonneg(&format!("{field}.flange.3"), *dy, Quantity::Length)?,
                )),
                None => None,
            },
        },
        GeometrySource::Rsgeo {
            file,
            interpolation,
            shear_modulus,
            spin_moment,
        } => GeometrySource::Rsgeo {
            file: file.clone(),
            interpolation: *interpolation,
            shear_modulus: c.pos(
                &format!("{field}.shear_modulus"),
                *shear_modulus,
                Quantity::Stress,
            )?,
            spin_moment: *spin_moment,
        },
        other => other.clone(),
    })
}

/// The parameters of one contact element as a model description carries them: the
/// wheelset body it acts on and the wheelset type whose prepared contact it uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactParams {
    /// The wheelset body.
    pub body: String,
    /// The wheelset type.
    #[serde(rename = "type")]
    pub kind: String,
}

/// Builds the contact elements of a vehicle: holds each wheelset type's prepared contact
/// parameters (geometry, patches, rails), which a RON value cannot carry.
pub struct ContactFactory {
    params: BTreeMap<String, WheelRailParams>,
    elastic: BTreeMap<String, ElasticParams>,
}

impl ContactFactory {
    /// A factory for the wheelset `types` with their prepared `geometries`, on rails of
    /// lateral `rail_stiffness` and `rail_damping`, the creep coefficients scaled by the mean
    /// wheel load `load_scale`, the rails displaced by `gauge`'s irregularity if any.
    ///
    /// # Errors
    /// A type without a geometry (the name of the missing type).
    pub fn new(
        types: &BTreeMap<String, WheelsetType>,
        geometries: &BTreeMap<String, Arc<dyn WheelsetGeometry>>,
        rail_stiffness: f64,
        rail_damping: f64,
        load_scale: f64,
        gauge: Option<Arc<Track>>,
    ) -> Result<Self, String> {
        let mut params = BTreeMap::new();
        let mut elastic = BTreeMap::new();
        for (name, t) in types {
            let geometry = geometries
                .get(name)
                .ok_or_else(|| format!("no contact geometry prepared for wheelset type {name:?}"))?
                .clone();
            let gap = match &t.elastic {
                Some(e) => {
                    let g = geometry
                        .elastic()
                        .map_err(|e| format!("wheelset type {name:?}: elastic contact: {e}"))?;
                    // a law from curvatures needs a geometry that knows them: checked once
                    // at the centred tread, not found at the first evaluation of a run
                    if e.hertz == HertzLaw::Tabulated {
                        let p = g.gap_point(Side::Left, 0, 0.0, 0.0).map_err(|e| {
                            format!("wheelset type {name:?}: elastic contact: {}", e.0)
                        })?;
                        if p.tabulated.is_none() {
                            return Err(format!(
                                "wheelset type {name:?}: contact.normal: `hertz: Tabulated` \
                                 needs a contact table (`geometry: Rsgeo(...)`); this geometry \
                                 is computed from profiles: use `hertz: Curvatures(...)`"
                            ));
                        }
                    }
                    if let HertzLaw::Curvatures(_) = e.hertz {
                        let p = g.gap_point(Side::Left, 0, 0.0, 0.0).map_err(|e| {
                            format!("wheelset type {name:?}: elastic contact: {}", e.0)
                        })?;
                        if p.curvatures.is_none() {
                            return Err(format!(
                                "wheelset type {name:?}: contact.normal: `hertz: Curvatures` \
                                 needs the profile curvatures, which this contact geometry does \
                                 not have (a conical geometry on knife-edge rails); give the \
                                 profiles through a geometry spec, or use `hertz: Fixed(load, \
                                 approach)`"
                            ));
                        }
                    }
                    Some(g)
                }
                None => {
                    // a geometry without the rigid contact's roll and height (a contact
                    // table for penetration contact) refused here, not at the first step
                    if let Err(e) = geometry.roll(None, 0.0) {
                        return Err(format!("wheelset type {name:?}: rigid contact: {}", e.0));
                    }
                    None
                }
            };
            let base = WheelRailParams {
                geometry,
                creep: t.creep_law,
                tread_patch: t.tread,
                flange_patch: t.flange,
                mu_tread: t.mu_tread,
                mu_flange: t.mu_flange,
                rail_stiffness,
                rail_damping,
                drive_torque: t.drive_torque,
                load_scale,
                flange_hertz: t.flange_hertz,
                gauge: gauge.clone(),
            };
            match (&t.elastic, gap) {
                (Some(e), Some(geometry)) => {
                    elastic.insert(
                        name.clone(),
                        ElasticParams {
                            base,
                            geometry,
                            hertz: e.hertz,
                            stiffness_scale: e.stiffness_scale,
                            damping: e.damping,
                            rail_vertical: e.rail_vertical,
                        },
                    );
                }
                _ => {
                    params.insert(name.clone(), base);
                }
            }
        }
        Ok(ContactFactory { params, elastic })
    }

    /// A registry holding this factory under [`CONTACT_KIND`].
    pub fn registry(self) -> Registry {
        let mut r = Registry::new();
        r.register(CONTACT_KIND, Arc::new(self))
            .expect("an empty registry has no kind yet");
        r
    }
}

impl ElementFactory for ContactFactory {
    fn build(
        &self,
        name: &str,
        params: &ron::Value,
        builder: &ModelBuilder,
    ) -> Result<BuiltElement, ModelError> {
        let plugin = |message: String| ModelError::Plugin {
            item: name.to_string(),
            message,
        };
        let p: ContactParams = params
            .clone()
            .into_rust()
            .map_err(|e| plugin(format!("parameters: {e}")))?;
        let body = builder
            .body_index(&p.body)
            .ok_or_else(|| ModelError::UnknownBody {
                item: name.to_string(),
                body: p.body.clone(),
            })?;
        if let Some(ep) = self.elastic.get(&p.kind) {
            return Ok(BuiltElement::Constraint(Box::new(ElasticWheelRail::new(
                name.to_string(),
                body,
                ep.clone(),
            ))));
        }
        let wr = self
            .params
            .get(&p.kind)
            .ok_or_else(|| plugin(format!("unknown wheelset type {:?}", p.kind)))?;
        Ok(BuiltElement::Constraint(Box::new(WheelRailContact::new(
            name.to_string(),
            body,
            wr.clone(),
        ))))
    }
}
