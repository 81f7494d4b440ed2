//! Bad vehicle data is refused with the file and the field named, never silently ignored: a
//! steering gain without the linkage it acts through, a non-finite gain, a creep law that
//! needs a contact ellipse the vehicle does not provide, a negative conicity or an impossible
//! flange angle of a conical wheel, a negative weight.

use dycurv::simulation::{build_vehicle, scenario};
use std::path::{Path, PathBuf};

fn built_with(name: &str, from: &str, to: &str) -> Result<(), String> {
    let base = std::fs::read_to_string("models/conventional-new-aar.ron").unwrap();
    assert!(base.contains(from), "{from}");
    let dir: PathBuf = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vehicle-input");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.ron"));
    let text = base.replace(from, to).replace(
        "\"../profiles/",
        &format!("\"{}/profiles/", env!("CARGO_MANIFEST_DIR")),
    );
    std::fs::write(&p, text).unwrap();
    let scn = scenario::load(Path::new("models/scenarios/curve-entry-10deg.ron")).unwrap();
    build_vehicle(&p, &scn, true)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn refused(name: &str, from: &str, to: &str, field: &str) {
    let e = built_with(name, from, to).expect_err(name);
    assert!(
        e.contains(&format!("{name}.ron")) && e.contains(field),
        "{name}: {e}"
    );
}

#[test]
fn unchanged_copy_builds() {
    built_with("unchanged", "weight: 4054.0", "weight: 4054.0").unwrap();
}

#[test]
fn steering_gains_without_their_linkage_are_refused() {
    refused(
        "g-without-bending",
        "g: (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)",
        "g: (0.0, 0.0, 0.0, 0.1579, 0.0, 0.0)",
        "truck.steering.g",
    );
    refused(
        "h-without-shear",
        "h: (0.0, 0.0, 0.0)",
        "h: (0.1, 0.0, 0.0)",
        "truck.steering.h",
    );
    // with the linkage the same gain builds
    let r = built_with(
        "g-with-bending",
        "interaxle: (bending: 0.0, shear: 0.0),\n        steering: (g: (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),",
        "interaxle: (bending: 1000.0, shear: 0.0),\n        steering: (g: (0.0, 0.0, 0.0, 0.1579, 0.0, 0.0),",
    );
    assert!(r.is_ok(), "{r:?}");
}

#[test]
fn polach_with_spin_needs_an_ellipse_and_is_refused() {
    refused(
        "polach-spin",
        "creep_law: Heuristic",
        "creep_law: Polach((k_a: 1.0, k_s: 1.0, spin: true))",
        "wheelset.contact.creep_law",
    );
    built_with(
        "polach-no-spin",
        "creep_law: Heuristic",
        "creep_law: Polach((k_a: 1.0, k_s: 1.0, spin: false))",
    )
    .unwrap();
}

#[test]
fn bad_conical_geometry_and_negative_weight_are_refused() {
    let spec = "geometry: Spec(\"../profiles/aar-new-worn-rail.geometry.ron\")";
    refused(
        "negative-conicity",
        spec,
        "geometry: Conical(r0: 1.1667, a: 2.456, lambda: -0.05, flange: None)",
        "wheelset.contact.geometry.lambda",
    );
    refused(
        "flange-angle",
        spec,
        "geometry: Conical(r0: 1.1667, a: 2.456, lambda: 0.05, flange: Some((0.0267, 2.0, 0.03, 0.05)))",
        "wheelset.contact.geometry.flange.1",
    );
    refused(
        "negative-weight",
        "weight: 4054.0",
        "weight: -4054.0",
        "weight",
    );
}

#[test]
fn trucks_closer_than_a_wheelbase_are_refused() {
    refused(
        "trucks-overlap",
        "(name: \"truck2\", station: -23.75)",
        "(name: \"truck2\", station: 20.0)",
        "trucks[1].station",
    );
}
