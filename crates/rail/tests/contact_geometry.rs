//! Contact-geometry tests.

use std::path::PathBuf;

use dycurv_rail::contact_geometry::{compute, ContactMode, GeometrySpec, GeometryTable};

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn summary(t: &GeometryTable) {
    let u = t.display_unit;
    println!("== {}", t.name);
    println!(
        "flange clearance L {:?} R {:?} (display units: {:?} {:?})",
        t.flange_clearance_left,
        t.flange_clearance_right,
        t.flange_clearance_left.map(|v| u.from_si(v)),
        t.flange_clearance_right.map(|v| u.from_si(v))
    );
    println!(
        "conicity eq {:.5} linear {:.5} intercept {:e}; tape radius {:?} offset {:?}",
        t.conicity.equivalent,
        t.conicity.linear,
        t.conicity.intercept,
        t.tape_radius.map(|v| u.from_si(v)),
        t.tape_offset.map(|v| u.from_si(v))
    );
    for b in &t.branches {
        println!(
            "branch {:?}: {} rows from {:.4} to {:.4}",
            b.mode,
            b.rows.len(),
            u.from_si(b.shift(0)),
            u.from_si(b.shift(b.rows.len() - 1))
        );
    }
    if let Some(tp) = t.two_point_left {
        println!("two-point L: shift {:.5} tread r {:.4} d {:.4} yw {:.4}; flange r {:.4} d {:.4} yw {:.4}; split {:.4}", u.from_si(tp.shift), u.from_si(tp.tread.r), tp.tread.delta, u.from_si(tp.tread.y_wheel), u.from_si(tp.flange.r), tp.flange.delta, u.from_si(tp.flange.y_wheel), u.from_si(tp.split));
    }
    for j in &t.jumps_left {
        println!(
            "jump L at {:.5}: tread d {:.4} yw {:.3}, flange d {:.4} yw {:.3}",
            u.from_si(j.shift),
            j.tread.delta,
            u.from_si(j.tread.y_wheel),
            j.flange.delta,
            u.from_si(j.flange.y_wheel)
        );
    }
    let n = t.rows.len();
    for k in (0..n).step_by((n / 20).max(1)) {
        let r = &t.rows[k];
        println!(
            "{:9.4} rL {:9.4} rR {:9.4} dL {:7.4} dR {:7.4} roll {:9.6} z {:8.4} pts {}{} ywL {:8.3} ywR {:8.3} yrL {:8.3} yrR {:8.3}",
            u.from_si(r.shift), u.from_si(r.left.main.r), u.from_si(r.right.main.r), r.left.main.delta, r.right.main.delta, r.roll, u.from_si(r.z), r.left.points, r.right.points,
            u.from_si(r.left.main.y_wheel), u.from_si(r.right.main.y_wheel), u.from_si(r.left.main.y_rail), u.from_si(r.right.main.y_rail)
        );
    }
    let _ = ContactMode::Tread;
}

use dycurv_multibody::units::INCH;
use dycurv_rail::contact_geometry::{
    compute_cached, CacheStatus, ContactTables, GeometryError, GeometrySpecFile, LookupError,
    NominalRadius, Numerics, ShiftRange, Side, WheelSpacing,
};
use dycurv_rail::profile::{standard, LengthUnit, Profile};

fn shipped(name: &str) -> GeometryTable {
    let spec = GeometrySpec::load(repo_root().join("profiles").join(name)).unwrap();
    compute(&spec).unwrap()
}

/// Writes `rail` and `wheel` (inches) under the names the shipped AAR spec refers to, and a
/// copy of that spec as `pair.geometry.ron`, into `dir`.
fn write_aar_pair(dir: &std::path::Path, rail: &Profile, wheel: &Profile) {
    for (name, p) in [
        ("worn-rail.profile", rail),
        ("aar-1in20-new.profile", wheel),
    ] {
        std::fs::write(dir.join(name), p.to_native_string(LengthUnit::In, 10)).unwrap();
    }
    std::fs::copy(
        repo_root().join("profiles/aar-new-worn-rail.geometry.ron"),
        dir.join("pair.geometry.ron"),
    )
    .unwrap();
}

fn tmp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dycurv-cg-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Mirror symmetry of a symmetric pair: the right wheel at shift -y is the left wheel at +y;
/// the roll changes sign, the vertical position does not.
#[test]
fn mirror_symmetry() {
    for name in [
        "aar-new-worn-rail.geometry.ron",
        "s1002-uic60-1in40.geometry.ron",
        "heumann-worn-rail.geometry.ron",
    ] {
        let t = shipped(name);
        let n = t.rows.len();
        for i in 0..n {
            let a = &t.rows[i];
            let b = &t.rows[n - 1 - i];
            assert!((a.shift + b.shift).abs() < 1e-12, "{name}: grid symmetric");
            assert!(
                (a.left.main.r - b.right.main.r).abs() < 1e-9,
                "{name} r at {}",
                a.shift
            );
            assert!(
                (a.left.main.delta - b.right.main.delta).abs() < 1e-7,
                "{name} delta at {}",
                a.shift
            );
            assert!(
                (a.roll + b.roll).abs() < 1e-10,
                "{name} roll at {}",
                a.shift
            );
            assert!((a.z - b.z).abs() < 1e-9, "{name} z at {}", a.shift);
            assert!(
                (a.left.main.y + b.right.main.y).abs() < 1e-8,
                "{name} y at {}",
                a.shift
            );
            assert!(
                (a.left.main.y_rail - b.right.main.y_rail).abs() < 1e-8,
                "{name} y on rail at {}",
                a.shift
            );
            assert_eq!(a.left.points, b.right.points);
        }
        assert_eq!(t.flange_clearance_left, t.flange_clearance_right);
        assert!(t.conicity.intercept.abs() < 1e-12);
    }
}

