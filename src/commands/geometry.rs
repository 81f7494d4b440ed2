//! `dycurv geometry`: tabulates wheel/rail contact geometry against lateral shift.
//!
//! Reads a geometry spec (RON; see `dycurv_rail::contact_geometry::GeometrySpecFile`), computes
//! the rigid contact geometry with the rail crate's preprocessor and writes, in the output
//! folder:
//!
//! - `geometry.csv`: one row per shift, the rail crate's columns (lengths in the chosen unit,
//!   angles in rad; `geometry.json` lists the unit of every column);
//! - `geometry.json`: flange clearances, equivalent and linear conicity with the amplitude,
//!   tape-circle radii, centred axle height, two-point configurations, units;
//! - `geometry-radii.{png,svg}`: rolling radii and rolling-radius difference;
//! - `geometry-angles.{png,svg}`: contact angles and wheelset roll;
//! - `geometry-positions.{png,svg}`: wheelset centre height and contact positions on the
//!   wheels and the rails;
//! - `conicity.csv` and `geometry-conicity.{png,svg}`: the equivalent conicity against the
//!   amplitude of a sinusoidal lateral motion (EN 15302 regression, from 0.5 mm up to the
//!   flange) and `Δr / (2y)` at the same shifts (also listed in `geometry.json`,
//!   `conicity_function`);
//! - `manifest.json`.
//!
//! The flange clearances are marked on every plot.

use dycurv_rail::contact_geometry::{
    compute, conicity_function, AmplitudeLimit, ConicityFunction, GeometryError, GeometryRow,
    GeometrySpec, GeometryTable,
};
use dycurv_rail::profile::LengthUnit;

use super::{GeometryArgs, UnitsArg};
use crate::error::CliError;
use crate::output::{Figure, OutputError, Panel, RunDir, Summary};

/// Runs `dycurv geometry SPEC --out DIR`.
pub fn main(args: &GeometryArgs) -> Result<(), CliError> {
    let spec = GeometrySpec::load(&args.spec).map_err(geometry_error)?;
    for w in &spec.warnings {
        eprintln!("warning: {w}");
    }
    let table = compute(&spec).map_err(geometry_error)?;
    let conicity = conicity_function(&spec, &table).map_err(geometry_error)?;
    let unit = match args.units {
        Some(UnitsArg::Si) => LengthUnit::Mm,
        Some(UnitsArg::Us) => LengthUnit::In,
        None => table.display_unit,
    };

    let formats = args.format.formats()?;
    let mut dir = RunDir::create(&args.out, command_line())?;
    dir.set_formats(formats);
    dir.set_metadata("spec", args.spec.display().to_string());
    dir.set_metadata("length_unit", unit.name());
    let result = write_results(&mut dir, &table, &conicity, unit, &spec.warnings);
    super::finish_dir(dir, result)
}

/// The command line as typed, for the manifest.
fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// Maps the preprocessor's errors to exit codes: input problems are bad input (2), and so is
/// a failed contact solve (the preprocessor is deterministic: a profile pair without a valid
/// contact at some shift is a property of the profiles, as `dycurv run` reports it; nothing
/// has been written then, so exit 3's "results kept" would not hold); a failed write is an
/// internal error (1).
fn geometry_error(e: GeometryError) -> CliError {
    match e {
        GeometryError::SpecSyntax {
            path,
            line,
            column,
            message,
        } => CliError::Parse {
            path,
            line,
            column,
            message,
        },
        GeometryError::Csv { .. } => CliError::Internal(e.to_string()),
        other => CliError::input(other),
    }
}

fn unit_system_name(unit: LengthUnit) -> &'static str {
    match unit {
        LengthUnit::M | LengthUnit::Mm => "si",
        LengthUnit::In | LengthUnit::Ft => "us",
    }
}

fn write_results(
    dir: &mut RunDir,
    table: &GeometryTable,
    conicity: &ConicityFunction,
    unit: LengthUnit,
    warnings: &[String],
) -> Result<(), CliError> {
    dir.write_table_with(
        "geometry.csv",
        "contact geometry against lateral shift (lengths in the unit named in geometry.json, angles in rad)",
        |p| {
            table
                .write_csv(p, unit)
                .map_err(|e| OutputError::Data(e.to_string()))
        },
    )?;
    dir.write_with(
        "conicity.csv",
        "equivalent conicity (EN 15302) and delta_r / (2 y) against the amplitude (lengths in the unit named in geometry.json)",
        |p| {
            conicity
                .write_csv(p, unit)
                .map_err(|e| OutputError::Data(e.to_string()))
        },
    )?;
    let mut summary = summary(table, conicity, unit)?;
    summary.set("warnings", warnings)?;
    dir.write_json(
        "geometry.json",
        "flange clearance, conicity and units of the contact geometry",
        &summary,
    )?;
    for (stem, description, figure) in figures(table, unit) {
        dir.write_figure(stem, description, &figure)?;
    }
    if !conicity.points.is_empty() {
        dir.write_figure(
            "geometry-conicity",
            "equivalent conicity and delta_r / (2 y) against amplitude",
            &conicity_figure(table, conicity, unit),
        )?;
    }
    Ok(())
}

