//! `dycurv steady`: steady-state curving of a vehicle on constant-radius curves.
//!
//! The vehicle is the same model the time simulation uses ([`dycurv_rail::vehicle::build`]),
//! on a track that is one long constant-radius curve with constant cant, at constant speed.
//! Its equilibrium in the moving frame is solved by the core's
//! [`dycurv_multibody::equilibrium`] (Newton on the ODE form with velocities zero and the
//! wheelsets spinning at their rolling rates, contact modes found consistently), by
//! continuation from tangent track: curvature and bank angle are both scaled by the
//! continuation parameter `p` from 0 to 1 (so the cant deficiency, too, grows from zero in
//! proportion to `p`).
//!
//! **Centre plate.** `zero`: the centre-plate friction element stays in its viscous band,
//! whose torque `k_o w` vanishes at rest (the limit of the dynamic model). `breakaway`: each
//! truck's friction element is put into its saturated mode (through the element's own
//! transition, "reaches +breakaway" or "reaches -breakaway"), where it applies the constant
//! breakaway torque `T_o` of the vehicle file, and held there. **Sign rule:** on curve entry a
//! truck at station `l` (forward positive) yaws relative to the carbody by `kappa l` (the track
//! heading at the truck minus that at the carbody centre), so its relative yaw rate during
//! entry has the sign of `kappa l`; the torque on the truck opposes it: `-T_o sign(kappa l)`
//! (the leading truck is held back from yawing into the curve, the trailing one likewise).
//!
//! Quantities reported (as the dynamic summary's steady-state values): the leading outer
//! wheel's lateral force on the rail and L/V, contact work of the leading outer wheel, of the
//! front truck's wheels and of all wheels, and each wheelset's lateral excursion and angle of
//! attack towards the outer rail.

use super::input_err;
use crate::commands::{CentrePlateArg, SteadyArgs};
use crate::error::CliError;
use crate::output::{Column, Figure, Panel, RunDir};
use dycurv_multibody::equilibrium::{self, Equilibrium, EquilibriumOptions, Relaxation};
use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_multibody::{JacobianMode, MbsSystem, Path as _, SpeedProfile};
use dycurv_rail::topology::{VehicleFile, VehicleModel};
use dycurv_rail::track::{
    degree_chord_from_radius, radius_from_degree_chord, BankAxis, CurveRadius, Hand, Section,
    Superelevation, Track, TrackSpec,
};
use dycurv_rail::vehicle::{self, BuildOptions, VehicleParts};
use dycurv_solvers::{HybridOdeModel, Options, Solver, Tolerance};
use serde_json::json;
use std::path::Path;
use std::sync::Arc;

/// Length of the constant-radius curve the vehicle is built on (m).
const CURVE_LENGTH: f64 = 600.0;
/// Arc length of the carbody centre on it (m).
const STATION: f64 = 300.0;
/// Travel (m) of the time integration tried where the continuation stalls (see
/// [`dycurv_multibody::equilibrium::relax_with_events`]): the leading wheelset, about 10 m
/// ahead of the carbody's [`STATION`], stays on the [`CURVE_LENGTH`] curve.
const RELAX_TRAVEL: f64 = 250.0;
/// Longest such integration (s).
const RELAX_MAX_TIME: f64 = 20.0;
/// Width `T_o / k_o` (rad/s) of the viscous band given to a stick-slip centre plate for the
/// steady analysis, which only uses the band's two limits (zero torque at rest, `T_o`): the
/// report's band (7500 ft-lb over 1e7 ft-lb-s/rad).
const SLIDER_STEADY_BAND_WIDTH: f64 = 7.5e-4;

/// One steady-state case.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyCase {
    /// Curve radius (m, > 0).
    pub radius: f64,
    /// Hand of the curve.
    pub hand: Hand,
    /// Vehicle speed (m/s, > 0).
    pub speed: f64,
    /// Bank angle towards the inside of the curve (rad).
    pub superelevation: f64,
    /// Axis of the bank.
    pub bank_axis: BankAxis,
    /// Centre-plate torque assumption.
    pub centre_plate: CentrePlateArg,
    /// Changes to the vehicle definition (`--set`), in the model file's units.
    pub overrides: Vec<super::overrides::Override>,
}

/// Per-wheelset steady values (SI, towards the outer rail positive).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelsetSteady {
    /// Name (`ws1` front).
    pub name: String,
    /// Lateral excursion towards the outer rail (m).
    pub lateral_excursion: f64,
    /// Angle of attack (rad), positive: leading end towards the outer rail.
    pub angle_of_attack: f64,
    /// Contact mode label of its contact element.
    pub contact_mode: String,
}

/// A solved steady state (SI values).
#[derive(Debug, Clone)]
pub struct SteadySolution {
    /// The case.
    pub case: SteadyCase,
    /// The vehicle definition.
    pub vehicle: VehicleFile,
    /// Indices of its parts.
    pub parts: VehicleParts,
    /// The solver's result.
    pub equilibrium: Equilibrium,
    /// ODE-form state names.
    pub state_names: Vec<String>,
    /// Output channel names.
    pub channel_names: Vec<String>,
    /// Output channel values at the solution.
    pub channels: Vec<f64>,
    /// `+1` when the outer rail is the left one (+y), `-1` otherwise.
    pub outer_sign: f64,
    /// Leading outer wheel's lateral force on the rail (N, outward positive).
    pub flanging_force: f64,
    /// Its L/V.
    pub flanging_l_over_v: f64,
    /// Contact work of the leading outer wheel (J/m).
    pub work_leading_outer: f64,
    /// Contact work of the front truck's wheels (J/m).
    pub work_front_truck: f64,
    /// Contact work of all wheels (J/m).
    pub work_vehicle: f64,
    /// Wheelsets, front to rear.
    pub wheelsets: Vec<WheelsetSteady>,
    /// Centre-plate torques `(truck, friction value T)` (N m; torque on the truck is `-T`).
    pub centre_plate_torques: Vec<(String, f64)>,
    /// Breakaway torque of the vehicle file, if it has centre-plate friction (N m).
    pub breakaway_torque: Option<f64>,
    /// Guards fired to put the friction elements into their saturated modes.
    pub breakaway_guards: Vec<String>,
    /// Whether the vehicle's centre plate is a stick-slip one (`yaw: SpringSlider`), replaced
    /// for the analysis by the banded friction law with the same breakaway torque.
    pub slider_replaced: bool,
    /// Cant deficiency `V^2 / (g R) - phi` (rad, small-angle form).
    pub cant_deficiency: f64,
}

