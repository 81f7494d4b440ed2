//! The picture of `dycurv describe`: a side view of the declared topology, station along x
//! and height above the top of rail along y at equal scales, in the chosen length unit.
//!
//! - Each body other than a wheelset is a box centred at its centre of mass (a dot), spanning
//!   the markers its elements attach to (at least a small default size), filled by role, and
//!   labelled with its name, role, mass and free (and coupled) directions.
//! - Each wheelset is a circle of its nominal rolling radius standing on the rail, labelled
//!   with its name, type, radius and contact-geometry source (the profile file names).
//! - Each element is a line between its two markers (solid), or between the centres of the
//!   bodies it acts on for elements without markers (dashed: friction, rotational springs,
//!   linkages), coloured by kind; elements drawn on the same points (a left and a right
//!   spring) share one label (`ws1.primary.left/right`). A legend names the kinds and roles.
//!
//! Labels are placed (module `labels`) so that they do not overlap: inside a body's box
//! where they fit, else in a band above the vehicle (bodies) or below the rail (wheelsets),
//! with a leader line to what they name.

use std::path::Path;

use dycurv_multibody::units::{Quantity, UnitSystem};

use super::layout::{self, Scene};
use super::Declared;
use crate::output::OutputError;

/// A body's box, in display units.
#[derive(Debug, Clone)]
pub(super) struct BodyBox {
    /// Role as a file writes it.
    pub role: &'static str,
    /// Label lines: name, role and mass, free and coupled directions.
    pub lines: Vec<String>,
    /// Centre of mass: station, height.
    pub centre: (f64, f64),
    /// Half length and half height of the box.
    pub half: (f64, f64),
}

/// A wheelset's circle, in display units.
#[derive(Debug, Clone)]
pub(super) struct Wheel {
    /// Label lines: name, type and radius; geometry source.
    pub lines: Vec<String>,
    /// Axle centre: station, height (the radius).
    pub centre: (f64, f64),
    /// Nominal rolling radius.
    pub radius: f64,
}

/// One or more elements of one kind drawn on the same points, in display units.
#[derive(Debug, Clone)]
pub(super) struct Link {
    /// Kind as a file writes it.
    pub kind: &'static str,
    /// The label: the names, shortened where they share a prefix.
    pub label: String,
    /// The points the line passes (two markers, or the bodies' centres).
    pub points: Vec<(f64, f64)>,
    /// Whether the points are markers (else the bodies' centres: drawn dashed).
    pub markers: bool,
}

/// Elements of one kind on the same points, while they are grouped: the line, the names,
/// and the points in mm (the key of the group).
struct Group<'a> {
    link: Link,
    names: Vec<&'a str>,
    key: Vec<(i64, i64)>,
}

