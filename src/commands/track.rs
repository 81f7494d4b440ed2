//! `dycurv track`: the track of a scenario as a table and plots, to check what a run will see.
//!
//! Reads a scenario file (its `track`: sections, bank axis, irregularities; see
//! `models/README.md`) and writes, in the output folder:
//!
//! - `track.csv`: one row per `--step` of arc length: position on the plan (`x` along the
//!   initial tangent, `y` to its left, integrated from the heading by the trapezoidal rule on
//!   a grid ten times finer than the output), heading, design curvature, bank angle, and the
//!   lateral alignment, the cross-level, the alignment's curvature `a''` (the irregular
//!   part of the curvature the vehicle's frames follow) and the gauge irregularity (widening
//!   positive);
//! - `track.json`: sections with their ends, the largest curvature and bank, the RMS and
//!   largest value of each irregularity over the track;
//! - `track.{png,svg}`: curvature, bank and irregularities against arc length, sections shaded;
//! - `manifest.json`.
//!
//! Lengths along the track in ft or m, irregularities in in or mm (the scenario's unit system
//! unless `--units` says otherwise), angles in rad in the CSV and degrees in the plots.

use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_multibody::Path as _;
use dycurv_rail::track::Track;

use super::TrackArgs;
use crate::error::CliError;
use crate::output::{Column, Figure, Panel, RunDir, Summary, TimeHistory};
use crate::simulation::scenario;

/// Runs `dycurv track SCENARIO --out DIR`.
pub fn main(args: &TrackArgs) -> Result<(), CliError> {
    let scn = scenario::load(&args.scenario)?;
    let track = Track::new(scn.track.clone()).map_err(CliError::input)?;
    let units = args.units.map(UnitSystem::from).unwrap_or(scn.def.units);
    let step = match &args.step {
        Some(m) => m.to_si(Quantity::Length, units, "step")?,
        None => units.factor_to_si(Quantity::Length),
    };
    if !(step.is_finite() && step > 0.0) {
        return Err(CliError::Usage(format!(
            "--step must be a positive length, got {step} m"
        )));
    }
    if step > track.length() {
        return Err(CliError::Usage(format!(
            "--step {step:e} m is longer than the track ({:.3} m): the table would have no row \
             between its ends",
            track.length()
        )));
    }
    let formats = args.format.formats()?;
    let rows = (track.length() / step).ceil() + 1.0;
    crate::limits::check(
        crate::limits::MAX_TRACK_ROWS,
        rows,
        "--step",
        &format!("{:.0} m of track every {step:e} m", track.length()),
    )?;
    let n = rows as usize;
    let mut dir = RunDir::create(&args.out, std::env::args().collect::<Vec<_>>().join(" "))?;
    dir.set_formats(formats);
    dir.set_metadata("scenario", args.scenario.display().to_string());
    let result = write_results(&mut dir, &scn, &track, units, step, n);
    super::finish_dir(dir, result)
}

/// Kind and end (m) of each section.
fn sections(scn: &scenario::Scenario, track: &Track) -> Vec<(&'static str, f64, f64)> {
    let mut start = 0.0;
    scn.track
        .sections
        .iter()
        .zip(track.section_ends())
        .map(|(s, &end)| {
            let out = (s.label(), start, end);
            start = end;
            out
        })
        .collect()
}

