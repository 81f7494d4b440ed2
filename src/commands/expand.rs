//! `dycurv expand MODEL`: the vehicle file as the topology the program builds, printed as a
//! `Topology(...)` file in SI: a report-car template expanded into its bodies, wheelsets and
//! elements, a topology file with its assemblies placed and every name resolved. The text
//! reads back as a vehicle file that runs to the same results (its file paths stay relative
//! to the original file's folder).

use super::ExpandArgs;
use crate::error::CliError;
use dycurv_multibody::model_def::ElementSpec;
use dycurv_rail::topology::{
    BodyEntry, ElementEntry, Role, TopologyDef, VehicleFile, VehicleModel, WheelsetEntry,
};
use dycurv_rail::wheel_rail_contact::WheelsetGeometry;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

fn input_err(e: dycurv_rail::vehicle::VehicleError) -> CliError {
    CliError::Input(Box::new(e))
}

/// The flat topology (SI) of an expanded vehicle, its wheelset types as `def` has them
/// (converted to SI by the expansion of a template, as written for a topology in SI).
pub fn flat_topology(def: &TopologyDef, vm: &VehicleModel) -> TopologyDef {
    let roles: BTreeMap<&str, Role> = vm.roles.iter().map(|(n, r)| (n.as_str(), *r)).collect();
    let ws: BTreeMap<&str, &dycurv_rail::topology::WheelsetInfo> =
        vm.wheelsets.iter().map(|w| (w.body.as_str(), w)).collect();
    let bodies = vm
        .model
        .bodies
        .iter()
        .filter(|b| !ws.contains_key(b.name.as_str()))
        .map(|b| BodyEntry {
            name: b.name.clone(),
            role: roles.get(b.name.as_str()).copied().unwrap_or(Role::Other),
            mass: Some(b.mass),
            weight: None,
            inertia: b.inertia,
            station: b.station,
            height: b.height,
            free: b.dofs.clone(),
            couplings: b.couplings.clone(),
        })
        .collect();
    let wheelsets = vm
        .wheelsets
        .iter()
        .map(|w| WheelsetEntry {
            name: w.body.clone(),
            kind: w.kind.clone(),
            station: w.station,
            frame: w.frame.clone(),
        })
        .collect();
    let elements = vm
        .model
        .elements
        .iter()
        .filter_map(|e| match e {
            ElementSpec::Force(d) => Some(ElementEntry::from(d.clone())),
            ElementSpec::SpringSlider(d) => Some(ElementEntry::SpringSlider(d.clone())),
            ElementSpec::Plugin(_) => None,
        })
        .collect();
    TopologyDef {
        name: def.name.clone(),
        units: dycurv_multibody::units::UnitSystem::Si,
        gravity: Some(vm.gravity),
        rails: dycurv_rail::vehicle::RailsDef {
            stiffness: vm.rail_stiffness,
            damping: vm.rail_damping,
        },
        wheelset_types: def.wheelset_types.clone(),
        assemblies: BTreeMap::new(),
        bodies,
        wheelsets,
        elements,
        place: Vec::new(),
    }
}

/// The contact geometry of every wheelset type of a vehicle, by type name.
pub type Geometries = BTreeMap<String, Arc<dyn WheelsetGeometry>>;

/// A vehicle file read as the program reads it, before expansion: the file, the contact
/// geometry of each of its wheelset types prepared, and the file as a topology (a template
/// expanded into its flat topology, in SI; a topology file as it is, in its own units).
pub struct ReadVehicle {
    /// The file as read.
    pub file: VehicleFile,
    /// The contact geometry of each wheelset type.
    pub geometries: Geometries,
    /// The file as a topology.
    pub topology: TopologyDef,
}

/// Reads the vehicle file `path` as `dycurv expand` and `dycurv describe` do: loaded, its
/// contact geometries prepared, and as a topology ([`ReadVehicle`]). Bad input (a missing or
/// malformed file, a bad field of a template, an unreadable profile) is a
/// [`CliError::Input`] naming the file and the field.
pub fn read_vehicle(path: &Path) -> Result<ReadVehicle, CliError> {
    let file = VehicleFile::load(path).map_err(input_err)?;
    let geometries = file.geometries(path).map_err(input_err)?;
    let topology = file.topology(path, &geometries).map_err(input_err)?;
    Ok(ReadVehicle {
        file,
        geometries,
        topology,
    })
}

impl ReadVehicle {
    /// The vehicle expanded into its SI model (its assemblies placed, every name resolved,
    /// every value converted and checked), as [`VehicleFile::expand`] does; errors name the
    /// file `path` and the field.
    pub fn expand(&self, path: &Path) -> Result<VehicleModel, CliError> {
        dycurv_rail::topology::expand(&self.topology, &self.geometries)
            .map_err(|e| input_err(dycurv_rail::topology::field_error(path, e)))
    }
}

/// The expansion of the vehicle file `args.model` as RON text.
pub fn expansion(args: &ExpandArgs) -> Result<String, CliError> {
    let read = read_vehicle(&args.model)?;
    let text = match &read.file {
        // a template's expansion is flat and in SI already
        VehicleFile::Vehicle(_) => read.topology.clone(),
        VehicleFile::Topology(t) => {
            if t.units != dycurv_multibody::units::UnitSystem::Si {
                return Err(CliError::Usage(format!(
                    "{}: `dycurv expand` writes SI; this file is in `{}` units, whose wheelset \
                     types it would have to convert too (not done yet): convert the file to \
                     `units: si` first",
                    args.model.display(),
                    t.units
                )));
            }
            let vm = read.expand(&args.model)?;
            flat_topology(t, &vm)
        }
    };
    let pretty = ron::ser::PrettyConfig::new()
        .struct_names(false)
        .extensions(ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES);
    let body = ron::ser::to_string_pretty(&VehicleFile::Topology(text), pretty)
        .map_err(|e| CliError::Internal(format!("expansion as RON: {e}")))?;
    Ok(format!(
        "// {} expanded by `dycurv expand` (SI units; file paths relative to the original \
         file's folder)\n{body}\n",
        args.model.display()
    ))
}

/// Entry point of `dycurv expand`.
pub fn main(args: &ExpandArgs) -> Result<(), CliError> {
    let text = expansion(args)?;
    match &args.out {
        Some(p) => {
            // the file's folder is made when missing (`--out out/wagon.ron`)
            if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|source| CliError::Io {
                    action: crate::error::IoAction::CreateDir,
                    path: dir.to_path_buf(),
                    source,
                })?;
            }
            std::fs::write(p, text).map_err(|source| CliError::Io {
                action: crate::error::IoAction::Write,
                path: p.clone(),
                source,
            })
        }
        None => {
            print!("{text}");
            Ok(())
        }
    }
}
