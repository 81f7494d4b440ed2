//! Contact-geometry specs (profiles, spacing, shift range, numerics). Loading only: the table
//! itself is bounded by the spec's own row limit, and computing it per input would make the
//! fuzzer slow without reaching more of the loader. Any input may fail; none may panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "input_file.rs"]
mod input_file;

fuzz_target!(|data: &[u8]| {
    let path = input_file::write("spec.geometry.ron", data);
    let _ = dycurv_rail::contact_geometry::GeometrySpec::load(&path);
});
