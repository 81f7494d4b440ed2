//! The assembled linear stiffness of the conventional car against the legible terms of the
//! report's equations B-21 to B-33 (conventional truck: no interaxle or steering terms).

use dycurv_multibody::{Dir, JacobianMode, MbsSystem, SpeedProfile};
use dycurv_rail::track::Track;
use dycurv_rail::vehicle::{self, BuildOptions};
use std::path::Path;
use std::sync::Arc;

const FT: f64 = 0.3048;
const LBF: f64 = 4.4482216152605;

/// The car of `def` centred on tangent at 45 ft/s, cylindrical wheels: its linear stiffness
/// `K(row body, row direction, column body, column direction)` (minus the row coordinate's
/// mass times the derivative of its acceleration by the column coordinate), and its parts.
fn stiffness(
    def: &vehicle::VehicleDef,
    p: &Path,
) -> (
    impl Fn(usize, Dir, usize, Dir) -> f64,
    vehicle::VehicleParts,
) {
    // Cylindrical wheels (zero contact angle): the report's B-21..B-33 are the suspension
    // forces alone; with coned wheels the suspension's roll moments also shift load between
    // the wheels, whose lateral components through the contact angle couple in as well.
    let g: Arc<dyn dycurv_rail::wheel_rail_contact::WheelsetGeometry> =
        Arc::new(dycurv_rail::wheel_rail_contact::ConicalGeometry {
            r0: 14.0 / 12.0 * FT,
            a: 2.32 * FT,
            lambda: 0.0,
            flange: None,
        });
    let track = Arc::new(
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
        def,
        p,
        g,
        track,
        SpeedProfile::Constant(45.0 * FT),
        100.0,
        BuildOptions {
            locate_friction_kinks: true,
            gauge: None,
        },
    )
    .unwrap();
    let x0 = vehicle::centred_state(&m, &parts, 45.0 * FT);
    let mut sys = MbsSystem::new(m, JacobianMode::Dense);
    sys.model_mut().init_modes(0.0, &x0).unwrap();
    let jac = sys.jacobian_at(0.0, &x0).unwrap();
    let masses = sys.model().free_masses().to_vec();
    let nq = sys.model().nq();
    let index: Vec<Vec<Option<usize>>> = (0..sys.model().bodies().len())
        .map(|b| {
            [Dir::X, Dir::Y, Dir::Z, Dir::Roll, Dir::Pitch, Dir::Yaw]
                .iter()
                .map(|&d| sys.model().q_index(b, d))
                .collect()
        })
        .collect();
    let k = move |rb: usize, rd: Dir, cb: usize, cd: Dir| {
        let i = index[rb][rd.index()].unwrap();
        let j = index[cb][cd.index()].unwrap();
        -masses[i] * jac[(nq + i, j)]
    };
    (k, parts)
}

