//! Fuzzing of every loader of the rail crate: vehicle files, geometry specs, profiles (the
//! dycurv format and SIMPACK's `.prw`/`.prr`) and contact-function files.
//!
//! The corpus is seeded from the shipped files (`models/`, `profiles/`; the SIMPACK seeds are
//! the shipped S1002 and UIC60 profiles written in SIMPACK's format). Each target is run on
//! - the corpus as it is (replay: every seed must load),
//! - structured inputs: one or more number literals of a seed replaced by hostile values
//!   (0, -0, 1e-320, 1e-30, 1e23, 1e308, -1e308, NaN and infinity as RON spells them, and any
//!   f64 proptest draws), which keeps the file's syntax and reaches the value checks, and
//! - byte mutations of a seed (bytes replaced, inserted or deleted, lines dropped or doubled,
//!   the file cut short), which reach the parsers,
//!
//! for a bounded number of inputs from a fixed seed (the run is reproducible), with proptest's
//! runner: an `Err` of the loader is the expected outcome for bad input, a panic fails the test
//! (proptest catches it and shrinks the input). Each target takes well under ten seconds.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use dycurv_rail::contact_geometry::{compute, ContactFunctions, GeometrySpec};
use dycurv_rail::profile::{Profile, ProfileKind};
use dycurv_rail::simpack;
use dycurv_rail::topology::VehicleFile;
use dycurv_rail::track::{Section, Track, TrackSpec};
use dycurv_rail::vehicle;

mod fuzz_common;
use fuzz_common::fuzz;

/// The repository root (the rail crate is `crates/rail`).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A scratch folder for this test binary.
fn scratch() -> PathBuf {
    let p = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-loaders");
    std::fs::create_dir_all(&p).unwrap();
    p
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The files of folder `rel` ending in `suffix`, as text.
fn seeds(rel: &str, suffix: &str) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = std::fs::read_dir(root().join(rel))
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            let name = p.file_name()?.to_string_lossy().into_owned();
            name.ends_with(suffix)
                .then(|| (name, std::fs::read_to_string(&p).unwrap()))
        })
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no seeds *{suffix} in {rel}");
    v
}

/// Relative profile and spec paths of a shipped file made absolute, so that a mutated copy
/// written elsewhere still finds them.
fn absolute_paths(text: &str) -> String {
    let profiles = std::fs::canonicalize(root().join("profiles")).unwrap();
    // the DYTSI peer's reference folder beside the checkout (a model reading its contact table)
    let shared = root().join("../shared");
    text.replace("\"../profiles/", &format!("\"{}/", profiles.display()))
        .replace("\"../../shared/", &format!("\"{}/", shared.display()))
        .replace("wheel: \"", &format!("wheel: \"{}/", profiles.display()))
        .replace("rail: \"", &format!("rail: \"{}/", profiles.display()))
}

/// Writes `bytes` to a scratch file named like `file` (its extension selects the reader).
fn scratch_file(file: &str, bytes: &[u8]) -> PathBuf {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let p = scratch().join(format!("{k}-{file}"));
    std::fs::write(&p, bytes).unwrap();
    p
}

fn tangent() -> Arc<Track> {
    Arc::new(
        Track::new(TrackSpec {
            sections: vec![Section::Tangent { length: 200.0 }],
            bank_axis: Default::default(),
            alignment: None,
            cross_level: None,
            gauge: None,
        })
        .unwrap(),
    )
}

#[test]
fn vehicle_files() {
    // both forms: the report's cars (templates) and the topology files
    let corpus: Vec<(String, String)> = seeds("models", ".ron")
        .into_iter()
        .map(|(n, t)| (n, absolute_paths(&t)))
        .collect();
    let track = tangent();
    let built = |file: &VehicleFile, p: &Path| -> Result<(), vehicle::VehicleError> {
        if let Some(def) = file.template() {
            let _ = dycurv_rail::plausibility::check(def);
            vehicle::wheelset_stations(def, p)?;
        }
        let g = file.geometries(p)?;
        let vm = file.expand(p, &g)?;
        vehicle::build_model(
            &vm,
            &g,
            p,
            track.clone(),
            dycurv_multibody::SpeedProfile::Constant(13.7),
            0.0,
            &vehicle::BuildOptions::default(),
        )
        .map(|_| ())
    };
    let target = |file: &str, bytes: &[u8]| {
        let p = scratch_file(file, bytes);
        if let Ok(def) = VehicleFile::load(&p) {
            let _ = built(&def, &p);
        }
        let _ = std::fs::remove_file(&p);
    };
    // the shipped files load and build
    for (file, text) in &corpus {
        if text.contains("/shared/reference/") && !root().join("../shared/reference").exists() {
            eprintln!("{file}: skipped, it reads ../shared/reference (not beside this checkout)");
            continue;
        }
        let p = scratch_file(file, text.as_bytes());
        let def = VehicleFile::load(&p).unwrap_or_else(|e| panic!("{file}: {e}"));
        built(&def, &p).unwrap_or_else(|e| panic!("{file}: {e}"));
    }
    fuzz("vehicle", &corpus, 150, &target);
}

