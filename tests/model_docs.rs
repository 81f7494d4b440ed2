//! The file-format references `models/README.md` and `models/topology.md` stay true: every
//! complete ```ron example in them (a block starting with `Vehicle(`, `Scenario(` or
//! `Topology(`) is loaded, built on a scenario and, for the first vehicle/scenario pair and
//! every topology with suspension elements, run for 0.5 s; the walk-through's last step is the
//! shipped wagon; and every field or variant named in their tables still exists in the Rust
//! source that defines the format (a guard against renamed fields, not a proof of the
//! descriptions).

use dycurv::commands::SolverChoice;
use dycurv::simulation::{build_vehicle, scenario, simulate};
use dycurv_rail::topology::VehicleFile;
use dycurv_rail::track::Track;
use std::path::{Path, PathBuf};

const README: &str = include_str!("../models/README.md");
const TOPOLOGY: &str = include_str!("../models/topology.md");

/// The ```ron blocks of the page `doc` (its text `text`) whose first non-comment line starts
/// with `prefix`, with the line number of their opening fence.
fn ron_blocks_of(doc: &str, text: &str, prefix: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut block: Option<String> = None;
    let mut opened = 0;
    for (n, line) in text.lines().enumerate() {
        match &mut block {
            None if line.trim_start().starts_with("```ron") => {
                block = Some(String::new());
                opened = n + 1;
            }
            None => {}
            Some(b) if line.trim_start().starts_with("```") => {
                let first = b
                    .lines()
                    .map(str::trim)
                    .find(|l| !l.is_empty() && !l.starts_with("//"));
                if first.is_some_and(|l| l.starts_with(prefix)) {
                    out.push((opened, std::mem::take(b)));
                }
                block = None;
            }
            Some(b) => {
                b.push_str(line);
                b.push('\n');
            }
        }
    }
    assert!(block.is_none(), "unterminated code block in {doc}");
    out
}

/// The ```ron blocks of `models/README.md` starting with `prefix` (see [`ron_blocks_of`]).
fn ron_blocks(prefix: &str) -> Vec<(usize, String)> {
    ron_blocks_of("models/README.md", README, prefix)
}

/// Write `text` to a file in this test's own temporary folder `test` (the tests run in
/// parallel, so each writes its own copies).
fn write_tmp(test: &str, name: &str, text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("model_docs")
        .join(test);
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write example");
    path
}

/// The example files, each with the README line of its block.
fn vehicle_files(test: &str) -> Vec<(usize, PathBuf)> {
    let blocks = ron_blocks("Vehicle(");
    assert!(
        blocks.len() >= 2,
        "expected the minimal and the radial example vehicles, found {}",
        blocks.len()
    );
    blocks
        .iter()
        .enumerate()
        .map(|(i, (n, b))| (*n, write_tmp(test, &format!("vehicle-{i}.ron"), b)))
        .collect()
}

fn scenario_files(test: &str) -> Vec<(usize, PathBuf)> {
    let blocks = ron_blocks("Scenario(");
    assert!(
        !blocks.is_empty(),
        "no example scenario in models/README.md"
    );
    blocks
        .iter()
        .enumerate()
        .map(|(i, (n, b))| (*n, write_tmp(test, &format!("scenario-{i}.ron"), b)))
        .collect()
}

#[test]
fn every_example_loads_and_builds() {
    let scenarios = scenario_files("build");
    for (n, s) in &scenarios {
        let scn = scenario::load(s).unwrap_or_else(|e| panic!("README line {n}: {e}"));
        Track::new(scn.track.clone()).unwrap_or_else(|e| panic!("README line {n}: {e}"));
    }
    let scn = scenario::load(&scenarios[0].1).expect("scenario");
    for (_, v) in vehicle_files("build") {
        let def = dycurv_rail::vehicle::load(&v).unwrap_or_else(|e| panic!("{e}"));
        let built = build_vehicle(&v, &scn, false).unwrap_or_else(|e| panic!("{e}"));
        // two wheelsets per placed truck, named as the README says
        assert_eq!(built.parts.wheelsets.len(), 2 * def.trucks.len());
        assert_eq!(built.parts.trucks.len(), def.trucks.len());
    }
}

