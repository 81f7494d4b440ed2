//! The report's spiral-length study (section 3.2.3, Figure 3.7; its results are withheld from
//! our copy): the peak lateral force of the conventional car's leading outer wheel, new AAR
//! wheels, entering the 10 degree curve at its balance speed of 45 ft/s through smooth spirals
//! of different lengths. Each case is the baseline scenario with the spiral's length changed in
//! code (`scenario::from_def`) and the duration set to leave the rear wheelset at least four
//! seconds in the curve (and never shorter than the baseline's 9 s); CVODE. Prints a Markdown table; with `--plot DIR` also writes
//! `spiral_length.png|svg` there.
//!
//! ```sh
//! cargo run --release --example spiral_length_study [-- --plot out/spiral-length]
//! ```

use dycurv::commands::SolverChoice;
use dycurv::output::{Figure, Panel};
use dycurv::simulation::summary::write_run_folder;
use dycurv::simulation::{scenario, simulate};
use dycurv_multibody::units::{Quantity, UnitSystem};
use dycurv_rail::track::Section;
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let plot_dir = args
        .iter()
        .position(|a| a == "--plot")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from);
    let model = "models/conventional-new-aar.ron";
    let base_path = Path::new("models/scenarios/curve-entry-10deg.ron");
    let base = scenario::load(base_path)?.def;
    // vehicle length from the leading to the rear wheelset, in the scenario's units, for the
    // durations: truck-centre spacing plus one wheelbase, from the vehicle file
    let veh = dycurv_rail::vehicle::load(Path::new(model))?;
    let stations = veh.trucks.iter().map(|t| t.station);
    let spread =
        stations.clone().fold(f64::NEG_INFINITY, f64::max) - stations.fold(f64::INFINITY, f64::min);
    let span_si = veh
        .units
        .to_si(spread + 2.0 * veh.truck.half_wheelbase, Quantity::Length)?;
    let span = base.units.from_si(span_si, Quantity::Length);
    println!(
        "| spiral length (ft) | force steady (lb) | force peak (lb) | t_peak (s) | peak at (ft from spiral start) | work steady (ft-lb/ft) | work peak (ft-lb/ft) | ws1 meets the flange (s) |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    let mut points = Vec::new();
    for length in [25.0, 50.0, 75.0, 100.0, 150.0, 200.0, 250.0, 300.0] {
        let mut def = base.clone();
        for s in def.track.sections.iter_mut() {
            if let Section::Spiral { length: l, .. } = s {
                *l = length;
            }
        }
        def.duration = ((length + span) / def.speed + 4.0).max(base.duration);
        let scn = scenario::from_def(def, base_path)?;
        let data = simulate(Path::new(model), scn, SolverChoice::Cvode, None, None, None)?;
        let dir = std::env::temp_dir().join(format!("dycurv-spiral-{length}"));
        let s = write_run_folder(&data, UnitSystem::Us, &dir, "spiral_length_study", model)?;
        let f = &s.flanging_wheel.lateral_force;
        let w = &s.contact_work.leading_outer_wheel;
        let flange = s
            .first_flange_contact("ws1")
            .map(|t| format!("{t:.3}"))
            .unwrap_or_else(|| "never".into());
        println!(
            "| {length:.0} | {:.0} | {:.0} | {:.3} | {:.0} | {:.1} | {:.1} | {flange} |",
            f.steady_state,
            f.peak,
            f.t_peak,
            f.t_peak * base.speed,
            w.steady_state,
            w.peak
        );
        if s.steady_state["settled"].as_bool() != Some(true) {
            eprintln!("spiral {length} ft: the run did not settle");
        }
        points.push((length, f.peak, f.steady_state));
    }
    if let Some(dir) = plot_dir {
        std::fs::create_dir_all(&dir)?;
        let panel = Panel::new(
            "conventional car, new AAR wheels, 10 deg curve, 45 ft/s",
            "spiral length [ft]",
            "leading outer wheel lateral force [lb]",
        )
        .series("peak", points.iter().map(|p| (p.0, p.1)).collect())
        .series("steady state", points.iter().map(|p| (p.0, p.2)).collect());
        let fig =
            Figure::new("Peak flanging-wheel force against spiral length (cf. report Figure 3.7)")
                .panel(panel);
        fig.render_png(&dir.join("spiral_length.png"))?;
        fig.render_svg(&dir.join("spiral_length.svg"))?;
        println!("\nplot in {}", dir.join("spiral_length.png").display());
    }
    Ok(())
}
