//! `dycurv describe MODEL --out DIR` (issue 19, "Seeing what was declared"): every shipped
//! vehicle file describes, its counts are what the file (or, for the report's car, the report)
//! declares, the picture names every body, the tables follow `--units`, and bad input is a
//! named error with no output folder.

mod common;

use common::{dycurv, scratch, text};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The files a describe folder holds.
const OUTPUTS: [&str; 6] = [
    "topology.png",
    "topology.svg",
    "bodies.csv",
    "elements.csv",
    "describe.json",
    "manifest.json",
];

/// Every `models/*.ron` (templates and topologies), sorted; a model reading the DYTSI peer's
/// reference folder (`../shared/reference`, beside the checkout) is left out, saying so, where
/// that folder is absent.
fn model_files() -> Vec<PathBuf> {
    let shared = Path::new("../shared/reference").exists();
    let mut v: Vec<PathBuf> = std::fs::read_dir("models")
        .expect("models/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .filter(|p| {
            let needs = std::fs::read_to_string(p).is_ok_and(|t| t.contains("/shared/reference/"));
            if needs && !shared {
                eprintln!("{}: skipped, it reads ../shared/reference", p.display());
            }
            shared || !needs
        })
        .collect();
    v.sort();
    v
}

/// Runs `dycurv describe model --out dir` with `extra` arguments; asserts exit 0.
fn describe(model: &Path, dir: &Path, extra: &[&str]) {
    let mut args = vec![
        "describe",
        model.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = dycurv(&args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}: {}",
        model.display(),
        text(&o.stderr)
    );
}

/// A CSV table as its header and rows.
fn table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// (1) and (3): every shipped vehicle file describes with exit 0 and writes every output,
/// listed in its manifest; the PNG is a PNG, the SVG names every body (its label's first
/// line is the body's name; a wheelset's starts `NAME: `); the state sizes add up as the
/// model lays them out (twice the free coordinates, a spin per wheelset, a lateral rail
/// deflection per wheel).
#[test]
fn every_shipped_vehicle_file_describes_with_every_output() {
    let models = model_files();
    assert!(models.len() >= 12, "{models:?}");
    for model in &models {
        let stem = model.file_stem().unwrap().to_string_lossy().into_owned();
        let dir = scratch(&format!("all-{stem}"));
        describe(model, &dir, &[]);
        for f in OUTPUTS {
            let p = dir.join(f);
            assert!(
                p.is_file() && std::fs::metadata(&p).unwrap().len() > 0,
                "{stem}: {f} missing or empty"
            );
        }
        assert!(!dir.join("INCOMPLETE").exists(), "{stem}");
        let manifest = json(&dir.join("manifest.json"));
        assert_eq!(manifest["status"], "complete", "{stem}");
        let listed: Vec<&str> = manifest["files"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["name"].as_str().unwrap())
            .collect();
        for f in &OUTPUTS[..5] {
            assert!(listed.contains(f), "{stem}: manifest lacks {f}: {listed:?}");
        }
        let png = std::fs::read(dir.join("topology.png")).unwrap();
        assert!(png.len() > 1000, "{stem}: PNG of {} bytes", png.len());
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}: not a PNG");
        let svg = std::fs::read_to_string(dir.join("topology.svg")).unwrap();
        assert!(svg.contains("<svg"), "{stem}");
        let (header, rows) = table(&dir.join("bodies.csv"));
        assert_eq!(header[0], "name");
        for r in &rows {
            let name = &r[0];
            assert!(
                svg.lines()
                    .any(|l| l.trim() == name || l.trim().starts_with(&format!("{name}: "))),
                "{stem}: the picture does not name body {name}"
            );
        }
        let d = json(&dir.join("describe.json"));
        let c = &d["counts"];
        let n = |k: &str| {
            c[k].as_u64()
                .unwrap_or_else(|| panic!("{stem}: counts.{k}: {c}"))
        };
        assert_eq!(n("spins"), n("wheelsets"), "{stem}");
        assert_eq!(n("element_states"), 2 * n("wheelsets"), "{stem}");
        assert_eq!(
            n("ode_states"),
            2 * n("free_coordinates") + n("spins") + n("element_states"),
            "{stem}"
        );
        assert_eq!(rows.len() as u64, n("bodies") + n("wheelsets"), "{stem}");
        let (_, elements) = table(&dir.join("elements.csv"));
        assert_eq!(elements.len() as u64, n("elements"), "{stem}");
        assert_eq!(d["model"], model.to_str().unwrap(), "{stem}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// What a file declares, counted from its text (or, for the report's car, from the report).
struct Expected {
    file: &'static str,
    form: &'static str,
    bodies: u64,
    frames: u64,
    carbodies: u64,
    wheelsets: u64,
    free: u64,
    ode: u64,
    kinds: &'static [(&'static str, u64)],
}

