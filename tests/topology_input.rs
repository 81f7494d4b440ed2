//! Bad topology files are refused as a user meets them: `dycurv run` exits with 2, its
//! message names the file, the line of the offending entry and the field's path, and it
//! writes nothing. Each case is a shipped topology file with one edit (models/README.md and
//! models/topology.md, "Validation and error messages").

use std::path::{Path, PathBuf};

mod common;

use common::{dycurv, scratch, text};

const WAGON: &str = "models/two-axle-wagon.ron";
const BOGIE3: &str = "models/three-axle-bogie-car.ron";
const SCENARIO: &str = "models/scenarios/curve-entry-3000m.ron";

/// One bad file: `base` with each `(from, to)` of `edits` made once, the error expected at
/// the line holding `line_of` (plus `offset` lines) and naming `field`.
struct Case {
    name: &'static str,
    base: &'static str,
    edits: &'static [(&'static str, &'static str)],
    line_of: &'static str,
    offset: isize,
    field: &'static str,
    /// A part of the message saying what is wrong.
    says: &'static str,
}

/// The edited file, written under the test target's temporary folder, and its text.
fn variant(c: &Case) -> (PathBuf, String) {
    let mut t = std::fs::read_to_string(c.base).unwrap();
    for (from, to) in c.edits {
        assert!(t.contains(from), "{}: no `{from}` in {}", c.name, c.base);
        t = t.replacen(from, to, 1);
    }
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("topology-input");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{}.ron", c.name));
    std::fs::write(&p, &t).unwrap();
    (p, t)
}

/// The line (from 1) of the first line of `text` holding `s`.
fn line_holding(text: &str, s: &str) -> usize {
    text.lines()
        .position(|l| l.contains(s))
        .unwrap_or_else(|| panic!("no line holds `{s}`"))
        + 1
}

fn refused(c: &Case) {
    let (file, t) = variant(c);
    let line = line_holding(&t, c.line_of).saturating_add_signed(c.offset);
    let out = scratch(c.name);
    let o = dycurv(&[
        "run",
        file.to_str().unwrap(),
        "--scenario",
        SCENARIO,
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}: {err}", c.name);
    let at = format!("{}:{line}:", file.display());
    assert!(err.contains(&at), "{}: `{at}` not in: {err}", c.name);
    let field = format!("field `{}`", c.field);
    assert!(err.contains(&field), "{}: `{field}` not in: {err}", c.name);
    assert!(
        err.contains(c.says),
        "{}: `{}` not in: {err}",
        c.name,
        c.says
    );
    assert!(
        !err.contains("internal error") && !err.contains("panicked"),
        "{}: {err}",
        c.name
    );
    assert!(!out.exists(), "{}: the output folder was written", c.name);
}

#[test]
fn the_shipped_topology_files_run_unchanged_as_copies() {
    // the base of every case below is valid: the copy expands without error
    for base in [WAGON, BOGIE3] {
        let c = Case {
            name: if base == WAGON {
                "wagon-copy"
            } else {
                "bogie3-copy"
            },
            base,
            edits: &[],
            line_of: "",
            offset: 0,
            field: "",
            says: "",
        };
        let (file, _) = variant(&c);
        let out = scratch(c.name);
        let o = dycurv(&[
            "expand",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{base}: {}", text(&o.stderr));
        assert!(out.exists());
    }
}

#[test]
fn an_element_on_an_unknown_body_is_refused_at_its_marker() {
    refused(&Case {
        name: "unknown-body",
        base: WAGON,
        edits: &[(
            "to: (body: \"carbody\", pos: (4.0, 0.0, -1.34))",
            "to: (body: \"carbdy\", pos: (4.0, 0.0, -1.34))",
        )],
        line_of: "carbdy",
        offset: 0,
        field: "elements[0].to.body",
        says: "unknown body \"carbdy\"",
    });
}

#[test]
fn an_unknown_element_kind_is_refused_at_its_entry() {
    refused(&Case {
        name: "unknown-kind",
        base: WAGON,
        edits: &[(
            "SpringDamper(name: \"{front}.lateral\"",
            "SpringDampr(name: \"{front}.lateral\"",
        )],
        line_of: "SpringDampr",
        offset: 0,
        field: "elements[0]",
        says: "SpringDampr",
    });
}

#[test]
fn an_element_between_a_body_and_itself_is_refused() {
    refused(&Case {
        name: "self-connection",
        base: WAGON,
        edits: &[(
            "to: (body: \"carbody\", pos: (4.0, 0.0, -1.34)), k: (0.0, 5.0e5, 0.0)",
            "to: (body: \"front\", pos: (4.0, 0.0, -1.34)), k: (0.0, 5.0e5, 0.0)",
        )],
        line_of: "to: (body: \"front\"",
        offset: 0,
        field: "elements[0].to.body",
        says: "to itself",
    });
}

#[test]
fn a_free_direction_without_inertia_is_refused() {
    refused(&Case {
        name: "zero-inertia",
        base: WAGON,
        edits: &[(
            "inertia: (3.0e4, 2.0e5, 2.0e5)",
            "inertia: (3.0e4, 2.0e5, 0.0)",
        )],
        line_of: "inertia: (3.0e4, 2.0e5, 0.0)",
        offset: 0,
        field: "bodies[0].inertia[2]",
        says: "yaw is free but its moment of inertia is zero",
    });
}

#[test]
fn an_assembly_placed_twice_at_one_station_is_refused() {
    refused(&Case {
        name: "placed-twice",
        base: BOGIE3,
        edits: &[("station: -5.0,", "station: 5.0,")],
        line_of: "station: 5.0,",
        offset: 0,
        field: "place[1].station",
        says: "placed twice at station 5",
    });
}

#[test]
fn a_cycle_of_couplings_is_refused() {
    // the carbody's height follows a ballast body's, whose height follows the carbody's
    refused(&Case {
        name: "coupling-cycle",
        base: WAGON,
        edits: &[
            (
                "(body: \"rear\", dir: Z, coef: 0.4444444444444444)",
                "(body: \"ballast\", dir: Z, coef: 0.4444444444444444)",
            ),
            (
                "        ),\n    ],\n    wheelsets: [",
                "        ),\n        (name: \"ballast\", role: Other, mass: 1000.0, inertia: (1.0, 1.0, 1.0),\n            height: 1.0, couplings: [(dir: Z, terms: [(body: \"carbody\", dir: Z, coef: 1.0)])]),\n    ],\n    wheelsets: [",
            ),
        ],
        line_of: "couplings: [(dir: Z",
        offset: 0,
        field: "bodies[0].couplings",
        says: "a cycle of couplings among the bodies carbody, ballast",
    });
}

#[test]
fn an_unknown_wheelset_type_is_refused() {
    refused(&Case {
        name: "unknown-type",
        base: WAGON,
        edits: &[(
            "(name: \"rear\", type: \"conical\"",
            "(name: \"rear\", type: \"conicall\"",
        )],
        line_of: "conicall",
        offset: 0,
        field: "wheelsets[1].type",
        says: "unknown wheelset type \"conicall\"",
    });
}

#[test]
fn mass_and_weight_both_given_are_refused_at_the_body() {
    refused(&Case {
        name: "mass-and-weight",
        base: WAGON,
        edits: &[(
            "mass: 20000.0,",
            "mass: 20000.0,\n            weight: 196133.0,",
        )],
        line_of: "name: \"carbody\"",
        // the body's entry opens on the line before its name
        offset: -1,
        field: "bodies[0]",
        says: "give exactly one of `mass` and `weight`",
    });
}
