//! Contact-function files (tabulated contact geometry given directly). Any input may fail;
//! none may panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "input_file.rs"]
mod input_file;

fuzz_target!(|data: &[u8]| {
    let path = input_file::write("functions.ron", data);
    let _ = dycurv_rail::contact_geometry::ContactFunctions::load(&path);
});