/// The minimal example: the first vehicle block and the first scenario block after it.
#[test]
fn minimal_example_runs() {
    let (at, vehicle) = vehicle_files("run").remove(0);
    let (_, scenario) = scenario_files("run")
        .into_iter()
        .find(|(n, _)| *n > at)
        .expect("a scenario example after the first vehicle example");
    let mut scn = scenario::load(&scenario).expect("scenario");
    scn.def.duration = 0.5;
    let run = simulate(&vehicle, scn, SolverChoice::Cvode, None, None, None)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        run.result.error.is_none(),
        "solver stopped: {:?}",
        run.result.error
    );
    // samples every output_interval (5 ms) from 0 to 0.5 s
    assert!(run.times.len() >= 100, "{} samples", run.times.len());
    let t_end = *run.times.last().expect("samples");
    assert!((t_end - 0.5).abs() < 1e-9, "run ended at {t_end} s");
    // the README's naming: the first listed truck's leading axle is ws1
    assert!(run.channel("ws1.contact.left.lateral_force").is_some());
    assert!(run.channels.iter().all(|c| c.iter().all(|v| v.is_finite())));
}

/// Rows of the two pages' tables whose header's first cell is `kind` (`field` or `variant`):
/// the name in the first cell of each row.
fn table_names(kind: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_table = false;
    let mut take = false;
    for line in README.lines().chain(TOPOLOGY.lines()) {
        let l = line.trim();
        if !l.starts_with('|') {
            in_table = false;
            continue;
        }
        let first = l
            .trim_start_matches('|')
            .split('|')
            .next()
            .unwrap_or("")
            .trim()
            .to_string();
        if !in_table {
            in_table = true;
            take = first == kind;
            continue;
        }
        if !take || first.starts_with("---") {
            continue;
        }
        // the first `code` span of the cell (a cell may add a remark after it)
        let name = first.split('`').nth(1).unwrap_or(&first);
        if !name.is_empty() {
            out.push(name.to_string());
        }
    }
    out
}

/// The Rust files that define the formats (template, topology and its elements, scenario).
fn format_sources() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    [
        "crates/rail/src/vehicle.rs",
        "crates/rail/src/creep.rs",
        "crates/rail/src/elastic_contact/file.rs",
        "crates/rail/src/track.rs",
        "crates/rail/src/topology/file.rs",
        "crates/multibody/src/body.rs",
        "crates/multibody/src/elements.rs",
        "crates/multibody/src/spring_slider.rs",
        "src/simulation/scenario.rs",
    ]
    .iter()
    .map(|p| std::fs::read_to_string(root.join(p)).expect("source file"))
    .collect::<Vec<_>>()
    .join("\n")
}

#[test]
fn documented_fields_and_variants_exist() {
    let src = format_sources();
    let lines: Vec<&str> = src.lines().map(str::trim).collect();
    let fields = table_names("field");
    assert!(fields.len() > 60, "only {} documented fields", fields.len());
    for f in &fields {
        let decl = [format!("pub {f}:"), format!("{f}:")];
        // a field renamed for the file (`type`) is declared by its serde attribute
        let renamed = format!("rename = \"{f}\"");
        assert!(
            lines
                .iter()
                .any(|l| decl.iter().any(|d| l.starts_with(d.as_str())) || l.contains(&renamed)),
            "field `{f}` documented in models/README.md or models/topology.md is not declared \
             in the format's source"
        );
    }
    let variants = table_names("variant");
    assert!(variants.len() > 15, "only {} variants", variants.len());
    for v in &variants {
        assert!(
            lines.iter().any(|l| {
                l.strip_prefix(v.as_str())
                    .is_some_and(|rest| [",", "(", " {"].iter().any(|e| rest.starts_with(e)))
            }),
            "variant `{v}` documented in models/README.md or models/topology.md is not \
             declared in the format's source"
        );
    }
}

#[test]
fn shipped_models_use_only_documented_fields() {
    // Every `name:` used in the shipped vehicle (template and topology) and scenario files
    // appears in a field table of one of the two pages.
    let fields = table_names("field");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let mut files: Vec<PathBuf> = Vec::new();
    for dir in [root.clone(), root.join("scenarios")] {
        for e in std::fs::read_dir(&dir).expect("models folder") {
            let p = e.expect("entry").path();
            if p.extension().is_some_and(|x| x == "ron") {
                files.push(p);
            }
        }
    }
    assert!(files.len() >= 6, "found only {} model files", files.len());
    for p in files {
        let text = std::fs::read_to_string(&p).expect("model file");
        for line in text.lines() {
            let line = line.split("//").next().unwrap_or("");
            for (i, _) in line.match_indices(':') {
                let before = &line[..i];
                if before.matches('"').count() % 2 == 1 {
                    continue; // inside a string
                }
                let start = before
                    .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .map_or(0, |k| k + 1);
                let name = &before[start..];
                if name.is_empty() {
                    continue;
                }
                assert!(
                    fields.iter().any(|f| f == name),
                    "{}: field `{name}` is not documented in models/README.md or \
                     models/topology.md",
                    p.display()
                );
            }
        }
    }
}

