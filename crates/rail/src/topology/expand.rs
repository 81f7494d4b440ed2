//! Expansion of a topology file: its placement tree walked once, names resolved, values
//! converted to SI and checked, into the flat [`VehicleModel`].
//!
//! Rules (documented for files in `models/README.md`):
//! - inside an assembly, `{name}` in a name stands for the placement's name, and `{X}` for
//!   the final name of the assembly's own body or wheelset `X`;
//! - a body reference (marker, coupling term, friction end, linkage frame) names a body of the
//!   same assembly by its local name, and any other body by its final name;
//! - wheelsets are named `ws1`, `ws2`, ... by station, front to rear over the whole vehicle
//!   (ties in declaration order); a wheelset belongs to the frame (`role: Frame`) of its own
//!   assembly when there is exactly one;
//! - the model's bodies are the wheelsets, front first, then the other bodies in declaration
//!   order (depth first), reordered only where a coupling needs its master earlier; the
//!   elements keep declaration order, the contacts last.

use super::contact::{wheelset_type, WheelsetType};
use super::conv::{Conv, FieldError};
use super::file::{AssemblyDef, BodyEntry, ElementEntry, Replacement, Role, TopologyDef};
use crate::wheel_rail_contact::WheelsetGeometry;
use dycurv_multibody::elements::{CombinationTerm, ElementDef};
use dycurv_multibody::model_def::{ElementSpec, ModelDef};
use dycurv_multibody::units::Quantity;
use dycurv_multibody::{BodyDef, CouplingDef, CouplingTerm, Dir, MarkerDef};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A wheelset of the expanded vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelsetInfo {
    /// Body name (`ws1`, ...).
    pub body: String,
    /// Its type.
    pub kind: String,
    /// Station ahead of the vehicle's origin (m).
    pub station: f64,
    /// The frame it belongs to, if any.
    pub frame: Option<String>,
}

/// A vehicle described as a value, in SI: the model description of the core plus what the
/// rail plug-in needs to add the contacts and what the program needs to find the parts.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    /// Description.
    pub name: String,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Lateral rail stiffness per rail (N/m).
    pub rail_stiffness: f64,
    /// Lateral rail damping per rail (N s/m).
    pub rail_damping: f64,
    /// Wheelset types.
    pub wheelset_types: BTreeMap<String, WheelsetType>,
    /// Bodies (the wheelsets first) and elements, without the contacts.
    pub model: ModelDef,
    /// The wheelsets, front first.
    pub wheelsets: Vec<WheelsetInfo>,
    /// Role of every body that is not a wheelset, in body order.
    pub roles: Vec<(String, Role)>,
}

/// What a local name of an assembly stands for.
#[derive(Debug, Clone)]
enum Local {
    Body(String),
    Wheelset(usize),
}

struct Scope {
    locals: BTreeMap<String, Local>,
    origin: f64,
    placement: Option<String>,
}

struct PendingBody {
    entry: BodyEntry,
    name: String,
    station: f64,
    scope: usize,
    field: String,
}

struct PendingWheelset {
    kind: String,
    frame: Option<String>,
    station: f64,
    frame_scope: usize,
    field: String,
}

struct PendingElement {
    entry: ElementEntry,
    scope: usize,
    field: String,
}

#[derive(Default)]
struct Walk {
    scopes: Vec<Scope>,
    bodies: Vec<PendingBody>,
    wheelsets: Vec<PendingWheelset>,
    elements: Vec<PendingElement>,
}

/// `s` with `{name}` replaced by the placement's name (an error outside an assembly).
fn placement_name(s: &str, placement: Option<&str>, field: &str) -> Result<String, FieldError> {
    if !s.contains("{name}") {
        return Ok(s.to_string());
    }
    match placement {
        Some(p) => Ok(s.replace("{name}", p)),
        None => Err(FieldError::new(
            field,
            format!("{s:?}: `{{name}}` stands for a placement's name, and this is not inside a placed assembly"),
        )),
    }
}