/// A purely conical wheel (taper λ) on knife-edge rails. Exactly (any roll), with the rail
/// edges at ±a: sin φ = Δr / (2a) and Δr = 2λy / (cos φ − λ R̄ / a), R̄ the mean rolling radius;
/// for small roll this is 2λy·a/(a − λ r0), which tends to 2λy when the roll effect λ r0/a is
/// neglected. The knife edge is a rail crown of 1 mm radius (its contact point moves by about
/// 1 mm × roll, a relative error of order 1e-4 in Δr, within the tolerance).
#[test]
fn cone_on_knife_edge_closed_form() {
    let lambda = 0.05;
    let dir = tmp_dir("cone");
    let cone = standard::cone(lambda, -0.06, 0.06, 241).unwrap();
    let knife = standard::rail_head(
        "knife",
        &["knife edge"],
        1.0e-3,
        &standard::HeadSide {
            arcs: vec![],
            crown_end: 0.0,
            flank_slope: 40.0,
            depth: 0.02,
        },
        &standard::HeadSide {
            arcs: vec![],
            crown_end: 0.0,
            flank_slope: 40.0,
            depth: 0.02,
        },
    )
    .unwrap();
    std::fs::write(
        dir.join("cone.profile"),
        cone.to_native_string(LengthUnit::Mm, 12),
    )
    .unwrap();
    std::fs::write(
        dir.join("knife.profile"),
        knife.to_native_string(LengthUnit::Mm, 12),
    )
    .unwrap();
    let file = GeometrySpecFile {
        name: "cone on knife edge".into(),
        description: None,
        units: LengthUnit::Mm,
        wheel: "cone.profile".into(),
        wheel_right: None,
        rail: "knife.profile".into(),
        rail_right: None,
        wheel_spacing: WheelSpacing::TapeCircles(1500.0),
        radius: NominalRadius::TapeCircle(460.0),
        radius_right: None,
        gauge: 1500.0,
        gauge_height: 0.05,
        rail_inclination: None,
        shift: ShiftRange {
            max: 10.0,
            min: None,
            step: 0.5,
        },
        display_unit: LengthUnit::Mm,
        conicity_amplitude: 3.0,
        numerics: Numerics::default(),
    };
    let spec = GeometrySpec::from_file(file, &dir.join("spec.ron")).unwrap();
    let t = compute(&spec).unwrap();
    let centred = t.row_near(0.0);
    let a = centred.left.main.y; // lateral position of the knife edge from the wheelset centre
    let r0 = centred.left.main.r;
    for row in &t.rows {
        let (rl, rr) = (row.left.main.r, row.right.main.r);
        let dr = rl - rr;
        let rbar = 0.5 * (rl + rr);
        let exact = 2.0 * lambda * row.shift / (row.roll.cos() - lambda * rbar / a);
        assert!(
            (dr - exact).abs() < 3e-4 * dr.abs() + 1e-11,
            "shift {}: {dr} vs {exact}",
            row.shift
        );
        assert!(
            (row.roll.sin() - dr / (2.0 * a)).abs() < 3e-4 * (dr / (2.0 * a)).abs() + 1e-12,
            "roll at {}",
            row.shift
        );
        // The roll effect is real: Δr exceeds 2λy by the factor a/(a − λ r0) (3.2 % here).
        if row.shift.abs() > 1e-3 {
            let ratio = dr / (2.0 * lambda * row.shift);
            assert!(
                (ratio - a / (a - lambda * r0)).abs() < 1e-3,
                "ratio {ratio}"
            );
        }
        assert_eq!(row.left.points, 1);
        assert!((row.left.main.delta - lambda.atan()).abs() < 1e-9);
    }
    // EN 15302 regression of an exactly-known Δr: tan γe = λ a/(a − λ r0) to within the
    // (second-order) roll terms.
    let expect = lambda * a / (a - lambda * r0);
    assert!(
        (t.conicity.equivalent - expect).abs() < 1e-4 * expect,
        "{} vs {expect}",
        t.conicity.equivalent
    );
    assert!(t.flange_clearance_left.is_none());
}

/// S1002 / UIC60 1:40, gauge 1435 mm, back-to-back 1360 mm: the equivalent conicity at 3 mm
/// amplitude lies in the range commonly published for new S1002 wheels on UIC60 1:40 rails at
/// nominal gauge, about 0.10-0.25 (see profiles/README.md for the sources and caveats). The
/// same computation on the reference benchmark files must agree with ours (independent check of
/// the profile construction).
#[test]
fn s1002_uic60_conicity_in_published_range() {
    let t = shipped("s1002-uic60-1in40.geometry.ron");
    println!(
        "S1002/UIC60 1:40: tan γe(3 mm) = {:.4}, linear {:.4}, flange clearance {:?} mm",
        t.conicity.equivalent,
        t.conicity.linear,
        t.flange_clearance_left.map(|v| v * 1e3)
    );
    assert!(
        t.conicity.equivalent > 0.10 && t.conicity.equivalent < 0.25,
        "{}",
        t.conicity.equivalent
    );
    let prw = repo_root().join("../shared/profiles/MBench_S1002_v3.prw");
    let prr = repo_root().join("../shared/profiles/MBench_UIC60_v3.prr");
    if !(prw.exists() && prr.exists()) {
        println!("note: reference files absent, comparison skipped");
        return;
    }
    let dir = tmp_dir("ref");
    let spec_text = format!(
        "(name: \"reference\", units: mm, wheel: \"{}\", rail: \"{}\", wheel_spacing: BackToBack(distance: 1360.0, flange_back: Some(-70.0)), radius: TapeCircle(460.0), gauge: 1435.0, gauge_height: 14.0, rail_inclination: None, shift: (max: 12.0, step: 0.05), display_unit: mm, conicity_amplitude: 3.0)",
        prw.display(),
        prr.display()
    );
    std::fs::write(dir.join("ref.ron"), spec_text).unwrap();
    let r = compute(&GeometrySpec::load(dir.join("ref.ron")).unwrap()).unwrap();
    println!(
        "reference files: tan γe(3 mm) = {:.4}, flange clearance {:?} mm",
        r.conicity.equivalent,
        r.flange_clearance_left.map(|v| v * 1e3)
    );
    assert!((r.conicity.equivalent - t.conicity.equivalent).abs() < 0.01);
    let mut worst: f64 = 0.0;
    for (a, b) in t.rows.iter().zip(&r.rows) {
        if (a.shift - b.shift).abs() < 1e-12 {
            worst = worst
                .max(((a.left.main.r - a.right.main.r) - (b.left.main.r - b.right.main.r)).abs());
        }
    }
    println!(
        "largest Δr difference ours vs reference over the grid: {:.4} mm",
        worst * 1e3
    );
}

