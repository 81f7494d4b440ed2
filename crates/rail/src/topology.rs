//! Vehicles as topologies: a vehicle file declares bodies with roles, wheelsets of named
//! types, suspension elements between markers on named bodies, and reusable assemblies placed
//! at stations (a bogie defined once, placed twice; assemblies nest). The rail crate expands
//! such a file into the core's model description ([`dycurv_multibody::model_def::ModelDef`])
//! and plugs in its wheel/rail contact as a registered element kind.
//!
//! One direction: a file is read once into a [`VehicleFile`] value (the `--set` changes are
//! applied to that value), its contact geometries are prepared, it is expanded once into an SI
//! [`VehicleModel`] ([`VehicleFile::expand`]), and built ([`build::build`]) into the model and
//! the typed handles of its parts ([`crate::vehicle::VehicleParts`]).
//!
//! The report's fixed-topology car (`Vehicle(...)` files) is a template that expands into a
//! flat topology ([`template::to_topology`]).

pub mod build;
pub mod contact;
pub mod conv;
pub mod expand;
pub mod file;
pub mod friction;
pub mod template;

pub use build::{build, BuildError};
pub use conv::FieldError;
pub use expand::{expand, VehicleModel, WheelsetInfo};
pub use file::{
    AssemblyDef, BodyEntry, ElementEntry, Placement, Replacement, Role, TopologyDef, WheelsetEntry,
};

use crate::vehicle::{self, GeometrySource, VehicleDef, VehicleError};
use crate::wheel_rail_contact::WheelsetGeometry;
use dycurv_multibody::units::UnitSystem;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A vehicle file: the report's fixed-topology car (a template) or a topology.
// one value per file, read once: the size of the template's variant does not matter
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum VehicleFile {
    /// `Vehicle(...)`: the report's car, a template.
    Vehicle(VehicleDef),
    /// `Topology(...)`: bodies, wheelsets, elements and assemblies.
    Topology(TopologyDef),
}

/// The RON options vehicle files are read with: newtype variants may be written without
/// their inner parentheses (`SpringDamper(name: ...)`, `Vehicle(name: ...)`), and an optional
/// value without `Some` (`mass: 1000.0`).
pub fn ron_options() -> ron::Options {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES)
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
}

/// The error of `field` of the file at `path`, with the field's line in the file (the file
/// read again to find it; no line if it cannot be read).
pub fn field_error(path: &Path, e: FieldError) -> VehicleError {
    let line = crate::text::read_to_string(path)
        .ok()
        .and_then(|text| crate::ron_source::SourceMap::new(&text).line_of(&e.field));
    VehicleError::Invalid {
        path: path.to_path_buf(),
        line,
        field: e.field,
        message: e.message,
    }
}

