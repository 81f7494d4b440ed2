//! Vehicles that exist only as topology files under `models/` (no Rust written for them),
//! each checked against physics stated independently of the code.

use dycurv::commands::CentrePlateLinear;
use dycurv::simulation::stability::modes_at;
use std::path::{Path, PathBuf};

mod common;

use common::steady_channel as channel;
use common::wickens::{bisect, Wickens};

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(name)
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

/// The steady state of `file` in a right-hand curve of radius `r` (m) at bank angle `phi`
/// (rad) and the speed of zero cant deficiency.
fn steady(file: &str, r: f64, phi: f64) -> dycurv::simulation::steady::SteadySolution {
    use dycurv::commands::CentrePlateArg;
    use dycurv::simulation::steady::{solve_case, SteadyCase};
    use dycurv_rail::track::{BankAxis, Hand};
    let case = SteadyCase {
        radius: r,
        hand: Hand::Right,
        speed: (dycurv_multibody::STANDARD_GRAVITY * r * phi)
            .sqrt()
            .max(1.0),
        superelevation: phi,
        bank_axis: BankAxis::CentreLine,
        centre_plate: CentrePlateArg::Zero,
        overrides: vec![],
    };
    solve_case(&model(file), &case).expect("steady state")
}

/// The wagon of `models/two-axle-wagon.ron` (SI), as the hand calculation uses it.
mod wagon {
    pub const G: f64 = dycurv_multibody::STANDARD_GRAVITY;
    pub const M_WS: f64 = 1200.0;
    pub const M_C: f64 = 20000.0;
    /// Half wheelbase and the centre of gravity's station ahead of the mid-point (m).
    pub const B: f64 = 4.5;
    pub const E: f64 = 0.5;
    pub const R0: f64 = 0.46;
    pub const A: f64 = 0.75;
    pub const LAMBDA: f64 = 0.2;
    /// Creep coefficient `f11 = f33` at the nominal load `N_STAR` (N).
    pub const F: f64 = 7.0e6;
    pub const N_STAR: f64 = 50000.0;
    pub const KY: f64 = 5.0e5;
    /// Yaw stiffness of the two axle guides, `2 k_x d^2`.
    pub const K_PSI: f64 = 2.0 * 5.0e7 * 1.0;

    /// Axle load of the front and rear wheelset (N): its weight and the carbody's share by the
    /// lever rule.
    pub fn axle_loads() -> [f64; 2] {
        [
            M_WS * G + M_C * G * (B + E) / (2.0 * B),
            M_WS * G + M_C * G * (B - E) / (2.0 * B),
        ]
    }
}

/// Static wheel loads of the two-axle wagon on (practically) straight track: each wheel
/// carries half its axle's load, the axle load being the wheelset's weight plus the carbody's
/// weight shared by the lever rule (front `(b + e) / 2b`, rear `(b - e) / 2b`).
#[test]
fn two_axle_wagon_static_wheel_loads_are_the_weight_shares() {
    let s = steady("two-axle-wagon.ron", 1.0e6, 0.0);
    let q = wagon::axle_loads();
    for (k, ws) in ["ws1", "ws2"].iter().enumerate() {
        for side in ["left", "right"] {
            let v = channel(&s, &format!("{ws}.contact.{side}.vertical_force"));
            let hand = q[k] / 2.0;
            eprintln!("{ws} {side}: {v:.1} N, hand {hand:.1} N");
            assert!(
                (v - hand).abs() < 1e-3 * hand,
                "{ws} {side} wheel load {v} N vs the weight share {hand} N"
            );
        }
    }
}

