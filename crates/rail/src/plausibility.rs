//! Physical plausibility of a vehicle definition: values that are valid numbers of the right
//! sign but outside anything a rail vehicle has.
//!
//! Every checked field has a *plausible band*, the range spanned by rail vehicles from light
//! rail to heavy freight (SI, see [`BANDS`]). A value outside its band is a [`Finding`] of
//! [`Severity::Warning`]: the run goes on, and the program prints the warning on stderr and
//! lists it in `summary.json`'s `warnings`, with the band. A value more than
//! [`REFUSAL_FACTOR`] (1000) times beyond its band is refused ([`Severity::Refusal`]): three
//! orders of magnitude outside any vehicle, the model's equations are exercised where their
//! small-displacement and rigid-contact assumptions mean nothing, and products of such values
//! (a height of 1e30 m times a force, an inertia of 1e308) overflow or underflow into
//! non-finite forces. Zero, where a field allows it (a damping, a height), is never refused
//! by the band.
//!
//! Besides the bands:
//! - friction coefficients above 1 are warnings (dry clean wheel/rail steel reaches about 0.6);
//! - a zero longitudinal or lateral creep coefficient (`f33`, `f11`) is a warning: the wheelset
//!   then has no creep force in that direction, and only the flange steers it;
//! - a parameter the model's degrees of freedom never use is a warning naming it (see
//!   [`unused_parameters`]).

use crate::vehicle::{GeometrySource, SecondaryYawDef, VehicleDef};
use dycurv_multibody::units::Quantity;

/// A value beyond its plausible band by more than this factor (above the upper end, or below
/// the lower end divided by it) is refused.
pub const REFUSAL_FACTOR: f64 = 1000.0;

/// How bad a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// Implausible: the run goes on, the user is told.
    Warning,
    /// Meaningless for the model: the input is refused.
    Refusal,
}

/// One implausible or meaningless value.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// Dotted field path as `models/README.md` names it.
    pub field: String,
    /// Warning or refusal.
    pub severity: Severity,
    /// What is wrong and why, with the value and the band (SI).
    pub message: String,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "field `{}`: {}", self.field, self.message)
    }
}

/// A plausible band: `(lower, upper)` in SI, for the values of one kind of field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Smallest plausible value (0: no lower end).
    pub lo: f64,
    /// Largest plausible value.
    pub hi: f64,
    /// The SI unit label, for messages.
    pub unit: &'static str,
}

const fn band(lo: f64, hi: f64, unit: &'static str) -> Band {
    Band { lo, hi, unit }
}