impl Walk {
    // the placement's context (topology, assembly, name, station, replacements, prefix,
    // units) is what an assembly expands in; a struct for it would only rename the arguments
    #[allow(clippy::too_many_arguments)]
    fn assembly(
        &mut self,
        def: &TopologyDef,
        a: &AssemblyDef,
        field: &str,
        origins: &Origins,
        origin: f64,
        placement: Option<String>,
        stack: &mut Vec<String>,
        c: &Conv,
    ) -> Result<(), FieldError> {
        // the field of item `i` of a list: its replacement's, or the assembly's own
        let at = |from: &[Option<String>], list: &str, i: usize| {
            from.get(i)
                .cloned()
                .flatten()
                .unwrap_or_else(|| format!("{field}{list}[{i}]"))
        };
        let scope = self.scopes.len();
        self.scopes.push(Scope {
            locals: BTreeMap::new(),
            origin,
            placement: placement.clone(),
        });
        let pn = placement.as_deref();
        for (i, b) in a.bodies.iter().enumerate() {
            let f = at(&origins.bodies, "bodies", i);
            let name = placement_name(&b.name, pn, &format!("{f}.name"))?;
            let station = origin + c.v(&format!("{f}.station"), b.station, Quantity::Length)?;
            if self.scopes[scope]
                .locals
                .insert(name.clone(), Local::Body(name.clone()))
                .is_some()
            {
                return Err(FieldError::new(
                    format!("{f}.name"),
                    format!("{:?} is declared twice in this assembly", b.name),
                ));
            }
            self.bodies.push(PendingBody {
                entry: b.clone(),
                name,
                station,
                scope,
                field: f,
            });
        }
        for (i, w) in a.wheelsets.iter().enumerate() {
            let f = at(&origins.wheelsets, "wheelsets", i);
            if !def.wheelset_types.contains_key(&w.kind) {
                return Err(FieldError::new(
                    format!("{f}.type"),
                    format!(
                        "unknown wheelset type {:?} (the file's wheelset_types are: {})",
                        w.kind,
                        def.wheelset_types
                            .keys()
                            .cloned()
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
            let station = origin + c.v(&format!("{f}.station"), w.station, Quantity::Length)?;
            let k = self.wheelsets.len();
            let local = placement_name(&w.name, pn, &format!("{f}.name"))?;
            if self.scopes[scope]
                .locals
                .insert(local, Local::Wheelset(k))
                .is_some()
            {
                return Err(FieldError::new(
                    format!("{f}.name"),
                    format!("{:?} is declared twice in this assembly", w.name),
                ));
            }
            self.wheelsets.push(PendingWheelset {
                kind: w.kind.clone(),
                frame: w.frame.clone(),
                station,
                frame_scope: scope,
                field: f,
            });
        }
        for (i, e) in a.elements.iter().enumerate() {
            self.elements.push(PendingElement {
                entry: e.clone(),
                scope,
                field: at(&origins.elements, "elements", i),
            });
        }
        let mut seen: Vec<(&str, f64)> = Vec::new();
        for (i, p) in a.place.iter().enumerate() {
            let f = format!("{field}place[{i}]");
            let station = c.v(&format!("{f}.station"), p.station, Quantity::Length)?;
            if seen.iter().any(|(n, s)| *n == p.assembly && *s == station) {
                return Err(FieldError::new(
                    format!("{f}.station"),
                    format!(
                        "assembly {:?} is placed twice at station {}",
                        p.assembly, p.station
                    ),
                ));
            }
            seen.push((&p.assembly, station));
            let Some(sub) = def.assemblies.get(&p.assembly) else {
                return Err(FieldError::new(
                    format!("{f}.assembly"),
                    format!(
                        "unknown assembly {:?} (the file's assemblies are: {})",
                        p.assembly,
                        def.assemblies
                            .keys()
                            .cloned()
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            };
            if stack.contains(&p.assembly) {
                return Err(FieldError::new(
                    format!("{f}.assembly"),
                    format!(
                        "assembly {:?} places itself ({} -> {})",
                        p.assembly,
                        stack.join(" -> "),
                        p.assembly
                    ),
                ));
            }
            let name = placement_name(&p.name, pn, &format!("{f}.name"))?;
            let (sub, origins) = replaced(sub, &p.replace, &f)?;
            stack.push(p.assembly.clone());
            self.assembly(
                def,
                &sub,
                &format!("assemblies.{}.", p.assembly),
                &origins,
                origin + station,
                Some(name),
                stack,
                c,
            )?;
            stack.pop();
        }
        Ok(())
    }
}

/// Where the items of a placed assembly are written: `None` for an item as the assembly
/// declares it, the replacement's field (`place[1].replace[0]`) for one replaced.
#[derive(Default)]
struct Origins {
    bodies: Vec<Option<String>>,
    wheelsets: Vec<Option<String>>,
    elements: Vec<Option<String>>,
}

/// `a` with the items of `replace` put in place of those of the same local name, and where
/// each replaced item is written.
fn replaced(
    a: &AssemblyDef,
    replace: &[Replacement],
    field: &str,
) -> Result<(AssemblyDef, Origins), FieldError> {
    let mut out = a.clone();
    let mut origins = Origins {
        bodies: vec![None; a.bodies.len()],
        wheelsets: vec![None; a.wheelsets.len()],
        elements: vec![None; a.elements.len()],
    };
    for (i, r) in replace.iter().enumerate() {
        let f = format!("{field}.replace[{i}]");
        let missing = |n: &str| {
            FieldError::new(
                &f,
                format!("the assembly has no item named {n:?} to replace"),
            )
        };
        match r {
            Replacement::Body(b) => {
                let k = out.bodies.iter().position(|x| x.name == b.name);
                let k = k.ok_or_else(|| missing(&b.name))?;
                out.bodies[k] = b.clone();
                origins.bodies[k] = Some(f.clone());
            }
            Replacement::Wheelset(w) => {
                let k = out.wheelsets.iter().position(|x| x.name == w.name);
                let k = k.ok_or_else(|| missing(&w.name))?;
                out.wheelsets[k] = w.clone();
                origins.wheelsets[k] = Some(f.clone());
            }
            Replacement::Element(e) => {
                let k = out.elements.iter().position(|x| x.name() == e.name());
                let k = k.ok_or_else(|| missing(e.name()))?;
                out.elements[k] = e.clone();
                origins.elements[k] = Some(f.clone());
            }
        }
    }
    Ok((out, origins))
}

/// Resolves the names of one scope once the wheelsets are numbered.
struct Names<'a> {
    walk: &'a Walk,
    ws_names: &'a [String],
    stations: &'a BTreeMap<String, f64>,
    scope: usize,
    field: &'a str,
}

impl Names<'_> {
    fn local(&self, s: &str) -> Option<String> {
        self.walk.scopes[self.scope].locals.get(s).map(|l| match l {
            Local::Body(n) => n.clone(),
            Local::Wheelset(k) => self.ws_names[*k].clone(),
        })
    }
    /// A body reference: a local name, else a final name.
    fn body(&self, s: &str, field: &str) -> Result<String, FieldError> {
        let s = placement_name(s, self.walk.scopes[self.scope].placement.as_deref(), field)?;
        let n = self.local(&s).unwrap_or(s);
        if self.stations.contains_key(&n) {
            Ok(n)
        } else {
            Err(FieldError::new(
                field,
                format!("unknown body {n:?} (not a body or wheelset of this assembly, nor the final name of one)"),
            ))
        }
    }
    /// A name with `{name}` and `{X}` placeholders replaced.
    fn text(&self, s: &str, field: &str) -> Result<String, FieldError> {
        let mut out = String::new();
        let mut rest = s;
        while let Some(open) = rest.find('{') {
            out.push_str(&rest[..open]);
            let Some(close) = rest[open..].find('}') else {
                return Err(FieldError::new(field, format!("{s:?}: unclosed `{{`")));
            };
            let key = &rest[open + 1..open + close];
            let value = if key == "name" {
                placement_name(
                    "{name}",
                    self.walk.scopes[self.scope].placement.as_deref(),
                    field,
                )?
            } else {
                self.local(key).ok_or_else(|| {
                    FieldError::new(
                        field,
                        format!("{s:?}: `{{{key}}}` is not a body or wheelset of this assembly"),
                    )
                })?
            };
            out.push_str(&value);
            rest = &rest[open + close + 1..];
        }
        out.push_str(rest);
        Ok(out)
    }
    /// A marker: the body resolved, its position in SI relative to the body's centre.
    fn marker(&self, m: &MarkerDef, field: &str, c: &Conv) -> Result<MarkerDef, FieldError> {
        let body = self.body(&m.body, &format!("{field}.body"))?;
        let mut pos = c.v3(&format!("{field}.pos"), m.pos, Quantity::Length)?;
        if self
            .local(&placement_name(
                &m.body,
                self.walk.scopes[self.scope].placement.as_deref(),
                field,
            )?)
            .is_none()
        {
            // a body outside the assembly: the position is given from the assembly's origin
            pos[0] += self.walk.scopes[self.scope].origin - self.stations[&body];
        }
        Ok(MarkerDef { body, pos })
    }
    fn field(&self, s: &str) -> String {
        format!("{}.{s}", self.field)
    }
}

/// The quantity of a value along `dir`: `rotation` about an axis, else `translation`.
fn along(dir: Dir, rotation: Quantity, translation: Quantity) -> Quantity {
    if dir.is_rotation() {
        rotation
    } else {
        translation
    }
}
fn lin_q(dir: Dir) -> Quantity {
    along(dir, Quantity::Angle, Quantity::Length)
}
fn force_q(dir: Dir) -> Quantity {
    along(dir, Quantity::Moment, Quantity::Force)
}
fn stiff_q(dir: Dir) -> Quantity {
    along(dir, Quantity::RotationalStiffness, Quantity::Stiffness)
}
fn damp_q(dir: Dir) -> Quantity {
    along(dir, Quantity::RotationalDamping, Quantity::Damping)
}

/// A coefficient relating direction `of` to direction `to` (`to = coef * of`) in SI.
fn ratio(c: &Conv, field: &str, coef: f64, to: Dir, of: Dir) -> Result<f64, FieldError> {
    match (to.is_rotation(), of.is_rotation()) {
        (false, true) => c.v(field, coef, Quantity::Length),
        (true, false) => Ok(coef / c.v(field, 1.0, Quantity::Length)?),
        _ => c.v(field, coef, Quantity::Dimensionless),
    }
}

/// `axis` is a rotation (`rotation`) or a translation, as the element needs.
fn axis_kind(axis: Dir, rotation: bool, field: &str) -> Result<(), FieldError> {
    if axis.is_rotation() == rotation {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!(
                "the axis must be {}, got {axis:?}",
                if rotation {
                    "Roll, Pitch or Yaw"
                } else {
                    "X, Y or Z"
                }
            ),
        ))
    }
}

/// An element whose two ends are on one body acts on nothing: refused at the field of its
/// second end (`to`, or `to.body` of a marker).
fn two_bodies(from: &str, to: &str, field: String) -> Result<(), FieldError> {
    if from == to {
        Err(FieldError::new(
            field,
            format!(
                "the element connects body {to:?} to itself (its `from` and `to` are on the \
                 same body, so it would act on nothing)"
            ),
        ))
    } else {
        Ok(())
    }
}

fn element(e: &ElementEntry, n: &Names<'_>, c: &Conv) -> Result<ElementSpec, FieldError> {
    let spec = element_spec(e, n, c)?;
    let f = |s: &str| n.field(s);
    let ends = match &spec {
        ElementSpec::Force(d) => d.bodies().map(|(a, b)| (a.to_string(), b.to_string())),
        ElementSpec::SpringSlider(d) => Some((d.from.clone(), d.to.clone())),
        ElementSpec::Plugin(_) => None,
    };
    if let Some((a, b)) = ends {
        let marker = matches!(
            e,
            ElementEntry::SpringDamper(_)
                | ElementEntry::Bushing(_)
                | ElementEntry::TableSpring(_)
                | ElementEntry::BumpStop(_)
        );
        two_bodies(&a, &b, f(if marker { "to.body" } else { "to" }))?;
    }
    Ok(spec)
}

fn element_spec(e: &ElementEntry, n: &Names<'_>, c: &Conv) -> Result<ElementSpec, FieldError> {
    let f = |s: &str| n.field(s);
    Ok(match e {
        ElementEntry::SpringDamper(d) => {
            let mut d = d.clone();
            d.name = n.text(&d.name, &f("name"))?;
            d.from = n.marker(&d.from, &f("from"), c)?;
            d.to = n.marker(&d.to, &f("to"), c)?;
            d.k = c.nonneg3(&f("k"), d.k, Quantity::Stiffness)?;
            d.c = c.nonneg3(&f("c"), d.c, Quantity::Damping)?;
            d.preload = c.v3(&f("preload"), d.preload, Quantity::Force)?;
            d.d0 = c.v3(&f("d0"), d.d0, Quantity::Length)?;
            ElementSpec::Force(ElementDef::SpringDamper(d))
        }
        ElementEntry::Bushing(d) => {
            let mut d = d.clone();
            d.name = n.text(&d.name, &f("name"))?;
            d.from = n.marker(&d.from, &f("from"), c)?;
            d.to = n.marker(&d.to, &f("to"), c)?;
            d.k = c.nonneg3(&f("k"), d.k, Quantity::Stiffness)?;
            d.c = c.nonneg3(&f("c"), d.c, Quantity::Damping)?;
            d.k_rot = c.nonneg3(&f("k_rot"), d.k_rot, Quantity::RotationalStiffness)?;
            d.c_rot = c.nonneg3(&f("c_rot"), d.c_rot, Quantity::RotationalDamping)?;
            ElementSpec::Force(ElementDef::Bushing(d))
        }
        ElementEntry::RotationalSpringDamper(d) => {
            axis_kind(d.axis, true, &f("axis"))?;
            let mut d = d.clone();
            d.name = n.text(&d.name, &f("name"))?;
            d.from = n.body(&d.from, &f("from"))?;
            d.to = n.body(&d.to, &f("to"))?;
            d.k = c.nonneg(&f("k"), d.k, Quantity::RotationalStiffness)?;
            d.c = c.nonneg(&f("c"), d.c, Quantity::RotationalDamping)?;
            ElementSpec::Force(ElementDef::RotationalSpringDamper(d))
        }
        ElementEntry::CoulombFriction(d) => {
            let mut d = d.clone();
            d.name = n.text(&d.name, &f("name"))?;
            d.from = n.body(&d.from, &f("from"))?;
            d.to = n.body(&d.to, &f("to"))?;
            d.breakaway = c.pos(&f("breakaway"), d.breakaway, force_q(d.axis))?;
            d.band_slope = c.pos(&f("band_slope"), d.band_slope, damp_q(d.axis))?;
            ElementSpec::Force(ElementDef::CoulombFriction(d))
        }
        ElementEntry::TableSpring(d) => {
            axis_kind(d.axis, false, &f("axis"))?;
            if d.deflection.len() != d.force.len() || d.deflection.len() < 2 {
                return Err(FieldError::new(
                    f("force"),
                    format!(
                        "the table needs at least two points, as many forces as deflections \
                         (got {} deflections and {} forces)",
                        d.deflection.len(),
                        d.force.len()
                    ),
                ));
            }
            if let Some(i) = d
                .deflection
                .windows(2)
                .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
            {
                return Err(FieldError::new(
                    f(&format!("deflection[{}]", i + 1)),
                    "the deflections must be strictly increasing",
                ));
            }
            let mut d = d.clone();
            d.name = n.text(&d.name, &f("name"))?;
            d.from = n.marker(&d.from, &f("from"), c)?;
            d.to = n.marker(&d.to, &f("to"), c)?;
            for (i, x) in d.deflection.iter_mut().enumerate() {
                *x = c.v(&f(&format!("deflection[{i}]")), *x, lin_q(d.axis))?;
            }
            for (i, x) in d.force.iter_mut().enumerate() {
                *x = c.v(&f(&format!("force[{i}]")), *x, force_q(d.axis))?;
            }
            d.c = c.nonneg(&f("c"), d.c, damp_q(d.axis))?;
            ElementSpec::Force(ElementDef::TableSpring(d))
        }
        ElementEntry::BumpStop(d) => {
            axis_kind(d.axis, false, &f("axis"))?;
            let mut d = d.clone();
            d.name = n.text(&d.name, &f("name"))?;
            d.from = n.marker(&d.from, &f("from"), c)?;
            d.to = n.marker(&d.to, &f("to"), c)?;
            d.clearance = c.nonneg(&f("clearance"), d.clearance, lin_q(d.axis))?;
            d.k = c.pos(&f("k"), d.k, stiff_q(d.axis))?;
            d.c = c.nonneg(&f("c"), d.c, damp_q(d.axis))?;
            ElementSpec::Force(ElementDef::BumpStop(d))
        }
        ElementEntry::LinearCombination(d) => {
            let mut d = d.clone();
            d.name = n.text(&d.name, &f("name"))?;
            d.frame = n.body(&d.frame, &f("frame"))?;
            let Some(lead) = d.terms.first().map(|t| t.dir) else {
                return Err(FieldError::new(
                    f("terms"),
                    "a linear combination needs a term",
                ));
            };
            d.terms = d
                .terms
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    let tf = f(&format!("terms[{i}]"));
                    if matches!(t.dir, Dir::X | Dir::Pitch) {
                        return Err(FieldError::new(
                            format!("{tf}.dir"),
                            format!(
                                "a linear combination's terms are Y, Z, Roll or Yaw, not {:?}",
                                t.dir
                            ),
                        ));
                    }
                    Ok(CombinationTerm {
                        body: n.body(&t.body, &format!("{tf}.body"))?,
                        dir: t.dir,
                        coef: ratio(c, &format!("{tf}.coef"), t.coef, lead, t.dir)?,
                    })
                })
                .collect::<Result<_, FieldError>>()?;
            d.d0 = c.v(&f("d0"), d.d0, lin_q(lead))?;
            d.k = c.nonneg(&f("k"), d.k, stiff_q(lead))?;
            d.c = c.nonneg(&f("c"), d.c, damp_q(lead))?;
            ElementSpec::Force(ElementDef::LinearCombination(d))
        }
        ElementEntry::SpringSlider(d) => {
            let mut d = d.clone();
            d.name = n.text(&d.name, &f("name"))?;
            d.from = n.body(&d.from, &f("from"))?;
            d.to = n.body(&d.to, &f("to"))?;
            d.breakaway = c.pos(&f("breakaway"), d.breakaway, force_q(d.axis))?;
            d.stiffness = c.pos(&f("stiffness"), d.stiffness, stiff_q(d.axis))?;
            d.damping = c.nonneg(&f("damping"), d.damping, damp_q(d.axis))?;
            ElementSpec::SpringSlider(d)
        }
    })
}

/// The gravity a file declares, in SI (standard gravity when absent).
pub fn gravity(c: &Conv, g: Option<f64>) -> Result<f64, FieldError> {
    match g {
        Some(v) => c.pos("gravity", v, Quantity::Acceleration),
        None => Ok(dycurv_multibody::STANDARD_GRAVITY),
    }
}

/// Expand `def` into its SI model. `geometries` holds the prepared contact geometry of
/// every wheelset type (the wheelsets' centres are at the nominal rolling radius).
///
/// # Errors
/// A [`FieldError`] naming the field: an unknown body, wheelset type or assembly, a name
/// declared twice (a body, a wheelset or an element), an element between a body and itself,
/// an assembly placed twice at one station or inside itself, a mass or a free direction's
/// inertia that is not positive, a cycle of couplings, a value that cannot be converted.
pub fn expand(
    def: &TopologyDef,
    geometries: &BTreeMap<String, Arc<dyn WheelsetGeometry>>,
) -> Result<VehicleModel, FieldError> {
    let c = Conv { units: def.units };
    let g = gravity(&c, def.gravity)?;
    let mut types = BTreeMap::new();
    for (name, w) in &def.wheelset_types {
        types.insert(
            name.clone(),
            wheelset_type(&c, &format!("wheelset_types.{name}"), w, g)?,
        );
    }
    let mut walk = Walk::default();
    walk.assembly(
        def,
        &def.root(),
        "",
        &Origins::default(),
        0.0,
        None,
        &mut Vec::new(),
        &c,
    )?;
    if walk.wheelsets.is_empty() {
        return Err(FieldError::new(
            "wheelsets",
            "the vehicle has no wheelset (declare one in `wheelsets` or in a placed assembly)",
        ));
    }
    // wheelsets numbered front to rear
    let mut order: Vec<usize> = (0..walk.wheelsets.len()).collect();
    order.sort_by(|&a, &b| {
        walk.wheelsets[b]
            .station
            .total_cmp(&walk.wheelsets[a].station)
    });
    let mut ws_names = vec![String::new(); order.len()];
    for (k, &i) in order.iter().enumerate() {
        ws_names[i] = format!("ws{}", k + 1);
    }
    let mut stations: BTreeMap<String, f64> = BTreeMap::new();
    for (i, w) in walk.wheelsets.iter().enumerate() {
        stations.insert(ws_names[i].clone(), w.station);
    }
    for b in &walk.bodies {
        if stations.insert(b.name.clone(), b.station).is_some() {
            return Err(FieldError::new(
                format!("{}.name", b.field),
                format!(
                    "body {:?} exists already (in an assembly placed more than once, write \
                     `{{name}}` in its bodies' names)",
                    b.name
                ),
            ));
        }
    }
    // wheelset bodies
    let mut bodies: Vec<BodyDef> = Vec::new();
    let mut wheelsets = Vec::new();
    for &i in &order {
        let w = &walk.wheelsets[i];
        let t = &types[&w.kind];
        let r0 = geometries
            .get(&w.kind)
            .ok_or_else(|| FieldError::new(&w.field, "no contact geometry prepared"))?
            .nominal_radius()
            .map_err(|e| FieldError::new(&w.field, e.0))?;
        if !(r0.is_finite() && r0 > 0.0) {
            return Err(FieldError::new(
                format!("wheelset_types.{}.contact.geometry", w.kind),
                format!("nominal rolling radius {r0} m is not positive"),
            ));
        }
        let frame = match &w.frame {
            Some(f) => {
                let n = Names {
                    walk: &walk,
                    ws_names: &ws_names,
                    stations: &stations,
                    scope: w.frame_scope,
                    field: &w.field,
                };
                let name = n.body(f, &format!("{}.frame", w.field))?;
                match walk.bodies.iter().find(|b| b.name == name) {
                    Some(b) if b.entry.role == Role::Frame => Some(name),
                    _ => {
                        return Err(FieldError::new(
                            format!("{}.frame", w.field),
                            format!("{name:?} is not a body with `role: Frame`"),
                        ))
                    }
                }
            }
            None => {
                let frames: Vec<&PendingBody> = walk
                    .bodies
                    .iter()
                    .filter(|b| b.scope == w.frame_scope && b.entry.role == Role::Frame)
                    .collect();
                (frames.len() == 1).then(|| frames[0].name.clone())
            }
        };
        bodies.push(BodyDef {
            name: ws_names[i].clone(),
            mass: t.mass,
            inertia: t.inertia,
            station: w.station,
            height: r0,
            // an elastic contact leaves height and roll free; the rigid one prescribes them
            dofs: if t.elastic.is_some() {
                vec![Dir::Y, Dir::Z, Dir::Roll, Dir::Yaw]
            } else {
                vec![Dir::Y, Dir::Yaw]
            },
            spin: true,
            couplings: vec![],
        });
        wheelsets.push(WheelsetInfo {
            body: ws_names[i].clone(),
            kind: w.kind.clone(),
            station: w.station,
            frame,
        });
    }
    // the other bodies
    let mut others: Vec<(BodyDef, Role, Vec<String>)> = Vec::new();
    for b in &walk.bodies {
        let n = Names {
            walk: &walk,
            ws_names: &ws_names,
            stations: &stations,
            scope: b.scope,
            field: &b.field,
        };
        let e = &b.entry;
        let f = |s: &str| format!("{}.{s}", b.field);
        let mass = match (e.mass, e.weight) {
            (Some(m), None) => c.pos(&f("mass"), m, Quantity::Mass)?,
            (None, Some(w)) => c.pos(&f("weight"), w, Quantity::Force)? / g,
            _ => {
                return Err(FieldError::new(
                    &b.field,
                    "give exactly one of `mass` and `weight`",
                ))
            }
        };
        let mut inertia = [0.0; 3];
        for (i, (v, d)) in e
            .inertia
            .iter()
            .zip([Dir::Roll, Dir::Pitch, Dir::Yaw])
            .enumerate()
        {
            inertia[i] = c.nonneg(&f(&format!("inertia[{i}]")), *v, Quantity::Inertia)?;
            if inertia[i] == 0.0 && e.free.contains(&d) {
                return Err(FieldError::new(
                    f(&format!("inertia[{i}]")),
                    format!("{} is free but its moment of inertia is zero", d.name()),
                ));
            }
        }
        for (i, d) in e.free.iter().enumerate() {
            if e.free[..i].contains(d) {
                return Err(FieldError::new(
                    f(&format!("free[{i}]")),
                    format!("{d:?} is listed twice"),
                ));
            }
        }
        let mut masters = Vec::new();
        let mut couplings = Vec::new();
        for (ci, cp) in e.couplings.iter().enumerate() {
            let cf = f(&format!("couplings[{ci}]"));
            if e.free.contains(&cp.dir) || e.couplings[..ci].iter().any(|x| x.dir == cp.dir) {
                return Err(FieldError::new(
                    format!("{cf}.dir"),
                    format!(
                        "{:?} is coupled and also free or coupled already (a direction is \
                         free, coupled once, or fixed)",
                        cp.dir
                    ),
                ));
            }
            let mut terms = Vec::new();
            for (ti, t) in cp.terms.iter().enumerate() {
                let tf = format!("{cf}.terms[{ti}]");
                let body = n.body(&t.body, &format!("{tf}.body"))?;
                masters.push(body.clone());
                terms.push(CouplingTerm {
                    body,
                    dir: t.dir,
                    coef: ratio(&c, &format!("{tf}.coef"), t.coef, cp.dir, t.dir)?,
                });
            }
            couplings.push(CouplingDef { dir: cp.dir, terms });
        }
        others.push((
            BodyDef {
                name: b.name.clone(),
                mass,
                inertia,
                station: b.station,
                height: c.v(&f("height"), e.height, Quantity::Length)?,
                dofs: e.free.clone(),
                spin: false,
                couplings,
            },
            e.role,
            masters,
        ));
    }
    // stable order in which every coupling's masters come first
    let mut placed: Vec<String> = bodies.iter().map(|b| b.name.clone()).collect();
    let mut roles = Vec::new();
    let mut left: Vec<usize> = (0..others.len()).collect();
    while !left.is_empty() {
        let Some(pos) = left.iter().position(|&i| {
            others[i]
                .2
                .iter()
                .all(|m| placed.contains(m) || *m == others[i].0.name)
        }) else {
            let names: Vec<&str> = left.iter().map(|&i| others[i].0.name.as_str()).collect();
            return Err(FieldError::new(
                format!("{}.couplings", walk.bodies[left[0]].field),
                format!("a cycle of couplings among the bodies {}", names.join(", ")),
            ));
        };
        let i = left.remove(pos);
        placed.push(others[i].0.name.clone());
        roles.push((others[i].0.name.clone(), others[i].1));
        bodies.push(others[i].0.clone());
    }
    let mut elements = Vec::new();
    let mut element_names: BTreeMap<String, &str> = BTreeMap::new();
    for e in &walk.elements {
        let n = Names {
            walk: &walk,
            ws_names: &ws_names,
            stations: &stations,
            scope: e.scope,
            field: &e.field,
        };
        let spec = element(&e.entry, &n, &c)?;
        if let Some(first) = element_names.insert(spec.name().to_string(), &e.field) {
            return Err(FieldError::new(
                format!("{}.name", e.field),
                format!(
                    "element {:?} exists already ({first}; in an assembly placed more than \
                     once, write `{{name}}` or a body's `{{X}}` in its elements' names)",
                    spec.name()
                ),
            ));
        }
        elements.push(spec);
    }
    Ok(VehicleModel {
        name: def.name.clone(),
        gravity: g,
        rail_stiffness: c.pos("rails.stiffness", def.rails.stiffness, Quantity::Stiffness)?,
        rail_damping: c.pos("rails.damping", def.rails.damping, Quantity::Damping)?,
        wheelset_types: types,
        model: ModelDef { bodies, elements },
        wheelsets,
        roles,
    })
}

#[cfg(test)]
mod tests {
    use super::super::VehicleFile;
    use std::path::Path;

