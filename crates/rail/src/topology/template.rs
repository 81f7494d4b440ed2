//! The fixed-topology car of the DYCURV report (a `Vehicle(...)` file: a carbody, one truck
//! type placed at the file's stations, two wheelsets per truck) as a template: it expands into
//! a flat topology in SI ([`to_topology`]), which is then expanded and built like any other
//! topology file. `dycurv expand MODEL` prints that expansion.
//!
//! The expansion writes the bodies and elements in the order the 1983 builder added them
//! (wheelsets front to rear, trucks, carbody; per truck the four primary springs, the two
//! secondary springs, the interaxle linkages and the centre plate), so that the built model
//! and its results are the same as before the topology format existed.

use super::contact::{geometry_si, wheelset_type};
use super::conv::{Conv, FieldError};
use super::file::{BodyEntry, ElementEntry, Role, TopologyDef, WheelsetEntry};
use crate::elastic_contact::file::{def_in_si, NormalContactDef};
use crate::vehicle::{
    CoefficientsDef, ContactDef, FlangeContactDef, RailsDef, SecondaryYawDef, VehicleDef,
    WheelsetDef,
};
use dycurv_multibody::elements::{
    CombinationTerm, CoulombDef, LinearCombinationDef, RotationalDef, SpringDamperDef,
};
use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_multibody::{CouplingDef, CouplingTerm, Dir, MarkerDef, SpringSliderDef};
use std::collections::BTreeMap;

/// The name of the template's single wheelset type.
pub const WHEELSET_TYPE: &str = "wheelset";

fn marker(body: &str, pos: [f64; 3]) -> MarkerDef {
    MarkerDef {
        body: body.into(),
        pos,
    }
}

fn term(body: &str, dir: Dir, coef: f64) -> CombinationTerm {
    CombinationTerm {
        body: body.into(),
        dir,
        coef,
    }
}

/// A stick-slip centre plate's breakaway, stiffness and damping in SI, checked (positive,
/// positive, not negative) and named by their fields.
pub(crate) fn slider_values(
    c: &Conv,
    breakaway: f64,
    stiffness: f64,
    damping: f64,
) -> Result<(f64, f64, f64), FieldError> {
    Ok((
        c.pos("truck.secondary.yaw.breakaway", breakaway, Quantity::Moment)?,
        c.pos(
            "truck.secondary.yaw.stiffness",
            stiffness,
            Quantity::RotationalStiffness,
        )?,
        c.nonneg(
            "truck.secondary.yaw.damping",
            damping,
            Quantity::RotationalDamping,
        )?,
    ))
}

/// The wheelset type of a template in SI, as a topology file in SI writes it.
fn wheelset_si(c: &Conv, w: &WheelsetDef) -> Result<WheelsetDef, FieldError> {
    let f = |s: &str| format!("wheelset.{s}");
    let coeffs = |name: &str, d: &CoefficientsDef| -> Result<CoefficientsDef, FieldError> {
        let p = |s: &str| format!("wheelset.contact.{name}.{s}");
        Ok(CoefficientsDef {
            f11: c.v(&p("f11"), d.f11, Quantity::Force)?,
            f12: c.v(&p("f12"), d.f12, Quantity::Moment)?,
            f22: c.v(&p("f22"), d.f22, Quantity::Moment)?
                * c.v(&p("f22"), 1.0, Quantity::Length)?,
            f33: c.v(&p("f33"), d.f33, Quantity::Force)?,
        })
    };
    let cd = &w.contact;
    Ok(WheelsetDef {
        weight: c.v(&f("weight"), w.weight, Quantity::Force)?,
        roll_inertia: c.v(&f("roll_inertia"), w.roll_inertia, Quantity::Inertia)?,
        spin_inertia: c.v(&f("spin_inertia"), w.spin_inertia, Quantity::Inertia)?,
        yaw_inertia: c.v(&f("yaw_inertia"), w.yaw_inertia, Quantity::Inertia)?,
        drive_torque: c.v(&f("drive_torque"), w.drive_torque, Quantity::Moment)?,
        contact: ContactDef {
            geometry: geometry_si(c, "wheelset.contact.geometry", &cd.geometry)?,
            creep_law: cd.creep_law,
            tread: coeffs("tread", &cd.tread)?,
            flange: coeffs("flange", &cd.flange)?,
            nominal_load: c.v(
                "wheelset.contact.nominal_load",
                cd.nominal_load,
                Quantity::Force,
            )?,
            load_scaling: cd.load_scaling,
            mu_tread: cd.mu_tread,
            mu_flange: cd.mu_flange,
            flange_contact: match cd.flange_contact {
                FlangeContactDef::Rigid => FlangeContactDef::Rigid,
                FlangeContactDef::Hertz { load, approach } => FlangeContactDef::Hertz {
                    load: c.v(
                        "wheelset.contact.flange_contact.load",
                        load,
                        Quantity::Force,
                    )?,
                    approach: c.v(
                        "wheelset.contact.flange_contact.approach",
                        approach,
                        Quantity::Length,
                    )?,
                },
            },
            normal: match &cd.normal {
                NormalContactDef::Rigid => NormalContactDef::Rigid,
                NormalContactDef::Elastic(d) => {
                    NormalContactDef::Elastic(def_in_si(c, "wheelset.contact.normal.Elastic", d)?)
                }
            },
        },
    })
}