/// The side view of a described vehicle, ready to render.
#[derive(Debug, Clone)]
pub struct Picture {
    /// The vehicle's description (the file's `name`).
    pub(super) title: String,
    /// The file, its form and units, the scale and the counts.
    pub(super) subtitle: String,
    /// Length unit of both axes.
    pub(super) unit: &'static str,
    /// Display units per metre (for the sizes given in metres).
    pub(super) per_metre: f64,
    /// The bodies other than wheelsets.
    pub(super) bodies: Vec<BodyBox>,
    /// The wheelsets.
    pub(super) wheels: Vec<Wheel>,
    /// The elements, those on the same points grouped.
    pub(super) links: Vec<Link>,
    /// Element kinds drawn, with how many elements each.
    pub(super) kinds: Vec<(&'static str, usize)>,
    /// Roles drawn.
    pub(super) roles: Vec<&'static str>,
}

/// Half length and half height (m) of a body's box when its markers span less.
const MIN_HALF: (f64, f64) = (0.25, 0.12);

/// `v` rounded to `n` significant digits, without an exponent or trailing zeros.
pub(super) fn sig(v: f64, n: i32) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { format!("{v}") };
    }
    let digits = (n - 1 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Longest label of a group of elements (characters) before the names left out are counted.
const MAX_LABEL: usize = 60;

/// The names of a group of elements as one label: names that differ only after their last
/// `.` shortened to one (`ws1.primary.left/right`), the rest listed (`a, b.c/d`), names beyond
/// [`MAX_LABEL`] characters counted (`+2`).
fn group_label(names: &[&str]) -> String {
    // (prefix, tails) in order of first appearance
    let mut parts: Vec<(Option<&str>, Vec<&str>)> = Vec::new();
    for n in names {
        match n.rsplit_once('.') {
            Some((p, t)) => match parts.iter_mut().find(|(q, _)| *q == Some(p)) {
                Some((_, tails)) => tails.push(t),
                None => parts.push((Some(p), vec![t])),
            },
            None => parts.push((None, vec![n])),
        }
    }
    let items: Vec<(String, usize)> = parts
        .into_iter()
        .map(|(p, tails)| match p {
            Some(p) => (format!("{p}.{}", tails.join("/")), tails.len()),
            None => (tails.join("/"), tails.len()),
        })
        .collect();
    let mut out = String::new();
    let mut shown = 0;
    for (text, n) in &items {
        if !out.is_empty() && out.len() + text.len() > MAX_LABEL {
            break;
        }
        if !out.is_empty() {
            out.push_str(", ");
        }
        out.push_str(text);
        shown += n;
    }
    if shown < names.len() {
        out.push_str(&format!(" +{}", names.len() - shown));
    }
    out
}

impl Picture {
    /// The side view of `d` in `units`.
    pub fn new(d: &Declared, units: UnitSystem) -> Picture {
        let l = |v: f64| units.from_si(v, Quantity::Length);
        let unit = units.label(Quantity::Length);
        let mass_unit = units.label(Quantity::Mass);
        let elements = d.elements();
        let centre = |name: &str| d.body(name).map(|b| (l(b.station), l(b.height)));
        // each body's box spans the markers attached to it
        let mut spans: std::collections::BTreeMap<&str, (f64, f64)> = Default::default();
        for e in &elements {
            if let Some((a, b)) = e.markers {
                for (body, p) in [(e.bodies[0], a), (e.bodies[1], b)] {
                    let s = spans.entry(body).or_insert((0.0, 0.0));
                    s.0 = s.0.max(l(p[0].abs()));
                    s.1 = s.1.max(l(p[2].abs()));
                }
            }
        }
        let mut roles: Vec<&'static str> = Vec::new();
        let bodies: Vec<BodyBox> = d
            .vehicle
            .model
            .bodies
            .iter()
            .filter(|b| d.wheelset(&b.name).is_none())
            .map(|b| {
                let role = d.role(&b.name);
                if !roles.contains(&role) {
                    roles.push(role);
                }
                let span = spans.get(b.name.as_str()).copied().unwrap_or((0.0, 0.0));
                let dirs = |v: Vec<String>| v.join(" ");
                let free = dirs(b.dofs.iter().map(|x| format!("{x:?}")).collect());
                let coupled = dirs(b.couplings.iter().map(|c| format!("{:?}", c.dir)).collect());
                let mut motion = if free.is_empty() {
                    "free: none".to_string()
                } else {
                    format!("free: {free}")
                };
                if !coupled.is_empty() {
                    motion.push_str(&format!(", coupled: {coupled}"));
                }
                BodyBox {
                    role,
                    lines: vec![
                        b.name.clone(),
                        format!(
                            "{role}, {} {mass_unit}",
                            sig(units.from_si(b.mass, Quantity::Mass), 4)
                        ),
                        motion,
                    ],
                    centre: (l(b.station), l(b.height)),
                    half: (span.0.max(l(MIN_HALF.0)), span.1.max(l(MIN_HALF.1))),
                }
            })
            .collect();
        let wheels: Vec<Wheel> = d
            .vehicle
            .wheelsets
            .iter()
            .filter_map(|w| {
                let b = d.body(&w.body)?;
                let source = d
                    .sources
                    .get(&w.kind)
                    .map(|s| s.short())
                    .unwrap_or_default();
                Some(Wheel {
                    lines: vec![
                        format!("{}: {}, r0 {} {unit}", w.body, w.kind, sig(l(b.height), 4)),
                        source,
                    ],
                    centre: (l(b.station), l(b.height)),
                    radius: l(b.height),
                })
            })
            .collect();
        // elements on the same points (to 1 mm) share a line and a label
        let mut groups: Vec<Group<'_>> = Vec::new();
        for e in &elements {
            let points: Vec<(f64, f64)> = match e.markers {
                Some((a, b)) => {
                    let at = |body: &str, p: [f64; 3]| {
                        centre(body).map(|(x, z)| (x + l(p[0]), z + l(p[2])))
                    };
                    [at(e.bodies[0], a), at(e.bodies[1], b)]
                        .into_iter()
                        .flatten()
                        .collect()
                }
                None => e.bodies.iter().filter_map(|b| centre(b)).collect(),
            };
            let key: Vec<(i64, i64)> = points
                .iter()
                .map(|(x, z)| {
                    let mm = |v: f64| (v / l(1.0) * 1e3).round() as i64;
                    (mm(*x), mm(*z))
                })
                .collect();
            match groups
                .iter_mut()
                .find(|g| g.link.kind == e.kind && g.key == key)
            {
                Some(g) => g.names.push(e.spec.name()),
                None => groups.push(Group {
                    link: Link {
                        kind: e.kind,
                        label: String::new(),
                        points,
                        markers: e.markers.is_some(),
                    },
                    names: vec![e.spec.name()],
                    key,
                }),
            }
        }
        let links = groups
            .into_iter()
            .map(|mut g| {
                g.link.label = group_label(&g.names);
                g.link
            })
            .collect();
        let kinds = super::tables::kinds(&elements).into_iter().collect();
        let s = d.states;
        Picture {
            title: d.file.name().to_string(),
            subtitle: format!(
                "{} ({}, {} units): side view, equal scales, lengths in {unit}; {} bodies, {} \
                 wheelsets, {} elements; {} free coordinates, {} ODE states",
                d.path.display(),
                d.form(),
                d.file.units().name(),
                bodies.len(),
                wheels.len(),
                elements.len(),
                s.free_coordinates,
                s.ode
            ),
            unit,
            per_metre: l(1.0),
            bodies,
            wheels,
            links,
            kinds,
            roles,
        }
    }

    /// Renders the picture to a PNG file (the path must end in `.png`).
    pub fn render_png(&self, path: &Path) -> Result<(), OutputError> {
        use plotters::prelude::*;
        let err = |message: String| OutputError::Plot {
            path: path.to_path_buf(),
            message,
        };
        crate::output::register_font().map_err(err)?;
        let scene = Scene::new(self);
        let root = BitMapBackend::new(path, scene.size()).into_drawing_area();
        layout::draw(&scene, &root).map_err(err)?;
        root.present().map_err(|e| err(e.to_string()))
    }

    /// Renders the picture to an SVG file.
    pub fn render_svg(&self, path: &Path) -> Result<(), OutputError> {
        use plotters::prelude::*;
        let err = |message: String| OutputError::Plot {
            path: path.to_path_buf(),
            message,
        };
        crate::output::register_font().map_err(err)?;
        let scene = Scene::new(self);
        let mut buf = String::new();
        {
            let root = SVGBackend::with_string(&mut buf, scene.size()).into_drawing_area();
            layout::draw(&scene, &root).map_err(err)?;
            root.present().map_err(|e| err(e.to_string()))?;
        }
        std::fs::write(path, buf).map_err(|e| OutputError::io("write", path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::{group_label, sig};

    #[test]
    fn labels_of_groups_share_their_prefix() {
        assert_eq!(
            group_label(&["ws1.primary.left", "ws1.primary.right"]),
            "ws1.primary.left/right"
        );
        assert_eq!(group_label(&["a", "b"]), "a, b");
        assert_eq!(
            group_label(&["lateral", "longitudinal.left", "longitudinal.right"]),
            "lateral, longitudinal.left/right"
        );
        assert_eq!(group_label(&["x"]), "x");
        let long: Vec<String> = (0..20).map(|i| format!("element{i}")).collect();
        let long: Vec<&str> = long.iter().map(String::as_str).collect();
        let label = group_label(&long);
        assert!(label.len() < 70 && label.ends_with(" +14"), "{label}");
        assert_eq!(sig(9704.31, 4), "9704");
        assert_eq!(sig(1.31234, 4), "1.312");
        assert_eq!(sig(60000.0, 4), "60000");
        assert_eq!(sig(0.46, 4), "0.46");
        assert_eq!(sig(146.04, 4), "146");
        assert_eq!(sig(-8.0, 3), "-8");
        assert_eq!(sig(-0.0001, 3), "-0.0001");
    }
}
