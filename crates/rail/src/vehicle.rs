//! Rail vehicles described in RON files: a carbody, one truck type placed as many times as the
//! file says, one wheelset type placed at the truck's axles, built from the core's generic
//! elements (spring-dampers, linear-combination couplings, Coulomb friction) and the rail
//! crate's wheel/rail contact. Report section 2.5 and Appendix B.
//!
//! The file declares its unit system (`units: us` for lb, ft, slug, s, rad; or `si`); every
//! value is converted to SI once, at load.
//!
//! Modelling decisions (report Appendix B where legible, physics elsewhere):
//! - each truck frame's height and roll are coupled to the mean of its wheelsets' (B-1; the
//!   primary suspension is rigid vertically, as the report's equations have no vertical
//!   degrees of freedom), and the carbody's height to the mean of its trucks'; the weights of
//!   the truck frames and of the carbody therefore reach the wheelsets through these couplings
//!   (B-25); the roll moments reach them through the couplings too (B-26), from the actual
//!   suspension forces acting at their heights;
//! - the bolster is rigid with the carbody in yaw (B-40) and with the truck frame laterally;
//!   the centre-plate friction acts between truck frame and carbody (B-29);
//! - the interaxle bending and shear springs (`k_b2`, `k_s2`) act on deflections that include
//!   the forced-steering offsets of B-19 and B-20 in series: bending
//!   `psi_1 - psi_2 - dpsi`, shear `y_1 - y_2 - b (psi_1 + psi_2) - dy`, all coordinates in the
//!   truck's station frame; the curvature gains `G1..G6` change sign for a truck behind the
//!   carbody centre (the "±" of B-19);
//! - primary springs per axle box at `±d_p` (longitudinal `k_px`, lateral `k_py`), secondary
//!   springs per side at `±d_s` (lateral `k_sy` and vertical `k_sz`) between the truck frame at
//!   `h_ts` above its centre of mass and the carbody at `h_cs` below its centre of mass.

use crate::contact_geometry::{compute_cached, ContactTables, GeometrySpec};
use crate::creep::{CreepModel, LoadScaling};
use crate::elastic_contact::file::NormalContactDef;
use crate::elastic_contact::from_spec::SpecGeometry;
use crate::wheel_rail_contact::{ConicalGeometry, WheelsetGeometry};
use dycurv_multibody::elements::RelativeRate;
use dycurv_multibody::units::UnitSystem;
use dycurv_multibody::{Model, ModelError, Path, SpeedProfile};
use serde::{Deserialize, Serialize};
use std::path::{Path as FsPath, PathBuf};
use std::sync::Arc;
use thiserror::Error;

/// A vehicle file could not be read or built.
#[derive(Debug, Error)]
pub enum VehicleError {
    /// Reading failed.
    #[error("{}: {error}", path.display())]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        error: std::io::Error,
    },
    /// RON syntax or schema error: `FILE:LINE:COLUMN: field `PATH`: message`, the field
    /// path being that of the value written at the position (left out at the top level).
    #[error("{}:{line}:{column}: {}{message}", path.display(), field_prefix(field.as_deref()))]
    Syntax {
        /// File.
        path: PathBuf,
        /// Line.
        line: usize,
        /// Column.
        column: usize,
        /// Path of the field written at the position, if any.
        field: Option<String>,
        /// Message.
        message: String,
    },
    /// An invalid value: `FILE:LINE: field `PATH`: message`, the line that of the field (or of
    /// the entry that lacks it) when the file can be read again, else `FILE: field ...`.
    #[error("{}: field `{field}`: {message}", file_line(path, *line))]
    Invalid {
        /// File.
        path: PathBuf,
        /// Line of the field in the file, if found ([`crate::ron_source::SourceMap`]).
        line: Option<usize>,
        /// Field path.
        field: String,
        /// Message.
        message: String,
    },
    /// The contact geometry could not be prepared.
    #[error("{}: contact geometry: {message}", path.display())]
    Geometry {
        /// File.
        path: PathBuf,
        /// Message.
        message: String,
    },
    /// The assembled model is inconsistent.
    #[error("{}: {error}", path.display())]
    Model {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        error: ModelError,
    },
}