impl SteadySolution {
    /// Output channel value by name.
    pub fn channel(&self, name: &str) -> Option<f64> {
        self.channel_names
            .iter()
            .position(|c| c == name)
            .map(|i| self.channels[i])
    }
    /// State value by name.
    pub fn state(&self, name: &str) -> Option<f64> {
        self.state_names
            .iter()
            .position(|c| c == name)
            .map(|i| self.equilibrium.x[i])
    }
}

fn track_for(case: &SteadyCase, p: f64) -> Result<Track, String> {
    let sections = if p == 0.0 {
        vec![Section::Tangent {
            length: CURVE_LENGTH,
        }]
    } else {
        vec![Section::Curve {
            length: CURVE_LENGTH,
            radius: CurveRadius::Radius(case.radius / p),
            hand: case.hand,
            superelevation: Superelevation::Angle(p * case.superelevation),
        }]
    };
    Track::new(TrackSpec {
        sections,
        bank_axis: case.bank_axis,
        alignment: None,
        cross_level: None,
        gauge: None,
    })
    .map_err(|e| e.to_string())
}

/// The car of `def` on `track` at constant `speed`, its carbody at [`STATION`], friction
/// kinks located, with a dense Jacobian.
fn build_car(
    vm: &VehicleModel,
    geometries: &Geometries,
    vehicle_path: &Path,
    track: Arc<Track>,
    speed: f64,
) -> Result<(MbsSystem, VehicleParts), vehicle::VehicleError> {
    let (model, parts) = vehicle::build_model(
        vm,
        geometries,
        vehicle_path,
        track,
        SpeedProfile::Constant(speed),
        STATION,
        &BuildOptions {
            locate_friction_kinks: true,
            gauge: None,
        },
    )?;
    Ok((MbsSystem::new(model, JacobianMode::Dense), parts))
}

/// Largest bank angle (rad, in magnitude) a steady case may have: the range of the steady
/// solver (28.6 degrees), far beyond any railway's cant (about 10 degrees at most).
pub const MAX_SUPERELEVATION: f64 = 0.5;

/// Checks a case's radius, speed and bank angle (SI): radius and speed positive and finite,
/// `|superelevation| <` [`MAX_SUPERELEVATION`]. The messages give SI values (m, m/s,
/// degrees); `dycurv steady` checks its arguments in the units typed before this.
pub fn check_case(case: &SteadyCase) -> Result<(), CliError> {
    if !(case.radius.is_finite() && case.radius > 0.0) {
        return Err(CliError::Usage(format!(
            "radius {} m must be positive",
            case.radius
        )));
    }
    if !(case.speed.is_finite() && case.speed > 0.0) {
        return Err(CliError::Usage(format!(
            "speed {} m/s must be positive",
            case.speed
        )));
    }
    if !(case.superelevation.is_finite() && case.superelevation.abs() < MAX_SUPERELEVATION) {
        return Err(CliError::Usage(format!(
            "superelevation {:.3} deg is out of range (|superelevation| < {:.1} deg)",
            case.superelevation.to_degrees(),
            MAX_SUPERELEVATION.to_degrees()
        )));
    }
    Ok(())
}

/// `--centre-plate breakaway` needs friction elements (Coulomb friction or stick-slip
/// sliders, the report's centre plates) in the expanded vehicle `vm` of `vehicle_path`.
fn check_centre_plate(
    vm: &VehicleModel,
    vehicle_path: &Path,
    centre_plate: CentrePlateArg,
) -> Result<(), CliError> {
    if centre_plate == CentrePlateArg::Breakaway && !vm.has_friction() {
        return Err(CliError::Usage(format!(
            "--centre-plate breakaway: {} has no centre-plate friction (no CoulombFriction              or SpringSlider element; for the report's car, truck.secondary.yaw is neither              Friction nor SpringSlider)",
            vehicle_path.display()
        )));
    }
    Ok(())
}

/// The contact geometry of each wheelset type, prepared.
type Geometries =
    std::collections::BTreeMap<String, Arc<dyn dycurv_rail::wheel_rail_contact::WheelsetGeometry>>;

