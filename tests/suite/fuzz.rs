//! Fuzzing of every parser a user feeds (issue 9): `.fis` files, scenario and
//! study TOML, by mutations of the valid files the repository ships (byte
//! flips, truncations, line swaps and duplicates, huge and odd numbers).
//! Each parser must return a value or an error with a message, never panic,
//! and answer quickly. `spw eval` lines have their own properties in
//! `tests/suite/eval.rs`; libFuzzer targets for all four are in `fuzz/`.

use std::path::Path;
use std::time::{Duration, Instant};

use proptest::prelude::*;
use spw::fuzzy::{CompiledSystem, Resolution, read_fis};
use spw::scenario::Scenario;
use spw::study::spec::Study;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The most time one parse (and its checks) may take.
const BOUND: Duration = Duration::from_secs(2);

fn file(path: &str) -> String {
    std::fs::read_to_string(Path::new(ROOT).join(path)).unwrap()
}

/// One mutation of a text.
#[derive(Clone, Debug)]
enum Mutation {
    Flip(usize, u8),
    Truncate(usize),
    SwapLines(usize, usize),
    DuplicateLine(usize),
    DeleteLine(usize),
    /// Replaces the `n`-th number of the text by one of the odd ones.
    Number(usize, &'static str),
}

const ODD_NUMBERS: [&str; 12] = [
    "1e308",
    "-1e308",
    "1e999",
    "nan",
    "inf",
    "-0",
    "0",
    "1e-320",
    "99999999999999999999999",
    "-1",
    "4294967297",
    "1.5",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(a, b)| Mutation::Flip(a, b)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        any::<usize>().prop_map(Mutation::DeleteLine),
        (any::<usize>(), prop::sample::select(&ODD_NUMBERS[..]))
            .prop_map(|(a, n)| Mutation::Number(a, n)),
    ]
}

fn apply(text: &str, m: &Mutation) -> Vec<u8> {
    let mut bytes = text.as_bytes().to_vec();
    let mut lines: Vec<&str> = text.lines().collect();
    // An earlier truncation may have left nothing to mutate.
    if bytes.is_empty() || lines.is_empty() {
        return bytes;
    }
    match *m {
        Mutation::Flip(at, b) => {
            let at = at % bytes.len();
            bytes[at] = b;
            bytes
        }
        Mutation::Truncate(at) => {
            bytes.truncate(at % (bytes.len() + 1));
            bytes
        }
        Mutation::SwapLines(a, b) => {
            let n = lines.len();
            lines.swap(a % n, b % n);
            lines.join("\n").into_bytes()
        }
        Mutation::DuplicateLine(a) => {
            let a = a % lines.len();
            let line = lines[a];
            lines.insert(a, line);
            lines.join("\n").into_bytes()
        }
        Mutation::DeleteLine(a) => {
            lines.remove(a % lines.len());
            lines.join("\n").into_bytes()
        }
        Mutation::Number(k, odd) => {
            let starts: Vec<usize> = text
                .char_indices()
                .filter(|&(i, c)| {
                    c.is_ascii_digit()
                        && (i == 0 || !text.as_bytes()[i - 1].is_ascii_alphanumeric())
                })
                .map(|(i, _)| i)
                .collect();
            if starts.is_empty() {
                return bytes;
            }
            let start = starts[k % starts.len()];
            let end = text[start..]
                .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                .map_or(text.len(), |e| start + e);
            format!("{}{odd}{}", &text[..start], &text[end..]).into_bytes()
        }
    }
}

fn mutated(text: String) -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(mutation(), 1..4).prop_map(move |ms| {
        let mut t = text.clone().into_bytes();
        for m in &ms {
            let s = String::from_utf8_lossy(&t).into_owned();
            t = apply(&s, m);
        }
        t
    })
}

/// Runs `f` and checks that it was quick.
fn timed<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let v = f();
    assert!(start.elapsed() < BOUND, "{what} took {:?}", start.elapsed());
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn fis_files_parse_or_fail_with_a_message(bytes in mutated(file("fis/self_tuning_pd.fis"))) {
        let Ok(text) = std::str::from_utf8(&bytes) else { return Ok(()) };
        match timed("read_fis", || read_fis(text)) {
            Err(e) => prop_assert!(!e.to_string().trim().is_empty()),
            Ok(system) => {
                let inputs: Vec<f64> = system.inputs.iter().map(|v| 0.3 * v.range[0] + 0.7 * v.range[1]).collect();
                for r in [Resolution::Sampled(101), Resolution::Exact] {
                    match timed("compile", || CompiledSystem::new(&system, r)) {
                        Err(e) => prop_assert!(!e.to_string().trim().is_empty()),
                        Ok(c) => {
                            if let Err(e) = timed("evaluate", || c.eval(&inputs)) {
                                prop_assert!(!e.to_string().trim().is_empty());
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn scenario_files_parse_or_fail_with_a_message(bytes in mutated(file("scenarios/paper.toml"))) {
        let Ok(text) = std::str::from_utf8(&bytes) else { return Ok(()) };
        let dir = Path::new(ROOT).join("scenarios");
        match timed("scenario", || Scenario::from_toml_str(text, &dir)) {
            Err(e) => prop_assert!(!e.to_string().trim().is_empty()),
            Ok(s) => {
                if let Err(e) = timed("validate", || s.validate()) {
                    prop_assert!(!e.to_string().trim().is_empty());
                }
                timed("resolve", || s.to_toml_string()).ok();
            }
        }
    }

    #[test]
    fn study_files_parse_or_fail_with_a_message(
        bytes in prop_oneof![
            mutated(file("studies/paper-robustness.toml")),
            mutated(file("studies/ct-pd-gain-grid.toml")),
        ]
    ) {
        let Ok(text) = std::str::from_utf8(&bytes) else { return Ok(()) };
        let dir = Path::new(ROOT).join("studies");
        match timed("study", || Study::from_toml_str(text, &dir, Some("fuzz"))) {
            Err(e) => {
                let message = format!("{e:#}");
                prop_assert!(!message.trim().is_empty());
            }
            Ok(s) => {
                let n = timed("count", || s.run_count());
                if n > 0 {
                    timed("run id", || s.run_id(n - 1));
                }
                timed("fingerprint", || s.fingerprint()).ok();
            }
        }
    }
}