/// The report's new wheel: two-point tread and flange contact at the flange clearance of
/// 0.32 in with a jump of the rolling radius and contact angle; conicity 0.05 (1:20 taper).
#[test]
fn aar_two_point_at_report_flange_clearance() {
    let t = shipped("aar-new-worn-rail.geometry.ron");
    let fc = t.flange_clearance_left.unwrap() / INCH;
    assert!((fc - 0.32).abs() < 5e-4, "flange clearance {fc} in");
    let tp = t.two_point_left.unwrap();
    assert!(
        tp.flange.delta > 0.9 && tp.tread.delta < 0.06,
        "flange {} tread {}",
        tp.flange.delta,
        tp.tread.delta
    );
    assert!(tp.flange.r - tp.tread.r > 0.2 * INCH, "rolling radius jump");
    let row = t
        .rows
        .iter()
        .find(|r| (r.shift - t.flange_clearance_left.unwrap()).abs() < 1e-12)
        .unwrap();
    assert_eq!(row.left.points, 2);
    assert!(row.left.second.is_some());
    // Single-point elsewhere: a second point within the 1 µm gap tolerance only at the flange
    // clearance itself (and at a grid row less than 1e-5 in past it).
    for r in t.rows.iter().filter(|r| r.left.points == 2) {
        assert!(
            (r.shift - t.flange_clearance_left.unwrap()).abs() < 1e-5 * INCH,
            "two points at {}",
            r.shift / INCH
        );
    }
    assert!(
        (t.conicity.equivalent - 0.05).abs() < 0.003,
        "{}",
        t.conicity.equivalent
    );
    // Centred rolling radius 14.0 in.
    assert!((t.row_near(0.0).left.main.r / INCH - 14.0).abs() < 1e-9);
}

/// The report's Heumann wheel: single-point contact at every excursion, conicity 0.20 (Table
/// 2.1) over the range of excursions the wheelsets use in a 10 degree curve, not at one
/// amplitude. Over the spec's full shift range (±0.95 in) the contact migrates continuously
/// from the tread to the flange: no jump and no second point on either wheel, a contact angle
/// that never decreases as the wheel moves towards its flange (a decrease would be the rigid
/// wheelset climbing over the flange face onto the tip), a steep, flange-like contact angle
/// (above 1.0 rad) at the end of the range, and no rolling-radius step between neighbouring
/// rows (0.0025 in apart) above 0.015 in, i.e. dr/de < 6: a two-point jump on these profiles is
/// a step of 0.2-0.4 in in one row (the AAR wheel's is 0.40 in), and the former R0.6 in flange
/// root, which swept the contact from 0.45 rad to the flange face within 0.035 in, made steps
/// of about 0.03 in. The rolling-radius difference does not flatten: `Δr / (2y)` and the
/// EN 15302 equivalent conicity stay within 0.20 ± 0.01 for amplitudes to 0.55 in and never
/// fall below 0.19 at any shift of the range (the first reconstruction's fell to 0.10 at
/// 0.32 in, `profiles/heumann-2025-worn-rail.geometry.ron`).
#[test]
fn heumann_single_point_and_conicity() {
    let t = shipped("heumann-worn-rail.geometry.ron");
    let max = t
        .rows
        .iter()
        .map(|r| r.shift)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (max / INCH - 0.95).abs() < 1e-9,
        "range to 0.95 in: {}",
        max / INCH
    );
    assert!(
        t.flange_clearance_left.is_none() && t.jumps_left.is_empty() && t.jumps_right.is_empty()
    );
    assert!(t
        .rows
        .iter()
        .all(|r| r.left.points == 1 && r.right.points == 1));
    assert!(
        (t.conicity.equivalent - 0.20).abs() < 0.005,
        "{}",
        t.conicity.equivalent
    );
    // Continuous: no step in the rolling radius larger than the conformal slope allows.
    for w in t.rows.windows(2) {
        let dr = (w[1].left.main.r - w[0].left.main.r).abs();
        assert!(
            dr < 0.015 * INCH,
            "step of {} in at {} in",
            dr / INCH,
            w[0].shift / INCH
        );
    }
    // Tread to flange: the left contact angle grows monotonically with the excursion.
    let left: Vec<_> = t.rows.iter().filter(|r| r.shift >= 0.0).collect();
    for w in left.windows(2) {
        assert!(
            w[1].left.main.delta >= w[0].left.main.delta - 1e-9,
            "contact angle falls from {} to {} at {} in",
            w[0].left.main.delta,
            w[1].left.main.delta,
            w[1].shift / INCH
        );
    }
    let end = t.row_near(0.95 * INCH);
    assert!(
        end.left.main.delta > 1.0,
        "contact angle at 0.95 in: {}",
        end.left.main.delta
    );
    // Conicity over the working range.
    for r in t.rows.iter().filter(|r| r.shift > 0.0) {
        let ratio = (r.left.main.r - r.right.main.r) / (2.0 * r.shift);
        assert!(
            ratio > 0.19,
            "delta r / 2y {ratio} at {} in",
            r.shift / INCH
        );
    }
    let spec =
        GeometrySpec::load(repo_root().join("profiles/heumann-worn-rail.geometry.ron")).unwrap();
    let f = dycurv_rail::contact_geometry::conicity_function(&spec, &t).unwrap();
    let working: Vec<_> = f
        .points
        .iter()
        .filter(|p| p.amplitude <= 0.55 * INCH)
        .collect();
    assert!(working.len() >= 27, "{}", working.len());
    for p in working {
        for (what, v) in [
            ("tan gamma_e", p.equivalent),
            ("delta r / 2y", p.delta_r_ratio),
        ] {
            assert!(
                (v - 0.20).abs() < 0.01,
                "{what} {v} at {} in",
                p.amplitude / INCH
            );
        }
    }
    // Centred rolling radius 14.0 in, contact on the tape line: within half a sample step
    // (0.1 mm = 0.0039 in) of it. The wheel's curvature steps at the tape line from the
    // field-side cone's 0 to the designed tread's 1/11.76 in, and the interpolating spline
    // spreads that step over a few samples, so the rigid contact (where the spline's slope is
    // the rail's) lies 0.001 in flangeward of it.
    let c = t.row_near(0.0);
    assert!((c.left.main.r / INCH - 14.0).abs() < 1e-9);
    assert!(
        c.left.main.y_wheel.abs() < 0.002 * INCH,
        "{}",
        c.left.main.y_wheel / INCH
    );
    assert!(ContactTables::from_geometry(&t)
        .unwrap()
        .left()
        .flange(0.0)
        .unwrap()
        .is_none());
}

