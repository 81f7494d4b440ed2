//! Regenerates docs/validation.md's curvature-study table: the report's Table 3.2 layout (leading outer
//! wheel lateral force and work, steady state, peak and the peak's increase over the steady
//! value, and the force's peak low-pass filtered at 20 Hz) for the six baseline cars entering 2.5, 5, 10 and 20 degree curves through the
//! baseline 150 ft spiral at the balance speeds of Table 3.1 (90, 60, 45 and 30 ft/s, 6 in
//! superelevation), with CVODE. The report gives Table 3.2 for the conventional car with new
//! wheels only; its 2.5 and 5 degree rows are withheld from our copy, and its 10 degree row is
//! Table 3.3's.
//!
//! ```sh
//! cargo run --release --example curvature_study
//! ```

use dycurv::commands::SolverChoice;
use dycurv::simulation::summary::write_run_folder;
use dycurv::simulation::{scenario, simulate};
use dycurv_multibody::units::UnitSystem;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let cars = [
        ("models/conventional-new-aar.ron", "conventional, new AAR"),
        ("models/radial-new-aar.ron", "self-steered radial, new AAR"),
        ("models/fsr1-new-aar.ron", "forced-steered FSR I, new AAR"),
        ("models/conventional-heumann.ron", "conventional, Heumann"),
        ("models/radial-heumann.ron", "self-steered radial, Heumann"),
        ("models/fsr1-heumann.ron", "forced-steered FSR I, Heumann"),
    ];
    let curves = [
        ("2.5", "models/scenarios/curve-entry-2.5deg.ron"),
        ("5", "models/scenarios/curve-entry-5deg.ron"),
        ("10", "models/scenarios/curve-entry-10deg.ron"),
        ("20", "models/scenarios/curve-entry-20deg.ron"),
    ];
    println!(
        "| car | curve (deg) | force steady (lb) | force peak (lb) | increase | \
         force peak, 20 Hz (lb) | work steady (ft-lb/ft) | work peak (ft-lb/ft) | increase | \
         ws1 meets the flange (s) | settled |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    for (model, label) in cars {
        for (degree, scenario_file) in curves {
            let scn = scenario::load(Path::new(scenario_file))?;
            let data = simulate(Path::new(model), scn, SolverChoice::Cvode, None, None, None)?;
            let stem = Path::new(model)
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .to_string();
            let dir = std::env::temp_dir().join(format!("dycurv-curvature-{stem}-{degree}"));
            let s = write_run_folder(&data, UnitSystem::Us, &dir, "curvature_study", model)?;
            let f = &s.flanging_wheel.lateral_force;
            let w = &s.contact_work.leading_outer_wheel;
            let flange = s
                .first_flange_contact("ws1")
                .map(|t| format!("{t:.3}"))
                .unwrap_or_else(|| "never".into());
            let pct = |peak: f64, steady: f64| 100.0 * (peak - steady) / steady;
            println!(
                "| {label} | {degree} | {:.0} | {:.0} | {:.0} % | {:.0} | {:.1} | {:.1} | {:.0} % | {flange} | {} |",
                f.steady_state,
                f.peak,
                pct(f.peak, f.steady_state),
                f.peak_lowpass,
                w.steady_state,
                w.peak,
                pct(w.peak, w.steady_state),
                s.steady_state["settled"]
            );
        }
    }
    println!(
        "\nReport, Table 3.2 (conventional car, new wheels): 10 deg: 4520 / 5270 lb (17 %), \
         87 / 93 ft-lb/ft (7 %); the 2.5 and 5 deg rows are withheld from our copy."
    );
    Ok(())
}
