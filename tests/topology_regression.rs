//! The report's eight car files (six cars, two of them also in their curve-37 variants), now
//! expanded from the `Vehicle(...)` template into the topology format and built through the
//! model description, give the results they gave before the redesign: every number of
//! `summary.json` on the baseline curve entry within 1e-9 relative of the values recorded
//! from commit d177261 (`tests/data/regression/`, the fixed-topology builder), the same
//! contact events at the same times (within 1e-9 s), and the same history columns.
//!
//! The expansion (`dycurv expand MODEL`) written to a file runs to the same results too.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const CARS: [&str; 8] = [
    "conventional-new-aar",
    "conventional-heumann",
    "conventional-new-aar-curve37",
    "conventional-heumann-curve37",
    "radial-new-aar",
    "radial-heumann",
    "fsr1-new-aar",
    "fsr1-heumann",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("topology_regression")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Run `model` on the baseline entry into `out`; the summary and the history header.
/// The results are printed in US units, the recorded files' (an expansion is in SI).
fn run(model: &Path, out: &Path) -> (Value, String) {
    let st = Command::new(env!("CARGO_BIN_EXE_dycurv"))
        .current_dir(root())
        .args(["run"])
        .arg(model)
        .args([
            "--units",
            "us",
            "--scenario",
            "models/scenarios/curve-entry-10deg.ron",
            "--out",
        ])
        .arg(out)
        .output()
        .expect("dycurv runs");
    assert!(
        st.status.success(),
        "{}: {}",
        model.display(),
        String::from_utf8_lossy(&st.stderr)
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    (summary, history.lines().next().unwrap().to_string() + "\n")
}

/// Every difference between `a` (now) and `b` (recorded) beyond 1e-9 relative, by path.
fn diff(path: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let tol = 1e-9 * x.abs().max(y.abs()).max(1e-300);
            if (x - y).abs() > tol {
                out.push(format!("{path}: {x:e} now, {y:e} recorded"));
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            for (k, v) in y {
                if path == "solver" && k == "wall_time_s" {
                    continue;
                }
                match x.get(k) {
                    Some(w) => diff(&format!("{path}.{k}"), w, v, out),
                    None => out.push(format!("{path}.{k}: missing now")),
                }
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                out.push(format!(
                    "{path}: {} entries now, {} recorded",
                    x.len(),
                    y.len()
                ));
            }
            for (i, (v, w)) in x.iter().zip(y).enumerate() {
                diff(&format!("{path}[{i}]"), v, w, out);
            }
        }
        _ => {
            if a != b {
                out.push(format!("{path}: {a} now, {b} recorded"));
            }
        }
    }
}

fn check(car: &str, summary: &Value, header: &str) {
    let data = root().join("tests/data/regression");
    let recorded: Value = serde_json::from_str(
        &std::fs::read_to_string(data.join(format!("{car}.summary.json"))).unwrap(),
    )
    .unwrap();
    let mut d = Vec::new();
    for key in recorded.as_object().unwrap().keys() {
        // the model path differs for an expansion written elsewhere
        if key == "model" {
            continue;
        }
        diff(key, &summary[key], &recorded[key], &mut d);
    }
    assert!(d.is_empty(), "{car}:\n{}", d.join("\n"));
    let cols = std::fs::read_to_string(data.join(format!("{car}.history-columns.txt"))).unwrap();
    assert_eq!(header, cols, "{car}: history columns");
}

#[test]
fn template_cars_reproduce_the_fixed_topology_builder() {
    for car in CARS {
        let (summary, header) = run(Path::new(&format!("models/{car}.ron")), &out_dir(car));
        check(car, &summary, &header);
    }
}

#[test]
fn expansion_written_as_a_topology_file_runs_the_same() {
    // the expansion keeps the template's relative geometry paths: written beside it
    for car in ["conventional-new-aar", "radial-heumann"] {
        let out = Command::new(env!("CARGO_BIN_EXE_dycurv"))
            .current_dir(root())
            .args(["expand", &format!("models/{car}.ron")])
            .output()
            .expect("dycurv expand runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(text.lines().any(|l| l.starts_with("Topology(")), "{text}");
        let file = root().join(format!("models/.expanded-{car}.ron"));
        std::fs::write(&file, &text).unwrap();
        let (summary, header) = run(&file, &out_dir(&format!("expanded-{car}")));
        let _ = std::fs::remove_file(&file);
        check(car, &summary, &header);
    }
}

/// The known defect of the fixed-topology builder: `VehicleParts.contacts` counted the contact
/// elements before the stick-slip centre plates were added as constraint elements, so with
/// `SpringSlider` plates the recorded indices pointed at the wrong elements. Now each index is
/// the handle the model description returned for that wheelset's contact: with stick-slip
/// plates (two extra constraint elements, one per truck) every recorded contact is the element
/// of its own wheelset, whose outputs are the wheelset's contact channels of the model.
#[test]
fn contact_handles_point_at_each_wheelsets_contact_with_stick_slip_plates() {
    use dycurv_rail::track::Track;
    use dycurv_rail::vehicle::{self, BuildOptions, SecondaryYawDef};
    let p = root().join("models/conventional-new-aar.ron");
    let mut def = vehicle::load(&p).unwrap();
    def.truck.secondary.yaw = SecondaryYawDef::SpringSlider {
        breakaway: 7500.0,
        stiffness: 5.0e6,
        damping: 0.0,
    };
    let g = vehicle::contact_geometry(&def, &p).unwrap();
    let track = std::sync::Arc::new(
        Track::new(dycurv_rail::track::TrackSpec {
            sections: vec![dycurv_rail::track::Section::Tangent { length: 500.0 }],
            bank_axis: Default::default(),
            alignment: None,
            cross_level: None,
            gauge: None,
        })
        .unwrap(),
    );
    let (m, parts) = vehicle::build(
        &def,
        &p,
        g,
        track,
        dycurv_multibody::SpeedProfile::Constant(13.7),
        100.0,
        BuildOptions {
            locate_friction_kinks: true,
            gauge: None,
        },
    )
    .unwrap();
    // 4 contacts + 2 stick-slip plates are constraint elements
    assert_eq!(m.n_constraints(), 6, "constraint elements");
    assert_eq!(parts.contacts.len(), 4);
    let names: Vec<&str> = m
        .output_channels()
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    for (k, &ci) in parts.contacts.iter().enumerate() {
        let ws = &parts.wheelset_names[k];
        let element = m.constraint(ci);
        assert_eq!(element.name(), format!("{ws}.contact"), "contact {k}");
        // the element's own outputs are the model's channels of that wheelset's contact
        for out in element.outputs() {
            let channel = format!("{ws}.contact.{}", out.name);
            assert!(
                names.contains(&channel.as_str()),
                "{channel} not in {names:?}"
            );
        }
    }
}
