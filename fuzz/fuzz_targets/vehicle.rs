//! Vehicle files: load, plausibility checks, and (where the file loads) the contact geometry
//! it names. Any input may fail; none may panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "input_file.rs"]
mod input_file;

fuzz_target!(|data: &[u8]| {
    let path = input_file::write("vehicle.ron", data);
    if let Ok(def) = dycurv_rail::vehicle::load(&path) {
        let _ = dycurv_rail::plausibility::check(&def);
        let _ = dycurv_rail::plausibility::unused_parameters(&def);
        let _ = dycurv_rail::vehicle::contact_geometry(&def, &path);
    }
});
