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
use crate::creep::{CreepCoefficients, CreepLaw, CreepModel, LoadScaling, NominalPatch};
use crate::wheel_rail_contact::{
    ConicalGeometry, WheelRailContact, WheelRailParams, WheelsetGeometry,
};
use dycurv_multibody::elements::{
    CombinationTerm, CoulombDef, ElementDef, LinearCombinationDef, RelativeRate, RotationalDef,
    SpringDamperDef,
};
use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_multibody::{
    BodyDef, CouplingDef, CouplingTerm, Dir, MarkerDef, Model, ModelBuilder, ModelError, Path,
    SpeedProfile, SpringSlider, SpringSliderDef,
};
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
    /// RON syntax or schema error.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Syntax {
        /// File.
        path: PathBuf,
        /// Line.
        line: usize,
        /// Column.
        column: usize,
        /// Message.
        message: String,
    },
    /// An invalid value.
    #[error("{}: field `{field}`: {message}", path.display())]
    Invalid {
        /// File.
        path: PathBuf,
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

/// Where the contact geometry comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum GeometrySource {
    /// A geometry spec (profiles + mounting) processed by the contact-geometry preprocessor;
    /// path relative to the vehicle file; results cached beside the spec.
    Spec(String),
    /// User-supplied tabulated functions of the net excursion (RON), path relative to the file.
    Functions(String),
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
    /// wheelset ([`WheelRailParams::gauge`]); `None` for the designed gauge.
    pub gauge: Option<Arc<crate::track::Track>>,
}

/// A stick-slip centre plate's breakaway, stiffness and damping in SI, checked (positive,
/// positive, not negative) and named by their fields.
fn slider_values(
    c: &Conv<'_>,
    breakaway: f64,
    stiffness: f64,
    damping: f64,
) -> Result<(f64, f64, f64), VehicleError> {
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
        let c = Conv { u: def.units, path };
        slider_values(&c, breakaway, stiffness, damping)?;
    }
    Ok(())
}

/// Indices of a built vehicle's parts.
#[derive(Debug, Clone)]
pub struct VehicleParts {
    /// Carbody body index.
    pub carbody: usize,
    /// Truck body indices, front first.
    pub trucks: Vec<usize>,
    /// Wheelset body indices, front first.
    pub wheelsets: Vec<usize>,
    /// Index of each wheelset's contact element among the model's constraint elements
    /// ([`Model::constraint`], [`Model::constraint_mode`]), front first.
    pub contacts: Vec<usize>,
    /// Truck index of each wheelset.
    pub truck_of_wheelset: Vec<usize>,
    /// Nominal rolling radius (m).
    pub r0: f64,
    /// Flange clearance (m) when the profile pair has two-point contact.
    pub flange_clearance: Option<f64>,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Steepest contact angle each wheel (left, right) can reach on its rail (rad), from the
    /// contact geometry ([`crate::wheel_rail_contact::steepest_contact_angle`]); 0 if none.
    pub steepest_contact_angle: [f64; 2],
    /// Nadal's flange-climb limit of L/V at that angle with the flange friction, per wheel.
    pub nadal_limit: [f64; 2],
}

/// Read a vehicle file.
pub fn load(path: &FsPath) -> Result<VehicleDef, VehicleError> {
    let text = crate::text::read_to_string(path).map_err(|error| VehicleError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    ron::from_str(&text).map_err(|e| VehicleError::Syntax {
        path: path.to_path_buf(),
        line: e.span.start.line,
        column: e.span.start.col,
        message: e.code.to_string(),
    })
}

struct Conv<'a> {
    u: UnitSystem,
    path: &'a FsPath,
}