    /// A wagon-like file: a carbody on two conical wheelsets, `items` inserted among its
    /// top-level fields.
    fn expanded(items: &str) -> Result<super::VehicleModel, super::FieldError> {
        let text = format!(
            r#"Topology(
    name: "t",
    units: si,
    rails: (stiffness: 1.0e10, damping: 1.0e6),
    wheelset_types: {{
        "c": (weight: 10000.0, roll_inertia: 600.0, spin_inertia: 60.0, yaw_inertia: 600.0,
            contact: (geometry: Conical(r0: 0.46, a: 0.75, lambda: 0.2),
                tread: (f11: 7.0e6, f12: 0.0, f22: 0.0, f33: 7.0e6),
                flange: (f11: 7.0e6, f12: 0.0, f22: 0.0, f33: 7.0e6),
                nominal_load: 50000.0, mu_tread: 0.3, mu_flange: 0.3)),
    }},
    {items}
)"#
        );
        let path = Path::new("t.ron");
        let file = VehicleFile::parse(&text, path).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let VehicleFile::Topology(def) = &file else {
            panic!("a topology")
        };
        let g = file.geometries(path).expect("conical geometry");
        super::expand(def, &g)
    }

    const BODY: &str = r#"bodies: [(name: "carbody", role: Carbody, mass: 1.0e4,
        inertia: (1.0e4, 1.0e4, 1.0e4), height: 1.5, free: [Y, Yaw])],"#;
    const WHEELSETS: &str = r#"wheelsets: [(name: "f", type: "c", station: 4.0),
        (name: "r", type: "c", station: -4.0)],"#;

    fn refused(items: &str, field: &str, says: &str) {
        let e = expanded(items).expect_err(items);
        assert_eq!(e.field, field, "{}", e.message);
        assert!(e.message.contains(says), "{}", e.message);
    }

    #[test]
    fn the_base_expands() {
        let vm = expanded(&format!("{BODY} {WHEELSETS}")).unwrap();
        assert_eq!(vm.wheelsets.len(), 2);
    }

    #[test]
    fn an_element_on_one_body_is_refused_at_its_second_end() {
        refused(
            &format!(
                r#"{BODY} {WHEELSETS} elements: [SpringDamper(name: "s", from: (body: "f"),
                to: (body: "{{f}}"), k: (1.0, 1.0, 1.0))]"#
            ),
            // `{f}` is not a body reference's syntax: the name is taken as written
            "elements[0].to.body",
            "unknown body",
        );
        refused(
            &format!(
                r#"{BODY} {WHEELSETS} elements: [SpringDamper(name: "s", from: (body: "f"),
                to: (body: "ws1"), k: (1.0, 1.0, 1.0))]"#
            ),
            "elements[0].to.body",
            "connects body \"ws1\" to itself",
        );
        refused(
            &format!(
                r#"{BODY} {WHEELSETS} elements: [RotationalSpringDamper(name: "s",
                from: "carbody", to: "carbody", axis: Yaw, k: 1.0)]"#
            ),
            "elements[0].to",
            "to itself",
        );
    }

    #[test]
    fn element_names_are_unique() {
        refused(
            &format!(
                r#"{BODY} {WHEELSETS} elements: [
                SpringDamper(name: "{{f}}.s", from: (body: "f"), to: (body: "carbody")),
                SpringDamper(name: "ws1.s", from: (body: "r"), to: (body: "carbody"))]"#
            ),
            "elements[1].name",
            "element \"ws1.s\" exists already (elements[0]",
        );
    }

    #[test]
    fn axes_tables_terms_and_directions_are_checked_at_their_fields() {
        let e = |el: &str| format!("{BODY} {WHEELSETS} elements: [{el}]");
        refused(
            &e(
                r#"BumpStop(name: "b", from: (body: "f"), to: (body: "carbody"), axis: Yaw,
                clearance: 0.01, k: 1.0e6)"#,
            ),
            "elements[0].axis",
            "X, Y or Z",
        );
        refused(
            &e(
                r#"BumpStop(name: "b", from: (body: "f"), to: (body: "carbody"), axis: Y,
                clearance: 0.01, k: 0.0)"#,
            ),
            "elements[0].k",
            "positive",
        );
        refused(
            &e(
                r#"TableSpring(name: "t", from: (body: "f"), to: (body: "carbody"), axis: Y,
                deflection: [0.0, 0.0], force: [0.0, 1.0])"#,
            ),
            "elements[0].deflection[1]",
            "strictly increasing",
        );
        refused(
            &e(r#"LinearCombination(name: "l", frame: "carbody",
                terms: [(body: "f", dir: Pitch, coef: 1.0)], k: 1.0)"#),
            "elements[0].terms[0].dir",
            "Y, Z, Roll or Yaw",
        );
        refused(
            &format!(
                r#"bodies: [(name: "carbody", role: Carbody, mass: 1.0e4,
                inertia: (1.0e4, 1.0e4, 1.0e4), height: 1.5, free: [Y, Yaw, Z],
                couplings: [(dir: Z, terms: [(body: "f", dir: Z, coef: 1.0)])])], {WHEELSETS}"#
            ),
            "bodies[0].couplings[0].dir",
            "coupled and also free",
        );
    }

    #[test]
    fn an_error_in_a_replacement_names_the_replacement() {
        let axle = r#"assemblies: {"axle": (
                wheelsets: [(name: "w", type: "c", station: 0.0)],
                elements: [SpringDamper(name: "{name}.s", from: (body: "w"), to: (body: "carbody"),
                    k: (1.0, 1.0, 1.0))])},"#;
        let place = |replace: &str| {
            format!(
                r#"{axle} {BODY} place: [(assembly: "axle", name: "a", station: 4.0),
                (assembly: "axle", name: "b", station: -4.0, replace: [{replace}])]"#
            )
        };
        // the replacement's own field, not the assembly's element it replaces
        refused(
            &place(
                r#"Element(SpringDamper(name: "{name}.s", from: (body: "w"), to: (body: "carbody"),
                k: (1.0, -1.0, 1.0)))"#,
            ),
            "place[1].replace[0].k[1]",
            "must not be negative",
        );
        // the other placement keeps the assembly's own fields
        let vm = expanded(&place(
            r#"Element(SpringDamper(name: "{name}.s", from: (body: "w"), to: (body: "carbody"),
                k: (2.0, 2.0, 2.0)))"#,
        ))
        .unwrap();
        assert_eq!(vm.model.elements.len(), 2);
    }
}