/// `field `PATH`: ` for a syntax error's field, nothing without one.
fn field_prefix(field: Option<&str>) -> String {
    field.map_or_else(String::new, |f| format!("field `{f}`: "))
}

/// `FILE:LINE`, or `FILE` without a line.
fn file_line(path: &FsPath, line: Option<usize>) -> String {
    match line {
        Some(l) => format!("{}:{l}", path.display()),
        None => path.display().to_string(),
    }
}

/// The syntax error `e` of the RON text `text` of file `path`, with the field path at its
/// position.
pub fn syntax_error(path: &FsPath, text: &str, e: &ron::error::SpannedError) -> VehicleError {
    let (line, column) = (e.span.start.line, e.span.start.col);
    VehicleError::Syntax {
        path: path.to_path_buf(),
        line,
        column,
        field: crate::ron_source::SourceMap::new(text).field_at(line, column),
        message: e.code.to_string(),
    }
}

/// Where the contact geometry comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum GeometrySource {
    /// A geometry spec (profiles + mounting) processed by the contact-geometry preprocessor;
    /// path relative to the vehicle file; results cached beside the spec.
    Spec(String),
    /// User-supplied tabulated functions of the net excursion (RON), path relative to the file.
    Functions(String),
    /// A DYTSI contact table (`RSGEO.dat`, path relative to the file) for an elastic contact
    /// with `hertz: Tabulated`: one patch per wheel, its normal force, ellipse and Kalker
    /// coefficients from the table at the wheel's lateral displacement
    /// ([`crate::elastic_contact::rsgeo_gap`]). The table is in SI whatever the file's units.
    /// With it the creep coefficients come from the table; the file's `tread`, `flange` and
    /// `nominal_load` are then not used.
    Rsgeo {
        /// The table's path.
        file: String,
        /// How its columns are interpolated (default `CubicSpline`, DYTSI's `cspline`).
        #[serde(default)]
        interpolation: crate::contact_geometry::RsgeoInterpolation,
        /// Shear modulus the Kalker coefficients are scaled with (a stress).
        shear_modulus: f64,
        /// Whether the creep law's spin moment is applied (default false: DYTSI applies none).
        #[serde(default)]
        spin_moment: bool,
    },
    /// Conical wheels on knife-edge rails, optional flange cone: `(r0, a, lambda, flange)` with
    /// flange `(clearance, angle rad, dr, dy)`; lengths in the file's units.
    Conical {
        /// Centred rolling radius.
        r0: f64,
        /// Half contact distance.
        a: f64,
        /// Conicity.
        lambda: f64,
        /// Optional flange cone.
        #[serde(default)]
        flange: Option<(f64, f64, f64, f64)>,
    },
}

/// Linear creep coefficients of a patch at the nominal load (file units: force, force·length,
/// force·length², force).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientsDef {
    /// Lateral.
    pub f11: f64,
    /// Lateral/spin.
    pub f12: f64,
    /// Spin.
    pub f22: f64,
    /// Longitudinal.
    pub f33: f64,
}

/// Wheel/rail contact of a wheelset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactDef {
    /// Geometry.
    pub geometry: GeometrySource,
    /// Creep law.
    #[serde(default)]
    pub creep_law: CreepModel,
    /// Tread coefficients.
    pub tread: CoefficientsDef,
    /// Flange coefficients.
    pub flange: CoefficientsDef,
    /// Load at which the coefficients are given.
    pub nominal_load: f64,
    /// How they scale with load.
    #[serde(default)]
    pub load_scaling: LoadScaling,
    /// Friction at the tread.
    pub mu_tread: f64,
    /// Friction at the flange.
    pub mu_flange: f64,
    /// Rigid (the report's, default) or compliant flange contact.
    #[serde(default)]
    pub flange_contact: FlangeContactDef,
    /// Rigid (the report's, default) or elastic normal contact
    /// ([`crate::elastic_contact::file`]).
    #[serde(default, skip_serializing_if = "NormalContactDef::is_rigid")]
    pub normal: NormalContactDef,
}