#[test]
fn bad_specs_give_named_errors() {
    let dir = tmp_dir("badspec");
    let good = std::fs::read_to_string(repo_root().join("profiles/aar-new-worn-rail.geometry.ron"))
        .unwrap();
    let good = good
        .replace(
            "\"aar-1in20-new.profile\"",
            &format!(
                "\"{}\"",
                repo_root().join("profiles/aar-1in20-new.profile").display()
            ),
        )
        .replace(
            "\"worn-rail.profile\"",
            &format!(
                "\"{}\"",
                repo_root().join("profiles/worn-rail.profile").display()
            ),
        );
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    assert!(GeometrySpec::load(write("ok.ron", &good)).is_ok());
    let e =
        GeometrySpec::load(write("units.ron", &good.replace("    units: in,\n", ""))).unwrap_err();
    assert!(
        matches!(e, GeometryError::SpecSyntax { .. }) && e.to_string().contains("units"),
        "{e}"
    );
    let e = GeometrySpec::load(write(
        "step.ron",
        &good.replace("step: 0.0025", "step: -1.0"),
    ))
    .unwrap_err();
    assert!(
        matches!(&e, GeometryError::InvalidSpec { field, .. } if field == "shift.step"),
        "{e}"
    );
    let e = GeometrySpec::load(write(
        "nowheel.ron",
        &good.replace("aar-1in20-new.profile", "missing.profile"),
    ))
    .unwrap_err();
    assert!(
        matches!(&e, GeometryError::Profile { field, .. } if field == "wheel")
            && e.to_string().contains("missing.profile"),
        "{e}"
    );
    let e = GeometrySpec::load(write(
        "kind.ron",
        &good.replace("aar-1in20-new.profile", "worn-rail.profile"),
    ))
    .unwrap_err();
    assert!(
        matches!(&e, GeometryError::InvalidSpec { field, .. } if field == "wheel"),
        "{e}"
    );
    let e = GeometrySpec::load(write(
        "amp.ron",
        &good.replace("conicity_amplitude: 0.1", "conicity_amplitude: 2.0"),
    ))
    .unwrap_err();
    assert!(
        matches!(&e, GeometryError::InvalidSpec { field, .. } if field == "conicity_amplitude"),
        "{e}"
    );
}

/// The look-up tables reproduce the computed branches at the nodes, interpolate between them,
/// continue smoothly across the flange clearance and refuse out-of-range excursions.
#[test]
fn contact_tables_lookup() {
    let t = shipped("aar-new-worn-rail.geometry.ron");
    let ct = ContactTables::from_geometry(&t).unwrap();
    let fc = ct.left().flange_clearance().unwrap();
    assert_eq!(ct.mode_at(0.0), ContactMode::Tread);
    assert_eq!(ct.mode_at(fc + 1e-6), ContactMode::LeftFlange);
    assert_eq!(ct.mode_at(-fc - 1e-6), ContactMode::RightFlange);
    let b = t.branch(ContactMode::Tread).unwrap();
    for (i, row) in b.rows.iter().enumerate().step_by(7) {
        let e = b.shift(i);
        let p = ct.left().tread(e).unwrap();
        assert!((p.r - row.left.r).abs() < 1e-12 && (p.delta - row.left.delta).abs() < 1e-12);
        let q = ct.right().tread(e).unwrap();
        assert!((q.r - row.right.r).abs() < 1e-12);
    }
    // Between nodes: tread radius slope of the 1:20 cone (with the roll effect, ~0.052).
    let p = ct.left().tread(0.1 * INCH + 0.3 * b.step).unwrap();
    assert!((p.dr_de - 0.05).abs() < 0.004, "{}", p.dr_de);
    // Both points exist at the flange clearance (two-point contact), the roll is continuous.
    let tr = ct.left().tread(fc).unwrap();
    let fl = ct.left().flange(fc).unwrap().unwrap();
    assert!(fl.r > tr.r + 0.2 * INCH && fl.delta > 0.9);
    let r1 = ct.roll_in(ContactMode::Tread, fc).unwrap().value;
    let r2 = ct.roll_in(ContactMode::LeftFlange, fc).unwrap().value;
    assert!((r1 - r2).abs() < 1e-6, "{r1} {r2}");
    // Smooth extension: the tread table continues beyond fc, the flange table below it.
    assert!(ct.left().tread(fc + 0.05 * INCH).is_ok());
    assert!(ct.left().flange(fc - 0.02 * INCH).unwrap().is_some());
    // Out of range and NaN are typed errors.
    assert!(matches!(
        ct.left().tread(1.0),
        Err(LookupError::OutOfRange { .. })
    ));
    assert!(matches!(
        ct.roll(f64::NAN),
        Err(LookupError::NotFinite { .. })
    ));
    assert!(matches!(
        ct.left().flange(0.0),
        Err(LookupError::OutOfRange { .. })
    ));
    let (lo, _) = ct.range(Side::Left, ContactMode::LeftFlange).unwrap();
    assert!(lo < fc);
}