/// Stations (m, relative to the carbody centre, forward positive) of the wheelsets, front to
/// rear: each truck's leading and trailing axle at `±b` from its centre.
pub fn wheelset_stations(def: &VehicleDef) -> Result<Vec<f64>, FieldError> {
    let c = Conv { units: def.units };
    let b = c.pos(
        "truck.half_wheelbase",
        def.truck.half_wheelbase,
        Quantity::Length,
    )?;
    let mut out = Vec::with_capacity(2 * def.trucks.len());
    for (ti, p) in def.trucks.iter().enumerate() {
        let st = c.v(
            &format!("trucks[{ti}].station"),
            p.station,
            Quantity::Length,
        )?;
        out.extend([st + b, st - b]);
    }
    Ok(out)
}

/// The template `def` as a flat topology in SI, its wheelsets' centres at the nominal
/// rolling radius `r0` (m) of its contact geometry. Every value is checked and a refused one
/// named by its field in the template.
pub fn to_topology(def: &VehicleDef, r0: f64) -> Result<TopologyDef, FieldError> {
    let c = Conv { units: def.units };
    let invalid = |field: &str, message: String| FieldError::new(field, message);
    // values more than 1000 times outside any rail vehicle's are refused (the warnings of
    // that check are the program's to report)
    if let Some(f) = crate::plausibility::check(def)
        .into_iter()
        .find(|f| f.severity == crate::plausibility::Severity::Refusal)
    {
        return Err(invalid(&f.field, f.message));
    }
    let g = super::expand::gravity(&c, def.gravity)?;
    if def.trucks.is_empty() {
        return Err(invalid(
            "trucks",
            "at least one truck placement is needed".into(),
        ));
    }
    let w = &def.wheelset;
    let t = &def.truck;
    let cb = &def.carbody;
    let b = c.pos("truck.half_wheelbase", t.half_wheelbase, Quantity::Length)?;
    // a truck's name starts its bodies' and elements' channel names (`truck1.y`) and the
    // `--set` paths (`trucks.truck1.station`): letters, digits, `_` and `-` only
    for (i, p) in def.trucks.iter().enumerate() {
        let ok = |ch: char| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-';
        if p.name.is_empty() || !p.name.chars().all(ok) {
            return Err(invalid(
                &format!("trucks[{i}].name"),
                format!(
                    "{:?} must be a non-empty name of ASCII letters, digits, `_` and `-` (it \
                     names the truck's channels and `--set` paths)",
                    p.name
                ),
            ));
        }
        if let Some(j) = def.trucks[..i].iter().position(|q| q.name == p.name) {
            return Err(invalid(
                &format!("trucks[{i}].name"),
                format!(
                    "duplicate truck name: {:?} is already the name of trucks[{j}]",
                    p.name
                ),
            ));
        }
    }
    // trucks closer than a wheelbase would put wheelsets on top of each other
    let stations: Vec<f64> = def
        .trucks
        .iter()
        .enumerate()
        .map(|(i, p)| c.v(&format!("trucks[{i}].station"), p.station, Quantity::Length))
        .collect::<Result<_, _>>()?;
    for (i, pi) in def.trucks.iter().enumerate() {
        for (j, pj) in def.trucks.iter().enumerate().skip(i + 1) {
            let gap = stations[j] - stations[i];
            if gap.is_nan() || gap.abs() < 2.0 * b {
                return Err(invalid(
                    &format!("trucks[{j}].station"),
                    format!(
                        "{} is closer to trucks[{i}] ({}) than the truck's wheelbase",
                        pj.station, pi.station
                    ),
                ));
            }
        }
    }
    // the wheelset type, checked under the template's field names
    wheelset_type(&c, "wheelset", w, g)?;
    let h_tp = c.nonneg("truck.primary_height", t.primary_height, Quantity::Length)?;
    let h_ts = c.nonneg(
        "truck.secondary_height",
        t.secondary_height,
        Quantity::Length,
    )?;
    let h_cs = c.nonneg(
        "carbody.height_above_secondary",
        cb.height_above_secondary,
        Quantity::Length,
    )?;
    let dp = c.pos(
        "truck.primary.half_spacing",
        t.primary.half_spacing,
        Quantity::Length,
    )?;
    let ds = c.pos(
        "truck.secondary.half_spacing",
        t.secondary.half_spacing,
        Quantity::Length,
    )?;
    let ws_station = wheelset_stations(def)?;
    let ws_names: Vec<String> = (0..ws_station.len())
        .map(|k| format!("ws{}", k + 1))
        .collect();
    let wheelsets: Vec<WheelsetEntry> = ws_names
        .iter()
        .zip(&ws_station)
        .enumerate()
        .map(|(k, (name, st))| WheelsetEntry {
            name: name.clone(),
            kind: WHEELSET_TYPE.into(),
            station: *st,
            frame: Some(def.trucks[k / 2].name.clone()),
        })
        .collect();
    let mut bodies = Vec::new();
    for (ti, p) in def.trucks.iter().enumerate() {
        let (wa, wb) = (&ws_names[2 * ti], &ws_names[2 * ti + 1]);
        let half = |d: Dir| CouplingDef {
            dir: d,
            terms: vec![
                CouplingTerm {
                    body: wa.clone(),
                    dir: d,
                    coef: 0.5,
                },
                CouplingTerm {
                    body: wb.clone(),
                    dir: d,
                    coef: 0.5,
                },
            ],
        };
        let roll = c.pos("truck.roll_inertia", t.roll_inertia, Quantity::Inertia)?;
        bodies.push(BodyEntry {
            name: p.name.clone(),
            role: Role::Frame,
            mass: None,
            weight: Some(c.pos("truck.weight", t.weight, Quantity::Force)?),
            inertia: [
                roll,
                roll,
                c.pos("truck.yaw_inertia", t.yaw_inertia, Quantity::Inertia)?,
            ],
            station: stations[ti],
            height: r0 + h_tp,
            free: vec![Dir::Y, Dir::Yaw],
            couplings: vec![half(Dir::Z), half(Dir::Roll)],
        });
    }
    let n_trucks = def.trucks.len() as f64;
    let cb_roll = c.pos("carbody.roll_inertia", cb.roll_inertia, Quantity::Inertia)?;
    bodies.push(BodyEntry {
        name: "carbody".into(),
        role: Role::Carbody,
        mass: None,
        weight: Some(c.pos("carbody.weight", cb.weight, Quantity::Force)?),
        inertia: [
            cb_roll,
            cb_roll,
            c.pos("carbody.yaw_inertia", cb.yaw_inertia, Quantity::Inertia)?,
        ],
        station: 0.0,
        height: r0 + h_tp + h_ts + h_cs,
        free: vec![Dir::Y, Dir::Yaw, Dir::Roll],
        couplings: vec![CouplingDef {
            dir: Dir::Z,
            terms: def
                .trucks
                .iter()
                .map(|p| CouplingTerm {
                    body: p.name.clone(),
                    dir: Dir::Z,
                    coef: 1.0 / n_trucks,
                })
                .collect(),
        }],
    });
    // suspension elements
    let kpx = c.nonneg("truck.primary.kx", t.primary.kx, Quantity::Stiffness)?;
    let cpx = c.nonneg("truck.primary.cx", t.primary.cx, Quantity::Damping)?;
    let kpy = c.nonneg("truck.primary.ky", t.primary.ky, Quantity::Stiffness)?;
    let cpy = c.nonneg("truck.primary.cy", t.primary.cy, Quantity::Damping)?;
    let ksy = c.nonneg("truck.secondary.ky", t.secondary.ky, Quantity::Stiffness)?;
    let csy = c.nonneg("truck.secondary.cy", t.secondary.cy, Quantity::Damping)?;
    let ksz = c.nonneg("truck.secondary.kz", t.secondary.kz, Quantity::Stiffness)?;
    let csz = c.nonneg("truck.secondary.cz", t.secondary.cz, Quantity::Damping)?;
    let kb2 = c.nonneg(
        "truck.interaxle.bending",
        t.interaxle.bending,
        Quantity::RotationalStiffness,
    )?;
    let cb2 = c.nonneg(
        "truck.interaxle.bending_damping",
        t.interaxle.bending_damping,
        Quantity::RotationalDamping,
    )?;
    let ks2 = c.nonneg(
        "truck.interaxle.shear",
        t.interaxle.shear,
        Quantity::Stiffness,
    )?;
    let cs2 = c.nonneg(
        "truck.interaxle.shear_damping",
        t.interaxle.shear_damping,
        Quantity::Damping,
    )?;
    // steering gains: finite, and with the linkage they act through (B-19 offsets in series
    // with k_b2, B-20 with k_s2): without it they would silently do nothing
    for (name, gains) in [("g", &t.steering.g[..]), ("h", &t.steering.h[..])] {
        if let Some((i, v)) = gains.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(invalid(
                &format!("truck.steering.{name}[{i}]"),
                format!("{v} is not finite"),
            ));
        }
    }
    if t.steering.g.iter().any(|&v| v != 0.0) && kb2 == 0.0 && cb2 == 0.0 {
        return Err(invalid(
            "truck.steering.g",
            "curvature gains act through the interaxle bending linkage, but \
             truck.interaxle.bending and bending_damping are both zero"
                .into(),
        ));
    }
    if t.steering.h.iter().any(|&v| v != 0.0) && ks2 == 0.0 && cs2 == 0.0 {
        return Err(invalid(
            "truck.steering.h",
            "cant-deficiency gains act through the interaxle shear linkage, but \
             truck.interaxle.shear and shear_damping are both zero"
                .into(),
        ));
    }
    let mut elements: Vec<ElementEntry> = Vec::new();
    for (ti, p) in def.trucks.iter().enumerate() {
        let tn = p.name.as_str();
        let st = stations[ti];
        let sigma = if st >= 0.0 { 1.0 } else { -1.0 };
        let (wa, wb) = (ws_names[2 * ti].as_str(), ws_names[2 * ti + 1].as_str());
        for (wn, x) in [(wa, b), (wb, -b)] {
            for (side, s) in [("left", 1.0), ("right", -1.0)] {
                elements.push(ElementEntry::SpringDamper(SpringDamperDef {
                    name: format!("{wn}.primary.{side}"),
                    from: marker(tn, [x, s * dp, -h_tp]),
                    to: marker(wn, [0.0, s * dp, 0.0]),
                    k: [kpx, kpy, 0.0],
                    c: [cpx, cpy, 0.0],
                    preload: [0.0; 3],
                    d0: [0.0; 3],
                }));
            }
        }
        for (side, s) in [("left", 1.0), ("right", -1.0)] {
            elements.push(ElementEntry::SpringDamper(SpringDamperDef {
                name: format!("{tn}.secondary.{side}"),
                from: marker(tn, [0.0, s * ds, h_ts]),
                to: marker("carbody", [st, s * ds, -h_cs]),
                k: [0.0, ksy, ksz],
                c: [0.0, csy, csz],
                preload: [0.0; 3],
                d0: [0.0; 3],
            }));
        }
        let gg = t.steering.g;
        let hh = t.steering.h;
        if kb2 > 0.0 || cb2 > 0.0 {
            let (g1, g2, g3, g4, g5, g6) = (gg[0], gg[1], gg[2], gg[3], gg[4], gg[5]);
            let mut terms = vec![
                term(wa, Dir::Yaw, 1.0 - sigma * (g1 + g5)),
                term(wb, Dir::Yaw, -1.0 - sigma * (g1 + g5)),
            ];
            let ylin = sigma * (g2 + g6) / b;
            if ylin != 0.0 || g3 != 0.0 {
                terms.push(term(wa, Dir::Y, -ylin - sigma * g3));
                terms.push(term(wb, Dir::Y, ylin - sigma * g3));
            }
            if g1 + g2 + g4 != 0.0 {
                terms.push(term("carbody", Dir::Yaw, 2.0 * sigma * (g1 + g2 + g4)));
            }
            if g4 - g5 - g6 != 0.0 {
                terms.push(term(tn, Dir::Yaw, -2.0 * sigma * (g4 - g5 - g6)));
            }
            if g3 != 0.0 {
                terms.push(term(tn, Dir::Y, 2.0 * sigma * g3));
            }
            elements.push(ElementEntry::LinearCombination(LinearCombinationDef {
                name: format!("{tn}.interaxle_bending"),
                frame: tn.into(),
                terms,
                d0: 0.0,
                k: kb2,
                c: cb2,
            }));
        }
        if ks2 > 0.0 || cs2 > 0.0 {
            let (h1, h2, h3) = (hh[0], hh[1], hh[2]);
            let mut terms = vec![
                term(wa, Dir::Y, 1.0 - h1 - h3),
                term(wb, Dir::Y, -1.0 - h1 - h3),
                term(wa, Dir::Yaw, -b),
                term(wb, Dir::Yaw, -b),
            ];
            if h1 + h2 != 0.0 {
                // carbody lateral at the truck: centre of mass plus yaw lever
                terms.push(term("carbody", Dir::Y, 2.0 * (h1 + h2)));
                terms.push(term("carbody", Dir::Yaw, 2.0 * (h1 + h2) * st));
            }
            if h3 - h2 != 0.0 {
                terms.push(term(tn, Dir::Y, 2.0 * (h3 - h2)));
            }
            elements.push(ElementEntry::LinearCombination(LinearCombinationDef {
                name: format!("{tn}.interaxle_shear"),
                frame: tn.into(),
                terms,
                d0: 0.0,
                k: ks2,
                c: cs2,
            }));
        }
        match t.secondary.yaw {
            SecondaryYawDef::Friction {
                breakaway,
                band_slope,
                rate,
            } => elements.push(ElementEntry::CoulombFriction(CoulombDef {
                name: format!("{tn}.centre_plate"),
                from: "carbody".into(),
                to: tn.into(),
                axis: Dir::Yaw,
                breakaway: c.pos("truck.secondary.yaw.breakaway", breakaway, Quantity::Moment)?,
                band_slope: c.pos(
                    "truck.secondary.yaw.band_slope",
                    band_slope,
                    Quantity::RotationalDamping,
                )?,
                locate_kinks: true,
                rate,
            })),
            SecondaryYawDef::SpringSlider {
                breakaway,
                stiffness,
                damping,
            } => {
                let (breakaway, stiffness, damping) =
                    slider_values(&c, breakaway, stiffness, damping)?;
                elements.push(ElementEntry::SpringSlider(SpringSliderDef {
                    name: format!("{tn}.centre_plate"),
                    from: "carbody".into(),
                    to: tn.into(),
                    axis: Dir::Yaw,
                    breakaway,
                    stiffness,
                    damping,
                }))
            }
            SecondaryYawDef::SpringDamper { stiffness, damping } => {
                elements.push(ElementEntry::RotationalSpringDamper(RotationalDef {
                    name: format!("{tn}.secondary_yaw"),
                    from: "carbody".into(),
                    to: tn.into(),
                    axis: Dir::Yaw,
                    k: c.nonneg(
                        "truck.secondary.yaw.stiffness",
                        stiffness,
                        Quantity::RotationalStiffness,
                    )?,
                    c: c.nonneg(
                        "truck.secondary.yaw.damping",
                        damping,
                        Quantity::RotationalDamping,
                    )?,
                }))
            }
            SecondaryYawDef::Free => {}
        }
    }
    let mut wheelset_types = BTreeMap::new();
    wheelset_types.insert(WHEELSET_TYPE.to_string(), wheelset_si(&c, w)?);
    Ok(TopologyDef {
        name: def.name.clone(),
        units: UnitSystem::Si,
        gravity: Some(g),
        rails: RailsDef {
            stiffness: c.pos("rails.stiffness", def.rails.stiffness, Quantity::Stiffness)?,
            damping: c.pos("rails.damping", def.rails.damping, Quantity::Damping)?,
        },
        wheelset_types,
        assemblies: BTreeMap::new(),
        bodies,
        wheelsets,
        elements,
        place: Vec::new(),
    })
}