/// The plausible bands (SI) by field path. Sources: the report's Table 2.1 cars (well inside
/// every band) and the spread of passenger, transit and freight vehicles (a wheelset of 0.5 to
/// 3 t, a carbody of 5 to 150 t, wheelbases of 1.5 to 3.5 m, suspension stiffnesses up to a
/// rigid primary's 1e9 N/m).
pub const BANDS: &[(&str, Band)] = &[
    ("gravity", band(9.7, 9.9, "m/s^2")),
    ("wheelset.weight", band(2.0e3, 6.0e4, "N")),
    ("wheelset.roll_inertia", band(20.0, 1.0e4, "kg m^2")),
    ("wheelset.spin_inertia", band(5.0, 2.0e3, "kg m^2")),
    ("wheelset.yaw_inertia", band(20.0, 1.0e4, "kg m^2")),
    ("wheelset.drive_torque", band(0.0, 1.0e5, "N m")),
    ("wheelset.contact.tread.f11", band(1.0e5, 1.0e9, "N")),
    ("wheelset.contact.tread.f12", band(0.0, 1.0e6, "N m")),
    ("wheelset.contact.tread.f22", band(0.0, 1.0e4, "N m^2")),
    ("wheelset.contact.tread.f33", band(1.0e5, 1.0e9, "N")),
    ("wheelset.contact.flange.f11", band(1.0e5, 1.0e9, "N")),
    ("wheelset.contact.flange.f12", band(0.0, 1.0e6, "N m")),
    ("wheelset.contact.flange.f22", band(0.0, 1.0e4, "N m^2")),
    ("wheelset.contact.flange.f33", band(1.0e5, 1.0e9, "N")),
    ("wheelset.contact.nominal_load", band(5.0e3, 3.0e5, "N")),
    ("wheelset.contact.mu_tread", band(0.0, 1.0, "")),
    ("wheelset.contact.mu_flange", band(0.0, 1.0, "")),
    ("rails.stiffness", band(1.0e6, 1.0e10, "N/m")),
    ("rails.damping", band(0.0, 1.0e7, "N s/m")),
    ("truck.weight", band(5.0e3, 1.5e5, "N")),
    ("truck.roll_inertia", band(100.0, 1.0e5, "kg m^2")),
    ("truck.yaw_inertia", band(100.0, 1.0e5, "kg m^2")),
    ("truck.half_wheelbase", band(0.5, 2.0, "m")),
    ("truck.primary_height", band(0.0, 1.0, "m")),
    ("truck.secondary_height", band(0.0, 2.0, "m")),
    ("truck.primary.kx", band(0.0, 1.0e9, "N/m")),
    ("truck.primary.cx", band(0.0, 1.0e7, "N s/m")),
    ("truck.primary.ky", band(0.0, 1.0e9, "N/m")),
    ("truck.primary.cy", band(0.0, 1.0e7, "N s/m")),
    ("truck.primary.half_spacing", band(0.3, 1.5, "m")),
    ("truck.interaxle.bending", band(0.0, 1.0e9, "N m/rad")),
    (
        "truck.interaxle.bending_damping",
        band(0.0, 1.0e8, "N m s/rad"),
    ),
    ("truck.interaxle.shear", band(0.0, 1.0e9, "N/m")),
    ("truck.interaxle.shear_damping", band(0.0, 1.0e7, "N s/m")),
    ("truck.secondary.ky", band(0.0, 1.0e8, "N/m")),
    ("truck.secondary.cy", band(0.0, 1.0e7, "N s/m")),
    ("truck.secondary.kz", band(0.0, 1.0e8, "N/m")),
    ("truck.secondary.cz", band(0.0, 1.0e7, "N s/m")),
    ("truck.secondary.half_spacing", band(0.3, 1.8, "m")),
    ("truck.secondary.yaw.breakaway", band(100.0, 1.0e6, "N m")),
    (
        "truck.secondary.yaw.band_slope",
        band(1.0e4, 1.0e10, "N m s/rad"),
    ),
    (
        "truck.secondary.yaw.stiffness",
        band(1.0e3, 1.0e10, "N m/rad"),
    ),
    ("truck.secondary.yaw.damping", band(0.0, 1.0e8, "N m s/rad")),
    ("carbody.weight", band(2.0e4, 2.0e6, "N")),
    ("carbody.roll_inertia", band(1.0e3, 1.0e8, "kg m^2")),
    ("carbody.yaw_inertia", band(1.0e4, 1.0e9, "kg m^2")),
    ("carbody.height_above_secondary", band(0.0, 4.0, "m")),
    ("trucks.station", band(0.0, 40.0, "m")),
    ("wheelset.contact.geometry.r0", band(0.15, 0.8, "m")),
    ("radius", band(0.15, 0.8, "m")),
    ("radius_right", band(0.15, 0.8, "m")),
    ("gauge", band(0.6, 1.7, "m")),
    ("wheelset.contact.geometry.a", band(0.3, 1.0, "m")),
];

/// The band of `field` (list entries such as `trucks[1].station` by their list's name).
pub fn band_of(field: &str) -> Option<Band> {
    let key: String = if let Some(rest) = field.strip_prefix("trucks[") {
        match rest.split_once("].") {
            Some((_, tail)) => format!("trucks.{tail}"),
            None => field.to_string(),
        }
    } else {
        field.to_string()
    };
    BANDS.iter().find(|(k, _)| *k == key).map(|(_, b)| *b)
}

