//! dycurv's own profile format (`.profile`). Any input may fail; none may panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = dycurv_rail::profile::Profile::parse_native(text, "fuzz.profile");
    }
});
