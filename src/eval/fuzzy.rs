//! The `fuzzy` op of `spw eval` (docs/eval.md): one fuzzy inference, the
//! default self-tuning system or any MATLAB `.fis` file, on systems compiled
//! once and kept in a small cache.
//!
//! The cache is keyed on what decides the compiled system: the file's content
//! (its length and two 64-bit SipHash digests, read on every request, since
//! a file's size and modification time survive `cp -p`, `rsync -t` and
//! coarse timestamps) and the sample count. It holds at most
//! [`CACHE_ENTRIES`] systems and about [`CACHE_BYTES`] of them, the least
//! recently used going first; a system too large for the whole budget is an
//! error before anything is allocated for it.

use std::hash::{DefaultHasher, Hash, Hasher};
use std::io::Read;
use std::path::Path;

use serde_json::{Value, json};

use super::json::excerpt;
use super::request::Request;
use crate::fuzzy::{
    AggMethod, CompiledSystem, FisKind, FuzzySystem, MATLAB_SAMPLES, Resolution, Workspace,
    default_self_tuning, read_fis,
};

/// The most compiled systems kept at once.
pub const CACHE_ENTRIES: usize = 32;

/// About the most memory the kept systems take, in bytes: with the binary
/// and a system being compiled, `spw eval` stays well inside 100 MB of address
/// space (48 MB left too little headroom under a 100 MB `ulimit -v`).
pub const CACHE_BYTES: usize = 32 << 20;

/// The most sample points `spw eval` accepts. MATLAB's default is 101; far
/// beyond it, the sampled centroid only approaches the exact one, which
/// `"samples": 0` gives for less.
pub const MAX_EVAL_SAMPLES: u64 = 100_000;

/// The largest `.fis` file read (a file of the 49-rule default system is 3 kB).
pub const MAX_FIS_BYTES: u64 = 1 << 20;

/// Which system a cache entry holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    Default,
    File { len: u64, digest: [u64; 2] },
}

struct Entry {
    source: Source,
    samples: u64,
    last_used: u64,
    bytes: usize,
    system: CompiledSystem,
    workspace: Workspace,
}

/// Compiled fuzzy systems by content and sample count, bounded (see the module doc).
#[derive(Default)]
pub struct FuzzyCache {
    entries: Vec<Entry>,
    clock: u64,
}

impl FuzzyCache {
    /// The number of systems kept now.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The estimated bytes of the systems kept now.
    pub fn bytes(&self) -> usize {
        self.entries.iter().map(|e| e.bytes).sum()
    }

    /// Answers one `fuzzy` request.
    pub fn evaluate(&mut self, req: &mut Request) -> Result<Value, String> {
        let inputs = req.numbers("inputs")?;
        let fis = req.string("fis")?;
        let samples = req.count("samples")?.unwrap_or(MATLAB_SAMPLES as u64);
        if samples > MAX_EVAL_SAMPLES {
            return Err(format!(
                "\"samples\": at most {MAX_EVAL_SAMPLES} sample points, got {samples} \
                 (0 gives the exact continuous result)"
            ));
        }
        let resolution =
            Resolution::from_samples(samples as usize).map_err(|e| format!("\"samples\": {e}"))?;
        let (source, text) = match &fis {
            None => (Source::Default, None),
            Some(path) => {
                let text = read_capped(path)?;
                let source = Source::File {
                    len: text.len() as u64,
                    digest: [digest(0, &text), digest(1, &text)],
                };
                (source, Some(text))
            }
        };
        self.clock += 1;
        let index = match self
            .entries
            .iter()
            .position(|e| e.source == source && e.samples == samples)
        {
            Some(i) => i,
            None => self.insert(source, samples, resolution, fis.as_deref(), text)?,
        };
        let entry = &mut self.entries[index];
        entry.last_used = self.clock;
        let sys = &entry.system;
        let def = sys.system();
        if inputs.len() != sys.num_inputs() {
            let names: Vec<&str> = def.inputs.iter().map(|v| v.name.as_str()).collect();
            return Err(format!(
                "\"inputs\" must hold {} numbers ({}) for the fuzzy system '{}', got {}",
                sys.num_inputs(),
                names.join(", "),
                def.name,
                inputs.len()
            ));
        }
        for (x, v) in inputs.iter().zip(&def.inputs) {
            let [lo, hi] = v.range;
            if *x < lo || *x > hi {
                req.warn(format!(
                    "input '{}' = {x} is outside its range [{lo}, {hi}]; used as given, \
                     as MATLAB's evalfis does",
                    v.name
                ));
            }
        }
        let mut outputs = vec![0.0; sys.num_outputs()];
        sys.evaluate(&inputs, &mut outputs, &mut entry.workspace)
            .map_err(|e| e.to_string())?;
        Ok(json!({ "outputs": outputs }))
    }