/// The finding for `value_si` of `field` against its band, if any (`None` inside the band or
/// for a field without one). Magnitudes are compared (a negative station or torque by its
/// size); zero is never below a band.
pub fn check_value(field: &str, value_si: f64) -> Option<Finding> {
    let b = band_of(field)?;
    let v = value_si.abs();
    let unit = if b.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", b.unit)
    };
    let range = if b.lo > 0.0 {
        format!("{:e} to {:e}{unit}", b.lo, b.hi)
    } else {
        format!("up to {:e}{unit}", b.hi)
    };
    let (severity, how) = if !v.is_finite() || v > b.hi * REFUSAL_FACTOR {
        (Severity::Refusal, "more than 1000 times above")
    } else if v > 0.0 && v < b.lo / REFUSAL_FACTOR {
        (Severity::Refusal, "more than 1000 times below")
    } else if v > b.hi {
        (Severity::Warning, "above")
    } else if v > 0.0 && v < b.lo {
        (Severity::Warning, "below")
    } else {
        return None;
    };
    let message = match severity {
        Severity::Refusal => format!(
            "{value_si:.4e}{unit} (SI) is {how} any rail vehicle's ({range}): the model's \
             small-displacement equations mean nothing there and its products overflow"
        ),
        Severity::Warning => format!(
            "{value_si:.4e}{unit} (SI) is {how} the plausible range of rail vehicles ({range}); \
             the run goes on: check the value and its unit"
        ),
    };
    Some(Finding {
        field: field.to_string(),
        severity,
        message,
    })
}