impl Conv<'_> {
    fn v(&self, field: &str, value: f64, q: Quantity) -> Result<f64, VehicleError> {
        let si = self.u.to_si(value, q).map_err(|e| VehicleError::Invalid {
            path: self.path.to_path_buf(),
            field: field.into(),
            message: e.to_string(),
        })?;
        Ok(si)
    }
    fn pos(&self, field: &str, value: f64, q: Quantity) -> Result<f64, VehicleError> {
        let si = self.v(field, value, q)?;
        if si > 0.0 {
            Ok(si)
        } else {
            Err(VehicleError::Invalid {
                path: self.path.to_path_buf(),
                field: field.into(),
                message: format!("must be positive, got {value}"),
            })
        }
    }
    fn nonneg(&self, field: &str, value: f64, q: Quantity) -> Result<f64, VehicleError> {
        let si = self.v(field, value, q)?;
        if si >= 0.0 {
            Ok(si)
        } else {
            Err(VehicleError::Invalid {
                path: self.path.to_path_buf(),
                field: field.into(),
                message: format!("must not be negative, got {value}"),
            })
        }
    }
}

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

/// Prepare the contact geometry of a vehicle file.
pub fn contact_geometry(
    def: &VehicleDef,
    path: &FsPath,
) -> Result<Arc<dyn WheelsetGeometry>, VehicleError> {
    let base = path.parent().unwrap_or(FsPath::new("."));
    let gerr = |m: String| VehicleError::Geometry {
        path: path.to_path_buf(),
        message: m,
    };
    let c = Conv { u: def.units, path };
    Ok(match &def.wheelset.contact.geometry {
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
                let g: Arc<dyn WheelsetGeometry> = Arc::new(
                    ContactTables::from_geometry(&table).map_err(|e| gerr(e.to_string()))?,
                );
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
        GeometrySource::Conical {
            r0,
            a,
            lambda,
            flange,
        } => Arc::new(ConicalGeometry {
            r0: c.pos("wheelset.contact.geometry.r0", *r0, Quantity::Length)?,
            a: c.pos("wheelset.contact.geometry.a", *a, Quantity::Length)?,
            lambda: if lambda.is_finite() && *lambda >= 0.0 {
                *lambda
            } else {
                return Err(VehicleError::Invalid {
                    path: path.to_path_buf(),
                    field: "wheelset.contact.geometry.lambda".into(),
                    message: format!("must be finite and not negative, got {lambda}"),
                });
            },
            flange: match flange {
                Some((yfc, ang, dr, dy)) => Some((
                    c.pos("wheelset.contact.geometry.flange.0", *yfc, Quantity::Length)?,
                    if ang.is_finite() && *ang > 0.0 && *ang < std::f64::consts::FRAC_PI_2 {
                        *ang
                    } else {
                        return Err(VehicleError::Invalid {
                            path: path.to_path_buf(),
                            field: "wheelset.contact.geometry.flange.1".into(),
                            message: format!(
                                "flange angle must lie strictly between 0 and pi/2 rad, got {ang}"
                            ),
                        });
                    },
                    c.nonneg("wheelset.contact.geometry.flange.2", *dr, Quantity::Length)?,
                    c.nonneg("wheelset.contact.geometry.flange.3", *dy, Quantity::Length)?,
                )),
                None => None,
            },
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
    let base = path.parent().unwrap_or(FsPath::new("."));
    let mut files = vec![path.to_path_buf()];
    match &def.wheelset.contact.geometry {
        GeometrySource::Spec(p) => {
            let sp = base.join(p);
            let spec = GeometrySpec::load(&sp).map_err(|e| VehicleError::Geometry {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
            files.push(sp);
            for f in [
                spec.left.wheel_path,
                spec.left.rail_path,
                spec.right.wheel_path,
                spec.right.rail_path,
            ] {
                if !files.contains(&f) {
                    files.push(f);
                }
            }
        }
        GeometrySource::Functions(p) => files.push(base.join(p)),
        GeometrySource::Conical { .. } => {}
    }
    Ok(files)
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
    let c = Conv { u: def.units, path };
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

/// Build the model of a vehicle travelling along `track` at `speed`, its carbody centre at arc
/// length `s0` at t = 0.
pub fn build(
    def: &VehicleDef,
    path: &FsPath,
    geometry: Arc<dyn WheelsetGeometry>,
    track: Arc<dyn Path>,
    speed: SpeedProfile,
    s0: f64,
    opts: BuildOptions,
) -> Result<(Model, VehicleParts), VehicleError> {
    let c = Conv { u: def.units, path };
    let invalid = |field: &str, message: String| VehicleError::Invalid {
        path: path.to_path_buf(),
        field: field.into(),
        message,
    };
    // values more than 1000 times outside any rail vehicle's are refused (the warnings of
    // that check are the program's to report)
    if let Some(f) = crate::plausibility::check(def)
        .into_iter()
        .find(|f| f.severity == crate::plausibility::Severity::Refusal)
    {
        return Err(invalid(&f.field, f.message));
    }
    let g = match def.gravity {
        Some(v) => c.pos("gravity", v, Quantity::Acceleration)?,
        None => dycurv_multibody::STANDARD_GRAVITY,
    };
    let r0 = geometry
        .nominal_radius()
        .map_err(|e| VehicleError::Geometry {
            path: path.to_path_buf(),
            message: e.0,
        })?;
    if !(r0.is_finite() && r0 > 0.0) {
        return Err(VehicleError::Geometry {
            path: path.to_path_buf(),
            message: format!("nominal rolling radius {r0} m is not positive"),
        });
    }
    let yfc = geometry.flange_clearance(crate::wheel_rail_contact::Side::Left);
    let gamma_max = crate::wheel_rail_contact::Side::BOTH.map(|side| {
        crate::wheel_rail_contact::steepest_contact_angle(geometry.as_ref(), side).unwrap_or(0.0)
    });
    if def.trucks.is_empty() {
        return Err(invalid(
            "trucks",
            "at least one truck placement is needed".into(),
        ));
    }
    let w = &def.wheelset;
    let t = &def.truck;
    let cb = &def.carbody;
    let mass = |field: &str, weight: f64| -> Result<f64, VehicleError> {
        Ok(c.pos(field, weight, Quantity::Force)? / g)
    };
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
    for (i, pi) in def.trucks.iter().enumerate() {
        for (j, pj) in def.trucks.iter().enumerate().skip(i + 1) {
            let gap = c.v(
                &format!("trucks[{j}].station"),
                pj.station,
                Quantity::Length,
            )? - c.v(
                &format!("trucks[{i}].station"),
                pi.station,
                Quantity::Length,
            )?;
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

    let mut mb = ModelBuilder::new(track, speed, s0).gravity(g);
    // wheelsets first (truck couplings refer to them), then trucks, then the carbody
    let ws_station = wheelset_stations(def, path)?;
    let ws_names: Vec<(String, usize)> = (0..ws_station.len())
        .map(|k| (format!("ws{}", k + 1), k / 2))
        .collect();
    let mut wheelsets = Vec::new();
    for ((name, _), st) in ws_names.iter().zip(&ws_station) {
        let i = mb.add_body(BodyDef {
            name: name.clone(),
            mass: mass("wheelset.weight", w.weight)?,
            inertia: [
                c.pos("wheelset.roll_inertia", w.roll_inertia, Quantity::Inertia)?,
                c.pos("wheelset.spin_inertia", w.spin_inertia, Quantity::Inertia)?,
                c.pos("wheelset.yaw_inertia", w.yaw_inertia, Quantity::Inertia)?,
            ],
            station: *st,
            height: r0,
            dofs: vec![Dir::Y, Dir::Yaw],
            spin: true,
            couplings: vec![],
        });
        wheelsets.push(i);
    }
    let mut trucks = Vec::new();
    for (ti, p) in def.trucks.iter().enumerate() {
        let st = c.v(
            &format!("trucks[{ti}].station"),
            p.station,
            Quantity::Length,
        )?;
        let (wa, wb) = (&ws_names[2 * ti].0, &ws_names[2 * ti + 1].0);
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
        let i = mb.add_body(BodyDef {
            name: p.name.clone(),
            mass: mass("truck.weight", t.weight)?,
            inertia: [
                c.pos("truck.roll_inertia", t.roll_inertia, Quantity::Inertia)?,
                c.pos("truck.roll_inertia", t.roll_inertia, Quantity::Inertia)?,
                c.pos("truck.yaw_inertia", t.yaw_inertia, Quantity::Inertia)?,
            ],
            station: st,
            height: r0 + h_tp,
            dofs: vec![Dir::Y, Dir::Yaw],
            spin: false,
            couplings: vec![half(Dir::Z), half(Dir::Roll)],
        });
        trucks.push(i);
    }
    // carbody
    let n_trucks = def.trucks.len() as f64;
    let carbody = mb.add_body(BodyDef {
        name: "carbody".into(),
        mass: mass("carbody.weight", cb.weight)?,
        inertia: [
            c.pos("carbody.roll_inertia", cb.roll_inertia, Quantity::Inertia)?,
            c.pos("carbody.roll_inertia", cb.roll_inertia, Quantity::Inertia)?,
            c.pos("carbody.yaw_inertia", cb.yaw_inertia, Quantity::Inertia)?,
        ],
        station: 0.0,
        height: r0 + h_tp + h_ts + h_cs,
        dofs: vec![Dir::Y, Dir::Yaw, Dir::Roll],
        spin: false,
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
    let mut elements: Vec<ElementDef> = Vec::new();
    let mut sliders: Vec<SpringSliderDef> = Vec::new();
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
    for (ti, p) in def.trucks.iter().enumerate() {
        let tn = p.name.as_str();
        let st = c.v(
            &format!("trucks[{ti}].station"),
            p.station,
            Quantity::Length,
        )?;
        let sigma = if st >= 0.0 { 1.0 } else { -1.0 };
        let (wa, wb) = (ws_names[2 * ti].0.as_str(), ws_names[2 * ti + 1].0.as_str());
        for (wn, x) in [(wa, b), (wb, -b)] {
            for (side, s) in [("left", 1.0), ("right", -1.0)] {
                elements.push(ElementDef::SpringDamper(SpringDamperDef {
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
            elements.push(ElementDef::SpringDamper(SpringDamperDef {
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
            elements.push(ElementDef::LinearCombination(LinearCombinationDef {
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
            elements.push(ElementDef::LinearCombination(LinearCombinationDef {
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
            } => elements.push(ElementDef::CoulombFriction(CoulombDef {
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
                locate_kinks: opts.locate_friction_kinks,
                rate,
            })),
            SecondaryYawDef::SpringSlider {
                breakaway,
                stiffness,
                damping,
            } => {
                let (breakaway, stiffness, damping) =
                    slider_values(&c, breakaway, stiffness, damping)?;
                sliders.push(SpringSliderDef {
                    name: format!("{tn}.centre_plate"),
                    from: "carbody".into(),
                    to: tn.into(),
                    axis: Dir::Yaw,
                    breakaway,
                    stiffness,
                    damping,
                })
            }
            SecondaryYawDef::SpringDamper { stiffness, damping } => {
                elements.push(ElementDef::RotationalSpringDamper(RotationalDef {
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
    let perr = |error: ModelError| VehicleError::Model {
        path: path.to_path_buf(),
        error,
    };
    for e in &elements {
        let built = e.build(&mb).map_err(perr)?;
        mb.add_force(built);
    }
    for d in &sliders {
        let built = SpringSlider::new(d, &mb).map_err(perr)?;
        mb.add_constraint(Box::new(built));
    }
    // wheel/rail contacts
    let cd = &w.contact;
    let coeffs = |field: &str, d: &CoefficientsDef| -> Result<CreepCoefficients, VehicleError> {
        CreepCoefficients::new(
            c.nonneg(&format!("{field}.f11"), d.f11, Quantity::Force)?,
            c.nonneg(&format!("{field}.f12"), d.f12, Quantity::Moment)?,
            c.nonneg(&format!("{field}.f22"), d.f22, Quantity::Moment)?
                * c.v(&format!("{field}.f22"), 1.0, Quantity::Length)?,
            c.nonneg(&format!("{field}.f33"), d.f33, Quantity::Force)?,
        )
        .map_err(|e| invalid(field, e.to_string()))
    };
    let n_star = c.pos(
        "wheelset.contact.nominal_load",
        cd.nominal_load,
        Quantity::Force,
    )?;
    let tread = NominalPatch::new(
        coeffs("wheelset.contact.tread", &cd.tread)?,
        None,
        n_star,
        cd.load_scaling,
    )
    .map_err(|e| invalid("wheelset.contact.tread", e.to_string()))?;
    let flange = NominalPatch::new(
        coeffs("wheelset.contact.flange", &cd.flange)?,
        None,
        n_star,
        cd.load_scaling,
    )
    .map_err(|e| invalid("wheelset.contact.flange", e.to_string()))?;
    cd.creep_law
        .validate()
        .map_err(|e| invalid("wheelset.contact.creep_law", e.to_string()))?;
    // the patches are built from the creep coefficients alone (no contact ellipse): a law that
    // needs the ellipse (Polach with spin) would silently lose that part
    if cd.creep_law.needs_ellipse() {
        return Err(invalid(
            "wheelset.contact.creep_law",
            "this law needs the contact ellipse (Polach with spin), which the vehicle's \
             contact patches do not carry (they are given by creep coefficients); use \
             `spin: false` or another law"
                .into(),
        ));
    }
    for (f, v) in [
        ("wheelset.contact.mu_tread", cd.mu_tread),
        ("wheelset.contact.mu_flange", cd.mu_flange),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(f, format!("must be positive, got {v}")));
        }
    }
    let total_weight = g * (mb.bodies().iter().map(|b| b.mass).sum::<f64>());
    let params = WheelRailParams {
        geometry: geometry.clone(),
        creep: cd.creep_law,
        tread_patch: tread,
        flange_patch: flange,
        mu_tread: cd.mu_tread,
        mu_flange: cd.mu_flange,
        rail_stiffness: c.pos("rails.stiffness", def.rails.stiffness, Quantity::Stiffness)?,
        rail_damping: c.pos("rails.damping", def.rails.damping, Quantity::Damping)?,
        drive_torque: c.v("wheelset.drive_torque", w.drive_torque, Quantity::Moment)?,
        load_scale: total_weight / (2.0 * wheelsets.len() as f64),
        flange_hertz: match cd.flange_contact {
            FlangeContactDef::Rigid => None,
            FlangeContactDef::Hertz { load, approach } => {
                let n = c.pos(
                    "wheelset.contact.flange_contact.load",
                    load,
                    Quantity::Force,
                )?;
                let d = c.pos(
                    "wheelset.contact.flange_contact.approach",
                    approach,
                    Quantity::Length,
                )?;
                Some(n / d.powf(1.5))
            }
        },
        gauge: opts.gauge.clone(),
    };
    let mut contacts = Vec::new();
    for (k, &wi) in wheelsets.iter().enumerate() {
        // the element's own index among the constraints: the centre plates' sliders, when
        // there are any, come before the contacts
        contacts.push(mb.add_constraint(Box::new(WheelRailContact::new(
            format!("{}.contact", ws_names[k].0),
            wi,
            params.clone(),
        ))));
    }
    let model = mb.build().map_err(perr)?;
    let truck_of_wheelset = ws_names.iter().map(|(_, t)| *t).collect();
    Ok((
        model,
        VehicleParts {
            carbody,
            trucks,
            wheelsets,
            contacts,
            truck_of_wheelset,
            r0,
            flange_clearance: yfc,
            gravity: g,
            steepest_contact_angle: gamma_max,
            nadal_limit: gamma_max
                .map(|gm| crate::wheel_rail_contact::nadal_limit(gm, cd.mu_flange)),
        },
    ))
}

/// Initial ODE state: everything centred, wheelsets spinning at the pure-rolling rate for the
/// initial speed.
pub fn centred_state(model: &Model, parts: &VehicleParts, speed: f64) -> Vec<f64> {
    let mut x = vec![0.0; model.ode_len()];
    for &w in &parts.wheelsets {
        if let Some(i) = model.spin_index(w) {
            x[i] = speed / parts.r0;
        }
    }
    x
}
