//! Regenerates docs/validation.md's comparison with the DYCURV report (Table 3.3, new wheels, and the
//! flange-contact times of sections 3.2 to 3.4): runs the three new-wheel baseline cars with
//! CVODE on the baseline scenario and prints a Markdown table; then a second one with the
//! settled front-truck wheelsets and the rear truck's first flange contact, against the values
//! the report's text states (sections 3.2 to 3.4; its figures are lost); then a third one
//! with the centre-plate friction on each body's own track-frame yaw rate (`rate: OwnFrames`,
//! the reading of the report's words; not the baseline) against the exact relative rate.
//!
//! ```sh
//! cargo run --release --example report_comparison
//! ```

use dycurv::commands::SolverChoice;
use dycurv::simulation::overrides::{with_scenario_overrides, Override, Setting};
use dycurv::simulation::summary::write_run_folder;
use dycurv::simulation::{scenario, simulate};
use dycurv_multibody::units::UnitSystem;
use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // (model, label, report: steady force, peak force, steady work, peak work, flange time)
    let cars = [
        (
            "models/conventional-new-aar.ron",
            "conventional",
            [4520.0, 5270.0, 87.0, 93.0, 1.375],
        ),
        (
            "models/radial-new-aar.ron",
            "self-steered radial",
            [4260.0, 5090.0, 67.0, 75.0, 1.2],
        ),
        (
            "models/fsr1-new-aar.ron",
            "forced-steered FSR I",
            [3480.0, 4310.0, 48.0, 55.0, 1.2],
        ),
    ];
    // (label, report text: leading / trailing steady angle of attack (deg), leading / trailing
    // steady excursion (in), rear truck's leading outer wheel first meets its flange (s));
    // NaN where the text gives no number
    let text = [
        ("conventional", [0.33, 0.06, f64::NAN, f64::NAN, 2.250]),
        ("self-steered radial", [0.162, 0.072, 0.325, 0.162, 2.375]),
        ("forced-steered FSR I", [0.079, 0.079, 0.324, 0.223, 2.500]),
    ];
    let mut second = Vec::new();
    let mut third = Vec::new();
    println!("| truck | quantity | report | dycurv | difference |");
    println!("|---|---|---:|---:|---:|");
    for ((model, label, rep), (_, txt)) in cars.into_iter().zip(text) {
        let scn = scenario::load(Path::new("models/scenarios/curve-entry-10deg.ron"))?;
        let data = simulate(Path::new(model), scn, SolverChoice::Cvode, None, None, None)?;
        let dir = std::env::temp_dir().join(format!(
            "dycurv-comparison-{}",
            Path::new(model)
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
        ));
        let s = write_run_folder(&data, UnitSystem::Us, &dir, "report_comparison", model)?;
        let first = s.first_flange_contact("ws1").unwrap_or(f64::INFINITY);
        let f = &s.flanging_wheel.lateral_force;
        let w = &s.contact_work.leading_outer_wheel;
        let rows = [
            (
                "flanging wheel lateral force, steady (lb)",
                rep[0],
                f.steady_state,
            ),
            ("flanging wheel lateral force, peak (lb)", rep[1], f.peak),
            (
                "flanging wheel work, steady (ft-lb/ft)",
                rep[2],
                w.steady_state,
            ),
            ("flanging wheel work, peak (ft-lb/ft)", rep[3], w.peak),
        ];
        for (q, r, d) in rows {
            println!(
                "| {label} | {q} | {r:.0} | {d:.0} | {:+.1} % |",
                100.0 * (d - r) / r
            );
        }
        println!("| {label} | leading outer wheel meets the flange (s) | {:.3} | {first:.3} | {:+.3} s |", rep[4], first - rep[4]);
        let rear = s.first_flange_contact("ws3").unwrap_or(f64::INFINITY);
        let ws = &s.wheelsets;
        let rows = [
            (
                "leading wheelset angle of attack, steady (deg)",
                txt[0],
                ws[0].angle_of_attack_ss_deg,
                3,
            ),
            (
                "trailing wheelset angle of attack, steady (deg)",
                txt[1],
                ws[1].angle_of_attack_ss_deg,
                3,
            ),
            (
                "leading wheelset excursion, steady (in)",
                txt[2],
                ws[0].lateral_excursion_ss,
                3,
            ),
            (
                "trailing wheelset excursion, steady (in)",
                txt[3],
                ws[1].lateral_excursion_ss,
                3,
            ),
        ];
        for (q, r, d, p) in rows {
            if r.is_finite() {
                second.push(format!(
                    "| {label} | {q} | {r:.p$} | {d:.p$} | {:+.0} % |",
                    100.0 * (d - r) / r
                ));
            }
        }
        second.push(format!(
            "| {label} | rear truck's leading outer wheel first meets the flange (s) | {:.3} | {rear:.3} | {:+.3} s |",
            txt[4],
            rear - txt[4]
        ));
        // the same car with its centre-plate friction on the own-frame rates, as
        // `dycurv run --set truck.secondary.yaw.rate=OwnFrames` runs it
        let scn = scenario::load(Path::new("models/scenarios/curve-entry-10deg.ron"))?;
        let own_frames = Override {
            path: "truck.secondary.yaw.rate".into(),
            value: Setting::Ron("OwnFrames".into()),
        };
        let scn = with_scenario_overrides(&scn, &[own_frames])?;
        let data = simulate(Path::new(model), scn, SolverChoice::Cvode, None, None, None)?;
        let stem = Path::new(model).file_stem().unwrap_or_default();
        let o = write_run_folder(
            &data,
            UnitSystem::Us,
            &std::env::temp_dir().join(format!(
                "dycurv-comparison-own-frames-{}",
                stem.to_string_lossy()
            )),
            "report_comparison",
            model,
        )?;
        let o_first = o.first_flange_contact("ws1").unwrap_or(f64::INFINITY);
        let o_rear = o.first_flange_contact("ws3").unwrap_or(f64::INFINITY);
        third.push(format!(
            "| {label} | {:.3} / {:.3} | {first:.3} / {rear:.3} | {o_first:.3} / {o_rear:.3} | {:.0} / {:.0} | {:.0} / {:.0} | {:.0} / {:.0} |",
            rep[4],
            txt[4],
            f.peak,
            o.flanging_wheel.lateral_force.peak,
            f.steady_state,
            o.flanging_wheel.lateral_force.steady_state,
            w.steady_state,
            o.contact_work.leading_outer_wheel.steady_state,
        ));
    }
    println!();
    println!("| truck | quantity | report (text) | dycurv | difference |");
    println!("|---|---|---:|---:|---:|");
    for row in second {
        println!("{row}");
    }
    println!();
    println!("| truck | first flange contact, front / rear truck (s): report | exact rate | own-frame rates | peak force (lb): exact / own | steady force (lb) | steady work (ft-lb/ft) |");
    println!("|---|---|---|---|---|---|---|");
    for row in third {
        println!("{row}");
    }
    Ok(())
}