/// Every finding of a vehicle definition: its values against their bands (converted to SI
/// with the file's unit system), friction and creep coefficients, unused parameters. A value
/// that does not convert (not finite) is left to the builder's own checks.
pub fn check(def: &VehicleDef) -> Vec<Finding> {
    use Quantity as Q;
    let u = def.units;
    let w = &def.wheelset;
    let c = &w.contact;
    let t = &def.truck;
    let cb = &def.carbody;
    let mut values: Vec<(String, f64, Q)> = vec![
        ("wheelset.weight".into(), w.weight, Q::Force),
        ("wheelset.roll_inertia".into(), w.roll_inertia, Q::Inertia),
        ("wheelset.spin_inertia".into(), w.spin_inertia, Q::Inertia),
        ("wheelset.yaw_inertia".into(), w.yaw_inertia, Q::Inertia),
        ("wheelset.drive_torque".into(), w.drive_torque, Q::Moment),
        (
            "wheelset.contact.nominal_load".into(),
            c.nominal_load,
            Q::Force,
        ),
        (
            "wheelset.contact.mu_tread".into(),
            c.mu_tread,
            Q::Dimensionless,
        ),
        (
            "wheelset.contact.mu_flange".into(),
            c.mu_flange,
            Q::Dimensionless,
        ),
        ("rails.stiffness".into(), def.rails.stiffness, Q::Stiffness),
        ("rails.damping".into(), def.rails.damping, Q::Damping),
        ("truck.weight".into(), t.weight, Q::Force),
        ("truck.roll_inertia".into(), t.roll_inertia, Q::Inertia),
        ("truck.yaw_inertia".into(), t.yaw_inertia, Q::Inertia),
        ("truck.half_wheelbase".into(), t.half_wheelbase, Q::Length),
        ("truck.primary_height".into(), t.primary_height, Q::Length),
        (
            "truck.secondary_height".into(),
            t.secondary_height,
            Q::Length,
        ),
        ("truck.primary.kx".into(), t.primary.kx, Q::Stiffness),
        ("truck.primary.cx".into(), t.primary.cx, Q::Damping),
        ("truck.primary.ky".into(), t.primary.ky, Q::Stiffness),
        ("truck.primary.cy".into(), t.primary.cy, Q::Damping),
        (
            "truck.primary.half_spacing".into(),
            t.primary.half_spacing,
            Q::Length,
        ),
        (
            "truck.interaxle.bending".into(),
            t.interaxle.bending,
            Q::RotationalStiffness,
        ),
        (
            "truck.interaxle.bending_damping".into(),
            t.interaxle.bending_damping,
            Q::RotationalDamping,
        ),
        (
            "truck.interaxle.shear".into(),
            t.interaxle.shear,
            Q::Stiffness,
        ),
        (
            "truck.interaxle.shear_damping".into(),
            t.interaxle.shear_damping,
            Q::Damping,
        ),
        ("truck.secondary.ky".into(), t.secondary.ky, Q::Stiffness),
        ("truck.secondary.cy".into(), t.secondary.cy, Q::Damping),
        ("truck.secondary.kz".into(), t.secondary.kz, Q::Stiffness),
        ("truck.secondary.cz".into(), t.secondary.cz, Q::Damping),
        (
            "truck.secondary.half_spacing".into(),
            t.secondary.half_spacing,
            Q::Length,
        ),
        ("carbody.weight".into(), cb.weight, Q::Force),
        ("carbody.roll_inertia".into(), cb.roll_inertia, Q::Inertia),
        ("carbody.yaw_inertia".into(), cb.yaw_inertia, Q::Inertia),
        (
            "carbody.height_above_secondary".into(),
            cb.height_above_secondary,
            Q::Length,
        ),
    ];
    if let Some(g) = def.gravity {
        values.push(("gravity".into(), g, Q::Acceleration));
    }
    for (patch, k) in [("tread", &c.tread), ("flange", &c.flange)] {
        let p = |n: &str| format!("wheelset.contact.{patch}.{n}");
        values.push((p("f11"), k.f11, Q::Force));
        values.push((p("f12"), k.f12, Q::Moment));
        // force times length squared: a moment times a length
        let per_length = u.to_si(1.0, Q::Length).unwrap_or(1.0);
        values.push((p("f22"), k.f22 * per_length, Q::Moment));
        values.push((p("f33"), k.f33, Q::Force));
    }
    match t.secondary.yaw {
        SecondaryYawDef::Friction {
            breakaway,
            band_slope,
            ..
        } => {
            values.push(("truck.secondary.yaw.breakaway".into(), breakaway, Q::Moment));
            values.push((
                "truck.secondary.yaw.band_slope".into(),
                band_slope,
                Q::RotationalDamping,
            ));
        }
        SecondaryYawDef::SpringSlider {
            breakaway,
            stiffness,
            damping,
        } => {
            values.push(("truck.secondary.yaw.breakaway".into(), breakaway, Q::Moment));
            values.push((
                "truck.secondary.yaw.stiffness".into(),
                stiffness,
                Q::RotationalStiffness,
            ));
            values.push((
                "truck.secondary.yaw.damping".into(),
                damping,
                Q::RotationalDamping,
            ));
        }
        SecondaryYawDef::SpringDamper { stiffness, damping } => {
            values.push((
                "truck.secondary.yaw.stiffness".into(),
                stiffness,
                Q::RotationalStiffness,
            ));
            values.push((
                "truck.secondary.yaw.damping".into(),
                damping,
                Q::RotationalDamping,
            ));
        }
        SecondaryYawDef::Free => {}
    }
    if let GeometrySource::Conical { r0, a, .. } = c.geometry {
        values.push(("wheelset.contact.geometry.r0".into(), r0, Q::Length));
        values.push(("wheelset.contact.geometry.a".into(), a, Q::Length));
    }
    for (i, p) in def.trucks.iter().enumerate() {
        values.push((format!("trucks[{i}].station"), p.station, Q::Length));
    }
    let mut out: Vec<Finding> = values
        .iter()
        .filter_map(|(field, v, q)| {
            let si = u.to_si(*v, *q).ok()?;
            check_value(field, si)
        })
        .collect();
    for (patch, k) in [("tread", &c.tread), ("flange", &c.flange)] {
        for (name, v, what) in [("f11", k.f11, "lateral"), ("f33", k.f33, "longitudinal")] {
            if v == 0.0 {
                out.push(Finding {
                    field: format!("wheelset.contact.{patch}.{name}"),
                    severity: Severity::Warning,
                    message: format!(
                        "a zero {what} creep coefficient: the {patch} patch transmits no \
                         {what} creep force, so nothing but the flange guides the wheelset \
                         that way (Kalker's coefficient is of the order of 1e7 N)"
                    ),
                });
            }
        }
    }
    out.extend(unused_parameters(def));
    out
}

