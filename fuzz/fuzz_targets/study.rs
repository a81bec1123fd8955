//! A study file: parsed, its runs counted and fingerprinted (not run).
#![no_main]

use libfuzzer_sys::fuzz_target;
use spw::study::spec::Study;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Study::from_toml_str(text, std::path::Path::new("/nonexistent"), Some("fuzz")) {
        let n = s.run_count();
        if n > 0 {
            let _ = s.run_id(n - 1);
        }
        let _ = s.fingerprint();
    }
});