/// How the flange meets its rail.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum FlangeContactDef {
    /// Rigid contact (report A-56): in two-point contact the flanging rail follows the
    /// wheelset at the flange clearance and its equation gives the flange force.
    #[default]
    Rigid,
    /// Compliant contact: the flange force follows Hertz's law `N = K d^{3/2}` from the
    /// normal approach `d` of the wheel's overlap beyond the flange clearance, in series with
    /// the rail's spring and damper; `K = load / approach^{3/2}` from one point of the law.
    Hertz {
        /// A normal force of the law.
        load: f64,
        /// The normal approach at that force.
        approach: f64,
    },
}

/// A wheelset type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WheelsetDef {
    /// Weight.
    pub weight: f64,
    /// Roll moment of inertia (the report takes it equal to the yaw inertia).
    pub roll_inertia: f64,
    /// Spin (pitch) moment of inertia.
    pub spin_inertia: f64,
    /// Yaw moment of inertia.
    pub yaw_inertia: f64,
    /// Drive (+) or brake (-) torque per axle.
    #[serde(default)]
    pub drive_torque: f64,
    /// Contact.
    pub contact: ContactDef,
}

/// Lateral rail flexibility, per rail (report 2.3.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailsDef {
    /// Lateral stiffness.
    pub stiffness: f64,
    /// Lateral damping.
    pub damping: f64,
}

/// Primary suspension per axle box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrimaryDef {
    /// Longitudinal stiffness `k_px`.
    pub kx: f64,
    /// Longitudinal damping `c_px`.
    pub cx: f64,
    /// Lateral stiffness `k_py`.
    pub ky: f64,
    /// Lateral damping `c_py`.
    pub cy: f64,
    /// Half the lateral spacing of the longitudinal springs, `d_p`.
    pub half_spacing: f64,
}

/// Direct interaxle connection (self-steered radial trucks, forced-steering linkages).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteraxleDef {
    /// Bending stiffness `k_b2` (moment per radian).
    #[serde(default)]
    pub bending: f64,
    /// Bending damping.
    #[serde(default)]
    pub bending_damping: f64,
    /// Shear stiffness `k_s2` (force per length).
    #[serde(default)]
    pub shear: f64,
    /// Shear damping.
    #[serde(default)]
    pub shear_damping: f64,
}

/// Forced-steering gains (B-19, B-20).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteeringDef {
    /// Curvature gains `G1..G6`.
    #[serde(default)]
    pub g: [f64; 6],
    /// Cant-deficiency gains `H1..H3`.
    #[serde(default)]
    pub h: [f64; 3],
}

/// Secondary yaw restraint between truck frame and carbody (through the bolster).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum SecondaryYawDef {
    /// Centre-plate Coulomb friction with a viscous band (B-29).
    Friction {
        /// Breakaway torque `T_o`.
        breakaway: f64,
        /// Band slope `k_o` (torque per rad/s).
        band_slope: f64,
        /// The relative yaw rate the friction acts on: `Exact` (default) or `OwnFrames`
        /// (truck and carbody yaw rates each relative to its own track frame, the reading of
        /// the report's text; see [`RelativeRate`]).
        #[serde(default)]
        rate: RelativeRate,
    },
    /// Centre-plate friction with genuine stick: a torsional spring-damper (the plate and
    /// bolster's elasticity) in series with a Coulomb slider that breaks away at `breakaway`
    /// (see [`dycurv_multibody::spring_slider`]). Below the breakaway torque the plate sticks
    /// and holds a steady torque without creeping; stick/slip changes are located events. Not
    /// the report's model (that is `Friction`, whose viscous band lets the truck creep under
    /// any torque and leaves no torque at rest).
    SpringSlider {
        /// Breakaway torque `T_o`.
        breakaway: f64,
        /// Torsional stiffness of the stuck plate (torque per rad).
        stiffness: f64,
        /// Damping in parallel with that stiffness (torque per rad/s).
        #[serde(default)]
        damping: f64,
    },
    /// A linear yaw spring-damper between truck frame and carbody (air-spring yaw stiffness,
    /// yaw dampers); its deflection is the exact relative yaw, so in a curve it carries the
    /// torque of the truck's turning relative to the carbody, `stiffness l_s / R`.
    SpringDamper {
        /// Yaw stiffness (torque per rad).
        stiffness: f64,
        /// Yaw damping (torque per rad/s).
        #[serde(default)]
        damping: f64,
    },
    /// No yaw restraint.
    Free,
}