fn write_results(
    dir: &mut RunDir,
    scn: &scenario::Scenario,
    track: &Track,
    units: UnitSystem,
    step: f64,
    n: usize,
) -> Result<(), CliError> {
    let len = units.unit(Quantity::Length);
    let small = units.unit(Quantity::SmallLength);
    let curv = units.unit(Quantity::Curvature);
    let columns = vec![
        Column::scaled("s", len.label, len.factor_to_si),
        Column::scaled("x", len.label, len.factor_to_si),
        Column::scaled("y", len.label, len.factor_to_si),
        Column::new("heading", "rad"),
        Column::scaled("curvature", curv.label, curv.factor_to_si),
        Column::new("bank", "rad"),
        Column::scaled("alignment", small.label, small.factor_to_si),
        Column::scaled("cross_level", small.label, small.factor_to_si),
        Column::scaled("alignment_curvature", curv.label, curv.factor_to_si),
        Column::scaled("gauge", small.label, small.factor_to_si),
    ];
    let mut h = TimeHistory::new(columns)?;
    let total = track.length();
    let (mut x, mut y, mut s_prev) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut h_prev = track.heading(0.0);
    let mut rows: Vec<[f64; 10]> = Vec::with_capacity(n);
    for i in 0..n {
        let s = (i as f64 * step).min(total);
        // plan position: trapezoidal rule on ten sub-steps
        let sub = 10;
        let ds = (s - s_prev) / sub as f64;
        for k in 1..=sub {
            let h = track.heading(s_prev + k as f64 * ds);
            x += 0.5 * ds * (h_prev.cos() + h.cos());
            y += 0.5 * ds * (h_prev.sin() + h.sin());
            h_prev = h;
        }
        s_prev = s;
        let a = track.alignment_derivatives(s);
        let row = [
            s,
            x,
            y,
            track.heading(s),
            track.curvature(s),
            track.bank(s),
            a[0],
            track.cross_level(s),
            a[2],
            track.gauge(s),
        ];
        h.push_row(&row)?;
        rows.push(row);
    }
    dir.write_csv(
        "track.csv",
        "the track along its arc length: plan position, heading, curvature, bank, irregularities",
        &h,
    )?;
    let secs = sections(scn, track);
    let mut summary = Summary::new(units.name());
    summary.set("name", &scn.def.name)?;
    summary.set_value("length", units.from_si(total, Quantity::Length), len.label)?;
    summary.set_value("step", units.from_si(step, Quantity::Length), len.label)?;
    summary.set(
        "sections",
        secs.iter()
            .map(|(k, a, b)| {
                serde_json::json!({
                    "kind": k,
                    "start": units.from_si(*a, Quantity::Length),
                    "end": units.from_si(*b, Quantity::Length),
                })
            })
            .collect::<Vec<_>>(),
    )?;
    let max_abs = |j: usize| rows.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
    let rms = |j: usize| (rows.iter().map(|r| r[j] * r[j]).sum::<f64>() / rows.len() as f64).sqrt();
    summary.set_value(
        "max_curvature",
        units.from_si(max_abs(4), Quantity::Curvature),
        curv.label,
    )?;
    summary.set_value("max_bank", max_abs(5), "rad")?;
    for (key, j) in [("alignment", 6), ("cross_level", 7), ("gauge", 9)] {
        summary.set(
            key,
            serde_json::json!({
                "rms": units.from_si(rms(j), Quantity::SmallLength),
                "max": units.from_si(max_abs(j), Quantity::SmallLength),
                "unit": small.label,
                "over": "the whole track, on the output grid",
            }),
        )?;
    }
    dir.write_json(
        "track.json",
        "sections, largest curvature and bank, irregularity RMS",
        &summary,
    )?;
    let sx: Vec<f64> = rows
        .iter()
        .map(|r| units.from_si(r[0], Quantity::Length))
        .collect();
    let col =
        |j: usize, f: &dyn Fn(f64) -> f64| -> Vec<f64> { rows.iter().map(|r| f(r[j])).collect() };
    let x_label = format!("arc length [{}]", len.label);
    let mut fig = Figure::new(format!("Track of {}", scn.def.name))
        .panel(
            Panel::new("Curvature", &x_label, format!("curvature [{}]", curv.label))
                .series_xy(
                    "design",
                    &sx,
                    &col(4, &|v| units.from_si(v, Quantity::Curvature)),
                )
                .series_xy(
                    "with the alignment's a''",
                    &sx,
                    &rows
                        .iter()
                        .map(|r| units.from_si(r[4] + r[8], Quantity::Curvature))
                        .collect::<Vec<_>>(),
                ),
        )
        .panel(
            Panel::new("Bank (superelevation) angle", &x_label, "bank [deg]").series_xy(
                "bank",
                &sx,
                &col(5, &|v| v.to_degrees()),
            ),
        )
        .panel(
            Panel::new(
                "Irregularities",
                &x_label,
                format!("irregularity [{}]", small.label),
            )
            .series_xy(
                "alignment",
                &sx,
                &col(6, &|v| units.from_si(v, Quantity::SmallLength)),
            )
            .series_xy(
                "cross-level",
                &sx,
                &col(7, &|v| units.from_si(v, Quantity::SmallLength)),
            )
            .series_xy(
                "gauge",
                &sx,
                &col(9, &|v| units.from_si(v, Quantity::SmallLength)),
            ),
        );
    for (k, a, b) in &secs {
        fig = fig.span(
            units.from_si(*a, Quantity::Length),
            units.from_si(*b, Quantity::Length),
            *k,
        );
    }
    dir.write_figure("track", "curvature, bank and irregularities", &fig)?;
    Ok(())
}
