//! A `.fis` text: parsed, and when valid compiled (sampled and exact) and
//! evaluated; any panic, hang or runaway allocation is a finding.
#![no_main]

use libfuzzer_sys::fuzz_target;
use spw::fuzzy::{CompiledSystem, Resolution, read_fis};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(system) = read_fis(text) else {
        return;
    };
    let inputs: Vec<f64> = system.inputs.iter().map(|v| v.range[0] * 0.3 + v.range[1] * 0.7).collect();
    for resolution in [Resolution::Sampled(101), Resolution::Exact] {
        if let Ok(compiled) = CompiledSystem::new(&system, resolution) {
            let _ = compiled.eval(&inputs);
        }
    }
});
