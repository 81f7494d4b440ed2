//! Profile tests: file format and its errors, SIMPACK reader, shipped profiles against their
//! defining geometry and against the reference SIMPACK files in `../shared/profiles`.

use std::path::{Path, PathBuf};

use dycurv_rail::profile::{standard, LengthUnit, Profile, ProfileError, ProfileKind};
use dycurv_rail::simpack;

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped() -> Vec<(&'static str, Profile, LengthUnit, usize)> {
    vec![
        ("s1002.profile", standard::s1002(), LengthUnit::Mm, 9),
        ("uic60.profile", standard::uic60(), LengthUnit::Mm, 9),
        (
            "aar-1in20-new.profile",
            standard::aar_1in20(&Default::default()).unwrap(),
            LengthUnit::In,
            10,
        ),
        (
            "heumann.profile",
            standard::heumann(&Default::default()).unwrap(),
            LengthUnit::In,
            10,
        ),
        (
            "heumann-2025.profile",
            standard::heumann(&standard::Heumann::v2025()).unwrap(),
            LengthUnit::In,
            10,
        ),
        (
            "worn-rail.profile",
            standard::worn_rail(&Default::default()).unwrap(),
            LengthUnit::In,
            10,
        ),
    ]
}

/// Writes the shipped profile files from the constructors (run explicitly:
/// `cargo test -p dycurv-rail --test profiles -- --ignored regenerate`).
#[test]
#[ignore]
fn regenerate_shipped_profiles() {
    let dir = repo_root().join("profiles");
    for (name, p, unit, dec) in shipped() {
        std::fs::write(dir.join(name), p.to_native_string(unit, dec)).unwrap();
    }
}

#[test]
fn shipped_profiles_match_their_construction() {
    for (name, p, _, _) in shipped() {
        let f = Profile::load(repo_root().join("profiles").join(name)).unwrap();
        assert_eq!(f.kind(), p.kind(), "{name}");
        assert_eq!(f.len(), p.len(), "{name}");
        for ((y1, z1), (y2, z2)) in f.points().zip(p.points()) {
            assert!(
                (y1 - y2).abs() < 1e-9 && (z1 - z2).abs() < 1e-9,
                "{name}: ({y1},{z1}) vs ({y2},{z2})"
            );
        }
        assert!(!f.description().is_empty(), "{name} says how it was built");
    }
}

/// S1002 closed-form landmarks of EN 13715: tape circle at (0, 0), flange height 28 mm at the
/// tip centre y = -55 (G arc R12 around (-55, 16)), flange thickness 32.5 mm measured 10 mm
/// below the tape circle from the flange back at -70.
#[test]
fn s1002_landmarks() {
    let p = standard::s1002();
    assert!(p.z_at(0.0).unwrap().abs() < 1e-9);
    assert!((p.z_at(-0.055).unwrap() + 0.028).abs() < 1e-7);
    // Flange face point at z = -10 mm on the tread side of the flange.
    let (mut lo, mut hi) = (-0.045, -0.030);
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if p.z_at(m).unwrap() < -0.010 {
            lo = m
        } else {
            hi = m
        }
    }
    let thickness = 0.5 * (lo + hi) - (-0.070);
    assert!(
        (thickness - 0.0325).abs() < 2e-5,
        "flange thickness {thickness}"
    );
}

/// UIC60 landmark: head width 72 mm between the ends of the R13 arcs.
#[test]
fn uic60_head_width() {
    let p = standard::uic60();
    // Width at 14.3 mm below the crown (where the 1:20 flanks start) is 72 mm within the flank slope.
    let z = -0.0143;
    let find = |mut lo: f64, mut hi: f64| {
        for _ in 0..100 {
            let m = 0.5 * (lo + hi);
            let above = p.z_at(m).unwrap() > z;
            if (lo < 0.0) == above {
                hi = m
            } else {
                lo = m
            }
        }
        0.5 * (lo + hi)
    };
    let w = find(0.0, 0.0365) - find(-0.0365, 0.0);
    assert!((w - 0.072).abs() < 2e-4, "head width {w}");
}

