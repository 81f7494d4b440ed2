//! `models/cooperrider-dytsi-table.ron`: DYTSI's Cooperrider car on DYTSI's own contact table
//! (`../shared/reference/peers/dytsi/RSGEO.dat`, read, not copied), solving DYTSI's contact
//! equations. Its figures are held against those of the DYTSI peer measured by
//! `benches/dytsi/compare.sh` (README, "Side by side with DYTSI"). Every test is skipped,
//! saying so, where the peer's reference folder is not beside the checkout.

mod common;

use common::steady_channel as channel;
use common::{dycurv, scratch, text};
use dycurv::simulation::steady::solve_case;
use std::path::Path;

const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/models/cooperrider-dytsi-table.ron"
);
const TABLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../shared/reference/peers/dytsi/RSGEO.dat"
);

/// Whether the DYTSI peer's table is there (else the test says why it is skipped).
fn table_present(test: &str) -> bool {
    let ok = Path::new(TABLE).exists();
    if !ok {
        eprintln!("{test}: skipped, no DYTSI table at {TABLE}");
    }
    ok
}

/// The car builds from its file, and at rest every wheel's load is the table's static load
/// within 0.1 %: the vertical force on each wheel, `N cos(delta) + F_y sin(delta)` (the
/// spin-creep force in the contact plane has a vertical share of 22 N), equals the car's
/// weight share, 66 602.3 N with DYTSI's masses and g = 9.81, to 1e-4, and the table's own
/// `N0 cos(delta)` at y = 0 (MODEL.md section 3: N0 = 66 661.2 N, delta = 0.014223 rad),
/// 66 654.5 N, within 0.1 % (it is 0.08 % above: the table was computed for a slightly
/// heavier wheel than MODEL.md's masses give). The normal force itself is printed.
#[test]
fn static_wheel_loads_are_the_tables() {
    if !table_present("static_wheel_loads_are_the_tables") {
        return;
    }
    let case = common::at_rest_case();
    let s = solve_case(Path::new(MODEL), &case).expect("the car's static equilibrium");
    let table = 66661.2 * 0.014223f64.cos();
    let share = (44388.0 + 2.0 * 2918.9 + 4.0 * 1022.0) * 9.81 / 8.0;
    for ws in ["ws1", "ws2", "ws3", "ws4"] {
        for side in ["left", "right"] {
            let q = channel(&s, &format!("{ws}.contact.{side}.vertical_force"));
            let n = channel(&s, &format!("{ws}.contact.{side}.normal_tread"));
            eprintln!(
                "{ws} {side}: wheel load {q:.1} N ({:+.4} % of the table's, {:+.4} % of the weight share), normal force {n:.1} N",
                100.0 * (q / table - 1.0),
                100.0 * (q / share - 1.0)
            );
            assert!(
                (q / table - 1.0).abs() < 1e-3,
                "{ws} {side}: {q} N vs {table} N"
            );
            assert!(
                (q / share - 1.0).abs() < 1e-4,
                "{ws} {side}: {q} N vs {share} N"
            );
        }
    }
}