fn summary(
    t: &GeometryTable,
    conicity: &ConicityFunction,
    unit: LengthUnit,
) -> Result<Summary, OutputError> {
    let u = unit.name();
    let l = |v: f64| unit.from_si(v);
    let mut s = Summary::new(unit_system_name(unit));
    s.set("name", &t.name)?;
    s.set("length_unit", u)?;
    s.set("angle_unit", "rad")?;
    match t.flange_clearance_left {
        Some(v) => s.set_value("flange_clearance_left", l(v), u)?,
        None => s.set(
            "flange_clearance_left",
            "none (single-point contact profile pair)",
        )?,
    };
    match t.flange_clearance_right {
        Some(v) => s.set_value("flange_clearance_right", l(v), u)?,
        None => s.set(
            "flange_clearance_right",
            "none (single-point contact profile pair)",
        )?,
    };
    let c = &t.conicity;
    s.set(
        "conicity",
        serde_json::json!({
            "amplitude": { "value": l(c.amplitude), "unit": u },
            "equivalent": c.equivalent,
            "linear": c.linear,
            "intercept": { "value": l(c.intercept), "unit": u },
            "method": c.method,
        }),
    )?;
    let points: Vec<serde_json::Value> = conicity
        .points
        .iter()
        .map(|p| {
            serde_json::json!({
                "amplitude": l(p.amplitude),
                "tan_gamma_e": p.equivalent,
                "intercept": l(p.intercept),
                "delta_r_over_2y": p.delta_r_ratio,
            })
        })
        .collect();
    s.set(
        "conicity_function",
        serde_json::json!({
            "length_unit": u,
            "limit": l(conicity.limit),
            "limit_set_by": match conicity.limit_kind {
                AmplitudeLimit::FlangeClearance => "flange clearance",
                AmplitudeLimit::ShiftRange => "shift range of the spec (single-point pair)",
            },
            "method": conicity.method,
            "delta_r_over_2y": "rolling-radius difference at the shift equal to the amplitude (towards the left rail) over twice that shift",
            "points": points,
        }),
    )?;
    s.set(
        "tape_circle_radius",
        serde_json::json!({ "left": l(t.tape_radius[0]), "right": l(t.tape_radius[1]), "unit": u }),
    )?;
    s.set(
        "tape_circle_offset",
        serde_json::json!({ "left": l(t.tape_offset[0]), "right": l(t.tape_offset[1]), "unit": u }),
    )?;
    s.set_value("centred_axle_height", l(t.centred_axle_height), u)?;
    for (key, tp) in [
        ("two_point_left", &t.two_point_left),
        ("two_point_right", &t.two_point_right),
    ] {
        if let Some(tp) = tp {
            s.set(
                key,
                serde_json::json!({
                    "shift": l(tp.shift),
                    "tread_rolling_radius": l(tp.tread.r),
                    "flange_rolling_radius": l(tp.flange.r),
                    "tread_contact_angle": tp.tread.delta,
                    "flange_contact_angle": tp.flange.delta,
                    "roll": tp.roll,
                    "z": l(tp.z),
                    "length_unit": u,
                    "angle_unit": "rad",
                }),
            )?;
        }
    }
    if let (Some(first), Some(last)) = (t.rows.first(), t.rows.last()) {
        s.set(
            "shift_range",
            serde_json::json!({ "min": l(first.shift), "max": l(last.shift), "rows": t.rows.len(), "unit": u }),
        )?;
    }
    let mut columns = serde_json::Map::new();
    for name in dycurv_rail::contact_geometry::CSV_COLUMNS {
        let unit_of = if name.starts_with("delta_left")
            || name.starts_with("delta_right")
            || name == "roll"
        {
            "rad"
        } else if name.starts_with("points_") {
            "1"
        } else {
            u
        };
        columns.insert(name.to_string(), unit_of.into());
    }
    s.set("csv_column_units", columns)?;
    s.set("input_hash", &t.input_hash)?;
    Ok(s)
}

/// The plotted quantities, in the display unit (lengths) and degrees (angles).
struct Curves {
    shift: Vec<f64>,
    r: [Vec<f64>; 2],
    dr: Vec<f64>,
    delta: [Vec<f64>; 2],
    roll: Vec<f64>,
    z: Vec<f64>,
    y_wheel: [Vec<f64>; 2],
    y_rail: [Vec<f64>; 2],
}