#[test]
fn every_shipped_scenario_loads() {
    // the scenario files of `models/scenarios` pass the loader's checks as shipped
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/scenarios");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("scenarios folder") {
        let p = e.expect("entry").path();
        if p.extension().is_some_and(|x| x == "ron") {
            let s =
                scenario::load(&p).unwrap_or_else(|e| panic!("{}: {}", p.display(), e.report()));
            assert!(s.def.duration > 0.0 && s.speed > 0.0, "{}", p.display());
            n += 1;
        }
    }
    assert!(n >= 8, "found only {n} scenario files");
}

/// The topology examples of both pages, each with its page and line, written to files of
/// this test's folder `test`.
fn topology_files(test: &str) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    for (doc, text) in [
        ("models/README.md", README),
        ("models/topology.md", TOPOLOGY),
    ] {
        for (n, b) in ron_blocks_of(doc, text, "Topology(") {
            let name = format!("{}-{n}.ron", doc.replace(['/', '.'], "_"));
            out.push((format!("{doc} line {n}"), write_tmp(test, &name, &b)));
        }
    }
    assert!(
        out.len() >= 5,
        "expected the walk-through's steps and the every-element car, found {} topology examples",
        out.len()
    );
    out
}

/// The short scenario the topology examples are built on and run on.
fn topology_scenario() -> scenario::Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/scenarios/curve-entry-3000m.ron");
    let mut scn = scenario::load(&p).expect("scenario");
    scn.def.duration = 0.5;
    scn.def.steady_window = 0.1;
    scn
}

#[test]
fn every_topology_example_loads_expands_and_builds() {
    let scn = topology_scenario();
    for (at, p) in topology_files("topology-build") {
        let file = VehicleFile::load(&p).unwrap_or_else(|e| panic!("{at}: {e}"));
        assert!(file.template().is_none(), "{at}: not a topology");
        let geometries = file.geometries(&p).unwrap_or_else(|e| panic!("{at}: {e}"));
        let vm = file
            .expand(&p, &geometries)
            .unwrap_or_else(|e| panic!("{at}: {e}"));
        let built =
            build_vehicle(&p, &scn, false).unwrap_or_else(|e| panic!("{at}: {}", e.report()));
        // the wheelsets are named front to rear, as the page says
        let names: Vec<String> = (1..=vm.wheelsets.len()).map(|k| format!("ws{k}")).collect();
        assert_eq!(built.parts.wheelset_names, names, "{at}");
    }
}

#[test]
fn complete_topology_examples_run() {
    let mut ran = 0;
    for (at, p) in topology_files("topology-run") {
        let file = VehicleFile::load(&p).unwrap_or_else(|e| panic!("{at}: {e}"));
        let vm = file
            .expand(&p, &file.geometries(&p).expect("geometries"))
            .expect("expansion");
        if vm.model.elements.is_empty() {
            continue; // a step of the walk-through before its suspension
        }
        let run = simulate(
            &p,
            topology_scenario(),
            SolverChoice::Cvode,
            None,
            None,
            None,
        )
        .unwrap_or_else(|e| panic!("{at}: {}", e.report()));
        assert!(
            run.result.error.is_none(),
            "{at}: solver stopped: {:?}",
            run.result.error
        );
        let t_end = *run.times.last().expect("samples");
        assert!((t_end - 0.5).abs() < 1e-9, "{at}: run ended at {t_end} s");
        assert!(
            run.channel("ws1.contact.left.lateral_force").is_some(),
            "{at}"
        );
        assert!(
            run.channels.iter().all(|c| c.iter().all(|v| v.is_finite())),
            "{at}"
        );
        ran += 1;
    }
    assert!(ran >= 3, "only {ran} complete topology examples ran");
}

#[test]
fn the_walk_through_builds_the_shipped_wagon() {
    // the last step with the wagon's name is models/two-axle-wagon.ron, less its comments
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let expanded = |p: &Path| {
        let file = VehicleFile::load(p).unwrap_or_else(|e| panic!("{e}"));
        let vm = file
            .expand(p, &file.geometries(p).expect("geometries"))
            .expect("expansion");
        format!("{:?} {:?} {:?}", vm.model, vm.wheelsets, vm.roles)
    };
    let shipped = root.join("models/two-axle-wagon.ron");
    let name = VehicleFile::load(&shipped)
        .expect("wagon")
        .name()
        .to_string();
    let steps: Vec<(String, PathBuf)> = topology_files("walk-through")
        .into_iter()
        .filter(|(_, p)| VehicleFile::load(p).is_ok_and(|f| f.name() == name))
        .collect();
    assert!(
        steps.len() >= 3,
        "the walk-through has {} steps",
        steps.len()
    );
    let (at, last) = steps.last().expect("a step");
    assert_eq!(expanded(last), expanded(&shipped), "{at}");
}
