//! The tables and the summary of `dycurv describe`: `bodies.csv`, `elements.csv` (as CSV
//! text, which [`crate::output::RunDir::write_table`] writes as CSV and/or Parquet) and
//! `describe.json`, in the chosen unit system with the unit in each header (`mass [slug]`).

use std::collections::BTreeMap;

use dycurv_multibody::elements::ElementDef;
use dycurv_multibody::model_def::ElementSpec;
use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_multibody::Dir;
use serde_json::json;

use super::{Declared, ElementView};
use crate::error::CliError;
use crate::output::{format_number, Summary};

/// `v` rounded to the 10 significant digits of a result file (unit conversion's last-digit
/// noise removed), for the summary.
fn round10(v: f64) -> f64 {
    format_number(v).parse().unwrap_or(v)
}

/// A number in `units` (converted from SI) as a result file writes it.
fn num(units: UnitSystem, v: f64, q: Quantity) -> String {
    format_number(units.from_si(v, q))
}

/// A value with its unit label: `1970176.9 N/m`.
fn val(units: UnitSystem, v: f64, q: Quantity) -> String {
    format!("{} {}", num(units, v, q), units.label(q))
}

/// Three values with their unit label: `(0, 1, 2) N/m`.
fn val3(units: UnitSystem, v: [f64; 3], q: Quantity) -> String {
    let parts: Vec<String> = v.iter().map(|x| num(units, *x, q)).collect();
    format!("({}) {}", parts.join(", "), units.label(q))
}

/// A ratio `coef` of direction `to` per unit of direction `from` (a coupling's or a linkage's
/// coefficient) in `units`: a length per radian where a translation follows a rotation, its
/// inverse the other way round, a plain number otherwise.
fn ratio(units: UnitSystem, coef: f64, to: Dir, from: Dir) -> String {
    let l = units.factor_to_si(Quantity::Length);
    format_number(match (to.is_rotation(), from.is_rotation()) {
        (false, true) => coef / l,
        (true, false) => coef * l,
        _ => coef,
    })
}

/// `c1 body1.Dir1 + c2 body2.Dir2 ...` of terms relative to direction `to`.
fn combination<'a>(
    units: UnitSystem,
    to: Dir,
    terms: impl Iterator<Item = (&'a str, Dir, f64)>,
) -> String {
    let parts: Vec<String> = terms
        .map(|(body, dir, coef)| format!("{} {body}.{dir:?}", ratio(units, coef, to, dir)))
        .collect();
    parts.join(" + ")
}

/// The force and damping quantities of an element acting along `axis`.
fn along(axis: Dir) -> (Quantity, Quantity, Quantity, Quantity) {
    if axis.is_rotation() {
        (
            Quantity::Moment,
            Quantity::RotationalStiffness,
            Quantity::RotationalDamping,
            Quantity::Angle,
        )
    } else {
        (
            Quantity::Force,
            Quantity::Stiffness,
            Quantity::Damping,
            Quantity::Length,
        )
    }
}

