//! SIMPACK profile files (`.prw` / `.prr` text). Any input may fail; none may panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = dycurv_rail::simpack::parse(text, "fuzz.prw", None);
    }
});
