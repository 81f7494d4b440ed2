//! `VehicleParts` records where each wheelset's contact element sits among the model's
//! constraint elements. With stick-slip centre plates (`SpringSlider`), the plates are
//! constraint elements too and are added before the contacts, so the contact indices must
//! count them: an index counted among the contacts alone points at a centre plate.

use dycurv_multibody::SpeedProfile;
use dycurv_rail::track::{BankAxis, Section, Track, TrackSpec};
use dycurv_rail::vehicle::{self, BuildOptions, SecondaryYawDef, VehicleParts};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn build(slider: bool) -> (dycurv_multibody::Model, VehicleParts) {
    let path = repo().join("models/conventional-new-aar.ron");
    let mut def = vehicle::load(&path).unwrap();
    if slider {
        def.truck.secondary.yaw = SecondaryYawDef::SpringSlider {
            breakaway: 7500.0,
            stiffness: 5.0e6,
            damping: 3.0e4,
        };
    }
    let geometry = vehicle::contact_geometry(&def, &path).unwrap();
    let track = Arc::new(
        Track::new(TrackSpec {
            sections: vec![Section::Tangent { length: 100.0 }],
            bank_axis: BankAxis::CentreLine,
            alignment: None,
            cross_level: None,
            gauge: None,
        })
        .unwrap(),
    );
    vehicle::build(
        &def,
        &path,
        geometry,
        track,
        SpeedProfile::Constant(13.7),
        0.0,
        BuildOptions {
            locate_friction_kinks: true,
            gauge: None,
        },
    )
    .unwrap()
}

/// Each recorded index names the contact element of its own wheelset (the element that
/// carries that wheelset's body), with and without constraint elements ahead of it; setting a
/// contact mode through the recorded index changes that wheelset's contact and nothing else.
#[test]
fn contact_indices_point_at_each_wheelsets_contact_with_stick_slip_plates() {
    for slider in [false, true] {
        let (mut model, parts) = build(slider);
        let n_plates = (0..model.n_constraints())
            .filter(|&i| model.constraint(i).name().ends_with(".centre_plate"))
            .count();
        assert_eq!(n_plates, if slider { 2 } else { 0 });
        assert_eq!(parts.contacts.len(), parts.wheelsets.len());
        for (k, &ci) in parts.contacts.iter().enumerate() {
            let ws_name = &model.bodies()[parts.wheelsets[k]].def.name;
            assert_eq!(
                model.constraint(ci).name(),
                format!("{ws_name}.contact"),
                "wheelset {k} (slider plates: {slider})"
            );
        }
        // a mode set through the index shows on that wheelset's contact alone
        let x = vehicle::centred_state(&model, &parts, 13.7);
        model.init_modes(0.0, &x).unwrap();
        let (f0, c0) = model.modes();
        for (k, &ci) in parts.contacts.iter().enumerate() {
            let mut c = c0.clone();
            c[ci] = 2; // left wheel on its flange only
            model.set_modes(&f0, &c);
            assert_eq!(model.constraint_mode(ci), 2);
            for (j, &cj) in parts.contacts.iter().enumerate() {
                if j != k {
                    assert_eq!(model.constraint_mode(cj), c0[cj]);
                }
            }
        }
    }
}