/// Parameters the model never uses with the rest of the definition, each a warning naming
/// the field and why:
/// - with `creep_law: LinearKalker` (Kalker's linear theory, no saturation) the tread friction
///   `mu_tread` enters no force, and the flange friction `mu_flange` only Nadal's limit of the
///   running-safety summary;
/// - with conical wheels without a flange cone (`Conical(flange: None)`) no wheel ever reaches
///   its flange, so the flange patch's creep coefficients and `mu_flange` (and a compliant
///   `flange_contact`) are never used.
///
/// Every other field acts through a degree of freedom. (The secondary vertical springs `kz`,
/// `cz`, for instance, give the carbody, which has no bounce, its roll stiffness and damping
/// relative to the truck frames: `kz = 0` changes a curve entry's flanging force by about 1 %
/// and leaves `dycurv steady`'s carbody roll without any equilibrium.)
pub fn unused_parameters(def: &VehicleDef) -> Vec<Finding> {
    let c = &def.wheelset.contact;
    let mut out = Vec::new();
    let warn = |field: &str, message: &str| Finding {
        field: field.to_string(),
        severity: Severity::Warning,
        message: message.to_string(),
    };
    if c.creep_law == crate::creep::CreepModel::LinearKalker {
        out.push(warn(
            "wheelset.contact.mu_tread",
            "not used: creep_law LinearKalker has no saturation, so the tread friction \
             enters no force",
        ));
    }
    if let GeometrySource::Conical { flange: None, .. } = c.geometry {
        out.push(warn(
            "wheelset.contact.flange",
            "not used: conical wheels without a flange cone never reach their flanges, so \
             the flange patch's creep coefficients and mu_flange act nowhere",
        ));
    } else if c.creep_law == crate::creep::CreepModel::LinearKalker {
        out.push(warn(
            "wheelset.contact.mu_flange",
            "used only in Nadal's flange-climb limit of the running-safety summary: creep_law \
             LinearKalker has no saturation, so no force depends on it",
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_inside_near_and_far_outside_their_band() {
        // truck.half_wheelbase: 0.5 to 2 m
        assert_eq!(check_value("truck.half_wheelbase", 1.14), None);
        let w = check_value("truck.half_wheelbase", 0.3).unwrap();
        assert_eq!(w.severity, Severity::Warning);
        assert!(
            w.message.contains("below") && w.message.contains("5e-1 to 2e0 m"),
            "{w}"
        );
        let r = check_value("truck.half_wheelbase", 1e-30).unwrap();
        assert_eq!(r.severity, Severity::Refusal);
        assert_eq!(
            check_value("truck.half_wheelbase", 1999.0)
                .unwrap()
                .severity,
            Severity::Warning
        );
        assert_eq!(
            check_value("truck.half_wheelbase", 2001.0)
                .unwrap()
                .severity,
            Severity::Refusal
        );
        // friction: above 1 a warning, beyond 1000 a refusal; zero is fine
        assert_eq!(check_value("wheelset.contact.mu_flange", 0.0), None);
        assert_eq!(
            check_value("wheelset.contact.mu_flange", 5.0)
                .unwrap()
                .severity,
            Severity::Warning
        );
        assert_eq!(
            check_value("wheelset.contact.mu_flange", 1e308)
                .unwrap()
                .severity,
            Severity::Refusal
        );
        // a list entry by its list's name, and a magnitude for a signed value
        assert_eq!(check_value("trucks[1].station", -7.2), None);
        assert_eq!(
            check_value("trucks[1].station", -7.2e5).unwrap().severity,
            Severity::Refusal
        );
        assert_eq!(check_value("no.such.field", 1e300), None);
    }

    #[test]
    fn the_shipped_cars_are_plausible() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
        let mut n = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "ron") {
                // the report's cars (templates); the bands are those of the template's fields
                let file = crate::topology::VehicleFile::load(&p).unwrap();
                if let Some(def) = file.template() {
                    assert_eq!(check(def), vec![], "{}", p.display());
                    n += 1;
                }
            }
        }
        assert!(n >= 6);
    }
}