/// Secondary suspension per side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SecondaryDef {
    /// Lateral stiffness `k_sy` per side.
    pub ky: f64,
    /// Lateral damping per side.
    pub cy: f64,
    /// Vertical stiffness `k_sz` per side.
    pub kz: f64,
    /// Vertical damping per side.
    pub cz: f64,
    /// Half lateral spacing `d_s`.
    pub half_spacing: f64,
    /// Yaw restraint.
    pub yaw: SecondaryYawDef,
}

/// A truck type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruckDef {
    /// Truck frame weight (including the bolster).
    pub weight: f64,
    /// Roll inertia.
    pub roll_inertia: f64,
    /// Yaw inertia.
    pub yaw_inertia: f64,
    /// Half wheelbase `b`.
    pub half_wheelbase: f64,
    /// Height of the truck frame's centre of mass above the axles, `h_tp`.
    pub primary_height: f64,
    /// Height of the secondary suspension above the truck's centre of mass, `h_ts`.
    pub secondary_height: f64,
    /// Primary suspension.
    pub primary: PrimaryDef,
    /// Interaxle connection.
    #[serde(default)]
    pub interaxle: InteraxleDef,
    /// Steering gains.
    #[serde(default)]
    pub steering: SteeringDef,
    /// Secondary suspension.
    pub secondary: SecondaryDef,
}

/// The carbody.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarbodyDef {
    /// Weight.
    pub weight: f64,
    /// Roll inertia.
    pub roll_inertia: f64,
    /// Yaw inertia (including the bolsters).
    pub yaw_inertia: f64,
    /// Height of its centre of mass above the secondary suspension, `h_cs`.
    pub height_above_secondary: f64,
}

/// Placement of a truck.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruckPlacement {
    /// Name (bodies are named `<name>`, wheelsets `ws1..` front to rear).
    pub name: String,
    /// Station of the truck centre relative to the carbody centre (forward positive).
    pub station: f64,
}

/// A vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(rename = "Vehicle")]
pub struct VehicleDef {
    /// Description.
    pub name: String,
    /// Unit system of every value in the file.
    pub units: UnitSystem,
    /// Gravitational acceleration in the file's units (standard gravity when absent).
    #[serde(default)]
    pub gravity: Option<f64>,
    /// Wheelset type.
    pub wheelset: WheelsetDef,
    /// Rails.
    pub rails: RailsDef,
    /// Truck type.
    pub truck: TruckDef,
    /// Carbody.
    pub carbody: CarbodyDef,
    /// Truck placements, front first.
    pub trucks: Vec<TruckPlacement>,
}

/// Options of the built model that belong to the run, not the vehicle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BuildOptions {
    /// Expose the centre-plate friction's kinks as switching functions (for event-locating
    /// solvers); the 1983 fixed-step scheme evaluates the piecewise law directly.
    pub locate_friction_kinks: bool,
    /// The track whose gauge irregularity moves the rails' rest positions under every
    /// wheelset ([`crate::wheel_rail_contact::WheelRailParams::gauge`]); `None` for the designed gauge.
    pub gauge: Option<Arc<crate::track::Track>>,
}