/// The linear steady-curving solution of the wagon, by hand: unknowns the wheelsets' lateral
/// offsets `y_i` and yaw angles `psi_i` relative to the track at their stations and the
/// carbody's `y_c`, `psi_c` at its own (`s_i = x_i - e` the wheelsets' stations from the
/// carbody's, `kappa` the curvature, zero cant deficiency so no lateral load). Deflections
/// across the suspension, with the track's versine and heading between stations:
/// `dy_i = y_i + kappa s_i^2 / 2 - y_c - s_i psi_c`, `dpsi_i = psi_i + kappa s_i - psi_c`.
///
/// - wheelset lateral: `c_s 2 f11_i psi_i - g_s Q_i (lambda / a) y_i - k_y dy_i = 0`
/// - wheelset yaw: `-2 f33_i a (lambda y_i / r0 + a kappa) - k_psi dpsi_i = 0`
/// - carbody lateral and yaw: `sum k_y dy_i = 0`, `sum (k_y s_i dy_i + k_psi dpsi_i) = 0`
///
/// The wheelset's lateral equation is the Newton-Euler balance of a wheelset whose height and
/// roll follow the contacts (knife-edge rails at `+-a`, contact angle `delta = atan lambda` in
/// the wheelset's frame, rolled by `phi = lambda y / a`): the normal forces carry its load and
/// hold its roll moment, so the lateral creep force `F` acting `r0` below the axle shifts load
/// between the wheels, and their normal forces' lateral components give
/// `c_s = 1 / (cos delta (1 - r0 lambda / a))`; the centre's offset `y` from the contact
/// points shifts load by `Q y / (a - r0 lambda)`, and the roll tilts the normals by `phi`,
/// which together give the gravitational stiffness `g_s Q lambda / a` with
/// `g_s = 1 / (1 - r0 lambda / a) + 1`. Creep coefficients at each wheel's normal load
/// `N_i = Q_i / (2 cos delta)`, `f11 ~ N^(2/3)`, `f33 ~ N` (the file's `ReportA24`).
fn wagon_hand_solution(kappa: f64) -> [f64; 6] {
    use wagon::*;
    let delta = LAMBDA.atan();
    let cs = 1.0 / (delta.cos() * (1.0 - R0 * LAMBDA / A));
    let gs = 1.0 / (1.0 - R0 * LAMBDA / A) + 1.0;
    let q = axle_loads();
    let s = [B - E, -B - E];
    let mut m = [[0.0; 6]; 6];
    let mut rhs = [0.0; 6];
    for i in 0..2 {
        let n = q[i] / (2.0 * delta.cos());
        let f11 = F * (n / N_STAR).powf(2.0 / 3.0);
        let f33 = F * (n / N_STAR);
        let (iy, ip) = (2 * i, 2 * i + 1);
        // wheelset lateral
        m[iy][ip] += 2.0 * f11 * cs;
        m[iy][iy] += -gs * q[i] * LAMBDA / A - KY;
        m[iy][4] += KY;
        m[iy][5] += KY * s[i];
        rhs[iy] += KY * kappa * s[i] * s[i] / 2.0;
        // wheelset yaw
        m[ip][iy] += -2.0 * f33 * A * LAMBDA / R0;
        m[ip][ip] += -K_PSI;
        m[ip][5] += K_PSI;
        rhs[ip] += 2.0 * f33 * A * A * kappa + K_PSI * kappa * s[i];
        // carbody lateral
        m[4][iy] += KY;
        m[4][4] -= KY;
        m[4][5] -= KY * s[i];
        rhs[4] -= KY * kappa * s[i] * s[i] / 2.0;
        // carbody yaw
        m[5][iy] += KY * s[i];
        m[5][4] -= KY * s[i];
        m[5][5] -= KY * s[i] * s[i] + K_PSI;
        m[5][ip] += K_PSI;
        rhs[5] -= KY * kappa * s[i].powi(3) / 2.0 + K_PSI * kappa * s[i];
    }
    gauss(m, rhs)
}

/// The solution of `m x = b` (LU with partial pivoting, nalgebra).
fn gauss<const N: usize>(m: [[f64; N]; N], b: [f64; N]) -> [f64; N] {
    let a = nalgebra::DMatrix::<f64>::from_fn(N, N, |i, j| m[i][j]);
    let x = a
        .lu()
        .solve(&nalgebra::DVector::<f64>::from_column_slice(&b))
        .expect("the hand system is regular");
    std::array::from_fn(|i| x[i])
}