/// Solve the steady state of the vehicle in `vehicle_path` for one case.
pub fn solve_case(vehicle_path: &Path, case: &SteadyCase) -> Result<SteadySolution, CliError> {
    check_case(case)?;
    let def = super::overrides::load_vehicle(vehicle_path, &case.overrides)?;
    def.check_secondary_yaw(vehicle_path).map_err(input_err)?;
    let geometries = def.geometries(vehicle_path).map_err(input_err)?;
    let mut vm = def.expand(vehicle_path, &geometries).map_err(input_err)?;
    check_centre_plate(&vm, vehicle_path, case.centre_plate)?;
    // A stick-slip centre plate has no unique state at rest (any torque below breakaway can
    // be held, depending on the history): the steady analysis takes its two limits, as for
    // the banded friction law, which it is replaced by here (zero torque at rest, or T_o).
    let slider_replaced = vm.sliders_as_banded_friction(SLIDER_STEADY_BAND_WIDTH);
    // the car on `track`
    let build_on = |track: Arc<Track>| build_car(&vm, &geometries, vehicle_path, track, case.speed);
    // ... and on the case's curve scaled by the continuation parameter `p`
    let build = |p: f64| -> Result<(MbsSystem, VehicleParts), String> {
        build_on(Arc::new(track_for(case, p)?)).map_err(|e| e.to_string())
    };
    // the first build (tangent): a vehicle that cannot be built is bad input
    let (sys0, parts) =
        build_on(Arc::new(track_for(case, 0.0).map_err(CliError::Internal)?)).map_err(input_err)?;
    let x0 = vehicle::centred_state(sys0.model(), &parts, case.speed);
    // the yaw friction elements (the centre plates), with the station of the body each acts
    // on (its truck)
    let plates: Vec<(String, f64)> = vm
        .model
        .elements
        .iter()
        .filter_map(|e| match e {
            dycurv_multibody::model_def::ElementSpec::Force(
                dycurv_multibody::elements::ElementDef::CoulombFriction(d),
            ) if d.axis == dycurv_multibody::Dir::Yaw => sys0
                .model()
                .body_index(&d.to)
                .map(|b| (d.name.clone(), sys0.model().bodies()[b].def.station)),
            _ => None,
        })
        .collect();
    drop(sys0);
    let kappa = track_for(case, 1.0)
        .map_err(CliError::Internal)?
        .curvature(STATION);
    let breakaway_torque = vm.yaw_breakaway();
    // where Newton's method and the pseudo-transient both fail (a wheel grazing its flange),
    // the run's own dynamics with located mode changes, for as long as the bodies stay on
    // the curve built for the solve (the carbody starts RELAX_TRAVEL short of its end)
    let mut eo = EquilibriumOptions {
        relaxation: Some(Relaxation {
            duration: (RELAX_TRAVEL / case.speed).min(RELAX_MAX_TIME),
            integrator: relax_by_cvode,
        }),
        ..EquilibriumOptions::default()
    };
    let mut breakaway_guards = Vec::new();
    if case.centre_plate == CentrePlateArg::Breakaway {
        for (name, st) in &plates {
            let which = usize::from(kappa * st <= 0.0);
            eo.initial_transitions.push(equilibrium::GuardRef {
                element: name.clone(),
                guard: dycurv_multibody::elements::REACHES_BREAKAWAY[which].to_string(),
            });
        }
        breakaway_guards = eo
            .initial_transitions
            .iter()
            .map(ToString::to_string)
            .collect();
    }
    let (mut sys, eq) = equilibrium::solve_continuation(
        |p| build(p).map(|(s, _)| s),
        0.0,
        &x0,
        &eo,
    )
    .map_err(|e| {
        // the case's lateral acceleration ratio V^2/(g R) shows at a glance a case
        // beyond any equilibrium (a rail vehicle overturns where its unbalance reaches
        // half its contact base over its centre-of-gravity height, of order 0.5)
        let mut context = format!(
            "steady state of {} (R = {:.2} m, V = {:.3} m/s, bank {:.3} deg; \
                     V^2/(g R) = {:.3})",
            vehicle_path.display(),
            case.radius,
            case.speed,
            case.superelevation.to_degrees(),
            case.speed * case.speed / (parts.gravity * case.radius)
        );
        // a wheel lifting off on the way: say where, in the case's own terms (the
        // continuation scales curvature and bank together, so the cant deficiency
        // grows in proportion to its parameter)
        if let equilibrium::EquilibriumError::Stalled { parameter, .. } = &e {
            if e.limit().map(|l| l.code) == Some(dycurv_rail::wheel_rail_contact::LIFT_OFF_LIMIT) {
                let g = parts.gravity;
                let phi_d = case.speed * case.speed / (g * case.radius) - case.superelevation;
                context.push_str(&format!(
                    ": a wheel lifts off at a cant deficiency of about {:.2} deg \
                             ({:.1} % of the way from the tangent to this case): beyond it \
                             the wheel leaves its rail, the onset of overturning",
                    (parameter * phi_d).to_degrees(),
                    100.0 * parameter
                ));
            }
        }
        CliError::Solver {
            context,
            source: Box::new(e),
        }
    })?;
    // outputs at the solution
    let n = sys.model().ode_len();
    let mut dx = vec![0.0; n];
    let mut alg = vec![0.0; sys.model().n_alg()];
    let mut out = vec![0.0; sys.model().n_outputs()];
    sys.eval_full(0.0, &eq.x, &mut dx, &mut alg, &mut out)
        .map_err(|e| CliError::Internal(format!("outputs at the steady state: {e}")))?;
    let state_names = sys.model().state_names()[..n].to_vec();
    let channel_names: Vec<String> = sys
        .model()
        .output_channels()
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let outer_sign = if kappa > 0.0 { -1.0 } else { 1.0 };
    let outer = if outer_sign > 0.0 { "left" } else { "right" };
    let get = |name: &str| -> Result<f64, CliError> {
        channel_names
            .iter()
            .position(|c| c == name)
            .map(|i| out[i])
            .ok_or_else(|| CliError::Internal(format!("missing output channel {name}")))
    };
    let lead = &parts.wheelset_names[0];
    let flanging_force = get(&format!("{lead}.contact.{outer}.lateral_force"))?;
    let flanging_l_over_v = get(&format!("{lead}.contact.{outer}.l_over_v"))?;
    let work_leading_outer = get(&format!("{lead}.contact.{outer}.work"))?;
    let mut work_front_truck = 0.0;
    let mut work_vehicle = 0.0;
    let mut wheelsets = Vec::new();
    for (k, &b) in parts.wheelsets.iter().enumerate() {
        let name = parts.wheelset_names[k].clone();
        for side in ["left", "right"] {
            let w = get(&format!("{name}.contact.{side}.work"))?;
            work_vehicle += w;
            // a vehicle without bogies: its wheelsets form one group, as in the run summary
            if parts.truck_of_wheelset[k] == Some(0) || parts.trucks.is_empty() {
                work_front_truck += w;
            }
        }
        let m = sys.model();
        let iy = m.q_index(b, dycurv_multibody::Dir::Y);
        let ip = m.q_index(b, dycurv_multibody::Dir::Yaw);
        let (Some(iy), Some(ip)) = (iy, ip) else {
            return Err(CliError::Internal(format!(
                "{name} has no lateral/yaw state"
            )));
        };
        let ci = parts.contacts[k];
        let contact_mode = m.constraint(ci).mode_name(m.constraint_mode(ci));
        wheelsets.push(WheelsetSteady {
            name,
            lateral_excursion: outer_sign * eq.x[iy],
            angle_of_attack: outer_sign * eq.x[ip],
            contact_mode,
        });
    }
    let centre_plate_torques = parts
        .truck_names
        .iter()
        .filter_map(|truck| {
            let name = format!("{truck}.centre_plate.friction");
            channel_names
                .iter()
                .position(|c| *c == name)
                .map(|i| (truck.clone(), out[i]))
        })
        .collect();
    let g = parts.gravity;
    let cant_deficiency = case.speed * case.speed / (g * case.radius) - case.superelevation;
    Ok(SteadySolution {
        case: case.clone(),
        vehicle: def,
        parts,
        equilibrium: eq,
        state_names,
        channel_names,
        channels: out,
        outer_sign,
        flanging_force,
        flanging_l_over_v,
        work_leading_outer,
        work_front_truck,
        work_vehicle,
        wheelsets,
        centre_plate_torques,
        slider_replaced,
        breakaway_torque,
        breakaway_guards,
        cant_deficiency,
    })
}