fn curves(t: &GeometryTable, unit: LengthUnit) -> Curves {
    let l = |f: &dyn Fn(&GeometryRow) -> f64| -> Vec<f64> {
        t.rows.iter().map(|r| unit.from_si(f(r))).collect()
    };
    let deg = |f: &dyn Fn(&GeometryRow) -> f64| -> Vec<f64> {
        t.rows.iter().map(|r| f(r).to_degrees()).collect()
    };
    Curves {
        shift: l(&|r| r.shift),
        r: [l(&|r| r.left.main.r), l(&|r| r.right.main.r)],
        dr: l(&|r| r.left.main.r - r.right.main.r),
        delta: [deg(&|r| r.left.main.delta), deg(&|r| r.right.main.delta)],
        roll: deg(&|r| r.roll),
        z: l(&|r| r.z),
        y_wheel: [l(&|r| r.left.main.y_wheel), l(&|r| r.right.main.y_wheel)],
        y_rail: [l(&|r| r.left.main.y_rail), l(&|r| r.right.main.y_rail)],
    }
}

fn figures(t: &GeometryTable, unit: LengthUnit) -> Vec<(&'static str, &'static str, Figure)> {
    let c = curves(t, unit);
    let u = unit.name();
    let x = format!("lateral shift of the wheelset [{u}] (positive: towards the left rail)");
    let mark = |mut f: Figure| -> Figure {
        if let Some(v) = t.flange_clearance_left {
            f = f.marker(unit.from_si(v), "flange clearance L");
        }
        if let Some(v) = t.flange_clearance_right {
            f = f.marker(-unit.from_si(v), "flange clearance R");
        }
        f
    };
    let name = &t.name;
    let radii = mark(Figure::new(format!("Rolling radii: {name}")))
        .panel(
            Panel::new(
                "Rolling radius of the contact point",
                &x,
                format!("r [{u}]"),
            )
            .series_xy("left wheel", &c.shift, &c.r[0])
            .series_xy("right wheel", &c.shift, &c.r[1]),
        )
        .panel(
            Panel::new(
                "Rolling-radius difference (left - right)",
                &x,
                format!("delta r [{u}]"),
            )
            .series_xy("delta r", &c.shift, &c.dr),
        );
    let angles = mark(Figure::new(format!("Contact angles and roll: {name}")))
        .panel(
            Panel::new("Contact angle", &x, "contact angle [deg]")
                .series_xy("left wheel", &c.shift, &c.delta[0])
                .series_xy("right wheel", &c.shift, &c.delta[1]),
        )
        .panel(
            Panel::new(
                "Wheelset roll relative to the track plane",
                &x,
                "roll [deg]",
            )
            .series_xy("roll (left up)", &c.shift, &c.roll),
        );
    let on_wheel = Panel::new(
        "Contact position on the wheel (from the tape circle)",
        &x,
        format!("y on wheel [{u}]"),
    )
    .series_xy("left wheel", &c.shift, &c.y_wheel[0])
    .series_xy("right wheel", &c.shift, &c.y_wheel[1]);
    let positions = mark(Figure::new(format!(
        "Wheelset height and contact positions: {name}"
    )))
    .panel(
        Panel::new(
            "Wheelset centre height from the centred position",
            &x,
            format!("z [{u}]"),
        )
        .series_xy("z (up)", &c.shift, &c.z),
    )
    .panel(on_wheel)
    .panel(
        Panel::new(
            "Contact position on the rail (rail profile frame, positive to the field side)",
            &x,
            format!("y on rail [{u}]"),
        )
        .series_xy("left rail", &c.shift, &c.y_rail[0])
        .series_xy("right rail", &c.shift, &c.y_rail[1]),
    );
    vec![
        (
            "geometry-radii",
            "rolling radii and rolling-radius difference against shift",
            radii,
        ),
        (
            "geometry-angles",
            "contact angles and wheelset roll against shift",
            angles,
        ),
        (
            "geometry-positions",
            "wheelset height and contact positions against shift",
            positions,
        ),
    ]
}

/// Equivalent conicity and `Δr / (2y)` against amplitude, with the spec's single conicity
/// amplitude marked.
fn conicity_figure(t: &GeometryTable, c: &ConicityFunction, unit: LengthUnit) -> Figure {
    let u = unit.name();
    let amp: Vec<f64> = c.points.iter().map(|p| unit.from_si(p.amplitude)).collect();
    let eq: Vec<f64> = c.points.iter().map(|p| p.equivalent).collect();
    let ratio: Vec<f64> = c.points.iter().map(|p| p.delta_r_ratio).collect();
    let limit = match c.limit_kind {
        AmplitudeLimit::FlangeClearance => "flange clearance",
        AmplitudeLimit::ShiftRange => "end of the shift range",
    };
    Figure::new(format!("Equivalent conicity: {}", t.name))
        .marker(unit.from_si(t.conicity.amplitude), "spec's conicity amplitude")
        .marker(unit.from_si(c.limit), limit)
        .panel(
            Panel::new(
                "Equivalent conicity (EN 15302 regression over a sinusoidal motion) and delta r / (2 y)",
                format!("amplitude / lateral shift [{u}]"),
                "conicity [1]",
            )
            .series_xy("tan gamma_e (amplitude)", &amp, &eq)
            .series_xy("delta r / (2 y) (shift)", &amp, &ratio),
        )
}
