//! `dycurv describe MODEL --out DIR`: what a vehicle file declares, drawn and tabulated, to
//! see it before running it (issue 19, "Seeing what was declared").
//!
//! The file is read as every command reads it ([`super::expand::read_vehicle`]): a report-car
//! template expanded into its flat topology, a topology file with its assemblies placed and
//! its names resolved; the model is then built once, on a straight track, as `dycurv run`
//! builds it, so that a file which would fail to run fails here, before any output folder
//! exists. The folder then holds:
//!
//! - `topology.png|svg`: a side view ([`Picture`]; drawn by the `layout` and `labels`
//!   modules);
//! - `bodies.csv`: one row per body, wheelsets included (module `tables`);
//! - `elements.csv`: one row per element;
//! - `describe.json`: counts of bodies, wheelsets, coordinates, states and elements by kind,
//!   the roles and the wheelsets;
//! - `manifest.json`.
//!
//! Values are in the `--units` system (default: the file's), angles in rad.

mod labels;
mod layout;
mod picture;
mod tables;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use dycurv_multibody::model_def::ElementSpec;
use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_multibody::{BodyDef, SpeedProfile};
use dycurv_rail::topology::{VehicleFile, VehicleModel, WheelsetInfo};
use dycurv_rail::track::{Section, Track, TrackSpec};
use dycurv_rail::vehicle::{self, BuildOptions, GeometrySource};

use super::DescribeArgs;
use crate::error::CliError;
use crate::output::RunDir;

pub use picture::Picture;

/// Length of the straight track the model is built on to check it (m).
const CHECK_TRACK_LENGTH: f64 = 1000.0;

/// The sizes of the built model's state: what the file's free directions, spins and elements
/// add up to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct States {
    /// Free generalised coordinates (each with its velocity in the state).
    pub free_coordinates: usize,
    /// Spin degrees of freedom (a wheelset's rotation rate; a velocity only).
    pub spins: usize,
    /// First-order states of elements (a contact's lateral rail deflections, a stick-slip
    /// slider's spring).
    pub element_states: usize,
    /// Algebraic unknowns of the DAE form.
    pub algebraic: usize,
    /// Length of the ODE-form state: twice the free coordinates, plus the spins and the
    /// element states.
    pub ode: usize,
}

/// Where a wheelset type's contact geometry comes from, with the files it names.
#[derive(Debug, Clone)]
pub struct Source {
    /// The source as the type declares it (lengths of a conical geometry in SI).
    pub geometry: GeometrySource,
    /// For a geometry spec: the file names of the left wheel, left rail, right wheel and
    /// right rail profiles; for tabulated functions: the functions file's name.
    pub files: Vec<String>,
}

/// A vehicle file as the program builds it: what `dycurv describe` draws and tabulates.
#[derive(Debug, Clone)]
pub struct Declared {
    /// The file, as named on the command line.
    pub path: PathBuf,
    /// The file as read.
    pub file: VehicleFile,
    /// Its expansion (SI): bodies, wheelsets first, elements, roles, wheelset types.
    pub vehicle: VehicleModel,
    /// Each wheelset type's contact-geometry source, by type name.
    pub sources: BTreeMap<String, Source>,
    /// The built model's state sizes.
    pub states: States,
}

/// An element as the description shows it: kind, bodies and markers.
#[derive(Debug, Clone, PartialEq)]
pub struct ElementView<'a> {
    /// The element.
    pub spec: &'a ElementSpec,
    /// Its kind, as a file names it (`SpringDamper`, `CoulombFriction`, ...).
    pub kind: &'static str,
    /// The bodies it acts between, each once, in the order the element names them (for a
    /// linkage, its terms' bodies, or its reference frame and the one body of its terms).
    pub bodies: Vec<&'a str>,
    /// The positions of its two markers relative to their bodies' centres of mass (m), for
    /// the elements that have markers.
    pub markers: Option<([f64; 3], [f64; 3])>,
}

impl Declared {
    /// The body `name` of the model.
    pub fn body(&self, name: &str) -> Option<&BodyDef> {
        self.vehicle.model.bodies.iter().find(|b| b.name == name)
    }

    /// The wheelset whose body is `name`.
    pub fn wheelset(&self, name: &str) -> Option<&WheelsetInfo> {
        self.vehicle.wheelsets.iter().find(|w| w.body == name)
    }