/// The report's car (Table B.2, 42 states): a carbody free laterally, in yaw and roll, two
/// trucks free laterally and in yaw, four wheelsets free laterally and in yaw, so 15 free
/// coordinates, each with its velocity, the four spin rates and the lateral deflections of
/// the eight rails; 8 primary springs (two per axle box pair), 4 secondary springs (two per
/// truck) and 2 centre plates.
const REPORT_CAR: Expected = Expected {
    file: "models/conventional-new-aar.ron",
    form: "template",
    bodies: 3,
    frames: 2,
    carbodies: 1,
    wheelsets: 4,
    free: 15,
    ode: 42,
    kinds: &[("CoulombFriction", 2), ("SpringDamper", 12)],
};

const EXPECTED: &[Expected] = &[
    REPORT_CAR,
    // the radial truck adds an interaxle bending and shear linkage per truck
    Expected {
        file: "models/radial-new-aar.ron",
        kinds: &[
            ("CoulombFriction", 2),
            ("LinearCombination", 4),
            ("SpringDamper", 12),
        ],
        ..REPORT_CAR
    },
    // a carbody `free: [Y, Yaw]` on two wheelsets, no frames: 2 + 2 * 2 = 6 coordinates,
    // 2 * 6 + 2 spins + 4 rails = 18 states; 6 SpringDampers (a lateral spring and two boxes
    // per wheelset)
    Expected {
        file: "models/two-axle-wagon.ron",
        form: "topology",
        bodies: 1,
        frames: 0,
        carbodies: 1,
        wheelsets: 2,
        free: 6,
        ode: 18,
        kinds: &[("SpringDamper", 6)],
    },
    // carbody `free: [Y, Z, Roll, Pitch, Yaw]` (5), the `bogie3` frame `free: [Y, Z, Pitch,
    // Yaw]` placed twice (8), six wheelsets (12): 25 coordinates, 2 * 25 + 6 + 12 = 68 states;
    // per bogie 6 primary and 2 secondary SpringDampers, a BumpStop and a secondary yaw
    // RotationalSpringDamper
    Expected {
        file: "models/three-axle-bogie-car.ron",
        form: "topology",
        bodies: 3,
        frames: 2,
        carbodies: 1,
        wheelsets: 6,
        free: 25,
        ode: 68,
        kinds: &[
            ("BumpStop", 2),
            ("RotationalSpringDamper", 2),
            ("SpringDamper", 16),
        ],
    },
    // the report's car with carbody `free: [Y, Z, Roll, Pitch, Yaw]` and the `bogie` frame
    // `free: [Y, Z, Pitch, Yaw]` placed twice: 5 + 8 + 8 = 21 coordinates, 42 + 4 + 8 = 54
    Expected {
        file: "models/bogie-car-vertical.ron",
        form: "topology",
        free: 21,
        ode: 54,
        ..REPORT_CAR
    },
    // a frame of role Other moving with the track (no free direction) and one wheelset:
    // 2 coordinates, 4 + 1 + 2 = 7 states; a lateral and two longitudinal springs
    Expected {
        file: "models/single-wheelset.ron",
        form: "topology",
        bodies: 1,
        frames: 0,
        carbodies: 0,
        wheelsets: 1,
        free: 2,
        ode: 7,
        kinds: &[("SpringDamper", 3)],
    },
];

