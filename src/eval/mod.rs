//! The model behind `spw eval` (docs/eval.md): JSON Lines in, exactly one
//! JSON object out per non-blank line, in order, flushed after each. A bad
//! line (bad UTF-8, bad JSON, a bad value) gets `{"error": "line N: ..."}` and
//! the next line is read; blank lines are skipped; a request's `"id"` (any
//! JSON value) comes back in its reply, and a reply may carry `"warnings"`.
//!
//! Memory stays bounded whatever the input: a line is read up to
//! [`MAX_LINE_BYTES`] (the rest of a longer one is skipped unread into
//! memory), and compiled fuzzy systems are kept in a small cache bounded in
//! entries and bytes ([`FuzzyCache`]).

mod dynamics;
mod fuzzy;
mod json;
mod kinematics;
mod request;

use std::io::{self, BufRead, Write};

use serde_json::{Map, Value, json};

pub use fuzzy::{CACHE_BYTES, CACHE_ENTRIES, FuzzyCache, MAX_EVAL_SAMPLES, MAX_FIS_BYTES};
pub use json::{excerpt, parse_strict};
pub use request::Request;

/// The longest request line read, in bytes. A request is a few hundred bytes;
/// the bound keeps one line (and the JSON tree parsed from it) small.
pub const MAX_LINE_BYTES: usize = 256 << 10;

/// What ended a stream: the input could not be read, or the output not written.
#[derive(Debug, thiserror::Error)]
pub enum StreamError {
    #[error("reading standard input: {0}")]
    Input(io::Error),
    #[error("writing standard output: {0}")]
    Output(io::Error),
}

/// The state kept between the lines of one stream: the fuzzy-system cache.
#[derive(Default)]
pub struct Session {
    fuzzy: FuzzyCache,
}

impl Session {
    pub fn new() -> Self {
        Self::default()
    }

    /// The compiled fuzzy systems kept between lines.
    pub fn fuzzy_cache(&self) -> &FuzzyCache {
        &self.fuzzy
    }

    /// The reply to one input line (its bytes without the newline), numbered
    /// from 1 in error messages; `None` for a blank line, which gets no reply.
    pub fn reply(&mut self, line: &[u8], number: u64) -> Option<Value> {
        if line.iter().all(u8::is_ascii_whitespace) {
            return None;
        }
        let Ok(text) = std::str::from_utf8(line) else {
            return Some(error_reply(number, "not valid UTF-8", None));
        };
        Some(self.reply_to_text(text, number))
    }

    fn reply_to_text(&mut self, text: &str, number: u64) -> Value {
        let map = match json::parse_strict(text) {
            Ok(Value::Object(map)) => map,
            Ok(_) => return error_reply(number, "a request must be a JSON object", None),
            Err(e) => return error_reply(number, &e, None),
        };
        let mut req = Request::new(map);
        let id = req.any("id");
        match self.handle(&mut req) {
            Ok(Value::Object(mut reply)) => {
                let warnings = req.take_warnings();
                if !warnings.is_empty() {
                    reply.insert("warnings".into(), json!(warnings));
                }
                if let Some(id) = id {
                    reply.insert("id".into(), id);
                }
                Value::Object(reply)
            }
            Ok(other) => other,
            Err(e) => error_reply(number, &e, id),
        }
    }

    fn handle(&mut self, req: &mut Request) -> Result<Value, String> {
        let op = req.string("op")?.ok_or("missing \"op\"")?;
        let reply = match op.as_str() {
            "ik" | "fk" | "jacobian" => {
                // The kinematics is the same for both dynamics models.
                req.model_kind()?;
                match op.as_str() {
                    "ik" => kinematics::ik(req)?,
                    "fk" => kinematics::fk(req)?,
                    _ => kinematics::jacobian(req)?,
                }
            }
            "dynamics" => dynamics::dynamics(req)?,
            "forward_dynamics" => dynamics::forward_dynamics(req)?,
            "energy" => dynamics::energy(req)?,
            "fuzzy" => {
                // Any request may carry the mechanism and the model (docs/eval.md);
                // the fuzzy system does not depend on them, but they must be valid.
                req.mechanism()?;
                req.model_kind()?;
                self.fuzzy.evaluate(req)?
            }
            other => {
                return Err(format!(
                    "unknown op \"{}\" (known: ik, fk, jacobian, dynamics, forward_dynamics, energy, fuzzy)",
                    excerpt(other)
                ));
            }
        };
        req.finish()?;
        check_finite(&reply)?;
        Ok(reply)
    }
}