/// Checks a stick-slip centre plate's values as [`build`] would, for analyses that replace
/// the plate by one of its limits before building (`dycurv steady`, `dycurv stability`), so
/// that invalid values are reported there too; other restraints are checked when built.
pub fn check_secondary_yaw(def: &VehicleDef, path: &FsPath) -> Result<(), VehicleError> {
    if let SecondaryYawDef::SpringSlider {
        breakaway,
        stiffness,
        damping,
    } = def.truck.secondary.yaw
    {
        let c = crate::topology::conv::Conv { units: def.units };
        crate::topology::template::slider_values(&c, breakaway, stiffness, damping)
            .map_err(|e| crate::topology::field_error(path, e))?;
    }
    Ok(())
}

/// The kind of a wheelset's contact element.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactKind {
    /// [`crate::wheel_rail_contact::WheelRailContact`]: modes by
    /// [`crate::wheel_rail_contact::wheel_modes`], tags by
    /// [`crate::wheel_rail_contact::ContactGuard`].
    Rigid,
    /// [`crate::elastic_contact::ElasticWheelRail`]: modes by
    /// [`crate::elastic_contact::wheel_label`], tags by [`crate::elastic_contact::PatchGuard`].
    Elastic,
}

impl ContactKind {
    /// What wheel `side` touches in element mode `mode` (`1pt`, `2pt`, `flange`, and for an
    /// elastic contact `lifted`).
    pub fn wheel_label(self, mode: u32, side: crate::wheel_rail_contact::Side) -> &'static str {
        match self {
            ContactKind::Rigid => {
                let (l, r) = crate::wheel_rail_contact::wheel_modes(mode);
                if side == crate::wheel_rail_contact::Side::Left {
                    l
                } else {
                    r
                }
                .label()
            }
            ContactKind::Elastic => crate::elastic_contact::wheel_label(mode, side),
        }
    }

    /// The wheel whose guard fired, from the event's tag; `None` for a tag this kind never
    /// gives.
    pub fn guard_side(self, tag: u32) -> Option<crate::wheel_rail_contact::Side> {
        match self {
            ContactKind::Rigid => {
                crate::wheel_rail_contact::ContactGuard::from_tag(tag).map(|g| g.side())
            }
            ContactKind::Elastic => {
                crate::elastic_contact::PatchGuard::from_tag(tag).map(|g| g.side)
            }
        }
    }
}

/// The typed handles of a built vehicle's parts: which bodies are its wheelsets, bogie frames
/// and carbody, and which constraint elements its contacts, found by their roles in the file
/// (never by parsing names).
#[derive(Debug, Clone)]
pub struct VehicleParts {
    /// The carbody's body index (the first body with `role: Carbody`), if any.
    pub carbody: Option<usize>,
    /// Bogie-frame (truck) body indices (`role: Frame`), in body order (front first for the
    /// report's car).
    pub trucks: Vec<usize>,
    /// Their body names.
    pub truck_names: Vec<String>,
    /// Wheelset body indices, front first.
    pub wheelsets: Vec<usize>,
    /// Their body names (`ws1`, ... front to rear).
    pub wheelset_names: Vec<String>,
    /// Their stations ahead of the vehicle's origin (m).
    pub wheelset_stations: Vec<f64>,
    /// Nominal rolling radius of each wheelset (m).
    pub wheel_radius: Vec<f64>,
    /// Index of each wheelset's contact element among the model's constraint elements
    /// ([`Model::constraint`], [`Model::constraint_mode`]), front first.
    pub contacts: Vec<usize>,
    /// The same elements as components of the model's hybrid numbering
    /// ([`Model::constraint_component`]), by which event records name their owners.
    pub contact_components: Vec<usize>,
    /// The kind of each wheelset's contact, which tells how its modes and event tags read.
    pub contact_kinds: Vec<ContactKind>,
    /// Index into `trucks` of each wheelset's frame; `None` for a wheelset without one.
    pub truck_of_wheelset: Vec<Option<usize>>,
    /// Nominal rolling radius (m) of the leading wheelset.
    pub r0: f64,
    /// Flange clearance (m) of the leading wheelset when its profile pair has two-point
    /// contact.
    pub flange_clearance: Option<f64>,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Steepest contact angle each wheel (left, right) of the leading wheelset can reach on
    /// its rail (rad), from the contact geometry
    /// ([`crate::wheel_rail_contact::steepest_contact_angle`]); 0 if none.
    pub steepest_contact_angle: [f64; 2],
    /// Nadal's flange-climb limit of L/V at that angle with the flange friction, per wheel.
    pub nadal_limit: [f64; 2],
    /// Weinstock's limit of the axle-sum L/V per flanging wheel: its Nadal limit plus the
    /// tread friction coefficient of the other wheel (the other wheel's lateral creep force
    /// saturated against the climb).
    pub weinstock_limit: [f64; 2],
}