fn write_tmp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dycurv-profile-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const GOOD: &str = "kind: wheel\nunits: mm\ny_positive: field_side\nz_positive: up\ndescription: test\npoints:\n-2 -1\n-1 -0.5\n0 0\n1 0.05\n2 0.1\nend\n";

#[test]
fn native_format_round_trip_and_conventions() {
    let p = Profile::load(write_tmp("good.profile", GOOD)).unwrap();
    assert_eq!(p.kind(), ProfileKind::Wheel);
    assert!((p.y_min() + 0.002).abs() < 1e-15 && (p.z_at(0.001).unwrap() - 5e-5).abs() < 1e-12);
    // Same profile given gauge-side positive and z down, in inches, points reversed.
    let flipped = format!(
        "kind: wheel\nunits: in\ny_positive: gauge_side\nz_positive: down\ndescription: test\npoints:\n{}end\n",
        [(2.0, 0.1), (1.0, 0.05), (0.0, 0.0), (-1.0, -0.5), (-2.0, -1.0)]
            .iter()
            .map(|(y, z)| format!("{} {}\n", -y / 25.4, -z / 25.4))
            .collect::<String>()
    );
    let q = Profile::parse_native(&flipped, "flipped").unwrap();
    for ((y1, z1), (y2, z2)) in p.points().zip(q.points()) {
        assert!((y1 - y2).abs() < 1e-15 && (z1 - z2).abs() < 1e-15);
    }
    let text = p.to_native_string(LengthUnit::Mm, 9);
    let r = Profile::parse_native(&text, "rt").unwrap();
    assert_eq!(
        p.points().collect::<Vec<_>>(),
        r.points().collect::<Vec<_>>()
    );
}

fn err_of(text: &str) -> ProfileError {
    Profile::parse_native(text, "bad.profile").unwrap_err()
}

#[test]
fn bad_profiles_give_named_errors() {
    // Non-monotone lateral coordinate: line 9.
    let e = err_of(&GOOD.replace("1 0.05\n", "-1.5 0.05\n"));
    assert!(
        matches!(e, ProfileError::NonMonotone { line: 10, .. }),
        "{e}"
    );
    assert!(
        e.to_string().contains("bad.profile:10") && e.to_string().contains("`y`"),
        "{e}"
    );
    // Duplicate point.
    let e = err_of(&GOOD.replace("0 0\n", "0 0\n0 0\n"));
    assert!(
        matches!(e, ProfileError::DuplicatePoint { line: 10, .. }),
        "{e}"
    );
    // Units missing.
    let e = err_of(&GOOD.replace("units: mm\n", ""));
    assert!(
        matches!(&e, ProfileError::MissingField { field, .. } if field == "units"),
        "{e}"
    );
    assert!(e.to_string().contains("bad.profile") && e.to_string().contains("units"));
    // Unknown unit.
    let e = err_of(&GOOD.replace("units: mm", "units: furlong"));
    assert!(
        matches!(&e, ProfileError::Syntax { line: 2, field, .. } if field == "units"),
        "{e}"
    );
    // Too few points.
    let e = err_of("kind: rail\nunits: mm\ny_positive: field_side\nz_positive: up\ndescription: x\npoints:\n0 0\n1 1\n2 0\nend\n");
    assert!(
        matches!(
            e,
            ProfileError::TooFewPoints {
                found: 3,
                min: 4,
                ..
            }
        ),
        "{e}"
    );
    // NaN.
    let e = err_of(&GOOD.replace("1 0.05", "1 NaN"));
    assert!(
        matches!(&e, ProfileError::NotFinite { line: 10, field, .. } if field == "z"),
        "{e}"
    );
    // Not a number.
    let e = err_of(&GOOD.replace("1 0.05", "1 abc"));
    assert!(
        matches!(&e, ProfileError::Syntax { line: 10, field, .. } if field == "z"),
        "{e}"
    );
    // A spike: the point at line 10 stands 60 mm above its neighbours 1 mm away (slopes of
    // +60 and -60 on either side).
    let e = err_of(&GOOD.replace("1 0.05", "1 60"));
    assert!(matches!(e, ProfileError::Spike { line: 10, .. }), "{e}");
    assert!(
        e.to_string().contains("bad.profile:10") && e.to_string().contains("spike"),
        "{e}"
    );
    // A point 20 m out (a unit mistake).
    let e = err_of(&GOOD.replace("2 0.1", "20000 0.1"));
    assert!(
        matches!(&e, ProfileError::OutOfRange { line: 11, field, .. } if field == "y"),
        "{e}"
    );
    // Description missing.
    let e = err_of(&GOOD.replace("description: test\n", ""));
    assert!(
        matches!(&e, ProfileError::MissingField { field, .. } if field == "description"),
        "{e}"
    );
    // File error names the file.
    let e = Profile::load("/nonexistent/x.profile").unwrap_err();
    assert!(
        matches!(e, ProfileError::Io { .. }) && e.to_string().contains("/nonexistent/x.profile")
    );
}

