//! One `spw eval` line: any bytes get exactly one reply (or none when blank).
#![no_main]

use libfuzzer_sys::fuzz_target;
use spw::eval::Session;

fuzz_target!(|data: &[u8]| {
    let mut session = Session::new();
    for (k, line) in data.split(|&b| b == b'\n').enumerate() {
        let blank = line.iter().all(u8::is_ascii_whitespace);
        let reply = session.reply(line, k as u64 + 1);
        assert_eq!(reply.is_none(), blank);
    }
});
