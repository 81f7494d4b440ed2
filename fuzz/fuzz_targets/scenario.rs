//! Scenario files (track sections, irregularities, speed, outputs). Any input may fail; none
//! may panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "input_file.rs"]
mod input_file;

fuzz_target!(|data: &[u8]| {
    let path = input_file::write("scenario.ron", data);
    let _ = dycurv::simulation::scenario::load(&path);
});