/// Read a vehicle file.
pub fn load(path: &FsPath) -> Result<VehicleDef, VehicleError> {
    let text = crate::text::read_to_string(path).map_err(|error| VehicleError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    ron::from_str(&text).map_err(|e| syntax_error(path, &text, &e))
}

/// Prepare the contact geometry of the template `def` of the file at `path`.
pub fn contact_geometry(
    def: &VehicleDef,
    path: &FsPath,
) -> Result<Arc<dyn WheelsetGeometry>, VehicleError> {
    prepare_geometry(
        &def.wheelset.contact.geometry,
        def.units,
        path,
        "wheelset.contact.geometry",
    )
}

/// Prepare the contact geometry `source` of a file at `path` in `units` (files relative to
/// it; a conical geometry's lengths converted and checked, named under `field`).
pub fn prepare_geometry(
    source: &GeometrySource,
    units: UnitSystem,
    path: &FsPath,
    field: &str,
) -> Result<Arc<dyn WheelsetGeometry>, VehicleError> {
    let base = path.parent().unwrap_or(FsPath::new("."));
    let gerr = |m: String| VehicleError::Geometry {
        path: path.to_path_buf(),
        message: m,
    };
    let c = crate::topology::conv::Conv { units };
    let si = crate::topology::contact::geometry_si(&c, field, source)
        .map_err(|e| crate::topology::field_error(path, e))?;
    Ok(match &si {
        GeometrySource::Spec(p) => {
            let sp = base.join(p);
            memo::cached(&sp, || {
                let spec = GeometrySpec::load(&sp).map_err(|e| gerr(e.to_string()))?;
                let cache_dir = sp
                    .parent()
                    .map(|d| d.join(".cache"))
                    .unwrap_or_else(|| PathBuf::from(".cache"));
                let (table, _) =
                    compute_cached(&spec, &cache_dir).map_err(|e| gerr(e.to_string()))?;
                let tables =
                    ContactTables::from_geometry(&table).map_err(|e| gerr(e.to_string()))?;
                let g: Arc<dyn WheelsetGeometry> =
                    Arc::new(SpecGeometry::new(tables, spec.clone(), cache_dir.clone()));
                let profiles = vec![
                    spec.left.wheel_path,
                    spec.left.rail_path,
                    spec.right.wheel_path,
                    spec.right.rail_path,
                ];
                Ok((g, profiles))
            })?
        }
        GeometrySource::Functions(p) => {
            let fp = base.join(p);
            memo::cached(&fp, || {
                let g: Arc<dyn WheelsetGeometry> =
                    Arc::new(ContactTables::load_functions(&fp).map_err(|e| gerr(e.to_string()))?);
                Ok((g, Vec::new()))
            })?
        }
        GeometrySource::Rsgeo {
            file,
            interpolation,
            shear_modulus,
            spin_moment,
        } => {
            // read for each build, not memoised by its path: the geometry carries the file's
            // parameters (shear modulus, interpolation, spin moment), which `--set` and
            // `--vary` change while the table stays (a 3402-row table reads in about a ms)
            let t = crate::contact_geometry::RsgeoTable::load(base.join(file))
                .map_err(|e| gerr(e.to_string()))?
                .with_interpolation(*interpolation);
            Arc::new(crate::elastic_contact::RsgeoGeometry::new(
                t,
                *shear_modulus,
                *spin_moment,
            ))
        }
        GeometrySource::Conical {
            r0,
            a,
            lambda,
            flange,
        } => Arc::new(ConicalGeometry {
            r0: *r0,
            a: *a,
            lambda: *lambda,
            flange: *flange,
        }),
    })
}

/// Every file a vehicle file `path` (read as `def`) makes a run read: the vehicle file itself,
/// then its contact-geometry source (a geometry spec and the wheel and rail profiles it names,
/// or a functions file), in that order, without repeats; none beyond the vehicle file for a
/// conical geometry. A batch plan hashes and copies exactly these.
///
/// # Errors
/// The geometry spec cannot be read or names a profile that cannot (the error names the file).
pub fn input_files(def: &VehicleDef, path: &FsPath) -> Result<Vec<PathBuf>, VehicleError> {
    crate::topology::VehicleFile::Vehicle(def.clone()).input_files(path)
}

/// The files a contact-geometry `source` of the vehicle file `path` reads: a geometry spec
/// and its four profiles, or a functions file; none for a conical geometry.
pub fn geometry_files(
    source: &GeometrySource,
    path: &FsPath,
) -> Result<Vec<PathBuf>, VehicleError> {
    let base = path.parent().unwrap_or(FsPath::new("."));
    Ok(match source {
        GeometrySource::Spec(p) => {
            let sp = base.join(p);
            let spec = GeometrySpec::load(&sp).map_err(|e| VehicleError::Geometry {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
            vec![
                sp,
                spec.left.wheel_path,
                spec.left.rail_path,
                spec.right.wheel_path,
                spec.right.rail_path,
            ]
        }
        GeometrySource::Functions(p) => vec![base.join(p)],
        GeometrySource::Rsgeo { file, .. } => vec![base.join(file)],
        GeometrySource::Conical { .. } => Vec::new(),
    })
}

/// The contact geometries this process has built from files, so that a sweep or a batch,
/// which builds the same car once per case (and once more in its up-front check), reads and
/// tabulates a profile pair once. An entry is used only while every file it was built from
/// (the spec or functions file, and a spec's four profiles) has the length and modification
/// time it had then; a file that cannot be read is never memoised.
mod memo {
    use super::WheelsetGeometry;
    use std::collections::HashMap;
    use std::path::{Path, PathBuf};
    use std::sync::{Arc, Mutex, OnceLock};
    use std::time::SystemTime;

    type Stamp = (PathBuf, u64, SystemTime);
    type Entry = (Vec<Stamp>, Arc<dyn WheelsetGeometry>);

    fn table() -> &'static Mutex<HashMap<PathBuf, Entry>> {
        static T: OnceLock<Mutex<HashMap<PathBuf, Entry>>> = OnceLock::new();
        T.get_or_init(|| Mutex::new(HashMap::new()))
    }

    fn key(file: &Path) -> PathBuf {
        std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf())
    }

    fn stamp(file: &Path) -> Option<Stamp> {
        let m = std::fs::metadata(file).ok()?;
        Some((file.to_path_buf(), m.len(), m.modified().ok()?))
    }

    /// The geometry built from `file`, if it was and none of its files has changed since;
    /// otherwise `build`'s, which also names the other files it read, remembered.
    pub(super) fn cached<E>(
        file: &Path,
        build: impl FnOnce() -> Result<(Arc<dyn WheelsetGeometry>, Vec<PathBuf>), E>,
    ) -> Result<Arc<dyn WheelsetGeometry>, E> {
        let key = key(file);
        if let Ok(t) = table().lock() {
            if let Some((stamps, g)) = t.get(&key) {
                if stamps.iter().all(|s| stamp(&s.0).as_ref() == Some(s)) {
                    return Ok(g.clone());
                }
            }
        }
        let (g, also) = build()?;
        let stamps: Option<Vec<Stamp>> = std::iter::once(file)
            .chain(also.iter().map(PathBuf::as_path))
            .map(stamp)
            .collect();
        if let (Some(stamps), Ok(mut t)) = (stamps, table().lock()) {
            t.insert(key, (stamps, g.clone()));
        }
        Ok(g)
    }
}

/// Stations (m, relative to the carbody centre, forward positive) of the wheelsets, front to
/// rear: each truck's leading and trailing axle at `±b` from its centre. Wheelset `k` is named
/// `ws{k+1}` and belongs to truck `k / 2`.
pub fn wheelset_stations(def: &VehicleDef, path: &FsPath) -> Result<Vec<f64>, VehicleError> {
    crate::topology::template::wheelset_stations(def)
        .map_err(|e| crate::topology::field_error(path, e))
}

/// Build the model of a vehicle travelling along `track` at `speed`, its carbody centre at arc
/// length `s0` at t = 0: the template expanded into its topology
/// ([`crate::topology::template::to_topology`]), expanded and built
/// ([`crate::topology::build()`]).
pub fn build(
    def: &VehicleDef,
    path: &FsPath,
    geometry: Arc<dyn WheelsetGeometry>,
    track: Arc<dyn Path>,
    speed: SpeedProfile,
    s0: f64,
    opts: BuildOptions,
) -> Result<(Model, VehicleParts), VehicleError> {
    let file = crate::topology::VehicleFile::Vehicle(def.clone());
    let mut geometries = std::collections::BTreeMap::new();
    geometries.insert(
        crate::topology::template::WHEELSET_TYPE.to_string(),
        geometry,
    );
    let vm = file.expand(path, &geometries)?;
    build_model(&vm, &geometries, path, track, speed, s0, &opts)
}

/// Build an expanded vehicle ([`crate::topology::build()`]), errors naming the file `path`.
pub fn build_model(
    vm: &crate::topology::VehicleModel,
    geometries: &std::collections::BTreeMap<String, Arc<dyn WheelsetGeometry>>,
    path: &FsPath,
    track: Arc<dyn Path>,
    speed: SpeedProfile,
    s0: f64,
    opts: &BuildOptions,
) -> Result<(Model, VehicleParts), VehicleError> {
    crate::topology::build(vm, geometries, track, speed, s0, opts).map_err(|e| match e {
        crate::topology::BuildError::Geometry(message) => VehicleError::Geometry {
            path: path.to_path_buf(),
            message,
        },
        crate::topology::BuildError::Model(error) => VehicleError::Model {
            path: path.to_path_buf(),
            error,
        },
    })
}

/// How far (m) [`centred_state`] puts each wheelset with an elastic contact into its rails:
/// a start for the static equilibrium's Newton iteration (at zero approach Hertz's law has no
/// stiffness and the equations would be singular); the static approach of a loaded wheel is
/// some 50 to 150 um.
pub const STATIC_APPROACH_GUESS: f64 = 2e-5;

/// Initial ODE state: everything centred, wheelsets spinning at the pure-rolling rate for the
/// initial speed; a wheelset with an elastic contact [`STATIC_APPROACH_GUESS`] into its rails.
pub fn centred_state(model: &Model, parts: &VehicleParts, speed: f64) -> Vec<f64> {
    let mut x = vec![0.0; model.ode_len()];
    for (k, &w) in parts.wheelsets.iter().enumerate() {
        if let Some(i) = model.spin_index(w) {
            x[i] = speed / parts.wheel_radius[k];
        }
        if parts.contact_kinds[k] == ContactKind::Elastic {
            if let Some(i) = model.q_index(w, dycurv_multibody::Dir::Z) {
                x[i] = -STATIC_APPROACH_GUESS;
            }
        }
    }
    x
}
