//! Fuzzing of the program's own loader, the scenario file (`simulation::scenario::load`, with
//! the track's checks), with the rail crate's mutation engine
//! (`crates/rail/tests/fuzz_common`): the shipped scenarios (`models/scenarios/`,
//! `tests/data/`) replayed, then structured inputs (number literals replaced by hostile
//! values) and byte mutations of them, from a fixed seed. An error is the expected outcome of
//! bad input; a panic fails the test. A loaded scenario's track is also tabulated at a few
//! points, as `dycurv track` does.

use dycurv::simulation::scenario;
use dycurv_multibody::Path as _;
use dycurv_rail::track::Track;
use std::path::{Path, PathBuf};

#[path = "../crates/rail/tests/fuzz_common/mod.rs"]
mod fuzz_common;

fn corpus() -> Vec<(String, String)> {
    let mut v = Vec::new();
    for dir in ["models/scenarios", "tests/data"] {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if !(p.is_file() && p.extension().is_some_and(|x| x == "ron")) {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            if text.contains("Scenario(") {
                v.push((p.file_name().unwrap().to_string_lossy().into_owned(), text));
            }
        }
    }
    v.sort();
    assert!(v.len() >= 5, "{v:?}");
    v
}

fn scratch_file(file: &str, bytes: &[u8]) -> PathBuf {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-scenarios");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{k}-{file}"));
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn scenario_files() {
    let corpus = corpus();
    for (file, text) in &corpus {
        let p = scratch_file(file, text.as_bytes());
        scenario::load(&p).unwrap_or_else(|e| panic!("{file}: {e}"));
    }
    let target = |file: &str, bytes: &[u8]| {
        let p = scratch_file(file, bytes);
        if let Ok(s) = scenario::load(&p) {
            let track = Track::new(s.track.clone()).expect("checked by the loader");
            let n = 16;
            for k in 0..=n {
                let at = track.length() * k as f64 / n as f64;
                let _ = (track.curvature(at), track.bank(at), track.heading(at));
                let _ = (track.cross_level(at), track.gauge(at));
            }
        }
        let _ = std::fs::remove_file(&p);
    };
    fuzz_common::fuzz("scenario", &corpus, 300, &target);
}
