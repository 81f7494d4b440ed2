//! The equivalent conicity against amplitude (`conicity_function`) against the closed-form
//! small-amplitude conicity of circular-arc profiles.

use std::path::PathBuf;

use dycurv_rail::contact_geometry::{
    compute, conicity_function, AmplitudeLimit, GeometrySpec, GeometrySpecFile, GeometryTable,
    NominalRadius, Numerics, ShiftRange, WheelSpacing,
};
use dycurv_rail::profile::standard::{rail_head, HeadSide};
use dycurv_rail::profile::{LengthUnit, Profile, ProfileKind};

/// A wheel whose tread is one circular arc of radius `rw` (m) through the tape point with
/// slope `slope` there, centre on the rail side (a worn, hollow tread), over ±60 mm.
fn arc_wheel(rw: f64, slope: f64) -> Profile {
    let t0 = slope.atan();
    let c = (rw * t0.sin(), -rw * t0.cos());
    let pts: Vec<(f64, f64)> = (0..=240)
        .map(|i| {
            let y = -0.06 + 0.12 * i as f64 / 240.0;
            (y, c.1 + (rw * rw - (y - c.0) * (y - c.0)).sqrt())
        })
        .collect();
    Profile::from_points(
        ProfileKind::Wheel,
        "arc wheel",
        &["test wheel: one arc"],
        &pts,
    )
    .unwrap()
}

/// A rail head whose crown is one arc of radius `rr` (m) to 0.12 rad each side, then R13 mm
/// corners and 1:20 flanks.
fn arc_rail(rr: f64) -> Profile {
    let side = HeadSide {
        arcs: vec![(0.013, 0.0)],
        crown_end: 0.12,
        flank_slope: 20.0,
        depth: 0.035,
    };
    rail_head("arc rail", &["test rail: one crown arc"], rr, &side, &side).unwrap()
}