    /// The role of body `name` as a file writes it, `Wheelset` for a wheelset.
    pub fn role(&self, name: &str) -> &'static str {
        if self.wheelset(name).is_some() {
            return "Wheelset";
        }
        self.vehicle
            .roles
            .iter()
            .find(|(n, _)| n == name)
            .map_or("Other", |(_, r)| r.name())
    }

    /// `template` for a report-car template (`Vehicle(...)`), `topology` for a topology file.
    pub fn form(&self) -> &'static str {
        match self.file {
            VehicleFile::Vehicle(_) => "template",
            VehicleFile::Topology(_) => "topology",
        }
    }

    /// The elements of the model (the wheel/rail contacts, which the build adds, left out).
    pub fn elements(&self) -> Vec<ElementView<'_>> {
        self.vehicle
            .model
            .elements
            .iter()
            .filter_map(element_view)
            .collect()
    }
}

/// The kind, bodies and markers of an element of the core's library (`None` for a plug-in
/// element, which an expansion does not hold).
pub fn element_view(spec: &ElementSpec) -> Option<ElementView<'_>> {
    use dycurv_multibody::elements::ElementDef as D;
    let (kind, bodies, markers): (&'static str, Vec<&str>, _) = match spec {
        ElementSpec::Force(d) => match d {
            D::SpringDamper(e) => marked("SpringDamper", &e.from, &e.to),
            D::Bushing(e) => marked("Bushing", &e.from, &e.to),
            D::TableSpring(e) => marked("TableSpring", &e.from, &e.to),
            D::BumpStop(e) => marked("BumpStop", &e.from, &e.to),
            D::RotationalSpringDamper(e) => {
                ("RotationalSpringDamper", vec![&*e.from, &*e.to], None)
            }
            D::CoulombFriction(e) => ("CoulombFriction", vec![&*e.from, &*e.to], None),
            D::LinearCombination(e) => {
                let mut bodies: Vec<&str> = Vec::new();
                for t in &e.terms {
                    if !bodies.contains(&t.body.as_str()) {
                        bodies.push(&t.body);
                    }
                }
                if bodies.len() < 2 && !bodies.contains(&e.frame.as_str()) {
                    bodies.insert(0, &e.frame);
                }
                ("LinearCombination", bodies, None)
            }
        },
        ElementSpec::SpringSlider(e) => ("SpringSlider", vec![&*e.from, &*e.to], None),
        ElementSpec::Plugin(_) => return None,
    };
    Some(ElementView {
        spec,
        kind,
        bodies,
        markers,
    })
}

type Marked<'a> = (&'static str, Vec<&'a str>, Option<([f64; 3], [f64; 3])>);

fn marked<'a>(
    kind: &'static str,
    from: &'a dycurv_multibody::MarkerDef,
    to: &'a dycurv_multibody::MarkerDef,
) -> Marked<'a> {
    (kind, vec![&from.body, &to.body], Some((from.pos, to.pos)))
}

/// Reads the vehicle file `path` as `dycurv run` does, expands it and builds its model once
/// on a straight track (so that a file which would fail to build fails here). Every failure
/// is bad input naming the file and the field.
pub fn declared(path: &Path) -> Result<Declared, CliError> {
    let read = super::expand::read_vehicle(path)?;
    for w in crate::simulation::vehicle_warnings(&read.file, path) {
        crate::simulation::warn_once(&w);
    }
    let vehicle = read.expand(path)?;
    let track = Track::new(TrackSpec {
        sections: vec![Section::Tangent {
            length: CHECK_TRACK_LENGTH,
        }],
        bank_axis: Default::default(),
        alignment: None,
        cross_level: None,
        gauge: None,
    })
    .map_err(CliError::input)?;
    let (model, _) = vehicle::build_model(
        &vehicle,
        &read.geometries,
        path,
        Arc::new(track),
        SpeedProfile::Constant(0.0),
        0.5 * CHECK_TRACK_LENGTH,
        &BuildOptions {
            locate_friction_kinks: true,
            gauge: None,
        },
    )
    .map_err(CliError::input)?;
    let states = States {
        free_coordinates: model.nq(),
        spins: model.n_spin(),
        element_states: model.n_own(),
        algebraic: model.n_alg(),
        ode: model.ode_len(),
    };
    let mut sources = BTreeMap::new();
    for (kind, t) in &vehicle.wheelset_types {
        let files = vehicle::geometry_files(&t.geometry, path)
            .map_err(CliError::input)?
            .iter()
            // a spec's own file first, then its four profiles
            .skip(usize::from(matches!(t.geometry, GeometrySource::Spec(_))))
            .map(|p| file_name(p))
            .collect();
        sources.insert(
            kind.clone(),
            Source {
                geometry: t.geometry.clone(),
                files,
            },
        );
    }
    Ok(Declared {
        path: path.to_path_buf(),
        file: read.file,
        vehicle,
        sources,
        states,
    })
}