impl VehicleFile {
    /// Read a vehicle file of either form.
    pub fn load(path: &Path) -> Result<VehicleFile, VehicleError> {
        let text = crate::text::read_to_string(path).map_err(|error| VehicleError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::parse(&text, path)
    }

    /// Parse the text of a vehicle file (`path` names it in errors). A newtype variant may
    /// be written with its value's own parentheses or without them (`Polach((k_a: ...))` or
    /// `Polach(k_a: ...)`, `Some((a, b))` or `Some(a, b)`,
    /// [`crate::ron_source::unwrap_double_parens`]).
    pub fn parse(text: &str, path: &Path) -> Result<VehicleFile, VehicleError> {
        ron_options()
            .from_str(&crate::ron_source::unwrap_double_parens(text))
            .map_err(|e| vehicle::syntax_error(path, text, &e))
    }

    /// The file's unit system.
    pub fn units(&self) -> UnitSystem {
        match self {
            VehicleFile::Vehicle(d) => d.units,
            VehicleFile::Topology(d) => d.units,
        }
    }

    /// The file's description.
    pub fn name(&self) -> &str {
        match self {
            VehicleFile::Vehicle(d) => &d.name,
            VehicleFile::Topology(d) => &d.name,
        }
    }

    /// Gravity (m/s^2) the file declares (standard gravity when absent).
    pub fn gravity(&self, path: &Path) -> Result<f64, VehicleError> {
        let g = match self {
            VehicleFile::Vehicle(d) => d.gravity,
            VehicleFile::Topology(d) => d.gravity,
        };
        expand::gravity(
            &conv::Conv {
                units: self.units(),
            },
            g,
        )
        .map_err(|e| field_error(path, e))
    }

    /// Checks what [`crate::vehicle::check_secondary_yaw`] checks for a template (nothing for
    /// a topology, whose elements are checked at expansion).
    pub fn check_secondary_yaw(&self, path: &Path) -> Result<(), VehicleError> {
        match self {
            VehicleFile::Vehicle(d) => vehicle::check_secondary_yaw(d, path),
            VehicleFile::Topology(_) => Ok(()),
        }
    }

    /// The template, for a `Vehicle(...)` file.
    pub fn template(&self) -> Option<&VehicleDef> {
        match self {
            VehicleFile::Vehicle(d) => Some(d),
            VehicleFile::Topology(_) => None,
        }
    }

    /// Each wheelset type's name, its contact-geometry source and the field naming it.
    fn geometry_sources(&self) -> Vec<(String, &GeometrySource, String)> {
        match self {
            VehicleFile::Vehicle(d) => vec![(
                template::WHEELSET_TYPE.to_string(),
                &d.wheelset.contact.geometry,
                "wheelset.contact.geometry".to_string(),
            )],
            VehicleFile::Topology(d) => d
                .wheelset_types
                .iter()
                .map(|(n, w)| {
                    (
                        n.clone(),
                        &w.contact.geometry,
                        format!("wheelset_types.{n}.contact.geometry"),
                    )
                })
                .collect(),
        }
    }

    /// The contact geometry of every wheelset type, prepared (profile pairs tabulated once per
    /// process and file version, see [`vehicle::prepare_geometry`]).
    pub fn geometries(
        &self,
        path: &Path,
    ) -> Result<BTreeMap<String, Arc<dyn WheelsetGeometry>>, VehicleError> {
        let mut out = BTreeMap::new();
        for (name, source, field) in self.geometry_sources() {
            let g = vehicle::prepare_geometry(source, self.units(), path, &field)?;
            out.insert(name, g);
        }
        Ok(out)
    }

    /// Every file a run of this vehicle reads: the vehicle file, then each geometry source and
    /// the profiles it names, without repeats.
    pub fn input_files(&self, path: &Path) -> Result<Vec<PathBuf>, VehicleError> {
        let mut files = vec![path.to_path_buf()];
        for (_, source, _) in self.geometry_sources() {
            for f in vehicle::geometry_files(source, path)? {
                if !files.contains(&f) {
                    files.push(f);
                }
            }
        }
        Ok(files)
    }

    /// The file as a topology: a topology file as it is, a template expanded (in SI).
    pub fn topology(
        &self,
        path: &Path,
        geometries: &BTreeMap<String, Arc<dyn WheelsetGeometry>>,
    ) -> Result<TopologyDef, VehicleError> {
        match self {
            VehicleFile::Topology(d) => Ok(d.clone()),
            VehicleFile::Vehicle(d) => {
                let g = geometries
                    .get(template::WHEELSET_TYPE)
                    .expect("the template's geometry is prepared");
                let r0 = g.nominal_radius().map_err(|e| VehicleError::Geometry {
                    path: path.to_path_buf(),
                    message: e.0,
                })?;
                if !(r0.is_finite() && r0 > 0.0) {
                    return Err(VehicleError::Geometry {
                        path: path.to_path_buf(),
                        message: format!("nominal rolling radius {r0} m is not positive"),
                    });
                }
                template::to_topology(d, r0).map_err(|e| field_error(path, e))
            }
        }
    }

    /// The vehicle expanded into its SI model ([`expand::expand`]).
    pub fn expand(
        &self,
        path: &Path,
        geometries: &BTreeMap<String, Arc<dyn WheelsetGeometry>>,
    ) -> Result<VehicleModel, VehicleError> {
        let t = self.topology(path, geometries)?;
        expand::expand(&t, geometries).map_err(|e| field_error(path, e))
    }
}