/// User-supplied functions (RON) give the same look-ups as the computed tables they were
/// sampled from, within the interpolation error.
#[test]
fn user_functions_from_ron() {
    let t = shipped("aar-new-worn-rail.geometry.ron");
    let ct = ContactTables::from_geometry(&t).unwrap();
    let uf =
        ContactTables::load_functions(repo_root().join("profiles/aar-new-worn-rail.functions.ron"))
            .unwrap();
    assert!(
        (uf.left().flange_clearance().unwrap() - ct.left().flange_clearance().unwrap()).abs()
            < 1e-6
    );
    for k in -8..=8 {
        let e = k as f64 * 0.05 * INCH + 0.013 * INCH;
        let a = ct.left().tread(e).unwrap();
        let b = uf.left().tread(e).unwrap();
        assert!((a.r - b.r).abs() < 2e-5, "r at {e}: {} {}", a.r, b.r);
        let a = ct.right().tread(e).unwrap();
        let b = uf.right().tread(e).unwrap();
        assert!(
            (a.r - b.r).abs() < 2e-5,
            "mirrored right r at {e}: {} {}",
            a.r,
            b.r
        );
        let ra = ct.roll_in(ContactMode::Tread, e).unwrap().value;
        let rb = uf.roll_in(ContactMode::Tread, e).unwrap().value;
        assert!((ra - rb).abs() < 2e-5, "roll at {e}");
    }
    let e = 0.4 * INCH;
    let a = ct.left().flange(e).unwrap().unwrap();
    let b = uf.left().flange(e).unwrap().unwrap();
    assert!((a.r - b.r).abs() < 1e-4 && (a.delta - b.delta).abs() < 1e-2);
    let a = ct.right().flange(-e).unwrap().unwrap();
    let b = uf.right().flange(-e).unwrap().unwrap();
    assert!((a.r - b.r).abs() < 1e-4, "mirrored right flange");
}

#[test]
fn csv_and_series() {
    let t = shipped("aar-new-worn-rail.geometry.ron");
    let dir = tmp_dir("csv");
    let p = dir.join("geometry.csv");
    t.write_csv(&p, LengthUnit::In).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "shift",
        "r_left",
        "r_right",
        "delta_left",
        "delta_right",
        "roll",
        "z",
        "points_left",
        "points_right",
        "y_contact_rail_left",
        "y_contact_rail_right",
        "r_left_2",
        "delta_left_2",
    ] {
        assert!(header.contains(&c), "column {c}");
    }
    let i2 = header.iter().position(|c| *c == "r_left_2").unwrap();
    let ip = header.iter().position(|c| *c == "points_left").unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), t.rows.len());
    for r in &rows {
        assert_eq!(r[i2].is_empty(), r[ip] == "1");
    }
    let s = t.series();
    let shift = &s.iter().find(|c| c.0 == "shift").unwrap();
    assert_eq!(shift.1, "in");
    assert!((shift.2[0] + 0.5).abs() < 1e-12);
    assert!(s
        .iter()
        .all(|c| c.2.len() == t.rows.len() && c.2.iter().all(|v| v.is_finite())));
}

#[test]
fn cache_round_trip() {
    let spec =
        GeometrySpec::load(repo_root().join("profiles/heumann-worn-rail.geometry.ron")).unwrap();
    let dir = tmp_dir("cache");
    let _ = std::fs::remove_dir_all(&dir);
    let (a, s1) = compute_cached(&spec, &dir).unwrap();
    let (b, s2) = compute_cached(&spec, &dir).unwrap();
    assert_eq!(s1, CacheStatus::Computed);
    assert_eq!(s2, CacheStatus::Hit);
    assert_eq!(a, b);
    let _ = Profile::load(repo_root().join("profiles/heumann.profile")).unwrap();
}

#[test]
#[ignore]
fn explore() {
    for f in [
        "aar-new-worn-rail.geometry.ron",
        "heumann-worn-rail.geometry.ron",
        "s1002-uic60-1in40.geometry.ron",
    ] {
        let spec = GeometrySpec::load(repo_root().join("profiles").join(f)).unwrap();
        let t0 = std::time::Instant::now();
        match compute(&spec) {
            Ok(t) => {
                summary(&t);
                println!("time {:?}", t0.elapsed());
            }
            Err(e) => println!("{f}: ERROR {e}"),
        }
    }
}

mod calib {
    use super::*;
    use dycurv_rail::contact_geometry::{
        GeometrySpecFile, NominalRadius, Numerics, ShiftRange, WheelSpacing,
    };
    use dycurv_rail::profile::{standard, LengthUnit, Profile};

    pub fn table_for(wheel: &Profile, tag: &str) -> GeometryTable {
        table_for_range(wheel, tag, 0.5)
    }