/// An element's parameters as text in `units` (every value with its unit, `;` between them).
pub fn parameters(spec: &ElementSpec, units: UnitSystem) -> String {
    use Quantity as Q;
    let v = |x: f64, q: Q| val(units, x, q);
    let v3 = |x: [f64; 3], q: Q| val3(units, x, q);
    let mut p: Vec<String> = Vec::new();
    match spec {
        ElementSpec::Force(d) => match d {
            ElementDef::SpringDamper(e) => {
                p.push(format!("k {}", v3(e.k, Q::Stiffness)));
                p.push(format!("c {}", v3(e.c, Q::Damping)));
                if e.preload != [0.0; 3] {
                    p.push(format!("preload {}", v3(e.preload, Q::Force)));
                }
                if e.d0 != [0.0; 3] {
                    p.push(format!("d0 {}", v3(e.d0, Q::Length)));
                }
            }
            ElementDef::Bushing(e) => {
                p.push(format!("k {}", v3(e.k, Q::Stiffness)));
                p.push(format!("c {}", v3(e.c, Q::Damping)));
                p.push(format!("k_rot {}", v3(e.k_rot, Q::RotationalStiffness)));
                p.push(format!("c_rot {}", v3(e.c_rot, Q::RotationalDamping)));
            }
            ElementDef::RotationalSpringDamper(e) => {
                p.push(format!("axis {:?}", e.axis));
                p.push(format!("k {}", v(e.k, Q::RotationalStiffness)));
                p.push(format!("c {}", v(e.c, Q::RotationalDamping)));
            }
            ElementDef::CoulombFriction(e) => {
                let (f, _, c, _) = along(e.axis);
                p.push(format!("axis {:?}", e.axis));
                p.push(format!("breakaway {}", v(e.breakaway, f)));
                p.push(format!("band_slope {}", v(e.band_slope, c)));
                p.push(format!("rate {:?}", e.rate));
            }
            ElementDef::TableSpring(e) => {
                let l = |x: &[f64], q: Q| {
                    let parts: Vec<String> = x.iter().map(|x| num(units, *x, q)).collect();
                    format!("({}) {}", parts.join(", "), units.label(q))
                };
                p.push(format!("axis {:?}", e.axis));
                p.push(format!("deflection {}", l(&e.deflection, Q::Length)));
                p.push(format!("force {}", l(&e.force, Q::Force)));
                p.push(format!("c {}", v(e.c, Q::Damping)));
            }
            ElementDef::BumpStop(e) => {
                p.push(format!("axis {:?}", e.axis));
                p.push(format!("clearance {}", v(e.clearance, Q::Length)));
                p.push(format!("k {}", v(e.k, Q::Stiffness)));
                p.push(format!("c {}", v(e.c, Q::Damping)));
            }
            ElementDef::LinearCombination(e) => {
                let first = e.terms.first().map_or(Dir::Y, |t| t.dir);
                let (_, k, c, d) = along(first);
                p.push(format!("frame {}", e.frame));
                p.push(format!(
                    "deflection {}",
                    combination(
                        units,
                        first,
                        e.terms.iter().map(|t| (t.body.as_str(), t.dir, t.coef))
                    )
                ));
                p.push(format!("d0 {}", v(e.d0, d)));
                p.push(format!("k {}", v(e.k, k)));
                p.push(format!("c {}", v(e.c, c)));
            }
        },
        ElementSpec::SpringSlider(e) => {
            let (f, k, c, _) = along(e.axis);
            p.push(format!("axis {:?}", e.axis));
            p.push(format!("breakaway {}", v(e.breakaway, f)));
            p.push(format!("stiffness {}", v(e.stiffness, k)));
            p.push(format!("damping {}", v(e.damping, c)));
        }
        ElementSpec::Plugin(e) => p.push(format!("kind {}", e.kind)),
    }
    p.join("; ")
}

/// Rows (the header first) as CSV text.
fn csv_text(rows: &[Vec<String>]) -> Result<String, CliError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.write_record(r)
            .map_err(|e| CliError::Internal(format!("table as CSV: {e}")))?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| CliError::Internal(format!("table as CSV: {e}")))?;
    String::from_utf8(bytes).map_err(|e| CliError::Internal(format!("table as CSV: {e}")))
}

/// `name [unit]`.
fn head(name: &str, units: UnitSystem, q: Quantity) -> String {
    format!("{name} [{}]", units.label(q))
}

/// `bodies.csv`: one row per body of the model (the wheelsets first, front to rear, then the
/// other bodies in the order the model holds them): name, role, mass, the moments of inertia
/// about roll, pitch (a wheelset's spin) and yaw, station ahead of the vehicle's origin,
/// height of the centre of mass above the top of rail, the free directions, whether it spins,
/// its coupled directions as `Dir = c body.Dir + ...`, and for a wheelset its type, frame and
/// contact-geometry source.
pub fn bodies_csv(d: &Declared, units: UnitSystem) -> Result<String, CliError> {
    use Quantity as Q;
    let mut rows = vec![vec![
        "name".to_string(),
        "role".to_string(),
        head("mass", units, Q::Mass),
        head("roll_inertia", units, Q::Inertia),
        head("pitch_inertia", units, Q::Inertia),
        head("yaw_inertia", units, Q::Inertia),
        head("station", units, Q::Length),
        head("height", units, Q::Length),
        "free".to_string(),
        "spin".to_string(),
        "couplings".to_string(),
        "wheelset_type".to_string(),
        "frame".to_string(),
        "geometry".to_string(),
    ]];
    for b in &d.vehicle.model.bodies {
        let free: Vec<String> = b.dofs.iter().map(|x| format!("{x:?}")).collect();
        let couplings: Vec<String> = b
            .couplings
            .iter()
            .map(|c| {
                format!(
                    "{:?} = {}",
                    c.dir,
                    combination(
                        units,
                        c.dir,
                        c.terms.iter().map(|t| (t.body.as_str(), t.dir, t.coef))
                    )
                )
            })
            .collect();
        let ws = d.wheelset(&b.name);
        rows.push(vec![
            b.name.clone(),
            d.role(&b.name).to_string(),
            num(units, b.mass, Q::Mass),
            num(units, b.inertia[0], Q::Inertia),
            num(units, b.inertia[1], Q::Inertia),
            num(units, b.inertia[2], Q::Inertia),
            num(units, b.station, Q::Length),
            num(units, b.height, Q::Length),
            free.join(" "),
            b.spin.to_string(),
            couplings.join("; "),
            ws.map(|w| w.kind.clone()).unwrap_or_default(),
            ws.and_then(|w| w.frame.clone()).unwrap_or_default(),
            ws.and_then(|w| d.sources.get(&w.kind))
                .map(|s| s.long(units))
                .unwrap_or_default(),
        ]);
    }
    csv_text(&rows)
}