/// The linear critical speed stays where the comparison with DYTSI found it
/// (`benches/dytsi/compare.sh`, 2026-12-22): dycurv 109.39 m/s at 4.708 Hz, against DYTSI's
/// own Jacobian 108.99 m/s at 4.694 Hz (+0.36 %), and against DYTSI with its gyroscopic,
/// pitch-inertia and roll-lever terms corrected 109.36 m/s at 4.706 Hz (+0.03 %). Asserted:
/// within 0.1 % of 109.39 m/s, and within the 0.5 % of DYTSI's 108.99 m/s.
#[test]
fn linear_critical_speed_stays_where_the_dytsi_comparison_found_it() {
    if !table_present("linear_critical_speed_stays_where_the_dytsi_comparison_found_it") {
        return;
    }
    let out = scratch("linear");
    let o = dycurv(&[
        "stability",
        MODEL,
        "--speeds",
        "108.5,109,109.5,110m/s",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("stability.json")).unwrap())
            .unwrap();
    let v = json["critical_speed_m_per_s"].as_f64().expect("a crossing");
    let f = json["critical_mode"]["frequency_hz"].as_f64().unwrap();
    eprintln!("linear critical speed {v:.3} m/s at {f:.4} Hz");
    assert!((v / 109.39 - 1.0).abs() < 1e-3, "{v} m/s");
    assert!(
        (v / 108.99 - 1.0).abs() < 5e-3,
        "{v} m/s against DYTSI's 108.99"
    );
    assert!(
        (f / 4.694 - 1.0).abs() < 5e-3,
        "{f} Hz against DYTSI's 4.694"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// DYTSI's transient example (`models/scenarios/dytsi-transient-40ms.ron`: 40 m/s, LL 0.1 mm
/// and TL 8 mm): the trailing bogie's leading wheelset (ws3) follows DYTSI's history within
/// the 2 % of the largest amplitude (8 mm). The samples are DYTSI's own output of the
/// comparison (`benches/dytsi/compare.sh`, DYTSI 8c3d600, `sdirkNT1`, abs 1e-8), where the
/// largest difference over the 10 s was 0.038 mm (0.48 %).
#[test]
fn the_transient_follows_dytsis() {
    if !table_present("the_transient_follows_dytsis") {
        return;
    }
    let out = scratch("transient");
    let o = dycurv(&[
        "run",
        MODEL,
        "--scenario",
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/scenarios/dytsi-transient-40ms.ron"
        ),
        "--set",
        "scenario.rtol=1e-8",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let mut r = csv::Reader::from_path(out.join("history.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (it, iy) = (col("t [s]"), col("ws3.y [mm]"));
    let rows: Vec<(f64, f64)> = r
        .records()
        .map(|x| {
            let x = x.unwrap();
            (x[it].parse().unwrap(), x[iy].parse().unwrap())
        })
        .collect();
    let at = |t: f64| {
        let k = rows.partition_point(|p| p.0 < t).clamp(1, rows.len() - 1);
        let ((t0, y0), (t1, y1)) = (rows[k - 1], rows[k]);
        y0 + (y1 - y0) * (t - t0) / (t1 - t0)
    };
    // (t [s], DYTSI's ws3 lateral displacement [mm])
    let dytsi = [
        (0.250_053_5, -2.071_571),
        (0.500_044_1, 1.526_421),
        (1.000_059_8, 0.156_925),
        (1.500_010_5, -0.465_464),
        (2.000_018_4, -0.539_939),
        (3.000_041_7, -0.214_205),
    ];
    for (t, y) in dytsi {
        let ours = at(t);
        eprintln!("t = {t:.3} s: dycurv {ours:.4} mm, DYTSI {y:.4} mm");
        assert!(
            (ours - y).abs() < 0.02 * 8.0,
            "t = {t} s: {ours} mm vs DYTSI's {y} mm"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// `dycurv stability --nonlinear --speed-step` traces the down branch of the hunting limit
/// cycle from 130 m/s the way DYTSI's bifurcation driver does (10 s per speed, each from the
/// last state, the start every wheelset at 5 mm): at 125 and 120 m/s each wheelset's
/// amplitude is within 5 % of DYTSI's on the same continuation (`benches/dytsi/compare.sh`;
/// measured there: -3.7 to -1.0 %), and the files of the diagram are written.
#[test]
fn the_continuation_follows_dytsis_limit_cycle() {
    if !table_present("the_continuation_follows_dytsis_limit_cycle") {
        return;
    }
    let out = scratch("continuation");
    let o = dycurv(&[
        "stability",
        MODEL,
        "--speeds",
        "120,130m/s",
        "--nonlinear",
        "--speed-step",
        "5m/s",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for f in [
        "bifurcation.csv",
        "bifurcation.json",
        "bifurcation.png",
        "bifurcation.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bifurcation.json")).unwrap())
            .unwrap();
    let down = json["branches"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["branch"] == "down")
        .expect("a down branch");
    // DYTSI's amplitudes (m) of ws1..ws4 over the last 2 s of the dwell
    let dytsi = [
        (125.0, [4.005e-3, 3.892e-3, 4.674e-3, 4.753e-3]),
        (120.0, [4.207e-3, 4.078e-3, 4.749e-3, 4.768e-3]),
    ];
    for (v, a) in dytsi {
        let p = down["points"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| (p["speed_m_per_s"].as_f64().unwrap() - v).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no point at {v} m/s"));
        for (k, d) in a.iter().enumerate() {
            let y = p["amplitudes_m"][k].as_f64().unwrap();
            eprintln!(
                "{v} m/s ws{}: {:.3} mm, DYTSI {:.3} mm",
                k + 1,
                y * 1e3,
                d * 1e3
            );
            assert!(
                (y / d - 1.0).abs() < 0.05,
                "{v} m/s ws{}: {y} vs {d}",
                k + 1
            );
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}