#[test]
fn conventional_car_stiffness_matches_appendix_b() {
    let p = Path::new("models/conventional-new-aar.ron");
    let def = vehicle::load(p).unwrap();
    let (k, parts) = stiffness(&def, p);
    // Table 2.1 (conventional, new wheels), SI
    let kpx = 1.35e5 * LBF / FT;
    let kpy = 7.5e5 * LBF / FT;
    let ksy = 19500.0 * LBF / FT;
    let ksz = 20400.0 * LBF / FT;
    let (b, dp, ls, ds, hcs) = (3.75 * FT, 1.92 * FT, 23.75 * FT, 3.71 * FT, 2.90 * FT);
    let (w1, f1, c) = (
        parts.wheelsets[0],
        parts.trucks[0],
        parts.carbody.expect("the report's car has a carbody"),
    );
    let check = |name: &str, got: f64, want: f64| {
        assert!(
            (got - want).abs() <= 1e-4 * want.abs(),
            "{name}: assembled {got:.6e} vs report {want:.6e}"
        );
    };
    // B-21, leading wheelset lateral: +2 k_py y_F, +2 b k_py psi_F
    check(
        "B-21 ws1.y / truck.y",
        -k(w1, Dir::Y, f1, Dir::Y),
        2.0 * kpy,
    );
    check(
        "B-21 ws1.y / truck.yaw",
        -k(w1, Dir::Y, f1, Dir::Yaw),
        2.0 * b * kpy,
    );
    // B-22, leading wheelset yaw: +2 d_p^2 k_px psi_F
    check(
        "B-22 ws1.yaw / truck.yaw",
        -k(w1, Dir::Yaw, f1, Dir::Yaw),
        2.0 * dp * dp * kpx,
    );
    // B-27, truck lateral: -(4 k_py + 2 k_sy) y_F, +2 k_sy y_c, +2 k_sy l_s psi_c (front truck)
    check(
        "B-27 truck.y / truck.y",
        k(f1, Dir::Y, f1, Dir::Y),
        4.0 * kpy + 2.0 * ksy,
    );
    check(
        "B-27 truck.y / carbody.y",
        -k(f1, Dir::Y, c, Dir::Y),
        2.0 * ksy,
    );
    check(
        "B-27 truck.y / carbody.yaw",
        -k(f1, Dir::Y, c, Dir::Yaw),
        2.0 * ksy * ls,
    );
    // B-28, truck yaw: -(4 d_p^2 k_px + 4 b^2 k_py) psi_F, +2 b k_py y_w1, +2 d_p^2 k_px psi_w1
    check(
        "B-28 truck.yaw / truck.yaw",
        k(f1, Dir::Yaw, f1, Dir::Yaw),
        4.0 * dp * dp * kpx + 4.0 * b * b * kpy,
    );
    check(
        "B-28 truck.yaw / ws1.y",
        -k(f1, Dir::Yaw, w1, Dir::Y),
        2.0 * b * kpy,
    );
    check(
        "B-28 truck.yaw / ws1.yaw",
        -k(f1, Dir::Yaw, w1, Dir::Yaw),
        2.0 * dp * dp * kpx,
    );
    // B-31, carbody lateral (both trucks): -4 k_sy y_c, -2 h_cs k_sy phi_c per truck
    check(
        "B-31 carbody.y / carbody.y",
        k(c, Dir::Y, c, Dir::Y),
        4.0 * ksy,
    );
    check(
        "B-31 carbody.y / carbody.roll",
        k(c, Dir::Y, c, Dir::Roll),
        4.0 * hcs * ksy,
    );
    // B-32, carbody yaw: -2 l_s^2 k_sy per truck
    check(
        "B-32 carbody.yaw / carbody.yaw",
        k(c, Dir::Yaw, c, Dir::Yaw),
        4.0 * ls * ls * ksy,
    );
    // B-33, carbody roll: -(2 k_sy h_cs^2 + 2 k_sz d_s^2) per truck
    check(
        "B-33 carbody.roll / carbody.roll",
        k(c, Dir::Roll, c, Dir::Roll),
        4.0 * (ksy * hcs * hcs + ksz * ds * ds),
    );
}

/// A secondary yaw spring (`yaw: SpringDamper(stiffness: K)`, in ft-lb/rad in the US file)
/// adds `K` to each truck frame's yaw stiffness, `-K` to its coupling with the carbody's yaw,
/// and `2 K` (two trucks) to the carbody's, against the same car with `yaw: Free`; nothing
/// else changes.
#[test]
fn secondary_yaw_spring_adds_its_stiffness_between_truck_and_carbody() {
    let p = Path::new("models/conventional-new-aar.ron");
    let mut def = vehicle::load(p).unwrap();
    def.truck.secondary.yaw = vehicle::SecondaryYawDef::Free;
    let (free, parts) = stiffness(&def, p);
    let k_ft = 2.0e5;
    def.truck.secondary.yaw = vehicle::SecondaryYawDef::SpringDamper {
        stiffness: k_ft,
        damping: 0.0,
    };
    let (spring, _) = stiffness(&def, p);
    let k_si = k_ft * LBF * FT;
    let (f1, f2, c, w1) = (
        parts.trucks[0],
        parts.trucks[1],
        parts.carbody.expect("the report's car has a carbody"),
        parts.wheelsets[0],
    );
    for (name, rb, rd, cb, cd, want) in [
        ("truck1 yaw", f1, Dir::Yaw, f1, Dir::Yaw, k_si),
        ("truck2 yaw", f2, Dir::Yaw, f2, Dir::Yaw, k_si),
        ("truck1 yaw / carbody yaw", f1, Dir::Yaw, c, Dir::Yaw, -k_si),
        ("carbody yaw", c, Dir::Yaw, c, Dir::Yaw, 2.0 * k_si),
        ("truck1 lateral", f1, Dir::Y, f1, Dir::Y, 0.0),
        ("ws1 yaw", w1, Dir::Yaw, w1, Dir::Yaw, 0.0),
    ] {
        let got = spring(rb, rd, cb, cd) - free(rb, rd, cb, cd);
        assert!(
            (got - want).abs() <= 1e-4 * k_si,
            "{name}: the spring adds {got:.6e}, expected {want:.6e}"
        );
    }
}