/// (2): the counts of `describe.json` and the rows of the tables are what each file declares.
#[test]
fn counts_are_what_the_files_declare() {
    for x in EXPECTED {
        let dir = scratch(&format!(
            "counts-{}",
            Path::new(x.file).file_stem().unwrap().to_string_lossy()
        ));
        describe(Path::new(x.file), &dir, &[]);
        let d = json(&dir.join("describe.json"));
        let c = &d["counts"];
        let f = x.file;
        assert_eq!(d["form"], x.form, "{f}");
        assert_eq!(c["bodies"], x.bodies, "{f}");
        assert_eq!(c["wheelsets"], x.wheelsets, "{f}");
        assert_eq!(c["contacts"], x.wheelsets, "{f}");
        assert_eq!(c["free_coordinates"], x.free, "{f}");
        assert_eq!(c["ode_states"], x.ode, "{f}");
        let role = |r: &str| d["roles"][r].as_array().map_or(0, |v| v.len() as u64);
        assert_eq!(role("Frame"), x.frames, "{f}");
        assert_eq!(role("Carbody"), x.carbodies, "{f}");
        assert_eq!(role("Wheelset"), x.wheelsets, "{f}");
        let kinds: BTreeMap<String, u64> = d["elements_by_kind"]
            .as_object()
            .unwrap()
            .iter()
            .map(|(k, v)| (k.clone(), v.as_u64().unwrap()))
            .collect();
        let want: BTreeMap<String, u64> =
            x.kinds.iter().map(|(k, n)| (k.to_string(), *n)).collect();
        assert_eq!(kinds, want, "{f}");
        let (_, bodies) = table(&dir.join("bodies.csv"));
        assert_eq!(bodies.len() as u64, x.bodies + x.wheelsets, "{f}");
        let frames = bodies.iter().filter(|r| r[1] == "Frame").count() as u64;
        assert_eq!(frames, x.frames, "{f}");
        let wheelsets = bodies.iter().filter(|r| r[1] == "Wheelset").count() as u64;
        assert_eq!(wheelsets, x.wheelsets, "{f}");
        let (header, elements) = table(&dir.join("elements.csv"));
        assert_eq!(
            elements.len() as u64,
            x.kinds.iter().map(|k| k.1).sum::<u64>()
        );
        let kind = header.iter().position(|h| h == "kind").unwrap();
        for (k, n) in x.kinds {
            let rows = elements.iter().filter(|r| r[kind] == *k).count() as u64;
            assert_eq!(rows, *n, "{f}: {k}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// (4): the tables follow `--units`: the same file's masses in slug and in kg differ by the
/// slug's size in kg exactly (to the tables' 10 digits), with the unit in the header; the
/// summary names the unit system; `--format csv,parquet` writes both.
#[test]
fn units_of_the_tables_follow_the_units_option() {
    const KG_PER_SLUG: f64 = 14.593902937206364;
    let model = Path::new("models/conventional-new-aar.ron");
    let masses = |units: &str| {
        let dir = scratch(&format!("units-{units}"));
        describe(model, &dir, &["--units", units, "--format", "csv,parquet"]);
        for f in ["bodies.parquet", "elements.parquet"] {
            assert!(dir.join(f).is_file(), "{units}: {f}");
        }
        assert_eq!(json(&dir.join("describe.json"))["units"], units);
        let (header, rows) = table(&dir.join("bodies.csv"));
        let m: BTreeMap<String, f64> = rows
            .iter()
            .map(|r| (r[0].clone(), r[2].parse().unwrap()))
            .collect();
        std::fs::remove_dir_all(&dir).unwrap();
        (header[2].clone(), m)
    };
    let (si_head, si) = masses("si");
    let (us_head, us) = masses("us");
    assert_eq!(si_head, "mass [kg]");
    assert_eq!(us_head, "mass [slug]");
    assert_eq!(si.len(), 7);
    for (name, kg) in &si {
        let slug = us[name];
        let ratio = kg / slug;
        assert!(
            (ratio / KG_PER_SLUG - 1.0).abs() < 2e-9,
            "{name}: {kg} kg / {slug} slug = {ratio}"
        );
    }
    // the carbody's weight in the file is 70190 lb: its mass is 70190 / 32.174049 slug
    let g_ft = 9.80665 / 0.3048;
    assert!(
        (us["carbody"] - 70190.0 / g_ft).abs() < 1e-6,
        "{}",
        us["carbody"]
    );
}

/// (5): bad input is the program's named error (the file, and the field where there is one)
/// with exit code 2, and no output folder is made.
#[test]
fn bad_input_is_named_and_writes_nothing() {
    let wagon = std::fs::read_to_string("models/two-axle-wagon.ron").unwrap();
    let bogies = std::fs::read_to_string("models/three-axle-bogie-car.ron").unwrap();
    let edit = |text: &str, from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        text.replacen(from, to, 1)
    };
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "self",
            edit(
                &wagon,
                "from: (body: \"front\", pos: (0.0, 0.0, 0.0))",
                "from: (body: \"carbody\", pos: (0.0, 0.0, 0.0))",
            ),
            vec!["elements[0].to.body", "itself"],
        ),
        (
            "unknown-body",
            edit(
                &wagon,
                "to: (body: \"carbody\", pos: (4.0, 0.0, -1.34))",
                "to: (body: \"carbodee\", pos: (4.0, 0.0, -1.34))",
            ),
            vec!["elements[0].to.body", "carbodee"],
        ),
        (
            "unknown-kind",
            edit(
                &wagon,
                "SpringDamper(name: \"{front}.lateral\"",
                "Spring(name: \"{front}.lateral\"",
            ),
            vec!["Spring", "ElementEntry"],
        ),
        (
            "zero-inertia",
            edit(
                &bogies,
                "inertia: (8.0e4, 1.5e6, 1.5e6)",
                "inertia: (0.0, 1.5e6, 1.5e6)",
            ),
            vec!["bodies[0].inertia[0]", "roll"],
        ),
        (
            "placed-twice",
            edit(
                &bogies,
                "name: \"truck2\",\n            station: -5.0",
                "name: \"truck2\",\n            station: 5.0",
            ),
            vec!["place[1].station", "twice"],
        ),
        (
            "cycle",
            edit(
                &edit(
                    &bogies,
                    "free: [Y, Z, Roll, Pitch, Yaw],",
                    "free: [Y, Z, Pitch, Yaw],\n            couplings: [(dir: Roll, terms: \
                     [(body: \"truck1\", dir: Roll, coef: 1.0)])],",
                ),
                "couplings: [(dir: Roll, terms: [\n                        \
                 (body: \"lead\", dir: Roll, coef: 0.3333333333333333),\n                        \
                 (body: \"mid\", dir: Roll, coef: 0.3333333333333333),\n                        \
                 (body: \"trail\", dir: Roll, coef: 0.3333333333333333),\n                    \
                 ])],",
                "couplings: [(dir: Roll, terms: [(body: \"carbody\", dir: Roll, coef: 1.0)])],",
            ),
            vec!["bodies[0].couplings", "cycle"],
        ),
        (
            "malformed",
            edit(&wagon, "units: si,", "units: si,,"),
            vec![],
        ),
    ];
    let folder = scratch("bad-input");
    std::fs::create_dir_all(&folder).unwrap();
    for (tag, body, named) in &cases {
        let file = folder.join(format!("{tag}.ron"));
        std::fs::write(&file, body).unwrap();
        let out = folder.join(format!("out-{tag}"));
        let o = dycurv(&[
            "describe",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{tag}: {err}");
        assert!(
            err.contains(file.to_str().unwrap()),
            "{tag}: file not named: {err}"
        );
        for n in named {
            assert!(err.contains(n), "{tag}: {n:?} not named: {err}");
        }
        if *tag == "malformed" {
            // a syntax error names the file's line and column
            let at = format!("{}:", file.display());
            let after = &err[err.find(&at).unwrap() + at.len()..];
            assert!(after.starts_with(|c: char| c.is_ascii_digit()), "{err}");
        }
        assert!(!out.exists(), "{tag}: an output folder was written");
    }
    let missing = folder.join("missing.ron");
    let out = folder.join("out-missing");
    let o = dycurv(&[
        "describe",
        missing.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains(missing.to_str().unwrap()));
    assert!(!out.exists());
    std::fs::remove_dir_all(&folder).unwrap();
}