/// Steady curving of the two-axle wagon in a 3000 m right-hand curve at zero cant deficiency:
/// the wheelsets' lateral offsets and angles of attack from `dycurv steady`'s solver equal the
/// hand solution ([`wagon_hand_solution`]) within 2 %.
#[test]
fn two_axle_wagon_steady_curving_is_the_hand_solution() {
    let r = 3000.0;
    let s = steady("two-axle-wagon.ron", r, 0.02);
    // a right-hand curve: kappa < 0, the left rail outer
    let hand = wagon_hand_solution(-1.0 / r);
    for (k, w) in s.wheelsets.iter().enumerate() {
        let (y, psi) = (s.outer_sign * hand[2 * k], s.outer_sign * hand[2 * k + 1]);
        eprintln!(
            "{}: offset {:.4} mm (hand {:.4}), angle of attack {:.4e} rad (hand {psi:.4e})",
            w.name,
            1e3 * w.lateral_excursion,
            1e3 * y,
            w.angle_of_attack
        );
        assert!(
            (w.lateral_excursion - y).abs() < 0.02 * y.abs(),
            "{}: offset {} m vs hand {y} m",
            w.name,
            w.lateral_excursion
        );
        assert!(
            (w.angle_of_attack - psi).abs() < 0.02 * psi.abs(),
            "{}: angle of attack {} rad vs hand {psi} rad",
            w.name,
            w.angle_of_attack
        );
    }
}

/// Every vehicle that exists only as a topology file runs end to end through `run`,
/// `steady`, `stability` and `batch` (exit 0, the summary written).
#[test]
fn topology_files_run_end_to_end() {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("new_vehicles");
    let _ = std::fs::remove_dir_all(&tmp);
    // the vehicles without flanges on the gentle curve, those with them on the baseline entry
    for (m, scenario, radius) in [
        (
            "single-wheelset",
            "models/scenarios/curve-entry-3000m.ron",
            "3000",
        ),
        (
            "two-axle-wagon",
            "models/scenarios/curve-entry-3000m.ron",
            "3000",
        ),
        (
            "bogie-car-vertical",
            "models/scenarios/curve-entry-10deg.ron",
            "175",
        ),
        (
            "three-axle-bogie-car",
            "models/scenarios/curve-entry-3000m.ron",
            "3000",
        ),
    ] {
        let file = format!("models/{m}.ron");
        let out = |what: &str| tmp.join(format!("{m}-{what}")).display().to_string();
        let commands: Vec<Vec<String>> = vec![
            vec![
                "run".into(),
                file.clone(),
                "--scenario".into(),
                scenario.into(),
                "--out".into(),
                out("run"),
            ],
            vec![
                "steady".into(),
                file.clone(),
                "--radius".into(),
                radius.into(),
                "--cant-deficiency".into(),
                "0".into(),
                "--superelevation".into(),
                "0.02rad".into(),
                "--out".into(),
                out("steady"),
            ],
            vec![
                "stability".into(),
                file.clone(),
                "--speeds".into(),
                "50,100".into(),
                "--out".into(),
                out("stability"),
            ],
            vec![
                "batch".into(),
                file.clone(),
                "--scenarios".into(),
                scenario.into(),
                "--summary-only".into(),
                "--out".into(),
                out("batch"),
            ],
        ];
        for args in commands {
            let o = std::process::Command::new(env!("CARGO_BIN_EXE_dycurv"))
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .env("CI", "true")
                .args(&args)
                .output()
                .expect("dycurv runs");
            assert!(
                o.status.success(),
                "dycurv {}: {}",
                args.join(" "),
                String::from_utf8_lossy(&o.stderr)
            );
            assert!(
                Path::new(args.last().unwrap())
                    .join("manifest.json")
                    .is_file(),
                "dycurv {}: no manifest",
                args.join(" ")
            );
        }
    }
}