/// `{"error": "line N: message"}`, with the request's `"id"` when it had one.
fn error_reply(number: u64, message: &str, id: Option<Value>) -> Value {
    let mut reply = Map::new();
    reply.insert("error".into(), format!("line {number}: {message}").into());
    if let Some(id) = id {
        reply.insert("id".into(), id);
    }
    Value::Object(reply)
}

/// A reply may never carry a non-finite number (JSON would turn it into null).
fn check_finite(v: &Value) -> Result<(), String> {
    match v {
        Value::Number(n) if n.as_f64().is_none_or(|f| !f.is_finite()) => {
            Err("the result is not a finite number".into())
        }
        Value::Null => Err("the result is not a finite number".into()),
        Value::Array(a) => a.iter().try_for_each(check_finite),
        Value::Object(o) => o.values().try_for_each(check_finite),
        _ => Ok(()),
    }
}

/// One line of input as read by [`read_line`].
#[derive(Debug, PartialEq, Eq)]
pub enum Line {
    /// The line's bytes are in the buffer (without `\n` or `\r\n`).
    Complete,
    /// The line was longer than the limit: its bytes (this many) were skipped.
    TooLong(u64),
}

/// Reads one line into `buf` (cleared first), keeping at most `limit` bytes
/// of it in memory; `None` at the end of the input.
pub fn read_line<R: BufRead>(
    input: &mut R,
    buf: &mut Vec<u8>,
    limit: usize,
) -> io::Result<Option<Line>> {
    buf.clear();
    let mut total: u64 = 0;
    let mut seen_any = false;
    loop {
        let available = match input.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if available.is_empty() {
            break;
        }
        seen_any = true;
        let (chunk, done) = match available.iter().position(|&b| b == b'\n') {
            Some(i) => (&available[..i], Some(i + 1)),
            None => (available, None),
        };
        total += chunk.len() as u64;
        if total <= limit as u64 {
            buf.extend_from_slice(chunk);
        } else if !buf.is_empty() {
            // Past the limit: what was kept is dropped too (and its memory).
            *buf = Vec::new();
        }
        let used = done.unwrap_or(chunk.len());
        input.consume(used);
        if done.is_some() {
            break;
        }
    }
    if !seen_any {
        return Ok(None);
    }
    if total > limit as u64 {
        return Ok(Some(Line::TooLong(total)));
    }
    if buf.last() == Some(&b'\r') {
        buf.pop();
    }
    Ok(Some(Line::Complete))
}

/// Answers every line of `input` on `output` until the end of the input.
pub fn serve<R: BufRead, W: Write>(mut input: R, mut output: W) -> Result<(), StreamError> {
    let mut session = Session::new();
    let mut buf = Vec::new();
    let mut number = 0u64;
    while let Some(line) =
        read_line(&mut input, &mut buf, MAX_LINE_BYTES).map_err(StreamError::Input)?
    {
        number += 1;
        let reply = match line {
            Line::Complete => session.reply(&buf, number),
            Line::TooLong(n) => Some(error_reply(
                number,
                &format!(
                    "the line holds {n} bytes, more than the {MAX_LINE_BYTES} a request may have; skipped"
                ),
                None,
            )),
        };
        let Some(reply) = reply else { continue };
        serde_json::to_writer(&mut output, &reply).map_err(|e| StreamError::Output(e.into()))?;
        output
            .write_all(b"\n")
            .and_then(|()| output.flush())
            .map_err(StreamError::Output)?;
    }
    Ok(())
}