/// The last component of `p` as text.
fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

impl Source {
    /// The source in a few words, for the picture: the profile file names of a spec (`wheel
    /// / rail`, left and right when they differ), the functions file's name, or a cone's
    /// conicity.
    pub fn short(&self) -> String {
        match (&self.geometry, self.files.as_slice()) {
            (GeometrySource::Spec(_), [lw, lr, rw, rr]) if lw == rw && lr == rr => {
                format!("{lw} / {lr}")
            }
            (GeometrySource::Spec(_), [lw, lr, rw, rr]) => {
                format!("L {lw} / {lr}, R {rw} / {rr}")
            }
            (GeometrySource::Conical { lambda, .. }, _) => {
                format!(
                    "conical, conicity {}",
                    crate::output::format_number(*lambda)
                )
            }
            _ => self.files.join(", "),
        }
    }

    /// The source in full, in `units`: the spec or functions file as the vehicle file names
    /// it and the profiles it names, or a cone's radius, half contact distance, conicity and
    /// flange.
    pub fn long(&self, units: UnitSystem) -> String {
        let len = |v: f64| {
            format!(
                "{} {}",
                crate::output::format_number(units.from_si(v, Quantity::Length)),
                units.label(Quantity::Length)
            )
        };
        match &self.geometry {
            GeometrySource::Spec(p) => match self.files.as_slice() {
                [lw, lr, rw, rr] => {
                    format!("spec {p}: left wheel {lw} on rail {lr}, right wheel {rw} on rail {rr}")
                }
                _ => format!("spec {p}"),
            },
            GeometrySource::Functions(p) => format!("functions {p}"),
            GeometrySource::Rsgeo {
                file,
                shear_modulus,
                ..
            } => format!(
                "RSGEO contact table {file} (Kalker coefficients with G = {} Pa)",
                crate::output::format_number(*shear_modulus)
            ),
            GeometrySource::Conical {
                r0,
                a,
                lambda,
                flange,
            } => {
                let mut s = format!(
                    "conical: r0 {}, a {}, conicity {}",
                    len(*r0),
                    len(*a),
                    crate::output::format_number(*lambda)
                );
                if let Some((clearance, angle, dr, dy)) = flange {
                    s.push_str(&format!(
                        ", flange clearance {}, angle {} rad, dr {}, dy {}",
                        len(*clearance),
                        crate::output::format_number(*angle),
                        len(*dr),
                        len(*dy)
                    ));
                }
                s
            }
        }
    }
}

/// Entry point of `dycurv describe`.
pub fn main(args: &DescribeArgs) -> Result<(), CliError> {
    // everything is read, expanded and built before the folder exists: bad input leaves none
    let d = declared(&args.model)?;
    let units = args.units.map(UnitSystem::from).unwrap_or(d.file.units());
    let formats = args.format.formats()?;
    let bodies = tables::bodies_csv(&d, units)?;
    let elements = tables::elements_csv(&d, units)?;
    let summary = tables::summary(&d, units)?;
    let picture = Picture::new(&d, units);
    let mut dir = RunDir::create(&args.out, std::env::args().collect::<Vec<_>>().join(" "))?;
    dir.set_formats(formats);
    dir.set_metadata("model", args.model.display().to_string());
    dir.set_metadata("units", units.name());
    let result = (|| -> Result<(), CliError> {
        dir.write_with(
            "topology.png",
            "side view of the declared topology: bodies, wheelsets, elements",
            |p| picture.render_png(p),
        )?;
        dir.write_with(
            "topology.svg",
            "side view of the declared topology: bodies, wheelsets, elements",
            |p| picture.render_svg(p),
        )?;
        dir.write_table(
            "bodies.csv",
            "one row per body (wheelsets included): role, mass, inertias, station, height, \
             free directions, couplings",
            &bodies,
        )?;
        dir.write_table(
            "elements.csv",
            "one row per element: kind, bodies, marker positions, parameters",
            &elements,
        )?;
        dir.write_json(
            "describe.json",
            "counts of bodies, wheelsets, coordinates, states and elements by kind; roles",
            &summary,
        )?;
        Ok(())
    })();
    let manifest = super::close_dir(dir, result)?;
    let s = d.states;
    println!(
        "{}: {} bodies, {} wheelsets, {} elements; {} free coordinates, {} ODE states",
        args.model.display(),
        d.vehicle.model.bodies.len() - d.vehicle.wheelsets.len(),
        d.vehicle.wheelsets.len(),
        d.elements().len(),
        s.free_coordinates,
        s.ode
    );
    println!("results in {}", manifest.display());
    Ok(())
}