/// Damped frequencies (Hz) of the two-mass system `M q'' + C q' + K q = 0` (2 x 2), from the
/// eigenvalues of its first-order form, the oscillatory ones in increasing order.
fn two_mass_frequencies(m: [f64; 2], k: [[f64; 2]; 2], c: [[f64; 2]; 2]) -> Vec<f64> {
    let mut a = nalgebra::Matrix4::<f64>::zeros();
    a[(0, 2)] = 1.0;
    a[(1, 3)] = 1.0;
    for i in 0..2 {
        for j in 0..2 {
            a[(2 + i, j)] = -k[i][j] / m[i];
            a[(2 + i, 2 + j)] = -c[i][j] / m[i];
        }
    }
    let mut f: Vec<f64> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 0.0)
        .map(|l| l.im / (2.0 * std::f64::consts::PI))
        .collect();
    f.sort_by(f64::total_cmp);
    f
}

/// `models/bogie-car-vertical.ron`: its bounce and pitch modes, from the file through
/// `dycurv stability`'s linearisation on straight track, have the damped frequencies of the
/// two-mass formulas within 1 %:
/// - carbody bounce with the frames bouncing in phase: masses `M_c` and `2 m_f`, stiffness
///   `4 k_sz` across the secondary (two bogies, two sides) and `8 k_pz` under the frames
///   (two bogies, four axle boxes), damping likewise;
/// - carbody pitch with the frames bouncing in antiphase, in the coordinates `L theta` and
///   `u` (`L` the bogie half-spacing): masses `J_c / L^2` and `2 m_f`, the same stiffnesses;
/// - frame pitch (one degree of freedom): `J_f theta'' = -(4 k_pz b^2 + 4 k_px h_tp^2) theta`
///   (the vertical springs at `+-b`, the longitudinal ones `h_tp` below the frame's centre of
///   mass), damping `4 c_pz b^2 + 4 c_px h_tp^2`.
///
/// Lateral and vertical motions decouple on straight track (the car is symmetric).
#[test]
fn bogie_car_bounce_and_pitch_frequencies_are_the_two_mass_formulas() {
    let (ksz, csz) = (297715.6, 5000.0);
    let (kpz, cpz) = (1.0e6, 2000.0);
    let (kpx, cpx, htp) = (1970176.9, 8376.9, 0.158496);
    let (mc, jc, l) = (31837.648, 1214812.9, 7.239);
    let (mf, jf, b) = (2130.5234, 1580.8837, 1.143);
    let ks = [[4.0 * ksz, -4.0 * ksz], [-4.0 * ksz, 4.0 * ksz + 8.0 * kpz]];
    let cs = [[4.0 * csz, -4.0 * csz], [-4.0 * csz, 4.0 * csz + 8.0 * cpz]];
    let bounce = two_mass_frequencies([mc, 2.0 * mf], ks, cs);
    let kp = [[4.0 * ksz, 4.0 * ksz], [4.0 * ksz, 4.0 * ksz + 8.0 * kpz]];
    let cp = [[4.0 * csz, 4.0 * csz], [4.0 * csz, 4.0 * csz + 8.0 * cpz]];
    let pitch = two_mass_frequencies([jc / (l * l), 2.0 * mf], kp, cp);
    let k = 4.0 * kpz * b * b + 4.0 * kpx * htp * htp;
    let c = 4.0 * cpz * b * b + 4.0 * cpx * htp * htp;
    let zeta = c / (2.0 * (k * jf).sqrt());
    let frame_pitch = (k / jf).sqrt() * (1.0 - zeta * zeta).sqrt() / (2.0 * std::f64::consts::PI);
    let modes = modes_at(
        &model("bogie-car-vertical.ron"),
        5.0,
        CentrePlateLinear::Sliding,
        &[],
    )
    .expect("linearised");
    // (closed form, the state that must dominate the model's mode)
    let expected = [
        (bounce[0], "carbody.z"),
        (bounce[1], "truck"),
        (pitch[0], "carbody.pitch"),
        (pitch[1], "truck"),
        (frame_pitch, "truck1.pitch"),
    ];
    for (f, state) in expected {
        let m = modes
            .modes
            .iter()
            .filter(|m| m.im > 0.0 && m.dominant.iter().take(2).any(|d| d.0.starts_with(state)))
            .min_by(|a, b| {
                (a.frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.frequency_hz - f).abs())
            })
            .unwrap_or_else(|| panic!("no mode dominated by {state}"));
        eprintln!(
            "{state}: model {:.4} Hz, two-mass {f:.4} Hz",
            m.frequency_hz
        );
        assert!(
            (m.frequency_hz - f).abs() < 0.01 * f,
            "{state}: {} Hz vs the two-mass formula's {f} Hz",
            m.frequency_hz
        );
    }
}