#[test]
fn geometry_specs() {
    let mut corpus: Vec<(String, String)> = seeds("profiles", ".geometry.ron")
        .into_iter()
        .map(|(n, t)| (n, absolute_paths(&t)))
        .collect();
    // each also on a grid of 20 steps, whose table is quick to compute
    let coarse: Vec<(String, String)> = corpus
        .iter()
        .map(|(n, t)| {
            let mut f: dycurv_rail::contact_geometry::GeometrySpecFile = ron::from_str(t).unwrap();
            f.shift.step = f.shift.max / 10.0;
            (
                format!("coarse-{n}"),
                ron::ser::to_string_pretty(&f, Default::default()).unwrap(),
            )
        })
        .collect();
    corpus.extend(coarse);
    for (file, text) in &corpus {
        let p = scratch_file(file, text.as_bytes());
        GeometrySpec::load(&p).unwrap_or_else(|e| panic!("{file}: {e}"));
    }
    // a table is computed for a few of the accepted specs (it costs a second or so), with a
    // coarse grid so that each takes a fraction of it
    let computed = std::sync::atomic::AtomicUsize::new(0);
    let target = |file: &str, bytes: &[u8]| {
        let p = scratch_file(file, bytes);
        if let Ok(spec) = GeometrySpec::load(&p) {
            if spec.k_max - spec.k_min <= 40
                && computed.fetch_add(1, std::sync::atomic::Ordering::Relaxed) < 6
            {
                let _ = compute(&spec);
            }
        }
        let _ = std::fs::remove_file(&p);
    };
    fuzz("geometry spec", &corpus, 200, &target);
}

#[test]
fn geometry_spec_ranges_and_steps_are_refused_not_overflowed() {
    // the examples: a range of 1e23 and a step of 1e-30 overflowed the row index
    let text = absolute_paths(&read("profiles/aar-new-worn-rail.geometry.ron"));
    let shift = text.find("shift:").expect("a shift field");
    let end = shift + text[shift..].find(')').unwrap() + 1;
    for (k, range) in [
        "shift: (max: 1e23, step: 0.01)",
        "shift: (max: 1.0, step: 1e-30)",
        "shift: (max: 1e308, min: Some(-1e308), step: 1e-300)",
    ]
    .iter()
    .enumerate()
    {
        let t = format!("{}{range}{}", &text[..shift], &text[end..]);
        let p = scratch_file(&format!("range{k}.geometry.ron"), t.as_bytes());
        let e = GeometrySpec::load(&p).expect_err(range).to_string();
        assert!(
            e.contains("field `shift`") && e.contains("rows"),
            "{range}: {e}"
        );
    }
}

#[test]
fn native_profiles() {
    let corpus = seeds("profiles", ".profile");
    let target = |file: &str, bytes: &[u8]| {
        let Ok(text) = dycurv_rail::text::from_utf8(bytes.to_vec()) else {
            return;
        };
        if let Ok(p) = Profile::parse_native(&text, file) {
            let (y0, y1) = (p.y_min(), p.y_max());
            for k in 0..=8 {
                let _ = p.eval(y0 + (y1 - y0) * k as f64 / 8.0);
            }
            let _ = p.highest_point();
            let _ = p.rotated(0.025, "fuzz");
        }
    };
    fuzz("profile", &corpus, 300, &target);
}

/// A profile in SIMPACK's text format (`type` 1 wheel, 0 rail; y and z in mm as read).
fn simpack_text(p: &Profile) -> String {
    let kind = if p.kind() == ProfileKind::Wheel { 1 } else { 0 };
    let mut s = format!(
        "! {}\n header.begin\n  version = 1\n  type = {kind}\n header.end\n spline.begin\n  \
         units.len.f = 1000.0\n  point.begin\n",
        p.name()
    );
    for (y, z) in p.points() {
        s.push_str(&format!("{:.6}\t{:.6}\n", 1000.0 * y, 1000.0 * z));
    }
    s.push_str("  point.end\n spline.end\n");
    s
}

#[test]
fn simpack_profiles() {
    let corpus: Vec<(String, String)> = [("s1002.profile", "s.prw"), ("uic60.profile", "u.prr")]
        .iter()
        .map(|(f, name)| {
            let p = Profile::load(root().join("profiles").join(f)).unwrap();
            (name.to_string(), simpack_text(&p))
        })
        .collect();
    for (file, text) in &corpus {
        simpack::parse(text, file, None).unwrap_or_else(|e| panic!("{file}: {e}"));
    }
    let target = |file: &str, bytes: &[u8]| {
        if let Ok(text) = dycurv_rail::text::from_utf8(bytes.to_vec()) {
            if let Ok(p) = simpack::parse(&text, file, None) {
                let _ = p.eval(0.5 * (p.y_min() + p.y_max()));
            }
        }
    };
    fuzz("SIMPACK profile", &corpus, 200, &target);
}

#[test]
fn contact_functions() {
    let corpus = seeds("profiles", ".functions.ron");
    let target = |file: &str, bytes: &[u8]| {
        let p = scratch_file(file, bytes);
        if let Ok(f) = ContactFunctions::load(&p) {
            let _ = f.to_tables(&p);
        }
        let _ = std::fs::remove_file(&p);
    };
    for (file, text) in &corpus {
        let p = scratch_file(file, text.as_bytes());
        ContactFunctions::load(&p)
            .and_then(|f| f.to_tables(&p))
            .unwrap_or_else(|e| panic!("{file}: {e}"));
    }
    // the seed is a 120 KB table: each input costs milliseconds, so fewer of them
    fuzz("contact functions", &corpus, 40, &target);
}

#[test]
fn invalid_utf8_is_refused_with_line_and_column() {
    let mut bytes = read("models/conventional-new-aar.ron").into_bytes();
    // a Latin-1 degree sign in the third line's comment
    let third = bytes
        .iter()
        .enumerate()
        .filter(|(_, &c)| c == b'\n')
        .nth(1)
        .unwrap()
        .0;
    bytes.insert(third + 4, 0xb0);
    let p = scratch_file("latin1.ron", &bytes);
    let e = vehicle::load(&p).unwrap_err().to_string();
    assert!(e.contains("latin1.ron"), "{e}");
    assert!(e.contains("line 3, column 4"), "{e}");
}
