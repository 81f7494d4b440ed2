//! `models/cooperrider-dytsi.ron`, the Cooperrider car of the DYTSI peer
//! (`/work/shared/reference/peers/dytsi/MODEL.md`) as a topology file: it builds, and its
//! static wheel loads are the weight shares.

mod common;

use common::steady_channel as channel;
use dycurv::simulation::steady::{solve_case, SteadySolution};
use std::path::Path;

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/cooperrider-dytsi.ron");

/// MODEL.md's masses (kg) and DYTSI's gravity (m/s^2), which the file uses.
const G: f64 = 9.81;
const M_CARBODY: f64 = 44388.0;
const M_FRAME: f64 = 2918.9;
const M_WHEELSET: f64 = 1022.0;

/// DYTSI's RSGEO table at y = 0 (MODEL.md section 3): the static normal force N0 (N) and the
/// contact angle delta (rad).
const TABLE_N0: f64 = 66661.2;
const TABLE_DELTA: f64 = 0.014223;

/// The car's static equilibrium on (practically) straight track, from the file.
fn static_state() -> SteadySolution {
    let case = common::at_rest_case();
    solve_case(Path::new(MODEL), &case).expect("the car's static equilibrium")
}

/// The car builds from its file, and each of its eight wheels carries an eighth of its total
/// weight, `(m_c + 2 m_f + 4 m_w) g / 8` = 66 602.3 N, within 0.1 % (the car is symmetric,
/// so the weight shares are equal).
///
/// Against DYTSI's table: the table's static normal force at y = 0, N0 = 66 661.2 N at a
/// contact angle of 0.014 223 rad, has a vertical share `N0 cos(delta)` = 66 654.5 N, 0.08 %
/// above the car's weight share. The table was computed for a slightly heavier wheel load
/// than MODEL.md's masses give (about 4.3 kg more per wheel with g = 9.81), so in DYTSI, whose
/// normal law is `N = N0 (1 + dq/q0)^1.5`, the static wheelsets sit a little above the table's
/// penetration q0 (by about `q0 * 2/3 * 0.08 %`, 0.04 micrometre): the table and the car agree
/// to the 0.1 % of this test, not exactly.
#[test]
fn static_wheel_loads_are_the_weight_shares_and_match_the_table() {
    let s = static_state();
    let share = (M_CARBODY + 2.0 * M_FRAME + 4.0 * M_WHEELSET) * G / 8.0;
    let table = TABLE_N0 * TABLE_DELTA.cos();
    for ws in ["ws1", "ws2", "ws3", "ws4"] {
        for side in ["left", "right"] {
            let v = channel(&s, &format!("{ws}.contact.{side}.vertical_force"));
            eprintln!(
                "{ws} {side}: {v:.1} N; weight share {share:.1} N ({:+.4} %), table N0 cos(delta) {table:.1} N ({:+.4} %)",
                100.0 * (v / share - 1.0),
                100.0 * (v / table - 1.0)
            );
            assert!(
                (v - share).abs() < 1e-3 * share,
                "{ws} {side} wheel load {v} N vs the weight share {share} N"
            );
            assert!(
                (v - table).abs() < 1e-3 * table,
                "{ws} {side} wheel load {v} N vs the table's {table} N"
            );
        }
    }
}