fn simpack_text(kind: u8, extra: &str, points: &[(f64, f64)]) -> String {
    let mut s = format!("! test\n header.begin\n  version = 1\n  type = {kind}\n header.end\n spline.begin\n{extra}  point.begin\n");
    for (y, z) in points {
        s.push_str(&format!("{y:.9e}\t{z:.9e}\n"));
    }
    s.push_str("  point.end\n spline.end\n");
    s
}

#[test]
fn simpack_transformations() {
    // A wheel given flange on the +y side, z down, in mm (SIMPACK left-wheel style): after
    // mirror.y the flange is on -y, and the canonical z is -z_file.
    let pts = [
        (40.0, 20.0),
        (20.0, 1.0),
        (0.0, 0.0),
        (-20.0, -1.0),
        (-40.0, -2.0),
    ];
    let t = simpack_text(
        1,
        "  mirror.y = 1\n  inversion = 1\n  units.len.f = 1000.0\n",
        &pts,
    );
    let p = simpack::parse(&t, "w.prw", Some(ProfileKind::Wheel)).unwrap();
    assert!((p.y_min() + 0.040).abs() < 1e-15);
    assert!(
        (p.z_at(-0.040).unwrap() + 0.020).abs() < 1e-15,
        "flange tip below the tape circle"
    );
    assert!((p.z_at(0.040).unwrap() - 0.002).abs() < 1e-15);
    // shift and rotate (about x, +90 deg: y' = -z, z' = y) before mirroring; units in m.
    let pts = [(0.0, 0.0), (1.0, 0.1), (2.0, 0.3), (3.0, 0.6)];
    let t = simpack_text(
        0,
        "  shift.y = 1.0\n  shift.z = -0.5\n  rotate = 0.0\n  units.len.f = 1.0\n",
        &pts,
    );
    let r = simpack::parse(&t, "r.prr", Some(ProfileKind::Rail)).unwrap();
    assert!((r.y_min() - 1.0).abs() < 1e-15 && (r.z_at(1.0).unwrap() - 0.5).abs() < 1e-15);
    let t = simpack_text(
        0,
        "  rotate = 90.0\n  units.ang.f = 57.29577951308232\n  units.len.f = 1.0\n",
        &[(0.0, 0.0), (0.1, -1.0), (0.3, -2.0), (0.6, -3.0)],
    );
    let r = simpack::parse(&t, "r.prr", Some(ProfileKind::Rail)).unwrap();
    // (0.1, -1) -> (1, 0.1) in SIMPACK frame -> canonical z = -0.1.
    assert!(
        (r.z_at(1.0).unwrap() + 0.1).abs() < 1e-12,
        "{:?}",
        r.points().collect::<Vec<_>>()
    );
}