/// The dynamic-run summary keys for the settled quantities, plus the steady solver's data, in
/// `units`.
pub fn summary_json(s: &SteadySolution, units: UnitSystem, model: &str) -> serde_json::Value {
    let f = |v: f64, q: Quantity| units.from_si(v, q);
    let ss = |v: f64| json!({ "steady_state": v });
    let deg = degree_chord_from_radius(s.case.radius).ok();
    let e = &s.equilibrium;
    let nadal_limit = s.parts.nadal_limit[if s.outer_sign > 0.0 { 0 } else { 1 }];
    let nadal_ratio = if nadal_limit > 0.0 {
        s.flanging_l_over_v / nadal_limit
    } else {
        0.0
    };
    json!({
        "units": units.name(),
        "unit_labels": {
            "force": units.label(Quantity::Force),
            "work_per_distance": units.label(Quantity::WorkPerDistance),
            "lateral_excursion": units.label(Quantity::SmallLength),
            "angle": units.label(Quantity::Angle),
            "distance": units.label(Quantity::Length),
            "speed": units.label(Quantity::VehicleSpeed),
            "moment": units.label(Quantity::Moment),
        },
        "model": model,
        "scenario": format!(
            "steady state: R = {:.2} {}, V = {:.2} {}, superelevation {:.3} deg",
            f(s.case.radius, Quantity::Length),
            units.label(Quantity::Length),
            f(s.case.speed, Quantity::VehicleSpeed),
            units.label(Quantity::VehicleSpeed),
            s.case.superelevation.to_degrees()
        ),
        "case": {
            "radius": f(s.case.radius, Quantity::Length),
            "degree_of_curve_chord": deg,
            "speed": f(s.case.speed, Quantity::VehicleSpeed),
            "superelevation_deg": s.case.superelevation.to_degrees(),
            "cant_deficiency_deg": s.cant_deficiency.to_degrees(),
            "hand": format!("{:?}", s.case.hand),
            "bank_axis": format!("{:?}", s.case.bank_axis),
        },
        "centre_plate": {
            "option": match s.case.centre_plate {
                CentrePlateArg::Zero => "zero",
                CentrePlateArg::Breakaway => "breakaway",
            },
            "description": match s.case.centre_plate {
                CentrePlateArg::Zero => "zero torque at rest (viscous band of the friction element, no relative yaw rate)".to_string(),
                CentrePlateArg::Breakaway => "breakaway torque T_o acting on each truck, opposing the yaw relative to the carbody developed on curve entry: torque on the truck -T_o sign(kappa l), l its station".to_string(),
            },
            "model": if s.slider_replaced {
                "the vehicle's stick-slip plate (SpringSlider), taken at this limit: at rest it can hold any torque below T_o, depending on its history"
            } else {
                "the vehicle's centre-plate law"
            },
            "breakaway_torque": s.breakaway_torque.map(|t| f(t, Quantity::Moment)),
            "guards_fired": s.breakaway_guards,
            "friction_value": s.centre_plate_torques.iter().map(|(n, t)| json!({"truck": n, "friction": f(*t, Quantity::Moment)})).collect::<Vec<_>>(),
        },
        "flanging_wheel": {
            "lateral_force": ss(f(s.flanging_force, Quantity::Force)),
            "l_over_v": ss(s.flanging_l_over_v),
            // its L/V against Nadal's limit at the pair's steepest contact angle (as the
            // dynamic run's maxima)
            "nadal_limit": nadal_limit,
            "nadal_ratio": nadal_ratio,
        },
        "contact_work": {
            "leading_outer_wheel": ss(f(s.work_leading_outer, Quantity::WorkPerDistance)),
            "front_truck": ss(f(s.work_front_truck, Quantity::WorkPerDistance)),
            "vehicle": ss(f(s.work_vehicle, Quantity::WorkPerDistance)),
        },
        "wheelsets": s.wheelsets.iter().map(|w| json!({
            "name": w.name,
            "lateral_excursion_ss": f(w.lateral_excursion, Quantity::SmallLength),
            "angle_of_attack_ss": f(w.angle_of_attack, Quantity::Angle),
            "angle_of_attack_ss_deg": w.angle_of_attack.to_degrees(),
            "contact_mode": w.contact_mode,
        })).collect::<Vec<_>>(),
        "events": [],
        "steady_state": {
            "criterion": "equilibrium of the ODE form in the moving frame (velocities zero, wheelsets at their rolling spin rates), contact modes consistent with every guard",
            "settled": true,
        },
        "solver": {
            "name": "newton-equilibrium (continuation in curvature and cant from tangent track)",
            "completed": true,
            "iterations": e.iterations,
            "total_iterations": e.total_iterations,
            "residual_norm": e.residual_norm,
            "continuation_steps": e.continuation_steps,
            "pseudo_transient_steps": e.pseudo_transient_steps,
            "relaxation_steps": e.relaxation_steps,
            "rhs_evals": e.evaluations,
            "contact_modes": e.mode_label,
            "mode_transitions": e.transitions.iter().map(|(p, g)| json!({"parameter": p, "guards": g})).collect::<Vec<_>>(),
            "comoving_states": e.comoving.iter().map(|(a, b)| json!({"state": a, "follows": b})).collect::<Vec<_>>(),
        },
    })
}