    /// As [`table_for`] with the shift range `±max_in` (in).
    pub fn table_for_range(wheel: &Profile, tag: &str, max_in: f64) -> GeometryTable {
        let dir = std::env::temp_dir().join(format!("dycurv-calib-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let wp = dir.join(format!("{tag}.profile"));
        std::fs::write(&wp, wheel.to_native_string(LengthUnit::In, 10)).unwrap();
        let file = GeometrySpecFile {
            name: tag.into(),
            description: None,
            units: LengthUnit::In,
            wheel: wp,
            wheel_right: None,
            rail: repo_root().join("profiles/worn-rail.profile"),
            rail_right: None,
            wheel_spacing: WheelSpacing::BackToBack {
                distance: 53.375,
                flange_back: None,
            },
            radius: NominalRadius::CentredRollingRadius(14.0),
            radius_right: None,
            gauge: 56.5,
            gauge_height: 0.625,
            rail_inclination: None,
            shift: ShiftRange {
                max: max_in,
                min: None,
                step: 0.0025,
            },
            display_unit: LengthUnit::In,
            conicity_amplitude: 0.1,
            numerics: Numerics::default(),
        };
        let spec = GeometrySpec::from_file(file, &dir.join("spec.ron")).unwrap();
        compute(&spec).unwrap()
    }

    fn secant(mut f: impl FnMut(f64) -> f64, mut x0: f64, mut x1: f64, target: f64) -> f64 {
        let mut f0 = f(x0) - target;
        for _ in 0..30 {
            let f1 = f(x1) - target;
            println!("  x {x1:.6} f-target {f1:.3e}");
            if f1.abs() < 1e-7 || (x1 - x0).abs() < 1e-6 {
                return x1;
            }
            let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
            x0 = x1;
            f0 = f1;
            x1 = x2;
        }
        x1
    }

    /// Heumann shape exploration: parameters from the environment (HEU_THROAT="r,end;r,end"
    /// in in/rad, HEU_FLANGE (rad), HEU_RW, HEU_RHO, HEU_HF (in)); prints the geometry to 0.8 in.
    #[test]
    #[ignore]
    fn heumann_explore() {
        let env = |k: &str| std::env::var(k).ok();
        let mut p = standard::Heumann::default();
        if let Some(t) = env("HEU_THROAT") {
            p.throat = t
                .split(';')
                .map(|a| {
                    let v: Vec<f64> = a.split(',').map(|x| x.trim().parse().unwrap()).collect();
                    (v[0] * INCH, v[1])
                })
                .collect();
        }
        if let Some(v) = env("HEU_FLANGE") {
            p.flange_angle = v.parse().unwrap();
        }
        if let Some(v) = env("HEU_RW") {
            p.tread_radius = v.parse::<f64>().unwrap() * INCH;
        }
        if let Some(v) = env("HEU_RHO") {
            p.tip_radius = v.parse::<f64>().unwrap() * INCH;
        }
        if let Some(v) = env("HEU_HF") {
            p.flange_height = v.parse::<f64>().unwrap() * INCH;
        }
        if let Some(v) = env("HEU_TREAD_END") {
            p.tread_end = v.parse().unwrap();
        }
        if let Some(v) = env("HEU_YB") {
            // The flange back is affine in the tip radius: two evaluations solve it.
            let yb_target = v.parse::<f64>().unwrap() * INCH;
            let yb = |rho: f64| {
                standard::heumann(&standard::Heumann {
                    tip_radius: rho,
                    ..p.clone()
                })
                .unwrap()
                .flange_back()
                .unwrap()
            };
            let (r0, r1) = (0.2 * INCH, 0.25 * INCH);
            let (y0, y1) = (yb(r0), yb(r1));
            p.tip_radius = r0 + (yb_target - y0) * (r1 - r0) / (y1 - y0);
            println!("tip radius {:.6} in", p.tip_radius / INCH);
        }
        let w = standard::heumann(&p).unwrap();
        println!("flange back {:?}", w.flange_back().map(|v| v / INCH));
        let t = table_for_range(&w, "explore", 0.8);
        if env("HEU_SUMMARY").is_some() {
            summary(&t);
        }
        println!(
            "conicity {:.5} jumps {} flange clearance {:?}",
            t.conicity.equivalent,
            t.jumps_left.len(),
            t.flange_clearance_left
        );
        let mut dmax = f64::NEG_INFINITY;
        let mut first_drop = None;
        let mut dr_max: f64 = 0.0;
        for w2 in t.rows.windows(2) {
            dr_max = dr_max.max((w2[1].left.main.r - w2[0].left.main.r).abs());
        }
        for r in t.rows.iter().filter(|r| r.shift >= 0.0) {
            if r.left.main.delta > dmax {
                dmax = r.left.main.delta;
            } else if first_drop.is_none() && r.left.main.delta < dmax - 1e-4 {
                first_drop = Some(r.shift / INCH);
            }
        }
        println!(
            "max delta {dmax:.4}, first decrease at {first_drop:?} in, largest row step of r {:.4} in",
            dr_max / INCH
        );
        let es: Vec<f64> = match env("HEU_ES") {
            Some(s) => s.split(",").map(|x| x.parse().unwrap()).collect(),
            None => vec![
                0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8,
            ],
        };
        for e in es {
            let r = t.row_near(e * INCH);
            println!(
                "e {:.3} rL {:.4} dL {:.4} ywL {:.4} roll {:.6} z {:.4} pts {}",
                r.shift / INCH,
                r.left.main.r / INCH,
                r.left.main.delta,
                r.left.main.y_wheel / INCH,
                r.roll,
                r.z / INCH,
                r.left.points
            );
        }
    }

    #[test]
    #[ignore]
    fn calibrate() {
        // AAR: flange thickness for a flange clearance of 0.32 in.
        let t = secant(
            |t| {
                let p = standard::aar_1in20(&standard::Aar1in20 {
                    flange_thickness: t * INCH,
                    ..Default::default()
                })
                .unwrap();
                table_for(&p, "aar").flange_clearance_left.unwrap() / INCH
            },
            1.24,
            1.20,
            0.32,
        );
        println!("AAR flange thickness {t:.6} in");
        // Heumann, first reconstruction (2025): for each tread radius the tip radius that
        // centres the contact on the tape line; then the tread radius (bisection) for an
        // equivalent conicity of 0.20. (The shipped wheel's tread is designed, not calibrated.)
        let centre = |rw: f64, rho0: f64| -> f64 {
            secant(
                |rho| {
                    let p = standard::heumann(&standard::Heumann {
                        tip_radius: rho * INCH,
                        tread_radius: rw * INCH,
                        ..standard::Heumann::v2025()
                    })
                    .unwrap();
                    table_for(&p, "heu").row_near(0.0).left.main.y_wheel / INCH
                },
                rho0,
                rho0 + 0.005,
                0.0,
            )
        };
        let (mut lo, mut hi) = (11.0, 16.0);
        let mut rho = 0.353;
        for _ in 0..22 {
            let mid = 0.5 * (lo + hi);
            rho = centre(mid, rho);
            let p = standard::heumann(&standard::Heumann {
                tip_radius: rho * INCH,
                tread_radius: mid * INCH,
                ..standard::Heumann::v2025()
            })
            .unwrap();
            let c = table_for(&p, "heu").conicity.equivalent;
            println!("rw {mid:.6} rho {rho:.6} conicity {c:.6}");
            if c > 0.20 {
                lo = mid
            } else {
                hi = mid
            }
        }
        println!("Heumann rho {rho:.6} rw {:.6}", 0.5 * (lo + hi));
    }
}

/// Measures the look-up cost (run with `--ignored lookup_speed --nocapture`; no assertion).
#[test]
#[ignore]
fn lookup_speed() {
    let t = shipped("aar-new-worn-rail.geometry.ron");
    let ct = ContactTables::from_geometry(&t).unwrap();
    let n: u64 = 2_000_000;
    let t0 = std::time::Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        let frac = ((i * 7919) % n) as f64 / n as f64;
        let e = -0.012 + 0.024 * frac;
        let p = ct.left().tread(e).unwrap();
        acc += p.r + p.dr_de;
    }
    let dt = t0.elapsed().as_secs_f64() / n as f64;
    let t1 = std::time::Instant::now();
    for i in 0..n {
        let frac = ((i * 7919) % n) as f64 / n as f64;
        acc += ct.roll(-0.012 + 0.024 * frac).unwrap().value;
    }
    let dr = t1.elapsed().as_secs_f64() / n as f64;
    println!(
        "tread look-up {:.1} ns, roll look-up {:.1} ns ({acc})",
        dt * 1e9,
        dr * 1e9
    );
}

/// Writes `profiles/aar-new-worn-rail.functions.ron`, an example of user-supplied functions,
/// sampled from the computed AAR geometry (run explicitly with `--ignored write_example`).
#[test]
#[ignore]
fn write_example_functions() {
    use dycurv_rail::contact_geometry::{
        ContactFunctions, Interpolation, PointFunction, ScalarFunction, WheelFunctions,
    };
    let t = shipped("aar-new-worn-rail.geometry.ron");
    let u = LengthUnit::In;
    let pick = |b: &dycurv_rail::contact_geometry::Branch,
                every: usize|
     -> (PointFunction, ScalarFunction, ScalarFunction) {
        let idx: Vec<usize> = (0..b.rows.len())
            .step_by(every)
            .chain(std::iter::once(b.rows.len() - 1))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let r3 = |v: f64| (v * 1e9).round() / 1e9;
        let e: Vec<f64> = idx.iter().map(|&i| r3(u.from_si(b.shift(i)))).collect();
        (
            PointFunction {
                e: e.clone(),
                r: idx
                    .iter()
                    .map(|&i| r3(u.from_si(b.rows[i].left.r)))
                    .collect(),
                delta: idx.iter().map(|&i| r3(b.rows[i].left.delta)).collect(),
                y: Some(
                    idx.iter()
                        .map(|&i| r3(u.from_si(b.rows[i].left.y)))
                        .collect(),
                ),
                z: Some(
                    idx.iter()
                        .map(|&i| r3(u.from_si(b.rows[i].left.z)))
                        .collect(),
                ),
            },
            ScalarFunction {
                e: e.clone(),
                value: idx.iter().map(|&i| r3(b.rows[i].roll)).collect(),
            },
            ScalarFunction {
                e,
                value: idx.iter().map(|&i| r3(u.from_si(b.rows[i].z))).collect(),
            },
        )
    };
    let (tread, roll, z) = pick(t.branch(ContactMode::Tread).unwrap(), 8);
    // the flange at the table step: near the two-point contact the flange functions are steep
    // (the contact leaves the throat for the flange face within 0.005 in), and sampled every
    // 0.01 in they change the baseline run's flanging-wheel work by 6 % (profiles/README.md)
    let (flange, roll_f, z_f) = pick(t.branch(ContactMode::LeftFlange).unwrap(), 1);
    let f = ContactFunctions {
        name: "AAR 1-in-20 (new) on worn rail: example of user-supplied contact functions".into(),
        description: Some("Sampled by dycurv from its own computed geometry of profiles/aar-new-worn-rail.geometry.ron (every 0.02 in on the tread, every 0.0025 in, the table step, on the flange), to show the format: a user with functions from another tool (or digitised from the report's Figures 2.6-2.8) writes the same structure.".into()),
        units: u,
        interpolation: Interpolation::Pchip,
        contact_half_distance: None,
        left: WheelFunctions { tread, flange: Some(flange), flange_clearance: Some((u.from_si(t.flange_clearance_left.unwrap()) * 1e9).round() / 1e9) },
        right: None,
        roll,
        roll_left_flange: Some(roll_f),
        z: Some(z),
        z_left_flange: Some(z_f),
        grid_step: None,
    };
    let text = ron::ser::to_string_pretty(&f, ron::ser::PrettyConfig::default()).unwrap();
    std::fs::write(repo_root().join("profiles/aar-new-worn-rail.functions.ron"), format!("// User-supplied contact functions (format: profiles/README.md). Lengths in inches, angles in rad.\n{text}\n")).unwrap();
}

/// Prints the geometry tables quoted in profiles/README.md (run with `--ignored readme`).
#[test]
#[ignore]
fn readme_tables() {
    for (f, pts) in [
        (
            "aar-new-worn-rail.geometry.ron",
            vec![0.0, 0.1, 0.2, 0.3, 0.32, 0.4, 0.5],
        ),
        (
            "heumann-worn-rail.geometry.ron",
            vec![0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8],
        ),
        (
            "s1002-uic60-1in40.geometry.ron",
            vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0],
        ),
    ] {
        let t = shipped(f);
        let u = t.display_unit;
        println!("\n{} (flange clearance {:?} {u}, tan γe {:.4} at {} {u}, linear {:.4}, tape radius {:.4} {u}, tape circle at ±{:.4} {u})", t.name,
            t.flange_clearance_left.map(|v| u.from_si(v)), t.conicity.equivalent, u.from_si(t.conicity.amplitude), t.conicity.linear, u.from_si(t.tape_radius[0]), u.from_si(t.tape_offset[0]));
        println!("| e ({u}) | r_L ({u}) | r_R ({u}) | δ_L (rad) | δ_R (rad) | roll (rad) | z ({u}) | points L |");
        println!("|---|---|---|---|---|---|---|---|");
        for e in pts {
            let r = t.row_near(u.to_si(e));
            println!(
                "| {:.3} | {:.4} | {:.4} | {:.4} | {:.4} | {:.6} | {:.4} | {} |",
                u.from_si(r.shift),
                u.from_si(r.left.main.r),
                u.from_si(r.right.main.r),
                r.left.main.delta,
                r.right.main.delta,
                r.roll,
                u.from_si(r.z),
                r.left.points
            );
        }
        for j in &t.jumps_left {
            println!("jump at {:.5} {u}: tread r {:.4} δ {:.4} (wheel y {:.3}), flange r {:.4} δ {:.4} (wheel y {:.3}); centred contact at ±{:.4} {u} from the wheelset centre", u.from_si(j.shift), u.from_si(j.tread.r), j.tread.delta, u.from_si(j.tread.y_wheel), u.from_si(j.flange.r), j.flange.delta, u.from_si(j.flange.y_wheel), u.from_si(t.row_near(0.0).left.main.y));
        }
        println!(
            "centred contact at y = {:.4} {u} from the wheelset centre",
            u.from_si(t.row_near(0.0).left.main.y)
        );
    }
}