/// `models/three-axle-bogie-car.ron`, statics: on (practically) straight track each bogie
/// frame sinks by `s` and pitches by `t` on its three axles' vertical springs (per axle
/// `K_o` outer, `K_m = K_o / 2` middle, at `x = +-b, 0`), a statically indeterminate support:
/// `sum F_i = W_b` (the frame's weight and half the carbody's) and
/// `sum F_i x_i = W_c / 2 e_s` (the secondary `e_s` ahead of the frame's centre), with
/// `F_i = K_i (s + x_i t)` and the pitch also held by the longitudinal springs `h` below the
/// frame's centre of mass: `t = (W_c / 2) e_s / (2 K_o b^2 + sum k_x h^2)`. Each axle's two
/// wheels then carry its wheelset's weight and `F_i`.
#[test]
fn three_axle_bogie_load_distribution_is_the_hand_solution() {
    let g = dycurv_multibody::STANDARD_GRAVITY;
    let (m_ws, m_f, m_c) = (2000.0, 5000.0, 60000.0);
    let (ko, km, b, e_s) = (2.0e6, 1.0e6, 2.0, 0.3);
    let k_theta = 2.0 * ko * b * b + (4.0 * 5.0e6 + 2.0 * 1.0e4) * 0.2 * 0.2;
    let w_b = m_f * g + m_c * g / 2.0;
    let sag = w_b / (2.0 * ko + km);
    let t = m_c * g / 2.0 * e_s / k_theta;
    let s = steady("three-axle-bogie-car.ron", 1.0e6, 0.0);
    // front bogie lead, mid, trail; the rear bogie mirrored (its secondary behind its centre)
    let spring = [ko * (sag + b * t), km * sag, ko * (sag - b * t)];
    let hand = [0, 1, 2, 2, 1, 0].map(|i| m_ws * g + spring[i]);
    for (k, q) in hand.iter().enumerate() {
        let ws = format!("ws{}", k + 1);
        let axle = channel(&s, &format!("{ws}.contact.left.vertical_force"))
            + channel(&s, &format!("{ws}.contact.right.vertical_force"));
        eprintln!("{ws}: axle load {axle:.1} N, hand {q:.1} N");
        assert!(
            (axle - q).abs() < 1e-3 * q,
            "{ws}: axle load {axle} N vs hand {q} N"
        );
    }
}

/// `models/three-axle-bogie-car.ron`, the middle axle's lateral play: within its bump stops it
/// has no lateral spring and only soft yaw guides, so in a 1000 m curve at (nearly) zero speed
/// it takes the offset of pure rolling, `y = a r0 / (lambda R)` towards the outer rail, within
/// 1 %, its stop free (no force, the deflection inside the 10 mm clearance).
#[test]
fn three_axle_bogie_middle_axle_uses_its_lateral_play() {
    let r = 1000.0;
    let s = steady("three-axle-bogie-car.ron", r, 0.0);
    let pure_rolling = 0.75 * 0.46 / (0.2 * r);
    for mid in ["ws2", "ws5"] {
        let w = s.wheelsets.iter().find(|w| w.name == mid).unwrap();
        let force = channel(&s, &format!("{mid}.lateral_stop.force"));
        let play = channel(&s, &format!("{mid}.lateral_stop.deflection"));
        eprintln!(
            "{mid}: offset {:.4} mm (pure rolling {:.4} mm), stop deflection {:.3} mm, force {force} N",
            1e3 * w.lateral_excursion,
            1e3 * pure_rolling,
            1e3 * play
        );
        assert!(
            (w.lateral_excursion - pure_rolling).abs() < 0.01 * pure_rolling,
            "{mid}: offset {} m vs pure rolling {pure_rolling} m",
            w.lateral_excursion
        );
        assert!(force == 0.0 && play.abs() < 0.01, "{mid}: stop engaged");
    }
}