/// How a line of a steady sweep runs.
#[derive(Debug, Clone, Copy)]
enum Running {
    /// At this speed (m/s) on every curve.
    Speed(f64),
    /// At this cant deficiency (rad) on every curve.
    CantDeficiency(f64),
}

/// Entry point of `dycurv steady`.
pub fn steady_main(args: &SteadyArgs) -> Result<(), CliError> {
    let def = VehicleFile::load(&args.model).map_err(input_err)?;
    // the --set paths and numbers are checked before anything runs
    super::overrides::vehicle_only(&args.set)?;
    let def = super::overrides::apply(&def, &args.set, &args.model)?;
    for w in super::vehicle_warnings(&def, &args.model) {
        super::warn_once(&w);
    }
    let units = args.units.map(UnitSystem::from).unwrap_or(def.units());
    let mut radii = Vec::new();
    for m in &crate::commands::shared_unit(&args.radius, "radius")? {
        let r = m.to_si(Quantity::Length, units, "radius")?;
        if r <= 0.0 {
            return Err(CliError::Usage(format!("--radius {m}: must be positive")));
        }
        radii.push(r);
    }
    for m in &args.degree {
        if m.unit.is_some() && m.unit.as_deref() != Some("deg") {
            return Err(CliError::Usage(format!(
                "--degree {m}: a degree of curve is in degrees (no unit or `deg`)"
            )));
        }
        let r = radius_from_degree_chord(m.value)
            .map_err(|e| CliError::Usage(format!("--degree {m}: {e}")))?;
        radii.push(r);
    }
    // how each line of the sweep runs: at a speed, or at a cant deficiency (the speed then
    // follows from each case's radius and superelevation)
    let mut running = Vec::new();
    for m in &crate::commands::shared_unit(&args.speed, "speed")? {
        let v = m.to_si(Quantity::VehicleSpeed, units, "speed")?;
        if v <= 0.0 {
            return Err(CliError::Usage(format!("--speed {m}: must be positive")));
        }
        super::check_speed(v, &format!("--speed {m}"))?;
        running.push(Running::Speed(v));
    }
    for m in &crate::commands::shared_unit(&args.cant_deficiency, "cant-deficiency")? {
        let d = m.to_si(Quantity::AngleDeg, units, "cant-deficiency")?;
        running.push(Running::CantDeficiency(d));
    }
    let mut banks = Vec::new();
    for m in &crate::commands::shared_unit(&args.superelevation, "superelevation")? {
        let e = m.to_si(Quantity::AngleDeg, units, "superelevation")?;
        if e.abs() >= MAX_SUPERELEVATION {
            // the limit in the unit typed (degrees unless the value was given in rad)
            let limit = match m.unit.as_deref() {
                Some(u) if u.eq_ignore_ascii_case("rad") => format!("{MAX_SUPERELEVATION} rad"),
                _ => format!("{:.1} deg", MAX_SUPERELEVATION.to_degrees()),
            };
            return Err(CliError::Usage(format!(
                "--superelevation {m}: out of range; a bank angle must be below {limit} in \
                 magnitude (railway cant is at most about 10 deg)"
            )));
        }
        banks.push(e);
    }
    def.check_secondary_yaw(&args.model).map_err(input_err)?;
    let geometries = def.geometries(&args.model).map_err(input_err)?;
    let vm = def.expand(&args.model, &geometries).map_err(input_err)?;
    check_centre_plate(&vm, &args.model, args.centre_plate)?;
    let g = vm.gravity;
    crate::limits::check(
        crate::limits::MAX_CASES,
        radii.len() as f64 * running.len() as f64 * banks.len() as f64,
        "--radius/--degree, --speed/--cant-deficiency, --superelevation",
        "every combination of the listed values is a case",
    )?;
    let mut cases = Vec::new();
    // (running, superelevation) line of each case, for the plot
    let mut lines = Vec::new();
    for &r in &radii {
        for (k, run) in running.iter().enumerate() {
            for (j, &e) in banks.iter().enumerate() {
                let speed = match *run {
                    Running::Speed(v) => v,
                    Running::CantDeficiency(d) => {
                        let c = g * r * (d + e);
                        if c <= 0.0 {
                            return Err(CliError::Usage(format!(
                                "--cant-deficiency {}: with superelevation {:.3} deg no \
                                 speed gives it (phi_d = V^2/(g R) - phi_se >= -phi_se)",
                                args.cant_deficiency[k - args.speed.len()],
                                e.to_degrees()
                            )));
                        }
                        let v = c.sqrt();
                        let typed = &args.cant_deficiency[k - args.speed.len()];
                        super::check_speed(
                            v,
                            &format!(
                                "--cant-deficiency {typed} (on radius {r:.1} m, superelevation \
                            {:.3} deg, the speed {v:e} m/s)",
                                e.to_degrees()
                            ),
                        )?;
                        v
                    }
                };
                cases.push(SteadyCase {
                    radius: r,
                    hand: Hand::Right,
                    speed,
                    superelevation: e,
                    bank_axis: BankAxis::CentreLine,
                    centre_plate: args.centre_plate,
                    overrides: args.set.clone(),
                });
                lines.push((k, j));
            }
        }
    }
    // the values that only the build checks are checked before any output folder exists
    // (every case's bank angle passed its bound above, in the unit typed): the vehicle (as
    // the file has it) is built once, on the first case's tangent
    if let Some(first) = cases.first() {
        let tangent = Arc::new(track_for(first, 0.0).map_err(CliError::Internal)?);
        let mut vm = vm.clone();
        vm.sliders_as_banded_friction(SLIDER_STEADY_BAND_WIDTH);
        build_car(&vm, &geometries, &args.model, tangent, first.speed).map_err(input_err)?;
    }
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let formats = args.format.formats()?;
    let mut dir = RunDir::create(&args.out, command)?;
    dir.set_formats(formats);
    dir.set_metadata("model", args.model.display().to_string());
    super::overrides::record(&mut dir, &args.set);
    dir.set_metadata("units", units.name());
    dir.set_metadata("centre_plate", dir_cp(args.centre_plate));
    let sweep = Sweep {
        cases,
        lines,
        running,
        banks,
        gravity: g,
    };
    let mut failed = Vec::new();
    let result = steady_into(&mut dir, args, vm.has_sliders(), units, &sweep).map(|f| failed = f);
    let p = crate::commands::close_dir(dir, result)?;
    println!("\nresults in {}", p.display());
    if let Some(first) = failed.first() {
        return Err(CliError::Solver {
            context: format!(
                "{} of {} steady-state cases failed (their rows say why); first",
                failed.len(),
                sweep.cases.len()
            ),
            source: first.clone().into(),
        });
    }
    Ok(())
}

