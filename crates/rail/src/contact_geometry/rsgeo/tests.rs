//! Tests of the `RSGEO.dat` reader: DYTSI's shared table against the figures stated in its
//! description (`shared/reference/peers/dytsi/MODEL.md`, section 3), the interpolation, the
//! Hertz quantities and every malformed-table error.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use proptest::prelude::*;

use super::*;
use crate::creep::{complete_elliptic_integrals, Material};

const SHARED: &str = "shared/reference/peers/dytsi/RSGEO.dat";

/// DYTSI's table, found in the first ancestor of the crate holding `shared/`; `None` (with
/// the reason printed) when it is absent.
fn shared_table() -> Option<RsgeoTable> {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let Some(path) = manifest
        .ancestors()
        .map(|a| a.join(SHARED))
        .find(|p| p.is_file())
    else {
        eprintln!(
            "skipped: {SHARED} not found in any ancestor of {}",
            manifest.display()
        );
        return None;
    };
    match RsgeoTable::load(&path) {
        Ok(t) => Some(t),
        Err(e) => panic!("{e}"),
    }
}

fn index_of(t: &RsgeoTable, y: f64) -> usize {
    t.columns[0]
        .iter()
        .position(|&v| (v - y).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no row at y = {y}"))
}

fn columns_of(r: &RsgeoRow) -> [f64; USED_COLUMNS] {
    [
        r.y,
        r.normal_force,
        r.contact_angle,
        r.semi_axis_a,
        r.semi_axis_b,
        r.lateral_distance,
        r.rolling_radius,
        r.c11,
        r.c22,
        r.c23,
        r.vertical_position,
        r.penetration,
    ]
}

// ---------------------------------------------------------------------------------------------
// DYTSI's table
// ---------------------------------------------------------------------------------------------

#[test]
fn shared_table_has_3402_rows_on_a_1e5_grid() {
    let Some(t) = shared_table() else { return };
    assert_eq!(t.len(), 3402);
    let (min, max) = t.y_range();
    assert!((min + 0.017).abs() < 1e-15, "{min}");
    assert!((max - 0.01701).abs() < 1e-15, "{max}");
    for (k, &y) in t.columns[0].iter().enumerate() {
        let expected = -0.017 + 1e-5 * k as f64;
        assert!((y - expected).abs() < 1e-12, "row {k}: {y} vs {expected}");
    }
}

#[test]
fn shared_table_at_zero_matches_the_printed_values() {
    let Some(t) = shared_table() else { return };
    for interpolation in [RsgeoInterpolation::Linear, RsgeoInterpolation::CubicSpline] {
        let r = t.clone().with_interpolation(interpolation).at(0.0).unwrap();
        // within half a unit of the last printed digit
        let printed = |value: f64, printed: f64, unit: f64| {
            assert!(
                (value - printed).abs() <= 0.5 * unit * (1.0 + 1e-6),
                "{value} vs {printed}"
            )
        };
        printed(r.normal_force, 66661.2, 0.1);
        printed(r.contact_angle, 0.014223, 1e-6);
        printed(r.rolling_radius, 0.4248829, 1e-7);
        printed(r.penetration, 7.0108e-5, 1e-9);
        printed(r.semi_axis_a, 5.9519e-3, 1e-7);
        printed(r.semi_axis_b, 6.6526e-3, 1e-7);
        printed(r.lateral_distance, 0.756301, 1e-6);
        printed(r.c11, 4.12457, 1e-5);
        printed(r.c22, 3.56310, 1e-5);
        printed(r.c23, 1.37032, 1e-5);
        printed(r.vertical_position, -5.906e-5, 1e-8);
    }
}

#[test]
fn equivalent_conicity_at_2_and_5_mm() {
    let Some(t) = shared_table() else { return };
    for interpolation in [RsgeoInterpolation::Linear, RsgeoInterpolation::CubicSpline] {
        let t = t.clone().with_interpolation(interpolation);
        for (y, printed) in [(0.002, 0.035), (0.005, 0.092)] {
            let dr = t.left(y).unwrap().rolling_radius - t.right(y).unwrap().rolling_radius;
            let gamma = dr / (2.0 * y);
            assert!(
                (gamma - printed).abs() <= 5e-4,
                "y = {y}: {gamma} vs {printed}"
            );
        }
    }
}

#[test]
fn left_flange_jump_between_8_84_and_8_85_mm() {
    let Some(t) = shared_table() else { return };
    let k = index_of(&t, 0.00884);
    let (before, after) = (t.row(k).unwrap(), t.row(k + 1).unwrap());
    assert!((after.y - 0.00885).abs() < 1e-12);
    assert!(
        (before.contact_angle - 0.99).abs() <= 0.005,
        "{}",
        before.contact_angle
    );
    assert!(
        (after.contact_angle - 1.10).abs() <= 0.005,
        "{}",
        after.contact_angle
    );
    assert!((before.rolling_radius - 0.43447).abs() <= 5e-6);
    assert!((after.rolling_radius - 0.43575).abs() <= 5e-6);
    // the largest step of delta in the table, over a thousand times the one at the centre
    let jump = after.contact_angle - before.contact_angle;
    let delta = &t.columns[2];
    let steps: Vec<f64> = delta.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let largest = steps.iter().copied().fold(0.0, f64::max);
    assert_eq!(jump, largest);
    let centre = index_of(&t, 0.0);
    assert!(jump > 1000.0 * steps[centre], "{jump} vs {}", steps[centre]);
}

#[test]
fn shifted_left_the_left_wheel_rolls_on_the_larger_radius_nearer_the_flange() {
    let Some(t) = shared_table() else { return };
    let y = 0.005;
    let (l, r) = (t.left(y).unwrap(), t.right(y).unwrap());
    assert_eq!(
        r,
        RsgeoRow {
            y: -y,
            ..t.at(-y).unwrap()
        }
    );
    assert!(l.rolling_radius > r.rolling_radius);
    // the contact on the left wheel moves towards its flange, i.e. towards the centre
    assert!(l.lateral_distance < r.lateral_distance);
    assert!(l.contact_angle > r.contact_angle);
}

#[test]
fn out_of_range_is_an_error_not_a_clamp() {
    let Some(t) = shared_table() else { return };
    let (min, max) = t.y_range();
    assert!(t.at(min).is_ok() && t.at(max).is_ok());
    for y in [
        min - 1e-9,
        max + 1e-9,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ] {
        assert!(matches!(
            t.at(y),
            Err(RsgeoLookupError::OutOfRange { y: v, .. }) if v.to_bits() == y.to_bits()
        ));
    }
    // the right wheel reads the row at -y: y = -max is in range for it, y = max is not
    assert!(t.right(-max).is_ok());
    assert!(t.right(max).is_err());
}

// ---------------------------------------------------------------------------------------------
// Interpolation
// ---------------------------------------------------------------------------------------------

#[test]
fn both_interpolations_pass_through_every_node() {
    let Some(t) = shared_table() else { return };
    for interpolation in [RsgeoInterpolation::Linear, RsgeoInterpolation::CubicSpline] {
        let t = t.clone().with_interpolation(interpolation);
        for row in t.rows() {
            assert_eq!(t.at(row.y).unwrap(), row);
        }
    }
}

#[test]
fn spline_is_continuous_at_the_nodes() {
    let Some(t) = shared_table() else { return };
    let t = t.with_interpolation(RsgeoInterpolation::CubicSpline);
    let x = &t.columns[0];
    for k in 1..x.len() - 1 {
        let eps = 1e-6 * (x[k + 1] - x[k]);
        let lo = columns_of(&t.at(x[k] - eps).unwrap());
        let hi = columns_of(&t.at(x[k] + eps).unwrap());
        for c in 1..USED_COLUMNS {
            let v = &t.columns[c];
            let local = (v[k + 1] - v[k]).abs().max((v[k] - v[k - 1]).abs());
            let tol = 1e-4 * local + 4.0 * eps * t.slopes[c][k].abs() + 1e-14 * v[k].abs();
            assert!(
                (hi[c] - lo[c]).abs() <= tol,
                "column {c} at node {k}: {} vs {}",
                lo[c],
                hi[c]
            );
        }
    }
}

#[test]
fn spline_is_natural_and_c2() {
    // Second derivatives of each cubic piece at its ends, from values and slopes.
    let Some(t) = shared_table() else { return };
    let x = &t.columns[0];
    let n = x.len();
    for c in 1..USED_COLUMNS {
        let (v, d) = (&t.columns[c], &t.slopes[c]);
        let second = |i: usize| {
            let h = x[i + 1] - x[i];
            let dy = v[i + 1] - v[i];
            let start = (6.0 * dy - h * (4.0 * d[i] + 2.0 * d[i + 1])) / (h * h);
            let end = (-6.0 * dy + h * (2.0 * d[i] + 4.0 * d[i + 1])) / (h * h);
            (start, end)
        };
        let scale = (0..n - 1)
            .map(|i| second(i).0.abs())
            .fold(0.0, f64::max)
            .max(1e-300);
        assert!(second(0).0.abs() <= 1e-6 * scale, "column {c}: start");
        assert!(second(n - 2).1.abs() <= 1e-6 * scale, "column {c}: end");
        for i in 0..n - 2 {
            let (left, right) = (second(i).1, second(i + 1).0);
            assert!(
                (left - right).abs() <= 1e-6 * scale,
                "column {c} at node {}: {left} vs {right}",
                i + 1
            );
        }
    }
}

#[test]
fn linear_interpolation_at_midpoints_is_the_mean() {
    let Some(t) = shared_table() else { return };
    let t = t.with_interpolation(RsgeoInterpolation::Linear);
    let rows: Vec<RsgeoRow> = t.rows().collect();
    for w in rows.windows(2) {
        let (a, b) = (columns_of(&w[0]), columns_of(&w[1]));
        let mid = columns_of(&t.at(0.5 * (a[0] + b[0])).unwrap());
        for c in 1..USED_COLUMNS {
            let mean = 0.5 * (a[c] + b[c]);
            assert!(
                (mid[c] - mean).abs() <= 1e-9 * a[c].abs().max(b[c].abs()),
                "column {c} at y = {}: {} vs {mean}",
                mid[0],
                mid[c]
            );
        }
    }
}

/// A row of 13 valid fields at `y` with the normal force `n0`.
fn row_text(y: f64, n0: f64) -> String {
    format!("{y:e} {n0:e} 0.014 5.9e-3 6.6e-3 0.756 0.425 4.1 3.5 1.3 -5.9e-5 7.0e-5 0")
}

const HEADER: &str = "\"y\"\t\"N\"\t\"d\"\t\"a\"\t\"b\"\t\"l\"\t\"r\"\t\"c11\"\t\"c22\"\t\"c23\"\t\"z\"\t\"q\"\t\"u\"";

#[test]
fn natural_spline_of_three_nodes_by_hand() {
    // Nodes (0, 1), (1, 2), (2, 1), natural ends: M1 = -3 and S(0.5) = 1 + 0.6875 (by hand
    // from the spline's moment equations); linear gives 1.5.
    let text = format!(
        "#\n{HEADER}\n{}\n{}\n{}\n",
        row_text(0.0, 1.0),
        row_text(1.0, 2.0),
        row_text(2.0, 1.0)
    );
    let t = RsgeoTable::parse(&text, "three.dat").unwrap();
    assert_eq!(t.interpolation(), RsgeoInterpolation::CubicSpline);
    for y in [0.5, 1.5] {
        assert!((t.at(y).unwrap().normal_force - 1.6875).abs() < 1e-14);
        // a constant column stays constant
        assert!((t.at(y).unwrap().rolling_radius - 0.425).abs() < 1e-15);
    }
    let t = t.with_interpolation(RsgeoInterpolation::Linear);
    assert!((t.at(0.5).unwrap().normal_force - 1.5).abs() < 1e-15);
}

// ---------------------------------------------------------------------------------------------
// Hertz quantities
// ---------------------------------------------------------------------------------------------

#[test]
fn hertz_constant_agrees_with_the_semi_axes_and_steel() {
    // Hertz's approach from the ellipse: d = 3 N K(m) / (2 pi a_maj E*), m = 1 - (a_min /
    // a_maj)^2 (Johnson, Contact Mechanics, eq. 4.40 with p0 = 3N / (2 pi a b)); steel
    // E = 2.1e11 Pa, nu = 0.3.
    let Some(t) = shared_table() else { return };
    let r = t.at(0.0).unwrap();
    let steel = Material {
        youngs_modulus: 2.1e11,
        poisson_ratio: 0.3,
    };
    let (amaj, amin) = if r.semi_axis_a > r.semi_axis_b {
        (r.semi_axis_a, r.semi_axis_b)
    } else {
        (r.semi_axis_b, r.semi_axis_a)
    };
    let (k, _) = complete_elliptic_integrals(1.0 - (amin / amaj).powi(2));
    let d = 3.0 * r.normal_force * k / (2.0 * PI * amaj * steel.contact_modulus());
    let from_ellipse = r.normal_force / d.powf(1.5);
    let ratio = from_ellipse / r.hertz_constant();
    eprintln!(
        "Hertz constant: table {:e}, from the ellipse {:e}, ratio {ratio}",
        r.hertz_constant(),
        from_ellipse
    );
    assert!((ratio - 1.0).abs() < 0.05, "{ratio}");
}

#[test]
fn hertz_scaling_at_fixed_geometry() {
    let Some(t) = shared_table() else { return };
    for row in t.rows().step_by(97) {
        // N = N0 at q0; eight times the force at four times the penetration
        assert!((row.normal_force_at(row.penetration) / row.normal_force - 1.0).abs() < 1e-14);
        let n4 = row.normal_force_at(4.0 * row.penetration);
        assert!((n4 / (8.0 * row.normal_force) - 1.0).abs() < 1e-14);
        // the semi-axes double at eight times the force
        let (a, b) = row.semi_axes_at(8.0 * row.normal_force).unwrap();
        assert!((a / (2.0 * row.semi_axis_a) - 1.0).abs() < 1e-14);
        assert!((b / (2.0 * row.semi_axis_b) - 1.0).abs() < 1e-14);
        // Hertz: a^2 / q is independent of the load (a ~ N^1/3, q ~ N^2/3)
        let q = 0.3 * row.penetration;
        let (a, _) = row.semi_axes_at(row.normal_force_at(q)).unwrap();
        let invariant = row.semi_axis_a.powi(2) / row.penetration;
        assert!((a * a / q / invariant - 1.0).abs() < 1e-12);
        // no contact, no force; no semi-axes for a negative force
        assert_eq!(row.normal_force_at(-1e-6), 0.0);
        assert_eq!(row.semi_axes_at(0.0), Some((0.0, 0.0)));
        assert_eq!(row.semi_axes_at(-1.0), None);
        assert_eq!(row.semi_axes_at(f64::NAN), None);
    }
}

// ---------------------------------------------------------------------------------------------
// Malformed tables
// ---------------------------------------------------------------------------------------------

fn parse(text: &str) -> Result<RsgeoTable, RsgeoError> {
    RsgeoTable::parse(text, "bad.dat")
}

/// A valid table of `n` rows (lines 3 ..= n + 2), without a trailing newline.
fn valid(n: usize) -> Vec<String> {
    let mut lines = vec!["#".to_string(), HEADER.to_string()];
    lines.extend((0..n).map(|k| row_text(1e-5 * k as f64, 66661.2)));
    lines
}

/// `valid(3)` with field `field` (0-based) of line `line` (1-based) replaced by `value`.
fn with_field(line: usize, field: usize, value: &str) -> String {
    let mut lines = valid(3);
    let mut fields: Vec<String> = lines[line - 1].split(' ').map(String::from).collect();
    fields[field] = value.to_string();
    lines[line - 1] = fields.join(" ");
    lines.join("\n")
}

#[test]
fn the_last_row_is_read_without_a_trailing_blank_line() {
    let lines = valid(3);
    let bare = parse(&lines.join("\n")).unwrap();
    let blank = parse(&(lines.join("\r\n") + "\r\n\r\n")).unwrap();
    assert_eq!(bare.len(), 3);
    assert_eq!(bare.columns, blank.columns);
    assert_eq!(bare.path(), Path::new("bad.dat"));
}

#[test]
fn empty_file() {
    for text in ["", "\n", "  \n\t\n", "\u{feff}"] {
        assert!(
            matches!(parse(text), Err(RsgeoError::Empty { .. })),
            "{text:?}"
        );
    }
}

#[test]
fn missing_table_mark() {
    let text = valid(3)[1..].join("\n");
    assert!(matches!(
        parse(&format!("\n{text}")),
        Err(RsgeoError::MissingTableMark { line: 2, .. })
    ));
}

#[test]
fn missing_header() {
    assert!(matches!(
        parse("\n#\n\n"),
        Err(RsgeoError::MissingHeader { line: 2, ref found, .. }) if found == "end of file"
    ));
    // a row where the header should be
    let mut lines = valid(3);
    lines.remove(1);
    assert!(matches!(
        parse(&lines.join("\n")),
        Err(RsgeoError::MissingHeader { line: 2, .. })
    ));
    // a name without quotes
    let mut lines = valid(3);
    lines[1] = lines[1].replacen("\"y\"", "y", 1);
    assert!(matches!(
        parse(&lines.join("\n")),
        Err(RsgeoError::MissingHeader { line: 2, .. })
    ));
}

#[test]
fn short_or_long_header() {
    for (header, found) in [
        (HEADER.rsplit_once('\t').unwrap().0.to_string(), 12),
        (format!("{HEADER}\t\"extra\""), 14),
    ] {
        let mut lines = valid(3);
        lines[1] = header;
        assert!(matches!(
            parse(&lines.join("\n")),
            Err(RsgeoError::HeaderColumns { line: 2, found: f, expected: 13, .. }) if f == found
        ));
    }
}

#[test]
fn row_with_the_wrong_number_of_fields() {
    let mut lines = valid(3);
    lines[3].push_str(" 0");
    assert!(matches!(
        parse(&lines.join("\n")),
        Err(RsgeoError::FieldCount {
            line: 4,
            found: 14,
            expected: 13,
            ..
        })
    ));
    let mut lines = valid(3);
    lines[4] = lines[4].rsplit_once(' ').unwrap().0.to_string();
    assert!(matches!(
        parse(&lines.join("\n")),
        Err(RsgeoError::FieldCount {
            line: 5,
            found: 12,
            ..
        })
    ));
}

#[test]
fn non_numeric_value() {
    let e = parse(&with_field(4, 2, "0.0l4")).unwrap_err();
    assert!(
        matches!(e, RsgeoError::NotANumber { line: 4, column, .. } if column == COLUMNS[2]),
        "{e}"
    );
    assert!(e.to_string().contains("bad.dat:4:"), "{e}");
    assert!(e.to_string().contains("contact angle"), "{e}");
}

#[test]
fn non_finite_value() {
    for (field, value) in [(1, "inf"), (9, "NaN"), (12, "-infinity")] {
        assert!(matches!(
            parse(&with_field(5, field, value)),
            Err(RsgeoError::NonFinite { line: 5, column, .. }) if column == COLUMNS[field]
        ));
    }
}

#[test]
fn abscissa_not_strictly_increasing() {
    // line 4 repeats line 3's y; line 5 goes back
    for (line, y) in [(4, "0e0"), (5, "-1e-5")] {
        assert!(matches!(
            parse(&with_field(line, 0, y)),
            Err(RsgeoError::NotIncreasing { line: l, column, .. }) if l == line && column == COLUMNS[0]
        ));
    }
}

#[test]
fn non_positive_quantities() {
    for field in [1, 3, 4, 6, 7, 8, 11] {
        for value in ["0", "-1e-3"] {
            assert!(
                matches!(
                    parse(&with_field(4, field, value)),
                    Err(RsgeoError::NotPositive { line: 4, column, .. }) if column == COLUMNS[field]
                ),
                "field {field} = {value}"
            );
        }
    }
    // the contact angle, the lateral distance, C23 and the vertical coordinate may be negative
    for field in [2, 5, 9, 10, 12] {
        assert!(
            parse(&with_field(4, field, "-1e-3")).is_ok(),
            "field {field}"
        );
    }
}

#[test]
fn fewer_than_two_rows() {
    for n in [0, 1] {
        assert!(matches!(
            parse(&valid(n).join("\n")),
            Err(RsgeoError::TooFewRows { rows, line, .. }) if rows == n && line == n + 2
        ));
    }
}

#[test]
fn a_second_table_is_refused() {
    let mut lines = valid(3);
    lines.extend(valid(3));
    assert!(matches!(
        parse(&lines.join("\n")),
        Err(RsgeoError::MultipleTables { line: 6, .. })
    ));
}

#[test]
fn unreadable_file() {
    let missing = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("no-such-RSGEO.dat");
    let e = RsgeoTable::load(&missing).unwrap_err();
    assert!(matches!(e, RsgeoError::Io { ref path, .. } if *path == missing));
    // a directory cannot be read as text
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    assert!(matches!(RsgeoTable::load(dir), Err(RsgeoError::Io { .. })));
}

proptest! {
    #[test]
    fn no_input_panics(text in "[#\" \t\n0-9eE.+\\-naifNAy]{0,300}") {
        let _ = parse(&text);
        let _ = parse(&format!("#\n{HEADER}\n{text}"));
    }

    #[test]
    fn no_lookup_panics(y in proptest::num::f64::ANY) {
        let t = parse(&valid(4).join("\n")).unwrap();
        for i in [RsgeoInterpolation::Linear, RsgeoInterpolation::CubicSpline] {
            let t = t.clone().with_interpolation(i);
            let in_range = (0.0..=3e-5).contains(&y);
            prop_assert_eq!(t.at(y).is_ok(), in_range);
            prop_assert_eq!(t.right(-y).is_ok(), in_range);
        }
    }
}
