//! A scenario file: parsed and validated (not run).
#![no_main]

use libfuzzer_sys::fuzz_target;
use spw::scenario::Scenario;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Scenario::from_toml_str(text, std::path::Path::new("/nonexistent")) {
        let _ = s.validate();
        let _ = s.to_toml_string();
    }
});