/// The cases of a steady sweep, checked, with how they were formed.
struct Sweep {
    /// Every combination of radius, running (speed or cant deficiency) and superelevation.
    cases: Vec<SteadyCase>,
    /// Per case: its (running, superelevation) line, for the plot.
    lines: Vec<(usize, usize)>,
    /// The running lines.
    running: Vec<Running>,
    /// The superelevations (rad).
    banks: Vec<f64>,
    /// Gravity (m/s^2) of the vehicle file.
    gravity: f64,
}

/// Cant deficiency `V^2 / (g R) - phi` (rad, small-angle form) of `case`.
fn cant_deficiency_of(case: &SteadyCase, gravity: f64) -> f64 {
    case.speed * case.speed / (gravity * case.radius) - case.superelevation
}

/// One line of the text of a failed case: its error, on one line (for a CSV cell).
fn one_line(e: &CliError) -> String {
    e.to_string().replace(['\r', '\n'], " ")
}

/// Solves every case of `sweep` and writes `summary.json`, `steady.csv` and the sweep plot
/// into `dir` (every case has its row: a failed one says why). Returns the failed cases'
/// errors (the caller finishes the folder and exits 3 if there are any); a usage or input
/// error, or a failed write, is returned as the error.
fn steady_into(
    dir: &mut RunDir,
    args: &SteadyArgs,
    slider_plate: bool,
    units: UnitSystem,
    sweep: &Sweep,
) -> Result<Vec<String>, CliError> {
    let cases = &sweep.cases;
    let model = args.model.display().to_string();
    let mut results: Vec<Result<SteadySolution, CliError>> = Vec::new();
    for c in cases {
        eprintln!(
            "solving R = {:.1} {}, V = {:.2} {}, superelevation {:.3} deg",
            units.from_si(c.radius, Quantity::Length),
            units.label(Quantity::Length),
            units.from_si(c.speed, Quantity::VehicleSpeed),
            units.label(Quantity::VehicleSpeed),
            c.superelevation.to_degrees()
        );
        results.push(solve_case(&args.model, c));
    }
    // usage and input errors (checked before the folder was opened, so not expected here)
    // are the same for every case: report the first, as it was reported (exit 2)
    let bad_input = results
        .iter()
        .position(|r| matches!(r, Err(CliError::Usage(_) | CliError::Input(_))));
    if let Some(Err(e)) = bad_input.map(|i| results.swap_remove(i)) {
        return Err(e);
    }
    let failed: Vec<String> = results
        .iter()
        .filter_map(|r| r.as_ref().err().map(one_line))
        .collect();
    dir.set_metadata("cases", cases.len());
    dir.set_metadata("failed_cases", failed.len());
    // the degree of curve (chord definition) of each case: none below a 50 ft radius, where
    // no 100 ft chord fits
    let degrees: Vec<Option<f64>> = cases
        .iter()
        .map(|c| degree_chord_from_radius(c.radius).ok())
        .collect();
    let jsons: Vec<serde_json::Value> = results
        .iter()
        .zip(cases)
        .map(|(r, c)| match r {
            Ok(s) => {
                let mut j = summary_json(s, units, &model);
                if let Some(o) = j.as_object_mut() {
                    o.insert("status".into(), json!("ok"));
                }
                j
            }
            Err(e) => json!({
                "status": "failed",
                "case": {
                    "radius": units.from_si(c.radius, Quantity::Length),
                    "degree_of_curve_chord": degree_chord_from_radius(c.radius).ok(),
                    "speed": units.from_si(c.speed, Quantity::VehicleSpeed),
                    "superelevation_deg": c.superelevation.to_degrees(),
                    "cant_deficiency_deg": cant_deficiency_of(c, sweep.gravity).to_degrees(),
                },
                "solver": {"completed": false, "error": e.to_string()},
            }),
        })
        .collect();
    if jsons.len() == 1 {
        dir.write_json("summary.json", "steady-state curving summary", &jsons[0])?;
    } else {
        let doc = json!({
            "units": units.name(),
            "model": model,
            "centre_plate": dir_cp(args.centre_plate),
            "cases": jsons,
        });
        dir.write_json(
            "summary.json",
            "steady-state curving summaries, one per case (status ok, or failed with the error)",
            &doc,
        )?;
    }
    // sweep table: every case has a row; a failed case has status `failed`, its result
    // columns empty and the reason in the last column
    let fu = units.unit(Quantity::Force);
    let wu = units.unit(Quantity::WorkPerDistance);
    let lu = units.unit(Quantity::Length);
    let vu = units.unit(Quantity::VehicleSpeed);
    let case_columns = [
        Column::new("degree_of_curve", "deg"),
        Column::scaled("radius", lu.label, lu.factor_to_si),
        Column::scaled("speed", vu.label, vu.factor_to_si),
        Column::new("superelevation", "deg"),
        Column::new("cant_deficiency", "deg"),
    ];
    let result_columns = [
        Column::scaled("flanging_force", fu.label, fu.factor_to_si),
        Column::new("flanging_l_over_v", "1"),
        Column::scaled("work_leading_outer_wheel", wu.label, wu.factor_to_si),
        Column::scaled("work_front_truck", wu.label, wu.factor_to_si),
        Column::scaled("work_vehicle", wu.label, wu.factor_to_si),
        Column::new("newton_iterations", "1"),
        Column::new("residual_norm", "1"),
    ];
    let cell = |v: Option<f64>, c: &Column| -> Result<String, CliError> {
        match v {
            None => Ok(String::new()),
            Some(v) if v.is_finite() => Ok(crate::output::format_number(v / c.si_per_unit)),
            Some(v) => Err(CliError::Internal(format!(
                "steady.csv: column {} is {v}",
                c.name
            ))),
        }
    };
    let mut table: Vec<Vec<String>> = Vec::with_capacity(cases.len() + 1);
    table.push(
        case_columns
            .iter()
            .map(Column::header)
            .chain(std::iter::once("status".to_string()))
            .chain(result_columns.iter().map(Column::header))
            .chain(std::iter::once("reason".to_string()))
            .collect(),
    );
    for ((r, c), d) in results.iter().zip(cases).zip(&degrees) {
        let cd = match r {
            Ok(s) => s.cant_deficiency,
            Err(_) => cant_deficiency_of(c, sweep.gravity),
        };
        let inputs = [
            *d,
            Some(c.radius),
            Some(c.speed),
            Some(c.superelevation.to_degrees()),
            Some(cd.to_degrees()),
        ];
        let outputs: [Option<f64>; 7] = match r {
            Ok(s) => [
                Some(s.flanging_force),
                Some(s.flanging_l_over_v),
                Some(s.work_leading_outer),
                Some(s.work_front_truck),
                Some(s.work_vehicle),
                Some(s.equilibrium.total_iterations as f64),
                Some(s.equilibrium.residual_norm),
            ],
            Err(_) => [None; 7],
        };
        let mut row = Vec::with_capacity(table[0].len());
        for (v, col) in inputs.iter().zip(&case_columns) {
            row.push(cell(*v, col)?);
        }
        row.push(if r.is_ok() { "ok" } else { "failed" }.to_string());
        for (v, col) in outputs.iter().zip(&result_columns) {
            row.push(cell(*v, col)?);
        }
        row.push(r.as_ref().err().map(one_line).unwrap_or_default());
        table.push(row);
    }
    println!(
        "centre plate: {}{}",
        match args.centre_plate {
            CentrePlateArg::Zero => "zero torque",
            CentrePlateArg::Breakaway => "breakaway torque T_o acting",
        },
        if slider_plate {
            " (the model's stick-slip plate taken at this limit)"
        } else {
            ""
        }
    );
    println!(
        "{:>7} {:>9} {:>8} {:>7} {:>7} {:>10} {:>6} {:>9} {:>9} {:>9} {:>5}  modes",
        "D[deg]",
        format!("R[{}]", lu.label),
        format!("V[{}]", vu.label),
        "E[deg]",
        "CD[deg]",
        format!("F[{}]", fu.label),
        "L/V",
        "W_lo",
        "W_truck",
        "W_veh",
        "iter"
    );
    for ((r, c), d) in results.iter().zip(cases).zip(&degrees) {
        // no degree of curve below a 50 ft radius: printed as `-`
        let d = d.map_or_else(|| "-".to_string(), |d| format!("{d:.2}"));
        let cd = match r {
            Ok(s) => s.cant_deficiency,
            Err(_) => cant_deficiency_of(c, sweep.gravity),
        };
        // rounding leaves a balance case at about -1e-15 deg: print it as 0.000
        let cd = Some(cd.to_degrees())
            .filter(|v| v.abs() >= 5e-4)
            .unwrap_or(0.0);
        match r {
            Ok(s) => {
                let e = &s.equilibrium;
                let modes: Vec<String> = s
                    .wheelsets
                    .iter()
                    .map(|w| format!("{}:{}", w.name, w.contact_mode))
                    .collect();
                println!(
                    "{:>7} {:>9.1} {:>8.2} {:>7.3} {:>7.3} {:>10.1} {:>6.3} {:>9.2} {:>9.2} {:>9.2} {:>5}  {}",
                    d,
                    units.from_si(c.radius, Quantity::Length),
                    units.from_si(c.speed, Quantity::VehicleSpeed),
                    c.superelevation.to_degrees(),
                    cd,
                    units.from_si(s.flanging_force, Quantity::Force),
                    s.flanging_l_over_v,
                    units.from_si(s.work_leading_outer, Quantity::WorkPerDistance),
                    units.from_si(s.work_front_truck, Quantity::WorkPerDistance),
                    units.from_si(s.work_vehicle, Quantity::WorkPerDistance),
                    e.total_iterations,
                    modes.join(" ")
                );
            }
            Err(e) => println!(
                "{:>7} {:>9.1} {:>8.2} {:>7.3} {:>7.3}  failed: {e}",
                d,
                units.from_si(c.radius, Quantity::Length),
                units.from_si(c.speed, Quantity::VehicleSpeed),
                c.superelevation.to_degrees(),
                cd
            ),
        }
    }
    if results.len() == 1 {
        if let Ok(s) = &results[0] {
            println!(
                "\n{:<8} {:>16} {:>16}",
                "wheelset",
                format!("excursion [{}]", units.label(Quantity::SmallLength)),
                "attack [deg]"
            );
            for w in &s.wheelsets {
                println!(
                    "{:<8} {:>16.4} {:>16.4}",
                    w.name,
                    units.from_si(w.lateral_excursion, Quantity::SmallLength),
                    w.angle_of_attack.to_degrees()
                );
            }
        }
    }
    dir.write_table_with(
        "steady.csv",
        "steady-state curving: one row per case of the sweep (status ok, or failed with the reason and the result columns empty)",
        |p| write_table(p, &table),
    )?;
    // plot against degree of curve, one line per (speed, superelevation); a case without a
    // degree of curve (radius below 50 ft) or without a solution has no point
    let unplotted = results
        .iter()
        .zip(&degrees)
        .filter(|(r, d)| r.is_ok() && d.is_none())
        .count();
    if unplotted > 0 {
        eprintln!(
            "note: {unplotted} solved case(s) with a radius below 50 ft have no degree of curve \
             (100 ft chord) and are not in steady_sweep.png/svg (they are in steady.csv)"
        );
    }
    let mut fpanel = Panel::new(
        "Leading outer (flanging) wheel lateral force",
        "degree of curve [deg]",
        format!("force [{}]", fu.label),
    );
    let mut wpanel = Panel::new(
        "Contact work: all wheels (all) and leading outer wheel (lead)",
        "degree of curve [deg]",
        format!("work [{}]", wu.label),
    );
    for (k, run) in sweep.running.iter().enumerate() {
        for (j, &e) in sweep.banks.iter().enumerate() {
            let mut fp = Vec::new();
            let mut wp = Vec::new();
            let mut wl = Vec::new();
            for ((r, d), &line) in results.iter().zip(&degrees).zip(&sweep.lines) {
                if line != (k, j) {
                    continue;
                }
                if let (Ok(s), Some(d)) = (r, *d) {
                    fp.push((d, units.from_si(s.flanging_force, Quantity::Force)));
                    wp.push((d, units.from_si(s.work_vehicle, Quantity::WorkPerDistance)));
                    wl.push((
                        d,
                        units.from_si(s.work_leading_outer, Quantity::WorkPerDistance),
                    ));
                }
            }
            fp.sort_by(|a, b| a.0.total_cmp(&b.0));
            wp.sort_by(|a, b| a.0.total_cmp(&b.0));
            wl.sort_by(|a, b| a.0.total_cmp(&b.0));
            let label = match *run {
                Running::Speed(v) => format!(
                    "{:.1} {} {:.2} deg",
                    units.from_si(v, Quantity::VehicleSpeed),
                    vu.label,
                    e.to_degrees()
                ),
                Running::CantDeficiency(d) => format!(
                    "cant deficiency {:.2} deg, {:.2} deg",
                    d.to_degrees(),
                    e.to_degrees()
                ),
            };
            if !fp.is_empty() {
                fpanel = fpanel.series(label.clone(), fp);
                wpanel = wpanel
                    .series(format!("all {label}"), wp)
                    .series(format!("lead {label}"), wl);
            }
        }
    }
    dir.write_figure(
        "steady_sweep",
        "flanging force and contact work against degree of curve",
        &Figure::new(format!(
            "Steady-state curving ({} centre-plate torque)",
            dir_cp(args.centre_plate)
        ))
        .panel(fpanel)
        .panel(wpanel),
    )?;
    Ok(failed)
}