/// `elements.csv`: one row per element in the order the model builds them (the wheel/rail
/// contacts, one per wheelset, left out): name, kind, the bodies it acts between (`body_b`
/// lists every further body of a linkage), the positions of its two markers relative to their
/// bodies' centres of mass (empty for the elements acting between the bodies themselves:
/// friction, rotational springs, linkages) and its parameters as text.
pub fn elements_csv(d: &Declared, units: UnitSystem) -> Result<String, CliError> {
    let mut header = vec![
        "name".to_string(),
        "kind".to_string(),
        "body_a".to_string(),
        "body_b".to_string(),
    ];
    for m in ["a", "b"] {
        for c in ["x", "y", "z"] {
            header.push(head(&format!("marker_{m}_{c}"), units, Quantity::Length));
        }
    }
    header.push("parameters".to_string());
    let mut rows = vec![header];
    for e in d.elements() {
        let mut row = vec![
            e.spec.name().to_string(),
            e.kind.to_string(),
            e.bodies.first().copied().unwrap_or("").to_string(),
            e.bodies.get(1..).map(|b| b.join(" ")).unwrap_or_default(),
        ];
        match e.markers {
            Some((a, b)) => {
                for p in a.iter().chain(&b) {
                    row.push(num(units, *p, Quantity::Length));
                }
            }
            None => row.extend(std::iter::repeat_n(String::new(), 6)),
        }
        row.push(parameters(e.spec, units));
        rows.push(row);
    }
    csv_text(&rows)
}

/// Elements by kind, counted.
pub fn kinds(elements: &[ElementView<'_>]) -> BTreeMap<&'static str, usize> {
    let mut by_kind = BTreeMap::new();
    for e in elements {
        *by_kind.entry(e.kind).or_insert(0) += 1;
    }
    by_kind
}

/// `describe.json`: the file (path, description, form, unit system), the counts (bodies
/// other than wheelsets, wheelsets, bodies by role, elements, contacts, free coordinates,
/// spins, element states, ODE states, algebraic unknowns), the bodies of each role, the
/// elements by kind and the wheelsets (type, station, frame, rolling radius, geometry).
pub fn summary(d: &Declared, units: UnitSystem) -> Result<Summary, CliError> {
    let elements = d.elements();
    let bodies = &d.vehicle.model.bodies;
    let mut roles: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for b in bodies {
        roles.entry(d.role(&b.name)).or_default().push(&b.name);
    }
    let by_role: BTreeMap<&str, usize> = roles.iter().map(|(r, n)| (*r, n.len())).collect();
    let s = d.states;
    let len = Quantity::Length;
    let wheelsets: Vec<serde_json::Value> = d
        .vehicle
        .wheelsets
        .iter()
        .map(|w| {
            let radius = d.body(&w.body).map_or(0.0, |b| b.height);
            // a wheelset without a frame has no `frame` (a JSON null would read as a NaN)
            let mut o = json!({
                "name": w.body,
                "type": w.kind,
                "station": round10(units.from_si(w.station, len)),
                "rolling_radius": round10(units.from_si(radius, len)),
                "geometry": d.sources.get(&w.kind).map(|s| s.long(units)).unwrap_or_default(),
            });
            if let Some(f) = &w.frame {
                o["frame"] = json!(f);
            }
            o
        })
        .collect();
    let mut out = Summary::new(units.name());
    out.set("model", d.path.display().to_string())?;
    out.set("name", d.file.name())?;
    out.set("form", d.form())?;
    out.set("file_units", d.file.units().name())?;
    out.set("length_unit", units.label(len))?;
    out.set(
        "counts",
        json!({
            "bodies": bodies.len() - d.vehicle.wheelsets.len(),
            "wheelsets": d.vehicle.wheelsets.len(),
            "bodies_with_wheelsets": bodies.len(),
            "by_role": by_role,
            "elements": elements.len(),
            "contacts": d.vehicle.wheelsets.len(),
            "free_coordinates": s.free_coordinates,
            "spins": s.spins,
            "element_states": s.element_states,
            "ode_states": s.ode,
            "algebraic_unknowns": s.algebraic,
        }),
    )?;
    out.set("roles", &roles)?;
    out.set("elements_by_kind", kinds(&elements))?;
    out.set("wheelsets", wheelsets)?;
    Ok(out)
}