#[test]
fn simpack_errors_are_named() {
    let pts = [(0.0, 0.0), (1.0, 0.1), (2.0, 0.3), (3.0, 0.6)];
    let e =
        simpack::parse(&simpack_text(0, "", &pts), "r.prr", Some(ProfileKind::Rail)).unwrap_err();
    assert!(
        matches!(&e, ProfileError::MissingField { field, .. } if field == "units.len.f"),
        "{e}"
    );
    let e = simpack::parse(
        &simpack_text(1, "  units.len.f = 1000\n", &pts),
        "r.prr",
        Some(ProfileKind::Rail),
    )
    .unwrap_err();
    assert!(
        matches!(&e, ProfileError::Syntax { line: 4, field, .. } if field == "type"),
        "{e}"
    );
    let e = simpack::parse(&simpack_text(0, "  mirror.q = 1\n", &pts), "r.prr", None).unwrap_err();
    assert!(matches!(&e, ProfileError::Syntax { line: 7, .. }), "{e}");
    let bad = [(0.0, 0.0), (1.0, 0.1), (0.5, 0.3), (3.0, 0.6)];
    let e =
        simpack::parse(&simpack_text(0, "  units.len.f = 1\n", &bad), "r.prr", None).unwrap_err();
    assert!(
        matches!(e, ProfileError::NonMonotone { line: 11, .. }),
        "{e}"
    );
}

/// Largest normal distance (m) from the points of `a` to the curve `b` in their common y range.
fn max_normal_deviation(a: &Profile, b: &Profile, y_lo: f64, y_hi: f64) -> f64 {
    let bp: Vec<(f64, f64)> = b.points().collect();
    let mut worst: f64 = 0.0;
    for (y, z) in a.points().filter(|p| p.0 >= y_lo && p.0 <= y_hi) {
        let mut best = f64::INFINITY;
        for w in bp.windows(2) {
            let (p, q) = (w[0], w[1]);
            let (dx, dz) = (q.0 - p.0, q.1 - p.1);
            let t = (((y - p.0) * dx + (z - p.1) * dz) / (dx * dx + dz * dz)).clamp(0.0, 1.0);
            let d = ((p.0 + t * dx - y).powi(2) + (p.1 + t * dz - z).powi(2)).sqrt();
            best = best.min(d);
        }
        worst = worst.max(best);
    }
    worst
}

fn reference(name: &str) -> Option<PathBuf> {
    let p = repo_root().join("../shared/profiles").join(name);
    if p.exists() {
        Some(p)
    } else {
        println!(
            "note: reference file {} absent, comparison skipped",
            p.display()
        );
        None
    }
}

/// S1002: our construction against the Manchester benchmark's SIMPACK file (read with our
/// reader: mirror.y, inversion, mm). Both have the tape circle at the origin, so no alignment
/// is needed. Measured deviation 1.0e-4 mm (printed); asserted below 1 µm.
#[test]
fn s1002_against_reference_file() {
    let Some(path) = reference("MBench_S1002_v3.prw") else {
        return;
    };
    let r = Profile::load(&path).unwrap();
    assert_eq!(r.kind(), ProfileKind::Wheel);
    let ours = standard::s1002();
    let d = max_normal_deviation(&r, &ours, -0.0695, 0.0595);
    println!(
        "S1002 max normal deviation from the reference file: {:.3e} mm",
        d * 1e3
    );
    assert!(d < 1e-6, "deviation {d} m");
}

/// UIC60 1:40: our rail inclined by atan(1/40) against the benchmark file (already canted, own
/// origin). Aligned by the rail top (highest point) and compared over the head surface down to
/// the gauge-measuring depth and a little beyond (top 20 mm). Measured 0.039 mm; asserted
/// below 0.05 mm.
#[test]
fn uic60_against_reference_file() {
    let Some(path) = reference("MBench_UIC60_v3.prr") else {
        return;
    };
    let r = Profile::load(&path).unwrap();
    let ours = standard::uic60()
        .rotated((1.0f64 / 40.0).atan(), "test")
        .unwrap();
    let (yr, zr) = r.highest_point();
    let (yo, zo) = ours.highest_point();
    let ours = ours.shifted(yr - yo, zr - zo);
    let r_top: Vec<(f64, f64)> = r.points().filter(|p| p.1 > zr - 0.020).collect();
    let r_top = Profile::from_points(ProfileKind::Rail, "ref top", &["x"], &r_top).unwrap();
    let d = max_normal_deviation(&r_top, &ours, f64::NEG_INFINITY, f64::INFINITY);
    println!(
        "UIC60 1:40 max normal deviation from the reference file (top 20 mm): {:.3e} mm",
        d * 1e3
    );
    assert!(d < 5e-5, "deviation {d} m");
}

#[allow(dead_code)]
fn _unused(_: &Path) {}