/// Writes `rows` (the first the header) as CSV to `path`.
fn write_table(path: &Path, rows: &[Vec<String>]) -> Result<(), crate::output::OutputError> {
    let csv_err = |source| crate::output::OutputError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::Writer::from_path(path).map_err(csv_err)?;
    for r in rows {
        w.write_record(r).map_err(csv_err)?;
    }
    w.flush()
        .map_err(|e| crate::output::OutputError::io("write", path, e))?;
    Ok(())
}

fn dir_cp(c: CentrePlateArg) -> &'static str {
    match c {
        CentrePlateArg::Zero => "zero",
        CentrePlateArg::Breakaway => "breakaway",
    }
}

/// The continuation's last resort ([`Relaxation`]): CVODE (BDF, rtol 1e-6, atol 1e-9, events
/// located) from `x0` at `t0` to `t_end`; the final state, or the solver's failure.
fn relax_by_cvode(
    model: &mut dyn HybridOdeModel,
    t0: f64,
    x0: &[f64],
    t_end: f64,
) -> Result<Vec<f64>, String> {
    let o = Options {
        t_end,
        rtol: 1e-6,
        atol: Tolerance::Scalar(1e-9),
        output_interval: Some(t_end - t0),
        ..Options::default()
    };
    let r = Solver::CvodeBdf.simulate_ode(model, t0, x0, &o, None);
    match r.error {
        Some(e) => Err(e.to_string()),
        None => Ok(r.final_state),
    }
}