/// A pair whose two-point contact puts the flange point on the straight flange face (a tight
/// 0.5 in throat against a 0.4 in rail gauge corner). Depending on the flange thickness, the
/// tread point at the jump is resolved either as a second contact or only as a local minimum
/// just above the gap tolerance; the thicknesses below include both cases. Either way the two-point configuration must report the tread
/// point's own geometry: its contact angle on the 1:20 cone and a rolling radius continuous
/// with the tread rows just before the jump, while the flange point lies on the 70° face.
#[test]
fn two_point_tread_point_is_its_own_when_the_flange_touches_the_face() {
    let dir = tmp_dir("face-two-point");
    let mut rail = standard::WornRail::default();
    rail.gauge.arcs = vec![(2.0 * INCH, 0.40), (0.4 * INCH, 0.0)];
    let rail = standard::worn_rail(&rail).unwrap();
    let face = 70.0_f64.to_radians();
    for thickness in [1.18788, 1.1879, 1.187905, 1.187915, 1.19] {
        let wheel = standard::aar_1in20(&standard::Aar1in20 {
            throat_radius: 0.5 * INCH,
            flange_thickness: thickness * INCH,
            ..Default::default()
        })
        .unwrap();
        write_aar_pair(&dir, &rail, &wheel);
        let t = compute(&GeometrySpec::load(dir.join("pair.geometry.ron")).unwrap()).unwrap();
        let tp = t.two_point_left.expect("two-point contact");
        assert!(
            (tp.flange.delta - face).abs() < 1e-3,
            "{thickness}: flange point at {} rad, the face is at {face}",
            tp.flange.delta
        );
        assert!(
            (tp.tread.delta - 0.05).abs() < 0.01,
            "{thickness}: tread point angle {} (the flange's is {})",
            tp.tread.delta,
            tp.flange.delta
        );
        let last = t.rows.iter().rfind(|r| r.shift < tp.shift).unwrap();
        assert!(
            (tp.tread.r - last.left.main.r).abs() < 1e-3 * INCH,
            "{thickness}: tread radius {} in, the tread row before the jump {} in",
            tp.tread.r / INCH,
            last.left.main.r / INCH
        );
        assert!(tp.flange.r - tp.tread.r > 0.2 * INCH);
    }
}