fn table(wheel: Profile, rail: Profile, tag: &str) -> (GeometrySpec, GeometryTable) {
    let dir = std::env::temp_dir().join(format!("dycurv-conicity-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (wp, rp) = (dir.join("wheel.profile"), dir.join("rail.profile"));
    std::fs::write(&wp, wheel.to_native_string(LengthUnit::Mm, 9)).unwrap();
    std::fs::write(&rp, rail.to_native_string(LengthUnit::Mm, 9)).unwrap();
    let file = GeometrySpecFile {
        name: tag.into(),
        description: None,
        units: LengthUnit::Mm,
        wheel: wp,
        wheel_right: None,
        rail: rp,
        rail_right: None,
        wheel_spacing: WheelSpacing::TapeCircles(1500.0),
        radius: NominalRadius::TapeCircle(460.0),
        radius_right: None,
        gauge: 1435.0,
        gauge_height: 14.0,
        rail_inclination: None,
        shift: ShiftRange {
            max: 3.0,
            min: None,
            step: 0.05,
        },
        display_unit: LengthUnit::Mm,
        conicity_amplitude: 1.0,
        numerics: Numerics::default(),
    };
    let spec = GeometrySpec::from_file(file, &PathBuf::from(&dir).join("spec.ron")).unwrap();
    let t = compute(&spec).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (spec, t)
}

/// Closed-form small-amplitude equivalent conicity of a symmetric wheelset whose wheels touch
/// their rails with a circular-arc wheel profile of transverse radius `rw` on a circular-arc
/// rail head of radius `rr` (both centres on the rail side of the contact, `rw > rr`; `rw`
/// infinite for a cone), contact angle `d0` in the centred position, the contacts `l0` either
/// side of the wheelset centre and rolling radius `r0`:
///
/// `λ = sin d0 (l0 + rr sin d0) / (l0 cos d0 − r0 sin d0) · rw / (rw − rr)`
///
/// (Wickens' result; for small angles `λ = d0 rw (l0 + rr d0) / ((rw − rr)(l0 − r0 d0))`).
///
/// Derivation, to first order in the shift `y`, roll `φ` (left side up) and rise `z`: each
/// contact keeps the distance of the two arc centres at `D = rw − rr`. The left wheel's arc
/// centre sits `r0 + rw cos d0` below the axle and `l0 + rw sin d0` outboard; moving it with the
/// wheelset and projecting on the contact normal `n = (−sin d0, cos d0)` gives
/// `−y sin d0 − φ r0 sin d0 + z cos d0 + φ l0 cos d0 = 0`, and the mirror image on the right;
/// so `z = 0` and `φ = y sin d0 / (l0 cos d0 − r0 sin d0)` (independent of the radii). The
/// normal turns by `Δδ_L = t·Δc / D` (t the tangent), `Δδ_L = [y cos d0 + φ (rw + r0 cos d0 +
/// l0 sin d0)] / D`; the contact moves round the wheel arc by the wheel-frame angle `Δδ_L − φ`,
/// so `Δr_L = rw sin d0 (Δδ_L − φ)` and `Δr_R = −Δr_L`. Then `λ = Δr / (2y) = Δr_L / y`, which
/// simplifies to the formula. For `rw → ∞` it is the cone's `tan d0 (1 + tan d0 (r0 + rr)/l0)`
/// to first order in `tan d0`, and for `rr → 0` (knife-edge rail) `tan d0 · l0 / (l0 − r0 tan d0)`.
fn wickens(rw: f64, rr: f64, d0: f64, l0: f64, r0: f64) -> f64 {
    let (s, c) = d0.sin_cos();
    s * (l0 + rr * s) / (l0 * c - r0 * s) * rw / (rw - rr)
}

/// A hollow arc wheel (R600 mm, slope 1:20 at the tape line) on a rail crown of R300 mm: the
/// linear conicity and the equivalent conicity at the smallest amplitude (0.5 mm) equal the
/// closed form (about 0.105, twice the 1:20 cone's: the contact runs round the conformal
/// arcs), the function starts at 0.5 mm in 0.5 mm steps and, with no flange, ends inside the
/// shift range. The centred contact angle, half-distance and radius are read from the table's
/// centred row (where the contact sits depends on the placement, not on the formula).
#[test]
fn circular_arc_pair_gives_the_closed_form_conicity() {
    let (rw, rr) = (0.6, 0.3);
    let (spec, t) = table(arc_wheel(rw, 0.05), arc_rail(rr), "arcs");
    let c = t.row_near(0.0);
    let (d0, l0, r0) = (c.left.main.delta, c.left.main.y.abs(), c.left.main.r);
    assert!((d0 - 0.05).abs() < 0.02, "centred contact angle {d0}");
    let expected = wickens(rw, rr, d0, l0, r0);
    assert!(expected > 0.09 && expected < 0.12, "{expected}");
    assert!(
        (t.conicity.linear - expected).abs() < 2e-3 * expected,
        "linear conicity {} against {expected}",
        t.conicity.linear
    );
    let f = conicity_function(&spec, &t).unwrap();
    assert_eq!(f.limit_kind, AmplitudeLimit::ShiftRange);
    assert!((f.limit - 3.0e-3).abs() < 1e-12);
    let amps: Vec<f64> = f.points.iter().map(|p| p.amplitude).collect();
    assert_eq!(amps.len(), 5, "{amps:?}");
    assert!((amps[0] - 0.5e-3).abs() < 1e-15 && (amps[4] - 2.5e-3).abs() < 1e-15);
    let first = f.points[0];
    for (what, v) in [
        ("tan gamma_e", first.equivalent),
        ("delta r / 2y", first.delta_r_ratio),
    ] {
        assert!(
            (v - expected).abs() < 1e-2 * expected,
            "{what} at 0.5 mm: {v} against {expected}"
        );
    }
    assert!(
        first.intercept.abs() < 1e-9,
        "symmetric pair: {}",
        first.intercept
    );
}

/// The same rail with a 1:20 cone (the closed form with `rw` infinite): the conicity is the
/// same at every amplitude to the end of the shift range, and differs from the bare taper
/// 0.05 by the roll and crown terms (about 5 %), so the test sees them.
#[test]
fn cone_gives_its_conicity_at_every_amplitude() {
    let cone = dycurv_rail::profile::standard::cone(0.05, -0.06, 0.06, 241).unwrap();
    let (spec, t) = table(cone, arc_rail(0.3), "cone");
    let c = t.row_near(0.0);
    let (d0, l0, r0) = (c.left.main.delta, c.left.main.y.abs(), c.left.main.r);
    assert!((d0 - 0.05f64.atan()).abs() < 1e-9, "{d0}");
    let (s, co) = d0.sin_cos();
    let expected = s * (l0 + 0.3 * s) / (l0 * co - r0 * s);
    assert!((expected / 0.05 - 1.0) > 0.04, "{expected}");
    let f = conicity_function(&spec, &t).unwrap();
    assert_eq!(f.points.len(), 5);
    for p in &f.points {
        for (what, v) in [
            ("tan gamma_e", p.equivalent),
            ("delta r / 2y", p.delta_r_ratio),
        ] {
            assert!(
                (v - expected).abs() < 1e-3 * expected,
                "{what} at {} mm: {v} against {expected}",
                p.amplitude * 1e3
            );
        }
    }
}
