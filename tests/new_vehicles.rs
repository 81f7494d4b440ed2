//! Vehicles that exist only as topology files under `models/` (no Rust written for them),
//! each checked against physics stated independently of the code.

use dycurv::commands::CentrePlateLinear;
use dycurv::simulation::stability::modes_at;
use std::path::{Path, PathBuf};

mod common;
use common::wickens::{bisect, Wickens};

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models").join(name)
}

/// `models/single-wheelset.ron`: its linear critical speed, from the file through
/// `dycurv stability`'s linearisation, equals the Routh-Hurwitz condition of the Wickens
/// equations for the file's values within 1 %.
#[test]
fn single_wheelset_file_critical_speed_is_routh_hurwitz() {
    let classical = Wickens {
        m: 1500.0,
        iz: 700.0,
        f: 7.0e6,
        ky: 1.0e6,
        kx: 5.0e5,
        d: 1.0,
        r0: 0.46,
        a: 0.75,
        lambda: 0.05,
    };
    let v_rh = classical.critical_speed();
    let path = model("single-wheelset.ron");
    let max_re = |v: f64| {
        let modes = modes_at(&path, v, CentrePlateLinear::Sliding, &[]).expect("linearised");
        modes
            .modes
            .iter()
            .filter(|m| m.im > 0.0 && m.frequency_hz < 30.0)
            .map(|m| m.re)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let v_file = bisect(0.8 * v_rh, 1.25 * v_rh, |v| max_re(v) < 0.0);
    eprintln!("single wheelset: file {v_file:.3} m/s, Routh-Hurwitz {v_rh:.3} m/s");
    assert!(
        (v_file - v_rh).abs() < 0.01 * v_rh,
        "critical speed from the file {v_file} m/s vs Routh-Hurwitz {v_rh} m/s"
    );
}