/// A pair whose flange-region contact does not continue below the flange clearance (a 0.5 in
/// throat and a 75° face on the worn rail): the computed flange branch starts at the clearance
/// itself. Two-point contact holds the excursion at the clearance only to rounding, so the
/// look-up tables extend that branch by one grid step (linear extrapolation): a look-up a
/// picometre short of the clearance gives the value at the clearance, continuously, and one
/// more than a step short is refused as before.
#[test]
fn flange_branch_ending_at_the_clearance_is_extended_by_one_step() {
    let dir = tmp_dir("flange-branch-at-clearance");
    let rail = standard::worn_rail(&standard::WornRail::default()).unwrap();
    let wheel = standard::aar_1in20(&standard::Aar1in20 {
        throat_radius: 0.5 * INCH,
        flange_angle: 75.0_f64.to_radians(),
        // two-point contact at 0.32 in on the worn rail (bisection to 1e-5 in)
        flange_thickness: 1.22194 * INCH,
        ..Default::default()
    })
    .unwrap();
    write_aar_pair(&dir, &rail, &wheel);
    let t = compute(&GeometrySpec::load(dir.join("pair.geometry.ron")).unwrap()).unwrap();
    let fc = t.flange_clearance_left.unwrap();
    let b = t.branch(ContactMode::LeftFlange).unwrap();
    assert!(
        b.shift(0) > fc - 0.5 * b.step,
        "precondition: the computed flange branch starts at {} in, the clearance is {} in",
        b.shift(0) / INCH,
        fc / INCH
    );
    let ct = ContactTables::from_geometry(&t).unwrap();
    let (lo, _) = ct.range(Side::Left, ContactMode::LeftFlange).unwrap();
    assert!(
        (lo - (b.shift(0) - b.step)).abs() < 1e-15,
        "extended by one step"
    );
    let at = ct.left().flange(fc).unwrap().unwrap();
    let short = ct.left().flange(fc - 1e-12).unwrap().unwrap();
    assert!((short.r - at.r).abs() < 1e-9 && (short.delta - at.delta).abs() < 1e-6);
    assert!(matches!(
        ct.left().flange(b.shift(0) - 1.5 * b.step),
        Err(LookupError::OutOfRange { .. })
    ));
    // the right wheel, mirrored, at the top end of its branch
    let short_r = ct.right().flange(-fc + 1e-12).unwrap().unwrap();
    assert!((short_r.r - at.r).abs() < 1e-9);
}

/// A user's functions file whose excursions are out of order is refused naming the
/// excursions' field (`left.tread.e`), not one of the value lists read against them; a value
/// list of the wrong length names that list.
#[test]
fn functions_file_errors_name_the_offending_list() {
    use dycurv_rail::contact_geometry::{ContactFunctions, GeometryError};
    let path = repo_root().join("profiles/aar-new-worn-rail.functions.ron");
    let good = ContactFunctions::load(&path).unwrap();
    let field_of = |f: &ContactFunctions| match f.to_tables(&path) {
        Err(GeometryError::Functions { field, .. }) => field,
        other => panic!("expected a functions error, got {:?}", other.map(|_| ())),
    };
    let mut swapped = good.clone();
    swapped.left.tread.e.swap(1, 2);
    assert_eq!(field_of(&swapped), "left.tread.e");
    let mut short = good.clone();
    short.left.tread.delta.pop();
    assert_eq!(field_of(&short), "left.tread.delta");
}