    /// Compiles a system into the cache, making room first; its index.
    fn insert(
        &mut self,
        source: Source,
        samples: u64,
        resolution: Resolution,
        path: Option<&str>,
        text: Option<String>,
    ) -> Result<usize, String> {
        let named = |e: &dyn std::fmt::Display| match path {
            Some(p) => format!("\"fis\": {}: {e}", excerpt(p)),
            None => format!("\"fis\": {e}"),
        };
        let text_len = text.as_ref().map_or(0, String::len);
        let system = match &text {
            None => default_self_tuning(),
            Some(t) => read_fis(t).map_err(|e| named(&e))?,
        };
        drop(text);
        let bytes = estimated_bytes(&system, text_len, samples as usize);
        if bytes > CACHE_BYTES {
            return Err(named(&format!(
                "compiled with \"samples\": {samples} this system would take about {} MB; \
                 spw eval keeps at most {} MB of fuzzy systems (use fewer samples, or 0 \
                 for the exact result, or a system with fewer rules)",
                bytes.div_ceil(1 << 20),
                CACHE_BYTES >> 20
            )));
        }
        while self.entries.len() >= CACHE_ENTRIES || self.bytes() + bytes > CACHE_BYTES {
            let oldest = self
                .entries
                .iter()
                .enumerate()
                .min_by_key(|(_, e)| e.last_used)
                .map(|(i, _)| i)
                .ok_or("internal: the fuzzy cache is empty but full")?;
            self.entries.swap_remove(oldest);
        }
        let system = CompiledSystem::new(&system, resolution).map_err(|e| named(&e))?;
        let workspace = system.workspace();
        self.entries.push(Entry {
            source,
            samples,
            last_used: self.clock,
            bytes,
            system,
            workspace,
        });
        Ok(self.entries.len() - 1)
    }
}

/// A 64-bit SipHash of `text`, one of two independent ones (`seed` 0 or 1).
fn digest(seed: u8, text: &str) -> u64 {
    let mut h = DefaultHasher::new();
    seed.hash(&mut h);
    text.hash(&mut h);
    h.finish()
}

/// The text of a `.fis` file, refused beyond [`MAX_FIS_BYTES`] and when it is
/// not a regular file (reading a FIFO would wait for a writer forever).
fn read_capped(path: &str) -> Result<String, String> {
    let shown = excerpt(path);
    let fail = |e: std::io::Error| format!("\"fis\": reading {shown}: {e}");
    let meta = std::fs::metadata(Path::new(path)).map_err(fail)?;
    if !meta.is_file() {
        return Err(format!("\"fis\": {shown} is not a regular file"));
    }
    let file = std::fs::File::open(path).map_err(fail)?;
    let mut bytes = Vec::new();
    file.take(MAX_FIS_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(fail)?;
    if bytes.len() as u64 > MAX_FIS_BYTES {
        return Err(format!(
            "\"fis\": {shown} is larger than {MAX_FIS_BYTES} bytes; a .fis file is a few kB"
        ));
    }
    String::from_utf8(bytes).map_err(|_| format!("\"fis\": {shown} is not valid UTF-8"))
}

/// An upper estimate of the bytes a system takes once compiled with its
/// workspace (docs/eval.md): the parsed text, the sampled membership tables
/// (`samples` values per distinct consequent of each output), the exact
/// defuzzifier's cells, and the workspace, whose exact-mode scratch grows
/// with the square of the rules when aggregation is not `max`.
fn estimated_bytes(system: &FuzzySystem, text_len: usize, samples: usize) -> usize {
    let (samples, rules) = (samples as u128, system.rules.len() as u128);
    let mut bytes: u128 = 4096 + 16 * text_len as u128;
    let mut max_slots: u128 = 0;
    for o in 0..system.outputs.len() {
        let mut slots: Vec<i32> = system
            .rules
            .iter()
            .filter_map(|r| r.consequent.get(o).copied())
            .filter(|&k| k != 0)
            .collect();
        slots.sort_unstable();
        slots.dedup();
        let s = slots.len() as u128;
        max_slots = max_slots.max(s);
        bytes += 16 * rules;
        if system.kind == FisKind::Mamdani {
            let cells = 2 + 8 * s;
            bytes += samples * 8 * (s + 1) + cells * (16 + 64 * s);
        }
    }
    let max_terms = if system.agg_method == AggMethod::Max {
        max_slots
    } else {
        rules
    };
    bytes += samples * 8 + (max_terms * max_terms + 2) * 8 + 160 * max_terms;
    usize::try_from(bytes).unwrap_or(usize::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_system_is_small_at_matlab_s_sample_count() {
        let s = default_self_tuning();
        let b = estimated_bytes(&s, 0, MATLAB_SAMPLES);
        assert!(b < 1 << 20, "{b}");
        // 2 outputs, 7 consequents each, 1e5 samples: 11.2 MB of tables
        let b = estimated_bytes(&s, 0, MAX_EVAL_SAMPLES as usize);
        assert!(b > 11 << 20 && b < CACHE_BYTES, "{b}");
    }
}
